this is not a robot description
