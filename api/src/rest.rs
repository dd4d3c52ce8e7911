//! The REST documents of `cranetwin serve` (`/api/v1`). Each request type
//! carries a working example (posted by the end-to-end tests from the
//! OpenAPI document). Nested physics documents (model, controller, sea,
//! wind, scenario) are the scenario-file types of `cranetwin-twin`; the
//! OpenAPI document describes them as objects and points to
//! `docs/api.md` and the README's scenario schema.

use std::collections::BTreeMap;

use cranetwin_dynamics::signal::Signal;
use cranetwin_dynamics::spec::ModelSpec;
use cranetwin_dynamics::vessel::RegularWaves;
use cranetwin_twin::scenario::{ControllerSpec, Scenario};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use utoipa::ToSchema;

use crate::feed::MotionSample;

/// Where a twin's vessel motion comes from.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum MotionSource {
    /// A vessel at rest (quay, calm harbour).
    #[default]
    Still,
    /// A sine per degree of freedom, as in the thesis.
    Regular {
        #[schema(value_type = Object)]
        waves: RegularWaves,
    },
    /// A live feed on a Zenoh key (format v1, `docs/api.md`); default key
    /// `vessels/<vessel>/motion`. A run faults when the feed is silent for
    /// longer than `timeout_s`.
    Zenoh {
        #[serde(default, skip_serializing_if = "Option::is_none")]
        key: Option<String>,
        #[serde(default = "default_feed_timeout")]
        timeout_s: f64,
        /// How far a run stays behind the feed, s, in `[0, timeout_s)`
        /// (default 0): with a delay longer than the feed's latency and
        /// sample period, the run's vessel moves between samples that
        /// have arrived instead of extrapolating past the newest one.
        #[serde(default, skip_serializing_if = "is_zero")]
        playout_delay_s: f64,
        #[serde(default, skip_serializing_if = "SensorOptions::is_default")]
        sensor: SensorOptions,
    },
    /// A live feed pushed in batches to `POST /api/v1/twins/{id}/feed`
    /// (format v1 JSON), or as the sensor's own bytes to
    /// `POST /api/v1/twins/{id}/feed/raw`.
    Rest {
        #[serde(default = "default_feed_timeout")]
        timeout_s: f64,
        /// As for `zenoh`.
        #[serde(default, skip_serializing_if = "is_zero")]
        playout_delay_s: f64,
        #[serde(default, skip_serializing_if = "SensorOptions::is_default")]
        sensor: SensorOptions,
    },
    /// A recorded series replayed: rows `[t_s, heave_m, roll_rad,
    /// pitch_rad, yaw_rad]`, `t_s` from 0.
    Replay { samples: Vec<[f64; 5]> },
    /// An irregular sea from a wave spectrum or a sea state and the
    /// vessel's RAOs, seeded (docs/sea.md): `{"spectrum": {"kind":
    /// "jonswap", "hs_m": 2.5, "tp_s": 9.0, "gamma": 3.3}, "heading_rad":
    /// 0.52, "vessel": "supply", "seed": 1}` or `{"sea_state": 4, ...}`.
    Irregular {
        #[schema(value_type = Object)]
        sea: cranetwin_sea::SeaSpec,
        /// Where the crane base stands relative to the RAOs' reference
        /// point, vessel frame (x forward, y port, z up), m; the motion is
        /// moved there exactly (all six degrees of freedom).
        #[serde(default)]
        crane_position_m: [f64; 3],
    },
    /// The live feed a stored run received, replayed bit for bit: each
    /// sample is taken before the same physics step as in that run, so the
    /// vessel moves exactly as it did then, under this twin's controller
    /// (the same sea against another controller). The run must have run on
    /// a `zenoh` or `rest` source and taken a sample; its timeout applies.
    /// A create or PATCH that names a run which does not exist, is itself
    /// a replay or has no feed to replay is refused (422,
    /// `motion.run_id`), and the run cannot be deleted while a twin
    /// replays it.
    Recorded { run_id: String },
}

/// What a live feed's messages are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum FeedFormat {
    /// cranetwin's feed format v1: one JSON sample per message.
    #[default]
    Json,
    /// TSS1 (no timestamp: the service stamps the arrival).
    Tss1,
    /// Kongsberg Seatex `$PSXN,20` (quality) and `$PSXN,23` (no timestamp).
    Psxn,
    /// iXblue `$PHTRO` (roll, pitch) with `$PHLIN` (heave); no timestamp.
    Phtro,
    /// `$PASHR` (UTC time of day, heading, roll, pitch, heave).
    Pashr,
    /// Kongsberg KM Binary `#KMB` datagrams (UTC time, rates).
    Kmb,
}

impl FeedFormat {
    /// The MRU format, or `None` for cranetwin's JSON.
    pub fn mru(self) -> Option<cranetwin_mru::Format> {
        use cranetwin_mru::Format;
        match self {
            FeedFormat::Json => None,
            FeedFormat::Tss1 => Some(Format::Tss1),
            FeedFormat::Psxn => Some(Format::Psxn),
            FeedFormat::Phtro => Some(Format::Phtro),
            FeedFormat::Pashr => Some(Format::Pashr),
            FeedFormat::Kmb => Some(Format::Kmb),
        }
    }
}

/// How to read a live feed's sensor: its format and sign conventions,
/// where it is mounted, and how to estimate what it does not measure.
/// Everything is optional; the default is the JSON format v1 at the crane
/// base with rates from the parabola through neighbouring samples (an MRU
/// format's default estimator is below).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SensorOptions {
    #[serde(default)]
    pub format: FeedFormat,
    /// The sensor's signs where they differ from its format's documented
    /// ones (`heave_positive`: `up`|`down`, `roll_positive`:
    /// `port_up`|`starboard_up`, `pitch_positive`: `bow_up`|`bow_down`,
    /// `heading_offset_rad`); MRU formats only. See docs/mru-formats.md.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Object>)]
    pub conventions: Option<cranetwin_mru::Conventions>,
    /// The MRU's position relative to the crane base in the vessel frame
    /// (x forward, y port, z up), m: its heave is moved to the crane base.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lever_arm_m: Option<[f64; 3]>,
    /// Estimates rates and accelerations for samples without them: one
    /// estimator per channel, `{"heave": E, "roll": E, "pitch": E, "yaw":
    /// E}` with `E` `{"kind": "levant", "lipschitz": L}` or `{"kind":
    /// "savitzky_golay", "window": W, "order": 2|3}` or `{"kind":
    /// "savitzky_golay", "span_s": S, "order": 2|3}` (docs/differentiator.md).
    /// Default: for an MRU format (quantised), the order-3 fit over the last
    /// 0.5 s, heading unwrapped; for JSON, the parabola through each sample
    /// and its neighbours.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Object>)]
    pub rate_estimator: Option<cranetwin_mru::differentiator::ChannelBankConfig>,
}

impl SensorOptions {
    pub fn is_default(&self) -> bool {
        *self == SensorOptions::default()
    }
}

pub fn default_feed_timeout() -> f64 {
    1.0
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// The timing of a live feed: how long it may stay silent, and how far a
/// run stays behind it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeedTiming {
    pub timeout_s: f64,
    pub playout_delay_s: f64,
}

impl MotionSource {
    /// Live sources are paced to the wall clock, always.
    pub fn is_live(&self) -> bool {
        matches!(self, MotionSource::Zenoh { .. } | MotionSource::Rest { .. })
    }

    /// The feed timing of a live source (`zenoh`, `rest`).
    pub fn feed_timing(&self) -> Option<FeedTiming> {
        match self {
            MotionSource::Zenoh {
                timeout_s,
                playout_delay_s,
                ..
            }
            | MotionSource::Rest {
                timeout_s,
                playout_delay_s,
                ..
            } => Some(FeedTiming {
                timeout_s: *timeout_s,
                playout_delay_s: *playout_delay_s,
            }),
            _ => None,
        }
    }
}

/// How a transfer's reference is planned, per moved coordinate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Planner {
    /// A quintic smooth step of the given duration (Sec. 6.3).
    SmoothStep { duration_s: f64 },
    /// Jerk-limited profile (industrial drives), optionally zero-vibration
    /// shaped for the pendulum at the rope length the transfer ends at.
    JerkLimited {
        max_velocity: f64,
        max_acceleration: f64,
        max_jerk: f64,
        #[serde(default)]
        zv_shaping: bool,
    },
}

impl Default for Planner {
    fn default() -> Self {
        Planner::SmoothStep { duration_s: 10.0 }
    }
}

/// The sway reference of a transfer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum SwayReference {
    /// Swing angles held at zero in the model's frame.
    #[default]
    Zero,
    /// Swing angles follow the vessel's roll (payload vertical in the
    /// ground frame, Sec. 5.3.1).
    VesselRoll,
}

/// Planning defaults of a twin, used when a transfer names none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PlanningDefaults {
    #[serde(default)]
    pub planner: Planner,
    /// Time the run goes on after the reference comes to rest, s.
    #[serde(default = "default_settle")]
    pub settle_s: f64,
    #[serde(default)]
    pub sway_reference: SwayReference,
}

fn default_settle() -> f64 {
    10.0
}

impl Default for PlanningDefaults {
    fn default() -> Self {
        Self {
            planner: Planner::default(),
            settle_s: default_settle(),
            sway_reference: SwayReference::Zero,
        }
    }
}

fn default_step() -> f64 {
    1e-3
}
fn default_rate() -> f64 {
    20.0
}

/// The body of `POST /api/v1/twins`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "name": "Crane 1, MV Atlas",
    "vessel": "mv-atlas",
    "model": {"kind": "gantry_2d"},
    "initial_q": [0.0, 7.0, 0.0],
    "motion": {"kind": "regular", "waves": {
        "heave": [{"amplitude": 0.02, "angular_frequency_rad_s": 1.25, "phase_rad": 0.0}],
        "roll": [{"amplitude": 0.05, "angular_frequency_rad_s": 1.0, "phase_rad": 0.0}]}},
    "controller": {"period_s": 0.01, "law": {"kind": "pid", "gains": [
        {"kp": 40000.0, "ki": 1000.0, "kd": 30000.0},
        {"kp": 400000.0, "ki": 10000.0, "kd": 200000.0}]}},
    "planning": {"planner": {"kind": "smooth_step", "duration_s": 8.0}, "settle_s": 5.0}
}))]
pub struct TwinCreate {
    /// A display name.
    pub name: String,
    /// The vessel's key chunk (letters, digits, `-`, `_`, `.`).
    pub vessel: String,
    #[schema(value_type = Object)]
    pub model: ModelSpec,
    /// Where the crane stands when the twin is created, in the model's
    /// coordinates and units.
    pub initial_q: Vec<f64>,
    #[serde(default)]
    pub motion: MotionSource,
    /// Horizontal wind `[x, y]` in the ground frame, m/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Vec<Object>>)]
    pub wind_velocity_m_s: Option<[Signal; 2]>,
    /// Or a mean wind with gusts from a gust spectrum (docs/sea.md):
    /// `{"mean_speed_m_s": 12, "direction_rad": 1.57, "gust": {"kind":
    /// "npd"}, "seed": 3}`. Not together with `wind_velocity_m_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Object>)]
    pub wind: Option<cranetwin_sea::WindSpec>,
    #[schema(value_type = Object)]
    pub controller: ControllerSpec,
    /// Physics step (RK4), s.
    #[serde(default = "default_step")]
    pub step_s: f64,
    /// Samples stored per second of a run.
    #[serde(default = "default_rate")]
    pub record_hz: f64,
    /// State messages per second on Zenoh and SSE.
    #[serde(default = "default_rate")]
    pub telemetry_hz: f64,
    #[serde(default)]
    pub planning: PlanningDefaults,
}

/// The body of `PATCH /api/v1/twins/{id}` (only while the twin is idle or
/// faulted; a faulted twin becomes idle). Absent fields are unchanged.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "controller": {"period_s": 0.01, "law": {"kind": "pid", "gains": [
        {"kp": 50000.0, "ki": 1000.0, "kd": 35000.0},
        {"kp": 400000.0, "ki": 10000.0, "kd": 200000.0}]}}
}))]
pub struct TwinUpdate {
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    #[schema(value_type = Option<Object>)]
    pub controller: Option<ControllerSpec>,
    #[serde(default)]
    pub motion: Option<MotionSource>,
    #[serde(default)]
    #[schema(value_type = Option<Vec<Object>>)]
    pub wind_velocity_m_s: Option<[Signal; 2]>,
    /// Or a mean wind with gusts from a gust spectrum (docs/sea.md):
    /// `{"mean_speed_m_s": 12, "direction_rad": 1.57, "gust": {"kind":
    /// "npd"}, "seed": 3}`. Not together with `wind_velocity_m_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Object>)]
    pub wind: Option<cranetwin_sea::WindSpec>,
    #[serde(default)]
    pub planning: Option<PlanningDefaults>,
    /// Where the crane stands now (moves an idle twin without a run).
    #[serde(default)]
    pub current_q: Option<Vec<f64>>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum TwinState {
    Idle,
    Running,
    Faulted,
}

impl TwinState {
    pub fn as_str(self) -> &'static str {
        match self {
            TwinState::Idle => "idle",
            TwinState::Running => "running",
            TwinState::Faulted => "faulted",
        }
    }

    pub fn parse(s: &str) -> Option<TwinState> {
        match s {
            "idle" => Some(TwinState::Idle),
            "running" => Some(TwinState::Running),
            "faulted" => Some(TwinState::Faulted),
            _ => None,
        }
    }
}

/// Samples a twin's live feed took and refused.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
pub struct FeedCounters {
    pub accepted: u64,
    /// Of the accepted, those the sensor marked degraded (usable with
    /// reduced accuracy: settling, aiding lost).
    #[serde(default)]
    pub degraded: u64,
    /// Refused samples by reason (`malformed`, `not_finite`,
    /// `out_of_order`, `duplicate`, `invalid`, `unsupported_version`, and
    /// the MRU decoders' `bad_checksum`, `truncated`, … of docs/api.md).
    pub rejected: BTreeMap<String, u64>,
    /// Sender time of the newest accepted sample, s since the Unix epoch.
    pub newest_time_s: Option<f64>,
    /// Over the last 64 accepted samples: the longest a sample took from
    /// its time to its arrival on the service's clock, s (0 for samples
    /// stamped on arrival; below 0 when the sender's clock runs ahead)...
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recent_max_latency_s: Option<f64>,
    /// ...and the longest interval between two samples' times, s. A run
    /// whose `playout_delay_s` exceeds their sum (with a margin for
    /// jitter) moves between samples that have arrived.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recent_max_interval_s: Option<f64>,
    /// The estimator that gives rates and accelerations to the feed's
    /// samples that carry none, in the form of `motion.sensor.rate_estimator`:
    /// the twin's own, or its format's default (an MRU format's order-3 fit
    /// over 0.5 s). Absent when samples without rates go to the track as
    /// they came (cranetwin's JSON, no estimator named) and for sources
    /// that are not live.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Object>)]
    pub rate_estimator: Option<cranetwin_mru::differentiator::ChannelBankConfig>,
}

/// A twin as the service reports it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Twin {
    pub id: String,
    #[serde(flatten)]
    pub spec: TwinCreate,
    /// Where the crane stands now (the end of its last run).
    pub current_q: Vec<f64>,
    pub state: TwinState,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fault_reason: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub current_run: Option<String>,
    /// Zenoh keys of this twin.
    pub keys: TwinKeys,
    pub feed: FeedCounters,
    /// Where the crane at `current_q` stands on a still vessel, for drawing
    /// it at rest: base, rope top, payload in the ground frame (x forward,
    /// y port, z up), m; as the telemetry's `schematic_m`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub schematic_m: Option<Schematic>,
    /// The newest telemetry of the twin's current or last run (run time
    /// and sway in the ground frame), so a fleet view needs no stream per
    /// twin; absent before its first run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub latest: Option<LatestState>,
    /// RFC 3339, UTC.
    pub created_at: String,
    pub updated_at: String,
}

/// The newest state message's time and ground sway.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct LatestState {
    /// Run time, s.
    pub t_s: f64,
    /// δ1, δ2, rad.
    pub sway_ground_rad: [f64; 2],
}

/// Three points of a crane in the ground frame, m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Schematic {
    pub base: [f64; 3],
    pub rope_top: [f64; 3],
    pub payload: [f64; 3],
}

/// The Zenoh keys a twin uses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TwinKeys {
    pub state: String,
    pub events: String,
    pub status: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feed: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TwinList {
    pub items: Vec<Twin>,
    pub total: u64,
    pub limit: u64,
    pub offset: u64,
}

/// How a run is paced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Pace {
    /// Simulated time follows the wall clock (required for live feeds).
    #[default]
    Realtime,
    /// As fast as the machine allows (synthetic seas only).
    Fast,
}

/// The body of `POST /api/v1/twins/{id}/transfers`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "target": {"y": 5.0, "l": 6.0},
    "planner": {"kind": "smooth_step", "duration_s": 8.0},
    "settle_s": 4.0,
    "pace": "fast"
}))]
pub struct TransferRequest {
    /// Target per actuated coordinate, by the model's coordinate name (in
    /// its unit); coordinates not named hold where they are.
    pub target: BTreeMap<String, f64>,
    /// Default: the twin's planning defaults.
    #[serde(default)]
    pub planner: Option<Planner>,
    #[serde(default)]
    pub settle_s: Option<f64>,
    #[serde(default)]
    pub sway_reference: Option<SwayReference>,
    #[serde(default)]
    pub pace: Pace,
}

/// The body of `POST /api/v1/simulations`: a scenario file, run without a
/// standing twin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "scenario": {
        "name": "what-if",
        "model": {"kind": "gantry_2d"},
        "initial": {"q": [0.0, 7.0, 0.0]},
        "duration_s": 5.0,
        "reference": [
            {"kind": "smooth_step", "from": 0.0, "to": 2.0, "duration_s": 4.0},
            {"kind": "hold", "value": 7.0},
            {"kind": "hold", "value": 0.0}],
        "controller": {"period_s": 0.01, "law": {"kind": "pid", "gains": [
            {"kp": 40000.0, "ki": 1000.0, "kd": 30000.0},
            {"kp": 400000.0, "ki": 10000.0, "kd": 200000.0}]}}
    },
    "pace": "fast"
}))]
pub struct SimulationRequest {
    #[schema(value_type = Object)]
    pub scenario: Scenario,
    /// Default `fast`; the scenario's `record_every` sets what is stored.
    #[serde(default = "fast")]
    pub pace: Pace,
}

fn fast() -> Pace {
    Pace::Fast
}

/// `202 Accepted` for a transfer or a simulation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RunAccepted {
    pub run_id: String,
    /// Where to follow it: `/api/v1/runs/{run_id}`.
    pub location: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum RunStatus {
    Running,
    Finished,
    Faulted,
    Cancelled,
    /// The service shut down during the run.
    Stopped,
    /// The service died during the run (found at the next start).
    Interrupted,
}

impl RunStatus {
    pub fn as_str(self) -> &'static str {
        match self {
            RunStatus::Running => "running",
            RunStatus::Finished => "finished",
            RunStatus::Faulted => "faulted",
            RunStatus::Cancelled => "cancelled",
            RunStatus::Stopped => "stopped",
            RunStatus::Interrupted => "interrupted",
        }
    }

    pub fn parse(s: &str) -> Option<RunStatus> {
        [
            RunStatus::Running,
            RunStatus::Finished,
            RunStatus::Faulted,
            RunStatus::Cancelled,
            RunStatus::Stopped,
            RunStatus::Interrupted,
        ]
        .into_iter()
        .find(|r| r.as_str() == s)
    }
}

/// A run (a transfer on a twin, or a simulation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Run {
    pub id: String,
    /// The twin a transfer ran on, kept after the twin is deleted (absent
    /// for a simulation, and for a transfer whose twin was deleted before
    /// the store kept the id: version 3 of its schema).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub twin_id: Option<String>,
    /// The transfer's twin has been deleted: `twin_id` names a twin that is
    /// gone (a twin created since under the id is another twin).
    #[serde(default)]
    pub twin_deleted: bool,
    /// `transfer` or `simulation`.
    pub kind: String,
    pub status: RunStatus,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fault_reason: Option<String>,
    pub pace: Pace,
    /// Simulated time reached, s.
    pub simulated_s: f64,
    /// Planned length, s.
    pub duration_s: f64,
    /// `simulated_s / duration_s`.
    pub progress: f64,
    /// Stored samples.
    pub sample_count: u64,
    /// Channel names of the trajectory.
    pub columns: Vec<String>,
    /// The run's metrics (see README, `cranetwin simulate`), when finished.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Object>)]
    pub metrics: Option<Value>,
    /// The scenario the run executes.
    #[schema(value_type = Object)]
    pub scenario: Value,
    /// The seed of the run's random parts: the irregular sea's, else the
    /// gusty wind's, else 0 (nothing random). The scenario holds both.
    #[serde(default)]
    pub seed: u64,
    pub created_at: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub finished_at: Option<String>,
    /// The sender-clock time a transfer's run time 0 stands for, s since
    /// the Unix epoch: when it was planned on the service's clock, less
    /// its feed's `playout_delay_s`. `t_run = t_sender − epoch_unix_s` for
    /// live-feed samples (and what a synthetic sea needs to line up with a
    /// recorded one). Once the run is stored.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub epoch_unix_s: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RunList {
    pub items: Vec<Run>,
    pub total: u64,
    pub limit: u64,
    pub offset: u64,
}

/// `GET /api/v1/runs/{id}/trajectory?format=json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Trajectory {
    pub run_id: String,
    pub columns: Vec<String>,
    /// One array per sample, in `columns` order.
    pub rows: Vec<Vec<f64>>,
    /// Samples in the window before decimation.
    pub total_in_window: u64,
    /// Every k-th sample was kept (and the last).
    pub decimated: bool,
}

/// The body of `POST /api/v1/twins/{id}/feed`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"samples": [
    {"version": 1, "time_s": 1765765200.00, "heave_m": 0.10, "roll_rad": 0.010, "pitch_rad": 0.0},
    {"version": 1, "time_s": 1765765200.05, "heave_m": 0.11, "roll_rad": 0.011, "pitch_rad": 0.0}
]}))]
pub struct FeedBatch {
    #[schema(value_type = Vec<Object>)]
    pub samples: Vec<MotionSample>,
}

/// A refused sample of a batch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct FeedRejection {
    pub index: usize,
    pub reason: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct FeedResult {
    pub accepted: usize,
    pub rejected: Vec<FeedRejection>,
}

/// RFC 9457 problem details; `field` names the offending input.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Problem {
    #[serde(rename = "type")]
    pub type_: String,
    pub title: String,
    pub status: u16,
    pub detail: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
}
