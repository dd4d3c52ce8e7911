//! Test helpers: a real SQLite file in a fresh directory under the system
//! temp dir, removed when the test ends (pass or fail).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::{NewRun, NewTwin, RunKind, RunStatus};

pub struct TempDb {
    dir: PathBuf,
    file: PathBuf,
}

impl TempDb {
    /// A path to a database file that does not exist yet, unique to this
    /// process, test name and call.
    pub fn new(name: &str) -> TempDb {
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.subsec_nanos())
            .unwrap_or(0);
        let dir = std::env::temp_dir().join(format!(
            "cranetwin-store-{}-{name}-{n}-{nanos}",
            std::process::id()
        ));
        std::fs::create_dir_all(&dir).expect("create temp dir");
        let file = dir.join("store.db");
        TempDb { dir, file }
    }

    pub fn path(&self) -> &Path {
        &self.file
    }
}

impl Drop for TempDb {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

pub fn new_twin(id: &str, vessel: &str) -> NewTwin {
    NewTwin {
        id: id.to_owned(),
        name: format!("crane {id}"),
        vessel: vessel.to_owned(),
        spec_json: r#"{"model":{"kind":"boom_3d"}}"#.to_owned(),
    }
}

pub fn columns(width: usize) -> Vec<String> {
    std::iter::once("t_s".to_owned())
        .chain((1..width).map(|i| format!("c{i}")))
        .collect()
}

pub fn new_run(id: &str, twin_id: Option<&str>, width: usize, status: RunStatus) -> NewRun {
    NewRun {
        id: id.to_owned(),
        twin_id: twin_id.map(str::to_owned),
        kind: if twin_id.is_some() {
            RunKind::Transfer
        } else {
            RunKind::Simulation
        },
        config_json: r#"{"scenario":"test"}"#.to_owned(),
        seed: 42,
        columns: columns(width),
        status,
    }
}

/// Rows `i0..i0+n` of a synthetic trajectory at 20 Hz: `t = i / 20`, and
/// column `c` of row `i` is `i * 1000 + c`, so any value names its row and
/// column.
pub fn rows(i0: usize, n: usize, width: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(n * width);
    for i in i0..i0 + n {
        out.push(i as f64 / 20.0);
        for c in 1..width {
            out.push((i * 1000 + c) as f64);
        }
    }
    out
}

/// A second connection to the database at `path` (another process, as far
/// as SQLite can tell) holding its write lock until it rolls back or is
/// dropped.
pub async fn hold_write_lock(path: &Path) -> sqlx::SqliteConnection {
    use sqlx::Connection;
    let mut other = sqlx::SqliteConnection::connect(&format!("sqlite://{}", path.display()))
        .await
        .expect("a second connection");
    sqlx::query("BEGIN IMMEDIATE")
        .execute(&mut other)
        .await
        .expect("the write lock");
    other
}
