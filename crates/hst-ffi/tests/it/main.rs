//! The C interface's integration tests, one binary (`cargo test -p hst-ffi
//! --test it`; one module: `cargo test -p hst-ffi --test it header`):
//!
//! - `api`: the defaults against the `paper` scenario, every law against its
//!   scenario, the error paths, the FFI step against the Rust controller;
//! - `c_example`: the C examples compiled and run against the Rust loops;
//! - `driving`: the driving functions through the C API;
//! - `fuzz_api`: random configurations and measurements (proptest);
//! - `governor`: the reference governor through the C API;
//! - `header`: `include/hst.h` is what cbindgen generates, and states every
//!   range and rule;
//! - `common`: what they share.

mod api;
mod c_example;
mod common;
mod driving;
mod fuzz_api;
mod governor;
mod header;
