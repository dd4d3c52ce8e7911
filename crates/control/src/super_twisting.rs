//! Second-order sliding modes, Sec. 4.5: the super-twisting controller
//! (4.33), the second-order sliding-mode velocity observer (4.43) and the
//! observer-based 2-SMC (4.45).
//!
//! Controller, per actuator `j`: `u_j = v_j − ρ_j |s_j|^½ sign s_j`,
//! `v̇_j = −μ_j sign s_j`, on the sliding function (4.34)
//! `s = Γ ė + Λ e`. With the observer, `ŝ = Γ ê2 + Λ e1` uses the
//! estimated velocity (4.44).
//!
//! Observer (4.43), per coordinate `i`, from the measured positions only:
//! `x̂̇1 = x̂2 + γ_i |x1 − x̂1|^½ sign(x1 − x̂1)`,
//! `x̂̇2 = f(x1, x̂2, τ) + κ_i sign(x1 − x̂1)` with the nominal dynamics
//! `f = −M̂⁻¹ (Ĉ x̂2 + D̂ x̂2 + P̂(x̂2) + Ĝ − τ)` of (4.39). The printed
//! (4.43) drops `P̂` that (4.39) includes; we keep (4.39)'s `f` (set the
//! nominal Coulomb levels to zero for the printed form). Gains by [84]:
//! `γ = 1.5 √Ψ_M`, `κ = 1.1 Ψ_M`. The observer's model stands on a still
//! base (the thesis applies it to the laboratory crane). Both the integrator state `v` and the
//! observer are advanced by explicit Euler in `substeps` steps of the
//! controller's sample period — a sampled implementation of the
//! continuous laws.

use cranetwin_dynamics::plant::vessel_arrays;
use cranetwin_dynamics::{CraneModel, Plant, VesselState};
use nalgebra::{DMatrix, DVector, SVector};

use crate::controller::{switching, ControlError, Controller, Measurement, Setpoint};

fn sign(x: f64) -> f64 {
    switching(x, 0.0)
}

/// Gains of the second-order sliding-mode velocity observer (4.43).
#[derive(Debug, Clone, PartialEq)]
pub struct ObserverGains {
    /// γ_i, one per coordinate.
    pub gamma: Vec<f64>,
    /// κ_i, one per coordinate.
    pub kappa: Vec<f64>,
}

impl ObserverGains {
    /// `γ = 1.5 √Ψ_M`, `κ = 1.1 Ψ_M` for every coordinate ([84]).
    pub fn from_bound(n: usize, psi_m: f64) -> Self {
        Self {
            gamma: vec![1.5 * psi_m.sqrt(); n],
            kappa: vec![1.1 * psi_m; n],
        }
    }
}

/// The velocity observer (4.43) on a nominal model.
pub struct VelocityObserver<M, const N: usize> {
    model: Plant<M, N>,
    gains: ObserverGains,
    x1: SVector<f64, N>,
    x2: SVector<f64, N>,
    last_t: Option<f64>,
    substeps: usize,
}

impl<M: CraneModel<N>, const N: usize> VelocityObserver<M, N> {
    /// Starts from the estimates `x1_0`, `x2_0` (which may be wrong).
    pub fn new(
        model: Plant<M, N>,
        gains: ObserverGains,
        x1_0: SVector<f64, N>,
        x2_0: SVector<f64, N>,
        substeps: usize,
    ) -> Self {
        Self {
            model,
            gains,
            x1: x1_0,
            x2: x2_0,
            last_t: None,
            substeps: substeps.max(1),
        }
    }

    /// The current estimates `(x̂1, x̂2)`.
    pub fn estimates(&self) -> (SVector<f64, N>, SVector<f64, N>) {
        (self.x1, self.x2)
    }

    /// Advances the observer to the measurement's time with the actuator
    /// input `u` held since the last update, and returns `x̂2`.
    pub fn update(
        &mut self,
        m: &Measurement<N>,
        u: &[f64],
    ) -> Result<SVector<f64, N>, ControlError> {
        let dt_total = match self.last_t {
            None => 0.0,
            Some(t0) => (m.t - t0).max(0.0),
        };
        self.last_t = Some(m.t);
        let h = dt_total / self.substeps as f64;
        let still = vessel_arrays(&VesselState::STILL);
        let tau = self.model.generalized_input(&m.q, &still[0], u);
        for _ in 0..self.substeps {
            if h == 0.0 {
                break;
            }
            let terms = self.model.inertial_terms(&m.q, &self.x2, &still);
            let friction = self.model.friction_force(&self.x2, true);
            let rhs = tau - terms.bias - friction;
            let acc = cranetwin_dynamics::plant::solve_spd(&terms.mass_matrix, &rhs)
                .ok_or(ControlError::SingularInputGain { t: m.t })?;
            let err = m.q - self.x1;
            for i in 0..N {
                let w1 = self.gains.gamma[i] * err[i].abs().sqrt() * sign(err[i]);
                let w2 = self.gains.kappa[i] * sign(err[i]);
                self.x1[i] += h * (self.x2[i] + w1);
                self.x2[i] += h * (acc[i] + w2);
            }
        }
        if !self.x2.iter().all(|v| v.is_finite()) {
            return Err(ControlError::NonFinite {
                t: m.t,
                quantity: "velocity estimate",
            });
        }
        Ok(self.x2)
    }

    pub fn reset(&mut self, x1: SVector<f64, N>, x2: SVector<f64, N>) {
        self.x1 = x1;
        self.x2 = x2;
        self.last_t = None;
    }
}

/// Gains of the super-twisting law (4.33) / (4.45).
#[derive(Debug, Clone, PartialEq)]
pub struct SuperTwistingGains {
    /// Γ = [Γa Γu], m × n.
    pub gamma: DMatrix<f64>,
    /// Λ = [Λa Λu], m × n.
    pub lambda: DMatrix<f64>,
    /// ρ_j, one per actuator.
    pub rho: Vec<f64>,
    /// μ_j, one per actuator.
    pub mu: Vec<f64>,
}

/// The super-twisting controller, on measured velocities (4.33) or on the
/// observer's estimates (4.45).
pub struct SuperTwisting<M, const N: usize> {
    gains: SuperTwistingGains,
    observer: Option<VelocityObserver<M, N>>,
    v: Vec<f64>,
    last_t: Option<f64>,
    last_u: Vec<f64>,
    signals: Vec<f64>,
}

impl<M: CraneModel<N>, const N: usize> SuperTwisting<M, N> {
    /// On measured velocities (4.33).
    pub fn new(gains: SuperTwistingGains) -> Self {
        Self::build(gains, None)
    }

    /// On the observer's velocity estimates (4.45).
    pub fn with_observer(gains: SuperTwistingGains, observer: VelocityObserver<M, N>) -> Self {
        Self::build(gains, Some(observer))
    }

    fn build(gains: SuperTwistingGains, observer: Option<VelocityObserver<M, N>>) -> Self {
        let m = gains.rho.len();
        let extra = if observer.is_some() { N } else { 0 };
        Self {
            gains,
            observer,
            v: vec![0.0; m],
            last_t: None,
            last_u: vec![0.0; m],
            signals: vec![0.0; 2 * m + extra],
        }
    }

    pub fn observer(&self) -> Option<&VelocityObserver<M, N>> {
        self.observer.as_ref()
    }
}

impl<M: CraneModel<N>, const N: usize> Controller<N> for SuperTwisting<M, N> {
    fn kind(&self) -> &'static str {
        if self.observer.is_some() {
            "observer_super_twisting"
        } else {
            "super_twisting"
        }
    }

    fn control(
        &mut self,
        m: &Measurement<N>,
        r: &Setpoint<N>,
        u: &mut [f64],
    ) -> Result<(), ControlError> {
        let inputs = self.gains.rho.len();
        let qd = match self.observer.as_mut() {
            // The input applied since the last sample.
            Some(obs) => obs.update(m, &self.last_u)?,
            None => m.qd,
        };
        let e = DVector::from_fn(N, |i, _| m.q[i] - r.q[i]);
        let ed = DVector::from_fn(N, |i, _| qd[i] - r.qd[i]);
        let s = &self.gains.gamma * ed + &self.gains.lambda * e;
        let dt = self.last_t.map_or(0.0, |t0| (m.t - t0).max(0.0));
        self.last_t = Some(m.t);
        for j in 0..inputs {
            self.v[j] -= self.gains.mu[j] * sign(s[j]) * dt;
            u[j] = self.v[j] - self.gains.rho[j] * s[j].abs().sqrt() * sign(s[j]);
            if !u[j].is_finite() {
                return Err(ControlError::NonFinite {
                    t: m.t,
                    quantity: "super-twisting input",
                });
            }
        }
        self.last_u.copy_from_slice(&u[..inputs]);
        self.signals.clear();
        self.signals.extend(s.iter());
        self.signals.extend(self.v.iter());
        if self.observer.is_some() {
            self.signals.extend(qd.iter());
        }
        Ok(())
    }

    fn signal_names(&self) -> Vec<String> {
        let m = self.gains.rho.len();
        let mut names: Vec<String> = (1..=m).map(|j| format!("s{j}")).collect();
        names.extend((1..=m).map(|j| format!("v{j}")));
        if self.observer.is_some() {
            names.extend(
                M::COORDINATES
                    .iter()
                    .map(|c| format!("estimated_{}_dot", c.name)),
            );
        }
        names
    }

    fn signals(&self) -> &[f64] {
        &self.signals
    }

    fn reset(&mut self) {
        self.v.iter_mut().for_each(|v| *v = 0.0);
        self.last_u.iter_mut().for_each(|v| *v = 0.0);
        self.last_t = None;
    }
}
