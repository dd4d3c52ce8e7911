//! A forward-mode number that carries, in one pass, what the plant's two
//! kinematics passes used to carry separately: the gradient over the
//! coordinates `q` at the instant (an `N`-wide jet, for the Jacobians) and
//! the first and second derivatives along the path `q + s q̇` (a second-order
//! dual number, for velocities and the accelerations at `q̈ = 0`).
//!
//! The algebra is `ℝ[ε_1 … ε_N, η] / (ε_i ε_j, ε_i η, η³)`: the gradient and
//! the path parts share the real part and never multiply each other, so
//! each part follows exactly the rules of the number type it replaces
//! (`num_dual::DualVec` for `grad`, `num_dual::Dual2` for `v1`, `v2`), in
//! the same order of operations. What one pass saves is the real part and
//! every transcendental function of it (the sines and cosines of the
//! angles) computed once instead of twice, and the gradient stored densely
//! instead of behind an `Option`.

use std::fmt;
use std::iter::{Product, Sum};
use std::marker::PhantomData;
use std::ops::{
    Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Rem, RemAssign, Sub, SubAssign,
};

use nalgebra::allocator::Allocator;
use nalgebra::{Const, DefaultAllocator, Dim, OVector, SVector};
use num_dual::{Dual2, DualNum, DualNumFloat, DualStruct};
// num-dual's own macros implement the number traits from the rules below;
// they call each other unqualified.
use num_dual::{
    chain_rule, first, forward_binop, impl_add_sub_rem, impl_assign_ops, impl_comparisons,
    impl_derivatives, impl_dual, impl_dual_struct, impl_float_const, impl_from_f,
    impl_from_primitive, impl_inv, impl_iterator, impl_neg, impl_num, impl_scalar_op,
    impl_second_derivatives, impl_signed, impl_zero_one, second, third, zeroth,
};
use num_traits::{Float, FloatConst, FromPrimitive, Inv, Num, One, Signed, Zero};

/// Value, gradient over `q` and first and second derivatives along the
/// path, over an inner scalar `T` (`f64` on the stepping path, dual numbers
/// for exact linearisation).
#[derive(Clone, Debug)]
pub struct PathJet<T: DualNum<F>, F, D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    pub re: T,
    /// `∂/∂q` at the instant.
    pub grad: OVector<T, D>,
    /// `d/ds` along `(q + s q̇, t + s)`.
    pub v1: T,
    /// `d²/ds²` along the same path.
    pub v2: T,
    f: PhantomData<F>,
}

impl<T: DualNum<F> + Copy, F: Copy, const N: usize> Copy for PathJet<T, F, Const<N>> {}

impl<T: DualNum<F>, F, D: Dim> PathJet<T, F, D>
where
    DefaultAllocator: Allocator<D>,
{
    #[inline]
    pub fn new(re: T, grad: OVector<T, D>, v1: T, v2: T) -> Self {
        Self {
            re,
            grad,
            v1,
            v2,
            f: PhantomData,
        }
    }
}

impl<T: DualNum<F>, F, D: Dim> PathJet<T, F, D>
where
    DefaultAllocator: Allocator<D>,
{
    /// A constant: no gradient, no motion. The gradient is stored densely,
    /// so its width must be known statically (`Const<N>`).
    #[inline]
    pub fn from_re(re: T) -> Self {
        let n = D::try_to_usize().expect("a PathJet has a static width");
        let grad = OVector::<T, D>::from_element_generic(D::from_usize(n), nalgebra::U1, T::zero());
        Self::new(re, grad, T::zero(), T::zero())
    }
}

impl<T: DualNum<F>, F, const N: usize> PathJet<T, F, Const<N>> {
    /// Coordinate `i` of `N` at `q_i`, moving at `q̇_i` with `q̈_i = 0` on
    /// the path.
    #[inline]
    pub fn coordinate(i: usize, q: T, qd: T) -> Self {
        let mut grad = SVector::from_element(T::zero());
        grad[i] = T::one();
        Self::new(q, grad, qd, T::zero())
    }

    /// A quantity that moves along the path (value, rate, acceleration) but
    /// does not depend on `q`: the vessel's placement.
    #[inline]
    pub fn along(d: Dual2<T, F>) -> Self {
        Self::new(d.re, SVector::from_element(T::zero()), d.v1, d.v2)
    }

    /// The path part as the second-order dual number it replaces.
    #[inline]
    pub fn path(&self) -> Dual2<T, F> {
        Dual2::new(self.re.clone(), self.v1.clone(), self.v2.clone())
    }
}

// The rules below are those of `DualVec` (gradient) and `Dual2` (path),
// term for term and in their order, so that a value computed here is the
// one the two number types give.

/* chain rule */
impl<T: DualNum<F>, F: Float, D: Dim> PathJet<T, F, D>
where
    DefaultAllocator: Allocator<D>,
{
    #[inline]
    fn chain_rule(&self, f0: T, f1: T, f2: T) -> Self {
        Self::new(
            f0,
            self.grad.map(|g| g * f1.clone()),
            self.v1.clone() * f1.clone(),
            self.v2.clone() * f1 + self.v1.clone() * self.v1.clone() * f2,
        )
    }
}

/* product rule */
impl<T: DualNum<F>, F: Float, D: Dim> Mul<&PathJet<T, F, D>> for &PathJet<T, F, D>
where
    DefaultAllocator: Allocator<D>,
{
    type Output = PathJet<T, F, D>;
    #[inline]
    fn mul(self, other: &PathJet<T, F, D>) -> PathJet<T, F, D> {
        let (a, b) = (&self.re, &other.re);
        PathJet::new(
            a.clone() * b.clone(),
            self.grad.map(|g| g * b.clone()) + other.grad.map(|g| g * a.clone()),
            other.v1.clone() * a.clone() + self.v1.clone() * b.clone(),
            other.v2.clone() * a.clone()
                + self.v1.clone() * other.v1.clone()
                + other.v1.clone() * self.v1.clone()
                + self.v2.clone() * b.clone(),
        )
    }
}

/* quotient rule */
impl<T: DualNum<F>, F: Float, D: Dim> Div<&PathJet<T, F, D>> for &PathJet<T, F, D>
where
    DefaultAllocator: Allocator<D>,
{
    type Output = PathJet<T, F, D>;
    #[inline]
    fn div(self, other: &PathJet<T, F, D>) -> PathJet<T, F, D> {
        let inv = other.re.recip();
        let inv2 = inv.clone() * inv.clone();
        let grad = (self.grad.map(|g| g * other.re.clone())
            - other.grad.map(|g| g * self.re.clone()))
        .map(|g| g * inv.clone() * inv.clone());
        PathJet::new(
            self.re.clone() * inv.clone(),
            grad,
            (self.v1.clone() * other.re.clone() - other.v1.clone() * self.re.clone())
                * inv2.clone(),
            self.v2.clone() * inv.clone()
                - (other.v2.clone() * self.re.clone()
                    + self.v1.clone() * other.v1.clone()
                    + other.v1.clone() * self.v1.clone())
                    * inv2.clone()
                + other.v1.clone()
                    * other.v1.clone()
                    * ((T::one() + T::one()) * self.re.clone() * inv2 * inv),
        )
    }
}

impl<T: DualNum<F>, F: fmt::Display, D: Dim> fmt::Display for PathJet<T, F, D>
where
    DefaultAllocator: Allocator<D>,
{
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(
            f,
            "{} + {}ε + {}η + {}η²",
            self.re, self.grad, self.v1, self.v2
        )
    }
}

impl_second_derivatives!(PathJet, [grad, v1, v2], [D], [D]);
impl_dual!(PathJet, [grad, v1, v2], [D], [D]);

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::{Dual2_64, DualVec};

    type J = PathJet<f64, f64, Const<3>>;
    type V = DualVec<f64, f64, Const<3>>;

    /// Expressions of the kinds the kinematics and the sway use.
    fn expression<S: DualNum<f64> + Copy>(which: usize, q: &[S; 3]) -> S {
        match which {
            0 => {
                let (s, c) = q[0].sin_cos();
                s * q[1] - c * q[2] * 3.5
            }
            1 => (q[0] * q[1] + q[2]) / (q[1] * q[1] + 1.0),
            2 => q[2].sqrt() * q[0].atan2(q[1]) - (q[0] / q[2]).asin(),
            3 => (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt().recip() + (-q[1]).exp(),
            _ => q[0].powi(3) - q[1].cos() * q[2].tan(),
        }
    }

    #[test]
    fn each_part_is_the_number_it_replaces_to_the_bit() {
        let x = [0.7, -1.3, 2.9];
        let qd = [0.4, 1.1, -0.6];
        let fused: [J; 3] = std::array::from_fn(|i| J::coordinate(i, x[i], qd[i]));
        let jets: [V; 3] = std::array::from_fn(|i| V::from_re(x[i]).derivative(i));
        let path: [Dual2_64; 3] = std::array::from_fn(|i| Dual2_64::new(x[i], qd[i], 0.0));
        for which in 0..5 {
            let a = expression(which, &fused);
            let b = expression(which, &jets);
            let c = expression(which, &path);
            assert_eq!(a.re.to_bits(), b.re.to_bits(), "{which}");
            assert_eq!(a.re.to_bits(), c.re.to_bits(), "{which}");
            let e = b.eps.unwrap_generic(Const::<3>, nalgebra::U1);
            for k in 0..3 {
                assert_eq!(a.grad[k].to_bits(), e[k].to_bits(), "{which}: grad {k}");
            }
            assert_eq!(a.v1.to_bits(), c.v1.to_bits(), "{which}: v1");
            assert_eq!(a.v2.to_bits(), c.v2.to_bits(), "{which}: v2");
            assert!(a.v2 != 0.0 && a.grad.iter().all(|g| *g != 0.0), "{which}");
        }
    }

    #[test]
    fn the_second_path_derivative_is_the_acceleration_at_zero_q_ddot() {
        // p(s) = sin(x0 + s v) · (y0 + s w): p'' = −v² sin x (y) + 2 v w cos x.
        let (x0, y0, v, w) = (0.3, 2.0, 0.8, -0.5);
        let x = PathJet::<f64, f64, Const<2>>::coordinate(0, x0, v);
        let y = PathJet::<f64, f64, Const<2>>::coordinate(1, y0, w);
        let p = x.sin() * y;
        let exact = -v * v * x0.sin() * y0 + 2.0 * v * w * x0.cos();
        assert!((p.v2 - exact).abs() < 1e-15, "{} {exact}", p.v2);
        assert!((p.v1 - (v * x0.cos() * y0 + w * x0.sin())).abs() < 1e-15);
        assert!((p.grad[0] - x0.cos() * y0).abs() < 1e-15);
        assert!((p.grad[1] - x0.sin()).abs() < 1e-15);
    }
}
