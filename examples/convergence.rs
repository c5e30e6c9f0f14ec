//! Convergence study of the plant integration, the basis of the default
//! `integrator` settings.
//!
//! The `paper` scenario is run once in closed loop; its valve commands are
//! then replayed in open loop (held per sample exactly as the controller's
//! were), so that the only difference between the runs below is the
//! integrator. Each is compared with Dormand–Prince 5(4) at rel_tol 1e-12.
//!
//! `cargo run --release --example convergence [-- SCENARIO [key=value]...]`
//! (default `paper`; e.g. `paper-two-line` for the two-line plant).

mod common;

use hst_scenario::{ControllerKind, IntegratorMethod, Scenario};
use hst_sim::runner::run;
use hst_sim::trace::TraceRow;
use std::io::Write;
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    let study = study(&mut std::io::stdout().lock());
    common::quiet_on_closed_stdout(study, |e| e.downcast_ref())
}

fn study(out: &mut impl Write) -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "paper".into());
    let sets: Vec<String> = args.collect();
    let paper = Scenario::builtin(&name, &sets)
        .ok_or_else(|| anyhow::anyhow!("no built-in scenario `{name}`"))??;
    let (closed, _) = run(&paper)?;
    let mut replay = paper.clone();
    replay.controller.kind = ControllerKind::OpenLoop;
    replay.controller.u_p = closed.iter().map(|r| [r.t_s, r.u_p]).collect();
    replay.controller.u_m = closed.iter().map(|r| [r.t_s, r.u_m]).collect();

    let with = |method: IntegratorMethod, substeps: u32, rel_tol: f64| {
        let mut s = replay.clone();
        s.integrator.method = method;
        s.integrator.substeps = substeps;
        s.integrator.rel_tol = rel_tol;
        s.integrator.abs_tol_dp_bar = rel_tol * 1e2;
        s.integrator.abs_tol_omega_rad_s = rel_tol;
        s
    };
    let (reference, _) = run(&with(IntegratorMethod::Dopri5, 1, 1e-12))?;

    writeln!(
        out,
        "{name}, commands replayed in open loop; errors against DP5 at rel_tol 1e-12"
    )?;
    writeln!(
        out,
        "{:<22} {:>14} {:>16} {:>12} {:>10}",
        "integrator", "max |ΔΔp| bar", "max |Δω| rad/s", "evaluations", "ms/run"
    )?;
    let mut prev: Option<f64> = None;
    let mut report = |label: String, s: &Scenario| -> anyhow::Result<()> {
        let started = Instant::now();
        let (rows, stats) = run(s)?;
        let ms = started.elapsed().as_secs_f64() * 1e3;
        // the largest error of a quantity against the reference run
        let max_error = |of: fn(&TraceRow) -> f64| {
            rows.iter()
                .zip(&reference)
                .map(|(a, b)| (of(a) - of(b)).abs())
                .fold(0.0, f64::max)
        };
        let (dp, w) = (max_error(|r| r.dp_bar), max_error(|r| r.omega_rad_s));
        let order = prev
            .map(|p: f64| format!("  (order {:.2})", (p / dp).log2()))
            .unwrap_or_default();
        if label.starts_with("rk4") {
            prev = Some(dp);
        }
        writeln!(
            out,
            "{label:<22} {dp:>14.3e} {w:>16.3e} {:>12} {ms:>10.2}{order}",
            stats.rate_evaluations
        )?;
        Ok(())
    };
    for substeps in [1, 2, 4, 8, 16] {
        report(
            format!("rk4, {substeps} substeps"),
            &with(IntegratorMethod::Rk4, substeps, 1e-8),
        )?;
    }
    for tol in [1e-6, 1e-8, 1e-10] {
        report(
            format!("dopri5, rel_tol {tol:e}"),
            &with(IntegratorMethod::Dopri5, 1, tol),
        )?;
    }
    Ok(())
}
