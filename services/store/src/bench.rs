//! The store's benchmarks. The fetch benchmark: record a long run in the writer's chunk
//! layout, then time a decimated fetch, a full fetch and the full CSV.
//! Figures are printed, never asserted (timings belong in
//! `BENCHMARKS.md`). Call [`trajectory_bench`] from a bench command, or
//! run the ignored test:
//!
//! ```sh
//! cargo test -p cranetwin store::bench -- --ignored --nocapture
//! ```
//!
//! [`writer_bench`] times the writer's commits under many twins.

use std::path::Path;
use std::time::Instant;

use serde::Serialize;

use super::samples::{append_rows, compact_tail, load_cursor};
use super::{NewRun, RunKind, RunStatus, Store, StoreError, TrajectoryQuery};

/// What to record: the issue's target is one hour at 20 Hz (72,000 rows)
/// of about 30 channels, 5 rows per commit (what the writer commits every
/// 250 ms for one twin at 20 Hz).
#[derive(Debug, Clone, Copy)]
pub struct BenchConfig {
    pub rows: usize,
    pub width: usize,
    pub rows_per_commit: usize,
    pub max_points: usize,
    /// End the run (compacting its tail), or fetch it while still live.
    pub finish: bool,
    /// Each fetch is timed this many times; the median is reported.
    pub repeats: usize,
}

impl Default for BenchConfig {
    fn default() -> Self {
        BenchConfig {
            rows: 72_000,
            width: 30,
            rows_per_commit: 5,
            max_points: 2000,
            finish: true,
            repeats: 5,
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    pub rows: usize,
    pub width: usize,
    pub rows_per_commit: usize,
    pub finished: bool,
    /// Chunk rows the run ended up in.
    pub chunks: usize,
    /// Writing every chunk in one transaction, s.
    pub write_s: f64,
    /// The values recorded, bytes (`rows × width × 8`).
    pub raw_bytes: u64,
    /// The database file after a WAL checkpoint, bytes.
    pub file_bytes: u64,
    pub decimated_points: usize,
    /// Median time of `trajectory(max_points)`, s.
    pub decimated_fetch_s: f64,
    /// Median time of the full `trajectory`, s.
    pub full_fetch_s: f64,
    /// Median time of the full `trajectory` plus writing it as CSV, s.
    pub full_csv_s: f64,
    pub csv_bytes: usize,
}

/// Runs the benchmark on a new database at `db_path` (which must not
/// exist; the caller removes it afterwards).
pub async fn trajectory_bench(
    db_path: &Path,
    config: BenchConfig,
) -> Result<BenchReport, StoreError> {
    let BenchConfig {
        rows,
        width,
        rows_per_commit,
        max_points,
        finish,
        repeats,
    } = config;
    if width == 0 || rows_per_commit == 0 || repeats == 0 {
        return Err(StoreError::invalid(
            "config",
            "width, rows_per_commit and repeats must be positive",
        ));
    }
    let store = Store::open(db_path).await?;
    let columns: Vec<String> = std::iter::once("t_s".to_owned())
        .chain((1..width).map(|c| format!("ch{c}")))
        .collect();
    store
        .insert_run(&NewRun {
            id: "bench".into(),
            twin_id: None,
            kind: RunKind::Simulation,
            config_json: "{}".into(),
            seed: 0,
            columns,
            status: RunStatus::Running,
        })
        .await?;

    // Smooth signals (what a crane records), t at 20 Hz, appended as the
    // writer does: `rows_per_commit` rows per commit, then the run's end
    // (which compacts its tail). One transaction: the layout is the
    // writer's, the per-commit cost is not measured here.
    let mut cursor = {
        let mut conn = store.pool().acquire().await?;
        load_cursor(&mut conn, "bench")
            .await?
            .ok_or_else(|| StoreError::not_found("run", "bench"))?
    };
    let mut batch = Vec::with_capacity(rows_per_commit * width);
    let started = Instant::now();
    let mut tx = store.begin_write().await?;
    let mut i = 0usize;
    while i < rows {
        batch.clear();
        for r in i..(i + rows_per_commit).min(rows) {
            let t = r as f64 / 20.0;
            batch.push(t);
            for c in 1..width {
                batch.push((t * 0.1 * c as f64).sin() * c as f64);
            }
        }
        if !append_rows(&mut tx, "bench", &mut cursor, &batch).await? {
            return Err(StoreError::Conflict("the bench run is not running".into()));
        }
        i += rows_per_commit;
    }
    if finish {
        compact_tail(&mut tx, "bench", &mut cursor).await?;
    }
    tx.commit().await?;
    let write_s = started.elapsed().as_secs_f64();
    sqlx::query("PRAGMA wal_checkpoint(TRUNCATE)")
        .execute(store.pool())
        .await?;
    let file_bytes = std::fs::metadata(db_path).map(|m| m.len()).unwrap_or(0);
    let chunks: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM sample_chunks")
        .fetch_one(store.pool())
        .await?;

    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let mut decimated = Vec::new();
    let mut decimated_points = 0;
    for _ in 0..repeats {
        let t0 = Instant::now();
        let d = store
            .trajectory("bench", TrajectoryQuery::all().max_points(max_points))
            .await?;
        decimated.push(t0.elapsed().as_secs_f64());
        decimated_points = d.len();
    }
    let mut full = Vec::new();
    let mut full_csv = Vec::new();
    let mut csv_bytes = 0;
    for _ in 0..repeats {
        let t0 = Instant::now();
        let t = store.trajectory("bench", TrajectoryQuery::all()).await?;
        full.push(t0.elapsed().as_secs_f64());
        let mut csv = Vec::new();
        t.write_csv(&mut csv)
            .map_err(|e| StoreError::invalid("csv", e.to_string()))?;
        full_csv.push(t0.elapsed().as_secs_f64());
        csv_bytes = csv.len();
    }
    store.close().await;
    Ok(BenchReport {
        rows,
        width,
        rows_per_commit,
        finished: finish,
        chunks: usize::try_from(chunks).unwrap_or(0),
        write_s,
        raw_bytes: (rows * width * 8) as u64,
        file_bytes,
        decimated_points,
        decimated_fetch_s: median(decimated),
        full_fetch_s: median(full),
        full_csv_s: median(full_csv),
        csv_bytes,
    })
}

/// The writer under many twins: `runs` running runs each append
/// `rows_per_commit` rows, then a flush commits them all; `commits` times.
#[derive(Debug, Clone, Copy)]
pub struct WriterBenchConfig {
    pub runs: usize,
    pub width: usize,
    pub rows_per_commit: usize,
    pub commits: usize,
}

impl Default for WriterBenchConfig {
    /// The capacity target: 500 twins at 20 Hz, 250 ms per commit.
    fn default() -> Self {
        WriterBenchConfig {
            runs: 500,
            width: 30,
            rows_per_commit: 5,
            commits: 20,
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct WriterBenchReport {
    pub runs: usize,
    pub width: usize,
    pub rows_per_commit: usize,
    pub commits: u64,
    pub rows_written: u64,
    /// Mean duration of one batch commit, s (the store latency figure).
    pub mean_commit_s: f64,
    /// Share of one core the writer's commits take at one commit per
    /// `COMMIT_INTERVAL`: `mean_commit_s / 0.25`.
    pub busy_fraction: f64,
}

pub async fn writer_bench(
    db_path: &Path,
    config: WriterBenchConfig,
) -> Result<WriterBenchReport, StoreError> {
    let WriterBenchConfig {
        runs,
        width,
        rows_per_commit,
        commits,
    } = config;
    let store = Store::open(db_path).await?;
    let writer = super::Writer::spawn(store.clone());
    let columns: Vec<String> = std::iter::once("t_s".to_owned())
        .chain((1..width).map(|c| format!("ch{c}")))
        .collect();
    let ids: Vec<String> = (0..runs).map(|i| format!("run-{i}")).collect();
    for id in &ids {
        writer.run_started(NewRun {
            id: id.clone(),
            twin_id: None,
            kind: RunKind::Simulation,
            config_json: "{}".into(),
            seed: 0,
            columns: columns.clone(),
            status: RunStatus::Running,
        })?;
    }
    writer.flush().await?;
    let before = writer.stats();
    for k in 0..commits {
        for id in &ids {
            let mut rows = Vec::with_capacity(rows_per_commit * width);
            for r in 0..rows_per_commit {
                let t = (k * rows_per_commit + r) as f64 / 20.0;
                rows.push(t);
                rows.extend((1..width).map(|c| (t * c as f64).sin()));
            }
            writer.append_samples(id, rows)?;
        }
        writer.flush().await?;
    }
    let after = writer.stats();
    writer.shutdown().await?;
    store.close().await;
    let n = after.commits - before.commits;
    let mean = (after.total_commit_s - before.total_commit_s) / n.max(1) as f64;
    Ok(WriterBenchReport {
        runs,
        width,
        rows_per_commit,
        commits: n,
        rows_written: after.rows_written - before.rows_written,
        mean_commit_s: mean,
        busy_fraction: mean / super::COMMIT_INTERVAL.as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::super::testing::TempDb;
    use super::*;

    /// Prints the figures for the issue's target: a one-hour run fetched
    /// while live (its tail not yet compacted) and after it ended; then
    /// the same recorded faster than real time (big commits). Ignored: it
    /// is a benchmark.
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    #[ignore = "benchmark; run with --ignored --nocapture"]
    async fn trajectory_fetch_benchmark() {
        for (rows_per_commit, finish) in [(5, false), (5, true), (5000, true)] {
            let db = TempDb::new("bench");
            let config = BenchConfig {
                rows_per_commit,
                finish,
                ..BenchConfig::default()
            };
            let report = trajectory_bench(db.path(), config).await.unwrap();
            println!("{}", serde_json::to_string_pretty(&report).unwrap());
        }
    }

    /// Prints the writer's commit time for 500 twins at 20 Hz. Ignored: it
    /// is a benchmark.
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    #[ignore = "benchmark; run with --ignored --nocapture"]
    async fn writer_commit_benchmark() {
        let db = TempDb::new("bench-writer");
        let report = writer_bench(db.path(), WriterBenchConfig::default())
            .await
            .unwrap();
        println!("{}", serde_json::to_string_pretty(&report).unwrap());
    }

    #[tokio::test]
    async fn small_benchmark_runs() {
        let db = TempDb::new("bench-small");
        let config = BenchConfig {
            rows: 2500,
            width: 4,
            rows_per_commit: 5,
            max_points: 50,
            finish: true,
            repeats: 1,
        };
        let r = trajectory_bench(db.path(), config).await.unwrap();
        // 2 full chunks of 1024 rows and the compacted tail of 452.
        assert_eq!(r.chunks, 3);
        // k = ceil(2499 / 49) = 51: rows 0, 51, ..., 2448, then 2499.
        assert_eq!(r.decimated_points, 50);
        assert!(r.csv_bytes > 0 && r.file_bytes > 0);
    }
}
