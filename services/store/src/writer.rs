//! The batching writer: one tokio task that owns every write coming from
//! the stepping path (samples, run start and finish, twin states).
//!
//! Why one task: SQLite has one writer at a time, and every transaction
//! has a fixed cost whatever its size (taking the lock, the WAL frames of
//! every page it touches, the run's bookkeeping row). Hundreds of twins
//! each committing 20 times a second would spend their time queueing for
//! the lock; one task that commits everything that arrived in the last
//! 250 ms in one transaction keeps the cost per sample small and the
//! latency bounded (500 twins at 20 Hz: one commit of ~45 ms every 250 ms,
//! see `store::bench`). A crash loses at most what arrived since the last commit
//! (≤ [`COMMIT_INTERVAL`] plus one commit).
//!
//! Stepping threads are plain std threads: [`WriterHandle`]'s sending
//! methods push onto an unbounded channel and return at once (no lock, no
//! await, no I/O). The price of "never blocks the physics" is that memory,
//! not the stepper, absorbs a slow disk; [`WriterStats`] shows the commit
//! latency that would reveal it.
//!
//! What the writer checks, it checks per message: an append of the wrong
//! width, going back in time, or for a run that is not `running` is
//! dropped and counted in [`WriterStats::appends_rejected`] (the reason in
//! [`WriterHandle::last_error`]); the rest of the batch commits. If the
//! batch transaction itself fails, each run's part is retried in its own
//! transaction, so one bad run cannot cost the others their samples.
//!
//! A database that another process keeps write-locked past the busy
//! timeout (an operator's `sqlite3` shell in a transaction) is not a bad
//! batch: the batch is kept, later messages join it, and it is tried again
//! every [`COMMIT_INTERVAL`], for up to [`HOLD_WHILE_BUSY`]. A flush
//! meanwhile answers the busy error, so a request that needed its write
//! durable can say so, and [`WriterHandle::run_withdrawn`] takes back a
//! run whose start its caller could not confirm.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use sqlx::SqliteConnection;
use tokio::sync::{mpsc, oneshot};

use super::feed_inputs::{append_inputs, check_inputs};
use super::records::now_ms;
use super::runs::{finish_run_in, start_run_in};
use super::samples::{append_rows, check_rows, compact_tail, load_cursor, RunCursor};
use super::twins::set_twin_state_in;
use super::{NewRun, RunFinish, RunStatus, Store, StoreError, TwinState};

/// The writer commits at most this often (plus on flush and shutdown).
pub const COMMIT_INTERVAL: Duration = Duration::from_millis(250);

/// How long a batch is kept while the database is busy (module docs);
/// after that it is written run by run, and what still fails is lost.
/// At 500 twins recording 20 rows a second this holds about 80 MB.
pub const HOLD_WHILE_BUSY: Duration = Duration::from_secs(60);

/// The writer task; see the module documentation.
pub struct Writer {
    store: Store,
    rx: mpsc::UnboundedReceiver<Msg>,
    stats: Arc<StatsCell>,
    batch: Batch,
    /// Append positions of the runs being written, so that a steady run
    /// costs no lookup per commit. Dropped when a run finishes, and on any
    /// failed transaction (reloaded from the database next time).
    cursors: HashMap<String, RunCursor>,
    /// Since when the pending batch has been kept because the database
    /// was busy.
    busy_since: Option<Instant>,
}

/// Cheap to clone; every clone talks to the same writer task.
#[derive(Clone, Debug)]
pub struct WriterHandle {
    tx: mpsc::UnboundedSender<Msg>,
    stats: Arc<StatsCell>,
}

/// Figures for `/metrics`: the store's latency is the duration of a commit.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WriterStats {
    /// Batches committed: one transaction each (one per run after a failed
    /// batch transaction). With `total_commit_s`, a Prometheus summary.
    pub commits: u64,
    /// Sample rows committed.
    pub rows_written: u64,
    /// Appends dropped for bad input (width, time, run not running).
    pub appends_rejected: u64,
    /// Other messages that could not be applied (an unknown twin, a run
    /// already finished) and failed transactions.
    pub errors: u64,
    /// Wall time of the last batch commit, s (from `BEGIN` to `COMMIT`
    /// done): the store latency.
    pub last_commit_s: f64,
    /// Sum of all batch commit times, s.
    pub total_commit_s: f64,
}

#[derive(Debug, Default)]
struct StatsCell {
    commits: AtomicU64,
    rows_written: AtomicU64,
    appends_rejected: AtomicU64,
    errors: AtomicU64,
    last_commit_ns: AtomicU64,
    total_commit_ns: AtomicU64,
    last_error: Mutex<Option<String>>,
}

impl StatsCell {
    fn note_error(&self, counter: &AtomicU64, message: String) {
        counter.fetch_add(1, Ordering::Relaxed);
        *self.last_error.lock().unwrap_or_else(|e| e.into_inner()) = Some(message);
    }

    fn note_commit(&self, elapsed: Duration) {
        self.commits.fetch_add(1, Ordering::Relaxed);
        let ns = u64::try_from(elapsed.as_nanos()).unwrap_or(u64::MAX);
        self.last_commit_ns.store(ns, Ordering::Relaxed);
        self.total_commit_ns.fetch_add(ns, Ordering::Relaxed);
    }
}

#[derive(Debug)]
enum Msg {
    Samples {
        run_id: String,
        rows: Vec<f64>,
    },
    FeedInputs {
        run_id: String,
        values: Vec<f64>,
    },
    RunStarted {
        run: Box<NewRun>,
        at_ms: i64,
    },
    RunFinished {
        run_id: String,
        finish: RunFinish,
        at_ms: i64,
    },
    TwinState {
        twin_id: String,
        state: TwinState,
        fault_reason: Option<String>,
        at_ms: i64,
    },
    RunWithdrawn {
        run_id: String,
        at_ms: i64,
    },
    Flush(oneshot::Sender<Result<(), StoreError>>),
    Shutdown(oneshot::Sender<Result<(), StoreError>>),
}

impl Writer {
    /// Starts the writer task on the current Tokio runtime (like
    /// `tokio::spawn`, it panics outside one) and returns its handle. The
    /// task ends on [`WriterHandle::shutdown`], or when every handle is
    /// dropped (committing what is pending either way).
    pub fn spawn(store: Store) -> WriterHandle {
        let (tx, rx) = mpsc::unbounded_channel();
        let stats = Arc::new(StatsCell::default());
        let writer = Writer {
            store,
            rx,
            stats: stats.clone(),
            batch: Batch::default(),
            cursors: HashMap::new(),
            busy_since: None,
        };
        tokio::spawn(writer.run());
        WriterHandle { tx, stats }
    }

    async fn run(mut self) {
        // When the pending batch must be committed: COMMIT_INTERVAL after
        // its first message.
        let mut deadline: Option<tokio::time::Instant> = None;
        loop {
            let msg = match deadline {
                Some(at) => tokio::select! {
                    // Time first: under a steady stream of messages the
                    // commit still happens on time.
                    biased;
                    _ = tokio::time::sleep_until(at) => {
                        let _ = self.commit().await;
                        deadline = self.next_deadline();
                        continue;
                    }
                    msg = self.rx.recv() => msg,
                },
                None => self.rx.recv().await,
            };
            match msg {
                Some(Msg::Flush(reply)) => {
                    let _ = reply.send(self.commit().await);
                    deadline = self.next_deadline();
                }
                Some(Msg::Shutdown(reply)) => {
                    self.finish(vec![reply]).await;
                    return;
                }
                Some(msg) => {
                    self.batch.push(msg, &self.stats);
                    if deadline.is_none() && !self.batch.is_empty() {
                        deadline = Some(tokio::time::Instant::now() + COMMIT_INTERVAL);
                    }
                }
                None => {
                    // Every handle dropped: commit and end.
                    let _ = self.commit().await;
                    return;
                }
            }
        }
    }

    /// Shutdown: refuse new messages, take in what was already sent, commit
    /// once, answer every waiting flush or shutdown.
    async fn finish(&mut self, mut waiting: Vec<oneshot::Sender<Result<(), StoreError>>>) {
        self.rx.close();
        while let Ok(msg) = self.rx.try_recv() {
            match msg {
                Msg::Flush(reply) | Msg::Shutdown(reply) => waiting.push(reply),
                msg => self.batch.push(msg, &self.stats),
            }
        }
        let result = self.commit().await;
        // StoreError is not Clone (sqlx::Error is not): the first waiter
        // gets the error itself, the others its text.
        let mut waiting = waiting.into_iter();
        let text = result.as_ref().err().map(ToString::to_string);
        if let Some(first) = waiting.next() {
            let _ = first.send(result);
        }
        for reply in waiting {
            let copy = match &text {
                None => Ok(()),
                Some(t) => Err(StoreError::Database(sqlx::Error::Protocol(t.clone()))),
            };
            let _ = reply.send(copy);
        }
    }

    /// A batch kept while the database is busy is tried again after an
    /// interval, whether or not more messages come.
    fn next_deadline(&self) -> Option<tokio::time::Instant> {
        (!self.batch.is_empty()).then(|| tokio::time::Instant::now() + COMMIT_INTERVAL)
    }

    /// Commits the pending batch: one transaction, or, if that fails, one
    /// per run. Returns the batch transaction's error, if it failed (some
    /// runs may then still have been saved by the retry). A busy database
    /// keeps the batch for the next attempt instead (module docs).
    async fn commit(&mut self) -> Result<(), StoreError> {
        let batch = std::mem::take(&mut self.batch);
        if batch.is_empty() {
            return Ok(());
        }
        let started = Instant::now();
        let result = self.write(&batch.runs, &batch.twins).await;
        match &result {
            Ok(()) => self.busy_since = None,
            Err(e) if e.is_busy() => {
                let since = *self.busy_since.get_or_insert(started);
                if since.elapsed() < HOLD_WHILE_BUSY {
                    self.stats.note_error(
                        &self.stats.errors,
                        format!(
                            "the database is busy; {} run(s)' writes kept for the next attempt: {e}",
                            batch.runs.len()
                        ),
                    );
                    // Nothing else ran meanwhile (this task is the only one
                    // that pushes), so the batch goes back as it was.
                    self.batch = batch;
                    return result;
                }
                self.busy_since = None;
            }
            Err(_) => {}
        }
        if let Err(e) = &result {
            self.stats.note_error(
                &self.stats.errors,
                format!("batch commit failed, retrying run by run: {e}"),
            );
            self.cursors.clear();
            for run in &batch.runs {
                if let Err(e) = self.write(std::slice::from_ref(run), &[]).await {
                    self.stats.note_error(
                        &self.stats.errors,
                        format!(
                            "run '{}': commit failed, its batch is lost: {e}",
                            run.run_id
                        ),
                    );
                }
            }
            if !batch.twins.is_empty() {
                if let Err(e) = self.write(&[], &batch.twins).await {
                    self.stats
                        .note_error(&self.stats.errors, format!("twin states lost: {e}"));
                }
            }
        }
        self.stats.note_commit(started.elapsed());
        result
    }

    /// One transaction over `runs` and `twins`. Logical problems (bad
    /// input) are counted and skipped; a database error aborts and rolls
    /// back the transaction, leaving the cursors as they were.
    async fn write(&mut self, runs: &[RunWork], twins: &[TwinWork]) -> Result<(), StoreError> {
        let mut tx = self.store.begin_write().await?;
        let mut staged: HashMap<String, Option<RunCursor>> = HashMap::new();
        let mut notes = Notes::default();
        for run in runs {
            let cursor = self.cursors.get(&run.run_id).cloned();
            let after = write_run(&mut tx, run, cursor, &mut notes).await?;
            staged.insert(run.run_id.clone(), after);
        }
        for twin in twins {
            match set_twin_state_in(
                &mut tx,
                &twin.twin_id,
                twin.state,
                twin.fault_reason.as_deref(),
                twin.at_ms,
            )
            .await
            {
                Ok(_) => {}
                Err(e) if is_fatal(&e) => return Err(e),
                Err(e) => notes.errors.push(format!("twin state: {e}")),
            }
        }
        tx.commit().await?;
        self.stats
            .rows_written
            .fetch_add(notes.rows_written, Ordering::Relaxed);
        for m in notes.rejected {
            self.stats.note_error(&self.stats.appends_rejected, m);
        }
        for m in notes.errors {
            self.stats.note_error(&self.stats.errors, m);
        }
        for (run_id, cursor) in staged {
            match cursor {
                Some(c) => self.cursors.insert(run_id, c),
                None => self.cursors.remove(&run_id),
            };
        }
        Ok(())
    }
}

/// What one transaction learned besides success.
#[derive(Default)]
struct Notes {
    rows_written: u64,
    rejected: Vec<String>,
    errors: Vec<String>,
}

/// Database failures abort the transaction; everything else is the
/// message's fault and only skips it.
fn is_fatal(e: &StoreError) -> bool {
    matches!(e, StoreError::Database(_) | StoreError::Migrate(_))
}

/// Writes one run's part of the batch: start, samples, finish, in that
/// order. Returns the cursor to keep for the run (`None`: forget it).
async fn write_run(
    conn: &mut SqliteConnection,
    run: &RunWork,
    cursor: Option<RunCursor>,
    notes: &mut Notes,
) -> Result<Option<RunCursor>, StoreError> {
    let id = &run.run_id;
    let mut cursor = cursor;
    if let Some((new, at_ms)) = &run.start {
        match start_run_in(conn, new, *at_ms).await {
            Ok(_) => cursor = None, // status changed: reload below
            Err(e) if is_fatal(&e) => return Err(e),
            Err(e) => notes.errors.push(format!("run_started '{id}': {e}")),
        }
    }
    if !run.segments.is_empty() {
        if cursor.is_none() {
            cursor = load_cursor(conn, id).await?;
        }
        match &mut cursor {
            None => notes.rejected.push(format!(
                "{} append(s) for unknown run '{id}'",
                run.segments.len()
            )),
            Some(c) if c.status != RunStatus::Running => notes.rejected.push(format!(
                "{} append(s) for run '{id}', which is {} (not running; send run_started first)",
                run.segments.len(),
                c.status
            )),
            Some(c) => {
                let mut rows: Vec<f64> =
                    Vec::with_capacity(run.segments.iter().map(Vec::len).sum());
                let mut last_t = c.last_t;
                for segment in &run.segments {
                    match check_rows(segment, c.width, last_t) {
                        Ok(t) => {
                            rows.extend_from_slice(segment);
                            last_t = Some(t);
                        }
                        Err(m) => notes.rejected.push(format!("append to run '{id}': {m}")),
                    }
                }
                if rows.is_empty() {
                } else if append_rows(conn, id, c, &rows).await? {
                    notes.rows_written += (rows.len() / c.width) as u64;
                } else {
                    // Ended behind the writer's back (Store::finish_run).
                    notes.rejected.push(format!(
                        "{} append(s) for run '{id}', which is no longer running",
                        run.segments.len()
                    ));
                    cursor = None;
                }
            }
        }
    }
    if !run.feed_inputs.is_empty() {
        let mut values: Vec<f64> = Vec::new();
        for batch in &run.feed_inputs {
            match check_inputs(batch) {
                Ok(()) => values.extend_from_slice(batch),
                Err(m) => notes
                    .rejected
                    .push(format!("feed inputs of run '{id}': {m}")),
            }
        }
        if !values.is_empty() {
            match append_inputs(conn, id, &values).await {
                Ok(()) => {}
                // A run that is not stored violates the foreign key.
                Err(StoreError::Database(sqlx::Error::Database(db)))
                    if db.is_foreign_key_violation() =>
                {
                    notes
                        .rejected
                        .push(format!("feed inputs for unknown run '{id}'"))
                }
                Err(e) => return Err(e),
            }
        }
    }
    if let Some((finish, at_ms)) = &run.finish {
        // The run's samples are complete: make its tail one chunk.
        if cursor.is_none() {
            cursor = load_cursor(conn, id).await?;
        }
        if let Some(c) = &mut cursor {
            if c.status == RunStatus::Running {
                compact_tail(conn, id, c).await?;
            }
        }
        match finish_run_in(conn, id, finish, *at_ms).await {
            Ok(_) => {}
            Err(e) if is_fatal(&e) => return Err(e),
            Err(e) => notes.errors.push(format!("run_finished '{id}': {e}")),
        }
        return Ok(None);
    }
    Ok(cursor)
}

/// Messages gathered since the last commit, grouped by run in the order
/// runs were first mentioned.
#[derive(Default)]
struct Batch {
    runs: Vec<RunWork>,
    index: HashMap<String, usize>,
    twins: Vec<TwinWork>,
}

struct RunWork {
    run_id: String,
    start: Option<(NewRun, i64)>,
    segments: Vec<Vec<f64>>,
    feed_inputs: Vec<Vec<f64>>,
    finish: Option<(RunFinish, i64)>,
}

struct TwinWork {
    twin_id: String,
    state: TwinState,
    fault_reason: Option<String>,
    at_ms: i64,
}

impl Batch {
    fn is_empty(&self) -> bool {
        self.runs.is_empty() && self.twins.is_empty()
    }

    fn run(&mut self, run_id: &str) -> &mut RunWork {
        let i = match self.index.get(run_id) {
            Some(&i) => i,
            None => {
                self.runs.push(RunWork {
                    run_id: run_id.to_owned(),
                    start: None,
                    segments: Vec::new(),
                    feed_inputs: Vec::new(),
                    finish: None,
                });
                self.index.insert(run_id.to_owned(), self.runs.len() - 1);
                self.runs.len() - 1
            }
        };
        &mut self.runs[i]
    }

    fn push(&mut self, msg: Msg, stats: &StatsCell) {
        match msg {
            Msg::Samples { run_id, rows } => {
                let work = self.run(&run_id);
                if work.finish.is_some() {
                    stats.note_error(
                        &stats.appends_rejected,
                        format!("append to run '{run_id}' after run_finished"),
                    );
                } else if !rows.is_empty() {
                    work.segments.push(rows);
                }
            }
            Msg::FeedInputs { run_id, values } => {
                let work = self.run(&run_id);
                if work.finish.is_some() {
                    stats.note_error(
                        &stats.appends_rejected,
                        format!("feed inputs for run '{run_id}' after run_finished"),
                    );
                } else if !values.is_empty() {
                    work.feed_inputs.push(values);
                }
            }
            Msg::RunStarted { run, at_ms } => {
                let work = self.run(&run.id);
                if work.start.is_some() || work.finish.is_some() {
                    stats.note_error(
                        &stats.errors,
                        format!(
                            "run_started '{}' twice in one batch, or after run_finished",
                            run.id
                        ),
                    );
                } else {
                    work.start = Some((*run, at_ms));
                }
            }
            Msg::RunFinished {
                run_id,
                finish,
                at_ms,
            } => {
                let work = self.run(&run_id);
                if work.finish.is_some() {
                    stats.note_error(&stats.errors, format!("run_finished '{run_id}' twice"));
                } else {
                    work.finish = Some((finish, at_ms));
                }
            }
            Msg::TwinState {
                twin_id,
                state,
                fault_reason,
                at_ms,
            } => {
                self.twins.push(TwinWork {
                    twin_id,
                    state,
                    fault_reason,
                    at_ms,
                });
            }
            Msg::RunWithdrawn { run_id, at_ms } => {
                let pending_start = self
                    .index
                    .get(&run_id)
                    .is_some_and(|&i| self.runs[i].start.is_some());
                if pending_start {
                    // Never committed: as if it had never been sent.
                    self.remove_run(&run_id);
                } else {
                    // Committed after all (a batch written run by run once
                    // the busy hold ran out): it ends without having run.
                    let work = self.run(&run_id);
                    work.segments.clear();
                    work.feed_inputs.clear();
                    work.finish = Some((
                        RunFinish {
                            status: RunStatus::Cancelled,
                            fault_reason: None,
                            metrics_json: None,
                            simulated_s: 0.0,
                        },
                        at_ms,
                    ));
                }
            }
            Msg::Flush(_) | Msg::Shutdown(_) => {}
        }
    }

    fn remove_run(&mut self, run_id: &str) {
        if let Some(i) = self.index.remove(run_id) {
            self.runs.swap_remove(i);
            if let Some(moved) = self.runs.get(i) {
                self.index.insert(moved.run_id.clone(), i);
            }
        }
    }
}

impl WriterHandle {
    fn send(&self, msg: Msg) -> Result<(), StoreError> {
        self.tx.send(msg).map_err(|_| StoreError::WriterClosed)
    }

    /// Queues sample rows of a run: `rows` is a whole number of rows of the
    /// run's width, row-major, `t_s` first and never decreasing. The run
    /// must be `running` when the batch commits (insert it so, or send
    /// [`run_started`](Self::run_started) first). Never blocks.
    pub fn append_samples(&self, run_id: &str, rows: Vec<f64>) -> Result<(), StoreError> {
        self.send(Msg::Samples {
            run_id: run_id.to_owned(),
            rows,
        })
    }

    /// Queues motion-feed inputs a run took (see `feed_inputs`): a whole
    /// number of [`crate::FEED_INPUT_WIDTH`]-value inputs, in the order the
    /// run took them. Committed with the run's samples. Never blocks.
    pub fn append_feed_inputs(&self, run_id: &str, values: Vec<f64>) -> Result<(), StoreError> {
        self.send(Msg::FeedInputs {
            run_id: run_id.to_owned(),
            values,
        })
    }

    /// Queues "this run is now running": inserts it as `running` if it is
    /// not stored yet, or moves it from `queued` to `running`, with the
    /// current time as `started_at`. Never blocks.
    pub fn run_started(&self, run: NewRun) -> Result<(), StoreError> {
        self.send(Msg::RunStarted {
            run: Box::new(run),
            at_ms: now_ms(),
        })
    }

    /// Queues the end of a run; it commits after the run's samples sent
    /// before it. Appends for the run after this are rejected. Never
    /// blocks.
    pub fn run_finished(&self, run_id: &str, finish: RunFinish) -> Result<(), StoreError> {
        self.send(Msg::RunFinished {
            run_id: run_id.to_owned(),
            finish,
            at_ms: now_ms(),
        })
    }

    /// Takes back a run whose [`run_started`](Self::run_started) its
    /// caller could not confirm (the flush after it failed): a start still
    /// pending is dropped with everything queued for the run; a start that
    /// was committed meanwhile is finished as `cancelled`. Never blocks.
    pub fn run_withdrawn(&self, run_id: &str) -> Result<(), StoreError> {
        self.send(Msg::RunWithdrawn {
            run_id: run_id.to_owned(),
            at_ms: now_ms(),
        })
    }

    /// Queues a twin's state change (a fault seen by its stepper). Never
    /// blocks.
    pub fn twin_state(
        &self,
        twin_id: &str,
        state: TwinState,
        fault_reason: Option<String>,
    ) -> Result<(), StoreError> {
        self.send(Msg::TwinState {
            twin_id: twin_id.to_owned(),
            state,
            fault_reason,
            at_ms: now_ms(),
        })
    }

    /// Commits everything sent before this call, now, and returns when it
    /// is durable. `Err` if the writer is gone or the commit failed.
    pub async fn flush(&self) -> Result<(), StoreError> {
        let (reply, wait) = oneshot::channel();
        self.send(Msg::Flush(reply))?;
        wait.await.map_err(|_| StoreError::WriterClosed)?
    }

    /// Commits everything sent before this call and stops the writer; any
    /// later send on any clone fails with `WriterClosed`. For graceful
    /// shutdown (SIGTERM), after the steppers have sent their last samples
    /// and `run_finished`.
    pub async fn shutdown(&self) -> Result<(), StoreError> {
        let (reply, wait) = oneshot::channel();
        self.send(Msg::Shutdown(reply))?;
        wait.await.map_err(|_| StoreError::WriterClosed)?
    }

    pub fn stats(&self) -> WriterStats {
        let s = &self.stats;
        WriterStats {
            commits: s.commits.load(Ordering::Relaxed),
            rows_written: s.rows_written.load(Ordering::Relaxed),
            appends_rejected: s.appends_rejected.load(Ordering::Relaxed),
            errors: s.errors.load(Ordering::Relaxed),
            last_commit_s: s.last_commit_ns.load(Ordering::Relaxed) as f64 * 1e-9,
            total_commit_s: s.total_commit_ns.load(Ordering::Relaxed) as f64 * 1e-9,
        }
    }

    /// The last rejection or failure, for logs and the status page.
    pub fn last_error(&self) -> Option<String> {
        self.stats
            .last_error
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    /// Whether the writer task has ended.
    pub fn is_closed(&self) -> bool {
        self.tx.is_closed()
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{new_run, new_twin, rows, TempDb};
    use super::super::TrajectoryQuery;
    use super::super::{RunFinish, RunStatus, Store, TwinState};
    use super::*;

    async fn open(name: &str) -> (TempDb, Store) {
        let db = TempDb::new(name);
        let store = Store::open(db.path()).await.unwrap();
        (db, store)
    }

    #[tokio::test]
    async fn many_appends_make_few_commits_and_flush_makes_them_visible() {
        let (_db, store) = open("writer-batch").await;
        let w = Writer::spawn(store.clone());
        w.run_started(new_run("r", None, 4, RunStatus::Running))
            .unwrap();
        for i in 0..1000 {
            w.append_samples("r", rows(i, 1, 4)).unwrap();
        }
        w.flush().await.unwrap();
        let s = w.stats();
        // Sending 1000 messages takes far less than COMMIT_INTERVAL: the
        // flush commits them all, at most one timer commit came first.
        assert!(s.commits <= 2, "{s:?}");
        assert_eq!(s.rows_written, 1000);
        assert_eq!(
            (s.appends_rejected, s.errors),
            (0, 0),
            "{:?}",
            w.last_error()
        );
        assert!(s.last_commit_s > 0.0 && s.total_commit_s >= s.last_commit_s);
        let run = store.get_run("r").await.unwrap();
        assert_eq!(run.status, RunStatus::Running);
        assert!(run.started_at_ms.is_some());
        assert_eq!(run.sample_count, 1000);
        assert_eq!(run.simulated_s, 999.0 / 20.0);
        let t = store.trajectory("r", TrajectoryQuery::all()).await.unwrap();
        assert_eq!(t.data, rows(0, 1000, 4));
        // A flush with nothing pending commits nothing.
        w.flush().await.unwrap();
        assert_eq!(w.stats().commits, s.commits);
    }

    #[tokio::test]
    async fn feed_inputs_come_back_in_order_bit_for_bit() {
        let (_db, store) = open("writer-feed-inputs").await;
        let w = Writer::spawn(store.clone());
        w.run_started(new_run("r", None, 3, RunStatus::Running))
            .unwrap();
        let input = |k: usize| -> Vec<f64> {
            let mut v = vec![k as f64, 0.05 * k as f64, 0.1, -0.02, 0.01, 0.0];
            // Rates given, accelerations not (NaN), on odd inputs.
            let rate = if k % 2 == 1 { 0.3 } else { f64::NAN };
            v.extend([rate; 4]);
            v.extend([f64::NAN; 4]);
            v
        };
        w.append_feed_inputs("r", [input(0), input(1)].concat())
            .unwrap();
        w.flush().await.unwrap();
        w.append_feed_inputs("r", input(5)).unwrap();
        // Not whole inputs: rejected, nothing else lost.
        w.append_feed_inputs("r", vec![1.0; 5]).unwrap();
        w.append_feed_inputs("nobody", input(0)).unwrap();
        w.flush().await.unwrap();
        let back = store.feed_inputs("r").await.unwrap();
        let want = [input(0), input(1), input(5)].concat();
        assert_eq!(back.len(), want.len());
        assert!(back
            .iter()
            .zip(&want)
            .all(|(a, b)| a.to_bits() == b.to_bits()));
        assert_eq!(w.stats().appends_rejected, 2, "{:?}", w.last_error());
        assert!(store.feed_inputs("r2").await.is_err());
        assert_eq!(store.feed_input_count("r").await.unwrap(), 3);
        w.run_started(new_run("quiet", None, 3, RunStatus::Running))
            .unwrap();
        w.flush().await.unwrap();
        assert_eq!(store.feed_input_count("quiet").await.unwrap(), 0);
        assert!(store.feed_input_count("r2").await.is_err());
    }

    #[tokio::test]
    async fn the_timer_commits_without_a_flush() {
        let (db, store) = open("writer-timer").await;
        let w = Writer::spawn(store.clone());
        w.run_started(new_run("r", None, 3, RunStatus::Running))
            .unwrap();
        w.append_samples("r", rows(0, 10, 3)).unwrap();
        tokio::time::sleep(COMMIT_INTERVAL * 4).await;
        assert_eq!(w.stats().commits, 1);
        // Durable: another pool on the same file (as a restarted process
        // would) sees the rows.
        let other = Store::open(db.path()).await.unwrap();
        assert_eq!(other.get_run("r").await.unwrap().sample_count, 10);
        // A steady stream commits about every COMMIT_INTERVAL, not per
        // message.
        let started = std::time::Instant::now();
        let mut i = 10;
        while started.elapsed() < COMMIT_INTERVAL * 4 {
            w.append_samples("r", rows(i, 1, 3)).unwrap();
            i += 1;
            tokio::time::sleep(std::time::Duration::from_millis(5)).await;
        }
        w.flush().await.unwrap();
        let commits = w.stats().commits - 1;
        assert!(
            (2..=7).contains(&commits),
            "{commits} commits for ~1 s of appends"
        );
        assert_eq!(store.get_run("r").await.unwrap().sample_count as usize, i);
    }

    #[tokio::test]
    async fn bad_appends_are_rejected_and_the_rest_commits() {
        let (_db, store) = open("writer-reject").await;
        store
            .insert_run(&new_run("queued", None, 3, RunStatus::Queued))
            .await
            .unwrap();
        let w = Writer::spawn(store.clone());
        w.run_started(new_run("good", None, 3, RunStatus::Running))
            .unwrap();
        w.append_samples("good", rows(0, 5, 3)).unwrap();
        w.append_samples("good", vec![1.0, 2.0]).unwrap(); // not a whole row
        w.append_samples("good", rows(2, 1, 3)).unwrap(); // back in time
        w.append_samples("good", vec![f64::NAN, 0.0, 0.0]).unwrap(); // no time
        w.append_samples("good", rows(5, 5, 3)).unwrap();
        w.append_samples("ghost", rows(0, 1, 3)).unwrap();
        w.append_samples("queued", rows(0, 1, 3)).unwrap();
        w.flush().await.unwrap();
        let s = w.stats();
        assert_eq!(s.rows_written, 10);
        assert_eq!(s.appends_rejected, 5, "{:?}", w.last_error());
        assert!(w.last_error().unwrap().contains("queued"));
        let t = store
            .trajectory("good", TrajectoryQuery::all())
            .await
            .unwrap();
        assert_eq!(t.data, rows(0, 10, 3));
        assert_eq!(store.get_run("queued").await.unwrap().sample_count, 0);

        // Across commits too: time may not go back from the last commit.
        w.append_samples("good", rows(3, 1, 3)).unwrap();
        w.flush().await.unwrap();
        assert_eq!(w.stats().appends_rejected, 6);
        assert!(w.last_error().unwrap().contains("back in time"));
    }

    #[tokio::test]
    async fn a_run_from_start_to_finish_through_the_writer() {
        let (_db, store) = open("writer-finish").await;
        store.insert_twin(&new_twin("c1", "mv-a")).await.unwrap();
        // The scheduler stores the run queued (so the API can show it),
        // the stepper starts it, records, faults the twin and finishes.
        store
            .insert_run(&new_run("r", Some("c1"), 3, RunStatus::Queued))
            .await
            .unwrap();
        let w = Writer::spawn(store.clone());
        w.twin_state("c1", TwinState::Running, None).unwrap();
        w.run_started(new_run("r", Some("c1"), 3, RunStatus::Running))
            .unwrap();
        w.append_samples("r", rows(0, 40, 3)).unwrap();
        w.flush().await.unwrap();
        assert_eq!(
            store.get_twin("c1").await.unwrap().state,
            TwinState::Running
        );
        w.append_samples("r", rows(40, 10, 3)).unwrap();
        w.run_finished(
            "r",
            RunFinish {
                status: RunStatus::Faulted,
                fault_reason: Some("rope length below 0.5 m".into()),
                metrics_json: Some(r#"{"settling_time_s":null}"#.into()),
                simulated_s: 2.49,
            },
        )
        .unwrap();
        w.twin_state(
            "c1",
            TwinState::Faulted,
            Some("rope length below 0.5 m".into()),
        )
        .unwrap();
        w.append_samples("r", rows(50, 1, 3)).unwrap(); // after the end
        w.twin_state("nobody", TwinState::Idle, None).unwrap();
        w.flush().await.unwrap();

        let run = store.get_run("r").await.unwrap();
        assert_eq!(run.status, RunStatus::Faulted);
        assert_eq!(run.sample_count, 50);
        assert_eq!(run.simulated_s, 2.49);
        assert!(run.finished_at_ms.is_some());
        let twin = store.get_twin("c1").await.unwrap();
        assert_eq!(twin.state, TwinState::Faulted);
        assert_eq!(
            twin.fault_reason.as_deref(),
            Some("rope length below 0.5 m")
        );
        let s = w.stats();
        assert_eq!(
            (s.appends_rejected, s.errors),
            (1, 1),
            "{:?}",
            w.last_error()
        );

        // The run is closed for good, also in a later batch.
        w.append_samples("r", rows(60, 1, 3)).unwrap();
        w.flush().await.unwrap();
        assert_eq!(w.stats().appends_rejected, 2);
        assert_eq!(store.get_run("r").await.unwrap().sample_count, 50);
    }

    #[tokio::test]
    async fn a_run_ended_directly_takes_no_more_samples() {
        let (_db, store) = open("writer-ended").await;
        let w = Writer::spawn(store.clone());
        w.run_started(new_run("r", None, 2, RunStatus::Running))
            .unwrap();
        w.append_samples("r", rows(0, 4, 2)).unwrap();
        w.flush().await.unwrap();
        // Cancelled through the Store while the writer caches its cursor.
        store
            .update_run_status("r", RunStatus::Cancelled, Some("operator"))
            .await
            .unwrap();
        w.append_samples("r", rows(4, 4, 2)).unwrap();
        w.flush().await.unwrap();
        assert_eq!(w.stats().appends_rejected, 1);
        assert!(w.last_error().unwrap().contains("no longer running"));
        let run = store.get_run("r").await.unwrap();
        assert_eq!((run.status, run.sample_count), (RunStatus::Cancelled, 4));
        let t = store.trajectory("r", TrajectoryQuery::all()).await.unwrap();
        assert_eq!(t.data, rows(0, 4, 2));
    }

    #[tokio::test]
    async fn shutdown_commits_what_is_pending_then_refuses() {
        let (_db, store) = open("writer-shutdown").await;
        let w = Writer::spawn(store.clone());
        let other = w.clone();
        w.run_started(new_run("r", None, 2, RunStatus::Running))
            .unwrap();
        w.append_samples("r", rows(0, 7, 2)).unwrap();
        w.shutdown().await.unwrap();
        assert_eq!(store.get_run("r").await.unwrap().sample_count, 7);
        assert!(other.is_closed());
        assert!(matches!(
            other.append_samples("r", rows(7, 1, 2)),
            Err(StoreError::WriterClosed)
        ));
        assert!(matches!(other.flush().await, Err(StoreError::WriterClosed)));
        assert!(matches!(
            other.shutdown().await,
            Err(StoreError::WriterClosed)
        ));
    }

    #[tokio::test]
    async fn dropping_every_handle_commits_and_ends_the_task() {
        let (_db, store) = open("writer-drop").await;
        let w = Writer::spawn(store.clone());
        w.run_started(new_run("r", None, 2, RunStatus::Running))
            .unwrap();
        w.append_samples("r", rows(0, 3, 2)).unwrap();
        drop(w);
        for _ in 0..100 {
            if matches!(store.get_run("r").await, Ok(r) if r.sample_count == 3) {
                return;
            }
            tokio::time::sleep(std::time::Duration::from_millis(10)).await;
        }
        panic!("pending rows were not committed after the last handle dropped");
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn stepping_threads_send_without_async() {
        let (_db, store) = open("writer-threads").await;
        let w = Writer::spawn(store.clone());
        let threads: Vec<_> = (0..4)
            .map(|k| {
                let w = w.clone();
                std::thread::spawn(move || {
                    let id = format!("run-{k}");
                    w.run_started(new_run(&id, None, 5, RunStatus::Running))
                        .unwrap();
                    for i in 0..250 {
                        w.append_samples(&id, rows(i, 1, 5)).unwrap();
                    }
                })
            })
            .collect();
        for t in threads {
            t.join().unwrap();
        }
        w.flush().await.unwrap();
        for k in 0..4 {
            let t = store
                .trajectory(&format!("run-{k}"), TrajectoryQuery::all())
                .await
                .unwrap();
            assert_eq!(t.data, rows(0, 250, 5));
        }
        assert_eq!(w.stats().rows_written, 1000);
    }

    /// Another connection holds the write lock past the busy timeout: the
    /// flush says busy, nothing is lost (the batch is kept and later
    /// messages join it), and a run withdrawn meanwhile leaves no trace.
    /// A run withdrawn after its start was committed ends `cancelled`.
    #[tokio::test]
    async fn a_busy_database_keeps_the_batch_and_a_withdrawn_run_leaves_nothing() {
        let (db, store) = open("writer-busy").await;
        let w = Writer::spawn(store.clone());
        w.run_started(new_run("kept", None, 2, RunStatus::Running))
            .unwrap();
        w.run_started(new_run("late", None, 2, RunStatus::Running))
            .unwrap();
        w.flush().await.unwrap();
        let mut other = super::super::testing::hold_write_lock(db.path()).await;
        w.append_samples("kept", rows(0, 2, 2)).unwrap();
        w.run_started(new_run("gone", None, 2, RunStatus::Running))
            .unwrap();
        w.append_samples("gone", rows(0, 2, 2)).unwrap();
        let err = w.flush().await.unwrap_err();
        assert!(err.is_busy(), "{err}");
        w.run_withdrawn("gone").unwrap();
        w.run_withdrawn("late").unwrap();
        w.append_samples("kept", rows(2, 3, 2)).unwrap();
        sqlx::query("ROLLBACK").execute(&mut other).await.unwrap();
        w.flush().await.unwrap();
        let kept = store
            .trajectory("kept", TrajectoryQuery::all())
            .await
            .unwrap();
        assert_eq!(kept.data, rows(0, 5, 2));
        assert!(matches!(
            store.get_run("gone").await,
            Err(StoreError::NotFound { .. })
        ));
        let late = store.get_run("late").await.unwrap();
        assert_eq!(late.status, RunStatus::Cancelled);
        assert_eq!(late.sample_count, 0);
        assert_eq!(w.stats().appends_rejected, 0, "{:?}", w.last_error());
    }

    #[tokio::test]
    async fn a_failed_batch_is_retried_run_by_run() {
        let (_db, store) = open("writer-retry").await;
        let w = Writer::spawn(store.clone());
        for id in ["a", "b"] {
            w.run_started(new_run(id, None, 2, RunStatus::Running))
                .unwrap();
            w.append_samples(id, rows(0, 2, 2)).unwrap();
        }
        w.flush().await.unwrap();
        // A database failure confined to run "a" (a trigger stands in for
        // a damaged page or a full disk): it fails the batch transaction.
        sqlx::query(
            "CREATE TRIGGER fail_a BEFORE INSERT ON sample_chunks WHEN NEW.run_id = 'a' \
             BEGIN SELECT RAISE(ABORT, 'simulated failure'); END",
        )
        .execute(store.pool())
        .await
        .unwrap();
        w.append_samples("a", rows(2, 2, 2)).unwrap();
        w.append_samples("b", rows(2, 2, 2)).unwrap();
        let err = w.flush().await.unwrap_err();
        assert!(err.to_string().contains("simulated failure"), "{err}");
        // "b" was saved by the retry; "a" lost this batch, and nothing of
        // it is half-written.
        assert_eq!(store.get_run("b").await.unwrap().sample_count, 4);
        assert_eq!(store.get_run("a").await.unwrap().sample_count, 2);
        let s = w.stats();
        assert_eq!(
            (s.errors, s.appends_rejected),
            (2, 0),
            "{:?}",
            w.last_error()
        );
        assert!(w.last_error().unwrap().contains("run 'a'"));
        // The failure passes; the writer goes on for both.
        sqlx::query("DROP TRIGGER fail_a")
            .execute(store.pool())
            .await
            .unwrap();
        w.append_samples("a", rows(4, 1, 2)).unwrap();
        w.append_samples("b", rows(4, 1, 2)).unwrap();
        w.flush().await.unwrap();
        let a = store.trajectory("a", TrajectoryQuery::all()).await.unwrap();
        assert_eq!(a.data, [rows(0, 2, 2), rows(4, 1, 2)].concat());
        assert_eq!(store.get_run("b").await.unwrap().sample_count, 5);
    }

    #[tokio::test]
    async fn after_a_crash_committed_samples_survive_and_the_run_is_interrupted() {
        let db = TempDb::new("writer-crash");
        let path = db.path().to_owned();
        // The "process" that crashes: its own runtime, dropped with rows
        // still pending. On a current-thread runtime the writer task cannot
        // run between the last send and the drop.
        std::thread::spawn(move || {
            let rt = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
                .unwrap();
            rt.block_on(async {
                let store = Store::open(&path).await.unwrap();
                let w = Writer::spawn(store.clone());
                w.run_started(new_run("r", None, 3, RunStatus::Running))
                    .unwrap();
                w.append_samples("r", rows(0, 20, 3)).unwrap();
                w.flush().await.unwrap();
                w.append_samples("r", rows(20, 20, 3)).unwrap();
            });
            drop(rt);
        })
        .join()
        .unwrap();
        let store = Store::open(db.path()).await.unwrap();
        assert_eq!(store.mark_interrupted().await.unwrap(), ["r"]);
        let run = store.get_run("r").await.unwrap();
        assert_eq!(run.status, RunStatus::Interrupted);
        assert_eq!(run.sample_count, 20);
        let t = store.trajectory("r", TrajectoryQuery::all()).await.unwrap();
        assert_eq!(t.data, rows(0, 20, 3));
    }
}
