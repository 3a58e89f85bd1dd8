//! The feedforward torque on a smooth path is smooth: its second differences
//! stay below 1e-3 of its peak at every sample time a controller uses and
//! every BDF order, and refining the sample time does not raise its peak.
//!
//! The torque holds the fourth difference of the positions, so any error that
//! varies from sample to sample is amplified by about `J_m (M_a / k) (sum_i
//! |alpha_i| / h)^4`: 1e-16 rad gives some 50 N m at 0.125 ms, BDF 2, on the
//! paper's robot, and 45 times more at BDF 6 than at BDF 4. Such errors are
//! gone: the step solves for the arm's move from the last sample with its
//! output constraint in increment form (the rounding of a tool position 2 m
//! out was one), the smooth step's polynomial is evaluated by compensated
//! Horner (its alternating coefficients up to 2.4e4 were another), the
//! reference is given as its moves, each to its own rounding
//! (`sample_moves`: even relative to the circle's centre, the rounding of the
//! path angle left 6.4e-3 at BDF 4 and 0.10 at BDF 6, 0.125 ms), and the step
//! makes up a 4096th of the tool's absolute miss, not a 64th
//! (`MISS_FEEDBACK`: that miss is known only to the rounding of a position
//! 2 m out; a 64th of it left 8.4e-4 at BDF 4 and 1.1e-2 at BDF 6).

use flexdae_model::Model;
use flexdae_planar5dof::Planar5dof;
use flexdae_sim::path::{CirclePath, OutputMap};
use flexdae_sim::profile::PolynomialStep;
use flexdae_sim::run::{sample_moves, sample_outputs};
use flexdae_solver::{Feedforward, Options, initial_state_at_rest};
use nalgebra::{SVector, Vector3};

/// How the reference reaches the feedforward.
#[derive(Clone, Copy)]
enum Given {
    /// [`sample_moves`], to [`Feedforward::step_by`].
    Moves,
    /// The tool positions from the base, as the demo gives them.
    Positions,
}

/// Peak torque and the largest second difference of `u` relative to it, for
/// a C^6 step once round the paper's 25 mm circle in 0.8 s.
fn roughness(h: f64, order: usize, given: Given) -> (f64, f64) {
    let guess = Vector3::new(0.0, 0.3, 0.0);
    let robot = Planar5dof::nominal();
    let map = OutputMap::new(Planar5dof::INFO.outputs, &robot.output(&guess));
    let turn = PolynomialStep::new(2.0 * std::f64::consts::PI, 0.8, 6);
    let start = robot.tool_pose(&guess).0;
    let path = CirclePath::through(start, Vector3::new(-1.0, 0.0, 0.0), Vector3::new(0.0, 0.0, 1.0), 0.025, turn);
    let samples = (0.8 / h) as usize + 8;
    let positions = sample_outputs(&path, &map, h, samples);
    let x0 = initial_state_at_rest(&robot, &positions[0], &guess).unwrap();
    let mut u = vec![robot.motor_torque(&x0, &SVector::zeros())];
    let mut feedforward = Feedforward::new(robot, h, order, x0, 0.0, Options::default()).unwrap().with_start_reference(&positions[0]);
    match given {
        Given::Moves => u.extend(sample_moves(&path, &map, h, samples).iter().map(|dz| feedforward.step_by(dz).unwrap().u)),
        Given::Positions => u.extend(positions[1..].iter().map(|z| feedforward.step(z).unwrap().u)),
    }
    let peak = u.iter().map(|u| u.amax()).fold(0.0, f64::max);
    let second = u.windows(3).map(|w| (w[0] - w[1] * 2.0 + w[2]).amax()).fold(0.0, f64::max);
    (peak, second / peak)
}

#[test]
fn the_torque_is_smooth_and_its_peak_does_not_grow_as_h_shrinks() {
    for order in 1..=6 {
        let (coarse_peak, _) = roughness(0.0005, order, Given::Moves);
        for h in [0.0005, 0.00025, 0.000125] {
            let (peak, rough) = roughness(h, order, Given::Moves);
            println!("BDF {order}, h = {h}: peak {peak:.1} N m, second differences {rough:.3e} of it");
            assert!(peak < 1.01 * coarse_peak, "BDF {order}, h = {h}: peak {peak} against {coarse_peak} at 0.5 ms");
            assert!(rough < 1e-3, "BDF {order}, h = {h}: second differences {rough:.3e} of the peak");
        }
    }
}

/// The demo's setting, the reference given as positions 2.2 m out: BDF 4 at
/// 0.5 ms. (Measured 4.9e-4; at 0.125 ms these positions' rounding gives
/// 3.8e-2 at BDF 4, against 3.4e-5 from the moves.)
#[test]
fn the_demo_setting_is_smooth() {
    let (_, rough) = roughness(0.0005, 4, Given::Positions);
    println!("BDF 4, h = 0.5 ms, positions: second differences {rough:.3e} of the peak");
    assert!(rough < 1e-3, "BDF 4, h = 0.5 ms: second differences {rough:.3e} of the peak");
}
