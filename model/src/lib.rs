//! The contract between generated robot crates and everything that uses them.
//!
//! A robot model is the paper's general serial-link elastic robot (its
//! conventions: the README's robot spec section):
//!
//! ```text
//! M_a(q_a) v_a' = c(q_a, v_a) + g(q_a) + tau_a(q_a, q_m, v_a, v_m)     (N arm DOFs)
//! M_m      v_m' = tau_m(q_a, q_m, v_a, v_m) + u                          (M motors)
//! q_a' = v_a,   q_m' = v_m,   Z = Gamma(q_a)                             (M outputs)
//! ```
//!
//! Generated crates implement [`Model`] with straight-line, allocation-free code;
//! the structure (bodies, DOFs, outputs) is baked in, the parameter values are a
//! runtime vector named by [`RobotInfo::parameter_names`].

#![deny(missing_docs)]

use core::fmt;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// Static description of a generated robot.
#[derive(Debug)]
pub struct RobotInfo {
    /// The spec's `name`, also the generated crate's suffix.
    pub name: &'static str,
    /// Canonical text of the structure the code was generated for.
    pub structure: &'static str,
    /// The spec the crate was generated from (repository-relative where possible).
    pub spec_file: &'static str,
    /// Body names, in chain order.
    pub bodies: &'static [&'static str],
    /// Arm DOF names (`body.axis`), the order of `q_a`.
    pub dofs: &'static [&'static str],
    /// Actuated DOF names, the order of `q_m` and `u`.
    pub motors: &'static [&'static str],
    /// Output names (`x y z rx ry rz`), the order of `Z`.
    pub outputs: &'static [&'static str],
    /// Whether every gearbox spring is linear, so that each actuated row of the
    /// arm residual is affine in its motor position and speed.
    pub linear_gearboxes: bool,
    /// Names of the runtime parameters, the order of the parameter vector.
    pub parameter_names: &'static [&'static str],
    /// Parameter values of the spec the crate was generated from.
    pub nominal_parameters: &'static [f64],
}

impl RobotInfo {
    /// Index of a parameter by name.
    pub fn parameter_index(&self, name: &str) -> Option<usize> {
        self.parameter_names.iter().position(|n| *n == name)
    }
}

/// Why a parameter vector was refused.
#[derive(Debug, Clone, PartialEq)]
pub enum ParameterError {
    /// The vector has the wrong length.
    Count {
        /// Parameters the model has.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A value is NaN or infinite.
    NotFinite {
        /// Name of the parameter.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A value below what its kind allows (a negative mass or damper, a
    /// spring or motor inertia not positive), as the spec's validation.
    OutOfRange {
        /// Name of the parameter.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The bound.
        minimum: f64,
        /// Whether the bound itself is excluded.
        strict: bool,
    },
}

impl fmt::Display for ParameterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Count { expected, got } => {
                write!(f, "expected {expected} parameter values, got {got}")
            }
            Self::OutOfRange { name, value, minimum, strict } => {
                write!(f, "parameter {name} must be {} {minimum} (got {value})", if *strict { ">" } else { ">=" })
            }
            Self::NotFinite { name, value } => {
                write!(f, "parameter {name} must be finite (got {value})")
            }
        }
    }
}

impl std::error::Error for ParameterError {}

/// Check a parameter vector against a robot's names; used by generated constructors.
pub fn check_parameters(info: &RobotInfo, values: &[f64]) -> Result<(), ParameterError> {
    if values.len() != info.parameter_names.len() {
        return Err(ParameterError::Count { expected: info.parameter_names.len(), got: values.len() });
    }
    for (&value, &name) in values.iter().zip(info.parameter_names) {
        if !value.is_finite() {
            return Err(ParameterError::NotFinite { name, value });
        }
        if let Some((minimum, strict)) = minimum_of(name)
            && (value < minimum || (strict && value == minimum))
        {
            return Err(ParameterError::OutOfRange { name, value, minimum, strict });
        }
    }
    Ok(())
}

/// The bound of a parameter by its kind, the spec's rule: masses, dampers,
/// cubic terms and principal inertias `>= 0`; springs and motor inertias `> 0`.
fn minimum_of(name: &str) -> Option<(f64, bool)> {
    const AT_LEAST_ZERO: [&str; 6] = [".mass", ".damping", ".stiffness.k3", ".inertia.xx", ".inertia.yy", ".inertia.zz"];
    const ABOVE_ZERO: [&str; 6] = [".stiffness", ".stiffness.k1", ".stiffness.low", ".stiffness.high", ".stiffness.transition", ".motor.inertia"];
    if AT_LEAST_ZERO.iter().any(|s| name.ends_with(s)) {
        Some((0.0, false))
    } else if ABOVE_ZERO.iter().any(|s| name.ends_with(s)) {
        Some((0.0, true))
    } else {
        None
    }
}

/// Arm and motor positions and speeds: `x = (q_a, q_m, v_a, v_m)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State<const N: usize, const M: usize> {
    /// Arm positions `q_a`.
    pub q_a: SVector<f64, N>,
    /// Motor positions `q_m` (arm side of the gearbox).
    pub q_m: SVector<f64, M>,
    /// Arm speeds `v_a`.
    pub v_a: SVector<f64, N>,
    /// Motor speeds `v_m`.
    pub v_m: SVector<f64, M>,
}

/// An angle difference of more than half a turn taken the short way, into
/// `[-pi, pi]`: orientation outputs a turn apart are one pose.
pub fn wrap_angle(difference: f64) -> f64 {
    if difference.abs() > core::f64::consts::PI {
        (difference + core::f64::consts::PI).rem_euclid(core::f64::consts::TAU) - core::f64::consts::PI
    } else {
        difference
    }
}

/// `a + b` as the rounded sum and its rounding error, exactly (Knuth's
/// two-sum): for quantities carried to twice the working precision.
pub fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let sum = a + b;
    let b_virtual = sum - a;
    (sum, (a - (sum - b_virtual)) + (b - b_virtual))
}

/// [`two_sum`] entry by entry: `a + b` rounded, and what the rounding left out.
pub fn two_sum_vector<const N: usize>(a: &SVector<f64, N>, b: &SVector<f64, N>) -> (SVector<f64, N>, SVector<f64, N>) {
    let (mut sum, mut low) = (SVector::zeros(), SVector::zeros());
    for k in 0..N {
        (sum[k], low[k]) = two_sum(a[k], b[k]);
    }
    (sum, low)
}

/// Whether every entry is finite: a NaN or infinity makes the sum non-finite,
/// and only then (or on overflow) are the entries looked at one by one.
pub fn all_finite<const R: usize, const C: usize>(v: &SMatrix<f64, R, C>) -> bool {
    v.sum().is_finite() || v.iter().all(|x| x.is_finite())
}

impl<const N: usize, const M: usize> State<N, M> {
    /// Whether every position and speed is finite.
    pub fn is_finite(&self) -> bool {
        all_finite(&self.q_a) && all_finite(&self.q_m) && all_finite(&self.v_a) && all_finite(&self.v_m)
    }

    /// All zero: the robot at rest in its zero configuration.
    pub fn zeros() -> Self {
        Self { q_a: SVector::zeros(), q_m: SVector::zeros(), v_a: SVector::zeros(), v_m: SVector::zeros() }
    }
}

/// The elastic rows of the arm residual and of its exact slopes
/// ([`Model::elastic_slopes`]): each `N x N` (or `N`) with the rows of the
/// actuated DOFs zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElasticSlopes<const N: usize> {
    /// The residual `r`.
    pub r: SVector<f64, N>,
    /// `dr/da_a = M_a`.
    pub mass: SMatrix<f64, N, N>,
    /// `dr/dv_a`.
    pub damping: SMatrix<f64, N, N>,
    /// `dr/dq_a`.
    pub stiffness: SMatrix<f64, N, N>,
}

/// Jacobians of the arm residual `r = M_a a_a - c - g - tau_a`.
///
/// The Jacobian with respect to `a_a` is `M_a` itself ([`Model::mass_matrix`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResidualJacobians<const N: usize, const M: usize> {
    /// `dr/dq_a`.
    pub dq_a: SMatrix<f64, N, N>,
    /// `dr/dq_m`.
    pub dq_m: SMatrix<f64, N, M>,
    /// `dr/dv_a`.
    pub dv_a: SMatrix<f64, N, N>,
    /// `dr/dv_m`.
    pub dv_m: SMatrix<f64, N, M>,
}

/// What forward dynamics needs, evaluated in one pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicsTerms<const N: usize, const M: usize> {
    /// `M_a(q_a)`.
    pub m_a: SMatrix<f64, N, N>,
    /// `c + g + tau_a`, so that `M_a v_a' = rhs_a`.
    pub rhs_a: SVector<f64, N>,
    /// `tau_m`, so that `M_m v_m' = tau_m + u`.
    pub tau_m: SVector<f64, M>,
    /// Diagonal of `M_m`.
    pub m_m: SVector<f64, M>,
}

/// `cos q_a` and `sin q_a`, entry by entry: inputs of the Newton functions, so
/// that an iteration that moves `q_a` from where a step started can update
/// them ([`TrigStep`]) instead of calling the trigonometric functions again.
/// Entries of translational DOFs are not read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trig<const N: usize> {
    /// `cos q_a`.
    pub cos: SVector<f64, N>,
    /// `sin q_a`.
    pub sin: SVector<f64, N>,
}

impl<const N: usize> Trig<N> {
    /// Exact values at `q_a` (musl's `sincos`, in Rust: the same on every
    /// platform, and without the C library's rounding-mode switches, which
    /// took a tenth of a feedforward step).
    pub fn of(q_a: &SVector<f64, N>) -> Self {
        let mut trig = Self { cos: SVector::zeros(), sin: SVector::zeros() };
        for (k, q) in q_a.iter().enumerate() {
            (trig.sin[k], trig.cos[k]) = libm::sincos(*q);
        }
        trig
    }

    /// The values at the end of `step`.
    pub fn moved(&self, step: &TrigStep<N>) -> Self {
        Self { cos: self.cos + step.d_cos, sin: self.sin + step.d_sin }
    }
}

/// A move `d_q` of the arm positions with the increments it gives their
/// cosines and sines, each to the rounding of the increment (not of the
/// values): what [`Model::output_increment`] needs to give the tool's move to
/// the rounding of the move. Entries of translational DOFs are not read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrigStep<const N: usize> {
    /// The move of `q_a`.
    pub d_q: SVector<f64, N>,
    /// `cos(q_a + d_q) - cos q_a`.
    pub d_cos: SVector<f64, N>,
    /// `sin(q_a + d_q) - sin q_a`.
    pub d_sin: SVector<f64, N>,
}

/// `sin d` and `cos d - 1`, each to its own rounding: a Taylor series for the
/// small moves of one sample (its first neglected term is below 3e-22 of the
/// value for `|d| <= 1e-2`), the half-angle form beyond.
#[inline]
fn sin_and_cos_minus_one(d: f64) -> (f64, f64) {
    if d.abs() <= 1e-2 {
        // the Taylor coefficients as products: their rounding (1e-16 of
        // terms below 2e-5 of the value) is far below the value's own
        const SIN: [f64; 3] = [-1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0];
        const COS: [f64; 4] = [-0.5, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40320.0];
        let d2 = d * d;
        let sin = d + d * d2 * (SIN[0] + d2 * (SIN[1] + d2 * SIN[2]));
        let cos_minus_one = d2 * (COS[0] + d2 * (COS[1] + d2 * (COS[2] + d2 * COS[3])));
        (sin, cos_minus_one)
    } else {
        let half = (d / 2.0).sin();
        (d.sin(), -2.0 * half * half)
    }
}

impl<const N: usize> TrigStep<N> {
    /// The move `d_q` from the positions whose cosines and sines are `trig`.
    pub fn of(trig: &Trig<N>, d_q: &SVector<f64, N>) -> Self {
        let mut step = Self { d_q: *d_q, d_cos: SVector::zeros(), d_sin: SVector::zeros() };
        for k in 0..N {
            let (sin_d, cos_d_minus_one) = sin_and_cos_minus_one(d_q[k]);
            // cos(q + d) - cos q = cos q (cos d - 1) - sin q sin d, and alike for sin
            step.d_cos[k] = trig.cos[k] * cos_d_minus_one - trig.sin[k] * sin_d;
            step.d_sin[k] = trig.sin[k] * cos_d_minus_one + trig.cos[k] * sin_d;
        }
        step
    }
}

/// The residuals and derivatives of one feedforward Newton iteration, where the
/// velocities and accelerations depend on the positions with slopes `c_v`, `c_a`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonSystem<const N: usize, const M: usize> {
    /// Arm residual `r = M_a a_a - c - g - tau_a`.
    pub r: SVector<f64, N>,
    /// `Gamma(q_a) - z`.
    pub output_error: SVector<f64, M>,
    /// The iteration matrix `c_a M_a + c_v D + K - dg/dq_a`, with `D` and `K`
    /// the derivatives of the spring-damper forces in `v_a` and `q_a`: the
    /// exact `dr/dq_a + c_v dr/dv_a + c_a M_a` at rest, less its
    /// motion-dependent terms `d(M_a a_a - c)/dq_a` and `dc/dv_a` (relative size
    /// `O(h |v_a| + h^2 |a_a|)`).
    pub newton_matrix: SMatrix<f64, N, N>,
    /// `dGamma/dq_a`.
    pub dz_dq_a: SMatrix<f64, M, N>,
    /// For motor `j` driving DOF `k`: `dr_k/dq_m,j + c_v dr_k/dv_m,j`.
    pub motor_slopes: SVector<f64, M>,
}

/// A generated robot model: `N` arm DOFs, `M` motors and outputs.
///
/// Every method is allocation-free straight-line arithmetic.
pub trait Model<const N: usize, const M: usize>: Sized + Clone + Send + Sync {
    /// Static description (names, structure, nominal parameters).
    const INFO: &'static RobotInfo;

    /// The model with the given parameter vector (order of `INFO.parameter_names`).
    fn from_parameters(values: &[f64]) -> Result<Self, ParameterError>;
    /// The parameter vector in use.
    fn parameters(&self) -> &[f64];

    /// Arm inertia matrix `M_a(q_a)`.
    fn mass_matrix(&self, q_a: &SVector<f64, N>) -> SMatrix<f64, N, N>;
    /// Coriolis and centrifugal forces `c(q_a, v_a)`.
    fn coriolis(&self, q_a: &SVector<f64, N>, v_a: &SVector<f64, N>) -> SVector<f64, N>;
    /// Gravity forces `g(q_a)`.
    fn gravity(&self, q_a: &SVector<f64, N>) -> SVector<f64, N>;
    /// Spring-damper forces `(tau_a, tau_m)`.
    fn spring_forces(&self, x: &State<N, M>) -> (SVector<f64, N>, SVector<f64, M>);
    /// Arm residual `r = M_a a_a - c - g - tau_a`.
    fn arm_residual(&self, x: &State<N, M>, a_a: &SVector<f64, N>) -> SVector<f64, N>;
    /// Jacobians of [`Model::arm_residual`] with respect to the state.
    fn arm_residual_jacobians(&self, x: &State<N, M>, a_a: &SVector<f64, N>) -> ResidualJacobians<N, M>;
    /// The elastic rows (those of the DOFs no motor drives) of the arm
    /// residual and of its exact slopes, in one evaluation; the actuated
    /// rows are zero.
    fn elastic_slopes(&self, x: &State<N, M>, a_a: &SVector<f64, N>) -> ElasticSlopes<N>;
    /// The arm residual and `Gamma(q_a) - z` in one evaluation, with `trig`
    /// the cosines and sines of `x.q_a`.
    fn newton_residual(&self, x: &State<N, M>, a_a: &SVector<f64, N>, z: &SVector<f64, M>, trig: &Trig<N>) -> (SVector<f64, N>, SVector<f64, M>);
    /// Everything a feedforward Newton iteration needs, in one evaluation
    /// (`trig` as in [`Model::newton_residual`]).
    fn newton_system(&self, x: &State<N, M>, a_a: &SVector<f64, N>, c_v: f64, c_a: f64, z: &SVector<f64, M>, trig: &Trig<N>) -> NewtonSystem<N, M>;
    /// `Gamma(q_a + step.d_q) - Gamma(q_a)` to the rounding of the step, not of
    /// `Gamma` (`trig` the cosines and sines of `q_a`): the output constraint
    /// between samples, which the torque's fourth difference needs far below
    /// the rounding of a tool position.
    fn output_increment(&self, q_a: &SVector<f64, N>, trig: &Trig<N>, step: &TrigStep<N>) -> SVector<f64, M>;
    /// Motor torque `u = M_m a_m - tau_m` for motor accelerations `a_m`.
    fn motor_torque(&self, x: &State<N, M>, a_m: &SVector<f64, M>) -> SVector<f64, M>;
    /// `M_a`, `c + g + tau_a`, `tau_m` and `M_m` in one evaluation.
    fn dynamics_terms(&self, x: &State<N, M>) -> DynamicsTerms<N, M>;
    /// Tool point position and tool frame rotation in base coordinates.
    fn tool_pose(&self, q_a: &SVector<f64, N>) -> (Vector3<f64>, Matrix3<f64>);
    /// Output `Z = Gamma(q_a)`.
    fn output(&self, q_a: &SVector<f64, N>) -> SVector<f64, M>;
    /// Output Jacobian `dGamma/dq_a`.
    fn output_jacobian(&self, q_a: &SVector<f64, N>) -> SMatrix<f64, M, N>;
    /// `[Z', Z'', Z''', Z'''']` along a motion with the given arm velocity,
    /// acceleration, jerk and snap.
    fn output_derivatives(
        &self,
        q_a: &SVector<f64, N>,
        v_a: &SVector<f64, N>,
        a_a: &SVector<f64, N>,
        j_a: &SVector<f64, N>,
        s_a: &SVector<f64, N>,
    ) -> [SVector<f64, M>; 4];
    /// Centre of mass and frame rotation of body `body` (chain order), or `None`
    /// past the last body.
    fn body_frame(&self, q_a: &SVector<f64, N>, body: usize) -> Option<(Vector3<f64>, Matrix3<f64>)>;
}

#[cfg(test)]
mod tests {
    use super::{sin_and_cos_minus_one, wrap_angle};
    use core::f64::consts::{PI, TAU};

    /// The series of a small move against the half-angle forms (libm's
    /// `sin`, each good to an ulp or so): within two ulps of each value.
    #[test]
    fn a_small_moves_sine_and_cosine_less_one_are_the_functions_own() {
        for d in [1e-2, -7.3e-3, 3.1e-3, 1e-3, -2.2e-4, 5e-6, 1e-9] {
            let (sin, cos_minus_one) = sin_and_cos_minus_one(d);
            let half = (d / 2.0_f64).sin();
            let (sin_ref, cos_ref) = (d.sin(), -2.0 * half * half);
            assert!((sin - sin_ref).abs() <= 2.0 * f64::EPSILON * sin_ref.abs(), "sin {d}: {sin:e} against {sin_ref:e}");
            assert!((cos_minus_one - cos_ref).abs() <= 2.0 * f64::EPSILON * cos_ref.abs(), "cos - 1 {d}: {cos_minus_one:e} against {cos_ref:e}");
        }
    }

    #[test]
    fn angle_differences_a_turn_apart_are_one() {
        for (difference, wrapped) in [(0.3, 0.3), (-3.0, -3.0), (TAU + 0.1, 0.1), (-TAU - 0.1, -0.1), (1.5 * PI, -0.5 * PI), (-1.5 * PI, 0.5 * PI)] {
            assert!((wrap_angle(difference) - wrapped).abs() < 1e-15, "{difference}: {}", wrap_angle(difference));
        }
        // within a turn a difference is kept as it is, bit for bit
        assert_eq!(wrap_angle(-PI), -PI);
        assert_eq!(wrap_angle(3.1), 3.1);
    }
}
