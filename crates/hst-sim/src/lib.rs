//! # hst-sim
//!
//! A scenario simulated: the plants behind one small trait ([`truth`]),
//! the sensors ([`sensors`]), one interval of the truth advanced and
//! checked ([`step`]), the truth stepped by its caller ([`plant`]), the
//! scenario's controller with the governor, the driving functions and the
//! open-loop tables ([`controller`]), both closed in a loop a sample at a
//! time ([`closed_loop`]), the run as a loop over it ([`runner`]), its rows
//! ([`trace`]) and figures of merit ([`metrics`]).

pub mod closed_loop;
pub mod controller;
pub mod error;
pub mod metrics;
pub mod plant;
pub mod runner;
pub mod sensors;
pub mod step;
pub mod trace;
pub mod truth;
