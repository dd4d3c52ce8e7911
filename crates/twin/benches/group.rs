//! Runs of the capacity bench's scenario (`bench/service-boom-3d-smc2.json`,
//! the 2-SMC on the 3-D boom at 1 ms), in groups of four, stepped one at a
//! time (`TwinStepper::step`) and as groups (`cranetwin_twin::step_lanes`,
//! as the service's workers step them): the time of a twin's step each
//! way, without the service around it.
//!
//! ```sh
//! cargo bench -p cranetwin-twin --bench group            # 20 000 steps a run and round
//! cargo bench -p cranetwin-twin --bench group -- 2000    # fewer (e.g. under callgrind)
//! cargo bench -p cranetwin-twin --bench group -- 500 63  # 63 groups: a worker's 252 twins
//! cargo bench -p cranetwin-twin --bench group -- 500 63 4000  # payloads 10 t to 6 t in each group
//! ```
//!
//! With one group the four twins' state and the passes' scratch stay in
//! the first-level cache; a worker of the service steps about 250 twins
//! in turn, whose state does not. `groups` steps that many groups of four
//! in turn, as a worker does.
//!
//! Uses only the crate's public interface, so that the same file builds
//! against an older commit for a side-by-side.

use std::time::Instant;

use cranetwin_twin::scenario::Scenario;
use cranetwin_twin::{step_lanes, stepper, TwinStepper, LANES};

fn main() {
    let numbers: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    // The scenario's 60 s are 60 000 steps.
    let steps = numbers.first().copied().unwrap_or(20_000).min(59_000);
    let groups = numbers.get(1).copied().unwrap_or(1).max(1);
    // Kilograms between the heaviest payload of a group (the model's
    // 10 t) and its lightest: a fleet's cranes carry different loads.
    let spread_kg = numbers.get(2).copied().unwrap_or(0) as f64;
    let file = format!(
        "{}/../../bench/service-boom-3d-smc2.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&file).expect("the bench scenario");
    // Twins apart in their initial slew and swing, as a fleet's are.
    let scenarios: Vec<[Scenario; LANES]> = (0..groups)
        .map(|g| {
            std::array::from_fn(|k| {
                let n = (g * LANES + k) as f64;
                let mut v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
                let q = &mut v["initial"]["q"];
                q[0] = (q[0].as_f64().expect("q") + 0.01 * (n % 10.0)).into();
                q[3] = (q[3].as_f64().expect("q") + 0.004 * (n % 4.0) - 0.006).into();
                if spread_kg > 0.0 {
                    let kg = 10.0e3 - spread_kg * k as f64 / (LANES - 1) as f64;
                    v["model"]["params"] = serde_json::json!({ "payload_mass_kg": kg });
                }
                serde_json::from_value(v).expect("a scenario")
            })
        })
        .collect();
    let build = || {
        scenarios
            .iter()
            .map(|four| four.each_ref().map(|s| stepper(s, None).expect("builds")))
            .collect::<Vec<_>>()
    };
    let width = build()[0][0].layout().width();
    let mut rows = vec![vec![0.0; width]; LANES];
    let rounds = 3;
    let twin_steps = (steps * LANES * groups) as f64;
    let mut alone_ns = Vec::new();
    let mut group_ns = Vec::new();
    let mut in_lanes = 0;
    for _ in 0..rounds {
        let mut fleet = build();
        let start = Instant::now();
        for _ in 0..steps {
            for runs in fleet.iter_mut() {
                for (run, row) in runs.iter_mut().zip(rows.iter_mut()) {
                    run.step(row);
                }
            }
        }
        alone_ns.push(start.elapsed().as_secs_f64() * 1e9 / twin_steps);

        let mut fleet = build();
        let start = Instant::now();
        for _ in 0..steps {
            for runs in fleet.iter_mut() {
                let mut refs = runs.each_mut().map(|r| &mut **r as &mut dyn TwinStepper);
                let mut it = rows.iter_mut();
                let mut row_refs: [&mut [f64]; LANES] =
                    std::array::from_fn(|_| it.next().expect("LANES rows").as_mut_slice());
                in_lanes += usize::from(step_lanes(&mut refs, &mut row_refs).in_lanes);
            }
        }
        group_ns.push(start.elapsed().as_secs_f64() * 1e9 / twin_steps);
    }
    let fastest = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.0}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!(
        "{} bench twins in {groups} group(s) of {LANES}, {steps} steps a run and round, ns a twin's step ({} of {} group steps in lanes):",
        groups * LANES,
        in_lanes,
        rounds * steps * groups
    );
    println!("| stepping | fastest | rounds |");
    println!("|---|---|---|");
    println!(
        "| one at a time | {:.0} | {} |",
        fastest(&alone_ns),
        list(&alone_ns)
    );
    println!(
        "| as a group | {:.0} | {} |",
        fastest(&group_ns),
        list(&group_ns)
    );
    println!(
        "| ratio | {:.2} × | |",
        fastest(&alone_ns) / fastest(&group_ns)
    );
}
