//! The joints figure of `poekin path`: one panel per joint value and two log-scale panels of
//! the position and orientation error, per path point, not-converged points crossed.

use std::ops::Range;

use plotters::prelude::*;

use poekin_model::spec::JointKind;

use super::{ACHIEVED, FAILED, JointTrace, PathPlot, TARGET, sci};
use crate::render::marks::{distinct_pixels, fixed, segments, ticks};
use crate::render::panel::{self, Axis, Chart};
use crate::render::{Area, drawing};

/// Draws the joints figure of `d` on `root`.
pub(super) fn draw(d: &PathPlot, root: &Area) -> Result<(), String> {
    let panels = panel::panels(
        root,
        &[
            d.header(),
            format!(
                "{}: joint values and errors per path point; {}",
                d.source,
                d.failed_text()
            ),
        ],
        d.joints.len() + 2,
    )?;
    let n = d.converged.len();
    let x_range = -0.5..(n.max(1) as f64 - 0.5);
    let failed: Vec<usize> = (0..n).filter(|&k| !d.converged[k]).collect();
    for (j, area) in d.joints.iter().zip(&panels) {
        joint(j, area, &x_range, &failed)?;
    }
    let errors = [
        ("position error (mm, log scale)", &d.position_error, 1e3),
        (
            "orientation error (rad, log scale)",
            &d.orientation_error,
            1.0,
        ),
    ];
    for ((caption, e, scale), area) in errors.iter().zip(&panels[d.joints.len()..]) {
        error(caption, e, *scale, area, &x_range, &failed)?;
    }
    Ok(())
}

/// The panel of joint `j`: its value (rad or mm) per path point and its limits, dashed where
/// they are in view.
fn joint(
    j: &JointTrace,
    area: &Area,
    x_range: &Range<f64>,
    failed: &[usize],
) -> Result<(), String> {
    let (scale, unit) = match j.kind {
        JointKind::Revolute => (1.0, "rad"),
        JointKind::Prismatic => (1e3, "mm"),
    };
    let vals: Vec<f64> = j.values.iter().map(|v| v * scale).collect();
    let (lo, hi) = (j.lower * scale, j.upper * scale);
    let (mut y0, mut y1) = vals
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let min_span = if unit == "mm" { 1.0 } else { 0.02 };
    let pad = ((y1 - y0) * 0.1).max(0.5 * min_span);
    y0 -= pad;
    y1 += pad;
    let caption = format!("{} ({unit}); limits [{}, {}]", j.name, fixed(lo), fixed(hi));
    let fy = ticks(y1 - y0);
    let mut chart = panel::chart(area, &caption, 16, x_range.clone(), y0..y1)?;
    panel::draw_mesh(&mut chart, path_points(), value_axis(unit, &fy))?;
    let in_view = [lo, hi].into_iter().filter(|l| *l > y0 && *l < y1);
    panel::limit_lines(&mut chart, x_range, in_view)?;
    let line: Vec<(f64, f64)> = vals
        .iter()
        .enumerate()
        .map(|(k, &v)| (k as f64, v))
        .collect();
    crossed_line(&mut chart, &line, TARGET, failed)
}

/// The panel of one error (`scale` converts to the caption's unit) per path point on a log
/// axis of whole decades.
fn error(
    caption: &str,
    e: &[f64],
    scale: f64,
    area: &Area,
    x_range: &Range<f64>,
    failed: &[usize],
) -> Result<(), String> {
    let vals: Vec<f64> = e.iter().map(|v| v * scale).collect();
    // A log axis has no 0: exact zeros are drawn on the axis floor, and the caption says so.
    let min_pos = vals
        .iter()
        .copied()
        .filter(|v| *v > 0.0)
        .fold(f64::INFINITY, f64::min);
    let max = vals.iter().copied().fold(0.0, f64::max);
    // Whole decades, at least three, so that the log axis gets several labels.
    let decade = |v: f64| 10f64.powf(v.log10().floor());
    let floor = if min_pos.is_finite() {
        decade(min_pos) / 10.0
    } else {
        1e-18
    };
    let top = (if max > 0.0 { decade(max) * 10.0 } else { 1.0 }).max(floor * 1e3);
    let zeros = vals.iter().filter(|v| **v == 0.0).count();
    let caption = match zeros {
        0 => caption.to_string(),
        1 => format!("{caption}, 1 zero at bottom"),
        z => format!("{caption}, {z} zeros at bottom"),
    };
    let mut chart = panel::chart(
        area,
        &caption,
        16,
        x_range.clone(),
        (floor..top).log_scale(),
    )?;
    let unit = if scale == 1.0 { "rad" } else { "mm" };
    panel::draw_mesh(&mut chart, path_points(), value_axis(unit, &|v| sci(*v)))?;
    let line: Vec<(f64, f64)> = vals
        .iter()
        .enumerate()
        .map(|(k, &v)| (k as f64, if v == 0.0 { floor } else { v }))
        .collect();
    crossed_line(&mut chart, &line, ACHIEVED, failed)
}

/// The x axis of every panel: the path point index.
fn path_points() -> Axis<'static> {
    Axis {
        desc: "path point",
        labels: 8,
        format: &|k| format!("{k:.0}"),
    }
}

/// A panel's y axis in `unit`.
fn value_axis<'f>(unit: &'f str, format: &'f dyn Fn(&f64) -> String) -> Axis<'f> {
    Axis {
        desc: unit,
        labels: 6,
        format,
    }
}

/// `line` in `colour`, with a red cross at each of the `failed` points.
fn crossed_line<X, Y>(
    chart: &mut Chart<'_, X, Y>,
    line: &[(f64, f64)],
    colour: RGBColor,
    failed: &[usize],
) -> Result<(), String>
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    chart
        .draw_series(segments(
            distinct_pixels(|p| chart.backend_coord(p), line),
            colour.stroke_width(2),
        ))
        .map_err(drawing)?;
    chart
        .draw_series(
            failed
                .iter()
                .map(|&k| Cross::new(line[k], 6, FAILED.stroke_width(3))),
        )
        .map_err(drawing)?;
    Ok(())
}
