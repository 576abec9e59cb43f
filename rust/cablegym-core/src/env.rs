//! Configuration of the reinforcement-learning environment: task, time structure, action mode,
//! observation, reward, randomization and termination. [`crate::batch::Batch`] steps it.

use crate::closed_loop::{Disturbance, DisturbanceKind, Imperfections, MIN_MASS};
use crate::controller::{IntegralGains, SmcGains};
use crate::error::{within, Error, Result};
use crate::experiment::Experiment;
use crate::kinematics::Kinematics;
use crate::metrics::SettleBand;
use crate::observer::ADAPTED_MASS_MAX_SHARE;
use crate::options::{env_options, Bounds, Kind};
use crate::params::{RobotParams, KNTU_ANCHORS, KNTU_ATTACHMENTS, MAX_COORDINATE, MAX_MASS};
use crate::plant::{Plant, PlantKind, MAX_OMEGA_STEP};
use crate::reference::{Reference, Sinusoids, Waypoints};
use crate::tension;
use crate::{Vec2, Vec3};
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

    /// The reference for a new episode, drawing from `rng` for the random task, whose
    /// sinusoids' frequencies lie below `random_max_frequency`, Hz (the env's range is
    /// (0.05, 2]; at or below [`RANDOM_MIN_FREQUENCY`] every sinusoid is at that frequency),
    /// and whose excursions fit the `workspace` half-widths (m, m, rad; at most
    /// [`RANDOM_WORKSPACE_SHARE`] of each, and [`RANDOM_POS_AMPLITUDE`],
    /// [`RANDOM_PHI_AMPLITUDE`]).
    pub fn reference(
        &self,
        rng: &mut impl Rng,
        random_max_frequency: f64,
        workspace: &Vec3,
    ) -> Reference {
        match self {
            Task::Seed(e) => e.reference(),
            Task::Custom(w) => Reference::Waypoints(w.clone()),
            Task::Random => random_reference(rng, random_max_frequency, workspace),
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

/// The lowest frequency of the random task's sinusoids, Hz.
pub const RANDOM_MIN_FREQUENCY: f64 = 0.05;

/// The largest share of the `workspace` half-width the random task's reference reaches on each
/// axis: on a frame smaller than the KNTU robot's, the references shrink with the box the user
/// sets rather than leave it. The default workspace (0.6, 0.7, 0.6) allows more than
/// [`RANDOM_POS_AMPLITUDE`] and [`RANDOM_PHI_AMPLITUDE`], so its references are those caps.
pub const RANDOM_WORKSPACE_SHARE: f64 = 0.5;

/// The random task's offset's share of its position excursion (±2 cm of 0.25 m).
const RANDOM_OFFSET_SHARE: f64 = 0.08;

/// Three sinusoids per axis with frequencies in [[`RANDOM_MIN_FREQUENCY`], `max_frequency`) Hz
/// about an offset, their excursion (the amplitudes and the offset) at most
/// [`RANDOM_POS_AMPLITUDE`] (x, y) and [`RANDOM_PHI_AMPLITUDE`] (φ), and at most
/// [`RANDOM_WORKSPACE_SHARE`] of `workspace`'s half-widths; the offset is within 8 % of the
/// position excursion (±2 cm at the default workspace). At the default 0.3 Hz a reference whose
/// speed (≤ 0.5 m/s) and acceleration (≤ 0.9 m/s²) are like the seed's circle's or gentler, and
/// which stays well inside the KNTU robot's wrench-closure workspace; speed grows with the
/// frequency and acceleration with its square.
fn random_reference(rng: &mut impl Rng, max_frequency: f64, workspace: &Vec3) -> Reference {
    let reach = |cap: f64, half_width: f64| cap.min(RANDOM_WORKSPACE_SHARE * half_width);
    let (reach_x, reach_y) = (
        reach(RANDOM_POS_AMPLITUDE, workspace.x),
        reach(RANDOM_POS_AMPLITUDE, workspace.y),
    );
    // A range of positive width for any positive workspace (an empty one would panic).
    let offset_of = |reach: f64| (RANDOM_OFFSET_SHARE * reach).max(f64::MIN_POSITIVE);
    let (offset_x, offset_y) = (offset_of(reach_x), offset_of(reach_y));
    let mut terms: [Vec<(f64, f64, f64)>; 3] = Default::default();
    for (axis, axis_terms) in terms.iter_mut().enumerate() {
        let budget = match axis {
            0 => reach_x - offset_x,
            1 => reach_y - offset_y,
            _ => reach(RANDOM_PHI_AMPLITUDE, workspace.z),
        };
        let weights: [f64; 3] = [rng.random(), rng.random(), rng.random()];
        let scale = rng.random_range(0.3..1.0) * budget / weights.iter().sum::<f64>().max(1e-9);
        for w in weights {
            // A range of positive width for any max_frequency (an empty one would panic); the
            // env's, above RANDOM_MIN_FREQUENCY, are drawn from as they are.
            let top = max_frequency.max(RANDOM_MIN_FREQUENCY * (1.0 + f64::EPSILON));
            let freq = rng.random_range(RANDOM_MIN_FREQUENCY..top);
            axis_terms.push((w * scale, 2.0 * PI * freq, rng.random_range(-PI..PI)));
        }
    }
    let offset = Vec3::new(
        rng.random_range(-offset_x..offset_x),
        rng.random_range(-offset_y..offset_y),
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
    /// No base controller: with `action="torque"` or `"residual_torque"` the action is the
    /// torques; with `"residual"` or `"residual_rate"` it is the whole task-space command, which
    /// the tension distribution realises (a user's own controller).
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

    /// The base an action takes when none is given: none for `"torque"` (its only valid one),
    /// boundary-layer SMC for the others.
    pub fn for_action(action: ActionMode) -> Self {
        match action {
            ActionMode::Torque => BaseKind::None,
            _ => BaseKind::Smc,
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
}

/// `Ok` when the planning floor `tension_min` lies below the ceiling `tension_max` (N), else an
/// error naming the floor, or the ceiling where `blame_ceiling` (the one the caller set).
fn floor_below_ceiling(tension_min: f64, tension_max: f64, blame_ceiling: bool) -> Result<()> {
    if tension_min < tension_max {
        return Ok(());
    }
    Err(if blame_ceiling {
        Error::invalid(
            "tension_max",
            tension_max,
            &format!("a ceiling above tension_min = {tension_min} N"),
        )
    } else {
        Error::invalid(
            "tension_min",
            tension_min,
            &format!("a floor below tension_max = {tension_max} N"),
        )
    })
}

/// The narrowest width of the tracking reward, m or rad (`sigma_pos`, `sigma_phi`): a width
/// whose square underflows to 0 (below about 1e-162) made a zero error's reward 0/0, NaN.
const MIN_REWARD_WIDTH: f64 = 1e-6;
/// The smallest planning floor `tension_min`, N: P divides by it, and a subnormal floor made a
/// slack tick's penalty infinite (a NaN reward under a zero weight; found by the fuzzer).
pub const MIN_TENSION_MIN: f64 = 1e-3;
/// The KNTU robot's largest cable tension τ_max, N: `tension_max`'s default (the tension
/// distribution's upper bound, [`RobotParams::tau_max`]).
pub const TAU_MAX: f64 = 60.0;
/// The largest `tension_max`, N: far beyond any cable robot, so that every product stays finite.
const MAX_TENSION_MAX: f64 = 1e6;

// The option table. Each entry: the Python keyword (`=> field: type = default` where EnvConfig
// holds it as a field), its kind, unit, the valid range of each of its numbers, whether it is
// drawn per episode, whether its default is "none given" (Python's None), and one line of doc.
// Constraints between options are checked by `EnvConfig::validate` and stated in the doc lines.
env_options! {
    "task" => task: Task = Task::Seed(Experiment::Circle); {
        kind: Kind::Choice(&Task::NAMES), unit: "", bounds: None,
        per_episode: false, none_default: false,
        doc: "the reference: `\"step_x\"`, `\"step_phi\"`, `\"circle\"`, `\"random\"` (new random sinusoids each episode) or `\"custom\"` (`reference`)",
    }
    "reference" {
        kind: Kind::Rows, unit: "s, m, m, rad", bounds: None,
        per_episode: false, none_default: true,
        doc: "rows `[t, x, y, phi]`, an array or a CSV with header `t,x,y,phi`, interpolated by quintic Hermite segments, each waypoint inside `workspace`; only for `task=\"custom\"`",
    }
    "random_max_frequency" => random_max_frequency: f64 = 0.3; {
        kind: Kind::Number, unit: "Hz", bounds: Some(Bounds::left_open(RANDOM_MIN_FREQUENCY, 2.0)),
        per_episode: false, none_default: false,
        doc: "`task=\"random\"`: the highest frequency of the reference's sinusoids (three per axis, each drawn from 0.05 Hz up to it; their amplitudes do not depend on it): at the default the reference moves at up to 0.5 m/s and 0.9 m/s²; its speed grows in proportion to this, its acceleration with the square",
    }
    "plant" => plant: PlantKind = PlantKind::Rigid; {
        kind: Kind::Choice(&PlantKind::NAMES), unit: "", bounds: None,
        per_episode: false, none_default: false,
        doc: "`\"rigid\"` (exact J(X)), `\"paper\"` (the seed's constant J) or `\"elastic\"` (spring–damper cables that really go slack; the base controller still models rigid cables)",
    }
    "gravity" => gravity: bool = true; {
        kind: Kind::Bool, unit: "", bounds: None,
        per_episode: false, none_default: false,
        doc: "whether gravity (9.8 m/s²) acts along −y, as in the seed's vertical plane; `False` is the horizontal-table variant (MODEL.md §1), for the plant and the controllers' model alike",
    }
    "anchors" => anchors: [Vec2; 4] = KNTU_ANCHORS.map(|a| Vec2::new(a[0], a[1])); {
        kind: Kind::Points, unit: "m", bounds: Some(Bounds::closed(-MAX_COORDINATE, MAX_COORDINATE)),
        per_episode: false, none_default: false,
        doc: "the frame's cable anchors A_i, four points (x, y) in the world frame, one per cable (the default is the KNTU robot's, MODEL.md §2: upper left, upper right, lower left, lower right), for the plant and the controllers' model alike (`anchor_error` moves the plant's); the home pose (0, 0, 0) must hold the platform in wrench closure; every reference, `init_pose` and `workspace` are in this frame",
    }
    "attachments" => attachments: [Vec2; 4] = KNTU_ATTACHMENTS.map(|b| Vec2::new(b[0], b[1])); {
        kind: Kind::Points, unit: "m", bounds: Some(Bounds::closed(-MAX_COORDINATE, MAX_COORDINATE)),
        per_episode: false, none_default: false,
        doc: "the cables' attachment points B_i on the platform, four points (x, y) in the platform's frame (its origin is the tracked point P), in the order of `anchors` (the default is the KNTU robot's)",
    }
    "drum_radius" => drum_radius: f64 = RobotParams::default().drum_radius; {
        kind: Kind::Number, unit: "m", bounds: Some(Bounds::closed(1e-3, 1.0)),
        per_episode: false, none_default: false,
        doc: "the drums' radius r (the KNTU robot's by default), for the plant and the controllers' model alike; `torque_scale` and `residual_torque_scale` do not follow it",
    }
    "motor_inertia" => motor_inertia: f64 = RobotParams::default().motor_inertia; {
        kind: Kind::Number, unit: "kg·m²", bounds: Some(Bounds::left_open(0.0, 1.0)),
        per_episode: false, none_default: false,
        doc: "each drum's inertia I_m as seen at the drum (seed eq. (5): the KNTU robot's by default), for the plant and the controllers' model alike",
    }
    "nominal_mass" => nominal_mass: f64 = RobotParams::default().mass; {
        kind: Kind::Number, unit: "kg", bounds: Some(Bounds::closed(MIN_MASS, MAX_MASS)),
        per_episode: false, none_default: false,
        doc: "the platform mass the base controller's model assumes (the seed's 2.5 kg; `mass` is the plant's)",
    }
    "nominal_inertia" => nominal_inertia: f64 = RobotParams::default().inertia; {
        kind: Kind::Number, unit: "kg·m²", bounds: Some(Bounds::left_open(0.0, 100.0)),
        per_episode: false, none_default: false,
        doc: "the platform inertia about P the base controller's model assumes (`inertia` is the plant's)",
    }
    "base" => base: BaseKind = BaseKind::Smc; {
        kind: Kind::Choice(&BaseKind::NAMES), unit: "", bounds: None,
        per_episode: false, none_default: true,
        doc: "base controller: `\"smc\"` (boundary layer), `\"smc_sign\"`, `\"pid\"`, `\"smc_integral\"` (boundary layer with integral action) or `\"none\"` (with a residual action, the action is then the whole task-space command: a controller of one's own, docs/your_controller.md); None picks the only valid one for `action=\"torque\"`, `\"none\"`, and `\"smc\"` for the other actions",
    }
    "integral_gain" => integral_gain: Vec3 = IntegralGains::default().ki; {
        kind: Kind::Triple, unit: "1/s²", bounds: Some(Bounds::closed(0.0, 1e4)),
        per_episode: false, none_default: false,
        doc: "`base=\"smc_integral\"`: integral gain Λ_I of its sliding surface S = ė + Λe + Λ_I∫e for x, y, φ (docs/results.md, \"Tuning the integral SMC\"); the other bases ignore it",
    }
    "boundary_layer" => boundary_layer: Vec3 = SmcGains::boundary_layer().boundary; {
        kind: Kind::Triple, unit: "m/s, m/s, rad/s", bounds: Some(Bounds::closed(1e-4, 10.0)),
        per_episode: false, none_default: false,
        doc: "`base=\"smc\"` or `\"smc_integral\"`: width Φ of the boundary layer of sat(S/Φ) for x, y, φ; inside it the surface is fed back with gain K/Φ (a wider layer is a softer loop); the other bases ignore it",
    }
    "sliding_slope" => sliding_slope: Vec3 = SmcGains::boundary_layer().lambda; {
        kind: Kind::Triple, unit: "1/s", bounds: Some(Bounds::closed(0.1, 100.0)),
        per_episode: false, none_default: false,
        doc: "`base=\"smc\"` or `\"smc_sign\"`: slope Λ of the sliding surface S = ė + Λe for x, y, φ; on the surface the error decays as exp(−Λt); the integral law keeps its own Λ = 8, tuned with its integral gain, and the other bases ignore it",
    }
    "switching_gain" => switching_gain: Vec3 = SmcGains::boundary_layer().k; {
        kind: Kind::Triple, unit: "m/s², m/s², rad/s²", bounds: Some(Bounds::closed(0.0, 1e3)),
        per_episode: false, none_default: false,
        doc: "`base=\"smc\"`, `\"smc_sign\"` or `\"smc_integral\"`: switching gain K of K ⊙ sat(S/Φ) for x, y, φ (the default is seed eq. (36)'s bound for a mass error up to 1 kg, MODEL.md §8); far from the surface it sets how fast the error closes (the error's rate approaches K/Λ), inside the boundary layer the loop gain is K/Φ; the other bases ignore it",
    }
    "action" => action: ActionMode = ActionMode::Residual; {
        kind: Kind::Choice(&ActionMode::NAMES), unit: "", bounds: None,
        per_episode: false, none_default: false,
        doc: "`\"residual\"`, `\"residual_rate\"`, `\"residual_torque\"` or `\"torque\"` (see Action Space)",
    }
    "agent_dt" => agent_dt: f64 = 0.01; {
        kind: Kind::Number, unit: "s", bounds: Some(Bounds::closed(1e-4, 1.0)),
        per_episode: false, none_default: false,
        doc: "agent step; `metadata[\"render_fps\"]` is 1/`agent_dt`",
    }
    "control_dt" => control_dt: f64 = 0.001; {
        kind: Kind::Number, unit: "s", bounds: Some(Bounds::closed(1e-5, 0.1)),
        per_episode: false, none_default: false,
        doc: "base controller period; divides `agent_dt`",
    }
    "physics_dt" => physics_dt: f64 = 0.0005; {
        kind: Kind::Number, unit: "s", bounds: Some(Bounds::closed(1e-6, 0.005)),
        per_episode: false, none_default: false,
        doc: "RK4 step; divides `control_dt` (and, for `plant=\"elastic\"`, is at most 0.5/ω of its stiffest mode at the stiffest `cable_stiffness`, the `cable_damping` and the most `viscous_friction`, where RK4 stays accurate: up to about 1.4·10⁵ N, and 340 N·s/m of damping with the drums' friction reflected to the cables, D/r², at the default step)",
    }
    "episode_time" => episode_time: f64 = 10.0; {
        kind: Kind::Number, unit: "s", bounds: Some(Bounds::left_open(0.0, 1e6)),
        per_episode: false, none_default: false,
        doc: "episode length before truncation, at least `agent_dt`; rounded to whole agent steps",
    }
    "residual_scale" => residual_scale: Vec3 = Vec3::repeat(5.0); {
        kind: Kind::Triple, unit: "m/s², m/s², rad/s²", bounds: Some(Bounds::NON_NEGATIVE),
        per_episode: false, none_default: false,
        // Cancelling the ±1 kg load error needs Δm g / M̂_eff ≈ 3.3 m/s² in y.
        doc: "residual acceleration per unit action",
    }
    "residual_rate" => residual_rate: f64 = 5.0; {
        kind: Kind::Number, unit: "1/s", bounds: Some(Bounds::closed(0.0, 1e4)),
        per_episode: false, none_default: false,
        doc: "`\"residual_rate\"` mode: the residual's speed at a full action, in full scales (`residual_scale`) per second",
    }
    "action_filter_time" => action_filter_time: f64 = 0.0; {
        kind: Kind::Number, unit: "s", bounds: Some(Bounds::closed(0.0, 1e3)),
        per_episode: false, none_default: false,
        // Each step the command moves 1 − exp(−agent_dt/T) of the way to the clipped action: the
        // exact response of ṙ = (a − r)/T to an action held over the step.
        doc: "time constant of a first-order low-pass filter from the action to the command; 0 passes the action through; not with `\"residual_rate\"`",
    }
    "residual_torque_scale" => residual_torque_scale: f64 = 0.2; {
        kind: Kind::Number, unit: "N·m", bounds: Some(Bounds::NON_NEGATIVE),
        per_episode: false, none_default: false,
        doc: "residual motor torque per unit action",
    }
    "torque_scale" => torque_scale: f64 = 2.1; {
        kind: Kind::Number, unit: "N·m", bounds: Some(Bounds::NON_NEGATIVE),
        per_episode: false, none_default: false,
        doc: "motor torque per unit action in `\"torque\"` mode (the default is the KNTU robot's r·τ_max)",
    }
    "mass" => mass: Range = Range::point(2.5); {
        kind: Kind::Range, unit: "kg", bounds: Some(Bounds::closed(MIN_MASS, MAX_MASS)),
        per_episode: true, none_default: false,
        doc: "true platform mass; training uses (1.5, 3.5)",
    }
    "inertia" => inertia: Range = Range::point(0.05); {
        kind: Kind::Range, unit: "kg·m²", bounds: Some(Bounds::left_open(0.0, 100.0)),
        per_episode: true, none_default: false,
        doc: "true platform inertia",
    }
    "viscous_friction" => viscous_friction: Range = Range::point(0.0); {
        kind: Kind::Range, unit: "N·m·s/rad", bounds: Some(Bounds::closed(0.0, 10.0)),
        per_episode: true, none_default: false,
        doc: "true viscous motor friction",
    }
    "init_pose_noise" => init_pose_noise: Vec3 = Vec3::zeros(); {
        kind: Kind::Triple, unit: "m, m, rad", bounds: Some(Bounds::closed(0.0, 0.3)),
        per_episode: true, none_default: false,
        doc: "half-widths of the uniform initial pose offset from home, each at most `workspace`'s",
    }
    "pose_noise" => pose_noise: Vec3 = Vec3::zeros(); {
        kind: Kind::Triple, unit: "m, m, rad", bounds: Some(Bounds::closed(0.0, 1.0)),
        per_episode: false, none_default: false,
        doc: "standard deviation of the measured pose's noise (the observation's and the base controller's, each its own draw)",
    }
    "velocity_noise" => velocity_noise: Vec3 = Vec3::zeros(); {
        kind: Kind::Triple, unit: "m/s, m/s, rad/s", bounds: Some(Bounds::closed(0.0, 10.0)),
        per_episode: false, none_default: false,
        doc: "standard deviation of the measured velocity's noise (the observation's and the base controller's, each its own draw; the controller's observer and delay identifier read the controller's)",
    }
    "tension_noise" => tension_noise: f64 = 0.0; {
        kind: Kind::Number, unit: "N", bounds: Some(Bounds::closed(0.0, 1e3)),
        per_episode: false, none_default: false,
        doc: "standard deviation of the observed tensions' noise",
    }
    "integral_time" => integral_time: f64 = 1.0; {
        kind: Kind::Number, unit: "s", bounds: Some(Bounds::closed(1e-3, 1e3)),
        per_episode: false, none_default: false,
        doc: "time constant of the observation's leaky error integral",
    }
    "sigma_pos" => sigma_pos: (f64, f64) = (0.001, 0.01); {
        kind: Kind::Pair, unit: "m", bounds: Some(Bounds::closed(MIN_REWARD_WIDTH, 10.0)),
        per_episode: false, none_default: false,
        doc: "narrow and wide position widths of the tracking reward",
    }
    "sigma_phi" => sigma_phi: (f64, f64) = (0.002, 0.02); {
        kind: Kind::Pair, unit: "rad", bounds: Some(Bounds::closed(MIN_REWARD_WIDTH, 10.0)),
        per_episode: false, none_default: false,
        doc: "narrow and wide orientation widths of the tracking reward",
    }
    "tension_weight" => tension_weight: f64 = 1.0; {
        kind: Kind::Number, unit: "", bounds: Some(Bounds::closed(0.0, 1e6)),
        per_episode: false, none_default: false,
        doc: "weight of the tension-floor penalty P = Σ relu(τ_min − τᵢ)/τ_min",
    }
    "smooth_weight" => smooth_weight: f64 = 0.01; {
        kind: Kind::Number, unit: "", bounds: Some(Bounds::closed(0.0, 1e6)),
        per_episode: false, none_default: false,
        doc: "weight of the action-change penalty, the squared change of the action (with `action_filter_time`, of the filtered command)",
    }
    "chatter_weight" => chatter_weight: f64 = 0.0; {
        kind: Kind::Number, unit: "1/(N·m)", bounds: Some(Bounds::closed(0.0, 1e6)),
        per_episode: false, none_default: false,
        doc: "weight of the chattering penalty C, the mean over the step's control ticks of the motor torques' variation (MODEL.md §10's `chattering` over one step)",
    }
    "action_weight" => action_weight: f64 = 0.0; {
        kind: Kind::Number, unit: "", bounds: Some(Bounds::closed(0.0, 1e6)),
        per_episode: false, none_default: false,
        doc: "weight of the action-magnitude penalty, the squared command in force (see Rewards)",
    }
    "slack_weight" => slack_weight: f64 = 0.0; {
        kind: Kind::Number, unit: "", bounds: Some(Bounds::closed(0.0, 1e6)),
        per_episode: false, none_default: false,
        doc: "weight of the slack penalty S, the share of the step's physics steps with a slack cable (τᵢ ≤ 0; 1 for a diverged step)",
    }
    "reward_relative_to_base" => reward_relative_to_base: bool = false; {
        kind: Kind::Bool, unit: "", bounds: None,
        per_episode: false, none_default: false,
        doc: "reward a step by what the action gains on the base controller alone: the reward less that of a shadow robot on the same episode (the same draws, sensor noise and disturbances) that the base controller steps with a zero action (see Rewards); the optimum is unchanged, the reward's variance from the episode's draws goes; about doubles a step's cost; needs a base controller",
    }
    "tension_min" => tension_min: f64 = 5.0; {
        kind: Kind::Number, unit: "N", bounds: Some(Bounds::right_open(MIN_TENSION_MIN, MAX_TENSION_MAX)),
        per_episode: false, none_default: false,
        doc: "the base controller's planning floor τ_min: the slackest cable's planned tension (MODEL.md §7), below `tension_max`; also the floor of P and of `slack_fraction`",
    }
    "tension_max" => tension_max: f64 = TAU_MAX; {
        kind: Kind::Number, unit: "N", bounds: Some(Bounds::left_open(MIN_TENSION_MIN, MAX_TENSION_MAX)),
        per_episode: false, none_default: false,
        doc: "the tension distribution's upper bound τ_max (the KNTU robot's cable force limit by default; MODEL.md §7), above `tension_min`; the observation's tensions are scaled about τ_max/2 (`decode_observation` takes it); `torque_scale` does not follow it",
    }
    "pretension" => pretension: f64 = 0.0; {
        kind: Kind::Number, unit: "N", bounds: Some(Bounds::closed(0.0, MAX_TENSION_MAX)),
        per_episode: false, none_default: false,
        doc: "pretension action, at most `tension_max` − `tension_min`: > 0 adds an action entry a_p that raises the planning floor by `pretension`·max(a_p, 0) (see Action Space; like the residual, a_p is integrated under `\"residual_rate\"` and filtered with `action_filter_time`); `\"residual\"` and `\"residual_rate\"` only",
    }
    "tension_feedback_gain" => tension_feedback_gain: f64 = 0.0; {
        kind: Kind::Number, unit: "1/s", bounds: Some(Bounds::closed(0.0, 1e4)),
        per_episode: false, none_default: false,
        doc: "gain g of the base controller's tension feedback: the floor rises at g·(τ_min − min τ) while a tension is below it (the plant's tensions at the control tick's start, as a load cell without noise or delay would read them: `tension_noise` and `measurement_delay` are the observation's and the pose sensor's); 0 turns it off; not with `base=\"none\"` under a torque action (nothing plans tensions there)",
    }
    "tension_feedback_time" => tension_feedback_time: f64 = 0.5; {
        kind: Kind::Number, unit: "s", bounds: Some(Bounds::left_open(0.0, 1e3)),
        per_episode: false, none_default: false,
        doc: "decay time of the tension feedback's floor raise",
    }
    "observer_bandwidth" => observer_bandwidth: f64 = 0.0; {
        kind: Kind::Number, unit: "rad/s", bounds: Some(Bounds::closed(0.0, 1e4)),
        per_episode: false, none_default: false,
        doc: "bandwidth ω of the base controller's extended-state observer, which estimates the lumped task-space disturbance from the measured velocity and cancels it (ADRC; docs/hard_classical.md); 0 turns it off; at most 0.5/`control_dt`; needs a base controller",
    }
    "observer_delay" => observer_delay: f64 = 0.0; {
        kind: Kind::Number, unit: "s", bounds: Some(Bounds::closed(0.0, 0.05)),
        per_episode: false, none_default: false,
        doc: "the measurement delay the observer assumes, rounded to control ticks: it is driven by the command of that long ago and predicts the state forward to now; needs `observer_bandwidth` > 0",
    }
    "observer_delay_action" => observer_delay_action: f64 = 0.0; {
        kind: Kind::Number, unit: "s", bounds: Some(Bounds::closed(0.0, 0.05)),
        per_episode: false, none_default: false,
        doc: "observer delay action: > 0 adds an action entry a_d that sets the delay the observer assumes to `observer_delay` + this·a_d (at least 0, rounded to control ticks) from the step on, so that a policy can identify the sensors' delay (see Action Space; like the residual, a_d is integrated under `\"residual_rate\"` and filtered with `action_filter_time`); needs `observer_bandwidth` > 0; `\"residual\"` and `\"residual_rate\"` only",
    }
    "observer_delay_dither" => observer_delay_dither: f64 = 0.0; {
        kind: Kind::Number, unit: "m/s²", bounds: Some(Bounds::closed(0.0, 1.0)),
        per_episode: false, none_default: false,
        doc: "amplitude of a dither the base controller adds to its x and y command (a random ±1 telegraph per axis, redrawn with probability 1/3 per control tick), from whose response the observer identifies the sensors' delay and assumes it from 0.5 s on (the first lag at which the measured velocity responds, up to 10 ms; `cablegym_core::identify`, docs/hard_classical.md); 0 turns it off; needs `observer_bandwidth` > 0 and `control_dt` ≥ 0.25 ms; not with `observer_delay_action`",
    }
    "observer_delay_confidence" => observer_delay_confidence: f64 = 0.0; {
        kind: Kind::Number, unit: "", bounds: Some(Bounds::closed(0.0, 1e3)),
        per_episode: false, none_default: false,
        doc: "the least t-statistic of the identifier's largest response at which it reads the delay (the response over its standard error from the regression's residual); below it the observer keeps the delay it assumes, so that velocity noise that buries the dither's response leaves `observer_delay` in force; 0 reads any onset; needs `observer_delay_dither` > 0",
    }
    "observer_bandwidth_heavy" => observer_bandwidth_heavy: f64 = 0.0; {
        kind: Kind::Number, unit: "rad/s", bounds: Some(Bounds::closed(0.0, 1e4)),
        per_episode: false, none_default: false,
        doc: "schedule the observer's bandwidth on the platform's mass, estimated from its vertical disturbance estimate: `observer_bandwidth` up to the lighter of `observer_schedule_masses`, this from the heavier on, linear in between (the elastic cables bound the bandwidth of a light platform, not of a heavy one; docs/hard_classical.md); 0 keeps `observer_bandwidth` throughout; otherwise at least `observer_bandwidth` and at most 0.5/`control_dt`",
    }
    "observer_schedule_masses" => observer_schedule_masses: (f64, f64) = (2.0, 2.5); {
        kind: Kind::Pair, unit: "kg", bounds: Some(Bounds::left_open(0.0, 100.0)),
        per_episode: false, none_default: false,
        doc: "the estimated masses between which `observer_bandwidth_heavy`'s schedule rises from `observer_bandwidth` to it, the first less than the second",
    }
    "observer_mass_adaptation" => observer_mass_adaptation: f64 = 0.0; {
        kind: Kind::Number, unit: "s", bounds: Some(Bounds::closed(0.0, 100.0)),
        per_episode: false, none_default: false,
        doc: "time constant with which the mass the base controller plans its tensions on follows the platform's mass, estimated from the observer's vertical disturbance estimate (as for `observer_bandwidth_heavy`), from `observer_adapted_mass_min` up to 3× the nominal mass: the loop's gain then stays the nominal design's on a platform lighter or heavier than the nominal (docs/hard_classical.md); 0 plans on the nominal mass throughout; needs `observer_bandwidth` > 0",
    }
    "observer_adapted_mass_min" => observer_adapted_mass_min: f64 = 0.25; {
        kind: Kind::Number, unit: "kg", bounds: Some(Bounds::closed(MIN_MASS, ADAPTED_MASS_MAX_SHARE * MAX_MASS)),
        per_episode: false, none_default: false,
        doc: "the lightest mass `observer_mass_adaptation` plans on, at most 3× `nominal_mass` (the default is a tenth of the nominal 2.5 kg; 2.5 keeps a light platform's loop gain above the design's and adapts to heavy platforms only); needs `observer_mass_adaptation` > 0",
    }
    "friction_compensation" => friction_compensation: f64 = 0.0; {
        kind: Kind::Number, unit: "N·m", bounds: Some(Bounds::closed(0.0, 10.0)),
        per_episode: false, none_default: false,
        doc: "Coulomb friction Ĉ the base controller's model gives each drum, fed forward in its torques as Ĉ·tanh(q̇/0.01 rad/s), the drums' speeds q̇ taken from the velocity the law sees (the observer's prediction, or the measured one); 0 leaves it out; not with `base=\"none\"` under a torque action (nothing plans torques there)",
    }
    "observer_ignores_residual" => observer_ignores_residual: bool = false; {
        kind: Kind::Bool, unit: "", bounds: None,
        per_episode: false, none_default: false,
        doc: "drive the observer with the law's command alone, so that it counts the residual as part of the disturbance: the residual's steady part is cancelled with the disturbance and its changes act (for about 2/ω), so a residual that steps when the disturbance steps (the drums' friction reversing) cancels the step without the observer's lag; needs `observer_bandwidth` > 0",
    }
    "terminate_on_slack" => terminate_on_slack: bool = false; {
        kind: Kind::Bool, unit: "", bounds: None,
        per_episode: false, none_default: false,
        doc: "end the episode when a cable goes slack (τᵢ ≤ 0 at a physics step)",
    }
    "observe_base_command" => observe_base_command: bool = false; {
        kind: Kind::Bool, unit: "", bounds: None,
        per_episode: false, none_default: false,
        doc: "append the base controller's own command to the observation (see Observation Space); needs a base controller",
    }
    "observe_delay_evidence" => observe_delay_evidence: bool = false; {
        kind: Kind::Bool, unit: "", bounds: None,
        per_episode: false, none_default: false,
        doc: "append the sensors' delay that the observer's estimate implies, in a high and a low band, to the observation (see Observation Space); needs `observer_bandwidth` > 0",
    }
    "history_length" => history_length: usize = 0; {
        kind: Kind::Integer, unit: "steps", bounds: Some(Bounds::closed(0.0, MAX_HISTORY_LENGTH as f64)),
        per_episode: false, none_default: false,
        doc: "k: append the last k steps' tracking errors and applied commands (the error and previous-action blocks of the k observations before this one), oldest first, zeros before the episode's start (see Observation Space)",
    }
    "workspace" => workspace: Vec3 = Vec3::new(0.6, 0.7, 0.6); {
        kind: Kind::Triple, unit: "m, m, rad", bounds: Some(Bounds::POSITIVE),
        per_episode: false, none_default: false,
        doc: "half-widths in x, y, φ of the box beyond which the episode ends (the pose is checked at the end of each agent step)",
    }
    "metrics_window_start" => metrics_window_start: f64 = 1.0; {
        kind: Kind::Number, unit: "s", bounds: Some(Bounds::FINITE),
        per_episode: false, none_default: false,
        doc: "start of the tracking window of `episode_metrics` (`rmse_pos_mm`, `rmse_phi_mrad`, `max_err_pos_mm`); an episode that ends before it has them over all its steps",
    }
    "cable_stiffness" => cable_stiffness: Range = Range::point(1e5); {
        kind: Kind::Range, unit: "N", bounds: Some(Bounds::closed(1e2, 1e10)),
        per_episode: true, none_default: false,
        doc: "`plant=\"elastic\"`: cable axial stiffness EA",
    }
    "cable_damping" => cable_damping: f64 = 50.0; {
        kind: Kind::Number, unit: "N·s/m", bounds: Some(Bounds::closed(0.0, 1e6)),
        per_episode: false, none_default: false,
        doc: "`plant=\"elastic\"`: cable damping (damping ratio 0.21 of the 95 Hz drum mode; below about 0.2 the 1 kHz SMC destabilises it)",
    }
    "coulomb_friction" => coulomb_friction: Range = Range::point(0.0); {
        kind: Kind::Range, unit: "N·m", bounds: Some(Bounds::closed(0.0, 10.0)),
        per_episode: true, none_default: false,
        doc: "true Coulomb motor friction",
    }
    "anchor_error" => anchor_error: f64 = 0.0; {
        kind: Kind::Number, unit: "m", bounds: Some(Bounds::closed(0.0, 0.05)),
        per_episode: true, none_default: false,
        doc: "half-width of the true anchors' uniform position error per coordinate; the controller keeps the nominal ones",
    }
    "measurement_delay" => measurement_delay: Range = Range::point(0.0); {
        kind: Kind::Range, unit: "s", bounds: Some(Bounds::closed(0.0, 0.05)),
        per_episode: true, none_default: false,
        doc: "delay of the measured pose and velocity (the base controller's and the observation's), rounded to control ticks; the observed tensions are not delayed",
    }
    "torque_limit" => torque_limit: f64 = f64::INFINITY; {
        kind: Kind::Number, unit: "N·m", bounds: Some(Bounds::left_open(0.0, f64::INFINITY)),
        per_episode: false, none_default: false,
        doc: "largest motor torque magnitude (inf: unlimited)",
    }
    "torque_rate_limit" => torque_rate_limit: f64 = f64::INFINITY; {
        kind: Kind::Number, unit: "N·m/s", bounds: Some(Bounds::left_open(0.0, f64::INFINITY)),
        per_episode: false, none_default: false,
        doc: "largest motor torque rate (inf: unlimited), from an episode's second control tick on (the first tick's command is the motors' starting torque)",
    }
    "disturbance" => disturbance: DisturbanceKind = DisturbanceKind::None; {
        kind: Kind::Choice(&DisturbanceKind::NAMES), unit: "", bounds: None,
        per_episode: false, none_default: false,
        doc: "external wrench profile: `\"none\"`, `\"step\"`, `\"impulse\"` or `\"sinusoid\"`; the wrench at each control tick's start is held over the tick (as the payload change takes effect at the first tick from `payload_time` on)",
    }
    "disturbance_wrench" => disturbance_wrench: Vec3 = Vec3::zeros(); {
        kind: Kind::Triple, unit: "N, N, N·m", bounds: Some(Bounds::closed(-1e4, 1e4)),
        per_episode: false, none_default: false,
        doc: "disturbance amplitude (F_x, F_y, M_z)",
    }
    "disturbance_time" => disturbance_time: Range = Range::point(1.0); {
        kind: Kind::Range, unit: "s", bounds: Some(Bounds::closed(0.0, 1e6)),
        per_episode: true, none_default: false,
        doc: "start of the disturbance",
    }
    "disturbance_duration" => disturbance_duration: f64 = 0.1; {
        kind: Kind::Number, unit: "s", bounds: Some(Bounds::left_open(0.0, 1e6)),
        per_episode: false, none_default: false,
        doc: "length of an impulse disturbance, at least `control_dt` for `disturbance=\"impulse\"`: it acts over the control ticks that start within it",
    }
    "disturbance_frequency" => disturbance_frequency: f64 = 1.0; {
        kind: Kind::Number, unit: "Hz", bounds: Some(Bounds::left_open(0.0, 1e3)),
        per_episode: false, none_default: false,
        doc: "frequency of a sinusoidal disturbance, below half the control rate, 0.5/`control_dt`, for `disturbance=\"sinusoid\"` (the wrench is held over each control tick)",
    }
    "payload_change" => payload_change: Range = Range::point(0.0); {
        kind: Kind::Range, unit: "kg", bounds: Some(Bounds::closed(-MAX_MASS, MAX_MASS)),
        per_episode: true, none_default: false,
        doc: "change of the true mass during the episode (a load picked up > 0 or dropped < 0), leaving the mass in [0.1, 1000] kg",
    }
    "payload_time" => payload_time: Range = Range { lo: 2.0, hi: 8.0 }; {
        kind: Kind::Range, unit: "s", bounds: Some(Bounds::closed(0.0, 1e6)),
        per_episode: true, none_default: false,
        doc: "time of the payload change",
    }
}

/// Whether `big` is a whole multiple of `small` (to 1e-9 relative).
fn ratio(big: f64, small: f64) -> Option<usize> {
    let n = (big / small).round();
    ((n >= 1.0) && ((n * small - big).abs() <= 1e-9 * big)).then_some(n as usize)
}

/// The error for a `step` that is not a whole multiple of the `tick` it is made of: it names the
/// step where the tick is at its default (the user changed the step, as `agent_dt` for a
/// frame skip), else the tick, and gives both values.
fn not_a_multiple(step: (&str, f64), tick: (&str, f64), tick_is_default: bool) -> Error {
    let ((step_name, step_value), (tick_name, tick_value)) = (step, tick);
    if tick_is_default {
        Error::invalid(
            step_name,
            step_value,
            &format!("a whole multiple of {tick_name} = {tick_value} s"),
        )
    } else {
        Error::invalid(
            tick_name,
            tick_value,
            &format!("a divisor of {step_name} = {step_value} s"),
        )
    }
}

impl EnvConfig {
    /// Checks every field; the error names the first invalid one.
    pub fn validate(&self) -> Result<()> {
        // Each option's own range (OPTIONS' bounds: limits far beyond any use, which keep
        // buffers such as the delay line and every product in the dynamics finite; the fuzzers
        // found overflows and huge allocations past them), then the constraints between options.
        self.check_bounds()?;
        let default = EnvConfig::default();
        if ratio(self.agent_dt, self.control_dt).is_none() {
            return Err(not_a_multiple(
                ("agent_dt", self.agent_dt),
                ("control_dt", self.control_dt),
                self.control_dt == default.control_dt,
            ));
        }
        if ratio(self.control_dt, self.physics_dt).is_none() {
            return Err(not_a_multiple(
                ("control_dt", self.control_dt),
                ("physics_dt", self.physics_dt),
                self.physics_dt == default.physics_dt,
            ));
        }
        if self.episode_time < self.agent_dt {
            return Err(Error::invalid(
                "episode_time",
                crate::error::number(self.episode_time),
                &format!("at least agent_dt = {} s", self.agent_dt),
            ));
        }
        self.check_disturbance()?;
        self.check_start()?;
        if self.action_filter_time > 0.0 && self.action == ActionMode::ResidualRate {
            return Err(Error::invalid(
                "action_filter_time",
                self.action_filter_time,
                "0 with action=\"residual_rate\" (its command already integrates the action)",
            ));
        }
        floor_below_ceiling(self.tension_min, self.tension_max, false)?;
        within(
            "pretension",
            self.pretension,
            0.0,
            self.tension_max - self.tension_min,
        )?;
        self.residual_entry("pretension", self.pretension)?;
        if self.tension_feedback_gain > 0.0 && !self.plans_tensions() {
            return Err(Error::invalid(
                "tension_feedback_gain",
                self.tension_feedback_gain,
                "0 with base=\"none\" under a torque action (no controller plans tensions)",
            ));
        }
        if self.observer_bandwidth > 0.0 && self.base == BaseKind::None {
            return Err(Error::invalid(
                "observer_bandwidth",
                self.observer_bandwidth,
                "0 with base=\"none\" (no controller to cancel the disturbance)",
            ));
        }
        if self.friction_compensation > 0.0 && !self.plans_tensions() {
            return Err(Error::invalid(
                "friction_compensation",
                self.friction_compensation,
                "0 with base=\"none\" under a torque action (no controller plans torques)",
            ));
        }
        within(
            "observer_bandwidth",
            self.observer_bandwidth,
            0.0,
            0.5 / self.control_dt,
        )?;
        // An option of the observer set while there is none: `unset` is its value that means off.
        let no_observer = |field: &str, value: String, unset: &str| {
            Error::invalid(
                field,
                value,
                &format!("{unset} unless observer_bandwidth > 0 (there is no observer)"),
            )
        };
        let has_observer = self.observer_bandwidth > 0.0;
        if self.observer_delay > 0.0 && !has_observer {
            return Err(no_observer(
                "observer_delay",
                self.observer_delay.to_string(),
                "0",
            ));
        }
        if self.observer_delay_action > 0.0 && !has_observer {
            return Err(no_observer(
                "observer_delay_action",
                self.observer_delay_action.to_string(),
                "0",
            ));
        }
        self.residual_entry("observer_delay_action", self.observer_delay_action)?;
        if self.observer_delay_dither > 0.0 && !has_observer {
            return Err(no_observer(
                "observer_delay_dither",
                self.observer_delay_dither.to_string(),
                "0",
            ));
        }
        if self.observer_delay_dither > 0.0 && self.observer_delay_action > 0.0 {
            return Err(Error::invalid(
                "observer_delay_dither",
                self.observer_delay_dither,
                "0 while observer_delay_action > 0 (both would set the observer's delay)",
            ));
        }
        if self.observer_delay_dither > 0.0 && self.identified_delay_ticks() > MAX_IDENTIFIED_TICKS
        {
            return Err(Error::invalid(
                "observer_delay_dither",
                self.observer_delay_dither,
                &format!(
                    "0 unless control_dt ≥ {} s (the identifier spans at most {MAX_IDENTIFIED_TICKS} ticks)",
                    MAX_IDENTIFIED_DELAY / MAX_IDENTIFIED_TICKS as f64
                ),
            ));
        }
        if self.observer_delay_confidence > 0.0 && self.observer_delay_dither <= 0.0 {
            return Err(Error::invalid(
                "observer_delay_confidence",
                self.observer_delay_confidence,
                "0 unless observer_delay_dither > 0 (there is no identifier)",
            ));
        }
        if self.observer_bandwidth_heavy > 0.0 && !has_observer {
            return Err(no_observer(
                "observer_bandwidth_heavy",
                self.observer_bandwidth_heavy.to_string(),
                "0",
            ));
        }
        if self.observer_bandwidth_heavy > 0.0 {
            within(
                "observer_bandwidth_heavy",
                self.observer_bandwidth_heavy,
                self.observer_bandwidth,
                0.5 / self.control_dt,
            )?;
        }
        if self.observer_mass_adaptation <= 0.0
            && self.observer_adapted_mass_min != default.observer_adapted_mass_min
        {
            return Err(Error::invalid(
                "observer_adapted_mass_min",
                self.observer_adapted_mass_min,
                "its default unless observer_mass_adaptation > 0 (nothing adapts)",
            ));
        }
        if self.observer_mass_adaptation > 0.0 && !has_observer {
            return Err(no_observer(
                "observer_mass_adaptation",
                self.observer_mass_adaptation.to_string(),
                "0",
            ));
        }
        let heaviest_adapted = ADAPTED_MASS_MAX_SHARE * self.nominal_mass;
        if self.observer_mass_adaptation > 0.0 && self.observer_adapted_mass_min > heaviest_adapted
        {
            return Err(Error::invalid(
                "observer_adapted_mass_min",
                self.observer_adapted_mass_min,
                &format!(
                    "at most {ADAPTED_MASS_MAX_SHARE}x nominal_mass = {heaviest_adapted} kg (the heaviest the adaptation plans on)"
                ),
            ));
        }
        let (light, heavy) = self.observer_schedule_masses;
        if light >= heavy {
            return Err(Error::invalid(
                "observer_schedule_masses",
                format!("({light}, {heavy})"),
                "(light, heavy) kg with light < heavy",
            ));
        }
        if self.observe_delay_evidence && !has_observer {
            return Err(no_observer(
                "observe_delay_evidence",
                true.to_string(),
                "false",
            ));
        }
        if self.observer_ignores_residual && !has_observer {
            return Err(no_observer(
                "observer_ignores_residual",
                true.to_string(),
                "false",
            ));
        }
        if self.mass.hi + self.payload_change.hi > MAX_MASS {
            return Err(Error::invalid(
                "payload_change",
                self.payload_change.hi,
                &format!("a change that leaves the heaviest mass at most {MAX_MASS} kg"),
            ));
        }
        if self.mass.lo + self.payload_change.lo < MIN_MASS {
            return Err(Error::invalid(
                "payload_change",
                self.payload_change.lo,
                &format!("a change that leaves at least {MIN_MASS} kg of the lightest mass"),
            ));
        }
        self.check_geometry()?;
        if let Task::Custom(waypoints) = &self.task {
            let w = self.workspace;
            if let Some((t, p)) = waypoints
                .points()
                .find(|(_, p)| p.iter().zip(w.iter()).any(|(x, half)| x.abs() > *half))
            {
                return Err(Error::invalid(
                    "reference",
                    format!("a waypoint ({}, {}, {}) at t = {t} s", p.x, p.y, p.z),
                    &format!(
                        "waypoints inside the workspace, |x| <= {}, |y| <= {}, |phi| <= {} (the episode ends outside it)",
                        w.x, w.y, w.z
                    ),
                ));
            }
        }
        if self.plant == PlantKind::Elastic {
            let limit = self.nominal_plant()?.max_step();
            let smallest = crate::options::spec("physics_dt")
                .and_then(|s| s.bounds)
                .map_or(0.0, |b| b.lo);
            if limit < smallest {
                return Err(self.unsteppable(limit, smallest));
            }
            if self.physics_dt > limit {
                return Err(Error::invalid(
                    "physics_dt",
                    self.physics_dt,
                    &format!(
                        "a step <= {limit:.2e} s, at which RK4 stays accurate on the elastic \
                         plant's stiffest mode (ω·physics_dt <= {MAX_OMEGA_STEP}) for the \
                         stiffest cable_stiffness, the cable_damping and the most \
                         viscous_friction"
                    ),
                ));
            }
        }
        if self.reward_relative_to_base && self.base == BaseKind::None {
            return Err(Error::invalid(
                "reward_relative_to_base",
                true,
                "false with base=\"none\" (there is no base controller to compare with)",
            ));
        }
        if self.observe_base_command && self.base == BaseKind::None {
            return Err(Error::invalid(
                "observe_base_command",
                true,
                "false with base=\"none\" (there is no base command to observe)",
            ));
        }
        match (self.base, self.action) {
            (b, ActionMode::Torque) if b != BaseKind::None => Err(Error::invalid(
                "base",
                format!("{:?}", b.law_name().unwrap_or("none")),
                "\"none\" for action=\"torque\" (the action is the whole command)",
            )),
            _ => Ok(()),
        }
    }

    /// The robot's geometry (`anchors`, `attachments`) can hold the platform at the home pose:
    /// no attachment on its anchor, and the four cables in wrench closure there (a null vector
    /// of `Jᵀ` with every component positive, without which no distribution keeps every cable
    /// taut). Whether the tension bounds suffice for the loads is the distribution's to report
    /// (`infeasible_ticks`), not a refusal: it depends on the mass, the floor and the motion.
    fn check_geometry(&self) -> Result<()> {
        let params = self.nominal_params();
        params.validate()?;
        let home = Kinematics::at(&params, &Vec3::zeros());
        let points = |p: &[Vec2; 4]| {
            let xy: Vec<String> = p.iter().map(|v| format!("({}, {})", v.x, v.y)).collect();
            format!("({})", xy.join(", "))
        };
        if tension::null_vector(&home.jacobian).is_some() {
            return Ok(());
        }
        // Only the geometry decides wrench closure: the error names what the user changed of
        // it, the anchors or the attachments alone; where both changed, the attachments if the
        // anchors hold the KNTU robot's platform, else the anchors.
        let kntu = EnvConfig::default();
        let anchors_hold_kntu_platform = || {
            let probe = EnvConfig {
                attachments: kntu.attachments,
                ..self.clone()
            };
            let home = Kinematics::at(&probe.nominal_params(), &Vec3::zeros());
            tension::null_vector(&home.jacobian).is_some()
        };
        let blame_attachments = self.anchors == kntu.anchors
            || (self.attachments != kntu.attachments && anchors_hold_kntu_platform());
        let (field, given) = if blame_attachments {
            ("attachments", &self.attachments)
        } else {
            ("anchors", &self.anchors)
        };
        Err(Error::invalid(
            field,
            points(given),
            &format!(
                "a robot whose cables from the anchors {} to the attachments {} hold the \
                 platform at the home pose (0, 0, 0) in wrench closure (a null vector of the \
                 cables' Jᵀ there with every component positive)",
                points(&self.anchors),
                points(&self.attachments)
            ),
        ))
    }

    /// Whether a controller plans the tensions (and the torques that deliver them): a base
    /// law, or, with `base="none"` under a residual acceleration action, the distribution alone
    /// (the action is then the whole command).
    pub fn plans_tensions(&self) -> bool {
        self.base != BaseKind::None
            || matches!(self.action, ActionMode::Residual | ActionMode::ResidualRate)
    }

    /// `params` with the planning floor and ceiling of the options `tension_min` and
    /// `tension_max` where given (each judged as the option is, and the floor below the
    /// ceiling): what `distribute_tensions` takes under the env's names.
    pub fn with_tension_bounds(
        mut params: RobotParams,
        tension_min: Option<f64>,
        tension_max: Option<f64>,
    ) -> Result<RobotParams> {
        let bounds = |name: &str| crate::options::spec(name).and_then(|s| s.bounds);
        if let (Some(t), Some(b)) = (tension_max, bounds("tension_max")) {
            params.tau_max = b.check("tension_max", t)?;
        }
        if let (Some(t), Some(b)) = (tension_min, bounds("tension_min")) {
            params.tau_min = b.check("tension_min", t)?;
        }
        // The bound the caller gave is at fault; the floor, where both were given.
        floor_below_ceiling(params.tau_min, params.tau_max, tension_min.is_none())?;
        Ok(params)
    }

    /// The error for an elastic plant whose stiffest mode needs a step (`limit`, s) below
    /// physics_dt's smallest (`smallest`): it names what the user changed that makes the drum
    /// mode that fast — the cable's damping or the drum's viscous friction (where the undamped
    /// cable could be stepped), its stiffness, the motor's inertia or the drum's radius — or
    /// physics_dt if none changed.
    fn unsteppable(&self, limit: f64, smallest: f64) -> Error {
        let default = EnvConfig::default();
        let undamped = EnvConfig {
            cable_damping: 0.0,
            viscous_friction: Range::point(0.0),
            ..self.clone()
        };
        let damping_at_fault = undamped
            .nominal_plant()
            .is_ok_and(|p| p.max_step() >= smallest);
        let stiffness = if self.cable_stiffness.lo == self.cable_stiffness.hi {
            crate::error::number(self.cable_stiffness.hi)
        } else {
            format!("({}, {})", self.cable_stiffness.lo, self.cable_stiffness.hi)
        };
        let (field, value) = if damping_at_fault && self.cable_damping != default.cable_damping {
            ("cable_damping", crate::error::number(self.cable_damping))
        } else if damping_at_fault && self.viscous_friction != default.viscous_friction {
            (
                "viscous_friction",
                crate::error::number(self.viscous_friction.hi),
            )
        } else if self.cable_stiffness != default.cable_stiffness {
            ("cable_stiffness", stiffness)
        } else if self.motor_inertia != default.motor_inertia {
            ("motor_inertia", crate::error::number(self.motor_inertia))
        } else if self.drum_radius != default.drum_radius {
            ("drum_radius", crate::error::number(self.drum_radius))
        } else {
            ("physics_dt", crate::error::number(self.physics_dt))
        };
        Error::invalid(
            field,
            value,
            &format!(
                "a drum mode the elastic plant can step: it needs a step <= {limit:.4e} s, \
                 below physics_dt's smallest, {smallest:e} s"
            ),
        )
    }

    /// The nominal robot parameters with this configuration's cable properties.
    pub fn nominal_params(&self) -> RobotParams {
        RobotParams {
            cable_stiffness: 0.5 * (self.cable_stiffness.lo + self.cable_stiffness.hi),
            cable_damping: self.cable_damping,
            tau_min: self.tension_min,
            tau_max: self.tension_max,
            gravity: self.gravity,
            anchors: self.anchors,
            attachments: self.attachments,
            drum_radius: self.drum_radius,
            motor_inertia: self.motor_inertia,
            mass: self.nominal_mass,
            inertia: self.nominal_inertia,
            ..RobotParams::default()
        }
    }

    fn nominal_plant(&self) -> Result<Plant> {
        // The stiffest cable and the most friction the episodes can draw set the step.
        let params = RobotParams {
            cable_stiffness: self.cable_stiffness.hi,
            viscous_friction: self.viscous_friction.hi,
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
            delay_ticks: self.control_ticks(delay),
            pose_noise: self.pose_noise,
            velocity_noise: self.velocity_noise,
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

    /// The disturbance's timing against the control tick that holds its wrench: a sinusoid at
    /// or above half the control rate is aliased (at 0.5/`control_dt` it is sampled at its zero
    /// crossings and pushes nothing), and an impulse shorter than a tick would act over one
    /// whole tick or none, by its start's phase.
    fn check_disturbance(&self) -> Result<()> {
        let nyquist = 0.5 / self.control_dt;
        match self.disturbance {
            DisturbanceKind::Sinusoid if self.disturbance_frequency >= nyquist => {
                Err(Error::invalid(
                    "disturbance_frequency",
                    self.disturbance_frequency,
                    &format!(
                        "below half the control rate, 0.5/control_dt = {nyquist} Hz, for \
                         disturbance=\"sinusoid\" (the wrench is held over each control tick)"
                    ),
                ))
            }
            DisturbanceKind::Impulse if self.disturbance_duration < self.control_dt => {
                Err(Error::invalid(
                    "disturbance_duration",
                    self.disturbance_duration,
                    &format!(
                        "at least control_dt = {} s for disturbance=\"impulse\" (it acts over \
                         the control ticks that start within it)",
                        self.control_dt
                    ),
                ))
            }
            _ => Ok(()),
        }
    }

    /// The drawn start stays inside the box whose exit ends the episode: an offset beyond
    /// `workspace` could end episodes at their first step.
    fn check_start(&self) -> Result<()> {
        let axes = ["x", "y", "phi"];
        match (0..3).find(|&i| self.init_pose_noise[i] > self.workspace[i]) {
            Some(i) => Err(Error::invalid(
                "init_pose_noise",
                format!(
                    "({}, {}, {})",
                    self.init_pose_noise.x, self.init_pose_noise.y, self.init_pose_noise.z
                ),
                &format!(
                    "half-widths at most workspace's, ({}, {}, {}) ({} exceeds it)",
                    self.workspace.x, self.workspace.y, self.workspace.z, axes[i]
                ),
            )),
            None => Ok(()),
        }
    }

    /// An option that adds an entry to the residual's action (`value` > 0 turns it on) is valid
    /// only with `action="residual"` or `"residual_rate"`.
    fn residual_entry(&self, field: &str, value: f64) -> Result<()> {
        if value > 0.0 && !matches!(self.action, ActionMode::Residual | ActionMode::ResidualRate) {
            return Err(Error::invalid(
                field,
                value,
                "0 unless action is \"residual\" or \"residual_rate\"",
            ));
        }
        Ok(())
    }

    /// A time of `seconds` (≥ 0) as the nearest whole number of control ticks.
    fn control_ticks(&self, seconds: f64) -> usize {
        (seconds / self.control_dt).round() as usize
    }

    /// The observer's assumed delay in control ticks.
    pub fn observer_delay_ticks(&self) -> usize {
        self.control_ticks(self.observer_delay)
    }

    /// The index of the observer delay action's entry, if there is one: after the action mode's
    /// entries and the pretension entry.
    pub fn observer_delay_entry(&self) -> Option<usize> {
        (self.observer_delay_action > 0.0)
            .then(|| self.action.dim() + usize::from(self.pretension > 0.0))
    }

    /// The delay the observer assumes under the observer delay action's entry `a` (in [−1, 1]),
    /// control ticks.
    pub fn observer_delay_ticks_for(&self, a: f64) -> usize {
        self.control_ticks((self.observer_delay + self.observer_delay_action * a).max(0.0))
    }

    /// The longest delay the observer may be asked to assume, control ticks.
    pub fn observer_max_delay_ticks(&self) -> usize {
        self.observer_delay_ticks_for(1.0)
    }

    /// The longest delay the identifier identifies ([`MAX_IDENTIFIED_DELAY`]), control ticks.
    pub fn identified_delay_ticks(&self) -> usize {
        self.control_ticks(MAX_IDENTIFIED_DELAY)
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

    /// Length of the action: the action mode's, plus one entry with `pretension` and one with
    /// `observer_delay_action` (at most [`MAX_ACTION_DIM`]).
    pub fn action_dim(&self) -> usize {
        self.action.dim()
            + usize::from(self.pretension > 0.0)
            + usize::from(self.observer_delay_action > 0.0)
    }

    /// Length of the optional blocks between the previous action and the history: the base
    /// command (3) and the delay evidence ([`DELAY_EVIDENCE_BANDS`]).
    pub fn extra_obs_dim(&self) -> usize {
        (if self.observe_base_command { 3 } else { 0 })
            + if self.observe_delay_evidence {
                DELAY_EVIDENCE_BANDS.len()
            } else {
                0
            }
    }

    /// Length of one entry of the observation's history: a tracking error (3) and a previous
    /// action (`action_dim`).
    pub fn history_entry_dim(&self) -> usize {
        3 + self.action_dim()
    }

    /// Length of the observation vector.
    pub fn obs_dim(&self) -> usize {
        OBS_BASE_DIM
            + self.action_dim()
            + self.extra_obs_dim()
            + self.history_length * self.history_entry_dim()
    }
}

/// The longest sensors' delay the identifier (`observer_delay_dither`) identifies, s.
pub const MAX_IDENTIFIED_DELAY: f64 = 0.01;

/// The most ticks the identifier's delay may span: its regression solves a system of this many
/// lags and [`crate::identify::LAGS_BEYOND_DELAY`] more every few ticks.
pub const MAX_IDENTIFIED_TICKS: usize = 40;

/// The high-pass time constants of the delay evidence's bands (`observe_delay_evidence`), s: the
/// cables' lag biases the fast band towards longer delays, friction the slow one towards shorter.
pub const DELAY_EVIDENCE_BANDS: [f64; 2] = [0.03, 0.3];

/// The memory of the delay evidence, s.
pub const DELAY_EVIDENCE_MEMORY: f64 = 5.0;

/// The scale of the delay evidence in the observation, s: an entry is the implied delay less
/// `observer_delay`, over this.
pub const DELAY_EVIDENCE_SCALE: f64 = 0.005;

/// The longest action: 3 residual entries, the pretension's and the observer delay's (the torque
/// modes' 4 entries have neither).
pub const MAX_ACTION_DIM: usize = 5;

/// The largest `history_length`.
pub const MAX_HISTORY_LENGTH: usize = 32;

/// Observation entries before the previous action: error, its rate and leaky integral, pose,
/// velocity, reference velocity and acceleration (3 each), then the 4 tensions.
pub const OBS_BASE_DIM: usize = 7 * 3 + 4;

/// Every observation entry is clipped to `±OBS_BOUND` (the observation space's bounds).
pub const OBS_BOUND: f32 = 50.0;

#[cfg(test)]
mod tests {
    use super::*;

    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use std::f64::consts::PI;

    #[test]
    fn tau_max_is_the_robots() {
        assert_eq!(TAU_MAX, RobotParams::default().tau_max);
    }

    /// The frequencies, Hz, of `draws` random references' sinusoids.
    fn random_frequencies(max_frequency: f64, draws: usize) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        (0..draws)
            .flat_map(|_| {
                match random_reference(&mut rng, max_frequency, &EnvConfig::default().workspace) {
                    Reference::Sinusoids(s) => s.terms.concat(),
                    other => panic!("the random task drew {other:?}"),
                }
            })
            .map(|(_, w, _)| w / (2.0 * PI))
            .collect()
    }

    #[test]
    fn random_max_frequency_bounds_the_random_references_frequencies() {
        for max in [0.06, 0.3, 1.2] {
            let f = random_frequencies(max, 50);
            assert!(f.iter().all(|&f| (RANDOM_MIN_FREQUENCY..max).contains(&f)));
            // The draws fill the range: some in its top fifth.
            assert!(f
                .iter()
                .any(|&f| f > max - 0.2 * (max - RANDOM_MIN_FREQUENCY)));
        }
    }

    /// The largest |x|, |y|, |φ| of `draws` random references over 20 s on `workspace`.
    fn random_reach(workspace: &Vec3, draws: usize) -> Vec3 {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut reach = Vec3::zeros();
        for _ in 0..draws {
            let r = random_reference(&mut rng, 0.3, workspace);
            for k in 0..2000 {
                let pose = r.sample(0.01 * k as f64).pose;
                reach = reach.zip_map(&pose, |m, p| m.max(p.abs()));
            }
        }
        reach
    }

    #[test]
    fn random_references_fit_a_small_workspace_and_keep_the_kntu_caps_on_the_default() {
        let small = Vec3::new(0.05, 0.08, 0.04);
        let reach = random_reach(&small, 40);
        for axis in 0..3 {
            assert!(
                reach[axis] <= RANDOM_WORKSPACE_SHARE * small[axis] + 1e-12,
                "{reach}"
            );
            assert!(reach[axis] > 0.25 * small[axis], "{reach}"); // they use the room
        }
        let default = random_reach(&EnvConfig::default().workspace, 40);
        assert!(
            default.x <= RANDOM_POS_AMPLITUDE && default.x > 0.15,
            "{default}"
        );
        assert!(
            default.z <= RANDOM_PHI_AMPLITUDE && default.z > 0.08,
            "{default}"
        );
    }

    #[test]
    fn random_max_frequency_doc_states_the_lowest_frequency_drawn() {
        // The option table's doc is a literal: this keeps its figure the constant's.
        let doc = crate::options::spec("random_max_frequency").unwrap().doc;
        assert!(
            doc.contains(&format!("from {RANDOM_MIN_FREQUENCY} Hz")),
            "{doc}"
        );
    }
}
