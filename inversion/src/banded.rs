//! LU with partial pivoting of a banded matrix (LAPACK's `gbtrf` scheme),
//! with a preference for given rows.
//!
//! The whole-horizon Newton matrix couples each sample only to the `2k`
//! before it, so its entries lie within a band; with row interchanges the
//! upper factor's band widens by the lower bandwidth, and the cost grows
//! linearly with the number of samples. nalgebra has no banded solver.

/// A square matrix of order `n` whose entry `(i, j)` is zero unless
/// `-lower <= j - i <= upper`, stored by rows with room for the fill.
#[derive(Debug, Clone)]
pub struct Banded {
    n: usize,
    lower: usize,
    upper: usize,
    /// Row `i` holds columns `i - lower ..= i + lower + upper` (the fill).
    width: usize,
    data: Vec<f64>,
    pivots: Vec<usize>,
    /// The last column of each row that holds an entry: set by [`Banded::add`],
    /// widened by the fill of the factorisation.
    row_end: Vec<usize>,
    /// The lower factor by columns: entry `(k + 1 + i, k)` at `k * lower + i`
    /// (contiguous for the forward substitution).
    multipliers: Vec<f64>,
}

/// A pivot from the preferred rows is kept when it is at least this fraction
/// of its column's largest entry. The rows of later samples hold the BDF
/// history weights, larger than the current sample's own: pivoting on them
/// would run the recurrence backwards and amplify rounding.
pub const PIVOT_THRESHOLD: f64 = 0.01;

/// Why a factorisation failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingularAt(pub usize);

impl Banded {
    /// A zero matrix of order `n` with the given bandwidths.
    pub fn zeros(n: usize, lower: usize, upper: usize) -> Self {
        let width = 2 * lower + upper + 1;
        // written, not only allocated: the entries are read before they are
        // written, and a fresh page read first faults twice
        let mut data = Vec::with_capacity(n * width);
        data.resize(n * width, 0.0);
        Self { n, lower, upper, width, data, pivots: Vec::new(), row_end: (0..n).collect(), multipliers: Vec::new() }
    }

    /// Order of the matrix.
    pub fn order(&self) -> usize {
        self.n
    }

    fn slot(&self, i: usize, j: usize) -> usize {
        // column j of row i sits at offset j + lower - i
        i * self.width + j + self.lower - i
    }

    /// Add `value` to entry `(i, j)`, which must lie within the band.
    pub fn add(&mut self, i: usize, j: usize, value: f64) {
        debug_assert!(j + self.lower >= i && j <= i + self.upper, "({i}, {j}) outside the band");
        let s = self.slot(i, j);
        self.data[s] += value;
        self.row_end[i] = self.row_end[i].max(j);
    }

    fn at(&self, i: usize, j: usize) -> f64 {
        self.data[self.slot(i, j)]
    }

    /// Factor in place with partial pivoting; `Err` names the first column
    /// without a usable pivot.
    pub fn factor(&mut self) -> Result<(), SingularAt> {
        self.factor_preferring(|k| k)
    }

    /// Factor in place, taking the pivot of column `k` from rows `k ..=
    /// preferred(k)` when one there is at least [`PIVOT_THRESHOLD`] of the
    /// column's largest, else the largest.
    pub fn factor_preferring(&mut self, preferred: impl Fn(usize) -> usize) -> Result<(), SingularAt> {
        if self.n == 0 {
            return Ok(());
        }
        let scale = self.data.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        if !scale.is_finite() || scale == 0.0 {
            return Err(SingularAt(0));
        }
        let tiny = scale * f64::EPSILON;
        self.pivots = vec![0; self.n];
        self.multipliers = vec![0.0; self.n * self.lower];
        for k in 0..self.n {
            let last_row = (k + self.lower).min(self.n - 1);
            // one pass down the column: its largest entry, and the largest in the preferred rows
            let last_preferred = preferred(k).clamp(k, last_row);
            let (mut pivot, mut near) = ((k, self.at(k, k).abs()), (k, self.at(k, k).abs()));
            for i in k + 1..=last_row {
                let value = self.at(i, k).abs();
                if value > pivot.1 {
                    pivot = (i, value);
                }
                if i <= last_preferred && value > near.1 {
                    near = (i, value);
                }
            }
            let pivot = if near.1 >= PIVOT_THRESHOLD * pivot.1 { near.0 } else { pivot.0 };
            if self.at(pivot, k).abs() <= tiny {
                return Err(SingularAt(k));
            }
            self.pivots[k] = pivot;
            if pivot != k {
                for j in k..=self.row_end[k].max(self.row_end[pivot]) {
                    let (a, b) = (self.slot(k, j), self.slot(pivot, j));
                    self.data.swap(a, b);
                }
                self.row_end.swap(k, pivot);
            }
            let end = self.row_end[k];
            let inverse = 1.0 / self.at(k, k);
            for i in k + 1..=last_row {
                let s = self.slot(i, k);
                let factor = self.data[s] * inverse;
                self.data[s] = 0.0;
                self.multipliers[k * self.lower + i - k - 1] = factor;
                if factor != 0.0 {
                    let (row_k, row_i) = (self.slot(k, k + 1), self.slot(i, k + 1));
                    // rows are stored one after the other: row i lies past row k
                    let (head, tail) = self.data.split_at_mut(row_i);
                    for (a, b) in tail[..end - k].iter_mut().zip(&head[row_k..row_k + end - k]) {
                        *a -= factor * b;
                    }
                    self.row_end[i] = self.row_end[i].max(end);
                }
            }
        }
        Ok(())
    }

    /// Solve `A x = b` in place with the factors of [`Banded::factor`].
    pub fn solve(&self, b: &mut [f64]) {
        let n = self.n;
        for k in 0..n {
            b.swap(k, self.pivots[k]);
            let bk = b[k];
            let below = self.lower.min(n - 1 - k);
            let column = &self.multipliers[k * self.lower..k * self.lower + below];
            for (bi, l) in b[k + 1..=k + below].iter_mut().zip(column) {
                *bi -= l * bk;
            }
        }
        for k in (0..n).rev() {
            let (row, end) = (self.slot(k, k), self.row_end[k]);
            let sum: f64 = self.data[row + 1..=row + end - k].iter().zip(&b[k + 1..=end]).map(|(a, x)| a * x).sum();
            b[k] = (b[k] - sum) / self.data[row];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    /// A random banded matrix that needs pivoting (zero diagonal entries).
    fn example(n: usize, lower: usize, upper: usize) -> (Banded, DMatrix<f64>) {
        let mut seed = 7_u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut banded = Banded::zeros(n, lower, upper);
        let mut dense = DMatrix::zeros(n, n);
        for i in 0..n {
            for j in i.saturating_sub(lower)..=(i + upper).min(n - 1) {
                let v = if i == j && i % 3 == 0 && lower > 0 { 0.0 } else { next() };
                banded.add(i, j, v);
                dense[(i, j)] = v;
            }
        }
        (banded, dense)
    }

    #[test]
    fn solves_like_a_dense_lu() {
        for (n, lower, upper) in [(40, 5, 2), (33, 1, 7), (12, 11, 11), (25, 0, 3)] {
            let (mut banded, dense) = example(n, lower, upper);
            let x = DVector::from_fn(n, |i, _| (i as f64 * 0.37).sin());
            let mut b: Vec<f64> = (&dense * &x).iter().copied().collect();
            banded.factor().unwrap();
            banded.solve(&mut b);
            let error = (DVector::from_vec(b) - &x).amax();
            assert!(error < 1e-10, "n={n} lower={lower} upper={upper}: error {error:.3e}");
        }
    }

    #[test]
    fn reports_a_singular_matrix() {
        let mut m = Banded::zeros(4, 1, 1);
        for i in 0..4 {
            m.add(i, i, 1.0);
        }
        m.add(2, 2, -1.0);
        m.add(2, 1, 0.0);
        assert_eq!(m.factor(), Err(SingularAt(2)));
    }
}
