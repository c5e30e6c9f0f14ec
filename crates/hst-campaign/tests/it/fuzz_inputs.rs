//! Property-based tests of every text hst reads: scenario TOML, `key=value`
//! overrides (`--set`) and sweep specs. Whatever the input, building it
//! gives a valid scenario or spec, or a clear error (one line, naming the
//! source and a key or a line and column, never quoting the source line):
//! no panic, no abort, no hang. Building never runs a simulation.
//!
//! The inputs are near-valid (the built-in scenarios, gains and specs
//! mutated; documents of real keys with random values; deep nesting; huge
//! numbers; NaN and infinity as numbers and as strings) or junk. Each test
//! prints its case count; the count is proptest's, `PROPTEST_CASES` (256
//! by default):
//!
//! ```text
//! PROPTEST_CASES=100000 cargo test --release -p hst-campaign --test it fuzz_inputs -- --nocapture
//! ```

use hst_campaign::sweep::{Sweep, SweepError, BUILTIN_SWEEPS, METRIC_NAMES};
use hst_io::input::MAX_FILE_BYTES;
use hst_scenario::{ControllerKind, Scenario, ScenarioError, ScenarioSource, BUILTIN, TUNED_GAINS};
use proptest::prelude::*;
use proptest::sample::{select, Index};
use proptest::test_runner::{Config, TestCaseError, TestRunner};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// The slowest a single case may be: building is milliseconds, a hang is not.
const SLOWEST_CASE: Duration = Duration::from_secs(10);

/// The name a fuzzed scenario or spec is built under.
const SOURCE: &str = "fuzz.toml";

/// Every scenario key with a value it takes, from the resolved built-ins
/// (every key of every section, as `hst show` prints it).
fn scenario_keys() -> &'static [(String, String)] {
    static KEYS: OnceLock<Vec<(String, String)>> = OnceLock::new();
    KEYS.get_or_init(|| {
        let mut keys = Vec::new();
        for (name, _) in BUILTIN {
            let sc = Scenario::builtin(name, &[]).unwrap().unwrap();
            let table: toml::Table = sc.to_toml().parse().unwrap();
            leaves("", &table, &mut keys);
        }
        keys.sort();
        keys.dedup();
        keys
    })
}

/// The leaves of `table` as (dotted key, value as TOML text).
fn leaves(prefix: &str, table: &toml::Table, out: &mut Vec<(String, String)>) {
    for (k, v) in table {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) => leaves(&key, t, out),
            other => out.push((key, other.to_string())),
        }
    }
}

/// Words the scenario's enumerations take (beside the controller kinds),
/// and some they do not.
const OTHER_WORDS: &[&str] = &[
    "control-oriented",
    "two-line",
    "constant",
    "governed",
    "rk4",
    "dopri5",
    "sign",
    "boundary-layer",
    "none",
    "tracking-observer",
    "difference",
    "extra-leakage",
    "load-torque-step",
    "shaft-locked",
    "sensor-stuck",
    "sensor-dropout",
    "sensor-offset",
    "pressure-a",
    "pressure-b",
    "encoder",
    "pump-angle",
    "motor-angle",
    "pump-speed",
    "paper",
    "nominal",
    "gains:smc",
    "gains:lqr",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "infinity",
    "1e999",
    "",
    " ",
    "é",
    "line\nbreak",
    "\u{1b}[2J",
    "nul\0",
];

/// Words to put where the scenario takes a name: the controller kinds and
/// [`OTHER_WORDS`].
fn words() -> Vec<&'static str> {
    let kinds = ControllerKind::CLOSED_LOOP
        .into_iter()
        .chain([ControllerKind::OpenLoop]);
    kinds
        .map(ControllerKind::name)
        .chain(OTHER_WORDS.iter().copied())
        .collect()
}

/// Text that breaks TOML, or nearly does.
const FRAGMENTS: &[&str] = &[
    "[",
    "]",
    "[[",
    "]]",
    "=",
    "\"",
    "'",
    "'''",
    "\"\"\"",
    "{",
    "}",
    ",",
    ".",
    "#",
    "\n",
    "\r\n",
    "\t",
    "\\",
    "\\u",
    "\0",
    "nan",
    "inf",
    "-inf",
    "+nan",
    "1e999",
    "-1e999",
    "1e-999",
    "99999999999999999999999",
    "-9223372036854775809",
    "0x",
    "0b2",
    "1__0",
    "1979-05-27T07:32:00Z",
    "07:32:00",
    "true",
    "tru",
    "[plant]",
    "[[disturbance]]",
    "[controller.smc]",
    "base = \"paper\"",
    "include = [\"gains:smc\"]",
    "include = []",
    "[vary]",
    "[bounds]",
    "a.b.c",
    "\"a\" = 1",
    "duration_s = 1.0",
    "🚜",
    "\u{feff}",
    "\u{202e}",
];

/// A TOML value as text: every type, extreme numbers, NaN and infinity as
/// numbers and as strings, nested arrays and inline tables.
fn toml_value() -> BoxedStrategy<String> {
    let leaf = prop_oneof![
        any::<i64>().prop_map(|i| i.to_string()),
        (-3i64..5000).prop_map(|i| i.to_string()),
        any::<f64>().prop_map(float_text),
        select(vec![
            "0.0",
            "-0.0",
            "1e-320",
            "1e308",
            "1.7976931348623157e308",
            "nan",
            "+inf",
            "-inf",
            "1e999",
            "99999999999999999999",
            "0.5",
            "1.0",
            "1.5",
            "2.0",
            "-1.0",
        ])
        .prop_map(str::to_string),
        any::<bool>().prop_map(|b| b.to_string()),
        select(words()).prop_map(quoted),
        "\\PC{0,12}".prop_map(quoted),
        Just("1979-05-27T07:32:00Z".to_string()),
    ];
    leaf.prop_recursive(4, 32, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(|v| format!("[{}]", v.join(", "))),
            prop::collection::vec((select(TABLE_KEYS), inner), 0..4).prop_map(|v| {
                let body: Vec<String> = v.into_iter().map(|(k, v)| format!("{k} = {v}")).collect();
                format!("{{ {} }}", body.join(", "))
            }),
        ]
    })
    .boxed()
}

/// Keys of the inline tables in the scenario (segments, disturbances,
/// faults) and some that are none.
const TABLE_KEYS: &[&str] = &[
    "from_s",
    "to_s",
    "omega_rad_s",
    "kind",
    "at_s",
    "torque_nm",
    "sensor",
    "offset",
    "coefficient_m3_per_s_pa",
    "uniform",
    "grid",
    "normal",
    "log_uniform",
    "x",
];

/// `s` as a TOML string (or quoted key).
fn quoted(s: impl Into<String>) -> String {
    toml::Value::String(s.into()).to_string()
}

/// A float as TOML writes it (`nan`, `inf`, always with a point or exponent).
fn float_text(f: f64) -> String {
    if f.is_nan() {
        "nan".into()
    } else if f.is_infinite() {
        if f > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{f:?}")
    }
}

/// A value for `key` near its own (`value`): itself, scaled, negated, zero.
fn near_value(value: String) -> BoxedStrategy<String> {
    let number = value.parse::<f64>().ok();
    match number {
        Some(v) => prop_oneof![
            Just(value),
            select(vec![
                0.0, -1.0, 0.5, 0.999, 1.001, 2.0, 10.0, 1e6, 1e300, 1e-300
            ])
            .prop_map(move |f| float_text(v * f)),
        ]
        .boxed(),
        None => Just(value).boxed(),
    }
}

/// A scenario key: a real one (mostly), one with a typo, or junk.
fn key() -> BoxedStrategy<String> {
    let keys = scenario_keys();
    prop_oneof![
        8 => select(keys).prop_map(|(k, _)| k),
        1 => (select(keys), any::<Index>()).prop_map(|((k, _), i)| {
            let mut chars: Vec<char> = k.chars().collect();
            let at = i.index(chars.len());
            chars.remove(at);
            chars.into_iter().collect()
        }),
        1 => "[a-z_.]{1,20}",
        1 => "[a-z]{1,6}[\n\r\t\u{1b}\u{0}][a-z.]{1,6}",
    ]
    .boxed()
}

/// `key = value` with a real key and a value near its own or any value.
fn key_value() -> BoxedStrategy<(String, String)> {
    let keys = scenario_keys();
    prop_oneof![
        3 => select(keys).prop_flat_map(|(k, v)| (Just(k), near_value(v))),
        2 => (key(), toml_value()),
    ]
    .boxed()
}

/// Nesting as deep as the TOML parser allows, and deeper.
fn deep() -> BoxedStrategy<String> {
    (1usize..300, select(vec!["plant", "controller", "a"]))
        .prop_flat_map(|(n, k)| {
            let path = vec![k; n].join(".");
            select(vec![
                format!("[{path}]\nx = 1\n"),
                format!("{path} = 1\n"),
                format!("[[{path}]]\n"),
                format!("x = {}{}\n", "[".repeat(n), "]".repeat(n)),
                format!("x = {}1{}\n", "{ a = ".repeat(n), " }".repeat(n)),
                format!(
                    "include = [{}\"gains:smc\"{}]\n",
                    "[".repeat(n),
                    "]".repeat(n)
                ),
            ])
        })
        .boxed()
}

/// `text` changed a little: bytes cut, fragments or lines inserted, lines
/// repeated, the end cut off.
fn mutated(texts: Vec<String>) -> BoxedStrategy<String> {
    let edit = prop_oneof![
        (any::<Index>(), 1usize..40).prop_map(|(i, n)| Edit::Cut(i, n)),
        (any::<Index>(), select(FRAGMENTS)).prop_map(|(i, f)| Edit::Insert(i, f.to_string())),
        (any::<Index>(), key_value()).prop_map(|(i, (k, v))| Edit::Line(i, format!("{k} = {v}"))),
        any::<Index>().prop_map(Edit::RepeatLine),
        any::<Index>().prop_map(Edit::Truncate),
        (any::<Index>(), any::<char>()).prop_map(|(i, c)| Edit::Insert(i, c.to_string())),
    ];
    (select(texts), prop::collection::vec(edit, 1..4))
        .prop_map(|(text, edits)| edits.into_iter().fold(text, |t, e| e.apply(&t)))
        .boxed()
}

/// One change of a text.
#[derive(Clone, Debug)]
enum Edit {
    Cut(Index, usize),
    Insert(Index, String),
    Line(Index, String),
    RepeatLine(Index),
    Truncate(Index),
}

impl Edit {
    fn apply(&self, text: &str) -> String {
        let chars: Vec<char> = text.chars().collect();
        let at = |i: &Index| i.index(chars.len() + 1);
        let lines: Vec<&str> = text.lines().collect();
        match self {
            Edit::Cut(i, n) => {
                let a = at(i);
                let b = (a + n).min(chars.len());
                chars[..a].iter().chain(&chars[b..]).collect()
            }
            Edit::Insert(i, s) => {
                let a = at(i);
                chars[..a]
                    .iter()
                    .chain(&s.chars().collect::<Vec<_>>())
                    .chain(&chars[a..])
                    .collect()
            }
            Edit::Line(i, line) => {
                let mut lines = lines;
                lines.insert(i.index(lines.len() + 1), line);
                lines.join("\n")
            }
            Edit::RepeatLine(i) if !lines.is_empty() => {
                let mut lines = lines;
                let l = i.index(lines.len());
                lines.insert(l, lines[l]);
                lines.join("\n")
            }
            Edit::RepeatLine(_) => text.to_string(),
            Edit::Truncate(i) => chars[..at(i)].iter().collect(),
        }
    }
}

/// A scenario document: real keys with random values as dotted keys, in
/// any order, perhaps with a base and includes of shipped gains.
fn assembled_scenario() -> BoxedStrategy<String> {
    let header = prop_oneof![
        Just(String::new()),
        select(BUILTIN.map(|(n, _)| n).to_vec()).prop_map(|b| format!("base = \"{b}\"\n")),
        Just("base = \"no-such\"\n".to_string()),
        prop::collection::vec(select(TUNED_GAINS.map(|(k, _)| k).to_vec()), 0..4).prop_map(|g| {
            let items: Vec<String> = g.iter().map(|k| format!("\"gains:{k}\"")).collect();
            format!("include = [{}]\n", items.join(", "))
        }),
    ];
    (header, prop::collection::vec(key_value(), 0..12))
        .prop_map(|(header, kvs)| {
            let body: String = kvs.iter().map(|(k, v)| format!("{k} = {v}\n")).collect();
            header + &body
        })
        .boxed()
}

/// Scenario text of every kind.
fn scenario_text() -> BoxedStrategy<String> {
    let shipped: Vec<String> = BUILTIN
        .iter()
        .chain(TUNED_GAINS.iter())
        .map(|(_, t)| t.to_string())
        .collect();
    prop_oneof![
        4 => mutated(shipped),
        4 => assembled_scenario(),
        1 => deep(),
        1 => "\\PC{0,200}",
        1 => any::<String>(),
        1 => prop::collection::vec(select(FRAGMENTS), 0..30).prop_map(|f| f.concat()),
    ]
    .boxed()
}

/// One override as written: `key=value`, or something that is not.
fn override_arg() -> BoxedStrategy<String> {
    prop_oneof![
        12 => key_value().prop_map(|(k, v)| format!("{k}={v}")),
        1 => (key(), "\\PC{0,12}").prop_map(|(k, v)| format!("{k}={v}")),
        1 => (key(), select(words())).prop_map(|(k, w)| format!("{k}={w}")),
        1 => (1usize..2000).prop_map(|n| format!("{}=1", vec!["a"; n].join("."))),
        // deeper than a thread's stack would survive, were it built
        1 => (100_000usize..400_000).prop_map(|n| format!("{}=1", vec!["a"; n].join("."))),
        1 => "\\PC{0,30}",
        1 => any::<String>(),
        1 => select(vec!["=", "=1", "a=", "a..b=1", ".a=1", "a.=1", " = ", "a = [1,"])
            .prop_map(str::to_string),
    ]
    .boxed()
}

/// A real key with a distribution around its value: uniform, normal or
/// log-uniform around a number, or a grid of values near it.
fn near_distribution() -> BoxedStrategy<(String, String)> {
    select(scenario_keys())
        .prop_flat_map(|(k, v)| {
            let around = match v.parse::<f64>() {
                Ok(x) => prop_oneof![
                    Just(format!(
                        "{{ uniform = [{}, {}] }}",
                        float_text(x * 0.9),
                        float_text(x * 1.1)
                    )),
                    Just(format!(
                        "{{ normal = [{}, {}] }}",
                        float_text(x),
                        float_text(x.abs() * 0.1)
                    )),
                    Just(format!(
                        "{{ log_uniform = [{}, {}] }}",
                        float_text(x * 0.5),
                        float_text(x * 2.0)
                    )),
                    prop::collection::vec(near_value(v.clone()), 1..4)
                        .prop_map(|g| format!("{{ grid = [{}] }}", g.join(", "))),
                ]
                .boxed(),
                Err(_) => Just(format!("{{ grid = [{v}] }}")).boxed(),
            };
            (Just(k), around)
        })
        .boxed()
}

/// A spec document: the keys of a spec with values right and wrong.
fn assembled_spec() -> BoxedStrategy<String> {
    let scenario = prop_oneof![
        8 => select(BUILTIN.map(|(n, _)| n).to_vec()).prop_map(|s| format!("scenario = \"{s}\"\n")),
        1 => toml_value().prop_map(|v| format!("scenario = {v}\n")),
        1 => Just(String::new()),
    ];
    let controller = prop_oneof![
        Just(String::new()),
        select(words()).prop_map(|w| format!("controller = {}\n", quoted(w))),
    ];
    let numbers = prop_oneof![
        2 => Just(String::new()),
        1 => (select(vec!["runs", "seed", "runz"]), toml_value()).prop_map(|(k, v)| format!("{k} = {v}\n")),
        3 => (0u64..5, 0..i64::MAX).prop_map(|(r, s)| format!("runs = {r}\nseed = {s}\n")),
    ];
    let set = prop::collection::vec(override_arg(), 0..3).prop_map(|s| {
        let items: Vec<String> = s.into_iter().map(quoted).collect();
        format!("set = [{}]\n", items.join(", "))
    });
    let distribution = prop_oneof![
        (
            select(vec!["uniform", "log_uniform", "normal", "unifrom"]),
            toml_value(),
            toml_value()
        )
            .prop_map(|(d, a, b)| format!("{{ {d} = [{a}, {b}] }}")),
        prop::collection::vec(toml_value(), 0..4)
            .prop_map(|v| format!("{{ grid = [{}] }}", v.join(", "))),
        toml_value(),
    ];
    let varied = prop_oneof![
        3 => near_distribution(),
        1 => (key(), distribution),
    ];
    let vary = prop::collection::vec(varied, 1..4).prop_map(|v| {
        let lines: String = v
            .into_iter()
            .map(|(k, d)| format!("{} = {d}\n", quoted(k)))
            .collect();
        format!("[vary]\n{lines}")
    });
    let bounds = prop::collection::vec((select(METRIC_NAMES.to_vec()), toml_value()), 0..3)
        .prop_map(|b| {
            let lines: String = b.iter().map(|(k, v)| format!("{k} = {v}\n")).collect();
            format!("[bounds]\n{lines}")
        });
    (scenario, controller, numbers, set, vary, bounds)
        .prop_map(|(s, c, n, set, v, b)| format!("{s}{c}{n}{set}{v}{b}"))
        .boxed()
}

/// Spec text of every kind.
fn spec_text() -> BoxedStrategy<String> {
    let shipped: Vec<String> = BUILTIN_SWEEPS.iter().map(|(_, t)| t.to_string()).collect();
    prop_oneof![
        4 => mutated(shipped),
        4 => assembled_spec(),
        1 => deep().prop_map(|d| format!("scenario = \"paper\"\n{}", d.replace("[plant", "[vary"))),
        1 => "\\PC{0,200}",
        1 => any::<String>(),
    ]
    .boxed()
}

/// A clear error: one line with a reason, shorter than [`MAX_FILE_BYTES`]
/// (what it quotes comes from a file or an override no longer than that).
fn check_message(msg: &str, what: &str) -> Result<(), TestCaseError> {
    prop_assert!(!msg.contains('\n'), "{what}: more than one line:\n{msg}");
    prop_assert!(
        !msg.trim_end().ends_with(':'),
        "{what}: says no reason: {msg}"
    );
    prop_assert!(
        (msg.len() as u64) < MAX_FILE_BYTES,
        "{what}: {} bytes",
        msg.len()
    );
    Ok(())
}

/// An error at `line` of `text` does not quote that line (a token of it,
/// such as a duplicate key, it may).
fn check_not_quoted(text: &str, line: usize, msg: &str) -> Result<(), TestCaseError> {
    if let Some(source_line) = text.split('\n').nth(line.saturating_sub(1)).map(str::trim) {
        let quoted =
            source_line.len() >= 12 && source_line.contains(' ') && msg.contains(source_line);
        prop_assert!(!quoted, "quotes the line `{source_line}`: {msg}");
    }
    Ok(())
}

/// The line of an error worded `… line L, column C: …`.
fn line_of(msg: &str) -> Option<usize> {
    let (_, rest) = msg.split_once("line ")?;
    let (line, rest) = rest.split_once(", column ")?;
    rest.split_once(": ")?;
    line.parse().ok()
}

/// The error of a scenario named `source` names it and a key, a line, an
/// include, a base or the override.
fn check_scenario_error(e: &ScenarioError, source: &str, text: &str) -> Result<(), TestCaseError> {
    let msg = e.to_string();
    check_message(&msg, source)?;
    match e {
        ScenarioError::Override { .. } => prop_assert!(msg.starts_with("override `"), "{msg}"),
        other => {
            prop_assert!(
                msg.starts_with(&format!("{source}: ")),
                "not naming {source}: {msg}"
            );
            match other {
                ScenarioError::Syntax { source_name, error } if source_name == source => {
                    let Some((line, _)) = error.position else {
                        return Err(TestCaseError::fail(format!("no position: {msg}")));
                    };
                    prop_assert_eq!(line_of(&msg), Some(line), "{}", msg);
                    check_not_quoted(text, line, &msg)?;
                }
                ScenarioError::Syntax { .. } => {}
                ScenarioError::Schema { key, .. } | ScenarioError::Invalid { key, .. } => {
                    prop_assert!(!key.is_empty(), "no key: {msg}")
                }
                ScenarioError::Include { .. } | ScenarioError::UnknownBase { .. } => {}
                unexpected => prop_assert!(false, "unexpected error kind: {unexpected:?}"),
            }
        }
    }
    Ok(())
}

/// Runs `test` (whether the input was valid, or why it fails) on the
/// configured number of inputs of `strategy`, prints the count, how many
/// were valid and the slowest case, and fails on the first failure (shrunk).
fn fuzz<S: Strategy>(
    what: &str,
    strategy: S,
    test: impl Fn(S::Value) -> Result<bool, TestCaseError>,
) where
    S::Value: std::fmt::Debug,
{
    let config = Config {
        failure_persistence: None,
        ..Config::default()
    };
    let cases = config.cases;
    let started = Instant::now();
    let slowest = std::cell::Cell::new(Duration::ZERO);
    let valid = std::cell::Cell::new(0u32);
    let result = TestRunner::new(config).run(&strategy, |input| {
        let t = Instant::now();
        valid.set(valid.get() + u32::from(test(input)?));
        let took = t.elapsed();
        slowest.set(slowest.get().max(took));
        prop_assert!(took < SLOWEST_CASE, "took {took:?}");
        Ok(())
    });
    if let Err(e) = result {
        panic!("{what}: {e}");
    }
    println!(
        "{what}: {cases} cases ({} valid) in {:.2} s, the slowest {:.1} ms",
        valid.get(),
        started.elapsed().as_secs_f64(),
        slowest.get().as_secs_f64() * 1e3
    );
}

#[test]
fn scenario_text_builds_or_is_a_clear_error() {
    fuzz("scenario text", scenario_text(), |text| {
        match ScenarioSource::from_toml(&text, SOURCE, None).and_then(|s| s.build(&[])) {
            Ok(sc) => {
                // A valid scenario is one `hst show` prints and reads back.
                let again = Scenario::from_toml(&sc.to_toml(), "shown", &[]);
                prop_assert_eq!(again.as_ref().ok(), Some(&sc), "{:?}", again.as_ref().err());
                Ok(true)
            }
            Err(e) => check_scenario_error(&e, SOURCE, &text).map(|()| false),
        }
    });
}

#[test]
fn overrides_build_or_are_a_clear_error() {
    let sources: Vec<(&str, ScenarioSource)> = BUILTIN
        .iter()
        .map(|(n, _)| (*n, ScenarioSource::builtin(n).unwrap().unwrap()))
        .collect();
    let strategy = (
        0..sources.len(),
        prop::collection::vec(override_arg(), 1..5),
    );
    fuzz("overrides", strategy, |(i, overrides)| {
        let (name, source) = &sources[i];
        match source.build(&overrides) {
            Ok(_) => Ok(true),
            Err(e) => check_scenario_error(&e, name, "").map(|()| false),
        }
    });
}

#[test]
fn sweep_specs_build_or_are_a_clear_error() {
    fuzz("sweep specs", spec_text(), |text| {
        match Sweep::from_toml(&text, SOURCE, None) {
            Ok(sweep) => {
                prop_assert!(sweep.total_runs() >= 1);
                Ok(true)
            }
            Err(e @ SweepError::Spec { .. }) => {
                let msg = e.to_string();
                prop_assert!(msg.starts_with(&format!("{SOURCE}: ")), "{}", msg);
                check_message(&msg, SOURCE)?;
                if let Some(line) = line_of(&msg) {
                    check_not_quoted(&text, line, &msg)?;
                }
                Ok(false)
            }
            Err(other) => Err(TestCaseError::fail(format!(
                "not an error of the spec: {other}"
            ))),
        }
    });
}
