//! At small amplitude the noncausal torque is the exact bounded inverse of the
//! linearised robot: `U(w) = G(jw)^-1 Z(w)` over a long, padded FFT window
//! (the frequency-domain stable inversion, which needs no boundary conditions).

use flexdae_inversion::{NoncausalOptions, solve_noncausal};
use flexdae_model::{Model, State};
use flexdae_sim::profile::{Motion, PolynomialStep};
use flexdae_spatial3r::Spatial3r;
use nalgebra::{Complex, DMatrix, DVector, SVector, Vector3};
use rustfft::FftPlanner;

const N: usize = 8;
const M: usize = 3;
const H: f64 = 0.0005;

/// The model's equations `[arm residual; J_m a_m - tau_m]` in `x = (q_a, q_m)`,
/// its speeds and accelerations: zero but for `u` on the motor rows.
fn equations(robot: &Spatial3r, x: &[f64], v: &[f64], a: &[f64]) -> DVector<f64> {
    let state = State::<N, M> {
        q_a: SVector::from_column_slice(&x[..N]),
        q_m: SVector::from_column_slice(&x[N..]),
        v_a: SVector::from_column_slice(&v[..N]),
        v_m: SVector::from_column_slice(&v[N..]),
    };
    let arm = robot.arm_residual(&state, &SVector::from_column_slice(&a[..N]));
    let motor = robot.motor_torque(&state, &SVector::from_column_slice(&a[N..]));
    DVector::from_iterator(N + M, arm.iter().chain(motor.iter()).copied())
}

/// `(mass, damping, stiffness)` of the equations linearised at rest in `x0`
/// (central differences).
fn linearised(robot: &Spatial3r, x0: &[f64]) -> [DMatrix<f64>; 3] {
    let zero = vec![0.0; N + M];
    std::array::from_fn(|which| {
        let mut jacobian = DMatrix::zeros(N + M, N + M);
        for j in 0..N + M {
            let step = 1e-6;
            let shifted = |sign: f64| {
                let mut p = [x0.to_vec(), zero.clone(), zero.clone()];
                p[2 - which][j] += sign * step;
                equations(robot, &p[0], &p[1], &p[2])
            };
            jacobian.set_column(j, &((shifted(1.0) - shifted(-1.0)) / (2.0 * step)));
        }
        jacobian
    })
}

#[test]
fn a_small_move_matches_the_frequency_domain_inverse() {
    let robot = Spatial3r::nominal();
    let mut guess = SVector::<f64, N>::zeros();
    for (k, dof) in Spatial3r::INFO.dofs.iter().enumerate() {
        if Spatial3r::INFO.motors.contains(dof) {
            guess[k] = 0.3;
        }
    }
    let z0 = robot.output(&guess);
    // 1 mm out and back along a skew direction, C^6, rest to rest
    let (up, down) = (PolynomialStep::new(1e-3, 0.15, 6), PolynomialStep::new(1e-3, 0.15, 6));
    let direction = Vector3::new(0.3, 1.0, 0.5).normalize();
    let bump = |t: f64| up.at(t)[0] - down.at(t - 0.25)[0];
    let z: Vec<SVector<f64, M>> = (0..=(0.4 / H) as usize).map(|k| z0 + direction * bump(k as f64 * H)).collect();
    let options = NoncausalOptions { post_actuation: Some(0.2), ..NoncausalOptions::default() };
    // BDF 2: on this 35 N m signal BDF 4's amplified rounding (3.4 N m second
    // differences against 0.20 at BDF 2, on 900 N m of static torque) would
    // dominate the comparison (2.6 %; BDF 2: 0.40 %)
    let solution = solve_noncausal(&robot, H, 2, &z, &guess, &options).unwrap();
    let x0 = solution.states[0];
    let u_static = solution.u[0];

    // the linear inverse over 2^14 samples centred on the move
    let length = 1 << 14;
    let first = -((length / 2) as f64) * H;
    let rest: Vec<f64> = x0.q_a.iter().chain(x0.q_m.iter()).copied().collect();
    let [mass, damping, stiffness] = linearised(&robot, &rest);
    let c = robot.output_jacobian(&x0.q_a);
    // one column per output, one row per sample (then per frequency)
    let mut spectra = DMatrix::from_fn(length, M, |k, i| Complex::new(direction[i] * bump(first + k as f64 * H), 0.0));
    let mut planner = FftPlanner::new();
    let (forward, inverse) = (planner.plan_fft_forward(length), planner.plan_fft_inverse(length));
    for mut column in spectra.column_iter_mut() {
        forward.process(column.as_mut_slice());
    }
    for k in 0..length {
        // the motors are free (a rigid rotation about the base axis): at zero
        // frequency G^-1 is the limit, taken a thousandth of a bin away
        let f = if k == 0 {
            1e-3
        } else if k < length / 2 {
            k as f64
        } else {
            k as f64 - length as f64
        };
        let s = Complex::new(0.0, 2.0 * std::f64::consts::PI * f / (length as f64 * H));
        let pencil = mass.map(|v| Complex::new(v, 0.0)) * (s * s) + damping.map(|v| Complex::new(v, 0.0)) * s + stiffness.map(|v| Complex::new(v, 0.0));
        let solved = pencil.try_inverse().unwrap();
        // G = C P^-1 B: outputs from the motor rows' inputs
        let g = DMatrix::from_fn(M, M, |i, j| (0..N).map(|r| Complex::new(c[(i, r)], 0.0) * solved[(r, N + j)]).sum::<Complex<f64>>());
        let uk = g.lu().solve(&spectra.row(k).transpose()).unwrap();
        spectra.set_row(k, &uk.transpose());
    }
    for mut column in spectra.column_iter_mut() {
        inverse.process(column.as_mut_slice());
    }

    let (mut worst, mut scale) = (0.0_f64, 0.0_f64);
    for (t, u) in solution.t.iter().zip(&solution.u) {
        let k = ((t - first) / H).round() as usize;
        for i in 0..M {
            let linear = u_static[i] + spectra[(k, i)].re / length as f64;
            worst = worst.max((u[i] - linear).abs());
            scale = scale.max((u[i] - u_static[i]).abs());
        }
    }
    println!("noncausal against the FFT inverse: {worst:.3e} N m of {scale:.3e} N m ({:.3} %)", 100.0 * worst / scale);
    assert!(worst < 1e-2 * scale, "{worst:.3e} of {scale:.3e} N m");
}
