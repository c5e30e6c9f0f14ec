//! The integration tests of hst-core, in one binary: each module was a
//! test binary of its own.
//!
//! * [`driving`]: the driving functions (pedal map, limits, ramp, caps);
//! * [`governor`]: the reference governor;
//! * [`guarantees`]: the controller's ranges and its total step;
//! * [`kalman`]: the Kalman front end against a plant simulated here;
//! * [`paper_notes`]: the claims of `docs/paper-notes.md`, checked;
//! * [`common`]: what they share (the reference vehicle, the paper's
//!   controller on it).

mod common;
mod driving;
mod governor;
mod guarantees;
mod kalman;
mod paper_notes;
