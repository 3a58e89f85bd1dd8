//! The commands of `flexdae` as a library: the command-line program
//! (`src/main.rs`) parses the arguments into their requests, and the Python
//! package calls them too.

pub mod analyze;
pub mod bench;
pub mod demo;
pub mod demo_industrial;
pub mod eval;
pub mod ffw;
pub mod identify;
pub mod import_urdf;
pub mod robot;
pub mod zeros;
