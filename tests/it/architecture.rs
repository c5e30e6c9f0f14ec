//! Architecture invariants, checked on the source text of the workspace.

use crate::common::rust_files;
use std::path::{Path, PathBuf};

/// What writes to the file system, as it appears in Rust source: the
/// writing calls and types of `std::fs` (and of `std::os::*::fs`), file
/// locks, and the calls of dependencies that write a file by its path.
/// Matched as text, each at the start of a word (so `AtomicFile::create`,
/// hst-io's, is not `File::create`). A file's blocking `.lock()` reads as a
/// mutex's and is not matched (it needs no writing open, but hst takes no
/// such lock outside hst-io); `.try_lock()` is, a mutex's too.
const WRITE_CALLS: &[&str] = &[
    "fs::write(",
    "File::create",
    "File::options(",
    "OpenOptions",
    "DirBuilder",
    "fs::create_dir",
    "fs::remove_",
    "fs::rename(",
    "fs::copy(",
    "fs::hard_link(",
    "fs::soft_link(",
    "fs::symlink(",
    "fs::symlink_file(",
    "fs::symlink_dir(",
    "set_permissions(",
    ".try_lock()",
    ".try_lock_shared()",
    ".lock_shared()",
    "fs::TryLockError",
    "flock(",
    "LockFileEx",
    "rustix::fs",
    "libc::open",
    "libc::creat",
    "libc::unlink",
    "libc::rename",
    "libc::mkdir",
    "Writer::from_path(",
    "BitMapBackend::new(",
    "SVGBackend::new(",
    ".persist(",
];

/// The names that a `use` of `std::fs` must not bring in (they would be
/// called without the `fs::` that [`WRITE_CALLS`] looks for).
const WRITE_NAMES: &[&str] = &[
    "write",
    "create_dir",
    "create_dir_all",
    "remove_file",
    "remove_dir",
    "remove_dir_all",
    "rename",
    "copy",
    "hard_link",
    "soft_link",
    "symlink",
    "set_permissions",
    "OpenOptions",
    "DirBuilder",
    "TryLockError",
];

fn is_word(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// Whether `line` holds `pattern` at the start of a word (a pattern that
/// starts with `.` matches anywhere).
fn holds(line: &str, pattern: &str) -> bool {
    line.match_indices(pattern).any(|(at, _)| {
        pattern.starts_with('.') || !line[..at].chars().next_back().is_some_and(is_word)
    })
}

/// The write calls in the non-test code of the Rust source `text`: (line,
/// what was found). The rule, a plain text scan:
///
/// - a line whose text starts with `//` (a comment or doc comment) is
///   skipped;
/// - a `#[cfg(test)]` line is skipped together with the item it marks when
///   that item is a `mod` with a body: from the attribute to the line where
///   the module's braces balance ([`item_end`]);
/// - any other line is flagged if it holds one of [`WRITE_CALLS`], or if it
///   starts a `use` of `fs::…` that names one of [`WRITE_NAMES`] (the `use`
///   read up to its `;`, over as many lines as it takes).
///
/// Aliases (`use std::fs as f`) and calls built by macros are not seen: the
/// scan guards against accidents, not against evasion.
fn write_calls(text: &str) -> Vec<(usize, String)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut found = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i].trim();
        if line == "#[cfg(test)]" {
            // the item it marks: the next line that is not an attribute
            let mut j = i + 1;
            while j < lines.len() && lines[j].trim_start().starts_with("#[") {
                j += 1;
            }
            let item = lines.get(j).map_or("", |l| l.trim());
            let is_mod = item.starts_with("mod ") || item.contains(" mod ");
            if is_mod && item.contains('{') {
                i = item_end(&lines, j);
                continue;
            }
        }
        if !line.starts_with("//") {
            if let Some(p) = WRITE_CALLS.iter().find(|p| holds(line, p)) {
                found.push((i + 1, format!("`{p}` in `{line}`")));
            } else if line.starts_with("use ") || line.starts_with("pub use ") {
                let end = (i..lines.len())
                    .find(|&k| lines[k].contains(';'))
                    .unwrap_or(i);
                let statement = lines[i..=end].join(" ");
                if statement.contains("fs::") {
                    let mut names = statement.split(|c: char| !is_word(c));
                    if let Some(n) = names.find(|n| WRITE_NAMES.contains(n)) {
                        found.push((i + 1, format!("`{n}` of `std::fs` in `{line}`")));
                    }
                }
            }
        }
        i += 1;
    }
    found
}

/// The line after the item that starts on line `start` of `lines`: the one
/// after the line where its braces balance, not counting the braces in
/// strings (raw ones too), character literals and comments.
fn item_end(lines: &[&str], start: usize) -> usize {
    let text: Vec<char> = lines[start..].join("\n").chars().collect();
    let at = |k: usize| text.get(k).copied().unwrap_or('\0');
    // the index after the next `end` from `from` (or the end of the text)
    let past = |from: usize, end: &str| {
        let end: Vec<char> = end.chars().collect();
        (from..text.len())
            .find(|&k| text[k..].starts_with(&end))
            .map_or(text.len(), |k| k + end.len())
    };
    let starts_word = |k: usize| k == 0 || !is_word(text[k - 1]);
    let mut depth = 0u32;
    let mut k = 0;
    while k < text.len() {
        k = match text[k] {
            '/' if at(k + 1) == '/' => past(k, "\n"),
            '/' if at(k + 1) == '*' => past(k + 2, "*/"),
            '"' => {
                let mut e = k + 1;
                while e < text.len() && text[e] != '"' {
                    e += if text[e] == '\\' { 2 } else { 1 };
                }
                e + 1
            }
            // r"…", r#"…"#, br"…"; not r#ident
            'r' if (starts_word(k) || (at(k - 1) == 'b' && starts_word(k - 1)))
                && matches!(at(k + 1), '"' | '#') =>
            {
                let hashes = text[k + 1..].iter().take_while(|&&c| c == '#').count();
                if at(k + 1 + hashes) == '"' {
                    past(k + 2 + hashes, &format!("\"{}", "#".repeat(hashes)))
                } else {
                    k + 1
                }
            }
            '\'' if at(k + 1) == '\\' => past(k + 2, "'"),
            '\'' if at(k + 2) == '\'' => k + 3,
            '{' => {
                depth += 1;
                k + 1
            }
            '}' if depth <= 1 => {
                let newlines = text[..k].iter().filter(|&&c| c == '\n').count();
                return start + newlines + 1;
            }
            '}' => {
                depth -= 1;
                k + 1
            }
            _ => k + 1,
        };
    }
    lines.len()
}

/// The source folders that must not write files: `src/` of every crate
/// under `crates/` but hst-io (the one that writes) and hst-testkit (test
/// code), of the Python bindings, and of the `hst` binary.
fn non_io_sources(repo: &Path) -> Vec<PathBuf> {
    let mut crates: Vec<PathBuf> = std::fs::read_dir(repo.join("crates"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let name = p.file_name().unwrap();
            name != "hst-io" && name != "hst-testkit" && p.join("src").is_dir()
        })
        .map(|p| p.join("src"))
        .collect();
    crates.sort();
    crates.push(repo.join("python/src"));
    crates.push(repo.join("src"));
    crates
}

/// **Only hst-io writes files**: every file or folder hst writes appears
/// through `hst_io::atomic` (finished files, folders swapped in whole) or
/// `hst_io::files` (folders created, a folder locked, appends, scratch
/// files, leftovers removed). Outside hst-io, the non-test code of the
/// library crates, the Python bindings and the binary calls none of the
/// write APIs of [`WRITE_CALLS`], by the rule of [`write_calls`]; tests
/// (`#[cfg(test)]` modules, `tests/`, benches, examples) may.
#[test]
fn only_hst_io_writes_files() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for dir in non_io_sources(repo) {
        rust_files(&dir, true, &mut files);
    }
    // the scan sees the crates that used to write, and the bindings
    for expected in [
        "crates/hst-campaign/src/sweep/store.rs",
        "crates/hst-campaign/src/sweep/sort.rs",
        "crates/hst-report/src/output.rs",
        "crates/hst-report/src/plot/files.rs",
        "crates/hst-fmu/src/package.rs",
        "python/src/lib.rs",
        "src/main.rs",
    ] {
        assert!(
            files.contains(&repo.join(expected)),
            "the scan misses {expected}"
        );
    }
    let mut offences = Vec::new();
    for file in &files {
        let text = std::fs::read_to_string(file).unwrap();
        let shown = file
            .strip_prefix(repo)
            .unwrap_or(file)
            .display()
            .to_string();
        for (line, what) in write_calls(&text) {
            offences.push(format!("{shown}:{line}: {what}"));
        }
    }
    assert!(
        offences.is_empty(),
        "only hst-io writes files (through hst_io::atomic or hst_io::files), \
         but {} lines of the {} files scanned write themselves:\n{}",
        offences.len(),
        files.len(),
        offences.join("\n")
    );
}

/// The rule of [`write_calls`] on a made-up file: what it flags, what it
/// skips.
#[test]
fn the_write_scan_flags_non_test_code_only() {
    let text = r##"//! Writes with `std::fs::write(path, bytes)` (a doc comment: skipped).
use std::fs::{self, File};
use std::fs::{read_to_string, remove_file};
use std::{
    fs::{self as f, remove_dir_all},
    io::Write,
};

pub fn save(path: &Path) -> std::io::Result<()> {
    std::fs::write(path, b"x")?;
    let f = AtomicFile::create(path)?; // hst-io's: fine
    hst_io::files::create_dir_all(path)?; // hst-io's: fine
    let g = File::create(path)?;
    let _ = self.rows.lock(); // a mutex: fine
    fs::create_dir_all(path)
}

#[cfg(test)]
mod tests {
    #[test]
    fn writes() {
        std::fs::write("a", format!("{{ {} \" }}}}", '{')).unwrap();
        let raw = r#"{ "{" "#; // }
        if true {
            std::fs::remove_file("a").unwrap(); /* } */
        }
    }
}

#[cfg(test)]
#[allow(unused)]
pub(crate) mod helpers {
    pub fn make<'a>(_: &'a str) { std::fs::create_dir("d").unwrap(); }
}

#[cfg(test)]
fn not_a_module() { OpenOptions::new(); }

fn after_the_tests() { std::fs::rename("a", "b").unwrap(); }
"##;
    let lines: Vec<usize> = write_calls(text).into_iter().map(|(l, _)| l).collect();
    assert_eq!(lines, [3, 4, 10, 13, 15, 37, 39], "{:?}", write_calls(text));
    assert!(write_calls(text)[2].1.contains("`fs::write(`"));
}
