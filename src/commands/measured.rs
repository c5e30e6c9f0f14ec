//! `hst replay` and `hst fit`: a log through a scenario's plant, and the
//! plant's keys fitted to it. The library's errors and warnings say the
//! facts; where one has a remedy, it is said here with the flags that give
//! it.

use super::{input, out};
use crate::cli::{DriveArg, FitArgs, LogArgs, ReplayArgs};
use hst_measured::fit::{
    fit as fit_log, FitError, FitSpec, ParamError, ParamReason, ParamWarning, MAX_FIT_ROWS,
};
use hst_measured::plant::Drive;
use hst_measured::replay::{scan, LogSpec, ReplayError, Window};
use hst_scenario::ScenarioSource;
use std::path::{Path, PathBuf};

fn drive(d: Option<DriveArg>) -> Option<Drive> {
    d.map(|d| match d {
        DriveArg::Commands => Drive::Commands,
        DriveArg::Angles => Drive::Angles,
    })
}

fn window(args: &LogArgs) -> anyhow::Result<Window> {
    let w = Window {
        from_s: args.from_s.unwrap_or(f64::NEG_INFINITY),
        to_s: args.to_s.unwrap_or(f64::INFINITY),
    };
    for (flag, v) in [("--from-s", args.from_s), ("--to-s", args.to_s)] {
        if v.is_some_and(|v| !v.is_finite()) {
            return Err(input(format!("{flag} must be a finite time in s")));
        }
    }
    if w.from_s > w.to_s {
        return Err(input(format!(
            "--from-s {} lies after --to-s {}",
            w.from_s, w.to_s
        )));
    }
    Ok(w)
}

/// A replay's error as `hst` says it: a remedy with the flags that give it.
fn replay_error(e: ReplayError) -> anyhow::Error {
    match e {
        ReplayError::DriveColumns { log, drive } => {
            let [a, b] = drive.columns();
            input(format!(
                "{log}: --drive {} needs the columns `{a}` and `{b}`",
                drive.name()
            ))
        }
        ReplayError::Evaluations { log, over } => input(format!(
            "{log}: {over}: raise the limit in the scenario, or replay a window (--from-s, \
             --to-s)"
        )),
        e => e.into(),
    }
}

/// A fit's error as `hst` says it: the parameters and the segments as the
/// flags that name them, a remedy with the flags that give it.
fn fit_error(e: FitError) -> anyhow::Error {
    match e {
        FitError::Log(e) => replay_error(e),
        FitError::Param(ParamError { entry, reason }) => input(match &reason {
            ParamReason::NotPositive { key, .. } => {
                format!("--params `{entry}`: {reason} (set one with --set {key}=…)")
            }
            _ => format!("--params `{entry}`: {reason}"),
        }),
        FitError::Segments(e) => input(format!("--params `--segments {}`: {e}", e.segments)),
        FitError::TooManyRows { log, rows } => input(format!(
            "{log}: {rows} rows in the window, more than the {MAX_FIT_ROWS} a fit holds in \
             memory: fit a window (--from-s, --to-s)"
        )),
        FitError::Start(why) => anyhow::anyhow!(
            "the plant at the start does not replay the log: {why} (multiple shooting, \
             --segments N, follows a log that single shooting cannot; or start closer with \
             --set)"
        ),
        e => e.into(),
    }
}

/// A fitted parameter's warning as `hst` says it.
fn param_warning(w: &ParamWarning) -> String {
    match w {
        ParamWarning::AtBound { key, lower, upper } => {
            format!("at its bound [{lower:e}, {upper:e}]: widen the bounds (--params {key}=LO:HI)")
        }
        w => w.to_string(),
    }
}

/// `out/<prefix>-<the log's file stem>`.
fn default_out(prefix: &str, log: &Path) -> PathBuf {
    let stem = log
        .file_stem()
        .map_or_else(|| "log".into(), |s| s.to_string_lossy().into_owned());
    PathBuf::from("out").join(format!("{prefix}-{stem}"))
}

/// The command line, for the headers of the files written.
fn command_line() -> String {
    let args: Vec<String> = std::env::args().skip(1).collect();
    format!("hst {}", args.join(" "))
}

/// Replays the log into its folder, prints the NRMSE per channel.
pub fn replay(args: &ReplayArgs) -> anyhow::Result<()> {
    let (_, src) = ScenarioSource::from_arg(&args.log.scenario)?;
    let scenario = src.build(&args.log.overrides.set)?;
    let spec = LogSpec {
        log: &args.log.log,
        scenario: &scenario,
        drive: drive(args.log.drive),
        window: window(&args.log)?,
    };
    let started = std::time::Instant::now();
    let scanned = scan(&spec).map_err(replay_error)?;
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| default_out("replay", &args.log.log));
    let (report, files) = hst_report::measured::write_replay(&dir, &spec, &scanned)?;
    out!(
        "replayed {} ({} rows, {:.3} to {:.3} s, driven by the {}) through the plant of {}\n",
        scanned.log,
        scanned.rows,
        scanned.t_range_s.0,
        scanned.t_range_s.1,
        scanned.drive.name(),
        args.log.scenario
    );
    if !scanned.unused.is_empty() {
        out!("  unused columns: {}\n", scanned.unused.join(", "));
    }
    out!("  channel              NRMSE   RMS error   max error\n");
    for (c, s) in &report.channels {
        let f = |v: Option<f64>| v.map_or("-".into(), |v| format!("{v:.4}"));
        out!(
            "  {:<16} {:>9} {:>11} {:>11} {}\n",
            c.name(),
            f(s.nrmse()),
            f(s.rms_error()),
            f(s.max_error()),
            c.unit()
        );
    }
    out!(
        "wrote {} files to {} in {:.2} s\n",
        files.len(),
        dir.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Fits, writes the folder, prints the values and intervals.
pub fn fit(args: &FitArgs) -> anyhow::Result<()> {
    let (_, src) = ScenarioSource::from_arg(&args.log.scenario)?;
    let spec = FitSpec {
        source: src.clone(),
        overrides: args.log.overrides.set.clone(),
        log: args.log.log.clone(),
        drive: drive(args.log.drive),
        window: window(&args.log)?,
        params: args.params.clone(),
        segments: args.segments,
    };
    let bar = indicatif::ProgressBar::new_spinner();
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} fit: {pos} simulations, {msg} [{elapsed}]",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
    );
    let started = std::time::Instant::now();
    let result = fit_log(&spec, &|n, cost| {
        bar.set_position(n as u64);
        bar.set_message(format!("cost {cost:.6e}"));
    });
    bar.finish_and_clear();
    let mut report = result.map_err(fit_error)?;
    for p in &mut report.params {
        p.warnings = p.issues.iter().map(param_warning).collect();
    }
    let seconds = started.elapsed().as_secs_f64();
    let mut overrides = spec.overrides.clone();
    overrides.extend(report.overrides());
    let fitted = src.build(&overrides)?;
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| default_out("fit", &args.log.log));
    let files = hst_report::measured::write_fit(&dir, &report, &fitted, &command_line(), seconds)?;
    out!(
        "fitted {} to {} ({} rows, driven by the {}): {} simulations in {:.1} s, {}\n",
        args.log.scenario,
        report.scan.log,
        report.scan.rows,
        report.scan.drive.name(),
        report.simulations,
        seconds,
        report.termination
    );
    for p in &report.params {
        out!(
            "  {} = {:.5e}  (start {:.4e}; 95 % [{:.5e}, {:.5e}])\n",
            p.param.key,
            p.value,
            p.param.start,
            p.interval_95.0,
            p.interval_95.1
        );
        for w in &p.warnings {
            out!("    warning: {w}\n");
        }
    }
    for w in &report.warnings {
        out!("  warning: {w}\n");
    }
    out!("  NRMSE before -> after:");
    for (c, (b, a)) in report
        .channels
        .iter()
        .zip(report.nrmse_before.iter().zip(&report.nrmse_after))
    {
        let f = |v: &Option<f64>| v.map_or("-".into(), |v| format!("{v:.4}"));
        out!(" {} {} -> {};", c.name(), f(b), f(a));
    }
    out!("\nwrote {} files to {}\n", files.len(), dir.display());
    Ok(())
}
