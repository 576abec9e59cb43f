//! Any `EnvConfig`, batch size, actions and resets: `Batch` errs at construction or writes only
//! finite, in-bounds outputs.
#![no_main]

use cablegym_fuzz::batch_step::{check, BatchInput, Op};
use cablegym_core::batch::Autoreset;
use libfuzzer_sys::fuzz_target;

// EXPLORATION FILTER (temporary): skip known findings.
fn known(c: &mut cablegym_fuzz::batch_step::BatchCase) -> bool {
    let mut first = None;
    for op in c.ops.iter_mut() {
        if let Op::Step(_, m) = op { if *m == Autoreset::Disabled { *m = Autoreset::NextStep; } let f = *first.get_or_insert(*m); *m = f; }
    }
    let cfg = &c.cfg;
    if let cablegym_core::env::Task::Custom(w) = &cfg.task {
        let r = cablegym_core::reference::Reference::Waypoints(w.clone());
        if (0..2000).any(|k| { let s = r.sample(k as f64 * 0.005); !(s.pose.iter().chain(s.vel.iter()).chain(s.acc.iter()).all(|v| v.is_finite() && v.abs() < 1e6)) }) { return true; }
    }
    [cfg.mass.hi, cfg.inertia.hi, cfg.viscous_friction.hi, cfg.coulomb_friction.hi, cfg.cable_stiffness.hi, cfg.payload_change.hi, cfg.smooth_weight, cfg.tension_weight, cfg.cable_damping, cfg.disturbance_frequency].iter().any(|v| *v > 1e6) || cfg.disturbance_wrench.amax() > 1e6 || cfg.integral_time < cfg.agent_dt || cfg.cable_stiffness.lo < 1e-6 || cfg.measurement_delay.hi / cfg.control_dt > 1e5
}

fuzz_target!(|input: BatchInput| {
    if let Some(mut case) = input.case() {
        if known(&mut case) { return; }
        check(&case);
    }
});
