//! Replays the committed seed corpora (`corpus/<target>/`) through the fuzz targets' checks, on
//! the stable toolchain: every seed decodes and passes.

use arbitrary::{Arbitrary, Unstructured};
use cablegym_fuzz::{batch_step, params, simulate};
use std::cell::RefCell;
use std::collections::BTreeSet;
use std::fs;
use std::path::PathBuf;

/// Each seed of `target` decoded as libFuzzer's `fuzz_target!` decodes it, then run by `run`.
fn replay<T: for<'a> Arbitrary<'a>>(target: &str, run: impl Fn(T)) {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("corpus")
        .join(target);
    let mut seeds: Vec<PathBuf> = fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|entry| entry.expect("a readable corpus entry").path())
        .collect();
    seeds.sort();
    assert!(!seeds.is_empty(), "no seeds in {}", dir.display());
    for path in seeds {
        let bytes = fs::read(&path).expect("a readable seed");
        let input = T::arbitrary_take_rest(Unstructured::new(&bytes))
            .unwrap_or_else(|e| panic!("{} does not decode: {e}", path.display()));
        run(input);
    }
}

#[test]
fn params_seeds_pass() {
    replay("params", |input: params::ParamsInput| {
        params::check(&input.params())
    });
}

#[test]
fn batch_step_seeds_pass() {
    replay("batch_step", |input: batch_step::BatchInput| {
        if let Some(case) = input.case() {
            batch_step::check(&case);
        }
    });
}

#[test]
fn batch_step_seeds_step_every_plant_base_and_action() {
    // The seeds that pass validation are where the fuzzer starts stepping from: without one in a
    // mode, the replay (and a short fuzz pass) exercises only the refusal of that mode.
    let built = RefCell::new(BTreeSet::new());
    replay("batch_step", |input: batch_step::BatchInput| {
        let Some(case) = input.case() else { return };
        let steps = case
            .ops
            .iter()
            .filter(|op| matches!(op, batch_step::Op::Step(..)));
        if steps.count() > 0 && batch_step::check(&case) {
            let mut built = built.borrow_mut();
            built.insert(format!("plant {:?}", case.cfg.plant));
            built.insert(format!("base {:?}", case.cfg.base));
            built.insert(format!("action {:?}", case.cfg.action));
        }
    });
    let expected: BTreeSet<String> = batch_step::PLANTS
        .iter()
        .map(|p| format!("plant {p:?}"))
        .chain(batch_step::BASES.iter().map(|b| format!("base {b:?}")))
        .chain(batch_step::ACTIONS.iter().map(|a| format!("action {a:?}")))
        .collect();
    let missing: Vec<_> = expected.difference(&built.borrow()).cloned().collect();
    assert!(
        missing.is_empty(),
        "no seed builds and steps a batch with {missing:?}"
    );
}

#[test]
fn simulate_seeds_pass() {
    replay("simulate", |input: simulate::SimulateInput| {
        if let Some(case) = input.case() {
            simulate::check(&case);
        }
    });
}
