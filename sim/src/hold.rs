//! Which torque the zero-order hold applies over each sample interval.
//!
//! A staircase that holds `c_n` over `[t_n, t_n+1)` acts on a smooth plant like
//! the continuous signal `u + e`, where for the rules here
//! - `sample`, `c_n = u_n`: the hold delays `u` by half a sample, `e = O(h)`;
//! - `average`, `c_n = (u_n + u_n+1) / 2`: `e = (h^2/6) u''`;
//! - `impulse`, `c_n` = the interval average of `u` from the motor's momentum
//!   balance, `(M_m (v_m,n+1 - v_m,n) - int tau_m dt) / h`: `e = (h^2/12) u''`.
//!   It does not differentiate `v_m` across the sample, so it stays accurate
//!   where `u` turns fast (the gearbox dampers make the exact `u` turn within
//!   `d/k` = 0.5 ms after each switch of the reference's fourth derivative);
//! - `corrected`, `c_n = (-c_n-1 + 14 c_n - c_n+1) / 12` of the impulse
//!   averages, which removes the `h^2/12 u''` term: `e = O(h^4)` for smooth `u`.
//!
//! The impulse rules need the feedforward two samples ahead (three for
//! `corrected`), which a feedforward computed ahead of the controller has.

use flexdae_model::{Model, State};
use nalgebra::SVector;
use serde::Deserialize;

/// A hold rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Hold {
    /// `c_n = u_n`.
    Sample,
    /// `c_n = (u_n + u_n+1) / 2`.
    Average,
    /// Interval average of `u` from the momentum balance.
    Impulse,
    /// Impulse averages corrected for the hold's `h^2/12 u''`.
    Corrected,
}

fn clamped<T: Copy>(v: &[T], k: isize) -> T {
    v[k.clamp(0, v.len() as isize - 1) as usize]
}

impl Hold {
    /// Name as in experiment files.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Sample => "sample",
            Self::Average => "average",
            Self::Corrected => "corrected",
            Self::Impulse => "impulse",
        }
    }

    /// The held torque of every interval `[t_n, t_n+1)` of a feedforward
    /// solution with samples `u` and `states` (the robot rests before the first
    /// sample and after the last).
    pub fn staircase<const N: usize, const M: usize, R: Model<N, M>>(
        &self,
        robot: &R,
        h: f64,
        u: &[SVector<f64, M>],
        states: &[State<N, M>],
    ) -> Vec<SVector<f64, M>> {
        let n = u.len();
        let at = |k: isize| clamped(u, k);
        match self {
            Self::Sample => u.to_vec(),
            Self::Average => (0..n as isize).map(|k| (at(k) + at(k + 1)) / 2.0).collect(),
            Self::Impulse => impulse_averages(robot, h, states),
            Self::Corrected => {
                let c = impulse_averages(robot, h, states);
                let at = |k: isize| clamped(&c, k);
                (0..n as isize).map(|k| (at(k) * 14.0 - at(k - 1) - at(k + 1)) / 12.0).collect()
            }
        }
    }
}

/// `(M_m (v_m,n+1 - v_m,n) - int_{t_n}^{t_n+1} tau_m dt) / h`, the integral by the
/// four-point rule `h (-f_n-1 + 13 f_n + 13 f_n+1 - f_n+2) / 24`.
fn impulse_averages<const N: usize, const M: usize, R: Model<N, M>>(robot: &R, h: f64, states: &[State<N, M>]) -> Vec<SVector<f64, M>> {
    let tau: Vec<SVector<f64, M>> = states.iter().map(|x| robot.spring_forces(x).1).collect();
    let m_m: Vec<SVector<f64, M>> = states.iter().map(|x| robot.dynamics_terms(x).m_m).collect();
    let tau_at = |k: isize| clamped(&tau, k);
    let state_at = |k: isize| clamped(states, k);
    (0..states.len() as isize)
        .map(|k| {
            let integral = (tau_at(k) * 13.0 + tau_at(k + 1) * 13.0 - tau_at(k - 1) - tau_at(k + 2)) * (h / 24.0);
            let dv = state_at(k + 1).v_m - state_at(k).v_m;
            (m_m[k as usize].component_mul(&dv) - integral) / h
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector1;

    /// Simpson's rule over `[a, b]` with `n` (even) intervals.
    fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
        let h = (b - a) / n as f64;
        let weight = |i: usize| {
            if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            }
        };
        (0..=n).map(|i| weight(i) * f(a + i as f64 * h)).sum::<f64>() * h / 3.0
    }

    /// The sample and average staircases, integrated against a smooth test
    /// function, converge to the integral of the continuous signal at their
    /// orders. (The impulse rules need a model; the solver tests cover them.)
    #[test]
    fn sample_and_average_holds_converge_at_their_orders() {
        let u = |t: f64| (3.0 * t).sin() + t * t;
        // vanishes with its first three derivatives at both ends: no boundary terms
        let phi = |t: f64| (std::f64::consts::PI * t).sin().powi(4);
        let exact = simpson(|t| u(t) * phi(t), 0.0, 1.0, 20000);
        for (hold, order) in [(Hold::Sample, 1.0), (Hold::Average, 2.0)] {
            let error = |n: usize| {
                let h = 1.0 / n as f64;
                let samples: Vec<Vector1<f64>> = (0..=n).map(|k| Vector1::new(u(k as f64 * h))).collect();
                let n_as = n as isize;
                let staircase: f64 = (0..n_as)
                    .map(|i| {
                        let c = match hold {
                            Hold::Sample => clamped(&samples, i),
                            _ => (clamped(&samples, i) + clamped(&samples, i + 1)) / 2.0,
                        };
                        c[0] * simpson(phi, i as f64 * h, (i + 1) as f64 * h, 20)
                    })
                    .sum();
                (staircase - exact).abs()
            };
            let observed = (error(40) / error(80)).log2();
            assert!((observed - order).abs() < 0.3, "{}: observed order {observed:.2}", hold.name());
        }
    }
}
