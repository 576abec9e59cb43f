//! The seed's three experiments (MODEL.md §9) with any of the seed's controllers, at any true
//! mass, on either plant.

use crate::closed_loop::{ClosedLoop, Command};
use crate::controller::{check_integral_gain, BaseController, IntegralGains, Law};
use crate::error::{within, Error, Result};
use crate::metrics::{Metrics, MetricsRecorder, SettleBand};
use crate::params::RobotParams;
use crate::plant::{check_step, Plant, PlantKind};
use crate::reference::{Circle, Reference};
use crate::{Vec3, Vec4};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// One of the seed's experiments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Experiment {
    /// A 20 cm step in x from home (seed Figs. 3–4).
    StepX,
    /// A π/9 rad rotation from home (seed Figs. 5–6).
    StepPhi,
    /// The 20 cm circle in 10 s, starting at rest at home (seed Figs. 7–9).
    Circle,
}

impl Experiment {
    /// The names users pass, in the order of [`Experiment::ALL`].
    pub const NAMES: [&'static str; 3] = ["step_x", "step_phi", "circle"];
    /// Every experiment.
    pub const ALL: [Experiment; 3] = [Experiment::StepX, Experiment::StepPhi, Experiment::Circle];

    /// Parses an experiment's name.
    pub fn parse(name: &str) -> Result<Self> {
        Self::NAMES
            .iter()
            .position(|n| *n == name)
            .map(|i| Self::ALL[i])
            .ok_or_else(|| Error::unknown("task", name, &Self::NAMES))
    }

    /// The experiment's name.
    pub fn name(&self) -> &'static str {
        Self::NAMES[*self as usize]
    }

    /// The reference trajectory.
    pub fn reference(&self) -> Reference {
        match self {
            Experiment::StepX => Reference::Step(Vec3::new(0.2, 0.0, 0.0)),
            Experiment::StepPhi => Reference::Step(Vec3::new(0.0, 0.0, PI / 9.0)),
            Experiment::Circle => Reference::Circle(Circle::seed()),
        }
    }

    /// The default duration, s: 5 for the steps, one period (10) for the circle.
    pub fn duration(&self) -> f64 {
        match self {
            Experiment::Circle => 10.0,
            _ => 5.0,
        }
    }

    /// The settling band: 2 % of the step, or of the circle's radius.
    pub fn settle_band(&self) -> SettleBand {
        match self {
            Experiment::StepX | Experiment::Circle => SettleBand {
                pos_band: 0.02 * 0.2,
                phi_band: f64::INFINITY,
            },
            Experiment::StepPhi => SettleBand {
                pos_band: f64::INFINITY,
                phi_band: 0.02 * PI / 9.0,
            },
        }
    }
}

/// How to run an experiment.
#[derive(Debug, Clone)]
pub struct ExperimentConfig {
    /// Which experiment.
    pub experiment: Experiment,
    /// The controller's name, one of [`Law::NAMES`]. Default `"smc"`.
    pub controller: String,
    /// The plant's true mass, kg. Default 2.5 (the controller always assumes 2.5).
    pub mass: f64,
    /// Integral gain `Λ_I` of the `"smc_integral"` controller ([`IntegralGains::ki`]), 1/s², for
    /// x, y and φ; each in [0, 1e4]. Default `[40, 40, 40]`; the other controllers ignore it.
    pub integral_gain: Vec3,
    /// The cable model (the controller models the same one). Default rigid.
    pub plant: PlantKind,
    /// Control period, s. Default 1e-3 (1 kHz).
    pub control_dt: f64,
    /// RK4 substeps per control period. Default 2 (physics at 2 kHz).
    pub substeps: usize,
    /// Duration, s. Default: [`Experiment::duration`].
    pub duration: f64,
    /// Start of the tracking-metrics window, s. Default 1.
    pub window_start: f64,
    /// Whether to keep the time series in [`ExperimentResult::trace`]. Default false.
    pub record_trace: bool,
}

impl ExperimentConfig {
    /// The defaults for `experiment`.
    pub fn new(experiment: Experiment) -> Self {
        ExperimentConfig {
            experiment,
            controller: "smc".to_string(),
            mass: 2.5,
            integral_gain: IntegralGains::default().ki,
            plant: PlantKind::Rigid,
            control_dt: 1e-3,
            substeps: 2,
            duration: experiment.duration(),
            window_start: 1.0,
            record_trace: false,
        }
    }
}

/// Time series of one run, one entry per control tick.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    /// Tick times, s.
    pub time: Vec<f64>,
    /// Platform poses at the ticks.
    pub pose: Vec<Vec3>,
    /// Reference poses at the ticks.
    pub reference: Vec<Vec3>,
    /// True cable tensions during the ticks, N.
    pub tension: Vec<Vec4>,
    /// Applied motor torques, N·m.
    pub torque: Vec<Vec4>,
}

/// What an experiment produced.
#[derive(Debug, Clone)]
pub struct ExperimentResult {
    /// The §10 metrics.
    pub metrics: Metrics,
    /// Ticks at which the tension distribution had to saturate.
    pub infeasible_ticks: u64,
    /// Whether the state became non-finite (the run stopped there).
    pub diverged: bool,
    /// The time series, when requested.
    pub trace: Option<Trace>,
}

/// The longest experiment, s of simulated time: an hour at 1 kHz is 3.6·10⁶ ticks, about 20 s of
/// computing, and its trace about 0.4 GB. Experiments run without the GIL, so Ctrl-C waits for
/// the run to end; the bound keeps that wait short.
pub const MAX_EXPERIMENT_TIME: f64 = 3600.0;

/// Runs an experiment: plant with the true mass, controller on the nominal model. Errors name
/// the Python arguments of `cablegym.run_experiment` (`episode_time`, `base`).
pub fn run(cfg: &ExperimentConfig) -> Result<ExperimentResult> {
    check_step("control_dt", cfg.control_dt, 0.1)?;
    // At least one control tick: a run of none reported infinite extreme tensions.
    within(
        "episode_time",
        cfg.duration,
        cfg.control_dt,
        MAX_EXPERIMENT_TIME,
    )?;
    check_integral_gain(&cfg.integral_gain)?;
    if cfg.substeps == 0 {
        return Err(Error::invalid("substeps", 0, "an integer >= 1"));
    }
    let nominal = RobotParams::default();
    let plant = Plant::new(nominal.with_mass(cfg.mass)?, cfg.plant)?;
    let tau_min = plant.params().tau_min;
    let controller = BaseController::new(
        Law::by_name(&cfg.controller)
            .map_err(|_| Error::unknown("base", &cfg.controller, &Law::NAMES))?
            .with_integral_gain(cfg.integral_gain),
        Plant::new(nominal, cfg.plant.controller_model())?,
    );
    let mut robot = ClosedLoop::new(plant, Some(controller), cfg.control_dt, cfg.substeps);
    robot.hold_in_equilibrium();
    let limit = robot.plant.max_step();
    if cfg.control_dt / cfg.substeps as f64 > limit {
        return Err(Error::invalid(
            "substeps",
            cfg.substeps,
            &format!(
                "enough substeps that control_dt/substeps <= {limit:.2e} s, the step at which \
                 RK4 stays accurate on the elastic plant's stiffest mode"
            ),
        ));
    }
    let reference = cfg.experiment.reference();
    let mut recorder =
        MetricsRecorder::new(cfg.window_start, cfg.experiment.settle_band(), tau_min);
    let mut trace = cfg.record_trace.then(Trace::default);
    let ticks = (cfg.duration / cfg.control_dt).round() as usize;
    let mut infeasible_ticks = 0;
    let mut diverged = false;
    for _ in 0..ticks {
        let t = robot.time;
        let pose = robot.state.pose;
        let tick = robot.tick(&reference, &Command::default());
        infeasible_ticks += u64::from(!tick.feasible);
        recorder.record(t, cfg.control_dt, &tick);
        if let Some(tr) = trace.as_mut() {
            tr.time.push(t);
            tr.pose.push(pose);
            tr.reference.push(tick.reference.pose);
            tr.tension.push(tick.tension);
            tr.torque.push(tick.u);
        }
        if !robot.state.is_bounded() {
            diverged = true;
            break;
        }
    }
    Ok(ExperimentResult {
        metrics: recorder.finish(),
        infeasible_ticks,
        diverged,
        trace,
    })
}
