//! The real-time feedforward: one BDF step per control sample.

use crate::bdf::{self, MAX_ORDER};
use crate::positions::{self, Affine, NewtonCache, NewtonSettings, OutputTarget, RowRoles, SolveFailure};
use flexdae_model::{Model, State, Trig, all_finite, two_sum_vector};
use nalgebra::SVector;
use std::fmt;

/// How the first steps of an order-`k` BDF get their history.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Startup {
    /// The robot was at rest in the initial state before `t_0`: the history is
    /// that state, exactly, and order `k` applies from the first step.
    AtRest,
    /// Order 1 on the first step, 2 on the second, ... up to `k` (the usual
    /// start-up when nothing is known of the past).
    RampUp,
}

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Newton settings of each step.
    pub newton: NewtonSettings,
    /// How the history is started.
    pub startup: Startup,
}

impl Default for Options {
    fn default() -> Self {
        Self { newton: NewtonSettings { tolerance: 0.0, max_iterations: 12, max_step: 0.5, refresh_contraction: 0.1 }, startup: Startup::AtRest }
    }
}

/// Why a step or the construction failed. The solver state is unchanged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepError {
    /// Newton did not converge at time `t`.
    NotConverged {
        /// Time of the sample being solved.
        t: f64,
        /// Iterations spent.
        iterations: usize,
        /// Size of the last Newton step (position units).
        residual: f64,
    },
    /// The Newton matrix is singular at time `t` (a singular configuration,
    /// or a reference out of reach).
    Singular {
        /// Time of the sample being solved.
        t: f64,
    },
    /// The model or the reference gave NaN or infinity at time `t`.
    NotFinite {
        /// Time of the sample being solved.
        t: f64,
        /// What was not finite.
        what: &'static str,
    },
}

impl StepError {
    /// Time of the failing sample.
    pub fn time(&self) -> f64 {
        match *self {
            Self::NotConverged { t, .. } | Self::Singular { t } | Self::NotFinite { t, .. } => t,
        }
    }

    fn from_failure(t: f64, failure: SolveFailure) -> Self {
        match failure {
            SolveFailure::NotConverged { iterations, residual } => Self::NotConverged { t, iterations, residual },
            SolveFailure::Singular { .. } => Self::Singular { t },
            SolveFailure::NotFinite { .. } => Self::NotFinite { t, what: "model evaluation" },
        }
    }
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotConverged { t, iterations, residual } => {
                write!(f, "t = {t:.6} s: Newton did not converge in {iterations} iterations (residual {residual:.3e})")
            }
            Self::Singular { t } => write!(f, "t = {t:.6} s: singular Newton matrix (reference out of reach?)"),
            Self::NotFinite { t, what } => write!(f, "t = {t:.6} s: {what} is not finite"),
        }
    }
}

impl std::error::Error for StepError {}

/// What one step gives the controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample<const N: usize, const M: usize> {
    /// Time of the sample.
    pub t: f64,
    /// Feedforward motor torque `u_ffw = M_m v_m' - tau_m`.
    pub u: SVector<f64, M>,
    /// All states: `q_m`, `v_m` are the position and speed references of the
    /// motor controller; `q_a`, `v_a` the arm states.
    pub state: State<N, M>,
    /// Arm accelerations.
    pub a_a: SVector<f64, N>,
    /// Newton iterations the step took.
    pub iterations: usize,
    /// How many of them built a new Newton matrix (the expensive ones).
    pub refreshes: usize,
}

/// Solved samples kept: the BDF of order `MAX_ORDER` reads that many, the
/// predictor of degree `MAX_ORDER` one more.
const HISTORY: usize = MAX_ORDER + 1;

/// One solved sample as the next steps read it.
#[derive(Debug, Clone, Copy)]
struct Solved<const N: usize, const M: usize> {
    state: State<N, M>,
    /// What `state.q_a` leaves out: the arm positions are `q_a + q_a_low`, to
    /// twice the working precision, so that the moves add up exactly.
    q_a_low: SVector<f64, N>,
    /// The arm's move from the sample before.
    arm_move: SVector<f64, N>,
}

/// The last `HISTORY` solved samples in a ring.
#[derive(Debug, Clone, Copy)]
struct History<const N: usize, const M: usize> {
    samples: [Solved<N, M>; HISTORY],
    /// Where the newest sample is.
    newest: usize,
    /// How many entries are real (the rest repeat the oldest).
    len: usize,
}

impl<const N: usize, const M: usize> History<N, M> {
    fn push(&mut self, sample: Solved<N, M>) {
        self.newest = (self.newest + HISTORY - 1) % HISTORY;
        self.samples[self.newest] = sample;
        self.len = (self.len + 1).min(HISTORY);
    }

    /// The sample `j` back (0: the newest).
    fn back(&self, j: usize) -> &Solved<N, M> {
        &self.samples[(self.newest + j) % HISTORY]
    }

    /// The degree-`degree` polynomial through the newest positions, at the
    /// next sample: the arm's move there and the motor positions. With `w` the
    /// extrapolation weights, the move is `sum_j w_j q_{n-j} - q_n =
    /// sum_i (w_0 + .. + w_i - 1) (q_{n-i} - q_{n-i-1})`.
    fn extrapolate(&self, degree: usize) -> (SVector<f64, N>, SVector<f64, M>) {
        let w = bdf::extrapolation(degree);
        let (mut arm_move, mut q_m) = (SVector::<f64, N>::zeros(), SVector::<f64, M>::zeros());
        let mut partial = 0.0;
        for (j, weight) in w.iter().enumerate().take(degree + 1) {
            partial += *weight;
            arm_move += self.back(j).arm_move * (partial - 1.0);
            q_m += self.back(j).state.q_m * *weight;
        }
        (arm_move, q_m)
    }
}

/// The predictor's degree, chosen by what predicted best: each step also
/// tries a neighbouring degree (one lower and one higher in turn) and moves
/// to it when it would have come closer to the solved positions. A smooth
/// motion and a tight tolerance favour high degrees (the paper's circle:
/// median error 1e-10 rad at degree 4, 1e-13 at degree 6); fast elastic
/// modes or loose convergence, whose errors high degrees amplify, low ones.
#[derive(Debug, Clone, Copy)]
struct PredictorDegree {
    degree: usize,
    probe_higher: bool,
}

impl PredictorDegree {
    /// The degree to use and the one to try, for a history of `len` states.
    fn pair(&self, len: usize) -> (usize, usize) {
        let top = len.saturating_sub(1).min(MAX_ORDER);
        let used = self.degree.min(top);
        let tried = if self.probe_higher { (used + 1).min(top) } else { used.saturating_sub(1).max(1).min(top) };
        (used, tried)
    }
}

/// The DAE feedforward of Section VII, with a BDF of order 1 to 6.
///
/// Construct once, then call [`Feedforward::step`] once per sample with the
/// next reference `Z_d(t_{n+1})`. Steps do not allocate or panic; a failed step
/// returns an error and leaves the solver as it was.
#[derive(Debug, Clone)]
pub struct Feedforward<R, const N: usize, const M: usize> {
    robot: R,
    roles: RowRoles<N, M>,
    h: f64,
    order: usize,
    options: Options,
    history: History<N, M>,
    predictor: PredictorDegree,
    cache: NewtonCache<N, M>,
    t: f64,
    /// The reference the last sample met, where the next one's move starts.
    reference: SVector<f64, M>,
    /// `Gamma(q_a) - Z` of the initial state (the reference's frame may be
    /// any, [`Feedforward::with_start_reference`]).
    start_offset: SVector<f64, M>,
    /// The tool's miss of the reference at the last sample, less the start's.
    miss: SVector<f64, M>,
}

/// The share of the tool's miss of the reference that a step makes up. A
/// step meets the reference's move to the rounding of the move, but the miss
/// itself is known only to the rounding of a tool position 2 m out: made up
/// whole each step, it would bring that rounding back into the torque; left
/// alone, it would drift by what the kept Newton matrix leaves of each step
/// (some 1e-17). A 4096th keeps it bounded and the rounding it adds to a
/// move far below the move's own: on the paper's circle at 0.125 ms given
/// as moves, a 64th left the torque's second differences at 8.4e-4 of its
/// peak at BDF 4 and 1.1e-2 at BDF 6, a 4096th 3.4e-5 and 3.7e-4.
pub const MISS_FEEDBACK: f64 = 1.0 / 4096.0;

/// Why a solver could not be constructed.
#[derive(Debug, Clone, PartialEq)]
pub enum SetupError {
    /// The sample time is not a positive finite number.
    SampleTime(f64),
    /// The BDF order is outside `1..=6`.
    Order(usize),
    /// The robot's DOF and motor names do not describe `N` DOFs and `M` motors.
    Structure,
    /// The initial state contains NaN or infinity.
    InitialState,
}

impl fmt::Display for SetupError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::SampleTime(h) => write!(f, "sample time must be positive and finite (got {h})"),
            Self::Order(k) => write!(f, "BDF order must be 1 to {MAX_ORDER} (got {k})"),
            Self::Structure => write!(f, "the robot's DOF and motor names do not fit its dimensions"),
            Self::InitialState => write!(f, "the initial state is not finite"),
        }
    }
}

impl std::error::Error for SetupError {}

impl<R: Model<N, M>, const N: usize, const M: usize> Feedforward<R, N, M> {
    /// A solver at time `t0` in state `x0`, which must be consistent (see
    /// [`crate::initial_state_at_rest`]). With [`Startup::AtRest`] the robot is
    /// taken to have rested in `x0` before `t0`.
    pub fn new(robot: R, h: f64, order: usize, x0: State<N, M>, t0: f64, options: Options) -> Result<Self, SetupError> {
        if h.is_nan() || h <= 0.0 || h.is_infinite() {
            return Err(SetupError::SampleTime(h));
        }
        if !(1..=MAX_ORDER).contains(&order) {
            return Err(SetupError::Order(order));
        }
        if !x0.is_finite() || !t0.is_finite() {
            return Err(SetupError::InitialState);
        }
        let roles = RowRoles::of::<R>().ok_or(SetupError::Structure)?;
        let len = match options.startup {
            Startup::AtRest => HISTORY,
            Startup::RampUp => 1,
        };
        let sample = Solved { state: x0, q_a_low: SVector::zeros(), arm_move: SVector::zeros() };
        let history = History { samples: [sample; HISTORY], newest: 0, len };
        let predictor = PredictorDegree { degree: 4, probe_higher: true };
        let reference = robot.output(&x0.q_a);
        let cache = NewtonCache::empty();
        let zero = SVector::zeros();
        Ok(Self { robot, roles, h, order, options, history, predictor, cache, t: t0, reference, start_offset: zero, miss: zero })
    }

    /// The reference the initial state meets, `Z_d(t_0)`, from which the
    /// first step's reference moves (`Gamma(x0.q_a)` unless set). Setting it
    /// takes the initial state's own rounding off the first move.
    pub fn with_start_reference(mut self, z0: &SVector<f64, M>) -> Self {
        self.reference = *z0;
        self.start_offset = self.roles.wrapped(self.robot.output(&self.history.back(0).state.q_a) - z0);
        self
    }

    /// The robot model.
    pub fn robot(&self) -> &R {
        &self.robot
    }

    /// Time of the last solved sample.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The last solved state.
    pub fn state(&self) -> &State<N, M> {
        &self.history.back(0).state
    }

    /// Sample time.
    pub fn sample_time(&self) -> f64 {
        self.h
    }

    /// Solve the sample `t + h` for the reference `z_next = Z_d(t + h)`.
    pub fn step(&mut self, z_next: &SVector<f64, M>) -> Result<Sample<N, M>, StepError> {
        if !all_finite(z_next) {
            return Err(StepError::NotFinite { t: self.t + self.h, what: "reference" });
        }
        self.advance(&self.roles.wrapped(z_next - self.reference), z_next)
    }

    /// Solve the sample `t + h` for a reference that moves by `dz` from the
    /// last: for a path whose moves are known to better than the rounding of
    /// its positions (the torque holds their fourth difference, so at small
    /// sample times the rounding of a tool position 2 m out shows in it).
    pub fn step_by(&mut self, dz: &SVector<f64, M>) -> Result<Sample<N, M>, StepError> {
        if !all_finite(dz) {
            return Err(StepError::NotFinite { t: self.t + self.h, what: "reference" });
        }
        self.advance(dz, &(self.reference + dz))
    }

    /// Solve the sample `t + h` for the reference `z`, a move `dz` from the last.
    fn advance(&mut self, dz: &SVector<f64, M>, z: &SVector<f64, M>) -> Result<Sample<N, M>, StepError> {
        let t = self.t + self.h;
        let (affine, hv_m) = self.bdf_terms();
        let from = self.history.back(0);
        let trig = Trig::of(&from.state.q_a);
        let target = OutputTarget::Moved { trig: &trig, change: dz - self.miss * MISS_FEEDBACK, z };

        // predictor: the polynomial through the last positions
        let (degree, tried) = self.predictor.pair(self.history.len);
        let (arm_move, q_m) = self.history.extrapolate(degree);
        let alternative = (tried != degree).then(|| self.history.extrapolate(tried).0);

        // a failed step may leave a refreshed Newton matrix behind: it is only an
        // aid to the next iteration, not part of the solution
        let solved = positions::solve(&self.robot, &self.roles, &affine, &target, arm_move, q_m, &self.options.newton, &mut self.cache)
            .map_err(|f| StepError::from_failure(t, f))?;
        let x = solved.state;
        let a_m = x.v_m * affine.c_v + hv_m / self.h;
        let u = self.robot.motor_torque(&x, &a_m);
        if !all_finite(&u) || !x.is_finite() {
            return Err(StepError::NotFinite { t, what: "solution" });
        }
        if let Some(alternative) = alternative
            && (solved.arm_move - alternative).amax() < (solved.arm_move - arm_move).amax()
        {
            self.predictor.degree = tried;
        }
        self.predictor.probe_higher = !self.predictor.probe_higher;
        let (_, q_a_low) = two_sum_vector(&from.state.q_a, &(from.q_a_low + solved.arm_move));
        self.history.push(Solved { state: x, q_a_low, arm_move: solved.arm_move });
        self.reference = *z;
        self.miss = solved.output_error - self.start_offset;
        self.t = t;
        Ok(Sample { t, u, state: x, a_a: solved.a_a, iterations: solved.iterations, refreshes: solved.refreshes })
    }

    /// The BDF formulas of the next sample in the arm's move from the last
    /// (`h v = sum_j alpha_j q_{n+1-j} = sum_i (alpha_0 + .. + alpha_i) times the
    /// move i samples back`), and `h` times the motors' acceleration less its
    /// term in their speed.
    fn bdf_terms(&self) -> (Affine<N, M>, SVector<f64, M>) {
        let order = self.order.min(self.history.len);
        let alpha = bdf::coefficients(order);
        let past = &self.history;
        let (mut h_v, mut h_a) = (SVector::<f64, N>::zeros(), SVector::<f64, N>::zeros());
        let (mut hq_m, mut hv_m) = (SVector::<f64, M>::zeros(), SVector::<f64, M>::zeros());
        let mut partial = alpha[0];
        for j in 0..order {
            let (sample, a) = (past.back(j), alpha[j + 1]);
            if j + 1 < order {
                partial += a;
                h_v += sample.arm_move * partial;
            }
            h_a += sample.state.v_a * a;
            hq_m += sample.state.q_m * a;
            hv_m += sample.state.v_m * a;
        }
        let newest = past.back(0);
        let (h, c_v) = (self.h, alpha[0] / self.h);
        let b_v = h_v / h;
        let affine = Affine { from: newest.state.q_a, from_low: newest.q_a_low, c_v, c_a: c_v * c_v, b_v, b_a: b_v * c_v + h_a / h, b_vm: hq_m / h };
        (affine, hv_m)
    }
}

/// Why a moving start failed.
#[derive(Debug, Clone, PartialEq)]
pub enum MovingStartError {
    /// The run-in time is not a positive multiple of the sample time, or the
    /// reference is not finite.
    RunIn(String),
    /// No rest state at the run-in's start point.
    Rest(crate::InitialError),
    /// The solver could not be set up.
    Setup(SetupError),
    /// A run-in step failed.
    Step(StepError),
}

impl fmt::Display for MovingStartError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::RunIn(why) => write!(f, "moving start: {why}"),
            Self::Rest(e) => write!(f, "moving start: the run-in's start point: {e}"),
            Self::Setup(e) => write!(f, "moving start: {e}"),
            Self::Step(e) => write!(f, "moving start: run-in {e}"),
        }
    }
}

impl std::error::Error for MovingStartError {}

/// Run-in reference: the degree-9 polynomial from rest at `start` (derivatives
/// 1 to 4 zero) to `z[k]`, the `k`-th derivative at the end, over `duration`.
fn run_in_polynomial<const M: usize>(start: &SVector<f64, M>, z: &[SVector<f64, M>; 5], duration: f64) -> impl Fn(f64) -> SVector<f64, M> {
    // p(tau) = sum_i c_i tau^i on [0, 1]; 10 conditions, one matrix for all outputs
    let derivative_row = |tau: f64, k: usize| -> [f64; 10] {
        std::array::from_fn(|i| {
            if i < k {
                0.0
            } else {
                let falling: f64 = (0..k).map(|j| (i - j) as f64).product();
                falling * tau.powi((i - k) as i32)
            }
        })
    };
    let rows: Vec<[f64; 10]> = (0..5).map(|k| derivative_row(0.0, k)).chain((0..5).map(|k| derivative_row(1.0, k))).collect();
    let a = nalgebra::DMatrix::from_fn(10, 10, |r, c| rows[r][c]);
    let lu = a.lu();
    let coefficients: Vec<nalgebra::DVector<f64>> = (0..M)
        .map(|i| {
            let b = nalgebra::DVector::from_fn(10, |r, _| match r {
                0 => start[i],
                1..=4 => 0.0,
                _ => z[r - 5][i] * duration.powi((r - 5) as i32),
            });
            lu.solve(&b).unwrap_or_else(|| nalgebra::DVector::zeros(10))
        })
        .collect();
    move |tau: f64| SVector::from_fn(|i, _| (0..10).rev().fold(0.0, |acc, c| acc * tau + coefficients[i][c]))
}

impl<R: Model<N, M>, const N: usize, const M: usize> Feedforward<R, N, M> {
    /// A solver at `t0` on a reference that is already moving there, `z0 =
    /// [Z, Z', Z'', Z''', Z'''']` at `t0`. With `N > M` the state of the
    /// internal (zero) dynamics at `t0` is not fixed by the reference; here it is
    /// the one a smooth approach leaves: the robot starts at rest `run_in`
    /// seconds earlier (on the branch of `guess`) and follows a degree-9
    /// polynomial that meets `Z` to its fourth derivative at `t0`. The BDF
    /// history at `t0` is then the run-in's own. `run_in` must be a multiple of `h`.
    #[allow(clippy::too_many_arguments)] // the set-up of one solver, each distinct
    pub fn new_moving(
        robot: R,
        h: f64,
        order: usize,
        z0: &[SVector<f64, M>; 5],
        t0: f64,
        run_in: f64,
        guess: &SVector<f64, N>,
        options: Options,
    ) -> Result<Self, MovingStartError> {
        let steps = (run_in / h).round();
        if !(run_in.is_finite() && h > 0.0 && steps >= 1.0 && (steps * h - run_in).abs() <= 1e-9 * run_in) {
            return Err(MovingStartError::RunIn(format!("run-in {run_in} s is not a positive multiple of h = {h} s")));
        }
        if !z0.iter().all(|z| z.iter().all(|v| v.is_finite())) || !t0.is_finite() {
            return Err(MovingStartError::RunIn("the reference at t0 is not finite".into()));
        }
        // start half a run-in's travel back along the reference's velocity
        let start = z0[0] - z0[1] * (run_in / 2.0);
        let reference = run_in_polynomial(&start, z0, run_in);
        let x0 = crate::initial_state_at_rest(&robot, &start, guess).map_err(MovingStartError::Rest)?;
        let mut ffw = Self::new(robot, h, order, x0, t0 - run_in, Options { startup: Startup::AtRest, ..options })
            .map_err(MovingStartError::Setup)?
            .with_start_reference(&start);
        let steps = steps as usize;
        for k in 1..=steps {
            let z = if k == steps { z0[0] } else { reference(k as f64 / steps as f64) };
            ffw.step(&z).map_err(MovingStartError::Step)?;
        }
        ffw.t = t0;
        Ok(ffw)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_predictor_degree_stays_within_the_history_and_one_to_six() {
        let at = |degree, probe_higher| PredictorDegree { degree, probe_higher };
        // a history of one state: the constant extrapolation only
        assert_eq!(at(4, true).pair(1), (0, 0));
        assert_eq!(at(4, false).pair(1), (0, 0));
        // short histories cap the degree; the tried one is a neighbour
        assert_eq!(at(4, true).pair(3), (2, 2));
        assert_eq!(at(4, false).pair(3), (2, 1));
        assert_eq!(at(4, true).pair(HISTORY), (4, 5));
        assert_eq!(at(4, false).pair(HISTORY), (4, 3));
        // the ends: never above MAX_ORDER, never below 1 once there is a line
        assert_eq!(at(MAX_ORDER, true).pair(HISTORY), (MAX_ORDER, MAX_ORDER));
        assert_eq!(at(1, false).pair(HISTORY), (1, 1));
    }
}
