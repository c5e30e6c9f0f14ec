//! The integration tests of the `hst` binary and the repository (golden
//! outputs, the README, the architecture's invariants): one binary, a
//! module per concern.

mod architecture;
mod cli;
mod common;
mod golden;
mod measured_cli;
mod module_graph;
mod no_cli_flags;
mod readme;
mod run_folder;
mod sweep_cli;
