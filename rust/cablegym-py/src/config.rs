//! Conversion of the environment's keyword arguments (a dict) to `EnvConfig`, and back.

use crate::errors::{to_py, InvalidShapeError, UnknownChoiceError};
use cablegym_core::closed_loop::DisturbanceKind;
use cablegym_core::env::{ActionMode, BaseKind, EnvConfig, Range, Task};
use cablegym_core::plant::PlantKind;
use cablegym_core::reference::Waypoints;
use cablegym_core::Vec3;
use numpy::{PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The keys `config_from_dict` accepts.
pub const KEYS: [&str; 51] = [
    "task",
    "reference",
    "plant",
    "base",
    "integral_gain",
    "action",
    "agent_dt",
    "control_dt",
    "physics_dt",
    "episode_time",
    "residual_scale",
    "residual_rate",
    "action_filter_time",
    "residual_torque_scale",
    "torque_scale",
    "mass_range",
    "inertia_range",
    "friction_range",
    "init_pose_noise",
    "pose_noise",
    "tension_noise",
    "integral_time",
    "sigma_pos",
    "sigma_phi",
    "tension_weight",
    "smooth_weight",
    "chatter_weight",
    "action_weight",
    "slack_weight",
    "tension_min",
    "pretension",
    "tension_feedback_gain",
    "tension_feedback_time",
    "terminate_on_slack",
    "observe_base_command",
    "workspace",
    "metrics_window_start",
    "cable_stiffness",
    "cable_damping",
    "coulomb_friction",
    "anchor_error",
    "measurement_delay",
    "torque_limit",
    "torque_rate_limit",
    "disturbance",
    "disturbance_wrench",
    "disturbance_time",
    "disturbance_duration",
    "disturbance_frequency",
    "payload_change",
    "payload_time",
];

/// `v` converted to `T`, or a TypeError that names the option `key`.
fn get<'a, 'py, T: FromPyObject<'a, 'py>>(key: &str, v: &'a Bound<'py, PyAny>) -> PyResult<T> {
    v.extract::<T>().map_err(|e| {
        let e: PyErr = e.into();
        PyTypeError::new_err(format!("option {key}: {e}"))
    })
}

pub fn vec3(key: &str, v: &Bound<'_, PyAny>) -> PyResult<Vec3> {
    if let Ok(x) = v.extract::<f64>() {
        return Ok(Vec3::repeat(x));
    }
    let xs: Vec<f64> = v
        .extract()
        .map_err(|_| InvalidShapeError::new_err(format!("{key} must be a number or 3 numbers")))?;
    if xs.len() != 3 {
        return Err(InvalidShapeError::new_err(format!(
            "{key} must have 3 values, got {}",
            xs.len()
        )));
    }
    Ok(Vec3::new(xs[0], xs[1], xs[2]))
}

fn pair(key: &str, v: &Bound<'_, PyAny>) -> PyResult<(f64, f64)> {
    if let Ok(x) = v.extract::<f64>() {
        return Ok((x, x));
    }
    let xs: Vec<f64> = v
        .extract()
        .map_err(|_| InvalidShapeError::new_err(format!("{key} must be (low, high): 2 numbers")))?;
    match xs.as_slice() {
        [a, b] => Ok((*a, *b)),
        _ => Err(InvalidShapeError::new_err(format!(
            "{key} must have 2 values, got {}",
            xs.len()
        ))),
    }
}

fn range(key: &str, v: &Bound<'_, PyAny>) -> PyResult<Range> {
    pair(key, v).map(|(lo, hi)| Range { lo, hi })
}

/// Waypoints from an (K, 4) array of rows `[t, x, y, φ]`.
pub fn waypoints(rows: PyReadonlyArray2<'_, f64>) -> PyResult<Waypoints> {
    let shape = rows.shape();
    if shape[1] != 4 || shape[0] == 0 {
        return Err(InvalidShapeError::new_err(format!(
            "reference must have shape (K, 4) with rows [t, x, y, phi], got {shape:?}"
        )));
    }
    let a = rows.as_array();
    let times = a.column(0).to_vec();
    let poses = a
        .rows()
        .into_iter()
        .map(|r| Vec3::new(r[1], r[2], r[3]))
        .collect();
    Waypoints::new(times, poses).map_err(to_py)
}

/// An `EnvConfig` from the defaults with the entries of `d` applied.
pub fn config_from_dict(d: &Bound<'_, PyDict>) -> PyResult<EnvConfig> {
    let mut c = EnvConfig::default();
    let mut task_name = "circle".to_string();
    let mut reference = None;
    for (k, v) in d.iter() {
        let key: String = k.extract()?;
        match key.as_str() {
            "task" => task_name = get(&key, &v)?,
            "reference" => {
                if !v.is_none() {
                    reference = Some(waypoints(get(&key, &v)?)?);
                }
            }
            "plant" => c.plant = PlantKind::parse(&get::<String>(&key, &v)?).map_err(to_py)?,
            "base" => c.base = BaseKind::parse(&get::<String>(&key, &v)?).map_err(to_py)?,
            "action" => c.action = ActionMode::parse(&get::<String>(&key, &v)?).map_err(to_py)?,
            "agent_dt" => c.agent_dt = get(&key, &v)?,
            "control_dt" => c.control_dt = get(&key, &v)?,
            "physics_dt" => c.physics_dt = get(&key, &v)?,
            "episode_time" => c.episode_time = get(&key, &v)?,
            "residual_scale" => c.residual_scale = vec3(&key, &v)?,
            "integral_gain" => c.integral_gain = vec3(&key, &v)?,
            "residual_rate" => c.residual_rate = get(&key, &v)?,
            "action_filter_time" => c.action_filter_time = get(&key, &v)?,
            "residual_torque_scale" => c.residual_torque_scale = get(&key, &v)?,
            "torque_scale" => c.torque_scale = get(&key, &v)?,
            "mass_range" => c.mass = range(&key, &v)?,
            "inertia_range" => c.inertia = range(&key, &v)?,
            "friction_range" => c.viscous_friction = range(&key, &v)?,
            "init_pose_noise" => c.init_pose_noise = vec3(&key, &v)?,
            "pose_noise" => c.pose_noise = vec3(&key, &v)?,
            "tension_noise" => c.tension_noise = get(&key, &v)?,
            "integral_time" => c.integral_time = get(&key, &v)?,
            "sigma_pos" => c.sigma_pos = pair(&key, &v)?,
            "sigma_phi" => c.sigma_phi = pair(&key, &v)?,
            "tension_weight" => c.tension_weight = get(&key, &v)?,
            "smooth_weight" => c.smooth_weight = get(&key, &v)?,
            "chatter_weight" => c.chatter_weight = get(&key, &v)?,
            "action_weight" => c.action_weight = get(&key, &v)?,
            "slack_weight" => c.slack_weight = get(&key, &v)?,
            "tension_min" => c.tension_min = get(&key, &v)?,
            "pretension" => c.pretension = get(&key, &v)?,
            "tension_feedback_gain" => c.tension_feedback_gain = get(&key, &v)?,
            "tension_feedback_time" => c.tension_feedback_time = get(&key, &v)?,
            "terminate_on_slack" => c.terminate_on_slack = get(&key, &v)?,
            "observe_base_command" => c.observe_base_command = get(&key, &v)?,
            "workspace" => c.workspace = vec3(&key, &v)?,
            "metrics_window_start" => c.metrics_window_start = get(&key, &v)?,
            "cable_stiffness" => c.cable_stiffness = range(&key, &v)?,
            "coulomb_friction" => c.coulomb_friction = range(&key, &v)?,
            "anchor_error" => c.anchor_error = get(&key, &v)?,
            "measurement_delay" => c.measurement_delay = range(&key, &v)?,
            "torque_limit" => c.torque_limit = get(&key, &v)?,
            "torque_rate_limit" => c.torque_rate_limit = get(&key, &v)?,
            "disturbance" => {
                c.disturbance = DisturbanceKind::parse(&get::<String>(&key, &v)?).map_err(to_py)?
            }
            "disturbance_wrench" => c.disturbance_wrench = vec3(&key, &v)?,
            "disturbance_time" => c.disturbance_time = range(&key, &v)?,
            "disturbance_duration" => c.disturbance_duration = get(&key, &v)?,
            "disturbance_frequency" => c.disturbance_frequency = get(&key, &v)?,
            "payload_change" => c.payload_change = range(&key, &v)?,
            "payload_time" => c.payload_time = range(&key, &v)?,
            "cable_damping" => c.cable_damping = get(&key, &v)?,
            _ => {
                return Err(UnknownChoiceError::new_err(format!(
                    "unknown option {key:?}: valid options are {}",
                    KEYS.join(", ")
                )))
            }
        }
    }
    c.task = Task::parse(&task_name, reference).map_err(to_py)?;
    c.validate().map_err(to_py)?;
    Ok(c)
}

/// The default configuration as a dict with the keys of `config_from_dict` (no `reference`).
#[pyfunction]
fn default_config(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let c = EnvConfig::default();
    let d = PyDict::new(py);
    let v3 = |v: Vec3| (v.x, v.y, v.z);
    d.set_item("task", "circle")?;
    d.set_item("plant", PlantKind::NAMES[c.plant as usize])?;
    d.set_item("base", c.base.law_name().unwrap_or("none"))?;
    d.set_item("action", ActionMode::NAMES[c.action as usize])?;
    d.set_item("agent_dt", c.agent_dt)?;
    d.set_item("control_dt", c.control_dt)?;
    d.set_item("physics_dt", c.physics_dt)?;
    d.set_item("episode_time", c.episode_time)?;
    d.set_item("residual_scale", v3(c.residual_scale))?;
    d.set_item("integral_gain", v3(c.integral_gain))?;
    d.set_item("residual_rate", c.residual_rate)?;
    d.set_item("action_filter_time", c.action_filter_time)?;
    d.set_item("residual_torque_scale", c.residual_torque_scale)?;
    d.set_item("torque_scale", c.torque_scale)?;
    d.set_item("mass_range", (c.mass.lo, c.mass.hi))?;
    d.set_item("inertia_range", (c.inertia.lo, c.inertia.hi))?;
    d.set_item(
        "friction_range",
        (c.viscous_friction.lo, c.viscous_friction.hi),
    )?;
    d.set_item("init_pose_noise", v3(c.init_pose_noise))?;
    d.set_item("pose_noise", v3(c.pose_noise))?;
    d.set_item("tension_noise", c.tension_noise)?;
    d.set_item("integral_time", c.integral_time)?;
    d.set_item("sigma_pos", c.sigma_pos)?;
    d.set_item("sigma_phi", c.sigma_phi)?;
    d.set_item("tension_weight", c.tension_weight)?;
    d.set_item("smooth_weight", c.smooth_weight)?;
    d.set_item("chatter_weight", c.chatter_weight)?;
    d.set_item("action_weight", c.action_weight)?;
    d.set_item("slack_weight", c.slack_weight)?;
    d.set_item("tension_min", c.tension_min)?;
    d.set_item("pretension", c.pretension)?;
    d.set_item("tension_feedback_gain", c.tension_feedback_gain)?;
    d.set_item("tension_feedback_time", c.tension_feedback_time)?;
    d.set_item("terminate_on_slack", c.terminate_on_slack)?;
    d.set_item("observe_base_command", c.observe_base_command)?;
    d.set_item("workspace", v3(c.workspace))?;
    d.set_item("metrics_window_start", c.metrics_window_start)?;
    let r = |r: Range| (r.lo, r.hi);
    d.set_item("cable_stiffness", r(c.cable_stiffness))?;
    d.set_item("cable_damping", c.cable_damping)?;
    d.set_item("coulomb_friction", r(c.coulomb_friction))?;
    d.set_item("anchor_error", c.anchor_error)?;
    d.set_item("measurement_delay", r(c.measurement_delay))?;
    d.set_item("torque_limit", c.torque_limit)?;
    d.set_item("torque_rate_limit", c.torque_rate_limit)?;
    d.set_item(
        "disturbance",
        DisturbanceKind::NAMES[c.disturbance as usize],
    )?;
    d.set_item("disturbance_wrench", v3(c.disturbance_wrench))?;
    d.set_item("disturbance_time", r(c.disturbance_time))?;
    d.set_item("disturbance_duration", c.disturbance_duration)?;
    d.set_item("disturbance_frequency", c.disturbance_frequency)?;
    d.set_item("payload_change", r(c.payload_change))?;
    d.set_item("payload_time", r(c.payload_time))?;
    Ok(d)
}

/// Checks a configuration dict as `BatchCore` does, without building robots: raises the error
/// of its first invalid entry.
#[pyfunction]
fn validate_config(config: &Bound<'_, PyDict>) -> PyResult<()> {
    config_from_dict(config).map(drop)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(default_config, m)?)?;
    m.add_function(wrap_pyfunction!(validate_config, m)?)?;
    Ok(())
}
