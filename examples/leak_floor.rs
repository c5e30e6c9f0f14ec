//! The floor of the pressure error after `paper-leak`'s leak opens (4.5 s):
//! what no controller sampling at 1 kHz can beat with the servo it has.
//!
//! `cargo run --release --example leak_floor [-- KIND]` (default
//! `smc-observer` with its shipped gains). The closed loop runs noise-free
//! to the leak's sample; from the first sample that can see the leak (the
//! next one) the pump is driven to full stroke and held there — the fastest
//! the flow can be brought back — while the motor is held. The deficit
//! Δp_d − Δp of that open-loop continuation peaks before Δp recovers: a
//! lower bound on the peak of any controller that reacts at that sample.
//! Printed with the closed loop's own peak (noise-free and with the
//! scenario's noise), the same bound for a controller that strokes one
//! sample later (at the second sample: where the step test can tell the
//! leak from 0.14 bar of noise) and for a clairvoyant one that strokes at
//! the leak's own sample; then the step test's threshold h against both
//! the peak on `paper-leak` and what false steps cost on `paper` (noise
//! seeds 1-5): the noise's floor.

mod common;

use hst_scenario::{ControllerKind, Disturbance, ScenarioSource};
use hst_sim::runner::run;
use hst_sim::trace::TraceRow;
use std::io::Write;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let report = report(&mut std::io::stdout().lock());
    common::quiet_on_closed_stdout(report, |e| e.downcast_ref())
}

fn report(out: &mut impl Write) -> Result<(), Box<dyn std::error::Error>> {
    let kind_name = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "smc-observer".into());
    let kind = ControllerKind::parse(&kind_name)?;
    let source = ScenarioSource::builtin("paper-leak")
        .ok_or("paper-leak is built in")??
        .with_tuned_gains(kind)?;
    let noisy = source.build(&[])?;
    let quiet = source.build(&["sensors.pressure_noise_std_bar=0.0".into()])?;
    let leak_s = quiet
        .disturbance
        .iter()
        .find_map(|d| match d {
            Disturbance::ExtraLeakage { at_s, .. } => Some(*at_s),
            _ => None,
        })
        .ok_or("paper-leak has its leak")?;
    let ts = quiet.controller.sample_time_s;
    let peak_after = |rows: &[TraceRow]| {
        rows.iter()
            .filter(|r| r.t_s >= leak_s && r.t_s < leak_s + 0.5)
            .map(|r| (r.dp_ref_bar - r.dp_bar).abs())
            .fold(0.0, f64::max)
    };
    let (noisy_rows, _) = run(&noisy)?;
    let (rows, _) = run(&quiet)?;
    writeln!(
        out,
        "paper-leak, {}: peak |e_Δp| after the leak opens at {leak_s} s",
        kind.name()
    )?;
    writeln!(
        out,
        "  closed loop, the scenario's noise      {:.3} bar",
        peak_after(&noisy_rows)
    )?;
    writeln!(
        out,
        "  closed loop, noise-free                {:.3} bar",
        peak_after(&rows)
    )?;
    for (label, stroke_s) in [
        (
            "floor, full stroke from the 2nd sample  ",
            leak_s + 2.0 * ts,
        ),
        ("floor, full stroke from the next sample ", leak_s + ts),
        ("floor, full stroke at the leak's sample ", leak_s),
    ] {
        // the closed loop's commands up to the stroke, then full stroke and the motor held
        let mut open = quiet.clone();
        open.controller.kind = ControllerKind::OpenLoop;
        let before: Vec<&TraceRow> = rows
            .iter()
            .filter(|r| r.t_s < stroke_s - 0.5 * ts)
            .collect();
        let last = before.last().ok_or("rows before the stroke")?;
        open.controller.u_p = before.iter().map(|r| [r.t_s, r.u_p]).collect();
        open.controller.u_m = before.iter().map(|r| [r.t_s, r.u_m]).collect();
        open.controller.u_p.push([stroke_s, 1.0]);
        open.controller.u_m.push([stroke_s, last.u_m]);
        // long enough for Δp to recover (a few ms), short of the relief setting
        open.duration_s = stroke_s + 0.02;
        let (open_rows, _) = run(&open)?;
        // Δp_d as the closed loop planned it, until Δp is back at it
        let mut peak: f64 = 0.0;
        for (o, c) in open_rows.iter().zip(&rows).filter(|(o, _)| o.t_s >= leak_s) {
            let deficit = c.dp_ref_bar - o.dp_bar;
            if deficit <= 0.0 {
                break;
            }
            peak = peak.max(deficit);
        }
        writeln!(out, "  {label} {peak:.3} bar")?;
    }
    // How soon the leak can be told from the noise: the Kalman filter's
    // step test at its threshold h, over noise seeds 1-5 (the peak on
    // paper-leak, and on paper, which has no leak: what a false step costs).
    let paper = ScenarioSource::builtin("paper")
        .ok_or("paper is built in")??
        .with_tuned_gains(kind)?;
    writeln!(
        out,
        "  the step test's threshold h over seeds 1-5 (the default h = 25):"
    )?;
    writeln!(
        out,
        "    h     paper-leak peak        paper max |e_Δp|   (bar, min-max over the seeds)"
    )?;
    for h in [9.0, 12.0, 16.0, 25.0, 40.0] {
        let range = |src: &ScenarioSource,
                     from_leak: bool|
         -> Result<(f64, f64), Box<dyn std::error::Error>> {
            let (mut lo, mut hi) = (f64::INFINITY, 0.0_f64);
            for seed in 1..=5 {
                let sc = src.build(&[
                    format!("controller.kalman.leakage_jump_threshold={h}"),
                    format!("sensors.seed={seed}"),
                ])?;
                let (rows, _) = run(&sc)?;
                let v = if from_leak {
                    peak_after(&rows)
                } else {
                    rows.iter()
                        .filter(|r| r.t_s >= sc.metrics.from_s)
                        .map(|r| (r.dp_ref_bar - r.dp_bar).abs())
                        .fold(0.0, f64::max)
                };
                lo = lo.min(v);
                hi = hi.max(v);
            }
            Ok((lo, hi))
        };
        let (a, b) = range(&source, true)?;
        let (c, d) = range(&paper, false)?;
        writeln!(out, "    {h:<5} {a:.3}-{b:.3}            {c:.3}-{d:.3}")?;
    }
    Ok(())
}
