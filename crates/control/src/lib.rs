//! # cranetwin-control
//!
//! Design maths (Riccati and Lyapunov equations), reference planners and
//! the controllers that drive the crane models of `cranetwin-dynamics`.
//! Pure computation: no I/O, no async. SI units, radians.

pub mod baseline;
pub mod controller;
pub mod design;
pub mod fuzzy;
pub mod nominal;
pub mod reference;
pub mod smc;
pub mod super_twisting;
