//! One closed-loop case: a feedforward computed ahead over the whole reference,
//! then the plant driven by the held feedforward torque plus the motor PID.

use crate::error::SimError;
use crate::hold::Hold;
use crate::path::{CirclePath, OutputMap};
use crate::pid::{Pid, PidGains};
use crate::plant::{Accuracy, Plant};
use flexdae_model::{Model, State};
use flexdae_solver::{Options, Startup, initial_state_at_rest, solve_trajectory};
use nalgebra::{SVector, Vector3};

/// Reference samples `Z_d(t_k)`, `t_k = k h`, for `k = 0..=n`.
pub fn sample_outputs<const M: usize>(path: &CirclePath, map: &OutputMap<M>, h: f64, samples: usize) -> Vec<SVector<f64, M>> {
    (0..=samples).map(|k| map.outputs(&path.at(k as f64 * h)[0], false)).collect()
}

/// The references' moves from each sample to the next, `k = 0..n`
/// (orientation outputs do not move): what a feedforward that must be smooth
/// at small sample times should be given ([`flexdae_solver::Feedforward::step_by`]).
/// The torque holds the reference's fourth difference; positions carry the
/// rounding of the tool's distance from the base, and even relative to the
/// circle's centre, the rounding of the path angle and of the radius, which at
/// 0.125 ms and BDF 4 is a ripple of 0.6 % of the peak torque.
pub fn sample_moves<const M: usize>(path: &CirclePath, map: &OutputMap<M>, h: f64, samples: usize) -> Vec<SVector<f64, M>> {
    (0..samples).map(|k| map.outputs(&path.sample_move(k, h), true)).collect()
}

/// What a feedforward gives the motor controllers, one entry per sample.
#[derive(Debug, Clone)]
pub struct References<const M: usize> {
    /// Feedforward torque at the samples.
    pub u: Vec<SVector<f64, M>>,
    /// Torque the hold applies over each interval `[t_n, t_n+1)`.
    pub held: Vec<SVector<f64, M>>,
    /// Motor position references.
    pub q_m: Vec<SVector<f64, M>>,
    /// Largest `|Gamma(q_a) - Z_d|` of the solution.
    pub max_constraint_residual: f64,
    /// Mean Newton iterations per step.
    pub mean_iterations: f64,
}

impl<const M: usize> References<M> {
    /// The same references for a plant whose `B` motors are these `M` (checked
    /// by the caller: `B == M`).
    pub fn recast<const B: usize>(&self) -> References<B> {
        let all = |v: &[SVector<f64, M>]| v.iter().map(recast).collect();
        References {
            u: all(&self.u),
            held: all(&self.held),
            q_m: all(&self.q_m),
            max_constraint_residual: self.max_constraint_residual,
            mean_iterations: self.mean_iterations,
        }
    }
}

/// The DAE feedforward of `robot` for the sampled reference (the robot at rest
/// at `z[0]` before `t = 0`, on the branch of `guess`), held by `hold`.
pub fn dae_references<F: Model<N, M>, const N: usize, const M: usize>(
    robot: F,
    z: &[SVector<f64, M>],
    h: f64,
    order: usize,
    startup: Startup,
    hold: Hold,
    guess: &SVector<f64, N>,
) -> Result<(References<M>, Vec<State<N, M>>), SimError> {
    let options = Options { startup, ..Options::default() };
    dae_references_with(robot, z, h, order, options, hold, guess)
}

/// [`dae_references`] with all solver options.
pub fn dae_references_with<F: Model<N, M>, const N: usize, const M: usize>(
    robot: F,
    z: &[SVector<f64, M>],
    h: f64,
    order: usize,
    options: Options,
    hold: Hold,
    guess: &SVector<f64, N>,
) -> Result<(References<M>, Vec<State<N, M>>), SimError> {
    let x0 = initial_state_at_rest(&robot, &z[0], guess).map_err(|e| SimError::solver(format!("initial state: {e}")))?;
    let check = robot.clone();
    let solution = solve_trajectory(robot, h, order, x0, 0.0, z, options).map_err(SimError::solver)?;
    let max_constraint_residual = solution.states.iter().zip(z).map(|(x, zk)| (check.output(&x.q_a) - zk).amax()).fold(0.0, f64::max);
    let steps = solution.iterations.len().saturating_sub(1).max(1);
    let references = References {
        held: hold.staircase(&check, h, &solution.u, &solution.states),
        u: solution.u.clone(),
        q_m: solution.states.iter().map(|x| x.q_m).collect(),
        max_constraint_residual,
        mean_iterations: solution.iterations.iter().sum::<usize>() as f64 / steps as f64,
    };
    Ok((references, solution.states))
}

/// One recorded instant of a run.
#[derive(Debug, Clone)]
pub struct TraceRow {
    /// Time.
    pub t: f64,
    /// Reference tool position.
    pub reference: Vector3<f64>,
    /// Simulated tool position.
    pub tool: Vector3<f64>,
    /// Path error (distance in the position outputs).
    pub error: f64,
    /// Held feedforward torque.
    pub u_ffw: Vec<f64>,
    /// Total torque (feedforward and PID).
    pub u: Vec<f64>,
    /// Motor position references.
    pub q_m_ref: Vec<f64>,
    /// Simulated motor positions.
    pub q_m: Vec<f64>,
}

/// Result of a closed-loop run.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Largest path error from the start to the standstill of the reference.
    pub max_path_error_motion: f64,
    /// Largest path error over the whole run, settling included.
    pub max_path_error_whole_run: f64,
    /// Largest error of an orientation output (rad) over the whole run.
    pub max_orientation_error: f64,
    /// Samples (one row per sample instant; errors also checked between samples).
    pub trace: Vec<TraceRow>,
}

/// How the closed loop is run.
#[derive(Debug, Clone, Copy)]
pub struct LoopSetup<'a, const M: usize> {
    /// Sample time.
    pub h: f64,
    /// PID gains, or `None` for open loop.
    pub pid: Option<&'a [PidGains; M]>,
    /// End of the reference motion.
    pub motion_end: f64,
    /// Points per sample interval at which the path error is checked.
    pub points: usize,
    /// Plant integrator accuracy.
    pub accuracy: Accuracy,
    /// Path time of sample 0 (negative for a feedforward that starts before
    /// the path, with pre-actuation); the plant rests at the path's start.
    pub start: f64,
}

fn recast<const A: usize, const B: usize>(v: &SVector<f64, A>) -> SVector<f64, B> {
    SVector::from_column_slice(v.as_slice())
}

/// Drive `plant` (at rest at the reference start) with the references.
pub fn closed_loop<P: Model<N, M>, const N: usize, const M: usize, const MF: usize>(
    plant: P,
    guess: &SVector<f64, N>,
    path: &CirclePath,
    map: &OutputMap<M>,
    refs: &References<MF>,
    setup: &LoopSetup<'_, M>,
) -> Result<Outcome, SimError> {
    if MF != M {
        return Err(SimError::setup(format!("the feedforward has {MF} motors, the plant {M}")));
    }
    let z0 = map.outputs(&path.at(setup.start)[0], false);
    let x0 = initial_state_at_rest(&plant, &z0, guess).map_err(|e| SimError::solver(format!("plant initial state: {e}")))?;
    // the plant's clock starts at 0 at sample 0
    let mut sim = Plant::new(plant, x0, 0.0, setup.accuracy);
    let u_ffw: Vec<SVector<f64, M>> = refs.held.iter().map(recast).collect();
    let q_ref: Vec<SVector<f64, M>> = refs.q_m.iter().map(recast).collect();
    let mut pid = setup.pid.map(|g| Pid::new(*g, setup.h));
    let positions = map.position_indices();
    let error_at = |t: f64, tool: &Vector3<f64>| -> (Vector3<f64>, f64) {
        let reference = path.at(t)[0];
        let e2: f64 = positions.iter().flatten().map(|&i| (tool[i] - reference[i]).powi(2)).sum();
        (reference, e2.sqrt())
    };
    let (mut motion, mut whole, mut orientation) = (0.0_f64, 0.0_f64, 0.0_f64);
    let mut trace = Vec::with_capacity(u_ffw.len());
    for (n, reference_q_m) in q_ref.iter().enumerate().take(u_ffw.len() - 1) {
        let t = n as f64 * setup.h + setup.start;
        let x = *sim.state();
        let held = u_ffw[n];
        let u = match pid.as_mut() {
            Some(p) => held + p.update(reference_q_m, &x.q_m),
            None => held,
        };
        let tool = sim.tool_position();
        let (reference, error) = error_at(t, &tool);
        trace.push(TraceRow {
            t,
            reference,
            tool,
            error,
            u_ffw: held.as_slice().to_vec(),
            u: u.as_slice().to_vec(),
            q_m_ref: reference_q_m.as_slice().to_vec(),
            q_m: x.q_m.as_slice().to_vec(),
        });
        let points = sim.advance(&u, setup.h, setup.points).map_err(SimError::solver)?;
        for (clock, xp) in points {
            let tp = clock + setup.start;
            let tool = sim.robot().tool_pose(&xp.q_a).0;
            let (_, e) = error_at(tp, &tool);
            whole = whole.max(e);
            if tp <= setup.motion_end + 1e-12 {
                motion = motion.max(e);
            }
            let outputs = sim.robot().output(&xp.q_a);
            let held = map.outputs(&tool, false);
            for (i, axis) in positions.iter().enumerate() {
                if axis.is_none() {
                    orientation = orientation.max(flexdae_model::wrap_angle(outputs[i] - held[i]).abs());
                }
            }
        }
    }
    Ok(Outcome { max_path_error_motion: motion, max_path_error_whole_run: whole, max_orientation_error: orientation, trace })
}
