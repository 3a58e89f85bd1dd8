//! Linear analysis: natural frequencies of the elastic modes at a rest state,
//! and the zero dynamics (the minimum-phase check) at any state.

use flexdae_model::{Model, State};
use flexdae_solver::RowRoles;
use nalgebra::{DMatrix, SymmetricEigen};

/// Natural frequencies (Hz, ascending) of the model linearised at the rest state
/// `x`, undamped: `M x'' + K x = 0` with `M = diag(M_a, M_m)` and `K` from the
/// springs (central differences of the spring forces; exact for linear springs)
/// and gravity. With `locked_motors` the motor coordinates are held (an ideal
/// position loop), else they are free and the rigid-body modes appear as zeros.
pub fn natural_frequencies<const N: usize, const M: usize, R: Model<N, M>>(robot: &R, x: &State<N, M>, locked_motors: bool) -> Vec<f64> {
    let dim = if locked_motors { N } else { N + M };
    let force = |q: &DMatrix<f64>| -> DMatrix<f64> {
        let mut y = *x;
        for i in 0..N {
            y.q_a[i] = q[i];
        }
        if !locked_motors {
            for j in 0..M {
                y.q_m[j] = q[N + j];
            }
        }
        let (tau_a, tau_m) = robot.spring_forces(&y);
        let g = robot.gravity(&y.q_a);
        DMatrix::from_fn(dim, 1, |i, _| if i < N { tau_a[i] + g[i] } else { tau_m[i - N] })
    };
    let q0 = DMatrix::from_fn(dim, 1, |i, _| if i < N { x.q_a[i] } else { x.q_m[i - N] });
    let mut stiffness = DMatrix::zeros(dim, dim);
    for j in 0..dim {
        let step = 1e-6;
        let (mut plus, mut minus) = (q0.clone(), q0.clone());
        plus[j] += step;
        minus[j] -= step;
        stiffness.set_column(j, &(-(force(&plus) - force(&minus)) / (2.0 * step)).column(0));
    }
    let stiffness = (&stiffness + stiffness.transpose()) / 2.0;
    let terms = robot.dynamics_terms(x);
    let mass = DMatrix::from_fn(dim, dim, |i, j| match (i < N, j < N) {
        (true, true) => terms.m_a[(i, j)],
        (false, false) if i == j => terms.m_m[i - N],
        _ => 0.0,
    });
    let Some(cholesky) = mass.cholesky() else { return Vec::new() };
    let l_inv = cholesky.l().try_inverse().unwrap_or_else(|| DMatrix::zeros(dim, dim));
    let reduced = &l_inv * stiffness * l_inv.transpose();
    let mut frequencies: Vec<f64> =
        SymmetricEigen::new((&reduced + reduced.transpose()) / 2.0).eigenvalues.iter().map(|w2| w2.max(0.0).sqrt() / (2.0 * std::f64::consts::PI)).collect();
    frequencies.sort_by(f64::total_cmp);
    frequencies
}

pub use flexdae_solver::zero_dynamics::{ZeroDynamicsError, zero_dynamics};

/// The oscillation frequency (Hz) of a pole in 1/s.
pub fn frequency_hz(pole: &nalgebra::Complex<f64>) -> f64 {
    pole.im.abs() / (2.0 * std::f64::consts::PI)
}

/// The decoupling matrix `dGamma/dq_a M_a^-1 B` at a state (`B`: the motor
/// DOFs), through which the motors' gearbox torques reach the output's
/// acceleration. Rows and columns are scaled to unit length before its
/// singular values are taken, so that metres and radians weigh alike.
#[derive(Debug, Clone, PartialEq)]
pub struct Decoupling {
    /// Singular values of the scaled matrix, descending.
    pub singular_values: Vec<f64>,
    /// Singular values of the matrix itself (output units per unit force), descending.
    pub unscaled_singular_values: Vec<f64>,
    /// How many are above [`DECOUPLING_RANK_TOLERANCE`] of the largest.
    pub rank: usize,
    /// The output directions the motors cannot reach: one unit vector per
    /// missing rank, entries in the order of the outputs.
    pub lost: Vec<Vec<f64>>,
}

/// Relative size below which a scaled decoupling singular value counts as zero
/// (the badly conditioned but invertible 18-DOF chain of the scaling study has
/// 4.6e-7).
pub const DECOUPLING_RANK_TOLERANCE: f64 = 1e-10;

/// The decoupling matrix at `x`. Rank below `M` means the output cannot be
/// inverted as an index-3 DAE (for instance elastic DOFs behind the last
/// motor with all six pose outputs, or a kinematic singularity); `None` when
/// `M_a` is singular.
pub fn decoupling<const N: usize, const M: usize, R: Model<N, M>>(robot: &R, x: &State<N, M>) -> Option<Decoupling> {
    let motors = RowRoles::of::<R>()?.motor_dof;
    let m_inv = robot.mass_matrix(&x.q_a).try_inverse()?;
    let c = robot.output_jacobian(&x.q_a);
    let mut d = DMatrix::from_fn(M, M, |i, j| (0..N).map(|k| c[(i, k)] * m_inv[(k, motors[j])]).sum::<f64>());
    let mut unscaled_singular_values: Vec<f64> = d.singular_values().iter().copied().collect();
    unscaled_singular_values.sort_by(|a, b| b.total_cmp(a));
    let row_scale: Vec<f64> = (0..M).map(|i| d.row(i).norm()).collect();
    for (i, s) in row_scale.iter().enumerate() {
        if *s > 0.0 {
            d.row_mut(i).scale_mut(1.0 / s);
        }
    }
    for mut column in d.column_iter_mut() {
        let norm = column.norm();
        if norm > 0.0 {
            column /= norm;
        }
    }
    let svd = d.svd(true, false);
    let u = svd.u?;
    let mut order: Vec<usize> = (0..M).collect();
    order.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let singular_values: Vec<f64> = order.iter().map(|&i| svd.singular_values[i]).collect();
    let largest = singular_values.first().copied().unwrap_or(0.0);
    let rank = singular_values.iter().filter(|s| **s > DECOUPLING_RANK_TOLERANCE * largest).count();
    // a lost direction in the scaled rows, back in output units
    let lost = order[rank..]
        .iter()
        .map(|&i| {
            let v: Vec<f64> = (0..M).map(|r| if row_scale[r] > 0.0 { u[(r, i)] / row_scale[r] } else { u[(r, i)] }).collect();
            // unit length, its largest entry positive
            let largest = v.iter().copied().fold(0.0_f64, |m, a| if a.abs() > m.abs() { a } else { m });
            let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt() * largest.signum();
            v.iter().map(|a| a / norm).collect()
        })
        .collect();
    Some(Decoupling { singular_values, unscaled_singular_values, rank, lost })
}

/// The lost directions of a [`Decoupling`] as text: `0.707 rx + 0.707 ry; ..`.
pub fn lost_directions(decoupling: &Decoupling, outputs: &[&str]) -> String {
    let direction = |v: &Vec<f64>| {
        let terms: Vec<String> = v.iter().zip(outputs).filter(|(a, _)| a.abs() > 1e-3).map(|(a, name)| format!("{a:+.3} {name}")).collect();
        terms.join(" ")
    };
    decoupling.lost.iter().map(direction).collect::<Vec<_>>().join("; ")
}
