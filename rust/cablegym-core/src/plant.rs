//! The rigid-cable plant and the seed's constant-Jacobian plant (MODEL.md §4), integrated with
//! fixed-step RK4.

use crate::error::{positive, Error, Result};
use crate::kinematics::{Cable, Kinematics};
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
        let (acc, rows, drive, ldot) = self.solve(state, u);
        let k = self.params.motor_inertia / self.params.drum_radius.powi(2);
        let tension = Vec4::from_fn(|i, _| rows[i].dot(&acc) * k + drive[i]);
        Evaluation {
            acc,
            tension,
            drum_speed: ldot / self.params.drum_radius,
        }
    }

    /// The platform acceleration alone (what the integrator needs).
    pub fn acceleration(&self, state: &State, u: &Vec4) -> Vec3 {
        self.solve(state, u).0
    }

    /// Forward dynamics: the acceleration, the Jacobian rows, the cable drive terms
    /// `(I_m J̇Ẋ + D J Ẋ)/r² + u/r` and `L̇`. One pass over the cables accumulates JᵀJ and
    /// Jᵀ·drive without forming J.
    #[inline]
    fn solve(&self, state: &State, u: &Vec4) -> (Vec3, [Vec3; 4], Vec4, Vec4) {
        let p = &self.params;
        let vel = &state.vel;
        let inv_r = 1.0 / p.drum_radius;
        let (im_r2, d_r2) = (
            p.motor_inertia * inv_r * inv_r,
            p.viscous_friction * inv_r * inv_r,
        );
        let (s, c) = match self.kind {
            PlantKind::Rigid => state.pose.z.sin_cos(),
            PlantKind::Paper => (0.0, 1.0),
        };
        let mut rows = [Vec3::zeros(); 4];
        let mut drive = Vec4::zeros();
        let mut ldot = Vec4::zeros();
        let mut jtj = Matrix3::zeros();
        let mut jt_drive = Vec3::zeros();
        for i in 0..4 {
            let (row, jdx) = match self.kind {
                PlantKind::Rigid => {
                    let cable = Cable::at(p, i, state.pose.x, state.pose.y, s, c);
                    (cable.row, cable.jdot_xdot(vel))
                }
                PlantKind::Paper => (self.home_jacobian.row(i).transpose(), 0.0),
            };
            ldot[i] = row.dot(vel);
            drive[i] = jdx * im_r2 + ldot[i] * d_r2 + u[i] * inv_r;
            jtj += row * row.transpose();
            jt_drive += row * drive[i];
            rows[i] = row;
        }
        let m_eff = Matrix3::from_diagonal(&Vec3::new(p.mass, p.mass, p.inertia))
            + jtj * p.reflected_inertia();
        let acc = solve_spd3(&m_eff, &(-Vec3::new(0.0, p.mass * p.g(), 0.0) - jt_drive));
        (acc, rows, drive, ldot)
    }

    /// One classic RK4 step of length `dt` with `u` held, returning the new state.
    pub fn rk4_step(&self, state: &State, u: &Vec4, dt: f64) -> State {
        let f = |s: &State| (s.vel, self.acceleration(s, u));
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

/// Solves `m x = b` for a symmetric 3×3 `m` by its adjugate: `M_eff` is symmetric positive
/// definite for any `J`, so the determinant is positive on finite input; a non-finite state gives
/// NaN, which the callers detect and report.
fn solve_spd3(m: &Matrix3<f64>, b: &Vec3) -> Vec3 {
    let (a, d, e) = (m[(0, 0)], m[(0, 1)], m[(0, 2)]);
    let (bb, f, c) = (m[(1, 1)], m[(1, 2)], m[(2, 2)]);
    let c00 = bb * c - f * f;
    let c01 = e * f - d * c;
    let c02 = d * f - bb * e;
    let c11 = a * c - e * e;
    let c12 = d * e - a * f;
    let c22 = a * bb - d * d;
    let inv_det = 1.0 / (a * c00 + d * c01 + e * c02);
    Vec3::new(
        (c00 * b.x + c01 * b.y + c02 * b.z) * inv_det,
        (c01 * b.x + c11 * b.y + c12 * b.z) * inv_det,
        (c02 * b.x + c12 * b.y + c22 * b.z) * inv_det,
    )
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
