//! `flexdae demo`: the paper's Section IX example from an experiment file.

use crate::robot::{Resolved, resolve};
use flexdae_model::{Model, State};
use flexdae_robots::RobotVisitor;
use flexdae_sim::analysis::natural_frequencies;
use flexdae_sim::experiment::{CaseResult, Experiment, IdentificationSpec, Models, convergence_study, run_all};
use flexdae_sim::path::CirclePath;
use flexdae_sim::payload::{IdentifiedMass, identified_cases};
use flexdae_sim::pid::PidGains;
use flexdae_sim::report::{self, Series};
use flexdae_solver::initial_state_at_rest;
use std::fmt::Write as _;
use std::path::Path;

struct Demo<'a> {
    experiment: &'a Experiment,
    out: &'a Path,
    fj: &'a Resolved,
}

/// Visits the flexible-joint model once the main robot is known.
struct WithRobot<'a, R, const N: usize, const M: usize> {
    demo: &'a Demo<'a>,
    robot: R,
}

impl RobotVisitor for &Demo<'_> {
    type Output = Result<String, String>;

    fn visit<const N: usize, const M: usize, R: Model<N, M>>(self, robot: R) -> Self::Output {
        let inner = WithRobot::<R, N, M> { demo: self, robot };
        self.fj.visit(inner)
    }
}

impl<R: Model<N, M>, const N: usize, const M: usize> RobotVisitor for WithRobot<'_, R, N, M> {
    type Output = Result<String, String>;

    fn visit<const NJ: usize, const MJ: usize, J: Model<NJ, MJ>>(self, fj: J) -> Self::Output {
        run::<R, J, N, M, NJ, MJ>(self.demo, self.robot, fj)
    }
}

fn find<'a>(results: &'a [CaseResult], method: &str, h: f64, delta: f64) -> Option<&'a CaseResult> {
    results.iter().find(|r| r.method == method && r.h == h && r.tool_mass_delta_kg == delta)
}

fn run<R: Model<N, M>, J: Model<NJ, MJ>, const N: usize, const M: usize, const NJ: usize, const MJ: usize>(
    demo: &Demo<'_>,
    robot: R,
    fj: J,
) -> Result<String, String> {
    let experiment = demo.experiment;
    let mut summary = modes_and_gains(&robot, experiment)?;
    eprint!("{summary}");
    let models = Models { robot, flexible_joint: fj };
    let clock = std::time::Instant::now();
    let report_case = |r: &CaseResult, count: String| {
        eprintln!(
            "[{count}] {:<9} h = {:.1} ms, tool {:+.0} kg: max path error {:.6} mm ({:.2} s)",
            r.method,
            r.h * 1e3,
            r.tool_mass_delta_kg,
            r.max_path_error_mm,
            clock.elapsed().as_secs_f64()
        );
    };
    let (path, mut results) = run_all::<R, J, N, M, NJ, MJ>(experiment, &models, |r, done, total| report_case(r, format!("{done:>2}/{total}")))?;
    let mut identified = Vec::new();
    if let Some(spec) = &experiment.identification {
        let (masses, cases) = identified_cases(experiment, spec, &models.robot, |r| report_case(r, "identified".into()))?;
        let _ = writeln!(summary, "\n{}", identification_text(experiment, spec, &masses));
        results.extend(cases);
        identified = masses;
    }
    let table = report::table(&results, &experiment.paper);
    let _ = writeln!(summary, "\n{table}");
    let study = convergence_study(experiment, &models.robot, experiment.sample_times[0], &[1, 2, 3, 4])?;
    let _ = writeln!(summary, "{}", report::convergence_table(&study));
    report::write(&demo.out.join("convergence.json"), &(serde_json::to_string_pretty(&study).map_err(|e| e.to_string())? + "\n"))?;
    let out = demo.out;
    report::write(&out.join("results.json"), &report::results_json(&results, &identified))?;
    report::write(&out.join("table.txt"), &summary)?;
    for r in &results {
        if let Some(outcome) = &r.outcome {
            report::write(&out.join("signals").join(format!("{}.csv", report::case_stem(r))), &report::signals_csv(outcome))?;
        }
    }
    figures::<R, N, M>(out, experiment, &path, &results)?;
    let _ = writeln!(
        summary,
        "wrote {}/results.json, convergence.json, table.txt, signals/*.csv and fig6-fig9 (SVG) in {:.1} s",
        out.display(),
        clock.elapsed().as_secs_f64()
    );
    Ok(summary)
}

/// What the identification found, a line per plant.
fn identification_text(experiment: &Experiment, spec: &IdentificationSpec, masses: &[IdentifiedMass]) -> String {
    let mut text = format!(
        "tool mass identified ({}) from {} s of excitation ({} rad at {:?} Hz) under the motor PID, torque noise {} of the peak, encoder {:.2e} rad:",
        experiment.tool_mass_parameter, spec.duration, spec.amplitude, spec.frequencies, spec.torque_noise, spec.encoder_resolution
    );
    for m in masses {
        let _ = write!(
            text,
            "\n  plant {:+.0} kg ({} kg): {:.4} +- {:.4} kg (off by {:+.4}); without the noise {:.7} kg (off by {:+.1e})",
            m.tool_mass_delta_kg,
            m.plant_kg,
            m.estimate_kg,
            m.std_kg,
            m.estimate_kg - m.plant_kg,
            m.noise_free_kg,
            m.noise_free_kg - m.plant_kg
        );
    }
    text
}

/// The robot's rest state and modes, and the PID gains designed from them.
fn modes_and_gains<R: Model<N, M>, const N: usize, const M: usize>(robot: &R, experiment: &Experiment) -> Result<String, String> {
    let mut summary = String::new();
    let (guess, _, _) = experiment.setup(robot)?;
    let z0 = robot.output(&guess);
    let x0: State<N, M> = initial_state_at_rest(robot, &z0, &guess).map_err(|e| format!("initial state: {e}"))?;
    let locked = natural_frequencies(robot, &x0, true);
    let free: Vec<f64> = natural_frequencies(robot, &x0, false).into_iter().filter(|f| *f > 1e-3).collect();
    let bandwidth = experiment.pid.bandwidth;
    let _ = writeln!(summary, "robot {}: rest state q_a = {:.4?}, q_m = {:.4?}", R::INFO.name, x0.q_a.as_slice(), x0.q_m.as_slice());
    let _ = writeln!(summary, "natural frequencies, motors free:   {:.2?} Hz", free);
    let _ = writeln!(summary, "natural frequencies, motors locked: {:.2?} Hz", locked);
    let m_m = robot.dynamics_terms(&x0).m_m;
    for j in 0..M {
        let g = PidGains::triple_pole(m_m[j], bandwidth);
        let _ = writeln!(
            summary,
            "PID motor {}: kp = {:.4e}, ki = {:.4e}, kd = {:.4e} (three poles at -{bandwidth} rad/s = {:.2} Hz, {:.2} x the first resonance)",
            R::INFO.motors[j],
            g.kp,
            g.ki,
            g.kd,
            bandwidth / (2.0 * std::f64::consts::PI),
            bandwidth / (2.0 * std::f64::consts::PI) / free.first().copied().unwrap_or(f64::NAN)
        );
    }
    Ok(summary)
}

/// The paper's Figs. 6-9: path angle, torques, path errors, Cartesian path.
fn figures<R: Model<N, M>, const N: usize, const M: usize>(
    out: &Path,
    experiment: &Experiment,
    path: &CirclePath,
    results: &[CaseResult],
) -> Result<(), String> {
    let h0 = experiment.sample_times[0];
    let best = format!("dae-bdf{}", experiment.best_order);
    report::plot(
        &out.join("fig6_path_angle.svg"),
        "Path angle Q and its derivatives (each over its peak)",
        ("t [s]", "scaled"),
        &report::path_angle_series(path, path.duration()),
        false,
        false,
    )?;
    if let Some(dae) = find(results, "dae-bdf1", h0, 0.0).and_then(|r| r.outcome.as_ref()) {
        let mut series = Vec::new();
        for j in 0..M {
            series.push(Series { name: format!("feedforward u{}", j + 1), points: dae.trace.iter().map(|r| (r.t, r.u_ffw[j])).collect() });
            series.push(Series { name: format!("applied u{} (feedforward + PID)", j + 1), points: dae.trace.iter().map(|r| (r.t, r.u[j])).collect() });
        }
        report::plot(
            &out.join("fig7_torques.svg"),
            &format!("DAE feedforward (BDF 1, h = {} ms): motor torques", h0 * 1e3),
            ("t [s]", "torque [N m]"),
            &series,
            false,
            false,
        )?;
    }
    let error_series = |methods: &[&str]| -> Vec<Series> {
        methods
            .iter()
            .filter_map(|m| find(results, m, h0, 0.0))
            .filter_map(|r| r.outcome.as_ref().map(|o| (r, o)))
            .map(|(r, o)| Series { name: format!("{} ({} hold)", r.method, r.hold), points: o.trace.iter().map(|row| (row.t, row.error * 1e3)).collect() })
            .collect()
    };
    report::plot(
        &out.join("fig8_path_error.svg"),
        &format!("Path error, nominal plant, h = {} ms", h0 * 1e3),
        ("t [s]", "path error [mm]"),
        &error_series(&["dae-bdf1", best.as_str(), "fjffw", "pid"]),
        true,
        false,
    )?;
    cartesian_figure::<R, N, M>(out, h0, path, path.duration() + experiment.settle_time, results)
}

/// Fig. 9: the tool in the plane of the first two position outputs.
fn cartesian_figure<R: Model<N, M>, const N: usize, const M: usize>(
    out: &Path,
    h0: f64,
    path: &CirclePath,
    end: f64,
    results: &[CaseResult],
) -> Result<(), String> {
    let positions: Vec<usize> = R::INFO.outputs.iter().filter_map(|o| ["x", "y", "z"].iter().position(|a| a == o)).collect();
    if positions.len() < 2 {
        return Ok(());
    }
    let (a, b) = (positions[0], positions[1]);
    let axis = |i: usize| ["x", "y", "z"][i];
    let mut series = vec![Series {
        name: "reference".into(),
        points: (0..=2000)
            .map(|i| {
                let p = path.at(end * i as f64 / 2000.0)[0];
                (p[a] * 1e3, p[b] * 1e3)
            })
            .collect(),
    }];
    for m in ["dae-bdf1", "fjffw", "pid"] {
        if let Some(o) = find(results, m, h0, 0.0).and_then(|r| r.outcome.as_ref()) {
            series.push(Series { name: m.into(), points: o.trace.iter().map(|row| (row.tool[a] * 1e3, row.tool[b] * 1e3)).collect() });
        }
    }
    Ok(report::plot(
        &out.join("fig9_cartesian_path.svg"),
        &format!("Cartesian path, nominal plant, h = {} ms", h0 * 1e3),
        (&format!("{} [mm]", axis(a)), &format!("{} [mm]", axis(b))),
        &series,
        false,
        true,
    )?)
}

/// Run `flexdae demo`; the summary and table on success.
pub fn run_demo(experiment_path: &Path, out: &Path, parameters: Option<&Path>) -> Result<String, String> {
    let experiment = Experiment::load(experiment_path)?;
    let base = experiment_path.parent().unwrap_or(Path::new("."));
    let robot = resolve(&base.join(&experiment.robot)).map_err(in_field(experiment_path, "robot"))?.with_parameter_file(parameters)?;
    let fj = resolve(&base.join(&experiment.flexible_joint_robot)).map_err(in_field(experiment_path, "flexible_joint_robot"))?;
    let demo = Demo { experiment: &experiment, out, fj: &fj };
    robot.visit(&demo).map_err(|e| naming_the_file(experiment_path, e))
}

/// An error of the file an experiment's `field` names, under the experiment file's name.
pub fn in_field<'a>(experiment_path: &'a Path, field: &'static str) -> impl Fn(String) -> String + 'a {
    move |e| format!("{}: {field}: {e}", experiment_path.display())
}

/// An error of a run, starting with the experiment file unless it names a file already.
pub fn naming_the_file(experiment_path: &Path, error: String) -> String {
    let file = experiment_path.display().to_string();
    if error.starts_with(&file) { error } else { format!("{file}: {error}") }
}
