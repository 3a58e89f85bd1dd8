//! `flexdae bench`: time the feedforward step over a circle like the paper's.

use crate::robot::resolve;
use flexdae_model::Model;
use flexdae_robots::RobotVisitor;
use flexdae_sim::scenario::{Scenario, scenario};
use flexdae_solver::{Feedforward, Options};
use serde_json::json;
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

/// What `flexdae bench` was asked.
pub struct Request<'a> {
    pub spec: &'a Path,
    pub h: f64,
    pub order: usize,
    pub steps: usize,
    pub repeats: usize,
    /// Newton tolerance on the positions (relative to max(1, |q|); 0: the rounding floor).
    pub tolerance: f64,
    /// Where to write the reference, start state, parameters and torques, for
    /// a peer implementation to run the same trajectory.
    pub export: Option<&'a Path>,
    /// A parameter file whose values replace the spec's.
    pub parameters: Option<&'a Path>,
}

struct Bench<'a> {
    request: &'a Request<'a>,
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

impl RobotVisitor for Bench<'_> {
    type Output = Result<String, String>;

    fn visit<const N: usize, const M: usize, R: Model<N, M>>(self, robot: R) -> Self::Output {
        let Request { h, order, steps, repeats, export, tolerance, .. } = *self.request;
        let mut options = Options::default();
        options.newton.tolerance = tolerance;
        let Scenario { x0, z } = scenario(&robot, h, steps)?;
        let fresh = || Feedforward::new(robot.clone(), h, order, x0, 0.0, options).map_err(|e| e.to_string());
        // warm-up, and the iteration count
        let mut ffw = fresh()?;
        let (mut iterations, mut refreshes) = (0usize, 0usize);
        let mut torques = Vec::with_capacity(steps);
        for zk in &z[1..] {
            let sample = ffw.step(zk).map_err(|e| e.to_string())?;
            iterations += sample.iterations;
            refreshes += sample.refreshes;
            torques.push(sample.u);
        }
        if let Some(dir) = export {
            write_exchange(dir, &robot, h, &z, &x0, &torques)?;
        }
        // whole trajectories: the median per-step time
        let mut per_run = Vec::with_capacity(repeats);
        for _ in 0..repeats {
            let mut ffw = fresh()?;
            let start = Instant::now();
            for zk in &z[1..] {
                black_box(ffw.step(black_box(zk)).map_err(|e| e.to_string())?);
            }
            per_run.push(start.elapsed().as_nanos() as f64 / steps as f64);
        }
        per_run.sort_by(f64::total_cmp);
        // single steps: the tail (each timing includes the clock's own cost)
        let mut single = Vec::with_capacity(steps * repeats.min(20));
        for _ in 0..repeats.min(20) {
            let mut ffw = fresh()?;
            for zk in &z[1..] {
                let start = Instant::now();
                black_box(ffw.step(black_box(zk)).map_err(|e| e.to_string())?);
                single.push(start.elapsed().as_nanos() as f64);
            }
        }
        single.sort_by(f64::total_cmp);
        let report = json!({
            "robot": R::INFO.name,
            "order": order,
            "h": h,
            "steps": steps,
            "ns_per_step_median": quantile(&per_run, 0.5),
            "ns_per_step_min_run": per_run[0],
            "ns_per_step_max_run": per_run[per_run.len() - 1],
            "ns_per_step_p99": quantile(&single, 0.99),
            "ns_per_step_max": single[single.len() - 1],
            "newton_iterations_mean": iterations as f64 / steps as f64,
            "newton_matrix_refreshes_mean": refreshes as f64 / steps as f64,
            "repeats": repeats,
            "newton_tolerance": tolerance,
        });
        Ok(report.to_string())
    }
}

fn csv_row(values: impl Iterator<Item = f64>) -> String {
    values.map(|v| format!("{v:e}")).collect::<Vec<_>>().join(",") + "\n"
}

/// The files a peer reads: `reference.csv` (t, z), `initial_state.csv`
/// (q_a, q_m, v_a, v_m), `parameters.csv` (name, value) and `flexdae_u.csv`
/// (t, u: flexdae's torques, sample 1 on).
fn write_exchange<const N: usize, const M: usize, R: Model<N, M>>(
    dir: &Path,
    robot: &R,
    h: f64,
    z: &[nalgebra::SVector<f64, M>],
    x0: &flexdae_model::State<N, M>,
    u: &[nalgebra::SVector<f64, M>],
) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let write = |name: &str, text: String| std::fs::write(dir.join(name), text).map_err(|e| format!("{}: {e}", dir.join(name).display()));
    let mut reference = String::new();
    for (k, zk) in z.iter().enumerate() {
        reference += &csv_row(std::iter::once(k as f64 * h).chain(zk.iter().copied()));
    }
    write("reference.csv", reference)?;
    write("initial_state.csv", csv_row(x0.q_a.iter().chain(x0.q_m.iter()).chain(x0.v_a.iter()).chain(x0.v_m.iter()).copied()))?;
    let names = R::INFO.parameter_names.iter().zip(robot.parameters()).map(|(n, v)| format!("{n},{v:e}\n"));
    write("parameters.csv", names.collect())?;
    let mut torques = String::new();
    for (k, uk) in u.iter().enumerate() {
        torques += &csv_row(std::iter::once((k + 1) as f64 * h).chain(uk.iter().copied()));
    }
    write("flexdae_u.csv", torques)
}

/// Run `flexdae bench`.
pub fn run(request: &Request<'_>) -> Result<String, String> {
    if !(request.h.is_finite() && request.h > 0.0) || request.steps == 0 || request.repeats == 0 {
        return Err("--h, --steps and --repeats must be positive".into());
    }
    if !(request.tolerance.is_finite() && request.tolerance >= 0.0) {
        return Err(format!("--tolerance must be a number >= 0 (got {})", request.tolerance));
    }
    let robot = resolve(request.spec)?.with_parameter_file(request.parameters)?;
    robot.visit(Bench { request })
}
