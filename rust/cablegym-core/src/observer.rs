//! An extended-state observer of the lumped task-space disturbance (active disturbance rejection,
//! ADRC), with compensation of a known measurement delay.
//!
//! The base controller plans the tensions for a task-space acceleration command `u` on its
//! nominal model, so per axis the platform obeys `Ẍ = u + d`, where `d` lumps every difference
//! between the robot and the model: the load and inertia error, friction, an external wrench,
//! elastic cables, a saturated distribution. From the measured velocity `v_m` the observer
//! estimates `d`:
//!
//! `v̂' = u(t − D) + d̂ + l₁ (v_m − v̂)`, `d̂' = l₂ (v_m − v̂)`, with `l₁ = 2ω`, `l₂ = ω²`,
//!
//! both error poles at `−ω` (the bandwidth). The estimation error `e_d = d − d̂` obeys
//! `ë_d + 2ω ė_d + ω² e_d = d̈ + 2ω ḋ`: a constant `d` is estimated without error and a ramp of
//! slope `a` with a steady lag of `2a/ω`. The controller subtracts `d̂` from its command.
//!
//! The sensors see the robot `D` late. The observer is driven by the command of `D` ago (so that
//! its input and its measurement belong to the same instant), and the controller is given the
//! state predicted forward to now over the commands since, `v = v_m + Σ (u_k + d̂) dt` and the
//! pose likewise (a Smith predictor on the double integrator).
//!
//! The bandwidth may be scheduled on the platform's mass, estimated from the vertical
//! disturbance (a [`BandwidthSchedule`]): `m̂ = m₀ (u_y + g) / (u_y + g + d̂_y)`, with `m₀` the
//! mass the planner realises the command `u` on. The planner also models the drums' inertia
//! reflected to the platform, `m_r` (MODEL.md §3: 0.484 kg in y at home), so a platform of
//! mass `m` shows `d_y = (m₀ − m)(u_y + g)/(m + m_r)` and the estimate reads
//! `m̂ = m₀ (m + m_r)/(m₀ + m_r)`, pulled toward `m₀` (0.82 kg for 0.5, 3.76 kg for 4.0, with
//! `m₀` = 2.5): a schedule's masses are in the estimate's terms. The elastic cables bound the
//! bandwidth of a light platform, not of a heavy one (docs/hard_classical.md).
//!
//! The planner's mass may follow the same estimate (a [`MassAdaptation`]): planning on `m_p`,
//! the loop's gain is `(m_p + m_r)/(m + m_r)`, and `m̂ = m_p` only where `m_p = m`, so the
//! adaptation settles on the true mass. It keeps the gain near the nominal design's, where a
//! payload dropped from a light platform would multiply it (a 0.34 kg platform planned on 2.5 kg
//! sees 3.6 times the command the law meant in y, 4.3 times in x).

use crate::identify::DelayIdentifier;
use crate::Vec3;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// The largest disturbance estimate, m/s², m/s², rad/s² per component: an anti-windup bound
/// (gravity is 9.81 m/s²; a saturated distribution must not wind the estimate up without end).
pub const ESTIMATE_LIMIT: f64 = 50.0;

/// The time constant with which a scheduled bandwidth rises, s (it falls at once).
pub const SCHEDULE_RISE_TIME: f64 = 0.5;

/// A bandwidth scheduled on the estimated mass: the observer's own bandwidth up to
/// `light_mass`, `heavy_bandwidth` from `heavy_mass` on, linear in between.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BandwidthSchedule {
    /// The bandwidth from `heavy_mass` on, rad/s.
    pub heavy_bandwidth: f64,
    /// The estimated mass up to which the observer keeps its own bandwidth, kg.
    pub light_mass: f64,
    /// The estimated mass from which it runs at `heavy_bandwidth`, kg (> `light_mass`).
    pub heavy_mass: f64,
    /// The controller's nominal mass `m₀`, kg.
    pub nominal_mass: f64,
    /// Gravity along −y, m/s² (0 without gravity: the mass is then estimated only while the
    /// vertical command accelerates the platform upward by more than 1 m/s², [`mass_estimate`]).
    pub gravity: f64,
}

/// The platform's mass implied by the vertical disturbance estimate `d_y` under the vertical
/// command `u_y`, for a planner that realised it on `planned_mass` under gravity `gravity`, kg;
/// `None` where the vertical force is too small to tell.
pub fn mass_estimate(planned_mass: f64, gravity: f64, d_y: f64, u_y: f64) -> Option<f64> {
    let planned = u_y + gravity;
    let realised = planned + d_y;
    // Below 1 m/s² of planned or realised vertical acceleration the ratio is noise.
    (planned > 1.0 && realised > 1.0).then(|| planned_mass * planned / realised)
}

impl BandwidthSchedule {
    /// The bandwidth for the estimated mass `mass`, given the observer's own `bandwidth`.
    pub fn bandwidth(&self, bandwidth: f64, mass: f64) -> f64 {
        let share =
            ((mass - self.light_mass) / (self.heavy_mass - self.light_mass)).clamp(0.0, 1.0);
        bandwidth + share * (self.heavy_bandwidth - bandwidth)
    }
}

/// The planner's mass stays below this share of the nominal mass (an anti-windup bound: a
/// saturated distribution or a slack cable must not drive it without end).
pub const ADAPTED_MASS_MAX_SHARE: f64 = 3.0;

/// The mass the planner realises the command on, following the observer's estimate of the
/// platform's mass ([`mass_estimate`] on the mass planned so far) with a first-order lag.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MassAdaptation {
    /// The lag's time constant, s.
    pub time_constant: f64,
    /// The controller's nominal mass `m₀`, kg: the planner's at the start of an episode.
    pub nominal_mass: f64,
    /// Gravity along −y, m/s² (0 without gravity: the mass is then estimated only while the
    /// vertical command accelerates the platform upward by more than 1 m/s², [`mass_estimate`]).
    pub gravity: f64,
    /// The lightest mass the planner adapts to, kg (below [`ADAPTED_MASS_MAX_SHARE`] times the
    /// nominal mass).
    pub min_mass: f64,
    /// The planner's mass now, kg.
    mass: f64,
}

impl MassAdaptation {
    /// An adaptation with lag `time_constant` (s) from `nominal_mass` (kg) under `gravity`, down
    /// to `min_mass` kg.
    pub fn new(time_constant: f64, nominal_mass: f64, gravity: f64, min_mass: f64) -> Self {
        let mut adaptation = MassAdaptation {
            time_constant,
            nominal_mass,
            gravity,
            min_mass,
            mass: nominal_mass,
        };
        adaptation.restart();
        adaptation
    }

    /// Starts an episode on the nominal mass (or the lightest allowed, if heavier).
    pub fn restart(&mut self) {
        self.mass = self.nominal_mass.max(self.min_mass);
    }

    /// The heaviest mass the planner adapts to, kg.
    pub fn max_mass(&self) -> f64 {
        ADAPTED_MASS_MAX_SHARE * self.nominal_mass
    }

    /// The planner's mass now, kg.
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// Moves the planner's mass over `dt` toward `estimate`, the platform's mass estimated on
    /// the current one; where it cannot be told (`None`), it stays.
    fn follow(&mut self, estimate: Option<f64>, dt: f64) {
        if let Some(target) = estimate {
            let target = target.clamp(self.min_mass, self.max_mass());
            self.mass += (target - self.mass) * (dt / self.time_constant).min(1.0);
        }
    }
}

/// Evidence of the sensors' delay in the disturbance estimate.
///
/// An observer that assumes a delay `D̂` where the sensors' is `D` is driven by `u(t − D̂)` while
/// its measurement answers `u(t − D)`, so its estimate takes up the difference:
/// `d̂ = H·(d + u(t − D) − u(t − D̂)) ≈ H·d + (D̂ − D)·H·Δu`, with `H = ω²/(s + ω)²` the
/// estimate's response, `Δu` the change per tick of the law's part of the applied command (the
/// part that does not cancel `d̂` itself) and delays in ticks. The evidence passes `Δu` through
/// `H` (the regressor `x`, once for every band), and in each [`EvidenceBand`] high-passes `x` and
/// `y = d̂` over the band's `high_pass` s (removing the load and the slow disturbances) and
/// regresses `y` on `x` over a fading memory: accumulating
/// `D̂·|x|² − x·y` over `|x|²` estimates `D` whatever `D̂` was when each sample was taken. On a
/// rigid double integrator the estimate is exact (a test below); on elastic cables the cables'
/// lag reads as more delay in a high band and disturbances in phase with the command's rate
/// (friction) as less in a low one, which is why it is an observation for a policy to weigh
/// (`observe_delay_evidence`) rather than an assumption the observer adopts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DelayEvidence {
    /// The memory over which the evidence fades, s.
    pub memory: f64,
    /// The law's part of the last `max_ticks + 1` applied commands, oldest first.
    laws: VecDeque<Vec3>,
    /// The law's part of the applied command of the last tick.
    previous: Vec3,
    /// `Δu` through the two first-order stages of `H`: the regressor `x`, before the bands'
    /// high-passes.
    stages: [Vec3; 2],
    /// The regression of each band.
    bands: Vec<EvidenceBand>,
    /// Time since the restart, s.
    elapsed: f64,
}

/// One band of the [`DelayEvidence`]: the regression of the estimate on the regressor, both
/// high-passed over `high_pass` s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvidenceBand {
    /// The time constant of the high-pass, s.
    pub high_pass: f64,
    /// The slow parts of `x` and `y` that the regression leaves out.
    slow_x: Vec3,
    slow_y: Vec3,
    /// `Σ |x|²` and `Σ (D̂·|x|² − x·y)` over the fading memory.
    energy: f64,
    evidence: f64,
}

impl EvidenceBand {
    fn new(high_pass: f64) -> Self {
        EvidenceBand {
            high_pass,
            slow_x: Vec3::zeros(),
            slow_y: Vec3::zeros(),
            energy: 0.0,
            evidence: 0.0,
        }
    }
}

/// The time over which the evidence's slow parts follow its signals at the start of an episode
/// (the start's transients are no evidence), s; estimates are given from twice this on.
pub const EVIDENCE_WARMUP: f64 = 0.5;

impl DelayEvidence {
    /// Evidence in one band per high-pass time constant of `high_passes` (s), with a memory of
    /// `memory` s, for assumed delays of up to `max_ticks` ticks.
    pub fn new(high_passes: &[f64], memory: f64, max_ticks: usize) -> Self {
        DelayEvidence {
            memory,
            laws: VecDeque::from(vec![Vec3::zeros(); max_ticks + 1]),
            previous: Vec3::zeros(),
            stages: [Vec3::zeros(); 2],
            bands: high_passes.iter().map(|&h| EvidenceBand::new(h)).collect(),
            elapsed: 0.0,
        }
    }

    /// Forgets everything (an episode starts).
    pub fn restart(&mut self) {
        let high_passes: Vec<f64> = self.bands.iter().map(|b| b.high_pass).collect();
        *self = DelayEvidence::new(&high_passes, self.memory, self.laws.len() - 1);
    }

    /// The delay each band implies, ticks (continuous), from `2·EVIDENCE_WARMUP` on.
    pub fn estimates(&self) -> impl Iterator<Item = Option<f64>> + '_ {
        let ready = self.elapsed >= 2.0 * EVIDENCE_WARMUP;
        self.bands
            .iter()
            .map(move |b| (ready && b.energy > 0.0).then(|| b.evidence / b.energy))
    }

    /// Takes the tick's command `law` (its law's part), the estimate `d̂` after the tick's
    /// correction and the assumed delay (ticks) and bandwidth under which it was made, over `dt`.
    fn update(&mut self, law: &Vec3, estimate: &Vec3, assumed: usize, bandwidth: f64, dt: f64) {
        self.laws.push_back(*law);
        self.laws.pop_front();
        let applied = self.laws[self.laws.len() - 1 - assumed.min(self.laws.len() - 1)];
        let change = applied - self.previous;
        self.previous = applied;
        let gain = (bandwidth * dt).min(1.0);
        self.stages[0] += (change - self.stages[0]) * gain;
        let inner = self.stages[0];
        self.stages[1] += (inner - self.stages[1]) * gain;
        let regressor = self.stages[1];
        let warming = self.elapsed < EVIDENCE_WARMUP;
        let fade = (-dt / self.memory).exp();
        for band in self.bands.iter_mut() {
            let slow = if warming {
                1.0
            } else {
                (dt / band.high_pass).min(1.0)
            };
            band.slow_x += (regressor - band.slow_x) * slow;
            band.slow_y += (estimate - band.slow_y) * slow;
            let (x, y) = (regressor - band.slow_x, estimate - band.slow_y);
            let (xx, xy) = (x.norm_squared(), x.dot(&y));
            if !warming && xx.is_finite() && xy.is_finite() {
                band.energy = fade * band.energy + xx;
                band.evidence = fade * band.evidence + assumed as f64 * xx - xy;
            }
        }
        self.elapsed += dt;
    }

    /// Where the assumed delay changed to `assumed`: the next applied command is of another age,
    /// so its change is no evidence.
    fn skip_change(&mut self, assumed: usize) {
        let next = self.laws.len() - assumed.min(self.laws.len() - 1);
        if let Some(u) = self.laws.get(next) {
            self.previous = *u;
        }
    }
}

/// The disturbance observer of one robot's base controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DisturbanceObserver {
    /// Bandwidth `ω`, rad/s: both poles of the estimation error at `−ω` (without a schedule, or
    /// while the estimated mass is light).
    pub bandwidth: f64,
    /// The schedule of the bandwidth on the estimated mass, if any.
    #[serde(default)]
    pub schedule: Option<BandwidthSchedule>,
    /// The bandwidth in use, rad/s.
    #[serde(default)]
    current_bandwidth: f64,
    /// The command the last propagation applied (that of `delay_ticks` ago), m/s², m/s², rad/s²:
    /// the command under which the estimate was made.
    #[serde(default)]
    last_applied: Vec3,
    /// The measurement delay the observer assumes, in control ticks (at most `max_delay_ticks`).
    pub delay_ticks: usize,
    /// The longest delay it may be set to ([`DisturbanceObserver::set_delay_ticks`]), ticks: the
    /// length of its command history (never below `delay_ticks`).
    #[serde(default)]
    max_delay_ticks: usize,
    /// The estimate `v̂` of the (delayed) measured velocity, m/s, m/s, rad/s.
    velocity: Vec3,
    /// The disturbance estimate `d̂`, m/s², m/s², rad/s².
    estimate: Vec3,
    /// The commands of the last `max_delay_ticks` ticks, oldest first.
    commands: VecDeque<Vec3>,
    /// Whether the observer has seen a measurement since its restart.
    started: bool,
    /// Evidence of the sensors' delay it gathers, if any.
    #[serde(default)]
    pub evidence: Option<DelayEvidence>,
    /// The identifier of the sensors' delay whose estimate it assumes, if any.
    #[serde(default)]
    pub identifier: Option<DelayIdentifier>,
    /// The planner's mass following the estimate, if it does.
    #[serde(default)]
    pub mass_adaptation: Option<MassAdaptation>,
}

/// What the observer gives the controller at a tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The pose predicted for now, m, m, rad.
    pub pose: Vec3,
    /// The velocity predicted for now, m/s, m/s, rad/s.
    pub vel: Vec3,
    /// The disturbance estimate `d̂`, m/s², m/s², rad/s².
    pub disturbance: Vec3,
}

impl DisturbanceObserver {
    /// An observer of bandwidth `bandwidth` (rad/s) assuming a delay of `delay_ticks` ticks.
    pub fn new(bandwidth: f64, delay_ticks: usize) -> Self {
        let mut observer = DisturbanceObserver {
            bandwidth,
            schedule: None,
            current_bandwidth: bandwidth,
            last_applied: Vec3::zeros(),
            delay_ticks,
            max_delay_ticks: delay_ticks,
            velocity: Vec3::zeros(),
            estimate: Vec3::zeros(),
            commands: VecDeque::with_capacity(delay_ticks + 1),
            started: false,
            evidence: None,
            identifier: None,
            mass_adaptation: None,
        };
        observer.restart();
        observer
    }

    /// The observer with its bandwidth scheduled on the estimated mass.
    pub fn with_schedule(mut self, schedule: BandwidthSchedule) -> Self {
        self.schedule = Some(schedule);
        self
    }

    /// The observer whose estimate the planner's mass follows.
    pub fn with_mass_adaptation(mut self, adaptation: MassAdaptation) -> Self {
        self.mass_adaptation = Some(adaptation);
        self.restart();
        self
    }

    /// The mass the planner realises the command on now, kg; `None` without a mass adaptation
    /// (the nominal mass).
    pub fn planner_mass(&self) -> Option<f64> {
        self.mass_adaptation.as_ref().map(MassAdaptation::mass)
    }

    /// The observer with room to assume delays of up to `max_delay_ticks` ticks (at least its
    /// own), so that [`DisturbanceObserver::set_delay_ticks`] can change its assumption.
    pub fn with_max_delay_ticks(mut self, max_delay_ticks: usize) -> Self {
        self.max_delay_ticks = max_delay_ticks.max(self.delay_ticks);
        self.restart();
        self
    }

    /// The observer gathering evidence of the sensors' delay.
    pub fn with_evidence(mut self, evidence: DelayEvidence) -> Self {
        self.evidence = Some(evidence);
        self
    }

    /// The observer assuming the delay `identifier` identifies, once it does (with room for the
    /// longest it can).
    pub fn with_identifier(mut self, identifier: DelayIdentifier) -> Self {
        let longest = identifier.max_delay_ticks.max(self.max_delay_ticks);
        self.identifier = Some(identifier);
        self.with_max_delay_ticks(longest)
    }

    /// This tick's dither of the command, m/s², m/s², rad/s² (zero without an identifier): the
    /// controller adds it to the command it records.
    pub fn excitation(&mut self) -> Vec3 {
        self.identifier
            .as_mut()
            .map_or(Vec3::zeros(), DelayIdentifier::excitation)
    }

    /// The delay each band's evidence implies, ticks (None before there is any); nothing
    /// without evidence.
    pub fn delay_evidence(&self) -> impl Iterator<Item = Option<f64>> + '_ {
        self.evidence.iter().flat_map(DelayEvidence::estimates)
    }

    /// Assumes a delay of `ticks` from the next tick on (at most `max_delay_ticks`): the
    /// propagation takes the command of that long ago and the prediction runs over the commands
    /// since, both from the history the observer keeps.
    pub fn set_delay_ticks(&mut self, ticks: usize) {
        let ticks = ticks.min(self.commands.len());
        if ticks != self.delay_ticks {
            self.evidence.iter_mut().for_each(|e| e.skip_change(ticks));
        }
        self.delay_ticks = ticks;
    }

    /// The bandwidth in use now, rad/s.
    pub fn current_bandwidth(&self) -> f64 {
        self.current_bandwidth
    }

    /// Starts an episode: no estimate, no past commands (a robot held at rest was commanded 0).
    pub fn restart(&mut self) {
        self.velocity = Vec3::zeros();
        self.estimate = Vec3::zeros();
        self.current_bandwidth = self.bandwidth;
        self.last_applied = Vec3::zeros();
        self.commands.clear();
        let length = self.max_delay_ticks.max(self.delay_ticks);
        self.commands
            .extend(std::iter::repeat_n(Vec3::zeros(), length));
        self.started = false;
        self.evidence.iter_mut().for_each(DelayEvidence::restart);
        self.identifier
            .iter_mut()
            .for_each(DelayIdentifier::restart);
        self.mass_adaptation
            .iter_mut()
            .for_each(MassAdaptation::restart);
    }

    /// The disturbance estimate `d̂` now.
    pub fn disturbance(&self) -> Vec3 {
        self.estimate
    }

    /// The platform's mass the disturbance estimate so far implies, on the mass the planner used
    /// (the adapted one, else the nominal), kg; `None` without a schedule or an adaptation, or
    /// where the vertical force is too small to tell ([`mass_estimate`]).
    fn platform_mass(&self) -> Option<f64> {
        let (planned, gravity) = match (&self.mass_adaptation, &self.schedule) {
            (Some(a), _) => (a.mass, a.gravity),
            (None, Some(s)) => (s.nominal_mass, s.gravity),
            (None, None) => return None,
        };
        mass_estimate(planned, gravity, self.estimate.y, self.last_applied.y)
    }

    /// Corrects the estimate with the measured `pose` and `vel` (delayed by the sensors) over a
    /// control period `dt`, and predicts the pose and velocity now.
    pub fn observe(&mut self, pose: &Vec3, vel: &Vec3, dt: f64) -> Estimate {
        if !self.started {
            self.velocity = *vel;
            self.started = true;
        }
        if let Some(identifier) = self.identifier.as_mut() {
            identifier.observe(vel, dt);
            if let Some(ticks) = identifier.estimate() {
                self.set_delay_ticks(ticks);
            }
        }
        // The mass behind the estimate so far moves the planner's and sets the bandwidth of this
        // tick's correction; where it cannot be told, both stay.
        let mass = self.platform_mass();
        if let Some(a) = self.mass_adaptation.as_mut() {
            a.follow(mass, dt);
        }
        if let Some(schedule) = &self.schedule {
            if let Some(mass) = mass {
                let target = schedule.bandwidth(self.bandwidth, mass);
                // Down at once, up over SCHEDULE_RISE_TIME: a slack cable lets the platform
                // sag, which reads as a heavier mass, and a bandwidth raised at once on a light
                // platform would excite the cables further.
                self.current_bandwidth = if target < self.current_bandwidth {
                    target
                } else {
                    self.current_bandwidth
                        + (target - self.current_bandwidth) * (dt / SCHEDULE_RISE_TIME).min(1.0)
                };
            }
        }
        let bandwidth = self.current_bandwidth;
        let innovation = vel - self.velocity;
        let gain = bandwidth * bandwidth * dt;
        // A NaN innovation (a diverged tick) stays NaN: the episode ends on its state.
        self.estimate =
            (self.estimate + innovation * gain).map(|d| d.clamp(-ESTIMATE_LIMIT, ESTIMATE_LIMIT));
        // The correction of v̂ is applied here, its propagation once the command is known.
        self.velocity += innovation * (2.0 * bandwidth * dt).min(1.0);
        let (mut p, mut v) = (*pose, *vel);
        let since = self.commands.len().saturating_sub(self.delay_ticks);
        for u in self.commands.iter().skip(since) {
            let a = u + self.estimate;
            p += v * dt + a * (0.5 * dt * dt);
            v += a * dt;
        }
        Estimate {
            pose: p,
            vel: v,
            disturbance: self.estimate,
        }
    }

    /// Records the command `u` decided at this tick (held over the next `dt`) and propagates the
    /// velocity estimate with the command of `delay_ticks` ago.
    pub fn record(&mut self, u: &Vec3, dt: f64) {
        self.commands.push_back(*u);
        // The history, of constant length since the restart, holds one command more now: this
        // one last, that of `delay_ticks` ago `delay_ticks` before it.
        let newest = self.commands.len() - 1;
        let applied = self.commands[newest.saturating_sub(self.delay_ticks)];
        self.commands.pop_front();
        self.last_applied = applied;
        self.velocity += (applied + self.estimate) * dt;
        // The command cancelled this tick's estimate: the law's part is the command plus it.
        let law = u + self.estimate;
        let (assumed, bandwidth) = (self.delay_ticks, self.current_bandwidth);
        for e in self.evidence.iter_mut() {
            e.update(&law, &self.estimate, assumed, bandwidth, dt);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit axis `ẍ = u + d(t)` under the command `u = −d̂ − 20 v` (a damped hold), measured
    /// `delay` ticks late; returns the largest |d − d̂| over the last second and the final d̂.
    fn run(d: impl Fn(f64) -> f64, bandwidth: f64, delay: usize, seconds: f64) -> (f64, f64) {
        let dt = 1e-3;
        let mut obs = DisturbanceObserver::new(bandwidth, delay);
        let (mut x, mut v) = (0.0, 0.0);
        let mut past = VecDeque::from(vec![(0.0, 0.0); delay]);
        let mut worst: f64 = 0.0;
        let steps = (seconds / dt) as usize;
        for k in 0..steps {
            let t = k as f64 * dt;
            past.push_back((x, v));
            let (xm, vm) = past.pop_front().unwrap();
            let est = obs.observe(&Vec3::new(xm, 0.0, 0.0), &Vec3::new(vm, 0.0, 0.0), dt);
            let u = -est.disturbance.x - 20.0 * est.vel.x;
            obs.record(&Vec3::new(u, 0.0, 0.0), dt);
            if t > seconds - 1.0 {
                worst = worst.max((d(t - delay as f64 * dt) - est.disturbance.x).abs());
            }
            // Exact over the tick for a constant acceleration.
            let a = u + d(t);
            x += v * dt + 0.5 * a * dt * dt;
            v += a * dt;
        }
        (worst, obs.disturbance().x)
    }

    #[test]
    fn observer_converges_on_a_constant_disturbance() {
        let (worst, last) = run(|_| 3.0, 40.0, 0, 3.0);
        assert!(worst < 1e-6, "|d − d̂| = {worst} after 2 s");
        assert!((last - 3.0).abs() < 1e-6);
    }

    #[test]
    fn observer_tracks_a_ramp_with_the_lag_two_slope_over_bandwidth() {
        let (slope, bandwidth) = (2.0, 40.0);
        let (worst, _) = run(|t| slope * t, bandwidth, 0, 3.0);
        let lag = 2.0 * slope / bandwidth;
        // The Euler discretisation adds O(ω dt) to the continuous lag 2a/ω.
        assert!(
            (worst - lag).abs() < 0.1 * lag,
            "lag {worst}, not 2a/ω = {lag}"
        );
    }

    #[test]
    fn observer_with_the_delay_of_the_sensors_converges_and_predicts_the_present() {
        // 4 ticks of delay, known to the observer: the estimate converges on the constant load.
        let (worst, _) = run(|_| -2.0, 40.0, 4, 3.0);
        assert!(worst < 1e-6, "|d − d̂| = {worst}");
        // The prediction: a robot accelerating at u + d = 1 m/s² from rest, measured 3 ticks late.
        let dt = 1e-3;
        let mut obs = DisturbanceObserver::new(40.0, 3);
        for _ in 0..3 {
            obs.record(&Vec3::new(1.0, 0.0, 0.0), dt);
        }
        let est = obs.observe(&Vec3::zeros(), &Vec3::zeros(), dt);
        assert!((est.vel.x - 3.0 * dt).abs() < 1e-12);
        assert!((est.pose.x - 0.5 * (3.0 * dt) * (3.0 * dt)).abs() < 1e-12);
    }

    #[test]
    fn room_for_longer_delays_changes_nothing_at_the_same_delay() {
        // The same run with a history of 3 ticks and of 8 ticks, both assuming 3.
        let mut plain = DisturbanceObserver::new(60.0, 3);
        let mut roomy = DisturbanceObserver::new(60.0, 3).with_max_delay_ticks(8);
        for k in 0..200 {
            let x = Vec3::new((k as f64 * 0.1).sin(), 0.0, 0.0);
            let (a, b) = (plain.observe(&x, &x, 1e-3), roomy.observe(&x, &x, 1e-3));
            assert_eq!(
                (a.pose, a.vel, a.disturbance),
                (b.pose, b.vel, b.disturbance)
            );
            let u = Vec3::new((k as f64 * 0.37).cos(), 1.0, 0.0);
            plain.record(&u, 1e-3);
            roomy.record(&u, 1e-3);
        }
    }

    #[test]
    fn an_observer_set_to_the_true_delay_mid_run_converges_on_it() {
        // Sensors 4 ticks late, the observer assuming 1 tick for the first second, then told 4:
        // the estimate of a constant load becomes exact, as if it had assumed 4 throughout.
        let dt = 1e-3;
        let mut obs = DisturbanceObserver::new(40.0, 1).with_max_delay_ticks(6);
        let (mut x, mut v, d) = (0.0, 0.0, 1.5);
        let mut past = VecDeque::from(vec![(0.0, 0.0); 4]);
        for k in 0..3000 {
            if k == 1000 {
                obs.set_delay_ticks(4);
            }
            past.push_back((x, v));
            let (xm, vm) = past.pop_front().unwrap();
            let est = obs.observe(&Vec3::new(xm, 0.0, 0.0), &Vec3::new(vm, 0.0, 0.0), dt);
            let u = -est.disturbance.x - 20.0 * est.vel.x - 100.0 * est.pose.x;
            obs.record(&Vec3::new(u, 0.0, 0.0), dt);
            let a = u + d;
            x += v * dt + 0.5 * a * dt * dt;
            v += a * dt;
        }
        assert_eq!(obs.delay_ticks, 4);
        assert!(
            (obs.disturbance().x - d).abs() < 1e-6,
            "{}",
            obs.disturbance().x
        );
        // Beyond its history the assumption stops at the longest delay it has room for.
        obs.set_delay_ticks(9);
        assert_eq!(obs.delay_ticks, 6);
    }

    /// A unit axis `ẍ = u + d` with a constant load `d`, tracking a sinusoid of 0.1 m and 2 s
    /// with `u = a_ref − d̂ + 400 (x_ref − x̂) + 40 (v_ref − v̂)` under an observer assuming
    /// `assumed` ticks, the sensors `delay` ticks late; the evidence's estimate after 6 s.
    fn evidence_of(delay: usize, assumed: usize, high_pass: f64) -> f64 {
        let dt = 1e-3;
        let mut obs = DisturbanceObserver::new(80.0, assumed)
            .with_max_delay_ticks(8)
            .with_evidence(DelayEvidence::new(&[high_pass], 5.0, 8));
        let (mut x, mut v, d) = (0.0, 0.0, 0.7);
        let mut past = VecDeque::from(vec![(0.0, 0.0); delay]);
        let w = std::f64::consts::TAU / 2.0;
        for k in 0..6000 {
            let t = k as f64 * dt;
            past.push_back((x, v));
            let (xm, vm) = past.pop_front().unwrap();
            let est = obs.observe(&Vec3::new(xm, 0.0, 0.0), &Vec3::new(vm, 0.0, 0.0), dt);
            let (r, rv, ra) = (
                0.1 * (w * t).sin(),
                0.1 * w * (w * t).cos(),
                -0.1 * w * w * (w * t).sin(),
            );
            let u = ra - est.disturbance.x + 400.0 * (r - est.pose.x) + 40.0 * (rv - est.vel.x);
            obs.record(&Vec3::new(u, 0.0, 0.0), dt);
            let a = u + d;
            x += v * dt + 0.5 * a * dt * dt;
            v += a * dt;
        }
        let estimate = obs.delay_evidence().next().flatten();
        estimate.unwrap()
    }

    #[test]
    fn the_delay_evidence_finds_the_sensors_delay_on_a_double_integrator() {
        // Whatever the observer assumes, in both bands.
        for (delay, assumed) in [(2, 3), (5, 3), (3, 3), (4, 0)] {
            for high_pass in [0.03, 0.3] {
                let estimate = evidence_of(delay, assumed, high_pass);
                assert!(
                    (estimate - delay as f64).abs() < 0.05,
                    "{estimate} for {delay}"
                );
            }
        }
    }

    const SCHEDULE: BandwidthSchedule = BandwidthSchedule {
        heavy_bandwidth: 320.0,
        light_mass: 1.6,
        heavy_mass: 2.0,
        nominal_mass: 2.5,
        gravity: 9.8,
    };

    #[test]
    fn the_schedule_reads_the_mass_from_the_vertical_disturbance() {
        // d_y = (m₀/m − 1)(u_y + g) on a platform of mass m without reflected drum inertia.
        for (mass, u_y) in [(4.0, 0.5), (1.5, -2.0), (2.5, 0.0)] {
            let d_y = (2.5 / mass - 1.0) * (u_y + 9.8);
            let estimate =
                mass_estimate(SCHEDULE.nominal_mass, SCHEDULE.gravity, d_y, u_y).unwrap();
            assert!((estimate - mass).abs() < 1e-12, "{estimate} for {mass} kg");
        }
        // A platform in free fall (no vertical force planned) tells nothing.
        assert_eq!(
            mass_estimate(SCHEDULE.nominal_mass, SCHEDULE.gravity, 0.0, -9.8),
            None
        );
        assert_eq!(SCHEDULE.bandwidth(80.0, 1.0), 80.0);
        assert_eq!(SCHEDULE.bandwidth(80.0, 1.8), 200.0);
        assert_eq!(SCHEDULE.bandwidth(80.0, 5.0), 320.0);
    }

    /// A vertical axis `ÿ = (m₀/m)(u + g) − g + w(t)` (the planner's nominal mass m₀ = 2.5 kg)
    /// held at 0 by `u = −d̂ − 400 y − 40 ẏ` under the scheduled observer; the bandwidth at
    /// each millisecond tick of `seconds`.
    fn scheduled_bandwidths(mass: f64, w: impl Fn(f64) -> f64, seconds: usize) -> Vec<f64> {
        let dt = 1e-3;
        let mut obs = DisturbanceObserver::new(80.0, 0).with_schedule(SCHEDULE);
        let (mut y, mut v) = (0.0, 0.0);
        let mut out = Vec::new();
        for k in 0..seconds * 1000 {
            let est = obs.observe(&Vec3::new(0.0, y, 0.0), &Vec3::new(0.0, v, 0.0), dt);
            let u = -est.disturbance.y - 400.0 * y - 40.0 * v;
            obs.record(&Vec3::new(0.0, u, 0.0), dt);
            let a = 2.5 / mass * (u + 9.8) - 9.8 + w(k as f64 * dt);
            y += v * dt + 0.5 * a * dt * dt;
            v += a * dt;
            out.push(obs.current_bandwidth());
        }
        out
    }

    #[test]
    fn the_scheduled_bandwidth_rises_on_a_heavy_platform_and_stays_on_a_light_one() {
        let heavy = scheduled_bandwidths(4.0, |_| 0.0, 3);
        assert!(heavy[2999] > 319.0, "{}", heavy[2999]);
        // The estimate starts at 0, which reads as the nominal 2.5 kg until it converges.
        let light = scheduled_bandwidths(1.5, |_| 0.0, 3);
        assert!(light[1000..].iter().all(|&b| b == 80.0));
        assert!(light.iter().all(|&b| b < 130.0));
    }

    #[test]
    fn a_short_sag_of_a_light_platform_barely_raises_the_scheduled_bandwidth() {
        // 50 ms of 6 m/s² downward (a slack cable) reads as a platform of several kg; the
        // bandwidth rises over 0.5 s, so the sag leaves it near 80 rad/s.
        let sag = |t: f64| if (1.0..1.05).contains(&t) { -6.0 } else { 0.0 };
        let highest = scheduled_bandwidths(1.5, sag, 2)
            .into_iter()
            .fold(0.0, f64::max);
        assert!(highest < 130.0, "{highest} rad/s");
    }

    /// The vertical axis of `scheduled_bandwidths` planned on the adapted mass,
    /// `ÿ = (m_p/m)(u + g) − g` with a payload change of `change` kg at 1 s, under the observer
    /// at 80 rad/s with a mass adaptation of 0.1 s down to `min_mass` kg; the planner's mass at
    /// each tick.
    fn adapted_masses(mass: f64, change: f64, min_mass: f64, seconds: usize) -> Vec<f64> {
        let dt = 1e-3;
        let mut obs = DisturbanceObserver::new(80.0, 0)
            .with_mass_adaptation(MassAdaptation::new(0.1, 2.5, 9.8, min_mass));
        let (mut y, mut v) = (0.0, 0.0);
        let mut out = Vec::new();
        for k in 0..seconds * 1000 {
            let t = k as f64 * dt;
            let est = obs.observe(&Vec3::new(0.0, y, 0.0), &Vec3::new(0.0, v, 0.0), dt);
            let u = -est.disturbance.y - 400.0 * y - 40.0 * v;
            obs.record(&Vec3::new(0.0, u, 0.0), dt);
            let planned = obs.planner_mass().unwrap();
            let m = if t < 1.0 { mass } else { mass + change };
            let a = planned / m * (u + 9.8) - 9.8;
            y += v * dt + 0.5 * a * dt * dt;
            v += a * dt;
            out.push(planned);
        }
        out
    }

    #[test]
    fn the_planners_mass_follows_the_platforms_through_a_payload_change() {
        // From the nominal 2.5 kg to the platform's within 1 s, and to its new mass after a
        // payload is dropped or added.
        for (mass, change) in [(1.5, -1.16), (4.0, -1.2), (1.5, 1.2)] {
            let planned = adapted_masses(mass, change, 0.25, 3);
            let before = planned[999];
            let after = planned[2999];
            assert!(
                (before - mass).abs() < 0.01 * mass,
                "{before} kg for {mass} kg"
            );
            let now = mass + change;
            assert!((after - now).abs() < 0.01 * now, "{after} kg for {now} kg");
        }
        // Down to the nominal mass only: a light platform keeps it, a heavy one is followed.
        let light = adapted_masses(1.5, 0.0, 2.5, 2);
        assert!(light.iter().all(|&m| m == 2.5));
        let heavy = adapted_masses(4.0, 0.0, 2.5, 2);
        assert!((heavy[1999] - 4.0).abs() < 0.04, "{} kg", heavy[1999]);
        // Without an adaptation, the planner's mass is the nominal one.
        assert_eq!(DisturbanceObserver::new(80.0, 0).planner_mass(), None);
    }

    #[test]
    fn the_adapted_mass_stays_within_its_bounds() {
        // A measured velocity that rises at 30 m/s² whatever the command reads as an ever
        // lighter platform; one that falls at 8 m/s² (nearly free fall) as an ever heavier one.
        let (lo, hi) = (0.25, ADAPTED_MASS_MAX_SHARE * 2.5);
        for (acceleration, bound) in [(30.0, lo), (-8.0, hi)] {
            let mut obs = DisturbanceObserver::new(100.0, 0)
                .with_mass_adaptation(MassAdaptation::new(0.05, 2.5, 9.8, lo));
            for k in 0..3000 {
                let v = acceleration * k as f64 * 1e-3;
                obs.observe(&Vec3::zeros(), &Vec3::new(0.0, v, 0.0), 1e-3);
                obs.record(&Vec3::zeros(), 1e-3);
                let m = obs.planner_mass().unwrap();
                assert!((lo - 1e-12..=hi + 1e-12).contains(&m), "{m} kg");
            }
            let m = obs.planner_mass().unwrap();
            assert!((m - bound).abs() < 1e-9, "{m} kg: the bound is reached");
            obs.restart();
            assert_eq!(obs.planner_mass(), Some(2.5));
        }
    }

    #[test]
    fn the_estimate_is_bounded_and_survives_nan() {
        let mut obs = DisturbanceObserver::new(100.0, 0);
        obs.observe(&Vec3::zeros(), &Vec3::zeros(), 1e-3);
        for _ in 0..1000 {
            obs.record(&Vec3::zeros(), 1e-3);
            obs.observe(&Vec3::zeros(), &Vec3::repeat(1e6), 1e-3);
        }
        assert!(obs.disturbance().iter().all(|d| d.abs() <= ESTIMATE_LIMIT));
        obs.observe(&Vec3::zeros(), &Vec3::repeat(f64::NAN), 1e-3);
    }
}
