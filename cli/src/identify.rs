//! `flexdae identify`: model parameters from a controller's motor data
//! (`sim::identification`), written as a parameter file that `ffw`, `bench`
//! and `demo` take with `--parameters`.

use crate::robot::resolve;
use flexdae_model::Model;
use flexdae_robots::RobotVisitor;
use flexdae_sim::identification::{IdentifyOptions, identify, read_motor_data};
use serde_json::{Map, Value, json};
use std::path::Path;

/// What `flexdae identify` was asked.
pub struct Request<'a> {
    pub spec: &'a Path,
    /// Motor data: `t,u1..uM,qm1..qmM[,vm1..vmM]`.
    pub data: &'a Path,
    /// Names of the parameters to estimate.
    pub parameters: &'a [String],
    /// The parameter file to write.
    pub out: &'a Path,
    /// BDF order of the arm simulation.
    pub order: usize,
}

impl RobotVisitor for &Request<'_> {
    type Output = Result<String, String>;

    fn visit<const N: usize, const M: usize, R: Model<N, M>>(self, robot: R) -> Self::Output {
        let data = read_motor_data::<M>(self.data)?;
        let names: Vec<&str> = self.parameters.iter().map(String::as_str).collect();
        let options = IdentifyOptions { order: self.order, ..IdentifyOptions::default() };
        let estimate = identify(&robot, &data, &names, &options).map_err(|e| format!("{}: {e}", self.data.display()))?;
        let (mut values, mut std) = (Map::new(), Map::new());
        let mut lines = Vec::new();
        for ((name, value), sigma) in estimate.names.iter().zip(&estimate.values).zip(&estimate.std) {
            let nominal = R::INFO.parameter_index(name).map_or(f64::NAN, |i| robot.parameters()[i]);
            lines.push(format!("{name} = {value:.6} +- {sigma:.2e} (spec {nominal})"));
            values.insert(name.clone(), json!(value));
            std.insert(name.clone(), json!(sigma));
        }
        let file = json!({ "parameters": Value::Object(values), "std": Value::Object(std) });
        let text = serde_json::to_string_pretty(&file).map_err(|e| e.to_string())? + "\n";
        std::fs::write(self.out, text).map_err(|e| format!("{}: {e}", self.out.display()))?;
        Ok(format!(
            "{}\n{} samples at h = {} s, {} Gauss-Newton iterations, condition number {:.2e}, torque residual rms {:.3?} N m; written to {}",
            lines.join("\n"),
            data.u.len(),
            data.h,
            estimate.iterations,
            estimate.condition,
            estimate.rms_residual,
            self.out.display()
        ))
    }
}

/// Run `flexdae identify`.
pub fn run(request: &Request<'_>) -> Result<String, String> {
    if request.parameters.is_empty() {
        return Err("--parameters: name at least one parameter".into());
    }
    resolve(request.spec)?.visit(request)
}
