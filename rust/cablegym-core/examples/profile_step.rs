//! A fixed workload for profilers (`perf record`, `valgrind --tool=callgrind`): 256 robots at the
//! default configuration stepped for 200 agent steps on one thread.
//!
//! `cargo run --release -p cablegym-core --example profile_step`

use cablegym_core::batch::Batch;
use cablegym_core::env::EnvConfig;

fn main() {
    let (n, steps) = (256, 200);
    let mut batch = Batch::new(EnvConfig::default(), n, 0, 1).expect("default config is valid");
    let secs = batch
        .time_steps(&vec![0.0f32; n * 3], steps)
        .expect("actions have the right length");
    println!(
        "{:.0} agent-steps/s on one thread ({:.2} µs per agent step)",
        n as f64 / secs,
        1e6 * secs / n as f64
    );
}
