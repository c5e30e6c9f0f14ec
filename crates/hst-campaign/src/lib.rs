//! # hst-campaign
//!
//! The studies made of many runs: comparing controllers on scenarios with
//! the same seed ([`compare`]), tuning their gains ([`tune`]) and campaigns
//! of Monte Carlo draws and grids over uncertain plants ([`sweep`]), in
//! parallel (rayon) with results that do not depend on the thread count.

pub mod compare;
pub mod sweep;
pub mod tune;
