//! The twins and runs this node hosts, in memory. The store is the record;
//! this is the live view (state, current run, feed counters, live
//! streams). Locks here are held for a few field copies, never across an
//! `.await` and never by the stepping loop per step (a worker takes a
//! run's locks once per tick).

use std::collections::{BTreeMap, HashMap, VecDeque};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, RwLock};

use cranetwin_api::bus;
use cranetwin_api::feed::{MotionSample, RejectReason};
use cranetwin_api::rest::{
    FeedCounters, LatestState, MotionSource, Pace, Schematic, Twin, TwinCreate, TwinKeys, TwinState,
};
use cranetwin_dynamics::VesselState;
use cranetwin_twin::track::TrackSample;
use serde::{Deserialize, Serialize};
use tokio::sync::broadcast;

use cranetwin_store::rfc3339_utc;

use super::sensor::SensorPipeline;

/// What the store keeps of a twin in `spec_json`: its configuration and
/// where the crane stands.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StoredTwin {
    pub spec: TwinCreate,
    pub current_q: Vec<f64>,
}

/// `latest` before any telemetry (a NaN payload no f64 arithmetic makes).
const NO_SAMPLE: u64 = 0x7ff8_dead_beef_0001;

/// Samples of a live feed kept while no run is active, so that a run starts
/// on the recent motion (and a stale feed refuses the start).
const RECENT_SAMPLES: usize = 64;

/// A twin's mutable part.
#[derive(Debug)]
pub struct TwinInner {
    pub spec: TwinCreate,
    pub current_q: Vec<f64>,
    pub state: TwinState,
    pub fault_reason: Option<String>,
    pub current_run: Option<Arc<ActiveRun>>,
    pub created_at_ms: i64,
    pub updated_at_ms: i64,
    pub feed: FeedCounters,
    /// Newest accepted sender time, s (order and duplicate checks).
    pub feed_newest_s: Option<f64>,
    pub recent: VecDeque<MotionSample>,
    /// How long each of `recent` took from its time to its arrival, s.
    pub recent_latency_s: VecDeque<f64>,
    /// Decoding, estimation and lever arm of the twin's feed.
    pub sensor: SensorPipeline,
    /// Scratch for decoded messages (kept to avoid an allocation each).
    decoded: Vec<Result<MotionSample, RejectReason>>,
    /// Set by a DELETE while it removes the twin from the store: no
    /// transfer starts on it meanwhile.
    pub deleting: bool,
    /// Set by a PATCH while it stores the twin's new document: no
    /// transfer, deletion or other change starts meanwhile, so what the
    /// store holds and what the twin runs are the same.
    pub changing: bool,
}

/// One twin.
#[derive(Debug)]
pub struct TwinEntry {
    pub id: String,
    pub vessel: String,
    pub inner: Mutex<TwinInner>,
    /// Telemetry and run events for SSE clients (JSON text).
    pub live: broadcast::Sender<LiveMessage>,
    /// The newest telemetry's run time and ground sway (f64 bits), written
    /// by the worker at the telemetry rate without a lock, read by the
    /// twin's document: a fleet view of hundreds of twins needs no stream
    /// per twin.
    latest: [AtomicU64; 3],
    /// Held by whoever stores this twin's document (spec, position, state)
    /// from memory: a PATCH from its store write to its change in memory,
    /// a run's end from reading the twin to its write. A write that waited
    /// for a locked database therefore cannot overwrite a newer one with
    /// what it read before it waited.
    pub document_writes: tokio::sync::Mutex<()>,
}

/// A message of a twin's live stream.
#[derive(Debug, Clone)]
pub struct LiveMessage {
    /// SSE event name: `state` or `run`.
    pub event: &'static str,
    pub json: Arc<str>,
}

impl TwinEntry {
    pub fn new(
        id: String,
        stored: StoredTwin,
        state: TwinState,
        fault: Option<String>,
        created_at_ms: i64,
        updated_at_ms: i64,
    ) -> Self {
        let (live, _) = broadcast::channel(256);
        // Validated when the twin was created or updated.
        let sensor = SensorPipeline::for_source(&stored.spec.motion)
            .unwrap_or_else(|_| SensorPipeline::new(&Default::default()).expect("default"));
        Self {
            id,
            vessel: stored.spec.vessel.clone(),
            inner: Mutex::new(TwinInner {
                spec: stored.spec,
                current_q: stored.current_q,
                state,
                fault_reason: fault,
                current_run: None,
                created_at_ms,
                updated_at_ms,
                feed: FeedCounters::default(),
                feed_newest_s: None,
                recent: VecDeque::with_capacity(RECENT_SAMPLES),
                recent_latency_s: VecDeque::with_capacity(RECENT_SAMPLES),
                sensor,
                decoded: Vec::new(),
                deleting: false,
                changing: false,
            }),
            live,
            latest: [const { AtomicU64::new(NO_SAMPLE) }; 3],
            document_writes: tokio::sync::Mutex::new(()),
        }
    }

    /// Records the newest telemetry sample (the worker, 20 Hz).
    pub fn note_latest(&self, t_s: f64, sway_ground_rad: [f64; 2]) {
        self.latest[1].store(sway_ground_rad[0].to_bits(), Ordering::Relaxed);
        self.latest[2].store(sway_ground_rad[1].to_bits(), Ordering::Relaxed);
        // Time last: a reader that sees it sees a sway at least as new.
        self.latest[0].store(t_s.to_bits(), Ordering::Release);
    }

    fn latest(&self) -> Option<LatestState> {
        let t = self.latest[0].load(Ordering::Acquire);
        (t != NO_SAMPLE).then(|| LatestState {
            t_s: f64::from_bits(t),
            sway_ground_rad: [
                f64::from_bits(self.latest[1].load(Ordering::Relaxed)),
                f64::from_bits(self.latest[2].load(Ordering::Relaxed)),
            ],
        })
    }

    pub fn lock(&self) -> std::sync::MutexGuard<'_, TwinInner> {
        // A panic while holding this lock is a bug; keep serving the data.
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The twin's document.
    pub fn document(&self) -> Twin {
        let i = self.lock();
        Twin {
            id: self.id.clone(),
            spec: i.spec.clone(),
            current_q: i.current_q.clone(),
            state: i.state,
            fault_reason: i.fault_reason.clone(),
            current_run: i.current_run.as_ref().map(|r| r.id.clone()),
            keys: keys(&self.vessel, &self.id, &i.spec.motion),
            feed: FeedCounters {
                recent_max_latency_s: i.recent_latency_s.iter().copied().reduce(f64::max),
                recent_max_interval_s: i
                    .recent
                    .iter()
                    .zip(i.recent.iter().skip(1))
                    .map(|(a, b)| b.time_s - a.time_s)
                    .reduce(f64::max),
                rate_estimator: i.sensor.rate_estimator().cloned(),
                ..i.feed.clone()
            },
            latest: self.latest(),
            schematic_m: i
                .spec
                .model
                .build()
                .ok()
                .and_then(|p| p.schematic(&i.current_q, &VesselState::STILL).ok())
                .map(|[base, rope_top, payload]| Schematic {
                    base,
                    rope_top,
                    payload,
                }),
            created_at: rfc3339_utc(i.created_at_ms),
            updated_at: rfc3339_utc(i.updated_at_ms),
        }
    }

    /// Takes one sample of the twin's live feed: history checks (order,
    /// duplicates) against the newest accepted one, counters, and hand-off
    /// to the running transfer.
    pub fn accept_sample(
        &self,
        sample: Result<MotionSample, RejectReason>,
    ) -> Result<(), RejectReason> {
        accept(&mut self.lock(), sample)
    }

    /// Takes one message of the twin's live feed in its sensor's format (a
    /// Zenoh payload, a raw REST body): each sample or rejection in it, in
    /// order, with the arrival time for samples that carry none (spaced
    /// back by `spacing_s` in a batch, see [`SensorPipeline::decode`]).
    pub fn accept_message(
        &self,
        bytes: &[u8],
        received_unix_s: f64,
        spacing_s: Option<f64>,
        mut each: impl FnMut(Result<(), RejectReason>),
    ) {
        let mut i = self.lock();
        let mut decoded = std::mem::take(&mut i.decoded);
        i.sensor
            .decode(bytes, received_unix_s, spacing_s, &mut decoded);
        for s in decoded.drain(..) {
            each(accept(&mut i, s));
        }
        i.decoded = decoded;
    }
}

/// [`TwinEntry::accept_sample`] under the twin's lock.
fn accept(
    i: &mut TwinInner,
    sample: Result<MotionSample, RejectReason>,
) -> Result<(), RejectReason> {
    // A sample timed ahead of this service's clock (not the sender's put
    // timestamp) by more than the feed's timeout is refused before it
    // becomes the newest: ahead by less, it can delay the staleness fault
    // by at most one timeout.
    let now_s = super::bus::unix_now_s();
    let ahead_limit_s = now_s + feed_timeout_s(&i.spec.motion);
    let checked = sample.and_then(|s| match i.feed_newest_s {
        _ if s.time_s > ahead_limit_s => Err(RejectReason::Future),
        Some(newest) if s.time_s < newest => Err(RejectReason::OutOfOrder),
        Some(newest) if s.time_s == newest => Err(RejectReason::Duplicate),
        _ => Ok(s),
    });
    match checked {
        Ok(s) => {
            let s = i.sensor.condition(s);
            i.feed.accepted += 1;
            if s.status == cranetwin_api::feed::SampleStatus::Degraded {
                i.feed.degraded += 1;
            }
            i.feed_newest_s = Some(s.time_s);
            i.feed.newest_time_s = Some(s.time_s);
            if i.recent.len() == RECENT_SAMPLES {
                i.recent.pop_front();
                i.recent_latency_s.pop_front();
            }
            i.recent.push_back(s);
            i.recent_latency_s.push_back(now_s - s.time_s);
            if let Some(run) = &i.current_run {
                run.inbox_push(s);
                run.invalid_since_usable.store(0, Ordering::Relaxed);
            }
            FEED_ACCEPTED.fetch_add(1, Ordering::Relaxed);
            Ok(())
        }
        Err(reason) => {
            if let (RejectReason::Invalid, Some(run)) = (reason, &i.current_run) {
                run.invalid_since_usable.fetch_add(1, Ordering::Relaxed);
            }
            *i.feed
                .rejected
                .entry(reason.as_str().to_string())
                .or_insert(0) += 1;
            FEED_REJECTED[reason_index(reason)].fetch_add(1, Ordering::Relaxed);
            Err(reason)
        }
    }
}

/// How long the twin's live feed may stay silent (its `timeout_s`; other
/// sources take no samples, and get the default).
fn feed_timeout_s(motion: &MotionSource) -> f64 {
    motion
        .feed_timing()
        .map_or_else(cranetwin_api::rest::default_feed_timeout, |t| t.timeout_s)
}

/// Feed samples accepted and rejected by this node, for `/metrics`.
pub static FEED_ACCEPTED: AtomicU64 = AtomicU64::new(0);
pub static FEED_REJECTED: [AtomicU64; RejectReason::ALL.len()] =
    [const { AtomicU64::new(0) }; RejectReason::ALL.len()];

pub fn reason_index(r: RejectReason) -> usize {
    RejectReason::ALL.iter().position(|x| *x == r).unwrap_or(0)
}

/// A feed sample in a run's time (`epoch_s`: the sender-clock time of run
/// time 0).
pub fn track_sample(s: &MotionSample, epoch_s: f64) -> TrackSample {
    TrackSample {
        t: s.time_s - epoch_s,
        pose: [s.heave_m, s.roll_rad, s.pitch_rad, s.yaw_rad],
        rate: s
            .rates
            .map(|r| [r.heave_m_s, r.roll_rad_s, r.pitch_rad_s, r.yaw_rad_s]),
        acceleration: s
            .accelerations
            .map(|a| [a.heave_m_s2, a.roll_rad_s2, a.pitch_rad_s2, a.yaw_rad_s2]),
    }
}

pub fn keys(vessel: &str, id: &str, motion: &MotionSource) -> TwinKeys {
    TwinKeys {
        state: bus::state_key(vessel, id),
        events: bus::events_key(vessel, id),
        status: bus::status_key(vessel, id),
        feed: match motion {
            MotionSource::Zenoh { key, .. } => {
                Some(key.clone().unwrap_or_else(|| bus::default_feed_key(vessel)))
            }
            _ => None,
        },
    }
}

/// Progress of a run, updated by its worker once per tick.
#[derive(Debug, Clone, Default)]
pub struct RunProgress {
    pub simulated_s: f64,
    pub samples: u64,
}

/// A run being stepped on this node.
#[derive(Debug)]
pub struct ActiveRun {
    pub id: String,
    pub twin_id: Option<String>,
    pub kind: &'static str,
    pub pace: Pace,
    pub duration_s: f64,
    pub columns: Vec<String>,
    pub scenario: serde_json::Value,
    /// [`cranetwin_twin::Scenario::seed`].
    pub seed: u64,
    pub created_at_ms: i64,
    pub cancel: AtomicBool,
    pub progress: Mutex<RunProgress>,
    /// Live-feed samples waiting for the worker.
    inbox: Mutex<Vec<MotionSample>>,
    /// Samples the sensor marked invalid since the last usable one: a feed
    /// that goes stale this way faults the run saying so.
    pub invalid_since_usable: AtomicU64,
}

impl ActiveRun {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        id: String,
        twin_id: Option<String>,
        kind: &'static str,
        pace: Pace,
        duration_s: f64,
        columns: Vec<String>,
        scenario: serde_json::Value,
        seed: u64,
        created_at_ms: i64,
    ) -> Self {
        Self {
            seed,
            id,
            twin_id,
            kind,
            pace,
            duration_s,
            columns,
            scenario,
            created_at_ms,
            cancel: AtomicBool::new(false),
            progress: Mutex::new(RunProgress::default()),
            inbox: Mutex::new(Vec::new()),
            invalid_since_usable: AtomicU64::new(0),
        }
    }

    pub fn inbox_push(&self, s: MotionSample) {
        self.inbox.lock().unwrap_or_else(|p| p.into_inner()).push(s);
    }

    /// Moves the waiting samples into `out` (kept by the worker, so the
    /// buffers are reused).
    pub fn inbox_drain(&self, out: &mut Vec<MotionSample>) {
        let mut inbox = self.inbox.lock().unwrap_or_else(|p| p.into_inner());
        out.append(&mut inbox);
    }

    pub fn progress(&self) -> RunProgress {
        self.progress
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone()
    }
}

/// Every twin and active run of this node.
#[derive(Debug, Default)]
pub struct Registry {
    twins: RwLock<BTreeMap<String, Arc<TwinEntry>>>,
    /// Twins being created (a [`TwinSlot`] each), changed under the write
    /// lock of `twins`: they count against the limit before they exist.
    creating: AtomicUsize,
    runs: RwLock<HashMap<String, Arc<ActiveRun>>>,
}

/// Room for one twin under the limit, from the check to the insert (or
/// given back when dropped: a create that failed or whose client went).
pub struct TwinSlot(Arc<Registry>);

impl TwinSlot {
    /// The twin takes its slot.
    pub fn fill(self, t: Arc<TwinEntry>) {
        let registry = self.0.clone();
        let mut twins = registry.twins.write().unwrap_or_else(|p| p.into_inner());
        twins.insert(t.id.clone(), t);
        // The slot goes while the lock is held: the twin and its slot are
        // never both counted, nor neither.
        drop(self);
        drop(twins);
    }
}

impl Drop for TwinSlot {
    fn drop(&mut self) {
        self.0.creating.fetch_sub(1, Ordering::AcqRel);
    }
}

impl Registry {
    pub fn twin(&self, id: &str) -> Option<Arc<TwinEntry>> {
        self.twins
            .read()
            .unwrap_or_else(|p| p.into_inner())
            .get(id)
            .cloned()
    }

    /// Room for one more twin, if the twins there and being created are
    /// fewer than `max`; else how many there are.
    pub fn reserve_twin(self: &Arc<Self>, max: usize) -> Result<TwinSlot, usize> {
        let twins = self.twins.write().unwrap_or_else(|p| p.into_inner());
        let taken = twins.len() + self.creating.load(Ordering::Acquire);
        if taken >= max {
            return Err(taken);
        }
        self.creating.fetch_add(1, Ordering::AcqRel);
        Ok(TwinSlot(self.clone()))
    }

    pub fn insert_twin(&self, t: Arc<TwinEntry>) {
        self.twins
            .write()
            .unwrap_or_else(|p| p.into_inner())
            .insert(t.id.clone(), t);
    }

    pub fn remove_twin(&self, id: &str) -> Option<Arc<TwinEntry>> {
        self.twins
            .write()
            .unwrap_or_else(|p| p.into_inner())
            .remove(id)
    }

    pub fn twins(&self) -> Vec<Arc<TwinEntry>> {
        self.twins
            .read()
            .unwrap_or_else(|p| p.into_inner())
            .values()
            .cloned()
            .collect()
    }

    pub fn run(&self, id: &str) -> Option<Arc<ActiveRun>> {
        self.runs
            .read()
            .unwrap_or_else(|p| p.into_inner())
            .get(id)
            .cloned()
    }

    pub fn insert_run(&self, r: Arc<ActiveRun>) {
        self.runs
            .write()
            .unwrap_or_else(|p| p.into_inner())
            .insert(r.id.clone(), r);
    }

    /// Registers a simulation (a run without a twin) unless `max` of them
    /// are running already; then returns how many are.
    pub fn insert_simulation(&self, r: Arc<ActiveRun>, max: usize) -> Result<(), usize> {
        let mut runs = self.runs.write().unwrap_or_else(|p| p.into_inner());
        let running = runs.values().filter(|r| r.twin_id.is_none()).count();
        if running >= max {
            return Err(running);
        }
        runs.insert(r.id.clone(), r);
        Ok(())
    }

    pub fn remove_run(&self, id: &str) {
        self.runs
            .write()
            .unwrap_or_else(|p| p.into_inner())
            .remove(id);
    }

    pub fn active_runs(&self) -> usize {
        self.runs.read().unwrap_or_else(|p| p.into_inner()).len()
    }

    /// Twins by state, for `/metrics`.
    pub fn count_by_state(&self) -> [(TwinState, u64); 3] {
        let mut c = [
            (TwinState::Idle, 0),
            (TwinState::Running, 0),
            (TwinState::Faulted, 0),
        ];
        for t in self.twins() {
            let s = t.lock().state;
            for e in c.iter_mut() {
                if e.0 == s {
                    e.1 += 1;
                }
            }
        }
        c
    }
}
