//! `hst run` and `hst compare` into their folders, end to end: a run beyond
//! the scenario's `[limits]` is refused up front (exit status 2, the key
//! named; in a campaign an `invalid` row); a folder holds exactly one
//! complete run, swapped in whole, never mixed with another; a run that
//! fails, is killed or meets a full disk leaves the folder as it was; a
//! folder with anything else in it is refused and left alone.

use crate::common::{
    assert_exit, assert_input_error, hst, hst_ok, hst_text, names, p, read, run_into, snapshot,
    spawn, stderr, write,
};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::{Duration, Instant};

/// Waits for `child` at most `secs` (then kills it and fails); its exit code
/// and stderr.
fn finish_within(mut child: Child, secs: u64) -> (Option<i32>, String) {
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(secs) {
            child.kill().unwrap();
            panic!("hst did not finish within {secs} s");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let o = child.wait_with_output().unwrap();
    (o.status.code(), stderr(&o))
}

/// `paper` with the pump at full stroke against a locked shaft: it
/// diverges at 0.06 s (Δp beyond the relief setting).
const DIVERGING: [&str; 8] = [
    "--set",
    "controller.kind=open-loop",
    "--set",
    "controller.u_p=[[0.0, 1.0]]",
    "--set",
    "controller.u_m=[[0.0, 1.0]]",
    "--set",
    "disturbance=[{kind=\"shaft-locked\",at_s=0.0}]",
];

/// `dir/run` holding a `paper` run of 1 s, and its files.
fn old_run(dir: &Path) -> (PathBuf, BTreeMap<String, Vec<u8>>) {
    let out = dir.join("run");
    run_into(&out, "paper", &["duration_s=1.0"]);
    let files = snapshot(&out);
    (out, files)
}

#[test]
fn a_run_beyond_the_limits_is_refused_up_front() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for (set, key) in [
        ("duration_s=1e9", "`duration_s` = 1000000000"),
        ("duration_s=1e5", "100000001 samples"),
        // below the controller's range: refused by the core's rule, not the limit
        (
            "controller.sample_time_s=1e-9",
            "`controller.sample_time_s` = 0.000000001: must lie within",
        ),
        (
            "integrator.substeps=1000000000",
            "`integrator.substeps` = 1000000000",
        ),
    ] {
        let started = Instant::now();
        assert_input_error(&["run", "paper", "--set", set, "--out", p(&out)], key);
        assert!(started.elapsed() < Duration::from_secs(10), "{set}");
    }
    assert_input_error(
        &["run", "paper", "--set", "duration_s=1e9", "--out", p(&out)],
        "limits.max_samples = 10000000",
    );
    assert_input_error(
        &[
            "compare",
            "paper",
            "--controllers",
            "smc-observer",
            "--set",
            "duration_s=1e9",
            "--out",
            p(&out),
        ],
        "limits.max_samples",
    );
    assert!(names(dir.path()).is_empty(), "{:?}", names(dir.path()));
    // the limit is the scenario's: a run of 60001 samples within it or not
    let fine = |limit: &str| {
        [
            "run".to_string(),
            "paper".into(),
            "--set".into(),
            "duration_s=0.6".into(),
            "--set".into(),
            "controller.sample_time_s=1e-5".into(),
            "--set".into(),
            format!("limits.max_samples={limit}"),
            "--out".into(),
            p(&out).into(),
        ]
    };
    assert_input_error(
        &fine("60000"),
        "60001 samples, more than limits.max_samples = 60000",
    );
    assert!(hst_text(&fine("60001")).contains("in 60001 samples"));
}

/// Four runs; (4 s, 0.5 ms) is 8001 samples: beyond the campaign's limit,
/// the others within.
const LIMITED_CAMPAIGN: &str = "scenario = \"paper\"\nset = [\"limits.max_samples=5000\"]\n\
    [vary]\nduration_s = { grid = [1.0, 4.0] }\n\
    \"controller.sample_time_s\" = { grid = [0.001, 0.0005] }\n";

/// One grid value far beyond the limit.
const FAR_BEYOND_THE_LIMIT: &str =
    "scenario = \"paper\"\n[vary]\nduration_s = { grid = [1.0, 1e9] }\n";

#[test]
fn a_campaign_run_beyond_the_limits_is_an_invalid_row() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write(dir.path(), "limits.toml", LIMITED_CAMPAIGN);
    let out = dir.path().join("sweep");
    let (code, e) = finish_within(spawn(&["sweep", p(&spec), "--out", p(&out)]), 120);
    assert_eq!(code, Some(0), "{e}");
    let runs = read(&out.join("runs.csv"));
    let rows: Vec<&str> = runs.lines().skip(1).collect();
    assert_eq!(rows.len(), 4, "{runs}");
    assert_eq!(
        rows.iter().filter(|r| r.contains(",ok,")).count(),
        3,
        "{runs}"
    );
    let invalid = rows[3];
    assert!(
        invalid.starts_with("3,")
            && invalid.contains(",invalid,")
            && invalid.contains("`duration_s` = 4")
            && invalid.contains("8001 samples")
            && invalid.contains("limits.max_samples = 5000"),
        "{invalid}"
    );

    // one grid value far beyond the limit: never a campaign that stalls
    let spec = write(dir.path(), "long.toml", FAR_BEYOND_THE_LIMIT);
    let out = dir.path().join("long");
    let (code, e) = finish_within(spawn(&["sweep", p(&spec), "--out", p(&out)]), 120);
    match code {
        Some(2) => assert!(
            e.contains("duration_s") && e.contains("limits.max_samples"),
            "{e}"
        ),
        Some(0) => {
            let runs = read(&out.join("runs.csv"));
            assert!(runs.contains(",invalid,") && runs.contains("limits.max_samples"));
        }
        other => panic!("exit {other:?}: {e}"),
    }
}

#[test]
fn a_run_replaces_its_folder_whole() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    run_into(&out, "paper-leak", &[]);
    assert!(out.join("fig9_extra_leakage.svg").exists());
    run_into(&out, "paper", &[]);
    let fresh = dir.path().join("fresh");
    run_into(&fresh, "paper", &[]);
    let got = snapshot(&out);
    assert!(!got.contains_key("fig9_extra_leakage.png"), "stale Fig. 9");
    assert!(got == snapshot(&fresh), "not the files of `hst run paper`");
    assert_eq!(names(dir.path()), ["fresh", "run"], "leftovers beside it");
    // the same for a comparison
    let cmp = dir.path().join("cmp");
    let args = |scenario: &'static str| {
        [
            "compare",
            scenario,
            "--controllers",
            "smc-observer",
            "--set",
            "duration_s=1.0",
            "--out",
        ]
    };
    let mut a = args("paper-leak").to_vec();
    a.push(p(&cmp));
    hst_ok(&a);
    let mut a = args("nominal").to_vec();
    a.push(p(&cmp));
    hst_ok(&a);
    let files = names(&cmp);
    assert!(
        files.contains(&"overlay_nominal.svg".to_string()),
        "{files:?}"
    );
    assert!(
        !files.contains(&"overlay_paper-leak.svg".to_string()),
        "{files:?}"
    );
}

/// A run that diverges, and one that cannot write: a file size limit makes
/// every write beyond it fail (EFBIG) as a full disk would, and the trace
/// of `paper` (3 MB) does not fit in 1000 blocks.
#[cfg(unix)]
#[test]
fn a_run_that_fails_or_cannot_write_leaves_the_folder_as_it_was() {
    let dir = tempfile::tempdir().unwrap();
    let (out, before) = old_run(dir.path());
    let mut args = vec!["run", "paper", "--out", p(&out)];
    args.extend(DIVERGING);
    assert_exit(&hst(&args), 1, "diverged at t = ");
    assert!(snapshot(&out) == before, "the old run was changed");

    let limited = |out: &Path| {
        Command::new("sh")
            .arg("-c")
            .arg(format!(
                "trap '' XFSZ; ulimit -f 1000; exec '{}' run paper --out '{}'",
                env!("CARGO_BIN_EXE_hst"),
                p(out)
            ))
            .output()
            .unwrap()
    };
    assert_exit(&limited(&out), 1, "trace.csv");
    assert!(snapshot(&out) == before, "the old run was changed");
    let new = dir.path().join("new");
    let o = limited(&new);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(!new.exists(), "a folder with part of a run");
    assert_eq!(names(dir.path()), ["run"], "leftovers beside it");
}

#[test]
fn a_folder_with_other_files_is_refused_and_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("mine");
    std::fs::create_dir(&out).unwrap();
    write(&out, "trace.csv", "t_s\n0\n");
    write(&out, "thesis.tex", "\\chapter{Results}\n");
    let before = snapshot(&out);
    assert_input_error(&["run", "paper", "--out", p(&out)], "thesis.tex");
    assert_input_error(
        &["compare", "paper", "--controllers", "smc", "--out", p(&out)],
        "`trace.csv`, which hst compare does not write",
    );
    assert!(snapshot(&out) == before);
    assert_eq!(names(dir.path()), ["mine"]);
}

#[test]
fn concurrent_runs_into_one_folder_never_mix() {
    let dir = tempfile::tempdir().unwrap();
    let run = |seed: &str, out: &Path| {
        spawn(&[
            "run",
            "paper",
            "--set",
            "duration_s=2.0",
            "--set",
            seed,
            "--out",
            p(out),
        ])
    };
    let refs: Vec<_> = ["sensors.seed=1", "sensors.seed=2"]
        .iter()
        .enumerate()
        .map(|(i, seed)| {
            let out = dir.path().join(format!("ref{i}"));
            assert_eq!(finish_within(run(seed, &out), 60).0, Some(0));
            snapshot(&out)
        })
        .collect();
    let out = dir.path().join("shared");
    for _ in 0..3 {
        let children = [run("sensors.seed=1", &out), run("sensors.seed=2", &out)];
        for child in children {
            let (code, e) = finish_within(child, 60);
            assert_eq!(code, Some(0), "{e}");
        }
        let got = snapshot(&out);
        assert!(got == refs[0] || got == refs[1], "mixed: {:?}", got.keys());
    }
    assert_eq!(names(dir.path()), ["ref0", "ref1", "shared"]);
}

#[test]
fn a_killed_run_leaves_the_folder_whole_and_the_next_run_clears_up() {
    let dir = tempfile::tempdir().unwrap();
    let (out, before) = old_run(dir.path());
    let mut child = spawn(&["run", "paper", "--set", "duration_s=300", "--out", p(&out)]);
    // kill it while it writes its temporary folder
    let start = Instant::now();
    while !names(dir.path()).iter().any(|n| n.starts_with(".run.tmp-")) {
        assert!(child.try_wait().unwrap().is_none(), "ended too soon");
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no temporary folder"
        );
        std::thread::sleep(Duration::from_millis(1));
    }
    std::thread::sleep(Duration::from_millis(50));
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let after = snapshot(&out);
    let complete = after.len() == 12
        && String::from_utf8_lossy(&after["scenario.toml"]).contains("duration_s = 300.0");
    assert!(after == before || complete, "{:?}", after.keys());
    run_into(&out, "paper", &["duration_s=1.0"]);
    assert!(snapshot(&out) == before);
    assert_eq!(names(dir.path()), ["run"], "the leftover is removed");
}
