//! The preview feedforward approaches the offline stable inversion as its
//! look-ahead grows, and steps without allocating.

mod support;

use flexdae_inversion::{NoncausalOptions, Preview, default_order, solve_noncausal};
use flexdae_model::Model;
use flexdae_sim::profile::{Motion, PolynomialStep};
use flexdae_spatial3r::Spatial3r;
use nalgebra::{SVector, Vector3};
use support::{actuated_at, closed_loop_errors};

const H: f64 = 0.0005;

fn guess() -> SVector<f64, 8> {
    actuated_at::<Spatial3r, 8, 3>(0.3)
}

/// The tool's 20 mm move along y and z in 0.2 s (C^6) from where `guess`
/// puts it, at time `t` (at rest before 0).
fn twenty_mm_move(robot: &Spatial3r, guess: &SVector<f64, 8>) -> impl Fn(f64) -> SVector<f64, 3> {
    let start = robot.output(guess);
    let step = PolynomialStep::new(0.02, 0.2, 6);
    move |t: f64| start + Vector3::new(0.0, 1.0, 0.5) * step.at(t.max(0.0))[0]
}

#[test]
fn the_preview_solution_approaches_the_offline_one_as_the_preview_grows() {
    let robot = Spatial3r::nominal();
    let guess = guess();
    let start = robot.output(&guess);
    let at = twenty_mm_move(&robot, &guess);
    let z: Vec<SVector<f64, 3>> = (0..=600).map(|k| at(k as f64 * H)).collect();
    let offline = solve_noncausal(&robot, H, 4, &z, &guess, &NoncausalOptions { post_actuation: Some(0.0), ..Default::default() }).unwrap();
    let t0 = offline.t[0];
    let scale = offline.u.iter().map(|u| (u - offline.u[0]).amax()).fold(0.0, f64::max);
    let (mut errors, mut tracking, mut deflections) = (Vec::new(), Vec::new(), Vec::new());
    for preview in [Some(5), Some(10), Some(20), Some(40), None] {
        let mut solver = Preview::new(robot.clone(), H, 4, offline.states[0], start, t0, preview).unwrap();
        let p = solver.preview();
        let (mut worst, mut u, mut states, mut deflection) = (0.0_f64, vec![offline.u[0]], vec![offline.states[0]], 0.0_f64);
        for k in 1..offline.t.len() {
            let sample = solver.step(&at(t0 + (k + p) as f64 * H)).unwrap_or_else(|e| panic!("preview {p}: {e}"));
            assert!((sample.t - offline.t[k]).abs() < 1e-9);
            worst = worst.max((sample.u - offline.u[k]).amax());
            deflection = deflection.max(sample.unbalanced_deflection.unwrap().amax());
            u.push(sample.u);
            states.push(sample.state);
        }
        let path = closed_loop_errors(&robot, H, t0, &u, &states, &at).amax();
        println!(
            "preview {p} samples ({:.1} ms): |u - u_offline| {:.3e} of {:.3e} N m, closed-loop path error {:.3e} m, \
             unbalanced static deflection {deflection:.3e} m",
            p as f64 * H * 1e3,
            worst,
            scale,
            path
        );
        errors.push(worst / scale);
        tracking.push(path);
        deflections.push(deflection);
    }
    // measured: 0.27, 0.17, 0.073, 0.014, 7.3e-4 of the torque swing, path
    // errors 1.03 mm down to 0.00039 mm (with the start's linearisation
    // alone 0.46 to 0.049 of the swing at 5 to 40 samples, 7.8 to 0.64 mm):
    // what remains at short previews is the reference held beyond them
    assert!(errors.windows(2).all(|w| w[1] < w[0]), "{errors:?}");
    assert!(errors[errors.len() - 1] < 0.05, "{errors:?}");
    assert!(tracking.windows(2).all(|w| w[1] < w[0]) && tracking[tracking.len() - 1] < 1e-4, "{tracking:?}");
    // the preview's own check, its unbalanced elastic forces' static
    // deflection of the tool, against the closed loop: measured 0.70 to 0.88
    // times apart over the three decades of path error
    assert!(tracking.iter().zip(&deflections).all(|(path, deflection)| (0.5..3.0).contains(&(path / deflection))), "{tracking:?} {deflections:?}");
}

/// A failed preview step (a reference that is not finite, or out of reach)
/// returns its error with the time and leaves the solver as it was.
#[test]
fn a_failed_preview_step_changes_nothing() {
    let robot = Spatial3r::nominal();
    let guess = guess();
    let z0 = robot.output(&guess);
    let x0 = flexdae_solver::initial_state_at_rest(&robot, &z0, &guess).unwrap();
    let mut solver = Preview::new(robot.clone(), H, 4, x0, z0, 0.0, None).unwrap();
    for _ in 0..10 {
        solver.step(&z0).unwrap();
    }
    let twin = solver.clone();
    let nan = solver.step(&SVector::from([f64::NAN, 0.0, 0.0])).unwrap_err();
    assert!(matches!(nan, flexdae_solver::StepError::NotFinite { .. }) && (nan.time() - 11.0 * H).abs() < 1e-12, "{nan}");
    // the reference jumps 10 m away: it enters the preview at once, the next sample cannot follow
    let mut far = solver.clone();
    let mut failure = None;
    for _ in 0..=far.preview() {
        if let Err(e) = far.step(&(z0 + Vector3::new(10.0, 0.0, 0.0))) {
            failure = Some(e);
            break;
        }
    }
    assert!(failure.is_some(), "an unreachable reference must fail");
    assert_eq!(solver.time(), twin.time());
    let (a, b) = (solver.step(&z0).unwrap(), twin.clone().step(&z0).unwrap());
    assert_eq!(a, b, "the failed step must not have changed the solver");
}

/// The preview torque is smooth at a controller's sample times: it solves
/// in the arm's moves with the output constraint as the tool's move, like
/// the causal step, and its look-ahead takes the rest path's speed and
/// acceleration for its linearisation points by first and second
/// differences. Second differences over the peak on the 20 mm move at BDF
/// 2, measured: from positions 2.6e-4, 1.4e-4 and 9.2e-4 at 0.5, 0.25 and
/// 0.125 ms (1.3e-2 at 0.25 ms with absolute positions in the step; 1.24e-3
/// at 0.125 ms with the points from the steps' BDF differences); at 0.125 ms from
/// the moves ([`Preview::step_by`]), which carry no positions' rounding,
/// 2.0e-4, and at the default order there, BDF 3 ([`default_order`]),
/// 5.9e-4. Changes to the look-ahead's rounding alone (the order of its
/// sums) have moved these between 9.2e-4 and 9.7e-4 from positions at
/// 0.125 ms, and between 1.6e-4 and 2.6e-4 from the moves.
#[test]
fn the_preview_torque_is_smooth() {
    use flexdae_inversion::run_preview;
    use flexdae_solver::initial_state_at_rest;
    let robot = Spatial3r::nominal();
    let guess = guess();
    let at = twenty_mm_move(&robot, &guess);
    let roughness = |u: &[SVector<f64, 3>]| {
        let peak = u.iter().map(|u| u.amax()).fold(0.0, f64::max);
        u.windows(3).map(|w| (w[0] - w[1] * 2.0 + w[2]).amax()).fold(0.0, f64::max) / peak
    };
    for h in [0.0005, 0.00025, 0.000125] {
        let z: Vec<SVector<f64, 3>> = (0..=((0.3 / h) as usize)).map(|k| at(k as f64 * h)).collect();
        let x0 = initial_state_at_rest(&robot, &z[0], &guess).unwrap();
        let rough = roughness(&run_preview(&robot, h, 2, &z, &x0, None).unwrap().u);
        println!("h = {h}, from positions: second differences {rough:.3e} of the peak");
        assert!(rough < 1e-3, "h = {h}: second differences {rough:.3e} of the peak");
    }
    let h = 0.000125;
    let step = PolynomialStep::new(0.02, 0.2, 6);
    let z0 = at(0.0);
    let x0 = initial_state_at_rest(&robot, &z0, &guess).unwrap();
    for order in [2, default_order(h)] {
        let p = Preview::new(robot.clone(), h, order, x0, z0, 0.0, None).unwrap().preview();
        let mut solver = Preview::new(robot.clone(), h, order, x0, z0, -(p as f64) * h, Some(p)).unwrap();
        let u: Vec<SVector<f64, 3>> =
            (1..=((0.3 / h) as usize) + 2 * p).map(|k| solver.step_by(&(Vector3::new(0.0, 1.0, 0.5) * step.sample_move(k - 1, h))).unwrap().u).collect();
        let rough = roughness(&u);
        println!("h = {h}, BDF {order}, from moves: second differences {rough:.3e} of the peak");
        assert!(rough < 1e-3, "h = {h}, BDF {order}: second differences {rough:.3e} of the peak");
    }
}

/// The reference may be given in any frame (its first sample names it): the
/// look-ahead solves the arm's rest at each sample ahead for the tool's pose
/// there, not at the reference's numbers. Offsets from a point 10 to 30 cm
/// away give the arm positions of the absolute reference, and its torques
/// to the positions' rounding (measured 6.4e-5 of the peak apart, where the
/// torque's second differences are 2.6e-4 of it); taken as poses, the rest
/// solve started 7 rad away and failed.
#[test]
fn the_preview_takes_its_reference_in_any_frame() {
    use flexdae_inversion::run_preview;
    let robot = Spatial3r::nominal();
    let guess = guess();
    let at = twenty_mm_move(&robot, &guess);
    let z: Vec<SVector<f64, 3>> = (0..=400).map(|k| at(k as f64 * H)).collect();
    let origin = z[0] + Vector3::new(0.1, 0.2, 0.3);
    let offsets: Vec<SVector<f64, 3>> = z.iter().map(|v| v - origin).collect();
    let x0 = flexdae_solver::initial_state_at_rest(&robot, &z[0], &guess).unwrap();
    let absolute = run_preview(&robot, H, 4, &z, &x0, None).unwrap();
    let relative = run_preview(&robot, H, 4, &offsets, &x0, None).unwrap_or_else(|e| panic!("{e}"));
    let peak = absolute.u.iter().map(|u| u.amax()).fold(0.0, f64::max);
    let apart = absolute.u.iter().zip(&relative.u).map(|(a, b)| (a - b).amax()).fold(0.0, f64::max);
    let moved = absolute.states.iter().zip(&relative.states).map(|(a, b)| (a.q_a - b.q_a).amax()).fold(0.0, f64::max);
    println!("offsets against absolute: positions {moved:.3e} rad apart, torques {:.3e} of the peak", apart / peak);
    assert!(absolute.u.len() == relative.u.len() && moved < 1e-9 && apart < 1e-3 * peak, "{moved} rad, {apart} N m of {peak}");
}
