//! One million consecutive feedforward steps (500 s at h = 0.5 ms) of the
//! paper's robot on a periodic path: the paper's circle (25 mm, 0.5 m/s,
//! 15 m/s^2) turned 1591 times without stopping, from rest and back to rest
//! 0.13 s before the end. Every step is timed alone
//! (the reference, the checks and the record are outside the clock), and per
//! block of 100 000 steps it reports the step-time median, 99.9th percentile
//! and maximum, the largest constraint residual `|Gamma(q_a) - Z|`, the
//! largest torque, second difference of the torque and arm speed, and the
//! resident memory, then writes
//! `out/million/report.json`. `make bench-million`; not part of the test run.

use flexdae_model::Model;
use flexdae_planar5dof::Planar5dof;
use flexdae_sim::path::{CirclePath, OutputMap};
use flexdae_sim::profile::SnapProfile;
use flexdae_solver::{Feedforward, Options, initial_state_at_rest};
use nalgebra::Vector3;
use std::hint::black_box;
use std::time::Instant;

const H: f64 = 0.0005;
const STEPS: usize = 1_000_000;
const BLOCK: usize = 100_000;
/// Turns of the circle that end just within 500 s at 20 rad/s.
const TURNS: f64 = 1591.0;

/// Resident memory of this process, kB (Linux; 0 elsewhere).
fn resident_kb() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
    statm.split_whitespace().nth(1).and_then(|pages| pages.parse::<u64>().ok()).map_or(0, |pages| pages * 4)
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

struct Block {
    first_step: usize,
    median_ns: f64,
    p999_ns: f64,
    max_ns: f64,
    max_residual_m: f64,
    max_torque_nm: f64,
    max_torque_second_difference_nm: f64,
    max_arm_speed: f64,
    resident_kb: u64,
}

impl Block {
    fn json(&self) -> String {
        format!(
            "{{\"first_step\": {}, \"median_ns\": {:.1}, \"p999_ns\": {:.1}, \"max_ns\": {:.1}, \"max_residual_m\": {:e}, \"max_torque_nm\": {:.3}, \"max_torque_second_difference_nm\": {:.6}, \"max_arm_speed\": {:.6}, \"resident_kb\": {}}}",
            self.first_step,
            self.median_ns,
            self.p999_ns,
            self.max_ns,
            self.max_residual_m,
            self.max_torque_nm,
            self.max_torque_second_difference_nm,
            self.max_arm_speed,
            self.resident_kb
        )
    }
}

fn run(order: usize) -> Vec<Block> {
    let robot = Planar5dof::nominal();
    let guess = Vector3::new(0.0, 0.3, 0.0);
    let profile = SnapProfile::new(2.0 * std::f64::consts::PI * TURNS, 20.0, 600.0, 1.0 / 30.0).expect("the circle's profile");
    assert!(profile_duration(&profile) <= STEPS as f64 * H, "the run must cover the whole motion");
    let path = CirclePath::through(robot.tool_pose(&guess).0, Vector3::new(-1.0, 0.0, 0.0), Vector3::new(0.0, 0.0, 1.0), 0.025, profile);
    let map = OutputMap::<2>::new(Planar5dof::INFO.outputs, &robot.output(&guess));
    let reference = |k: usize| map.outputs(&path.at(k as f64 * H)[0], false);
    let x0 = initial_state_at_rest(&robot, &reference(0), &guess).expect("rest state");
    let mut ffw = Feedforward::new(robot.clone(), H, order, x0, 0.0, Options::default()).expect("feedforward");
    // written before the run, so that the resident memory shows the solver's alone
    let mut times = vec![f64::NAN; BLOCK];
    let mut blocks = Vec::with_capacity(STEPS / BLOCK);
    let (mut residual, mut torque, mut roughness, mut speed) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
    let mut last_torques = [robot.motor_torque(&x0, &Default::default()); 2];
    for k in 1..=STEPS {
        let z = reference(k);
        let started = Instant::now();
        let sample = ffw.step(black_box(&z));
        times[(k - 1) % BLOCK] = started.elapsed().as_nanos() as f64;
        let sample = sample.unwrap_or_else(|e| panic!("BDF {order}, step {k}: {e}"));
        residual = residual.max((robot.output(&sample.state.q_a) - z).amax());
        torque = torque.max(sample.u.amax());
        roughness = roughness.max((sample.u - last_torques[1] * 2.0 + last_torques[0]).amax());
        last_torques = [last_torques[1], sample.u];
        speed = speed.max(sample.state.v_a.amax());
        if k % BLOCK == 0 {
            times.sort_by(f64::total_cmp);
            blocks.push(Block {
                first_step: k + 1 - BLOCK,
                median_ns: quantile(&times, 0.5),
                p999_ns: quantile(&times, 0.999),
                max_ns: quantile(&times, 1.0),
                max_residual_m: residual,
                max_torque_nm: torque,
                max_torque_second_difference_nm: roughness,
                max_arm_speed: speed,
                resident_kb: resident_kb(),
            });
            (residual, torque, roughness, speed) = (0.0, 0.0, 0.0, 0.0);
        }
    }
    blocks
}

fn profile_duration(profile: &SnapProfile) -> f64 {
    use flexdae_sim::profile::Motion;
    profile.duration()
}

fn main() {
    // `cargo bench` passes --bench; a test run (`cargo test --benches`) passes nothing and is skipped
    if !std::env::args().any(|a| a == "--bench") {
        return;
    }
    let mut report = Vec::new();
    for order in [1, 4] {
        let started = Instant::now();
        let blocks = run(order);
        println!("BDF {order}: {STEPS} steps in {:.1} s", started.elapsed().as_secs_f64());
        println!(
            "{:>10} {:>10} {:>10} {:>10} {:>12} {:>12} {:>12} {:>10} {:>8}",
            "from step", "median ns", "p99.9 ns", "max ns", "residual m", "max |u| N m", "|d2u| N m", "max |v_a|", "RSS kB"
        );
        for b in &blocks {
            println!(
                "{:>10} {:>10.0} {:>10.0} {:>10.0} {:>12.3e} {:>12.1} {:>12.3} {:>10.5} {:>8}",
                b.first_step,
                b.median_ns,
                b.p999_ns,
                b.max_ns,
                b.max_residual_m,
                b.max_torque_nm,
                b.max_torque_second_difference_nm,
                b.max_arm_speed,
                b.resident_kb
            );
        }
        let entries: Vec<String> = blocks.iter().map(Block::json).collect();
        report.push(format!("  \"bdf{order}\": [\n    {}\n  ]", entries.join(",\n    ")));
    }
    let out = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../out/million");
    std::fs::create_dir_all(&out).expect("out/million");
    std::fs::write(out.join("report.json"), format!("{{\n{}\n}}\n", report.join(",\n"))).expect("report.json");
    println!("wrote {}", out.join("report.json").display());
}
