//! Running a scenario: RK4 at the scenario's step, the controller sampled
//! at its own period with zero-order hold, every step recorded. Same
//! scenario, same output, bit for bit: nothing here reads a clock or a
//! random source.

use cranetwin_control::controller::{DesignReport, Measurement, Setpoint};
use cranetwin_control::reference::RefPoint;
use cranetwin_dynamics::integrate::{Rk4, State};
use cranetwin_dynamics::spec::AnyPlant;
use cranetwin_dynamics::{CraneModel, Plant};
use nalgebra::SVector;
use serde::Serialize;
use thiserror::Error;

use crate::build::{self, BuildError};
use crate::scenario::{ReferenceSpec, Scenario};

#[derive(Debug, Clone, PartialEq, Error)]
pub enum RunError {
    #[error(transparent)]
    Build(#[from] BuildError),
}

/// Most steps a run records (every step is kept for the metrics): 2.8 h at
/// 1 ms.
pub const MAX_STEPS: usize = 10_000_000;

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fault {
    pub t_s: f64,
    pub reason: String,
}

/// Every step of a run, row-major: `t, q…, q_dot…, q_ref…, u…, sway δ1,
/// δ2, signals…` (see `columns`).
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutput {
    pub scenario: String,
    pub model: String,
    pub controller: String,
    pub coordinates: Vec<String>,
    pub actuators: Vec<String>,
    pub signal_names: Vec<String>,
    pub columns: Vec<String>,
    pub rows: Vec<f64>,
    /// When the last reference comes to rest, s.
    pub reference_end_s: f64,
    pub fault: Option<Fault>,
    pub record_every: usize,
    pub surface_band: f64,
    /// What the controller's design computed (surfaces, certificates).
    pub design: Option<DesignReport>,
}

impl RunOutput {
    pub fn width(&self) -> usize {
        self.columns.len()
    }

    pub fn len(&self) -> usize {
        self.rows.len() / self.width()
    }

    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    pub fn row(&self, k: usize) -> &[f64] {
        let w = self.width();
        &self.rows[k * w..(k + 1) * w]
    }

    /// The values of one column over the run.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let c = self.columns.iter().position(|n| n == name)?;
        Some((0..self.len()).map(|k| self.row(k)[c]).collect())
    }
}

/// Runs a scenario to its end or to the first fault.
pub fn run_scenario(s: &Scenario) -> Result<RunOutput, RunError> {
    let plant = s
        .model
        .build()
        .map_err(|e| BuildError::new(format!("model.{}", e.field), e.reason))?;
    match plant {
        AnyPlant::LabGantry2d(p) => run(s, p),
        AnyPlant::LabGantry3d(p) => run(s, p),
        AnyPlant::Gantry2d(p) => run(s, p),
        AnyPlant::Gantry3d(p) => run(s, p),
        AnyPlant::Boom2d(p) => run(s, p),
        AnyPlant::Boom3d(p) => run(s, p),
    }
}

fn run<M: CraneModel<N>, const N: usize>(
    s: &Scenario,
    mut plant: Plant<M, N>,
) -> Result<RunOutput, RunError>
where
    Plant<M, N>: TryFrom<AnyPlant, Error = AnyPlant>,
{
    build::positive("duration_s", s.duration_s)?;
    build::positive("step_s", s.step_s)?;
    if s.record_every == 0 {
        return Err(BuildError::new("record_every", "must be at least 1").into());
    }
    if s.initial.q.len() != N {
        return Err(BuildError::new(
            "initial.q",
            format!("expected {N} values, got {}", s.initial.q.len()),
        )
        .into());
    }
    let qd0 = s.initial.q_dot.clone().unwrap_or_else(|| vec![0.0; N]);
    if qd0.len() != N {
        return Err(BuildError::new(
            "initial.q_dot",
            format!("expected {N} values, got {}", qd0.len()),
        )
        .into());
    }
    let mut state = State::<N> {
        q: SVector::from_fn(|i, _| s.initial.q[i]),
        qd: SVector::from_fn(|i, _| qd0[i]),
    };
    plant
        .check_state(0.0, &state.q, &state.qd)
        .map_err(|e| BuildError::new("initial", e.to_string()))?;
    if s.reference.len() != N {
        return Err(BuildError::new(
            "reference",
            format!(
                "expected {N} references (one per coordinate), got {}",
                s.reference.len()
            ),
        )
        .into());
    }
    let refs = s
        .reference
        .iter()
        .enumerate()
        .map(|(i, r)| build::reference(i, r))
        .collect::<Result<Vec<_>, _>>()?;
    let exo = build::exogenous::<N>(s)?;
    let roll_refs: Vec<(usize, f64)> = s
        .reference
        .iter()
        .enumerate()
        .filter_map(|(i, r)| match r {
            ReferenceSpec::VesselRoll { gain } => Some((i, *gain)),
            _ => None,
        })
        .collect();
    let mut changes = s.payload_changes.clone();
    for (i, c) in changes.iter().enumerate() {
        if !(c.t_s.is_finite() && c.t_s >= 0.0) {
            return Err(BuildError::new(
                format!("payload_changes[{i}].t_s"),
                "must be a non-negative finite time",
            )
            .into());
        }
        let mut probe = plant.model.clone();
        probe
            .set_payload_mass(c.mass_kg)
            .map_err(|e| BuildError::new(format!("payload_changes[{i}].mass_kg"), e.reason))?;
    }
    changes.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    let mut ctl = build::controller(&s.controller, &plant, &state.q)?;

    let coordinates: Vec<String> = M::COORDINATES.iter().map(|c| c.name.to_string()).collect();
    let actuators: Vec<String> = M::ACTUATORS.iter().map(|a| a.name.to_string()).collect();
    let signal_names = ctl.law().signal_names();
    let mut columns = vec!["t_s".to_string()];
    columns.extend(coordinates.iter().cloned());
    columns.extend(coordinates.iter().map(|c| format!("{c}_dot")));
    columns.extend(coordinates.iter().map(|c| format!("{c}_ref")));
    columns.extend(actuators.iter().map(|a| format!("u_{a}")));
    columns.push("sway_delta1_rad".into());
    columns.push("sway_delta2_rad".into());
    columns.extend(signal_names.iter().cloned());
    let width = columns.len();

    let h = s.step_s;
    let steps_f = (s.duration_s / h).round();
    if steps_f > MAX_STEPS as f64 {
        return Err(BuildError::new(
            "duration_s",
            format!(
                "duration_s / step_s = {steps_f} steps; at most {MAX_STEPS} are kept in memory"
            ),
        )
        .into());
    }
    let steps = steps_f as usize;
    let mut rows = Vec::with_capacity((steps + 1).min(1 << 20) * width);
    let mut next_change = 0;
    let mut fault = None;
    let inputs = actuators.len();
    let mut u_held = vec![0.0; inputs];
    let mut r = vec![RefPoint::default(); N];
    for k in 0..=steps {
        let t = k as f64 * h;
        while next_change < changes.len() && changes[next_change].t_s <= t {
            // Validated above.
            let _ = plant.model.set_payload_mass(changes[next_change].mass_kg);
            next_change += 1;
        }
        let env = exo.at(t);
        for (ri, p) in r.iter_mut().zip(refs.iter()) {
            *ri = p.at(t);
        }
        for &(i, gain) in &roll_refs {
            r[i] = RefPoint {
                position: gain * env.vessel.pose.roll,
                velocity: gain * env.vessel.rate.roll,
                acceleration: gain * env.vessel.acceleration.roll,
            };
        }
        let sp = Setpoint {
            q: SVector::from_fn(|i, _| r[i].position),
            qd: SVector::from_fn(|i, _| r[i].velocity),
            qdd: SVector::from_fn(|i, _| r[i].acceleration),
        };
        let m = Measurement {
            t,
            q: state.q,
            qd: state.qd,
            vessel: env.vessel,
        };
        match ctl.output(&m, &sp) {
            Ok(u) => u_held.copy_from_slice(u),
            Err(e) => {
                fault = Some(Fault {
                    t_s: t,
                    reason: format!("controller: {e}"),
                });
            }
        }
        let vessel = plant.effective_vessel(t, &env.vessel).unwrap_or(env.vessel);
        let sway = plant.ground_sway(&state.q, &vessel);
        rows.push(t);
        rows.extend(state.q.iter());
        rows.extend(state.qd.iter());
        rows.extend(sp.q.iter());
        rows.extend(u_held.iter());
        rows.extend(sway);
        let sig = ctl.law().signals();
        for j in 0..signal_names.len() {
            rows.push(sig.get(j).copied().unwrap_or(f64::NAN));
        }
        if fault.is_some() || k == steps {
            break;
        }
        // The first RK4 stage is at t: start from the environment just
        // computed; the two mid-point stages share one evaluation.
        let mut cached = (t, env);
        let mut system = |ts: f64, q: &SVector<f64, N>, qd: &SVector<f64, N>| {
            if ts != cached.0 {
                cached = (ts, exo.at(ts));
            }
            plant.acceleration(ts, q, qd, &u_held, &cached.1)
        };
        if let Err(e) = Rk4.step(&mut system, t, h, &mut state) {
            fault = Some(Fault {
                t_s: t,
                reason: format!("plant: {e}"),
            });
            break;
        }
    }
    debug_assert_eq!(rows.len() % width, 0);
    Ok(RunOutput {
        scenario: s.name.clone(),
        model: M::KIND.to_string(),
        controller: ctl.law().kind().to_string(),
        coordinates,
        actuators,
        signal_names,
        columns,
        rows,
        reference_end_s: refs.iter().map(|p| p.duration()).fold(0.0, f64::max),
        fault,
        record_every: s.record_every,
        surface_band: s.surface_band,
        design: ctl.law().design().cloned(),
    })
}
