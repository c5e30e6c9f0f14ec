//! How hst reads its input files (scenarios, their includes, sweep specs)
//! and words what is wrong with their TOML: the one bounded reader
//! ([`read_text`]), its limit, and [`TomlError`].
//!
//! Only regular files are read (a symbolic link to one is followed): a
//! directory, FIFO, device or socket is refused before it is opened (a FIFO
//! would block, a device such as `/dev/zero` never end), and the file
//! opened is checked again. At most [`MAX_FILE_BYTES`] are read, so a file
//! that grows while it is read is bounded too. A file that is not TOML is
//! never echoed: a TOML error names the line, the column and the parser's
//! message (which holds at most the offending token, such as a duplicate
//! key), never the source line; what a message quotes is kept on one line
//! ([`printable`]).

use std::borrow::Cow;
use std::fmt;
use std::fs::{self, File, OpenOptions};
use std::io::{self, Read};
use std::path::Path;

/// The largest input file hst reads, in bytes (1 MiB).
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// The longest parser message a [`TomlError`] keeps, in characters; a
/// longer one (a huge key) is cut.
const MAX_MESSAGE_CHARS: usize = 512;

/// Why an input file was not read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// A directory, FIFO, device or socket.
    #[error("not a regular file ({0})")]
    NotRegular(&'static str),
    /// More than [`MAX_FILE_BYTES`].
    #[error("larger than {} MiB, the limit of an input file", MAX_FILE_BYTES >> 20)]
    TooLarge,
    /// Not UTF-8.
    #[error("not UTF-8 text")]
    NotUtf8,
    /// The file system's error (missing, no permission, …).
    #[error("{0}")]
    Io(#[from] io::Error),
}

/// The text of the regular file `path`, at most [`MAX_FILE_BYTES`], UTF-8.
pub fn read_text(path: &Path) -> Result<String, ReadError> {
    regular(&fs::metadata(path)?)?;
    let file = open_no_wait(path)?;
    // The file opened may not be the one looked at.
    let meta = file.metadata()?;
    regular(&meta)?;
    if meta.len() > MAX_FILE_BYTES {
        return Err(ReadError::TooLarge);
    }
    let mut bytes = Vec::new();
    file.take(MAX_FILE_BYTES + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(ReadError::TooLarge);
    }
    String::from_utf8(bytes).map_err(|_| ReadError::NotUtf8)
}

/// The regular file `path` opened for streaming (no size limit: the reader
/// bounds what it keeps), checked as [`read_text`] checks.
pub fn open_regular(path: &Path) -> Result<File, ReadError> {
    regular(&fs::metadata(path)?)?;
    let file = open_no_wait(path)?;
    regular(&file.metadata()?)?;
    Ok(file)
}

/// Opens for reading without waiting for a writer, should `path` have
/// become a FIFO since it was looked at (no effect on a regular file).
#[cfg(unix)]
fn open_no_wait(path: &Path) -> io::Result<File> {
    use std::os::unix::fs::OpenOptionsExt;
    OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
}

/// Opens for reading.
#[cfg(not(unix))]
fn open_no_wait(path: &Path) -> io::Result<File> {
    OpenOptions::new().read(true).open(path)
}

/// Ok for a regular file, else what it is.
fn regular(meta: &fs::Metadata) -> Result<(), ReadError> {
    let t = meta.file_type();
    if t.is_file() {
        return Ok(());
    }
    Err(ReadError::NotRegular(if t.is_dir() {
        "a directory"
    } else {
        special_kind(&t)
    }))
}

/// What a file that is neither regular nor a directory is.
#[cfg(unix)]
fn special_kind(t: &fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "a special file"
    }
}

/// What a file that is neither regular nor a directory is.
#[cfg(not(unix))]
fn special_kind(_: &fs::FileType) -> &'static str {
    "a special file"
}

/// What is wrong with TOML text, worded the one way hst words it: `line L,
/// column C: key `k`: message` (each part when known). The message is the
/// parser's or the deserialiser's, on one line; it never quotes the source
/// line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TomlError {
    /// 1-based line and column (in characters) where the parser stopped.
    pub position: Option<(usize, usize)>,
    /// The dotted key the error is about, if known.
    pub key: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl TomlError {
    /// The error `error` of parsing (or deserialising) `text`.
    pub fn new(error: &toml::de::Error, text: &str) -> Self {
        Self {
            position: error.span().map(|s| position(text, s.start)),
            key: None,
            message: toml_message(error),
        }
    }

    /// The same, about the dotted `key` (none if empty or `.`, serde's
    /// root), kept [`printable`].
    pub fn with_key(mut self, key: &str) -> Self {
        if !key.is_empty() && key != "." {
            self.key = Some(printable(key).into_owned());
        }
        self
    }
}

impl fmt::Display for TomlError {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        if let Some((line, column)) = self.position {
            write!(f, "line {line}, column {column}: ")?;
        }
        if let Some(key) = &self.key {
            write!(f, "key `{key}`: ")?;
        }
        f.write_str(&self.message)
    }
}

impl std::error::Error for TomlError {}

/// The message of a TOML error alone (no position, no source line), its
/// lines joined and [`printable`], at most [`MAX_MESSAGE_CHARS`]; never
/// empty (the parser has none for some characters, such as a NUL in a
/// comment).
pub fn toml_message(error: &toml::de::Error) -> String {
    let lines: Vec<&str> = error
        .message()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    let joined = printable(&lines.join("; ")).into_owned();
    match joined.char_indices().nth(MAX_MESSAGE_CHARS) {
        Some((cut, _)) => format!("{}…", &joined[..cut]),
        None if joined.is_empty() => "not valid TOML here".into(),
        None => joined,
    }
}

/// `text` with its control characters (line breaks, escapes, NUL …)
/// escaped as Rust writes them (`\n`, `\u{1b}`), so that a name or value
/// quoted in a message keeps it on one line and cannot redraw a terminal.
pub fn printable(text: &str) -> Cow<'_, str> {
    if !text.chars().any(char::is_control) {
        return Cow::Borrowed(text);
    }
    Cow::Owned(
        text.chars()
            .map(|c| {
                if c.is_control() {
                    c.escape_debug().to_string()
                } else {
                    c.to_string()
                }
            })
            .collect(),
    )
}

/// The 1-based line and column (in characters) of byte offset `byte`.
fn position(text: &str, byte: usize) -> (usize, usize) {
    let before = &text.as_bytes()[..byte.min(text.len())];
    let line_start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |i| i + 1);
    let line = before[..line_start].iter().filter(|&&b| b == b'\n').count() + 1;
    // Characters: every byte but UTF-8 continuation bytes.
    let column = before[line_start..]
        .iter()
        .filter(|&&b| b & 0xC0 != 0x80)
        .count()
        + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn syntax(text: &str) -> TomlError {
        let e = text.parse::<toml::Table>().unwrap_err();
        TomlError::new(&e, text)
    }

    #[test]
    fn a_syntax_error_names_line_and_column_but_not_the_line() {
        let e = syntax("a = 1\nsecret line one\n");
        assert_eq!(e.position, Some((2, 8)));
        let text = e.to_string();
        assert!(text.starts_with("line 2, column 8: "), "{text}");
        assert!(!text.contains("secret") && !text.contains('\n'), "{text}");
        // columns count characters, as the parser's own message does
        assert_eq!(syntax("k = \"é\" x").position, Some((1, 9)));
        // at the end of the text
        assert_eq!(syntax("a = ").position.map(|p| p.0), Some(1));
        // the parser says nothing about a NUL in a comment
        let nul = syntax("a = 1\n# \0\n");
        assert_eq!(nul.to_string(), "line 2, column 3: not valid TOML here");
    }

    #[test]
    fn a_duplicate_key_is_the_only_token_quoted_and_a_huge_one_is_cut() {
        let text = syntax("k = 1\nk = 2\n").to_string();
        assert!(text.contains("duplicate key `k`"), "{text}");
        let key = "k".repeat(5000);
        let e = syntax(&format!("{key} = 1\n{key} = 2\n"));
        assert!(
            e.message.chars().count() <= MAX_MESSAGE_CHARS + 1,
            "{}",
            e.message
        );
        assert!(e.message.ends_with('…'));
    }

    #[test]
    fn control_characters_in_quoted_names_are_escaped() {
        assert_eq!(printable("a\nb\u{1b}[2J\tc é"), "a\\nb\\u{1b}[2J\\tc é");
        assert!(matches!(printable("plain é"), Cow::Borrowed(_)));
        let e = syntax("\"a\\u001bb\" = 1\n\"a\\u001bb\" = 2\n");
        assert_eq!(e.message, "duplicate key `a\\u{1b}b` in document root");
        // a line break in a key reads as one between the parser's lines
        let e = syntax("\"a\\nb\" = 1\n\"a\\nb\" = 2\n");
        assert_eq!(e.message, "duplicate key `a; b` in document root");
        assert_eq!(e.with_key("x\ny").key.as_deref(), Some("x\\ny"));
    }

    #[test]
    fn a_key_is_named_unless_it_is_the_root() {
        let e = syntax("[a\n");
        assert_eq!(e.clone().with_key(".").key, None);
        assert_eq!(e.clone().with_key("").key, None);
        let text = e.with_key("vary.x").to_string();
        assert!(
            text.starts_with("line 1, column 3: key `vary.x`: "),
            "{text}"
        );
    }

    #[test]
    fn the_reader_refuses_what_is_not_a_regular_file_of_bounded_size() {
        let dir = tempfile::tempdir().unwrap();
        let dir_err = read_text(dir.path()).unwrap_err();
        assert_eq!(dir_err.to_string(), "not a regular file (a directory)");
        let p = dir.path().join("big.toml");
        fs::write(&p, vec![b'#'; MAX_FILE_BYTES as usize + 1]).unwrap();
        assert!(matches!(read_text(&p), Err(ReadError::TooLarge)));
        fs::write(&p, vec![b'#'; MAX_FILE_BYTES as usize]).unwrap();
        assert_eq!(read_text(&p).unwrap().len(), MAX_FILE_BYTES as usize);
        fs::write(&p, b"a = \"\xff\"").unwrap();
        assert_eq!(read_text(&p).unwrap_err().to_string(), "not UTF-8 text");
        let missing = read_text(&dir.path().join("nope.toml")).unwrap_err();
        assert!(matches!(missing, ReadError::Io(_)), "{missing}");
    }

    #[cfg(unix)]
    #[test]
    fn the_reader_refuses_devices_and_fifos_without_blocking() {
        let zero = read_text(Path::new("/dev/zero")).unwrap_err();
        assert_eq!(zero.to_string(), "not a regular file (a character device)");
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("fifo.toml");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        assert!(made.unwrap().success());
        assert_eq!(
            read_text(&fifo).unwrap_err().to_string(),
            "not a regular file (a FIFO)"
        );
        // opened after it was looked at: no writer, yet no wait
        let file = open_no_wait(&fifo).unwrap();
        assert!(matches!(
            regular(&file.metadata().unwrap()),
            Err(ReadError::NotRegular("a FIFO"))
        ));
    }
}
