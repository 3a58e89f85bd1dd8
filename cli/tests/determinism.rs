//! The CLI gives the library's numbers bit for bit, and the same inputs the
//! same outputs from run to run.

use flexdae_inversion::{NoncausalOptions, solve_noncausal};
use flexdae_model::Model;
use flexdae_planar5dof::Planar5dof;
use flexdae_solver::{Options, initial_state_at_rest, solve_trajectory};
use flexdae_spatial3r::Spatial3r;
use nalgebra::{SVector, Vector3};
use std::path::Path;
use std::process::Command;

/// A scratch folder, removed when dropped.
fn scratch(name: &str) -> tempfile::TempDir {
    tempfile::Builder::new().prefix(&format!("flexdae-determinism-{name}-")).tempdir().unwrap()
}

/// The reference as CSV (shortest round-trip digits, as the CLI reads them back exactly).
fn write_reference<const M: usize>(path: &Path, h: f64, z: &[SVector<f64, M>]) {
    let header: Vec<String> = std::iter::once("t".to_owned()).chain((1..=M).map(|i| format!("z{i}"))).collect();
    let mut s = header.join(",") + "\n";
    for (k, zk) in z.iter().enumerate() {
        let row: Vec<String> = std::iter::once(k as f64 * h).chain(zk.iter().copied()).map(|v| v.to_string()).collect();
        s += &(row.join(",") + "\n");
    }
    std::fs::write(path, s).unwrap();
}

/// `flexdae ffw` on `robot-specs/SPEC`: the output CSV's text and its torque columns.
fn cli(spec: &str, dir: &Path, h: f64, m: usize, extra: &[&str]) -> (String, Vec<Vec<f64>>) {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let out = dir.join("out.csv");
    let status = Command::new(env!("CARGO_BIN_EXE_flexdae"))
        .args(["ffw", "--spec"])
        .arg(repo.join("robot-specs").join(spec))
        .arg("--reference")
        .arg(dir.join("z.csv"))
        .args(["--h", &h.to_string(), "--out"])
        .arg(&out)
        .args(extra)
        .output()
        .unwrap();
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    let text = std::fs::read_to_string(out).unwrap();
    let u = text.lines().skip(1).map(|l| l.split(',').skip(1).take(m).map(|v| v.parse().unwrap()).collect()).collect();
    (text, u)
}

fn same_bits<const M: usize>(cli: &[Vec<f64>], library: &[SVector<f64, M>]) -> bool {
    cli.len() == library.len() && cli.iter().zip(library).all(|(a, b)| a.iter().zip(b.iter()).all(|(x, y)| x.to_bits() == y.to_bits()))
}

#[test]
fn the_causal_cli_is_the_library_bit_for_bit() {
    let scratch_dir = scratch("causal");
    let dir = scratch_dir.path();
    let robot = Planar5dof::nominal();
    let guess = Vector3::new(0.0, 0.3, 0.0);
    let h = 0.0005;
    let z0 = robot.output(&guess);
    let z: Vec<SVector<f64, 2>> = (0..=400).map(|k| z0 + SVector::from([-0.01, 0.005]) * (1.0 - (-(k as f64) / 80.0).exp()).powi(5)).collect();
    write_reference(&dir.join("z.csv"), h, &z);
    let x0 = initial_state_at_rest(&robot, &z[0], &guess).unwrap();
    let library = solve_trajectory(robot, h, 4, x0, 0.0, &z, Options::default()).unwrap();
    let (first, u) = cli("planar5dof.yaml", dir, h, 2, &["--order", "4", "--initial-configuration", "0,0.3,0"]);
    assert!(same_bits(&u, &library.u), "the CLI's torques differ from the library's");
    let (second, _) = cli("planar5dof.yaml", dir, h, 2, &["--order", "4", "--initial-configuration", "0,0.3,0"]);
    assert_eq!(first, second, "two runs differ");
}

#[test]
fn the_noncausal_cli_is_the_library_bit_for_bit() {
    let scratch_dir = scratch("noncausal");
    let dir = scratch_dir.path();
    let robot = Spatial3r::nominal();
    let guess = SVector::<f64, 8>::from_fn(|k, _| if Spatial3r::INFO.motors.contains(&Spatial3r::INFO.dofs[k]) { 0.3 } else { 0.0 });
    let h = 0.0005;
    let z0 = robot.output(&guess);
    let z: Vec<SVector<f64, 3>> = (0..=300)
        .map(|k| {
            let s = (k as f64 / 200.0).min(1.0);
            z0 + Vector3::new(0.0, 0.01, 0.005) * (s * s * s * (10.0 - 15.0 * s + 6.0 * s * s))
        })
        .collect();
    write_reference(&dir.join("z.csv"), h, &z);
    let x0 = initial_state_at_rest(&robot, &z[0], &guess).unwrap();
    let options = NoncausalOptions { post_actuation: Some(0.05), ..NoncausalOptions::default() };
    let library = solve_noncausal(&robot, h, 4, &z, &x0.q_a, &options).unwrap();
    let extra = ["--noncausal", "--post-actuation", "0.05", "--initial-configuration", "0.3,0,0,0.3,0,0,0.3,0"];
    let (first, u) = cli("spatial3r.yaml", dir, h, 3, &extra);
    assert!(same_bits(&u, &library.u), "the CLI's torques differ from the library's");
    let (second, _) = cli("spatial3r.yaml", dir, h, 3, &extra);
    assert_eq!(first, second, "two runs differ");
}
