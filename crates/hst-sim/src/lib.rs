//! Scenarios, sensors, the closed-loop runner and metrics of hst (std).
pub mod metrics;
pub mod runner;
pub mod scenario;
pub mod sensors;
pub mod trace;
pub mod vehicle;
