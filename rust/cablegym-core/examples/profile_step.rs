//! A fixed workload for profilers (`perf record`, `valgrind --tool=callgrind`): 256 robots at the
//! default configuration stepped for 200 agent steps on one thread.
//!
//! `cargo run --release -p cablegym-core --example profile_step`

use cablegym_core::batch::{Autoreset, Batch, INFO_DIM};
use cablegym_core::env::EnvConfig;
use std::time::Instant;

fn main() {
    let (n, steps) = (256, 200);
    let cfg = EnvConfig::default();
    let mut batch = Batch::new(cfg.clone(), n, 0, 1).expect("default config is valid");
    let d = cfg.obs_dim();
    let actions = vec![0.0f32; n * 3];
    let (mut obs, mut fin) = (vec![0.0; n * d], vec![0.0; n * d]);
    let (mut r, mut te, mut tr) = (vec![0.0; n], vec![false; n], vec![false; n]);
    let mut info = vec![0.0; n * INFO_DIM];
    let start = Instant::now();
    for _ in 0..steps {
        batch
            .step(
                &actions,
                Autoreset::SameStep,
                &mut obs,
                &mut fin,
                &mut r,
                &mut te,
                &mut tr,
                &mut info,
            )
            .expect("buffers have the right lengths");
    }
    let secs = start.elapsed().as_secs_f64();
    println!(
        "{:.0} agent-steps/s on one thread ({:.2} µs per agent step)",
        (n * steps) as f64 / secs,
        1e6 * secs / (n * steps) as f64
    );
}
