//! A run behind its live feed by a playout delay moves the vessel between
//! samples that have arrived, instead of extrapolating past the newest
//! one; its staleness fault still counts the feed's silence on the feed's
//! clock. The reference is the same sea given as a synthetic regular sea
//! (the run at time `τ` sees the feed's `τ − d`), stepped in the same
//! scenario: independent of the track that the live runs go through.

mod common;

use common::W_RAD_S;
use cranetwin_dynamics::vessel::{RegularWaves, Sinusoid};
use cranetwin_twin::scenario::{InitialState, ReferenceSpec, SeaSpec};
use cranetwin_twin::track::TrackSample;
use cranetwin_twin::{stepper, FeedMetrics, LiveFeed, RunError, Scenario, StepStatus};

/// The 2-SMC of Sec. 6.3.1 holding the 3-D gantry where it is (y = 0,
/// l = 10 m, no sway) on the vessel: the sea is all that moves it, so the
/// runs' differences are their seas', not a transfer's transient.
fn scenario() -> Scenario {
    let mut s = common::smc2_gantry_3d();
    s.initial = InitialState {
        q: vec![0.0, 10.0, 0.0, 0.0],
        q_dot: None,
    };
    s.reference = [0.0, 10.0, 0.0, 0.0]
        .map(|value| ReferenceSpec::Hold { value })
        .to_vec();
    s
}

/// The sensor of `common`, late by 10-40 ms. It has been sending for a
/// second when the run starts (a transfer needs a feed that is not stale).
fn sensor(i: usize) -> (f64, TrackSample) {
    common::sensor(i, -1.0, 0.01)
}

/// The sensor's sea as seen by a run `delay_s` behind it: sea time
/// `τ − delay_s` at run time `τ`.
fn synthetic(delay_s: f64) -> Scenario {
    let phase = -W_RAD_S * delay_s;
    let wave = |a: f64, extra: f64| vec![Sinusoid::new(a, W_RAD_S, phase + extra)];
    let mut s = scenario();
    s.sea = SeaSpec::Regular {
        waves: RegularWaves {
            heave: wave(0.3, 0.0),
            roll: wave(0.02, std::f64::consts::FRAC_PI_2),
            pitch: wave(0.01, 0.0),
            ..Default::default()
        },
    };
    s
}

/// Rows of a run, stepped to its end, and how it stood to its feed.
fn run(
    s: &Scenario,
    live: Option<LiveFeed>,
    mut feed: impl FnMut(f64) -> Vec<TrackSample>,
) -> (Vec<Vec<f64>>, Option<FeedMetrics>) {
    let mut st = stepper(s, live).unwrap();
    let mut row = vec![0.0; st.layout().width()];
    let mut out = Vec::new();
    loop {
        for sample in feed(st.t()) {
            st.push_motion(sample).unwrap();
        }
        let status = st.step(&mut row);
        out.push(row.clone());
        if status != StepStatus::Continue {
            assert_eq!(status, StepStatus::Finished, "{:?}", st.fault());
            return (out, st.feed_metrics());
        }
    }
}

/// A live run `delay_s` behind the sensor: what has arrived by a step's
/// time goes in first, at run time `t + delay_s` (the service's mapping:
/// its epoch is the planning time less the delay).
fn live(s: &Scenario, delay_s: f64, stop_after_s: f64) -> (Vec<Vec<f64>>, FeedMetrics) {
    let mut next = 0;
    let (rows, feed) = run(
        s,
        Some(LiveFeed::live(3.0, 0.5).delayed(delay_s)),
        move |t| {
            let mut due = Vec::new();
            while sensor(next).0 <= t && sensor(next).1.t <= stop_after_s {
                let mut sample = sensor(next).1;
                sample.t += delay_s;
                due.push(sample);
                next += 1;
            }
            due
        },
    );
    (rows, feed.expect("a live run has feed metrics"))
}

/// The rows of a run on its scenario's own sea.
fn synthetic_rows(s: &Scenario) -> Vec<Vec<f64>> {
    let (rows, feed) = run(s, None, |_| vec![]);
    assert_eq!(feed, None);
    rows
}

/// The largest difference of each coordinate over a run.
fn worst(a: &[Vec<f64>], b: &[Vec<f64>], columns: std::ops::Range<usize>) -> Vec<f64> {
    assert_eq!(a.len(), b.len());
    columns
        .map(|j| {
            a.iter()
                .zip(b)
                .map(|(x, y)| (x[j] - y[j]).abs())
                .fold(0.0, f64::max)
        })
        .collect()
}

#[test]
fn a_delayed_run_interpolates_where_a_prompt_one_extrapolates() {
    let s = scenario();
    let names = stepper(&s, None).unwrap().layout().coordinates.clone();
    let q = 1..1 + names.len();
    let (prompt_rows, prompt_feed) = live(&s, 0.0, f64::INFINITY);
    let prompt = worst(&prompt_rows, &synthetic_rows(&synthetic(0.0)), q.clone());
    // Latency + jitter + period is at most 90 ms: 100 ms covers it.
    let (delayed_rows, delayed_feed) = live(&s, 0.1, f64::INFINITY);
    let delayed = worst(&delayed_rows, &synthetic_rows(&synthetic(0.1)), q);
    eprintln!(
        "largest differences to the sea of {names:?}: prompt {prompt:?}, delayed {delayed:?}; \
         feed: prompt {prompt_feed:?}, delayed {delayed_feed:?}"
    );
    // The prompt run is past the newest sample at every step (samples are
    // 10-40 ms late): up to a period and the longest latency, 90 ms, and
    // a step; the delayed one never is.
    assert!(prompt_feed.extrapolated_fraction > 0.99, "{prompt_feed:?}");
    assert!(
        (0.08..=0.09 + 2.0 * s.step_s).contains(&prompt_feed.max_extrapolation_s),
        "{prompt_feed:?}"
    );
    assert_eq!(delayed_feed, FeedMetrics::default());
    for (j, name) in names.iter().enumerate() {
        let (p, d) = (prompt[j], delayed[j]);
        match name.as_str() {
            // What the sea moves: the trolley's tracking error and the
            // swing. Measured 15-16 × closer.
            "y" | "theta" => {
                assert!(p < 0.05, "{name}: prompt {p}");
                assert!(
                    d * 10.0 <= p,
                    "{name}: delayed {d:.3e} is not 10 × closer than prompt {p:.3e}"
                );
            }
            // Held by the loop to about a micrometre or microradian either
            // way.
            _ => assert!(p.max(d) < 1e-5, "{name}: prompt {p:.3e}, delayed {d:.3e}"),
        }
    }
}

#[test]
fn a_delayed_run_faults_when_its_feed_has_been_silent_for_the_timeout() {
    let mut s = scenario();
    s.duration_s = 4.0;
    // The sensor's last sample is at 2.0 s on its clock; the timeout is
    // 0.5 s: prompt or delayed, the run faults at 2.5 s of run time (the
    // wall clock), not 2.5 s + the delay.
    for delay_s in [0.0, 0.1, 0.3] {
        let mut st = stepper(&s, Some(LiveFeed::live(3.0, 0.5).delayed(delay_s))).unwrap();
        let mut row = vec![0.0; st.layout().width()];
        let mut next = 0;
        loop {
            while sensor(next).0 <= st.t() && sensor(next).1.t <= 2.0 {
                let mut sample = sensor(next).1;
                sample.t += delay_s;
                st.push_motion(sample).unwrap();
                next += 1;
            }
            if st.step(&mut row) != StepStatus::Continue {
                break;
            }
        }
        let fault = st.fault().expect("the run faults");
        assert!(
            (fault.t_s - 2.5).abs() <= 2.0 * s.step_s,
            "delay {delay_s} s: faulted at {} s: {}",
            fault.t_s,
            fault.reason
        );
        assert!(fault.reason.contains("stale"), "{}", fault.reason);
    }
}

#[test]
fn a_delay_that_is_not_below_the_timeout_is_refused() {
    let s = scenario();
    for delay_s in [-0.01, 0.5, 0.7, f64::NAN] {
        match stepper(&s, Some(LiveFeed::live(3.0, 0.5).delayed(delay_s))) {
            Err(RunError::Build(e)) => assert_eq!(e.field, "feed.playout_delay_s"),
            Ok(_) => panic!("delay {delay_s} s accepted"),
        }
    }
}

/// The sensor's samples as an MRU without rates sends them and the service
/// conditions them: heave quantised to 1 cm and the angles to 0.01° (TSS1),
/// then each replaced by the fitted local model of the default estimator
/// (Savitzky-Golay, order 3, over the last 0.5 s): pose, rate and
/// acceleration, which neighbouring fits give a little apart.
fn quantised_and_fitted(count: usize) -> Vec<(f64, TrackSample)> {
    use cranetwin_mru::differentiator::{Differentiator, SavitzkyGolay, SavitzkyGolayConfig};
    let quanta = [
        0.01,
        0.01f64.to_radians(),
        0.01f64.to_radians(),
        0.01f64.to_radians(),
    ];
    let mut fits: Vec<SavitzkyGolay> = (0..4)
        .map(|_| SavitzkyGolay::new(SavitzkyGolayConfig::over_span(0.5, 3)).unwrap())
        .collect();
    (0..count)
        .map(|i| {
            let (arrival, mut sample) = sensor(i);
            let (mut rate, mut acceleration) = ([0.0; 4], [0.0; 4]);
            for d in 0..4 {
                let raw = (sample.pose[d] / quanta[d]).round() * quanta[d];
                let e = fits[d].update(sample.t, raw).unwrap();
                (sample.pose[d], rate[d], acceleration[d]) = (e.value, e.rate, e.acceleration);
            }
            sample.rate = Some(rate);
            sample.acceleration = Some(acceleration);
            (arrival, sample)
        })
        .collect()
}

/// A prompt run (no playout delay) is between its two newest samples
/// whenever one has arrived that is ahead of the run's time: a run a few
/// milliseconds behind the wall clock (a worker that visits it late, a
/// clock aligned to its step's grid) with a feed that is quick. There the
/// track must not move the vessel by a path through the samples that the
/// sea does not have: through fitted samples, a Hermite segment that
/// meets both ends exactly turns their small disagreement into
/// accelerations many times the sea's (module doc of `track.rs`), which
/// the controller answers. A live track blends the two samples' local
/// models, which joins the extrapolation past the newest sample without a
/// jump: the run between samples follows the sea as closely as the one
/// past them.
#[test]
fn a_prompt_run_between_fitted_samples_follows_the_sea_as_past_them() {
    let s = scenario();
    let layout = stepper(&s, None).unwrap().layout().clone();
    let offsets = layout.offsets();
    let columns = offsets.q..offsets.sway;
    let names = layout.columns[columns.clone()].to_vec();
    let samples = quantised_and_fitted(200);
    let sea = synthetic_rows(&synthetic(0.0));
    // A sample that arrives by `t + lead_s` is pushed before the step at
    // `t` (samples arrive 10-40 ms late).
    let prompt = |lead_s: f64| {
        let mut next = 0;
        let samples = samples.clone();
        let (rows, feed) = run(&s, Some(LiveFeed::live(3.0, 0.5)), move |t| {
            let mut due = Vec::new();
            while samples[next].0 <= t + lead_s {
                due.push(samples[next].1);
                next += 1;
            }
            due
        });
        (
            worst(&rows, &sea, columns.clone()),
            feed.expect("feed metrics"),
        )
    };
    let (past, past_feed) = prompt(0.0);
    let (between, between_feed) = prompt(0.035);
    eprintln!(
        "largest differences to the sea of {names:?}: past the newest sample {past:?}, \
         between samples {between:?}; feed: {past_feed:?}, {between_feed:?}"
    );
    // Samples 10-40 ms late: the first run is past the newest at every
    // step, the second (35 ms ahead of it) between two in about a quarter
    // of its steps (measured 0.78 of them past the newest).
    assert!(past_feed.extrapolated_fraction > 0.99, "{past_feed:?}");
    assert!(
        (0.5..0.9).contains(&between_feed.extrapolated_fraction),
        "{between_feed:?}"
    );
    // Measured, between samples over past them: 0.3-1.5 (the most,
    // u_force_delta, 1.52; the sway angle delta is held to 1-2 µrad
    // either way). Hermite segments through the same samples, which the
    // live track took until 2026-12-24: l 66 ×, l_dot 35 ×, u_force_y
    // 7.5 ×, u_force_l 14 ×, u_force_delta 3.6 ×.
    for (j, name) in names.iter().enumerate() {
        assert!(
            between[j] <= 2.0 * past[j],
            "{name}: {:.3e} between samples, {:.3e} past the newest",
            between[j],
            past[j]
        );
    }
}
