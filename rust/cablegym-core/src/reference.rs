//! Reference trajectories: a step to any pose, the circle, and smooth interpolation of user
//! waypoints. Each gives the pose and its first two derivatives, which the controllers need.

use crate::error::{finite, positive, Error, Result};
use crate::{Vec2, Vec3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The reference at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RefSample {
    /// Desired pose `X_d`, m, m, rad.
    pub pose: Vec3,
    /// Desired velocity `Ẋ_d`.
    pub vel: Vec3,
    /// Desired acceleration `Ẍ_d`.
    pub acc: Vec3,
}

/// A circle in the plane at constant orientation:
/// `x = c_x + R cos(2πt/T + θ₀)`, `y = c_y + R sin(2πt/T + θ₀)`, `φ = φ_d`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Circle {
    /// Centre `(c_x, c_y)`, m. The seed's: the origin.
    pub centre: Vec2,
    /// Radius `R`, m. The seed's: 0.2.
    pub radius: f64,
    /// Period `T`, s. The seed's: 10.
    pub period: f64,
    /// Start phase `θ₀`, rad. The seed's: 0 (so the reference starts 0.2 m from home).
    pub phase: f64,
    /// Constant orientation `φ_d`, rad. The seed's: 0.
    pub phi: f64,
}

impl Circle {
    /// The seed's circle: radius 0.2 m about the origin, once in 10 s, φ = 0.
    pub fn seed() -> Self {
        Circle {
            centre: Vec2::zeros(),
            radius: 0.2,
            period: 10.0,
            phase: 0.0,
            phi: 0.0,
        }
    }

    /// Checks the fields; the error names the first invalid one.
    pub fn validate(&self) -> Result<()> {
        finite("centre", self.centre.x)?;
        finite("centre", self.centre.y)?;
        positive("radius", self.radius)?;
        positive("period", self.period)?;
        finite("phase", self.phase)?;
        finite("phi", self.phi)?;
        Ok(())
    }

    fn sample(&self, t: f64) -> RefSample {
        let w = 2.0 * PI / self.period;
        let (s, c) = (w * t + self.phase).sin_cos();
        let r = self.radius;
        RefSample {
            pose: Vec3::new(self.centre.x + r * c, self.centre.y + r * s, self.phi),
            vel: Vec3::new(-r * w * s, r * w * c, 0.0),
            acc: Vec3::new(-r * w * w * c, -r * w * w * s, 0.0),
        }
    }
}

/// Poses at given times joined by quintic Hermite segments, so that pose, velocity and
/// acceleration are continuous. The velocity at an interior waypoint is the slope between its
/// neighbours, the acceleration the divided second difference; both are zero at the first and last
/// waypoints. Before the first time the reference holds the first pose, after the last the last.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Waypoints {
    times: Vec<f64>,
    poses: Vec<Vec3>,
    vels: Vec<Vec3>,
    accs: Vec<Vec3>,
}

// Quintic Hermite basis for (p0, h·v0, h²·a0, h²·a1, h·v1, p1) as polynomial coefficients in s.
const BASIS: [[f64; 6]; 6] = [
    [1.0, 0.0, 0.0, -10.0, 15.0, -6.0],
    [0.0, 1.0, 0.0, -6.0, 8.0, -3.0],
    [0.0, 0.0, 0.5, -1.5, 1.5, -0.5],
    [0.0, 0.0, 0.0, 0.5, -1.0, 0.5],
    [0.0, 0.0, 0.0, -4.0, 7.0, -3.0],
    [0.0, 0.0, 0.0, 10.0, -15.0, 6.0],
];

/// Value, first and second derivative in s of the polynomial with coefficients `c`.
fn poly3(c: &[f64; 6], s: f64) -> (f64, f64, f64) {
    let mut v = 0.0;
    let mut d1 = 0.0;
    let mut d2 = 0.0;
    for k in (0..6).rev() {
        v = v * s + c[k];
        if k >= 1 {
            d1 = d1 * s + c[k] * k as f64;
        }
        if k >= 2 {
            d2 = d2 * s + c[k] * (k * (k - 1)) as f64;
        }
    }
    (v, d1, d2)
}

impl Waypoints {
    /// The waypoints as `(t, pose)`, in time order.
    pub fn points(&self) -> impl Iterator<Item = (f64, &Vec3)> {
        self.times.iter().copied().zip(self.poses.iter())
    }

    /// Waypoints at strictly increasing `times` (s) with `poses` (m, m, rad).
    pub fn new(times: Vec<f64>, poses: Vec<Vec3>) -> Result<Self> {
        if times.is_empty() || times.len() != poses.len() {
            return Err(Error::shape(
                "reference",
                format!("{} times and {} poses", times.len(), poses.len()),
                "at least one row [t, x, y, phi], as many times as poses",
            ));
        }
        for (i, (t, p)) in times.iter().zip(&poses).enumerate() {
            // Bounds far beyond any workspace keep the quintic segments' arithmetic finite.
            let in_range =
                t.abs() <= 1e6 && p.x.abs() <= 10.0 && p.y.abs() <= 10.0 && p.z.abs() <= 100.0;
            if !in_range {
                return Err(Error::invalid(
                    &format!("reference[{i}]"),
                    format!("[{t}, {}, {}, {}]", p.x, p.y, p.z),
                    "|t| <= 1e6 s, |x|, |y| <= 10 m, |phi| <= 100 rad",
                ));
            }
            if i > 0 && *t <= times[i - 1] {
                return Err(Error::invalid(
                    &format!("reference[{i}].t"),
                    t,
                    "times strictly increasing",
                ));
            }
        }
        let n = times.len();
        let mut vels = vec![Vec3::zeros(); n];
        let mut accs = vec![Vec3::zeros(); n];
        for i in 1..n.saturating_sub(1) {
            let (h0, h1) = (times[i] - times[i - 1], times[i + 1] - times[i]);
            let s0 = (poses[i] - poses[i - 1]) / h0;
            let s1 = (poses[i + 1] - poses[i]) / h1;
            vels[i] = (poses[i + 1] - poses[i - 1]) / (h0 + h1);
            accs[i] = (s1 - s0) * (2.0 / (h0 + h1));
        }
        Ok(Waypoints {
            times,
            poses,
            vels,
            accs,
        })
    }

    fn sample(&self, t: f64) -> RefSample {
        let n = self.times.len();
        if t <= self.times[0] {
            return RefSample {
                pose: self.poses[0],
                ..Default::default()
            };
        }
        if t >= self.times[n - 1] {
            return RefSample {
                pose: self.poses[n - 1],
                ..Default::default()
            };
        }
        let i = self.times.partition_point(|&ti| ti <= t) - 1;
        let h = self.times[i + 1] - self.times[i];
        let s = (t - self.times[i]) / h;
        let coeffs = [
            self.poses[i],
            self.vels[i] * h,
            self.accs[i] * (h * h),
            self.accs[i + 1] * (h * h),
            self.vels[i + 1] * h,
            self.poses[i + 1],
        ];
        let mut out = RefSample::default();
        for (basis, c) in BASIS.iter().zip(coeffs) {
            let (b, b1, b2) = poly3(basis, s);
            out.pose += c * b;
            out.vel += c * (b1 / h);
            out.acc += c * (b2 / (h * h));
        }
        out
    }
}

/// A sum of sinusoids per axis, `X_d(t) = c + Σ_k a_k sin(ω_k t + p_k)`: smooth, with exact
/// derivatives; the `"random"` training task draws one per episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sinusoids {
    /// Offset `c`, m, m, rad.
    pub offset: Vec3,
    /// Terms `(amplitude a, angular frequency ω rad/s, phase p rad)` for each axis.
    pub terms: [Vec<(f64, f64, f64)>; 3],
}

impl Sinusoids {
    fn sample(&self, t: f64) -> RefSample {
        let mut out = RefSample {
            pose: self.offset,
            ..Default::default()
        };
        for (axis, terms) in self.terms.iter().enumerate() {
            for &(a, w, p) in terms {
                let (s, c) = (w * t + p).sin_cos();
                out.pose[axis] += a * s;
                out.vel[axis] += a * w * c;
                out.acc[axis] -= a * w * w * s;
            }
        }
        out
    }
}

/// A reference trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Reference {
    /// Jump to a constant pose at t = 0 (zero desired velocity and acceleration).
    Step(Vec3),
    /// A circle at constant orientation.
    Circle(Circle),
    /// Smoothly interpolated waypoints.
    Waypoints(Waypoints),
    /// A sum of sinusoids.
    Sinusoids(Sinusoids),
}

impl Reference {
    /// The reference at time `t`, s.
    pub fn sample(&self, t: f64) -> RefSample {
        match self {
            Reference::Step(target) => RefSample {
                pose: *target,
                ..Default::default()
            },
            Reference::Circle(c) => c.sample(t),
            Reference::Waypoints(w) => w.sample(t),
            Reference::Sinusoids(s) => s.sample(t),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_derivatives(r: &Reference, t0: f64, t1: f64) {
        let h = 1e-5;
        let mut t = t0;
        while t < t1 {
            let (a, b, c) = (r.sample(t - h), r.sample(t), r.sample(t + h));
            let vel_fd = (c.pose - a.pose) / (2.0 * h);
            let acc_fd = (c.vel - a.vel) / (2.0 * h);
            assert!(
                (vel_fd - b.vel).norm() < 1e-6,
                "vel at {t}: {vel_fd} vs {}",
                b.vel
            );
            assert!(
                (acc_fd - b.acc).norm() < 1e-5,
                "acc at {t}: {acc_fd} vs {}",
                b.acc
            );
            t += 0.0371;
        }
    }

    #[test]
    fn circle_derivatives_match_finite_differences() {
        check_derivatives(&Reference::Circle(Circle::seed()), 0.0, 10.0);
    }

    #[test]
    fn waypoints_pass_through_points_and_are_smooth() {
        let times = vec![0.0, 1.0, 2.5, 3.0, 5.0];
        let poses = vec![
            Vec3::zeros(),
            Vec3::new(0.1, 0.05, 0.1),
            Vec3::new(-0.1, 0.1, 0.0),
            Vec3::new(-0.12, 0.0, -0.1),
            Vec3::new(0.0, 0.0, 0.0),
        ];
        let w = Reference::Waypoints(Waypoints::new(times.clone(), poses.clone()).unwrap());
        for (t, p) in times.iter().zip(&poses) {
            assert!((w.sample(*t).pose - p).norm() < 1e-12);
        }
        // Away from the knots, and across them: continuity means finite differences still agree.
        check_derivatives(&w, 0.01, 4.99);
        assert_eq!(w.sample(6.0).vel, Vec3::zeros());
    }

    #[test]
    fn sinusoid_derivatives_match_finite_differences() {
        let s = Sinusoids {
            offset: Vec3::new(0.01, -0.02, 0.0),
            terms: [
                vec![(0.1, 1.3, 0.2), (0.05, 2.1, 1.0)],
                vec![(0.08, 0.7, -0.4)],
                vec![(0.1, 1.9, 0.3)],
            ],
        };
        check_derivatives(&Reference::Sinusoids(s), 0.0, 10.0);
    }

    #[test]
    fn waypoints_reject_non_increasing_times() {
        let e = Waypoints::new(vec![0.0, 0.0], vec![Vec3::zeros(); 2]).unwrap_err();
        assert!(e.to_string().contains("reference[1].t"), "{e}");
    }
}
