//! Exact planar kinematics of the four cables (MODEL.md §4).

use crate::params::RobotParams;
use crate::{Jacobian, Vec2, Vec3, Vec4};

/// The cable geometry at one pose.
#[derive(Debug, Clone, Copy)]
pub struct Kinematics {
    /// Cable lengths `L_i = |A_i − p − R B_i|`, m.
    pub lengths: Vec4,
    /// Unit vectors `û_i` from the platform point towards the anchor.
    pub unit: [Vec2; 4],
    /// Attachment points rotated into the world frame, `R(φ) B_i`, m.
    pub rotated_attachments: [Vec2; 4],
    /// The Jacobian `J` with `L̇ = J Ẋ`: row i is `−[û_iᵀ, (R B_i) × û_i]`.
    pub jacobian: Jacobian,
}

fn cross(a: &Vec2, b: &Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

impl Kinematics {
    /// The cable geometry of `params` at `pose = [x, y, φ]`.
    pub fn at(params: &RobotParams, pose: &Vec3) -> Self {
        let (s, c) = pose.z.sin_cos();
        let p = Vec2::new(pose.x, pose.y);
        let mut lengths = Vec4::zeros();
        let mut unit = [Vec2::zeros(); 4];
        let mut rotated = [Vec2::zeros(); 4];
        let mut jacobian = Jacobian::zeros();
        for i in 0..4 {
            let b = params.attachments[i];
            let rb = Vec2::new(c * b.x - s * b.y, s * b.x + c * b.y);
            let d = params.anchors[i] - p - rb;
            let l = d.norm();
            let u = d / l;
            lengths[i] = l;
            unit[i] = u;
            rotated[i] = rb;
            jacobian[(i, 0)] = -u.x;
            jacobian[(i, 1)] = -u.y;
            jacobian[(i, 2)] = -cross(&rb, &u);
        }
        Kinematics {
            lengths,
            unit,
            rotated_attachments: rotated,
            jacobian,
        }
    }

    /// The velocity product `J̇(X, Ẋ) Ẋ`, m/s², for platform velocity `vel`:
    /// `(|ḋ_i|² − L̇_i²)/L_i + φ̇² û_i·(R B_i)` with `ḋ_i = −(ṗ + φ̇ E R B_i)`.
    pub fn jdot_xdot(&self, vel: &Vec3) -> Vec4 {
        let pdot = Vec2::new(vel.x, vel.y);
        let w = vel.z;
        let ldot = self.jacobian * vel;
        Vec4::from_fn(|i, _| {
            let rb = self.rotated_attachments[i];
            let ddot = -(pdot + w * Vec2::new(-rb.y, rb.x));
            (ddot.norm_squared() - ldot[i] * ldot[i]) / self.lengths[i]
                + w * w * self.unit[i].dot(&rb)
        })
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
                // Printed to the unit for 89.5/112 (±0.05) and to ±0.5 for 1736.
                let tol = if j == 2 { 0.5 } else { 0.05 };
                assert!(
                    (got - want).abs() <= tol,
                    "J[{i}][{j}] = {got}, seed {want}"
                );
            }
            assert!((k.lengths[i] - 1.434).abs() < 5e-4);
        }
    }
}
