//! The Cholesky factor `M = L Lᵀ` of a small symmetric positive definite
//! matrix, and solves with it, on fixed-size arrays over any [`Real`]
//! (`f64`, or four twins in [`Lanes`](crate::lanes::Lanes)).
//!
//! The controllers solve with the nominal mass matrix at every sample.
//! `nalgebra::Cholesky` does so through views of run-time size (its
//! column updates and dot products are written for any shape): on the
//! 3-D boom's 5 × 5 mass matrix, one factor and two solves took about
//! 270 ns, a quarter of a 2-SMC sample. Here the same operations run on
//! the fixed-size matrix, in the same order as `nalgebra::Cholesky::new`
//! and `solve` make them (the left-looking column update
//! `a_rj ← −l_jk · a_rk + a_rj`, the pivot's square root, the column
//! divided by it; forward substitution by column updates, backward
//! substitution by dot products from zero), so the two give the same
//! bits (tested below against nalgebra over random matrices), and a
//! controller that moves to this one changes no number.

use nalgebra::SMatrix;

use crate::real::Real;

/// The lower factor `L` of `M = L Lᵀ` (only the lower triangle is read).
#[derive(Debug, Clone, Copy)]
pub struct Cholesky<S, const N: usize> {
    l: SMatrix<S, N, N>,
}

impl<S: Real, const N: usize> Cholesky<S, N> {
    /// The factor of `m` (its lower triangle is read), or `None` when a
    /// pivot is not positive (zero, negative or NaN), where
    /// `nalgebra::Cholesky::new` returns `None`. Over lanes, one lane's
    /// bad pivot fails all.
    #[inline]
    pub fn new(m: &SMatrix<S, N, N>) -> Option<Self> {
        let mut a = *m;
        for j in 0..N {
            for k in 0..j {
                let f = -a[(j, k)];
                for r in j..N {
                    a[(r, j)] = f * a[(r, k)] + a[(r, j)];
                }
            }
            let d = a[(j, j)];
            if !S::all(d.test(|x| x > 0.0)) {
                return None;
            }
            let root = d.sqrt();
            a[(j, j)] = root;
            for r in (j + 1)..N {
                a[(r, j)] /= root;
            }
        }
        Some(Cholesky { l: a })
    }

    /// `M⁻¹ b`, column by column.
    #[inline]
    pub fn solve<const C: usize>(&self, b: &SMatrix<S, N, C>) -> SMatrix<S, N, C> {
        self.solve_first(b, C)
    }

    /// [`Self::solve`] of the first `columns` columns of `b`, the others
    /// left as they are (a controller's input map has fewer inputs than
    /// coordinates).
    #[inline]
    pub fn solve_first<const C: usize>(
        &self,
        b: &SMatrix<S, N, C>,
        columns: usize,
    ) -> SMatrix<S, N, C> {
        let mut x = *b;
        for c in 0..columns.min(C) {
            let l = &self.l;
            // L y = b: forward, by column updates.
            for i in 0..N {
                let coeff = x[(i, c)] / l[(i, i)];
                x[(i, c)] = coeff;
                let neg = -coeff;
                for r in (i + 1)..N {
                    x[(r, c)] = neg * l[(r, i)] + x[(r, c)];
                }
            }
            // Lᵀ x = y: backward, by dot products.
            for i in (0..N).rev() {
                let mut dot = S::zero();
                for r in (i + 1)..N {
                    dot += l[(r, i)] * x[(r, c)];
                }
                x[(i, c)] = (x[(i, c)] - dot) / l[(i, i)];
            }
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lanes::Lanes;
    use nalgebra::SVector;

    /// A deterministic stream of numbers in (−1, 1).
    struct Stream(u64);
    impl Stream {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    fn bits<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Vec<u64> {
        m.iter().map(|x| x.to_bits()).collect()
    }

    /// `A Aᵀ + εI` of random `A`, some badly conditioned, some with exact
    /// zeros off the diagonal (the signs of zero products).
    fn spd<const N: usize>(rng: &mut Stream, k: usize) -> SMatrix<f64, N, N> {
        let a = SMatrix::<f64, N, N>::from_fn(|i, j| {
            let x = rng.next() * 10f64.powi((k % 7) as i32 - 3);
            if k.is_multiple_of(5) && (i + j) % 3 == 0 && i != j {
                0.0
            } else {
                x
            }
        });
        a * a.transpose() + SMatrix::identity() * 10f64.powi(-((k % 4) as i32) * 3)
    }

    fn against_nalgebra<const N: usize>() {
        let mut rng = Stream(N as u64);
        for k in 0..4000 {
            let m = spd::<N>(&mut rng, k);
            let b = SMatrix::<f64, N, 3>::from_fn(|_, _| rng.next() * 100.0);
            let v = SVector::<f64, N>::from_fn(|_, _| rng.next());
            let want = nalgebra::Cholesky::new(m);
            let got = Cholesky::new(&m);
            let (Some(want), Some(got)) = (want, got) else {
                panic!("N = {N}, case {k}: one factor failed and not the other");
            };
            assert_eq!(
                bits(&want.solve(&b)),
                bits(&got.solve(&b)),
                "N = {N}, case {k}: M⁻¹ B"
            );
            assert_eq!(
                bits(&want.solve(&v)),
                bits(&got.solve(&v)),
                "N = {N}, case {k}: M⁻¹ v"
            );
        }
    }

    #[test]
    fn the_solves_are_nalgebra_s_to_the_bit() {
        against_nalgebra::<2>();
        against_nalgebra::<3>();
        against_nalgebra::<4>();
        against_nalgebra::<5>();
    }

    #[test]
    fn a_pivot_not_positive_fails_where_nalgebra_fails() {
        let mut rng = Stream(7);
        let mut failed = 0;
        for k in 0..2000 {
            // Symmetric, indefinite about half of the time; some singular,
            // some NaN.
            let a = SMatrix::<f64, 4, 4>::from_fn(|_, _| rng.next());
            let mut m = a + a.transpose();
            match k % 10 {
                0 => m.fill_row(2, 0.0),
                1 => m[(1, 1)] = f64::NAN,
                2 => m = SMatrix::zeros(),
                _ => {}
            }
            let m = if k % 10 == 2 { m } else { m.symmetric_part() };
            let want = nalgebra::Cholesky::new(m);
            let got = Cholesky::new(&m);
            assert_eq!(want.is_some(), got.is_some(), "case {k}: {m}");
            failed += usize::from(got.is_none());
            if let (Some(w), Some(g)) = (want, got) {
                let b = SMatrix::<f64, 4, 1>::from_fn(|i, _| i as f64 - 1.5);
                assert_eq!(bits(&w.solve(&b)), bits(&g.solve(&b)), "case {k}");
            }
        }
        assert!(failed > 500, "{failed} of 2000 failed: too few to test");
    }

    #[test]
    fn every_lane_is_its_own_f64_factor_and_solve() {
        let mut rng = Stream(11);
        for k in 0..500 {
            let m: [SMatrix<f64, 5, 5>; 4] = std::array::from_fn(|j| spd(&mut rng, k + j));
            let b: [SMatrix<f64, 5, 2>; 4] =
                std::array::from_fn(|_| SMatrix::from_fn(|_, _| rng.next()));
            let ml = SMatrix::<Lanes<4>, 5, 5>::from_fn(|r, c| Lanes(m.map(|m| m[(r, c)])));
            let bl = SMatrix::<Lanes<4>, 5, 2>::from_fn(|r, c| Lanes(b.map(|b| b[(r, c)])));
            let x = Cholesky::new(&ml).expect("positive definite").solve(&bl);
            for j in 0..4 {
                let want = Cholesky::new(&m[j])
                    .expect("positive definite")
                    .solve(&b[j]);
                let lane = x.map(|l| l.0[j]);
                assert_eq!(bits(&want), bits(&lane), "case {k}, lane {j}");
            }
        }
    }
}
