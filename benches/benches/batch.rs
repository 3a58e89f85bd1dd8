//! Batch throughput against the thread count: 16 feedforward trajectories of
//! planar5dof (tool mass -10 kg to +10 kg, BDF 4, h = 0.5 ms, the paper's
//! circle) on rayon pools of 1 and 2 threads.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use flexdae_model::Model;
use flexdae_planar5dof::Planar5dof;
use flexdae_sim::batch::{Job, solve_batch};
use flexdae_sim::scenario::{Scenario, scenario};

const JOBS: usize = 16;
const STEPS: usize = 800;

fn batch(c: &mut Criterion) {
    let robot = Planar5dof::nominal();
    let Scenario { x0, .. } = scenario(&robot, 0.0005, STEPS).unwrap();
    let mass = Planar5dof::INFO.parameter_index("rb3.mass").unwrap();
    let jobs: Vec<Job> = (0..JOBS)
        .map(|i| {
            let mut parameters = robot.parameters().to_vec();
            parameters[mass] += -10.0 + 20.0 * i as f64 / (JOBS - 1) as f64;
            Job { parameters, h: 0.0005 }
        })
        .collect();
    let reference = |h: f64| scenario(&Planar5dof::nominal(), h, STEPS).unwrap().z;
    let mut group = c.benchmark_group("batch/planar5dof");
    group.throughput(Throughput::Elements((JOBS * STEPS) as u64));
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        group.bench_function(format!("threads={threads}"), |b| b.iter(|| pool.install(|| solve_batch::<Planar5dof, 3, 2>(&jobs, 4, &x0, &reference))));
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = batch
}
criterion_main!(benches);
