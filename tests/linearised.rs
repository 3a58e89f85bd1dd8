//! `flexdae_sim::linearised` (what `flexdae analyze` prints) against
//! independent computations: the rest state against `initial_state_at_rest`
//! at its tool pose, every mode against the pencil `M s^2 + D s + K` and
//! the undamped frequencies from central differences of the forces
//! (`analysis::natural_frequencies`), every transmission zero against the
//! unreduced Rosenbrock matrix of the system with its motors, and the Bode
//! response's resonance against the first free mode.

use flexdae_model::Model;
use flexdae_planar5dof::Planar5dof;
use flexdae_sim::analysis::natural_frequencies;
use flexdae_sim::linearised::{Linearised, Mode, rest_state_at};
use flexdae_solver::initial_state_at_rest;
use flexdae_spatial3r::Spatial3r;
use nalgebra::{Complex, DMatrix, SVector};

/// The pole of a mode (the upper one of its pair).
fn pole(mode: &Mode) -> Complex<f64> {
    let w = 2.0 * std::f64::consts::PI * mode.frequency_hz;
    let zeta = mode.damping.expect("not a rigid-body mode");
    if zeta.abs() >= 1.0 { Complex::new(-zeta * w, 0.0) } else { Complex::new(-zeta * w, w * (1.0 - zeta * zeta).sqrt()) }
}

/// Smallest singular value of `matrix` after scaling its rows and columns to unit length.
fn smallest_scaled(mut p: DMatrix<Complex<f64>>) -> f64 {
    for _ in 0..3 {
        for mut row in p.row_iter_mut() {
            let norm = row.norm().max(f64::MIN_POSITIVE);
            row /= Complex::new(norm, 0.0);
        }
        for mut column in p.column_iter_mut() {
            let norm = column.norm().max(f64::MIN_POSITIVE);
            column /= Complex::new(norm, 0.0);
        }
    }
    p.singular_values().min()
}

fn pencil<const N: usize, const M: usize>(model: &Linearised<N, M>, s: Complex<f64>, dim: usize) -> DMatrix<Complex<f64>> {
    DMatrix::from_fn(dim, dim, |i, j| s * s * model.mass[(i, j)] + s * model.damping[(i, j)] + model.stiffness[(i, j)])
}

/// `[[M s^2 + D s + K, -B], [C 0, 0]]` of the whole system, motors included.
fn rosenbrock<const N: usize, const M: usize, R: Model<N, M>>(robot: &R, model: &Linearised<N, M>, s: Complex<f64>) -> DMatrix<Complex<f64>> {
    let c = robot.output_jacobian(&model.state.q_a);
    let p = pencil(model, s, N + M);
    DMatrix::from_fn(N + 2 * M, N + 2 * M, |i, j| match (i < N + M, j < N + M) {
        (true, true) => p[(i, j)],
        (true, false) => Complex::new(-f64::from(u8::from(i == j - M)), 0.0),
        (false, true) => Complex::new(if j < N { c[(i - N - M, j)] } else { 0.0 }, 0.0),
        (false, false) => Complex::new(0.0, 0.0),
    })
}

fn check<const N: usize, const M: usize, R: Model<N, M>>(robot: &R, actuated: SVector<f64, M>) -> Linearised<N, M> {
    let x = rest_state_at(robot, &actuated).unwrap();
    let residual = robot.arm_residual(&x, &SVector::zeros()).amax();
    assert!(residual < 1e-9, "{}: rest residual {residual:.3e}", R::INFO.name);
    let independent = initial_state_at_rest(robot, &robot.output(&x.q_a), &x.q_a).unwrap();
    assert!((independent.q_a - x.q_a).amax() < 1e-10 && (independent.q_m - x.q_m).amax() < 1e-10, "{}: rest states differ", R::INFO.name);
    let model = Linearised::at(robot, &x);
    for locked in [false, true] {
        let dim = if locked { N } else { N + M };
        let modes = model.modes(locked).unwrap();
        let undamped = natural_frequencies(robot, &x, locked);
        let elastic: Vec<&Mode> = modes.iter().filter(|m| m.damping.is_some_and(|z| z > 0.0 && z < 0.2)).collect();
        for mode in &elastic {
            let s = pole(mode);
            let at = smallest_scaled(pencil(&model, s, dim));
            let near = smallest_scaled(pencil(&model, s * 1.02, dim));
            assert!(at < 1e-7 * near, "{} (locked {locked}): mode {mode:?} leaves the pencil regular ({at:.3e} against {near:.3e})", R::INFO.name);
            // lightly damped: the undamped frequency of the same mode within 1 %
            let nearest = undamped.iter().map(|f| (f - mode.frequency_hz).abs() / mode.frequency_hz).fold(f64::INFINITY, f64::min);
            assert!(nearest < 0.01, "{} (locked {locked}): {mode:?} is {nearest:.3e} from the undamped frequencies {undamped:?}", R::INFO.name);
        }
        assert!(!elastic.is_empty());
    }
    let zeros = model.transmission_zeros(robot).unwrap();
    assert_eq!(zeros.len(), 2 * (N - M) + M, "{}: the zero dynamics and one zero per damped gearbox", R::INFO.name);
    for s in &zeros {
        let at = smallest_scaled(rosenbrock(robot, &model, *s));
        let near = smallest_scaled(rosenbrock(robot, &model, *s * 1.05 + Complex::new(1.0, 1.0)));
        assert!(at < 1e-7 * near, "{}: zero {s} leaves the Rosenbrock matrix regular ({at:.3e} against {near:.3e})", R::INFO.name);
    }
    model
}

#[test]
fn the_paper_robot_linearised_at_rest() {
    let robot = Planar5dof::nominal();
    let model = check(&robot, SVector::from([0.0, 0.3]));
    let free = model.modes(false).unwrap();
    let first = free.iter().find(|m| m.damping.is_some_and(|z| z > 0.0)).unwrap();
    // the first free mode as the paper's Fig. 4 shows it: a resonance of the tool's response to u1
    let tool = |f: f64| model.acceleration_responses(&robot, f).unwrap().1[0];
    let peak = tool(first.frequency_hz);
    assert!(peak > 10.0 * tool(first.frequency_hz * 0.9) && peak > 10.0 * tool(first.frequency_hz * 1.1), "no resonance at {first:?}");
    println!("planar5dof: free {free:?}\nlocked {:?}\nzeros {:?}", model.modes(true).unwrap(), model.transmission_zeros(&robot).unwrap());
}

#[test]
fn a_non_minimum_phase_robot_has_a_zero_on_the_right() {
    let robot = Spatial3r::nominal();
    let model = check(&robot, SVector::from([0.3, 0.3, 0.3]));
    let zeros = model.transmission_zeros(&robot).unwrap();
    assert!(zeros[0].re > 100.0, "{zeros:?}");
    println!("spatial3r zeros {zeros:?}");
}
