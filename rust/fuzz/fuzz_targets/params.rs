//! Any `RobotParams`: `validate` never panics and names the field it refuses.
#![no_main]

use cablegym_fuzz::params::{check, ParamsInput};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|input: ParamsInput| check(&input.params()));
