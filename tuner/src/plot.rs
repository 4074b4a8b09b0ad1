//! A picture of a run in the style of the paper's figures: the world and its obstacles, the
//! force field as arrows, the path, and the middle goals. SVG, drawn with `plotters`.

use std::path::Path;

use models::scenario::Scenario;
use models::world::{Shape, shape_nearest};
use navigator::Params;
use plotters::prelude::*;

use crate::metrics::Metrics;
use crate::sim::Trajectory;

/// A picture that could not be drawn or written: the file, and the drawing backend's
/// message.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct PlotError {
    /// The SVG file.
    pub path: std::path::PathBuf,
    /// What plotters said.
    pub message: String,
}

/// The APF force at (x, y) with the world's obstacles known exactly: each shape's nearest
/// boundary point stands for one obstacle, as a lidar cluster's nearest return does.
pub fn field_at(scenario: &Scenario, p: &Params, x: f64, y: f64) -> (f64, f64) {
    let g = &p.gains;
    let mut f = (
        g.zeta * (scenario.goal.0 - x),
        g.zeta * (scenario.goal.1 - y),
    );
    for s in &scenario.world.shapes {
        let (ox, oy) = shape_nearest(s, x, y);
        let d = (x - ox).hypot(y - oy);
        if d > 0.0 && d <= g.q_star_m {
            let m = g.eta * (1.0 / d - 1.0 / g.q_star_m) / (d * d);
            f.0 += m * (x - ox) / d;
            f.1 += m * (y - oy) / d;
        }
    }
    f
}

/// Writes the picture of `traj` to `path` (SVG).
pub fn write_svg(
    path: &Path,
    scenario: &Scenario,
    params: &Params,
    traj: &Trajectory,
    metrics: &Metrics,
) -> Result<(), PlotError> {
    let e = |x: &dyn std::fmt::Display| PlotError {
        path: path.to_path_buf(),
        message: x.to_string(),
    };
    // Extent: obstacles, start, goal, path; square, so that the field is not distorted.
    let mut pts: Vec<(f64, f64)> = traj.samples.iter().map(|s| (s.pose.0, s.pose.1)).collect();
    pts.push((scenario.start.0, scenario.start.1));
    pts.push((scenario.goal.0, scenario.goal.1));
    if let Some(b) = scenario.world.bounds() {
        pts.push((b.0, b.1));
        pts.push((b.2, b.3));
    }
    let (mut x0, mut y0, mut x1, mut y1) = (
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in pts.iter().filter(|p| p.0.is_finite() && p.1.is_finite()) {
        x0 = x0.min(x);
        y0 = y0.min(y);
        x1 = x1.max(x);
        y1 = y1.max(y);
    }
    let span = (x1 - x0).max(y1 - y0) + 1.0;
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (x0, x1, y0, y1) = (
        cx - span / 2.0,
        cx + span / 2.0,
        cy - span / 2.0,
        cy + span / 2.0,
    );

    let root = SVGBackend::new(path, (820, 860)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let caption = format!(
        "{} — {} at t = {:.1} s, path {:.2} m, min clearance {:.2} m",
        scenario.name,
        if metrics.success {
            "reached".to_string()
        } else {
            format!("NOT reached ({})", metrics.end.describe())
        },
        metrics.time_s,
        metrics.path_length_m,
        metrics.min_clearance_m
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(44)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc("x [m]")
        .y_desc("y [m]")
        .light_line_style(WHITE)
        .draw()
        .map_err(|x| e(&x))?;

    // The force field: arrows of equal length along F on a 24 × 24 grid.
    let n = 24;
    let len = span / n as f64 * 0.7;
    let arrow = RGBColor(110, 150, 220);
    for i in 0..n {
        for j in 0..n {
            let x = x0 + (i as f64 + 0.5) * span / n as f64;
            let y = y0 + (j as f64 + 0.5) * span / n as f64;
            if scenario.world.distance(x, y) <= 0.0 {
                continue;
            }
            let f = field_at(scenario, params, x, y);
            let m = f.0.hypot(f.1);
            if m <= 0.0 || !m.is_finite() {
                continue;
            }
            let (ux, uy) = (f.0 / m, f.1 / m);
            let tip = (x + len * ux, y + len * uy);
            let head = 0.3 * len;
            let left = (
                tip.0 - head * (ux * 0.87 - uy * 0.5),
                tip.1 - head * (uy * 0.87 + ux * 0.5),
            );
            let right = (
                tip.0 - head * (ux * 0.87 + uy * 0.5),
                tip.1 - head * (uy * 0.87 - ux * 0.5),
            );
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(x, y), tip],
                    arrow.stroke_width(1),
                )))
                .map_err(|x| e(&x))?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![left, tip, right],
                    arrow.stroke_width(1),
                )))
                .map_err(|x| e(&x))?;
        }
    }

    // Obstacles.
    let grey = RGBColor(90, 90, 90);
    for s in &scenario.world.shapes {
        match s {
            Shape::Circle { x, y, r } => {
                let poly: Vec<(f64, f64)> = (0..36)
                    .map(|k| {
                        let a = k as f64 * std::f64::consts::TAU / 36.0;
                        (x + r * a.cos(), y + r * a.sin())
                    })
                    .collect();
                chart
                    .draw_series(std::iter::once(Polygon::new(poly, grey.filled())))
                    .map_err(|x| e(&x))?;
            }
            Shape::Polygon(p) => {
                chart
                    .draw_series(std::iter::once(Polygon::new(p.clone(), grey.filled())))
                    .map_err(|x| e(&x))?;
            }
            Shape::Segment(a, b) => {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![*a, *b],
                        grey.stroke_width(4),
                    )))
                    .map_err(|x| e(&x))?;
            }
        }
    }

    // Path, middle goals (once a second), start and goal.
    let path_pts: Vec<(f64, f64)> = traj.samples.iter().map(|s| (s.pose.0, s.pose.1)).collect();
    chart
        .draw_series(LineSeries::new(path_pts, BLUE.stroke_width(2)))
        .map_err(|x| e(&x))?
        .label("path")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLUE.stroke_width(2)));
    let every = (1.0 / scenario.control_period_s).round().max(1.0) as usize;
    chart
        .draw_series(
            traj.samples
                .iter()
                .step_by(every)
                .map(|s| Circle::new((s.control.mid.0, s.control.mid.1), 3, RED.filled())),
        )
        .map_err(|x| e(&x))?
        .label("middle goals (1 s)")
        .legend(|(x, y)| Circle::new((x + 9, y), 3, RED.filled()));
    let green = RGBColor(0, 150, 60);
    chart
        .draw_series(std::iter::once(TriangleMarker::new(
            (scenario.start.0, scenario.start.1),
            8,
            green.filled(),
        )))
        .map_err(|x| e(&x))?
        .label("start")
        .legend(move |(x, y)| TriangleMarker::new((x + 9, y), 6, green.filled()));
    chart
        .draw_series(std::iter::once(Cross::new(
            (scenario.goal.0, scenario.goal.1),
            8,
            BLACK.stroke_width(3),
        )))
        .map_err(|x| e(&x))?
        .label("goal")
        .legend(|(x, y)| Cross::new((x + 9, y), 6, BLACK.stroke_width(2)));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))?;
    Ok(())
}

/// Writes the convergence curve of a search to `path` (SVG): the cost J of every
/// evaluation, and the best so far.
pub fn write_convergence(path: &Path, costs: &[f64], title: &str) -> Result<(), PlotError> {
    let e = |x: &dyn std::fmt::Display| PlotError {
        path: path.to_path_buf(),
        message: x.to_string(),
    };
    let finite: Vec<f64> = costs.iter().copied().filter(|c| c.is_finite()).collect();
    let hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
    let (lo, hi) = if lo.is_finite() && hi > lo {
        (lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo))
    } else {
        (0.0, 1.0)
    };
    let root = SVGBackend::new(path, (820, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(0f64..(costs.len().max(2) as f64), lo..hi)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc("evaluation")
        .y_desc("cost J")
        .draw()
        .map_err(|x| e(&x))?;
    chart
        .draw_series(
            costs
                .iter()
                .enumerate()
                .filter(|(_, c)| c.is_finite())
                .map(|(i, c)| Circle::new((i as f64, *c), 2, RGBColor(150, 150, 150).filled())),
        )
        .map_err(|x| e(&x))?
        .label("evaluation")
        .legend(|(x, y)| Circle::new((x, y), 3, RGBColor(150, 150, 150).filled()));
    let mut best = f64::INFINITY;
    let curve: Vec<(f64, f64)> = costs
        .iter()
        .enumerate()
        .map(|(i, c)| {
            best = best.min(*c);
            (i as f64, best)
        })
        .collect();
    chart
        .draw_series(LineSeries::new(curve, BLUE.stroke_width(2)))
        .map_err(|x| e(&x))?
        .label("best so far")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLUE.stroke_width(2)));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))
}
