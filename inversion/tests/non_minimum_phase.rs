//! spatial3r is not minimum phase: the causal feedforward diverges on a path
//! that the noncausal one inverts, and the plant driven by the noncausal
//! torques follows the path.

use flexdae_inversion::{NoncausalOptions, solve_noncausal};
use flexdae_model::{Model, State};
use flexdae_sim::hold::Hold;
use flexdae_sim::plant::{Accuracy, Plant};
use flexdae_sim::profile::{Motion, PolynomialStep};
use flexdae_solver::{Options, initial_state_at_rest, solve_trajectory};
use flexdae_spatial3r::Spatial3r;
use nalgebra::{SVector, Vector3};

const H: f64 = 0.0005;

/// A 20 mm move of the tool along y and z in 0.2 s (C^6), held for 0.1 s.
fn reference(robot: &Spatial3r, guess: &SVector<f64, 8>) -> (Vec<SVector<f64, 3>>, impl Fn(f64) -> Vector3<f64>) {
    let start = robot.output(guess);
    let step = PolynomialStep::new(0.02, 0.2, 6);
    let at = move |t: f64| start + Vector3::new(0.0, 1.0, 0.5) * step.at(t)[0];
    ((0..=600).map(|k| at(k as f64 * H)).collect(), at)
}

fn guess() -> SVector<f64, 8> {
    let mut g = SVector::zeros();
    for (k, dof) in Spatial3r::INFO.dofs.iter().enumerate() {
        if Spatial3r::INFO.motors.contains(dof) {
            g[k] = 0.3;
        }
    }
    g
}

#[test]
fn the_noncausal_feedforward_inverts_what_the_causal_one_cannot() {
    let robot = Spatial3r::nominal();
    let guess = guess();
    let (z, path) = reference(&robot, &guess);
    let x0: State<8, 3> = initial_state_at_rest(&robot, &z[0], &guess).unwrap();
    let causal = solve_trajectory(robot.clone(), H, 4, x0, 0.0, &z, Options::default()).unwrap();
    let failed_at = causal.as_ref().map(|_| f64::INFINITY).unwrap_or_else(|e| e.error.time());
    assert!(failed_at < 0.3, "the causal feedforward was expected to diverge (failed at {failed_at})");

    let solution = solve_noncausal(&robot, H, 4, &z, &guess, &NoncausalOptions::default()).unwrap();
    println!(
        "causal fails at {failed_at:.4} s; noncausal: T_pre {:.4} s, T_post {:.4} s, unstable rates {:?} 1/s, {} iterations, residual {:.3e}",
        solution.pre_actuation, solution.post_actuation, solution.unstable_rates, solution.iterations, solution.max_constraint_residual
    );
    assert!(!solution.unstable_rates.is_empty() && solution.pre_actuation > 0.0);
    assert!(solution.max_constraint_residual < 1e-12);
    assert!(solution.u.iter().all(|u| u.iter().all(|v| v.is_finite())));
    assert!((solution.t[0] + solution.pre_actuation).abs() < 1e-12);
    // pre-actuation: the torque moves before the tool does
    let u0 = solution.u[0];
    let before: f64 = solution.t.iter().zip(&solution.u).filter(|(t, _)| **t < -0.002).map(|(_, u)| (u - u0).amax()).fold(0.0, f64::max);
    assert!(before > 1e-3, "no pre-actuation: {before:.3e} N m before t = -2 ms");

    // the plant from rest at -T_pre, driven open loop by the held torques
    let held = Hold::Corrected.staircase(&robot, H, &solution.u, &solution.states);
    // (the plant's clock starts at 0)
    let mut plant = Plant::new(robot.clone(), solution.states[0], 0.0, Accuracy::default());
    let mut worst: f64 = 0.0;
    for u in held.iter().take(held.len() - 1) {
        for (t, x) in plant.advance(u, H, 2).unwrap() {
            let error = (robot.output(&x.q_a) - path((t + solution.t[0]).max(0.0))).norm();
            worst = worst.max(error);
        }
    }
    println!("open-loop path error of the plant: {worst:.3e} m");
    assert!(worst < 1e-4, "path error {:.4} mm", worst * 1e3);
}
