//! The rigid-cable plant and the seed's constant-Jacobian plant (MODEL.md §4), integrated with
//! fixed-step RK4.

use crate::error::{positive, Error, Result};
use crate::kinematics::Kinematics;
use crate::params::RobotParams;
use crate::{Jacobian, Vec3, Vec4};
use nalgebra::Matrix3;

/// Which cable model the plant uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlantKind {
    /// Rigid cables with the exact pose-dependent `J(X)` and `J̇Ẋ` (the default).
    Rigid,
    /// The seed's small-motion model: `J = J(0)` constant and `J̇ = 0` (seed eqs. (7)–(8)).
    Paper,
}

impl PlantKind {
    /// The names users pass, in the order of the variants.
    pub const NAMES: [&'static str; 2] = ["rigid", "paper"];

    /// Parses `"rigid"` or `"paper"`.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "rigid" => Ok(PlantKind::Rigid),
            "paper" => Ok(PlantKind::Paper),
            _ => Err(Error::unknown("plant", name, &Self::NAMES)),
        }
    }
}

/// The platform's mechanical state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct State {
    /// Pose `X = [x, y, φ]`, m, m, rad.
    pub pose: Vec3,
    /// Velocity `Ẋ`, m/s, m/s, rad/s.
    pub vel: Vec3,
}

impl State {
    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.pose
            .iter()
            .chain(self.vel.iter())
            .all(|v| v.is_finite())
    }
}

/// What the plant computes at one instant.
#[derive(Debug, Clone, Copy)]
pub struct Evaluation {
    /// Platform acceleration `Ẍ`.
    pub acc: Vec3,
    /// Cable tensions `τ`, N (negative means the rigid-cable assumption broke: slack).
    pub tension: Vec4,
    /// Drum angular velocities `q̇ = J Ẋ / r`, rad/s (for the energy metric).
    pub drum_speed: Vec4,
}

/// A plant: the true parameters of one robot and its cable model.
#[derive(Debug, Clone)]
pub struct Plant {
    params: RobotParams,
    kind: PlantKind,
    home_jacobian: Jacobian,
}

impl Plant {
    /// A plant of `kind` with validated `params`.
    pub fn new(params: RobotParams, kind: PlantKind) -> Result<Self> {
        params.validate()?;
        let home_jacobian = Kinematics::at(&params, &Vec3::zeros()).jacobian;
        Ok(Plant {
            params,
            kind,
            home_jacobian,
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

    /// `J` and `J̇Ẋ` as this plant models them at `state`.
    pub fn jacobian_terms(&self, state: &State) -> (Jacobian, Vec4) {
        match self.kind {
            PlantKind::Rigid => {
                let k = Kinematics::at(&self.params, &state.pose);
                (k.jacobian, k.jdot_xdot(&state.vel))
            }
            PlantKind::Paper => (self.home_jacobian, Vec4::zeros()),
        }
    }

    /// Forward dynamics (seed eq. (10), exact form of MODEL.md §4) for motor torques `u`, N·m
    /// (positive winds the cable in):
    /// `(M + (I_m/r²) JᵀJ) Ẍ = −G − Jᵀ[(I_m J̇Ẋ + D J Ẋ)/r² + u/r]`, and the tensions
    /// `τ = (I_m (J Ẍ + J̇Ẋ) + D J Ẋ)/r² + u/r`.
    pub fn evaluate(&self, state: &State, u: &Vec4) -> Evaluation {
        let p = &self.params;
        let (j, jdx) = self.jacobian_terms(state);
        let r = p.drum_radius;
        let r2 = r * r;
        let ldot = j * state.vel;
        let m = Matrix3::from_diagonal(&Vec3::new(p.mass, p.mass, p.inertia));
        let m_eff = m + j.transpose() * j * p.reflected_inertia();
        let gravity = Vec3::new(0.0, p.mass * p.g(), 0.0);
        let drive = (jdx * p.motor_inertia + ldot * p.viscous_friction) / r2 + u / r;
        let rhs = -gravity - j.transpose() * drive;
        // M_eff is symmetric positive definite for any J, so Cholesky cannot fail on finite input;
        // a non-finite state falls back to NaN, which the callers detect and report.
        let acc = m_eff
            .cholesky()
            .map_or(Vec3::repeat(f64::NAN), |c| c.solve(&rhs));
        let tension = (j * acc) * (p.motor_inertia / r2) + drive;
        Evaluation {
            acc,
            tension,
            drum_speed: ldot / r,
        }
    }

    /// One classic RK4 step of length `dt` with `u` held, returning the new state.
    pub fn rk4_step(&self, state: &State, u: &Vec4, dt: f64) -> State {
        let f = |s: &State| (s.vel, self.evaluate(s, u).acc);
        let add = |s: &State, k: &(Vec3, Vec3), h: f64| State {
            pose: s.pose + k.0 * h,
            vel: s.vel + k.1 * h,
        };
        let k1 = f(state);
        let k2 = f(&add(state, &k1, dt / 2.0));
        let k3 = f(&add(state, &k2, dt / 2.0));
        let k4 = f(&add(state, &k3, dt));
        State {
            pose: state.pose + (k1.0 + (k2.0 + k3.0) * 2.0 + k4.0) * (dt / 6.0),
            vel: state.vel + (k1.1 + (k2.1 + k3.1) * 2.0 + k4.1) * (dt / 6.0),
        }
    }

    /// Integrates over `dt` in `substeps` equal RK4 steps with `u` held.
    pub fn advance(&self, state: &State, u: &Vec4, dt: f64, substeps: usize) -> State {
        let h = dt / substeps as f64;
        (0..substeps).fold(*state, |s, _| self.rk4_step(&s, u, h))
    }

    /// Mechanical energy `½ẊᵀM_effẊ + m g y`, J (the drums' kinetic energy included).
    pub fn energy(&self, state: &State) -> f64 {
        let p = &self.params;
        let (j, _) = self.jacobian_terms(state);
        let ldot = j * state.vel;
        let platform = 0.5
            * (p.mass * (state.vel.x.powi(2) + state.vel.y.powi(2))
                + p.inertia * state.vel.z.powi(2));
        platform + 0.5 * p.reflected_inertia() * ldot.norm_squared() + p.mass * p.g() * state.pose.y
    }
}

/// The largest RK4 step [`simulate`] takes when the caller does not choose, s.
pub const DEFAULT_MAX_SUBSTEP: f64 = 5e-4;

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

/// Applies each row of `torques` (N·m) for `dt` seconds from `start`, in `substeps` RK4 steps per
/// interval (default: enough that each is at most [`DEFAULT_MAX_SUBSTEP`]).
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
            format!("{:?}", start),
            "finite values",
        ));
    }
    for (k, u) in torques.iter().enumerate() {
        if !u.iter().all(|v| v.is_finite()) {
            return Err(Error::invalid(
                &format!("torques[{k}]"),
                u.transpose(),
                "finite values",
            ));
        }
    }
    let substeps = match substeps {
        Some(0) => return Err(Error::invalid("substeps", 0, "an integer >= 1")),
        Some(n) => n,
        None => (dt / DEFAULT_MAX_SUBSTEP).ceil().max(1.0) as usize,
    };
    let mut out = OpenLoop {
        pose: vec![start.pose],
        velocity: vec![start.vel],
        ..Default::default()
    };
    let mut state = start;
    for u in torques {
        out.tension.push(plant.evaluate(&state, u).tension);
        let next = plant.advance(&state, u, dt, substeps);
        if !next.is_finite() {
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
    fn unknown_plant_lists_valid_names() {
        let e = PlantKind::parse("elastic").unwrap_err();
        assert!(e.to_string().contains("rigid, paper"), "{e}");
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
