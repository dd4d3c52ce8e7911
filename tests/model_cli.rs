//! `cranetwin model eval | linearize | describe` through the real binary.

// Matrix entries read best as indexed loops.
#![allow(clippy::needless_range_loop)]

mod common;

use common::{cranetwin, readme_example};
use serde_json::Value;

#[test]
fn readme_eval_example_runs_and_adds_results() {
    let input = readme_example("<!-- model-eval-example -->");
    let run = cranetwin(&["model", "eval"], &input);
    assert_eq!(run.status, 0, "stderr: {}", run.stderr);
    let out: Value = serde_json::from_str(&run.stdout).unwrap();
    let items = out.as_array().unwrap();
    assert_eq!(items.len(), 2);
    // The input fields are kept and results added.
    let boom = &items[0];
    assert_eq!(boom["model"]["params"]["payload_mass_kg"], 11000);
    assert_eq!(boom["mass_matrix"].as_array().unwrap().len(), 25);
    assert_eq!(boom["q_ddot"].as_array().unwrap().len(), 5);
    assert!(boom["kinetic_energy_j"].as_f64().unwrap() > 0.0);
    // M is symmetric; m22 = J_β + m_p L_b² (the boom of Sec. 6.3.2).
    let m: Vec<f64> = boom["mass_matrix"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    for i in 0..5 {
        for j in 0..5 {
            assert_eq!(m[i * 5 + j], m[j * 5 + i]);
        }
    }
    assert!((m[6] - (20e3 + 11000.0 * 21.0 * 21.0)).abs() < 1e-6);
    // The 2-D gantry holding its payload: l̈ balances, as (3.7) says.
    let g2 = &items[1];
    let tau: Vec<f64> = g2["tau"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(tau, vec![0.0, -196200.0, 0.0]);
}

#[test]
fn eval_reports_bad_elements_with_the_field_and_keeps_the_good_ones() {
    let input = r#"[
        {"model": {"kind": "gantry_2d", "params": {"payload_mass_kg": -5}}, "q": [0, 7, 0]},
        {"model": {"kind": "gantry_2d"}, "q": [0, 7]},
        {"model": {"kind": "gantry_2d"}, "q": [0, 7, 1.7]},
        {"model": {"kind": "gantry_2d"}, "q": [0, 7, 0], "u": [0]},
        {"model": {"kind": "crane_99"}, "q": [0]},
        {"model": {"kind": "gantry_2d"}, "q": [0, 7, 0], "qdot": [0, 0, 0]},
        {"model": {"kind": "lab_gantry_2d"}, "q": [0, 0.1], "vessel": {"pose": {"heave": 1}}},
        {"model": {"kind": "gantry_2d"}, "q": [0, 7, 0], "u": [0, 0], "tau": [0, 0, 0]},
        {"model": {"kind": "gantry_2d"}, "q": [0, 7, 0]}
    ]"#;
    let run = cranetwin(&["model", "eval"], input);
    assert_eq!(run.status, 1);
    let out: Value = serde_json::from_str(&run.stdout).unwrap();
    let items = out.as_array().unwrap();
    let field = |i: usize| items[i]["error"]["field"].as_str().map(str::to_string);
    let message = |i: usize| items[i]["error"]["message"].as_str().unwrap().to_string();
    assert_eq!(field(0).as_deref(), Some("model.params.payload_mass_kg"));
    assert_eq!(field(1).as_deref(), Some("q"));
    assert!(message(1).contains("expected 3"), "{}", message(1));
    assert_eq!(field(2).as_deref(), Some("q"));
    assert!(message(2).contains("theta"), "{}", message(2));
    assert_eq!(field(3).as_deref(), Some("u"));
    assert!(message(4).contains("crane_99"), "{}", message(4));
    assert!(message(5).contains("qdot"), "{}", message(5));
    assert_eq!(field(6).as_deref(), Some("vessel"));
    assert_eq!(field(7).as_deref(), Some("tau"));
    assert!(items[8].get("error").is_none());
    assert!(items[8]["q_ddot"].is_array());
}

#[test]
fn eval_takes_generalised_forces_directly() {
    // The 3-D gantry's δ input passes through the auxiliary ropes; with
    // `tau` the generalised force is given as is.
    let input = r#"[
        {"model": {"kind": "gantry_3d"}, "q": [0, 10, 0, 0], "tau": [100, -196200, 50, 0]},
        {"model": {"kind": "gantry_3d"}, "q": [0, 10, 0, 0], "u": [100, -196200, 50]}
    ]"#;
    let run = cranetwin(&["model", "eval"], input);
    assert_eq!(run.status, 0, "{}", run.stderr);
    let out: Value = serde_json::from_str(&run.stdout).unwrap();
    let tau = |i: usize| -> Vec<f64> {
        out[i]["tau"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    assert_eq!(tau(0), vec![100.0, -196200.0, 50.0, 0.0]);
    // Through the ropes at δ = ψ = 0: d1 = d2 = b l / sqrt((b − a)² + l²).
    let (a, b, l) = (0.5_f64, 4.0_f64, 10.0_f64);
    let d = b * l / ((b - a).powi(2) + l * l).sqrt();
    assert!((tau(1)[2] - 2.0 * d * 50.0).abs() < 1e-9);
}

#[test]
fn eval_rejects_input_that_is_not_an_array_of_states() {
    let run = cranetwin(&["model", "eval"], "{not json");
    assert_eq!(run.status, 2);
    assert!(run.stderr.contains("not valid JSON"), "{}", run.stderr);
    let run = cranetwin(&["model", "eval"], r#"{"model": {"kind": "boom_3d"}}"#);
    assert_eq!(run.status, 2);
    assert!(run.stderr.contains("JSON array"), "{}", run.stderr);
}

#[test]
fn readme_linearize_example_gives_the_printed_a3_and_b2() {
    let input = readme_example("<!-- model-linearize-example -->");
    let run = cranetwin(&["model", "linearize"], &input);
    assert_eq!(run.status, 0, "stderr: {}", run.stderr);
    let out: Value = serde_json::from_str(&run.stdout).unwrap();
    let a = |i: usize, j: usize| out["a"][i][j].as_f64().unwrap();
    let b = |i: usize, j: usize| out["b"][i][j].as_f64().unwrap();
    let (mc, mp, g, l) = (6000.0, 20000.0, 9.81, 7.0);
    // A3 of Sec. 3.3.1: m_p g / m_c and −(m_c + m_p) g / (m_c L).
    assert!((a(3, 2) - mp * g / mc).abs() < 1e-9);
    assert!((a(5, 2) + (mc + mp) * g / (mc * l)).abs() < 1e-9);
    // B2: 1/m_c, 1/m_p, −1/(m_c L).
    assert!((b(3, 0) - 1.0 / mc).abs() < 1e-15);
    assert!((b(4, 1) - 1.0 / mp).abs() < 1e-15);
    assert!((b(5, 0) + 1.0 / (mc * l)).abs() < 1e-15);
    assert_eq!(out["state"][5], "theta_dot");
    for v in out["f0"].as_array().unwrap() {
        assert!(v.as_f64().unwrap().abs() < 1e-9);
    }
}

#[test]
fn linearize_rejects_a_state_of_the_wrong_size() {
    let run = cranetwin(
        &["model", "linearize"],
        r#"{"model": {"kind": "boom_3d"}, "q": [0, 1]}"#,
    );
    assert_eq!(run.status, 2);
    assert!(
        run.stderr.contains("q: expected 5 values, got 2"),
        "{}",
        run.stderr
    );
}

#[test]
fn describe_lists_every_model_with_thesis_parameters() {
    let run = cranetwin(&["model", "describe"], "");
    assert_eq!(run.status, 0);
    let out: Value = serde_json::from_str(&run.stdout).unwrap();
    let kinds: Vec<&str> = out
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["kind"].as_str().unwrap())
        .collect();
    assert_eq!(
        kinds,
        [
            "lab_gantry_2d",
            "lab_gantry_3d",
            "gantry_2d",
            "gantry_3d",
            "boom_2d",
            "boom_3d"
        ]
    );
    let boom = &out[5];
    assert_eq!(boom["thesis_model"]["params"]["boom_length_m"], 21.0);
    assert_eq!(boom["coordinates"][2]["name"], "l");
    // What describe prints is a valid model for eval.
    let input =
        serde_json::json!([{ "model": boom["thesis_model"], "q": [0.0, 0.5, 10.0, 0.0, 0.0] }]);
    let run = cranetwin(&["model", "eval"], &input.to_string());
    assert_eq!(run.status, 0, "{}", run.stderr);
    let run = cranetwin(&["model", "describe", "boom_9d"], "");
    assert_eq!(run.status, 2);
    assert!(run.stderr.contains("unknown model kind"));
}

#[test]
fn simulate_writes_the_trajectory_and_metrics_of_a_scenario() {
    let dir = std::env::temp_dir().join(format!("cranetwin-simulate-{}", std::process::id()));
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/4.4.4-afsmc-lab-gantry-2d.json"
    );
    let run = cranetwin(&["simulate", scenario, "--out", dir.to_str().unwrap()], "");
    assert_eq!(run.status, 0, "{}", run.stderr);
    let printed: Value = serde_json::from_str(&run.stdout).unwrap();
    let written: Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("afsmc-lab-gantry-2d.metrics.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(printed, written);
    assert_eq!(printed["controller"], "adaptive_fuzzy_smc");
    assert!(
        printed["coordinates"][0]["final_error"]
            .as_f64()
            .unwrap()
            .abs()
            < 0.02
    );
    let csv = std::fs::read_to_string(dir.join("afsmc-lab-gantry-2d.csv")).unwrap();
    let mut lines = csv.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("t_s,x,phi,x_dot,phi_dot,x_ref,phi_ref,u_force_x,"));
    // 12 s at 1 ms, every 10th step: 1201 rows.
    assert_eq!(lines.count(), 1201);
    // Same file, same bytes.
    let again = cranetwin(&["simulate", scenario, "--out", dir.to_str().unwrap()], "");
    assert_eq!(again.status, 0);
    assert_eq!(
        std::fs::read_to_string(dir.join("afsmc-lab-gantry-2d.csv")).unwrap(),
        csv
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn simulate_rejects_a_bad_scenario_with_the_field() {
    let dir = std::env::temp_dir().join(format!("cranetwin-simulate-bad-{}", std::process::id()));
    let path = dir.join("bad.json");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        &path,
        r#"{"name": "bad", "model": {"kind": "gantry_2d"}, "initial": {"q": [0, 7]}, "duration_s": 1,
            "reference": [], "controller": {"law": {"kind": "open_loop"}}}"#,
    )
    .unwrap();
    let run = cranetwin(
        &[
            "simulate",
            path.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
        ],
        "",
    );
    assert_eq!(run.status, 2);
    assert!(
        run.stderr.contains("initial.q: expected 3 values, got 2"),
        "{}",
        run.stderr
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
