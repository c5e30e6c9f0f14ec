//! Crash-safe output: a file appears under its final name only when it is
//! complete ([`write_atomic`]), and a folder of outputs only as a whole
//! ([`write_folder`]).
//!
//! The bytes of a file go to a temporary file in the same directory (so the
//! final `rename` stays on one file system and is atomic there), which is
//! flushed and synced before it is renamed over the final name. A crash or a
//! full disk leaves at most a stray `.{name}.tmp-{pid}` beside it, never a
//! truncated figure, CSV or JSON under the name a reader looks for.
//!
//! A folder is filled under a temporary name beside it ([`StagingFolder`])
//! and swapped in once complete, so that it always holds the files of
//! exactly one complete run: see [`write_folder`] for the rules.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Writes `bytes` to `path` atomically: temporary file in the same directory,
/// `flush` + `sync_all`, then [`std::fs::rename`] onto `path`.
///
/// An existing file at `path` is replaced. On error the temporary file is
/// removed (best effort) and `path` is left as it was.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut file = AtomicFile::create(path)?;
    file.write_all(bytes)?;
    file.commit()
}

/// A file written piece by piece that appears under its name only when
/// [`AtomicFile::commit`] is called: what [`write_atomic`] does, for
/// content too large to hold in memory. Dropped without a commit, it
/// removes its temporary file (best effort) and leaves `path` as it was.
pub struct AtomicFile {
    path: PathBuf,
    tmp: PathBuf,
    file: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Starts the temporary file beside `path`.
    pub fn create(path: &Path) -> io::Result<Self> {
        let tmp = temp_path(path)?;
        let file = BufWriter::new(File::create(&tmp)?);
        Ok(AtomicFile {
            path: path.to_path_buf(),
            tmp,
            file: Some(file),
        })
    }

    /// Flushes and syncs the temporary file, then renames it onto the path.
    pub fn commit(mut self) -> io::Result<()> {
        let Some(file) = self.file.take() else {
            return Ok(());
        };
        let result = file
            .into_inner()
            .map_err(io::IntoInnerError::into_error)
            .and_then(|f| f.sync_all())
            .and_then(|()| fs::rename(&self.tmp, &self.path));
        if result.is_err() {
            // Best effort: the original error is the one worth reporting.
            let _ = fs::remove_file(&self.tmp);
        }
        result
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match &mut self.file {
            Some(f) => f.write(buf),
            None => Err(io::ErrorKind::BrokenPipe.into()),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        match &mut self.file {
            Some(f) => f.flush(),
            None => Ok(()),
        }
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            let _ = fs::remove_file(&self.tmp);
        }
    }
}

/// `dir/.{filename}.tmp-{pid}` for `dir/filename`.
fn temp_path(path: &Path) -> io::Result<PathBuf> {
    let name = path.file_name().ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{} does not name a file", path.display()),
        )
    })?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".tmp-{}", std::process::id()));
    Ok(path.with_file_name(tmp_name))
}

/// Whether `name` is a temporary file that [`write_atomic`] leaves behind
/// when it is killed while writing a file that `owns` accepts:
/// `.{name}.tmp-{pid}`.
fn is_temp_file_of(name: &str, owns: fn(&str) -> bool) -> bool {
    name.strip_prefix('.')
        .and_then(|rest| rest.rsplit_once(".tmp-"))
        .is_some_and(|(base, pid)| {
            !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()) && owns(base)
        })
}

/// A kind of output folder: what writes it, and which entries it holds.
#[derive(Clone, Copy, Debug)]
pub struct FolderKind {
    /// What writes such a folder, as an error names it (`an hst run`).
    pub writer: &'static str,
    /// Whether a file of this name is one that `writer` writes there.
    pub owns: fn(&str) -> bool,
}

/// Why [`write_folder`] left a folder as it was.
#[derive(Debug, thiserror::Error)]
pub enum FolderError {
    /// The folder holds an entry its writer does not write: replacing it
    /// could delete someone's data.
    #[error(
        "{}: left as it is: it holds `{entry}`, which {writer} does not write \
         (write to a new or an empty folder)",
        dir.display()
    )]
    Foreign {
        /// The folder.
        dir: PathBuf,
        /// The first entry found that is not the writer's.
        entry: String,
        /// [`FolderKind::writer`].
        writer: &'static str,
    },
    /// The path is not a folder that can be replaced.
    #[error("{}: left as it is: {why}", path.display())]
    NotAFolder {
        /// The path.
        path: PathBuf,
        /// What it is instead.
        why: &'static str,
    },
    /// The file system refused.
    #[error("cannot {action} {}: {source}", path.display())]
    Io {
        /// What was being done (`create`, `rename`, …).
        action: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        #[source]
        source: io::Error,
    },
}

impl FolderError {
    /// Whether the error is the user's choice of folder (exit status 2)
    /// rather than the file system failing.
    pub fn is_input(&self) -> bool {
        !matches!(self, Self::Io { .. })
    }
}

/// The [`FolderError::Io`] of `action` on `path`.
fn io_err(action: &'static str, path: &Path) -> impl FnOnce(io::Error) -> FolderError {
    let path = path.to_path_buf();
    move |source| FolderError::Io {
        action,
        path,
        source,
    }
}

/// Tells the temporary folders of one process apart.
static FOLDER_SEQ: AtomicU64 = AtomicU64::new(0);

/// Fills a new folder and puts it at `target` whole; returns what `fill`
/// returned.
///
/// `fill` gets an empty folder beside `target` (`.{name}.tmp-{pid}-{n}`, in
/// the same parent, so that the final rename stays on one file system: a
/// [`StagingFolder`]) and writes every file there. Then, under a lock on the parent, the new folder
/// takes the place of an existing `target` — in one atomic exchange on
/// Linux, else by renaming `target` away (`.{name}.old-{pid}-{n}`) and the
/// new one in — and the old one is removed. So:
///
/// - `target` holds exactly one complete set of files at any time: a reader
///   never sees old and new files mixed, and of two writers at once the
///   later swap wins whole (without the exchange, `target` is missing
///   between the two renames);
/// - on any error of `fill` (a full disk, a figure that cannot be drawn, a
///   run that diverges), or a panic in it, the temporary folder is removed
///   and `target` is left as it was;
/// - an existing `target` is replaced only if it is a folder that is empty
///   or holds only files `kind` owns (and [`write_atomic`]'s leftovers of
///   them); otherwise the error is [`FolderError::Foreign`] or
///   [`FolderError::NotAFolder`], checked before `fill` runs and again
///   before the swap, and nothing is touched;
/// - a temporary or renamed-away folder of `target` that a killed process
///   left behind is removed by the next call: a live writer holds a lock on
///   its temporary folder, a dead one no longer does.
///
/// A `target` that is a symbolic link is resolved: the folder it points to
/// is the one replaced. The parent folders are created if missing. Where
/// folders cannot be locked (some network file systems) the swap still
/// happens, without mutual exclusion and without removing leftovers.
pub fn write_folder<T, E: From<FolderError>>(
    target: &Path,
    kind: &FolderKind,
    fill: impl FnOnce(&StagingFolder) -> Result<T, E>,
) -> Result<T, E> {
    let target = resolve(target)?;
    let (parent, name) = split(&target)?;
    fs::create_dir_all(&parent).map_err(io_err("create", &parent))?;
    check_replaceable(&target, kind)?;
    let staging = {
        let _lock = lock_dir(&parent);
        if _lock.is_some() {
            remove_leftovers(&parent, &name);
        }
        StagingFolder::new_in(&parent, &name)?
    };
    let value = fill(&staging)?;
    sync_dir(&staging.path);
    let old = {
        let _lock = lock_dir(&parent);
        check_replaceable(&target, kind)?;
        staging.swap_into(&target, &parent, &name)?
    };
    if let Some(old) = old {
        // Best effort: a leftover is removed by the next call.
        let _ = fs::remove_dir_all(old);
    }
    sync_dir(&parent);
    Ok(value)
}

/// `target` with a symbolic link resolved, and `.`/`..` made a real name.
fn resolve(target: &Path) -> Result<PathBuf, FolderError> {
    let is_link = fs::symlink_metadata(target).is_ok_and(|m| m.file_type().is_symlink());
    if is_link || target.file_name().is_none() {
        return fs::canonicalize(target).map_err(io_err("resolve", target));
    }
    Ok(target.to_path_buf())
}

/// The parent folder (`.` for a bare name) and the name of `target`.
fn split(target: &Path) -> Result<(PathBuf, String), FolderError> {
    let name = target.file_name().ok_or_else(|| FolderError::NotAFolder {
        path: target.to_path_buf(),
        why: "names no folder of its own",
    })?;
    let parent = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok((parent, name.to_string_lossy().into_owned()))
}

/// Missing, or a folder of files that `kind` owns.
fn check_replaceable(target: &Path, kind: &FolderKind) -> Result<(), FolderError> {
    match fs::symlink_metadata(target) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io_err("read", target)(e)),
        Ok(m) if !m.is_dir() => {
            return Err(FolderError::NotAFolder {
                path: target.to_path_buf(),
                why: "not a folder",
            })
        }
        Ok(_) => {}
    }
    for entry in fs::read_dir(target).map_err(io_err("read", target))? {
        let entry = entry.map_err(io_err("read", target))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let is_file = entry.file_type().is_ok_and(|t| t.is_file());
        if !(is_file && ((kind.owns)(&name) || is_temp_file_of(&name, kind.owns))) {
            return Err(FolderError::Foreign {
                dir: target.to_path_buf(),
                entry: name,
                writer: kind.writer,
            });
        }
    }
    Ok(())
}

/// An exclusive lock on the folder `dir`, held until the file is dropped;
/// `None` where the file system does not lock folders.
fn lock_dir(dir: &Path) -> Option<File> {
    let file = File::open(dir).ok()?;
    file.lock().ok()?;
    Some(file)
}

/// Flushes a folder's entries to disk; best effort (not every platform
/// syncs folders), the files themselves are synced as they are written.
fn sync_dir(dir: &Path) {
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Removes the temporary and renamed-away folders of `name` in `parent`
/// whose writer is gone (no one holds their lock). Called under the lock on
/// `parent`, which every writer holds while it creates its temporary folder
/// and while it swaps.
fn remove_leftovers(parent: &Path, name: &str) {
    let Ok(entries) = fs::read_dir(parent) else {
        return;
    };
    let prefixes = [format!(".{name}.tmp-"), format!(".{name}.old-")];
    for entry in entries.flatten() {
        let file_name = entry.file_name().to_string_lossy().into_owned();
        if !prefixes.iter().any(|p| file_name.starts_with(p.as_str()))
            || !entry.file_type().is_ok_and(|t| t.is_dir())
        {
            continue;
        }
        let path = entry.path();
        let unlocked = File::open(&path).is_ok_and(|f| f.try_lock().is_ok());
        if unlocked {
            let _ = fs::remove_dir_all(&path);
        }
    }
}

/// The folder that [`write_folder`] hands its `fill`: empty at first, beside
/// the target, locked while its writer lives, and removed unless it is
/// swapped in. The folder appears whole or not at all, so a file in it need
/// not appear whole by itself: [`StagingFolder::create`] streams one in
/// (synced by [`StagedFile::finish`]), [`StagingFolder::write`] writes one
/// whole; what writes through other calls of hst-io (figures, scratch
/// files) takes [`StagingFolder::path`].
pub struct StagingFolder {
    path: PathBuf,
    seq: u64,
    /// Holds the lock on the folder.
    _lock: Option<File>,
    swapped: bool,
}

impl StagingFolder {
    /// The folder.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Creates the file `name` (a name, not a path) in the folder, to be
    /// written piece by piece and then [`StagedFile::finish`]ed.
    pub fn create(&self, name: &str) -> io::Result<StagedFile> {
        let file = File::create(self.file_path(name)?)?;
        Ok(StagedFile { file })
    }

    /// Writes the file `name` (a name, not a path) in the folder with
    /// `bytes` whole ([`write_atomic`]).
    pub fn write(&self, name: &str, bytes: &[u8]) -> io::Result<()> {
        write_atomic(&self.file_path(name)?, bytes)
    }

    /// `name` in the folder; an error unless it is a plain file name.
    fn file_path(&self, name: &str) -> io::Result<PathBuf> {
        let mut parts = Path::new(name).components();
        match (parts.next(), parts.next()) {
            (Some(std::path::Component::Normal(_)), None) => Ok(self.path.join(name)),
            _ => Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("{name:?} is not the name of a file"),
            )),
        }
    }

    /// `parent/.{name}.tmp-{pid}-{n}`, created empty and locked.
    fn new_in(parent: &Path, name: &str) -> Result<Self, FolderError> {
        loop {
            let seq = FOLDER_SEQ.fetch_add(1, Ordering::Relaxed);
            let path = parent.join(format!(".{name}.tmp-{}-{seq}", std::process::id()));
            match fs::create_dir(&path) {
                Ok(()) => {
                    let lock = lock_dir(&path);
                    return Ok(Self {
                        path,
                        seq,
                        _lock: lock,
                        swapped: false,
                    });
                }
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(io_err("create", &path)(e)),
            }
        }
    }

    /// Puts this folder at `target`: exchanged with an existing one in one
    /// step where the system can (Linux), else by renaming the old one away
    /// first. Returns where the old folder went. On error `target` is as it
    /// was.
    fn swap_into(
        mut self,
        target: &Path,
        parent: &Path,
        name: &str,
    ) -> Result<Option<PathBuf>, FolderError> {
        let exists = fs::symlink_metadata(target).is_ok();
        if exists && exchange(&self.path, target).is_ok() {
            self.swapped = true;
            return Ok(Some(self.path.clone()));
        }
        let old = if exists {
            let old = parent.join(format!(".{name}.old-{}-{}", std::process::id(), self.seq));
            fs::rename(target, &old).map_err(io_err("rename", target))?;
            Some(old)
        } else {
            None
        };
        if let Err(e) = fs::rename(&self.path, target) {
            if let Some(old) = &old {
                let _ = fs::rename(old, target);
            }
            return Err(io_err("rename", &self.path)(e));
        }
        self.swapped = true;
        Ok(old)
    }
}

/// A file being written in a [`StagingFolder`] ([`StagingFolder::create`]):
/// unbuffered (wrap it in a [`BufWriter`] or a CSV writer), synced to the
/// disk by [`StagedFile::finish`]. A file dropped unfinished stays in the
/// folder as far as it was written: `fill` finishes each file before it
/// returns `Ok`, else returns the error.
pub struct StagedFile {
    file: File,
}

impl StagedFile {
    /// Syncs the file to the disk and closes it.
    pub fn finish(self) -> io::Result<()> {
        self.file.sync_all()
    }
}

impl Write for StagedFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file.write(buf)
    }

    fn write_vectored(&mut self, bufs: &[io::IoSlice<'_>]) -> io::Result<usize> {
        self.file.write_vectored(bufs)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

/// Exchanges the folders `a` and `b` atomically (`renameat2` with
/// `RENAME_EXCHANGE`); an error where the file system cannot.
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> io::Result<()> {
    use rustix::fs::{renameat_with, RenameFlags, CWD};
    renameat_with(CWD, a, CWD, b, RenameFlags::EXCHANGE).map_err(io::Error::from)
}

/// No atomic exchange here: the caller renames in two steps.
#[cfg(not(target_os = "linux"))]
fn exchange(_: &Path, _: &Path) -> io::Result<()> {
    Err(io::ErrorKind::Unsupported.into())
}

impl Drop for StagingFolder {
    fn drop(&mut self) {
        if !self.swapped {
            let _ = fs::remove_dir_all(&self.path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entries(dir: &Path) -> Vec<String> {
        crate::files::entry_names(dir).unwrap()
    }

    /// Writes each of `contents` in turn to `name` in a new folder: the
    /// file holds the last, and the folder nothing else.
    fn write_in_turn(name: &str, contents: &[&[u8]]) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(name);
        for content in contents {
            write_atomic(&path, content).unwrap();
        }
        assert_eq!(fs::read(&path).unwrap(), *contents.last().unwrap());
        assert_eq!(entries(dir.path()), [name]);
    }

    #[test]
    fn writes_a_new_file_and_leaves_no_temp_file() {
        write_in_turn("trace.csv", &[b"t_s\n0\n"]);
    }

    #[test]
    fn overwrites_an_existing_file() {
        write_in_turn("summary.json", &[b"a much longer first version", b"short"]);
    }

    #[test]
    fn writes_empty_content() {
        write_in_turn("empty", &[b""]);
    }

    #[test]
    fn a_file_dropped_before_its_commit_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("runs.csv");
        write_atomic(&path, b"old").unwrap();
        let mut f = AtomicFile::create(&path).unwrap();
        f.write_all(b"new, but not committed").unwrap();
        assert_eq!(entries(dir.path()).len(), 2);
        drop(f);
        assert_eq!(fs::read(&path).unwrap(), b"old");
        assert_eq!(entries(dir.path()), vec!["runs.csv".to_string()]);
    }

    #[test]
    fn missing_directory_is_an_error_and_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("no-such-dir").join("fig.png");
        assert!(write_atomic(&path, b"x").is_err());
        assert!(entries(dir.path()).is_empty());
    }

    #[test]
    fn path_without_file_name_is_invalid_input() {
        let err = write_atomic(Path::new("/"), b"x").unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::InvalidInput);
    }

    /// A folder kind that owns `a.txt`, `b.txt` and `c.txt`.
    const LETTERS: FolderKind = FolderKind {
        writer: "the test",
        owns: |name| matches!(name, "a.txt" | "b.txt" | "c.txt"),
    };

    /// Writes `files` (name, content) into the folder it is given.
    fn fill_with<'a>(
        files: &'a [(&'a str, &'a str)],
    ) -> impl FnOnce(&StagingFolder) -> Result<(), FolderError> + 'a {
        move |dir| {
            for (name, text) in files {
                dir.write(name, text.as_bytes())
                    .map_err(io_err("write", dir.path()))?;
            }
            Ok(())
        }
    }

    /// `parent/run` written with `a.txt` and `b.txt`, both "old".
    fn old_folder(parent: &Path) -> PathBuf {
        let target = parent.join("run");
        write_folder(
            &target,
            &LETTERS,
            fill_with(&[("a.txt", "old"), ("b.txt", "old")]),
        )
        .unwrap();
        target
    }

    /// Every entry of `dir` with its content ("/" for a folder).
    fn snapshot(dir: &Path) -> Vec<(String, String)> {
        let mut all: Vec<(String, String)> = fs::read_dir(dir)
            .unwrap()
            .map(|e| {
                let e = e.unwrap();
                let text = fs::read_to_string(e.path()).unwrap_or_else(|_| "/".into());
                (e.file_name().to_string_lossy().into_owned(), text)
            })
            .collect();
        all.sort();
        all
    }

    #[test]
    fn a_new_folder_appears_whole_and_nothing_is_left_beside_it() {
        let parent = tempfile::tempdir().unwrap();
        let target = parent.path().join("deep").join("run");
        let seen = write_folder(&target, &LETTERS, |dir| {
            assert!(!target.exists(), "the target appears only when complete");
            assert_eq!(dir.path().parent(), target.parent());
            fill_with(&[("a.txt", "1"), ("b.txt", "2")])(dir)?;
            Ok::<_, FolderError>(dir.path().to_path_buf())
        })
        .unwrap();
        assert!(!seen.exists());
        assert_eq!(
            snapshot(&target),
            [("a.txt".into(), "1".into()), ("b.txt".into(), "2".into())]
        );
        assert_eq!(entries(&parent.path().join("deep")), ["run"]);
    }

    #[test]
    fn an_owned_folder_is_replaced_whole() {
        let parent = tempfile::tempdir().unwrap();
        let target = old_folder(parent.path());
        fs::write(target.join(".c.txt.tmp-123"), "a leftover of write_atomic").unwrap();
        write_folder(&target, &LETTERS, fill_with(&[("a.txt", "new")])).unwrap();
        assert_eq!(snapshot(&target), [("a.txt".into(), "new".into())]);
        assert_eq!(entries(parent.path()), ["run"]);
        // an empty folder is replaced too
        let empty = parent.path().join("empty");
        fs::create_dir(&empty).unwrap();
        write_folder(&empty, &LETTERS, fill_with(&[("b.txt", "b")])).unwrap();
        assert_eq!(snapshot(&empty), [("b.txt".into(), "b".into())]);
    }

    #[test]
    fn a_folder_with_other_entries_is_refused_and_untouched() {
        let parent = tempfile::tempdir().unwrap();
        let target = parent.path().join("mine");
        fs::create_dir(&target).unwrap();
        fs::write(target.join("a.txt"), "keep").unwrap();
        fs::write(target.join("notes.txt"), "my notes").unwrap();
        let before = snapshot(&target);
        let mut ran = false;
        let e = write_folder(&target, &LETTERS, |_| {
            ran = true;
            Ok::<_, FolderError>(())
        })
        .unwrap_err();
        assert!(!ran, "nothing runs for a folder that cannot be replaced");
        assert!(e.is_input());
        let text = e.to_string();
        assert!(
            text.contains("notes.txt") && text.contains("the test"),
            "{text}"
        );
        assert_eq!(snapshot(&target), before);
        // a sub-folder, or a file in place of the folder
        fs::remove_file(target.join("notes.txt")).unwrap();
        fs::create_dir(target.join("c.txt")).unwrap();
        assert!(matches!(
            write_folder(&target, &LETTERS, fill_with(&[])),
            Err(FolderError::Foreign { .. })
        ));
        let file = parent.path().join("file");
        fs::write(&file, "x").unwrap();
        assert!(matches!(
            write_folder(&file, &LETTERS, fill_with(&[])),
            Err(FolderError::NotAFolder { .. })
        ));
        assert_eq!(fs::read(&file).unwrap(), b"x");
        assert_eq!(entries(parent.path()), ["file", "mine"]);
    }

    #[test]
    fn an_error_or_a_panic_while_filling_leaves_the_target_as_it_was() {
        let parent = tempfile::tempdir().unwrap();
        let target = old_folder(parent.path());
        let before = snapshot(&target);
        let e = write_folder(&target, &LETTERS, |dir| {
            fill_with(&[("a.txt", "new")])(dir)?;
            Err::<(), _>(io_err("write", dir.path())(io::Error::other("disk full")))
        })
        .unwrap_err();
        assert!(e.to_string().contains("disk full"));
        assert_eq!(snapshot(&target), before);
        let panicked = std::panic::catch_unwind(|| {
            let _ = write_folder(&target, &LETTERS, |dir| -> Result<(), FolderError> {
                fill_with(&[("c.txt", "new")])(dir)?;
                panic!("a figure failed");
            });
        });
        assert!(panicked.is_err());
        assert_eq!(snapshot(&target), before);
        assert_eq!(entries(parent.path()), ["run"]);
    }

    #[test]
    fn leftovers_of_dead_writers_are_removed_and_live_ones_kept() {
        let parent = tempfile::tempdir().unwrap();
        let target = parent.path().join("run");
        for stale in [".run.tmp-999999-0", ".run.old-999999-3"] {
            fs::create_dir(parent.path().join(stale)).unwrap();
            fs::write(parent.path().join(stale).join("a.txt"), "stale").unwrap();
        }
        let live = parent.path().join(".run.tmp-1-7");
        fs::create_dir(&live).unwrap();
        let lock = lock_dir(&live).expect("folders can be locked here");
        let other = parent.path().join(".other.tmp-999999-0");
        fs::create_dir(&other).unwrap();
        write_folder(&target, &LETTERS, fill_with(&[("a.txt", "new")])).unwrap();
        assert_eq!(
            entries(parent.path()),
            [".other.tmp-999999-0", ".run.tmp-1-7", "run"]
        );
        drop(lock);
    }

    #[test]
    fn concurrent_writers_never_mix() {
        let parent = tempfile::tempdir().unwrap();
        let target = parent.path().join("run");
        std::thread::scope(|s| {
            for id in 0..4 {
                let target = &target;
                s.spawn(move || {
                    for round in 0..10 {
                        let text = format!("{id}-{round}");
                        let files = [("a.txt", text.as_str()), ("b.txt", &text), ("c.txt", &text)];
                        write_folder(target, &LETTERS, fill_with(&files)).unwrap();
                    }
                });
            }
        });
        let seen = snapshot(&target);
        assert_eq!(seen.len(), 3, "{seen:?}");
        assert!(seen.iter().all(|(_, t)| *t == seen[0].1), "mixed: {seen:?}");
        assert_eq!(entries(parent.path()), ["run"]);
    }

    #[test]
    fn files_stream_into_the_staging_folder_by_name_only() {
        let parent = tempfile::tempdir().unwrap();
        let target = parent.path().join("run");
        write_folder(&target, &LETTERS, |dir| {
            let mut a = dir.create("a.txt").map_err(io_err("create", dir.path()))?;
            a.write_all(b"streamed, ").unwrap();
            a.write_all(b"then synced").unwrap();
            a.finish().unwrap();
            dir.write("b.txt", b"whole").unwrap();
            for bad in ["", "../c.txt", "sub/c.txt", "/tmp/c.txt", ".."] {
                let e = dir.write(bad, b"x").unwrap_err();
                assert_eq!(e.kind(), io::ErrorKind::InvalidInput, "{bad:?}");
                assert!(dir.create(bad).is_err(), "{bad:?}");
            }
            Ok::<_, FolderError>(())
        })
        .unwrap();
        assert_eq!(
            snapshot(&target),
            [
                ("a.txt".into(), "streamed, then synced".into()),
                ("b.txt".into(), "whole".into())
            ]
        );
        assert_eq!(entries(parent.path()), ["run"]);
    }

    #[cfg(unix)]
    #[test]
    fn a_symbolic_link_is_followed() {
        let parent = tempfile::tempdir().unwrap();
        let real = parent.path().join("real");
        write_folder(&real, &LETTERS, fill_with(&[("a.txt", "old")])).unwrap();
        let link = parent.path().join("latest");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        write_folder(&link, &LETTERS, fill_with(&[("b.txt", "new")])).unwrap();
        assert!(fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(snapshot(&real), [("b.txt".into(), "new".into())]);
    }

    #[test]
    fn temp_file_sits_beside_the_target_and_is_hidden() {
        let tmp = temp_path(Path::new("out/fig5_references.png")).unwrap();
        assert_eq!(tmp.parent(), Some(Path::new("out")));
        let name = tmp.file_name().unwrap().to_string_lossy().into_owned();
        assert_eq!(
            name,
            format!(".fig5_references.png.tmp-{}", std::process::id())
        );
    }
}
