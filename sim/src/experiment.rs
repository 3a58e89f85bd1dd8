//! The paper's Section IX experiment, described by a YAML file
//! (`experiments/paper.yaml`): every method x tool-mass error x sample time.

use crate::error::SimError;
use crate::hold::Hold;
use crate::path::{CirclePath, OutputMap};
use crate::pid::PidGains;
use crate::plant::Accuracy;
use crate::profile::SnapProfile;
use crate::run::{LoopSetup, Outcome, References, closed_loop, dae_references, sample_outputs};
use flexdae_model::Model;
use flexdae_solver::Startup;
use nalgebra::{SVector, Vector3};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The experiment file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// Spec of the controller's model and the nominal plant (relative to the file).
    pub robot: String,
    /// Spec of the flexible-joint model (unactuated DOFs rigid), for FJFFW.
    pub flexible_joint_robot: String,
    /// Parameter varied by the tool-mass error.
    pub tool_mass_parameter: String,
    /// Arm configuration near the start, selecting the branch of the rest state.
    pub initial_configuration: Vec<f64>,
    /// The test path.
    pub path: PathSpec,
    /// Time simulated after the reference stops.
    pub settle_time: f64,
    /// Sample times of the controller and the feedforward.
    pub sample_times: Vec<f64>,
    /// Tool-mass errors of the plant, kg.
    pub tool_mass_deltas: Vec<f64>,
    /// The higher BDF order to compare with the paper's order 1.
    pub best_order: usize,
    /// Hold rule of each feedforward.
    pub holds: Holds,
    /// Motor PID design.
    pub pid: PidSpec,
    /// Points per sample at which the path error is checked.
    pub points_per_sample: usize,
    /// The paper's figures, printed beside the results.
    #[serde(default)]
    pub paper: Vec<PaperFigure>,
    /// Identification of the tool mass before the feedforward, for the cases
    /// with a tool-mass error (`crate::payload`).
    #[serde(default)]
    pub identification: Option<IdentificationSpec>,
}

/// The identification run and what the controller measures of it.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IdentificationSpec {
    /// Each motor's excursion, rad.
    pub amplitude: f64,
    /// Each motor's frequency, Hz.
    pub frequencies: Vec<f64>,
    /// Duration of the run, s.
    pub duration: f64,
    /// Standard deviation of the torque noise, a fraction of each motor's peak torque.
    pub torque_noise: f64,
    /// Encoder resolution of the motor positions, rad.
    pub encoder_resolution: f64,
    /// Seed of the noise.
    pub seed: u64,
}

/// The circle and its motion profile.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathSpec {
    /// Radius, m.
    pub radius: f64,
    /// Path speed, m/s.
    pub speed: f64,
    /// Path acceleration, m/s^2.
    pub acceleration: f64,
    /// Duration of each acceleration S-curve, s.
    pub ramp_time: f64,
    /// Number of turns.
    pub turns: f64,
    /// Direction from the start point to the centre.
    pub toward_centre: [f64; 3],
    /// Direction of motion at the start.
    pub heading: [f64; 3],
}

/// Hold rules per method.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Holds {
    /// DAE feedforward, order 1.
    pub dae_bdf1: Hold,
    /// DAE feedforward, the best order.
    pub dae_best: Hold,
    /// Flexible-joint feedforward.
    pub fjffw: Hold,
}

/// Diagonal PID: three real closed-loop poles at `-bandwidth` on each motor inertia.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidSpec {
    /// rad/s.
    pub bandwidth: f64,
}

/// One figure of the paper.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PaperFigure {
    /// `dae-bdf1`, `fjffw`, ...
    pub method: String,
    /// Sample time.
    pub h: f64,
    /// `nominal` or `load` (worst of the tool-mass errors).
    pub case: String,
    /// Maximum path error, mm.
    pub max_path_error_mm: f64,
}

/// The largest experiment file read (one is a few kB).
pub const MAX_EXPERIMENT_BYTES: u64 = 1 << 20;

/// The text of an experiment file, refused unread above [`MAX_EXPERIMENT_BYTES`];
/// the error names the file.
pub fn read_experiment(path: &Path) -> Result<String, SimError> {
    let file = path.display().to_string();
    let size = std::fs::metadata(path).map_err(|e| SimError::input(&file, e))?.len();
    if size > MAX_EXPERIMENT_BYTES {
        return Err(SimError::input(&file, format!("{size} bytes; an experiment file is a few kB, and more than {MAX_EXPERIMENT_BYTES} is refused unread")));
    }
    std::fs::read_to_string(path).map_err(|e| SimError::input(&file, e))
}

impl Experiment {
    /// Read an experiment file; the error names the file and the field.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let text = read_experiment(path)?;
        let experiment: Self = serde_yaml_ng::from_str(&text).map_err(|e| SimError::input(path.display(), e))?;
        experiment.check().map_err(|e| SimError::input(path.display(), e))?;
        Ok(experiment)
    }

    fn check(&self) -> Result<(), String> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 { Ok(()) } else { Err(format!("{name}: must be positive (got {v})")) }
        };
        positive("path.radius", self.path.radius)?;
        positive("path.turns", self.path.turns)?;
        positive("pid.bandwidth", self.pid.bandwidth)?;
        if !(self.settle_time.is_finite() && self.settle_time >= 0.0) {
            return Err(format!("settle_time: must be >= 0 (got {})", self.settle_time));
        }
        for h in &self.sample_times {
            positive("sample_times", *h)?;
        }
        if !(1..=6).contains(&self.best_order) {
            return Err(format!("best_order: must be 1 to 6 (got {})", self.best_order));
        }
        if self.points_per_sample == 0 {
            return Err("points_per_sample: must be at least 1".into());
        }
        if let Some(id) = &self.identification {
            positive("identification.amplitude", id.amplitude)?;
            positive("identification.duration", id.duration)?;
            positive("identification.encoder_resolution", id.encoder_resolution)?;
            for f in &id.frequencies {
                positive("identification.frequencies", *f)?;
            }
            if !(id.torque_noise.is_finite() && id.torque_noise >= 0.0) {
                return Err(format!("identification.torque_noise: must be >= 0 (got {})", id.torque_noise));
            }
        }
        Ok(())
    }

    /// The start configuration guess, the circle through its tool point and
    /// the output map: what every run of the experiment starts from. The error
    /// names the field whose length does not fit the robot.
    pub fn setup<R: Model<N, M>, const N: usize, const M: usize>(&self, robot: &R) -> Result<(SVector<f64, N>, CirclePath, OutputMap<M>), SimError> {
        circle_from_start(robot, &self.initial_configuration, &self.path, self.profile()?)
    }

    /// The path angle profile.
    pub fn profile(&self) -> Result<SnapProfile, SimError> {
        let p = &self.path;
        SnapProfile::new(2.0 * std::f64::consts::PI * p.turns, p.speed / p.radius, p.acceleration / p.radius, p.ramp_time)
            .map_err(|e| SimError::setup(format!("path: {e}")))
    }
}

/// The start configuration guess (its length checked against the robot), the
/// circle of `path` through its tool point with the path angle `angle`, and
/// the output map.
pub fn circle_from_start<R: Model<N, M>, const N: usize, const M: usize>(
    robot: &R,
    initial_configuration: &[f64],
    path: &PathSpec,
    angle: impl crate::profile::Motion + Send + Sync + 'static,
) -> Result<(SVector<f64, N>, CirclePath, OutputMap<M>), SimError> {
    if initial_configuration.len() != N {
        return Err(SimError::setup(format!("initial_configuration: {} values for a robot with {N} arm DOFs", initial_configuration.len())));
    }
    let guess = SVector::<f64, N>::from_column_slice(initial_configuration);
    let (toward, heading) = (Vector3::from(path.toward_centre), Vector3::from(path.heading));
    let circle = CirclePath::through(robot.tool_pose(&guess).0, toward, heading, path.radius, angle);
    Ok((guess, circle, OutputMap::new(R::INFO.outputs, &robot.output(&guess))))
}

/// Feedforward methods compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// The DAE feedforward with BDF of this order.
    Dae(usize),
    /// Flexible-joint feedforward (the unactuated DOFs regarded as rigid), BDF 1.
    FlexibleJoint,
    /// PID alone, its references from the rigid inverse kinematics.
    PidOnly,
}

impl Method {
    /// Name in results: `dae-bdf1`, `dae-bdf4`, `fjffw`, `pid`.
    pub fn name(&self) -> String {
        match self {
            Self::Dae(k) => format!("dae-bdf{k}"),
            Self::FlexibleJoint => "fjffw".into(),
            Self::PidOnly => "pid".into(),
        }
    }
}

/// The result of one case.
#[derive(Debug, Clone, Serialize)]
pub struct CaseResult {
    /// Method name.
    pub method: String,
    /// Sample time.
    pub h: f64,
    /// Tool-mass error of the plant.
    pub tool_mass_delta_kg: f64,
    /// Hold rule of the feedforward torque.
    pub hold: String,
    /// Largest path error during the motion, mm.
    pub max_path_error_mm: f64,
    /// Largest path error including the settling time, mm.
    pub max_path_error_whole_run_mm: f64,
    /// Largest `|Gamma(q_a) - Z_d|` of the feedforward's own solution, m.
    pub max_constraint_residual_m: f64,
    /// Mean Newton iterations per feedforward step.
    pub newton_iterations_mean: f64,
    /// Feedforward solve time, s (the whole trajectory).
    #[serde(skip)]
    pub feedforward_seconds: f64,
    /// The run, sample by sample.
    #[serde(skip)]
    pub outcome: Option<Outcome>,
}

/// Everything the experiment needs of its two models.
pub struct Models<R, J> {
    /// The controller's model (also the nominal plant) with the spec's parameters.
    pub robot: R,
    /// The flexible-joint model.
    pub flexible_joint: J,
}

/// Run every case; `progress` hears of each as it finishes.
pub fn run_all<R, J, const N: usize, const M: usize, const NJ: usize, const MJ: usize>(
    experiment: &Experiment,
    models: &Models<R, J>,
    mut progress: impl FnMut(&CaseResult, usize, usize),
) -> Result<(CirclePath, Vec<CaseResult>), SimError>
where
    R: Model<N, M> + Clone,
    J: Model<NJ, MJ> + Clone,
{
    if MJ != M || NJ != M {
        return Err(SimError::setup(format!("the flexible-joint model must have {M} DOFs and motors, like the robot's motors (has {NJ} and {MJ})")));
    }
    let (guess, path, map) = experiment.setup(&models.robot)?;
    // the flexible-joint model's DOFs are the robot's actuated ones
    let motor_dofs: Vec<usize> = R::INFO.motors.iter().map(|m| R::INFO.dofs.iter().position(|d| d == m).expect("motors are DOFs")).collect();
    let fj_guess = SVector::<f64, NJ>::from_fn(|i, _| motor_dofs.get(i).map_or(0.0, |&k| guess[k]));
    let motion_end = path.duration();
    let mass_index = R::INFO
        .parameter_index(&experiment.tool_mass_parameter)
        .ok_or_else(|| SimError::setup(format!("tool_mass_parameter: the robot has no parameter {}", experiment.tool_mass_parameter)))?;
    let gains = pid_gains(experiment, &models.robot);

    let methods = [Method::Dae(1), Method::Dae(experiment.best_order), Method::FlexibleJoint, Method::PidOnly];
    let total = methods.len() * experiment.sample_times.len() * experiment.tool_mass_deltas.len();
    let mut results = Vec::with_capacity(total);
    for &h in &experiment.sample_times {
        let samples = ((motion_end + experiment.settle_time) / h).ceil() as usize;
        let z = sample_outputs(&path, &map, h, samples);
        for method in methods {
            let clock = std::time::Instant::now();
            let (refs, hold): (References<M>, Hold) = match method {
                Method::Dae(k) => {
                    let hold = if k == 1 { experiment.holds.dae_bdf1 } else { experiment.holds.dae_best };
                    (dae_references(models.robot.clone(), &z, h, k, Startup::AtRest, hold, &guess)?.0, hold)
                }
                Method::FlexibleJoint | Method::PidOnly => {
                    let hold = experiment.holds.fjffw;
                    let zj: Vec<SVector<f64, MJ>> = z.iter().map(|v| SVector::from_column_slice(v.as_slice())).collect();
                    let (fj, states) = dae_references(models.flexible_joint.clone(), &zj, h, 1, Startup::AtRest, hold, &fj_guess)?;
                    let fj: References<M> = fj.recast();
                    if method == Method::PidOnly {
                        // rigid inverse kinematics: the flexible-joint model's arm angles, no torque
                        let zeros = vec![SVector::zeros(); fj.u.len()];
                        let rigid = states.iter().map(|x| SVector::from_column_slice(x.q_a.as_slice())).collect();
                        let pid_only = References { u: zeros.clone(), held: zeros, q_m: rigid, ..fj };
                        (pid_only, Hold::Sample)
                    } else {
                        (fj, hold)
                    }
                }
            };
            let feedforward_seconds = clock.elapsed().as_secs_f64();
            for &delta in &experiment.tool_mass_deltas {
                let plant = with_tool_mass_delta(&models.robot, mass_index, delta)?;
                let case = Case { method: method.name(), hold, h, tool_mass_delta_kg: delta, feedforward_seconds };
                let mut result = run_case(experiment, (&guess, &path, &map), &gains, &refs, plant, case)?;
                if method == Method::PidOnly {
                    result.max_constraint_residual_m = f64::NAN;
                }
                progress(&result, results.len() + 1, total);
                results.push(result);
            }
        }
    }
    Ok((path, results))
}

/// The motor PIDs of the experiment: three poles at `-pid.bandwidth` on each motor inertia.
pub fn pid_gains<R: Model<N, M>, const N: usize, const M: usize>(experiment: &Experiment, robot: &R) -> [PidGains; M] {
    let motor_inertia = robot.dynamics_terms(&flexdae_model::State::zeros()).m_m;
    std::array::from_fn(|j| PidGains::triple_pole(motor_inertia[j], experiment.pid.bandwidth))
}

/// The model with its tool mass (the parameter at `mass_index`) `delta` kg off.
pub fn with_tool_mass_delta<R: Model<N, M>, const N: usize, const M: usize>(robot: &R, mass_index: usize, delta: f64) -> Result<R, SimError> {
    let mut params = robot.parameters().to_vec();
    params[mass_index] += delta;
    R::from_parameters(&params).map_err(SimError::setup)
}

/// What names a closed-loop case.
#[derive(Debug, Clone)]
pub struct Case {
    /// Method name.
    pub method: String,
    /// Hold rule of the feedforward.
    pub hold: Hold,
    /// Sample time.
    pub h: f64,
    /// Tool-mass error of the plant.
    pub tool_mass_delta_kg: f64,
    /// Time the feedforward took.
    pub feedforward_seconds: f64,
}

/// One closed-loop case of the experiment: `plant` driven round the path
/// (`guess`, `path`, `map` of [`Experiment::setup`]) by the references under
/// the motor PID `gains`.
pub fn run_case<P: Model<N, M>, const N: usize, const M: usize>(
    experiment: &Experiment,
    (guess, path, map): (&SVector<f64, N>, &CirclePath, &OutputMap<M>),
    gains: &[PidGains; M],
    refs: &References<M>,
    plant: P,
    case: Case,
) -> Result<CaseResult, SimError> {
    let (h, delta) = (case.h, case.tool_mass_delta_kg);
    let setup = LoopSetup { h, pid: Some(gains), motion_end: path.duration(), points: experiment.points_per_sample, accuracy: Accuracy::default(), start: 0.0 };
    let outcome = closed_loop(plant, guess, path, map, refs, &setup).map_err(|e| SimError::solver(format!("{} h={h} tool {delta:+} kg: {e}", case.method)))?;
    Ok(CaseResult {
        method: case.method,
        h,
        tool_mass_delta_kg: delta,
        hold: case.hold.name().into(),
        max_path_error_mm: outcome.max_path_error_motion * 1e3,
        max_path_error_whole_run_mm: outcome.max_path_error_whole_run * 1e3,
        max_constraint_residual_m: refs.max_constraint_residual,
        newton_iterations_mean: refs.mean_iterations,
        feedforward_seconds: case.feedforward_seconds,
        outcome: Some(outcome),
    })
}

/// Open-loop path error of one feedforward setting at several sample times.
#[derive(Debug, Clone, Serialize)]
pub struct ConvergenceRow {
    /// BDF order.
    pub order: usize,
    /// Hold rule.
    pub hold: String,
    /// `at-rest` or `ramp-up`.
    pub startup: String,
    /// Sample times, s.
    pub h: Vec<f64>,
    /// Maximum path error during the motion at each sample time, mm.
    pub max_path_error_mm: Vec<f64>,
    /// `log2` of the error ratio of successive halvings.
    pub observed_order: Vec<f64>,
}

/// The open-loop (no PID) path error of the DAE feedforward on the nominal
/// plant for every order and hold, at `h`, `h/2`, `h/4`: the observed order.
pub fn convergence_study<R: Model<N, M> + Clone, const N: usize, const M: usize>(
    experiment: &Experiment,
    robot: &R,
    h: f64,
    orders: &[usize],
) -> Result<Vec<ConvergenceRow>, SimError> {
    let (guess, path, map) = experiment.setup(robot)?;
    let motion_end = path.duration();
    let steps = [h, h / 2.0, h / 4.0];
    let mut settings: Vec<(usize, Hold, Startup)> = Vec::new();
    for &order in orders {
        for hold in [Hold::Sample, Hold::Average, Hold::Impulse, Hold::Corrected] {
            settings.push((order, hold, Startup::AtRest));
        }
    }
    if let Some(&top) = orders.last() {
        settings.push((top, Hold::Corrected, Startup::RampUp));
    }
    let mut rows = Vec::new();
    for (order, hold, startup) in settings {
        let mut errors = Vec::new();
        for &step in &steps {
            let z = sample_outputs(&path, &map, step, (motion_end / step).ceil() as usize + 4);
            let (refs, _) = dae_references(robot.clone(), &z, step, order, startup, hold, &guess)?;
            let setup = LoopSetup { h: step, pid: None, motion_end, points: 2, accuracy: Accuracy::default(), start: 0.0 };
            errors.push(closed_loop(robot.clone(), &guess, &path, &map, &refs, &setup)?.max_path_error_motion * 1e3);
        }
        rows.push(ConvergenceRow {
            order,
            hold: hold.name().into(),
            startup: match startup {
                Startup::AtRest => "at-rest".into(),
                Startup::RampUp => "ramp-up".into(),
            },
            h: steps.to_vec(),
            observed_order: errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect(),
            max_path_error_mm: errors,
        });
    }
    Ok(rows)
}
