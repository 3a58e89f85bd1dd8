//! `flexdae ffw`: the feedforward of a sampled reference, CSV in and out.

use crate::robot::resolve;
use flexdae_inversion::{
    A_STABLE_ORDER, NoncausalError, NoncausalOptions, PreviewRun, PreviewRunError, SampledReference, default_order, order_grows_modes, resolved_order,
    run_preview, solve_noncausal_falling_back,
};
use flexdae_model::{Model, State};
use flexdae_robots::RobotVisitor;
use flexdae_sim::analysis::{ZeroDynamicsError, decoupling, frequency_hz, lost_directions, zero_dynamics};
use flexdae_sim::reference::{Reference, read_reference};
use flexdae_sim::smoothness::{rough_samples, roughest_near};
use flexdae_solver::{Options, RowRoles, Solution, Startup, StepError, TrajectoryError, initial_state_at_rest, solve_trajectory};
use flexdae_spec::MotorLimits;
use nalgebra::SVector;
use std::fmt::Write as _;
use std::path::Path;

fn solution_csv<const N: usize, const M: usize>(t: &[f64], u: &[SVector<f64, M>], states: &[State<N, M>]) -> String {
    let mut s = String::from("t");
    for (prefix, count) in [("u", M), ("qa", N), ("qm", M), ("va", N), ("vm", M)] {
        for i in 1..=count {
            let _ = write!(s, ",{prefix}{i}");
        }
    }
    s.push('\n');
    for (k, x) in states.iter().enumerate() {
        let _ = write!(s, "{}", t[k]);
        for v in u[k].iter().chain(x.q_a.iter()).chain(x.q_m.iter()).chain(x.v_a.iter()).chain(x.v_m.iter()) {
            let _ = write!(s, ",{v}");
        }
        s.push('\n');
    }
    s
}

/// Write the output CSV (the error names the file), and give the peak
/// torque and where the feedforward exceeds the spec's motor limits.
fn write_solution<const N: usize, const M: usize>(
    request: &Request<'_>,
    reference: &ReferenceSamples<'_, M>,
    t: &[f64],
    u: &[SVector<f64, M>],
    states: &[State<N, M>],
) -> Result<String, String> {
    std::fs::write(request.out, solution_csv(t, u, states)).map_err(|e| format!("{}: {e}", request.out.display()))?;
    Ok(peak_torque(t, u, reference) + &limit_warnings(&request.limits, t, u, states))
}

/// The reference's samples as the solvers take them (offsets from
/// `--reference-origin`, or absolute), which outputs are angles, the time
/// of the first sample and the sample time.
struct ReferenceSamples<'a, const M: usize> {
    z: &'a [SVector<f64, M>],
    angle_output: [bool; M],
    t0: f64,
    h: f64,
}

/// How many times its output's typical a fourth difference of the
/// reference must be for the peak torque to be said to follow it: the
/// paper's circle (its snap jumps) reaches 3 (`smoothness` tests), steps in
/// the jerk on a 15-DOF arm's circle 20 to 48 (and 2.4e6 N m).
const STANDS_OUT: f64 = 10.0;

/// Samples around the peak torque's time searched: the BDF stencil's reach
/// at order 4.
const PEAK_REACH: usize = 8;

/// The largest torque of any motor, which one and when: exact tracking can
/// ask for a torque no motor has (1.35e6 N m at BDF 2 on one of industrial6's
/// random circles, while the tool met the path; see the README); and the
/// reference's sample near it that stands out, if one does.
fn peak_torque<const M: usize>(t: &[f64], u: &[SVector<f64, M>], reference: &ReferenceSamples<'_, M>) -> String {
    let peak =
        u.iter().enumerate().flat_map(|(k, u)| u.iter().enumerate().map(move |(j, v)| (v.abs(), j, k))).fold((0.0, 0, 0), |a, b| if b.0 > a.0 { b } else { a });
    match peak {
        (value, j, k) if value > 0.0 => format!("; peak torque {value:.4e} N m (motor {}, t = {:.4} s)", j + 1, t[k]) + &reference.standing_out_near(t[k]),
        _ => String::new(),
    }
}

impl<const M: usize> ReferenceSamples<'_, M> {
    /// Where the reference's fourth difference stands out within
    /// [`PEAK_REACH`] samples of time `t`, as a note (empty if nowhere).
    fn standing_out_near(&self, t: f64) -> String {
        let at = ((t - self.t0) / self.h).round();
        if self.z.is_empty() || !(-(PEAK_REACH as f64)..=(self.z.len() - 1 + PEAK_REACH) as f64).contains(&at) {
            return String::new();
        }
        let index = at.clamp(0.0, (self.z.len() - 1) as f64) as usize;
        match roughest_near(self.z, &self.angle_output, index, PEAK_REACH) {
            Some(r) if r.fourth_difference > STANDS_OUT * r.typical => format!(
                ", where the reference's fourth difference stands out: z{} at t = {:.4} s, {:.0} times its typical (a step in its jerk \
                 or a kink in its acceleration, whose exact inverse is an impulse; a reference smooth to its fourth derivative lowers the peak)",
                r.output + 1,
                self.t0 + r.index as f64 * self.h,
                r.fourth_difference / r.typical
            ),
            _ => String::new(),
        }
    }
}

/// One warning line per motor and limit exceeded: how many samples, from
/// when to when, and the worst value.
fn limit_warnings<const N: usize, const M: usize>(limits: &[MotorLimits], t: &[f64], u: &[SVector<f64, M>], states: &[State<N, M>]) -> String {
    let mut text = String::new();
    for (j, limit) in limits.iter().enumerate().take(M) {
        let checks = [
            ("torque", "N m", limit.torque, u.iter().map(|u| u[j]).collect::<Vec<_>>()),
            ("speed", "rad/s", limit.speed, states.iter().map(|x| x.v_m[j]).collect()),
        ];
        for (what, unit, bound, values) in checks {
            let Some(bound) = bound else { continue };
            let over: Vec<usize> = (0..values.len()).filter(|&k| values[k].abs() > bound).collect();
            let (Some(&first), Some(&last)) = (over.first(), over.last()) else { continue };
            let worst = over.iter().copied().fold(first, |w, k| if values[k].abs() > values[w].abs() { k } else { w });
            let _ = write!(
                text,
                "\nwarning: motor {} {what} exceeds its limit of {bound} {unit} at {} samples from t = {:.6} s to {:.6} s (worst {:.4e} {unit} at t = {:.6} s)",
                j + 1,
                over.len(),
                t[first],
                t[last],
                values[worst],
                t[worst]
            );
        }
    }
    text
}

/// What `flexdae ffw` was asked.
#[derive(Clone)]
pub struct Request<'a> {
    pub spec: &'a Path,
    pub reference: &'a Path,
    pub h: f64,
    /// BDF order; `None`: 1 for the causal solve, [`stable_inversion_order`]'s otherwise.
    pub order: Option<usize>,
    pub startup: Startup,
    pub guess: Option<Vec<f64>>,
    pub out: &'a Path,
    pub tolerance: f64,
    /// Stable inversion over the whole path instead of the causal steps.
    pub noncausal: Option<NoncausalOptions>,
    /// The preview solver instead, with this look-ahead (s; `None`: its own choice).
    pub preview: Option<Option<f64>>,
    /// Solve a reference that [`rough_samples`] finds rough.
    pub allow_rough: bool,
    /// Each motor's limits, from the spec ([`run`] fills them in).
    pub limits: Vec<MotorLimits>,
    /// A parameter file whose values replace the spec's.
    pub parameters: Option<&'a Path>,
    /// The reference's rows are offsets from this output (`None`: absolute).
    pub reference_origin: Option<Vec<f64>>,
}

struct Solve<'a> {
    request: &'a Request<'a>,
    reference: Reference,
}

/// The rest state at `z0`: from the given guess, or the first of a few fixed
/// guesses that converges (the zero configuration is often singular), with a
/// note naming the branch taken and any others those guesses reach.
pub fn rest_state<const N: usize, const M: usize, R: Model<N, M>>(
    robot: &R,
    z0: &SVector<f64, M>,
    guess: &Option<Vec<f64>>,
) -> Result<(State<N, M>, String), String> {
    if let Some(g) = guess {
        if g.len() != N {
            return Err(format!("--initial-configuration: {} values for {N} arm DOFs", g.len()));
        }
        let x = initial_state_at_rest(robot, z0, &SVector::from_column_slice(g)).map_err(|e| format!("initial state: {e}"))?;
        return Ok((x, String::new()));
    }
    let mut branches: Vec<State<N, M>> = Vec::new();
    let mut last = String::new();
    for value in [0.0, 0.3, -0.3, 0.8, -0.8] {
        let g = SVector::<f64, N>::from_fn(|i, _| if i % 2 == 0 { value } else { -value });
        match initial_state_at_rest(robot, z0, &g) {
            Ok(x) if branches.iter().all(|b| (b.q_a - x.q_a).amax() > SAME_BRANCH) => branches.push(x),
            Ok(_) => {}
            Err(e) => last = e.to_string(),
        }
    }
    let Some(first) = branches.first().copied() else {
        return Err(format!("initial state: {last}; give --initial-configuration near the start"));
    };
    let listed = |x: &State<N, M>| format!("[{}]", x.q_a.iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>().join(", "));
    let others: Vec<String> = branches[1..].iter().map(listed).collect();
    let note = if others.is_empty() {
        format!("rest state at the start (no --initial-configuration): q_a = {}; ", listed(&first))
    } else {
        format!(
            "rest state at the start (no --initial-configuration): q_a = {}, one of {} branches found (the others: {}), \
             give --initial-configuration to choose; ",
            listed(&first),
            branches.len(),
            others.join(", ")
        )
    };
    Ok((first, note))
}

/// The origin a reference's rows are offsets from, given as `values` (one
/// per output of `outputs`; `None`: zero, the rows absolute) under the
/// option `name`.
pub fn reference_origin<const M: usize>(values: Option<&[f64]>, outputs: &[&str], name: &str) -> Result<SVector<f64, M>, String> {
    match values {
        None => Ok(SVector::zeros()),
        Some(values) if values.len() != M => Err(format!("{name}: {} values for the {M} outputs {}", values.len(), outputs.join(" "))),
        Some(values) if !values.iter().all(|v| v.is_finite()) => Err(format!("{name}: every value must be a finite number")),
        Some(values) => Ok(SVector::from_column_slice(values)),
    }
}

/// Rest states closer than this (rad or m, every DOF) are the same branch.
const SAME_BRANCH: f64 = 1e-6;

impl RobotVisitor for Solve<'_> {
    type Output = Result<String, String>;

    fn visit<const N: usize, const M: usize, R: Model<N, M>>(self, robot: R) -> Self::Output {
        let request = self.request;
        let z: Vec<SVector<f64, M>> = self.reference.z.iter().map(|v| SVector::from_column_slice(v)).collect();
        if !request.allow_rough {
            let angle_output = RowRoles::of::<R>().map_or([false; M], |roles| roles.angle_output);
            check_smoothness(&z, &angle_output, &self.reference.t, request.reference)?;
        }
        let origin = reference_origin(request.reference_origin.as_deref(), R::INFO.outputs, "--reference-origin")?;
        let samples = SampledReference { origin, offsets: &z };
        let (x0, mut branch) = rest_state(&robot, &(origin + z[0]), &request.guess)?;
        match check_decoupling(&robot, &x0, request.reference).map_err(|e| branch.clone() + &e)? {
            // stable inversion solves the DAE as it is, at its higher index: said, not refused
            Some(why) if request.noncausal.is_some() || request.preview.is_some() => {
                branch += &format!("{why}; stable inversion solves the DAE at its higher index all the same: check the result\n");
            }
            Some(why) => return Err(branch + &why),
            None => {}
        }
        solve(&robot, request, &self.reference, samples, &x0).map(|s| branch.clone() + &s).map_err(|e| branch + &e)
    }
}

/// The feedforward of the samples `z` (as read: absolute, or offsets from an
/// origin) from the rest state `x0`: stable inversion if asked for, else causal.
fn solve<const N: usize, const M: usize, R: Model<N, M>>(
    robot: &R,
    request: &Request<'_>,
    reference: &Reference,
    z: SampledReference<'_, M>,
    x0: &State<N, M>,
) -> Result<String, String> {
    let angle_output = RowRoles::of::<R>().map_or([false; M], |roles| roles.angle_output);
    let samples = ReferenceSamples { z: z.offsets, angle_output, t0: reference.t[0], h: request.h };
    if request.noncausal.is_some() || request.preview.is_some() {
        let (order, note) = stable_inversion_order(robot, request, x0)?;
        let summary = match (&request.noncausal, request.preview) {
            (Some(options), _) => noncausal(robot, (request, &samples), order, z, x0, options),
            (None, look_ahead) => preview(robot, (request, &samples), order, z, x0, look_ahead.flatten()),
        };
        // the order's note goes with a failure too, after the file: the failure is that order's
        let file = format!("{}: ", request.reference.display());
        return summary.map(|s| note.clone() + &s).map_err(|e| match e.strip_prefix(&file) {
            Some(why) => format!("{file}{note}{why}"),
            None => e,
        });
    }
    if let Some(why) = not_minimum_phase(robot, x0) {
        return Err(format!("{}: {why}: use --noncausal (the whole path, offline) or --preview (the controller's solver)", request.reference.display()));
    }
    if let Some(why) = order_grows_modes(robot, request.h, request.order.unwrap_or(1), x0) {
        return Err(format!("{}: {why}", request.reference.display()));
    }
    // the rest state names the frame: only the moves between samples enter the steps
    causal(robot, (request, &samples), x0)
}

/// Why no causal feedforward exists from the rest state `x0`: its unstable
/// zero-dynamics pole, if it has one.
pub fn not_minimum_phase<const N: usize, const M: usize, R: Model<N, M>>(robot: &R, x0: &State<N, M>) -> Option<String> {
    let poles = zero_dynamics(robot, x0, &SVector::zeros()).ok()?;
    let pole = poles.first().filter(|p| p.re > 0.0)?;
    Some(format!(
        "the robot is not minimum phase at the start (zero-dynamics pole at {:+.1} 1/s, {:.1} Hz), so no causal feedforward exists",
        pole.re,
        frequency_hz(pole)
    ))
}

/// A failure of [`solve_noncausal_falling_back`] at `order` on the reference
/// `z` (sampled at `h`) as a message. For a window that failed (singular,
/// not converged, not finite) on a path that passes near a singular
/// decoupling, where it is and how near ([`closest_to_singular_decoupling`]);
/// for a singular one on a robot whose internal dynamics at the start are
/// degenerate (no inertia along some internal motion), that motion; and,
/// where the solve did not fall back to BDF 2 itself, BDF 2 to try.
pub fn noncausal_failure<const N: usize, const M: usize, R: Model<N, M>>(
    robot: &R,
    x0: &State<N, M>,
    (z, h): (&[SVector<f64, M>], f64),
    (order, may_fall_back): (usize, bool),
    error: &NoncausalError,
) -> String {
    let mut message = format!("noncausal: {error}");
    let window_failed = matches!(error, NoncausalError::Singular { .. } | NoncausalError::NotConverged { .. } | NoncausalError::NotFinite { .. });
    if window_failed && let (Some(start), Some((t, smallest))) = (decoupling(robot, x0), closest_to_singular_decoupling(robot, x0, z, h)) {
        let at_start = start.unscaled_singular_values.last().copied().unwrap_or(0.0);
        if smallest < NEAR_SINGULAR_DECOUPLING * at_start {
            let _ = write!(
                message,
                "; the path passes near a singular decoupling at t = {t:.4} s (smallest singular value {smallest:.1e}, \
                 {at_start:.1e} at the start): near there the motors barely steer some output direction"
            );
        }
    }
    if matches!(error, NoncausalError::Singular { .. })
        && let Err(why @ ZeroDynamicsError::RelativeDegree { .. }) = zero_dynamics(robot, x0, &SVector::zeros())
    {
        let _ = write!(message, "; at the start {why}");
        if order > A_STABLE_ORDER && !may_fall_back {
            let _ = write!(message, " (try BDF 2: on such a robot BDF {order}'s window can be singular where BDF 2's is not)");
        }
    }
    message
}

/// A path's smallest decoupling singular value counts as near singular
/// below this share of the start's (in the same units at both, so the
/// ratio needs no scaling). An imported Panda whose window failed: 2.5e-4
/// along the path against 8.2e-3 at the start; spatial3r's elbow move of
/// `tests/varying_zero_dynamics.rs`: 3.7e-5 against 5.3e-3.
const NEAR_SINGULAR_DECOUPLING: f64 = 0.1;

/// Samples between the rest states of [`closest_to_singular_decoupling`].
const DECOUPLING_STRIDE: usize = 16;

/// Where the decoupling matrix ([`decoupling`], unscaled) of the reference
/// `z` (sampled at `h`; at rest every [`DECOUPLING_STRIDE`] samples, each
/// rest state solved from the one before, from `x0`) comes closest to
/// singular: the time and its smallest singular value. (The scaled matrix,
/// whose rank decides invertibility, can stay well conditioned where one
/// motor's reach to the tool fades: 0.21 against 0.59 at the start on that
/// elbow move.)
pub fn closest_to_singular_decoupling<const N: usize, const M: usize, R: Model<N, M>>(
    robot: &R,
    x0: &State<N, M>,
    z: &[SVector<f64, M>],
    h: f64,
) -> Option<(f64, f64)> {
    let mut q = x0.q_a;
    let mut closest: Option<(f64, f64)> = None;
    for k in (0..z.len()).step_by(DECOUPLING_STRIDE) {
        let Ok(x) = initial_state_at_rest(robot, &z[k], &q) else { continue };
        q = x.q_a;
        let Some(smallest) = decoupling(robot, &x).and_then(|d| d.unscaled_singular_values.last().copied()) else { continue };
        if closest.is_none_or(|(_, s)| smallest < s) {
            closest = Some((k as f64 * h, smallest));
        }
    }
    closest
}

/// A failed step of [`run_preview`] on the reference `z` (sampled at `h`)
/// as a message: the `error`, and the unstable zero-dynamics poles at the
/// start `x0` and at rest at the newest reference sample the failed step was
/// given (`P` samples ahead of the last one solved, of `partial`): the
/// preview solver pins as many unstable roots over its look-ahead as the
/// start has.
pub fn preview_failure<const N: usize, const M: usize, R: Model<N, M>>(
    robot: &R,
    x0: &State<N, M>,
    (z, h): (&[SVector<f64, M>], f64),
    partial: &PreviewRun<N, M>,
    error: &StepError,
) -> String {
    let unstable = |x: &State<N, M>| {
        let poles = zero_dynamics(robot, x, &SVector::zeros()).ok()?;
        let listed: Vec<String> = poles
            .iter()
            .filter(|p| p.re > 0.0 && p.im >= 0.0)
            .map(|p| if p.im > 1e-9 * p.norm() { format!("{:+.1}+-{:.1}i", p.re, p.im) } else { format!("{:+.1}", p.re) })
            .collect();
        Some(listed.join(", "))
    };
    let (Some(last), Some(t)) = (partial.states.last(), partial.t.last()) else { return format!("preview: {error}") };
    // the failed step's sample is one past the last solved, and it was given the reference P further on
    let newest = ((t / h).round() + 1.0 + partial.preview as f64).clamp(0.0, (z.len() - 1) as f64) as usize;
    let ahead = initial_state_at_rest(robot, &z[newest], &last.q_a).ok();
    match (unstable(x0), ahead.as_ref().and_then(unstable)) {
        (Some(start), Some(there)) => format!(
            "preview: {error}; its look-ahead of {} samples pins as many unstable roots as the start has: unstable zero-dynamics \
             poles [{start}] 1/s at the start, [{there}] 1/s at rest at the newest reference sample it was given (t = {:.4} s)",
            partial.preview,
            newest as f64 * h
        ),
        _ => format!("preview: {error}"),
    }
}

/// The causal feedforward, step by step from `t0`.
fn causal<const N: usize, const M: usize, R: Model<N, M>>(
    robot: &R,
    (request, reference): (&Request<'_>, &ReferenceSamples<'_, M>),
    x0: &State<N, M>,
) -> Result<String, String> {
    let mut options = Options { startup: request.startup, ..Options::default() };
    options.newton.tolerance = request.tolerance;
    let result = solve_trajectory(robot.clone(), request.h, request.order.unwrap_or(1), *x0, reference.t0, reference.z, options);
    let write = |solution: &Solution<N, M>| write_solution(request, reference, &solution.t, &solution.u, &solution.states);
    match result {
        Ok(solution) => {
            let warnings = write(&solution)?;
            let iterations: usize = solution.iterations.iter().sum();
            Ok(format!(
                "{} samples, {:.2} Newton iterations per step, written to {}{warnings}",
                solution.t.len(),
                iterations as f64 / (solution.t.len() - 1) as f64,
                request.out.display()
            ))
        }
        Err(TrajectoryError::Setup(e)) => Err(e.to_string()),
        Err(TrajectoryError::Step { partial, error }) => {
            write(&partial)?;
            Err(format!(
                "{}: {error} (the {} samples before it are in {}){}",
                request.reference.display(),
                partial.t.len(),
                request.out.display(),
                zero_dynamics_note(robot, &partial.states, request.h)
            ))
        }
    }
}

/// Refuse a reference with a jump or kink ([`roughness`]).
fn check_smoothness<const M: usize>(z: &[SVector<f64, M>], angle_output: &[bool; M], t: &[f64], reference: &Path) -> Result<(), String> {
    let line = |k: usize| format!("line {}", k + 2);
    roughness(z, angle_output, t, line, "pass --allow-rough").map_or(Ok(()), |why| Err(format!("{}: {why}", reference.display())))
}

/// Where the reference `z` (at times `t`) jumps or kinks: the samples where
/// its fourth difference stands out ([`rough_samples`]; `angle_output`: the
/// angles, taken the short way round), the worst five, each named by
/// `row(index)`, as a message that ends in `how_to_go_on`. `None` for a
/// smooth reference.
pub fn roughness<const M: usize>(
    z: &[SVector<f64, M>],
    angle_output: &[bool; M],
    t: &[f64],
    row: impl Fn(usize) -> String,
    how_to_go_on: &str,
) -> Option<String> {
    let rough = rough_samples(z, angle_output);
    if rough.is_empty() {
        return None;
    }
    let lines: Vec<String> = rough
        .iter()
        .take(5)
        .map(|r| {
            format!(
                "  {} (t = {:.6} s): z{} has a fourth difference of {:.3e}, {:.1e} times the path's typical {:.3e}",
                row(r.index),
                t[r.index],
                r.output + 1,
                r.fourth_difference,
                r.fourth_difference / r.typical,
                r.typical
            )
        })
        .collect();
    Some(format!(
        "the reference jumps or kinks at {} samples; the feedforward differentiates it four times, so the torque there \
         would be meaningless (smooth the path, or {how_to_go_on}):\n{}",
        rough.len(),
        lines.join("\n")
    ))
}

/// A robot whose motors cannot reach every output direction at the start
/// (rank-deficient decoupling), as a message: no index-3 inverse exists, and
/// the causal step's Newton would only fail later. The window of stable
/// inversion solves the DAE at its higher index: on a 14-DOF arm with
/// elastic wrist rotations (tried, not in the repository; scaled singular
/// value 2.8e-13 at the start) BDF 2's window converged in 8 iterations, and
/// `demo-industrial`'s closed loop tracked within 0.0012 mm. `Err` if the arm
/// inertia is singular.
fn check_decoupling<const N: usize, const M: usize, R: Model<N, M>>(robot: &R, x0: &State<N, M>, reference: &Path) -> Result<Option<String>, String> {
    match decoupling(robot, x0) {
        Some(d) if d.rank < M => Ok(Some(format!(
            "{}: at the start the decoupling matrix dGamma/dq_a M_a^-1 B has rank {} of {M} (scaled singular values {:?}): \
             the motors cannot steer the output direction(s) {}, so the output cannot be inverted as an index-3 DAE \
             (elastic DOFs behind the last motor, or a singular configuration)",
            reference.display(),
            d.rank,
            d.singular_values.iter().map(|s| format!("{s:.2e}")).collect::<Vec<_>>(),
            lost_directions(&d, R::INFO.outputs)
        ))),
        Some(_) => Ok(None),
        None => Err(format!("{}: the arm inertia matrix is singular at the start", reference.display())),
    }
}

/// The BDF order of stable inversion: the one asked for, or
/// [`default_order`]'s unless it makes a decaying internal mode grow at the
/// start (then 2), with a note saying why.
fn stable_inversion_order<const N: usize, const M: usize, R: Model<N, M>>(
    robot: &R,
    request: &Request<'_>,
    x0: &State<N, M>,
) -> Result<(usize, String), String> {
    if let Some(order) = request.order {
        return Ok((order, String::new()));
    }
    let (order, passed_over) = resolved_order(robot, request.h, default_order(request.h), x0).map_err(|e| format!("{}: {e}", request.reference.display()))?;
    Ok((order, passed_over.map_or_else(String::new, |e| format!("{e}; so BDF {order}: "))))
}

/// `flexdae ffw --noncausal`: the whole window at once.
fn noncausal<const N: usize, const M: usize, R: Model<N, M>>(
    robot: &R,
    (request, reference): (&Request<'_>, &ReferenceSamples<'_, M>),
    order: usize,
    z: SampledReference<'_, M>,
    x0: &State<N, M>,
    options: &NoncausalOptions,
) -> Result<String, String> {
    let started = std::time::Instant::now();
    // on a terminal, each Newton iteration over the window as it ends
    let terminal = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let mut progress = |iteration: usize, step: f64| {
        if terminal {
            eprint!("\rnoncausal: Newton iteration {iteration}, step {step:.1e}, {:.1} s ", started.elapsed().as_secs_f64());
        }
    };
    // an order chosen here may fall back to BDF 2 (and then a failure is BDF 2's)
    let may_fall_back = request.order.is_none();
    let solved = solve_noncausal_falling_back(robot, request.h, order, may_fall_back, z, &x0.q_a, options, &mut progress);
    if terminal {
        eprintln!();
    }
    let (solution, fell_back) = solved
        .map_err(|e| format!("{}: {}", request.reference.display(), noncausal_failure(robot, x0, (&z.outputs(), request.h), (order, may_fall_back), &e)))?;
    let note = fell_back.map_or_else(String::new, |(order, e)| format!("BDF {order}: {e}; so BDF {A_STABLE_ORDER}: "));
    let seconds = started.elapsed().as_secs_f64();
    let warnings = write_solution(request, reference, &solution.t, &solution.u, &solution.states)?;
    let rates: Vec<String> = solution.unstable_rates.iter().map(|r| format!("{r:.1}")).collect();
    let damped = if solution.damped_zeros.is_empty() {
        String::new()
    } else {
        let list: Vec<String> = solution.damped_zeros.iter().map(|r| format!("{r:+.0}")).collect();
        format!("; unstable zeros too fast for h, damped by the BDF: [{}] 1/s", list.join(", "))
    };
    Ok(format!(
        "{note}{} samples from t = {:.4} s (pre-actuation {:.4} s, post-actuation {:.4} s; unstable zero dynamics [{}] 1/s{damped}), {} Newton iterations over the window (last step {:.1e}) in {:.3} s, written to {}{warnings}",
        solution.t.len(),
        solution.t[0],
        solution.pre_actuation,
        solution.post_actuation,
        rates.join(", "),
        solution.iterations,
        solution.last_step,
        seconds,
        request.out.display()
    ))
}

/// `flexdae ffw --preview`: the controller's solver, one step per sample, from
/// `-P h` (at rest) to `P h` past the reference's end, each step timed.
fn preview<const N: usize, const M: usize, R: Model<N, M>>(
    robot: &R,
    (request, reference): (&Request<'_>, &ReferenceSamples<'_, M>),
    order: usize,
    z: SampledReference<'_, M>,
    x0: &State<N, M>,
    look_ahead: Option<f64>,
) -> Result<String, String> {
    let h = request.h;
    let samples = match look_ahead {
        Some(s) if s.is_finite() && s >= 0.0 => Some((s / h).round() as usize),
        Some(s) => return Err(format!("--preview-time must be a number >= 0 (got {s})")),
        None => None,
    };
    // the rest state names the frame: only the moves between samples enter the steps
    let run = match run_preview(robot, h, order, z.offsets, x0, samples) {
        Ok(run) => run,
        Err(PreviewRunError::Setup(e)) => return Err(e.to_string()),
        Err(PreviewRunError::Step { partial, error }) => {
            write_solution(request, reference, &partial.t, &partial.u, &partial.states)?;
            return Err(format!(
                "{}: {} (the {} samples before it are in {}); where the internal dynamics change much along the path (an \
                 unstable zero moving towards the imaginary axis) the preview solver can fail: --noncausal solves the whole path",
                request.reference.display(),
                preview_failure(robot, x0, (&z.outputs(), h), &partial, &error),
                partial.t.len(),
                request.out.display()
            ));
        }
    };
    let PreviewRun { preview: p, t, u, states, step_seconds: mut times, unbalanced_deflection } = run;
    let t0 = t[0];
    let warnings = write_solution(request, reference, &t, &u, &states)?;
    times.sort_by(f64::total_cmp);
    let quantile = |q: f64| times[((times.len() - 1) as f64 * q).round() as usize] * 1e6;
    let angle_output = RowRoles::<N, M>::of::<R>().map_or([false; M], |roles| roles.angle_output);
    let (deflection, deflection_warning) = deflection_note(&t, &unbalanced_deflection, &angle_output);
    Ok(format!(
        "{} samples from t = {t0:.4} s (preview {p} samples, {:.4} s), step time median {:.1} us, p99 {:.1} us, max {:.1} us, written to {}{deflection}{warnings}{deflection_warning}",
        t.len(),
        p as f64 * h,
        quantile(0.5),
        quantile(0.99),
        quantile(1.0),
        request.out.display(),
    ))
}

/// A preview whose unbalanced elastic forces would deflect the tool
/// statically by more than this (m or rad) is warned about: the closed-loop
/// path error was 0.9 to 4.3 times that deflection (spatial3r's 20 mm move,
/// industrial6's random circles, where the noncausal solve tracked to
/// 0.003 mm).
const PREVIEW_DEFLECTION_WARNING: f64 = 5e-5;

/// What the preview's unbalanced elastic forces say of its accuracy
/// ([`flexdae_inversion::preview::PreviewSample::unbalanced_deflection`]):
/// the largest static deflection of the tool's position (mm) and
/// orientation (mrad) outputs and when, and a warning line above
/// [`PREVIEW_DEFLECTION_WARNING`] (empty below).
fn deflection_note<const M: usize>(t: &[f64], deflections: &[Option<SVector<f64, M>>], angle_output: &[bool; M]) -> (String, String) {
    let largest_of = |angles: bool| {
        let outputs = |d: &SVector<f64, M>| (0..M).filter(|&i| angle_output[i] == angles).map(|i| d[i].abs()).fold(0.0, f64::max);
        deflections.iter().enumerate().filter_map(|(k, d)| Some((outputs(d.as_ref()?), t[k]))).fold((0.0, t[0]), |a, b| if b.0 > a.0 { b } else { a })
    };
    if deflections.iter().any(Option::is_none) {
        return ("; the arm's stiffness at rest is singular, so the preview's accuracy is not estimated".into(), String::new());
    }
    let ((position, t_position), (angle, t_angle)) = (largest_of(false), largest_of(true));
    let mut note = format!("; its unbalanced elastic forces would deflect the tool statically by up to {:.4} mm (t = {t_position:.4} s)", position * 1e3);
    if angle_output.contains(&true) {
        let _ = write!(note, " and {:.4} mrad (t = {t_angle:.4} s)", angle * 1e3);
    }
    note.push_str(": expect a path error of up to about that");
    let largest = position.max(angle);
    if largest <= PREVIEW_DEFLECTION_WARNING {
        return (note, String::new());
    }
    let warning = format!(
        "\nwarning: the preview may miss the path by up to about {:.4} mm or mrad (its unbalanced elastic forces' static \
         deflection is above {:.2}): its look-ahead falls short on this path; --noncausal solves the whole path exactly",
        largest * 1e3,
        PREVIEW_DEFLECTION_WARNING * 1e3
    );
    (note, warning)
}

/// Why a run may have failed, from the zero dynamics at its last solved
/// state (accelerations from its last two samples): empty when they are stable.
fn zero_dynamics_note<const N: usize, const M: usize, R: Model<N, M>>(robot: &R, states: &[State<N, M>], h: f64) -> String {
    let Some(last) = states.last() else { return String::new() };
    let a_a = match states {
        [.., before, last] => (last.v_a - before.v_a) / h,
        _ => SVector::zeros(),
    };
    match zero_dynamics(robot, last, &a_a) {
        Ok(poles) => match poles.first() {
            Some(p) if p.re > 0.0 => format!(
                "; the zero dynamics there are unstable (pole at {:+.4} 1/s, {:.1} Hz): the robot is not minimum phase on this path \
                 and has no causal feedforward (see flexdae zeros); use --noncausal or --preview",
                p.re,
                frequency_hz(p)
            ),
            _ => String::new(),
        },
        Err(e) => format!("; at the last solved sample {e}"),
    }
}

/// Run `flexdae ffw`.
pub fn run(request: &Request<'_>) -> Result<String, String> {
    let robot = resolve(request.spec)?.with_parameter_file(request.parameters)?;
    if !(request.h.is_finite() && request.h > 0.0) {
        return Err(format!("--h must be a positive number (got {})", request.h));
    }
    if let Some(order) = request.order.filter(|k| !(1..=flexdae_solver::bdf::MAX_ORDER).contains(k)) {
        return Err(format!("--order must be 1 to {} (got {order})", flexdae_solver::bdf::MAX_ORDER));
    }
    if !(request.tolerance.is_finite() && request.tolerance >= 0.0) {
        return Err(format!("--tolerance must be a number >= 0 (got {})", request.tolerance));
    }
    let reference = read_reference(request.reference, robot.info, request.h)?;
    let request = &Request { limits: robot.spec.motor_limits(), ..request.clone() };
    robot.visit(Solve { request, reference })
}
