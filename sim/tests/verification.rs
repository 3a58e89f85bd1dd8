//! The feedforward verified against independent references: the output
//! constraint, convergence order under step refinement, the analytic
//! (flatness) inverse of a flexible-joint robot, and failure handling.

use flexdae_model::{Model, State};
use flexdae_planar5dof::Planar5dof;
use flexdae_planar5dof_fj::Planar5dofFj;
use flexdae_sim::analysis::{frequency_hz, zero_dynamics};
use flexdae_sim::hold::Hold;
use flexdae_sim::path::{CirclePath, OutputMap};
use flexdae_sim::plant::Accuracy;
use flexdae_sim::profile::{Motion, PolynomialStep, SnapProfile};
use flexdae_sim::run::{LoopSetup, closed_loop, dae_references, dae_references_with, sample_outputs};
use flexdae_solver::{Feedforward, Options, Startup, StepError, initial_state_at_rest};
use nalgebra::{SMatrix, SVector, Vector3};

const TURN: f64 = 2.0 * std::f64::consts::PI;

fn start_configuration() -> SVector<f64, 3> {
    Vector3::new(0.0, 0.3, 0.0)
}

/// The paper's circle through the tool point of the start configuration.
fn circle(angle: impl Motion + Send + Sync + 'static) -> CirclePath {
    let start = Planar5dof::nominal().tool_pose(&start_configuration()).0;
    CirclePath::through(start, Vector3::new(-1.0, 0.0, 0.0), Vector3::new(0.0, 0.0, 1.0), 0.025, angle)
}

fn paper_circle() -> CirclePath {
    circle(SnapProfile::new(TURN, 20.0, 600.0, 1.0 / 30.0).unwrap())
}

fn output_map() -> OutputMap<2> {
    let robot = Planar5dof::nominal();
    OutputMap::new(Planar5dof::INFO.outputs, &robot.output(&start_configuration()))
}

/// Open-loop maximum path error of the order-`k` feedforward at sample time `h`.
fn open_loop_error(path: &CirclePath, h: f64, order: usize, hold: Hold, startup: Startup) -> f64 {
    let map = output_map();
    let motion_end = path.duration();
    let z = sample_outputs(path, &map, h, (motion_end / h).ceil() as usize + 4);
    let guess = start_configuration();
    let (refs, _) = dae_references(Planar5dof::nominal(), &z, h, order, startup, hold, &guess).unwrap();
    let setup = LoopSetup { h, pid: None, motion_end, points: 2, accuracy: Accuracy::default(), start: 0.0 };
    closed_loop(Planar5dof::nominal(), &guess, path, &map, &refs, &setup).unwrap().max_path_error_motion
}

#[test]
fn the_solution_meets_the_output_constraint_at_every_step() {
    let path = paper_circle();
    let map = output_map();
    for (h, order) in [(0.0005, 1), (0.0005, 4), (0.001, 6)] {
        let z = sample_outputs(&path, &map, h, (path.duration() / h) as usize);
        let (refs, states) = dae_references(Planar5dof::nominal(), &z, h, order, Startup::AtRest, Hold::Sample, &start_configuration()).unwrap();
        assert_eq!(states.len(), z.len());
        // the Newton tolerance is 1e-12 rad on positions of order 1, times the arm's 2.2 m reach
        assert!(refs.max_constraint_residual < 1e-11, "h={h} k={order}: residual {:.3e}", refs.max_constraint_residual);
        assert!(refs.mean_iterations <= 3.5, "h={h} k={order}: {} iterations per step", refs.mean_iterations);
    }
}

/// On a reference whose first four derivatives are continuous, the open-loop
/// path error falls at the BDF order (the corrected hold is fourth order).
#[test]
fn open_loop_error_converges_at_the_bdf_order() {
    let path = circle(PolynomialStep::new(TURN, 0.4, 4));
    let steps = [0.002, 0.001, 0.0005];
    for order in 1..=4 {
        let errors: Vec<f64> = steps.iter().map(|&h| open_loop_error(&path, h, order, Hold::Corrected, Startup::AtRest)).collect();
        let observed = (errors[1] / errors[2]).log2();
        println!("BDF {order}: errors {errors:?} m, observed order {observed:.2}");
        assert!((observed - order as f64).abs() < 0.5, "BDF {order}: observed order {observed:.2} ({errors:?})");
    }
}

#[test]
fn the_rest_history_beats_an_order_ramp_up() {
    let path = paper_circle();
    let at_rest = open_loop_error(&path, 0.0005, 4, Hold::Corrected, Startup::AtRest);
    let ramp_up = open_loop_error(&path, 0.0005, 4, Hold::Corrected, Startup::RampUp);
    println!("BDF 4 open loop: at rest {:.3e} mm, ramp-up {:.3e} mm", at_rest * 1e3, ramp_up * 1e3);
    assert!(ramp_up > 10.0 * at_rest, "at rest {at_rest:.3e}, ramp-up {ramp_up:.3e}");
}

/// The flexible-joint twin without dampers is differentially flat (Section IV):
/// `q_a` follows from `Z` and its derivatives by inverse kinematics, then
/// `q_m = q_a + T / k` and `u = J_m q_m'' + T` with `T = M_a a - c - g`. The
/// DAE solution must agree to its discretisation accuracy.
struct Flat {
    robot: Planar5dofFj,
    stiffness: SVector<f64, 2>,
    motor_inertia: SVector<f64, 2>,
}

impl Flat {
    fn new() -> Self {
        let info = Planar5dofFj::INFO;
        let mut p = info.nominal_parameters.to_vec();
        for (i, name) in info.parameter_names.iter().enumerate() {
            if name.ends_with(".damping") {
                p[i] = 0.0;
            }
        }
        let value = |n: &str| p[info.parameter_index(n).unwrap()];
        let stiffness = SVector::from([value("rb1.joint.ry.stiffness"), value("rb2.joint.ry.stiffness")]);
        let motor_inertia = SVector::from([value("rb1.joint.ry.motor.inertia"), value("rb2.joint.ry.motor.inertia")]);
        Self { robot: Planar5dofFj::from_parameters(&p).unwrap(), stiffness, motor_inertia }
    }

    /// `q, q', .., q''''` from the outputs and their derivatives.
    fn arm_motion(&self, z: &[SVector<f64, 2>; 5], guess: SVector<f64, 2>) -> [SVector<f64, 2>; 5] {
        let r = &self.robot;
        let mut q = guess;
        for _ in 0..30 {
            let step = r.output_jacobian(&q).try_inverse().unwrap() * (r.output(&q) - z[0]);
            q -= step;
            if step.amax() < 1e-15 {
                break;
            }
        }
        let j_inv: SMatrix<f64, 2, 2> = r.output_jacobian(&q).try_inverse().unwrap();
        let zero = SVector::zeros();
        let v = j_inv * z[1];
        let a = j_inv * (z[2] - r.output_derivatives(&q, &v, &zero, &zero, &zero)[1]);
        let jerk = j_inv * (z[3] - r.output_derivatives(&q, &v, &a, &zero, &zero)[2]);
        let snap = j_inv * (z[4] - r.output_derivatives(&q, &v, &a, &jerk, &zero)[3]);
        [q, v, a, jerk, snap]
    }

    fn torque_term(&self, m: &[SVector<f64, 2>; 5]) -> SVector<f64, 2> {
        let r = &self.robot;
        r.mass_matrix(&m[0]) * m[2] - r.coriolis(&m[0], &m[1]) - r.gravity(&m[0])
    }

    /// `u(t)`, with `T''` by central differences in time of the exact `T(t)`.
    fn torque(&self, path: &CirclePath, map: &OutputMap<2>, t: f64, guess: SVector<f64, 2>) -> SVector<f64, 2> {
        let outputs = |t: f64| {
            let p = path.at(t);
            std::array::from_fn(|k| map.outputs(&p[k], k > 0))
        };
        let motion = |t: f64| self.arm_motion(&outputs(t), guess);
        let delta = 2e-4;
        let m = motion(t);
        let torque = self.torque_term(&m);
        let second = (self.torque_term(&motion(t + delta)) - torque * 2.0 + self.torque_term(&motion(t - delta))) / (delta * delta);
        let q_m_acc = m[2] + second.component_div(&self.stiffness);
        self.motor_inertia.component_mul(&q_m_acc) + torque
    }
}

#[test]
fn undamped_flexible_joint_feedforward_matches_the_flat_inverse() {
    let flat = Flat::new();
    // u holds the fourth derivative of q_a, whose own derivatives jump where the
    // reference starts and stops: compare where the BDF history is smooth, from
    // 40 ms after the start to 40 ms before the end
    let path = circle(PolynomialStep::new(TURN, 0.4, 4));
    let map = output_map();
    let guess = SVector::<f64, 2>::new(0.0, 0.3);
    let mut errors = Vec::new();
    for h in [0.004, 0.002, 0.001] {
        let z = sample_outputs(&path, &map, h, (0.4 / h) as usize);
        // positions to rounding: u holds their fourth difference
        let mut options = Options::default();
        options.newton.tolerance = 1e-15;
        let (refs, states) = dae_references_with(flat.robot.clone(), &z, h, 4, options, Hold::Sample, &guess).unwrap();
        let (mut worst, mut scale) = (0.0_f64, 0.0_f64);
        for (k, u) in refs.u.iter().enumerate() {
            let t = k as f64 * h;
            if !(0.04..=0.36).contains(&t) {
                continue;
            }
            let exact = flat.torque(&path, &map, t, states[k].q_a);
            worst = worst.max((u - exact).amax());
            scale = scale.max(exact.amax());
        }
        println!("h = {h}: max |u - u_flat| = {worst:.3e} N m of {scale:.3e} N m");
        errors.push(worst / scale);
    }
    // Without dampers u holds the fourth difference of the positions: rounding
    // in q_a (1e-15) grows like 1/h^4 and meets the truncation error near 1 ms.
    assert!(errors[0] / errors[1] > 8.0, "BDF 4 must gain more than 8x from 4 to 2 ms: {errors:?}");
    assert!(errors[2] < 1e-3, "relative error at 1 ms: {errors:?}");
}

#[test]
fn an_unreachable_reference_fails_with_its_time_and_keeps_the_state() {
    let robot = Planar5dof::nominal();
    let guess = start_configuration();
    let z0 = robot.output(&guess);
    let x0: State<3, 2> = initial_state_at_rest(&robot, &z0, &guess).unwrap();
    let h = 0.0005;
    let mut ffw = Feedforward::new(robot, h, 2, x0, 0.0, Options::default()).unwrap();
    let near = z0 + SVector::from([1e-4, 0.0]);
    ffw.step(&near).unwrap();
    let (time, state) = (ffw.time(), *ffw.state());
    // the arm reaches 2.2 m: 5 m is out of reach
    let error = ffw.step(&SVector::from([5.0, 0.0])).unwrap_err();
    assert!((error.time() - 2.0 * h).abs() < 1e-15, "{error}");
    assert!(matches!(error, StepError::NotConverged { .. } | StepError::Singular { .. }), "{error:?}");
    assert!(error.to_string().contains("t = 0.001000 s"), "{error}");
    assert_eq!((ffw.time(), *ffw.state()), (time, state), "a failed step must not change the solver");
    // and the solver carries on from where it was
    let sample = ffw.step(&(near + SVector::from([1e-4, 0.0]))).unwrap();
    assert!((sample.t - 2.0 * h).abs() < 1e-15);
    let nan = ffw.step(&SVector::from([f64::NAN, 0.0])).unwrap_err();
    assert!(matches!(nan, StepError::NotFinite { what: "reference", .. }), "{nan:?}");
}

#[test]
fn a_reference_out_of_reach_has_no_rest_state() {
    let robot = Planar5dof::nominal();
    let error = initial_state_at_rest(&robot, &SVector::from([5.0, 0.0]), &start_configuration()).unwrap_err();
    assert!(error.to_string().contains("within reach"), "{error}");
}

#[test]
fn a_moving_start_under_gravity_enters_the_path_consistently() {
    // planar5dof with gravity switched on at run time (it is a parameter)
    let info = Planar5dof::INFO;
    let mut p = info.nominal_parameters.to_vec();
    p[info.parameter_index("gravity.z").unwrap()] = -9.81;
    let robot = Planar5dof::from_parameters(&p).unwrap();
    let path = paper_circle();
    let map = output_map();
    let (h, t0) = (0.0005, 0.2);
    let at = |t: f64| -> [SVector<f64, 2>; 5] { std::array::from_fn(|k| map.outputs(&path.at(t)[k], k > 0)) };
    let z0 = at(t0);
    assert!(z0[1].norm() > 0.4, "the start must be moving: {}", z0[1].norm());
    let mut ffw = Feedforward::new_moving(robot.clone(), h, 3, &z0, t0, 0.2, &start_configuration(), Options::default()).unwrap();
    let x = *ffw.state();
    assert!((ffw.time() - t0).abs() < 1e-12);
    assert!((robot.output(&x.q_a) - z0[0]).amax() < 1e-11, "position");
    // the tool velocity of the BDF solution matches Z' to discretisation accuracy
    let velocity = robot.output_jacobian(&x.q_a) * x.v_a;
    assert!((velocity - z0[1]).amax() < 1e-4 * z0[1].amax(), "velocity {velocity} vs {}", z0[1]);
    // and the solver carries on along the path, through the deceleration, to rest
    let steps = ((path.duration() - t0) / h) as usize + 40;
    for k in 1..=steps {
        let z = at(t0 + k as f64 * h)[0];
        let sample = ffw.step(&z).unwrap_or_else(|e| panic!("{e}"));
        assert!((robot.output(&sample.state.q_a) - z).amax() < 1e-11);
    }
    // a run-in that is not a multiple of h is refused
    let error = Feedforward::new_moving(robot, h, 3, &z0, t0, 0.20025, &start_configuration(), Options::default()).unwrap_err();
    assert!(error.to_string().contains("not a positive multiple"), "{error}");
}

/// The linear zero-dynamics analysis against the nonlinear feedforward: after
/// the circle, with the tool held still, the feedforward's elastic DOF rings
/// at the zero-dynamics pole. BDF 2 at 0.5 ms damps a 8 Hz mode by about
/// 2e-4 1/s and shifts it by 0.01 %, far below the tolerances.
#[test]
fn the_elastic_dof_rings_at_the_zero_dynamics_pole_after_the_motion() {
    let robot = Planar5dof::nominal();
    let (map, path, h) = (output_map(), paper_circle(), 5e-4);
    let z0 = map.outputs(&path.at(0.0)[0], false);
    let x0 = initial_state_at_rest(&robot, &z0, &start_configuration()).unwrap();
    let pole = zero_dynamics(&robot, &x0, &SVector::zeros()).unwrap()[0];
    let (end, watch) = (path.duration(), 1.5);
    let steps = ((end + watch) / h).round() as usize;
    let z = sample_outputs(&path, &map, h, steps);
    let mut ffw = Feedforward::new(robot, h, 2, x0, 0.0, Options::default()).unwrap();
    let elastic = 2; // rb3's ry, the one unactuated DOF
    let mut ringing = Vec::new();
    for zk in &z[1..] {
        let sample = ffw.step(zk).unwrap();
        if sample.t > end {
            ringing.push((sample.t, sample.state.q_a[elastic] - x0.q_a[elastic]));
        }
    }
    // frequency from the upward zero crossings, decay from the peaks
    let crossings: Vec<f64> =
        ringing.windows(2).filter(|w| w[0].1 < 0.0 && w[1].1 >= 0.0).map(|w| w[0].0 + (w[1].0 - w[0].0) * w[0].1 / (w[0].1 - w[1].1)).collect();
    let periods = (crossings.len() - 1) as f64;
    let frequency = periods / (crossings[crossings.len() - 1] - crossings[0]);
    let peak = |from: f64, to: f64| ringing.iter().filter(|(t, _)| (from..to).contains(t)).map(|(_, q)| q.abs()).fold(0.0, f64::max);
    let period = 1.0 / frequency;
    let (early, late) = (end + 0.2, end + watch - period);
    let decay = (peak(late, late + period) / peak(early, early + period)).ln() / (late - early);
    let expected_hz = frequency_hz(&pole);
    println!("{frequency:.4} Hz vs {expected_hz:.4} Hz, decay {decay:.4} vs {:.4} 1/s over {periods} periods", pole.re);
    assert!(periods >= 8.0, "{periods} periods");
    assert!((frequency / expected_hz - 1.0).abs() < 5e-3, "rings at {frequency:.4} Hz, pole at {expected_hz:.4} Hz");
    assert!((decay / pole.re - 1.0).abs() < 0.05, "decays at {decay:.4} 1/s, pole real part {:.4}", pole.re);
}

/// A Newton tolerance below what rounding allows (here 3e-15 to 1e-16 on
/// positions of order 1) converges to the rounding floor on every step of
/// the circle instead of failing where the iterates stop contracting.
#[test]
fn a_tolerance_below_the_rounding_floor_gets_the_floor() {
    let (robot, map, path, h) = (Planar5dof::nominal(), output_map(), paper_circle(), 5e-4);
    let z = sample_outputs(&path, &map, h, (path.duration() / h) as usize);
    let x0 = initial_state_at_rest(&robot, &z[0], &start_configuration()).unwrap();
    for tolerance in [3e-15, 1e-15, 1e-16] {
        let mut options = Options::default();
        options.newton.tolerance = tolerance;
        let mut ffw = Feedforward::new(robot.clone(), h, 1, x0, 0.0, options).unwrap();
        let mut worst: f64 = 0.0;
        for zk in &z[1..] {
            let sample = ffw.step(zk).unwrap_or_else(|e| panic!("tolerance {tolerance:e}: {e}"));
            worst = worst.max((robot.output(&sample.state.q_a) - zk).amax());
        }
        // the floor: 16 times 8 ulp of the positions, times the 2.2 m reach
        assert!(worst < 1e-13, "tolerance {tolerance:e}: output error {worst:.3e}");
    }
}
