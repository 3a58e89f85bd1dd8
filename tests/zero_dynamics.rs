//! The zero-dynamics poles of `flexdae_sim::analysis::zero_dynamics` against
//! the unreduced system: each pole makes the linearised system's Rosenbrock
//! matrix `[[s^2 M_a + s R_v + R_q, s B_v + B_q], [C, 0]]` singular, which a
//! nearby point does not. That matrix is built here from the generated
//! Jacobians directly, with no null-space projections.

use flexdae_model::{Model, State};
use flexdae_robots::{ROBOTS, RobotVisitor};
use flexdae_sim::analysis::zero_dynamics;
use flexdae_tests::{random_parameters, random_state, random_vector, rng};
use nalgebra::{Complex, DMatrix, SVector};

/// Smallest singular value of the Rosenbrock matrix at `s`, after scaling
/// its rows and columns to unit length (so that the entries' units do not
/// decide it).
fn rosenbrock_smallest<const N: usize, const M: usize, R: Model<N, M>>(robot: &R, x: &State<N, M>, a_a: &SVector<f64, N>, s: Complex<f64>) -> f64 {
    let jac = robot.arm_residual_jacobians(x, a_a);
    let mass = robot.mass_matrix(&x.q_a);
    let c = robot.output_jacobian(&x.q_a);
    let real = |v: f64| Complex::new(v, 0.0);
    let mut p = DMatrix::from_fn(N + M, N + M, |i, j| match (i < N, j < N) {
        (true, true) => s * s * mass[(i, j)] + s * jac.dv_a[(i, j)] + jac.dq_a[(i, j)],
        (true, false) => s * jac.dv_m[(i, j - N)] + jac.dq_m[(i, j - N)],
        (false, true) => real(c[(i - N, j)]),
        (false, false) => real(0.0),
    });
    for _ in 0..3 {
        for mut row in p.row_iter_mut() {
            let norm = row.norm();
            row /= real(norm.max(f64::MIN_POSITIVE));
        }
        for mut col in p.column_iter_mut() {
            let norm = col.norm();
            col /= real(norm.max(f64::MIN_POSITIVE));
        }
    }
    p.singular_values().min()
}

struct PencilCheck;

impl RobotVisitor for PencilCheck {
    type Output = (usize, usize);

    /// (states analysed, poles checked) over random moving states.
    fn visit<const N: usize, const M: usize, R: Model<N, M>>(self, nominal: R) -> (usize, usize) {
        let mut rng = rng(7);
        let (mut states, mut poles) = (0, 0);
        for sample in 0..12 {
            let robot = if sample == 0 { nominal.clone() } else { R::from_parameters(&random_parameters(R::INFO, &mut rng)).unwrap() };
            let x = if sample == 0 { State::zeros() } else { random_state::<N, M>(&mut rng) };
            let a_a = if sample == 0 { SVector::zeros() } else { random_vector(&mut rng, 5.0) };
            let Ok(found) = zero_dynamics(&robot, &x, &a_a) else { continue };
            states += 1;
            assert_eq!(found.len(), 2 * (N - M), "{}: one pole per internal state", R::INFO.name);
            for s in found {
                let at_pole = rosenbrock_smallest(&robot, &x, &a_a, s);
                let nearby = rosenbrock_smallest(&robot, &x, &a_a, s * 1.05 + Complex::new(1.0, 1.0));
                assert!(
                    at_pole < 1e-6 * nearby,
                    "{} sample {sample}: pole {s} leaves the Rosenbrock matrix regular ({at_pole:.3e} vs {nearby:.3e} nearby)",
                    R::INFO.name
                );
                poles += 1;
            }
        }
        (states, poles)
    }
}

#[test]
fn zero_dynamics_poles_make_the_rosenbrock_matrix_singular() {
    for info in ROBOTS {
        let (states, poles) = flexdae_robots::visit(info.name, info.nominal_parameters, PencilCheck).unwrap().unwrap();
        assert!(states >= 6, "{}: only {states} of 12 states had well-defined zero dynamics", info.name);
        println!("{}: {poles} poles at {states} states", info.name);
    }
}

/// The decoupling matrix has full rank on the paper's robot at its start,
/// and loses the radial direction (x) when the arm is stretched out along x.
#[test]
fn the_decoupling_rank_names_the_lost_output_direction() {
    use flexdae_sim::analysis::{decoupling, lost_directions};
    let robot = flexdae_planar5dof::Planar5dof::nominal();
    let bent = State::<3, 2> { q_a: nalgebra::Vector3::new(0.0, 0.3, 0.0), ..State::zeros() };
    let full = decoupling(&robot, &bent).unwrap();
    assert_eq!(full.rank, 2, "{full:?}");
    assert!(full.lost.is_empty());
    let stretched = decoupling(&robot, &State::<3, 2>::zeros()).unwrap();
    assert_eq!(stretched.rank, 1, "{stretched:?}");
    let names = flexdae_planar5dof::Planar5dof::INFO.outputs;
    assert_eq!(lost_directions(&stretched, names), "+1.000 x", "{stretched:?}");
}

/// The paper's robot with a massless third body, at rest at `0, 0.3`: its one
/// internal motion carries nothing the elastic row of that body sees.
fn massless_third_body() -> (flexdae_planar5dof::Planar5dof, State<3, 2>) {
    use flexdae_planar5dof::Planar5dof;
    let info = Planar5dof::INFO;
    let mut parameters = info.nominal_parameters.to_vec();
    for name in ["rb3.mass", "rb3.inertia.xx", "rb3.inertia.yy", "rb3.inertia.zz"] {
        parameters[info.parameter_index(name).unwrap()] = 0.0;
    }
    let robot = Planar5dof::from_parameters(&parameters).unwrap();
    let guess = nalgebra::Vector3::new(0.0, 0.3, 0.0);
    let x = flexdae_solver::initial_state_at_rest(&robot, &robot.output(&guess), &guess).unwrap();
    (robot, x)
}

/// An internal motion the elastic equations have no inertia along is named:
/// on [`massless_third_body`], the one internal motion (the null vector of
/// `dGamma/dq_a`, here the cross product of its two rows).
#[test]
fn a_massless_internal_motion_is_named() {
    use flexdae_sim::analysis::ZeroDynamicsError;
    use flexdae_solver::zero_dynamics::named_motion;
    let (robot, x) = massless_third_body();
    let c = robot.output_jacobian(&x.q_a);
    let row = |i: usize| nalgebra::Vector3::new(c[(i, 0)], c[(i, 1)], c[(i, 2)]);
    let null = row(0).cross(&row(1));
    let expected = named_motion(null.as_slice(), flexdae_planar5dof::Planar5dof::INFO.dofs);
    match zero_dynamics(&robot, &x, &SVector::zeros()) {
        Err(ZeroDynamicsError::RelativeDegree { motion }) => assert_eq!(motion, expected),
        other => panic!("expected the massless motion {expected}, got {other:?}"),
    }
    // with its mass the same robot has zero dynamics
    assert!(zero_dynamics(&flexdae_planar5dof::Planar5dof::nominal(), &x, &SVector::zeros()).is_ok());
}

/// A singular window on a robot whose internal dynamics are degenerate names
/// the internal motion without inertia and points to BDF 2; on a robot whose
/// zero dynamics exist, the failure is said as it is.
#[test]
fn a_singular_window_on_degenerate_internal_dynamics_is_explained() {
    use flexdae::ffw::noncausal_failure;
    let (massless, x) = massless_third_body();
    let singular = flexdae_inversion::NoncausalError::Singular { t: 1.5 };
    let path = [massless.output(&x.q_a); 2];
    let message = noncausal_failure(&massless, &x, (&path, 0.0005), (4, false), &singular);
    assert!(message.starts_with("noncausal: singular Newton matrix of the window near t = 1.500000 s; at the start"), "{message}");
    assert!(message.contains("along the internal motion -0.167 rb2.ry +1.000 rb3.ry, which keeps the outputs fixed"), "{message}");
    assert!(message.ends_with("(try BDF 2: on such a robot BDF 4's window can be singular where BDF 2's is not)"), "{message}");
    // BDF 2 was the order, or the solve fell back to it: nothing to try
    assert!(!noncausal_failure(&massless, &x, (&path, 0.0005), (2, false), &singular).contains("try BDF 2"));
    assert!(!noncausal_failure(&massless, &x, (&path, 0.0005), (4, true), &singular).contains("try BDF 2"));
    let nominal = noncausal_failure(&flexdae_planar5dof::Planar5dof::nominal(), &x, (&path, 0.0005), (4, false), &singular);
    assert_eq!(nominal, "noncausal: singular Newton matrix of the window near t = 1.500000 s");
}
