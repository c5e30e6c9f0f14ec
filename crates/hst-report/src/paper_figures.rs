//! The paper's Fig. 5–9 drawn from an hst run, as PNG and SVG.
//!
//! [`write_paper_figures`] takes the [`TraceSeries`] of one run (what the
//! figures keep of its rows, in bounded memory) and writes one PNG
//! (1200×800 px) and one SVG per figure into a directory:
//!
//! | file stem | paper | panels |
//! |---|---|---|
//! | `fig5_references` | Fig. 5 | desired motor speed ω_Md (with the plan beneath it when the reference was re-timed) and its first two time derivatives (left column, rad/s, rad/s², rad/s³); desired pressure difference Δp_d (eq. 43) and its first two derivatives (eq. 44–45) (right column, bar, bar/s, bar/s²) |
//! | `fig6_disturbances` | Fig. 6 | lumped disturbance torque τ_U, true vs observer estimate (N·m, upper); lumped leakage flow q_U, true vs estimate (L/min, lower) |
//! | `fig7_tracking` | Fig. 7 | Δp with Δp_d (bar); ω_M with ω_Md (rad/s); tracking errors e_Δp = Δp_d − Δp (bar) and e_ω = ω_Md − ω_M (rad/s) |
//! | `fig8_tilt_angles` | Fig. 8 | normalised tilt angles α̃_P and α̃_M of pump and motor, each with its valve command u_P, u_M drawn thin and light behind it |
//! | `fig9_extra_leakage` | Fig. 9 | q_U true vs estimate with a dashed marker at the onset of the extra leakage (L/min); e_ω (rad/s); e_Δp (bar) — only when the run had an extra leakage |
//!
//! [`paper_figures_svg`] gives the same figures as SVG strings, without
//! writing files (for the HTML report of [`crate::html`]). The comparison
//! figures of several controllers on one scenario are in [`crate::overlay`];
//! both are multi-panel line figures (module `line_figure`), rendered and
//! written by [`crate::plot`] (in memory, bundled font, atomic files).
//!
//! The plant side is the simulated *true* state (`omega_rad_s`, `dp_bar`),
//! not the noisy measurements. Leakage flows are converted from m³/s to
//! L/min (1 m³/s = 60 000 L/min) for plotting only; the axis label says so.
//!
//! Labels spell derivatives as d/dt (dω_Md/dt rather than a dot) and write
//! the normalised tilt angles α̃_P, α̃_M as α_P, α_M: plotters' bitmap text
//! renderer cannot place combining accents over a letter.
//!
//! Long series are reduced to at most
//! [`MAX_POINTS_PER_SERIES`](crate::plot::MAX_POINTS_PER_SERIES) points by
//! keeping the minimum and the maximum of each time bucket, which keeps the
//! envelope of chattering signals visible. Non-finite samples are skipped.

use std::path::{Path, PathBuf};

use plotters::style::RGBColor;

use crate::line_figure::{
    line_figure, panel, signal_panel, LineFigure, Panel, PRESSURE_ERROR, SPEED_ERROR,
};
use crate::plot::axes::YRange;
use crate::plot::files::write_figures;
use crate::plot::series::{series, time_range_of, Quantity, TraceSeries};
use crate::plot::style::{LineStyle, BLUE, VERMILLION};
use crate::plot::target::figures_svg;
use crate::plot::FigureError;

/// File stems of the paper's figures, in order (Fig. 5 … Fig. 9).
pub const PAPER_FIGURE_STEMS: [&str; 5] = [
    "fig5_references",
    "fig6_disturbances",
    "fig7_tracking",
    "fig8_tilt_angles",
    "fig9_extra_leakage",
];

/// Size of the PNG figures in pixels (the SVGs use the same user units).
pub const FIGURE_SIZE_PX: (u32, u32) = (1200, 800);

/// Desired trajectory: wide and light, drawn underneath what tracks it.
const REFERENCE: LineStyle = LineStyle::new(RGBColor(230, 159, 0), 3);
/// True (simulated) signal.
const TRUE: LineStyle = LineStyle::new(BLUE, 2);
/// Measured-against-reference or error signal: thin, so chattering stays
/// readable.
const ACTUAL: LineStyle = LineStyle::new(BLUE, 1);
/// Observer estimate, drawn on top of the true signal.
const ESTIMATE: LineStyle = LineStyle::new(VERMILLION, 1);
/// Valve command, thin and light behind the tilt angle.
const COMMAND: LineStyle = LineStyle::new(RGBColor(170, 170, 170), 1);

/// Writes the paper's Fig. 5–8, and Fig. 9 when `extra_leakage_at_s` is
/// `Some`, as `{stem}.png` and `{stem}.svg` into `dir` (created if missing).
///
/// `extra_leakage_at_s` is the onset of the additional leakage in seconds;
/// Fig. 9 marks it with a vertical dashed line. Returns the paths written, PNG
/// then SVG for each figure in order. Empty, constant or partly non-finite
/// data give valid (if uninformative) figures rather than a panic.
pub fn write_paper_figures(
    dir: &Path,
    trace: &TraceSeries,
    extra_leakage_at_s: Option<f64>,
) -> Result<Vec<PathBuf>, FigureError> {
    write_figures(dir, &paper_figures(trace, extra_leakage_at_s))
}

/// The same figures as [`write_paper_figures`], as `(stem, SVG markup)` in
/// the same order, without touching the file system: for embedding in an
/// HTML report. The markup is exactly what `{stem}.svg` would contain (it
/// starts with `<svg`, no XML prolog).
pub fn paper_figures_svg(
    trace: &TraceSeries,
    extra_leakage_at_s: Option<f64>,
) -> Result<Vec<(&'static str, String)>, FigureError> {
    figures_svg(&paper_figures(trace, extra_leakage_at_s))
}

/// Fig. 5–8, and Fig. 9 when `extra_leakage_at_s` is `Some`.
fn paper_figures(trace: &TraceSeries, extra_leakage_at_s: Option<f64>) -> Vec<LineFigure> {
    let t_range_s = time_range_of([trace]);
    let mut figures = vec![
        fig5(trace, t_range_s),
        fig6(trace, t_range_s),
        fig7(trace, t_range_s),
        fig8(trace, t_range_s),
    ];
    if let Some(t_s) = extra_leakage_at_s {
        figures.push(fig9(trace, t_range_s, t_s));
    }
    figures
}

fn fig5(trace: &TraceSeries, t_range_s: (f64, f64)) -> LineFigure {
    let one = |caption: &str, y_desc: &str, label: &str, y: Quantity| {
        panel(
            caption,
            y_desc,
            YRange::Padded,
            vec![series(trace, label, TRUE, y)],
        )
    };
    // a re-timed reference with the plan it was re-timed from, beneath it
    let speed = if trace.retimed() {
        vec![
            series(trace, "plan", REFERENCE, Quantity::OmegaPlan),
            series(trace, "re-timed ω_Md", TRUE, Quantity::OmegaRef),
        ]
    } else {
        vec![series(trace, "ω_Md", TRUE, Quantity::OmegaRef)]
    };
    let speed = panel(
        "desired motor speed ω_Md",
        "ω_Md in rad/s",
        YRange::Padded,
        speed,
    );
    line_figure(
        PAPER_FIGURE_STEMS[0],
        "Fig. 5 – Desired trajectories and their time derivatives".into(),
        FIGURE_SIZE_PX,
        t_range_s,
        (3, 2),
        vec![
            speed,
            one(
                "desired pressure difference Δp_d",
                "Δp_d in bar",
                "Δp_d",
                Quantity::DpRef,
            ),
            one(
                "first derivative of ω_Md",
                "dω_Md/dt in rad/s²",
                "dω_Md/dt",
                Quantity::OmegaRefDot,
            ),
            one(
                "first derivative of Δp_d",
                "dΔp_d/dt in bar/s",
                "dΔp_d/dt",
                Quantity::DpRefDot,
            ),
            one(
                "second derivative of ω_Md",
                "d²ω_Md/dt² in rad/s³",
                "d²ω_Md/dt²",
                Quantity::OmegaRefDdot,
            ),
            one(
                "second derivative of Δp_d",
                "d²Δp_d/dt² in bar/s²",
                "d²Δp_d/dt²",
                Quantity::DpRefDdot,
            ),
        ],
    )
}

/// A true signal with the observer's estimate of it on top.
fn estimate_panel(
    trace: &TraceSeries,
    (caption, y_desc): (&str, &str),
    name: &str,
    (true_value, estimate): (Quantity, Quantity),
) -> Panel {
    panel(
        caption,
        y_desc,
        YRange::Padded,
        vec![
            series(trace, &format!("true {name}"), TRUE, true_value),
            series(trace, &format!("estimated {name}"), ESTIMATE, estimate),
        ],
    )
}

fn leakage_panel(trace: &TraceSeries) -> Panel {
    let quantities = (Quantity::QUTrueLMin, Quantity::QUHatLMin);
    let caption = ("leakage volume flow q_U", "q_U in L/min");
    estimate_panel(trace, caption, "q_U", quantities)
}

fn fig6(trace: &TraceSeries, t_range_s: (f64, f64)) -> LineFigure {
    let torque = ("disturbance torque τ_U", "τ_U in N·m");
    line_figure(
        PAPER_FIGURE_STEMS[1],
        "Fig. 6 – Disturbance estimation".into(),
        FIGURE_SIZE_PX,
        t_range_s,
        (2, 1),
        vec![
            estimate_panel(
                trace,
                torque,
                "τ_U",
                (Quantity::TauUTrue, Quantity::TauUHat),
            ),
            leakage_panel(trace),
        ],
    )
}

fn speed_error_panel(trace: &TraceSeries) -> Panel {
    signal_panel(
        &SPEED_ERROR,
        vec![series(trace, "e_ω", ACTUAL, SPEED_ERROR.quantity)],
    )
}

fn pressure_error_panel(trace: &TraceSeries) -> Panel {
    signal_panel(
        &PRESSURE_ERROR,
        vec![series(trace, "e_Δp", ACTUAL, PRESSURE_ERROR.quantity)],
    )
}

fn fig7(trace: &TraceSeries, t_range_s: (f64, f64)) -> LineFigure {
    // a signal over its desired value, drawn wide beneath it
    let tracking = |caption, y_desc, (desired, reference), (actual, quantity)| {
        panel(
            caption,
            y_desc,
            YRange::Padded,
            vec![
                series(trace, desired, REFERENCE, reference),
                series(trace, actual, ACTUAL, quantity),
            ],
        )
    };
    line_figure(
        PAPER_FIGURE_STEMS[2],
        "Fig. 7 – Tracking of pressure difference and motor speed".into(),
        FIGURE_SIZE_PX,
        t_range_s,
        (2, 2),
        vec![
            tracking(
                "pressure difference Δp",
                "Δp in bar",
                ("desired Δp_d", Quantity::DpRef),
                ("Δp", Quantity::Dp),
            ),
            tracking(
                "motor speed ω_M",
                "ω_M in rad/s",
                ("desired ω_Md", Quantity::OmegaRef),
                ("ω_M", Quantity::Omega),
            ),
            pressure_error_panel(trace),
            speed_error_panel(trace),
        ],
    )
}

fn fig8(trace: &TraceSeries, t_range_s: (f64, f64)) -> LineFigure {
    // an actuator's tilt angle with its valve command thin behind it
    let tilt = |part: &str, angle: &str, command: &str, quantities: (Quantity, Quantity)| {
        panel(
            &format!("{part}: normalised tilt angle {angle} and valve command {command}"),
            &format!("{angle}, {command} in –"),
            YRange::Padded,
            vec![
                series(trace, &format!("command {command}"), COMMAND, quantities.1),
                series(trace, &format!("tilt angle {angle}"), TRUE, quantities.0),
            ],
        )
    };
    line_figure(
        PAPER_FIGURE_STEMS[3],
        "Fig. 8 – Normalised tilt angles of pump and motor".into(),
        FIGURE_SIZE_PX,
        t_range_s,
        (2, 1),
        vec![
            tilt("pump", "α_P", "u_P", (Quantity::AlphaP, Quantity::UP)),
            tilt("motor", "α_M", "u_M", (Quantity::AlphaM, Quantity::UM)),
        ],
    )
}

fn fig9(trace: &TraceSeries, t_range_s: (f64, f64), extra_leakage_at_s: f64) -> LineFigure {
    let marker = extra_leakage_at_s.is_finite().then(|| {
        (
            extra_leakage_at_s,
            format!("extra leakage from {extra_leakage_at_s} s"),
        )
    });
    let mut panels = vec![
        leakage_panel(trace),
        speed_error_panel(trace),
        pressure_error_panel(trace),
    ];
    for p in &mut panels {
        p.marker = marker.clone();
    }
    line_figure(
        PAPER_FIGURE_STEMS[4],
        match marker {
            Some(_) => format!(
                "Fig. 9 – Leakage estimation and tracking errors with an extra leakage from {extra_leakage_at_s} s"
            ),
            None => "Fig. 9 – Leakage estimation and tracking errors with an extra leakage".into(),
        },
        FIGURE_SIZE_PX,
        t_range_s,
        (3, 1),
        panels,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::files::tests::file_names;
    use hst_sim::trace::TraceRow;
    use std::collections::HashSet;
    use std::f64::consts::TAU;

    /// The series of [`synthetic_rows`].
    fn synthetic(n: usize) -> TraceSeries {
        TraceSeries::from_rows(&synthetic_rows(n))
    }

    /// 2001 rows over 2 s with smooth signals, a small chattering error and
    /// switching valve commands.
    fn synthetic_rows(n: usize) -> Vec<TraceRow> {
        (0..n)
            .map(|i| {
                let t = i as f64 * 1e-3;
                let w = TAU * 0.5;
                let chatter = if i % 2 == 0 { 1.0 } else { -1.0 };
                let omega_ref = 100.0 * (w * t).sin();
                let dp_ref = 50.0 + 20.0 * (w * t).cos();
                TraceRow {
                    t_s: t,
                    omega_ref_rad_s: omega_ref,
                    omega_ref_dot_rad_s2: 100.0 * w * (w * t).cos(),
                    omega_ref_ddot_rad_s3: -100.0 * w * w * (w * t).sin(),
                    omega_ref_dddot_rad_s4: -100.0 * w * w * w * (w * t).cos(),
                    omega_rad_s: omega_ref - 0.2 * (3.0 * w * t).sin() - 0.05 * chatter,
                    omega_meas_rad_s: omega_ref,
                    dp_ref_bar: dp_ref,
                    dp_ref_dot_bar_s: -20.0 * w * (w * t).sin(),
                    dp_ref_ddot_bar_s2: -20.0 * w * w * (w * t).cos(),
                    dp_bar: dp_ref - 0.01 * (5.0 * w * t).sin() - 0.003 * chatter,
                    dp_meas_bar: dp_ref,
                    alpha_p: 0.5 + 0.3 * (w * t).sin(),
                    alpha_m: 0.8 - 0.1 * (w * t).cos(),
                    u_p: 0.5 + 0.3 * (w * t).sin() + 0.2 * chatter,
                    u_m: 0.8 - 0.1 * (w * t).cos() + 0.1 * chatter,
                    s_p: 0.0,
                    s_m: 0.0,
                    q_u_true_m3_s: 1e-5 * (1.0 + 0.5 * (w * t).sin())
                        + if t >= 1.0 { 5e-6 } else { 0.0 },
                    q_u_hat_m3_s: 1e-5 * (1.0 + 0.5 * (w * t - 0.1).sin())
                        + if t >= 1.05 { 5e-6 } else { 0.0 },
                    tau_u_true_nm: 200.0 + 50.0 * (w * t).cos(),
                    tau_u_hat_nm: 200.0 + 50.0 * (w * t - 0.05).cos() + chatter,
                    ..Default::default()
                }
            })
            .collect()
    }

    /// Decodes a PNG and returns (width, height, number of distinct colours).
    fn decode_png(path: &Path) -> (u32, u32, usize) {
        let (w, h, rgb) = crate::plot::target::tests::decode_png(path);
        let colors: HashSet<&[u8]> = rgb.chunks_exact(3).collect();
        (w, h, colors.len())
    }

    fn check_outputs(paths: &[PathBuf]) {
        for path in paths {
            assert!(path.is_file(), "{} missing", path.display());
            match path.extension().and_then(|e| e.to_str()) {
                Some("png") => {
                    let (w, h, colors) = decode_png(path);
                    assert_eq!((w, h), FIGURE_SIZE_PX, "{}", path.display());
                    assert!(colors > 8, "{} has only {colors} colours", path.display());
                }
                Some("svg") => {
                    let text = std::fs::read_to_string(path).unwrap();
                    assert!(text.trim_start().starts_with("<svg"), "{}", path.display());
                    assert!(text.trim_end().ends_with("</svg>"), "{}", path.display());
                    assert!(text.contains("t in s"), "{} lacks x label", path.display());
                }
                other => panic!("unexpected extension {other:?}"),
            }
        }
    }

    #[test]
    fn writes_png_and_svg_of_fig5_to_fig8_without_extra_leakage() {
        let dir = tempfile::tempdir().unwrap();
        let paths = write_paper_figures(dir.path(), &synthetic(2001), None).unwrap();
        assert_eq!(
            file_names(&paths),
            [
                "fig5_references.png",
                "fig5_references.svg",
                "fig6_disturbances.png",
                "fig6_disturbances.svg",
                "fig7_tracking.png",
                "fig7_tracking.svg",
                "fig8_tilt_angles.png",
                "fig8_tilt_angles.svg",
            ]
        );
        check_outputs(&paths);
        // Only the figures, no temporary files left behind.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 8);
    }

    #[test]
    fn writes_fig9_with_marker_when_extra_leakage_is_given() {
        let dir = tempfile::tempdir().unwrap();
        let paths = write_paper_figures(dir.path(), &synthetic(2001), Some(1.0)).unwrap();
        assert_eq!(paths.len(), 10);
        assert_eq!(
            file_names(&paths[8..]),
            ["fig9_extra_leakage.png", "fig9_extra_leakage.svg"]
        );
        check_outputs(&paths);
        let svg = std::fs::read_to_string(&paths[9]).unwrap();
        assert!(svg.contains("extra leakage from 1 s"));
        assert!(svg.contains("q_U in L/min"));
    }

    #[test]
    fn svg_strings_are_the_files_contents() {
        let trace = synthetic(501);
        let dir = tempfile::tempdir().unwrap();
        let paths = write_paper_figures(dir.path(), &trace, Some(0.3)).unwrap();
        let svgs = paper_figures_svg(&trace, Some(0.3)).unwrap();
        let stems: Vec<&str> = svgs.iter().map(|(stem, _)| *stem).collect();
        assert_eq!(stems, PAPER_FIGURE_STEMS);
        for ((_, svg), path) in svgs.iter().zip(paths.iter().skip(1).step_by(2)) {
            assert_eq!(*svg, std::fs::read_to_string(path).unwrap());
        }
        assert_eq!(
            paper_figures_svg(&TraceSeries::new(0), None).unwrap().len(),
            4
        );
    }

    #[test]
    fn svg_labels_carry_units() {
        let dir = tempfile::tempdir().unwrap();
        let paths = write_paper_figures(dir.path(), &synthetic(201), None).unwrap();
        let fig7 = std::fs::read_to_string(&paths[5]).unwrap();
        for label in ["Δp in bar", "ω_M in rad/s", "e_Δp in bar", "e_ω in rad/s"] {
            assert!(fig7.contains(label), "fig7 lacks {label}");
        }
    }

    #[test]
    fn all_zero_data_does_not_panic() {
        let dir = tempfile::tempdir().unwrap();
        let rows: Vec<TraceRow> = (0..2001)
            .map(|i| TraceRow {
                t_s: i as f64 * 1e-3,
                ..TraceRow::default()
            })
            .collect();
        let paths =
            write_paper_figures(dir.path(), &TraceSeries::from_rows(&rows), Some(0.5)).unwrap();
        check_outputs(&paths);
    }

    #[test]
    fn empty_single_and_non_finite_data_do_not_panic() {
        let dir = tempfile::tempdir().unwrap();
        assert_eq!(
            write_paper_figures(dir.path(), &TraceSeries::new(0), None)
                .unwrap()
                .len(),
            8
        );
        let one = [TraceRow::default()];
        assert_eq!(
            write_paper_figures(dir.path(), &TraceSeries::from_rows(&one), Some(f64::NAN))
                .unwrap()
                .len(),
            10
        );
        let mut rows = synthetic_rows(101);
        rows[10].dp_bar = f64::NAN;
        rows[20].omega_rad_s = f64::INFINITY;
        rows[30].t_s = f64::NAN;
        rows[40].q_u_hat_m3_s = f64::NEG_INFINITY;
        let paths =
            write_paper_figures(dir.path(), &TraceSeries::from_rows(&rows), Some(50.0)).unwrap();
        check_outputs(&paths);
    }
}
