//! Every scenario file under `scenarios/` runs to its end without a fault
//! (or, for the few listed in `FAULTS`, faults cleanly where the thesis
//! reports success), behaves as the bounds below say, and gives the same
//! bytes when run twice.

use cranetwin_twin::csv::trajectory_csv;
use cranetwin_twin::metrics::metrics;
use cranetwin_twin::{run_scenario, Scenario};

fn scenarios() -> Vec<(String, Scenario)> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios");
    let mut out: Vec<(String, Scenario)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        // The reproduction manifest (`cranetwin reproduce`) is not a scenario.
        .filter(|p| p.file_name().is_some_and(|n| n != "reproduction.json"))
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            let s: Scenario =
                serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            (p.file_name().unwrap().to_string_lossy().to_string(), s)
        })
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

/// Scenarios that leave a model limit in our runs although the thesis
/// reports success (docs/control.md says why): they must fault cleanly, on
/// a limit, with finite values up to the fault.
const FAULTS: &[&str] = &[
    // Sec. 5.4.3 as printed: a 60° roll at 1 rad/s is far outside the
    // linear model about x0; the boom spins up.
    "mr-smc-lmi-boom-2d",
    // Sec. 6.3.1 with the printed Ξ_M = 50e3, Ψ_M = 10e3, which violate
    // (6.19): the sub-optimal loop cannot follow s̈.
    "smc2-gantry-3d-printed-gains",
    // Sec. 6.3.2 with the sway terms of both channels signed alike, as
    // printed: the luff channel's sliding motion grows (sliding_abscissa > 0).
    "smc2-boom-3d-printed-signs",
];

#[test]
fn every_scenario_runs_and_meets_its_bounds() {
    let all = scenarios();
    assert!(all.len() >= 5);
    for (file, s) in all {
        let run = run_scenario(&s).unwrap_or_else(|e| panic!("{file}: {e}"));
        let m = metrics(&run);
        if FAULTS.contains(&s.name.as_str()) {
            let f = m
                .fault
                .as_ref()
                .unwrap_or_else(|| panic!("{file}: expected a fault"));
            assert!(f.reason.contains("limit"), "{file}: {}", f.reason);
            if s.name.starts_with("smc2-boom-3d") {
                // The linear analysis predicts this fault.
                let design = run.design.as_ref().unwrap();
                let a = design.get("sliding_abscissa").unwrap();
                assert!(a > 0.0, "{file}: the surface is linearly stable ({a})");
            }
            assert!(
                run.rows.iter().all(|v| v.is_finite() || v.is_nan()),
                "{file}"
            );
            continue;
        }
        assert!(m.fault.is_none(), "{file}: {:?}", m.fault);
        assert!(
            run.rows.iter().all(|v| v.is_finite() || v.is_nan()),
            "{file}"
        );
        let coord = |name: &str| m.coordinates.iter().find(|c| c.name == name).unwrap();
        eprintln!(
            "{file}: final errors {:?}, peak sway {:.4}/{:.4} rad, residual {:?}/{:?}, peak u {:?}",
            m.coordinates
                .iter()
                .map(|c| c.final_error)
                .collect::<Vec<_>>(),
            m.sway.peak_delta1_rad,
            m.sway.peak_delta2_rad,
            m.sway.residual_delta1_rad,
            m.sway.residual_delta2_rad,
            m.control.iter().map(|c| c.peak_abs).collect::<Vec<_>>(),
        );
        if s.name.starts_with("afsmc-lab-gantry-2d") {
            // Sec. 4.4.4: good tracking; sway suppressed from 0.2 rad;
            // unaffected by disturbances and payload changes.
            assert!(coord("x").final_error.abs() < 0.02, "{file}");
            let step = coord("x").step.as_ref().unwrap();
            assert!(
                step.settling_time_2pct_s.is_some_and(|t| t < 8.0),
                "{file}: {step:?}"
            );
            // The sway in the last 2 s of the run.
            let t = run.column("t_s").unwrap();
            let d2 = run.column("sway_delta2_rad").unwrap();
            let late = t
                .iter()
                .zip(&d2)
                .filter(|(t, _)| **t >= s.duration_s - 2.0)
                .map(|(_, d)| d.abs())
                .fold(0.0, f64::max);
            assert!(late < 0.02, "{file}: late sway {late}");
            assert!(
                m.sliding[0].reach_time_s.is_some_and(|t| t < 4.0),
                "{file}: {:?}",
                m.sliding
            );
        }
        if s.name.starts_with("mr-smc-lqr-gantry-2d") {
            // Sec. 5.3.4: both sliding variables reach their surface at
            // once (the reaching gain Φ = γ‖S̄‖² is large) and the rope
            // tracks its two-level profile.
            assert!(
                m.sliding
                    .iter()
                    .all(|x| x.reach_time_s.is_some_and(|t| t < 0.1)),
                "{file}: {:?}",
                m.sliding
            );
            assert!(coord("l").final_error.abs() < 0.01, "{file}");
            let design = run.design.as_ref().unwrap();
            assert!(design.get("sliding_abscissa").unwrap() < 0.0);
            if s.name.ends_with("-still") {
                // On a still vessel the cart arrives and the sway decays.
                assert!(coord("y").final_error.abs() < 0.01, "{file}");
                assert!(m.sway.residual_delta2_rad.unwrap() < 0.02, "{file}");
            }
        }
        if s.name.starts_with("mr-smc-lmi-boom-2d") {
            // Sec. 5.4.3 (still or moderate sea): luff and rope converge
            // from the large initial errors.
            assert!(coord("beta").final_error.abs() < 0.03, "{file}");
            assert!(coord("l").final_error.abs() < 0.03, "{file}");
            let design = run.design.as_ref().unwrap();
            assert!(design.get("lmi_max_eigenvalue").unwrap() < 0.0);
        }
        if s.name.starts_with("smc2-boom-3d") {
            // Sec. 6.3.2 with the luff channel's sway signs flipped (or the
            // designed surface): a stable sliding motion; the rope settles
            // on 15 m, slew and luff head for 1 rad and the sway stays
            // within the swing limit.
            let design = run.design.as_ref().unwrap();
            assert!(design.get("sliding_abscissa").unwrap() < 0.0, "{file}");
            assert!(coord("l").final_error.abs() < 1e-3, "{file}");
            let l_step = coord("l").step.as_ref().unwrap();
            assert!(
                l_step.settling_time_2pct_s.is_some_and(|t| t < 7.0),
                "{file}"
            );
            assert!(coord("alpha").final_error.abs() < 0.15, "{file}");
            assert!(coord("beta").final_error.abs() < 0.05, "{file}");
            assert!(m.sway.peak_delta1_rad < 0.6, "{file}");
            if s.name.ends_with("-designed") {
                assert!(coord("alpha").final_error.abs() < 0.03, "{file}");
                assert!(m.sway.peak_delta1_rad < 0.3, "{file}");
                assert!(design.get("riccati_relative_residual").unwrap() < 1e-9);
            }
        }
        if s.name.starts_with("smc2-gantry-3d") {
            // Sec. 6.3.1 with the derived switching gains: the trolley
            // reaches 5 m, the rope holds, the auxiliary-rope angle δ
            // decays from −0.1 rad.
            assert!(coord("y").final_error.abs() < 0.05, "{file}");
            assert!(coord("l").final_error.abs() < 1e-3, "{file}");
            assert!(coord("delta").final_error.abs() < 1e-3, "{file}");
            if s.name.ends_with("-designed") {
                // The designed surface damps θ, which the printed gains
                // leave swinging (sliding-motion damping ratio 1e-3).
                let design = run.design.as_ref().unwrap();
                assert!(design.get("sliding_min_damping_ratio").unwrap() > 0.3);
                let t = run.column("t_s").unwrap();
                let theta = run.column("theta").unwrap();
                let late = t
                    .iter()
                    .zip(&theta)
                    .filter(|(t, _)| **t >= 10.0)
                    .map(|(_, v)| v.abs())
                    .fold(0.0, f64::max);
                assert!(late < 0.05, "{file}: theta {late} rad after 10 s");
            }
        }
        if s.name.starts_with("observer-2smc-lab-gantry-3d") {
            // Sec. 4.5.4: the path is tracked despite wrong velocity
            // estimates and the nominal-parameter mismatch.
            assert!(coord("x").final_error.abs() < 0.03, "{file}");
            assert!(coord("y").final_error.abs() < 0.03, "{file}");
            assert!(
                coord("x").tracking_rms < 0.05 && coord("y").tracking_rms < 0.05,
                "{file}"
            );
        }
    }
}

#[test]
fn a_scenario_gives_the_same_bytes_twice() {
    let (_, s) = scenarios()
        .into_iter()
        .find(|(f, _)| f.contains("observer-2smc-lab-gantry-3d-noise"))
        .unwrap();
    let a = run_scenario(&s).unwrap();
    let b = run_scenario(&s).unwrap();
    assert_eq!(trajectory_csv(&a), trajectory_csv(&b));
    assert_eq!(
        serde_json::to_string(&metrics(&a)).unwrap(),
        serde_json::to_string(&metrics(&b)).unwrap()
    );
}

#[test]
fn bad_scenarios_name_the_field() {
    let (_, s) = scenarios().into_iter().next().unwrap();
    let mut bad = s.clone();
    bad.initial.q = vec![0.0];
    assert_eq!(err_field(&bad), "initial.q");
    let mut bad = s.clone();
    bad.step_s = 0.0;
    assert_eq!(err_field(&bad), "step_s");
    let mut bad = s.clone();
    bad.duration_s = 1e9;
    assert_eq!(err_field(&bad), "duration_s");
    let mut bad = s.clone();
    bad.reference.pop();
    assert_eq!(err_field(&bad), "reference");
    let mut bad = s.clone();
    bad.controller.period_s = -1.0;
    assert_eq!(err_field(&bad), "controller.period_s");
    let mut bad = s.clone();
    bad.payload_changes = vec![cranetwin_twin::scenario::PayloadChange {
        t_s: 1.0,
        mass_kg: -2.0,
    }];
    assert_eq!(err_field(&bad), "payload_changes[0].mass_kg");
    let mut bad = s;
    bad.controller.nominal = Some(cranetwin_dynamics::spec::ModelSpec::thesis("boom_3d").unwrap());
    assert_eq!(err_field(&bad), "controller.nominal.kind");
}

fn err_field(s: &Scenario) -> String {
    match run_scenario(s) {
        Err(cranetwin_twin::RunError::Build(e)) => e.field,
        Ok(_) => panic!("ran"),
    }
}

#[test]
fn leaving_a_limit_faults_the_run_cleanly() {
    // Open loop with the rope held by nothing: the payload falls until the
    // swing or rope limit is left; the run stops with a fault, no panic.
    let text = r#"{
        "name": "falling", "model": {"kind": "gantry_2d"},
        "initial": {"q": [0.0, 0.5, 0.1], "q_dot": [0.0, -3.0, 0.0]},
        "duration_s": 5.0,
        "reference": [{"kind": "hold", "value": 0.0}, {"kind": "hold", "value": 0.5}, {"kind": "hold", "value": 0.0}],
        "controller": {"law": {"kind": "pid", "gains": [{"kp": 0, "ki": 0, "kd": 0}, {"kp": 0, "ki": 0, "kd": 0}]}}
    }"#;
    let s: Scenario = serde_json::from_str(text).unwrap();
    let run = run_scenario(&s).unwrap();
    let f = run.fault.as_ref().expect("a fault");
    assert!(f.reason.contains("limit"), "{}", f.reason);
    assert!(f.t_s < 5.0);
    assert!(run.rows.iter().all(|v| !v.is_infinite()));
}

/// Sec. 5.4.3 does not state the frequency of its 60° roll (we take
/// 1 rad/s, like the heave). No frequency from 0.1 to 1 rad/s reproduces
/// "luff and swing track in about 5 s": from 0.3 rad/s up the boom spins up
/// and the run faults; at 0.1 rad/s it runs to the end, but the luff and
/// the swing are still more than 0.05 rad off after 10 s.
#[test]
fn the_printed_60_degree_roll_is_tracked_at_no_frequency_tried() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/5.4.3-mr-smc-lmi-boom-2d.json"
    );
    let text = std::fs::read_to_string(path).unwrap();
    for (w, faults) in [(1.0, true), (0.5, true), (0.3, true), (0.1, false)] {
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let roll = &mut v["sea"]["waves"]["roll"][0];
        assert_eq!(roll["amplitude"], serde_json::json!(60f64.to_radians()));
        roll["angular_frequency_rad_s"] = w.into();
        let s: Scenario = serde_json::from_value(v).unwrap();
        let run = run_scenario(&s).unwrap();
        assert_eq!(run.fault.is_some(), faults, "{w} rad/s: {:?}", run.fault);
        if let Some(f) = &run.fault {
            assert!(f.reason.contains("limit"), "{w} rad/s: {}", f.reason);
            continue;
        }
        let t = run.column("t_s").unwrap();
        let late_error = |c: &str| {
            let (x, r) = (
                run.column(c).unwrap(),
                run.column(&format!("{c}_ref")).unwrap(),
            );
            (0..t.len())
                .filter(|&k| t[k] >= 10.0)
                .map(|k| (x[k] - r[k]).abs())
                .fold(0.0, f64::max)
        };
        for c in ["beta", "theta"] {
            let e = late_error(c);
            assert!(e > 0.05, "{w} rad/s: {c} within {e} after 10 s");
        }
    }
}

/// The plant's first RK4 stage reuses the `M`, `h` the 2-SMC computed at
/// the same state when the controller's nominal model is the plant's
/// (`controller.nominal` absent). Giving the same model explicitly as the
/// nominal (without friction, as the default nominal has none) turns the
/// sharing off and recomputes them: the runs must agree to the bit.
#[test]
fn shared_inertial_terms_change_nothing() {
    for name in [
        "6.3.2-smc2-boom-3d-waves.json",
        "6.3.1-smc2-gantry-3d-waves.json",
    ] {
        let (_, shared) = scenarios().into_iter().find(|(f, _)| f == name).unwrap();
        assert!(shared.controller.nominal.is_none(), "{name}");
        let mut own = shared.clone();
        let mut spec = serde_json::to_value(&shared.model).unwrap();
        let n = shared.initial.q.len();
        spec["friction"] = serde_json::json!({"viscous": vec![0.0; n], "coulomb": vec![0.0; n]});
        own.controller.nominal = Some(serde_json::from_value(spec).unwrap());
        let (a, b) = (run_scenario(&shared).unwrap(), run_scenario(&own).unwrap());
        assert!(a.rows.len() > 1000, "{name}");
        assert_eq!(trajectory_csv(&a), trajectory_csv(&b), "{name}");
    }
}
