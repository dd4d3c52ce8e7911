//! Runs: create, move through their statuses, finish, list; and the
//! start-up sweep that marks what a crash left behind.
//!
//! Status changes are conditional updates (`… WHERE status IN (allowed
//! predecessors)`), so two racing callers cannot both finish a run: the
//! loser gets `Conflict`. The `_in` functions take a connection so that the
//! writer can run them inside its batch transaction.

use sqlx::{QueryBuilder, SqliteConnection};

use super::records::{
    check_columns, check_json, check_key, check_page, check_run_fault, count_from_sql, now_ms,
    seed_to_sql, RunRow, RUN_COLUMNS,
};
use super::{NewRun, RunFilter, RunFinish, RunKind, RunRecord, RunStatus, Store, StoreError};

/// The reason [`Store::mark_interrupted`] records.
pub const INTERRUPTED_REASON: &str = "the service stopped before the run ended";

impl Store {
    /// Stores a new run, `queued` or `running`. A transfer names an existing
    /// twin (`NotFound` otherwise); `Conflict` if the id is taken.
    pub async fn insert_run(&self, new: &NewRun) -> Result<RunRecord, StoreError> {
        let mut conn = self.pool.acquire().await?;
        insert_run_in(&mut conn, new, now_ms()).await
    }

    pub async fn get_run(&self, id: &str) -> Result<RunRecord, StoreError> {
        let mut conn = self.pool.acquire().await?;
        get_run_in(&mut conn, id).await
    }

    /// Moves a run to `status`: `queued → running` (sets `started_at`), or
    /// to a terminal status without metrics (sets `finished_at`), e.g. a
    /// queued run cancelled before it started. `Conflict` if the run's
    /// current status does not allow it.
    pub async fn update_run_status(
        &self,
        id: &str,
        status: RunStatus,
        fault_reason: Option<&str>,
    ) -> Result<RunRecord, StoreError> {
        let mut conn = self.pool.acquire().await?;
        update_run_status_in(&mut conn, id, status, fault_reason, now_ms()).await
    }

    /// Ends a run with its metrics and final simulated time.
    pub async fn finish_run(&self, id: &str, finish: &RunFinish) -> Result<RunRecord, StoreError> {
        let mut conn = self.pool.acquire().await?;
        finish_run_in(&mut conn, id, finish, now_ms()).await
    }

    /// One page of runs, newest first, and the total matching the filter.
    pub async fn list_runs(&self, filter: &RunFilter) -> Result<(Vec<RunRecord>, u64), StoreError> {
        let (limit, offset) = check_page(filter.limit, filter.offset)?;
        let push_where = |qb: &mut QueryBuilder<'_, sqlx::Sqlite>| {
            qb.push(" WHERE 1 = 1");
            if let Some(twin) = &filter.twin_id {
                qb.push(" AND twin_id = ").push_bind(twin.clone());
            }
            if let Some(twin) = &filter.ran_on_twin_id {
                qb.push(" AND ran_on_twin_id = ").push_bind(twin.clone());
            }
            if let Some(status) = filter.status {
                qb.push(" AND status = ").push_bind(status.as_str());
            }
            if let Some(kind) = filter.kind {
                qb.push(" AND kind = ").push_bind(kind.as_str());
            }
        };
        let mut count = QueryBuilder::new("SELECT COUNT(*) FROM runs");
        push_where(&mut count);
        let total: i64 = count.build_query_scalar().fetch_one(&self.pool).await?;

        let mut page = QueryBuilder::new(format!("SELECT {RUN_COLUMNS} FROM runs"));
        push_where(&mut page);
        page.push(" ORDER BY created_at DESC, id DESC LIMIT ")
            .push_bind(limit)
            .push(" OFFSET ")
            .push_bind(offset);
        let rows: Vec<RunRow> = page.build_query_as().fetch_all(&self.pool).await?;
        let runs = rows
            .into_iter()
            .map(RunRecord::try_from)
            .collect::<Result<_, _>>()?;
        Ok((runs, count_from_sql(total)))
    }

    /// Deletes an ended run with its samples and feed inputs (the only way
    /// a run leaves the store: the service keeps every run until asked).
    /// Returns the bytes of sample and input data it held, which SQLite
    /// reuses for later runs (the file does not shrink). A run still
    /// `queued` or `running` is `Conflict`: its stepper would go on
    /// writing rows for a run that is gone.
    pub async fn delete_run(&self, id: &str) -> Result<u64, StoreError> {
        let mut tx = self.begin_write().await?;
        let status: Option<String> = sqlx::query_scalar("SELECT status FROM runs WHERE id = ?")
            .bind(id)
            .fetch_optional(&mut *tx)
            .await?;
        let Some(status) = status else {
            return Err(StoreError::not_found("run", id));
        };
        if status == RunStatus::Queued.as_str() || status == RunStatus::Running.as_str() {
            return Err(StoreError::Conflict(format!(
                "run '{id}' is {status}; cancel it first"
            )));
        }
        let bytes: i64 = sqlx::query_scalar(
            "SELECT (SELECT COALESCE(SUM(LENGTH(data)), 0) FROM sample_chunks WHERE run_id = ?) \
                  + (SELECT COALESCE(SUM(LENGTH(data)), 0) FROM feed_input_chunks WHERE run_id = ?)",
        )
        .bind(id)
        .bind(id)
        .fetch_one(&mut *tx)
        .await?;
        // The chunks go with the run (ON DELETE CASCADE).
        sqlx::query("DELETE FROM runs WHERE id = ?")
            .bind(id)
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        Ok(count_from_sql(bytes))
    }

    /// The start-up sweep after a crash: every run still `queued` or
    /// `running` cannot be (no process is stepping it), so it becomes
    /// `interrupted` with [`INTERRUPTED_REASON`]; its samples up to the last
    /// commit stay. `finished_at` stays NULL, since when the process died
    /// is unknown. Twins left `running` go back to `idle` in the same
    /// transaction. Returns the ids of the interrupted runs, oldest first.
    /// Call it once, before the scheduler starts.
    pub async fn mark_interrupted(&self) -> Result<Vec<String>, StoreError> {
        let mut tx = self.begin_write().await?;
        let mut ids: Vec<(i64, String)> = sqlx::query_as(
            "UPDATE runs SET status = 'interrupted', fault_reason = ? \
             WHERE status IN ('queued', 'running') RETURNING created_at, id",
        )
        .bind(INTERRUPTED_REASON)
        .fetch_all(&mut *tx)
        .await?;
        sqlx::query(
            "UPDATE twins SET state = 'idle', fault_reason = NULL, updated_at = ? \
             WHERE state = 'running'",
        )
        .bind(now_ms())
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        ids.sort();
        Ok(ids.into_iter().map(|(_, id)| id).collect())
    }
}

/// Checks a new run's fields; returns its `columns_json`.
fn check_new_run(new: &NewRun) -> Result<String, StoreError> {
    check_key("id", &new.id)?;
    if let Some(twin) = &new.twin_id {
        check_key("twin_id", twin)?;
    } else if new.kind == RunKind::Transfer {
        return Err(StoreError::invalid("twin_id", "a transfer runs on a twin"));
    }
    check_json("config_json", &new.config_json)?;
    check_columns(&new.columns)?;
    serde_json::to_string(&new.columns).map_err(|e| StoreError::invalid("columns", e.to_string()))
}

/// Maps the constraint errors of an insert into `runs` to the caller's
/// mistakes they are.
fn map_insert_error(e: sqlx::Error, new: &NewRun) -> StoreError {
    match e {
        sqlx::Error::Database(db) if db.is_unique_violation() => {
            StoreError::Conflict(format!("run '{}' already exists", new.id))
        }
        sqlx::Error::Database(db) if db.is_foreign_key_violation() => {
            StoreError::not_found("twin", new.twin_id.as_deref().unwrap_or_default())
        }
        e => e.into(),
    }
}

/// The columns a new run's `INSERT` fills, in its `VALUES` order:
/// `twin_id` and `ran_on_twin_id` both take the run's twin (the first is
/// cleared when the twin is deleted, the second never).
const INSERT_COLUMNS: &str = "(id, twin_id, ran_on_twin_id, kind, config_json, seed, \
     columns_json, status, fault_reason, created_at, started_at, finished_at, metrics_json, \
     sample_count, simulated_s)";

pub(crate) async fn insert_run_in(
    conn: &mut SqliteConnection,
    new: &NewRun,
    now: i64,
) -> Result<RunRecord, StoreError> {
    let columns_json = check_new_run(new)?;
    let started_at = match new.status {
        RunStatus::Queued => None,
        RunStatus::Running => Some(now),
        other => {
            return Err(StoreError::invalid(
                "status",
                format!("a new run is queued or running, not {other}"),
            ))
        }
    };
    let row: RunRow = sqlx::query_as(&format!(
        "INSERT INTO runs {INSERT_COLUMNS} \
         VALUES (?, ?, ?, ?, ?, ?, ?, ?, NULL, ?, ?, NULL, NULL, 0, 0) RETURNING {RUN_COLUMNS}"
    ))
    .bind(&new.id)
    .bind(&new.twin_id)
    .bind(&new.twin_id)
    .bind(new.kind.as_str())
    .bind(&new.config_json)
    .bind(seed_to_sql(new.seed))
    .bind(columns_json)
    .bind(new.status.as_str())
    .bind(now)
    .bind(started_at)
    .fetch_one(&mut *conn)
    .await
    .map_err(|e| map_insert_error(e, new))?;
    row.try_into()
}

/// The writer's `run_started`: inserts the run as `running`, or moves a
/// stored `queued` run to `running`. A run already running is left as it
/// is (a repeated start is harmless); a run that has ended stays ended,
/// and its later samples are refused. `new.status` is not used.
pub(crate) async fn start_run_in(
    conn: &mut SqliteConnection,
    new: &NewRun,
    now: i64,
) -> Result<(), StoreError> {
    let columns_json = check_new_run(new)?;
    // ON CONFLICT … DO UPDATE … WHERE: SQLite ≥ 3.24 and PostgreSQL alike.
    sqlx::query(&format!(
        "INSERT INTO runs {INSERT_COLUMNS} \
         VALUES (?, ?, ?, ?, ?, ?, ?, 'running', NULL, ?, ?, NULL, NULL, 0, 0) \
         ON CONFLICT (id) DO UPDATE SET status = 'running', started_at = excluded.started_at \
         WHERE runs.status = 'queued'",
    ))
    .bind(&new.id)
    .bind(&new.twin_id)
    .bind(&new.twin_id)
    .bind(new.kind.as_str())
    .bind(&new.config_json)
    .bind(seed_to_sql(new.seed))
    .bind(columns_json)
    .bind(now)
    .bind(now)
    .execute(&mut *conn)
    .await
    .map_err(|e| map_insert_error(e, new))?;
    Ok(())
}

pub(crate) async fn get_run_in(
    conn: &mut SqliteConnection,
    id: &str,
) -> Result<RunRecord, StoreError> {
    let row: Option<RunRow> =
        sqlx::query_as(&format!("SELECT {RUN_COLUMNS} FROM runs WHERE id = ?"))
            .bind(id)
            .fetch_optional(&mut *conn)
            .await?;
    row.ok_or_else(|| StoreError::not_found("run", id))?
        .try_into()
}

/// The statuses from which a run may move to `next`, as a SQL list.
fn predecessors(next: RunStatus) -> String {
    let from: Vec<String> = RunStatus::ALL
        .iter()
        .filter(|s| s.may_become(next))
        .map(|s| format!("'{}'", s.as_str()))
        .collect();
    from.join(", ")
}

/// After a conditional update matched nothing: the run is missing, or its
/// status does not allow the change.
async fn refused(conn: &mut SqliteConnection, id: &str, next: RunStatus) -> StoreError {
    match get_run_in(conn, id).await {
        Ok(run) => StoreError::Conflict(format!(
            "run '{id}' is {}; it cannot become {next}",
            run.status
        )),
        Err(e) => e,
    }
}

pub(crate) async fn update_run_status_in(
    conn: &mut SqliteConnection,
    id: &str,
    status: RunStatus,
    fault_reason: Option<&str>,
    now: i64,
) -> Result<RunRecord, StoreError> {
    if matches!(status, RunStatus::Queued | RunStatus::Interrupted) {
        return Err(StoreError::invalid(
            "status",
            format!("a run cannot be set to {status}"),
        ));
    }
    check_run_fault(status, fault_reason)?;
    let (started, finished) = if status == RunStatus::Running {
        (Some(now), None)
    } else {
        (None, Some(now))
    };
    let row: Option<RunRow> = sqlx::query_as(&format!(
        "UPDATE runs SET status = ?, fault_reason = ?, \
         started_at = COALESCE(started_at, ?), finished_at = ? \
         WHERE id = ? AND status IN ({}) RETURNING {RUN_COLUMNS}",
        predecessors(status)
    ))
    .bind(status.as_str())
    .bind(fault_reason)
    .bind(started)
    .bind(finished)
    .bind(id)
    .fetch_optional(&mut *conn)
    .await?;
    match row {
        Some(row) => row.try_into(),
        None => Err(refused(conn, id, status).await),
    }
}

pub(crate) async fn finish_run_in(
    conn: &mut SqliteConnection,
    id: &str,
    finish: &RunFinish,
    now: i64,
) -> Result<RunRecord, StoreError> {
    if !finish.status.is_terminal() || finish.status == RunStatus::Interrupted {
        return Err(StoreError::invalid(
            "status",
            format!("a run cannot finish as {}", finish.status),
        ));
    }
    check_run_fault(finish.status, finish.fault_reason.as_deref())?;
    if let Some(metrics) = &finish.metrics_json {
        check_json("metrics_json", metrics)?;
    }
    if !finish.simulated_s.is_finite() || finish.simulated_s < 0.0 {
        return Err(StoreError::invalid(
            "simulated_s",
            format!("{} is not a time", finish.simulated_s),
        ));
    }
    let row: Option<RunRow> = sqlx::query_as(&format!(
        "UPDATE runs SET status = ?, fault_reason = ?, metrics_json = ?, simulated_s = ?, \
         finished_at = ? WHERE id = ? AND status IN ({}) RETURNING {RUN_COLUMNS}",
        predecessors(finish.status)
    ))
    .bind(finish.status.as_str())
    .bind(&finish.fault_reason)
    .bind(&finish.metrics_json)
    .bind(finish.simulated_s)
    .bind(now)
    .bind(id)
    .fetch_optional(&mut *conn)
    .await?;
    match row {
        Some(row) => row.try_into(),
        None => Err(refused(conn, id, finish.status).await),
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{columns, new_run, new_twin, TempDb};
    use super::super::TrajectoryQuery;
    use super::super::TwinState;
    use super::*;

    #[tokio::test]
    async fn an_ended_run_is_deleted_with_its_samples_and_a_running_one_is_not() {
        let db = TempDb::new("run-delete");
        let store = Store::open(db.path()).await.unwrap();
        store.insert_twin(&new_twin("c1", "mv-a")).await.unwrap();
        let w = super::super::Writer::spawn(store.clone());
        for id in ["gone", "kept"] {
            w.run_started(new_run(id, Some("c1"), 4, RunStatus::Running))
                .unwrap();
            w.append_samples(id, super::super::testing::rows(0, 500, 4))
                .unwrap();
        }
        w.flush().await.unwrap();
        let e = store.delete_run("gone").await.unwrap_err();
        assert!(
            matches!(e, StoreError::Conflict(ref m) if m.contains("running")),
            "{e}"
        );
        let done = RunFinish {
            status: RunStatus::Finished,
            fault_reason: None,
            metrics_json: None,
            simulated_s: 25.0,
        };
        w.run_finished("gone", done).unwrap();
        w.flush().await.unwrap();
        // 500 rows of 4 values, 8 bytes each.
        assert_eq!(store.delete_run("gone").await.unwrap(), 16_000);
        assert!(matches!(
            store.get_run("gone").await.unwrap_err(),
            StoreError::NotFound { what: "run", .. }
        ));
        let chunks: i64 =
            sqlx::query_scalar("SELECT COUNT(*) FROM sample_chunks WHERE run_id = 'gone'")
                .fetch_one(store.pool())
                .await
                .unwrap();
        assert_eq!(chunks, 0);
        assert!(matches!(
            store.delete_run("gone").await.unwrap_err(),
            StoreError::NotFound { what: "run", .. }
        ));
        // The other run and the twin are untouched.
        let t = store
            .trajectory("kept", TrajectoryQuery::all())
            .await
            .unwrap();
        assert_eq!(t.data, super::super::testing::rows(0, 500, 4));
        store.get_twin("c1").await.unwrap();
    }

    #[tokio::test]
    async fn run_lifecycle() {
        let db = TempDb::new("run-life");
        let store = Store::open(db.path()).await.unwrap();
        store.insert_twin(&new_twin("c1", "mv-a")).await.unwrap();
        let mut new = new_run("r1", Some("c1"), 4, RunStatus::Queued);
        new.seed = u64::MAX - 7;
        let r = store.insert_run(&new).await.unwrap();
        assert_eq!(r.status, RunStatus::Queued);
        assert_eq!(r.columns, columns(4));
        assert_eq!(r.seed, u64::MAX - 7);
        assert_eq!((r.started_at_ms, r.finished_at_ms), (None, None));
        assert_eq!((r.sample_count, r.simulated_s), (0, 0.0));
        assert_eq!(store.get_run("r1").await.unwrap(), r);

        let r = store
            .update_run_status("r1", RunStatus::Running, None)
            .await
            .unwrap();
        assert_eq!(r.status, RunStatus::Running);
        assert!(r.started_at_ms.is_some());

        let done = RunFinish {
            status: RunStatus::Finished,
            fault_reason: None,
            metrics_json: Some(r#"{"max_sway_rad":0.02}"#.into()),
            simulated_s: 12.5,
        };
        let r = store.finish_run("r1", &done).await.unwrap();
        assert_eq!(r.status, RunStatus::Finished);
        assert_eq!(r.metrics_json.as_deref(), Some(r#"{"max_sway_rad":0.02}"#));
        assert_eq!(r.simulated_s, 12.5);
        assert!(r.finished_at_ms.is_some());

        // Terminal: nothing moves it again.
        let err = store.finish_run("r1", &done).await.unwrap_err();
        assert!(
            matches!(err, StoreError::Conflict(ref m) if m.contains("finished")),
            "{err}"
        );
        assert!(matches!(
            store
                .update_run_status("r1", RunStatus::Cancelled, None)
                .await
                .unwrap_err(),
            StoreError::Conflict(_)
        ));
        assert!(matches!(
            store.finish_run("nope", &done).await.unwrap_err(),
            StoreError::NotFound { what: "run", .. }
        ));
    }

    #[tokio::test]
    async fn bad_run_input_is_refused() {
        let db = TempDb::new("run-bad");
        let store = Store::open(db.path()).await.unwrap();
        let err = store
            .insert_run(&new_run("r1", Some("ghost"), 3, RunStatus::Queued))
            .await
            .unwrap_err();
        assert!(
            matches!(err, StoreError::NotFound { what: "twin", ref id } if id == "ghost"),
            "{err}"
        );

        let mut bad = new_run("r1", None, 3, RunStatus::Finished);
        assert!(matches!(
            store.insert_run(&bad).await.unwrap_err(),
            StoreError::Invalid {
                field: "status",
                ..
            }
        ));
        bad.status = RunStatus::Queued;
        bad.columns = vec!["x".into()];
        assert!(matches!(
            store.insert_run(&bad).await.unwrap_err(),
            StoreError::Invalid {
                field: "columns",
                ..
            }
        ));
        bad.columns = columns(2);
        bad.kind = RunKind::Transfer;
        assert!(matches!(
            store.insert_run(&bad).await.unwrap_err(),
            StoreError::Invalid {
                field: "twin_id",
                ..
            }
        ));
        bad.kind = RunKind::Simulation;
        bad.config_json = "nope".into();
        assert!(matches!(
            store.insert_run(&bad).await.unwrap_err(),
            StoreError::Invalid {
                field: "config_json",
                ..
            }
        ));

        store
            .insert_run(&new_run("r2", None, 3, RunStatus::Running))
            .await
            .unwrap();
        assert!(matches!(
            store
                .insert_run(&new_run("r2", None, 3, RunStatus::Running))
                .await
                .unwrap_err(),
            StoreError::Conflict(_)
        ));
        let finish = |status, fault_reason: Option<&str>, simulated_s| RunFinish {
            status,
            fault_reason: fault_reason.map(str::to_owned),
            metrics_json: None,
            simulated_s,
        };
        for (f, field) in [
            (finish(RunStatus::Faulted, None, 1.0), "fault_reason"),
            (
                finish(RunStatus::Finished, Some("why"), 1.0),
                "fault_reason",
            ),
            (finish(RunStatus::Running, None, 1.0), "status"),
            (finish(RunStatus::Interrupted, None, 1.0), "status"),
            (finish(RunStatus::Finished, None, f64::NAN), "simulated_s"),
            (finish(RunStatus::Finished, None, -1.0), "simulated_s"),
        ] {
            match store.finish_run("r2", &f).await {
                Err(StoreError::Invalid { field: got, .. }) => assert_eq!(got, field),
                other => panic!("{field}: {other:?}"),
            }
        }
        assert_eq!(
            store.get_run("r2").await.unwrap().status,
            RunStatus::Running
        );
        let r = store
            .finish_run("r2", &finish(RunStatus::Faulted, Some("rope limit"), 3.0))
            .await
            .unwrap();
        assert_eq!(r.fault_reason.as_deref(), Some("rope limit"));
    }

    #[tokio::test]
    async fn list_runs_filters_and_pages_newest_first() {
        let db = TempDb::new("run-list");
        let store = Store::open(db.path()).await.unwrap();
        store.insert_twin(&new_twin("a", "v")).await.unwrap();
        store.insert_twin(&new_twin("b", "v")).await.unwrap();
        for i in 0..9 {
            let twin = ["a", "b", "a"][i % 3];
            let id = format!("r{i}");
            store
                .insert_run(&new_run(&id, Some(twin), 2, RunStatus::Queued))
                .await
                .unwrap();
            // Distinct creation times so that the order is by time, not id.
            tokio::time::sleep(std::time::Duration::from_millis(2)).await;
            if i % 2 == 0 {
                store
                    .update_run_status(&id, RunStatus::Running, None)
                    .await
                    .unwrap();
            }
        }
        let ids = |v: &[RunRecord]| v.iter().map(|r| r.id.clone()).collect::<Vec<_>>();
        let (page, total) = store
            .list_runs(&RunFilter {
                twin_id: Some("a".into()),
                limit: 3,
                ..Default::default()
            })
            .await
            .unwrap();
        assert_eq!(total, 6);
        assert_eq!(ids(&page), ["r8", "r6", "r5"]);
        let (page, _) = store
            .list_runs(&RunFilter {
                twin_id: Some("a".into()),
                limit: 3,
                offset: 3,
                ..Default::default()
            })
            .await
            .unwrap();
        assert_eq!(ids(&page), ["r3", "r2", "r0"]);
        let (page, total) = store
            .list_runs(&RunFilter {
                twin_id: Some("b".into()),
                status: Some(RunStatus::Running),
                ..Default::default()
            })
            .await
            .unwrap();
        assert_eq!(total, 1);
        assert_eq!(ids(&page), ["r4"]);
        // Every twin's runs and the simulations, by kind.
        store
            .insert_run(&new_run("sim", None, 2, RunStatus::Queued))
            .await
            .unwrap();
        let (page, total) = store.list_runs(&RunFilter::default()).await.unwrap();
        assert_eq!(total, 10);
        assert_eq!(page[0].id, "sim");
        let (page, total) = store
            .list_runs(&RunFilter {
                kind: Some(RunKind::Simulation),
                ..Default::default()
            })
            .await
            .unwrap();
        assert_eq!((total, ids(&page)), (1, vec!["sim".to_string()]));
        let (_, total) = store
            .list_runs(&RunFilter {
                kind: Some(RunKind::Transfer),
                status: Some(RunStatus::Running),
                ..Default::default()
            })
            .await
            .unwrap();
        assert_eq!(total, 5);
    }

    #[tokio::test]
    async fn mark_interrupted_sweeps_live_runs_only() {
        let db = TempDb::new("run-interrupted");
        let store = Store::open(db.path()).await.unwrap();
        store.insert_twin(&new_twin("c1", "v")).await.unwrap();
        store
            .set_twin_state("c1", TwinState::Running, None)
            .await
            .unwrap();
        store
            .insert_run(&new_run("q", Some("c1"), 2, RunStatus::Queued))
            .await
            .unwrap();
        store
            .insert_run(&new_run("r", None, 2, RunStatus::Running))
            .await
            .unwrap();
        store
            .insert_run(&new_run("f", None, 2, RunStatus::Running))
            .await
            .unwrap();
        store
            .finish_run(
                "f",
                &RunFinish {
                    status: RunStatus::Finished,
                    fault_reason: None,
                    metrics_json: None,
                    simulated_s: 1.0,
                },
            )
            .await
            .unwrap();
        store.close().await;

        // As after a crash: a new process opens the file and sweeps.
        let store = Store::open(db.path()).await.unwrap();
        let mut ids = store.mark_interrupted().await.unwrap();
        ids.sort();
        assert_eq!(ids, ["q", "r"]);
        for id in ["q", "r"] {
            let run = store.get_run(id).await.unwrap();
            assert_eq!(run.status, RunStatus::Interrupted);
            assert_eq!(run.fault_reason.as_deref(), Some(INTERRUPTED_REASON));
        }
        assert_eq!(
            store.get_run("f").await.unwrap().status,
            RunStatus::Finished
        );
        assert_eq!(store.get_twin("c1").await.unwrap().state, TwinState::Idle);
        assert!(store.mark_interrupted().await.unwrap().is_empty());
    }
}
