//! A feedforward step allocates nothing: a counting global allocator runs a few
//! thousand steps after construction.

use flexdae_model::Model;
use flexdae_planar5dof::Planar5dof;
use flexdae_solver::{Feedforward, Options, initial_state_at_rest};
use nalgebra::SVector;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    /// Allocations of this thread while it counts (`None`: not counting). Only
    /// the test's own thread counts: the test harness's threads allocate as
    /// they please meanwhile.
    static ALLOCATIONS: Cell<Option<usize>> = const { Cell::new(None) };
}

fn count_one() {
    // after the thread's storage is gone nothing counts
    let _ = ALLOCATIONS.try_with(|a| a.set(a.get().map(|n| n + 1)));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations of this thread while `work` runs.
fn allocations_of(work: impl FnOnce()) -> usize {
    ALLOCATIONS.with(|a| a.set(Some(0)));
    work();
    ALLOCATIONS.with(|a| a.replace(None)).unwrap_or(0)
}

#[test]
fn feedforward_steps_do_not_allocate() {
    let robot = Planar5dof::nominal();
    let guess = SVector::<f64, 3>::new(0.0, 0.3, 0.0);
    let z0 = robot.output(&guess);
    let x0 = initial_state_at_rest(&robot, &z0, &guess).unwrap();
    let h = 0.0005;
    let mut ffw = Feedforward::new(robot, h, 4, x0, 0.0, Options::default()).unwrap();
    let mut u_sum = 0.0;
    let allocations = allocations_of(|| {
        for k in 1..=4000 {
            let angle = (k as f64 * h * 10.0).min(std::f64::consts::TAU);
            let z = z0 + SVector::from([0.025 * (angle.cos() - 1.0), 0.025 * angle.sin()]) * (1.0 - (-(k as f64) / 400.0).exp());
            u_sum += ffw.step(&z).expect("step").u[0];
        }
    });
    assert!(u_sum.is_finite());
    assert_eq!(allocations, 0, "{allocations} allocations in 4000 steps");
}

#[test]
fn preview_steps_do_not_allocate() {
    use flexdae_inversion::Preview;
    use flexdae_spatial3r::Spatial3r;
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
    let mut u_sum = 0.0;
    let allocations = allocations_of(|| {
        for k in 1..=2000 {
            let s = (k as f64 * h / 0.5).min(1.0);
            let z = z0 + nalgebra::Vector3::new(0.0, 0.01, 0.005) * (s * s * (3.0 - 2.0 * s));
            u_sum += preview.step(&z).expect("step").u[0];
        }
    });
    assert!(u_sum.is_finite());
    assert_eq!(allocations, 0, "{allocations} allocations in 2000 preview steps");
}
