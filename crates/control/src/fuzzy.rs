//! Adaptive fuzzy sliding-mode control (AFSMC), Sec. 4.4.
//!
//! Fuzzy systems (4.12)-(4.13) with inputs `(s, ṡ)` approximate `f` and `g`
//! of the sliding dynamics (4.15): `f̂ = θ_fᵀ ξ`, `ĝ = θ_gᵀ ξ`, with the
//! regressor `ξ_k = μ_A^k(s) μ_B^k(ṡ) / Σ_k μ_A^k(s) μ_B^k(ṡ)`. The
//! centroids adapt by (4.20), `θ̇_f = proj(γ_f s ξ)`,
//! `θ̇_g = proj(γ_g s ξ w)`, kept in their bounds by the projection (4.14),
//! and the law is (4.24):
//!
//! `u = w − Φ s / g̲ − K sgn(s)`, `w = (−θ_fᵀ ξ + q̈^r) / θ_gᵀ ξ`.
//!
//! Sampled implementation: `ṡ` is the backward difference of `s` over the
//! sample period, the adaptation is integrated by Euler with the
//! projection applied as a clamp (the exact discrete form of (4.14) for box
//! bounds). The rule base, memberships and bounds are data
//! ([`RuleBase::thesis`] is the 12-rule set of Sec. 4.4.4).

use nalgebra::DVector;

use crate::controller::{switching, ControlError, Controller, Measurement, Setpoint};

/// One additive term of a membership function.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MembershipTerm {
    /// `clamp(offset + slope x, low, high)`.
    Ramp {
        offset: f64,
        slope: f64,
        low: f64,
        high: f64,
    },
    /// `max(0, 1 − |x − center| / half_width)`.
    Triangle { center: f64, half_width: f64 },
}

/// A membership function: the sum of its terms.
#[derive(Debug, Clone, PartialEq)]
pub struct Membership {
    pub name: String,
    pub terms: Vec<MembershipTerm>,
}

impl Membership {
    pub fn grade(&self, x: f64) -> f64 {
        self.terms
            .iter()
            .map(|t| match *t {
                MembershipTerm::Ramp {
                    offset,
                    slope,
                    low,
                    high,
                } => (offset + slope * x).clamp(low, high),
                MembershipTerm::Triangle { center, half_width } => {
                    (1.0 - (x - center).abs() / half_width).max(0.0)
                }
            })
            .sum()
    }
}

/// Rules `IF s is A AND ṡ is B`, one per pair (A, B).
#[derive(Debug, Clone, PartialEq)]
pub struct RuleBase {
    pub s_sets: Vec<Membership>,
    pub s_dot_sets: Vec<Membership>,
}

fn ramp(offset: f64, slope: f64, low: f64, high: f64) -> MembershipTerm {
    MembershipTerm::Ramp {
        offset,
        slope,
        low,
        high,
    }
}

impl RuleBase {
    /// The 12 rules of Sec. 4.4.4: `s ∈ {N, P}`,
    /// `ṡ ∈ {LN, N, SN, SP, P, LP}` with the printed memberships.
    ///
    /// The print gives `μ_P,N(ṡ) = min(0.5, max(−0.5, −1 ± ṡ)) +
    /// min(0.5, max(−0.5, (10.75 ± ṡ)/18.5))` with the same `±` in both
    /// terms; only opposite signs make the six sets a partition of unity
    /// with `LP`/`LN` (e.g. `μ_P + μ_LP = 1` on `[1.5, 20]`), so we read
    /// `μ_P = clamp(ṡ − 1) + clamp((10.75 − ṡ)/18.5)` and mirror it for `N`.
    pub fn thesis() -> Self {
        let m = |name: &str, terms: Vec<MembershipTerm>| Membership {
            name: name.to_string(),
            terms,
        };
        RuleBase {
            s_sets: vec![
                m("N", vec![ramp(0.5, -0.25, 0.0, 1.0)]),
                m("P", vec![ramp(0.5, 0.25, 0.0, 1.0)]),
            ],
            s_dot_sets: vec![
                m("LN", vec![ramp(-1.5 / 18.5, -1.0 / 18.5, 0.0, 1.0)]),
                m(
                    "N",
                    vec![
                        ramp(-1.0, -1.0, -0.5, 0.5),
                        ramp(10.75 / 18.5, 1.0 / 18.5, -0.5, 0.5),
                    ],
                ),
                m(
                    "SN",
                    vec![MembershipTerm::Triangle {
                        center: -0.5,
                        half_width: 1.0,
                    }],
                ),
                m(
                    "SP",
                    vec![MembershipTerm::Triangle {
                        center: 0.5,
                        half_width: 1.0,
                    }],
                ),
                m(
                    "P",
                    vec![
                        ramp(-1.0, 1.0, -0.5, 0.5),
                        ramp(10.75 / 18.5, -1.0 / 18.5, -0.5, 0.5),
                    ],
                ),
                m("LP", vec![ramp(-1.5 / 18.5, 1.0 / 18.5, 0.0, 1.0)]),
            ],
        }
    }

    pub fn rules(&self) -> usize {
        self.s_sets.len() * self.s_dot_sets.len()
    }

    /// The normalised regressor `ξ` (sums to one; uniform if no rule fires).
    pub fn regressor(&self, s: f64, s_dot: f64, out: &mut DVector<f64>) {
        let mut k = 0;
        let mut total = 0.0;
        for a in &self.s_sets {
            let ma = a.grade(s).max(0.0);
            for b in &self.s_dot_sets {
                let w = ma * b.grade(s_dot).max(0.0);
                out[k] = w;
                total += w;
                k += 1;
            }
        }
        if total > 0.0 {
            *out /= total;
        } else {
            out.fill(1.0 / self.rules() as f64);
        }
    }
}

/// Gains and bounds of the AFSMC, one actuator (the thesis's case, m = 1).
#[derive(Debug, Clone, PartialEq)]
pub struct AfsmcGains {
    /// Γ = [Γa Γu], 1 × n.
    pub gamma: DVector<f64>,
    /// Λ = [Λa Λu], 1 × n.
    pub lambda: DVector<f64>,
    pub gamma_f: f64,
    pub gamma_g: f64,
    /// g̲: positive lower bound of g.
    pub g_lower: f64,
    pub phi: f64,
    pub k: f64,
    pub theta_f_bounds: (f64, f64),
    pub theta_g_bounds: (f64, f64),
    /// Initial centroids (clamped into the bounds).
    pub theta_f0: f64,
    pub theta_g0: f64,
    /// Boundary layer of the switching term (0: sign, as printed).
    pub boundary_layer: f64,
}

/// The AFSMC (4.24) for one actuator.
pub struct AdaptiveFuzzySlidingMode<const N: usize> {
    rules: RuleBase,
    gains: AfsmcGains,
    theta_f: DVector<f64>,
    theta_g: DVector<f64>,
    xi: DVector<f64>,
    last: Option<(f64, f64)>,
    signals: Vec<f64>,
}

impl<const N: usize> AdaptiveFuzzySlidingMode<N> {
    pub fn new(rules: RuleBase, gains: AfsmcGains) -> Self {
        let l = rules.rules();
        let (fl, fh) = gains.theta_f_bounds;
        let (gl, gh) = gains.theta_g_bounds;
        Self {
            theta_f: DVector::from_element(l, gains.theta_f0.clamp(fl, fh)),
            theta_g: DVector::from_element(l, gains.theta_g0.clamp(gl, gh)),
            xi: DVector::zeros(l),
            rules,
            gains,
            last: None,
            signals: vec![0.0; 4],
        }
    }

    pub fn centroids(&self) -> (&DVector<f64>, &DVector<f64>) {
        (&self.theta_f, &self.theta_g)
    }
}

impl<const N: usize> Controller<N> for AdaptiveFuzzySlidingMode<N> {
    fn kind(&self) -> &'static str {
        "adaptive_fuzzy_smc"
    }

    fn control(
        &mut self,
        m: &Measurement<N>,
        r: &Setpoint<N>,
        u: &mut [f64],
    ) -> Result<(), ControlError> {
        let g = &self.gains;
        let e = DVector::from_fn(N, |i, _| m.q[i] - r.q[i]);
        let ed = DVector::from_fn(N, |i, _| m.qd[i] - r.qd[i]);
        let s = g.gamma.dot(&ed) + g.lambda.dot(&e);
        let qr_dd = g.gamma.dot(&DVector::from_fn(N, |i, _| r.qdd[i])) - g.lambda.dot(&ed);
        let (dt, s_dot) = match self.last {
            Some((t0, s0)) if m.t > t0 => (m.t - t0, (s - s0) / (m.t - t0)),
            _ => (0.0, 0.0),
        };
        self.last = Some((m.t, s));
        self.rules.regressor(s, s_dot, &mut self.xi);
        let f_hat = self.theta_f.dot(&self.xi);
        let g_hat = self.theta_g.dot(&self.xi);
        if !(g_hat.is_finite() && g_hat > 0.0) {
            return Err(ControlError::SingularInputGain { t: m.t });
        }
        let w = (-f_hat + qr_dd) / g_hat;
        // Adaptation (4.20) with projection (4.14).
        let (fl, fh) = g.theta_f_bounds;
        let (gl, gh) = g.theta_g_bounds;
        for k in 0..self.xi.len() {
            self.theta_f[k] = (self.theta_f[k] + dt * g.gamma_f * s * self.xi[k]).clamp(fl, fh);
            self.theta_g[k] = (self.theta_g[k] + dt * g.gamma_g * s * self.xi[k] * w).clamp(gl, gh);
        }
        let sgn = switching(s, g.boundary_layer);
        u[0] = w - g.phi * s / g.g_lower - g.k * sgn;
        if !u[0].is_finite() {
            return Err(ControlError::NonFinite {
                t: m.t,
                quantity: "AFSMC input",
            });
        }
        self.signals.clear();
        self.signals.extend([s, s_dot, f_hat, g_hat]);
        Ok(())
    }

    fn signal_names(&self) -> Vec<String> {
        ["s", "s_dot", "f_hat", "g_hat"].map(String::from).to_vec()
    }

    fn signals(&self) -> &[f64] {
        &self.signals
    }

    fn reset(&mut self) {
        let (fl, fh) = self.gains.theta_f_bounds;
        let (gl, gh) = self.gains.theta_g_bounds;
        self.theta_f.fill(self.gains.theta_f0.clamp(fl, fh));
        self.theta_g.fill(self.gains.theta_g0.clamp(gl, gh));
        self.last = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_memberships_partition_unity() {
        let rb = RuleBase::thesis();
        assert_eq!(rb.rules(), 12);
        for k in -400..=400 {
            let x = k as f64 * 0.1;
            let s_sum: f64 = rb.s_sets.iter().map(|m| m.grade(x)).sum();
            let sd_sum: f64 = rb.s_dot_sets.iter().map(|m| m.grade(x)).sum();
            assert!((s_sum - 1.0).abs() < 1e-12, "s = {x}: {s_sum}");
            assert!((sd_sum - 1.0).abs() < 1e-12, "ṡ = {x}: {sd_sum}");
            for m in rb.s_dot_sets.iter() {
                let g = m.grade(x);
                assert!(
                    (-1e-12..=1.0 + 1e-12).contains(&g),
                    "{} at {x}: {g}",
                    m.name
                );
            }
        }
        let mut xi = DVector::zeros(12);
        rb.regressor(0.3, -2.0, &mut xi);
        assert!((xi.sum() - 1.0).abs() < 1e-12);
    }
}
