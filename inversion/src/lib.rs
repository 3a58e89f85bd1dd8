//! Stable inversion: the feedforward of a non-minimum-phase elastic robot.
//!
//! When the zero dynamics are unstable, the causal BDF feedforward excites
//! them and diverges. A bounded inverse still exists, but it is noncausal: the
//! torque starts before the output moves (pre-actuation). Here the same BDF
//! equations and generated functions as the causal solver are solved at every
//! sample of an extended window `[-T_pre, t_end + T_post]` at once, the
//! reference held at `Z(0)` before the path and at `Z(t_end)` after it, with
//! the boundary conditions of stable inversion (Devasia, Chen & Paden 1996):
//! the stable part of the internal dynamics is pinned at the start and the
//! unstable part at the end, on the eigenspaces of the linearised BDF
//! recurrence at the two rest states ([`boundary`]). The Newton matrix of the
//! whole window is banded ([`banded`]); its cost grows linearly with the
//! number of samples.
//!
//! A minimum-phase robot has no unstable part: the start pins everything, the
//! system becomes lower triangular, and its solution is the causal one.

#![deny(missing_docs)]

pub mod banded;
pub mod boundary;
mod horizon;
mod lookahead;
pub mod preview;

use boundary::{BoundaryError, RestBoundary};
use flexdae_model::{Model, State, Trig};
use flexdae_solver::{InitialError, RowRoles, bdf, initial_state_at_rest};
use horizon::{Horizon, Positions};
use nalgebra::{Complex, SVector};
pub use preview::{PREVIEW_DECAY, Preview, PreviewError, PreviewRun, PreviewRunError, PreviewSample, run_preview};
use std::fmt;

/// A sampled reference, `Z(k h) = origin + offsets[k]`, `k = 0..`. The
/// window reads only the moves between samples after the first (as the
/// causal step does), so offsets from a nearby origin (the path's centre)
/// keep their rounding that of the path, not of the tool's distance from the
/// base: the torque holds the reference's fourth difference, and 2 m out
/// that rounding shows as chatter at small sample times.
#[derive(Debug, Clone, Copy)]
pub struct SampledReference<'a, const M: usize> {
    /// Where the offsets are measured from.
    pub origin: SVector<f64, M>,
    /// Each sample's output less `origin`.
    pub offsets: &'a [SVector<f64, M>],
}

impl<'a, const M: usize> SampledReference<'a, M> {
    /// The reference `z` as absolute outputs (origin zero).
    pub fn absolute(z: &'a [SVector<f64, M>]) -> Self {
        Self { origin: SVector::zeros(), offsets: z }
    }

    /// Every sample's absolute output (the offsets themselves when the origin is zero).
    pub fn outputs(&self) -> Vec<SVector<f64, M>> {
        if self.origin.iter().all(|v| *v == 0.0) { self.offsets.to_vec() } else { self.offsets.iter().map(|v| self.origin + v).collect() }
    }
}

/// Settings of the noncausal solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoncausalOptions {
    /// Pre-actuation time `T_pre` (s); `None` chooses it from the unstable zero
    /// dynamics at the start: `ln(1e10)` over the slowest growth rate.
    pub pre_actuation: Option<f64>,
    /// Post-actuation time `T_post` (s); `None` chooses it from the stable zero
    /// dynamics at the end: `ln(1e3)` over the slowest decay rate, at most 1 s.
    pub post_actuation: Option<f64>,
    /// Newton iteration limit.
    pub max_iterations: usize,
}

impl Default for NoncausalOptions {
    fn default() -> Self {
        Self { pre_actuation: None, post_actuation: None, max_iterations: 30 }
    }
}

/// The feedforward over the window, one entry per sample `t_k = -T_pre + k h`.
/// Entry 0 is the rest state at the start with its static torque.
#[derive(Debug, Clone)]
pub struct NoncausalSolution<const N: usize, const M: usize> {
    /// Sample times (s), from `-T_pre` to `t_end + T_post`.
    pub t: Vec<f64>,
    /// Feedforward torques.
    pub u: Vec<SVector<f64, M>>,
    /// Solved states (motor positions and speeds are the controller's references).
    pub states: Vec<State<N, M>>,
    /// Pre-actuation time used (s).
    pub pre_actuation: f64,
    /// Post-actuation time used (s).
    pub post_actuation: f64,
    /// Unstable zero-dynamics growth rates at the start rest state (1/s).
    pub unstable_rates: Vec<f64>,
    /// Unstable zeros at the start too fast for the sample time (`Re s`,
    /// 1/s), which the BDF damps: solved as decaying, without pre-actuation.
    pub damped_zeros: Vec<f64>,
    /// Newton iterations over the whole window.
    pub iterations: usize,
    /// The largest position change of the last Newton iteration (rad or m):
    /// where it stopped, at the window's rounding floor.
    pub last_step: f64,
    /// Largest `|Gamma(q_a) - Z|` over the window.
    pub max_constraint_residual: f64,
}

/// Why the noncausal solve failed.
#[derive(Debug, Clone, PartialEq)]
pub enum NoncausalError {
    /// The sample time, order, reference or window is invalid.
    Input(String),
    /// No rest state at the path's start or end.
    Rest(InitialError),
    /// The boundary conditions at a rest state.
    Boundary(BoundaryError),
    /// The start and end rest states have different numbers of unstable
    /// roots: a zero crosses between the two halves of the plane on the way
    /// (on every path between them), and no rest-to-rest stable inversion
    /// exists. A zero that enters the right half-plane would have to be at
    /// rest both before and after (one condition too many), one that leaves
    /// it at neither (one too few).
    UnstableCount {
        /// At the start.
        start: usize,
        /// At the end.
        end: usize,
        /// Where on the path the number first differs from the start's, if a
        /// rest state there is found.
        crossing: Option<Crossing>,
    },
    /// The window failed, and at a rest state on the path (of the start
    /// guess) the internal dynamics have no split like the start's: a zero
    /// outgrows what the BDF resolves, or the number of unstable roots changes.
    AlongPath {
        /// Time on the path, s.
        t: f64,
        /// What the rest state there has.
        cause: PathCause,
    },
    /// The Newton matrix of the window is singular.
    Singular {
        /// Time of the sample where elimination broke down.
        t: f64,
    },
    /// Newton did not converge.
    NotConverged {
        /// Iterations spent.
        iterations: usize,
        /// Largest position change of the last iteration.
        step: f64,
    },
    /// A model evaluation gave NaN or infinity.
    NotFinite {
        /// Iterations spent.
        iterations: usize,
    },
}

impl fmt::Display for NoncausalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Input(why) => write!(f, "{why}"),
            Self::Rest(e) => write!(f, "rest state: {e}"),
            Self::Boundary(e) => write!(f, "boundary conditions: {e}"),
            Self::UnstableCount { start, end, crossing } => {
                write!(f, "the zero dynamics have {start} unstable roots at the start and {end} at the end")?;
                if let Some(crossing) = crossing {
                    write!(f, "; {crossing}")?;
                }
                write!(
                    f,
                    ": a rest-to-rest stable inversion does not exist between two rest states whose numbers differ (on any path): \
                     end the move, at rest, before the number changes (flexdae analyze lists the zeros at a configuration)"
                )
            }
            Self::AlongPath { t, cause } => write!(f, "at t = {t:.4} s on the path (its rest state): {cause}"),
            Self::Singular { t } => write!(f, "singular Newton matrix of the window near t = {t:.6} s"),
            Self::NotConverged { iterations, step } => {
                write!(f, "Newton did not converge in {iterations} iterations over the window (last step {step:.3e})")
            }
            Self::NotFinite { iterations } => write!(f, "the model is not finite along the window (iteration {iterations})"),
        }
    }
}

impl std::error::Error for NoncausalError {}

/// Where the number of unstable roots changes along the path.
#[derive(Debug, Clone, PartialEq)]
pub struct Crossing {
    /// Time on the path of the first rest state with another number, s.
    pub t: f64,
    /// That number there.
    pub here: usize,
    /// The zero whose root crossed the unit circle (`Im s >= 0`, 1/s): of
    /// the two rest states, the unstable root nearest the circle.
    pub zero: Complex<f64>,
    /// Its `|h s|`.
    pub hs: f64,
}

impl fmt::Display for Crossing {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let Self { t, here, zero, hs } = self;
        write!(f, "{here} from t = {t:.4} s on, where the zero at {:+.1}{:+.1}i 1/s (|h s| = {hs:.2}) ", zero.re, zero.im)?;
        if *hs < 1.0 {
            write!(f, "is near the imaginary axis (its BDF root crosses the unit circle)")
        } else {
            write!(
                f,
                "is taken by the BDF as growing on one side and as damped on the other (at another h both may agree, unless the zero passes through infinity)"
            )
        }
    }
}

/// Why a rest state along the path has no split like the start's.
#[derive(Debug, Clone, PartialEq)]
pub enum PathCause {
    /// Its boundary conditions cannot be set up.
    Boundary(BoundaryError),
    /// It has another number of unstable roots than the start.
    UnstableCount {
        /// At the start.
        start: usize,
        /// There.
        here: usize,
        /// Their growth rates there, 1/s.
        rates: Vec<f64>,
    },
    /// A motor turns there far faster for the tool's motion than elsewhere
    /// on the path ([`fastest_motion`]): the path passes near a singular
    /// configuration.
    FastMotion {
        /// Which motor (from 0).
        motor: usize,
        /// Its speed between the rest states there, rad/s (m/s for a translation).
        speed: f64,
        /// How many times its median motion per unit of the tool's motion along the path.
        ratio: f64,
    },
}

impl fmt::Display for PathCause {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Boundary(e) => write!(f, "{e}"),
            Self::UnstableCount { start, here, rates } => {
                let list: Vec<String> = rates.iter().map(|r| format!("{r:.1}")).collect();
                write!(
                    f,
                    "the zero dynamics have {here} unstable root(s) ([{}] 1/s) against {start} at the start: they change along the \
                     path (a zero crosses the imaginary axis, or passes through infinity where the decoupling is nearly singular, \
                     or a fast zero's BDF root crosses the unit circle as |h s| passes 4 at BDF 2), so \
                     the window has no one split into a stable and an unstable part",
                    list.join(", ")
                )
            }
            Self::FastMotion { motor, speed, ratio } => write!(
                f,
                "motor {} turns at {speed:.1} rad/s, {ratio:.0} times its median for the tool's motion along the path: the path \
                 passes near a singular configuration, where following it asks speeds and torques no gearbox has",
                motor + 1
            ),
        }
    }
}

/// Iterations of a nonlinear gearbox's motor row per sample.
const MOTOR_ITERATIONS: usize = 8;

/// A step at least this fraction of the one before has stopped contracting
/// (the kept Jacobian contracts by about 1e-3 per iteration).
const STAGNATION: f64 = 0.3;

/// Largest relative step taken for rounding noise when it stops contracting
/// with a fresh matrix (which holds the exact derivatives, so that only
/// rounding stops it: 1e-12 on industrial6, up to 5e-9 on a 15-DOF arm with
/// lightly damped internal modes at BDF 3), and with a kept one (which may
/// only be slow).
const NOISE_CEILING: f64 = 1e-8;
const KEPT_NOISE_CEILING: f64 = 1e-11;

/// The largest Newton matrix of a window built (its banded storage and factors).
const MAX_MATRIX_BYTES: f64 = 8e9;

/// Samples between the exact slopes of the window's Newton matrix at first
/// (linear in between); when its iteration stagnates, every sample's.
const SLOPE_STRIDE: usize = 8;

/// Samples between the rest states of the start guess.
const GUESS_STRIDE: usize = 16;

/// BDF weights: positions to velocities (`k + 1`) and, applied twice, to accelerations (`2k + 1`).
fn weights(order: usize) -> (Vec<f64>, Vec<f64>) {
    let alpha: Vec<f64> = bdf::coefficients(order)[..=order].to_vec();
    let mut beta = vec![0.0; 2 * order + 1];
    for (i, a) in alpha.iter().enumerate() {
        for (j, b) in alpha.iter().enumerate() {
            beta[i + j] += a * b;
        }
    }
    (alpha, beta)
}

/// BDF weights on positions as weights on the moves between them: `sum_i
/// w_i q_{n-i} = sum_i (w_0 + .. + w_i) (q_{n-i} - q_{n-i-1})`, since the
/// weights sum to zero (the last partial sum, zero, left out). Written in
/// the moves, the BDF differences round as the moves do, not as the positions.
pub(crate) fn move_weights(weights: &[f64]) -> Vec<f64> {
    weights[..weights.len().saturating_sub(1)]
        .iter()
        .scan(0.0, |partial, w| {
            *partial += w;
            Some(*partial)
        })
        .collect()
}

/// Whole samples covering `seconds` at `h`.
fn samples(seconds: f64, h: f64) -> usize {
    (seconds / h - 1e-9).ceil().max(0.0) as usize
}

/// The BDF order for stable inversion at the rest state `x`:
/// `highest`, unless its discretisation of the internal dynamics makes a
/// decaying mode grow ([`BoundaryError::Unresolved`]) or misses an unstable
/// zero ([`BoundaryError::UnresolvedZero`]); then BDF 2, which is A-stable
/// and takes every zero as its root lies, with the error of `highest`.
/// (BDF 3 is not A-stable either, and an order that only just resolves the internal
/// dynamics leaves lightly damped roots near the unit circle, which slow the
/// window's Newton iteration down to its rounding.)
pub fn resolved_order<R: Model<N, M>, const N: usize, const M: usize>(
    robot: &R,
    h: f64,
    highest: usize,
    x: &State<N, M>,
) -> Result<(usize, Option<BoundaryError>), NoncausalError> {
    if !(1..=bdf::MAX_ORDER).contains(&highest) {
        return Err(NoncausalError::Input(format!("order must be 1 to {} (got {highest})", bdf::MAX_ORDER)));
    }
    let roles = RowRoles::of::<R>().ok_or(NoncausalError::Rest(InitialError::Structure))?;
    let boundary = |order: usize| {
        let (alpha, beta) = weights(order);
        RestBoundary::at_rest(robot, &roles, x, h, &alpha, &beta)
    };
    match boundary(highest) {
        Ok(_) => Ok((highest, None)),
        Err(e @ (BoundaryError::Unresolved { .. } | BoundaryError::UnresolvedZero { .. })) if highest > A_STABLE_ORDER => {
            boundary(A_STABLE_ORDER).map_err(NoncausalError::Boundary)?;
            Ok((A_STABLE_ORDER, Some(e)))
        }
        Err(e) => Err(NoncausalError::Boundary(e)),
    }
}

/// The decaying internal modes that BDF `order` at `h` makes grow at the
/// rest state `x` ([`BoundaryError::Unresolved`]), if any: the causal
/// solver at that order lets them grow as well (its Newton iteration then
/// fails at a tiny residual once they dominate), so it is refused before.
/// `None` also where the internal dynamics cannot be linearised there, or
/// for an order out of range.
pub fn grown_decaying_modes<R: Model<N, M>, const N: usize, const M: usize>(robot: &R, h: f64, order: usize, x: &State<N, M>) -> Option<BoundaryError> {
    if !(1..=bdf::MAX_ORDER).contains(&order) {
        return None;
    }
    let roles = RowRoles::of::<R>()?;
    let (alpha, beta) = weights(order);
    let recurrence = boundary::Recurrence::at_rest(robot, &roles, x, h, &alpha, &beta).ok()?;
    recurrence.roots(h, &alpha).err().filter(|e| matches!(e, BoundaryError::Unresolved { .. }))
}

/// Why the causal solver at BDF `order` and sample time `h` would fail from
/// the rest state `x`: the decaying internal modes it makes grow
/// ([`grown_decaying_modes`]), if any, as a message.
pub fn order_grows_modes<R: Model<N, M>, const N: usize, const M: usize>(robot: &R, h: f64, order: usize, x: &State<N, M>) -> Option<String> {
    grown_decaying_modes(robot, h, order, x).map(|e| format!("{e}; the causal solver would let them grow too"))
}

/// The highest A-stable BDF order.
pub const A_STABLE_ORDER: usize = 2;

/// The BDF order of stable inversion when none is asked for, at sample time
/// `h` (before [`resolved_order`] checks it against the internal dynamics):
/// 4, the accurate one of the causal demo, from [`FOURTH_ORDER_FROM`] up; 3
/// below, where BDF 4's torque shows the rounding of the reference and of
/// the preview's own sums, `(10.7 / h)^4` amplified, and the truncation error
/// is small anyway. On spatial3r's 20 mm move at 0.125 ms the torque's
/// second differences are 1.0e-3 (noncausal) and 2.4e-3 (preview) of the
/// peak at BDF 4, 2.7e-4 and 7.6e-4 at BDF 3.
pub fn default_order(h: f64) -> usize {
    if h >= FOURTH_ORDER_FROM { 4 } else { 3 }
}

/// The smallest sample time with BDF 4 by default ([`default_order`]): at
/// 0.25 ms its torque is smooth (1.0e-4 and 3.5e-4 on that move).
pub const FOURTH_ORDER_FROM: f64 = 2.4e-4;

/// The stable-inversion feedforward of the reference `z[k] = Z(k h)`, `k =
/// 0..`, for a robot resting before and after it (its rest states on the
/// branch of `guess`), with BDF order `order`.
pub fn solve_noncausal<R: Model<N, M>, const N: usize, const M: usize>(
    robot: &R,
    h: f64,
    order: usize,
    z: &[SVector<f64, M>],
    guess: &SVector<f64, N>,
    options: &NoncausalOptions,
) -> Result<NoncausalSolution<N, M>, NoncausalError> {
    solve_noncausal_reporting(robot, h, order, SampledReference::absolute(z), guess, options, &mut |_, _| {})
}

/// [`solve_noncausal_reporting`] at `order`, and, when that order was chosen
/// for the user ([`resolved_order`]), is above BDF 2 and its window's Newton
/// matrix is singular or a rest state on the path does not split like the
/// start's ([`NoncausalError::AlongPath`]), again at BDF 2, with the first
/// failure. On a Z1 imported from its URDF, whose internal dynamics have a
/// motion without inertia, BDF 4's window was singular at its end where
/// BDF 2's solved.
#[allow(clippy::too_many_arguments)] // the solve's own arguments and whether it may fall back
pub fn solve_noncausal_falling_back<R: Model<N, M>, const N: usize, const M: usize>(
    robot: &R,
    h: f64,
    order: usize,
    may_fall_back: bool,
    reference: SampledReference<'_, M>,
    guess: &SVector<f64, N>,
    options: &NoncausalOptions,
    progress: &mut dyn FnMut(usize, f64),
) -> Result<(NoncausalSolution<N, M>, Option<(usize, NoncausalError)>), NoncausalError> {
    match solve_noncausal_reporting(robot, h, order, reference, guess, options, progress) {
        Err(error @ (NoncausalError::Singular { .. } | NoncausalError::AlongPath { .. })) if may_fall_back && order > A_STABLE_ORDER => {
            let solution = solve_noncausal_reporting(robot, h, A_STABLE_ORDER, reference, guess, options, progress)?;
            Ok((solution, Some((order, error))))
        }
        solved => solved.map(|solution| (solution, None)),
    }
}

/// [`solve_noncausal`] of a reference in any frame ([`SampledReference`]),
/// calling `progress(iteration, step)` after each Newton iteration over the
/// window (a long window takes seconds).
pub fn solve_noncausal_reporting<R: Model<N, M>, const N: usize, const M: usize>(
    robot: &R,
    h: f64,
    order: usize,
    reference: SampledReference<'_, M>,
    guess: &SVector<f64, N>,
    options: &NoncausalOptions,
    progress: &mut dyn FnMut(usize, f64),
) -> Result<NoncausalSolution<N, M>, NoncausalError> {
    let z = &reference.outputs()[..];
    if !(h.is_finite() && h > 0.0 && (1..=bdf::MAX_ORDER).contains(&order)) || z.len() < 2 {
        return Err(NoncausalError::Input(format!("need h > 0, order 1 to {}, and two samples or more", bdf::MAX_ORDER)));
    }
    if let Some(k) = z.iter().position(|v| !v.iter().all(|x| x.is_finite())) {
        return Err(NoncausalError::Input(format!("the reference at t = {} s is not finite", k as f64 * h)));
    }
    let roles = RowRoles::of::<R>().ok_or(NoncausalError::Rest(InitialError::Structure))?;
    let (alpha, beta) = weights(order);
    let first = initial_state_at_rest(robot, &z[0], guess).map_err(NoncausalError::Rest)?;
    let last = initial_state_at_rest(robot, &z[z.len() - 1], &first.q_a).map_err(NoncausalError::Rest)?;
    let boundary = |x: &State<N, M>| RestBoundary::at_rest(robot, &roles, x, h, &alpha, &beta).map_err(NoncausalError::Boundary);
    let (start, end) = (boundary(&first)?, boundary(&last)?);
    if start.unstable() != end.unstable() {
        let crossing = crossing_along(robot, &roles, (z, &first), h, (&alpha, &beta), start.unstable());
        return Err(NoncausalError::UnstableCount { start: start.unstable(), end: end.unstable(), crossing });
    }
    let pre = match options.pre_actuation {
        Some(t) => t,
        None => start.unstable_rates.first().map_or(0.0, |rate| 1e10_f64.ln() / rate),
    };
    let post = match options.post_actuation {
        Some(t) => t,
        None => end.stable_rates.first().map_or(0.0, |rate| (1e3_f64.ln() / rate).min(1.0)),
    };
    if !(pre.is_finite() && pre >= 0.0 && post.is_finite() && post >= 0.0) {
        return Err(NoncausalError::Input(format!("pre- and post-actuation must be >= 0 (got {pre}, {post})")));
    }
    let (n_pre, n_post) = (samples(pre, h), samples(post, h));
    let depth = beta.len() - 1;
    let bytes = horizon::linearisation_bytes::<N, M>(depth + n_pre + z.len() + n_post, depth, start.unstable());
    if bytes > MAX_MATRIX_BYTES {
        return Err(NoncausalError::Input(format!(
            "the window of {:.3} s before, {:.3} s of path and {:.3} s after needs a Newton matrix of {:.1} GB (more than {:.0} GB): \
             shorten it with --pre-actuation / --post-actuation or split the path",
            n_pre as f64 * h,
            z.len() as f64 * h,
            n_post as f64 * h,
            bytes / 1e9,
            MAX_MATRIX_BYTES / 1e9
        )));
    }
    // window samples: history (the last of which is t = -T_pre), pre, path, post
    let held_start = depth - 1 + n_pre;
    let held = |z: &[SVector<f64, M>]| -> Vec<SVector<f64, M>> {
        (0..held_start).map(|_| z[0]).chain(z.iter().copied()).chain((0..n_post).map(|_| z[z.len() - 1])).collect()
    };
    let offsets = held(reference.offsets);
    let reference_moves = std::iter::once(SVector::zeros()).chain(offsets.windows(2).map(|w| roles.wrapped(w[1] - w[0]))).collect();
    let rates = (start.unstable_rates.clone(), start.damped_zeros.clone());
    let t0 = 0.0 - n_pre as f64 * h; // not -0.0 without pre-actuation
    let mut horizon = Horizon {
        robot,
        roles,
        h,
        move_alpha: move_weights(&alpha),
        move_beta: move_weights(&beta),
        alpha,
        beta,
        scales: vec![[1.0; N]; offsets.len()],
        z: held(z),
        reference_moves,
        start,
        end,
        t_first: t0,
        slope_stride: SLOPE_STRIDE,
    };
    let rests = rest_states_along(robot, &horizon.z, &first);
    let guess = quasi_static_guess(horizon.z.len(), &first, &rests);
    let (q, convergence) = solve_positions(&mut horizon, Positions::new(guess), options.max_iterations, progress).map_err(|failure| match failure {
        NoncausalError::Singular { .. } | NoncausalError::NotConverged { .. } | NoncausalError::NotFinite { .. } => explained(&horizon, &rests, failure),
        other => other,
    })?;
    complete(&horizon, &q, &first, (t0, n_pre as f64 * h, n_post as f64 * h), rates, convergence)
}

/// How the window's Newton iteration ended.
struct Convergence {
    iterations: usize,
    last_step: f64,
}

/// The rest state of the window's reference every [`GUESS_STRIDE`] samples
/// and at the last, each solved from the one before (`None` where there is
/// none near it: a fast pass through a singular-looking region).
fn rest_states_along<R: Model<N, M>, const N: usize, const M: usize>(
    robot: &R,
    z: &[SVector<f64, M>],
    first: &State<N, M>,
) -> Vec<(usize, Option<State<N, M>>)> {
    let last = z.len() - 1;
    let mut previous = first.q_a;
    (GUESS_STRIDE..last)
        .step_by(GUESS_STRIDE)
        .chain(std::iter::once(last))
        .map(|n| {
            let rest = initial_state_at_rest(robot, &z[n], &previous).ok();
            if let Some(x) = &rest {
                previous = x.q_a;
            }
            (n, rest)
        })
        .collect()
}

/// The first rest state along the path `z` (from its first, `first`) whose
/// number of unstable roots differs from `start`'s ([`Crossing`]).
fn crossing_along<R: Model<N, M>, const N: usize, const M: usize>(
    robot: &R,
    roles: &RowRoles<N, M>,
    (z, first): (&[SVector<f64, M>], &State<N, M>),
    h: f64,
    (alpha, beta): (&[f64], &[f64]),
    start: usize,
) -> Option<Crossing> {
    let unstable_at = |x: &State<N, M>| boundary::Recurrence::at_rest(robot, roles, x, h, alpha, beta).ok()?.unstable_zeros(h, alpha);
    let mut before = unstable_at(first)?;
    for (n, rest) in rest_states_along(robot, z, first) {
        let Some(here) = rest.as_ref().and_then(unstable_at) else { continue };
        if here.len() != start {
            let crossed = if here.len() > start { &here } else { &before };
            let (_, zero) = crossed.iter().find(|(_, s)| s.im >= 0.0)?;
            return Some(Crossing { t: n as f64 * h, here: here.len(), zero: *zero, hs: (zero * h).norm() });
        }
        before = here;
    }
    None
}

/// The start guess of the window: the rest states ([`rest_states_along`]),
/// linear in between; where one is missing, the last found (Newton starts
/// from there).
fn quasi_static_guess<const N: usize, const M: usize>(samples: usize, first: &State<N, M>, rests: &[(usize, Option<State<N, M>>)]) -> Vec<SVector<f64, N>> {
    let mut q = vec![first.q_a; samples];
    let (mut previous, mut previous_at) = (first.q_a, 0);
    for (n, rest) in rests {
        let rest = rest.as_ref().map_or(previous, |x| x.q_a);
        for (j, qj) in q.iter_mut().enumerate().take(n + 1).skip(previous_at + 1) {
            let w = (j - previous_at) as f64 / (n - previous_at) as f64;
            *qj = previous * (1.0 - w) + rest * w;
        }
        (previous, previous_at) = (rest, *n);
    }
    q
}

/// Why the window failed, if a rest state on the path explains it: the
/// first whose internal dynamics do not split as at the start
/// ([`check_roots`]). The zero dynamics vary along a path, fastest near a
/// kinematic singularity, where a zero can also outgrow the sample time.
/// Checked only after a failure: on industrial6's circle checking every
/// rest state costs as much as a third of the solve.
fn explained<R: Model<N, M>, const N: usize, const M: usize>(
    horizon: &Horizon<'_, R, N, M>,
    rests: &[(usize, Option<State<N, M>>)],
    failure: NoncausalError,
) -> NoncausalError {
    rests
        .iter()
        .filter_map(|(n, rest)| Some((*n, rest.as_ref()?)))
        .find_map(|(n, x)| check_roots(horizon, x).err().map(|cause| (n, cause)))
        .or_else(|| {
            let known: Vec<_> = rests.iter().filter_map(|(n, rest)| Some((*n, rest.as_ref()?.q_a, horizon.z[*n]))).collect();
            fastest_motion(&known, horizon.h, &horizon.roles)
        })
        .map_or(failure, |(n, cause)| NoncausalError::AlongPath { t: horizon.time_of(n), cause })
}

/// A motor counts as too fast where it moves more than this many times its
/// median for the tool's motion. On a 50 mm circle of industrial6 whose
/// window diverged (Newton steps of 2 rad, then growing), the tool passed
/// within some 7 mm of the base axis: between rest states 8 ms apart axis 1
/// turned 145 rad per metre of the tool's motion, 14 times its median.
const FAST_MOTION_RATIO: f64 = 10.0;

/// Where a motor of the rest states along the path (`rests`: sample, arm
/// positions, reference; `h` apart per sample) moves more than
/// [`FAST_MOTION_RATIO`] times its median for the tool's motion between
/// them (the fastest such motor, where it is fastest): the sample and the
/// cause. The tool's motion is the largest change of an output; intervals
/// where it moves less than a thousandth of its largest are left out, so
/// that the holds and the ramps' ends do not count.
fn fastest_motion<const N: usize, const M: usize>(
    rests: &[(usize, SVector<f64, N>, SVector<f64, M>)],
    h: f64,
    roles: &RowRoles<N, M>,
) -> Option<(usize, PathCause)> {
    let tool_moves: Vec<f64> = rests.windows(2).map(|w| roles.wrapped(w[1].2 - w[0].2).amax()).collect();
    let largest = tool_moves.iter().copied().fold(0.0, f64::max);
    let moving: Vec<usize> = (0..tool_moves.len()).filter(|&i| tool_moves[i] > 1e-3 * largest).collect();
    let moved = |dof: usize, i: usize| (rests[i + 1].1[dof] - rests[i].1[dof]).abs();
    let speed = |motor: usize, i: usize| moved(roles.motor_dof[motor], i) / ((rests[i + 1].0 - rests[i].0) as f64 * h);
    // each motor's largest gain over its median (a motor that mostly rests has none)
    let candidates = roles.motor_dof.iter().enumerate().filter_map(|(motor, &dof)| {
        let gain = |i: usize| moved(dof, i) / tool_moves[i];
        let mut gains: Vec<f64> = moving.iter().map(|&i| gain(i)).collect();
        gains.sort_by(f64::total_cmp);
        let median = gains.get(gains.len() / 2).copied().filter(|m| *m > 0.0)?;
        let i = moving.iter().copied().max_by(|&a, &b| gain(a).total_cmp(&gain(b)))?;
        let ratio = gain(i) / median;
        (ratio > FAST_MOTION_RATIO).then_some((motor, i, ratio))
    });
    let (motor, i, ratio) = candidates.max_by(|a, b| speed(a.0, a.1).total_cmp(&speed(b.0, b.1)))?;
    Some((rests[i + 1].0, PathCause::FastMotion { motor, speed: speed(motor, i), ratio }))
}

/// Whether the internal dynamics at the rest state `x` split as at the
/// window's start: zeros the BDF resolves or damps, and as many unstable
/// roots.
fn check_roots<R: Model<N, M>, const N: usize, const M: usize>(horizon: &Horizon<'_, R, N, M>, x: &State<N, M>) -> Result<(), PathCause> {
    let recurrence = boundary::Recurrence::at_rest(horizon.robot, &horizon.roles, x, horizon.h, &horizon.alpha, &horizon.beta);
    let roots = recurrence.and_then(|r| r.roots(horizon.h, &horizon.alpha)).map_err(PathCause::Boundary)?;
    let (start, here) = (horizon.start.unstable(), roots.unstable_rates.len());
    if here != start {
        return Err(PathCause::UnstableCount { start, here, rates: roots.unstable_rates });
    }
    Ok(())
}

/// Newton over the window from the guess `q`.
fn solve_positions<R: Model<N, M>, const N: usize, const M: usize>(
    horizon: &mut Horizon<'_, R, N, M>,
    mut q: Positions<N>,
    max_iterations: usize,
    progress: &mut dyn FnMut(usize, f64),
) -> Result<(Positions<N>, Convergence), NoncausalError> {
    let mut last_step = f64::INFINITY;
    let mut kept: Option<horizon::Linearisation<N>> = None;
    for iteration in 1..=max_iterations {
        // a simplified Newton: the factored matrix is kept while it contracts well
        let fresh = kept.is_none();
        let linearisation = match kept.take() {
            Some(l) => l,
            None => horizon.linearise(&q).map_err(|n| NoncausalError::Singular { t: horizon.time_of(n) })?,
        };
        let residual = horizon.residual(&q);
        if !residual.is_finite() {
            return Err(NoncausalError::NotFinite { iterations: iteration });
        }
        let step = linearisation.step(&residual);
        kept = Some(linearisation);
        let size = step.iter().fold(0.0_f64, |m, v| m.max(v.amax()));
        if !size.is_finite() {
            return Err(NoncausalError::NotFinite { iterations: iteration });
        }
        let damping = if size > 0.5 { 0.5 / size } else { 1.0 };
        q.step_back(&step, damping);
        let scale = q.q.iter().fold(1.0_f64, |m, v| m.max(v.amax()));
        let floor = 16.0 * 8.0 * f64::EPSILON * scale;
        // converged at the rounding floor, or where a fresh matrix's steps stop
        // shrinking: the residual's rounding through the inverse of the whole
        // window (1e-12 rad on the paper's robot at BDF 4, where the causal
        // solve leaves the same)
        progress(iteration, size);
        let stagnating = size >= STAGNATION * last_step;
        let exact = fresh && horizon.slope_stride == 1;
        let ceiling = if exact { NOISE_CEILING } else { KEPT_NOISE_CEILING };
        if size <= floor || (stagnating && size <= ceiling * scale) {
            return Ok((q, Convergence { iterations: iteration, last_step: size }));
        }
        if stagnating {
            // a fresh matrix of interpolated slopes that stagnates is too far from the exact one
            if fresh {
                horizon.slope_stride = 1;
            }
            kept = None;
        }
        last_step = size;
    }
    Err(NoncausalError::NotConverged { iterations: max_iterations, step: last_step })
}

/// The slopes `dr/dq_m + c_v dr/dv_m` of the actuated rows when every
/// gearbox is linear: then they are constant (the spring and damper
/// constants), and one evaluation at `x` serves every sample.
pub(crate) fn constant_motor_slopes<R: Model<N, M>, const N: usize, const M: usize>(robot: &R, x: &State<N, M>, c_v: f64) -> Option<SVector<f64, M>> {
    R::INFO.linear_gearboxes.then(|| robot.newton_system(x, &SVector::zeros(), c_v, 0.0, &SVector::zeros(), &Trig::of(&x.q_a)).motor_slopes)
}

/// One sample's motor positions from its actuated rows, starting from
/// `x.q_m`, the speeds the BDF's, `v_m = c_v q_m + history` (`history`:
/// the earlier samples' share): one Newton step for linear gearboxes, with
/// their `constant` slopes ([`constant_motor_slopes`]), else iterated.
/// Sets `x.q_m` and `x.v_m`; `None` if a step is not finite.
#[allow(clippy::too_many_arguments)]
pub(crate) fn motor_positions<R: Model<N, M>, const N: usize, const M: usize>(
    robot: &R,
    roles: &RowRoles<N, M>,
    x: &mut State<N, M>,
    a_a: &SVector<f64, N>,
    z: &SVector<f64, M>,
    (c_v, history): (f64, SVector<f64, M>),
    constant: Option<&SVector<f64, M>>,
    max_iterations: usize,
) -> Option<()> {
    let trig = Trig::of(&x.q_a);
    for _ in 0..max_iterations {
        x.v_m = x.q_m * c_v + history;
        let (r, slopes) = match constant {
            Some(slopes) => (robot.newton_residual(x, a_a, z, &trig).0, *slopes),
            None => {
                let system = robot.newton_system(x, a_a, c_v, 0.0, z, &trig);
                (system.r, system.motor_slopes)
            }
        };
        let r = SVector::<f64, M>::from_fn(|j, _| r[roles.motor_dof[j]]);
        let delta = r.component_div(&slopes);
        if !flexdae_model::all_finite(&delta) {
            return None;
        }
        x.q_m -= delta;
        if R::INFO.linear_gearboxes || delta.amax() <= 8.0 * f64::EPSILON * x.q_m.amax().max(1.0) {
            break;
        }
    }
    x.v_m = x.q_m * c_v + history;
    Some(())
}

/// Motor positions from the actuated rows, sample by sample (a stable first-order
/// recurrence through the gearbox dampers), then the torques.
fn complete<R: Model<N, M>, const N: usize, const M: usize>(
    horizon: &Horizon<'_, R, N, M>,
    q: &Positions<N>,
    first: &State<N, M>,
    (t0, pre, post): (f64, f64, f64),
    (unstable_rates, damped_zeros): (Vec<f64>, Vec<f64>),
    Convergence { iterations, last_step }: Convergence,
) -> Result<NoncausalSolution<N, M>, NoncausalError> {
    let (robot, h, depth) = (horizon.robot, horizon.h, horizon.history());
    let alpha = &horizon.alpha;
    let c_v = alpha[0] / h;
    let constant_slopes = constant_motor_slopes(robot, first, c_v);
    let mut q_m = vec![first.q_m; q.q.len()];
    let mut v_m = vec![SVector::<f64, M>::zeros(); q.q.len()];
    let mut solution = NoncausalSolution {
        t: vec![t0],
        u: vec![robot.motor_torque(first, &SVector::zeros())],
        states: vec![*first],
        pre_actuation: pre,
        post_actuation: post,
        unstable_rates,
        damped_zeros,
        iterations,
        last_step,
        max_constraint_residual: 0.0,
    };
    for n in depth..q.q.len() {
        let (mut x, a) = horizon.motion(q, n);
        let history_m: SVector<f64, M> = (1..alpha.len()).fold(SVector::zeros(), |s, i| s + q_m[n - i] * alpha[i]) / h;
        x.q_m = q_m[n - 1];
        motor_positions(robot, &horizon.roles, &mut x, &a, &horizon.z[n], (c_v, history_m), constant_slopes.as_ref(), MOTOR_ITERATIONS)
            .ok_or(NoncausalError::NotFinite { iterations })?;
        q_m[n] = x.q_m;
        v_m[n] = x.v_m;
        let a_m = (1..alpha.len()).fold(x.v_m * alpha[0], |s, i| s + v_m[n - i] * alpha[i]) / h;
        let error = (robot.output(&x.q_a) - horizon.z[n]).amax();
        solution.max_constraint_residual = solution.max_constraint_residual.max(error);
        solution.t.push(t0 + (n + 1 - depth) as f64 * h);
        solution.u.push(robot.motor_torque(&x, &a_m));
        solution.states.push(x);
    }
    Ok(solution)
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexdae_spatial3r::Spatial3r;

    /// Rest states every 16 samples of 0.5 ms: the tool 1 mm further each,
    /// every motor 1 mrad, and motor `spike.0` `spike.1` times that into the
    /// rest state 10.
    fn rests(spike: (usize, f64)) -> Vec<(usize, SVector<f64, 8>, SVector<f64, 3>)> {
        let roles = RowRoles::<8, 3>::of::<Spatial3r>().unwrap();
        let mut q = SVector::<f64, 8>::zeros();
        (0..20)
            .map(|k| {
                if k > 0 {
                    for (motor, &dof) in roles.motor_dof.iter().enumerate() {
                        q[dof] += if motor == spike.0 && k == 10 { 1e-3 * spike.1 } else { 1e-3 };
                    }
                }
                (16 * k, q, SVector::<f64, 3>::new(1e-3 * k as f64, 0.0, 0.0))
            })
            .collect()
    }

    #[test]
    fn a_motor_far_faster_for_the_tools_motion_than_elsewhere_is_named_where_it_is_fastest() {
        let roles = RowRoles::<8, 3>::of::<Spatial3r>().unwrap();
        let Some((n, PathCause::FastMotion { motor, speed, ratio })) = fastest_motion(&rests((1, 30.0)), 0.0005, &roles) else {
            panic!("no fast motion found")
        };
        assert_eq!((n, motor), (160, 1));
        assert!((ratio - 30.0).abs() < 1e-9 && (speed - 30e-3 / 0.008).abs() < 1e-9, "ratio {ratio}, speed {speed}");
        // five times as fast is a path, not a singular configuration
        assert_eq!(fastest_motion(&rests((1, 5.0)), 0.0005, &roles), None);
    }

    #[test]
    fn a_motor_that_mostly_rests_is_not_taken_for_a_fast_one() {
        let roles = RowRoles::<8, 3>::of::<Spatial3r>().unwrap();
        let mut rests = rests((0, 1.0));
        let dof = roles.motor_dof[2];
        for (k, rest) in rests.iter_mut().enumerate() {
            rest.1[dof] = if k >= 15 { 0.05 } else { 0.0 };
        }
        assert_eq!(fastest_motion(&rests, 0.0005, &roles), None);
    }
}
