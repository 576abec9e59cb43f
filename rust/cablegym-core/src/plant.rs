//! The plants (MODEL.md §4–§5): rigid cables with exact kinematics, the seed's constant-Jacobian
//! model, and unilateral elastic cables with the drums as their own states; integrated with
//! fixed-step RK4.

use crate::error::{positive, Error, Result};
use crate::kinematics::{Cables, Kinematics, Points};
use crate::lanes::{F64x4, Lane, Pack};
use crate::params::{coulomb_torque, RobotParams};
use crate::{Jacobian, Vec3, Vec4};
use serde::{Deserialize, Serialize};

#[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
mod avx;

/// Which cable model the plant uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum PlantKind {
    /// Rigid cables with the exact pose-dependent `J(X)` and `J̇Ẋ` (the default).
    Rigid,
    /// The seed's small-motion model: `J = J(0)` constant and `J̇ = 0` (seed eqs. (7)–(8)).
    Paper,
    /// Unilateral spring–damper cables (MODEL.md §5): the drums are states of their own, so a
    /// cable really goes slack (tension exactly 0) and takes up again.
    Elastic,
}

impl PlantKind {
    /// The names users pass, in the order of the variants.
    pub const NAMES: [&'static str; 3] = ["rigid", "paper", "elastic"];

    /// Parses `"rigid"`, `"paper"` or `"elastic"`.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "rigid" => Ok(PlantKind::Rigid),
            "paper" => Ok(PlantKind::Paper),
            "elastic" => Ok(PlantKind::Elastic),
            _ => Err(Error::unknown("plant", name, &Self::NAMES)),
        }
    }

    /// The model a controller designed for this plant uses: the elastic plant's controllers are
    /// designed on the rigid model, as the seed's are.
    pub fn controller_model(&self) -> PlantKind {
        match self {
            PlantKind::Elastic => PlantKind::Rigid,
            other => *other,
        }
    }
}

/// The mechanical state. The drum states are used by the elastic plant only (the rigid plants
/// tie the drums to the cables).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct State {
    /// Pose `X = [x, y, φ]`, m, m, rad.
    pub pose: Vec3,
    /// Velocity `Ẋ`, m/s, m/s, rad/s.
    pub vel: Vec3,
    /// Drum angles `q`, rad (`q > 0` pays cable out).
    pub drum: Vec4,
    /// Drum angular velocities `q̇`, rad/s.
    pub drum_vel: Vec4,
}

/// The magnitude of a state component (m, rad, m/s or rad/s) beyond which the simulation counts as
/// diverged: about 10⁶ times the workspace's size and the platform's and drums' speeds in any
/// controlled motion, yet small enough that the tensions, errors and rewards computed from such a
/// state stay finite (a finite state of 10¹⁴⁷ rad gives NaN tensions).
pub const STATE_BOUND: f64 = 1e6;

impl State {
    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        // A NaN or an infinity anywhere makes the sum non-finite (inf − inf is NaN).
        (self.pose.sum() + self.vel.sum() + self.drum.sum() + self.drum_vel.sum()).is_finite()
    }

    /// Whether every component is finite and at most `STATE_BOUND` in magnitude: the test of a
    /// simulation that has not diverged.
    pub fn is_bounded(&self) -> bool {
        let largest = self
            .pose
            .amax()
            .max(self.vel.amax())
            .max(self.drum.amax())
            .max(self.drum_vel.amax());
        self.is_finite() && largest <= STATE_BOUND
    }

    /// A platform pose and velocity with the drums at rest at zero.
    pub fn platform(pose: Vec3, vel: Vec3) -> Self {
        State {
            pose,
            vel,
            ..Default::default()
        }
    }

    fn plus(&self, d: &State, h: f64) -> State {
        State {
            pose: self.pose + d.pose * h,
            vel: self.vel + d.vel * h,
            drum: self.drum + d.drum * h,
            drum_vel: self.drum_vel + d.drum_vel * h,
        }
    }
}

/// Which cables were slack at the physics steps (RK4 steps) of one advance: MODEL.md §10's
/// definition, a cable is slack at a physics step when its tension at the step's start is
/// `τ_i ≤ 0` (on the rigid plants the tension the dynamics need, on the elastic plant the
/// spring–damper's, which is exactly 0 when slack). Summaries of consecutive advances compose
/// through [`SlackSteps::entries_after`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SlackSteps {
    /// Cables slack at the first physics step, one bit per cable (bit i: cable i).
    pub first: u8,
    /// Cables slack at the last physics step.
    pub last: u8,
    /// Entries into slack after the first step: a cable slack at a step and taut at the step
    /// before, summed over cables.
    pub entries: u32,
    /// Physics steps with any cable slack.
    pub slack_steps: u32,
    /// Physics steps observed.
    pub steps: u32,
}

impl SlackSteps {
    /// The cables slack under `tension`, one bit per cable.
    #[inline(always)]
    pub fn mask(tension: &[f64; 4]) -> u8 {
        // A NaN tension (a diverged state) counts as slack.
        tension
            .iter()
            .enumerate()
            .fold(0, |m, (i, t)| m | (u8::from(t.is_nan() || *t <= 0.0) << i))
    }

    /// Adds the next physics step, whose slack cables are `mask`.
    #[inline(always)]
    pub fn push(&mut self, mask: u8) {
        if self.steps == 0 {
            self.first = mask;
        } else {
            self.entries += (mask & !self.last).count_ones();
        }
        self.last = mask;
        self.slack_steps += u32::from(mask != 0);
        self.steps += 1;
    }

    /// The entries into slack of these steps when the step before them had the cables `previous`
    /// slack.
    pub fn entries_after(&self, previous: u8) -> u32 {
        if self.steps == 0 {
            return 0;
        }
        self.entries + (self.first & !previous).count_ones()
    }
}

/// What the plant computes at one instant.
#[derive(Debug, Clone, Copy, Default)]
pub struct Evaluation {
    /// Platform acceleration `Ẍ`.
    pub acc: Vec3,
    /// Cable tensions `τ`, N (for the rigid plants, negative means the rigid-cable assumption
    /// broke: slack; the elastic plant's are never negative).
    pub tension: Vec4,
    /// Drum angular velocities `q̇`, rad/s (`J Ẋ / r` for the rigid plants).
    pub drum_speed: Vec4,
    /// Drum angular accelerations `q̈`, rad/s² (elastic plant; zero for the rigid ones).
    pub drum_acc: Vec4,
    /// The advance's slack at each physics step from this instant on ([`Plant::evaluate`] leaves
    /// it empty; the `evaluate_and_advance` functions fill it).
    pub slack: SlackSteps,
}

/// A plant: the true parameters of one robot and its cable model.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Plant {
    params: RobotParams,
    kind: PlantKind,
    home_jacobian: Jacobian,
    /// Elastic plant: unstretched cable lengths at `q = 0`, `ℓ_i0`, m.
    rest_lengths: Vec4,
    /// External wrench on the platform (disturbance), N, N, N·m.
    external_wrench: Vec3,
}

impl Plant {
    /// A plant of `kind` with validated `params`. The elastic plant's cables start just taut at
    /// the home pose with `q = 0`; [`Plant::pretension`] stretches them.
    pub fn new(params: RobotParams, kind: PlantKind) -> Result<Self> {
        params.validate()?;
        let home = Kinematics::at(&params, &Vec3::zeros());
        Ok(Plant {
            params,
            kind,
            home_jacobian: home.jacobian,
            rest_lengths: home.lengths,
            external_wrench: Vec3::zeros(),
        })
    }

    /// The true parameters.
    pub fn params(&self) -> &RobotParams {
        &self.params
    }

    /// The cable model.
    pub fn kind(&self) -> PlantKind {
        self.kind
    }

    /// Sets the external wrench on the platform (held until changed), N, N, N·m.
    pub fn set_external_wrench(&mut self, wrench: Vec3) {
        self.external_wrench = wrench;
    }

    /// Changes the true platform mass (a payload picked up or dropped), kg, in (0, 1000] as
    /// [`RobotParams::validate`] takes it.
    pub fn set_mass(&mut self, mass: f64) -> Result<()> {
        self.params.mass = crate::error::positive_at_most("mass", mass, crate::params::MAX_MASS)?;
        Ok(())
    }

    /// Elastic plant: sets the unstretched lengths so that at `state` cable i carries
    /// `tension[i]` N statically (`τ = (EA/ℓ)(L − ℓ)`, so `ℓ = EA·L/(EA + τ)`); a tension ≤ 0
    /// leaves the cable exactly unstretched. No effect on the rigid plants.
    pub fn pretension(&mut self, state: &State, tension: &Vec4) {
        if self.kind != PlantKind::Elastic {
            return;
        }
        let ea = self.params.cable_stiffness;
        let k = Kinematics::at(&self.params, &state.pose);
        for i in 0..4 {
            let free = ea * k.lengths[i] / (ea + tension[i].max(0.0));
            self.rest_lengths[i] = free - self.params.drum_radius * state.drum[i];
        }
    }

    /// The magnitude of the elastic plant's fastest eigenvalue, rad/s (0 for the rigid plants):
    /// a drum on a cable at half its home length, `m s² + c s + k = 0` with `m` the drum's
    /// reflected inertia, `k` the cable's stiffness and `c` its damping plus the drum's viscous
    /// friction reflected to the cable (`D/r²`). Underdamped, it is the mode's natural frequency
    /// ω₀; overdamped (`c` above `2√(k m)`), the faster of its real roots,
    /// `c/2m + √((c/2m)² − ω₀²)`, which an explicit step must resolve as well.
    pub fn stiffest_mode(&self) -> f64 {
        match self.kind {
            PlantKind::Elastic => {
                let shortest = 0.5 * self.rest_lengths.min();
                let m = self.params.reflected_inertia();
                let omega_sq = self.params.cable_stiffness / shortest / m;
                let r = self.params.drum_radius;
                let damping = self.params.cable_damping + self.params.viscous_friction / (r * r);
                let half_rate = 0.5 * damping / m;
                if half_rate * half_rate <= omega_sq {
                    omega_sq.sqrt()
                } else {
                    half_rate + (half_rate * half_rate - omega_sq).sqrt()
                }
            }
            _ => 0.0,
        }
    }

    /// The longest RK4 step this plant takes, s: [`MAX_OMEGA_STEP`]/ω of the elastic plant's
    /// [stiffest mode](Self::stiffest_mode), infinite for the rigid plants (whose ω is 0).
    pub fn max_step(&self) -> f64 {
        MAX_OMEGA_STEP / self.stiffest_mode()
    }

    /// `J` and `J̇Ẋ` as this plant models them at `state`.
    pub fn jacobian_terms(&self, state: &State) -> (Jacobian, Vec4) {
        match self.kind {
            PlantKind::Rigid | PlantKind::Elastic => {
                let k = Kinematics::at(&self.params, &state.pose);
                (k.jacobian, k.jdot_xdot(&state.vel))
            }
            PlantKind::Paper => (self.home_jacobian, Vec4::zeros()),
        }
    }

    /// The dynamics at `state` for motor torques `u`, N·m (positive winds the cable in).
    ///
    /// Rigid plants (seed eq. (10), exact form of MODEL.md §4):
    /// `(M + (I_m/r²) JᵀJ) Ẍ = −G + W − Jᵀ[(I_m J̇Ẋ + D J Ẋ)/r² + (u + C s(q̇))/r]`, and the
    /// tensions `τ = (I_m (J Ẍ + J̇Ẋ) + D J Ẋ)/r² + (u + C s(q̇))/r`, with `W` the external wrench
    /// and `C s(q̇)` the smoothed Coulomb friction.
    ///
    /// Elastic plant (MODEL.md §5): `ℓ_i = ℓ_i0 + r q_i`, `δ_i = L_i − ℓ_i`,
    /// `τ_i = max(0, (EA/ℓ_i) δ_i + c δ̇_i)` while `δ_i > 0` and 0 otherwise;
    /// `M Ẍ + G = W − Jᵀ τ` and `I_m q̈ + D q̇ + C s(q̇) = r (τ + ½ τ_e ε) − u` with `τ_e = (EA/ℓ) δ` and the
    /// strain `ε = δ/ℓ`. The `½ τ_e ε` term (about 10⁻⁴ of τ) is the exact derivative of the
    /// cable's strain energy `½ (EA/ℓ) δ²` with respect to the paid-out length (MODEL.md §5
    /// keeps it): without it an undamped cable would gain or lose energy as the drum turns.
    /// Unlike MODEL.md §5's `max(0, kδ + cδ̇)`, a cable with `δ ≤ 0` pulls with nothing, its
    /// damper included: a slack cable transmits no force.
    pub fn evaluate(&self, state: &State, u: &Vec4) -> Evaluation {
        if self.kind == PlantKind::Elastic {
            return self.elastic(state, u);
        }
        let rigid = Rigid::new(self);
        rigid.evaluate(&rigid.geometry(state).terms, &state.vel, u)
    }

    fn elastic(&self, state: &State, u: &Vec4) -> Evaluation {
        let p = &self.params;
        let r = p.drum_radius;
        let (s, c) = state.pose.z.sin_cos();
        let cables = Cables::at(p, state.pose.x, state.pose.y, s, c);
        let j = cables.jacobian_columns();
        let mut tension = Vec4::zeros();
        let mut drum_pull = Vec4::zeros();
        let mut jt_tau = Vec3::zeros();
        for i in 0..4 {
            let row = Vec3::new(j[0][i], j[1][i], j[2][i]);
            let free = self.rest_lengths[i] + r * state.drum[i];
            let stretch = cables.length[i] - free;
            if stretch > 0.0 {
                let rate = row.dot(&state.vel) - r * state.drum_vel[i];
                let elastic = p.cable_stiffness / free * stretch;
                tension[i] = (elastic + p.cable_damping * rate).max(0.0);
                if tension[i] > 0.0 {
                    // ∂/∂ℓ of the strain energy ½(EA/ℓ)δ² is −τ_e(1 + ε/2): see `evaluate`.
                    drum_pull[i] = tension[i] + 0.5 * elastic * stretch / free;
                }
            }
            jt_tau += row * tension[i];
        }
        let force = self.external_wrench - Vec3::new(0.0, p.mass * p.g(), 0.0) - jt_tau;
        let acc = Vec3::new(force.x / p.mass, force.y / p.mass, force.z / p.inertia);
        let friction = state
            .drum_vel
            .map(|w| w * p.viscous_friction + p.coulomb_torque(w));
        let drum_acc = (drum_pull * r - u - friction) / p.motor_inertia;
        Evaluation {
            acc,
            tension,
            drum_speed: state.drum_vel,
            drum_acc,
            slack: SlackSteps::default(),
        }
    }

    /// The platform acceleration alone (what the rigid plants' integrator needs).
    pub fn acceleration(&self, state: &State, u: &Vec4) -> Vec3 {
        let rigid = Rigid::new(self);
        let (pose, vel) = (array3(&state.pose), array3(&state.vel));
        let acc = rigid.acceleration(&pose, &vel, rigid.trig(pose[2]), &array4(u));
        Vec3::from(acc)
    }

    /// The elastic plant's time derivative of `state`.
    fn elastic_derivative(&self, state: &State, u: &Vec4) -> State {
        let e = self.elastic(state, u);
        State {
            pose: state.vel,
            vel: e.acc,
            drum: state.drum_vel,
            drum_vel: e.drum_acc,
        }
    }

    /// The elastic plant's RK4 step with its first stage `k1` (the derivative at `state`) known.
    fn elastic_rk4(&self, state: &State, u: &Vec4, dt: f64, k1: State) -> State {
        let k2 = self.elastic_derivative(&state.plus(&k1, dt / 2.0), u);
        let k3 = self.elastic_derivative(&state.plus(&k2, dt / 2.0), u);
        let k4 = self.elastic_derivative(&state.plus(&k3, dt), u);
        state
            .plus(&k1, dt / 6.0)
            .plus(&k2, dt / 3.0)
            .plus(&k3, dt / 3.0)
            .plus(&k4, dt / 6.0)
    }

    /// One classic RK4 step of length `dt` with `u` held, returning the new state. The rigid
    /// plants tie the drums to the cables, so their drum states stay as they are.
    pub fn rk4_step(&self, state: &State, u: &Vec4, dt: f64) -> State {
        match self.kind {
            PlantKind::Elastic => self.elastic_rk4(state, u, dt, self.elastic_derivative(state, u)),
            _ => Rigid::new(self).step_state(state, u, dt),
        }
    }

    /// Integrates over `dt` in `substeps` equal RK4 steps with `u` held.
    pub fn advance(&self, state: &State, u: &Vec4, dt: f64, substeps: usize) -> State {
        let h = dt / substeps as f64;
        match self.kind {
            PlantKind::Elastic => (0..substeps).fold(*state, |s, _| {
                self.elastic_rk4(&s, u, h, self.elastic_derivative(&s, u))
            }),
            _ => {
                let rigid = Rigid::new(self);
                (0..substeps).fold(*state, |s, _| rigid.step_state(&s, u, h))
            }
        }
    }

    /// [`Plant::evaluate`] of `state` and `u`, and [`Plant::advance`] from it, which reuses the
    /// evaluation as its first RK4 stage (the closed loop needs both at every tick).
    pub fn evaluate_and_advance(
        &self,
        state: &State,
        u: &Vec4,
        dt: f64,
        substeps: usize,
    ) -> (Evaluation, State) {
        let h = dt / substeps as f64;
        if self.kind == PlantKind::Elastic {
            let eval = self.elastic(state, u);
            let k1 = State {
                pose: state.vel,
                vel: eval.acc,
                drum: state.drum_vel,
                drum_vel: eval.drum_acc,
            };
            let mut slack = SlackSteps::default();
            slack.push(SlackSteps::mask(&array4(&eval.tension)));
            let first = self.elastic_rk4(state, u, h, k1);
            let next = (1..substeps).fold(first, |s, _| {
                let e = self.elastic(&s, u);
                slack.push(SlackSteps::mask(&array4(&e.tension)));
                let k1 = State {
                    pose: s.vel,
                    vel: e.acc,
                    drum: s.drum_vel,
                    drum_vel: e.drum_acc,
                };
                self.elastic_rk4(&s, u, h, k1)
            });
            return (Evaluation { slack, ..eval }, next);
        }
        let rigid = Rigid::new(self);
        rigid.evaluate_and_advance(state, u, h, substeps, &rigid.geometry(state))
    }

    /// The exact rigid plant's cable geometry at `state` (`None` for the other plants), which
    /// [`Plant::evaluate_and_advance_at`] takes and a controller on the same geometry can share.
    pub(crate) fn rigid_geometry(&self, state: &State) -> Option<Geometry> {
        if self.kind != PlantKind::Rigid {
            return None;
        }
        Some(Rigid::new(self).geometry(state))
    }

    /// [`Plant::evaluate_and_advance`] for the exact rigid plant with its geometry at `state`
    /// already computed by [`Plant::rigid_geometry`].
    pub(crate) fn evaluate_and_advance_at(
        &self,
        state: &State,
        u: &Vec4,
        dt: f64,
        substeps: usize,
        geometry: &Geometry,
    ) -> (Evaluation, State) {
        Rigid::new(self).evaluate_and_advance(state, u, dt / substeps as f64, substeps, geometry)
    }

    /// Mechanical energy, J: kinetic (platform and drums) plus gravity, plus for the elastic plant
    /// the cables' elastic energy `½ (EA/ℓ_i) δ_i²` of the stretched ones.
    pub fn energy(&self, state: &State) -> f64 {
        let p = &self.params;
        let v = &state.vel;
        let platform = 0.5 * (p.mass * (v.x * v.x + v.y * v.y) + p.inertia * v.z * v.z);
        let gravity = p.mass * p.g() * state.pose.y;
        match self.kind {
            PlantKind::Elastic => {
                let k = Kinematics::at(p, &state.pose);
                let elastic: f64 = (0..4)
                    .map(|i| {
                        let free = self.rest_lengths[i] + p.drum_radius * state.drum[i];
                        let stretch = (k.lengths[i] - free).max(0.0);
                        0.5 * p.cable_stiffness / free * stretch * stretch
                    })
                    .sum();
                platform + 0.5 * p.motor_inertia * state.drum_vel.norm_squared() + elastic + gravity
            }
            _ => {
                let (j, _) = self.jacobian_terms(state);
                platform + 0.5 * p.reflected_inertia() * (j * v).norm_squared() + gravity
            }
        }
    }
}

/// The most RK4 steps [`simulate`] takes per interval (a bound on its run time).
pub const MAX_SUBSTEPS: usize = 1_000_000;

/// The largest RK4 step [`simulate`] takes when the caller does not choose, s.
pub const DEFAULT_MAX_SUBSTEP: f64 = 5e-4;

/// The largest ω·h, ω the elastic plant's stiffest mode and h the RK4 step, that a step may
/// take (MODEL.md §5: a step that keeps RK4 accurate there). On an undamped mode RK4's numerical
/// damping ratio, −ln|R(iωh)|/(ωh), is about (ωh)⁵/144 for small ωh and its relative frequency
/// error (ωh)⁴/120: 2·10⁻⁴ and 5·10⁻⁴ at 0.5, against the default cable's damping ratio of
/// 0.21, so the integrator neither damps away nor brings on the drum mode's instability under
/// the 1 kHz controllers. (RK4 is stable up to ωh = 2.83, but well before it damps heavily: its
/// numerical damping ratio is 0.006 at 1 and 0.27 at 2.5, more than the cable's own. The
/// default cable at the default 0.5 ms step is at 0.42.)
pub const MAX_OMEGA_STEP: f64 = 0.5;

/// The ω·h of [`simulate`]'s default substeps on the elastic plant, below [`MAX_OMEGA_STEP`].
pub const DEFAULT_OMEGA_STEP: f64 = 0.3;

/// An open-loop trajectory: one more pose and velocity than torques.
#[derive(Debug, Clone, Default)]
pub struct OpenLoop {
    /// Poses at `t = k dt`, k = 0..=T.
    pub pose: Vec<Vec3>,
    /// Velocities at the same times.
    pub velocity: Vec<Vec3>,
    /// Tensions at the start of each interval, N.
    pub tension: Vec<Vec4>,
    /// Whether the state became non-finite; the trajectory stops at the last finite state.
    pub diverged: bool,
}

/// The longest of [`simulate`]'s default substeps on `plant`, s: [`DEFAULT_MAX_SUBSTEP`], and on
/// the elastic plant at most [`DEFAULT_OMEGA_STEP`]/ω of its stiffest mode.
pub fn default_substep(plant: &Plant) -> f64 {
    // A rigid plant's ω of 0 makes the second bound infinite.
    DEFAULT_MAX_SUBSTEP.min(DEFAULT_OMEGA_STEP / plant.stiffest_mode())
}

/// Applies each row of `torques` (N·m) for `dt` seconds from `start`, in `substeps` RK4 steps per
/// interval (default: enough that each is at most [`default_substep`]; any step at most
/// [`Plant::max_step`]). The elastic plant
/// starts with each cable stretched to carry `u_i(0)/r` (to the ε/2 correction of
/// [`Plant::evaluate`], so that the drums start in exact static balance).
pub fn simulate(
    plant: &Plant,
    start: State,
    torques: &[Vec4],
    dt: f64,
    substeps: Option<usize>,
) -> Result<OpenLoop> {
    positive("dt", dt)?;
    if !start.is_finite() {
        return Err(Error::invalid(
            "x0/v0",
            format!(
                "pose {:?}, velocity {:?}",
                start.pose.as_slice(),
                start.vel.as_slice()
            ),
            "finite values",
        ));
    }
    for (k, u) in torques.iter().enumerate() {
        if !u.iter().all(|v| v.is_finite()) {
            return Err(Error::invalid(
                &format!("torques[{k}]"),
                format!("{:?}", u.as_slice()),
                "finite values",
            ));
        }
    }
    let mut plant = plant.clone();
    if let Some(u0) = torques.first() {
        // Each elastic cable starts stretched so that its drum is in static balance with the
        // first torque: r τ (1 + ε/2) = u_i(0) with ε = τ/EA.
        let (ea, r) = (plant.params().cable_stiffness, plant.params().drum_radius);
        let tension = u0.map(|u| ea * ((1.0 + 2.0 * (u / r).max(0.0) / ea).sqrt() - 1.0));
        plant.pretension(&start, &tension);
    }
    let limit = plant.max_step();
    let substeps = match substeps {
        Some(0) => return Err(Error::invalid("substeps", 0, "an integer >= 1")),
        Some(n) if n > MAX_SUBSTEPS => {
            return Err(Error::invalid(
                "substeps",
                n,
                &format!("an integer in [1, {MAX_SUBSTEPS}]"),
            ))
        }
        Some(n) => n,
        None => {
            let n = (dt / default_substep(&plant)).ceil().max(1.0);
            if n > MAX_SUBSTEPS as f64 {
                return Err(Error::invalid(
                    "dt",
                    dt,
                    &format!("an interval of at most {MAX_SUBSTEPS} RK4 steps (here {n})"),
                ));
            }
            n as usize
        }
    };
    if dt / substeps as f64 > limit {
        return Err(Error::invalid(
            "substeps",
            substeps,
            &format!(
                "enough substeps that dt/substeps <= {limit:.2e} s, the step at which RK4 stays \
                 accurate on the elastic plant's stiffest mode (ω·h <= {MAX_OMEGA_STEP})"
            ),
        ));
    }
    let mut out = OpenLoop {
        pose: vec![start.pose],
        velocity: vec![start.vel],
        ..Default::default()
    };
    let mut state = start;
    for u in torques {
        out.tension.push(plant.evaluate(&state, u).tension);
        let next = plant.advance(&state, u, dt, substeps);
        if !next.is_bounded() {
            out.diverged = true;
            out.tension.pop();
            break;
        }
        state = next;
        out.pose.push(state.pose);
        out.velocity.push(state.vel);
    }
    Ok(out)
}

/// Four exact rigid plants' [`Plant::evaluate_and_advance_at`] side by side, one robot per lane:
/// each result is bit-identical to that robot's own call. A group of fewer robots
/// fills its spare lanes with copies of one of them and ignores their results.
pub(crate) fn evaluate_and_advance_lanes(
    lanes: &[LaneInput<'_>; 4],
    dt: f64,
    substeps: usize,
    out: &mut [(Evaluation, State); 4],
) {
    #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has just been found to support AVX2, the one feature the function
        // enables.
        return unsafe { lanes_avx2(lanes, dt, substeps, out) };
    }
    lanes_evaluate_and_advance::<F64x4>(lanes, dt, substeps, out)
}

/// A plant and its state.
pub(crate) type PlantAt<'a> = (&'a Plant, &'a State);

/// Four exact rigid plants' [`Plant::rigid_geometry`] at their states side by side, one robot
/// per lane, into `out` (bit-identical to four scalar calls).
pub(crate) fn rigid_geometry_lanes(lanes: &[PlantAt<'_>; 4], out: &mut [Option<Geometry>; 4]) {
    #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has just been found to support AVX2, the one feature the function
        // enables.
        return unsafe { geometry_avx2(lanes, out) };
    }
    lanes_geometry::<F64x4>(lanes, out)
}

/// [`lanes_geometry`] compiled for AVX2.
#[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
#[target_feature(enable = "avx2")]
fn geometry_avx2(lanes: &[PlantAt<'_>; 4], out: &mut [Option<Geometry>; 4]) {
    lanes_geometry::<avx::Avx4>(lanes, out)
}

#[inline(always)]
fn lanes_geometry<V: Pack>(lanes: &[PlantAt<'_>; 4], out: &mut [Option<Geometry>; 4]) {
    let points = Points {
        anchor_x: gather4(lanes, |l, i| l.0.params.anchors[i].x),
        anchor_y: gather4(lanes, |l, i| l.0.params.anchors[i].y),
        attachment_x: gather4(lanes, |l, i| l.0.params.attachments[i].x),
        attachment_y: gather4(lanes, |l, i| l.0.params.attachments[i].y),
    };
    let pose: [V; 3] = gather3(lanes, |l, i| l.1.pose[i]);
    let vel = gather3(lanes, |l, i| l.1.vel[i]);
    let trig = pose[2].sin_cos();
    let terms = exact_terms(&points, &pose, &vel, trig);
    let j = [
        unpack4(&terms.j[0]),
        unpack4(&terms.j[1]),
        unpack4(&terms.j[2]),
    ];
    let jdx = unpack4(&terms.jdx);
    let (s, c) = (trig.0.to_array(), trig.1.to_array());
    for (k, o) in out.iter_mut().enumerate() {
        let cables = |x: &[[f64; 4]; 4]| [x[0][k], x[1][k], x[2][k], x[3][k]];
        *o = Some(Geometry {
            trig: (s[k], c[k]),
            terms: Terms {
                j: [cables(&j[0]), cables(&j[1]), cables(&j[2])],
                jdx: cables(&jdx),
            },
        });
    }
}

/// One lane's robot for [`evaluate_and_advance_lanes`]: an exact rigid plant, its state, the
/// torques held over the tick and the plant's geometry at the state.
pub(crate) struct LaneInput<'a> {
    pub(crate) plant: &'a Plant,
    pub(crate) state: &'a State,
    pub(crate) u: &'a Vec4,
    pub(crate) geometry: &'a Geometry,
}

/// [`lanes_evaluate_and_advance`] compiled for AVX2, with the lanes in its 256-bit registers.
#[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
#[target_feature(enable = "avx2")]
fn lanes_avx2(
    lanes: &[LaneInput<'_>; 4],
    dt: f64,
    substeps: usize,
    out: &mut [(Evaluation, State); 4],
) {
    lanes_evaluate_and_advance::<avx::Avx4>(lanes, dt, substeps, out)
}

#[inline(always)]
fn gather<S, V: Pack>(items: &[S; 4], f: impl Fn(&S) -> f64) -> V {
    V::from_array([f(&items[0]), f(&items[1]), f(&items[2]), f(&items[3])])
}

/// The lanes of three quantities (functions, not closures, which would be compiled without the
/// caller's target features).
#[inline(always)]
fn unpack3<V: Pack>(x: &[V; 3]) -> [[f64; 4]; 3] {
    [x[0].to_array(), x[1].to_array(), x[2].to_array()]
}

/// The lanes of four quantities.
#[inline(always)]
fn unpack4<V: Pack>(x: &[V; 4]) -> [[f64; 4]; 4] {
    [
        x[0].to_array(),
        x[1].to_array(),
        x[2].to_array(),
        x[3].to_array(),
    ]
}

/// [`gather`] of three quantities (`array::map` is not inlined on this hot path).
#[inline(always)]
fn gather3<S, V: Pack>(items: &[S; 4], f: impl Fn(&S, usize) -> f64) -> [V; 3] {
    [
        gather(items, |s| f(s, 0)),
        gather(items, |s| f(s, 1)),
        gather(items, |s| f(s, 2)),
    ]
}

/// [`gather`] of four quantities.
#[inline(always)]
fn gather4<S, V: Pack>(items: &[S; 4], f: impl Fn(&S, usize) -> f64) -> [V; 4] {
    [
        gather(items, |s| f(s, 0)),
        gather(items, |s| f(s, 1)),
        gather(items, |s| f(s, 2)),
        gather(items, |s| f(s, 3)),
    ]
}

#[inline(always)]
fn lanes_evaluate_and_advance<V: Pack>(
    lanes: &[LaneInput<'_>; 4],
    dt: f64,
    substeps: usize,
    out: &mut [(Evaluation, State); 4],
) {
    let h = dt / substeps as f64;
    let rigid = Rigid::<V>::gather(&[
        Rigid::new(lanes[0].plant),
        Rigid::new(lanes[1].plant),
        Rigid::new(lanes[2].plant),
        Rigid::new(lanes[3].plant),
    ]);
    let pose = gather3(lanes, |l, i| l.state.pose[i]);
    let vel = gather3(lanes, |l, i| l.state.vel[i]);
    let u = gather4(lanes, |l, i| l.u[i]);
    let trig = (
        gather(lanes, |l| l.geometry.trig.0),
        gather(lanes, |l| l.geometry.trig.1),
    );
    let terms = Terms {
        j: [
            gather4(lanes, |l, i| l.geometry.terms.j[0][i]),
            gather4(lanes, |l, i| l.geometry.terms.j[1][i]),
            gather4(lanes, |l, i| l.geometry.terms.j[2][i]),
        ],
        jdx: gather4(lanes, |l, i| l.geometry.terms.jdx[i]),
    };
    let (acc, tension, drum_speed) = rigid.evaluation(&terms, &vel, &u);
    let mut slack = [SlackSteps::default(); 4];
    push_lane_masks(&mut slack, &tension);
    let (mut p, mut v) = rigid.step_from(&pose, &vel, &u, h, trig, acc);
    for _ in 1..substeps {
        let (next, tension) = rigid.step_with_tension(&p, &v, &u, h);
        push_lane_masks(&mut slack, &tension);
        (p, v) = next;
    }
    let (acc, tension, drum_speed) = (unpack3(&acc), unpack4(&tension), unpack4(&drum_speed));
    let (p, v) = (unpack3(&p), unpack3(&v));
    for (k, o) in out.iter_mut().enumerate() {
        let lane = |x: &[[f64; 4]; 3]| Vec3::new(x[0][k], x[1][k], x[2][k]);
        let cables = |x: &[[f64; 4]; 4]| Vec4::new(x[0][k], x[1][k], x[2][k], x[3][k]);
        *o = (
            Evaluation {
                acc: lane(&acc),
                tension: cables(&tension),
                drum_speed: cables(&drum_speed),
                drum_acc: Vec4::zeros(),
                slack: slack[k],
            },
            State {
                pose: lane(&p),
                vel: lane(&v),
                ..*lanes[k].state
            },
        );
    }
}

/// Adds each lane's slack cables under `tension` (one pack per cable) to its summary.
#[inline(always)]
fn push_lane_masks<V: Pack>(slack: &mut [SlackSteps; 4], tension: &[V; 4]) {
    let t = unpack4(tension);
    for (k, s) in slack.iter_mut().enumerate() {
        s.push(SlackSteps::mask(&[t[0][k], t[1][k], t[2][k], t[3][k]]));
    }
}

/// A rigid plant's dynamics with the constants of its parameters derived once (a tick's eight
/// force evaluations share them), for one robot (`T = f64`) or one robot per lane.
struct Rigid<T> {
    inv_r: T,
    /// `I_m/r²` and `D/r²`, which scale `J̇Ẋ` and `J Ẋ` into the cable drive terms.
    im_r2: T,
    d_r2: T,
    reflected: T,
    weight: T,
    mass: T,
    inertia: T,
    drum_radius: T,
    wrench: [T; 3],
    coulomb: T,
    /// Whether any lane has Coulomb friction, which [`Rigid::dynamics`] adds lane by lane.
    any_coulomb: bool,
    points: Points<T>,
    /// The paper plant's constant cable terms (`J(0)`, `J̇Ẋ = 0`); `None` for the exact plant.
    home: Option<Terms<T>>,
}

/// A rigid plant's cable terms at one state: `J` by columns and `J̇Ẋ`.
#[derive(Clone, Copy)]
struct Terms<T> {
    j: [[T; 4]; 3],
    jdx: [T; 4],
}

/// A rigid plant's geometry at one state: `(sin φ, cos φ)` and the cable terms.
pub(crate) struct Geometry {
    trig: (f64, f64),
    terms: Terms<f64>,
}

impl Geometry {
    /// The Jacobian `J`, as [`Plant::jacobian_terms`] gives it.
    pub(crate) fn jacobian(&self) -> Jacobian {
        let j = &self.terms.j;
        Jacobian::from_fn(|i, k| j[k][i])
    }

    /// `J̇Ẋ`, as [`Plant::jacobian_terms`] gives it.
    pub(crate) fn jdot_xdot(&self) -> Vec4 {
        Vec4::from(self.terms.jdx)
    }
}

#[inline(always)]
fn dot4<T: Lane>(a: &[T; 4], b: &[T; 4]) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

/// The exact rigid plant's cable terms between `points` at `(pose, vel)`, with `trig` the
/// `(sin φ, cos φ)` of the pose.
#[inline(always)]
fn exact_terms<T: Lane>(
    points: &Points<T>,
    pose: &[T; 3],
    vel: &[T; 3],
    (s, c): (T, T),
) -> Terms<T> {
    let cables = Cables::between(points, pose[0], pose[1], s, c);
    Terms {
        j: cables.jacobian_columns(),
        jdx: cables.jdot_xdot(vel),
    }
}

/// `a + b·k` by components.
#[inline(always)]
fn add_scaled<T: Lane>(a: &[T; 3], b: &[T; 3], k: T) -> [T; 3] {
    [a[0] + b[0] * k, a[1] + b[1] * k, a[2] + b[2] * k]
}

/// RK4's `x0 + k1 h/6 + k2 h/3 + k3 h/3 + k4 h/6` from `[x0, k1, k2, k3, k4]`.
#[inline(always)]
fn rk4_sum<T: Lane>([x0, k1, k2, k3, k4]: [&[T; 3]; 5], h6: T, h3: T) -> [T; 3] {
    let mut out = *x0;
    for (i, o) in out.iter_mut().enumerate() {
        *o = x0[i] + k1[i] * h6 + k2[i] * h3 + k3[i] * h3 + k4[i] * h6;
    }
    out
}

#[inline(always)]
fn array3(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

#[inline(always)]
fn array4(v: &Vec4) -> [f64; 4] {
    [v.x, v.y, v.z, v.w]
}

impl Rigid<f64> {
    fn new(plant: &Plant) -> Self {
        let p = &plant.params;
        let inv_r = 1.0 / p.drum_radius;
        let home = (plant.kind == PlantKind::Paper).then(|| {
            let j = &plant.home_jacobian;
            Terms {
                j: [0, 1, 2].map(|k| [j[(0, k)], j[(1, k)], j[(2, k)], j[(3, k)]]),
                jdx: [0.0; 4],
            }
        });
        Rigid {
            inv_r,
            im_r2: p.motor_inertia * inv_r * inv_r,
            d_r2: p.viscous_friction * inv_r * inv_r,
            reflected: p.reflected_inertia(),
            weight: p.mass * p.g(),
            mass: p.mass,
            inertia: p.inertia,
            drum_radius: p.drum_radius,
            wrench: array3(&plant.external_wrench),
            coulomb: p.coulomb_friction,
            any_coulomb: p.coulomb_friction > 0.0,
            points: Points::of(p),
            home,
        }
    }

    /// The geometry at `state`.
    #[inline]
    fn geometry(&self, state: &State) -> Geometry {
        let trig = self.trig(state.pose.z);
        let terms = self.terms(&array3(&state.pose), &array3(&state.vel), trig);
        Geometry { trig, terms }
    }

    /// [`Rigid::evaluation`] as an [`Evaluation`].
    fn evaluate(&self, t: &Terms<f64>, vel: &Vec3, u: &Vec4) -> Evaluation {
        let (acc, tension, drum_speed) = self.evaluation(t, &array3(vel), &array4(u));
        Evaluation {
            acc: Vec3::from(acc),
            tension: Vec4::from(tension),
            drum_speed: Vec4::from(drum_speed),
            drum_acc: Vec4::zeros(),
            slack: SlackSteps::default(),
        }
    }

    /// [`Rigid::step`] of a [`State`].
    fn step_state(&self, state: &State, u: &Vec4, h: f64) -> State {
        let (pose, vel) = self.step(&array3(&state.pose), &array3(&state.vel), &array4(u), h);
        State {
            pose: Vec3::from(pose),
            vel: Vec3::from(vel),
            ..*state
        }
    }

    /// An evaluation at `state` (whose geometry is `geometry`) and `substeps` RK4 steps of `h`
    /// from it, which reuse the evaluation as their first stage.
    fn evaluate_and_advance(
        &self,
        state: &State,
        u: &Vec4,
        h: f64,
        substeps: usize,
        geometry: &Geometry,
    ) -> (Evaluation, State) {
        let mut eval = self.evaluate(&geometry.terms, &state.vel, u);
        eval.slack.push(SlackSteps::mask(&array4(&eval.tension)));
        let (pose, vel) = self.step_from(
            &array3(&state.pose),
            &array3(&state.vel),
            &array4(u),
            h,
            geometry.trig,
            array3(&eval.acc),
        );
        let first = State {
            pose: Vec3::from(pose),
            vel: Vec3::from(vel),
            ..*state
        };
        let u4 = array4(u);
        let next = (1..substeps).fold(first, |s, _| {
            let ((pose, vel), tension) =
                self.step_with_tension(&array3(&s.pose), &array3(&s.vel), &u4, h);
            eval.slack.push(SlackSteps::mask(&tension));
            State {
                pose: Vec3::from(pose),
                vel: Vec3::from(vel),
                ..s
            }
        });
        (eval, next)
    }
}

impl<V: Pack> Rigid<V> {
    /// Four exact rigid plants' constants, one per lane.
    #[inline(always)]
    fn gather(parts: &[Rigid<f64>; 4]) -> Self {
        Rigid {
            inv_r: gather(parts, |r| r.inv_r),
            im_r2: gather(parts, |r| r.im_r2),
            d_r2: gather(parts, |r| r.d_r2),
            reflected: gather(parts, |r| r.reflected),
            weight: gather(parts, |r| r.weight),
            mass: gather(parts, |r| r.mass),
            inertia: gather(parts, |r| r.inertia),
            drum_radius: gather(parts, |r| r.drum_radius),
            wrench: gather3(parts, |r, i| r.wrench[i]),
            coulomb: gather(parts, |r| r.coulomb),
            any_coulomb: parts.iter().any(|r| r.any_coulomb),
            points: Points {
                anchor_x: gather4(parts, |r, i| r.points.anchor_x[i]),
                anchor_y: gather4(parts, |r, i| r.points.anchor_y[i]),
                attachment_x: gather4(parts, |r, i| r.points.attachment_x[i]),
                attachment_y: gather4(parts, |r, i| r.points.attachment_y[i]),
            },
            home: None,
        }
    }
}

impl<T: Lane> Rigid<T> {
    /// `(sin φ, cos φ)`, which the paper plant's constant Jacobian never needs.
    #[inline(always)]
    fn trig(&self, phi: T) -> (T, T) {
        match self.home {
            Some(_) => (T::splat(0.0), T::splat(1.0)),
            None => phi.sin_cos(),
        }
    }

    /// [`Rigid::trig`] at an RK4 stage that moved the orientation from φ (with `trig` its sine
    /// and cosine) by `delta` to `phi`.
    #[inline(always)]
    fn stage_trig(&self, trig: (T, T), delta: T, phi: T) -> (T, T) {
        match self.home {
            Some(_) => trig,
            None => rotated(trig, delta, phi),
        }
    }

    #[inline(always)]
    fn terms(&self, pose: &[T; 3], vel: &[T; 3], trig: (T, T)) -> Terms<T> {
        match &self.home {
            Some(home) => *home,
            None => exact_terms(&self.points, pose, vel, trig),
        }
    }

    /// The forward dynamics of seed eq. (10) (see [`Plant::evaluate`]): the acceleration, the
    /// cable drive terms `(I_m J̇Ẋ + D J Ẋ)/r² + (u + C s(q̇))/r` and `L̇`.
    #[inline(always)]
    fn dynamics(&self, t: &Terms<T>, vel: &[T; 3], u: &[T; 4]) -> ([T; 3], [T; 4], [T; 4]) {
        let [j0, j1, j2] = &t.j;
        // Loops, not closures: a closure is compiled without the caller's target features.
        let mut drive = [T::splat(0.0); 4];
        let mut ldot = [T::splat(0.0); 4];
        for i in 0..4 {
            ldot[i] = j0[i] * vel[0] + j1[i] * vel[1] + j2[i] * vel[2];
            drive[i] = t.jdx[i] * self.im_r2 + ldot[i] * self.d_r2 + u[i] * self.inv_r;
        }
        // A correction after the loop keeps the frictionless loop branch-free (and vectorized);
        // it goes lane by lane because the lanes' robots may differ in friction.
        if self.any_coulomb {
            for k in 0..T::LANES {
                let (friction, inv_r) = (self.coulomb.lane(k), self.inv_r.lane(k));
                if friction > 0.0 {
                    for (d, l) in drive.iter_mut().zip(&ldot) {
                        let torque = coulomb_torque(friction, l.lane(k) * inv_r);
                        d.set_lane(k, d.lane(k) + torque * inv_r);
                    }
                }
            }
        }
        let k = self.reflected;
        let m_eff = Sym3 {
            a00: self.mass + k * dot4(j0, j0),
            a01: k * dot4(j0, j1),
            a02: k * dot4(j0, j2),
            a11: self.mass + k * dot4(j1, j1),
            a12: k * dot4(j1, j2),
            a22: self.inertia + k * dot4(j2, j2),
        };
        let w = &self.wrench;
        let rhs = [
            w[0] - dot4(j0, &drive),
            w[1] - self.weight - dot4(j1, &drive),
            w[2] - dot4(j2, &drive),
        ];
        (m_eff.solve(&rhs), drive, ldot)
    }

    /// The acceleration, the tensions and the drum speeds (see [`Plant::evaluate`]).
    #[inline(always)]
    fn evaluation(&self, t: &Terms<T>, vel: &[T; 3], u: &[T; 4]) -> ([T; 3], [T; 4], [T; 4]) {
        let (acc, drive, ldot) = self.dynamics(t, vel, u);
        let [j0, j1, j2] = &t.j;
        let mut tension = drive;
        let mut drum_speed = ldot;
        for i in 0..4 {
            tension[i] =
                (j0[i] * acc[0] + j1[i] * acc[1] + j2[i] * acc[2]) * self.reflected + drive[i];
            drum_speed[i] = ldot[i] / self.drum_radius;
        }
        (acc, tension, drum_speed)
    }

    #[inline(always)]
    fn acceleration(&self, pose: &[T; 3], vel: &[T; 3], trig: (T, T), u: &[T; 4]) -> [T; 3] {
        self.dynamics(&self.terms(pose, vel, trig), vel, u).0
    }

    /// One RK4 step of length `h` from `(pose, vel)`.
    #[inline(always)]
    fn step(&self, pose: &[T; 3], vel: &[T; 3], u: &[T; 4], h: f64) -> ([T; 3], [T; 3]) {
        let trig = self.trig(pose[2]);
        let acc = self.acceleration(pose, vel, trig, u);
        self.step_from(pose, vel, u, h, trig, acc)
    }

    /// [`Rigid::step`], which also returns the tensions at its start (the physics step's slack
    /// check needs them; they cost four dot products beyond the acceleration).
    #[inline(always)]
    fn step_with_tension(
        &self,
        pose: &[T; 3],
        vel: &[T; 3],
        u: &[T; 4],
        h: f64,
    ) -> (([T; 3], [T; 3]), [T; 4]) {
        let trig = self.trig(pose[2]);
        let (acc, tension, _) = self.evaluation(&self.terms(pose, vel, trig), vel, u);
        (self.step_from(pose, vel, u, h, trig, acc), tension)
    }

    /// One RK4 step of length `h` from `(p0, v0)`, whose `(sin φ, cos φ)` and acceleration are
    /// `trig` and `a1`. The stages' orientations are reached from `trig` by [`rotated`].
    #[inline(always)]
    fn step_from(
        &self,
        p0: &[T; 3],
        v0: &[T; 3],
        u: &[T; 4],
        h: f64,
        trig: (T, T),
        a1: [T; 3],
    ) -> ([T; 3], [T; 3]) {
        let (start, half) = ((p0, v0, trig), T::splat(h / 2.0));
        let (v2, a2) = self.stage(start, u, v0, &a1, half);
        let (v3, a3) = self.stage(start, u, &v2, &a2, half);
        let (v4, a4) = self.stage(start, u, &v3, &a3, T::splat(h));
        let (h6, h3) = (T::splat(h / 6.0), T::splat(h / 3.0));
        (
            rk4_sum([p0, v0, &v2, &v3, &v4], h6, h3),
            rk4_sum([v0, &a1, &a2, &a3, &a4], h6, h3),
        )
    }

    /// An RK4 stage from the step's start `(p0, v0)` with orientation `trig`: the velocity and
    /// the acceleration at `(p0 + v dt, v0 + a dt)`.
    #[inline(always)]
    fn stage(
        &self,
        (p0, v0, trig): (&[T; 3], &[T; 3], (T, T)),
        u: &[T; 4],
        v: &[T; 3],
        a: &[T; 3],
        dt: T,
    ) -> ([T; 3], [T; 3]) {
        let (pose, vel) = (add_scaled(p0, v, dt), add_scaled(v0, a, dt));
        let trig = self.stage_trig(trig, v[2] * dt, pose[2]);
        (vel, self.acceleration(&pose, &vel, trig, u))
    }
}

/// `(sin, cos)` of `φ + δ` from `(sin φ, cos φ)`, for the small δ by which an RK4 stage turns the
/// platform: Taylor series of `sin δ` and `cos δ − 1` (truncation below 1e-19 for |δ| < 1/16,
/// that is up to 125 rad/s at the default 0.5 ms step) replace a libm call, and the sums agree
/// with `sin_cos(φ + δ)` to rounding. Larger turns take `phi`, the stage's `φ + δ`, to
/// `sin_cos`; so do non-finite ones (lane by lane: the series is computed for every lane and
/// replaced where it does not apply).
#[inline(always)]
fn rotated<T: Lane>((s, c): (T, T), delta: T, phi: T) -> (T, T) {
    let k = T::splat;
    let d2 = delta * delta;
    let sin_d = delta
        + delta
            * d2
            * (k(-1.0 / 6.0)
                + d2 * (k(1.0 / 120.0) + d2 * (k(-1.0 / 5040.0) + d2 * k(1.0 / 362880.0))));
    let cos_d_m1 = -d2
        * (k(0.5)
            - d2 * (k(1.0 / 24.0)
                - d2 * (k(1.0 / 720.0) - d2 * (k(1.0 / 40320.0) - d2 * k(1.0 / 3628800.0)))));
    let (mut s1, mut c1) = (
        s + (s * cos_d_m1 + c * sin_d),
        c + (c * cos_d_m1 - s * sin_d),
    );
    if !delta.abs().all_below(SERIES_TURN) {
        for lane in 0..T::LANES {
            if !delta.lane(lane).abs().all_below(SERIES_TURN) {
                let (s, c) = phi.lane(lane).sin_cos();
                s1.set_lane(lane, s);
                c1.set_lane(lane, c);
            }
        }
    }
    (s1, c1)
}

/// The largest turn, rad, that [`rotated`] takes by its series.
const SERIES_TURN: f64 = 0.0625;

/// The upper triangle of a symmetric 3×3 matrix (`M_eff`, which is symmetric positive definite
/// for any `J`).
struct Sym3<T> {
    a00: T,
    a01: T,
    a02: T,
    a11: T,
    a12: T,
    a22: T,
}

impl<T: Lane> Sym3<T> {
    /// Solves `m x = b` by the adjugate: the determinant is positive on finite input; a non-finite
    /// state gives NaN, which the callers detect and report.
    #[inline(always)]
    fn solve(&self, b: &[T; 3]) -> [T; 3] {
        let Sym3 {
            a00: a,
            a01: d,
            a02: e,
            a11: bb,
            a12: f,
            a22: c,
        } = *self;
        let c00 = bb * c - f * f;
        let c01 = e * f - d * c;
        let c02 = d * f - bb * e;
        let c11 = a * c - e * e;
        let c12 = d * e - a * f;
        let c22 = a * bb - d * d;
        let inv_det = T::splat(1.0) / (a * c00 + d * c01 + e * c02);
        [
            (c00 * b[0] + c01 * b[1] + c02 * b[2]) * inv_det,
            (c01 * b[0] + c11 * b[1] + c12 * b[2]) * inv_det,
            (c02 * b[0] + c12 * b[1] + c22 * b[2]) * inv_det,
        ]
    }
}

/// Checks an integration step: finite, `> 0`, and at most `max`, naming `field`.
pub fn check_step(field: &str, dt: f64, max: f64) -> Result<f64> {
    positive(field, dt)?;
    if dt > max {
        return Err(Error::invalid(field, dt, &format!("a step <= {max} s")));
    }
    Ok(dt)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_huge_finite_state_is_not_bounded() {
        let home = State::platform(Vec3::new(0.1, -0.2, 0.3), Vec3::new(1.0, 2.0, -3.0));
        assert!(home.is_bounded());
        let mut huge = home;
        huge.pose.z = 6.6e147;
        assert!(huge.is_finite() && !huge.is_bounded());
        let mut spinning = home;
        spinning.drum_vel[2] = -2.0 * STATE_BOUND;
        assert!(!spinning.is_bounded());
        let mut nan = home;
        nan.vel.x = f64::NAN;
        assert!(!nan.is_bounded());
    }

    #[test]
    fn unknown_plant_lists_valid_names() {
        let e = PlantKind::parse("flexible").unwrap_err();
        assert!(e.to_string().contains("rigid, paper, elastic"), "{e}");
    }

    #[test]
    fn rotated_matches_sin_cos_to_rounding() {
        for k in 0..=200 {
            let phi = -1.5 + 0.015 * f64::from(k);
            for m in -40..=40 {
                // Past ±1/16 the libm fallback takes over.
                let delta = 0.07 * f64::from(m) / 40.0;
                let (s, c) = rotated(phi.sin_cos(), delta, phi + delta);
                let (s_ref, c_ref) = (phi + delta).sin_cos();
                assert!(
                    (s - s_ref).abs() < 4e-16 && (c - c_ref).abs() < 4e-16,
                    "φ = {phi}, δ = {delta}: ({s}, {c}) vs ({s_ref}, {c_ref})"
                );
            }
        }
        assert!(rotated((0.0, 1.0), f64::NAN, f64::NAN).0.is_nan());
    }

    /// Four robots that differ in every parameter the lanes gather, in states that take the
    /// per-lane branches: a fast spin (past the series' turn, in one lane only), Coulomb friction
    /// in two lanes, and a non-finite state.
    fn mixed_lanes() -> Vec<(Plant, State, Vec4)> {
        let spins = [0.3, 200.0, -1.0, 0.0];
        (0..4)
            .map(|k| {
                let f = f64::from(k);
                let mut params = RobotParams {
                    mass: 2.0 + 0.3 * f,
                    inertia: 0.04 + 0.01 * f,
                    viscous_friction: 0.002 * f,
                    coulomb_friction: if k % 2 == 1 { 0.01 * f } else { 0.0 },
                    ..RobotParams::default()
                };
                params.anchors[k as usize].x += 0.003 * (f - 1.5);
                params.attachments[(k as usize + 1) % 4].y -= 0.002 * f;
                let mut plant = Plant::new(params, PlantKind::Rigid).unwrap();
                plant.set_external_wrench(Vec3::new(0.5 * f, -0.2, 0.01 * f));
                let mut state = State::platform(
                    Vec3::new(0.01 * f, -0.02 + 0.01 * f, 0.05 * (f - 1.0)),
                    Vec3::new(0.1 - 0.05 * f, 0.02 * f, spins[k as usize]),
                );
                if k == 3 {
                    state.vel.x = f64::NAN;
                }
                (
                    plant,
                    state,
                    Vec4::new(0.4 + 0.1 * f, 0.5, 0.3 - 0.05 * f, 0.6),
                )
            })
            .collect()
    }

    /// A four-lane kernel: [`evaluate_and_advance_lanes`] or one of its instances.
    type Kernel = fn(&[LaneInput<'_>; 4], f64, usize, &mut [(Evaluation, State); 4]);

    fn lanes_match_scalar(kernel: Kernel) {
        let robots = mixed_lanes();
        let geometry: Vec<Geometry> = robots
            .iter()
            .map(|(p, s, _)| p.rigid_geometry(s).unwrap())
            .collect();
        let lane = |k: usize| LaneInput {
            plant: &robots[k].0,
            state: &robots[k].1,
            u: &robots[k].2,
            geometry: &geometry[k],
        };
        let mut got = [(Evaluation::default(), State::default()); 4];
        kernel(&[lane(0), lane(1), lane(2), lane(3)], 1e-3, 2, &mut got);
        // Rust leaves the sign and payload of a NaN result unspecified: any NaN is the same.
        let bits = |v: &[f64]| {
            v.iter()
                .map(|x| if x.is_nan() { f64::NAN } else { *x }.to_bits())
                .collect::<Vec<_>>()
        };
        for (k, (eval, next)) in got.iter().enumerate() {
            let (plant, state, u) = &robots[k];
            let (want_eval, want) = plant.evaluate_and_advance_at(state, u, 1e-3, 2, &geometry[k]);
            assert_eq!(
                bits(eval.acc.as_slice()),
                bits(want_eval.acc.as_slice()),
                "lane {k}"
            );
            assert_eq!(
                bits(eval.tension.as_slice()),
                bits(want_eval.tension.as_slice())
            );
            assert_eq!(
                bits(eval.drum_speed.as_slice()),
                bits(want_eval.drum_speed.as_slice())
            );
            assert_eq!(
                bits(next.pose.as_slice()),
                bits(want.pose.as_slice()),
                "lane {k}"
            );
            assert_eq!(
                bits(next.vel.as_slice()),
                bits(want.vel.as_slice()),
                "lane {k}"
            );
        }
        assert!(!got[3].1.is_finite() && got[0].1.is_finite());
    }

    #[test]
    fn portable_lanes_are_bit_identical_to_the_scalar_plant() {
        lanes_match_scalar(lanes_evaluate_and_advance::<F64x4>);
    }

    #[test]
    fn dispatched_lanes_are_bit_identical_to_the_scalar_plant() {
        // AVX2 where the CPU has it, the portable lanes otherwise.
        lanes_match_scalar(evaluate_and_advance_lanes);
    }

    /// A four-lane geometry kernel: [`rigid_geometry_lanes`] or one of its instances.
    type GeometryKernel = fn(&[PlantAt<'_>; 4], &mut [Option<Geometry>; 4]);

    fn geometry_lanes_match_scalar(kernel: GeometryKernel) {
        let robots = mixed_lanes();
        let lane = |k: usize| (&robots[k].0, &robots[k].1);
        let mut got = [const { None }; 4];
        kernel(&[lane(0), lane(1), lane(2), lane(3)], &mut got);
        let canonical = |x: f64| if x.is_nan() { f64::NAN } else { x }.to_bits();
        let bits = |g: &Geometry| {
            let t = &g.terms;
            [g.trig.0, g.trig.1]
                .into_iter()
                .chain(t.j.iter().flatten().copied())
                .chain(t.jdx)
                .map(canonical)
                .collect::<Vec<_>>()
        };
        for (k, g) in got.iter().enumerate() {
            let want = robots[k].0.rigid_geometry(&robots[k].1).unwrap();
            assert_eq!(bits(g.as_ref().unwrap()), bits(&want), "lane {k}");
        }
    }

    #[test]
    fn portable_geometry_lanes_are_bit_identical_to_the_scalar_plant() {
        geometry_lanes_match_scalar(lanes_geometry::<F64x4>);
    }

    #[test]
    fn dispatched_geometry_lanes_are_bit_identical_to_the_scalar_plant() {
        geometry_lanes_match_scalar(rigid_geometry_lanes);
    }

    #[test]
    fn paper_and_rigid_agree_at_home_at_rest() {
        let u = Vec4::new(0.5, 0.5, 0.2, 0.2);
        let s = State::default();
        let a = Plant::new(RobotParams::default(), PlantKind::Rigid)
            .unwrap()
            .evaluate(&s, &u);
        let b = Plant::new(RobotParams::default(), PlantKind::Paper)
            .unwrap()
            .evaluate(&s, &u);
        assert!((a.acc - b.acc).norm() < 1e-12);
    }
}
