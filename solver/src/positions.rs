//! The condensed Newton solve shared by the BDF step and the static initial state.
//!
//! The model class has a structure worth using: motor coordinates enter only
//! the rows of the actuated DOFs (through their gearbox springs). So the
//! `N - M` elastic rows of the arm residual and the `M` output constraints
//! `Gamma(q_a) = Z_d` form `N` equations in `q_a` alone; each `q_m` then
//! follows from its own actuated row (in closed form for a linear gearbox).
//! Velocities and accelerations are affine in the unknowns: for a step, the
//! arm's move `d` from the last sample, `v = c_v d + b_v`, `a = c_a d + b_a`
//! (the BDF formulas written in the samples' moves); for a static solve the
//! positions themselves, all slopes zero. A step's output constraint is the
//! move of the tool, `Gamma(q + d) - Gamma(q) = Z_{n+1} - Z_n`
//! ([`Model::output_increment`]), so that its rounding scales with the move:
//! the motor torque holds the fourth difference of the positions, and at
//! 0.125 ms the rounding of a tool position 2 m out (1e-16 of it) would show
//! in it as chatter.
//!
//! The iteration is a simplified Newton: the factored matrix of one evaluation
//! of [`Model::newton_system`] is kept while it contracts well, across
//! iterations and steps, and each iteration costs one
//! [`Model::newton_residual`] (and, for a step, one
//! [`Model::output_increment`]). The iteration stops once the estimated
//! remaining error `theta / (1 - theta) |dq|` is below the tolerance, `theta`
//! being the contraction of the last two steps, or once the steps stop
//! shrinking at the rounding floor: with a good predictor, two residual
//! evaluations per sample even at the floor.

use crate::linalg::Lu;
use flexdae_model::{Model, NewtonSystem, State, Trig, TrigStep, all_finite, wrap_angle};
use nalgebra::{SMatrix, SVector};

/// The arm positions as a move `d` from where the last sample left them,
/// `q_a = from + d`, with `v_a = c_v d + b_v` and `a_a = c_a d + b_a`; the
/// motors' speeds `v_m = c_v q_m + b_vm`. A step's BDF formulas are written in
/// the moves of the samples, so that rounding scales with the moves, not with
/// the positions: the torque holds their fourth difference.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Affine<const N: usize, const M: usize> {
    /// Where the move starts: `from + from_low` to twice the working precision.
    pub from: SVector<f64, N>,
    pub from_low: SVector<f64, N>,
    pub c_v: f64,
    pub c_a: f64,
    pub b_v: SVector<f64, N>,
    pub b_a: SVector<f64, N>,
    pub b_vm: SVector<f64, M>,
}

impl<const N: usize, const M: usize> Affine<N, M> {
    /// Zero velocities and accelerations, whatever the positions, and moves
    /// from zero (the move is the position).
    pub fn at_rest() -> Self {
        let zero = SVector::zeros();
        Self { from: zero, from_low: zero, c_v: 0.0, c_a: 0.0, b_v: zero, b_a: zero, b_vm: SVector::zeros() }
    }

    /// The arm positions after the move `d`.
    fn positions(&self, d: &SVector<f64, N>) -> SVector<f64, N> {
        self.from + (self.from_low + d)
    }

    fn state(&self, d: &SVector<f64, N>, q_m: &SVector<f64, M>) -> (State<N, M>, SVector<f64, N>) {
        let x = State { q_a: self.positions(d), q_m: *q_m, v_a: d * self.c_v + self.b_v, v_m: q_m * self.c_v + self.b_vm };
        (x, d * self.c_a + self.b_a)
    }
}

/// What the output constraint asks of the arm positions.
#[derive(Debug, Clone, Copy)]
pub(crate) enum OutputTarget<'a, const N: usize, const M: usize> {
    /// `Gamma(q_a) = z` (a static solve).
    At(&'a SVector<f64, M>),
    /// `Gamma(from + d) - Gamma(from) = change`, met to the rounding of the
    /// move ([`Model::output_increment`]); `trig` holds the cosines and sines
    /// at [`Affine::from`], `z` the reference there (only for the solution's
    /// [`Solved::output_error`]).
    Moved { trig: &'a Trig<N>, change: SVector<f64, M>, z: &'a SVector<f64, M> },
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
    /// The arm's move from [`Affine::from`].
    pub arm_move: SVector<f64, N>,
    /// `Gamma(q_a) - z` at the last evaluation (angles the short way).
    pub output_error: SVector<f64, M>,
    pub iterations: usize,
    /// Iterations that built a new Newton matrix.
    pub refreshes: usize,
}

/// A step's moves are converged to this fraction of themselves (`2^9` times
/// the rounding unit) where the torque is most sensitive ([`SENSITIVE_C_V`]).
/// On a C^6 turn of the paper's circle (BDF 1 to 4, 0.125 to 0.5 ms) the
/// torque's smoothness was the same at 8, 512 and 4096 times the rounding
/// unit, while the residual evaluations per step fell from 2.5-3.2 to
/// 2.0-2.1 between the first two.
const MOVE_FLOOR: f64 = 512.0 * f64::EPSILON;

/// `c_v = alpha_0 / h` of BDF 2 at 0.125 ms, the shortest sample time a
/// controller uses: above it [`MOVE_FLOOR`] applies as it is.
const SENSITIVE_C_V: f64 = 1.5 / 1.25e-4;

/// Relative step size below which a fresh Newton matrix that no longer
/// contracts is taken to be at the rounding floor of a badly conditioned robot.
const ILL_CONDITIONED_FLOOR: f64 = 1e-12;

/// Where the iteration on the arm positions stopped.
struct ArmPositions<const N: usize, const M: usize> {
    /// The move from [`Affine::from`].
    arm_move: SVector<f64, N>,
    /// The residual of the last evaluation, before the last step.
    r: SVector<f64, N>,
    /// `Gamma(q_a) - z` of the last evaluation, before the last step.
    output_error: SVector<f64, M>,
    last_step: SVector<f64, N>,
    /// `cos`, `sin` of `q_a` before the last step (the last evaluation's).
    trig: Trig<N>,
    iterations: usize,
    refreshes: usize,
}

/// Solve the elastic rows and output constraints for the arm's move, starting
/// from `arm_move`, then each actuated row for its `q_m`, starting from `q_m`.
#[allow(clippy::too_many_arguments)] // the pieces of one solve, each distinct
pub(crate) fn solve<const N: usize, const M: usize, R: Model<N, M>>(
    robot: &R,
    roles: &RowRoles<N, M>,
    affine: &Affine<N, M>,
    target: &OutputTarget<'_, N, M>,
    arm_move: SVector<f64, N>,
    q_m: SVector<f64, M>,
    settings: &NewtonSettings,
    cache: &mut NewtonCache<N, M>,
) -> Result<Solved<N, M>, SolveFailure> {
    let problem = StepProblem { robot, roles, affine, target };
    let arm = arm_positions(&problem, arm_move, &q_m, settings, cache)?;
    let q_m = motor_positions(&problem, &arm, q_m, settings, cache)?;
    let (state, a_a) = affine.state(&arm.arm_move, &q_m);
    Ok(Solved { state, a_a, arm_move: arm.arm_move, output_error: arm.output_error, iterations: arm.iterations, refreshes: arm.refreshes })
}

/// What one step solves: the robot, its rows, the affine BDF state and what
/// the outputs must do.
struct StepProblem<'a, R, const N: usize, const M: usize> {
    robot: &'a R,
    roles: &'a RowRoles<N, M>,
    affine: &'a Affine<N, M>,
    target: &'a OutputTarget<'a, N, M>,
}

/// One evaluation of the position equations.
struct Evaluation<const N: usize, const M: usize> {
    /// The arm residual.
    r: SVector<f64, N>,
    /// `Gamma(q_a) - z`, angles the short way.
    output_error: SVector<f64, M>,
    /// The equations the matrix solves: scaled elastic rows, then the outputs.
    equations: SVector<f64, N>,
    /// Whether a fresh matrix was built.
    fresh: bool,
}

impl<R: Model<N, M>, const N: usize, const M: usize> StepProblem<'_, R, N, M> {
    /// The cosines and sines after the move `arm_move`, and for a step their
    /// increments from where it started.
    fn trig(&self, arm_move: &SVector<f64, N>) -> (Trig<N>, Option<TrigStep<N>>) {
        match self.target {
            OutputTarget::At(_) => (Trig::of(&self.affine.positions(arm_move)), None),
            OutputTarget::Moved { trig, .. } => {
                let step = TrigStep::of(trig, arm_move);
                (trig.moved(&step), Some(step))
            }
        }
    }

    /// The equations at the move `arm_move` (the motors at `q_m`, `trig` the
    /// cosines and sines there and `step` their increments, as
    /// [`StepProblem::trig`] gives them); with no matrix in `cache`, a fresh
    /// one is evaluated and factorised.
    fn equations(
        &self,
        arm_move: &SVector<f64, N>,
        q_m: &SVector<f64, M>,
        (trig, step): &(Trig<N>, Option<TrigStep<N>>),
        cache: &mut NewtonCache<N, M>,
        iterations: usize,
    ) -> Result<Evaluation<N, M>, SolveFailure> {
        let (x, a_a) = self.affine.state(arm_move, q_m);
        let z = match self.target {
            OutputTarget::At(z) | OutputTarget::Moved { z, .. } => *z,
        };
        let (r, output_error, fresh) = if cache.inverse.is_none() {
            let system = self.robot.newton_system(&x, &a_a, self.affine.c_v, self.affine.c_a, z, trig);
            if !all_finite(&system.r) || !all_finite(&system.newton_matrix) {
                return Err(SolveFailure::NotFinite { iterations });
            }
            if !cache.refresh(self.roles, &system, self.affine.c_v) {
                return Err(SolveFailure::Singular { iterations });
            }
            (system.r, system.output_error, true)
        } else {
            let (r, output_error) = self.robot.newton_residual(&x, &a_a, z, trig);
            (r, output_error, false)
        };
        let output_error = self.roles.wrapped(output_error);
        let output_rows = match (self.target, step) {
            (OutputTarget::Moved { trig: from, change, .. }, Some(step)) => self.robot.output_increment(&self.affine.from, from, step) - change,
            _ => output_error,
        };
        if !all_finite(&r) || !all_finite(&output_rows) || !all_finite(&output_error) {
            return Err(SolveFailure::NotFinite { iterations });
        }
        Ok(Evaluation { r, output_error, equations: cache.equations(self.roles, &r, &output_rows), fresh })
    }

    /// The size below which a step needs no estimate of what is left: the
    /// positions' rounding for a static solve. For a step, whose BDF formulas
    /// and output constraint are written in moves, [`MOVE_FLOOR`] of the move
    /// at the torque's most sensitive setting, looser as `c_v^-3` below it
    /// (the torque's sensitivity to a position error falls as `c_v^4`, a
    /// move grows as `1 / c_v`), and never looser than the positions' rounding
    /// nor tighter than that of their two-word sum.
    fn rounding(&self, arm_move: &SVector<f64, N>, positions: f64) -> f64 {
        let positions_rounding = 8.0 * f64::EPSILON * positions;
        match self.target {
            OutputTarget::At(_) => positions_rounding,
            OutputTarget::Moved { .. } => {
                let looser = (SENSITIVE_C_V / self.affine.c_v).powi(3).max(1.0);
                (MOVE_FLOOR * looser * arm_move.amax()).min(positions_rounding).max(f64::EPSILON * positions_rounding)
            }
        }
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

/// The scales a step's size is judged by.
#[derive(Debug, Clone, Copy)]
struct Scales {
    /// `max(1, |q_a|_inf)`: what the tolerance is relative to.
    positions: f64,
    /// The rounding floor of the unknowns ([`StepProblem::rounding`]).
    rounding: f64,
}

impl Steps {
    /// Whether a step of `size` ends the iteration; drops the kept matrix of
    /// `cache` when it converges slowly.
    fn converged<const N: usize, const M: usize>(
        &mut self,
        size: f64,
        scales: Scales,
        iterations: usize,
        settings: &NewtonSettings,
        cache: &mut NewtonCache<N, M>,
    ) -> bool {
        let tolerance = settings.tolerance * scales.positions;
        // a step this small needs no estimate of what is left; nor one at the
        // rounding level of the unknowns, which iterating cannot shrink
        let rounding = scales.rounding;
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
            converged |= self.after_refresh && theta >= 0.5 && size <= ILL_CONDITIONED_FLOOR * scales.positions;
        }
        // at the rounding floor the steps jitter instead of shrinking: the
        // residual's own rounding through the matrix, which for a step's moves
        // (the arm residual's terms) lies below the positions' own. Steps that
        // stop shrinking below sixteen times the positions' floor end the
        // iteration at that floor, not in a failure (with a kept matrix from
        // the step before; with a fresh one, from the last step whatever its
        // matrix)
        let before = self.previous.unwrap_or(self.last_size);
        converged |= size >= 0.5 * before && size <= 128.0 * f64::EPSILON * scales.positions;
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
    mut arm_move: SVector<f64, N>,
    q_m: &SVector<f64, M>,
    settings: &NewtonSettings,
    cache: &mut NewtonCache<N, M>,
) -> Result<ArmPositions<N, M>, SolveFailure> {
    if cache.c_v != problem.affine.c_v {
        cache.inverse = None;
    }
    let (mut iterations, mut refreshes) = (0, 0);
    let mut steps = Steps { previous: None, fresh: false, after_refresh: false, last_size: f64::INFINITY };
    let mut last_step = SVector::<f64, N>::zeros();
    loop {
        if iterations == settings.max_iterations {
            return Err(SolveFailure::NotConverged { iterations, residual: last_step.amax() });
        }
        iterations += 1;
        if settings.refresh_contraction <= 0.0 {
            cache.inverse = None;
        }
        let point = problem.trig(&arm_move);
        let evaluation = problem.equations(&arm_move, q_m, &point, cache, iterations)?;
        if evaluation.fresh {
            refreshes += 1;
            // a fresh matrix's step is not compared with a kept one's; in full
            // Newton (a fresh matrix every iteration) with the last fresh one's,
            // so that its contraction can end the iteration at a badly
            // conditioned robot's floor
            let full_newton = settings.refresh_contraction <= 0.0;
            (steps.fresh, steps.previous) = (true, steps.previous.filter(|_| full_newton));
        }
        let (step, size) = newton_step(cache, &evaluation.equations, settings, iterations)?;
        arm_move -= step;
        last_step = step;
        let positions = problem.affine.positions(&arm_move).amax().max(1.0);
        let scales = Scales { positions, rounding: problem.rounding(&arm_move, positions) };
        if steps.converged(size, scales, iterations, settings, cache) && size <= settings.max_step {
            let Evaluation { r, output_error, .. } = evaluation;
            return Ok(ArmPositions { arm_move, r, output_error, last_step, trig: point.0, iterations, refreshes });
        }
        steps.next(size);
    }
}

/// The actuated rows at the final arm positions, each for its motor: to
/// first order from the last evaluation (the last step is at the
/// tolerance), then, for a nonlinear gearbox, each row's own iteration.
fn motor_positions<const N: usize, const M: usize, R: Model<N, M>>(
    problem: &StepProblem<'_, R, N, M>,
    arm: &ArmPositions<N, M>,
    mut q_m: SVector<f64, M>,
    settings: &NewtonSettings,
    cache: &NewtonCache<N, M>,
) -> Result<SVector<f64, M>, SolveFailure> {
    let StepProblem { robot, roles, affine, .. } = problem;
    let iterations = arm.iterations;
    let r_final = arm.r - cache.newton_matrix * arm.last_step;
    let mut r_k = SVector::<f64, M>::from_fn(|j, _| r_final[roles.motor_dof[j]]);
    // the motor rows' own iteration evaluates at the final q_a
    let trig = if R::INFO.linear_gearboxes { arm.trig } else { problem.trig(&arm.arm_move).0 };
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
        let (x, a_a) = affine.state(&arm.arm_move, &q_m);
        let system = robot.newton_system(&x, &a_a, affine.c_v, affine.c_a, &SVector::zeros(), &trig);
        r_k = SVector::from_fn(|j, _| system.r[roles.motor_dof[j]]);
        slopes = system.motor_slopes;
    }
    Ok(q_m)
}
