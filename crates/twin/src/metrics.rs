//! Metrics of a run: step response of the moved coordinates (rise time
//! 10-90 %, overshoot, 2 % settling time), tracking RMS, peak and residual
//! ground-frame sway, peak and RMS control effort and its total variation
//! (a chattering measure), and when each sliding variable reaches its
//! surface.

use serde::Serialize;

use crate::run::{Fault, RunOutput};

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepMetrics {
    pub from: f64,
    pub to: f64,
    /// Time from 10 % to 90 % of the step, s.
    pub rise_time_s: Option<f64>,
    /// Largest excursion beyond the target, % of the step.
    pub overshoot_percent: f64,
    /// Time after which the coordinate stays within 2 % of the step of its
    /// target, s (None: it does not settle in the run).
    pub settling_time_2pct_s: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CoordinateMetrics {
    pub name: String,
    /// RMS of `q − q_ref` over the run.
    pub tracking_rms: f64,
    pub final_error: f64,
    /// For a coordinate whose reference moves from one rest to another, or
    /// that starts away from a constant reference.
    pub step: Option<StepMetrics>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SwayMetrics {
    pub peak_delta1_rad: f64,
    pub peak_delta2_rad: f64,
    /// Largest sway after the references have come to rest.
    pub residual_delta1_rad: Option<f64>,
    pub residual_delta2_rad: Option<f64>,
    pub residual_after_s: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ControlMetrics {
    pub name: String,
    pub peak_abs: f64,
    pub rms: f64,
    /// `Σ |u[k] − u[k−1]|` over the steps.
    pub total_variation: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SurfaceMetrics {
    pub name: String,
    /// First time `|s| ≤ band`, s.
    pub reach_time_s: Option<f64>,
    pub band: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    pub scenario: String,
    pub model: String,
    pub controller: String,
    pub steps: usize,
    pub simulated_s: f64,
    pub fault: Option<Fault>,
    pub coordinates: Vec<CoordinateMetrics>,
    pub sway: SwayMetrics,
    pub control: Vec<ControlMetrics>,
    pub sliding: Vec<SurfaceMetrics>,
    /// The controller's design results (chapter-5 surfaces, certificates).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub design: Option<cranetwin_control::controller::DesignReport>,
}

fn rms(v: &[f64]) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
    }
}

fn step_metrics(t: &[f64], q: &[f64], from: f64, to: f64) -> StepMetrics {
    let d = to - from;
    let frac = |x: f64| (x - from) / d;
    let t10 = t
        .iter()
        .zip(q)
        .find(|(_, x)| frac(**x) >= 0.1)
        .map(|(t, _)| *t);
    let t90 = t
        .iter()
        .zip(q)
        .find(|(_, x)| frac(**x) >= 0.9)
        .map(|(t, _)| *t);
    let overshoot = q
        .iter()
        .map(|x| (frac(*x) - 1.0) * 100.0)
        .fold(0.0, f64::max);
    let band = 0.02 * d.abs();
    let settling = match q.iter().rposition(|x| (x - to).abs() > band) {
        None => Some(t[0]),
        Some(k) if k + 1 < t.len() => Some(t[k + 1]),
        Some(_) => None,
    };
    StepMetrics {
        from,
        to,
        rise_time_s: match (t10, t90) {
            (Some(a), Some(b)) => Some(b - a),
            _ => None,
        },
        overshoot_percent: overshoot,
        settling_time_2pct_s: settling,
    }
}

/// Computes the metrics of a run.
pub fn metrics(run: &RunOutput) -> Metrics {
    let col = |name: &str| run.column(name).unwrap_or_default();
    let t = col("t_s");
    let coordinates = run
        .coordinates
        .iter()
        .map(|c| {
            let q = col(c);
            let r = col(&format!("{c}_ref"));
            let e: Vec<f64> = q.iter().zip(&r).map(|(a, b)| a - b).collect();
            let (r0, r1) = (
                r.first().copied().unwrap_or(0.0),
                r.last().copied().unwrap_or(0.0),
            );
            // A moving reference is a step from its start to its end; a
            // constant one the coordinate starts away from is a step from
            // the initial value (the thesis's set-point cases).
            let q0 = q.first().copied().unwrap_or(0.0);
            let step = if (r1 - r0).abs() > 1e-9 {
                Some(step_metrics(&t, &q, r0, r1))
            } else if (q0 - r0).abs() > 1e-6 {
                Some(step_metrics(&t, &q, q0, r1))
            } else {
                None
            };
            CoordinateMetrics {
                name: c.clone(),
                tracking_rms: rms(&e),
                final_error: e.last().copied().unwrap_or(0.0),
                step,
            }
        })
        .collect();
    let d1 = col("sway_delta1_rad");
    let d2 = col("sway_delta2_rad");
    let peak = |v: &[f64]| v.iter().map(|x| x.abs()).fold(0.0, f64::max);
    let after: Vec<usize> = (0..t.len())
        .filter(|k| t[*k] >= run.reference_end_s)
        .collect();
    let residual = |v: &[f64]| {
        (!after.is_empty()).then(|| after.iter().map(|k| v[*k].abs()).fold(0.0, f64::max))
    };
    let control = run
        .actuators
        .iter()
        .map(|a| {
            let u = col(&format!("u_{a}"));
            ControlMetrics {
                name: a.clone(),
                peak_abs: peak(&u),
                rms: rms(&u),
                total_variation: u.windows(2).map(|w| (w[1] - w[0]).abs()).sum(),
            }
        })
        .collect();
    let sliding = run
        .signal_names
        .iter()
        .filter(|n| n.starts_with('s') && n[1..].chars().all(|c| c.is_ascii_digit()))
        .map(|n| {
            let s = col(n);
            SurfaceMetrics {
                name: n.clone(),
                reach_time_s: t
                    .iter()
                    .zip(&s)
                    .find(|(_, x)| x.abs() <= run.surface_band)
                    .map(|(t, _)| *t),
                band: run.surface_band,
            }
        })
        .collect();
    Metrics {
        scenario: run.scenario.clone(),
        model: run.model.clone(),
        controller: run.controller.clone(),
        steps: run.len().saturating_sub(1),
        simulated_s: t.last().copied().unwrap_or(0.0),
        fault: run.fault.clone(),
        coordinates,
        sway: SwayMetrics {
            peak_delta1_rad: peak(&d1),
            peak_delta2_rad: peak(&d2),
            residual_delta1_rad: residual(&d1),
            residual_delta2_rad: residual(&d2),
            residual_after_s: run.reference_end_s,
        },
        control,
        sliding,
        design: run.design.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_metrics_of_a_known_response() {
        // A first-order response 1 − e^(−t): rise time ln 9, no overshoot,
        // 2 % settling at ln 50.
        let t: Vec<f64> = (0..100_000).map(|k| k as f64 * 1e-4).collect();
        let q: Vec<f64> = t.iter().map(|t| 1.0 - (-t).exp()).collect();
        let m = step_metrics(&t, &q, 0.0, 1.0);
        assert!((m.rise_time_s.unwrap() - 9f64.ln()).abs() < 1e-3);
        assert_eq!(m.overshoot_percent, 0.0);
        assert!((m.settling_time_2pct_s.unwrap() - 50f64.ln()).abs() < 1e-3);
        // An underdamped second-order step: overshoot exp(−ζπ/√(1−ζ²)).
        let z: f64 = 0.3;
        let wd = (1.0 - z * z).sqrt();
        let q: Vec<f64> = t
            .iter()
            .map(|t| 1.0 - (-z * t).exp() * ((wd * t).cos() + z / wd * (wd * t).sin()))
            .collect();
        let m = step_metrics(&t, &q, 0.0, 1.0);
        let expected = 100.0 * (-z * std::f64::consts::PI / wd).exp();
        assert!(
            (m.overshoot_percent - expected).abs() < 1e-3,
            "{} vs {expected}",
            m.overshoot_percent
        );
    }
}
