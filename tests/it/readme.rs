//! The README's lists of output columns are the ones the code writes.

use hst_sim::metrics::METRIC_NAMES;
use hst_sim::trace::TRACE_COLUMNS;

fn readme() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap()
}

/// The table row of the README that documents `file`.
fn row<'a>(readme: &'a str, file: &str) -> &'a str {
    readme
        .lines()
        .find(|l| l.starts_with(&format!("| `{file}` |")))
        .unwrap_or_else(|| panic!("README.md has no table row for {file}"))
}

#[test]
fn readme_lists_every_trace_column_in_order() {
    let text = readme();
    let listed = row(&text, "trace.csv")
        .split('`')
        .nth(3)
        .expect("the column list in backticks");
    assert_eq!(listed, TRACE_COLUMNS.join(", "));
}

#[test]
fn readme_lists_every_metric_in_order() {
    let text = readme();
    let names: Vec<&str> = row(&text, "metrics.json")
        .split('`')
        .skip(1)
        .step_by(2)
        .filter(|w| METRIC_NAMES.contains(w))
        .collect();
    assert_eq!(names, METRIC_NAMES);
}
