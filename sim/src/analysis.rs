//! Linear analysis at a rest state: natural frequencies of the elastic modes.

use flexdae_model::{Model, State};
use nalgebra::{DMatrix, SymmetricEigen};

/// Natural frequencies (Hz, ascending) of the model linearised at the rest state
/// `x`, undamped: `M x'' + K x = 0` with `M = diag(M_a, M_m)` and `K` from the
/// springs (central differences of the spring forces; exact for linear springs)
/// and gravity. With `locked_motors` the motor coordinates are held (an ideal
/// position loop), else they are free and the rigid-body modes appear as zeros.
pub fn natural_frequencies<const N: usize, const M: usize, R: Model<N, M>>(
    robot: &R,
    x: &State<N, M>,
    locked_motors: bool,
) -> Vec<f64> {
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
    let mut frequencies: Vec<f64> = SymmetricEigen::new((&reduced + reduced.transpose()) / 2.0)
        .eigenvalues
        .iter()
        .map(|w2| w2.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
        .collect();
    frequencies.sort_by(f64::total_cmp);
    frequencies
}
