//! The simulation side's errors, by kind. Each names what failed: the file
//! and its field or line, the sample time of a failed solve, or the setting
//! that cannot be followed; `Display` gives the message the command line
//! prints.

use std::fmt;

/// Why reading an input, running an experiment or writing its results failed.
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    /// An input file that cannot be used; `problem` names its field or line.
    Input {
        /// The file.
        file: String,
        /// What is wrong, and where in it.
        problem: String,
    },
    /// A result that could not be written.
    Output {
        /// The file.
        file: String,
        /// Why.
        problem: String,
    },
    /// A solve failed: the rest state, the feedforward (its message names the
    /// sample time), the plant or an identification.
    Solver(String),
    /// A setting the robot or the method cannot follow.
    Setup(String),
}

impl SimError {
    /// A problem `problem` of the input file `file`.
    pub fn input(file: impl fmt::Display, problem: impl fmt::Display) -> Self {
        Self::Input { file: file.to_string(), problem: problem.to_string() }
    }

    /// A failure to write `file`.
    pub fn output(file: impl fmt::Display, problem: impl fmt::Display) -> Self {
        Self::Output { file: file.to_string(), problem: problem.to_string() }
    }

    /// A failed solve, from its error.
    pub fn solver(error: impl fmt::Display) -> Self {
        Self::Solver(error.to_string())
    }

    /// A setting that cannot be followed.
    pub fn setup(why: impl fmt::Display) -> Self {
        Self::Setup(why.to_string())
    }
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Input { file, problem } | Self::Output { file, problem } => write!(f, "{file}: {problem}"),
            Self::Solver(why) | Self::Setup(why) => f.write_str(why),
        }
    }
}

impl std::error::Error for SimError {}

/// The command line and the Python package print errors as text.
impl From<SimError> for String {
    fn from(e: SimError) -> Self {
        e.to_string()
    }
}
