//! The continuous algebraic Riccati equation
//!
//! `Aᵀ X + X A − X B R⁻¹ Bᵀ X + Q = 0`,
//!
//! whose stabilising solution `X = Xᵀ ⪰ 0` gives the LQR gain
//! `K = R⁻¹ Bᵀ X` (closed loop `A − B K` Hurwitz).
//!
//! Method: the matrix sign function of the Hamiltonian
//! `H = [A, −B R⁻¹ Bᵀ; −Q, −Aᵀ]` by the scaled Newton iteration
//! `Z ← (c Z + (c Z)⁻¹)/2`, `c = |det Z|^(−1/2n)` (Roberts 1971; Byers
//! 1987). The stable invariant subspace `[I; X]` is the null space of
//! `sign(H) + I`, so `[W12; W22 + I] X = −[W11 + I; W21]`, solved in the
//! least-squares sense. Two Newton-Kleinman steps (each a Lyapunov
//! equation) then polish `X` to working precision.
//!
//! Preconditions: `(A, B)` stabilisable, `(A, Q)` without unobservable
//! modes on the imaginary axis, `R ≻ 0`, `Q = Qᵀ ⪰ 0`.

use nalgebra::DMatrix;
use thiserror::Error;

use super::lyapunov::lyapunov;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum RiccatiError {
    #[error("shapes do not agree: A {a:?}, B {b:?}, Q {q:?}, R {r:?}")]
    Shape {
        a: (usize, usize),
        b: (usize, usize),
        q: (usize, usize),
        r: (usize, usize),
    },
    #[error("R is not symmetric positive definite")]
    RNotPositiveDefinite,
    #[error("Q is not symmetric")]
    QNotSymmetric,
    #[error("a matrix holds NaN or infinity")]
    NonFinite,
    /// The Hamiltonian has eigenvalues on (or numerically at) the imaginary
    /// axis: `(A, B)` is not stabilisable or `(A, Q)` has an unobservable
    /// mode on the axis.
    #[error("no stabilising solution: the Hamiltonian has eigenvalues on the imaginary axis (is (A, B) stabilisable?)")]
    NotStabilizable,
    #[error("the sign-function iteration did not converge in {iterations} iterations")]
    NoConvergence { iterations: usize },
}

/// The stabilising solution and what it gives.
#[derive(Debug, Clone, PartialEq)]
pub struct CareSolution {
    /// `X = Xᵀ ⪰ 0`.
    pub x: DMatrix<f64>,
    /// `K = R⁻¹ Bᵀ X`; the control is `u = −K x`.
    pub k: DMatrix<f64>,
    /// `max |Aᵀ X + X A − X B R⁻¹ Bᵀ X + Q|` relative to `max(|Q|, |X|·|A|)`.
    pub relative_residual: f64,
    /// Largest real part of the eigenvalues of `A − B K` (negative).
    pub closed_loop_abscissa: f64,
}

fn residual(
    a: &DMatrix<f64>,
    s: &DMatrix<f64>,
    q: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> DMatrix<f64> {
    a.transpose() * x + x * a - x * s * x + q
}

/// Largest real part of the eigenvalues (the spectral abscissa); NaN
/// when the eigenvalues cannot be computed ([`eigenvalues`]), so a
/// stability check must treat NaN as unstable.
pub(crate) fn abscissa(m: &DMatrix<f64>) -> f64 {
    match eigenvalues(m) {
        Some(e) => e.iter().map(|e| e.re).fold(f64::NEG_INFINITY, f64::max),
        None => f64::NAN,
    }
}

/// The eigenvalues of a square matrix, or `None` if the QR iteration does
/// not converge. nalgebra's `complex_eigenvalues` iterates without a bound
/// and, on some badly scaled matrices (a closed loop of the 3-D boom, whose
/// torque inputs enter at 1e-5), never returns; here the Schur form is
/// tried with an iteration cap and, failing that, a looser tolerance.
pub fn eigenvalues(m: &DMatrix<f64>) -> Option<Vec<nalgebra::Complex<f64>>> {
    if m.nrows() != m.ncols() || !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    [f64::EPSILON, 1e-14, 1e-12].iter().find_map(|eps| {
        nalgebra::linalg::Schur::try_new(m.clone(), *eps, 10_000)
            .map(|s| s.complex_eigenvalues().iter().copied().collect())
    })
}

/// Solves the CARE for its stabilising solution.
pub fn care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<CareSolution, RiccatiError> {
    let n = a.nrows();
    let m = b.ncols();
    if a.ncols() != n || b.nrows() != n || q.shape() != (n, n) || r.shape() != (m, m) {
        return Err(RiccatiError::Shape {
            a: a.shape(),
            b: b.shape(),
            q: q.shape(),
            r: r.shape(),
        });
    }
    if ![a, b, q, r].iter().all(|x| x.iter().all(|v| v.is_finite())) {
        return Err(RiccatiError::NonFinite);
    }
    if (q - q.transpose()).amax() > 1e-12 * q.amax().max(1.0) {
        return Err(RiccatiError::QNotSymmetric);
    }
    let r_chol = nalgebra::Cholesky::new(r.clone()).ok_or(RiccatiError::RNotPositiveDefinite)?;
    let r_inv_bt = r_chol.solve(&b.transpose());
    let s = b * &r_inv_bt; // B R⁻¹ Bᵀ

    // Hamiltonian.
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-&s));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));

    // Scaled Newton iteration for sign(H).
    let max_iter = 100;
    let mut z = h;
    let mut converged = false;
    for _ in 0..max_iter {
        let lu = z.clone().lu();
        let det = lu.determinant();
        if !det.is_finite() || det == 0.0 {
            return Err(RiccatiError::NotStabilizable);
        }
        let inv = lu.try_inverse().ok_or(RiccatiError::NotStabilizable)?;
        let c = det.abs().powf(-1.0 / (2 * n) as f64);
        let next = (&z * c + inv / c) * 0.5;
        let change = (&next - &z).norm() / next.norm();
        z = next;
        if !z.iter().all(|v| v.is_finite()) {
            return Err(RiccatiError::NotStabilizable);
        }
        if change < 1e-13 {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(RiccatiError::NoConvergence {
            iterations: max_iter,
        });
    }
    // [W12; W22 + I] X = −[W11 + I; W21].
    let eye = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::<f64>::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&z.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n))
        .copy_from(&(z.view((n, n), (n, n)) + &eye));
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&(-(z.view((0, 0), (n, n)) + &eye)));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&(-z.view((n, 0), (n, n))));
    let svd = lhs.svd(true, true);
    let x = svd
        .solve(&rhs, 1e-12 * svd.singular_values.max())
        .map_err(|_| RiccatiError::NotStabilizable)?;
    let mut x = (&x + x.transpose()) * 0.5;

    // Newton-Kleinman polish: (A − S X)ᵀ X⁺ + X⁺ (A − S X) = −(Q + X S X).
    for _ in 0..2 {
        let acl = a - &s * &x;
        let a = abscissa(&acl);
        if a.is_nan() || a >= 0.0 {
            return Err(RiccatiError::NotStabilizable);
        }
        let rhs = q + &x * &s * &x;
        match lyapunov(&acl, &rhs) {
            Ok(next) => x = next,
            Err(_) => return Err(RiccatiError::NotStabilizable),
        }
    }
    let k = &r_inv_bt * &x;
    let acl = a - b * &k;
    let closed_loop_abscissa = abscissa(&acl);
    if closed_loop_abscissa.is_nan()
        || closed_loop_abscissa >= 0.0
        || !x.iter().all(|v| v.is_finite())
    {
        return Err(RiccatiError::NotStabilizable);
    }
    let scale = q.amax().max(x.amax() * a.amax()).max(f64::MIN_POSITIVE);
    let relative_residual = residual(a, &s, q, &x).amax() / scale;
    Ok(CareSolution {
        x,
        k,
        relative_residual,
        closed_loop_abscissa,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::SmallRng;
    use rand::{Rng, SeedableRng};

    fn m(r: usize, c: usize, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(r, c, v)
    }

    #[test]
    fn double_integrator_has_the_known_solution() {
        // A = [0 1; 0 0], B = [0; 1], Q = I, R = 1: X = [√3 1; 1 √3], K = [1 √3].
        let s = care(
            &m(2, 2, &[0.0, 1.0, 0.0, 0.0]),
            &m(2, 1, &[0.0, 1.0]),
            &DMatrix::identity(2, 2),
            &m(1, 1, &[1.0]),
        )
        .unwrap();
        let r3 = 3f64.sqrt();
        assert!(
            (&s.x - m(2, 2, &[r3, 1.0, 1.0, r3])).amax() < 1e-12,
            "{}",
            s.x
        );
        assert!((&s.k - m(1, 2, &[1.0, r3])).amax() < 1e-12);
        assert!(s.relative_residual < 1e-12);
        assert!(s.closed_loop_abscissa < 0.0);
    }

    #[test]
    fn scalar_case_is_closed_form() {
        // 2 a x − x² b²/r + q = 0 → x = r (a + sqrt(a² + b² q / r)) / b².
        let (a, b, q, r) = (0.7, 2.0, 3.0, 0.5);
        let s = care(
            &m(1, 1, &[a]),
            &m(1, 1, &[b]),
            &m(1, 1, &[q]),
            &m(1, 1, &[r]),
        )
        .unwrap();
        let x = r * (a + (a * a + b * b * q / r).sqrt()) / (b * b);
        assert!((s.x[(0, 0)] - x).abs() < 1e-13 * x);
    }

    #[test]
    fn random_stabilisable_systems_satisfy_the_equation() {
        let mut rng = SmallRng::seed_from_u64(5);
        for trial in 0..30 {
            let n = 2 + trial % 6;
            let mm = 1 + trial % 3;
            let a = DMatrix::from_fn(n, n, |_, _| rng.gen_range(-2.0..2.0));
            let b = DMatrix::from_fn(n, mm, |_, _| rng.gen_range(-1.0..1.0));
            let l = DMatrix::from_fn(n, n, |_, _| rng.gen_range(-1.0..1.0));
            let q = &l * l.transpose() + DMatrix::identity(n, n) * 0.1;
            let r = DMatrix::from_diagonal(&nalgebra::DVector::from_fn(mm, |_, _| {
                rng.gen_range(0.5..5.0)
            }));
            let s = care(&a, &b, &q, &r).unwrap();
            assert!(
                s.relative_residual < 1e-9,
                "trial {trial}: residual {:e}",
                s.relative_residual
            );
            assert!(s.closed_loop_abscissa < 0.0);
            assert!((&s.x - s.x.transpose()).amax() < 1e-12 * s.x.amax());
            assert!(s
                .x
                .clone()
                .symmetric_eigen()
                .eigenvalues
                .iter()
                .all(|e| *e > 0.0));
        }
    }

    #[test]
    fn unstabilisable_and_bad_inputs_are_errors() {
        // An unstable mode (a = 1) that B cannot reach.
        let a = m(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let b = m(2, 1, &[0.0, 1.0]);
        assert_eq!(
            care(&a, &b, &DMatrix::identity(2, 2), &m(1, 1, &[1.0])),
            Err(RiccatiError::NotStabilizable)
        );
        assert_eq!(
            care(&a, &b, &DMatrix::identity(2, 2), &m(1, 1, &[-1.0])),
            Err(RiccatiError::RNotPositiveDefinite)
        );
        assert!(matches!(
            care(&a, &b, &DMatrix::identity(3, 3), &m(1, 1, &[1.0])),
            Err(RiccatiError::Shape { .. })
        ));
        assert_eq!(
            care(
                &a,
                &b,
                &m(2, 2, &[1.0, f64::NAN, 0.0, 1.0]),
                &m(1, 1, &[1.0])
            ),
            Err(RiccatiError::NonFinite)
        );
    }
}
