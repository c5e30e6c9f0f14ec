//! The integration tests of hst-campaign: one binary, a module per concern.

mod fuzz_inputs;
mod input_files;
mod shipped_gains;
mod sweep;
mod sweep_scale;
mod tune;
