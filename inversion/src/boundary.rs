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

use flexdae_model::{Model, State};
use flexdae_solver::RowRoles;
use flexdae_solver::linalg::smallest_eigenvectors;
use nalgebra::{Complex, DMatrix, SVector};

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
    /// The BDF makes decaying internal modes grow: they lie in its
    /// instability region (BDF 3-6 near the imaginary axis, lightly damped
    /// modes with `|h s|` of order 1). Their frequencies, Hz.
    Unresolved {
        /// The BDF order.
        order: usize,
        /// The sample time, s.
        h: f64,
        /// Frequencies of the modes, Hz, ascending.
        frequencies_hz: Vec<f64>,
    },
    /// BDF 3-6 represent an unstable zero neither as growing about as fast
    /// (its root keeping half its growth per sample or more) nor as a
    /// decaying mode (its root within 0.99 of the origin): for a real zero,
    /// `h s` between 3.09 and 10.81 for BDF 4, where its root is negative and
    /// close to the unit circle (near the imaginary axis BDF 3-6 amplify, and
    /// resolve a zero). Found on an imported Panda near a kinematic
    /// singularity (+15 500 1/s at h = 0.5 ms).
    UnresolvedZero {
        /// The BDF order.
        order: usize,
        /// The sample time, s.
        h: f64,
        /// Growth rates `Re s` of the zeros, 1/s, ascending.
        rates: Vec<f64>,
        /// Their roots' largest `|h s|`.
        largest_hs: f64,
        /// A sample time at which the BDF resolves them all, s
        /// ([`resolving_sample_time`]).
        resolving_h: f64,
    },
}

impl std::fmt::Display for BoundaryError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::OutputRank => f.write_str("the output Jacobian dGamma/dq_a has rank below the number of outputs"),
            Self::Decoupling => f.write_str("the elastic rows do not determine the internal motion (rank-deficient decoupling)"),
            Self::Dichotomy => f.write_str("an internal mode neither grows nor decays (a root on the unit circle): no stable/unstable split"),
            Self::Unresolved { order, h, frequencies_hz } => {
                let list: Vec<String> = frequencies_hz.iter().map(|v| format!("{v:.0}")).collect();
                write!(
                    f,
                    "BDF {order} at h = {h} s makes {} decaying internal mode(s) grow, at [{}] Hz (they lie in its instability \
                     region): choose a lower order (BDF 1-2 have none) or a smaller h",
                    list.len(),
                    list.join(", ")
                )
            }
            Self::UnresolvedZero { order, h, rates, largest_hs, resolving_h } => {
                let list: Vec<String> = rates.iter().map(|v| format!("{v:+.0}")).collect();
                write!(
                    f,
                    "BDF {order} at h = {h} s does not resolve the unstable zero(s) at [{}] 1/s (|h s| up to {largest_hs:.2}): its root \
                     lies near the unit circle; a sample time of {resolving_h:.2e} s resolves them",
                    list.join(", "),
                )
            }
        }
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
    /// Rows that vanish on the unstable subspace: `rows X = 0` pins the stable part
    /// of the stacked history `X = [eta_n; eta_n-1; ..; eta_n-2k+1]`.
    pub stable_rows: DMatrix<f64>,
    /// Rows that vanish on the stable subspace (pin the unstable part).
    pub unstable_rows: DMatrix<f64>,
    /// Growth rates `ln|zeta| / h` (1/s) of the unstable roots, ascending.
    pub unstable_rates: Vec<f64>,
    /// Decay rates `-ln|zeta| / h` (1/s) of the stable principal roots, ascending.
    pub stable_rates: Vec<f64>,
    /// Unstable zeros too fast for the sample time, damped by the BDF ([`Roots::damped_zeros`]).
    pub damped_zeros: Vec<f64>,
}

/// The exact derivatives of the arm residual at a state, `dr/da_a = M_a`,
/// `dr/dv_a` and `dr/dq_a` (motion terms included, so that Newton over the
/// window converges quadratically): the pieces of every Jacobian block.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Slopes<const N: usize> {
    pub mass: nalgebra::SMatrix<f64, N, N>,
    pub damping: nalgebra::SMatrix<f64, N, N>,
    pub stiffness: nalgebra::SMatrix<f64, N, N>,
}

impl<const N: usize> Slopes<N> {
    pub fn at<const M: usize, R: Model<N, M>>(robot: &R, x: &State<N, M>, a_a: &SVector<f64, N>) -> Self {
        let slopes = robot.arm_residual_jacobians(x, a_a);
        Self { mass: robot.mass_matrix(&x.q_a), damping: slopes.dv_a, stiffness: slopes.dq_a }
    }

    /// `(1 - w) self + w other`.
    pub fn blend(&self, other: &Self, w: f64) -> Self {
        Self {
            mass: self.mass * (1.0 - w) + other.mass * w,
            damping: self.damping * (1.0 - w) + other.damping * w,
            stiffness: self.stiffness * (1.0 - w) + other.stiffness * w,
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

/// The elastic rows linearised at a rest state with the output held, as the
/// recurrence of the internal steps: the pieces of [`RestBoundary`] before
/// its split, and alone what follows the roots along a path.
pub(crate) struct Recurrence {
    basis: DMatrix<f64>,
    phi: DMatrix<f64>,
}

impl Recurrence {
    /// At the rest state `x`, for the BDF weights of [`RestBoundary::at_rest`].
    pub fn at_rest<const N: usize, const M: usize, R: Model<N, M>>(
        robot: &R,
        roles: &RowRoles<N, M>,
        x: &State<N, M>,
        h: f64,
        alpha: &[f64],
        beta: &[f64],
    ) -> Result<Self, BoundaryError> {
        let (free, depth) = (N - M, beta.len() - 1);
        if free == 0 {
            return Ok(Self { basis: DMatrix::zeros(N, 0), phi: DMatrix::zeros(0, 0) });
        }
        let dz_dq_a = robot.output_jacobian(&x.q_a);
        let c = DMatrix::from_fn(M, N, |i, j| dz_dq_a[(i, j)]);
        let basis = null_space(&c, free).ok_or(BoundaryError::OutputRank)?;
        let slopes = Slopes::at(robot, x, &SVector::zeros());
        // the elastic rows of each B_i on the internal steps, dq = T eta
        let elastic_rows = |i: usize| {
            let b = slopes.block(beta[i] / (h * h), alpha.get(i).copied().unwrap_or(0.0) / h, i == 0);
            DMatrix::from_fn(free, N, |r, col| b[(roles.elastic()[r], col)])
        };
        let recurrence: Vec<DMatrix<f64>> = (0..=depth).map(|i| elastic_rows(i) * &basis).collect();
        let lead = recurrence[0].clone().lu();
        let dim = depth * free;
        let mut phi = DMatrix::zeros(dim, dim);
        for (i, r_i) in recurrence.iter().enumerate().skip(1) {
            let block = lead.solve(r_i).ok_or(BoundaryError::Decoupling)?;
            phi.view_mut((0, (i - 1) * free), (free, free)).copy_from(&(-block));
        }
        for r in free..dim {
            phi[(r, r - free)] = 1.0;
        }
        Ok(Self { basis, phi })
    }

    /// Its roots outside the unit circle, nearest it first, each with the
    /// zero it stands for ([`continuous_eigenvalue`]). `None` when the
    /// eigenvalues are not found.
    pub fn unstable_zeros(&self, h: f64, alpha: &[f64]) -> Option<Vec<(Complex<f64>, Complex<f64>)>> {
        if self.phi.nrows() == 0 {
            return Some(Vec::new());
        }
        let mut outside: Vec<(Complex<f64>, Complex<f64>)> =
            eigenvalues(&self.phi)?.into_iter().filter(|zeta| zeta.norm() > 1.0).map(|zeta| (zeta, continuous_eigenvalue(zeta, alpha, h))).collect();
        outside.sort_by(|a, b| a.0.norm().total_cmp(&b.0.norm()));
        Some(outside)
    }

    /// Its roots, classified ([`roots`]).
    pub fn roots(&self, h: f64, alpha: &[f64]) -> Result<Roots, BoundaryError> {
        if self.phi.nrows() == 0 {
            return Ok(Roots::default());
        }
        roots(&self.phi, h, alpha, self.basis.ncols())
    }
}

impl<const N: usize> RestBoundary<N> {
    /// The boundary rows at the rest state `x`, for the BDF
    /// weights `alpha` (positions to velocities, `k + 1` entries) and `beta`
    /// (positions to accelerations, `2k + 1`).
    pub fn at_rest<const M: usize, R: Model<N, M>>(
        robot: &R,
        roles: &RowRoles<N, M>,
        x: &State<N, M>,
        h: f64,
        alpha: &[f64],
        beta: &[f64],
    ) -> Result<Self, BoundaryError> {
        let recurrence = Recurrence::at_rest(robot, roles, x, h, alpha, beta)?;
        let Roots { unstable_rates, stable_rates, damped_zeros } = recurrence.roots(h, alpha)?;
        let (stable_rows, unstable_rows) = split_rows(&recurrence.phi)?;
        Ok(Self { q_rest: x.q_a, basis: recurrence.basis, stable_rows, unstable_rows, unstable_rates, stable_rates, damped_zeros })
    }

    /// Number of unstable roots.
    pub fn unstable(&self) -> usize {
        self.unstable_rows.nrows()
    }
}

/// Rows pinning the stable and the unstable part of the history under the
/// companion matrix `phi`, from the spectral projectors of the sign
/// function of its Cayley transform (empty without internal dynamics).
fn split_rows(phi: &DMatrix<f64>) -> Result<(DMatrix<f64>, DMatrix<f64>), BoundaryError> {
    let dim = phi.nrows();
    if dim == 0 {
        return Ok((DMatrix::zeros(0, 0), DMatrix::zeros(0, 0)));
    }
    let identity = DMatrix::identity(dim, dim);
    let cayley = (phi + &identity) * (phi - &identity).try_inverse().ok_or(BoundaryError::Dichotomy)?;
    let s = sign(cayley).ok_or(BoundaryError::Dichotomy)?;
    Ok((row_basis(&((&identity - &s) / 2.0)), row_basis(&((&identity + &s) / 2.0))))
}

/// The continuous eigenvalue `s` that the BDF root `zeta` stands for: both
/// velocities and accelerations are the BDF difference `sum_i alpha_i
/// zeta^-i / h` applied to `zeta^n`, so the recurrence at `zeta` is the
/// linearised internal dynamics `E (M s^2 + D s + K) T` at that `s`.
fn continuous_eigenvalue(zeta: Complex<f64>, alpha: &[f64], h: f64) -> Complex<f64> {
    let inverse = zeta.inv();
    let (sum, _) = alpha.iter().fold((Complex::new(0.0, 0.0), Complex::new(1.0, 0.0)), |(sum, power), a| (sum + power * *a, power * inverse));
    sum / h
}

/// A growing root keeps at least this share of its zero's growth per
/// sample, `ln|zeta| >= RESOLVED h Re s`, where the BDF resolves the zero
/// (BDF 2 and 4 keep more than all of it up to `|h s|` = 1). Past that, as
/// `|h s|` grows, the root heads for the unit circle, crosses it (at `h s` =
/// 4 for BDF 2, 10.7 for BDF 4), and the window has no split there.
const RESOLVED: f64 = 0.5;

/// Largest modulus of a damped zero's root: no closer to the unit circle
/// than the robot's own slowest modes (20 1/s on industrial6, 0.990 at 0.5
/// ms). BDF 2 damps a real zero so from `h s` = 4.04 on, and industrial6's
/// 360 Hz pair to 0.963 at 0.5 ms and to 0.760 at 1 ms.
const DAMPED: f64 = 0.99;

/// What the BDF makes of the internal dynamics at a rest state.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Roots {
    /// Growth rates `ln|zeta| / h` (1/s) of the roots outside the unit circle, ascending.
    pub unstable_rates: Vec<f64>,
    /// Decay rates of the `2 f` slowest roots inside (the principal ones; the
    /// BDF's parasitic roots decay within a few samples), ascending.
    pub stable_rates: Vec<f64>,
    /// Growth rates `Re s` (1/s) of unstable zeros too fast for the sample
    /// time, whose roots the BDF puts well inside the unit circle: the window
    /// treats them as decaying, without pre-actuation. Ascending.
    pub damped_zeros: Vec<f64>,
}

/// The roots of the recurrence with companion matrix `phi` (BDF weights
/// `alpha`, sample time `h`, `free` internal coordinates), classified. Errors:
/// a growing root whose mode decays in continuous time (`Re s < 0`, the
/// BDF's artefact), and, for BDF 3-6, an unstable zero the BDF neither
/// resolves nor damps. BDF 1-2 take such a zero as its root lies: inside the
/// unit circle with the damped zeros, outside with the unstable ones (at
/// the BDF's rate). Their windows split wherever no root is on the circle;
/// on industrial6 and a 15-DOF arm, zeros of 490-910 1/s at `|h s|` = 1.0-1.2
/// so solved (0.5 ms) track a 50 mm circle to 0.0012 mm and better in
/// closed loop, refused before.
fn roots(phi: &DMatrix<f64>, h: f64, alpha: &[f64], free: usize) -> Result<Roots, BoundaryError> {
    let roots = eigenvalues(phi).ok_or(BoundaryError::Dichotomy)?;
    let logs: Vec<f64> = roots.iter().map(|zeta| zeta.norm().ln() / h).collect();
    if logs.iter().any(|r| r.abs() * h < 1e-9) {
        return Err(BoundaryError::Dichotomy);
    }
    let order = alpha.len() - 1;
    let zeros: Vec<(Complex<f64>, Complex<f64>)> = roots.iter().map(|zeta| (*zeta, continuous_eigenvalue(*zeta, alpha, h))).collect();
    let mut spurious: Vec<f64> =
        zeros.iter().filter(|(zeta, s)| zeta.im >= 0.0 && zeta.norm() > 1.0 && s.re < 0.0).map(|(_, s)| s.im.abs() / (2.0 * std::f64::consts::PI)).collect();
    if !spurious.is_empty() {
        spurious.sort_by(f64::total_cmp);
        return Err(BoundaryError::Unresolved { order, h, frequencies_hz: spurious });
    }
    let (mut damped_zeros, mut unresolved) = (Vec::new(), Vec::new());
    let a_stable = order <= crate::A_STABLE_ORDER;
    // a zero's parasitic root may lie in the other half-plane than its principal one
    for (principal, s) in principal_roots(&zeros, h).into_iter().filter(|(_, s)| s.im >= 0.0) {
        if resolves(principal, s, h) {
            continue;
        }
        if principal.norm() <= DAMPED || (a_stable && principal.norm() < 1.0) {
            damped_zeros.push(s.re);
        } else if !a_stable {
            unresolved.push(s);
        }
    }
    if !unresolved.is_empty() {
        let largest_hs = unresolved.iter().fold(0.0_f64, |m, s| m.max((s * h).norm()));
        let resolving_h = resolving_sample_time(&unresolved, h, alpha);
        let mut rates: Vec<f64> = unresolved.iter().map(|s| s.re).collect();
        rates.sort_by(f64::total_cmp);
        return Err(BoundaryError::UnresolvedZero { order, h, rates, largest_hs, resolving_h });
    }
    let mut unstable: Vec<f64> = logs.iter().copied().filter(|r| *r > 0.0).collect();
    let mut stable: Vec<f64> = logs.iter().filter(|r| **r < 0.0).map(|r| -r).collect();
    unstable.sort_by(f64::total_cmp);
    stable.sort_by(f64::total_cmp);
    stable.truncate((2 * free).saturating_sub(unstable.len()));
    damped_zeros.sort_by(f64::total_cmp);
    Ok(Roots { unstable_rates: unstable, stable_rates: stable, damped_zeros })
}

/// The eigenvalues of the companion matrix `phi` (real Schur form), `None`
/// where the iteration does not converge.
fn eigenvalues(phi: &DMatrix<f64>) -> Option<Vec<Complex<f64>>> {
    nalgebra::Schur::try_new(phi.clone(), f64::EPSILON, 100_000).map(|schur| schur.complex_eigenvalues().iter().copied().collect())
}

/// Whether the BDF's principal root `zeta` resolves the unstable zero `s`:
/// it keeps [`RESOLVED`] of the zero's growth per sample.
fn resolves(zeta: Complex<f64>, s: Complex<f64>, h: f64) -> bool {
    zeta.norm().ln() >= RESOLVED * h * s.re
}

/// The BDF's principal root for the mode `e^{s t}` at sample time `h`: of
/// the `k` roots of `sum_i alpha_i zeta^-i = h s` the largest, as
/// [`principal_roots`] takes it.
fn principal_root(s: Complex<f64>, h: f64, alpha: &[f64]) -> Complex<f64> {
    // (alpha_0 - h s) zeta^k + alpha_1 zeta^(k-1) + .. + alpha_k = 0
    let (order, lead) = (alpha.len() - 1, Complex::new(alpha[0], 0.0) - s * h);
    let companion = DMatrix::from_fn(order, order, |r, c| match r {
        0 => -Complex::new(alpha[c + 1], 0.0) / lead,
        _ if c + 1 == r => Complex::new(1.0, 0.0),
        _ => Complex::new(0.0, 0.0),
    });
    let roots = nalgebra::Schur::new(companion).eigenvalues().unwrap_or_default();
    roots.iter().copied().max_by(|a, b| a.norm().total_cmp(&b.norm())).unwrap_or_default()
}

/// A sample time at which the BDF resolves all the unstable zeros `zeros`
/// ([`resolves`]): the largest of `h`, `0.95 h`, `0.95^2 h`, .. (near the
/// imaginary axis the BDF's damping, not `|h s|`, decides).
fn resolving_sample_time(zeros: &[Complex<f64>], h: f64, alpha: &[f64]) -> f64 {
    let resolved_at = |t: f64| zeros.iter().all(|s| resolves(principal_root(*s, t, alpha), *s, t));
    std::iter::successors(Some(h), |t| Some(t * 0.95)).take(1000).find(|t| resolved_at(*t)).unwrap_or(h * 0.95_f64.powi(1000))
}

/// Each unstable zero `s` (`Re s > 0`) of `(root, s)` pairs with its
/// principal root: BDF `k` gives every zero `k` roots, and the principal one
/// is the largest (the parasitic ones decay within a few samples).
fn principal_roots(zeros: &[(Complex<f64>, Complex<f64>)], h: f64) -> Vec<(Complex<f64>, Complex<f64>)> {
    let mut principal: Vec<(Complex<f64>, Complex<f64>)> = Vec::new();
    for &(zeta, s) in zeros.iter().filter(|(_, s)| s.re > 0.0) {
        // the roots of one zero map back to it up to rounding of about 1e-10 |s| (or of 1 / h)
        let same = |other: &Complex<f64>| (other - s).norm() <= 1e-6 * s.norm().max(1.0 / h);
        match principal.iter_mut().find(|(_, other)| same(other)) {
            Some(entry) if zeta.norm() > entry.0.norm() => entry.0 = zeta,
            Some(_) => {}
            None => principal.push((zeta, s)),
        }
    }
    principal
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexdae_spatial3r::Spatial3r;

    /// Every root of the BDF recurrence stands for a pole of the continuous
    /// zero dynamics (computed independently, `sim::analysis`), `k` roots a pole.
    #[test]
    fn each_root_of_the_recurrence_maps_to_a_continuous_pole() {
        let robot = Spatial3r::nominal();
        let guess = SVector::<f64, 8>::from_fn(|k, _| if Spatial3r::INFO.motors.contains(&Spatial3r::INFO.dofs[k]) { 0.3 } else { 0.0 });
        let z = robot.output(&guess);
        let x = flexdae_solver::initial_state_at_rest(&robot, &z, &guess).unwrap();
        let poles = flexdae_sim::analysis::zero_dynamics(&robot, &x, &SVector::zeros()).unwrap();
        let roles = RowRoles::of::<Spatial3r>().unwrap();
        for order in [1, 2, 4] {
            let (alpha, beta) = crate::weights(order);
            let h = 0.0005;
            let recurrence = Recurrence::at_rest(&robot, &roles, &x, h, &alpha, &beta).unwrap();
            let roots = nalgebra::Schur::new(recurrence.phi.clone()).complex_eigenvalues();
            assert_eq!(roots.len(), order * poles.len());
            for zeta in roots.iter() {
                let s = continuous_eigenvalue(*zeta, &alpha, h);
                let nearest = poles.iter().map(|p| (p - s).norm() / p.norm()).fold(f64::INFINITY, f64::min);
                assert!(nearest < 1e-6, "BDF {order}: root {zeta} stands for {s}, {nearest:.1e} from the nearest pole");
            }
        }
    }

    /// The companion matrix of BDF `order`'s recurrence for `eta'' = s^2 eta`
    /// (zeros `+s` and `-s`), both derivatives BDF differences.
    fn saddle(s: f64, h: f64, order: usize) -> (DMatrix<f64>, Vec<f64>) {
        second_order(0.0, -s * s, h, order)
    }

    /// The same for `eta'' - 2 Re s eta' + |s|^2 eta = 0` (zeros `s` and its
    /// conjugate).
    fn oscillator(s: Complex<f64>, h: f64, order: usize) -> (DMatrix<f64>, Vec<f64>) {
        second_order(-2.0 * s.re, s.norm_sqr(), h, order)
    }

    /// The same for `eta'' + c eta' + k eta = 0`.
    fn second_order(c: f64, k: f64, h: f64, order: usize) -> (DMatrix<f64>, Vec<f64>) {
        let (alpha, beta) = crate::weights(order);
        let depth = beta.len() - 1;
        let weight = |i: usize| beta[i] / (h * h) + c * alpha.get(i).copied().unwrap_or(0.0) / h + if i == 0 { k } else { 0.0 };
        let mut phi = DMatrix::zeros(depth, depth);
        for i in 1..=depth {
            phi[(0, i - 1)] = -weight(i) / weight(0);
        }
        for r in 1..depth {
            phi[(r, r - 1)] = 1.0;
        }
        (phi, alpha)
    }

    /// Near the imaginary axis BDF 2's damping, not `|h s|`, decides: a zero
    /// at +30 +- 3100i 1/s (a robot's near where its zero crosses the axis)
    /// grows by 9 1/s under BDF 2 at 0.1 ms although `|h s|` = 0.31, and one
    /// at +20 +- 3100i decays; BDF 2 takes each as its root lies.
    #[test]
    fn bdf_2_takes_a_zero_it_does_not_resolve_as_its_root_lies() {
        let h = 1e-4;
        let (phi, alpha) = oscillator(Complex::new(30.0, 3100.0), h, 2);
        let growing = roots(&phi, h, &alpha, 1).unwrap();
        assert!(growing.unstable_rates.len() == 2 && growing.unstable_rates.iter().all(|r| *r > 5.0 && *r < 15.0), "{growing:?}");
        assert!(growing.damped_zeros.is_empty(), "{growing:?}");
        let (phi, alpha) = oscillator(Complex::new(20.0, 3100.0), h, 2);
        let decaying = roots(&phi, h, &alpha, 1).unwrap();
        assert!(decaying.unstable_rates.is_empty() && decaying.damped_zeros.len() == 1, "{decaying:?}");
        assert!((decaying.damped_zeros[0] - 20.0).abs() < 1e-6 * 3100.0, "{decaying:?}");
    }

    /// A zero well resolved grows at its own rate; at `h s` = 7.76 (an
    /// imported Panda's at 0.5 ms) BDF 4's root is -1.28 and refused, with a
    /// sample time that resolves it, while BDF 2 damps it (root -0.48); at
    /// `h s` = 3 BDF 2's root is -1.55, taken as growing at its rate.
    #[test]
    fn an_unstable_zero_is_resolved_damped_or_refused_by_its_h_s() {
        let (s, h) = (15_512.0, 0.0005);
        let (phi, alpha) = saddle(s, h / 100.0, 4);
        let resolved = roots(&phi, h / 100.0, &alpha, 1).unwrap();
        assert_eq!((resolved.unstable_rates.len(), resolved.damped_zeros.len()), (1, 0));
        assert!((resolved.unstable_rates[0] - s).abs() < 1e-3 * s, "{:?}", resolved.unstable_rates);
        let (phi, alpha) = saddle(s, h, 4);
        let Err(BoundaryError::UnresolvedZero { order: 4, rates, largest_hs, resolving_h, .. }) = roots(&phi, h, &alpha, 1) else {
            panic!("BDF 4 at h s = 7.76")
        };
        assert!((rates[0] - s).abs() < 1e-6 * s && (largest_hs - s * h).abs() < 1e-6, "{rates:?}, {largest_hs}");
        let (phi, alpha) = saddle(s, resolving_h, 4);
        assert_eq!(roots(&phi, resolving_h, &alpha, 1).map(|r| r.unstable_rates.len()), Ok(1), "at the named h = {resolving_h:.3e} s");
        let (phi, alpha) = saddle(s, h, 2);
        let damped = roots(&phi, h, &alpha, 1).unwrap();
        assert!(damped.unstable_rates.is_empty() && damped.damped_zeros.len() == 1 && (damped.damped_zeros[0] - s).abs() < 1e-6 * s, "{damped:?}");
        let (phi, alpha) = saddle(s, 3.0 / s, 2);
        let outside = roots(&phi, 3.0 / s, &alpha, 1).unwrap();
        let rate = 1.55_f64.ln() * s / 3.0;
        assert!(outside.unstable_rates.len() == 1 && (outside.unstable_rates[0] - rate).abs() < 0.01 * rate, "{outside:?}: BDF 2's root -1.55");
    }

    #[test]
    fn a_root_on_the_exponential_stands_for_its_exponent() {
        let (alpha, _) = crate::weights(4);
        let (h, lambda) = (1e-3, Complex::new(-3.0, 200.0));
        let s = continuous_eigenvalue((lambda * h).exp(), &alpha, h);
        // the BDF 4 difference of exp(lambda t) is lambda (1 - (h lambda)^4 / 5 + ..)
        let leading = (lambda * h).norm().powi(5) / 5.0 / h;
        assert!(((s - lambda).norm() - leading).abs() < 0.1 * leading, "{s}: off by {:.3e}, leading term {leading:.3e}", (s - lambda).norm());
    }
}
