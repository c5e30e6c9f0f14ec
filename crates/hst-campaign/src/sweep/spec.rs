//! The spec of a campaign as written: [`SweepSpec`], its `[vary]` table
//! ([`Vary`]) and the distributions ([`Variation`]), parsed with serde; a
//! malformed spec is an error naming the spec, the line, the column and the
//! key (worded as [`TomlError`], never quoting the line). The
//! format is described in `docs/campaigns.md`.
//!
//! A distribution is serde's externally tagged enum: a table with exactly
//! one key, the distribution's name. The scenario keys in `[vary]` may be
//! written as quoted dotted keys or as nested tables, in any mix, so each
//! table of `[vary]` is read as a [`Node`] and told apart when it is read
//! (where its errors get its line and key): a table with a key that names a
//! distribution, or whose only value is an array, is a distribution; one
//! whose values are all tables holds further keys. The keys keep the order
//! of the spec (the columns of `runs.csv`, the mixed radix of the grid),
//! which the `toml` crate's own tables do not.

use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt;

use super::SweepError;
use hst_io::input::{toml_message, TomlError};

/// The built-in sweeps (`sweeps/*.toml`, embedded): name, spec text.
pub const BUILTIN_SWEEPS: [(&str, &str); 5] = [
    (
        "paper-box-smc-observer",
        include_str!("../../../../sweeps/paper-box-smc-observer.toml"),
    ),
    (
        "paper-box-smc",
        include_str!("../../../../sweeps/paper-box-smc.toml"),
    ),
    (
        "paper-box-inverse-dynamics",
        include_str!("../../../../sweeps/paper-box-inverse-dynamics.toml"),
    ),
    (
        "paper-box-super-twisting",
        include_str!("../../../../sweeps/paper-box-super-twisting.toml"),
    ),
    (
        "paper-box-pi-scheduled",
        include_str!("../../../../sweeps/paper-box-pi-scheduled.toml"),
    ),
];

/// The spec text of a built-in sweep.
pub fn builtin_sweep(name: &str) -> Option<&'static str> {
    hst_scenario::named(&BUILTIN_SWEEPS, name)
}

/// A sweep spec as written (the format: `docs/campaigns.md`).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// What the campaign is for.
    #[serde(default)]
    pub description: String,
    /// A built-in scenario name or a file, relative to the spec's folder.
    pub scenario: String,
    /// A closed-loop kind whose shipped tuned gains go on the scenario.
    #[serde(default)]
    pub controller: Option<String>,
    /// Draws per grid point (default 1).
    #[serde(default)]
    pub runs: Option<u64>,
    /// The campaign seed.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Fixed overrides, `key=value` as `hst run --set`.
    #[serde(default)]
    pub set: Vec<String>,
    /// The varied keys.
    #[serde(default)]
    pub vary: Vary,
    /// Upper bounds on metrics.
    #[serde(default)]
    pub bounds: BTreeMap<String, f64>,
}

fn default_seed() -> u64 {
    1
}

impl SweepSpec {
    /// Parses a spec; errors name `source_name`, the line, the column and
    /// the key.
    pub fn from_toml(text: &str, source_name: &str) -> Result<Self, SweepError> {
        serde_path_to_error::deserialize(toml::Deserializer::new(text)).map_err(|e| {
            let key = e.path().to_string();
            SweepError::Spec {
                source_name: source_name.to_string(),
                message: TomlError::new(e.inner(), text).with_key(&key).to_string(),
            }
        })
    }
}

/// How a varied key takes its values: a table with one key, the name of
/// the distribution (serde's externally tagged enum). A parsed spec holds
/// valid ones only (finite bounds in order, a grid of scalars).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variation {
    /// `{ uniform = [lo, hi] }`, lo ≤ hi.
    #[serde(deserialize_with = "pair")]
    Uniform {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// `{ log_uniform = [lo, hi] }`, 0 < lo ≤ hi: uniform in ln x.
    #[serde(deserialize_with = "pair")]
    LogUniform {
        /// Lower end, > 0.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// `{ normal = [mean, std] }`, std ≥ 0.
    #[serde(deserialize_with = "pair")]
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation, ≥ 0.
        std: f64,
    },
    /// `{ grid = [v, …] }`: every value, as written (numbers, strings,
    /// booleans).
    Grid(Vec<toml::Value>),
}

/// `[a, b]`, exactly two numbers.
fn pair<'de, D: Deserializer<'de>>(d: D) -> Result<(f64, f64), D::Error> {
    let [a, b] = <[f64; 2]>::deserialize(d)?;
    Ok((a, b))
}

/// The distributions as written: name (as serde names the variant), argument.
const FORMS: [(&str, &str); 4] = [
    ("uniform", "[lo, hi]"),
    ("log_uniform", "[lo, hi]"),
    ("normal", "[mean, std]"),
    ("grid", "[v, ...]"),
];

/// `{ uniform = [lo, hi] }, … or { grid = [v, ...] }`, for messages.
fn forms() -> String {
    let forms: Vec<String> = FORMS
        .iter()
        .map(|(name, arg)| format!("{{ {name} = {arg} }}"))
        .collect();
    let (last, rest) = forms.split_last().expect("FORMS is not empty");
    format!("{} or {last}", rest.join(", "))
}

impl Variation {
    /// The distribution written as `{ name = arg }`, or why it is none.
    fn from_written(name: &str, arg: toml::Value) -> Result<Self, String> {
        let written = format!("{name} = {arg}");
        let table = toml::Table::from_iter([(name.to_string(), arg)]);
        let variation: Variation = toml::Value::Table(table.clone())
            .try_into()
            .map_err(|e| format!("{written}: {}", toml_message(&e)))?;
        if let (Variation::Grid(_), Some(toml::Value::Array(values))) =
            (&variation, table.get(name))
        {
            // As written: toml's values pass a date on as a string.
            for v in values {
                check_grid_value(v).map_err(|m| format!("{written}: {m}"))?;
            }
        }
        variation.check().map_err(|m| format!("{written}: {m}"))?;
        Ok(variation)
    }

    /// Bounds in order, a grid with values.
    fn check(&self) -> Result<(), String> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        match *self {
            Variation::Uniform { lo, hi } if !finite(&[lo, hi]) || lo > hi => {
                Err("needs finite lo ≤ hi".into())
            }
            Variation::LogUniform { lo, hi } if !finite(&[lo, hi]) || lo <= 0.0 || lo > hi => {
                Err("needs finite 0 < lo ≤ hi".into())
            }
            Variation::Normal { mean, std } if !finite(&[mean, std]) || std < 0.0 => {
                Err("needs a finite mean and std ≥ 0".into())
            }
            Variation::Grid(ref values) if values.is_empty() => {
                Err("needs at least one value".into())
            }
            _ => Ok(()),
        }
    }
}

/// A grid value is a finite number, a string or a boolean.
fn check_grid_value(v: &toml::Value) -> Result<(), String> {
    match v {
        toml::Value::Float(f) if !f.is_finite() => Err(format!("grid value {f}: must be finite")),
        toml::Value::Array(_) | toml::Value::Table(_) | toml::Value::Datetime(_) => Err(format!(
            "grid value {v}: must be a number, string or boolean"
        )),
        _ => Ok(()),
    }
}

/// `[vary]`: dotted scenario keys and their distributions, in the order of
/// the spec; each key once.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(try_from = "Node")]
pub struct Vary(pub Vec<(String, Variation)>);

impl TryFrom<Node> for Vary {
    type Error = String;

    fn try_from(node: Node) -> Result<Self, String> {
        match node {
            Node::Table(Table::Keys(entries)) => {
                let mut vary = Vary::default();
                vary.add("", entries)?;
                Ok(vary)
            }
            Node::Table(Table::Variation(_)) => Err(
                "[vary] holds scenario keys, e.g. \"truth.scale.vehicle_mass_kg\" = { uniform = [0.9, 1.3] }".into(),
            ),
            Node::Value(v) => Err(format!("is {v}, not a table")),
        }
    }
}

impl Vary {
    /// Adds the keys of a table of `[vary]` whose dotted key is `prefix`.
    fn add(&mut self, prefix: &str, entries: Vec<(String, Table)>) -> Result<(), String> {
        for (key, table) in entries {
            let name = if prefix.is_empty() {
                key
            } else {
                format!("{prefix}.{key}")
            };
            match table {
                Table::Keys(entries) => self.add(&name, entries)?,
                Table::Variation(v) => {
                    if self.0.iter().any(|(n, _)| *n == name) {
                        return Err(format!("`{name}` is given twice"));
                    }
                    self.0.push((name, v));
                }
            }
        }
        Ok(())
    }
}

/// A value in `[vary]`, as it is read.
enum Node {
    /// A table: a distribution or further keys.
    Table(Table),
    /// Anything else.
    Value(toml::Value),
}

/// A table in `[vary]`.
enum Table {
    /// Further scenario keys (a dotted key written as nested tables), in
    /// the order of the spec.
    Keys(Vec<(String, Table)>),
    /// A distribution.
    Variation(Variation),
}

impl Table {
    /// Tells a table read as `entries` apart (see the module documentation).
    fn of(entries: Vec<(String, Node)>) -> Result<Self, String> {
        let names_one = entries.iter().any(|(k, _)| is_distribution(k));
        let array_only = matches!(
            entries.as_slice(),
            [(_, Node::Value(toml::Value::Array(_)))]
        );
        if names_one || array_only {
            let mut entries = entries.into_iter();
            return match (entries.next(), entries.next()) {
                (Some((name, Node::Value(arg))), None) => {
                    Variation::from_written(&name, arg).map(Table::Variation)
                }
                _ => Err(format!(
                    "a distribution is a table with exactly one key: {}",
                    forms()
                )),
            };
        }
        if entries.is_empty() {
            return Err(format!("an empty table: expected {}", forms()));
        }
        entries
            .into_iter()
            .map(|(k, node)| match node {
                Node::Table(t) => Ok((k, t)),
                Node::Value(v) => Err(format!("`{k}` = {v}: expected a distribution, {}", forms())),
            })
            .collect::<Result<_, _>>()
            .map(Table::Keys)
    }
}

/// Whether `key` is the name of a distribution.
fn is_distribution(key: &str) -> bool {
    FORMS.iter().any(|(name, _)| *name == key)
}

impl<'de> Deserialize<'de> for Node {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(NodeVisitor)
    }
}

struct NodeVisitor;

impl<'de> Visitor<'de> for NodeVisitor {
    type Value = Node;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "a distribution, {}", forms())
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Node, A::Error> {
        let mut entries = Vec::new();
        while let Some(key) = map.next_key::<String>()? {
            // The argument of a distribution is read as it is.
            let node = if is_distribution(&key) {
                Node::Value(map.next_value()?)
            } else {
                map.next_value()?
            };
            entries.push((key, node));
        }
        // Told apart here, so that an error gets the table's line and key.
        Table::of(entries)
            .map(Node::Table)
            .map_err(de::Error::custom)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Node, A::Error> {
        Deserialize::deserialize(de::value::SeqAccessDeserializer::new(seq)).map(Node::Value)
    }

    fn visit_bool<E>(self, v: bool) -> Result<Node, E> {
        Ok(Node::Value(v.into()))
    }

    fn visit_i64<E>(self, v: i64) -> Result<Node, E> {
        Ok(Node::Value(v.into()))
    }

    fn visit_f64<E>(self, v: f64) -> Result<Node, E> {
        Ok(Node::Value(v.into()))
    }

    fn visit_str<E>(self, v: &str) -> Result<Node, E> {
        Ok(Node::Value(v.into()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(body: &str) -> Result<SweepSpec, String> {
        SweepSpec::from_toml(&format!("scenario = \"paper\"\n{body}"), "s.toml")
            .map_err(|e| e.to_string())
    }

    fn vary(body: &str) -> Vec<(String, Variation)> {
        parse(body).unwrap_or_else(|e| panic!("{e}")).vary.0
    }

    #[test]
    fn the_four_distributions_parse_as_written() {
        let v = vary(
            r#"
[vary]
"a.b" = { uniform = [0.8, 1.5] }
"c" = { log_uniform = [1, 3] }
"d" = { normal = [0.1, 0.0] }
"e" = { grid = [4096, "sign", true, 0.5] }
"#,
        );
        assert_eq!(
            v,
            [
                ("a.b".into(), Variation::Uniform { lo: 0.8, hi: 1.5 }),
                ("c".into(), Variation::LogUniform { lo: 1.0, hi: 3.0 }),
                (
                    "d".into(),
                    Variation::Normal {
                        mean: 0.1,
                        std: 0.0
                    }
                ),
                (
                    "e".into(),
                    Variation::Grid(vec![4096.into(), "sign".into(), true.into(), 0.5.into()])
                ),
            ]
        );
        // every name of FORMS is a variant
        for (name, _) in FORMS {
            let arg = if name == "grid" { "[1]" } else { "[1, 2]" };
            let v = vary(&format!("[vary]\nk = {{ {name} = {arg} }}\n"));
            assert_eq!(v.len(), 1, "{name}");
        }
    }

    #[test]
    fn dotted_keys_quoted_bare_or_nested_keep_the_order_of_the_spec() {
        let v = vary(
            r#"
[vary]
"z.quoted" = { grid = [1] }
y.bare.key = { grid = [2] }
[vary.x.nested]
b = { grid = [3] }
a = { grid = [4] }
[vary.w]
inline = { v = { grid = [5] } }
"#,
        );
        let names: Vec<&str> = v.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            [
                "z.quoted",
                "y.bare.key",
                "x.nested.b",
                "x.nested.a",
                "w.inline.v"
            ]
        );
        assert!(vary("").is_empty());
    }

    #[test]
    fn bad_input_names_the_line_the_column_the_key_and_the_reason() {
        let m = "key `vary.truth.scale.vehicle_mass_kg`";
        let k = "[vary]\n\"truth.scale.vehicle_mass_kg\"";
        let cases: Vec<(String, &str)> = vec![
            (format!("{k} = {{ unifrom = [0.8, 1.5] }}"), "line 3, column 33: KEY: unifrom = [0.8, 1.5]: unknown variant `unifrom`, expected one of `uniform`, `log_uniform`, `normal`, `grid`"),
            (format!("{k} = {{ uniform = [1.5, 0.8] }}"), "line 3, column 33: KEY: uniform = [1.5, 0.8]: needs finite lo ≤ hi"),
            (format!("{k} = {{ uniform = [inf, 1.1] }}"), "line 3, column 33: KEY: uniform = [inf, 1.1]: needs finite lo ≤ hi"),
            (format!("{k} = {{ log_uniform = [0.0, 2.0] }}"), "line 3, column 33: KEY: log_uniform = [0.0, 2.0]: needs finite 0 < lo ≤ hi"),
            (format!("{k} = {{ normal = [0.1, -0.1] }}"), "line 3, column 33: KEY: normal = [0.1, -0.1]: needs a finite mean and std ≥ 0"),
            (format!("{k} = {{ uniform = [0.8] }}"), "line 3, column 33: KEY: uniform = [0.8]: invalid length 1, expected an array of length 2"),
            (format!("{k} = {{ uniform = [0.8, 1.5, 2.0] }}"), "line 3, column 33: KEY: uniform = [0.8, 1.5, 2.0]: invalid length 3"),
            (format!("{k} = {{ uniform = 0.8 }}"), "line 3, column 33: KEY: uniform = 0.8: invalid type: floating point `0.8`, expected an array of length 2"),
            (format!("{k} = {{ uniform = [\"a\", \"b\"] }}"), "line 3, column 33: KEY: uniform = [\"a\", \"b\"]: invalid type: string \"a\", expected f64"),
            (format!("{k} = {{ uniform = {{ lo = 0.8, hi = 1.5 }} }}"), "line 3, column 33: KEY: uniform = { hi = 1.5, lo = 0.8 }: invalid type: map, expected an array of length 2"),
            (format!("{k} = {{ uniform = [0.8, 1.5], grid = [1.0] }}"), "line 3, column 33: KEY: a distribution is a table with exactly one key: { uniform = [lo, hi] }, { log_uniform = [lo, hi] }, { normal = [mean, std] } or { grid = [v, ...] }"),
            (format!("{k} = {{}}"), "line 3, column 33: KEY: an empty table: expected { uniform"),
            (format!("{k} = 1.1"), "line 2, column 1: key `vary`: `truth.scale.vehicle_mass_kg` = 1.1: expected a distribution, { uniform = [lo, hi] }, { log_uniform = [lo, hi] }, { normal = [mean, std] } or { grid = [v, ...] }"),
            (format!("{k} = \"x\""), "line 2, column 1: key `vary`: `truth.scale.vehicle_mass_kg` = \"x\": expected a distribution"),
            (format!("{k} = {{ grid = [] }}"), "line 3, column 33: KEY: grid = []: needs at least one value"),
            (format!("{k} = {{ grid = 0.001 }}"), "line 3, column 33: KEY: grid = 0.001: invalid type: floating point `0.001`, expected a sequence"),
            (format!("{k} = {{ grid = [[0.001]] }}"), "line 3, column 33: KEY: grid = [[0.001]]: grid value [0.001]: must be a number, string or boolean"),
            (format!("{k} = {{ grid = [{{ a = 1 }}] }}"), "line 3, column 33: KEY: grid = [{ a = 1 }]: grid value { a = 1 }: must be a number, string or boolean"),
            (format!("{k} = {{ grid = [1979-05-27] }}"), "line 3, column 33: KEY: grid = [1979-05-27]: grid value"),
            (format!("{k} = {{ grid = [nan] }}"), "line 3, column 33: KEY: grid = [nan]: grid value NaN: must be finite"),
            ("[vary.truth.scale]\nvehicle_mass_kg = { unifrom = [0.8, 1.5] }".into(), "line 3, column 19: KEY: unifrom = [0.8, 1.5]: unknown variant `unifrom`"),
            ("[vary.truth.scale]\nvehicle_mass_kg = 1.0".into(), "line 2, column 1: key `vary.truth.scale`: `vehicle_mass_kg` = 1.0: expected a distribution"),
            ("[vary.truth]\nscale = { vehicle_mass_kg = { uniform = [0.9, 1.1] }, uniform = [1, 2] }".into(), "line 3, column 9: key `vary.truth.scale`: a distribution is a table with exactly one key"),
            ("[vary.truth]".into(), "line 2, column 1: key `vary.truth`: an empty table"),
            (format!("{k} = {{ uniform = [0.9, 1.1] }}\n[vary.truth.scale]\nvehicle_mass_kg = {{ grid = [1.0] }}"), "line 2, column 1: key `vary`: `truth.scale.vehicle_mass_kg` is given twice"),
            ("[vary]".into(), "line 2, column 1: key `vary`: an empty table"),
            ("vary = { uniform = [0.8, 1.5] }".into(), "line 2, column 8: key `vary`: [vary] holds scenario keys, e.g. \"truth.scale.vehicle_mass_kg\" = { uniform = [0.9, 1.3] }"),
            ("vary = 3".into(), "line 2, column 8: key `vary`: is 3, not a table"),
            ("runz = 10".into(), "line 2, column 1: key `runz`: unknown field `runz`, expected one of `description`, `scenario`, `controller`, `runs`, `seed`, `set`, `vary`, `bounds`"),
            ("[bounds]\nomega_err_max_rad_s = \"x\"".into(), "line 3, column 23: key `bounds.omega_err_max_rad_s`: invalid type: string \"x\", expected f64"),
            ("seed = -1".into(), "line 2, column 8: key `seed`: invalid value: integer `-1`, expected u64"),
            ("[vary".into(), "line 2, column 6: invalid table header"),
        ];
        for (body, expected) in &cases {
            let msg = parse(body).expect_err(body);
            let expected = format!("s.toml: {}", expected.replace("KEY", m));
            assert!(
                msg.starts_with(&expected),
                "{body}:\n{msg}\nexpected\n{expected}"
            );
        }
    }
}
