//! Several twins' values of one scalar, stepped together in SIMD lanes.
//!
//! The plant's pass is written over a generic scalar ([`crate::real::Real`]).
//! Over [`Lanes<W>`] it computes `W` twins of one model at once: every
//! arithmetic operation is one packed instruction for all lanes, and every
//! function (`sin`, `sqrt`, …) is the `f64` one lane by lane, so lane `k`
//! holds exactly the bits the `f64` pass gives at twin `k`'s state (tested
//! in `plant.rs`). Four lanes of the 3-D boom's `q̈` take about half the
//! time of four `f64` passes (`cargo bench -p cranetwin-dynamics --bench
//! lanes`, BENCHMARKS.md).
//!
//! The type keeps the natural alignment of `[f64; W]` on purpose: declared
//! `#[repr(align(32))]` (one aligned AVX load a vector), the same pass was
//! no faster than four `f64` passes, its lanes spilled to the stack.
//!
//! `num_dual::DualNum` asks for one real part and total comparisons; here
//! both see lane 0 only. The plant never branches through them: it asks
//! [`Real`], which answers lane by lane.

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;
use std::fmt;
use std::iter::{Product, Sum};
use std::ops::{
    Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Rem, RemAssign, Sub, SubAssign,
};

use nalgebra::SVector;
use num_dual::{DualNum, DualStruct, Mappable};
use num_traits::{FromPrimitive, Inv, Num, One, Signed, Zero};

use crate::real::Real;

/// `W` twins' values of one scalar. Arithmetic is one vector instruction
/// where the build has one of that width (AVX for 4 lanes, SSE2 for 2),
/// the `f64` operation lane by lane otherwise; functions are the `f64`
/// ones lane by lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lanes<const W: usize>(pub [f64; W]);

impl<const W: usize> Lanes<W> {
    #[inline(always)]
    pub fn splat(x: f64) -> Self {
        Lanes([x; W])
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Lanes(self.0.map(f))
    }
    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let mut r = self.0;
        for (a, b) in r.iter_mut().zip(o.0) {
            *a = f(*a, b);
        }
        Lanes(r)
    }
}

/// `W` twins' vectors as one vector over lanes: lane `k` of entry `i` is
/// `per_lane[k][i]`.
pub fn gather<const N: usize, const W: usize>(
    per_lane: [&SVector<f64, N>; W],
) -> SVector<Lanes<W>, N> {
    SVector::from_fn(|i, _| Lanes(std::array::from_fn(|k| per_lane[k][i])))
}

/// Lane `k` of a vector over lanes: twin `k`'s vector.
pub fn lane<const N: usize, const W: usize>(v: &SVector<Lanes<W>, N>, k: usize) -> SVector<f64, N> {
    v.map(|x| x.0[k])
}

/// `$a $op $b` lane by lane: one packed instruction for 4 lanes on AVX
/// and for 2 lanes on x86-64 (SSE2), the `f64` operation per lane
/// otherwise. The same IEEE operation either way, so the same bits.
macro_rules! packed {
    ($a:expr, $b:expr, $op:tt, $p4:ident, $p2:ident) => {{
        let (a, b): (&[f64; W], &[f64; W]) = (&$a.0, &$b.0);
        let mut r = [0.0; W];
        #[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
        if W == 4 {
            // SAFETY: AVX is enabled for this build (the cfg above); the
            // unaligned loads and the store touch exactly the 4 f64s of
            // arrays of length W = 4.
            unsafe {
                let v = $p4(_mm256_loadu_pd(a.as_ptr()), _mm256_loadu_pd(b.as_ptr()));
                _mm256_storeu_pd(r.as_mut_ptr(), v);
            }
            return Lanes(r);
        }
        #[cfg(target_arch = "x86_64")]
        if W == 2 {
            // SAFETY: SSE2 is part of x86-64; the loads and the store
            // touch exactly the 2 f64s of arrays of length W = 2.
            unsafe {
                let v = $p2(_mm_loadu_pd(a.as_ptr()), _mm_loadu_pd(b.as_ptr()));
                _mm_storeu_pd(r.as_mut_ptr(), v);
            }
            return Lanes(r);
        }
        for i in 0..W {
            r[i] = a[i] $op b[i];
        }
        Lanes(r)
    }};
}

macro_rules! arithmetic {
    ($tr:ident, $m:ident, $atr:ident, $am:ident, $op:tt, $p4:ident, $p2:ident) => {
        impl<const W: usize> $tr for Lanes<W> {
            type Output = Self;
            #[inline(always)]
            fn $m(self, o: Self) -> Self {
                packed!(self, o, $op, $p4, $p2)
            }
        }
        impl<'a, const W: usize> $tr<&'a Lanes<W>> for Lanes<W> {
            type Output = Self;
            #[inline(always)]
            fn $m(self, o: &'a Self) -> Self {
                packed!(self, o, $op, $p4, $p2)
            }
        }
        impl<const W: usize> $tr<f64> for Lanes<W> {
            type Output = Self;
            #[inline(always)]
            fn $m(self, o: f64) -> Self {
                let o = Lanes::<W>::splat(o);
                packed!(self, o, $op, $p4, $p2)
            }
        }
        impl<const W: usize> $atr for Lanes<W> {
            #[inline(always)]
            fn $am(&mut self, o: Self) {
                *self = $tr::$m(*self, o);
            }
        }
        impl<const W: usize> $atr<f64> for Lanes<W> {
            #[inline(always)]
            fn $am(&mut self, o: f64) {
                *self = $tr::$m(*self, o);
            }
        }
    };
}
arithmetic!(Add, add, AddAssign, add_assign, +, _mm256_add_pd, _mm_add_pd);
arithmetic!(Sub, sub, SubAssign, sub_assign, -, _mm256_sub_pd, _mm_sub_pd);
arithmetic!(Mul, mul, MulAssign, mul_assign, *, _mm256_mul_pd, _mm_mul_pd);
arithmetic!(Div, div, DivAssign, div_assign, /, _mm256_div_pd, _mm_div_pd);

impl<const W: usize> Rem for Lanes<W> {
    type Output = Self;
    fn rem(self, o: Self) -> Self {
        self.zip(o, |a, b| a % b)
    }
}
impl<'a, const W: usize> Rem<&'a Lanes<W>> for Lanes<W> {
    type Output = Self;
    fn rem(self, o: &'a Self) -> Self {
        self.zip(*o, |a, b| a % b)
    }
}
impl<const W: usize> Rem<f64> for Lanes<W> {
    type Output = Self;
    fn rem(self, o: f64) -> Self {
        self.map(|a| a % o)
    }
}
impl<const W: usize> RemAssign for Lanes<W> {
    fn rem_assign(&mut self, o: Self) {
        *self = *self % o;
    }
}
impl<const W: usize> RemAssign<f64> for Lanes<W> {
    fn rem_assign(&mut self, o: f64) {
        *self = *self % o;
    }
}
impl<const W: usize> Neg for Lanes<W> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|a| -a)
    }
}
impl<const W: usize> Zero for Lanes<W> {
    fn zero() -> Self {
        Self::splat(0.0)
    }
    fn is_zero(&self) -> bool {
        self.0.iter().all(|x| *x == 0.0)
    }
}
impl<const W: usize> One for Lanes<W> {
    fn one() -> Self {
        Self::splat(1.0)
    }
}
impl<const W: usize> Num for Lanes<W> {
    type FromStrRadixErr = <f64 as Num>::FromStrRadixErr;
    fn from_str_radix(s: &str, radix: u32) -> Result<Self, Self::FromStrRadixErr> {
        f64::from_str_radix(s, radix).map(Self::splat)
    }
}
impl<const W: usize> Signed for Lanes<W> {
    fn abs(&self) -> Self {
        self.map(f64::abs)
    }
    fn abs_sub(&self, o: &Self) -> Self {
        self.zip(*o, |a, b| (a - b).max(0.0))
    }
    fn signum(&self) -> Self {
        self.map(f64::signum)
    }
    fn is_positive(&self) -> bool {
        self.0[0] > 0.0
    }
    fn is_negative(&self) -> bool {
        self.0[0] < 0.0
    }
}
impl<const W: usize> Inv for Lanes<W> {
    type Output = Self;
    fn inv(self) -> Self {
        self.map(f64::recip)
    }
}
impl<const W: usize> Sum for Lanes<W> {
    fn sum<I: Iterator<Item = Self>>(it: I) -> Self {
        it.fold(Self::zero(), |a, b| a + b)
    }
}
impl<'a, const W: usize> Sum<&'a Lanes<W>> for Lanes<W> {
    fn sum<I: Iterator<Item = &'a Self>>(it: I) -> Self {
        it.fold(Self::zero(), |a, b| a + *b)
    }
}
impl<const W: usize> Product for Lanes<W> {
    fn product<I: Iterator<Item = Self>>(it: I) -> Self {
        it.fold(Self::one(), |a, b| a * b)
    }
}
impl<const W: usize> FromPrimitive for Lanes<W> {
    fn from_i64(n: i64) -> Option<Self> {
        Some(Self::splat(n as f64))
    }
    fn from_u64(n: u64) -> Option<Self> {
        Some(Self::splat(n as f64))
    }
    fn from_f64(n: f64) -> Option<Self> {
        Some(Self::splat(n))
    }
}
impl<const W: usize> From<f64> for Lanes<W> {
    fn from(x: f64) -> Self {
        Self::splat(x)
    }
}
/// Lane 0 stands for the real part: num-dual asks for one (the module doc
/// says why the plant does not read it).
impl<const W: usize> DualStruct<Lanes<W>, f64> for Lanes<W> {
    type Real = f64;
    type Inner = Lanes<W>;
    fn re(&self) -> f64 {
        self.0[0]
    }
    fn from_inner(inner: &Self) -> Self {
        *inner
    }
}
impl<const W: usize> Mappable<Lanes<W>> for Lanes<W> {
    type Output<O> = O;
    fn map_dual<M: Fn(Lanes<W>) -> O, O>(self, f: M) -> O {
        f(self)
    }
}
impl<const W: usize> fmt::Display for Lanes<W> {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "{:?}", self.0)
    }
}
impl<const W: usize> PartialOrd for Lanes<W> {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        self.0[0].partial_cmp(&o.0[0])
    }
}
impl<const W: usize> PartialEq<f64> for Lanes<W> {
    fn eq(&self, o: &f64) -> bool {
        self.0[0] == *o
    }
}
impl<const W: usize> PartialOrd<f64> for Lanes<W> {
    fn partial_cmp(&self, o: &f64) -> Option<std::cmp::Ordering> {
        self.0[0].partial_cmp(o)
    }
}

macro_rules! lane_by_lane {
    ($($m:ident),*) => {
        $(
            #[inline(always)]
            fn $m(&self) -> Self {
                self.map(|a| <f64 as DualNum<f64>>::$m(&a))
            }
        )*
    };
}

impl<const W: usize> DualNum<f64> for Lanes<W> {
    const NDERIV: usize = 0;
    lane_by_lane!(
        recip, sqrt, cbrt, exp, exp2, exp_m1, ln, log2, log10, ln_1p, sin, cos, tan, asin, acos,
        atan, sinh, cosh, tanh, asinh, acosh, atanh, sph_j0, sph_j1, sph_j2
    );
    fn powi(&self, n: i32) -> Self {
        self.map(|a| a.powi(n))
    }
    fn powf(&self, n: f64) -> Self {
        self.map(|a| a.powf(n))
    }
    fn log(&self, base: f64) -> Self {
        self.map(|a| a.log(base))
    }
    fn atan2(&self, o: Self) -> Self {
        self.zip(o, f64::atan2)
    }
    #[inline(always)]
    fn sin_cos(&self) -> (Self, Self) {
        let (mut s, mut c) = ([0.0; W], [0.0; W]);
        for i in 0..W {
            (s[i], c[i]) = self.0[i].sin_cos();
        }
        (Lanes(s), Lanes(c))
    }
    #[inline(always)]
    fn mul_add(&self, a: Self, b: Self) -> Self {
        Lanes(std::array::from_fn(|i| self.0[i].mul_add(a.0[i], b.0[i])))
    }
}

/// Lane by lane: the mask has one flag per lane.
impl<const W: usize> Real for Lanes<W> {
    type Mask = [bool; W];
    #[inline(always)]
    fn test(&self, f: impl Fn(f64) -> bool) -> [bool; W] {
        self.0.map(f)
    }
    #[inline(always)]
    fn all(mask: [bool; W]) -> bool {
        mask.iter().all(|m| *m)
    }
    #[inline(always)]
    fn none(mask: [bool; W]) -> bool {
        !mask.iter().any(|m| *m)
    }
    #[inline(always)]
    fn blend(mask: [bool; W], a: Self, b: Self) -> Self {
        Lanes(std::array::from_fn(
            |i| if mask[i] { a.0[i] } else { b.0[i] },
        ))
    }
    #[inline(always)]
    fn map_real(&self, f: impl Fn(f64) -> f64) -> Self {
        self.map(f)
    }
}
