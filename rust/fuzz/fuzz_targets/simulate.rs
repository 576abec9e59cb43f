//! Any parameters, start state, torques, interval and substeps: `simulate` errs or returns a
//! finite trajectory.
#![no_main]

use cablegym_fuzz::simulate::{check, SimulateInput};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|input: SimulateInput| {
    if let Some(case) = input.case() {
        check(&case);
    }
});
