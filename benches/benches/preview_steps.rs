//! The preview solver's step time over the whole path of `make
//! demo-industrial` (industrial6, the 50 mm circle at 0.5 m/s, h = 0.5 ms,
//! BDF 4, the default preview and the settle time after it), every step timed
//! alone, in `RUNS` runs one after the other. Per run: the median, 99th
//! percentile and maximum. The slowest steps of a run fall on different
//! samples in each run: the machine's jitter, not the work. So it also
//! reports, for each sample, the fastest of its `RUNS` timings, and the
//! maximum of those over the path: the slowest step's own work.
//! `make bench-preview [EXPERIMENT=file]`: another industrial6 experiment
//! file instead (its circle and settle time); not part of the test run.

use flexdae_industrial6::Industrial6;
use flexdae_inversion::Preview;
use flexdae_sim::inversion_experiment::{InversionExperiment, setup};
use flexdae_sim::run::sample_outputs;
use flexdae_solver::initial_state_at_rest;
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

const RUNS: usize = 5;

fn quantile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

fn sorted(values: &[f64]) -> Vec<f64> {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    v
}

fn main() {
    let file = std::env::var_os("EXPERIMENT").map_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments/industrial.yaml"), Into::into);
    let experiment = InversionExperiment::load(&file).unwrap_or_else(|e| panic!("{e}"));
    assert!(experiment.robot.file_stem().is_some_and(|s| s == "industrial6"), "{}: its robot must be industrial6.yaml", file.display());
    let robot = Industrial6::nominal();
    let (guess, path, map) = setup(&experiment, &robot).expect("the circle");
    let h = experiment.h;
    let z = sample_outputs(&path, &map, h, ((path.duration() + experiment.settle_time) / h).round() as usize);
    let x0 = initial_state_at_rest(&robot, &z[0], &guess).expect("rest state");
    let solver = Preview::new(robot, h, experiment.order, x0, z[0], 0.0, None).expect("preview solver");
    let steps = z.len() - 1 + solver.preview();
    let ahead = |k: usize| z[k.min(z.len() - 1)];
    println!("industrial6, preview {} samples, {steps} steps a run", solver.preview());
    let mut fastest = vec![f64::INFINITY; steps];
    let mut iterations = vec![0; steps];
    for run in 1..=RUNS {
        let mut preview = solver.clone();
        let mut times = Vec::with_capacity(steps);
        for (k, spent) in iterations.iter_mut().enumerate() {
            let zk = ahead(k + 1);
            let started = Instant::now();
            let sample = preview.step(black_box(&zk));
            times.push(started.elapsed().as_secs_f64() * 1e6);
            *spent = sample.expect("step").iterations;
        }
        for (f, t) in fastest.iter_mut().zip(&times) {
            *f = f.min(*t);
        }
        let s = sorted(&times);
        println!("run {run}: median {:.1} us, p99 {:.1} us, max {:.1} us", quantile(&s, 0.5), quantile(&s, 0.99), quantile(&s, 1.0));
    }
    let s = sorted(&fastest);
    let slowest = (0..steps).max_by(|&a, &b| fastest[a].total_cmp(&fastest[b])).unwrap_or(0);
    println!(
        "each sample's fastest of {RUNS}: median {:.1} us, p99 {:.1} us, max {:.1} us (step {slowest}, {} Newton iterations; at most {} on the path)",
        quantile(&s, 0.5),
        quantile(&s, 0.99),
        quantile(&s, 1.0),
        iterations[slowest],
        iterations.iter().max().unwrap_or(&0)
    );
}
