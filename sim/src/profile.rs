//! Rest-to-rest motion profiles `s(t)` with their first four derivatives.

use flexdae_model::two_sum;
use std::fmt;

/// A rest-to-rest motion: at rest before 0 and after [`Motion::duration`].
pub trait Motion {
    /// `[s, s', s'', s''', s'''']` at time `t`.
    fn at(&self, t: f64) -> [f64; 5];
    /// Time at which the motion ends.
    fn duration(&self) -> f64;
    /// Times at which `s''''` jumps (its derivatives below are continuous).
    fn switch_times(&self) -> Vec<f64>;
    /// The move `s((k + 1) h) - s(k h)` from sample `k` to the next. Here to
    /// the rounding of `s`; a profile whose moves are known better gives them
    /// to the rounding of the move (the torque holds the reference's fourth
    /// difference, [`PolynomialStep`]).
    fn sample_move(&self, k: usize, h: f64) -> f64 {
        self.at((k + 1) as f64 * h)[0] - self.at(k as f64 * h)[0]
    }
}

/// `s(t) = distance * p(t / T)` with the polynomial `p` of degree `2 n + 1`
/// whose first `n = smoothness` derivatives vanish at both ends (`n >= 4`: `s` to
/// `s''''` continuous everywhere; larger `n` for references that must be
/// smoother still).
#[derive(Debug, Clone, PartialEq)]
pub struct PolynomialStep {
    /// Total distance.
    pub distance: f64,
    /// Duration `T`.
    pub time: f64,
    /// Coefficients of `p`, lowest power first.
    coefficients: Vec<f64>,
}

impl PolynomialStep {
    /// A step over `distance` in `time` with `smoothness` vanishing end derivatives.
    pub fn new(distance: f64, time: f64, smoothness: usize) -> Self {
        // p(x) = x^(n+1) sum_k C(n+k, k) C(2n+1, n-k) (-x)^k
        let n = smoothness;
        let binomial = |a: usize, b: usize| (0..b).fold(1.0, |acc, i| acc * (a - i) as f64 / (i + 1) as f64);
        let mut coefficients = vec![0.0; 2 * n + 2];
        for k in 0..=n {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            coefficients[n + 1 + k] = sign * binomial(n + k, k) * binomial(2 * n + 1, n - k);
        }
        Self { distance, time, coefficients }
    }

    /// `p` at sample `k` (`t = k h`, taken exactly) as a sum of two numbers,
    /// to about twice the working precision.
    fn at_sample(&self, k: usize, h: f64) -> (f64, f64) {
        let (k, time) = (k as f64, self.time);
        // t = k h and tau = t / T, each as a rounded value and its remainder
        let t = k * h;
        let t_low = k.mul_add(h, -t);
        let tau = t / time;
        let tau_low = ((-tau).mul_add(time, t) + t_low) / time;
        if tau >= 1.0 {
            return (1.0, 0.0);
        }
        if tau <= 0.5 {
            return self.at_two_words(tau, tau_low);
        }
        // the second half mirrored, as in `at` (1 - tau is exact there)
        let (value, low) = self.at_two_words(1.0 - tau, -tau_low);
        let (mirrored, rounding) = two_sum(1.0, -value);
        (mirrored, rounding - low)
    }

    /// `p(x + x_low)` (`x_low` a remainder far below `x`) as a sum of two
    /// numbers: compensated Horner's value and error term, and the remainder's
    /// share `p'(x) x_low`.
    fn at_two_words(&self, x: f64, x_low: f64) -> (f64, f64) {
        let (value, error) = compensated_horner_parts(self.coefficients.iter().copied(), x);
        let slope = self.coefficients.iter().enumerate().skip(1).rev().fold(0.0, |acc, (power, c)| acc * x + c * power as f64);
        (value, error + slope * x_low)
    }
}

impl Motion for PolynomialStep {
    fn at(&self, t: f64) -> [f64; 5] {
        let tau = (t / self.time).clamp(0.0, 1.0);
        // p(tau) = 1 - p(1 - tau): near the end the terms of p cancel to 1 and
        // lose digits that its fourth derivative would amplify, so the second
        // half is the first half mirrored
        let (x, mirrored) = if tau > 0.5 { (1.0 - tau, true) } else { (tau, false) };
        let mut out = [0.0; 5];
        for (k, slot) in out.iter_mut().enumerate() {
            let derivative = self.coefficients.iter().enumerate().skip(k).map(|(power, coefficient)| {
                let falling: f64 = (0..k).map(|i| (power - i) as f64).product();
                coefficient * falling
            });
            let value = compensated_horner(derivative, x);
            // d^k/dtau^k [1 - p(1 - tau)] = -(-1)^k p^(k)(1 - tau)
            let value = match (mirrored, k) {
                (false, _) => value,
                (true, 0) => 1.0 - value,
                (true, k) if k % 2 == 0 => -value,
                (true, _) => value,
            };
            *slot = self.distance * value / self.time.powi(k as i32);
        }
        out
    }

    fn duration(&self) -> f64 {
        self.time
    }

    fn switch_times(&self) -> Vec<f64> {
        Vec::new()
    }

    /// To the rounding of the move: both ends' `p` to about twice the working
    /// precision, then subtracted.
    fn sample_move(&self, k: usize, h: f64) -> f64 {
        let ((from, from_low), (to, to_low)) = (self.at_sample(k, h), self.at_sample(k + 1, h));
        self.distance * ((to - from) + (to_low - from_low))
    }
}

/// `sum_i c_i x^i` (coefficients lowest power first) by compensated Horner
/// (Graillat, Langlois and Louvet, 2005): as accurate as Horner in twice the
/// working precision, then rounded once. A smooth step's coefficients reach
/// 2.4e4 with alternating signs, so plain Horner leaves errors of 1e-14 of
/// the distance that vary from sample to sample; the feedforward torque,
/// which holds the reference's fourth difference, showed them as chatter at
/// 0.125 ms.
fn compensated_horner(coefficients: impl DoubleEndedIterator<Item = f64>, x: f64) -> f64 {
    let (value, error) = compensated_horner_parts(coefficients, x);
    value + error
}

/// [`compensated_horner`] before its last rounding: Horner's value and the
/// sum of its rounding errors (together to about twice the working precision).
fn compensated_horner_parts(coefficients: impl DoubleEndedIterator<Item = f64>, x: f64) -> (f64, f64) {
    let (mut value, mut error) = (0.0, 0.0);
    for coefficient in coefficients.rev() {
        // value * x + coefficient, and the rounding errors of both operations
        let product = value * x;
        let product_error = value.mul_add(x, -product);
        let (sum, sum_error) = two_sum(product, coefficient);
        error = error * x + (product_error + sum_error);
        value = sum;
    }
    (value, error)
}

/// A motion `s(t)` from rest to rest whose fourth derivative (snap) is
/// piecewise constant, so `s, s', s'', s'''` are continuous (the paper's Fig. 6).
///
/// The speed rises to `speed` in an acceleration phase whose acceleration is an
/// S-curve up to `acceleration`, a plateau, and an S-curve down; each S-curve
/// takes `ramp_time` (snap `+S` then `-S`). Cruise, then the mirror image.
#[derive(Debug, Clone, PartialEq)]
pub struct SnapProfile {
    /// `(start time, duration, snap)` of each segment.
    segments: Vec<(f64, f64, f64)>,
    /// `[s, s', s'', s''']` at the start of each segment.
    starts: Vec<[f64; 4]>,
    /// Total distance.
    pub distance: f64,
}

/// Why a profile cannot be built.
#[derive(Debug, Clone, PartialEq)]
pub enum ProfileError {
    /// A limit is not a positive finite number.
    NotPositive(&'static str, f64),
    /// The distance is too short to reach the speed (the cruise would be negative).
    TooShort {
        /// Distance asked for.
        distance: f64,
        /// Distance the acceleration and deceleration phases alone cover.
        needed: f64,
    },
}

impl fmt::Display for ProfileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotPositive(what, v) => write!(f, "{what} must be positive and finite (got {v})"),
            Self::TooShort { distance, needed } => write!(f, "distance {distance} is shorter than the {needed} that accelerating to the speed and back needs"),
        }
    }
}

impl std::error::Error for ProfileError {}

fn advance(s: [f64; 4], snap: f64, t: f64) -> [f64; 4] {
    let [p, v, a, j] = s;
    [
        p + v * t + a * t * t / 2.0 + j * t.powi(3) / 6.0 + snap * t.powi(4) / 24.0,
        v + a * t + j * t * t / 2.0 + snap * t.powi(3) / 6.0,
        a + j * t + snap * t * t / 2.0,
        j + snap * t,
    ]
}

impl SnapProfile {
    /// A profile over `distance` with the given peak speed and acceleration and
    /// the duration of each acceleration S-curve. If the speed is reached before
    /// the acceleration plateau, the acceleration peak is lowered to fit.
    pub fn new(distance: f64, speed: f64, acceleration: f64, ramp_time: f64) -> Result<Self, ProfileError> {
        for (what, v) in [("distance", distance), ("speed", speed), ("acceleration", acceleration), ("ramp time", ramp_time)] {
            if v.is_nan() || v <= 0.0 || v.is_infinite() {
                return Err(ProfileError::NotPositive(what, v));
            }
        }
        let (mut peak, mut plateau) = (acceleration, speed / acceleration - ramp_time);
        if plateau < 0.0 {
            plateau = 0.0;
            peak = speed / ramp_time;
        }
        let snap = 4.0 * peak / (ramp_time * ramp_time);
        let half = ramp_time / 2.0;
        let accel_distance = speed * (2.0 * ramp_time + plateau) / 2.0;
        let cruise = (distance - 2.0 * accel_distance) / speed;
        if cruise < 0.0 {
            return Err(ProfileError::TooShort { distance, needed: 2.0 * accel_distance });
        }
        let accelerate = [(half, snap), (half, -snap), (plateau, 0.0), (half, -snap), (half, snap)];
        let mut pieces: Vec<(f64, f64)> = accelerate.to_vec();
        pieces.push((cruise, 0.0));
        pieces.extend(accelerate.iter().map(|&(d, s)| (d, -s)));
        let (mut segments, mut starts) = (Vec::new(), Vec::new());
        let (mut t, mut state) = (0.0, [0.0; 4]);
        for (duration, s) in pieces.into_iter().filter(|(d, _)| *d > 0.0) {
            segments.push((t, duration, s));
            starts.push(state);
            state = advance(state, s, duration);
            t += duration;
        }
        Ok(Self { segments, starts, distance })
    }
}

impl Motion for SnapProfile {
    fn duration(&self) -> f64 {
        self.segments.last().map_or(0.0, |&(t, d, _)| t + d)
    }

    fn switch_times(&self) -> Vec<f64> {
        let mut times: Vec<f64> = self.segments.iter().map(|&(t, _, _)| t).collect();
        times.push(self.duration());
        times
    }

    fn at(&self, t: f64) -> [f64; 5] {
        if t <= 0.0 || self.segments.is_empty() {
            return [0.0; 5];
        }
        let i = self.segments.partition_point(|&(start, _, _)| start <= t).saturating_sub(1);
        let (start, duration, snap) = self.segments[i];
        if t >= start + duration && i + 1 == self.segments.len() {
            return [self.distance, 0.0, 0.0, 0.0, 0.0];
        }
        let [p, v, a, j] = advance(self.starts[i], snap, t - start);
        [p, v, a, j, snap]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polynomial_step_is_rest_to_rest_and_consistent() {
        let p = PolynomialStep::new(2.0, 0.5, 4);
        // the classic degree-9 step
        let classic = [126.0, -420.0, 540.0, -315.0, 70.0];
        assert_eq!(p.coefficients[5..], classic);
        assert_eq!(p.at(0.0), [0.0; 5]);
        let end = p.at(0.5);
        assert!((end[0] - 2.0).abs() < 1e-12 && end[1..].iter().all(|v| v.abs() < 1e-9), "{end:?}");
        let h = 1e-6;
        for t in [0.05, 0.2, 0.41] {
            let (a, b, s) = (p.at(t - h), p.at(t + h), p.at(t));
            for k in 0..4 {
                assert!(((b[k] - a[k]) / (2.0 * h) - s[k + 1]).abs() < 1e-5 * (1.0 + s[k + 1].abs()), "t={t} k={k}");
            }
        }
    }

    #[test]
    fn polynomial_step_keeps_its_digits_near_the_end() {
        // the torque holds the reference's fourth difference: at the end, where
        // the terms of p sum to 1, the second difference must still match s''
        // to rounding (the plain power sum of the degree-13 step missed by 1e-12)
        let p = PolynomialStep::new(2.0 * std::f64::consts::PI, 0.8, 6);
        let h = 1.25e-4;
        for t in [0.05, 0.4, 0.7, 0.79] {
            let (a, s, b) = (p.at(t - h)[0], p.at(t), p.at(t + h)[0]);
            let jitter = (a - 2.0 * s[0] + b - h * h * s[2] - h.powi(4) / 12.0 * s[4]).abs();
            assert!(jitter < 1e-14, "t = {t}: second difference off by {jitter:.3e}");
        }
    }

    /// `p(j / 128)` of a unit step times `2^91`, exactly: the integer `sum_i c_i
    /// j^i 2^(7 (13 - i))` (the degree-13 step's coefficients are integers).
    fn scaled_at_dyadic(step: &PolynomialStep, j: i128) -> i128 {
        step.coefficients.iter().enumerate().map(|(i, c)| (*c as i128) * j.pow(i as u32) * (1i128 << (7 * (13 - i)))).sum()
    }

    /// `p(j / 128)` of a unit step exactly, rounded once.
    fn exact_at_dyadic(step: &PolynomialStep, j: i128) -> f64 {
        scaled_at_dyadic(step, j) as f64 / 2f64.powi(91)
    }

    #[test]
    fn polynomial_step_moves_are_exact_at_dyadic_samples() {
        // the move from j / 128 to (j + 1) / 128 to one unit in the last place
        // of the move; the difference of the two rounded values misses by up
        // to a unit of the position (of 1 in the second half)
        let step = PolynomialStep::new(1.0, 1.0, 6);
        let h = 1.0 / 128.0;
        for j in 0..128 {
            let exact = (scaled_at_dyadic(&step, j + 1) - scaled_at_dyadic(&step, j)) as f64 / 2f64.powi(91);
            let accurate = step.sample_move(j as usize, h);
            assert!((accurate - exact).abs() <= f64::EPSILON * exact.abs(), "j = {j}: {accurate:e} against {exact:e}");
        }
    }

    #[test]
    fn polynomial_step_moves_match_their_taylor_series() {
        // at h = 1e-5 the series' first left-out term, h^5 s^(5) / 120, is
        // far below 1e-14 of the move from t = 0.05 to 0.75 s; there the
        // difference of two rounded positions up to 2 pi is off by up to 1.0e-8
        // of it (where the move is smallest), the move by 4.8e-15 (measured)
        let step = PolynomialStep::new(2.0 * std::f64::consts::PI, 0.8, 6);
        let h = 1e-5;
        let (mut worst, mut worst_difference) = (0.0_f64, 0.0_f64);
        for k in (5_000..75_000).step_by(997) {
            let s = step.at(k as f64 * h);
            let series = h * s[1] + h * h / 2.0 * s[2] + h.powi(3) / 6.0 * s[3] + h.powi(4) / 24.0 * s[4];
            let difference = step.at((k + 1) as f64 * h)[0] - s[0];
            worst = worst.max((step.sample_move(k, h) - series).abs() / series.abs());
            worst_difference = worst_difference.max((difference - series).abs() / series.abs());
        }
        println!("moves off their series by {worst:.1e} of themselves, differences of positions by {worst_difference:.1e}");
        assert!(worst < 1e-14 && worst_difference > 1e-13, "{worst:e}, {worst_difference:e}");
    }

    #[test]
    fn polynomial_step_values_are_correctly_rounded() {
        // compensated Horner: within one unit in the last place of the exact
        // value (measured: half a unit; plain Horner missed by up to 2.3 units)
        let step = PolynomialStep::new(1.0, 1.0, 6);
        for j in 1..128 {
            let (value, exact) = (step.at(j as f64 / 128.0)[0], exact_at_dyadic(&step, j));
            // the second half is 1 - p(1 - tau): that subtraction rounds to a unit of 1
            let unit = if j <= 64 { f64::EPSILON * exact } else { f64::EPSILON };
            assert!((value - exact).abs() <= unit, "tau = {j}/128: {value:e} against {exact:e}");
        }
    }

    fn paper() -> SnapProfile {
        // the circle of 25 mm: angle 2 pi, 0.5 m/s and 15 m/s^2 on the path
        SnapProfile::new(2.0 * std::f64::consts::PI, 0.5 / 0.025, 15.0 / 0.025, 0.02).unwrap()
    }

    #[test]
    fn ends_at_rest_at_the_distance() {
        let p = paper();
        let end = p.at(p.duration() + 1e-9);
        assert!((end[0] - p.distance).abs() < 1e-12 && end[1..].iter().all(|v| *v == 0.0), "{end:?}");
        let last = p.at(p.duration() - 1e-12);
        assert!((last[0] - p.distance).abs() < 1e-9 && last[1].abs() < 1e-9 && last[2].abs() < 1e-6, "{last:?}");
    }

    #[test]
    fn respects_the_limits() {
        let p = paper();
        let (mut max_v, mut max_a) = (0.0_f64, 0.0_f64);
        let mut t = 0.0;
        while t < p.duration() {
            let s = p.at(t);
            max_v = max_v.max(s[1].abs());
            max_a = max_a.max(s[2].abs());
            t += 1e-5;
        }
        assert!((max_v - 20.0).abs() < 1e-6, "{max_v}");
        assert!((max_a - 600.0).abs() < 1e-3, "{max_a}");
    }

    #[test]
    fn is_continuous_up_to_the_third_derivative_at_every_switch() {
        let p = paper();
        let eps = 1e-11;
        for &(start, _, _) in &p.segments[1..] {
            let (before, after) = (p.at(start - eps), p.at(start + eps));
            for k in 0..4 {
                // a jump would be finite; a continuous value moves by about 2 eps s^(k+1)
                let allowed = 4.0 * eps * (before[k + 1].abs() + after[k + 1].abs()) + 1e-12 * before[k].abs();
                assert!((before[k] - after[k]).abs() <= allowed, "t={start} k={k}: {before:?} {after:?}");
            }
        }
    }

    #[test]
    fn derivatives_are_consistent() {
        let p = paper();
        let h = 1e-6;
        for t in [0.005, 0.013, 0.03, 0.2, p.duration() - 0.01] {
            let (a, b) = (p.at(t - h), p.at(t + h));
            let s = p.at(t);
            for k in 0..3 {
                let fd = (b[k] - a[k]) / (2.0 * h);
                assert!((fd - s[k + 1]).abs() < 1e-4 * (1.0 + s[k + 1].abs()), "t={t} k={k}: {fd} vs {}", s[k + 1]);
            }
        }
    }

    #[test]
    fn refuses_impossible_motions() {
        assert!(matches!(SnapProfile::new(0.1, 20.0, 600.0, 0.02), Err(ProfileError::TooShort { .. })));
        assert!(matches!(SnapProfile::new(1.0, -1.0, 600.0, 0.02), Err(ProfileError::NotPositive("speed", _))));
        assert!(matches!(SnapProfile::new(1.0, 1.0, f64::NAN, 0.02), Err(ProfileError::NotPositive(..))));
    }
}
