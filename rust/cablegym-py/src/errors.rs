//! One Python exception class per core error variant, all subclasses of `ValueError`.

use cablegym_core::Error;
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

create_exception!(
    cablegym,
    InvalidParameterError,
    PyValueError,
    "A parameter is out of its valid range."
);
create_exception!(
    cablegym,
    InvalidShapeError,
    PyValueError,
    "An array or list has the wrong shape."
);
create_exception!(
    cablegym,
    UnknownChoiceError,
    PyValueError,
    "A name is not one of the valid choices."
);

/// The Python exception for a core error.
pub fn to_py(e: Error) -> PyErr {
    let msg = e.to_string();
    match e {
        Error::InvalidParameter { .. } => InvalidParameterError::new_err(msg),
        Error::InvalidShape { .. } => InvalidShapeError::new_err(msg),
        Error::UnknownChoice { .. } => UnknownChoiceError::new_err(msg),
    }
}

/// The name of `v`'s type, for messages that say what was given instead.
pub fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map_or_else(|_| String::from("an object"), |n| n.to_string())
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add(
        "InvalidParameterError",
        py.get_type::<InvalidParameterError>(),
    )?;
    m.add("InvalidShapeError", py.get_type::<InvalidShapeError>())?;
    m.add("UnknownChoiceError", py.get_type::<UnknownChoiceError>())?;
    Ok(())
}
