//! The DAE feedforward for elastic robots (the paper's Sections VI-VII).
//!
//! The inverse dynamics of the model
//!
//! ```text
//! M_a(q_a) v_a' = c + g + tau_a,   q_a' = v_a,   q_m' = v_m,   Z_d = Gamma(q_a)
//! ```
//!
//! is an index-3 DAE once the motor equation is set aside. Each sample solves
//! it with a constant-step BDF of order 1 (the paper's backward Euler) to 6 and
//! a Newton iteration on the generated analytic Jacobians; the motor torque
//! then follows as `u = M_m v_m' - tau_m`.
//!
//! The Newton iteration is condensed to the `N` arm positions: the motor
//! positions enter only the actuated rows, each of which then gives its motor
//! position on its own.

#![deny(missing_docs)]

pub mod bdf;
mod feedforward;
mod initial;
pub mod linalg;
mod positions;
mod trajectory;
pub mod zero_dynamics;

pub use feedforward::{Feedforward, MISS_FEEDBACK, MovingStartError, Options, Sample, SetupError, Startup, StepError};
pub use initial::{InitialError, initial_state_at_rest};
pub use positions::{NewtonSettings, RowRoles, SolveFailure};
pub use trajectory::{Solution, TrajectoryError, solve_trajectory};
