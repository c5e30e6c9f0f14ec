//! Campaigns (`hst_campaign::sweep`): runs independent of the thread count, grids
//! and draws combined in the documented order, failed runs as rows, resume
//! after an interruption, shards merged into the unsharded campaign, and
//! bad specs as errors naming the key.

use hst_campaign::sweep::{
    merge_shards, metric_values, read_campaign, run_sweep, Remedy, RowSource, RunRow, RunStatus,
    Shard, Sweep, SweepError, SweepOptions, SweepOutcome, BUILTIN_SWEEPS, CAMPAIGN_FILE, RUNS_FILE,
    SCENARIO_FILE, SPEC_FILE, SUMMARY_FILE,
};
use hst_sim::metrics::MetricsAccumulator;
use hst_sim::runner::run_with;
use hst_testkit::common::write_file;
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
        figures: None,
    }
}

/// The rows of the finished campaign in `dir`.
fn rows(dir: &Path) -> Vec<RunRow> {
    let (_, runs, _) = read_campaign(dir).unwrap();
    let mut rows = Vec::new();
    runs.for_each_row(&mut |r| {
        rows.push(r.clone());
        Ok(())
    })
    .unwrap();
    assert_eq!(rows.len() as u64, runs.rows());
    rows
}

fn complete(outcome: SweepOutcome) {
    assert!(
        matches!(outcome, SweepOutcome::Complete { .. }),
        "not complete: {outcome:?}"
    );
}

fn run_in(s: &Sweep, out: &Path, threads: usize) -> Vec<RunRow> {
    complete(
        pool(threads)
            .install(|| run_sweep(s, &opts(out, false, Shard::WHOLE)))
            .unwrap(),
    );
    rows(out)
}

/// [`MIXED`], and a temporary folder with the campaign run whole into its
/// folder `name` (on two threads): the folder and that path.
fn mixed_run_into(name: &str) -> (Sweep, tempfile::TempDir, PathBuf) {
    let s = sweep(MIXED);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join(name);
    run_in(&s, &out, 2);
    (s, dir, out)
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
    assert_eq!(ra.len(), 12);
    assert!(ra.iter().all(|r| r.status == RunStatus::Ok), "{ra:?}");
    // every run has its own noise
    let mut seeds: Vec<u64> = ra.iter().map(|r| r.seed).collect();
    seeds.sort();
    seeds.dedup();
    assert_eq!(seeds.len(), 12);
    let csv = String::from_utf8(read(&a, RUNS_FILE)).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with(
        "index,seed,truth.scale.vehicle_mass_kg,truth.scale.pump_time_constant_s,sensors.pressure_noise_std_bar,controller.sample_time_s,status,omega_err_max_rad_s,"
    ), "{header}");
    assert!(
        header.ends_with(",arrival_delay_s,engine_speed_min_rpm,stalled,dp_peak_bar,cycle_time_s,vehicle_speed_max_km_h,vehicle_jerk_rms_m_s3,engine_energy_kj,hold_creep_m,error,checksum"),
        "{header}"
    );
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
    let mut acc = MetricsAccumulator::for_scenario(&sc);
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
    let status: Vec<RunStatus> = runs.iter().map(|r| r.status).collect();
    assert_eq!(status, [RunStatus::Ok, RunStatus::Diverged, RunStatus::Ok]);
    let failed = &runs[1];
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
    let (s, dir, reference) = mixed_run_into("reference");

    // Cancelled (as by Ctrl-C) after some runs, then a partial line as a kill leaves it.
    let b = dir.path().join("cancelled");
    let cancel = AtomicBool::new(false);
    let progress = |p: hst_campaign::sweep::SweepProgress| {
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
        figures: None,
    };
    match pool(2).install(|| run_sweep(&s, &o)).unwrap() {
        SweepOutcome::Interrupted {
            done: Some(done),
            total,
        } => {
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
    // and the temporary files of a sort and of a summary it was writing
    for stale in [".runs.csv.sort-99999-0", ".summary.json.tmp-99999"] {
        std::fs::write(c.join(stale), "stale").unwrap();
    }
    match run_sweep(&s, &opts(&c, true, Shard::WHOLE)).unwrap() {
        SweepOutcome::Complete { ran, .. } => assert_eq!(ran, 9),
        other => panic!("{other:?}"),
    }
    assert_same_campaign(&reference, &c);
    let names = |d: &Path| {
        let mut v: Vec<_> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        v.sort();
        v
    };
    assert_eq!(names(&c), names(&reference));

    // Resuming a finished campaign runs nothing and changes nothing.
    resume_runs_nothing(&s, &c);
    assert_same_campaign(&reference, &c);
}

/// Resumes the campaign in `dir`, which must have nothing left to run.
fn resume_runs_nothing(s: &Sweep, dir: &Path) {
    match run_sweep(s, &opts(dir, true, Shard::WHOLE)).unwrap() {
        SweepOutcome::Complete { ran, .. } => assert_eq!(ran, 0),
        other => panic!("{other:?}"),
    }
}

#[test]
fn resume_refuses_another_spec_or_shard() {
    let (s, dir, out) = mixed_run_into("c");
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
    let (s, dir, whole) = mixed_run_into("whole");
    let shard_dirs: Vec<PathBuf> = (1..=3)
        .map(|k| {
            let d = dir.path().join(format!("shard{k}"));
            let shard = Shard { index: k, count: 3 };
            complete(run_sweep(&s, &opts(&d, false, shard)).unwrap());
            let runs = rows(&d);
            assert_eq!(runs.len(), 4);
            assert!(runs.iter().all(|r| shard.contains(r.index)));
            d
        })
        .collect();
    // the error of merging `shards` into `dir/name`
    let refusal = |name: &str, shards: &[PathBuf]| {
        merge_shards(&dir.path().join(name), shards, None).unwrap_err()
    };
    // the first two shards, then `third`
    let with_third = |third: PathBuf| [shard_dirs[0].clone(), shard_dirs[1].clone(), third];
    // every shard is needed, once
    let e = refusal("m1", &shard_dirs[..2]);
    assert!(e.is_input() && e.to_string().contains("3/3"), "{e}");
    let e = refusal("m2", &with_third(shard_dirs[0].clone()));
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
    let e = refusal("m3", &with_third(cut));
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
    let e = refusal("m4", &with_third(foreign));
    assert!(
        e.is_input() && e.to_string().contains("same campaign"),
        "{e}"
    );

    let merged = dir.path().join("merged");
    let reversed: Vec<PathBuf> = shard_dirs.iter().rev().cloned().collect();
    merge_shards(&merged, &reversed, None).unwrap();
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
        SweepOutcome::Complete { .. } => {
            // the invalid draws name the scenario as the spec writes it
            let rows = rows(&out);
            let bad = rows.iter().find(|r| r.status == RunStatus::Invalid);
            let bad = bad.expect("a negative noise draw among 8");
            assert!(bad.error.starts_with("light.toml: "), "{}", bad.error);
        }
        other => panic!("{other:?}"),
    }
    let before = read(&out, RUNS_FILE);
    resume_runs_nothing(&b, &out);
    assert_eq!(read(&out, RUNS_FILE), before);
}

/// FNV-1a, 64 bit, as `docs/campaigns.md` defines the checksum of a row.
fn fnv1a64(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// `dir/runs.csv` with field `field` of the row of run `index` set to
/// `value`; with `resign`, its checksum recomputed as documented (an edit
/// that knows the checksum), else left as it was.
fn edit_row(dir: &Path, index: u64, field: usize, value: &str, resign: bool) {
    let campaign: serde_json::Value = serde_json::from_slice(&read(dir, CAMPAIGN_FILE)).unwrap();
    let key = format!(
        "{},{}\n",
        campaign["spec_fnv1a64"].as_str().unwrap(),
        campaign["scenario_fnv1a64"].as_str().unwrap()
    );
    let text = String::from_utf8(read(dir, RUNS_FILE)).unwrap();
    let lines: Vec<String> = text
        .lines()
        .map(|line| {
            if !line.starts_with(&format!("{index},")) {
                return line.to_string();
            }
            let (body, sum) = line.rsplit_once(',').unwrap();
            let mut fields: Vec<&str> = body.split(',').collect();
            assert_ne!(fields[field], value, "not an edit");
            fields[field] = value;
            let body = fields.join(",");
            let sum = if resign {
                fnv1a64(format!("{key}{body}").as_bytes())
            } else {
                sum.to_string()
            };
            format!("{body},{sum}")
        })
        .collect();
    std::fs::write(dir.join(RUNS_FILE), lines.join("\n") + "\n").unwrap();
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
}

/// A finished campaign and its two shards.
fn campaign_and_shards(s: &Sweep, dir: &Path) -> (PathBuf, [PathBuf; 2]) {
    let whole = dir.join("whole");
    run_in(s, &whole, 2);
    let shards = [1, 2].map(|k| {
        let d = dir.join(format!("shard{k}"));
        complete(run_sweep(s, &opts(&d, false, Shard { index: k, count: 2 })).unwrap());
        d
    });
    (whole, shards)
}

fn assert_corrupt(e: SweepError, file: &Path, line: u64, needle: &str) {
    match &e {
        SweepError::Corrupt {
            path,
            line: l,
            message,
        } => assert!(
            Path::new(path) == file && *l == line && message.contains(needle),
            "{e}"
        ),
        _ => panic!("{e}"),
    }
}

#[test]
fn an_edited_row_is_refused_on_resume_and_on_merge() {
    let s = sweep(MIXED);
    let dir = tempfile::tempdir().unwrap();
    let (whole, shards) = campaign_and_shards(&s, dir.path());
    // run 3: line 5 of the campaign's runs.csv, line 3 of shard 2's
    let metric = 3 + s.layout().keys.len();
    let status = 2 + s.layout().keys.len();
    let edits: [(&str, usize, &str, bool, &str); 6] = [
        ("seed", 1, "12345", false, "does not match its checksum"),
        (
            "varied value",
            2,
            "1.25",
            false,
            "does not match its checksum",
        ),
        (
            "metric",
            metric,
            "0.001",
            false,
            "does not match its checksum",
        ),
        (
            "status",
            status,
            "failed",
            false,
            "does not match its checksum",
        ),
        // with a checksum that fits: what the plan recomputes
        (
            "seed",
            1,
            "12345",
            true,
            "the seed is 12345, but the campaign's plan gives",
        ),
        (
            "varied value",
            2,
            "1.25",
            true,
            "`truth.scale.vehicle_mass_kg` is 1.25, but the campaign's plan gives",
        ),
    ];
    for (n, (what, field, value, resign, needle)) in edits.into_iter().enumerate() {
        let c = dir.path().join(format!("edit{n}"));
        copy_dir(&whole, &c);
        edit_row(&c, 3, field, value, resign);
        let before = read(&c, RUNS_FILE);
        let e = run_sweep(&s, &opts(&c, true, Shard::WHOLE)).unwrap_err();
        assert_corrupt(e, &c.join(RUNS_FILE), 5, needle);
        assert_eq!(
            read(&c, RUNS_FILE),
            before,
            "{what}: the folder was changed"
        );

        let bad = dir.path().join(format!("shard-edit{n}"));
        copy_dir(&shards[1], &bad);
        edit_row(&bad, 3, field, value, resign);
        let out = dir.path().join(format!("merged{n}"));
        let e = merge_shards(&out, &[shards[0].clone(), bad.clone()], None).unwrap_err();
        assert_corrupt(e, &bad.join(RUNS_FILE), 3, needle);
        assert!(
            !out.exists(),
            "{what}: a merge that failed left {}",
            out.display()
        );
    }
    // a row of another campaign (another seed, the same layout) is refused
    let other = sweep(&MIXED.replace("seed = 11", "seed = 12"));
    let foreign = dir.path().join("foreign");
    run_in(&other, &foreign, 2);
    let c = dir.path().join("transplanted");
    copy_dir(&whole, &c);
    std::fs::write(c.join(RUNS_FILE), read(&foreign, RUNS_FILE)).unwrap();
    let e = run_sweep(&s, &opts(&c, true, Shard::WHOLE)).unwrap_err();
    assert_corrupt(e, &c.join(RUNS_FILE), 2, "from another campaign?");
}

#[test]
fn a_seed_given_by_set_is_checked_on_its_scenario() {
    // `set` gives sensors.seed: every run has that seed, but a run whose
    // drawn scenario is invalid keeps the derived one
    let s = Sweep::from_toml(
        "scenario = \"paper\"\nruns = 12\nset = [\"duration_s=1.0\", \"sensors.seed=5\"]\n[vary]\n\"sensors.pressure_noise_std_bar\" = { normal = [0.05, 0.1] }\n",
        "seeded",
        None,
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c");
    let rows = run_in(&s, &out, 2);
    let invalid = rows.iter().find(|r| r.status == RunStatus::Invalid);
    let ok = rows.iter().find(|r| r.status == RunStatus::Ok).unwrap();
    assert!(
        invalid.is_some_and(|r| r.seed != 5) && ok.seed == 5,
        "{rows:?}"
    );
    let before = read(&out, RUNS_FILE);
    resume_runs_nothing(&s, &out);
    assert_eq!(read(&out, RUNS_FILE), before);
    edit_row(&out, ok.index, 1, "6", true);
    let e = run_sweep(&s, &opts(&out, true, Shard::WHOLE)).unwrap_err();
    assert!(
        e.to_string()
            .contains("the seed is 6, but the campaign's plan gives 5"),
        "{e}"
    );
}

/// Holds `dir` as another process would (the lock hst takes).
fn hold(dir: &Path) -> std::fs::File {
    let f = std::fs::File::open(dir).unwrap();
    f.try_lock().unwrap();
    f
}

#[test]
fn a_folder_in_use_is_refused() {
    let s = sweep(MIXED);
    let dir = tempfile::tempdir().unwrap();
    let (whole, shards) = campaign_and_shards(&s, dir.path());
    let held = hold(&whole);
    let before = read(&whole, RUNS_FILE);
    let e = run_sweep(&s, &opts(&whole, true, Shard::WHOLE)).unwrap_err();
    assert!(
        e.is_input() && e.to_string().contains("is in use by another hst process"),
        "{e}"
    );
    assert_eq!(read(&whole, RUNS_FILE), before);
    drop(held);
    complete(run_sweep(&s, &opts(&whole, true, Shard::WHOLE)).unwrap());
    // merge reads its shards held shared: not while one is in use
    let held = hold(&shards[1]);
    let out = dir.path().join("merged");
    let e = merge_shards(&out, &shards, None).unwrap_err();
    assert!(
        e.is_input() && e.to_string().contains("is in use by another hst process"),
        "{e}"
    );
    assert!(!out.exists());
    drop(held);
    merge_shards(&out, &shards, None).unwrap();
    assert_same_campaign(&whole, &out);
}

type BoxError = Box<dyn std::error::Error + Send + Sync>;

#[test]
fn a_merge_appears_in_whole_or_not_at_all() {
    let s = sweep(MIXED);
    let dir = tempfile::tempdir().unwrap();
    let (whole, shards) = campaign_and_shards(&s, dir.path());
    let out = dir.path().join("all").join("merged");
    let names = |d: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    // While the figures are drawn (the last step but summary.json), the
    // folder is a temporary one beside `out`, and `out` is not there.
    let seen = std::sync::Mutex::new(Vec::new());
    let draw = |tmp: &Path, _: &dyn RowSource, _: &hst_campaign::sweep::Summary| {
        assert!(!out.exists());
        assert_eq!(tmp.parent(), out.parent());
        *seen.lock().unwrap() = names(tmp);
        Err::<(), BoxError>("no figures today".into())
    };
    let e = merge_shards(&out, &shards, Some(&draw)).unwrap_err();
    assert!(
        matches!(&e, SweepError::Figures { dir, .. } if Path::new(dir) == out)
            && e.to_string().contains("no figures today"),
        "{e}"
    );
    assert_eq!(
        *seen.lock().unwrap(),
        [CAMPAIGN_FILE, RUNS_FILE, SCENARIO_FILE, SPEC_FILE]
    );
    assert!(!out.exists());
    assert!(
        names(out.parent().unwrap()).is_empty(),
        "a temporary folder is left"
    );
    // an empty folder is taken; one that is not is refused, and left as it was
    std::fs::create_dir_all(&out).unwrap();
    let draw = |tmp: &Path, _: &dyn RowSource, _: &hst_campaign::sweep::Summary| {
        std::fs::write(tmp.join("figure.svg"), "<svg/>")?;
        Ok::<(), BoxError>(())
    };
    merge_shards(&out, &shards, Some(&draw)).unwrap();
    assert_same_campaign(&whole, &out);
    assert!(out.join("figure.svg").exists());
    let taken = dir.path().join("taken");
    std::fs::create_dir(&taken).unwrap();
    std::fs::write(taken.join("notes.txt"), "mine").unwrap();
    let e = merge_shards(&taken, &shards, None).unwrap_err();
    assert!(
        e.is_input() && e.to_string().contains("is not empty"),
        "{e}"
    );
    assert_eq!(names(&taken), ["notes.txt"]);
}

#[test]
fn summary_json_is_written_after_the_figures_and_a_stop_there_resumes() {
    let (s, dir, reference) = mixed_run_into("reference");
    let out = dir.path().join("c");
    let cancel = AtomicBool::new(false);
    // Ctrl-C while the figures are drawn: they stop at their next row.
    let draw = |d: &Path, rows: &dyn RowSource, _: &hst_campaign::sweep::Summary| {
        assert!(!d.join(SUMMARY_FILE).exists());
        cancel.store(true, Ordering::SeqCst);
        rows.for_each_row(&mut |_| Ok(()))?;
        Ok::<(), BoxError>(())
    };
    let o = SweepOptions {
        cancel: Some(&cancel),
        figures: Some(&draw),
        ..opts(&out, false, Shard::WHOLE)
    };
    assert_eq!(
        pool(2).install(|| run_sweep(&s, &o)).unwrap(),
        SweepOutcome::Interrupted {
            done: Some(12),
            total: 12
        }
    );
    assert!(!out.join(SUMMARY_FILE).exists());
    resume_runs_nothing(&s, &out);
    assert_same_campaign(&reference, &out);
}

#[test]
fn shards_of_a_scenario_file_with_an_integer_key_merge() {
    // merge checks the rows on the folder's scenario.toml, not on the
    // spec's scenario file (which the shard folders do not hold)
    let dir = tempfile::tempdir().unwrap();
    let light = "base = \"paper\"\nduration_s = 1.0\n[truth.scale]\nvehicle_mass_kg = 0.9\n";
    write_file(dir.path(), "light.toml", light);
    let spec = "scenario = \"light.toml\"\ncontroller = \"pi-scheduled\"\nruns = 6\n[vary]\n\
                \"sensors.encoder_counts_per_rev\" = { uniform = [1000, 5000] }\n";
    let s = Sweep::file(&write_file(dir.path(), "box.toml", spec)).unwrap();
    let (whole, shards) = campaign_and_shards(&s, dir.path());
    std::fs::remove_file(dir.path().join("light.toml")).unwrap();
    let out = dir.path().join("merged");
    merge_shards(&out, &shards, None).unwrap();
    assert_same_campaign(&whole, &out);
}
