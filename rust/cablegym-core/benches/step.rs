//! Criterion benchmarks of the core: one closed-loop experiment tick.

use cablegym_core::experiment::{run, Experiment, ExperimentConfig};
use criterion::{criterion_group, criterion_main, Criterion};

fn circle_experiment(c: &mut Criterion) {
    let mut cfg = ExperimentConfig::new(Experiment::Circle);
    cfg.duration = 1.0;
    c.bench_function("circle 1 s (1000 SMC ticks, 2000 RK4 steps)", |b| {
        b.iter(|| run(&cfg).unwrap())
    });
}

criterion_group!(benches, circle_experiment);
criterion_main!(benches);
