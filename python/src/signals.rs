//! Ctrl-C during a long call, in one place: the work runs without the GIL
//! on a thread of its own, while the calling thread (Python's main thread,
//! the only one where signal handlers run) looks for a pending signal every
//! [`POLL`]. A handler that raises (`KeyboardInterrupt` for Ctrl-C) sets
//! the work's cancel flag; the work stops at its next look at the flag,
//! and the call raises what the handler raised.

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, RecvTimeoutError};
use std::time::Duration;

/// How often the calling thread runs the signal handlers while it waits.
pub const POLL: Duration = Duration::from_millis(50);

/// Whether `cancel` has been set (the call is being interrupted).
pub fn cancelled(cancel: &AtomicBool) -> bool {
    cancel.load(Ordering::Relaxed)
}

/// Runs `work(cancel)` without the GIL on a scoped thread and waits for
/// it, running the signal handlers every [`POLL`]; `work` is to look at
/// `cancel` ([`cancelled`]) often and give up once it is set. If a handler
/// raised, the call returns that error once `work` has returned (no thread
/// is left running); otherwise `work`'s value.
pub fn interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&AtomicBool) -> T + Send,
) -> PyResult<T> {
    let cancel = AtomicBool::new(false);
    py.detach(|| {
        std::thread::scope(|scope| {
            let (tx, rx) = channel();
            let flag = &cancel;
            let worker = scope.spawn(move || {
                // The receiver waits until this is sent: it cannot be gone.
                let _ = tx.send(work(flag));
            });
            let mut raised: Option<PyErr> = None;
            loop {
                match rx.recv_timeout(POLL) {
                    Ok(value) => return raised.map_or(Ok(value), Err),
                    Err(RecvTimeoutError::Timeout) => {
                        if raised.is_none() {
                            if let Err(e) = Python::attach(|py| py.check_signals()) {
                                cancel.store(true, Ordering::Relaxed);
                                raised = Some(e);
                            }
                        }
                    }
                    Err(RecvTimeoutError::Disconnected) => {
                        // the worker ended without a value: it panicked
                        let _ = worker.join();
                        return Err(PyRuntimeError::new_err(
                            "internal error: the computation's thread panicked",
                        ));
                    }
                }
            }
        })
    })
}
