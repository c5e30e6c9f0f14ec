//! Where a scenario's TOML comes from and how its layers combine: a text
//! or file, `base = "..."` (a built-in) and `include = [...]` (files, or the
//! shipped `"gains:<kind>"`) resolved into one table, further layers on top
//! ([`ScenarioSource::with_tuned_gains`]), then `key=value` overrides; the
//! result deserialised, validated and its files read ([`ScenarioSource::build`]).
//!
//! Files are read through [`hst_io::input`]: regular files only, of at most
//! [`MAX_FILE_BYTES`](hst_io::input::MAX_FILE_BYTES), never echoed when they
//! are not TOML. An include is a path relative to the folder of the file
//! that names it, or absolute; it may leave that folder (`../shared.toml`,
//! gains kept for several projects). One scenario is made of at most
//! [`MAX_SCENARIO_LAYERS`] layers (itself, every `base` and `include`,
//! nested, in all), nested at most [`MAX_INCLUDE_DEPTH`] deep. The CSV
//! files a layer names (`reference.csv`, `controller.inputs_csv`) are
//! relative to its folder too (`files.rs`).

use crate::builtin::{builtin, tuned_gains, TUNED_GAINS};
use crate::files::resolve_file_keys;
use crate::{ControllerKind, Scenario, ScenarioError};
use hst_io::input::{read_text, toml_message, TomlError};
use std::path::{Path, PathBuf};

/// The most layers one scenario is made of, in all: its own text and every
/// `base` and `include` (files and built-ins), nested ones included.
pub const MAX_SCENARIO_LAYERS: usize = 64;

/// How deep `base` and `include` may nest.
pub const MAX_INCLUDE_DEPTH: usize = 8;

/// The most parts of an override's dotted key: no scenario key is nearly
/// as deep, and a table nested deeper than the TOML parser allows would
/// only be built (and dropped) recursively.
const MAX_KEY_PARTS: usize = 16;

/// The error of a key of the TOML table that cannot be read (`base`, `include`).
fn schema_error(source_name: &str, key: &str, message: &str) -> ScenarioError {
    ScenarioError::Schema {
        source_name: source_name.to_string(),
        key: key.to_string(),
        message: message.to_string(),
    }
}

/// The error of an include (`include` as resolved) that cannot be read.
fn include_error(source_name: &str, include: &str, reason: String) -> ScenarioError {
    ScenarioError::Include {
        source_name: source_name.to_string(),
        include: include.to_string(),
        reason,
    }
}

/// Layers `from` onto `into`: tables merge key by key (recursively), any
/// other value of `from` replaces the one in `into`.
fn merge_tables(into: &mut toml::Table, from: toml::Table) {
    for (k, v) in from {
        match (into.get_mut(&k), v) {
            (Some(toml::Value::Table(a)), toml::Value::Table(b)) => merge_tables(a, b),
            (_, v) => {
                into.insert(k, v);
            }
        }
    }
}

fn parse_table(text: &str, source_name: &str) -> Result<toml::Table, ScenarioError> {
    text.parse::<toml::Table>()
        .map_err(|e| ScenarioError::Syntax {
            source_name: source_name.to_string(),
            error: TomlError::new(&e, text),
        })
}

/// Counts one more layer of a scenario; the error's reason past
/// [`MAX_SCENARIO_LAYERS`].
fn count_layer(layers: &mut usize) -> Result<(), String> {
    *layers += 1;
    if *layers > MAX_SCENARIO_LAYERS {
        return Err(format!(
            "more than {MAX_SCENARIO_LAYERS} files and built-ins in one scenario \
             (itself, base and include, nested, in all)"
        ));
    }
    Ok(())
}

/// Resolves `base = "..."` (a built-in) and `include = [...]` (files
/// relative to `dir`, or `"gains:<kind>"`) into one table: base first, then
/// the includes in order, then the table's own keys. `layers` counts the
/// layers of the scenario read so far.
fn resolve(
    mut table: toml::Table,
    source_name: &str,
    dir: Option<&Path>,
    depth: usize,
    layers: &mut usize,
) -> Result<toml::Table, ScenarioError> {
    if depth > MAX_INCLUDE_DEPTH {
        return Err(schema_error(
            source_name,
            "base/include",
            &format!("nested more than {MAX_INCLUDE_DEPTH} deep (a cycle?)"),
        ));
    }
    if let Some(dir) = dir {
        resolve_file_keys(&mut table, dir);
    }
    let mut resolved = toml::Table::new();
    if let Some(base) = table.remove("base") {
        let toml::Value::String(base) = base else {
            return Err(schema_error(
                source_name,
                "base",
                "must be the name of a built-in scenario (a string)",
            ));
        };
        let text = builtin(&base).ok_or_else(|| ScenarioError::UnknownBase {
            source_name: source_name.to_string(),
            base: base.clone(),
        })?;
        count_layer(layers).map_err(|m| schema_error(source_name, "base", &m))?;
        resolved = resolve(parse_table(text, &base)?, &base, None, depth + 1, layers)?;
    }
    if let Some(include) = table.remove("include") {
        let list = match include {
            toml::Value::Array(a) => a,
            _ => {
                return Err(schema_error(
                    source_name,
                    "include",
                    "must be a list of file paths or \"gains:<kind>\"",
                ))
            }
        };
        for item in list {
            let toml::Value::String(item) = item else {
                return Err(schema_error(
                    source_name,
                    "include",
                    "every entry must be a string",
                ));
            };
            let (text, name, sub_dir) = if let Some(kind) = item.strip_prefix("gains:") {
                let fail = |reason| include_error(source_name, &item, reason);
                count_layer(layers).map_err(fail)?;
                let text = tuned_gains(kind).ok_or_else(|| {
                    fail(format!(
                        "no shipped gains for `{kind}` (one of {})",
                        TUNED_GAINS.map(|(k, _)| k).join(", ")
                    ))
                })?;
                (text.to_string(), item.clone(), None)
            } else {
                let path = dir
                    .map(|d| d.join(&item))
                    .unwrap_or_else(|| PathBuf::from(&item));
                let name = path.display().to_string();
                let fail = |reason| include_error(source_name, &name, reason);
                count_layer(layers).map_err(fail)?;
                let text = read_text(&path).map_err(|e| fail(e.to_string()))?;
                let parent = path.parent().map(Path::to_path_buf);
                (text, name, parent)
            };
            let t = resolve(
                parse_table(&text, &name)?,
                &name,
                sub_dir.as_deref(),
                depth + 1,
                layers,
            )?;
            merge_tables(&mut resolved, t);
        }
    }
    merge_tables(&mut resolved, table);
    Ok(resolved)
}

/// A scenario's TOML with `base` and `include` resolved, before overrides
/// and validation: further layers (tuned gains) can go on top.
#[derive(Clone, Debug)]
pub struct ScenarioSource {
    name: String,
    table: toml::Table,
}

impl ScenarioSource {
    /// From TOML text; `dir` is where relative includes are looked up.
    /// The text is the first of the scenario's layers (see the module
    /// documentation for the limits).
    pub fn from_toml(text: &str, name: &str, dir: Option<&Path>) -> Result<Self, ScenarioError> {
        let mut table = resolve(parse_table(text, name)?, name, dir, 0, &mut 1)?;
        crate::format::migrate(&mut table, name)?;
        Ok(Self {
            name: name.to_string(),
            table,
        })
    }

    /// A built-in scenario by name.
    pub fn builtin(name: &str) -> Option<Result<Self, ScenarioError>> {
        builtin(name).map(|text| Self::from_toml(text, name, None))
    }

    /// A scenario file (a regular file of at most
    /// [`MAX_FILE_BYTES`](hst_io::input::MAX_FILE_BYTES)).
    pub fn file(path: &Path) -> Result<Self, ScenarioError> {
        Self::file_named(path, &path.display().to_string())
    }

    /// A scenario file whose errors name it `name` (as another file wrote
    /// its path, say), not by its path.
    pub fn file_named(path: &Path, name: &str) -> Result<Self, ScenarioError> {
        let text = read_text(path).map_err(|e| ScenarioError::Read {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Self::from_toml(&text, name, path.parent())
    }

    /// A scenario as a user names it: a built-in name, else a file path.
    /// Returns the short name (the built-in's, or the file's stem: for output
    /// folders and tables) and the source.
    pub fn from_arg(arg: &str) -> Result<(String, Self), ScenarioError> {
        if let Some(result) = Self::builtin(arg) {
            return Ok((arg.to_string(), result?));
        }
        let path = Path::new(arg);
        if !path.exists() {
            return Err(ScenarioError::NotFound {
                arg: arg.to_string(),
            });
        }
        let name = path
            .file_stem()
            .map_or_else(|| "scenario".into(), |s| s.to_string_lossy().into_owned());
        Ok((name, Self::file(path)?))
    }

    /// The name errors are prefixed with.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Puts the shipped tuned gains of `kind` on top (what `hst compare` runs).
    pub fn with_tuned_gains(&self, kind: ControllerKind) -> Result<Self, ScenarioError> {
        let mut out = self.clone();
        let mut layer = toml::Table::new();
        layer.insert("kind".into(), toml::Value::String(kind.name().into()));
        let mut controller = toml::Table::new();
        controller.insert("controller".into(), toml::Value::Table(layer));
        if let Some(text) = tuned_gains(kind.name()) {
            let name = format!("gains:{}", kind.name());
            let gains = resolve(parse_table(text, &name)?, &name, None, 1, &mut 1)?;
            merge_tables(&mut out.table, gains);
        }
        merge_tables(&mut out.table, controller);
        Ok(out)
    }

    /// Applies the overrides (`key=value`: a dotted key, the value parsed as
    /// TOML, a bare word as a string), deserialises, validates, and reads
    /// the files the scenario names ([`Scenario::load_files`]).
    pub fn build(&self, overrides: &[String]) -> Result<Scenario, ScenarioError> {
        let mut table = self.table.clone();
        for o in overrides {
            apply_override(&mut table, o)?;
        }
        let source_name = &self.name;
        let mut scenario: Scenario = serde_path_to_error::deserialize(toml::Value::Table(table))
            .map_err(|e| ScenarioError::Schema {
                source_name: source_name.to_string(),
                key: e.path().to_string(),
                message: toml_message(e.inner()),
            })?;
        scenario.validate(source_name)?;
        scenario.load_files(source_name)?;
        Ok(scenario)
    }
}

/// Applies one `key=value` override to the table.
fn apply_override(table: &mut toml::Table, arg: &str) -> Result<(), ScenarioError> {
    let bad = |reason: &str| ScenarioError::Override {
        arg: arg.to_string(),
        reason: reason.to_string(),
    };
    let (key, raw) = arg
        .split_once('=')
        .ok_or_else(|| bad("expected key=value"))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(|p| p.is_empty()) {
        return Err(bad("the key is empty"));
    }
    if key.split('.').count() > MAX_KEY_PARTS {
        return Err(bad(&format!(
            "the key has more than {MAX_KEY_PARTS} parts (no scenario key is that deep)"
        )));
    }
    // The value parsed as TOML; a bare word that is not TOML is a string.
    let value = match format!("v = {}", raw.trim()).parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").ok_or_else(|| bad("no value"))?,
        Err(_) => toml::Value::String(raw.trim().to_string()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    let mut cur = table;
    for p in &parts[..parts.len() - 1] {
        let entry = cur
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = match entry {
            toml::Value::Table(t) => t,
            _ => return Err(bad(&format!("`{p}` is not a table"))),
        };
    }
    cur.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}
