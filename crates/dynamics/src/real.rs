//! The scalar of the plant's generic pass, and how it branches.
//!
//! The pass runs over `f64` on the stepping path, over dual numbers for
//! exact derivatives (linearisation, the ground-sway Jacobian), and over
//! [`Lanes`](crate::lanes::Lanes): several twins' values of one scalar,
//! stepped together in SIMD lanes. The few places where the pass branches
//! on a value (a pivot that must be positive, a sign, a degenerate
//! geometry) cannot ask `DualNum::re()`, which is one number: in lanes
//! each twin takes its own branch. They ask this trait instead. For a
//! single value the mask is a `bool` and [`Real::choose`] evaluates only
//! the branch taken, so the `f64` and dual-number paths compute exactly
//! what an `if` on the real part computed.

use nalgebra::{Const, SVector};
use num_dual::{Derivative, Dual64, DualNum, DualVec};

use crate::path_jet::PathJet;

/// A scalar of the plant's pass that can branch on its real part, lane by
/// lane.
pub trait Real: DualNum<f64> + Copy {
    /// One flag per lane (a `bool` for a single value).
    type Mask: Copy;

    /// Where `f` holds of the real part, lane by lane.
    fn test(&self, f: impl Fn(f64) -> bool) -> Self::Mask;

    /// Whether the mask is set in every lane.
    fn all(mask: Self::Mask) -> bool;

    /// Whether the mask is set in no lane.
    fn none(mask: Self::Mask) -> bool;

    /// `a` in the lanes where `mask` is set and `b` in the others, every
    /// part (value and derivatives) from the same side.
    fn blend(mask: Self::Mask, a: Self, b: Self) -> Self;

    /// A constant (no derivative parts) whose value in each lane is `f` of
    /// that lane's real part.
    fn map_real(&self, f: impl Fn(f64) -> f64) -> Self;

    /// `then()` where `mask` is set, `otherwise()` elsewhere. Only the side
    /// some lane takes is evaluated, so a side that would divide by zero
    /// or leave a function's domain in a lane not taking it is harmless:
    /// its lanes are not kept.
    #[inline(always)]
    fn choose(
        mask: Self::Mask,
        then: impl FnOnce() -> Self,
        otherwise: impl FnOnce() -> Self,
    ) -> Self {
        if Self::all(mask) {
            then()
        } else if Self::none(mask) {
            otherwise()
        } else {
            Self::blend(mask, then(), otherwise())
        }
    }
}

/// A single value (`f64` or a dual number over one): the mask is a `bool`
/// and `choose` evaluates only the side taken. `$re` reads the real part
/// of `$x`; `$constant` makes a constant of the real number `$c`.
macro_rules! single_value {
    ($([$($generics:tt)*] $t:ty, |$x:ident| $re:expr, |$c:ident| $constant:expr;)*) => {$(
        impl<$($generics)*> Real for $t {
            type Mask = bool;
            #[inline(always)]
            fn test(&self, f: impl Fn(f64) -> bool) -> bool {
                let $x = self;
                f($re)
            }
            #[inline(always)]
            fn all(mask: bool) -> bool {
                mask
            }
            #[inline(always)]
            fn none(mask: bool) -> bool {
                !mask
            }
            #[inline(always)]
            fn blend(mask: bool, a: Self, b: Self) -> Self {
                if mask {
                    a
                } else {
                    b
                }
            }
            #[inline(always)]
            fn map_real(&self, f: impl Fn(f64) -> f64) -> Self {
                let $x = self;
                let $c = f($re);
                $constant
            }
        }
    )*};
}

single_value! {
    [] f64, |x| *x, |c| c;
    [] Dual64, |x| x.re, |c| Dual64::from(c);
    [const N: usize] DualVec<f64, f64, Const<N>>, |x| x.re, |c| DualVec::new(c, Derivative::none());
}

/// The fused jet branches as its inner scalar does: the mask is the inner
/// scalar's, and a blend takes value, gradient and path parts of each lane
/// from one side.
impl<T: Real, const N: usize> Real for PathJet<T, f64, Const<N>> {
    type Mask = T::Mask;
    #[inline(always)]
    fn test(&self, f: impl Fn(f64) -> bool) -> T::Mask {
        self.re.test(f)
    }
    #[inline(always)]
    fn all(mask: T::Mask) -> bool {
        T::all(mask)
    }
    #[inline(always)]
    fn none(mask: T::Mask) -> bool {
        T::none(mask)
    }
    #[inline(always)]
    fn blend(mask: T::Mask, a: Self, b: Self) -> Self {
        PathJet::new(
            T::blend(mask, a.re, b.re),
            SVector::from_fn(|i, _| T::blend(mask, a.grad[i], b.grad[i])),
            T::blend(mask, a.v1, b.v1),
            T::blend(mask, a.v2, b.v2),
        )
    }
    #[inline(always)]
    fn map_real(&self, f: impl Fn(f64) -> f64) -> Self {
        PathJet::from_re(self.re.map_real(f))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_single_value_evaluates_only_the_branch_it_takes() {
        let x = 2.0_f64;
        let y = f64::choose(
            x.test(|r| r > 0.0),
            || x.sqrt(),
            || panic!("the other side"),
        );
        assert_eq!(y, 2.0_f64.sqrt());
        let d = Dual64::new(-1.0, 3.0);
        let z = Dual64::choose(d.test(|r| r > 0.0), || panic!("the other side"), || d * 2.0);
        assert_eq!((z.re, z.eps), (-2.0, 6.0));
    }

    #[test]
    fn map_real_makes_a_constant_of_the_real_part() {
        let d = Dual64::new(-0.5, 3.0);
        let s = d.map_real(f64::signum);
        assert_eq!((s.re, s.eps), (-1.0, 0.0));
        let j = PathJet::<f64, f64, Const<2>>::coordinate(1, 0.25, 2.0);
        let c = j.map_real(|r| 4.0 * r);
        assert_eq!((c.re, c.grad[1], c.v1, c.v2), (1.0, 0.0, 0.0, 0.0));
    }

    #[test]
    fn a_blended_jet_takes_every_part_from_one_side() {
        let a = PathJet::<f64, f64, Const<2>>::coordinate(0, 1.0, 2.0);
        let b = PathJet::<f64, f64, Const<2>>::coordinate(1, 3.0, 4.0);
        for (mask, want) in [(true, a), (false, b)] {
            let c = <PathJet<f64, f64, Const<2>> as Real>::blend(mask, a, b);
            assert_eq!(
                (c.re, c.grad[0], c.grad[1], c.v1, c.v2),
                (want.re, want.grad[0], want.grad[1], want.v1, want.v2)
            );
        }
    }
}
