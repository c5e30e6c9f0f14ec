//! A campaign of the largest size a spec may ask for ([`MAX_RUNS`], 10⁹
//! runs): started and resumed, its first run begins within a second, the
//! cancel flag stops it at once, and the memory it takes does not grow with
//! its size (this test binary counts every allocation).

use hst_campaign::sweep::{
    run_sweep, Shard, Sweep, SweepOptions, SweepOutcome, SweepProgress, MAX_RUNS,
};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The system allocator, counting the bytes held and their peak.
struct Counting;

static HELD: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

fn held(delta: isize) {
    let now = if delta >= 0 {
        HELD.fetch_add(delta as usize, Ordering::Relaxed) + delta as usize
    } else {
        HELD.fetch_sub(delta.unsigned_abs(), Ordering::Relaxed) - delta.unsigned_abs()
    };
    PEAK.fetch_max(now, Ordering::Relaxed);
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = System.alloc(layout);
        if !p.is_null() {
            held(layout.size() as isize);
        }
        p
    }

    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        System.dealloc(p, layout);
        held(-(layout.size() as isize));
    }

    unsafe fn realloc(&self, p: *mut u8, layout: Layout, size: usize) -> *mut u8 {
        let q = System.realloc(p, layout, size);
        if !q.is_null() {
            held(size as isize - layout.size() as isize);
        }
        q
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// What a campaign may take beyond what it held before it started.
const MEMORY_BOUND: usize = 32 << 20;

#[test]
fn a_campaign_of_a_billion_runs_starts_at_once_and_stops_on_cancel() {
    let s = Sweep::from_toml(
        &format!(
            "scenario = \"paper\"\nset = [\"duration_s=1.0\"]\nruns = {MAX_RUNS}\n[vary]\n\"truth.scale.vehicle_mass_kg\" = {{ uniform = [0.9, 1.3] }}\n"
        ),
        "billion",
        None,
    )
    .unwrap();
    assert_eq!(s.total_runs(), 1_000_000_000);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let mut done_before = 0;
    for resume in [false, true] {
        let cancel = AtomicBool::new(false);
        let found = Mutex::new(None::<u64>);
        let first_run = Mutex::new(None::<Duration>);
        let before = HELD.load(Ordering::Relaxed);
        PEAK.store(before, Ordering::Relaxed);
        let started = Instant::now();
        let progress = |p: SweepProgress| {
            let mut found = found.lock().unwrap();
            let base = *found.get_or_insert(p.done);
            if p.done > base {
                first_run.lock().unwrap().get_or_insert(started.elapsed());
            }
            if p.done >= base + 40 {
                cancel.store(true, Ordering::SeqCst);
            }
        };
        let o = SweepOptions {
            out: &out,
            resume,
            shard: Shard::WHOLE,
            cancel: Some(&cancel),
            progress: Some(&progress),
            figures: None,
        };
        let outcome = pool.install(|| run_sweep(&s, &o)).unwrap();
        let elapsed = started.elapsed();
        let peak = PEAK.load(Ordering::Relaxed) - before;
        let first = first_run.lock().unwrap().expect("a run");
        assert_eq!(
            *found.lock().unwrap(),
            Some(done_before),
            "resume: {resume}"
        );
        match outcome {
            SweepOutcome::Interrupted {
                done: Some(done),
                total,
            } => {
                assert_eq!(total, MAX_RUNS);
                assert!(
                    (done_before + 40..done_before + 100).contains(&done),
                    "{done}"
                );
                done_before = done;
            }
            other => panic!("{other:?}"),
        }
        assert!(
            first < Duration::from_secs(1),
            "resume: {resume}: the first run ended after {first:?}"
        );
        assert!(
            elapsed < Duration::from_secs(5),
            "resume: {resume}: stopped after {elapsed:?}"
        );
        assert!(
            peak < MEMORY_BOUND,
            "resume: {resume}: {} MB held at the peak",
            peak >> 20
        );
    }
}
