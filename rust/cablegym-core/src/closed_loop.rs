//! One control tick of a robot: reference, base controller, tension distribution and plant. The
//! seed's experiments and the batched environment both step through this, so the closed loop
//! exists once.

use crate::controller::BaseController;
use crate::error::{Error, Result};
use crate::params::RobotParams;
use crate::plant::{Evaluation, Geometry, Plant, PlantKind, SlackSteps, State};
use crate::reference::{RefSample, Reference};
use crate::tension::distribute;
use crate::{Vec3, Vec4};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// What is added to (or replaces) the base controller's output during a tick.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Command {
    /// Task-space acceleration added to the base law's command before distribution, m/s², rad/s².
    pub residual_acc: Vec3,
    /// Motor torques added after distribution (the whole command without a base controller), N·m.
    pub torque: Vec4,
    /// Pretension added to the base controller's planning floor, N (≥ 0; ignored without a base
    /// controller).
    pub pretension: f64,
    /// The measurement delay the base controller's observer is to assume from this tick on,
    /// control ticks (None keeps its assumption; ignored without an observer).
    pub observer_delay_ticks: Option<usize>,
}

/// What happened during one tick.
#[derive(Debug, Clone, Copy)]
pub struct Tick {
    /// The reference at the start of the tick.
    pub reference: RefSample,
    /// Tracking error `X_d − X` at the start of the tick.
    pub error: Vec3,
    /// Applied motor torques, N·m.
    pub u: Vec4,
    /// True cable tensions at the start of the tick, N.
    pub tension: Vec4,
    /// Drum speeds at the start of the tick, rad/s.
    pub drum_speed: Vec4,
    /// Which cables were slack at the tick's physics steps.
    pub slack: SlackSteps,
    /// Whether the tension distribution met its bounds (always true without a base controller).
    pub feasible: bool,
    /// The base controller's law's task-space acceleration command, before any residual (zero
    /// without a base controller), m/s², m/s², rad/s².
    pub law_cmd: Vec3,
}

/// How an external disturbance wrench varies in time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum DisturbanceKind {
    /// No disturbance.
    None,
    /// The wrench from `start` on.
    Step,
    /// The wrench during `[start, start + duration)`.
    Impulse,
    /// `wrench · sin(2π f (t − start))` from `start` on.
    Sinusoid,
}

impl DisturbanceKind {
    /// The names users pass.
    pub const NAMES: [&'static str; 4] = ["none", "step", "impulse", "sinusoid"];

    /// Parses a disturbance kind.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "none" => Ok(DisturbanceKind::None),
            "step" => Ok(DisturbanceKind::Step),
            "impulse" => Ok(DisturbanceKind::Impulse),
            "sinusoid" => Ok(DisturbanceKind::Sinusoid),
            _ => Err(Error::unknown("disturbance", name, &Self::NAMES)),
        }
    }
}

/// An external wrench on the platform.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Disturbance {
    /// Its time profile.
    pub kind: DisturbanceKind,
    /// Its amplitude `(F_x, F_y, M_z)`, N, N, N·m.
    pub wrench: Vec3,
    /// When it starts, s.
    pub start: f64,
    /// How long an impulse lasts, s.
    pub duration: f64,
    /// The sinusoid's frequency, Hz.
    pub frequency: f64,
}

impl Disturbance {
    /// No disturbance.
    pub fn none() -> Self {
        Disturbance {
            kind: DisturbanceKind::None,
            wrench: Vec3::zeros(),
            start: 0.0,
            duration: 0.0,
            frequency: 0.0,
        }
    }

    /// The wrench at time `t`, s.
    pub fn at(&self, t: f64) -> Vec3 {
        if t < self.start {
            return Vec3::zeros();
        }
        match self.kind {
            DisturbanceKind::None => Vec3::zeros(),
            DisturbanceKind::Step => self.wrench,
            DisturbanceKind::Impulse if t < self.start + self.duration => self.wrench,
            DisturbanceKind::Impulse => Vec3::zeros(),
            DisturbanceKind::Sinusoid => {
                self.wrench * (2.0 * std::f64::consts::PI * self.frequency * (t - self.start)).sin()
            }
        }
    }
}

/// What separates a real robot from the model: sensing, actuation and disturbances. The default
/// has none of them (the seed's experiments).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Imperfections {
    /// Largest motor torque magnitude, N·m (`f64::INFINITY`: unlimited).
    pub torque_limit: f64,
    /// Largest motor torque rate, N·m/s (`f64::INFINITY`: unlimited).
    pub torque_rate_limit: f64,
    /// Control ticks by which the controller's (and the observation's) measurement lags.
    pub delay_ticks: usize,
    /// Standard deviation of the controller's pose measurement noise, m, m, rad.
    pub pose_noise: Vec3,
    /// Standard deviation of the controller's velocity measurement noise, m/s, m/s, rad/s.
    #[serde(default)]
    pub velocity_noise: Vec3,
    /// External wrench on the platform.
    pub disturbance: Disturbance,
    /// A payload change: at `.0` s the true mass changes by `.1` kg.
    pub payload_change: Option<(f64, f64)>,
}

impl Default for Imperfections {
    fn default() -> Self {
        Imperfections {
            torque_limit: f64::INFINITY,
            torque_rate_limit: f64::INFINITY,
            delay_ticks: 0,
            pose_noise: Vec3::zeros(),
            velocity_noise: Vec3::zeros(),
            disturbance: Disturbance::none(),
            payload_change: None,
        }
    }
}

/// A robot under control: true plant, optional base controller, state, clock and imperfections.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ClosedLoop {
    /// The plant with the true parameters.
    pub plant: Plant,
    /// The base controller on the nominal model; `None` applies [`Command::torque`] alone.
    pub controller: Option<BaseController>,
    /// The current state.
    pub state: State,
    /// The current time, s.
    pub time: f64,
    /// Control period, s.
    pub control_dt: f64,
    /// RK4 substeps per control period.
    pub substeps: usize,
    imperfections: Imperfections,
    /// The last `delay_ticks` states, oldest at `history_head`.
    history: Vec<State>,
    history_head: usize,
    previous_u: Option<Vec4>,
    payload_changed: bool,
    noise: ChaCha8Rng,
}

impl ClosedLoop {
    /// A robot at rest at home at t = 0 with no imperfections.
    pub fn new(
        plant: Plant,
        controller: Option<BaseController>,
        control_dt: f64,
        substeps: usize,
    ) -> Self {
        ClosedLoop {
            plant,
            controller,
            state: State::default(),
            time: 0.0,
            control_dt,
            substeps,
            imperfections: Imperfections::default(),
            history: Vec::new(),
            history_head: 0,
            previous_u: None,
            payload_changed: false,
            noise: ChaCha8Rng::seed_from_u64(0),
        }
    }

    /// Starts an episode at `state`, t = 0, with `imperfections`; the measurement noise draws from
    /// a stream seeded with `noise_seed`.
    pub fn restart(&mut self, state: State, imperfections: Imperfections, noise_seed: u64) {
        self.state = state;
        self.time = 0.0;
        self.history.clear();
        self.history.resize(imperfections.delay_ticks, state);
        self.history_head = 0;
        self.previous_u = None;
        self.payload_changed = false;
        self.noise = ChaCha8Rng::seed_from_u64(noise_seed);
        self.imperfections = imperfections;
        if let Some(c) = self.controller.as_mut() {
            c.restart();
        }
        self.plant.set_external_wrench(Vec3::zeros());
    }

    /// The imperfections in force.
    pub fn imperfections(&self) -> &Imperfections {
        &self.imperfections
    }

    /// Whether the delay history matches the imperfections (always, except in a corrupted
    /// snapshot).
    pub(crate) fn is_consistent(&self) -> bool {
        self.history.len() == self.imperfections.delay_ticks
            && (self.history.is_empty() || self.history_head < self.history.len())
    }

    /// The state as the (delayed) sensors see it now, before noise.
    pub fn delayed_state(&self) -> State {
        if self.history.is_empty() {
            self.state
        } else {
            self.history[self.history_head]
        }
    }

    /// Puts the elastic plant's cables in static equilibrium at the current pose, each carrying
    /// the tension that holds the true platform still (the distribution of §7 with the plant's
    /// true parameters). No effect on the rigid plants, whose tensions follow from the torques.
    pub fn hold_in_equilibrium(&mut self) {
        let (j, jdx) = self.plant.jacobian_terms(&self.state);
        let hold = distribute(
            self.plant.params(),
            &j,
            &jdx,
            &self.state.vel,
            &Vec3::zeros(),
        );
        let state = self.state;
        self.plant.pretension(&state, &hold.tension);
    }

    /// Runs one control period with `command` and advances the plant.
    pub fn tick(&mut self, reference: &Reference, command: &Command) -> Tick {
        let mut geometry = None;
        let control = self.control(reference, command, &mut geometry);
        let (eval, next) = self.advance(&control, geometry.as_ref());
        self.finish_tick(&control, &eval, next)
    }

    /// The plant's part of [`ClosedLoop::tick`]: its evaluation at the current state under
    /// `control.u` and its state one control period later; `geometry`, where known, is the exact
    /// rigid plant's geometry at the current state (as [`ClosedLoop::control`] leaves it).
    pub(crate) fn advance(
        &self,
        control: &Control,
        geometry: Option<&Geometry>,
    ) -> (Evaluation, State) {
        match geometry {
            Some(g) => self.plant.evaluate_and_advance_at(
                &self.state,
                &control.u,
                self.control_dt,
                self.substeps,
                g,
            ),
            None => self.plant.evaluate_and_advance(
                &self.state,
                &control.u,
                self.control_dt,
                self.substeps,
            ),
        }
    }

    /// The first half of [`ClosedLoop::tick`], up to the plant: the imperfections in force now,
    /// the measurement, the reference and the controller's torques. [`ClosedLoop::advance`] and
    /// [`ClosedLoop::finish_tick`] complete the tick; the split lets a batch advance several
    /// robots' plants together in between. `geometry` is the exact rigid plant's geometry at the
    /// current state if the caller has it; where the controller shares it and the caller has
    /// not, it is computed into `geometry` (the plant's advance takes it; a slot of the
    /// caller's spares a copy).
    pub(crate) fn control(
        &mut self,
        reference: &Reference,
        command: &Command,
        geometry: &mut Option<Geometry>,
    ) -> Control {
        let t = self.time;
        let imp = &self.imperfections;
        if let Some((when, delta)) = imp.payload_change {
            if !self.payload_changed && t >= when {
                self.payload_changed = true;
                // The change is validated against the sampled masses; keep a floor regardless.
                let mass = (self.plant.params().mass + delta).max(MIN_MASS);
                self.plant.set_mass(mass).ok();
            }
        }
        if imp.disturbance.kind != DisturbanceKind::None {
            self.plant.set_external_wrench(imp.disturbance.at(t));
        }
        let mut measured = self.delayed_state();
        // Each noise is drawn only where it is set, the pose's first: without velocity noise
        // the stream and every figure stay as they are.
        add_gaussian(&mut measured.pose, &imp.pose_noise, &mut self.noise);
        add_gaussian(&mut measured.vel, &imp.velocity_noise, &mut self.noise);
        let r = reference.sample(t);
        // The controller measures the true state and models the true geometry: it shares the
        // plant's cable terms at this state instead of computing them again.
        let shares = self.controller.as_ref().is_some_and(|c| {
            self.history.is_empty()
                && imp.pose_noise == Vec3::zeros()
                && imp.velocity_noise == Vec3::zeros()
                && c.model.kind() == PlantKind::Rigid
                && same_geometry(c.model.params(), self.plant.params())
        });
        if shares && geometry.is_none() {
            *geometry = self.plant.rigid_geometry(&self.state);
        }
        let (mut u, feasible, law_cmd) = match self.controller.as_mut() {
            Some(c) => {
                c.floor_raise = command.pretension;
                if let (Some(ticks), Some(o)) = (command.observer_delay_ticks, c.observer.as_mut())
                {
                    o.set_delay_ticks(ticks);
                }
                let out = match geometry.as_ref().filter(|_| shares) {
                    Some(g) => c.compute_with(
                        &measured,
                        &r,
                        &command.residual_acc,
                        self.control_dt,
                        &g.jacobian(),
                        &g.jdot_xdot(),
                    ),
                    None => c.compute(&measured, &r, &command.residual_acc, self.control_dt),
                };
                (
                    out.distribution.u + command.torque,
                    out.distribution.feasible,
                    out.law_cmd,
                )
            }
            None => (command.torque, true, Vec3::zeros()),
        };
        u = u.map(|v| v.max(-imp.torque_limit).min(imp.torque_limit));
        if let Some(prev) = self.previous_u {
            let step = imp.torque_rate_limit * self.control_dt;
            // max/min, not clamp: a NaN bound (torques of a diverged tick) must not panic.
            u = u.zip_map(&prev, |v, p| v.max(p - step).min(p + step));
        }
        self.previous_u = Some(u);
        Control {
            reference: r,
            u,
            feasible,
            law_cmd,
        }
    }

    /// The second half of [`ClosedLoop::tick`]: `eval` and `next` are the plant's evaluation at
    /// the current state under `control.u` and its state one control period later.
    pub(crate) fn finish_tick(
        &mut self,
        control: &Control,
        eval: &Evaluation,
        next: State,
    ) -> Tick {
        let tick = Tick {
            reference: control.reference,
            error: control.reference.pose - self.state.pose,
            u: control.u,
            tension: eval.tension,
            drum_speed: eval.drum_speed,
            slack: eval.slack,
            feasible: control.feasible,
            law_cmd: control.law_cmd,
        };
        if let Some(c) = self.controller.as_mut() {
            c.observe_tension(&eval.tension, self.control_dt);
        }
        if !self.history.is_empty() {
            self.history[self.history_head] = self.state;
            self.history_head = (self.history_head + 1) % self.history.len();
        }
        self.state = next;
        self.time += self.control_dt;
        tick
    }
}

/// What [`ClosedLoop::control`] decided for a tick, which the plant then carries out.
#[derive(Clone, Copy, Default)]
pub(crate) struct Control {
    reference: RefSample,
    /// The motor torques to hold over the tick, N·m.
    pub(crate) u: Vec4,
    feasible: bool,
    law_cmd: Vec3,
}

/// Whether two robots have the same anchors and attachments, hence the same cable geometry at
/// every pose.
#[inline]
fn same_geometry(a: &RobotParams, b: &RobotParams) -> bool {
    // `&`, not `&&`: sixteen comparisons without a branch each.
    (0..4).fold(true, |same, i| {
        same & (a.anchors[i].x == b.anchors[i].x)
            & (a.anchors[i].y == b.anchors[i].y)
            & (a.attachments[i].x == b.attachments[i].x)
            & (a.attachments[i].y == b.attachments[i].y)
    })
}

/// The smallest true mass a payload change can leave, kg.
pub const MIN_MASS: f64 = 0.1;
/// Adds to `value` a draw of zero-mean Gaussian noise of standard deviations `std` from
/// `noise`; where `std` is zero, leaves it as it is and draws nothing.
fn add_gaussian(value: &mut Vec3, std: &Vec3, noise: &mut ChaCha8Rng) {
    if *std != Vec3::zeros() {
        *value += Vec3::from_fn(|i, _| std[i] * noise.sample::<f64, _>(StandardNormal));
    }
}
