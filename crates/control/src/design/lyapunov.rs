//! The continuous Lyapunov equation `Aᵀ P + P A + Q = 0`.

use nalgebra::DMatrix;
use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum LyapunovError {
    #[error("A is {rows}×{cols} and Q is {q_rows}×{q_cols}: both must be square and of one size")]
    Shape {
        rows: usize,
        cols: usize,
        q_rows: usize,
        q_cols: usize,
    },
    /// `A` and `−A` share an eigenvalue (`λ_i + λ_j = 0`): no unique solution.
    #[error("A has eigenvalues λi + λj = 0: the Lyapunov equation has no unique solution")]
    Singular,
}

/// Solves `Aᵀ P + P A + Q = 0` for `P` by the Kronecker form
/// `(I ⊗ Aᵀ + Aᵀ ⊗ I) vec P = −vec Q` (dense LU; meant for the small
/// systems of crane control, n ≤ 20). For symmetric `Q` the result is
/// symmetrised. If `A` is Hurwitz and `Q ≻ 0`, then `P ≻ 0`.
pub fn lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, LyapunovError> {
    let n = a.nrows();
    if a.ncols() != n || q.nrows() != n || q.ncols() != n {
        return Err(LyapunovError::Shape {
            rows: a.nrows(),
            cols: a.ncols(),
            q_rows: q.nrows(),
            q_cols: q.ncols(),
        });
    }
    let at = a.transpose();
    let eye = DMatrix::<f64>::identity(n, n);
    // vec is column-major: vec(Aᵀ P) = (I ⊗ Aᵀ) vec P, vec(P A) = (Aᵀ ⊗ I) vec P.
    let k = eye.kronecker(&at) + at.kronecker(&eye);
    let rhs = -DMatrix::from_column_slice(n * n, 1, q.as_slice());
    let lu = k.lu();
    let x = lu.solve(&rhs).ok_or(LyapunovError::Singular)?;
    if !x.iter().all(|v| v.is_finite()) {
        return Err(LyapunovError::Singular);
    }
    let p = DMatrix::from_column_slice(n, n, x.as_slice());
    let symmetric = (q - q.transpose()).amax() <= 1e-14 * q.amax().max(1.0);
    Ok(if symmetric {
        (&p + p.transpose()) * 0.5
    } else {
        p
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn residual_vanishes_and_p_is_positive_definite_for_a_hurwitz_a() {
        let a = DMatrix::from_row_slice(3, 3, &[-1.0, 2.0, 0.0, -3.0, -0.5, 1.0, 0.0, 0.3, -2.0]);
        let q = DMatrix::from_row_slice(3, 3, &[2.0, 0.5, 0.0, 0.5, 1.0, 0.1, 0.0, 0.1, 3.0]);
        let p = lyapunov(&a, &q).unwrap();
        let residual = a.transpose() * &p + &p * &a + &q;
        assert!(residual.amax() < 1e-12, "{residual}");
        assert!(p
            .clone()
            .symmetric_eigen()
            .eigenvalues
            .iter()
            .all(|e| *e > 0.0));
    }

    #[test]
    fn scalar_case_is_closed_form() {
        // 2 a p + q = 0 → p = −q / (2a).
        let p = lyapunov(
            &DMatrix::from_element(1, 1, -4.0),
            &DMatrix::from_element(1, 1, 2.0),
        )
        .unwrap();
        assert!((p[(0, 0)] - 0.25).abs() < 1e-15);
    }

    #[test]
    fn singular_and_misshapen_inputs_are_errors() {
        // Eigenvalues ±1 sum to zero.
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        assert_eq!(
            lyapunov(&a, &DMatrix::identity(2, 2)),
            Err(LyapunovError::Singular)
        );
        assert!(matches!(
            lyapunov(&a, &DMatrix::identity(3, 3)),
            Err(LyapunovError::Shape { .. })
        ));
    }
}
