//! The non-minimum-phase comparison (`flexdae demo-industrial`): a robot with
//! unstable zero dynamics tracks a circle in a tilted plane, tool orientation
//! held, under the motor PID, with the noncausal (offline) and the preview
//! (controller) stable-inversion feedforward, the causal DAE feedforward, the
//! flexible-joint feedforward, and PID alone (with the static torques and
//! motor positions of each reference point), for several tool masses.

use crate::error::SimError;
use crate::experiment::{PathSpec, PidSpec, circle_from_start};
use crate::hold::Hold;
use crate::path::{CirclePath, OutputMap};
use crate::pid::PidGains;
use crate::plant::Accuracy;
use crate::profile::{PolynomialStep, SnapProfile};
use crate::run::{LoopSetup, Outcome, References, closed_loop, sample_outputs};
use flexdae_inversion::{NoncausalOptions, order_grows_modes, run_preview, solve_noncausal};
use flexdae_model::{Model, State};
use flexdae_solver::{Options, initial_state_at_rest, solve_trajectory};
use nalgebra::SVector;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// An experiment file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InversionExperiment {
    /// Robot spec, relative to the experiment file.
    pub robot: PathBuf,
    /// Its flexible-joint twin (the unactuated DOFs rigid), for the
    /// flexible-joint feedforward; relative to the experiment file.
    #[serde(default)]
    pub flexible_joint_robot: Option<PathBuf>,
    /// The parameter whose value the tool-mass cases scale.
    pub tool_mass_parameter: String,
    /// Arm positions near the start (the rest state's branch).
    pub initial_configuration: Vec<f64>,
    /// The circle.
    pub path: PathSpec,
    /// With a value `n`: the path angle is the polynomial step whose first `n`
    /// derivatives vanish at both ends, its peak speed `path.speed`
    /// (`path.acceleration` and `ramp_time` then unused); without, the
    /// S-curve profile with jumps in snap.
    #[serde(default)]
    pub smoothness: Option<usize>,
    /// Sample time, s.
    pub h: f64,
    /// BDF order of the feedforwards.
    pub order: usize,
    /// Time simulated after the motion, s.
    pub settle_time: f64,
    /// Plant tool mass over the model's, e.g. `[1.0, 0.9, 1.1]`.
    pub tool_mass_factors: Vec<f64>,
    /// Motor PID.
    pub pid: PidSpec,
    /// Points per sample interval at which the errors are checked.
    pub points_per_sample: usize,
}

impl InversionExperiment {
    /// Read an experiment file; the error names the file and the field.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let text = crate::experiment::read_experiment(path)?;
        let mut experiment: Self = serde_yaml_ng::from_str(&text).map_err(|e| SimError::input(path.display(), e))?;
        let base = path.parent().unwrap_or(Path::new("."));
        experiment.robot = base.join(&experiment.robot);
        experiment.flexible_joint_robot = experiment.flexible_joint_robot.map(|p| base.join(p));
        experiment.check().map_err(|e| SimError::input(path.display(), e))?;
        Ok(experiment)
    }

    fn check(&self) -> Result<(), String> {
        let positive = |name: &str, v: f64| if v.is_finite() && v > 0.0 { Ok(()) } else { Err(format!("{name}: must be positive (got {v})")) };
        positive("h", self.h)?;
        positive("path.radius", self.path.radius)?;
        positive("path.turns", self.path.turns)?;
        positive("pid.bandwidth", self.pid.bandwidth)?;
        for f in &self.tool_mass_factors {
            positive("tool_mass_factors", *f)?;
        }
        if !(self.settle_time.is_finite() && self.settle_time >= 0.0) {
            return Err(format!("settle_time: must be >= 0 (got {})", self.settle_time));
        }
        if !(1..=6).contains(&self.order) {
            return Err(format!("order: must be 1 to 6 (got {})", self.order));
        }
        if self.points_per_sample == 0 {
            return Err("points_per_sample: must be at least 1".into());
        }
        Ok(())
    }
}

/// One method under one tool mass.
#[derive(Debug, Clone, Serialize)]
pub struct InversionCase {
    /// `noncausal`, `preview`, `causal-bdfK`, `fjffw`, `pid`.
    pub method: String,
    /// Plant tool mass over the model's.
    pub tool_mass_factor: f64,
    /// Largest path error during the motion, mm (`None`: the feedforward failed).
    pub max_path_error_mm: Option<f64>,
    /// Largest orientation error over the run, mrad.
    pub max_orientation_error_mrad: Option<f64>,
    /// Largest held feedforward torque of any motor (what the motor gets), N m.
    pub peak_torque_nm: Option<f64>,
    /// How long before the motion the feedforward starts, ms.
    pub pre_actuation_ms: f64,
    /// Why the feedforward has no result.
    pub failure: Option<String>,
    /// The run (for plots).
    #[serde(skip)]
    pub outcome: Option<Outcome>,
}

/// A feedforward ready for the loop: its references and the path time of sample 0.
struct Feedforward<const M: usize> {
    references: References<M>,
    start: f64,
}

fn references<R: Model<N, M>, const N: usize, const M: usize>(robot: &R, h: f64, u: Vec<SVector<f64, M>>, states: &[State<N, M>]) -> References<M> {
    References {
        held: Hold::Corrected.staircase(robot, h, &u, states),
        u,
        q_m: states.iter().map(|x| x.q_m).collect(),
        max_constraint_residual: 0.0,
        mean_iterations: 0.0,
    }
}

/// The circle through the tool point of the start configuration, its output map and the guess.
pub fn setup<R: Model<N, M>, const N: usize, const M: usize>(
    experiment: &InversionExperiment,
    robot: &R,
) -> Result<(SVector<f64, N>, CirclePath, OutputMap<M>), SimError> {
    let (p, configuration) = (&experiment.path, &experiment.initial_configuration);
    let angle = 2.0 * std::f64::consts::PI * p.turns;
    match experiment.smoothness {
        Some(n) => {
            // p'(1/2) = (2n+1)! / (n!^2 4^n): the duration that peaks at the speed
            let peak_slope = (1..=n).fold(1.0, |acc, i| acc * (n + i) as f64 / i as f64 / 4.0) * (2 * n + 1) as f64;
            let duration = angle * p.radius * peak_slope / p.speed;
            circle_from_start(robot, configuration, p, PolynomialStep::new(angle, duration, n))
        }
        None => {
            let profile =
                SnapProfile::new(angle, p.speed / p.radius, p.acceleration / p.radius, p.ramp_time).map_err(|e| SimError::setup(format!("path: {e}")))?;
            circle_from_start(robot, configuration, p, profile)
        }
    }
}

/// Every method and tool mass of the experiment; `flexible_joint` adds the
/// flexible-joint feedforward (its model's motors must be the robot's).
pub fn run_inversion_experiment<R, J, const N: usize, const M: usize, const NJ: usize, const MJ: usize>(
    experiment: &InversionExperiment,
    robot: &R,
    flexible_joint: Option<&J>,
) -> Result<(CirclePath, Vec<InversionCase>), SimError>
where
    R: Model<N, M>,
    J: Model<NJ, MJ>,
{
    let (guess, path, map) = setup(experiment, robot)?;
    let h = experiment.h;
    let motion_end = path.duration();
    let z = sample_outputs(&path, &map, h, ((motion_end + experiment.settle_time) / h).ceil() as usize);
    let mass_index = R::INFO
        .parameter_index(&experiment.tool_mass_parameter)
        .ok_or_else(|| SimError::setup(format!("tool_mass_parameter: the robot has no parameter {}", experiment.tool_mass_parameter)))?;
    let x0 = initial_state_at_rest(robot, &z[0], &guess).map_err(|e| SimError::solver(format!("initial state: {e}")))?;
    let inertia = robot.dynamics_terms(&x0).m_m;
    let gains: [PidGains; M] = std::array::from_fn(|j| PidGains::triple_pole(inertia[j], experiment.pid.bandwidth));
    let mut methods: Vec<(String, Result<Feedforward<M>, SimError>)> = vec![
        ("noncausal".into(), noncausal(robot, experiment, &z, &guess)),
        ("preview".into(), preview(robot, experiment, &z, &x0)),
        (format!("causal-bdf{}", experiment.order), causal(robot, experiment, &z, &x0)),
    ];
    if let Some(fj) = flexible_joint {
        methods.push(("fjffw".into(), flexible_joint_feedforward::<R, J, N, M, NJ, MJ>(fj, experiment, &z, &guess)));
    }
    methods.push(("pid".into(), pid_alone(robot, h, &z, &x0)));
    let mut cases = Vec::new();
    for (method, feedforward) in methods {
        for &factor in &experiment.tool_mass_factors {
            let case = match &feedforward {
                Ok(ffw) => {
                    let mut params = robot.parameters().to_vec();
                    params[mass_index] *= factor;
                    let plant = R::from_parameters(&params).map_err(SimError::setup)?;
                    let setup =
                        LoopSetup { h, pid: Some(&gains), motion_end, points: experiment.points_per_sample, accuracy: Accuracy::default(), start: ffw.start };
                    let outcome = closed_loop(plant, &guess, &path, &map, &ffw.references, &setup).map_err(|e| SimError::solver(format!("{method}: {e}")))?;
                    let peak = ffw.references.held.iter().map(|u| u.amax()).fold(0.0, f64::max);
                    InversionCase {
                        method: method.clone(),
                        tool_mass_factor: factor,
                        max_path_error_mm: Some(outcome.max_path_error_motion * 1e3),
                        max_orientation_error_mrad: Some(outcome.max_orientation_error * 1e3),
                        peak_torque_nm: Some(peak),
                        pre_actuation_ms: 0.0 - ffw.start * 1e3,
                        failure: None,
                        outcome: Some(outcome),
                    }
                }
                Err(why) => InversionCase {
                    method: method.clone(),
                    tool_mass_factor: factor,
                    max_path_error_mm: None,
                    max_orientation_error_mrad: None,
                    peak_torque_nm: None,
                    pre_actuation_ms: 0.0,
                    failure: Some(why.to_string()),
                    outcome: None,
                },
            };
            cases.push(case);
        }
    }
    Ok((path, cases))
}

fn noncausal<R: Model<N, M>, const N: usize, const M: usize>(
    robot: &R,
    e: &InversionExperiment,
    z: &[SVector<f64, M>],
    guess: &SVector<f64, N>,
) -> Result<Feedforward<M>, SimError> {
    let options = NoncausalOptions { post_actuation: Some(0.0), ..NoncausalOptions::default() };
    let solution = solve_noncausal(robot, e.h, e.order, z, guess, &options).map_err(SimError::solver)?;
    Ok(Feedforward { references: references(robot, e.h, solution.u, &solution.states), start: solution.t[0] })
}

fn preview<R: Model<N, M>, const N: usize, const M: usize>(
    robot: &R,
    e: &InversionExperiment,
    z: &[SVector<f64, M>],
    x0: &State<N, M>,
) -> Result<Feedforward<M>, SimError> {
    let run = run_preview(robot, e.h, e.order, z, x0, None).map_err(SimError::solver)?;
    Ok(Feedforward { references: references(robot, e.h, run.u, &run.states), start: run.t[0] })
}

fn causal<R: Model<N, M>, const N: usize, const M: usize>(
    robot: &R,
    e: &InversionExperiment,
    z: &[SVector<f64, M>],
    x0: &State<N, M>,
) -> Result<Feedforward<M>, SimError> {
    if let Some(why) = order_grows_modes(robot, e.h, e.order, x0) {
        return Err(SimError::setup(why));
    }
    let solution = solve_trajectory(robot.clone(), e.h, e.order, *x0, 0.0, z, Options::default()).map_err(SimError::solver)?;
    Ok(Feedforward { references: references(robot, e.h, solution.u, &solution.states), start: 0.0 })
}

fn recast<const A: usize, const B: usize>(v: &SVector<f64, A>) -> SVector<f64, B> {
    SVector::from_column_slice(v.as_slice())
}

/// The causal feedforward of the flexible-joint twin (its DOFs the robot's
/// actuated ones), its torques and motor references for the full robot.
fn flexible_joint_feedforward<R, J, const N: usize, const M: usize, const NJ: usize, const MJ: usize>(
    fj: &J,
    e: &InversionExperiment,
    z: &[SVector<f64, M>],
    guess: &SVector<f64, N>,
) -> Result<Feedforward<M>, SimError>
where
    R: Model<N, M>,
    J: Model<NJ, MJ>,
{
    if MJ != M || J::INFO.motors != R::INFO.motors {
        return Err(SimError::setup(format!("the flexible-joint model's motors {:?} are not the robot's {:?}", J::INFO.motors, R::INFO.motors)));
    }
    let fj_guess = SVector::<f64, NJ>::from_fn(|i, _| R::INFO.dofs.iter().position(|d| Some(d) == J::INFO.dofs.get(i)).map_or(0.0, |k| guess[k]));
    let zj: Vec<SVector<f64, MJ>> = z.iter().map(recast).collect();
    let x0 = initial_state_at_rest(fj, &zj[0], &fj_guess).map_err(SimError::solver)?;
    let solution = solve_trajectory(fj.clone(), e.h, e.order, x0, 0.0, &zj, Options::default()).map_err(SimError::solver)?;
    let held = Hold::Corrected.staircase(fj, e.h, &solution.u, &solution.states);
    let references = References {
        held: held.iter().map(recast).collect(),
        u: solution.u.iter().map(recast).collect(),
        q_m: solution.states.iter().map(|x| recast(&x.q_m)).collect(),
        max_constraint_residual: 0.0,
        mean_iterations: 0.0,
    };
    Ok(Feedforward { references, start: 0.0 })
}

/// PID alone: the static torque and motor position of each reference point
/// (the robot at rest there, gravity and springs balanced), no dynamics.
fn pid_alone<R: Model<N, M>, const N: usize, const M: usize>(robot: &R, h: f64, z: &[SVector<f64, M>], x0: &State<N, M>) -> Result<Feedforward<M>, SimError> {
    let mut states = Vec::with_capacity(z.len());
    let mut previous = x0.q_a;
    for zk in z {
        let x = initial_state_at_rest(robot, zk, &previous).map_err(SimError::solver)?;
        previous = x.q_a;
        states.push(x);
    }
    let u: Vec<SVector<f64, M>> = states.iter().map(|x| robot.motor_torque(x, &SVector::zeros())).collect();
    let mut refs = references(robot, h, u, &states);
    refs.held = refs.u.clone();
    Ok(Feedforward { references: refs, start: 0.0 })
}
