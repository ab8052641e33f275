//! The figure of `poekin excite`: one panel per joint, its position over the written time
//! span with the position limits dashed. Reuses the font, PNG encoding and line helpers of
//! `plot` (the `path` figures).

use plotters::coord::Shift;
use plotters::prelude::*;

use poekin_codegen::spec::JointKind;

use super::super::plot::{
    Format, distinct_pixels, drawing, encode_png, fixed, font, register_font, segments, ticks,
    title,
};

const LINE: RGBColor = RGBColor(31, 119, 180);
const LIMIT: RGBColor = RGBColor(120, 120, 120);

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
    let bytes = render(fig, format)?;
    std::fs::write(file, bytes).map_err(|e| format!("cannot write {file}: {e}"))
}

fn grid(n: usize) -> (usize, usize) {
    let cols = if n <= 4 { 2 } else { 3 };
    (cols, n.div_ceil(cols).max(1))
}

/// Renders `fig` as `format` in memory.
pub(crate) fn render(fig: &Figure, format: Format) -> Result<Vec<u8>, String> {
    register_font()?;
    let (_, rows) = grid(fig.panels.len());
    let size = (1400, 110 + 300 * rows as u32);
    match format {
        Format::Svg => {
            let mut s = String::new();
            {
                let root = SVGBackend::with_string(&mut s, size).into_drawing_area();
                draw(fig, &root)?;
                root.present().map_err(drawing)?;
            }
            Ok(s.into_bytes())
        }
        Format::Png => {
            let mut buf = vec![0u8; size.0 as usize * size.1 as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
                draw(fig, &root)?;
                root.present().map_err(drawing)?;
            }
            encode_png(&buf, size)
        }
    }
}

fn draw<DB: DrawingBackend>(fig: &Figure, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
    root.fill(&WHITE).map_err(drawing)?;
    let (top, body) = root.split_vertically(90);
    title(&top, &fig.title)?;
    let (cols, rows) = grid(fig.panels.len());
    let areas = body.split_evenly((rows, cols));
    let t_end = fig.t.last().copied().unwrap_or(1.0).max(1e-9);
    for (p, panel) in fig.panels.iter().zip(&areas) {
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
        let area = panel
            .margin(6, 6, 8, 12)
            .titled(&caption, font(15))
            .map_err(drawing)?;
        let fy = ticks(y1 - y0);
        let mut chart = ChartBuilder::on(&area)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..t_end, y0..y1)
            .map_err(drawing)?;
        chart
            .configure_mesh()
            .x_label_formatter(&|t| format!("{t:.1}"))
            .y_label_formatter(&fy)
            .x_desc("t (s)")
            .y_desc(unit)
            .x_labels(8)
            .y_labels(6)
            .label_style(font(13))
            .axis_desc_style(font(14))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(drawing)?;
        for limit in [lo, hi] {
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(0.0, limit), (t_end, limit)],
                    8,
                    6,
                    LIMIT.stroke_width(2),
                ))
                .map_err(drawing)?;
        }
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
