//! Payload identification in the paper's experiment: before the feedforward
//! runs, the controller drives the real robot (the plant, its tool mass off
//! the model's) through an excitation, measures the motor torques and
//! positions with noise, identifies the tool mass ([`crate::identification`])
//! and computes the feedforward with it.

use crate::error::SimError;
use crate::experiment::{Case, CaseResult, Experiment, IdentificationSpec, pid_gains, run_case, with_tool_mass_delta};
use crate::identification::{IdentifyOptions, MotorData, excitation_run, identify, measured};
use crate::run::{dae_references, sample_outputs};
use flexdae_model::Model;
use flexdae_solver::{Startup, initial_state_at_rest};
use serde::Serialize;

/// The tool mass identified for one plant.
#[derive(Debug, Clone, Serialize)]
pub struct IdentifiedMass {
    /// The plant's tool-mass error, kg.
    pub tool_mass_delta_kg: f64,
    /// The plant's tool mass, kg.
    pub plant_kg: f64,
    /// Identified from the noisy measurements, kg.
    pub estimate_kg: f64,
    /// Its standard deviation, kg.
    pub std_kg: f64,
    /// Identified from the same run measured without noise, kg: the
    /// difference to `plant_kg` is the method's own error, the rest noise.
    pub noise_free_kg: f64,
    /// Samples of the excitation run.
    pub samples: usize,
}

/// For every tool-mass error but 0: identify the plant's tool mass, then run
/// the DAE feedforward (BDF 1 and the best order, with their holds) computed
/// with it, at every sample time, as methods `dae-bdf1-identified` and
/// `dae-bdf<k>-identified`. `progress` hears of each case.
pub fn identified_cases<R: Model<N, M>, const N: usize, const M: usize>(
    experiment: &Experiment,
    spec: &IdentificationSpec,
    robot: &R,
    mut progress: impl FnMut(&CaseResult),
) -> Result<(Vec<IdentifiedMass>, Vec<CaseResult>), SimError> {
    let (guess, path, map) = experiment.setup(robot)?;
    let parameter = experiment.tool_mass_parameter.as_str();
    let mass_index =
        R::INFO.parameter_index(parameter).ok_or_else(|| SimError::setup(format!("tool_mass_parameter: the robot has no parameter {parameter}")))?;
    let gains = pid_gains(experiment, robot);
    let start = initial_state_at_rest(robot, &map.outputs(&path.at(0.0)[0], false), &guess).map_err(|e| SimError::solver(format!("initial state: {e}")))?;
    let (mut masses, mut results) = (Vec::new(), Vec::new());
    for (k, &delta) in experiment.tool_mass_deltas.iter().filter(|d| **d != 0.0).enumerate() {
        let plant = with_tool_mass_delta(robot, mass_index, delta)?;
        let h0 = experiment.sample_times[0];
        let run = excitation_run(plant.clone(), &start.q_m, (spec.amplitude, &spec.frequencies, spec.duration), h0, &gains)?;
        let noisy = measured(&run, spec.torque_noise, spec.encoder_resolution, spec.seed + k as u64)?;
        let fit = |data: &MotorData<M>| {
            identify(robot, data, &[parameter], &IdentifyOptions::default()).map_err(|e| SimError::solver(format!("identification, tool {delta:+} kg: {e}")))
        };
        let (estimate, noise_free) = (fit(&noisy)?, fit(&run)?);
        masses.push(IdentifiedMass {
            tool_mass_delta_kg: delta,
            plant_kg: plant.parameters()[mass_index],
            estimate_kg: estimate.values[0],
            std_kg: estimate.std[0],
            noise_free_kg: noise_free.values[0],
            samples: run.u.len(),
        });
        let model = with_tool_mass_delta(robot, mass_index, estimate.values[0] - robot.parameters()[mass_index])?;
        for &h in &experiment.sample_times {
            let z = sample_outputs(&path, &map, h, ((path.duration() + experiment.settle_time) / h).ceil() as usize);
            for (order, hold) in [(1, experiment.holds.dae_bdf1), (experiment.best_order, experiment.holds.dae_best)] {
                let clock = std::time::Instant::now();
                let (refs, _) = dae_references(model.clone(), &z, h, order, Startup::AtRest, hold, &guess)?;
                let case = Case {
                    method: format!("dae-bdf{order}-identified"),
                    hold,
                    h,
                    tool_mass_delta_kg: delta,
                    feedforward_seconds: clock.elapsed().as_secs_f64(),
                };
                let result = run_case(experiment, (&guess, &path, &map), &gains, &refs, plant.clone(), case)?;
                progress(&result);
                results.push(result);
            }
        }
    }
    Ok((masses, results))
}
