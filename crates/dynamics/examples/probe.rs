use cranetwin_dynamics::model::BoomCrane3dParams;
use cranetwin_dynamics::plant::vessel_arrays;
use cranetwin_dynamics::*;
use nalgebra::SVector;
fn main() {
    let p = Plant::new(BoomCrane3dParams::default()).unwrap();
    let q = SVector::from([0.0, 0.5, 10.0, 0.05, -0.03]);
    let t = p.inertial_terms(&q, &SVector::zeros(), &vessel_arrays(&VesselState::STILL));
    println!("{}", t.mass_matrix.try_inverse().unwrap());
}
