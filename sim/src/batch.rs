//! Many feedforward trajectories at once, spread over the cores with rayon.

use flexdae_model::{Model, ParameterError, State};
use flexdae_solver::{Options, Solution, TrajectoryError, solve_trajectory};
use nalgebra::SVector;
use rayon::prelude::*;
use std::fmt;

/// Why one trajectory of a batch has no solution.
#[derive(Debug, Clone)]
pub enum BatchError<const N: usize, const M: usize> {
    /// The model refused the job's parameters.
    Parameters(ParameterError),
    /// The feedforward failed (with the samples solved before the failure).
    Trajectory(TrajectoryError<N, M>),
}

impl<const N: usize, const M: usize> fmt::Display for BatchError<N, M> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Parameters(e) => write!(f, "{e}"),
            Self::Trajectory(e) => write!(f, "{e}"),
        }
    }
}

impl<const N: usize, const M: usize> std::error::Error for BatchError<N, M> {}

/// One trajectory of a batch: the model's parameters and the sample time.
#[derive(Debug, Clone)]
pub struct Job {
    /// Parameter vector of the model.
    pub parameters: Vec<f64>,
    /// Sample time.
    pub h: f64,
}

/// The feedforward of `jobs`, each over the reference `reference(h)` from the
/// rest state `x0`, in parallel on the current rayon pool; results in job order.
pub fn solve_batch<R: Model<N, M>, const N: usize, const M: usize>(
    jobs: &[Job],
    order: usize,
    x0: &State<N, M>,
    reference: &(dyn Fn(f64) -> Vec<SVector<f64, M>> + Sync),
) -> Vec<Result<Solution<N, M>, BatchError<N, M>>> {
    jobs.par_iter()
        .map(|job| {
            let robot = R::from_parameters(&job.parameters).map_err(BatchError::Parameters)?;
            let z = reference(job.h);
            solve_trajectory(robot, job.h, order, *x0, 0.0, &z, Options::default()).map_err(BatchError::Trajectory)
        })
        .collect()
}
