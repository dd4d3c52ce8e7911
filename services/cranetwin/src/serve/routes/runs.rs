//! `/api/v1/runs` and `/api/v1/simulations`: a run's status, progress and
//! metrics; cancellation; its trajectory as JSON or CSV; scenario runs
//! without a standing twin.

use std::io;
use std::sync::Arc;

use axum::extract::{Path, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use cranetwin_api::rest::{
    MotionSource, Pace, Problem, Run, RunAccepted, RunList, RunStatus, SimulationRequest,
    Trajectory,
};
use cranetwin_twin::metrics::MetricsAccumulator;
use serde::{Deserialize, Serialize};
use utoipa::IntoParams;

use super::streamed::streamed;
use super::{ApiJson, ApiQuery, AppStateRef};
use crate::serve::error::ApiError;
use crate::serve::plan::MAX_RUN_S;
use crate::serve::registry::ActiveRun;
use crate::serve::scheduler::Job;
use cranetwin_store::{
    self as store, new_id, now_ms, rfc3339_utc, NewRun, RunFilter, RunKind, RunRecord,
};

/// The metrics accumulator and the registry's record of a run of
/// `scenario` by `stepper` (the record keeps the columns and the scenario
/// as stored): what a transfer and a simulation both go through.
pub(crate) fn prepare(
    run_id: &str,
    twin_id: Option<String>,
    kind: &'static str,
    pace: Pace,
    scenario: &cranetwin_twin::Scenario,
    stepper: &dyn cranetwin_twin::TwinStepper,
) -> (Arc<ActiveRun>, MetricsAccumulator) {
    let layout = stepper.layout();
    let spans = (0..layout.coordinates.len())
        .map(|c| stepper.reference_span(c))
        .collect();
    let acc = MetricsAccumulator::new(
        layout,
        spans,
        stepper.reference_end_s(),
        scenario.surface_band,
    );
    let run = Arc::new(ActiveRun::new(
        run_id.to_string(),
        twin_id,
        kind,
        pace,
        scenario.duration_s,
        layout.columns.clone(),
        serde_json::to_value(scenario).unwrap_or_default(),
        scenario.seed(),
        now_ms(),
    ));
    (run, acc)
}

/// 202 with the run's id and where to find it.
pub(crate) fn accepted(run_id: String) -> impl IntoResponse {
    let location = format!("/api/v1/runs/{run_id}");
    (
        StatusCode::ACCEPTED,
        [(header::LOCATION, location.clone())],
        Json(RunAccepted { run_id, location }),
    )
}

fn api_status(s: store::RunStatus) -> RunStatus {
    match s {
        store::RunStatus::Queued | store::RunStatus::Running => RunStatus::Running,
        store::RunStatus::Finished => RunStatus::Finished,
        store::RunStatus::Faulted => RunStatus::Faulted,
        store::RunStatus::Cancelled => RunStatus::Cancelled,
        store::RunStatus::Stopped => RunStatus::Stopped,
        store::RunStatus::Interrupted => RunStatus::Interrupted,
    }
}

fn active_doc(r: &ActiveRun) -> Run {
    let p = r.progress();
    Run {
        id: r.id.clone(),
        twin_id: r.twin_id.clone(),
        // A twin cannot be deleted while it runs.
        twin_deleted: false,
        kind: r.kind.to_string(),
        status: RunStatus::Running,
        fault_reason: None,
        pace: r.pace,
        simulated_s: p.simulated_s,
        duration_s: r.duration_s,
        progress: (p.simulated_s / r.duration_s).clamp(0.0, 1.0),
        sample_count: p.samples,
        columns: r.columns.clone(),
        metrics: None,
        scenario: r.scenario.clone(),
        seed: r.seed,
        created_at: rfc3339_utc(r.created_at_ms),
        finished_at: None,
        epoch_unix_s: None,
    }
}

fn stored_doc(r: &RunRecord) -> Run {
    let config: serde_json::Value = serde_json::from_str(&r.config_json).unwrap_or_default();
    let scenario = config.get("scenario").cloned().unwrap_or_default();
    let duration_s = scenario
        .get("duration_s")
        .and_then(|v| v.as_f64())
        .unwrap_or(r.simulated_s);
    let pace = match config
        .get("pace")
        .or_else(|| config.get("transfer").and_then(|t| t.get("pace")))
        .and_then(|v| v.as_str())
    {
        Some("fast") => Pace::Fast,
        _ => Pace::Realtime,
    };
    Run {
        id: r.id.clone(),
        twin_id: r.twin_id.clone(),
        twin_deleted: r.twin_deleted,
        kind: r.kind.as_str().to_string(),
        status: api_status(r.status),
        fault_reason: r.fault_reason.clone(),
        pace,
        simulated_s: r.simulated_s,
        duration_s,
        progress: if duration_s > 0.0 {
            (r.simulated_s / duration_s).clamp(0.0, 1.0)
        } else {
            1.0
        },
        sample_count: r.sample_count,
        columns: r.columns.clone(),
        metrics: r
            .metrics_json
            .as_deref()
            .and_then(|m| serde_json::from_str(m).ok()),
        scenario,
        seed: r.seed,
        created_at: rfc3339_utc(r.created_at_ms),
        finished_at: r.finished_at_ms.map(rfc3339_utc),
        epoch_unix_s: config.get("epoch_unix_s").and_then(|v| v.as_f64()),
    }
}

async fn run_doc(state: &AppStateRef, id: &str) -> Result<Run, ApiError> {
    if let Some(r) = state.registry.run(id) {
        return Ok(active_doc(&r));
    }
    Ok(stored_doc(&state.store.get_run(id).await?))
}

/// A run: status, progress, metrics when it has ended.
#[utoipa::path(get, path = "/api/v1/runs/{id}", tag = "runs", params(("id" = String, Path, description = "run id")),
    responses((status = 200, body = Run), (status = 404, body = Problem)))]
pub async fn get_one(
    State(state): State<AppStateRef>,
    Path(id): Path<String>,
) -> Result<Json<Run>, ApiError> {
    Ok(Json(run_doc(&state, &id).await?))
}

#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct RunListQuery {
    /// Only runs with this status.
    pub status: Option<String>,
    /// Page size, 1 to 1000 (default 100).
    pub limit: Option<u32>,
    pub offset: Option<u64>,
}

/// The values of `RunStatus` as the API writes them.
const RUN_STATUSES: [&str; 6] = [
    "running",
    "finished",
    "faulted",
    "cancelled",
    "stopped",
    "interrupted",
];

/// The runs of a twin, newest first (not those of a deleted twin that had
/// its id: `GET /runs?twin_id=` lists those too).
#[utoipa::path(get, path = "/api/v1/twins/{id}/runs", tag = "runs", params(("id" = String, Path, description = "twin id"), RunListQuery),
    responses((status = 200, body = RunList), (status = 404, body = Problem)))]
pub async fn list_for_twin(
    State(state): State<AppStateRef>,
    Path(id): Path<String>,
    ApiQuery(q): ApiQuery<RunListQuery>,
) -> Result<Json<RunList>, ApiError> {
    if state.registry.twin(&id).is_none() {
        return Err(ApiError::not_found("twin", &id));
    }
    let filter = RunFilter {
        twin_id: Some(id),
        status: run_status(q.status.as_deref())?,
        limit: super::page_limit(q.limit)?,
        offset: q.offset.unwrap_or(0),
        ..Default::default()
    };
    list(&state, &filter).await
}

#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct AllRunsQuery {
    /// Only the runs made on a twin of this id, a deleted one's as well
    /// (their `twin_deleted` is true).
    pub twin_id: Option<String>,
    /// Only runs with this status (`interrupted`: those a crash cut short).
    pub status: Option<String>,
    /// Only transfers (`transfer`) or simulations (`simulation`).
    pub kind: Option<String>,
    /// Page size, 1 to 1000 (default 100).
    pub limit: Option<u32>,
    pub offset: Option<u64>,
}

/// Every run the service keeps, newest first: the transfers of every twin,
/// those of deleted twins (which still name it, with `twin_deleted`) and
/// the simulations, which belong to no twin.
#[utoipa::path(get, path = "/api/v1/runs", tag = "runs", params(AllRunsQuery),
    responses((status = 200, body = RunList), (status = 422, body = Problem)))]
pub async fn list_all(
    State(state): State<AppStateRef>,
    ApiQuery(q): ApiQuery<AllRunsQuery>,
) -> Result<Json<RunList>, ApiError> {
    let kind = q
        .kind
        .as_deref()
        .map(|k| {
            k.parse::<store::RunKind>().map_err(|_| {
                ApiError::invalid("kind", format!("'{k}' is not one of transfer, simulation"))
            })
        })
        .transpose()?;
    let filter = RunFilter {
        ran_on_twin_id: q.twin_id,
        status: run_status(q.status.as_deref())?,
        kind,
        limit: super::page_limit(q.limit)?,
        offset: q.offset.unwrap_or(0),
        ..Default::default()
    };
    list(&state, &filter).await
}

/// A `status` query value as the store's status: one of those a run shows
/// through this API (the store also knows `queued`, which the service does
/// not use).
fn run_status(status: Option<&str>) -> Result<Option<store::RunStatus>, ApiError> {
    match status {
        None => Ok(None),
        Some(s) if RUN_STATUSES.contains(&s) => s
            .parse::<store::RunStatus>()
            .map(Some)
            .map_err(|e| ApiError::invalid("status", e)),
        Some(s) => Err(ApiError::invalid(
            "status",
            format!("'{s}' is not one of {}", RUN_STATUSES.join(", ")),
        )),
    }
}

/// A page of runs, each as the service shows it now (a running run from
/// memory, an ended one from the store).
async fn list(state: &AppStateRef, filter: &RunFilter) -> Result<Json<RunList>, ApiError> {
    let (page, total) = state.store.list_runs(filter).await?;
    let items = page
        .iter()
        .map(|r| {
            state
                .registry
                .run(&r.id)
                .map(|a| active_doc(&a))
                .unwrap_or_else(|| stored_doc(r))
        })
        .collect();
    Ok(Json(RunList {
        items,
        total,
        limit: u64::from(filter.limit),
        offset: filter.offset,
    }))
}

/// Cancel a running run; its samples so far are kept.
#[utoipa::path(post, path = "/api/v1/runs/{id}/cancel", tag = "runs", params(("id" = String, Path, description = "run id")),
    responses((status = 202, body = Run), (status = 404, body = Problem), (status = 409, body = Problem)))]
pub async fn cancel(
    State(state): State<AppStateRef>,
    Path(id): Path<String>,
) -> Result<impl IntoResponse, ApiError> {
    match state.registry.run(&id) {
        Some(r) => {
            r.cancel.store(true, std::sync::atomic::Ordering::Release);
            Ok((StatusCode::ACCEPTED, Json(active_doc(&r))))
        }
        None => {
            let r = state.store.get_run(&id).await?;
            Err(ApiError::Conflict(format!(
                "run {id} has already ended ({})",
                r.status.as_str()
            )))
        }
    }
}

/// Delete an ended run with its samples and recorded feed inputs.
#[utoipa::path(delete, path = "/api/v1/runs/{id}", tag = "runs", params(("id" = String, Path, description = "run id")),
    responses((status = 204, description = "Deleted; the space its samples took is reused by later runs."),
        (status = 404, body = Problem),
        (status = 409, body = Problem, description = "The run is queued or running (cancel it first), or a twin's `recorded` motion source replays it."),
        (status = 503, body = Problem, description = "The database is busy (another process holds its write lock; with `Retry-After`) or the service is stopping; nothing was changed.")))]
pub async fn delete(
    State(state): State<AppStateRef>,
    Path(id): Path<String>,
) -> Result<StatusCode, ApiError> {
    if state.registry.run(&id).is_some() {
        return Err(ApiError::Conflict(format!(
            "run {id} is running; cancel it first"
        )));
    }
    // A twin whose motion replays this run would have nothing to replay.
    // A create or PATCH that names the run holds the same turn from its
    // check of the run until the twin holds the source, so the look below
    // sees it, or it sees no run.
    let _turn = state.recorded_motion.lock().await;
    let replayed_by = state.registry.twins().into_iter().find(
        |t| matches!(&t.lock().spec.motion, MotionSource::Recorded { run_id } if *run_id == id),
    );
    if let Some(t) = replayed_by {
        return Err(ApiError::Conflict(format!(
            "run {id} is the recorded motion of twin {}; change that twin's motion first",
            t.id
        )));
    }
    let bytes = state.store.delete_run(&id).await?;
    eprintln!("cranetwin: deleted run {id} ({bytes} bytes of samples and feed inputs)");
    Ok(StatusCode::NO_CONTENT)
}

/// Most values (rows × channels) one trajectory response may hold.
const MAX_VALUES: u64 = 20_000_000;
/// A fetch waits this long for its share of the values that the
/// trajectory responses being answered may hold together
/// (`trajectory_budget_values`; their text streams out in pieces), then is
/// answered 503 with `Retry-After`: a burst of large fetches queues instead
/// of taking the service's memory.
const FETCH_WAIT: std::time::Duration = std::time::Duration::from_secs(10);
const MAX_POINTS: usize = 200_000;

#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryQuery {
    /// Window start, s of run time.
    pub from: Option<f64>,
    /// Window end, s.
    pub to: Option<f64>,
    /// Keep at most this many samples: exactly this many of a longer window,
    /// its first and last among them, nearly evenly spaced (recorded rows only).
    #[param(minimum = 1, maximum = 200000)]
    pub max_points: Option<usize>,
    /// Comma-separated channel names; `t_s` is always first.
    pub channels: Option<String>,
    /// `json` (default) or `csv`.
    pub format: Option<String>,
}

/// A run's samples: time window, channels, decimation, JSON or CSV.
#[utoipa::path(get, path = "/api/v1/runs/{id}/trajectory", tag = "runs", params(("id" = String, Path, description = "run id"), TrajectoryQuery),
    responses((status = 200, body = Trajectory), (status = 200, content_type = "text/csv", description = "format=csv"),
        (status = 404, body = Problem), (status = 413, body = Problem), (status = 422, body = Problem),
        (status = 503, body = Problem, description = "Other trajectory fetches hold the memory that fetches may use together; retry after `Retry-After` seconds.")))]
pub async fn trajectory(
    State(state): State<AppStateRef>,
    Path(id): Path<String>,
    ApiQuery(q): ApiQuery<TrajectoryQuery>,
) -> Result<Response, ApiError> {
    let csv = match q.format.as_deref() {
        None | Some("json") => false,
        Some("csv") => true,
        Some(other) => {
            return Err(ApiError::invalid(
                "format",
                format!("json or csv, got {other:?}"),
            ))
        }
    };
    if let Some(m) = q.max_points {
        if m == 0 || m > MAX_POINTS {
            return Err(ApiError::invalid(
                "max_points",
                format!("1 to {MAX_POINTS}"),
            ));
        }
    }
    if let (Some(a), Some(b)) = (q.from, q.to) {
        if a > b {
            return Err(ApiError::invalid("to", "must not be before from"));
        }
    }
    // A running run's samples so far are in the writer's batch: commit
    // them, so that the window reaches up to now.
    if state.registry.run(&id).is_some() {
        state.writer.flush().await?;
    }
    let channels: Option<Vec<String>> = q.channels.as_ref().map(|c| {
        c.split(',')
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .collect()
    });
    let query = store::TrajectoryQuery {
        from_s: q.from,
        to_s: q.to,
        channels: channels.as_deref(),
        max_points: q.max_points,
    };
    let plan = state.store.plan_trajectory(&id, query).await?;
    // An answer larger than the whole budget could never have its share.
    let budget = state.config.trajectory_budget_values;
    let limit = MAX_VALUES.min(budget as u64);
    if plan.values() as u64 > limit {
        return Err(ApiError::TooLarge(format!(
            "{} samples of {} channels; ask for max_points, fewer channels or a shorter window (limit {limit} values)",
            plan.rows(),
            plan.columns().len()
        )));
    }
    // Its share of the memory all fetches may hold, kept until the body
    // is written out.
    let permits = u32::try_from(plan.values().max(1)).unwrap_or(u32::MAX);
    let share = tokio::time::timeout(
        FETCH_WAIT,
        state.fetch_budget.clone().acquire_many_owned(permits),
    )
    .await
    .map_err(|_| {
        ApiError::Busy(format!(
            "other trajectory fetches hold the {budget} values that fetches may hold at once (trajectory_budget_values); retry"
        ))
    })?
    .map_err(|_| ApiError::Unavailable)?;
    // The store plans the window again, in the read transaction that
    // copies it: the plan above sized the share, but waiting for the share
    // inside that transaction would hold a pooled connection and the
    // run's snapshot for up to FETCH_WAIT. Planning reads the index and at
    // most the two chunks at the window's edges.
    let t = state.store.trajectory(&id, query).await?;
    if csv {
        let body = streamed(move |w| {
            let _share = share;
            t.write_csv(w)
        });
        let name = format!("attachment; filename=\"run-{id}.csv\"");
        return Ok((
            [
                (header::CONTENT_TYPE, "text/csv; charset=utf-8".to_string()),
                (header::CONTENT_DISPOSITION, name),
            ],
            body,
        )
            .into_response());
    }
    let body = streamed(move |w| {
        let _share = share;
        serde_json::to_writer(w, &TrajectoryBody { run_id: &id, t: &t }).map_err(io::Error::from)
    });
    Ok(([(header::CONTENT_TYPE, "application/json")], body).into_response())
}

/// The JSON of [`Trajectory`] written from the store's rows as they are
/// (no nested vectors built).
#[derive(Serialize)]
struct TrajectoryBody<'a> {
    run_id: &'a str,
    #[serde(flatten)]
    t: &'a store::Trajectory,
}

/// Run a scenario file without a standing twin (what-if studies, CI).
#[utoipa::path(post, path = "/api/v1/simulations", tag = "runs", request_body = SimulationRequest,
    responses((status = 202, body = RunAccepted), (status = 400, body = Problem), (status = 422, body = Problem),
        (status = 503, body = Problem, description = "As many simulations as the service takes at once are running (`max_simulations`), the database is busy (another process holds its write lock), or the service is shutting down; retry after `Retry-After` seconds.")))]
pub async fn simulate(
    State(state): State<AppStateRef>,
    ApiJson(req): ApiJson<SimulationRequest>,
) -> Result<impl IntoResponse, ApiError> {
    let s = &req.scenario;
    if !(s.duration_s.is_finite() && s.duration_s > 0.0 && s.duration_s <= MAX_RUN_S) {
        return Err(ApiError::invalid(
            "scenario.duration_s",
            format!("must be in (0, {MAX_RUN_S}] s"),
        ));
    }
    let stepper = cranetwin_twin::stepper(s, None).map_err(|e| match e {
        cranetwin_twin::RunError::Build(b) => {
            ApiError::invalid(format!("scenario.{}", b.field), b.reason)
        }
    })?;
    let run_id = new_id();
    let (run, acc) = prepare(&run_id, None, "simulation", req.pace, s, stepper.as_ref());
    state
        .registry
        .insert_simulation(run.clone(), state.config.max_simulations)
        .map_err(|n| {
            ApiError::Busy(format!(
                "{n} simulations are running, the service's limit (max_simulations); retry when one has ended"
            ))
        })?;
    let started = state.writer.run_started(NewRun {
        id: run_id.clone(),
        twin_id: None,
        kind: RunKind::Simulation,
        config_json: serde_json::json!({"scenario": run.scenario, "pace": req.pace}).to_string(),
        seed: s.seed(),
        columns: run.columns.clone(),
        status: store::RunStatus::Running,
    });
    if let Err(e) = started {
        state.registry.remove_run(&run_id);
        return Err(e.into());
    }
    // A 202 promises a run that a crash does not lose: its row is
    // committed before the run takes a step and before the answer; a
    // commit or hand-over that fails takes the run back.
    let withdraw = || {
        let _ = state.writer.run_withdrawn(&run_id);
        state.registry.remove_run(&run_id);
    };
    if let Err(e) = state.writer.flush().await {
        withdraw();
        return Err(e.into());
    }
    let job = Job::new(
        run,
        None,
        stepper,
        acc,
        s.name.clone(),
        s.record_every,
        usize::MAX,
        cranetwin_store::now_ms() as f64 * 1e-3,
        None,
        s.controller.period_s,
    );
    if state.scheduler.submit(job).is_err() {
        withdraw();
        return Err(ApiError::Unavailable);
    }
    Ok(accepted(run_id))
}
