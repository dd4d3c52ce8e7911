//! First-order sliding-mode control for underactuated systems, Sec. 4.3.
//!
//! Sliding function (4.7)-(4.8): `s = Γ ė + Λ e = Γ q̇ − q̇^r` with
//! `Γ = [Γa Γu]`, `Λ = [Λa Λu]` (m × n), `q̇^r = Γ q̇^d − Λ e`.
//! With `q̈ = M⁻¹ (E u + e0 − φ)`, `ṡ = f + g u − q̈^r + h̄` where
//! `f = Γ M⁻¹ (e0 − φ)` and `g = Γ M⁻¹ E`. This is (4.10) without the
//! partition algebra: the rows of `M⁻¹` are exactly the thesis's
//! `D_a`, `D_u` and `φ̄_a`, `φ̄_u` (whose printed `D_a⁻¹` in `φ̄_a` must
//! read `D_a`; docs/control.md). The law (4.11):
//!
//! `u = g⁻¹ [−f + q̈^r − Φ s − (h_M + η) sgn(s)]`,
//!
//! with `sgn` the sign function or, with a boundary layer `ε > 0`, the
//! saturation `sat(s/ε)` that removes chattering at the price of a
//! bounded `|s| ≤ ε`-neighbourhood.

use cranetwin_dynamics::{CraneModel, Plant};
use nalgebra::{DMatrix, DVector};

use crate::controller::{switching, ControlError, Controller, Measurement, Setpoint};
use crate::nominal::{nominal_terms, sv_to_dv};

/// Gains of the 1-SMC (4.11).
#[derive(Debug, Clone, PartialEq)]
pub struct SlidingModeGains {
    /// Γ = [Γa Γu], m × n.
    pub gamma: DMatrix<f64>,
    /// Λ = [Λa Λu], m × n.
    pub lambda: DMatrix<f64>,
    /// Φ, m × m, positive definite (usually diagonal).
    pub phi: DMatrix<f64>,
    /// h_M: bound of the lumped uncertainty.
    pub uncertainty_bound: f64,
    /// η > 0.
    pub eta: f64,
    /// ε: boundary-layer width (0: the sign function).
    pub boundary_layer: f64,
}

/// The 1-SMC of Sec. 4.3 on a nominal model of the plant.
pub struct SlidingMode<M, const N: usize> {
    model: Plant<M, N>,
    gains: SlidingModeGains,
    use_vessel: bool,
    signals: Vec<f64>,
}

impl<M: CraneModel<N>, const N: usize> SlidingMode<M, N> {
    pub fn new(model: Plant<M, N>, gains: SlidingModeGains, use_vessel: bool) -> Self {
        let m = M::ACTUATORS.len();
        Self {
            model,
            gains,
            use_vessel,
            signals: vec![0.0; m],
        }
    }

    /// The sliding function at a measurement.
    pub fn sliding_variable(&self, m: &Measurement<N>, r: &Setpoint<N>) -> DVector<f64> {
        let e = sv_to_dv(&(m.q - r.q));
        let ed = sv_to_dv(&(m.qd - r.qd));
        &self.gains.gamma * ed + &self.gains.lambda * e
    }
}

impl<M: CraneModel<N>, const N: usize> Controller<N> for SlidingMode<M, N> {
    fn kind(&self) -> &'static str {
        "smc"
    }

    fn control(
        &mut self,
        m: &Measurement<N>,
        r: &Setpoint<N>,
        u: &mut [f64],
    ) -> Result<(), ControlError> {
        let nt = nominal_terms(&self.model, m, self.use_vessel)?;
        let g_ = &self.gains;
        let chol = nalgebra::Cholesky::new(nt.mass_matrix.clone())
            .ok_or(ControlError::SingularInputGain { t: m.t })?;
        let minv_e = chol.solve(&nt.input_map);
        let minv_drift = chol.solve(&(&nt.input_offset - &nt.phi));
        let f = &g_.gamma * minv_drift;
        let g = &g_.gamma * minv_e;
        let e = sv_to_dv(&(m.q - r.q));
        let ed = sv_to_dv(&(m.qd - r.qd));
        // q̈^r = Γ q̈^d − Λ ė.
        let qr_dd = &g_.gamma * sv_to_dv(&r.qdd) - &g_.lambda * &ed;
        let s = &g_.gamma * &ed + &g_.lambda * &e;
        let k = g_.uncertainty_bound + g_.eta;
        let switching = s.map(|si| k * switching(si, g_.boundary_layer));
        let rhs = -f + qr_dd - &g_.phi * &s - switching;
        let lu = g.lu();
        let v = lu
            .solve(&rhs)
            .ok_or(ControlError::SingularInputGain { t: m.t })?;
        for (ui, vi) in u.iter_mut().zip(v.iter()) {
            *ui = *vi;
        }
        self.signals.clear();
        self.signals.extend(s.iter());
        Ok(())
    }

    fn signal_names(&self) -> Vec<String> {
        (0..M::ACTUATORS.len())
            .map(|i| format!("s{}", i + 1))
            .collect()
    }

    fn signals(&self) -> &[f64] {
        &self.signals
    }
}
