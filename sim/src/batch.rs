//! Many feedforward trajectories at once, spread over the cores with rayon.

use flexdae_model::{Model, State};
use flexdae_solver::{Options, Solution, solve_trajectory};
use nalgebra::SVector;
use rayon::prelude::*;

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
) -> Vec<Result<Solution<N, M>, String>> {
    jobs.par_iter()
        .map(|job| {
            let robot = R::from_parameters(&job.parameters).map_err(|e| e.to_string())?;
            let z = reference(job.h);
            solve_trajectory(robot, job.h, order, *x0, 0.0, &z, Options::default()).map_err(|e| e.to_string())
        })
        .collect()
}
