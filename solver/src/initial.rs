//! Consistent initial conditions.

use crate::positions::{self, Affine, NewtonCache, NewtonSettings, OutputTarget, RowRoles, SolveFailure};
use flexdae_model::{Model, State};
use nalgebra::SVector;
use std::fmt;

/// Why no consistent initial state was found.
#[derive(Debug, Clone, PartialEq)]
pub enum InitialError {
    /// The robot's names do not describe `N` DOFs and `M` motors.
    Structure,
    /// The reference or the guess is not finite.
    NotFinite,
    /// The static equations have no solution near the guess.
    Unsolved(SolveFailure),
}

impl fmt::Display for InitialError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Structure => write!(f, "the robot's DOF and motor names do not fit its dimensions"),
            Self::NotFinite => write!(f, "the initial reference or guess is not finite"),
            Self::Unsolved(SolveFailure::NotConverged { iterations, residual }) => write!(
                f,
                "no static equilibrium with the tool at the initial reference: Newton stopped after \
                 {iterations} iterations at residual {residual:.3e} (is the reference within reach?)"
            ),
            Self::Unsolved(SolveFailure::Singular { .. }) => {
                write!(f, "no static equilibrium: singular configuration (is the reference within reach?)")
            }
            Self::Unsolved(SolveFailure::NotFinite { .. }) => write!(f, "the model is not finite near the guess"),
        }
    }
}

impl std::error::Error for InitialError {}

/// The state of a robot resting with its tool at `z0`: static equilibrium of the
/// arm under gravity and springs (`g + tau_a = 0`) with `Gamma(q_a) = z0`, all
/// speeds zero. `guess` selects the branch (elbow up or down, say); the motor
/// positions are solved from the gearbox springs.
pub fn initial_state_at_rest<const N: usize, const M: usize, R: Model<N, M>>(
    robot: &R,
    z0: &SVector<f64, M>,
    guess: &SVector<f64, N>,
) -> Result<State<N, M>, InitialError> {
    if !z0.iter().chain(guess.iter()).all(|v| v.is_finite()) {
        return Err(InitialError::NotFinite);
    }
    let roles = RowRoles::of::<R>().ok_or(InitialError::Structure)?;
    let q_m = SVector::<f64, M>::from_fn(|j, _| guess[roles.motor_dof[j]]);
    // a fresh matrix every iteration: full Newton from a possibly far guess
    let settings = NewtonSettings { tolerance: 1e-14, max_iterations: 100, max_step: 0.2, refresh_contraction: 0.0 };
    positions::solve(robot, &roles, &Affine::at_rest(), &OutputTarget::At(z0), *guess, q_m, &settings, &mut NewtonCache::empty())
        .map(|s| s.state)
        .map_err(InitialError::Unsolved)
}
