//! Would stepping several twins in SIMD lanes make the plant cheaper?
//!
//! The capacity bench of issue #4 at a 1 ms step asks for a step about
//! 1.5 × cheaper (BENCHMARKS.md). The lever left was to run the plant's
//! forward-mode pass over several twins at once, one twin per SIMD lane.
//! This bench measures it before anything is rewritten: the plant's
//! generic pass (`Plant::acceleration_generic`, the same code the stepper
//! runs over `f64`) over a number type of `W` lanes, against `W` calls
//! over `f64`, for the 3-D boom on a moving vessel.
//!
//! The lane type is an experiment, not a number type in good standing:
//! `num_dual::DualNum` asks for one real part, and [`Lanes`] answers with
//! lane 0. The plant reads the real part only to mask a still vessel
//! angle and to check the `LDLᵀ` pivots, both the same in every lane
//! here (one sea, states near each other); the Coulomb law reads it per
//! coordinate, so both sides leave Coulomb friction out. The bench first
//! checks that every lane's `q̈` equals its `f64` call bit for bit, and
//! stops if not. Every operation is the same IEEE operation lane by lane,
//! in the same order, so bit equality is what to expect.
//!
//! ```sh
//! cargo bench -p cranetwin-dynamics --bench lanes
//! ```
//!
//! A number after `--` sets the calls per variant (2 000 000 by default).

#[cfg(target_arch = "x86_64")]
mod lanes {
    use std::arch::x86_64::*;
    use std::fmt;
    use std::iter::{Product, Sum};
    use std::ops::{
        Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Rem, RemAssign, Sub, SubAssign,
    };

    use num_dual::{DualNum, DualStruct, Mappable};
    use num_traits::{FromPrimitive, Inv, Num, One, Signed, Zero};

    /// `W` twins' values of one scalar. Arithmetic is one vector
    /// instruction (`_mm256_*` for 4 lanes, `_mm_*` for 2); functions are
    /// the `f64` ones lane by lane.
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

    /// One packed instruction per lane width; the `f64` rule otherwise
    /// (the compiler sees only `W` = 2 or 4 in this bench).
    macro_rules! packed {
        ($a:expr, $b:expr, $op:tt, $p4:ident, $p2:ident) => {{
            let (a, b): (&[f64], &[f64]) = (&$a.0, &$b.0);
            let mut r = [0.0; W];
            // SAFETY: the loads and the store touch exactly W (= 4 or 2)
            // f64s of arrays of that length; AVX is this build's level
            // (.cargo/config.toml), the SSE2 forms are x86-64's baseline.
            unsafe {
                if W == 4 {
                    let v = $p4(_mm256_loadu_pd(a.as_ptr()), _mm256_loadu_pd(b.as_ptr()));
                    _mm256_storeu_pd(r.as_mut_ptr(), v);
                } else if W == 2 {
                    let v = $p2(_mm_loadu_pd(a.as_ptr()), _mm_loadu_pd(b.as_ptr()));
                    _mm_storeu_pd(r.as_mut_ptr(), v);
                } else {
                    for i in 0..W {
                        r[i] = a[i] $op b[i];
                    }
                }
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
    /// Lane 0 stands for the real part (the module doc says where that holds).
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
            recip, sqrt, cbrt, exp, exp2, exp_m1, ln, log2, log10, ln_1p, sin, cos, tan, asin,
            acos, atan, sinh, cosh, tanh, asinh, acosh, atanh, sph_j0, sph_j1, sph_j2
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
}

#[cfg(target_arch = "x86_64")]
fn main() {
    use std::hint::black_box;
    use std::time::Instant;

    use cranetwin_dynamics::exercise::{exercise_sea, Exercise};
    use cranetwin_dynamics::model::BoomCrane3dParams;
    use cranetwin_dynamics::plant::{vessel_arrays, External};
    use cranetwin_dynamics::Plant;
    use lanes::Lanes;
    use nalgebra::SVector;

    type Q = SVector<f64, 5>;

    let plant = Plant::new(BoomCrane3dParams::default()).expect("thesis parameters");
    let sea = exercise_sea::<BoomCrane3dParams, 5>();
    let t = 1.3;
    let base = plant.model.exercise_initial();
    let vessel = vessel_arrays(&plant.effective_vessel(t, &sea.state_at(t)).expect("a sea"));
    // Four twins near the exercise state, each its own q and q̇.
    let twins: [(Q, Q); 4] = std::array::from_fn(|k| {
        let k = k as f64;
        let dq = Q::from([
            0.02 * k,
            -0.01 * k,
            0.1 * k,
            0.015 * k - 0.02,
            0.01 - 0.01 * k,
        ]);
        let dqd = Q::from([0.001 * k, 0.0005, -0.01 * k, 0.01, -0.005 * k]);
        (base.q + dq, base.qd + dqd)
    });
    let u = [2.0e5, 1.0e5, 3.0e4];
    let ext = External::<f64, 5> {
        vessel,
        disturbance: Q::zeros(),
        wind_velocity_m_s: [0.0; 2],
    };
    let scalar_rhs = |q: &Q, qd: &Q| {
        plant
            .acceleration_generic(q, qd, &u, &ext, false)
            .expect("M positive definite")
    };

    // What W lanes of those twins take per twin and RHS, and a check that
    // every lane is its f64 call to the bit.
    fn lanes_rhs<const W: usize>(
        plant: &Plant<BoomCrane3dParams, 5>,
        twins: &[(Q, Q); 4],
        ext: &External<f64, 5>,
        u: &[f64; 3],
        scalar: &dyn Fn(&Q, &Q) -> Q,
        calls: usize,
    ) -> f64 {
        let q =
            SVector::<Lanes<W>, 5>::from_fn(|i, _| Lanes(std::array::from_fn(|k| twins[k].0[i])));
        let qd =
            SVector::<Lanes<W>, 5>::from_fn(|i, _| Lanes(std::array::from_fn(|k| twins[k].1[i])));
        let ext_l = External::<Lanes<W>, 5> {
            vessel: ext.vessel.map(|r| r.map(Lanes::splat)),
            disturbance: SVector::from_element(Lanes::splat(0.0)),
            wind_velocity_m_s: ext.wind_velocity_m_s,
        };
        let u_l = u.map(Lanes::<W>::splat);
        let a = plant
            .acceleration_generic(&q, &qd, &u_l, &ext_l, false)
            .expect("M positive definite");
        for (k, (qk, qdk)) in twins.iter().take(W).enumerate() {
            let want = scalar(qk, qdk);
            for i in 0..5 {
                assert_eq!(
                    want[i].to_bits(),
                    a[i].0[k].to_bits(),
                    "lane {k} of {W}, coordinate {i}: {} against {}",
                    a[i].0[k],
                    want[i]
                );
            }
        }
        let start = Instant::now();
        let mut sink = Lanes::<W>::splat(0.0);
        for c in 0..calls / W {
            let mut q = q;
            q[0] += Lanes::splat(1e-12 * (c & 1023) as f64);
            let a = plant
                .acceleration_generic(
                    black_box(&q),
                    black_box(&qd),
                    &u_l,
                    black_box(&ext_l),
                    false,
                )
                .expect("M positive definite");
            sink += a.sum();
        }
        black_box(sink);
        start.elapsed().as_secs_f64() / (calls / W * W) as f64
    }

    // `cargo bench` passes `--bench`; a number among the arguments sets
    // the calls per variant (fewer for callgrind).
    let calls = std::env::args()
        .find_map(|a| a.parse::<usize>().ok())
        .unwrap_or(2_000_000);
    println!("3-D boom, q̈ (Plant::acceleration_generic) at the exercise state, ns per twin:");
    println!("| round | f64 | 2 lanes | 4 lanes | 4 lanes against f64 |");
    println!("|---|---|---|---|---|");
    for round in 1..=3 {
        let start = Instant::now();
        let mut sink = 0.0;
        for c in 0..calls {
            let (q, qd) = &twins[c & 3];
            let mut q = *q;
            q[0] += 1e-12 * ((c >> 2) & 1023) as f64;
            sink += scalar_rhs(black_box(&q), black_box(qd)).sum();
        }
        black_box(sink);
        let f64_ns = 1e9 * start.elapsed().as_secs_f64() / calls as f64;
        let two = 1e9 * lanes_rhs::<2>(&plant, &twins, &ext, &u, &scalar_rhs, calls);
        let four = 1e9 * lanes_rhs::<4>(&plant, &twins, &ext, &u, &scalar_rhs, calls);
        println!(
            "| {round} | {f64_ns:.0} | {two:.0} | {four:.0} | {:.2} × |",
            f64_ns / four
        );
    }
}

#[cfg(not(target_arch = "x86_64"))]
fn main() {
    println!("the lanes bench is written for x86-64 (AVX) only");
}
