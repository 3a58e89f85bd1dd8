//! The preview feedforward: stable inversion in a controller, with the
//! reference known `P` samples ahead (Zou & Devasia's preview-based stable
//! inversion, on the BDF equations).
//!
//! Each sample is one causal BDF step, except that the part of the internal
//! dynamics that grows is not integrated forward but set from the future:
//! the relation its coordinates obey on the last `2k` samples
//! ([`crate::lookahead`]) is swept back each step from the newest reference
//! sample through the arm's linearisation at every sample ahead (an error of
//! order `|Lambda|^-P` from the reference held beyond them). The step keeps
//! the outputs exact, imposes the relation, and of the elastic rows keeps
//! the `f - n_u` combinations that do not fight it. A minimum-phase robot
//! has no unstable part: its preview step is the causal one.

use crate::boundary::{BoundaryError, RestBoundary};
use crate::lookahead::{Lookahead, RestModel, balanced_positions, elastic_and_output_rows, orthogonal_complement};
use crate::{constant_motor_slopes, motor_positions, weights};
use flexdae_model::{Model, State, Trig, TrigStep, two_sum_vector};
use flexdae_solver::linalg::Lu;
use flexdae_solver::{RowRoles, StepError};
use nalgebra::{SMatrix, SVector};
use std::fmt;

/// Why a preview solver could not be built.
#[derive(Debug, Clone, PartialEq)]
pub enum PreviewError {
    /// Sample time, order or preview length out of range, or a non-finite start.
    Input(String),
    /// The robot's names do not describe `N` DOFs and `M` motors.
    Structure,
    /// The linearised internal dynamics at the start.
    Boundary(BoundaryError),
}

impl fmt::Display for PreviewError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Input(why) => write!(f, "preview: {why}"),
            Self::Structure => write!(f, "preview: the robot's DOF and motor names do not fit its dimensions"),
            Self::Boundary(e) => write!(f, "preview: {e}"),
        }
    }
}

impl std::error::Error for PreviewError {}

/// What one preview step gives the controller: sample `n`, `P` samples
/// behind the newest reference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreviewSample<const N: usize, const M: usize> {
    /// Time of the sample.
    pub t: f64,
    /// Feedforward motor torque.
    pub u: SVector<f64, M>,
    /// All states (`q_m`, `v_m`: the motor controller's references).
    pub state: State<N, M>,
    /// Newton iterations of the step.
    pub iterations: usize,
    /// The tool's static deflection (per output, m or rad) under the elastic
    /// forces the step leaves unbalanced: it imposes the unstable
    /// coordinates' relation from the linearised look-ahead instead of as
    /// many elastic rows. A check of the preview against the robot's own
    /// dynamics: the closed-loop path error was 0.70 to 0.88 times its
    /// largest on spatial3r's 20 mm move (previews of 5 to 107 samples,
    /// errors of 1.03 to 0.00039 mm). `None` where the arm's stiffness at rest
    /// is singular.
    pub unbalanced_deflection: Option<SVector<f64, M>>,
}

/// Drop the oldest entry of a window and append `value`.
fn push<T: Copy>(window: &mut [T], value: T) {
    window.rotate_left(1);
    if let Some(last) = window.last_mut() {
        *last = value;
    }
}

/// What one step imposes besides its outputs: of the elastic rows the
/// combinations that do not fight the unstable coordinates (the first `f -
/// n_u` rows of `kept`, on the scaled rows), and the unstable coordinates'
/// relation at the sample (`current` on its positions less the origin, the
/// first `n_u` rows, equal to `target`).
#[derive(Debug, Clone, Copy)]
struct StepCoupling<const N: usize> {
    kept: SMatrix<f64, N, N>,
    current: SMatrix<f64, N, N>,
    target: SVector<f64, N>,
    /// The step's first Newton matrix, from the sample's look-ahead model
    /// (its balanced positions are near the step's): `None` if singular.
    first: Option<Lu<N>>,
}

/// The preview feedforward of a robot that starts at rest. Construct once,
/// then call [`Preview::step`] once per sample with the reference `P`
/// samples ahead. Steps do not allocate or panic; a failed step returns an
/// error and leaves the solver as it was.
#[derive(Debug, Clone)]
pub struct Preview<R, const N: usize, const M: usize> {
    robot: R,
    roles: RowRoles<N, M>,
    h: f64,
    alpha: Vec<f64>,
    beta: Vec<f64>,
    /// `alpha` and `beta` on the moves ([`crate::move_weights`]).
    move_alpha: Vec<f64>,
    move_beta: Vec<f64>,
    preview: usize,
    q_rest: SVector<f64, N>,
    z_rest: SVector<f64, M>,
    /// Row scales of the elastic equations (their rest iteration matrix).
    scales: SVector<f64, N>,
    /// The actuated rows' slopes when the gearboxes are linear.
    motor_slopes: Option<SVector<f64, M>>,
    /// The tool's static deflection per scaled elastic residual (the first
    /// `N - M` columns): [`PreviewSample::unbalanced_deflection`]; `None`
    /// where the arm's stiffness at rest is singular.
    unbalance_gain: Option<SMatrix<f64, M, N>>,
    /// [`PreviewSample::unbalanced_deflection`] of the last solved sample.
    last_deflection: Option<SVector<f64, M>>,
    /// Unstable roots at the start (`n_u`).
    unstable: usize,
    /// The models of reference samples `n + 1 .. n + P` and the unstable
    /// coordinates' relation over them ([`crate::lookahead`]); `None` without
    /// unstable roots.
    lookahead: Option<Lookahead<N>>,
    /// The factored matrix of the newest sample's rest solve.
    rest_matrix: Option<Lu<N>>,
    /// The newest `2k` models' rest positions (less the origin), oldest first.
    rest_path: Vec<SVector<f64, N>>,
    /// Positions less rest of samples `n - 2k .. n`, oldest first, and what
    /// the newest leaves out (to twice the working precision).
    deviation: Vec<SVector<f64, N>>,
    deviation_low: SVector<f64, N>,
    /// The arm's moves from sample to sample, of samples `n - 2k .. n`: the
    /// BDF formulas and the output constraint are written in them, so that
    /// their rounding is that of the moves (the torque holds the positions'
    /// fourth difference).
    moves: Vec<SVector<f64, N>>,
    /// `Gamma(q_a) - Z` at the start, and the tool's miss of the reference
    /// at the last sample less that, fed back as in the causal step.
    start_offset: SVector<f64, M>,
    miss: SVector<f64, M>,
    /// Motor positions and speeds of samples `n - k .. n`, oldest first.
    q_m: Vec<SVector<f64, M>>,
    v_m: Vec<SVector<f64, M>>,
    /// Reference deviations `dz` of samples `n .. n + P`, oldest first.
    dz: Vec<SVector<f64, M>>,
    /// The reference's moves into samples `n .. n + P`, oldest first: the
    /// tool's moves the steps meet, as given ([`Preview::step_by`]).
    reference_moves: Vec<SVector<f64, M>>,
    t: f64,
}

impl<R: Model<N, M>, const N: usize, const M: usize> Preview<R, N, M> {
    /// A preview solver at time `t0`, the robot at rest in `x0` with its output
    /// at `z0`, BDF order `order`; `preview` samples of look-ahead, or `None`
    /// for enough that the slowest unstable mode decays by [`PREVIEW_DECAY`]
    /// over them (`Some(0)`: no look-ahead, the causal step).
    /// `z0` names the frame of the references [`Preview::step`] takes: only
    /// their moves enter, so an origin near the path keeps their rounding
    /// the path's.
    pub fn new(robot: R, h: f64, order: usize, x0: State<N, M>, z0: SVector<f64, M>, t0: f64, preview: Option<usize>) -> Result<Self, PreviewError> {
        if !(h.is_finite() && h > 0.0 && (1..=flexdae_solver::bdf::MAX_ORDER).contains(&order)) {
            return Err(PreviewError::Input(format!("need h > 0 and order 1 to {}", flexdae_solver::bdf::MAX_ORDER)));
        }
        if !(x0.q_a.iter().chain(x0.q_m.iter()).chain(z0.iter()).all(|v| v.is_finite()) && t0.is_finite()) {
            return Err(PreviewError::Input("the start state is not finite".into()));
        }
        let roles = RowRoles::of::<R>().ok_or(PreviewError::Structure)?;
        let (alpha, beta) = weights(order);
        let rest = RestBoundary::at_rest(&robot, &roles, &x0, h, &alpha, &beta).map_err(PreviewError::Boundary)?;
        let preview = match preview {
            Some(p) => p,
            None => rest.unstable_rates.first().map_or(0, |rate| (PREVIEW_DECAY.ln() / (rate * h)).ceil() as usize),
        };
        let depth = beta.len() - 1;
        let lead = rest_lead(&robot, &x0, &z0, alpha[0] / h, beta[0] / (h * h));
        let scales = SVector::from_fn(|r, _| if r < N - M { lead.row(roles.elastic()[r]).amax().max(f64::MIN_POSITIVE) } else { 1.0 });
        let unstable = if preview == 0 { 0 } else { rest.unstable() };
        let still = SVector::zeros();
        let start_model = RestModel::at(&robot, &roles, &x0.q_a, (&x0.q_a, &still), (&still, &still), (h, alpha[0], beta[0]))
            .ok_or(PreviewError::Boundary(BoundaryError::Decoupling))?;
        let rates: (Vec<f64>, Vec<f64>) = (alpha.iter().map(|a| a / h).collect(), beta.iter().map(|b| b / (h * h)).collect());
        let lookahead = (unstable > 0).then(|| Lookahead::new(start_model.0, &pinned_rows(&rest, unstable, depth), (unstable, depth), preview, rates));
        let motor_slopes = constant_motor_slopes(&robot, &x0, alpha[0] / h);
        let unbalance_gain = unbalance_gain(&robot, &roles, &x0, &z0, &scales);
        let start_offset = roles.wrapped(robot.output(&x0.q_a) - z0);
        Ok(Self {
            robot,
            roles,
            h,
            move_alpha: crate::move_weights(&alpha),
            move_beta: crate::move_weights(&beta),
            alpha,
            beta,
            preview,
            q_rest: x0.q_a,
            z_rest: z0,
            scales,
            motor_slopes,
            last_deflection: unbalance_gain.map(|_| SVector::zeros()),
            unbalance_gain,
            unstable,
            lookahead,
            rest_matrix: Some(start_model.1),
            rest_path: vec![SVector::zeros(); depth],
            deviation: vec![SVector::zeros(); depth + 1],
            deviation_low: SVector::zeros(),
            moves: vec![SVector::zeros(); depth + 1],
            start_offset,
            miss: SVector::zeros(),
            q_m: vec![x0.q_m; order + 1],
            v_m: vec![SVector::zeros(); order + 1],
            dz: vec![SVector::zeros(); preview + 1],
            reference_moves: vec![SVector::zeros(); preview + 1],
            t: t0,
        })
    }

    /// Samples of look-ahead `P`.
    pub fn preview(&self) -> usize {
        self.preview
    }

    /// Time of the last solved sample.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The last solved sample's [`PreviewSample::unbalanced_deflection`]
    /// (zero at the start, at rest).
    pub fn unbalanced_deflection(&self) -> Option<SVector<f64, M>> {
        self.last_deflection
    }

    /// Take the reference `P` samples after the next one, `z_ahead =
    /// Z(t + (P + 1) h)`, and solve the next sample `t + h`.
    pub fn step(&mut self, z_ahead: &SVector<f64, M>) -> Result<PreviewSample<N, M>, StepError> {
        if !z_ahead.iter().all(|v| v.is_finite()) {
            return Err(StepError::NotFinite { t: self.t + self.h, what: "reference" });
        }
        let dz_ahead = self.roles.wrapped(z_ahead - self.z_rest);
        let newest = self.dz[self.dz.len() - 1];
        self.advance(&dz_ahead, &self.roles.wrapped(dz_ahead - newest))
    }

    /// [`Preview::step`] for a reference that moves by `move_ahead` into the
    /// sample `P` after the next one: for a path whose moves are known to
    /// better than the rounding of its positions (the torque holds their
    /// fourth difference, as in [`flexdae_solver::Feedforward::step_by`]).
    pub fn step_by(&mut self, move_ahead: &SVector<f64, M>) -> Result<PreviewSample<N, M>, StepError> {
        if !move_ahead.iter().all(|v| v.is_finite()) {
            return Err(StepError::NotFinite { t: self.t + self.h, what: "reference" });
        }
        let newest = self.dz[self.dz.len() - 1];
        self.advance(&self.roles.wrapped(newest + move_ahead), move_ahead)
    }

    /// Solve the next sample, the reference deviating by `dz_ahead` from
    /// rest `P` samples after it, a move of `move_ahead` into that sample.
    fn advance(&mut self, dz_ahead: &SVector<f64, M>, move_ahead: &SVector<f64, M>) -> Result<PreviewSample<N, M>, StepError> {
        let t = self.t + self.h;
        let newest = match self.lookahead.as_ref() {
            Some(lookahead) => Some(self.newest_model(lookahead, dz_ahead, t)?),
            None => None,
        };
        let coupling = match &newest {
            Some((model, _)) => self.coupling(model),
            None => None,
        };

        let (dz_next, move_next) = if self.preview == 0 { (*dz_ahead, *move_ahead) } else { (self.dz[1], self.reference_moves[1]) };
        let z_next = self.z_rest + dz_next;
        let tool_move = move_next - self.miss * flexdae_solver::MISS_FEEDBACK;
        let solved = self.positions(&z_next, &tool_move, coupling.as_ref(), t)?;
        let (x, u) = self.motors(&solved, &z_next, t)?;
        // commit: every window moves on by one sample
        if let Some((model, lu)) = newest {
            self.rest_matrix = Some(lu);
            push(&mut self.rest_path, model.still);
            if let Some(lookahead) = self.lookahead.as_mut() {
                lookahead.commit(model);
            }
        }
        let newest = self.deviation[self.deviation.len() - 1];
        let (deviation, low) = two_sum_vector(&newest, &(self.deviation_low + solved.arm_move));
        push(&mut self.deviation, deviation);
        push(&mut self.moves, solved.arm_move);
        self.deviation_low = low;
        self.miss = solved.output_error - self.start_offset;
        push(&mut self.q_m, x.q_m);
        push(&mut self.v_m, x.v_m);
        push(&mut self.dz, *dz_ahead);
        push(&mut self.reference_moves, *move_ahead);
        self.t = t;
        self.last_deflection = self.unbalance_gain.map(|gain| gain * SVector::<f64, N>::from_column_slice(&solved.elastic));
        Ok(PreviewSample { t, u, state: x, iterations: solved.iterations, unbalanced_deflection: self.last_deflection })
    }

    /// The model at the newest reference sample (`P` after the step's, at
    /// `t`, whose time its errors carry): the arm at rest there, then
    /// deflected by the rest path's inertia, where it is linearised (each
    /// solve started from the last samples' answers, extrapolated).
    fn newest_model(&self, lookahead: &Lookahead<N>, dz_ahead: &SVector<f64, M>, t: f64) -> Result<(RestModel<N>, Lu<N>), StepError> {
        let (alpha, beta) = lookahead.rates();
        let unsolved = StepError::NotConverged { t, iterations: crate::lookahead::REST_ITERATIONS, residual: f64::NAN };
        // the tool's pose there, whatever frame the reference is given in
        let z = self.z_rest + self.start_offset + dz_ahead;
        let (q_m, still) = (self.q_m[self.q_m.len() - 1], SVector::zeros());
        let kept = self.rest_matrix.as_ref();
        // both solves start from the last samples' answers, extrapolated
        let len = self.rest_path.len();
        let rest_guess = self.q_rest + extrapolate(len, |j| self.rest_path[len - 1 - j]);
        let (rest, lu) = balanced_positions(&self.robot, &self.roles, (&rest_guess, kept), &q_m, &z, (&still, &still)).ok_or(unsolved)?;
        let deviation = rest - self.q_rest;
        let at = |i: usize| if i == 0 { deviation } else { self.rest_path[len - i] };
        // the rest path's speed and acceleration as the steps take them (BDF)
        let v = alpha.iter().enumerate().fold(SVector::<f64, N>::zeros(), |s, (i, w)| s + at(i) * *w);
        let a = beta.iter().enumerate().fold(SVector::<f64, N>::zeros(), |s, (i, w)| s + at(i) * *w);
        // the point needs less: first and second differences, whose weights
        // carry less of the rest positions' rounding than the BDF's (BDF 4's
        // reach some 50); from those, the torque's second differences at
        // 0.125 ms were 1.24e-3 of the peak on spatial3r's move, 9.8e-4 so
        // (9.6e-4 since the rest is solved for the tool's pose)
        let h = self.h;
        let (v_point, a_point) = ((at(0) - at(1)) / h, (at(0) - at(1) * 2.0 + at(2)) / (h * h));
        let deflection = |j: usize| {
            let model = lookahead.model(self.preview - 1 - j);
            model.rest - model.still
        };
        let guess = rest + extrapolate(self.preview.min(len), deflection);
        // near a configuration whose held stiffness vanishes (a zero at the
        // origin) the inertia's deflection grows without bound: linearised at
        // rest there
        let loaded = balanced_positions(&self.robot, &self.roles, (&guess, Some(&lu)), &q_m, &z, (&v_point, &a_point)).map_or(rest, |(q, _)| q);
        let weights = (self.h, self.alpha[0], self.beta[0]);
        RestModel::at(&self.robot, &self.roles, &loaded, (&self.q_rest, &deviation), (&v, &a), weights).ok_or(StepError::Singular { t })
    }

    /// The next sample's [`StepCoupling`], the relation carried back from
    /// the `newest` model.
    fn coupling(&mut self, newest: &RestModel<N>) -> Option<StepCoupling<N>> {
        self.lookahead.as_mut()?.relation(newest);
        let lookahead = self.lookahead.as_ref()?;
        let (n_u, free, len) = (self.unstable, N - M, self.deviation.len());
        let front = lookahead.model(0);
        let mut current = SMatrix::<f64, N, N>::zeros();
        let mut target = SVector::<f64, N>::zeros();
        let mut fought = [SVector::<f64, N>::zeros(); N];
        for r in 0..n_u {
            let row = SVector::<f64, N>::from_column_slice(lookahead.block(r, 0));
            current.set_row(r, &row.transpose());
            // less what the history already holds
            let history: f64 =
                (1..lookahead.depth()).map(|i| lookahead.block(r, i).iter().zip(self.deviation[len - i].iter()).map(|(w, d)| w * d).sum::<f64>()).sum();
            target[r] = lookahead.value()[r] - history;
            let y = front.gain_t * row;
            fought[r] = SVector::from_fn(|e, _| if e < free { y[e] * self.scales[e] } else { 0.0 });
        }
        let kept = orthogonal_complement(&fought[..n_u], free, free - n_u).map_or(SMatrix::identity(), |basis| basis.transpose());
        let mut coupling = StepCoupling { kept, current, target, first: None };
        coupling.first = Lu::new(self.iteration_matrix(&front.bordered, Some(&coupling)));
        Some(coupling)
    }

    /// The next arm positions as the arm's move from the last sample: the
    /// kept elastic combinations, the unstable coordinates at `target`, the
    /// tool moving by `tool_move`. A simplified Newton: the matrix of the
    /// first iteration is kept while the steps shrink fast, and the later
    /// iterations evaluate only the residual.
    fn positions(
        &self,
        z: &SVector<f64, M>,
        tool_move: &SVector<f64, M>,
        coupling: Option<&StepCoupling<N>>,
        t: f64,
    ) -> Result<PreviewSolved<N, M>, StepError> {
        let h = self.h;
        let sums = self.move_sums();
        let len = self.moves.len();
        let from = self.q_rest + self.deviation[len - 1];
        let trig_from = Trig::of(&from);
        let degree = 3.min(len - 1);
        let w = flexdae_solver::bdf::extrapolation(degree);
        let mut partial = 0.0;
        let mut arm_move = SVector::<f64, N>::zeros();
        for (j, weight) in w.iter().enumerate().take(degree + 1) {
            partial += *weight;
            arm_move += self.moves[len - 1 - j] * (partial - 1.0);
        }
        let (c_v, c_a) = (self.alpha[0] / h, self.beta[0] / (h * h));
        let mut previous = f64::INFINITY;
        let mut kept = coupling.and_then(|c| c.first);
        for iteration in 1..=MAX_ITERATIONS {
            let q = from + (self.deviation_low + arm_move);
            let x = State { q_a: q, q_m: self.q_m[self.q_m.len() - 1], v_a: (arm_move * self.alpha[0] + sums.v) / h, v_m: SVector::zeros() };
            let a = (arm_move * self.beta[0] + sums.a) / (h * h);
            let step_trig = TrigStep::of(&trig_from, &arm_move);
            let trig = trig_from.moved(&step_trig);
            let (lu, (r, output_error)) = match kept {
                Some(lu) => (lu, self.robot.newton_residual(&x, &a, z, &trig)),
                None => {
                    let system = self.robot.newton_system(&x, &a, c_v, c_a, z, &trig);
                    let rows = elastic_and_output_rows(&self.roles, &system.newton_matrix, &system.dz_dq_a);
                    let matrix = self.iteration_matrix(&rows, coupling);
                    if !matrix.iter().all(|v| v.is_finite()) {
                        return Err(StepError::NotFinite { t, what: "model evaluation" });
                    }
                    (Lu::new(matrix).ok_or(StepError::Singular { t })?, (system.r, system.output_error))
                }
            };
            let output_rows = self.robot.output_increment(&from, &trig_from, &step_trig) - tool_move;
            let f = self.iteration_residual(&r, &output_rows, &arm_move, coupling);
            if !f.iter().all(|v| v.is_finite()) {
                return Err(StepError::NotFinite { t, what: "model evaluation" });
            }
            let mut step = lu.solve(&f);
            let size = step.amax();
            if size > MAX_STEP {
                step *= MAX_STEP / size;
            }
            arm_move -= step;
            let scale = q.amax().max(1.0);
            let stagnating = size >= 0.5 * previous;
            // the moves' rounding, not the positions' (at least that of their two-word sum)
            let floor = (128.0 * f64::EPSILON * arm_move.amax()).max(f64::EPSILON * f64::EPSILON * scale);
            if size <= floor || (stagnating && size <= 1e-10 * scale) {
                let mut elastic = [0.0; N];
                for (e, &k) in self.roles.elastic().iter().enumerate() {
                    elastic[e] = r[k] / self.scales[e];
                }
                let output_error = self.roles.wrapped(output_error);
                return Ok(PreviewSolved { arm_move, q: from + (self.deviation_low + arm_move), iterations: iteration, elastic, output_error, sums });
            }
            // a kept matrix that contracts slowly is renewed
            kept = (!stagnating).then_some(lu);
            previous = size;
        }
        Err(StepError::NotConverged { t, iterations: MAX_ITERATIONS, residual: previous })
    }

    /// `h v` and `h^2 a` of the next sample less their terms in its move
    /// ([`crate::move_weights`]: `sum_{i >= 1} (w_0 + .. + w_i)` times the
    /// move `i` samples back).
    fn move_sums(&self) -> MoveSums<N> {
        let len = self.moves.len();
        let sum = |weights: &[f64]| weights.iter().enumerate().skip(1).fold(SVector::<f64, N>::zeros(), |s, (i, w)| s + self.moves[len - i] * *w);
        MoveSums { v: sum(&self.move_alpha), a: sum(&self.move_beta) }
    }

    /// The rows of the step's Newton iteration: the kept elastic combinations
    /// (scaled), the unstable coordinates less their target, the output
    /// errors; without a coupling (no unstable roots) every elastic row.
    fn iteration_residual(
        &self,
        r: &SVector<f64, N>,
        output_rows: &SVector<f64, M>,
        arm_move: &SVector<f64, N>,
        coupling: Option<&StepCoupling<N>>,
    ) -> SVector<f64, N> {
        let free = N - M;
        let mut f = SVector::<f64, N>::zeros();
        let scaled = SVector::<f64, N>::from_fn(|e, _| if e < free { r[self.roles.elastic()[e]] / self.scales[e] } else { 0.0 });
        match coupling {
            None => f.rows_mut(0, free).copy_from(&scaled.rows(0, free)),
            Some(c) => {
                let n_u = self.unstable;
                let deviation = self.deviation[self.deviation.len() - 1] + (self.deviation_low + arm_move);
                for row in 0..free - n_u {
                    f[row] = c.kept.row(row).transpose().dot(&scaled);
                }
                for i in 0..n_u {
                    f[free - n_u + i] = c.current.row(i).transpose().dot(&deviation) - c.target[i];
                }
            }
        }
        for i in 0..M {
            f[free + i] = output_rows[i];
        }
        f
    }

    /// The matrix of the step's Newton iteration, row for row as
    /// [`Preview::iteration_residual`], from `rows`: the elastic rows of the
    /// iteration matrix, then the output's slopes.
    fn iteration_matrix(&self, rows: &SMatrix<f64, N, N>, coupling: Option<&StepCoupling<N>>) -> SMatrix<f64, N, N> {
        let free = N - M;
        let mut scaled = SMatrix::<f64, N, N>::zeros();
        for e in 0..free {
            scaled.set_row(e, &(rows.row(e) / self.scales[e]));
        }
        let mut jacobian = SMatrix::<f64, N, N>::zeros();
        match coupling {
            None => jacobian.rows_mut(0, free).copy_from(&scaled.rows(0, free)),
            Some(c) => {
                let n_u = self.unstable;
                for row in 0..free - n_u {
                    jacobian.set_row(row, &(c.kept.row(row) * scaled));
                }
                for i in 0..n_u {
                    jacobian.set_row(free - n_u + i, &c.current.row(i));
                }
            }
        }
        jacobian.rows_mut(free, M).copy_from(&rows.rows(free, M));
        jacobian
    }

    /// The motor positions from the actuated rows at the solved arm
    /// positions, then the motor torque.
    fn motors(&self, solved: &PreviewSolved<N, M>, z: &SVector<f64, M>, t: f64) -> Result<(State<N, M>, SVector<f64, M>), StepError> {
        let (h, len_m) = (self.h, self.q_m.len());
        let c_v = self.alpha[0] / h;
        let (q, d) = (solved.q, solved.arm_move);
        let v = (d * self.alpha[0] + solved.sums.v) / h;
        let a = (d * self.beta[0] + solved.sums.a) / (h * h);
        let hist_m = (1..self.alpha.len()).fold(SVector::<f64, M>::zeros(), |s, i| s + self.q_m[len_m - i] * self.alpha[i]) / h;
        let mut x = State { q_a: q, q_m: self.q_m[len_m - 1], v_a: v, v_m: SVector::zeros() };
        motor_positions(&self.robot, &self.roles, &mut x, &a, z, (c_v, hist_m), self.motor_slopes.as_ref(), MAX_ITERATIONS)
            .ok_or(StepError::NotFinite { t, what: "motor positions" })?;
        let a_m = (1..self.alpha.len()).fold(x.v_m * self.alpha[0], |s, i| s + self.v_m[len_m - i] * self.alpha[i]) / h;
        let u = self.robot.motor_torque(&x, &a_m);
        if !u.iter().all(|v| v.is_finite()) {
            return Err(StepError::NotFinite { t, what: "solution" });
        }
        Ok((x, u))
    }
}

/// `h v` and `h^2 a` of the next sample less their terms in its move.
#[derive(Debug, Clone, Copy)]
struct MoveSums<const N: usize> {
    v: SVector<f64, N>,
    a: SVector<f64, N>,
}

/// A solved preview sample's arm: its move, positions, iterations, the scaled
/// elastic residual left, `Gamma(q_a) - z`, and the BDF sums it was solved with.
#[derive(Debug, Clone, Copy)]
struct PreviewSolved<const N: usize, const M: usize> {
    arm_move: SVector<f64, N>,
    q: SVector<f64, N>,
    iterations: usize,
    elastic: [f64; N],
    output_error: SVector<f64, M>,
    sums: MoveSums<N>,
}

/// The next of a sequence whose value `j` samples back is `value(j)`
/// (`available` of them): the quadratic through the last three (fewer where
/// fewer are known).
fn extrapolate<const N: usize>(available: usize, value: impl Fn(usize) -> SVector<f64, N>) -> SVector<f64, N> {
    let degree = 2.min(available.saturating_sub(1));
    let weights = flexdae_solver::bdf::extrapolation(degree);
    (0..available.min(degree + 1)).fold(SVector::zeros(), |sum, j| sum + value(j) * weights[j])
}

/// What the slowest unstable mode decays by over the default look-ahead: the
/// pin's error at the newest sample reaches the step shrunk by it. On
/// spatial3r's 20 mm move 1e4 (107 samples) gave the offline torque to 7.3e-4
/// of its swing and a closed-loop path error of 0.39 um, 1e6 (161 samples)
/// 7.0e-4 and 0.52 um, 1e3 (81) 7.7e-4 and 1.2 um. On five industrial6
/// circles 1e4 kept the torque within the same 0.6 to 0.9 N m (of 6.6 to
/// 9.8 kN m) of the offline one as 1e6, and the path within 1.3e-3 mm
/// against 3.7e-5 mm (`make demo-industrial`'s circle: 3.8e-4 against
/// 2.2e-6 mm), for a third less delay and step time.
pub const PREVIEW_DECAY: f64 = 1e4;

/// Newton iterations per step, and the largest position change of one.
const MAX_ITERATIONS: usize = 12;
const MAX_STEP: f64 = 0.5;

/// The tool's static deflection per scaled elastic residual (residual over
/// `scales`, first `N - M` entries, in the order of the elastic rows) at the
/// rest state `x`, with the motors held: `dGamma/dq_a K^-1` of those rows'
/// columns, `K` the arm's stiffness there. `None` if `K` is singular.
fn unbalance_gain<R: Model<N, M>, const N: usize, const M: usize>(
    robot: &R,
    roles: &RowRoles<N, M>,
    x: &State<N, M>,
    z: &SVector<f64, M>,
    scales: &SVector<f64, N>,
) -> Option<SMatrix<f64, M, N>> {
    let compliance = rest_lead(robot, x, z, 0.0, 0.0).try_inverse()?;
    let mut injection = SMatrix::<f64, N, N>::zeros();
    for (e, &row) in roles.elastic()[..N - M].iter().enumerate() {
        injection[(row, e)] = scales[e];
    }
    Some(robot.output_jacobian(&x.q_a) * compliance * injection)
}

/// The iteration matrix `c_a M_a + c_v D + K - dg/dq_a` at rest.
fn rest_lead<R: Model<N, M>, const N: usize, const M: usize>(robot: &R, x: &State<N, M>, z: &SVector<f64, M>, c_v: f64, c_a: f64) -> SMatrix<f64, N, N> {
    robot.newton_system(x, &SVector::zeros(), c_v, c_a, z, &Trig::of(&x.q_a)).newton_matrix
}

/// The start's unstable rows (the left eigenspace of its recurrence on the
/// internal coordinates, [`RestBoundary::unstable_rows`]) on the positions,
/// as [`UnstableRelation`] reads them: `W_i T^T`.
fn pinned_rows<const N: usize>(rest: &RestBoundary<N>, unstable: usize, depth: usize) -> Vec<f64> {
    let free = rest.basis.ncols();
    let mut rows = vec![0.0; unstable * depth * N];
    for r in 0..unstable {
        for i in 0..depth {
            for c in 0..N {
                rows[(r * depth + i) * N + c] = (0..free).map(|e| rest.unstable_rows[(r, i * free + e)] * rest.basis[(c, e)]).sum();
            }
        }
    }
    rows
}

/// The preview solver run over a whole sampled reference as a controller
/// runs it, from `-P h` (at rest, the reference held at its first sample)
/// to `P h` past its end (held at its last), each step timed.
#[derive(Debug, Clone)]
pub struct PreviewRun<const N: usize, const M: usize> {
    /// The look-ahead `P`, samples.
    pub preview: usize,
    /// Sample times, from `-P h`.
    pub t: Vec<f64>,
    /// Feedforward torques.
    pub u: Vec<SVector<f64, M>>,
    /// States.
    pub states: Vec<State<N, M>>,
    /// Each step's time, s.
    pub step_seconds: Vec<f64>,
    /// Each sample's [`PreviewSample::unbalanced_deflection`] (the first, at
    /// rest, zero).
    pub unbalanced_deflection: Vec<Option<SVector<f64, M>>>,
}

/// Why a [`run_preview`] stopped: the solver could not be built, or a step
/// failed (with the samples before it).
#[derive(Debug, Clone)]
pub enum PreviewRunError<const N: usize, const M: usize> {
    /// The solver could not be built.
    Setup(PreviewError),
    /// A step failed; `partial` holds the samples solved before it.
    Step {
        /// The samples before the failure.
        partial: Box<PreviewRun<N, M>>,
        /// The failed step.
        error: StepError,
    },
}

impl<const N: usize, const M: usize> fmt::Display for PreviewRunError<N, M> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Setup(e) => write!(f, "{e}"),
            Self::Step { error, .. } => write!(f, "preview: {error}"),
        }
    }
}

impl<const N: usize, const M: usize> std::error::Error for PreviewRunError<N, M> {}

/// [`Preview`] over the reference `z` (`z[k] = Z(k h)`, in any frame: its
/// first sample names it, as [`Preview::new`]'s `z0` does) from the rest
/// state `x0` at `z[0]`, with `preview` samples of look-ahead (`None`: from
/// the unstable zeros); rows from `-P h` to `(len - 1 + P) h`.
pub fn run_preview<R: Model<N, M>, const N: usize, const M: usize>(
    robot: &R,
    h: f64,
    order: usize,
    z: &[SVector<f64, M>],
    x0: &State<N, M>,
    preview: Option<usize>,
) -> Result<PreviewRun<N, M>, PreviewRunError<N, M>> {
    let z0 = z.first().copied().ok_or(PreviewRunError::Setup(PreviewError::Input("the reference has no samples".into())))?;
    let p = Preview::new(robot.clone(), h, order, *x0, z0, 0.0, preview).map_err(PreviewRunError::Setup)?.preview();
    let t0 = 0.0 - p as f64 * h; // not -0.0 without preview
    let mut solver = Preview::new(robot.clone(), h, order, *x0, z0, t0, Some(p)).map_err(PreviewRunError::Setup)?;
    let steps = z.len() - 1 + 2 * p;
    let mut run = PreviewRun {
        preview: p,
        t: vec![t0],
        u: vec![robot.motor_torque(x0, &SVector::zeros())],
        states: vec![*x0],
        step_seconds: Vec::with_capacity(steps),
        unbalanced_deflection: vec![solver.unbalanced_deflection()],
    };
    for k in 1..=steps {
        let ahead = z[k.min(z.len() - 1)];
        let started = std::time::Instant::now();
        let step = solver.step(&ahead);
        run.step_seconds.push(started.elapsed().as_secs_f64());
        match step {
            Ok(sample) => {
                run.t.push(sample.t);
                run.u.push(sample.u);
                run.states.push(sample.state);
                run.unbalanced_deflection.push(sample.unbalanced_deflection);
            }
            Err(error) => return Err(PreviewRunError::Step { partial: Box::new(run), error }),
        }
    }
    Ok(run)
}
