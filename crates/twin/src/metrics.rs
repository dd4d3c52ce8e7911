//! Metrics of a run: step response of the moved coordinates (rise time
//! 10-90 %, overshoot, 2 % settling time), tracking RMS, peak and residual
//! ground-frame sway, peak and RMS control effort and its total variation
//! (a chattering measure), and when each sliding variable reaches its
//! surface.

use serde::Serialize;

use crate::run::{Fault, Layout, LayoutOffsets, RunOutput};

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
    /// A run on a live feed: how it stood to the feed's samples (from the
    /// stepper, not the rows; the owner of the run fills it in).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub feed: Option<crate::run::FeedMetrics>,
}

/// The metrics of a run computed one row at a time, in constant memory: a
/// twin in the service runs for hours and keeps no trajectory in memory.
/// [`metrics`] of a whole run is this accumulator fed every row, so the
/// two agree to the bit.
#[derive(Debug, Clone)]
pub struct MetricsAccumulator {
    offsets: LayoutOffsets,
    coordinates: Vec<String>,
    actuators: Vec<String>,
    surfaces: Vec<(String, usize)>,
    spans: Vec<(f64, f64)>,
    reference_end_s: f64,
    surface_band: f64,
    rows: usize,
    last_t: f64,
    coords: Vec<CoordinateAcc>,
    sway_peak: [f64; 2],
    sway_residual: [Option<f64>; 2],
    control: Vec<ControlAcc>,
    reach: Vec<Option<f64>>,
}

#[derive(Debug, Clone, Default)]
struct CoordinateAcc {
    sum_sq: f64,
    final_error: f64,
    step: Option<StepAcc>,
}

#[derive(Debug, Clone)]
struct StepAcc {
    from: f64,
    to: f64,
    t10: Option<f64>,
    t90: Option<f64>,
    overshoot: f64,
    /// Time of the first row after the last one outside the 2 % band
    /// (`None` while the newest row is outside).
    settled_since: Option<f64>,
}

impl StepAcc {
    fn new(from: f64, to: f64) -> Self {
        Self {
            from,
            to,
            t10: None,
            t90: None,
            overshoot: 0.0,
            settled_since: None,
        }
    }

    fn push(&mut self, t: f64, x: f64, first: bool) {
        let d = self.to - self.from;
        let frac = (x - self.from) / d;
        if self.t10.is_none() && frac >= 0.1 {
            self.t10 = Some(t);
        }
        if self.t90.is_none() && frac >= 0.9 {
            self.t90 = Some(t);
        }
        self.overshoot = self.overshoot.max((frac - 1.0) * 100.0);
        if (x - self.to).abs() > 0.02 * d.abs() {
            self.settled_since = None;
        } else if first || self.settled_since.is_none() {
            self.settled_since = Some(t);
        }
    }

    fn finish(&self) -> StepMetrics {
        StepMetrics {
            from: self.from,
            to: self.to,
            rise_time_s: match (self.t10, self.t90) {
                (Some(a), Some(b)) => Some(b - a),
                _ => None,
            },
            overshoot_percent: self.overshoot,
            settling_time_2pct_s: self.settled_since,
        }
    }
}

#[derive(Debug, Clone, Default)]
struct ControlAcc {
    peak: f64,
    sum_sq: f64,
    tv: f64,
    last: Option<f64>,
}

impl MetricsAccumulator {
    /// `reference_spans[i]` is where coordinate `i`'s reference starts and
    /// ends: a moving one is a step from start to end; a constant one the
    /// coordinate starts away from is a step from the initial value (the
    /// thesis's set-point cases).
    pub fn new(
        layout: &Layout,
        reference_spans: Vec<(f64, f64)>,
        reference_end_s: f64,
        surface_band: f64,
    ) -> Self {
        let offsets = layout.offsets();
        let surfaces = layout
            .signal_names
            .iter()
            .enumerate()
            .filter(|(_, n)| n.starts_with('s') && n[1..].chars().all(|c| c.is_ascii_digit()))
            .map(|(j, n)| (n.clone(), offsets.signals + j))
            .collect::<Vec<_>>();
        Self {
            offsets,
            coordinates: layout.coordinates.clone(),
            actuators: layout.actuators.clone(),
            reach: vec![None; surfaces.len()],
            surfaces,
            spans: reference_spans,
            reference_end_s,
            surface_band,
            rows: 0,
            last_t: 0.0,
            coords: vec![CoordinateAcc::default(); layout.coordinates.len()],
            sway_peak: [0.0; 2],
            sway_residual: [None; 2],
            control: vec![ControlAcc::default(); layout.actuators.len()],
        }
    }

    /// Rows taken so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Takes one row of the run's layout.
    pub fn push(&mut self, row: &[f64]) {
        let o = self.offsets;
        let t = row[0];
        let first = self.rows == 0;
        for (i, c) in self.coords.iter_mut().enumerate() {
            let q = row[o.q + i];
            let e = q - row[o.q_ref + i];
            c.sum_sq += e * e;
            c.final_error = e;
            if first {
                let (r0, r1) = self.spans.get(i).copied().unwrap_or((0.0, 0.0));
                c.step = if (r1 - r0).abs() > 1e-9 {
                    Some(StepAcc::new(r0, r1))
                } else if (q - r0).abs() > 1e-6 {
                    Some(StepAcc::new(q, r1))
                } else {
                    None
                };
            }
            if let Some(s) = &mut c.step {
                s.push(t, q, first);
            }
        }
        for j in 0..2 {
            let d = row[o.sway + j].abs();
            self.sway_peak[j] = self.sway_peak[j].max(d);
            if t >= self.reference_end_s {
                self.sway_residual[j] = Some(self.sway_residual[j].unwrap_or(0.0).max(d));
            }
        }
        for (a, c) in self.control.iter_mut().enumerate() {
            let u = row[o.u + a];
            c.peak = c.peak.max(u.abs());
            c.sum_sq += u * u;
            if let Some(prev) = c.last {
                c.tv += (u - prev).abs();
            }
            c.last = Some(u);
        }
        for (k, (_, col)) in self.surfaces.iter().enumerate() {
            if self.reach[k].is_none() && row[*col].abs() <= self.surface_band {
                self.reach[k] = Some(t);
            }
        }
        self.last_t = t;
        self.rows += 1;
    }

    /// The metrics of the rows taken.
    pub fn finish(
        &self,
        scenario: &str,
        layout: &Layout,
        fault: Option<Fault>,
        design: Option<cranetwin_control::controller::DesignReport>,
    ) -> Metrics {
        let n = self.rows.max(1) as f64;
        let rms = |sum_sq: f64| {
            if self.rows == 0 {
                0.0
            } else {
                (sum_sq / n).sqrt()
            }
        };
        Metrics {
            scenario: scenario.to_string(),
            model: layout.model.clone(),
            controller: layout.controller.clone(),
            steps: self.rows.saturating_sub(1),
            simulated_s: self.last_t,
            fault,
            coordinates: self
                .coordinates
                .iter()
                .zip(&self.coords)
                .map(|(name, c)| CoordinateMetrics {
                    name: name.clone(),
                    tracking_rms: rms(c.sum_sq),
                    final_error: c.final_error,
                    step: c.step.as_ref().map(StepAcc::finish),
                })
                .collect(),
            sway: SwayMetrics {
                peak_delta1_rad: self.sway_peak[0],
                peak_delta2_rad: self.sway_peak[1],
                residual_delta1_rad: self.sway_residual[0],
                residual_delta2_rad: self.sway_residual[1],
                residual_after_s: self.reference_end_s,
            },
            control: self
                .actuators
                .iter()
                .zip(&self.control)
                .map(|(name, c)| ControlMetrics {
                    name: name.clone(),
                    peak_abs: c.peak,
                    rms: rms(c.sum_sq),
                    total_variation: c.tv,
                })
                .collect(),
            sliding: self
                .surfaces
                .iter()
                .zip(&self.reach)
                .map(|((name, _), reach)| SurfaceMetrics {
                    name: name.clone(),
                    reach_time_s: *reach,
                    band: self.surface_band,
                })
                .collect(),
            design,
            feed: None,
        }
    }
}

/// Computes the metrics of a run.
pub fn metrics(run: &RunOutput) -> Metrics {
    let layout = Layout {
        model: run.model.clone(),
        controller: run.controller.clone(),
        coordinates: run.coordinates.clone(),
        actuators: run.actuators.clone(),
        signal_names: run.signal_names.clone(),
        columns: run.columns.clone(),
    };
    let o = layout.offsets();
    let spans = (0..run.coordinates.len())
        .map(|i| {
            if run.is_empty() {
                (0.0, 0.0)
            } else {
                (run.row(0)[o.q_ref + i], run.row(run.len() - 1)[o.q_ref + i])
            }
        })
        .collect();
    let mut acc = MetricsAccumulator::new(&layout, spans, run.reference_end_s, run.surface_band);
    for k in 0..run.len() {
        acc.push(run.row(k));
    }
    acc.finish(
        &run.scenario,
        &layout,
        run.fault.clone(),
        run.design.clone(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step_metrics(t: &[f64], q: &[f64], from: f64, to: f64) -> StepMetrics {
        let mut acc = StepAcc::new(from, to);
        for (k, (t, x)) in t.iter().zip(q).enumerate() {
            acc.push(*t, *x, k == 0);
        }
        acc.finish()
    }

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
