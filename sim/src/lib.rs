//! Simulation around the feedforward: reference paths, the plant (the "real"
//! robot, whose parameters may differ from the controller's model), motor
//! PID, torque holds and the paper's Section IX experiment.

#![deny(missing_docs)]

pub mod analysis;
pub mod batch;
pub mod error;
pub mod experiment;
pub mod hold;
pub mod identification;
pub mod inversion_experiment;
pub mod linearised;
pub mod path;
pub mod payload;
pub mod pid;
pub mod plant;
pub mod profile;
pub mod reference;
pub mod report;
pub mod run;
pub mod scenario;
pub mod smoothness;
