//! `plant::simulate` on any parameters, start state, torques, interval and substep count: no
//! panic; an error, or a trajectory of finite poses, velocities and tensions whose lengths agree
//! (one more pose than tensions, every torque row applied unless it diverged).

use crate::params::ParamsInput;
use crate::real::Real;
use arbitrary::Arbitrary;
use cablegym_core::params::RobotParams;
use cablegym_core::plant::{default_substep, simulate, Plant, PlantKind, State};
use cablegym_core::{Vec3, Vec4};

/// The most torque rows in one input.
pub const MAX_ROWS: usize = 32;
/// The most RK4 steps one input may cost (rows × substeps). Valid but long simulations (an hour
/// per interval) are skipped so that each run stays fast.
pub const MAX_RK4_STEPS: f64 = 50_000.0;

/// The parameters: the defaults, or any.
#[derive(Arbitrary, Debug, Clone)]
pub enum ParamsChoice {
    /// [`RobotParams::default`].
    Default,
    /// Any fields (invalid ones make `Plant::new` fail, which the `params` target covers).
    Fuzzed(Box<ParamsInput>),
}

/// Everything `simulate` takes.
#[derive(Arbitrary, Debug, Clone)]
pub struct SimulateInput {
    params: ParamsChoice,
    plant: u8,
    pose: [Real; 3],
    velocity: [Real; 3],
    torques: Vec<[Real; 4]>,
    dt: Real,
    substeps: Option<u16>,
}

/// A decoded input: what [`check`] runs.
#[derive(Debug, Clone)]
pub struct SimulateCase {
    /// The plant (validated parameters).
    pub plant: Plant,
    /// The start state.
    pub start: State,
    /// Motor torques, one row per interval, N·m.
    pub torques: Vec<Vec4>,
    /// The interval, s.
    pub dt: f64,
    /// RK4 steps per interval (`None`: simulate's default).
    pub substeps: Option<usize>,
}

impl SimulateInput {
    /// The case to run, or `None` for invalid parameters and for inputs over the work budget.
    pub fn case(&self) -> Option<SimulateCase> {
        let params = match &self.params {
            ParamsChoice::Default => RobotParams::default(),
            ParamsChoice::Fuzzed(p) => p.params(),
        };
        let kind =
            [PlantKind::Rigid, PlantKind::Paper, PlantKind::Elastic][usize::from(self.plant % 3)];
        let plant = Plant::new(params, kind).ok()?;
        let v3 = |v: &[Real; 3], nominal: f64| {
            Vec3::new(
                v[0].value(nominal),
                v[1].value(nominal),
                v[2].value(nominal),
            )
        };
        // Nominal torques hold the platform up (about r·τ for τ ≈ 15 N per cable).
        let torques: Vec<Vec4> = self.torques[..self.torques.len().min(MAX_ROWS)]
            .iter()
            .map(|u| Vec4::from_fn(|i, _| u[i].value(0.5)))
            .collect();
        let case = SimulateCase {
            plant,
            start: State::platform(v3(&self.pose, 0.05), v3(&self.velocity, 0.1)),
            dt: self.dt.value(0.01),
            substeps: self.substeps.map(usize::from),
            torques,
        };
        (case.rk4_steps() <= MAX_RK4_STEPS).then_some(case)
    }
}

impl SimulateCase {
    /// The RK4 steps the case costs, by `simulate`'s documented default substep rule (each at
    /// most [`default_substep`] once the cables are pretensioned for the first torques).
    /// Non-finite when the case makes no sense to run.
    fn rk4_steps(&self) -> f64 {
        let per_interval = match self.substeps {
            Some(n) => n as f64,
            None => {
                let mut plant = self.plant.clone();
                if let Some(u0) = self.torques.first() {
                    let p = plant.params();
                    let (ea, r) = (p.cable_stiffness, p.drum_radius);
                    let tension =
                        u0.map(|u| ea * ((1.0 + 2.0 * (u / r).max(0.0) / ea).sqrt() - 1.0));
                    plant.pretension(&self.start, &tension);
                }
                let step = default_substep(&plant);
                (self.dt / step).ceil().max(1.0)
            }
        };
        per_interval * self.torques.len().max(1) as f64
    }
}

/// The property of the module docs, for one case.
pub fn check(case: &SimulateCase) {
    let Ok(out) = simulate(
        &case.plant,
        case.start,
        &case.torques,
        case.dt,
        case.substeps,
    ) else {
        return;
    };
    let rows = out.tension.len();
    assert_eq!(out.pose.len(), rows + 1, "poses vs tensions for {case:?}");
    assert_eq!(
        out.velocity.len(),
        rows + 1,
        "velocities vs tensions for {case:?}"
    );
    assert!(
        out.diverged || rows == case.torques.len(),
        "{rows} tension rows for {} torque rows without divergence, {case:?}",
        case.torques.len()
    );
    for (k, (pose, vel)) in out.pose.iter().zip(&out.velocity).enumerate() {
        assert!(
            pose.iter().chain(vel.iter()).all(|v| v.is_finite()),
            "state {k} is pose {pose:?}, velocity {vel:?} for {case:?}"
        );
    }
    for (k, tension) in out.tension.iter().enumerate() {
        assert!(
            tension.iter().all(|v| v.is_finite()),
            "tension {k} is {tension:?} for {case:?}"
        );
    }
}
