//! `flexdae ffw` end to end: CSV in, CSV out, errors with the failing time.

use flexdae_sim::profile::{Motion, PolynomialStep};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

/// A scratch folder, removed when dropped.
fn scratch(name: &str) -> tempfile::TempDir {
    tempfile::Builder::new().prefix(&format!("flexdae-ffw-{name}-")).tempdir().unwrap()
}

/// A 10 mm move in x over 0.2 s with a C4 polynomial, then rest; `far` moves out of reach at the end.
fn reference(h: f64, samples: usize, far: bool) -> String {
    let (x0, z0) = (1.0 + 1.2 * 0.3_f64.cos(), -1.2 * 0.3_f64.sin());
    let mut s = String::from("t,z1,z2\n");
    for k in 0..=samples {
        let t = k as f64 * h;
        let u = (t / 0.2).min(1.0);
        let p = u.powi(5) * (126.0 - 420.0 * u + 540.0 * u * u - 315.0 * u.powi(3) + 70.0 * u.powi(4));
        let x = if far && k == samples { 5.0 } else { x0 - 0.01 * p };
        s += &format!("{t},{x},{z0}\n");
    }
    s
}

/// `flexdae ffw` of `robot-specs/SPEC` on `dir/z.csv`, written to `dir/out.csv`.
fn ffw_of(spec: &str, dir: &Path, h: &str, extra: &[&str]) -> (Output, PathBuf) {
    let out = dir.join("out.csv");
    let output = Command::new(env!("CARGO_BIN_EXE_flexdae"))
        .args(["ffw", "--spec"])
        .arg(repo().join("robot-specs").join(spec))
        .arg("--reference")
        .arg(dir.join("z.csv"))
        .args(["--h", h, "--out"])
        .arg(&out)
        .args(extra)
        .output()
        .unwrap();
    (output, out)
}

/// The planar robot's feedforward of the reference text `reference`.
fn ffw(dir: &Path, reference: &str, h: &str, extra: &[&str]) -> (Output, PathBuf) {
    std::fs::write(dir.join("z.csv"), reference).unwrap();
    let extra: Vec<&str> = ["--initial-configuration", "0,0.3,0"].iter().chain(extra).copied().collect();
    ffw_of("planar5dof.yaml", dir, h, &extra)
}

#[test]
fn writes_one_row_per_sample_with_the_documented_header() {
    let scratch_dir = scratch("ok");
    let dir = scratch_dir.path();
    let (output, out) = ffw(dir, &reference(0.001, 300, false), "0.001", &["--order", "3"]);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let text = std::fs::read_to_string(out).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), "t,u1,u2,qa1,qa2,qa3,qm1,qm2,va1,va2,va3,vm1,vm2");
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 301);
    // row 0: the rest state on the branch asked for, with the static torque (zero without gravity)
    assert_eq!(rows[0][0], 0.0);
    assert!((rows[0][4] - 0.3).abs() < 1e-12 && rows[0][1].abs() < 1e-9 && rows[0][2].abs() < 1e-9, "{:?}", rows[0]);
    // one row per sample, on the grid, all finite (the elastic DOF still swings
    // after the tool has stopped: the zero dynamics decay with their own damping)
    for (k, row) in rows.iter().enumerate() {
        assert!((row[0] - k as f64 * 0.001).abs() < 1e-12 && row.iter().all(|v| v.is_finite()), "row {k}: {row:?}");
    }
}

#[test]
fn a_failing_sample_is_named_and_the_samples_before_it_kept() {
    let scratch_dir = scratch("far");
    let dir = scratch_dir.path();
    // the jump out of reach would be refused as rough before any solving
    let (output, out) = ffw(dir, &reference(0.001, 50, true), "0.001", &["--allow-rough"]);
    assert_eq!(output.status.code(), Some(2));
    let err = String::from_utf8_lossy(&output.stderr);
    assert!(err.contains("t = 0.050000 s"), "{err}");
    let rows = std::fs::read_to_string(out).unwrap().lines().count();
    assert_eq!(rows, 1 + 50, "header and the 50 samples before the failing one");
}

/// A 1 mm glitch at one sample (a path file's typo) is refused with its line
/// and time; `--allow-rough` solves it anyway, and the torque shows why not.
#[test]
fn a_glitch_in_the_reference_is_refused() {
    let scratch_dir = scratch("glitch");
    let dir = scratch_dir.path();
    let clean = reference(0.001, 300, false);
    let glitched: String = clean
        .lines()
        .enumerate()
        .map(|(i, line)| {
            if i != 101 {
                return format!("{line}\n");
            }
            let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
            format!("{},{},{}\n", v[0], v[1] + 1e-3, v[2])
        })
        .collect();
    let (output, _) = ffw(dir, &glitched, "0.001", &[]);
    assert_eq!(output.status.code(), Some(2));
    let err = String::from_utf8_lossy(&output.stderr);
    assert!(err.contains("line 102 (t = 0.100000 s): z1 has a fourth difference") && err.contains("--allow-rough"), "{err}");
    let (clean_run, _) = ffw(dir, &clean, "0.001", &[]);
    assert!(clean_run.status.success(), "{}", String::from_utf8_lossy(&clean_run.stderr));
    let (forced, out) = ffw(dir, &glitched, "0.001", &["--allow-rough"]);
    assert!(forced.status.success(), "{}", String::from_utf8_lossy(&forced.stderr));
    let peak = std::fs::read_to_string(out).unwrap().lines().skip(1).map(|l| l.split(',').nth(1).unwrap().parse::<f64>().unwrap().abs()).fold(0.0, f64::max);
    assert!(peak > 1e6, "the glitch's torque: {peak:.3e} N m");
}

#[test]
fn a_reference_off_the_sample_grid_is_refused() {
    let scratch_dir = scratch("grid");
    let dir = scratch_dir.path();
    let (output, _) = ffw(dir, &reference(0.001, 10, false), "0.0005", &[]);
    assert_eq!(output.status.code(), Some(2));
    let err = String::from_utf8_lossy(&output.stderr);
    assert!(err.contains("line 3: t = 0.001 but sample 1 of h = 0.0005 is at 0.0005"), "{err}");
    let (bad_header, _) = ffw(dir, "t,x,z\n0,1,2\n", "0.001", &[]);
    assert!(String::from_utf8_lossy(&bad_header.stderr).contains("header must be 't,z1,z2'"));
    let (bad_order, _) = ffw(dir, &reference(0.001, 10, false), "0.001", &["--order", "9"]);
    assert!(String::from_utf8_lossy(&bad_order.stderr).contains("--order must be 1 to 6"));
}

/// The first `steps` samples `t, z1, z2, z3` of the benchmark circle for
/// spatial3r, as `flexdae bench --export` writes them into `dir`.
fn spatial3r_circle(dir: &Path, steps: usize) -> Vec<Vec<f64>> {
    let bench = Command::new(env!("CARGO_BIN_EXE_flexdae"))
        .args(["bench", "--spec"])
        .arg(repo().join("robot-specs/spatial3r.yaml"))
        .args(["--steps", &steps.to_string(), "--repeats", "1", "--export"])
        .arg(dir)
        .output()
        .unwrap();
    assert!(bench.status.success(), "{}", String::from_utf8_lossy(&bench.stderr));
    std::fs::read_to_string(dir.join("reference.csv")).unwrap().lines().map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect()
}

/// A non-minimum-phase robot is told before any solving that no causal
/// feedforward exists, and which solvers apply: the start of the benchmark
/// circle for spatial3r (what `flexdae bench --export` writes), continued at
/// its last velocity.
#[test]
fn a_non_minimum_phase_robot_is_pointed_to_stable_inversion() {
    let scratch_dir = scratch("nmp");
    let dir = scratch_dir.path();
    let rows = spatial3r_circle(dir, 20);
    let (last, before) = (&rows[rows.len() - 1], &rows[rows.len() - 2]);
    let mut reference = String::from("t,z1,z2,z3\n");
    for k in 0..rows.len() + 100 {
        let row: Vec<f64> = match rows.get(k) {
            Some(row) => row.clone(),
            None => {
                let j = (k + 1 - rows.len()) as f64;
                last.iter().zip(before).map(|(a, b)| a + j * (a - b)).collect()
            }
        };
        reference += &(row.iter().map(|v| format!("{v:e}")).collect::<Vec<_>>().join(",") + "\n");
    }
    std::fs::write(dir.join("z.csv"), reference).unwrap();
    let (output, _) = ffw_of("spatial3r.yaml", dir, "0.0005", &[]);
    assert_eq!(output.status.code(), Some(2));
    let message = String::from_utf8_lossy(&output.stderr);
    assert!(message.contains("not minimum phase at the start (zero-dynamics pole at +") && message.contains("--noncausal"), "{message}");
}

/// A 20 mm move of spatial3r's tool in 0.15 s (C^4), from the start of its
/// benchmark circle, 0.2 s sampled at `h`, into `dir/z.csv`.
fn spatial3r_move(dir: &Path, h: f64) {
    let start = spatial3r_circle(dir, 2)[0][1..].to_vec();
    let c4 = |s: f64| s.powi(5) * (126.0 - 420.0 * s + 540.0 * s * s - 315.0 * s.powi(3) + 70.0 * s.powi(4));
    std::fs::write(dir.join("z.csv"), spatial3r_move_from(&start, h, c4)).unwrap();
}

/// The rows of [`spatial3r_move`] from `start`, along the smooth step `p(s)`.
fn spatial3r_move_from(start: &[f64], h: f64, p: impl Fn(f64) -> f64) -> String {
    let mut reference = String::from("t,z1,z2,z3\n");
    for k in 0..=(0.2 / h).round() as usize {
        let p = p((k as f64 * h / 0.15).min(1.0));
        reference += &format!("{:e},{:e},{:e},{:e}\n", k as f64 * h, start[0], start[1] + 0.02 * p, start[2] + 0.01 * p);
    }
    reference
}

/// The rows of an output CSV, as numbers.
fn rows_of(out: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(out).unwrap().lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect()
}

/// `--reference-origin`: rows given as offsets from the move's start (a C^6
/// move this time) solve the same motion as the absolute rows, and their rounding is the 20 mm
/// move's, not that of the tool about 1 m out, which the torque (a fourth
/// difference) shows. Largest second difference of the noncausal BDF 4
/// torque over its peak at 0.25 ms, measured: 4.2e-4 from offsets, 1.8e-3
/// from the absolute rows. A wrong count of origin values is refused.
#[test]
fn a_reference_given_as_offsets_from_an_origin_solves_the_same_motion_more_smoothly() {
    let scratch_dir = scratch("origin");
    let dir = scratch_dir.path();
    let start = spatial3r_circle(dir, 2)[0][1..].to_vec();
    // C^6 (the torque's second difference is the path's sixth), evaluated
    // to its rounding: a plain Horner of its alternating coefficients is rough
    let step = PolynomialStep::new(1.0, 1.0, 6);
    let c6 = |s: f64| step.at(s)[0];
    let run = |start: &[f64], extra: &[&str]| {
        std::fs::write(dir.join("z.csv"), spatial3r_move_from(start, 0.00025, c6)).unwrap();
        let (output, out) = ffw_of("spatial3r.yaml", dir, "0.00025", &[&["--noncausal", "--post-actuation", "0.05"], extra].concat());
        assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
        rows_of(&out)
    };
    let origin = start.iter().map(|v| format!("{v:e}")).collect::<Vec<_>>().join(",");
    let (absolute, offsets) = (run(&start, &[]), run(&[0.0; 3], &["--reference-origin", &origin]));
    assert_eq!(absolute.len(), offsets.len());
    // t, u1..u3, then the states: the arm positions agree to their rounding
    let positions_apart = absolute.iter().zip(&offsets).flat_map(|(a, b)| (4..12).map(move |i| (a[i] - b[i]).abs())).fold(0.0, f64::max);
    assert!(positions_apart < 1e-12, "arm positions {positions_apart:.3e} apart");
    let roughness = |rows: &[Vec<f64>]| {
        let peak = rows.iter().flat_map(|r| r[1..4].iter().map(|v| v.abs())).fold(0.0, f64::max);
        rows.windows(3).flat_map(|w| (1..4).map(move |i| (w[0][i] - 2.0 * w[1][i] + w[2][i]).abs())).fold(0.0, f64::max) / peak
    };
    let (from_absolute, from_offsets) = (roughness(&absolute), roughness(&offsets));
    println!("second differences over the peak: {from_absolute:.3e} from absolute rows, {from_offsets:.3e} from offsets");
    assert!(from_offsets < 1e-3 && from_offsets < 0.5 * from_absolute, "{from_offsets:.3e} from offsets, {from_absolute:.3e} from absolute rows");
    let (wrong, _) = ffw_of("spatial3r.yaml", dir, "0.00025", &["--noncausal", "--reference-origin", "0.1,0.2"]);
    assert_eq!(wrong.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&wrong.stderr).contains("--reference-origin: 2 values for the 3 outputs"), "{}", String::from_utf8_lossy(&wrong.stderr));
}

/// `--noncausal` on the non-minimum-phase spatial3r: a 20 mm move that the
/// causal feedforward cannot follow; the rows start at rest at `-T_pre`.
#[test]
fn noncausal_inverts_a_non_minimum_phase_move() {
    let scratch_dir = scratch("noncausal");
    let dir = scratch_dir.path();
    spatial3r_move(dir, 0.0005);
    let run = |extra: &[&str]| ffw_of("spatial3r.yaml", dir, "0.0005", extra).0;
    assert_eq!(run(&[]).status.code(), Some(2), "the causal feedforward should fail on this move");
    // the controller's preview solver on the same move: 20 ms ahead, rows from -20 ms
    let preview = run(&["--preview", "--preview-time", "0.02"]);
    assert!(preview.status.success(), "{}", String::from_utf8_lossy(&preview.stderr));
    let message = String::from_utf8_lossy(&preview.stdout);
    assert!(message.contains("from t = -0.0200 s (preview 40 samples") && message.contains("step time median"), "{message}");
    // so short a look-ahead misses the path, and the preview says so
    assert!(
        message.contains("unbalanced elastic forces would deflect the tool statically by up to 0.06") && message.contains("warning: the preview may miss"),
        "{message}"
    );
    let rows = std::fs::read_to_string(dir.join("out.csv")).unwrap().lines().count() - 1;
    assert_eq!(rows, 401 + 2 * 40, "{message}");
    // a window too large to build is refused before anything is allocated
    let huge = run(&["--noncausal", "--pre-actuation", "1000"]);
    assert_eq!(huge.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&huge.stderr).contains("needs a Newton matrix of"), "{}", String::from_utf8_lossy(&huge.stderr));
    let output = run(&["--noncausal", "--post-actuation", "0.05"]);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let message = String::from_utf8_lossy(&output.stdout);
    assert!(message.contains("pre-actuation 0.1340 s") && message.contains("post-actuation 0.0500 s"), "{message}");
    let rows: Vec<Vec<f64>> =
        std::fs::read_to_string(dir.join("out.csv")).unwrap().lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    // 0.134 s before, 0.2 s of reference, 0.05 s after, at 0.5 ms
    assert_eq!(rows.len(), 268 + 401 + 100);
    assert!((rows[0][0] + 0.134).abs() < 1e-12 && (rows[rows.len() - 1][0] - 0.25).abs() < 1e-9);
    // row 0 is the rest state: every speed zero
    assert!(rows[0][1 + 3 + 8 + 3..].iter().all(|v| *v == 0.0), "{:?}", rows[0]);
    assert!(rows.iter().flatten().all(|v| v.is_finite()));
}

/// At h = 2 ms, BDF 4 would make a decaying internal mode of spatial3r (at
/// 61 Hz) grow: asked for, it is refused with the mode named; by default the
/// noncausal solve says so and takes BDF 2.
#[test]
fn an_order_that_makes_internal_modes_grow_is_passed_over() {
    let scratch_dir = scratch("unresolved");
    let dir = scratch_dir.path();
    spatial3r_move(dir, 0.002);
    let run = |extra: &[&str]| ffw_of("spatial3r.yaml", dir, "0.002", extra).0;
    let refused = run(&["--noncausal", "--order", "4", "--post-actuation", "0.05"]);
    assert_eq!(refused.status.code(), Some(2));
    let message = String::from_utf8_lossy(&refused.stderr);
    assert!(message.contains("BDF 4 at h = 0.002 s makes 1 decaying internal mode(s) grow, at [61] Hz"), "{message}");
    let output = run(&["--noncausal", "--post-actuation", "0.05"]);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let message = String::from_utf8_lossy(&output.stdout);
    assert!(message.contains("at [61] Hz") && message.contains("so BDF 2: "), "{message}");
    let rows: Vec<Vec<f64>> =
        std::fs::read_to_string(dir.join("out.csv")).unwrap().lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    assert!(rows.iter().flatten().all(|v| v.is_finite()));
}

/// Without `--initial-configuration` the rest-state branch taken is named,
/// with the others the fixed guesses reach; with it, nothing is added.
#[test]
fn the_rest_state_branch_taken_is_named() {
    let scratch_dir = scratch("branch");
    let dir = scratch_dir.path();
    std::fs::write(dir.join("z.csv"), reference(0.001, 50, false)).unwrap();
    let (output, _) = ffw_of("planar5dof.yaml", dir, "0.001", &[]);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let message = String::from_utf8_lossy(&output.stdout);
    assert!(message.starts_with("rest state at the start (no --initial-configuration): q_a = ["), "{message}");
    assert!(message.contains("branches found (the others: [") && message.contains("give --initial-configuration to choose"), "{message}");
    let (output, _) = ffw(dir, &reference(0.001, 50, false), "0.001", &[]);
    let message = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success() && !message.contains("rest state"), "{message}");
}

/// A spec's motor limits: the feedforward is written and every limit it
/// exceeds is named with its samples, times and worst value.
#[test]
fn exceeded_motor_limits_are_reported() {
    let scratch_dir = scratch("limits");
    let dir = scratch_dir.path();
    let spec = std::fs::read_to_string(repo().join("robot-specs/planar5dof.yaml")).unwrap();
    let limited = spec.replace("motor: {inertia: 100.0}", "motor: {inertia: 100.0, torque_limit: 2000.0, speed_limit: 0.5}");
    assert_eq!(limited.matches("torque_limit").count(), 2);
    std::fs::write(dir.join("limited.yaml"), limited).unwrap();
    std::fs::write(dir.join("z.csv"), reference(0.001, 300, false)).unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_flexdae"))
        .args(["ffw", "--spec"])
        .arg(dir.join("limited.yaml"))
        .arg("--reference")
        .arg(dir.join("z.csv"))
        .args(["--h", "0.001", "--initial-configuration", "0,0.3,0", "--out"])
        .arg(dir.join("out.csv"))
        .output()
        .unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let message = String::from_utf8_lossy(&output.stdout);
    // this move peaks at 1585 N m and 0.654 rad/s on motor 2, 880 N m and 0.234 rad/s on motor 1
    assert_eq!(message.matches("warning:").count(), 1, "{message}");
    assert!(message.contains("warning: motor 2 speed exceeds its limit of 0.5 rad/s at "), "{message}");
    assert!(message.contains("(worst 6.5421e-1 rad/s at t = 0.086000 s)"), "{message}");
    // the peak torque, against the CSV's largest entry
    let rows: Vec<Vec<f64>> =
        std::fs::read_to_string(dir.join("out.csv")).unwrap().lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    let largest = rows.iter().flat_map(|r| r[1..3].iter().map(|v| v.abs())).fold(0.0, f64::max);
    assert!(message.contains(&format!("; peak torque {largest:.4e} N m (motor 2, t = ")), "{message}");
}

/// Steps in the reference's jerk (an extra move in x whose jerk is +J, -J,
/// +J from t = 0.1 to 0.18 s, then zero) are not rough enough to refuse, but
/// the torque's peak follows one of them, and the summary says where the
/// reference stands out; the smooth move gets no such note.
#[test]
fn a_peak_torque_at_a_step_in_the_jerk_names_it() {
    let scratch_dir = scratch("jerk");
    let dir = scratch_dir.path();
    let smooth = reference(0.001, 300, false);
    let (output, _) = ffw(dir, &smooth, "0.001", &[]);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    assert!(!String::from_utf8_lossy(&output.stdout).contains("stands out"), "{}", String::from_utf8_lossy(&output.stdout));
    let mut lines = smooth.lines();
    let mut stepped = format!("{}\n", lines.next().unwrap());
    for line in lines {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let ramp = |from: f64| (v[0] - from).max(0.0).powi(3) / 6.0;
        stepped += &format!("{},{},{}\n", v[0], v[1] + 200.0 * (ramp(0.1) - 2.0 * ramp(0.12) + 2.0 * ramp(0.16) - ramp(0.18)), v[2]);
    }
    let (output, _) = ffw(dir, &stepped, "0.001", &[]);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let message = String::from_utf8_lossy(&output.stdout);
    assert!(message.contains("where the reference's fourth difference stands out: z1 at t = 0.1"), "{message}");
}

/// `--parameters P.json` gives the feedforward of the spec with those values
/// written into it, to the bit; the standard deviations are optional.
#[test]
fn a_parameter_file_overrides_the_spec_as_an_edited_spec_would() {
    let scratch_dir = scratch("parameters");
    let dir = scratch_dir.path();
    let spec = std::fs::read_to_string(repo().join("robot-specs/planar5dof.yaml")).unwrap();
    assert_eq!(spec.matches("mass: 200.0").count(), 1, "rb3's mass");
    std::fs::write(dir.join("heavier.yaml"), spec.replace("mass: 200.0", "mass: 210.5")).unwrap();
    std::fs::write(dir.join("p.json"), r#"{"parameters": {"rb3.mass": 210.5}, "std": {"rb3.mass": 0.2}}"#).unwrap();
    std::fs::write(dir.join("z.csv"), reference(0.001, 300, false)).unwrap();
    let run = |spec: PathBuf, extra: &[&str], out: &str| {
        let output = Command::new(env!("CARGO_BIN_EXE_flexdae"))
            .args(["ffw", "--spec"])
            .arg(spec)
            .arg("--reference")
            .arg(dir.join("z.csv"))
            .args(["--h", "0.001", "--initial-configuration", "0,0.3,0", "--out"])
            .arg(dir.join(out))
            .args(extra)
            .output()
            .unwrap();
        assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
        std::fs::read_to_string(dir.join(out)).unwrap()
    };
    let edited = run(dir.join("heavier.yaml"), &[], "edited.csv");
    let overridden = run(repo().join("robot-specs/planar5dof.yaml"), &["--parameters", dir.join("p.json").to_str().unwrap()], "overridden.csv");
    let nominal = run(repo().join("robot-specs/planar5dof.yaml"), &[], "nominal.csv");
    assert_eq!(edited, overridden);
    assert_ne!(edited, nominal);
}
