//! Tension distribution for one degree of redundancy (MODEL.md §7): the closed form of Pott's
//! method, with the null vector of `Jᵀ` chosen positive.

use crate::params::RobotParams;
use crate::{Jacobian, Vec3, Vec4};
use nalgebra::Matrix3;

/// The unit null vector `n` of `Jᵀ` (so `Jᵀ n = 0`), with the sign that makes its components
/// positive. `None` when no sign does: the pose is outside the wrench-closure workspace.
///
/// Component i is `(−1)^i` times the 3×3 minor of `Jᵀ` without column i (a generalized cross
/// product), which is exact and needs no decomposition.
pub fn null_vector(j: &Jacobian) -> Option<Vec4> {
    let n = positive_null_direction(j)?;
    let norm = n.norm();
    if !(norm.is_finite() && norm > 0.0) {
        return None;
    }
    Some(n / norm)
}

/// A null vector of `Jᵀ` with positive components, not normalized (its scale cancels in the
/// distribution); `None` when none exists.
#[inline]
fn positive_null_direction(j: &Jacobian) -> Option<Vec4> {
    let minor = |skip: usize| {
        let rows = match skip {
            0 => [1, 2, 3],
            1 => [0, 2, 3],
            2 => [0, 1, 3],
            _ => [0, 1, 2],
        };
        Matrix3::from_fn(|a, b| j[(rows[a], b)]).determinant()
    };
    let n = Vec4::new(minor(0), -minor(1), minor(2), -minor(3));
    if !n.iter().all(|v| v.is_finite()) {
        return None;
    }
    if n.iter().all(|&v| v > 0.0) {
        Some(n)
    } else if n.iter().all(|&v| v < 0.0) {
        Some(-n)
    } else {
        None
    }
}

/// The result of distributing one command.
#[derive(Debug, Clone, Copy)]
pub struct Distribution {
    /// Motor torques to apply, N·m (positive winds in).
    pub u: Vec4,
    /// Tensions the model predicts for `u` at the commanded acceleration, N.
    pub tension: Vec4,
    /// Whether `τ_min ≤ τ ≤ τ_max` was met exactly with the commanded wrench. When `false`
    /// the tensions were saturated (see [`distribute`]) and the wrench is not exactly delivered.
    pub feasible: bool,
}

/// Motor torques that give the task-space acceleration `acc_cmd` under the model `model`, with the
/// slackest cable at `τ_min` (the minimum-norm feasible solution).
///
/// With the platform wrench `W = M̂ Ẍ_cmd + Ĝ`, the tensions are `τ = −(Jᵀ)⁺ W + λ n` with
/// `λ = maxᵢ (τ_min − τ_p,i)/n_i`, feasible iff `λ ≤ minᵢ (τ_max − τ_p,i)/n_i`. The torques are
/// those that make the model's drums deliver `τ` while accelerating at `Ẍ_cmd`:
/// `u = r τ − (I_m (J Ẍ_cmd + J̇Ẋ) + D̂ J Ẋ)/r − Ĉ s(J Ẋ / r)`, with `Ĉ s` the model's smoothed
/// Coulomb friction at the drums' speeds.
///
/// Saturation when infeasible: positivity wins. λ keeps the slackest cable at `τ_min`, then any
/// cable above `τ_max` is clipped to it. Outside the wrench-closure workspace (no positive `n`),
/// the minimum-norm tensions are clipped to `[τ_min, τ_max]`.
///
/// `j` and `jdx` are the controller's `J` and `J̇Ẋ` at the measured state (exact kinematics, or
/// the constant ones of the paper plant).
pub fn distribute(
    model: &RobotParams,
    j: &Jacobian,
    jdx: &Vec4,
    vel: &Vec3,
    acc_cmd: &Vec3,
) -> Distribution {
    distribute_with_floor(model, j, jdx, vel, acc_cmd, model.tau_min)
}

/// [`distribute`] with the floor `floor` (N) in place of the model's `τ_min`: a raised floor
/// adds pretension along the null space.
pub fn distribute_with_floor(
    model: &RobotParams,
    j: &Jacobian,
    jdx: &Vec4,
    vel: &Vec3,
    acc_cmd: &Vec3,
    floor: f64,
) -> Distribution {
    distribute_on_mass(model, model.mass, j, jdx, vel, acc_cmd, floor)
}

/// [`distribute_with_floor`] for a platform of mass `mass` (kg) instead of the model's.
pub fn distribute_on_mass(
    model: &RobotParams,
    mass: f64,
    j: &Jacobian,
    jdx: &Vec4,
    vel: &Vec3,
    acc_cmd: &Vec3,
    floor: f64,
) -> Distribution {
    let wrench = Vec3::new(
        mass * acc_cmd.x,
        mass * acc_cmd.y + mass * model.g(),
        model.inertia * acc_cmd.z,
    );
    // (Jᵀ)⁺ = J (JᵀJ)⁻¹; JᵀJ is invertible wherever the cables span the plane's wrenches.
    let tau_p = -(j * solve_normal(j, &wrench));
    let (lo, hi) = (floor, model.tau_max);
    let (tension, feasible) = match positive_null_direction(j) {
        Some(n) => {
            let lambda_lo = (0..4)
                .map(|i| (lo - tau_p[i]) / n[i])
                .fold(f64::MIN, f64::max);
            let tau = tau_p + n * lambda_lo;
            // λ ≤ minᵢ (τ_max − τ_p,i)/n_i, with every n_i > 0, is τ ≤ τ_max.
            if tau.iter().all(|&t| t <= hi) {
                (tau, true)
            } else {
                (tau.map(|t| t.min(hi)), false)
            }
        }
        None => (tau_p.map(|t| t.clamp(lo, hi)), false),
    };
    let r = model.drum_radius;
    let cable_rate = j * vel;
    let drum = (j * acc_cmd + jdx) * model.motor_inertia + cable_rate * model.viscous_friction;
    let coulomb = cable_rate.map(|rate| model.coulomb_torque(rate / r));
    Distribution {
        u: tension * r - drum / r - coulomb,
        tension,
        feasible,
    }
}

/// `(JᵀJ)⁻¹ w` by the adjugate of the symmetric `JᵀJ`; zero where `JᵀJ` is singular.
#[inline]
fn solve_normal(j: &Jacobian, w: &Vec3) -> Vec3 {
    let col = |k: usize| j.column(k);
    let (c0, c1, c2) = (col(0), col(1), col(2));
    let (a, d, e) = (c0.dot(&c0), c0.dot(&c1), c0.dot(&c2));
    let (b, f, c) = (c1.dot(&c1), c1.dot(&c2), c2.dot(&c2));
    let m00 = b * c - f * f;
    let m01 = e * f - d * c;
    let m02 = d * f - b * e;
    let det = a * m00 + d * m01 + e * m02;
    if det == 0.0 {
        return Vec3::zeros();
    }
    let m11 = a * c - e * e;
    let m12 = d * e - a * f;
    let m22 = a * b - d * d;
    let inv_det = 1.0 / det;
    Vec3::new(
        (m00 * w.x + m01 * w.y + m02 * w.z) * inv_det,
        (m01 * w.x + m11 * w.y + m12 * w.z) * inv_det,
        (m02 * w.x + m12 * w.y + m22 * w.z) * inv_det,
    )
}
