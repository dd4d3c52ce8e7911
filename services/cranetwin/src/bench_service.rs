//! `cranetwin bench service`: the service's capacity. For each twin count
//! N it starts a fresh `cranetwin serve` (this binary, its own temporary
//! database, loopback ports), creates N twins from a scenario file (model,
//! controller, sea), starts one transfer per twin paced to the wall clock,
//! and samples the service's `/metrics` and `/proc` once a second: the
//! largest lag of a twin behind the wall clock after its batch and the
//! longest it waited for its worker, the batches that ended more than a
//! control period behind, CPU (cores) and resident memory; over the whole
//! run and over the steady window (every twin running, from 2 s after the
//! ramp of HTTP requests to 1 s before the first run ends). Telemetry
//! (Zenoh, 20 Hz per twin) and storage (20 Hz per twin) are on, as in
//! production; nobody subscribes to the telemetry.
//!
//! **What "keeps real time" can mean here.** Before the counts, a probe
//! spins one thread per core for a few seconds and records the gaps between
//! consecutive clock reads: on this virtual machine the host takes a vCPU
//! away for up to ~100 ms a few times a second (steal time), whatever runs
//! in the guest. No program here can keep every batch within a 1 ms control
//! period, so the strict criterion (`strict_keeps_real_time`: no batch in
//! the steady window ended more than one control period behind) fails once
//! a window is long and busy enough to catch one of those gaps mid-batch
//! (every count of 300 and more over 60 s; 20 twins over 6 s passed it),
//! and then measures the platform, not the service. `keeps_real_time` asks instead
//! that no run faulted and that at least 99.9 % of the steady window's
//! batches ended within one control period of the wall clock (a platform
//! gap costs about one late batch; an overloaded worker makes every batch
//! late); the largest lag is reported beside the probe's largest gap.
//! Both read a twin's lag at the end of its batch, when it has caught up.
//! `fresh_keeps_real_time` asks as well that the twins spent at most 0.1 %
//! of their time more than a telemetry period (50 ms) behind between their
//! batches (`steady_stale_fraction`): near saturation a stall of the host
//! puts every twin of a worker behind, and the backlog drains at 1 − load,
//! so twins can be seconds behind between batches while almost every
//! batch still ends on time (BENCHMARKS.md). A twin that far behind
//! publishes its state later than its subscribers' next message is due,
//! and notices a live feed gone silent that much late. The share is
//! weighed by time, as a late batch is not: a wait of seconds counts for
//! its seconds, one brief stall of the host for little.
//!
//! A second probe (`physics_only`) steps the same scenario in this process
//! on every core with nothing else running: the twins the physics and
//! control alone would keep in real time on this machine today. The speed
//! of this virtual machine varies from day to day (the same binary ran
//! 1.5-2 × slower on 2026-12-16 than on 2026-12-15), so the service's
//! figures are read against this one, taken in the same run. It runs
//! three times: with one twin per core (`physics_only`); with the largest
//! count's twins spread over the cores and each visited in turn for the
//! steps a worker's tick spans, as the workers visit them
//! (`physics_interleaved`: what stepping
//! many twins costs the memory hierarchy); and with those twins paced to
//! the wall clock at the workers' tick, asleep in between
//! (`physics_paced`: what pacing costs), all before any of the service's
//! own work.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use serde::Serialize;
use serde_json::{json, Value};

#[derive(Debug, Serialize)]
pub struct CapacityPoint {
    pub twins: usize,
    pub seconds: f64,
    pub control_period_s: f64,
    /// Largest lag of any twin behind the wall clock after its batch, s.
    pub max_lag_s: f64,
    /// Largest time a twin waited for its worker, s.
    pub max_staleness_s: f64,
    /// Paced batches that ended more than one control period behind.
    pub late_batches: u64,
    /// Time to create the transfers over HTTP, s (the ramp).
    pub ramp_s: f64,
    /// Length of the steady window the `steady_*` figures cover, s. Zero
    /// when there was none: the ramp outlasted the runs less 3 s (an
    /// overloaded count); the count then fails, with nothing measured.
    pub steady_window_s: f64,
    /// The same, in the steady window: every twin running, from 2 s after
    /// the ramp to 1 s before the first run ends.
    pub steady_max_lag_s: f64,
    pub steady_max_staleness_s: f64,
    pub steady_late_batches: u64,
    /// Paced batches that took a step in the steady window.
    pub steady_batches: u64,
    /// `steady_late_batches / steady_batches`.
    pub steady_late_fraction: f64,
    pub faulted_runs: usize,
    /// No run faulted, and at most [`LATE_FRACTION_LIMIT`] of the steady
    /// batches were late.
    pub keeps_real_time: bool,
    /// No run faulted, and no steady batch was late.
    pub strict_keeps_real_time: bool,
    /// In the steady window, the share of the twins' time they spent more
    /// than a telemetry period (50 ms) behind the wall clock between their
    /// batches (`cranetwin_stale_twin_seconds_total` over twins × window).
    pub steady_stale_fraction: f64,
    /// [`Self::keeps_real_time`], and the twins stale for at most
    /// [`LATE_FRACTION_LIMIT`] of their time: the lag between batches,
    /// which the late batches do not see (a worker that falls behind after
    /// a stall of the host catches each twin up within its batch, so its
    /// batches end on time while its twins wait seconds).
    pub fresh_keeps_real_time: bool,
    /// Mean CPU over the run, in cores (2 = both cores of this machine).
    pub cpu_cores: f64,
    pub rss_mib: f64,
    pub steps_per_s: f64,
    /// Of the steps, the share whose plant stages ran over SIMD lanes
    /// (`cranetwin_lane_steps_total`; 0 with `--no-lanes`).
    pub lane_step_fraction: f64,
    /// Of the steps, the share whose controller took its nominal pass
    /// over lanes (`cranetwin_control_lane_steps_total`): the 2-SMC of the
    /// bench samples every step, so about `lane_step_fraction`.
    pub control_lane_step_fraction: f64,
    pub store_commit_mean_ms: f64,
    /// In the steady window, the workers' busy wall time over their
    /// count and the window (`cranetwin_worker_busy_seconds_total`):
    /// 1 is saturated.
    pub steady_worker_load: f64,
    /// In the steady window, a worker's busy wall time per step, µs:
    /// stepping with everything around it (recording, telemetry, the
    /// twins' data coming back into cache, time the host took the vCPU),
    /// to read against the probe's `us_per_step` of the bare stepping.
    pub steady_worker_us_per_step: f64,
}

/// The share of late batches a count that keeps real time may have.
pub const LATE_FRACTION_LIMIT: f64 = 1e-3;

/// What the platform does to a thread that never sleeps.
#[derive(Debug, Serialize)]
pub struct PlatformHiccups {
    pub threads: usize,
    pub seconds: f64,
    /// The largest gap between two consecutive clock reads, s.
    pub max_gap_s: f64,
    /// Gaps longer than 1 ms, per thread and second.
    pub gaps_over_1ms_per_s: f64,
}

/// Spins one thread per core for `seconds` and records the gaps between
/// consecutive clock reads (what jHiccup measures).
pub fn platform_hiccups(seconds: f64) -> PlatformHiccups {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let span = Duration::from_secs_f64(seconds);
    let handles: Vec<_> = (0..threads)
        .map(|_| {
            std::thread::spawn(move || {
                let start = Instant::now();
                let mut prev = start;
                let (mut max_gap, mut over) = (Duration::ZERO, 0u64);
                loop {
                    let now = Instant::now();
                    let gap = now - prev;
                    prev = now;
                    max_gap = max_gap.max(gap);
                    if gap > Duration::from_millis(1) {
                        over += 1;
                    }
                    if now - start >= span {
                        return (max_gap, over);
                    }
                }
            })
        })
        .collect();
    let (mut max_gap, mut over) = (Duration::ZERO, 0u64);
    for h in handles {
        let (g, o) = h.join().unwrap_or((Duration::ZERO, 0));
        max_gap = max_gap.max(g);
        over += o;
    }
    PlatformHiccups {
        threads,
        seconds,
        max_gap_s: max_gap.as_secs_f64(),
        gaps_over_1ms_per_s: over as f64 / (threads as f64 * seconds),
    }
}

/// The bench scenario stepped in this process with nothing else — no
/// HTTP, Zenoh, store or pacing — on every core at once: what the physics
/// and control alone allow on this machine today, measured in the same run
/// as the service so the service's own overhead can be read off.
///
/// With one twin per thread, its state stays in the core's caches. With
/// many, each thread visits its twins in turn for the steps a tick
/// spans, as a worker does at its 2 ms tick, so every visit brings a
/// twin's state back from further away: the difference between the two
/// is what the memory hierarchy costs, not the service. Paced, the
/// threads also sleep between ticks as the workers do: what is left
/// between that and the service is the service's own work.
#[derive(Debug, Serialize)]
pub struct PhysicsOnly {
    pub threads: usize,
    /// Twins each thread steps in turn.
    pub twins_per_thread: usize,
    /// Paced to the wall clock at the workers' tick (else without pause).
    pub paced: bool,
    /// The twins stepped in groups of [`cranetwin_twin::LANES`], the
    /// plant's stages over SIMD lanes ([`cranetwin_twin::step_lanes`]).
    pub in_lanes: bool,
    pub seconds: f64,
    /// Steps per second over all threads.
    pub steps_per_s: f64,
    /// Busy wall time over the threads' wall time (1 without pacing).
    pub load: f64,
    /// Busy wall time of one step on one core, µs.
    pub us_per_step: f64,
    /// Twins one step per `us_per_step` on every core would keep in real
    /// time at the scenario's step.
    pub twins_at_real_time: f64,
}

/// The bench scenario's file, with its path in the error.
fn scenario_text(path: &Path) -> anyhow::Result<String> {
    std::fs::read_to_string(path).with_context(|| path.display().to_string())
}

/// How [`physics_only`] drives its twins.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProbeMode {
    /// Each twin in turn for the steps one worker tick spans (what a
    /// worker takes per visit when it keeps up), without pause.
    Flat,
    /// As a worker does: every [`crate::serve::scheduler::TICK`] each twin
    /// up to the wall clock (from its own start), then asleep until the
    /// next tick.
    Paced,
    /// As `Flat`, the twins in groups of [`cranetwin_twin::LANES`]
    /// stepped together ([`cranetwin_twin::step_lanes`]), as the workers
    /// group them.
    FlatInLanes,
}

/// Steps fresh copies of `scenario_path`'s run on one thread per core for
/// about `seconds` of wall time, `twins_per_thread` of them per thread
/// visited in turn (a run that ends is started again).
pub fn physics_only(
    scenario_path: &Path,
    seconds: f64,
    twins_per_thread: usize,
    mode: ProbeMode,
) -> anyhow::Result<PhysicsOnly> {
    let scenario: cranetwin_twin::Scenario =
        serde_json::from_str(&scenario_text(scenario_path)?).context("invalid scenario")?;
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let span = Duration::from_secs_f64(seconds);
    let step_s = scenario.step_s;
    let twins_per_thread = twins_per_thread.max(1);
    let tick = crate::serve::scheduler::TICK;
    let steps_per_visit = ((tick.as_secs_f64() / step_s).round() as usize).max(1);
    let handles: Vec<_> = (0..threads)
        .map(|_| {
            let scenario = scenario.clone();
            std::thread::spawn(move || -> anyhow::Result<(u64, Duration, Duration)> {
                let start = Instant::now();
                // A twin: its run, its row, and when it started (s).
                let fresh = || -> anyhow::Result<_> {
                    let run = cranetwin_twin::stepper(&scenario, None)?;
                    let row = vec![0.0; run.layout().columns.len()];
                    Ok((run, row, start.elapsed().as_secs_f64()))
                };
                let mut twins = (0..twins_per_thread)
                    .map(|_| fresh())
                    .collect::<anyhow::Result<Vec<_>>>()?;
                let (mut steps, mut next_clock) = (0u64, 1000u64);
                let mut busy = Duration::ZERO;
                loop {
                    let visit = Instant::now();
                    let now_s = start.elapsed().as_secs_f64();
                    if mode == ProbeMode::FlatInLanes {
                        use cranetwin_twin::{step_lanes_of, StepStatus, LANES};
                        let mut groups = twins.chunks_exact_mut(LANES);
                        for group in &mut groups {
                            for _ in 0..steps_per_visit {
                                let group: &mut [_; LANES] =
                                    group.try_into().expect("chunks of LANES");
                                let step = step_lanes_of(group, |t| (&mut *t.0, &mut t.1[..]));
                                steps += LANES as u64;
                                for (twin, status) in group.iter_mut().zip(step.status) {
                                    match status {
                                        StepStatus::Continue => {}
                                        StepStatus::Finished => *twin = fresh()?,
                                        StepStatus::Faulted => anyhow::bail!(
                                            "the bench scenario faulted: {:?}",
                                            twin.0.fault()
                                        ),
                                    }
                                }
                            }
                        }
                        if !groups.into_remainder().is_empty() {
                            anyhow::bail!("twins per thread must be a multiple of {LANES}");
                        }
                    }
                    for twin in twins.iter_mut().filter(|_| mode != ProbeMode::FlatInLanes) {
                        let mut k = 0;
                        loop {
                            let due = match mode {
                                ProbeMode::Flat | ProbeMode::FlatInLanes => k < steps_per_visit,
                                ProbeMode::Paced => twin.0.t() <= now_s - twin.2,
                            };
                            if !due {
                                break;
                            }
                            k += 1;
                            steps += 1;
                            match twin.0.step(&mut twin.1) {
                                cranetwin_twin::StepStatus::Continue => {}
                                cranetwin_twin::StepStatus::Finished => {
                                    *twin = fresh()?;
                                    break;
                                }
                                cranetwin_twin::StepStatus::Faulted => {
                                    anyhow::bail!(
                                        "the bench scenario faulted: {:?}",
                                        twin.0.fault()
                                    )
                                }
                            }
                        }
                    }
                    match mode {
                        // The clock is read about once per 1 000 steps.
                        ProbeMode::Flat | ProbeMode::FlatInLanes => {
                            if steps >= next_clock {
                                next_clock = steps + 1000;
                                if start.elapsed() >= span {
                                    let wall = start.elapsed();
                                    return Ok((steps, wall, wall));
                                }
                            }
                        }
                        ProbeMode::Paced => {
                            let spent = visit.elapsed();
                            busy += spent;
                            if start.elapsed() >= span {
                                return Ok((steps, busy, start.elapsed()));
                            }
                            if spent < tick {
                                std::thread::sleep(tick - spent);
                            }
                        }
                    }
                }
            })
        })
        .collect();
    let (mut steps, mut busy, mut walls) = (0u64, Duration::ZERO, Duration::ZERO);
    for h in handles {
        let (n, b, w) = h
            .join()
            .map_err(|_| anyhow::anyhow!("a physics thread panicked"))??;
        steps += n;
        busy += b;
        walls += w;
    }
    let seconds = walls.as_secs_f64() / threads as f64;
    let us_per_step = 1e6 * busy.as_secs_f64() / steps.max(1) as f64;
    Ok(PhysicsOnly {
        threads,
        twins_per_thread,
        paced: mode == ProbeMode::Paced,
        in_lanes: mode == ProbeMode::FlatInLanes,
        seconds,
        steps_per_s: steps as f64 / seconds,
        load: busy.as_secs_f64() / walls.as_secs_f64(),
        us_per_step,
        twins_at_real_time: threads as f64 * step_s / (1e-6 * us_per_step),
    })
}

struct Child_ {
    child: Child,
    base: String,
}

impl Drop for Child_ {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn free_port() -> anyhow::Result<u16> {
    Ok(std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port())
}

fn start(dir: &Path, workers: Option<usize>, lanes: bool) -> anyhow::Result<Child_> {
    let zenoh = dir.join("zenoh.json5");
    let cfg = cranetwin_api::bus::peer_config(&[format!("tcp/127.0.0.1:{}", free_port()?)], &[]);
    std::fs::write(&zenoh, cfg.to_string())?;
    let mut cmd = Command::new(std::env::current_exe()?);
    cmd.args(["serve", "--listen", "127.0.0.1:0", "--db"])
        .arg(dir.join("bench.db"))
        .arg("--zenoh-config")
        .arg(&zenoh)
        .env_remove("CRANETWIN_TOKEN")
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    if let Some(w) = workers {
        cmd.args(["--workers", &w.to_string()]);
    }
    if !lanes {
        cmd.arg("--no-lanes");
    }
    let mut child = cmd.spawn().context("start cranetwin serve")?;
    let stderr = child.stderr.take().context("stderr")?;
    let mut lines = BufReader::new(stderr).lines();
    let base = loop {
        match lines.next() {
            Some(Ok(line)) => {
                if let Some(rest) = line.strip_prefix("cranetwin: listening on ") {
                    break rest
                        .split_whitespace()
                        .next()
                        .unwrap_or_default()
                        .to_string();
                }
            }
            _ => bail!("cranetwin serve exited before listening"),
        }
    };
    // Keep draining its log so it never blocks on a full pipe.
    std::thread::spawn(move || for _ in lines {});
    Ok(Child_ { child, base })
}

fn agent() -> ureq::Agent {
    ureq::Agent::config_builder()
        .http_status_as_error(false)
        .build()
        .into()
}

fn post(agent: &ureq::Agent, url: &str, body: &Value) -> anyhow::Result<Value> {
    let mut r = agent
        .post(url)
        .header("content-type", "application/json")
        .send(body.to_string())?;
    let status = r.status().as_u16();
    let text = r.body_mut().read_to_string()?;
    if status >= 300 {
        bail!("POST {url}: {status} {text}");
    }
    Ok(serde_json::from_str(&text)?)
}

fn get_text(agent: &ureq::Agent, url: &str) -> anyhow::Result<String> {
    Ok(agent
        .get(url)
        .call()?
        .body_mut()
        .with_config()
        .limit(1 << 31)
        .read_to_string()?)
}

fn metric(text: &str, name: &str) -> f64 {
    text.lines()
        .find(|l| l.starts_with(name) && l[name.len()..].starts_with(' '))
        .and_then(|l| l.rsplit(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or(0.0)
}

/// CPU ticks (user + system) and resident memory of a process.
fn proc_stats(pid: u32) -> (f64, f64) {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    // Fields after the command name in parentheses.
    let after = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks = f.get(11).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0)
        + f.get(12).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    let rss_kib = status
        .lines()
        .find(|l| l.starts_with("VmRSS:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse::<f64>().ok())
        .unwrap_or(0.0);
    // USER_HZ is 100 on Linux.
    (ticks / 100.0, rss_kib / 1024.0)
}

/// The twin document and transfer of the scenario.
fn twin_and_transfer(scenario: &Value, seconds: f64) -> anyhow::Result<(Value, Value)> {
    let motion = match scenario["sea"]["kind"].as_str() {
        Some("regular") => json!({"kind": "regular", "waves": scenario["sea"]["waves"]}),
        _ => json!({"kind": "still"}),
    };
    let twin = json!({
        "name": "bench", "vessel": "bench",
        "model": scenario["model"], "initial_q": scenario["initial"]["q"], "motion": motion,
        "controller": scenario["controller"], "step_s": scenario.get("step_s").cloned().unwrap_or(json!(0.001)),
        "record_hz": 20.0, "telemetry_hz": 20.0,
    });
    // Move the first actuated coordinate a little: a transfer that keeps
    // the controller busy for the whole run.
    let kind = scenario["model"]["kind"].as_str().context("model.kind")?;
    let plant = cranetwin_dynamics::spec::ModelSpec::thesis(kind)
        .context("model kind")?
        .build()
        .map_err(|e| anyhow::anyhow!("{e:?}"))?;
    let (i, c) = plant
        .coordinates()
        .iter()
        .enumerate()
        .find(|(_, c)| c.actuated)
        .context("an actuated coordinate")?;
    let here = scenario["initial"]["q"][i].as_f64().unwrap_or(0.0);
    let step = if c.unit == "rad" { 0.1 } else { 1.0 };
    let transfer = json!({"target": {c.name: here + step}, "planner": {"kind": "smooth_step", "duration_s": seconds / 2.0},
                          "settle_s": seconds / 2.0, "pace": "realtime"});
    Ok((twin, transfer))
}

/// Where twin `i` of `n` sits in a spread from 0 to 1.
fn spread(i: usize, n: usize) -> f64 {
    if n > 1 {
        i as f64 / (n - 1) as f64
    } else {
        0.0
    }
}

/// The twin document with this payload mass, its other parameters kept.
fn with_payload(doc: &Value, kg: f64) -> Value {
    let mut doc = doc.clone();
    let params = &mut doc["model"]["params"];
    if !params.is_object() {
        *params = json!({});
    }
    params["payload_mass_kg"] = json!(kg);
    doc
}

pub fn capacity(
    scenario_path: &Path,
    counts: &[usize],
    seconds: f64,
    workers: Option<usize>,
    lanes: bool,
    payloads_kg: Option<(f64, f64)>,
) -> anyhow::Result<Vec<CapacityPoint>> {
    let scenario: Value = serde_json::from_str(&scenario_text(scenario_path)?)?;
    let control_period_s = scenario["controller"]["period_s"].as_f64().unwrap_or(1e-3);
    let (twin_doc, transfer) = twin_and_transfer(&scenario, seconds)?;
    let mut out = Vec::new();
    for &n in counts {
        let dir: PathBuf = std::env::temp_dir().join(format!(
            "cranetwin-bench-service-{}-{n}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir)?;
        let svc = start(&dir, workers, lanes)?;
        let agent = agent();
        let mut twins = Vec::with_capacity(n);
        for i in 0..n {
            let doc = match payloads_kg {
                None => twin_doc.clone(),
                Some((from, to)) => with_payload(&twin_doc, from + (to - from) * spread(i, n)),
            };
            let t = post(&agent, &format!("{}/api/v1/twins", svc.base), &doc)?;
            twins.push(t["id"].as_str().unwrap_or_default().to_string());
        }
        let pid = svc.child.id();
        let (cpu0, _) = proc_stats(pid);
        let wall0 = Instant::now();
        let mut runs = Vec::with_capacity(n);
        for id in &twins {
            let r = post(
                &agent,
                &format!("{}/api/v1/twins/{id}/transfers", svc.base),
                &transfer,
            )?;
            runs.push(r["run_id"].as_str().unwrap_or_default().to_string());
        }
        let mut max_lag: f64 = 0.0;
        let mut max_stale: f64 = 0.0;
        let mut rss: f64 = 0.0;
        let ramp_s = wall0.elapsed().as_secs_f64();
        let m0 = get_text(&agent, &format!("{}/metrics", svc.base))?;
        let steps0 = metric(&m0, "cranetwin_steps_total");
        let lane_steps0 = metric(&m0, "cranetwin_lane_steps_total");
        let control_lane_steps0 = metric(&m0, "cranetwin_control_lane_steps_total");
        // The steady window: from 2 s after the last transfer started to
        // 1 s before the first one ends, all twins running.
        let (steady_from, steady_to) = (ramp_s + 2.0, seconds - 1.0);
        let (mut steady_lag, mut steady_stale) = (0.0f64, 0.0f64);
        let mut late_window: Option<(f64, f64, f64, f64)> = None;
        // (t, busy s, steps) at the first and last steady sample.
        let mut busy_window: Option<(f64, f64, f64, f64, f64, f64)> = None;
        // Stale twin-seconds at the first and last steady sample.
        let mut stale_window: Option<(f64, f64)> = None;
        // Sample once a second while the runs last.
        while wall0.elapsed().as_secs_f64() < seconds + 1.0 {
            std::thread::sleep(Duration::from_secs(1));
            let m = get_text(&agent, &format!("{}/metrics", svc.base))?;
            let t = wall0.elapsed().as_secs_f64();
            let (lag, stale) = (
                metric(&m, "cranetwin_realtime_lag_seconds"),
                metric(&m, "cranetwin_realtime_staleness_seconds"),
            );
            max_lag = max_lag.max(lag);
            max_stale = max_stale.max(stale);
            // A gauge covers the second before it is read.
            if t - 1.0 >= steady_from && t <= steady_to {
                steady_lag = steady_lag.max(lag);
                steady_stale = steady_stale.max(stale);
                let busy = metric(&m, "cranetwin_worker_busy_seconds_total");
                let steps = metric(&m, "cranetwin_steps_total");
                busy_window = Some(match busy_window {
                    None => (t, t, busy, busy, steps, steps),
                    Some((t0, _, b0, _, s0, _)) => (t0, t, b0, busy, s0, steps),
                });
                let stale_s = metric(&m, "cranetwin_stale_twin_seconds_total");
                stale_window = Some(match stale_window {
                    None => (stale_s, stale_s),
                    Some((a, _)) => (a, stale_s),
                });
                let late = metric(&m, "cranetwin_late_batches_total");
                let batches = metric(&m, "cranetwin_paced_batches_total");
                late_window = Some(match late_window {
                    None => (late, late, batches, batches),
                    Some((a, _, c, _)) => (a, late, c, batches),
                });
            }
            rss = rss.max(proc_stats(pid).1);
            if metric(&m, "cranetwin_runs_active") == 0.0 {
                break;
            }
        }
        // Wait for the stragglers of an overloaded count.
        let deadline = Instant::now() + Duration::from_secs_f64(seconds * 4.0 + 30.0);
        loop {
            let m = get_text(&agent, &format!("{}/metrics", svc.base))?;
            if metric(&m, "cranetwin_runs_active") == 0.0 || Instant::now() > deadline {
                break;
            }
            std::thread::sleep(Duration::from_millis(500));
        }
        let wall = wall0.elapsed().as_secs_f64();
        let (cpu1, _) = proc_stats(pid);
        let m = get_text(&agent, &format!("{}/metrics", svc.base))?;
        let late = metric(&m, "cranetwin_late_batches_total") as u64;
        let steps = metric(&m, "cranetwin_steps_total") - steps0;
        let lane_steps = metric(&m, "cranetwin_lane_steps_total") - lane_steps0;
        let control_lane_steps =
            metric(&m, "cranetwin_control_lane_steps_total") - control_lane_steps0;
        let commits = metric(&m, "cranetwin_store_commit_seconds_count");
        let commit_sum = metric(&m, "cranetwin_store_commit_seconds_sum");
        let mut faulted = 0;
        for r in &runs {
            let doc: Value =
                serde_json::from_str(&get_text(&agent, &format!("{}/api/v1/runs/{r}", svc.base))?)?;
            if doc["status"] != "finished" {
                faulted += 1;
            }
        }
        let steady_late = late_window.map(|(a, b, _, _)| (b - a) as u64).unwrap_or(0);
        let steady_batches = late_window.map(|(_, _, c, d)| (d - c) as u64).unwrap_or(0);
        let late_fraction = if steady_batches > 0 {
            steady_late as f64 / steady_batches as f64
        } else {
            1.0
        };
        let workers_n = metric(&m, "cranetwin_workers").max(1.0);
        let (load, us_per_step) = match busy_window {
            Some((t0, t1, b0, b1, s0, s1)) if t1 > t0 && s1 > s0 => (
                (b1 - b0) / ((t1 - t0) * workers_n),
                (b1 - b0) * 1e6 / (s1 - s0),
            ),
            _ => (0.0, 0.0),
        };
        let steady_window_s = match busy_window {
            Some((t0, t1, ..)) => t1 - t0,
            None => 0.0,
        };
        if steady_window_s <= 0.0 {
            eprintln!(
                "{n} twins: no steady window, which runs from 2 s after the last transfer started (at {ramp_s:.1} s) to 1 s before the runs end (at {seconds} s): the count fails, unmeasured"
            );
        }
        // The twins' time over the same samples as the load.
        let stale_fraction = match (busy_window, stale_window) {
            (Some((t0, t1, ..)), Some((a, b))) if t1 > t0 => (b - a) / (n as f64 * (t1 - t0)),
            _ => 1.0,
        };
        let point = CapacityPoint {
            twins: n,
            seconds,
            control_period_s,
            max_lag_s: max_lag,
            max_staleness_s: max_stale,
            ramp_s,
            steady_window_s,
            steady_max_lag_s: steady_lag,
            steady_max_staleness_s: steady_stale,
            steady_late_batches: steady_late,
            steady_batches,
            steady_late_fraction: late_fraction,
            late_batches: late,
            faulted_runs: faulted,
            keeps_real_time: faulted == 0
                && steady_batches > 0
                && late_fraction <= LATE_FRACTION_LIMIT,
            strict_keeps_real_time: faulted == 0
                && steady_batches > 0
                && steady_lag <= control_period_s,
            steady_stale_fraction: stale_fraction,
            fresh_keeps_real_time: faulted == 0
                && steady_batches > 0
                && late_fraction <= LATE_FRACTION_LIMIT
                && stale_fraction <= LATE_FRACTION_LIMIT,
            cpu_cores: (cpu1 - cpu0) / wall,
            rss_mib: rss,
            steps_per_s: steps / wall,
            lane_step_fraction: if steps > 0.0 { lane_steps / steps } else { 0.0 },
            control_lane_step_fraction: if steps > 0.0 {
                control_lane_steps / steps
            } else {
                0.0
            },
            store_commit_mean_ms: if commits > 0.0 {
                commit_sum / commits * 1e3
            } else {
                0.0
            },
            steady_worker_load: load,
            steady_worker_us_per_step: us_per_step,
        };
        eprintln!("{}", serde_json::to_string(&point)?);
        out.push(point);
        drop(svc);
        let _ = std::fs::remove_dir_all(&dir);
    }
    Ok(out)
}

#[derive(Debug, Serialize)]
pub struct FetchReport {
    pub simulated_s: f64,
    pub samples: u64,
    pub channels: usize,
    /// Wall time of the one-hour simulation, s.
    pub simulate_wall_s: f64,
    /// Median over the repeats, ms, through HTTP.
    pub decimated_2000_json_ms: f64,
    pub full_json_ms: f64,
    pub full_csv_ms: f64,
    pub full_csv_bytes: usize,
    pub database_bytes: u64,
}

fn timed(agent: &ureq::Agent, url: &str, repeats: usize) -> anyhow::Result<(f64, usize)> {
    let mut times = Vec::with_capacity(repeats);
    let mut bytes = 0;
    for _ in 0..repeats {
        let t0 = Instant::now();
        let text = get_text(agent, url)?;
        times.push(t0.elapsed().as_secs_f64() * 1e3);
        bytes = text.len();
    }
    times.sort_by(f64::total_cmp);
    Ok((times[times.len() / 2], bytes))
}

/// A run of `seconds` stored at 20 Hz (a simulation through the API, as
/// fast as it goes), then its trajectory fetched over HTTP: decimated to
/// 2,000 points, in full as JSON and as CSV.
pub fn trajectory_fetch(seconds: f64, repeats: usize) -> anyhow::Result<FetchReport> {
    let dir = std::env::temp_dir().join(format!("cranetwin-bench-fetch-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir)?;
    let svc = start(&dir, None, true)?;
    let agent = agent();
    // The 2-D offshore gantry under PID holding its load on the thesis's
    // chapter-5 sea, 1 ms steps, every 50th step stored.
    let scenario = json!({
        "name": "one-hour", "model": {"kind": "gantry_2d"}, "initial": {"q": [0.0, 7.0, 0.0]},
        "duration_s": seconds, "step_s": 0.001, "record_every": 50,
        "sea": {"kind": "regular", "waves": {
            "heave": [{"amplitude": 0.02, "angular_frequency_rad_s": 1.25, "phase_rad": 0.0}],
            "roll": [{"amplitude": 0.05, "angular_frequency_rad_s": 1.0, "phase_rad": 0.0}]}},
        "reference": [{"kind": "hold", "value": 0.0}, {"kind": "hold", "value": 7.0}, {"kind": "hold", "value": 0.0}],
        "controller": {"period_s": 0.01, "law": {"kind": "pid", "gains": [
            {"kp": 40000.0, "ki": 1000.0, "kd": 30000.0}, {"kp": 400000.0, "ki": 10000.0, "kd": 200000.0}]}}
    });
    let t0 = Instant::now();
    let accepted = post(
        &agent,
        &format!("{}/api/v1/simulations", svc.base),
        &json!({"scenario": scenario, "pace": "fast"}),
    )?;
    let run = accepted["run_id"].as_str().unwrap_or_default().to_string();
    let doc = loop {
        let doc: Value = serde_json::from_str(&get_text(
            &agent,
            &format!("{}/api/v1/runs/{run}", svc.base),
        )?)?;
        if doc["status"] != "running" {
            break doc;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let simulate_wall_s = t0.elapsed().as_secs_f64();
    if doc["status"] != "finished" {
        bail!("the one-hour run ended {}", doc["status"]);
    }
    let base = format!("{}/api/v1/runs/{run}/trajectory", svc.base);
    let (decimated, _) = timed(&agent, &format!("{base}?max_points=2000"), repeats)?;
    let (full_json, _) = timed(&agent, &base, repeats)?;
    let (full_csv, csv_bytes) = timed(&agent, &format!("{base}?format=csv"), repeats)?;
    let database_bytes = ["bench.db", "bench.db-wal"]
        .iter()
        .filter_map(|f| std::fs::metadata(dir.join(f)).ok())
        .map(|m| m.len())
        .sum();
    let report = FetchReport {
        simulated_s: doc["simulated_s"].as_f64().unwrap_or(0.0),
        samples: doc["sample_count"].as_u64().unwrap_or(0),
        channels: doc["columns"].as_array().map(|c| c.len()).unwrap_or(0),
        simulate_wall_s,
        decimated_2000_json_ms: decimated,
        full_json_ms: full_json,
        full_csv_ms: full_csv,
        full_csv_bytes: csv_bytes,
        database_bytes,
    };
    drop(svc);
    let _ = std::fs::remove_dir_all(&dir);
    Ok(report)
}

#[cfg(test)]
mod tests {
    use cranetwin_twin::{run_scenario, Scenario};
    use serde_json::json;

    /// `--payload-range-kg`: the first twin carries FROM, the last TO, the
    /// others evenly between; the model's other parameters stay.
    #[test]
    fn payloads_spread_from_the_first_twin_to_the_last() {
        assert_eq!(super::spread(0, 1), 0.0);
        let kg: Vec<f64> = (0..5)
            .map(|i| 8.0e3 + 4.0e3 * super::spread(i, 5))
            .collect();
        assert_eq!(kg, [8.0e3, 9.0e3, 10.0e3, 11.0e3, 12.0e3]);
        let bare = json!({"model": {"kind": "boom_3d"}, "name": "t"});
        assert_eq!(
            super::with_payload(&bare, 9.0e3),
            json!({"model": {"kind": "boom_3d", "params": {"payload_mass_kg": 9.0e3}}, "name": "t"})
        );
        let given = json!({"model": {"kind": "boom_3d", "params": {"boom_length_m": 22.0}}});
        assert_eq!(
            super::with_payload(&given, 9.0e3)["model"]["params"],
            json!({"boom_length_m": 22.0, "payload_mass_kg": 9.0e3})
        );
    }

    /// The capacity bench's scenarios (`bench/service-*.json`, any of them a
    /// `--scenario`) parse and run: their first second, without a fault.
    #[test]
    fn every_bench_scenario_runs() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bench");
        let mut seen = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            if !(name.starts_with("service-") && name.ends_with(".json")) {
                continue;
            }
            let mut scenario: Scenario =
                serde_json::from_str(&std::fs::read_to_string(&path).unwrap())
                    .unwrap_or_else(|e| panic!("{name}: {e}"));
            scenario.duration_s = 1.0;
            let run = run_scenario(&scenario).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(run.fault.is_none(), "{name}: {:?}", run.fault);
            seen += 1;
        }
        assert!(
            seen >= 3,
            "only {seen} bench scenarios in {}",
            dir.display()
        );
    }
}
