//! The paper's figures from logs, as PNG files (plotters, no system
//! libraries; text in DejaVu Sans, bundled).
//!
//! Owns the seven plots of `octohil report --plots`: the trajectory against
//! the desired one (paper Fig. 5), relative position (Fig. 6), relative MRP
//! (Fig. 7), control force (Fig. 8), control torque (Fig. 9), per-axis thrust
//! (Fig. 10) and the wake-up latency distribution (a percentile plot, log
//! scales). Several logs are overlaid, one colour each, as the paper overlays
//! controllers. Lines of more than [`MAX_POINTS`] samples are thinned by a
//! fixed stride for drawing only; every figure and metric elsewhere uses
//! every sample. Nothing here reads anything but a [`RunLog`].

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use crate::reader::RunLog;
use crate::record::CycleLog;
use crate::timing::Latency;

/// Samples drawn per line at most.
pub const MAX_POINTS: usize = 4000;
/// Pixel size of every figure.
const SIZE: (u32, u32) = (1200, 900);
const FONT: &str = "sans-serif";

/// A plot that cannot be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("plot {path}: {reason}")]
pub struct PlotError {
    /// The file.
    pub path: PathBuf,
    /// Why.
    pub reason: String,
}

/// One log to draw, with the name its lines get in the legend.
#[derive(Clone, Copy, Debug)]
pub struct Labelled<'a> {
    /// Legend text.
    pub label: &'a str,
    /// The log.
    pub log: &'a RunLog,
}

/// Line colours, one per log, in order.
const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

fn colour(i: usize) -> RGBColor {
    COLOURS[i % COLOURS.len()]
}

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // A failure here shows up as an error when text is drawn.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
    });
}

/// The stride that keeps a line of `n` samples under [`MAX_POINTS`].
fn stride(n: usize) -> usize {
    n.div_ceil(MAX_POINTS).max(1)
}

/// `(t, value)` of one quantity of a log, thinned for drawing.
fn series(log: &RunLog, value: impl Fn(&CycleLog) -> f64) -> Vec<(f64, f64)> {
    let rate = log.info.rate_hz;
    log.cycles
        .iter()
        .step_by(stride(log.cycles.len()))
        .map(|c| (c.cycle as f64 / rate, value(c)))
        .collect()
}

/// The smallest and largest of `values`, widened so a flat line still has a
/// range, and finite whatever comes in.
fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9_f64.max(hi.abs().max(lo.abs()) * 1e-6));
    (lo - pad, hi + pad)
}

fn plot_error(path: &Path, e: impl std::fmt::Display) -> PlotError {
    PlotError {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

/// The legend of `chart`'s labelled series, in every figure's one style.
fn legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    path: &Path,
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    font_size: u32,
) -> Result<(), PlotError> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, font_size))
        .draw()
        .map_err(|e| plot_error(path, e))
}

/// The per-cycle quantities the time plots draw.
#[derive(Clone, Copy, Debug)]
enum Field {
    PositionError,
    AttitudeError,
    Wrench,
    AxisThrust,
}

impl Field {
    fn value(self, c: &CycleLog, i: usize) -> f64 {
        match self {
            Self::PositionError => c.position_error[i],
            Self::AttitudeError => c.attitude_error[i],
            Self::Wrench => c.wrench[i],
            Self::AxisThrust => c.axis_thrust[i],
        }
    }
}

/// A figure of stacked panels against time: one panel per `(label, index)`
/// of `field`.
fn components(
    path: &Path,
    title: &str,
    field: Field,
    panels: &[(&str, usize)],
    runs: &[Labelled<'_>],
) -> Result<(), PlotError> {
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let root = root
        .titled(title, (FONT, 28))
        .map_err(|e| plot_error(path, e))?;
    let areas = root.split_evenly((panels.len(), 1));
    let t_end = runs
        .iter()
        .map(|r| r.log.cycles.len() as f64 / r.log.info.rate_hz)
        .fold(0.0_f64, f64::max)
        .max(1e-3);
    for (i, ((ylabel, index), area)) in panels.iter().zip(areas.iter()).enumerate() {
        let lines: Vec<Vec<(f64, f64)>> = runs
            .iter()
            .map(|r| series(r.log, |c| field.value(c, *index)))
            .collect();
        let (lo, hi) = bounds(lines.iter().flatten().map(|p| p.1));
        let mut chart = ChartBuilder::on(area)
            .margin(8)
            .x_label_area_size(if i + 1 == panels.len() { 40 } else { 20 })
            .y_label_area_size(80)
            .build_cartesian_2d(0.0..t_end, lo..hi)
            .map_err(|e| plot_error(path, e))?;
        let mut mesh = chart.configure_mesh();
        mesh.y_desc(*ylabel).label_style((FONT, 14));
        if i + 1 == panels.len() {
            mesh.x_desc("t [s]");
        }
        mesh.draw().map_err(|e| plot_error(path, e))?;
        for (j, (line, run)) in lines.into_iter().zip(runs).enumerate() {
            let c = colour(j);
            let drawn = chart
                .draw_series(LineSeries::new(line, c.stroke_width(2)))
                .map_err(|e| plot_error(path, e))?;
            if i == 0 {
                drawn.label(run.label).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(3))
                });
            }
        }
        if i == 0 && !runs.is_empty() {
            legend(path, &mut chart, SeriesLabelPosition::MiddleRight, 14)?;
        }
    }
    root.present().map_err(|e| plot_error(path, e))
}

/// Fig. 5: the flown trajectory against the desired one, in 3D (height up).
fn trajectory(path: &Path, runs: &[Labelled<'_>]) -> Result<(), PlotError> {
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let pos = |p: &crate::record::Pose| (p.position[0], p.position[2], p.position[1]);
    let all = || {
        runs.iter()
            .flat_map(|r| r.log.cycles.iter())
            .flat_map(|c| [pos(&c.vehicle), pos(&c.desired)])
    };
    let (x0, x1) = bounds(all().map(|p| p.0));
    let (z0, z1) = bounds(all().map(|p| p.1));
    let (y0, y1) = bounds(all().map(|p| p.2));
    let mut chart = ChartBuilder::on(&root)
        .caption("Trajectory against desired (Fig. 5)", (FONT, 28))
        .margin(20)
        .build_cartesian_3d(x0..x1, z0..z1, y0..y1)
        .map_err(|e| plot_error(path, e))?;
    chart.with_projection(|mut p| {
        p.pitch = 0.35;
        p.yaw = 0.6;
        p.scale = 0.85;
        p.into_matrix()
    });
    chart
        .configure_axes()
        .label_style((FONT, 14))
        .draw()
        .map_err(|e| plot_error(path, e))?;
    if let Some(first) = runs.first() {
        let step = stride(first.log.cycles.len());
        chart
            .draw_series(LineSeries::new(
                first
                    .log
                    .cycles
                    .iter()
                    .step_by(step)
                    .map(|c| pos(&c.desired)),
                BLACK.stroke_width(2),
            ))
            .map_err(|e| plot_error(path, e))?
            .label("desired")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], BLACK.stroke_width(3)));
    }
    for (j, run) in runs.iter().enumerate() {
        let c = colour(j);
        let step = stride(run.log.cycles.len());
        chart
            .draw_series(LineSeries::new(
                run.log.cycles.iter().step_by(step).map(|c| pos(&c.vehicle)),
                c.stroke_width(2),
            ))
            .map_err(|e| plot_error(path, e))?
            .label(run.label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(3)));
    }
    legend(path, &mut chart, SeriesLabelPosition::MiddleRight, 16)?;
    root.draw(&Text::new(
        "x [m] across, z [m] up, y [m] into the page",
        (20, (SIZE.1 - 30) as i32),
        (FONT, 16),
    ))
    .map_err(|e| plot_error(path, e))?;
    root.present().map_err(|e| plot_error(path, e))
}

/// Percentiles drawn: from the median to 1 - 1e-5, evenly in "nines".
fn percentile_points(l: &Latency) -> Vec<(f64, f64)> {
    let h = l.histogram();
    if h.is_empty() {
        return Vec::new();
    }
    (0..=100)
        .map(|i| {
            // 1/(1-q) from 2 to 1e5.
            let nines = std::f64::consts::LOG10_2
                + (5.0 - std::f64::consts::LOG10_2) * f64::from(i) / 100.0;
            let q = 1.0 - 10f64.powf(-nines);
            let x = 10f64.powf(nines);
            (x, (h.value_at_quantile(q) as f64 / 1000.0).max(1e-3))
        })
        .collect()
}

/// The latency distributions of the runs that measured them.
fn latency(path: &Path, runs: &[Labelled<'_>]) -> Result<(), PlotError> {
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let quantities = ["wakeup", "round_trip", "cycle"];
    let mut lines = Vec::new();
    for (j, run) in runs.iter().enumerate() {
        let t = run.log.timings();
        for (k, name) in quantities.iter().enumerate() {
            if let Some((_, l)) = t.named().into_iter().find(|(n, _)| n == name) {
                let points = percentile_points(l);
                if !points.is_empty() {
                    lines.push((format!("{name} ({})", run.label), j, k, points));
                }
            }
        }
    }
    let caption = if lines.is_empty() {
        "Latency percentiles: none recorded (sim logs measure no timing)"
    } else {
        "Wake-up, round-trip and cycle latency percentiles"
    };
    let (lo, hi) = lines
        .iter()
        .flat_map(|l| l.3.iter().map(|p| p.1))
        .fold((f64::INFINITY, 0.0_f64), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    let (lo, hi) = if lo.is_finite() {
        (lo * 0.7, hi * 1.5)
    } else {
        (1.0, 1000.0)
    };
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, (FONT, 26))
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d((1.0..1.0e5).log_scale(), (lo..hi).log_scale())
        .map_err(|e| plot_error(path, e))?;
    chart
        .configure_mesh()
        .x_desc("1 / (1 - percentile): 10 = p90, 100 = p99, 1000 = p99.9")
        .y_desc("latency [µs]")
        .label_style((FONT, 14))
        .draw()
        .map_err(|e| plot_error(path, e))?;
    for (label, run, quantity, points) in lines {
        // A colour per line; the width tells the quantity across runs.
        let c = colour(run * quantities.len() + quantity);
        let width = [3, 2, 2][quantity];
        chart
            .draw_series(LineSeries::new(points, c.stroke_width(width)))
            .map_err(|e| plot_error(path, e))?
            .label(label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(width))
            });
    }
    legend(path, &mut chart, SeriesLabelPosition::UpperLeft, 14)?;
    root.present().map_err(|e| plot_error(path, e))
}

/// The file names of the seven plots, in the paper's order.
pub const FILES: [&str; 7] = [
    "fig5_trajectory.png",
    "fig6_relative_position.png",
    "fig7_relative_mrp.png",
    "fig8_control_force.png",
    "fig9_control_torque.png",
    "fig10_axis_thrust.png",
    "latency_percentiles.png",
];

/// Writes the seven plots of `runs` into `dir` (created if missing) and
/// returns their paths.
pub fn write_all(dir: &Path, runs: &[Labelled<'_>]) -> Result<Vec<PathBuf>, PlotError> {
    register_font();
    std::fs::create_dir_all(dir).map_err(|e| plot_error(dir, e))?;
    let path = |name: &str| dir.join(name);
    let paths: Vec<PathBuf> = FILES.iter().map(|f| path(f)).collect();
    trajectory(&paths[0], runs)?;
    components(
        &paths[1],
        "Relative position r_BD, body frame (Fig. 6)",
        Field::PositionError,
        &[("x [m]", 0), ("y [m]", 1), ("z [m]", 2)],
        runs,
    )?;
    components(
        &paths[2],
        "Relative MRP p_BD (Fig. 7)",
        Field::AttitudeError,
        &[("p1", 0), ("p2", 1), ("p3", 2)],
        runs,
    )?;
    components(
        &paths[3],
        "Applied control force, body frame (Fig. 8)",
        Field::Wrench,
        &[("f_x [N]", 0), ("f_y [N]", 1), ("f_z [N]", 2)],
        runs,
    )?;
    components(
        &paths[4],
        "Applied control torque, body frame (Fig. 9)",
        Field::Wrench,
        &[("τ_x [N·m]", 3), ("τ_y [N·m]", 4), ("τ_z [N·m]", 5)],
        runs,
    )?;
    components(
        &paths[5],
        "Per-axis thrust (Fig. 10)",
        Field::AxisThrust,
        &[("F1 [N]", 0), ("F2 [N]", 1), ("F3 [N]", 2), ("F4 [N]", 3)],
        runs,
    )?;
    latency(&paths[6], runs)?;
    Ok(paths)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_lines_are_thinned_under_the_limit() {
        assert_eq!(stride(10), 1);
        assert_eq!(stride(MAX_POINTS), 1);
        assert_eq!(stride(MAX_POINTS + 1), 2);
        assert!(600_000usize.div_ceil(stride(600_000)) <= MAX_POINTS);
    }

    #[test]
    fn bounds_are_finite_and_never_empty() {
        assert_eq!(bounds([f64::NAN].into_iter()), (-1.0, 1.0));
        let (lo, hi) = bounds([2.0, 2.0].into_iter());
        assert!(lo < 2.0 && hi > 2.0);
        let (lo, hi) = bounds([0.0, f64::INFINITY, 10.0].into_iter());
        assert!(lo < 0.0 && hi > 10.0 && hi < 11.0);
    }
}
