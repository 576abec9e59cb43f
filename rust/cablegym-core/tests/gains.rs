//! The sliding mode gains as env options (`sliding_slope` Λ, `switching_gain` K): on the rigid
//! plant at the nominal mass, where the model is exact, the error on the surface decays as
//! exp(−Λt), the command far from the surface is K, and the integral law keeps its own Λ.

use cablegym_core::batch::{Autoreset, Batch, INFO_TRACKING_ERROR};
use cablegym_core::env::{BaseKind, EnvConfig, Range, Task};
use cablegym_core::experiment::Experiment;
use cablegym_core::Vec3;

/// The seed's 20 cm step in x at the nominal mass under `base`, Λ = `slope`, K = `gain`.
fn step_x(base: BaseKind, slope: f64, gain: Vec3) -> EnvConfig {
    EnvConfig {
        task: Task::Seed(Experiment::StepX),
        mass: Range::point(2.5),
        base,
        sliding_slope: Vec3::repeat(slope),
        switching_gain: gain,
        observe_base_command: true,
        episode_time: 2.0,
        ..Default::default()
    }
}

/// The x error after every agent step (10 ms), and the law's command after the first.
fn run(cfg: EnvConfig) -> (Vec<f64>, Vec<f32>) {
    let d = EnvConfig {
        observe_base_command: false,
        ..cfg.clone()
    }
    .obs_dim();
    let mut batch = Batch::new(cfg, 1, 0, 1).unwrap();
    let mut out = batch.buffers();
    let mut errors = Vec::new();
    let mut first_command = Vec::new();
    for k in 0..200 {
        batch
            .step_into(&[0.0; 3], Autoreset::Disabled, &mut out)
            .unwrap();
        errors.push(out.info[INFO_TRACKING_ERROR]);
        if k == 0 {
            first_command = out.obs[d..].to_vec();
        }
    }
    (errors, first_command)
}

#[test]
fn on_the_surface_the_error_decays_at_the_sliding_slope() {
    // K/Λ held at the default 0.4 m/s so that both approaches take about as long; from 0.8 s
    // both are on the surface (the layer's own rate K/Φ, 200–400/s, has died out).
    for slope in [5.0, 10.0] {
        let gain = Vec3::new(0.4 * slope, 5.0, 0.4 * slope);
        let (e, _) = run(step_x(BaseKind::Smc, slope, gain));
        let (early, late) = (e[79].abs(), e[119].abs());
        let rate = (early / late).ln() / 0.4;
        assert!(
            (rate - slope).abs() < 0.1 * slope,
            "Λ = {slope}: decay rate {rate} 1/s (e(0.8 s) = {early}, e(1.2 s) = {late})"
        );
    }
}

#[test]
fn far_from_the_surface_the_command_is_the_switching_gain() {
    // At rest 20 cm from the target, S = Λe ≫ Φ: the first command is K sat(S/Φ) = K in x
    // (read after one control tick: agent steps of 1 ms).
    for kx in [2.0, 6.0] {
        let cfg = EnvConfig {
            agent_dt: 1e-3,
            ..step_x(BaseKind::Smc, 5.0, Vec3::new(kx, 5.0, 2.0))
        };
        let (_, command) = run(cfg);
        assert!(
            (f64::from(command[0]) - kx).abs() < 1e-3 * kx,
            "K_x = {kx}: command {command:?}"
        );
    }
}

#[test]
fn the_integral_law_keeps_its_own_sliding_slope() {
    let default = run(step_x(BaseKind::SmcIntegral, 5.0, Vec3::new(2.0, 5.0, 2.0)));
    let steep = run(step_x(
        BaseKind::SmcIntegral,
        10.0,
        Vec3::new(2.0, 5.0, 2.0),
    ));
    assert_eq!(default, steep);
    // ... but takes the switching gain.
    let strong = run(step_x(BaseKind::SmcIntegral, 5.0, Vec3::new(4.0, 5.0, 2.0)));
    assert_ne!(default.0, strong.0);
}
