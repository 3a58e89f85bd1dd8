//! The feedforward on every generated robot: consistent rest states under
//! gravity, and steps that keep the output constraint.

use flexdae_model::{Model, State};
use flexdae_robots::{ROBOTS, RobotVisitor};
use flexdae_solver::{Feedforward, Options, StepError, initial_state_at_rest};
use flexdae_tests::{random_vector, rng};
use nalgebra::{DMatrix, SVector};

struct RestAndSteps {
    seed: u64,
}

/// What a robot did: the static residual relative to gravity, and the worst
/// constraint residual over the steps or the step error.
struct Outcome {
    static_error: f64,
    steps: Result<f64, StepError>,
}

impl RobotVisitor for RestAndSteps {
    type Output = Result<Outcome, String>;

    fn visit<const N: usize, const M: usize, R: Model<N, M>>(self, robot: R) -> Self::Output {
        let mut rng = rng(self.seed);
        // actuated joints somewhere in the workspace, away from its singular
        // configurations (a stretched elbow, a wrist with two axes aligned),
        // elastic DOFs undeflected
        let guess = loop {
            let mut guess: SVector<f64, N> = random_vector(&mut rng, 0.5) + SVector::repeat(0.3);
            for (k, dof) in R::INFO.dofs.iter().enumerate() {
                if !R::INFO.motors.contains(dof) {
                    guess[k] = 0.0;
                }
            }
            let jacobian = robot.output_jacobian(&guess);
            let singular_values = DMatrix::from_column_slice(M, N, jacobian.as_slice()).svd(false, false).singular_values;
            if singular_values.min() > 0.05 * singular_values.max() {
                break guess;
            }
        };
        let z0 = robot.output(&guess);
        let x0: State<N, M> = initial_state_at_rest(&robot, &z0, &guess).map_err(|e| e.to_string())?;
        // at rest: M_a 0 - c - g - tau_a = 0 and Gamma(q_a) = z0
        let residual = robot.arm_residual(&x0, &SVector::zeros());
        let gravity = robot.gravity(&x0.q_a).amax().max(1.0);
        let static_error = residual.amax() / gravity;
        if (robot.output(&x0.q_a) - z0).amax() > 1e-12 {
            return Err("rest state off the reference".into());
        }
        if x0.v_a.amax() != 0.0 || x0.v_m.amax() != 0.0 {
            return Err("rest state moves".into());
        }
        // a smooth move of 5 mm along every output, BDF 3, h = 1 ms
        let h = 0.001;
        let direction: SVector<f64, M> = random_vector::<M>(&mut rng, 1.0).normalize() * 0.005;
        let mut ffw = Feedforward::new(robot.clone(), h, 3, x0, 0.0, Options::default()).map_err(|e| e.to_string())?;
        let mut worst: f64 = 0.0;
        let steps = (1..=200).try_for_each(|k| {
            let s = (k as f64 / 200.0).min(1.0);
            let z = z0 + direction * (s * s * s * (10.0 - 15.0 * s + 6.0 * s * s));
            let sample = ffw.step(&z)?;
            worst = worst.max((robot.output(&sample.state.q_a) - z).amax());
            Ok(())
        });
        Ok(Outcome { static_error, steps: steps.map(|()| worst) })
    }
}

/// Robots whose zero dynamics are unstable, so that no causal feedforward
/// exists (paper, Sections III-B and X). In spatial3r the elastic bending of
/// the upper arm about z nearly parallels the base's actuated z axis; with the
/// tool held on its path the two turn against each other, growing about
/// e^(450 t) (observed), until Newton gives up. industrial6's unstable zeros
/// (+198 1/s at 360 Hz) move with the stiffness of the lower arm's torsion
/// and the upper arm's sideways bending.
const NON_MINIMUM_PHASE: &[&str] = &["spatial3r", "industrial6"];

#[test]
fn every_robot_rests_consistently_and_tracks_a_small_move() {
    for info in ROBOTS {
        let params = info.nominal_parameters.to_vec();
        let outcome = flexdae_robots::visit(info.name, &params, RestAndSteps { seed: 3 }).unwrap().unwrap().unwrap_or_else(|e| panic!("{}: {e}", info.name));
        println!("{}: static residual {:.2e} (of gravity), steps: {:?}", info.name, outcome.static_error, outcome.steps);
        assert!(outcome.static_error < 1e-9, "{}: static residual {:.3e}", info.name, outcome.static_error);
        match outcome.steps {
            Ok(constraint) => {
                assert!(!NON_MINIMUM_PHASE.contains(&info.name), "{}: expected the zero dynamics to diverge", info.name);
                // the Newton tolerance, 1e-12 on positions of order 1
                assert!(constraint < 1e-11, "{}: constraint residual {constraint:.3e}", info.name);
            }
            Err(error) => {
                assert!(NON_MINIMUM_PHASE.contains(&info.name), "{}: {error}", info.name);
                // reported with the time of the failing sample, past the first steps
                assert!(error.time() > 0.005, "{}: {error}", info.name);
            }
        }
    }
}

/// A reference whose angles are given a turn away (a roll of `pi - e` read
/// as `-pi - e`) is the same pose: the rest state and a step toward it are
/// those of the unturned reference.
struct TurnedAngles;

impl RobotVisitor for TurnedAngles {
    type Output = Option<(f64, f64)>;

    fn visit<const N: usize, const M: usize, R: Model<N, M>>(self, robot: R) -> Self::Output {
        let angles: Vec<usize> = (0..M).filter(|&i| matches!(R::INFO.outputs[i], "rx" | "ry" | "rz")).collect();
        if angles.is_empty() {
            return None;
        }
        let guess = SVector::<f64, N>::from_fn(|k, _| if R::INFO.motors.contains(&R::INFO.dofs[k]) { 0.3 } else { 0.0 });
        let z = robot.output(&guess);
        let mut turned = z;
        for &i in &angles {
            turned[i] += if z[i] < 0.0 { std::f64::consts::TAU } else { -std::f64::consts::TAU };
        }
        let x = initial_state_at_rest(&robot, &z, &guess).expect("rest state");
        let x_turned = initial_state_at_rest(&robot, &turned, &guess).expect("rest state of the turned reference");
        let mut ffw = Feedforward::new(robot, 0.0005, 2, x, 0.0, Options::default()).expect("solver");
        let held = ffw.step(&turned).expect("a step to the turned reference");
        Some(((x_turned.q_a - x.q_a).amax(), (held.state.q_a - x.q_a).amax()))
    }
}

#[test]
fn angle_outputs_a_turn_apart_are_one_pose() {
    let mut checked = 0;
    for info in ROBOTS {
        let Some((rest, step)) = flexdae_robots::visit(info.name, info.nominal_parameters, TurnedAngles).expect("listed").expect("nominal") else { continue };
        println!("{}: rest states {rest:.1e} apart, held step {step:.1e} from rest", info.name);
        assert!(rest < 1e-12 && step < 1e-12, "{}: rest {rest:e}, step {step:e}", info.name);
        checked += 1;
    }
    assert!(checked >= 2, "robots with angle outputs: {checked}");
}

/// The rest state of industrial6 near its wrist singularity (axis 5 at
/// -0.011 rad: sample 1321 of a 50 mm circle of `demo-industrial` from the
/// motors at (-0.68, -0.57, -1.03, -0.08, -0.13, 0.75) rad, solved from
/// there): full Newton's steps jitter at 1e-14 to 1e-13, above the
/// well-conditioned floor. They used to run out of iterations ("Newton
/// stopped after 100 iterations at residual 2.201e-14"); compared step to
/// step, they end the iteration at that floor. The state is checked here on
/// its own equations: the arm balanced and the tool on the reference.
#[test]
fn a_rest_state_near_a_wrist_singularity_ends_at_its_rounding_floor() {
    use flexdae_industrial6::Industrial6;
    let robot = Industrial6::nominal();
    let z = SVector::<f64, 6>::from([-0.4667786361901072, 0.4033889858880238, 3.383427470293596, -2.4063194336278175, -1.4116690371440723, 2.3961673675789514]);
    let motors = [-0.68, -0.57, -1.03, -0.08, -0.13, 0.75];
    let guess = SVector::<f64, 12>::from_fn(|k, _| Industrial6::INFO.motors.iter().position(|m| *m == Industrial6::INFO.dofs[k]).map_or(0.0, |j| motors[j]));
    let x = initial_state_at_rest(&robot, &z, &guess).unwrap();
    let (residual, gravity) = (robot.arm_residual(&x, &SVector::zeros()).amax(), robot.gravity(&x.q_a).amax());
    let output_error = (robot.output(&x.q_a) - z).amax();
    println!("arm residual {residual:.3e} N m against gravity {gravity:.3e} N m, output error {output_error:.3e}");
    assert!(residual < 1e-9 * gravity && output_error < 1e-12, "{residual:.3e}, {output_error:.3e}");
}
