//! `hst tune`: a progress bar around [`hst_campaign::tune::tune`].

use super::{input, out};
use crate::cli::TuneArgs;
use anyhow::Context;
use hst_campaign::tune::{gains_fragment, tune as search, CostWeights, TuneSpec, TuneStart};
use hst_scenario::{ControllerKind, ScenarioSource};
use std::path::PathBuf;

/// Tunes, writes the gains fragment, prints the result.
pub fn tune(args: &TuneArgs) -> anyhow::Result<()> {
    let kind = ControllerKind::parse(&args.controller)?;
    if kind == ControllerKind::OpenLoop {
        return Err(input("open-loop has no gains to tune"));
    }
    let mut names = Vec::new();
    let mut scenarios = Vec::new();
    for s in &args.scenarios {
        let (name, src) = ScenarioSource::from_arg(s)?;
        names.push(name);
        scenarios.push(src);
    }
    let spec = TuneSpec {
        scenarios,
        kind,
        start: args.start.into(),
        budget: args.budget,
        overrides: args.overrides.set.clone(),
        weights: CostWeights {
            chatter_weight_s: args.chatter_weight,
            dp_rms_weight_per_bar: args.dp_rms_weight,
            ..CostWeights::default()
        },
    };
    let bar = indicatif::ProgressBar::new(args.budget as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} tune {msg} [{bar:30}] {pos}/{len} gain sets, {per_sec}, eta {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_message(kind.name().to_string());
    let started = std::time::Instant::now();
    let result = search(&spec, &|n, best| {
        bar.set_position(n as u64);
        bar.set_message(format!("{} (best J = {best:.4})", kind.name()));
    });
    bar.finish_and_clear();
    let result = result?;
    let command = format!(
        "hst tune {} --controller {} --start {} --budget {} --chatter-weight {}{}{}",
        args.scenarios.join(" "),
        kind.name(),
        TuneStart::from(args.start).name(),
        args.budget,
        args.chatter_weight,
        if args.dp_rms_weight != 0.0 {
            format!(" --dp-rms-weight {}", args.dp_rms_weight)
        } else {
            String::new()
        },
        args.overrides
            .set
            .iter()
            .map(|s| format!(" --set {s}"))
            .collect::<String>(),
    );
    let fragment = gains_fragment(&spec, &result, &command);
    let path = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/tune").join(format!("{}.toml", kind.name())));
    hst_campaign::tune::write_fragment(&path, &fragment)
        .with_context(|| format!("cannot write {}", path.display()))?;
    out!(
        "tuned {} on {}: J {:.4} -> {:.4} in {} gain sets ({:.1} s); wrote {}\n",
        kind.name(),
        names.join(", "),
        result.initial_cost,
        result.cost,
        result.evaluations,
        started.elapsed().as_secs_f64(),
        path.display()
    );
    for (k, v) in &result.gains {
        out!("  {k} = {v:.4e}\n");
    }
    Ok(())
}
