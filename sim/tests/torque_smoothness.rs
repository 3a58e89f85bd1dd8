//! The feedforward torque on a smooth path is smooth: its second differences
//! stay at what the reference's own rounding allows, and refining the sample
//! time does not raise its peak.
//!
//! The torque holds the fourth difference of the positions, so any error left
//! in them is amplified by about `J_m (M_a / k) (alpha_0 / h)^4`. With a Newton
//! tolerance of 1e-12 rad the torque chattered at the Nyquist frequency (second
//! differences of 1.4e-2, 9e-2 and 0.9 of the peak at 0.5, 0.25 and 0.125 ms,
//! BDF 2); the default now iterates to the rounding floor.

use flexdae_model::Model;
use flexdae_planar5dof::Planar5dof;
use flexdae_sim::path::{CirclePath, OutputMap};
use flexdae_sim::profile::PolynomialStep;
use flexdae_sim::run::sample_outputs;
use flexdae_solver::{Options, initial_state_at_rest, solve_trajectory};
use nalgebra::{SVector, Vector3};

/// Peak torque and the largest second difference of `u` relative to it, for
/// a C^6 step once round the paper's 25 mm circle in 0.8 s.
fn roughness(h: f64, order: usize) -> (f64, f64) {
    let guess = Vector3::new(0.0, 0.3, 0.0);
    let robot = Planar5dof::nominal();
    let map = OutputMap::new(Planar5dof::INFO.outputs, &robot.output(&guess));
    let turn = PolynomialStep::new(2.0 * std::f64::consts::PI, 0.8, 6);
    let start = robot.tool_pose(&guess).0;
    let path = CirclePath::through(start, Vector3::new(-1.0, 0.0, 0.0), Vector3::new(0.0, 0.0, 1.0), 0.025, turn);
    let z: Vec<SVector<f64, 2>> = sample_outputs(&path, &map, h, (0.8 / h) as usize + 8);
    let x0 = initial_state_at_rest(&robot, &z[0], &guess).unwrap();
    let solution = solve_trajectory(robot, h, order, x0, 0.0, &z, Options::default()).unwrap();
    let peak = solution.u.iter().map(|u| u.amax()).fold(0.0, f64::max);
    let second = solution.u.windows(3).map(|w| (w[0] - w[1] * 2.0 + w[2]).amax()).fold(0.0, f64::max);
    (peak, second / peak)
}

#[test]
fn the_torque_is_smooth_and_its_peak_does_not_grow_as_h_shrinks() {
    for order in [1, 2] {
        let (coarse_peak, _) = roughness(0.0005, order);
        for h in [0.0005, 0.00025, 0.000125] {
            let (peak, rough) = roughness(h, order);
            println!("BDF {order}, h = {h}: peak {peak:.1} N m, second differences {rough:.3e} of it");
            assert!(peak < 1.01 * coarse_peak, "BDF {order}, h = {h}: peak {peak} against {coarse_peak} at 0.5 ms");
            // measured at 0.125 ms: 1.0e-3 (BDF 1), 8.3e-3 (BDF 2). There the
            // reference's own rounding (1.3e-16 m at x = 2.2 m) is the floor:
            // noise of that size added to it raises the roughness by as much.
            let bound = if h < 0.0002 { 1.5e-2 } else { 1e-3 };
            assert!(rough < bound, "BDF {order}, h = {h}: second differences {rough:.3e} of the peak");
        }
    }
}

#[test]
fn the_demo_setting_is_smooth() {
    // BDF 4 at 0.5 ms, as in the demo: 1.7e-3 measured (BDF 4 amplifies the
    // positions' rounding (10.7 / 2)^4 = 810 times more than BDF 1 at Nyquist)
    let (_, rough) = roughness(0.0005, 4);
    assert!(rough < 3e-3, "BDF 4, h = 0.5 ms: second differences {rough:.3e} of the peak");
}
