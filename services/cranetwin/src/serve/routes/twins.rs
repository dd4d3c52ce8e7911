//! `/api/v1/twins`: create, list, get, update, delete; start a transfer;
//! push a live feed; follow a twin over SSE.

use std::convert::Infallible;
use std::sync::Arc;
use std::time::{SystemTime, UNIX_EPOCH};

use axum::extract::{Path, State};
use axum::http::{header, StatusCode};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::IntoResponse;
use axum::Json;
use cranetwin_api::bus as keys;
use cranetwin_api::feed::RejectReason;
use cranetwin_api::rest::{
    FeedBatch, FeedRejection, FeedResult, MotionSource, Problem, RunAccepted, TransferRequest,
    Twin, TwinCreate, TwinList, TwinState, TwinUpdate,
};
use cranetwin_twin::LiveFeed;
use serde::Deserialize;
use tokio_stream::wrappers::{BroadcastStream, WatchStream};
use tokio_stream::StreamExt;
use utoipa::IntoParams;

use super::{ApiJson, ApiQuery, AppStateRef};
use crate::serve::error::ApiError;
use crate::serve::plan;
use crate::serve::recorded;
use crate::serve::registry::{track_sample, StoredTwin, TwinEntry, TwinSlot};
use crate::serve::scheduler::Job;
use crate::serve::store_state;
use cranetwin_store::{self as store, new_id, now_ms, NewRun, NewTwin, RunKind, TwinFilter};

fn twin_or_404(state: &AppStateRef, id: &str) -> Result<Arc<TwinEntry>, ApiError> {
    state
        .registry
        .twin(id)
        .ok_or_else(|| ApiError::not_found("twin", id))
}

fn stored_json(spec: &TwinCreate, q: &[f64]) -> String {
    serde_json::to_string(&StoredTwin {
        spec: spec.clone(),
        current_q: q.to_vec(),
    })
    .unwrap_or_default()
}

/// Create a twin.
#[utoipa::path(post, path = "/api/v1/twins", tag = "twins", request_body = TwinCreate,
    responses((status = 201, body = Twin), (status = 400, body = Problem), (status = 409, body = Problem, description = "The service hosts `max_twins` twins (2000 by default); nothing was changed."), (status = 422, body = Problem), (status = 503, body = Problem, description = "The database is busy (another process holds its write lock; with `Retry-After`) or the service is stopping; nothing was changed.")))]
pub async fn create(
    State(state): State<AppStateRef>,
    ApiJson(spec): ApiJson<TwinCreate>,
) -> Result<impl IntoResponse, ApiError> {
    plan::validate_twin(&spec, &spec.initial_q)?;
    let slot = state
        .registry
        .reserve_twin(state.config.max_twins)
        .map_err(|n| {
            ApiError::Conflict(format!(
                "the service hosts {n} twins, its limit (max_twins); delete one to create another"
            ))
        })?;
    // Runs to its end even if the client goes away meanwhile: a twin the
    // store keeps is hosted (or, if the bus refuses it, not stored).
    tokio::spawn(async move {
        let _turn =
            recorded::hold_replayable(&state.recorded_motion, &state.store, &spec.motion).await?;
        insert(&state, slot, spec).await
    })
    .await
    .map_err(|e| ApiError::Internal(format!("the creation of the twin failed: {e}")))?
}

/// Stores the twin, subscribes its source and hosts it in its slot.
async fn insert(
    state: &AppStateRef,
    slot: TwinSlot,
    spec: TwinCreate,
) -> Result<(StatusCode, [(header::HeaderName, String); 1], Json<Twin>), ApiError> {
    let id = new_id();
    let rec = state
        .store
        .insert_twin(&NewTwin {
            id: id.clone(),
            name: spec.name.clone(),
            vessel: spec.vessel.clone(),
            spec_json: stored_json(&spec, &spec.initial_q),
        })
        .await?;
    let q = spec.initial_q.clone();
    let entry = Arc::new(TwinEntry::new(
        id.clone(),
        StoredTwin { spec, current_q: q },
        TwinState::Idle,
        None,
        rec.created_at_ms,
        rec.updated_at_ms,
    ));
    if let Err(e) = state.bus.attach(&entry) {
        let _ = state.store.delete_twin(&id).await;
        return Err(ApiError::Internal(e));
    }
    slot.fill(entry.clone());
    let location = format!("/api/v1/twins/{id}");
    Ok((
        StatusCode::CREATED,
        [(header::LOCATION, location)],
        Json(entry.document()),
    ))
}

#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct ListQuery {
    /// Only twins on this vessel.
    pub vessel: Option<String>,
    /// Only twins in this state (`idle`, `running`, `faulted`).
    pub state: Option<String>,
    /// Page size, 1 to 1000 (default 100).
    pub limit: Option<u32>,
    pub offset: Option<u64>,
}

/// List twins, oldest first.
#[utoipa::path(get, path = "/api/v1/twins", tag = "twins", params(ListQuery),
    responses((status = 200, body = TwinList), (status = 400, body = Problem)))]
pub async fn list(
    State(state): State<AppStateRef>,
    ApiQuery(q): ApiQuery<ListQuery>,
) -> Result<Json<TwinList>, ApiError> {
    let state_filter = match &q.state {
        None => None,
        Some(s) => Some(
            TwinState::parse(s)
                .ok_or_else(|| ApiError::invalid("state", "one of idle, running, faulted"))?,
        ),
    };
    let limit = super::page_limit(q.limit)?;
    let offset = q.offset.unwrap_or(0);
    let (page, total) = state
        .store
        .list_twins(&TwinFilter {
            vessel: q.vessel.clone(),
            state: state_filter.map(store_state),
            limit,
            offset,
        })
        .await?;
    let items = page
        .iter()
        .filter_map(|r| state.registry.twin(&r.id))
        .map(|t| t.document())
        .collect();
    Ok(Json(TwinList {
        items,
        total,
        limit: limit as u64,
        offset,
    }))
}

/// A twin, with its state and feed counters.
#[utoipa::path(get, path = "/api/v1/twins/{id}", tag = "twins", params(("id" = String, Path, description = "twin id")),
    responses((status = 200, body = Twin), (status = 404, body = Problem)))]
pub async fn get_one(
    State(state): State<AppStateRef>,
    Path(id): Path<String>,
) -> Result<Json<Twin>, ApiError> {
    Ok(Json(twin_or_404(&state, &id)?.document()))
}

/// Change an idle (or faulted) twin: controller, gains, motion source,
/// wind, planning defaults. A faulted twin becomes idle.
#[utoipa::path(patch, path = "/api/v1/twins/{id}", tag = "twins", request_body = TwinUpdate,
    params(("id" = String, Path, description = "twin id")),
    responses((status = 200, body = Twin), (status = 404, body = Problem), (status = 409, body = Problem), (status = 422, body = Problem), (status = 503, body = Problem, description = "The database is busy (another process holds its write lock; with `Retry-After`) or the service is stopping; nothing was changed.")))]
pub async fn update(
    State(state): State<AppStateRef>,
    Path(id): Path<String>,
    ApiJson(u): ApiJson<TwinUpdate>,
) -> Result<Json<Twin>, ApiError> {
    let twin = twin_or_404(&state, &id)?;
    if u.wind.is_some() && u.wind_velocity_m_s.is_some() {
        // As on creation: one of the two replaces the twin's wind.
        return Err(ApiError::invalid(
            "wind",
            "give wind or wind_velocity_m_s, not both",
        ));
    }
    let (spec, q) = {
        let mut i = twin.lock();
        if i.deleting {
            return Err(ApiError::not_found("twin", &id));
        }
        if i.state == TwinState::Running {
            return Err(ApiError::Conflict(format!(
                "twin {id} is running a transfer; cancel it or wait"
            )));
        }
        if i.changing {
            return Err(ApiError::Conflict(format!(
                "twin {id} is being changed by another request"
            )));
        }
        let mut spec = i.spec.clone();
        if let Some(n) = &u.name {
            spec.name = n.clone();
        }
        if let Some(c) = &u.controller {
            spec.controller = c.clone();
        }
        if let Some(m) = &u.motion {
            spec.motion = m.clone();
        }
        if let Some(w) = &u.wind {
            spec.wind = Some(w.clone());
            spec.wind_velocity_m_s = None;
        }
        if let Some(w) = &u.wind_velocity_m_s {
            spec.wind_velocity_m_s = Some(w.clone());
            spec.wind = None;
        }
        if let Some(p) = &u.planning {
            spec.planning = p.clone();
        }
        i.changing = true;
        (
            spec,
            u.current_q.clone().unwrap_or_else(|| i.current_q.clone()),
        )
    };
    // From here the twin is this request's until the guard goes, on every
    // path out. The rest runs to its end even if the client goes away
    // meanwhile (hyper drops a request's future with its connection): the
    // store and the twin change together or not at all.
    let changing = Changing(twin.clone());
    tokio::spawn(async move { change(&state, changing, &id, u, spec, q).await })
        .await
        .map_err(|e| ApiError::Internal(format!("the change of the twin failed: {e}")))?
}

/// How long a PATCH waits for another write of the twin's document (a
/// run's end waiting for a locked database) before it is `503`.
const DOCUMENT_TURN_WAIT: std::time::Duration = std::time::Duration::from_secs(10);

/// The part of a PATCH after the twin is marked `changing`: validate,
/// subscribe a new source, store, then change the twin in memory.
async fn change(
    state: &AppStateRef,
    changing: Changing,
    id: &str,
    u: TwinUpdate,
    spec: TwinCreate,
    q: Vec<f64>,
) -> Result<Json<Twin>, ApiError> {
    let twin = &changing.0;
    plan::validate_twin(&spec, &q).map_err(|e| match e {
        ApiError::Invalid { field, reason }
            if field.starts_with("initial_q") && u.current_q.is_some() =>
        {
            ApiError::Invalid {
                field: field.replacen("initial_q", "current_q", 1),
                reason,
            }
        }
        other => other,
    })?;
    // A run named as the new source is checked now, and kept from
    // deletion until the twin holds it (the end of this function).
    let motion_changed = u.motion.is_some();
    let _turn = if motion_changed {
        recorded::hold_replayable(&state.recorded_motion, &state.store, &spec.motion).await?
    } else {
        None
    };
    let old_motion = twin.lock().spec.motion.clone();
    let new_sensor = if spec.motion != old_motion {
        // A new source: a new stream to decode and estimate on.
        Some(
            crate::serve::sensor::SensorPipeline::for_source(&spec.motion)
                .map_err(|(field, reason)| ApiError::invalid(field, reason))?,
        )
    } else {
        None
    };
    // A new motion source is subscribed before anything changes: a key
    // the bus refuses leaves the twin, its document and the store as they
    // were (validation has already refused malformed keys).
    if motion_changed {
        state
            .bus
            .attach_for(twin, &spec.motion)
            .map_err(ApiError::Internal)?;
    }
    // The store first: a change it does not keep is not made (a restart
    // would bring back what the store holds). The twin's document is
    // written by one writer at a time (a run's end may be waiting out a
    // locked database with it).
    let turn = tokio::time::timeout(DOCUMENT_TURN_WAIT, twin.document_writes.lock()).await;
    let Ok(_turn) = turn else {
        if motion_changed {
            let _ = state.bus.attach_for(twin, &old_motion);
        }
        return Err(ApiError::Busy(format!(
            "the end of twin {id}'s last run is still waiting for the database; nothing was changed"
        )));
    };
    let stored = state
        .store
        .update_twin(
            id,
            &store::TwinUpdate {
                name: u.name.clone(),
                spec_json: Some(stored_json(&spec, &q)),
                state: Some(store::TwinState::Idle),
                ..Default::default()
            },
        )
        .await;
    if let Err(e) = stored {
        if motion_changed {
            // Back to the source the twin keeps.
            let _ = state.bus.attach_for(twin, &old_motion);
        }
        return Err(e.into());
    }
    {
        let mut i = twin.lock();
        if let Some(sensor) = new_sensor {
            i.sensor = sensor;
            i.feed_newest_s = None;
            i.recent.clear();
            i.recent_latency_s.clear();
        }
        i.spec = spec;
        i.current_q = q;
        i.state = TwinState::Idle;
        i.fault_reason = None;
        i.updated_at_ms = now_ms();
    }
    Ok(Json(twin.document()))
}

/// Clears a twin's `changing` mark when a PATCH is done with it.
struct Changing(Arc<TwinEntry>);

impl Drop for Changing {
    fn drop(&mut self) {
        self.0.lock().changing = false;
    }
}

/// Delete a twin that is not running. Its runs stay (without the twin).
#[utoipa::path(delete, path = "/api/v1/twins/{id}", tag = "twins", params(("id" = String, Path, description = "twin id")),
    responses((status = 204), (status = 404, body = Problem), (status = 409, body = Problem), (status = 503, body = Problem, description = "The database is busy (another process holds its write lock; with `Retry-After`) or the service is stopping; nothing was changed.")))]
pub async fn delete(
    State(state): State<AppStateRef>,
    Path(id): Path<String>,
) -> Result<StatusCode, ApiError> {
    let twin = twin_or_404(&state, &id)?;
    {
        // Checked and marked under one lock: a transfer that comes while
        // the store deletes finds the twin going (the lock is not held
        // across the await).
        let mut i = twin.lock();
        if i.state == TwinState::Running {
            return Err(ApiError::Conflict(format!(
                "twin {id} is running a transfer; cancel it first"
            )));
        }
        if i.deleting {
            return Err(ApiError::Conflict(format!("twin {id} is being deleted")));
        }
        if i.changing {
            return Err(ApiError::Conflict(format!("twin {id} is being changed")));
        }
        i.deleting = true;
    }
    if let Err(e) = state.store.delete_twin(&id).await {
        twin.lock().deleting = false;
        return Err(e.into());
    }
    state.registry.remove_twin(&id);
    state.bus.detach(&id);
    Ok(StatusCode::NO_CONTENT)
}

fn unix_now_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

/// Plan a transfer and start it: `202` with the run id.
#[utoipa::path(post, path = "/api/v1/twins/{id}/transfers", tag = "runs", request_body = TransferRequest,
    params(("id" = String, Path, description = "twin id")),
    responses((status = 202, body = RunAccepted), (status = 404, body = Problem), (status = 409, body = Problem), (status = 422, body = Problem), (status = 503, body = Problem, description = "The database is busy (another process holds its write lock; with `Retry-After`) or the service is stopping; nothing was changed.")))]
pub async fn transfer(
    State(state): State<AppStateRef>,
    Path(id): Path<String>,
    ApiJson(req): ApiJson<TransferRequest>,
) -> Result<impl IntoResponse, ApiError> {
    let twin = twin_or_404(&state, &id)?;
    let run_id = new_id();
    // A replayed feed comes from the store: read it before taking the
    // twin's lock (never held across an await).
    let recorded_run = match &twin.lock().spec.motion {
        MotionSource::Recorded { run_id } => Some(run_id.clone()),
        _ => None,
    };
    let recorded_feed = match &recorded_run {
        Some(r) => Some(recorded::recorded_feed(&state.store, r).await?),
        None => None,
    };
    let launch = launch(
        &state,
        &twin,
        &id,
        &run_id,
        &req,
        recorded_run,
        recorded_feed,
    )?;
    // A 202 promises a run that a crash does not lose: its row is
    // committed before the run takes a step and before the answer. A
    // commit that fails (a database another process keeps locked) takes
    // the run back, and the twin is as it was.
    if let Err(e) = state.writer.flush().await {
        launch.withdraw(&state, &twin);
        return Err(e.into());
    }
    launch.start(&state, &twin)?;
    Ok(super::runs::accepted(run_id))
}

/// A transfer planned, built and sent to the store, whose twin is marked
/// running: the run starts once its start is committed, or is withdrawn.
struct Launch {
    run: Arc<crate::serve::registry::ActiveRun>,
    stepper: Box<dyn cranetwin_twin::TwinStepper>,
    acc: cranetwin_twin::metrics::MetricsAccumulator,
    scenario: cranetwin_twin::Scenario,
    telemetry_every: usize,
    epoch_s: f64,
    /// The twin's `updated_at` before, to put back on a withdrawal.
    updated_at_ms: i64,
    /// When the run was planned: its time 0 on the wall clock.
    planned_at: std::time::Instant,
}

impl Launch {
    /// Hands the run to a worker and announces it.
    fn start(self, state: &crate::serve::AppState, twin: &Arc<TwinEntry>) -> Result<(), ApiError> {
        let run_id = self.run.id.clone();
        state.registry.insert_run(self.run.clone());
        let state_key: Arc<str> = Arc::from(keys::state_key(&twin.vessel, &twin.id).as_str());
        let job = Job::new(
            self.run.clone(),
            Some(twin.clone()),
            self.stepper,
            self.acc,
            self.scenario.name.clone(),
            self.scenario.record_every,
            self.telemetry_every,
            self.epoch_s,
            Some(state_key),
            self.scenario.controller.period_s,
        )
        .paced_from(self.planned_at);
        if state.scheduler.submit(job).is_err() {
            state.registry.remove_run(&run_id);
            Launch::take_back(state, twin, &run_id, self.updated_at_ms);
            return Err(ApiError::Unavailable);
        }
        let started = serde_json::json!({"version": 1, "event": "started", "run_id": run_id, "twin_id": twin.id})
            .to_string();
        let payload: Arc<str> = Arc::from(started.as_str());
        state.bus_handle.send(crate::serve::bus::BusMsg::Put {
            key: Arc::from(keys::events_key(&twin.vessel, &twin.id).as_str()),
            payload: payload.clone(),
        });
        let _ = twin.live.send(crate::serve::registry::LiveMessage {
            event: "run",
            json: payload,
        });
        Ok(())
    }

    fn withdraw(self, state: &crate::serve::AppState, twin: &Arc<TwinEntry>) {
        Launch::take_back(state, twin, &self.run.id, self.updated_at_ms);
    }

    /// The store forgets the run (or ends it, if it was committed after
    /// all) and the twin is idle again, as it was before.
    fn take_back(
        state: &crate::serve::AppState,
        twin: &Arc<TwinEntry>,
        run_id: &str,
        updated_at_ms: i64,
    ) {
        let _ = state.writer.run_withdrawn(run_id);
        let _ = state
            .writer
            .twin_state(&twin.id, store::TwinState::Idle, None);
        let mut i = twin.lock();
        if i.current_run.as_ref().is_some_and(|r| r.id == run_id) {
            i.state = TwinState::Idle;
            i.current_run = None;
            i.updated_at_ms = updated_at_ms;
        }
    }
}

/// The part of a transfer under the twin's lock (no await in it): plan,
/// build, send the start to the store, mark the twin running.
fn launch(
    state: &crate::serve::AppState,
    twin: &Arc<TwinEntry>,
    id: &str,
    run_id: &str,
    req: &TransferRequest,
    recorded_run: Option<String>,
    recorded_feed: Option<LiveFeed>,
) -> Result<Launch, ApiError> {
    let mut i = twin.lock();
    if i.deleting {
        return Err(ApiError::not_found("twin", id));
    }
    if i.changing {
        return Err(ApiError::Conflict(format!(
            "twin {id} is being changed; retry once the change is answered"
        )));
    }
    match i.state {
        TwinState::Running => {
            return Err(ApiError::Conflict(format!(
                "twin {id} is busy with run {}",
                i.current_run.as_ref().map(|r| r.id.as_str()).unwrap_or("?")
            )))
        }
        TwinState::Faulted => {
            return Err(ApiError::Conflict(format!(
                "twin {id} is faulted ({}); PATCH it to reset",
                i.fault_reason.as_deref().unwrap_or("no reason")
            )))
        }
        TwinState::Idle => {}
    }
    let scenario = plan::transfer(&i.spec, &i.current_q, req, &format!("transfer {run_id}"))?;
    let planned_unix_s = unix_now_s();
    let planned_at = std::time::Instant::now();
    // The sender-clock time run time 0 stands for: a run on a delayed
    // feed is that far behind it.
    let epoch_s = planned_unix_s
        - i.spec
            .motion
            .feed_timing()
            .map_or(0.0, |t| t.playout_delay_s);
    let live = match (&i.spec.motion, i.spec.motion.feed_timing()) {
        (_, Some(timing)) => {
            let timeout_s = timing.timeout_s;
            match i.feed_newest_s {
                Some(t) if planned_unix_s - t <= timeout_s => {}
                Some(t) => {
                    return Err(ApiError::Conflict(format!(
                        "the twin's motion feed is stale: newest sample {:.3} s old (timeout {timeout_s} s)",
                        planned_unix_s - t
                    )))
                }
                None => return Err(ApiError::Conflict("the twin's motion feed has sent no sample yet".into())),
            }
            Some(recorded::live_feed(timing))
        }
        (MotionSource::Recorded { run_id }, _) => {
            match (
                recorded_run.as_deref() == Some(run_id.as_str()),
                recorded_feed,
            ) {
                (true, Some(feed)) => Some(feed),
                // PATCHed while the store was read.
                _ => {
                    return Err(ApiError::Conflict(
                        "the twin's motion source changed; try again".into(),
                    ))
                }
            }
        }
        (_, None) => None,
    };
    let is_live = live.is_some() && i.spec.motion.is_live();
    let mut stepper = cranetwin_twin::stepper(&scenario, live).map_err(|e| match e {
        cranetwin_twin::RunError::Build(b) => {
            ApiError::invalid(plan::twin_field(&b.field), b.reason)
        }
    })?;
    if is_live {
        // The run starts on the recent motion, taken (and recorded) before
        // its first step.
        for s in &i.recent {
            let _ = stepper.push_motion(track_sample(s, epoch_s));
        }
    }
    let (run, acc) = super::runs::prepare(
        run_id,
        Some(id.to_string()),
        "transfer",
        req.pace,
        &scenario,
        stepper.as_ref(),
    );
    let telemetry_every = ((1.0 / (i.spec.telemetry_hz * scenario.step_s)).round() as usize).max(1);
    // `epoch_unix_s`: the sender-clock time of run time 0 (the moment the
    // run was planned, less the feed's playout delay), which maps a live
    // feed's sender times to run time (and lines a synthetic sea up with a
    // recorded one).
    let config = serde_json::json!({"twin": i.spec, "transfer": req, "scenario": run.scenario,
        "epoch_unix_s": epoch_s})
    .to_string();
    state
        .writer
        .run_started(NewRun {
            id: run_id.to_string(),
            twin_id: Some(id.to_string()),
            kind: RunKind::Transfer,
            config_json: config,
            seed: scenario.seed(),
            columns: run.columns.clone(),
            status: store::RunStatus::Running,
        })
        .map_err(ApiError::from)?;
    let updated_at_ms = i.updated_at_ms;
    i.state = TwinState::Running;
    i.fault_reason = None;
    i.current_run = Some(run.clone());
    i.updated_at_ms = now_ms();
    drop(i);
    let _ = state.writer.twin_state(id, store::TwinState::Running, None);
    Ok(Launch {
        run,
        stepper,
        acc,
        scenario,
        telemetry_every,
        epoch_s,
        updated_at_ms,
        planned_at,
    })
}

/// [`FeedBatch`] as it arrives: each sample is read on its own, so that
/// one malformed sample (a `null` where a sensor lost a value) is refused
/// and counted like any other, not the batch around it.
#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeedBatchIn {
    samples: Vec<serde_json::Value>,
}

/// Push live motion samples (format v1) to a twin whose motion source is
/// `rest`. Each sample is accepted or refused with its reason (a sample
/// that is not a v1 sample is `malformed`).
#[utoipa::path(post, path = "/api/v1/twins/{id}/feed", tag = "twins", request_body = FeedBatch,
    params(("id" = String, Path, description = "twin id")),
    responses((status = 200, body = FeedResult), (status = 404, body = Problem), (status = 409, body = Problem)))]
pub async fn feed(
    State(state): State<AppStateRef>,
    Path(id): Path<String>,
    ApiJson(batch): ApiJson<FeedBatchIn>,
) -> Result<Json<FeedResult>, ApiError> {
    let twin = twin_or_404(&state, &id)?;
    if !matches!(twin.lock().spec.motion, MotionSource::Rest { .. }) {
        return Err(ApiError::Conflict(format!(
            "twin {id} does not take a REST feed (its motion source is not \"rest\")"
        )));
    }
    if batch.samples.len() > 10_000 {
        return Err(ApiError::invalid(
            "samples",
            "at most 10000 samples per batch",
        ));
    }
    let mut result = FeedResult {
        accepted: 0,
        rejected: Vec::new(),
    };
    for (index, v) in batch.samples.into_iter().enumerate() {
        match twin.accept_sample(cranetwin_api::feed::MotionSample::from_json_value(v)) {
            Ok(()) => result.accepted += 1,
            Err(reason) => result.rejected.push(FeedRejection {
                index,
                reason: reason_text(reason),
            }),
        }
    }
    Ok(Json(result))
}

/// The query of `POST /api/v1/twins/{id}/feed/raw`.
#[derive(Debug, serde::Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct RawFeedQuery {
    /// The sensor's output rate, Hz: a body of several samples without
    /// timestamps (TSS1, PSXN, PHTRO) is spaced back from the arrival time
    /// by `1 / rate_hz`; without it they all get the arrival time.
    pub rate_hz: Option<f64>,
}

/// Push a `rest` twin's live feed as its sensor sends it: the body is the
/// raw output of the MRU in the twin's `motion.sensor.format` (NMEA or
/// TSS1 lines, KM Binary datagrams), decoded, checked and taken in order.
/// Samples without a timestamp get the arrival time. `index` counts the
/// samples and rejections the body decoded to.
#[utoipa::path(post, path = "/api/v1/twins/{id}/feed/raw", tag = "twins",
    request_body(content = Vec<u8>, content_type = "application/octet-stream",
        description = "raw sensor output in the twin's `motion.sensor.format`; the example is two TSS1 lines",
        example = json!(":00FFA4 -0012F-0150  0120\r\n:00FFA4 -0011F-0148  0121\r\n")),
    params(("id" = String, Path, description = "twin id"), RawFeedQuery),
    responses((status = 200, body = FeedResult), (status = 404, body = Problem), (status = 409, body = Problem), (status = 422, body = Problem)))]
pub async fn feed_raw(
    State(state): State<AppStateRef>,
    Path(id): Path<String>,
    ApiQuery(q): ApiQuery<RawFeedQuery>,
    super::extract::ApiBytes(body): super::extract::ApiBytes,
) -> Result<Json<FeedResult>, ApiError> {
    let spacing_s = match q.rate_hz {
        Some(r) if r.is_finite() && r > 0.0 && r <= 10_000.0 => Some(1.0 / r),
        Some(r) => {
            return Err(ApiError::invalid(
                "rate_hz",
                format!("a rate in (0, 10000] Hz, got {r}"),
            ))
        }
        None => None,
    };
    let twin = twin_or_404(&state, &id)?;
    match &twin.lock().spec.motion {
        MotionSource::Rest { sensor, .. } if sensor.format.mru().is_some() => {}
        MotionSource::Rest { .. } => {
            return Err(ApiError::Conflict(format!(
                "twin {id} takes the JSON feed format: POST /api/v1/twins/{id}/feed"
            )))
        }
        _ => {
            return Err(ApiError::Conflict(format!(
                "twin {id} does not take a REST feed (its motion source is not \"rest\")"
            )))
        }
    }
    let mut result = FeedResult {
        accepted: 0,
        rejected: Vec::new(),
    };
    let mut index = 0;
    twin.accept_message(&body, crate::serve::bus::unix_now_s(), spacing_s, |r| {
        match r {
            Ok(()) => result.accepted += 1,
            Err(reason) => result.rejected.push(FeedRejection {
                index,
                reason: reason_text(reason),
            }),
        }
        index += 1;
    });
    Ok(Json(result))
}

fn reason_text(r: RejectReason) -> String {
    r.as_str().to_string()
}

/// Server-sent events: `state` (the telemetry message) and `run` (started,
/// finished, faulted, cancelled, stopped).
#[utoipa::path(get, path = "/api/v1/twins/{id}/live", tag = "twins", params(("id" = String, Path, description = "twin id")),
    responses((status = 200, content_type = "text/event-stream", description = "SSE stream"), (status = 404, body = Problem)))]
pub async fn live(
    State(state): State<AppStateRef>,
    Path(id): Path<String>,
) -> Result<impl IntoResponse, ApiError> {
    let twin = twin_or_404(&state, &id)?;
    let rx = twin.live.subscribe();
    // A slow client skips messages (Lagged) instead of holding the twin.
    let events = BroadcastStream::new(rx)
        .filter_map(|m| m.ok())
        .map(|m| Some(Event::default().event(m.event).data(m.json.as_ref())));
    // The stream ends when the service stops, so that a browser left open
    // does not hold the shutdown.
    let stop = WatchStream::new(state.shutdown.subscribe())
        .filter(|stopping| *stopping)
        .map(|_| None);
    let stream = events.merge(stop).map_while(|e| e).map(Ok::<_, Infallible>);
    Ok(Sse::new(stream).keep_alive(KeepAlive::default()))
}
