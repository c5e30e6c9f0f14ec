//! Campaigns (`hst_sim::sweep`): runs independent of the thread count, grids
//! and draws combined in the documented order, failed runs as rows, resume
//! after an interruption, shards merged into the unsharded campaign, and
//! bad specs as errors naming the key.

use hst_sim::metrics::MetricsAccumulator;
use hst_sim::runner::run_with;
use hst_sim::sweep::{
    merge_shards, metric_values, run_sweep, Remedy, RunStatus, Shard, Sweep, SweepError,
    SweepOptions, SweepOutcome, SweepRuns, BUILTIN_SWEEPS, CAMPAIGN_FILE, RUNS_FILE, SCENARIO_FILE,
    SPEC_FILE, SUMMARY_FILE,
};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// A fast campaign: 1 s runs of `paper` (about 0.4 ms each).
fn spec(body: &str) -> String {
    format!("scenario = \"paper\"\nset = [\"duration_s=1.0\"]\n{body}")
}

const MIXED: &str = r#"
runs = 6
seed = 11
[vary]
"truth.scale.vehicle_mass_kg" = { uniform = [0.9, 1.3] }
"truth.scale.pump_time_constant_s" = { log_uniform = [0.5, 2.0] }
"sensors.pressure_noise_std_bar" = { normal = [0.1, 0.02] }
"controller.sample_time_s" = { grid = [0.001, 0.002] }
[bounds]
omega_err_max_rad_s = 0.5
dp_err_max_bar = 2.0
"#;

fn sweep(body: &str) -> Sweep {
    Sweep::from_toml(&spec(body), "test-spec", None).unwrap_or_else(|e| panic!("{e}"))
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

fn opts(out: &Path, resume: bool, shard: Shard) -> SweepOptions<'_> {
    SweepOptions {
        out,
        resume,
        shard,
        cancel: None,
        progress: None,
    }
}

fn complete(outcome: SweepOutcome) -> SweepRuns {
    match outcome {
        SweepOutcome::Complete { runs, .. } => runs,
        other => panic!("not complete: {other:?}"),
    }
}

fn run_in(s: &Sweep, out: &Path, threads: usize) -> SweepRuns {
    complete(
        pool(threads)
            .install(|| run_sweep(s, &opts(out, false, Shard::WHOLE)))
            .unwrap(),
    )
}

fn read(dir: &Path, file: &str) -> Vec<u8> {
    std::fs::read(dir.join(file)).unwrap_or_else(|e| panic!("{}: {e}", dir.join(file).display()))
}

fn assert_same_campaign(a: &Path, b: &Path) {
    for file in [
        RUNS_FILE,
        SUMMARY_FILE,
        CAMPAIGN_FILE,
        SPEC_FILE,
        SCENARIO_FILE,
    ] {
        assert!(
            read(a, file) == read(b, file),
            "{file} differs:\n{}\n---\n{}",
            String::from_utf8_lossy(&read(a, file)),
            String::from_utf8_lossy(&read(b, file))
        );
    }
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let s = sweep(MIXED);
    assert_eq!(s.total_runs(), 12);
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("one"), dir.path().join("two"));
    let ra = run_in(&s, &a, 1);
    let rb = run_in(&s, &b, 2);
    assert_eq!(ra, rb);
    assert_same_campaign(&a, &b);
    assert_eq!(ra.rows.len(), 12);
    assert!(ra.rows.iter().all(|r| r.status == RunStatus::Ok), "{ra:?}");
    // every run has its own noise
    let mut seeds: Vec<u64> = ra.rows.iter().map(|r| r.seed).collect();
    seeds.sort();
    seeds.dedup();
    assert_eq!(seeds.len(), 12);
    let csv = String::from_utf8(read(&a, RUNS_FILE)).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with(
        "index,seed,truth.scale.vehicle_mass_kg,truth.scale.pump_time_constant_s,sensors.pressure_noise_std_bar,controller.sample_time_s,status,omega_err_max_rad_s,"
    ), "{header}");
    assert!(header.ends_with(",tau_u_err_rms_nm,error"), "{header}");
    let summary = String::from_utf8(read(&a, SUMMARY_FILE)).unwrap();
    for key in [
        "\"median\"",
        "\"p95\"",
        "\"omega_err_max_rad_s\"",
        "\"fraction\"",
        "\"within_all_bounds\"",
    ] {
        assert!(summary.contains(key), "{key} missing in {summary}");
    }
}

#[test]
fn draws_lie_in_their_ranges_and_grids_combine_in_the_documented_order() {
    let s = sweep(
        r#"
runs = 3
[vary]
"sensors.encoder_counts_per_rev" = { grid = [1024, 2048, 4096] }
"truth.scale.vehicle_mass_kg" = { uniform = [0.9, 1.3] }
"controller.smc.switching" = { grid = ["sign", "boundary-layer"] }
"truth.scale.pump_time_constant_s" = { log_uniform = [0.5, 2.0] }
"#,
    );
    assert_eq!((s.grid_points(), s.draws(), s.total_runs()), (6, 3, 18));
    let counts = ["1024", "2048", "4096"];
    let switching = ["sign", "boundary-layer"];
    for i in 0..18 {
        let row = s.run_one(i);
        let g = i / 3;
        assert_eq!(row.values[0], counts[(g / 2) as usize], "run {i}");
        assert_eq!(row.values[2], switching[(g % 2) as usize], "run {i}");
        let m: f64 = row.values[1].parse().unwrap();
        let t: f64 = row.values[3].parse().unwrap();
        assert!(
            (0.9..=1.3).contains(&m) && (0.5..=2.0).contains(&t),
            "{row:?}"
        );
        assert_eq!(row.status, RunStatus::Ok, "{row:?}");
        // the row's scenario is the one the run used
        let sc = s.scenario_of(i).unwrap();
        assert_eq!(sc.sensors.seed, row.seed);
        assert_eq!(sc.sensors.encoder_counts_per_rev.to_string(), row.values[0]);
    }
    // a pure grid: one run per point
    let g = sweep(
        r#"
[vary]
"sensors.encoder_counts_per_rev" = { grid = [1024, 4096] }
"controller.sample_time_s" = { grid = [0.001, 0.002] }
"#,
    );
    assert_eq!(g.total_runs(), 4);
    let vals: Vec<Vec<String>> = (0..4).map(|i| g.run_one(i).values).collect();
    assert_eq!(
        vals,
        [
            ["1024", "0.001"],
            ["1024", "0.002"],
            ["4096", "0.001"],
            ["4096", "0.002"]
        ]
        .map(|v| v.map(String::from).to_vec())
    );
    // a random draw of an integer key is rounded
    let r = sweep(
        "runs = 5\n[vary]\n\"sensors.encoder_counts_per_rev\" = { uniform = [1000, 5000] }\n",
    );
    for i in 0..5 {
        let row = r.run_one(i);
        let n: u32 = row.values[0].parse().unwrap_or_else(|_| panic!("{row:?}"));
        assert!((1000..=5000).contains(&n));
        assert_eq!(row.status, RunStatus::Ok);
    }
}

#[test]
fn a_run_reproduces_from_its_row() {
    let s = sweep(MIXED);
    let row = s.run_one(7);
    let sc = s.scenario_of(7).unwrap();
    let mut acc = MetricsAccumulator::new(sc.metrics.from_s);
    run_with(&sc, |r| acc.push(r)).unwrap();
    assert_eq!(row.metrics, Some(metric_values(&acc.finish())));
    assert_eq!(s.run_one(7), row);
}

#[test]
fn a_failing_run_is_a_row_and_the_campaign_goes_on() {
    let s = sweep(
        r#"
[vary]
"truth.scale.bulk_modulus_bar" = { grid = [1.0, 1e4, 1.2] }
[bounds]
omega_err_max_rad_s = 100.0
"#,
    );
    let dir = tempfile::tempdir().unwrap();
    let runs = run_in(&s, dir.path(), 2);
    let status: Vec<RunStatus> = runs.rows.iter().map(|r| r.status).collect();
    assert_eq!(status, [RunStatus::Ok, RunStatus::Diverged, RunStatus::Ok]);
    let failed = &runs.rows[1];
    assert!(failed.metrics.is_none());
    assert!(failed.error.contains("diverged"), "{}", failed.error);
    let csv = String::from_utf8(read(dir.path(), RUNS_FILE)).unwrap();
    let line = csv.lines().nth(2).unwrap();
    assert!(
        line.starts_with("1,") && line.contains(",diverged,,,"),
        "{line}"
    );
    let summary = String::from_utf8(read(dir.path(), SUMMARY_FILE)).unwrap();
    assert!(summary.contains("\"failed\": 1"), "{summary}");
    // failed runs count as outside the bounds: 2 of 3
    assert!(summary.contains("\"within\": 2"), "{summary}");

    // draws that give an invalid scenario are rows too
    let n =
        sweep("runs = 40\n[vary]\n\"sensors.pressure_noise_std_bar\" = { normal = [0.1, 0.2] }\n");
    let rows: Vec<_> = (0..40).map(|i| n.run_one(i)).collect();
    let invalid: Vec<_> = rows
        .iter()
        .filter(|r| r.status == RunStatus::Invalid)
        .collect();
    assert!(!invalid.is_empty() && invalid.len() < 40);
    assert!(
        invalid[0].error.contains("pressure_noise_std_bar"),
        "{}",
        invalid[0].error
    );
}

/// Reference campaign and an interrupted one in the same spec.
#[test]
fn resume_after_an_interruption_gives_the_uninterrupted_campaign() {
    let s = sweep(MIXED);
    let dir = tempfile::tempdir().unwrap();
    let reference = dir.path().join("reference");
    run_in(&s, &reference, 2);

    // Cancelled (as by Ctrl-C) after some runs, then a partial line as a kill leaves it.
    let b = dir.path().join("cancelled");
    let cancel = AtomicBool::new(false);
    let progress = |p: hst_sim::sweep::SweepProgress| {
        if p.done >= 4 {
            cancel.store(true, Ordering::SeqCst);
        }
    };
    let o = SweepOptions {
        out: &b,
        resume: false,
        shard: Shard::WHOLE,
        cancel: Some(&cancel),
        progress: Some(&progress),
    };
    match pool(2).install(|| run_sweep(&s, &o)).unwrap() {
        SweepOutcome::Interrupted { done, total } => {
            assert!((4..12).contains(&done), "{done}");
            assert_eq!(total, 12);
        }
        other => panic!("{other:?}"),
    }
    assert!(!b.join(SUMMARY_FILE).exists());
    let mut text = read(&b, RUNS_FILE);
    text.extend_from_slice(b"11,1234567,1.1");
    std::fs::write(b.join(RUNS_FILE), &text).unwrap();
    // without --resume the folder is refused
    let e = run_sweep(&s, &opts(&b, false, Shard::WHOLE)).unwrap_err();
    assert!(
        matches!(
            e,
            SweepError::Campaign {
                remedy: Some(Remedy::ResumeOrNewFolder),
                ..
            }
        ) && e
            .to_string()
            .contains("is not empty; to continue the campaign there, resume it"),
        "{e}"
    );
    let done_before = text.iter().filter(|&&c| c == b'\n').count() as u64 - 1;
    match pool(1)
        .install(|| run_sweep(&s, &opts(&b, true, Shard::WHOLE)))
        .unwrap()
    {
        SweepOutcome::Complete { ran, .. } => assert_eq!(ran, 12 - done_before),
        other => panic!("{other:?}"),
    }
    assert_same_campaign(&reference, &b);

    // A runs.csv written out of order with a truncated last line, as a
    // killed process leaves it.
    let c = dir.path().join("killed");
    std::fs::create_dir(&c).unwrap();
    for f in [SPEC_FILE, SCENARIO_FILE, CAMPAIGN_FILE] {
        std::fs::write(c.join(f), read(&reference, f)).unwrap();
    }
    let full = String::from_utf8(read(&reference, RUNS_FILE)).unwrap();
    let lines: Vec<&str> = full.lines().collect();
    let mut partial = format!("{}\n{}\n{}\n{}\n", lines[0], lines[6], lines[2], lines[10]);
    partial.push_str(&lines[8][..lines[8].len() / 2]);
    std::fs::write(c.join(RUNS_FILE), partial).unwrap();
    match run_sweep(&s, &opts(&c, true, Shard::WHOLE)).unwrap() {
        SweepOutcome::Complete { ran, .. } => assert_eq!(ran, 9),
        other => panic!("{other:?}"),
    }
    assert_same_campaign(&reference, &c);

    // Resuming a finished campaign runs nothing and changes nothing.
    match run_sweep(&s, &opts(&c, true, Shard::WHOLE)).unwrap() {
        SweepOutcome::Complete { ran, .. } => assert_eq!(ran, 0),
        other => panic!("{other:?}"),
    }
    assert_same_campaign(&reference, &c);
}

#[test]
fn resume_refuses_another_spec_or_shard() {
    let s = sweep(MIXED);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c");
    run_in(&s, &out, 2);
    let other = sweep(&MIXED.replace("seed = 11", "seed = 12"));
    let e = run_sweep(&other, &opts(&out, true, Shard::WHOLE)).unwrap_err();
    assert!(
        e.is_input() && e.to_string().contains("another spec"),
        "{e}"
    );
    let e = run_sweep(&s, &opts(&out, true, Shard { index: 1, count: 2 })).unwrap_err();
    assert!(e.is_input() && e.to_string().contains("shard"), "{e}");
    // a folder that is not a campaign
    let junk = dir.path().join("junk");
    std::fs::create_dir(&junk).unwrap();
    std::fs::write(junk.join("notes.txt"), "mine").unwrap();
    let e = run_sweep(&s, &opts(&junk, true, Shard::WHOLE)).unwrap_err();
    assert!(
        e.is_input() && e.to_string().contains("campaign.json"),
        "{e}"
    );
    // --resume on a new folder starts the campaign
    let fresh = dir.path().join("fresh");
    complete(run_sweep(&s, &opts(&fresh, true, Shard::WHOLE)).unwrap());
    assert_same_campaign(&out, &fresh);
}

#[test]
fn shards_merged_are_the_unsharded_campaign() {
    let s = sweep(MIXED);
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    run_in(&s, &whole, 2);
    let shard_dirs: Vec<PathBuf> = (1..=3)
        .map(|k| {
            let d = dir.path().join(format!("shard{k}"));
            let shard = Shard { index: k, count: 3 };
            let runs = complete(run_sweep(&s, &opts(&d, false, shard)).unwrap());
            assert_eq!(runs.rows.len(), 4);
            assert!(runs.rows.iter().all(|r| shard.contains(r.index)));
            d
        })
        .collect();
    // every shard is needed, once
    let e = merge_shards(&dir.path().join("m1"), &shard_dirs[..2]).unwrap_err();
    assert!(e.is_input() && e.to_string().contains("3/3"), "{e}");
    let dup = [
        shard_dirs[0].clone(),
        shard_dirs[1].clone(),
        shard_dirs[0].clone(),
    ];
    let e = merge_shards(&dir.path().join("m2"), &dup).unwrap_err();
    assert!(e.is_input() && e.to_string().contains("1/3"), "{e}");
    // an incomplete shard is refused
    let cut = dir.path().join("cut");
    std::fs::create_dir(&cut).unwrap();
    for f in [SPEC_FILE, SCENARIO_FILE, CAMPAIGN_FILE] {
        std::fs::write(cut.join(f), read(&shard_dirs[2], f)).unwrap();
    }
    let text = String::from_utf8(read(&shard_dirs[2], RUNS_FILE)).unwrap();
    let kept: Vec<&str> = text.lines().take(3).collect();
    std::fs::write(cut.join(RUNS_FILE), kept.join("\n") + "\n").unwrap();
    let e = merge_shards(
        &dir.path().join("m3"),
        &[shard_dirs[0].clone(), shard_dirs[1].clone(), cut],
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            SweepError::Campaign {
                remedy: Some(Remedy::Resume(Shard { index: 3, count: 3 })),
                ..
            }
        ) && e
            .to_string()
            .contains("is not complete: 2 of the 4 runs of shard 3/3"),
        "{e}"
    );
    // a shard of another campaign is refused
    let other = sweep(&MIXED.replace("seed = 11", "seed = 12"));
    let foreign = dir.path().join("foreign");
    complete(run_sweep(&other, &opts(&foreign, false, Shard { index: 3, count: 3 })).unwrap());
    let e = merge_shards(
        &dir.path().join("m4"),
        &[shard_dirs[0].clone(), shard_dirs[1].clone(), foreign],
    )
    .unwrap_err();
    assert!(
        e.is_input() && e.to_string().contains("same campaign"),
        "{e}"
    );

    let merged = dir.path().join("merged");
    let reversed: Vec<PathBuf> = shard_dirs.iter().rev().cloned().collect();
    merge_shards(&merged, &reversed).unwrap();
    assert_same_campaign(&whole, &merged);
}

#[test]
fn bad_specs_are_errors_naming_the_key() {
    let cases: [(&str, &str); 13] = [
        (
            "[vary]\n\"truth.scale.vehicle_mass_kg\" = { unifrom = [0.8, 1.5] }\n",
            "unknown variant `unifrom`, expected one of `uniform`, `log_uniform`, `normal`, `grid`",
        ),
        (
            "[vary]\n\"truth.scale.vehicle_mass_kg\" = { uniform = [1.5, 0.8] }\n",
            "truth.scale.vehicle_mass_kg",
        ),
        (
            "[vary]\n\"truth.scale.vehicle_mass_kg\" = { log_uniform = [0.0, 2.0] }\n",
            "log_uniform",
        ),
        (
            "[vary]\n\"sensors.pressure_noise_std_bar\" = { normal = [0.1, -0.1] }\n",
            "std",
        ),
        (
            "[vary]\n\"truth.scale.vehicle_mas_kg\" = { uniform = [0.8, 1.5] }\n",
            "vehicle_mas_kg",
        ),
        (
            "[vary]\n\"controller.sample_time_s\" = { grid = [] }\n",
            "grid",
        ),
        (
            "[vary]\n\"controller.sample_time_s\" = { grid = [0.001, -1.0] }\n",
            "-1",
        ),
        (
            "[vary]\n\"truth.scale.vehicle_mass_kg\" = { uniform = [0.8, 1.5], grid = [1.0] }\n",
            "exactly one key",
        ),
        (
            "[vary]\n\"truth.scale.vehicle_mass_kg\" = 1.1\n",
            "expected a distribution",
        ),
        ("runs = 0\n", "runs"),
        ("runz = 10\n", "runz"),
        ("[bounds]\nomega_err_max = 0.5\n", "omega_err_max"),
        ("controller = \"open-loop\"\n", "controller"),
    ];
    for (body, needle) in cases {
        let e = Sweep::from_toml(&spec(body), "bad.toml", None).unwrap_err();
        let msg = e.to_string();
        assert!(
            e.is_input() && msg.starts_with("bad.toml: ") && msg.contains(needle),
            "{body}: {msg}"
        );
    }
    let e = Sweep::from_toml(
        "scenario = \"paper\"\nset = [\"plant.no_such_key=1\"]\n",
        "bad.toml",
        None,
    )
    .unwrap_err();
    assert!(e.is_input() && e.to_string().contains("no_such_key"), "{e}");
    let e = Sweep::from_toml("scenario = \"no-such-scenario\"\n", "bad.toml", None).unwrap_err();
    assert!(e.to_string().contains("no-such-scenario"), "{e}");
    let e = Sweep::from_toml("scenario = \"paper\"\n[vary\n", "bad.toml", None).unwrap_err();
    assert!(e.is_input() && e.to_string().contains("line 2"), "{e}");
}

#[test]
fn nested_tables_in_vary_are_dotted_keys_in_the_spec_order() {
    let s = sweep(
        r#"
[vary.truth.scale]
vehicle_mass_kg = { uniform = [0.9, 1.3] }
pump_time_constant_s = { uniform = [0.5, 1.5] }
[vary.controller]
sample_time_s = { grid = [0.001, 0.002] }
"#,
    );
    let names: Vec<&str> = s.layout().keys.iter().map(|k| k.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "truth.scale.vehicle_mass_kg",
            "truth.scale.pump_time_constant_s",
            "controller.sample_time_s"
        ]
    );
}

#[test]
fn the_built_in_sweeps_load_and_name_their_controller() {
    for (name, _) in BUILTIN_SWEEPS {
        let s = Sweep::builtin(name)
            .unwrap()
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(s.total_runs(), 2000, "{name}");
        assert_eq!(s.layout().keys.len(), 4);
        assert_eq!(s.layout().bounds.len(), 2);
        let kind = s.spec().controller.clone().unwrap();
        assert!(name.ends_with(&kind), "{name}");
        let sc = s.scenario_of(0).unwrap();
        assert_eq!(sc.controller.kind.name(), kind);
    }
}

#[test]
fn a_spec_reached_by_another_path_is_the_same_campaign() {
    let dir = tempfile::tempdir().unwrap();
    let specs = dir.path().join("specs");
    std::fs::create_dir(&specs).unwrap();
    std::fs::write(
        specs.join("light.toml"),
        "base = \"paper\"\nduration_s = 1.0\n[truth.scale]\nvehicle_mass_kg = 0.9\n",
    )
    .unwrap();
    std::fs::write(
        specs.join("box.toml"),
        "scenario = \"light.toml\"\nruns = 8\n[vary]\n\"sensors.pressure_noise_std_bar\" = { normal = [0.05, 0.1] }\n",
    )
    .unwrap();
    let a = Sweep::file(&specs.join("box.toml")).unwrap();
    let b = Sweep::file(&dir.path().join("specs/../specs/./box.toml")).unwrap();
    assert_eq!(a.centre_toml(), b.centre_toml());
    assert!(a.centre_toml().contains("vehicle_mass_kg = 0.9"));
    let out = dir.path().join("out");
    match run_sweep(&a, &opts(&out, false, Shard::WHOLE)).unwrap() {
        SweepOutcome::Complete { runs, .. } => {
            // the invalid draws name the scenario as the spec writes it
            let bad = runs.rows.iter().find(|r| r.status == RunStatus::Invalid);
            let bad = bad.expect("a negative noise draw among 8");
            assert!(bad.error.starts_with("light.toml: "), "{}", bad.error);
        }
        other => panic!("{other:?}"),
    }
    let before = read(&out, RUNS_FILE);
    match run_sweep(&b, &opts(&out, true, Shard::WHOLE)).unwrap() {
        SweepOutcome::Complete { ran, .. } => assert_eq!(ran, 0),
        other => panic!("{other:?}"),
    }
    assert_eq!(read(&out, RUNS_FILE), before);
}
