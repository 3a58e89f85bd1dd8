//! The model linearised at a rest state (`flexdae analyze`, the paper's
//! Fig. 4): its modes with the motors free and locked, the transmission zeros
//! of `u -> Z`, and frequency responses from the motor torques.
//!
//! With `q = [q_a; q_m]` the linearised equations are `M q'' + D q' + K q =
//! B u`, `M = diag(M_a, M_m)`, `B` the motor rows. The arm rows' `D` and `K`
//! are the residual's exact Jacobians at rest; the motor rows' (`M_m v_m' =
//! tau_m + u`) are central differences of the spring forces, exact to
//! rounding for the spec's polynomial springs.

use crate::analysis::{ZeroDynamicsError, zero_dynamics};
use crate::error::SimError;
use flexdae_model::{Model, State};
use flexdae_solver::RowRoles;
use nalgebra::{Complex, DMatrix, DVector, SVector};

/// The linearised model at a rest state.
#[derive(Debug, Clone)]
pub struct Linearised<const N: usize, const M: usize> {
    /// The rest state.
    pub state: State<N, M>,
    /// `M` of `q = [q_a; q_m]`, `(N + M)` square.
    pub mass: DMatrix<f64>,
    /// `D`, the slope in `q'`.
    pub damping: DMatrix<f64>,
    /// `K`, the slope in `q` (springs and gravity).
    pub stiffness: DMatrix<f64>,
}

/// One mode: a complex pair `s = -zeta w +- i w sqrt(1 - zeta^2)`, or a real pole.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Mode {
    /// `|s| / 2 pi`: the undamped natural frequency, Hz.
    pub frequency_hz: f64,
    /// `-Re s / |s|` (1 for a stable real pole, negative for a growing one;
    /// `None` for a rigid-body mode at `s = 0`).
    pub damping: Option<f64>,
}

/// Newton iterations of the static deflection.
const MAX_ITERATIONS: usize = 50;

/// The rest state with the actuated arm DOFs at `actuated` (in the order of
/// the motors): every other arm DOF and every motor at its static deflection
/// under the springs and gravity, by Newton on the arm residual.
pub fn rest_state_at<const N: usize, const M: usize, R: Model<N, M>>(robot: &R, actuated: &SVector<f64, M>) -> Result<State<N, M>, SimError> {
    let roles = RowRoles::of::<R>().ok_or_else(|| SimError::setup("the robot's DOF and motor names do not fit its dimensions"))?;
    let (motor_dof, free) = (roles.motor_dof, roles.elastic());
    let mut x = State::<N, M>::zeros();
    for (j, &k) in motor_dof.iter().enumerate() {
        x.q_a[k] = actuated[j];
        x.q_m[j] = actuated[j];
    }
    let still = SVector::<f64, N>::zeros();
    for _ in 0..MAX_ITERATIONS {
        let r = robot.arm_residual(&x, &still);
        let jac = robot.arm_residual_jacobians(&x, &still);
        // unknowns: the free arm DOFs, then the motors
        let a = DMatrix::from_fn(N, N, |i, c| if c < free.len() { jac.dq_a[(i, free[c])] } else { jac.dq_m[(i, c - free.len())] });
        let step = a
            .lu()
            .solve(&DVector::from_column_slice(r.as_slice()))
            .ok_or_else(|| SimError::solver("the static stiffness is singular at this configuration"))?;
        if !step.iter().all(|v| v.is_finite()) {
            return Err(SimError::solver("the static deflection is not finite"));
        }
        for (c, &k) in free.iter().enumerate() {
            x.q_a[k] -= step[c];
        }
        for j in 0..M {
            x.q_m[j] -= step[free.len() + j];
        }
        if step.amax() <= 16.0 * f64::EPSILON * x.q_a.amax().max(x.q_m.amax()).max(1.0) {
            return Ok(x);
        }
    }
    Err(SimError::solver(format!("the static deflection did not converge in {MAX_ITERATIONS} Newton iterations")))
}

/// A pole this small against the largest is a rigid-body mode (`s = 0` in
/// exact arithmetic; the eigenvalues of a double zero scatter by about the
/// square root of the rounding).
const RIGID: f64 = 1e-6;

/// Central-difference step of the motor rows' derivatives.
const DIFFERENCE_STEP: f64 = 1e-6;

impl<const N: usize, const M: usize> Linearised<N, M> {
    /// The linearisation at the rest state `x`.
    pub fn at<R: Model<N, M>>(robot: &R, x: &State<N, M>) -> Self {
        let dim = N + M;
        let jac = robot.arm_residual_jacobians(x, &SVector::zeros());
        let m_a = robot.mass_matrix(&x.q_a);
        let m_m = robot.dynamics_terms(x).m_m;
        let mut mass = DMatrix::zeros(dim, dim);
        let (mut damping, mut stiffness) = (DMatrix::zeros(dim, dim), DMatrix::zeros(dim, dim));
        for i in 0..N {
            for c in 0..N {
                mass[(i, c)] = m_a[(i, c)];
                damping[(i, c)] = jac.dv_a[(i, c)];
                stiffness[(i, c)] = jac.dq_a[(i, c)];
            }
            for j in 0..M {
                damping[(i, N + j)] = jac.dv_m[(i, j)];
                stiffness[(i, N + j)] = jac.dq_m[(i, j)];
            }
        }
        // motor rows: M_m a_m - tau_m(x) = u
        for j in 0..M {
            mass[(N + j, N + j)] = m_m[j];
        }
        for c in 0..dim {
            let slope = |velocity: bool| {
                let shifted = |sign: f64| {
                    let mut y = *x;
                    let value = match (velocity, c < N) {
                        (false, true) => &mut y.q_a[c],
                        (false, false) => &mut y.q_m[c - N],
                        (true, true) => &mut y.v_a[c],
                        (true, false) => &mut y.v_m[c - N],
                    };
                    *value += sign * DIFFERENCE_STEP;
                    robot.spring_forces(&y).1
                };
                -(shifted(1.0) - shifted(-1.0)) / (2.0 * DIFFERENCE_STEP)
            };
            let (dq, dv) = (slope(false), slope(true));
            for j in 0..M {
                stiffness[(N + j, c)] = dq[j];
                damping[(N + j, c)] = dv[j];
            }
        }
        Self { state: *x, mass, damping, stiffness }
    }

    /// The modes with the motors free (`u = 0`), or locked (`q_m` held).
    pub fn modes(&self, locked_motors: bool) -> Option<Vec<Mode>> {
        let dim = if locked_motors { N } else { N + M };
        let block = |m: &DMatrix<f64>| m.view((0, 0), (dim, dim)).into_owned();
        let inverse = block(&self.mass).try_inverse()?;
        let (k, d) = (&inverse * block(&self.stiffness), &inverse * block(&self.damping));
        let companion = DMatrix::from_fn(2 * dim, 2 * dim, |i, j| match (i < dim, j < dim) {
            (true, true) => 0.0,
            (true, false) => f64::from(u8::from(j - dim == i)),
            (false, true) => -k[(i - dim, j)],
            (false, false) => -d[(i - dim, j - dim)],
        });
        let schur = nalgebra::Schur::try_new(companion, f64::EPSILON, 100_000)?;
        let poles = schur.complex_eigenvalues();
        let scale = poles.iter().fold(0.0_f64, |m, p| m.max(p.norm()));
        let mut modes: Vec<Mode> = poles
            .iter()
            // the upper one of each conjugate pair, and every real pole
            .filter(|p| p.im > -1e-12 * scale)
            .map(|p| {
                let size = p.norm();
                Mode { frequency_hz: size / (2.0 * std::f64::consts::PI), damping: (size > RIGID * scale).then(|| -p.re / size) }
            })
            .collect();
        modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
        Some(modes)
    }

    /// The transmission zeros of `u -> Z` (1/s), largest real part first: the
    /// `2 (N - M)` poles of the zero dynamics, and the `-k/d` of each
    /// actuated spring-damper (the motor's own motion while the arm is held;
    /// none for an undamped gearbox, whose zero is at infinity).
    pub fn transmission_zeros<R: Model<N, M>>(&self, robot: &R) -> Result<Vec<Complex<f64>>, ZeroDynamicsError> {
        let mut zeros = zero_dynamics(robot, &self.state, &SVector::zeros())?;
        let motor_dof = RowRoles::of::<R>().map_or([0; M], |roles| roles.motor_dof);
        for (j, &k) in motor_dof.iter().enumerate() {
            let (spring, damper) = (self.stiffness[(k, N + j)], self.damping[(k, N + j)]);
            if damper != 0.0 {
                zeros.push(Complex::new(-spring / damper, 0.0));
            }
        }
        zeros.sort_by(|a, b| b.re.total_cmp(&a.re));
        Ok(zeros)
    }

    /// `(motor, tool)` acceleration magnitudes per unit torque of each motor
    /// at `frequency_hz`: `|s^2 q_m,j / u_j|` and the Euclidean norm over the
    /// position outputs (all outputs if none) of `|s^2 Z / u_j|`.
    pub fn acceleration_responses<R: Model<N, M>>(&self, robot: &R, frequency_hz: f64) -> Option<(Vec<f64>, Vec<f64>)> {
        let dim = N + M;
        let s = Complex::new(0.0, 2.0 * std::f64::consts::PI * frequency_hz);
        let pencil = DMatrix::from_fn(dim, dim, |i, j| s * s * self.mass[(i, j)] + s * self.damping[(i, j)] + Complex::new(self.stiffness[(i, j)], 0.0));
        let inputs = DMatrix::from_fn(dim, M, |i, j| Complex::new(f64::from(u8::from(i == N + j)), 0.0));
        let response = pencil.lu().solve(&inputs)?;
        let c = robot.output_jacobian(&self.state.q_a);
        let positions: Vec<usize> = (0..M).filter(|i| ["x", "y", "z"].contains(&R::INFO.outputs[*i])).collect();
        let rows: Vec<usize> = if positions.is_empty() { (0..M).collect() } else { positions };
        let motor = (0..M).map(|j| (s * s * response[(N + j, j)]).norm()).collect();
        let tool = (0..M)
            .map(|j| {
                let z = |i: usize| (0..N).fold(Complex::new(0.0, 0.0), |acc, k| acc + response[(k, j)] * c[(i, k)]) * s * s;
                rows.iter().map(|&i| z(i).norm_sqr()).sum::<f64>().sqrt()
            })
            .collect();
        Some((motor, tool))
    }
}
