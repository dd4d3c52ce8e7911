//! # cranetwin-dynamics
//!
//! The equations of motion of the cranes of Raja Ismail (2015), *Modelling
//! and Control of Offshore Crane Systems*, on a moving vessel, derived from
//! each model's kinematics by forward-mode automatic differentiation, and
//! the integrators that step them. Pure computation: no I/O, no async.
//!
//! Units are SI and angles radians throughout.

pub mod cpu;
pub mod error;
pub mod exercise;
pub mod forces;
pub mod integrate;
pub mod lanes;
pub mod linearize;
pub mod model;
pub mod path_jet;
pub mod plant;
pub mod real;
pub mod signal;
pub mod spec;
pub mod vessel;

pub use error::{ParamError, StepError};
pub use forces::{AirVelocity, CoulombLaw, Friction, WindDrag, WindLoad};
pub use model::CraneModel;
pub use plant::{Environment, Evaluation, Plant};
pub use vessel::{Pose6, VesselMotion, VesselState};
