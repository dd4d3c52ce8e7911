//! Liveness, readiness and Prometheus metrics.

use std::fmt::Write as _;
use std::sync::atomic::Ordering;

use axum::extract::State;
use axum::http::{header, StatusCode};
use axum::response::IntoResponse;
use cranetwin_api::feed::RejectReason;

use super::AppStateRef;
use crate::serve::registry::{reason_index, FEED_ACCEPTED, FEED_REJECTED};
use crate::serve::scheduler::STALE_AFTER_S;

/// The process is up.
#[utoipa::path(get, path = "/healthz", tag = "system", responses((status = 200, description = "alive")))]
pub async fn healthz() -> &'static str {
    "ok\n"
}

/// The service takes work: the database answers and it is not stopping.
///
/// A Zenoh session still waiting for its router does not make it unready
/// (REST and the twins work without it); the answer says so.
#[utoipa::path(get, path = "/readyz", tag = "system", responses((status = 200, description = "ready"), (status = 503, description = "not ready")))]
pub async fn readyz(State(state): State<AppStateRef>) -> impl IntoResponse {
    if state.stopping.load(Ordering::Acquire) {
        return (StatusCode::SERVICE_UNAVAILABLE, "stopping\n");
    }
    match state.store.ping().await {
        Ok(_) if !state.bus.is_open() => (
            StatusCode::OK,
            "ready; the zenoh session is not open yet (waiting for its router)\n",
        ),
        Ok(_) => (StatusCode::OK, "ready\n"),
        Err(_) => (StatusCode::SERVICE_UNAVAILABLE, "database unavailable\n"),
    }
}

/// Prometheus text exposition.
#[utoipa::path(get, path = "/metrics", tag = "system", responses((status = 200, content_type = "text/plain", description = "Prometheus metrics")))]
pub async fn metrics(State(state): State<AppStateRef>) -> impl IntoResponse {
    let mut out = String::with_capacity(2048);
    let w = &mut out;
    let _ = writeln!(
        w,
        "# HELP cranetwin_twins Twins hosted by this node, by state.\n# TYPE cranetwin_twins gauge"
    );
    for (s, n) in state.registry.count_by_state() {
        let _ = writeln!(w, "cranetwin_twins{{state=\"{}\"}} {n}", s.as_str());
    }
    let _ = writeln!(
        w,
        "# HELP cranetwin_zenoh_session_open Whether the Zenoh session is open (0 while it waits for its router).\n# TYPE cranetwin_zenoh_session_open gauge\ncranetwin_zenoh_session_open {}",
        u8::from(state.bus.is_open())
    );
    let st = &state.scheduler.stats;
    let _ = writeln!(
        w,
        "# HELP cranetwin_steps_total Physics steps taken.\n# TYPE cranetwin_steps_total counter"
    );
    let _ = writeln!(
        w,
        "cranetwin_steps_total {}",
        st.steps.load(Ordering::Relaxed)
    );
    let _ = writeln!(w, "# HELP cranetwin_lane_steps_total Of the physics steps, those whose plant stages ran over SIMD lanes together with those of three other runs of the same plant (the payload mass, the friction coefficients and the payload's wind exposure aside).
# TYPE cranetwin_lane_steps_total counter");
    let _ = writeln!(
        w,
        "cranetwin_lane_steps_total {}",
        st.lane_steps.load(Ordering::Relaxed)
    );
    let _ = writeln!(w, "# HELP cranetwin_control_lane_steps_total Of the physics steps, those whose controller sampled with its nominal pass taken over SIMD lanes together with three other twins' (2-SMC on the ground-frame sway, nominal model the plant).
# TYPE cranetwin_control_lane_steps_total counter");
    let _ = writeln!(
        w,
        "cranetwin_control_lane_steps_total {}",
        st.control_lane_steps.load(Ordering::Relaxed)
    );
    let _ = writeln!(
        w,
        "# HELP cranetwin_workers Threads that step the runs.\n# TYPE cranetwin_workers gauge\ncranetwin_workers {}",
        state.config.workers
    );
    let _ = writeln!(
        w,
        "# HELP cranetwin_worker_busy_seconds_total Wall time the workers spent stepping, recording and publishing (not asleep), summed over them; its rate over cranetwin_workers is their load.\n# TYPE cranetwin_worker_busy_seconds_total counter\ncranetwin_worker_busy_seconds_total {}",
        st.busy_ns.load(Ordering::Relaxed) as f64 * 1e-9
    );
    let _ = writeln!(w, "# HELP cranetwin_runs_started_total Runs started since start-up.\n# TYPE cranetwin_runs_started_total counter");
    let _ = writeln!(
        w,
        "cranetwin_runs_started_total {}",
        st.runs_started.load(Ordering::Relaxed)
    );
    let _ = writeln!(
        w,
        "# HELP cranetwin_runs_active Runs being stepped.\n# TYPE cranetwin_runs_active gauge"
    );
    let _ = writeln!(w, "cranetwin_runs_active {}", state.registry.active_runs());
    let _ = writeln!(w, "# HELP cranetwin_realtime_lag_seconds Largest lag of a paced run behind the wall clock after its batch, in the last second.\n# TYPE cranetwin_realtime_lag_seconds gauge");
    let _ = writeln!(w, "cranetwin_realtime_lag_seconds {}", st.max_lag_s());
    let _ = writeln!(
        w,
        "# HELP cranetwin_realtime_staleness_seconds Longest wait of a paced run for its worker in the last second.\n# TYPE cranetwin_realtime_staleness_seconds gauge"
    );
    let _ = writeln!(
        w,
        "cranetwin_realtime_staleness_seconds {}",
        st.max_stale_s()
    );
    let _ = writeln!(w, "# HELP cranetwin_late_batches_total Paced batches that ended more than one control period behind.\n# TYPE cranetwin_late_batches_total counter");
    let _ = writeln!(
        w,
        "cranetwin_late_batches_total {}",
        st.late_batches.load(Ordering::Relaxed)
    );
    let _ = writeln!(w, "# HELP cranetwin_stale_twin_seconds_total Time paced runs spent more than {} ms (a telemetry period) behind the wall clock before their worker came to them, summed over the runs.\n# TYPE cranetwin_stale_twin_seconds_total counter", STALE_AFTER_S * 1e3);
    let _ = writeln!(
        w,
        "cranetwin_stale_twin_seconds_total {}",
        st.stale_ns.load(Ordering::Relaxed) as f64 * 1e-9
    );
    let _ = writeln!(w, "# HELP cranetwin_paced_batches_total Paced batches that took a step.\n# TYPE cranetwin_paced_batches_total counter");
    let _ = writeln!(
        w,
        "cranetwin_paced_batches_total {}",
        st.paced_batches.load(Ordering::Relaxed)
    );
    let _ = writeln!(
        w,
        "# HELP cranetwin_http_connections_refused_total Connections answered 429 because their client address held max_connections_per_client.\n# TYPE cranetwin_http_connections_refused_total counter\ncranetwin_http_connections_refused_total {}",
        state.listener.refused_per_client.load(Ordering::Relaxed)
    );
    let _ = writeln!(w, "# HELP cranetwin_feed_samples_accepted_total Live-feed samples accepted.\n# TYPE cranetwin_feed_samples_accepted_total counter");
    let _ = writeln!(
        w,
        "cranetwin_feed_samples_accepted_total {}",
        FEED_ACCEPTED.load(Ordering::Relaxed)
    );
    let _ = writeln!(w, "# HELP cranetwin_feed_samples_rejected_total Live-feed samples rejected, by reason.\n# TYPE cranetwin_feed_samples_rejected_total counter");
    for r in RejectReason::ALL {
        let _ = writeln!(
            w,
            "cranetwin_feed_samples_rejected_total{{reason=\"{}\"}} {}",
            r.as_str(),
            FEED_REJECTED[reason_index(r)].load(Ordering::Relaxed)
        );
    }
    let ws = state.writer.stats();
    let _ = writeln!(w, "# HELP cranetwin_store_commit_seconds Store writer commits.\n# TYPE cranetwin_store_commit_seconds summary");
    let _ = writeln!(
        w,
        "cranetwin_store_commit_seconds_sum {}",
        ws.total_commit_s
    );
    let _ = writeln!(w, "cranetwin_store_commit_seconds_count {}", ws.commits);
    let _ = writeln!(w, "# HELP cranetwin_store_last_commit_seconds Duration of the last commit.\n# TYPE cranetwin_store_last_commit_seconds gauge");
    let _ = writeln!(
        w,
        "cranetwin_store_last_commit_seconds {}",
        ws.last_commit_s
    );
    let _ = writeln!(w, "# HELP cranetwin_store_rows_written_total Sample rows committed.\n# TYPE cranetwin_store_rows_written_total counter");
    let _ = writeln!(w, "cranetwin_store_rows_written_total {}", ws.rows_written);
    let _ = writeln!(w, "# HELP cranetwin_uptime_seconds Time since start-up.\n# TYPE cranetwin_uptime_seconds gauge");
    let _ = writeln!(
        w,
        "cranetwin_uptime_seconds {}",
        state.started.elapsed().as_secs_f64()
    );
    ([(header::CONTENT_TYPE, "text/plain; version=0.0.4")], out)
}
