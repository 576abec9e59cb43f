//! The numbers the rigid plant computes with: one robot's (`f64`) or four robots' side by side
//! (one robot per lane), so that the plant's formulas exist once and a batch can integrate four
//! robots with each instruction. [`F64x4`] is the portable four-lane type; on x86 CPUs with AVX2
//! the plant uses a register type of its own instead (`plant::avx`).
//!
//! Every lane operation is the IEEE operation `f64` does (Rust never contracts `a * b + c` into a
//! fused multiply–add), so a robot's numbers are bit-identical whichever way it is stepped.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// A number of one robot or a pack of several robots' numbers, one per lane.
pub trait Lane:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// How many robots one value holds.
    const LANES: usize;

    /// `v` in every lane.
    fn splat(v: f64) -> Self;

    /// Lane `k`'s value.
    fn lane(self, k: usize) -> f64;

    /// Replaces lane `k`'s value.
    fn set_lane(&mut self, k: usize, v: f64);

    /// The square root of each lane.
    fn sqrt(self) -> Self;

    /// The magnitude of each lane.
    fn abs(self) -> Self;

    /// Whether every lane is below `bound` (false where a lane is NaN).
    fn all_below(self, bound: f64) -> bool;

    /// `(sin, cos)` of each lane.
    fn sin_cos(self) -> (Self, Self);
}

impl Lane for f64 {
    const LANES: usize = 1;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }

    #[inline(always)]
    fn lane(self, _: usize) -> f64 {
        self
    }

    #[inline(always)]
    fn set_lane(&mut self, _: usize, v: f64) {
        *self = v;
    }

    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }

    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }

    #[inline(always)]
    fn all_below(self, bound: f64) -> bool {
        self < bound
    }

    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
}

/// Four robots' values of one quantity, one per lane: elementwise arithmetic on `[f64; 4]`,
/// which LLVM vectorises (in part) for whatever the target offers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct F64x4(pub [f64; 4]);

macro_rules! elementwise {
    ($trait:ident, $method:ident, $op:tt) => {
        impl $trait for F64x4 {
            type Output = F64x4;

            #[inline(always)]
            fn $method(self, rhs: F64x4) -> F64x4 {
                let (a, b) = (self.0, rhs.0);
                F64x4([a[0] $op b[0], a[1] $op b[1], a[2] $op b[2], a[3] $op b[3]])
            }
        }
    };
}

elementwise!(Add, add, +);
elementwise!(Sub, sub, -);
elementwise!(Mul, mul, *);
elementwise!(Div, div, /);

impl Neg for F64x4 {
    type Output = F64x4;

    #[inline(always)]
    fn neg(self) -> F64x4 {
        let a = self.0;
        F64x4([-a[0], -a[1], -a[2], -a[3]])
    }
}

impl Lane for F64x4 {
    const LANES: usize = 4;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        F64x4([v; 4])
    }

    #[inline(always)]
    fn lane(self, k: usize) -> f64 {
        self.0[k]
    }

    #[inline(always)]
    fn set_lane(&mut self, k: usize, v: f64) {
        self.0[k] = v;
    }

    #[inline(always)]
    fn sqrt(self) -> Self {
        let a = self.0;
        F64x4([a[0].sqrt(), a[1].sqrt(), a[2].sqrt(), a[3].sqrt()])
    }

    #[inline(always)]
    fn abs(self) -> Self {
        let a = self.0;
        F64x4([a[0].abs(), a[1].abs(), a[2].abs(), a[3].abs()])
    }

    #[inline(always)]
    fn all_below(self, bound: f64) -> bool {
        // `&`, not `&&`: four comparisons and no branch.
        let a = self.0;
        (a[0] < bound) & (a[1] < bound) & (a[2] < bound) & (a[3] < bound)
    }

    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        let mut s = self;
        let mut c = self;
        for k in 0..4 {
            (s.0[k], c.0[k]) = self.0[k].sin_cos();
        }
        (s, c)
    }
}

/// A lane type of four robots, which packs and unpacks their values.
pub(crate) trait Pack: Lane {
    /// The four robots' values.
    fn from_array(a: [f64; 4]) -> Self;

    /// The four lanes' values.
    fn to_array(self) -> [f64; 4];
}

impl Pack for F64x4 {
    #[inline(always)]
    fn from_array(a: [f64; 4]) -> Self {
        F64x4(a)
    }

    #[inline(always)]
    fn to_array(self) -> [f64; 4] {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_compute_what_f64_computes() {
        let a = F64x4([1.5, -2.0, 0.1, 7.0]);
        let b = F64x4([0.3, 4.0, -0.7, 1e-300]);
        let sum = a * b + a / b - (-a).abs().sqrt();
        for k in 0..4 {
            let (x, y) = (a.0[k], b.0[k]);
            let want = x * y + x / y - (-x).abs().sqrt();
            assert_eq!(sum.lane(k).to_bits(), want.to_bits(), "lane {k}");
        }
        assert!(!F64x4([0.0, f64::NAN, 0.0, 0.0]).all_below(1.0));
        assert!(F64x4::splat(0.5).all_below(1.0));
    }
}
