//! The scenario format: `format = 2` in every scenario this release writes
//! (`hst show`, `scenario.toml` of a run) and in the built-ins. A scenario
//! without the key (after `base` and `include` are resolved) is read as
//! written by an earlier release, format 1: the keys that format 2 added
//! take the values that format 1 meant, where the file does not set them:
//!
//! | key | format 1 (no `format` key) | format 2 default |
//! |---|---|---|
//! | `controller.estimator` | `"paper"` | `"kalman"` |
//! | `controller.smc.pressure_priority` | `false` | `true` |
//! | `controller.pressure_reference.torque_filter` | `"first-order"` | `"critically-damped"` |
//!
//! so a file of an earlier release runs as it ran then, and the migrated
//! table is format 2. Any other `format` is an error naming it.

use super::ScenarioError;

/// The format this release writes and reads natively.
pub const FORMAT: i64 = 2;

/// The keys format 2 added, with the value format 1 meant: (table path, key, value).
const FORMAT_1_MEANT: [(&[&str], &str, Meant); 3] = [
    (&["controller"], "estimator", Meant::Text("paper")),
    (
        &["controller", "smc"],
        "pressure_priority",
        Meant::Flag(false),
    ),
    (
        &["controller", "pressure_reference"],
        "torque_filter",
        Meant::Text("first-order"),
    ),
];

/// A value format 1 meant.
#[derive(Clone, Copy)]
enum Meant {
    Text(&'static str),
    Flag(bool),
}

impl Meant {
    fn value(self) -> toml::Value {
        match self {
            Self::Text(t) => toml::Value::String(t.to_string()),
            Self::Flag(b) => toml::Value::Boolean(b),
        }
    }
}

/// Brings a resolved scenario table to format [`FORMAT`] (module docs).
pub(super) fn migrate(table: &mut toml::Table, source_name: &str) -> Result<(), ScenarioError> {
    match table.get("format") {
        None => {
            for (path, key, value) in FORMAT_1_MEANT {
                let mut t = &mut *table;
                for part in path {
                    let entry = t
                        .entry(part.to_string())
                        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
                    match entry {
                        toml::Value::Table(inner) => t = inner,
                        // not a table: deserialisation names the key
                        _ => return Ok(()),
                    }
                }
                t.entry(key.to_string()).or_insert_with(|| value.value());
            }
            table.insert("format".into(), toml::Value::Integer(FORMAT));
            Ok(())
        }
        Some(toml::Value::Integer(FORMAT)) => Ok(()),
        Some(other) => Err(ScenarioError::Schema {
            source_name: source_name.to_string(),
            key: "format".into(),
            message: format!(
                "{other} is not a scenario format this release reads: {FORMAT} (what it \
                 writes), or no `format` key for a file of an earlier release"
            ),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn migrated(text: &str) -> Result<toml::Table, ScenarioError> {
        let mut t: toml::Table = text.parse().unwrap();
        migrate(&mut t, "f.toml").map(|()| t)
    }

    #[test]
    fn a_file_without_format_means_what_format_1_meant() {
        let t = migrated("[controller]\nkind = \"smc\"\n").unwrap();
        assert_eq!(t["format"].as_integer(), Some(2));
        assert_eq!(t["controller"]["estimator"].as_str(), Some("paper"));
        assert_eq!(t["controller"]["kind"].as_str(), Some("smc"));
        assert_eq!(
            t["controller"]["pressure_reference"]["torque_filter"].as_str(),
            Some("first-order")
        );
        // what the file sets stays
        let t = migrated("[controller]\nestimator = \"kalman\"\n").unwrap();
        assert_eq!(t["controller"]["estimator"].as_str(), Some("kalman"));
    }

    #[test]
    fn format_2_is_left_as_it_is_and_others_are_errors() {
        let t = migrated("format = 2\n").unwrap();
        assert!(!t.contains_key("controller"));
        for bad in ["format = 3", "format = 1", "format = \"2\""] {
            let e = migrated(bad).unwrap_err().to_string();
            assert!(e.contains("f.toml") && e.contains("`format`"), "{e}");
        }
    }
}
