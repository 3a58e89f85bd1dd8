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

/// A trajectory that stopped at a failing step: what was solved before it, and why.
#[derive(Debug, Clone)]
pub struct TrajectoryError<const N: usize, const M: usize> {
    /// The samples solved before the failure.
    pub partial: Solution<N, M>,
    /// The failure.
    pub error: StepError,
}

/// Solve the feedforward for `references[k] = Z_d(t_0 + k h)`, `k >= 1`
/// (`references[0]` is the initial tool position, which `x0` must match), the
/// robot at rest in `x0` before `t_0` unless `options` say otherwise.
pub fn solve_trajectory<R: Model<N, M>, const N: usize, const M: usize>(
    robot: R,
    h: f64,
    order: usize,
    x0: State<N, M>,
    t0: f64,
    references: &[SVector<f64, M>],
    options: Options,
) -> Result<Result<Solution<N, M>, TrajectoryError<N, M>>, SetupError> {
    let u0 = robot.motor_torque(&x0, &SVector::zeros());
    let mut ffw = Feedforward::new(robot, h, order, x0, t0, options)?;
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
            Err(error) => return Ok(Err(TrajectoryError { partial: solution, error })),
        }
    }
    Ok(Ok(solution))
}
