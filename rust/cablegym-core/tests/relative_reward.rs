//! `reward_relative_to_base`: each robot's reward less that of its shadow, the base controller
//! alone on the same episode.

use cablegym_core::batch::{Autoreset, Batch, StepBuffers, INFO_BASE_REWARD, INFO_DIM};
use cablegym_core::closed_loop::DisturbanceKind;
use cablegym_core::env::{BaseKind, EnvConfig, Range, Task};
use cablegym_core::error::Error;
use cablegym_core::plant::PlantKind;
use cablegym_core::Vec3;

/// Every per-episode draw and stream in play (the elastic plant, random references and masses,
/// pose and tension noise, a measurement delay, a step wrench and a payload change), with
/// episodes short enough to end several times in a test.
fn noisy_config(relative: bool) -> EnvConfig {
    EnvConfig {
        plant: PlantKind::Elastic,
        physics_dt: 1e-4,
        task: Task::Random,
        mass: Range { lo: 1.5, hi: 3.5 },
        init_pose_noise: Vec3::new(0.02, 0.02, 0.02),
        episode_time: 0.25,
        history_length: 2,
        pose_noise: Vec3::new(2e-4, 2e-4, 5e-4),
        tension_noise: 0.5,
        measurement_delay: Range { lo: 0.0, hi: 0.003 },
        disturbance: DisturbanceKind::Step,
        disturbance_wrench: Vec3::new(2.0, -2.0, 0.05),
        disturbance_time: Range { lo: 0.05, hi: 0.2 },
        payload_change: Range { lo: -0.3, hi: 0.3 },
        payload_time: Range { lo: 0.05, hi: 0.2 },
        observer_bandwidth: 60.0,
        observer_delay: 0.002,
        reward_relative_to_base: relative,
        ..Default::default()
    }
}

/// Varied actions per robot and step, or zeros.
fn actions(n: usize, a: usize, k: usize, zero: bool) -> Vec<f32> {
    (0..n * a)
        .map(|j| {
            if zero {
                0.0
            } else {
                (((j * 13 + k * 7) % 100) as f32 / 50.0 - 1.0) * 0.6
            }
        })
        .collect()
}

fn rollout(
    cfg: &EnvConfig,
    n: usize,
    threads: usize,
    steps: usize,
    mode: Autoreset,
    zero: bool,
) -> Vec<StepBuffers> {
    let mut batch = Batch::new(cfg.clone(), n, 11, threads).unwrap();
    let (mut obs, mut info) = (vec![0.0; n * cfg.obs_dim()], vec![0.0; n * INFO_DIM]);
    batch.reset(None, None, &mut obs, &mut info).unwrap();
    (0..steps)
        .map(|k| {
            let mut out = batch.buffers();
            let act = actions(n, cfg.action_dim(), k, zero);
            batch.step_into(&act, mode, &mut out).unwrap();
            out
        })
        .collect()
}

fn episode_ends(out: &[StepBuffers]) -> usize {
    out.iter()
        .flat_map(|o| o.terminated.iter().chain(&o.truncated))
        .filter(|&&d| d)
        .count()
}

#[test]
fn a_zero_action_scores_exactly_zero_across_episode_resets() {
    for mode in [Autoreset::SameStep, Autoreset::NextStep] {
        let out = rollout(&noisy_config(true), 6, 1, 80, mode, true);
        assert!(episode_ends(&out) >= 12, "the rollout should cross resets");
        for (k, o) in out.iter().enumerate() {
            assert!(
                o.reward.iter().all(|&r| r == 0.0),
                "{mode:?} step {k}: {:?}",
                o.reward
            );
        }
    }
}

#[test]
fn the_reward_is_the_robots_own_less_the_base_alones_on_the_same_episode() {
    let n = 6;
    let relative = rollout(&noisy_config(true), n, 1, 80, Autoreset::SameStep, false);
    let own = rollout(&noisy_config(false), n, 1, 80, Autoreset::SameStep, false);
    let base_alone = rollout(&noisy_config(false), n, 1, 80, Autoreset::SameStep, true);
    assert!(episode_ends(&own) >= 12, "the rollout should cross resets");
    let mut differs = 0;
    for (k, ((r, o), b)) in relative.iter().zip(&own).zip(&base_alone).enumerate() {
        // The shadow changes nothing the robot sees: observations, flags and info are the same.
        assert_eq!(r.obs, o.obs, "step {k}");
        assert_eq!(r.terminated, o.terminated, "step {k}");
        for i in 0..n {
            let base = r.info[i * INFO_DIM + INFO_BASE_REWARD];
            assert_eq!(base, f64::from(b.reward[i]), "step {k} robot {i}");
            assert_eq!(
                r.info[i * INFO_DIM..i * INFO_DIM + INFO_BASE_REWARD],
                o.info[i * INFO_DIM..i * INFO_DIM + INFO_BASE_REWARD],
            );
            let want = (f64::from(o.reward[i]) - base) as f32;
            assert_eq!(r.reward[i], want, "step {k} robot {i}");
            differs += usize::from(r.reward[i] != 0.0);
        }
    }
    assert!(differs > 100, "the actions should change the reward");
}

#[test]
fn relative_rewards_do_not_depend_on_thread_count_or_batch_size() {
    let cfg = noisy_config(true);
    let one = rollout(&cfg, 40, 1, 30, Autoreset::SameStep, false);
    let two = rollout(&cfg, 40, 2, 30, Autoreset::SameStep, false);
    let small = rollout(&cfg, 4, 1, 30, Autoreset::SameStep, false);
    for ((a, b), s) in one.iter().zip(&two).zip(&small) {
        assert_eq!(a, b);
        assert_eq!(&a.reward[..4], &s.reward[..]);
        assert_eq!(&a.info[..4 * INFO_DIM], &s.info[..]);
    }
}

#[test]
fn a_restored_snapshot_keeps_the_shadows() {
    let cfg = noisy_config(true);
    let mut original = Batch::new(cfg.clone(), 3, 5, 1).unwrap();
    let mut out = original.buffers();
    for k in 0..17 {
        let act = actions(3, cfg.action_dim(), k, false);
        original
            .step_into(&act, Autoreset::SameStep, &mut out)
            .unwrap();
    }
    let snapshot = original.snapshot();
    let mut restored = Batch::new(cfg.clone(), 3, 99, 1).unwrap();
    restored.restore(&snapshot).unwrap();
    for k in 17..60 {
        let act = actions(3, cfg.action_dim(), k, false);
        let (mut a, mut b) = (original.buffers(), restored.buffers());
        original
            .step_into(&act, Autoreset::SameStep, &mut a)
            .unwrap();
        restored
            .step_into(&act, Autoreset::SameStep, &mut b)
            .unwrap();
        assert_eq!(a, b, "step {k}");
    }
    // A batch without shadows takes no snapshot with them (nor the other way round).
    let mut plain = Batch::new(noisy_config(false), 3, 5, 1).unwrap();
    assert!(plain.restore(&snapshot).is_err());
    assert!(restored.restore(&plain.snapshot()).is_err());
}

#[test]
fn relative_reward_needs_a_base_controller() {
    let cfg = EnvConfig {
        base: BaseKind::None,
        action: cablegym_core::env::ActionMode::Torque,
        reward_relative_to_base: true,
        ..Default::default()
    };
    match Batch::new(cfg, 1, 0, 1) {
        Err(Error::InvalidParameter { field, .. }) => assert_eq!(field, "reward_relative_to_base"),
        other => panic!(
            "expected a reward_relative_to_base error, got {:?}",
            other.err()
        ),
    }
}

/// The noisy config with a residual strong enough to slacken cables, and episodes that end
/// there: the robots' episodes end early, at other times than their shadows'.
fn slack_ending_config() -> EnvConfig {
    EnvConfig {
        terminate_on_slack: true,
        residual_scale: Vec3::new(20.0, 20.0, 40.0),
        ..noisy_config(true)
    }
}

#[test]
fn after_an_early_end_the_next_episodes_shadow_starts_with_the_robot() {
    let cfg = slack_ending_config();
    let (n, a) = (6, cfg.action_dim());
    let mut batch = Batch::new(cfg.clone(), n, 11, 1).unwrap();
    let mut out = batch.buffers();
    // Robot i acts until its first early end, then holds a zero action.
    let mut resynced = [false; 6];
    let mut zero_steps = 0;
    for k in 0..80 {
        let mut act = actions(n, a, k, false);
        for i in (0..n).filter(|&i| resynced[i]) {
            act[i * a..(i + 1) * a].fill(0.0);
        }
        batch
            .step_into(&act, Autoreset::SameStep, &mut out)
            .unwrap();
        for (i, zeroed) in resynced.iter_mut().enumerate() {
            if *zeroed {
                assert_eq!(out.reward[i], 0.0, "step {k} robot {i}");
                zero_steps += 1;
            }
            *zeroed |= out.terminated[i];
        }
    }
    assert!(
        zero_steps > 100,
        "too few steps after an early end: {zero_steps}"
    );
}
