//! [`Avx4`]: four robots' values in one AVX register, the lane type of the plant's AVX2 kernel.
//!
//! LLVM's vectorisation of [`F64x4`](crate::lanes::F64x4)'s `[f64; 4]` arithmetic is heuristic:
//! on the inlined RK4 step it reorders and scalarises parts, which costs shuffles. Register-typed
//! intrinsics leave it no choice. Each is the IEEE operation that `f64` does, so results stay
//! bit-identical to the scalar path.
//!
//! Soundness: the intrinsics need AVX. This module is private to `plant`, whose only uses of
//! [`Avx4`] are inside `lanes_avx2` and `geometry_avx2`, which run only after AVX2 was detected;
//! so an `Avx4` value (and each operation on one) exists only on a CPU with AVX.

#[cfg(target_arch = "x86")]
use std::arch::x86::*;
#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

use crate::lanes::{Lane, Pack};
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Four robots' values of one quantity in an AVX register, one per lane.
#[derive(Clone, Copy)]
pub(super) struct Avx4(__m256d);

macro_rules! intrinsic {
    ($trait:ident, $method:ident, $intrinsic:ident) => {
        impl $trait for Avx4 {
            type Output = Avx4;

            #[inline(always)]
            fn $method(self, rhs: Avx4) -> Avx4 {
                // SAFETY: an `Avx4` exists only on a CPU with AVX (see the module's comment).
                Avx4(unsafe { $intrinsic(self.0, rhs.0) })
            }
        }
    };
}

intrinsic!(Add, add, _mm256_add_pd);
intrinsic!(Sub, sub, _mm256_sub_pd);
intrinsic!(Mul, mul, _mm256_mul_pd);
intrinsic!(Div, div, _mm256_div_pd);

impl Neg for Avx4 {
    type Output = Avx4;

    /// Flips the sign bits, as `f64`'s negation does (NaN included).
    #[inline(always)]
    fn neg(self) -> Avx4 {
        // SAFETY: as for the arithmetic above.
        Avx4(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
    }
}

impl Lane for Avx4 {
    const LANES: usize = 4;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        // SAFETY: as for the arithmetic above.
        Avx4(unsafe { _mm256_set1_pd(v) })
    }

    #[inline(always)]
    fn lane(self, k: usize) -> f64 {
        self.to_array()[k]
    }

    #[inline(always)]
    fn set_lane(&mut self, k: usize, v: f64) {
        let mut a = self.to_array();
        a[k] = v;
        *self = Avx4::from_array(a);
    }

    #[inline(always)]
    fn sqrt(self) -> Self {
        // SAFETY: as for the arithmetic above.
        Avx4(unsafe { _mm256_sqrt_pd(self.0) })
    }

    #[inline(always)]
    fn abs(self) -> Self {
        // SAFETY: as for the arithmetic above.
        Avx4(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
    }

    #[inline(always)]
    fn all_below(self, bound: f64) -> bool {
        // Ordered and quiet, as `<` is: false where a lane is NaN.
        // SAFETY: as for the arithmetic above.
        unsafe {
            let below = _mm256_cmp_pd::<_CMP_LT_OQ>(self.0, _mm256_set1_pd(bound));
            _mm256_movemask_pd(below) == 0b1111
        }
    }

    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        let a = self.to_array();
        let [(s0, c0), (s1, c1), (s2, c2), (s3, c3)] = [
            a[0].sin_cos(),
            a[1].sin_cos(),
            a[2].sin_cos(),
            a[3].sin_cos(),
        ];
        (
            Avx4::from_array([s0, s1, s2, s3]),
            Avx4::from_array([c0, c1, c2, c3]),
        )
    }
}

impl Pack for Avx4 {
    #[inline(always)]
    fn from_array(a: [f64; 4]) -> Self {
        // SAFETY: as for the arithmetic above; `a` is four readable f64.
        Avx4(unsafe { _mm256_loadu_pd(a.as_ptr()) })
    }

    #[inline(always)]
    fn to_array(self) -> [f64; 4] {
        let mut a = [0.0; 4];
        // SAFETY: as for the arithmetic above; `a` has room for four f64.
        unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) };
        a
    }
}
