//! `Batch::new`, `Batch::reset` and `Batch::step` on any configuration: construction either
//! fails with an error, or every later call with well-sized buffers succeeds without panicking
//! and writes only finite, in-bounds observations, finite rewards and finite info rows; a call
//! with a misshapen buffer is an error.

use crate::real::{ActionValue, Real};
use arbitrary::Arbitrary;
use cablegym_core::batch::{Autoreset, Batch, INFO_DIM};
use cablegym_core::closed_loop::DisturbanceKind;
use cablegym_core::env::{ActionMode, BaseKind, EnvConfig, Range, Task, OBS_BOUND};
use cablegym_core::experiment::Experiment;
use cablegym_core::params::{KNTU_ANCHORS, KNTU_ATTACHMENTS};
use cablegym_core::plant::PlantKind;
use cablegym_core::reference::Waypoints;
use cablegym_core::{Vec2, Vec3};

/// The most robots in a fuzzed batch.
pub const MAX_ROBOTS: usize = 8;
/// The most operations (steps and resets) in one input.
pub const MAX_OPS: usize = 64;
/// The most RK4 substeps one input may cost (robots × steps × ticks × substeps). A valid
/// configuration may legitimately ask for far more (a 1 ns physics step); the harness skips such
/// inputs so that each run stays fast.
pub const MAX_RK4_STEPS: usize = 40_000;

/// The plants an input draws from.
pub const PLANTS: [PlantKind; 3] = [PlantKind::Rigid, PlantKind::Paper, PlantKind::Elastic];
/// The base controllers an input draws from.
pub const BASES: [BaseKind; 5] = [
    BaseKind::Smc,
    BaseKind::SmcSign,
    BaseKind::Pid,
    BaseKind::SmcIntegral,
    BaseKind::None,
];
/// The action modes an input draws from.
pub const ACTIONS: [ActionMode; 4] = [
    ActionMode::Residual,
    ActionMode::ResidualTorque,
    ActionMode::Torque,
    ActionMode::ResidualRate,
];

/// The reference to track.
#[derive(Arbitrary, Debug, Clone)]
pub enum TaskInput {
    /// The seed's step in x.
    StepX,
    /// The seed's step in φ.
    StepPhi,
    /// The seed's circle.
    Circle,
    /// Random sinusoids.
    Random,
    /// Waypoints `[t, x, y, φ]` about `t = 0.5 k`, 5 cm away from home.
    Custom(Vec<[Real; 4]>),
}

/// The three step periods.
#[derive(Arbitrary, Debug, Clone)]
pub enum Timing {
    /// `physics_dt`, and whole multiples of it: `control_dt = substeps · physics_dt`,
    /// `agent_dt = ticks · control_dt` (0 counts as 1).
    Nested {
        /// The RK4 step (nominal 0.5 ms).
        physics_dt: Real,
        /// RK4 steps per control tick.
        substeps: u8,
        /// Control ticks per agent step.
        ticks: u8,
    },
    /// Any three values about the defaults.
    Free {
        /// Nominal 10 ms.
        agent_dt: Real,
        /// Nominal 1 ms.
        control_dt: Real,
        /// Nominal 0.5 ms.
        physics_dt: Real,
    },
}

/// One call on the batch.
#[derive(Arbitrary, Debug, Clone)]
pub enum OpInput {
    /// A step with these action entries (repeated to fill the batch's actions; none: zeros).
    Step {
        /// Action entries.
        actions: Vec<ActionValue>,
        /// 0 disabled, 1 next step, 2 same step (modulo 3).
        autoreset: u8,
    },
    /// A reset, with per-robot seeds `seed + i`, of the robots whose bit is set in `mask`.
    Reset {
        /// Seed of robot 0.
        seed: Option<u64>,
        /// Bit i: reset robot i (`None`: all).
        mask: Option<u8>,
    },
    /// A step whose action buffer has one entry too many or too few.
    MisshapenStep {
        /// Whether the buffer is too long.
        too_long: bool,
    },
}

/// Every field of [`EnvConfig`], the batch size, seed and the calls to make.
#[derive(Arbitrary, Debug, Clone)]
pub struct BatchInput {
    task: TaskInput,
    plant: u8,
    base: u8,
    action: u8,
    timing: Timing,
    episode_time: Real,
    residual_scale: [Real; 3],
    integral_gain: [Real; 3],
    residual_torque_scale: Real,
    torque_scale: Real,
    mass: [Real; 2],
    inertia: [Real; 2],
    viscous_friction: [Real; 2],
    init_pose_noise: [Real; 3],
    pose_noise: [Real; 3],
    velocity_noise: [Real; 3],
    tension_noise: Real,
    integral_time: Real,
    sigma_pos: [Real; 2],
    sigma_phi: [Real; 2],
    tension_weight: Real,
    smooth_weight: Real,
    action_weight: Real,
    terminate_on_slack: bool,
    observe_base_command: bool,
    observe_delay_evidence: bool,
    /// Taken modulo 40, so that lengths above the largest (32) are refused.
    history_length: u8,
    workspace: [Real; 3],
    metrics_window_start: Real,
    cable_stiffness: [Real; 2],
    cable_damping: Real,
    coulomb_friction: [Real; 2],
    anchor_error: Real,
    measurement_delay: [Real; 2],
    torque_limit: Real,
    torque_rate_limit: Real,
    disturbance: u8,
    disturbance_wrench: [Real; 3],
    disturbance_time: [Real; 2],
    disturbance_duration: Real,
    disturbance_frequency: Real,
    payload_change: [Real; 2],
    payload_time: [Real; 2],
    residual_rate: Real,
    action_filter_time: Real,
    chatter_weight: Real,
    slack_weight: Real,
    reward_relative_to_base: bool,
    tension_min: Real,
    pretension: Real,
    tension_feedback_gain: Real,
    tension_feedback_time: Real,
    observer_bandwidth: Real,
    observer_delay: Real,
    observer_delay_action: Real,
    observer_delay_dither: Real,
    observer_delay_confidence: Real,
    observer_ignores_residual: bool,
    friction_compensation: Real,
    observer_bandwidth_heavy: Real,
    observer_schedule_masses: [Real; 2],
    observer_mass_adaptation: Real,
    observer_adapted_mass_min: Real,
    boundary_layer: [Real; 3],
    switching_gain: [Real; 3],
    sliding_slope: [Real; 3],
    random_max_frequency: Real,
    gravity: bool,
    /// None: the KNTU robot's; else each coordinate moved by the offset × 4 mm (up to ±0.5 m),
    /// so that a fair share of the geometries drawn hold the platform in wrench closure.
    anchors: Option<[[i8; 2]; 4]>,
    /// None: the KNTU robot's; else each coordinate moved by the offset × 1 mm.
    attachments: Option<[[i8; 2]; 4]>,
    drum_radius: Real,
    motor_inertia: Real,
    nominal_mass: Real,
    nominal_inertia: Real,
    tension_max: Real,
    robots: u8,
    seed: u64,
    ops: Vec<OpInput>,
}

/// One decoded call.
#[derive(Debug, Clone, PartialEq)]
pub enum Op {
    /// `step` with these actions (robots × action_dim) and mode.
    Step(Vec<f32>, Autoreset),
    /// `reset` with optional per-robot seeds and mask.
    Reset(Option<Vec<u64>>, Option<Vec<bool>>),
    /// `step` with an action buffer of the wrong length: must be an error.
    MisshapenStep(Vec<f32>),
}

/// A decoded input: what [`check`] runs.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchCase {
    /// The configuration (not validated).
    pub cfg: EnvConfig,
    /// Robots in the batch, 1..=[`MAX_ROBOTS`].
    pub robots: usize,
    /// The batch's seed.
    pub seed: u64,
    /// The calls after the first full reset.
    pub ops: Vec<Op>,
}

fn vec3(v: &[Real; 3], nominal: Vec3) -> Vec3 {
    Vec3::new(
        v[0].value(nominal.x),
        v[1].value(nominal.y),
        v[2].value(nominal.z),
    )
}

/// The points `nominal`, each coordinate moved by its `offset` times `step` (m).
fn moved(nominal: &[[f64; 2]; 4], offset: Option<&[[i8; 2]; 4]>, step: f64) -> [Vec2; 4] {
    let by = |i: usize, k: usize| offset.map_or(0.0, |o| f64::from(o[i][k]) * step);
    [0, 1, 2, 3].map(|i| Vec2::new(nominal[i][0] + by(i, 0), nominal[i][1] + by(i, 1)))
}

fn range(v: &[Real; 2], nominal: &Range) -> Range {
    Range {
        lo: v[0].value(nominal.lo),
        hi: v[1].value(nominal.hi),
    }
}

fn pair(v: &[Real; 2], nominal: (f64, f64)) -> (f64, f64) {
    (v[0].value(nominal.0), v[1].value(nominal.1))
}

impl TaskInput {
    /// The task, or `None` when the waypoints are refused (their constructor's error is the
    /// expected outcome then).
    fn task(&self) -> Option<Task> {
        Some(match self {
            TaskInput::StepX => Task::Seed(Experiment::StepX),
            TaskInput::StepPhi => Task::Seed(Experiment::StepPhi),
            TaskInput::Circle => Task::Seed(Experiment::Circle),
            TaskInput::Random => Task::Random,
            TaskInput::Custom(rows) => {
                let rows = &rows[..rows.len().min(8)];
                let times = (0..rows.len())
                    .map(|k| rows[k][0].value(0.5 * k as f64))
                    .collect();
                let poses = rows
                    .iter()
                    .map(|r| Vec3::new(r[1].value(0.05), r[2].value(0.05), r[3].value(0.05)))
                    .collect();
                Task::Custom(Waypoints::new(times, poses).ok()?)
            }
        })
    }
}

impl Timing {
    /// `(agent_dt, control_dt, physics_dt)`.
    fn periods(&self) -> (f64, f64, f64) {
        match self {
            Timing::Nested {
                physics_dt,
                substeps,
                ticks,
            } => {
                let physics = physics_dt.value(0.0005);
                let control = physics * f64::from((*substeps).max(1));
                (control * f64::from((*ticks).max(1)), control, physics)
            }
            Timing::Free {
                agent_dt,
                control_dt,
                physics_dt,
            } => (
                agent_dt.value(0.01),
                control_dt.value(0.001),
                physics_dt.value(0.0005),
            ),
        }
    }
}

impl BatchInput {
    /// The case to run, or `None` for refused waypoints and for inputs over the work budget.
    pub fn case(&self) -> Option<BatchCase> {
        let d = EnvConfig::default();
        let (agent_dt, control_dt, physics_dt) = self.timing.periods();
        let base = BASES[usize::from(self.base) % BASES.len()];
        let action = ACTIONS[usize::from(self.action) % ACTIONS.len()];
        // The nominal values of the options that only some modes take are 0 in the others, so
        // that an input of nominal values is a valid configuration in every mode and the
        // fuzzer reaches stepping from any of them.
        let only = |applies: bool, nominal: f64| if applies { nominal } else { 0.0 };
        let observed = base != BaseKind::None;
        let tension_command = matches!(action, ActionMode::Residual | ActionMode::ResidualRate);
        let filtered = action != ActionMode::ResidualRate;
        let plans = observed || tension_command;
        let cfg = EnvConfig {
            task: self.task.task()?,
            plant: PLANTS[usize::from(self.plant) % PLANTS.len()],
            base,
            action,
            agent_dt,
            control_dt,
            physics_dt,
            episode_time: self.episode_time.value(d.episode_time),
            residual_scale: vec3(&self.residual_scale, d.residual_scale),
            integral_gain: vec3(&self.integral_gain, d.integral_gain),
            residual_rate: self.residual_rate.value(d.residual_rate),
            action_filter_time: self.action_filter_time.value(only(filtered, 0.05)),
            residual_torque_scale: self.residual_torque_scale.value(d.residual_torque_scale),
            torque_scale: self.torque_scale.value(d.torque_scale),
            mass: range(&self.mass, &d.mass),
            inertia: range(&self.inertia, &d.inertia),
            viscous_friction: range(&self.viscous_friction, &d.viscous_friction),
            init_pose_noise: vec3(&self.init_pose_noise, Vec3::repeat(0.05)),
            pose_noise: vec3(&self.pose_noise, Vec3::repeat(0.001)),
            velocity_noise: vec3(&self.velocity_noise, Vec3::repeat(0.001)),
            tension_noise: self.tension_noise.value(0.5),
            integral_time: self.integral_time.value(d.integral_time),
            sigma_pos: pair(&self.sigma_pos, d.sigma_pos),
            sigma_phi: pair(&self.sigma_phi, d.sigma_phi),
            tension_weight: self.tension_weight.value(d.tension_weight),
            smooth_weight: self.smooth_weight.value(d.smooth_weight),
            action_weight: self.action_weight.value(1.0),
            chatter_weight: self.chatter_weight.value(1.0),
            slack_weight: self.slack_weight.value(1.0),
            reward_relative_to_base: self.reward_relative_to_base,
            tension_min: self.tension_min.value(d.tension_min),
            pretension: self.pretension.value(only(tension_command, 10.0)),
            tension_feedback_gain: self.tension_feedback_gain.value(only(plans, 200.0)),
            tension_feedback_time: self.tension_feedback_time.value(d.tension_feedback_time),
            observer_bandwidth: self.observer_bandwidth.value(only(observed, 40.0)),
            observer_delay: self.observer_delay.value(only(observed, 0.003)),
            observer_delay_action: self.observer_delay_action.value(0.0),
            observer_delay_dither: self.observer_delay_dither.value(only(observed, 0.05)),
            observer_delay_confidence: self.observer_delay_confidence.value(only(observed, 10.0)),
            observer_ignores_residual: self.observer_ignores_residual,
            friction_compensation: self.friction_compensation.value(only(plans, 0.02)),
            observer_bandwidth_heavy: self.observer_bandwidth_heavy.value(only(observed, 240.0)),
            observer_schedule_masses: pair(&self.observer_schedule_masses, (1.6, 2.0)),
            observer_mass_adaptation: self.observer_mass_adaptation.value(only(observed, 0.1)),
            observer_adapted_mass_min: self
                .observer_adapted_mass_min
                .value(d.observer_adapted_mass_min),
            boundary_layer: vec3(&self.boundary_layer, d.boundary_layer),
            switching_gain: vec3(&self.switching_gain, d.switching_gain),
            sliding_slope: vec3(&self.sliding_slope, d.sliding_slope),
            terminate_on_slack: self.terminate_on_slack,
            observe_base_command: self.observe_base_command,
            observe_delay_evidence: self.observe_delay_evidence,
            history_length: usize::from(self.history_length % 40),
            workspace: vec3(&self.workspace, d.workspace),
            metrics_window_start: self.metrics_window_start.value(d.metrics_window_start),
            cable_stiffness: range(&self.cable_stiffness, &d.cable_stiffness),
            cable_damping: self.cable_damping.value(d.cable_damping),
            coulomb_friction: range(&self.coulomb_friction, &Range::point(0.05)),
            anchor_error: self.anchor_error.value(0.01),
            measurement_delay: range(&self.measurement_delay, &Range::point(0.005)),
            torque_limit: self.torque_limit.value(2.1),
            torque_rate_limit: self.torque_rate_limit.value(100.0),
            disturbance: [
                DisturbanceKind::None,
                DisturbanceKind::Step,
                DisturbanceKind::Impulse,
                DisturbanceKind::Sinusoid,
            ][usize::from(self.disturbance % 4)],
            disturbance_wrench: vec3(&self.disturbance_wrench, Vec3::new(2.0, 2.0, 0.2)),
            disturbance_time: range(&self.disturbance_time, &Range::point(0.05)),
            disturbance_duration: self.disturbance_duration.value(d.disturbance_duration),
            disturbance_frequency: self.disturbance_frequency.value(d.disturbance_frequency),
            payload_change: range(&self.payload_change, &Range::point(0.5)),
            payload_time: range(&self.payload_time, &Range::point(0.05)),
            random_max_frequency: self.random_max_frequency.value(1.0),
            gravity: self.gravity,
            anchors: moved(&KNTU_ANCHORS, self.anchors.as_ref(), 4e-3),
            attachments: moved(&KNTU_ATTACHMENTS, self.attachments.as_ref(), 1e-3),
            drum_radius: self.drum_radius.value(d.drum_radius),
            motor_inertia: self.motor_inertia.value(d.motor_inertia),
            nominal_mass: self.nominal_mass.value(d.nominal_mass),
            nominal_inertia: self.nominal_inertia.value(d.nominal_inertia),
            tension_max: self.tension_max.value(d.tension_max),
        };
        let robots = usize::from(self.robots) % MAX_ROBOTS + 1;
        let dim = cfg.action_dim();
        let ops: Vec<Op> = self.ops[..self.ops.len().min(MAX_OPS)]
            .iter()
            .map(|op| op.op(robots, dim, self.seed))
            .collect();
        if cfg.validate().is_ok() {
            let steps = ops.iter().filter(|op| matches!(op, Op::Step(..))).count();
            let work = robots
                .saturating_mul(steps.max(1))
                .saturating_mul(cfg.ticks_per_step())
                .saturating_mul(cfg.substeps());
            if work > MAX_RK4_STEPS {
                return None;
            }
        }
        Some(BatchCase {
            cfg,
            robots,
            seed: self.seed,
            ops,
        })
    }
}

impl OpInput {
    fn op(&self, robots: usize, dim: usize, seed: u64) -> Op {
        let fill = |values: &[ActionValue], len: usize| -> Vec<f32> {
            if values.is_empty() {
                return vec![0.0; len];
            }
            values.iter().cycle().take(len).map(|v| v.value()).collect()
        };
        match self {
            OpInput::Step { actions, autoreset } => {
                let mode = [
                    Autoreset::Disabled,
                    Autoreset::NextStep,
                    Autoreset::SameStep,
                ][usize::from(autoreset % 3)];
                Op::Step(fill(actions, robots * dim), mode)
            }
            OpInput::Reset { seed: s, mask } => Op::Reset(
                s.map(|s| (0..robots as u64).map(|i| s.wrapping_add(i)).collect()),
                mask.map(|m| (0..robots).map(|i| m >> (i % 8) & 1 == 1).collect()),
            ),
            OpInput::MisshapenStep { too_long } => {
                let len = if *too_long {
                    robots * dim + 1
                } else {
                    robots * dim - 1
                };
                Op::MisshapenStep(vec![(seed % 3) as f32 - 1.0; len])
            }
        }
    }
}

fn assert_observations(what: &str, obs: &[f32], case: &BatchCase) {
    if let Some((k, v)) = obs
        .iter()
        .enumerate()
        .find(|(_, v)| !(v.is_finite() && v.abs() <= OBS_BOUND))
    {
        let d = case.cfg.obs_dim();
        panic!(
            "{what}: observation entry {} of robot {} is {v} (not finite in ±{OBS_BOUND}) for {case:?}",
            k % d,
            k / d
        );
    }
}

fn assert_finite_info(what: &str, info: &[f64], case: &BatchCase) {
    if let Some((k, v)) = info.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        panic!(
            "{what}: info column {} of robot {} is {v} for {case:?}",
            k % INFO_DIM,
            k / INFO_DIM
        );
    }
}

/// The property of the module docs, for one case; returns whether the configuration built a
/// batch (false: `Batch::new` refused it, and nothing ran).
pub fn check(case: &BatchCase) -> bool {
    let Ok(mut batch) = Batch::new(case.cfg.clone(), case.robots, case.seed, 1) else {
        return false;
    };
    // Kept across calls, as the Python environments keep theirs.
    let mut out = batch.buffers();
    if let Err(e) = batch.reset(None, None, &mut out.obs, &mut out.info) {
        panic!("first reset failed with well-sized buffers: {e} for {case:?}");
    }
    assert_observations("first reset", &out.obs, case);
    assert_finite_info("first reset", &out.info, case);
    for (k, op) in case.ops.iter().enumerate() {
        match op {
            Op::Step(actions, mode) => {
                let result = batch.step_into(actions, *mode, &mut out);
                if let Err(e) = result {
                    panic!("op {k}: step failed with well-sized buffers: {e} for {case:?}");
                }
                let what = format!("op {k} (step, {mode:?})");
                assert_observations(&what, &out.obs, case);
                if let Some((i, r)) = out.reward.iter().enumerate().find(|(_, r)| !r.is_finite()) {
                    panic!("{what}: reward of robot {i} is {r} for {case:?}");
                }
                assert_finite_info(&what, &out.info, case);
                if *mode == Autoreset::SameStep {
                    let d = case.cfg.obs_dim();
                    for (i, done) in out.terminated.iter().zip(&out.truncated).enumerate() {
                        if *done.0 || *done.1 {
                            let what = format!("{what}, final observation of robot {i}");
                            assert_observations(&what, &out.final_obs[i * d..(i + 1) * d], case);
                        }
                    }
                }
            }
            Op::Reset(seeds, mask) => {
                let result = batch.reset(
                    seeds.as_deref(),
                    mask.as_deref(),
                    &mut out.obs,
                    &mut out.info,
                );
                if let Err(e) = result {
                    panic!("op {k}: reset failed with well-sized buffers: {e} for {case:?}");
                }
                let what = format!("op {k} (reset)");
                assert_observations(&what, &out.obs, case);
                assert_finite_info(&what, &out.info, case);
            }
            Op::MisshapenStep(actions) => {
                let result = batch.step_into(actions, Autoreset::Disabled, &mut out);
                assert!(
                    result.is_err(),
                    "op {k}: step accepted {} action values for {} robots",
                    actions.len(),
                    case.robots
                );
            }
        }
    }
    true
}
