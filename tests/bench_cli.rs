//! `cranetwin bench engine` and `bench service` through the real binary:
//! they run to the end and report sane numbers (no timing is asserted).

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
fn bench_engine_adaptive_integrator_agrees_with_rk4() {
    let rk4 = cranetwin(
        &["bench", "engine", "--model", "gantry_2d", "--seconds", "3"],
        "",
    );
    let dp = cranetwin(
        &[
            "bench",
            "engine",
            "--model",
            "gantry_2d",
            "--seconds",
            "3",
            "--integrator",
            "dopri45",
            "--tol",
            "1e-10",
        ],
        "",
    );
    assert_eq!(dp.status, 0, "{}", dp.stderr);
    let rk4: Value = serde_json::from_str(&rk4.stdout).unwrap();
    let dp: Value = serde_json::from_str(&dp.stdout).unwrap();
    assert_eq!(dp["integrator"], "dopri45");
    assert!(dp.get("ns_per_rk4_step").is_none());
    // RK4 holds the input for each 1 ms step, dopri45 evaluates it
    // continuously: the runs agree to the hold's effect, not to rounding.
    for (a, b) in rk4["final_q"]
        .as_array()
        .unwrap()
        .iter()
        .zip(dp["final_q"].as_array().unwrap())
    {
        assert!((a.as_f64().unwrap() - b.as_f64().unwrap()).abs() < 1e-2);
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
    let run = cranetwin(&["bench", "engine", "--integrator", "euler"], "");
    assert_eq!(run.status, 2);
    assert!(run.stderr.contains("--integrator"));
}

/// The capacity bench on two twins for a few seconds: it starts the real
/// service, runs the twins, and reports every figure BENCHMARKS.md quotes
/// (whether they kept real time is not asserted: that is a timing). 8 s
/// leave a steady window of a few one-second samples (from 3 s after the
/// ramp, as a gauge covers the second before it is read, to 1 s before
/// the end).
#[test]
fn bench_service_reports_a_small_count() {
    let (r, _) = bench_service_of_two_twins("8");
    let physics = &r["physics_only"];
    assert!(physics["steps_per_s"].as_f64().unwrap() > 0.0, "{r}");
    assert!(physics["twins_at_real_time"].as_f64().unwrap() > 0.0, "{r}");
    assert_eq!(physics["twins_per_thread"], 1, "{r}");
    // The two twins spread over the cores, each visited in turn.
    let interleaved = &r["physics_interleaved"];
    let threads = interleaved["threads"].as_u64().unwrap();
    assert_eq!(
        interleaved["twins_per_thread"].as_u64().unwrap(),
        2u64.div_ceil(threads),
        "{r}"
    );
    assert!(interleaved["steps_per_s"].as_f64().unwrap() > 0.0, "{r}");
    // Paced, two twins take a small part of the cores' time.
    let paced = &r["physics_paced"];
    assert_eq!(paced["paced"], true, "{r}");
    assert_eq!(physics["paced"], false, "{r}");
    let load = paced["load"].as_f64().unwrap();
    assert!(load > 0.0 && load < 0.5, "{r}");
    assert!(paced["us_per_step"].as_f64().unwrap() > 0.0, "{r}");
    assert!(r["platform"]["max_gap_s"].as_f64().unwrap() >= 0.0, "{r}");
    let point = &r["counts"][0];
    assert_eq!(point["twins"], 2, "{r}");
    assert_eq!(point["faulted_runs"], 0, "{r}");
    for key in [
        "steps_per_s",
        "cpu_cores",
        "rss_mib",
        "steady_batches",
        "steady_window_s",
    ] {
        assert!(point[key].as_f64().unwrap() > 0.0, "{key}: {r}");
    }
    assert!(point["keeps_real_time"].is_boolean(), "{r}");
    // Fresh is keeping real time with the twins more than one telemetry
    // period (50 ms) behind between their batches for at most 0.1 % of
    // their time; two twins are never that far behind for long.
    let stale = point["steady_stale_fraction"].as_f64().unwrap();
    assert!((0.0..1e-2).contains(&stale), "{r}");
    assert_eq!(
        point["fresh_keeps_real_time"].as_bool().unwrap(),
        point["keeps_real_time"].as_bool().unwrap() && stale <= 1e-3,
        "{r}"
    );
    let fresh = r["largest_twins_fresh"].as_u64();
    assert_eq!(
        fresh.is_some(),
        point["fresh_keeps_real_time"] == true,
        "{r}"
    );
}

/// Runs too short for a steady window (it opens 2 s after the last
/// transfer started and closes 1 s before the runs end): the count fails,
/// says why, and claims no figure of the window.
#[test]
fn bench_service_fails_a_count_without_a_steady_window_and_says_so() {
    let (r, stderr) = bench_service_of_two_twins("2");
    let point = &r["counts"][0];
    assert_eq!(point["steady_window_s"], 0.0, "{r}");
    assert_eq!(point["steady_batches"], 0, "{r}");
    assert_eq!(point["keeps_real_time"], false, "{r}");
    assert_eq!(point["fresh_keeps_real_time"], false, "{r}");
    assert!(r["largest_twins_keeping_real_time"].is_null(), "{r}");
    assert!(stderr.contains("2 twins: no steady window"), "{stderr}");
}

/// `cranetwin bench service` on two twins for `seconds`, with 1 s probes:
/// its JSON report and its standard error.
fn bench_service_of_two_twins(seconds: &str) -> (Value, String) {
    let dir = common::repo_root();
    let run = common::cranetwin_in(
        &dir,
        &[
            "bench",
            "service",
            "--twins",
            "2",
            "--seconds",
            seconds,
            "--probe-seconds",
            "1",
        ],
        "",
    );
    assert_eq!(run.status, 0, "{}", run.stderr);
    (serde_json::from_str(&run.stdout).unwrap(), run.stderr)
}
