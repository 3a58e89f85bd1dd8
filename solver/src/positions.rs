//! The condensed Newton solve shared by the BDF step and the static initial state.
//!
//! The model class has a structure worth using: motor coordinates enter only
//! the rows of the actuated DOFs (through their gearbox springs). So the
//! `N - M` elastic rows of the arm residual and the `M` output constraints
//! `Gamma(q_a) = Z_d` form `N` equations in `q_a` alone; each `q_m` then
//! follows from its own actuated row. Velocities and accelerations are affine
//! in the unknown positions: `v = c_v q + b_v`, `a = c_a q + b_a` (the BDF
//! formulas for a step, all zero for a static solve).

use crate::linalg;
use flexdae_model::{Model, State};
use nalgebra::{SMatrix, SVector};

/// `v = c_v q + b_v` and `a = c_a q + b_a` for the arm and `v_m = c_v q_m + b_vm`
/// for the motors.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Affine<const N: usize, const M: usize> {
    pub c_v: f64,
    pub c_a: f64,
    pub b_v: SVector<f64, N>,
    pub b_a: SVector<f64, N>,
    pub b_vm: SVector<f64, M>,
}

impl<const N: usize, const M: usize> Affine<N, M> {
    /// Zero velocities and accelerations, whatever the positions.
    pub fn at_rest() -> Self {
        Self { c_v: 0.0, c_a: 0.0, b_v: SVector::zeros(), b_a: SVector::zeros(), b_vm: SVector::zeros() }
    }

    pub fn arm(&self, q_a: &SVector<f64, N>) -> (SVector<f64, N>, SVector<f64, N>) {
        (q_a * self.c_v + self.b_v, q_a * self.c_a + self.b_a)
    }

    pub fn motor_speed(&self, q_m: &SVector<f64, M>) -> SVector<f64, M> {
        q_m * self.c_v + self.b_vm
    }
}

/// Which rows are which: the DOF index of each motor and the elastic DOFs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RowRoles<const N: usize, const M: usize> {
    pub motor_dof: [usize; M],
    /// The first `N - M` entries are the elastic DOFs, in order.
    pub elastic_dof: [usize; N],
}

impl<const N: usize, const M: usize> RowRoles<N, M> {
    /// Read from the robot's DOF and motor names; `None` if they do not fit
    /// (a motor that names no DOF, or the counts disagree with `N` and `M`).
    pub fn of<R: Model<N, M>>() -> Option<Self> {
        let info = R::INFO;
        if info.dofs.len() != N || info.motors.len() != M || M > N {
            return None;
        }
        let mut motor_dof = [0; M];
        for (slot, name) in motor_dof.iter_mut().zip(info.motors) {
            *slot = info.dofs.iter().position(|d| d == name)?;
        }
        let mut elastic_dof = [0; N];
        let mut count = 0;
        for k in 0..N {
            if !motor_dof.contains(&k) {
                elastic_dof[count] = k;
                count += 1;
            }
        }
        (count == N - M).then_some(Self { motor_dof, elastic_dof })
    }

    fn elastic(&self) -> &[usize] {
        &self.elastic_dof[..N - M]
    }
}

/// Why the position solve stopped without a solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SolveFailure {
    /// No convergence within the iteration limit.
    NotConverged {
        /// Iterations spent.
        iterations: usize,
        /// Largest scaled residual at the last iterate.
        residual: f64,
    },
    /// The Newton matrix is singular (e.g. the arm is stretched out).
    Singular {
        /// Iterations spent.
        iterations: usize,
    },
    /// A model evaluation gave NaN or infinity.
    NotFinite {
        /// Iterations spent.
        iterations: usize,
    },
}

/// Newton settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonSettings {
    /// Converged when the Newton step is below `tolerance * max(1, |q|_inf)`.
    pub tolerance: f64,
    /// Iteration limit per solve.
    pub max_iterations: usize,
    /// Largest change of any position in one iteration (a trust region that
    /// keeps far starting guesses from jumping to another branch).
    pub max_step: f64,
}

/// The converged positions.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Solved<const N: usize, const M: usize> {
    pub state: State<N, M>,
    pub a_a: SVector<f64, N>,
    pub iterations: usize,
}

/// Scaled residual of the position equations: elastic rows divided by their
/// Newton-matrix row size (so in position units), constraints as they are.
fn equations<const N: usize, const M: usize, R: Model<N, M>>(
    robot: &R,
    roles: &RowRoles<N, M>,
    affine: &Affine<N, M>,
    q_a: &SVector<f64, N>,
    q_m: &SVector<f64, M>,
    z: &SVector<f64, M>,
) -> (SVector<f64, N>, SMatrix<f64, N, N>) {
    let (v_a, a_a) = affine.arm(q_a);
    let x = State { q_a: *q_a, q_m: *q_m, v_a, v_m: affine.motor_speed(q_m) };
    let residual = robot.arm_residual(&x, &a_a);
    let jac = robot.arm_residual_jacobians(&x, &a_a);
    let newton_rows = jac.dq_a + jac.dv_a * affine.c_v + robot.mass_matrix(q_a) * affine.c_a;
    let (gamma, dgamma) = (robot.output(q_a), robot.output_jacobian(q_a));
    let mut f = SVector::<f64, N>::zeros();
    let mut jf = SMatrix::<f64, N, N>::zeros();
    for (row, &k) in roles.elastic().iter().enumerate() {
        let scale = newton_rows.row(k).amax();
        let scale = if scale > 0.0 { scale } else { 1.0 };
        f[row] = residual[k] / scale;
        jf.set_row(row, &(newton_rows.row(k) / scale));
    }
    for i in 0..M {
        f[N - M + i] = gamma[i] - z[i];
        jf.set_row(N - M + i, &dgamma.row(i));
    }
    (f, jf)
}

/// Solve the elastic rows and output constraints for `q_a`, starting from
/// `q_a`, then each actuated row for its `q_m`, starting from `q_m`.
pub(crate) fn solve<const N: usize, const M: usize, R: Model<N, M>>(
    robot: &R,
    roles: &RowRoles<N, M>,
    affine: &Affine<N, M>,
    z: &SVector<f64, M>,
    mut q_a: SVector<f64, N>,
    mut q_m: SVector<f64, M>,
    settings: &NewtonSettings,
) -> Result<Solved<N, M>, SolveFailure> {
    let mut iterations = 0;
    let mut converged = false;
    let mut residual = f64::INFINITY;
    while iterations < settings.max_iterations {
        iterations += 1;
        let (f, jf) = equations(robot, roles, affine, &q_a, &q_m, z);
        residual = f.amax();
        if !residual.is_finite() || !jf.iter().all(|v| v.is_finite()) {
            return Err(SolveFailure::NotFinite { iterations });
        }
        let (mut matrix, mut step) = (jf, f);
        if !linalg::solve_in_place(&mut matrix, &mut step) {
            return Err(SolveFailure::Singular { iterations });
        }
        let size = step.amax();
        if !size.is_finite() {
            return Err(SolveFailure::Singular { iterations });
        }
        if size > settings.max_step {
            step *= settings.max_step / size;
        }
        q_a -= step;
        if size <= settings.tolerance * q_a.amax().max(1.0) {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(SolveFailure::NotConverged { iterations, residual });
    }

    // Each actuated row depends on its own motor only: a diagonal Newton.
    let (v_a, a_a) = affine.arm(&q_a);
    let mut motor_converged = false;
    for _ in 0..settings.max_iterations {
        let x = State { q_a, q_m, v_a, v_m: affine.motor_speed(&q_m) };
        let r = robot.arm_residual(&x, &a_a);
        let jac = robot.arm_residual_jacobians(&x, &a_a);
        let mut largest: f64 = 0.0;
        for (j, &k) in roles.motor_dof.iter().enumerate() {
            let slope = jac.dq_m[(k, j)] + affine.c_v * jac.dv_m[(k, j)];
            let delta = r[k] / slope;
            if !delta.is_finite() {
                return Err(SolveFailure::NotFinite { iterations });
            }
            q_m[j] -= delta;
            largest = largest.max(delta.abs());
        }
        if largest <= settings.tolerance * q_m.amax().max(1.0) {
            motor_converged = true;
            break;
        }
    }
    if !motor_converged {
        return Err(SolveFailure::NotConverged { iterations, residual: f64::NAN });
    }
    let state = State { q_a, q_m, v_a, v_m: affine.motor_speed(&q_m) };
    Ok(Solved { state, a_a, iterations })
}
