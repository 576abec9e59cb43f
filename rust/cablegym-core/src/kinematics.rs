//! Exact planar kinematics of the four cables (MODEL.md §4).

use crate::lanes::Lane;
use crate::params::RobotParams;
use crate::{Jacobian, Vec2, Vec3, Vec4};

/// One cable's geometry at one pose.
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
    pub fn at(params: &RobotParams, i: usize, x: f64, y: f64, s: f64, c: f64) -> Self {
        Cables::at(params, x, y, s, c).cable(i)
    }

    /// This cable's entry of `J̇(X, Ẋ) Ẋ`, m/s² (see [`Cables::jdot_xdot`]).
    pub fn jdot_xdot(&self, vel: &Vec3) -> f64 {
        jdot_xdot(
            self.length,
            self.unit.x,
            self.unit.y,
            self.rotated_attachment.x,
            self.rotated_attachment.y,
            &[vel.x, vel.y, vel.z],
        )
    }
}

/// The anchors `A_i` and attachments `B_i` of one robot (or, with [`F64x4`](crate::lanes::F64x4),
/// of four robots), one array per coordinate.
#[derive(Debug, Clone, Copy)]
pub struct Points<T = f64> {
    /// x coordinates of the anchors, m.
    pub anchor_x: [T; 4],
    /// y coordinates of the anchors, m.
    pub anchor_y: [T; 4],
    /// x coordinates of the attachments in the platform frame, m.
    pub attachment_x: [T; 4],
    /// y coordinates of the attachments, m.
    pub attachment_y: [T; 4],
}

impl Points {
    /// The points of `params`.
    #[inline]
    pub fn of(params: &RobotParams) -> Self {
        let (a, b) = (&params.anchors, &params.attachments);
        Points {
            anchor_x: [a[0].x, a[1].x, a[2].x, a[3].x],
            anchor_y: [a[0].y, a[1].y, a[2].y, a[3].y],
            attachment_x: [b[0].x, b[1].x, b[2].x, b[3].x],
            attachment_y: [b[0].y, b[1].y, b[2].y, b[3].y],
        }
    }
}

/// The geometry of all four cables at one pose, one array per quantity (index i is cable i): the
/// layout in which the per-cable arithmetic vectorizes across cables, or with `T` =
/// [`F64x4`](crate::lanes::F64x4) across four robots. The kinematics formulas live here;
/// [`Cable`] and [`Kinematics`] are views of it.
#[derive(Debug, Clone, Copy)]
pub struct Cables<T = f64> {
    /// Lengths `L_i`, m.
    pub length: [T; 4],
    /// x components of the unit vectors `û_i` towards the anchors.
    pub unit_x: [T; 4],
    /// y components of `û_i`.
    pub unit_y: [T; 4],
    /// x components of the rotated attachments `R(φ) B_i`, m.
    pub rb_x: [T; 4],
    /// y components of `R(φ) B_i`, m.
    pub rb_y: [T; 4],
}

impl Cables {
    /// The cables of `params` with the platform at `(x, y)` and `(sin φ, cos φ) = (s, c)`.
    #[inline]
    pub fn at(params: &RobotParams, x: f64, y: f64, s: f64, c: f64) -> Self {
        Cables::between(&Points::of(params), x, y, s, c)
    }

    /// Cable `i` on its own.
    pub fn cable(&self, i: usize) -> Cable {
        self.view(i, &self.jacobian_columns())
    }

    fn view(&self, i: usize, j: &[[f64; 4]; 3]) -> Cable {
        Cable {
            length: self.length[i],
            unit: Vec2::new(self.unit_x[i], self.unit_y[i]),
            rotated_attachment: Vec2::new(self.rb_x[i], self.rb_y[i]),
            row: Vec3::new(j[0][i], j[1][i], j[2][i]),
        }
    }
}

impl<T: Lane> Cables<T> {
    /// The cables between `points` with the platform at `(x, y)` and `(sin φ, cos φ) = (s, c)`.
    #[inline(always)]
    pub fn between(points: &Points<T>, x: T, y: T, s: T, c: T) -> Self {
        let zero = T::splat(0.0);
        let mut k = Cables {
            length: [zero; 4],
            unit_x: [zero; 4],
            unit_y: [zero; 4],
            rb_x: [zero; 4],
            rb_y: [zero; 4],
        };
        // A loop, not closures: a closure is compiled without the caller's target features.
        for i in 0..4 {
            let (bx, by) = (points.attachment_x[i], points.attachment_y[i]);
            let (rbx, rby) = (c * bx - s * by, s * bx + c * by);
            let (dx, dy) = (points.anchor_x[i] - x - rbx, points.anchor_y[i] - y - rby);
            let length = (dx * dx + dy * dy).sqrt();
            let inv = T::splat(1.0) / length;
            k.length[i] = length;
            k.unit_x[i] = dx * inv;
            k.unit_y[i] = dy * inv;
            k.rb_x[i] = rbx;
            k.rb_y[i] = rby;
        }
        k
    }

    /// The Jacobian `J` (`L̇ = J Ẋ`) by columns: row i is `−[û_iᵀ, (R B_i) × û_i]`.
    #[inline(always)]
    pub fn jacobian_columns(&self) -> [[T; 4]; 3] {
        let (ux, uy) = (&self.unit_x, &self.unit_y);
        let mut arm = [T::splat(0.0); 4];
        for (i, a) in arm.iter_mut().enumerate() {
            *a = -(self.rb_x[i] * uy[i] - self.rb_y[i] * ux[i]);
        }
        // Written out: `array::map` is not inlined on this hot path.
        [
            [-ux[0], -ux[1], -ux[2], -ux[3]],
            [-uy[0], -uy[1], -uy[2], -uy[3]],
            arm,
        ]
    }

    /// The velocity product `J̇(X, Ẋ) Ẋ`, m/s², for `vel = [ẋ, ẏ, φ̇]`:
    /// `(|ḋ_i|² − L̇_i²)/L_i + φ̇² û_i·(R B_i)` with `ḋ_i = −(ṗ + φ̇ E R B_i)`.
    #[inline(always)]
    pub fn jdot_xdot(&self, vel: &[T; 3]) -> [T; 4] {
        let mut out = [T::splat(0.0); 4];
        for (i, o) in out.iter_mut().enumerate() {
            *o = jdot_xdot(
                self.length[i],
                self.unit_x[i],
                self.unit_y[i],
                self.rb_x[i],
                self.rb_y[i],
                vel,
            );
        }
        out
    }
}

/// One cable's `J̇Ẋ` entry (see [`Cables::jdot_xdot`]). `L̇_i = û_i·ḋ_i`, so
/// `|ḋ_i|² − L̇_i² = (û_i × ḋ_i)²`: the cross product is cheaper and has no cancellation when the
/// cable moves mostly along itself.
#[inline(always)]
fn jdot_xdot<T: Lane>(length: T, ux: T, uy: T, rbx: T, rby: T, vel: &[T; 3]) -> T {
    let [vx, vy, w] = *vel;
    let (ddx, ddy) = (w * rby - vx, -(vy + w * rbx));
    let cross = ux * ddy - uy * ddx;
    cross * cross / length + w * w * (ux * rbx + uy * rby)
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
        let set = Cables::at(params, pose.x, pose.y, s, c);
        let j = set.jacobian_columns();
        let cables = [
            set.view(0, &j),
            set.view(1, &j),
            set.view(2, &j),
            set.view(3, &j),
        ];
        let lengths = Vec4::from(set.length);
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
