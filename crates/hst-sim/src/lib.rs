//! # hst-sim
//!
//! Everything around the `no_std` core that a simulation study needs:
//! scenarios as TOML ([`scenario`], [`vehicle`]), the sensors ([`sensors`]),
//! the simulated plants ([`truth`]), the sampled-data loop ([`runner`]), its
//! rows ([`trace`]) and figures of merit ([`metrics`]), the truth stepped by
//! a caller's own controller ([`stepper`]); and the studies made
//! of many runs: comparing controllers ([`compare`]), tuning their gains
//! ([`tune`]) and campaigns over uncertain plants ([`sweep`]). Every finished
//! file is written through [`atomic`], every input file read through
//! [`input`].

pub mod atomic;
pub mod closed_loop;
pub mod compare;
pub mod controller;
pub mod cycle;
pub mod error;
pub mod input;
pub mod measured;
pub mod metrics;
pub mod plant;
pub mod runner;
pub mod scenario;
pub mod sensors;
pub mod step;
pub mod sweep;
pub mod timeseries;
pub mod trace;
pub mod truth;
pub mod tune;
pub mod vehicle;
