//! The shipped tuned gains (`gains/*.toml`) are what their header says: the
//! cost J it states at the start and with the gains is the cost the current
//! code computes for the command written in the header. When a change moves
//! the runs, this fails: retune with the header's command and ship the new
//! files (README, "Comparing controllers").

use hst_campaign::tune::{stated_costs, CostWeights, TuneSpec, TuneStart};
use hst_scenario::{tuned_gains, ControllerKind, ScenarioSource};

/// The gains of a fragment, (`controller.<section>.<key>`, value).
fn gains_of(fragment: &str) -> Vec<(String, f64)> {
    let table: toml::Table = fragment.parse().unwrap();
    let mut gains = Vec::new();
    for (section, t) in table["controller"].as_table().unwrap() {
        let Some(t) = t.as_table() else { continue };
        for (key, v) in t {
            gains.push((format!("controller.{section}.{key}"), v.as_float().unwrap()));
        }
    }
    assert!(!gains.is_empty(), "a fragment without gains");
    gains
}

/// The `hst tune ...` line of a fragment's header, as a spec (budget unused).
fn spec_of_header(kind: ControllerKind, fragment: &str) -> TuneSpec {
    let command = fragment
        .lines()
        .find_map(|l| l.strip_prefix("# hst tune "))
        .unwrap_or_else(|| panic!("{}: no `hst tune` line in the header", kind.name()));
    let words: Vec<&str> = command.split_whitespace().collect();
    let scenarios = words
        .iter()
        .take_while(|w| !w.starts_with("--"))
        .map(|n| ScenarioSource::builtin(n).unwrap().unwrap())
        .collect();
    let flag = |name: &str| -> Vec<&str> {
        words
            .windows(2)
            .filter(|w| w[0] == name)
            .map(|w| w[1])
            .collect()
    };
    assert_eq!(flag("--controller"), [kind.name()]);
    let start = match flag("--start")[..] {
        ["scenario"] => TuneStart::Scenario,
        ["shipped"] => TuneStart::Shipped,
        ref other => panic!("{}: --start {other:?}", kind.name()),
    };
    TuneSpec {
        scenarios,
        kind,
        start,
        budget: 0,
        overrides: flag("--set").iter().map(|s| s.to_string()).collect(),
        weights: CostWeights {
            chatter_weight_s: flag("--chatter-weight")[0].parse().unwrap(),
            dp_rms_weight_per_bar: flag("--dp-rms-weight")
                .first()
                .map_or(0.0, |w| w.parse().unwrap()),
            ..CostWeights::default()
        },
    }
}

#[test]
fn shipped_gains_have_the_cost_their_header_states() {
    for kind in ControllerKind::CLOSED_LOOP {
        let fragment = tuned_gains(kind.name()).unwrap();
        let (start, with_gains) = stated_costs(fragment)
            .unwrap_or_else(|| panic!("{}: the header states no cost", kind.name()));
        let spec = spec_of_header(kind, fragment);
        assert_eq!(
            spec.start,
            TuneStart::Scenario,
            "{}: the shipped gains are tuned from the scenarios' own gains",
            kind.name()
        );
        let j_start = spec.cost(&[]);
        // the gains as the tuner evaluated them: above the command's overrides
        let j_gains = spec.cost(&gains_of(fragment));
        assert_eq!(
            (format!("{j_start:.4}"), format!("{j_gains:.4}")),
            (format!("{start:.4}"), format!("{with_gains:.4}")),
            "{}: J at the start and with the shipped gains",
            kind.name()
        );
    }
}
