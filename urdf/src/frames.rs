//! Rotations, rigid transforms and mass properties in the URDF's conventions.

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

/// `Rz(yaw) Ry(pitch) Rx(roll)`: URDF's `rpy`, the spec's `orientation`.
pub fn from_rpy([roll, pitch, yaw]: [f64; 3]) -> Matrix3<f64> {
    Rotation3::from_euler_angles(roll, pitch, yaw).into_inner()
}

/// Roll, pitch and yaw of a rotation (the inverse of [`from_rpy`]); at
/// pitch = ±90° the roll is taken as zero. nalgebra's `euler_angles` takes
/// the pitch as an arcsine, which loses digits near ±90° (4e-11 rad at 1e-7
/// rad from it); here it is an arctangent of the column's two parts, exact to
/// rounding there.
pub fn to_rpy(r: &Matrix3<f64>) -> [f64; 3] {
    let horizontal = r[(0, 0)].hypot(r[(1, 0)]);
    let pitch = (-r[(2, 0)]).atan2(horizontal);
    if horizontal > 1e-12 { [r[(2, 1)].atan2(r[(2, 2)]), pitch, r[(1, 0)].atan2(r[(0, 0)])] } else { [0.0, pitch, (-r[(0, 1)]).atan2(r[(1, 1)])] }
}

/// Rotation by `angle` about the unit vector `axis`.
pub fn about(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&Unit::new_unchecked(*axis), angle).into_inner()
}

/// A rigid transform: `x -> rotation x + translation`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// Rotation part.
    pub rotation: Matrix3<f64>,
    /// Translation part.
    pub translation: Vector3<f64>,
}

impl Transform {
    /// The identity.
    pub fn identity() -> Self {
        Self { rotation: Matrix3::identity(), translation: Vector3::zeros() }
    }

    /// A URDF `origin`: translate by `xyz`, then turn by `rpy`.
    pub fn origin(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Self { rotation: from_rpy(rpy), translation: Vector3::from(xyz) }
    }

    /// `self` followed by `next` (in `self`'s frame).
    pub fn then(&self, next: &Transform) -> Self {
        Self { rotation: self.rotation * next.rotation, translation: self.translation + self.rotation * next.translation }
    }
}

/// A body's mass, centre of mass and inertia about it, in one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass.
    pub com: Vector3<f64>,
    /// Inertia about the centre of mass.
    pub inertia: Matrix3<f64>,
}

impl MassProperties {
    /// Nothing.
    pub fn none() -> Self {
        Self { mass: 0.0, com: Vector3::zeros(), inertia: Matrix3::zeros() }
    }

    /// The same body seen from a frame in which its own frame is `pose`.
    pub fn moved(&self, pose: &Transform) -> Self {
        let r = pose.rotation;
        Self { mass: self.mass, com: pose.transform_point(&self.com), inertia: r * self.inertia * r.transpose() }
    }

    /// Two bodies welded together (same frame): the parallel-axis theorem.
    pub fn welded(&self, other: &MassProperties) -> Self {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return Self { mass: 0.0, com: Vector3::zeros(), inertia: self.inertia + other.inertia };
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let shifted = |part: &MassProperties| {
            let d = part.com - com;
            part.inertia + (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * part.mass
        };
        Self { mass, com, inertia: shifted(self) + shifted(other) }
    }
}

impl Transform {
    /// A point given in the transform's child frame, in its parent frame.
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.translation
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpy_round_trips_including_gimbal_lock() {
        for rpy in [[0.3, -0.7, 1.1], [-2.9, 1.2, -0.4], [0.0, std::f64::consts::FRAC_PI_2, 0.8], [0.0, -std::f64::consts::FRAC_PI_2, -2.0]] {
            let r = from_rpy(rpy);
            assert!((from_rpy(to_rpy(&r)) - r).amax() < 1e-15, "{rpy:?}");
        }
    }

    /// 1e-7 rad from pitch = 90° the arctangent keeps the pitch to rounding,
    /// where nalgebra's arcsine is off by 4e-11 rad.
    #[test]
    fn the_pitch_near_gimbal_lock_is_exact() {
        let pitch = std::f64::consts::FRAC_PI_2 - 1e-7;
        let r = from_rpy([0.4, pitch, -0.3]);
        let nalgebra_pitch = Rotation3::from_matrix_unchecked(r).euler_angles().1;
        assert!((to_rpy(&r)[1] - pitch).abs() < 1e-15, "{:e}", to_rpy(&r)[1] - pitch);
        assert!((nalgebra_pitch - pitch).abs() > 1e-12, "{:e}", nalgebra_pitch - pitch);
    }

    #[test]
    fn rodrigues_turns_about_its_axis() {
        let axis = Vector3::new(1.0, -2.0, 0.5).normalize();
        let r = about(&axis, 0.7);
        assert!((r * axis - axis).amax() < 1e-15);
        assert!((r * r.transpose() - Matrix3::identity()).amax() < 1e-15);
        assert!((about(&Vector3::z(), 0.7) - from_rpy([0.0, 0.0, 0.7])).amax() < 1e-15);
    }

    #[test]
    fn welding_keeps_the_inertia_about_any_point() {
        // two point masses of 1 and 3 kg at x = 0 and x = 2: centre at 1.5,
        // inertia about it 1 * 1.5^2 + 3 * 0.5^2 = 3 about y and z
        let point = |m: f64, x: f64| MassProperties { mass: m, com: Vector3::new(x, 0.0, 0.0), inertia: Matrix3::zeros() };
        let both = point(1.0, 0.0).welded(&point(3.0, 2.0));
        assert_eq!(both.mass, 4.0);
        assert!((both.com - Vector3::new(1.5, 0.0, 0.0)).amax() < 1e-15);
        assert!((both.inertia - Matrix3::from_diagonal(&Vector3::new(0.0, 3.0, 3.0))).amax() < 1e-15);
    }
}
