//! End-to-end tests of `motion-feed`: the real binary publishes to a Zenoh
//! subscriber session opened here (a peer listening on a free loopback
//! port, no scouting), over TCP on 127.0.0.1. Each run is bounded: the
//! feed has `--duration-s`, and the receiving loop a deadline.

use std::f64::consts::TAU;
use std::net::TcpListener;
use std::process::Command;
use std::time::{Duration, Instant};

use cranetwin_api::bus;
use cranetwin_api::feed::{MotionSample, RejectReason, SampleStatus};

/// A payload as it arrived.
struct Arrival {
    at: Instant,
    payload: Vec<u8>,
}

/// What one run of the feed left: its exit, its two log lines, what the
/// subscriber got.
struct FeedRun {
    status: i32,
    stderr: String,
    wall_s: f64,
    arrivals: Vec<Arrival>,
}

impl FeedRun {
    /// The clock origin from the start line.
    fn clock_origin_s(&self) -> f64 {
        self.number_after("clock origin ")
    }

    /// From the summary: samples, puts and each injected count.
    fn summary(&self, what: &str) -> u64 {
        let line = self
            .stderr
            .lines()
            .find(|l| l.starts_with("motion-feed: sent "))
            .unwrap_or_else(|| panic!("no summary line in\n{}", self.stderr));
        let words: Vec<&str> = line.split_whitespace().collect();
        let find = |w: &str| words.iter().position(|x| *x == w).unwrap();
        let number = |s: &str| s.trim_end_matches(',').parse::<u64>().unwrap();
        match what {
            "samples" => number(words[2]),
            "puts" => number(words[find("puts") - 1]),
            kind => number(words[find(kind) + 1]),
        }
    }

    fn number_after(&self, marker: &str) -> f64 {
        let at = self
            .stderr
            .find(marker)
            .unwrap_or_else(|| panic!("no {marker:?} in\n{}", self.stderr));
        let rest = &self.stderr[at + marker.len()..];
        rest.split_whitespace().next().unwrap().parse().unwrap()
    }

    fn parsed(&self) -> Vec<Result<MotionSample, RejectReason>> {
        self.arrivals
            .iter()
            .map(|a| MotionSample::from_json(&a.payload))
            .collect()
    }
}

fn free_loopback_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A peer session listening on a free loopback port, and that endpoint.
/// The port is free when asked for but could be taken before zenoh binds
/// it (by a test running beside this one): then try another.
async fn listening_session() -> (zenoh::Session, String) {
    let mut last_error = String::new();
    for _ in 0..5 {
        let endpoint = format!("tcp/127.0.0.1:{}", free_loopback_port());
        let config = bus::peer_config(std::slice::from_ref(&endpoint), &[]);
        match zenoh::open(zenoh::Config::from_json5(&config.to_string()).unwrap()).await {
            Ok(session) => return (session, endpoint),
            Err(e) => last_error = e.to_string(),
        }
    }
    panic!("no subscriber session on a free port: {last_error}");
}

/// Opens a subscriber on `default_feed_key(vessel)`, runs `motion-feed
/// --vessel VESSEL --connect <it> ARGS`, and collects what arrives until
/// the feed has exited and the line has been quiet for a moment.
async fn run_feed(vessel: &str, args: &[&str]) -> FeedRun {
    let (session, endpoint) = listening_session().await;
    let key = bus::default_feed_key(vessel);
    let subscriber = session
        .declare_subscriber(key.as_str())
        .await
        .expect("declare the subscriber");

    let mut command = Command::new(env!("CARGO_BIN_EXE_motion-feed"));
    command
        .args(["--vessel", vessel, "--connect", &endpoint])
        // The clock starts once our subscriber has matched, so the first
        // sample is not lost to the connection set-up.
        .args(["--wait-for-subscriber-s", "10"])
        .args(args)
        .env_remove("ZENOH_CONFIG");
    let started = Instant::now();
    let feed = std::thread::spawn(move || command.output().expect("run motion-feed"));

    let deadline = started + Duration::from_secs(30);
    let mut arrivals = Vec::new();
    let mut exited_at: Option<Instant> = None;
    let mut wall_s = 0.0;
    loop {
        assert!(Instant::now() < deadline, "the feed did not finish in 30 s");
        match tokio::time::timeout(Duration::from_millis(50), subscriber.recv_async()).await {
            Ok(Ok(sample)) => arrivals.push(Arrival {
                at: Instant::now(),
                payload: sample.payload().to_bytes().into_owned(),
            }),
            Ok(Err(e)) => panic!("subscriber closed: {e}"),
            Err(_) => {
                if exited_at.is_none() && feed.is_finished() {
                    exited_at = Some(Instant::now());
                    wall_s = started.elapsed().as_secs_f64();
                }
                // Quiet for 300 ms after the exit: all is in.
                if exited_at.is_some_and(|t| t.elapsed() > Duration::from_millis(300)) {
                    break;
                }
            }
        }
    }
    let output = feed.join().unwrap();
    session.close().await.unwrap();
    FeedRun {
        status: output.status.code().unwrap_or(-1),
        stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
        wall_s,
        arrivals,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn regular_sea_arrives_at_the_rate_and_matches_the_sea() {
    // Heave 0.5 sin(2π t / 4 + 0.3) m; roll and pitch at their defaults,
    // the thesis's 5.3.4 sea: φ = 7° cos t, no pitch.
    let run = run_feed(
        "e2e-regular",
        &[
            "--duration-s",
            "2",
            "--rate-hz",
            "20",
            "--heave-m",
            "0.5",
            "--heave-period-s",
            "4",
            "--heave-phase-rad",
            "0.3",
        ],
    )
    .await;
    assert_eq!(run.status, 0, "{}", run.stderr);
    let samples: Vec<MotionSample> = run
        .parsed()
        .into_iter()
        .map(|p| p.expect("every sample parses"))
        .collect();

    // Nothing lost between the binary and us, and at most 2 s × 20 Hz.
    assert_eq!(samples.len() as u64, run.summary("puts"), "{}", run.stderr);
    assert_eq!(run.summary("samples"), run.summary("puts"));
    let n = samples.len();
    assert!((30..=40).contains(&n), "{n} samples in 2 s at 20 Hz");

    // The stamps: strictly increasing, 50 ms apart (median within 5 %,
    // mean within 10 %: a loaded machine may skip a tick).
    let times: Vec<f64> = samples.iter().map(|s| s.time_s).collect();
    let mut steps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    assert!(steps.iter().all(|d| *d > 0.0), "times increase: {steps:?}");
    steps.sort_by(f64::total_cmp);
    let median = steps[steps.len() / 2];
    assert!((median - 0.05).abs() < 0.0025, "median step {median} s");
    let mean_rate = (n - 1) as f64 / (times[n - 1] - times[0]);
    assert!(
        (mean_rate - 20.0).abs() < 2.0,
        "rate from stamps {mean_rate} Hz"
    );
    // ... and the arrivals keep that rate too.
    let arrival_rate = (n - 1) as f64 / (run.arrivals[n - 1].at - run.arrivals[0].at).as_secs_f64();
    assert!(
        (arrival_rate - 20.0).abs() < 3.0,
        "arrival rate {arrival_rate} Hz"
    );
    eprintln!(
        "regular: {n} samples, stamps {mean_rate:.3} Hz (median step {:.2} ms), arrivals {arrival_rate:.3} Hz, process {:.2} s",
        median * 1e3,
        run.wall_s
    );

    // The motion is the sea at time_s − origin.
    let origin = run.clock_origin_s();
    let (w_h, w_r) = (TAU / 4.0, 1.0);
    let roll_amplitude = 7f64.to_radians();
    for s in &samples {
        let t = s.time_s - origin;
        assert!((-0.001..2.0).contains(&t), "sample at sea time {t}");
        let heave = 0.5 * (w_h * t + 0.3).sin();
        let heave_rate = 0.5 * w_h * (w_h * t + 0.3).cos();
        let roll = roll_amplitude * (w_r * t).cos();
        assert!(
            (s.heave_m - heave).abs() < 2e-3,
            "heave {} vs {heave} at {t}",
            s.heave_m
        );
        assert!(
            (s.roll_rad - roll).abs() < 1e-3,
            "roll {} vs {roll} at {t}",
            s.roll_rad
        );
        assert_eq!(s.pitch_rad, 0.0);
        assert_eq!(s.status, SampleStatus::Ok);
        let rates = s.rates.expect("rates by default");
        assert!((rates.heave_m_s - heave_rate).abs() < 3e-3);
        let acc = s.accelerations.expect("accelerations by default");
        assert!((acc.heave_m_s2 + w_h * w_h * heave).abs() < 5e-3);
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn nan_every_5_is_rejected_as_malformed_exactly_where_injected() {
    let run = run_feed(
        "e2e-nan",
        &["--duration-s", "2", "--inject", "nan-every", "5"],
    )
    .await;
    assert_eq!(run.status, 0, "{}", run.stderr);
    let parsed = run.parsed();
    assert_eq!(parsed.len() as u64, run.summary("puts"), "{}", run.stderr);
    assert!(parsed.len() >= 30, "{} samples", parsed.len());
    let mut rejected = 0;
    for (i, (p, a)) in parsed.iter().zip(&run.arrivals).enumerate() {
        let text = String::from_utf8_lossy(&a.payload);
        if (i + 1) % 5 == 0 {
            // NaN cannot be JSON: it goes on the wire as null ...
            assert!(text.contains(r#""heave_m":null"#), "sample {i}: {text}");
            // ... and a null number is malformed.
            assert_eq!(*p, Err(RejectReason::Malformed), "sample {i}: {text}");
            rejected += 1;
        } else {
            assert!(p.is_ok(), "sample {i} rejected: {p:?} {text}");
        }
    }
    assert_eq!(rejected, run.summary("nan"), "{}", run.stderr);
    assert_eq!(rejected as usize, parsed.len() / 5);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn duplicates_and_reordering_arrive_as_injected() {
    let run = run_feed(
        "e2e-order",
        &[
            "--duration-s",
            "2",
            "--inject",
            "duplicate-every",
            "7",
            "--inject",
            "out-of-order-every",
            "4",
        ],
    )
    .await;
    assert_eq!(run.status, 0, "{}", run.stderr);
    let samples: Vec<MotionSample> = run.parsed().into_iter().map(|p| p.unwrap()).collect();
    assert_eq!(samples.len() as u64, run.summary("puts"), "{}", run.stderr);
    // What a receiver that keeps the last accepted time would count.
    let (mut duplicates, mut out_of_order) = (0, 0);
    let mut last = f64::NEG_INFINITY;
    for s in &samples {
        if s.time_s == last {
            duplicates += 1;
        } else if s.time_s < last {
            out_of_order += 1;
        } else {
            last = s.time_s;
        }
    }
    assert_eq!(duplicates, run.summary("duplicate"), "{}", run.stderr);
    assert_eq!(out_of_order, run.summary("out_of_order"), "{}", run.stderr);
    assert!(
        duplicates >= 4 && out_of_order >= 8,
        "{duplicates} {out_of_order}"
    );
    assert_eq!(
        run.summary("puts"),
        run.summary("samples") + run.summary("duplicate")
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn silent_feed_without_rates_and_degraded() {
    let run = run_feed(
        "e2e-silent",
        &[
            "--duration-s",
            "2.5",
            "--stop-after-s",
            "1",
            "--omit-rates",
            "--status",
            "degraded",
        ],
    )
    .await;
    assert_eq!(run.status, 0, "{}", run.stderr);
    let samples: Vec<MotionSample> = run.parsed().into_iter().map(|p| p.unwrap()).collect();
    assert_eq!(samples.len() as u64, run.summary("puts"));
    assert!((15..=20).contains(&samples.len()), "{}", samples.len());
    let origin = run.clock_origin_s();
    for s in &samples {
        assert!(s.rates.is_none() && s.accelerations.is_none());
        assert_eq!(s.status, SampleStatus::Degraded);
        assert!(s.time_s - origin < 1.0, "a sample after going silent");
    }
    // Silent, not gone: the process stayed up for its whole duration.
    assert!(run.wall_s >= 2.5, "exited after {} s", run.wall_s);
}

#[test]
fn documented_example_is_a_valid_sample() {
    let doc =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/api.md")).unwrap();
    let after = &doc[doc.find("<!-- feed-example -->").expect("marker")..];
    let start = after.find("```json\n").unwrap() + "```json\n".len();
    let body = &after[start..start + after[start..].find("```").unwrap()];
    let sample = MotionSample::from_json(body.as_bytes()).expect("the example parses");
    assert_eq!(sample.version, 1);
    assert!(sample.rates.is_some() && sample.accelerations.is_some());
    // The default sea at that instant: ζ = −2 sin t, φ = 7° cos t, with
    // the rates and accelerations that go with them.
    let t = (-sample.heave_m / 2.0).asin();
    assert!((sample.roll_rad - 7f64.to_radians() * t.cos()).abs() < 1e-9);
    let rates = sample.rates.unwrap();
    assert!((rates.heave_m_s + 2.0 * t.cos()).abs() < 1e-9);
    assert!((sample.accelerations.unwrap().heave_m_s2 + sample.heave_m).abs() < 1e-12);
}
