//! Identification of the sensors' delay from a dither: a persistent excitation the base
//! controller adds to its command, whose response the measured velocity shows `D` ticks late.
//!
//! In closed loop the law's own command is correlated with everything the sensors report, so a
//! regression on it is biased (the cables' lag reads as delay, friction as less of it;
//! [`crate::observer::DelayEvidence`]). A dither `w` drawn independently of the robot is not: no
//! part of the loop can respond to `w(t)` before the sensors report its effect, so the impulse
//! response `h_k` of the measured velocity's change to the dither `k` ticks ago is zero for
//! `k < D` whatever the cables, the load or the observer's own assumption, and its onset is the
//! delay. The identifier draws `w` as a random telegraph signal per horizontal axis (±1,
//! switching with probability [`DITHER_SWITCH_PROBABILITY`] per tick, so that the motors see a
//! third of the switching of a white dither), regresses the measured velocity's change on the
//! last `lags` values of `w` by least squares over a fading memory (both differenced once, which
//! removes the trajectory's smooth acceleration from the regression's noise), and reads the
//! delay as the first lag whose response exceeds [`ONSET_FRACTION`] of the largest.

use crate::Vec3;
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// The probability per control tick that an axis's dither is drawn anew (±1, so that it changes
/// sign with half of it).
pub const DITHER_SWITCH_PROBABILITY: f64 = 1.0 / 3.0;

/// The share of the largest response above which a lag's response marks the onset.
pub const ONSET_FRACTION: f64 = 0.25;

/// The time from a restart before the regression takes samples (the start's transients), s.
pub const IDENTIFY_WARMUP: f64 = 0.2;

/// The time from a restart from which the identifier gives an estimate, s.
pub const IDENTIFY_FROM: f64 = 0.5;

/// The memory over which the regression fades, s.
pub const IDENTIFY_MEMORY: f64 = 5.0;

/// The ticks between two solutions of the regression (its estimate holds in between).
pub const IDENTIFY_EVERY: usize = 10;

/// The lags the regression spans beyond the longest delay it can identify, ticks: the response
/// peaks two to three ticks after its onset, and the onset is read against the peak.
pub const LAGS_BEYOND_DELAY: usize = 4;

/// The random stream of the dither within a robot's noise seed (the sensors' noise uses
/// stream 0).
const DITHER_STREAM: u64 = 1;

/// The delay identifier of one robot's base controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DelayIdentifier {
    /// The dither's amplitude, m/s² per horizontal axis of the task-space command.
    pub amplitude: f64,
    /// The longest delay it identifies, ticks.
    pub max_delay_ticks: usize,
    /// The seed the dither's stream restarts from.
    seed: u64,
    rng: ChaCha8Rng,
    /// The dither of the last `lags + 1` ticks (x, y, ±1), oldest first.
    dither: VecDeque<[f64; 2]>,
    /// The measured velocity of the last tick and its change then (x, y), once seen.
    last_velocity: Option<[f64; 2]>,
    last_change: Option<[f64; 2]>,
    /// `Σ x xᵀ` and `Σ x y` over the fading memory.
    gram: DMatrix<f64>,
    cross: DVector<f64>,
    /// The regressor `x` of the sample being taken (kept to take it without allocating).
    regressor: DVector<f64>,
    /// The least t-statistic of the largest response at which an onset is read (0: any).
    pub confidence: f64,
    /// `Σ y²` and the number of samples over the fading memory (the residual's variance).
    energy: f64,
    samples: f64,
    /// The delay identified at the last solution, ticks.
    estimate: Option<usize>,
    /// Ticks and time since the restart.
    ticks: usize,
    elapsed: f64,
}

impl DelayIdentifier {
    /// An identifier dithering the command by ±`amplitude` (m/s²) for delays of up to
    /// `max_delay_ticks` ticks, its dither drawn from `seed`'s stream.
    pub fn new(amplitude: f64, max_delay_ticks: usize, seed: u64) -> Self {
        let lags = max_delay_ticks + LAGS_BEYOND_DELAY;
        let mut identifier = DelayIdentifier {
            amplitude,
            max_delay_ticks,
            seed,
            rng: ChaCha8Rng::seed_from_u64(seed),
            dither: VecDeque::with_capacity(lags + 1),
            last_velocity: None,
            last_change: None,
            gram: DMatrix::zeros(lags, lags),
            cross: DVector::zeros(lags),
            regressor: DVector::zeros(lags),
            confidence: 0.0,
            energy: 0.0,
            samples: 0.0,
            estimate: None,
            ticks: 0,
            elapsed: 0.0,
        };
        identifier.restart();
        identifier
    }

    /// The identifier reading an onset only where the largest response is `confidence`
    /// standard errors above zero (the regression's residual variance times the diagonal of
    /// its inverse Gram matrix): where noise buries the dither's response it gives no estimate,
    /// and the observer keeps the delay it assumes.
    pub fn with_confidence(mut self, confidence: f64) -> Self {
        self.confidence = confidence;
        self
    }

    /// The number of lags the regression spans.
    pub fn lags(&self) -> usize {
        self.cross.len()
    }

    /// Forgets everything and restarts the dither's stream (an episode starts).
    pub fn restart(&mut self) {
        self.rng = ChaCha8Rng::seed_from_u64(self.seed);
        self.rng.set_stream(DITHER_STREAM);
        let lags = self.lags();
        self.dither.clear();
        self.dither.extend(std::iter::repeat_n([0.0; 2], lags + 1));
        self.last_velocity = None;
        self.last_change = None;
        self.gram.fill(0.0);
        self.cross.fill(0.0);
        self.energy = 0.0;
        self.samples = 0.0;
        self.estimate = None;
        self.ticks = 0;
        self.elapsed = 0.0;
    }

    /// The delay identified, ticks, from [`IDENTIFY_FROM`] on (None before, or while the
    /// response shows no onset).
    pub fn estimate(&self) -> Option<usize> {
        self.estimate
    }

    /// Takes the velocity `vel` the sensors report at this tick (before the tick's command),
    /// over a control period `dt`.
    pub fn observe(&mut self, vel: &Vec3, dt: f64) {
        let velocity = [vel.x, vel.y];
        let change = self
            .last_velocity
            .map(|last| [velocity[0] - last[0], velocity[1] - last[1]]);
        let sampling = self.elapsed >= IDENTIFY_WARMUP && velocity.iter().all(|v| v.is_finite());
        if let (Some(now), Some(last), true) = (change, self.last_change, sampling) {
            let fade = (-dt / IDENTIFY_MEMORY).exp();
            self.gram *= fade;
            self.cross *= fade;
            self.energy *= fade;
            self.samples *= fade;
            // The change reported now follows the dither of the last tick and before: lag k is
            // the dither of k + 1 ticks ago, the newest entry of the history.
            let newest = self.dither.len() - 1;
            for axis in 0..2 {
                let y = (now[axis] - last[axis]) / dt;
                for (k, x) in self.regressor.iter_mut().enumerate() {
                    *x = self.dither[newest - k][axis] - self.dither[newest - k - 1][axis];
                }
                self.gram.ger(1.0, &self.regressor, &self.regressor, 1.0);
                self.cross.axpy(y, &self.regressor, 1.0);
                self.energy += y * y;
                self.samples += 1.0;
            }
        }
        self.last_velocity = Some(velocity);
        self.last_change = change;
        self.elapsed += dt;
        self.ticks += 1;
        if self.elapsed >= IDENTIFY_FROM && self.ticks.is_multiple_of(IDENTIFY_EVERY) {
            self.estimate = self.onset();
        }
    }

    /// Draws this tick's dither and returns it as a task-space acceleration, m/s².
    pub fn excitation(&mut self) -> Vec3 {
        let last = *self.dither.back().expect("the history is never empty");
        let mut next = [0.0; 2];
        for (axis, value) in next.iter_mut().enumerate() {
            let switch = last[axis] == 0.0 || self.rng.random_bool(DITHER_SWITCH_PROBABILITY);
            *value = if switch {
                if self.rng.random_bool(0.5) {
                    1.0
                } else {
                    -1.0
                }
            } else {
                last[axis]
            };
        }
        self.dither.push_back(next);
        self.dither.pop_front();
        Vec3::new(next[0], next[1], 0.0) * self.amplitude
    }

    /// The onset of the regression's impulse response, ticks: the first lag whose response
    /// exceeds [`ONSET_FRACTION`] of the largest, if the largest is positive and lies within
    /// the lags searched (and, with a `confidence`, is that many standard errors above zero).
    fn onset(&self) -> Option<usize> {
        let cholesky = self.gram.clone().cholesky()?;
        let response = cholesky.solve(&self.cross);
        // A NaN peak (a diverged sample) or none above zero: no onset to read.
        let peak = response.max();
        if peak.is_nan() || peak <= 0.0 {
            return None;
        }
        if self.confidence > 0.0 {
            let at = response.imax();
            // The residual's variance: Σ (y − xᵀh)² = Σ y² − hᵀ Σ x y at the least squares.
            let dof = (self.samples - self.lags() as f64).max(1.0);
            let variance = (self.energy - response.dot(&self.cross)).max(0.0) / dof;
            let unit = DVector::from_fn(self.lags(), |k, _| if k == at { 1.0 } else { 0.0 });
            let spread = (variance * cholesky.solve(&unit)[at]).sqrt();
            // A NaN spread (no residual to judge by) is no confidence either.
            if spread.is_nan() || peak <= self.confidence * spread {
                return None;
            }
        }
        let onset = response.iter().position(|&h| h > ONSET_FRACTION * peak)?;
        (onset <= self.max_delay_ticks).then_some(onset)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The delay the identifier reads on a double integrator under a dither only, its velocity
    /// reported `delay` ticks late, after `seconds` s.
    fn identified(delay: usize, seconds: f64) -> Option<usize> {
        let dt = 1e-3;
        let mut id = DelayIdentifier::new(0.1, 10, 7);
        let mut reported = VecDeque::from(vec![Vec3::zeros(); delay + 1]);
        let mut v = Vec3::zeros();
        for _ in 0..(seconds / dt) as usize {
            id.observe(&reported[0], dt);
            v += id.excitation() * dt;
            reported.push_back(v);
            reported.pop_front();
        }
        id.estimate()
    }

    #[test]
    fn the_identifier_finds_the_sensors_delay_on_a_double_integrator() {
        for delay in 0..=10 {
            assert_eq!(identified(delay, 1.0), Some(delay), "delay {delay} ticks");
        }
    }

    #[test]
    fn a_confident_identifier_reads_a_clean_onset_and_none_in_noise() {
        let dt = 1e-3;
        let run = |noise: f64, confidence: f64| {
            let mut id = DelayIdentifier::new(0.05, 10, 7).with_confidence(confidence);
            let mut rng = ChaCha8Rng::seed_from_u64(3);
            let mut reported = VecDeque::from(vec![Vec3::zeros(); 4]);
            let mut v = Vec3::zeros();
            for _ in 0..2000 {
                let jitter = Vec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, 0.0);
                id.observe(&(reported[0] + jitter * noise), dt);
                v += id.excitation() * dt;
                reported.push_back(v);
                reported.pop_front();
            }
            id.estimate()
        };
        assert_eq!(run(1e-6, 10.0), Some(3));
        // 10 mm/s of velocity noise buries a 0.05 m/s² dither's 50 µm/s per tick: without the
        // gate the identifier reads an onset in the noise, with it none.
        assert!(run(1e-2, 0.0).is_some());
        assert_eq!(run(1e-2, 10.0), None);
    }

    #[test]
    fn the_identifier_gives_no_estimate_before_it_has_data() {
        assert_eq!(identified(3, 0.4), None);
    }

    #[test]
    fn a_delay_beyond_the_searched_range_is_not_identified() {
        assert_eq!(identified(12, 1.0), None);
    }

    #[test]
    fn the_dither_is_a_telegraph_of_the_amplitude_that_switches_a_third_of_the_ticks() {
        let mut id = DelayIdentifier::new(0.2, 5, 11);
        let draws: Vec<Vec3> = (0..30_000).map(|_| id.excitation()).collect();
        assert!(draws
            .iter()
            .all(|w| w.x.abs() == 0.2 && w.y.abs() == 0.2 && w.z == 0.0));
        let flips = draws.windows(2).filter(|p| p[0].x != p[1].x).count() as f64;
        // A switch draws the sign anew, so half of the switches keep it: 1/6 of the ticks flip.
        assert!((flips / 30_000.0 - 1.0 / 6.0).abs() < 0.01, "{flips}");
        id.restart();
        assert_eq!(id.excitation(), draws[0], "a restart replays the stream");
    }
}
