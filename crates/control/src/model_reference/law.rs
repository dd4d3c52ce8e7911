//! The model-reference sliding-mode law shared by Sec. 5.3 and 5.4.
//!
//! With a surface `s = S x_e` (`S = S̄ T` for the LQR surface, `S` of
//! (5.23) for the LMI one) and `Λ = S B`, the law (5.16) reads, in the
//! original coordinates (`S̄ Ā_d e = S A_d x_e`, `K̄ z = K x`),
//!
//! `u = −Λ⁻¹ (S A_d x_e + Φ s + ρ P_r s / (‖P_r s‖ + ε)) + K x + N r_d`,
//!
//! and (5.29) is the same law with `Λ = I` (there `S B = I`), once
//! `S A_d PΘ Π x_e + S A_d B s = S A_d x_e` is used (`[PΘ B] T_s = I`).
//! `P_r = I` gives (5.16)'s unit vector; (5.27)'s `P_r` solves
//! `P_r Φ + Φᵀ P_r = I`. Then `ṡ = −Φ s − ρ P_r s/(‖P_r s‖ + ε)` plus the
//! disturbances, as in both proofs.
//!
//! **Print.** (5.26)/(5.29) write `K x_e` where (5.25) needs `K x`, and
//! `(S A_d B − Φ) s` with a "stable" `Φ` — yet Sec. 5.4.3 picks
//! `Φ = diag(2, 2)`, for which `P_r Φ + Φᵀ P_r = −I` has no positive
//! definite solution. Read with `ṡ = −Φ s` (as in 5.3), both are
//! consistent; that reading is implemented.
//!
//! The reference input `r_d` is not given by the thesis, whose `x_d` is
//! the planned trajectory rather than the output of (5.2). We take
//! `r_d = (S B_d)⁻¹ S (ẋ_d − A_d x_d)`: the part of the planned motion the
//! surface sees is then exactly the reference model's, and what (5.2)
//! cannot follow acts on the sliding motion as a disturbance.
//!
//! The law is linear and time-invariant: evaluated without allocation.

use nalgebra::{DMatrix, DVector};

use super::{DesignError, ReferenceModel};
use crate::controller::{ControlError, Controller, DesignReport, Measurement, Setpoint};

/// Gains of the reaching law.
#[derive(Debug, Clone, PartialEq)]
pub struct ReachingGains {
    /// `Φ`, m × m, with eigenvalues of positive real part.
    pub phi: DMatrix<f64>,
    /// `ρ ≥ 0`.
    pub rho: f64,
    /// `ε > 0` smooths the unit vector (0: discontinuous).
    pub epsilon: f64,
    /// `P_r` (m × m): identity for (5.16), the Lyapunov solution for (5.27).
    pub unit_vector_metric: DMatrix<f64>,
}

/// A model-reference 1-SMC on a linear model (Sec. 5.3 and 5.4).
pub struct LinearSlidingMode<const N: usize> {
    kind: &'static str,
    rm: ReferenceModel,
    s: DMatrix<f64>,
    lambda_inv: DMatrix<f64>,
    /// `S A_d`.
    s_ad: DMatrix<f64>,
    /// `(S B_d)⁻¹ S`.
    rd_gain: DMatrix<f64>,
    gains: ReachingGains,
    x: DVector<f64>,
    x_d: DVector<f64>,
    x_e: DVector<f64>,
    x_d_dot: DVector<f64>,
    sigma: DVector<f64>,
    r_d: DVector<f64>,
    work: DVector<f64>,
    pr_s: DVector<f64>,
    u_vec: DVector<f64>,
    signals: Vec<f64>,
    report: DesignReport,
}

impl<const N: usize> LinearSlidingMode<N> {
    /// `kind` names the law in files and the API (`mr_smc_lqr`, `mr_smc_lmi`).
    pub fn new(
        kind: &'static str,
        rm: ReferenceModel,
        s: DMatrix<f64>,
        gains: ReachingGains,
    ) -> Result<Self, DesignError> {
        let n = rm.states();
        let m = rm.inputs();
        if n != 2 * N {
            return Err(DesignError::Shape {
                what: "reference model",
                expected: format!("{} states", 2 * N),
                got: n.to_string(),
            });
        }
        for (what, mat, rows, cols) in [
            ("surface S", &s, m, n),
            ("Φ", &gains.phi, m, m),
            ("P_r", &gains.unit_vector_metric, m, m),
        ] {
            if mat.shape() != (rows, cols) || !mat.iter().all(|v| v.is_finite()) {
                return Err(DesignError::Shape {
                    what,
                    expected: format!("finite {rows}×{cols}"),
                    got: format!("{}×{}", mat.nrows(), mat.ncols()),
                });
            }
        }
        if !(gains.rho.is_finite() && gains.rho >= 0.0) {
            return Err(DesignError::NotPositive("ρ"));
        }
        if !(gains.epsilon.is_finite() && gains.epsilon >= 0.0) {
            return Err(DesignError::NotPositive("ε"));
        }
        let lambda = &s * &rm.b;
        let lambda_inv = lambda
            .try_inverse()
            .ok_or(DesignError::Singular("Λ = S B"))?;
        let sbd_inv = (&s * &rm.b_d)
            .try_inverse()
            .ok_or(DesignError::Singular("S B_d"))?;
        let rd_gain = sbd_inv * &s;
        let s_ad = &s * &rm.a_d;
        Ok(Self {
            kind,
            s,
            lambda_inv,
            s_ad,
            rd_gain,
            gains,
            x: DVector::zeros(n),
            x_d: DVector::zeros(n),
            x_e: DVector::zeros(n),
            x_d_dot: DVector::zeros(n),
            sigma: DVector::zeros(m),
            r_d: DVector::zeros(m),
            work: DVector::zeros(n.max(m)),
            pr_s: DVector::zeros(m),
            u_vec: DVector::zeros(m),
            signals: vec![0.0; 2 * m],
            rm,
            report: DesignReport::default(),
        })
    }

    /// Attaches what the surface design found (it is returned by
    /// [`Controller::design`]); the reference model's `K`, `N` and the
    /// sliding-motion eigenvalues are added here.
    pub fn with_report(mut self, mut report: DesignReport) -> Self {
        report.matrix("K", &self.rm.k);
        report.matrix("N", &self.rm.n);
        report.matrix("A", &self.rm.a);
        report.matrix("B", &self.rm.b);
        report.matrix("S", &self.s);
        if let Ok(eigs) = super::sliding_eigenvalues(&self.rm, &self.s) {
            let m = DMatrix::from_fn(
                eigs.len(),
                2,
                |i, j| if j == 0 { eigs[i].re } else { eigs[i].im },
            );
            report.matrix("sliding_eigenvalues_re_im", &m);
            report.scalar(
                "sliding_abscissa",
                eigs.first().map(|e| e.re).unwrap_or(f64::NAN),
            );
        }
        self.report = report;
        self
    }

    pub fn reference_model(&self) -> &ReferenceModel {
        &self.rm
    }

    /// The surface matrix `S` in the original coordinates.
    pub fn surface(&self) -> &DMatrix<f64> {
        &self.s
    }
}

impl<const N: usize> Controller<N> for LinearSlidingMode<N> {
    fn kind(&self) -> &'static str {
        self.kind
    }

    fn control(
        &mut self,
        m: &Measurement<N>,
        r: &Setpoint<N>,
        u: &mut [f64],
    ) -> Result<(), ControlError> {
        let inputs = self.rm.inputs();
        for i in 0..N {
            let off = self.rm.q_offset[i];
            self.x[i] = m.q[i] - off;
            self.x[N + i] = m.qd[i];
            self.x_d[i] = r.q[i] - off;
            self.x_d[N + i] = r.qd[i];
            self.x_d_dot[i] = r.qd[i];
            self.x_d_dot[N + i] = r.qdd[i];
        }
        if !self.x.iter().all(|v| v.is_finite()) {
            return Err(ControlError::NonFinite {
                t: m.t,
                quantity: "state",
            });
        }
        self.x_e.copy_from(&self.x);
        self.x_e -= &self.x_d;
        self.sigma.gemv(1.0, &self.s, &self.x_e, 0.0);
        // r_d = (S B_d)⁻¹ S (ẋ_d − A_d x_d)
        let mut w = self.work.rows_mut(0, self.x.len());
        w.copy_from(&self.x_d_dot);
        w.gemv(-1.0, &self.rm.a_d, &self.x_d, 1.0);
        self.r_d.gemv(1.0, &self.rd_gain, &w, 0.0);
        // v = S A_d x_e + Φ s + ρ P_r s / (‖P_r s‖ + ε)
        self.pr_s
            .gemv(1.0, &self.gains.unit_vector_metric, &self.sigma, 0.0);
        let scale = self.gains.rho / (self.pr_s.norm() + self.gains.epsilon);
        let scale = if scale.is_finite() { scale } else { 0.0 };
        let mut v = self.work.rows_mut(0, inputs);
        v.gemv(1.0, &self.s_ad, &self.x_e, 0.0);
        v.gemv(1.0, &self.gains.phi, &self.sigma, 1.0);
        v.axpy(scale, &self.pr_s, 1.0);
        // u = −Λ⁻¹ v + K x + N r_d + u0
        self.u_vec.gemv(-1.0, &self.lambda_inv, &v, 0.0);
        self.u_vec.gemv(1.0, &self.rm.k, &self.x, 1.0);
        self.u_vec.gemv(1.0, &self.rm.n, &self.r_d, 1.0);
        self.u_vec += &self.rm.u_offset;
        if !self.u_vec.iter().all(|v| v.is_finite()) {
            return Err(ControlError::NonFinite {
                t: m.t,
                quantity: "control",
            });
        }
        u.copy_from_slice(self.u_vec.as_slice());
        self.signals[..inputs].copy_from_slice(self.sigma.as_slice());
        self.signals[inputs..].copy_from_slice(self.r_d.as_slice());
        Ok(())
    }

    fn signal_names(&self) -> Vec<String> {
        let m = self.rm.inputs();
        (1..=m)
            .map(|i| format!("s{i}"))
            .chain((1..=m).map(|i| format!("r_d{i}")))
            .collect()
    }

    fn signals(&self) -> &[f64] {
        &self.signals
    }

    fn design(&self) -> Option<&DesignReport> {
        Some(&self.report)
    }
}
