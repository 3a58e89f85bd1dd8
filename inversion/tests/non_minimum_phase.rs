//! spatial3r and the industrial 6-axis robot are not minimum phase: the
//! causal feedforward diverges on a path that the noncausal one inverts, and
//! the plant driven by the noncausal torques follows the path.

mod support;

use flexdae_inversion::boundary::BoundaryError;
use flexdae_inversion::{
    NoncausalError, NoncausalOptions, SampledReference, resolved_order, solve_noncausal, solve_noncausal_falling_back, solve_noncausal_reporting,
};
use flexdae_model::{Model, State};
use flexdae_sim::profile::{Motion, PolynomialStep};
use flexdae_solver::{Options, initial_state_at_rest, solve_trajectory};
use flexdae_spatial3r::Spatial3r;
use nalgebra::{SVector, Vector3};
use support::{actuated_at, closed_loop_errors};

const H: f64 = 0.0005;

/// A 20 mm move of the tool along y and z in 0.2 s (C^6), held for 0.1 s.
fn reference(robot: &Spatial3r, guess: &SVector<f64, 8>) -> (Vec<SVector<f64, 3>>, impl Fn(f64) -> Vector3<f64>) {
    let start = robot.output(guess);
    let at = move |t: f64| start + twenty_mm_offset(t);
    ((0..=600).map(|k| at(k as f64 * H)).collect(), at)
}

/// Where [`reference`]'s move is at `t`, from its start.
fn twenty_mm_offset(t: f64) -> Vector3<f64> {
    Vector3::new(0.0, 1.0, 0.5) * PolynomialStep::new(0.02, 0.2, 6).at(t)[0]
}

fn guess() -> SVector<f64, 8> {
    actuated_at::<Spatial3r, 8, 3>(0.3)
}

#[test]
fn the_noncausal_feedforward_inverts_what_the_causal_one_cannot() {
    let robot = Spatial3r::nominal();
    let guess = guess();
    let (z, path) = reference(&robot, &guess);
    let x0: State<8, 3> = initial_state_at_rest(&robot, &z[0], &guess).unwrap();
    let causal = solve_trajectory(robot.clone(), H, 4, x0, 0.0, &z, Options::default());
    let failed_at = causal.as_ref().map_or_else(|e| e.step_error().map_or(f64::NAN, |s| s.time()), |_| f64::INFINITY);
    assert!(failed_at < 0.3, "the causal feedforward was expected to diverge (failed at {failed_at})");

    let mut steps = Vec::new();
    let solution =
        solve_noncausal_reporting(&robot, H, 4, SampledReference::absolute(&z), &guess, &NoncausalOptions::default(), &mut |k, step| steps.push((k, step)))
            .unwrap();
    // one report an iteration, the last one's step the solution's
    assert_eq!(steps.iter().map(|s| s.0).collect::<Vec<_>>(), (1..=solution.iterations).collect::<Vec<_>>());
    assert_eq!(steps.last().map(|s| s.1), Some(solution.last_step));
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

    let worst = closed_loop_errors(&robot, H, solution.t[0], &solution.u, &solution.states, path).amax();
    println!("closed-loop path error of the plant: {worst:.3e} m");
    assert!(worst < 1e-6, "path error {worst:.3e} m");
}

/// A 10 mm move of the 6-axis robot in a tilted direction in 0.2 s (C^6),
/// tool orientation held, sampled at `h` for `seconds`.
fn industrial_move(
    robot: &flexdae_industrial6::Industrial6,
    h: f64,
    seconds: f64,
) -> (SVector<f64, 12>, Vec<SVector<f64, 6>>, impl Fn(f64) -> SVector<f64, 6>) {
    industrial_move_from(robot, actuated_at::<flexdae_industrial6::Industrial6, 12, 6>(0.3), h, seconds)
}

/// The same move from the arm at `guess`.
fn industrial_move_from(
    robot: &flexdae_industrial6::Industrial6,
    guess: SVector<f64, 12>,
    h: f64,
    seconds: f64,
) -> (SVector<f64, 12>, Vec<SVector<f64, 6>>, impl Fn(f64) -> SVector<f64, 6>) {
    let start = robot.output(&guess);
    let step = PolynomialStep::new(0.01, 0.2, 6);
    let direction = SVector::<f64, 6>::from([0.6, 0.5, 0.62, 0.0, 0.0, 0.0]);
    let at = move |t: f64| start + direction * step.at(t)[0];
    let z = (0..=(seconds / h).round() as usize).map(|k| at(k as f64 * h)).collect();
    (guess, z, at)
}

/// The 6-axis robot: the plant must stay within 1 um and 1 urad.
#[test]
fn the_industrial_robot_follows_a_move_it_cannot_follow_causally() {
    use flexdae_industrial6::Industrial6;
    let robot = Industrial6::nominal();
    let (guess, z, at) = industrial_move(&robot, H, 0.25);
    let x0 = initial_state_at_rest(&robot, &z[0], &guess).unwrap();
    let causal = solve_trajectory(robot.clone(), H, 4, x0, 0.0, &z, Options::default());
    assert!(causal.is_err_and(|e| e.step_error().is_some()), "the causal BDF 4 feedforward was expected to diverge");
    let options = NoncausalOptions { post_actuation: Some(0.05), ..NoncausalOptions::default() };
    let solution = solve_noncausal(&robot, H, 4, &z, &guess, &options).unwrap();
    println!(
        "noncausal: T_pre {:.4} s, unstable rates {:?} 1/s, {} iterations, residual {:.3e}",
        solution.pre_actuation, solution.unstable_rates, solution.iterations, solution.max_constraint_residual
    );
    assert!(solution.pre_actuation > 0.0 && solution.max_constraint_residual < 1e-12);
    let errors = closed_loop_errors(&robot, H, solution.t[0], &solution.u, &solution.states, at);
    let (position, orientation) = (errors.fixed_rows::<3>(0).amax(), errors.fixed_rows::<3>(3).amax());
    println!("closed-loop plant: path error {position:.3e} m, orientation error {orientation:.3e} rad");
    assert!(position < 1e-6 && orientation < 1e-6, "{position:.3e} m, {orientation:.3e} rad");
}

/// At h = 1 ms BDF 4 turns a decaying internal mode of the 6-axis robot (at
/// 130 Hz) into a growing one: the solve is refused with the mode named, the
/// A-stable BDF 2 is the order chosen instead, and the plant follows its torques.
#[test]
fn an_order_that_makes_a_decaying_mode_grow_is_refused_and_bdf2_taken() {
    use flexdae_industrial6::Industrial6;
    let (robot, h) = (Industrial6::nominal(), 0.001);
    let (guess, z, at) = industrial_move(&robot, h, 0.25);
    let options = NoncausalOptions { post_actuation: Some(0.05), ..NoncausalOptions::default() };
    let refused = solve_noncausal(&robot, h, 4, &z, &guess, &options).unwrap_err();
    let NoncausalError::Boundary(BoundaryError::Unresolved { order: 4, frequencies_hz, .. }) = &refused else { panic!("{refused}") };
    println!("{refused}");
    assert!(frequencies_hz.iter().all(|f| *f > 10.0 && *f < 500.0), "{frequencies_hz:?}");
    let x0 = initial_state_at_rest(&robot, &z[0], &guess).unwrap();
    let (order, passed_over) = resolved_order(&robot, h, 4, &x0).unwrap();
    assert_eq!((order, passed_over.as_ref()), (2, Some(&BoundaryError::Unresolved { order: 4, h, frequencies_hz: frequencies_hz.clone() })));
    let solution = solve_noncausal(&robot, h, order, &z, &guess, &options).unwrap();
    let errors = closed_loop_errors(&robot, h, solution.t[0], &solution.u, &solution.states, at);
    let (position, orientation) = (errors.fixed_rows::<3>(0).amax(), errors.fixed_rows::<3>(3).amax());
    println!("BDF 2 at 1 ms, T_pre {:.4} s: path error {position:.3e} m, orientation error {orientation:.3e} rad", solution.pre_actuation);
    assert!(position < 1e-5 && orientation < 1e-5, "{position:.3e} m, {orientation:.3e} rad");
}

/// With its motors at (-0.91, -0.40, 0.53, 0.51, 1.05, -0.19) rad the
/// 6-axis robot is minimum phase, but BDF 4 at 0.5 ms makes a decaying
/// internal mode grow: named before a causal solve, which at BDF 4 indeed
/// fails on the move (its Newton iteration at a tiny residual), and not at
/// BDF 2, which follows it.
#[test]
fn a_causal_order_that_makes_a_decaying_mode_grow_is_named_before_the_solve() {
    use flexdae_industrial6::Industrial6;
    use flexdae_inversion::grown_decaying_modes;
    let robot = Industrial6::nominal();
    let motors = [-0.91, -0.40, 0.53, 0.51, 1.05, -0.19];
    let guess = SVector::from_fn(|k, _| Industrial6::INFO.motors.iter().position(|m| *m == Industrial6::INFO.dofs[k]).map_or(0.0, |j| motors[j]));
    let (guess, z, _) = industrial_move_from(&robot, guess, H, 0.3);
    let x0 = initial_state_at_rest(&robot, &z[0], &guess).unwrap();
    let poles = flexdae_solver::zero_dynamics::zero_dynamics(&robot, &x0, &SVector::zeros()).unwrap();
    assert!(poles.iter().all(|p| p.re < 0.0), "minimum phase: {poles:?}");
    let Some(BoundaryError::Unresolved { order: 4, frequencies_hz, .. }) = grown_decaying_modes(&robot, H, 4, &x0) else { panic!("BDF 4 at 0.5 ms") };
    println!("BDF 4 makes the modes at {frequencies_hz:?} Hz grow");
    assert_eq!(grown_decaying_modes(&robot, H, 2, &x0), None);
    let causal = |order| solve_trajectory(robot.clone(), H, order, x0, 0.0, &z, Options::default());
    assert!(causal(4).is_err_and(|e| e.step_error().is_some()), "the causal BDF 4 feedforward was expected to fail");
    assert!(causal(2).is_ok());
}

/// With its motors at (0.04, 0.31, 0, 0.36, -0.09, -0.49) rad the 6-axis
/// robot's one unstable pair of zeros, +486.6 +- 1971.4i 1/s (`|h s|` = 1.02 at
/// 0.5 ms), is one BDF 2 does not resolve: its root keeps less than half of
/// the zero's growth. Taken as its root lies (outside the unit circle), the
/// window solves, with pre-actuation from the BDF's rate (169.5 1/s), and
/// the plant follows its torques. (BDF 2 refused it before; BDF 4, which
/// amplifies near the imaginary axis, resolves it.)
#[test]
fn bdf_2_inverts_an_unstable_zero_it_does_not_resolve() {
    use flexdae_industrial6::Industrial6;
    let robot = Industrial6::nominal();
    let motors = [0.04, 0.31, 0.0, 0.36, -0.09, -0.49];
    let guess = SVector::from_fn(|k, _| Industrial6::INFO.motors.iter().position(|m| *m == Industrial6::INFO.dofs[k]).map_or(0.0, |j| motors[j]));
    let (guess, z, at) = industrial_move_from(&robot, guess, H, 0.25);
    let x0 = initial_state_at_rest(&robot, &z[0], &guess).unwrap();
    let poles = flexdae_solver::zero_dynamics::zero_dynamics(&robot, &x0, &SVector::zeros()).unwrap();
    let unstable: Vec<_> = poles.iter().filter(|p| p.re > 0.0).collect();
    assert!(unstable.len() == 2 && unstable.iter().all(|p| (p.re - 486.6).abs() < 1.0 && ((**p * H).norm() - 1.02).abs() < 0.01), "{unstable:?}");
    let options = NoncausalOptions { post_actuation: Some(0.05), ..NoncausalOptions::default() };
    let solution = solve_noncausal(&robot, H, 2, &z, &guess, &options).unwrap();
    println!("unstable rates {:?} 1/s, T_pre {:.4} s, {} iterations", solution.unstable_rates, solution.pre_actuation, solution.iterations);
    assert!(solution.unstable_rates.len() == 2 && solution.unstable_rates.iter().all(|r| *r > 0.0 && *r < 0.5 * 486.6), "{:?}", solution.unstable_rates);
    let errors = closed_loop_errors(&robot, H, solution.t[0], &solution.u, &solution.states, at);
    let (position, orientation) = (errors.fixed_rows::<3>(0).amax(), errors.fixed_rows::<3>(3).amax());
    println!("closed-loop plant: path error {position:.3e} m, orientation error {orientation:.3e} rad");
    assert!(position < 1e-5 && orientation < 1e-5, "{position:.3e} m, {orientation:.3e} rad");
}

/// Where BDF 4's window solves, the solve that may fall back to BDF 2 gives
/// BDF 4's solution bit for bit and says it did not fall back. (The fall-back
/// itself was tried on robots not in the repository: see the README.)
#[test]
fn the_fall_back_to_bdf_2_is_taken_only_for_a_singular_window() {
    let robot = Spatial3r::nominal();
    let guess = guess();
    let (z, _) = reference(&robot, &guess);
    let options = NoncausalOptions::default();
    let direct = solve_noncausal(&robot, H, 4, &z, &guess, &options).unwrap();
    let (solution, fell_back) = solve_noncausal_falling_back(&robot, H, 4, true, SampledReference::absolute(&z), &guess, &options, &mut |_, _| {}).unwrap();
    assert!(fell_back.is_none());
    assert_eq!(solution.u, direct.u);
    assert_eq!(solution.states, direct.states);
}

/// The noncausal torque is smooth at a controller's sample times: the
/// window's BDF differences read the moves between samples and its output
/// errors sum the tool's moves, like the causal step. Second differences
/// over the peak on the 20 mm move at BDF 2, measured: 2.6e-4 at 0.5 ms,
/// 1.4e-4 at 0.25 ms (2.1e-3 in absolute positions), 9.2e-4 at 0.125 ms
/// (1.8e-2). At BDF 4 the tool's 1.9 m from the base shows: 1.8e-3 at
/// 0.25 ms and 1.6e-2 at 0.125 ms, against 1.0e-4 and 1.0e-3 from offsets
/// from the move's start ([`SampledReference`]), which solve the same
/// positions to 5e-15.
#[test]
fn the_noncausal_torque_is_smooth() {
    let robot = Spatial3r::nominal();
    let guess = guess();
    let (_, at) = reference(&robot, &guess);
    let roughness = |u: &[SVector<f64, 3>]| {
        let peak = u.iter().map(|u| u.amax()).fold(0.0, f64::max);
        u.windows(3).map(|w| (w[0] - w[1] * 2.0 + w[2]).amax()).fold(0.0, f64::max) / peak
    };
    for h in [0.0005, 0.00025] {
        let z: Vec<SVector<f64, 3>> = (0..=((0.3 / h) as usize)).map(|k| at(k as f64 * h)).collect();
        let rough = roughness(&solve_noncausal(&robot, h, 2, &z, &guess, &NoncausalOptions::default()).unwrap().u);
        assert!(rough < 1e-3, "h = {h}: second differences {rough:.3e} of the peak");
    }
    let h = 0.00025;
    let (start, z) = (at(0.0), (0..=((0.3 / h) as usize)).map(|k| at(k as f64 * h)).collect::<Vec<_>>());
    let offsets: Vec<SVector<f64, 3>> = (0..z.len()).map(|k| twenty_mm_offset(k as f64 * h)).collect();
    let solve = |reference| solve_noncausal_reporting(&robot, h, 4, reference, &guess, &NoncausalOptions::default(), &mut |_, _| {}).unwrap();
    let (absolute, offset) = (solve(SampledReference::absolute(&z)), solve(SampledReference { origin: start, offsets: &offsets }));
    let apart = absolute.states.iter().zip(&offset.states).map(|(a, b)| (a.q_a - b.q_a).amax()).fold(0.0, f64::max);
    assert!(apart < 1e-12, "the offsets' positions are {apart:.3e} from the absolute reference's");
    let (from_absolute, from_offsets) = (roughness(&absolute.u), roughness(&offset.u));
    println!("BDF 4 at h = {h}: second differences {from_absolute:.3e} of the peak from positions, {from_offsets:.3e} from offsets");
    assert!(from_offsets < 1e-3 && from_offsets < 0.25 * from_absolute, "{from_offsets:.3e} from offsets, {from_absolute:.3e} from positions");
}
