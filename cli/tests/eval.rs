//! `flexdae eval` end to end: picking the model by structure, parameters from
//! the spec, JSON in and out, and clear errors.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

fn eval(spec: &Path, states: &str) -> Output {
    let scratch_dir = scratch();
    let dir = scratch_dir.path();
    let states_path = dir.join("states.json");
    std::fs::write(&states_path, states).unwrap();
    Command::new(env!("CARGO_BIN_EXE_flexdae")).args(["eval", "--spec"]).arg(spec).arg("--states").arg(&states_path).output().unwrap()
}

/// A scratch folder, removed when dropped.
fn scratch() -> tempfile::TempDir {
    tempfile::Builder::new().prefix("flexdae-eval-").tempdir().unwrap()
}

const STATE: &str = r#"{"q_a": [0.1, 0.3, -0.2], "q_m": [0.1, 0.3], "v_a": [0.5, -0.2, 0.1], "v_m": [0.4, 0.0], "a_a": [1, 2, 3]}"#;

fn planar() -> PathBuf {
    repo().join("robot-specs/planar5dof.yaml")
}

/// Output into a pipe whose reader has gone (`flexdae eval ... | head`) ends
/// quietly: no panic, no backtrace.
#[test]
fn a_closed_output_pipe_is_no_panic() {
    let scratch_dir = scratch();
    let states_path = scratch_dir.path().join("states.json");
    let states = format!(r#"{{"states": [{}]}}"#, vec![STATE; 200].join(", "));
    std::fs::write(&states_path, states).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_flexdae"))
        .args(["eval", "--spec"])
        .arg(planar())
        .arg("--states")
        .arg(&states_path)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.code().is_some_and(|c| c == 0) && !stderr.contains("panicked"), "{:?}: {stderr}", out.status);
}

#[test]
fn evaluates_every_state_in_order() {
    let states = format!(r#"{{"states": [{STATE}, {}]}}"#, STATE.replace("0.1, 0.3, -0.2", "0.0, 0.0, 0.0"));
    let out = eval(&planar(), &states);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["robot"], "planar5dof");
    let results = json["results"].as_array().unwrap();
    assert_eq!(results.len(), 2);
    for key in ["M_a", "c", "g", "tau_a", "tau_m", "arm_residual", "tool_position", "tool_rotation", "Z", "dZ_dq_a"] {
        assert!(results[0].get(key).is_some(), "missing {key}");
    }
    // zero configuration: links along x, tool at 1 + 1 + 0.2
    let z = &results[1]["Z"];
    assert!((z[0].as_f64().unwrap() - 2.2).abs() < 1e-12 && z[1].as_f64().unwrap().abs() < 1e-12, "{z}");
    let m = &results[0]["M_a"];
    assert_eq!(m.as_array().unwrap().len(), 3);
    assert_eq!(m[0][1], m[1][0]);
    assert_eq!(results[0]["dZ_dq_a"].as_array().unwrap().len(), 2); // M rows of N
    assert_eq!(results[0]["dZ_dq_a"][0].as_array().unwrap().len(), 3);
}

#[test]
fn parameters_come_from_the_spec_and_structure_picks_the_model() {
    let text = std::fs::read_to_string(planar()).unwrap();
    let heavier = text.replace("name: planar5dof", "name: my_arm").replace("mass: 200.0", "mass: 210.0");
    let scratch_dir = scratch();
    let dir = scratch_dir.path();
    let spec = dir.join("my_arm.yaml");
    std::fs::write(&spec, heavier).unwrap();
    let states = format!(r#"{{"states": [{STATE}]}}"#);
    let (nominal, heavy) = (eval(&planar(), &states), eval(&spec, &states));
    assert!(heavy.status.success(), "{}", String::from_utf8_lossy(&heavy.stderr));
    let (a, b): (Value, Value) = (serde_json::from_slice(&nominal.stdout).unwrap(), serde_json::from_slice(&heavy.stdout).unwrap());
    assert_eq!(b["robot"], "my_arm");
    // M_a(3,3) = J3 + m3 * 0.1^2 grows by 10 kg * 0.01 m^2
    let diff = b["results"][0]["M_a"][2][2].as_f64().unwrap() - a["results"][0]["M_a"][2][2].as_f64().unwrap();
    assert!((diff - 0.1).abs() < 1e-9, "{diff}");
}

#[test]
fn a_spec_without_generated_model_names_the_command() {
    let text = std::fs::read_to_string(planar()).unwrap();
    let other = text.replace("{axis: ry, kind: elastic", "{axis: rx, kind: elastic");
    let scratch_dir = scratch();
    let dir = scratch_dir.path();
    let spec = dir.join("other.yaml");
    std::fs::write(&spec, other).unwrap();
    let out = eval(&spec, &format!(r#"{{"states": [{STATE}]}}"#));
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no generated model has this spec's structure"), "{err}");
    assert!(err.contains(&format!("make generate ROBOT={}", spec.display())), "{err}");
}

#[test]
fn bad_states_are_named() {
    let short = STATE.replace("\"v_a\": [0.5, -0.2, 0.1]", "\"v_a\": [0.5, -0.2]");
    let out = eval(&planar(), &format!(r#"{{"states": [{STATE}, {short}]}}"#));
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("states[1].v_a: expected 3 numbers, got 2"), "{err}");
    assert!(out.stdout.is_empty());

    let unknown = eval(&planar(), r#"{"states": [{"q": [1]}]}"#);
    assert_eq!(unknown.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&unknown.stderr).contains("unknown field `q`"));
}

#[test]
fn malformed_specs_get_one_line_per_problem_and_no_panic() {
    let spec = repo().join("tests/specs/invalid/cubic_spring_keys.yaml");
    let out = eval(&spec, &format!(r#"{{"states": [{STATE}]}}"#));
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 2, "{err}");
    assert!(lines.iter().all(|l| l.starts_with(&spec.display().to_string())), "{err}");
    assert!(!err.contains("panicked"));
}
