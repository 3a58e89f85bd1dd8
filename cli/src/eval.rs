//! `flexdae eval`: model functions at given states, as JSON.

use crate::robot::resolve;
use flexdae_model::{Model, RobotInfo, State};
use flexdae_robots::RobotVisitor;
use nalgebra::{SMatrix, SVector};
use serde::Deserialize;
use serde_json::{Value, json};
use std::path::Path;

/// One input state, as read (lengths are checked against the robot).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateInput {
    /// Arm positions.
    pub q_a: Vec<f64>,
    /// Motor positions.
    pub q_m: Vec<f64>,
    /// Arm speeds.
    pub v_a: Vec<f64>,
    /// Motor speeds.
    pub v_m: Vec<f64>,
    /// Arm accelerations.
    pub a_a: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StatesFile {
    states: Vec<StateInput>,
}

fn check_states(file: &StatesFile, info: &RobotInfo, source: &str) -> Result<(), String> {
    let (n, m) = (info.dofs.len(), info.motors.len());
    let mut problems = Vec::new();
    for (i, s) in file.states.iter().enumerate() {
        for (field, values, len) in [("q_a", &s.q_a, n), ("q_m", &s.q_m, m), ("v_a", &s.v_a, n), ("v_m", &s.v_m, m), ("a_a", &s.a_a, n)] {
            if values.len() != len {
                problems.push(format!("{source}: states[{i}].{field}: expected {len} numbers, got {}", values.len()));
            } else if let Some(k) = values.iter().position(|v| !v.is_finite()) {
                problems.push(format!("{source}: states[{i}].{field}[{k}]: not a finite number"));
            }
        }
    }
    if problems.is_empty() { Ok(()) } else { Err(problems.join("\n")) }
}

fn rows<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Value {
    json!((0..R).map(|i| (0..C).map(|j| m[(i, j)]).collect::<Vec<_>>()).collect::<Vec<_>>())
}

fn list<const K: usize>(v: &SVector<f64, K>) -> Value {
    json!(v.as_slice())
}

struct Evaluate<'a> {
    states: &'a [StateInput],
}

impl RobotVisitor for Evaluate<'_> {
    type Output = Result<Vec<Value>, String>;

    fn visit<const N: usize, const M: usize, R: Model<N, M>>(self, robot: R) -> Self::Output {
        let mut results = Vec::with_capacity(self.states.len());
        for (i, s) in self.states.iter().enumerate() {
            let x = State::<N, M> {
                q_a: SVector::from_column_slice(&s.q_a),
                q_m: SVector::from_column_slice(&s.q_m),
                v_a: SVector::from_column_slice(&s.v_a),
                v_m: SVector::from_column_slice(&s.v_m),
            };
            let a_a = SVector::from_column_slice(&s.a_a);
            let (tau_a, tau_m) = robot.spring_forces(&x);
            let (position, rotation) = robot.tool_pose(&x.q_a);
            let result = json!({
                "M_a": rows(&robot.mass_matrix(&x.q_a)),
                "c": list(&robot.coriolis(&x.q_a, &x.v_a)),
                "g": list(&robot.gravity(&x.q_a)),
                "tau_a": list(&tau_a),
                "tau_m": list(&tau_m),
                "arm_residual": list(&robot.arm_residual(&x, &a_a)),
                "tool_position": list(&position),
                "tool_rotation": rows(&rotation),
                "Z": list(&robot.output(&x.q_a)),
                "dZ_dq_a": rows(&robot.output_jacobian(&x.q_a)),
            });
            if !all_finite(&result) {
                return Err(format!("states[{i}]: the model gives non-finite values at this state"));
            }
            results.push(result);
        }
        Ok(results)
    }
}

fn all_finite(v: &Value) -> bool {
    match v {
        Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
        Value::Array(a) => a.iter().all(all_finite),
        Value::Object(o) => o.values().all(all_finite),
        Value::Null => false,
        _ => true,
    }
}

/// The states of an `eval` states file's text, checked against the robot
/// `info` (lengths, finite numbers); `source` names the file in messages.
pub fn parse_states(text: &str, source: &str, info: &RobotInfo) -> Result<Vec<StateInput>, String> {
    let file: StatesFile = serde_json::from_str(text).map_err(|e| format!("{source}: {e}"))?;
    check_states(&file, info, source)?;
    Ok(file.states)
}

/// Run `flexdae eval`; the JSON text on success, the error lines otherwise.
pub fn run(spec_path: &Path, states_path: &Path) -> Result<String, String> {
    let robot = resolve(spec_path)?;
    let source = states_path.display().to_string();
    let text = std::fs::read_to_string(states_path).map_err(|e| format!("{source}: cannot read file: {e}"))?;
    let states = parse_states(&text, &source, robot.info)?;
    let results = flexdae_robots::visit(robot.info.name, &robot.parameters, Evaluate { states: &states })
        .ok_or_else(|| format!("robot {} is listed but cannot be built", robot.info.name))?
        .map_err(|e| format!("{}: {e}", spec_path.display()))??;
    let output = json!({ "robot": robot.spec.name, "results": results });
    Ok(serde_json::to_string_pretty(&output).expect("JSON values serialise"))
}
