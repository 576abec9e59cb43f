//! Conversion of the environment's keyword arguments (a dict) to `EnvConfig`, and back, driven
//! by the core's option table (`cablegym_core::env::OPTIONS`).

use crate::errors::{to_py, type_name, InvalidShapeError, UnknownChoiceError};
use cablegym_core::env::{BaseKind, EnvConfig, Task, OPTIONS};
use cablegym_core::options::{self, Kind, OptionField, OptionSpec, Value, DEPRECATED_ALIASES};
use cablegym_core::reference::Waypoints;
use cablegym_core::Vec3;
use numpy::{PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyDeprecationWarning, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyInt, PyList, PyString, PyTuple};
use std::ffi::CString;

/// `v` converted to `T`, or a TypeError that names the option `key`.
fn get<'a, 'py, T: FromPyObject<'a, 'py>>(key: &str, v: &'a Bound<'py, PyAny>) -> PyResult<T> {
    v.extract::<T>().map_err(|e| {
        let e: PyErr = e.into();
        PyTypeError::new_err(format!("option {key}: {e}"))
    })
}

/// A triple from one number or three (the integral gain of `run_experiment`).
pub fn vec3(key: &str, v: &Bound<'_, PyAny>) -> PyResult<Vec3> {
    <Vec3 as OptionField>::from_value(key, numbers(key, 3, v)?).map_err(to_py)
}

/// `v` as a float. An int beyond a float's range is ±inf, which the core then judges against
/// the option's range (`float()` would raise OverflowError, which names no range).
fn float(key: &str, v: &Bound<'_, PyAny>) -> PyResult<f64> {
    match v.extract::<f64>() {
        Ok(x) => Ok(x),
        Err(_) if v.is_instance_of::<PyInt>() => Ok(if v.gt(0)? {
            f64::INFINITY
        } else {
            f64::NEG_INFINITY
        }),
        Err(e) => Err(PyTypeError::new_err(format!("option {key}: {e}"))),
    }
}

/// Whether `v` is a real number as the Python side judges one (`numbers.Real`, not a bool): a
/// NumPy bool or complex, which `float` also takes, is not.
pub fn is_real(v: &Bound<'_, PyAny>) -> bool {
    if v.is_instance_of::<PyBool>() {
        return false;
    }
    let real = v.py().import("numbers").and_then(|m| m.getattr("Real"));
    real.and_then(|real| v.is_instance(&real)).unwrap_or(false)
}

/// One number, or a sequence of numbers (their count is checked by the core): a TypeError
/// naming `key` for a bool, a string or a sequence holding anything but real numbers, as the
/// Python side's options give.
fn numbers(key: &str, count: usize, v: &Bound<'_, PyAny>) -> PyResult<Value> {
    if is_real(v) {
        return Ok(Value::Number(float(key, v)?));
    }
    let not_numbers = |got: &Bound<'_, PyAny>| {
        PyTypeError::new_err(format!(
            "{key} must be a number or {count} numbers, got {}",
            type_name(got)
        ))
    };
    if v.is_instance_of::<PyBool>() || v.is_instance_of::<PyString>() {
        return Err(not_numbers(v));
    }
    let items: Vec<Bound<'_, PyAny>> = v.extract().map_err(|_| not_numbers(v))?;
    items
        .iter()
        .map(|x| {
            if is_real(x) {
                float(key, x)
            } else {
                Err(not_numbers(x))
            }
        })
        .collect::<PyResult<Vec<f64>>>()
        .map(Value::Numbers)
}

/// The option `spec`'s value from the Python object `v`.
fn value(spec: &OptionSpec, v: &Bound<'_, PyAny>) -> PyResult<Value> {
    let key = spec.name;
    Ok(match spec.kind {
        Kind::Choice(_) => Value::Str(get(key, v)?),
        Kind::Number => Value::Number(float(key, v)?),
        // A float is passed on as one, for the core to refuse unless it is whole.
        Kind::Integer if v.is_instance_of::<PyBool>() => {
            return Err(PyTypeError::new_err(format!(
                "option {key}: expected an integer, got a bool"
            )))
        }
        Kind::Integer => match v.extract::<u64>() {
            Ok(n) => Value::Integer(n),
            Err(_) => Value::Number(float(key, v)?),
        },
        Kind::Bool => Value::Bool(get(key, v)?),
        Kind::Triple => numbers(key, 3, v)?,
        Kind::Pair | Kind::Range => numbers(key, 2, v)?,
        Kind::Rows => unreachable!("reference is read by config_from_dict"),
        Kind::Points => points(key, v)?,
    })
}

/// What [`points`] takes.
const POINTS: &str = "4 points (x, y), one per cable: a (4, 2) array or 4 pairs of numbers";

/// Four points `(x, y)` (a sequence of four pairs of numbers, or a (4, 2) array) as their 8
/// numbers: a TypeError naming `key` for what is not a sequence of pairs of numbers (a bool is
/// not a number), InvalidShapeError for another count.
pub fn points(key: &str, v: &Bound<'_, PyAny>) -> PyResult<Value> {
    let rows = items(key, v)?;
    let mut xs = Vec::with_capacity(8);
    for row in &rows {
        let pair = items(key, row)?;
        if pair.len() != 2 {
            return Err(point_count(key, &rows));
        }
        for x in &pair {
            if !is_real(x) {
                return Err(not_points(key, x));
            }
            xs.push(float(key, x)?);
        }
    }
    if rows.len() != 4 {
        return Err(point_count(key, &rows));
    }
    Ok(Value::Numbers(xs))
}

/// The items of a sequence (not a number, string or bool), or [`not_points`].
fn items<'py>(key: &str, v: &Bound<'py, PyAny>) -> PyResult<Vec<Bound<'py, PyAny>>> {
    if is_real(v) || v.is_instance_of::<PyString>() || v.is_instance_of::<PyBool>() {
        return Err(not_points(key, v));
    }
    v.extract().map_err(|_| not_points(key, v))
}

/// A TypeError: `key` is not points, `got` where a sequence or a number should be.
fn not_points(key: &str, got: &Bound<'_, PyAny>) -> PyErr {
    PyTypeError::new_err(format!("{key} must be {POINTS}, got {}", type_name(got)))
}

/// An InvalidShapeError for points given as `rows` of the wrong count.
fn point_count(key: &str, rows: &[Bound<'_, PyAny>]) -> PyErr {
    let lengths: Vec<String> = rows
        .iter()
        .map(|r| {
            r.len()
                .map_or_else(|_| String::from("?"), |n| n.to_string())
        })
        .collect();
    InvalidShapeError::new_err(format!(
        "{key} must be {POINTS}, got {} rows of lengths ({})",
        rows.len(),
        lengths.join(", ")
    ))
}

/// The Python object of option `spec`'s value: as `to_object`, with four points as a tuple of
/// four `(x, y)` tuples.
fn option_object<'py>(py: Python<'py>, spec: &OptionSpec, v: Value) -> PyResult<Bound<'py, PyAny>> {
    match (spec.kind, v) {
        (Kind::Points, Value::Numbers(xs)) => {
            let pairs: Vec<(f64, f64)> = xs.chunks(2).map(|p| (p[0], p[1])).collect();
            Ok(PyTuple::new(py, pairs)?.into_any())
        }
        (_, v) => to_object(py, v),
    }
}

/// The Python object of a value: a str, float, int, bool or tuple of floats.
fn to_object<'py>(py: Python<'py>, v: Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Str(s) => s.into_pyobject(py)?.into_any(),
        Value::Number(x) => x.into_pyobject(py)?.into_any(),
        Value::Integer(n) => n.into_pyobject(py)?.into_any(),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Numbers(xs) => PyTuple::new(py, xs)?.into_any(),
    })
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

fn unknown_option(key: &str) -> PyErr {
    let names: Vec<&str> = OPTIONS.iter().map(|s| s.name).collect();
    UnknownChoiceError::new_err(format!(
        "unknown option {key:?}: valid options are {}",
        names.join(", ")
    ))
}

/// A `DeprecationWarning` that `old` is now `new`.
fn warn_alias(py: Python<'_>, old: &str, new: &str) -> PyResult<()> {
    let message = CString::new(format!(
        "option {old} is deprecated: pass {new} (a number, or (lo, hi) drawn per episode)"
    ))?;
    PyErr::warn(
        py,
        py.get_type::<PyDeprecationWarning>().as_any(),
        &message,
        1,
    )
}

/// An `EnvConfig` from the defaults with the entries of `d` applied. A `base` of None (or none)
/// follows the action; an old name of `DEPRECATED_ALIASES` sets its new one (a value of None:
/// nothing) and warns; an old name beside its new one is a TypeError, as in Python's envs.
pub fn config_from_dict(d: &Bound<'_, PyDict>) -> PyResult<EnvConfig> {
    let mut c = EnvConfig::default();
    let mut task_name = "circle".to_string();
    let mut reference = None;
    let mut base_given = false;
    let mut aliased = Vec::new();
    for (k, v) in d.iter() {
        let key: String = k.extract()?;
        if let Some((old, new)) = DEPRECATED_ALIASES.iter().find(|(old, _)| *old == key) {
            warn_alias(d.py(), old, new)?;
            if !v.is_none() {
                aliased.push((*old, *new, v));
            }
            continue;
        }
        let spec = options::spec(&key).ok_or_else(|| unknown_option(&key))?;
        if spec.none_default && v.is_none() {
            continue;
        }
        match spec.name {
            "task" => task_name = get(spec.name, &v)?,
            "reference" => reference = Some(waypoints(get(spec.name, &v)?)?),
            name => {
                base_given |= name == "base";
                c.set(name, value(spec, &v)?).map_err(to_py)?;
            }
        }
    }
    for (old, name, v) in aliased {
        // Which of the two values was meant cannot be known.
        if d.contains(name)? {
            return Err(PyTypeError::new_err(format!(
                "got both option {name} and its deprecated name {old}: pass only {name}"
            )));
        }
        let spec = options::spec(name).expect("an alias names an option");
        c.set(name, value(spec, &v)?).map_err(to_py)?;
    }
    if !base_given {
        c.base = BaseKind::for_action(c.action);
    }
    c.task = Task::parse(&task_name, reference).map_err(to_py)?;
    c.validate().map_err(to_py)?;
    Ok(c)
}

/// `c` as a dict with the keys of `config_from_dict` (no `reference`).
pub fn config_dict<'py>(py: Python<'py>, c: &EnvConfig) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for spec in OPTIONS {
        if let Some(v) = c.get(spec.name) {
            d.set_item(spec.name, option_object(py, spec, v)?)?;
        }
    }
    Ok(d)
}

/// The default configuration as a dict with the keys of `config_from_dict` (no `reference`).
#[pyfunction]
fn default_config(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    config_dict(py, &EnvConfig::default())
}

/// Checks a configuration dict as `BatchCore` does, without building robots: raises the error
/// of its first invalid entry.
#[pyfunction]
fn validate_config(config: &Bound<'_, PyDict>) -> PyResult<()> {
    config_from_dict(config).map(drop)
}

/// One option's declaration as a dict: name, kind, choices, default (as the Python signature
/// has it: a per-episode range that is one value as a number, None for `none_default`), unit,
/// bounds `(lo, hi, lo_open, hi_open)`, valid (the bounds in words), per_episode, none_default,
/// doc.
fn spec_dict<'py>(py: Python<'py>, spec: &OptionSpec) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("name", spec.name)?;
    d.set_item("kind", spec.kind.name())?;
    match spec.kind {
        Kind::Choice(names) => d.set_item("choices", PyList::new(py, names.iter())?)?,
        _ => d.set_item("choices", py.None())?,
    }
    let default = match EnvConfig::default().get(spec.name) {
        _ if spec.none_default => py.None().into_bound(py),
        Some(Value::Numbers(xs)) if spec.kind == Kind::Range && xs[0] == xs[1] => {
            xs[0].into_pyobject(py)?.into_any()
        }
        Some(v) => option_object(py, spec, v)?,
        None => py.None().into_bound(py),
    };
    d.set_item("default", default)?;
    d.set_item("unit", spec.unit)?;
    match spec.bounds {
        Some(b) => {
            d.set_item("bounds", (b.lo, b.hi, b.lo_open, b.hi_open))?;
            let valid = match spec.kind {
                Kind::Integer => b.describe_integer(),
                _ => b.describe(),
            };
            d.set_item("valid", valid)?;
        }
        None => {
            d.set_item("bounds", py.None())?;
            d.set_item("valid", py.None())?;
        }
    }
    d.set_item("per_episode", spec.per_episode)?;
    d.set_item("none_default", spec.none_default)?;
    d.set_item("doc", spec.doc)?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_function(wrap_pyfunction!(default_config, m)?)?;
    m.add_function(wrap_pyfunction!(validate_config, m)?)?;
    let specs = OPTIONS
        .iter()
        .map(|s| spec_dict(py, s))
        .collect::<PyResult<Vec<_>>>()?;
    m.add("OPTION_SPECS", PyList::new(py, specs)?)?;
    let aliases = PyDict::new(py);
    for (old, new) in DEPRECATED_ALIASES {
        aliases.set_item(old, new)?;
    }
    m.add("OPTION_ALIASES", aliases)?;
    Ok(())
}
