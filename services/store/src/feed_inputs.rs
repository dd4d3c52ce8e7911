//! The motion-feed input of a run (`feed_input_chunks`): every sample a
//! run on a live feed took, with the physics step before which it took it,
//! so that the run can be replayed bit for bit (`LiveFeed::replay` in
//! cranetwin-twin).
//!
//! An input is [`FEED_INPUT_WIDTH`] f64, little-endian: `step, t_s,
//! heave_m, roll_rad, pitch_rad, yaw_rad`, four rates and four
//! accelerations, NaN where the sample had none (a track never takes a
//! non-finite value, so NaN cannot be data). Inputs come at the feed's
//! rate (tens of Hz), a few per writer commit: one chunk per commit, like
//! a sample tail, read back whole when a replay starts.

use sqlx::{Row, SqliteConnection};

use super::{Store, StoreError};

/// Values per input.
pub const FEED_INPUT_WIDTH: usize = 14;

/// Checks a batch of inputs: whole inputs, finite step and time.
pub(crate) fn check_inputs(values: &[f64]) -> Result<(), String> {
    if values.is_empty() || !values.len().is_multiple_of(FEED_INPUT_WIDTH) {
        return Err(format!(
            "{} values is not a whole number of {FEED_INPUT_WIDTH}-value inputs",
            values.len()
        ));
    }
    for input in values.chunks(FEED_INPUT_WIDTH) {
        if !(input[0] >= 0.0 && input[0].fract() == 0.0 && input[1].is_finite()) {
            return Err(format!(
                "an input needs a whole step >= 0 and a finite time, got step {} t {}",
                input[0], input[1]
            ));
        }
    }
    Ok(())
}

/// Appends one chunk of inputs to a run (inside the writer's transaction).
pub(crate) async fn append_inputs(
    conn: &mut SqliteConnection,
    run_id: &str,
    values: &[f64],
) -> Result<(), StoreError> {
    let next: i64 = sqlx::query_scalar(
        "SELECT COALESCE(MAX(seq) + 1, 0) FROM feed_input_chunks WHERE run_id = ?",
    )
    .bind(run_id)
    .fetch_one(&mut *conn)
    .await?;
    let data: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    sqlx::query(
        "INSERT INTO feed_input_chunks (run_id, seq, input_count, data) VALUES (?, ?, ?, ?)",
    )
    .bind(run_id)
    .bind(next)
    .bind((values.len() / FEED_INPUT_WIDTH) as i64)
    .bind(data)
    .execute(&mut *conn)
    .await?;
    Ok(())
}

impl Store {
    /// How many inputs a run took (0 for a run without a live feed),
    /// without reading them. `NotFound` for an unknown run.
    pub async fn feed_input_count(&self, run_id: &str) -> Result<u64, StoreError> {
        self.get_run(run_id).await?;
        let n: i64 = sqlx::query_scalar(
            "SELECT COALESCE(SUM(input_count), 0) FROM feed_input_chunks WHERE run_id = ?",
        )
        .bind(run_id)
        .fetch_one(self.pool())
        .await?;
        Ok(n.max(0) as u64)
    }

    /// Every input of a run in the order it took them, flat
    /// ([`FEED_INPUT_WIDTH`] values each); empty for a run without a live
    /// feed. `NotFound` for an unknown run.
    pub async fn feed_inputs(&self, run_id: &str) -> Result<Vec<f64>, StoreError> {
        self.get_run(run_id).await?;
        let rows = sqlx::query(
            "SELECT input_count, data FROM feed_input_chunks WHERE run_id = ? ORDER BY seq",
        )
        .bind(run_id)
        .fetch_all(self.pool())
        .await?;
        let mut out = Vec::new();
        for row in rows {
            let count: i64 = row.try_get("input_count")?;
            let data: Vec<u8> = row.try_get("data")?;
            if data.len() != count as usize * FEED_INPUT_WIDTH * 8 {
                return Err(StoreError::Corrupt(format!(
                    "run '{run_id}': a feed-input chunk of {} bytes holds {count} inputs",
                    data.len()
                )));
            }
            out.extend(
                data.chunks_exact(8)
                    .map(|b| f64::from_le_bytes(b.try_into().unwrap_or([0; 8]))),
            );
        }
        Ok(out)
    }
}
