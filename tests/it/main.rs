//! The integration tests of the `hst` binary and the repository (golden
//! outputs, the README): one binary, a module per concern.

mod architecture;
mod cli;
mod common;
mod golden;
mod measured_cli;
mod module_graph;
mod readme;
mod run_folder;
mod sweep_cli;
