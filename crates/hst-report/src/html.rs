//! Self-contained HTML reports: one run, or several controllers compared.
//!
//! The pages need nothing but the file itself: the style sheet is an inline
//! `<style>`, there is no script, no web font and no external reference (the
//! only URL in a page is the SVG namespace `http://www.w3.org/2000/svg`, an
//! identifier, never fetched; the only links are `#` anchors within the
//! page). Figures are embedded as inline `<svg>` markup, as
//! [`crate::paper_figures::paper_figures_svg`] and
//! [`crate::overlay::overlay_svg`] return it; an XML prolog, doctype or
//! leading comment is stripped. The SVG markup is trusted (plotters escapes
//! the text in it); every other piece of text — names, TOML, labels — is
//! escaped with [`escape_html`].
//!
//! Numbers have 4 significant digits ([`format_sig4`]).
//!
//! Metrics are labelled as [`METRIC_TABLE`] says.
//!
//! - [`run_report_html`]: title, the metrics table (metric, unit, value,
//!   key: the evaluation window `from_s`, then every metric of the table),
//!   the figures, the resolved scenario TOML.
//! - [`comparison_report_html`]: one table row per run with the compared
//!   metrics (tracking, chattering, effort), the best value of each column
//!   within a scenario in bold; then each scenario's overlay figure, the
//!   gains of each controller, and the resolved scenario of each run,
//!   collapsed.

use std::fmt::Write as _;

use hst_sim::metrics::{MetricInfo, METRIC_TABLE};

use crate::report::{compared_metrics, RunRecord, N_COMPARED};

const STYLE: &str = r#"td.failed { color: #a00; font-style: italic; } 
:root { color-scheme: light; }
body { font-family: "DejaVu Sans", "Segoe UI", Helvetica, Arial, sans-serif; color: #1b1f24;
  background: #fff; margin: 0 auto; padding: 1.2rem 2rem 3rem; max-width: 1280px; line-height: 1.45; }
h1 { font-size: 1.6rem; margin: 0.4rem 0 0.2rem; }
h2 { font-size: 1.25rem; margin: 2rem 0 0.6rem; padding-bottom: 0.2rem; border-bottom: 1px solid #d0d7de; }
h3 { font-size: 1.05rem; margin: 1.4rem 0 0.4rem; }
p.sub { color: #57606a; margin: 0 0 1rem; }
table { border-collapse: collapse; font-size: 0.9rem; }
th, td { padding: 0.3rem 0.5rem; border-bottom: 1px solid #e1e4e8; text-align: left; vertical-align: top; }
thead th { background: #f3f5f7; border-bottom: 2px solid #c9d1d9; vertical-align: bottom; }
th small { display: block; font-weight: normal; color: #57606a; }
th code { display: block; font-weight: normal; font-size: 0.72rem; color: #6e7781; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.num strong { color: #0b5394; }
tbody tr:hover td { background: #f6f8fa; }
tr.first td { border-top: 2px solid #c9d1d9; }
table.compare td.scen { font-weight: bold; background: #fff; }
table.compare td.ctrl, table.compare td.scen, table.compare th span { white-space: nowrap; }
nav { font-size: 0.9rem; margin: 0 0 0.5rem; }
table.metrics td:first-child { white-space: nowrap; }
.wide { overflow-x: auto; }
figure { margin: 0.8rem 0 1.6rem; }
figure svg { display: block; width: 100%; height: auto; border: 1px solid #e1e4e8; }
figcaption { font-size: 0.85rem; color: #57606a; margin-top: 0.3rem; }
pre { background: #f6f8fa; border: 1px solid #e1e4e8; border-radius: 4px; padding: 0.7rem 0.9rem;
  font-family: "DejaVu Sans Mono", Menlo, Consolas, monospace; font-size: 0.8rem; overflow-x: auto; }
details { margin: 0.3rem 0; }
summary { cursor: pointer; padding: 0.2rem 0; }
a { color: #0b5394; }
.note { font-size: 0.85rem; color: #57606a; }
"#;

/// Escapes `&`, `<`, `>`, `"` and `'` for HTML text and attribute values.
pub fn escape_html(text: &str) -> String {
    // `&` first: the other escapes add one
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&#39;")
}

/// `v` with 4 significant digits: fixed point for 0.001 ≤ |v| < 10 000
/// (`0.1300`, `98.00`, `1235`), otherwise scientific (`2.000e-12`,
/// `1.235e4`); `0`, `NaN`, `∞`, `−∞` as such.
pub fn format_sig4(v: f64) -> String {
    if v.is_nan() {
        return "NaN".to_string();
    }
    if v.is_infinite() {
        return if v > 0.0 { "∞" } else { "−∞" }.to_string();
    }
    if v == 0.0 {
        return "0".to_string();
    }
    let sci = format!("{v:.3e}");
    let (mantissa, exponent) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exponent: i32 = exponent.parse().unwrap_or(0);
    if (-3..=3).contains(&exponent) {
        let decimals = (3 - exponent) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{mantissa}e{exponent}")
    }
}

/// The `<svg …>…</svg>` part of `svg`: without a leading XML prolog,
/// doctype or comments.
fn inline_svg(svg: &str) -> &str {
    let mut rest = svg.trim_start_matches('\u{feff}').trim_start();
    loop {
        let end = if rest.starts_with("<?") {
            rest.find("?>").map(|i| i + 2)
        } else if rest.starts_with("<!--") {
            rest.find("-->").map(|i| i + 3)
        } else if rest.starts_with("<!") {
            rest.find('>').map(|i| i + 1)
        } else {
            break;
        };
        match end {
            Some(i) => rest = rest[i..].trim_start(),
            // An unterminated prolog: nothing sensible to embed.
            None => return "",
        }
    }
    rest.trim_end()
}

fn page_start(out: &mut String, title: &str) {
    let _ = write!(
        out,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n",
        escape_html(title)
    );
}

fn page_end(out: &mut String) {
    out.push_str("</body>\n</html>\n");
}

fn push_figure(out: &mut String, id: &str, svg: &str, caption: &str) {
    let _ = writeln!(
        out,
        "<figure id=\"{}\">\n{}\n<figcaption>{}</figcaption>\n</figure>",
        escape_html(id),
        inline_svg(svg),
        escape_html(caption)
    );
}

fn push_pre(out: &mut String, text: &str) {
    let _ = writeln!(out, "<pre>{}</pre>", escape_html(text.trim_end()));
}

/// The report of one run: `name` as the title, the run's metrics (metric,
/// unit, value), `figures_svg` (`(stem, SVG markup)`, e.g. from
/// [`crate::paper_figures::paper_figures_svg`]) in order, and the resolved
/// scenario TOML.
pub fn run_report_html(name: &str, record: &RunRecord, figures_svg: &[(&str, String)]) -> String {
    let mut out = String::new();
    page_start(&mut out, &format!("{name} – hst run"));
    let _ = writeln!(
        out,
        "<h1>{}</h1>\n<p class=\"sub\">scenario <b>{}</b>, controller <b>{}</b>, {} samples</p>",
        escape_html(name),
        escape_html(record.scenario),
        escape_html(record.controller),
        record.trace.rows()
    );

    out.push_str("<h2>Metrics</h2>\n");
    let _ = writeln!(
        out,
        "<p class=\"note\">Errors are true against reference, e_ω = ω_Md − ω_M and \
         e_Δp = Δp_d − Δp, over t ≥ {} s.</p>",
        escape_html(&format!("{}", record.metrics.from_s))
    );
    out.push_str(
        "<table class=\"metrics\">\n<thead><tr><th>metric</th><th>unit</th><th>value</th>\
         <th>key</th></tr></thead>\n<tbody>\n",
    );
    let from_s = record.metrics.from_s;
    push_metric_row(&mut out, "evaluated from t =", "s", from_s, "from_s");
    for m in &METRIC_TABLE {
        push_metric_row(&mut out, m.label, m.unit, (m.value)(record.metrics), m.name);
    }
    out.push_str("</tbody>\n</table>\n");

    if !figures_svg.is_empty() {
        out.push_str("<h2>Figures</h2>\n");
        for (stem, svg) in figures_svg {
            push_figure(&mut out, &format!("fig-{stem}"), svg, stem);
        }
    }

    out.push_str("<h2>Scenario</h2>\n");
    out.push_str(
        "<p class=\"note\">The resolved scenario, every key: saved as a file, it reruns \
         this run.</p>\n",
    );
    push_pre(&mut out, record.scenario_toml);
    page_end(&mut out);
    out
}

/// One row of a run's metrics table.
fn push_metric_row(out: &mut String, label: &str, unit: &str, value: f64, key: &str) {
    let _ = writeln!(
        out,
        "<tr><td>{}</td><td>{}</td><td class=\"num\">{}</td><td><code>{}</code></td></tr>",
        escape_html(label),
        escape_html(unit),
        escape_html(&format_sig4(value)),
        escape_html(key)
    );
}

/// Whether each value of `values` is the best of its column of `metric`
/// (the smallest, or the largest where larger is better), compared as
/// displayed. Only when there are at least two finite values to compare;
/// non-finite values are never best.
fn best_flags(metric: &MetricInfo, values: &[f64]) -> Vec<bool> {
    let finite = values.iter().copied().filter(|v| v.is_finite());
    if finite.clone().count() < 2 {
        return vec![false; values.len()];
    }
    let best = format_sig4(if metric.smaller_is_better {
        finite.fold(f64::INFINITY, f64::min)
    } else {
        finite.fold(f64::NEG_INFINITY, f64::max)
    });
    values
        .iter()
        .map(|v| v.is_finite() && format_sig4(*v) == best)
        .collect()
}

/// The comparison of several controllers on one or more scenarios.
///
/// - A table with one row per run — scenario, controller and the compared
///   metrics of [`METRIC_TABLE`] (`omega_err_max_rad_s` … `effort_u_m`) —
///   grouped by scenario (scenarios in order of first appearance, runs in
///   their given order). In each scenario and column the best (smallest)
///   value is bold, when there are at least two runs to compare.
/// - `overlays_svg`: `(scenario, SVG markup)`, e.g. from
///   [`crate::overlay::overlay_svg`], each under its scenario's heading.
/// - `gains_toml`: `(controller, TOML fragment)`, the gains used, each in a
///   `<pre>`.
/// - The resolved scenario TOML of each run, in a collapsed `<details>`.
pub fn comparison_report_html(
    title: &str,
    runs: &[RunRecord],
    overlays_svg: &[(String, String)],
    gains_toml: &[(String, String)],
) -> String {
    let mut out = String::new();
    page_start(&mut out, title);
    let groups = crate::overlay::group_by_scenario(runs);
    let _ = writeln!(
        out,
        "<h1>{}</h1>\n<p class=\"sub\">{} runs on {} scenarios</p>",
        escape_html(title),
        runs.len(),
        groups.len()
    );
    let mut sections = vec![("metrics", "Metrics")];
    if !overlays_svg.is_empty() {
        sections.push(("overlays", "Tracking errors and valve commands"));
    }
    if !gains_toml.is_empty() {
        sections.push(("gains", "Gains"));
    }
    if !runs.is_empty() {
        sections.push(("scenarios", "Resolved scenarios"));
    }
    let links: Vec<String> = sections
        .iter()
        .map(|(id, name)| format!("<a href=\"#{id}\">{name}</a>"))
        .collect();
    let _ = writeln!(out, "<nav>{}</nav>", links.join(" · "));

    // Metrics table.
    out.push_str("<h2 id=\"metrics\">Metrics</h2>\n");
    let mut from: Vec<String> = Vec::new();
    for run in runs {
        let t = format!("{}", run.metrics.from_s);
        if !from.contains(&t) {
            from.push(t);
        }
    }
    let _ = writeln!(
        out,
        "<p class=\"note\">Errors are true against reference over t ≥ {} s; in each scenario \
         the smallest value of each column is <b>bold</b>.</p>",
        escape_html(&from.join(", "))
    );
    out.push_str("<div class=\"wide\">\n<table class=\"compare\">\n<thead><tr><th>scenario</th><th>controller</th>");
    for m in compared_metrics() {
        let _ = write!(
            out,
            "<th title=\"{}\"><span>{}</span><small>{}</small><code>{}</code></th>",
            escape_html(m.label),
            escape_html(m.short_label),
            escape_html(m.unit),
            // Let the long keys wrap at their underscores.
            escape_html(m.name).replace('_', "_<wbr>")
        );
    }
    out.push_str("</tr></thead>\n<tbody>\n");
    for (g, (scenario, group)) in groups.iter().enumerate() {
        let best: Vec<Vec<bool>> = compared_metrics()
            .map(|m| {
                let values: Vec<f64> = group
                    .iter()
                    .map(|r| match r.failure {
                        None => (m.value)(r.metrics),
                        Some(_) => f64::NAN,
                    })
                    .collect();
                best_flags(m, &values)
            })
            .collect();
        let anchor = overlays_svg
            .iter()
            .position(|(s, _)| s == scenario)
            .map(|k| format!("overlay-{k}"));
        for (k, run) in group.iter().enumerate() {
            let class = if k == 0 && g > 0 {
                " class=\"first\""
            } else {
                ""
            };
            let _ = write!(out, "<tr{class}>");
            if k == 0 {
                let name = match &anchor {
                    Some(a) => format!("<a href=\"#{a}\">{}</a>", escape_html(scenario)),
                    None => escape_html(scenario),
                };
                let _ = write!(
                    out,
                    "<td class=\"scen\" rowspan=\"{}\">{name}</td>",
                    group.len()
                );
            }
            let _ = write!(
                out,
                "<td class=\"ctrl\">{}</td>",
                escape_html(run.controller)
            );
            if let Some(failure) = run.failure {
                let _ = writeln!(
                    out,
                    "<td class=\"failed\" colspan=\"{}\">failed: {}</td></tr>",
                    N_COMPARED,
                    escape_html(failure)
                );
                continue;
            }
            for (c, m) in compared_metrics().enumerate() {
                let text = escape_html(&format_sig4((m.value)(run.metrics)));
                if best[c][k] {
                    let _ = write!(out, "<td class=\"num\"><strong>{text}</strong></td>");
                } else {
                    let _ = write!(out, "<td class=\"num\">{text}</td>");
                }
            }
            out.push_str("</tr>\n");
        }
    }
    out.push_str("</tbody>\n</table>\n</div>\n");

    // Overlays.
    if !overlays_svg.is_empty() {
        out.push_str("<h2 id=\"overlays\">Tracking errors and valve commands</h2>\n");
        for (k, (scenario, svg)) in overlays_svg.iter().enumerate() {
            let _ = writeln!(out, "<h3>{}</h3>", escape_html(scenario));
            push_figure(
                &mut out,
                &format!("overlay-{k}"),
                svg,
                &format!(
                    "Scenario {scenario}: e_ω, e_Δp, u_P and u_M of each controller, overlaid."
                ),
            );
        }
    }

    // Gains.
    if !gains_toml.is_empty() {
        out.push_str("<h2 id=\"gains\">Gains</h2>\n");
        for (controller, toml) in gains_toml {
            let _ = writeln!(out, "<h3>{}</h3>", escape_html(controller));
            push_pre(&mut out, toml);
        }
    }

    // Resolved scenarios.
    if !runs.is_empty() {
        out.push_str("<h2 id=\"scenarios\">Resolved scenarios</h2>\n");
        out.push_str(
            "<p class=\"note\">Every key of each run; saved as a file, it reruns the run.</p>\n",
        );
        for (_, group) in &groups {
            for run in group {
                let _ = writeln!(
                    out,
                    "<details><summary>{} · {}</summary>",
                    escape_html(run.scenario),
                    escape_html(run.controller)
                );
                push_pre(&mut out, run.scenario_toml);
                out.push_str("</details>\n");
            }
        }
    }
    page_end(&mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::TraceSeries;
    use hst_sim::metrics::Metrics;
    use hst_sim::trace::TraceRow;

    const SVG_NS: &str = "xmlns=\"http://www.w3.org/2000/svg\"";

    fn metrics(k: f64) -> Metrics {
        Metrics {
            from_s: 0.5,
            omega_err_max_rad_s: 0.082 * k,
            omega_err_rms_rad_s: 0.017 * k,
            omega_iae: 0.15 * k,
            dp_err_max_bar: 0.63 / k,
            dp_err_rms_bar: 0.13 * k,
            dp_iae: 1.2 * k,
            chatter_u_p_per_s: 98.0 * k,
            chatter_u_m_per_s: 58.0 * k,
            effort_u_p: 0.45,
            effort_u_m: 0.8 * k,
            q_u_err_rms_m3_s: 2.5e-6 * k,
            tau_u_err_rms_nm: 3.0 * k,
            arrival_delay_s: 0.0,
            ..Default::default()
        }
    }

    const TOML: &str = "description = \"a < b && c > d\"\n[plant]\nvehicle_mass_kg = 6000.0\n";

    /// A completed run of [`TOML`].
    fn record<'a>(
        scenario: &'a str,
        controller: &'a str,
        trace: &'a TraceSeries,
        metrics: &'a Metrics,
    ) -> RunRecord<'a> {
        RunRecord {
            scenario,
            controller,
            trace,
            metrics,
            scenario_toml: TOML,
            failure: None,
        }
    }

    /// Checks that `html` is one self-contained page with no outside references.
    fn assert_self_contained(html: &str) {
        assert!(html.starts_with("<!DOCTYPE html>"));
        assert!(html.trim_end().ends_with("</html>"));
        assert!(!html.contains("<?xml"), "XML prolog left in");
        let without_ns = html.replace(SVG_NS, "");
        assert!(!without_ns.contains("http://"), "external http reference");
        assert!(!without_ns.contains("https://"), "external https reference");
        assert!(!html.contains("src="), "src attribute");
        assert!(!html.contains("<script"), "script");
        assert!(!html.contains("<link"), "link element");
        for (i, _) in html.match_indices("href=") {
            assert!(
                html[i..].starts_with("href=\"#"),
                "href to outside: {}",
                &html[i..(i + 40).min(html.len())]
            );
        }
    }

    fn tbody_rows(html: &str) -> usize {
        let start = html.find("<tbody>").unwrap();
        let end = start + html[start..].find("</tbody>").unwrap();
        html[start..end].matches("<tr").count()
    }

    fn svg(label: &str) -> String {
        format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- c -->\n<svg width=\"10\" height=\"10\" \
             viewBox=\"0 0 10 10\" {SVG_NS}><text>{label}</text></svg>\n"
        )
    }

    #[test]
    fn run_report_is_self_contained_and_escapes() {
        let trace = TraceSeries::from_rows(&[TraceRow::default(); 3]);
        let m = metrics(1.0);
        let record = record("paper<1>", "smc-observer", &trace, &m);
        let figures = [
            ("fig7_tracking", svg("Fig. 7")),
            ("fig8_tilt_angles", svg("Fig. 8")),
        ];
        let html = run_report_html("paper & co", &record, &figures);
        assert_self_contained(&html);
        assert_eq!(html.matches("<svg").count(), 2);
        assert!(html.contains("<title>paper &amp; co – hst run</title>"));
        assert!(html.contains("3 samples"));
        assert!(html.contains("paper&lt;1&gt;"));
        assert!(html.contains("description = &quot;a &lt; b &amp;&amp; c &gt; d&quot;"));
        assert!(!html.contains("a < b"));
        assert_eq!(tbody_rows(&html), 1 + METRIC_TABLE.len());
        assert!(html.contains("<td class=\"num\">0.08200</td>"));
        assert!(html.contains("<td class=\"num\">2.500e-6</td>"));
        assert!(html.contains("m³/s") && html.contains("bar·s"));
    }

    #[test]
    fn run_report_with_real_figures() {
        let rows: Vec<TraceRow> = (0..300)
            .map(|i| TraceRow {
                t_s: i as f64 * 1e-3,
                omega_ref_rad_s: i as f64 * 0.1,
                omega_rad_s: i as f64 * 0.099,
                ..TraceRow::default()
            })
            .collect();
        let trace = TraceSeries::from_rows(&rows);
        let m = metrics(1.0);
        let record = record("paper", "smc-observer", &trace, &m);
        let figures = crate::paper_figures::paper_figures_svg(&trace, Some(0.1)).unwrap();
        let figures: Vec<(&str, String)> = figures.into_iter().collect();
        let html = run_report_html("paper", &record, &figures);
        assert_self_contained(&html);
        assert_eq!(html.matches("<svg").count(), 5);
    }

    #[test]
    fn comparison_report_has_a_row_per_run_and_bolds_the_best() {
        let (m1, m2, m3) = (metrics(1.0), metrics(2.0), metrics(0.5));
        let traces: Vec<TraceSeries> = (0..3)
            .map(|k| {
                let rows: Vec<TraceRow> = (0..200)
                    .map(|i| TraceRow {
                        t_s: i as f64 * 1e-2,
                        omega_ref_rad_s: 10.0,
                        omega_rad_s: 10.0 - 0.1 * k as f64,
                        u_p: 0.1 * k as f64,
                        ..TraceRow::default()
                    })
                    .collect();
                TraceSeries::from_rows(&rows)
            })
            .collect();
        let runs = [
            record("paper", "smc-observer", &traces[0], &m1),
            record("paper", "pi-scheduled", &traces[1], &m2),
            record("leak<&>", "smc-observer", &traces[2], &m3),
            record("paper", "super-twisting", &traces[2], &m3),
        ];
        let overlays: Vec<(String, String)> = crate::overlay::group_by_scenario(&runs)
            .into_iter()
            .map(|(s, group)| {
                (
                    s.to_string(),
                    crate::overlay::overlay_svg(s, &group).unwrap(),
                )
            })
            .collect();
        let gains = [(
            "smc-observer".to_string(),
            "[controller.smc]\nlambda_p_per_s = 40.0 # <fast> & stable\n".to_string(),
        )];
        let html = comparison_report_html("Controllers <compared>", &runs, &overlays, &gains);
        assert_self_contained(&html);
        assert_eq!(tbody_rows(&html), runs.len());
        assert_eq!(html.matches("<svg").count(), 2);
        assert_eq!(html.matches("<details>").count(), runs.len());
        assert!(html.contains("<h1>Controllers &lt;compared&gt;</h1>"));
        assert!(html.contains("leak&lt;&amp;&gt;"));
        assert!(html.contains("# &lt;fast&gt; &amp; stable"));
        assert!(html.contains("description = &quot;a &lt; b &amp;&amp; c &gt; d&quot;"));
        for key in [
            "omega_err_max_rad_s",
            "dp_iae",
            "chatter_u_m_per_s",
            "effort_u_m",
        ] {
            let shown = key.replace('_', "_<wbr>");
            assert!(
                html.contains(&format!("<code>{shown}</code>")),
                "column {key}"
            );
        }
        // Grouped: paper's three rows come first, in their given order.
        let order: Vec<usize> = [
            "<td class=\"ctrl\">pi-scheduled",
            "<td class=\"ctrl\">super-twisting",
            "leak&lt;&amp;&gt;</a></td><td class=\"ctrl\">smc-observer",
        ]
        .iter()
        .map(|s| html.find(s).unwrap())
        .collect();
        assert!(html.contains("<td class=\"scen\" rowspan=\"3\"><a href=\"#overlay-0\">paper</a>"));
        assert!(order[0] < order[1] && order[1] < order[2]);
        // In `paper`, super-twisting (k = 0.5) has the best max |e_ω|, pi-scheduled
        // (k = 2) the best max |e_Δp| (0.63 / k); effort_u_p ties: all three bold.
        assert!(html.contains("<strong>0.04100</strong>"));
        assert!(html.contains("<strong>0.3150</strong>"));
        assert_eq!(html.matches("<strong>0.4500</strong>").count(), 3);
        // The single run of `leak<&>` has nothing to be compared with.
        assert!(!html.contains("<strong>1.260</strong>"));
    }

    #[test]
    fn empty_comparison_is_a_valid_page() {
        let html = comparison_report_html("nothing", &[], &[], &[]);
        assert_self_contained(&html);
        assert_eq!(tbody_rows(&html), 0);
    }

    #[test]
    fn the_best_is_the_smallest_or_the_largest_as_displayed() {
        let smaller = METRIC_TABLE[0];
        assert!(smaller.smaller_is_better);
        let larger = MetricInfo {
            smaller_is_better: false,
            ..smaller
        };
        let values = [2.0, 1.00001, 1.0, f64::NAN, 3.0];
        assert_eq!(
            best_flags(&smaller, &values),
            [false, true, true, false, false]
        );
        assert_eq!(
            best_flags(&larger, &values),
            [false, false, false, false, true]
        );
        assert_eq!(best_flags(&smaller, &[1.0, f64::NAN]), [false, false]);
    }

    #[test]
    fn four_significant_digits() {
        let cases = [
            (0.13, "0.1300"),
            (0.082, "0.08200"),
            (98.0, "98.00"),
            (338.44, "338.4"),
            (9.99996, "10.00"),
            (1234.4, "1234"),
            (12_345.6, "1.235e4"),
            (2e-12, "2.000e-12"),
            (0.000_999_96, "0.001000"),
            (0.000_5, "5.000e-4"),
            (-1.5, "-1.500"),
            (0.0, "0"),
            (-0.0, "0"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "∞"),
            (f64::NEG_INFINITY, "−∞"),
        ];
        for (v, s) in cases {
            assert_eq!(format_sig4(v), s, "{v}");
        }
    }

    #[test]
    fn svg_prolog_and_comments_are_stripped() {
        assert_eq!(inline_svg(&svg("x")), format!("<svg width=\"10\" height=\"10\" viewBox=\"0 0 10 10\" {SVG_NS}><text>x</text></svg>"));
        assert_eq!(inline_svg("<!DOCTYPE svg>\n<svg/>"), "<svg/>");
        assert_eq!(inline_svg("<?xml unterminated"), "");
        assert_eq!(
            escape_html("<a href=\"x\">&'"),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;"
        );
    }
}
