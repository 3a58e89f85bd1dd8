//! The C and C++ examples, compiled with gcc and g++ against the paper
//! robot's static C library (written and built as `make c-lib` does), drive
//! the feedforward (and the C preview example the preview solver) over the
//! benchmark circle: their torques equal the Rust solvers' bit for bit, and a
//! malloc-counting shim sees no allocation while they step (and at least one
//! when the solver is created).

use flexdae_inversion::Preview;
use flexdae_planar5dof::Planar5dof;
use flexdae_sim::scenario::scenario;
use flexdae_solver::{Feedforward, Options, initial_state_at_rest};
use nalgebra::SVector;
use std::path::{Path, PathBuf};
use std::process::Command;

const H: f64 = 0.0005;
const ORDER: usize = 4;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

fn run(command: &mut Command) -> String {
    let output = command.output().unwrap_or_else(|e| panic!("{command:?}: {e}"));
    assert!(output.status.success(), "{command:?} failed:\n{}\n{}", String::from_utf8_lossy(&output.stdout), String::from_utf8_lossy(&output.stderr));
    String::from_utf8_lossy(&output.stdout).into_owned() + &String::from_utf8_lossy(&output.stderr)
}

/// The library crate and header in `dir`, the static library built; its path.
fn static_library(dir: &Path) -> PathBuf {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let target = repo().join("target");
    run(Command::new(&cargo).current_dir(repo()).args(["run", "--quiet", "-p", "flexdae-emit", "--", "--c-api", "generated/planar5dof", "--out"]).arg(dir));
    std::fs::copy(repo().join("Cargo.lock"), dir.join("crate/Cargo.lock")).unwrap();
    run(Command::new(&cargo).args(["build", "--quiet", "--manifest-path"]).arg(dir.join("crate/Cargo.toml")).arg("--target-dir").arg(&target));
    target.join("debug/libflexdae_planar5dof.a")
}

/// The benchmark circle's reference as CSV (shortest round-trip digits), and the Rust solver's torques on it.
fn reference_and_torques(dir: &Path) -> (PathBuf, Vec<SVector<f64, 2>>) {
    let robot = Planar5dof::nominal();
    let z = scenario(&robot, H, 600).unwrap().z;
    let rows: String = z.iter().enumerate().map(|(k, zk)| format!("{},{},{}\n", k as f64 * H, zk[0], zk[1])).collect();
    let path = dir.join("Z.csv");
    std::fs::write(&path, format!("t,z1,z2\n{rows}")).unwrap();
    let x0 = initial_state_at_rest(&robot, &z[0], &SVector::from([0.0, 0.3, 0.0])).unwrap();
    let mut feedforward = Feedforward::new(robot, H, ORDER, x0, 0.0, Options::default()).unwrap().with_start_reference(&z[0]);
    (path, z[1..].iter().map(|zk| feedforward.step(zk).unwrap().u).collect())
}

/// The Rust preview solver's torques on `z` with `preview` samples of look-ahead,
/// stepped with the newest sample of the path as the C example does.
fn preview_torques(z: &[SVector<f64, 2>], preview: usize) -> Vec<SVector<f64, 2>> {
    let robot = Planar5dof::nominal();
    let x0 = initial_state_at_rest(&robot, &z[0], &SVector::from([0.0, 0.3, 0.0])).unwrap();
    let mut solver = Preview::new(robot, H, ORDER, x0, z[0], 0.0, Some(preview)).unwrap();
    (1..z.len() + preview).map(|k| solver.step(&z[k.min(z.len() - 1)]).unwrap().u).collect()
}

/// The example `source` of `capi/examples`, compiled against the header in
/// `dir/include` and `library` (gcc for C, g++ for C++); with `counted`, the
/// malloc-counting shim wrapped around the allocator. The program's path.
fn compile(dir: &Path, library: &Path, source: &str, counted: bool) -> PathBuf {
    let examples = repo().join("capi/examples");
    let program = dir.join(source.replace('.', "_"));
    let (compiler, standard) = if source.ends_with(".cpp") { ("g++", "-std=c++17") } else { ("gcc", "-std=c11") };
    let mut command = Command::new(compiler);
    command.args([standard, "-O2", "-Wall", "-Wextra", "-Werror", "-I"]).arg(dir.join("include")).arg(examples.join(source));
    if counted {
        command.arg(examples.join("count_allocations.c"));
    }
    command.arg(library);
    if counted {
        command.arg("-Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=posix_memalign,--wrap=aligned_alloc");
    }
    run(command.args(["-lpthread", "-ldl", "-lm", "-o"]).arg(&program));
    program
}

/// The torques a program printed, one `t,u1,u2` row a sample.
fn torques(printed: &str) -> Vec<[u64; 2]> {
    printed
        .lines()
        .filter(|l| !l.starts_with("allocations"))
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            [v[1].to_bits(), v[2].to_bits()]
        })
        .collect()
}

#[test]
fn the_c_and_cpp_controllers_step_like_the_rust_solver_without_allocating() {
    let scratch = tempfile::tempdir().unwrap();
    let dir = scratch.path();
    let library = static_library(dir);
    let (reference, expected) = reference_and_torques(dir);
    let bits = |u: &[SVector<f64, 2>]| -> Vec<[u64; 2]> { u.iter().map(|u| [u[0].to_bits(), u[1].to_bits()]).collect() };
    let expected = bits(&expected);
    let c_program = compile(dir, &library, "controller.c", true);
    let cpp_program = compile(dir, &library, "controller.cpp", false);
    let args = [reference.to_str().unwrap(), &H.to_string(), &ORDER.to_string()];
    let c_output = run(Command::new(&c_program).args(args));
    assert_eq!(torques(&c_output), expected, "the C controller's torques differ from the Rust solver's");
    assert_eq!(torques(&run(Command::new(&cpp_program).args(args))), expected, "the C++ controller's torques differ from the Rust solver's");
    let count = |output: &str, what: &str| -> i64 {
        output.lines().find_map(|l| l.strip_prefix(what)).and_then(|rest| rest.rsplit(' ').next()).unwrap().parse().unwrap()
    };
    assert!(count(&c_output, "allocations during create") >= 1, "the shim counts nothing: {c_output}");
    assert_eq!(count(&c_output, "allocations during 600 steps"), 0, "{c_output}");

    let preview_program = compile(dir, &library, "preview_controller.c", true);
    const PREVIEW: usize = 40;
    let preview_output = run(Command::new(&preview_program).args([args[0], args[1], args[2], &PREVIEW.to_string()]));
    let z = scenario(&Planar5dof::nominal(), H, 600).unwrap().z;
    assert_eq!(torques(&preview_output), bits(&preview_torques(&z, PREVIEW)), "the C preview controller's torques differ from the Rust solver's");
    assert_eq!(count(&preview_output, &format!("allocations during {} steps", 600 + PREVIEW)), 0, "{preview_output}");
}
