//! What one sample of the 2-SMC costs, and of what: the nominal model's
//! pass (with and without the ground-frame sway), the whole `control`
//! call with the capacity bench's 20 substeps, and with one.
//!
//! The capacity bench of issue #4 (`bench/service-boom-3d-smc2.json`)
//! samples the 2-SMC at every step of the 3-D boom; this says where that
//! sample's time goes, on the bench's gains and the thesis's plant.
//!
//! ```sh
//! cargo bench -p cranetwin-control --bench smc2
//! ```
//!
//! A number after `--` sets the calls per variant (200 000 by default).

use std::hint::black_box;
use std::time::Instant;

use cranetwin_control::controller::{Controller, Measurement, Setpoint};
use cranetwin_control::nominal::{nominal_terms_and_ground_sway, nominal_terms_static};
use cranetwin_control::second_order::{
    SecondOrderGains, SecondOrderSlidingMode, SigmaM, SwayFrame,
};
use cranetwin_dynamics::exercise::{exercise_sea, Exercise};
use cranetwin_dynamics::model::BoomCrane3dParams;
use cranetwin_dynamics::spec::ModelSpec;
use cranetwin_dynamics::Plant;
use nalgebra::{DMatrix, DVector, SVector};

type Q = SVector<f64, 5>;

fn plant() -> Plant<BoomCrane3dParams, 5> {
    Plant::<BoomCrane3dParams, 5>::try_from(
        ModelSpec::thesis("boom_3d")
            .and_then(|spec| spec.build().ok())
            .expect("the thesis model builds"),
    )
    .unwrap_or_else(|_| unreachable!("a boom_3d spec builds a boom_3d plant"))
}

/// The gains of `bench/service-boom-3d-smc2.json`.
fn gains(substeps: usize) -> SecondOrderGains {
    SecondOrderGains {
        gamma: DMatrix::from_row_slice(
            3,
            5,
            &[
                1.0, 0.0, 0.0, 0.5, 0.0, //
                0.0, 1.0, 0.0, 0.0, -0.5, //
                0.0, 0.0, 1.0, 0.0, 0.0,
            ],
        ),
        lambda: DMatrix::from_row_slice(
            3,
            5,
            &[
                2.0, 0.0, 0.0, -1.0, 0.0, //
                0.0, 2.0, 0.0, 0.0, 1.0, //
                0.0, 0.0, 1.0, 0.0, 0.0,
            ],
        ),
        lambda_w: DVector::from_element(3, 1.0),
        xi_m: DVector::from_element(3, 200.0),
        psi_m: DVector::from_element(3, 500.0),
        eta: DVector::from_element(3, 30.0),
        sigma_m: SigmaM::Extremal(DVector::zeros(3)),
        sway: SwayFrame::Ground,
        boundary_layer: 0.0,
        substeps,
    }
}

fn main() {
    let calls: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(200_000);
    let sea = exercise_sea::<BoomCrane3dParams, 5>();
    let base = plant().model.exercise_initial();
    let h = 1e-3;
    // The measurement at sample k: the exercise state drifting a little,
    // the sea at its time.
    let measurement = |k: usize| {
        let t = 1.3 + k as f64 * h;
        let s = (k % 1000) as f64 * 1e-3;
        Measurement {
            t,
            q: base.q + Q::from([0.02 * s, -0.01 * s, 0.1 * s, 0.01 * s, -0.01 * s]),
            qd: base.qd + Q::from([0.001, 0.0005, -0.01 * s, 0.01, -0.005]),
            vessel: sea.state_at(t),
        }
    };
    let setpoint = Setpoint::hold(Q::from([0.05, 1.0, 15.0, 0.0, 0.0]));
    let ms: Vec<_> = (0..calls).map(measurement).collect();
    let model = plant();

    let mut law20 = SecondOrderSlidingMode::new(plant(), gains(20)).expect("the gains");
    let mut law1 = SecondOrderSlidingMode::new(plant(), gains(1)).expect("the gains");
    let mut u = [0.0; 3];
    let names = [
        "nominal pass (M, h, E)",
        "nominal pass with the ground-frame sway",
        "control, 20 substeps",
        "control, 1 substep",
    ];
    let mut run = |variant: usize, m: &Measurement<5>| match variant {
        0 => {
            black_box(nominal_terms_static(&model, black_box(m), true).expect("a sample"));
        }
        1 => {
            black_box(nominal_terms_and_ground_sway(&model, black_box(m), true).expect("a sample"));
        }
        2 => {
            law20
                .control(black_box(m), &setpoint, &mut u)
                .expect("a sample");
            black_box(&u);
        }
        _ => {
            law1.control(black_box(m), &setpoint, &mut u)
                .expect("a sample");
            black_box(&u);
        }
    };
    // The host's speed drifts within minutes: the variants take turns,
    // round after round, and each is read by its fastest round.
    let rounds = 5;
    let mut ns = [[0.0; 5]; 4];
    for round in 0..rounds {
        for (variant, row) in ns.iter_mut().enumerate() {
            for m in ms.iter().take(calls / 10) {
                run(variant, m);
            }
            let start = Instant::now();
            for m in &ms {
                run(variant, m);
            }
            row[round] = start.elapsed().as_secs_f64() * 1e9 / calls as f64;
        }
    }
    println!("2-SMC on the 3-D boom, {calls} samples a variant and round, ns a sample:");
    println!("| variant | fastest | rounds |");
    println!("|---|---|---|");
    for (name, row) in names.iter().zip(ns) {
        let fastest = row.iter().copied().fold(f64::INFINITY, f64::min);
        let all: Vec<String> = row.iter().map(|v| format!("{v:.0}")).collect();
        println!("| {name} | {fastest:.0} | {} |", all.join(", "));
    }
}
