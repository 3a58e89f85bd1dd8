//! A whole trajectory in one call, results as columns.

use crate::feedforward::{Feedforward, Options, SetupError, StepError};
use flexdae_model::{Model, State};
use nalgebra::SVector;

/// The feedforward of a whole reference, one entry per sample `t_k = t_0 + k h`.
/// Entry 0 is the initial state, with the static torque `u = -tau_m`.
#[derive(Debug, Clone, Default)]
pub struct Solution<const N: usize, const M: usize> {
    /// Sample times.
    pub t: Vec<f64>,
    /// Feedforward torques.
    pub u: Vec<SVector<f64, M>>,
    /// Solved states (motor positions and speeds are the controller's references).
    pub states: Vec<State<N, M>>,
    /// Newton iterations of each step (0 for the initial state).
    pub iterations: Vec<usize>,
}

/// Why a trajectory has no solution.
#[derive(Debug, Clone)]
pub enum TrajectoryError<const N: usize, const M: usize> {
    /// The solver could not be set up: nothing was solved.
    Setup(SetupError),
    /// A step failed: what was solved before it, and why.
    Step {
        /// The samples solved before the failure.
        partial: Box<Solution<N, M>>,
        /// The failure.
        error: StepError,
    },
}

impl<const N: usize, const M: usize> TrajectoryError<N, M> {
    /// The failing step's error, if a step failed.
    pub fn step_error(&self) -> Option<&StepError> {
        match self {
            Self::Setup(_) => None,
            Self::Step { error, .. } => Some(error),
        }
    }
}

impl<const N: usize, const M: usize> std::fmt::Display for TrajectoryError<N, M> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Setup(e) => write!(f, "{e}"),
            Self::Step { error, .. } => write!(f, "{error}"),
        }
    }
}

impl<const N: usize, const M: usize> std::error::Error for TrajectoryError<N, M> {}

/// Solve the feedforward for `references[k] = Z_d(t_0 + k h)`, `k >= 1`
/// (`references[0]` is the initial tool position, which `x0` must match), the
/// robot at rest in `x0` before `t_0` unless `options` say otherwise.
///
/// After the initial state only the moves `references[k] - references[k-1]`
/// enter, so the references may be given relative to any origin: a nearby
/// one (the path's centre) keeps their rounding that of the path, not of the
/// tool's distance from the base, which at small sample times shows in the
/// torque ([`Feedforward::step_by`]).
pub fn solve_trajectory<R: Model<N, M>, const N: usize, const M: usize>(
    robot: R,
    h: f64,
    order: usize,
    x0: State<N, M>,
    t0: f64,
    references: &[SVector<f64, M>],
    options: Options,
) -> Result<Solution<N, M>, TrajectoryError<N, M>> {
    let u0 = robot.motor_torque(&x0, &SVector::zeros());
    let mut ffw = Feedforward::new(robot, h, order, x0, t0, options).map_err(TrajectoryError::Setup)?;
    if let Some(z0) = references.first() {
        ffw = ffw.with_start_reference(z0);
    }
    let mut solution = Solution {
        t: Vec::with_capacity(references.len()),
        u: Vec::with_capacity(references.len()),
        states: Vec::with_capacity(references.len()),
        iterations: Vec::with_capacity(references.len()),
    };
    solution.t.push(t0);
    solution.u.push(u0);
    solution.states.push(x0);
    solution.iterations.push(0);
    for z in references.iter().skip(1) {
        match ffw.step(z) {
            Ok(s) => {
                solution.t.push(s.t);
                solution.u.push(s.u);
                solution.states.push(s.state);
                solution.iterations.push(s.iterations);
            }
            Err(error) => return Err(TrajectoryError::Step { partial: Box::new(solution), error }),
        }
    }
    Ok(solution)
}
