//! `flexdae analyze`: the model linearised at a rest configuration
//! (`sim::linearised`): modes with the motors free and locked, transmission
//! zeros of `u -> Z`, the minimum-phase verdict, the decoupling matrix, and
//! Bode magnitude plots like the paper's Fig. 4.

use crate::robot::{Resolved, resolve};
use flexdae_model::Model;
use flexdae_robots::RobotVisitor;
use flexdae_sim::analysis::decoupling;
use flexdae_sim::linearised::{Linearised, Mode, rest_state_at};
use flexdae_sim::report::{self, Series};
use nalgebra::SVector;
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::Path;

/// What `flexdae analyze` was asked.
pub struct Request<'a> {
    pub spec: &'a Path,
    /// The actuated arm DOFs' angles, in the order of the motors.
    pub configuration: &'a [f64],
    /// Folder for the Bode plots.
    pub out: Option<&'a Path>,
    /// JSON on stdout instead of text.
    pub json: bool,
}

struct Analyze<'a> {
    request: &'a Request<'a>,
}

/// Frequencies of the Bode plots: 0.1 Hz to 1 kHz, 100 a decade.
fn frequencies() -> impl Iterator<Item = f64> {
    (0..=400).map(|i| 10f64.powf(-1.0 + i as f64 / 100.0))
}

fn modes_text(name: &str, modes: &[Mode]) -> String {
    let list: Vec<String> = modes
        .iter()
        .map(|m| match m.damping {
            Some(z) => format!("{:.4} Hz ({:.4})", m.frequency_hz, z),
            None => "0 Hz (rigid)".to_owned(),
        })
        .collect();
    format!("{name}: {}\n", list.join(", "))
}

impl RobotVisitor for Analyze<'_> {
    type Output = Result<String, String>;

    fn visit<const N: usize, const M: usize, R: Model<N, M>>(self, robot: R) -> Self::Output {
        let request = self.request;
        if request.configuration.len() != M {
            return Err(format!("--configuration: {} values for the {M} motors of {}", request.configuration.len(), R::INFO.name));
        }
        let x = rest_state_at(&robot, &SVector::from_column_slice(request.configuration)).map_err(|e| format!("--configuration: {e}"))?;
        let model = Linearised::at(&robot, &x);
        let (free, locked) = (model.modes(false).ok_or("the mass matrix is singular")?, model.modes(true).ok_or("the arm mass matrix is singular")?);
        let zeros = model.transmission_zeros(&robot);
        let (rank, singular_values) = decoupling(&robot, &x).map_or((0, Vec::new()), |d| (d.rank, d.unscaled_singular_values));
        let report = json!({
            "robot": R::INFO.name,
            "configuration": request.configuration,
            "rest_state": {"q_a": x.q_a.as_slice(), "q_m": x.q_m.as_slice()},
            "modes_motors_free": free,
            "modes_motors_locked": locked,
            "zeros": zeros.as_ref().map_or(Value::Null, |z| json!(z.iter().map(|s| [s.re, s.im]).collect::<Vec<_>>())),
            "zeros_error": zeros.as_ref().err().map(|e| e.to_string()),
            "minimum_phase": zeros.as_ref().ok().map(|z| z.iter().all(|s| s.re < 0.0)),
            "decoupling_singular_values": singular_values,
            "decoupling_rank": rank,
        });
        if let Some(out) = request.out {
            bode_plots(&robot, &model, out)?;
        }
        if request.json {
            return serde_json::to_string_pretty(&report).map_err(|e| e.to_string());
        }
        let mut text = format!("{} at rest, actuated DOFs at {:?}: q_a = {:?}\n", R::INFO.name, request.configuration, x.q_a.as_slice());
        text += &modes_text("modes, motors free (frequency, damping ratio)", &free);
        text += &modes_text("modes, motors locked", &locked);
        match &zeros {
            Ok(z) => {
                let list: Vec<String> = z.iter().map(|s| format!("{:+.4}{:+.4}i", s.re, s.im)).collect();
                let verdict = if z.iter().all(|s| s.re < 0.0) { "minimum phase" } else { "NOT minimum phase: use flexdae ffw --noncausal or --preview" };
                let _ = writeln!(text, "transmission zeros of u -> Z (1/s): {}\n{verdict}", list.join(", "));
            }
            Err(e) => {
                let _ = writeln!(text, "transmission zeros: {e}");
            }
        }
        let values: Vec<String> = singular_values.iter().map(|v| format!("{v:.4e}")).collect();
        let _ = write!(text, "decoupling dGamma/dq_a M_a^-1 B: rank {rank} of {M}, singular values [{}]", values.join(", "));
        Ok(text)
    }
}

/// `bode_motor.svg` and `bode_tool.svg` in `out`: the motor's and the tool's
/// acceleration per unit torque of each motor.
fn bode_plots<const N: usize, const M: usize, R: Model<N, M>>(robot: &R, model: &Linearised<N, M>, out: &Path) -> Result<(), String> {
    let mut motor: Vec<Series> = (1..=M).map(|j| Series { name: format!("u{j} -> motor {j}"), points: Vec::new() }).collect();
    let mut tool: Vec<Series> = (1..=M).map(|j| Series { name: format!("u{j} -> tool"), points: Vec::new() }).collect();
    for f in frequencies() {
        let (m, t) = model.acceleration_responses(robot, f).ok_or_else(|| format!("the linearised model is singular at {f:.3} Hz"))?;
        for j in 0..M {
            motor[j].points.push((f.log10(), m[j]));
            tool[j].points.push((f.log10(), t[j]));
        }
    }
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let axes = ("log10 frequency [Hz]", "acceleration per torque");
    report::plot(&out.join("bode_motor.svg"), &format!("{}: motor acceleration / torque", R::INFO.name), axes, &motor, true, false)?;
    Ok(report::plot(&out.join("bode_tool.svg"), &format!("{}: tool acceleration / torque", R::INFO.name), axes, &tool, true, false)?)
}

/// Run `flexdae analyze`.
pub fn run(request: &Request<'_>) -> Result<String, String> {
    analyze(&resolve(request.spec)?, request)
}

/// `flexdae analyze` of a robot already found, with its parameters as they are.
pub fn analyze(robot: &Resolved, request: &Request<'_>) -> Result<String, String> {
    if !request.configuration.iter().all(|v| v.is_finite()) {
        return Err("--configuration: every value must be a finite number".into());
    }
    robot.visit(Analyze { request })
}
