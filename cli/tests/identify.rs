//! `flexdae identify` end to end: the paper robot's tool mass from the motor
//! data of a plant whose tool is 10 kg heavier than the spec's, measured with
//! noise; the parameter file it writes is one `--parameters` takes; a
//! parameter the motion does not excite, an unknown name and a malformed file
//! are refused.

use flexdae_model::Model;
use flexdae_planar5dof::Planar5dof;
use flexdae_sim::identification::{excitation_run, measured, motor_data_csv};
use flexdae_sim::pid::PidGains;
use nalgebra::SVector;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

fn flexdae(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flexdae")).current_dir(repo()).args(args).output().unwrap()
}

/// Four seconds of excitation with the plant's tool 10 kg heavier, 1 % torque noise, a 20-bit encoder behind 1:100.
fn write_data(dir: &Path) -> PathBuf {
    let robot = Planar5dof::nominal();
    let mut parameters = robot.parameters().to_vec();
    parameters[Planar5dof::INFO.parameter_index("rb3.mass").unwrap()] += 10.0;
    let m_m = robot.dynamics_terms(&flexdae_model::State::zeros()).m_m;
    let gains: [PidGains; 2] = std::array::from_fn(|j| PidGains::triple_pole(m_m[j], 20.0));
    let plant = Planar5dof::from_parameters(&parameters).unwrap();
    let data = excitation_run(plant, &SVector::from([0.0, 0.3]), (0.2, &[0.75, 1.1], 4.0), 0.0005, &gains).unwrap();
    let data = measured(&data, 0.01, 2.0 * std::f64::consts::PI / (1u64 << 20) as f64 / 100.0, 3).unwrap();
    let path = dir.join("motor_data.csv");
    std::fs::write(&path, motor_data_csv(&data)).unwrap();
    path
}

#[test]
fn the_tool_mass_is_identified_and_the_file_feeds_the_feedforward() {
    let dir = tempfile::tempdir().unwrap();
    let data = write_data(dir.path());
    let out = dir.path().join("P.json");
    let args =
        ["identify", "--spec", "robot-specs/planar5dof.yaml", "--data", data.to_str().unwrap(), "--parameters", "rb3.mass", "--out", out.to_str().unwrap()];
    let output = flexdae(&args);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let file: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let (mass, std) = (file["parameters"]["rb3.mass"].as_f64().unwrap(), file["std"]["rb3.mass"].as_f64().unwrap());
    assert!((mass - 210.0).abs() < 4.0 * std && std < 0.05, "rb3.mass = {mass} +- {std}, the plant's is 210");
    let bench = flexdae(&["bench", "--spec", "robot-specs/planar5dof.yaml", "--steps", "20", "--repeats", "1", "--parameters", out.to_str().unwrap()]);
    assert!(bench.status.success(), "{}", String::from_utf8_lossy(&bench.stderr));
}

#[test]
fn what_cannot_be_identified_is_refused_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let data = write_data(dir.path());
    let out = dir.path().join("P.json");
    let run = |names: &str, data: &Path| {
        flexdae(&["identify", "--spec", "robot-specs/planar5dof.yaml", "--data", data.to_str().unwrap(), "--parameters", names, "--out", out.to_str().unwrap()])
    };
    let unexcited = run("rb3.mass,rb3.inertia.xx", &data);
    let message = String::from_utf8_lossy(&unexcited.stderr);
    assert_eq!(unexcited.status.code(), Some(2));
    assert!(message.contains("do not excite rb3.inertia.xx") && message.contains("condition number"), "{message}");
    let unknown = run("rb3.weight", &data);
    assert!(String::from_utf8_lossy(&unknown.stderr).contains("rb3.weight is not a parameter"), "{}", String::from_utf8_lossy(&unknown.stderr));
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "t,u1,u2,qm1\n0,1,2,3\n").unwrap();
    let malformed = run("rb3.mass", &bad);
    let message = String::from_utf8_lossy(&malformed.stderr);
    assert!(malformed.status.code() == Some(2) && message.contains("bad.csv: header must be 't,u1,u2,qm1,qm2'"), "{message}");
    assert!(!out.exists(), "a refused fit writes no file");
}
