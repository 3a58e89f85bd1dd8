//! The condensed Newton solve shared by the BDF step and the static initial state.
//!
//! The model class has a structure worth using: motor coordinates enter only
//! the rows of the actuated DOFs (through their gearbox springs). So the
//! `N - M` elastic rows of the arm residual and the `M` output constraints
//! `Gamma(q_a) = Z_d` form `N` equations in `q_a` alone; each `q_m` then
//! follows from its own actuated row (in closed form for a linear gearbox).
//! Velocities and accelerations are affine in the unknown positions:
//! `v = c_v q + b_v`, `a = c_a q + b_a` (the BDF formulas for a step, all zero
//! for a static solve).
//!
//! The iteration is a simplified Newton: the factored matrix of one evaluation
//! of [`Model::newton_system`] is kept while it contracts well, across
//! iterations and steps, and each iteration costs one
//! [`Model::newton_residual`]. The iteration stops once the estimated
//! remaining error `theta / (1 - theta) |dq|` is below the tolerance, `theta`
//! being the contraction of the last two steps, or once the steps stop
//! shrinking at the positions' rounding floor: with a good predictor, two
//! residual evaluations per sample even at the floor.

use crate::linalg::Lu;
use flexdae_model::{Model, NewtonSystem, State, Trig, all_finite, wrap_angle};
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

    fn state(&self, q_a: &SVector<f64, N>, q_m: &SVector<f64, M>) -> (State<N, M>, SVector<f64, N>) {
        let x = State { q_a: *q_a, q_m: *q_m, v_a: q_a * self.c_v + self.b_v, v_m: q_m * self.c_v + self.b_vm };
        (x, q_a * self.c_a + self.b_a)
    }
}

/// Which rows of the arm residual are which: the DOF each motor drives, and
/// the elastic (unactuated) DOFs, whose rows with the output constraints fix
/// the arm positions.
#[derive(Debug, Clone, Copy)]
pub struct RowRoles<const N: usize, const M: usize> {
    /// The DOF index of each motor.
    pub motor_dof: [usize; M],
    /// The first `N - M` entries are the elastic DOFs, in order.
    pub elastic_dof: [usize; N],
    /// Which outputs are angles (`rx`, `ry`, `rz`).
    pub angle_output: [bool; M],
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
        let angle_output = std::array::from_fn(|i| matches!(info.outputs.get(i), Some(&("rx" | "ry" | "rz"))));
        (count == N - M).then_some(Self { motor_dof, elastic_dof, angle_output })
    }

    /// The output error `Gamma(q_a) - z` with each angle output's taken the
    /// short way round ([`wrap_angle`]): a roll of `pi - 1e-4` and one of `-pi + 1e-4` are one pose
    /// `2e-4` apart, not `2 pi` (a tool pointing down reads roll near `+-pi`).
    pub fn wrapped(&self, mut output_error: SVector<f64, M>) -> SVector<f64, M> {
        for (e, angle) in output_error.iter_mut().zip(self.angle_output) {
            if angle {
                *e = wrap_angle(*e);
            }
        }
        output_error
    }

    /// The elastic DOFs, in order.
    pub fn elastic(&self) -> &[usize] {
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
        /// Size of the last Newton step (position units: the residual mapped
        /// through the Newton matrix).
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
    /// Converged when the estimated error is below `tolerance * max(1, |q|_inf)`
    /// or at the positions' rounding floor, whichever is larger; 0 (the
    /// feedforward's default) iterates to the floor. The motor torque holds
    /// the fourth difference of the positions, so a position error `e` shows
    /// in it amplified by about `J_m (M_a / k) (alpha_0 / h)^4`: at 0.125 ms,
    /// 1e-12 rad left in the positions is 1e3 N m of torque on the paper's robot.
    pub tolerance: f64,
    /// Iteration limit per solve.
    pub max_iterations: usize,
    /// Largest change of any position in one iteration (a trust region that
    /// keeps far starting guesses from jumping to another branch).
    pub max_step: f64,
    /// A kept matrix is refreshed when an iteration contracts by less than this,
    /// or, in a step's first five iterations, than four times the contraction
    /// a fresh matrix last achieved (at most 0.5), whichever is larger; 0
    /// refreshes it every iteration (full Newton).
    pub refresh_contraction: f64,
}

/// The kept Newton matrix of the position equations.
#[derive(Debug, Clone, Copy)]
pub(crate) struct NewtonCache<const N: usize, const M: usize> {
    /// The inverse of the scaled matrix (from its LU factors): for the small
    /// systems here one matrix-vector product solves faster than substitution.
    inverse: Option<SMatrix<f64, N, N>>,
    /// Row scales of the elastic equations (the matrix rows' largest entries).
    scales: SVector<f64, N>,
    /// The unscaled matrix `dr/dq_a + c_v dr/dv_a + c_a M_a`, for the motor rows.
    newton_matrix: SMatrix<f64, N, N>,
    motor_slopes: SVector<f64, M>,
    /// `c_v` the matrix was built for.
    c_v: f64,
    /// Contraction of the first iteration after the last refresh: what a
    /// fresh matrix achieves here (the matrix leaves out motion terms, so on
    /// a fast path even a fresh one contracts by less than full Newton).
    fresh_contraction: f64,
}

impl<const N: usize, const M: usize> NewtonCache<N, M> {
    /// No matrix yet.
    pub fn empty() -> Self {
        Self {
            inverse: None,
            scales: SVector::repeat(1.0),
            newton_matrix: SMatrix::zeros(),
            motor_slopes: SVector::zeros(),
            c_v: f64::NAN,
            fresh_contraction: 0.0,
        }
    }

    fn refresh(&mut self, roles: &RowRoles<N, M>, system: &NewtonSystem<N, M>, c_v: f64) -> bool {
        let mut matrix = SMatrix::<f64, N, N>::zeros();
        for (row, &k) in roles.elastic().iter().enumerate() {
            let scale = system.newton_matrix.row(k).amax();
            self.scales[row] = if scale > 0.0 { scale } else { 1.0 };
            matrix.set_row(row, &(system.newton_matrix.row(k) / self.scales[row]));
        }
        for i in 0..M {
            matrix.set_row(N - M + i, &system.dz_dq_a.row(i));
        }
        self.inverse = Lu::new(matrix).map(|lu| lu.inverse()).filter(|inv| inv.iter().all(|v| v.is_finite()));
        self.newton_matrix = system.newton_matrix;
        self.motor_slopes = system.motor_slopes;
        self.c_v = c_v;
        self.inverse.is_some()
    }

    /// The position equations, elastic rows scaled to position units.
    fn equations(&self, roles: &RowRoles<N, M>, r: &SVector<f64, N>, output_error: &SVector<f64, M>) -> SVector<f64, N> {
        let mut f = SVector::<f64, N>::zeros();
        for (row, &k) in roles.elastic().iter().enumerate() {
            f[row] = r[k] / self.scales[row];
        }
        for i in 0..M {
            f[N - M + i] = output_error[i];
        }
        f
    }
}

/// The converged positions.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Solved<const N: usize, const M: usize> {
    pub state: State<N, M>,
    pub a_a: SVector<f64, N>,
    pub iterations: usize,
    /// Iterations that built a new Newton matrix.
    pub refreshes: usize,
}

/// Relative step size below which a fresh Newton matrix that no longer
/// contracts is taken to be at the rounding floor of a badly conditioned robot.
const ILL_CONDITIONED_FLOOR: f64 = 1e-12;

/// Where the iteration on the arm positions stopped.
struct ArmPositions<const N: usize> {
    q_a: SVector<f64, N>,
    /// The residual of the last evaluation, before the last step.
    r: SVector<f64, N>,
    last_step: SVector<f64, N>,
    /// `cos`, `sin` of `q_a + last_step` (the last evaluation's).
    trig: Trig<N>,
    iterations: usize,
    refreshes: usize,
}

/// Solve the elastic rows and output constraints for `q_a`, starting from
/// `q_a`, then each actuated row for its `q_m`, starting from `q_m`.
#[allow(clippy::too_many_arguments)] // the pieces of one solve, each distinct
pub(crate) fn solve<const N: usize, const M: usize, R: Model<N, M>>(
    robot: &R,
    roles: &RowRoles<N, M>,
    affine: &Affine<N, M>,
    z: &SVector<f64, M>,
    q_a: SVector<f64, N>,
    q_m: SVector<f64, M>,
    settings: &NewtonSettings,
    cache: &mut NewtonCache<N, M>,
) -> Result<Solved<N, M>, SolveFailure> {
    let problem = StepProblem { robot, roles, affine, z };
    let arm = arm_positions(&problem, q_a, &q_m, settings, cache)?;
    let q_m = motor_positions(&problem, &arm, q_m, settings, cache)?;
    let (state, a_a) = affine.state(&arm.q_a, &q_m);
    Ok(Solved { state, a_a, iterations: arm.iterations, refreshes: arm.refreshes })
}

/// What one step solves: the robot, its rows, the affine BDF state and the reference.
struct StepProblem<'a, R, const N: usize, const M: usize> {
    robot: &'a R,
    roles: &'a RowRoles<N, M>,
    affine: &'a Affine<N, M>,
    z: &'a SVector<f64, M>,
}

impl<R: Model<N, M>, const N: usize, const M: usize> StepProblem<'_, R, N, M> {
    /// The arm residual and the equations the matrix solves at `q_a` (the
    /// motors at `q_m`); with no matrix in `cache`, a fresh one is evaluated
    /// and factorised (`true`).
    fn equations(
        &self,
        q_a: &SVector<f64, N>,
        q_m: &SVector<f64, M>,
        trig: &Trig<N>,
        cache: &mut NewtonCache<N, M>,
        iterations: usize,
    ) -> Result<(SVector<f64, N>, SVector<f64, N>, bool), SolveFailure> {
        let (x, a_a) = self.affine.state(q_a, q_m);
        let (r, output_error, fresh) = if cache.inverse.is_none() {
            let system = self.robot.newton_system(&x, &a_a, self.affine.c_v, self.affine.c_a, self.z, trig);
            if !all_finite(&system.r) || !all_finite(&system.newton_matrix) {
                return Err(SolveFailure::NotFinite { iterations });
            }
            if !cache.refresh(self.roles, &system, self.affine.c_v) {
                return Err(SolveFailure::Singular { iterations });
            }
            (system.r, system.output_error, true)
        } else {
            let (r, output_error) = self.robot.newton_residual(&x, &a_a, self.z, trig);
            if !all_finite(&r) || !all_finite(&output_error) {
                return Err(SolveFailure::NotFinite { iterations });
            }
            (r, output_error, false)
        };
        Ok((r, cache.equations(self.roles, &r, &self.roles.wrapped(output_error)), fresh))
    }
}

/// The Newton step for the equations `f`, at most `max_step` long.
fn newton_step<const N: usize, const M: usize>(
    cache: &NewtonCache<N, M>,
    f: &SVector<f64, N>,
    settings: &NewtonSettings,
    iterations: usize,
) -> Result<(SVector<f64, N>, f64), SolveFailure> {
    let Some(inverse) = cache.inverse.as_ref() else {
        return Err(SolveFailure::Singular { iterations });
    };
    let mut step = inverse * f;
    let size = step.amax();
    if !size.is_finite() {
        return Err(SolveFailure::Singular { iterations });
    }
    if size > settings.max_step {
        step *= settings.max_step / size;
    }
    Ok((step, size))
}

/// The simplified Newton iteration's memory of its steps.
struct Steps {
    /// The last step's size, none right after a fresh matrix.
    previous: Option<f64>,
    /// This iteration's matrix is fresh.
    fresh: bool,
    /// The last iteration's matrix was fresh.
    after_refresh: bool,
    /// The last step's size, whatever its matrix.
    last_size: f64,
}

impl Steps {
    /// Whether a step of `size` to positions of magnitude `scale` ends the
    /// iteration; drops the kept matrix of `cache` when it converges slowly.
    fn converged<const N: usize, const M: usize>(
        &mut self,
        size: f64,
        scale: f64,
        iterations: usize,
        settings: &NewtonSettings,
        cache: &mut NewtonCache<N, M>,
    ) -> bool {
        let tolerance = settings.tolerance * scale;
        // a step this small needs no estimate of what is left; nor one at the
        // rounding level of the positions, which iterating cannot shrink
        let rounding = 8.0 * f64::EPSILON * scale;
        let mut converged = size <= (tolerance * 1e-2).max(rounding);
        if let Some(before) = self.previous {
            let theta = size / before;
            if self.after_refresh {
                cache.fresh_contraction = theta;
            }
            // slow with a kept matrix: rebuild it for the next iteration,
            // unless a fresh one would not do clearly better (in the first
            // iterations of a step; a step that drags on gets one anyway)
            let lenient = (4.0 * cache.fresh_contraction).min(0.5);
            let limit = if iterations <= 5 { settings.refresh_contraction.max(lenient) } else { settings.refresh_contraction };
            if theta >= limit && !self.fresh {
                cache.inverse = None;
            }
            converged |= theta < 1.0 && size * theta / (1.0 - theta) <= tolerance.max(rounding);
            // a badly conditioned robot's floor lies higher: there a fresh
            // matrix that no longer contracts says the steps are rounding
            converged |= self.after_refresh && theta >= 0.5 && size <= ILL_CONDITIONED_FLOOR * scale;
        }
        // at the rounding floor the steps jitter instead of shrinking (the
        // residual's own rounding through the matrix, a few times that of the
        // positions): a tolerance below the floor gets the floor, not a
        // failure (with a kept matrix from the step before; with a fresh
        // one, from the last step whatever its matrix)
        let before = self.previous.unwrap_or(self.last_size);
        converged |= size >= 0.5 * before && size <= 16.0 * rounding;
        self.last_size = size;
        converged
    }

    /// On to the next iteration after a step of `size`.
    fn next(&mut self, size: f64) {
        self.previous = Some(size);
        self.after_refresh = self.fresh;
        self.fresh = false;
    }
}

/// The simplified Newton iteration on the elastic rows and outputs, the motors at `q_m`.
fn arm_positions<const N: usize, const M: usize, R: Model<N, M>>(
    problem: &StepProblem<'_, R, N, M>,
    mut q_a: SVector<f64, N>,
    q_m: &SVector<f64, M>,
    settings: &NewtonSettings,
    cache: &mut NewtonCache<N, M>,
) -> Result<ArmPositions<N>, SolveFailure> {
    if cache.c_v != problem.affine.c_v {
        cache.inverse = None;
    }
    let (mut iterations, mut refreshes) = (0, 0);
    let mut steps = Steps { previous: None, fresh: false, after_refresh: false, last_size: f64::INFINITY };
    let mut last_step = SVector::<f64, N>::zeros();
    let mut trig = Trig::of(&q_a);
    loop {
        if iterations == settings.max_iterations {
            return Err(SolveFailure::NotConverged { iterations, residual: last_step.amax() });
        }
        iterations += 1;
        if settings.refresh_contraction <= 0.0 {
            cache.inverse = None;
        }
        let (r, f, fresh) = problem.equations(&q_a, q_m, &trig, cache, iterations)?;
        if fresh {
            refreshes += 1;
            (steps.fresh, steps.previous) = (true, None);
        }
        let (step, size) = newton_step(cache, &f, settings, iterations)?;
        q_a -= step;
        last_step = step;
        if steps.converged(size, q_a.amax().max(1.0), iterations, settings, cache) && size <= settings.max_step {
            return Ok(ArmPositions { q_a, r, last_step, trig, iterations, refreshes });
        }
        trig = trig.shifted(&step, &q_a);
        steps.next(size);
    }
}

/// The actuated rows at the final arm positions, each for its motor: to
/// first order from the last evaluation (the last step is at the
/// tolerance), then, for a nonlinear gearbox, each row's own iteration.
fn motor_positions<const N: usize, const M: usize, R: Model<N, M>>(
    problem: &StepProblem<'_, R, N, M>,
    arm: &ArmPositions<N>,
    mut q_m: SVector<f64, M>,
    settings: &NewtonSettings,
    cache: &NewtonCache<N, M>,
) -> Result<SVector<f64, M>, SolveFailure> {
    let StepProblem { robot, roles, affine, z } = problem;
    let (q_a, iterations) = (arm.q_a, arm.iterations);
    let r_final = arm.r - cache.newton_matrix * arm.last_step;
    let mut r_k = SVector::<f64, M>::from_fn(|j, _| r_final[roles.motor_dof[j]]);
    // the motor rows' own iteration evaluates at the final q_a
    let trig = if R::INFO.linear_gearboxes { arm.trig } else { arm.trig.shifted(&arm.last_step, &q_a) };
    // a nonlinear gearbox's slope moves with its deflection (a soft-then-stiff
    // one by 3x): after the cached one, each step takes the slope where it is
    let mut slopes = cache.motor_slopes;
    for motor_iteration in 0..settings.max_iterations {
        let delta = r_k.component_div(&slopes);
        if !all_finite(&delta) {
            return Err(SolveFailure::NotFinite { iterations });
        }
        q_m -= delta;
        if R::INFO.linear_gearboxes {
            break;
        }
        if delta.amax() <= settings.tolerance.max(8.0 * f64::EPSILON) * q_m.amax().max(1.0) {
            break;
        }
        if motor_iteration + 1 == settings.max_iterations {
            return Err(SolveFailure::NotConverged { iterations, residual: delta.amax() });
        }
        let (x, a_a) = affine.state(&q_a, &q_m);
        let system = robot.newton_system(&x, &a_a, affine.c_v, affine.c_a, z, &trig);
        r_k = SVector::from_fn(|j, _| system.r[roles.motor_dof[j]]);
        slopes = system.motor_slopes;
    }
    Ok(q_m)
}
