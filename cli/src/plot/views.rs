//! The path figure: x–y, x–z and y–z views of the arm, the base origin, the RCM and the target
//! and achieved paths (mm, equal scales on both axes), a detail view of the paths along the
//! axis in which they are thinnest, and the legend under them.

use std::ops::Range;

use nalgebra::Vector3;
use plotters::prelude::*;

use super::{ACHIEVED, FAILED, PathPlot, TARGET, arms, legend, sci};
use crate::render::marks::{distinct_pixels, segments, ticks};
use crate::render::{Area, Backend, drawing, font, panel};

/// A 2-D view of the 3-D data: which coordinates go right and up.
struct View {
    caption: String,
    x: usize,
    y: usize,
    /// Paths only, zoomed in (no arm, base or RCM).
    detail: bool,
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// Draws the path figure of `d` on `root`.
pub(super) fn draw(d: &PathPlot, root: &Area) -> Result<(), String> {
    let max_pe = d.position_error.iter().copied().fold(0.0, f64::max);
    let max_oe = d.orientation_error.iter().copied().fold(0.0, f64::max);
    let rest = panel::titled(
        root,
        &[
            d.header(),
            format!(
                "{}: {}, {}; max position error {} mm, max orientation error {} rad",
                d.source,
                crate::count(d.target.len(), "point"),
                d.failed_text(),
                sci(max_pe * 1e3),
                sci(max_oe)
            ),
        ],
    )?;
    let (body, strip) = rest.split_vertically(rest.dim_in_pixel().1 - 110);
    // The detail view looks along the axis in which the target path is thinnest.
    let ext = |k: usize| {
        let (lo, hi) = d
            .target
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p[k]), b.max(p[k]))
            });
        hi - lo
    };
    let thin = (0..3)
        .min_by(|&a, &b| ext(a).total_cmp(&ext(b)))
        .unwrap_or(2);
    let rest_axes: Vec<usize> = (0..3).filter(|&k| k != thin).collect();
    let views = [
        View {
            caption: "x–y projection (top)".into(),
            x: 0,
            y: 1,
            detail: false,
        },
        View {
            caption: "x–z projection (front)".into(),
            x: 0,
            y: 2,
            detail: false,
        },
        View {
            caption: "y–z projection (side)".into(),
            x: 1,
            y: 2,
            detail: false,
        },
        View {
            caption: format!(
                "path detail, {}–{} projection",
                AXES[rest_axes[0]], AXES[rest_axes[1]]
            ),
            x: rest_axes[0],
            y: rest_axes[1],
            detail: true,
        },
    ];
    for (panel, view) in body.split_evenly((2, 2)).iter().zip(&views) {
        draw_view(d, panel, view)?;
    }
    legend::draw(d, &strip)
}

/// Ranges (mm) that hold every point with the same mm per pixel on both axes.
fn equal_aspect(pts: &[(f64, f64)], (w, h): (u32, u32), min_span: f64) -> (Range<f64>, Range<f64>) {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let scale = ((x1 - x0) / w.max(1) as f64)
        .max((y1 - y0) / h.max(1) as f64)
        .max(min_span / w.min(h).max(1) as f64)
        * 1.12;
    let (hx, hy) = (0.5 * scale * w as f64, 0.5 * scale * h as f64);
    (cx - hx..cx + hx, cy - hy..cy + hy)
}

/// One view of `d` in `panel`: mesh, arms, base and RCM unless a detail view, then the paths
/// and the crosses of the points not converged.
fn draw_view(d: &PathPlot, panel: &Area, v: &View) -> Result<(), String> {
    let mm = |p: &Vector3<f64>| (p[v.x] * 1e3, p[v.y] * 1e3);
    let mut pts: Vec<(f64, f64)> = d.target.iter().chain(&d.achieved).map(mm).collect();
    if !v.detail {
        pts.extend(d.arms.iter().flat_map(|(_, a)| a.iter().map(mm)));
        pts.push((0.0, 0.0));
        if let Ok(c) = &d.rcm {
            pts.push(mm(c));
        }
    }
    let area = panel
        .margin(8, 8, 8, 16)
        .titled(&v.caption, font(17))
        .map_err(drawing)?;
    fn builder<'a, 'b, 'w>(a: &'a Area<'w>) -> ChartBuilder<'a, 'b, Backend<'w>> {
        let mut b = ChartBuilder::on(a);
        b.x_label_area_size(48).y_label_area_size(72);
        b
    }
    // Measure the plotting area first, so that the ranges give equal scales on both axes.
    let probe = builder(&area)
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)
        .map_err(drawing)?
        .plotting_area()
        .dim_in_pixel();
    let (xr, yr) = equal_aspect(&pts, probe, if v.detail { 1e-3 } else { 10.0 });
    let (fx, fy) = (ticks(xr.end - xr.start), ticks(yr.end - yr.start));
    let y_mid = 0.5 * (yr.start + yr.end);
    let x_mid = 0.5 * (xr.start + xr.end);
    let mut chart = builder(&area).build_cartesian_2d(xr, yr).map_err(drawing)?;
    chart
        .configure_mesh()
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .x_desc(format!("{} (mm)", AXES[v.x]))
        .y_desc(format!("{} (mm)", AXES[v.y]))
        .x_labels(8)
        .y_labels(8)
        .label_style(font(14))
        .axis_desc_style(font(15))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(205, 205, 205))
        .draw()
        .map_err(drawing)?;
    if !v.detail {
        arms::draw(&mut chart, d, &mm, (x_mid, y_mid))?;
    }
    let target: Vec<(f64, f64)> = d.target.iter().map(mm).collect();
    let achieved: Vec<(f64, f64)> = d.achieved.iter().map(mm).collect();
    chart
        .draw_series(DashedLineSeries::new(
            distinct_pixels(|p| chart.backend_coord(p), &target),
            10,
            6,
            TARGET.stroke_width(if v.detail { 4 } else { 3 }),
        ))
        .map_err(drawing)?;
    chart
        .draw_series(segments(
            distinct_pixels(|p| chart.backend_coord(p), &achieved),
            ACHIEVED.stroke_width(2),
        ))
        .map_err(drawing)?;
    if v.detail && !target.is_empty() {
        // Where the path starts, and which way it runs.
        chart
            .draw_series(std::iter::once(
                EmptyElement::at(target[0])
                    + TriangleMarker::new((0, 0), 7, TARGET.filled())
                    + Text::new("point 0", (8, 4), font(13)),
            ))
            .map_err(drawing)?;
    }
    chart
        .draw_series(
            achieved
                .iter()
                .zip(&d.converged)
                .filter(|(_, c)| !**c)
                .map(|(&p, _)| Cross::new(p, 7, FAILED.stroke_width(3))),
        )
        .map_err(drawing)?;
    Ok(())
}
