//! Architecture invariant: the library crates word their errors in their
//! own terms and name no command-line flag; the `hst` binary (`src/`) says
//! a remedy with its flags (ARCHITECTURE.md, "Library errors ... name no
//! command-line flag").
//!
//! The rule checked: no string literal in `crates/*/src/**/*.rs` (but
//! `crates/hst-ffi`, whose text is C's) or `python/src/**/*.rs` holds `--`
//! followed by an ASCII letter. Comments (doc comments too) are not string
//! literals and are not read. Test code is left out by one rule: a line
//! that is exactly `#[cfg(test)]` (at the start of the line) followed by a
//! line `mod NAME {` (or `pub mod`, `pub(…) mod`) opens a test module,
//! skipped up to the first line that is exactly `}` (rustfmt closes a
//! top-level module there); any other top-level `#[cfg(test)]` fails the
//! check, to be looked at.

use crate::common::rust_files;
use std::path::{Path, PathBuf};

/// Literals that may hold `--x`, each with why (none today).
const ALLOWED: &[(&str, &str)] = &[];

/// The files the rule holds for.
fn library_sources(root: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    let mut crates: Vec<PathBuf> = std::fs::read_dir(root.join("crates"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("src").is_dir() && !p.ends_with("hst-ffi"))
        .collect();
    crates.sort();
    for c in crates {
        rust_files(&c.join("src"), false, &mut files);
    }
    rust_files(&root.join("python/src"), false, &mut files);
    files
}

/// `text` with its test modules blanked (lines kept, so that line numbers
/// hold), or the line of a `#[cfg(test)]` the rule does not know.
fn without_tests(text: &str) -> Result<String, usize> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < lines.len() {
        if lines[i] == "#[cfg(test)]" {
            let opens_module = lines.get(i + 1).is_some_and(|l| {
                // `mod NAME {`, perhaps `pub mod` or `pub(…) mod`
                let l = match l.strip_prefix("pub") {
                    Some(rest) => rest.split_once(' ').map_or("", |(_, r)| r),
                    None => l,
                };
                l.strip_prefix("mod ")
                    .and_then(|rest| rest.strip_suffix(" {"))
                    .is_some_and(|name| name.chars().all(|c| c.is_alphanumeric() || c == '_'))
            });
            if !opens_module {
                return Err(i + 1);
            }
            while i < lines.len() && lines[i] != "}" {
                out.push('\n');
                i += 1;
            }
        } else {
            out.push_str(lines[i]);
        }
        out.push('\n');
        i += 1;
    }
    Ok(out)
}

/// The string literals of Rust source `text`: (line of their first
/// character, their text as written, escapes and all). Comments, char
/// literals and lifetimes are stepped over.
fn string_literals(text: &str) -> Vec<(usize, String)> {
    let c: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let (mut i, mut line) = (0, 1);
    let ident = |ch: char| ch.is_alphanumeric() || ch == '_';
    while i < c.len() {
        let prev_ident = i > 0 && ident(c[i - 1]);
        match c[i] {
            '\n' => {
                line += 1;
                i += 1;
            }
            '/' if c.get(i + 1) == Some(&'/') => {
                while i < c.len() && c[i] != '\n' {
                    i += 1;
                }
            }
            '/' if c.get(i + 1) == Some(&'*') => {
                let mut depth = 0;
                while i < c.len() {
                    if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                        depth += 1;
                        i += 2;
                    } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                        depth -= 1;
                        i += 2;
                        if depth == 0 {
                            break;
                        }
                    } else {
                        line += usize::from(c[i] == '\n');
                        i += 1;
                    }
                }
            }
            '\'' => {
                // a char literal ('x', '\n', '\u{..}', '"'), else a lifetime
                if c.get(i + 1) == Some(&'\\') {
                    i += 2;
                    while i < c.len() && c[i] != '\'' {
                        i += 1;
                    }
                    i += 1;
                } else if c.get(i + 2) == Some(&'\'') {
                    i += 3;
                } else {
                    i += 1;
                }
            }
            'r' | 'b' | 'c' if !prev_ident => {
                // a raw string: [bc]?r#*"…"#*
                let mut j = i + usize::from(c[i] != 'r');
                if c.get(j) != Some(&'r') {
                    // b"…" or c"…": an ordinary string after its prefix
                    if c[i] != 'r' && c.get(i + 1) == Some(&'"') {
                        i += 1;
                    } else {
                        i += 1;
                        while i < c.len() && ident(c[i]) {
                            i += 1;
                        }
                    }
                    continue;
                }
                j += 1;
                let hashes = c[j..].iter().take_while(|&&h| h == '#').count();
                if c.get(j + hashes) != Some(&'"') {
                    i += 1;
                    while i < c.len() && ident(c[i]) {
                        i += 1;
                    }
                    continue;
                }
                let start = j + hashes + 1;
                let mut k = start;
                while k < c.len()
                    && !(c[k] == '"'
                        && c[k + 1..]
                            .iter()
                            .take(hashes)
                            .filter(|&&h| h == '#')
                            .count()
                            == hashes)
                {
                    k += 1;
                }
                let s: String = c[start..k.min(c.len())].iter().collect();
                out.push((line, s.clone()));
                line += s.matches('\n').count();
                i = k + 1 + hashes;
            }
            '"' => {
                let mut k = i + 1;
                while k < c.len() && c[k] != '"' {
                    k += if c[k] == '\\' { 2 } else { 1 };
                }
                let s: String = c[i + 1..k.min(c.len())].iter().collect();
                out.push((line, s.clone()));
                line += s.matches('\n').count();
                i = k + 1;
            }
            ch if ident(ch) => {
                while i < c.len() && ident(c[i]) {
                    i += 1;
                }
            }
            _ => i += 1,
        }
    }
    out
}

/// The lines where `literal` (from `line`) holds `--` and a letter.
fn flags_in(line: usize, literal: &str) -> Vec<usize> {
    let b = literal.as_bytes();
    let mut lines: Vec<usize> = (0..b.len().saturating_sub(2))
        .filter(|&k| b[k] == b'-' && b[k + 1] == b'-' && b[k + 2].is_ascii_alphabetic())
        .map(|k| line + literal[..k].matches('\n').count())
        .collect();
    lines.dedup();
    lines
}

#[test]
fn library_crates_name_no_command_line_flag() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let files = library_sources(root);
    assert!(
        files.len() > 50,
        "{} files: the walk missed the crates",
        files.len()
    );
    let mut found = Vec::new();
    let (mut literals, mut scanned) = (0, 0);
    for path in &files {
        let rel = path.strip_prefix(root).unwrap().display().to_string();
        let text = std::fs::read_to_string(path).unwrap();
        let code = without_tests(&text).unwrap_or_else(|line| {
            panic!(
                "{rel}:{line}: #[cfg(test)] not followed by `mod NAME {{`: the rule here \
                 (module docs) does not know where its test code ends"
            )
        });
        scanned += 1;
        for (line, literal) in string_literals(&code) {
            literals += 1;
            if ALLOWED.iter().any(|(text, _)| literal.contains(text)) {
                continue;
            }
            for at in flags_in(line, &literal) {
                let source = text.lines().nth(at - 1).unwrap_or_default().trim();
                found.push(format!("{rel}:{at}: {source}"));
            }
        }
    }
    assert!(
        literals > 1000,
        "{literals} string literals in {scanned} files: the lexer is off"
    );
    assert!(
        found.is_empty(),
        "library string literals that name a command-line flag (word them in the library's \
         terms, and say the flag in src/commands/):\n{}",
        found.join("\n")
    );
}

#[test]
fn the_lexer_finds_strings_and_skips_comments_chars_and_tests() {
    let src = r####"
// "--comment" in a comment
/* "--block" /* nested "--x" */ */
fn f<'a>(x: &'a str) -> char { let q = '"'; let e = '\''; x.len(); q }
const A: &str = "plain --flag";
const B: &str = r#"raw "--quoted" "#;
const C: &[u8] = b"bytes --b";
const D: &str = "escaped \" --after \\";
const E: &str = "a \
    --continued --twice";
#[cfg(test)]
mod tests {
    const T: &str = "--in-a-test";
}
const F: &str = "--last";
"####;
    let code = without_tests(src).unwrap();
    let lits = string_literals(&code);
    let texts: Vec<&str> = lits.iter().map(|(_, s)| s.as_str()).collect();
    assert_eq!(
        texts,
        [
            "plain --flag",
            r#"raw "--quoted" "#,
            "bytes --b",
            r#"escaped \" --after \\"#,
            "a \\\n    --continued --twice",
            "--last"
        ]
    );
    let flagged: Vec<usize> = lits.iter().flat_map(|(l, s)| flags_in(*l, s)).collect();
    assert_eq!(flagged, [5, 6, 7, 8, 10, 15]);
    assert_eq!(
        without_tests("#[cfg(test)]\nfn only_in_tests() {}\n"),
        Err(1)
    );
}
