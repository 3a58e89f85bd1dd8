//! A standard run for any robot, used by the benchmarks and `flexdae bench`:
//! the paper's circle in the plane of the robot's first two position outputs,
//! from rest.

use crate::error::SimError;
use crate::path::{CirclePath, OutputMap};
use crate::profile::SnapProfile;
use crate::run::sample_outputs;
use flexdae_model::{Model, State};
use flexdae_solver::initial_state_at_rest;
use nalgebra::{SVector, Vector3};

/// A robot ready to run: its rest state and the sampled reference.
pub struct Scenario<const N: usize, const M: usize> {
    /// Rest state at the reference's start.
    pub x0: State<N, M>,
    /// `Z_d(k h)`, `k = 0..=steps`.
    pub z: Vec<SVector<f64, M>>,
}

/// The circle (25 mm, 0.5 m/s, 15 m/s^2) through the tool point of the
/// configuration with the actuated DOFs at 0.3 rad and the elastic ones at 0.
pub fn scenario<const N: usize, const M: usize, R: Model<N, M>>(robot: &R, h: f64, steps: usize) -> Result<Scenario<N, M>, SimError> {
    let mut guess = SVector::<f64, N>::zeros();
    for (k, dof) in R::INFO.dofs.iter().enumerate() {
        if R::INFO.motors.contains(dof) {
            guess[k] = 0.3;
        }
    }
    let axes: Vec<usize> = R::INFO.outputs.iter().filter_map(|o| ["x", "y", "z"].iter().position(|a| a == o)).collect();
    if axes.len() < 2 {
        return Err(SimError::setup(format!("{}: the circle needs two position outputs", R::INFO.name)));
    }
    let (mut toward, mut heading) = (Vector3::zeros(), Vector3::zeros());
    toward[axes[0]] = -1.0;
    heading[axes[1]] = 1.0;
    let profile = SnapProfile::new(2.0 * std::f64::consts::PI, 20.0, 600.0, 1.0 / 30.0).map_err(SimError::setup)?;
    let path = CirclePath::through(robot.tool_pose(&guess).0, toward, heading, 0.025, profile);
    let map = OutputMap::<M>::new(R::INFO.outputs, &robot.output(&guess));
    let z = sample_outputs(&path, &map, h, steps);
    let x0 = initial_state_at_rest(robot, &z[0], &guess).map_err(SimError::solver)?;
    Ok(Scenario { x0, z })
}
