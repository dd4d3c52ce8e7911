//! # cranetwin-control
//!
//! Design maths (Riccati and Lyapunov equations), reference planners and
//! the controllers that drive the crane models of `cranetwin-dynamics`.
//! Pure computation: no I/O, no async. SI units, radians.

pub mod baseline;
pub mod controller;
pub mod design;
pub mod fuzzy;
pub mod model_reference;
pub mod nominal;
pub mod reference;
pub mod second_order;
pub mod smc;
pub mod super_twisting;
