//! `flexdae demo-industrial` on a short version of the industrial experiment:
//! the stable-inversion feedforwards track where the causal one fails, and
//! the flexible-joint feedforward and PID alone lag behind.

use serde_json::Value;
use std::path::Path;
use std::process::Command;

#[test]
fn stable_inversion_tracks_the_industrial_robot_where_causal_feedforward_fails() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let scratch = tempfile::Builder::new().prefix("flexdae-demo-industrial-").tempdir().unwrap();
    let dir = scratch.path();
    // a quarter of a 20 mm circle, nominal tool only: the full experiment with shorter legs
    let full = std::fs::read_to_string(repo.join("experiments/industrial.yaml")).unwrap();
    let short = full
        .replace("robot: ../robot-specs/industrial6.yaml", &format!("robot: {}", repo.join("robot-specs/industrial6.yaml").display()))
        .replace(
            "flexible_joint_robot: ../robot-specs/industrial6_fj.yaml",
            &format!("flexible_joint_robot: {}", repo.join("robot-specs/industrial6_fj.yaml").display()),
        )
        .replace("radius: 0.05", "radius: 0.02")
        .replace("speed: 0.5", "speed: 0.2")
        .replace("acceleration: 5.0", "acceleration: 4.0")
        .replace("ramp_time: 0.1", "ramp_time: 0.05")
        .replace("turns: 1.0", "turns: 0.25")
        .replace("settle_time: 0.1", "settle_time: 0.02")
        .replace("tool_mass_factors: [1.0, 0.9, 1.1]", "tool_mass_factors: [1.0]");
    std::fs::write(dir.join("short.yaml"), short).unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_flexdae"))
        .args(["demo-industrial", "--experiment"])
        .arg(dir.join("short.yaml"))
        .arg("--out")
        .arg(dir)
        .output()
        .unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let cases: Vec<Value> = serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    let case = |method: &str| cases.iter().find(|c| c["method"] == method).unwrap_or_else(|| panic!("no {method} in {cases:?}"));
    let error = |method: &str| case(method)["max_path_error_mm"].as_f64().unwrap_or(f64::NAN);
    println!("{}", String::from_utf8_lossy(&output.stdout));
    assert!(error("noncausal") < 1e-3 && case("noncausal")["max_orientation_error_mrad"].as_f64().unwrap() < 1e-3, "{cases:?}");
    assert!(case("noncausal")["pre_actuation_ms"].as_f64().unwrap() > 10.0);
    assert!(error("preview") < 0.05, "{cases:?}");
    assert!(case("causal-bdf4")["failure"].as_str().is_some_and(|why| why.contains("t = ")), "{cases:?}");
    assert!(error("fjffw") > 10.0 * error("preview") && error("pid") > 100.0 * error("preview"), "{cases:?}");
    for file in ["table.txt", "path_plane.svg", "path_error.svg", "torques.svg", "signals/noncausal_mass100pct.csv"] {
        assert!(dir.join(file).exists(), "{file}");
    }
}
