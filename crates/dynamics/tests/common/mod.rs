//! Shared helpers for the dynamics tests: the six thesis plants and random
//! states inside their physical domains.
#![allow(dead_code)]

use cranetwin_dynamics::model::*;
use cranetwin_dynamics::{CraneModel, Plant};
use nalgebra::SVector;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

pub fn rng(seed: u64) -> SmallRng {
    SmallRng::seed_from_u64(seed)
}

/// A random state inside the model's domain: rope lengths in [0.5, 10] m
/// (scaled to the crane), swings within ±0.6 rad, other coordinates ±1.
pub fn random_state<M: CraneModel<N>, const N: usize>(
    rng: &mut SmallRng,
) -> (SVector<f64, N>, SVector<f64, N>) {
    let q = SVector::from_fn(|i, _| match M::COORDINATES[i].kind {
        CoordinateKind::RopeLength => rng.gen_range(0.5..10.0),
        CoordinateKind::SwingAngle => rng.gen_range(-0.6..0.6),
        CoordinateKind::Free => rng.gen_range(-1.0..1.0),
    });
    let qd = SVector::from_fn(|_, _| rng.gen_range(-0.5..0.5));
    (q, qd)
}

pub fn lab_2d() -> Plant<LabGantry2dParams, 2> {
    Plant::new(LabGantry2dParams::default()).unwrap()
}
pub fn lab_3d() -> Plant<LabGantry3dParams, 4> {
    Plant::new(LabGantry3dParams::default()).unwrap()
}
pub fn gantry_2d() -> Plant<GantryCrane2dParams, 3> {
    Plant::new(GantryCrane2dParams::default()).unwrap()
}
pub fn gantry_3d() -> Plant<GantryCrane3dParams, 4> {
    Plant::new(GantryCrane3dParams::default()).unwrap()
}
pub fn boom_2d() -> Plant<BoomCrane2dParams, 3> {
    Plant::new(BoomCrane2dParams::default()).unwrap()
}
pub fn boom_3d() -> Plant<BoomCrane3dParams, 5> {
    Plant::new(BoomCrane3dParams::default()).unwrap()
}

/// Runs `$body` once per thesis plant with `$plant` bound to it.
#[macro_export]
macro_rules! for_each_plant {
    (|$plant:ident| $body:block) => {{
        {
            let $plant = common::lab_2d();
            $body
        }
        {
            let $plant = common::lab_3d();
            $body
        }
        {
            let $plant = common::gantry_2d();
            $body
        }
        {
            let $plant = common::gantry_3d();
            $body
        }
        {
            let $plant = common::boom_2d();
            $body
        }
        {
            let $plant = common::boom_3d();
            $body
        }
    }};
}
