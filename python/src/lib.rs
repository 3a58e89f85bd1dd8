//! `flexdae._native`: the extension module of the Python package `flexdae`
//! (`python/flexdae/__init__.py` is its face). A [`Robot`] is a spec with the
//! generated model of its structure; its methods run the same library code
//! as the command line, take and give numpy arrays, and raise
//! `FlexdaeError` with the command line's messages.

use flexdae::robot::{Resolved, resolve};
use flexdae_inversion::{NoncausalOptions, PreviewRunError, SampledReference, default_order, resolved_order, run_preview, solve_noncausal_falling_back};
use flexdae_model::{Model, State};
use flexdae_robots::RobotVisitor;
use flexdae_sim::identification::{IdentifyOptions, MotorData, identify};
use flexdae_sim::plant::{Accuracy, Plant};
use flexdae_solver::{Options, RowRoles, solve_trajectory};
use nalgebra::{SMatrix, SVector};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::collections::HashMap;
use std::path::PathBuf;

create_exception!(_native, FlexdaeError, PyValueError, "A refusal or failure of flexdae, with the command line's message.");

fn error(message: String) -> PyErr {
    FlexdaeError::new_err(message)
}

/// A result's arrays by name: values by rows, and the shape.
type Arrays = Vec<(&'static str, Vec<f64>, Vec<usize>)>;

/// Rows of `K` values as one flat list, with the shape `[rows, K]`.
fn stacked<const K: usize>(rows: impl Iterator<Item = SVector<f64, K>>) -> (Vec<f64>, Vec<usize>) {
    let data: Vec<f64> = rows.flat_map(|v| v.iter().copied().collect::<Vec<_>>()).collect();
    let shape = vec![data.len() / K.max(1), K];
    (data, shape)
}

/// A matrix by rows, shape `[R, C]`.
fn matrix<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> (Vec<f64>, Vec<usize>) {
    ((0..R).flat_map(|i| (0..C).map(move |j| m[(i, j)])).collect(), vec![R, C])
}

/// The times and the states' columns as arrays, one row per sample.
fn states_arrays<const N: usize, const M: usize>(t: &[f64], states: &[State<N, M>]) -> Arrays {
    let column = |name, (data, shape): (Vec<f64>, Vec<usize>)| (name, data, shape);
    vec![
        ("t", t.to_vec(), vec![t.len()]),
        column("q_a", stacked(states.iter().map(|x| x.q_a))),
        column("q_m", stacked(states.iter().map(|x| x.q_m))),
        column("v_a", stacked(states.iter().map(|x| x.v_a))),
        column("v_m", stacked(states.iter().map(|x| x.v_m))),
    ]
}

/// [`states_arrays`] with the torques.
fn trajectory<const N: usize, const M: usize>(t: &[f64], u: &[SVector<f64, M>], states: &[State<N, M>]) -> Arrays {
    let (data, shape) = stacked(u.iter().copied());
    let mut arrays = states_arrays(t, states);
    arrays.insert(1, ("u", data, shape));
    arrays
}

/// Rows of a 2-D array as vectors of `K`; the error names the argument.
fn rows_of<const K: usize>(name: &str, (data, rows, columns): &(Vec<f64>, usize, usize)) -> Result<Vec<SVector<f64, K>>, String> {
    if *columns != K {
        return Err(format!("{name}: {columns} columns, the robot has {K}"));
    }
    if let Some(i) = data.iter().position(|v| !v.is_finite()) {
        return Err(format!("{name}: row {} is not finite", i / K.max(1)));
    }
    Ok((0..*rows).map(|r| SVector::from_column_slice(&data[r * K..(r + 1) * K])).collect())
}

/// One vector of `K` values; the error names the argument.
fn vector_of<const K: usize>(name: &str, values: &[f64]) -> Result<SVector<f64, K>, String> {
    if values.len() != K {
        return Err(format!("{name}: {} values, the robot has {K}", values.len()));
    }
    Ok(SVector::from_column_slice(values))
}

/// A 2-D array copied out of Python: values by rows, rows, columns.
fn copied(array: &PyReadonlyArray2<'_, f64>) -> (Vec<f64>, usize, usize) {
    let view = array.as_array();
    let (rows, columns) = view.dim();
    (view.iter().copied().collect(), rows, columns)
}

/// The arrays as a dict of numpy arrays.
fn to_dict<'py>(py: Python<'py>, arrays: Arrays) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    for (name, data, shape) in arrays {
        dict.set_item(name, PyArray1::from_vec(py, data).reshape(shape)?)?;
    }
    Ok(dict)
}

/// `eval`: the model's terms at one state.
struct Evaluate {
    x: [Vec<f64>; 4],
    a_a: Vec<f64>,
}

impl RobotVisitor for Evaluate {
    type Output = Result<Arrays, String>;

    fn visit<const N: usize, const M: usize, R: Model<N, M>>(self, robot: R) -> Self::Output {
        let [q_a, q_m, v_a, v_m] = &self.x;
        let x = State { q_a: vector_of("q_a", q_a)?, q_m: vector_of("q_m", q_m)?, v_a: vector_of("v_a", v_a)?, v_m: vector_of("v_m", v_m)? };
        let a_a: SVector<f64, N> = vector_of("a_a", &self.a_a)?;
        if !(x.is_finite() && a_a.iter().all(|v| v.is_finite())) {
            return Err("the state is not finite".into());
        }
        let terms = robot.dynamics_terms(&x);
        let (position, rotation) = robot.tool_pose(&x.q_a);
        let vector = |name, v: Vec<f64>| {
            let len = v.len();
            (name, v, vec![len])
        };
        let with = |name, (data, shape): (Vec<f64>, Vec<usize>)| (name, data, shape);
        Ok(vec![
            with("mass_matrix", matrix(&robot.mass_matrix(&x.q_a))),
            vector("arm_residual", robot.arm_residual(&x, &a_a).as_slice().to_vec()),
            vector("rhs_a", terms.rhs_a.as_slice().to_vec()),
            vector("tau_m", terms.tau_m.as_slice().to_vec()),
            vector("motor_inertia", terms.m_m.as_slice().to_vec()),
            vector("tool_position", position.as_slice().to_vec()),
            with("tool_rotation", matrix(&rotation)),
            vector("z", robot.output(&x.q_a).as_slice().to_vec()),
            with("dz_dq_a", matrix(&robot.output_jacobian(&x.q_a))),
        ])
    }
}

/// `ffw`: the feedforward of a sampled reference, causal or stable inversion.
struct Feedforward {
    z: (Vec<f64>, usize, usize),
    h: f64,
    order: Option<usize>,
    guess: Option<Vec<f64>>,
    noncausal: Option<NoncausalOptions>,
    /// The preview solver, with its look-ahead in seconds (`None`: from the unstable zeros).
    preview: Option<Option<f64>>,
    /// Solve a reference that jumps or kinks ([`flexdae::ffw::roughness`]).
    allow_rough: bool,
    /// The rows of `z` are offsets from this output (`None`: absolute).
    reference_origin: Option<Vec<f64>>,
}

impl RobotVisitor for Feedforward {
    type Output = Result<Arrays, String>;

    fn visit<const N: usize, const M: usize, R: Model<N, M>>(self, robot: R) -> Self::Output {
        let z: Vec<SVector<f64, M>> = rows_of("z", &self.z)?;
        if z.len() < 2 {
            return Err("z: needs two samples or more".into());
        }
        if !self.allow_rough {
            let angle_output = RowRoles::of::<R>().map_or([false; M], |roles| roles.angle_output);
            let t: Vec<f64> = (0..z.len()).map(|k| k as f64 * self.h).collect();
            if let Some(why) = flexdae::ffw::roughness(&z, &angle_output, &t, |k| format!("row {k}"), "pass allow_rough=True") {
                return Err(format!("z: {why}"));
            }
        }
        let origin = flexdae::ffw::reference_origin(self.reference_origin.as_deref(), R::INFO.outputs, "reference_origin")?;
        let reference = SampledReference { origin, offsets: &z };
        let (x0, _) = flexdae::ffw::rest_state(&robot, &(origin + z[0]), &self.guess)?;
        // stable inversion: BDF 4 (3 at small h) unless it makes a decaying internal mode grow (then 2)
        let inversion_order = || match self.order {
            Some(order) => Ok(order),
            None => resolved_order(&robot, self.h, default_order(self.h), &x0).map(|(order, _)| order).map_err(|e| e.to_string()),
        };
        match (self.noncausal, self.preview) {
            (Some(options), _) => {
                // an order chosen here may fall back to BDF 2 (and then a failure is BDF 2's)
                let (order, may_fall_back) = (inversion_order()?, self.order.is_none());
                let (solution, _) = solve_noncausal_falling_back(&robot, self.h, order, may_fall_back, reference, &x0.q_a, &options, &mut |_, _| {})
                    .map_err(|e| flexdae::ffw::noncausal_failure(&robot, &x0, (&reference.outputs(), self.h), (order, may_fall_back), &e))?;
                Ok(trajectory(&solution.t, &solution.u, &solution.states))
            }
            (None, Some(look_ahead)) => {
                let samples = match look_ahead {
                    Some(s) if s.is_finite() && s >= 0.0 => Some((s / self.h).round() as usize),
                    Some(s) => return Err(format!("preview_time must be a number >= 0 (got {s})")),
                    None => None,
                };
                let run = run_preview(&robot, self.h, inversion_order()?, &z, &x0, samples).map_err(|e| match &e {
                    PreviewRunError::Step { partial, error } => flexdae::ffw::preview_failure(&robot, &x0, (&reference.outputs(), self.h), partial, error),
                    PreviewRunError::Setup(_) => e.to_string(),
                })?;
                let mut arrays = trajectory(&run.t, &run.u, &run.states);
                let (data, shape) = stacked(run.unbalanced_deflection.iter().map(|d| d.unwrap_or(SVector::repeat(f64::NAN))));
                arrays.push(("unbalanced_deflection", data, shape));
                Ok(arrays)
            }
            (None, None) => {
                if let Some(why) = flexdae::ffw::not_minimum_phase(&robot, &x0) {
                    return Err(format!("{why}: use noncausal=True (the whole path, offline) or preview=True (the controller's solver)"));
                }
                if let Some(why) = flexdae_inversion::order_grows_modes(&robot, self.h, self.order.unwrap_or(1), &x0) {
                    return Err(why);
                }
                let solution = solve_trajectory(robot, self.h, self.order.unwrap_or(1), x0, 0.0, &z, Options::default()).map_err(|e| e.to_string())?;
                Ok(trajectory(&solution.t, &solution.u, &solution.states))
            }
        }
    }
}

/// `simulate`: the robot from rest, each torque row held over one sample.
struct Simulate {
    u: (Vec<f64>, usize, usize),
    h: f64,
    z0: Vec<f64>,
    guess: Option<Vec<f64>>,
}

impl RobotVisitor for Simulate {
    type Output = Result<Arrays, String>;

    fn visit<const N: usize, const M: usize, R: Model<N, M>>(self, robot: R) -> Self::Output {
        let u: Vec<SVector<f64, M>> = rows_of("u", &self.u)?;
        let (x0, _) = flexdae::ffw::rest_state(&robot, &vector_of("z0", &self.z0)?, &self.guess)?;
        let mut plant = Plant::new(robot, x0, 0.0, Accuracy::default());
        let (mut t, mut states) = (vec![0.0], vec![x0]);
        for (k, uk) in u.iter().enumerate() {
            let (_, x) = *plant.advance(uk, self.h, 1).map_err(|e| format!("plant at sample {k}: {e}"))?.last().ok_or("plant: no state")?;
            t.push((k + 1) as f64 * self.h);
            states.push(x);
        }
        let (z, shape) = stacked(states.iter().map(|x| plant.robot().output(&x.q_a)));
        let mut arrays = states_arrays(&t, &states);
        arrays.push(("z", z, shape));
        Ok(arrays)
    }
}

/// `identify`: parameters from motor torques and positions.
struct Identify {
    u: (Vec<f64>, usize, usize),
    q_m: (Vec<f64>, usize, usize),
    h: f64,
    names: Vec<String>,
    order: usize,
}

impl RobotVisitor for Identify {
    type Output = Result<(Vec<f64>, Vec<f64>, usize, f64), String>;

    fn visit<const N: usize, const M: usize, R: Model<N, M>>(self, robot: R) -> Self::Output {
        let data = MotorData { h: self.h, u: rows_of("u", &self.u)?, q_m: rows_of("q_m", &self.q_m)?, v_m: None };
        let names: Vec<&str> = self.names.iter().map(String::as_str).collect();
        let estimate = identify(&robot, &data, &names, &IdentifyOptions { order: self.order, ..IdentifyOptions::default() }).map_err(|e| e.to_string())?;
        Ok((estimate.values, estimate.std, estimate.iterations, estimate.condition))
    }
}

/// A robot spec with its generated model.
#[pyclass(module = "flexdae._native", frozen, subclass)]
struct Robot {
    spec: PathBuf,
    resolved: Resolved,
}

impl Robot {
    fn run<T, V: RobotVisitor<Output = Result<T, String>>>(&self, visitor: V) -> PyResult<T> {
        self.resolved.visit(visitor).map_err(error)
    }
}

#[pymethods]
impl Robot {
    /// The spec at `spec` (YAML) and the generated model of its structure;
    /// `parameters` (name to value) replace the spec's values.
    #[new]
    #[pyo3(signature = (spec, parameters = None))]
    fn new(spec: PathBuf, parameters: Option<HashMap<String, f64>>) -> PyResult<Self> {
        let mut resolved = resolve(&spec).map_err(error)?;
        for (name, value) in parameters.unwrap_or_default() {
            let index = resolved.info.parameter_index(&name).ok_or_else(|| error(format!("parameters: {} has no parameter {name}", resolved.info.name)))?;
            if !value.is_finite() {
                return Err(error(format!("parameters: {name} must be a finite number (got {value})")));
            }
            resolved.parameters[index] = value;
        }
        Ok(Self { spec, resolved })
    }

    /// The generated model's name.
    #[getter]
    fn name(&self) -> &'static str {
        self.resolved.info.name
    }

    /// Arm DOF names, the order of `q_a`.
    #[getter]
    fn dofs(&self) -> Vec<&'static str> {
        self.resolved.info.dofs.to_vec()
    }

    /// Motor names, the order of `q_m` and `u`.
    #[getter]
    fn motors(&self) -> Vec<&'static str> {
        self.resolved.info.motors.to_vec()
    }

    /// Output names, the order of `z`.
    #[getter]
    fn outputs(&self) -> Vec<&'static str> {
        self.resolved.info.outputs.to_vec()
    }

    /// Parameter names and the values in use.
    #[getter]
    fn parameters(&self) -> HashMap<&'static str, f64> {
        self.resolved.info.parameter_names.iter().copied().zip(self.resolved.parameters.iter().copied()).collect()
    }

    /// The model's terms at one state (arm positions and speeds, motor
    /// positions and speeds, arm accelerations).
    fn eval<'py>(
        &self,
        py: Python<'py>,
        q_a: PyReadonlyArray1<'py, f64>,
        q_m: PyReadonlyArray1<'py, f64>,
        v_a: PyReadonlyArray1<'py, f64>,
        v_m: PyReadonlyArray1<'py, f64>,
        a_a: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let vec = |a: &PyReadonlyArray1<'py, f64>| a.as_array().to_vec();
        let arrays = self.run(Evaluate { x: [vec(&q_a), vec(&q_m), vec(&v_a), vec(&v_m)], a_a: vec(&a_a) })?;
        to_dict(py, arrays)
    }

    /// The feedforward of the reference `z` (one row per sample, `t_k = k h`)
    /// from rest at its first row: causal (BDF `order`, default 1), stable
    /// inversion over the whole path with `noncausal`, or the controller's
    /// preview solver with `preview` (look-ahead `preview_time`, s; default
    /// from the unstable zeros; also `unbalanced_deflection`, its own check:
    /// `PreviewSample::unbalanced_deflection`); these two default to BDF 4 (3
    /// below h = 0.24 ms), or 2 where that would make a decaying internal
    /// mode grow or miss an unstable zero. A
    /// reference that jumps or kinks is refused unless `allow_rough`. With
    /// `reference_origin` the rows are offsets from that output.
    #[pyo3(signature = (z, h, order = None, guess = None, noncausal = false, pre_actuation = None, post_actuation = None, preview = false, preview_time = None, allow_rough = false, reference_origin = None))]
    #[allow(clippy::too_many_arguments)]
    fn ffw<'py>(
        &self,
        py: Python<'py>,
        z: PyReadonlyArray2<'py, f64>,
        h: f64,
        order: Option<usize>,
        guess: Option<Vec<f64>>,
        noncausal: bool,
        pre_actuation: Option<f64>,
        post_actuation: Option<f64>,
        preview: bool,
        preview_time: Option<f64>,
        allow_rough: bool,
        reference_origin: Option<Vec<f64>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        if noncausal && preview {
            return Err(error("ffw: noncausal and preview are two ways of one thing: ask for one".into()));
        }
        let noncausal = noncausal.then_some(NoncausalOptions { pre_actuation, post_actuation, ..NoncausalOptions::default() });
        let arrays =
            self.run(Feedforward { z: copied(&z), h, order, guess, noncausal, preview: preview.then_some(preview_time), allow_rough, reference_origin })?;
        to_dict(py, arrays)
    }

    /// The robot (the plant) from rest at the output `z0`, each row of `u`
    /// held over one sample of `h`: the states and outputs at the samples.
    #[pyo3(signature = (u, h, z0, guess = None))]
    fn simulate<'py>(&self, py: Python<'py>, u: PyReadonlyArray2<'py, f64>, h: f64, z0: Vec<f64>, guess: Option<Vec<f64>>) -> PyResult<Bound<'py, PyDict>> {
        let arrays = self.run(Simulate { u: copied(&u), h, z0, guess })?;
        to_dict(py, arrays)
    }

    /// The linearised model at rest with the actuated DOFs at `configuration`,
    /// as the JSON text of `flexdae analyze --json`.
    fn analyze_json(&self, configuration: Vec<f64>) -> PyResult<String> {
        let request = flexdae::analyze::Request { spec: &self.spec, configuration: &configuration, out: None, json: true };
        flexdae::analyze::analyze(&self.resolved, &request).map_err(error)
    }

    /// Estimates and standard deviations of the parameters `names` from motor
    /// torques `u` and positions `q_m` (one row per sample of `h`, at rest at
    /// the first), with the iterations and the condition number.
    #[pyo3(signature = (u, q_m, h, names, order = 4))]
    fn identify<'py>(
        &self,
        py: Python<'py>,
        u: PyReadonlyArray2<'py, f64>,
        q_m: PyReadonlyArray2<'py, f64>,
        h: f64,
        names: Vec<String>,
        order: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (values, std, iterations, condition) = self.run(Identify { u: copied(&u), q_m: copied(&q_m), h, names: names.clone(), order })?;
        let result = PyDict::new(py);
        result.set_item("parameters", names.iter().cloned().zip(values).collect::<HashMap<_, _>>())?;
        result.set_item("std", names.into_iter().zip(std).collect::<HashMap<_, _>>())?;
        result.set_item("iterations", iterations)?;
        result.set_item("condition", condition)?;
        Ok(result)
    }
}

/// A robot spec (YAML text) from a URDF file and an elasticity overlay file
/// (`flexdae import-urdf`), and the import's notes.
#[pyfunction]
fn import_urdf(urdf: PathBuf, elasticity: PathBuf) -> PyResult<(String, Vec<String>)> {
    let imported = flexdae_urdf::import(&urdf, &elasticity).map_err(|e| error(e.to_string()))?;
    Ok((imported.text, imported.notes))
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Robot>()?;
    m.add_function(wrap_pyfunction!(import_urdf, m)?)?;
    m.add("FlexdaeError", m.py().get_type::<FlexdaeError>())?;
    Ok(())
}
