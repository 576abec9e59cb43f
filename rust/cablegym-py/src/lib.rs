//! `cablegym._core`: Python bindings of `cablegym-core`. This crate only converts types,
//! validates shapes and maps errors; all physics lives in the core crate.

mod batch;
mod config;
mod errors;
mod sim;

use pyo3::prelude::*;

/// The native module `cablegym._core`.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    batch::register(m)?;
    sim::register(m)?;
    config::register(m)?;
    Ok(())
}
