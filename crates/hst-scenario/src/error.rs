//! What is wrong with a scenario ([`ScenarioError`]), and [`Check`], which
//! builds the errors of a value that breaks a rule.

use hst_core::controller::Requirement;
use hst_io::input::{printable, TomlError};
use hst_io::timeseries::SeriesError;
use std::fmt::Display;

/// What is wrong with a scenario. Its message is one line: the names and
/// values it quotes are shown [`printable`].
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// Not valid TOML: the line, the column and the parser's message,
    /// never the source line.
    #[error("{}: {error}", printable(.source_name))]
    Syntax {
        /// File or scenario name.
        source_name: String,
        /// Where and why.
        error: TomlError,
    },
    /// A key that does not exist or a value of the wrong type.
    #[error("{}: key `{}`: {}", printable(.source_name), printable(.key), printable(.message))]
    Schema {
        /// File or scenario name.
        source_name: String,
        /// Dotted key.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// A value that is not physical or not usable.
    #[error(
        "{}: `{}` = {}: {reason}",
        printable(.source_name),
        printable(.key),
        printable(.value)
    )]
    Invalid {
        /// File or scenario name.
        source_name: String,
        /// Dotted key.
        key: String,
        /// The value as given.
        value: String,
        /// Why it is rejected.
        reason: String,
    },
    /// An override that is not `key=value` (the command line's `--set`).
    #[error("override `{}`: {reason}", printable(.arg))]
    Override {
        /// The argument.
        arg: String,
        /// Why it is rejected.
        reason: String,
    },
    /// A scenario file cannot be read.
    #[error("cannot read scenario file {}: {reason}", printable(.path))]
    Read {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
    /// A series file the scenario names (`reference.csv`,
    /// `controller.inputs_csv`) cannot be read or is not a valid series:
    /// the key, then the file, line, column and why.
    #[error("{}: `{key}`: {}", printable(.source_name), printable(&.error.to_string()))]
    Series {
        /// File or scenario name.
        source_name: String,
        /// Dotted key that names the file.
        key: String,
        /// What is wrong with the file.
        error: Box<SeriesError>,
    },
    /// An `include` cannot be resolved.
    #[error("{}: include `{}`: {}", printable(.source_name), printable(.include), printable(.reason))]
    Include {
        /// File or scenario name.
        source_name: String,
        /// The include as resolved.
        include: String,
        /// Why.
        reason: String,
    },
    /// A scenario named by the user is neither a built-in nor a file.
    #[error(
        "`{}` is neither a built-in scenario ({}) nor a file",
        printable(.arg),
        builtin_names()
    )]
    NotFound {
        /// The name or path given.
        arg: String,
    },
    /// No controller kind has this name.
    #[error("unknown controller `{}` (one of {})", printable(.name), kind_names())]
    UnknownController {
        /// The name given.
        name: String,
    },
    /// `base = "..."` names no built-in scenario.
    #[error(
        "{}: `base` = \"{}\": no built-in scenario of that name (try `hst list`)",
        printable(.source_name),
        printable(.base)
    )]
    UnknownBase {
        /// File or scenario name.
        source_name: String,
        /// The name given.
        base: String,
    },
}

impl ScenarioError {
    /// Whether the error is the user's input (exit status 2): every
    /// scenario error is, a file that cannot be read included.
    pub fn is_input(&self) -> bool {
        true
    }
}

fn builtin_names() -> String {
    crate::BUILTIN.map(|(n, _)| n).join(", ")
}

fn kind_names() -> String {
    crate::ControllerKind::CLOSED_LOOP
        .into_iter()
        .chain([crate::ControllerKind::OpenLoop])
        .map(crate::ControllerKind::name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Builds the [`ScenarioError::Invalid`] of one source: the file or scenario
/// name, the key, the value as given, and why.
pub(super) struct Check<'a> {
    source_name: &'a str,
}

impl<'a> Check<'a> {
    /// Errors prefixed with `source_name`.
    pub(super) fn new(source_name: &'a str) -> Self {
        Self { source_name }
    }

    /// `key` = `value` breaks a rule, for `reason`.
    pub(super) fn invalid(&self, key: &str, value: &dyn Display, reason: &str) -> ScenarioError {
        ScenarioError::Invalid {
            source_name: self.source_name.to_string(),
            key: key.to_string(),
            value: value.to_string(),
            reason: reason.to_string(),
        }
    }

    fn require(&self, ok: bool, key: &str, v: f64, rule: Requirement) -> Result<(), ScenarioError> {
        if ok {
            Ok(())
        } else {
            Err(self.invalid(key, &v, &rule.to_string()))
        }
    }

    /// `v` finite and > 0 (worded as the core's [`Requirement::Positive`]).
    pub(super) fn positive(&self, key: &str, v: f64) -> Result<(), ScenarioError> {
        self.require(v.is_finite() && v > 0.0, key, v, Requirement::Positive)
    }

    /// `v` finite and ≥ 0.
    pub(super) fn non_negative(&self, key: &str, v: f64) -> Result<(), ScenarioError> {
        self.require(v.is_finite() && v >= 0.0, key, v, Requirement::NonNegative)
    }

    /// `v` finite.
    pub(super) fn finite(&self, key: &str, v: f64) -> Result<(), ScenarioError> {
        self.require(v.is_finite(), key, v, Requirement::Finite)
    }
}
