//! `flexdae bench` prints one JSON object with the documented fields, and its
//! export is what the CasADi peer reads.

use serde_json::Value;
use std::path::Path;
use std::process::Command;

#[test]
fn prints_the_timing_fields_and_exports_the_run() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let scratch = tempfile::Builder::new().prefix("flexdae-bench-").tempdir().unwrap();
    let export = scratch.path().join("export");
    let out = Command::new(env!("CARGO_BIN_EXE_flexdae"))
        .args(["bench", "--spec"])
        .arg(repo.join("robot-specs/planar5dof.yaml"))
        .args(["--h", "0.001", "--order", "2", "--steps", "50", "--repeats", "3", "--export"])
        .arg(&export)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["robot"], "planar5dof");
    assert_eq!(json["order"], 2);
    assert_eq!(json["steps"], 50);
    for field in ["ns_per_step_median", "ns_per_step_p99", "ns_per_step_max", "newton_iterations_mean", "newton_matrix_refreshes_mean"] {
        assert!(json[field].as_f64().is_some_and(|v| v > 0.0), "{field}: {}", json[field]);
    }
    assert!(json["ns_per_step_median"].as_f64() <= json["ns_per_step_max"].as_f64());
    let lines = |name: &str| std::fs::read_to_string(export.join(name)).unwrap().lines().count();
    assert_eq!(lines("reference.csv"), 51);
    assert_eq!(lines("flexdae_u.csv"), 50);
    assert_eq!(lines("initial_state.csv"), 1);
    assert_eq!(lines("parameters.csv"), 53);
}
