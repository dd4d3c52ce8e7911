//! A run's motion-feed input in the store, and the replay of it: the
//! `recorded` motion source. Every sample a live run's track takes is kept
//! with the step before which it took it (`cranetwin_twin::FeedInput`); a
//! replay pushes each before the same step, so the vessel moves exactly as
//! it did in the recorded run, under whatever controller the twin has now.

use cranetwin_api::rest::{FeedTiming, MotionSource};
use cranetwin_store::{Store, FEED_INPUT_WIDTH};
use cranetwin_twin::track::TrackSample;
use cranetwin_twin::{FeedInput, LiveFeed};

use super::error::ApiError;

/// Seconds of samples a live track keeps beyond the feed timeout. A replay
/// must keep the same, so both take it from here.
fn live_keep_s(timeout_s: f64) -> f64 {
    2.0 + timeout_s
}

/// The empty live feed of a run on a source with this timing.
pub fn live_feed(timing: FeedTiming) -> LiveFeed {
    feed(timing, Vec::new())
}

/// The feed of a run on a source with this timing that pushes `inputs`
/// before their steps (none: a live run's): a replay keeps, times out and
/// lags as the recorded run did.
fn feed(timing: FeedTiming, inputs: Vec<FeedInput>) -> LiveFeed {
    LiveFeed::replay(live_keep_s(timing.timeout_s), timing.timeout_s, inputs)
        .delayed(timing.playout_delay_s)
}

/// The store's layout of inputs (`cranetwin_store::feed_inputs`).
pub fn encode(inputs: &[FeedInput]) -> Vec<f64> {
    let mut out = Vec::with_capacity(inputs.len() * FEED_INPUT_WIDTH);
    for i in inputs {
        let s = &i.sample;
        out.push(i.step as f64);
        out.push(s.t);
        out.extend_from_slice(&s.pose);
        out.extend_from_slice(&s.rate.unwrap_or([f64::NAN; 4]));
        out.extend_from_slice(&s.acceleration.unwrap_or([f64::NAN; 4]));
    }
    out
}

/// Inverse of [`encode`].
pub fn decode(values: &[f64]) -> Vec<FeedInput> {
    let four = |v: &[f64]| -> [f64; 4] { [v[0], v[1], v[2], v[3]] };
    let given = |v: [f64; 4]| (!v[0].is_nan()).then_some(v);
    values
        .chunks_exact(FEED_INPUT_WIDTH)
        .map(|v| FeedInput {
            step: v[0] as u64,
            sample: TrackSample {
                t: v[1],
                pose: four(&v[2..6]),
                rate: given(four(&v[6..10])),
                acceleration: given(four(&v[10..14])),
            },
        })
        .collect()
}

/// The feed of a stored run, ready to replay: its inputs and the timeout
/// of the live source it ran on (from the run's configuration snapshot).
pub async fn recorded_feed(store: &Store, run_id: &str) -> Result<LiveFeed, ApiError> {
    let timing = replayable(store, run_id).await?;
    let inputs = decode(&store.feed_inputs(run_id).await?);
    Ok(feed(timing, inputs))
}

/// Whether run `run_id` can be a `recorded` motion source, and the timing
/// of the live source it ran on: it exists, ran on a `zenoh` or `rest`
/// feed (not on a replay: a replay of a replay replays the original) and
/// took at least one sample. Each refusal names `motion.run_id`.
async fn replayable(store: &Store, run_id: &str) -> Result<FeedTiming, ApiError> {
    let field = "motion.run_id";
    let no_run = |e| match e {
        cranetwin_store::StoreError::NotFound { .. } => {
            ApiError::invalid(field, format!("no run '{run_id}'"))
        }
        e => e.into(),
    };
    let run = store.get_run(run_id).await.map_err(no_run)?;
    let config: serde_json::Value = serde_json::from_str(&run.config_json)
        .map_err(|e| ApiError::Internal(format!("run '{run_id}': config snapshot: {e}")))?;
    let motion: Option<MotionSource> = config
        .get("twin")
        .and_then(|t| t.get("motion"))
        .and_then(|m| serde_json::from_value(m.clone()).ok());
    if let Some(MotionSource::Recorded { .. }) = motion {
        return Err(ApiError::invalid(
            field,
            format!("run '{run_id}' is itself a replay; name the run it replayed"),
        ));
    }
    let timing = motion
        .as_ref()
        .and_then(MotionSource::feed_timing)
        .ok_or_else(|| {
            ApiError::invalid(field, format!("run '{run_id}' did not run on a live feed"))
        })?;
    if store.feed_input_count(run_id).await.map_err(no_run)? == 0 {
        return Err(ApiError::invalid(
            field,
            format!("run '{run_id}' recorded no feed input"),
        ));
    }
    Ok(timing)
}

/// Holds the service's recorded-motion turn for a twin about to take
/// `motion` as its new source: when it names a run, that run is checked
/// ([`replayable`]) and cannot be deleted until the guard goes, which the
/// caller keeps until the twin holds the source in memory (where
/// `DELETE /runs/{id}` looks for it, in the same turn). `None` for other
/// sources: they take no turn.
pub async fn hold_replayable<'a>(
    turn: &'a tokio::sync::Mutex<()>,
    store: &Store,
    motion: &MotionSource,
) -> Result<Option<tokio::sync::MutexGuard<'a, ()>>, ApiError> {
    let MotionSource::Recorded { run_id } = motion else {
        return Ok(None);
    };
    let guard = turn.lock().await;
    replayable(store, run_id).await?;
    Ok(Some(guard))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inputs_round_trip_through_the_store_layout() {
        let inputs = vec![
            FeedInput {
                step: 0,
                sample: TrackSample {
                    t: -0.3,
                    pose: [0.1, 0.02, -0.01, 0.0],
                    rate: None,
                    acceleration: None,
                },
            },
            FeedInput {
                step: 12_345,
                sample: TrackSample {
                    t: 12.3,
                    pose: [0.1, 0.02, -0.01, 0.5],
                    rate: Some([1.0, 2.0, 3.0, 4.0]),
                    acceleration: Some([-1.0, -2.0, -3.0, -4.0]),
                },
            },
        ];
        let values = encode(&inputs);
        assert_eq!(values.len(), 2 * FEED_INPUT_WIDTH);
        assert_eq!(decode(&values), inputs);
    }
}
