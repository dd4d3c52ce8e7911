//! `cranetwin bench engine` through the real binary: it runs every model's
//! exercise to the end and reports sane numbers (no timing is asserted).

// Matrix entries read best as indexed loops.
#![allow(clippy::needless_range_loop)]

mod common;

use common::cranetwin;
use serde_json::Value;

#[test]
fn bench_engine_runs_every_model() {
    for model in [
        "lab_gantry_2d",
        "lab_gantry_3d",
        "gantry_2d",
        "gantry_3d",
        "boom_2d",
        "boom_3d",
    ] {
        let run = cranetwin(
            &[
                "bench",
                "engine",
                "--model",
                model,
                "--seconds",
                "2",
                "--dt",
                "0.001",
            ],
            "",
        );
        assert_eq!(run.status, 0, "{model}: {}", run.stderr);
        let r: Value = serde_json::from_str(&run.stdout).unwrap();
        assert_eq!(r["model"], model);
        assert_eq!(r["steps"], 2000);
        for key in ["ns_per_rhs", "ns_per_rk4_step", "simulated_s_per_wall_s"] {
            assert!(r[key].as_f64().unwrap() > 0.0, "{model}: {key}");
        }
        for q in r["final_q"].as_array().unwrap() {
            assert!(q.as_f64().unwrap().is_finite());
        }
    }
}

#[test]
fn bench_engine_rejects_bad_arguments() {
    let run = cranetwin(&["bench", "engine", "--model", "boom_9d"], "");
    assert_eq!(run.status, 2);
    assert!(run.stderr.contains("unknown model"));
    let run = cranetwin(&["bench", "engine", "--dt", "0"], "");
    assert_eq!(run.status, 2);
    assert!(run.stderr.contains("--dt"));
}
