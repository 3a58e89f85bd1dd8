//! `flexdae zeros`: the zero dynamics along the benchmark circle, to tell
//! whether a robot is minimum phase where the feedforward takes it.

use crate::robot::resolve;
use flexdae_model::Model;
use flexdae_robots::RobotVisitor;
use flexdae_sim::analysis::{frequency_hz, zero_dynamics};
use flexdae_sim::scenario::{Scenario, scenario};
use flexdae_solver::{Feedforward, Options};
use nalgebra::{Complex, SVector};
use serde_json::{Value, json};
use std::path::Path;

/// What `flexdae zeros` was asked.
pub struct Request<'a> {
    pub spec: &'a Path,
    pub h: f64,
    pub steps: usize,
    /// Analyse every this many samples.
    pub every: usize,
}

struct Zeros<'a> {
    request: &'a Request<'a>,
}

/// The pole with the largest real part and the list of unstable ones.
fn summary(t: f64, poles: &[Complex<f64>]) -> Value {
    let pole = |p: &Complex<f64>| json!({"real_per_s": p.re, "frequency_hz": frequency_hz(p)});
    let worst = poles.first().map_or(Value::Null, pole);
    let unstable: Vec<Value> = poles.iter().filter(|p| p.re > 0.0 && p.im >= 0.0).map(pole).collect();
    json!({"t": t, "worst": worst, "unstable": unstable})
}

impl RobotVisitor for Zeros<'_> {
    type Output = Result<String, String>;

    fn visit<const N: usize, const M: usize, R: Model<N, M>>(self, robot: R) -> Self::Output {
        let Request { h, steps, every, .. } = *self.request;
        let Scenario { x0, z } = scenario(&robot, h, steps)?;
        let analyse = |t: f64, x: &flexdae_model::State<N, M>, a_a: &SVector<f64, N>| match zero_dynamics(&robot, x, a_a) {
            Ok(poles) => summary(t, &poles),
            Err(e) => json!({"t": t, "error": e.to_string()}),
        };
        let mut samples = vec![analyse(0.0, &x0, &SVector::zeros())];
        let mut ffw = Feedforward::new(robot.clone(), h, 1, x0, 0.0, Options::default()).map_err(|e| e.to_string())?;
        let mut stopped = Value::Null;
        for (k, zk) in z.iter().enumerate().skip(1) {
            match ffw.step(zk) {
                Ok(sample) if k % every == 0 => samples.push(analyse(sample.t, &sample.state, &sample.a_a)),
                Ok(_) => {}
                Err(e) => {
                    stopped = json!(e.to_string());
                    break;
                }
            }
        }
        let report = json!({
            "robot": R::INFO.name,
            "h": h,
            "zero_dynamics_order": 2 * (N - M),
            "samples": samples,
            "feedforward_stopped": stopped,
        });
        Ok(report.to_string())
    }
}

/// Run `flexdae zeros`.
pub fn run(request: &Request<'_>) -> Result<String, String> {
    if !(request.h.is_finite() && request.h > 0.0) || request.steps == 0 || request.every == 0 {
        return Err("--h, --steps and --every must be positive".into());
    }
    let robot = resolve(request.spec)?;
    robot.visit(Zeros { request })
}
