//! The files hst reads as input (scenario files, their includes, sweep specs
//! and the scenario file a spec names) are read through one bounded reader:
//! regular files only, at most 1 MiB, a bounded number of them per
//! scenario, and a file that is not TOML is never echoed. Each case is
//! checked for scenarios and for sweep specs, within a time limit, so that
//! a reader that blocks or reads forever fails instead of hanging.

use hst_campaign::sweep::Sweep;
use hst_io::input::MAX_FILE_BYTES;
use hst_scenario::MAX_SCENARIO_LAYERS;
use hst_scenario::{ScenarioError, ScenarioSource};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

/// Longer than any of these takes, far shorter than reading forever.
const LIMIT: Duration = Duration::from_secs(20);

/// `f`'s result, or a failure if it takes longer than [`LIMIT`] (left
/// running: the test process ends with the tests).
fn within<T: Send + 'static>(what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || tx.send(f()));
    rx.recv_timeout(LIMIT)
        .unwrap_or_else(|_| panic!("{what}: not done within {LIMIT:?} (blocks or reads forever)"))
}

/// The error of reading `path` with `read`: bad input, and its message.
fn refused(path: &Path, read: fn(&Path) -> Result<(), (bool, String)>) -> String {
    let p = path.to_path_buf();
    let (is_input, message) =
        within(&path.display().to_string(), move || read(&p)).expect_err("refused");
    assert!(is_input, "{message}");
    message
}

/// The error of the scenario file `path`.
fn scenario_error(path: &Path) -> String {
    refused(path, |p| {
        ScenarioSource::file(p)
            .map(|_| ())
            .map_err(|e| (e.is_input(), e.to_string()))
    })
}

/// The error of the sweep spec `path`.
fn spec_error(path: &Path) -> String {
    refused(path, |p| {
        Sweep::file(p)
            .map(|_| ())
            .map_err(|e| (e.is_input(), e.to_string()))
    })
}

/// Writes `text` to `dir/name` and returns the path.
fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// `target` (a path) reached in each of the four ways: as a scenario
/// file, as an include of one, as a spec and as the scenario a spec names.
/// Returns the four errors.
fn every_way(dir: &Path, target: &Path) -> [String; 4] {
    let t = toml::Value::String(target.display().to_string());
    let includer = write(dir, "includer.toml", &format!("include = [{t}]\n"));
    let spec = write(dir, "spec.toml", &format!("scenario = {t}\n"));
    [
        scenario_error(target),
        scenario_error(&includer),
        spec_error(target),
        spec_error(&spec),
    ]
}

/// Each of the four ways to `target` is refused, naming it and `reason`.
fn refused_every_way(dir: &Path, target: &Path, reason: &str) {
    let name = target.file_name().unwrap().to_string_lossy().into_owned();
    for e in every_way(dir, target) {
        assert!(e.contains(&name) && e.contains(reason), "{e}");
    }
}

#[test]
fn dev_zero_is_refused_before_it_is_read() {
    let dir = tempfile::tempdir().unwrap();
    let reason = "not a regular file (a character device)";
    refused_every_way(dir.path(), Path::new("/dev/zero"), reason);
}

#[test]
fn a_fifo_is_refused_without_blocking() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo.toml");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    assert!(made.expect("mkfifo runs").success());
    refused_every_way(dir.path(), &fifo, "not a regular file (a FIFO)");
}

#[test]
fn a_directory_is_refused_naming_what_it_is() {
    let dir = tempfile::tempdir().unwrap();
    let sub = dir.path().join("scenarios.toml");
    std::fs::create_dir(&sub).unwrap();
    refused_every_way(dir.path(), &sub, "not a regular file (a directory)");
}

#[test]
fn a_file_over_the_size_limit_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    // Valid TOML (comments), which an unbounded reader would accept.
    let comments = |bytes: u64| "#".repeat(bytes as usize - 1) + "\n";
    let big = write(dir.path(), "big.toml", &comments(MAX_FILE_BYTES + 1));
    let reason = "larger than 1 MiB, the limit of an input file";
    refused_every_way(dir.path(), &big, reason);
    let at_limit = write(dir.path(), "limit.toml", &comments(MAX_FILE_BYTES));
    ScenarioSource::file(&at_limit).expect("a file of exactly the limit is read");
}

#[test]
fn a_file_that_is_not_toml_is_not_echoed() {
    let dir = tempfile::tempdir().unwrap();
    let secret = "root:$6$s3cret-hash:19000:0:99999:7:::";
    let shadow = write(dir.path(), "shadow", &format!("{secret}\nmore secrets\n"));
    for e in every_way(dir.path(), &shadow) {
        assert!(
            e.contains("shadow: line 1, column 5: expected `.`, `=`"),
            "{e}"
        );
        assert!(!e.contains("s3cret") && !e.contains('\n'), "{e}");
    }
    // a secret further down is not quoted either
    let later = write(
        dir.path(),
        "later.toml",
        "duration_s = 1.0\npassword hunter2\n",
    );
    let e = scenario_error(&later);
    assert!(
        e.ends_with("later.toml: line 2, column 10: expected `.`, `=`"),
        "{e}"
    );
}

/// Writes `l0.toml` … `l{levels}.toml`, each including the next `fan`
/// times; returns the first.
fn fan_out(dir: &Path, fan: usize, levels: usize) -> PathBuf {
    for level in 0..levels {
        let next = format!("\"l{}.toml\"", level + 1);
        let list = vec![next; fan].join(", ");
        write(
            dir,
            &format!("l{level}.toml"),
            &format!("include = [{list}]\n"),
        );
    }
    write(dir, &format!("l{levels}.toml"), "duration_s = 1.0\n");
    dir.join("l0.toml")
}

#[test]
fn an_include_fan_out_fails_fast_naming_the_file_count_limit() {
    let dir = tempfile::tempdir().unwrap();
    // 10^7 files to read without a bound on the total.
    let top = fan_out(dir.path(), 10, 7);
    let spec = write(dir.path(), "spec.toml", "scenario = \"l0.toml\"\n");
    let limit = format!("more than {MAX_SCENARIO_LAYERS} files and built-ins in one scenario");
    for e in [scenario_error(&top), spec_error(&spec)] {
        assert!(e.contains("include `") && e.contains(&limit), "{e}");
    }
    // the depth limit stays
    let deep = fan_out(dir.path(), 1, 10);
    let e = scenario_error(&deep);
    assert!(e.contains("nested more than 8 deep"), "{e}");
    // within the limits a fan-out is fine: 1 + 7 + 49 = 57 layers
    let wide = fan_out(dir.path(), 7, 2);
    ScenarioSource::file(&wide).expect("57 layers");
}

#[test]
fn includes_may_leave_the_scenarios_folder() {
    let dir = tempfile::tempdir().unwrap();
    let project = dir.path().join("project");
    std::fs::create_dir(&project).unwrap();
    let shared = write(
        dir.path(),
        "shared.toml",
        "[controller.pi]\nkp_high = 0.9\n",
    );
    let absolute = toml::Value::String(shared.display().to_string());
    let sc = write(
        &project,
        "sc.toml",
        &format!("include = [\"../shared.toml\", {absolute}]\nduration_s = 2.0\n"),
    );
    let built = ScenarioSource::file(&sc).unwrap().build(&[]).unwrap();
    assert_eq!(built.controller.pi.kp_high, 0.9);
    assert_eq!(built.duration_s, 2.0);
}

#[test]
fn an_override_key_deeper_than_any_scenario_key_is_refused() {
    // Built as nested tables, a key this deep overflowed the stack when
    // the table was dropped.
    let key = vec!["a"; 400_000].join(".");
    let spec = format!("scenario = \"paper\"\nset = [\"{key}=1\"]\n");
    let e = within("deep set", move || {
        Sweep::from_toml(&spec, "deep.toml", None).map(|_| ())
    })
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("deep.toml: `set`: override `a.a.a."), "{e}");
    assert!(e.ends_with("the key has more than 16 parts (no scenario key is that deep)"));
    let source = ScenarioSource::builtin("paper").unwrap().unwrap();
    let e = source
        .build(&[format!("{}=1", vec!["a"; 17].join("."))])
        .unwrap_err();
    assert!(matches!(e, ScenarioError::Override { .. }), "{e}");
}
