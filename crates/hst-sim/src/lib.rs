//! # hst-sim
//!
//! Everything around the `no_std` core that a simulation study needs:
//! scenarios as TOML ([`scenario`], [`vehicle`]), the sensors ([`sensors`]),
//! the sampled-data loop ([`runner`]) and the figures of merit ([`metrics`]).

pub mod atomic;
pub mod compare;
pub mod metrics;
pub mod runner;
pub mod scenario;
pub mod sensors;
pub mod sweep;
pub mod trace;
pub mod truth;
pub mod tune;
pub mod vehicle;
