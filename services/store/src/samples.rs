//! How a run's samples are laid out, and the chunk I/O of the writer.
//!
//! A run records rows of `width` f64 (`t_s` first) at about 20 Hz for up
//! to hours: a one-hour run is 72,000 rows; at 30 channels, 17 MB of
//! values. One SQL row per sample would cost a B-tree entry, a key and
//! per-value headers for every 240 bytes of data, and a full fetch would
//! decode 72,000 rows; one blob per run would be rewritten on every
//! commit. So samples are stored in **chunks** (`sample_chunks`):
//!
//! - `data` is `row_count` rows, row-major, each f64 little-endian:
//!   decoding is a `from_le_bytes` per value, there is no per-value
//!   overhead, and the bytes are exactly what was recorded (NaN payloads
//!   too);
//! - `(run_id, seq)` is the key and gives recording order; `t_first_s` /
//!   `t_last_s` bound the chunk in time, and the index on `(run_id,
//!   t_last_s, t_first_s)` finds the chunks overlapping a time window
//!   without reading any blob.
//!
//! Chunk size is a trade between durability and reads. The writer must
//! commit every 250 ms (a crash may lose at most about a second), which at
//! 20 Hz is ~5 rows per run per commit; but fetches cost about 5 µs per
//! chunk row read, so a one-hour run in 14,400 such chunks takes ~70 ms to
//! fetch even decimated (the target is 50 ms), and their keys and index
//! entries add ~19 % to the file. Measured with `store::bench`:
//!
//! | rows per chunk | chunks (1 h, 20 Hz) | decimated fetch | full fetch | file / raw |
//! |---|---|---|---|---|
//! | 5 (one per commit) | 14,400 | 72 ms | 86 ms | 1.19 |
//! | 1200               | 60     | 9 ms  | 15 ms | 1.01 |
//! | this layout, live  | 134    | 10 ms | 15 ms | 1.01 |
//!
//! So each commit appends a small chunk to the run's **tail**, and when
//! the tail holds [`CHUNK_ROWS`] rows the same transaction replaces it by
//! full chunks of exactly [`CHUNK_ROWS`] rows (the remainder stays as the
//! new tail); when a run finishes, its tail becomes one chunk. Every row
//! is thus written about twice (small chunk, then full chunk: the tail is
//! still in SQLite's page cache when it is read back), a run has at most
//! one tail of < [`CHUNK_ROWS`] rows, and storage stays proportional to
//! what was recorded. Runs that record faster than real time produce
//! big commits that go straight into full chunks.
//!
//! Time never decreases along a run (checked on append), which is what
//! lets a window be cut by the chunk bounds and then by row.

use sqlx::SqliteConnection;

use super::{RunStatus, StoreError};

/// Rows in a full chunk: about 51 s at 20 Hz; 240 kB at 30 channels.
pub(crate) const CHUNK_ROWS: usize = 1024;

/// Where the writer appends to a run.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RunCursor {
    /// Values per row (`columns_json` length).
    pub width: usize,
    /// The `seq` of the next chunk.
    pub next_seq: i64,
    /// The last committed `t_s`, if any: appends must not go back in time.
    pub last_t: Option<f64>,
    /// Samples are taken only while the run is `running`.
    pub status: RunStatus,
    /// The tail: chunks from `tail_first_seq` on, `tail_chunks` of them,
    /// `tail_rows` rows in all (fewer than `CHUNK_ROWS`). An empty tail
    /// starts at `next_seq`.
    pub tail_first_seq: i64,
    pub tail_chunks: usize,
    pub tail_rows: usize,
}

/// Loads the append position of a run, or `None` if there is no such run.
pub(crate) async fn load_cursor(
    conn: &mut SqliteConnection,
    run_id: &str,
) -> Result<Option<RunCursor>, StoreError> {
    let run: Option<(String, String)> =
        sqlx::query_as("SELECT columns_json, status FROM runs WHERE id = ?")
            .bind(run_id)
            .fetch_optional(&mut *conn)
            .await?;
    let Some((columns_json, status)) = run else {
        return Ok(None);
    };
    let width = super::records::parse_columns_json(&columns_json, run_id)?.len();
    let (max_seq, last_t): (Option<i64>, Option<f64>) = sqlx::query_as(
        "SELECT seq, t_last_s FROM sample_chunks WHERE run_id = ? ORDER BY seq DESC LIMIT 1",
    )
    .bind(run_id)
    .fetch_optional(&mut *conn)
    .await?
    .map_or((None, None), |(s, t): (i64, f64)| (Some(s), Some(t)));
    // The tail: the chunks after the last full one.
    let full = i64::try_from(CHUNK_ROWS).unwrap_or(i64::MAX);
    let (tail_first, tail_chunks, tail_rows): (Option<i64>, i64, Option<i64>) = sqlx::query_as(
        "SELECT MIN(seq), COUNT(*), SUM(row_count) FROM sample_chunks \
         WHERE run_id = ? AND seq > COALESCE( \
           (SELECT MAX(seq) FROM sample_chunks WHERE run_id = ? AND row_count >= ?), -1)",
    )
    .bind(run_id)
    .bind(run_id)
    .bind(full)
    .fetch_one(&mut *conn)
    .await?;
    let next_seq = max_seq.map_or(0, |s| s + 1);
    Ok(Some(RunCursor {
        width,
        next_seq,
        last_t,
        status: super::records::parse_stored(&status, "run status", run_id)?,
        tail_first_seq: tail_first.unwrap_or(next_seq),
        tail_chunks: usize::try_from(tail_chunks).unwrap_or(0),
        tail_rows: tail_rows.and_then(|n| usize::try_from(n).ok()).unwrap_or(0),
    }))
}

/// Checks one appended batch against the run: a whole number of rows,
/// finite times that never decrease (within the batch and from `last_t`).
/// Returns the batch's last time.
pub(crate) fn check_rows(rows: &[f64], width: usize, last_t: Option<f64>) -> Result<f64, String> {
    if width == 0 {
        return Err("the run has no columns".into());
    }
    if rows.is_empty() || !rows.len().is_multiple_of(width) {
        return Err(format!(
            "{} values are not a whole number of rows of {width}",
            rows.len()
        ));
    }
    let mut prev = last_t;
    for (i, row) in rows.chunks_exact(width).enumerate() {
        let t = row[0];
        if !t.is_finite() {
            return Err(format!("row {i}: t_s = {t} is not finite"));
        }
        if let Some(p) = prev {
            if t < p {
                return Err(format!("row {i}: t_s = {t} goes back in time (after {p})"));
            }
        }
        prev = Some(t);
    }
    Ok(prev.unwrap_or_default())
}

/// Appends `rows` (checked by [`check_rows`]: a non-empty whole number of
/// rows) to the run: a new tail chunk, or, once the tail would reach
/// [`CHUNK_ROWS`], the tail and the rows rewritten as full chunks plus a
/// remainder. Counts the rows on the run first, on condition that it is
/// still `running` (it may have been ended directly through the `Store`
/// since the cursor was loaded): returns `false`, writing nothing, if it
/// is not. `cursor` is advanced; on error the caller must roll back and
/// forget it.
pub(crate) async fn append_rows(
    conn: &mut SqliteConnection,
    run_id: &str,
    cursor: &mut RunCursor,
    rows: &[f64],
) -> Result<bool, StoreError> {
    let width = cursor.width;
    let new_rows = rows.len() / width;
    let t_last = rows[rows.len() - width];
    let counted = sqlx::query(
        "UPDATE runs SET sample_count = sample_count + ?, simulated_s = ? \
         WHERE id = ? AND status = 'running'",
    )
    .bind(i64::try_from(new_rows).unwrap_or(i64::MAX))
    .bind(t_last)
    .bind(run_id)
    .execute(&mut *conn)
    .await?;
    if counted.rows_affected() == 0 {
        return Ok(false);
    }
    if cursor.tail_rows + new_rows < CHUNK_ROWS {
        insert_chunk(conn, run_id, cursor.next_seq, width, &encode(rows)).await?;
        if cursor.tail_chunks == 0 {
            cursor.tail_first_seq = cursor.next_seq;
        }
        cursor.next_seq += 1;
        cursor.tail_chunks += 1;
        cursor.tail_rows += new_rows;
    } else {
        let mut data = take_tail(conn, run_id, cursor).await?;
        data.extend_from_slice(&encode(rows));
        for piece in data.chunks(CHUNK_ROWS * width * 8) {
            insert_chunk(conn, run_id, cursor.next_seq, width, piece).await?;
            let piece_rows = piece.len() / (width * 8);
            if piece_rows < CHUNK_ROWS {
                cursor.tail_first_seq = cursor.next_seq;
                cursor.tail_chunks = 1;
                cursor.tail_rows = piece_rows;
            }
            cursor.next_seq += 1;
        }
        if cursor.tail_chunks == 0 {
            // Exactly full: the (empty) tail starts at the next chunk.
            cursor.tail_first_seq = cursor.next_seq;
        }
    }
    cursor.last_t = Some(t_last);
    Ok(true)
}

/// Rewrites a tail of several chunks as one (when the run ends).
pub(crate) async fn compact_tail(
    conn: &mut SqliteConnection,
    run_id: &str,
    cursor: &mut RunCursor,
) -> Result<(), StoreError> {
    if cursor.tail_chunks > 1 {
        let data = take_tail(conn, run_id, cursor).await?;
        insert_chunk(conn, run_id, cursor.next_seq, cursor.width, &data).await?;
        cursor.tail_first_seq = cursor.next_seq;
        cursor.tail_chunks = 1;
        cursor.tail_rows = data.len() / (cursor.width * 8);
        cursor.next_seq += 1;
    }
    Ok(())
}

/// Reads and deletes the tail chunks; returns their bytes in order.
async fn take_tail(
    conn: &mut SqliteConnection,
    run_id: &str,
    cursor: &mut RunCursor,
) -> Result<Vec<u8>, StoreError> {
    let mut data = Vec::new();
    if cursor.tail_chunks > 0 {
        let blobs: Vec<Vec<u8>> = sqlx::query_scalar(
            "SELECT data FROM sample_chunks WHERE run_id = ? AND seq >= ? ORDER BY seq",
        )
        .bind(run_id)
        .bind(cursor.tail_first_seq)
        .fetch_all(&mut *conn)
        .await?;
        data.reserve((cursor.tail_rows + CHUNK_ROWS) * cursor.width * 8);
        for blob in blobs {
            if blob.is_empty() || blob.len() % (cursor.width * 8) != 0 {
                return Err(StoreError::Corrupt(format!(
                    "run '{run_id}': a chunk of {} bytes for rows of {}",
                    blob.len(),
                    cursor.width
                )));
            }
            data.extend_from_slice(&blob);
        }
        sqlx::query("DELETE FROM sample_chunks WHERE run_id = ? AND seq >= ?")
            .bind(run_id)
            .bind(cursor.tail_first_seq)
            .execute(&mut *conn)
            .await?;
    }
    cursor.tail_chunks = 0;
    cursor.tail_rows = 0;
    cursor.tail_first_seq = cursor.next_seq;
    Ok(data)
}

/// One chunk row: `data` is a non-empty whole number of rows, encoded.
async fn insert_chunk(
    conn: &mut SqliteConnection,
    run_id: &str,
    seq: i64,
    width: usize,
    data: &[u8],
) -> Result<(), StoreError> {
    let row_count = data.len() / (width * 8);
    let t_first = value_at(data, 0);
    let t_last = value_at(data, (row_count - 1) * width);
    sqlx::query(
        "INSERT INTO sample_chunks (run_id, seq, t_first_s, t_last_s, row_count, data) \
         VALUES (?, ?, ?, ?, ?, ?)",
    )
    .bind(run_id)
    .bind(seq)
    .bind(t_first)
    .bind(t_last)
    .bind(i64::try_from(row_count).unwrap_or(i64::MAX))
    .bind(data)
    .execute(&mut *conn)
    .await?;
    Ok(())
}

pub(crate) fn encode(values: &[f64]) -> Vec<u8> {
    let mut out = Vec::with_capacity(values.len() * 8);
    for v in values {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// Value `i` of a chunk blob (the caller checked the blob's length).
#[inline]
pub(crate) fn value_at(data: &[u8], i: usize) -> f64 {
    let mut b = [0u8; 8];
    b.copy_from_slice(&data[i * 8..i * 8 + 8]);
    f64::from_le_bytes(b)
}

#[cfg(test)]
mod tests {
    use super::super::testing::{new_run, rows, TempDb};
    use super::super::Store;
    use super::super::TrajectoryQuery;
    use super::*;

    /// (row_count) of each chunk of `run`, in order.
    async fn layout(store: &Store, run: &str) -> Vec<i64> {
        sqlx::query_scalar("SELECT row_count FROM sample_chunks WHERE run_id = ? ORDER BY seq")
            .bind(run)
            .fetch_all(store.pool())
            .await
            .unwrap()
    }

    #[tokio::test]
    async fn small_commits_become_full_chunks_and_the_cursor_reloads() {
        let db = TempDb::new("chunks");
        let store = Store::open(db.path()).await.unwrap();
        store
            .insert_run(&new_run("r", None, 3, RunStatus::Running))
            .await
            .unwrap();
        let mut conn = store.pool().acquire().await.unwrap();
        let mut cursor = load_cursor(&mut conn, "r").await.unwrap().unwrap();
        assert_eq!((cursor.width, cursor.next_seq, cursor.last_t), (3, 0, None));
        // 2,500 rows in commits of 7: full chunks as soon as 1024 rows are
        // in the tail; the tail always shorter than that.
        let mut i = 0;
        while i < 2500 {
            let n = 7.min(2500 - i);
            assert!(append_rows(&mut conn, "r", &mut cursor, &rows(i, n, 3))
                .await
                .unwrap());
            i += n;
            assert!(cursor.tail_rows < CHUNK_ROWS);
            // What a restarted writer would load is what this one holds.
            if i % 700 == 0 || i == 2500 {
                let reloaded = load_cursor(&mut conn, "r").await.unwrap().unwrap();
                assert_eq!(reloaded, cursor, "after {i} rows");
            }
        }
        let chunks = layout(&store, "r").await;
        assert_eq!(&chunks[..2], &[1024, 1024]);
        assert_eq!(chunks[2..].iter().sum::<i64>(), 2500 - 2048);
        assert!(chunks[2..].iter().all(|&n| n <= 7), "{chunks:?}");
        assert_eq!(store.get_run("r").await.unwrap().sample_count, 2500);

        compact_tail(&mut conn, "r", &mut cursor).await.unwrap();
        assert_eq!(layout(&store, "r").await, [1024, 1024, 452]);
        assert_eq!(load_cursor(&mut conn, "r").await.unwrap().unwrap(), cursor);
        drop(conn);
        let t = store.trajectory("r", TrajectoryQuery::all()).await.unwrap();
        assert_eq!(t.data, rows(0, 2500, 3));
    }

    #[tokio::test]
    async fn a_big_commit_is_split_into_full_chunks() {
        let db = TempDb::new("chunks-big");
        let store = Store::open(db.path()).await.unwrap();
        store
            .insert_run(&new_run("r", None, 2, RunStatus::Running))
            .await
            .unwrap();
        let mut conn = store.pool().acquire().await.unwrap();
        let mut cursor = load_cursor(&mut conn, "r").await.unwrap().unwrap();
        assert!(append_rows(&mut conn, "r", &mut cursor, &rows(0, 10, 2))
            .await
            .unwrap());
        assert!(append_rows(&mut conn, "r", &mut cursor, &rows(10, 3000, 2))
            .await
            .unwrap());
        assert_eq!(layout(&store, "r").await, [1024, 1024, 962]);
        assert!(append_rows(&mut conn, "r", &mut cursor, &rows(3010, 62, 2))
            .await
            .unwrap());
        // Exactly full: no tail left.
        assert_eq!(layout(&store, "r").await, [1024, 1024, 1024]);
        assert_eq!(cursor.tail_chunks, 0);
        assert_eq!(load_cursor(&mut conn, "r").await.unwrap().unwrap(), cursor);
        compact_tail(&mut conn, "r", &mut cursor).await.unwrap();
        assert_eq!(layout(&store, "r").await, [1024, 1024, 1024]);
        drop(conn);
        let t = store.trajectory("r", TrajectoryQuery::all()).await.unwrap();
        assert_eq!(t.data, rows(0, 3072, 2));
    }

    #[test]
    fn encoding_is_little_endian_and_bit_exact() {
        let values = [
            0.0,
            -0.0,
            1.5,
            f64::MIN_POSITIVE,
            f64::NAN,
            f64::INFINITY,
            1e-300,
        ];
        let data = encode(&values);
        assert_eq!(data.len(), values.len() * 8);
        assert_eq!(&data[16..24], &1.5f64.to_le_bytes());
        for (i, v) in values.iter().enumerate() {
            assert_eq!(value_at(&data, i).to_bits(), v.to_bits());
        }
    }

    #[test]
    fn appended_rows_are_checked() {
        assert_eq!(check_rows(&[0.0, 1.0, 0.05, 2.0], 2, None), Ok(0.05));
        assert_eq!(
            check_rows(&[1.0, 1.0], 2, Some(1.0)),
            Ok(1.0),
            "equal times are fine"
        );
        assert!(check_rows(&[], 2, None).is_err());
        assert!(check_rows(&[0.0, 1.0, 2.0], 2, None).is_err());
        assert!(check_rows(&[0.1, 1.0, 0.0, 1.0], 2, None).is_err());
        assert!(check_rows(&[0.0, 1.0], 2, Some(0.5)).is_err());
        assert!(check_rows(&[f64::NAN, 1.0], 2, None).is_err());
        assert!(check_rows(&[f64::INFINITY, 1.0], 2, None).is_err());
        assert!(check_rows(&[0.0], 0, None).is_err());
    }
}
