//! Helpers shared by the end-to-end tests of the `hst` binary.
#![allow(dead_code)] // each test file uses a part

use std::path::Path;
use std::process::{Child, Command, Output, Stdio};

/// Runs `hst` with `args` to completion.
pub fn hst(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hst"))
        .args(args)
        .output()
        .expect("hst runs")
}

/// `hst` with `args` started, stdout discarded, stderr piped.
pub fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_hst"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("hst starts")
}

/// `hst` with `args`, which must succeed; its stdout.
pub fn hst_ok(args: &[&str]) -> Vec<u8> {
    let o = hst(args);
    assert!(o.status.success(), "hst {}: {}", args.join(" "), stderr(&o));
    o.stdout
}

/// The stderr of a finished `hst`.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A path as a command-line argument.
pub fn p(path: &Path) -> &str {
    path.to_str().expect("UTF-8 path")
}

/// `hst args` exits with status 2, says `needle` on stderr, and does not panic.
pub fn assert_input_error(args: &[&str], needle: &str) {
    let o = hst(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains(needle), "{args:?}: {e}");
    assert!(!e.contains("panicked"), "{e}");
}
