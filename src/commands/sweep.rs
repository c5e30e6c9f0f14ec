//! `hst sweep` and `hst merge`: worker threads, Ctrl-C and a progress bar
//! around [`hst_campaign::sweep`], figures by [`hst_report::sweep_figures`].

use super::{input, out};
use crate::cli::{MergeArgs, SweepArgs};
use anyhow::Context;
use hst_campaign::sweep::{
    run_sweep, DrawFigures, Remedy, RowSource, Shard, Summary, Sweep, SweepError, SweepOptions,
    SweepOutcome, SweepProgress, BUILTIN_SWEEPS,
};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};

/// Set by Ctrl-C: the sweep starts no more runs.
static SWEEP_CANCEL: AtomicBool = AtomicBool::new(false);

/// A campaign error with the library's remedy said as the flags that apply
/// it; `spec` is the spec argument where the command knows it.
fn with_flags(e: SweepError, spec: &str) -> anyhow::Error {
    let SweepError::Campaign {
        dir,
        message,
        remedy: Some(remedy),
    } = &e
    else {
        return e.into();
    };
    let flags = match remedy {
        Remedy::ResumeOrNewFolder => {
            "to continue the campaign there, add --resume; to start a new one, choose another --out"
                .to_string()
        }
        Remedy::NewFolder => "choose another --out".to_string(),
        Remedy::Resume(shard) => format!(
            "continue it with `hst sweep {spec} --out {dir}{} --resume`",
            if *shard == Shard::WHOLE {
                String::new()
            } else {
                format!(" --shard {shard}")
            }
        ),
    };
    input(format!("{dir}: {message}; {flags}"))
}

/// Draws a finished campaign's figures ([`hst_report::sweep_figures`]) for
/// the library to call; counts the files into `written`.
fn draw_figures(
    written: &AtomicUsize,
) -> impl Fn(&Path, &dyn RowSource, &Summary) -> Result<(), Box<dyn std::error::Error + Send + Sync>>
       + Sync
       + '_ {
    move |dir, rows, summary| {
        let files = hst_report::sweep_figures::write_sweep_figures(dir, rows, summary)?;
        written.store(files.len(), Ordering::Relaxed);
        Ok(())
    }
}

/// `hst sweep --list`.
fn list() -> anyhow::Result<()> {
    out!("sweeps (hst sweep NAME; the spec: sweeps/NAME.toml):\n");
    for (name, _) in BUILTIN_SWEEPS {
        let (_, sweep) = Sweep::from_arg(name)?;
        out!(
            "  {name:<28} {:>6} runs  {}\n",
            sweep.total_runs(),
            sweep.spec().description
        );
    }
    Ok(())
}

/// `hst sweep`: lists, shows one run's scenario, or runs the campaign.
pub fn sweep(args: &SweepArgs) -> anyhow::Result<()> {
    if args.list {
        return list();
    }
    let Some(arg) = args.spec.as_deref() else {
        return Err(input(
            "a sweep spec is needed: a file, or a built-in (hst sweep --list)",
        ));
    };
    let (name, sweep) = Sweep::from_arg(arg)?;
    if let Some(index) = args.show_run {
        if index >= sweep.total_runs() {
            return Err(input(format!(
                "--show-run {index}: the campaign has runs 0 to {}",
                sweep.total_runs().saturating_sub(1)
            )));
        }
        let sc = sweep.scenario_of(index)?;
        out!(
            "# run {index} of the sweep {name} (hst sweep {arg} --show-run {index})\n{}",
            sc.to_toml()
        );
        return Ok(());
    }
    let shard = match args.shard.as_deref() {
        Some(s) => Shard::parse(s).map_err(|m| input(format!("--shard {m}")))?,
        None => Shard::WHOLE,
    };
    let dir = args.out.clone().unwrap_or_else(|| {
        let base = PathBuf::from("out/sweep");
        if shard == Shard::WHOLE {
            base.join(&name)
        } else {
            base.join(format!("{name}.shard-{}-of-{}", shard.index, shard.count))
        }
    });
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads {
        if n == 0 {
            return Err(input("--threads 0: needs at least 1"));
        }
        // More threads than cores only share the cores (and each costs a stack).
        let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
        if n > cores {
            eprintln!("--threads {n}: more than the {cores} cores here; using {cores}");
        }
        pool = pool.num_threads(n.min(cores));
    }
    let pool = pool.build().context("cannot start the worker threads")?;
    // Ctrl-C: finish and write the runs in progress, then stop; twice: at once.
    let _ = ctrlc::set_handler(|| {
        if SWEEP_CANCEL.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("\nstopping: writing the runs in progress (Ctrl-C again to stop at once)");
    });
    let shard_runs = shard.len(sweep.total_runs());
    out!(
        "sweep {name}: {} runs ({} grid points x {} draws){}, {} threads, in {}\n",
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
    let figures = AtomicUsize::new(0);
    let draw = draw_figures(&figures);
    // A shard draws none: `hst merge` draws them for the whole campaign.
    let draw: Option<DrawFigures> = (shard == Shard::WHOLE).then_some(&draw);
    let outcome = pool.install(|| {
        run_sweep(
            &sweep,
            &SweepOptions {
                out: &dir,
                resume: args.resume,
                shard,
                cancel: Some(&SWEEP_CANCEL),
                progress: Some(&progress),
                figures: draw,
            },
        )
    });
    bar.finish_and_clear();
    let shard_flag = if shard == Shard::WHOLE {
        String::new()
    } else {
        format!(" --shard {shard}")
    };
    match outcome.map_err(|e| with_flags(e, arg))? {
        SweepOutcome::Interrupted { done, total } => {
            let runs_csv = dir.join(hst_campaign::sweep::RUNS_FILE);
            match done {
                Some(done) => eprint!(
                    "interrupted: {done} of {total} runs are in {}",
                    runs_csv.display()
                ),
                None => eprint!(
                    "interrupted while reading {}, which is as it was",
                    runs_csv.display()
                ),
            }
            eprintln!(
                "; continue with:\n  hst sweep {arg} --out {}{shard_flag} --resume",
                dir.display(),
            );
            std::process::exit(130);
        }
        SweepOutcome::Complete { summary, ran, .. } => {
            let secs = started.elapsed().as_secs_f64();
            let figures = figures.load(Ordering::Relaxed);
            out!("{}", summary.table());
            out!(
                "ran {ran} runs in {secs:.1} s ({:.0} runs/s); wrote runs.csv, summary.json{} to {}\n",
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
            Ok(())
        }
    }
}

/// `hst merge`.
pub fn merge(args: &MergeArgs) -> anyhow::Result<()> {
    let figures = AtomicUsize::new(0);
    let (runs, summary) =
        hst_campaign::sweep::merge_shards(&args.out, &args.shards, Some(&draw_figures(&figures)))
            .map_err(|e| with_flags(e, "SPEC"))?;
    out!("{}", summary.table());
    out!(
        "merged {} shards ({} runs) into {}: runs.csv, summary.json and {} figure files\n",
        args.shards.len(),
        runs.rows(),
        args.out.display(),
        figures.load(Ordering::Relaxed)
    );
    Ok(())
}
