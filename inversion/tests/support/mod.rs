//! Shared by the inversion tests: the plant under feedforward and motor PID.

use flexdae_model::{Model, State};
use flexdae_sim::hold::Hold;
use flexdae_sim::pid::{Pid, PidGains};
use flexdae_sim::plant::{Accuracy, Plant};
use nalgebra::SVector;

/// Arm positions with the actuated DOFs at `angle` and the elastic ones at 0:
/// the start guess of the tests.
pub fn actuated_at<R: Model<N, M>, const N: usize, const M: usize>(angle: f64) -> SVector<f64, N> {
    SVector::from_fn(|k, _| if R::INFO.motors.contains(&R::INFO.dofs[k]) { angle } else { 0.0 })
}

/// Largest error of each output while the plant (from rest at `t0`) is
/// driven by the held feedforward torques plus a motor PID on the feedforward's
/// motor references (three poles at -20 rad/s on each motor inertia).
pub fn closed_loop_errors<R: Model<N, M>, const N: usize, const M: usize>(
    robot: &R,
    h: f64,
    t0: f64,
    u: &[SVector<f64, M>],
    states: &[State<N, M>],
    reference: impl Fn(f64) -> SVector<f64, M>,
) -> SVector<f64, M> {
    let held = Hold::Corrected.staircase(robot, h, u, states);
    let inertia = robot.dynamics_terms(&states[0]).m_m;
    let mut pid = Pid::new(std::array::from_fn(|j| PidGains::triple_pole(inertia[j], 20.0)), h);
    // (the plant's clock starts at 0)
    let mut plant = Plant::new(robot.clone(), states[0], 0.0, Accuracy::default());
    let mut worst = SVector::<f64, M>::zeros();
    for (u, x_ref) in held.iter().zip(states).take(held.len() - 1) {
        let u = u + pid.update(&x_ref.q_m, &plant.state().q_m);
        for (t, x) in plant.advance(&u, h, 2).unwrap() {
            let error = robot.output(&x.q_a) - reference((t + t0).max(0.0));
            worst = worst.sup(&error.abs());
        }
    }
    worst
}
