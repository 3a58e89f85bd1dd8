//! Constant-step BDF and extrapolation coefficients.

/// Highest BDF order supported (BDF is zero-stable up to order 6).
pub const MAX_ORDER: usize = 6;

/// `alpha[j]` of the order-`k` BDF `sum_j alpha[j] y_{n+1-j} = h y'_{n+1}`
/// (all zero for an order outside 1..=6). A table lookup: the step calls it.
pub fn coefficients(order: usize) -> [f64; MAX_ORDER + 1] {
    match order {
        1 => [1.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        2 => [3.0 / 2.0, -2.0, 1.0 / 2.0, 0.0, 0.0, 0.0, 0.0],
        3 => [11.0 / 6.0, -3.0, 3.0 / 2.0, -1.0 / 3.0, 0.0, 0.0, 0.0],
        4 => [25.0 / 12.0, -4.0, 3.0, -4.0 / 3.0, 1.0 / 4.0, 0.0, 0.0],
        5 => [137.0 / 60.0, -5.0, 5.0, -10.0 / 3.0, 5.0 / 4.0, -1.0 / 5.0, 0.0],
        6 => [147.0 / 60.0, -6.0, 15.0 / 2.0, -20.0 / 3.0, 15.0 / 4.0, -6.0 / 5.0, 1.0 / 6.0],
        _ => [0.0; MAX_ORDER + 1],
    }
}

/// Weights `w[j]` of the degree-`p` polynomial through `y_n, y_{n-1}, .., y_{n-p}`
/// evaluated at `t_{n+1}`: `y_{n+1} ~ sum_j w[j] y_{n-j}`, `w[j] = (-1)^j C(p+1, j+1)`
/// (degrees above 6 are taken as 6). A table lookup: the step calls it.
pub fn extrapolation(degree: usize) -> [f64; MAX_ORDER + 1] {
    const WEIGHTS: [[f64; MAX_ORDER + 1]; MAX_ORDER + 1] = [
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [2.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [3.0, -3.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        [4.0, -6.0, 4.0, -1.0, 0.0, 0.0, 0.0],
        [5.0, -10.0, 10.0, -5.0, 1.0, 0.0, 0.0],
        [6.0, -15.0, 20.0, -15.0, 6.0, -1.0, 0.0],
        [7.0, -21.0, 35.0, -35.0, 21.0, -7.0, 1.0],
    ];
    WEIGHTS[degree.min(MAX_ORDER)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bdf_is_exact_for_polynomials_of_its_order() {
        for k in 1..=MAX_ORDER {
            let a = coefficients(k);
            // y = t^m, t_{n+1-j} = -j (h = 1): sum_j a_j (-j)^m = m * 0^(m-1)
            for m in 0..=k {
                let lhs: f64 = (0..=k).map(|j| a[j] * (-(j as f64)).powi(m as i32)).sum();
                let rhs = if m == 1 { 1.0 } else { 0.0 };
                assert!((lhs - rhs).abs() < 1e-12, "order {k}, t^{m}: {lhs}");
            }
        }
    }

    #[test]
    fn extrapolation_is_exact_for_polynomials_of_its_degree() {
        for p in 0..=MAX_ORDER {
            let w = extrapolation(p);
            for m in 0..=p {
                // y(t) = t^m at t = 0, -1, .., -p; predict t = 1
                let predicted: f64 = (0..=p).map(|j| w[j] * (-(j as f64)).powi(m as i32)).sum();
                assert!((predicted - 1.0).abs() < 1e-9, "degree {p}, t^{m}: {predicted}");
            }
        }
    }
}
