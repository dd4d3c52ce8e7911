//! The LQR sliding surface of Sec. 5.3.2 for the model-reference 1-SMC.
//!
//! An orthogonal `T` brings `B` to the regular form `T B = [0; B2]`; in
//! `e = T x_e` the quadratic cost `½∫ eᵀ Q e` with `Q = T R Tᵀ` (5.8) is
//! minimised on the reduced system `ė1 = A11 e1 + A12 e2` with `e2` as its
//! input, which gives (5.9)-(5.11):
//!
//! `𝒜ᵀP + P𝒜 − P A12 Q22⁻¹ A12ᵀ P + Q̄ = 0`, `𝒜 = A11 − A12 Q22⁻¹ Q21`,
//! `Q̄ = Q11 − Q12 Q22⁻¹ Q21`, `L_s = Q22⁻¹ (A12ᵀ P + Q21)`,
//! `S̄ = S2 [L_s I]`.
//!
//! On the surface `ė1 = (A11 − A12 L_s) e1`, Hurwitz by construction; the
//! design checks it. `T` is built here from a QR factorisation of `[B I]`;
//! a printed `T` may be given instead (it must be orthogonal; how far it
//! is from the regular form is reported, not hidden).

use nalgebra::DMatrix;

use super::{abscissa, spectral_norm, DesignError, ReferenceModel};
use crate::design::care;

/// What the designer chooses.
#[derive(Debug, Clone, PartialEq)]
pub struct LqrSurfaceOptions {
    /// `R`, the state weight in the original coordinates (2n × 2n),
    /// `Q = T R Tᵀ`.
    pub state_weight: DMatrix<f64>,
    /// `S2`, m × m, nonsingular.
    pub s2: DMatrix<f64>,
    /// A given orthogonal transform (the thesis prints one); `None`
    /// builds one from `B`.
    pub transform: Option<DMatrix<f64>>,
}

/// The designed surface `s = S̄ T x_e`.
#[derive(Debug, Clone, PartialEq)]
pub struct LqrSurface {
    /// `T`, 2n × 2n orthogonal.
    pub t: DMatrix<f64>,
    /// `max |(T B)_{1..2n−m}|`: zero for the regular form.
    pub regular_form_residual: f64,
    /// `B2`, the last m rows of `T B`.
    pub b2: DMatrix<f64>,
    /// `P` of the reduced Riccati equation, (2n−m) × (2n−m).
    pub p: DMatrix<f64>,
    pub riccati_relative_residual: f64,
    /// `L_s`, m × (2n−m).
    pub l_s: DMatrix<f64>,
    /// `S̄ = S2 [L_s I]`, m × 2n, acting on `e = T x_e`.
    pub s_bar: DMatrix<f64>,
    /// Largest real part of the eigenvalues of `A11 − A12 L_s` (the
    /// sliding motion).
    pub sliding_abscissa: f64,
}

impl LqrSurface {
    /// The surface in the original coordinates, `S̄ T` (m × 2n).
    pub fn s_x(&self) -> DMatrix<f64> {
        &self.s_bar * &self.t
    }

    /// `‖S̄‖`, the spectral norm.
    pub fn s_bar_norm(&self) -> f64 {
        spectral_norm(&self.s_bar)
    }
}

/// An orthogonal `T` with `T B = [0; B2]`: the orthogonal factor of `[B I]`
/// has the range of `B` in its first m columns; `T` lists the complement
/// first.
pub fn regular_form_transform(b: &DMatrix<f64>) -> DMatrix<f64> {
    let (n, m) = b.shape();
    let mut aug = DMatrix::zeros(n, m + n);
    aug.view_mut((0, 0), (n, m)).copy_from(b);
    aug.view_mut((0, m), (n, n)).fill_with_identity();
    let q = aug.qr().q(); // n × n
    let mut t = DMatrix::zeros(n, n);
    for r in 0..(n - m) {
        t.row_mut(r).copy_from(&q.column(m + r).transpose());
    }
    for r in 0..m {
        t.row_mut(n - m + r).copy_from(&q.column(r).transpose());
    }
    t
}

/// Designs the surface for a reference model.
pub fn design(rm: &ReferenceModel, opts: &LqrSurfaceOptions) -> Result<LqrSurface, DesignError> {
    let n = rm.states();
    let m = rm.inputs();
    let r = n - m;
    let shape = |what, mat: &DMatrix<f64>, rows: usize, cols: usize| {
        if mat.shape() != (rows, cols) || !mat.iter().all(|v| v.is_finite()) {
            Err(DesignError::Shape {
                what,
                expected: format!("finite {rows}×{cols}"),
                got: format!("{}×{}", mat.nrows(), mat.ncols()),
            })
        } else {
            Ok(())
        }
    };
    shape("state weight R", &opts.state_weight, n, n)?;
    shape("S2", &opts.s2, m, m)?;
    let t = match &opts.transform {
        Some(t) => {
            shape("transform T", t, n, n)?;
            let err = (t * t.transpose() - DMatrix::<f64>::identity(n, n)).amax();
            if err > 1e-3 {
                return Err(DesignError::Shape {
                    what: "transform T",
                    expected: "orthogonal (T Tᵀ = I within 1e-3)".into(),
                    got: format!("max |T Tᵀ − I| = {err:.3e}"),
                });
            }
            t.clone()
        }
        None => regular_form_transform(&rm.b),
    };
    let tb = &t * &rm.b;
    let regular_form_residual = tb.rows(0, r).amax();
    let b2 = tb.rows(r, m).into_owned();
    let q = &t * &opts.state_weight * t.transpose();
    let q = (&q + q.transpose()) * 0.5;
    let a_bar = &t * &rm.a_d * t.transpose();
    let a11 = a_bar.view((0, 0), (r, r)).into_owned();
    let a12 = a_bar.view((0, r), (r, m)).into_owned();
    let q11 = q.view((0, 0), (r, r)).into_owned();
    let q12 = q.view((0, r), (r, m)).into_owned();
    let q21 = q.view((r, 0), (m, r)).into_owned();
    let q22 = q.view((r, r), (m, m)).into_owned();
    let q22_inv = q22
        .clone()
        .try_inverse()
        .ok_or(DesignError::Singular("Q22"))?;
    let q_bar = &q11 - &q12 * &q22_inv * &q21;
    let q_bar = (&q_bar + q_bar.transpose()) * 0.5;
    let a_cal = &a11 - &a12 * &q22_inv * &q21;
    let sol = care(&a_cal, &a12, &q_bar, &q22)?;
    let l_s = &q22_inv * (a12.transpose() * &sol.x + &q21);
    let mut s_bar = DMatrix::zeros(m, n);
    s_bar.view_mut((0, 0), (m, r)).copy_from(&(&opts.s2 * &l_s));
    s_bar.view_mut((0, r), (m, m)).copy_from(&opts.s2);
    let sliding = &a11 - &a12 * &l_s;
    let sliding_abscissa = abscissa(&sliding);
    if sliding_abscissa.is_nan() || sliding_abscissa >= 0.0 {
        return Err(DesignError::NotHurwitz {
            what: "the sliding motion A11 − A12 L_s",
            abscissa: sliding_abscissa,
        });
    }
    Ok(LqrSurface {
        t,
        regular_form_residual,
        b2,
        p: sol.x,
        riccati_relative_residual: sol.relative_residual,
        l_s,
        s_bar,
        sliding_abscissa,
    })
}

/// `ρ` of (5.15): `μ ‖S̄‖ ‖z‖_max + ‖S̄ D̄‖ ω_p`, with `D̄ = T D`.
pub fn switching_gain_bound(
    rm: &ReferenceModel,
    surface: &LqrSurface,
    mu: f64,
    omega_p: f64,
    z_max: f64,
) -> f64 {
    let sd = &surface.s_bar * &surface.t * &rm.d;
    mu * surface.s_bar_norm() * z_max + spectral_norm(&sd) * omega_p
}
