//! # hst-core
//!
//! The `no_std`, allocation-free heart of hst: the control-oriented model of a
//! closed-circuit hydrostatic drive train (paper eq. 1–16), the observer-based
//! sliding-mode controller (eq. 17–36), the reduced-order disturbance observer
//! (eq. 37–42), the encoder speed estimator, the 7th-order trajectory planner,
//! the pressure reference (eq. 43–45) and the reference governor that
//! re-times the plan where it would exceed the pressure or flow limits, and
//! the fixed-step and adaptive integrators that the simulation uses.
//!
//! Everything here is SI (Pa, m³/rad, rad/s, N·m, s); conversions to the units
//! engineers read on data sheets happen in the crates above. Nothing here
//! reads a clock, a file or allocates: time and measurements are arguments.
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod actuator;
pub mod config;
pub mod config_check;
pub mod controller;
pub mod driving;
pub mod engine;
pub mod estimator;
pub mod governor;
pub mod integrate;
pub mod io;
pub mod kalman;
pub mod math;
pub mod model;
pub mod observer;
pub mod params;
pub mod pi;
pub mod smc;
pub mod supervisor;
pub mod trajectory;
pub mod two_line;
