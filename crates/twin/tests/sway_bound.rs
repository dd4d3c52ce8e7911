//! A lower bound on the sway of any transfer, independent of the
//! controller and of the engine, checked on the Sec. 6.3.2 runs and used to
//! read the thesis's "swing angles suppressed to at most 0.04 rad".
//!
//! On a still vessel without wind the only horizontal force on the payload
//! is the rope's tension, along the rope. With `δ` the rope's angle from
//! the vertical and `z` the payload's height, `|p̈_h| = (g + z̈) tan δ`.
//! Integrating twice from rest (`ṗ(0) = 0`), with `∫₀ᵀ (T − s) z̈ ds =
//! z(T) − z(0)`:
//!
//! ```text
//! |p_h(T) − p_h(0)| ≤ tan δ_max · (g T²/2 + z(T) − z(0))    for every T,
//! ```
//!
//! so a payload that covers a horizontal distance `d` and rises by `Δz` in
//! a time `T` has swung at least `atan(d / (g T²/2 + Δz))` on the way.
//!
//! The positions below come from the printed kinematics of the 3-D boom
//! (Sec. 3.4.2, restated in `model/boom_3d.rs`), evaluated here on the
//! recorded coordinates, not from the engine.

use cranetwin_twin::{run_scenario, RunOutput, Scenario};

const G: f64 = 9.8065;
/// Sec. 6.3.2: boom length, tower height, crane base (m).
const BOOM_M: f64 = 21.0;
const TOWER_M: f64 = 10.0;
const BASE_M: [f64; 3] = [20.0, 0.0, 10.0];

/// Boom tip and payload in the ground frame of a still vessel, from
/// `(α, β, l, θ1, θ2)`.
fn tip_and_payload(q: [f64; 5]) -> ([f64; 3], [f64; 3]) {
    let [alpha, beta, l, t1, t2] = q;
    let (sa, ca) = alpha.sin_cos();
    let (sb, cb) = beta.sin_cos();
    let (s1, c1) = t1.sin_cos();
    let (s2, c2) = t2.sin_cos();
    let tip = [
        BASE_M[0] + BOOM_M * ca * cb,
        BASE_M[1] + BOOM_M * sa * cb,
        BASE_M[2] + TOWER_M + BOOM_M * sb,
    ];
    let rope = [ca * s2 - sa * s1 * c2, sa * s2 + ca * s1 * c2, -(c1 * c2)];
    let payload = [0, 1, 2].map(|i| tip[i] + l * rope[i]);
    (tip, payload)
}

fn run(file: &str) -> RunOutput {
    let path = format!("{}/../../scenarios/{file}", env!("CARGO_MANIFEST_DIR"));
    let s: Scenario = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let run = run_scenario(&s).unwrap();
    assert!(run.fault.is_none(), "{file}: {:?}", run.fault);
    run
}

fn coordinates(run: &RunOutput) -> Vec<(f64, [f64; 5])> {
    let t = run.column("t_s").unwrap();
    let cols = ["alpha", "beta", "l", "theta1", "theta2"].map(|c| run.column(c).unwrap());
    (0..t.len())
        .map(|k| (t[k], [0, 1, 2, 3, 4].map(|i| cols[i][k])))
        .collect()
}

/// `tan` of the rope's angle from the vertical.
fn tan_sway(q: [f64; 5]) -> f64 {
    let (tip, p) = tip_and_payload(q);
    (p[0] - tip[0]).hypot(p[1] - tip[1]) / (tip[2] - p[2])
}

/// The least `tan δ_max` that moving from `p0` (at rest) to `p` in `t`
/// seconds requires.
fn required_tan(p0: [f64; 3], p: [f64; 3], t: f64) -> f64 {
    (p[0] - p0[0]).hypot(p[1] - p0[1]) / (0.5 * G * t * t + p[2] - p0[2])
}

/// The least time in which the payload can cover `d` horizontally while
/// rising `dz` with its sway within `tan_max`.
fn least_time(d: f64, dz: f64, tan_max: f64) -> f64 {
    (2.0 * (d / tan_max - dz) / G).sqrt()
}

#[test]
fn the_runs_sway_at_least_what_their_transfer_requires() {
    // The engine's payload obeys the bound: a check of the physics that
    // does not depend on the controller (the bound is not tight, so a run
    // that met it by a hair would be suspect too: it would mean the
    // payload was pushed sideways by something other than the rope).
    for file in [
        "6.3.2-smc2-boom-3d.json",
        "6.3.2-smc2-boom-3d-designed.json",
    ] {
        let rows = coordinates(&run(file));
        let (_, p0) = tip_and_payload(rows[0].1);
        let peak = rows.iter().map(|(_, q)| tan_sway(*q)).fold(0.0, f64::max);
        let needed = rows
            .iter()
            .filter(|(t, _)| *t > 0.0)
            .map(|(t, q)| required_tan(p0, tip_and_payload(*q).1, *t))
            .fold(0.0, f64::max);
        assert!(
            needed > 0.1,
            "{file}: the transfer requires tan δ ≥ {needed}"
        );
        assert!(
            peak >= needed,
            "{file}: peak tan δ {peak} below what its own transfer requires, {needed}"
        );
    }
}

#[test]
fn the_thesiss_0_04_rad_needs_a_slow_transfer() {
    // From under the tip at (α, β, l) = (0, 0.5 rad, 10 m) to under the
    // tip at the references (1 rad, 1 rad, 15 m).
    let (_, start) = tip_and_payload([0.0, 0.5, 10.0, 0.0, 0.0]);
    let (_, end) = tip_and_payload([1.0, 1.0, 15.0, 0.0, 0.0]);
    let d = (end[0] - start[0]).hypot(end[1] - start[1]);
    let dz = end[2] - start[2];
    assert!(
        (d - 15.57).abs() < 0.01 && (dz - 2.60).abs() < 0.01,
        "{d} {dz}"
    );

    // |δ1|, |δ2| ≤ δ (tangential as atan, radial as asin, Plant::ground_sway)
    // bound the rope's angle by tan δ_tot ≤ tan δ √(2 + tan² δ).
    let t04 = 0.04_f64.tan();
    let both = t04 * (2.0 + t04 * t04).sqrt();
    let t_both = least_time(d, dz, both);
    let t_total = least_time(d, dz, t04);
    assert!((t_both - 7.45).abs() < 0.01, "{t_both}");
    assert!((t_total - 8.88).abs() < 0.01, "{t_total}");
    // Done in the 4.0 s the thesis reports for the rope, the transfer
    // would swing the payload by at least 0.19 rad.
    let in_4s = required_tan(start, end, 4.0).atan();
    assert!((in_4s - 0.190).abs() < 1e-3, "{in_4s}");
}
