//! The BDF equations of every sample of the window as one system.
//!
//! Unknowns: the arm positions `q_0 .. q_{L-1}`; the first `2k` samples are
//! the history of the first equation (velocities and accelerations are BDF
//! differences of positions, so sample `n` reads `q_{n-2k} .. q_n`). Rows, in
//! this order: the output held at `Z(start)` on the history samples, the
//! start's stable rows, then per sample `n >= 2k` its elastic rows (scaled)
//! and output constraints, and last the end's unstable rows. Each row reaches
//! back at most `2k` samples, so the Newton matrix is banded.

use crate::banded::Banded;
use crate::boundary::{Pieces, RestBoundary};
use flexdae_model::{Model, State, Trig};
use flexdae_solver::RowRoles;
use nalgebra::{DMatrix, SVector};

/// The discretised problem over the window.
pub(crate) struct Horizon<'a, R, const N: usize, const M: usize> {
    pub robot: &'a R,
    pub roles: RowRoles<N, M>,
    pub h: f64,
    /// Positions to velocities, `k + 1` weights (`v_n = sum alpha_i q_{n-i} / h`).
    pub alpha: Vec<f64>,
    /// Positions to accelerations, `2k + 1` weights (`a_n = sum beta_i q_{n-i} / h^2`).
    pub beta: Vec<f64>,
    /// Reference at every sample of the window.
    pub z: Vec<SVector<f64, M>>,
    pub start: RestBoundary<N>,
    pub end: RestBoundary<N>,
    /// Row scales of the elastic equations (the largest entry of their current block).
    pub scales: Vec<[f64; N]>,
    /// Time of the last history sample, `-T_pre`.
    pub t_first: f64,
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

    /// Number of unknowns.
    pub fn size(&self) -> usize {
        N * self.z.len()
    }

    /// First row of the equations of sample `n >= 2k`.
    fn row_of(&self, n: usize) -> usize {
        N * n - self.start.unstable()
    }

    /// The last row of the equations that belong to sample `n`: the
    /// preferred pivots of its unknowns (eliminating sample by sample is the
    /// causal solve, stable for the stable part).
    pub fn last_row_of_sample(&self, n: usize) -> usize {
        if n < self.history() { N * self.history() - self.start.unstable() - 1 } else { self.row_of(n) + N - 1 }
    }

    /// Bandwidths (below, above the diagonal) of the Newton matrix.
    pub fn bandwidths(&self) -> (usize, usize) {
        let (depth, free, unstable) = (self.history(), N - M, self.start.unstable());
        let lower = (depth * N + N - 1 - unstable).max(depth * N - 1);
        let upper = (depth * free).max(N - 1 + unstable).max((depth - 1) * free + N - 1);
        (lower, upper)
    }

    /// The state and arm acceleration at sample `n >= 2k` (motor entries zero:
    /// the elastic rows and outputs do not read them).
    pub fn motion(&self, q: &[SVector<f64, N>], n: usize) -> (State<N, M>, SVector<f64, N>) {
        let v = self.alpha.iter().enumerate().fold(SVector::<f64, N>::zeros(), |s, (i, w)| s + q[n - i] * *w) / self.h;
        let a = self.beta.iter().enumerate().fold(SVector::<f64, N>::zeros(), |s, (i, w)| s + q[n - i] * *w) / (self.h * self.h);
        (State { q_a: q[n], q_m: SVector::zeros(), v_a: v, v_m: SVector::zeros() }, a)
    }

    /// `eta` of the history ending at sample `last`, newest first, about `rest`.
    fn stacked(&self, q: &[SVector<f64, N>], last: usize, rest: &RestBoundary<N>) -> DMatrix<f64> {
        let (depth, free) = (self.history(), N - M);
        let mut x = DMatrix::zeros(depth * free, 1);
        for i in 0..depth {
            let deviation = DMatrix::from_fn(N, 1, |r, _| q[last - i][r] - rest.q_rest[r]);
            x.view_mut((i * free, 0), (free, 1)).copy_from(&(rest.basis.transpose() * deviation));
        }
        x
    }

    /// Everything the Newton iteration needs: the residual, and the matrix
    /// if `jacobian` (then the elastic row scales are renewed too).
    pub fn evaluate(&mut self, q: &[SVector<f64, N>], jacobian: bool) -> (Vec<f64>, Option<Banded>) {
        let (depth, free, size) = (self.history(), N - M, self.size());
        let (lower, upper) = self.bandwidths();
        let mut f = vec![0.0; size];
        let mut matrix = jacobian.then(|| Banded::zeros(size, lower, upper));
        // the output held on the history samples
        for n in 0..depth {
            let error = self.robot.output(&q[n]) - self.z[n];
            let dz = self.robot.output_jacobian(&q[n]);
            for i in 0..M {
                f[n * M + i] = error[i];
                if let Some(m) = matrix.as_mut() {
                    for c in 0..N {
                        m.add(n * M + i, n * N + c, dz[(i, c)]);
                    }
                }
            }
        }
        self.boundary_rows(q, &mut f, matrix.as_mut(), depth * M, depth - 1, true);
        for n in depth..self.z.len() {
            let (x, a) = self.motion(q, n);
            let row = self.row_of(n);
            let Some(m) = matrix.as_mut() else {
                let (r, output_error) = self.robot.newton_residual(&x, &a, &self.z[n], &Trig::of(&x.q_a));
                self.write_rows(&mut f, row, &r, &output_error, n);
                continue;
            };
            let pieces = Pieces::at(self.robot, &x, &a, &self.z[n]);
            {
                let lead = pieces.block(self.beta[0] / (self.h * self.h), self.alpha[0] / self.h, true);
                for (r, &k) in self.roles.elastic().iter().enumerate() {
                    let scale = lead.row(k).amax();
                    self.scales[n][r] = if scale > 0.0 { scale } else { 1.0 };
                }
                for i in 0..=depth {
                    let block = pieces.block(self.beta[i] / (self.h * self.h), self.alpha.get(i).copied().unwrap_or(0.0) / self.h, i == 0);
                    for (r, &k) in self.roles.elastic().iter().enumerate() {
                        for c in 0..N {
                            m.add(row + r, (n - i) * N + c, block[(k, c)] / self.scales[n][r]);
                        }
                    }
                }
                for i in 0..M {
                    for c in 0..N {
                        m.add(row + free + i, n * N + c, pieces.dz_dq_a[(i, c)]);
                    }
                }
            }
            self.write_rows(&mut f, row, &pieces.residual, &pieces.output_error, n);
        }
        let last = self.z.len() - 1;
        self.boundary_rows(q, &mut f, matrix.as_mut(), size - self.end.unstable(), last, false);
        (f, matrix)
    }

    /// Sample `n`'s elastic rows (scaled) and output errors into `f` from `row` on.
    fn write_rows(&self, f: &mut [f64], row: usize, residual: &SVector<f64, N>, output_error: &SVector<f64, M>, n: usize) {
        for (r, &k) in self.roles.elastic().iter().enumerate() {
            f[row + r] = residual[k] / self.scales[n][r];
        }
        for i in 0..M {
            f[row + N - M + i] = output_error[i];
        }
    }

    /// The start's stable rows (`at_start`) or the end's unstable rows, from row `first`
    /// on, over the `2k` samples ending at `last`.
    fn boundary_rows(&self, q: &[SVector<f64, N>], f: &mut [f64], matrix: Option<&mut Banded>, first: usize, last: usize, at_start: bool) {
        let (rest, rows) = if at_start { (&self.start, &self.start.stable_rows) } else { (&self.end, &self.end.unstable_rows) };
        if rows.nrows() == 0 {
            return;
        }
        let values = rows * self.stacked(q, last, rest);
        for r in 0..rows.nrows() {
            f[first + r] = values[r];
        }
        if let Some(m) = matrix {
            let free = N - M;
            for i in 0..self.history() {
                // d eta_{last-i} / d q_{last-i} = basis^T
                let block = rows.columns(i * free, free) * rest.basis.transpose();
                for r in 0..rows.nrows() {
                    for c in 0..N {
                        m.add(first + r, (last - i) * N + c, block[(r, c)]);
                    }
                }
            }
        }
    }
}
