//! Scenarios as a Python caller names them: a built-in name, a file path,
//! or TOML text; `list_scenarios` and `show`.

use crate::errors::scenario_error;
use hst_scenario::{Scenario, ScenarioError, ScenarioSource, BUILTIN};
use pyo3::prelude::*;
use std::path::Path;

/// The name a scenario given as TOML text goes by (in errors, in
/// `Run.name`).
pub const TEXT_NAME: &str = "scenario";

/// The source of a scenario named `arg`: a built-in name, else an existing
/// file, else TOML text if it looks like TOML (a `=` or a line break), else
/// the CLI's error for a name that is neither a built-in nor a file.
/// Returns the short name (the built-in's, the file's stem, or
/// [`TEXT_NAME`]) and the source.
pub fn source(arg: &str) -> Result<(String, ScenarioSource), ScenarioError> {
    let is_builtin = BUILTIN.iter().any(|(n, _)| *n == arg);
    if !is_builtin && !Path::new(arg).exists() && (arg.contains('=') || arg.contains('\n')) {
        let src = ScenarioSource::from_toml(arg, TEXT_NAME, None)?;
        return Ok((TEXT_NAME.to_string(), src));
    }
    ScenarioSource::from_arg(arg)
}

/// The scenario `arg` with the `key=value` overrides, built and validated.
pub fn build(arg: &str, overrides: &[String]) -> Result<(String, Scenario), ScenarioError> {
    let (name, src) = source(arg)?;
    Ok((name, src.build(overrides)?))
}

/// The names of the built-in scenarios, in `hst list` order.
#[pyfunction]
pub fn list_scenarios() -> Vec<String> {
    BUILTIN.iter().map(|(n, _)| (*n).to_string()).collect()
}

/// The complete TOML of a scenario with every key, as `hst show` prints it.
#[pyfunction]
#[pyo3(signature = (scenario, set = Vec::new()))]
pub fn show(py: Python<'_>, scenario: &str, set: Vec<String>) -> PyResult<String> {
    let built = py.detach(|| build(scenario, &set));
    built
        .map(|(_, sc)| sc.to_toml())
        .map_err(|e| scenario_error(&e))
}
