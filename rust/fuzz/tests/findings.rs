//! The defects the fuzzers found, each as the smallest readable case that shows it: a
//! configuration that `EnvConfig::validate` accepts but whose batch panics or writes a non-finite
//! value. Each test fails until its defect is fixed (by refusing the configuration or by staying
//! finite); `cargo fuzz fmt` prints the fuzzer's own reproducers the same way.

use cablegym_core::batch::Autoreset;
use cablegym_core::closed_loop::DisturbanceKind;
use cablegym_core::env::{EnvConfig, Range};
use cablegym_core::plant::PlantKind;
use cablegym_core::reference::Waypoints;
use cablegym_core::Vec3;
use cablegym_fuzz::batch_step::{check, BatchCase, Op};

/// One robot with `cfg`, stepped `steps` times with all actions at `action`, no autoreset (as
/// `CableRobotEnv` steps it).
fn run(cfg: EnvConfig, steps: usize, action: f32) {
    let dim = cfg.action_dim();
    check(&BatchCase {
        cfg,
        robots: 1,
        seed: 0,
        ops: vec![Op::Step(vec![action; dim], Autoreset::Disabled); steps],
    });
}

#[test]
fn a_huge_mass_keeps_observations_finite() {
    // The true tensions overflow from about 1.34e154 kg on (m² in the 3×3 solve): NaN at reset.
    let cfg = EnvConfig {
        mass: Range::point(1.35e154),
        ..EnvConfig::default()
    };
    run(cfg, 1, 0.0);
}

#[test]
fn a_huge_viscous_friction_keeps_observations_finite() {
    // D/r² overflows to ∞ and ∞·0 (a cable at rest) is NaN: NaN tensions at reset.
    let cfg = EnvConfig {
        viscous_friction: Range::point(1e306),
        ..EnvConfig::default()
    };
    run(cfg, 1, 0.0);
}

#[test]
fn a_huge_payload_change_keeps_observations_finite() {
    // The payload takes the mass past 1e154 kg at t = 0: NaN tensions after the first step.
    let cfg = EnvConfig {
        payload_change: Range::point(1e300),
        payload_time: Range::point(0.0),
        ..EnvConfig::default()
    };
    run(cfg, 2, 0.0);
}

#[test]
fn a_short_integral_time_keeps_the_integral_observation_finite() {
    // z += (e − z/T)·dt is explicit Euler: unstable for T < agent_dt/2, growing by
    // |1 − dt/T| per step. T = 1e-3 s (dt = 10 ms) overflows after ~320 steps; 1e-300 in three.
    let cfg = EnvConfig {
        integral_time: 1e-300,
        ..EnvConfig::default()
    };
    run(cfg, 4, 0.0);
    let cfg = EnvConfig {
        integral_time: 1e-3,
        ..EnvConfig::default()
    };
    run(cfg, 400, 0.0);
}

#[test]
fn a_huge_smooth_weight_keeps_the_reward_finite() {
    // The f64 reward −w·|a − a_prev|² = −3e39 becomes −∞ as f32.
    let cfg = EnvConfig {
        smooth_weight: 1e39,
        ..EnvConfig::default()
    };
    run(cfg, 1, 1.0);
}

#[test]
fn a_measurement_delay_of_many_ticks_does_not_panic() {
    // delay_ticks = round(delay / control_dt) sizes the history buffer: 5e298 states overflow
    // its capacity (a panic in Batch::new); 1 ns ticks would allocate 5.6 GB per robot.
    let cfg = EnvConfig {
        agent_dt: 1e-300,
        control_dt: 1e-300,
        physics_dt: 1e-300,
        measurement_delay: Range::point(0.05),
        ..EnvConfig::default()
    };
    run(cfg, 1, 0.0);
}

#[test]
fn stepping_on_after_a_diverged_step_does_not_panic() {
    // The infinite measured pose makes the torques NaN; the step rolls the state back but the
    // rate limiter keeps the NaN torques, and the next tick's clamp(NaN − step, NaN + step)
    // panics ("min > max, or either was NaN").
    let cfg = EnvConfig {
        pose_noise: Vec3::repeat(1e308),
        ..EnvConfig::default()
    };
    run(cfg, 2, 0.0);
}

#[test]
fn extreme_waypoints_are_refused() {
    // Finite waypoints whose interpolation overflowed (a NaN reference at reset): the bounds
    // of `Waypoints::new` now refuse them, naming the row.
    let refused = Waypoints::new(
        vec![-f64::MAX, 0.5],
        vec![Vec3::repeat(-f64::MAX), Vec3::repeat(0.05)],
    );
    let e = refused.expect_err("waypoints far outside any workspace are refused");
    assert!(e.to_string().contains("reference[0]"), "{e}");
}

#[test]
fn a_sinusoidal_disturbance_of_huge_frequency_keeps_observations_finite() {
    // sin(2π·f·t) with 2π·f·t = ∞ is NaN: a NaN wrench and NaN tensions.
    let cfg = EnvConfig {
        disturbance: DisturbanceKind::Sinusoid,
        disturbance_wrench: Vec3::new(2.0, 2.0, 0.2),
        disturbance_time: Range::point(0.0),
        disturbance_frequency: f64::MAX,
        ..EnvConfig::default()
    };
    run(cfg, 2, 0.0);
}

#[test]
fn a_huge_disturbance_wrench_keeps_info_finite() {
    // An accepted (finite) wrench of −1.8e308 N·m: infinite tensions in the info row.
    let cfg = EnvConfig {
        disturbance: DisturbanceKind::Step,
        disturbance_wrench: Vec3::new(0.0, 0.0, -f64::MAX),
        disturbance_time: Range::point(0.0),
        ..EnvConfig::default()
    };
    run(cfg, 1, 0.0);
}

#[test]
fn an_elastic_plant_of_subnormal_stiffness_keeps_info_finite() {
    // EA = 5e-324 N: the pretensioned rest length underflows to 0 and EA/ℓ·δ is infinite.
    let cfg = EnvConfig {
        plant: PlantKind::Elastic,
        cable_stiffness: Range::point(f64::from_bits(1)),
        ..EnvConfig::default()
    };
    run(cfg, 1, 0.0);
}

#[test]
fn a_subnormal_tension_min_is_refused_or_keeps_the_reward_finite() {
    // P = Σ relu(τ_min − τ)/τ_min: with τ_min = 2.2e-308 N a rigid plant's negative tension made
    // it infinite, and a tension weight of −0.0 turned the reward into NaN.
    let cfg = EnvConfig {
        plant: PlantKind::Rigid,
        tension_min: 2.2250738585072014e-308,
        tension_weight: -0.0,
        control_dt: 0.0005,
        physics_dt: 0.0005,
        agent_dt: 0.0305,
        ..EnvConfig::default()
    };
    run(cfg, 8, 0.04);
}
