//! The writes of hst that are not a finished file or folder appearing
//! whole (those are [`crate::atomic`]'s): folders created
//! ([`create_dir_all`]), a folder held against other processes
//! ([`FolderLock`]), a file that grows by whole records ([`AppendFile`]), a
//! scratch file removed when it is dropped ([`TempFile`]), and a leftover
//! removed ([`remove_file`]). Each says what a crash leaves. Besides, what
//! a folder holds ([`entry_names`]).
//!
//! Like [`crate::atomic::write_atomic`], they return the file system's
//! [`io::Error`]: the caller names the file in its own error.

use std::fs::{self, File, OpenOptions, TryLockError};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// Creates the folder `dir` and whichever of its parents are missing
/// ([`fs::create_dir_all`]); a folder that exists already is fine, and so is
/// an empty path (the current folder). A crash leaves some of the folders,
/// empty.
pub fn create_dir_all(dir: &Path) -> io::Result<()> {
    fs::create_dir_all(dir)
}

/// The names of the entries of the folder `dir`, sorted; none if it does
/// not exist.
pub fn entry_names(dir: &Path) -> io::Result<Vec<String>> {
    let entries = match fs::read_dir(dir) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Vec::new()),
        entries => entries?,
    };
    let mut names = entries
        .map(|e| e.map(|e| e.file_name().to_string_lossy().into_owned()))
        .collect::<io::Result<Vec<_>>>()?;
    names.sort();
    Ok(names)
}

/// Removes the file `path` (not a folder): a leftover that the caller knows
/// no one uses, such as the temporary or scratch file of a killed process in
/// a folder it holds ([`FolderLock`]).
pub fn remove_file(path: &Path) -> io::Result<()> {
    fs::remove_file(path)
}

/// A folder held by this process while the value lives: exclusively by one
/// writer, or shared among readers. The lock is the operating system's
/// advisory lock ([`File::try_lock`]) on the folder itself, so that no lock
/// file joins the folder's files; it binds only the holders that take it
/// (through this type), a lock taken through another opening of the folder
/// in the same process included. On a network file system it may hold only
/// among the processes of one machine. A crash releases it.
pub struct FolderLock {
    _folder: File,
}

/// Why [`FolderLock`] did not take a folder.
#[derive(Debug)]
pub enum LockError {
    /// Someone holds the folder in a way that excludes the lock asked for.
    InUse,
    /// The file system refused.
    Io {
        /// What failed: `open` (the folder) or `lock`.
        action: &'static str,
        /// The cause.
        source: io::Error,
    },
}

impl FolderLock {
    /// Holds `dir` alone, or tells that someone else holds it; never waits.
    pub fn try_exclusive(dir: &Path) -> Result<Self, LockError> {
        Self::take(dir, true)
    }

    /// Holds `dir` beside other shared holders, or tells that someone holds
    /// it alone; never waits.
    pub fn try_shared(dir: &Path) -> Result<Self, LockError> {
        Self::take(dir, false)
    }

    fn take(dir: &Path, exclusive: bool) -> Result<Self, LockError> {
        let folder = open_folder(dir).map_err(|source| LockError::Io {
            action: "open",
            source,
        })?;
        let taken = if exclusive {
            folder.try_lock()
        } else {
            folder.try_lock_shared()
        };
        match taken {
            Ok(()) => Ok(FolderLock { _folder: folder }),
            Err(TryLockError::WouldBlock) => Err(LockError::InUse),
            Err(TryLockError::Error(source)) => Err(LockError::Io {
                action: "lock",
                source,
            }),
        }
    }
}

/// A folder opened read-only, to be locked.
fn open_folder(dir: &Path) -> io::Result<File> {
    let mut options = OpenOptions::new();
    options.read(true);
    #[cfg(windows)]
    {
        use std::os::windows::fs::OpenOptionsExt;
        // FILE_FLAG_BACKUP_SEMANTICS: needed to open a folder.
        options.custom_flags(0x0200_0000);
    }
    options.open(dir)
}

/// A file that grows by whole records, from any thread: each
/// [`AppendFile::append`] writes its record at the end of the file
/// (`O_APPEND`) in one write to the kernel, under a mutex, so that records
/// never interleave and a killed process leaves at most a partial last
/// record, which its reader must expect. Not atomic: a file that must
/// appear whole is [`crate::atomic`]'s.
pub struct AppendFile {
    file: Mutex<File>,
}

impl AppendFile {
    /// Opens the file `path`, which must exist (what grows has been started,
    /// its header written whole), for appending.
    pub fn open(path: &Path) -> io::Result<Self> {
        let file = OpenOptions::new().append(true).open(path)?;
        Ok(AppendFile {
            file: Mutex::new(file),
        })
    }

    /// Appends `record` whole.
    pub fn append(&self, record: &[u8]) -> io::Result<()> {
        let mut f = self.file.lock().unwrap_or_else(|p| p.into_inner());
        f.write_all(record)
    }

    /// Syncs the file to the disk and closes it.
    pub fn sync(self) -> io::Result<()> {
        let file = self.file.into_inner().unwrap_or_else(|p| p.into_inner());
        file.sync_all()
    }
}

/// Tells the scratch files of one process apart.
static TEMP_SEQ: AtomicU64 = AtomicU64::new(0);

/// A scratch file, removed (best effort) when the value is dropped: data
/// spilled to disk while it is worked on (the sorted chunks of rows too
/// many to hold), never an output. It is `{prefix}-{pid}-{n}` in the folder
/// given, `n` counting the scratch files of the process. A killed process
/// leaves it behind, for the holder of the folder to remove
/// ([`remove_file`]).
pub struct TempFile {
    path: PathBuf,
}

impl TempFile {
    /// A new name in `dir`, `{prefix}-{pid}-{n}`; nothing is created yet
    /// (see [`TempFile::create`]), but the name is removed on drop.
    pub fn in_dir(dir: &Path, prefix: &str) -> Self {
        let n = TEMP_SEQ.fetch_add(1, Ordering::Relaxed);
        TempFile {
            path: dir.join(format!("{prefix}-{}-{n}", std::process::id())),
        }
    }

    /// Where the file is.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Creates the file (emptying a leftover of the same name) and opens it
    /// for writing, unbuffered. Read it back through [`TempFile::path`].
    pub fn create(&self) -> io::Result<File> {
        File::create(&self.path)
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    fn entries(dir: &Path) -> Vec<String> {
        entry_names(dir).unwrap()
    }

    #[test]
    fn folders_are_created_with_their_parents_and_an_existing_one_is_fine() {
        let dir = tempfile::tempdir().unwrap();
        let deep = dir.path().join("a").join("b");
        create_dir_all(&deep).unwrap();
        create_dir_all(&deep).unwrap();
        create_dir_all(Path::new("")).unwrap();
        assert!(deep.is_dir());
        let file = dir.path().join("file");
        fs::write(&file, "x").unwrap();
        assert!(create_dir_all(&file.join("below")).is_err());
    }

    #[test]
    fn an_exclusive_lock_excludes_every_other_and_shared_ones_each_other_not() {
        let dir = tempfile::tempdir().unwrap();
        let held = FolderLock::try_exclusive(dir.path()).unwrap();
        assert!(matches!(
            FolderLock::try_exclusive(dir.path()),
            Err(LockError::InUse)
        ));
        assert!(matches!(
            FolderLock::try_shared(dir.path()),
            Err(LockError::InUse)
        ));
        drop(held);
        let a = FolderLock::try_shared(dir.path()).unwrap();
        let _b = FolderLock::try_shared(dir.path()).unwrap();
        assert!(matches!(
            FolderLock::try_exclusive(dir.path()),
            Err(LockError::InUse)
        ));
        drop((a, _b));
        FolderLock::try_exclusive(dir.path()).unwrap();
        let missing = FolderLock::try_exclusive(&dir.path().join("missing"));
        assert!(matches!(missing, Err(LockError::Io { action: "open", .. })));
        assert!(entries(dir.path()).is_empty(), "no lock file");
    }

    #[test]
    fn records_are_appended_whole_from_any_thread() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("rows.csv");
        assert!(AppendFile::open(&path).is_err(), "a missing file");
        fs::write(&path, "header\n").unwrap();
        let file = AppendFile::open(&path).unwrap();
        std::thread::scope(|s| {
            for t in 0..4 {
                let file = &file;
                s.spawn(move || {
                    for i in 0..50 {
                        file.append(format!("{t},{i},{}\n", "x".repeat(100)).as_bytes())
                            .unwrap();
                    }
                });
            }
        });
        file.sync().unwrap();
        let text = fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 201);
        assert_eq!(lines[0], "header");
        assert!(lines[1..].iter().all(|l| l.len() > 100 && l.ends_with('x')));
    }

    #[test]
    fn a_scratch_file_is_removed_when_dropped_created_or_not() {
        let dir = tempfile::tempdir().unwrap();
        let a = TempFile::in_dir(dir.path(), ".rows.sort");
        let b = TempFile::in_dir(dir.path(), ".rows.sort");
        assert_ne!(a.path(), b.path());
        let name = a.path().file_name().unwrap().to_string_lossy().into_owned();
        let pid = std::process::id();
        assert!(name.starts_with(&format!(".rows.sort-{pid}-")), "{name}");
        assert!(entries(dir.path()).is_empty(), "nothing created yet");
        a.create().unwrap().write_all(b"spilled").unwrap();
        let mut back = String::new();
        File::open(a.path())
            .unwrap()
            .read_to_string(&mut back)
            .unwrap();
        assert_eq!(back, "spilled");
        assert_eq!(entries(dir.path()), [name]);
        drop((a, b));
        assert!(entries(dir.path()).is_empty());
    }

    #[test]
    fn a_file_is_removed_and_a_folder_is_not() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join(".runs.csv.tmp-1");
        fs::write(&file, "x").unwrap();
        remove_file(&file).unwrap();
        assert!(remove_file(&file).is_err());
        let sub = dir.path().join("sub");
        fs::create_dir(&sub).unwrap();
        assert!(remove_file(&sub).is_err());
        assert_eq!(entries(dir.path()), ["sub"]);
    }
}
