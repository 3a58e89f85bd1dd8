//! Zero dynamics that change along the path. spatial3r with its shoulder at
//! -1.2 rad and its elbow from -0.3 to -1.0 rad and back passes near a
//! configuration where the decoupling is singular (smallest singular value
//! 3.5e-5 at -1.0 rad), and on the way its unstable zero (+67 1/s at the
//! start) meets its mirror at the origin and turns into an undamped pair
//! (`flexdae analyze`: +17.8 1/s at -0.7 rad, +10.8 at -0.75, -0.0 +- 7.5i
//! at -0.8). Neither the noncausal window, whose split into a stable
//! and an unstable part is the ends', nor the preview solver, which pins as
//! many unstable roots over its look-ahead as the start has, can follow it;
//! both say why, as the noncausal solve does when the ends differ.

use flexdae_inversion::{NoncausalError, NoncausalOptions, PathCause, PreviewRunError, run_preview, solve_noncausal};
use flexdae_model::Model;
use flexdae_sim::profile::{Motion, PolynomialStep};
use flexdae_solver::initial_state_at_rest;
use flexdae_solver::zero_dynamics::zero_dynamics;
use flexdae_spatial3r::Spatial3r;
use nalgebra::SVector;

const H: f64 = 0.0005;

/// The arm with the motors at 0.3 and -1.2 rad and at `elbow`, the elastic DOFs at 0.
fn arm_at(elbow: f64) -> SVector<f64, 8> {
    let motors = Spatial3r::INFO.motors;
    SVector::from_fn(|k, _| match motors.iter().position(|m| *m == Spatial3r::INFO.dofs[k]) {
        Some(j) => [0.3, -1.2, elbow][j],
        None => 0.0,
    })
}

/// The elbow out to -1.0 rad in 0.2 s and back in 0.2 s (C^6).
fn elbow(t: f64) -> f64 {
    let step = PolynomialStep::new(1.0, 0.2, 6);
    -0.3 - 0.7 * if t <= 0.2 { step.at(t)[0] } else { 1.0 - step.at(t - 0.2)[0] }
}

/// The tool along that move, 0.4 s sampled at `H`.
fn reference(robot: &Spatial3r) -> Vec<SVector<f64, 3>> {
    (0..=800).map(|k| robot.output(&arm_at(elbow(k as f64 * H)))).collect()
}

/// The noncausal solve stops before anything else and names the time where
/// the unstable root has gone; there the continuous zero dynamics
/// (`zero_dynamics`, no BDF) have no unstable pole, and at the check before
/// it (16 samples earlier) the start's one. (Before, Newton reported a
/// singular matrix at the window's end, t = 1.4 s.)
#[test]
fn the_noncausal_solve_names_where_the_unstable_zero_is_lost() {
    let robot = Spatial3r::nominal();
    let z = reference(&robot);
    let error = solve_noncausal(&robot, H, 4, &z, &arm_at(-0.3), &NoncausalOptions::default()).unwrap_err();
    println!("{error}");
    let NoncausalError::AlongPath { t, cause: PathCause::UnstableCount { start: 1, here: 0, .. } } = &error else { panic!("{error}") };
    let unstable_poles = |k: usize| {
        let x = initial_state_at_rest(&robot, &z[k], &arm_at(elbow(k as f64 * H))).unwrap();
        zero_dynamics(&robot, &x, &SVector::zeros()).unwrap().iter().filter(|p| p.re > 0.0).count()
    };
    let k = (t / H).round() as usize;
    assert!(*t > 0.0 && *t < 0.2, "t = {t}");
    assert_eq!((unstable_poles(0), unstable_poles(k - 16), unstable_poles(k)), (1, 1, 0));
}

/// The elbow out only, to -1.0 rad in 0.2 s: the end's rest state has lost
/// the unstable zero, and the solve refuses before building the window,
/// naming the first rest state on the path without it; there the continuous
/// zero dynamics have no unstable pole, and 16 samples earlier one, the
/// zero the error names (to 1e-6: each BDF root maps back to its zero).
#[test]
fn different_counts_at_the_ends_name_where_the_count_changes() {
    let robot = Spatial3r::nominal();
    let z: Vec<SVector<f64, 3>> = reference(&robot).into_iter().take(401).collect();
    let error = solve_noncausal(&robot, H, 4, &z, &arm_at(-0.3), &NoncausalOptions::default()).unwrap_err();
    println!("{error}");
    let NoncausalError::UnstableCount { start: 1, end: 0, crossing: Some(crossing) } = &error else { panic!("{error}") };
    let unstable_poles = |k: usize| {
        let x = initial_state_at_rest(&robot, &z[k], &arm_at(elbow(k as f64 * H))).unwrap();
        zero_dynamics(&robot, &x, &SVector::zeros()).unwrap().into_iter().filter(|p| p.re > 0.0).collect::<Vec<_>>()
    };
    let k = (crossing.t / H).round() as usize;
    assert!(crossing.here == 0 && crossing.t > 0.0 && crossing.t < 0.2 && crossing.hs < 1.0, "{crossing:?}");
    let (before, there) = (unstable_poles(k - 16), unstable_poles(k));
    assert!(before.len() == 1 && there.is_empty() && (before[0] - crossing.zero).norm() < 1e-6 * before[0].norm(), "{before:?} -> {there:?}");
    assert!(error.to_string().contains("a rest-to-rest stable inversion does not exist"), "{error}");
}

/// The preview solver's step fails when its look-ahead (P = 277 samples for
/// the +67 1/s zero) reaches the configurations where the zero is lost,
/// before the tool moves (its linearisation along the look-ahead fails
/// there; with the start's alone it went on to t = 0.05 s): the message
/// gives the unstable pole at the start and none at rest at the newest
/// reference sample the step was given (checked here independently at that
/// sample).
#[test]
fn a_failed_preview_step_names_the_zero_dynamics_its_look_ahead_reached() {
    let robot = Spatial3r::nominal();
    let z = reference(&robot);
    let x0 = initial_state_at_rest(&robot, &z[0], &arm_at(-0.3)).unwrap();
    let Err(PreviewRunError::Step { partial, error }) = run_preview(&robot, H, 4, &z, &x0, None) else { panic!("the preview was expected to fail") };
    let message = flexdae::ffw::preview_failure(&robot, &x0, (&z, H), &partial, &error);
    println!("{message}");
    // the failed step's sample is one past the last solved (which may lie before 0)
    let newest = ((partial.t.last().unwrap() / H).round() + 1.0 + partial.preview as f64) as usize;
    let ahead = initial_state_at_rest(&robot, &z[newest], &arm_at(elbow(newest as f64 * H))).unwrap();
    let unstable = |x| zero_dynamics(&robot, x, &SVector::zeros()).unwrap().into_iter().filter(|p| p.re > 0.0).collect::<Vec<_>>();
    let (start, there) = (unstable(&x0), unstable(&ahead));
    assert!(start.len() == 1 && there.is_empty(), "{start:?} -> {there:?}");
    let expected =
        format!("poles [{:+.1}] 1/s at the start, [] 1/s at rest at the newest reference sample it was given (t = {:.4} s)", start[0].re, newest as f64 * H);
    assert!(message.starts_with(&format!("preview: {error}")) && message.contains(&expected), "{message}");
}

/// A failed window on a path that passes near a singular decoupling says
/// where: on the elbow move, at most its value at the turn (-1.0 rad, t =
/// 0.2 s, computed here by `decoupling` at that rest state), far below the
/// start's.
#[test]
fn a_failed_window_names_where_the_decoupling_is_nearly_singular() {
    use flexdae::ffw::{closest_to_singular_decoupling, noncausal_failure};
    use flexdae_sim::analysis::decoupling;
    let robot = Spatial3r::nominal();
    let z = reference(&robot);
    let x0 = initial_state_at_rest(&robot, &z[0], &arm_at(-0.3)).unwrap();
    let (t, smallest) = closest_to_singular_decoupling(&robot, &x0, &z, H).unwrap();
    let smallest_at =
        |k: usize, guess| *decoupling(&robot, &initial_state_at_rest(&robot, &z[k], &guess).unwrap()).unwrap().unscaled_singular_values.last().unwrap();
    let (at_start, at_turn) = (smallest_at(0, arm_at(-0.3)), smallest_at(400, arm_at(-1.0)));
    println!("smallest decoupling singular value {smallest:.2e} at t = {t} s; {at_turn:.2e} at the turn, {at_start:.2e} at the start");
    assert!(smallest <= at_turn * (1.0 + 1e-9) && at_turn < 1e-2 * at_start && t > 0.1 && t < 0.3, "{smallest:e} at {t}");
    let message = noncausal_failure(&robot, &x0, (&z, H), (4, true), &NoncausalError::Singular { t: 1.4 });
    let expected =
        format!("; the path passes near a singular decoupling at t = {t:.4} s (smallest singular value {smallest:.1e}, {at_start:.1e} at the start)");
    assert!(message.starts_with("noncausal: singular Newton matrix of the window near t = 1.400000 s") && message.contains(&expected), "{message}");
}

/// A path that passes near a singular configuration: `demo-industrial`'s
/// 50 mm circle from industrial6's axes at (-0.78, -0.76, -0.20, 1.45, 0.81,
/// 1.12) rad, found in a sweep of random circles, takes the tool within some
/// 7 mm of the base axis. Newton over the window diverges (its first steps
/// 2 rad); the failure names axis 1 and its speed there, not the window's
/// end where the matrix went singular. Measured: at t = 0.765 s, 55.9 rad/s,
/// 13 times its median (at 1 ms; at 0.5 ms 62.0 rad/s, 15 times).
#[test]
fn a_path_near_a_singular_configuration_is_named_with_its_fast_motor() {
    use flexdae_industrial6::Industrial6;
    use flexdae_sim::inversion_experiment::{InversionExperiment, setup};
    use flexdae_sim::run::sample_outputs;
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments/industrial.yaml");
    let mut experiment = InversionExperiment::load(&file).unwrap();
    experiment.initial_configuration = vec![-0.78, 0.0, 0.0, -0.76, 0.0, 0.0, -0.20, 0.0, 0.0, 1.45, 0.81, 1.12];
    experiment.h = 0.001;
    let robot = Industrial6::nominal();
    let (guess, path, map) = setup(&experiment, &robot).unwrap();
    let z = sample_outputs(&path, &map, experiment.h, ((path.duration() + experiment.settle_time) / experiment.h).ceil() as usize);
    let options = NoncausalOptions { post_actuation: Some(0.05), ..NoncausalOptions::default() };
    let error = solve_noncausal(&robot, experiment.h, 2, &z, &guess, &options).unwrap_err();
    println!("{error}");
    let NoncausalError::AlongPath { t, cause: PathCause::FastMotion { motor: 0, speed, ratio } } = &error else { panic!("{error}") };
    // 13 times measured, against the detector's threshold of 10
    assert!((0.7..0.85).contains(t) && *speed > 30.0 && *ratio > 11.0, "{error}");
}

/// The preview follows the arm's linearisation along the path. On this
/// 50 mm industrial6 circle (axes at -0.34, 0.87, 0.87, 0.98, -0.73, 0.69
/// rad, from a sweep of random circles; unstable pair of 576 1/s at the
/// start) the preview that kept the start's linearisation let its motion run
/// away and stopped at t = 0.76 s; along the path its torque stays within
/// some 1 N m of the offline solution's (measured 1.02 N m of 6637 N m), and
/// under the motor PID (`flexdae demo-industrial`) it tracks to 1.1e-4 mm
/// (3e-6 mm with the look-ahead of a decay of 1e6).
#[test]
fn the_preview_follows_an_industrial_circle_whose_configuration_moves_far() {
    use flexdae_industrial6::Industrial6;
    use flexdae_sim::inversion_experiment::{InversionExperiment, setup};
    use flexdae_sim::run::sample_outputs;
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments/industrial.yaml");
    let mut experiment = InversionExperiment::load(&file).unwrap();
    experiment.initial_configuration = vec![-0.34, 0.0, 0.0, 0.87, 0.0, 0.0, 0.87, 0.0, 0.0, 0.98, -0.73, 0.69];
    let robot = Industrial6::nominal();
    let (guess, path, map) = setup(&experiment, &robot).unwrap();
    let h = experiment.h;
    let z = sample_outputs(&path, &map, h, ((path.duration() + experiment.settle_time) / h).ceil() as usize);
    let offline = solve_noncausal(&robot, h, 4, &z, &guess, &NoncausalOptions::default()).unwrap();
    let preview = run_preview(&robot, h, 4, &z, &offline.states[0], None).unwrap_or_else(|e| panic!("{e}"));
    let at = |t: f64| offline.t.iter().position(|s| (s - t).abs() < 0.25 * h);
    let worst = preview.t.iter().zip(&preview.u).filter_map(|(t, u)| Some((u - offline.u[at(*t)?]).amax())).fold(0.0, f64::max);
    let peak = offline.u.iter().map(|u| u.amax()).fold(0.0, f64::max);
    println!("preview {} samples: torque within {worst:.3} N m of the offline solution's (peak {peak:.0} N m)", preview.preview);
    assert!(worst < 5.0, "{worst} N m");
}
