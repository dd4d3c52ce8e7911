//! The service's configuration: embedded defaults, then a TOML file
//! (`--config PATH` or `CRANETWIN_CONFIG`), then the environment
//! (`CRANETWIN_LISTEN`, `CRANETWIN_DB`, `ZENOH_CONFIG`, `CRANETWIN_TOKEN`,
//! `CRANETWIN_WORKERS`), then the command line; each overrides the one
//! before.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::Duration;

use serde::Deserialize;

/// `cranetwin serve` flags.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ServeArgs {
    /// A TOML file with any of: listen, db, zenoh_config, token, workers,
    /// step_in_lanes, max_body_bytes, header_read_timeout_s, max_connections,
    /// max_connections_per_client, max_simulations, max_twins,
    /// trajectory_budget_values.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// HTTP address [default: 127.0.0.1:8080].
    #[arg(long)]
    pub listen: Option<String>,
    /// SQLite file, created if missing [default: ./cranetwin.db].
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// A Zenoh configuration file (JSON5) instead of the embedded default
    /// (peer on tcp/127.0.0.1:7447, no multicast scouting).
    #[arg(long)]
    pub zenoh_config: Option<PathBuf>,
    /// Worker threads stepping the twins [default: one per core].
    #[arg(long)]
    pub workers: Option<usize>,
    /// Step every run alone, never four of one plant together over SIMD
    /// lanes (the same numbers either way; lanes are faster).
    #[arg(long)]
    pub no_lanes: bool,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileConfig {
    listen: Option<String>,
    db: Option<PathBuf>,
    zenoh_config: Option<PathBuf>,
    token: Option<String>,
    workers: Option<usize>,
    step_in_lanes: Option<bool>,
    max_body_bytes: Option<usize>,
    header_read_timeout_s: Option<f64>,
    max_connections: Option<usize>,
    max_connections_per_client: Option<usize>,
    max_simulations: Option<usize>,
    max_twins: Option<usize>,
    trajectory_budget_values: Option<usize>,
}

/// The resolved configuration.
#[derive(Debug, Clone)]
pub struct ServeConfig {
    pub listen: SocketAddr,
    pub db: PathBuf,
    pub zenoh_config: Option<PathBuf>,
    /// Bearer token for mutating requests; required beyond loopback.
    pub token: Option<String>,
    pub workers: usize,
    /// Workers step runs of one plant and pace four at a time, the plant
    /// over SIMD lanes (`cranetwin_twin::step_lanes`); the same numbers as
    /// alone.
    pub step_in_lanes: bool,
    pub max_body_bytes: usize,
    /// Time a client has to send a request's headers (serve/http.rs).
    pub header_read_timeout: Duration,
    /// HTTP connections served at once.
    pub max_connections: usize,
    /// HTTP connections one client (an IPv4 address or an IPv6 /64) may
    /// hold at once; one more is answered `429` and closed (serve/http.rs).
    pub max_connections_per_client: usize,
    /// Simulations (`POST /api/v1/simulations`) running at once.
    pub max_simulations: usize,
    /// Twins the service hosts; creating one more is `409`.
    pub max_twins: usize,
    /// Values (rows × channels) the trajectory answers in flight may hold
    /// together; one answer takes at most this many.
    pub trajectory_budget_values: usize,
}

pub const DEFAULT_LISTEN: &str = "127.0.0.1:8080";
pub const DEFAULT_DB: &str = "cranetwin.db";
/// Large enough for an hour of replayed motion at 10 Hz.
pub const DEFAULT_MAX_BODY: usize = 8 * 1024 * 1024;
/// hyper's own default once a timer is given.
pub const DEFAULT_HEADER_READ_TIMEOUT_S: f64 = 30.0;
/// Far more than dashboards and scripts open, far fewer than the
/// process's descriptors (SQLite, Zenoh and the listener need some).
pub const DEFAULT_MAX_CONNECTIONS: usize = 512;
/// An eighth of [`DEFAULT_MAX_CONNECTIONS`]: a dashboard with an SSE
/// stream per twin on screen, or a script with a wide pool, fits; one
/// client that opens streams without end cannot hold every connection
/// (which would leave the others waiting in the backlog). Behind a
/// reverse proxy every client has the proxy's address: set it to
/// `max_connections` there.
pub const DEFAULT_MAX_CONNECTIONS_PER_CLIENT: usize = 64;
/// Simulations share the workers with the twins' paced runs (which go
/// first): this many at once each still get a useful slice of two cores,
/// and a script that posts in a loop cannot queue work without end.
pub const DEFAULT_MAX_SIMULATIONS: usize = 64;
/// Several times what two cores keep in real time (300-500 running twins
/// of the capacity bench), for fleets of mostly idle twins; bounded
/// because each twin holds its document and feed buffers in memory (a
/// replayed series up to `max_body_bytes`), and a script that creates in a
/// loop must not take the service's memory.
pub const DEFAULT_MAX_TWINS: usize = 2_000;
/// Two of the largest answers (2·10⁷ values each), 320 MB as f64: a burst
/// of large fetches queues instead of taking the service's memory.
pub const DEFAULT_TRAJECTORY_BUDGET_VALUES: usize = 40_000_000;

fn env(name: &str) -> Option<String> {
    std::env::var(name).ok().filter(|v| !v.is_empty())
}

impl ServeConfig {
    pub fn resolve(args: &ServeArgs) -> Result<ServeConfig, String> {
        let file_path = args
            .config
            .clone()
            .or_else(|| env("CRANETWIN_CONFIG").map(PathBuf::from));
        let file = match &file_path {
            Some(p) => read_file(p)?,
            None => FileConfig::default(),
        };
        let listen = args
            .listen
            .clone()
            .or_else(|| env("CRANETWIN_LISTEN"))
            .or(file.listen)
            .unwrap_or_else(|| DEFAULT_LISTEN.to_string());
        let listen = listen_address(&listen)?;
        let db = args
            .db
            .clone()
            .or_else(|| env("CRANETWIN_DB").map(PathBuf::from))
            .or(file.db)
            .unwrap_or_else(|| PathBuf::from(DEFAULT_DB));
        let zenoh_config = args
            .zenoh_config
            .clone()
            .or_else(|| env("ZENOH_CONFIG").map(PathBuf::from))
            .or(file.zenoh_config);
        let token = env("CRANETWIN_TOKEN").or(file.token);
        let workers = args
            .workers
            .or_else(|| env("CRANETWIN_WORKERS").and_then(|w| w.parse().ok()))
            .or(file.workers)
            .unwrap_or_else(|| {
                std::thread::available_parallelism()
                    .map(|n| n.get())
                    .unwrap_or(1)
            });
        if workers == 0 || workers > 256 {
            return Err(format!("workers must be 1 to 256, got {workers}"));
        }
        if !listen.ip().is_loopback() && token.is_none() {
            return Err(format!(
                "listening on {listen} (beyond loopback) needs a bearer token: set CRANETWIN_TOKEN or `token` in the config file"
            ));
        }
        if let Some(t) = &token {
            if t.len() < 16 {
                return Err("the bearer token must have at least 16 characters".into());
            }
        }
        let header_read_timeout_s = file
            .header_read_timeout_s
            .unwrap_or(DEFAULT_HEADER_READ_TIMEOUT_S);
        if !(header_read_timeout_s.is_finite() && (0.1..=3600.0).contains(&header_read_timeout_s)) {
            return Err(format!(
                "header_read_timeout_s must be 0.1 to 3600 s, got {header_read_timeout_s}"
            ));
        }
        let max_connections = bounded(
            "max_connections",
            file.max_connections,
            DEFAULT_MAX_CONNECTIONS,
            1..=65_536,
        )?;
        let max_connections_per_client = bounded(
            "max_connections_per_client",
            file.max_connections_per_client,
            DEFAULT_MAX_CONNECTIONS_PER_CLIENT,
            1..=65_536,
        )?;
        let max_simulations = bounded(
            "max_simulations",
            file.max_simulations,
            DEFAULT_MAX_SIMULATIONS,
            1..=4096,
        )?;
        let max_twins = bounded("max_twins", file.max_twins, DEFAULT_MAX_TWINS, 1..=100_000)?;
        let trajectory_budget_values = bounded(
            "trajectory_budget_values",
            file.trajectory_budget_values,
            DEFAULT_TRAJECTORY_BUDGET_VALUES,
            1_000..=1_000_000_000,
        )?;
        Ok(ServeConfig {
            listen,
            db,
            zenoh_config,
            token,
            workers,
            step_in_lanes: !args.no_lanes && file.step_in_lanes.unwrap_or(true),
            max_body_bytes: file.max_body_bytes.unwrap_or(DEFAULT_MAX_BODY),
            header_read_timeout: Duration::from_secs_f64(header_read_timeout_s),
            max_connections,
            max_connections_per_client,
            max_simulations,
            max_twins,
            trajectory_budget_values,
        })
    }
}

/// A count from the file (or its default), within `range`; the error
/// names the key.
fn bounded(
    key: &str,
    value: Option<usize>,
    default: usize,
    range: std::ops::RangeInclusive<usize>,
) -> Result<usize, String> {
    let v = value.unwrap_or(default);
    if range.contains(&v) {
        Ok(v)
    } else {
        Err(format!(
            "{key} must be {} to {}, got {v}",
            range.start(),
            range.end()
        ))
    }
}

fn read_file(p: &Path) -> Result<FileConfig, String> {
    let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
    toml::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))
}

/// `IP:port`, or `host:port` resolved (`localhost:8080`): the first IPv4
/// address the name has, else the first address, so that `localhost`
/// listens where the Zenoh defaults do.
fn listen_address(text: &str) -> Result<SocketAddr, String> {
    if let Ok(a) = text.parse::<SocketAddr>() {
        return Ok(a);
    }
    use std::net::ToSocketAddrs;
    let found: Vec<SocketAddr> = text
        .to_socket_addrs()
        .map_err(|e| format!("listen address {text:?}: {e}"))?
        .collect();
    found
        .iter()
        .find(|a| a.is_ipv4())
        .or(found.first())
        .copied()
        .ok_or_else(|| format!("listen address {text:?}: the name has no address"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_loopback_and_a_local_file() {
        let c = ServeConfig::resolve(&ServeArgs::default()).unwrap();
        assert_eq!(c.listen.to_string(), DEFAULT_LISTEN);
        assert_eq!(c.db, PathBuf::from(DEFAULT_DB));
        assert!(c.workers >= 1);
    }

    #[test]
    fn beyond_loopback_needs_a_token_and_files_are_strict() {
        let args = ServeArgs {
            listen: Some("0.0.0.0:8080".into()),
            ..Default::default()
        };
        if std::env::var("CRANETWIN_TOKEN").is_err() {
            let e = ServeConfig::resolve(&args).unwrap_err();
            assert!(e.contains("token"), "{e}");
        }
        let dir = std::env::temp_dir().join(format!("cranetwin-config-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("bad.toml");
        std::fs::write(&f, "listen = \"127.0.0.1:9\"\nport = 3\n").unwrap();
        let e = ServeConfig::resolve(&ServeArgs {
            config: Some(f.clone()),
            ..Default::default()
        })
        .unwrap_err();
        assert!(e.contains("port"), "{e}");
        std::fs::write(&f, "listen = \"127.0.0.1:9\"\nworkers = 3\n").unwrap();
        let c = ServeConfig::resolve(&ServeArgs {
            config: Some(f),
            ..Default::default()
        })
        .unwrap();
        assert_eq!(c.listen.port(), 9);
        assert_eq!(c.workers, 3);
    }

    #[test]
    fn limits_out_of_range_are_refused_by_name() {
        let dir = std::env::temp_dir().join(format!("cranetwin-limits-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("limits.toml");
        let resolve = |text: &str| {
            std::fs::write(&f, text).unwrap();
            ServeConfig::resolve(&ServeArgs {
                config: Some(f.clone()),
                ..Default::default()
            })
        };
        assert_eq!(resolve("").unwrap().max_twins, DEFAULT_MAX_TWINS);
        assert_eq!(resolve("max_twins = 7").unwrap().max_twins, 7);
        for bad in ["max_twins = 0", "max_twins = 100001"] {
            let e = resolve(bad).unwrap_err();
            assert!(e.contains("max_twins"), "{bad}: {e}");
        }
        let e = resolve("max_simulations = 0").unwrap_err();
        assert!(e.contains("max_simulations"), "{e}");
        assert_eq!(
            resolve("").unwrap().max_connections_per_client,
            DEFAULT_MAX_CONNECTIONS_PER_CLIENT
        );
        let e = resolve("max_connections_per_client = 0").unwrap_err();
        assert!(e.contains("max_connections_per_client"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_host_name_listens_on_its_address() {
        let a = listen_address("localhost:9").unwrap();
        assert!(a.ip().is_loopback() && a.port() == 9, "{a}");
        assert_eq!(
            listen_address("127.0.0.1:8").unwrap().to_string(),
            "127.0.0.1:8"
        );
        assert!(listen_address("localhost").is_err());
    }
}
