//! Stable inversion of the non-minimum-phase industrial6 on the circle of
//! `make demo-industrial` (h = 0.5 ms, BDF 4): the noncausal solve of its
//! first second (the default pre-actuation, no post-actuation: 2126 samples,
//! 25 512 unknowns), and the preview solver's step, reported per step.

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use flexdae_industrial6::Industrial6;
use flexdae_inversion::{NoncausalOptions, Preview, solve_noncausal};
use flexdae_sim::inversion_experiment::{InversionExperiment, setup};
use flexdae_sim::run::sample_outputs;
use flexdae_solver::initial_state_at_rest;
use std::hint::black_box;
use std::path::Path;

const PATH_SECONDS: f64 = 1.0;

fn inversion(c: &mut Criterion) {
    let experiment = InversionExperiment::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments/industrial.yaml")).expect("experiment file");
    let robot = Industrial6::nominal();
    let (guess, path, map) = setup(&experiment, &robot).expect("the circle");
    let h = experiment.h;
    let z = sample_outputs(&path, &map, h, (PATH_SECONDS / h).round() as usize);
    let options = NoncausalOptions { post_actuation: Some(0.0), ..NoncausalOptions::default() };
    let mut group = c.benchmark_group("noncausal/industrial6");
    group.sample_size(10);
    group.bench_function("circle-1s", |b| b.iter(|| solve_noncausal(&robot, h, experiment.order, black_box(&z), &guess, &options).expect("solves")));
    group.finish();

    let x0 = initial_state_at_rest(&robot, &z[0], &guess).expect("rest state");
    let solver = Preview::new(robot.clone(), h, experiment.order, x0, z[0], 0.0, None).expect("preview solver");
    let mut group = c.benchmark_group("preview/industrial6");
    group.throughput(criterion::Throughput::Elements(z.len() as u64 - 1));
    group.bench_function("circle-1s", |b| {
        b.iter_batched(
            || solver.clone(),
            |mut preview| {
                for zk in &z[1..] {
                    preview.step(black_box(zk)).expect("step");
                }
                preview
            },
            BatchSize::SmallInput,
        )
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(4));
    targets = inversion
}
criterion_main!(benches);
