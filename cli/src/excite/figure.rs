//! The figure of `poekin excite`: one panel per joint, its position over the written time
//! span with the position limits dashed.

use plotters::prelude::*;

use poekin_model::spec::JointKind;

use crate::render::marks::{distinct_pixels, fixed, segments, ticks};
use crate::render::panel::{self, Axis};
use crate::render::{self, Area, Format, drawing};

const LINE: RGBColor = RGBColor(31, 119, 180);

/// One joint's panel.
pub(crate) struct Panel {
    pub name: String,
    pub kind: JointKind,
    /// Position limits (rad or m).
    pub lower: f64,
    pub upper: f64,
    /// Largest |qd| over the span (rad/s or m/s) and its limit, for the caption.
    pub max_speed: f64,
    pub speed_limit: f64,
    /// Position per time sample (rad or m).
    pub values: Vec<f64>,
}

/// What the figure shows.
pub(crate) struct Figure {
    pub title: Vec<String>,
    /// Sample times (s).
    pub t: Vec<f64>,
    pub panels: Vec<Panel>,
}

/// Renders `fig` as `format` into `file`.
pub(crate) fn write(fig: &Figure, format: Format, file: &str) -> Result<(), String> {
    render::write(file, format, panel::size(fig.panels.len()), |root| {
        draw(fig, root)
    })
}

fn draw(fig: &Figure, root: &Area) -> Result<(), String> {
    let areas = panel::panels(root, &fig.title, fig.panels.len())?;
    let t_end = fig.t.last().copied().unwrap_or(1.0).max(1e-9);
    for (p, area) in fig.panels.iter().zip(&areas) {
        let (scale, unit, speed) = match p.kind {
            JointKind::Revolute => (1.0, "rad", "rad/s"),
            JointKind::Prismatic => (1e3, "mm", "mm/s"),
        };
        let vals: Vec<f64> = p.values.iter().map(|v| v * scale).collect();
        let (lo, hi) = (p.lower * scale, p.upper * scale);
        // The limits are always in view: the figure shows how much of the range is used.
        let (y0, y1) = vals
            .iter()
            .fold((lo, hi), |(a, b), &v| (a.min(v), b.max(v)));
        let pad = 0.05 * (y1 - y0).max(1e-9);
        let (y0, y1) = (y0 - pad, y1 + pad);
        // Millimetres need no decimals to be read at this size.
        let short = |v: f64| {
            if scale == 1.0 {
                fixed(v)
            } else {
                format!("{v:.0}")
            }
        };
        let caption = format!(
            "{} ({unit}); limits [{}, {}]; max |qd| {} of {} {speed}",
            p.name,
            short(lo),
            short(hi),
            short(p.max_speed * scale),
            short(p.speed_limit * scale)
        );
        let fy = ticks(y1 - y0);
        let mut chart = panel::chart(area, &caption, 15, 0.0..t_end, y0..y1)?;
        let time = Axis {
            desc: "t (s)",
            labels: 8,
            format: &|t| format!("{t:.1}"),
        };
        let position = Axis {
            desc: unit,
            labels: 6,
            format: &fy,
        };
        panel::draw_mesh(&mut chart, time, position)?;
        panel::limit_lines(&mut chart, &(0.0..t_end), [lo, hi])?;
        let line: Vec<(f64, f64)> = fig.t.iter().copied().zip(vals).collect();
        chart
            .draw_series(segments(
                distinct_pixels(|p| chart.backend_coord(p), &line),
                LINE.stroke_width(2),
            ))
            .map_err(drawing)?;
    }
    Ok(())
}
