//! Every malformed input of `tests/bad-inputs/` (reference CSVs, `eval` state
//! files, experiment files, specs, parameter files, motor data, URDFs and
//! their elasticity overlays) and every invalid spec fixture of
//! `tests/specs/invalid/`, through the command that reads it: exit code 2, no
//! panic, a message that names the file and says what is wrong
//! (`tests/bad-inputs/expected.tsv`), within seconds. Then a spec and an
//! experiment file of 100 MB, refused unread.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

fn flexdae(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flexdae")).current_dir(repo()).args(args).output().unwrap()
}

/// The command that reads a bad input of folder `kind`.
fn command_for(kind: &str, file: &str, scratch: &Path) -> Vec<String> {
    let out = scratch.join("out").display().to_string();
    let states = scratch.join("states.json").display().to_string();
    let owned = |v: &[&str]| v.iter().map(|s| s.to_string()).collect();
    match kind {
        "references" => {
            owned(&["ffw", "--spec", "robot-specs/planar5dof.yaml", "--reference", file, "--h", "0.001", "--initial-configuration", "0,0.3,0", "--out", &out])
        }
        "states" => owned(&["eval", "--spec", "robot-specs/planar5dof.yaml", "--states", file]),
        "experiments" => owned(&["demo", "--experiment", file, "--out", &out]),
        "specs" => owned(&["eval", "--spec", file, "--states", &states]),
        "parameters" => {
            let reference = scratch.join("rest.csv").display().to_string();
            owned(&[
                "ffw",
                "--spec",
                "robot-specs/planar5dof.yaml",
                "--reference",
                &reference,
                "--h",
                "0.001",
                "--initial-configuration",
                "0,0.3,0",
                "--out",
                &out,
                "--parameters",
                file,
            ])
        }
        "motor-data" => {
            let estimate = scratch.join("P.json").display().to_string();
            owned(&["identify", "--spec", "robot-specs/planar5dof.yaml", "--data", file, "--parameters", "rb3.mass", "--out", &estimate])
        }
        "urdfs" => owned(&["import-urdf", file, "--elasticity", "tests/urdf/oddities.overlay.yaml", "--out", &out]),
        "overlays" => owned(&["import-urdf", "tests/urdf/oddities.urdf", "--elasticity", file, "--out", &out]),
        other => panic!("no command for {other}"),
    }
}

/// Runs the command; the failure text if it does not fail as it should.
fn refused_cleanly(args: &[String], file: &str, expected: &str) -> Option<String> {
    let started = Instant::now();
    let output = flexdae(&args.iter().map(String::as_str).collect::<Vec<_>>());
    let elapsed = started.elapsed();
    let stderr = String::from_utf8_lossy(&output.stderr);
    let ok = output.status.code() == Some(2)
        && stderr.starts_with(&format!("{file}: "))
        && stderr.contains(expected)
        && !stderr.contains("panicked")
        && elapsed < Duration::from_secs(10);
    (!ok).then(|| format!("{file}: exit {:?} after {elapsed:?}, stderr {stderr:?} (expected {expected:?})", output.status.code()))
}

/// A scratch folder (removed when dropped) with a states file and a reference at rest.
fn scratch() -> tempfile::TempDir {
    let scratch = tempfile::Builder::new().prefix("flexdae-bad-inputs-").tempdir().unwrap();
    let dir = scratch.path();
    std::fs::write(dir.join("states.json"), "{\"states\": []}").unwrap();
    // the planar robot at rest at its start, 20 samples at 1 ms
    let (x, z) = (1.0 + 1.2 * 0.3_f64.cos(), -1.2 * 0.3_f64.sin());
    let rows: String = (0..20).map(|k| format!("{},{x},{z}\n", k as f64 * 0.001)).collect();
    std::fs::write(dir.join("rest.csv"), format!("t,z1,z2\n{rows}")).unwrap();
    scratch
}

#[test]
fn every_bad_input_is_refused_with_the_file_and_what_is_wrong() {
    let scratch_dir = scratch();
    let dir = scratch_dir.path();
    let manifest = std::fs::read_to_string(repo().join("tests/bad-inputs/expected.tsv")).unwrap();
    let cases: Vec<(&str, &str)> = manifest.lines().filter(|l| !l.starts_with('#')).map(|l| l.split_once('\t').unwrap()).collect();
    // every file of the corpus is in the manifest
    for kind in ["references", "states", "experiments", "specs", "parameters", "motor-data", "urdfs", "overlays"] {
        for entry in std::fs::read_dir(repo().join("tests/bad-inputs").join(kind)).unwrap() {
            let name = format!("{kind}/{}", entry.unwrap().file_name().to_string_lossy());
            assert!(cases.iter().any(|(path, _)| *path == name), "{name} is not in expected.tsv");
        }
    }
    let mut failures: Vec<String> = Vec::new();
    for (path, expected) in &cases {
        let file = format!("tests/bad-inputs/{path}");
        let kind = path.split('/').next().unwrap();
        failures.extend(refused_cleanly(&command_for(kind, &file, dir), &file, expected));
    }
    // the shared spec fixtures, through the command line
    let mut fixtures = 0;
    for entry in std::fs::read_dir(repo().join("tests/specs/invalid")).unwrap() {
        let file = format!("tests/specs/invalid/{}", entry.unwrap().file_name().to_string_lossy());
        let text = std::fs::read_to_string(repo().join(&file)).unwrap();
        let expected = text.lines().next().unwrap().trim_start_matches("# expect: ").to_owned();
        failures.extend(refused_cleanly(&command_for("specs", &file, dir), &file, &expected));
        fixtures += 1;
    }
    println!("{} bad inputs and {fixtures} invalid spec fixtures refused", cases.len());
    assert!(cases.len() + fixtures >= 60);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn files_of_100_mb_are_refused_unread() {
    let scratch_dir = scratch();
    let dir = scratch_dir.path();
    let big = "# padding\n".repeat(10 << 20);
    for (name, kind, expected) in [("big_spec.yaml", "specs", "a spec is a few kB"), ("big_experiment.yaml", "experiments", "an experiment file is a few kB")] {
        let path = dir.join(name);
        std::fs::write(&path, &big).unwrap();
        let file = path.display().to_string();
        let failure = refused_cleanly(&command_for(kind, &file, dir), &file, expected);
        std::fs::remove_file(&path).unwrap();
        assert!(failure.is_none(), "{}", failure.unwrap_or_default());
    }
}
