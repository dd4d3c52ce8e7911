//! Command-line interface: argument parsing and dispatch.

use std::fs::File;
use std::io::{self, BufReader, Read, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, Subcommand};

use crate::reproduce::{self, Outcome};
use crate::{bench, model_cmd};

#[derive(Debug, Parser)]
#[command(
    name = "cranetwin",
    version,
    about = "Digital twins of cranes on moving vessels"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the twin service: REST on 127.0.0.1:8080, Zenoh peer on
    /// tcp/127.0.0.1:7447, SQLite in ./cranetwin.db (see README).
    Serve(crate::serve::config::ServeArgs),
    /// Print the service's OpenAPI 3.1 document (checked in at
    /// api/openapi.json).
    Openapi,
    /// Inspect a crane model's equations of motion.
    #[command(subcommand)]
    Model(ModelCommand),
    /// Measure speed.
    #[command(subcommand)]
    Bench(BenchCommand),
    /// Run a scenario file as fast as the machine allows; write the
    /// trajectory (CSV) and the metrics (JSON), print the metrics.
    Simulate {
        /// Scenario file (JSON), e.g. scenarios/4.4.4-afsmc-lab-gantry-2d.json.
        file: PathBuf,
        /// Directory for NAME.csv and NAME.metrics.json.
        #[arg(long, default_value = "out")]
        out: PathBuf,
    },
    /// Run the thesis scenarios of the reproduction manifest and write the
    /// report (thesis beside ours, figures as SVG); with --check, compare
    /// instead and exit 1 if anything is stale.
    Reproduce {
        /// Folder of the scenario files.
        #[arg(long, default_value = "scenarios")]
        scenarios: PathBuf,
        /// The manifest [default: SCENARIOS/reproduction.json].
        #[arg(long)]
        manifest: Option<PathBuf>,
        /// The report; its figures go to the folder of the same name beside
        /// it (docs/reproduction/).
        #[arg(long, default_value = "docs/reproduction.md")]
        out: PathBuf,
        /// Regenerate in memory and compare with the files on disk; change
        /// nothing.
        #[arg(long)]
        check: bool,
    },
    /// Write a seeded irregular sea as CSV: the wave elevation, or the
    /// vessel's motions with rates and accelerations (docs/sea.md).
    Sea(crate::sea_cmd::SeaArgs),
    /// Motion reference unit feeds.
    #[command(subcommand)]
    Feed(crate::feed_cmd::FeedCommand),
}

#[derive(Debug, Subcommand)]
pub enum ModelCommand {
    /// Read a JSON array of states and write it back with M (row-major), h,
    /// q̈ and the energies added to each element.
    Eval {
        /// Read from this file instead of standard input.
        #[arg(long)]
        input: Option<PathBuf>,
    },
    /// Read a JSON operating point and print the linear model A, B, D.
    Linearize {
        /// Read from this file instead of standard input.
        #[arg(long)]
        input: Option<PathBuf>,
    },
    /// Print a model's coordinates, actuators and thesis parameters (every
    /// model if no kind is given).
    Describe {
        /// Model kind, e.g. boom_3d.
        kind: Option<String>,
    },
}

#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Simulate a model under its documented exercise input with RK4 and
    /// print ns per right-hand side, ns per step and the real-time factor.
    Engine {
        /// Model kind, e.g. boom_3d.
        #[arg(long, default_value = "boom_3d")]
        model: String,
        /// Simulated duration, s.
        #[arg(long, default_value_t = 60.0)]
        seconds: f64,
        /// RK4 step, s (for dopri45: the output interval is the whole run).
        #[arg(long, default_value_t = 1e-3)]
        dt: f64,
        /// rk4 (fixed step, input held per step) or dopri45 (adaptive
        /// Dormand-Prince 5(4), input evaluated continuously).
        #[arg(long, default_value = "rk4")]
        integrator: String,
        /// Relative and absolute tolerance of dopri45.
        #[arg(long, default_value_t = 1e-8)]
        tol: f64,
    },
    /// The service's capacity: for each twin count, a fresh `cranetwin
    /// serve`, one paced transfer per twin (telemetry and storage at
    /// 20 Hz), lag, CPU and memory; prints the platform probe and a JSON array of counts.
    Service {
        /// Scenario whose model, controller and sea every twin takes.
        #[arg(long, default_value = "bench/service-boom-3d-smc2.json")]
        scenario: PathBuf,
        /// Twin counts, comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "100,200,300,400,500")]
        twins: Vec<usize>,
        /// Length of each run, s.
        #[arg(long, default_value_t = 60.0)]
        seconds: f64,
        /// Worker threads of the service [default: one per core].
        #[arg(long)]
        workers: Option<usize>,
        /// Wall time of the probes before the counts, s: the platform's
        /// hiccups (half of it), and the scenario stepped without the
        /// service on every core (all of it), once with one twin per core,
        /// then with the largest count's twins visited in turn, without
        /// pause and paced as the workers pace them, then those in groups
        /// stepped over SIMD lanes.
        #[arg(long, default_value_t = 10.0)]
        probe_seconds: f64,
        /// Start the service with `--no-lanes`: every twin stepped alone.
        #[arg(long)]
        no_lanes: bool,
        /// Payload masses FROM,TO in kg: twin `i` of N carries FROM +
        /// (TO − FROM)·i/(N − 1), as a fleet's cranes of one type carry
        /// different loads [default: every twin the scenario's payload].
        #[arg(long, value_delimiter = ',', value_name = "FROM,TO")]
        payload_range_kg: Option<Vec<f64>>,
    },
    /// Trajectory fetch over HTTP: a run of SECONDS stored at 20 Hz, then
    /// fetched decimated to 2,000 points, in full as JSON and as CSV.
    Trajectory {
        #[arg(long, default_value_t = 3600.0)]
        seconds: f64,
        #[arg(long, default_value_t = 5)]
        repeats: usize,
    },
}

fn read_input(path: Option<PathBuf>) -> anyhow::Result<String> {
    let mut s = String::new();
    match path {
        Some(p) => {
            BufReader::new(File::open(&p).with_context(|| format!("opening {}", p.display()))?)
                .read_to_string(&mut s)
                .with_context(|| format!("reading {}", p.display()))?
        }
        None => io::stdin()
            .read_to_string(&mut s)
            .context("reading standard input")?,
    };
    Ok(s)
}

pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    let stdout = io::stdout();
    let mut out = stdout.lock();
    match cli.command {
        Command::Serve(args) => {
            drop(out);
            crate::serve::serve(&args)?;
        }
        Command::Openapi => {
            write!(out, "{}", crate::serve::routes::openapi_json())?;
        }
        Command::Model(ModelCommand::Eval { input }) => {
            let text = read_input(input)?;
            let (doc, failures) = model_cmd::eval(&text)?;
            writeln!(out, "{}", serde_json::to_string_pretty(&doc)?)?;
            if failures > 0 {
                eprintln!(
                    "cranetwin: {failures} element(s) could not be evaluated; see their \"error\""
                );
                return Ok(ExitCode::from(1));
            }
        }
        Command::Model(ModelCommand::Linearize { input }) => {
            let text = read_input(input)?;
            let doc = model_cmd::linearize(&text)?;
            writeln!(out, "{}", serde_json::to_string_pretty(&doc)?)?;
        }
        Command::Model(ModelCommand::Describe { kind }) => {
            let doc = model_cmd::describe(kind.as_deref())?;
            writeln!(out, "{}", serde_json::to_string_pretty(&doc)?)?;
        }
        Command::Simulate { file, out: dir } => {
            let text = read_input(Some(file.clone()))?;
            let (metrics, faulted) = crate::simulate::simulate(&text, &dir)
                .with_context(|| format!("scenario {}", file.display()))?;
            writeln!(out, "{}", serde_json::to_string_pretty(&metrics)?)?;
            if faulted {
                eprintln!("cranetwin: the run faulted; see \"fault\" in the metrics");
                return Ok(ExitCode::from(1));
            }
        }
        Command::Reproduce {
            scenarios,
            manifest,
            out: report,
            check,
        } => {
            let opts = reproduce::Options {
                scenarios,
                manifest,
                out: report,
                check,
            };
            match reproduce::reproduce(&opts)? {
                Outcome::Written(w) => {
                    for p in &w.changed {
                        writeln!(out, "wrote {}", p.display())?;
                    }
                    for p in &w.removed {
                        writeln!(out, "removed {}", p.display())?;
                    }
                    writeln!(
                        out,
                        "{} file(s) written, {} unchanged, {} removed",
                        w.changed.len(),
                        w.unchanged,
                        w.removed.len()
                    )?;
                }
                Outcome::UpToDate { files } => {
                    writeln!(out, "up to date: {files} file(s)")?;
                }
                Outcome::Stale(problems) => {
                    for p in &problems {
                        eprintln!("{p}");
                    }
                    eprintln!(
                        "cranetwin: the reproduction is out of date; run \
                         `cargo run --release -p cranetwin -- reproduce` and commit the result"
                    );
                    return Ok(ExitCode::from(1));
                }
            }
        }
        Command::Sea(args) => {
            drop(out);
            crate::sea_cmd::run(&args)?;
        }
        Command::Feed(crate::feed_cmd::FeedCommand::Parse(args)) => {
            let summary = crate::feed_cmd::parse(&args, io::stdin().lock(), &mut out)?;
            eprintln!("{summary}");
        }
        Command::Bench(BenchCommand::Engine {
            model,
            seconds,
            dt,
            integrator,
            tol,
        }) => {
            let report = bench::engine(&model, seconds, dt, &integrator, tol)?;
            writeln!(out, "{}", serde_json::to_string_pretty(&report)?)?;
        }
        Command::Bench(BenchCommand::Service {
            scenario,
            twins,
            seconds,
            workers,
            probe_seconds,
            no_lanes,
            payload_range_kg,
        }) => {
            if !(seconds.is_finite() && seconds >= 2.0) {
                anyhow::bail!("--seconds must be at least 2, got {seconds}");
            }
            let payloads_kg = match payload_range_kg.as_deref() {
                None => None,
                Some(&[from, to])
                    if from.is_finite() && from > 0.0 && to.is_finite() && to >= from =>
                {
                    Some((from, to))
                }
                Some(v) => anyhow::bail!(
                    "--payload-range-kg must be two finite masses > 0, FROM ≤ TO, got {v:?}"
                ),
            };
            if !(probe_seconds.is_finite() && probe_seconds > 0.0) {
                anyhow::bail!("--probe-seconds must be positive, got {probe_seconds}");
            }
            let platform = crate::bench_service::platform_hiccups(probe_seconds / 2.0);
            eprintln!("{}", serde_json::to_string(&platform)?);
            use crate::bench_service::{physics_only, ProbeMode};
            let physics = physics_only(&scenario, probe_seconds, 1, ProbeMode::Flat)?;
            eprintln!("{}", serde_json::to_string(&physics)?);
            // The largest count's twins spread over the cores as the
            // workers hold them, each visited in turn; then paced as the
            // workers pace them.
            let threads = physics.threads.max(1);
            let per_thread = twins.iter().max().map_or(1, |n| n.div_ceil(threads));
            let interleaved = physics_only(&scenario, probe_seconds, per_thread, ProbeMode::Flat)?;
            eprintln!("{}", serde_json::to_string(&interleaved)?);
            let paced = physics_only(&scenario, probe_seconds, per_thread, ProbeMode::Paced)?;
            eprintln!("{}", serde_json::to_string(&paced)?);
            // The same twins in groups stepped over lanes, as the workers
            // step them (without --no-lanes).
            let lanes = cranetwin_twin::LANES;
            let in_lanes = physics_only(
                &scenario,
                probe_seconds,
                per_thread.div_ceil(lanes) * lanes,
                ProbeMode::FlatInLanes,
            )?;
            eprintln!("{}", serde_json::to_string(&in_lanes)?);
            let points = crate::bench_service::capacity(
                &scenario,
                &twins,
                seconds,
                workers,
                !no_lanes,
                payloads_kg,
            )?;
            // The largest count that kept real time (by each criterion),
            // among those tried.
            let largest = |ok: fn(&crate::bench_service::CapacityPoint) -> bool| {
                points.iter().filter(|p| ok(p)).map(|p| p.twins).max()
            };
            let report = serde_json::json!({
                "platform": platform,
                "physics_only": physics,
                "physics_interleaved": interleaved,
                "physics_paced": paced,
                "physics_interleaved_in_lanes": in_lanes,
                "largest_twins_keeping_real_time": largest(|p| p.keeps_real_time),
                "largest_twins_strict": largest(|p| p.strict_keeps_real_time),
                "largest_twins_fresh": largest(|p| p.fresh_keeps_real_time),
                "payload_range_kg": payloads_kg.map(|(a, b)| [a, b]),
                "counts": points,
            });
            writeln!(out, "{}", serde_json::to_string_pretty(&report)?)?;
        }
        Command::Bench(BenchCommand::Trajectory { seconds, repeats }) => {
            if !(seconds.is_finite() && seconds >= 1.0) || repeats == 0 {
                anyhow::bail!("--seconds must be at least 1 and --repeats at least 1");
            }
            let report = crate::bench_service::trajectory_fetch(seconds, repeats)?;
            writeln!(out, "{}", serde_json::to_string_pretty(&report)?)?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
