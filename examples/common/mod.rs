//! What the examples share (a module of theirs, not an example itself).

/// `result`, or `Ok` where it failed on a closed stdout (`| head`): an
/// example whose reader has read enough ends quietly. `io` finds the I/O
/// error in `E`, if there is one.
pub fn quiet_on_closed_stdout<E>(
    result: Result<(), E>,
    io: impl Fn(&E) -> Option<&std::io::Error>,
) -> Result<(), E> {
    match result {
        Err(e) if io(&e).is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe) => Ok(()),
        other => other,
    }
}
