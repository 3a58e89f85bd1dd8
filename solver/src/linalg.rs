//! Dense LU with partial pivoting for fixed sizes, and the symmetric
//! eigenvectors that give null spaces.
//!
//! nalgebra's `lu()` needs `DimMin` bounds that a generic `const N` cannot meet,
//! so the solver carries this small in-place factorisation. Kept factors let a
//! simplified Newton iteration reuse one matrix over several iterations.

use nalgebra::{SMatrix, SVector};

/// `P A = L U` of a square matrix, stored in place.
#[derive(Debug, Clone, Copy)]
pub struct Lu<const N: usize> {
    factors: SMatrix<f64, N, N>,
    pivots: [usize; N],
}

impl<const N: usize> Lu<N> {
    /// Factor `a`; `None` if it is singular to working precision or not finite.
    pub fn new(mut a: SMatrix<f64, N, N>) -> Option<Self> {
        let scale = a.amax();
        if scale.is_nan() || scale <= 0.0 || scale.is_infinite() {
            return None;
        }
        let tiny = scale * 1e-14;
        let mut pivots = [0; N];
        for k in 0..N {
            let mut pivot = k;
            for i in k + 1..N {
                if a[(i, k)].abs() > a[(pivot, k)].abs() {
                    pivot = i;
                }
            }
            if a[(pivot, k)].abs() <= tiny {
                return None;
            }
            pivots[k] = pivot;
            if pivot != k {
                a.swap_rows(k, pivot);
            }
            let inv = 1.0 / a[(k, k)];
            for i in k + 1..N {
                let factor = a[(i, k)] * inv;
                a[(i, k)] = factor;
                if factor != 0.0 {
                    for j in k + 1..N {
                        a[(i, j)] -= factor * a[(k, j)];
                    }
                }
            }
        }
        Some(Self { factors: a, pivots })
    }

    /// `A^-1 b`.
    pub fn solve(&self, b: &SVector<f64, N>) -> SVector<f64, N> {
        let a = &self.factors;
        let mut x = *b;
        // the factors hold whole swapped rows: permute first, then substitute
        for (k, &pivot) in self.pivots.iter().enumerate() {
            x.swap_rows(k, pivot);
        }
        for k in 0..N {
            let xk = x[k];
            for i in k + 1..N {
                x[i] -= a[(i, k)] * xk;
            }
        }
        for k in (0..N).rev() {
            let mut sum = x[k];
            for j in k + 1..N {
                sum -= a[(k, j)] * x[j];
            }
            x[k] = sum / a[(k, k)];
        }
        x
    }
}

impl<const N: usize> Lu<N> {
    /// `A^-1`, column by column.
    pub fn inverse(&self) -> SMatrix<f64, N, N> {
        let mut inverse = SMatrix::<f64, N, N>::zeros();
        for j in 0..N {
            let mut e = SVector::<f64, N>::zeros();
            e[j] = 1.0;
            inverse.set_column(j, &self.solve(&e));
        }
        inverse
    }
}

/// Orthonormal basis of the `count` eigenvectors of the symmetric `gram`
/// with the smallest eigenvalues (for `C^T C`, the null space of `C`), or
/// `None` when the gap above them is not clear (the eigenvalue above the
/// basis is below `1e-10` of the largest).
pub fn smallest_eigenvectors(gram: nalgebra::DMatrix<f64>, count: usize) -> Option<nalgebra::DMatrix<f64>> {
    let eigen = nalgebra::SymmetricEigen::new(gram);
    let mut order: Vec<usize> = (0..eigen.eigenvalues.len()).collect();
    order.sort_by(|&a, &b| eigen.eigenvalues[a].total_cmp(&eigen.eigenvalues[b]));
    let largest = eigen.eigenvalues[order[order.len() - 1]];
    if order.len() > count && eigen.eigenvalues[order[count]] <= 1e-10 * largest.max(f64::MIN_POSITIVE) {
        return None;
    }
    Some(nalgebra::DMatrix::from_fn(eigen.eigenvectors.nrows(), count, |i, j| eigen.eigenvectors[(i, order[j])]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Vector3};

    #[test]
    fn solves_a_system_that_needs_pivoting() {
        let a = Matrix3::new(0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0);
        let x = Vector3::new(1.0, -2.0, 0.5);
        let lu = Lu::new(a).unwrap();
        assert!((lu.solve(&(a * x)) - x).amax() < 1e-14);
        // the factors serve any right-hand side
        let y = Vector3::new(-3.0, 0.25, 7.0);
        assert!((lu.solve(&(a * y)) - y).amax() < 1e-14);
        assert!((lu.inverse() * a - Matrix3::identity()).amax() < 1e-14);
    }

    #[test]
    fn reports_a_singular_matrix() {
        assert!(Lu::new(Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0)).is_none());
        assert!(Lu::new(Matrix3::<f64>::zeros()).is_none());
        assert!(Lu::new(Matrix3::from_element(f64::NAN)).is_none());
    }
}
