//! Tool references: a circle traversed with a [`SnapProfile`].

use crate::profile::Motion;
use nalgebra::{SVector, Vector3};

/// A circle in any plane: `p(t) = centre + r (cos Q(t) e1 + sin Q(t) e2)`, so
/// it starts at `centre + r e1` heading along `e2`.
pub struct CirclePath {
    /// Centre, base frame.
    pub centre: Vector3<f64>,
    /// Unit vector from the centre to the start point.
    pub e1: Vector3<f64>,
    /// Unit vector of the start direction, orthogonal to `e1`.
    pub e2: Vector3<f64>,
    /// Radius.
    pub radius: f64,
    /// The path angle `Q(t)`.
    pub angle: Box<dyn Motion + Send + Sync>,
}

impl CirclePath {
    /// The circle through `start`, heading along `heading`, turning toward
    /// `toward_centre` (both directions are made orthonormal).
    pub fn through(start: Vector3<f64>, toward_centre: Vector3<f64>, heading: Vector3<f64>, radius: f64, angle: impl Motion + Send + Sync + 'static) -> Self {
        let e1 = -toward_centre.normalize();
        let e2 = (heading - e1 * heading.dot(&e1)).normalize();
        Self { centre: start - e1 * radius, e1, e2, radius, angle: Box::new(angle) }
    }

    /// Position and its first four time derivatives at time `t`.
    pub fn at(&self, t: f64) -> [Vector3<f64>; 5] {
        let mut out = self.from_centre(t);
        out[0] += self.centre;
        out
    }

    /// [`CirclePath::at`] relative to the centre: the position to the rounding
    /// of the radius rather than of the tool's distance from the base.
    pub fn from_centre(&self, t: f64) -> [Vector3<f64>; 5] {
        let [q, q1, q2, q3, q4] = self.angle.at(t);
        // z = r e^{iQ}: z^(k) = P_k z with P_{k+1} = P_k' + i Q' P_k
        let p =
            [(1.0, 0.0), (0.0, q1), (-q1 * q1, q2), (-3.0 * q1 * q2, q3 - q1.powi(3)), (q1.powi(4) - 4.0 * q1 * q3 - 3.0 * q2 * q2, q4 - 6.0 * q1 * q1 * q2)];
        let (c, s) = (q.cos(), q.sin());
        let mut out = [Vector3::zeros(); 5];
        for (k, (re, im)) in p.into_iter().enumerate() {
            // (re + i im) (cos Q + i sin Q)
            let (x, y) = (re * c - im * s, re * s + im * c);
            out[k] = (self.e1 * x + self.e2 * y) * self.radius;
        }
        out
    }

    /// The tool's move from sample `k` (`t = k h`) to the next, to the
    /// rounding of the move when the angle's moves are
    /// ([`Motion::sample_move`]): the chord `2 r sin(dQ / 2)` along the
    /// direction at the mean angle.
    pub fn sample_move(&self, k: usize, h: f64) -> Vector3<f64> {
        let turn = self.angle.sample_move(k, h);
        let mean = self.angle.at(k as f64 * h)[0] + turn / 2.0;
        let chord = 2.0 * self.radius * (turn / 2.0).sin();
        (self.e2 * mean.cos() - self.e1 * mean.sin()) * chord
    }

    /// Time the motion ends.
    pub fn duration(&self) -> f64 {
        self.angle.duration()
    }
}

/// Picks the model's outputs out of Cartesian references: outputs `x y z` are
/// the tool position's components; orientation outputs stay at their start
/// values (the circle moves the tool point only).
#[derive(Debug, Clone)]
pub struct OutputMap<const M: usize> {
    /// Index into `x y z` of each output, or `None` for an orientation output.
    position_index: [Option<usize>; M],
    /// Values of the orientation outputs.
    fixed: SVector<f64, M>,
}

impl<const M: usize> OutputMap<M> {
    /// For output names `names` (`x y z rx ry rz`), with `start` the outputs at rest.
    pub fn new(names: &[&str], start: &SVector<f64, M>) -> Self {
        let mut position_index = [None; M];
        for (slot, name) in position_index.iter_mut().zip(names) {
            *slot = ["x", "y", "z"].iter().position(|a| a == name);
        }
        Self { position_index, fixed: *start }
    }

    /// The outputs of Cartesian position (or of a derivative or move if `derivative`).
    pub fn outputs(&self, cartesian: &Vector3<f64>, derivative: bool) -> SVector<f64, M> {
        SVector::from_fn(|i, _| match self.position_index[i] {
            Some(axis) => cartesian[axis],
            None if derivative => 0.0,
            None => self.fixed[i],
        })
    }

    /// Whether every output is a position (the tool path error is then the
    /// distance in the output space).
    pub fn position_indices(&self) -> &[Option<usize>; M] {
        &self.position_index
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::SnapProfile;

    #[test]
    fn moves_are_the_positions_differences_and_match_their_taylor_series() {
        // the chord along the mean direction against the difference of two
        // positions (to their rounding: of the angle, up to 2 pi, times the
        // radius), and against the series of the analytic derivatives at h =
        // 1e-5 (its first left-out term below 1e-15 of the move)
        let angle = crate::profile::PolynomialStep::new(2.0 * std::f64::consts::PI, 0.8, 6);
        let path = CirclePath::through(Vector3::new(2.0, 0.0, -0.3), Vector3::new(-1.0, 0.0, 0.0), Vector3::new(0.0, 0.0, 1.0), 0.025, angle);
        let h = 1e-5;
        let (mut off_differences, mut off_series) = (0.0_f64, 0.0_f64);
        for k in (5_000..75_000).step_by(997) {
            let (p, chord) = (path.from_centre(k as f64 * h), path.sample_move(k, h));
            let difference = path.from_centre((k + 1) as f64 * h)[0] - p[0];
            let series = p[1] * h + p[2] * (h * h / 2.0) + p[3] * (h.powi(3) / 6.0) + p[4] * (h.powi(4) / 24.0);
            off_differences = off_differences.max((chord - difference).norm());
            off_series = off_series.max((chord - series).norm() / series.norm());
        }
        println!("moves off the positions' differences by {off_differences:.1e} m, off their series by {off_series:.1e} of themselves");
        assert!(off_differences < 16.0 * f64::EPSILON * 0.025 && off_series < 1e-14, "{off_differences:e} m, {off_series:e}");
    }

    #[test]
    fn derivatives_match_finite_differences_and_radius_holds() {
        let angle = SnapProfile::new(2.0 * std::f64::consts::PI, 20.0, 600.0, 0.02).unwrap();
        let path = CirclePath::through(Vector3::new(2.0, 0.0, -0.3), Vector3::new(-1.0, 0.0, 0.0), Vector3::new(0.0, 0.0, 1.0), 0.025, angle);
        let h = 1e-6;
        for t in [0.004, 0.0237, 0.1, 0.3] {
            let (a, b, p) = (path.at(t - h), path.at(t + h), path.at(t));
            assert!(((p[0] - path.centre).norm() - 0.025).abs() < 1e-15);
            for k in 0..4 {
                let fd = (b[k] - a[k]) / (2.0 * h);
                assert!((fd - p[k + 1]).norm() < 1e-5 * (1.0 + p[k + 1].norm()), "t={t} k={k}");
            }
        }
        assert!((path.at(0.0)[0] - Vector3::new(2.0, 0.0, -0.3)).norm() < 1e-15);
    }
}
