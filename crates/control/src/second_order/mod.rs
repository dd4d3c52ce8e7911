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

use cranetwin_dynamics::plant::GroundSwayJets;
use cranetwin_dynamics::{CraneModel, Plant};
use nalgebra::{DMatrix, DVector, Matrix4, SMatrix, SVector};

use crate::controller::{
    switching, ControlError, Controller, DesignReport, Measurement, Setpoint, SharedTerms,
};
use crate::nominal::{
    nominal_terms_and_ground_sway, nominal_terms_given, nominal_terms_static, GivenPass,
    StaticNominalTerms,
};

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
    /// direction of change, σ and s_w: on lanes, where the substeps
    /// advance them.
    internal: Substeps,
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

/// At most this many actuators (the substeps and the sliding vector run on
/// arrays of this size).
const MAXA: usize = 4;

/// The internal states of (6.15)-(6.18) on [`MAXA`] lanes, one per input,
/// which the substeps between samples advance.
///
/// Every lane is computed, the unused ones (past the `m` inputs) on zeros:
/// their gains and `G⁻¹` entries are zero, so they stay zero and add
/// nothing to the used lanes, which see the same operations in the same
/// order as a loop over the `m` inputs would make. Written over whole
/// lanes, each line below is one 4-wide vector operation (the substeps
/// were about 12 % of a 2-SMC twin's instructions when they looped over
/// the inputs one at a time).
#[derive(Debug, Clone, Copy)]
struct Substeps {
    w: [f64; MAXA],
    w_dot: [f64; MAXA],
    u: [f64; MAXA],
    sigma: [f64; MAXA],
    sigma_m: [f64; MAXA],
    sigma_prev: [f64; MAXA],
    sigma_dir: [f64; MAXA],
    s_w: [f64; MAXA],
    /// The bracket of (6.17) at the last substep.
    rhs: [f64; MAXA],
}

impl Substeps {
    const ZERO: Substeps = Substeps {
        w: [0.0; MAXA],
        w_dot: [0.0; MAXA],
        u: [0.0; MAXA],
        sigma: [0.0; MAXA],
        sigma_m: [0.0; MAXA],
        sigma_prev: [0.0; MAXA],
        sigma_dir: [0.0; MAXA],
        s_w: [0.0; MAXA],
        rhs: [0.0; MAXA],
    };

    /// `n` explicit Euler substeps of length `h` with the measured
    /// sliding vector `s` held; `g_inv_cols[j][i]` is `G⁻¹[i][j]`.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn run<const N: usize>(
        &mut self,
        s: &[f64; MAXA],
        g_inv_cols: &[[f64; MAXA]; MAXA],
        lanes: &Lanes<N>,
        h: f64,
        n: usize,
        extremal: bool,
        boundary_layer: f64,
    ) {
        let lw = lanes.lambda_w;
        let neg_lw = lw.map(|x| -x);
        let (xi_eta, psi_eta) = (lanes.xi_eta, lanes.psi_eta);
        // On a copy, so that the loop keeps the lanes in registers rather
        // than going through `self` (behind the controller) at every line.
        let mut st = *self;
        for _ in 0..n {
            // σ chatters once sliding: the extremum test and the
            // direction's update are selects, not branches.
            let sigma = zip(s, &st.w, |a, b| a - b);
            let diff = zip(&sigma, &st.sigma_prev, |a, b| a - b);
            let dir = diff.map(f64::signum);
            // Masks as all-ones or all-zero bit patterns, one per lane.
            let moved = diff.map(|d| mask(d != 0.0));
            let mut turned = [0u64; MAXA];
            for i in 0..MAXA {
                let dir_known = mask(st.sigma_dir[i] != 0.0);
                let dir_changed = mask(dir[i] != st.sigma_dir[i]);
                turned[i] = mask(extremal) & moved[i] & dir_known & dir_changed;
            }
            for i in 0..MAXA {
                st.sigma_m[i] = blend(turned[i], st.sigma_prev[i], st.sigma_m[i]);
                st.sigma_dir[i] = blend(moved[i], dir[i], st.sigma_dir[i]);
            }
            st.sigma = sigma;
            st.sigma_prev = sigma;
            let lw_w = zip(&lw, &st.w, |a, b| a * b);
            st.s_w = zip(&st.w_dot, &lw_w, |a, b| a + b);
            let damp = zip(&neg_lw, &st.w_dot, |a, b| a * b);
            let sw = st.s_w.map(|x| switching(x, boundary_layer));
            let push = zip(&xi_eta, &sw, |a, b| a * b);
            st.rhs = zip(&damp, &push, |a, b| a - b);
            // u̇ = G⁻¹ rhs, each lane summed over j in the order of a
            // matrix-vector product, then u += h u̇.
            let mut du = [0.0; MAXA];
            for (col, r) in g_inv_cols.iter().zip(st.rhs) {
                du = zip(&du, col, |d, c| d + c * r);
            }
            st.u = zip(&st.u, &du, |u, d| u + h * d);
            let half_m = st.sigma_m.map(|x| 0.5 * x);
            let arg = zip(&st.sigma, &half_m, |a, b| a - b);
            let v = zip(&psi_eta, &arg, |p, a| p * switching(a, 0.0));
            st.w = zip(&st.w, &st.w_dot, |w, wd| w + h * wd);
            st.w_dot = zip(&st.w_dot, &v, |wd, v| wd + h * v);
        }
        *self = st;
    }
}

/// All ones for `true`, all zeros for `false`.
#[inline(always)]
fn mask(c: bool) -> u64 {
    u64::from(c).wrapping_neg()
}

/// `a` where `mask` is all ones, `b` where it is all zeros.
#[inline(always)]
fn blend(mask: u64, a: f64, b: f64) -> f64 {
    f64::from_bits((a.to_bits() & mask) | (b.to_bits() & !mask))
}

/// `f` lane by lane.
#[inline(always)]
fn zip(a: &[f64; MAXA], b: &[f64; MAXA], f: impl Fn(f64, f64) -> f64) -> [f64; MAXA] {
    [f(a[0], b[0]), f(a[1], b[1]), f(a[2], b[2]), f(a[3], b[3])]
}

/// The first `m` values of `v` on the lanes, zeros after.
fn lane_of(v: &DVector<f64>) -> [f64; MAXA] {
    let mut a = [0.0; MAXA];
    a[..v.len()].copy_from_slice(v.as_slice());
    a
}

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
        let internal = Substeps {
            sigma_m: lane_of(sm),
            ..Substeps::ZERO
        };
        let lanes = Lanes::of(&gains);
        Ok(Self {
            model,
            lanes,
            gains,
            internal,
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

impl<M: CraneModel<N>, const N: usize> SecondOrderSlidingMode<M, N> {
    /// A sample from the nominal model's terms (and the ground-frame sway
    /// when the gains ask for it), however they were evaluated.
    fn control_from(
        &mut self,
        m: &Measurement<N>,
        r: &Setpoint<N>,
        out: &mut [f64],
        nominal: (StaticNominalTerms<N>, Option<GroundSwayJets<N>>),
    ) -> Result<(), ControlError> {
        let g_ = &self.gains;
        let ma = M::ACTUATORS.len();
        let (act, una) = (&self.act, &self.una);
        // Everything below runs on fixed-size matrices: no allocation per
        // sample. Input-sized blocks are padded to 4 × 4 (identity on the
        // unused diagonal, so inverses keep the used block exact; nalgebra
        // inverts a 4 × 4 in closed form).
        let (
            StaticNominalTerms {
                terms,
                input_map: e_map,
                input_offset: e0,
                ..
            },
            sway,
        ) = nominal;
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
                let st = &mut self.internal;
                st.w = s;
                st.w_dot = [0.0; MAXA];
                st.u = [0.0; MAXA];
                st.sigma_prev = [0.0; MAXA];
                st.sigma_dir = [0.0; MAXA];
                0.0
            }
            Some(t0) => (m.t - t0).max(0.0),
        };
        self.last_t = Some(m.t);
        let h = dt_sample / g_.substeps as f64;
        let extremal = matches!(g_.sigma_m, SigmaM::Extremal(_));
        let st = &mut self.internal;
        for (i, si) in s.iter().enumerate().take(ma) {
            st.sigma[i] = si - st.w[i];
            st.s_w[i] = st.w_dot[i] + lanes.lambda_w[i] * st.w[i];
        }
        if h > 0.0 {
            // G⁻¹ by columns, zero outside the m × m block.
            let mut g_inv_cols = [[0.0; MAXA]; MAXA];
            for (j, col) in g_inv_cols.iter_mut().enumerate().take(ma) {
                for (i, g) in col.iter_mut().enumerate().take(ma) {
                    *g = g_inv[(i, j)];
                }
            }
            st.run(
                &s,
                &g_inv_cols,
                lanes,
                h,
                g_.substeps,
                extremal,
                g_.boundary_layer,
            );
        }
        for (i, o) in out.iter_mut().enumerate().take(ma) {
            let mut v = 0.0;
            for (k, &a) in act.iter().enumerate() {
                v += g_in_inv[(i, k)] * (st.u[k] - drift[a]);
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
        let st = &self.internal;
        self.signals[ma..2 * ma].copy_from_slice(&st.sigma[..ma]);
        self.signals[2 * ma..3 * ma].copy_from_slice(&st.s_w[..ma]);
        self.signals[3 * ma..].copy_from_slice(&st.u[..ma]);
        Ok(())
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
        // With ground-frame sway, δ, δ̇ and ∂δ/∂q come exactly (forward-mode
        // AD) from the same kinematics passes as M and h.
        let nominal = if self.gains.sway == SwayFrame::Ground {
            let (t, s) = nominal_terms_and_ground_sway(&self.model, m, true)?;
            (t, Some(s))
        } else {
            (nominal_terms_static(&self.model, m, true)?, None)
        };
        self.control_from(m, r, out, nominal)
    }

    fn samples_terms_and_ground_sway(&self) -> bool {
        self.gains.sway == SwayFrame::Ground
    }

    fn control_given(
        &mut self,
        m: &Measurement<N>,
        r: &Setpoint<N>,
        out: &mut [f64],
        given: GivenPass<'_, N>,
    ) -> Result<(), ControlError> {
        if self.gains.sway != SwayFrame::Ground {
            return self.control(m, r, out);
        }
        let (t, s) = nominal_terms_given(&self.model, m, true, given)?;
        self.control_from(m, r, out, (t, Some(s)))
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
        self.internal.sigma_m = lane_of(v);
    }

    fn inertial_terms(&self) -> Option<&SharedTerms<N>> {
        self.shared.as_ref()
    }

    fn design(&self) -> Option<&DesignReport> {
        (!self.report.scalars.is_empty() || !self.report.matrices.is_empty())
            .then_some(&self.report)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The substeps as a loop over the `m` inputs, one at a time: the
    /// form [`Substeps::run`] replaced (before 2026-12-22), indexed by
    /// input as (6.15)-(6.18) are written.
    #[allow(clippy::needless_range_loop)]
    fn substeps_one_input_at_a_time(
        st: &mut Substeps,
        m: usize,
        s: &[f64; MAXA],
        g_inv_cols: &[[f64; MAXA]; MAXA],
        lanes: &Lanes<5>,
        h: f64,
        n: usize,
    ) {
        for _ in 0..n {
            for i in 0..m {
                let sigma = s[i] - st.w[i];
                let diff = sigma - st.sigma_prev[i];
                let dir = diff.signum();
                let moved = diff != 0.0;
                if moved && st.sigma_dir[i] != 0.0 && dir != st.sigma_dir[i] {
                    st.sigma_m[i] = st.sigma_prev[i];
                }
                if moved {
                    st.sigma_dir[i] = dir;
                }
                st.sigma[i] = sigma;
                st.sigma_prev[i] = sigma;
                st.s_w[i] = st.w_dot[i] + lanes.lambda_w[i] * st.w[i];
                st.rhs[i] =
                    -lanes.lambda_w[i] * st.w_dot[i] - lanes.xi_eta[i] * switching(st.s_w[i], 0.0);
            }
            for i in 0..m {
                let mut du = 0.0;
                for j in 0..m {
                    du += g_inv_cols[j][i] * st.rhs[j];
                }
                st.u[i] += h * du;
            }
            for i in 0..m {
                let v = lanes.psi_eta[i] * switching(st.sigma[i] - 0.5 * st.sigma_m[i], 0.0);
                st.w[i] += h * st.w_dot[i];
                st.w_dot[i] += h * v;
            }
        }
    }

    #[test]
    fn the_lanes_give_the_one_input_loop_s_bits_and_the_unused_lane_stays_zero() {
        let m = 3;
        let gains = SecondOrderGains {
            gamma: DMatrix::zeros(m, 5),
            lambda: DMatrix::zeros(m, 5),
            lambda_w: DVector::from_vec(vec![1.0, 2.5, 0.7]),
            xi_m: DVector::from_vec(vec![200.0, 150.0, 90.0]),
            psi_m: DVector::from_vec(vec![500.0, 420.0, 310.0]),
            eta: DVector::from_vec(vec![30.0, 20.0, 10.0]),
            sigma_m: SigmaM::Extremal(DVector::zeros(m)),
            sway: SwayFrame::Ground,
            boundary_layer: 0.0,
            substeps: 20,
        };
        let lanes = Lanes::<5>::of(&gains);
        let mut g_inv_cols = [[0.0; MAXA]; MAXA];
        let g = [[0.9, -0.2, 0.05], [0.1, 1.3, -0.4], [-0.3, 0.2, 0.8]];
        for (j, col) in g_inv_cols.iter_mut().enumerate().take(m) {
            for (i, v) in col.iter_mut().enumerate().take(m) {
                *v = g[i][j];
            }
        }
        let (mut lanes_st, mut loop_st) = (Substeps::ZERO, Substeps::ZERO);
        // Sliding variables that start away from zero and are then held
        // near it, so that σ and s_w chatter and σ_M is updated.
        for k in 0..400 {
            let t = k as f64 * 1e-3;
            let scale = if k < 50 { 1.0 } else { 1e-4 };
            let s = [
                scale * (0.3 + (7.0 * t).sin()),
                scale * (-0.2 + (5.0 * t).cos()),
                scale * 0.05 * (11.0 * t).sin(),
                0.0,
            ];
            lanes_st.run(&s, &g_inv_cols, &lanes, 1e-3 / 20.0, 20, true, 0.0);
            substeps_one_input_at_a_time(&mut loop_st, m, &s, &g_inv_cols, &lanes, 1e-3 / 20.0, 20);
            for (a, b) in [
                (lanes_st.u, loop_st.u),
                (lanes_st.w, loop_st.w),
                (lanes_st.w_dot, loop_st.w_dot),
                (lanes_st.sigma_m, loop_st.sigma_m),
                (lanes_st.sigma_dir, loop_st.sigma_dir),
                (lanes_st.s_w, loop_st.s_w),
                (lanes_st.rhs, loop_st.rhs),
            ] {
                for i in 0..m {
                    assert_eq!(a[i].to_bits(), b[i].to_bits(), "sample {k}, input {i}");
                }
                assert_eq!(a[m], 0.0, "sample {k}: the unused lane moved");
            }
        }
        assert!(
            lanes_st.sigma_m[..m].iter().all(|v| *v != 0.0),
            "σ_M was never updated: {:?}",
            lanes_st.sigma_m
        );
        assert!(lanes_st.u[..m].iter().all(|v| *v != 0.0));
    }

    /// A sample with the nominal pass given is the sample that evaluates
    /// it, to the bit: output, signals and the state carried to the next
    /// sample, over 300 samples of a swinging 3-D boom on a moving vessel.
    #[test]
    fn a_sample_with_its_pass_given_is_the_sample_that_evaluates_it() {
        use cranetwin_dynamics::model::BoomCrane3dParams;
        use cranetwin_dynamics::plant::vessel_arrays;
        use cranetwin_dynamics::spec::{AnyPlant, ModelSpec};
        use cranetwin_dynamics::{Pose6, VesselState};

        let plant = || match ModelSpec::thesis("boom_3d").unwrap().build().unwrap() {
            AnyPlant::Boom3d(p) => p,
            _ => unreachable!(),
        };
        let gains = SecondOrderGains {
            gamma: DMatrix::from_row_slice(
                3,
                5,
                &[
                    1.0, 0.0, 0.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, -0.5, 0.0, 0.0, 1.0, 0.0, 0.0,
                ],
            ),
            lambda: DMatrix::from_row_slice(
                3,
                5,
                &[
                    2.0, 0.0, 0.0, -1.0, 0.0, 0.0, 2.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0,
                ],
            ),
            lambda_w: DVector::from_element(3, 1.0),
            xi_m: DVector::from_element(3, 200.0),
            psi_m: DVector::from_element(3, 500.0),
            eta: DVector::from_element(3, 30.0),
            sigma_m: SigmaM::Extremal(DVector::zeros(3)),
            sway: SwayFrame::Ground,
            boundary_layer: 0.0,
            substeps: 20,
        };
        let model: Plant<BoomCrane3dParams, 5> = plant();
        let mut own = SecondOrderSlidingMode::new(plant(), gains.clone()).unwrap();
        let mut given = SecondOrderSlidingMode::new(plant(), gains).unwrap();
        assert!(own.samples_terms_and_ground_sway());
        let r = Setpoint::hold(SVector::from([0.1, 1.0, 15.0, 0.0, 0.0]));
        for k in 0..300 {
            let t = k as f64 * 1e-3;
            let w = 1.25 * t;
            let vessel = VesselState {
                pose: Pose6::from_array([
                    0.0,
                    0.0,
                    0.02 * w.sin(),
                    0.01 * w.sin(),
                    0.01 * w.cos(),
                    0.0,
                ]),
                rate: Pose6::from_array([
                    0.0,
                    0.0,
                    0.025 * w.cos(),
                    0.0125 * w.cos(),
                    -0.0125 * w.sin(),
                    0.0,
                ]),
                acceleration: Pose6::from_array([0.0; 6]),
            };
            let m = Measurement {
                t,
                q: SVector::from([
                    0.3 * t,
                    1.0,
                    15.0 - t,
                    0.05 * (3.0 * t).sin(),
                    -0.04 * (2.0 * t).cos(),
                ]),
                qd: SVector::from([
                    0.3,
                    0.0,
                    -1.0,
                    0.15 * (3.0 * t).cos(),
                    0.08 * (2.0 * t).sin(),
                ]),
                vessel,
            };
            let arrays = vessel_arrays(&model.effective_vessel(t, &vessel).unwrap());
            let (terms, sway) = model.inertial_terms_and_ground_sway(&m.q, &m.qd, &arrays);
            let (mut u_own, mut u_given) = ([0.0; 3], [0.0; 3]);
            own.control(&m, &r, &mut u_own).unwrap();
            given
                .control_given(
                    &m,
                    &r,
                    &mut u_given,
                    GivenPass {
                        terms: &terms,
                        sway: &sway,
                    },
                )
                .unwrap();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&u_own), bits(&u_given), "u at sample {k}");
            assert_eq!(
                bits(own.signals()),
                bits(given.signals()),
                "signals at sample {k}"
            );
        }
    }
}
