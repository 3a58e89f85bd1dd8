//! `flexdae demo-industrial`: a non-minimum-phase robot under stable-inversion
//! feedforward, from an experiment file (`sim::inversion_experiment`).

use crate::robot::{Resolved, resolve};
use flexdae_model::Model;
use flexdae_robots::RobotVisitor;
use flexdae_sim::inversion_experiment::{InversionCase, InversionExperiment, run_inversion_experiment};
use flexdae_sim::path::CirclePath;
use flexdae_sim::report::{self, Series};
use std::fmt::Write as _;
use std::path::Path;

struct Demo<'a> {
    experiment: &'a InversionExperiment,
    out: &'a Path,
    flexible_joint: Option<&'a Resolved>,
}

/// Visits the flexible-joint model once the main robot is known.
struct WithRobot<'a, R, const N: usize, const M: usize> {
    demo: &'a Demo<'a>,
    robot: R,
}

impl RobotVisitor for &Demo<'_> {
    type Output = Result<String, String>;

    fn visit<const N: usize, const M: usize, R: Model<N, M>>(self, robot: R) -> Self::Output {
        match self.flexible_joint {
            Some(fj) => fj.visit(WithRobot::<R, N, M> { demo: self, robot }),
            None => self.run::<R, R, N, M, N, M>(&robot, None),
        }
    }
}

impl<R: Model<N, M>, const N: usize, const M: usize> RobotVisitor for WithRobot<'_, R, N, M> {
    type Output = Result<String, String>;

    fn visit<const NJ: usize, const MJ: usize, J: Model<NJ, MJ>>(self, fj: J) -> Self::Output {
        self.demo.run::<R, J, N, M, NJ, MJ>(&self.robot, Some(&fj))
    }
}

impl Demo<'_> {
    fn run<R: Model<N, M>, J: Model<NJ, MJ>, const N: usize, const M: usize, const NJ: usize, const MJ: usize>(
        &self,
        robot: &R,
        fj: Option<&J>,
    ) -> Result<String, String> {
        let clock = std::time::Instant::now();
        let (path, cases) = run_inversion_experiment::<R, J, N, M, NJ, MJ>(self.experiment, robot, fj)?;
        let mut summary = table::<N, M, R>(self.experiment, &cases);
        report::write(&self.out.join("results.json"), &(serde_json::to_string_pretty(&cases).map_err(|e| e.to_string())? + "\n"))?;
        report::write(&self.out.join("table.txt"), &summary)?;
        for c in &cases {
            if let Some(outcome) = &c.outcome {
                let stem = format!("{}_mass{:.0}pct", c.method, c.tool_mass_factor * 100.0);
                report::write(&self.out.join("signals").join(format!("{stem}.csv")), &report::signals_csv(outcome))?;
            }
        }
        plots::<M>(self.out, &path, &cases, self.experiment.settle_time)?;
        let _ = writeln!(
            summary,
            "wrote {}/results.json, table.txt, signals/*.csv, path_plane.svg, path_error.svg, torques.svg in {:.1} s",
            self.out.display(),
            clock.elapsed().as_secs_f64()
        );
        Ok(summary)
    }
}

fn table<const N: usize, const M: usize, R: Model<N, M>>(experiment: &InversionExperiment, cases: &[InversionCase]) -> String {
    let mut s = format!(
        "robot {} (N = {N}, M = {M}): circle of {} mm at {} m/s in a tilted plane, tool orientation held, h = {} ms, BDF {}, motor PID at {} rad/s\n\n",
        R::INFO.name,
        experiment.path.radius * 1e3,
        experiment.path.speed,
        experiment.h * 1e3,
        experiment.order,
        experiment.pid.bandwidth
    );
    let _ = writeln!(
        s,
        "{:<14} {:>10} {:>16} {:>20} {:>16} {:>14}",
        "method", "tool mass", "max path [mm]", "max orientation [mrad]", "peak torque [N m]", "pre-act. [ms]"
    );
    let number = |v: Option<f64>, digits: usize| match v {
        None => "-".to_owned(),
        Some(x) if x != 0.0 && x.abs() < 1e-3 => format!("{x:.2e}"),
        Some(x) => format!("{x:.digits$}"),
    };
    for c in cases {
        let _ = writeln!(
            s,
            "{:<14} {:>9.0}% {:>16} {:>20} {:>16} {:>14.1}{}",
            c.method,
            c.tool_mass_factor * 100.0,
            number(c.max_path_error_mm, 4),
            number(c.max_orientation_error_mrad, 4),
            number(c.peak_torque_nm, 0),
            c.pre_actuation_ms,
            c.failure.as_ref().map_or(String::new(), |why| format!("  (fails: {why})"))
        );
    }
    s
}

fn nominal<'a>(cases: &'a [InversionCase], method: &str) -> Option<&'a InversionCase> {
    cases.iter().find(|c| c.method == method && (c.tool_mass_factor - 1.0).abs() < 1e-12)
}

fn plots<const M: usize>(out: &Path, path: &CirclePath, cases: &[InversionCase], settle: f64) -> Result<(), String> {
    let end = path.duration() + settle;
    let in_plane = |p: &nalgebra::Vector3<f64>| {
        let d = p - path.centre;
        (d.dot(&path.e1) * 1e3, d.dot(&path.e2) * 1e3)
    };
    let mut plane = vec![Series { name: "reference".into(), points: (0..=2000).map(|i| in_plane(&path.at(end * i as f64 / 2000.0)[0])).collect() }];
    let mut errors = Vec::new();
    for c in cases.iter().filter(|c| (c.tool_mass_factor - 1.0).abs() < 1e-12) {
        if let Some(o) = &c.outcome {
            plane.push(Series { name: c.method.clone(), points: o.trace.iter().map(|row| in_plane(&row.tool)).collect() });
            errors.push(Series { name: c.method.clone(), points: o.trace.iter().map(|row| (row.t, row.error * 1e3)).collect() });
        }
    }
    report::plot(&out.join("path_plane.svg"), "Tool path in the circle's plane, nominal plant", ("along e1 [mm]", "along e2 [mm]"), &plane, false, true)?;
    report::plot(&out.join("path_error.svg"), "Path error, nominal plant (pre-actuation before t = 0)", ("t [s]", "path error [mm]"), &errors, true, false)?;
    if let Some(o) = nominal(cases, "noncausal").and_then(|c| c.outcome.as_ref()) {
        let series: Vec<Series> =
            (0..M).map(|j| Series { name: format!("u{}", j + 1), points: o.trace.iter().map(|row| (row.t, row.u_ffw[j])).collect() }).collect();
        report::plot(
            &out.join("torques.svg"),
            "Noncausal feedforward torques (they start before the motion at t = 0)",
            ("t [s]", "torque [N m]"),
            &series,
            false,
            false,
        )?;
    }
    Ok(())
}

/// Run `flexdae demo-industrial`; the table on success.
pub fn run(experiment_path: &Path, out: &Path) -> Result<String, String> {
    let experiment = InversionExperiment::load(experiment_path)?;
    let robot = resolve(&experiment.robot).map_err(crate::demo::in_field(experiment_path, "robot"))?;
    let flexible_joint =
        experiment.flexible_joint_robot.as_deref().map(resolve).transpose().map_err(crate::demo::in_field(experiment_path, "flexible_joint_robot"))?;
    robot.visit(&Demo { experiment: &experiment, out, flexible_joint: flexible_joint.as_ref() }).map_err(|e| crate::demo::naming_the_file(experiment_path, e))
}
