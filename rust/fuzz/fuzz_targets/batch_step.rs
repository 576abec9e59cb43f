//! Any `EnvConfig`, batch size, actions and resets: `Batch` errs at construction or writes only
//! finite, in-bounds outputs.
#![no_main]

use cablegym_fuzz::batch_step::{check, BatchInput};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|input: BatchInput| {
    if let Some(case) = input.case() {
        check(&case);
    }
});
