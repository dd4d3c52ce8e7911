//! Second-order sliding-mode control for the 3-D offshore cranes, Sec. 6.2.
//!
//! Feedback linearisation (6.4) makes the actuated coordinates double
//! integrators, `q̈_a = u` (6.5). Here it is computed without the
//! partition algebra: with `q̈ = M⁻¹ (E τ + e0 − φ − f_fr)` and `S_a` the
//! actuated rows, `τ = (S_a M⁻¹ E)⁻¹ (u − S_a M⁻¹ (e0 − φ − f_fr))` — the
//! same as (6.4) when `E = [I; 0]`, and also right for input maps that act
//! on unactuated rows (the auxiliary rope of the 3-D gantry). Then
//! `q̈_u = C u + …` with `C = S_u M⁻¹ E (S_a M⁻¹ E)⁻¹` (`= −M_uu⁻¹ M_auᵀ`).
//!
//! Sliding vector (6.6)/(6.20): `s = Γ ė + Λ e`, `Γ = [Γ_a Γ_u]`
//! (`Γ_a = I` in the thesis), `e = q − q^d` on the actuated coordinates
//! and, for the sway, either the model's swing angles or — as Sec. 6.3.2
//! writes — the ground-frame sways `δ1`, `δ2` of (3.18). **Print:** (6.6)
//! writes `λ_a q_a`, while (6.20) and the stated aim `q_a → q_a^d` need
//! `λ_a (q_a − q_a^d)`; the error is used.
//!
//! `s̈ = G(q) u̇ + ξ` with `G = Γ_a + Γ_u C` (6.7) (for ground-frame sway,
//! `Γ_u (J_a + J_u C)` with `J = ∂δ/∂q`). The auxiliary double integrator
//! `ẅ = v` (6.10), `σ = s − w` (6.11), is driven by
//! `v = (2Ψ_M + η) sign(σ − σ_M/2)` (6.18) and the physical control
//! integrates `u̇ = G⁻¹ (−λ_w ẇ − (Ξ_M + η) sign(s_w))`, `s_w = ẇ + λ_w w`
//! (6.15), (6.17): `u` — hence the force — is continuous.
//!
//! **σ_M.** (6.18) is Bartolini's sub-optimal algorithm [11], in which
//! `σ_M` is the most recent extremal value of `σ`, updated at every
//! extremum; with a constant `σ_M` (the thesis lists `σ_M = 10`) `σ`
//! oscillates about `σ_M/2` without converging. Both are implemented
//! ([`SigmaM`]); the extremal form is the default, the constant one is a
//! scenario variant. Extrema are detected from sign changes of the
//! difference of `σ` between integration substeps.
//!
//! The internal states `u`, `w`, `ẇ` are advanced by explicit Euler in
//! `substeps` per sample with the measured `s` held.

pub mod surface;

use cranetwin_dynamics::{CraneModel, Plant};
use nalgebra::{DMatrix, DVector, Matrix4, SMatrix, SVector};

use crate::controller::{
    switching, ControlError, Controller, DesignReport, Measurement, Setpoint, SharedTerms,
};
use crate::nominal::{nominal_terms_and_ground_sway, nominal_terms_static, StaticNominalTerms};

/// How `σ_M` of (6.18) is chosen.
#[derive(Debug, Clone, PartialEq)]
pub enum SigmaM {
    /// The last extremal value of `σ` (sub-optimal algorithm), starting
    /// from these values.
    Extremal(DVector<f64>),
    /// Constant values.
    Fixed(DVector<f64>),
}

/// In which frame the sliding vector sees the sway.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SwayFrame {
    /// The model's own swing coordinates.
    Model,
    /// The ground-frame sways `δ1`, `δ2` of (3.18), unactuated
    /// coordinate `j` ↔ `δ_{j+1}` (at most two unactuated coordinates).
    Ground,
}

/// Gains of the 2-SMC (6.17)-(6.18).
#[derive(Debug, Clone, PartialEq)]
pub struct SecondOrderGains {
    /// Γ = [Γ_a Γ_u], m × n; Γ_a nonsingular.
    pub gamma: DMatrix<f64>,
    /// Λ = [Λ_a Λ_u], m × n.
    pub lambda: DMatrix<f64>,
    /// λ_w per sliding variable.
    pub lambda_w: DVector<f64>,
    /// Ξ_M: bound of `ξ`.
    pub xi_m: DVector<f64>,
    /// Ψ_M: bound of `s̈` (6.19).
    pub psi_m: DVector<f64>,
    pub eta: DVector<f64>,
    pub sigma_m: SigmaM,
    pub sway: SwayFrame,
    /// Boundary layer of `sign(s_w)` (0: the sign function).
    pub boundary_layer: f64,
    /// Euler substeps of the internal states per sample.
    pub substeps: usize,
}

/// The 2-SMC of Sec. 6.2 on a nominal model.
pub struct SecondOrderSlidingMode<M, const N: usize> {
    model: Plant<M, N>,
    gains: SecondOrderGains,
    /// `u` (the commanded q̈_a), `w`, `ẇ`, σ_M, previous σ and its
    /// direction of change.
    u: DVector<f64>,
    w: DVector<f64>,
    w_dot: DVector<f64>,
    sigma_m: DVector<f64>,
    sigma_prev: DVector<f64>,
    sigma_dir: Vec<f64>,
    /// State of the substeps between samples: σ, s_w, the bracket of (6.17).
    sigma: DVector<f64>,
    s_w: DVector<f64>,
    rhs: DVector<f64>,
    last_t: Option<f64>,
    signals: Vec<f64>,
    report: DesignReport,
    /// Indices of the actuated and unactuated coordinates.
    act: Vec<usize>,
    una: Vec<usize>,
    /// The nominal `M`, `h` of the last sample.
    shared: Option<SharedTerms<N>>,
    /// The gains as the sample reads them (see [`Lanes`]).
    lanes: Lanes<N>,
}

/// Γ, Λ and the per-input gains on fixed-size arrays (zero past the `m`
/// inputs), read at every sample and substep without the bounds-checked
/// indexing of the dynamic matrices; `Ξ_M + η` and `2Ψ_M + η` summed once,
/// the same sums the substeps made, so the control is bit for bit the
/// same.
#[derive(Debug, Clone)]
struct Lanes<const N: usize> {
    gamma: [[f64; N]; MAXA],
    lambda: [[f64; N]; MAXA],
    lambda_w: [f64; MAXA],
    /// `Ξ_M + η` of (6.17).
    xi_eta: [f64; MAXA],
    /// `2Ψ_M + η` of (6.18).
    psi_eta: [f64; MAXA],
}

impl<const N: usize> Lanes<N> {
    fn of(g: &SecondOrderGains) -> Self {
        let m = g.lambda_w.len();
        let mut l = Lanes {
            gamma: [[0.0; N]; MAXA],
            lambda: [[0.0; N]; MAXA],
            lambda_w: [0.0; MAXA],
            xi_eta: [0.0; MAXA],
            psi_eta: [0.0; MAXA],
        };
        for i in 0..m {
            for n in 0..N {
                l.gamma[i][n] = g.gamma[(i, n)];
                l.lambda[i][n] = g.lambda[(i, n)];
            }
            l.lambda_w[i] = g.lambda_w[i];
            l.xi_eta[i] = g.xi_m[i] + g.eta[i];
            l.psi_eta[i] = 2.0 * g.psi_m[i] + g.eta[i];
        }
        l
    }
}

/// `if c { a } else { b }` by bit masks, so that it stays branch-free
/// (a data-dependent branch on a chattering σ is mispredicted often).
fn select(c: bool, a: f64, b: f64) -> f64 {
    let mask = u64::from(c).wrapping_neg();
    f64::from_bits((a.to_bits() & mask) | (b.to_bits() & !mask))
}

/// At most this many actuators (the substeps and the sliding vector run on
/// arrays of this size).
const MAXA: usize = 4;

fn unactuated<M: CraneModel<N>, const N: usize>() -> Vec<usize> {
    (0..N).filter(|i| !M::COORDINATES[*i].actuated).collect()
}

fn actuated<M: CraneModel<N>, const N: usize>() -> Vec<usize> {
    (0..N).filter(|i| M::COORDINATES[*i].actuated).collect()
}

impl<M: CraneModel<N>, const N: usize> SecondOrderSlidingMode<M, N> {
    /// Fails (with the reason) on gains of the wrong shape.
    pub fn new(model: Plant<M, N>, gains: SecondOrderGains) -> Result<Self, String> {
        let m = M::ACTUATORS.len();
        if actuated::<M, N>().len() != m {
            return Err(format!(
                "the 2-SMC needs one actuator per actuated coordinate ({} vs {m})",
                actuated::<M, N>().len()
            ));
        }
        for (what, mat) in [("gamma", &gains.gamma), ("lambda", &gains.lambda)] {
            if mat.shape() != (m, N) {
                return Err(format!("{what}: expected {m}×{N}"));
            }
        }
        for (what, v) in [
            ("lambda_w", &gains.lambda_w),
            ("xi_m", &gains.xi_m),
            ("psi_m", &gains.psi_m),
            ("eta", &gains.eta),
        ] {
            if v.len() != m || v.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
                return Err(format!("{what}: expected {m} non-negative values"));
            }
        }
        let sm = match &gains.sigma_m {
            SigmaM::Extremal(v) | SigmaM::Fixed(v) => v,
        };
        if sm.len() != m || sm.iter().any(|x| !x.is_finite()) {
            return Err(format!("sigma_m: expected {m} finite values"));
        }
        if gains.sway == SwayFrame::Ground && unactuated::<M, N>().len() > 2 {
            return Err("ground-frame sway: at most two unactuated coordinates".into());
        }
        if m > MAXA {
            return Err(format!("the 2-SMC takes at most {MAXA} actuators"));
        }
        if gains.substeps == 0 {
            return Err("substeps: at least 1".into());
        }
        if !(gains.boundary_layer.is_finite() && gains.boundary_layer >= 0.0) {
            return Err("boundary_layer: must be non-negative".into());
        }
        let sigma_m = sm.clone();
        let lanes = Lanes::of(&gains);
        Ok(Self {
            model,
            lanes,
            gains,
            u: DVector::zeros(m),
            w: DVector::zeros(m),
            w_dot: DVector::zeros(m),
            sigma_m,
            sigma_prev: DVector::zeros(m),
            sigma_dir: vec![0.0; m],
            sigma: DVector::zeros(m),
            s_w: DVector::zeros(m),
            rhs: DVector::zeros(m),
            last_t: None,
            signals: vec![0.0; 4 * m],
            report: DesignReport::default(),
            act: actuated::<M, N>(),
            una: unactuated::<M, N>(),
            shared: None,
        })
    }

    /// Attaches what the surface analysis or design found (returned by
    /// [`Controller::design`]).
    pub fn with_report(mut self, report: DesignReport) -> Self {
        self.report = report;
        self
    }
}

impl<M: CraneModel<N>, const N: usize> Controller<N> for SecondOrderSlidingMode<M, N> {
    fn kind(&self) -> &'static str {
        "smc2"
    }

    fn control(
        &mut self,
        m: &Measurement<N>,
        r: &Setpoint<N>,
        out: &mut [f64],
    ) -> Result<(), ControlError> {
        let g_ = &self.gains;
        let ma = M::ACTUATORS.len();
        let (act, una) = (&self.act, &self.una);
        // Everything below runs on fixed-size matrices: no allocation per
        // sample. Input-sized blocks are padded to 4 × 4 (identity on the
        // unused diagonal, so inverses keep the used block exact; nalgebra
        // inverts a 4 × 4 in closed form).
        // With ground-frame sway, δ, δ̇ and ∂δ/∂q come exactly (forward-mode
        // AD) from the same kinematics passes as M and h.
        let (
            StaticNominalTerms {
                terms,
                input_map: e_map,
                input_offset: e0,
                ..
            },
            sway,
        ) = if g_.sway == SwayFrame::Ground {
            let (t, s) = nominal_terms_and_ground_sway(&self.model, m, true)?;
            (t, Some(s))
        } else {
            (nominal_terms_static(&self.model, m, true)?, None)
        };
        self.shared = Some(SharedTerms {
            t: m.t,
            q: m.q,
            qd: m.qd,
            vessel: m.vessel,
            terms,
        });
        let fr = self.model.friction_force(&m.qd, true);
        let chol = nalgebra::Cholesky::new(terms.mass_matrix)
            .ok_or(ControlError::SingularInputGain { t: m.t })?;
        let mut minv_e: SMatrix<f64, N, N> = chol.solve(&e_map);
        for c in ma..N {
            minv_e.column_mut(c).fill(0.0);
        }
        let drift: SVector<f64, N> = chol.solve(&(e0 - terms.bias - fr));
        let mut g_in = Matrix4::<f64>::identity();
        for (r, &i) in act.iter().enumerate() {
            for c in 0..ma {
                g_in[(r, c)] = minv_e[(i, c)];
            }
        }
        let g_in_inv = g_in
            .try_inverse()
            .ok_or(ControlError::SingularInputGain { t: m.t })?;
        // q̈ = minv_e τ + drift, τ = G_in⁻¹ (u − drift_a) ⇒ q̈ = (minv_e G_in⁻¹) u + …
        // (N × m in the first m columns; actuated rows = I).
        let mut c_full = SMatrix::<f64, N, N>::zeros();
        for i in 0..N {
            for j in 0..ma {
                let mut v = 0.0;
                for k in 0..ma {
                    v += minv_e[(i, k)] * g_in_inv[(k, j)];
                }
                c_full[(i, j)] = v;
            }
        }

        let mut e = m.q - r.q;
        let mut ed = m.qd - r.qd;
        let mut qdd_per_u = c_full;
        if let Some(sway) = &sway {
            for (k, &i) in una.iter().enumerate() {
                e[i] = sway.delta[k];
                ed[i] = sway.rate[k];
                for c in 0..ma {
                    let mut v = 0.0;
                    for n in 0..N {
                        v += sway.jacobian[(k, n)] * c_full[(n, c)];
                    }
                    qdd_per_u[(i, c)] = v;
                }
            }
        }
        let lanes = &self.lanes;
        let mut s = [0.0; MAXA];
        for (i, si) in s.iter_mut().enumerate().take(ma) {
            let mut v = 0.0;
            for n in 0..N {
                v += lanes.gamma[i][n] * ed[n] + lanes.lambda[i][n] * e[n];
            }
            *si = v;
        }
        if !s.iter().all(|v| v.is_finite()) {
            return Err(ControlError::NonFinite {
                t: m.t,
                quantity: "sliding variable",
            });
        }
        // G = Γ q̈/u (m × m), padded to 4 × 4.
        let mut gmat = Matrix4::<f64>::identity();
        for i in 0..ma {
            for c in 0..ma {
                let mut v = 0.0;
                for n in 0..N {
                    v += lanes.gamma[i][n] * qdd_per_u[(n, c)];
                }
                gmat[(i, c)] = v;
            }
        }
        let g_inv = gmat
            .try_inverse()
            .ok_or(ControlError::SingularInputGain { t: m.t })?;

        let dt_sample = match self.last_t {
            None => {
                self.w.as_mut_slice().copy_from_slice(&s[..ma]);
                self.w_dot.fill(0.0);
                self.u.fill(0.0);
                self.sigma_prev.fill(0.0);
                self.sigma_dir.iter_mut().for_each(|d| *d = 0.0);
                0.0
            }
            Some(t0) => (m.t - t0).max(0.0),
        };
        self.last_t = Some(m.t);
        let h = dt_sample / g_.substeps as f64;
        let extremal = matches!(g_.sigma_m, SigmaM::Extremal(_));
        for (i, si) in s.iter().enumerate().take(ma) {
            self.sigma[i] = si - self.w[i];
            self.s_w[i] = self.w_dot[i] + lanes.lambda_w[i] * self.w[i];
        }
        if h > 0.0 {
            // The substeps on stack arrays: `substeps` (20 in the thesis
            // scenarios) passes per sample, each a few flops per input; the
            // dynamic-size vector operations cost more than the arithmetic.
            // G⁻¹ as plain arrays: the substep loop below indexes it
            // 20 × m² times per sample.
            let mut gi = [[0.0; MAXA]; MAXA];
            for (i, row) in gi.iter_mut().enumerate().take(ma) {
                for (j, g) in row.iter_mut().enumerate().take(ma) {
                    *g = g_inv[(i, j)];
                }
            }
            let load = |v: &DVector<f64>| {
                let mut a = [0.0; MAXA];
                a[..ma].copy_from_slice(v.as_slice());
                a
            };
            let (mut w, mut w_dot, mut u) = (load(&self.w), load(&self.w_dot), load(&self.u));
            let (mut sig, mut sig_m, mut sig_prev) = (
                load(&self.sigma),
                load(&self.sigma_m),
                load(&self.sigma_prev),
            );
            let mut s_w = load(&self.s_w);
            let mut sig_dir = [0.0; MAXA];
            sig_dir[..ma].copy_from_slice(&self.sigma_dir);
            let mut rhs = [0.0; MAXA];
            for _ in 0..g_.substeps {
                for i in 0..ma {
                    // σ chatters once sliding: the extremum test and the
                    // direction's update are selects, not branches.
                    let sigma = s[i] - w[i];
                    let diff = sigma - sig_prev[i];
                    let dir = diff.signum();
                    let moved = diff != 0.0;
                    let turned = extremal & moved & (sig_dir[i] != 0.0) & (dir != sig_dir[i]);
                    sig_m[i] = select(turned, sig_prev[i], sig_m[i]);
                    sig_dir[i] = select(moved, dir, sig_dir[i]);
                    sig[i] = sigma;
                    sig_prev[i] = sigma;
                    s_w[i] = w_dot[i] + lanes.lambda_w[i] * w[i];
                    rhs[i] = -lanes.lambda_w[i] * w_dot[i]
                        - lanes.xi_eta[i] * switching(s_w[i], g_.boundary_layer);
                }
                for i in 0..ma {
                    // u̇ = G⁻¹ rhs, summed in the order of a matrix-vector
                    // product, then u += h u̇.
                    let mut du = 0.0;
                    for (j, r) in rhs.iter().enumerate().take(ma) {
                        du += gi[i][j] * r;
                    }
                    u[i] += h * du;
                }
                for i in 0..ma {
                    let v = lanes.psi_eta[i] * switching(sig[i] - 0.5 * sig_m[i], 0.0);
                    w[i] += h * w_dot[i];
                    w_dot[i] += h * v;
                }
            }
            let store =
                |v: &mut DVector<f64>, a: &[f64; MAXA]| v.as_mut_slice().copy_from_slice(&a[..ma]);
            store(&mut self.w, &w);
            store(&mut self.w_dot, &w_dot);
            store(&mut self.u, &u);
            store(&mut self.sigma, &sig);
            store(&mut self.sigma_m, &sig_m);
            store(&mut self.sigma_prev, &sig_prev);
            store(&mut self.s_w, &s_w);
            store(&mut self.rhs, &rhs);
            self.sigma_dir.copy_from_slice(&sig_dir[..ma]);
        }
        for (i, o) in out.iter_mut().enumerate().take(ma) {
            let mut v = 0.0;
            for (k, &a) in act.iter().enumerate() {
                v += g_in_inv[(i, k)] * (self.u[k] - drift[a]);
            }
            *o = v;
        }
        if !out.iter().all(|v| v.is_finite()) {
            return Err(ControlError::NonFinite {
                t: m.t,
                quantity: "control",
            });
        }
        self.signals[..ma].copy_from_slice(&s[..ma]);
        self.signals[ma..2 * ma].copy_from_slice(self.sigma.as_slice());
        self.signals[2 * ma..3 * ma].copy_from_slice(self.s_w.as_slice());
        self.signals[3 * ma..].copy_from_slice(self.u.as_slice());
        Ok(())
    }

    fn signal_names(&self) -> Vec<String> {
        let m = M::ACTUATORS.len();
        let names = ["s", "sigma", "s_w", "u_aux"];
        names
            .iter()
            .flat_map(|n| (1..=m).map(move |i| format!("{n}{i}")))
            .collect()
    }

    fn signals(&self) -> &[f64] {
        &self.signals
    }

    fn reset(&mut self) {
        self.last_t = None;
        let (SigmaM::Extremal(v) | SigmaM::Fixed(v)) = &self.gains.sigma_m;
        self.sigma_m.copy_from(v);
    }

    fn inertial_terms(&self) -> Option<&SharedTerms<N>> {
        self.shared.as_ref()
    }

    fn design(&self) -> Option<&DesignReport> {
        (!self.report.scalars.is_empty() || !self.report.matrices.is_empty())
            .then_some(&self.report)
    }
}
