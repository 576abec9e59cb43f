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

use crate::Vec3;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// The largest disturbance estimate, m/s², m/s², rad/s² per component: an anti-windup bound
/// (gravity is 9.81 m/s²; a saturated distribution must not wind the estimate up without end).
pub const ESTIMATE_LIMIT: f64 = 50.0;

/// The disturbance observer of one robot's base controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DisturbanceObserver {
    /// Bandwidth `ω`, rad/s: both poles of the estimation error at `−ω`.
    pub bandwidth: f64,
    /// The measurement delay the observer assumes, in control ticks.
    pub delay_ticks: usize,
    /// The estimate `v̂` of the (delayed) measured velocity, m/s, m/s, rad/s.
    velocity: Vec3,
    /// The disturbance estimate `d̂`, m/s², m/s², rad/s².
    estimate: Vec3,
    /// The commands of the last `delay_ticks` ticks, oldest first.
    commands: VecDeque<Vec3>,
    /// Whether the observer has seen a measurement since its restart.
    started: bool,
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
            delay_ticks,
            velocity: Vec3::zeros(),
            estimate: Vec3::zeros(),
            commands: VecDeque::with_capacity(delay_ticks + 1),
            started: false,
        };
        observer.restart();
        observer
    }

    /// Starts an episode: no estimate, no past commands (a robot held at rest was commanded 0).
    pub fn restart(&mut self) {
        self.velocity = Vec3::zeros();
        self.estimate = Vec3::zeros();
        self.commands.clear();
        self.commands
            .extend(std::iter::repeat_n(Vec3::zeros(), self.delay_ticks));
        self.started = false;
    }

    /// The disturbance estimate `d̂` now.
    pub fn disturbance(&self) -> Vec3 {
        self.estimate
    }

    /// Corrects the estimate with the measured `pose` and `vel` (delayed by the sensors) over a
    /// control period `dt`, and predicts the pose and velocity now.
    pub fn observe(&mut self, pose: &Vec3, vel: &Vec3, dt: f64) -> Estimate {
        if !self.started {
            self.velocity = *vel;
            self.started = true;
        }
        let innovation = vel - self.velocity;
        let gain = self.bandwidth * self.bandwidth * dt;
        // A NaN innovation (a diverged tick) stays NaN: the episode ends on its state.
        self.estimate =
            (self.estimate + innovation * gain).map(|d| d.clamp(-ESTIMATE_LIMIT, ESTIMATE_LIMIT));
        // The correction of v̂ is applied here, its propagation once the command is known.
        self.velocity += innovation * (2.0 * self.bandwidth * dt).min(1.0);
        let (mut p, mut v) = (*pose, *vel);
        for u in self.commands.iter() {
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
        let applied = self.commands.pop_front().unwrap_or(*u);
        self.velocity += (applied + self.estimate) * dt;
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
