//! End-to-end tests of `cranetwin serve`: the real binary on a free port
//! with a temporary SQLite file, driven only through HTTP, SSE and a second
//! Zenoh session over loopback TCP.

mod common;

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use common::service::{free_port, Scratch, Service, WriteLock};
use serde_json::{json, Value};

fn root() -> std::path::PathBuf {
    common::repo_root()
}

fn start(name: &str) -> (Scratch, Service) {
    let dir = Scratch::new(name);
    let db = dir.0.join("cranetwin.db");
    let svc = Service::start(&dir.0, &db, free_port());
    (dir, svc)
}

/// [`start`] with this configuration file (TOML).
fn start_configured(name: &str, config: &str) -> (Scratch, Service) {
    let dir = Scratch::new(name);
    let db = dir.0.join("cranetwin.db");
    let svc = Service::start_with(&dir.0, &db, free_port(), None, Some(config));
    (dir, svc)
}

/// The OpenAPI document checked in at `api/openapi.json`.
fn checked_in_openapi() -> Value {
    serde_json::from_str(&std::fs::read_to_string(root().join("api/openapi.json")).unwrap())
        .unwrap()
}

fn example(doc: &Value, schema: &str) -> Value {
    doc["components"]["schemas"][schema]["example"].clone()
}

fn create_twin(svc: &Service, body: &Value) -> String {
    let r = svc.post("/api/v1/twins", body);
    assert_eq!(r.status, 201, "{}", r.text);
    r.json()["id"].as_str().unwrap().to_string()
}

fn start_transfer(svc: &Service, twin: &str, body: &Value) -> String {
    let r = svc.post(&format!("/api/v1/twins/{twin}/transfers"), body);
    assert_eq!(r.status, 202, "{}", r.text);
    r.json()["run_id"].as_str().unwrap().to_string()
}

fn now_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_secs_f64()
}

/// The scenarios the reproduction shows to leave the model's limits.
const FAULTS: [&str; 3] = [
    "mr-smc-lmi-boom-2d",
    "smc2-gantry-3d-printed-gains",
    "smc2-boom-3d-printed-signs",
];

#[test]
fn openapi_is_checked_in_and_its_examples_work() {
    let (_dir, svc) = start("openapi");
    let served = svc.get("/api/v1/openapi.json");
    assert_eq!(served.status, 200);
    let checked_in =
        std::fs::read_to_string(root().join("api/openapi.json")).expect("api/openapi.json");
    assert!(
        served.text == checked_in,
        "api/openapi.json is stale: regenerate with `cargo run -p cranetwin -- openapi > api/openapi.json`"
    );
    let doc = served.json();
    assert_eq!(doc["openapi"].as_str().unwrap().get(..3), Some("3.1"));
    // Every request body has an example, and each is accepted.
    for (path, item) in doc["paths"].as_object().unwrap() {
        for (method, op) in item.as_object().unwrap() {
            if let Some(content) = op.get("requestBody") {
                if let Some(raw) = content["content"].get("application/octet-stream") {
                    assert!(raw["example"].is_string(), "{method} {path}: no example");
                    continue;
                }
                let schema = content["content"]["application/json"]["schema"]["$ref"]
                    .as_str()
                    .unwrap_or_default();
                let name = schema.rsplit('/').next().unwrap();
                assert!(
                    doc["components"]["schemas"][name].get("example").is_some(),
                    "{method} {path}: {name} has no example"
                );
            }
        }
    }
    let twin = create_twin(&svc, &example(&doc, "TwinCreate"));
    let r = svc.send(
        "PATCH",
        &format!("/api/v1/twins/{twin}"),
        &example(&doc, "TwinUpdate").to_string(),
    );
    assert_eq!(r.status, 200, "{}", r.text);
    let run = start_transfer(&svc, &twin, &example(&doc, "TransferRequest"));
    let done = svc.wait_run(&run, Duration::from_secs(60));
    assert_eq!(done["status"], "finished", "{done}");
    assert!(done["metrics"]["coordinates"].is_array());
    let r = svc.post("/api/v1/simulations", &example(&doc, "SimulationRequest"));
    assert_eq!(r.status, 202, "{}", r.text);
    let sim = svc.wait_run(
        r.json()["run_id"].as_str().unwrap(),
        Duration::from_secs(60),
    );
    assert_eq!(sim["status"], "finished", "{sim}");
    // The feed example, on a twin fed over REST, with the example's times
    // moved to now (samples are checked against the clock only at a start).
    let mut spec = example(&doc, "TwinCreate");
    spec["motion"] = json!({"kind": "rest"});
    let fed = create_twin(&svc, &spec);
    let r = svc.post(
        &format!("/api/v1/twins/{fed}/feed"),
        &example(&doc, "FeedBatch"),
    );
    assert_eq!(r.status, 200, "{}", r.text);
    // The raw feed's example, on a twin whose sensor speaks TSS1.
    spec["motion"] = json!({"kind": "rest", "sensor": {"format": "tss1"}});
    let raw_fed = create_twin(&svc, &spec);
    let raw = doc["paths"]["/api/v1/twins/{id}/feed/raw"]["post"]["requestBody"]["content"]
        ["application/octet-stream"]["example"]
        .as_str()
        .unwrap()
        .to_string();
    // Two lines without timestamps in one body: at 20 Hz they are 50 ms
    // apart; without a rate both get the arrival time, a duplicate.
    let r = svc.send_bytes(
        "POST",
        &format!("/api/v1/twins/{raw_fed}/feed/raw?rate_hz=20"),
        raw.as_bytes(),
    );
    assert_eq!(r.status, 200, "{}", r.text);
    assert_eq!(r.json()["accepted"], 2, "{}", r.text);
    let r = svc.send_bytes(
        "POST",
        &format!("/api/v1/twins/{raw_fed}/feed/raw"),
        raw.as_bytes(),
    );
    assert_eq!(r.json()["rejected"][0]["reason"], "duplicate", "{}", r.text);
    let r = svc.send_bytes(
        "POST",
        &format!("/api/v1/twins/{raw_fed}/feed/raw?rate_hz=-1"),
        raw.as_bytes(),
    );
    assert_eq!(r.status, 422, "{}", r.text);
    assert!(r.text.contains("rate_hz"), "{}", r.text);
}

fn describe(kind: &str) -> Value {
    let out = common::cranetwin(&["model", "describe", kind], "");
    assert_eq!(out.status, 0, "{}", out.stderr);
    serde_json::from_str(&out.stdout).unwrap()
}

/// A twin document from a scenario file: same model, start, sea, wind and
/// controller.
fn twin_from_scenario(s: &Value) -> Value {
    let motion = match s["sea"]["kind"].as_str() {
        Some("regular") => json!({"kind": "regular", "waves": s["sea"]["waves"]}),
        Some("irregular") => json!({"kind": "irregular", "sea": s["sea"]["sea"]}),
        _ => json!({"kind": "still"}),
    };
    let mut t = json!({
        "name": s["name"],
        "vessel": "test-vessel",
        "model": s["model"],
        "initial_q": s["initial"]["q"],
        "motion": motion,
        "controller": s["controller"],
        "step_s": s.get("step_s").cloned().unwrap_or(json!(0.001)),
    });
    if let Some(w) = s.get("wind_velocity_m_s") {
        t["wind_velocity_m_s"] = w.clone();
    }
    if let Some(w) = s.get("wind") {
        t["wind"] = w.clone();
    }
    t
}

#[test]
fn every_model_and_controller_runs_as_a_twin_and_as_a_simulation() {
    let (_dir, svc) = start("every");
    let mut files: Vec<_> = std::fs::read_dir(root().join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json") && !p.ends_with("reproduction.json"))
        .collect();
    files.sort();
    let mut models = std::collections::BTreeSet::new();
    let mut laws = std::collections::BTreeSet::new();
    let mut runs = Vec::new();
    let mut seeds = std::collections::BTreeMap::new();
    for f in &files {
        let s: Value = serde_json::from_str(&std::fs::read_to_string(f).unwrap()).unwrap();
        let name = s["name"].as_str().unwrap().to_string();
        let kind = s["model"]["kind"].as_str().unwrap().to_string();
        models.insert(kind.clone());
        laws.insert(s["controller"]["law"]["kind"].as_str().unwrap().to_string());
        // The scenario itself, without a twin.
        let r = svc.post(
            "/api/v1/simulations",
            &json!({"scenario": s, "pace": "fast"}),
        );
        assert_eq!(r.status, 202, "{name}: {}", r.text);
        // The run keeps its seed: the irregular sea's, else the wind's.
        let seed = if s["sea"]["kind"] == "irregular" {
            s["sea"]["sea"]["seed"].as_u64().unwrap_or(0)
        } else {
            s["wind"]["seed"].as_u64().unwrap_or(0)
        };
        seeds.insert(name.clone(), seed);
        runs.push((
            name.clone(),
            r.json()["run_id"].as_str().unwrap().to_string(),
            true,
        ));
        // A twin of it, moving its first actuated coordinate a little.
        let twin = create_twin(&svc, &twin_from_scenario(&s));
        let d = describe(&kind);
        let c = d["coordinates"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["actuated"] == true)
            .unwrap();
        let here = s["initial"]["q"][0].as_f64().unwrap();
        let step = if c["unit"] == "rad" { 0.1 } else { 0.5 };
        let body = json!({"target": {c["name"].as_str().unwrap(): here + step},
                          "planner": {"kind": "smooth_step", "duration_s": 3.0}, "settle_s": 1.0, "pace": "fast"});
        runs.push((name.clone(), start_transfer(&svc, &twin, &body), false));
    }
    // The baselines and the first-order SMC, which no thesis scenario
    // file uses, on the laboratory gantry.
    for law in [
        json!({"kind": "smc", "gamma": [[1.0, 0.5]], "lambda": [[40.0, -10.0]], "phi": [[20.0]],
               "uncertainty_bound": 2.0, "eta": 0.5, "boundary_layer": 0.02}),
        json!({"kind": "lqr", "operating_q": [0.0, 0.0], "q_diag": [100.0, 100.0, 1.0, 1.0], "r_diag": [0.01]}),
        json!({"kind": "pid", "gains": [{"kp": 100.0, "ki": 1.0, "kd": 40.0}]}),
        json!({"kind": "open_loop"}),
    ] {
        let kind = law["kind"].as_str().unwrap().to_string();
        laws.insert(kind.clone());
        let twin = create_twin(
            &svc,
            &json!({"name": kind, "vessel": "lab", "model": {"kind": "lab_gantry_2d"}, "initial_q": [0.0, 0.0],
                    "controller": {"period_s": 0.001, "law": law}}),
        );
        let body = json!({"target": {"x": 0.5}, "planner": {"kind": "jerk_limited", "max_velocity": 0.5,
                          "max_acceleration": 0.5, "max_jerk": 2.0, "zv_shaping": true}, "settle_s": 2.0, "pace": "fast"});
        runs.push((kind, start_transfer(&svc, &twin, &body), false));
    }
    for law in [
        "open_loop",
        "pid",
        "lqr",
        "smc",
        "afsmc",
        "super_twisting",
        "mr_smc_lqr",
        "mr_smc_lmi",
        "smc2",
    ] {
        assert!(laws.contains(law), "{law} missing from {laws:?}");
    }
    assert_eq!(models.len(), 6, "{models:?}");
    for law in [
        "afsmc",
        "super_twisting",
        "mr_smc_lqr",
        "mr_smc_lmi",
        "smc2",
    ] {
        assert!(laws.contains(law), "{law} missing from {laws:?}");
    }
    for (name, run, is_simulation) in runs {
        let doc = svc.wait_run(&run, Duration::from_secs(300));
        assert_eq!(
            doc["seed"],
            json!(seeds.get(&name).copied().unwrap_or(0)),
            "{name}"
        );
        let expected_fault = FAULTS.iter().any(|f| name.ends_with(f));
        match doc["status"].as_str().unwrap() {
            "finished" => assert!(
                !(expected_fault && is_simulation),
                "{name} was expected to fault"
            ),
            "faulted" => {
                assert!(expected_fault, "{name}: {}", doc["fault_reason"]);
                assert!(
                    doc["fault_reason"].as_str().unwrap().contains("t = "),
                    "{doc}"
                );
            }
            other => panic!("{name}: {other}"),
        }
        assert!(doc["metrics"]["coordinates"].is_array(), "{name}: {doc}");
        let t = svc.get(&format!("/api/v1/runs/{run}/trajectory?max_points=200"));
        assert_eq!(t.status, 200, "{}", t.text);
        let t = t.json();
        assert!(!t["rows"].as_array().unwrap().is_empty(), "{name}");
        // Faulted runs may end on non-finite values (JSON null); others not.
        if doc["status"] == "finished" {
            assert!(
                t["rows"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .flat_map(|r| r.as_array().unwrap())
                    .all(|v| v.is_number()),
                "{name}"
            );
        }
    }
    // The simulation of a scenario gives the same metrics as the CLI.
    let file = root().join("scenarios/4.4.4-afsmc-lab-gantry-2d.json");
    let s: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let r = svc.post(
        "/api/v1/simulations",
        &json!({"scenario": s, "pace": "fast"}),
    );
    let via_api = svc.wait_run(
        r.json()["run_id"].as_str().unwrap(),
        Duration::from_secs(60),
    );
    let out_dir = _dir.0.join("cli");
    let cli = common::cranetwin(
        &[
            "simulate",
            file.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ],
        "",
    );
    let via_cli: Value = serde_json::from_str(&cli.stdout).unwrap();
    assert_eq!(
        via_api["metrics"], via_cli,
        "the service and the CLI disagree"
    );
}

fn gantry_twin(motion: Value) -> Value {
    let doc = checked_in_openapi();
    let mut t = example(&doc, "TwinCreate");
    t["motion"] = motion;
    t
}

#[test]
fn bad_input_is_refused_named_and_changes_nothing() {
    let (_dir, svc) = start("bad");
    // A twin that keeps running throughout.
    let busy = create_twin(&svc, &gantry_twin(json!({"kind": "still"})));
    let run = start_transfer(
        &svc,
        &busy,
        &json!({"target": {"y": 2.0}, "planner": {"kind": "smooth_step", "duration_s": 3.0}, "settle_s": 1.0}),
    );
    let problem = |r: &common::service::Reply, status: u16, field: Option<&str>| {
        assert_eq!(r.status, status, "{}", r.text);
        assert_eq!(r.content_type, "application/problem+json", "{}", r.text);
        let p = r.json();
        assert_eq!(p["status"], status);
        if let Some(f) = field {
            assert_eq!(p["field"], f, "{p}");
        }
        p
    };
    let good = gantry_twin(json!({"kind": "still"}));
    problem(&svc.send("POST", "/api/v1/twins", "{\"name\": "), 400, None);
    let mut bad = good.clone();
    bad["model"] = json!({"kind": "tower_crane"});
    problem(&svc.post("/api/v1/twins", &bad), 400, Some("model.kind"));
    let mut bad = good.clone();
    bad["model"]["params"] = json!({"payload_mass_kg": -5.0});
    problem(
        &svc.post("/api/v1/twins", &bad),
        422,
        Some("model.params.payload_mass_kg"),
    );
    let mut bad = good.clone();
    bad["initial_q"] = json!([0.0, 0.0, 0.0]);
    let p = problem(&svc.post("/api/v1/twins", &bad), 422, None);
    assert!(p["field"].as_str().unwrap().starts_with("initial_q"), "{p}");
    let mut bad = good.clone();
    bad["controller"]["law"]["gains"] = json!([{"kp": 1.0, "ki": 0.0, "kd": 0.0}]);
    let p = problem(&svc.post("/api/v1/twins", &bad), 422, None);
    assert!(
        p["field"].as_str().unwrap().starts_with("controller"),
        "{p}"
    );
    let mut bad = good.clone();
    bad["controller"]["law"]["kind"] = json!("mpc");
    problem(
        &svc.post("/api/v1/twins", &bad),
        400,
        Some("controller.law.kind"),
    );
    // NaN cannot be written in JSON; an overflowing number is refused.
    let text = good.to_string().replace("\"step_s\":0.001", "").replacen(
        "\"initial_q\":[0.0,7.0,0.0]",
        "\"initial_q\":[1e999,7.0,0.0]",
        1,
    );
    problem(&svc.send("POST", "/api/v1/twins", &text), 400, None);
    // An irregular sea with a negative wave height, a gust spectrum with a
    // negative mean wind, a sensor that cannot be mounted: named.
    let bad = gantry_twin(json!({"kind": "irregular", "sea": {
        "spectrum": {"kind": "jonswap", "hs_m": -1.0, "tp_s": 9.0}, "vessel": "supply", "seed": 1}}));
    let p = problem(&svc.post("/api/v1/twins", &bad), 422, None);
    assert!(
        p["field"]
            .as_str()
            .unwrap()
            .starts_with("motion.sea.spectrum.hs_m"),
        "{p}"
    );
    let mut bad = good.clone();
    bad["wind"] = json!({"mean_speed_m_s": -3.0, "direction_rad": 0.0, "seed": 1});
    let p = problem(&svc.post("/api/v1/twins", &bad), 422, None);
    assert!(p["field"].as_str().unwrap().starts_with("wind"), "{p}");
    let bad = gantry_twin(
        json!({"kind": "rest", "sensor": {"format": "tss1", "lever_arm_m": [1e9, 0.0, 0.0]}}),
    );
    problem(
        &svc.post("/api/v1/twins", &bad),
        422,
        Some("motion.sensor.lever_arm_m"),
    );
    let mut bad = good.clone();
    bad["vessel"] = json!("mv atlas/*");
    problem(&svc.post("/api/v1/twins", &bad), 422, Some("vessel"));
    // Content type, size.
    let r = svc.send("POST", "/api/v1/twins", &"x".repeat(9 * 1024 * 1024));
    assert!(r.status == 413 || r.status == 400, "{}", r.status);
    // Unknown ids and routes.
    problem(&svc.get("/api/v1/twins/nope"), 404, None);
    problem(&svc.get("/api/v1/runs/nope"), 404, None);
    problem(&svc.get("/api/v1/nothing-here"), 404, None);
    // A transfer on a busy twin; bad targets.
    problem(
        &svc.post(
            &format!("/api/v1/twins/{busy}/transfers"),
            &json!({"target": {"y": 1.0}}),
        ),
        409,
        None,
    );
    let idle = create_twin(&svc, &good);
    problem(
        &svc.post(
            &format!("/api/v1/twins/{idle}/transfers"),
            &json!({"target": {"z": 1.0}}),
        ),
        422,
        Some("target.z"),
    );
    problem(
        &svc.post(
            &format!("/api/v1/twins/{idle}/transfers"),
            &json!({"target": {"theta": 0.1}}),
        ),
        422,
        Some("target.theta"),
    );
    problem(
        &svc.post(
            &format!("/api/v1/twins/{idle}/transfers"),
            &json!({"target": {"l": -1.0}}),
        ),
        422,
        Some("target.l"),
    );
    problem(
        &svc.post(
            &format!("/api/v1/twins/{idle}/transfers"),
            &json!({"target": {"y": 1.0}, "planner": {"kind": "smooth_step", "duration_s": -1.0}}),
        ),
        422,
        Some("planner.duration_s"),
    );
    // Updates of a running twin; trajectory queries.
    problem(
        &svc.send("PATCH", &format!("/api/v1/twins/{busy}"), "{}"),
        409,
        None,
    );
    problem(
        &svc.get(&format!("/api/v1/runs/{run}/trajectory?max_points=0")),
        422,
        Some("max_points"),
    );
    problem(
        &svc.get(&format!("/api/v1/runs/{run}/trajectory?format=xml")),
        422,
        Some("format"),
    );
    problem(
        &svc.get(&format!("/api/v1/runs/{run}/trajectory?channels=y,warp")),
        422,
        None,
    );
    problem(
        &svc.get(&format!("/api/v1/runs/{run}/trajectory?from=abc")),
        400,
        None,
    );
    problem(
        &svc.post(
            &format!("/api/v1/twins/{idle}/feed"),
            &json!({"samples": []}),
        ),
        409,
        None,
    );
    // Nothing changed: the idle twin is as created, the busy one finishes.
    let doc = svc.get(&format!("/api/v1/twins/{idle}")).json();
    assert_eq!(doc["state"], "idle");
    assert_eq!(doc["current_q"], json!([0.0, 7.0, 0.0]));
    let done = svc.wait_run(&run, Duration::from_secs(30));
    assert_eq!(done["status"], "finished", "{done}");
    let list = svc.get("/api/v1/twins?vessel=mv-atlas").json();
    assert_eq!(list["total"], 2);
    problem(&svc.get("/api/v1/twins?state=sleeping"), 422, Some("state"));
    problem(&svc.get("/api/v1/twins?limit=0"), 422, Some("limit"));
}

/// What a fresh pair of eyes found refused too late, too loosely or not
/// as problem+json: each is refused at once, named, and changes nothing.
/// Another process (here python's sqlite3, as an operator's shell or a
/// backup would) holds the database's write lock for longer than the
/// service's busy timeout: every change is `503` with `Retry-After` and
/// changes nothing, reads go on, and the same requests succeed once the
/// lock is gone.
#[test]
fn a_database_locked_by_another_process_is_busy_and_changes_nothing() {
    let dir = Scratch::new("locked");
    let db = dir.0.join("cranetwin.db");
    let svc = Service::start(&dir.0, &db, free_port());
    let twin = create_twin(&svc, &gantry_twin(json!({"kind": "still"})));
    let before = svc.get(&format!("/api/v1/twins/{twin}")).json();
    // A second twin's run goes on, and ends, while the database is locked.
    let moving = create_twin(&svc, &gantry_twin(json!({"kind": "still"})));
    let moving_run = start_transfer(
        &svc,
        &moving,
        &json!({"target": {"y": 3.0}, "planner": {"kind": "smooth_step", "duration_s": 2.0}, "settle_s": 0.5}),
    );
    let lock = WriteLock::hold(&svc.db);

    let transfer = json!({"target": {"y": 2.0}, "planner": {"kind": "smooth_step", "duration_s": 1.0}, "settle_s": 0.5});
    // Each waits out the busy timeout (5 s) before it is refused.
    let patched = svc.send(
        "PATCH",
        &format!("/api/v1/twins/{twin}"),
        &json!({"name": "renamed"}).to_string(),
    );
    let started = svc.post(&format!("/api/v1/twins/{twin}/transfers"), &transfer);
    let created = svc.post("/api/v1/twins", &gantry_twin(json!({"kind": "still"})));
    let simulation = example(&checked_in_openapi(), "SimulationRequest");
    let simulated = svc.post("/api/v1/simulations", &simulation);
    for (what, r) in [
        ("PATCH", &patched),
        ("transfer", &started),
        ("create", &created),
        ("simulation", &simulated),
    ] {
        assert_eq!(r.status, 503, "{what}: {}", r.text);
        assert_eq!(r.content_type, "application/problem+json", "{what}");
        assert_eq!(r.retry_after.as_deref(), Some("1"), "{what}");
        let p = r.json();
        assert!(
            p["type"].as_str().unwrap().ends_with("/busy"),
            "{what}: {p}"
        );
        assert!(
            p["detail"].as_str().unwrap().contains("busy"),
            "{what}: {p}"
        );
    }
    // Nothing changed, and reading went on beside the lock.
    let doc = svc.get(&format!("/api/v1/twins/{twin}")).json();
    assert_eq!(doc, before);
    assert_eq!(
        svc.get("/api/v1/twins").json()["items"]
            .as_array()
            .unwrap()
            .len(),
        2
    );
    let runs = svc.get(&format!("/api/v1/twins/{twin}/runs")).json();
    assert_eq!(runs["items"].as_array().unwrap().len(), 0, "{runs}");
    assert_eq!(svc.get("/readyz").status, 200);
    // The second twin's run, and none of the refused ones.
    assert_eq!(svc.metric("cranetwin_runs_started_total"), 1.0);

    lock.release();
    let r = svc.send(
        "PATCH",
        &format!("/api/v1/twins/{twin}"),
        &json!({"name": "renamed"}).to_string(),
    );
    assert_eq!(r.status, 200, "{}", r.text);
    assert_eq!(r.json()["name"], "renamed");
    let run = start_transfer(&svc, &twin, &transfer);
    assert_eq!(
        svc.wait_run(&run, Duration::from_secs(60))["status"],
        "finished"
    );
    let r = svc.post("/api/v1/simulations", &simulation);
    assert_eq!(r.status, 202, "{}", r.text);
    let sim = r.json()["run_id"].as_str().unwrap().to_string();
    assert_eq!(
        svc.wait_run(&sim, Duration::from_secs(60))["status"],
        "finished"
    );
    // The twin's only run is the one that was answered 202.
    let runs = svc.get(&format!("/api/v1/twins/{twin}/runs")).json();
    assert_eq!(runs["items"].as_array().unwrap().len(), 1, "{runs}");

    // The run that ended under the lock lost nothing: every 20 Hz row
    // from start to end, and its twin's end position, kept across a
    // restart.
    let done = svc.wait_run(&moving_run, Duration::from_secs(30));
    assert_eq!(done["status"], "finished", "{done}");
    let tr = svc
        .get(&format!("/api/v1/runs/{moving_run}/trajectory?channels=y"))
        .json();
    let t: Vec<f64> = tr["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|row| row[0].as_f64().unwrap())
        .collect();
    assert_eq!(t[0], 0.0);
    assert!(*t.last().unwrap() >= 2.45, "{t:?}");
    assert!(
        t.windows(2).all(|w| w[1] - w[0] <= 0.05 + 1e-9),
        "a gap: {t:?}"
    );
    let moved = svc.get(&format!("/api/v1/twins/{moving}")).json();
    assert_eq!(moved["state"], "idle");
    assert_eq!(svc.terminate(), 0);
    let svc = Service::start(&dir.0, &db, free_port());
    let again = svc.get(&format!("/api/v1/twins/{moving}")).json();
    assert_eq!(again["current_q"], moved["current_q"]);
    assert_eq!(again["state"], "idle");
}

/// A run that ends while another process holds the database's write
/// lock waits to store its twin's end; a PATCH sent meanwhile waits too.
/// When the lock frees, both are stored, in an order that keeps the
/// change: after a restart the twin has the PATCH's planning defaults and
/// the run's end position.
#[test]
fn a_change_sent_while_a_run_end_waits_for_a_locked_database_is_kept() {
    let dir = Scratch::new("locked-change");
    let db = dir.0.join("cranetwin.db");
    let svc = Service::start(&dir.0, &db, free_port());
    let twin = create_twin(&svc, &gantry_twin(json!({"kind": "still"})));
    let path = format!("/api/v1/twins/{twin}");
    let before = svc.get(&path).json();
    let run = start_transfer(
        &svc,
        &twin,
        &json!({"target": {"y": 2.5}, "planner": {"kind": "smooth_step", "duration_s": 1.0}, "settle_s": 0.2}),
    );
    let lock = WriteLock::hold(&svc.db);
    // The run ends under the lock: idle in memory, then (once the run's
    // end has waited for the writer's commit) the payload at rest, while
    // the twin's end waits to be stored.
    let deadline = Instant::now() + Duration::from_secs(30);
    let ended = loop {
        let doc = svc.get(&path).json();
        // gantry_2d: q = [x, l, θ].
        if doc["state"] == "idle" && doc["current_q"][2] == 0.0 {
            break doc;
        }
        assert!(Instant::now() < deadline, "the run did not end: {doc}");
        std::thread::sleep(Duration::from_millis(50));
    };
    assert_ne!(ended["current_q"], before["current_q"], "the crane moved");
    // Let the twin's end try (and wait out) the lock a while.
    std::thread::sleep(Duration::from_secs(1));
    let planning = json!({"planner": {"kind": "smooth_step", "duration_s": 3.5}, "settle_s": 1.5, "sway_reference": "zero"});
    let url = format!("{}{path}", svc.base);
    let body = json!({ "planning": planning }).to_string();
    let patch = std::thread::spawn(move || {
        match ureq::patch(&url)
            .header("content-type", "application/json")
            .send(&body)
        {
            Ok(mut r) => (r.status().as_u16(), r.body_mut().read_to_string().unwrap()),
            Err(ureq::Error::StatusCode(c)) => (c, String::new()),
            Err(e) => panic!("PATCH: {e}"),
        }
    });
    // The PATCH is waiting (for the lock) when the lock goes.
    std::thread::sleep(Duration::from_millis(500));
    lock.release();
    let (status, text) = patch.join().unwrap();
    assert_eq!(status, 200, "{text}");
    let changed = svc.get(&path).json();
    assert_eq!(changed["planning"], planning, "{changed}");
    assert_eq!(changed["current_q"], ended["current_q"], "{changed}");
    assert_eq!(
        svc.wait_run(&run, Duration::from_secs(30))["status"],
        "finished"
    );
    assert_eq!(svc.terminate(), 0);
    let svc = Service::start(&dir.0, &db, free_port());
    let again = svc.get(&path).json();
    assert_eq!(again["planning"], planning, "the change was lost: {again}");
    assert_eq!(again["current_q"], ended["current_q"], "{again}");
    assert_eq!(again["state"], "idle");
}

/// `max_twins` bounds the twins a service hosts: one more is `409` naming
/// the key, with nothing stored; concurrent creates never go past it; a
/// deleted twin frees its place; a restart with a lower limit keeps the
/// twins it has.
#[test]
fn the_twins_a_service_hosts_are_bounded_by_max_twins() {
    let dir = Scratch::new("max-twins");
    let db = dir.0.join("cranetwin.db");
    let svc = Service::start_with(&dir.0, &db, free_port(), None, Some("max_twins = 3\n"));
    let spec = gantry_twin(json!({"kind": "still"}));
    let first = create_twin(&svc, &spec);
    create_twin(&svc, &spec);
    // Six at once for the one place left.
    let url = format!("{}/api/v1/twins", svc.base);
    let body = spec.to_string();
    let racing: Vec<_> = (0..6)
        .map(|_| {
            let (url, body) = (url.clone(), body.clone());
            std::thread::spawn(move || {
                match ureq::post(&url)
                    .header("content-type", "application/json")
                    .send(&body)
                {
                    Ok(r) => r.status().as_u16(),
                    Err(ureq::Error::StatusCode(c)) => c,
                    Err(e) => panic!("create: {e}"),
                }
            })
        })
        .collect();
    let mut statuses: Vec<u16> = racing.into_iter().map(|t| t.join().unwrap()).collect();
    statuses.sort_unstable();
    assert_eq!(statuses, [201, 409, 409, 409, 409, 409]);
    let count = |svc: &Service| svc.get("/api/v1/twins").json()["total"].clone();
    assert_eq!(count(&svc), 3);
    let r = svc.post("/api/v1/twins", &spec);
    assert_eq!(r.status, 409, "{}", r.text);
    assert_eq!(r.content_type, "application/problem+json");
    let detail = r.json()["detail"].as_str().unwrap().to_string();
    assert!(
        detail.contains("max_twins") && detail.contains('3'),
        "{detail}"
    );
    assert_eq!(count(&svc), 3);
    // A deleted twin frees its place.
    assert_eq!(svc.delete(&format!("/api/v1/twins/{first}")).status, 204);
    create_twin(&svc, &spec);
    assert_eq!(svc.post("/api/v1/twins", &spec).status, 409);
    assert_eq!(svc.terminate(), 0);
    // A lower limit keeps what is there, and takes no more.
    let svc = Service::start_with(&dir.0, &db, free_port(), None, Some("max_twins = 1\n"));
    assert_eq!(count(&svc), 3);
    assert_eq!(svc.post("/api/v1/twins", &spec).status, 409);
}

#[test]
fn values_that_could_never_run_are_refused_when_given() {
    let (_dir, svc) = start("never");
    let problem = |r: &common::service::Reply, status: u16, field: Option<&str>| {
        assert_eq!(r.status, status, "{}", r.text);
        assert_eq!(r.content_type, "application/problem+json", "{}", r.text);
        let p = r.json();
        if let Some(f) = field {
            assert_eq!(p["field"], f, "{p}");
        }
        p
    };
    let good = gantry_twin(json!({"kind": "still"}));
    // A feed key Zenoh cannot subscribe to (an empty chunk), on create and
    // on update: 422, and the twin keeps its source (a restart would not
    // have been able to subscribe to it).
    let bad = gantry_twin(json!({"kind": "zenoh", "key": "a//b"}));
    problem(&svc.post("/api/v1/twins", &bad), 422, Some("motion.key"));
    let id = create_twin(&svc, &good);
    let path = format!("/api/v1/twins/{id}");
    let before = svc.get(&path).json();
    // And both winds at once, as on creation.
    for (body, field) in [
        (
            json!({"motion": {"kind": "zenoh", "key": "a//b"}}),
            "motion.key",
        ),
        (
            json!({"motion": {"kind": "zenoh", "key": "vessels/*/motion"}}),
            "motion.key",
        ),
        // A run further behind its feed than the feed's timeout would
        // fault on a feed that talks.
        (
            json!({"motion": {"kind": "rest", "timeout_s": 1.0, "playout_delay_s": 1.0}}),
            "motion.playout_delay_s",
        ),
        (
            json!({"motion": {"kind": "zenoh", "playout_delay_s": -0.05}}),
            "motion.playout_delay_s",
        ),
        (
            json!({"wind": {"mean_speed_m_s": 5.0, "direction_rad": 0.0, "seed": 1},
                   "wind_velocity_m_s": [{"kind": "constant", "value": 1.0}, {"kind": "constant", "value": 0.0}]}),
            "wind",
        ),
    ] {
        problem(
            &svc.send("PATCH", &path, &body.to_string()),
            422,
            Some(field),
        );
    }
    let after = svc.get(&path).json();
    assert_eq!(after["motion"], before["motion"], "{after}");
    assert_eq!(after["updated_at"], before["updated_at"], "{after}");
    // Seas no vessel moves in: a roll of 100 rad, a heave of 1e300 m.
    let bad = gantry_twin(
        json!({"kind": "regular", "waves": {"roll": [{"amplitude": 100.0, "angular_frequency_rad_s": 1.0}]}}),
    );
    problem(
        &svc.post("/api/v1/twins", &bad),
        422,
        Some("motion.waves.roll[0].amplitude"),
    );
    let bad = gantry_twin(json!({"kind": "replay", "samples": [
        [0.0, 1e300, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0, 0.0]]}));
    problem(
        &svc.post("/api/v1/twins", &bad),
        422,
        Some("motion.samples[0]"),
    );
    // Magnitudes no crane has: a payload of 1e300 kg, a start 1e300 m
    // along the rail, a rope let out at 1e300 m/s.
    let mut bad = good.clone();
    bad["model"]["params"] = json!({"payload_mass_kg": 1e300});
    let p = problem(
        &svc.post("/api/v1/twins", &bad),
        422,
        Some("model.params.payload_mass_kg"),
    );
    assert!(p["detail"].as_str().unwrap().contains("at most"), "{p}");
    let mut bad = good.clone();
    bad["initial_q"][0] = json!(1e300);
    problem(&svc.post("/api/v1/twins", &bad), 422, Some("initial_q[0]"));
    let mut bad = good.clone();
    bad["model"]["friction"] = json!({"viscous": [0.0, 1e300, 0.0]});
    problem(
        &svc.post("/api/v1/twins", &bad),
        422,
        Some("model.friction.viscous[1]"),
    );
    // A step no run could take, and default planners no transfer could use.
    let mut bad = good.clone();
    bad["step_s"] = json!(1e-300);
    problem(&svc.post("/api/v1/twins", &bad), 422, Some("step_s"));
    let mut bad = good.clone();
    bad["record_hz"] = json!(1e-9);
    problem(&svc.post("/api/v1/twins", &bad), 422, Some("record_hz"));
    let mut bad = good.clone();
    bad["telemetry_hz"] = json!(2000.0);
    problem(&svc.post("/api/v1/twins", &bad), 422, Some("telemetry_hz"));
    for period in [1e300, 1e-300] {
        let mut bad = good.clone();
        bad["controller"]["period_s"] = json!(period);
        problem(
            &svc.post("/api/v1/twins", &bad),
            422,
            Some("controller.period_s"),
        );
    }
    let mut bad = good.clone();
    bad["planning"] = json!({"planner": {"kind": "smooth_step", "duration_s": -3.0}});
    problem(
        &svc.post("/api/v1/twins", &bad),
        422,
        Some("planning.planner.duration_s"),
    );
    let mut bad = good.clone();
    bad["planning"] = json!({"settle_s": 1e9});
    problem(
        &svc.post("/api/v1/twins", &bad),
        422,
        Some("planning.settle_s"),
    );
    // A replayed series is not extrapolated: a transfer that outlasts it
    // is refused naming the settling time.
    let replay = create_twin(
        &svc,
        &gantry_twin(json!({"kind": "replay", "samples": [
            [0.0, 0.0, 0.0, 0.0, 0.0], [1.0, 0.1, 0.0, 0.0, 0.0], [2.0, 0.0, 0.0, 0.0, 0.0]]})),
    );
    let p = problem(
        &svc.post(
            &format!("/api/v1/twins/{replay}/transfers"),
            &json!({"target": {"y": 1.0}, "planner": {"kind": "smooth_step", "duration_s": 1.0}, "settle_s": 5.0}),
        ),
        422,
        Some("settle_s"),
    );
    assert!(p["detail"].as_str().unwrap().contains("replayed"), "{p}");
    let fits = start_transfer(
        &svc,
        &replay,
        &json!({"target": {"y": 1.0}, "planner": {"kind": "smooth_step", "duration_s": 1.0}, "settle_s": 0.5, "pace": "fast"}),
    );
    let done = svc.wait_run(&fits, Duration::from_secs(30));
    assert_eq!(done["status"], "finished", "{done}");
    // A raw feed over the body limit, a method a route does not take: 413
    // and 405 as problem+json (405 with `Allow`).
    let rest = create_twin(
        &svc,
        &gantry_twin(json!({"kind": "rest", "sensor": {"format": "tss1"}})),
    );
    let r = svc.send("PUT", &path, "{}");
    problem(&r, 405, None);
    let big = vec![b'x'; 9 * 1024 * 1024];
    problem(
        &svc.send_bytes("POST", &format!("/api/v1/twins/{rest}/feed/raw"), &big),
        413,
        None,
    );
    // Nothing of it is left behind.
    let list = svc.get("/api/v1/twins").json();
    assert_eq!(list["total"], 3, "{list}");
}

/// Trajectory answers in flight share `trajectory_budget_values`: while a
/// client that does not read holds a full answer's share, another full
/// fetch waits, then is `503` with `Retry-After`; a small fetch fits
/// beside it; once the first client goes, the full fetch is answered. An
/// answer larger than the whole budget is `413`.
#[test]
fn trajectory_fetches_share_a_memory_budget() {
    let dir = Scratch::new("fetch-budget");
    let db = dir.0.join("cranetwin.db");
    let budget = 2_000_000u64;
    let svc = Service::start_with(
        &dir.0,
        &db,
        free_port(),
        None,
        Some(&format!("trajectory_budget_values = {budget}\n")),
    );
    // A run recorded at every 1 ms step for 100 s.
    let mut sim = example(&checked_in_openapi(), "SimulationRequest");
    sim["scenario"]["duration_s"] = json!(100.0);
    sim["scenario"]["step_s"] = json!(0.001);
    sim["scenario"]["record_every"] = json!(1);
    let r = svc.post("/api/v1/simulations", &sim);
    assert_eq!(r.status, 202, "{}", r.text);
    let run = r.json()["run_id"].as_str().unwrap().to_string();
    assert_eq!(
        svc.wait_run(&run, Duration::from_secs(120))["status"],
        "finished"
    );
    let path = format!("/api/v1/runs/{run}/trajectory");
    let one = svc.get(&format!("{path}?max_points=1")).json();
    let values =
        one["total_in_window"].as_u64().unwrap() * one["columns"].as_array().unwrap().len() as u64;
    // One full answer fits the budget, two do not, and its text (~20 B a
    // value) is far more than loopback's socket buffers hold.
    assert!(values > budget / 2 && values <= budget, "{values} values");

    let addr = svc.base.trim_start_matches("http://").to_string();
    let mut holder = TcpStream::connect(&addr).unwrap();
    holder
        .write_all(format!("GET {path} HTTP/1.1\r\nHost: {addr}\r\n\r\n").as_bytes())
        .unwrap();
    // It reads the status line and stops reading.
    let mut first = [0u8; 12];
    holder.read_exact(&mut first).unwrap();
    assert_eq!(&first, b"HTTP/1.1 200");
    let small = svc.get(&format!("{path}?max_points=100"));
    assert_eq!(small.status, 200, "{}", small.text);
    let waited = Instant::now();
    let busy = svc.get(&path);
    assert_eq!(
        busy.status,
        503,
        "{}",
        &busy.text[..busy.text.len().min(300)]
    );
    assert!(
        waited.elapsed() >= Duration::from_secs(9),
        "{:?}",
        waited.elapsed()
    );
    assert_eq!(busy.retry_after.as_deref(), Some("1"));
    assert_eq!(busy.content_type, "application/problem+json");
    assert!(busy.json()["detail"]
        .as_str()
        .unwrap()
        .contains("trajectory_budget_values"));
    drop(holder);
    let full = svc.get(&path);
    assert_eq!(full.status, 200);
    assert_eq!(
        full.json()["rows"].as_array().unwrap().len() as u64,
        one["total_in_window"].as_u64().unwrap()
    );
    // Larger than the whole budget: it could never have its share.
    let svc = {
        assert_eq!(svc.terminate(), 0);
        Service::start_with(
            &dir.0,
            &db,
            free_port(),
            None,
            Some(&format!("trajectory_budget_values = {}\n", values - 1)),
        )
    };
    let r = svc.get(&path);
    assert_eq!(r.status, 413, "{}", r.text);
    assert!(svc.get(&format!("{path}?max_points=100")).status == 200);
}

/// A client that opens a connection and says nothing, or sends its
/// headers a few bytes at a time, is closed once the header-read timeout
/// has passed; connections beyond `max_connections` wait (in the kernel's
/// backlog) until one is free, and are then served. Simulations beyond
/// `max_simulations` are `503` until one has ended.
#[test]
fn slow_clients_connections_and_simulations_are_bounded() {
    let (_dir, svc) = start_configured(
        "slow-clients",
        "header_read_timeout_s = 1.0\nmax_connections = 3\nmax_simulations = 1\n",
    );
    let addr = svc.base.trim_start_matches("http://").to_string();
    let t0 = Instant::now();
    let mut held: Vec<TcpStream> = (0..3).map(|_| TcpStream::connect(&addr).unwrap()).collect();
    held[1].write_all(b"GET /healthz HTTP/1.1\r\n").unwrap();
    // The trickle goes on past the timeout: it is the headers' time that
    // counts, not the gaps between bytes.
    let mut trickle = held.pop().unwrap();
    let trickler = std::thread::spawn(move || {
        for b in b"GET /healthz HTTP/1.1\r\nHost: x\r\nX-Slow: aaaaaaaaaaaaaaaaaaaa" {
            if trickle.write_all(&[*b]).is_err() {
                return true;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        false
    });
    // A fourth client is not answered while three connections are held.
    let mut fourth = TcpStream::connect(&addr).unwrap();
    fourth
        .write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
        .unwrap();
    fourth
        .set_read_timeout(Some(Duration::from_millis(400)))
        .unwrap();
    let mut buf = [0u8; 64];
    assert!(
        fourth.read(&mut buf).is_err(),
        "answered while all connections were held"
    );
    // The held ones are closed by the service...
    for s in &mut held {
        s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
        let mut rest = Vec::new();
        let _ = s.read_to_end(&mut rest);
    }
    let closed_after = t0.elapsed();
    assert!(
        closed_after >= Duration::from_millis(900) && closed_after < Duration::from_secs(6),
        "{closed_after:?}"
    );
    assert!(
        trickler.join().unwrap(),
        "the trickling client was not cut off"
    );
    // ...and the fourth is served.
    fourth
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    let mut reply = String::new();
    fourth.read_to_string(&mut reply).unwrap();
    assert!(reply.starts_with("HTTP/1.1 200"), "{reply}");
    assert!(reply.ends_with("ok\n"), "{reply}");
    // Requests that send their headers at once are not affected.
    assert_eq!(svc.get("/readyz").status, 200);

    // One simulation at a time here.
    let mut sim = example(&checked_in_openapi(), "SimulationRequest");
    sim["scenario"]["duration_s"] = json!(3000.0);
    sim["scenario"]["step_s"] = json!(0.001);
    sim["pace"] = json!("fast");
    let r = svc.post("/api/v1/simulations", &sim);
    assert_eq!(r.status, 202, "{}", r.text);
    let first = r.json()["run_id"].as_str().unwrap().to_string();
    let r = svc.post("/api/v1/simulations", &sim);
    assert_eq!(r.status, 503, "{}", r.text);
    assert_eq!(r.content_type, "application/problem+json");
    assert!(r.text.contains("max_simulations"), "{}", r.text);
    // A running run is not deleted; once cancelled, it is, with its samples.
    let r = svc.delete(&format!("/api/v1/runs/{first}"));
    assert_eq!(r.status, 409, "{}", r.text);
    assert!(r.text.contains("running"), "{}", r.text);
    let r = svc.post(&format!("/api/v1/runs/{first}/cancel"), &json!({}));
    assert_eq!(r.status, 202, "{}", r.text);
    let done = svc.wait_run(&first, Duration::from_secs(30));
    assert_eq!(done["status"], "cancelled", "{done}");
    assert!(done["sample_count"].as_u64().unwrap() > 0, "{done}");
    let r = svc.delete(&format!("/api/v1/runs/{first}"));
    assert_eq!(r.status, 204, "{}", r.text);
    let chunks = common::service::sqlite(
        &svc.db,
        &format!("SELECT COUNT(*) FROM sample_chunks WHERE run_id = '{first}'"),
    );
    assert_eq!(chunks.trim(), "0");
    sim["scenario"]["duration_s"] = json!(1.0);
    let r = svc.post("/api/v1/simulations", &sim);
    assert_eq!(r.status, 202, "{}", r.text);
    let next = r.json()["run_id"].as_str().unwrap().to_string();
    let done = svc.wait_run(&next, Duration::from_secs(30));
    assert_eq!(done["status"], "finished", "{done}");
}

/// One client address holds at most `max_connections_per_client`
/// connections. Its next one is answered `429` (problem+json, with
/// `Retry-After`) and closed; it takes no slot of `max_connections`, and
/// one that sends nothing is closed within a second, so a client at
/// another address is still served while the first opens connections
/// without end.
#[test]
fn one_client_address_cannot_hold_every_connection() {
    let (_dir, svc) = start_configured(
        "per-client",
        "header_read_timeout_s = 20.0\nmax_connections = 3\nmax_connections_per_client = 2\n",
    );
    let addr: std::net::SocketAddr = svc.base.trim_start_matches("http://").parse().unwrap();
    let connect_from = |ip: [u8; 4]| {
        let s = socket2::Socket::new(socket2::Domain::IPV4, socket2::Type::STREAM, None).unwrap();
        let from = std::net::SocketAddr::from((ip, 0));
        s.bind(&from.into()).unwrap();
        s.connect(&addr.into()).unwrap();
        TcpStream::from(s)
    };
    let get_healthz = |mut s: TcpStream| {
        s.write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
            .unwrap();
        s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
        let mut reply = String::new();
        let _ = s.read_to_string(&mut reply);
        reply
    };
    let mut held: Vec<TcpStream> = (0..2).map(|_| connect_from([127, 0, 0, 1])).collect();
    let reply = get_healthz(connect_from([127, 0, 0, 1]));
    assert!(reply.starts_with("HTTP/1.1 429"), "{reply}");
    let lower = reply.to_ascii_lowercase();
    assert!(
        lower.contains("content-type: application/problem+json"),
        "{reply}"
    );
    assert!(lower.contains("retry-after: 1"), "{reply}");
    assert!(reply.contains("max_connections_per_client"), "{reply}");
    // Twenty more from the same address that say nothing: refused, and
    // none of them takes one of the three slots.
    let silent: Vec<TcpStream> = (0..20).map(|_| connect_from([127, 0, 0, 1])).collect();
    let reply = get_healthz(connect_from([127, 0, 0, 2]));
    assert!(
        reply.starts_with("HTTP/1.1 200"),
        "another address: {reply}"
    );
    let t0 = Instant::now();
    for mut s in silent {
        s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
        let mut rest = Vec::new();
        // EOF or a reset; a time-out would leave `rest` empty too, so the
        // elapsed time below is what says they were closed.
        let _ = s.read_to_end(&mut rest);
    }
    assert!(
        t0.elapsed() < Duration::from_secs(5),
        "the silent refused connections were held {:?}",
        t0.elapsed()
    );
    // Once it closes one, the first address is served again.
    drop(held.pop());
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let reply = get_healthz(connect_from([127, 0, 0, 1]));
        if reply.starts_with("HTTP/1.1 200") {
            break;
        }
        assert!(Instant::now() < deadline, "still refused: {reply}");
        std::thread::sleep(Duration::from_millis(50));
    }
    drop(held);
    // The server sees the dropped connections close a moment later: until
    // then this address may still be at its cap.
    let deadline = Instant::now() + Duration::from_secs(10);
    let metrics = loop {
        let r = svc.get("/metrics");
        if r.status == 200 {
            break r.text;
        }
        assert_eq!(r.status, 429, "{}", r.text);
        assert!(Instant::now() < deadline, "still refused: {}", r.text);
        std::thread::sleep(Duration::from_millis(50));
    };
    let refused: f64 = metrics
        .lines()
        .find_map(|l| l.strip_prefix("cranetwin_http_connections_refused_total "))
        .expect("the refusals metric")
        .trim()
        .parse()
        .unwrap();
    assert!(refused >= 21.0, "refused {refused}");
}

/// A REST batch is judged sample by sample: a `null` (a value the sensor
/// lost) makes that sample `malformed`, not the batch a 400. A sample
/// timed far ahead of the service's clock is refused as `future`: taken,
/// it would make every true sample after it `out_of_order` and keep a
/// silent feed from faulting its run.
#[test]
fn a_rest_batch_is_judged_per_sample_and_future_samples_are_refused() {
    let (_dir, svc) = start("per-sample");
    let id = create_twin(
        &svc,
        &gantry_twin(json!({"kind": "rest", "timeout_s": 1.0})),
    );
    let feed = format!("/api/v1/twins/{id}/feed");
    let t = now_s();
    let r = svc.post(
        &feed,
        &json!({"samples": [sample(t, 0.1),
            {"version": 1, "time_s": t + 0.05, "heave_m": null, "roll_rad": 0.0, "pitch_rad": 0.0},
            sample(t + 100_000.0, 0.2),
            sample(t + 0.1, 0.3)]}),
    );
    assert_eq!(r.status, 200, "{}", r.text);
    let res = r.json();
    assert_eq!(res["accepted"], 2, "{res}");
    assert_eq!(
        res["rejected"],
        json!([{"index": 1, "reason": "malformed"}, {"index": 2, "reason": "future"}]),
        "{res}"
    );
    let doc = svc.get(&format!("/api/v1/twins/{id}")).json();
    assert_eq!(doc["feed"]["rejected"]["malformed"], 1, "{doc}");
    assert_eq!(doc["feed"]["rejected"]["future"], 1, "{doc}");
    assert_eq!(doc["feed"]["newest_time_s"], json!(t + 0.1), "{doc}");
    let metrics = svc.get("/metrics").text;
    assert!(
        metrics.contains("cranetwin_feed_samples_rejected_total{reason=\"future\"} 1"),
        "{metrics}"
    );
    // The feed then goes silent: its realtime transfer faults as stale.
    let r = svc.post(
        &feed,
        &json!({"samples": [sample(now_s().max(t + 0.2), 0.0)]}),
    );
    assert_eq!(r.json()["accepted"], 1, "{}", r.text);
    let run = start_transfer(
        &svc,
        &id,
        &json!({"target": {"y": 1.0}, "planner": {"kind": "smooth_step", "duration_s": 3.0}, "settle_s": 1.0}),
    );
    let done = svc.wait_run(&run, Duration::from_secs(20));
    assert_eq!(done["status"], "faulted", "{done}");
    assert!(
        done["fault_reason"].as_str().unwrap().contains("stale"),
        "{done}"
    );
}

fn sample(t: f64, heave: f64) -> Value {
    json!({"version": 1, "time_s": t, "heave_m": heave, "roll_rad": 0.01 * heave, "pitch_rad": 0.0})
}

#[test]
fn a_rest_feed_drives_a_realtime_transfer_and_a_silent_feed_faults_it() {
    let (_dir, svc) = start("restfeed");
    let twin = create_twin(
        &svc,
        &gantry_twin(json!({"kind": "rest", "timeout_s": 0.5})),
    );
    // Starting without a feed is refused.
    let r = svc.post(
        &format!("/api/v1/twins/{twin}/transfers"),
        &json!({"target": {"y": 1.0}}),
    );
    assert_eq!(r.status, 409, "{}", r.text);
    // Out of order, duplicate, invalid samples are refused and counted.
    let t0 = now_s();
    let r = svc.post(
        &format!("/api/v1/twins/{twin}/feed"),
        &json!({"samples": [sample(t0, 0.0), sample(t0, 0.1), sample(t0 - 1.0, 0.1),
                            {"version": 1, "time_s": t0 + 0.01, "heave_m": 0.0, "roll_rad": 0.0, "pitch_rad": 0.0, "status": "invalid"},
                            {"version": 2, "time_s": t0 + 0.02, "heave_m": 0.0, "roll_rad": 0.0, "pitch_rad": 0.0}]}),
    );
    assert_eq!(r.status, 200, "{}", r.text);
    let res = r.json();
    assert_eq!(res["accepted"], 1, "{res}");
    let reasons: Vec<&str> = res["rejected"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["reason"].as_str().unwrap())
        .collect();
    assert_eq!(
        reasons,
        [
            "duplicate",
            "out_of_order",
            "invalid",
            "unsupported_version"
        ]
    );
    // Feed at 20 Hz from a thread while a 2 s transfer runs in real time.
    let base = svc.base.clone();
    let feeder = std::thread::spawn(move || {
        let agent: ureq::Agent = ureq::Agent::config_builder()
            .http_status_as_error(false)
            .build()
            .into();
        let start = Instant::now();
        while start.elapsed() < Duration::from_millis(3500) {
            let t = now_s();
            let heave = 0.2 * (1.25 * (t - t0)).sin();
            let body = json!({"samples": [sample(t, heave)]}).to_string();
            let _ = agent
                .post(format!("{base}/api/v1/twins/{twin}/feed"))
                .header("content-type", "application/json")
                .send(&body);
            std::thread::sleep(Duration::from_millis(50));
        }
    });
    std::thread::sleep(Duration::from_millis(300));
    let twin_id = svc.get("/api/v1/twins").json()["items"][0]["id"]
        .as_str()
        .unwrap()
        .to_string();
    let run = start_transfer(
        &svc,
        &twin_id,
        &json!({"target": {"y": 0.5}, "planner": {"kind": "smooth_step", "duration_s": 1.5}, "settle_s": 0.5}),
    );
    let started = Instant::now();
    let done = svc.wait_run(&run, Duration::from_secs(20));
    let took = started.elapsed().as_secs_f64();
    assert_eq!(done["status"], "finished", "{done}");
    // Paced to the wall clock: 2 s of run take about 2 s.
    assert!(took > 1.8, "{took}");
    // With no playout delay the run is past the newest sample nearly
    // always (less when the workers lag the wall clock), by up to a sample
    // period (50 ms) and the feed's latency.
    let feed = &done["metrics"]["feed"];
    assert!(
        feed["extrapolated_fraction"].as_f64().unwrap() > 0.3,
        "{done}"
    );
    let ahead = feed["max_extrapolation_s"].as_f64().unwrap();
    assert!((0.02..1.0).contains(&ahead), "{done}");
    feeder.join().unwrap();
    std::thread::sleep(Duration::from_millis(700));
    // Heave reached the twin: the stored vessel motion is not still.
    let twin = svc.get(&format!("/api/v1/twins/{twin_id}")).json();
    assert!(twin["feed"]["accepted"].as_u64().unwrap() > 40, "{twin}");
    // What a playout delay must cover: samples 50 ms apart (and the
    // feeder's request time), each stamped just before it was sent.
    let interval = twin["feed"]["recent_max_interval_s"].as_f64().unwrap();
    assert!((0.05..0.5).contains(&interval), "{twin}");
    let latency = twin["feed"]["recent_max_latency_s"].as_f64().unwrap();
    assert!((0.0..0.3).contains(&latency), "{twin}");
    replays_of_the_recorded_feed(&svc, &run);
    // The feed has gone silent: a new transfer is refused as stale, and a
    // run whose feed stops faults.
    let r = svc.post(
        &format!("/api/v1/twins/{twin_id}/transfers"),
        &json!({"target": {"y": 0.0}}),
    );
    assert_eq!(r.status, 409, "{}", r.text);
    assert!(
        r.json()["detail"].as_str().unwrap().contains("stale"),
        "{}",
        r.text
    );
    let t = now_s();
    svc.post(
        &format!("/api/v1/twins/{twin_id}/feed"),
        &json!({"samples": [sample(t, 0.0)]}),
    );
    let run = start_transfer(
        &svc,
        &twin_id,
        &json!({"target": {"y": 0.0}, "planner": {"kind": "smooth_step", "duration_s": 5.0}}),
    );
    let done = svc.wait_run(&run, Duration::from_secs(20));
    assert_eq!(done["status"], "faulted", "{done}");
    assert!(
        done["fault_reason"].as_str().unwrap().contains("stale"),
        "{done}"
    );
    let twin = svc.get(&format!("/api/v1/twins/{twin_id}")).json();
    assert_eq!(twin["state"], "faulted");
    // PATCH resets a faulted twin.
    let r = svc.send("PATCH", &format!("/api/v1/twins/{twin_id}"), "{}");
    assert_eq!(r.json()["state"], "idle", "{}", r.text);
    // A sensor that keeps talking but marks every sample invalid: the
    // transfer faults when the last usable sample is too old, and says why.
    svc.post(
        &format!("/api/v1/twins/{twin_id}/feed"),
        &json!({"samples": [sample(now_s(), 0.0)]}),
    );
    let run = start_transfer(
        &svc,
        &twin_id,
        &json!({"target": {"y": 0.5}, "planner": {"kind": "smooth_step", "duration_s": 5.0}}),
    );
    let until = Instant::now() + Duration::from_millis(1500);
    while Instant::now() < until {
        let mut bad = sample(now_s(), 0.0);
        bad["status"] = json!("invalid");
        svc.post(
            &format!("/api/v1/twins/{twin_id}/feed"),
            &json!({"samples": [bad]}),
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let done = svc.wait_run(&run, Duration::from_secs(20));
    assert_eq!(done["status"], "faulted", "{done}");
    let why = done["fault_reason"].as_str().unwrap();
    assert!(why.contains("stale") && why.contains("invalid"), "{done}");

    // 0.3 s behind the feed: run time 0 stands for the sender's time 0.3 s
    // before the transfer was planned, and the fault still comes 0.5 s
    // after the newest sample on the wall clock.
    let r = svc.send(
        "PATCH",
        &format!("/api/v1/twins/{twin_id}"),
        &json!({"motion": {"kind": "rest", "timeout_s": 0.5, "playout_delay_s": 0.3}}).to_string(),
    );
    assert_eq!(r.status, 200, "{}", r.text);
    assert_eq!(r.json()["motion"]["playout_delay_s"], 0.3, "{}", r.text);
    let newest = now_s();
    svc.post(
        &format!("/api/v1/twins/{twin_id}/feed"),
        &json!({"samples": [sample(newest, 0.0)]}),
    );
    let before = now_s();
    let run = start_transfer(
        &svc,
        &twin_id,
        &json!({"target": {"y": 0.5}, "planner": {"kind": "smooth_step", "duration_s": 5.0}}),
    );
    let after = now_s();
    let done = svc.wait_run(&run, Duration::from_secs(20));
    assert_eq!(done["status"], "faulted", "{done}");
    assert!(
        done["fault_reason"].as_str().unwrap().contains("stale"),
        "{done}"
    );
    let epoch = done["epoch_unix_s"].as_f64().unwrap();
    assert!(
        (before - 0.3 - 1e-3..=after - 0.3 + 1e-3).contains(&epoch),
        "epoch {epoch}, planned within [{before}, {after}]"
    );
    // The newest sample sits at run time newest − epoch (a little over
    // 0.3 s), which the run reaches 0.3 s later on the wall clock; it
    // faults 0.5 s after the sample's time, at run time a little over
    // 0.5 s (0.8 s without the compensation).
    let faulted_at = done["simulated_s"].as_f64().unwrap();
    let due = newest - epoch + 0.5 - 0.3;
    assert!(
        (faulted_at - due).abs() < 0.05,
        "faulted at run time {faulted_at} s, due at {due} s: {done}"
    );
    // A sample that comes 0.4 s after its time is the feed's latency (and
    // newer than the last one, sent over 0.5 s ago).
    std::thread::sleep(Duration::from_millis(500));
    svc.post(
        &format!("/api/v1/twins/{twin_id}/feed"),
        &json!({"samples": [sample(now_s() - 0.4, 0.0)]}),
    );
    let twin = svc.get(&format!("/api/v1/twins/{twin_id}")).json();
    let latency = twin["feed"]["recent_max_latency_s"].as_f64().unwrap();
    assert!((0.4..1.0).contains(&latency), "{twin}");
}

/// The feed `run` received, replayed as fast as possible on another twin:
/// with the same controller the trajectory is the live run's, bit for bit;
/// with another it differs, on the same sea.
fn replays_of_the_recorded_feed(svc: &Service, run: &str) {
    let request = json!({"target": {"y": 0.5}, "planner": {"kind": "smooth_step", "duration_s": 1.5},
                         "settle_s": 0.5, "pace": "fast"});
    let csv = |run: &str| {
        let r = svc.get(&format!("/api/v1/runs/{run}/trajectory?format=csv"));
        assert_eq!(r.status, 200, "{}", r.text);
        r.text
    };
    let live = csv(run);
    let same = create_twin(
        svc,
        &gantry_twin(json!({"kind": "recorded", "run_id": run})),
    );
    let replay = start_transfer(svc, &same, &request);
    let done = svc.wait_run(&replay, Duration::from_secs(20));
    assert_eq!(done["status"], "finished", "{done}");
    assert!(live.lines().count() > 30);
    assert!(
        live == csv(&replay),
        "the replay's trajectory differs from the live run's"
    );
    let first_replay = replay;

    let mut other = gantry_twin(json!({"kind": "recorded", "run_id": run}));
    other["controller"]["law"]["gains"][0]["kp"] = json!(80000.0);
    let other = create_twin(svc, &other);
    let replay = start_transfer(svc, &other, &request);
    let done = svc.wait_run(&replay, Duration::from_secs(20));
    assert_eq!(done["status"], "finished", "{done}");
    let (a, b) = (live.clone(), csv(&replay));
    assert_eq!(a.lines().count(), b.lines().count());
    assert!(a != b, "another controller gave the same trajectory");

    // A replay, or no run, cannot be a recorded source: create and PATCH
    // name the field and change nothing.
    let twins_before = svc.get("/api/v1/twins?limit=500").json()["items"]
        .as_array()
        .unwrap()
        .len();
    for (run_id, reason) in [
        (replay.as_str(), "is itself a replay"),
        ("no-such-run", "no run"),
    ] {
        let r = svc.post(
            "/api/v1/twins",
            &gantry_twin(json!({"kind": "recorded", "run_id": run_id})),
        );
        assert_eq!(r.status, 422, "{}", r.text);
        assert!(
            r.text.contains("motion.run_id") && r.text.contains(reason),
            "{}",
            r.text
        );
        let before = svc.get(&format!("/api/v1/twins/{other}")).json();
        let r = svc.send(
            "PATCH",
            &format!("/api/v1/twins/{other}"),
            &json!({"motion": {"kind": "recorded", "run_id": run_id}}).to_string(),
        );
        assert_eq!(r.status, 422, "{}", r.text);
        assert!(
            r.text.contains("motion.run_id") && r.text.contains(reason),
            "{}",
            r.text
        );
        assert_eq!(
            svc.get(&format!("/api/v1/twins/{other}")).json()["motion"],
            before["motion"]
        );
    }
    let twins_after = svc.get("/api/v1/twins?limit=500").json()["items"]
        .as_array()
        .unwrap()
        .len();
    assert_eq!(twins_after, twins_before);

    // A run that a twin replays is kept; one that none replays is deleted,
    // and the others keep their samples.
    let r = svc.delete(&format!("/api/v1/runs/{run}"));
    assert_eq!(r.status, 409, "{}", r.text);
    assert!(r.text.contains("recorded motion of twin"), "{}", r.text);
    let r = svc.delete(&format!("/api/v1/runs/{first_replay}"));
    assert_eq!(r.status, 204, "{}", r.text);
    assert_eq!(svc.get(&format!("/api/v1/runs/{first_replay}")).status, 404);
    let r = svc.get(&format!("/api/v1/runs/{first_replay}/trajectory"));
    assert_eq!(r.status, 404, "{}", r.text);
    assert_eq!(
        svc.delete(&format!("/api/v1/runs/{first_replay}")).status,
        404
    );
    assert!(live == csv(run), "the recorded run changed");
}

/// A DELETE of a run, and a PATCH or a create that names the run as a
/// twin's recorded motion, sent together: one of them wins, never both (a
/// twin replaying a run that is gone). The check of the run and the twin
/// taking it are one turn against the DELETE's look at the twins
/// (`AppState::recorded_motion`). The DELETE is sent up to 3.5 ms after
/// the other, so that it lands in the window between its check and its
/// change; PATCH and create take turns.
#[test]
fn a_run_deleted_while_a_twin_takes_it_is_never_both_deleted_and_replayed() {
    let (_dir, svc) = start("delete-vs-patch");
    let source = create_twin(
        &svc,
        &gantry_twin(json!({"kind": "rest", "timeout_s": 5.0})),
    );
    let target = create_twin(&svc, &gantry_twin(json!({"kind": "still"})));
    // A short paced run on the REST feed, which took samples.
    let feed = |t: f64| {
        let r = svc.post(
            &format!("/api/v1/twins/{source}/feed"),
            &json!({"samples": [sample(t, 0.01)]}),
        );
        assert_eq!(r.status, 200, "{}", r.text);
    };
    let fresh_run = || {
        feed(now_s());
        let run = start_transfer(
            &svc,
            &source,
            &json!({"target": {"y": 0.1}, "planner": {"kind": "smooth_step", "duration_s": 0.2}, "settle_s": 0.1}),
        );
        std::thread::sleep(Duration::from_millis(100));
        feed(now_s());
        let done = svc.wait_run(&run, Duration::from_secs(20));
        assert_eq!(done["status"], "finished", "{done}");
        run
    };
    let recorded = |run: &str| json!({"kind": "recorded", "run_id": run});
    let still = json!({"motion": {"kind": "still"}}).to_string();
    let twin_count = || svc.get("/api/v1/twins").json()["total"].clone();
    let mut run = fresh_run();
    let (mut twin_first, mut delete_first) = (0, 0);
    for i in 0..32u64 {
        let delay = Duration::from_micros(500 * (i % 8));
        let create = i % 2 == 1;
        let twins_before = twin_count();
        let (take, delete) = std::thread::scope(|s| {
            let take = s.spawn(|| {
                if create {
                    svc.post("/api/v1/twins", &gantry_twin(recorded(&run)))
                } else {
                    let body = json!({"motion": recorded(&run)}).to_string();
                    svc.send("PATCH", &format!("/api/v1/twins/{target}"), &body)
                }
            });
            let delete = s.spawn(|| {
                std::thread::sleep(delay);
                svc.delete(&format!("/api/v1/runs/{run}"))
            });
            (take.join().unwrap(), delete.join().unwrap())
        });
        let how = if create { "create" } else { "PATCH" };
        match (take.status, delete.status) {
            (200 | 201, 409) => {
                // The twin replays the run, which is kept; then it lets go.
                twin_first += 1;
                assert!(
                    delete.text.contains("recorded motion of twin"),
                    "{}",
                    delete.text
                );
                assert_eq!(svc.get(&format!("/api/v1/runs/{run}")).status, 200);
                let r = if create {
                    let id = take.json()["id"].as_str().unwrap().to_string();
                    svc.delete(&format!("/api/v1/twins/{id}"))
                } else {
                    svc.send("PATCH", &format!("/api/v1/twins/{target}"), &still)
                };
                assert!(matches!(r.status, 200 | 204), "{}", r.text);
            }
            (422, 204) => {
                // The run is gone, and no twin took it.
                delete_first += 1;
                assert!(take.text.contains("motion.run_id"), "{}", take.text);
                let twin = svc.get(&format!("/api/v1/twins/{target}")).json();
                assert_eq!(twin["motion"]["kind"], "still", "{twin}");
                assert_eq!(twin_count(), twins_before);
                run = fresh_run();
            }
            (t, d) => panic!(
                "round {i} (DELETE {} µs after the {how}): {how} {t} {}, DELETE {d} {}",
                delay.as_micros(),
                take.text,
                delete.text
            ),
        }
    }
    eprintln!("the twin first {twin_first}, the DELETE first {delete_first} of 32");
}

#[test]
fn zenoh_carries_telemetry_events_status_and_a_live_feed() {
    let (_dir, svc) = start("zenoh");
    let mut spec = gantry_twin(json!({"kind": "zenoh", "timeout_s": 1.0}));
    spec["vessel"] = json!("mv-zenoh");
    let twin = create_twin(&svc, &spec);
    let doc = svc.get(&format!("/api/v1/twins/{twin}")).json();
    let feed_key = doc["keys"]["feed"].as_str().unwrap().to_string();
    assert_eq!(feed_key, "vessels/mv-zenoh/motion");
    test_runtime().block_on(async {
        // A second session, a peer that connects to the service over TCP.
        let cfg = cranetwin_api::bus::peer_config(&[], std::slice::from_ref(&svc.zenoh_endpoint));
        let session = zenoh::open(zenoh::Config::from_json5(&cfg.to_string()).unwrap()).await.unwrap();
        let state_sub = session.declare_subscriber(doc["keys"]["state"].as_str().unwrap()).await.unwrap();
        let events_sub = session.declare_subscriber(doc["keys"]["events"].as_str().unwrap()).await.unwrap();
        let publisher = session.declare_publisher(feed_key.clone()).await.unwrap();
        tokio::time::sleep(Duration::from_millis(500)).await;
        // The status queryable answers with the twin's document.
        // A query on a wildcard finds it, under its own key.
        let replies = session.get("cranetwin/mv-zenoh/*/status").await.unwrap();
        let reply = tokio::time::timeout(Duration::from_secs(5), replies.recv_async()).await.unwrap().unwrap();
        let answer = reply.result().unwrap();
        assert_eq!(answer.key_expr().as_str(), doc["keys"]["status"].as_str().unwrap());
        assert_eq!(answer.encoding(), &zenoh::bytes::Encoding::APPLICATION_JSON);
        let status: Value = serde_json::from_slice(&answer.payload().to_bytes()).unwrap();
        assert_eq!(status["id"], twin);
        assert_eq!(status["state"], "idle");
        // Feed at 20 Hz, with a NaN (null) and a duplicate among them.
        let feeding = tokio::spawn(async move {
            let t0 = now_s();
            let mut last = 0.0;
            for k in 0..80 {
                let t = now_s();
                let payload = match k {
                    10 => json!({"version": 1, "time_s": t, "heave_m": null, "roll_rad": 0.0, "pitch_rad": 0.0}).to_string(),
                    20 => sample(last, 0.0).to_string(),
                    _ => sample(t, 0.3 * (1.25 * (t - t0)).sin()).to_string(),
                };
                last = t;
                publisher.put(payload).await.unwrap();
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
        });
        tokio::time::sleep(Duration::from_millis(600)).await;
        let run = start_transfer(&svc, &twin, &json!({"target": {"y": 0.5}, "planner": {"kind": "smooth_step", "duration_s": 1.0}, "settle_s": 0.5}));
        // Telemetry at about 20 Hz while the run lasts 1.5 s.
        let mut states = Vec::new();
        let until = Instant::now() + Duration::from_millis(1200);
        while Instant::now() < until {
            if let Ok(Ok(s)) = tokio::time::timeout(Duration::from_millis(200), state_sub.recv_async()).await {
                assert_eq!(s.encoding(), &zenoh::bytes::Encoding::APPLICATION_JSON);
                states.push(serde_json::from_slice::<Value>(&s.payload().to_bytes()).unwrap());
            }
        }
        assert!(states.len() >= 15, "{} state messages", states.len());
        let last = states.last().unwrap();
        assert_eq!(last["run_id"], run);
        assert!(last["q"]["y"].is_number() && last["sway_ground_rad"].is_array(), "{last}");
        let ts: Vec<f64> = states.iter().map(|s| s["t_s"].as_f64().unwrap()).collect();
        assert!(ts.windows(2).all(|w| w[1] > w[0]));
        let done = svc.wait_run(&run, Duration::from_secs(20));
        assert_eq!(done["status"], "finished", "{done}");
        let mut events = Vec::new();
        while let Ok(Ok(e)) = tokio::time::timeout(Duration::from_millis(500), events_sub.recv_async()).await {
            assert_eq!(e.encoding(), &zenoh::bytes::Encoding::APPLICATION_JSON);
            events.push(serde_json::from_slice::<Value>(&e.payload().to_bytes()).unwrap()["event"].as_str().unwrap().to_string());
        }
        assert_eq!(events, ["started", "finished"]);
        feeding.await.unwrap();
        let doc = svc.get(&format!("/api/v1/twins/{twin}")).json();
        assert_eq!(doc["feed"]["rejected"]["malformed"], 1, "{doc}");
        assert_eq!(doc["feed"]["rejected"]["duplicate"], 1, "{doc}");
        assert!(doc["feed"]["accepted"].as_u64().unwrap() >= 70, "{doc}");
        session.close().await.unwrap();
    });
    let metrics = svc.get("/metrics").text;
    assert!(
        metrics.contains("cranetwin_feed_samples_rejected_total{reason=\"malformed\"} 1"),
        "{metrics}"
    );
    assert!(
        metrics.contains("cranetwin_twins{state=\"idle\"} 1"),
        "{metrics}"
    );
}

/// `/metrics` counts the workers' busy time: nothing while idle, the
/// stepping of a simulation once it ran, never more than the workers'
/// wall time.
#[test]
fn the_workers_busy_time_is_counted() {
    let (_dir, svc) = start("busy-time");
    let started = Instant::now();
    let workers = svc.metric("cranetwin_workers");
    assert!(workers >= 1.0);
    assert_eq!(svc.metric("cranetwin_worker_busy_seconds_total"), 0.0);
    let r = svc.post(
        "/api/v1/simulations",
        &example(&checked_in_openapi(), "SimulationRequest"),
    );
    assert_eq!(r.status, 202, "{}", r.text);
    let run = r.json()["run_id"].as_str().unwrap().to_string();
    assert_eq!(
        svc.wait_run(&run, Duration::from_secs(60))["status"],
        "finished"
    );
    // Published once a second, and when a worker runs out of runs.
    let deadline = Instant::now() + Duration::from_secs(5);
    while svc.metric("cranetwin_worker_busy_seconds_total") == 0.0 {
        assert!(Instant::now() < deadline, "no busy time counted");
        std::thread::sleep(Duration::from_millis(100));
    }
    let busy = svc.metric("cranetwin_worker_busy_seconds_total");
    assert!(
        busy <= started.elapsed().as_secs_f64() * workers,
        "{busy} s busy in {:?} on {workers} workers",
        started.elapsed()
    );
}

/// A paced run whose service is held up (SIGSTOP for 0.4 s, as a host
/// that takes the CPU away) catches up and finishes, and its time more than
/// a telemetry period (50 ms) behind is counted: about 0.35 s.
#[test]
fn a_held_up_paced_run_counts_the_time_it_was_stale() {
    let (_dir, svc) = start("stale-time");
    let twin = create_twin(&svc, &gantry_twin(json!({"kind": "still"})));
    let run = start_transfer(
        &svc,
        &twin,
        &json!({"target": {"y": 1.0}, "planner": {"kind": "smooth_step", "duration_s": 2.0}, "settle_s": 1.0}),
    );
    std::thread::sleep(Duration::from_millis(1200));
    let before = svc.metric("cranetwin_stale_twin_seconds_total");
    let signal = |sig: &str| {
        let status = std::process::Command::new("kill")
            .args([sig, &svc.child.id().to_string()])
            .status()
            .unwrap();
        assert!(status.success(), "kill {sig}");
    };
    signal("-STOP");
    std::thread::sleep(Duration::from_millis(400));
    signal("-CONT");
    let done = svc.wait_run(&run, Duration::from_secs(20));
    assert_eq!(done["status"], "finished", "{done}");
    // Published once a second, and when a worker runs out of runs.
    std::thread::sleep(Duration::from_millis(1200));
    let stale = svc.metric("cranetwin_stale_twin_seconds_total") - before;
    eprintln!("held up 0.4 s: {stale:.3} s stale");
    assert!((0.25..1.5).contains(&stale), "{stale} s stale");
}

/// Five paced twins of one plant on one worker, the capacity bench's 2-SMC
/// on the 3-D boom at sea: four of them are stepped together, the plant's
/// stages and the controllers' nominal pass over SIMD lanes
/// (`cranetwin_lane_steps_total`), and every twin's stored trajectory is
/// the one a service stepping each twin alone (`step_in_lanes = false`)
/// stores, byte for byte.
#[test]
fn paced_twins_stepped_in_lanes_store_what_they_store_alone() {
    let boom: Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("bench/service-boom-3d-smc2.json")).unwrap(),
    )
    .unwrap();
    let trajectories = |name: &str, config: &str| -> (Vec<String>, f64) {
        let (_dir, svc) = start_configured(name, config);
        let twins: Vec<String> = (0..5)
            .map(|_| create_twin(&svc, &twin_from_scenario(&boom)))
            .collect();
        let runs: Vec<String> = twins
            .iter()
            .enumerate()
            .map(|(k, twin)| {
                start_transfer(
                    &svc,
                    twin,
                    &json!({"target": {"alpha": 0.05 + 0.02 * k as f64},
                            "planner": {"kind": "smooth_step", "duration_s": 1.5},
                            "settle_s": 0.5}),
                )
            })
            .collect();
        let csv = finished_trajectories(&svc, &runs, Duration::from_secs(30));
        (csv, svc.metric("cranetwin_lane_steps_total"))
    };
    let (grouped, lane_steps) = trajectories("lanes-on", "workers = 1\n");
    let (alone, no_lane_steps) = trajectories("lanes-off", "workers = 1\nstep_in_lanes = false\n");
    assert!(lane_steps > 0.0, "no step in lanes");
    assert_eq!(no_lane_steps, 0.0);
    same_trajectories(&grouped, &alone, 40, "twin");
}

/// Each of `grouped` has more than `rows` lines and is, byte for byte,
/// the trajectory of the same run in `alone`.
fn same_trajectories(grouped: &[String], alone: &[String], rows: usize, what: &str) {
    for (k, (g, a)) in grouped.iter().zip(alone).enumerate() {
        assert!(
            g.lines().count() > rows,
            "{what} {k}: {} rows",
            g.lines().count()
        );
        assert!(g == a, "{what} {k}: the trajectories differ");
    }
}

/// The CSV trajectories of `runs` once each has finished (within
/// `timeout`), and time for the workers to publish their step counters
/// (once a second, and when a worker runs out of runs).
fn finished_trajectories(svc: &Service, runs: &[String], timeout: Duration) -> Vec<String> {
    let csv = runs
        .iter()
        .map(|run| {
            let done = svc.wait_run(run, timeout);
            assert_eq!(done["status"], "finished", "{done}");
            let r = svc.get(&format!("/api/v1/runs/{run}/trajectory?format=csv"));
            assert_eq!(r.status, 200, "{}", r.text);
            r.text
        })
        .collect();
    std::thread::sleep(Duration::from_millis(1200));
    csv
}

/// A sweep of fast simulations on one worker, one crane with another
/// payload (its mass and area), switching gain and gusty wind each (a
/// what-if over a fleet):
/// the worker steps them four at a time over SIMD lanes, as it does paced
/// twins, each lane in its own wind, and every simulation stores the
/// trajectory a service stepping each alone stores, byte for byte.
#[test]
fn fast_simulations_stepped_in_lanes_store_what_they_store_alone() {
    let boom: Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("bench/service-boom-3d-smc2.json")).unwrap(),
    )
    .unwrap();
    let sweep: Vec<Value> = (0..5)
        .map(|k| {
            let mut s = boom.clone();
            s["duration_s"] = json!(20.0);
            s["reference"][0]["duration_s"] = json!(10.0);
            s["model"]["params"] = json!({"payload_mass_kg": 8.0e3 + 1.0e3 * k as f64});
            s["model"]["wind"] = json!({"payload_area_m2": 1.0 + 0.5 * k as f64});
            s["wind"] = json!({"mean_speed_m_s": 6.0 + 2.0 * k as f64, "direction_rad": 0.4 * k as f64,
                               "gust": {"kind": "npd"}, "components": 50, "seed": k});
            s["controller"]["law"]["eta"] = json!([25.0 + 2.0 * k as f64, 30.0, 30.0]);
            json!({"scenario": s, "pace": "fast"})
        })
        .collect();
    let trajectories = |name: &str, config: &str| -> (Vec<String>, [f64; 3]) {
        let (_dir, svc) = start_configured(name, config);
        let runs: Vec<String> = sweep
            .iter()
            .map(|req| {
                let r = svc.post("/api/v1/simulations", req);
                assert_eq!(r.status, 202, "{}", r.text);
                r.json()["run_id"].as_str().unwrap().to_string()
            })
            .collect();
        let csv = finished_trajectories(&svc, &runs, Duration::from_secs(120));
        let counts = [
            "cranetwin_lane_steps_total",
            "cranetwin_control_lane_steps_total",
            "cranetwin_steps_total",
        ]
        .map(|m| svc.metric(m));
        (csv, counts)
    };
    let (grouped, [lanes, controls, steps]) = trajectories("fast-lanes-on", "workers = 1\n");
    let (alone, [no_lanes, _, steps_alone]) =
        trajectories("fast-lanes-off", "workers = 1\nstep_in_lanes = false\n");
    eprintln!("{lanes} of {steps} steps in lanes, {controls} with the controllers' passes");
    // 20 000 steps of 1 ms and the step that writes the last row, each.
    assert_eq!(steps, 5.0 * 20001.0);
    assert_eq!(steps_alone, steps);
    assert_eq!(no_lanes, 0.0);
    // Four of the five step together from the fourth's start to the first
    // one's end; the fifth, and each run before its group forms, alone
    // (the posts take a few of the runs' milliseconds each).
    assert!(lanes >= 0.5 * steps, "{lanes} of {steps} steps in lanes");
    assert!(
        controls >= 0.5 * steps,
        "{controls} of {steps} with the passes in lanes"
    );
    same_trajectories(&grouped, &alone, 250, "simulation");
    // The sweep's members differ: the comparison is not of one run.
    assert!(grouped[0] != grouped[4]);
}

/// A mixed fleet on one worker, its twins started in turn: a gantry, a
/// boom, a boom with a longer jib, a gantry, …, each boom of the first
/// kind with its own payload and hoist friction. The worker keeps the
/// runs of one plant (model and parameters, the payload mass, the
/// friction coefficients and the drag's factor aside) side by side, so that they form groups
/// and step in lanes; a group of two plants would not.
#[test]
fn a_mixed_fleet_is_grouped_by_plant() {
    let (_dir, svc) = start_configured("lanes-mixed", "workers = 1\n");
    let boom: Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("bench/service-boom-3d-smc2.json")).unwrap(),
    )
    .unwrap();
    let gantry = gantry_twin(json!({"kind": "still"}));
    let loaded = |k: usize| {
        let mut doc = twin_from_scenario(&boom);
        doc["model"]["params"] = json!({"payload_mass_kg": 10.0e3 + 1.0e3 * k as f64});
        doc["model"]["friction"] = json!({"viscous": [0.0, 0.0, 2.0 * k as f64, 0.0, 0.0],
                                          "coulomb": [0.0, 0.0, 0.0, 0.0, 0.0]});
        doc
    };
    let mut longer = twin_from_scenario(&boom);
    longer["model"]["params"] = json!({"boom_length_m": 22.0});
    let mut runs = Vec::new();
    for k in 0..12 {
        let (doc, target) = match k % 3 {
            0 => (gantry.clone(), json!({"y": 1.0})),
            1 => (loaded(k), json!({"alpha": 0.1})),
            _ => (longer.clone(), json!({"alpha": 0.1})),
        };
        let twin = create_twin(&svc, &doc);
        runs.push(start_transfer(
            &svc,
            &twin,
            &json!({"target": target, "planner": {"kind": "smooth_step", "duration_s": 1.5}, "settle_s": 0.5}),
        ));
    }
    for run in &runs {
        let done = svc.wait_run(run, Duration::from_secs(30));
        assert_eq!(done["status"], "finished", "{done}");
    }
    // Published once a second, and when the worker runs out of runs.
    std::thread::sleep(Duration::from_millis(1200));
    let (lanes, controls, steps) = (
        svc.metric("cranetwin_lane_steps_total"),
        svc.metric("cranetwin_control_lane_steps_total"),
        svc.metric("cranetwin_steps_total"),
    );
    eprintln!("{lanes} of {steps} steps in lanes, {controls} with the controllers' passes");
    assert!(lanes > 0.5 * steps, "{lanes} of {steps} steps in lanes");
    // The booms' 2-SMCs (two thirds of the twins) sample every step with
    // their plant as the nominal model; the gantries' laws take no pass.
    assert!(
        controls > 0.4 * steps && controls < 0.75 * steps,
        "{controls} of {steps} steps with the controllers' passes in lanes"
    );
}

/// A runtime for the tests' own Zenoh sessions.
fn test_runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap()
}

/// The router a client service waits for comes up: a Zenoh session in
/// router mode on `port`, loopback only, no scouting. Returns once the
/// service has joined it.
async fn router_joined_by(svc: &Service, port: u16) -> zenoh::Session {
    let cfg = json!({
        "mode": "router",
        "listen": {"endpoints": [format!("tcp/127.0.0.1:{port}")]},
        "connect": {"endpoints": []},
        "scouting": {"multicast": {"enabled": false}, "gossip": {"enabled": false}},
    });
    let router = zenoh::open(zenoh::Config::from_json5(&cfg.to_string()).unwrap())
        .await
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(20);
    while svc.metric("cranetwin_zenoh_session_open") != 1.0 {
        assert!(
            Instant::now() < deadline,
            "the service did not join the router"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    router
}

/// A twin whose stored feed key the bus refuses (a key an older version
/// let in) comes up faulted with the reason, and stored so: at start-up
/// with the session open, and when a session that waited for its router
/// opens later. A PATCH to a good key mends it.
#[test]
fn a_stored_feed_key_the_bus_refuses_faults_its_twin_at_start_up_and_at_a_late_open() {
    let dir = Scratch::new("refused-key");
    let db = dir.0.join("cranetwin.db");
    let svc = Service::start(&dir.0, &db, free_port());
    let good_key = format!("tests/refused/{}", std::process::id());
    let twin = create_twin(
        &svc,
        &gantry_twin(json!({"kind": "zenoh", "key": good_key, "timeout_s": 1.0})),
    );
    let path = format!("/api/v1/twins/{twin}");
    assert_eq!(svc.terminate(), 0);
    // What an older version might have stored: a key with an empty chunk.
    let break_key = format!(
        "UPDATE twins SET spec_json = json_set(spec_json, '$.spec.motion.key', 'a//b'), \
         state = 'idle', fault_reason = NULL WHERE id = '{twin}'"
    );
    let stored = format!("SELECT state, fault_reason FROM twins WHERE id = '{twin}'");
    common::service::sqlite(&db, &break_key);
    assert_eq!(common::service::sqlite(&db, &stored).trim(), "idle|");

    // The session is open at start-up.
    let faulted_by_the_bus = |svc: &Service| {
        let doc = svc.get(&path).json();
        assert_eq!(doc["state"], "faulted", "{doc}");
        let reason = doc["fault_reason"].as_str().unwrap();
        assert!(reason.contains("cannot subscribe"), "{doc}");
    };
    let svc = Service::start(&dir.0, &db, free_port());
    faulted_by_the_bus(&svc);
    assert_eq!(svc.terminate(), 0);
    assert!(common::service::sqlite(&db, &stored).starts_with("faulted|feed: cannot subscribe"));

    // A session that waits for its router: the twin waits to be declared.
    common::service::sqlite(&db, &break_key);
    let router_port = free_port();
    let svc = Service::start_client_of(&dir.0, &db, router_port);
    assert_eq!(svc.get(&path).json()["state"], "idle");
    test_runtime().block_on(async {
        let router = router_joined_by(&svc, router_port).await;
        faulted_by_the_bus(&svc);
        // Stored, not only in memory.
        let deadline = Instant::now() + Duration::from_secs(10);
        while !common::service::sqlite(&db, &stored).starts_with("faulted|feed: cannot subscribe") {
            assert!(Instant::now() < deadline, "the fault was not stored");
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
        // Mended by a PATCH to a key the bus takes.
        let r = svc.send(
            "PATCH",
            &path,
            &json!({"motion": {"kind": "zenoh", "key": good_key, "timeout_s": 1.0}}).to_string(),
        );
        assert_eq!(r.status, 200, "{}", r.text);
        assert_eq!(r.json()["state"], "idle");
        router.close().await.unwrap();
    });
    assert_eq!(svc.terminate(), 0);
    assert_eq!(common::service::sqlite(&db, &stored).trim(), "idle|");
}

/// The service as a Zenoh client of a router that is not up yet (the
/// compose configuration): it serves REST and runs transfers meanwhile,
/// says on `/readyz` and `/metrics` that the session is not open, and
/// once a router comes up on the port it joins it: the twin created
/// before answers its status query and publishes its telemetry there.
#[test]
fn a_service_whose_router_is_not_up_serves_and_joins_it_later() {
    let dir = Scratch::new("late-router");
    let router_port = free_port();
    let svc = Service::start_client_of(&dir.0, &dir.0.join("cranetwin.db"), router_port);
    assert!(
        svc.log_lines().iter().any(|l| l.contains("not open yet")),
        "{:?}",
        svc.log_lines()
    );
    assert_eq!(svc.get("/healthz").status, 200);
    let ready = svc.get("/readyz");
    assert_eq!(ready.status, 200);
    assert!(ready.text.contains("not open yet"), "{}", ready.text);
    assert_eq!(svc.metric("cranetwin_zenoh_session_open"), 0.0);
    let twin = create_twin(&svc, &gantry_twin(json!({"kind": "still"})));
    let doc = svc.get(&format!("/api/v1/twins/{twin}")).json();
    let transfer = json!({"target": {"y": 1.0}, "planner": {"kind": "smooth_step", "duration_s": 1.0}, "settle_s": 0.5});
    let run = start_transfer(&svc, &twin, &transfer);
    assert_eq!(
        svc.wait_run(&run, Duration::from_secs(30))["status"],
        "finished"
    );

    test_runtime().block_on(async {
        let router = router_joined_by(&svc, router_port).await;
        assert_eq!(svc.get("/readyz").text, "ready\n");
        // Declared when the session opened: the status queryable of the
        // twin created before.
        let mut status = None;
        let deadline = Instant::now() + Duration::from_secs(10);
        while status.is_none() {
            assert!(Instant::now() < deadline, "no status reply through the router");
            let replies = router.get(doc["keys"]["status"].as_str().unwrap()).await.unwrap();
            if let Ok(Ok(reply)) = tokio::time::timeout(Duration::from_secs(1), replies.recv_async()).await {
                let sample = reply.result().unwrap();
                status = Some(serde_json::from_slice::<Value>(&sample.payload().to_bytes()).unwrap());
            }
        }
        let status = status.unwrap();
        assert_eq!(status["id"], twin);
        assert_eq!(status["state"], "idle");
        // Telemetry of a new transfer reaches the router.
        let states = router.declare_subscriber(doc["keys"]["state"].as_str().unwrap()).await.unwrap();
        tokio::time::sleep(Duration::from_millis(300)).await;
        let run = start_transfer(&svc, &twin, &json!({"target": {"y": 0.0}, "planner": {"kind": "smooth_step", "duration_s": 1.0}, "settle_s": 0.5}));
        let first = tokio::time::timeout(Duration::from_secs(5), states.recv_async()).await.unwrap().unwrap();
        let state: Value = serde_json::from_slice(&first.payload().to_bytes()).unwrap();
        assert_eq!(state["run_id"], run, "{state}");
        router.close().await.unwrap();
    });
    assert_eq!(
        svc.wait_run(&run, Duration::from_secs(30))["status"],
        "finished"
    );
    assert!(
        svc.log_lines()
            .iter()
            .any(|l| l.contains("the zenoh session is open")),
        "{:?}",
        svc.log_lines()
    );
    assert_eq!(svc.terminate(), 0);
}

#[test]
fn sse_streams_state_and_run_events() {
    let (_dir, svc) = start("sse");
    let twin = create_twin(&svc, &gantry_twin(json!({"kind": "still"})));
    let addr = svc.base.trim_start_matches("http://").to_string();
    let mut stream = TcpStream::connect(&addr).unwrap();
    write!(stream, "GET /api/v1/twins/{twin}/live HTTP/1.1\r\nHost: {addr}\r\nAccept: text/event-stream\r\n\r\n").unwrap();
    stream
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    let mut reader = BufReader::new(stream.try_clone().unwrap());
    let mut status = String::new();
    reader.read_line(&mut status).unwrap();
    assert!(status.contains("200"), "{status}");
    std::thread::sleep(Duration::from_millis(200));
    let run = start_transfer(
        &svc,
        &twin,
        &json!({"target": {"y": 0.3}, "planner": {"kind": "smooth_step", "duration_s": 0.8}, "settle_s": 0.2}),
    );
    let mut events = Vec::new();
    let mut states = 0;
    let mut drawn = 0;
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut line = String::new();
    while Instant::now() < deadline {
        line.clear();
        if reader.read_line(&mut line).unwrap_or(0) == 0 {
            break;
        }
        if line.starts_with("event: state") {
            states += 1;
        }
        if let Some(data) = line.strip_prefix("data: ") {
            let v: Value = match serde_json::from_str(data.trim()) {
                Ok(v) => v,
                Err(_) => continue,
            };
            if let Some(e) = v.get("event") {
                events.push(e.as_str().unwrap().to_string());
                if e == "finished" {
                    break;
                }
            } else if let Some(s) = v.get("schematic_m") {
                // What the dashboard draws: the payload hangs the rope's
                // length below its upper end (still vessel: exactly).
                let (top, payload) = (&s["rope_top"], &s["payload"]);
                let d: Vec<f64> = (0..3)
                    .map(|i| payload[i].as_f64().unwrap() - top[i].as_f64().unwrap())
                    .collect();
                let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                let rope = v["q"]["l"].as_f64().unwrap();
                assert!((len - rope).abs() < 1e-9 && d[2] < 0.0, "{v}");
                assert_eq!(v["vessel_pose"].as_array().unwrap().len(), 6, "{v}");
                drawn += 1;
            }
        }
    }
    assert!(drawn >= 12, "{drawn} state messages with a schematic");
    // The twin's document keeps the newest state's time and sway (what a
    // fleet view shows without a stream per twin).
    let doc = svc.get(&format!("/api/v1/twins/{twin}")).json();
    let latest = &doc["latest"];
    assert!(latest["t_s"].as_f64().unwrap() > 0.5, "{doc}");
    assert_eq!(
        latest["sway_ground_rad"].as_array().unwrap().len(),
        2,
        "{doc}"
    );
    assert_eq!(events, ["started", "finished"], "{states} states");
    assert!(states >= 12, "{states}");
    assert_eq!(
        svc.wait_run(&run, Duration::from_secs(5))["status"],
        "finished"
    );
    let _ = stream.read(&mut [0u8; 1]);
    // A run that ends between telemetry instants (7 Hz, 1.0 s) still
    // publishes the state it ended in.
    let mut t = gantry_twin(json!({"kind": "still"}));
    t["telemetry_hz"] = json!(7.0);
    let seven = create_twin(&svc, &t);
    let run = start_transfer(
        &svc,
        &seven,
        &json!({"target": {"y": 0.3}, "planner": {"kind": "smooth_step", "duration_s": 0.8}, "settle_s": 0.2, "pace": "fast"}),
    );
    let done = svc.wait_run(&run, Duration::from_secs(10));
    let doc = svc.get(&format!("/api/v1/twins/{seven}")).json();
    assert_eq!(doc["latest"]["t_s"], done["simulated_s"], "{doc} {done}");
}

#[test]
fn trajectories_come_as_json_and_csv_with_windows_channels_and_decimation() {
    let (_dir, svc) = start("trajectory");
    let twin = create_twin(&svc, &gantry_twin(json!({"kind": "still"})));
    let run = start_transfer(
        &svc,
        &twin,
        &json!({"target": {"y": 1.0}, "planner": {"kind": "smooth_step", "duration_s": 4.0}, "settle_s": 1.0, "pace": "fast"}),
    );
    let done = svc.wait_run(&run, Duration::from_secs(30));
    assert_eq!(done["status"], "finished");
    // 5 s at 20 Hz: 101 samples (both ends).
    assert_eq!(done["sample_count"], 101, "{done}");
    let full = svc.get(&format!("/api/v1/runs/{run}/trajectory")).json();
    assert_eq!(full["rows"].as_array().unwrap().len(), 101);
    assert_eq!(full["columns"][0], "t_s");
    let w = svc
        .get(&format!(
            "/api/v1/runs/{run}/trajectory?from=1&to=2&channels=y,u_force_y"
        ))
        .json();
    assert_eq!(w["columns"], json!(["t_s", "y", "u_force_y"]));
    let rows = w["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 21);
    assert_eq!(rows[0][0], 1.0);
    let d = svc
        .get(&format!("/api/v1/runs/{run}/trajectory?max_points=10"))
        .json();
    // Exactly max_points rows, the first and the last of the run among them.
    assert!(d["rows"].as_array().unwrap().len() == 10 && d["decimated"] == true);
    assert_eq!(d["rows"][0][0], 0.0);
    assert_eq!(d["rows"].as_array().unwrap().last().unwrap()[0], 5.0);
    let csv = svc.get(&format!(
        "/api/v1/runs/{run}/trajectory?format=csv&channels=y"
    ));
    assert_eq!(csv.status, 200);
    assert!(
        csv.content_type.starts_with("text/csv"),
        "{}",
        csv.content_type
    );
    let lines: Vec<&str> = csv.text.lines().collect();
    assert_eq!(lines[0], "t_s,y");
    assert_eq!(lines.len(), 102);
    // The final y in the CSV is the one in the JSON.
    let y_json = full["rows"].as_array().unwrap().last().unwrap()[1]
        .as_f64()
        .unwrap();
    let y_csv: f64 = lines[101].split(',').nth(1).unwrap().parse().unwrap();
    assert_eq!(y_json, y_csv);
    // The twin now stands where the transfer ended.
    let doc = svc.get(&format!("/api/v1/twins/{twin}")).json();
    assert!((doc["current_q"][0].as_f64().unwrap() - y_json).abs() < 1e-12);
    let runs = svc.get(&format!("/api/v1/twins/{twin}/runs")).json();
    assert_eq!(runs["total"], 1);
    assert_eq!(runs["items"][0]["id"], run);
    // A run on a still vessel has no feed to replay.
    let r = svc.post(
        "/api/v1/twins",
        &gantry_twin(json!({"kind": "recorded", "run_id": run})),
    );
    assert_eq!(r.status, 422, "{}", r.text);
    assert!(r.text.contains("did not run on a live feed"), "{}", r.text);
}

#[test]
fn a_killed_service_marks_its_run_interrupted_and_keeps_its_samples() {
    let dir = Scratch::new("sigkill");
    let db = dir.0.join("cranetwin.db");
    let svc = Service::start(&dir.0, &db, free_port());
    let twin = create_twin(&svc, &gantry_twin(json!({"kind": "still"})));
    let run = start_transfer(
        &svc,
        &twin,
        &json!({"target": {"y": 3.0}, "planner": {"kind": "smooth_step", "duration_s": 30.0}}),
    );
    std::thread::sleep(Duration::from_millis(3000));
    let before = svc.get(&format!("/api/v1/runs/{run}")).json();
    let t_kill = before["simulated_s"].as_f64().unwrap();
    svc.kill();
    let svc = Service::start(&dir.0, &db, free_port());
    let log = svc.log_lines().join("\n");
    let doc = svc.get(&format!("/api/v1/runs/{run}")).json();
    assert_eq!(doc["status"], "interrupted", "{doc}");
    assert!(
        log.contains(&run) && log.contains("interrupted by the last shutdown"),
        "{log}"
    );
    let t = svc
        .get(&format!("/api/v1/runs/{run}/trajectory?channels=y"))
        .json();
    let last = t["rows"].as_array().unwrap().last().unwrap()[0]
        .as_f64()
        .unwrap();
    // At most the last second of samples is lost.
    assert!(
        last > t_kill - 1.0,
        "last stored {last} s, killed at {t_kill} s"
    );
    let twin_doc = svc.get(&format!("/api/v1/twins/{twin}")).json();
    assert_eq!(twin_doc["state"], "idle", "{twin_doc}");
    // The twin stands where the run last stored it (swing at rest), not
    // where the run started: the next transfer is planned from there.
    let last_y = t["rows"].as_array().unwrap().last().unwrap()[1].clone();
    assert!(last_y.as_f64().unwrap() > 0.0, "{last_y}");
    assert_eq!(twin_doc["current_q"][0], last_y, "{twin_doc}");
    assert_eq!(twin_doc["current_q"][2], json!(0.0), "{twin_doc}");
    assert!(log.contains("stands where its interrupted run"), "{log}");
    let interrupted = svc
        .get(&format!("/api/v1/twins/{twin}/runs?status=interrupted"))
        .json();
    assert_eq!(interrupted["total"], 1);
    // A run answered 202 survives a kill right after the answer: its row
    // was committed before it.
    let quick = start_transfer(
        &svc,
        &twin,
        &json!({"target": {"y": 1.0}, "planner": {"kind": "smooth_step", "duration_s": 30.0}}),
    );
    svc.kill();
    let svc = Service::start(&dir.0, &db, free_port());
    let doc = svc.get(&format!("/api/v1/runs/{quick}"));
    assert_eq!(doc.status, 200, "{}", doc.text);
    assert_eq!(doc.json()["status"], "interrupted", "{}", doc.text);

    // Every run the service keeps, across twins: the interrupted ones,
    // newest first, also once their twin is deleted; the simulations by
    // kind; a bad filter named.
    let ids = |list: &Value| -> Vec<String> {
        list["items"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["id"].as_str().unwrap().to_string())
            .collect()
    };
    let all = svc.get("/api/v1/runs?status=interrupted").json();
    assert_eq!(ids(&all), [quick.clone(), run.clone()], "{all}");
    let sim = svc.post(
        "/api/v1/simulations",
        &example(&checked_in_openapi(), "SimulationRequest"),
    );
    assert_eq!(sim.status, 202, "{}", sim.text);
    let sim = sim.json()["run_id"].as_str().unwrap().to_string();
    let sims = svc.get("/api/v1/runs?kind=simulation").json();
    assert_eq!(ids(&sims), [sim], "{sims}");
    let mine = svc
        .get(&format!(
            "/api/v1/runs?twin_id={twin}&kind=transfer&limit=1"
        ))
        .json();
    assert_eq!(
        (mine["total"].as_u64(), ids(&mine)),
        (Some(2), vec![quick.clone()]),
        "{mine}"
    );
    assert_eq!(mine["items"][0]["twin_deleted"], false, "{mine}");
    assert_eq!(svc.delete(&format!("/api/v1/twins/{twin}")).status, 204);
    // The deleted twin's runs still name it, say it is gone, and are found
    // by its id.
    let orphans = svc.get("/api/v1/runs?status=interrupted").json();
    assert_eq!(ids(&orphans), [quick.clone(), run.clone()], "{orphans}");
    for r in orphans["items"].as_array().unwrap() {
        assert_eq!(
            (&r["twin_id"], &r["twin_deleted"]),
            (&json!(twin), &json!(true)),
            "{orphans}"
        );
    }
    let found = svc.get(&format!("/api/v1/runs?twin_id={twin}")).json();
    assert_eq!(found["total"], 2, "{found}");
    let doc = svc.get(&format!("/api/v1/runs/{quick}")).json();
    assert_eq!(
        (&doc["twin_id"], &doc["twin_deleted"]),
        (&json!(twin), &json!(true)),
        "{doc}"
    );
    for (query, field) in [
        ("kind=flying", "kind"),
        ("status=queued", "status"),
        ("limit=0", "limit"),
    ] {
        let r = svc.get(&format!("/api/v1/runs?{query}"));
        assert_eq!(r.status, 422, "{query}: {}", r.text);
        assert_eq!(r.json()["field"], field, "{query}: {}", r.text);
    }
    let r = svc.get("/api/v1/runs?colour=red");
    assert_eq!(r.status, 400, "{}", r.text);
}

#[test]
fn sigterm_stops_runs_flushes_them_and_exits_cleanly() {
    let dir = Scratch::new("sigterm");
    let db = dir.0.join("cranetwin.db");
    let svc = Service::start(&dir.0, &db, free_port());
    let twin = create_twin(&svc, &gantry_twin(json!({"kind": "still"})));
    let run = start_transfer(
        &svc,
        &twin,
        &json!({"target": {"y": 3.0}, "planner": {"kind": "smooth_step", "duration_s": 30.0}}),
    );
    // A browser left open on the twin's live stream: the shutdown must
    // not wait for it (the stream ends), and the run is still `stopped`.
    let addr = svc.base.trim_start_matches("http://").to_string();
    let mut stream = TcpStream::connect(&addr).unwrap();
    write!(stream, "GET /api/v1/twins/{twin}/live HTTP/1.1\r\nHost: {addr}\r\nAccept: text/event-stream\r\n\r\n").unwrap();
    stream
        .set_read_timeout(Some(Duration::from_secs(30)))
        .unwrap();
    let mut reader = BufReader::new(stream);
    let mut status = String::new();
    reader.read_line(&mut status).unwrap();
    assert!(status.contains("200"), "{status}");
    let (ended_tx, ended_rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut line = String::new();
        loop {
            line.clear();
            match reader.read_line(&mut line) {
                Ok(0) | Err(_) => break,
                Ok(_) => {}
            }
        }
        let _ = ended_tx.send(());
    });
    std::thread::sleep(Duration::from_millis(1500));
    let asked = Instant::now();
    assert_eq!(svc.terminate(), 0);
    assert!(
        asked.elapsed() < Duration::from_secs(10),
        "took {:?} to stop",
        asked.elapsed()
    );
    ended_rx
        .recv_timeout(Duration::from_secs(5))
        .expect("the SSE stream ends with the service");
    let svc = Service::start(&dir.0, &db, free_port());
    let doc = svc.get(&format!("/api/v1/runs/{run}")).json();
    assert_eq!(doc["status"], "stopped", "{doc}");
    assert!(doc["metrics"]["coordinates"].is_array());
    let t = svc
        .get(&format!("/api/v1/runs/{run}/trajectory?channels=y"))
        .json();
    let last = t["rows"].as_array().unwrap().last().unwrap()[0]
        .as_f64()
        .unwrap();
    assert!(
        (last - doc["simulated_s"].as_f64().unwrap()).abs() < 1e-9,
        "{last} vs {doc}"
    );
    let twin_doc = svc.get(&format!("/api/v1/twins/{twin}")).json();
    assert_eq!(twin_doc["state"], "idle");
    assert!(
        twin_doc["current_q"][0].as_f64().unwrap() > 0.0,
        "{twin_doc}"
    );
}

#[test]
fn a_configured_token_guards_every_mutating_request() {
    let dir = Scratch::new("token");
    let token = "correct-horse-battery-staple";
    let svc = Service::start_with_token(
        &dir.0,
        &dir.0.join("cranetwin.db"),
        free_port(),
        Some(token),
    );
    let body = gantry_twin(json!({"kind": "still"})).to_string();
    let r = svc.send("POST", "/api/v1/twins", &body);
    assert_eq!(r.status, 401, "{}", r.text);
    assert_eq!(r.content_type, "application/problem+json");
    let r = svc.send_with(
        "POST",
        "/api/v1/twins",
        &body,
        Some("wrong-token-of-some-length"),
    );
    assert_eq!(r.status, 401, "{}", r.text);
    assert_eq!(
        svc.get("/api/v1/twins").json()["total"],
        0,
        "a refused request changed nothing"
    );
    let r = svc.send_with("POST", "/api/v1/twins", &body, Some(token));
    assert_eq!(r.status, 201, "{}", r.text);
    // The scheme's name is case-insensitive (RFC 9110); the token is not.
    let r = svc.send_authorized(
        "POST",
        "/api/v1/twins",
        &body,
        Some(&format!("bearer {token}")),
    );
    assert_eq!(r.status, 201, "{}", r.text);
    let r = svc.send_authorized(
        "POST",
        "/api/v1/twins",
        &body,
        Some(&format!("Bearer {}", token.to_uppercase())),
    );
    assert_eq!(r.status, 401, "{}", r.text);
    // Reads need no token.
    assert_eq!(svc.get("/api/v1/twins").json()["total"], 2);
}

#[test]
fn the_motion_feed_emulator_drives_a_twin_over_zenoh() {
    let (_dir, svc) = start("motionfeed");
    let mut spec = gantry_twin(json!({"kind": "zenoh", "timeout_s": 1.0}));
    spec["vessel"] = json!("mv-emulated");
    let twin = create_twin(&svc, &spec);
    // The emulator is a separate process, a peer that connects to the
    // service over TCP and publishes on vessels/mv-emulated/motion.
    let feed_bin =
        std::path::Path::new(env!("CARGO_BIN_EXE_cranetwin")).with_file_name("motion-feed");
    assert!(
        feed_bin.exists(),
        "build motion-feed first: cargo build -p motion-feed ({})",
        feed_bin.display()
    );
    let mut feed = std::process::Command::new(&feed_bin)
        .args([
            "--vessel",
            "mv-emulated",
            "--connect",
            &svc.zenoh_endpoint,
            "--rate-hz",
            "20",
            "--duration-s",
            "6",
            "--omit-rates",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("start motion-feed");
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let doc = svc.get(&format!("/api/v1/twins/{twin}")).json();
        if doc["feed"]["accepted"].as_u64().unwrap_or(0) >= 10 {
            break;
        }
        assert!(Instant::now() < deadline, "no feed arrived: {doc}");
        std::thread::sleep(Duration::from_millis(100));
    }
    let run = start_transfer(
        &svc,
        &twin,
        &json!({"target": {"y": 0.5}, "planner": {"kind": "smooth_step", "duration_s": 1.5}, "settle_s": 0.5}),
    );
    let done = svc.wait_run(&run, Duration::from_secs(20));
    assert_eq!(done["status"], "finished", "{done}");
    // The vessel moved: the default sea rolls 7°, and with `theta` held at
    // zero in the vessel frame the ground-frame sway follows the roll.
    let t = svc
        .get(&format!(
            "/api/v1/runs/{run}/trajectory?channels=sway_delta2_rad"
        ))
        .json();
    let peak = t["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r[1].as_f64().unwrap().abs())
        .fold(0.0, f64::max);
    assert!(
        peak > 0.01,
        "the feed's roll did not reach the physics: peak ground sway {peak}"
    );
    let _ = feed.wait();
}

/// The README's walkthrough posts the OpenAPI examples: the docs cannot
/// drift from what the tests post.
#[test]
fn the_readme_walkthrough_posts_the_openapi_examples() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let doc = checked_in_openapi();
    let walk = &readme[readme
        .find("## The twin service: from `serve` to a finished transfer")
        .expect("walkthrough")..];
    let bodies: Vec<Value> = walk
        .split("-d '")
        .skip(1)
        .take(2)
        .map(|rest| serde_json::from_str(&rest[..rest.find('\'').unwrap()]).expect("a JSON body"))
        .collect();
    assert_eq!(bodies.len(), 2);
    assert_eq!(
        bodies[0],
        example(&doc, "TwinCreate"),
        "README twin body differs from the TwinCreate example"
    );
    let mut transfer = example(&doc, "TransferRequest");
    // The README runs it in real time (the default) so that it can be watched.
    transfer.as_object_mut().unwrap().remove("pace");
    assert_eq!(bodies[1]["target"], transfer["target"]);
    assert_eq!(bodies[1]["planner"], transfer["planner"]);
}

/// The README's Python subscriber, run as printed with the stock
/// `eclipse-zenoh` client (installed by `.ci/install-test-deps`), receives
/// a running twin's state: only the endpoint is changed, from the
/// service's embedded default to this test's port.
#[test]
fn the_readme_python_subscriber_receives_telemetry() {
    use std::process::{Command, Stdio};
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let block = readme
        .split("```python\n")
        .nth(1)
        .and_then(|rest| rest.split("```").next())
        .expect("the README's Python block");
    let default = format!("\"{}\"", cranetwin_api::bus::DEFAULT_LISTEN);
    assert_eq!(
        block.matches(&default).count(),
        1,
        "the README's subscriber should connect to the embedded default {default}"
    );
    let (_dir, svc) = start("pyclient");
    let script = block.replace(&default, &format!("\"{}\"", svc.zenoh_endpoint));
    let mut child = Command::new("python3")
        .args(["-c", &script])
        .env("PYTHONUNBUFFERED", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python3");
    let rx = common::service::line_channel(child.stdout.take().unwrap());
    let doc = checked_in_openapi();
    let twin_body = example(&doc, "TwinCreate");
    assert_eq!(
        twin_body["vessel"], "mv-atlas",
        "the README subscribes to mv-atlas"
    );
    let twin = create_twin(&svc, &twin_body);
    let mut transfer = example(&doc, "TransferRequest");
    transfer.as_object_mut().unwrap().remove("pace");
    // The subscriber may still be connecting: the paced run lasts 12 s.
    start_transfer(&svc, &twin, &transfer);
    let deadline = Instant::now() + Duration::from_secs(30);
    let mut lines = Vec::new();
    while lines.len() < 5 {
        match rx.recv_timeout(deadline.saturating_duration_since(Instant::now())) {
            Ok(line) => lines.push(line),
            Err(_) => break,
        }
    }
    let _ = child.kill();
    let out = child.wait_with_output().unwrap();
    assert!(
        lines.len() == 5,
        "the README's subscriber printed {lines:?} in 30 s (needs `pip install eclipse-zenoh==1.10.2`, \
         see .ci/install-test-deps); its stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Each line is `t_s q sway_ground_rad` as Python prints them.
    let mut last_t = f64::NEG_INFINITY;
    for line in &lines {
        let (t, rest) = line.split_once(' ').expect("t_s first");
        let t: f64 = t.parse().unwrap_or_else(|_| panic!("t_s in {line:?}"));
        assert!(t > last_t, "telemetry times should increase: {lines:?}");
        last_t = t;
        // q prints as a dict by coordinate name, the sway as a list.
        let (q, sway) = rest
            .rsplit_once(" [")
            .unwrap_or_else(|| panic!("q and the sway in {line:?}"));
        for name in ["'y'", "'l'", "'theta'"] {
            assert!(
                q.contains(name),
                "q of the 2-D gantry names {name}: {line:?}"
            );
        }
        let numbers = |s: &str| -> Vec<f64> {
            s.trim_end_matches(']')
                .split(", ")
                .map(|x| x.parse().unwrap_or_else(|_| panic!("{x:?} in {line:?}")))
                .collect()
        };
        let sway = numbers(sway);
        assert_eq!(sway.len(), 2, "{line:?}");
        assert!(
            sway.iter().all(|v| v.is_finite() && v.abs() < 1.0),
            "{line:?}"
        );
    }
}

/// A `rest` twin whose sensor speaks `$PSXN`: the raw sentences are
/// decoded, signed and checked; corrupt ones are refused with the reason.
#[test]
fn a_raw_mru_feed_over_rest_is_decoded_and_checked() {
    use cranetwin_mru::{encode, Conventions, Format, Reading};
    let (_dir, svc) = start("rawfeed");
    let twin = create_twin(
        &svc,
        &gantry_twin(
            json!({"kind": "rest", "sensor": {"format": "psxn", "lever_arm_m": [0.0, 10.0, 0.0]}}),
        ),
    );
    let reading = Reading {
        heave_m: Some(0.5),
        roll_rad: Some(0.02),
        pitch_rad: Some(-0.01),
        yaw_rad: Some(-1.0),
        ..Default::default()
    };
    let good = encode(Format::Psxn, &reading, &Conventions::default());
    let mut corrupt = encode(Format::Psxn, &reading, &Conventions::default());
    // Change a digit of the $PSXN,23 sentence: its checksum no longer holds.
    let at = corrupt.len() - 8;
    corrupt[at] = if corrupt[at] == b'1' { b'2' } else { b'1' };
    let mut body = good.clone();
    body.extend_from_slice(&corrupt);
    body.extend_from_slice(b"$PSXN,23,1.0,2.0\r\n");
    let r = svc.send_bytes("POST", &format!("/api/v1/twins/{twin}/feed/raw"), &body);
    assert_eq!(r.status, 200, "{}", r.text);
    let res = r.json();
    assert_eq!(res["accepted"], 1, "{res}");
    let reasons: Vec<&str> = res["rejected"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["reason"].as_str().unwrap())
        .collect();
    assert_eq!(reasons, ["bad_checksum", "missing_checksum"], "{res}");
    let doc = svc.get(&format!("/api/v1/twins/{twin}")).json();
    assert_eq!(doc["feed"]["accepted"], 1, "{doc}");
    assert_eq!(doc["feed"]["degraded"], 0, "{doc}");
    assert_eq!(doc["feed"]["rejected"]["bad_checksum"], 1, "{doc}");
    // Reduced roll/pitch quality in $PSXN,20: the next $PSXN,23 is taken,
    // and counted degraded.
    let mut degraded = b"$PSXN,20,0,0,0,1*3A\r\n".to_vec();
    let sum = degraded[1..degraded.iter().position(|&c| c == b'*').unwrap()]
        .iter()
        .fold(0u8, |a, b| a ^ b);
    let star = degraded.iter().position(|&c| c == b'*').unwrap();
    degraded.splice(star + 1..star + 3, format!("{sum:02X}").bytes());
    let later = encode(Format::Psxn, &reading, &Conventions::default());
    // (its own $PSXN,20 says normal; send only its $PSXN,23)
    let text = String::from_utf8(later).unwrap();
    let line23 = text
        .lines()
        .find(|l| l.starts_with("$PSXN,23"))
        .unwrap()
        .to_string()
        + "\r\n";
    degraded.extend_from_slice(line23.as_bytes());
    let r = svc.send_bytes("POST", &format!("/api/v1/twins/{twin}/feed/raw"), &degraded);
    assert_eq!(r.json()["accepted"], 1, "{}", r.text);
    let doc = svc.get(&format!("/api/v1/twins/{twin}")).json();
    assert_eq!(doc["feed"]["degraded"], 1, "{doc}");
    // The document says how samples without rates are completed: the
    // format's default, which the twin did not name; a JSON twin has none.
    let fit = json!({"kind": "savitzky_golay", "window": 256, "order": 3, "span_s": 0.5});
    assert_eq!(
        doc["feed"]["rate_estimator"],
        json!({"heave": fit, "roll": fit, "pitch": fit, "yaw": fit, "yaw_unwrap_period": std::f64::consts::TAU}),
        "{doc}"
    );
    assert!(
        doc["motion"]["sensor"].get("rate_estimator").is_none(),
        "{doc}"
    );
    // The JSON endpoint is for JSON twins, the raw one for MRU twins.
    let json_twin = create_twin(&svc, &gantry_twin(json!({"kind": "rest"})));
    let json_doc = svc.get(&format!("/api/v1/twins/{json_twin}")).json();
    assert!(
        json_doc["feed"].get("rate_estimator").is_none(),
        "{json_doc}"
    );
    let r = svc.send_bytes(
        "POST",
        &format!("/api/v1/twins/{json_twin}/feed/raw"),
        &good,
    );
    assert_eq!(r.status, 409, "{}", r.text);
}

/// What a client needs to write a twin: the models and the thesis's
/// scenario files, from the service itself.
#[test]
fn models_and_scenarios_are_served() {
    let (_dir, svc) = start("catalogue");
    let models = svc.get("/api/v1/models").json();
    let kinds: Vec<&str> = models
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["kind"].as_str().unwrap())
        .collect();
    assert_eq!(kinds.len(), 6, "{kinds:?}");
    let boom = svc.get("/api/v1/models/boom_3d").json();
    assert_eq!(boom["coordinates"].as_array().unwrap().len(), 5, "{boom}");
    assert_eq!(
        describe("boom_3d"),
        boom,
        "the CLI and the service disagree"
    );
    let r = svc.get("/api/v1/models/tower_crane");
    assert_eq!(r.status, 404, "{}", r.text);
    let scenarios = svc.get("/api/v1/scenarios").json();
    let files: Vec<&str> = scenarios
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["file"].as_str().unwrap())
        .collect();
    let mut on_disk: Vec<String> = std::fs::read_dir(root().join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|f| f.ends_with(".json") && f != "reproduction.json")
        .collect();
    on_disk.sort();
    assert_eq!(files, on_disk);
    let first = &scenarios[0];
    let text = std::fs::read_to_string(
        root()
            .join("scenarios")
            .join(first["file"].as_str().unwrap()),
    )
    .unwrap();
    assert_eq!(
        first["scenario"],
        serde_json::from_str::<Value>(&text).unwrap()
    );
    // A twin's document says where its crane stands at rest: the boom's
    // payload hangs the rope's length below the boom tip.
    let mut boom = gantry_twin(json!({"kind": "still"}));
    boom["model"] = json!({"kind": "boom_3d"});
    boom["initial_q"] = json!([0.3, 0.9, 12.0, 0.0, 0.0]);
    boom["controller"] = json!({"period_s": 0.01, "law": {"kind": "open_loop"}});
    let id = create_twin(&svc, &boom);
    let doc = svc.get(&format!("/api/v1/twins/{id}")).json();
    let s = &doc["schematic_m"];
    let dz = s["payload"][2].as_f64().unwrap() - s["rope_top"][2].as_f64().unwrap();
    assert!((dz + 12.0).abs() < 1e-9, "{doc}");
    assert_eq!(s["base"], json!([0.0, 0.0, 0.0]), "{doc}");
    // The dashboard is served from the binary.
    let page = svc.get("/");
    assert_eq!(page.status, 200);
    assert!(page.text.contains("/dashboard/app.js"), "{}", page.text);
    assert_eq!(svc.get("/dashboard/app.js").status, 200);
    assert_eq!(svc.get("/dashboard/nope.js").status, 404);
}

/// A sensor that speaks TSS1 over Zenoh: a timestamped put is timed by its
/// sender's clock, an untimed one by its arrival.
#[test]
fn an_mru_feed_over_zenoh_is_timed_by_the_put_timestamp() {
    use cranetwin_mru::{encode, Conventions, Format, Reading};
    let (_dir, svc) = start("zenoh-tss1");
    let mut spec = gantry_twin(
        json!({"kind": "zenoh", "key": "vessels/mv-tss1/mru", "sensor": {"format": "tss1"}}),
    );
    spec["vessel"] = json!("mv-tss1");
    let twin = create_twin(&svc, &spec);
    let line = encode(
        Format::Tss1,
        &Reading {
            heave_m: Some(0.25),
            roll_rad: Some(0.02),
            pitch_rad: Some(0.0),
            ..Default::default()
        },
        &Conventions::default(),
    );
    let rt = test_runtime();
    let newest = |svc: &Service| {
        svc.get(&format!("/api/v1/twins/{twin}")).json()["feed"]["newest_time_s"].as_f64()
    };
    rt.block_on(async {
        let cfg = cranetwin_api::bus::peer_config(&[], std::slice::from_ref(&svc.zenoh_endpoint));
        let session = zenoh::open(zenoh::Config::from_json5(&cfg.to_string()).unwrap())
            .await
            .unwrap();
        let publisher = session
            .declare_publisher("vessels/mv-tss1/mru")
            .await
            .unwrap();
        tokio::time::sleep(Duration::from_millis(500)).await;
        let sent = now_s() - 30.0;
        let at = zenoh::time::NTP64::from(Duration::from_secs_f64(sent));
        let id = zenoh::time::TimestampId::try_from([7u8]).unwrap();
        publisher
            .put(line.clone())
            .timestamp(zenoh::time::Timestamp::new(at, id))
            .await
            .unwrap();
        let deadline = Instant::now() + Duration::from_secs(5);
        while newest(&svc).is_none() && Instant::now() < deadline {
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        // NTP64 keeps about 0.2 ns; the clock conversions a few µs.
        let got = newest(&svc).expect("the sample arrived");
        assert!((got - sent).abs() < 1e-3, "timed {got}, sent at {sent}");
        publisher.put(line.clone()).await.unwrap();
        let deadline = Instant::now() + Duration::from_secs(5);
        while newest(&svc) == Some(got) && Instant::now() < deadline {
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        let arrival = newest(&svc).unwrap();
        assert!(
            (arrival - now_s()).abs() < 2.0,
            "an untimed put is timed {arrival}, now {}",
            now_s()
        );
        session.close().await.unwrap();
    });
}
