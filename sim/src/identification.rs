//! Parameter identification from what a controller measures: the motor
//! torques and motor positions, sampled at `h` (arm positions are not
//! measured).
//!
//! Output error: the arm model, driven by the measured motor motion through
//! the gearbox springs and dampers, is simulated from rest (BDF on the
//! generated arm residual and its exact Jacobians), and predicts the motor
//! torque `u = M_m a_m - tau_m`. A Gauss-Newton fit of the chosen parameters
//! minimises the difference to the measured torque, each motor's torque
//! weighted by its spread, with sensitivities by central differences of the
//! simulation; the standard deviations come from the fit's covariance.
//!
//! The torque of a digital controller is held over each sample interval: the
//! central second difference of the motor positions at `t_n` is the motor
//! acceleration averaged over the two intervals around it with triangular
//! weights, so it is compared with the mean of their two held torques, and
//! the gearbox torque in the model's prediction is averaged with the same
//! weights (`(g_{n-1} + 10 g_n + g_{n+1}) / 12`, exact to cubic terms): a
//! stiff gearbox's torque changes much within a sample.

use crate::error::SimError;
use flexdae_model::{Model, State};
use flexdae_solver::RowRoles;
use flexdae_solver::linalg::Lu;
use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use std::fmt;
use std::path::Path;

/// Motor data sampled at `h`: row `n` at `t_n = n h`, the torque `u[n]`
/// held over `[t_n, t_n+1)`.
#[derive(Debug, Clone, PartialEq)]
pub struct MotorData<const M: usize> {
    /// Sample time (s).
    pub h: f64,
    /// Motor torques.
    pub u: Vec<SVector<f64, M>>,
    /// Motor positions.
    pub q_m: Vec<SVector<f64, M>>,
    /// Motor speeds, if measured (else central differences of the positions).
    pub v_m: Option<Vec<SVector<f64, M>>>,
}

/// Settings of the fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdentifyOptions {
    /// BDF order of the arm simulation.
    pub order: usize,
    /// Gauss-Newton iteration limit.
    pub max_iterations: usize,
    /// Largest condition number of the scaled sensitivities accepted.
    pub max_condition: f64,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        Self { order: 4, max_iterations: 20, max_condition: 1e8 }
    }
}

/// The estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// Parameter names, as asked for.
    pub names: Vec<String>,
    /// Estimated values.
    pub values: Vec<f64>,
    /// Their standard deviations.
    pub std: Vec<f64>,
    /// Gauss-Newton iterations.
    pub iterations: usize,
    /// Root mean square torque residual of each motor at the estimate (N m).
    pub rms_residual: Vec<f64>,
    /// Condition number of the scaled sensitivities.
    pub condition: f64,
}

/// Why identification failed.
#[derive(Debug, Clone, PartialEq)]
pub enum IdentifyError {
    /// A name that is not one of the model's parameters.
    UnknownParameter(String),
    /// The data are unusable (too short, not finite, not starting at rest).
    Data(String),
    /// The data do not excite a parameter: it is the largest part of the
    /// direction the fit cannot see.
    NotExcited {
        /// The parameter.
        parameter: String,
        /// Condition number of the scaled sensitivities.
        condition: f64,
    },
    /// The arm simulation failed (a parameter value the model refuses, or
    /// Newton did not converge at a sample).
    Simulation(String),
    /// Gauss-Newton did not settle.
    NotConverged {
        /// Iterations spent.
        iterations: usize,
    },
}

impl fmt::Display for IdentifyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::UnknownParameter(name) => write!(f, "{name} is not a parameter of the model"),
            Self::Data(why) => write!(f, "{why}"),
            Self::NotExcited { parameter, condition } => write!(
                f,
                "the data do not excite {parameter}: the sensitivities have condition number {condition:.2e}; identify it from a motion that moves it, or leave it out"
            ),
            Self::Simulation(why) => write!(f, "arm simulation: {why}"),
            Self::NotConverged { iterations } => write!(f, "Gauss-Newton did not converge in {iterations} iterations"),
        }
    }
}

impl std::error::Error for IdentifyError {}

/// Newton iterations per sample of the arm simulation.
const SAMPLE_ITERATIONS: usize = 12;

/// A Gauss-Newton step below this fraction of every estimate's standard
/// deviation ends the fit.
const CONVERGED_SPREAD: f64 = 1e-3;

/// Relative step of the central differences of the sensitivities.
const DIFFERENCE_STEP: f64 = 1e-5;

/// The arm positions at rest with the motors at `q_m`: the springs balance
/// gravity. Newton on the arm residual from the actuated DOFs at their
/// motors' positions and the others at 0.
fn rest_positions<R: Model<N, M>, const N: usize, const M: usize>(robot: &R, roles: &RowRoles<N, M>, q_m: &SVector<f64, M>) -> Option<SVector<f64, N>> {
    let mut q_a = SVector::<f64, N>::from_fn(|k, _| roles.motor_dof.iter().position(|&d| d == k).map_or(0.0, |j| q_m[j]));
    for _ in 0..50 {
        let x = State { q_a, q_m: *q_m, v_a: SVector::zeros(), v_m: SVector::zeros() };
        let r = robot.arm_residual(&x, &SVector::zeros());
        let step = Lu::new(robot.arm_residual_jacobians(&x, &SVector::zeros()).dq_a)?.solve(&r);
        q_a -= step;
        if !flexdae_model::all_finite(&q_a) {
            return None;
        }
        if step.amax() <= 16.0 * f64::EPSILON * q_a.amax().max(1.0) {
            return Some(q_a);
        }
    }
    None
}

/// The model's motor torque at samples `1 .. len - 2` of `data` (the
/// gearbox torque averaged as the central difference averages the motor
/// acceleration), the arm simulated from rest at the first sample.
pub fn predicted_torques<R: Model<N, M>, const N: usize, const M: usize>(
    robot: &R,
    data: &MotorData<M>,
    order: usize,
) -> Result<Vec<SVector<f64, M>>, IdentifyError> {
    let roles = RowRoles::of::<R>().ok_or_else(|| IdentifyError::Simulation("the model's motors do not name its DOFs".into()))?;
    let h = data.h;
    let alpha = &flexdae_solver::bdf::coefficients(order)[..=order];
    let rest = rest_positions(robot, &roles, &data.q_m[0]).ok_or_else(|| IdentifyError::Simulation("no rest state at the first sample".into()))?;
    // positions and velocities of the samples before, newest last (at rest before t = 0)
    let mut q = vec![rest; order + 1];
    let mut v = vec![SVector::<f64, N>::zeros(); order + 1];
    // the model's torque at each sample with the central acceleration, and the gearbox torque on the motors
    let at_rest = State { q_a: rest, q_m: data.q_m[0], v_a: SVector::zeros(), v_m: SVector::zeros() };
    let (mut torques, mut gearbox) = (Vec::with_capacity(data.q_m.len()), vec![-robot.motor_torque(&at_rest, &SVector::zeros())]);
    for n in 1..data.q_m.len() - 1 {
        let v_m = data.v_m.as_ref().map_or_else(|| (data.q_m[n + 1] - data.q_m[n - 1]) / (2.0 * h), |v| v[n]);
        let a_m = (data.q_m[n + 1] - data.q_m[n] * 2.0 + data.q_m[n - 1]) / (h * h);
        let len = q.len();
        let history =
            ((1..=order).fold(SVector::zeros(), |s, i| s + q[len - i] * alpha[i]), (1..=order).fold(SVector::zeros(), |s, i| s + v[len - i] * alpha[i]));
        let motors = State { q_a: q[len - 1] * 2.0 - q[len - 2], q_m: data.q_m[n], v_a: SVector::zeros(), v_m };
        let x = arm_step(robot, motors, history, alpha[0], h)
            .ok_or_else(|| IdentifyError::Simulation(format!("Newton did not converge at t = {:.4} s", n as f64 * h)))?;
        q.rotate_left(1);
        v.rotate_left(1);
        (q[len - 1], v[len - 1]) = (x.q_a, x.v_a);
        torques.push(robot.motor_torque(&x, &a_m));
        gearbox.push(-robot.motor_torque(&x, &SVector::zeros()));
    }
    // the central difference of the positions averages the acceleration over the two intervals
    // with triangular weights; the gearbox torque, averaged alike, (g[n-1] + 10 g[n] + g[n+1]) / 12
    Ok((1..gearbox.len() - 1).map(|n| torques[n - 1] - (gearbox[n - 1] - gearbox[n] * 2.0 + gearbox[n + 1]) / 12.0).collect())
}

/// One BDF step of the arm driven by the motors: from `x.q_a`, the arm
/// positions whose residual vanishes with the motors at `x.q_m`, `x.v_m`,
/// velocities `(alpha0 q + history.0) / h` and accelerations `(alpha0 v +
/// history.1) / h`. `None` if Newton does not converge or leaves the finite.
fn arm_step<R: Model<N, M>, const N: usize, const M: usize>(
    robot: &R,
    mut x: State<N, M>,
    (hist_q, hist_v): (SVector<f64, N>, SVector<f64, N>),
    alpha0: f64,
    h: f64,
) -> Option<State<N, M>> {
    let (c_v, c_a) = (alpha0 / h, alpha0 * alpha0 / (h * h));
    for _ in 0..SAMPLE_ITERATIONS {
        x.v_a = (x.q_a * alpha0 + hist_q) / h;
        let a_a = (x.v_a * alpha0 + hist_v) / h;
        let j = robot.arm_residual_jacobians(&x, &a_a);
        let matrix: SMatrix<f64, N, N> = j.dq_a + j.dv_a * c_v + robot.mass_matrix(&x.q_a) * c_a;
        let step = Lu::new(matrix)?.solve(&robot.arm_residual(&x, &a_a));
        x.q_a -= step;
        if !flexdae_model::all_finite(&x.q_a) {
            return None;
        }
        if step.amax() <= 64.0 * f64::EPSILON * x.q_a.amax().max(1.0) {
            x.v_a = (x.q_a * alpha0 + hist_q) / h;
            return Some(x);
        }
    }
    None
}

/// The torques the model's are compared with: at `t_n`, the mean of the
/// torques held over the two intervals around it, `n = 1 .. len - 2`.
fn measured_torques<const M: usize>(data: &MotorData<M>) -> Vec<SVector<f64, M>> {
    (1..data.u.len() - 2).map(|n| (data.u[n - 1] + data.u[n]) / 2.0).collect()
}

/// The weighted residual of the parameters `values` (at `indices` of the
/// model's parameter vector `base`).
fn weighted_residual<R: Model<N, M>, const N: usize, const M: usize>(
    base: &[f64],
    indices: &[usize],
    values: &[f64],
    data: &MotorData<M>,
    measured: &[SVector<f64, M>],
    weights: &SVector<f64, M>,
    order: usize,
) -> Result<DVector<f64>, IdentifyError> {
    let mut parameters = base.to_vec();
    for (&i, &v) in indices.iter().zip(values) {
        parameters[i] = v;
    }
    let robot = R::from_parameters(&parameters).map_err(|e| IdentifyError::Simulation(e.to_string()))?;
    let predicted = predicted_torques(&robot, data, order)?;
    Ok(DVector::from_iterator(measured.len() * M, measured.iter().zip(&predicted).flat_map(|(m, p)| (0..M).map(move |j| (m[j] - p[j]) * weights[j]))))
}

/// Check the data: finite, long enough, at rest at the start.
fn check<const M: usize>(data: &MotorData<M>) -> Result<(), IdentifyError> {
    if !(data.h.is_finite() && data.h > 0.0) {
        return Err(IdentifyError::Data(format!("the sample time must be > 0 (got {})", data.h)));
    }
    if data.u.len() != data.q_m.len() || data.v_m.as_ref().is_some_and(|v| v.len() != data.u.len()) || data.u.len() < 8 {
        return Err(IdentifyError::Data(format!("need at least 8 samples of torque and position alike (got {} and {})", data.u.len(), data.q_m.len())));
    }
    if let Some(n) = data.u.iter().zip(&data.q_m).position(|(u, q)| !(flexdae_model::all_finite(u) && flexdae_model::all_finite(q))) {
        return Err(IdentifyError::Data(format!("the sample at t = {} s is not finite", n as f64 * data.h)));
    }
    Ok(())
}

/// Estimate the parameters `names` of `robot` (its other parameters kept)
/// from `data`, starting from the model's values.
pub fn identify<R: Model<N, M>, const N: usize, const M: usize>(
    robot: &R,
    data: &MotorData<M>,
    names: &[&str],
    options: &IdentifyOptions,
) -> Result<Estimate, IdentifyError> {
    check(data)?;
    let indices: Vec<usize> =
        names.iter().map(|name| R::INFO.parameter_index(name).ok_or_else(|| IdentifyError::UnknownParameter((*name).to_owned()))).collect::<Result<_, _>>()?;
    let base = robot.parameters().to_vec();
    let measured = measured_torques(data);
    // each motor weighted by the spread of its torque
    let weights = SVector::<f64, M>::from_fn(|j, _| {
        let mean = measured.iter().map(|u| u[j]).sum::<f64>() / measured.len() as f64;
        let spread = (measured.iter().map(|u| (u[j] - mean).powi(2)).sum::<f64>() / measured.len() as f64).sqrt();
        if spread > 0.0 { 1.0 / spread } else { 1.0 }
    });
    let residual = |values: &[f64]| weighted_residual::<R, N, M>(&base, &indices, values, data, &measured, &weights, options.order);
    let mut values: Vec<f64> = indices.iter().map(|&i| base[i]).collect();
    for iteration in 1..=options.max_iterations {
        let e = residual(&values)?;
        let (sensitivities, scales) = sensitivities(&values, &e, &residual)?;
        let svd = sensitivities.clone().svd(true, true);
        let (largest, smallest) = (svd.singular_values.max(), svd.singular_values.min());
        let condition = if smallest > 0.0 { largest / smallest } else { f64::INFINITY };
        if condition.is_nan() || condition > options.max_condition {
            return Err(IdentifyError::NotExcited { parameter: names[least_seen(&svd)].to_owned(), condition });
        }
        // e(values + delta) ~ e - S delta / scales = 0 in the least-squares sense
        let delta_scaled = svd.solve(&e, 0.0).map_err(|why| IdentifyError::Simulation(why.to_owned()))?;
        let covariance = newey_west(&sensitivities, &e, M).ok_or(IdentifyError::NotConverged { iterations: iteration })?;
        let std_scaled: Vec<f64> = (0..values.len()).map(|k| covariance[(k, k)].max(0.0).sqrt()).collect();
        for (k, value) in values.iter_mut().enumerate() {
            *value += delta_scaled[k] * scales[k];
        }
        // converged when the step is far below the estimate's own spread (or at rounding)
        let settled = (0..values.len()).all(|k| delta_scaled[k].abs() <= CONVERGED_SPREAD * std_scaled[k] || delta_scaled[k].abs() <= 1e-12);
        if settled {
            let e = residual(&values)?;
            let rms_residual = (0..M).map(|j| (e.iter().skip(j).step_by(M).map(|v| v * v).sum::<f64>() / (e.len() / M) as f64).sqrt() / weights[j]).collect();
            let std = std_scaled.iter().zip(&scales).map(|(s, scale)| s * scale).collect();
            return Ok(Estimate { names: names.iter().map(|s| (*s).to_owned()).collect(), values, std, iterations: iteration, rms_residual, condition });
        }
    }
    Err(IdentifyError::NotConverged { iterations: options.max_iterations })
}

/// Lags of the residuals' correlation that the covariance takes in.
const CORRELATION_LAGS: usize = 4;

/// The covariance of the least-squares estimate with sensitivities `s` and
/// residuals `e` (`motors` rows a sample) when neighbouring samples'
/// residuals correlate, as they do here: each compared torque is the mean
/// of two held ones (lag-one correlation 1/2, which doubles the variance
/// against independent residuals), and the central differences of the
/// quantised positions correlate over two samples. Newey and West's
/// estimator, `(S^T S)^-1 Omega (S^T S)^-1` with `Omega` the scores'
/// covariance over Bartlett-weighted lags.
fn newey_west(s: &DMatrix<f64>, e: &DVector<f64>, motors: usize) -> Option<DMatrix<f64>> {
    let p = s.ncols();
    let samples = e.len() / motors;
    // each sample's score g_n = sum over its rows of s_row e_row
    let scores: Vec<DVector<f64>> =
        (0..samples).map(|n| (0..motors).fold(DVector::zeros(p), |g, j| g + s.row(n * motors + j).transpose() * e[n * motors + j])).collect();
    let mut omega = DMatrix::<f64>::zeros(p, p);
    for lag in 0..=CORRELATION_LAGS {
        let weight = 1.0 - lag as f64 / (CORRELATION_LAGS + 1) as f64;
        for n in lag..samples {
            let term = &scores[n] * scores[n - lag].transpose();
            omega += if lag == 0 { term } else { (&term + term.transpose()) * weight };
        }
    }
    let inverse = (s.transpose() * s).try_inverse()?;
    let dof = samples as f64 / (samples - p.min(samples - 1)) as f64;
    Some(&inverse * omega * &inverse * dof)
}

/// The parameter with the largest share of the direction the sensitivities
/// see least (the right singular vector of the smallest singular value).
fn least_seen(svd: &nalgebra::SVD<f64, nalgebra::Dyn, nalgebra::Dyn>) -> usize {
    let weakest = (0..svd.singular_values.len()).min_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b])).unwrap_or(0);
    svd.v_t.as_ref().map_or(0, |v_t| (0..v_t.ncols()).max_by(|&a, &b| v_t[(weakest, a)].abs().total_cmp(&v_t[(weakest, b)].abs())).unwrap_or(0))
}

/// `d e / d values` by central differences (forward ones for a parameter at
/// the bound of its kind, such as a damper of 0, which the model refuses to
/// take below), each column for the parameter scaled by its magnitude
/// (returned with the scales); `e` is the residual at `values`.
fn sensitivities(
    values: &[f64],
    e: &DVector<f64>,
    residual: &impl Fn(&[f64]) -> Result<DVector<f64>, IdentifyError>,
) -> Result<(DMatrix<f64>, Vec<f64>), IdentifyError> {
    let scales: Vec<f64> = values.iter().map(|v| v.abs().max(1e-3)).collect();
    let mut columns = Vec::with_capacity(values.len());
    for k in 0..values.len() {
        let delta = DIFFERENCE_STEP * scales[k];
        let shifted = |sign: f64| {
            let mut v = values.to_vec();
            v[k] += sign * delta;
            residual(&v)
        };
        // the residual falls as the parameter's share of the prediction grows: -de/dp
        let ahead = shifted(1.0)?;
        columns.push(match shifted(-1.0) {
            Ok(behind) => (behind - ahead) / (2.0 * DIFFERENCE_STEP),
            Err(_) => (e - ahead) / DIFFERENCE_STEP,
        });
    }
    Ok((DMatrix::from_columns(&columns), scales))
}

/// What a controller would have measured of `data`: white Gaussian noise of
/// `torque_noise` times each motor's peak torque on the torques, and the
/// motor positions rounded to the encoder's `resolution` (rad), from the
/// random generator seeded with `seed`.
pub fn measured<const M: usize>(data: &MotorData<M>, torque_noise: f64, resolution: f64, seed: u64) -> Result<MotorData<M>, SimError> {
    use rand::SeedableRng;
    use rand_distr::Distribution;
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let peaks = SVector::<f64, M>::from_fn(|j, _| data.u.iter().map(|u| u[j].abs()).fold(0.0, f64::max));
    let normal = rand_distr::StandardNormal;
    let u = data.u.iter().map(|u| SVector::from_fn(|j, _| u[j] + torque_noise * peaks[j] * Distribution::<f64>::sample(&normal, &mut rng))).collect();
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(SimError::setup(format!("the encoder resolution must be > 0 (got {resolution})")));
    }
    let q_m = data.q_m.iter().map(|q| q.map(|v| (v / resolution).round() * resolution)).collect();
    Ok(MotorData { h: data.h, u, q_m, v_m: data.v_m.clone() })
}

/// An identification run: each motor follows `q_m0 + amplitude sin^2(pi t /
/// T) sin(2 pi f_j t)` over `T = duration` (from rest to rest; motor `j` at
/// frequency `frequencies[j]`) under the motor PID `gains`, with the static
/// torque of the start as feedforward, on `plant`. Records the torque held
/// over each sample interval and the motor positions at its start.
pub fn excitation_run<R: Model<N, M>, const N: usize, const M: usize>(
    plant: R,
    q_m0: &SVector<f64, M>,
    (amplitude, frequencies, duration): (f64, &[f64], f64),
    h: f64,
    gains: &[crate::pid::PidGains; M],
) -> Result<MotorData<M>, SimError> {
    if frequencies.len() != M {
        return Err(SimError::setup(format!("need a frequency for each of the {M} motors (got {})", frequencies.len())));
    }
    let roles = RowRoles::of::<R>().ok_or_else(|| SimError::setup("the model's motors do not name its DOFs"))?;
    let q_a = rest_positions(&plant, &roles, q_m0).ok_or_else(|| SimError::solver("no rest state at the start of the excitation"))?;
    let x0 = State { q_a, q_m: *q_m0, v_a: SVector::zeros(), v_m: SVector::zeros() };
    let static_torque = plant.motor_torque(&x0, &SVector::zeros());
    let mut sim = crate::plant::Plant::new(plant, x0, 0.0, crate::plant::Accuracy::default());
    let mut pid = crate::pid::Pid::new(*gains, h);
    let samples = (duration / h).ceil() as usize;
    let (mut u, mut q_m) = (Vec::with_capacity(samples + 1), Vec::with_capacity(samples + 1));
    for n in 0..=samples {
        let t = n as f64 * h;
        let envelope = amplitude * (std::f64::consts::PI * (t / duration).min(1.0)).sin().powi(2);
        let reference = SVector::<f64, M>::from_fn(|j, _| q_m0[j] + envelope * (2.0 * std::f64::consts::PI * frequencies[j] * t).sin());
        let measured = sim.state().q_m;
        let torque = static_torque + pid.update(&reference, &measured);
        u.push(torque);
        q_m.push(measured);
        sim.advance(&torque, h, 1).map_err(|e| SimError::solver(format!("plant at t = {t:.4} s: {e}")))?;
    }
    Ok(MotorData { h, u, q_m, v_m: None })
}

/// Read motor data for `M` motors from `path`: a header `t,u1..uM,qm1..qmM`
/// and optionally `vm1..vmM`, one row per sample at a constant sample time.
/// Every problem names the file and the line.
pub fn read_motor_data<const M: usize>(path: &Path) -> Result<MotorData<M>, SimError> {
    let source = path.display().to_string();
    let columns = |prefix: &'static str| (1..=M).map(move |i| format!("{prefix}{i}"));
    let expected: Vec<String> = std::iter::once("t".to_owned()).chain(columns("u")).chain(columns("qm")).collect();
    let with_speeds: Vec<String> = expected.iter().cloned().chain(columns("vm")).collect();
    let mut reader = csv::ReaderBuilder::new().trim(csv::Trim::All).from_path(path).map_err(|e| SimError::input(&source, e))?;
    let header: Vec<String> = reader.headers().map_err(|e| SimError::input(&source, e))?.iter().map(str::to_owned).collect();
    let speeds = header == with_speeds;
    if !(speeds || header == expected) {
        return Err(SimError::input(
            &source,
            format!("header must be '{}' (optionally with ',{}'), got '{}'", expected.join(","), columns("vm").collect::<Vec<_>>().join(","), header.join(",")),
        ));
    }
    let (mut t, mut u, mut q_m, mut v_m) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (k, record) in reader.records().enumerate() {
        let values = crate::reference::finite_row(record, &source, k + 2)?;
        t.push(values[0]);
        u.push(SVector::from_column_slice(&values[1..=M]));
        q_m.push(SVector::from_column_slice(&values[M + 1..=2 * M]));
        if speeds {
            v_m.push(SVector::from_column_slice(&values[2 * M + 1..]));
        }
    }
    if t.len() < 8 {
        return Err(SimError::input(&source, format!("needs at least 8 samples (has {})", t.len())));
    }
    let h = t[1] - t[0];
    if h <= 0.0 {
        return Err(SimError::input(&source, format!("line 3: t = {} after t = {}: times must grow by a constant sample time", t[1], t[0])));
    }
    if let Some(k) = (0..t.len()).find(|&k| (t[k] - t[0] - k as f64 * h).abs() > 1e-6 * h) {
        return Err(SimError::input(&source, format!("line {}: t = {} is not on the sample grid of h = {h} from t = {}", k + 2, t[k], t[0])));
    }
    Ok(MotorData { h, u, q_m, v_m: speeds.then_some(v_m) })
}

/// `data` as the CSV that [`read_motor_data`] reads (all digits).
pub fn motor_data_csv<const M: usize>(data: &MotorData<M>) -> String {
    let names = |prefix: &str| (1..=M).map(|i| format!(",{prefix}{i}")).collect::<String>();
    let mut text = format!("t{}{}{}\n", names("u"), names("qm"), if data.v_m.is_some() { names("vm") } else { String::new() });
    for n in 0..data.u.len() {
        let speeds = data.v_m.as_ref().map(|v| v[n]);
        let row = data.u[n].iter().chain(data.q_m[n].iter()).chain(speeds.iter().flat_map(|v| v.iter())).map(|v| format!(",{v:e}")).collect::<String>();
        text.push_str(&format!("{:e}{row}\n", n as f64 * data.h));
    }
    text
}
