//! Helpers shared by the end-to-end tests of the `hst` binary.
#![allow(dead_code)] // each test file uses a part

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};

/// The command line `args`, as the tests name it.
fn line<S: AsRef<str>>(args: &[S]) -> String {
    let words: Vec<&str> = args.iter().map(AsRef::as_ref).collect();
    words.join(" ")
}

/// `hst` with `args`, to run.
fn command<S: AsRef<str>>(args: &[S]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_hst"));
    c.args(args.iter().map(AsRef::as_ref));
    c
}

/// Runs `hst` with `args` to completion.
pub fn hst<S: AsRef<str>>(args: &[S]) -> Output {
    command(args).output().expect("hst runs")
}

/// `hst` with `args` started, stdout discarded, stderr piped.
pub fn spawn<S: AsRef<str>>(args: &[S]) -> Child {
    command(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("hst starts")
}

/// `o` ended with success (else the test fails with `args` and the stderr).
fn succeeded<S: AsRef<str>>(o: Output, args: &[S]) -> Vec<u8> {
    assert!(o.status.success(), "hst {}: {}", line(args), stderr(&o));
    o.stdout
}

/// `hst` with `args`, which must succeed; its stdout.
pub fn hst_ok<S: AsRef<str>>(args: &[S]) -> Vec<u8> {
    succeeded(hst(args), args)
}

/// `hst` with `args`, which must succeed; its stdout, which is UTF-8.
pub fn hst_text<S: AsRef<str>>(args: &[S]) -> String {
    String::from_utf8(hst_ok(args)).expect("UTF-8 stdout")
}

/// `hst run SCENARIO`, with `--set` each of `sets`, into the folder `out`,
/// which must succeed; its stdout.
pub fn run_into(out: &Path, scenario: &str, sets: &[&str]) -> String {
    hst_text(&run_args(out, scenario, sets))
}

/// The arguments of `hst run SCENARIO`, with `--set` each of `sets`, into
/// the folder `out`.
pub fn run_args<'a>(out: &'a Path, scenario: &'a str, sets: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["run", scenario];
    for set in sets {
        args.extend(["--set", set]);
    }
    args.extend(["--out", p(out)]);
    args
}

/// `hst args` run in the folder `cwd`, which must succeed; its stdout.
pub fn hst_in(cwd: &Path, args: &[&str]) -> String {
    let o = command(args).current_dir(cwd).output().expect("hst runs");
    String::from_utf8_lossy(&succeeded(o, args)).into_owned()
}

/// The stderr of a finished `hst`.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A path as a command-line argument.
pub fn p(path: &Path) -> &str {
    path.to_str().expect("UTF-8 path")
}

/// `o` ended with the exit status `code` and says `needle` on stderr; its
/// stderr.
pub fn assert_exit(o: &Output, code: i32, needle: &str) -> String {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(code), "{e}");
    assert!(e.contains(needle), "{needle:?} missing in: {e}");
    e
}

/// `hst args` exits with status 2, says `needle` on stderr, and does not panic.
pub fn assert_input_error<S: AsRef<str>>(args: &[S], needle: &str) {
    let o = hst(args);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "hst {}: {e}", line(args));
    assert!(e.contains(needle), "hst {}: {e}", line(args));
    assert!(!e.contains("panicked"), "{e}");
}

/// `text` written to `dir/name`; its path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    hst_testkit::common::write_file(dir, name, text)
}

/// The text of the file `path`.
pub fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The JSON of the file `path`.
pub fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&read(path)).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Each figure `stem` stands in `dir` as PNG and SVG, each over 1000 bytes.
pub fn assert_figures(dir: &Path, stems: &[&str]) {
    for stem in stems {
        for ext in ["png", "svg"] {
            let f = dir.join(format!("{stem}.{ext}"));
            assert!(
                f.metadata().map(|m| m.len() > 1000).unwrap_or(false),
                "{} missing",
                f.display()
            );
        }
    }
}

/// Every file of `dir` with its bytes.
pub fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let name = e.file_name().to_string_lossy().into_owned();
            (name, std::fs::read(e.path()).unwrap())
        })
        .collect()
}

/// The names in `dir`, sorted.
pub fn names(dir: &Path) -> Vec<String> {
    let mut n: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    n.sort();
    n
}

/// The `.rs` files under `dir` into `out`, sorted; with `skip_test_files`,
/// but for test modules kept in files of their own (`tests.rs`, or under a
/// folder `tests`).
pub fn rust_files(dir: &Path, skip_test_files: bool, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for path in entries {
        let name = path.file_name().unwrap().to_string_lossy();
        if path.is_dir() {
            if !(skip_test_files && name == "tests") {
                rust_files(&path, skip_test_files, out);
            }
        } else if name.ends_with(".rs") && !(skip_test_files && name == "tests.rs") {
            out.push(path);
        }
    }
}
