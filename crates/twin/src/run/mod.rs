//! Running a scenario: RK4 at the scenario's step, the controller sampled
//! at its own period with zero-order hold, every step recorded. Same
//! scenario, same output, bit for bit: nothing here reads a clock or a
//! random source.

use cranetwin_control::controller::{DesignReport, GivenPass, Measurement, Setpoint};
use cranetwin_control::reference::RefPoint;
use cranetwin_dynamics::integrate::{Rk4, State};
use cranetwin_dynamics::spec::AnyPlant;
use cranetwin_dynamics::{CraneModel, Plant};
use nalgebra::SVector;
use serde::Serialize;
use thiserror::Error;

use cranetwin_control::controller::Sampled;
use cranetwin_dynamics::signal::Exogenous;
use cranetwin_dynamics::vessel::{VesselMotion, VesselState};
use cranetwin_dynamics::Environment;

use crate::build::{self, BoxedProfile, BuildError};

mod lanes;
use crate::scenario::{PayloadChange, ReferenceSpec, Scenario};
use crate::track::{Between, TrackReject, TrackSample, VesselTrack};
pub use lanes::{step_lanes, step_lanes_of, LaneStep, LANES};

#[derive(Debug, Clone, PartialEq, Error)]
pub enum RunError {
    #[error(transparent)]
    Build(#[from] BuildError),
}

/// Most steps a run records (every step is kept for the metrics): 2.8 h at
/// 1 ms.
pub const MAX_STEPS: usize = 10_000_000;

/// Largest |q| a run may start from, in the coordinate's unit (m or
/// rad): 10 km, or 1,600 turns of slew. Beyond it a state is no crane's,
/// and squares of it in the equations of motion lose every digit.
pub const MAX_INITIAL_Q: f64 = 1e4;
/// Largest |q̇| a run may start with (m/s or rad/s).
pub const MAX_INITIAL_Q_DOT: f64 = 1e3;

/// Longest control period, s.
pub const MAX_CONTROL_PERIOD_S: f64 = 1.0;

/// How a run on a live feed stood to the feed's samples: a run past the
/// newest sample extrapolates it. For an operator choosing a playout
/// delay: a delayed run that still extrapolates is not delayed enough for
/// its feed's latency and jitter.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct FeedMetrics {
    /// Steps whose end lay past the newest sample, over all steps.
    pub extrapolated_fraction: f64,
    /// How far a step's end lay past the newest sample at most, s (0 if
    /// none did).
    pub max_extrapolation_s: f64,
}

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
    let mut stepper = stepper(s, None)?;
    let layout = stepper.layout().clone();
    let width = layout.columns.len();
    let steps = stepper.total_steps();
    let mut rows = Vec::with_capacity((steps + 1).min(1 << 20) * width);
    let mut row = vec![0.0; width];
    loop {
        let status = stepper.step(&mut row);
        rows.extend_from_slice(&row);
        if status != StepStatus::Continue {
            break;
        }
    }
    debug_assert_eq!(rows.len() % width, 0);
    Ok(RunOutput {
        scenario: s.name.clone(),
        model: layout.model,
        controller: layout.controller,
        coordinates: layout.coordinates,
        actuators: layout.actuators,
        signal_names: layout.signal_names,
        columns: layout.columns,
        rows,
        reference_end_s: stepper.reference_end_s(),
        fault: stepper.fault().cloned(),
        record_every: s.record_every,
        surface_band: s.surface_band,
        design: stepper.design().cloned(),
    })
}

/// What one row of a run holds: `t, q…, q_dot…, q_ref…, u…, sway δ1,
/// δ2, signals…`.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    pub model: String,
    pub controller: String,
    pub coordinates: Vec<String>,
    pub actuators: Vec<String>,
    pub signal_names: Vec<String>,
    pub columns: Vec<String>,
}

impl Layout {
    pub fn width(&self) -> usize {
        self.columns.len()
    }

    /// Index of the first coordinate, its rate, its reference, the first
    /// actuator, the sway pair and the first signal.
    pub fn offsets(&self) -> LayoutOffsets {
        let n = self.coordinates.len();
        let m = self.actuators.len();
        LayoutOffsets {
            q: 1,
            q_dot: 1 + n,
            q_ref: 1 + 2 * n,
            u: 1 + 3 * n,
            sway: 1 + 3 * n + m,
            signals: 3 + 3 * n + m,
        }
    }
}

/// Column offsets of a [`Layout`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LayoutOffsets {
    pub q: usize,
    pub q_dot: usize,
    pub q_ref: usize,
    pub u: usize,
    pub sway: usize,
    pub signals: usize,
}

/// What a step ended in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepStatus {
    /// More steps follow.
    Continue,
    /// The row written was the last of the run.
    Finished,
    /// The run stopped at the row written; see [`TwinStepper::fault`].
    Faulted,
}

/// A live motion feed attached to a run: the vessel's motion comes from
/// samples pushed while the run steps, not from the scenario's sea.
///
/// Every sample the track takes is recorded with the step it arrived
/// before ([`FeedInput`]), so that the run's input can be stored and
/// replayed bit for bit ([`LiveFeed::replay`]): the replay pushes each
/// sample before the same step, so the track (estimated rates,
/// extrapolation past the newest sample, the staleness fault) evolves
/// exactly as it did live, whatever controller runs on it.
#[derive(Debug, Clone)]
pub struct LiveFeed {
    /// Samples already received (run time), newest last.
    pub track: VesselTrack,
    /// The run faults when the newest sample is older than this on the
    /// feed's clock, s.
    pub timeout_s: f64,
    /// How far the run is behind the feed's clock, s: run time `t` stands
    /// for the feed's `t + playout_delay_s`, so the feed has been silent
    /// for `t + playout_delay_s − newest` at step `t`.
    pub playout_delay_s: f64,
    /// Recorded inputs still to be pushed, in order (a replay).
    scheduled: std::collections::VecDeque<FeedInput>,
    /// Inputs taken since the owner last collected them.
    recorded: Vec<FeedInput>,
    /// Steps taken, those that ended past the newest sample, and the
    /// furthest past it, s ([`FeedMetrics`]).
    steps: u64,
    extrapolated_steps: u64,
    max_extrapolation_s: f64,
}

/// One motion sample a run's track took, and the step before which it took
/// it (the step index `k` of time `k · step_s`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeedInput {
    pub step: u64,
    pub sample: TrackSample,
}

impl LiveFeed {
    /// A live feed over an empty track that keeps `keep_s` seconds of
    /// samples. Between two samples it blends their local models
    /// ([`Between::LocalModels`]), prompt or delayed: a live feed's
    /// derivatives are often estimates, and a prompt run is between its
    /// two newest samples whenever it steps a little after its time and a
    /// sample ahead of it has arrived.
    pub fn live(keep_s: f64, timeout_s: f64) -> Self {
        Self {
            track: VesselTrack::live(keep_s).between(Between::LocalModels),
            timeout_s,
            playout_delay_s: 0.0,
            scheduled: Default::default(),
            recorded: Vec::new(),
            steps: 0,
            extrapolated_steps: 0,
            max_extrapolation_s: 0.0,
        }
    }

    /// How the run has stood to the feed's samples so far.
    pub fn metrics(&self) -> FeedMetrics {
        FeedMetrics {
            extrapolated_fraction: if self.steps == 0 {
                0.0
            } else {
                self.extrapolated_steps as f64 / self.steps as f64
            },
            max_extrapolation_s: self.max_extrapolation_s,
        }
    }

    /// The same feed with the run `playout_delay_s` behind it (the
    /// caller maps sample times so that they are).
    pub fn delayed(self, playout_delay_s: f64) -> Self {
        Self {
            playout_delay_s,
            ..self
        }
    }

    /// The feed a run recorded, pushed again before the steps it arrived
    /// at. `keep_s`, `timeout_s` and the delay must be the recorded run's.
    pub fn replay(keep_s: f64, timeout_s: f64, inputs: Vec<FeedInput>) -> Self {
        Self {
            scheduled: inputs.into(),
            ..Self::live(keep_s, timeout_s)
        }
    }

    fn take(&mut self, step: u64, sample: TrackSample) -> Result<(), TrackReject> {
        self.track.push(sample)?;
        self.recorded.push(FeedInput { step, sample });
        Ok(())
    }

    /// Pushes the scheduled inputs due before step `k`.
    fn replay_due(&mut self, k: u64) {
        while self.scheduled.front().is_some_and(|i| i.step <= k) {
            if let Some(input) = self.scheduled.pop_front() {
                // A recorded input was accepted once; it is again.
                let _ = self.take(input.step, input.sample);
            }
        }
    }
}

/// One run, stepped by its owner one physics step at a time: the engine of
/// `run_scenario` and of the service's twins. Object-safe so a scheduler
/// can hold runs of every model side by side; nothing on the stepping path
/// allocates (the controllers that still do are listed in docs/control.md).
pub trait TwinStepper: Send {
    fn layout(&self) -> &Layout;
    /// Writes the row at the current time into `row` (`layout().width()`
    /// values), then advances one step unless the run ends there.
    fn step(&mut self, row: &mut [f64]) -> StepStatus;
    /// Time of the next row, s.
    fn t(&self) -> f64;
    /// Steps of the whole run (rows = steps + 1).
    fn total_steps(&self) -> usize;
    fn step_s(&self) -> f64;
    fn fault(&self) -> Option<&Fault>;
    fn design(&self) -> Option<&DesignReport>;
    /// When the last reference comes to rest, s.
    fn reference_end_s(&self) -> f64;
    /// Where each reference starts and ends (for step metrics).
    fn reference_span(&self, coordinate: usize) -> (f64, f64);
    /// Adds a motion sample of the live feed (an error without one).
    fn push_motion(&mut self, sample: TrackSample) -> Result<(), PushError>;
    /// Moves the feed inputs taken since the last call into `out` (none
    /// without a live feed).
    fn take_feed_inputs(&mut self, out: &mut Vec<FeedInput>);
    /// How the run has stood to its live feed's samples (`None` without
    /// one).
    fn feed_metrics(&self) -> Option<FeedMetrics>;
    /// The vessel pose the crane feels at `t` (surge, sway, heave, roll,
    /// pitch, yaw) and where base, rope top and payload stand in the ground
    /// frame at coordinates `q` ([`Plant::schematic`]), for drawing.
    fn schematic(&self, t: f64, q: &[f64]) -> ([f64; 6], [[f64; 3]; 3]);
    /// Stops the run at the current time with a fault (a feed gone stale, a
    /// cancellation the owner wants recorded as a fault).
    fn fail(&mut self, reason: String);
    /// The run as `Any`, for [`step_lanes`] to find runs of one model.
    fn as_any_mut(&mut self) -> &mut dyn std::any::Any;
    /// Whether `other` steps the same plant, model and parameters, now,
    /// but for the payload mass, the friction coefficients and the drag's
    /// factor (`½ ρ c_d S_p`): only such runs step together in lanes
    /// ([`step_lanes`]; `Plant::shares_lanes_with`), so an owner keeps
    /// them side by side.
    fn shares_lanes_with(&self, other: &dyn TwinStepper) -> bool;
    /// The run as `Any`, for [`TwinStepper::shares_lanes_with`].
    fn as_any(&self) -> &dyn std::any::Any;
}

/// Why a motion sample was not taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum PushError {
    #[error("this run has no live feed")]
    NoLiveFeed,
    #[error(transparent)]
    Rejected(#[from] TrackReject),
}

/// Builds the stepper of a scenario; with `live`, the vessel moves as the
/// feed says instead of the scenario's sea.
pub fn stepper(s: &Scenario, live: Option<LiveFeed>) -> Result<Box<dyn TwinStepper>, RunError> {
    let plant = s
        .model
        .build()
        .map_err(|e| BuildError::new(format!("model.{}", e.field), e.reason))?;
    Ok(match plant {
        AnyPlant::LabGantry2d(p) => Box::new(Stepper::new(s, p, live)?),
        AnyPlant::LabGantry3d(p) => Box::new(Stepper::new(s, p, live)?),
        AnyPlant::Gantry2d(p) => Box::new(Stepper::new(s, p, live)?),
        AnyPlant::Gantry3d(p) => Box::new(Stepper::new(s, p, live)?),
        AnyPlant::Boom2d(p) => Box::new(Stepper::new(s, p, live)?),
        AnyPlant::Boom3d(p) => Box::new(Stepper::new(s, p, live)?),
    })
}

struct Stepper<M: CraneModel<N>, const N: usize> {
    plant: Plant<M, N>,
    state: State<N>,
    ctl: Sampled<N>,
    refs: Vec<BoxedProfile>,
    exo: Exogenous<N>,
    live: Option<LiveFeed>,
    roll_refs: Vec<(usize, f64)>,
    changes: Vec<PayloadChange>,
    next_change: usize,
    layout: Layout,
    h: f64,
    k: usize,
    steps: usize,
    u_held: Vec<f64>,
    r: Vec<RefPoint>,
    fault: Option<Fault>,
    ended: bool,
    reference_end_s: f64,
    /// The controller's nominal model has the plant's parameters (no
    /// `controller.nominal`, no payload change yet): its `M`, `h` at the
    /// sample serve the first integration stage.
    share_terms: bool,
    /// The environment of the last integration stage, and its time.
    carried: Option<(f64, Environment<N>)>,
}

/// A step prepared up to its integration ([`Stepper::prepare`]). It lives
/// on the stack for one step; boxing the large variant would allocate on
/// every step.
#[allow(clippy::large_enum_variant)]
enum Prepared<const N: usize> {
    /// The run ended at this row (finished, or faulted before integrating).
    Ended(StepStatus),
    /// The plant is to be stepped from `t`.
    Integrate(Pending<N>),
}

/// A step begun ([`Stepper::begin`]): the environment and setpoint at its
/// time, and what the controller measures there.
struct Begun<const N: usize> {
    env: Environment<N>,
    sp: Setpoint<N>,
    m: Measurement<N>,
}

/// What the integration of a prepared step starts from: its time, the
/// environment there, and whether the controller's `M` and `h` at the
/// sampled state serve the first stage (they stay where the controller
/// keeps them: a copy is 400 bytes a step).
struct Pending<const N: usize> {
    t: f64,
    env: Environment<N>,
    first_from_controller: bool,
}

impl<M: CraneModel<N>, const N: usize> Stepper<M, N>
where
    Plant<M, N>: TryFrom<AnyPlant, Error = AnyPlant>,
{
    fn new(s: &Scenario, plant: Plant<M, N>, live: Option<LiveFeed>) -> Result<Self, RunError> {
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
        let state = State::<N> {
            q: SVector::from_fn(|i, _| s.initial.q[i]),
            qd: SVector::from_fn(|i, _| qd0[i]),
        };
        plant
            .check_state(0.0, &state.q, &state.qd)
            .map_err(|e| BuildError::new("initial", e.to_string()))?;
        for (i, c) in M::COORDINATES.iter().enumerate() {
            let rate_unit = format!("{}/s", c.unit);
            for (field, v, limit, unit) in [
                ("initial.q", state.q[i], MAX_INITIAL_Q, c.unit),
                ("initial.q_dot", state.qd[i], MAX_INITIAL_Q_DOT, &rate_unit),
            ] {
                if v.abs() > limit {
                    return Err(BuildError::new(
                        format!("{field}[{i}]"),
                        format!("{} = {v:?} is beyond {limit:e} {unit} in magnitude", c.name),
                    )
                    .into());
                }
            }
        }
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
        if let Some(feed) = &live {
            build::positive("feed.timeout_s", feed.timeout_s)?;
            let d = feed.playout_delay_s;
            if !(d.is_finite() && (0.0..feed.timeout_s).contains(&d)) {
                return Err(BuildError::new(
                    "feed.playout_delay_s",
                    format!("must be in [0, timeout_s = {} s)", feed.timeout_s),
                )
                .into());
            }
        }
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
        let reference_end_s = refs.iter().map(|p| p.duration()).fold(0.0, f64::max);
        let target_q = SVector::from_fn(|i, _| {
            refs.get(i)
                .map_or(state.q[i], |p| p.at(reference_end_s).position)
        });
        let period = s.controller.period_s;
        if period.is_finite() && (period < s.step_s * (1.0 - 1e-9) || period > MAX_CONTROL_PERIOD_S)
        {
            // Shorter than the step it cannot sample; longer, the crane is
            // left open loop for most of a swing.
            return Err(BuildError::new(
                "controller.period_s",
                format!(
                    "must be between the step ({} s) and {MAX_CONTROL_PERIOD_S} s, got {period}",
                    s.step_s
                ),
            )
            .into());
        }
        let ctl = build::controller(&s.controller, &plant, &state.q, &target_q)?;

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

        let h = s.step_s;
        let steps_f = (s.duration_s / h).round();
        if steps_f > MAX_STEPS as f64 {
            return Err(BuildError::new(
                "duration_s",
                format!("duration_s / step_s = {steps_f} steps; at most {MAX_STEPS} are allowed"),
            )
            .into());
        }
        let inputs = actuators.len();
        Ok(Self {
            layout: Layout {
                model: M::KIND.to_string(),
                controller: ctl.law().kind().to_string(),
                coordinates,
                actuators,
                signal_names,
                columns,
            },
            plant,
            state,
            ctl,
            refs,
            exo,
            live,
            roll_refs,
            changes,
            next_change: 0,
            h,
            k: 0,
            steps: steps_f as usize,
            u_held: vec![0.0; inputs],
            r: vec![RefPoint::default(); N],
            fault: None,
            ended: false,
            reference_end_s,
            share_terms: s.controller.nominal.is_none(),
            carried: None,
        })
    }

    /// Everything of a step up to the integration: the run's end, payload
    /// changes, the feed's staleness, the references, the controller's
    /// sample, and the row at `t`. What is left is the plant's RK4 step
    /// from `t`, by [`Self::integrate`] or, for a group of runs, over
    /// lanes ([`lanes`]).
    fn prepare(&mut self, row: &mut [f64]) -> Prepared<N> {
        match self.begin() {
            Err(ended) => Prepared::Ended(ended),
            Ok(begun) => self.finish(row, &begun, None),
        }
    }

    /// [`Self::prepare`] up to the controller's sample: the run's end
    /// (`Err`, with its status, once it has ended), payload changes, the
    /// feed's staleness, the environment and the references at `t`.
    #[inline(always)]
    fn begin(&mut self) -> Result<Begun<N>, StepStatus> {
        let t = self.k as f64 * self.h;
        if self.ended {
            // Past the end: repeat nothing, say why it ended.
            return Err(if self.fault.is_some() {
                StepStatus::Faulted
            } else {
                StepStatus::Finished
            });
        }
        while self.next_change < self.changes.len() && self.changes[self.next_change].t_s <= t {
            // Validated in `new`.
            let _ = self
                .plant
                .model
                .set_payload_mass(self.changes[self.next_change].mass_kg);
            self.next_change += 1;
            self.share_terms = false;
        }
        if let Some(feed) = &mut self.live {
            feed.replay_due(self.k as u64);
            let newest = feed.track.newest_t().unwrap_or(f64::NEG_INFINITY);
            let silent_s = t + feed.playout_delay_s - newest;
            if newest.is_finite() {
                // The step's last stage is at t + h.
                let ahead_s = t + self.h - newest;
                feed.steps += 1;
                if ahead_s > 0.0 {
                    feed.extrapolated_steps += 1;
                    feed.max_extrapolation_s = feed.max_extrapolation_s.max(ahead_s);
                }
            }
            if silent_s > feed.timeout_s && self.fault.is_none() {
                self.fault = Some(Fault {
                    t_s: t,
                    reason: if newest.is_finite() {
                        format!(
                            "feed: stale, no motion sample for {silent_s:.3} s (timeout {} s)",
                            feed.timeout_s
                        )
                    } else {
                        "feed: no motion sample received".to_string()
                    },
                });
            }
        }
        // The last stage of the previous step was at this time when
        // `k h + h` rounds to `(k + 1) h` (two steps in three): a synthetic
        // sea is a function of time alone, so its value then is its value
        // now. A live track may have taken samples since: evaluate afresh.
        let env = match self.carried.take() {
            Some((tc, env)) if tc == t && self.live.is_none() => env,
            _ => Self::environment(&self.exo, &self.live, t),
        };
        for (ri, p) in self.r.iter_mut().zip(self.refs.iter()) {
            *ri = p.at(t);
        }
        for &(i, gain) in &self.roll_refs {
            self.r[i] = RefPoint {
                position: gain * env.vessel.pose.roll,
                velocity: gain * env.vessel.rate.roll,
                acceleration: gain * env.vessel.acceleration.roll,
            };
        }
        let sp = Setpoint {
            q: SVector::from_fn(|i, _| self.r[i].position),
            qd: SVector::from_fn(|i, _| self.r[i].velocity),
            qdd: SVector::from_fn(|i, _| self.r[i].acceleration),
        };
        let m = Measurement {
            t,
            q: self.state.q,
            qd: self.state.qd,
            vessel: env.vessel,
        };
        Ok(Begun { env, sp, m })
    }

    /// Whether this step's controller sample may take its nominal pass
    /// from the caller ([`GivenPass`]): a sample is due, the law asks for
    /// exactly the pass a plant evaluates, and its nominal model is this
    /// plant.
    fn takes_given_pass(&self, begun: &Begun<N>) -> bool {
        self.fault.is_none()
            && self.share_terms
            && self.ctl.due(begun.m.t)
            && self.ctl.law().samples_terms_and_ground_sway()
    }

    /// The rest of [`Self::prepare`] after [`Self::begin`]: the
    /// controller's sample (with its nominal pass `given`, if evaluated
    /// for it), the row, and whether the run ends here.
    #[inline(always)]
    fn finish(
        &mut self,
        row: &mut [f64],
        begun: &Begun<N>,
        given: Option<GivenPass<'_, N>>,
    ) -> Prepared<N> {
        let Begun { env, sp, m } = begun;
        let t = m.t;
        if self.fault.is_none() {
            match self.ctl.output_given(m, sp, given) {
                Ok(u) => self.u_held.copy_from_slice(u),
                Err(e) => {
                    self.fault = Some(Fault {
                        t_s: t,
                        reason: format!("controller: {e}"),
                    });
                }
            }
        }
        let vessel = self
            .plant
            .effective_vessel(t, &env.vessel)
            .unwrap_or(env.vessel);
        let sway = self.plant.ground_sway(&self.state.q, &vessel);
        let o = self.layout.offsets();
        row[0] = t;
        for i in 0..N {
            row[o.q + i] = self.state.q[i];
            row[o.q_dot + i] = self.state.qd[i];
            row[o.q_ref + i] = sp.q[i];
        }
        row[o.u..o.u + self.u_held.len()].copy_from_slice(&self.u_held);
        row[o.sway] = sway[0];
        row[o.sway + 1] = sway[1];
        let sig = self.ctl.law().signals();
        for j in 0..self.layout.signal_names.len() {
            row[o.signals + j] = sig.get(j).copied().unwrap_or(f64::NAN);
        }
        if self.fault.is_some() {
            self.ended = true;
            return Prepared::Ended(StepStatus::Faulted);
        }
        if self.k == self.steps {
            self.ended = true;
            return Prepared::Ended(StepStatus::Finished);
        }
        let first_from_controller = self.share_terms
            && self
                .ctl
                .law()
                .inertial_terms()
                .is_some_and(|s| s.belong_to(m));
        Prepared::Integrate(Pending {
            t,
            env: *env,
            first_from_controller,
        })
    }

    /// The plant's RK4 step from a prepared step's `t`, with the
    /// controller's hold.
    fn integrate(&mut self, pending: Pending<N>) -> StepStatus {
        let Pending {
            t,
            env,
            first_from_controller,
        } = pending;
        let mut first = self
            .ctl
            .law()
            .inertial_terms()
            .filter(|_| first_from_controller)
            .map(|s| &s.terms);
        // The first RK4 stage is at t: start from the environment just
        // computed; the two mid-point stages share one evaluation.
        let (exo, live, plant, u_held) = (&self.exo, &self.live, &self.plant, &self.u_held);
        let (q0, qd0) = (self.state.q, self.state.qd);
        let mut cached = (t, env);
        let mut system = |ts: f64, q: &SVector<f64, N>, qd: &SVector<f64, N>| {
            if ts != cached.0 {
                cached = (ts, Self::environment(exo, live, ts));
            }
            // The first stage is at the sampled state exactly.
            let terms = first.take().filter(|_| ts == t && *q == q0 && *qd == qd0);
            plant.acceleration_given(ts, q, qd, u_held, &cached.1, terms)
        };
        let stepped = Rk4.step(&mut system, t, self.h, &mut self.state);
        self.carried = Some(cached);
        if let Err(e) = stepped {
            self.fault = Some(Fault {
                t_s: t,
                reason: format!("plant: {e}"),
            });
            self.ended = true;
            return StepStatus::Faulted;
        }
        self.k += 1;
        StepStatus::Continue
    }

    fn environment(exo: &Exogenous<N>, live: &Option<LiveFeed>, t: f64) -> Environment<N> {
        let mut env = exo.at(t);
        if let Some(feed) = live {
            env.vessel = feed.track.state_at(t);
        }
        env
    }
}

impl<M: CraneModel<N>, const N: usize> TwinStepper for Stepper<M, N>
where
    Plant<M, N>: TryFrom<AnyPlant, Error = AnyPlant>,
{
    fn layout(&self) -> &Layout {
        &self.layout
    }

    fn step(&mut self, row: &mut [f64]) -> StepStatus {
        match self.prepare(row) {
            Prepared::Ended(status) => status,
            Prepared::Integrate(pending) => self.integrate(pending),
        }
    }

    fn t(&self) -> f64 {
        self.k as f64 * self.h
    }

    fn total_steps(&self) -> usize {
        self.steps
    }

    fn step_s(&self) -> f64 {
        self.h
    }

    fn fault(&self) -> Option<&Fault> {
        self.fault.as_ref()
    }

    fn design(&self) -> Option<&DesignReport> {
        self.ctl.law().design()
    }

    fn reference_end_s(&self) -> f64 {
        self.reference_end_s
    }

    fn reference_span(&self, coordinate: usize) -> (f64, f64) {
        match self.refs.get(coordinate) {
            Some(p) => (p.at(0.0).position, p.at(p.duration()).position),
            None => (0.0, 0.0),
        }
    }

    fn push_motion(&mut self, sample: TrackSample) -> Result<(), PushError> {
        let k = self.k as u64;
        match &mut self.live {
            Some(feed) => Ok(feed.take(k, sample)?),
            None => Err(PushError::NoLiveFeed),
        }
    }

    fn schematic(&self, t: f64, q: &[f64]) -> ([f64; 6], [[f64; 3]; 3]) {
        let env = Self::environment(&self.exo, &self.live, t);
        let vessel = self
            .plant
            .effective_vessel(t, &env.vessel)
            .unwrap_or(VesselState::STILL);
        let q = SVector::<f64, N>::from_fn(|i, _| q.get(i).copied().unwrap_or(0.0));
        (vessel.pose.to_array(), self.plant.schematic(&q, &vessel))
    }

    fn take_feed_inputs(&mut self, out: &mut Vec<FeedInput>) {
        if let Some(feed) = &mut self.live {
            out.append(&mut feed.recorded);
        }
    }

    fn feed_metrics(&self) -> Option<FeedMetrics> {
        self.live.as_ref().map(LiveFeed::metrics)
    }

    fn as_any_mut(&mut self) -> &mut dyn std::any::Any {
        self
    }

    fn shares_lanes_with(&self, other: &dyn TwinStepper) -> bool {
        other
            .as_any()
            .downcast_ref::<Self>()
            .is_some_and(|o| self.plant.shares_lanes_with(&o.plant))
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }

    fn fail(&mut self, reason: String) {
        if self.fault.is_none() {
            self.fault = Some(Fault {
                t_s: self.t(),
                reason,
            });
        }
    }
}
