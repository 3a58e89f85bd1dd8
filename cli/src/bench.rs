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
        let Request { h, order, steps, repeats, .. } = *self.request;
        let Scenario { x0, z } = scenario(&robot, h, steps)?;
        let fresh = || Feedforward::new(robot.clone(), h, order, x0, 0.0, Options::default()).map_err(|e| e.to_string());
        // warm-up, and the iteration count
        let mut ffw = fresh()?;
        let mut iterations = 0usize;
        for zk in &z[1..] {
            iterations += ffw.step(zk).map_err(|e| e.to_string())?.iterations;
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
            "repeats": repeats,
        });
        Ok(report.to_string())
    }
}

/// Run `flexdae bench`.
pub fn run(request: &Request<'_>) -> Result<String, String> {
    if !(request.h.is_finite() && request.h > 0.0) || request.steps == 0 || request.repeats == 0 {
        return Err("--h, --steps and --repeats must be positive".into());
    }
    let robot = resolve(request.spec)?;
    flexdae_robots::visit(robot.info.name, &robot.parameters, Bench { request })
        .ok_or("robot not in the registry")?
        .map_err(|e| e.to_string())?
}
