//! The experiment's outputs: the table, `results.json`, CSV signals and plots.

use crate::error::SimError;
use crate::experiment::{CaseResult, PaperFigure};
use crate::path::CirclePath;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::fs;
use std::path::Path;

/// The paper's figure for a case, if it gives one.
pub fn paper_figure<'a>(paper: &'a [PaperFigure], case: &CaseResult) -> Option<&'a PaperFigure> {
    let kind = if case.tool_mass_delta_kg == 0.0 { "nominal" } else { "load" };
    paper.iter().find(|p| p.method == case.method && (p.h - case.h).abs() < 1e-12 && p.case == kind)
}

/// The table of all cases, with the paper's figures where it has them.
pub fn table(results: &[CaseResult], paper: &[PaperFigure]) -> String {
    let mut s = String::new();
    let width = results.iter().map(|r| r.method.len()).max().unwrap_or(0).max(9);
    let _ = writeln!(
        s,
        "{:<width$} {:>6} {:>6} {:<10} {:>13} {:>13} {:>9} {:>10} {:>6}",
        "method", "h [ms]", "dm[kg]", "hold", "max err [mm]", "+settle [mm]", "paper", "residual", "iters"
    );
    for r in results {
        let paper = paper_figure(paper, r).map_or("-".to_owned(), |p| format!("{:.2}", p.max_path_error_mm));
        let residual = if r.max_constraint_residual_m.is_nan() { "-".to_owned() } else { format!("{:.1e}", r.max_constraint_residual_m) };
        let _ = writeln!(
            s,
            "{:<width$} {:>6} {:>+6.0} {:<10} {:>13} {:>13} {:>9} {:>10} {:>6.2}",
            r.method,
            r.h * 1e3,
            r.tool_mass_delta_kg,
            r.hold,
            significant(r.max_path_error_mm),
            significant(r.max_path_error_whole_run_mm),
            paper,
            residual,
            r.newton_iterations_mean
        );
    }
    s
}

/// Four significant digits, fixed-point where readable.
fn significant(v: f64) -> String {
    if v == 0.0 || (1e-3..1e4).contains(&v.abs()) { format!("{v:.4}") } else { format!("{v:.3e}") }
}

/// The convergence table.
pub fn convergence_table(rows: &[crate::experiment::ConvergenceRow]) -> String {
    let mut s = String::from("open loop (no PID), nominal plant: max path error [mm] and observed order\n");
    if let Some(first) = rows.first() {
        let _ = write!(s, "{:<5} {:<10} {:<8}", "order", "hold", "start");
        for h in &first.h {
            let _ = write!(s, " {:>12}", format!("h={}ms", h * 1e3));
        }
        let _ = writeln!(s, "  observed orders");
    }
    for r in rows {
        let _ = write!(s, "{:<5} {:<10} {:<8}", r.order, r.hold, r.startup);
        for e in &r.max_path_error_mm {
            let _ = write!(s, " {:>12}", significant(*e));
        }
        let orders: Vec<String> = r.observed_order.iter().map(|o| format!("{o:.2}")).collect();
        let _ = writeln!(s, "  {}", orders.join(", "));
    }
    s
}

/// `results.json`: the cases, and the identified tool masses.
pub fn results_json(results: &[CaseResult], identification: &[crate::payload::IdentifiedMass]) -> String {
    serde_json::to_string_pretty(&serde_json::json!({ "cases": results, "identification": identification })).expect("results serialise") + "\n"
}

/// File stem of a case's signals.
pub fn case_stem(r: &CaseResult) -> String {
    format!("{}_h{}us_dm{:+}kg", r.method, (r.h * 1e6).round(), r.tool_mass_delta_kg)
}

/// The signals of a run as CSV, one row per sample.
pub fn signals_csv(outcome: &crate::run::Outcome) -> String {
    let m = outcome.trace.first().map_or(0, |row| row.u.len());
    let mut s = String::from("t,ref_x,ref_y,ref_z,tool_x,tool_y,tool_z,error_mm");
    for (prefix, count) in [("u_ffw", m), ("u", m), ("qm_ref", m), ("qm", m)] {
        for j in 1..=count {
            let _ = write!(s, ",{prefix}{j}");
        }
    }
    s.push('\n');
    for row in &outcome.trace {
        let _ = write!(s, "{}", row.t);
        for v in row.reference.iter().chain(row.tool.iter()) {
            let _ = write!(s, ",{v}");
        }
        let _ = write!(s, ",{}", row.error * 1e3);
        for v in row.u_ffw.iter().chain(&row.u).chain(&row.q_m_ref).chain(&row.q_m) {
            let _ = write!(s, ",{v}");
        }
        s.push('\n');
    }
    s
}

/// A named curve.
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// Points.
    pub points: Vec<(f64, f64)>,
}

fn bounds(series: &[Series], log: bool) -> (f64, f64, f64, f64) {
    let points = series.iter().flat_map(|s| s.points.iter()).filter(|(_, y)| !log || *y > 0.0);
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y) in points {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0.partial_cmp(&x1) != Some(std::cmp::Ordering::Less) {
        (x0, x1) = (0.0, 1.0);
    }
    if y0.partial_cmp(&y1) != Some(std::cmp::Ordering::Less) {
        (y0, y1) = if log { (1e-6, 1.0) } else { (y0 - 1.0, y0 + 1.0) };
    }
    if log {
        (x0, x1, y0 / 2.0, y1 * 2.0)
    } else {
        let pad = 0.05 * (y1 - y0);
        (x0, x1, y0 - pad, y1 + pad)
    }
}

/// An axis label: powers of ten on log axes, else at most three decimals.
fn tick(v: f64, log: bool) -> String {
    if log {
        return format!("{v:.0e}");
    }
    if v == 0.0 || (1e-3..1e5).contains(&v.abs()) {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        format!("{v:.1e}")
    }
}

const COLOURS: [RGBColor; 6] =
    [RGBColor(31, 119, 180), RGBColor(214, 39, 40), RGBColor(44, 160, 44), RGBColor(148, 103, 189), RGBColor(255, 127, 14), RGBColor(23, 190, 207)];

fn draw<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, title: &str, axes: (&str, &str), series: &[Series], log: bool, equal: bool) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    area.fill(&WHITE).map_err(err)?;
    let (mut x0, mut x1, mut y0, mut y1) = bounds(series, log);
    if equal {
        let (cx, cy, half) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0, (x1 - x0).max(y1 - y0) / 2.0 * 1.05);
        (x0, x1, y0, y1) = (cx - half, cx + half, cy - half, cy + half);
    }
    let mut builder = ChartBuilder::on(area);
    builder.caption(title, ("sans-serif", 20)).margin(12).x_label_area_size(40).y_label_area_size(70);
    macro_rules! finish {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(axes.0)
                .y_desc(axes.1)
                .x_label_formatter(&|v| tick(*v, false))
                .y_label_formatter(&|v| tick(*v, log))
                .draw()
                .map_err(err)?;
            for (i, s) in series.iter().enumerate() {
                let colour = COLOURS[i % COLOURS.len()];
                let points = s.points.iter().copied().filter(|(_, y)| !log || *y > 0.0);
                chart
                    .draw_series(LineSeries::new(points, colour.stroke_width(2)))
                    .map_err(err)?
                    .label(s.name.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(err)?;
        }};
    }
    if log {
        finish!(builder.build_cartesian_2d(x0..x1, (y0..y1).log_scale()).map_err(err)?);
    } else {
        finish!(builder.build_cartesian_2d(x0..x1, y0..y1).map_err(err)?);
    }
    area.present().map_err(err)
}

/// Write an SVG line plot.
pub fn plot(path: &Path, title: &str, axes: (&str, &str), series: &[Series], log: bool, equal: bool) -> Result<(), SimError> {
    let size = if equal { (700, 700) } else { (900, 500) };
    let area = SVGBackend::new(path, size).into_drawing_area();
    draw(&area, title, axes, series, log, equal).map_err(|e| SimError::output(path.display(), e))
}

/// Fig. 6: the path angle and its derivatives, each scaled to its peak.
pub fn path_angle_series(path: &CirclePath, end: f64) -> Vec<Series> {
    let n = 2000;
    let samples: Vec<(f64, [f64; 5])> = (0..=n)
        .map(|i| {
            let t = end * i as f64 / n as f64;
            (t, path.angle.at(t))
        })
        .collect();
    let names = ["Q", "Q'", "Q''", "Q'''", "Q''''"];
    (0..5)
        .map(|k| {
            let peak = samples.iter().map(|(_, s)| s[k].abs()).fold(0.0, f64::max).max(1e-300);
            Series { name: format!("{} / {:.3e}", names[k], peak), points: samples.iter().map(|(t, s)| (*t, s[k] / peak)).collect() }
        })
        .collect()
}

/// Write a text file, creating its folder.
pub fn write(path: &Path, contents: &str) -> Result<(), SimError> {
    if let Some(dir) = path.parent() {
        fs::create_dir_all(dir).map_err(|e| SimError::output(dir.display(), e))?;
    }
    fs::write(path, contents).map_err(|e| SimError::output(path.display(), e))
}
