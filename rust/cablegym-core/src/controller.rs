//! The seed's controllers (MODEL.md §8): sliding mode control with pure sign or a boundary layer,
//! and the robust task-space PID. Both use nominal (model) parameters only and end in the tension
//! distribution of [`crate::tension`].

use crate::error::{non_negative, positive, within, Error, Result};
use crate::observer::DisturbanceObserver;
use crate::params::RobotParams;
use crate::plant::{Plant, State};
use crate::reference::RefSample;
use crate::tension::{distribute_on_mass, Distribution};
use crate::{Jacobian, Vec3, Vec4};
use serde::{Deserialize, Serialize};

/// Gains of the sliding mode controller: `S = ė + Λ e`,
/// `Ẍ_cmd = Ẍ_d + Λ ė + K ⊙ sat(S/Φ)` (`sign(S)` where `Φ = 0`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SmcGains {
    /// Sliding-surface slope `Λ`, 1/s per axis. Default 5 (error time constant 0.2 s on the
    /// surface; larger values ask for decelerations the 60 N tension limit cannot give on the
    /// seed's 20 cm step).
    pub lambda: Vec3,
    /// Switching gain `K`, m/s², m/s², rad/s². Default `[2, 5, 2]`, from seed eq. (36) for
    /// |Δm| ≤ 1 kg about 2.5 kg: the model error `(Δm/M_eff)(g + |ũ|)` is at most 4.94 m/s² in y
    /// (gravity, at 1.5 kg) and the gain ratio `b/b̂ = M̂_eff/M_eff` lies in [0.75, 1.50], so
    /// `K_y ≥ 3.3 + 0.34 |ũ| + 1.34 η` ≈ 4.7 with `|ũ| ≤ 2 m/s²` and `η = 0.5`; x and φ see only
    /// the inertia error, `K ≥ 0.34 |ũ| + 1.34 η` ≈ 1.4.
    pub k: Vec3,
    /// Boundary-layer width `Φ`, m/s, m/s, rad/s. 0 is the seed's pure `sign(S)`.
    /// Default for the boundary-layer controller: 0.02.
    pub boundary: Vec3,
}

impl SmcGains {
    /// The seed's pure-sign law (`Φ = 0`), which chatters.
    pub fn sign() -> Self {
        SmcGains {
            boundary: Vec3::zeros(),
            ..Self::boundary_layer()
        }
    }

    /// The boundary-layer law with the documented default gains.
    pub fn boundary_layer() -> Self {
        SmcGains {
            lambda: Vec3::repeat(5.0),
            k: Vec3::new(2.0, 5.0, 2.0),
            boundary: Vec3::repeat(0.02),
        }
    }

    /// Checks the gains; the error names the first invalid one.
    pub fn validate(&self) -> Result<()> {
        for i in 0..3 {
            positive("smc.lambda", self.lambda[i])?;
            non_negative("smc.k", self.k[i])?;
            non_negative("smc.boundary", self.boundary[i])?;
        }
        Ok(())
    }
}

/// Gains of the robust PID: `Ẍ_cmd = K_p e + K_i ∫e + K_d ė`, with nominal gravity compensation
/// in the tension distribution (Khosravi & Taghirad's internal-force term).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PidGains {
    /// Proportional gain, 1/s². Default 75 (with `K_d` and `K_i`: a triple pole at −5 rad/s).
    pub kp: Vec3,
    /// Integral gain, 1/s³. Default 125.
    pub ki: Vec3,
    /// Derivative gain, 1/s. Default 15.
    pub kd: Vec3,
    /// Anti-windup bound on each component of `∫e`, m·s or rad·s. Default 0.05.
    pub integral_limit: Vec3,
}

impl Default for PidGains {
    fn default() -> Self {
        PidGains {
            kp: Vec3::repeat(75.0),
            ki: Vec3::repeat(125.0),
            kd: Vec3::repeat(15.0),
            integral_limit: Vec3::repeat(0.05),
        }
    }
}

impl PidGains {
    /// Checks the gains; the error names the first invalid one.
    pub fn validate(&self) -> Result<()> {
        for i in 0..3 {
            non_negative("pid.kp", self.kp[i])?;
            non_negative("pid.ki", self.ki[i])?;
            non_negative("pid.kd", self.kd[i])?;
            positive("pid.integral_limit", self.integral_limit[i])?;
        }
        Ok(())
    }
}

/// Integral action for the sliding surface of [`Law::SmcIntegral`]:
/// `S = ė + Λ e + Λ_I ∫e`, `Ẍ_cmd = Ẍ_d + Λ ė + Λ_I e + K ⊙ sat(S/Φ)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IntegralGains {
    /// Integral gain `Λ_I`, 1/s². Default 40 with `Λ = 8` (the `"smc_integral"` law): on the
    /// surface the error's integral `w = ∫e` obeys `ẅ + Λ ẇ + Λ_I w = 0`, poles −4 ± 4.9i rad/s
    /// (damping 0.63). Chosen from a grid of gains on validation episodes (docs/results.md, "Tuning the
    /// integral SMC"); 64 already fails at 1 kg. The integral reaches the command only through
    /// `K ⊙ sat(S/Φ)`, so it cancels a load error `d` of at most `K`, as the plain SMC's switching
    /// term does (beyond it a steady error `(d − K)/Λ_I` remains); what it removes is the steady
    /// error `S = Φ d/K` that the boundary layer leaves.
    pub ki: Vec3,
    /// Anti-windup bound on each component of `∫e`, m·s or rad·s. Default 0.05. A backstop: the
    /// integral runs only while `|S| < Φ`, which near the surface holds `|Λ_I ∫e|` under `Φ`, so
    /// `|∫e|` under `Φ/Λ_I` (5·10⁻⁴ m·s at the defaults), far inside this bound.
    pub integral_limit: Vec3,
}

impl Default for IntegralGains {
    fn default() -> Self {
        IntegralGains {
            ki: Vec3::repeat(40.0),
            integral_limit: Vec3::repeat(0.05),
        }
    }
}

/// Checks an integral gain `Λ_I` (each component in [0, 1e4] 1/s²); the error names
/// `integral_gain`, the option that sets it.
pub fn check_integral_gain(ki: &Vec3) -> Result<()> {
    for v in ki.iter() {
        within("integral_gain", *v, 0.0, 1e4)?;
    }
    Ok(())
}

/// `sat(s/Φ)` for `Φ > 0`, the seed's `sign(s)` (with sign(0) = 0) for `Φ = 0`.
fn switching(s: f64, boundary: f64) -> f64 {
    if boundary > 0.0 {
        (s / boundary).clamp(-1.0, 1.0)
    } else if s > 0.0 {
        1.0
    } else if s < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// A feedback law producing a task-space acceleration command.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Law {
    /// Sliding mode control.
    Smc(SmcGains),
    /// Sliding mode control with an integral term in the sliding surface (a strong classical
    /// baseline: it removes the steady error a load mismatch leaves inside the boundary layer).
    SmcIntegral {
        /// The sliding-mode gains.
        gains: SmcGains,
        /// The integral gains.
        integral_gains: IntegralGains,
        /// The integral of the tracking error so far.
        integral: Vec3,
    },
    /// Robust PID, with its integrator state `∫e`.
    Pid {
        /// The gains.
        gains: PidGains,
        /// The integral of the tracking error so far.
        integral: Vec3,
    },
    /// No law: a zero command, so that a residual action is the whole task-space command the
    /// tension distribution realises (the env's `base="none"` with a residual action: a user's
    /// own controller).
    Zero,
}

impl Law {
    /// The names users pass: `"smc"` (boundary layer), `"smc_sign"` (the seed's), `"pid"`,
    /// `"smc_integral"` (boundary layer with integral action).
    pub const NAMES: [&'static str; 4] = ["smc", "smc_sign", "pid", "smc_integral"];

    /// The law called `name`, with default gains.
    pub fn by_name(name: &str) -> Result<Self> {
        match name {
            "smc" => Ok(Law::Smc(SmcGains::boundary_layer())),
            "smc_sign" => Ok(Law::Smc(SmcGains::sign())),
            "pid" => Ok(Law::Pid {
                gains: PidGains::default(),
                integral: Vec3::zeros(),
            }),
            "smc_integral" => Ok(Law::SmcIntegral {
                gains: SmcGains {
                    lambda: Vec3::repeat(8.0),
                    ..SmcGains::boundary_layer()
                },
                integral_gains: IntegralGains::default(),
                integral: Vec3::zeros(),
            }),
            _ => Err(Error::unknown("controller", name, &Self::NAMES)),
        }
    }

    /// This law with the integral gain `Λ_I` = `ki` (1/s²; checked by the caller's config, see
    /// [`check_integral_gain`]) where it has one (`"smc_integral"`); the other laws are returned
    /// unchanged.
    pub fn with_integral_gain(mut self, ki: Vec3) -> Self {
        if let Law::SmcIntegral { integral_gains, .. } = &mut self {
            integral_gains.ki = ki;
        }
        self
    }

    /// This law with the boundary-layer width `Φ` = `boundary` (m/s, m/s, rad/s; checked by the
    /// caller's config) where it has a boundary layer (`"smc"`, `"smc_integral"`); the seed's
    /// pure-sign law and the PID are returned unchanged. Inside the layer the law feeds the
    /// surface back with gain `K/Φ`: a wider layer is a softer loop, which an observer that
    /// cancels the disturbance (and so holds `S` near 0, where that gain acts) needs on elastic
    /// cables.
    pub fn with_boundary_layer(mut self, boundary: Vec3) -> Self {
        match &mut self {
            Law::Smc(g) | Law::SmcIntegral { gains: g, .. } if g.boundary != Vec3::zeros() => {
                g.boundary = boundary
            }
            _ => {}
        }
        self
    }

    /// This law with the sliding-surface slope `Λ` = `lambda` (1/s; checked by the caller's
    /// config) where it is the plain sliding mode law (`"smc"`, `"smc_sign"`); the integral law
    /// keeps the `Λ` its integral gain was tuned with, and the PID has none.
    pub fn with_sliding_slope(mut self, lambda: Vec3) -> Self {
        if let Law::Smc(g) = &mut self {
            g.lambda = lambda;
        }
        self
    }

    /// This law with the switching gain `K` = `k` (m/s², m/s², rad/s²; checked by the caller's
    /// config) where it has one (the sliding mode laws); the PID is returned unchanged. Far from
    /// the surface `K` bounds the commanded approach (|ė| tends to `K/Λ`); inside the boundary
    /// layer the loop gain is `K/Φ`, so scaling `K` and `Φ` together speeds the approach alone.
    pub fn with_switching_gain(mut self, k: Vec3) -> Self {
        if let Law::Smc(g) | Law::SmcIntegral { gains: g, .. } = &mut self {
            g.k = k;
        }
        self
    }

    /// Clears internal state (the PID's integrator) for a new episode.
    pub fn reset(&mut self) {
        match self {
            Law::Pid { integral, .. } | Law::SmcIntegral { integral, .. } => {
                *integral = Vec3::zeros()
            }
            Law::Smc(_) | Law::Zero => {}
        }
    }

    /// The acceleration command for tracking error `e = X_d − X`, its rate `ė`, the reference
    /// acceleration `acc_d`, over a control period `dt` (for the integrator).
    pub fn command(&mut self, e: &Vec3, edot: &Vec3, acc_d: &Vec3, dt: f64) -> Vec3 {
        match self {
            Law::Smc(g) => {
                let s = edot + g.lambda.component_mul(e);
                let sw = Vec3::from_fn(|i, _| g.k[i] * switching(s[i], g.boundary[i]));
                acc_d + g.lambda.component_mul(edot) + sw
            }
            Law::SmcIntegral {
                gains: g,
                integral_gains: ig,
                integral,
            } => {
                // Conditional integration: only inside the boundary layer, so that the large
                // errors of a reaching phase (a step, the circle's start) do not wind it up.
                let s0 = edot + g.lambda.component_mul(e) + ig.ki.component_mul(integral);
                for i in 0..3 {
                    if s0[i].abs() < g.boundary[i] {
                        // A negative or NaN bound (f64::clamp panics on it) holds the integral
                        // at 0: f64::max takes 0 over NaN.
                        let lim = ig.integral_limit[i].max(0.0);
                        integral[i] = (integral[i] + e[i] * dt).clamp(-lim, lim);
                    }
                }
                let s = edot + g.lambda.component_mul(e) + ig.ki.component_mul(integral);
                let sw = Vec3::from_fn(|i, _| g.k[i] * switching(s[i], g.boundary[i]));
                acc_d + g.lambda.component_mul(edot) + ig.ki.component_mul(e) + sw
            }
            Law::Pid { gains, integral } => {
                *integral = (*integral + e * dt).zip_map(&gains.integral_limit, |v, lim| {
                    let lim = lim.max(0.0); // as the integral SMC's bound above
                    v.clamp(-lim, lim)
                });
                gains.kp.component_mul(e)
                    + gains.ki.component_mul(integral)
                    + gains.kd.component_mul(edot)
            }
            Law::Zero => Vec3::zeros(),
        }
    }
}

/// Tension feedback on the distribution's floor: from the measured tensions, the floor the
/// distribution plans for is raised by `ρ ≥ 0` (N), with
/// `ρ̇ = g · (τ_min − min_i τ̃_i) − ρ / T`, kept in `[0, τ_max − τ_min]`: a cable measured below
/// the planned floor raises every cable's pretension along the null space, and the raise decays
/// with time constant `T` once the cables are taut again. The measured tensions are those at the
/// start of the last control tick (one tick old, without noise).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TensionFeedback {
    /// Gain `g`, 1/s (N of floor raise per second per N of deficit).
    pub gain: f64,
    /// Decay time `T`, s.
    pub time: f64,
    /// The current raise `ρ`, N.
    pub raise: f64,
}

impl TensionFeedback {
    /// Feedback with gain `gain` (1/s) and decay time `time` (s), starting at no raise.
    pub fn new(gain: f64, time: f64) -> Self {
        TensionFeedback {
            gain,
            time,
            raise: 0.0,
        }
    }

    /// Integrates the raise over `dt` after the tensions `measured` were seen, for the planning
    /// floor `tau_min` and the limit `tau_max` (exact for the decay, Euler for the deficit).
    pub fn observe(&mut self, measured: &Vec4, tau_min: f64, tau_max: f64, dt: f64) {
        let deficit = (tau_min - measured.min()).max(0.0);
        let decayed = self.raise * (-dt / self.time).exp();
        // max/min, not clamp: a NaN tension (a diverged tick) must not panic.
        self.raise = (decayed + self.gain * deficit * dt)
            .min(tau_max - tau_min)
            .max(0.0);
    }
}

/// A base controller: a feedback law on the nominal model, followed by tension distribution.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BaseController {
    /// The feedback law.
    pub law: Law,
    /// The controller's model of the robot (nominal parameters and the plant's cable model).
    pub model: Plant,
    /// N added to the model's `τ_min` for the distributions that follow (a policy's pretension
    /// action sets it every tick); 0 by default.
    #[serde(default)]
    pub floor_raise: f64,
    /// Tension feedback on the floor (none by default).
    #[serde(default)]
    pub tension_feedback: Option<TensionFeedback>,
    /// A disturbance observer whose estimate the command cancels and whose prediction the law
    /// sees (none by default).
    #[serde(default)]
    pub observer: Option<DisturbanceObserver>,
    /// Whether the observer is driven by the law's command alone, counting the residual as part
    /// of the disturbance (false by default: it learns the whole command, residual included).
    #[serde(default)]
    pub observer_ignores_residual: bool,
}

/// What the base controller decided at one tick.
#[derive(Debug, Clone, Copy)]
pub struct ControlOutput {
    /// The task-space acceleration command, after any residual.
    pub acc_cmd: Vec3,
    /// The law's own command, before the residual.
    pub law_cmd: Vec3,
    /// The distributed torques and predicted tensions.
    pub distribution: Distribution,
}

impl BaseController {
    /// A controller with `law` on the nominal parameters `model` (neither is checked here:
    /// [`EnvConfig::validate`](crate::env::EnvConfig::validate) checks the env's, and
    /// [`PidGains::validate`] a PID's).
    pub fn new(law: Law, model: Plant) -> Self {
        BaseController {
            law,
            model,
            floor_raise: 0.0,
            tension_feedback: None,
            observer: None,
            observer_ignores_residual: false,
        }
    }

    /// The controller's output for the measured `state` and reference `r`, adding a task-space
    /// acceleration `residual` to the law's command before distribution.
    pub fn compute(
        &mut self,
        state: &State,
        r: &RefSample,
        residual: &Vec3,
        dt: f64,
    ) -> ControlOutput {
        let (j, jdx) = self.model.jacobian_terms(state);
        self.compute_with(state, r, residual, dt, &j, &jdx)
    }

    /// [`BaseController::compute`] with the model's `J` and `J̇Ẋ` at `state` already known.
    pub(crate) fn compute_with(
        &mut self,
        state: &State,
        r: &RefSample,
        residual: &Vec3,
        dt: f64,
        j: &Jacobian,
        jdx: &Vec4,
    ) -> ControlOutput {
        // With an observer the law sees the state predicted for now and its command cancels the
        // estimated disturbance; the observer then learns the whole command, residual included,
        // so that it estimates only what the model leaves out; or, ignoring the residual, it
        // estimates the disturbance plus the residual, so that only the residual's changes act.
        let (pose, vel, cancel) = match self.observer.as_mut() {
            Some(o) => {
                let est = o.observe(&state.pose, &state.vel, dt);
                (est.pose, est.vel, est.disturbance)
            }
            None => (state.pose, state.vel, Vec3::zeros()),
        };
        let law_cmd = self
            .law
            .command(&(r.pose - pose), &(r.vel - vel), &r.acc, dt)
            - cancel;
        // An identifier's dither is part of the command the observer learns either way.
        let dither = self
            .observer
            .as_mut()
            .map_or(Vec3::zeros(), DisturbanceObserver::excitation);
        let acc_cmd = law_cmd + residual + dither;
        if let Some(o) = self.observer.as_mut() {
            o.record(
                &if self.observer_ignores_residual {
                    law_cmd + dither
                } else {
                    acc_cmd
                },
                dt,
            );
        }
        let model = self.model.params();
        let feedback = self.tension_feedback.map_or(0.0, |f| f.raise);
        // The raised floor stays below τ_max, where the distribution can still meet it.
        let floor = (model.tau_min + self.floor_raise + feedback).min(model.tau_max);
        // The model's drum friction is that at the velocity the law sees (the prediction for now);
        // a mass adaptation plans on the mass the observer estimates.
        let mass = self
            .observer
            .as_ref()
            .and_then(DisturbanceObserver::planner_mass)
            .unwrap_or(model.mass);
        let distribution = distribute_on_mass(model, mass, j, jdx, &vel, &acc_cmd, floor);
        ControlOutput {
            acc_cmd,
            law_cmd,
            distribution,
        }
    }

    /// Feeds the tensions measured at the last tick (over `dt`) to the tension feedback, if any.
    pub fn observe_tension(&mut self, measured: &Vec4, dt: f64) {
        let (lo, hi) = (self.model.params().tau_min, self.model.params().tau_max);
        if let Some(f) = self.tension_feedback.as_mut() {
            f.observe(measured, lo, hi, dt);
        }
    }

    /// Starts an episode: no floor raise.
    pub fn restart(&mut self) {
        self.floor_raise = 0.0;
        if let Some(f) = self.tension_feedback.as_mut() {
            f.raise = 0.0;
        }
        if let Some(o) = self.observer.as_mut() {
            o.restart();
        }
    }

    /// The nominal parameters.
    pub fn nominal(&self) -> &RobotParams {
        self.model.params()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs the `"smc_integral"` law on a unit-mass axis, `ẍ = u − d`, regulating to zero from
    /// rest at x = 0.01 m for `seconds`; returns the final error and the law's integral in y.
    fn hold_against_a_load(d: f64, seconds: f64) -> (f64, f64) {
        let mut law = Law::by_name("smc_integral").unwrap();
        let dt = 1e-4;
        let (mut x, mut v) = (0.01, 0.0);
        for _ in 0..(seconds / dt) as usize {
            let e = Vec3::new(0.0, -x, 0.0);
            let edot = Vec3::new(0.0, -v, 0.0);
            let u = law.command(&e, &edot, &Vec3::zeros(), dt).y;
            v += (u - d) * dt;
            x += v * dt;
        }
        let Law::SmcIntegral { integral, .. } = law else {
            unreachable!()
        };
        (-x, integral.y)
    }

    /// Guards the doc of [`IntegralGains`]: the integral's authority is the switching gain
    /// `K_y = 5`, not `Λ_I` times the anti-windup bound (0.05 m·s, which would allow 2 m/s²).
    #[test]
    fn smc_integral_cancels_a_load_up_to_k_and_its_integral_stays_near_phi_over_ki() {
        let gains = SmcGains::boundary_layer();
        let (k, phi, ki) = (gains.k.y, gains.boundary.y, IntegralGains::default().ki.y);
        // 4 m/s², twice what Λ_I · bound would allow: removed to well under a micrometre.
        let (e, w) = hold_against_a_load(4.0, 10.0);
        assert!(e.abs() < 1e-6, "steady error {e} m under 4 m/s²");
        let expected = phi * 4.0 / (k * ki);
        assert!(
            (w - expected).abs() < 0.01 * expected,
            "∫e = {w}, Φd/(KΛ_I) = {expected}"
        );
        assert!(w.abs() < IntegralGains::default().integral_limit.y / 50.0);
        // 6 m/s², beyond K: the surface leaves the boundary layer, the integral stops and only
        // the proportional term Λ_I e carries the rest, at a steady error (d − K)/Λ_I.
        let (e, _) = hold_against_a_load(6.0, 10.0);
        let expected = (6.0 - k) / ki;
        assert!(
            (e - expected).abs() < 0.01 * expected,
            "error {e} m, not {expected}"
        );
    }
}
