//! Exact planar kinematics of the four cables (MODEL.md §4).

use crate::params::RobotParams;
use crate::{Jacobian, Vec2, Vec3, Vec4};

/// One cable's geometry at one pose: the only place the kinematics formulas live.
#[derive(Debug, Clone, Copy)]
pub struct Cable {
    /// Length `L_i = |A_i − p − R B_i|`, m.
    pub length: f64,
    /// Unit vector `û_i` from the platform point towards the anchor.
    pub unit: Vec2,
    /// The attachment point rotated into the world frame, `R(φ) B_i`, m.
    pub rotated_attachment: Vec2,
    /// The Jacobian row `−[û_iᵀ, (R B_i) × û_i]`.
    pub row: Vec3,
}

impl Cable {
    /// Cable `i` of `params` with the platform at `(x, y)` and `(sin φ, cos φ) = (s, c)`.
    #[inline]
    pub fn at(params: &RobotParams, i: usize, x: f64, y: f64, s: f64, c: f64) -> Self {
        let b = params.attachments[i];
        let rb = Vec2::new(c * b.x - s * b.y, s * b.x + c * b.y);
        let d = params.anchors[i] - Vec2::new(x, y) - rb;
        let length = d.norm();
        let unit = d * (1.0 / length);
        let row = Vec3::new(-unit.x, -unit.y, -(rb.x * unit.y - rb.y * unit.x));
        Cable {
            length,
            unit,
            rotated_attachment: rb,
            row,
        }
    }

    /// This cable's entry of `J̇(X, Ẋ) Ẋ`, m/s²:
    /// `(|ḋ_i|² − L̇_i²)/L_i + φ̇² û_i·(R B_i)` with `ḋ_i = −(ṗ + φ̇ E R B_i)`.
    #[inline]
    pub fn jdot_xdot(&self, vel: &Vec3) -> f64 {
        let rb = self.rotated_attachment;
        let w = vel.z;
        let ldot = self.row.dot(vel);
        let ddot = -(Vec2::new(vel.x, vel.y) + w * Vec2::new(-rb.y, rb.x));
        (ddot.norm_squared() - ldot * ldot) / self.length + w * w * self.unit.dot(&rb)
    }
}

/// The geometry of all four cables at one pose.
#[derive(Debug, Clone, Copy)]
pub struct Kinematics {
    /// The cables.
    pub cables: [Cable; 4],
    /// Cable lengths, m.
    pub lengths: Vec4,
    /// The Jacobian `J` with `L̇ = J Ẋ`.
    pub jacobian: Jacobian,
}

impl Kinematics {
    /// The cable geometry of `params` at `pose = [x, y, φ]`.
    pub fn at(params: &RobotParams, pose: &Vec3) -> Self {
        let (s, c) = pose.z.sin_cos();
        let cables = [0, 1, 2, 3].map(|i| Cable::at(params, i, pose.x, pose.y, s, c));
        let lengths = Vec4::from_fn(|i, _| cables[i].length);
        let jacobian = Jacobian::from_fn(|i, k| cables[i].row[k]);
        Kinematics {
            cables,
            lengths,
            jacobian,
        }
    }

    /// The velocity product `J̇(X, Ẋ) Ẋ`, m/s², for platform velocity `vel`.
    pub fn jdot_xdot(&self, vel: &Vec3) -> Vec4 {
        Vec4::from_fn(|i, _| self.cables[i].jdot_xdot(vel))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn home_jacobian_matches_seed_eq3_with_row4_corrected() {
        // Seed eq. (3), ×143.4, with row 4's third entry +1736 (MODEL.md §6.1).
        let seed = [
            [89.5, -112.0, 1736.0],
            [-89.5, -112.0, -1736.0],
            [89.5, 112.0, -1736.0],
            [-89.5, 112.0, 1736.0],
        ];
        let k = Kinematics::at(&RobotParams::default(), &Vec3::zeros());
        for (i, row) in seed.iter().enumerate() {
            for (j, want) in row.iter().enumerate() {
                // The φ column of eq. (3) is in cm (moment arm 12.11 cm); ours is in m.
                let scale = if j == 2 { 143.4 * 100.0 } else { 143.4 };
                let got = k.jacobian[(i, j)] * scale;
                // Half a unit of the last printed digit: ±0.05 for 89.5, ±0.5 for 112 and 1736.
                let tol = if j == 0 { 0.05 } else { 0.5 };
                assert!(
                    (got - want).abs() <= tol,
                    "J[{i}][{j}] = {got}, seed {want}"
                );
            }
            assert!((k.lengths[i] - 1.434).abs() < 5e-4);
        }
    }
}
