//! `motion-feed`: a motion-reference-unit (MRU) emulator. It publishes a
//! vessel's motion — heave, roll, pitch, yaw, their rates and
//! accelerations — one sample per Zenoh put, on `vessels/<vessel>/motion`
//! or any `--key`, in cranetwin's feed format (v1 JSON,
//! `cranetwin_api::feed`; the default) or, with `--format
//! tss1|psxn|phtro|pashr|kmb`, as the bytes a real MRU of that kind
//! sends (`cranetwin_mru::encode`, the format's documented conventions;
//! `docs/mru-formats.md`).
//!
//! The sea is regular (a sine per degree of freedom, default the thesis's
//! Sec. 5.3.4 sea) or irregular (`cranetwin-sea`: a PM, JONSWAP or
//! Torsethaugen spectrum or a WMO sea state, a heading, a vessel's RAOs,
//! a seed; see `sea.rs`). The sea time is the time since the start plus
//! `--phase-offset-s`, or with `--unix-sea-time` the sample's Unix time
//! (so a test can build the same sea for a run that starts at a known
//! Unix time).
//!
//! Flags for tests put faults into the stream. How they act per format:
//!
//! | flag | JSON | MRU formats |
//! |---|---|---|
//! | `--inject nan-every N` | heave `null` (malformed) | heave "not available": empty NMEA field (PSXN, PHTRO/PHLIN, PASHR), KMB invalid-heave bit; TSS1 has no such value and sends 0 |
//! | `--inject duplicate-every N` | the same bytes twice | the same bytes twice; a duplicate only for the timestamped formats (PASHR, KMB); TSS1, PSXN and PHTRO carry no time, the receiver stamps arrival, so it is a second sample |
//! | `--inject out-of-order-every N` | swapped with the next | swapped with the next; out of order only for PASHR and KMB (see above) |
//! | `--omit-rates` | no `rates`/`accelerations` | KMB sends its rate and acceleration fields as invalid; TSS1 sends vertical acceleration 0; others carry none anyway |
//! | `--status degraded\|invalid` | `status` | TSS1 status letter `f`/`u` (`F` ok), PSXN,20 quality codes 1/2, PASHR flags `1,2`/`0,0`, KMB reduced/invalid status bits; PHTRO has no status field (ignored) |
//! | `--stop-after-s S` | silent | silent |
//!
//! Zenoh: by default a peer that connects to `tcp/127.0.0.1:7447` (where
//! `cranetwin serve` listens), listens nowhere and never scouts; or any
//! configuration file (`--zenoh-config`, or `ZENOH_CONFIG` when no
//! endpoint flag is given).

mod publish;
mod sea;

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{anyhow, Context, Result};
use clap::parser::ValueSource;
use clap::{ArgAction, ArgMatches, Args, CommandFactory, FromArgMatches, Parser, ValueEnum};
use cranetwin_api::bus;
use cranetwin_api::feed::SampleStatus;
use cranetwin_dynamics::vessel::VesselMotion;
use cranetwin_mru::Format;
use cranetwin_sea::{SeaSpec, SpectrumSpec, VesselSpec};
use serde_json::{json, Value};

use publish::{Faults, FeedPlan};
use sea::{Harmonic, RegularSea};

#[derive(Debug, Parser)]
#[command(
    name = "motion-feed",
    version,
    about = "A motion-reference-unit emulator: publishes a vessel's motion on Zenoh in cranetwin's feed format (v1 JSON) or an MRU's own format (TSS1, PSXN, PHTRO, PASHR, KM Binary).",
    allow_negative_numbers = true
)]
struct Cli {
    /// Vessel name; the key is `vessels/<VESSEL>/motion` unless --key names another.
    #[arg(long, required_unless_present = "key", value_parser = key_chunk)]
    vessel: Option<String>,
    /// Zenoh key to publish on (default `vessels/<VESSEL>/motion`).
    #[arg(long)]
    key: Option<String>,
    /// Samples per second (0 < rate ≤ 1000).
    #[arg(long, default_value_t = 20.0, value_parser = rate_hz)]
    rate_hz: f64,
    /// Stop after this many seconds (default: run until SIGINT or SIGTERM).
    #[arg(long, value_parser = positive)]
    duration_s: Option<f64>,
    /// Go silent after this many seconds: no more samples, the session stays
    /// open until --duration-s or a signal (to test a receiver's feed timeout).
    #[arg(long, value_parser = positive)]
    stop_after_s: Option<f64>,
    /// Wire format: `json` (feed format v1) or an MRU format, one message
    /// per sample: tss1, psxn ($PSXN,20 + $PSXN,23), phtro ($PHLIN +
    /// $PHTRO), pashr, kmb (KM Binary datagram).
    #[arg(long, default_value = "json", value_parser = wire_format)]
    format: WireFormat,
    /// Seconds added to the elapsed time to give the sea time.
    #[arg(long, default_value_t = 0.0, value_parser = finite, conflicts_with = "unix_sea_time")]
    phase_offset_s: f64,
    /// The sea time of a sample is its Unix wall-clock time (s since
    /// 1970), not the time since the start: a receiver whose time 0 is at
    /// Unix time E sees the regular sea `A sin(2π t/T + φ0 + 2π E/T)`.
    #[arg(long)]
    unix_sea_time: bool,
    /// Send no rates and accelerations (the receiver must estimate them;
    /// KMB marks them invalid, TSS1 sends a vertical acceleration of 0).
    #[arg(long)]
    omit_rates: bool,
    /// Status in every sample (`invalid` samples are rejected by cranetwin).
    #[arg(long, value_enum, default_value_t = Status::Ok)]
    status: Status,
    /// Fault injection, repeatable: `nan-every N` (heave NaN, sent as
    /// null), `duplicate-every N` (put twice), `out-of-order-every N` (put
    /// after the next sample); hits samples N, 2N, ...; N ≥ 2.
    #[arg(long, num_args = 2, value_names = ["KIND", "N"], action = ArgAction::Append)]
    inject: Vec<String>,
    /// Before the first sample, wait up to this many seconds for a
    /// subscriber on the key (the clock starts after the wait).
    #[arg(long, value_parser = non_negative)]
    wait_for_subscriber_s: Option<f64>,

    /// Zenoh endpoint to connect to, repeatable (default tcp/127.0.0.1:7447
    /// when neither --connect nor --listen is given).
    #[arg(long, value_name = "ENDPOINT", help_heading = "Zenoh")]
    connect: Vec<String>,
    /// Zenoh endpoint to listen on, repeatable (default: none).
    #[arg(long, value_name = "ENDPOINT", help_heading = "Zenoh")]
    listen: Vec<String>,
    /// A Zenoh configuration file (JSON5) instead of --connect/--listen. The
    /// ZENOH_CONFIG environment variable names one when no endpoint flag is given.
    #[arg(long, value_name = "PATH", conflicts_with_all = ["connect", "listen"], help_heading = "Zenoh")]
    zenoh_config: Option<PathBuf>,
    /// Print the resolved settings (key, rate, sea, Zenoh configuration) as
    /// JSON on stdout and exit without opening a session.
    #[arg(long)]
    dry_run: bool,

    /// Sea model.
    #[arg(long, value_enum, default_value_t = SeaKind::Regular, help_heading = "Sea")]
    sea: SeaKind,
    #[command(flatten)]
    regular: RegularArgs,
    #[command(flatten)]
    irregular: IrregularArgs,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum SeaKind {
    /// A sine per degree of freedom.
    Regular,
    /// A wave spectrum and a vessel's RAOs (cranetwin-sea).
    Irregular,
}

/// `--format`: feed JSON or an MRU format (`None` is JSON).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct WireFormat(Option<Format>);

impl WireFormat {
    fn name(self) -> &'static str {
        self.0.map_or("json", Format::as_str)
    }
}

fn wire_format(s: &str) -> Result<WireFormat, String> {
    if s == "json" {
        return Ok(WireFormat(None));
    }
    s.parse::<Format>()
        .map(|f| WireFormat(Some(f)))
        .map_err(|_| format!("{s:?}: expected json, tss1, psxn, phtro, pashr or kmb"))
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum SpectrumKind {
    /// Pierson-Moskowitz.
    Pm,
    /// JONSWAP (peak enhancement --gamma, default 3.3).
    Jonswap,
    /// Torsethaugen two-peak (wind sea and swell).
    Torsethaugen,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum VesselModel {
    /// The supply vessel RAOs of cranetwin-sea.
    Supply,
    /// The barge RAOs of cranetwin-sea.
    Barge,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Status {
    Ok,
    Degraded,
    Invalid,
}

impl From<Status> for SampleStatus {
    fn from(s: Status) -> Self {
        match s {
            Status::Ok => SampleStatus::Ok,
            Status::Degraded => SampleStatus::Degraded,
            Status::Invalid => SampleStatus::Invalid,
        }
    }
}

/// `--sea regular`: `A sin(2π t/T + φ0)` per degree of freedom. Defaults:
/// the thesis's Sec. 5.3.4 sea, ζ = −2 sin t m, φ = 7° cos t, no pitch.
#[derive(Debug, Args)]
#[command(next_help_heading = "Regular sea (--sea regular)")]
struct RegularArgs {
    /// Heave amplitude, m.
    #[arg(long, default_value_t = THESIS.heave.amplitude, value_parser = finite)]
    heave_m: f64,
    /// Heave period, s.
    #[arg(long, default_value_t = THESIS.heave.period_s, value_parser = positive)]
    heave_period_s: f64,
    /// Heave phase at sea time 0, rad.
    #[arg(long, default_value_t = THESIS.heave.phase_rad, value_parser = finite)]
    heave_phase_rad: f64,
    /// Roll amplitude, rad.
    #[arg(long, default_value_t = THESIS.roll.amplitude, value_parser = finite)]
    roll_rad: f64,
    /// Roll period, s.
    #[arg(long, default_value_t = THESIS.roll.period_s, value_parser = positive)]
    roll_period_s: f64,
    /// Roll phase, rad.
    #[arg(long, default_value_t = THESIS.roll.phase_rad, value_parser = finite)]
    roll_phase_rad: f64,
    /// Pitch amplitude, rad.
    #[arg(long, default_value_t = THESIS.pitch.amplitude, value_parser = finite)]
    pitch_rad: f64,
    /// Pitch period, s.
    #[arg(long, default_value_t = THESIS.pitch.period_s, value_parser = positive)]
    pitch_period_s: f64,
    /// Pitch phase, rad.
    #[arg(long, default_value_t = THESIS.pitch.phase_rad, value_parser = finite)]
    pitch_phase_rad: f64,
}

const THESIS: RegularSea = RegularSea::THESIS_5_3_4;

const REGULAR_FLAGS: [&str; 9] = [
    "heave_m",
    "heave_period_s",
    "heave_phase_rad",
    "roll_rad",
    "roll_period_s",
    "roll_phase_rad",
    "pitch_rad",
    "pitch_period_s",
    "pitch_phase_rad",
];

/// `--sea irregular`: a `cranetwin_sea::SeaSpec` (long-crested).
#[derive(Debug, Args)]
#[command(next_help_heading = "Irregular sea (--sea irregular)")]
struct IrregularArgs {
    /// Wave spectrum.
    #[arg(long, value_enum, default_value_t = SpectrumKind::Pm, conflicts_with = "sea_state")]
    spectrum: SpectrumKind,
    /// Significant wave height Hs, m.
    #[arg(long, visible_alias = "hs", default_value_t = 2.0, value_parser = positive, conflicts_with = "sea_state")]
    hs_m: f64,
    /// Peak period Tp, s.
    #[arg(long, visible_alias = "tp", default_value_t = 8.0, value_parser = positive, conflicts_with = "sea_state")]
    tp_s: f64,
    /// JONSWAP peak enhancement γ (1 to 20; default 3.3).
    #[arg(long, value_parser = positive, conflicts_with = "sea_state")]
    gamma: Option<f64>,
    /// A WMO sea state code 0–9 instead of --spectrum/--hs-m/--tp-s.
    #[arg(long, value_parser = clap::value_parser!(u8).range(0..=9))]
    sea_state: Option<u8>,
    /// Direction the waves travel, degrees from the bow, counter-clockwise
    /// (towards port) positive: 0 following sea, 180 head sea.
    #[arg(long, default_value_t = 45.0, value_parser = finite, conflicts_with = "wave_heading_rad")]
    heading_deg: f64,
    /// The same in radians.
    #[arg(long, value_parser = finite)]
    wave_heading_rad: Option<f64>,
    /// The vessel whose RAOs turn waves into motion.
    #[arg(long, value_enum, default_value_t = VesselModel::Supply)]
    vessel_model: VesselModel,
    /// Seed of the phases (same seed, same sea).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Number of frequency components N.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u64).range(1..=10_000))]
    components: u64,
}

const IRREGULAR_FLAGS: [&str; 10] = [
    "spectrum",
    "hs_m",
    "tp_s",
    "gamma",
    "sea_state",
    "heading_deg",
    "wave_heading_rad",
    "vessel_model",
    "seed",
    "components",
];

fn parse_f64(s: &str) -> Result<f64, String> {
    s.parse::<f64>().map_err(|e| format!("{s:?}: {e}"))
}

fn finite(s: &str) -> Result<f64, String> {
    let v = parse_f64(s)?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{s:?} is not a finite number"))
    }
}

fn positive(s: &str) -> Result<f64, String> {
    let v = finite(s)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(format!("{s} is not positive"))
    }
}

fn non_negative(s: &str) -> Result<f64, String> {
    let v = finite(s)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("{s} is negative"))
    }
}

fn rate_hz(s: &str) -> Result<f64, String> {
    let v = positive(s)?;
    if v <= 1000.0 {
        Ok(v)
    } else {
        Err(format!("{s} Hz is above 1000 Hz"))
    }
}

fn key_chunk(s: &str) -> Result<String, String> {
    if bus::is_key_chunk(s) {
        Ok(s.to_owned())
    } else {
        Err(format!(
            "{s:?} is not a key chunk (letters, digits, '-', '_', '.'; at most 128)"
        ))
    }
}

fn from_command_line(matches: &ArgMatches, id: &str) -> bool {
    matches.value_source(id) == Some(ValueSource::CommandLine)
}

/// `--inject KIND N` pairs.
fn faults(values: &[String]) -> Result<Faults, String> {
    let mut faults = Faults::default();
    for pair in values.chunks(2) {
        let [kind, n] = pair else {
            return Err("--inject takes KIND N".into());
        };
        let n: u64 = n
            .parse()
            .ok()
            .filter(|n| *n >= 2)
            .ok_or_else(|| format!("--inject {kind} {n}: N must be an integer ≥ 2"))?;
        let slot = match kind.as_str() {
            "nan-every" => &mut faults.nan_every,
            "duplicate-every" => &mut faults.duplicate_every,
            "out-of-order-every" => &mut faults.out_of_order_every,
            other => {
                return Err(format!(
                    "--inject {other:?}: expected nan-every, duplicate-every or out-of-order-every"
                ))
            }
        };
        if slot.replace(n).is_some() {
            return Err(format!("--inject {kind} given twice"));
        }
    }
    Ok(faults)
}

/// The sea spec of `--sea irregular`.
fn sea_spec(i: &IrregularArgs) -> Result<SeaSpec> {
    let spectrum = match i.sea_state {
        Some(_) => None,
        None => {
            let kind = match i.spectrum {
                SpectrumKind::Pm => "pm",
                SpectrumKind::Jonswap => "jonswap",
                SpectrumKind::Torsethaugen => "torsethaugen",
            };
            Some(
                SpectrumSpec::from_parts(kind, i.hs_m, i.tp_s, i.gamma)
                    .map_err(|e| anyhow!("--spectrum {kind}: {e}"))?,
            )
        }
    };
    Ok(SeaSpec {
        spectrum,
        sea_state: i.sea_state,
        heading_rad: i.wave_heading_rad.unwrap_or(i.heading_deg.to_radians()),
        vessel: match i.vessel_model {
            VesselModel::Supply => VesselSpec::Supply,
            VesselModel::Barge => VesselSpec::Barge,
        },
        components: i.components as usize,
        seed: i.seed,
        ..SeaSpec::default()
    })
}

/// The sea the flags describe, with its description for the logs.
fn sea_of(cli: &Cli) -> Result<(Box<dyn VesselMotion + Send + Sync>, Value)> {
    match cli.sea {
        SeaKind::Regular => {
            let r = &cli.regular;
            let h = |amplitude, period_s, phase_rad| Harmonic {
                amplitude,
                period_s,
                phase_rad,
            };
            let sea = RegularSea {
                heave: h(r.heave_m, r.heave_period_s, r.heave_phase_rad),
                roll: h(r.roll_rad, r.roll_period_s, r.roll_phase_rad),
                pitch: h(r.pitch_rad, r.pitch_period_s, r.pitch_phase_rad),
            };
            let d = |h: &Harmonic| json!({"amplitude": h.amplitude, "period_s": h.period_s, "phase_rad": h.phase_rad});
            let describe = json!({
                "kind": "regular",
                "heave_m": d(&sea.heave),
                "roll_rad": d(&sea.roll),
                "pitch_rad": d(&sea.pitch),
            });
            Ok((Box::new(sea.waves()), describe))
        }
        SeaKind::Irregular => {
            let (sea, describe) = sea::irregular(&sea_spec(&cli.irregular)?)?;
            Ok((Box::new(sea), describe))
        }
    }
}

/// The Zenoh configuration and where it came from. Explicit flags win over
/// the environment: --zenoh-config, then --connect/--listen, then
/// ZENOH_CONFIG, then the loopback default.
fn zenoh_config(cli: &Cli) -> Result<(zenoh::Config, String)> {
    let from_file = |path: &PathBuf, origin: &str| -> Result<(zenoh::Config, String)> {
        let config = zenoh::Config::from_file(path)
            .map_err(|e| anyhow!("Zenoh configuration {}: {e}", path.display()))?;
        Ok((config, format!("{origin} {}", path.display())))
    };
    if let Some(path) = &cli.zenoh_config {
        return from_file(path, "file");
    }
    if cli.connect.is_empty() && cli.listen.is_empty() {
        if let Some(path) = std::env::var_os(zenoh::Config::DEFAULT_CONFIG_PATH_ENV) {
            return from_file(&PathBuf::from(path), "ZENOH_CONFIG");
        }
    }
    let connect = if cli.connect.is_empty() && cli.listen.is_empty() {
        vec![bus::DEFAULT_LISTEN.to_owned()]
    } else {
        cli.connect.clone()
    };
    let value = bus::peer_config(&cli.listen, &connect);
    let config = zenoh::Config::from_json5(&value.to_string())
        .map_err(|e| anyhow!("Zenoh configuration from --connect/--listen: {e}"))?;
    Ok((config, "peer, multicast and gossip scouting off".to_owned()))
}

fn endpoints(config: &zenoh::Config, what: &str) -> String {
    config
        .get_json(&format!("{what}/endpoints"))
        .unwrap_or_else(|_| "?".into())
}

fn seconds(s: Option<f64>) -> Option<Duration> {
    s.map(Duration::from_secs_f64)
}

/// Resolves when SIGINT or SIGTERM arrives.
async fn shutdown_signal() {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        match signal(SignalKind::terminate()) {
            Ok(mut term) => tokio::select! {
                _ = tokio::signal::ctrl_c() => {}
                _ = term.recv() => {}
            },
            Err(_) => {
                let _ = tokio::signal::ctrl_c().await;
            }
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
    }
}

fn main() -> Result<()> {
    cranetwin_dynamics::cpu::check().map_err(anyhow::Error::msg)?;
    let matches = Cli::command().get_matches();
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    let usage_error = |msg: String| -> ! {
        Cli::command()
            .error(clap::error::ErrorKind::ArgumentConflict, msg)
            .exit()
    };
    let other = match cli.sea {
        SeaKind::Regular => IRREGULAR_FLAGS.as_slice(),
        SeaKind::Irregular => REGULAR_FLAGS.as_slice(),
    };
    if let Some(flag) = other.iter().find(|id| from_command_line(&matches, id)) {
        usage_error(format!(
            "--{} does not apply to --sea {}",
            flag.replace('_', "-"),
            match cli.sea {
                SeaKind::Regular => "regular",
                SeaKind::Irregular => "irregular",
            }
        ));
    }
    let faults = faults(&cli.inject).unwrap_or_else(|e| usage_error(e));

    let key = match (&cli.key, &cli.vessel) {
        (Some(key), _) => key.clone(),
        (None, Some(vessel)) => bus::default_feed_key(vessel),
        (None, None) => unreachable!("clap requires --vessel or --key"),
    };
    zenoh::key_expr::KeyExpr::try_from(key.as_str()).map_err(|e| anyhow!("--key {key:?}: {e}"))?;
    if key.contains(['*', '$']) {
        usage_error(format!(
            "--key {key:?}: a feed publishes on one key, not a wildcard expression"
        ));
    }
    let (waves, sea) = sea_of(&cli).unwrap_or_else(|e| usage_error(format!("{e:#}")));
    let (config, origin) = zenoh_config(&cli)?;
    let plan = FeedPlan {
        key,
        rate_hz: cli.rate_hz,
        duration: seconds(cli.duration_s),
        stop_after: seconds(cli.stop_after_s),
        phase_offset_s: cli.phase_offset_s,
        unix_sea_time: cli.unix_sea_time,
        format: cli.format.0,
        omit_rates: cli.omit_rates,
        status: cli.status.into(),
        faults,
        wait_for_subscriber: seconds(cli.wait_for_subscriber_s),
    };

    if cli.dry_run {
        let settings = json!({
            "key": plan.key,
            "rate_hz": plan.rate_hz,
            "duration_s": cli.duration_s,
            "stop_after_s": cli.stop_after_s,
            "format": cli.format.name(),
            "phase_offset_s": plan.phase_offset_s,
            "unix_sea_time": plan.unix_sea_time,
            "omit_rates": plan.omit_rates,
            "status": plan.status,
            "inject": {
                "nan_every": faults.nan_every,
                "duplicate_every": faults.duplicate_every,
                "out_of_order_every": faults.out_of_order_every,
            },
            "sea": sea,
            "zenoh_origin": origin,
            "zenoh": serde_json::to_value(&config).context("the Zenoh configuration as JSON")?,
        });
        println!("{}", serde_json::to_string_pretty(&settings)?);
        return Ok(());
    }

    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the runtime")?;
    runtime.block_on(async move {
        let connect = endpoints(&config, "connect");
        let listen = endpoints(&config, "listen");
        let session = zenoh::open(config)
            .await
            .map_err(|e| anyhow!("opening the Zenoh session: {e}"))?;
        let describe_sea = sea["kind"].as_str().unwrap_or("?").to_owned();
        let summary = publish::run(
            &session,
            waves.as_ref(),
            &plan,
            shutdown_signal(),
            |origin_s| {
                eprintln!(
                    "motion-feed: publishing {} at {} Hz ({} format, {describe_sea} sea{}{}), zenoh {origin}, connect {connect}, listen {listen}, clock origin {origin_s:.6} s",
                    plan.key,
                    plan.rate_hz,
                    cli.format.name(),
                    if plan.unix_sea_time { " on Unix time" } else { "" },
                    if plan.omit_rates { ", no rates" } else { "" },
                );
            },
        )
        .await;
        // Close even after an error, so peers see the session leave.
        let closed = session.close().await;
        let summary = summary?;
        closed.map_err(|e| anyhow!("closing the Zenoh session: {e}"))?;
        let rate = summary
            .achieved_rate_hz()
            .map_or("-".to_owned(), |r| format!("{r:.2} Hz"));
        let matched = match summary.matched {
            Some(true) => ", subscriber matched",
            Some(false) => ", no subscriber matched before the first sample",
            None => "",
        };
        eprintln!(
            "motion-feed: sent {} samples in {} puts over {:.3} s ({rate}){matched}; injected nan {}, duplicate {}, out_of_order {}",
            summary.samples,
            summary.puts,
            summary.active_s,
            summary.faults.nan,
            summary.faults.duplicate,
            summary.faults.out_of_order,
        );
        Ok(())
    })
}
