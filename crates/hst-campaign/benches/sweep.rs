//! `cargo bench -p hst-campaign --bench sweep`: the throughput of the sweep
//! engine on the `paper` scenario (full 10 s runs at 1 kHz) over the paper's
//! uncertainty box, 64 runs per iteration. Criterion reports the throughput
//! in elements per second: runs per second.
//!
//! * `campaign/…`: [`run_sweep`] into a new folder, with `runs.csv`
//!   appended per run, sorted and `summary.json` written at the end, on one
//!   thread and on every core;
//! * `run_one/…`: the runs alone (no files), on every core.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use hst_campaign::sweep::{run_sweep, Shard, Sweep, SweepOptions, SweepOutcome};
use rayon::prelude::*;

const RUNS: u64 = 64;

fn sweep() -> Sweep {
    let text = format!(
        r#"
scenario = "paper"
controller = "smc-observer"
runs = {RUNS}
seed = 3
[vary]
"truth.scale.vehicle_mass_kg" = {{ uniform = [0.9, 1.3] }}
"truth.scale.pump_time_constant_s" = {{ uniform = [0.5, 1.5] }}
"truth.scale.motor_time_constant_s" = {{ uniform = [0.5, 1.5] }}
"truth.scale.internal_leakage_m3_per_s_pa" = {{ log_uniform = [0.5, 3.0] }}
"#
    );
    Sweep::from_toml(&text, "bench", None).expect("valid spec")
}

fn campaign(sweep: &Sweep, dir: &tempfile::TempDir) {
    let out = dir.path().join("c");
    let opts = SweepOptions {
        out: &out,
        resume: false,
        shard: Shard::WHOLE,
        cancel: None,
        progress: None,
        figures: None,
    };
    match run_sweep(sweep, &opts).expect("runs") {
        SweepOutcome::Complete { ran, .. } => assert_eq!(ran, RUNS),
        other => panic!("{other:?}"),
    }
}

fn bench_sweep(c: &mut Criterion) {
    let sweep = sweep();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut g = c.benchmark_group("sweep paper box, 64 runs of 10 s");
    g.throughput(Throughput::Elements(RUNS));
    g.sample_size(10);
    g.measurement_time(std::time::Duration::from_secs(8));
    for threads in [1, cores] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        g.bench_function(format!("campaign/{threads} threads"), |b| {
            b.iter_batched(
                || tempfile::tempdir().expect("temp dir"),
                |dir| {
                    pool.install(|| campaign(&sweep, &dir));
                    dir
                },
                BatchSize::PerIteration,
            )
        });
    }
    g.bench_function(format!("run_one/{cores} threads"), |b| {
        b.iter(|| {
            (0..RUNS)
                .into_par_iter()
                .map(|i| sweep.run_one(i))
                .filter(|r| r.metrics.is_some())
                .count()
        })
    });
    g.finish();
}

criterion_group!(benches, bench_sweep);
criterion_main!(benches);
