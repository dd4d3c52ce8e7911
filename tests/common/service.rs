//! A real `cranetwin serve` for the end-to-end tests: its own temporary
//! database, a free HTTP port, a Zenoh peer on its own loopback port with
//! scouting off; driven only through HTTP and Zenoh.
#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use serde_json::Value;

pub fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A scratch folder per test, removed when the test passes.
pub struct Scratch(pub PathBuf);

impl Scratch {
    pub fn new(name: &str) -> Scratch {
        let p = std::env::temp_dir().join(format!("cranetwin-e2e-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        Scratch(p)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

pub struct Service {
    pub child: Child,
    pub base: String,
    pub zenoh_endpoint: String,
    pub db: PathBuf,
    /// Behind a lock so that tests can share a `Service` between threads
    /// (requests sent together).
    log: std::sync::Mutex<mpsc::Receiver<String>>,
    startup_log: Vec<String>,
    agent: ureq::Agent,
}

pub struct Reply {
    pub status: u16,
    pub content_type: String,
    /// The `Retry-After` header, if any.
    pub retry_after: Option<String>,
    pub text: String,
}

impl Reply {
    pub fn json(&self) -> Value {
        serde_json::from_str(&self.text).unwrap_or_else(|e| panic!("not JSON ({e}): {}", self.text))
    }
}

/// A zenoh config file for the service: peer, listening on one loopback
/// port, no scouting.
/// The lines a child writes to `from` (its stdout or stderr), as they come,
/// read on a thread so a test can wait for them with a timeout.
pub fn line_channel(from: impl std::io::Read + Send + 'static) -> mpsc::Receiver<String> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(from).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    rx
}

pub fn zenoh_config(dir: &Path, port: u16) -> PathBuf {
    let cfg = cranetwin_api::bus::peer_config(&[format!("tcp/127.0.0.1:{port}")], &[]);
    let p = dir.join("zenoh.json5");
    std::fs::write(&p, cfg.to_string()).unwrap();
    p
}

impl Service {
    /// Starts the service on `db` (created if missing) and waits until it
    /// listens.
    pub fn start(dir: &Path, db: &Path, zenoh_port: u16) -> Service {
        Self::start_with_token(dir, db, zenoh_port, None)
    }

    /// Starts the service with a bearer token configured (`CRANETWIN_TOKEN`).
    pub fn start_with_token(
        dir: &Path,
        db: &Path,
        zenoh_port: u16,
        token: Option<&str>,
    ) -> Service {
        Self::start_with(dir, db, zenoh_port, token, None)
    }

    /// Starts the service with a bearer token and a configuration file of
    /// `config_toml` (`--config`), either optional.
    pub fn start_with(
        dir: &Path,
        db: &Path,
        zenoh_port: u16,
        token: Option<&str>,
        config_toml: Option<&str>,
    ) -> Service {
        let cfg = zenoh_config(dir, zenoh_port);
        Self::launch(dir, db, &cfg, zenoh_port, token, config_toml)
    }

    /// Starts the service as a Zenoh client of a router expected on
    /// `router_port`, retrying every 200-500 ms for as long as it takes
    /// (the production compose config, on loopback).
    pub fn start_client_of(dir: &Path, db: &Path, router_port: u16) -> Service {
        let cfg = serde_json::json!({
            "mode": "client",
            "connect": {
                "endpoints": [format!("tcp/127.0.0.1:{router_port}")],
                "timeout_ms": -1,
                "exit_on_failure": false,
                "retry": {"period_init_ms": 200, "period_max_ms": 500, "period_increase_factor": 2},
            },
            "listen": {"endpoints": []},
            "scouting": {"multicast": {"enabled": false}, "gossip": {"enabled": false}},
        });
        let p = dir.join("zenoh-client.json5");
        std::fs::write(&p, cfg.to_string()).unwrap();
        Self::launch(dir, db, &p, router_port, None, None)
    }

    fn launch(
        dir: &Path,
        db: &Path,
        cfg: &Path,
        zenoh_port: u16,
        token: Option<&str>,
        config_toml: Option<&str>,
    ) -> Service {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_cranetwin"));
        cmd.current_dir(dir)
            .args(["serve", "--listen", "127.0.0.1:0", "--db"])
            .arg(db)
            .arg("--zenoh-config")
            .arg(cfg)
            .env_remove("CRANETWIN_TOKEN");
        if let Some(t) = token {
            cmd.env("CRANETWIN_TOKEN", t);
        }
        if let Some(text) = config_toml {
            let file = dir.join("cranetwin.toml");
            std::fs::write(&file, text).unwrap();
            cmd.arg("--config").arg(file);
        }
        let mut child = cmd
            .env_remove("ZENOH_CONFIG")
            .env_remove("CRANETWIN_CONFIG")
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start cranetwin serve");
        let rx = line_channel(child.stderr.take().unwrap());
        let deadline = Instant::now() + Duration::from_secs(30);
        let mut startup_log = Vec::new();
        let base = loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match rx.recv_timeout(left) {
                Ok(line) => {
                    if let Some(rest) = line.strip_prefix("cranetwin: listening on ") {
                        break rest.split_whitespace().next().unwrap().to_string();
                    }
                    startup_log.push(line);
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
        Service {
            child,
            base,
            zenoh_endpoint: format!("tcp/127.0.0.1:{zenoh_port}"),
            db: db.to_path_buf(),
            log: std::sync::Mutex::new(rx),
            startup_log,
            agent,
        }
    }

    fn reply(r: Result<ureq::http::Response<ureq::Body>, ureq::Error>) -> Reply {
        let mut r = r.expect("HTTP request");
        let status = r.status().as_u16();
        let content_type = r
            .headers()
            .get("content-type")
            .and_then(|v| v.to_str().ok())
            .unwrap_or("")
            .to_string();
        let retry_after = r
            .headers()
            .get("retry-after")
            .and_then(|v| v.to_str().ok())
            .map(str::to_string);
        let text = r
            .body_mut()
            .with_config()
            .limit(1 << 30)
            .read_to_string()
            .unwrap_or_default();
        Reply {
            status,
            content_type,
            retry_after,
            text,
        }
    }

    /// A GET; retried once when a pooled connection turns out closed (the
    /// service closes a connection after refusing an oversized body, and
    /// the client may reuse it before it sees the close), as HTTP clients
    /// do for idempotent requests.
    pub fn get(&self, path: &str) -> Reply {
        let url = format!("{}{path}", self.base);
        match self.agent.get(&url).call() {
            Err(ureq::Error::Io(_)) => Self::reply(self.agent.get(&url).call()),
            r => Self::reply(r),
        }
    }

    pub fn delete(&self, path: &str) -> Reply {
        Self::reply(self.agent.delete(format!("{}{path}", self.base)).call())
    }

    pub fn send(&self, method: &str, path: &str, body: &str) -> Reply {
        self.send_with(method, path, body, None)
    }

    /// A request with a JSON body and, optionally, `Authorization: Bearer`.
    pub fn send_with(&self, method: &str, path: &str, body: &str, token: Option<&str>) -> Reply {
        let authorization = token.map(|t| format!("Bearer {t}"));
        self.send_authorized(method, path, body, authorization.as_deref())
    }

    /// A request with a JSON body and, optionally, this `Authorization`.
    pub fn send_authorized(
        &self,
        method: &str,
        path: &str,
        body: &str,
        authorization: Option<&str>,
    ) -> Reply {
        let url = format!("{}{path}", self.base);
        let mut req = match method {
            "POST" => self.agent.post(url),
            "PATCH" => self.agent.patch(url),
            "PUT" => self.agent.put(url),
            m => panic!("method {m}"),
        }
        .header("content-type", "application/json");
        if let Some(a) = authorization {
            req = req.header("authorization", a);
        }
        Self::reply(req.send(body))
    }

    /// A POST of raw bytes (`application/octet-stream`): a sensor's output.
    pub fn send_bytes(&self, method: &str, path: &str, body: &[u8]) -> Reply {
        assert_eq!(method, "POST", "raw bodies are posted");
        let req = self
            .agent
            .post(format!("{}{path}", self.base))
            .header("content-type", "application/octet-stream");
        Self::reply(req.send(body))
    }

    /// One sample of `/metrics` (a metric without labels).
    pub fn metric(&self, name: &str) -> f64 {
        let text = self.get("/metrics").text;
        let line = text
            .lines()
            .find(|l| l.starts_with(&format!("{name} ")))
            .unwrap_or_else(|| panic!("{name} in {text}"));
        line.split_whitespace().nth(1).unwrap().parse().unwrap()
    }

    pub fn post(&self, path: &str, body: &Value) -> Reply {
        self.send("POST", path, &body.to_string())
    }

    /// Polls a run until it is no longer running.
    pub fn wait_run(&self, run_id: &str, timeout: Duration) -> Value {
        let deadline = Instant::now() + timeout;
        loop {
            let r = self.get(&format!("/api/v1/runs/{run_id}"));
            assert_eq!(r.status, 200, "{}", r.text);
            let doc = r.json();
            if doc["status"] != "running" {
                return doc;
            }
            assert!(
                Instant::now() < deadline,
                "run {run_id} still running: {doc}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Sends SIGTERM and waits for the exit status.
    pub fn terminate(mut self) -> i32 {
        let pid = self.child.id().to_string();
        let _ = Command::new("kill").args(["-TERM", &pid]).status();
        let deadline = Instant::now() + Duration::from_secs(20);
        loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                return s.code().unwrap_or(-1);
            }
            if Instant::now() > deadline {
                let _ = self.child.kill();
                panic!("cranetwin did not stop on SIGTERM");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// SIGKILL: no chance to flush anything.
    pub fn kill(mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// Log lines so far.
    /// What the service wrote to stderr before it listened (start-up:
    /// interrupted runs, twins it could not restore), then what it wrote
    /// since the last call.
    pub fn log_lines(&self) -> Vec<String> {
        self.startup_log
            .iter()
            .cloned()
            .chain(
                self.log
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .try_iter()
                    .collect::<Vec<_>>(),
            )
            .collect()
    }
}

impl Drop for Service {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Another process (python's sqlite3) holding a database's write lock
/// (`BEGIN IMMEDIATE`) until it is released or dropped.
pub struct WriteLock(Option<Child>);

impl WriteLock {
    /// Returns once the lock is held.
    pub fn hold(db: &Path) -> WriteLock {
        let mut child = Command::new("python3")
            .arg("-c")
            .arg(
                "import sqlite3, sys\n\
                 c = sqlite3.connect(sys.argv[1], isolation_level=None)\n\
                 c.execute('BEGIN IMMEDIATE')\n\
                 print('locked', flush=True)\n\
                 sys.stdin.read()\n\
                 c.execute('ROLLBACK')\n",
            )
            .arg(db)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .expect("python3");
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        assert_eq!(line.trim(), "locked");
        WriteLock(Some(child))
    }

    /// Lets the lock go and waits for the holder to end.
    pub fn release(mut self) {
        let mut child = self.0.take().unwrap();
        drop(child.stdin.take());
        assert!(child.wait().unwrap().success());
    }
}

impl Drop for WriteLock {
    fn drop(&mut self) {
        if let Some(mut child) = self.0.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// Runs `sql` on `db` from another process (python's sqlite3, as an
/// operator's shell would) and returns its rows, one line each with the
/// values separated by `|`.
pub fn sqlite(db: &Path, sql: &str) -> String {
    let out = Command::new("python3")
        .arg("-c")
        .arg(
            "import sqlite3, sys\n\
             c = sqlite3.connect(sys.argv[1], isolation_level=None)\n\
             for row in c.execute(sys.argv[2]):\n    \
                 print('|'.join('' if v is None else str(v) for v in row))\n",
        )
        .arg(db)
        .arg(sql)
        .output()
        .expect("python3");
    assert!(
        out.status.success(),
        "{sql}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}
