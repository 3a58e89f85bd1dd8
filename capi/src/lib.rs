//! The C ABI of the feedforward, generic over the robot: each robot's
//! library (`make c-lib ROBOT=<name>`, written by `flexdae-emit --c-api`)
//! exports these functions under its own names, with its sizes as
//! constants, and cbindgen writes its header.
//!
//! Two solvers sit behind a handle ([`Stepper`]): the causal feedforward
//! ([`create`]) and, for robots that are not minimum phase, the preview
//! solver ([`preview_create`]), which takes the reference a fixed number of
//! samples ahead. Stepping, querying, the error text and freeing are the
//! same calls for both.
//!
//! Every function returns a [`FlexdaeStatus`], writes its outputs through
//! pointers (checked for NULL), and catches panics at the boundary. Only the
//! create functions allocate (the handle); stepping, querying and the error
//! text do not.

pub mod status;

pub use flexdae_inversion::Preview;
use flexdae_inversion::{PreviewError, default_order, resolved_order};
use flexdae_model::{Model, State};
pub use flexdae_solver::Feedforward;
use flexdae_solver::zero_dynamics::zero_dynamics;
use flexdae_solver::{Options, StepError, initial_state_at_rest};
use nalgebra::SVector;
pub use status::FlexdaeStatus;
use status::FlexdaeStatus::*;
use std::ffi::c_char;
use std::fmt::Write as _;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Bytes kept of the last error's text.
const MESSAGE_BYTES: usize = 256;

/// A solved sample's time, torque and state, or why the step failed.
pub type StepResult<const N: usize, const M: usize> = Result<(f64, SVector<f64, M>, State<N, M>), StepError>;

/// What a C handle steps once per sample.
pub trait Stepper<const N: usize, const M: usize> {
    /// Solve the next sample from the reference `z` (the causal
    /// feedforward's next one, the preview solver's one its preview ahead):
    /// its time, torque and state; on failure nothing changes.
    fn advance(&mut self, z: &SVector<f64, M>) -> StepResult<N, M>;
    /// [`Stepper::advance`] for the reference's move `dz` into that sample.
    fn advance_by(&mut self, dz: &SVector<f64, M>) -> StepResult<N, M>;
}

impl<R: Model<N, M>, const N: usize, const M: usize> Stepper<N, M> for Feedforward<R, N, M> {
    fn advance(&mut self, z: &SVector<f64, M>) -> StepResult<N, M> {
        self.step(z).map(|s| (s.t, s.u, s.state))
    }

    fn advance_by(&mut self, dz: &SVector<f64, M>) -> StepResult<N, M> {
        self.step_by(dz).map(|s| (s.t, s.u, s.state))
    }
}

impl<R: Model<N, M>, const N: usize, const M: usize> Stepper<N, M> for Preview<R, N, M> {
    fn advance(&mut self, z: &SVector<f64, M>) -> StepResult<N, M> {
        self.step(z).map(|s| (s.t, s.u, s.state))
    }

    fn advance_by(&mut self, dz: &SVector<f64, M>) -> StepResult<N, M> {
        self.step_by(dz).map(|s| (s.t, s.u, s.state))
    }
}

/// A solver behind a C handle, its last solved sample and the text of its last error.
pub struct Handle<S, const N: usize, const M: usize> {
    solver: S,
    t: f64,
    last: State<N, M>,
    message: Message,
}

/// The causal feedforward's handle.
pub type CausalHandle<R, const N: usize, const M: usize> = Handle<Feedforward<R, N, M>, N, M>;
/// The preview solver's handle.
pub type PreviewHandle<R, const N: usize, const M: usize> = Handle<Preview<R, N, M>, N, M>;

impl<S, const N: usize, const M: usize> Handle<S, N, M> {
    /// A handle on the heap, at rest in `x0` at time 0, into `*out`.
    ///
    /// # Safety
    /// `out` is writable (checked non-NULL by the caller).
    unsafe fn publish(solver: S, x0: State<N, M>, out: *mut *mut Self) -> FlexdaeStatus {
        let handle = Box::new(Self { solver, t: 0.0, last: x0, message: Message { bytes: [0; MESSAGE_BYTES], len: 0 } });
        // SAFETY: the caller's contract
        unsafe { *out = Box::into_raw(handle) };
        FLEXDAE_OK
    }
}

/// A fixed buffer of text that formatting fills without allocating
/// (truncated at a character boundary).
struct Message {
    bytes: [u8; MESSAGE_BYTES],
    len: usize,
}

impl std::fmt::Write for Message {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        let room = MESSAGE_BYTES - 1 - self.len;
        let take = (0..=s.len().min(room)).rev().find(|&i| s.is_char_boundary(i)).unwrap_or(0);
        self.bytes[self.len..self.len + take].copy_from_slice(&s.as_bytes()[..take]);
        self.len += take;
        Ok(())
    }
}

impl Message {
    fn set(&mut self, what: impl std::fmt::Display) {
        self.len = 0;
        let _ = write!(self, "{what}");
    }
}

/// Run `body`, turning a panic into `FLEXDAE_PANIC`.
fn guarded(body: impl FnOnce() -> FlexdaeStatus) -> FlexdaeStatus {
    catch_unwind(AssertUnwindSafe(body)).unwrap_or(FLEXDAE_PANIC)
}

/// `count` values from `pointer`, all finite, or the status that says why not.
///
/// # Safety
/// `pointer` is NULL or points to `count` readable values.
unsafe fn read<const K: usize>(pointer: *const f64) -> Result<SVector<f64, K>, FlexdaeStatus> {
    if pointer.is_null() {
        return Err(FLEXDAE_NULL_ARGUMENT);
    }
    // SAFETY: the caller's contract
    let values = SVector::<f64, K>::from_column_slice(unsafe { std::slice::from_raw_parts(pointer, K) });
    if values.iter().all(|v| v.is_finite()) { Ok(values) } else { Err(FLEXDAE_INVALID_ARGUMENT) }
}

/// Write `values` to `pointer` unless it is NULL.
///
/// # Safety
/// `pointer` is NULL or points to `K` writable values.
unsafe fn write<const K: usize>(pointer: *mut f64, values: &SVector<f64, K>) {
    if !pointer.is_null() {
        // SAFETY: the caller's contract
        unsafe { std::slice::from_raw_parts_mut(pointer, K) }.copy_from_slice(values.as_slice());
    }
}

/// The spec's parameter values into `out` (`capacity` values of room).
///
/// # Safety
/// `out` is NULL or points to `capacity` writable values.
pub unsafe fn nominal_parameters<R: Model<N, M>, const N: usize, const M: usize>(out: *mut f64, capacity: usize) -> FlexdaeStatus {
    guarded(|| {
        let nominal = R::INFO.nominal_parameters;
        if out.is_null() {
            return FLEXDAE_NULL_ARGUMENT;
        }
        if capacity < nominal.len() {
            return FLEXDAE_BUFFER_TOO_SMALL;
        }
        // SAFETY: the caller's contract
        unsafe { std::slice::from_raw_parts_mut(out, nominal.len()) }.copy_from_slice(nominal);
        FLEXDAE_OK
    })
}

/// The name of parameter `index` (`rb3.mass`), NUL-terminated, into `buffer`
/// (`capacity` bytes of room).
///
/// # Safety
/// `buffer` is NULL or points to `capacity` writable bytes.
pub unsafe fn parameter_name<R: Model<N, M>, const N: usize, const M: usize>(index: usize, buffer: *mut c_char, capacity: usize) -> FlexdaeStatus {
    guarded(|| {
        let Some(name) = R::INFO.parameter_names.get(index) else { return FLEXDAE_INVALID_ARGUMENT };
        if buffer.is_null() {
            return FLEXDAE_NULL_ARGUMENT;
        }
        if capacity <= name.len() {
            return FLEXDAE_BUFFER_TOO_SMALL;
        }
        // SAFETY: the caller's contract
        let out = unsafe { std::slice::from_raw_parts_mut(buffer.cast::<u8>(), name.len() + 1) };
        out[..name.len()].copy_from_slice(name.as_bytes());
        out[name.len()] = 0;
        FLEXDAE_OK
    })
}

/// The robot with `parameters` (the spec's if NULL) and its rest state at
/// the reference `z0` on the branch of `guess`.
///
/// # Safety
/// As [`create`].
unsafe fn start<R: Model<N, M>, const N: usize, const M: usize>(
    parameters: *const f64,
    guess: *const f64,
    z0: *const f64,
) -> Result<(R, State<N, M>, SVector<f64, M>), FlexdaeStatus> {
    let robot = if parameters.is_null() {
        R::from_parameters(R::INFO.nominal_parameters)
    } else {
        // SAFETY: the caller's contract
        R::from_parameters(unsafe { std::slice::from_raw_parts(parameters, R::INFO.nominal_parameters.len()) })
    };
    let robot = robot.map_err(|_| FLEXDAE_INVALID_PARAMETERS)?;
    // SAFETY: the caller's contract
    let (guess, z0) = unsafe { (read::<N>(guess)?, read::<M>(z0)?) };
    let x0 = initial_state_at_rest(&robot, &z0, &guess).map_err(|_| FLEXDAE_NO_REST_STATE)?;
    Ok((robot, x0, z0))
}

/// A feedforward at rest at the reference `z0` (the rest state on the
/// branch of `guess`), sample time `h`, BDF order `order`, with the model's
/// `parameters` (or the spec's if NULL), into `*out`; refused for a robot
/// that is not minimum phase there.
///
/// # Safety
/// `parameters` is NULL or points to the model's number of parameters,
/// `guess` to `N` values, `z0` to `M`; `out` is NULL or writable.
pub unsafe fn create<R: Model<N, M>, const N: usize, const M: usize>(
    parameters: *const f64,
    h: f64,
    order: usize,
    guess: *const f64,
    z0: *const f64,
    out: *mut *mut CausalHandle<R, N, M>,
) -> FlexdaeStatus {
    guarded(|| {
        if out.is_null() {
            return FLEXDAE_NULL_ARGUMENT;
        }
        // SAFETY: the caller's contract
        let (robot, x0, z0) = match unsafe { start::<R, N, M>(parameters, guess, z0) } {
            Ok(started) => started,
            Err(status) => return status,
        };
        if zero_dynamics(&robot, &x0, &SVector::zeros()).is_ok_and(|poles| poles.iter().any(|p| p.re > 0.0)) {
            return FLEXDAE_NOT_MINIMUM_PHASE;
        }
        let Ok(feedforward) = Feedforward::new(robot, h, order, x0, 0.0, Options::default()) else { return FLEXDAE_INVALID_ARGUMENT };
        let feedforward = feedforward.with_start_reference(&z0);
        // SAFETY: checked non-NULL above
        unsafe { Handle::publish(feedforward, x0, out) }
    })
}

/// A preview solver at rest at the reference `z0` (the rest state on the
/// branch of `guess`), sample time `h`, BDF order `order` (0: 4, 3 below h =
/// 0.24 ms, or 2 where that would make a decaying internal mode grow or miss
/// an unstable zero: [`flexdae_inversion::default_order`]),
/// `preview` samples of look-ahead (negative: enough that the slowest
/// unstable internal mode decays by [`flexdae_inversion::PREVIEW_DECAY`],
/// 1e4, over them), with `parameters` (the spec's if NULL), into `*out`. Each step then takes the reference `preview` samples after the
/// sample it solves.
///
/// # Safety
/// As [`create`].
#[allow(clippy::too_many_arguments)] // the C signature: each argument distinct
pub unsafe fn preview_create<R: Model<N, M>, const N: usize, const M: usize>(
    parameters: *const f64,
    h: f64,
    order: usize,
    preview: i64,
    guess: *const f64,
    z0: *const f64,
    out: *mut *mut PreviewHandle<R, N, M>,
) -> FlexdaeStatus {
    guarded(|| {
        if out.is_null() {
            return FLEXDAE_NULL_ARGUMENT;
        }
        // SAFETY: the caller's contract
        let (robot, x0, z0) = match unsafe { start::<R, N, M>(parameters, guess, z0) } {
            Ok(started) => started,
            Err(status) => return status,
        };
        if !(h.is_finite() && h > 0.0) {
            return FLEXDAE_INVALID_ARGUMENT;
        }
        let order = match order {
            0 => match resolved_order(&robot, h, default_order(h), &x0) {
                Ok((order, _)) => order,
                Err(_) => return FLEXDAE_NO_STABLE_INVERSION,
            },
            k => k,
        };
        let samples = usize::try_from(preview).ok();
        match Preview::new(robot, h, order, x0, z0, 0.0, samples) {
            // SAFETY: checked non-NULL above
            Ok(solver) => unsafe { Handle::publish(solver, x0, out) },
            Err(PreviewError::Boundary(_)) => FLEXDAE_NO_STABLE_INVERSION,
            Err(_) => FLEXDAE_INVALID_ARGUMENT,
        }
    })
}

/// The preview solver's look-ahead, in samples, into `*samples`.
///
/// # Safety
/// `handle` is NULL or from [`preview_create`]; `samples` is NULL or writable.
pub unsafe fn preview_samples<R: Model<N, M>, const N: usize, const M: usize>(handle: *const PreviewHandle<R, N, M>, samples: *mut usize) -> FlexdaeStatus {
    guarded(|| {
        // SAFETY: the caller's contract
        let Some(handle) = (unsafe { handle.as_ref() }) else { return FLEXDAE_NULL_ARGUMENT };
        if samples.is_null() {
            return FLEXDAE_NULL_ARGUMENT;
        }
        // SAFETY: checked non-NULL above
        unsafe { *samples = handle.solver.preview() };
        FLEXDAE_OK
    })
}

/// The preview solver's own check of its last solved sample into
/// `deflection` (`M` values, m or rad): the tool's static deflection under the
/// elastic forces the step left unbalanced
/// ([`flexdae_inversion::preview::PreviewSample::unbalanced_deflection`]).
/// `FLEXDAE_NOT_AVAILABLE` where the arm's stiffness at rest is singular.
///
/// # Safety
/// `handle` is NULL or from [`preview_create`]; `deflection` is NULL or has
/// room for `M` values.
pub unsafe fn preview_deflection<R: Model<N, M>, const N: usize, const M: usize>(handle: *const PreviewHandle<R, N, M>, deflection: *mut f64) -> FlexdaeStatus {
    guarded(|| {
        // SAFETY: the caller's contract
        let Some(handle) = (unsafe { handle.as_ref() }) else { return FLEXDAE_NULL_ARGUMENT };
        if deflection.is_null() {
            return FLEXDAE_NULL_ARGUMENT;
        }
        let Some(values) = handle.solver.unbalanced_deflection() else { return FLEXDAE_NOT_AVAILABLE };
        // SAFETY: checked non-NULL above, room for M values by the caller's contract
        unsafe { write(deflection, &values) };
        FLEXDAE_OK
    })
}

/// Solve the next sample for the reference `z` (`M` values; for the preview
/// solver the reference its preview after that sample): the feedforward
/// torque into `u`, the motor position and speed references into `q_m` and
/// `v_m` (each `M` values, NULL to skip). On failure the solver is
/// unchanged and [`last_error`] says why.
///
/// # Safety
/// `handle` is NULL or from a create function; the arrays as described.
pub unsafe fn step<S: Stepper<N, M>, const N: usize, const M: usize>(
    handle: *mut Handle<S, N, M>,
    z_next: *const f64,
    u: *mut f64,
    q_m: *mut f64,
    v_m: *mut f64,
) -> FlexdaeStatus {
    // SAFETY: the caller's contract
    unsafe { step_with(handle, z_next, (u, q_m, v_m), S::advance) }
}

/// [`step`] for the reference's move `dz` into the sample (`M` values): for a
/// path whose moves are known to better than the rounding of its positions
/// (the torque holds their fourth difference; [`Feedforward::step_by`]).
///
/// # Safety
/// As [`step`].
pub unsafe fn step_by<S: Stepper<N, M>, const N: usize, const M: usize>(
    handle: *mut Handle<S, N, M>,
    dz: *const f64,
    u: *mut f64,
    q_m: *mut f64,
    v_m: *mut f64,
) -> FlexdaeStatus {
    // SAFETY: the caller's contract
    unsafe { step_with(handle, dz, (u, q_m, v_m), S::advance_by) }
}

/// A step of `solve` on the `M` values at `reference`, its torque and motor
/// references into the outputs (NULL to skip).
///
/// # Safety
/// As [`step`].
unsafe fn step_with<S: Stepper<N, M>, const N: usize, const M: usize>(
    handle: *mut Handle<S, N, M>,
    reference: *const f64,
    (u, q_m, v_m): (*mut f64, *mut f64, *mut f64),
    solve: fn(&mut S, &SVector<f64, M>) -> StepResult<N, M>,
) -> FlexdaeStatus {
    guarded(|| {
        // SAFETY: the caller's contract
        let Some(handle) = (unsafe { handle.as_mut() }) else { return FLEXDAE_NULL_ARGUMENT };
        // SAFETY: the caller's contract
        let z = match unsafe { read::<M>(reference) } {
            Ok(z) => z,
            Err(e) => return e,
        };
        match solve(&mut handle.solver, &z) {
            Ok((t, torque, state)) => {
                (handle.t, handle.last) = (t, state);
                // SAFETY: the caller's contract
                unsafe {
                    write(u, &torque);
                    write(q_m, &state.q_m);
                    write(v_m, &state.v_m);
                }
                FLEXDAE_OK
            }
            Err(e) => {
                handle.message.set(e);
                FLEXDAE_STEP_FAILED
            }
        }
    })
}

/// The last solved state: arm positions and speeds (`N` each), motor
/// positions and speeds (`M` each), and its time; NULL outputs are skipped.
///
/// # Safety
/// `handle` is NULL or from a create function; the arrays as described.
pub unsafe fn state<S, const N: usize, const M: usize>(
    handle: *const Handle<S, N, M>,
    t: *mut f64,
    q_a: *mut f64,
    v_a: *mut f64,
    q_m: *mut f64,
    v_m: *mut f64,
) -> FlexdaeStatus {
    guarded(|| {
        // SAFETY: the caller's contract
        let Some(handle) = (unsafe { handle.as_ref() }) else { return FLEXDAE_NULL_ARGUMENT };
        let x = &handle.last;
        // SAFETY: the caller's contract
        unsafe {
            if !t.is_null() {
                *t = handle.t;
            }
            write(q_a, &x.q_a);
            write(v_a, &x.v_a);
            write(q_m, &x.q_m);
            write(v_m, &x.v_m);
        }
        FLEXDAE_OK
    })
}

/// The text of the last failed step, NUL-terminated, into `buffer`
/// (`capacity` bytes; truncated to fit). Empty before any failure.
///
/// # Safety
/// `handle` is NULL or from a create function; `buffer` is NULL or `capacity` writable bytes.
pub unsafe fn last_error<S, const N: usize, const M: usize>(handle: *const Handle<S, N, M>, buffer: *mut c_char, capacity: usize) -> FlexdaeStatus {
    guarded(|| {
        // SAFETY: the caller's contract
        let Some(handle) = (unsafe { handle.as_ref() }) else { return FLEXDAE_NULL_ARGUMENT };
        if buffer.is_null() {
            return FLEXDAE_NULL_ARGUMENT;
        }
        if capacity == 0 {
            return FLEXDAE_BUFFER_TOO_SMALL;
        }
        let len = handle.message.len.min(capacity - 1);
        // SAFETY: the caller's contract
        let out = unsafe { std::slice::from_raw_parts_mut(buffer.cast::<u8>(), len + 1) };
        out[..len].copy_from_slice(&handle.message.bytes[..len]);
        out[len] = 0;
        FLEXDAE_OK
    })
}

/// Free a handle from a create function (NULL is allowed and does nothing).
///
/// # Safety
/// `handle` is NULL or from a create function, and not used after.
pub unsafe fn destroy<S, const N: usize, const M: usize>(handle: *mut Handle<S, N, M>) -> FlexdaeStatus {
    guarded(|| {
        if !handle.is_null() {
            // SAFETY: from Box::into_raw in create, freed once
            drop(unsafe { Box::from_raw(handle) });
        }
        FLEXDAE_OK
    })
}
