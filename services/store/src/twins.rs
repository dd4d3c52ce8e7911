//! Twins: create, read, list, update, delete.

use sqlx::{QueryBuilder, SqliteConnection};

use super::error::map_unique;
use super::records::{
    check_json, check_key, check_name, check_page, check_twin_fault, count_from_sql, now_ms,
    TwinRow, TWIN_COLUMNS,
};
use super::{NewTwin, Store, StoreError, TwinFilter, TwinRecord, TwinState, TwinUpdate};

impl Store {
    /// Stores a new twin, `idle`. `Conflict` if the id is taken.
    pub async fn insert_twin(&self, new: &NewTwin) -> Result<TwinRecord, StoreError> {
        check_key("id", &new.id)?;
        check_name("name", &new.name)?;
        check_key("vessel", &new.vessel)?;
        check_json("spec_json", &new.spec_json)?;
        let now = now_ms();
        let row: TwinRow = sqlx::query_as(&format!(
            "INSERT INTO twins (id, name, vessel, spec_json, state, fault_reason, created_at, updated_at) \
             VALUES (?, ?, ?, ?, ?, NULL, ?, ?) RETURNING {TWIN_COLUMNS}"
        ))
        .bind(&new.id)
        .bind(&new.name)
        .bind(&new.vessel)
        .bind(&new.spec_json)
        .bind(TwinState::Idle.as_str())
        .bind(now)
        .bind(now)
        .fetch_one(&self.pool)
        .await
        .map_err(|e| map_unique(e, "twin", &new.id))?;
        row.try_into()
    }

    pub async fn get_twin(&self, id: &str) -> Result<TwinRecord, StoreError> {
        let row: Option<TwinRow> =
            sqlx::query_as(&format!("SELECT {TWIN_COLUMNS} FROM twins WHERE id = ?"))
                .bind(id)
                .fetch_optional(&self.pool)
                .await?;
        row.ok_or_else(|| StoreError::not_found("twin", id))?
            .try_into()
    }

    /// One page of twins, oldest first, and how many match the filter in
    /// all (for the API's pagination headers).
    pub async fn list_twins(
        &self,
        filter: &TwinFilter,
    ) -> Result<(Vec<TwinRecord>, u64), StoreError> {
        let (limit, offset) = check_page(filter.limit, filter.offset)?;
        // The same WHERE clause for the count and the page, built once per
        // query (QueryBuilder numbers the placeholders for either backend).
        let push_where = |qb: &mut QueryBuilder<'_, sqlx::Sqlite>| {
            qb.push(" WHERE 1 = 1");
            if let Some(vessel) = &filter.vessel {
                qb.push(" AND vessel = ").push_bind(vessel.clone());
            }
            if let Some(state) = filter.state {
                qb.push(" AND state = ").push_bind(state.as_str());
            }
        };
        let mut count = QueryBuilder::new("SELECT COUNT(*) FROM twins");
        push_where(&mut count);
        let total: i64 = count.build_query_scalar().fetch_one(&self.pool).await?;

        let mut page = QueryBuilder::new(format!("SELECT {TWIN_COLUMNS} FROM twins"));
        push_where(&mut page);
        page.push(" ORDER BY created_at, id LIMIT ")
            .push_bind(limit)
            .push(" OFFSET ")
            .push_bind(offset);
        let rows: Vec<TwinRow> = page.build_query_as().fetch_all(&self.pool).await?;
        let twins = rows
            .into_iter()
            .map(TwinRecord::try_from)
            .collect::<Result<_, _>>()?;
        Ok((twins, count_from_sql(total)))
    }

    /// Applies the fields set in `update` and returns the twin as stored.
    /// Whether a change is allowed now (a spec change while running) is the
    /// scheduler's call; the store checks only the values.
    pub async fn update_twin(
        &self,
        id: &str,
        update: &TwinUpdate,
    ) -> Result<TwinRecord, StoreError> {
        if let Some(name) = &update.name {
            check_name("name", name)?;
        }
        if let Some(vessel) = &update.vessel {
            check_key("vessel", vessel)?;
        }
        if let Some(spec) = &update.spec_json {
            check_json("spec_json", spec)?;
        }
        match update.state {
            Some(state) => check_twin_fault(state, update.fault_reason.as_deref())?,
            None if update.fault_reason.is_some() => {
                return Err(StoreError::invalid(
                    "fault_reason",
                    "a reason is set together with the state",
                ))
            }
            None => {}
        }
        let mut qb = QueryBuilder::new("UPDATE twins SET updated_at = ");
        qb.push_bind(now_ms());
        if let Some(name) = &update.name {
            qb.push(", name = ").push_bind(name.clone());
        }
        if let Some(vessel) = &update.vessel {
            qb.push(", vessel = ").push_bind(vessel.clone());
        }
        if let Some(spec) = &update.spec_json {
            qb.push(", spec_json = ").push_bind(spec.clone());
        }
        if let Some(state) = update.state {
            qb.push(", state = ")
                .push_bind(state.as_str())
                .push(", fault_reason = ")
                .push_bind(update.fault_reason.clone());
        }
        qb.push(" WHERE id = ")
            .push_bind(id.to_owned())
            .push(format!(" RETURNING {TWIN_COLUMNS}"));
        let row: Option<TwinRow> = qb.build_query_as().fetch_optional(&self.pool).await?;
        row.ok_or_else(|| StoreError::not_found("twin", id))?
            .try_into()
    }

    /// Sets a twin's state (and the fault reason that goes with it).
    pub async fn set_twin_state(
        &self,
        id: &str,
        state: TwinState,
        fault_reason: Option<&str>,
    ) -> Result<TwinRecord, StoreError> {
        self.update_twin(
            id,
            &TwinUpdate {
                state: Some(state),
                fault_reason: fault_reason.map(str::to_owned),
                ..TwinUpdate::default()
            },
        )
        .await
    }

    /// Deletes a twin. Its runs and their samples stay, still naming the
    /// twin (`RunRecord::twin_id`) and marked `twin_deleted`: each run
    /// carries the snapshot of its configuration, so it is still a
    /// complete record of what ran. A twin that is running, or
    /// has a run queued or running, is refused with `Conflict` — its
    /// stepper would otherwise keep writing for a twin that is gone.
    pub async fn delete_twin(&self, id: &str) -> Result<(), StoreError> {
        let mut tx = self.begin_write().await?;
        let state: Option<String> = sqlx::query_scalar("SELECT state FROM twins WHERE id = ?")
            .bind(id)
            .fetch_optional(&mut *tx)
            .await?;
        let Some(state) = state else {
            return Err(StoreError::not_found("twin", id));
        };
        if state == TwinState::Running.as_str() {
            return Err(StoreError::Conflict(format!("twin '{id}' is running")));
        }
        let live: Option<String> = sqlx::query_scalar(
            "SELECT id FROM runs WHERE twin_id = ? AND status IN ('queued', 'running') LIMIT 1",
        )
        .bind(id)
        .fetch_optional(&mut *tx)
        .await?;
        if let Some(run) = live {
            return Err(StoreError::Conflict(format!(
                "twin '{id}' has run '{run}' queued or running"
            )));
        }
        sqlx::query("DELETE FROM twins WHERE id = ?")
            .bind(id)
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        Ok(())
    }
}

/// The writer's `twin_state`: state and reason together, `NotFound` for
/// an unknown twin.
pub(crate) async fn set_twin_state_in(
    conn: &mut SqliteConnection,
    id: &str,
    state: TwinState,
    fault_reason: Option<&str>,
    now: i64,
) -> Result<(), StoreError> {
    check_twin_fault(state, fault_reason)?;
    let done =
        sqlx::query("UPDATE twins SET state = ?, fault_reason = ?, updated_at = ? WHERE id = ?")
            .bind(state.as_str())
            .bind(fault_reason)
            .bind(now)
            .bind(id)
            .execute(&mut *conn)
            .await?;
    if done.rows_affected() == 0 {
        return Err(StoreError::not_found("twin", id));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::testing::{new_run, new_twin, TempDb};
    use super::super::{RunFilter, RunRecord, RunStatus, MAX_PAGE};
    use super::*;

    #[tokio::test]
    async fn twin_crud() {
        let db = TempDb::new("twin-crud");
        let store = Store::open(db.path()).await.unwrap();
        let t = store.insert_twin(&new_twin("c1", "mv-a")).await.unwrap();
        assert_eq!(t.state, TwinState::Idle);
        assert_eq!(t.fault_reason, None);
        assert_eq!(t.created_at_ms, t.updated_at_ms);
        assert_eq!(store.get_twin("c1").await.unwrap(), t);

        // Same id again: conflict, nothing changed.
        let err = store
            .insert_twin(&new_twin("c1", "mv-b"))
            .await
            .unwrap_err();
        assert!(matches!(err, StoreError::Conflict(_)), "{err}");
        assert_eq!(store.get_twin("c1").await.unwrap().vessel, "mv-a");

        // Spec kept byte for byte (not re-serialised).
        let spec = r#"{ "z": 1,  "a": [1.50, 2] }"#;
        let u = store
            .update_twin(
                "c1",
                &TwinUpdate {
                    spec_json: Some(spec.into()),
                    name: Some("Crane one".into()),
                    ..Default::default()
                },
            )
            .await
            .unwrap();
        assert_eq!(u.spec_json, spec);
        assert_eq!(u.name, "Crane one");
        assert_eq!(u.vessel, "mv-a");
        assert!(u.updated_at_ms >= t.updated_at_ms);

        let f = store
            .set_twin_state("c1", TwinState::Faulted, Some("feed stale for 2.0 s"))
            .await
            .unwrap();
        assert_eq!(f.state, TwinState::Faulted);
        assert_eq!(f.fault_reason.as_deref(), Some("feed stale for 2.0 s"));
        let i = store
            .set_twin_state("c1", TwinState::Idle, None)
            .await
            .unwrap();
        assert_eq!(i.fault_reason, None, "a state change clears the reason");

        store.delete_twin("c1").await.unwrap();
        assert!(matches!(
            store.get_twin("c1").await.unwrap_err(),
            StoreError::NotFound { what: "twin", .. }
        ));
        assert!(matches!(
            store.delete_twin("c1").await.unwrap_err(),
            StoreError::NotFound { .. }
        ));
        assert!(matches!(
            store
                .update_twin("c1", &TwinUpdate::default())
                .await
                .unwrap_err(),
            StoreError::NotFound { .. }
        ));
    }

    /// A second connection (another process, as far as SQLite can tell)
    /// holds the write lock past the busy timeout: the update fails as
    /// busy, the twin is as it was, and the same update succeeds once the
    /// lock is gone.
    #[tokio::test]
    async fn a_write_locked_out_by_another_connection_is_busy_and_changes_nothing() {
        let db = TempDb::new("twin-busy");
        let store = Store::open(db.path()).await.unwrap();
        store.insert_twin(&new_twin("c1", "mv-a")).await.unwrap();
        let before = store.get_twin("c1").await.unwrap();
        let mut other = super::super::testing::hold_write_lock(db.path()).await;
        let renamed = TwinUpdate {
            name: Some("renamed".into()),
            ..Default::default()
        };
        let err = store.update_twin("c1", &renamed).await.unwrap_err();
        assert!(err.is_busy(), "{err}");
        // Reads go on beside the lock (WAL).
        assert_eq!(store.get_twin("c1").await.unwrap(), before);
        sqlx::query("ROLLBACK").execute(&mut other).await.unwrap();
        let after = store.update_twin("c1", &renamed).await.unwrap();
        assert_eq!(after.name, "renamed");
        // Other failures are not busy.
        assert!(!store
            .update_twin("missing", &renamed)
            .await
            .unwrap_err()
            .is_busy());
    }

    #[tokio::test]
    async fn bad_twin_input_is_refused_and_changes_nothing() {
        let db = TempDb::new("twin-bad");
        let store = Store::open(db.path()).await.unwrap();
        store.insert_twin(&new_twin("ok", "mv-a")).await.unwrap();
        let cases: Vec<(NewTwin, &str)> = vec![
            (
                NewTwin {
                    id: "a/b".into(),
                    ..new_twin("x", "v")
                },
                "id",
            ),
            (
                NewTwin {
                    id: "".into(),
                    ..new_twin("x", "v")
                },
                "id",
            ),
            (
                NewTwin {
                    vessel: "mv a".into(),
                    ..new_twin("x", "v")
                },
                "vessel",
            ),
            (
                NewTwin {
                    name: "  ".into(),
                    ..new_twin("x", "v")
                },
                "name",
            ),
            (
                NewTwin {
                    spec_json: "{not json".into(),
                    ..new_twin("x", "v")
                },
                "spec_json",
            ),
        ];
        for (twin, field) in cases {
            match store.insert_twin(&twin).await {
                Err(StoreError::Invalid { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{field}: {other:?}"),
            }
        }
        let bad_updates: Vec<(TwinUpdate, &str)> = vec![
            (
                TwinUpdate {
                    state: Some(TwinState::Faulted),
                    ..Default::default()
                },
                "fault_reason",
            ),
            (
                TwinUpdate {
                    state: Some(TwinState::Idle),
                    fault_reason: Some("x".into()),
                    ..Default::default()
                },
                "fault_reason",
            ),
            (
                TwinUpdate {
                    fault_reason: Some("x".into()),
                    ..Default::default()
                },
                "fault_reason",
            ),
            (
                TwinUpdate {
                    spec_json: Some("[".into()),
                    ..Default::default()
                },
                "spec_json",
            ),
        ];
        for (u, field) in bad_updates {
            match store.update_twin("ok", &u).await {
                Err(StoreError::Invalid { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{field}: {other:?}"),
            }
        }
        let (all, total) = store.list_twins(&TwinFilter::default()).await.unwrap();
        assert_eq!(total, 1);
        assert_eq!(all[0].state, TwinState::Idle);
        let err = store
            .list_twins(&TwinFilter {
                limit: MAX_PAGE + 1,
                ..Default::default()
            })
            .await
            .unwrap_err();
        assert!(matches!(err, StoreError::Invalid { field: "limit", .. }));
        let err = store
            .list_twins(&TwinFilter {
                offset: u64::MAX,
                ..Default::default()
            })
            .await
            .unwrap_err();
        assert!(matches!(
            err,
            StoreError::Invalid {
                field: "offset",
                ..
            }
        ));
    }

    #[tokio::test]
    async fn list_twins_filters_and_pages() {
        let db = TempDb::new("twin-list");
        let store = Store::open(db.path()).await.unwrap();
        // 7 twins on mv-a, 5 on mv-b; every third is faulted.
        for i in 0..12 {
            let vessel = if i < 7 { "mv-a" } else { "mv-b" };
            let id = format!("t{i:02}");
            store.insert_twin(&new_twin(&id, vessel)).await.unwrap();
            if i % 3 == 0 {
                store
                    .set_twin_state(&id, TwinState::Faulted, Some("test"))
                    .await
                    .unwrap();
            }
        }
        let ids = |v: &[TwinRecord]| v.iter().map(|t| t.id.clone()).collect::<Vec<_>>();

        let (page, total) = store
            .list_twins(&TwinFilter {
                limit: 5,
                offset: 0,
                ..Default::default()
            })
            .await
            .unwrap();
        assert_eq!(total, 12);
        assert_eq!(ids(&page), ["t00", "t01", "t02", "t03", "t04"]);
        let (page, total) = store
            .list_twins(&TwinFilter {
                limit: 5,
                offset: 10,
                ..Default::default()
            })
            .await
            .unwrap();
        assert_eq!(total, 12);
        assert_eq!(ids(&page), ["t10", "t11"]);

        let (page, total) = store
            .list_twins(&TwinFilter {
                vessel: Some("mv-a".into()),
                limit: 3,
                offset: 3,
                ..Default::default()
            })
            .await
            .unwrap();
        assert_eq!(total, 7);
        assert_eq!(ids(&page), ["t03", "t04", "t05"]);

        let (page, total) = store
            .list_twins(&TwinFilter {
                vessel: Some("mv-b".into()),
                state: Some(TwinState::Faulted),
                ..Default::default()
            })
            .await
            .unwrap();
        assert_eq!(total, 1);
        assert_eq!(ids(&page), ["t09"]);
        let (page, total) = store
            .list_twins(&TwinFilter {
                state: Some(TwinState::Faulted),
                ..Default::default()
            })
            .await
            .unwrap();
        assert_eq!(total, 4);
        assert_eq!(ids(&page), ["t00", "t03", "t06", "t09"]);

        let (page, total) = store
            .list_twins(&TwinFilter {
                vessel: Some("nowhere".into()),
                ..Default::default()
            })
            .await
            .unwrap();
        assert_eq!((page.len(), total), (0, 0));
    }

    #[tokio::test]
    async fn deleting_a_twin_keeps_its_runs_but_not_while_busy() {
        let db = TempDb::new("twin-delete");
        let store = Store::open(db.path()).await.unwrap();
        store.insert_twin(&new_twin("c1", "mv-a")).await.unwrap();
        store
            .insert_run(&new_run("r1", Some("c1"), 3, RunStatus::Running))
            .await
            .unwrap();
        let err = store.delete_twin("c1").await.unwrap_err();
        assert!(
            matches!(err, StoreError::Conflict(ref m) if m.contains("r1")),
            "{err}"
        );
        store
            .update_run_status("r1", RunStatus::Finished, None)
            .await
            .unwrap();
        store
            .set_twin_state("c1", TwinState::Running, None)
            .await
            .unwrap();
        assert!(matches!(
            store.delete_twin("c1").await.unwrap_err(),
            StoreError::Conflict(_)
        ));
        store
            .set_twin_state("c1", TwinState::Idle, None)
            .await
            .unwrap();
        assert!(!store.get_run("r1").await.unwrap().twin_deleted);
        store.delete_twin("c1").await.unwrap();
        let run = store.get_run("r1").await.unwrap();
        // The run still names its twin, and says the twin is gone.
        assert_eq!(run.twin_id.as_deref(), Some("c1"));
        assert!(run.twin_deleted);
        assert_eq!(run.config_json, r#"{"scenario":"test"}"#);
        let ran_on = RunFilter {
            ran_on_twin_id: Some("c1".into()),
            ..Default::default()
        };
        let of_twin = RunFilter {
            twin_id: Some("c1".into()),
            ..Default::default()
        };
        let ids = |page: Vec<RunRecord>| -> Vec<(String, bool)> {
            page.into_iter().map(|r| (r.id, r.twin_deleted)).collect()
        };
        let (page, total) = store.list_runs(&ran_on).await.unwrap();
        assert_eq!((ids(page), total), (vec![("r1".to_owned(), true)], 1));
        assert_eq!(store.list_runs(&of_twin).await.unwrap().1, 0);
        // A twin created later under the id is another twin: its own runs
        // are its runs, and the id finds both.
        store.insert_twin(&new_twin("c1", "mv-b")).await.unwrap();
        store
            .insert_run(&new_run("r2", Some("c1"), 4, RunStatus::Running))
            .await
            .unwrap();
        let (page, _) = store.list_runs(&of_twin).await.unwrap();
        assert_eq!(ids(page), [("r2".to_owned(), false)]);
        let (page, _) = store.list_runs(&ran_on).await.unwrap();
        assert_eq!(
            ids(page),
            [("r2".to_owned(), false), ("r1".to_owned(), true)]
        );
        // A simulation has no twin, and none was deleted.
        store
            .insert_run(&new_run("s1", None, 5, RunStatus::Running))
            .await
            .unwrap();
        let sim = store.get_run("s1").await.unwrap();
        assert_eq!((sim.twin_id, sim.twin_deleted), (None, false));
    }
}
