//! The scenario format: `format = 3` in every scenario this release writes
//! (`hst show`, `scenario.toml` of a run) and in the built-ins. A scenario
//! whose `format` (after `base` and `include` are resolved) is older, or
//! that has none (a file written before the key existed: format 1), gets
//! for every default that changed after its format the value its format
//! meant, where the file does not set the key:
//!
//! | key | format 1 (no `format` key) | format 2 | format 3 default |
//! |---|---|---|---|
//! | `controller.estimator` | `"paper"` | `"kalman"` | `"kalman"` |
//! | `controller.smc.pressure_priority` | `false` | `true` | `true` |
//! | `controller.pressure_reference.torque_filter` | `"first-order"` | `"critically-damped"` | `"critically-damped"` |
//! | `controller.smc.lambda_p_per_s` | 30 | 30 | 113.13 |
//! | `controller.smc.lambda_m_per_s` | 20 | 20 | 24.306 |
//! | `controller.smc.eta_p_bar_per_s2` | 20000 | 20000 | 28694 |
//! | `controller.smc.eta_m_rad_per_s3` | 50 | 50 | 33.082 |
//! | `controller.smc.boundary_layer_p_bar_per_s` | 200 | 200 | 149.50 |
//! | `controller.smc.boundary_layer_m_rad_per_s2` | 5 | 5 | 4.5296 |
//!
//! (format 3: the sliding-mode gains of `gains/smc-observer.toml` as tuned
//! for the Kalman front end became the defaults), so a file of an earlier
//! release runs as it ran then, and the migrated table is format 3. Any
//! other `format` is an error naming it.

use crate::ScenarioError;
use hst_core::smc::{SmcConfig, Switching};

/// The format this release writes and reads natively.
pub const FORMAT: i64 = 3;

/// The defaults that changed, each with the format that changed it and the
/// value every earlier format meant: (changed in, table path, key, value).
const CHANGED: [(i64, &[&str], &str, Meant); 9] = [
    (2, &["controller"], "estimator", Meant::Text("paper")),
    (2, SMC, "pressure_priority", Meant::Flag(false)),
    (
        2,
        &["controller", "pressure_reference"],
        "torque_filter",
        Meant::Text("first-order"),
    ),
    (
        3,
        SMC,
        "lambda_p_per_s",
        Meant::Number(PAPER.lambda_p_per_s),
    ),
    (
        3,
        SMC,
        "lambda_m_per_s",
        Meant::Number(PAPER.lambda_m_per_s),
    ),
    (3, SMC, "eta_p_bar_per_s2", Meant::Number(PAPER.eta_p / 1e5)),
    (3, SMC, "eta_m_rad_per_s3", Meant::Number(PAPER.eta_m)),
    (
        3,
        SMC,
        "boundary_layer_p_bar_per_s",
        Meant::Number(PAPER_PHI.0 / 1e5),
    ),
    (
        3,
        SMC,
        "boundary_layer_m_rad_per_s2",
        Meant::Number(PAPER_PHI.1),
    ),
];

/// The paper's sliding-mode gains (`hst_core`'s [`SmcConfig::PAPER`]):
/// the hand-chosen gains formats 1 and 2 meant.
const PAPER: SmcConfig = SmcConfig::PAPER;

/// The boundary layer (Φ_P in Pa/s, Φ_M in rad/s²) of [`PAPER`].
const PAPER_PHI: (f64, f64) = match PAPER.switching {
    Switching::BoundaryLayer { phi_p, phi_m } => (phi_p, phi_m),
    _ => panic!("the paper's sliding-mode gains have a boundary layer"),
};

const SMC: &[&str] = &["controller", "smc"];

/// A value an earlier format meant.
#[derive(Clone, Copy)]
enum Meant {
    Text(&'static str),
    Flag(bool),
    Number(f64),
}

impl Meant {
    fn value(self) -> toml::Value {
        match self {
            Self::Text(t) => toml::Value::String(t.to_string()),
            Self::Flag(b) => toml::Value::Boolean(b),
            Self::Number(x) => toml::Value::Float(x),
        }
    }
}

/// What a scenario of format `format` (1: no `format` key) meant where this
/// release's defaults differ, as `--set` overrides (`key=value`): a
/// built-in with these overrides runs as it ran in that format.
pub fn defaults_of_format(format: i64) -> Vec<String> {
    CHANGED
        .iter()
        .filter(|(changed_in, ..)| *changed_in > format)
        .map(|(_, path, key, meant)| format!("{}.{key}={}", path.join("."), meant.value()))
        .collect()
}

/// Brings a resolved scenario table to format [`FORMAT`] (module docs).
pub(super) fn migrate(table: &mut toml::Table, source_name: &str) -> Result<(), ScenarioError> {
    let format = match table.get("format") {
        None => 1,
        Some(toml::Value::Integer(f)) if (2..=FORMAT).contains(f) => *f,
        Some(other) => {
            return Err(ScenarioError::Schema {
                source_name: source_name.to_string(),
                key: "format".into(),
                message: format!(
                    "{other} is not a scenario format this release reads: 2 to {FORMAT} \
                     ({FORMAT} is what it writes), or no `format` key for a file of an \
                     earlier release"
                ),
            })
        }
    };
    for (changed_in, path, key, meant) in CHANGED {
        if changed_in <= format {
            continue;
        }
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
        t.entry(key.to_string()).or_insert_with(|| meant.value());
    }
    table.insert("format".into(), toml::Value::Integer(FORMAT));
    Ok(())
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
        assert_eq!(t["format"].as_integer(), Some(3));
        assert_eq!(t["controller"]["estimator"].as_str(), Some("paper"));
        assert_eq!(
            t["controller"]["smc"]["eta_m_rad_per_s3"].as_float(),
            Some(50.0)
        );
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
    fn format_2_gets_the_gains_it_meant_format_3_is_left_as_it_is() {
        let t = migrated("format = 2\n").unwrap();
        assert_eq!(t["format"].as_integer(), Some(3));
        assert_eq!(
            t["controller"]["smc"]["lambda_p_per_s"].as_float(),
            Some(30.0)
        );
        assert!(!t["controller"]
            .as_table()
            .unwrap()
            .contains_key("estimator"));
        let t = migrated("format = 3\n").unwrap();
        assert!(!t.contains_key("controller"));
    }

    #[test]
    fn the_overrides_of_a_format_are_what_it_meant() {
        assert_eq!(defaults_of_format(1).len(), CHANGED.len());
        assert_eq!(
            defaults_of_format(2)[0],
            "controller.smc.lambda_p_per_s=30.0"
        );
        assert!(defaults_of_format(FORMAT).is_empty());
    }

    #[test]
    fn other_formats_are_errors() {
        for bad in ["format = 4", "format = 1", "format = \"2\""] {
            let e = migrated(bad).unwrap_err().to_string();
            assert!(e.contains("f.toml") && e.contains("`format`"), "{e}");
        }
    }
}
