//! N robots stepped together, split across threads. Each robot owns its random stream, seeded
//! from (seed, index), so results never depend on the batch size or the thread count.

use crate::closed_loop::{ClosedLoop, Command, Control, Tick, MIN_MASS};
use crate::controller::{BaseController, Law, TensionFeedback};
use crate::env::{
    ActionMode, EnvConfig, DELAY_EVIDENCE_BANDS, DELAY_EVIDENCE_MEMORY, DELAY_EVIDENCE_SCALE,
    MAX_ACTION_DIM, OBS_BASE_DIM, OBS_BOUND,
};
use crate::error::{Error, Result};
use crate::identify::DelayIdentifier;
use crate::metrics::{Metrics, MetricsRecorder};
use crate::observer::{BandwidthSchedule, DelayEvidence, DisturbanceObserver, MassAdaptation};
use crate::options::Bounds;
use crate::params::{RobotParams, MAX_MASS};
use crate::plant::{
    evaluate_and_advance_lanes, rigid_geometry_lanes, Evaluation, Geometry, LaneInput, Plant,
    PlantKind, State,
};
use crate::reference::{RefSample, Reference};
use crate::tension::distribute;
use crate::{Vec3, Vec4};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// What to do with a robot whose episode ended (Gymnasium's autoreset modes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Autoreset {
    /// Keep it as it is; the caller resets it.
    Disabled,
    /// Reset it at its next step, which returns the reset observation, reward 0 and no flags.
    NextStep,
    /// Reset it in the same step; the final observation goes to the `final_obs` buffer.
    SameStep,
}

/// Why an episode ended, as stored in the [`INFO_REASON`] column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Reason {
    /// Not terminated.
    None = 0,
    /// A cable went slack (`τ_i ≤ 0` at a physics step) with `terminate_on_slack`.
    Slack = 1,
    /// The platform left the workspace box.
    Workspace = 2,
    /// The state became non-finite or left `plant::STATE_BOUND` (the simulation diverged).
    NonFinite = 3,
}

impl Reason {
    /// The names of the reasons, indexed by their codes.
    pub const NAMES: [&'static str; 4] = ["", "slack", "workspace", "non_finite"];
}

/// Columns of the per-robot info row: tensions (4, N), tracking error (3: x, y in m, φ in rad).
pub const INFO_TENSION: usize = 0;
/// Column of the tracking error (3 values).
pub const INFO_TRACKING_ERROR: usize = 4;
/// Columns of the reward components: tracking, tension penalty, smoothness penalty, chattering
/// penalty, action-magnitude penalty, slack penalty (6).
pub const INFO_REWARD_TERMS: usize = 7;
/// Column of the termination [`Reason`] code.
pub const INFO_REASON: usize = 13;
/// Column of the step's entries into slack (MODEL.md §10: a cable going from taut to `τ_i ≤ 0`,
/// at physics-step resolution, summed over cables).
pub const INFO_SLACK_EVENTS: usize = 14;
/// Column of the step's time with any cable slack, s.
pub const INFO_SLACK_TIME: usize = 15;
/// Column of the count of control ticks in the step whose tension distribution saturated.
pub const INFO_INFEASIBLE_TICKS: usize = 16;
/// Column of the episode time after the step, s.
pub const INFO_TIME: usize = 17;
/// Column of the episode's true mass, kg.
pub const INFO_MASS: usize = 18;
/// Columns of the motor torques applied during the step's last control tick (4), N·m.
pub const INFO_TORQUE: usize = 19;
/// Column of the measurement delay the base controller's observer assumes after the step, s (0
/// without an observer; it changes with `observer_delay_action`).
pub const INFO_OBSERVER_DELAY: usize = 23;
/// Column of the episode's true measurement delay, s.
pub const INFO_MEASUREMENT_DELAY: usize = 24;
/// Column of the step's reward of the robot's shadow, the base controller alone on the same
/// episode, which the reward is less of with `reward_relative_to_base` (0 without it, and once the
/// shadow's episode has ended).
pub const INFO_BASE_REWARD: usize = 25;
/// Length of an info row.
pub const INFO_DIM: usize = 26;

/// Observation scales: the raw quantity divided by these is of order one in normal operation.
const ERROR_SCALE: f64 = 0.01;
const RATE_SCALE: f64 = 0.1;
const INTEGRAL_SCALE: f64 = 0.01;
const POSE_SCALE: f64 = 0.5;
const VEL_SCALE: [f64; 3] = [0.5, 0.5, 1.0];
const ACC_SCALE: f64 = 1.0;

/// Batches smaller than this step on the calling thread: splitting them costs more than it saves.
const MIN_PARALLEL: usize = 32;

/// Robots per group: a batch steps its robots in groups whose exact rigid plants advance
/// together, one robot per lane (see [`crate::lanes`]).
const LANES: usize = 4;

#[derive(Debug, Clone, Serialize, Deserialize)]
struct Robot {
    lp: ClosedLoop,
    reference: Reference,
    rng: ChaCha8Rng,
    integral: Vec3,
    /// What the last step's command was made of: its action, in `residual_rate` mode the
    /// residual that the rates have integrated to, with `action_filter_time` the filtered
    /// action (the observation's last block).
    held: [f64; MAX_ACTION_DIM],
    /// The base law's command averaged over the last step's control ticks (zero at reset), for
    /// `observe_base_command`.
    base_command: Vec3,
    /// `history_length` entries, oldest first, each the tracking-error and previous-action blocks
    /// of one of the episode's earlier observations as they were written (zeros before the
    /// episode's first observation).
    history: Vec<f32>,
    last_u: Vec4,
    steps: usize,
    recorder: MetricsRecorder,
    finished: Option<Metrics>,
    needs_reset: bool,
    /// With `reward_relative_to_base`: a copy of the robot made when its episode started, which
    /// the base controller steps with a zero action; its stream, sensor noise and disturbances
    /// are the robot's, so the difference of their rewards is what the actions did. Its
    /// `needs_reset` marks that its episode has ended.
    shadow: Option<Box<Robot>>,
}

/// Owned outputs of one [`Batch::step`] of N robots, for Rust callers (the bindings write into
/// NumPy arrays instead). Row-major: robot i's observation is `obs[i*obs_dim..(i+1)*obs_dim]`.
#[derive(Debug, Clone, PartialEq)]
pub struct StepBuffers {
    /// Observations, N × obs_dim.
    pub obs: Vec<f32>,
    /// Final observations of the episodes that ended (same-step autoreset), N × obs_dim.
    pub final_obs: Vec<f32>,
    /// Rewards, N.
    pub reward: Vec<f32>,
    /// Termination flags, N.
    pub terminated: Vec<bool>,
    /// Truncation flags, N.
    pub truncated: Vec<bool>,
    /// Info rows, N × [`INFO_DIM`].
    pub info: Vec<f64>,
}

/// The output rows of a group of robots for one step.
struct Rows<'a> {
    obs_dim: usize,
    obs: &'a mut [f32],
    final_obs: &'a mut [f32],
    reward: &'a mut [f32],
    terminated: &'a mut [bool],
    truncated: &'a mut [bool],
    info: &'a mut [f64],
}

impl Rows<'_> {
    /// The same rows, borrowed again.
    fn reborrow(&mut self) -> Rows<'_> {
        Rows {
            obs_dim: self.obs_dim,
            obs: self.obs,
            final_obs: self.final_obs,
            reward: self.reward,
            terminated: self.terminated,
            truncated: self.truncated,
            info: self.info,
        }
    }

    /// The rows of the group's robot `k`.
    fn row(&mut self, k: usize) -> Row<'_> {
        let d = self.obs_dim;
        Row {
            obs: &mut self.obs[k * d..(k + 1) * d],
            final_obs: &mut self.final_obs[k * d..(k + 1) * d],
            reward: &mut self.reward[k],
            terminated: &mut self.terminated[k],
            truncated: &mut self.truncated[k],
            info: &mut self.info[k * INFO_DIM..(k + 1) * INFO_DIM],
        }
    }
}

/// The output rows of one robot for one step.
struct Row<'a> {
    obs: &'a mut [f32],
    final_obs: &'a mut [f32],
    reward: &'a mut f32,
    terminated: &'a mut bool,
    truncated: &'a mut bool,
    info: &'a mut [f64],
}

/// The most worker threads a batch takes (a pool spawns them all at once).
pub const MAX_THREADS: usize = 1024;

/// A batch of robots sharing one [`EnvConfig`].
pub struct Batch {
    cfg: EnvConfig,
    nominal: RobotParams,
    robots: Vec<Robot>,
    pool: Option<rayon::ThreadPool>,
}

impl Batch {
    /// `n` robots with `cfg`, robot i seeded with `seed + i`, stepped on `num_threads` threads
    /// (0: rayon's default, one per core). Every robot is reset.
    pub fn new(cfg: EnvConfig, n: usize, seed: u64, num_threads: usize) -> Result<Self> {
        cfg.validate()?;
        if n == 0 {
            return Err(Error::invalid("num_envs", 0, "an integer >= 1"));
        }
        if num_threads > MAX_THREADS {
            return Err(Error::invalid(
                "num_threads",
                num_threads,
                &format!("an integer in [0, {MAX_THREADS}] (0: one per core)"),
            ));
        }
        let pool = if num_threads == 1 {
            None
        } else {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(num_threads)
                    .build()
                    .map_err(|e| Error::invalid("num_threads", num_threads, &e.to_string()))?,
            )
        };
        let nominal = cfg.nominal_params();
        let first = new_robot(&cfg, &nominal, seed)?;
        let mut robots = reserve_robots(n, &first)?;
        robots.push(first);
        for i in 1..n {
            robots.push(new_robot(&cfg, &nominal, seed.wrapping_add(i as u64))?);
        }
        Ok(Batch {
            cfg,
            nominal,
            robots,
            pool,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &EnvConfig {
        &self.cfg
    }

    /// The number of robots.
    pub fn len(&self) -> usize {
        self.robots.len()
    }

    /// Whether the batch is empty (never: [`Batch::new`] needs `n ≥ 1`).
    pub fn is_empty(&self) -> bool {
        self.robots.is_empty()
    }

    /// Resets the robots where `mask` is true (all when `None`). With `seeds` (one per robot),
    /// robot i's stream restarts from `seeds[i]`; without, it continues. Writes observations
    /// (N × obs_dim) and info rows (N × [`INFO_DIM`]) of the reset robots.
    pub fn reset(
        &mut self,
        seeds: Option<&[u64]>,
        mask: Option<&[bool]>,
        obs: &mut [f32],
        info: &mut [f64],
    ) -> Result<()> {
        self.reset_with(seeds, mask, &Overrides::default(), obs, info)
    }

    /// [`Batch::reset`] with per-robot `overrides` of the episode's true mass and starting pose
    /// (checked for every reset robot before any is reset: an error leaves the batch as it was).
    pub fn reset_with(
        &mut self,
        seeds: Option<&[u64]>,
        mask: Option<&[bool]>,
        overrides: &Overrides<'_>,
        obs: &mut [f32],
        info: &mut [f64],
    ) -> Result<()> {
        let (d, n) = (self.cfg.obs_dim(), self.robots.len());
        check_len("observation buffer", obs.len(), n * d)?;
        check_len("info buffer", info.len(), n * INFO_DIM)?;
        if let Some(m) = mask {
            check_len("mask", m.len(), n)?;
        }
        if let Some(s) = seeds {
            check_len("seeds", s.len(), n)?;
        }
        overrides.check(&self.cfg, n, mask)?;
        for (i, ((robot, o), inf)) in self
            .robots
            .iter_mut()
            .zip(obs.chunks_mut(d))
            .zip(info.chunks_mut(INFO_DIM))
            .enumerate()
        {
            if mask.is_none_or(|m| m[i]) {
                if let Some(s) = seeds {
                    robot.rng = ChaCha8Rng::seed_from_u64(s[i]);
                }
                let now = start_episode(robot, &self.cfg, &self.nominal, overrides.of(i), o)?;
                write_reset_info(robot, &now, inf);
            }
        }
        Ok(())
    }

    /// Steps every robot by one agent step with `actions` (N × action_dim, clipped to [−1, 1]).
    /// Writes observations, final observations (for [`Autoreset::SameStep`]), rewards,
    /// termination and truncation flags, and info rows.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        actions: &[f32],
        autoreset: Autoreset,
        obs: &mut [f32],
        final_obs: &mut [f32],
        reward: &mut [f32],
        terminated: &mut [bool],
        truncated: &mut [bool],
        info: &mut [f64],
    ) -> Result<()> {
        let (d, a, n) = (self.cfg.obs_dim(), self.cfg.action_dim(), self.robots.len());
        check_len("actions", actions.len(), n * a)?;
        check_len("observation buffer", obs.len(), n * d)?;
        check_len("final observation buffer", final_obs.len(), n * d)?;
        check_len("reward buffer", reward.len(), n)?;
        check_len("terminated buffer", terminated.len(), n)?;
        check_len("truncated buffer", truncated.len(), n)?;
        check_len("info buffer", info.len(), n * INFO_DIM)?;
        let (cfg, nominal) = (&self.cfg, &self.nominal);
        let run = |((((((robots, act), o), f), r), te), tr): GroupZip<'_>, info: &mut [f64]| {
            let rows = Rows {
                obs_dim: d,
                obs: o,
                final_obs: f,
                reward: r,
                terminated: te,
                truncated: tr,
                info,
            };
            step_with_shadows(robots, cfg, nominal, act, autoreset, rows)
        };
        match &self.pool {
            Some(pool) if n >= MIN_PARALLEL => pool.install(|| {
                self.robots
                    .par_chunks_mut(LANES)
                    .zip(actions.par_chunks(LANES * a))
                    .zip(obs.par_chunks_mut(LANES * d))
                    .zip(final_obs.par_chunks_mut(LANES * d))
                    .zip(reward.par_chunks_mut(LANES))
                    .zip(terminated.par_chunks_mut(LANES))
                    .zip(truncated.par_chunks_mut(LANES))
                    .zip(info.par_chunks_mut(LANES * INFO_DIM))
                    .with_min_len(2)
                    .try_for_each(|(z, inf)| run(z, inf))
            }),
            _ => self
                .robots
                .chunks_mut(LANES)
                .zip(actions.chunks(LANES * a))
                .zip(obs.chunks_mut(LANES * d))
                .zip(final_obs.chunks_mut(LANES * d))
                .zip(reward.chunks_mut(LANES))
                .zip(terminated.chunks_mut(LANES))
                .zip(truncated.chunks_mut(LANES))
                .zip(info.chunks_mut(LANES * INFO_DIM))
                .try_for_each(|(z, inf)| run(z, inf)),
        }
    }

    /// Steps `steps` times with `actions` (same-step autoreset) into buffers of its own and returns
    /// the mean wall time per step, s: the cost of the kernel alone, for benchmarks that measure
    /// what a wrapper adds to it.
    pub fn time_steps(&mut self, actions: &[f32], steps: usize) -> Result<f64> {
        if steps == 0 {
            return Err(Error::invalid(
                "steps",
                0,
                "at least 1 (the mean of no steps is not a time)",
            ));
        }
        let mut out = self.buffers();
        let start = std::time::Instant::now();
        for _ in 0..steps {
            self.step_into(actions, Autoreset::SameStep, &mut out)?;
        }
        Ok(start.elapsed().as_secs_f64() / steps as f64)
    }

    /// Output buffers sized for this batch.
    pub fn buffers(&self) -> StepBuffers {
        let (n, d) = (self.robots.len(), self.cfg.obs_dim());
        StepBuffers {
            obs: vec![0.0; n * d],
            final_obs: vec![0.0; n * d],
            reward: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            info: vec![0.0; n * INFO_DIM],
        }
    }

    /// [`Batch::step`] into owned buffers (from [`Batch::buffers`]).
    pub fn step_into(
        &mut self,
        actions: &[f32],
        autoreset: Autoreset,
        out: &mut StepBuffers,
    ) -> Result<()> {
        self.step(
            actions,
            autoreset,
            &mut out.obs,
            &mut out.final_obs,
            &mut out.reward,
            &mut out.terminated,
            &mut out.truncated,
            &mut out.info,
        )
    }

    /// The §10 metrics of robot `i`'s last finished episode, if one has finished.
    pub fn episode_metrics(&self, i: usize) -> Option<Metrics> {
        self.robots.get(i).and_then(|r| r.finished)
    }

    /// The §10 metrics of robot `i`'s current episode so far.
    pub fn current_metrics(&self, i: usize) -> Option<Metrics> {
        self.robots.get(i).map(|r| r.recorder.finish())
    }

    /// Robot i's state and time.
    pub fn state(&self, i: usize) -> Option<(State, f64)> {
        self.robots.get(i).map(|r| (r.lp.state, r.lp.time))
    }

    /// Robot i's reference pose at time `t`, s (its episode's reference; None past the batch).
    pub fn reference_pose(&self, i: usize, t: f64) -> Option<Vec3> {
        self.robots.get(i).map(|r| r.reference.sample(t).pose)
    }

    /// Everything that the batch's future depends on — each robot's state, episode draws, clock,
    /// random streams and metrics, and the configuration — as bytes (a versioned header, then
    /// postcard with a CRC-32). [`Batch::restore`] on a batch of the same configuration and size
    /// continues exactly as this one would; the thread count is not part of the state.
    pub fn snapshot(&self) -> Vec<u8> {
        let body = postcard::to_allocvec_crc32(
            &SnapshotRef {
                cfg: &self.cfg,
                robots: &self.robots,
            },
            CRC.digest(),
        )
        .expect("serialising plain data into a Vec cannot fail");
        [SNAPSHOT_HEADER, &body].concat()
    }

    /// Replaces every robot's state with a [`Batch::snapshot`]'s. The batch is unchanged when
    /// `state` is not a snapshot (`InvalidParameter` on `"state"`), was taken of a batch with
    /// another configuration (`InvalidParameter`) or of another number of robots
    /// (`InvalidShape`).
    pub fn restore(&mut self, state: &[u8]) -> Result<()> {
        let not_snapshot = |why: &str| {
            Error::invalid(
                "state",
                format!("{} bytes ({why})", state.len()),
                "bytes from Batch::snapshot of this cablegym version",
            )
        };
        let body = state
            .strip_prefix(SNAPSHOT_HEADER)
            .ok_or_else(|| not_snapshot("no cablegym batch-state header"))?;
        let (snapshot, rest): (Snapshot, _) = postcard::take_from_bytes_crc32(body, CRC.digest())
            .map_err(|e| not_snapshot(&e.to_string()))?;
        if !rest.is_empty() {
            return Err(not_snapshot(&format!("{} bytes after its end", rest.len())));
        }
        if snapshot.cfg != self.cfg {
            return Err(Error::invalid(
                "state",
                "a snapshot of a batch with another configuration",
                "a snapshot of a batch with the same options",
            ));
        }
        check_len("state", snapshot.robots.len(), self.robots.len())?;
        let shadows = snapshot.robots.iter().filter_map(|r| r.shadow.as_deref());
        let all = || snapshot.robots.iter().chain(shadows.clone());
        if !all().all(|r| r.lp.is_consistent()) {
            return Err(not_snapshot("inconsistent delay history"));
        }
        let history = self.cfg.history_length * self.cfg.history_entry_dim();
        if !all().all(|r| r.history.len() == history) {
            return Err(not_snapshot("an observation history of another length"));
        }
        let paired = self.cfg.reward_relative_to_base;
        if !snapshot.robots.iter().all(|r| {
            r.shadow.is_some() == paired && r.shadow.as_ref().is_none_or(|s| s.shadow.is_none())
        }) {
            return Err(not_snapshot(
                "shadows that do not match reward_relative_to_base",
            ));
        }
        self.robots = snapshot.robots;
        Ok(())
    }
}

/// Starts every [`Batch::snapshot`]; the number is the layout's version, raised whenever a
/// serialised type changes, so that an old snapshot is refused rather than misread.
const SNAPSHOT_HEADER: &[u8] = b"cablegym-batch-state/8\n";

const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

#[derive(Serialize)]
struct SnapshotRef<'a> {
    cfg: &'a EnvConfig,
    robots: &'a [Robot],
}

#[derive(Deserialize)]
struct Snapshot {
    cfg: EnvConfig,
    robots: Vec<Robot>,
}

/// A group's robots, actions and output rows but the info rows (see [`Batch::step`]).
type GroupZip<'a> = (
    (
        (
            (((&'a mut [Robot], &'a [f32]), &'a mut [f32]), &'a mut [f32]),
            &'a mut [f32],
        ),
        &'a mut [bool],
    ),
    &'a mut [bool],
);

/// Per-robot replacements of an episode's draws at a reset; NaN entries keep the draw.
#[derive(Debug, Clone, Copy, Default)]
pub struct Overrides<'a> {
    /// True masses (N), kg, instead of the draw from the mass range (which is still drawn, so
    /// that the streams stay aligned).
    pub mass: Option<&'a [f64]>,
    /// Absolute starting poses (N × 3), m, m, rad, instead of home plus the drawn
    /// `init_pose_noise` offset (still drawn); a row of NaN keeps the drawn pose.
    pub init_pose: Option<&'a [f64]>,
}

/// One robot's overrides: `(mass, init_pose)`.
type RobotOverrides = (Option<f64>, Option<Vec3>);

impl Overrides<'_> {
    /// Checks the entries of the robots that `mask` resets: a mass as the mass range is
    /// checked (with the payload change's bounds), a pose inside the workspace.
    fn check(&self, cfg: &EnvConfig, n: usize, mask: Option<&[bool]>) -> Result<()> {
        if let Some(m) = self.mass {
            check_len("mass", m.len(), n)?;
        }
        if let Some(p) = self.init_pose {
            check_len("init_pose", p.len(), 3 * n)?;
        }
        for i in (0..n).filter(|&i| mask.is_none_or(|m| m[i])) {
            let (mass, pose) = self.of(i);
            if let Some(m) = mass {
                // The constructor's range, then the payload change's reach from it.
                Bounds::closed(MIN_MASS, MAX_MASS).check("mass", m)?;
                if m + cfg.payload_change.hi > MAX_MASS || m + cfg.payload_change.lo < MIN_MASS {
                    return Err(Error::invalid(
                        "mass",
                        m,
                        &format!(
                            "a mass that the payload change of {} to {} kg keeps in [{MIN_MASS}, {MAX_MASS}] kg",
                            cfg.payload_change.lo, cfg.payload_change.hi
                        ),
                    ));
                }
            }
            let row = self.init_pose.map(|p| &p[3 * i..3 * i + 3]);
            if let Some(row) = row {
                let inside = pose.is_some_and(|p| {
                    p.iter()
                        .zip(cfg.workspace.iter())
                        .all(|(x, w)| x.abs() <= *w)
                });
                if !inside && !row.iter().all(|x| x.is_nan()) {
                    return Err(Error::invalid(
                        "init_pose",
                        format!("{row:?}"),
                        &format!(
                            "a pose inside the workspace |x| <= {}, |y| <= {}, |phi| <= {} (or a row of NaN)",
                            cfg.workspace.x, cfg.workspace.y, cfg.workspace.z
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Robot i's overrides (NaN: none).
    fn of(&self, i: usize) -> RobotOverrides {
        let mass = self.mass.map(|m| m[i]).filter(|m| !m.is_nan());
        let pose = self
            .init_pose
            .map(|p| Vec3::new(p[3 * i], p[3 * i + 1], p[3 * i + 2]))
            .filter(|p| p.iter().all(|x| !x.is_nan()));
        (mass, pose)
    }
}

fn check_len(field: &str, got: usize, want: usize) -> Result<()> {
    if got == want {
        Ok(())
    } else {
        Err(Error::shape(
            field,
            format!("{got} values"),
            format!("{want} values"),
        ))
    }
}

fn new_robot(cfg: &EnvConfig, nominal: &RobotParams, seed: u64) -> Result<Robot> {
    let plant = Plant::new(nominal.clone(), cfg.plant)?;
    let mut robot = Robot {
        lp: ClosedLoop::new(plant, None, cfg.control_dt, cfg.substeps()),
        reference: Reference::Step(Vec3::zeros()),
        rng: ChaCha8Rng::seed_from_u64(seed),
        integral: Vec3::zeros(),
        held: [0.0; MAX_ACTION_DIM],
        base_command: Vec3::zeros(),
        history: Vec::new(),
        last_u: Vec4::zeros(),
        steps: 0,
        recorder: MetricsRecorder::new(0.0, cfg.task.settle_band(), nominal.tau_min),
        finished: None,
        needs_reset: false,
        shadow: None,
    };
    reset_robot(&mut robot, cfg, nominal, (None, None))?;
    attach_shadow(&mut robot, cfg);
    Ok(robot)
}

/// Starts the robot's next episode ([`reset_robot`]) and writes its first observation into
/// `obs`; with `reward_relative_to_base` its shadow starts here as a copy of it.
fn start_episode(
    robot: &mut Robot,
    cfg: &EnvConfig,
    nominal: &RobotParams,
    overrides: RobotOverrides,
    obs: &mut [f32],
) -> Result<Readout> {
    reset_robot(robot, cfg, nominal, overrides)?;
    let now = Readout::of(robot, cfg);
    write_obs(robot, cfg, &now, obs);
    attach_shadow(robot, cfg);
    Ok(now)
}

/// With `reward_relative_to_base`, gives the robot a fresh shadow: a copy of it as it is now.
fn attach_shadow(robot: &mut Robot, cfg: &EnvConfig) {
    robot.shadow = None;
    if cfg.reward_relative_to_base {
        robot.shadow = Some(Box::new(robot.clone()));
    }
}

/// Starts a new episode: draws the true parameters, initial pose and reference from the robot's
/// stream (always the same count of draws, so streams stay aligned across configurations).
fn reset_robot(
    robot: &mut Robot,
    cfg: &EnvConfig,
    nominal: &RobotParams,
    (mass, init_pose): RobotOverrides,
) -> Result<()> {
    let rng = &mut robot.rng;
    let drawn_mass = cfg.mass.sample(rng);
    let mut params = RobotParams {
        mass: mass.unwrap_or(drawn_mass),
        inertia: cfg.inertia.sample(rng),
        viscous_friction: cfg.viscous_friction.sample(rng),
        coulomb_friction: cfg.coulomb_friction.sample(rng),
        cable_stiffness: cfg.cable_stiffness.sample(rng),
        ..nominal.clone()
    };
    for anchor in params.anchors.iter_mut() {
        for k in 0..2 {
            anchor[k] += cfg.anchor_error * rng.random_range(-1.0..=1.0);
        }
    }
    let offset = Vec3::from_fn(|i, _| cfg.init_pose_noise[i] * rng.random_range(-1.0..=1.0));
    let start = init_pose.unwrap_or(offset);
    let imperfections = cfg.imperfections(rng);
    let noise_seed: u64 = rng.random();
    robot.reference = cfg
        .task
        .reference(rng, cfg.random_max_frequency, &cfg.workspace);
    robot.lp.plant = Plant::new(params, cfg.plant)?;
    let law = match cfg.base.law_name() {
        Some(name) => Some(Law::by_name(name)?),
        // No base under a residual action: the action is the whole command.
        None if cfg.plans_tensions() => Some(Law::Zero),
        None => None,
    };
    robot.lp.controller = match law {
        Some(law) => {
            let mut c = BaseController::new(
                law.with_integral_gain(cfg.integral_gain)
                    .with_boundary_layer(cfg.boundary_layer)
                    .with_switching_gain(cfg.switching_gain)
                    .with_sliding_slope(cfg.sliding_slope),
                Plant::new(
                    RobotParams {
                        coulomb_friction: cfg.friction_compensation,
                        ..nominal.clone()
                    },
                    cfg.plant.controller_model(),
                )?,
            );
            c.tension_feedback = (cfg.tension_feedback_gain > 0.0).then(|| {
                TensionFeedback::new(cfg.tension_feedback_gain, cfg.tension_feedback_time)
            });
            c.observer = (cfg.observer_bandwidth > 0.0).then(|| {
                let longest = cfg.observer_max_delay_ticks();
                let mut observer =
                    DisturbanceObserver::new(cfg.observer_bandwidth, cfg.observer_delay_ticks())
                        .with_max_delay_ticks(longest);
                if cfg.observe_delay_evidence {
                    observer = observer.with_evidence(DelayEvidence::new(
                        &DELAY_EVIDENCE_BANDS,
                        DELAY_EVIDENCE_MEMORY,
                        longest,
                    ));
                }
                if cfg.observer_delay_dither > 0.0 {
                    observer = observer.with_identifier(
                        DelayIdentifier::new(
                            cfg.observer_delay_dither,
                            cfg.identified_delay_ticks(),
                            noise_seed,
                        )
                        .with_confidence(cfg.observer_delay_confidence),
                    );
                }
                if cfg.observer_bandwidth_heavy > 0.0 {
                    let (light_mass, heavy_mass) = cfg.observer_schedule_masses;
                    observer = observer.with_schedule(BandwidthSchedule {
                        heavy_bandwidth: cfg.observer_bandwidth_heavy,
                        light_mass,
                        heavy_mass,
                        nominal_mass: c.nominal().mass,
                        gravity: c.nominal().g(),
                    });
                }
                if cfg.observer_mass_adaptation > 0.0 {
                    observer = observer.with_mass_adaptation(MassAdaptation::new(
                        cfg.observer_mass_adaptation,
                        c.nominal().mass,
                        c.nominal().g(),
                        cfg.observer_adapted_mass_min,
                    ));
                }
                observer
            });
            c.observer_ignores_residual = cfg.observer_ignores_residual;
            Some(c)
        }
        None => None,
    };
    robot.lp.restart(
        State::platform(start, Vec3::zeros()),
        imperfections,
        noise_seed,
    );
    robot.lp.hold_in_equilibrium();
    robot.integral = Vec3::zeros();
    robot.held = [0.0; MAX_ACTION_DIM];
    robot.base_command = Vec3::zeros();
    robot.history.clear();
    robot
        .history
        .resize(cfg.history_length * cfg.history_entry_dim(), 0.0);
    robot.steps = 0;
    robot.recorder = MetricsRecorder::new(
        cfg.metrics_window_start,
        cfg.task.settle_band(),
        nominal.tau_min,
    );
    robot.needs_reset = false;
    // Before the first tick the tensions are those the controller would ask for to hold the pose.
    robot.last_u = match &robot.lp.controller {
        Some(c) => {
            let (j, jdx) = c.model.jacobian_terms(&robot.lp.state);
            distribute(c.nominal(), &j, &jdx, &Vec3::zeros(), &Vec3::zeros()).u
        }
        None => Vec4::zeros(),
    };
    Ok(())
}

fn command(cfg: &EnvConfig, action: &[f64; MAX_ACTION_DIM]) -> Command {
    let torques = || Vec4::new(action[0], action[1], action[2], action[3]);
    match cfg.action {
        ActionMode::Residual | ActionMode::ResidualRate => Command {
            residual_acc: Vec3::new(action[0], action[1], action[2])
                .component_mul(&cfg.residual_scale),
            torque: Vec4::zeros(),
            // The fourth entry is the pretension's only with `pretension` (which is 0 otherwise;
            // the entry is then the observer delay's, if any).
            pretension: cfg.pretension * action[3].max(0.0),
            observer_delay_ticks: cfg
                .observer_delay_entry()
                .map(|i| cfg.observer_delay_ticks_for(action[i])),
        },
        ActionMode::ResidualTorque => Command {
            torque: torques() * cfg.residual_torque_scale,
            ..Command::default()
        },
        ActionMode::Torque => Command {
            torque: torques() * cfg.torque_scale,
            ..Command::default()
        },
    }
}

/// A robot's agent step between its command and its readout.
struct Pending {
    /// The clipped action, and what the command is made of (see [`Robot::held`]).
    action: [f64; MAX_ACTION_DIM],
    held: [f64; MAX_ACTION_DIM],
    cmd: Command,
    /// The state, torques and time before the step, which stand in if the step diverges.
    before: State,
    before_u: Vec4,
    before_time: f64,
    /// The tension penalty summed over the ticks so far.
    penalty: f64,
    /// The motor torques' variation `Σ_i |Δu_i|` summed over the ticks so far, N·m.
    torque_variation: f64,
    /// The base law's command summed over the ticks so far.
    law_cmd_sum: Vec3,
    /// Entries into slack so far.
    slack_events: u32,
    /// Physics steps with a slack cable, and physics steps, so far.
    slack_steps: u32,
    physics_steps: u32,
    infeasible: u32,
    /// Whether the robot still ticks: it stops when its state becomes non-finite.
    ticking: bool,
}

/// Zero actions for a group's shadows: the base controller alone (no residual, the observer's
/// own delay, no pretension; in `residual_rate` mode the residual stays at its reset value 0).
const ZERO_ACTIONS: [f32; LANES * MAX_ACTION_DIM] = [0.0; LANES * MAX_ACTION_DIM];

/// [`step_group`]; with `reward_relative_to_base` the robots' shadows step first, and each
/// robot's reward is then less its shadow's.
fn step_with_shadows(
    robots: &mut [Robot],
    cfg: &EnvConfig,
    nominal: &RobotParams,
    actions: &[f32],
    autoreset: Autoreset,
    mut rows: Rows<'_>,
) -> Result<()> {
    if !cfg.reward_relative_to_base {
        return step_group(robots, cfg, nominal, actions, autoreset, rows);
    }
    let base = step_shadows(robots, cfg, nominal, autoreset, rows.obs_dim)?;
    step_group(robots, cfg, nominal, actions, autoreset, rows.reborrow())?;
    for (k, b) in base.iter().enumerate() {
        if let Some(b) = *b {
            rows.reward[k] = reward_f32(f64::from(rows.reward[k]) - f64::from(b));
            rows.info[k * INFO_DIM + INFO_BASE_REWARD] = f64::from(b);
        }
    }
    Ok(())
}

/// Steps the shadows of a group's robots by one agent step with zero actions and returns their
/// rewards, by robot. A shadow does not step when its robot starts a new episode in this step
/// (which gives it a new shadow) or when its own episode has ended (the robot's reward is then
/// its own).
fn step_shadows(
    robots: &mut [Robot],
    cfg: &EnvConfig,
    nominal: &RobotParams,
    autoreset: Autoreset,
    obs_dim: usize,
) -> Result<[Option<f32>; LANES]> {
    let mut owners = [0; LANES];
    let mut shadows = Vec::with_capacity(LANES);
    for (k, robot) in robots.iter_mut().enumerate() {
        let restarting = autoreset == Autoreset::NextStep && robot.needs_reset;
        let live = robot.shadow.as_ref().is_some_and(|s| !s.needs_reset);
        if live && !restarting {
            owners[shadows.len()] = k;
            shadows.push(*robot.shadow.take().expect("a live shadow"));
        }
    }
    let mut base = [None; LANES];
    let m = shadows.len();
    if m == 0 {
        return Ok(base);
    }
    let (mut obs, mut final_obs) = (vec![0.0; m * obs_dim], vec![0.0; m * obs_dim]);
    let mut info = vec![0.0; m * INFO_DIM];
    let (mut reward, mut terminated, mut truncated) =
        ([0.0; LANES], [false; LANES], [false; LANES]);
    let rows = Rows {
        obs_dim,
        obs: &mut obs,
        final_obs: &mut final_obs,
        reward: &mut reward[..m],
        terminated: &mut terminated[..m],
        truncated: &mut truncated[..m],
        info: &mut info,
    };
    let zeros = &ZERO_ACTIONS[..m * cfg.action_dim()];
    let stepped = step_group(&mut shadows, cfg, nominal, zeros, Autoreset::Disabled, rows);
    for (j, mut shadow) in shadows.into_iter().enumerate() {
        shadow.needs_reset = terminated[j] || truncated[j];
        base[owners[j]] = Some(reward[j]);
        robots[owners[j]].shadow = Some(Box::new(shadow));
    }
    stepped.map(|()| base)
}

/// Steps a group of at most [`LANES`] robots by one agent step. Their ticks interleave, which
/// changes nothing (a robot's step depends on its own data alone), so that the exact rigid
/// plants of the robots still ticking can advance together.
fn step_group(
    robots: &mut [Robot],
    cfg: &EnvConfig,
    nominal: &RobotParams,
    actions: &[f32],
    autoreset: Autoreset,
    mut rows: Rows<'_>,
) -> Result<()> {
    let a = cfg.action_dim();
    let mut pending: [Option<Pending>; LANES] = [const { None }; LANES];
    for (k, (robot, act)) in robots.iter_mut().zip(actions.chunks(a)).enumerate() {
        pending[k] = begin_step(robot, cfg, nominal, act, autoreset, rows.row(k))?;
    }
    let tau_min = nominal.tau_min;
    let mut outcomes = [(Evaluation::default(), State::default()); LANES];
    for _ in 0..cfg.ticks_per_step() {
        let mut active = [0; LANES];
        let mut m = 0;
        for (k, p) in pending.iter().enumerate() {
            if p.as_ref().is_some_and(|p| p.ticking) {
                active[m] = k;
                m += 1;
            }
        }
        let active = &active[..m];
        if active.is_empty() {
            break;
        }
        // Two or more exact rigid plants go in lanes; a lone robot or another plant on its own.
        let lanes = active.len() > 1 && robots[active[0]].lp.plant.kind() == PlantKind::Rigid;
        // By lane: entry i is robot `active[i]`'s.
        let mut controls = [Control::default(); LANES];
        let mut geometry: [Option<Geometry>; LANES] = [const { None }; LANES];
        let mut times = [0.0; LANES];
        if lanes {
            let lane = |i: usize| {
                let lp = &robots[active[lane_entry(active, i)]].lp;
                (&lp.plant, &lp.state)
            };
            rigid_geometry_lanes(&[lane(0), lane(1), lane(2), lane(3)], &mut geometry);
        }
        for (i, &k) in active.iter().enumerate() {
            if let Some(p) = &pending[k] {
                let robot = &mut robots[k];
                times[i] = robot.lp.time;
                controls[i] = robot.lp.control(&robot.reference, &p.cmd, &mut geometry[i]);
            }
        }
        if lanes {
            advance_lanes(robots, &controls, &geometry, active, &mut outcomes);
        } else {
            for (i, &k) in active.iter().enumerate() {
                outcomes[i] = robots[k].lp.advance(&controls[i], geometry[i].as_ref());
            }
        }
        for (i, &k) in active.iter().enumerate() {
            if let Some(p) = pending[k].as_mut() {
                let robot = &mut robots[k];
                let (eval, next) = &outcomes[i];
                let tick = robot.lp.finish_tick(&controls[i], eval, *next);
                record_tick(robot, p, cfg, tau_min, times[i], &tick);
            }
        }
    }
    for (k, robot) in robots.iter_mut().enumerate() {
        if let Some(p) = pending[k].take() {
            end_step(robot, cfg, nominal, p, autoreset, rows.row(k))?;
        }
    }
    Ok(())
}

/// The entry of `active` that lane `i` computes: spare lanes repeat the last robot, and their
/// results are dropped.
fn lane_entry(active: &[usize], i: usize) -> usize {
    i.min(active.len() - 1)
}

/// The plant advances of the `active` robots of a group (at least two, with exact rigid plants,
/// whose `geometry` at their states is known) under their `controls`, computed together in
/// lanes into `outcomes`; all three in the order of `active`.
fn advance_lanes(
    robots: &[Robot],
    controls: &[Control; LANES],
    geometry: &[Option<Geometry>; LANES],
    active: &[usize],
    outcomes: &mut [(Evaluation, State); LANES],
) {
    let lane = |i: usize| {
        let i = lane_entry(active, i);
        let lp = &robots[active[i]].lp;
        LaneInput {
            plant: &lp.plant,
            state: &lp.state,
            u: &controls[i].u,
            geometry: geometry[i]
                .as_ref()
                .expect("an exact rigid plant has a geometry"),
        }
    };
    let lp = &robots[active[0]].lp;
    evaluate_and_advance_lanes(
        &[lane(0), lane(1), lane(2), lane(3)],
        lp.control_dt,
        lp.substeps,
        outcomes,
    );
}

/// The start of a robot's agent step: with [`Autoreset::NextStep`] a robot whose episode ended
/// is reset and its row written (`None`: it does not tick); otherwise its command.
fn begin_step(
    robot: &mut Robot,
    cfg: &EnvConfig,
    nominal: &RobotParams,
    act: &[f32],
    autoreset: Autoreset,
    row: Row<'_>,
) -> Result<Option<Pending>> {
    if autoreset == Autoreset::NextStep && robot.needs_reset {
        let now = start_episode(robot, cfg, nominal, (None, None), row.obs)?;
        write_reset_info(robot, &now, row.info);
        *row.reward = 0.0;
        *row.terminated = false;
        *row.truncated = false;
        return Ok(None);
    }
    let mut action = [0.0; MAX_ACTION_DIM];
    for (a, v) in action.iter_mut().zip(act) {
        // NaN maps to 0 so that no input can poison the state (the Python layer rejects NaN).
        *a = if v.is_nan() {
            0.0
        } else {
            f64::from(*v).clamp(-1.0, 1.0)
        };
    }
    let held = match cfg.action {
        ActionMode::ResidualRate => {
            let step = cfg.residual_rate * cfg.agent_dt;
            let mut r = robot.held;
            for (r, a) in r.iter_mut().zip(&action) {
                *r = (*r + step * a).clamp(-1.0, 1.0);
            }
            r
        }
        _ if cfg.action_filter_time > 0.0 => {
            let gain = 1.0 - (-cfg.agent_dt / cfg.action_filter_time).exp();
            let mut r = robot.held;
            for (r, a) in r.iter_mut().zip(&action) {
                *r += gain * (a - *r);
            }
            r
        }
        _ => action,
    };
    Ok(Some(Pending {
        action,
        held,
        cmd: command(cfg, &held),
        before: robot.lp.state,
        before_u: robot.last_u,
        before_time: robot.lp.time,
        penalty: 0.0,
        torque_variation: 0.0,
        law_cmd_sum: Vec3::zeros(),
        slack_events: 0,
        slack_steps: 0,
        physics_steps: 0,
        infeasible: 0,
        ticking: true,
    }))
}

/// Adds a tick that started at time `t` to the robot's metrics and step.
fn record_tick(
    robot: &mut Robot,
    p: &mut Pending,
    cfg: &EnvConfig,
    tau_min: f64,
    t: f64,
    tick: &Tick,
) {
    p.slack_events += robot.recorder.record(t, cfg.control_dt, tick);
    p.slack_steps += tick.slack.slack_steps;
    p.physics_steps += tick.slack.steps;
    p.torque_variation += (tick.u - robot.last_u).abs().sum();
    robot.last_u = tick.u;
    p.law_cmd_sum += tick.law_cmd;
    p.penalty += tick.tension.map(|tau| (tau_min - tau).max(0.0)).sum() / tau_min;
    p.infeasible += u32::from(!tick.feasible);
    p.ticking = robot.lp.state.is_bounded();
}

/// The end of a robot's agent step: reward, flags, observation and info row, and the
/// autoreset.
fn end_step(
    robot: &mut Robot,
    cfg: &EnvConfig,
    nominal: &RobotParams,
    p: Pending,
    autoreset: Autoreset,
    row: Row<'_>,
) -> Result<()> {
    let Pending {
        action,
        held,
        before,
        before_u,
        before_time,
        penalty,
        torque_variation,
        law_cmd_sum,
        slack_events,
        slack_steps,
        physics_steps,
        infeasible,
        ..
    } = p;
    let ticks = cfg.ticks_per_step();
    robot.steps += 1;
    let diverged = !robot.lp.state.is_bounded();
    if diverged {
        // Never hand NaN to the caller: the last bounded state (with its torques and time) stands
        // in for the observation.
        robot.lp.state = before;
        robot.last_u = before_u;
        robot.lp.time = before_time;
    }
    let now = Readout::of(robot, cfg);
    let e = now.reference.pose - robot.lp.state.pose;
    // ż = ẽ − z/T held over the step, integrated exactly (stable for any T, unlike Euler). The
    // integral is an observation, so it integrates the measured error ẽ, not the true one.
    let decay = (-cfg.agent_dt / cfg.integral_time).exp();
    robot.integral =
        robot.integral * decay + now.measured_error() * (cfg.integral_time * (1.0 - decay));
    // In residual_rate mode the action already is the change (per unit of residual_rate);
    // otherwise the command's change is (the action's, when no filter sits between them).
    let smooth: f64 = match cfg.action {
        ActionMode::ResidualRate => action.iter().map(|a| a * a).sum(),
        _ => held
            .iter()
            .zip(&robot.held)
            .map(|(a, b)| (a - b).powi(2))
            .sum(),
    };
    // The pretension entry counts as far as it raises the floor (its positive part): pretension
    // costs energy, which the tracking terms do not see.
    let pretension_use = if cfg.pretension > 0.0 {
        held[3].max(0.0).powi(2)
    } else {
        0.0
    };
    let magnitude: f64 =
        held[..cfg.action.dim()].iter().map(|r| r * r).sum::<f64>() + pretension_use;
    robot.held = held;
    if !diverged {
        robot.base_command = law_cmd_sum / ticks as f64;
    }
    let tracking = if diverged {
        0.0
    } else {
        tracking_reward(cfg, &e)
    };
    // A diverged step's torques are not the plant's, and its penalty P = 4 already says enough.
    // The slack penalty is the share of the step's physics steps with a slack cable (1 for a
    // diverged step).
    let (penalty, chatter, slack_share) = if diverged {
        (4.0, 0.0, 1.0)
    } else {
        (
            penalty / ticks as f64,
            torque_variation / ticks as f64,
            f64::from(slack_steps) / f64::from(physics_steps.max(1)),
        )
    };
    let reward = tracking
        - cfg.tension_weight * penalty
        - cfg.smooth_weight * smooth
        - cfg.chatter_weight * chatter
        - cfg.action_weight * magnitude
        - cfg.slack_weight * slack_share;
    *row.reward = reward_f32(reward);
    let pose = robot.lp.state.pose;
    let w = cfg.workspace;
    let reason = if diverged {
        Reason::NonFinite
    } else if pose.x.abs() > w.x || pose.y.abs() > w.y || pose.z.abs() > w.z {
        Reason::Workspace
    } else if cfg.terminate_on_slack && slack_steps > 0 {
        Reason::Slack
    } else {
        Reason::None
    };
    *row.terminated = reason != Reason::None;
    *row.truncated = !*row.terminated && robot.steps >= cfg.max_steps();
    write_obs(robot, cfg, &now, row.obs);
    let info = row.info;
    write_tension_and_error(robot, &now, info);
    info[INFO_REWARD_TERMS] = tracking;
    info[INFO_REWARD_TERMS + 1] = penalty;
    info[INFO_REWARD_TERMS + 2] = smooth;
    info[INFO_REWARD_TERMS + 3] = chatter;
    info[INFO_REWARD_TERMS + 4] = magnitude;
    info[INFO_REWARD_TERMS + 5] = slack_share;
    info[INFO_REASON] = f64::from(reason as u8);
    info[INFO_SLACK_EVENTS] = f64::from(slack_events);
    info[INFO_SLACK_TIME] = f64::from(slack_steps) * cfg.physics_dt;
    info[INFO_INFEASIBLE_TICKS] = f64::from(infeasible);
    info[INFO_BASE_REWARD] = 0.0;
    if *row.terminated || *row.truncated {
        robot.finished = Some(robot.recorder.finish());
        match autoreset {
            Autoreset::SameStep => {
                row.final_obs.copy_from_slice(row.obs);
                start_episode(robot, cfg, nominal, (None, None), row.obs)?;
            }
            Autoreset::NextStep => robot.needs_reset = true,
            Autoreset::Disabled => {}
        }
    }
    Ok(())
}

/// Room for `n` robots like `first`, or an error naming `num_envs` where the allocator refuses
/// it: an allocation failure would otherwise abort the process (and the Python holding it).
/// Besides the robots themselves, the allocator is asked once (and the block given back) for
/// what their buffers (delay lines, history, shadows) take, measured by `first`'s serialised
/// size, so that a batch refused for them is refused here rather than midway.
fn reserve_robots(n: usize, first: &Robot) -> Result<Vec<Robot>> {
    let inline = std::mem::size_of::<Robot>();
    let buffers = postcard::to_allocvec(first).map_or(0, |bytes| bytes.len());
    let refused = |bytes: f64| {
        let gib = bytes / f64::from(1u32 << 30);
        Error::invalid(
            "num_envs",
            n,
            &format!("fewer robots: the {gib:.1} GiB they take could not be allocated"),
        )
    };
    let total = n as f64 * (inline + buffers) as f64;
    let mut robots = Vec::new();
    robots.try_reserve_exact(n).map_err(|_| refused(total))?;
    let mut probe: Vec<u8> = Vec::new();
    probe
        .try_reserve_exact(n.saturating_mul(buffers))
        .map_err(|_| refused(total))?;
    Ok(robots)
}

/// A reward as the f32 the buffers hold, clamped to f32's finite range (a huge penalty would
/// otherwise round to an infinity).
fn reward_f32(reward: f64) -> f32 {
    let limit = f64::from(f32::MAX);
    reward.clamp(-limit, limit) as f32
}

fn tracking_reward(cfg: &EnvConfig, e: &Vec3) -> f64 {
    let pos2 = e.xy().norm_squared();
    let phi2 = e.z * e.z;
    let narrow = (-pos2 / cfg.sigma_pos.0.powi(2) - phi2 / cfg.sigma_phi.0.powi(2)).exp();
    let wide = (-pos2 / cfg.sigma_pos.1.powi(2) - phi2 / cfg.sigma_phi.1.powi(2)).exp();
    0.5 * (narrow + wide)
}

/// What the observation and the info row both report about a robot's current state, computed
/// once for both: the truth (for info and reward) and the sensors' view of it (for the
/// observation and the error integral).
struct Readout {
    /// The reference at the robot's time.
    reference: RefSample,
    /// The true tensions under the last torques.
    tension: Vec4,
    /// The measured state: delayed by `measurement_delay`, its pose with `pose_noise` and its
    /// velocity with `velocity_noise`.
    measured: State,
    /// The measured tensions, with `tension_noise`.
    measured_tension: Vec4,
}

impl Readout {
    /// Reads `robot`, drawing its sensor noise (none is drawn where `cfg` has none, which keeps
    /// the hot path free of sampling).
    fn of(robot: &mut Robot, cfg: &EnvConfig) -> Self {
        let tension = robot
            .lp
            .plant
            .evaluate(&robot.lp.state, &robot.last_u)
            .tension;
        let rng = &mut robot.rng;
        let mut noisy = |std: f64| {
            if std > 0.0 {
                std * rng.sample::<f64, _>(StandardNormal)
            } else {
                0.0
            }
        };
        let mut measured = robot.lp.delayed_state();
        measured.pose += Vec3::from_fn(|i, _| noisy(cfg.pose_noise[i]));
        measured.vel += Vec3::from_fn(|i, _| noisy(cfg.velocity_noise[i]));
        let measured_tension = tension.map(|t| t + noisy(cfg.tension_noise));
        Readout {
            reference: robot.reference.sample(robot.lp.time),
            tension,
            measured,
            measured_tension,
        }
    }

    /// The tracking error the sensors see, `X_d − X̃`.
    fn measured_error(&self) -> Vec3 {
        self.reference.pose - self.measured.pose
    }
}

fn write_tension_and_error(robot: &Robot, now: &Readout, info: &mut [f64]) {
    let e = now.reference.pose - robot.lp.state.pose;
    info[INFO_TENSION..INFO_TENSION + 4].copy_from_slice(now.tension.as_slice());
    info[INFO_TRACKING_ERROR..INFO_TRACKING_ERROR + 3].copy_from_slice(e.as_slice());
    info[INFO_TIME] = robot.lp.time;
    info[INFO_MASS] = robot.lp.plant.params().mass;
    info[INFO_TORQUE..INFO_TORQUE + 4].copy_from_slice(robot.last_u.as_slice());
    let dt = robot.lp.control_dt;
    info[INFO_OBSERVER_DELAY] = robot
        .lp
        .controller
        .as_ref()
        .and_then(|c| c.observer.as_ref())
        .map_or(0.0, |o| o.delay_ticks as f64 * dt);
    info[INFO_MEASUREMENT_DELAY] = robot.lp.imperfections().delay_ticks as f64 * dt;
}

fn write_reset_info(robot: &Robot, now: &Readout, info: &mut [f64]) {
    info.fill(0.0);
    write_tension_and_error(robot, now, info);
}

/// Observation layout (each block divided by its scale, then clipped to ±[`OBS_BOUND`]):
/// error `X_d − X̃` (/0.01), its rate (/0.1), leaky integral (/0.01), measured pose (/0.5),
/// velocity (/[0.5, 0.5, 1]), reference velocity (same), reference acceleration (/1), measured
/// tensions (τ̃ − 30)/30, previous action, with `observe_base_command` the base law's mean
/// command over the last step (/1), with `observe_delay_evidence` the delay each band's evidence
/// implies less `observer_delay` (/[`DELAY_EVIDENCE_SCALE`]), and the `history_length` entries
/// of [`Robot::history`].
/// The error and previous-action blocks written then join the history, for the robot's next
/// observation.
fn write_obs(robot: &mut Robot, cfg: &EnvConfig, now: &Readout, obs: &mut [f32]) {
    let (r, s) = (&now.reference, &now.measured);
    let e = now.measured_error();
    let edot = r.vel - s.vel;
    let mut k = 0;
    let mut put = |v: f64| {
        // NaN cannot reach the observation: it would poison a learner's statistics for good.
        obs[k] = if v.is_nan() {
            0.0
        } else {
            (v as f32).clamp(-OBS_BOUND, OBS_BOUND)
        };
        k += 1;
    };
    e.iter().for_each(|v| put(v / ERROR_SCALE));
    edot.iter().for_each(|v| put(v / RATE_SCALE));
    robot.integral.iter().for_each(|v| put(v / INTEGRAL_SCALE));
    s.pose.iter().for_each(|v| put(v / POSE_SCALE));
    (0..3).for_each(|i| put(s.vel[i] / VEL_SCALE[i]));
    (0..3).for_each(|i| put(r.vel[i] / VEL_SCALE[i]));
    r.acc.iter().for_each(|v| put(v / ACC_SCALE));
    // Tensions about the middle of the distribution's range, [0, tension_max] onto [-1, 1]
    // (30 N each way for the KNTU robot's 60 N).
    let half_range = 0.5 * cfg.tension_max;
    now.measured_tension
        .iter()
        .for_each(|t| put((t - half_range) / half_range));
    robot.held[..cfg.action_dim()].iter().for_each(|a| put(*a));
    if cfg.observe_base_command {
        robot.base_command.iter().for_each(|v| put(v / ACC_SCALE));
    }
    if cfg.observe_delay_evidence {
        let observer = robot
            .lp
            .controller
            .as_ref()
            .and_then(|c| c.observer.as_ref());
        let implied = observer.into_iter().flat_map(|o| o.delay_evidence());
        // 0 until there is evidence: the observer's own assumption.
        let padded = implied.chain(std::iter::repeat(None));
        for delay in padded.take(DELAY_EVIDENCE_BANDS.len()) {
            put(delay.map_or(0.0, |d| {
                (d * cfg.control_dt - cfg.observer_delay) / DELAY_EVIDENCE_SCALE
            }));
        }
    }
    let tail = OBS_BASE_DIM + cfg.action_dim() + cfg.extra_obs_dim();
    obs[tail..].copy_from_slice(&robot.history);
    let entry = cfg.history_entry_dim();
    if !robot.history.is_empty() {
        robot.history.rotate_left(entry);
        let newest = robot.history.len() - entry;
        robot.history[newest..newest + 3].copy_from_slice(&obs[..3]);
        robot.history[newest + 3..].copy_from_slice(&obs[OBS_BASE_DIM..OBS_BASE_DIM + entry - 3]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::Task;

    /// Once the base controller's own episode has ended early (it left the workspace, went slack
    /// with `terminate_on_slack` or diverged), the shadow stops and the robot's reward is its own.
    #[test]
    fn a_shadow_whose_episode_ended_leaves_the_reward_the_robots_own() {
        let cfg = EnvConfig {
            reward_relative_to_base: true,
            task: Task::Random,
            ..EnvConfig::default()
        };
        let plain_cfg = EnvConfig {
            reward_relative_to_base: false,
            ..cfg.clone()
        };
        let mut batch = Batch::new(cfg, 2, 3, 1).unwrap();
        let mut plain = Batch::new(plain_cfg, 2, 3, 1).unwrap();
        let (mut out, mut own) = (batch.buffers(), plain.buffers());
        let act = [0.1, -0.2, 0.3, 0.1, -0.2, 0.3];
        let mut step = |out: &mut StepBuffers, own: &mut StepBuffers| {
            batch.step_into(&act, Autoreset::SameStep, out).unwrap();
            plain.step_into(&act, Autoreset::SameStep, own).unwrap();
        };
        // Past the first second, when both robots have caught up with the reference.
        for _ in 0..150 {
            step(&mut out, &mut own);
        }
        assert_ne!(out.reward[1], own.reward[1]);
        let ended = batch.robots[1].shadow.as_mut().unwrap();
        ended.needs_reset = true;
        let frozen = ended.lp.time;
        batch
            .step_into(&act, Autoreset::SameStep, &mut out)
            .unwrap();
        plain
            .step_into(&act, Autoreset::SameStep, &mut own)
            .unwrap();
        assert_ne!(out.reward[0], own.reward[0]);
        assert_eq!(out.reward[1], own.reward[1]);
        assert_eq!(out.info[INFO_DIM + INFO_BASE_REWARD], 0.0);
        assert_eq!(batch.robots[1].shadow.as_ref().unwrap().lp.time, frozen);
    }
}
