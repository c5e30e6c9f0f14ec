//! `hst sweep` and `hst merge` end to end: a campaign killed mid-way and
//! resumed equals an uninterrupted one, Ctrl-C stops cleanly, shards merge
//! into the unsharded campaign, bad input is exit status 2.

use crate::common::{
    assert_exit, assert_input_error, hst, hst_ok, hst_text, p, snapshot, spawn, stderr, write,
};
use hst_scenario::ControllerKind;
use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::{Duration, Instant};

/// What the campaigns here vary, and their bound: two draws on each of two
/// sample times.
const VARY: &str = r#"
[vary]
"truth.scale.vehicle_mass_kg" = { uniform = [0.9, 1.3] }
"truth.scale.pump_time_constant_s" = { log_uniform = [0.5, 2.0] }
"controller.sample_time_s" = { grid = [0.001, 0.002] }
[bounds]
omega_err_max_rad_s = 0.5
"#;

/// A campaign of `2 × runs` runs of 2 s of `paper` ([`VARY`]).
fn campaign(runs: u64) -> String {
    format!("scenario = \"paper\"\nset = [\"duration_s=2.0\"]\nruns = {runs}\nseed = 5\n{VARY}")
}

/// 600 runs of 2 s (about 0.3 s on two cores in release).
fn long() -> String {
    campaign(300)
}

fn write_spec(dir: &Path, text: &str) -> PathBuf {
    write(dir, "spec.toml", text)
}

/// Waits until `runs.csv` holds at least `lines` lines.
fn wait_for_lines(child: &mut Child, runs_csv: &Path, lines: usize) {
    let start = Instant::now();
    loop {
        let n = std::fs::read(runs_csv)
            .map(|b| b.iter().filter(|&&c| c == b'\n').count())
            .unwrap_or(0);
        if n >= lines {
            return;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!("hst ended ({status}) before writing {lines} lines");
        }
        assert!(start.elapsed() < Duration::from_secs(120), "no progress");
        std::thread::sleep(Duration::from_millis(1));
    }
}

fn indices(runs_csv: &[u8]) -> Vec<u64> {
    String::from_utf8_lossy(runs_csv)
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect()
}

fn uninterrupted(spec: &Path, out: &Path) {
    hst_ok(&["sweep", p(spec), "--out", p(out)]);
}

/// The campaign [`long`] written to `dir`, started into `dir/name` on two
/// threads and under way (20 lines in `runs.csv`): its spec, its folder and
/// the running `hst`.
fn long_campaign_under_way(dir: &Path, name: &str) -> (PathBuf, PathBuf, Child) {
    let spec = write_spec(dir, &long());
    let out = dir.join(name);
    let mut child = spawn(&["sweep", p(&spec), "--out", p(&out), "--threads", "2"]);
    wait_for_lines(&mut child, &out.join("runs.csv"), 20);
    (spec, out, child)
}

#[test]
fn a_killed_campaign_resumes_to_the_uninterrupted_one() {
    let dir = tempfile::tempdir().unwrap();
    let (spec, killed, mut child) = long_campaign_under_way(dir.path(), "killed");
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let partial = std::fs::read(killed.join("runs.csv")).unwrap();
    let done = indices(&partial[..partial.iter().rposition(|&c| c == b'\n').unwrap() + 1]);
    assert!(
        done.len() >= 19 && done.len() < 600,
        "the campaign finished before it was killed"
    );
    assert!(!killed.join("summary.json").exists());

    // the folder is not taken over without --resume
    assert_input_error(&["sweep", p(&spec), "--out", p(&killed)], "--resume");

    hst_ok(&["sweep", p(&spec), "--out", p(&killed), "--resume"]);
    let resumed = std::fs::read(killed.join("runs.csv")).unwrap();
    assert_eq!(indices(&resumed), (0..600).collect::<Vec<u64>>());
    // every complete line written before the kill is kept, as it was
    let complete = &partial[..partial.iter().rposition(|&c| c == b'\n').unwrap() + 1];
    let text = String::from_utf8_lossy(&resumed).into_owned();
    for line in String::from_utf8_lossy(complete).lines().skip(1) {
        assert!(text.lines().any(|l| l == line), "lost: {line}");
    }

    let reference = dir.path().join("reference");
    uninterrupted(&spec, &reference);
    for file in [
        "runs.csv",
        "summary.json",
        "campaign.json",
        "scenario.toml",
        "spec.toml",
    ] {
        assert!(
            std::fs::read(killed.join(file)).unwrap()
                == std::fs::read(reference.join(file)).unwrap(),
            "{file} differs"
        );
    }
}

/// Sends SIGINT (Ctrl-C) to `child` and waits for it to end.
#[cfg(unix)]
fn ctrl_c(child: Child) -> std::process::Output {
    let sent = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    child.wait_with_output().unwrap()
}

#[cfg(unix)]
#[test]
fn ctrl_c_writes_the_runs_in_progress_and_resume_finishes() {
    let dir = tempfile::tempdir().unwrap();
    let (spec, out, child) = long_campaign_under_way(dir.path(), "interrupted");
    assert_exit(&ctrl_c(child), 130, "--resume");
    let text = std::fs::read(out.join("runs.csv")).unwrap();
    assert!(
        text.ends_with(b"\n"),
        "a stop by Ctrl-C leaves complete lines only"
    );
    assert!(indices(&text).len() < 600);

    hst_ok(&["sweep", p(&spec), "--out", p(&out), "--resume"]);
    let reference = dir.path().join("reference");
    uninterrupted(&spec, &reference);
    assert!(
        std::fs::read(out.join("runs.csv")).unwrap()
            == std::fs::read(reference.join("runs.csv")).unwrap()
    );
}

#[test]
fn shards_merge_into_the_unsharded_campaign_with_its_figures() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(
        dir.path(),
        r#"
scenario = "paper"
controller = "pi-scheduled"
set = ["duration_s=1.0"]
runs = 10
[vary]
"truth.scale.vehicle_mass_kg" = { uniform = [0.9, 1.3] }
"sensors.encoder_counts_per_rev" = { grid = [1024, 4096] }
[bounds]
dp_err_max_bar = 5.0
"#,
    );
    let whole = dir.path().join("whole");
    uninterrupted(&spec, &whole);
    let mut shards = Vec::new();
    for k in ["1/2", "2/2"] {
        let out = dir.path().join(format!("shard{}", &k[..1]));
        hst_ok(&[
            "sweep",
            p(&spec),
            "--out",
            p(&out),
            "--shard",
            k,
            "--threads",
            "1",
        ]);
        assert!(!out.join("sweep_histograms.png").exists());
        shards.push(out);
    }
    let merged = dir.path().join("merged");
    hst_ok(&["merge", "--out", p(&merged), p(&shards[1]), p(&shards[0])]);
    let (a, b) = (snapshot(&whole), snapshot(&merged));
    let names: Vec<&str> = a.keys().map(String::as_str).collect();
    assert_eq!(
        names,
        [
            "campaign.json",
            "runs.csv",
            "scenario.toml",
            "spec.toml",
            "summary.json",
            "sweep_histograms.png",
            "sweep_histograms.svg",
            "sweep_worst_dp_err_max_bar.png",
            "sweep_worst_dp_err_max_bar.svg",
            "sweep_worst_omega_err_max_rad_s.png",
            "sweep_worst_omega_err_max_rad_s.svg",
        ]
    );
    assert!(a == b, "the merged folder differs from the unsharded one");
    // one shard alone is not the campaign
    assert_input_error(
        &["merge", "--out", p(&dir.path().join("m2")), p(&shards[0])],
        "2/2",
    );
}

#[test]
fn bad_input_is_exit_status_2() {
    let dir = tempfile::tempdir().unwrap();
    // a range the wrong way round
    let bounds = "{ uniform = [1.5, 0.8] }";
    let text =
        format!("scenario = \"paper\"\n[vary]\n\"truth.scale.vehicle_mass_kg\" = {bounds}\n");
    let spec = write_spec(dir.path(), &text);
    let o = hst(&["sweep", p(&spec), "--out", p(&dir.path().join("x"))]);
    let e = assert_exit(&o, 2, "spec.toml");
    assert!(e.contains("truth.scale.vehicle_mass_kg"), "{e}");
    assert!(!e.contains("panicked"), "{e}");
    for args in [
        vec!["sweep", "no-such-sweep"],
        vec!["sweep", "paper-box-smc", "--shard", "3/2"],
        vec!["sweep", "paper-box-smc", "--threads", "0"],
        vec!["sweep", "paper-box-smc", "--show-run", "2000"],
        vec!["sweep"],
    ] {
        let o = hst(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    }
    let taken = dir.path().join("taken");
    std::fs::create_dir(&taken).unwrap();
    std::fs::write(taken.join("notes.txt"), "mine").unwrap();
    let o = hst(&["sweep", "paper-box-smc", "--out", p(&taken)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(taken.join("notes.txt")).unwrap(),
        "mine"
    );
}

#[test]
fn list_and_show_run() {
    let out = hst_text(&["sweep", "--list"]);
    for kind in ControllerKind::CLOSED_LOOP.map(ControllerKind::name) {
        assert!(out.contains(&format!("paper-box-{kind} ")), "{out}");
    }
    let toml = hst_text(&["sweep", "paper-box-super-twisting", "--show-run", "17"]);
    assert!(toml.contains("kind = \"super-twisting\""), "{toml}");
    let dir = tempfile::tempdir().unwrap();
    hst_ok(&["show", p(&write(dir.path(), "run17.toml", &toml))]);
}

/// 20 runs of 2 s.
fn small() -> String {
    campaign(10)
}

#[test]
fn more_threads_than_cores_are_capped_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), &small());
    let cores = std::thread::available_parallelism().unwrap().get();
    let o = hst(&[
        "sweep",
        p(&spec),
        "--out",
        p(&dir.path().join("c")),
        "--threads",
        "100000",
    ]);
    assert_exit(
        &o,
        0,
        &format!("--threads 100000: more than the {cores} cores here; using {cores}"),
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains(&format!(", {cores} threads, in ")), "{out}");
}

#[cfg(unix)]
#[test]
fn a_folder_in_use_is_refused_with_exit_status_2() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), &small());
    let (c, s1, s2) = (
        dir.path().join("c"),
        dir.path().join("s1"),
        dir.path().join("s2"),
    );
    uninterrupted(&spec, &c);
    for (k, out) in [("1/2", &s1), ("2/2", &s2)] {
        hst_ok(&["sweep", p(&spec), "--shard", k, "--out", p(out)]);
    }
    // held as a running hst holds it
    let held = std::fs::File::open(&c).unwrap();
    held.try_lock().unwrap();
    let before = std::fs::read(c.join("runs.csv")).unwrap();
    assert_input_error(
        &["sweep", p(&spec), "--out", p(&c), "--resume"],
        &format!("{}: is in use by another hst process", c.display()),
    );
    assert_eq!(std::fs::read(c.join("runs.csv")).unwrap(), before);
    drop(held);
    let held = std::fs::File::open(&s2).unwrap();
    held.try_lock().unwrap();
    let merged = dir.path().join("m");
    assert_input_error(&["merge", "--out", p(&merged), p(&s1), p(&s2)], "is in use");
    assert!(!merged.exists());
}

/// The peak resident memory of a running process, in kB (Linux).
#[cfg(target_os = "linux")]
fn peak_rss_kb(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let line = status.lines().find(|l| l.starts_with("VmHWM:")).unwrap();
    line.split_whitespace().nth(1).unwrap().parse().unwrap()
}

#[cfg(target_os = "linux")]
#[test]
fn a_billion_runs_start_within_a_second_and_stop_on_ctrl_c() {
    let dir = tempfile::tempdir().unwrap();
    // 2 grid points of 5·10⁸ draws: the largest campaign a spec may ask for
    let spec = write_spec(dir.path(), &campaign(500_000_000));
    let out = dir.path().join("c");
    for resume in [false, true] {
        let lines = std::fs::read(out.join("runs.csv"))
            .map(|b| b.iter().filter(|&&c| c == b'\n').count())
            .unwrap_or(1);
        let started = Instant::now();
        let mut args = vec!["sweep", p(&spec), "--out", p(&out), "--threads", "2"];
        if resume {
            args.push("--resume");
        }
        let mut child = spawn(&args);
        wait_for_lines(&mut child, &out.join("runs.csv"), lines + 1);
        let first = started.elapsed();
        assert!(first < Duration::from_secs(1), "first run after {first:?}");
        let rss = peak_rss_kb(child.id());
        assert!(rss < 64 << 10, "{rss} kB resident");
        let stop = Instant::now();
        let o = ctrl_c(child);
        assert!(
            stop.elapsed() < Duration::from_secs(2),
            "{:?}",
            stop.elapsed()
        );
        assert_exit(&o, 130, "of 1000000000 runs are in");
    }
}
