//! The properties the fuzz targets check, over inputs decoded with `arbitrary`. They live in a
//! library so that `cargo test` replays the committed corpora (and the regression cases of
//! `tests/`) through exactly the code the fuzzers run.
#![warn(missing_docs)]

pub mod batch_step;
pub mod params;
pub mod real;
pub mod simulate;
