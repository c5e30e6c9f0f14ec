//! Scenarios, sensors, the closed-loop runner and metrics of hst (std).
pub mod trace;
