//! `docker-compose.yml` and the `Dockerfile` checked against the code, since
//! no Docker engine runs in CI: the images, ports, keys, configuration files
//! and binaries they name must be the ones the workspace has.
//!
//! The Zenoh configurations are opened with the real zenoh crate
//! (`zenoh::Config::from_file`), and the motion-feed command is run through
//! the real `motion-feed` binary (`--dry-run`), so a typo in a flag, an
//! endpoint or a JSON5 key fails here rather than in `docker compose up`.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

use cranetwin_api::bus;
use serde_yaml_ng::Value as Yaml;

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn read(path: &str) -> String {
    std::fs::read_to_string(repo_root().join(path)).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn compose() -> Yaml {
    serde_yaml_ng::from_str(&read("docker-compose.yml")).expect("docker-compose.yml parses")
}

fn service<'a>(compose: &'a Yaml, name: &str) -> &'a Yaml {
    compose["services"]
        .get(name)
        .unwrap_or_else(|| panic!("no service {name}"))
}

fn strings(v: &Yaml) -> Vec<String> {
    v.as_sequence()
        .map(|s| {
            s.iter()
                .map(|x| match x {
                    Yaml::String(s) => s.clone(),
                    Yaml::Number(n) => n.to_string(),
                    other => panic!("not a string: {other:?}"),
                })
                .collect()
        })
        .unwrap_or_default()
}

/// The command as a list of words (compose files here use the list form).
fn command(service: &Yaml) -> Vec<String> {
    let words = strings(&service["command"]);
    assert!(!words.is_empty(), "command must be a list: {service:?}");
    words
}

/// The value after `flag` in a command.
fn flag<'a>(command: &'a [String], flag: &str) -> Option<&'a str> {
    command
        .iter()
        .position(|w| w == flag)
        .map(|i| command[i + 1].as_str())
}

/// Short-syntax volumes: (source, target).
fn volumes(service: &Yaml) -> Vec<(String, String)> {
    strings(&service["volumes"])
        .iter()
        .map(|v| {
            let parts: Vec<&str> = v.split(':').collect();
            (parts[0].to_owned(), parts[1].to_owned())
        })
        .collect()
}

/// Short-syntax ports: (host ip, host port, container port).
fn ports(service: &Yaml) -> Vec<(String, u16, u16)> {
    strings(&service["ports"])
        .iter()
        .map(|p| {
            let parts: Vec<&str> = p.split(':').collect();
            assert_eq!(parts.len(), 3, "ports name the host address: {p}");
            (
                parts[0].to_owned(),
                parts[1].parse().unwrap(),
                parts[2].parse().unwrap(),
            )
        })
        .collect()
}

fn port_of(endpoint: &str) -> u16 {
    endpoint.rsplit(':').next().unwrap().parse().unwrap()
}

/// The version of `name` in Cargo.lock.
fn locked_version(name: &str) -> String {
    let lock: toml::Value = toml::from_str(&read("Cargo.lock")).expect("Cargo.lock parses");
    let versions: Vec<&str> = lock["package"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| p["name"].as_str() == Some(name))
        .map(|p| p["version"].as_str().unwrap())
        .collect();
    assert_eq!(versions.len(), 1, "one {name} in Cargo.lock: {versions:?}");
    versions[0].to_owned()
}

/// Every binary the workspace builds: each member's package name (the
/// default binary, when it has src/main.rs) and its [[bin]] names.
fn workspace_binaries() -> BTreeSet<String> {
    let root: toml::Value = toml::from_str(&read("Cargo.toml")).unwrap();
    let mut bins = BTreeSet::new();
    for member in root["workspace"]["members"].as_array().unwrap() {
        let dir = member.as_str().unwrap();
        let manifest: toml::Value = toml::from_str(&read(&format!("{dir}/Cargo.toml"))).unwrap();
        if repo_root().join(dir).join("src/main.rs").exists() {
            bins.insert(manifest["package"]["name"].as_str().unwrap().to_owned());
        }
        for bin in manifest
            .get("bin")
            .and_then(|b| b.as_array())
            .into_iter()
            .flatten()
        {
            bins.insert(bin["name"].as_str().unwrap().to_owned());
        }
    }
    bins
}

/// A Zenoh configuration, opened by zenoh itself.
fn zenoh_config(path: &Path) -> zenoh::Config {
    zenoh::Config::from_file(path)
        .unwrap_or_else(|e| panic!("zenoh rejects {}: {e}", path.display()))
}

fn json(config: &zenoh::Config, key: &str) -> serde_json::Value {
    serde_json::from_str(&config.get_json(key).unwrap()).unwrap()
}

fn assert_never_scouts(config: &zenoh::Config, what: &str) {
    assert_eq!(
        json(config, "scouting/multicast/enabled"),
        false,
        "{what}: multicast scouting"
    );
    assert_eq!(
        json(config, "scouting/gossip/enabled"),
        false,
        "{what}: gossip scouting"
    );
}

#[test]
fn zenohd_is_the_locked_zenoh_on_the_default_port() {
    let compose = compose();
    let zenohd = service(&compose, "zenohd");
    let image = zenohd["image"].as_str().unwrap();
    assert_eq!(
        image,
        format!("eclipse/zenoh:{}", locked_version("zenoh")),
        "the router speaks the protocol of the zenoh crate we link"
    );
    let default_port = port_of(bus::DEFAULT_LISTEN);
    assert_eq!(default_port, 7447);
    assert_eq!(
        ports(zenohd),
        [("127.0.0.1".to_owned(), 7447, default_port)]
    );

    // Its configuration: a router listening on that port, never scouting.
    let cmd = command(zenohd);
    let path = flag(&cmd, "-c").expect("zenohd -c CONFIG");
    let mounted = volumes(zenohd);
    let (source, _) = mounted
        .iter()
        .find(|(_, target)| target == path)
        .unwrap_or_else(|| panic!("{path} is not mounted"));
    let config = zenoh_config(&repo_root().join(source));
    assert_eq!(json(&config, "mode"), "router");
    let listen = json(&config, "listen/endpoints");
    assert_eq!(
        listen,
        serde_json::json!([format!("tcp/0.0.0.0:{default_port}")])
    );
    assert_never_scouts(&config, source);
}

#[test]
fn every_mounted_config_exists_parses_and_never_scouts() {
    let compose = compose();
    let mut checked = 0;
    for (name, svc) in compose["services"].as_mapping().unwrap() {
        let name = name.as_str().unwrap();
        assert!(svc.get("network_mode").is_none(), "{name}: no host network");
        for (source, target) in volumes(svc) {
            if !source.starts_with("./") {
                continue; // a named volume
            }
            let path = repo_root().join(&source);
            assert!(
                path.is_file(),
                "{name} mounts {source}, which does not exist"
            );
            if source.ends_with(".json5") {
                let config = zenoh_config(&path);
                assert_never_scouts(&config, &source);
                // ... and the service's command reads it.
                assert!(
                    command(svc).contains(&target),
                    "{name} mounts {target} but its command does not name it"
                );
                checked += 1;
            }
        }
        // Published ports stay on the host's loopback.
        for (host, _, _) in ports(svc) {
            assert_eq!(host, "127.0.0.1", "{name} publishes beyond loopback");
        }
    }
    assert_eq!(checked, 2, "zenohd.json5 and cranetwin-compose.json5");
}

#[test]
fn cranetwin_serves_on_its_published_port_through_the_router() {
    let compose = compose();
    let cranetwin = service(&compose, "cranetwin");
    let cmd = command(cranetwin);
    assert_eq!(cmd[..2], ["cranetwin", "serve"]);
    let listen = flag(&cmd, "--listen").unwrap();
    assert_eq!(listen, "0.0.0.0:8080");
    assert_eq!(
        ports(cranetwin),
        [("127.0.0.1".to_owned(), 8080, port_of(listen))]
    );

    // Its database is on the volume.
    let db = flag(&cmd, "--db").unwrap();
    let data = volumes(cranetwin)
        .into_iter()
        .find(|(source, _)| !source.starts_with("./"))
        .expect("a named volume");
    assert!(
        db.starts_with(&format!("{}/", data.1)),
        "{db} is not on the volume {data:?}"
    );
    assert!(
        compose["volumes"].get(&data.0).is_some(),
        "volume {} declared",
        data.0
    );

    // It listens beyond loopback, so it must get a bearer token.
    let token = cranetwin["environment"]["CRANETWIN_TOKEN"]
        .as_str()
        .unwrap();
    assert!(
        token.starts_with("${CRANETWIN_TOKEN:?"),
        "required, not defaulted: {token}"
    );

    // Its Zenoh session: connects to the router's service name and port.
    let path = flag(&cmd, "--zenoh-config").unwrap();
    let (source, _) = volumes(cranetwin)
        .into_iter()
        .find(|(_, target)| target == path)
        .unwrap();
    let config = zenoh_config(&repo_root().join(&source));
    assert_eq!(json(&config, "mode"), "client");
    let router = format!("tcp/zenohd:{}", port_of(bus::DEFAULT_LISTEN));
    assert_eq!(
        json(&config, "connect/endpoints"),
        serde_json::json!([router])
    );
    assert!(compose["services"].get("zenohd").is_some());
    assert_eq!(strings(&cranetwin["depends_on"]), ["zenohd"]);
}

#[test]
fn motion_feed_command_publishes_on_the_vessel_feed_key() {
    let compose = compose();
    let feed = service(&compose, "motion-feed");
    let cmd = command(feed);
    assert_eq!(cmd[0], "motion-feed");
    let vessel = flag(&cmd, "--vessel").expect("--vessel");
    // The real binary resolves the command's flags.
    let out = Command::new(env!("CARGO_BIN_EXE_motion-feed"))
        .args(&cmd[1..])
        .arg("--dry-run")
        .env_remove("ZENOH_CONFIG")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "motion-feed rejects the compose command: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let settings: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(settings["key"], bus::default_feed_key(vessel));
    assert_eq!(settings["key"], "vessels/mv-demo/motion");
    assert_eq!(settings["sea"]["kind"], "irregular");
    let zenoh = &settings["zenoh"];
    let router = format!("tcp/zenohd:{}", port_of(bus::DEFAULT_LISTEN));
    assert_eq!(zenoh["connect"]["endpoints"], serde_json::json!([router]));
    assert_eq!(zenoh["listen"]["endpoints"], serde_json::json!([]));
    assert_eq!(zenoh["scouting"]["multicast"]["enabled"], false);
    assert_eq!(zenoh["scouting"]["gossip"]["enabled"], false);
}

#[test]
fn commands_name_workspace_binaries_the_dockerfile_builds() {
    let compose = compose();
    let bins = workspace_binaries();
    assert!(
        bins.contains("cranetwin") && bins.contains("motion-feed"),
        "{bins:?}"
    );

    // The Dockerfile, with continued lines joined.
    let dockerfile = read("Dockerfile").replace("\\\n", " ");
    let instructions: Vec<&str> = dockerfile
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .collect();
    let build = instructions
        .iter()
        .find(|l| l.starts_with("RUN") && l.contains("cargo build"))
        .expect("a RUN cargo build");
    let words: Vec<&str> = build.split_whitespace().collect();
    let built: BTreeSet<&str> = words
        .windows(2)
        .filter(|w| w[0] == "-p" || w[0] == "--package")
        .map(|w| w[1])
        .collect();
    assert!(
        words.contains(&"--release") && words.contains(&"--locked"),
        "{build}"
    );
    // What the runtime stage copies in.
    let copied = instructions
        .iter()
        .find(|l| l.starts_with("COPY --from=build"))
        .expect("the runtime stage copies the binaries");

    let mut run_by_compose = BTreeSet::new();
    for (name, svc) in compose["services"].as_mapping().unwrap() {
        if svc.get("build").is_none() {
            continue; // an upstream image (zenohd)
        }
        assert_eq!(
            svc["build"].as_str(),
            Some("."),
            "{name:?} builds the root Dockerfile"
        );
        let binary = command(svc)[0].clone();
        assert!(
            bins.contains(&binary),
            "{name:?} runs {binary}, not a workspace binary"
        );
        assert!(
            built.contains(binary.as_str()),
            "the Dockerfile does not build {binary}: {build}"
        );
        assert!(
            copied.contains(&format!("/{binary}")),
            "{binary} is not copied: {copied}"
        );
        run_by_compose.insert(binary);
    }
    assert_eq!(
        run_by_compose,
        BTreeSet::from(["cranetwin".to_owned(), "motion-feed".to_owned()])
    );

    // Build and runtime on the same Debian release (same glibc), and the
    // toolchain no older than the workspace's rust-version.
    let arg = |name: &str| -> String {
        let line = instructions
            .iter()
            .find(|l| l.starts_with(&format!("ARG {name}=")))
            .unwrap_or_else(|| panic!("ARG {name}"));
        line.split_once('=').unwrap().1.to_owned()
    };
    let froms: Vec<&str> = instructions
        .iter()
        .filter(|l| l.starts_with("FROM"))
        .copied()
        .collect();
    assert_eq!(froms.len(), 2, "{froms:?}");
    assert!(froms[0].starts_with("FROM rust:${RUST_VERSION}-slim-${DEBIAN_RELEASE}"));
    assert!(froms[1].starts_with("FROM debian:${DEBIAN_RELEASE}-slim"));
    let root: toml::Value = toml::from_str(&read("Cargo.toml")).unwrap();
    let minimum = root["workspace"]["package"]["rust-version"]
        .as_str()
        .unwrap();
    let version = |s: &str| -> Vec<u32> { s.split('.').map(|p| p.parse().unwrap()).collect() };
    assert!(version(&arg("RUST_VERSION")) >= version(minimum));
}
