//! Every generated Jacobian against central finite differences of its generated
//! function, and the output increment against the Taylor series of the output,
//! for every robot in `generated/`, at random states and parameters.

use flexdae_model::{Model, State, Trig, TrigStep};
use flexdae_robots::{ROBOTS, RobotVisitor};
use flexdae_tests::{dynamic, finite_difference, random_parameters, random_state, random_vector, relative_error, rng};
use nalgebra::{DMatrix, DVector, SVector};

const TOLERANCE: f64 = 1e-6;
const SAMPLES: u64 = 20;

/// `Ok(error)` if the analytic Jacobian matches the finite differences.
fn check(what: &str, analytic: &DMatrix<f64>, fd: &DMatrix<f64>) -> Result<f64, String> {
    let floor = 1e-6 * analytic.amax().max(fd.amax()).max(1e-300);
    let error = relative_error(analytic, fd, floor);
    if error < TOLERANCE { Ok(error) } else { Err(format!("{what}: relative error {error:.3e} >= {TOLERANCE:.0e}")) }
}

fn dvec<const K: usize>(v: &SVector<f64, K>) -> DVector<f64> {
    DVector::from_column_slice(v.as_slice())
}

fn svec<const K: usize>(v: &DVector<f64>) -> SVector<f64, K> {
    SVector::from_column_slice(v.as_slice())
}

/// Which argument of the arm residual a finite difference perturbs.
#[derive(Clone, Copy, Debug)]
enum Arg {
    QA,
    QM,
    VA,
    VM,
    AA,
}

fn residual_fd<const N: usize, const M: usize, R: Model<N, M>>(robot: &R, x: &State<N, M>, a_a: &SVector<f64, N>, arg: Arg) -> DMatrix<f64> {
    let base = match arg {
        Arg::QA => dvec(&x.q_a),
        Arg::QM => dvec(&x.q_m),
        Arg::VA => dvec(&x.v_a),
        Arg::VM => dvec(&x.v_m),
        Arg::AA => dvec(a_a),
    };
    finite_difference(
        |v| {
            let (mut y, mut a) = (*x, *a_a);
            match arg {
                Arg::QA => y.q_a = svec(v),
                Arg::QM => y.q_m = svec(v),
                Arg::VA => y.v_a = svec(v),
                Arg::VM => y.v_m = svec(v),
                Arg::AA => a = svec(v),
            }
            dvec(&robot.arm_residual(&y, &a))
        },
        &base,
    )
}

/// The checks at one random sample; each entry the name and the result.
fn sample_checks<const N: usize, const M: usize, R: Model<N, M>>(robot: &R, seed: u64) -> Vec<Result<f64, String>> {
    let mut rng = rng(seed);
    let x: State<N, M> = random_state(&mut rng);
    let a_a: SVector<f64, N> = random_vector(&mut rng, 5.0);
    let jac = robot.arm_residual_jacobians(&x, &a_a);
    let mut results = vec![
        check("dr/dq_a", &dynamic(&jac.dq_a), &residual_fd(robot, &x, &a_a, Arg::QA)),
        check("dr/dq_m", &dynamic(&jac.dq_m), &residual_fd(robot, &x, &a_a, Arg::QM)),
        check("dr/dv_a", &dynamic(&jac.dv_a), &residual_fd(robot, &x, &a_a, Arg::VA)),
        check("dr/dv_m", &dynamic(&jac.dv_m), &residual_fd(robot, &x, &a_a, Arg::VM)),
        check("dr/da_a = M_a", &dynamic(&robot.mass_matrix(&x.q_a)), &residual_fd(robot, &x, &a_a, Arg::AA)),
    ];
    // the elastic rows and their exact slopes in one evaluation; the actuated rows zero
    let motor_rows: Vec<usize> = R::INFO.motors.iter().map(|m| R::INFO.dofs.iter().position(|d| d == m).unwrap()).collect();
    let elastic = robot.elastic_slopes(&x, &a_a);
    let residual = robot.arm_residual(&x, &a_a);
    let only_elastic = |m: DMatrix<f64>| DMatrix::from_fn(N, m.ncols(), |i, j| if motor_rows.contains(&i) { 0.0 } else { m[(i, j)] });
    let elastic_residual = DMatrix::from_fn(N, 1, |i, _| if motor_rows.contains(&i) { 0.0 } else { residual[i] });
    results.push(check("elastic r", &DMatrix::from_column_slice(N, 1, elastic.r.as_slice()), &elastic_residual));
    results.push(check("elastic dr/da_a", &dynamic(&elastic.mass), &only_elastic(residual_fd(robot, &x, &a_a, Arg::AA))));
    results.push(check("elastic dr/dv_a", &dynamic(&elastic.damping), &only_elastic(residual_fd(robot, &x, &a_a, Arg::VA))));
    results.push(check("elastic dr/dq_a", &dynamic(&elastic.stiffness), &only_elastic(residual_fd(robot, &x, &a_a, Arg::QA))));
    // the fused Newton system: positions move, speeds and accelerations follow
    // with slopes c_v and c_a (those of BDF1 at h = 0.48 ms)
    let (c_v, c_a) = (2083.3, 4.34e6);
    let z: SVector<f64, M> = random_vector(&mut rng, 1.0);
    let system = robot.newton_system(&x, &a_a, c_v, c_a, &z, &Trig::of(&x.q_a));
    let along_positions = |f: &dyn Fn(&State<N, M>, &SVector<f64, N>) -> SVector<f64, N>| {
        finite_difference(
            |d| {
                let dq: SVector<f64, N> = svec(d);
                let y = State { q_a: x.q_a + dq, v_a: x.v_a + dq * c_v, ..x };
                dvec(&f(&y, &(a_a + dq * c_a)))
            },
            &DVector::zeros(N),
        )
    };
    // the iteration matrix is c_a M_a + c_v D + K - dg/dq_a: Kane's M_a and
    // the slope of the spring-damper and gravity forces
    let spring_slope = along_positions(&|y, _| -robot.spring_forces(y).0 - robot.gravity(&y.q_a));
    let iteration_matrix = dynamic(&(robot.mass_matrix(&x.q_a) * c_a)) + spring_slope;
    results.push(check("newton_matrix = c_a M_a + c_v D + K - dg/dq_a", &dynamic(&system.newton_matrix), &iteration_matrix));
    // ... and close to the exact derivative of the residual along the
    // positions: the neglected motion terms set the contraction factor of the
    // simplified Newton iteration (about 1e-3 at these speeds, 2 rad/s; up
    // to 1.1e-2 on the 12-DOF industrial6, whose 12 speeds add up along a
    // 2.5 m arm)
    let exact = along_positions(&|y, a| robot.arm_residual(y, a));
    let neglected = relative_error(&dynamic(&system.newton_matrix), &exact, 1e-300);
    if neglected > 2e-2 {
        results.push(Err(format!("newton_matrix: {neglected:.3e} from the exact derivative (> 2e-2)")));
    }
    let along_motors = finite_difference(
        |d| {
            let dq: SVector<f64, M> = svec(d);
            let y = State { q_m: x.q_m + dq, v_m: x.v_m + dq * c_v, ..x };
            dvec(&robot.arm_residual(&y, &a_a))
        },
        &DVector::zeros(M),
    );
    let slopes_fd = DMatrix::from_fn(M, 1, |j, _| along_motors[(motor_rows[j], j)]);
    results.push(check("motor_slopes", &DMatrix::from_column_slice(M, 1, system.motor_slopes.as_slice()), &slopes_fd));
    let output_fd = finite_difference(|q| dvec(&robot.output(&svec(q))), &dvec(&x.q_a));
    results.push(check("newton dz/dq_a", &dynamic(&system.dz_dq_a), &output_fd));
    results.push(check("dZ/dq_a", &dynamic(&robot.output_jacobian(&x.q_a)), &output_fd));

    // Output derivatives: along q(t) = q0 + v t + a t^2/2 + j t^3/6 + s t^4/24,
    // d/dt Z^[k] (finite difference in t) must equal Z^[k+1].
    let (j_a, s_a): (SVector<f64, N>, SVector<f64, N>) = (random_vector(&mut rng, 20.0), random_vector(&mut rng, 100.0));
    let derivatives_at = |t: f64| {
        let q = x.q_a + x.v_a * t + a_a * (t * t / 2.0) + j_a * (t.powi(3) / 6.0) + s_a * (t.powi(4) / 24.0);
        let v = x.v_a + a_a * t + j_a * (t * t / 2.0) + s_a * (t.powi(3) / 6.0);
        let a = a_a + j_a * t + s_a * (t * t / 2.0);
        let j = j_a + s_a * t;
        let [z1, z2, z3, z4] = robot.output_derivatives(&q, &v, &a, &j, &s_a);
        [robot.output(&q), z1, z2, z3, z4]
    };
    let at0 = derivatives_at(0.0);
    for k in 0..4 {
        let fd = finite_difference(|t| dvec(&derivatives_at(t[0])[k]), &DVector::from_element(1, 0.0));
        let analytic = DMatrix::from_column_slice(M, 1, at0[k + 1].as_slice());
        results.push(check(&format!("Z^[{}]", k + 1), &analytic, &fd));
    }
    results
}

/// The generated functions agree with each other where they overlap.
fn consistency<const N: usize, const M: usize, R: Model<N, M>>(robot: &R, seed: u64) -> Vec<String> {
    let mut rng = rng(seed);
    let x: State<N, M> = random_state(&mut rng);
    let a_a: SVector<f64, N> = random_vector(&mut rng, 5.0);
    let a_m: SVector<f64, M> = random_vector(&mut rng, 5.0);
    let m_a = robot.mass_matrix(&x.q_a);
    let (c, g) = (robot.coriolis(&x.q_a, &x.v_a), robot.gravity(&x.q_a));
    let (tau_a, tau_m) = robot.spring_forces(&x);
    let terms = robot.dynamics_terms(&x);
    let scale = |v: f64| 1e-10 * v.max(1.0);
    let mut problems = Vec::new();
    let mut expect = |what: &str, error: f64, size: f64| {
        if error > scale(size) {
            problems.push(format!("{what}: differs by {error:.3e}"));
        }
    };
    let residual = robot.arm_residual(&x, &a_a);
    let z: SVector<f64, M> = random_vector(&mut rng, 1.0);
    let (fused_r, fused_e) = robot.newton_residual(&x, &a_a, &z, &Trig::of(&x.q_a));
    let system = robot.newton_system(&x, &a_a, 1.0, 1.0, &z, &Trig::of(&x.q_a));
    expect("newton_residual r", (fused_r - residual).amax(), residual.amax());
    expect("newton_system r", (system.r - residual).amax(), residual.amax());
    let output_error = robot.output(&x.q_a) - z;
    expect("newton_residual output error", (fused_e - output_error).amax(), 1.0);
    expect("newton_system output error", (system.output_error - output_error).amax(), 1.0);
    let composed = m_a * a_a - c - g - tau_a;
    expect("r = M_a a - c - g - tau_a", (residual - composed).amax(), composed.amax());
    expect("dynamics_terms.m_a", (terms.m_a - m_a).amax(), m_a.amax());
    expect("dynamics_terms.rhs_a", (terms.rhs_a - (c + g + tau_a)).amax(), terms.rhs_a.amax());
    expect("dynamics_terms.tau_m", (terms.tau_m - tau_m).amax(), tau_m.amax());
    let u = robot.motor_torque(&x, &a_m);
    let u_expected = terms.m_m.component_mul(&a_m) - tau_m;
    expect("u = M_m a_m - tau_m", (u - u_expected).amax(), u_expected.amax());
    expect("M_a symmetric", (m_a - m_a.transpose()).amax(), m_a.amax());
    let (position, _) = robot.tool_pose(&x.q_a);
    for (i, name) in R::INFO.outputs.iter().enumerate() {
        if let Some(axis) = ["x", "y", "z"].iter().position(|a| a == name) {
            expect("Z position = tool position", (robot.output(&x.q_a)[i] - position[axis]).abs(), 1.0);
        }
    }
    problems
}

/// `Gamma(q + d) - Gamma(q)` from [`Model::output_increment`] against the
/// output's Taylor series to fourth order along `d` ([`Model::output_derivatives`],
/// a separate derivation), for moves of 1e-5 and 1e-6 rad (so that the
/// series' remainder stays below rounding, also near a singular
/// orientation): within 1e-13 of the move, where subtracting two outputs
/// misses by the rounding of the outputs (1e-16 of them, 1e-10 of a move of
/// 1e-6).
fn increment_checks<const N: usize, const M: usize, R: Model<N, M>>(robot: &R, seed: u64) -> Vec<String> {
    let mut rng = rng(seed);
    let q: SVector<f64, N> = random_vector(&mut rng, 1.0);
    let direction: SVector<f64, N> = random_vector(&mut rng, 1.0);
    let trig = Trig::of(&q);
    let mut problems = Vec::new();
    for size in [1e-5, 1e-6] {
        let d = direction * size;
        let increment = robot.output_increment(&q, &trig, &TrigStep::of(&trig, &d));
        let zero = SVector::zeros();
        let [d1, d2, d3, d4] = robot.output_derivatives(&q, &d, &zero, &zero, &zero);
        let taylor = d1 + d2 / 2.0 + d3 / 6.0 + d4 / 24.0;
        let error = (increment - taylor).amax();
        if error > 1e-13 * d.amax() {
            problems.push(format!("output_increment, move {size:e}: off the Taylor series by {error:.3e}"));
        }
        let (moved, exact) = (trig.moved(&TrigStep::of(&trig, &d)), Trig::of(&(q + d)));
        let moved = (moved.cos - exact.cos).amax().max((moved.sin - exact.sin).amax());
        if moved > 4.0 * f64::EPSILON {
            problems.push(format!("Trig::moved, move {size:e}: off cos, sin by {moved:.3e}"));
        }
    }
    problems
}

struct AllChecks {
    seed: u64,
}

impl RobotVisitor for AllChecks {
    type Output = (Vec<String>, f64);

    fn visit<const N: usize, const M: usize, R: Model<N, M>>(self, robot: R) -> Self::Output {
        let mut failures = consistency(&robot, self.seed);
        failures.extend(increment_checks(&robot, self.seed));
        let mut worst: f64 = 0.0;
        for result in sample_checks(&robot, self.seed) {
            match result {
                Ok(e) => worst = worst.max(e),
                Err(e) => failures.push(e),
            }
        }
        (failures, worst)
    }
}

#[test]
fn every_generated_jacobian_matches_finite_differences() {
    assert!(!ROBOTS.is_empty(), "no generated robots");
    let mut failures = Vec::new();
    for info in ROBOTS {
        let mut worst: f64 = 0.0;
        for sample in 0..SAMPLES {
            let seed = 1000 * sample + info.dofs.len() as u64;
            let params = random_parameters(info, &mut rng(seed));
            let (problems, error) = flexdae_robots::visit(info.name, &params, AllChecks { seed }).expect("listed robot").expect("valid parameters");
            failures.extend(problems.into_iter().map(|p| format!("{} sample {sample}: {p}", info.name)));
            worst = worst.max(error);
        }
        println!("{}: worst relative Jacobian error {worst:.2e} over {SAMPLES} samples", info.name);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A Jacobian with one wrong entry must fail the same check.
struct CorruptedJacobian;

impl RobotVisitor for CorruptedJacobian {
    type Output = Vec<Result<f64, String>>;

    fn visit<const N: usize, const M: usize, R: Model<N, M>>(self, robot: R) -> Self::Output {
        let mut rng = rng(7);
        let x: State<N, M> = random_state(&mut rng);
        let a_a: SVector<f64, N> = random_vector(&mut rng, 5.0);
        let fd = residual_fd(&robot, &x, &a_a, Arg::QA);
        let correct = dynamic(&robot.arm_residual_jacobians(&x, &a_a).dq_a);
        let mut wrong = correct.clone();
        let (i, j) = (N - 1, 0);
        wrong[(i, j)] += 1e-4 * correct.column(j).amax().max(1.0);
        vec![check("correct", &correct, &fd), check("corrupted", &wrong, &fd)]
    }
}

#[test]
fn a_wrong_jacobian_entry_is_detected() {
    for info in ROBOTS {
        let params = info.nominal_parameters.to_vec();
        let results = flexdae_robots::visit(info.name, &params, CorruptedJacobian).unwrap().unwrap();
        assert!(results[0].is_ok(), "{}: {:?}", info.name, results[0]);
        let err = results[1].as_ref().expect_err("a corrupted entry must fail the check");
        assert!(err.contains("corrupted"), "{err}");
    }
}
