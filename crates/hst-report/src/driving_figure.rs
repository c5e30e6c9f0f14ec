//! The figure of a run under the driving functions (`[operator]`): the
//! vehicle's speed, the line pressures with the cap on Δp_d, the engine's
//! speed with its thresholds, and the operator's pedals and lever, over a
//! common time axis. `hst run` writes it beside the paper's figures when
//! the scenario has an `[operator]` section.

use std::path::{Path, PathBuf};

use plotters::style::RGBColor;

use crate::line_figure::{line_figure, panel, LineFigure};
use crate::plot::axes::YRange;
use crate::plot::files::write_figures;
use crate::plot::series::{series, time_range_of, Quantity, Series, TraceSeries};
use crate::plot::style::{LineStyle, BLUE, VERMILLION};
use crate::plot::target::figures_svg;
use crate::plot::FigureError;

/// The file stem of the figure (`driving.png`, `driving.svg`).
pub const DRIVING_FIGURE_STEM: &str = "driving";

/// Size of the PNG in pixels.
const SIZE_PX: (u32, u32) = (1200, 900);

const MAIN: LineStyle = LineStyle::new(BLUE, 2);
const SECOND: LineStyle = LineStyle::new(VERMILLION, 2);
const THIRD: LineStyle = LineStyle::new(RGBColor(0, 158, 115), 2);
/// A threshold or a cap: thin and grey.
const LIMIT: LineStyle = LineStyle::new(RGBColor(120, 120, 120), 1);

/// The engine speeds the figure marks, rpm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EngineThresholds {
    /// Where anti-stall lets the pump take no torque
    /// (`operator.stall_speed_rpm`).
    pub anti_stall_rpm: f64,
    /// Below it the engine stalls (`engine.stall_rpm`).
    pub stall_rpm: f64,
}

/// Writes the figure as `driving.png` and `driving.svg` into `dir`;
/// returns the two paths.
pub fn write_driving_figure(
    dir: &Path,
    trace: &TraceSeries,
    thresholds: EngineThresholds,
) -> Result<Vec<PathBuf>, FigureError> {
    write_figures(dir, &[driving_figure(trace, thresholds)])
}

/// The SVG markup of the figure, as `driving.svg` would hold it.
pub fn driving_figure_svg(
    trace: &TraceSeries,
    thresholds: EngineThresholds,
) -> Result<String, FigureError> {
    let mut svgs = figures_svg(&[driving_figure(trace, thresholds)])?;
    Ok(svgs.pop().map(|(_, s)| s).unwrap_or_default())
}

/// A horizontal line at `y` over the figure's time span.
fn level(label: &str, y: f64, t_range_s: (f64, f64)) -> Series {
    Series {
        label: label.to_string(),
        style: LIMIT,
        points: vec![(t_range_s.0, y), (t_range_s.1, y)],
    }
}

/// A limit of the trace's that varies over time.
fn limit(trace: &TraceSeries, label: &str, y: Quantity) -> Series {
    series(trace, label, LIMIT, y)
}

fn driving_figure(trace: &TraceSeries, thresholds: EngineThresholds) -> LineFigure {
    let t = time_range_of([trace]);
    line_figure(
        DRIVING_FIGURE_STEM,
        "Driving functions – speed, pressures, engine speed and the operator's inputs".into(),
        SIZE_PX,
        t,
        (2, 2),
        vec![
            panel(
                "vehicle speed",
                "v in km/h",
                YRange::Padded,
                vec![series(trace, "v", MAIN, Quantity::VehicleSpeedKmH)],
            ),
            panel(
                "line pressures",
                "p in bar",
                YRange::Padded,
                vec![
                    limit(trace, "cap |Δp_d|", Quantity::DpCap),
                    series(trace, "p_A", MAIN, Quantity::PA),
                    series(trace, "p_B", SECOND, Quantity::PB),
                ],
            ),
            panel(
                "engine speed",
                "n_E in rpm",
                YRange::Padded,
                vec![
                    level(
                        &format!("anti-stall {:.0}", thresholds.anti_stall_rpm),
                        thresholds.anti_stall_rpm,
                        t,
                    ),
                    level(
                        &format!("stall {:.0}", thresholds.stall_rpm),
                        thresholds.stall_rpm,
                        t,
                    ),
                    series(trace, "n_E", MAIN, Quantity::EngineSpeedRpm),
                ],
            ),
            panel(
                "operator",
                "pedal, lever in –",
                YRange::Padded,
                vec![
                    series(trace, "pedal", MAIN, Quantity::Pedal),
                    series(trace, "inching", SECOND, Quantity::Inching),
                    series(trace, "lever F 1, R −1", THIRD, Quantity::Direction),
                ],
            ),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use hst_sim::trace::TraceRow;

    fn rows() -> Vec<TraceRow> {
        (0..3001)
            .map(|i| {
                let t = i as f64 * 1e-3;
                TraceRow {
                    t_s: t,
                    vehicle_speed_km_h: 5.0 * t,
                    p_a_bar: 20.0 + 100.0 * t,
                    p_b_bar: 20.0,
                    dp_cap_bar: 400.0,
                    engine_speed_rpm: 2100.0 - 100.0 * t,
                    pedal: (t / 2.0).min(1.0),
                    direction: if t < 2.0 { 1.0 } else { -1.0 },
                    inching: 0.0,
                    ..Default::default()
                }
            })
            .collect()
    }

    #[test]
    fn the_figure_has_its_panels_units_and_thresholds() {
        let trace = TraceSeries::from_rows(&rows());
        let marks = EngineThresholds {
            anti_stall_rpm: 1100.0,
            stall_rpm: 500.0,
        };
        let svg = driving_figure_svg(&trace, marks).unwrap();
        for text in [
            "v in km/h",
            "p in bar",
            "n_E in rpm",
            "anti-stall 1100",
            "stall 500",
            "inching",
            "cap |Δp_d|",
        ] {
            assert!(svg.contains(text), "{text}");
        }
        let dir = tempfile::tempdir().unwrap();
        let paths = write_driving_figure(dir.path(), &trace, marks).unwrap();
        let names: Vec<String> = paths
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["driving.png", "driving.svg"]);
        assert_eq!(std::fs::read_to_string(&paths[1]).unwrap(), svg);
    }
}
