//! `hst`: simulation and robust control of hydrostatic drive trains.
//!
//! The binary is thin: it parses the command line, resolves the scenarios
//! and hands over to the library crates. Exit status: 0 success, 1 a run that
//! failed (diverged, could not write), 2 bad input (file, key, value).

use anyhow::Context;
use clap::{Parser, Subcommand};
use hst_report::report::RunRecord;
use hst_sim::metrics::{metrics, Metrics};
use hst_sim::runner::{run, run_with};
use hst_sim::scenario::{ControllerKind, Scenario, ScenarioSource, BUILTIN};
use hst_sim::trace::TraceRow;
use hst_sim::tune::{gains_fragment, tune, tuned_keys, CostWeights, TuneSpec};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "hst",
    version,
    about = "Simulation and robust control of hydrostatic drive trains"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario (a built-in name or a TOML file) and write its outputs.
    Run {
        /// Built-in scenario name or path to a TOML file.
        #[arg(default_value = "paper")]
        scenario: String,
        /// Override a key: --set controller.sample_time_s=0.002 (value parsed as TOML).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output directory (default: out/<name>).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// List the built-in scenarios and controller kinds.
    List,
    /// Print a scenario as complete TOML with every key, ready to copy and edit.
    Show {
        /// Built-in scenario name or path to a TOML file.
        scenario: String,
        /// Override a key, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Tune a controller's gains (Nelder–Mead) against the cost over one or more scenarios.
    Tune {
        /// Scenarios the cost is averaged over (built-in names or files).
        #[arg(required = true)]
        scenarios: Vec<String>,
        /// Controller kind to tune.
        #[arg(long)]
        controller: String,
        /// Gain sets to evaluate (each runs every scenario once).
        #[arg(long, default_value_t = 400)]
        budget: usize,
        /// Weight of the chattering indices in the cost, s.
        #[arg(long, default_value_t = CostWeights::default().chatter_weight_s)]
        chatter_weight: f64,
        /// Override a key in every scenario (e.g. --set sensors.seed=2 to tune on other noise).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Where to write the TOML fragment (default: out/tune/<kind>.toml).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Run controllers on scenarios with the same seed and compare them.
    Compare {
        /// Scenarios (default: every built-in closed-loop study).
        scenarios: Vec<String>,
        /// Comma-separated controller kinds (default: every closed-loop kind).
        #[arg(long, value_delimiter = ',')]
        controllers: Vec<String>,
        /// Override a key in every run.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output directory.
        #[arg(long, default_value = "out/compare")]
        out: PathBuf,
    },
    /// Run a campaign: Monte Carlo draws and grids over scenario keys, metrics of every run.
    Sweep {
        /// A built-in sweep (see --list) or a sweep spec file (TOML).
        #[arg(required_unless_present = "list")]
        spec: Option<String>,
        /// Output directory (default: out/sweep/<name>, or out/sweep/<name>.shard-K-of-N).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Continue the campaign in --out where it stopped (starts it if --out is new or empty).
        #[arg(long)]
        resume: bool,
        /// Run only the runs i with i mod N = K-1 (K = 1..N); `hst merge` combines the N folders.
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        /// Worker threads (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
        /// List the built-in sweeps.
        #[arg(long)]
        list: bool,
        /// Print the scenario of run INDEX as complete TOML (for `hst run`) and run nothing.
        #[arg(long, value_name = "INDEX")]
        show_run: Option<u64>,
    },
    /// Combine the folders of `hst sweep --shard K/N`, K = 1..N, into one campaign.
    Merge {
        /// Output directory (new or empty).
        #[arg(long)]
        out: PathBuf,
        /// The shard folders, all N of them, in any order.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
    },
}

/// An error caused by the user's input: exit status 2.
#[derive(Debug)]
struct InputError(anyhow::Error);

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:#}", self.0)
    }
}

impl std::error::Error for InputError {}

fn input<E: Into<anyhow::Error>>(e: E) -> anyhow::Error {
    anyhow::Error::new(InputError(e.into()))
}

/// Resolves a scenario argument: a built-in name, else a file path. Returns
/// the short name (for output directories and tables) and the source.
fn source(arg: &str) -> anyhow::Result<(String, ScenarioSource)> {
    if let Some(result) = ScenarioSource::builtin(arg) {
        return Ok((arg.to_string(), result.map_err(input)?));
    }
    let path = PathBuf::from(arg);
    if !path.exists() {
        let names: Vec<&str> = BUILTIN.iter().map(|(n, _)| *n).collect();
        return Err(input(anyhow::anyhow!(
            "`{arg}` is neither a built-in scenario ({}) nor a file",
            names.join(", ")
        )));
    }
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scenario".into());
    Ok((name, ScenarioSource::file(&path).map_err(input)?))
}

fn kind(name: &str) -> anyhow::Result<ControllerKind> {
    ControllerKind::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = ControllerKind::CLOSED_LOOP
            .iter()
            .map(|k| k.name())
            .collect();
        input(anyhow::anyhow!(
            "unknown controller `{name}` (one of {})",
            names.join(", ")
        ))
    })
}

fn cmd_run(scenario: &str, set: &[String], out: Option<PathBuf>) -> anyhow::Result<()> {
    let (name, src) = source(scenario)?;
    let sc = src.build(set).map_err(input)?;
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&name));
    let started = std::time::Instant::now();
    let (rows, stats) = run(&sc).with_context(|| format!("scenario {name}"))?;
    let elapsed = started.elapsed();
    let m = metrics(&rows, sc.metrics.from_s);
    let files = hst_report::output::write_run(&dir, &name, &sc, &rows, &m)?;
    print!("{}", hst_report::output::summary_table(&name, &m));
    println!(
        "simulated {} s in {} samples ({} plant evaluations) in {:.1} ms; wrote {} files to {}",
        sc.duration_s,
        stats.samples,
        stats.rate_evaluations,
        elapsed.as_secs_f64() * 1e3,
        files.len(),
        dir.display()
    );
    Ok(())
}

fn cmd_tune(
    scenarios: &[String],
    controller: &str,
    budget: usize,
    chatter_weight: f64,
    set: &[String],
    out: Option<PathBuf>,
) -> anyhow::Result<()> {
    let kind = kind(controller)?;
    if kind == ControllerKind::OpenLoop {
        return Err(input(anyhow::anyhow!("open-loop has no gains to tune")));
    }
    if !(chatter_weight.is_finite() && chatter_weight >= 0.0) {
        return Err(input(anyhow::anyhow!(
            "--chatter-weight {chatter_weight}: must be a finite number of at least 0"
        )));
    }
    let mut names = Vec::new();
    let mut sources = Vec::new();
    for s in scenarios {
        let (name, src) = source(s)?;
        // validate now, so that bad input is reported before the search
        src.with_tuned_gains(kind)
            .and_then(|g| g.build(set))
            .map_err(input)?;
        names.push(name);
        sources.push(src);
    }
    let spec = TuneSpec {
        scenarios: sources,
        kind,
        budget,
        overrides: set.to_vec(),
        weights: CostWeights {
            chatter_weight_s: chatter_weight,
            ..CostWeights::default()
        },
    };
    let bar = indicatif::ProgressBar::new(budget as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} tune {msg} [{bar:30}] {pos}/{len} gain sets, {per_sec}, eta {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_message(kind.name().to_string());
    let started = std::time::Instant::now();
    let result = tune(&spec, &|n, best| {
        bar.set_position(n as u64);
        bar.set_message(format!("{} (best J = {best:.4})", kind.name()));
    })
    .map_err(|e| match e {
        hst_sim::tune::TuneError::BudgetTooSmall { .. } | hst_sim::tune::TuneError::Scenario(_) => {
            input(e)
        }
        other => anyhow::Error::new(other),
    })?;
    bar.finish_and_clear();
    let header = format!(
        "Tuned gains of `{}`, written by `hst tune`.\n\
         hst tune {} --controller {} --budget {budget} --chatter-weight {chatter_weight}{}\n\
         cost J = mean over scenarios of IAE_w/0.1 rad + IAE_dp/(1 bar s) + {chatter_weight} s (chatter_u_p + chatter_u_m)\n\
         J: {:.4} at the start, {:.4} tuned, after {} gain sets (gains rounded to 4 digits below).\n\
         Tuned keys: {}",
        kind.name(),
        scenarios.join(" "),
        kind.name(),
        set.iter().map(|s| format!(" --set {s}")).collect::<String>(),
        result.initial_cost,
        result.best_cost,
        result.evaluations,
        tuned_keys(kind).join(", "),
    );
    let fragment = gains_fragment(kind, &result, &header);
    let path =
        out.unwrap_or_else(|| PathBuf::from("out/tune").join(format!("{}.toml", kind.name())));
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("cannot create {}", parent.display()))?;
    }
    hst_sim::atomic::write_atomic(&path, fragment.as_bytes())
        .with_context(|| format!("cannot write {}", path.display()))?;
    println!(
        "tuned {} on {}: J {:.4} -> {:.4} in {} gain sets ({:.1} s); wrote {}",
        kind.name(),
        names.join(", "),
        result.initial_cost,
        result.best_cost,
        result.evaluations,
        started.elapsed().as_secs_f64(),
        path.display()
    );
    for (k, v) in &result.gains {
        println!("  {k} = {v:.4e}");
    }
    Ok(())
}

struct Finished {
    scenario: String,
    kind: ControllerKind,
    rows: Vec<TraceRow>,
    metrics: Metrics,
    toml: String,
    failure: Option<String>,
}

fn cmd_compare(
    scenarios: &[String],
    controllers: &[String],
    set: &[String],
    out: &Path,
) -> anyhow::Result<()> {
    let names: Vec<String> = if scenarios.is_empty() {
        // every built-in that is a closed-loop study (not the open-loop `relief`)
        BUILTIN
            .iter()
            .filter(|(n, t)| {
                Scenario::from_toml(t, n, &[])
                    .is_ok_and(|s| s.controller.kind != ControllerKind::OpenLoop)
            })
            .map(|(n, _)| n.to_string())
            .collect()
    } else {
        scenarios.to_vec()
    };
    let kinds: Vec<ControllerKind> = if controllers.is_empty() {
        ControllerKind::CLOSED_LOOP.to_vec()
    } else {
        controllers
            .iter()
            .map(|c| kind(c))
            .collect::<anyhow::Result<_>>()?
    };
    if kinds.contains(&ControllerKind::OpenLoop) {
        return Err(input(anyhow::anyhow!(
            "open-loop is not a controller to compare"
        )));
    }
    // Resolve every (scenario, controller) first: bad input fails before any run.
    let mut jobs = Vec::new();
    for arg in &names {
        let (name, src) = source(arg)?;
        for &k in &kinds {
            let sc = src
                .with_tuned_gains(k)
                .and_then(|s| s.build(set))
                .map_err(input)?;
            jobs.push((name.clone(), k, sc));
        }
    }
    // A run that fails is a row with its error (and its trace up to then).
    let finished: Vec<Finished> = jobs
        .into_par_iter()
        .map(|(scenario, kind, sc)| {
            let mut rows = Vec::new();
            let outcome = run_with(&sc, |r| rows.push(*r));
            let metrics = metrics(&rows, sc.metrics.from_s);
            Finished {
                scenario,
                kind,
                rows,
                metrics,
                toml: sc.to_toml(),
                failure: outcome.err().map(|e| e.to_string()),
            }
        })
        .collect();
    let records: Vec<RunRecord> = finished
        .iter()
        .map(|f| RunRecord {
            scenario: &f.scenario,
            controller: f.kind.name(),
            rows: &f.rows,
            metrics: &f.metrics,
            scenario_toml: &f.toml,
            failure: f.failure.as_deref(),
        })
        .collect();

    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let write = |file: &str, bytes: &[u8]| {
        let path = out.join(file);
        hst_sim::atomic::write_atomic(&path, bytes)
            .with_context(|| format!("cannot write {}", path.display()))
    };
    write(
        "comparison.csv",
        &hst_report::output::comparison_csv(&records),
    )?;
    write(
        "comparison.json",
        hst_report::output::comparison_json(&records).as_bytes(),
    )?;
    let mut overlays = Vec::new();
    for (scenario, runs) in hst_report::overlay::group_by_scenario(&records) {
        hst_report::overlay::write_overlay_figures(out, scenario, &runs)?;
        overlays.push((
            scenario.to_string(),
            hst_report::overlay::overlay_svg(scenario, &runs)?,
        ));
    }
    let gains: Vec<(String, String)> = kinds
        .iter()
        .map(|k| {
            let text = hst_sim::scenario::tuned_gains(k.name())
                .unwrap_or("# no shipped gains: the defaults\n");
            (k.name().to_string(), text.to_string())
        })
        .collect();
    let html = hst_report::html::comparison_report_html("hst compare", &records, &overlays, &gains);
    write("report.html", html.as_bytes())?;
    print!("{}", hst_report::output::comparison_table(&records));
    println!(
        "wrote comparison.csv, comparison.json, overlay figures and report.html to {}",
        out.display()
    );
    Ok(())
}

/// Resolves a sweep argument: a built-in sweep, else a spec file.
fn sweep_source(arg: &str) -> anyhow::Result<(String, hst_sim::sweep::Sweep)> {
    use hst_sim::sweep::{Sweep, BUILTIN_SWEEPS};
    if let Some(result) = Sweep::builtin(arg) {
        return Ok((arg.to_string(), result.map_err(sweep_error)?));
    }
    let path = PathBuf::from(arg);
    if !path.is_file() {
        let names: Vec<&str> = BUILTIN_SWEEPS.iter().map(|(n, _)| *n).collect();
        return Err(input(anyhow::anyhow!(
            "`{arg}` is neither a built-in sweep ({}) nor a file",
            names.join(", ")
        )));
    }
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "sweep".into());
    Ok((name, Sweep::file(&path).map_err(sweep_error)?))
}

fn sweep_error(e: hst_sim::sweep::SweepError) -> anyhow::Error {
    use hst_sim::sweep::{Remedy, Shard, SweepError};
    // The library's remedy, said with the flags that apply it.
    if let SweepError::Campaign {
        dir,
        message,
        remedy: Some(remedy),
    } = &e
    {
        let flags = match remedy {
            Remedy::ResumeOrNewFolder => "to continue the campaign there, add --resume; to start a new one, choose another --out".to_string(),
            Remedy::NewFolder => "choose another --out".to_string(),
            Remedy::Resume(shard) => format!(
                "continue it with `hst sweep SPEC --out {dir}{} --resume`",
                if *shard == Shard::WHOLE {
                    String::new()
                } else {
                    format!(" --shard {shard}")
                }
            ),
        };
        return input(anyhow::anyhow!("{dir}: {message}; {flags}"));
    }
    if e.is_input() {
        input(e)
    } else {
        anyhow::Error::new(e)
    }
}

/// Set by Ctrl-C: the sweep starts no more runs.
static SWEEP_CANCEL: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

#[allow(clippy::too_many_arguments)]
fn cmd_sweep(
    spec: Option<&str>,
    out: Option<PathBuf>,
    resume: bool,
    shard: Option<&str>,
    threads: Option<usize>,
    list: bool,
    show_run: Option<u64>,
) -> anyhow::Result<()> {
    use hst_sim::sweep::{
        run_sweep, Shard, SweepOptions, SweepOutcome, SweepProgress, BUILTIN_SWEEPS,
    };
    use std::sync::atomic::{AtomicU64, Ordering};
    if list {
        println!("sweeps (hst sweep NAME; the spec: sweeps/NAME.toml):");
        for (name, _) in BUILTIN_SWEEPS {
            let (_, sweep) = sweep_source(name)?;
            println!(
                "  {name:<28} {:>6} runs  {}",
                sweep.total_runs(),
                sweep.spec().description
            );
        }
        return Ok(());
    }
    let Some(arg) = spec else {
        return Err(input(anyhow::anyhow!(
            "a sweep spec is needed: a file, or a built-in (hst sweep --list)"
        )));
    };
    let (name, sweep) = sweep_source(arg)?;
    if let Some(index) = show_run {
        if index >= sweep.total_runs() {
            return Err(input(anyhow::anyhow!(
                "--show-run {index}: the campaign has runs 0 to {}",
                sweep.total_runs().saturating_sub(1)
            )));
        }
        let sc = sweep.scenario_of(index).map_err(input)?;
        print!(
            "# run {index} of the sweep {name} (hst sweep {arg} --show-run {index})\n{}",
            sc.to_toml()
        );
        return Ok(());
    }
    let shard = match shard {
        Some(s) => Shard::parse(s).map_err(|m| input(anyhow::anyhow!("--shard {m}")))?,
        None => Shard::WHOLE,
    };
    let dir = out.unwrap_or_else(|| {
        let base = PathBuf::from("out/sweep");
        if shard == Shard::WHOLE {
            base.join(&name)
        } else {
            base.join(format!("{name}.shard-{}-of-{}", shard.index, shard.count))
        }
    });
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        if n == 0 {
            return Err(input(anyhow::anyhow!("--threads 0: needs at least 1")));
        }
        pool = pool.num_threads(n);
    }
    let pool = pool.build().context("cannot start the worker threads")?;
    // Ctrl-C: finish and write the runs in progress, then stop; twice: at once.
    let _ = ctrlc::set_handler(|| {
        if SWEEP_CANCEL.swap(true, std::sync::atomic::Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("\nstopping: writing the runs in progress (Ctrl-C again to stop at once)");
    });
    let shard_runs = shard.len(sweep.total_runs());
    println!(
        "sweep {name}: {} runs ({} grid points x {} draws){}, {} threads, in {}",
        sweep.total_runs(),
        sweep.grid_points(),
        sweep.draws(),
        if shard == Shard::WHOLE {
            String::new()
        } else {
            format!("; shard {shard}: {shard_runs} of them")
        },
        pool.current_num_threads(),
        dir.display()
    );
    let bar = indicatif::ProgressBar::new(shard_runs);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} sweep {msg}[{bar:30}] {pos}/{len} runs, {per_sec}, eta {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let shown = AtomicU64::new(u64::MAX);
    let progress = |p: SweepProgress| {
        // the first call: the runs found on resume; the rate counts from here
        if shown.load(Ordering::Relaxed) == u64::MAX {
            shown.store(p.done, Ordering::Relaxed);
            bar.set_position(p.done);
            bar.reset_eta();
            return;
        }
        if shown.fetch_max(p.done, Ordering::Relaxed) < p.done {
            bar.set_position(p.done);
        }
        if p.failed > 0 {
            bar.set_message(format!("({} failed) ", p.failed));
        }
    };
    let started = std::time::Instant::now();
    let outcome = pool
        .install(|| {
            run_sweep(
                &sweep,
                &SweepOptions {
                    out: &dir,
                    resume,
                    shard,
                    cancel: Some(&SWEEP_CANCEL),
                    progress: Some(&progress),
                },
            )
        })
        .map_err(sweep_error);
    bar.finish_and_clear();
    match outcome? {
        SweepOutcome::Interrupted { done, total } => {
            eprintln!(
                "interrupted: {done} of {total} runs are in {}; continue with:\n  hst sweep {arg} --out {}{} --resume",
                dir.join(hst_sim::sweep::RUNS_FILE).display(),
                dir.display(),
                if shard == Shard::WHOLE {
                    String::new()
                } else {
                    format!(" --shard {shard}")
                }
            );
            std::process::exit(130);
        }
        SweepOutcome::Complete { runs, summary, ran } => {
            let secs = started.elapsed().as_secs_f64();
            let figures = if shard == Shard::WHOLE {
                hst_report::sweep_figures::write_sweep_figures(&dir, &runs, &summary)?.len()
            } else {
                0
            };
            print!("{}", summary.table());
            println!(
                "ran {ran} runs in {secs:.1} s ({:.0} runs/s); wrote runs.csv, summary.json{} to {}",
                ran as f64 / secs.max(1e-9),
                if figures > 0 {
                    format!(" and {figures} figure files")
                } else if shard != Shard::WHOLE {
                    format!(" (shard {shard}: hst merge the {} shard folders for the figures)", shard.count)
                } else {
                    String::new()
                },
                dir.display()
            );
        }
    }
    Ok(())
}

fn cmd_merge(out: &Path, shards: &[PathBuf]) -> anyhow::Result<()> {
    let (runs, summary) = hst_sim::sweep::merge_shards(out, shards).map_err(sweep_error)?;
    let figures = hst_report::sweep_figures::write_sweep_figures(out, &runs, &summary)?;
    print!("{}", summary.table());
    println!(
        "merged {} shards ({} runs) into {}: runs.csv, summary.json and {} figure files",
        shards.len(),
        runs.rows.len(),
        out.display(),
        figures.len()
    );
    Ok(())
}

fn run_cli() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Run { scenario, set, out } => cmd_run(&scenario, &set, out)?,
        Command::List => {
            println!("scenarios:");
            for (name, text) in BUILTIN {
                let sc = Scenario::from_toml(text, name, &[])?;
                println!("  {name:<16} {}", sc.description);
            }
            println!("controllers (controller.kind):");
            for k in ControllerKind::CLOSED_LOOP
                .into_iter()
                .chain([ControllerKind::OpenLoop])
            {
                println!("  {}", k.name());
            }
        }
        Command::Show { scenario, set } => {
            let (_, src) = source(&scenario)?;
            print!("{}", src.build(&set).map_err(input)?.to_toml());
        }
        Command::Tune {
            scenarios,
            controller,
            budget,
            chatter_weight,
            set,
            out,
        } => cmd_tune(&scenarios, &controller, budget, chatter_weight, &set, out)?,
        Command::Compare {
            scenarios,
            controllers,
            set,
            out,
        } => cmd_compare(&scenarios, &controllers, &set, &out)?,
        Command::Sweep {
            spec,
            out,
            resume,
            shard,
            threads,
            list,
            show_run,
        } => cmd_sweep(
            spec.as_deref(),
            out,
            resume,
            shard.as_deref(),
            threads,
            list,
            show_run,
        )?,
        Command::Merge { out, shards } => cmd_merge(&out, &shards)?,
    }
    Ok(())
}

fn main() -> ExitCode {
    match run_cli() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            if e.chain().any(|c| c.is::<InputError>()) {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}
