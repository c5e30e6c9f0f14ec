//! The peak memory of `hst run` does not grow with the length of the run:
//! the trace is streamed to `trace.csv`, the metrics accumulated and the
//! figures' series decimated as the run goes. (One test in its own binary:
//! the peak is that of this process's finished children.)
#![cfg(target_os = "linux")]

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

#[test]
fn peak_memory_does_not_grow_with_the_duration() {
    let dir = tempfile::tempdir().unwrap();
    let run = |duration: &str| {
        let out = dir.path().join(duration);
        let set = format!("duration_s={duration}");
        hst_ok(&["run", "paper", "--set", &set, "--out", p(&out)]);
        peak_rss_of_children_kib()
    };
    // the short run first: the peak over both is the long run's if larger
    let short = run("10");
    let long = run("100");
    eprintln!("peak RSS: {short} KiB for 10 s, {long} KiB for 100 s");
    // 10 times the samples: 90 000 rows more would be 19 MB as rows and
    // 26 MB as CSV text in memory.
    assert!(
        long <= short + short / 10 + 2048,
        "peak RSS {short} KiB for 10 s, {long} KiB for 100 s"
    );
}
