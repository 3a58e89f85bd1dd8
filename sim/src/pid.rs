//! Discrete diagonal PID on the motor positions (`y_m = q_m`, reference
//! `q_m,desired` from the feedforward), one controller per motor.

use nalgebra::SVector;
use serde::Deserialize;

/// Gains of one motor's PID, in N m / rad, N m / (rad s) and N m s / rad.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidGains {
    /// Proportional gain.
    pub kp: f64,
    /// Integral gain.
    pub ki: f64,
    /// Derivative gain.
    pub kd: f64,
}

impl PidGains {
    /// Gains for a motor of inertia `inertia` (arm side) that place a PID's
    /// three closed-loop poles at `-bandwidth` (rad/s), treating the motor as a
    /// free inertia: `kp = 3 J w^2`, `ki = J w^3`, `kd = 3 J w`.
    pub fn triple_pole(inertia: f64, bandwidth: f64) -> Self {
        Self { kp: 3.0 * inertia * bandwidth.powi(2), ki: inertia * bandwidth.powi(3), kd: 3.0 * inertia * bandwidth }
    }
}

/// The controllers of all `M` motors, sampled every `h`.
#[derive(Debug, Clone)]
pub struct Pid<const M: usize> {
    gains: [PidGains; M],
    h: f64,
    integral: SVector<f64, M>,
    previous_error: SVector<f64, M>,
}

impl<const M: usize> Pid<M> {
    /// Controllers at rest (no accumulated error).
    pub fn new(gains: [PidGains; M], h: f64) -> Self {
        Self { gains, h, integral: SVector::zeros(), previous_error: SVector::zeros() }
    }

    /// Torque for measured motor positions `q_m` against references `q_m_ref`.
    pub fn update(&mut self, q_m_ref: &SVector<f64, M>, q_m: &SVector<f64, M>) -> SVector<f64, M> {
        let error = q_m_ref - q_m;
        self.integral += error * self.h;
        let derivative = (error - self.previous_error) / self.h;
        self.previous_error = error;
        SVector::from_fn(|j, _| {
            let g = self.gains[j];
            g.kp * error[j] + g.ki * self.integral[j] + g.kd * derivative[j]
        })
    }
}
