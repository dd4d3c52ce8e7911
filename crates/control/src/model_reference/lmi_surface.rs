//! The LMI sliding surface of Sec. 5.4.1.
//!
//! `Θ` (2n × r) is an orthonormal basis of the null space of `Bᵀ` (5.21);
//! a `P > 0` with `Θᵀ (A_d P + P A_dᵀ) Θ < 0` (5.22) gives the surface
//! `S = (Bᵀ P⁻¹ B)⁻¹ Bᵀ P⁻¹` (5.23), with `S B = I`.
//!
//! `P` is found by a construction with a proof rather than an SDP solver:
//! let `X > 0` be the stabilising solution of the Riccati equation
//! `A_dᵀ X + X A_d − X B W⁻¹ Bᵀ X + Q = 0` (`Q > 0`, `W > 0`) and
//! `P = X⁻¹`. Multiplying the equation by `P` on both sides,
//! `A_d P + P A_dᵀ = B W⁻¹ Bᵀ − P Q P`, so
//! `Θᵀ (A_d P + P A_dᵀ) Θ = −(PΘ)ᵀ Q (PΘ) < 0` because `Θᵀ B = 0` and `PΘ`
//! has full column rank. The design verifies both inequalities by
//! eigenvalues, for a constructed and for a given (printed) `P` alike.
//!
//! With `T_s = [Π; S]`, `Π = (Θᵀ P Θ)⁻¹ Θᵀ`, `T_s⁻¹ = [PΘ B]`; on the
//! surface `ẇ1 = A1 w1 + Π d` (5.31) with `A1 = Π A_d P Θ`, whose
//! ultimate bound (5.33) is `δ = 2 λmax(P1) ‖Π‖ d_M / λmin(Q1)` with
//! `P1 A1 + A1ᵀ P1 = −Q1`, here `Q1 = I`.

use nalgebra::DMatrix;

use super::lqr_surface::regular_form_transform;
use super::{abscissa, largest_symmetric_eigenvalue, spectral_norm, DesignError, ReferenceModel};
use crate::design::{care, lyapunov};

/// Where `P` comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum LmiSolution {
    /// `P = X⁻¹` of the Riccati equation with these weights (2n × 2n and
    /// m × m, positive definite).
    Riccati {
        state_weight: DMatrix<f64>,
        input_weight: DMatrix<f64>,
    },
    /// A given `P` (e.g. the thesis's printed one), verified.
    Given(DMatrix<f64>),
}

/// The designed surface and its certificates.
#[derive(Debug, Clone, PartialEq)]
pub struct LmiSurface {
    /// `Θ`, 2n × r, `Θᵀ B = 0`, `Θᵀ Θ = I`.
    pub theta: DMatrix<f64>,
    pub p: DMatrix<f64>,
    /// Smallest eigenvalue of `P` (> 0).
    pub p_min_eigenvalue: f64,
    /// Largest eigenvalue of `Θᵀ (A_d P + P A_dᵀ) Θ` (< 0).
    pub lmi_max_eigenvalue: f64,
    /// `Π`, r × 2n.
    pub pi: DMatrix<f64>,
    /// `S`, m × 2n.
    pub s: DMatrix<f64>,
    /// `A1 = Π A_d P Θ`, the sliding motion, and its spectral abscissa.
    pub a1: DMatrix<f64>,
    pub sliding_abscissa: f64,
    /// `P1` of (5.32) with `Q1 = I`.
    pub p1: DMatrix<f64>,
}

impl LmiSurface {
    /// `δ` of (5.33) for a disturbance bound `d_M`.
    pub fn ultimate_bound(&self, d_m: f64) -> f64 {
        let lmax = largest_symmetric_eigenvalue(&self.p1);
        2.0 * lmax * spectral_norm(&self.pi) * d_m
    }

    /// The smallest `ρ` of (5.28), `‖S‖ d_M`.
    pub fn switching_gain_bound(&self, d_m: f64) -> f64 {
        spectral_norm(&self.s) * d_m
    }
}

/// Designs the surface.
pub fn design(rm: &ReferenceModel, solution: &LmiSolution) -> Result<LmiSurface, DesignError> {
    let n = rm.states();
    let m = rm.inputs();
    let r = n - m;
    let t = regular_form_transform(&rm.b);
    let theta = t.rows(0, r).transpose();
    let p = match solution {
        LmiSolution::Riccati {
            state_weight,
            input_weight,
        } => {
            let sol = care(&rm.a_d, &rm.b, state_weight, input_weight)?;
            sol.x
                .try_inverse()
                .ok_or(DesignError::Singular("the Riccati solution X"))?
        }
        LmiSolution::Given(p) => {
            if p.shape() != (n, n) || !p.iter().all(|v| v.is_finite()) {
                return Err(DesignError::Shape {
                    what: "P",
                    expected: format!("finite {n}×{n}"),
                    got: format!("{}×{}", p.nrows(), p.ncols()),
                });
            }
            p.clone()
        }
    };
    let p = (&p + p.transpose()) * 0.5;
    let p_min_eigenvalue = p
        .symmetric_eigenvalues()
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    if p_min_eigenvalue <= 0.0 {
        return Err(DesignError::NotNegativeDefinite {
            what: "−P",
            largest: -p_min_eigenvalue,
        });
    }
    let lmi = theta.transpose() * (&rm.a_d * &p + &p * rm.a_d.transpose()) * &theta;
    let lmi_max_eigenvalue = largest_symmetric_eigenvalue(&lmi);
    if lmi_max_eigenvalue >= 0.0 {
        return Err(DesignError::NotNegativeDefinite {
            what: "Θᵀ (A_d P + P A_dᵀ) Θ",
            largest: lmi_max_eigenvalue,
        });
    }
    let p_inv = p.clone().try_inverse().ok_or(DesignError::Singular("P"))?;
    let bt_pinv = rm.b.transpose() * &p_inv;
    let s = (&bt_pinv * &rm.b)
        .try_inverse()
        .ok_or(DesignError::Singular("Bᵀ P⁻¹ B"))?
        * bt_pinv;
    let pi = (theta.transpose() * &p * &theta)
        .try_inverse()
        .ok_or(DesignError::Singular("Θᵀ P Θ"))?
        * theta.transpose();
    let a1 = &pi * &rm.a_d * &p * &theta;
    let sliding_abscissa = abscissa(&a1);
    if sliding_abscissa.is_nan() || sliding_abscissa >= 0.0 {
        return Err(DesignError::NotHurwitz {
            what: "the sliding motion Π A_d P Θ",
            abscissa: sliding_abscissa,
        });
    }
    let p1 = lyapunov(&a1, &DMatrix::identity(r, r))?;
    Ok(LmiSurface {
        theta,
        p,
        p_min_eigenvalue,
        lmi_max_eigenvalue,
        pi,
        s,
        a1,
        sliding_abscissa,
        p1,
    })
}
