//! The batched environment: determinism across thread counts and batch sizes, autoreset, and
//! agreement with the seed's experiments.

use cablegym_core::batch::{Autoreset, Batch, StepBuffers, INFO_DIM, INFO_REASON, INFO_TIME};
use cablegym_core::env::{ActionMode, BaseKind, EnvConfig, Range, Task};
use cablegym_core::experiment::{run, Experiment, ExperimentConfig};

fn rollout(
    cfg: &EnvConfig,
    n: usize,
    threads: usize,
    steps: usize,
    mode: Autoreset,
) -> Vec<StepBuffers> {
    let mut batch = Batch::new(cfg.clone(), n, 7, threads).unwrap();
    let a = cfg.action_dim();
    let mut out = Vec::new();
    for k in 0..steps {
        // Deterministic, varied actions per robot and step.
        let actions: Vec<f32> = (0..n * a)
            .map(|j| (((j * 31 + k * 17) % 200) as f32 / 100.0 - 1.0) * 0.3)
            .collect();
        let mut o = batch.buffers();
        batch.step_into(&actions, mode, &mut o).unwrap();
        out.push(o);
    }
    out
}

fn training_config() -> EnvConfig {
    EnvConfig {
        task: Task::Random,
        mass: Range { lo: 1.5, hi: 3.5 },
        init_pose_noise: cablegym_core::Vec3::new(0.02, 0.02, 0.02),
        episode_time: 0.3,
        ..Default::default()
    }
}

/// The training config with an observation history and a measurement delay and noise, so that
/// the history's entries differ from robot to robot and from step to step.
fn history_config() -> EnvConfig {
    EnvConfig {
        history_length: 5,
        pose_noise: cablegym_core::Vec3::new(1e-4, 1e-4, 1e-4),
        measurement_delay: Range { lo: 0.0, hi: 0.003 },
        ..training_config()
    }
}

#[test]
fn results_do_not_depend_on_thread_count() {
    for cfg in [training_config(), history_config()] {
        let one = rollout(&cfg, 64, 1, 50, Autoreset::SameStep);
        let two = rollout(&cfg, 64, 2, 50, Autoreset::SameStep);
        for (a, b) in one.iter().zip(&two) {
            assert_eq!(a.obs, b.obs);
            assert_eq!(a.final_obs, b.final_obs);
            assert_eq!(a.reward, b.reward);
            assert_eq!(a.info, b.info);
        }
    }
}

#[test]
fn results_do_not_depend_on_batch_size() {
    for cfg in [training_config(), history_config()] {
        let d = cfg.obs_dim();
        // `rollout`'s actions depend only on the robot's index and the step, so the first 8
        // robots of both batches get the same ones.
        let big = rollout(&cfg, 64, 2, 40, Autoreset::NextStep);
        let small = rollout(&cfg, 8, 1, 40, Autoreset::NextStep);
        for (b, s) in big.iter().zip(&small) {
            assert_eq!(&b.obs[..8 * d], &s.obs[..]);
            assert_eq!(&b.reward[..8], &s.reward[..]);
            assert_eq!(&b.terminated[..8], &s.terminated[..]);
        }
    }
}

/// An observation and the step whose action led to it (`None`: a reset's).
type Seen = (Option<usize>, Vec<f32>);

/// Each robot's observations of one rollout, episode by episode (the reset's first), with
/// `mode`'s autoreset: same-step episodes end in their `final_obs`, next-step ones at the step
/// before the one that returns the reset observation.
fn episodes_of(
    cfg: &EnvConfig,
    n: usize,
    steps: usize,
    mode: Autoreset,
    actions: impl Fn(usize) -> Vec<f32>,
) -> Vec<Vec<Vec<Seen>>> {
    let d = cfg.obs_dim();
    let mut batch = Batch::new(cfg.clone(), n, 11, 1).unwrap();
    let mut out = batch.buffers();
    batch
        .reset(None, None, &mut out.obs, &mut out.info)
        .unwrap();
    let mut episodes: Vec<Vec<Vec<Seen>>> = (0..n)
        .map(|i| vec![vec![(None, out.obs[i * d..(i + 1) * d].to_vec())]])
        .collect();
    let mut ended = vec![false; n];
    for k in 0..steps {
        batch.step_into(&actions(k), mode, &mut out).unwrap();
        for (i, robot) in episodes.iter_mut().enumerate() {
            let row = out.obs[i * d..(i + 1) * d].to_vec();
            let done = out.terminated[i] || out.truncated[i];
            match mode {
                Autoreset::SameStep if done => {
                    let last = out.final_obs[i * d..(i + 1) * d].to_vec();
                    robot.last_mut().unwrap().push((Some(k), last));
                    robot.push(vec![(None, row)]);
                }
                Autoreset::NextStep if ended[i] => robot.push(vec![(None, row)]),
                _ => robot.last_mut().unwrap().push((Some(k), row)),
            }
            ended[i] = done;
        }
    }
    episodes
}

#[test]
fn history_holds_the_previous_observations_errors_and_commands() {
    use cablegym_core::env::OBS_BASE_DIM;
    let (k, n, time_constant) = (3, 2, 0.05);
    // A filtered action (the command differs from the action), episodes of 8 steps.
    let cfg = EnvConfig {
        history_length: k,
        action_filter_time: time_constant,
        episode_time: 0.08,
        ..training_config()
    };
    let plain = EnvConfig {
        history_length: 0,
        ..cfg.clone()
    };
    let (a, d, base) = (cfg.action_dim(), cfg.obs_dim(), plain.obs_dim());
    assert_eq!(d, base + k * (3 + a));
    // Actions beyond ±1 (clipped) that differ per robot and step.
    let actions = |step: usize| -> Vec<f32> {
        (0..n * a)
            .map(|j| ((j * 7 + step * 5) % 9) as f32 / 3.0 - 1.5)
            .collect()
    };
    let gain = 1.0 - (-cfg.agent_dt / time_constant).exp();
    for mode in [Autoreset::SameStep, Autoreset::NextStep] {
        let with = episodes_of(&cfg, n, 30, mode, actions);
        let without = episodes_of(&plain, n, 30, mode, actions);
        for (i, (robot, plain_robot)) in with.iter().zip(&without).enumerate() {
            assert!(
                robot.len() >= 3,
                "{mode:?}: the rollout should cross resets"
            );
            // The history changes nothing else.
            for (episode, plain_episode) in robot.iter().zip(plain_robot) {
                for ((_, obs), (_, plain_obs)) in episode.iter().zip(plain_episode) {
                    assert_eq!(&obs[..base], &plain_obs[..]);
                }
            }
            for (e, episode) in robot.iter().enumerate() {
                let mut command = [0.0f64; 4];
                for (t, (step, obs)) in episode.iter().enumerate() {
                    let history = &obs[base..];
                    for j in 0..k {
                        let entry = &history[j * (3 + a)..(j + 1) * (3 + a)];
                        // Entry j (oldest first) is observation t − k + j's.
                        let at = format!("{mode:?} robot {i} episode {e} t {t} entry {j}");
                        match (t + j).checked_sub(k) {
                            Some(earlier) => {
                                let seen = &episode[earlier].1;
                                assert_eq!(&entry[..3], &seen[..3], "{at}");
                                assert_eq!(&entry[3..], &seen[OBS_BASE_DIM..OBS_BASE_DIM + a]);
                            }
                            None => assert!(entry.iter().all(|v| *v == 0.0), "{at}: {entry:?}"),
                        }
                    }
                    // The command block is the clipped action, filtered, that was applied.
                    if let Some(step) = step {
                        let act = &actions(*step)[i * a..(i + 1) * a];
                        for (c, v) in command.iter_mut().zip(act) {
                            *c += gain * (f64::from(v.clamp(-1.0, 1.0)) - *c);
                        }
                    }
                    let held = &obs[OBS_BASE_DIM..OBS_BASE_DIM + a];
                    for j in 0..a {
                        assert!((f64::from(held[j]) - command[j]).abs() < 1e-6, "{held:?}");
                    }
                }
            }
        }
    }
    let e = Batch::new(
        EnvConfig {
            history_length: 33,
            ..Default::default()
        },
        1,
        0,
        1,
    )
    .err()
    .unwrap();
    assert_eq!(
        e.to_string(),
        "invalid history_length = 33: expected an integer in [0, 32]"
    );
}

#[test]
fn truncation_arrives_after_episode_time_and_next_step_resets() {
    let cfg = EnvConfig {
        episode_time: 0.05,
        ..Default::default()
    };
    let steps = rollout(&cfg, 2, 1, 7, Autoreset::NextStep);
    let flags: Vec<bool> = steps.iter().map(|s| s.truncated[0]).collect();
    assert_eq!(flags, vec![false, false, false, false, true, false, false]);
    // The step after the truncation is the reset: reward 0 and time back to 0.
    assert_eq!(steps[5].reward[0], 0.0);
    assert!(steps[5].info[INFO_TIME].abs() < 1e-12);
}

#[test]
fn zero_residual_batch_reproduces_the_seed_experiment_metrics() {
    for e in Experiment::ALL {
        for mass in [1.5, 3.5] {
            let cfg = EnvConfig {
                task: Task::Seed(e),
                mass: Range::point(mass),
                episode_time: e.duration(),
                ..Default::default()
            };
            let mut batch = Batch::new(cfg.clone(), 1, 0, 1).unwrap();
            let mut out = batch.buffers();
            while !out.truncated[0] {
                batch
                    .step_into(&[0.0; 3], Autoreset::Disabled, &mut out)
                    .unwrap();
                assert!(!out.terminated[0]);
            }
            let mut ecfg = ExperimentConfig::new(e);
            ecfg.mass = mass;
            let want = run(&ecfg).unwrap().metrics;
            assert_eq!(
                batch.episode_metrics(0).unwrap(),
                want,
                "{e:?} at {mass} kg"
            );
        }
    }
}

#[test]
fn full_torque_ends_the_episode_with_a_reason_and_finite_observations() {
    let cfg = EnvConfig {
        base: BaseKind::None,
        action: ActionMode::Torque,
        ..Default::default()
    };
    let mut batch = Batch::new(cfg.clone(), 1, 0, 1).unwrap();
    let mut out = batch.buffers();
    for _ in 0..1000 {
        batch
            .step_into(&[1.0, -1.0, -1.0, 1.0], Autoreset::Disabled, &mut out)
            .unwrap();
        assert!(out.obs.iter().all(|v| v.is_finite()) && out.reward[0].is_finite());
        if out.terminated[0] {
            break;
        }
    }
    assert!(
        out.terminated[0],
        "a full-torque command should leave the workspace"
    );
    assert!(out.info[INFO_REASON] > 0.0);
}

#[test]
fn wrong_buffer_lengths_are_errors_not_panics() {
    let mut batch = Batch::new(EnvConfig::default(), 2, 0, 1).unwrap();
    let mut out = batch.buffers();
    let e = batch
        .step_into(&[0.0; 5], Autoreset::Disabled, &mut out)
        .unwrap_err();
    assert!(e.to_string().contains("actions"), "{e}");
    out.info.pop();
    let e = batch
        .step_into(&[0.0; 6], Autoreset::Disabled, &mut out)
        .unwrap_err();
    assert!(e.to_string().contains("info"), "{e}");
}

/// Every per-episode draw and stream in play: random references and masses, pose and tension
/// noise, a measurement delay, a disturbance and a payload change, with episodes short enough to
/// reset during the test.
fn imperfect_config() -> EnvConfig {
    use cablegym_core::closed_loop::DisturbanceKind;
    EnvConfig {
        history_length: 2,
        pose_noise: cablegym_core::Vec3::new(1e-4, 1e-4, 1e-4),
        tension_noise: 0.2,
        measurement_delay: Range { lo: 0.0, hi: 0.003 },
        disturbance: DisturbanceKind::Impulse,
        disturbance_wrench: cablegym_core::Vec3::new(1.0, -1.0, 0.05),
        disturbance_time: Range { lo: 0.05, hi: 0.2 },
        payload_change: Range { lo: -0.3, hi: 0.3 },
        payload_time: Range { lo: 0.05, hi: 0.25 },
        ..training_config()
    }
}

fn step_with(batch: &mut Batch, k: usize) -> StepBuffers {
    let n = batch.len();
    let actions: Vec<f32> = (0..n * 3)
        .map(|j| (((j * 13 + k * 7) % 100) as f32 / 50.0 - 1.0) * 0.5)
        .collect();
    let mut out = batch.buffers();
    batch
        .step_into(&actions, Autoreset::SameStep, &mut out)
        .unwrap();
    out
}

#[test]
fn a_restored_snapshot_continues_bit_identically() {
    let cfg = imperfect_config();
    let mut original = Batch::new(cfg.clone(), 6, 3, 1).unwrap();
    for k in 0..23 {
        step_with(&mut original, k);
    }
    let snapshot = original.snapshot();
    // Another seed and thread count: the snapshot must override everything that matters.
    let mut restored = Batch::new(cfg, 6, 999, 2).unwrap();
    restored.restore(&snapshot).unwrap();
    assert_eq!(restored.snapshot(), snapshot);
    let mut ended = 0;
    for k in 23..80 {
        let (a, b) = (step_with(&mut original, k), step_with(&mut restored, k));
        assert_eq!(a, b, "step {k}");
        ended += a
            .terminated
            .iter()
            .chain(&a.truncated)
            .filter(|&&d| d)
            .count();
    }
    assert!(
        ended >= 6,
        "the test should cross episode resets, saw {ended} ends"
    );
    for i in 0..6 {
        assert_eq!(original.episode_metrics(i), restored.episode_metrics(i));
    }
}

#[test]
fn restore_refuses_what_is_not_a_snapshot_of_this_batch_and_leaves_it_unchanged() {
    use cablegym_core::error::Error;
    let cfg = imperfect_config();
    let mut batch = Batch::new(cfg.clone(), 4, 3, 1).unwrap();
    step_with(&mut batch, 0);
    let before = batch.snapshot();
    let mut flipped = before.clone();
    let middle = flipped.len() / 2;
    flipped[middle] ^= 0x10;
    let other_config = Batch::new(training_config(), 4, 3, 1).unwrap().snapshot();
    let other_size = Batch::new(cfg, 5, 3, 1).unwrap().snapshot();
    let longer = [before.as_slice(), &[0]].concat();
    let cases: [(&str, &[u8]); 6] = [
        ("empty", &[]),
        // Found by tests/test_properties.py: postcard ignores what follows the CRC.
        ("trailing bytes", &longer),
        ("truncated", &before[..before.len() - 3]),
        ("corrupted", &flipped),
        ("other configuration", &other_config),
        ("other size", &other_size),
    ];
    for (what, state) in cases {
        let err = batch.restore(state).unwrap_err();
        let field = match &err {
            Error::InvalidParameter { field, .. } | Error::InvalidShape { field, .. } => field,
            other => panic!("{what}: unexpected error {other}"),
        };
        assert_eq!(field, "state", "{what}: {err}");
        assert_eq!(batch.snapshot(), before, "{what} changed the batch");
    }
}

#[test]
fn residual_rate_mode_is_the_residual_mode_driven_by_the_integrated_rates() {
    use cablegym_core::batch::{INFO_DIM, INFO_REWARD_TERMS};
    let base = EnvConfig {
        smooth_weight: 0.0,
        ..training_config()
    };
    // 25 /s × 10 ms = 0.25 per step and actions in halves: every residual is exact in f32, so
    // the residual mode can be handed the same residuals bit for bit.
    let rate_cfg = EnvConfig {
        action: ActionMode::ResidualRate,
        residual_rate: 25.0,
        ..base.clone()
    };
    let mut rates = Batch::new(rate_cfg.clone(), 2, 5, 1).unwrap();
    let mut direct = Batch::new(base, 2, 5, 1).unwrap();
    let step = 25.0 * rate_cfg.agent_dt;
    let mut residual = [0.0f64; 6];
    let (mut resetting, mut resets, mut saturated) = (false, 0, false);
    // Long enough to saturate the residual at +1 and to cross an episode end (30 steps).
    for k in 0..45 {
        let a: Vec<f32> = (0..6)
            .map(|j| {
                if j % 3 == 1 {
                    1.0
                } else {
                    ((k + j) % 5) as f32 / 2.0 - 1.0
                }
            })
            .collect();
        // The step after an episode's end is its reset: the action is ignored, the residual 0.
        if !resetting {
            for (r, a) in residual.iter_mut().zip(&a) {
                *r = (*r + step * f64::from(*a)).clamp(-1.0, 1.0);
            }
        }
        let r: Vec<f32> = residual.iter().map(|&v| v as f32).collect();
        let (mut out_rate, mut out_direct) = (rates.buffers(), direct.buffers());
        rates
            .step_into(&a, Autoreset::NextStep, &mut out_rate)
            .unwrap();
        direct
            .step_into(&r, Autoreset::NextStep, &mut out_direct)
            .unwrap();
        assert_eq!(out_rate.obs, out_direct.obs, "step {k}");
        assert_eq!(out_rate.reward, out_direct.reward, "step {k}");
        for i in 0..2 {
            let (row_rate, row_direct) = (
                &out_rate.info[i * INFO_DIM..(i + 1) * INFO_DIM],
                &out_direct.info[i * INFO_DIM..(i + 1) * INFO_DIM],
            );
            // Everything but the smoothness term, which is |a|² here and |Δr|² there.
            let smooth = INFO_REWARD_TERMS + 2;
            assert_eq!(row_rate[..smooth], row_direct[..smooth], "step {k}");
            assert_eq!(row_rate[smooth + 1..], row_direct[smooth + 1..], "step {k}");
            let rate_penalty: f64 = a[i * 3..i * 3 + 3].iter().map(|v| f64::from(v * v)).sum();
            if !resetting {
                assert_eq!(row_rate[smooth], rate_penalty, "step {k}");
            }
        }
        resetting = out_rate.truncated[0];
        if resetting {
            resets += 1;
            residual = [0.0; 6];
        }
        saturated |= residual[1] == 1.0;
    }
    assert!(
        saturated && resets == 1,
        "saturated {saturated}, {resets} resets"
    );
}

#[test]
fn action_filter_time_low_passes_the_action_into_the_command() {
    use cablegym_core::batch::INFO_REWARD_TERMS;
    use cablegym_core::error::Error;
    let time_constant = 0.05;
    let cfg = EnvConfig {
        action_filter_time: time_constant,
        ..training_config()
    };
    let mut batch = Batch::new(cfg.clone(), 2, 5, 1).unwrap();
    let d = cfg.obs_dim();
    let gain = 1.0 - (-cfg.agent_dt / time_constant).exp();
    let mut filtered = [0.0f64; 6];
    // Ten steps of a full action, then varying ones (within the 30-step episode).
    for k in 0..20 {
        let a: Vec<f32> = (0..6)
            .map(|j| {
                if k < 10 {
                    1.0
                } else {
                    ((k + j) % 5) as f32 / 2.0 - 1.0
                }
            })
            .collect();
        let before = filtered;
        for (r, a) in filtered.iter_mut().zip(&a) {
            *r += gain * (f64::from(*a) - *r);
        }
        if k == 9 {
            // The exact step response of ṙ = (a − r)/T after 10 steps of 10 ms.
            let expected = 1.0 - (-10.0 * cfg.agent_dt / time_constant).exp();
            assert!((filtered[0] - expected).abs() < 1e-12, "{}", filtered[0]);
        }
        let mut out = batch.buffers();
        batch.step_into(&a, Autoreset::NextStep, &mut out).unwrap();
        for i in 0..2 {
            // The observation's last block is the command in force, 1 per unit.
            let command = &out.obs[(i + 1) * d - 3..(i + 1) * d];
            let change: f64 = (0..3)
                .map(|j| (filtered[i * 3 + j] - before[i * 3 + j]).powi(2))
                .sum();
            for j in 0..3 {
                let want = filtered[i * 3 + j];
                assert!(
                    (f64::from(command[j]) - want).abs() < 1e-6,
                    "step {k}: {} vs {want}",
                    command[j]
                );
            }
            let smooth = out.info[i * INFO_DIM + INFO_REWARD_TERMS + 2];
            assert!(
                (smooth - change).abs() <= 1e-12 * change.max(1e-12),
                "step {k}: the smoothness term {smooth} is not the command's change {change}"
            );
        }
    }
    let refused = EnvConfig {
        action: ActionMode::ResidualRate,
        ..cfg
    };
    match Batch::new(refused, 1, 0, 1) {
        Err(Error::InvalidParameter { field, .. }) => assert_eq!(field, "action_filter_time"),
        other => panic!("residual_rate with a filter: {:?}", other.err()),
    }
}

#[test]
fn chatter_weight_charges_each_step_its_torque_variation() {
    use cablegym_core::batch::{INFO_REWARD_TERMS, INFO_TORQUE};
    // One control tick per agent step: a step's torque variation is then the change of the info
    // row's torques from the step before.
    let free = EnvConfig {
        agent_dt: 0.001,
        pose_noise: cablegym_core::Vec3::new(2e-4, 2e-4, 5e-4),
        ..training_config()
    };
    let weight = 3.0;
    let charged = EnvConfig {
        chatter_weight: weight,
        ..free.clone()
    };
    let n = 2;
    let mut free = Batch::new(free, n, 5, 1).unwrap();
    let mut charged = Batch::new(charged, n, 5, 1).unwrap();
    let mut previous: Option<StepBuffers> = None;
    let mut total = 0.0;
    for k in 0..200 {
        let actions: Vec<f32> = (0..n * 3)
            .map(|j| ((j * 7 + k * 3) % 11) as f32 / 25.0 - 0.2)
            .collect();
        let (mut a, mut b) = (free.buffers(), charged.buffers());
        free.step_into(&actions, Autoreset::Disabled, &mut a)
            .unwrap();
        charged
            .step_into(&actions, Autoreset::Disabled, &mut b)
            .unwrap();
        assert_eq!(a.obs, b.obs, "the weight changed the dynamics at step {k}");
        for i in 0..n {
            let row = |o: &StepBuffers, c: usize| o.info[i * INFO_DIM + c];
            let chatter = row(&b, INFO_REWARD_TERMS + 3);
            assert_eq!(chatter, row(&a, INFO_REWARD_TERMS + 3));
            if let Some(p) = &previous {
                let change: f64 = (0..4)
                    .map(|c| (row(&b, INFO_TORQUE + c) - row(p, INFO_TORQUE + c)).abs())
                    .sum();
                assert!(
                    (chatter - change).abs() <= 1e-12 * change.max(1e-9),
                    "step {k}: chattering term {chatter}, torque change {change}"
                );
            }
            let expected = f64::from(a.reward[i]) - weight * chatter;
            assert!(
                (f64::from(b.reward[i]) - expected).abs() <= 1e-5 * expected.abs().max(1.0),
                "step {k}: reward {} against {expected}",
                b.reward[i]
            );
            total += chatter;
        }
        previous = Some(b);
    }
    assert!(total > 0.0, "no torque variation to charge");
}

/// `n` robots seeded from 11 + `first`, robot i of the batch acting as robot `first + i` (so a
/// batch of one reproduces one robot of a bigger batch). Under torque scales that blow the state
/// up, the robots whose index is a multiple of 3 hold still instead.
fn lane_rollout(
    cfg: &EnvConfig,
    first: usize,
    n: usize,
    steps: usize,
    mode: Autoreset,
) -> Vec<StepBuffers> {
    let mut batch = Batch::new(cfg.clone(), n, 11 + first as u64, 2).unwrap();
    let a = cfg.action_dim();
    (0..steps)
        .map(|k| {
            let actions: Vec<f32> = (0..n * a)
                .map(|j| {
                    let (robot, c) = (first + j / a, j % a);
                    if cfg.torque_scale > 1e3 && robot % 3 == 0 {
                        0.0
                    } else {
                        (((robot * 7 + c * 31 + k * 17) % 200) as f32 / 100.0 - 1.0) * 0.4
                    }
                })
                .collect();
            let mut o = batch.buffers();
            batch.step_into(&actions, mode, &mut o).unwrap();
            o
        })
        .collect()
}

#[test]
fn robots_stepped_in_lane_groups_match_robots_stepped_alone() {
    use cablegym_core::plant::PlantKind;
    let bits64 = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let bits32 = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    // Every parameter the lanes gather differs between robots, with the imperfections on top.
    // Batches of 1, 5, 7, 13 and 18 robots leave groups of every size.
    let randomized = EnvConfig {
        inertia: Range { lo: 0.03, hi: 0.07 },
        viscous_friction: Range { lo: 0.0, hi: 0.01 },
        coulomb_friction: Range { lo: 0.0, hi: 0.02 },
        anchor_error: 0.003,
        ..imperfect_config()
    };
    let torque = EnvConfig {
        base: BaseKind::None,
        action: ActionMode::Torque,
        ..training_config()
    };
    // Torques so large that the platform spins past the rotation series' range within a tick
    // (the libm fallback, lane by lane), then overflows.
    let diverging = EnvConfig {
        torque_scale: 1e6,
        ..torque.clone()
    };
    let elastic = EnvConfig {
        plant: PlantKind::Elastic,
        ..training_config()
    };
    let cases: [(&str, EnvConfig, &[usize], usize); 5] = [
        ("training", training_config(), &[1, 5, 7, 18], 45),
        ("randomized", randomized, &[7, 13], 45),
        ("torque", torque, &[6], 45),
        ("diverging", diverging, &[7], 12),
        ("elastic", elastic, &[5], 8),
    ];
    for (name, cfg, sizes, steps) in cases {
        let d = cfg.obs_dim();
        for &n in sizes {
            for mode in [Autoreset::SameStep, Autoreset::NextStep] {
                let group = lane_rollout(&cfg, 0, n, steps, mode);
                let mut reasons = Vec::new();
                for i in 0..n {
                    let alone = lane_rollout(&cfg, i, 1, steps, mode);
                    for (k, (g, a)) in group.iter().zip(&alone).enumerate() {
                        let at = format!("{name}, n = {n}, robot {i}, step {k}, {mode:?}");
                        let rows = i * d..(i + 1) * d;
                        assert_eq!(bits32(&g.obs[rows.clone()]), bits32(&a.obs), "{at}");
                        assert_eq!(bits32(&g.final_obs[rows]), bits32(&a.final_obs), "{at}");
                        assert_eq!(g.reward[i].to_bits(), a.reward[0].to_bits(), "{at}");
                        assert_eq!(g.terminated[i], a.terminated[0], "{at}");
                        assert_eq!(g.truncated[i], a.truncated[0], "{at}");
                        let info = &g.info[i * INFO_DIM..(i + 1) * INFO_DIM];
                        assert_eq!(bits64(info), bits64(&a.info), "{at}");
                        reasons.push(info[INFO_REASON]);
                    }
                }
                if name == "diverging" {
                    // Some robots of a group diverge while the others go on.
                    assert!(
                        reasons.contains(&3.0) && reasons.contains(&0.0),
                        "{reasons:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn integral_gain_reaches_the_smc_integral_base_and_no_other() {
    let run = |base: BaseKind, gain: f64| {
        let cfg = EnvConfig {
            base,
            integral_gain: cablegym_core::Vec3::repeat(gain),
            mass: Range::point(1.5),
            episode_time: 2.0,
            ..Default::default()
        };
        let steps = rollout(&cfg, 1, 1, 150, Autoreset::NextStep);
        steps.last().unwrap().obs.clone()
    };
    assert_ne!(
        run(BaseKind::SmcIntegral, 6.25),
        run(BaseKind::SmcIntegral, 40.0)
    );
    assert_eq!(run(BaseKind::Smc, 6.25), run(BaseKind::Smc, 40.0));
    let bad = EnvConfig {
        integral_gain: cablegym_core::Vec3::new(40.0, -1.0, 40.0),
        ..Default::default()
    };
    match Batch::new(bad, 1, 0, 1) {
        Err(cablegym_core::Error::InvalidParameter { field, .. }) => {
            assert_eq!(field, "integral_gain")
        }
        other => panic!("expected an integral_gain error, got {:?}", other.err()),
    }
}

#[test]
fn observe_base_command_appends_the_laws_command_and_changes_nothing_else() {
    use cablegym_core::batch::INFO_TRACKING_ERROR;
    use cablegym_core::controller::SmcGains;
    // At rest on a step's target the SMC's command is K sat(Λe/Φ) (MODEL.md §8 with ė = 0 and
    // Ẍ_d = 0): the switching term holding the mass the nominal model gets wrong.
    let gains = SmcGains::boundary_layer();
    for mass in [1.5, 3.5] {
        let plain = EnvConfig {
            task: Task::Seed(Experiment::StepX),
            mass: Range::point(mass),
            episode_time: 6.0,
            ..Default::default()
        };
        let observed = EnvConfig {
            observe_base_command: true,
            ..plain.clone()
        };
        let d = plain.obs_dim();
        assert_eq!(observed.obs_dim(), d + 3);
        // A constant residual of 0.5 m/s² in y, which the observed command must leave out.
        let residual = vec![0.0f32, 0.1, 0.0];
        let (mut a, mut b) = (
            Batch::new(plain.clone(), 1, 3, 1).unwrap(),
            Batch::new(observed, 1, 3, 1).unwrap(),
        );
        let (mut out_a, mut out_b) = (a.buffers(), b.buffers());
        for _ in 0..500 {
            a.step_into(&residual, Autoreset::Disabled, &mut out_a)
                .unwrap();
            b.step_into(&residual, Autoreset::Disabled, &mut out_b)
                .unwrap();
            assert_eq!(&out_b.obs[..d], &out_a.obs[..]);
            assert_eq!(out_b.reward, out_a.reward);
            assert_eq!(out_b.info, out_a.info);
        }
        let e = &out_b.info[INFO_TRACKING_ERROR..INFO_TRACKING_ERROR + 3];
        let command = &out_b.obs[d..];
        for i in 0..3 {
            let s = gains.lambda[i] * e[i] / gains.boundary[i];
            let want = gains.k[i] * s.clamp(-1.0, 1.0);
            assert!(
                (f64::from(command[i]) - want).abs() < 1e-4,
                "{mass} kg, axis {i}: {command:?} vs {want}"
            );
        }
        // A light platform needs less lift than the nominal model gives, a heavy one more.
        assert_eq!(f64::from(command[1]).signum(), (mass - 2.5f64).signum());
        assert!(f64::from(command[1]).abs() > 1.0, "{command:?}");
    }
    let none = EnvConfig {
        base: BaseKind::None,
        action: ActionMode::Torque,
        observe_base_command: true,
        ..Default::default()
    };
    match Batch::new(none, 1, 0, 1) {
        Err(cablegym_core::Error::InvalidParameter { field, .. }) => {
            assert_eq!(field, "observe_base_command")
        }
        other => panic!(
            "expected an observe_base_command error, got {:?}",
            other.err()
        ),
    }
}
