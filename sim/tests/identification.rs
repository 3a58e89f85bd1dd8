//! Identification of the paper robot's tool mass from motor data: the plant
//! (DOP853) carries a tool 10 kg off the model's, the motor PID drives it
//! through a joint-space excitation, and the fit recovers the plant's mass
//! from the torques and motor positions alone.

use flexdae_model::Model;
use flexdae_planar5dof::Planar5dof;
use flexdae_sim::identification::{IdentifyError, IdentifyOptions, MotorData, excitation_run, identify, measured};
use flexdae_sim::pid::PidGains;
use nalgebra::SVector;

const H: f64 = 0.0005;

/// A 20-bit encoder behind a gear ratio of 100, in arm-side radians.
const ENCODER: f64 = 2.0 * std::f64::consts::PI / (1u64 << 20) as f64 / 100.0;

fn tool_mass() -> (usize, f64) {
    let index = Planar5dof::INFO.parameter_index("rb3.mass").unwrap();
    (index, Planar5dof::nominal().parameters()[index])
}

/// Four seconds of excitation (0.2 rad at 0.75 and 1.1 Hz) with the plant's tool `delta` kg off.
fn excitation_data(delta: f64) -> MotorData<2> {
    let robot = Planar5dof::nominal();
    let mut parameters = robot.parameters().to_vec();
    parameters[tool_mass().0] += delta;
    let plant = Planar5dof::from_parameters(&parameters).unwrap();
    let m_m = robot.dynamics_terms(&flexdae_model::State::zeros()).m_m;
    let gains: [PidGains; 2] = std::array::from_fn(|j| PidGains::triple_pole(m_m[j], 20.0));
    excitation_run(plant, &SVector::from([0.0, 0.3]), (0.2, &[0.75, 1.1], 4.0), H, &gains).unwrap()
}

#[test]
fn the_tool_mass_comes_back_from_noise_free_motor_data() {
    let robot = Planar5dof::nominal();
    for delta in [-10.0, 10.0] {
        let estimate = identify(&robot, &excitation_data(delta), &["rb3.mass"], &IdentifyOptions::default()).unwrap();
        let error = estimate.values[0] - (tool_mass().1 + delta);
        // what remains is the BDF 4 arm simulation's against the plant's DOP853
        assert!(error.abs() < 1e-3, "tool {delta:+} kg: estimate off by {error:.2e} kg");
        assert!(estimate.iterations <= 6, "{} Gauss-Newton iterations", estimate.iterations);
    }
}

#[test]
fn with_measurement_noise_the_estimate_is_within_its_standard_deviations() {
    let robot = Planar5dof::nominal();
    for (delta, seed) in [(-10.0, 1), (10.0, 2)] {
        let data = measured(&excitation_data(delta), 0.01, ENCODER, seed).unwrap();
        let estimate = identify(&robot, &data, &["rb3.mass"], &IdentifyOptions::default()).unwrap();
        let (error, std) = (estimate.values[0] - (tool_mass().1 + delta), estimate.std[0]);
        assert!(error.abs() < 4.0 * std, "tool {delta:+} kg: off by {error:.4} kg, {:.1} standard deviations", error / std);
        assert!(std > 1e-3 && std < 0.05, "standard deviation {std:.4} kg");
    }
}

#[test]
fn a_parameter_the_motion_does_not_move_is_refused_by_name() {
    // the arm turns about y only: the tool's inertia about x never acts
    let result = identify(&Planar5dof::nominal(), &excitation_data(0.0), &["rb3.mass", "rb3.inertia.xx"], &IdentifyOptions::default());
    match result {
        Err(IdentifyError::NotExcited { parameter, condition }) => {
            assert_eq!(parameter, "rb3.inertia.xx");
            assert!(condition > 1e8, "condition {condition:.2e}");
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
    let unknown = identify(&Planar5dof::nominal(), &excitation_data(0.0), &["rb3.weight"], &IdentifyOptions::default());
    assert_eq!(unknown, Err(IdentifyError::UnknownParameter("rb3.weight".into())));
}
