//! The evaluation metrics of MODEL.md §10, accumulated tick by tick.

use crate::closed_loop::Tick;
use crate::Vec4;
use serde::{Deserialize, Serialize};

/// Tolerance on the tension floor, N: see [`Metrics::slack_fraction`].
pub const FLOOR_TOLERANCE: f64 = 1e-6;

/// The §10 metrics of one run. Tracking figures (`rmse_*`, `max_err_pos_mm`) cover the window
/// `t ≥ window_start`, or the whole run where it ends before the window starts (an episode
/// that leaves the workspace in its first second is scored on the ticks it ran, not as a
/// perfect track over none); the others cover the whole run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// RMS of `|e_xy|` over the window, mm.
    pub rmse_pos_mm: f64,
    /// RMS of `e_φ` over the window, mrad.
    pub rmse_phi_mrad: f64,
    /// Maximum of `|e_xy|` over the window, mm.
    pub max_err_pos_mm: f64,
    /// Last time the settling error leaves its band (2 % of the step), s; 0 if it never does.
    pub settling_time_s: f64,
    /// Smallest cable tension, N.
    pub min_tension_n: f64,
    /// Largest cable tension, N.
    pub max_tension_n: f64,
    /// Share of control ticks with any `τ_i < τ_min − 1 µN` (the tolerance keeps a cable that the
    /// distribution put exactly at the floor from counting through rounding).
    pub slack_fraction: f64,
    /// Entries into slack (MODEL.md §10): the number of times a cable goes from taut to slack
    /// (`τ_i ≤ 0`), counted at every physics (RK4) step and summed over the cables. A run with
    /// `slack_events > 0` is a *slack episode*.
    pub slack_events: u64,
    /// Time with any cable slack, s (physics steps with any `τ_i ≤ 0` times their length).
    pub slack_time_s: f64,
    /// Mean over ticks of `Σ_i |u_i(t) − u_i(t−Δt)|`, N·m per tick.
    pub chattering: f64,
    /// `∫ Σ |u_i q̇_i| dt`, J.
    pub energy_j: f64,
}

impl Metrics {
    /// The metric names of MODEL.md §10, in the order of [`Metrics::values`].
    pub const NAMES: [&'static str; 11] = [
        "rmse_pos_mm",
        "rmse_phi_mrad",
        "max_err_pos_mm",
        "settling_time_s",
        "min_tension_n",
        "max_tension_n",
        "slack_fraction",
        "slack_events",
        "slack_time_s",
        "chattering",
        "energy_j",
    ];

    /// The values in the order of [`Metrics::NAMES`].
    pub fn values(&self) -> [f64; 11] {
        [
            self.rmse_pos_mm,
            self.rmse_phi_mrad,
            self.max_err_pos_mm,
            self.settling_time_s,
            self.min_tension_n,
            self.max_tension_n,
            self.slack_fraction,
            self.slack_events as f64,
            self.slack_time_s,
            self.chattering,
            self.energy_j,
        ]
    }
}

/// Which error must settle, and its band: the run is settled while `|e_xy| ≤ pos_band` and
/// `|e_φ| ≤ phi_band`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SettleBand {
    /// Position band, m (`f64::INFINITY` to ignore position).
    pub pos_band: f64,
    /// Orientation band, rad (`f64::INFINITY` to ignore orientation).
    pub phi_band: f64,
}

/// Accumulates [`Metrics`] over control ticks.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MetricsRecorder {
    window_start: f64,
    band: SettleBand,
    tau_min: f64,
    ticks: u64,
    window_ticks: u64,
    sum_pos2: f64,
    sum_phi2: f64,
    max_pos: f64,
    /// The tracking sums over every tick, for a run that ends before the window starts.
    run_sum_pos2: f64,
    run_sum_phi2: f64,
    run_max_pos: f64,
    last_unsettled: f64,
    min_tension: f64,
    max_tension: f64,
    below_min_ticks: u64,
    slack_events: u64,
    slack_time: f64,
    /// The cables slack at the last physics step recorded (none before the first).
    slack_last: u8,
    torque_variation: f64,
    previous_u: Option<Vec4>,
    energy: f64,
}

impl MetricsRecorder {
    /// A recorder whose tracking window starts at `window_start` s, settling in `band`, counting
    /// ticks under the tension floor `tau_min` N.
    pub fn new(window_start: f64, band: SettleBand, tau_min: f64) -> Self {
        MetricsRecorder {
            window_start,
            band,
            tau_min,
            ticks: 0,
            window_ticks: 0,
            sum_pos2: 0.0,
            sum_phi2: 0.0,
            max_pos: 0.0,
            run_sum_pos2: 0.0,
            run_sum_phi2: 0.0,
            run_max_pos: 0.0,
            last_unsettled: 0.0,
            min_tension: f64::INFINITY,
            max_tension: f64::NEG_INFINITY,
            below_min_ticks: 0,
            slack_events: 0,
            slack_time: 0.0,
            slack_last: 0,
            torque_variation: 0.0,
            previous_u: None,
            energy: 0.0,
        }
    }

    /// Records one control tick that started at time `t` and lasted `dt`: its tracking error,
    /// true tensions, applied torques, drum speeds and the slack at its physics steps. Returns
    /// the tick's entries into slack.
    pub fn record(&mut self, t: f64, dt: f64, tick: &Tick) -> u32 {
        let Tick {
            error: e,
            tension,
            u,
            drum_speed,
            slack,
            ..
        } = tick;
        self.ticks += 1;
        let pos = e.xy().norm();
        self.run_sum_pos2 += pos * pos;
        self.run_sum_phi2 += e.z * e.z;
        self.run_max_pos = self.run_max_pos.max(pos);
        if t >= self.window_start {
            self.window_ticks += 1;
            self.sum_pos2 += pos * pos;
            self.sum_phi2 += e.z * e.z;
            self.max_pos = self.max_pos.max(pos);
        }
        if pos > self.band.pos_band || e.z.abs() > self.band.phi_band {
            self.last_unsettled = t + dt;
        }
        self.min_tension = self.min_tension.min(tension.min());
        self.max_tension = self.max_tension.max(tension.max());
        if tension.min() < self.tau_min - FLOOR_TOLERANCE {
            self.below_min_ticks += 1;
        }
        let entries = slack.entries_after(self.slack_last);
        self.slack_events += u64::from(entries);
        if slack.steps > 0 {
            self.slack_time += f64::from(slack.slack_steps) * dt / f64::from(slack.steps);
            self.slack_last = slack.last;
        }
        if let Some(prev) = self.previous_u {
            self.torque_variation += (u - prev).abs().sum();
        }
        self.previous_u = Some(*u);
        self.energy += u.component_mul(drum_speed).abs().sum() * dt;
        entries
    }

    /// The metrics so far.
    pub fn finish(&self) -> Metrics {
        let (ticks, pos2, phi2, max_pos) = if self.window_ticks > 0 {
            (
                self.window_ticks,
                self.sum_pos2,
                self.sum_phi2,
                self.max_pos,
            )
        } else {
            let run = (self.run_sum_pos2, self.run_sum_phi2, self.run_max_pos);
            (self.ticks.max(1), run.0, run.1, run.2)
        };
        Metrics {
            rmse_pos_mm: 1e3 * (pos2 / ticks as f64).sqrt(),
            rmse_phi_mrad: 1e3 * (phi2 / ticks as f64).sqrt(),
            max_err_pos_mm: 1e3 * max_pos,
            settling_time_s: self.last_unsettled,
            min_tension_n: self.min_tension,
            max_tension_n: self.max_tension,
            slack_fraction: self.below_min_ticks as f64 / self.ticks.max(1) as f64,
            slack_events: self.slack_events,
            slack_time_s: self.slack_time,
            chattering: self.torque_variation / self.ticks.saturating_sub(1).max(1) as f64,
            energy_j: self.energy,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::SlackSteps;
    use crate::reference::RefSample;
    use crate::{Vec3, Vec4};

    fn tick(error: Vec3) -> Tick {
        Tick {
            reference: RefSample::default(),
            error,
            u: Vec4::zeros(),
            tension: Vec4::repeat(10.0),
            drum_speed: Vec4::zeros(),
            slack: SlackSteps::default(),
            feasible: true,
            law_cmd: Vec3::zeros(),
        }
    }

    const ANY_BAND: SettleBand = SettleBand {
        pos_band: f64::INFINITY,
        phi_band: f64::INFINITY,
    };

    /// Records errors of (3, 4) mm and 2 mrad, then (0, 0) and 0, at ticks of 0.1 s from 0.
    fn run(window_start: f64, ticks: usize) -> Metrics {
        let mut r = MetricsRecorder::new(window_start, ANY_BAND, 5.0);
        for k in 0..ticks {
            let e = if k % 2 == 0 {
                Vec3::new(0.003, 0.004, 0.002)
            } else {
                Vec3::zeros()
            };
            r.record(0.1 * k as f64, 0.1, &tick(e));
        }
        r.finish()
    }

    #[test]
    fn a_run_that_ends_before_the_window_is_scored_over_all_its_ticks_not_as_perfect() {
        // Four ticks, 0-0.3 s, all before a window from 1 s: the RMS of (5, 0, 5, 0) mm.
        let early = run(1.0, 4);
        let rms = 5.0 / 2f64.sqrt();
        assert!((early.rmse_pos_mm - rms).abs() < 1e-12, "{early:?}");
        assert!((early.rmse_phi_mrad - 2.0 / 2f64.sqrt()).abs() < 1e-12);
        assert!((early.max_err_pos_mm - 5.0).abs() < 1e-12);
        // A run that reaches the window is scored on the window alone: ticks from 1 s are
        // k = 10, 11 (5 mm, 0 mm), k = 12 (5 mm).
        let late = run(1.0, 13);
        let in_window = (2.0 * 25.0 / 3.0f64).sqrt();
        assert!((late.rmse_pos_mm - in_window).abs() < 1e-12, "{late:?}");
    }
}
