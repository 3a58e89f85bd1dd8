//! `flexdae zeros` tells a minimum-phase robot from a non-minimum-phase one.

use serde_json::Value;
use std::path::Path;
use std::process::Command;

fn zeros(spec: &str) -> Value {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_flexdae"))
        .args(["zeros", "--spec"])
        .arg(repo.join("robot-specs").join(spec))
        .args(["--steps", "200", "--every", "50"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn the_paper_robot_is_minimum_phase_along_the_circle() {
    let json = zeros("planar5dof.yaml");
    assert_eq!(json["zero_dynamics_order"], 2);
    assert!(json["feedforward_stopped"].is_null());
    let samples = json["samples"].as_array().unwrap();
    assert_eq!(samples.len(), 5, "t = 0 and every 50 samples");
    for s in samples {
        assert!(s["unstable"].as_array().unwrap().is_empty(), "{s}");
        let worst = s["worst"]["real_per_s"].as_f64().unwrap();
        assert!((-1.0..-0.3).contains(&worst), "{s}");
    }
}

#[test]
fn the_spatial_robot_is_not_and_its_feedforward_stops() {
    let json = zeros("spatial3r.yaml");
    assert!(!json["samples"][0]["unstable"].as_array().unwrap().is_empty());
    assert!(json["feedforward_stopped"].as_str().is_some_and(|e| e.contains("t = ")), "{}", json["feedforward_stopped"]);
}
