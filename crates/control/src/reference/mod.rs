//! Reference planners.
