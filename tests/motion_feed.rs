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

/// The tests that run feeds and services in real time take turns: on a
/// 2-core machine, several of them at once delay each other's samples by
/// more than the bounds of the TSS1 comparison allow.
/// (A tokio mutex: the async tests hold it across their awaits. It is not
/// poisoned by a failing test.)
static REALTIME: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());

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
    let _turn = REALTIME.lock().await;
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
    let _turn = REALTIME.lock().await;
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
    let _turn = REALTIME.lock().await;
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
    let _turn = REALTIME.lock().await;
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

/// A real `cranetwin serve` (the binary beside motion-feed's: build it
/// with `cargo build -p cranetwin`), on a free HTTP port with its own
/// database and a Zenoh peer listening on a free loopback port, scouting
/// off. Killed on drop.
struct Serve {
    child: std::process::Child,
    base: String,
    zenoh_endpoint: String,
    dir: std::path::PathBuf,
    agent: ureq::Agent,
}

impl Serve {
    fn start(name: &str) -> Serve {
        use std::io::{BufRead, BufReader};
        let bin =
            std::path::Path::new(env!("CARGO_BIN_EXE_motion-feed")).with_file_name("cranetwin");
        assert!(
            bin.exists(),
            "build cranetwin first: cargo build -p cranetwin ({})",
            bin.display()
        );
        let dir = std::env::temp_dir().join(format!("cranetwin-e2e-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let zenoh_endpoint = format!("tcp/127.0.0.1:{}", free_loopback_port());
        let cfg = dir.join("zenoh.json5");
        std::fs::write(
            &cfg,
            bus::peer_config(std::slice::from_ref(&zenoh_endpoint), &[]).to_string(),
        )
        .unwrap();
        let mut child = Command::new(bin)
            .current_dir(&dir)
            .args(["serve", "--listen", "127.0.0.1:0", "--db"])
            .arg(dir.join("cranetwin.db"))
            .arg("--zenoh-config")
            .arg(&cfg)
            .env_remove("CRANETWIN_TOKEN")
            .env_remove("ZENOH_CONFIG")
            .env_remove("CRANETWIN_CONFIG")
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("start cranetwin serve");
        let (tx, rx) = std::sync::mpsc::channel();
        let stderr = child.stderr.take().unwrap();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                let _ = tx.send(line);
            }
        });
        let deadline = Instant::now() + Duration::from_secs(30);
        let base = loop {
            match rx.recv_timeout(deadline.saturating_duration_since(Instant::now())) {
                Ok(line) => {
                    if let Some(rest) = line.strip_prefix("cranetwin: listening on ") {
                        break rest.split_whitespace().next().unwrap().to_string();
                    }
                }
                Err(_) => {
                    let _ = child.kill();
                    panic!("cranetwin serve did not start");
                }
            }
        };
        let agent: ureq::Agent = ureq::Agent::config_builder()
            .http_status_as_error(false)
            .build()
            .into();
        Serve {
            child,
            base,
            zenoh_endpoint,
            dir,
            agent,
        }
    }

    fn reply(r: Result<ureq::http::Response<ureq::Body>, ureq::Error>) -> (u16, serde_json::Value) {
        let mut r = r.expect("HTTP request");
        let status = r.status().as_u16();
        let text = r
            .body_mut()
            .with_config()
            .limit(1 << 30)
            .read_to_string()
            .unwrap();
        let json = serde_json::from_str(&text).unwrap_or_else(|e| panic!("not JSON ({e}): {text}"));
        (status, json)
    }

    fn get(&self, path: &str) -> serde_json::Value {
        let (status, json) = Self::reply(self.agent.get(format!("{}{path}", self.base)).call());
        assert_eq!(status, 200, "GET {path}: {json}");
        json
    }

    fn post(&self, path: &str, body: &serde_json::Value, expect: u16) -> serde_json::Value {
        let r = self
            .agent
            .post(format!("{}{path}", self.base))
            .header("content-type", "application/json")
            .send(body.to_string());
        let (status, json) = Self::reply(r);
        assert_eq!(status, expect, "POST {path}: {json}");
        json
    }

    fn create_twin(&self, body: &serde_json::Value) -> String {
        self.post("/api/v1/twins", body, 201)["id"]
            .as_str()
            .unwrap()
            .to_owned()
    }

    fn transfer(&self, twin: &str, body: &serde_json::Value) -> String {
        self.post(&format!("/api/v1/twins/{twin}/transfers"), body, 202)["run_id"]
            .as_str()
            .unwrap()
            .to_owned()
    }

    fn wait_run(&self, run: &str, timeout: Duration) -> serde_json::Value {
        let deadline = Instant::now() + timeout;
        loop {
            let doc = self.get(&format!("/api/v1/runs/{run}"));
            if doc["status"] != "running" {
                return doc;
            }
            assert!(Instant::now() < deadline, "run {run} still running: {doc}");
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// The run's trajectory: column names and rows.
    fn trajectory(&self, run: &str) -> (Vec<String>, Vec<Vec<f64>>) {
        let t = self.get(&format!("/api/v1/runs/{run}/trajectory?format=json"));
        let columns = t["columns"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_str().unwrap().to_owned())
            .collect();
        let rows = t["rows"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| {
                r.as_array()
                    .unwrap()
                    .iter()
                    .map(|v| v.as_f64().unwrap_or(f64::NAN))
                    .collect()
            })
            .collect();
        (columns, rows)
    }
}

impl Drop for Serve {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

/// Max |a − b| per channel (rows matched by index, same times).
fn max_differences(columns: &[String], a: &[Vec<f64>], b: &[Vec<f64>]) -> Vec<(String, f64)> {
    assert_eq!(a.len(), b.len(), "row counts differ");
    for (ra, rb) in a.iter().zip(b) {
        assert!(
            (ra[0] - rb[0]).abs() < 1e-9,
            "times differ: {} {}",
            ra[0],
            rb[0]
        );
    }
    (1..columns.len())
        .map(|j| {
            let d = a
                .iter()
                .zip(b)
                .map(|(ra, rb)| (ra[j] - rb[j]).abs())
                .fold(0.0, f64::max);
            (columns[j].clone(), d)
        })
        .collect()
}

/// TSS1 over Zenoh, in real time, against the same sea given to the
/// service as a synthetic regular sea. The feed runs on Unix sea time, so
/// a run whose time 0 is at Unix time E sees `A sin(ω t + φ0 + ω E)`:
/// the synthetic twin gets those phases. See the report printed on
/// stderr for the measured differences.
#[test]
fn tss1_feed_over_zenoh_matches_the_equivalent_synthetic_sea() {
    let _turn = REALTIME.blocking_lock();
    let svc = Serve::start("tss1-synthetic");
    // The TwinCreate example, as the service serves it (the same as the
    // checked-in api/openapi.json: tests/service.rs holds them equal).
    let doc = svc.get("/api/v1/openapi.json");
    let example = doc["components"]["schemas"]["TwinCreate"]["example"].clone();
    let key = format!("tests/tss1-synthetic/{}", std::process::id());
    let (heave_a, heave_t) = (0.3, 6.0);
    let (roll_a, roll_t) = (2f64.to_radians(), 8.0);
    let (w_h, w_r) = (TAU / heave_t, TAU / roll_t);

    let sg = |window: u64| serde_json::json!({"kind": "savitzky_golay", "window": window});
    let sg15 = serde_json::json!({"heave": sg(15), "roll": sg(15), "pitch": sg(15), "yaw": sg(15)});
    // (name, rate estimator, playout delay in s); without one, an MRU
    // format takes the order-3 fit over 0.5 s.
    let estimators = [
        ("savitzky_golay_15", Some(sg15), 0.0),
        ("default", None, 0.0),
        ("default_delay_200ms", None, 0.2),
    ];
    let mut live_twins = Vec::new();
    for (name, estimator, delay_s) in &estimators {
        let mut sensor = serde_json::json!({"format": "tss1"});
        if let Some(e) = estimator {
            sensor["rate_estimator"] = e.clone();
        }
        let mut spec = example.clone();
        spec["name"] = serde_json::json!(format!("live {name}"));
        spec["motion"] = serde_json::json!({"kind": "zenoh", "key": key, "timeout_s": 1.0,
            "playout_delay_s": delay_s, "sensor": sensor});
        live_twins.push(svc.create_twin(&spec));
    }

    let mut feed = Command::new(env!("CARGO_BIN_EXE_motion-feed"))
        .args(["--key", &key, "--connect", &svc.zenoh_endpoint])
        .args([
            "--format",
            "tss1",
            "--unix-sea-time",
            "--rate-hz",
            "50",
            "--duration-s",
            "40",
        ])
        .args([
            "--heave-m",
            &heave_a.to_string(),
            "--heave-period-s",
            &heave_t.to_string(),
            "--heave-phase-rad",
            "0",
        ])
        .args([
            "--roll-rad",
            &roll_a.to_string(),
            "--roll-period-s",
            &roll_t.to_string(),
            "--roll-phase-rad",
            "0",
        ])
        .env_remove("ZENOH_CONFIG")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("start motion-feed");
    // Enough samples for the estimators to have filled their windows.
    let deadline = Instant::now() + Duration::from_secs(15);
    for twin in &live_twins {
        loop {
            let doc = svc.get(&format!("/api/v1/twins/{twin}"));
            if doc["feed"]["accepted"].as_u64().unwrap_or(0) >= 50 {
                break;
            }
            assert!(Instant::now() < deadline, "no TSS1 feed arrived: {doc}");
            std::thread::sleep(Duration::from_millis(100));
        }
    }
    let transfer = serde_json::json!({"target": {"y": 2.0}, "planner": {"kind": "smooth_step", "duration_s": 4.0}, "settle_s": 2.0});
    let live_runs: Vec<String> = live_twins
        .iter()
        .map(|t| svc.transfer(t, &transfer))
        .collect();
    let mut epochs = Vec::new();
    let mut extrapolated = Vec::new();
    for (run, (name, _, _)) in live_runs.iter().zip(&estimators) {
        let done = svc.wait_run(run, Duration::from_secs(30));
        assert_eq!(done["status"], "finished", "{done}");
        epochs.push(done["epoch_unix_s"].as_f64().expect("epoch_unix_s"));
        let feed = &done["metrics"]["feed"];
        eprintln!("live TSS1 ({name}): {feed}");
        extrapolated.push(
            feed["extrapolated_fraction"]
                .as_f64()
                .expect("feed metrics"),
        );
    }
    let _ = feed.kill();
    let _ = feed.wait();

    // The synthetic sea of a run starting at Unix time `epoch`, its time
    // shifted by `shift_s` (sea time t_run + E + shift), as a fast run.
    let fast = serde_json::json!({"target": {"y": 2.0}, "planner": {"kind": "smooth_step", "duration_s": 4.0}, "settle_s": 2.0, "pace": "fast"});
    let synthetic = |epoch: f64, shift_s: f64| -> (Vec<String>, Vec<Vec<f64>>) {
        let phase = |w: f64| (w * epoch).rem_euclid(TAU) + w * shift_s;
        let mut spec = example.clone();
        spec["name"] = serde_json::json!("synthetic");
        spec["motion"] = serde_json::json!({"kind": "regular", "waves": {
            "heave": [{"amplitude": heave_a, "angular_frequency_rad_s": w_h, "phase_rad": phase(w_h)}],
            "roll": [{"amplitude": roll_a, "angular_frequency_rad_s": w_r, "phase_rad": phase(w_r)}],
        }});
        let twin = svc.create_twin(&spec);
        let run = svc.transfer(&twin, &fast);
        let done = svc.wait_run(&run, Duration::from_secs(30));
        assert_eq!(done["status"], "finished", "{done}");
        svc.trajectory(&run)
    };

    // The bound, per channel. Positions, angles and the sway force follow
    // the sea's timing: TSS1 has no timestamp (the emulator's Zenoh put
    // carries its sender time, which the service takes; a sensor that
    // puts none is stamped on arrival), the pose past the newest sample is
    // extrapolated (one 20 ms sample period, more when samples arrive late
    // on a loaded host) and the estimator
    // lags (the window of 15 samples spans 0.28 s; its rate noise from
    // the 0.01° steps moves the sway loop as a lag would): DELAY_BUDGET_S
    // = 100 ms covers the three (60 ms was exceeded, ratio 1.19, in one of
    // two runs). Their bound is the trajectory's measured sensitivity to
    // that time shift (two synthetic runs 100 ms apart) × 2.25 (× 1.5 was
    // exceeded once, ratio 1.07, with every test binary running at once on
    // two cores; a sea shifted by 0.5 s still fails × 2.25 by 1.6-2.6×),
    // plus 0.1 % of the channel's range for the
    // 0.01° roll resolution. The hoist loop (l, e2) is driven by the heave
    // rate, which TSS1 does not carry: the estimator differentiates heave
    // quantised to 1 cm, so its bound is 2 cm (twice the resolution).
    // Rates and the hoist force (y_dot, l_dot, theta_dot, u_force_l) are
    // derivatives of quantised signals, amplified by the PID's kd: reported,
    // not asserted.
    const DELAY_BUDGET_S: f64 = 0.1;
    const TIMED: [&str; 5] = ["y", "theta", "sway_delta2_rad", "e1", "u_force_y"];
    const HOIST: [&str; 2] = ["l", "e2"];
    const HOIST_BOUND_M: f64 = 0.02;
    let (columns, reference) = synthetic(epochs[0], 0.0);
    let (_, shifted) = synthetic(epochs[0], DELAY_BUDGET_S);
    let sensitivity = max_differences(&columns, &reference, &shifted);
    let range = |j: usize| {
        let (lo, hi) = reference
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
                (lo.min(r[j]), hi.max(r[j]))
            });
        hi - lo
    };
    let bound: Vec<Option<f64>> = sensitivity
        .iter()
        .enumerate()
        .map(|(i, (c, s))| {
            if TIMED.contains(&c.as_str()) {
                Some(2.25 * s + 1e-3 * range(i + 1))
            } else if HOIST.contains(&c.as_str()) {
                Some(HOIST_BOUND_M)
            } else {
                None
            }
        })
        .collect();
    for c in TIMED.iter().chain(&HOIST) {
        assert!(
            columns.iter().any(|x| x == c),
            "no column {c} in {columns:?}"
        );
    }

    let report = |label: &str, d: &[(String, f64)]| {
        let worst = d
            .iter()
            .zip(&bound)
            .filter_map(|((_, x), b)| b.map(|b| x / b))
            .fold(0.0, f64::max);
        eprintln!("{label}: worst ratio to bound {worst:.3}");
        for ((c, x), b) in d.iter().zip(&bound) {
            match b {
                Some(b) => eprintln!("  {c:>18}: {x:.3e} (bound {b:.3e})"),
                None => eprintln!("  {c:>18}: {x:.3e} (not asserted)"),
            }
        }
        worst
    };
    let mut worst_live = Vec::new();
    for (i, (name, _, _)) in estimators.iter().enumerate() {
        let (cols, live) = svc.trajectory(&live_runs[i]);
        assert_eq!(cols, columns);
        let (_, same_sea) = if i == 0 {
            (columns.clone(), reference.clone())
        } else {
            synthetic(epochs[i], 0.0)
        };
        let d = max_differences(&columns, &live, &same_sea);
        worst_live.push((
            name,
            report(&format!("live TSS1 ({name}) vs synthetic"), &d),
        ));
    }
    // A deliberately wrong phase (the sea 0.5 s early) must break the bound.
    let (_, wrong) = synthetic(epochs[0], 0.5);
    let wrong_worst = report(
        "synthetic shifted 0.5 s vs synthetic",
        &max_differences(&columns, &wrong, &reference),
    );
    assert!(
        wrong_worst > 1.0,
        "a 0.5 s phase error stays within the bound ({wrong_worst})"
    );
    // Savitzky-Golay (window 15, order 2) tracks within the bound.
    assert!(
        worst_live[0].1 <= 1.0,
        "the live TSS1 run leaves the bound: {worst_live:?}"
    );
    // The default, an order-3 fit over 0.5 s, within half of it (measured
    // 0.13-0.21 with a fit over 25 samples; BENCHMARKS.md, "Live feeds
    // with a playout delay"). A prompt run steps up to a step after its
    // time (its clock on its step's grid) and so is sometimes between two
    // samples: while the track took Hermite segments there, this was
    // 0.20-0.53 and Savitzky-Golay 15 up to 1.02 (CI, 2026-12-24); with
    // the samples' local models blended, 0.13-0.17 and 0.26-0.32.
    assert!(
        worst_live[1].1 <= 0.5,
        "the live TSS1 run on the default estimator leaves half the bound: {worst_live:?}"
    );
    // The same 200 ms behind the feed (measured 0.11-0.13 over 25
    // samples). Its run time 0 stands for the sender's time 200 ms before
    // the transfer was planned (`epoch_unix_s`, which the synthetic sea is
    // lined up with): a run that was not behind its feed by that much
    // would be 200 ms off its sea, about 0.9 of the bound (twice the
    // 100 ms sensitivity, over 2.25 of it).
    assert!(
        worst_live[2].1 <= 0.5,
        "the delayed live TSS1 run leaves half the bound: {worst_live:?}"
    );
    // A run as late as its feed is past the newest sample at nearly every
    // step (0.99 measured; less when the workers lag the wall clock and a
    // sample comes before the run reaches its time); 200 ms behind a 50 Hz
    // feed on loopback, hardly ever (only when a sample comes over 180 ms
    // late).
    assert!(extrapolated[0] > 0.3, "{extrapolated:?}");
    assert!(extrapolated[2] < 0.05, "{extrapolated:?}");
}

/// Every MRU format the emulator speaks reaches a twin over Zenoh: the
/// twin decodes it (`motion.sensor.format`), takes the samples in order and
/// rejects none; a twin expecting another format rejects them all, with
/// the decoder's reason.
#[test]
fn every_mru_format_reaches_a_twin_over_zenoh() {
    let _turn = REALTIME.blocking_lock();
    let svc = Serve::start("mru-formats");
    let doc = svc.get("/api/v1/openapi.json");
    let example = doc["components"]["schemas"]["TwinCreate"]["example"].clone();
    for format in ["psxn", "phtro", "pashr", "kmb"] {
        let key = format!("tests/mru-formats/{}/{format}", std::process::id());
        let twin_for = |sensor_format: &str| {
            let mut spec = example.clone();
            spec["name"] = serde_json::json!(format!("{format} read as {sensor_format}"));
            spec["motion"] = serde_json::json!({"kind": "zenoh", "key": key, "sensor": {"format": sensor_format}});
            svc.create_twin(&spec)
        };
        let right = twin_for(format);
        let wrong = twin_for(if format == "kmb" { "tss1" } else { "kmb" });
        let status = Command::new(env!("CARGO_BIN_EXE_motion-feed"))
            .args(["--key", &key, "--connect", &svc.zenoh_endpoint])
            .args(["--format", format, "--rate-hz", "40", "--duration-s", "1.5"])
            .args(["--wait-for-subscriber-s", "5"])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .status()
            .unwrap();
        assert!(status.success(), "motion-feed --format {format}");
        std::thread::sleep(Duration::from_millis(300));
        let feed = |id: &str| svc.get(&format!("/api/v1/twins/{id}"))["feed"].clone();
        let ok = feed(&right);
        assert!(ok["accepted"].as_u64().unwrap() >= 40, "{format}: {ok}");
        assert_eq!(ok["rejected"], serde_json::json!({}), "{format}: {ok}");
        let bad = feed(&wrong);
        assert_eq!(bad["accepted"], 0, "{format} read as another format: {bad}");
        let rejected: u64 = bad["rejected"]
            .as_object()
            .unwrap()
            .values()
            .map(|v| v.as_u64().unwrap())
            .sum();
        // Every line is refused; a KM Binary decoder reports the bytes it
        // skipped, one rejection per kilobyte at most.
        assert!(rejected >= 1, "{format} read as another format: {bad}");
    }
}
