//! Helpers shared by the cross-crate tests: random parameters and states, and
//! central finite differences.

/// The README, whose Rust example runs as a doctest.
#[doc = include_str!("../../README.md")]
pub mod readme {}

use flexdae_model::{RobotInfo, State};
use nalgebra::{DMatrix, DVector, SVector};
use rand::{Rng, SeedableRng, rngs::StdRng};

/// Deterministic random source for a test.
pub fn rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

/// Random but physical parameter values for `info`: positive masses, positive
/// definite inertias, springs and dampers of realistic size.
pub fn random_parameters(info: &RobotInfo, rng: &mut StdRng) -> Vec<f64> {
    info.parameter_names
        .iter()
        .map(|name| {
            let last = name.rsplit('.').next().unwrap_or(name);
            if name.ends_with(".mass") {
                rng.random_range(5.0..100.0)
            } else if name.contains(".inertia.") && !name.contains(".motor.") {
                match last {
                    "xx" | "yy" | "zz" => rng.random_range(2.0..6.0),
                    _ => rng.random_range(-0.5..0.5), // diagonally dominant: positive definite
                }
            } else if name.ends_with(".motor.inertia") {
                rng.random_range(10.0..100.0)
            } else if name.contains(".stiffness") {
                rng.random_range(1.0e4..1.0e5)
            } else if name.ends_with(".damping") {
                rng.random_range(10.0..100.0)
            } else if name.starts_with("gravity.") {
                rng.random_range(-10.0..10.0)
            } else {
                rng.random_range(-1.0..1.0) // com, length, tool offset
            }
        })
        .collect()
}

/// A vector with entries uniform in `[-scale, scale]`.
pub fn random_vector<const K: usize>(rng: &mut StdRng, scale: f64) -> SVector<f64, K> {
    SVector::from_fn(|_, _| rng.random_range(-scale..scale))
}

/// A random state: positions within a radian, speeds within 2 rad/s.
pub fn random_state<const N: usize, const M: usize>(rng: &mut StdRng) -> State<N, M> {
    let q_a = random_vector(rng, 1.0);
    State { q_a, q_m: random_vector(rng, 1.0), v_a: random_vector(rng, 2.0), v_m: random_vector(rng, 2.0) }
}

/// Central-difference Jacobian of `f` at `x`.
pub fn finite_difference(f: impl Fn(&DVector<f64>) -> DVector<f64>, x: &DVector<f64>) -> DMatrix<f64> {
    let rows = f(x).len();
    let mut jac = DMatrix::zeros(rows, x.len());
    for j in 0..x.len() {
        let h = 1e-5 * x[j].abs().max(1.0);
        let (mut plus, mut minus) = (x.clone(), x.clone());
        plus[j] += h;
        minus[j] -= h;
        jac.set_column(j, &((f(&plus) - f(&minus)) / (2.0 * h)));
    }
    jac
}

/// Largest column-wise relative difference between an analytic Jacobian and a
/// finite-difference one: `max_j |A_j - F_j|_inf / max(|A_j|_inf, |F_j|_inf, floor)`.
/// The floor keeps structurally tiny columns from dividing by rounding noise.
pub fn relative_error(analytic: &DMatrix<f64>, fd: &DMatrix<f64>, floor: f64) -> f64 {
    assert_eq!(analytic.shape(), fd.shape(), "Jacobian shapes differ");
    (0..analytic.ncols())
        .map(|j| {
            let (a, f) = (analytic.column(j), fd.column(j));
            let scale = a.amax().max(f.amax()).max(floor);
            (a - f).amax() / scale
        })
        .fold(0.0, f64::max)
}

/// A dynamic copy of a fixed-size matrix.
pub fn dynamic<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> DMatrix<f64> {
    DMatrix::from_column_slice(R, C, m.as_slice())
}
