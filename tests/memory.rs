//! The peak memory of `hst run` and `hst compare` does not grow with the
//! length of the runs: the trace is streamed to `trace.csv`, the metrics
//! accumulated and the figures' series decimated as the run goes. (One test
//! in its own binary, beside `tests/it/`: the peak is that of this small
//! process's finished children; a child forked from a larger test process
//! would inherit its peak, Linux's `ru_maxrss`.)
#![cfg(target_os = "linux")]

#[path = "it/common.rs"]
mod common;

use common::{hst_ok, p};

/// The largest resident set of the finished children so far, KiB.
fn peak_rss_of_children_kib() -> i64 {
    let mut usage = std::mem::MaybeUninit::<libc::rusage>::zeroed();
    // SAFETY: getrusage fills the struct it is given.
    let rc = unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, usage.as_mut_ptr()) };
    assert_eq!(rc, 0, "getrusage");
    // SAFETY: initialised by the successful call (and zeroed before).
    unsafe { usage.assume_init() }.ru_maxrss
}

/// `hst args` (which must succeed), then the peak RSS of the finished
/// children so far, KiB.
fn peak_after(args: &[&str]) -> i64 {
    hst_ok(args);
    peak_rss_of_children_kib()
}

#[test]
fn peak_memory_does_not_grow_with_the_duration() {
    let dir = tempfile::tempdir().unwrap();
    let out = |name: &str| dir.path().join(name);
    // Each short run first: the peak over all children so far is the
    // longer run's if that is larger. A comparison (20 runs) takes more
    // than a run, so its peak is its own.
    let (run_10, run_100, compare_10, compare_100) = (
        peak_after(&["run", "paper", "--out", p(&out("run-10"))]),
        peak_after(&[
            "run",
            "paper",
            "--set",
            "duration_s=100",
            "--out",
            p(&out("run-100")),
        ]),
        peak_after(&["compare", "--out", p(&out("compare-10"))]),
        peak_after(&[
            "compare",
            "--set",
            "duration_s=100",
            "--out",
            p(&out("compare-100")),
        ]),
    );
    eprintln!(
        "peak RSS, KiB: run {run_10} (10 s), {run_100} (100 s); \
         compare {compare_10} (10 s), {compare_100} (100 s)"
    );
    // 10 times the samples: 90 000 rows more would be 19 MB as rows and
    // 26 MB as CSV text in memory per run.
    let within = |short: i64, long: i64| long <= short + short / 10 + 2048;
    assert!(within(run_10, run_100), "run: {run_10} -> {run_100} KiB");
    assert!(compare_10 > run_100, "the comparison's peak is not its own");
    assert!(
        within(compare_10, compare_100),
        "compare: {compare_10} -> {compare_100} KiB"
    );
}
