//! Gearboxes as strain-wave gears have them (`robot-specs/planar5dof_sw.yaml`,
//! soft near zero torque and stiffer beyond): the paper's circle at BDF 4
//! (corrected hold), h = 0.5 ms, under the paper's motor PID, the plant
//! having these gearboxes. The feedforward from the same model tracks as the
//! paper's robot does; the one from the paper's linear gearbox model misses
//! by the gearbox's deflection error.

use flexdae_model::Model;
use flexdae_planar5dof::Planar5dof;
use flexdae_planar5dof_sw::Planar5dofSw;
use flexdae_sim::experiment::Experiment;
use flexdae_sim::hold::Hold;
use flexdae_sim::pid::PidGains;
use flexdae_sim::plant::Accuracy;
use flexdae_sim::run::{LoopSetup, closed_loop, dae_references, sample_outputs};
use flexdae_solver::Startup;

#[test]
fn the_soft_then_stiff_model_tracks_where_the_linear_one_does_not() {
    let experiment = Experiment::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments/paper.yaml")).unwrap();
    let (plant, linear) = (Planar5dofSw::nominal(), Planar5dof::nominal());
    let (guess, path, map) = experiment.setup(&plant).unwrap();
    let h = 0.0005;
    let motion_end = path.duration();
    let z = sample_outputs(&path, &map, h, ((motion_end + experiment.settle_time) / h).ceil() as usize);
    let (own, states) = dae_references(plant.clone(), &z, h, 4, Startup::AtRest, Hold::Corrected, &guess).unwrap();
    let (paper, _) = dae_references(linear, &z, h, 4, Startup::AtRest, Hold::Corrected, &guess).unwrap();
    let inertia = plant.dynamics_terms(&states[0]).m_m;
    let gains: [PidGains; 2] = std::array::from_fn(|j| PidGains::triple_pole(inertia[j], experiment.pid.bandwidth));
    let setup = LoopSetup { h, pid: Some(&gains), motion_end, points: 2, accuracy: Accuracy::default(), start: 0.0 };
    let error = |refs| closed_loop(plant.clone(), &guess, &path, &map, refs, &setup).unwrap().max_path_error_motion * 1e3;
    let (with_own, with_linear) = (error(&own), error(&paper));
    println!("strain-wave gearboxes: path error {with_own:.6} mm with their own model, {with_linear:.4} mm with the linear one");
    assert!(with_own < 1e-3, "{with_own} mm");
    assert!(with_linear > 100.0 * with_own, "{with_linear} mm against {with_own} mm");
}
