//! The "real" robot: forward dynamics (paper eq. 2) of a generated model with
//! its own parameter values, integrated accurately between samples with the
//! motor torque held constant over each sample.

use flexdae_model::{Model, State};
use nalgebra::{SVector, Vector3};
use ode_solvers::{DVector, Dop853, System};
use std::fmt;

/// Integrator tolerances of the plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Accuracy {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
}

impl Default for Accuracy {
    fn default() -> Self {
        Self { rtol: 1e-12, atol: 1e-14 }
    }
}

/// The plant could not be advanced.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantError {
    /// Start of the interval.
    pub t: f64,
    /// What went wrong.
    pub message: String,
}

impl fmt::Display for PlantError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "plant simulation at t = {:.6} s: {}", self.t, self.message)
    }
}

impl std::error::Error for PlantError {}

/// Arm and motor accelerations `(v_a', v_m')` of the model at `x` under torque `u`.
pub fn accelerations<const N: usize, const M: usize, R: Model<N, M>>(
    robot: &R,
    x: &State<N, M>,
    u: &SVector<f64, M>,
) -> Option<(SVector<f64, N>, SVector<f64, M>)> {
    let terms = robot.dynamics_terms(x);
    let a_a = terms.m_a.cholesky()?.solve(&terms.rhs_a);
    let a_m = (terms.tau_m + u).component_div(&terms.m_m);
    Some((a_a, a_m))
}

fn pack<const N: usize, const M: usize>(x: &State<N, M>) -> DVector<f64> {
    DVector::from_iterator(2 * (N + M), x.q_a.iter().chain(x.q_m.iter()).chain(x.v_a.iter()).chain(x.v_m.iter()).copied())
}

fn unpack<const N: usize, const M: usize>(y: &DVector<f64>) -> State<N, M> {
    let s = y.as_slice();
    State {
        q_a: SVector::from_column_slice(&s[..N]),
        q_m: SVector::from_column_slice(&s[N..N + M]),
        v_a: SVector::from_column_slice(&s[N + M..2 * N + M]),
        v_m: SVector::from_column_slice(&s[2 * N + M..]),
    }
}

struct Held<'a, R, const N: usize, const M: usize> {
    robot: &'a R,
    u: SVector<f64, M>,
}

impl<R: Model<N, M>, const N: usize, const M: usize> System<f64, DVector<f64>> for Held<'_, R, N, M> {
    fn system(&self, _t: f64, y: &DVector<f64>, dy: &mut DVector<f64>) {
        let x: State<N, M> = unpack(y);
        let (a_a, a_m) = accelerations(self.robot, &x, &self.u).unwrap_or((SVector::repeat(f64::NAN), SVector::repeat(f64::NAN)));
        let d = dy.as_mut_slice();
        d[..N].copy_from_slice(x.v_a.as_slice());
        d[N..N + M].copy_from_slice(x.v_m.as_slice());
        d[N + M..2 * N + M].copy_from_slice(a_a.as_slice());
        d[2 * N + M..].copy_from_slice(a_m.as_slice());
    }
}

/// A simulated robot.
#[derive(Debug, Clone)]
pub struct Plant<R, const N: usize, const M: usize> {
    robot: R,
    state: State<N, M>,
    t: f64,
    accuracy: Accuracy,
}

impl<R: Model<N, M>, const N: usize, const M: usize> Plant<R, N, M> {
    /// The robot in state `x0` at time `t0`.
    pub fn new(robot: R, x0: State<N, M>, t0: f64, accuracy: Accuracy) -> Self {
        Self { robot, state: x0, t: t0, accuracy }
    }

    /// Current state.
    pub fn state(&self) -> &State<N, M> {
        &self.state
    }

    /// The plant's model.
    pub fn robot(&self) -> &R {
        &self.robot
    }

    /// Tool position of the current state.
    pub fn tool_position(&self) -> Vector3<f64> {
        self.robot.tool_pose(&self.state.q_a).0
    }

    /// Hold `u` for `duration` and return the states at `points` equally spaced
    /// instants inside the interval and at its end (the last entry is the new
    /// state). The state is unchanged on error.
    pub fn advance(&mut self, u: &SVector<f64, M>, duration: f64, points: usize) -> Result<Vec<(f64, State<N, M>)>, PlantError> {
        let points = points.max(1);
        let fail = |message: String| PlantError { t: self.t, message };
        if !u.iter().all(|v| v.is_finite()) {
            return Err(fail("torque is not finite".into()));
        }
        let system = Held::<R, N, M> { robot: &self.robot, u: *u };
        let dx = duration / points as f64;
        let mut stepper = Dop853::new(system, self.t, self.t + duration, dx, pack(&self.state), self.accuracy.rtol, self.accuracy.atol);
        stepper.integrate().map_err(|e| fail(format!("{e:?}")))?;
        let (ts, ys) = (stepper.x_out(), stepper.y_out());
        let mut out = Vec::with_capacity(points);
        for k in 1..=points {
            let target = self.t + dx * k as f64;
            let i =
                ts.iter().position(|t| (t - target).abs() <= 1e-9 * duration.max(1e-300) + 1e-15).ok_or_else(|| fail(format!("no output at t = {target}")))?;
            let x: State<N, M> = unpack(&ys[i]);
            if !x.q_a.iter().chain(x.v_a.iter()).all(|v| v.is_finite()) {
                return Err(fail("state is not finite".into()));
            }
            out.push((target, x));
        }
        let (t_end, x_end) = *out.last().expect("at least one point");
        self.t = t_end;
        self.state = x_end;
        Ok(out)
    }
}
