//! A feedforward step allocates nothing: a counting global allocator runs a few
//! thousand steps after construction (the tests take turns, so that one's
//! set-up does not count in the other's steps).

use flexdae_model::Model;
use flexdae_planar5dof::Planar5dof;
use flexdae_solver::{Feedforward, Options, initial_state_at_rest};
use nalgebra::SVector;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

#[test]
fn feedforward_steps_do_not_allocate() {
    let _turn = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let robot = Planar5dof::nominal();
    let guess = SVector::<f64, 3>::new(0.0, 0.3, 0.0);
    let z0 = robot.output(&guess);
    let x0 = initial_state_at_rest(&robot, &z0, &guess).unwrap();
    let h = 0.0005;
    let mut ffw = Feedforward::new(robot, h, 4, x0, 0.0, Options::default()).unwrap();
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    let mut u_sum = 0.0;
    for k in 1..=4000 {
        let angle = (k as f64 * h * 10.0).min(std::f64::consts::TAU);
        let z = z0 + SVector::from([0.025 * (angle.cos() - 1.0), 0.025 * angle.sin()]) * (1.0 - (-(k as f64) / 400.0).exp());
        u_sum += ffw.step(&z).expect("step").u[0];
    }
    let after = ALLOCATIONS.load(Ordering::Relaxed);
    assert!(u_sum.is_finite());
    assert_eq!(after - before, 0, "{} allocations in 4000 steps", after - before);
}

#[test]
fn preview_steps_do_not_allocate() {
    use flexdae_inversion::Preview;
    use flexdae_spatial3r::Spatial3r;
    let _turn = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let robot = Spatial3r::nominal();
    let mut guess = SVector::<f64, 8>::zeros();
    for (k, dof) in Spatial3r::INFO.dofs.iter().enumerate() {
        if Spatial3r::INFO.motors.contains(dof) {
            guess[k] = 0.3;
        }
    }
    let z0 = robot.output(&guess);
    let x0 = initial_state_at_rest(&robot, &z0, &guess).unwrap();
    let h = 0.0005;
    let mut preview = Preview::new(robot, h, 4, x0, z0, 0.0, None).unwrap();
    assert!(preview.preview() > 0, "spatial3r is not minimum phase");
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    let mut u_sum = 0.0;
    for k in 1..=2000 {
        let s = (k as f64 * h / 0.5).min(1.0);
        let z = z0 + nalgebra::Vector3::new(0.0, 0.01, 0.005) * (s * s * (3.0 - 2.0 * s));
        u_sum += preview.step(&z).expect("step").u[0];
    }
    let after = ALLOCATIONS.load(Ordering::Relaxed);
    assert!(u_sum.is_finite());
    assert_eq!(after - before, 0, "{} allocations in 2000 preview steps", after - before);
}
