//! Open-loop simulation and the seed's experiments.

use crate::config::{is_real, points, vec3};
use crate::errors::{to_py, type_name, InvalidShapeError, UnknownChoiceError};
use cablegym_core::env::EnvConfig;
use cablegym_core::experiment::{self, Experiment, ExperimentConfig};
use cablegym_core::kinematics::Kinematics;
use cablegym_core::metrics::Metrics;
use cablegym_core::options::OptionField;
use cablegym_core::params::{RobotParams, KNTU_ANCHORS, KNTU_ATTACHMENTS};
use cablegym_core::plant::{simulate as simulate_core, Plant, PlantKind, State, STATE_BOUND};
use cablegym_core::tension;
use cablegym_core::{Error, Vec2, Vec3, Vec4};
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The §10 metrics as a dict keyed by their MODEL.md names.
pub fn metrics_dict<'py>(py: Python<'py>, m: &Metrics) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, v) in Metrics::NAMES.iter().zip(m.values()) {
        if *name == "slack_events" {
            d.set_item(name, m.slack_events)?;
        } else {
            d.set_item(name, v)?;
        }
    }
    Ok(d)
}

const PARAM_KEYS: [&str; 10] = [
    "mass",
    "inertia",
    "motor_inertia",
    "drum_radius",
    "viscous_friction",
    "gravity",
    "cable_stiffness",
    "cable_damping",
    "anchors",
    "attachments",
];

/// `params[key]` as four points (x, y), as the env's option of the same name takes them.
fn param_points(key: &str, v: &Bound<'_, PyAny>) -> PyResult<[Vec2; 4]> {
    let value = points(&format!("params[{key:?}]"), v)?;
    <[Vec2; 4] as OptionField>::from_value(key, value).map_err(to_py)
}

/// `params[key]` as a float: a real number, not a bool or a string (a TypeError naming the key).
fn param_number(key: &str, v: &Bound<'_, PyAny>) -> PyResult<f64> {
    let refused = || {
        PyTypeError::new_err(format!(
            "params[{key:?}] must be a number, got {}",
            type_name(v)
        ))
    };
    if !is_real(v) {
        return Err(refused());
    }
    v.extract::<f64>().map_err(|_| refused())
}

fn params_from_dict(d: Option<&Bound<'_, PyDict>>) -> PyResult<RobotParams> {
    let mut p = RobotParams::default();
    if let Some(d) = d {
        for (k, v) in d.iter() {
            let key: String = k.extract()?;
            let number = || param_number(&key, &v);
            match key.as_str() {
                "mass" => p.mass = number()?,
                "inertia" => p.inertia = number()?,
                "motor_inertia" => p.motor_inertia = number()?,
                "drum_radius" => p.drum_radius = number()?,
                "viscous_friction" => p.viscous_friction = number()?,
                "gravity" => {
                    p.gravity = v.extract::<bool>().map_err(|_| {
                        PyTypeError::new_err(format!(
                            "params[{key:?}] must be a bool, got {}",
                            type_name(&v)
                        ))
                    })?
                }
                "cable_stiffness" => p.cable_stiffness = number()?,
                "cable_damping" => p.cable_damping = number()?,
                "anchors" => p.anchors = param_points(&key, &v)?,
                "attachments" => p.attachments = param_points(&key, &v)?,
                _ => {
                    return Err(UnknownChoiceError::new_err(format!(
                        "unknown params key {key:?}: valid keys are {}",
                        PARAM_KEYS.join(", ")
                    )))
                }
            }
        }
    }
    p.validate().map_err(to_py)?;
    Ok(p)
}

fn vec3_arg(name: &str, v: Option<PyReadonlyArray1<'_, f64>>) -> PyResult<Vec3> {
    match v {
        None => Ok(Vec3::zeros()),
        Some(a) => {
            let s = a.as_array();
            if s.len() != 3 {
                return Err(InvalidShapeError::new_err(format!(
                    "{name} must have shape (3,), got ({},)",
                    s.len()
                )));
            }
            Ok(Vec3::new(s[0], s[1], s[2]))
        }
    }
}

fn rows<'py, const D: usize>(
    py: Python<'py>,
    v: &[nalgebra::SVector<f64, D>],
) -> Bound<'py, PyArray2<f64>> {
    let data: Vec<Vec<f64>> = v.iter().map(|x| x.as_slice().to_vec()).collect();
    if data.is_empty() {
        return PyArray2::zeros(py, [0, D], false);
    }
    PyArray2::from_vec2(py, &data).expect("rows of equal length")
}

/// Open-loop simulation of one robot: torques (T, 4) held for dt each.
#[pyfunction]
#[pyo3(signature = (torques, dt, x0=None, v0=None, plant="rigid", params=None, substeps=None))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    torques: PyReadonlyArray2<'_, f64>,
    dt: f64,
    x0: Option<PyReadonlyArray1<'_, f64>>,
    v0: Option<PyReadonlyArray1<'_, f64>>,
    plant: &str,
    params: Option<&Bound<'_, PyDict>>,
    substeps: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let shape = torques.shape();
    if shape[1] != 4 {
        return Err(InvalidShapeError::new_err(format!(
            "torques must have shape (T, 4), got {shape:?}"
        )));
    }
    let u: Vec<Vec4> = torques
        .as_array()
        .rows()
        .into_iter()
        .map(|r| Vec4::new(r[0], r[1], r[2], r[3]))
        .collect();
    let start = State::platform(vec3_arg("x0", x0)?, vec3_arg("v0", v0)?);
    let plant = Plant::new(
        params_from_dict(params)?,
        PlantKind::parse(plant).map_err(to_py)?,
    )
    .map_err(to_py)?;
    let out = py
        .detach(|| simulate_core(&plant, start, &u, dt, substeps))
        .map_err(to_py)?;
    let d = PyDict::new(py);
    d.set_item("pose", rows(py, &out.pose))?;
    d.set_item("velocity", rows(py, &out.velocity))?;
    d.set_item("tension", rows(py, &out.tension))?;
    d.set_item("diverged", out.diverged)?;
    Ok(d)
}

/// Runs one of the seed's experiments; returns {"metrics", "infeasible_ticks", "diverged"} and,
/// with `trace`, time series "time" (K,), "pose", "reference" (K, 3), "tension", "torque" (K, 4).
#[pyfunction]
#[pyo3(signature = (task, base="smc", mass=2.5, plant="rigid", episode_time=None, trace=false, integral_gain=None))]
#[allow(clippy::too_many_arguments)] // one per keyword of the Python function
fn run_experiment<'py>(
    py: Python<'py>,
    task: &str,
    base: &str,
    mass: f64,
    plant: &str,
    episode_time: Option<f64>,
    trace: bool,
    integral_gain: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut cfg = ExperimentConfig::new(Experiment::parse(task).map_err(to_py)?);
    cfg.controller = base.to_string();
    cfg.mass = mass;
    if let Some(ki) = integral_gain {
        cfg.integral_gain = vec3("integral_gain", &ki)?;
    }
    cfg.plant = PlantKind::parse(plant).map_err(to_py)?;
    if let Some(t) = episode_time {
        cfg.duration = t;
    }
    cfg.record_trace = trace;
    let r = py.detach(|| experiment::run(&cfg)).map_err(to_py)?;
    let d = PyDict::new(py);
    d.set_item("metrics", metrics_dict(py, &r.metrics)?)?;
    d.set_item("infeasible_ticks", r.infeasible_ticks)?;
    d.set_item("diverged", r.diverged)?;
    if let Some(tr) = r.trace {
        d.set_item("time", numpy::PyArray1::from_vec(py, tr.time))?;
        d.set_item("pose", rows(py, &tr.pose))?;
        d.set_item("reference", rows(py, &tr.reference))?;
        d.set_item("tension", rows(py, &tr.tension))?;
        d.set_item("torque", rows(py, &tr.torque))?;
    }
    Ok(d)
}

/// A pose, velocity or acceleration `name` of shape (3,), each number within the plant's
/// state bound (beyond it the simulation counts as diverged).
fn bounded_vec3(name: &str, v: PyReadonlyArray1<'_, f64>) -> PyResult<Vec3> {
    let x = vec3_arg(name, Some(v))?;
    if x.iter().all(|c| c.abs() <= STATE_BOUND) {
        Ok(x)
    } else {
        let range = format!("3 numbers in [-{STATE_BOUND:e}, {STATE_BOUND:e}]");
        Err(to_py(Error::invalid(
            name,
            format!("{:?}", x.as_slice()),
            &range,
        )))
    }
}

/// The cable lengths (4,) and the Jacobian `J` (4, 3) with `L̇ = J Ẋ` at `pose`.
#[pyfunction]
#[pyo3(signature = (pose, params=None))]
fn kinematics<'py>(
    py: Python<'py>,
    pose: PyReadonlyArray1<'_, f64>,
    params: Option<&Bound<'_, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let p = params_from_dict(params)?;
    let k = Kinematics::at(&p, &bounded_vec3("pose", pose)?);
    let d = PyDict::new(py);
    d.set_item("lengths", PyArray1::from_slice(py, k.lengths.as_slice()))?;
    // J's rows are the cables' own.
    d.set_item("jacobian", rows(py, &k.cables.map(|c| c.row)))?;
    Ok(d)
}

/// The motor torques (4,) that give the task-space acceleration `acceleration` at `pose` and
/// `velocity` on the rigid model of `params`, the slackest cable at `tension_min`, with the
/// tensions (4,) they imply and whether the bounds were met (the core's `tension::distribute`).
#[pyfunction]
#[pyo3(signature = (pose, velocity, acceleration, params=None, tension_min=None, tension_max=None))]
#[allow(clippy::too_many_arguments)]
fn distribute<'py>(
    py: Python<'py>,
    pose: PyReadonlyArray1<'_, f64>,
    velocity: PyReadonlyArray1<'_, f64>,
    acceleration: PyReadonlyArray1<'_, f64>,
    params: Option<&Bound<'_, PyDict>>,
    tension_min: Option<f64>,
    tension_max: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let p = EnvConfig::with_tension_bounds(params_from_dict(params)?, tension_min, tension_max)
        .map_err(to_py)?;
    let state = State::platform(
        bounded_vec3("pose", pose)?,
        bounded_vec3("velocity", velocity)?,
    );
    let acc = bounded_vec3("acceleration", acceleration)?;
    let model = Plant::new(p.clone(), PlantKind::Rigid).map_err(to_py)?;
    let (j, jdx) = model.jacobian_terms(&state);
    let out = tension::distribute(&p, &j, &jdx, &state.vel, &acc);
    let d = PyDict::new(py);
    d.set_item("torque", PyArray1::from_slice(py, out.u.as_slice()))?;
    d.set_item("tension", PyArray1::from_slice(py, out.tension.as_slice()))?;
    d.set_item("feasible", out.feasible)?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(kinematics, m)?)?;
    m.add_function(wrap_pyfunction!(distribute, m)?)?;
    m.add_function(wrap_pyfunction!(run_experiment, m)?)?;
    m.add("ANCHORS", KNTU_ANCHORS.to_vec())?;
    m.add("ATTACHMENTS", KNTU_ATTACHMENTS.to_vec())?;
    m.add("METRIC_NAMES", Metrics::NAMES.to_vec())?;
    m.add("EXPERIMENTS", Experiment::NAMES.to_vec())?;
    let p = RobotParams::default();
    m.add("TAU_MIN", p.tau_min)?;
    m.add("TAU_MAX", p.tau_max)?;
    Ok(())
}
