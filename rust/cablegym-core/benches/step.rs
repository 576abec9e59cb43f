//! Criterion benchmarks of the core: one seed experiment (the single-robot closed loop) and one
//! agent step of the batched environment at the default configuration (circle, SMC at 1 kHz, RK4
//! at 2 kHz, residual action, rigid plant) for several batch sizes and thread counts.

use cablegym_core::batch::{Autoreset, Batch};
use cablegym_core::env::EnvConfig;
use cablegym_core::experiment::{run, Experiment, ExperimentConfig};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

fn circle_experiment(c: &mut Criterion) {
    let mut cfg = ExperimentConfig::new(Experiment::Circle);
    cfg.duration = 1.0;
    c.bench_function("experiment/circle_1s", |b| b.iter(|| run(&cfg).unwrap()));
}

fn batch_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("batch_step");
    for &threads in &[1usize, 2] {
        for &n in &[1usize, 16, 256, 4096] {
            let mut batch = Batch::new(EnvConfig::default(), n, 0, threads).unwrap();
            let mut out = batch.buffers();
            let actions = vec![0.0f32; n * 3];
            group.throughput(Throughput::Elements(n as u64));
            group.bench_with_input(
                BenchmarkId::new(format!("threads{threads}"), n),
                &n,
                |b, _| {
                    b.iter(|| {
                        batch
                            .step_into(&actions, Autoreset::SameStep, &mut out)
                            .unwrap()
                    })
                },
            );
        }
    }
    group.finish();
}

criterion_group!(benches, circle_experiment, batch_step);
criterion_main!(benches);
