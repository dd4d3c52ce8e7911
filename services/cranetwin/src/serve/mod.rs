//! `cranetwin serve`: many crane twins over REST and Zenoh, every run kept
//! in SQLite. Start-up: configuration, store (migrations; runs left
//! running by a crash are marked interrupted), the Zenoh session (opening
//! beside the service if its router is not up yet), twins loaded and
//! declared on the bus, workers, HTTP. Shutdown (SIGINT/SIGTERM):
//! stop taking requests, stop the runs (status `stopped`, samples
//! flushed), flush the store, close the bus.

pub mod bus;
pub mod config;
pub mod error;
pub mod http;
pub mod plan;
pub mod priority;
pub mod recorded;
pub mod registry;
pub mod routes;
pub mod scheduler;
pub mod sensor;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use cranetwin_api::bus as keys;
use cranetwin_api::rest::TwinState;
use cranetwin_dynamics::model::{Coordinate, CoordinateKind};
use serde_json::json;
use tokio::sync::mpsc;

use self::bus::{Bus, BusHandle, BusMsg};
use self::config::{ServeArgs, ServeConfig};
use self::registry::{LiveMessage, Registry, StoredTwin, TwinEntry};
use self::scheduler::{RunEnded, Scheduler, Sinks};
use cranetwin_store::{self as store, Store, TrajectoryQuery, TwinFilter, WriterHandle};

/// What every request handler sees.
pub struct AppState {
    pub config: ServeConfig,
    pub registry: Arc<Registry>,
    pub store: Store,
    pub writer: WriterHandle,
    pub scheduler: Scheduler,
    pub bus: Arc<Bus>,
    pub bus_handle: BusHandle,
    pub started: Instant,
    pub stopping: AtomicBool,
    /// Set once the runs are stopped: HTTP drains, SSE streams end.
    pub shutdown: tokio::sync::watch::Sender<bool>,
    /// Values that trajectory answers in flight may hold, all together.
    pub fetch_budget: Arc<tokio::sync::Semaphore>,
    /// What the HTTP listener counts.
    pub listener: Arc<http::ListenerStats>,
    /// Taken by `DELETE /runs/{id}` from its look for twins that replay the
    /// run to the deletion, and by a create or PATCH that gives a twin a
    /// `recorded` source from its check of the run until the twin holds
    /// the source (`recorded::hold_replayable`): a run is never deleted
    /// under a twin that has just started to replay it.
    pub recorded_motion: tokio::sync::Mutex<()>,
}

/// How long start-up waits for the Zenoh session before serving without
/// it (it opens in the background).
const BUS_SETTLE: std::time::Duration = std::time::Duration::from_secs(2);

/// How long a stopping service waits for HTTP requests in flight.
const HTTP_DRAIN: std::time::Duration = std::time::Duration::from_secs(5);

fn api_state(s: store::TwinState) -> TwinState {
    match s {
        store::TwinState::Idle => TwinState::Idle,
        store::TwinState::Running => TwinState::Running,
        store::TwinState::Faulted => TwinState::Faulted,
    }
}

pub fn store_state(s: TwinState) -> store::TwinState {
    match s {
        TwinState::Idle => store::TwinState::Idle,
        TwinState::Running => store::TwinState::Running,
        TwinState::Faulted => store::TwinState::Faulted,
    }
}

/// Runs the service until SIGINT or SIGTERM.
pub fn serve(args: &ServeArgs) -> anyhow::Result<()> {
    let config = ServeConfig::resolve(args).map_err(anyhow::Error::msg)?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    runtime.block_on(run(config))
}

async fn run(config: ServeConfig) -> anyhow::Result<()> {
    let store = Store::open(&config.db)
        .await
        .map_err(|e| anyhow::anyhow!("{}: {e}", config.db.display()))?;
    let interrupted = store.mark_interrupted().await?;
    if !interrupted.is_empty() {
        eprintln!(
            "cranetwin: {} run(s) were interrupted by the last shutdown: {}",
            interrupted.len(),
            interrupted.join(", ")
        );
    }
    let zenoh_config = bus::config(config.zenoh_config.as_deref()).map_err(anyhow::Error::msg)?;
    let (bus, bus_handle, mut bus_opened) = Bus::start(zenoh_config);
    // A session that opens or fails at once (peer mode, a port taken, a
    // bad endpoint) is settled before the service listens; one that waits
    // for its router (client mode) opens while the service runs.
    let mut bus_settled = false;
    if let Ok(r) = tokio::time::timeout(BUS_SETTLE, &mut bus_opened).await {
        bus_settled = true;
        match r {
            // No twin is attached before they are loaded (below).
            Ok(Ok(refused)) => debug_assert!(refused.is_empty()),
            Ok(Err(e)) => anyhow::bail!(e),
            Err(_) => anyhow::bail!("zenoh: the session task ended"),
        }
    } else {
        eprintln!(
            "cranetwin: the zenoh session is not open yet (waiting for its router); serving without it meanwhile"
        );
    }
    let writer = store::Writer::spawn(store.clone());
    let registry = Arc::new(Registry::default());
    let resume = last_poses(&store, &interrupted).await;
    load_twins(&store, &registry, &bus, &resume).await?;

    let (ended_tx, ended_rx) = mpsc::unbounded_channel();
    let sinks = Sinks::new(writer.clone(), bus_handle.clone(), ended_tx);
    let scheduler = Scheduler::start(config.workers, config.step_in_lanes, sinks);
    // The workers and SQLite keep their priority; HTTP, Zenoh and the
    // writer task yield to them (serve/priority.rs).
    priority::lower_all_but(&[scheduler::WORKER_THREAD_PREFIX, priority::KEEP_SQLITE]);
    let listener = tokio::net::TcpListener::bind(config.listen)
        .await
        .map_err(|e| anyhow::anyhow!("listen on {}: {e}", config.listen))?;
    let local = listener.local_addr()?;
    let fetch_budget = config.trajectory_budget_values;
    let state = Arc::new(AppState {
        config,
        registry,
        store: store.clone(),
        writer: writer.clone(),
        scheduler,
        bus: bus.clone(),
        bus_handle,
        started: Instant::now(),
        stopping: AtomicBool::new(false),
        shutdown: tokio::sync::watch::channel(false).0,
        fetch_budget: Arc::new(tokio::sync::Semaphore::new(fetch_budget)),
        recorded_motion: tokio::sync::Mutex::new(()),
        listener: Arc::default(),
    });
    let lifecycle = tokio::spawn(lifecycle(state.clone(), ended_rx));
    // The line tests and scripts wait for.
    eprintln!(
        "cranetwin: listening on http://{local} (database {}, {} workers)",
        state.config.db.display(),
        state.config.workers
    );
    let app = routes::router(state.clone());
    let limits = http::Limits {
        header_read_timeout: state.config.header_read_timeout,
        max_connections: state.config.max_connections,
        max_connections_per_client: state.config.max_connections_per_client,
    };
    let server = http::serve(
        listener,
        app,
        limits,
        state.listener.clone(),
        state.shutdown.subscribe(),
    );
    let mut server = std::pin::pin!(server);
    let mut signal = std::pin::pin!(shutdown_signal());
    let mut bus_failed = None;
    let ended_early = loop {
        tokio::select! {
            r = &mut server => break Some(r),
            _ = &mut signal => break None,
            r = &mut bus_opened, if !bus_settled => {
                bus_settled = true;
                match r {
                    Ok(Ok(refused)) => {
                        eprintln!("cranetwin: the zenoh session is open");
                        // Faulted in memory by the bus; stored so, as at
                        // start-up, until a PATCH mends them. In each
                        // twin's document turn: a PATCH that mended one
                        // meanwhile is what the store keeps.
                        let st = state.clone();
                        tokio::spawn(async move {
                            for id in refused {
                                if let Some(twin) = st.registry.twin(&id) {
                                    store_twin_as_it_is(&st, &twin, "its refused feed").await;
                                }
                            }
                        });
                    }
                    // The session gave up (a client whose `connect.timeout_ms`
                    // ran out): the service stops, as it would at start-up.
                    Ok(Err(e)) => {
                        eprintln!("cranetwin: {e}");
                        bus_failed = Some(e);
                        break None;
                    }
                    Err(_) => {
                        bus_failed = Some("zenoh: the session task ended".to_string());
                        break None;
                    }
                }
            }
        }
    };
    state.stopping.store(true, Ordering::Release);
    eprintln!("cranetwin: shutting down");
    // Stop the runs first, whatever HTTP clients hold open (a browser's
    // SSE stream never ends by itself): their last samples and `stopped`
    // go to the writer.
    let st = state.clone();
    tokio::task::spawn_blocking(move || st.scheduler.shutdown()).await?;
    // Then HTTP: the SSE streams end, requests in flight get a few seconds.
    let _ = state.shutdown.send(true);
    match ended_early {
        Some(()) => {}
        None => {
            if tokio::time::timeout(HTTP_DRAIN, &mut server).await.is_err() {
                eprintln!(
                    "cranetwin: HTTP connections still open after {} s, closed",
                    HTTP_DRAIN.as_secs()
                );
            }
        }
    }
    // The workers are gone, and with them the senders of run endings: the
    // lifecycle task persists the last ones and ends.
    let _ = tokio::time::timeout(std::time::Duration::from_secs(5), lifecycle).await;
    writer.shutdown().await?;
    bus.close().await;
    store.close().await;
    eprintln!("cranetwin: stopped");
    match bus_failed {
        Some(e) => Err(anyhow::anyhow!(e)),
        None => Ok(()),
    }
}

async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    tokio::select! {
        _ = ctrl_c => {},
        _ = term => {},
    }
}

/// Where the crane of each interrupted transfer was at its last stored
/// sample (twin id → `q`): a restart puts the twin there, as a finished
/// run would, rather than where the run started. A run whose samples
/// cannot be read leaves its twin where it was (and says so).
async fn last_poses(
    store: &Store,
    interrupted: &[String],
) -> std::collections::HashMap<String, (String, Vec<f64>)> {
    let mut poses = std::collections::HashMap::new();
    // Oldest first: a twin's newest interrupted run wins.
    for run_id in interrupted {
        let Ok(run) = store.get_run(run_id).await else {
            continue;
        };
        let Some(twin_id) = run.twin_id else { continue };
        match store.trajectory(run_id, TrajectoryQuery::all().max_points(1)).await {
            Ok(t) if !t.data.is_empty() => {
                // Columns: t_s, then q, then q̇ (`<name>_dot`).
                let n = t
                    .columns
                    .iter()
                    .skip(1)
                    .take_while(|c| !c.ends_with("_dot"))
                    .count();
                poses.insert(twin_id, (run_id.clone(), t.data[1..1 + n].to_vec()));
            }
            Ok(_) => {}
            Err(e) => eprintln!(
                "cranetwin: run {run_id}: its last pose is unreadable ({e}); its twin stays where the run started"
            ),
        }
    }
    poses
}

/// Twins from the store into the registry and onto the bus. A twin that
/// was running when the service died is idle again (its run is marked
/// interrupted), at the last stored pose of that run (`resume`).
async fn load_twins(
    store: &Store,
    registry: &Registry,
    bus: &Bus,
    resume: &std::collections::HashMap<String, (String, Vec<f64>)>,
) -> anyhow::Result<()> {
    let mut offset = 0;
    loop {
        let (page, total) = store
            .list_twins(&TwinFilter {
                limit: 1000,
                offset,
                ..Default::default()
            })
            .await?;
        for rec in &page {
            let mut stored: StoredTwin = match serde_json::from_str(&rec.spec_json) {
                Ok(s) => s,
                Err(e) => {
                    eprintln!(
                        "cranetwin: twin {} has an unreadable configuration, skipped: {e}",
                        rec.id
                    );
                    continue;
                }
            };
            let (state, fault) = match rec.state {
                store::TwinState::Running => (TwinState::Idle, None),
                s => (api_state(s), rec.fault_reason.clone()),
            };
            if rec.state == store::TwinState::Running {
                store
                    .set_twin_state(&rec.id, store::TwinState::Idle, None)
                    .await?;
            }
            if let Some((run_id, q)) = resume.get(&rec.id) {
                if let Ok(plant) = stored.spec.model.build() {
                    let coordinates = plant.coordinates();
                    if q.len() == coordinates.len() && q.iter().all(|v| v.is_finite()) {
                        // As after a finished run.
                        stored.current_q = q.clone();
                        hang_at_rest(coordinates, &mut stored.current_q);
                        store
                            .update_twin(
                                &rec.id,
                                &store::TwinUpdate {
                                    spec_json: Some(serde_json::to_string(&stored)?),
                                    ..Default::default()
                                },
                            )
                            .await?;
                        eprintln!(
                            "cranetwin: twin {} stands where its interrupted run {run_id} last stored it",
                            rec.id
                        );
                    }
                }
            }
            let entry = Arc::new(TwinEntry::new(
                rec.id.clone(),
                stored,
                state,
                fault,
                rec.created_at_ms,
                rec.updated_at_ms,
            ));
            if let Err(e) = bus.attach(&entry) {
                // One twin the bus refuses (a feed key stored by an older
                // version) must not keep the service from starting: it
                // comes up faulted with the reason, to be mended by PATCH.
                let reason = format!("feed: cannot subscribe at start-up: {e}");
                eprintln!("cranetwin: twin {}: {reason}", rec.id);
                store
                    .set_twin_state(&rec.id, store::TwinState::Faulted, Some(&reason))
                    .await?;
                let mut i = entry.lock();
                i.state = TwinState::Faulted;
                i.fault_reason = Some(reason);
            }
            registry.insert_twin(entry);
        }
        offset += page.len() as u64;
        if page.is_empty() || offset >= total {
            break;
        }
    }
    Ok(())
}

/// An idle twin's payload hangs at rest: its swing angles are zero, the
/// other coordinates where the run left them.
fn hang_at_rest(coordinates: &[Coordinate], q: &mut [f64]) {
    for (v, c) in q.iter_mut().zip(coordinates) {
        if c.kind == CoordinateKind::SwingAngle {
            *v = 0.0;
        }
    }
}

/// Stores a twin's document (spec, pose, state, fault) as it is in memory
/// when its turn comes, after a change made in memory only (`what`, for
/// the log): a PATCH made meanwhile is kept, not overwritten, since the
/// PATCH stores in its turn too. A database another process keeps locked
/// is waited for, as the writer waits with a run's samples and end (each
/// attempt waits out the busy timeout), so that a restart finds the twin
/// as it was left.
async fn store_twin_as_it_is(state: &AppState, twin: &TwinEntry, what: &str) {
    let since = Instant::now();
    loop {
        let turn = twin.document_writes.lock().await;
        let update = {
            let i = twin.lock();
            let stored = StoredTwin {
                spec: i.spec.clone(),
                current_q: i.current_q.clone(),
            };
            store::TwinUpdate {
                spec_json: Some(serde_json::to_string(&stored).unwrap_or_default()),
                state: Some(store_state(i.state)),
                fault_reason: i.fault_reason.clone(),
                ..Default::default()
            }
        };
        let stored = state.store.update_twin(&twin.id, &update).await;
        drop(turn);
        match stored {
            Err(err)
                if err.is_busy()
                    && since.elapsed() < store::HOLD_WHILE_BUSY
                    && !state.stopping.load(Ordering::Acquire) => {}
            Err(err) => {
                eprintln!("cranetwin: twin {}: could not store {what}: {err}", twin.id);
                return;
            }
            Ok(_) => return,
        }
    }
}

/// Persists what the workers report at the end of each run and announces
/// it (Zenoh events key, SSE).
async fn lifecycle(state: Arc<AppState>, mut ended: mpsc::UnboundedReceiver<RunEnded>) {
    while let Some(e) = ended.recv().await {
        match state.writer.flush().await {
            Err(err) if err.is_busy() => eprintln!(
                "cranetwin: run {}: the database is busy; the run's end waits in the writer: {err}",
                e.run.id
            ),
            Err(err) => eprintln!(
                "cranetwin: run {}: the store did not take its end: {err}",
                e.run.id
            ),
            Ok(()) => {}
        }
        state.registry.remove_run(&e.run.id);
        let event = json!({
            "version": 1,
            "event": match e.status {
                store::RunStatus::Finished => "finished",
                store::RunStatus::Faulted => "faulted",
                store::RunStatus::Cancelled => "cancelled",
                _ => "stopped",
            },
            "run_id": e.run.id,
            "twin_id": e.run.twin_id,
            "simulated_s": e.simulated_s,
            "fault_reason": e.fault,
        })
        .to_string();
        let Some(twin) = e.twin else { continue };
        if e.final_q.is_some() {
            let mut i = twin.lock();
            if let Ok(plant) = i.spec.model.build() {
                hang_at_rest(plant.coordinates(), &mut i.current_q);
            }
        }
        store_twin_as_it_is(&state, &twin, &format!("the end of run {}", e.run.id)).await;
        let payload: Arc<str> = Arc::from(event.as_str());
        state.bus_handle.send(BusMsg::Put {
            key: Arc::from(keys::events_key(&twin.vessel, &twin.id).as_str()),
            payload: payload.clone(),
        });
        let _ = twin.live.send(LiveMessage {
            event: "run",
            json: payload,
        });
    }
}
