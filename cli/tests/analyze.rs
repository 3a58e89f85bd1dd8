//! `flexdae analyze` end to end: the JSON fields, the Bode plots, and a
//! configuration of the wrong length refused.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

fn analyze(spec: &str, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flexdae")).args(["analyze", "--spec"]).arg(repo().join("robot-specs").join(spec)).args(extra).output().unwrap()
}

#[test]
fn the_paper_robot_as_json_with_its_bode_plots() {
    let scratch = tempfile::Builder::new().prefix("flexdae-analyze-").tempdir().unwrap();
    let out = scratch.path().join("plots");
    let output = analyze("planar5dof.yaml", &["--configuration", "0,0.3", "--json", "--out", out.to_str().unwrap()]);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let report: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let free = report["modes_motors_free"].as_array().unwrap();
    let locked = report["modes_motors_locked"].as_array().unwrap();
    // the paper's Fig. 4: 5.17 Hz with the motors free, 1.31 Hz locked
    let first = |modes: &[serde_json::Value]| modes.iter().find(|m| m["damping"].is_f64()).unwrap()["frequency_hz"].as_f64().unwrap();
    assert!((first(free) - 5.17).abs() < 0.01 && (first(locked) - 1.31).abs() < 0.01, "{report}");
    assert_eq!(report["zeros"].as_array().unwrap().len(), 4);
    assert_eq!(report["minimum_phase"], serde_json::json!(true));
    assert_eq!(report["decoupling_rank"], serde_json::json!(2));
    assert_eq!(report["decoupling_singular_values"].as_array().unwrap().len(), 2);
    for plot in ["bode_motor.svg", "bode_tool.svg"] {
        assert!(std::fs::read_to_string(out.join(plot)).unwrap().starts_with("<svg"), "{plot}");
    }
}

#[test]
fn a_non_minimum_phase_verdict_and_a_wrong_configuration() {
    let output = analyze("spatial3r.yaml", &["--configuration", "0.3,0.3,0.3"]);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    assert!(String::from_utf8_lossy(&output.stdout).contains("NOT minimum phase"));
    let output = analyze("spatial3r.yaml", &["--configuration", "0.3,0.3"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("--configuration: 2 values for the 3 motors of spatial3r"));
}
