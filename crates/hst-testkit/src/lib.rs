//! # hst-testkit
//!
//! What the tests of several crates share (`publish = false`): scenario
//! helpers (a built-in with overrides, run to its rows and metrics, the key
//! a rejected scenario is rejected for: [`common`]) and the independent
//! test rig ([`rig`]: eq. 11–16 written out anew, its own RK4 and sensors),
//! whose logs `hst replay` and `hst fit` are tested on.

pub mod common;
pub mod rig;
