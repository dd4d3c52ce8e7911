//! The store: twins, runs and their samples in SQLite (sqlx), laid out so
//! that PostgreSQL can replace SQLite when one machine is outgrown.
//!
//! - [`Store`] is the database: a small connection pool, cheap to clone.
//!   Request handlers call its async methods directly (create a twin, read
//!   a run, fetch a trajectory).
//! - [`Writer`] is the one task that owns the stepping path's writes:
//!   samples, run start/finish and twin states, batched into one
//!   transaction at most every 250 ms. Stepping threads talk to it through
//!   a [`WriterHandle`] whose methods never block.
//! - The schema is `migrations/` at the repository root, embedded in the
//!   binary and applied by [`Store::open`].
//!
//! Concurrency: WAL mode lets readers (trajectory fetches) run beside the
//! one writer. Every multi-statement write takes the write lock up front
//! (`BEGIN IMMEDIATE`), so two writers wait for each other (busy timeout)
//! instead of failing on a lock upgrade. State changes of a run that is
//! being recorded should go through the writer (`run_finished`), so that
//! they are ordered after its samples; a run ended directly through the
//! `Store` simply takes no more samples.
//!
//! Decisions, and why:
//! - Times are `BIGINT` Unix milliseconds (UTC), not RFC 3339 text: the
//!   same type on SQLite and PostgreSQL, ordering and arithmetic without
//!   date functions (which differ between the two), no parsing.
//!   [`rfc3339_utc`] formats them for the API.
//! - Deleting a twin keeps its runs (and samples), still naming the twin
//!   (`ran_on_twin_id`; the foreign key `twin_id` goes NULL, which marks
//!   them `twin_deleted`): each run holds the snapshot of its
//!   configuration, so it remains a complete record, found by twin id. A twin that is running or has a queued or running
//!   run cannot be deleted (`Conflict`).
//! - Samples are stored in chunks of rows, see `samples.rs` for the layout
//!   and the figures behind it.
//! - sqlx's `migrate!` embeds the files it saw at compile time: after
//!   adding a migration, make sure the crate rebuilds (a `build.rs` with
//!   `cargo:rerun-if-changed=../../migrations` does it for good).

mod error;
mod feed_inputs;
mod records;
mod runs;
mod samples;
mod trajectory;
mod twins;
mod writer;

pub mod bench;

#[cfg(test)]
mod testing;

use std::path::Path;
use std::time::Duration;

use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePoolOptions, SqliteSynchronous};
use sqlx::{Sqlite, SqlitePool, Transaction};

pub use error::StoreError;
pub use feed_inputs::FEED_INPUT_WIDTH;
pub use records::{
    now_ms, rfc3339_utc, NewRun, NewTwin, RunFilter, RunFinish, RunKind, RunRecord, RunStatus,
    TwinFilter, TwinRecord, TwinState, TwinUpdate, MAX_NAME_LEN, MAX_PAGE,
};
pub use runs::INTERRUPTED_REASON;
pub use trajectory::{Trajectory, TrajectoryPlan, TrajectoryQuery};
pub use writer::{Writer, WriterHandle, WriterStats, COMMIT_INTERVAL, HOLD_WHILE_BUSY};

/// The migrations in `migrations/` at the repository root, compiled in.
/// sqlx records each applied version with its checksum: an applied
/// migration must never be edited, only followed by a new one.
static MIGRATOR: sqlx::migrate::Migrator = sqlx::migrate!("../../migrations");

/// Connections in the pool. SQLite has one writer at a time; the others
/// serve concurrent reads (trajectory fetches, listings). Four is plenty on
/// a two-core machine and bounds the memory of per-connection page caches.
const MAX_CONNECTIONS: u32 = 4;

/// How long a statement waits for another connection's write lock before
/// failing with "database is locked". The writer's commits take
/// milliseconds; five seconds only runs out if something is wrong.
const BUSY_TIMEOUT: Duration = Duration::from_secs(5);

/// The database. Clone it freely: clones share one pool.
#[derive(Clone, Debug)]
pub struct Store {
    pool: SqlitePool,
}

impl Store {
    /// Opens (creating if missing) the SQLite file at `path` and applies the
    /// pending migrations; opening an up-to-date file changes nothing.
    ///
    /// Connection settings, set on every pooled connection:
    /// - `journal_mode=WAL`: readers do not block the writer nor it them,
    ///   and a commit appends to the log instead of rewriting pages;
    /// - `synchronous=NORMAL`: in WAL mode a power cut may lose the last
    ///   commits but never corrupts the file; the writer's 250 ms batching
    ///   already bounds what a crash may lose, and FULL would add an fsync
    ///   per commit;
    /// - `foreign_keys=ON`: SQLite leaves them off by default; the schema
    ///   relies on them (samples cascade with their run, runs outlive
    ///   their twin);
    /// - a busy timeout (see [`BUSY_TIMEOUT`]).
    pub async fn open(path: &Path) -> Result<Store, StoreError> {
        let options = SqliteConnectOptions::new()
            .filename(path)
            .create_if_missing(true)
            .journal_mode(SqliteJournalMode::Wal)
            .synchronous(SqliteSynchronous::Normal)
            .foreign_keys(true)
            .busy_timeout(BUSY_TIMEOUT);
        let pool = SqlitePoolOptions::new()
            .max_connections(MAX_CONNECTIONS)
            .connect_with(options)
            .await?;
        MIGRATOR.run(&pool).await?;
        Ok(Store { pool })
    }

    /// Whether the database answers (`/readyz`).
    pub async fn ping(&self) -> Result<(), StoreError> {
        sqlx::query("SELECT 1").execute(&self.pool).await?;
        Ok(())
    }

    /// The pool, for health checks (`/readyz`) and tests.
    pub fn pool(&self) -> &SqlitePool {
        &self.pool
    }

    /// Closes every connection (waiting for the ones in use). Later calls
    /// on any clone fail with a pool-closed database error.
    pub async fn close(&self) {
        self.pool.close().await;
    }

    /// A transaction that holds the write lock from its first statement.
    /// SQLite's plain `BEGIN` defers the lock to the first write; if another
    /// connection commits in between, the upgrade fails at once with
    /// SQLITE_BUSY instead of waiting. (On PostgreSQL this is plain `BEGIN`.)
    pub(crate) async fn begin_write(&self) -> Result<Transaction<'static, Sqlite>, StoreError> {
        Ok(self.pool.begin_with("BEGIN IMMEDIATE").await?)
    }
}

/// A fresh random id (UUID v4, hyphenated): unique across nodes without
/// coordination, and a valid Zenoh key chunk.
pub fn new_id() -> String {
    uuid::Uuid::new_v4().to_string()
}

#[cfg(test)]
mod tests {
    use super::testing::TempDb;
    use super::*;

    #[tokio::test]
    async fn migrations_apply_on_a_fresh_file_and_reopen_is_idempotent() {
        let db = TempDb::new("reopen");
        assert!(!db.path().exists());
        let store = Store::open(db.path()).await.unwrap();
        assert!(db.path().exists());
        let tables: Vec<String> = sqlx::query_scalar(
            "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE '\\_%' ESCAPE '\\' ORDER BY name",
        )
        .fetch_all(store.pool())
        .await
        .unwrap();
        assert_eq!(
            tables,
            ["feed_input_chunks", "runs", "sample_chunks", "twins"]
        );
        let applied: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM _sqlx_migrations")
            .fetch_one(store.pool())
            .await
            .unwrap();
        assert_eq!(applied as usize, MIGRATOR.iter().count());

        store
            .insert_twin(&testing::new_twin("t1", "mv-a"))
            .await
            .unwrap();
        store.close().await;

        // Re-open: nothing re-applied, data still there.
        let store = Store::open(db.path()).await.unwrap();
        let again: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM _sqlx_migrations")
            .fetch_one(store.pool())
            .await
            .unwrap();
        assert_eq!(again, applied);
        assert_eq!(store.get_twin("t1").await.unwrap().vessel, "mv-a");
    }

    /// A file of version 2 (before runs kept their twin's id): the upgrade
    /// gives each run the id of its twin, and a run whose twin was deleted
    /// before it stays without one, marked so.
    #[tokio::test]
    async fn upgrading_from_version_2_names_the_twin_of_each_run() {
        let db = TempDb::new("upgrade-v2");
        let v2 = db.path().with_file_name("migrations-v2");
        std::fs::create_dir_all(&v2).unwrap();
        let all = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../migrations");
        for f in ["0001_twins_runs_samples.sql", "0002_feed_inputs.sql"] {
            std::fs::copy(all.join(f), v2.join(f)).unwrap();
        }
        let options = SqliteConnectOptions::new()
            .filename(db.path())
            .create_if_missing(true)
            .foreign_keys(true);
        let pool = SqlitePoolOptions::new()
            .connect_with(options)
            .await
            .unwrap();
        sqlx::migrate::Migrator::new(v2.as_path())
            .await
            .unwrap()
            .run(&pool)
            .await
            .unwrap();
        sqlx::raw_sql(
            "INSERT INTO twins (id, name, vessel, spec_json, state, created_at, updated_at) \
             VALUES ('c1', 'one', 'mv', '{}', 'idle', 1, 1), ('c2', 'two', 'mv', '{}', 'idle', 1, 1); \
             INSERT INTO runs (id, twin_id, kind, config_json, seed, columns_json, status, created_at) \
             VALUES ('r1', 'c1', 'transfer', '{}', 0, '[\"t_s\"]', 'finished', 2), \
                    ('r2', 'c2', 'transfer', '{}', 0, '[\"t_s\"]', 'finished', 3); \
             DELETE FROM twins WHERE id = 'c2';",
        )
        .execute(&pool)
        .await
        .unwrap();
        pool.close().await;

        let store = Store::open(db.path()).await.unwrap();
        let twin_of = |r: RunRecord| (r.twin_id, r.twin_deleted);
        let r1 = store.get_run("r1").await.unwrap();
        assert_eq!(twin_of(r1), (Some("c1".to_owned()), false));
        let r2 = store.get_run("r2").await.unwrap();
        assert_eq!(twin_of(r2), (None, true));
        store.delete_twin("c1").await.unwrap();
        let r1 = store.get_run("r1").await.unwrap();
        assert_eq!(twin_of(r1), (Some("c1".to_owned()), true));
    }

    #[tokio::test]
    async fn connections_use_wal_normal_sync_and_foreign_keys() {
        let db = TempDb::new("pragmas");
        let store = Store::open(db.path()).await.unwrap();
        // Ask several pooled connections, not just the first one.
        let mut conns = Vec::new();
        for _ in 0..3 {
            conns.push(store.pool().acquire().await.unwrap());
        }
        for conn in &mut conns {
            let mode: String = sqlx::query_scalar("PRAGMA journal_mode")
                .fetch_one(&mut **conn)
                .await
                .unwrap();
            assert_eq!(mode, "wal");
            let sync: i64 = sqlx::query_scalar("PRAGMA synchronous")
                .fetch_one(&mut **conn)
                .await
                .unwrap();
            assert_eq!(sync, 1, "NORMAL");
            let fk: i64 = sqlx::query_scalar("PRAGMA foreign_keys")
                .fetch_one(&mut **conn)
                .await
                .unwrap();
            assert_eq!(fk, 1);
        }
    }

    #[tokio::test]
    async fn open_fails_cleanly_on_a_file_that_is_not_a_database() {
        let db = TempDb::new("garbage");
        std::fs::write(
            db.path(),
            b"this is not sqlite, just some text that is long enough",
        )
        .unwrap();
        let err = Store::open(db.path()).await.unwrap_err();
        assert!(
            matches!(err, StoreError::Database(_) | StoreError::Migrate(_)),
            "{err}"
        );
    }

    #[test]
    fn new_ids_are_key_chunks() {
        let id = new_id();
        assert!(cranetwin_api::bus::is_key_chunk(&id), "{id}");
        assert_ne!(id, new_id());
    }
}
