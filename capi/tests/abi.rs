//! The C ABI's contract, called from Rust as C would: status codes for NULL
//! pointers, bad numbers (a NaN or negative mass among them) and small buffers, a failed step that changes
//! nothing and says why, the parameter names, a step given the reference's
//! move, and the preview solver of a robot that is not minimum phase stepping
//! as the Rust one does.

use flexdae_capi::FlexdaeStatus::{self, *};
use flexdae_capi::{CausalHandle, Feedforward, create, destroy, last_error, nominal_parameters, parameter_name, state, step, step_by};
use flexdae_model::Model;
use flexdae_planar5dof::Planar5dof;
use std::ptr::{null, null_mut};

type Robot = CausalHandle<Planar5dof, 3, 2>;
type Causal = Feedforward<Planar5dof, 3, 2>;

fn rest_output() -> [f64; 2] {
    let robot = Planar5dof::nominal();
    let z = robot.output(&nalgebra::SVector::from([0.0, 0.3, 0.0]));
    [z[0], z[1]]
}

fn created(h: f64, order: usize) -> (FlexdaeStatus, *mut Robot) {
    let (guess, z0) = ([0.0, 0.3, 0.0], rest_output());
    let mut handle: *mut Robot = null_mut();
    // SAFETY: the arrays have N and M values
    let status = unsafe { create::<Planar5dof, 3, 2>(null(), h, order, guess.as_ptr(), z0.as_ptr(), &mut handle) };
    (status, handle)
}

#[test]
fn bad_arguments_get_their_status_and_no_handle() {
    assert_eq!(created(0.0, 4), (FLEXDAE_INVALID_ARGUMENT, null_mut()));
    assert_eq!(created(f64::NAN, 4), (FLEXDAE_INVALID_ARGUMENT, null_mut()));
    assert_eq!(created(0.0005, 7), (FLEXDAE_INVALID_ARGUMENT, null_mut()));
    let z0 = rest_output();
    let mut handle: *mut Robot = null_mut();
    // SAFETY: NULL where the contract allows the check
    unsafe {
        assert_eq!(create::<Planar5dof, 3, 2>(null(), 0.0005, 4, null(), z0.as_ptr(), &mut handle), FLEXDAE_NULL_ARGUMENT);
        assert_eq!(create::<Planar5dof, 3, 2>(null(), 0.0005, 4, [0.0, 0.3, 0.0].as_ptr(), z0.as_ptr(), null_mut()), FLEXDAE_NULL_ARGUMENT);
        assert_eq!(step::<Causal, 3, 2>(null_mut(), z0.as_ptr(), null_mut(), null_mut(), null_mut()), FLEXDAE_NULL_ARGUMENT);
        assert_eq!(destroy::<Causal, 3, 2>(null_mut()), FLEXDAE_OK);
    }
    for mass in [f64::NAN, -1.0] {
        let mut parameters = Planar5dof::INFO.nominal_parameters.to_vec();
        parameters[Planar5dof::INFO.parameter_index("rb3.mass").unwrap()] = mass;
        // SAFETY: the arrays have the model's lengths
        let status = unsafe { create::<Planar5dof, 3, 2>(parameters.as_ptr(), 0.0005, 4, [0.0, 0.3, 0.0].as_ptr(), z0.as_ptr(), &mut handle) };
        assert_eq!((status, handle), (FLEXDAE_INVALID_PARAMETERS, null_mut()), "tool mass {mass}");
    }
}

/// `step_by` (the reference's move) steps as the Rust solver's `step_by`, bit
/// for bit, and a non-finite move is refused like a non-finite reference.
#[test]
fn a_step_given_the_reference_move_is_the_rust_one() {
    let (status, handle) = created(0.0005, 4);
    assert_eq!(status, FLEXDAE_OK);
    let robot = Planar5dof::nominal();
    let z0 = nalgebra::SVector::from(rest_output());
    let x0 = flexdae_solver::initial_state_at_rest(&robot, &z0, &nalgebra::SVector::from([0.0, 0.3, 0.0])).unwrap();
    let mut rust = Causal::new(robot, 0.0005, 4, x0, 0.0, flexdae_solver::Options::default()).unwrap().with_start_reference(&z0);
    let mut u = [0.0; 2];
    // SAFETY: the handle is live, the arrays have M values
    assert_eq!(unsafe { step_by::<Causal, 3, 2>(handle, [f64::NAN, 0.0].as_ptr(), u.as_mut_ptr(), null_mut(), null_mut()) }, FLEXDAE_INVALID_ARGUMENT);
    for k in 1..=100 {
        // a 1 mm move in x, C^2
        let s = |k: usize| (k as f64 / 80.0).min(1.0);
        let p = |s: f64| 0.001 * s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
        let dz = [p(s(k)) - p(s(k - 1)), 0.0];
        let expected = rust.step_by(&nalgebra::SVector::from(dz)).unwrap();
        // SAFETY: the handle is live, the arrays have M values
        assert_eq!(unsafe { step_by::<Causal, 3, 2>(handle, dz.as_ptr(), u.as_mut_ptr(), null_mut(), null_mut()) }, FLEXDAE_OK);
        assert_eq!(u.map(f64::to_bits), [0, 1].map(|i| expected.u[i].to_bits()), "sample {k}");
    }
    // SAFETY: the handle is live and not used after
    assert_eq!(unsafe { destroy::<Causal, 3, 2>(handle) }, FLEXDAE_OK);
}

#[test]
fn a_failed_step_changes_nothing_and_says_why() {
    let (status, handle) = created(0.0005, 4);
    assert_eq!(status, FLEXDAE_OK);
    let (mut before, mut after) = ([0.0; 3], [0.0; 3]);
    let (mut t0, mut t1) = (f64::NAN, f64::NAN);
    let z = rest_output();
    let mut u = [f64::NAN; 2];
    let mut why = [0 as std::ffi::c_char; 64];
    // SAFETY: the handle is live, the arrays have their lengths
    unsafe {
        assert_eq!(step::<Causal, 3, 2>(handle, z.as_ptr(), u.as_mut_ptr(), null_mut(), null_mut()), FLEXDAE_OK);
        assert!(u.iter().all(|v| v.is_finite()));
        assert_eq!(state::<Causal, 3, 2>(handle, &mut t0, before.as_mut_ptr(), null_mut(), null_mut(), null_mut()), FLEXDAE_OK);
        // a reference out of reach: Newton fails
        let far = [z[0] + 5.0, z[1]];
        assert_eq!(step::<Causal, 3, 2>(handle, far.as_ptr(), u.as_mut_ptr(), null_mut(), null_mut()), FLEXDAE_STEP_FAILED);
        assert_eq!(step::<Causal, 3, 2>(handle, [f64::NAN, 0.0].as_ptr(), u.as_mut_ptr(), null_mut(), null_mut()), FLEXDAE_INVALID_ARGUMENT);
        assert_eq!(state::<Causal, 3, 2>(handle, &mut t1, after.as_mut_ptr(), null_mut(), null_mut(), null_mut()), FLEXDAE_OK);
        assert_eq!(last_error::<Causal, 3, 2>(handle, why.as_mut_ptr(), why.len()), FLEXDAE_OK);
        assert_eq!(destroy::<Causal, 3, 2>(handle), FLEXDAE_OK);
    }
    assert_eq!((t0, before), (t1, after), "the failed step moved the feedforward");
    let text = unsafe { std::ffi::CStr::from_ptr(why.as_ptr()) }.to_str().unwrap();
    assert!(text.contains("t = 0.001"), "last error: {text:?}");
}

#[test]
fn parameters_and_their_names_come_through_caller_buffers() {
    let count = Planar5dof::INFO.nominal_parameters.len();
    let mut values = vec![0.0; count];
    let mut name = [0 as std::ffi::c_char; 32];
    // SAFETY: the buffers have the lengths given
    unsafe {
        assert_eq!(nominal_parameters::<Planar5dof, 3, 2>(values.as_mut_ptr(), count - 1), FLEXDAE_BUFFER_TOO_SMALL);
        assert_eq!(nominal_parameters::<Planar5dof, 3, 2>(values.as_mut_ptr(), count), FLEXDAE_OK);
        let index = Planar5dof::INFO.parameter_index("rb3.mass").unwrap();
        assert_eq!(parameter_name::<Planar5dof, 3, 2>(index, name.as_mut_ptr(), 8), FLEXDAE_BUFFER_TOO_SMALL);
        assert_eq!(parameter_name::<Planar5dof, 3, 2>(index, name.as_mut_ptr(), name.len()), FLEXDAE_OK);
        assert_eq!(parameter_name::<Planar5dof, 3, 2>(count, name.as_mut_ptr(), name.len()), FLEXDAE_INVALID_ARGUMENT);
    }
    assert_eq!(values, Planar5dof::INFO.nominal_parameters);
    assert_eq!(unsafe { std::ffi::CStr::from_ptr(name.as_ptr()) }.to_str().unwrap(), "rb3.mass");
}

#[test]
fn a_robot_that_is_not_minimum_phase_gets_no_causal_feedforward() {
    use flexdae_spatial3r::Spatial3r;
    let guess = [0.3, 0.0, 0.0, 0.3, 0.0, 0.0, 0.3, 0.0];
    let z = Spatial3r::nominal().output(&nalgebra::SVector::from(guess));
    let mut handle: *mut CausalHandle<Spatial3r, 8, 3> = null_mut();
    // SAFETY: the arrays have N and M values
    let status = unsafe { create::<Spatial3r, 8, 3>(null(), 0.0005, 4, guess.as_ptr(), z.as_ptr(), &mut handle) };
    assert_eq!((status, handle), (FLEXDAE_NOT_MINIMUM_PHASE, null_mut()));
}

#[test]
fn the_preview_solver_of_a_non_minimum_phase_robot_steps_as_the_rust_one() {
    use flexdae_capi::{Preview, PreviewHandle, preview_create, preview_deflection, preview_samples};
    use flexdae_spatial3r::Spatial3r;
    type Ahead = Preview<Spatial3r, 8, 3>;
    let guess = [0.3, 0.0, 0.0, 0.3, 0.0, 0.0, 0.3, 0.0];
    let robot = Spatial3r::nominal();
    let z0 = robot.output(&nalgebra::SVector::from(guess));
    let mut handle: *mut PreviewHandle<Spatial3r, 8, 3> = null_mut();
    // SAFETY: the arrays have N and M values
    unsafe {
        assert_eq!(preview_create::<Spatial3r, 8, 3>(null(), 0.0005, 4, -1, guess.as_ptr(), null(), &mut handle), FLEXDAE_NULL_ARGUMENT);
        assert_eq!(preview_create::<Spatial3r, 8, 3>(null(), 0.0, 4, -1, guess.as_ptr(), z0.as_ptr(), &mut handle), FLEXDAE_INVALID_ARGUMENT);
        assert_eq!(preview_create::<Spatial3r, 8, 3>(null(), 0.0005, 0, -1, guess.as_ptr(), z0.as_ptr(), &mut handle), FLEXDAE_OK);
    }
    let mut samples = 0;
    // SAFETY: the handle is live
    assert_eq!(unsafe { preview_samples::<Spatial3r, 8, 3>(handle, &mut samples) }, FLEXDAE_OK);
    // the same solver in Rust: order 4 resolved, the preview from the unstable zeros
    let x0 = flexdae_solver::initial_state_at_rest(&robot, &z0, &nalgebra::SVector::from(guess)).unwrap();
    let mut rust = Preview::new(robot, 0.0005, 4, x0, z0, 0.0, None).unwrap();
    assert_eq!(samples, rust.preview());
    assert!(samples > 0, "spatial3r has unstable zeros: it needs a preview");
    let (mut u, mut t, mut q_a, mut deflection) = ([0.0; 3], 0.0, [0.0; 8], [f64::NAN; 3]);
    // SAFETY: the handle is live, the array has M values
    unsafe {
        assert_eq!(preview_deflection::<Spatial3r, 8, 3>(handle, null_mut()), FLEXDAE_NULL_ARGUMENT);
        assert_eq!(preview_deflection::<Spatial3r, 8, 3>(handle, deflection.as_mut_ptr()), FLEXDAE_OK);
    }
    assert_eq!(deflection, [0.0; 3], "at rest nothing is unbalanced");
    for k in 1..=200 {
        // a 2 mm move of the tool in x, known `samples` ahead
        let s = (k as f64 / 150.0).min(1.0);
        let z = z0 + nalgebra::SVector::<f64, 3>::new(0.002 * s * s * s * (10.0 - 15.0 * s + 6.0 * s * s), 0.0, 0.0);
        let expected = rust.step(&z).unwrap();
        // SAFETY: the handle is live, the arrays have their lengths
        unsafe {
            assert_eq!(step::<Ahead, 8, 3>(handle, z.as_ptr(), u.as_mut_ptr(), null_mut(), null_mut()), FLEXDAE_OK);
            assert_eq!(state::<Ahead, 8, 3>(handle, &mut t, q_a.as_mut_ptr(), null_mut(), null_mut(), null_mut()), FLEXDAE_OK);
            assert_eq!(preview_deflection::<Spatial3r, 8, 3>(handle, deflection.as_mut_ptr()), FLEXDAE_OK);
        }
        assert_eq!(u.map(f64::to_bits), [0, 1, 2].map(|i| expected.u[i].to_bits()), "sample {k}");
        assert_eq!(Some(nalgebra::SVector::from(deflection)), expected.unbalanced_deflection, "sample {k}");
        assert_eq!((t, q_a.to_vec()), (expected.t, expected.state.q_a.as_slice().to_vec()));
    }
    // SAFETY: the handle is live and not used after
    assert_eq!(unsafe { destroy::<Ahead, 8, 3>(handle) }, FLEXDAE_OK);
}
