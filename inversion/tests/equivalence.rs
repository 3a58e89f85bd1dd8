//! A minimum-phase robot: the noncausal solve is the causal one.

use flexdae_inversion::{NoncausalOptions, solve_noncausal};
use flexdae_model::Model;
use flexdae_planar5dof::Planar5dof;
use flexdae_solver::{Options, initial_state_at_rest, solve_trajectory};
use nalgebra::{SVector, Vector3};

#[test]
fn a_minimum_phase_robot_gets_the_causal_solution_back() {
    let robot = Planar5dof::nominal();
    let guess = Vector3::new(0.0, 0.3, 0.0);
    let z0 = robot.output(&guess);
    let h = 0.0005;
    // a smooth 10 mm move in 0.1 s, then held
    let z: Vec<SVector<f64, 2>> = (0..=400)
        .map(|k| {
            let s = (k as f64 * h / 0.1).min(1.0);
            let p = s.powi(5) * (126.0 - 420.0 * s + 540.0 * s * s - 315.0 * s.powi(3) + 70.0 * s.powi(4));
            z0 + SVector::from([0.0, 0.01 * p])
        })
        .collect();
    for order in [1, 4] {
        let options = NoncausalOptions { post_actuation: Some(0.0), ..NoncausalOptions::default() };
        let noncausal = solve_noncausal(&robot, h, order, &z, &guess, &options).unwrap();
        assert_eq!(noncausal.pre_actuation, 0.0);
        assert!(noncausal.unstable_rates.is_empty());
        let x0 = initial_state_at_rest(&robot, &z[0], &guess).unwrap();
        let causal = solve_trajectory(robot.clone(), h, order, x0, 0.0, &z, Options::default()).unwrap();
        assert_eq!(noncausal.t.len(), causal.t.len());
        let peak = causal.u.iter().map(|u| u.amax()).fold(0.0, f64::max);
        let (mut du, mut dq) = (0.0_f64, 0.0_f64);
        for k in 0..causal.t.len() {
            assert!((noncausal.t[k] - causal.t[k]).abs() < 1e-12);
            du = du.max((noncausal.u[k] - causal.u[k]).amax());
            dq = dq.max((noncausal.states[k].q_a - causal.states[k].q_a).amax());
        }
        println!("BDF {order}: |du| {du:.3e} of {peak:.3e} N m, |dq_a| {dq:.3e} rad, {} iterations", noncausal.iterations);
        // the same equations; they differ by the rounding each solve leaves
        // (BDF 4: 1e-12 rad, which u amplifies by its fourth difference)
        assert!(dq < 1e-11 && du < 1e-4 * peak, "BDF {order}: du {du:.3e}, dq {dq:.3e}");
    }
}
