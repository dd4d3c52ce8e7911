//! # cranetwin-twin
//!
//! One twin: a crane model on a vessel, its sea, wind and disturbances, a
//! reference per coordinate and a sampled controller, stepped with RK4 in
//! fixed time. A [`scenario::Scenario`] describes a run as data; [`run`]
//! executes it deterministically (same file, same output, bit for bit) and
//! [`metrics`] summarises it. Pure computation: no I/O, no clock, no async.

pub mod build;
pub mod csv;
pub mod lever_arm;
pub mod metrics;
pub mod run;
pub mod scenario;
pub mod track;

pub use run::{
    run_scenario, step_lanes, step_lanes_of, stepper, FeedInput, FeedMetrics, LaneStep, LiveFeed,
    RunError, RunOutput, StepStatus, TwinStepper, LANES, MAX_STEPS,
};
pub use scenario::Scenario;
