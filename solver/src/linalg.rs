//! Dense LU with partial pivoting for fixed sizes.
//!
//! nalgebra's `lu()` needs `DimMin` bounds that a generic `const N` cannot meet,
//! so the solver carries this small in-place elimination.

use nalgebra::{SMatrix, SVector};

/// Solve `a x = b` in place (`b` becomes `x`, `a` is overwritten); `false` if
/// `a` is singular to working precision.
pub fn solve_in_place<const N: usize>(a: &mut SMatrix<f64, N, N>, b: &mut SVector<f64, N>) -> bool {
    let scale = a.amax();
    if scale.is_nan() || scale <= 0.0 || scale.is_infinite() {
        return false;
    }
    let tiny = scale * 1e-14;
    for k in 0..N {
        let mut pivot = k;
        for i in k + 1..N {
            if a[(i, k)].abs() > a[(pivot, k)].abs() {
                pivot = i;
            }
        }
        if a[(pivot, k)].abs() <= tiny {
            return false;
        }
        if pivot != k {
            a.swap_rows(k, pivot);
            b.swap_rows(k, pivot);
        }
        let inv = 1.0 / a[(k, k)];
        for i in k + 1..N {
            let factor = a[(i, k)] * inv;
            if factor != 0.0 {
                for j in k + 1..N {
                    a[(i, j)] -= factor * a[(k, j)];
                }
                b[i] -= factor * b[k];
            }
        }
    }
    for k in (0..N).rev() {
        let mut sum = b[k];
        for j in k + 1..N {
            sum -= a[(k, j)] * b[j];
        }
        b[k] = sum / a[(k, k)];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Vector3};

    #[test]
    fn solves_a_system_that_needs_pivoting() {
        let a = Matrix3::new(0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0);
        let x = Vector3::new(1.0, -2.0, 0.5);
        let (mut lu, mut b) = (a, a * x);
        assert!(solve_in_place(&mut lu, &mut b));
        assert!((b - x).amax() < 1e-14, "{b}");
    }

    #[test]
    fn reports_a_singular_matrix() {
        let mut a = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0);
        let mut b = Vector3::new(1.0, 2.0, 3.0);
        assert!(!solve_in_place(&mut a, &mut b));
    }
}
