//! The workers that step the runs. A few OS threads (one per core) each own
//! a share of the active runs and step them in batches: a paced run up to
//! the wall clock, a fast run for a slice of the tick. A run is plain data
//! (a `TwinStepper`, its metrics accumulator and reused buffers); the
//! per-step path touches no lock, no channel and no allocation. Once per
//! batch a worker hands recorded rows to the store writer, telemetry to
//! the bus and the SSE streams, and progress to the registry.

use std::fmt::Write as _;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use cranetwin_api::feed::MotionSample;
use cranetwin_api::rest::{Pace, TwinState};
use cranetwin_twin::metrics::MetricsAccumulator;
use cranetwin_twin::{step_lanes_of, FeedInput, StepStatus, TwinStepper, LANES};

use super::bus::{BusHandle, BusMsg};
use super::recorded;
use super::registry::{track_sample, ActiveRun, LiveMessage, TwinEntry};
use cranetwin_store::{RunFinish, RunStatus as StoredStatus, WriterHandle};

/// Worker threads are named this and their index.
pub const WORKER_THREAD_PREFIX: &str = "twin-worker";

/// How often a worker wakes when all its runs are paced.
pub const TICK: Duration = Duration::from_millis(2);
/// A paced twin further behind the wall clock than this is stale: one
/// period of the default 20 Hz telemetry, so that its subscribers' next
/// state message is late (`cranetwin_stale_twin_seconds_total`).
pub const STALE_AFTER_S: f64 = 0.05;
/// Wall time a fast run may take per tick before the others get a turn,
/// on a worker without paced runs.
const FAST_SLICE: Duration = Duration::from_millis(4);
/// A fast batch reads the clock once every this many steps (a step takes
/// a few microseconds; a clock read would be a tenth of one).
const FAST_STEPS_PER_CLOCK_READ: u64 = 8;
/// Beside paced runs, the fast runs of a worker share this per tick, so a
/// paced twin waits for its worker at most about a tick plus this.
const FAST_BUDGET_BESIDE_PACED: Duration = Duration::from_millis(1);
/// Recorded rows are handed to the writer at least this often. With the
/// writer's 250 ms commits, a crash loses at most 0.75 s of samples; each
/// hand-off is one chunk row in the store, so fewer hand-offs are fewer
/// statements per commit.
const FLUSH_EVERY: Duration = Duration::from_millis(500);
/// Telemetry waits at most this long in a worker's outbox: one wake-up of
/// the publisher task per worker and interval, not one per message.
const TELEMETRY_EVERY: Duration = Duration::from_millis(10);

/// What happened to a run, for the lifecycle task (store, events).
#[derive(Debug)]
pub struct RunEnded {
    pub run: Arc<ActiveRun>,
    pub twin: Option<Arc<TwinEntry>>,
    pub status: StoredStatus,
    pub fault: Option<String>,
    /// Where the crane stands after the run (None: unchanged).
    pub final_q: Option<Vec<f64>>,
    pub simulated_s: f64,
}

/// Counters for `/metrics`.
#[derive(Debug)]
pub struct SchedulerStats {
    pub steps: AtomicU64,
    /// Of `steps`, those whose plant stages ran over SIMD lanes with three
    /// other runs' ([`cranetwin_twin::step_lanes`]).
    pub lane_steps: AtomicU64,
    /// Of `steps`, those whose controller sampled with its nominal pass
    /// taken over lanes with three other runs' (a 2-SMC on the
    /// ground-frame sway whose nominal model is its plant).
    pub control_lane_steps: AtomicU64,
    /// Largest lag of a paced run behind the wall clock after its batch,
    /// in the last second (ns), one slot per worker: below a control
    /// period, it keeps real time. Read through [`Self::max_lag_s`].
    max_lag_ns: [AtomicU64; GAUGE_SLOTS],
    /// Largest time a paced run waited for its worker, in the last second
    /// (ns), one slot per worker: how stale its published state could be.
    max_stale_ns: [AtomicU64; GAUGE_SLOTS],
    /// Paced batches that ended more than one control period behind.
    pub late_batches: AtomicU64,
    /// Paced batches that took at least one step (the denominator of
    /// `late_batches`).
    pub paced_batches: AtomicU64,
    /// Time the paced runs spent more than [`STALE_AFTER_S`] behind the
    /// wall clock before their worker came to them, summed over the runs
    /// (ns). Over the runs' count and a window, the share of their time
    /// their state was stale: unlike the late batches, it weighs a long
    /// wait by its length, not as one batch.
    pub stale_ns: AtomicU64,
    pub runs_started: AtomicU64,
    /// Wall time the workers spent in their ticks (stepping, recording,
    /// telemetry), not asleep between them, summed over the workers (ns).
    /// Its rate over the worker count is their load: near 1, twins start
    /// to lag.
    pub busy_ns: AtomicU64,
}

/// Workers with their own slot of the per-second gauges (more share one).
const GAUGE_SLOTS: usize = 64;

impl Default for SchedulerStats {
    fn default() -> Self {
        Self {
            steps: AtomicU64::new(0),
            lane_steps: AtomicU64::new(0),
            control_lane_steps: AtomicU64::new(0),
            max_lag_ns: [const { AtomicU64::new(0) }; GAUGE_SLOTS],
            max_stale_ns: [const { AtomicU64::new(0) }; GAUGE_SLOTS],
            late_batches: AtomicU64::new(0),
            paced_batches: AtomicU64::new(0),
            stale_ns: AtomicU64::new(0),
            runs_started: AtomicU64::new(0),
            busy_ns: AtomicU64::new(0),
        }
    }
}

impl SchedulerStats {
    /// The largest lag over the workers' last windows, s.
    pub fn max_lag_s(&self) -> f64 {
        max_over(&self.max_lag_ns)
    }

    /// The longest wait for a worker over their last windows, s.
    pub fn max_stale_s(&self) -> f64 {
        max_over(&self.max_stale_ns)
    }
}

fn max_over(slots: &[AtomicU64]) -> f64 {
    slots
        .iter()
        .map(|s| s.load(Ordering::Relaxed))
        .max()
        .unwrap_or(0) as f64
        * 1e-9
}

/// What a worker measures over one second (or until it runs out of runs)
/// before publishing it: counted locally, so the workers do not share a
/// cache line per batch.
#[derive(Debug, Default)]
struct WindowStats {
    max_lag: f64,
    max_stale: f64,
    batches: u64,
    /// Of `batches`, those that ended late: published with them. Counted
    /// at once, they ran ahead of the batches of an overloaded worker
    /// (which publishes seldom), and a bench window could read 1.26 late
    /// batches per batch.
    late: u64,
    /// Twin-seconds spent stale before the visits of this window.
    stale: f64,
    steps: u64,
    lane_steps: u64,
    control_lane_steps: u64,
    busy: Duration,
}

impl WindowStats {
    /// Hands the window to the shared counters (the gauges into this
    /// worker's slot, so that workers do not overwrite each other's
    /// maximum) and starts a new one.
    fn publish(&mut self, st: &SchedulerStats, slot: usize) {
        let slot = slot % GAUGE_SLOTS;
        st.max_lag_ns[slot].store((self.max_lag * 1e9) as u64, Ordering::Relaxed);
        st.max_stale_ns[slot].store((self.max_stale * 1e9) as u64, Ordering::Relaxed);
        st.paced_batches.fetch_add(self.batches, Ordering::Relaxed);
        st.late_batches.fetch_add(self.late, Ordering::Relaxed);
        st.stale_ns
            .fetch_add((self.stale * 1e9) as u64, Ordering::Relaxed);
        st.steps.fetch_add(self.steps, Ordering::Relaxed);
        st.lane_steps.fetch_add(self.lane_steps, Ordering::Relaxed);
        st.control_lane_steps
            .fetch_add(self.control_lane_steps, Ordering::Relaxed);
        st.busy_ns.fetch_add(
            u64::try_from(self.busy.as_nanos()).unwrap_or(u64::MAX),
            Ordering::Relaxed,
        );
        *self = WindowStats::default();
    }
}

/// One run on a worker.
pub struct Job {
    pub run: Arc<ActiveRun>,
    pub twin: Option<Arc<TwinEntry>>,
    pub stepper: Box<dyn TwinStepper>,
    pub acc: MetricsAccumulator,
    pub scenario_name: String,
    pub record_every: usize,
    pub telemetry_every: usize,
    /// The sender-clock time run time 0 stands for, s since the Unix epoch
    /// (maps live-feed sender time to run time; the planning time less the
    /// feed's playout delay).
    pub epoch_s: f64,
    pub state_key: Option<Arc<str>>,
    /// The controller's sample period: a paced run further behind than
    /// this is late.
    pub control_period_s: f64,
    row: Vec<f64>,
    pending: Vec<f64>,
    feed: Vec<MotionSample>,
    /// Feed inputs the stepper took since the last flush (to the store).
    inputs: Vec<FeedInput>,
    text: String,
    k: usize,
    start: Instant,
    last_flush: Instant,
    last_recorded_k: Option<usize>,
}

impl Job {
    /// Paces the run from `at` instead of from now: a transfer's time 0 is
    /// when it was planned (its feed's epoch), not when its start was
    /// committed a few milliseconds later; its first batch catches up.
    /// The worker then moves it onto its step's grid ([`aligned_start`]).
    pub fn paced_from(mut self, at: Instant) -> Self {
        self.start = at;
        self
    }

    #[allow(clippy::too_many_arguments)]
    pub fn new(
        run: Arc<ActiveRun>,
        twin: Option<Arc<TwinEntry>>,
        stepper: Box<dyn TwinStepper>,
        acc: MetricsAccumulator,
        scenario_name: String,
        record_every: usize,
        telemetry_every: usize,
        epoch_s: f64,
        state_key: Option<Arc<str>>,
        control_period_s: f64,
    ) -> Self {
        let width = stepper.layout().width();
        let now = Instant::now();
        Self {
            run,
            twin,
            stepper,
            acc,
            scenario_name,
            record_every: record_every.max(1),
            telemetry_every: telemetry_every.max(1),
            epoch_s,
            state_key,
            control_period_s,
            row: vec![0.0; width],
            pending: Vec::with_capacity(width * 64),
            feed: Vec::with_capacity(64),
            inputs: Vec::new(),
            text: String::with_capacity(512),
            k: 0,
            start: now,
            last_flush: now,
            last_recorded_k: None,
        }
    }
}

/// Shared sinks of every worker.
#[derive(Clone)]
pub struct Sinks {
    pub writer: WriterHandle,
    pub bus: BusHandle,
    pub ended: tokio::sync::mpsc::UnboundedSender<RunEnded>,
    pub stats: Arc<SchedulerStats>,
    /// The worker's telemetry not yet handed to the bus (each worker has
    /// its own copy of the sinks).
    pub outbox: std::cell::RefCell<Vec<(Arc<str>, Arc<str>)>>,
}

impl Sinks {
    pub fn new(
        writer: WriterHandle,
        bus: BusHandle,
        ended: tokio::sync::mpsc::UnboundedSender<RunEnded>,
    ) -> Self {
        Self {
            writer,
            bus,
            ended,
            stats: Arc::new(SchedulerStats::default()),
            outbox: std::cell::RefCell::new(Vec::new()),
        }
    }

    /// Hands the outbox to the bus.
    fn send_telemetry(&self) {
        let items = std::mem::take(&mut *self.outbox.borrow_mut());
        if !items.is_empty() {
            self.bus.send(BusMsg::Batch(items));
        }
    }
}

pub struct Scheduler {
    senders: Vec<mpsc::Sender<Job>>,
    next: AtomicUsize,
    shutdown: Arc<AtomicBool>,
    threads: Mutex<Vec<JoinHandle<()>>>,
    pub stats: Arc<SchedulerStats>,
}

impl Scheduler {
    /// `workers` threads; with `lanes`, each steps runs of one model four
    /// at a time where it can ([`advance_group`]).
    pub fn start(workers: usize, lanes: bool, sinks: Sinks) -> Self {
        let shutdown = Arc::new(AtomicBool::new(false));
        let mut senders = Vec::new();
        let mut threads = Vec::new();
        let stats = sinks.stats.clone();
        for w in 0..workers.max(1) {
            let (tx, rx) = mpsc::channel();
            senders.push(tx);
            let (sinks, shutdown) = (sinks.clone(), shutdown.clone());
            threads.push(
                std::thread::Builder::new()
                    .name(format!("{WORKER_THREAD_PREFIX}-{w}"))
                    .spawn(move || worker(w, lanes, rx, sinks, shutdown))
                    .expect("spawn a worker thread"),
            );
        }
        Self {
            senders,
            next: AtomicUsize::new(0),
            shutdown,
            threads: Mutex::new(threads),
            stats,
        }
    }

    /// Hands a run to a worker (round robin).
    pub fn submit(&self, job: Job) -> Result<(), String> {
        if self.shutdown.load(Ordering::Acquire) {
            return Err("shutting down".into());
        }
        let i = self.next.fetch_add(1, Ordering::Relaxed) % self.senders.len();
        self.stats.runs_started.fetch_add(1, Ordering::Relaxed);
        self.senders[i]
            .send(job)
            .map_err(|_| "worker gone".to_string())
    }

    /// Stops every run (status `stopped`) and waits for the workers.
    pub fn shutdown(&self) {
        self.shutdown.store(true, Ordering::Release);
        let threads = std::mem::take(&mut *self.threads.lock().unwrap_or_else(|p| p.into_inner()));
        for t in threads {
            let _ = t.join();
        }
    }
}

fn worker(
    index: usize,
    lanes: bool,
    rx: mpsc::Receiver<Job>,
    sinks: Sinks,
    shutdown: Arc<AtomicBool>,
) {
    let mut jobs: Vec<Job> = Vec::new();
    let mut lag_window = Instant::now();
    let mut window = WindowStats::default();
    let mut telemetry_sent = Instant::now();
    loop {
        if shutdown.load(Ordering::Acquire) {
            while let Ok(job) = rx.try_recv() {
                add_job(&mut jobs, job);
            }
            for job in jobs.drain(..) {
                finish(
                    job,
                    StoredStatus::Stopped,
                    Some("the service shut down".into()),
                    &sinks,
                );
            }
            window.publish(&sinks.stats, index);
            return;
        }
        if jobs.is_empty() {
            if lag_window.elapsed() >= Duration::from_secs(1) {
                // Idle: nothing waited and nothing lagged this second.
                window.publish(&sinks.stats, index);
                lag_window = Instant::now();
            }
            match rx.recv_timeout(Duration::from_millis(50)) {
                Ok(job) => add_job(&mut jobs, job),
                Err(mpsc::RecvTimeoutError::Timeout) => continue,
                Err(mpsc::RecvTimeoutError::Disconnected) => return,
            }
        }
        while let Ok(job) = rx.try_recv() {
            add_job(&mut jobs, job);
        }
        let tick = Instant::now();
        // Paced runs first; then the fast ones share a budget, so that fast
        // simulations, however many, keep a paced twin waiting for its
        // worker at most `FAST_BUDGET_BESIDE_PACED` longer.
        let fast = jobs.iter().filter(|j| j.run.pace == Pace::Fast).count();
        let paced = fast < jobs.len();
        let fast_slice = if fast == 0 {
            Duration::ZERO
        } else if paced {
            FAST_BUDGET_BESIDE_PACED / fast as u32
        } else {
            FAST_SLICE
        };
        for pass in [Pace::Realtime, Pace::Fast] {
            let mut i = 0;
            while i < jobs.len() {
                if jobs[i].run.pace != pass {
                    i += 1;
                    continue;
                }
                if lanes && groupable(&jobs, i) {
                    i += visit_group(&mut jobs, i, fast_slice, &sinks, &mut window);
                    continue;
                }
                if visit(&mut jobs, i, fast_slice, &sinks, &mut window) {
                    i += 1;
                }
            }
        }
        if telemetry_sent.elapsed() >= TELEMETRY_EVERY || jobs.is_empty() {
            sinks.send_telemetry();
            telemetry_sent = Instant::now();
        }
        let spent = tick.elapsed();
        window.busy += spent;
        if lag_window.elapsed() >= Duration::from_secs(1) || jobs.is_empty() {
            window.publish(&sinks.stats, index);
            lag_window = Instant::now();
        }
        if fast == 0 && spent < TICK {
            std::thread::sleep(TICK - spent);
        }
    }
}

/// One run's turn in a tick: cancelled, stepped, or ended. Returns whether
/// the run is still at `i` (false: it was removed, and the runs after it
/// moved up one, keeping their order and with it their groups).
fn visit(
    jobs: &mut Vec<Job>,
    i: usize,
    fast_slice: Duration,
    sinks: &Sinks,
    window: &mut WindowStats,
) -> bool {
    let job = &mut jobs[i];
    if job.run.cancel.load(Ordering::Acquire) {
        let job = jobs.remove(i);
        finish(job, StoredStatus::Cancelled, None, sinks);
        return false;
    }
    // A bug that panics inside one run ends that run as faulted; the
    // worker and the other runs go on.
    let stepped = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        advance(job, sinks, window, fast_slice)
    }));
    let status = match stepped {
        Ok(s) => s,
        Err(panic) => {
            let what = panic_text(&panic);
            let job = jobs.remove(i);
            let reason = format!("internal error: the run panicked ({what})");
            finish(job, StoredStatus::Faulted, Some(reason), sinks);
            return false;
        }
    };
    match ending(&jobs[i], status) {
        None => true,
        Some((status, reason)) => {
            let job = jobs.remove(i);
            finish(job, status, reason, sinks);
            false
        }
    }
}

/// The instant the clocks of all paced runs are aligned to
/// ([`aligned_start`]).
static PACE_EPOCH: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();

/// `start` moved later onto the grid `PACE_EPOCH + n h`, by less than `h`.
/// Runs of one step `h` then reach each of their steps at the same
/// instants, so that the four runs of a group are due for the same number
/// of steps at every visit and take them all over lanes
/// ([`advance_group`]). Runs paced from any instant were due for
/// different numbers of steps about one visit in two, and took 6-8 % of
/// their steps alone (BENCHMARKS.md, session 20).
fn aligned_start(start: Instant, h: f64) -> Instant {
    aligned_to(*PACE_EPOCH.get_or_init(Instant::now), start, h)
}

/// [`aligned_start`] on the grid `epoch + n h`, `n` of either sign.
fn aligned_to(epoch: Instant, start: Instant, h: f64) -> Instant {
    if !(h.is_finite() && h > 0.0) {
        return start;
    }
    let n = (signed_secs(start, epoch) / h).ceil();
    let offset = Duration::from_secs_f64(n.abs() * h);
    let aligned = if n >= 0.0 {
        epoch.checked_add(offset)
    } else {
        epoch.checked_sub(offset)
    };
    // The nanoseconds of `n h` may round to a hair before `start`.
    aligned.map_or(start, |a| a.max(start))
}

/// Seconds from `b` to `a`, negative when `a` is earlier.
fn signed_secs(a: Instant, b: Instant) -> f64 {
    if a >= b {
        a.duration_since(b).as_secs_f64()
    } else {
        -b.duration_since(a).as_secs_f64()
    }
}

/// Takes a new run in after the last run of its plant (model and
/// parameters, the payload mass, friction coefficients and drag factor
/// aside: `TwinStepper::shares_lanes_with`), step and pace, so that such
/// runs sit side by side and four consecutive runs form a group
/// ([`groupable`]) in a mixed fleet too. A run of a new kind goes last. A paced run's clock is aligned to
/// its step ([`aligned_start`]).
fn add_job(jobs: &mut Vec<Job>, mut job: Job) {
    if job.run.pace == Pace::Realtime {
        job.start = aligned_start(job.start, job.stepper.step_s());
    }
    let same = |j: &Job| {
        j.run.pace == job.run.pace
            && j.stepper.step_s() == job.stepper.step_s()
            && j.stepper.shares_lanes_with(job.stepper.as_ref())
    };
    match jobs.iter().rposition(same) {
        Some(last) => jobs.insert(last + 1, job),
        None => jobs.push(job),
    }
}

/// Whether the four runs from `i` are runs of one pace the worker may
/// visit as a group: none cancelled (a cancelled run ends alone in its
/// visit). Runs of different plants in a group are stepped one at a time
/// by [`cranetwin_twin::step_lanes`] itself.
fn groupable(jobs: &[Job], i: usize) -> bool {
    jobs.get(i..i + LANES).is_some_and(|group| {
        let pace = group[0].run.pace;
        group
            .iter()
            .all(|j| j.run.pace == pace && !j.run.cancel.load(Ordering::Acquire))
    })
}

/// The turn of the four runs from `i` in a tick ([`advance_group`]); the
/// runs that ended are finished and removed, in order. Returns how many
/// of the four are still in `jobs` (the next run to visit is at `i` plus
/// that).
fn visit_group(
    jobs: &mut Vec<Job>,
    i: usize,
    fast_slice: Duration,
    sinks: &Sinks,
    w: &mut WindowStats,
) -> usize {
    let group: &mut [Job; LANES] = (&mut jobs[i..i + LANES])
        .try_into()
        .expect("groupable checked the length");
    let stepped = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        advance_group(group.each_mut(), fast_slice, sinks, w)
    }));
    let ended: [Option<(StoredStatus, Option<String>)>; LANES] = match stepped {
        Ok(status) => {
            let mut k = 0;
            status.map(|s| {
                let end = ending(&group[k], s);
                k += 1;
                end
            })
        }
        // Which of the four panicked is not known: all four end, faulted.
        Err(panic) => {
            let what = panic_text(&panic);
            std::array::from_fn(|_| {
                let reason =
                    format!("internal error: a run of its group of {LANES} panicked ({what})");
                Some((StoredStatus::Faulted, Some(reason)))
            })
        }
    };
    let mut kept = LANES;
    for (k, end) in ended.into_iter().enumerate().rev() {
        if let Some((status, reason)) = end {
            // `remove`, not `swap_remove`: the runs after them keep their
            // order, and with it their groups ([`add_job`]).
            let job = jobs.remove(i + k);
            finish(job, status, reason, sinks);
            kept -= 1;
        }
    }
    kept
}

/// How a run that stepped to `status` ends, if it does.
fn ending(job: &Job, status: StepStatus) -> Option<(StoredStatus, Option<String>)> {
    match status {
        StepStatus::Continue => None,
        StepStatus::Finished => Some((StoredStatus::Finished, None)),
        StepStatus::Faulted => Some((StoredStatus::Faulted, fault_reason(job))),
    }
}

/// The fault of a faulted run as stored: its time and reason.
fn fault_reason(job: &Job) -> Option<String> {
    let invalid = job.run.invalid_since_usable.load(Ordering::Relaxed);
    job.stepper.fault().map(|f| {
        let mut r = format!("t = {:.3} s: {}", f.t_s, f.reason);
        if invalid > 0 && f.reason.starts_with("feed: ") {
            // Samples came, but the sensor said not to use them.
            r.push_str(&format!(
                "; the sensor marked the last {invalid} samples invalid"
            ));
        }
        r
    })
}

fn panic_text(panic: &Box<dyn std::any::Any + Send>) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_default()
}

/// Four runs' batches of a tick, stepped together while all four are
/// due, the plant of runs of one plant over SIMD lanes
/// ([`cranetwin_twin::step_lanes`], the same numbers as alone).
///
/// Four paced runs then step each alone up to its wall clock; a run with
/// nothing due takes no step, as alone. Four fast runs step together for
/// the four slices they would take alone (`fast_slice` each, the clock
/// read every [`FAST_STEPS_PER_CLOCK_READ`] steps) or until one ends: the others wait for the next
/// tick, where the worker groups them anew.
fn advance_group(
    mut group: [&mut Job; LANES],
    fast_slice: Duration,
    sinks: &Sinks,
    w: &mut WindowStats,
) -> [StepStatus; LANES] {
    let targets = group.each_mut().map(|job| begin(job, sinks, w));
    let fast = targets.iter().all(|t| matches!(t, Batch::Fast));
    let slice = Instant::now();
    let budget = fast_slice * LANES as u32;
    let mut status = [StepStatus::Continue; LANES];
    let mut steps = [0u64; LANES];
    let due = |job: &Job, target: Batch| match target {
        Batch::UpTo(target) => job.stepper.t() <= target,
        Batch::Fast => true,
        Batch::NotDue => false,
    };
    let mut together = 0u64;
    while (0..LANES).all(|k| status[k] == StepStatus::Continue && due(group[k], targets[k])) {
        if fast
            && together > 0
            && together.is_multiple_of(FAST_STEPS_PER_CLOCK_READ)
            && slice.elapsed() >= budget
        {
            break;
        }
        together += 1;
        let lane = step_lanes_of(&mut group, |job| (&mut *job.stepper, &mut job.row[..]));
        if lane.in_lanes {
            w.lane_steps += LANES as u64;
        }
        if lane.controls_in_lanes {
            w.control_lane_steps += LANES as u64;
        }
        for k in 0..LANES {
            status[k] = lane.status[k];
            steps[k] += 1;
            recorded_step(group[k], sinks, status[k]);
        }
    }
    for k in 0..LANES {
        match targets[k] {
            Batch::UpTo(_) => {
                while status[k] == StepStatus::Continue && due(group[k], targets[k]) {
                    status[k] = step_once(group[k], sinks);
                    steps[k] += 1;
                }
                end_batch(group[k], w, status[k], steps[k], true);
            }
            Batch::Fast => end_batch(group[k], w, status[k], steps[k], false),
            Batch::NotDue => {}
        }
    }
    status
}

/// What a run's turn in a tick is to do.
#[derive(Debug, Clone, Copy)]
enum Batch {
    /// A paced run ahead of the wall clock: nothing.
    NotDue,
    /// A paced run: step while its time is at most this (s).
    UpTo(f64),
    /// A fast run: step for a slice of the tick.
    Fast,
}

/// A batch's start: the store hand-off when due, the staleness of a paced
/// run, and the live samples that came since its last batch.
fn begin(job: &mut Job, sinks: &Sinks, w: &mut WindowStats) -> Batch {
    if job.last_flush.elapsed() >= FLUSH_EVERY {
        flush(job, sinks);
    }
    let target = match job.run.pace {
        Pace::Realtime => {
            let target = job.start.elapsed().as_secs_f64();
            // How stale the twin's state was when its worker came back to
            // it (the worker's loop period, plus any preemption). Its lag
            // grew from under a control period, after its last batch, to
            // this: it was stale for this less `STALE_AFTER_S`.
            let stale = target - job.stepper.t();
            w.max_stale = w.max_stale.max(stale);
            if job.stepper.t() > target {
                // Nothing due yet: no lock, no work.
                return Batch::NotDue;
            }
            if stale > STALE_AFTER_S {
                w.stale += stale - STALE_AFTER_S;
            }
            Batch::UpTo(target)
        }
        Pace::Fast => Batch::Fast,
    };
    // Live samples first: the physics between now and the wall clock uses
    // them.
    if job.twin.is_some() {
        job.run.inbox_drain(&mut job.feed);
        for s in job.feed.drain(..) {
            let sample = track_sample(&s, job.epoch_s);
            // Order and duplicates were checked on arrival; a run without a
            // live feed ignores samples.
            let _ = job.stepper.push_motion(sample);
        }
    }
    target
}

/// A batch's end: whether a paced run kept real time, the step count, and
/// the run's progress.
fn end_batch(job: &mut Job, w: &mut WindowStats, status: StepStatus, steps: u64, paced: bool) {
    // Whether the twin keeps real time: after its batch it is less than a
    // control period behind the wall clock.
    if paced && status == StepStatus::Continue {
        let lag = job.start.elapsed().as_secs_f64() - job.stepper.t();
        w.max_lag = w.max_lag.max(lag);
        w.batches += 1;
        if lag > job.control_period_s {
            w.late += 1;
        }
    }
    w.steps += steps;
    job.run
        .progress
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .simulated_s = job.row[0];
}

/// Steps one run for this tick: a paced run up to the wall clock, a fast
/// one for `fast_slice` (at least 8 steps; the clock is read every 8).
fn advance(job: &mut Job, sinks: &Sinks, w: &mut WindowStats, fast_slice: Duration) -> StepStatus {
    let target = match begin(job, sinks, w) {
        Batch::NotDue => return StepStatus::Continue,
        Batch::UpTo(target) => Some(target),
        Batch::Fast => None,
    };
    let mut status = StepStatus::Continue;
    let mut steps = 0u64;
    match target {
        Some(target) => {
            while job.stepper.t() <= target {
                status = step_once(job, sinks);
                steps += 1;
                if status != StepStatus::Continue {
                    break;
                }
            }
        }
        None => {
            let slice = Instant::now();
            'slice: loop {
                for _ in 0..FAST_STEPS_PER_CLOCK_READ {
                    status = step_once(job, sinks);
                    steps += 1;
                    if status != StepStatus::Continue {
                        break 'slice;
                    }
                }
                if slice.elapsed() >= fast_slice {
                    break;
                }
            }
        }
    }
    end_batch(job, w, status, steps, target.is_some());
    status
}

fn flush(job: &mut Job, sinks: &Sinks) {
    job.last_flush = Instant::now();
    job.stepper.take_feed_inputs(&mut job.inputs);
    if !job.inputs.is_empty() {
        let values = recorded::encode(&job.inputs);
        job.inputs.clear();
        let _ = sinks.writer.append_feed_inputs(&job.run.id, values);
    }
    if job.pending.is_empty() {
        return;
    }
    let width = job.row.len();
    let rows = std::mem::replace(&mut job.pending, Vec::with_capacity(width * 64));
    let n = (rows.len() / width) as u64;
    // A closed writer means the service is stopping; the run ends with it.
    let _ = sinks.writer.append_samples(&job.run.id, rows);
    job.run
        .progress
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .samples += n;
}

/// One physics step: the row into the metrics, the store grid and the
/// telemetry grid.
fn step_once(job: &mut Job, sinks: &Sinks) -> StepStatus {
    let status = job.stepper.step(&mut job.row);
    recorded_step(job, sinks, status);
    status
}

/// What follows a step that wrote `job.row`: the row into the metrics,
/// the store grid and the telemetry grid.
fn recorded_step(job: &mut Job, sinks: &Sinks, status: StepStatus) {
    job.acc.push(&job.row);
    let k = job.k;
    job.k += 1;
    if k.is_multiple_of(job.record_every) || status != StepStatus::Continue {
        job.pending.extend_from_slice(&job.row);
        job.last_recorded_k = Some(k);
    }
    if k.is_multiple_of(job.telemetry_every) {
        telemetry(job, sinks);
    }
}

/// A JSON array of numbers.
fn numbers(out: &mut String, values: &[f64]) {
    out.push('[');
    for (i, v) in values.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        number(out, *v);
    }
    out.push(']');
}

/// A JSON number (shortest round trip, as serde_json writes it; a few
/// times faster than `Display`, and telemetry formats ~40 numbers per
/// message, 10,000 messages a second at 500 twins), or `null`.
fn number(out: &mut String, v: f64) {
    if v.is_finite() {
        out.push_str(ryu::Buffer::new().format_finite(v));
    } else {
        out.push_str("null");
    }
}

fn named(out: &mut String, key: &str, names: &[String], values: &[f64], suffix: &str) {
    let _ = write!(out, ",\"{key}\":{{");
    for (j, (n, v)) in names.iter().zip(values).enumerate() {
        if j > 0 {
            out.push(',');
        }
        let _ = write!(out, "\"{n}{suffix}\":");
        number(out, *v);
    }
    out.push('}');
}

/// The state message (format documented in docs/api.md), written into the
/// job's reused buffer.
fn telemetry(job: &mut Job, sinks: &Sinks) {
    let Some(twin) = &job.twin else { return };
    let layout = job.stepper.layout();
    let o = layout.offsets();
    let n = layout.coordinates.len();
    let m = layout.actuators.len();
    let r = &job.row;
    twin.note_latest(r[0], [r[o.sway], r[o.sway + 1]]);
    let out = &mut job.text;
    out.clear();
    let _ = write!(
        out,
        "{{\"version\":1,\"twin_id\":\"{}\",\"vessel\":\"{}\",\"run_id\":\"{}\",\"t_s\":",
        twin.id, twin.vessel, job.run.id
    );
    number(out, r[0]);
    named(out, "q", &layout.coordinates, &r[o.q..o.q + n], "");
    named(
        out,
        "q_dot",
        &layout.coordinates,
        &r[o.q_dot..o.q_dot + n],
        "",
    );
    named(
        out,
        "q_ref",
        &layout.coordinates,
        &r[o.q_ref..o.q_ref + n],
        "",
    );
    named(out, "u", &layout.actuators, &r[o.u..o.u + m], "");
    out.push_str(",\"sway_ground_rad\":[");
    number(out, r[o.sway]);
    out.push(',');
    number(out, r[o.sway + 1]);
    out.push(']');
    named(out, "signals", &layout.signal_names, &r[o.signals..], "");
    // For drawing the crane on its vessel (the dashboard's schematic).
    let (pose, points) = job.stepper.schematic(r[0], &r[o.q..o.q + n]);
    out.push_str(",\"vessel_pose\":");
    numbers(out, &pose);
    for (i, (name, p)) in ["base", "rope_top", "payload"]
        .iter()
        .zip(points)
        .enumerate()
    {
        out.push_str(if i == 0 {
            ",\"schematic_m\":{\""
        } else {
            ",\""
        });
        out.push_str(name);
        out.push_str("\":");
        numbers(out, &p);
    }
    out.push_str("}}");
    let json: Arc<str> = Arc::from(out.as_str());
    if let Some(key) = &job.state_key {
        sinks.outbox.borrow_mut().push((key.clone(), json.clone()));
    }
    let _ = twin.live.send(LiveMessage {
        event: "state",
        json,
    });
}

/// Ends a run: the last rows and the metrics to the store, the twin back to
/// idle (or faulted), the lifecycle task told.
fn finish(mut job: Job, status: StoredStatus, fault: Option<String>, sinks: &Sinks) {
    // The state the run ended in, if it was not on the telemetry grid
    // (a subscriber sees where the crane stopped); then the run's last
    // states go out before its end event.
    if job.k > 0 && !(job.k - 1).is_multiple_of(job.telemetry_every) {
        telemetry(&mut job, sinks);
    }
    sinks.send_telemetry();
    // The row of the current time, if it was not on the grid.
    if job.k > 0 && job.last_recorded_k != Some(job.k - 1) {
        job.pending.extend_from_slice(&job.row);
    }
    flush(&mut job, sinks);
    let fault_value = job.stepper.fault().cloned();
    let mut metrics = job.acc.finish(
        &job.scenario_name,
        job.stepper.layout(),
        fault_value,
        job.stepper.design().cloned(),
    );
    metrics.feed = job.stepper.feed_metrics();
    let simulated_s = if job.k > 0 { job.row[0] } else { 0.0 };
    let fault_reason = match status {
        StoredStatus::Faulted | StoredStatus::Stopped => fault.clone(),
        _ => None,
    };
    let _ = sinks.writer.run_finished(
        &job.run.id,
        RunFinish {
            status,
            fault_reason: fault_reason.clone(),
            metrics_json: serde_json::to_string(&metrics).ok(),
            simulated_s,
        },
    );
    let final_q = match status {
        StoredStatus::Finished | StoredStatus::Cancelled | StoredStatus::Stopped if job.k > 0 => {
            let layout = job.stepper.layout();
            let o = layout.offsets();
            let q: Vec<f64> = (0..layout.coordinates.len())
                .map(|i| job.row[o.q + i])
                .collect();
            Some(q)
        }
        _ => None,
    };
    if let Some(twin) = &job.twin {
        let mut i = twin.lock();
        i.current_run = None;
        match status {
            StoredStatus::Faulted => {
                i.state = TwinState::Faulted;
                i.fault_reason = fault_reason.clone();
            }
            _ => {
                i.state = TwinState::Idle;
                i.fault_reason = None;
            }
        }
        if let Some(q) = &final_q {
            i.current_q = q.clone();
        }
        i.updated_at_ms = cranetwin_store::now_ms();
    }
    // The lifecycle task takes the run out of the registry once the store
    // has its end, so that a reader always finds it in one of the two.
    let _ = sinks.ended.send(RunEnded {
        run: job.run.clone(),
        twin: job.twin.clone(),
        status,
        fault: fault_reason,
        final_q,
        simulated_s,
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance of `x` to the nearest integer.
    fn off_integer(x: f64) -> f64 {
        (x - x.round()).abs()
    }

    /// Paced runs started at any instants reach their steps at the same
    /// instants once aligned (their starts a whole number of steps apart),
    /// each later by less than a step, the epoch before or after them.
    #[test]
    fn aligned_starts_are_whole_steps_apart_and_less_than_a_step_later() {
        let base = Instant::now() + Duration::from_secs(1);
        let at = |s: f64| {
            if s >= 0.0 {
                base + Duration::from_secs_f64(s)
            } else {
                base - Duration::from_secs_f64(-s)
            }
        };
        for h in [1e-3, 2e-3, 0.0137] {
            let starts = [0.0, 0.13e-3, 0.5e-3, 0.999e-3, 7.25e-3, -2.6e-3, 0.731].map(at);
            for epoch in [at(-0.4e-3), at(0.3e-3), at(5.0)] {
                let aligned = starts.map(|s| aligned_to(epoch, s, h));
                for (s, a) in starts.iter().zip(&aligned) {
                    let later = signed_secs(*a, *s);
                    assert!((0.0..h).contains(&later), "h {h}: {later} s later");
                    assert!(
                        off_integer(signed_secs(*a, epoch) / h) < 1e-6,
                        "h {h}: off the grid"
                    );
                }
                for a in &aligned {
                    assert!(off_integer(signed_secs(*a, aligned[0]) / h) < 1e-6);
                }
                // Not so before the alignment (the check can fail).
                assert!(starts
                    .iter()
                    .any(|s| off_integer(signed_secs(*s, starts[0]) / h) > 1e-3));
            }
        }
        assert_eq!(aligned_to(base, at(0.1), 0.0), at(0.1));
        assert_eq!(aligned_to(base, at(0.1), f64::NAN), at(0.1));
    }
}
