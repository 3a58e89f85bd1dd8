//! The BDF equations of every sample of the window as one system, in the
//! internal coordinates of each sample.
//!
//! Unknowns: the arm positions `q_0 .. q_{L-1}` ([`Positions`], to twice the
//! working precision); the first `2k` samples are the history of the first
//! equation (velocities and accelerations are BDF differences of positions,
//! read from the moves between samples, so sample `n` reads `q_{n-2k} ..
//! q_n`). Every
//! sample holds its output, `Gamma(q_n) = Z_n`, so a Newton step splits as
//! `dq_n = C_n^+ e_n + T_n eta_n` ([`Split`]): `e_n` is the output error,
//! `C_n^+` the pseudo-inverse of `dGamma/dq_a` and `T_n` an orthonormal basis
//! of its null space. Only the internal steps `eta_n` (`N - M` each) remain,
//! with these rows, in this order: the start's stable rows (on the history),
//! per sample `n >= 2k` its elastic rows (scaled), and last the end's unstable
//! rows. Each row reaches back at most `2k` samples, so the Newton matrix is
//! banded; eliminating the outputs halves its order and its bandwidths.

use crate::banded::Banded;
use crate::boundary::{RestBoundary, Slopes};
use flexdae_model::{Model, State, Trig, TrigStep, two_sum_vector};
use flexdae_solver::RowRoles;
use nalgebra::{DMatrix, SMatrix, SVector};

/// The window's arm positions to twice the working precision. The BDF
/// differences and the output constraint read the moves between samples
/// (the torque holds the positions' fourth difference), which this keeps
/// exact: the rounding of positions 2 m out would show in the torque as
/// chatter at small sample times.
#[derive(Debug, Clone)]
pub(crate) struct Positions<const N: usize> {
    /// The positions, rounded.
    pub q: Vec<SVector<f64, N>>,
    /// What the rounding leaves out.
    low: Vec<SVector<f64, N>>,
}

impl<const N: usize> Positions<N> {
    /// The positions `q`, exactly.
    pub fn new(q: Vec<SVector<f64, N>>) -> Self {
        let low = vec![SVector::zeros(); q.len()];
        Self { q, low }
    }

    /// The move into sample `n >= 1`.
    fn move_into(&self, n: usize) -> SVector<f64, N> {
        (self.q[n] - self.q[n - 1]) + (self.low[n] - self.low[n - 1])
    }

    /// Sample `n` less `rest`.
    fn deviation(&self, n: usize, rest: &SVector<f64, N>) -> SVector<f64, N> {
        (self.q[n] - rest) + self.low[n]
    }

    /// Every sample moved by `-factor` times its `step`.
    pub fn step_back(&mut self, step: &[SVector<f64, N>], factor: f64) {
        for ((q, low), d) in self.q.iter_mut().zip(&mut self.low).zip(step) {
            (*q, *low) = two_sum_vector(q, &(*low - d * factor));
        }
    }
}

/// The discretised problem over the window.
pub(crate) struct Horizon<'a, R, const N: usize, const M: usize> {
    pub robot: &'a R,
    pub roles: RowRoles<N, M>,
    pub h: f64,
    /// Positions to velocities, `k + 1` weights (`v_n = sum alpha_i q_{n-i} / h`).
    pub alpha: Vec<f64>,
    /// Positions to accelerations, `2k + 1` weights (`a_n = sum beta_i q_{n-i} / h^2`).
    pub beta: Vec<f64>,
    /// `alpha` and `beta` on the moves between samples ([`crate::move_weights`]).
    pub move_alpha: Vec<f64>,
    pub move_beta: Vec<f64>,
    /// Reference at every sample of the window.
    pub z: Vec<SVector<f64, M>>,
    /// The reference's move into every sample of the window (the first
    /// zero), from its offsets as given ([`crate::SampledReference`]).
    pub reference_moves: Vec<SVector<f64, M>>,
    pub start: RestBoundary<N>,
    pub end: RestBoundary<N>,
    /// Row scales of the elastic equations (the largest entry of their current block).
    pub scales: Vec<[f64; N]>,
    /// Time of the last history sample, `-T_pre`.
    pub t_first: f64,
    /// Samples between the exact evaluations of the Newton matrix's slopes
    /// ([`Horizon::linearise`]).
    pub slope_stride: usize,
}

/// A sample's split of a Newton step, `dq = C^+ e + T eta`, as one matrix
/// `[C^+ | T]` (`N x N`): its first `M` columns take the output error, the
/// others the internal step.
type Split<const N: usize> = SMatrix<f64, N, N>;

/// The residual of the window: the rows of the reduced system, and each
/// sample's output error.
pub(crate) struct Residual<const M: usize> {
    rows: Vec<f64>,
    output_errors: Vec<SVector<f64, M>>,
}

impl<const M: usize> Residual<M> {
    /// Whether every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.rows.iter().all(|v| v.is_finite()) && self.output_errors.iter().all(flexdae_model::all_finite)
    }
}

/// How rows `first_row .. first_row + rows` read the output error of
/// `sample`: the `rows x M` block at `offset` of [`Linearisation::couplings`]
/// (by columns).
struct Coupling {
    first_row: usize,
    rows: usize,
    sample: usize,
    offset: usize,
}

/// The factored Newton matrix of the window and what maps a residual onto
/// it, kept over the iterations of a simplified Newton.
pub(crate) struct Linearisation<const N: usize> {
    lu: Banded,
    splits: Vec<Split<N>>,
    couplings: Vec<Coupling>,
    coupling_values: Vec<f64>,
}

impl<const N: usize> Linearisation<N> {
    /// The Newton step of every sample for `residual`.
    pub fn step<const M: usize>(&self, residual: &Residual<M>) -> Vec<SVector<f64, N>> {
        let mut rhs = residual.rows.clone();
        for c in &self.couplings {
            let error = &residual.output_errors[c.sample];
            for j in 0..M {
                let column = &self.coupling_values[c.offset + j * c.rows..c.offset + (j + 1) * c.rows];
                for (value, w) in rhs[c.first_row..c.first_row + c.rows].iter_mut().zip(column) {
                    *value -= w * error[j];
                }
            }
        }
        self.lu.solve(&mut rhs);
        let free = N - M;
        self.splits
            .iter()
            .zip(&residual.output_errors)
            .enumerate()
            .map(|(n, (split, error))| {
                let reduced = SVector::<f64, N>::from_fn(|r, _| if r < M { error[r] } else { rhs[n * free + r - M] });
                split * reduced
            })
            .collect()
    }
}

/// The arm's slopes at every `stride`-th sample of the equations and at the
/// last: the Newton matrix's blocks in between are linear in them. A smooth
/// path moves the arm little over a few samples, so the matrix stays close to
/// the exact one, at a fraction of the cost (an exact evaluation costs about
/// 40 residuals).
struct SlopeAnchors<const N: usize> {
    first: usize,
    stride: usize,
    last: usize,
    values: Vec<Slopes<N>>,
}

impl<const N: usize> SlopeAnchors<N> {
    /// The slopes at sample `n`: exact at an anchor, linear between two.
    fn at(&self, n: usize) -> Slopes<N> {
        let j = (n - self.first) / self.stride;
        let n0 = self.first + j * self.stride;
        if n == n0 {
            return self.values[j];
        }
        let n1 = (n0 + self.stride).min(self.last);
        self.values[j].blend(&self.values[j + 1], (n - n0) as f64 / (n1 - n0) as f64)
    }
}

/// Bandwidths (below, above the diagonal) of the reduced Newton matrix for
/// a history of `depth` samples, `free` internal coordinates a sample and
/// `unstable` roots.
fn bandwidths(depth: usize, free: usize, unstable: usize) -> (usize, usize) {
    let lower = (depth * free + free).saturating_sub(1 + unstable).max((depth * free).saturating_sub(1));
    let upper = (depth * free).saturating_sub(1).max((free + unstable).saturating_sub(1));
    (lower, upper)
}

/// Bytes of a linearisation over `samples` window samples: the banded matrix
/// with its fill and lower factor, the splits and the output couplings.
pub(crate) fn linearisation_bytes<const N: usize, const M: usize>(samples: usize, depth: usize, unstable: usize) -> f64 {
    let (free, (lower, upper)) = (N - M, bandwidths(depth, N - M, unstable));
    let per_sample = (N * N + (depth + 1) * free * M) as f64 + (free * (3 * lower + upper + 3)) as f64;
    8.0 * samples as f64 * per_sample
}

/// The split at positions with the output Jacobian `c` (`M x N`): from the QR
/// factorisation `c^T = Q R`, `C^+ = Q_1 R^-T` and `T = Q_2`. `None` if `c`
/// has rank below `M`.
fn split<const N: usize, const M: usize>(c: &SMatrix<f64, M, N>) -> Option<Split<N>> {
    let qr = DMatrix::from_fn(N, M, |i, j| c[(j, i)]).qr();
    let r = qr.r();
    let largest = r.diagonal().amax();
    if !(largest.is_finite() && r.diagonal().iter().all(|d| d.abs() > 1e-12 * largest)) {
        return None;
    }
    // Q^T applied to the identity: the full orthogonal factor, transposed
    let mut q_t = DMatrix::<f64>::identity(N, N);
    qr.q_tr_mul(&mut q_t);
    let pseudo_inverse_t = r.solve_upper_triangular(&q_t.rows(0, M))?;
    Some(Split::from_fn(|i, j| if j < M { pseudo_inverse_t[(j, i)] } else { q_t[(j, i)] }))
}

impl<R: Model<N, M>, const N: usize, const M: usize> Horizon<'_, R, N, M> {
    /// Samples before the first equation.
    pub fn history(&self) -> usize {
        self.beta.len() - 1
    }

    /// Time of window sample `n` (the last history sample is `-T_pre`).
    pub fn time_of(&self, n: usize) -> f64 {
        (n as f64 - (self.history() - 1) as f64) * self.h + self.t_first
    }

    /// Number of unknowns of the reduced system (internal steps).
    fn size(&self) -> usize {
        (N - M) * self.z.len()
    }

    /// First row of the equations of sample `n >= 2k`.
    fn row_of(&self, n: usize) -> usize {
        (N - M) * n - self.start.unstable()
    }

    /// The last row of the equations that belong to sample `n`: the
    /// preferred pivots of its unknowns (eliminating sample by sample is the
    /// causal solve, stable for the stable part).
    fn last_row_of_sample(&self, n: usize) -> usize {
        if n < self.history() { ((N - M) * self.history() - self.start.unstable()).saturating_sub(1) } else { self.row_of(n) + N - M - 1 }
    }

    /// Bandwidths (below, above the diagonal) of the reduced Newton matrix.
    fn bandwidths(&self) -> (usize, usize) {
        bandwidths(self.history(), N - M, self.start.unstable())
    }

    /// The state and arm acceleration at sample `n >= 2k` (motor entries zero:
    /// the elastic rows and outputs do not read them), from the moves.
    pub fn motion(&self, q: &Positions<N>, n: usize) -> (State<N, M>, SVector<f64, N>) {
        let v = self.move_alpha.iter().enumerate().fold(SVector::<f64, N>::zeros(), |s, (i, w)| s + q.move_into(n - i) * *w) / self.h;
        let a = self.move_beta.iter().enumerate().fold(SVector::<f64, N>::zeros(), |s, (i, w)| s + q.move_into(n - i) * *w) / (self.h * self.h);
        (State { q_a: q.q[n], q_m: SVector::zeros(), v_a: v, v_m: SVector::zeros() }, a)
    }

    /// `eta` of the history ending at sample `last`, newest first, about `rest`.
    fn stacked(&self, q: &Positions<N>, last: usize, rest: &RestBoundary<N>) -> DMatrix<f64> {
        let (depth, free) = (self.history(), N - M);
        let mut x = DMatrix::zeros(depth * free, 1);
        for i in 0..depth {
            let deviation = q.deviation(last - i, &rest.q_rest);
            let deviation = DMatrix::from_column_slice(N, 1, deviation.as_slice());
            x.view_mut((i * free, 0), (free, 1)).copy_from(&(rest.basis.transpose() * deviation));
        }
        x
    }

    /// The residual at `q` (the elastic rows scaled by the last linearisation's
    /// scales). The output errors are the first sample's and then the tool's
    /// moves against the reference's ([`Model::output_increment`]), summed
    /// along the window, so that they round as the moves do.
    pub fn residual(&self, q: &Positions<N>) -> Residual<M> {
        let depth = self.history();
        let mut rows = vec![0.0; self.size()];
        let trig: Vec<Trig<N>> = q.q.iter().map(Trig::of).collect();
        let mut output_errors = Vec::with_capacity(q.q.len());
        output_errors.push(self.roles.wrapped(self.robot.output(&q.q[0]) - self.z[0]));
        for n in 1..q.q.len() {
            let tool_move = self.robot.output_increment(&q.q[n - 1], &trig[n - 1], &TrigStep::of(&trig[n - 1], &q.move_into(n)));
            output_errors.push(output_errors[n - 1] + tool_move - self.reference_moves[n]);
        }
        for (first, last, at_start) in self.boundaries() {
            let (rest, boundary_rows) = if at_start { (&self.start, &self.start.stable_rows) } else { (&self.end, &self.end.unstable_rows) };
            if boundary_rows.nrows() > 0 {
                let values = boundary_rows * self.stacked(q, last, rest);
                rows[first..first + values.nrows()].copy_from_slice(values.as_slice());
            }
        }
        for n in depth..self.z.len() {
            let (x, a) = self.motion(q, n);
            let (r, _) = self.robot.newton_residual(&x, &a, &self.z[n], &trig[n]);
            for (i, &k) in self.roles.elastic().iter().enumerate() {
                rows[self.row_of(n) + i] = r[k] / self.scales[n][i];
            }
        }
        Residual { rows, output_errors }
    }

    /// The boundary row groups: (first row, last sample of their history, whether the start's).
    fn boundaries(&self) -> [(usize, usize, bool); 2] {
        [(0, self.history() - 1, true), (self.size() - self.end.unstable(), self.z.len() - 1, false)]
    }

    /// The factored Newton matrix at `q`, its slopes exact every
    /// [`Horizon::slope_stride`] samples; renews the elastic rows' scales.
    /// `Err` names the sample where the outputs lose rank or elimination breaks down.
    pub fn linearise(&mut self, q: &Positions<N>) -> Result<Linearisation<N>, usize> {
        let splits = q.q.iter().enumerate().map(|(n, qn)| split(&self.robot.output_jacobian(qn)).ok_or(n)).collect::<Result<Vec<_>, _>>()?;
        let (lower, upper) = self.bandwidths();
        let (depth, equations) = (self.history(), self.z.len() - self.history());
        let couplings = equations * (depth + 1) + 2 * depth;
        let values = M * (equations * (depth + 1) * (N - M) + depth * (self.start.stable_rows.nrows() + self.end.unstable()));
        let mut linearisation = Linearisation {
            lu: Banded::zeros(self.size(), lower, upper),
            splits,
            couplings: Vec::with_capacity(couplings),
            coupling_values: Vec::with_capacity(values),
        };
        for (first, last, at_start) in self.boundaries() {
            let (rest, rows) = if at_start { (&self.start, &self.start.stable_rows) } else { (&self.end, &self.end.unstable_rows) };
            for i in 0..depth {
                // d eta_{last-i} / d q_{last-i} = basis^T
                let a = rows.columns(i * (N - M), N - M) * rest.basis.transpose();
                let reduced = a * DMatrix::from_fn(N, N, |r, c| linearisation.splits[last - i][(r, c)]);
                add_coupling::<N, M>(&mut linearisation, first, last - i, |r, c| reduced[(r, c)], rows.nrows());
            }
        }
        let anchors = self.slope_anchors(q);
        for n in depth..self.z.len() {
            self.add_sample_rows(&mut linearisation, n, &anchors.at(n));
        }
        let free = N - M;
        linearisation.lu.factor_preferring(|k| self.last_row_of_sample(k / free)).map_err(|at| at.0 / free.max(1))?;
        Ok(linearisation)
    }

    /// The exact slopes at the anchors of [`SlopeAnchors`].
    fn slope_anchors(&self, q: &Positions<N>) -> SlopeAnchors<N> {
        let (first, stride, last) = (self.history(), self.slope_stride.max(1), self.z.len() - 1);
        let values = (first..last)
            .step_by(stride)
            .chain(std::iter::once(last))
            .map(|n| {
                let (x, a) = self.motion(q, n);
                Slopes::at(self.robot, &x, &a)
            })
            .collect();
        SlopeAnchors { first, stride, last, values }
    }

    /// Sample `n`'s elastic rows from its slopes: their scales, and their
    /// blocks on the samples they read.
    fn add_sample_rows(&mut self, linearisation: &mut Linearisation<N>, n: usize, slopes: &Slopes<N>) {
        let (h, elastic) = (self.h, self.roles.elastic());
        let lead = slopes.block(self.beta[0] / (h * h), self.alpha[0] / h, true);
        for (r, &k) in elastic.iter().enumerate() {
            let scale = lead.row(k).amax();
            self.scales[n][r] = if scale > 0.0 { scale } else { 1.0 };
        }
        for i in 0..=self.history() {
            let block = slopes.block(self.beta[i] / (h * h), self.alpha.get(i).copied().unwrap_or(0.0) / h, i == 0);
            let split = &linearisation.splits[n - i];
            // only the elastic rows: the motor rows are not equations of the window
            let reduced: Vec<_> = elastic.iter().zip(&self.scales[n]).map(|(&k, scale)| block.row(k) * split / *scale).collect();
            add_coupling::<N, M>(linearisation, self.row_of(n), n - i, |r, c| reduced[r][c], elastic.len());
        }
    }
}

/// Rows `first_row ..` (`rows` of them) on sample `sample`, their entries
/// `value(r, c)` on its split step: the first `M` columns couple its output
/// error, the others go into the matrix.
fn add_coupling<const N: usize, const M: usize>(
    linearisation: &mut Linearisation<N>,
    first_row: usize,
    sample: usize,
    value: impl Fn(usize, usize) -> f64,
    rows: usize,
) {
    if rows == 0 {
        return;
    }
    let offset = linearisation.coupling_values.len();
    for c in 0..M {
        linearisation.coupling_values.extend((0..rows).map(|r| value(r, c)));
    }
    linearisation.couplings.push(Coupling { first_row, rows, sample, offset });
    let free = N - M;
    for r in 0..rows {
        for c in 0..free {
            linearisation.lu.add(first_row + r, sample * free + c, value(r, M + c));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_split_step_meets_the_output_error_and_moves_freely_in_the_null_space() {
        let c = SMatrix::<f64, 2, 5>::from_fn(|i, j| ((i * 5 + j) as f64 * 0.7).sin() + if i == j { 2.0 } else { 0.0 });
        let s = split(&c).expect("full rank");
        let (pseudo_inverse, basis) = (s.columns(0, 2), s.columns(2, 3));
        assert!((c * pseudo_inverse - SMatrix::<f64, 2, 2>::identity()).amax() < 1e-14);
        assert!((c * basis).amax() < 1e-14);
        assert!((basis.transpose() * basis - SMatrix::<f64, 3, 3>::identity()).amax() < 1e-14);
        // the pseudo-inverse is the least-norm one: orthogonal to the null space
        assert!((basis.transpose() * pseudo_inverse).amax() < 1e-14);
        let mut rank_one = c;
        rank_one.set_row(1, &(c.row(0) * 3.0));
        assert!(split(&rank_one).is_none());
    }
}
