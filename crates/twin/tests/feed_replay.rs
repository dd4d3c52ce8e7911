//! A live feed's input, recorded as the run takes it, replays bit for bit:
//! the same controller gives the same rows. (Another controller on the
//! replay sees the same motion by construction: the track's inputs are the
//! recorded ones; the service's end-to-end test runs one.)

mod common;

use cranetwin_twin::track::TrackSample;
use cranetwin_twin::{stepper, FeedInput, LiveFeed, Scenario, StepStatus};

/// The sensor of `common`, from time 0, late by up to 30 ms (so the track
/// extrapolates between arrivals).
fn sensor(i: usize) -> (f64, TrackSample) {
    common::sensor(i, 0.0, 0.0)
}

/// Steps a run, feeding it as the sensor arrives; the rows and the inputs.
fn run_live(s: &Scenario) -> (Vec<f64>, Vec<FeedInput>) {
    let mut st = stepper(s, Some(LiveFeed::live(3.0, 1.0))).unwrap();
    let mut row = vec![0.0; st.layout().width()];
    let (mut rows, mut inputs) = (Vec::new(), Vec::new());
    let mut next = 0;
    loop {
        // What has arrived by the step's time goes in first.
        while sensor(next).0 <= st.t() {
            st.push_motion(sensor(next).1).unwrap();
            next += 1;
        }
        let status = st.step(&mut row);
        rows.extend_from_slice(&row);
        st.take_feed_inputs(&mut inputs);
        if status != StepStatus::Continue {
            assert_eq!(status, StepStatus::Finished, "{:?}", st.fault());
            break;
        }
    }
    (rows, inputs)
}

fn run_replay(s: &Scenario, inputs: &[FeedInput]) -> (Vec<f64>, Vec<FeedInput>) {
    let mut st = stepper(s, Some(LiveFeed::replay(3.0, 1.0, inputs.to_vec()))).unwrap();
    let mut row = vec![0.0; st.layout().width()];
    let (mut rows, mut again) = (Vec::new(), Vec::new());
    while st.step(&mut row) == StepStatus::Continue {
        rows.extend_from_slice(&row);
        st.take_feed_inputs(&mut again);
    }
    rows.extend_from_slice(&row);
    st.take_feed_inputs(&mut again);
    (rows, again)
}

#[test]
fn a_recorded_feed_replays_bit_for_bit() {
    let s = common::smc2_gantry_3d();
    let (live, inputs) = run_live(&s);
    assert!(inputs.len() > 100, "{} inputs", inputs.len());
    // Samples arrived between steps, late: some after several steps.
    assert!(inputs.windows(2).any(|w| w[1].step > w[0].step + 1));
    let (replayed, again) = run_replay(&s, &inputs);
    assert_eq!(
        again, inputs,
        "the replay takes the same inputs at the same steps"
    );
    assert_eq!(live.len(), replayed.len());
    let same = live
        .iter()
        .zip(&replayed)
        .all(|(a, b)| a.to_bits() == b.to_bits());
    assert!(same, "rows differ");

    // Pushing the same samples before other steps changes the run: the
    // arrival steps matter, and the test can tell.
    let shifted: Vec<FeedInput> = inputs
        .iter()
        .map(|i| FeedInput {
            step: i.step.saturating_sub(20),
            ..*i
        })
        .collect();
    let (other, _) = run_replay(&s, &shifted);
    assert!(live
        .iter()
        .zip(&other)
        .any(|(a, b)| a.to_bits() != b.to_bits()));
}
