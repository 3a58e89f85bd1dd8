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
        // what remains is the BDF 4 arm simulation's against the plant's DOP853 (2e-7 kg)
        assert!(error.abs() < 1e-5, "tool {delta:+} kg: estimate off by {error:.2e} kg");
        assert!(estimate.iterations <= 10, "{} Gauss-Newton iterations", estimate.iterations);
    }
}

/// Over twelve noise draws on one run, the estimates scatter as much as the
/// standard deviation each fit reports.
#[test]
fn with_measurement_noise_the_estimates_scatter_as_their_standard_deviation_says() {
    let robot = Planar5dof::nominal();
    let (run, plant_mass) = (excitation_data(10.0), tool_mass().1 + 10.0);
    let fits: Vec<(f64, f64)> = (1..=12)
        .map(|seed| {
            let estimate = identify(&robot, &measured(&run, 0.01, ENCODER, seed).unwrap(), &["rb3.mass"], &IdentifyOptions::default()).unwrap();
            (estimate.values[0] - plant_mass, estimate.std[0])
        })
        .collect();
    let reported = fits.iter().map(|(_, s)| s).sum::<f64>() / fits.len() as f64;
    let mean = fits.iter().map(|(e, _)| e).sum::<f64>() / fits.len() as f64;
    let scatter = (fits.iter().map(|(e, _)| (e - mean).powi(2)).sum::<f64>() / (fits.len() - 1) as f64).sqrt();
    let within_one = fits.iter().filter(|(e, s)| e.abs() <= *s).count();
    eprintln!("reported {reported:.4} kg, scatter {scatter:.4} kg, mean error {mean:+.4} kg, {within_one} of 12 within one standard deviation");
    assert!(reported > 1e-3 && reported < 0.05, "reported standard deviation {reported:.4} kg");
    assert!((0.5..1.6).contains(&(scatter / reported)), "the estimates scatter by {scatter:.4} kg, the fits report {reported:.4} kg");
    assert!(mean.abs() < 3.0 * reported / (fits.len() as f64).sqrt(), "mean error {mean:+.4} kg: biased");
    assert!(within_one >= 5 && fits.iter().all(|(e, s)| e.abs() < 4.0 * s), "{within_one} of 12 within one standard deviation: {fits:?}");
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
