//! Fetching a run's samples: a time window, a choice of channels, and
//! decimation to a number of points; as a [`Trajectory`] that serialises
//! to JSON or writes CSV.
//!
//! Decimation keeps exactly `m` rows of a window of `n > m` (`m ≥ 2`):
//! rows `r_j = round(j·(n−1)/(m−1))`, `j = 0 … m−1` (integer arithmetic,
//! halves rounded down). That is always the first and the last row of the
//! window, and rows between them spaced `⌊(n−1)/(m−1)⌋` or one more apart,
//! so at a fixed sample rate the kept rows are evenly spaced in time to
//! within one sample. Every value is a recorded one (no averaging), so a
//! decimated row can be looked up in the full trajectory. It can miss a
//! short peak between kept rows; a client that needs extremes fetches the
//! window in full. With `m = 1` only the last row is kept.
//!
//! (A fixed stride `k = ⌈(n−1)/(m−1)⌉` would keep evenly spaced rows, but
//! as few as about `m/2` of them when `n` is just over `m`: 1,001 of
//! 2,001 rows for `m = 2,000`.)

use std::fmt::Write as _;
use std::io;

use serde::ser::{SerializeSeq, SerializeStruct};
use serde::{Serialize, Serializer};

use sqlx::SqliteConnection;

use super::records::parse_columns_json;
use super::samples::value_at;
use super::{Store, StoreError};

/// Which of a run's samples a fetch asks for ([`Store::trajectory`],
/// [`Store::plan_trajectory`]); the default is all of them.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TrajectoryQuery<'a> {
    /// Rows at or after this run time, s (from the first if `None`).
    pub from_s: Option<f64>,
    /// Rows at or before this run time, s (to the last if `None`).
    pub to_s: Option<f64>,
    /// The channels, `t_s` always first (all if `None`; order as given,
    /// repeats ignored).
    pub channels: Option<&'a [String]>,
    /// At most this many rows, decimated as the module docs say.
    pub max_points: Option<usize>,
}

impl<'a> TrajectoryQuery<'a> {
    /// Every row and channel of the run.
    pub fn all() -> Self {
        Self::default()
    }

    /// Rows at or after `t` s.
    pub fn from_s(self, t: f64) -> Self {
        Self {
            from_s: Some(t),
            ..self
        }
    }

    /// Rows at or before `t` s.
    pub fn to_s(self, t: f64) -> Self {
        Self {
            to_s: Some(t),
            ..self
        }
    }

    /// Only these channels (and `t_s`).
    pub fn channels(self, channels: &'a [String]) -> Self {
        Self {
            channels: Some(channels),
            ..self
        }
    }

    /// At most `n` rows.
    pub fn max_points(self, n: usize) -> Self {
        Self {
            max_points: Some(n),
            ..self
        }
    }
}

/// Samples of one run: `columns` names the values of each row (`t_s`
/// first), `data` holds the rows one after another.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    pub columns: Vec<String>,
    /// Row-major, `columns.len()` values per row.
    pub data: Vec<f64>,
    /// Whether rows of the window were left out to respect `max_points`.
    pub decimated: bool,
    /// Rows in the requested window before decimation.
    pub total_in_window: usize,
}

impl Trajectory {
    pub fn width(&self) -> usize {
        self.columns.len()
    }

    /// Rows returned.
    pub fn len(&self) -> usize {
        if self.columns.is_empty() {
            0
        } else {
            self.data.len() / self.columns.len()
        }
    }

    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    pub fn rows(&self) -> std::slice::ChunksExact<'_, f64> {
        self.data.chunks_exact(self.width().max(1))
    }

    /// Writes the trajectory as CSV: a header of column names, then one
    /// line per row. Values are written with Rust's `{:?}` for f64, which
    /// like `{}` gives the shortest text that parses back to the same bits,
    /// but switches to exponent notation for very small or large values
    /// (`1e-7`, not `0.0000001`; `1e300`, not 301 digits). Non-finite
    /// values come out as `NaN`, `inf`, `-inf`. Column names never need
    /// quoting (the store refuses names with commas or quotes). Writes a
    /// line at a time, so `w` may be a socket or a channel-backed body.
    pub fn write_csv<W: io::Write>(&self, mut w: W) -> io::Result<()> {
        let mut line = self.columns.join(",");
        line.push('\n');
        w.write_all(line.as_bytes())?;
        for row in self.rows() {
            line.clear();
            for (i, v) in row.iter().enumerate() {
                if i > 0 {
                    line.push(',');
                }
                // Writing into a String cannot fail.
                let _ = write!(line, "{v:?}");
            }
            line.push('\n');
            w.write_all(line.as_bytes())?;
        }
        w.flush()
    }
}

/// `{"columns": [...], "rows": [[...], ...], "decimated": b,
/// "total_in_window": n}`, rows streamed from `data` (no nested vectors
/// built). serde_json writes non-finite values as `null`.
impl Serialize for Trajectory {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        struct Rows<'a>(&'a Trajectory);
        impl Serialize for Rows<'_> {
            fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
                let mut seq = serializer.serialize_seq(Some(self.0.len()))?;
                for row in self.0.rows() {
                    seq.serialize_element(row)?;
                }
                seq.end()
            }
        }
        let mut s = serializer.serialize_struct("Trajectory", 4)?;
        s.serialize_field("columns", &self.columns)?;
        s.serialize_field("rows", &Rows(self))?;
        s.serialize_field("decimated", &self.decimated)?;
        s.serialize_field("total_in_window", &self.total_in_window)?;
        s.end()
    }
}

/// How a window bound is widened: a row recorded at `k · h` is found by
/// a bound the client computed as the same time another way (`0.009` for
/// `9 · 0.001 = 0.009000000000000001`). One part in 10⁹ of the time,
/// and at least 1 ns: always under 1 % of a step (steps ≥ 10 µs, runs ≤
/// 10⁷ steps), so it never takes in a neighbouring row.
fn bound_slack(t: f64) -> f64 {
    1e-9 * t.abs().max(1.0)
}

/// Chunks read per query when copying a window: bounds the memory a fetch
/// holds besides its result (32 × 1,024 rows; 7.9 MB at 30 channels).
const CHUNKS_PER_READ: i64 = 32;

/// What a window of one run holds, found from the chunk index before any
/// sample is copied: the size of the answer is known (to refuse it, or to
/// reserve memory for it) before it is built.
#[derive(Debug, Clone)]
pub struct TrajectoryPlan {
    run_id: String,
    /// Picked column names (`t_s` first) and their indices in a row.
    columns: Vec<String>,
    pick: Vec<usize>,
    /// Values per stored row.
    width: usize,
    /// The window's rows in each chunk: `(seq, first, end)`, in order.
    pieces: Vec<(i64, usize, usize)>,
    decimation: Decimation,
}

impl TrajectoryPlan {
    /// Rows in the window before decimation.
    pub fn total_in_window(&self) -> usize {
        self.decimation.n
    }

    /// Rows the trajectory will hold.
    pub fn rows(&self) -> usize {
        self.decimation.kept
    }

    /// Values the trajectory will hold (rows × picked channels).
    pub fn values(&self) -> usize {
        self.rows() * self.pick.len()
    }

    pub fn columns(&self) -> &[String] {
        &self.columns
    }
}

/// A chunk's place in the index.
#[derive(sqlx::FromRow)]
struct ChunkMeta {
    seq: i64,
    t_first_s: f64,
    t_last_s: f64,
    row_count: i64,
}

impl Store {
    /// The samples of run `run_id` that `query` asks for: `from_s ≤ t_s ≤
    /// to_s` (either bound widened by [`bound_slack`]), its channels, and
    /// at most its `max_points` rows.
    ///
    /// Plans the window from the chunk index, then copies the planned rows
    /// reading [`CHUNKS_PER_READ`] chunks at a time, all in one read
    /// transaction: the writer may rewrite a running run's tail meanwhile,
    /// and this read sees the run as it was when it began. Only the
    /// window's chunks are read, and only the selected rows and channels
    /// decoded. A run with no samples in the window gives an empty
    /// trajectory, not an error.
    pub async fn trajectory(
        &self,
        run_id: &str,
        query: TrajectoryQuery<'_>,
    ) -> Result<Trajectory, StoreError> {
        let mut tx = self.pool.begin().await?;
        let plan = plan_on(&mut tx, run_id, query).await?;
        let t = read_on(&mut tx, &plan).await?;
        tx.rollback().await?;
        Ok(t)
    }

    /// What [`Store::trajectory`] would return, in size: found from the
    /// chunk index (and the chunks at the window's edges) without copying
    /// a sample, to refuse a fetch or reserve memory for it first. A
    /// running run may have grown by the time it is fetched.
    pub async fn plan_trajectory(
        &self,
        run_id: &str,
        query: TrajectoryQuery<'_>,
    ) -> Result<TrajectoryPlan, StoreError> {
        let mut tx = self.pool.begin().await?;
        let plan = plan_on(&mut tx, run_id, query).await?;
        tx.rollback().await?;
        Ok(plan)
    }
}

/// Finds the window's rows from the chunk index: only the chunks at the
/// window's edges are read, to find where in them it starts and ends.
async fn plan_on(
    conn: &mut SqliteConnection,
    run_id: &str,
    query: TrajectoryQuery<'_>,
) -> Result<TrajectoryPlan, StoreError> {
    let TrajectoryQuery {
        from_s,
        to_s,
        channels,
        max_points,
    } = query;
    for (field, bound) in [("from", from_s), ("to", to_s)] {
        if let Some(t) = bound {
            if !t.is_finite() {
                return Err(StoreError::invalid(field, format!("{t} is not a time")));
            }
        }
    }
    if let (Some(a), Some(b)) = (from_s, to_s) {
        if a > b {
            return Err(StoreError::invalid(
                "to",
                format!("{b} is before from = {a}"),
            ));
        }
    }
    if max_points == Some(0) {
        return Err(StoreError::invalid("max_points", "must be at least 1"));
    }
    let from = from_s.map_or(f64::NEG_INFINITY, |t| t - bound_slack(t));
    let to = to_s.map_or(f64::INFINITY, |t| t + bound_slack(t));

    let columns_json: Option<String> =
        sqlx::query_scalar("SELECT columns_json FROM runs WHERE id = ?")
            .bind(run_id)
            .fetch_optional(&mut *conn)
            .await?;
    let columns_json = columns_json.ok_or_else(|| StoreError::not_found("run", run_id))?;
    let all_columns = parse_columns_json(&columns_json, run_id)?;
    let width = all_columns.len();
    let pick = pick_channels(&all_columns, channels)?;

    let mut qb = sqlx::QueryBuilder::new(
        "SELECT seq, t_first_s, t_last_s, row_count FROM sample_chunks WHERE run_id = ",
    );
    qb.push_bind(run_id);
    if from_s.is_some() {
        qb.push(" AND t_last_s >= ").push_bind(from);
    }
    if to_s.is_some() {
        qb.push(" AND t_first_s <= ").push_bind(to);
    }
    qb.push(" ORDER BY seq");
    let chunks: Vec<ChunkMeta> = qb.build_query_as().fetch_all(&mut *conn).await?;

    let mut pieces = Vec::with_capacity(chunks.len());
    let mut n = 0usize;
    for c in &chunks {
        let rows = usize::try_from(c.row_count).unwrap_or(0);
        let (first, end) = if c.t_first_s >= from && c.t_last_s <= to {
            (0, rows)
        } else {
            // An edge of the window: where in this chunk it lies.
            let data: Vec<u8> =
                sqlx::query_scalar("SELECT data FROM sample_chunks WHERE run_id = ? AND seq = ?")
                    .bind(run_id)
                    .bind(c.seq)
                    .fetch_one(&mut *conn)
                    .await?;
            check_chunk(run_id, &data, rows, width)?;
            let t = |r: usize| value_at(&data, r * width);
            let first = (0..rows).find(|&r| t(r) >= from).unwrap_or(rows);
            let end = (first..rows).find(|&r| t(r) > to).unwrap_or(rows);
            (first, end)
        };
        if end > first {
            pieces.push((c.seq, first, end));
            n += end - first;
        }
    }
    Ok(TrajectoryPlan {
        run_id: run_id.to_string(),
        columns: pick.iter().map(|&c| all_columns[c].clone()).collect(),
        pick,
        width,
        pieces,
        decimation: Decimation::new(n, max_points),
    })
}

/// Copies the planned rows' picked values, [`CHUNKS_PER_READ`] chunks a
/// query, on the connection (and so the snapshot) that planned them.
async fn read_on(
    conn: &mut SqliteConnection,
    plan: &TrajectoryPlan,
) -> Result<Trajectory, StoreError> {
    let mut keep = plan.decimation.cursor();
    let mut data = Vec::with_capacity(plan.values());
    let (Some(&(first_seq, ..)), Some(&(last_seq, ..))) = (plan.pieces.first(), plan.pieces.last())
    else {
        return Ok(plan.trajectory(data));
    };
    let mut pieces = plan.pieces.iter().peekable();
    let mut i = 0usize; // row index within the window
    let mut next_seq = first_seq;
    while next_seq <= last_seq {
        let batch: Vec<(i64, i64, Vec<u8>)> = sqlx::query_as(
            "SELECT seq, row_count, data FROM sample_chunks \
             WHERE run_id = ? AND seq >= ? AND seq <= ? ORDER BY seq LIMIT ?",
        )
        .bind(&plan.run_id)
        .bind(next_seq)
        .bind(last_seq)
        .bind(CHUNKS_PER_READ)
        .fetch_all(&mut *conn)
        .await?;
        let Some(&(batch_last, ..)) = batch.last() else {
            break;
        };
        for (seq, row_count, blob) in &batch {
            let Some(&(_, first, end)) = pieces.next_if(|p| p.0 == *seq) else {
                continue;
            };
            let rows = usize::try_from(*row_count).unwrap_or(0);
            check_chunk(&plan.run_id, blob, rows, plan.width)?;
            for r in first..end.min(rows) {
                if keep.keeps(i) {
                    let base = r * plan.width;
                    data.extend(plan.pick.iter().map(|&c| value_at(blob, base + c)));
                }
                i += 1;
            }
        }
        next_seq = batch_last + 1;
    }
    if i != plan.decimation.n {
        return Err(StoreError::Corrupt(format!(
            "run '{}': {i} rows read where the index gave {}",
            plan.run_id, plan.decimation.n
        )));
    }
    Ok(plan.trajectory(data))
}

impl TrajectoryPlan {
    fn trajectory(&self, data: Vec<f64>) -> Trajectory {
        Trajectory {
            columns: self.columns.clone(),
            data,
            decimated: self.decimation.decimates(),
            total_in_window: self.decimation.n,
        }
    }
}

/// A chunk's blob holds `rows` rows of `width` values.
fn check_chunk(run_id: &str, data: &[u8], rows: usize, width: usize) -> Result<(), StoreError> {
    if rows == 0 || data.len() != rows * width * 8 {
        return Err(StoreError::Corrupt(format!(
            "run '{run_id}': a chunk of {} bytes for {rows} rows of {width}",
            data.len()
        )));
    }
    Ok(())
}

/// Column indices for `channels`: `t_s` (index 0) first, then the named
/// ones in the order given, each once.
fn pick_channels(
    columns: &[String],
    channels: Option<&[String]>,
) -> Result<Vec<usize>, StoreError> {
    let Some(names) = channels else {
        return Ok((0..columns.len()).collect());
    };
    let mut pick = vec![0];
    for name in names {
        let Some(c) = columns.iter().position(|col| col == name) else {
            return Err(StoreError::invalid(
                "channels",
                format!(
                    "unknown channel '{name}' (this run records {})",
                    columns.join(", ")
                ),
            ));
        };
        if !pick.contains(&c) {
            pick.push(c);
        }
    }
    Ok(pick)
}

/// Which rows of an `n`-row window decimation keeps (module docs): the
/// `kept` rows `row(0) < row(1) < … < row(kept − 1)`.
#[derive(Debug, Clone, Copy)]
struct Decimation {
    n: usize,
    kept: usize,
}

impl Decimation {
    fn new(n: usize, max_points: Option<usize>) -> Decimation {
        let kept = match max_points {
            Some(m) if n > m => m,
            _ => n,
        };
        Decimation { n, kept }
    }

    /// Whether rows of the window are left out.
    fn decimates(&self) -> bool {
        self.kept < self.n
    }

    /// The window row of kept row `j < kept`.
    fn row(&self, j: usize) -> usize {
        match self.kept {
            k if k == self.n => j,
            1 => self.n - 1,
            k => {
                // u128: j·(n−1) stays exact for any window.
                let (j, span, gaps) = (j as u128, (self.n - 1) as u128, (k - 1) as u128);
                ((j * span + gaps / 2) / gaps) as usize
            }
        }
    }

    /// The kept rows' window indices, in order, for a reader that visits
    /// the window's rows one by one.
    fn cursor(self) -> DecimationCursor {
        DecimationCursor {
            d: self,
            j: 0,
            next: if self.kept == 0 {
                usize::MAX
            } else {
                self.row(0)
            },
        }
    }
}

struct DecimationCursor {
    d: Decimation,
    j: usize,
    next: usize,
}

impl DecimationCursor {
    /// Whether window row `i` is kept; called for `i = 0, 1, 2, …`.
    fn keeps(&mut self, i: usize) -> bool {
        if i != self.next {
            return false;
        }
        self.j += 1;
        self.next = if self.j < self.d.kept {
            self.d.row(self.j)
        } else {
            usize::MAX
        };
        true
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{new_run, rows, TempDb};
    use super::super::{RunStatus, Writer};
    use super::*;

    #[test]
    fn decimation_keeps_min_n_m_rows_with_first_and_last_nearly_evenly_spaced() {
        for n in 0..300 {
            for m in 1..80 {
                let d = Decimation::new(n, Some(m));
                let mut cursor = d.cursor();
                let kept: Vec<usize> = (0..n).filter(|&i| cursor.keeps(i)).collect();
                assert_eq!(kept.len(), n.min(m), "n={n} m={m}: exactly min(n, m) rows");
                assert_eq!(kept.len(), d.kept, "n={n} m={m}");
                assert_eq!(d.decimates(), n > m, "n={n} m={m}");
                for (j, &r) in kept.iter().enumerate() {
                    assert_eq!(d.row(j), r, "n={n} m={m} j={j}");
                }
                if n == 0 {
                    continue;
                }
                assert_eq!(kept.last(), Some(&(n - 1)), "n={n} m={m}");
                if n <= m {
                    assert_eq!(kept, (0..n).collect::<Vec<_>>(), "no decimation needed");
                    continue;
                }
                if m == 1 {
                    continue;
                }
                assert_eq!(kept[0], 0);
                // Each kept row is the nearest to its ideal position
                // j·(n−1)/(m−1) (computed here in floating point).
                let step = (n - 1) as f64 / (m - 1) as f64;
                for (j, &r) in kept.iter().enumerate() {
                    assert!(
                        (r as f64 - j as f64 * step).abs() <= 0.5 + 1e-9,
                        "n={n} m={m} j={j}: row {r}, ideal {}",
                        j as f64 * step
                    );
                }
                // Gaps of ⌊step⌋ or ⌈step⌉ rows.
                let (lo, hi) = ((n - 1) / (m - 1), (n - 1).div_ceil(m - 1));
                assert!(
                    kept.windows(2).all(|w| (lo..=hi).contains(&(w[1] - w[0]))),
                    "n={n} m={m}"
                );
            }
        }
        // The target case: 72,000 rows (an hour at 20 Hz) to 2,000 points,
        // and a window just over the limit, where a fixed stride of 2 kept
        // 1,001 rows.
        assert_eq!(Decimation::new(72_000, Some(2000)).kept, 2000);
        let d = Decimation::new(2001, Some(2000));
        // Row 1000 is nearest 1000 · 2000/1999 = 1000.50025.
        assert_eq!((d.row(0), d.row(1000), d.row(1999)), (0, 1001, 2000));
        // Windows far beyond any run stay exact.
        let huge = Decimation::new(usize::MAX / 2, Some(200_000));
        assert_eq!(huge.row(199_999), usize::MAX / 2 - 1);
    }

    /// A run of `n` rows × `width` written through the writer in appends
    /// of `per_append` rows, flushed.
    async fn recorded_run(store: &Store, id: &str, n: usize, width: usize, per_append: usize) {
        let writer = Writer::spawn(store.clone());
        writer
            .run_started(new_run(id, None, width, RunStatus::Running))
            .unwrap();
        let mut i = 0;
        while i < n {
            let k = per_append.min(n - i);
            writer.append_samples(id, rows(i, k, width)).unwrap();
            i += k;
            if i % (per_append * 7) == 0 {
                writer.flush().await.unwrap(); // several chunks
            }
        }
        writer.shutdown().await.unwrap();
        assert_eq!(
            writer.stats().appends_rejected,
            0,
            "{:?}",
            writer.last_error()
        );
    }

    #[tokio::test]
    async fn full_window_and_channel_selection() {
        let db = TempDb::new("traj-window");
        let store = Store::open(db.path()).await.unwrap();
        recorded_run(&store, "r", 500, 5, 9).await;
        let chunks: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM sample_chunks")
            .fetch_one(store.pool())
            .await
            .unwrap();
        assert!(chunks > 3, "{chunks} chunks");

        let all = store.trajectory("r", TrajectoryQuery::all()).await.unwrap();
        assert_eq!(all.columns, ["t_s", "c1", "c2", "c3", "c4"]);
        assert_eq!(all.data, rows(0, 500, 5));
        assert_eq!(
            (all.len(), all.total_in_window, all.decimated),
            (500, 500, false)
        );

        // Window [2.0, 3.0] s at 20 Hz: rows 40..=60, bounds included,
        // crossing chunk boundaries.
        let w = store
            .trajectory("r", TrajectoryQuery::all().from_s(2.0).to_s(3.0))
            .await
            .unwrap();
        assert_eq!(w.data, rows(40, 21, 5));
        assert_eq!(w.total_in_window, 21);
        // Open-ended windows and windows between samples.
        let tail = store
            .trajectory("r", TrajectoryQuery::all().from_s(24.0))
            .await
            .unwrap();
        assert_eq!(tail.data, rows(480, 20, 5));
        let head = store
            .trajectory("r", TrajectoryQuery::all().to_s(0.12))
            .await
            .unwrap();
        assert_eq!(head.data, rows(0, 3, 5));
        let gap = store
            .trajectory("r", TrajectoryQuery::all().from_s(1.01).to_s(1.04))
            .await
            .unwrap();
        assert!(gap.is_empty());
        assert_eq!(gap.total_in_window, 0);
        let after = store
            .trajectory("r", TrajectoryQuery::all().from_s(100.0))
            .await
            .unwrap();
        assert!(after.is_empty());

        // Channels: t_s first whatever is asked, in the order asked.
        let ch: Vec<String> = vec!["c3".into(), "c1".into(), "t_s".into(), "c3".into()];
        let sel = store
            .trajectory(
                "r",
                TrajectoryQuery::all().from_s(1.0).to_s(1.1).channels(&ch),
            )
            .await
            .unwrap();
        assert_eq!(sel.columns, ["t_s", "c3", "c1"]);
        assert_eq!(
            sel.data,
            [1.0, 20003.0, 20001.0, 1.05, 21003.0, 21001.0, 1.1, 22003.0, 22001.0]
        );
        let only_t = store
            .trajectory("r", TrajectoryQuery::all().channels(&[]).max_points(3))
            .await
            .unwrap();
        assert_eq!(only_t.columns, ["t_s"]);
        assert_eq!(only_t.data, [0.0, 12.5, 24.95]);
    }

    #[tokio::test]
    async fn decimation_keeps_recorded_rows_and_the_last_one() {
        let db = TempDb::new("traj-decimate");
        let store = Store::open(db.path()).await.unwrap();
        recorded_run(&store, "r", 1000, 3, 13).await;
        let full = store.trajectory("r", TrajectoryQuery::all()).await.unwrap();
        for m in [1usize, 2, 3, 7, 100, 999, 1000, 5000] {
            let d = store
                .trajectory("r", TrajectoryQuery::all().max_points(m))
                .await
                .unwrap();
            assert_eq!(d.len(), m.min(1000), "m={m}");
            assert_eq!(d.decimated, m < 1000, "m={m}");
            assert_eq!(d.total_in_window, 1000);
            assert_eq!(d.rows().last(), full.rows().last(), "m={m}: last row kept");
            // Every kept row is a recorded row (row i has t = i/20).
            for row in d.rows() {
                let i = (row[0] * 20.0).round() as usize;
                assert_eq!(row, &rows(i, 1, 3)[..], "m={m}");
            }
        }
        let d = store
            .trajectory("r", TrajectoryQuery::all().max_points(100))
            .await
            .unwrap();
        // The rows nearest j · 999/99 = j · 111/11 (never a tie): 0, 10,
        // 20, 30, 40, 50, 61, …, 999; a fixed stride would give 91 rows.
        let expect: Vec<usize> = (0..100)
            .map(|j| (f64::from(j) * 111.0 / 11.0).round() as usize)
            .collect();
        assert_eq!(&expect[..7], [0, 10, 20, 30, 40, 50, 61]);
        let got: Vec<usize> = d.rows().map(|r| (r[0] * 20.0).round() as usize).collect();
        assert_eq!(got, expect);

        // Decimation applies to the window, not the run.
        let w = store
            .trajectory(
                "r",
                TrajectoryQuery::all()
                    .from_s(10.0)
                    .to_s(20.0)
                    .max_points(21),
            )
            .await
            .unwrap();
        assert_eq!(w.total_in_window, 201);
        let got: Vec<usize> = w.rows().map(|r| (r[0] * 20.0).round() as usize).collect();
        assert_eq!(got, (200..=400).step_by(10).collect::<Vec<_>>());
    }

    #[tokio::test]
    async fn a_bound_finds_the_row_recorded_at_that_time() {
        let db = TempDb::new("traj-slack");
        let store = Store::open(db.path()).await.unwrap();
        let writer = Writer::spawn(store.clone());
        writer
            .run_started(new_run("r", None, 2, RunStatus::Running))
            .unwrap();
        // Times as a run records them, k · h with h = 1 ms: 9 · 0.001 is
        // 0.009000000000000001, and 0.009 is the time a client asks for.
        let data: Vec<f64> = (0..1000)
            .flat_map(|k| [k as f64 * 0.001, k as f64])
            .collect();
        assert_ne!(9.0 * 0.001, 0.009);
        assert_ne!(71.0 * 0.001, 0.071);
        writer.append_samples("r", data).unwrap();
        writer.shutdown().await.unwrap();
        let t = store
            .trajectory("r", TrajectoryQuery::all().from_s(0.009).to_s(0.009))
            .await
            .unwrap();
        assert_eq!(t.data, [9.0 * 0.001, 9.0]);
        let t = store
            .trajectory("r", TrajectoryQuery::all().from_s(0.009).to_s(0.071))
            .await
            .unwrap();
        assert_eq!(t.len(), 63, "both ends included");
        assert_eq!((t.data[1], t.data[t.data.len() - 1]), (9.0, 71.0));
        // The slack is far below a step: the neighbours stay out.
        let t = store
            .trajectory("r", TrajectoryQuery::all().from_s(0.3005).to_s(0.3005))
            .await
            .unwrap();
        assert!(t.is_empty());
    }

    #[tokio::test]
    async fn a_plan_gives_the_size_of_the_answer() {
        let db = TempDb::new("traj-plan");
        let store = Store::open(db.path()).await.unwrap();
        recorded_run(&store, "r", 5000, 4, 17).await;
        let ch: Vec<String> = vec!["c2".into()];
        for (from, to, channels, max) in [
            (None, None, None, None),
            (Some(3.0), Some(200.0), None, None),
            (Some(3.0), None, Some(&ch[..]), Some(100)),
            (None, Some(0.0), None, Some(1)),
            (Some(1e4), None, None, None),
        ] {
            let query = TrajectoryQuery {
                from_s: from,
                to_s: to,
                channels,
                max_points: max,
            };
            let plan = store.plan_trajectory("r", query).await.unwrap();
            let t = store.trajectory("r", query).await.unwrap();
            assert_eq!(plan.rows(), t.len(), "{from:?} {to:?} {max:?}");
            assert_eq!(plan.values(), t.data.len());
            assert_eq!(plan.total_in_window(), t.total_in_window);
            assert_eq!(plan.columns(), &t.columns[..]);
        }
        assert!(matches!(
            store.plan_trajectory("nope", TrajectoryQuery::all()).await,
            Err(StoreError::NotFound { what: "run", .. })
        ));
    }

    /// The writer moves a running run's tail to new chunks as it fills;
    /// a fetch meanwhile must see the run as of one instant, every row
    /// once, in order.
    #[tokio::test]
    async fn a_fetch_while_the_run_grows_sees_one_instant_of_it() {
        let db = TempDb::new("traj-growing");
        let store = Store::open(db.path()).await.unwrap();
        let writer = Writer::spawn(store.clone());
        writer
            .run_started(new_run("r", None, 3, RunStatus::Running))
            .unwrap();
        writer.flush().await.unwrap();
        let w = writer.clone();
        let grow = tokio::spawn(async move {
            let mut i = 0;
            while i < 6000 {
                w.append_samples("r", rows(i, 37, 3)).unwrap();
                i += 37;
                w.flush().await.unwrap();
            }
        });
        let mut fetches = 0;
        let mut sizes = std::collections::BTreeSet::new();
        while !grow.is_finished() {
            let t = store.trajectory("r", TrajectoryQuery::all()).await.unwrap();
            assert_eq!(t.data, rows(0, t.len(), 3), "after {fetches} fetches");
            let w = store
                .trajectory("r", TrajectoryQuery::all().from_s(10.0).max_points(50))
                .await
                .unwrap();
            assert!(w.len() <= 50);
            sizes.insert(t.len());
            fetches += 1;
        }
        grow.await.unwrap();
        writer.shutdown().await.unwrap();
        assert!(sizes.len() > 3, "the fetches saw the run grow: {sizes:?}");
    }

    #[tokio::test]
    async fn bad_trajectory_requests_name_the_field() {
        let db = TempDb::new("traj-bad");
        let store = Store::open(db.path()).await.unwrap();
        recorded_run(&store, "r", 10, 3, 10).await;
        let field = |r: Result<Trajectory, StoreError>| match r {
            Err(StoreError::Invalid { field, reason }) => (field, reason),
            other => panic!("{other:?}"),
        };
        let unknown: Vec<String> = vec!["c1".into(), "sway_rad".into()];
        let (f, reason) = field(
            store
                .trajectory("r", TrajectoryQuery::all().channels(&unknown))
                .await,
        );
        assert_eq!(f, "channels");
        assert!(reason.contains("'sway_rad'"), "{reason}");
        assert_eq!(
            field(
                store
                    .trajectory("r", TrajectoryQuery::all().from_s(f64::NAN))
                    .await
            )
            .0,
            "from"
        );
        assert_eq!(
            field(
                store
                    .trajectory("r", TrajectoryQuery::all().to_s(f64::INFINITY))
                    .await
            )
            .0,
            "to"
        );
        assert_eq!(
            field(
                store
                    .trajectory("r", TrajectoryQuery::all().from_s(2.0).to_s(1.0))
                    .await
            )
            .0,
            "to"
        );
        assert_eq!(
            field(
                store
                    .trajectory("r", TrajectoryQuery::all().max_points(0))
                    .await
            )
            .0,
            "max_points"
        );
        assert!(matches!(
            store.trajectory("nope", TrajectoryQuery::all()).await,
            Err(StoreError::NotFound { what: "run", .. })
        ));
        // A run with no samples yet: empty, not an error.
        store
            .insert_run(&new_run("empty", None, 3, RunStatus::Running))
            .await
            .unwrap();
        let e = store
            .trajectory("empty", TrajectoryQuery::all().max_points(5))
            .await
            .unwrap();
        assert!(e.is_empty() && !e.decimated && e.total_in_window == 0);
    }

    #[test]
    fn csv_round_trips_every_value() {
        let t = Trajectory {
            columns: vec!["t_s".into(), "x_m".into(), "theta_rad".into()],
            data: vec![
                0.0,
                1.0,
                -0.0, //
                0.05,
                0.1,
                1e-7, //
                0.1,
                1e300,
                f64::NAN, //
                0.15,
                -2.5e-310,
                f64::NEG_INFINITY,
            ],
            decimated: false,
            total_in_window: 4,
        };
        let mut out = Vec::new();
        t.write_csv(&mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("t_s,x_m,theta_rad"));
        assert_eq!(lines.clone().nth(1), Some("0.05,0.1,1e-7"));
        let parsed: Vec<f64> = lines
            .flat_map(|l| {
                l.split(',')
                    .map(|v| v.parse::<f64>().unwrap())
                    .collect::<Vec<_>>()
            })
            .collect();
        assert_eq!(parsed.len(), t.data.len());
        for (a, b) in parsed.iter().zip(&t.data) {
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "{a} vs {b}"
            );
        }
        assert!(text.ends_with('\n'));
    }

    #[test]
    fn json_has_rows_as_arrays() {
        let t = Trajectory {
            columns: vec!["t_s".into(), "x_m".into()],
            data: vec![0.0, 1.5, 0.05, f64::NAN],
            decimated: true,
            total_in_window: 9,
        };
        let v = serde_json::to_value(&t).unwrap();
        assert_eq!(
            v,
            serde_json::json!({
                "columns": ["t_s", "x_m"],
                "rows": [[0.0, 1.5], [0.05, null]],
                "decimated": true,
                "total_in_window": 9
            })
        );
    }
}
