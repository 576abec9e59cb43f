//! Configuration of the reinforcement-learning environment: task, time structure, action mode,
//! observation, reward, randomization and termination. [`crate::batch::Batch`] steps it.

use crate::closed_loop::{Disturbance, DisturbanceKind, Imperfections, MIN_MASS};
use crate::controller::{check_integral_gain, IntegralGains};
use crate::error::{finite, non_negative, positive, positive_at_most, within, Error, Result};
use crate::experiment::Experiment;
use crate::metrics::SettleBand;
use crate::params::{RobotParams, MAX_MASS};
use crate::plant::{Plant, PlantKind};
use crate::reference::{Reference, Sinusoids, Waypoints};
use crate::Vec3;
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// What the agent's action means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ActionMode {
    /// 3 values scaled by `residual_scale` to a task-space acceleration added to the base
    /// controller's command before tension distribution.
    Residual,
    /// 4 values scaled by `residual_torque_scale` to motor torques added after distribution.
    ResidualTorque,
    /// 4 values scaled by `torque_scale` to motor torques; no base controller.
    Torque,
    /// 3 values: the rate at which the residual of [`ActionMode::Residual`] changes. The residual
    /// r (in units of `residual_scale`, within ±1) starts each episode at 0 and moves by
    /// `residual_rate · agent_dt · a` per step, so a constant load error is cancelled by an
    /// integrator rather than by an exact output of the network, and the residual is smooth.
    ResidualRate,
}

impl ActionMode {
    /// The names users pass.
    pub const NAMES: [&'static str; 4] = ["residual", "residual_torque", "torque", "residual_rate"];

    /// Parses an action mode.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "residual" => Ok(ActionMode::Residual),
            "residual_torque" => Ok(ActionMode::ResidualTorque),
            "torque" => Ok(ActionMode::Torque),
            "residual_rate" => Ok(ActionMode::ResidualRate),
            _ => Err(Error::unknown("action", name, &Self::NAMES)),
        }
    }

    /// The action's length.
    pub fn dim(&self) -> usize {
        match self {
            ActionMode::Residual | ActionMode::ResidualRate => 3,
            ActionMode::ResidualTorque | ActionMode::Torque => 4,
        }
    }
}

/// The reference a robot tracks during an episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Task {
    /// One of the seed's experiments.
    Seed(Experiment),
    /// A random sum of sinusoids per episode inside a safe workspace (for training).
    Random,
    /// User waypoints.
    Custom(Waypoints),
}

impl Task {
    /// The names users pass.
    pub const NAMES: [&'static str; 5] = ["step_x", "step_phi", "circle", "random", "custom"];

    /// The task called `name`; `"custom"` needs `waypoints`.
    pub fn parse(name: &str, waypoints: Option<Waypoints>) -> Result<Self> {
        match (name, waypoints) {
            ("random", None) => Ok(Task::Random),
            ("custom", Some(w)) => Ok(Task::Custom(w)),
            ("custom", None) => Err(Error::invalid(
                "reference",
                "None",
                "an array of rows [t, x, y, phi] (or a CSV path) for task=\"custom\"",
            )),
            (other, None) => Experiment::parse(other)
                .map(Task::Seed)
                .map_err(|_| Error::unknown("task", other, &Self::NAMES)),
            (other, Some(_)) => Err(Error::invalid(
                "reference",
                "an array",
                &format!("None unless task=\"custom\" (task is {other:?})"),
            )),
        }
    }

    /// The reference for a new episode, drawing from `rng` for the random task.
    pub fn reference(&self, rng: &mut impl Rng) -> Reference {
        match self {
            Task::Seed(e) => e.reference(),
            Task::Custom(w) => Reference::Waypoints(w.clone()),
            Task::Random => random_reference(rng),
        }
    }

    /// The settling band used by the episode metrics.
    pub fn settle_band(&self) -> SettleBand {
        match self {
            Task::Seed(e) => e.settle_band(),
            _ => SettleBand {
                pos_band: 0.004,
                phi_band: f64::INFINITY,
            },
        }
    }
}

/// Largest position excursion of the random task's reference, m.
pub const RANDOM_POS_AMPLITUDE: f64 = 0.25;
/// Largest orientation excursion of the random task's reference, rad.
pub const RANDOM_PHI_AMPLITUDE: f64 = 0.15;

/// Three sinusoids per axis with frequencies in [0.05, 0.3] Hz and amplitudes summing to at
/// most [`RANDOM_POS_AMPLITUDE`] (x, y) and [`RANDOM_PHI_AMPLITUDE`] (φ), about an offset within
/// ±2 cm: a reference whose speed (≤ 0.5 m/s) and acceleration (≤ 0.9 m/s²) are like the
/// seed's circle's or gentler, and which stays well inside the wrench-closure workspace.
fn random_reference(rng: &mut impl Rng) -> Reference {
    let mut terms: [Vec<(f64, f64, f64)>; 3] = Default::default();
    for (axis, axis_terms) in terms.iter_mut().enumerate() {
        let budget = if axis == 2 {
            RANDOM_PHI_AMPLITUDE
        } else {
            RANDOM_POS_AMPLITUDE - 0.02
        };
        let weights: [f64; 3] = [rng.random(), rng.random(), rng.random()];
        let scale = rng.random_range(0.3..1.0) * budget / weights.iter().sum::<f64>().max(1e-9);
        for w in weights {
            let freq = rng.random_range(0.05..0.3);
            axis_terms.push((w * scale, 2.0 * PI * freq, rng.random_range(-PI..PI)));
        }
    }
    let offset = Vec3::new(
        rng.random_range(-0.02..0.02),
        rng.random_range(-0.02..0.02),
        0.0,
    );
    Reference::Sinusoids(Sinusoids { offset, terms })
}

/// The base controller under the agent's action.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum BaseKind {
    /// Boundary-layer SMC (the default).
    Smc,
    /// The seed's pure-sign SMC.
    SmcSign,
    /// The robust PID.
    Pid,
    /// Boundary-layer SMC with an integral term in the sliding surface.
    SmcIntegral,
    /// No base controller (only with `action="torque"` or `"residual_torque"`).
    None,
}

impl BaseKind {
    /// The names users pass.
    pub const NAMES: [&'static str; 5] = ["smc", "smc_sign", "pid", "smc_integral", "none"];

    /// Parses a base controller name.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "smc" => Ok(BaseKind::Smc),
            "smc_sign" => Ok(BaseKind::SmcSign),
            "pid" => Ok(BaseKind::Pid),
            "smc_integral" => Ok(BaseKind::SmcIntegral),
            "none" => Ok(BaseKind::None),
            _ => Err(Error::unknown("base", name, &Self::NAMES)),
        }
    }

    /// The controller law's name, or `None`.
    pub fn law_name(&self) -> Option<&'static str> {
        match self {
            BaseKind::Smc => Some("smc"),
            BaseKind::SmcSign => Some("smc_sign"),
            BaseKind::Pid => Some("pid"),
            BaseKind::SmcIntegral => Some("smc_integral"),
            BaseKind::None => None,
        }
    }
}

/// A closed interval `[lo, hi]` sampled uniformly (a point when `lo == hi`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Range {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Range {
    /// The single value `v`.
    pub fn point(v: f64) -> Self {
        Range { lo: v, hi: v }
    }

    /// Draws a value. A point range still consumes one draw, so that a robot's stream stays
    /// aligned whatever the ranges are.
    pub fn sample(&self, rng: &mut impl Rng) -> f64 {
        let u: f64 = rng.random();
        self.lo + (self.hi - self.lo) * u
    }

    fn validate(&self, field: &str, check: fn(&str, f64) -> Result<f64>) -> Result<()> {
        check(field, self.lo)?;
        check(field, self.hi)?;
        if self.hi < self.lo {
            return Err(Error::invalid(
                field,
                format!("({}, {})", self.lo, self.hi),
                "lo <= hi",
            ));
        }
        Ok(())
    }
}

/// Every setting of the environment. Field docs give meaning, unit and default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnvConfig {
    /// The reference to track. Default the seed's circle.
    pub task: Task,
    /// Cable model of the plant (and of the controller's model). Default rigid.
    pub plant: PlantKind,
    /// Base controller. Default boundary-layer SMC.
    pub base: BaseKind,
    /// Integral gain `Λ_I` of the `smc_integral` base ([`IntegralGains::ki`]), 1/s², for x, y
    /// and φ; each in [0, 1e4]. Default `[40, 40, 40]`; the other bases ignore it.
    pub integral_gain: Vec3,
    /// Action mode. Default residual.
    pub action: ActionMode,
    /// Agent step, s. Default 0.01.
    pub agent_dt: f64,
    /// Base controller period, s. Default 0.001 (1 kHz); must divide `agent_dt`.
    pub control_dt: f64,
    /// RK4 step, s. Default 0.0005 (2 kHz); must divide `control_dt`.
    pub physics_dt: f64,
    /// Episode length, s (truncation). Default 10.
    pub episode_time: f64,
    /// Residual acceleration per unit action, m/s², m/s², rad/s². Default `[5, 5, 5]`: cancelling
    /// the ±1 kg load error needs `Δm g / M̂_eff ≈ 3.3 m/s²` in y.
    pub residual_scale: Vec3,
    /// `residual_rate` mode: how fast the residual may move, in full scales (`residual_scale`)
    /// per second at |a| = 1, 1/s. Default 5 (full scale in 0.2 s).
    pub residual_rate: f64,
    /// Time constant of a first-order low-pass filter between the action and the command, s:
    /// each step the command moves `1 − exp(−agent_dt/T)` of the way to the (clipped) action, the
    /// exact response of `ṙ = (a − r)/T` to an action held over the step, so a policy's jitter
    /// reaches the motors attenuated. Default 0: the command is the action. Not with
    /// `residual_rate` mode, whose command already integrates the action.
    pub action_filter_time: f64,
    /// Residual motor torque per unit action, N·m. Default 0.2.
    pub residual_torque_scale: f64,
    /// Motor torque per unit action in torque mode, N·m. Default 2.1 (`r τ_max`).
    pub torque_scale: f64,
    /// True platform mass, sampled per episode, kg. Default 2.5 (a point).
    pub mass: Range,
    /// True platform inertia, sampled per episode, kg·m². Default 0.05.
    pub inertia: Range,
    /// True viscous motor friction, sampled per episode, N·m·s/rad. Default 0.
    pub viscous_friction: Range,
    /// Half-widths of the uniform initial pose offset from home, m, m, rad. Default 0.
    pub init_pose_noise: Vec3,
    /// Standard deviation of the observed pose's noise, m, m, rad. Default 0.
    pub pose_noise: Vec3,
    /// Standard deviation of the observed tensions' noise, N. Default 0.
    pub tension_noise: f64,
    /// Time constant of the leaky error integral in the observation, s. Default 1.
    pub integral_time: f64,
    /// Narrow and wide position widths of the tracking reward, m. Default (0.001, 0.01).
    pub sigma_pos: (f64, f64),
    /// Narrow and wide orientation widths of the tracking reward, rad. Default (0.002, 0.02).
    pub sigma_phi: (f64, f64),
    /// Weight of the tension-floor penalty `Σ relu(τ_min − τ_i)/τ_min`. Default 1.
    pub tension_weight: f64,
    /// Weight of the action-smoothness penalty `|a − a_prev|²` (with `action_filter_time`, the
    /// change of the filtered command). Default 0.01.
    pub smooth_weight: f64,
    /// Weight of the chattering penalty: the mean over the step's control ticks of the motor
    /// torques' variation `Σ_i |u_i(t) − u_i(t − Δt)|`, N·m per tick (MODEL.md §10's
    /// `chattering`, over one agent step). Default 0.
    pub chatter_weight: f64,
    /// Weight of the action-magnitude penalty `|r|²`, `r` the command in force per unit action
    /// (the action; with `residual_rate` the integrated residual; with `action_filter_time` the
    /// filtered command): it keeps a residual at zero where correcting the base does not pay.
    /// Default 0.
    pub action_weight: f64,
    /// Weight of the slack penalty: the share of the agent step's physics steps with any cable
    /// slack (`τ_i ≤ 0`, MODEL.md §10), 1 for a step that diverged. Default 0.
    pub slack_weight: f64,
    /// The base controller's planning floor `τ_min` (MODEL.md §7), N, in (0, 60): the tension
    /// the distribution puts the slackest cable at. Also the floor of the tension penalty and of
    /// `slack_fraction`. Default 5.
    pub tension_min: f64,
    /// Pretension action, N: with a value > 0 the action gets one more entry `a_p`, and the base
    /// controller's planning floor is raised by `pretension · max(a_p, 0)` at that step (more
    /// internal tension along the null space; `a_p ≤ 0` adds none). For `action="residual"` or
    /// `"residual_rate"` (whose rate then moves `a_p` too); `tension_min + pretension` at most
    /// 60 N. Default 0 (no entry).
    pub pretension: f64,
    /// Gain of the base controller's tension feedback on its planning floor, 1/s (see
    /// [`crate::controller::TensionFeedback`]); 0 turns it off. Default 0.
    pub tension_feedback_gain: f64,
    /// Decay time of the tension feedback's floor raise, s. Default 0.5.
    pub tension_feedback_time: f64,
    /// End the episode when any cable goes slack (`τ_i ≤ 0` at a physics step). Default false.
    pub terminate_on_slack: bool,
    /// Append the base controller's own task-space acceleration command (its law's output
    /// before the residual), averaged over the agent step's control ticks, m/s², m/s², rad/s²,
    /// to the observation, after the previous action: a residual policy then sees what the base
    /// is doing, the load error its switching term is cancelling included. Needs a base
    /// controller. Default false.
    pub observe_base_command: bool,
    /// Workspace half-widths `|x|, |y|, |φ|` beyond which the episode ends, m, m, rad.
    /// Default `[0.6, 0.7, 0.6]`.
    pub workspace: Vec3,
    /// Start of the episode metrics' tracking window, s. Default 1.
    pub metrics_window_start: f64,
    /// Elastic plant: cable axial stiffness EA, sampled per episode, N. Default 1e5.
    pub cable_stiffness: Range,
    /// Elastic plant: cable damping, N·s/m. Default 50.
    pub cable_damping: f64,
    /// True Coulomb motor friction, sampled per episode, N·m. Default 0.
    pub coulomb_friction: Range,
    /// Half-width of the uniform error of each anchor coordinate of the true plant (the
    /// controller keeps the nominal anchors), m. Default 0; at most 0.05.
    pub anchor_error: f64,
    /// Measurement delay of the controller and the observation, sampled per episode and rounded
    /// to control ticks, s. Default 0; at most 0.05.
    pub measurement_delay: Range,
    /// Largest motor torque magnitude, N·m. Default unlimited.
    pub torque_limit: f64,
    /// Largest motor torque rate, N·m/s. Default unlimited.
    pub torque_rate_limit: f64,
    /// Time profile of the external disturbance wrench. Default none.
    pub disturbance: DisturbanceKind,
    /// Amplitude of the disturbance wrench `(F_x, F_y, M_z)`, N, N, N·m. Default 0.
    pub disturbance_wrench: Vec3,
    /// Start of the disturbance, sampled per episode, s. Default 1.
    pub disturbance_time: Range,
    /// Length of an impulse disturbance, s. Default 0.1.
    pub disturbance_duration: f64,
    /// Frequency of a sinusoidal disturbance, Hz. Default 1.
    pub disturbance_frequency: f64,
    /// Change of the true mass during the episode (a payload picked up > 0 or dropped < 0),
    /// sampled per episode, kg. Default 0 (none).
    pub payload_change: Range,
    /// Time of the payload change, sampled per episode, s. Default (2, 8).
    pub payload_time: Range,
}

impl Default for EnvConfig {
    fn default() -> Self {
        EnvConfig {
            task: Task::Seed(Experiment::Circle),
            plant: PlantKind::Rigid,
            base: BaseKind::Smc,
            integral_gain: IntegralGains::default().ki,
            action: ActionMode::Residual,
            agent_dt: 0.01,
            control_dt: 0.001,
            physics_dt: 0.0005,
            episode_time: 10.0,
            residual_scale: Vec3::repeat(5.0),
            residual_rate: 5.0,
            action_filter_time: 0.0,
            residual_torque_scale: 0.2,
            torque_scale: 2.1,
            mass: Range::point(2.5),
            inertia: Range::point(0.05),
            viscous_friction: Range::point(0.0),
            init_pose_noise: Vec3::zeros(),
            pose_noise: Vec3::zeros(),
            tension_noise: 0.0,
            integral_time: 1.0,
            sigma_pos: (0.001, 0.01),
            sigma_phi: (0.002, 0.02),
            tension_weight: 1.0,
            smooth_weight: 0.01,
            chatter_weight: 0.0,
            action_weight: 0.0,
            slack_weight: 0.0,
            tension_min: 5.0,
            pretension: 0.0,
            tension_feedback_gain: 0.0,
            tension_feedback_time: 0.5,
            terminate_on_slack: false,
            observe_base_command: false,
            workspace: Vec3::new(0.6, 0.7, 0.6),
            metrics_window_start: 1.0,
            cable_stiffness: Range::point(1e5),
            cable_damping: 50.0,
            coulomb_friction: Range::point(0.0),
            anchor_error: 0.0,
            measurement_delay: Range::point(0.0),
            torque_limit: f64::INFINITY,
            torque_rate_limit: f64::INFINITY,
            disturbance: DisturbanceKind::None,
            disturbance_wrench: Vec3::zeros(),
            disturbance_time: Range::point(1.0),
            disturbance_duration: 0.1,
            disturbance_frequency: 1.0,
            payload_change: Range::point(0.0),
            payload_time: Range { lo: 2.0, hi: 8.0 },
        }
    }
}

/// Whether `big` is a whole multiple of `small` (to 1e-9 relative).
fn ratio(big: f64, small: f64) -> Option<usize> {
    let n = (big / small).round();
    ((n >= 1.0) && ((n * small - big).abs() <= 1e-9 * big)).then_some(n as usize)
}

impl EnvConfig {
    /// Checks every field; the error names the first invalid one.
    pub fn validate(&self) -> Result<()> {
        // Bounds far beyond any use, which keep buffers (the delay line) and every product in
        // the dynamics finite; the fuzzers found overflows and huge allocations past them.
        within("agent_dt", self.agent_dt, 1e-4, 1.0)?;
        within("control_dt", self.control_dt, 1e-5, 0.1)?;
        within("physics_dt", self.physics_dt, 1e-6, 0.005)?;
        if ratio(self.agent_dt, self.control_dt).is_none() {
            return Err(Error::invalid(
                "control_dt",
                self.control_dt,
                "a divisor of agent_dt",
            ));
        }
        if ratio(self.control_dt, self.physics_dt).is_none() {
            return Err(Error::invalid(
                "physics_dt",
                self.physics_dt,
                "a divisor of control_dt",
            ));
        }
        positive_at_most("episode_time", self.episode_time, 1e6)?;
        if self.episode_time < self.agent_dt {
            return Err(Error::invalid(
                "episode_time",
                self.episode_time,
                "at least agent_dt",
            ));
        }
        for v in self.residual_scale.iter() {
            non_negative("residual_scale", *v)?;
        }
        check_integral_gain(&self.integral_gain)?;
        within("residual_rate", self.residual_rate, 0.0, 1e4)?;
        within("action_filter_time", self.action_filter_time, 0.0, 1e3)?;
        if self.action_filter_time > 0.0 && self.action == ActionMode::ResidualRate {
            return Err(Error::invalid(
                "action_filter_time",
                self.action_filter_time,
                "0 with action=\"residual_rate\" (its command already integrates the action)",
            ));
        }
        non_negative("residual_torque_scale", self.residual_torque_scale)?;
        non_negative("torque_scale", self.torque_scale)?;
        self.mass
            .validate("mass_range", |f, v| positive_at_most(f, v, MAX_MASS))?;
        self.inertia
            .validate("inertia_range", |f, v| positive_at_most(f, v, 100.0))?;
        self.viscous_friction
            .validate("friction_range", |f, v| within(f, v, 0.0, 10.0))?;
        for v in self.init_pose_noise.iter() {
            non_negative("init_pose_noise", *v)?;
        }
        if self.init_pose_noise.x > 0.3
            || self.init_pose_noise.y > 0.3
            || self.init_pose_noise.z > 0.3
        {
            return Err(Error::invalid(
                "init_pose_noise",
                format!("{:?}", self.init_pose_noise.as_slice()),
                "half-widths <= 0.3",
            ));
        }
        for v in self.pose_noise.iter() {
            within("pose_noise", *v, 0.0, 1.0)?;
        }
        within("tension_noise", self.tension_noise, 0.0, 1e3)?;
        within("integral_time", self.integral_time, 1e-3, 1e3)?;
        for (name, (a, b)) in [("sigma_pos", self.sigma_pos), ("sigma_phi", self.sigma_phi)] {
            positive_at_most(name, a, 10.0)?;
            positive_at_most(name, b, 10.0)?;
        }
        within("tension_weight", self.tension_weight, 0.0, 1e6)?;
        within("smooth_weight", self.smooth_weight, 0.0, 1e6)?;
        within("chatter_weight", self.chatter_weight, 0.0, 1e6)?;
        within("action_weight", self.action_weight, 0.0, 1e6)?;
        within("slack_weight", self.slack_weight, 0.0, 1e6)?;
        let tau_max = RobotParams::default().tau_max;
        if !(self.tension_min > 0.0 && self.tension_min < tau_max) {
            return Err(Error::invalid(
                "tension_min",
                self.tension_min,
                &format!("a floor in (0, {tau_max}) N"),
            ));
        }
        within(
            "pretension",
            self.pretension,
            0.0,
            tau_max - self.tension_min,
        )?;
        if self.pretension > 0.0
            && !matches!(self.action, ActionMode::Residual | ActionMode::ResidualRate)
        {
            return Err(Error::invalid(
                "pretension",
                self.pretension,
                "0 unless action is \"residual\" or \"residual_rate\"",
            ));
        }
        within(
            "tension_feedback_gain",
            self.tension_feedback_gain,
            0.0,
            1e4,
        )?;
        positive_at_most("tension_feedback_time", self.tension_feedback_time, 1e3)?;
        if self.tension_feedback_gain > 0.0 && self.base == BaseKind::None {
            return Err(Error::invalid(
                "tension_feedback_gain",
                self.tension_feedback_gain,
                "0 with base=\"none\" (no controller plans tensions)",
            ));
        }
        for v in self.workspace.iter() {
            positive("workspace", *v)?;
        }
        finite("metrics_window_start", self.metrics_window_start)?;
        self.cable_stiffness
            .validate("cable_stiffness", |f, v| within(f, v, 1e2, 1e10))?;
        within("cable_damping", self.cable_damping, 0.0, 1e6)?;
        self.coulomb_friction
            .validate("coulomb_friction", |f, v| within(f, v, 0.0, 10.0))?;
        non_negative("anchor_error", self.anchor_error)?;
        if self.anchor_error > 0.05 {
            return Err(Error::invalid(
                "anchor_error",
                self.anchor_error,
                "a half-width <= 0.05 m",
            ));
        }
        self.measurement_delay
            .validate("measurement_delay", non_negative)?;
        if self.measurement_delay.hi > 0.05 {
            return Err(Error::invalid(
                "measurement_delay",
                self.measurement_delay.hi,
                "a delay <= 0.05 s",
            ));
        }
        for (name, v) in [
            ("torque_limit", self.torque_limit),
            ("torque_rate_limit", self.torque_rate_limit),
        ] {
            if v.is_nan() || v <= 0.0 {
                return Err(Error::invalid(name, v, "a number > 0 (inf: unlimited)"));
            }
        }
        for v in self.disturbance_wrench.iter() {
            within("disturbance_wrench", *v, -1e4, 1e4)?;
        }
        self.disturbance_time
            .validate("disturbance_time", |f, v| within(f, v, 0.0, 1e6))?;
        positive_at_most("disturbance_duration", self.disturbance_duration, 1e6)?;
        positive_at_most("disturbance_frequency", self.disturbance_frequency, 1e3)?;
        self.payload_change
            .validate("payload_change", |f, v| within(f, v, -MAX_MASS, MAX_MASS))?;
        self.payload_time
            .validate("payload_time", |f, v| within(f, v, 0.0, 1e6))?;
        if self.mass.hi + self.payload_change.hi > MAX_MASS {
            return Err(Error::invalid(
                "payload_change",
                self.payload_change.hi,
                &format!("a change that leaves the heaviest mass_range at most {MAX_MASS} kg"),
            ));
        }
        if self.mass.lo + self.payload_change.lo < MIN_MASS {
            return Err(Error::invalid(
                "payload_change",
                self.payload_change.lo,
                &format!("a change that leaves at least {MIN_MASS} kg of the lightest mass_range"),
            ));
        }
        if self.plant == PlantKind::Elastic {
            let limit = self.nominal_plant()?.max_stable_step();
            if self.physics_dt > limit {
                return Err(Error::invalid(
                    "physics_dt",
                    self.physics_dt,
                    &format!("a step <= {limit:.2e} s, the stable limit of the elastic plant's stiffest mode"),
                ));
            }
        }
        if self.observe_base_command && self.base == BaseKind::None {
            return Err(Error::invalid(
                "observe_base_command",
                true,
                "false with base=\"none\" (there is no base command to observe)",
            ));
        }
        match (self.base, self.action) {
            (BaseKind::None, ActionMode::Residual | ActionMode::ResidualRate) => Err(Error::invalid(
                "base",
                "\"none\"",
                "a controller (\"smc\", \"smc_sign\", \"pid\", \"smc_integral\") for a residual action",
            )),
            (b, ActionMode::Torque) if b != BaseKind::None => Err(Error::invalid(
                "base",
                format!("{:?}", b.law_name().unwrap_or("none")),
                "\"none\" for action=\"torque\" (the action is the whole command)",
            )),
            _ => Ok(()),
        }
    }

    /// The nominal robot parameters with this configuration's cable properties.
    pub fn nominal_params(&self) -> RobotParams {
        RobotParams {
            cable_stiffness: 0.5 * (self.cable_stiffness.lo + self.cable_stiffness.hi),
            cable_damping: self.cable_damping,
            tau_min: self.tension_min,
            ..RobotParams::default()
        }
    }

    fn nominal_plant(&self) -> Result<Plant> {
        // The stiffest cable the episodes can draw sets the stable step.
        let params = RobotParams {
            cable_stiffness: self.cable_stiffness.hi,
            ..self.nominal_params()
        };
        Plant::new(params, self.plant)
    }

    /// The imperfections of one episode, drawn from `rng` (always the same count of draws).
    pub fn imperfections(&self, rng: &mut impl Rng) -> Imperfections {
        let delay = self.measurement_delay.sample(rng);
        let start = self.disturbance_time.sample(rng);
        let (delta, when) = (
            self.payload_change.sample(rng),
            self.payload_time.sample(rng),
        );
        Imperfections {
            torque_limit: self.torque_limit,
            torque_rate_limit: self.torque_rate_limit,
            delay_ticks: (delay / self.control_dt).round() as usize,
            pose_noise: self.pose_noise,
            disturbance: Disturbance {
                kind: self.disturbance,
                wrench: self.disturbance_wrench,
                start,
                duration: self.disturbance_duration,
                frequency: self.disturbance_frequency,
            },
            payload_change: (delta != 0.0).then_some((when, delta)),
        }
    }

    /// Control ticks per agent step.
    pub fn ticks_per_step(&self) -> usize {
        ratio(self.agent_dt, self.control_dt).unwrap_or(1)
    }

    /// RK4 substeps per control tick.
    pub fn substeps(&self) -> usize {
        ratio(self.control_dt, self.physics_dt).unwrap_or(1)
    }

    /// Agent steps per episode.
    pub fn max_steps(&self) -> usize {
        (self.episode_time / self.agent_dt).round().max(1.0) as usize
    }

    /// Length of the action: the action mode's, plus one entry with `pretension`.
    pub fn action_dim(&self) -> usize {
        self.action.dim() + usize::from(self.pretension > 0.0)
    }

    /// Length of the observation vector.
    pub fn obs_dim(&self) -> usize {
        OBS_BASE_DIM + self.action_dim() + if self.observe_base_command { 3 } else { 0 }
    }
}

/// Observation entries before the previous action: error, its rate and leaky integral, pose,
/// velocity, reference velocity and acceleration (3 each), then the 4 tensions.
pub const OBS_BASE_DIM: usize = 7 * 3 + 4;

/// Every observation entry is clipped to `±OBS_BOUND` (the observation space's bounds).
pub const OBS_BOUND: f32 = 50.0;
