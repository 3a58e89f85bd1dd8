//! Boundary conditions of stable inversion at a rest state.
//!
//! With the output held, the BDF equations linearised at rest leave the arm
//! free only in the null space `T` of `dGamma/dq_a`, `dq_a = T eta`, and the
//! elastic rows give the recurrence `sum_i E B_i T eta_{n-i} = 0`, `i = 0..2k`,
//! with `B_i = beta_i / h^2 M_a + alpha_i / h D + [i = 0] (K - dg/dq_a)` (BDF
//! applied to positions, then to velocities). Its companion matrix `Phi` maps
//! the last `2k` samples one sample on; roots outside the unit circle are the
//! unstable zero dynamics as the discretisation has them (`ln|zeta| / h`
//! tends to the continuous pole). The spectral projector onto them comes from
//! the matrix sign function of the Cayley transform `(Phi + I)(Phi - I)^-1`.
//!
//! Stable inversion pins the stable part at the start (the robot comes from
//! rest along its unstable manifold) and the unstable part at the end.

use flexdae_model::{Model, State, Trig};
use flexdae_solver::RowRoles;
use flexdae_solver::linalg::smallest_eigenvectors;
use nalgebra::{DMatrix, SVector};

/// Why the boundary conditions could not be set up at a rest state.
#[derive(Debug, Clone, PartialEq)]
pub enum BoundaryError {
    /// `dGamma/dq_a` has rank below `M` at the rest state.
    OutputRank,
    /// The elastic rows do not determine the internal motion (`E B_0 T` is
    /// singular): the decoupling matrix is rank deficient.
    Decoupling,
    /// A root of the internal dynamics lies on the unit circle (an undamped
    /// or rigid internal mode), which has no stable/unstable split.
    Dichotomy,
}

impl std::fmt::Display for BoundaryError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::OutputRank => "the output Jacobian dGamma/dq_a has rank below the number of outputs",
            Self::Decoupling => "the elastic rows do not determine the internal motion (rank-deficient decoupling)",
            Self::Dichotomy => "an internal mode neither grows nor decays (a root on the unit circle): no stable/unstable split",
        })
    }
}

impl std::error::Error for BoundaryError {}

/// The linearised internal dynamics at one rest state, as boundary rows.
#[derive(Debug, Clone)]
pub(crate) struct RestBoundary<const N: usize> {
    /// The rest positions.
    pub q_rest: SVector<f64, N>,
    /// Orthonormal basis of the null space of `dGamma/dq_a` (`N x f`).
    pub basis: DMatrix<f64>,
    /// The arm's damping matrix (see [`damping`]).
    pub damping: nalgebra::SMatrix<f64, N, N>,
    /// `R_i = E B_i T`, `i = 0..2k`: `sum_i R_i eta_{n-i} = -sum_i G_i dz_{n-i}`.
    pub recurrence: Vec<DMatrix<f64>>,
    /// `G_i = E B_i C^+`: how the reference's deviation from rest drives it.
    pub reference_input: Vec<DMatrix<f64>>,
    /// The companion matrix of the recurrence (`2k f` square).
    pub phi: DMatrix<f64>,
    /// Rows that vanish on the unstable subspace: `rows X = 0` pins the stable part
    /// of the stacked history `X = [eta_n; eta_n-1; ..; eta_n-2k+1]`.
    pub stable_rows: DMatrix<f64>,
    /// Rows that vanish on the stable subspace (pin the unstable part).
    pub unstable_rows: DMatrix<f64>,
    /// Growth rates `ln|zeta| / h` (1/s) of the unstable roots, ascending.
    pub unstable_rates: Vec<f64>,
    /// Decay rates `-ln|zeta| / h` (1/s) of the stable principal roots, ascending.
    pub stable_rates: Vec<f64>,
}

/// `M_a`, the damping `D` and the stiffness `K - dg/dq_a` at a state: the
/// pieces of every Jacobian block (the iteration matrix is linear in `c_v`, `c_a`).
pub(crate) struct Pieces<const N: usize, const M: usize> {
    pub mass: nalgebra::SMatrix<f64, N, N>,
    pub damping: nalgebra::SMatrix<f64, N, N>,
    pub stiffness: nalgebra::SMatrix<f64, N, N>,
    pub dz_dq_a: nalgebra::SMatrix<f64, M, N>,
    pub residual: SVector<f64, N>,
    pub output_error: SVector<f64, M>,
}

/// The damping matrix `D` of the arm: the iteration matrix's slope in `c_v`.
/// The spec's dampers are linear, so it is the same at every state.
pub(crate) fn damping<const N: usize, const M: usize, R: Model<N, M>>(robot: &R, x: &State<N, M>, z: &SVector<f64, M>) -> nalgebra::SMatrix<f64, N, N> {
    let (trig, a) = (Trig::of(&x.q_a), SVector::zeros());
    robot.newton_system(x, &a, 1.0, 0.0, z, &trig).newton_matrix - robot.newton_system(x, &a, 0.0, 0.0, z, &trig).newton_matrix
}

impl<const N: usize, const M: usize> Pieces<N, M> {
    pub fn at<R: Model<N, M>>(robot: &R, x: &State<N, M>, a_a: &SVector<f64, N>, z: &SVector<f64, M>, damping: &nalgebra::SMatrix<f64, N, N>) -> Self {
        let still = robot.newton_system(x, a_a, 0.0, 0.0, z, &Trig::of(&x.q_a));
        Self {
            mass: robot.mass_matrix(&x.q_a),
            damping: *damping,
            stiffness: still.newton_matrix,
            dz_dq_a: still.dz_dq_a,
            residual: still.r,
            output_error: still.output_error,
        }
    }

    /// `dr/dq_{n-i}` for the position weight `beta / h^2`, the velocity weight
    /// `alpha / h` and whether the stiffness enters (`i = 0`).
    pub fn block(&self, acceleration_weight: f64, velocity_weight: f64, current: bool) -> nalgebra::SMatrix<f64, N, N> {
        let mut b = self.mass * acceleration_weight + self.damping * velocity_weight;
        if current {
            b += self.stiffness;
        }
        b
    }
}

/// Orthonormal basis of the `free`-dimensional null space of `c`.
pub(crate) fn null_space(c: &DMatrix<f64>, free: usize) -> Option<DMatrix<f64>> {
    smallest_eigenvectors(c.transpose() * c, free)
}

/// The matrix sign function by the scaled Newton iteration `S <- (c S + (c S)^-1) / 2`.
fn sign(mut s: DMatrix<f64>) -> Option<DMatrix<f64>> {
    for _ in 0..100 {
        let inverse = s.clone().try_inverse()?;
        // determinant scaling keeps the iteration fast for eigenvalues far from +-1
        let det = s.clone().lu().determinant().abs();
        let c = if det.is_finite() && det > 0.0 { det.powf(-1.0 / s.nrows() as f64) } else { 1.0 };
        let next = (&s * c + inverse / c) / 2.0;
        let change = (&next - &s).amax() / next.amax().max(1.0);
        s = next;
        // quadratic convergence: past 1e-10 the next change is at rounding
        // (1e-11 for the 40 x 40 matrix of spatial3r at BDF 4)
        if change < 1e-10 {
            return Some(s);
        }
    }
    None
}

/// Orthonormal rows spanning the row space of the projector `p`.
fn row_basis(p: &DMatrix<f64>) -> DMatrix<f64> {
    let svd = p.clone().svd(false, true);
    let v_t = svd.v_t.unwrap_or_else(|| DMatrix::zeros(0, p.ncols()));
    let kept: Vec<usize> = (0..svd.singular_values.len()).filter(|&i| svd.singular_values[i] > 0.5).collect();
    DMatrix::from_fn(kept.len(), p.ncols(), |i, j| v_t[(kept[i], j)])
}

impl<const N: usize> RestBoundary<N> {
    /// The boundary rows at the rest state `x` with output `z`, for the BDF
    /// weights `alpha` (positions to velocities, `k + 1` entries) and `beta`
    /// (positions to accelerations, `2k + 1`).
    pub fn at_rest<const M: usize, R: Model<N, M>>(
        robot: &R,
        roles: &RowRoles<N, M>,
        x: &State<N, M>,
        z: &SVector<f64, M>,
        h: f64,
        alpha: &[f64],
        beta: &[f64],
    ) -> Result<Self, BoundaryError> {
        let free = N - M;
        let depth = beta.len() - 1;
        let dim = depth * free;
        let damping = damping(robot, x, z);
        let pieces = Pieces::at(robot, x, &SVector::zeros(), z, &damping);
        let c = DMatrix::from_fn(M, N, |i, j| pieces.dz_dq_a[(i, j)]);
        let basis = if free == 0 { DMatrix::zeros(N, 0) } else { null_space(&c, free).ok_or(BoundaryError::OutputRank)? };
        let q_rest = x.q_a;
        if free == 0 {
            let empty = DMatrix::zeros(0, 0);
            return Ok(Self {
                q_rest,
                basis,
                damping,
                recurrence: Vec::new(),
                reference_input: Vec::new(),
                phi: empty.clone(),
                stable_rows: empty.clone(),
                unstable_rows: empty,
                unstable_rates: Vec::new(),
                stable_rates: Vec::new(),
            });
        }
        // the elastic rows of each B_i, and the reference's way in: dq = T eta + C^+ dz
        let elastic_rows = |i: usize| {
            let b = pieces.block(beta[i] / (h * h), alpha.get(i).copied().unwrap_or(0.0) / h, i == 0);
            DMatrix::from_fn(free, N, |r, col| b[(roles.elastic()[r], col)])
        };
        let c_plus = c.transpose() * (&c * c.transpose()).try_inverse().ok_or(BoundaryError::OutputRank)?;
        let recurrence: Vec<DMatrix<f64>> = (0..=depth).map(|i| elastic_rows(i) * &basis).collect();
        let reference_input: Vec<DMatrix<f64>> = (0..=depth).map(|i| elastic_rows(i) * &c_plus).collect();
        let lead = recurrence[0].clone().lu();
        let mut phi = DMatrix::zeros(dim, dim);
        for (i, r_i) in recurrence.iter().enumerate().skip(1) {
            let block = lead.solve(r_i).ok_or(BoundaryError::Decoupling)?;
            phi.view_mut((0, (i - 1) * free), (free, free)).copy_from(&(-block));
        }
        for r in free..dim {
            phi[(r, r - free)] = 1.0;
        }
        let (unstable_rates, stable_rates) = rates(&phi, h, free)?;
        let identity = DMatrix::identity(dim, dim);
        let cayley = (&phi + &identity) * (&phi - &identity).try_inverse().ok_or(BoundaryError::Dichotomy)?;
        let s = sign(cayley).ok_or(BoundaryError::Dichotomy)?;
        let unstable_projector = (&identity + &s) / 2.0;
        let stable_projector = (&identity - &s) / 2.0;
        Ok(Self {
            q_rest,
            basis,
            damping,
            recurrence,
            reference_input,
            phi,
            stable_rows: row_basis(&stable_projector),
            unstable_rows: row_basis(&unstable_projector),
            unstable_rates,
            stable_rates,
        })
    }

    /// Number of unstable roots.
    pub fn unstable(&self) -> usize {
        self.unstable_rows.nrows()
    }
}

/// Growth rates of the roots outside the unit circle, and decay rates of the
/// `2 f` slowest roots inside (the principal ones; the BDF's parasitic roots
/// decay within a few samples), both ascending.
fn rates(phi: &DMatrix<f64>, h: f64, free: usize) -> Result<(Vec<f64>, Vec<f64>), BoundaryError> {
    let schur = nalgebra::Schur::try_new(phi.clone(), f64::EPSILON, 100_000).ok_or(BoundaryError::Dichotomy)?;
    let logs: Vec<f64> = schur.complex_eigenvalues().iter().map(|zeta| zeta.norm().ln() / h).collect();
    if logs.iter().any(|r| r.abs() * h < 1e-9) {
        return Err(BoundaryError::Dichotomy);
    }
    let mut unstable: Vec<f64> = logs.iter().copied().filter(|r| *r > 0.0).collect();
    let mut stable: Vec<f64> = logs.iter().filter(|r| **r < 0.0).map(|r| -r).collect();
    unstable.sort_by(f64::total_cmp);
    stable.sort_by(f64::total_cmp);
    stable.truncate((2 * free).saturating_sub(unstable.len()));
    Ok((unstable, stable))
}
