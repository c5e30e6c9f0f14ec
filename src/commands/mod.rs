//! The commands: each resolves its arguments, calls the library crate that
//! owns the work, and prints the outcome. Everything printed to stdout goes
//! through [`out!`], so that a closed pipe ends the program quietly.

pub mod compare;
pub mod fmu;
pub mod measured;
pub mod run;
pub mod sweep;
pub mod tune;

use crate::cli::ShowArgs;
use hst_campaign::compare::CompareError;
use hst_campaign::sweep::SweepError;
use hst_campaign::tune::TuneError;
use hst_measured::fit::FitError;
use hst_measured::replay::ReplayError;
use hst_report::measured::MeasuredOutputError;
use hst_report::output::OutputError;
use hst_scenario::{ControllerKind, Scenario, ScenarioError, ScenarioSource, BUILTIN};

/// `write!` to stdout, returning from the command with the error if stdout
/// is closed.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout().lock(), $($arg)*)?
    }};
}
pub(crate) use out;

/// An error in what the user typed, found by the binary itself: exit status 2.
#[derive(Debug)]
pub struct InputError(pub String);

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

/// An [`InputError`] as an `anyhow::Error`.
pub fn input(message: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(InputError(message.into()))
}

/// Whether `c` is an `E` that its `is_input` calls the user's input.
fn is<E: std::error::Error + 'static>(
    c: &(dyn std::error::Error + 'static),
    is_input: fn(&E) -> bool,
) -> bool {
    c.downcast_ref::<E>().is_some_and(is_input)
}

/// 2 if anything in the chain is the user's input, else 1.
pub fn exit_status(e: &anyhow::Error) -> u8 {
    let input = e.chain().any(|c| {
        c.is::<InputError>()
            || is(c, ScenarioError::is_input)
            || is(c, SweepError::is_input)
            || is(c, TuneError::is_input)
            || is(c, CompareError::is_input)
            || is(c, OutputError::is_input)
            || is(c, MeasuredOutputError::is_input)
            || is(c, ReplayError::is_input)
            || is(c, FitError::is_input)
    });
    if input {
        2
    } else {
        1
    }
}

/// Whether the error is stdout closed by the reader (`hst … | head`).
pub fn is_closed_stdout(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// `hst list`.
pub fn list() -> anyhow::Result<()> {
    out!("scenarios:\n");
    let width = BUILTIN.iter().map(|(n, _)| n.len()).max().unwrap_or(0);
    for (name, text) in BUILTIN {
        let sc = Scenario::from_toml(text, name, &[])?;
        out!("  {name:<width$} {}\n", sc.description);
    }
    out!("controllers (controller.kind):\n");
    for k in ControllerKind::CLOSED_LOOP
        .into_iter()
        .chain([ControllerKind::OpenLoop])
    {
        out!("  {}\n", k.name());
    }
    Ok(())
}

/// `hst show`.
pub fn show(args: &ShowArgs) -> anyhow::Result<()> {
    let (_, src) = ScenarioSource::from_arg(&args.scenario)?;
    out!("{}", src.build(&args.overrides.set)?.to_toml());
    Ok(())
}
