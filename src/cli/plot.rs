//! The figures of `poekin path`, drawn with plotters: the path figure (three orthographic views
//! of the arm and the paths plus a detail of the paths, in mm) and the joints figure (every
//! joint value and the position and orientation error per path point). Both render to SVG or
//! PNG; PNG text uses the DejaVu Sans subset embedded from `fonts/`, so no system font is read.

use std::ops::Range;
use std::sync::OnceLock;

use nalgebra::Vector3;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use poekin_codegen::spec::JointKind;

/// Font family name the embedded font is registered under (also what SVG viewers are told).
const FONT: &str = "sans-serif";

/// Colours: target, achieved, not converged, RCM, and one per drawn arm.
const TARGET: RGBColor = RGBColor(31, 119, 180);
const ACHIEVED: RGBColor = RGBColor(255, 127, 14);
const FAILED: RGBColor = RGBColor(214, 0, 0);
const RCM_COLOUR: RGBColor = RGBColor(148, 0, 160);
const ARM_COLOURS: [RGBColor; 6] = [
    RGBColor(60, 60, 60),
    RGBColor(44, 160, 44),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
    RGBColor(127, 127, 127),
];

/// Output format of a figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Format {
    Svg,
    Png,
}

/// Which figure to draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Figure {
    /// Orthographic views of arm and paths.
    Path,
    /// Joint values and errors per path point.
    Joints,
}

/// One joint's trace for the joints figure.
pub(crate) struct JointTrace {
    pub name: String,
    pub kind: JointKind,
    /// Limits (rad or m).
    pub lower: f64,
    pub upper: f64,
    /// Value at every path point (rad or m).
    pub values: Vec<f64>,
}

/// Everything the figures show; positions in the base frame (m), converted to mm when drawn.
pub(crate) struct PathPlot {
    pub robot: String,
    pub frame: String,
    /// The IK method as a reader should see it, e.g. "closed form".
    pub method: String,
    /// Where the targets came from, e.g. "arc, radius 30 mm, sweep 180°".
    pub source: String,
    pub target: Vec<Vector3<f64>>,
    pub achieved: Vec<Vector3<f64>>,
    pub converged: Vec<bool>,
    /// Arm drawings: path point index and the frame origins from the base out (m).
    pub arms: Vec<(usize, Vec<Vector3<f64>>)>,
    /// The remote centre of motion (m), or why there is none to draw.
    pub rcm: Result<Vector3<f64>, String>,
    pub joints: Vec<JointTrace>,
    /// Per path point (m, rad).
    pub position_error: Vec<f64>,
    pub orientation_error: Vec<f64>,
}

impl PathPlot {
    fn failed(&self) -> usize {
        self.converged.iter().filter(|c| !**c).count()
    }

    /// "K of N not converged", the count every figure and test reads.
    pub(crate) fn failed_text(&self) -> String {
        format!(
            "{} of {} not converged",
            self.failed(),
            self.converged.len()
        )
    }

    fn header(&self) -> String {
        format!(
            "{}, frame {}: IK method {}",
            self.robot, self.frame, self.method
        )
    }
}

/// Renders `figure` of `data` as `format` into `file`.
pub(crate) fn write(
    figure: Figure,
    data: &PathPlot,
    format: Format,
    file: &str,
) -> Result<(), String> {
    let bytes = render(figure, data, format)?;
    std::fs::write(file, bytes).map_err(|e| format!("cannot write {file}: {e}"))
}

/// Renders `figure` of `data` as `format` in memory.
pub(crate) fn render(figure: Figure, data: &PathPlot, format: Format) -> Result<Vec<u8>, String> {
    register_font()?;
    let size = match figure {
        Figure::Path => (1400, 1250),
        Figure::Joints => {
            let (_, rows) = joint_grid(data.joints.len() + 2);
            (1400, 110 + 300 * rows as u32)
        }
    };
    match format {
        Format::Svg => {
            let mut s = String::new();
            {
                let root = SVGBackend::with_string(&mut s, size).into_drawing_area();
                draw(figure, data, &root)?;
                root.present().map_err(drawing)?;
            }
            Ok(s.into_bytes())
        }
        Format::Png => {
            let mut buf = vec![0u8; size.0 as usize * size.1 as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
                draw(figure, data, &root)?;
                root.present().map_err(drawing)?;
            }
            encode_png(&buf, size)
        }
    }
}

fn draw<DB: DrawingBackend>(
    figure: Figure,
    data: &PathPlot,
    root: &DrawingArea<DB, Shift>,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(drawing)?;
    match figure {
        Figure::Path => draw_path(data, root),
        Figure::Joints => draw_joints(data, root),
    }
}

/// plotters' ab_glyph text needs a registered font; registering it once per process.
pub(crate) fn register_font() -> Result<(), String> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        plotters::style::register_font(
            FONT,
            FontStyle::Normal,
            include_bytes!("fonts/DejaVuSans-subset.ttf"),
        )
        .map_err(|_| "the embedded plot font is not a valid TrueType font".to_string())
    })
    .clone()
}

pub(crate) fn drawing<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> String {
    format!("cannot draw the plot: {e}")
}

pub(crate) fn encode_png(rgb: &[u8], (w, h): (u32, u32)) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    let fail = |e: png::EncodingError| format!("cannot encode the PNG: {e}");
    let mut enc = png::Encoder::new(&mut out, w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().map_err(fail)?;
    writer.write_image_data(rgb).map_err(fail)?;
    writer.finish().map_err(fail)?;
    Ok(out)
}

pub(crate) fn font(size: u32) -> TextStyle<'static> {
    (FONT, size).into_font().color(&BLACK)
}

/// Title lines of a figure at the top of `area`.
pub(crate) fn title<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lines: &[String],
) -> Result<(), String> {
    for (i, l) in lines.iter().enumerate() {
        let size = if i == 0 { 24 } else { 18 };
        area.draw(&Text::new(l.clone(), (20, 12 + 30 * i as i32), font(size)))
            .map_err(drawing)?;
    }
    Ok(())
}

/// A 2-D view of the 3-D data: which coordinates go right and up.
struct View {
    caption: String,
    x: usize,
    y: usize,
    /// Paths only, zoomed in (no arm, base or RCM).
    detail: bool,
}

const AXES: [&str; 3] = ["x", "y", "z"];

fn draw_path<DB: DrawingBackend>(
    d: &PathPlot,
    root: &DrawingArea<DB, Shift>,
) -> Result<(), String> {
    let (top, rest) = root.split_vertically(90);
    let max_pe = d.position_error.iter().copied().fold(0.0, f64::max);
    let max_oe = d.orientation_error.iter().copied().fold(0.0, f64::max);
    title(
        &top,
        &[
            d.header(),
            format!(
                "{}: {}, {}; max position error {} mm, max orientation error {} rad",
                d.source,
                super::count(d.target.len(), "point"),
                d.failed_text(),
                sci(max_pe * 1e3),
                sci(max_oe)
            ),
        ],
    )?;
    let (body, legend) = rest.split_vertically(rest.dim_in_pixel().1 - 110);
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
    draw_legend(d, &legend)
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

fn draw_view<DB: DrawingBackend>(
    d: &PathPlot,
    panel: &DrawingArea<DB, Shift>,
    v: &View,
) -> Result<(), String> {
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
    fn builder<'a, 'b, DB: DrawingBackend>(
        a: &'a DrawingArea<DB, Shift>,
    ) -> ChartBuilder<'a, 'b, DB> {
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
        for (i, (k, arm)) in d.arms.iter().enumerate() {
            let colour = ARM_COLOURS[i % ARM_COLOURS.len()];
            let line = distinct_pixels(
                |p| chart.backend_coord(p),
                &arm.iter().map(mm).collect::<Vec<_>>(),
            );
            chart
                .draw_series(segments(line.clone(), colour.stroke_width(3)))
                .map_err(drawing)?;
            chart
                .draw_series(line.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                .map_err(drawing)?;
            // The label goes at the arm's point farthest from its tip in this view (the back
            // of the instrument on a PSM), staggered per arm so that labels of arms that end
            // up close together do not overlap.
            let tip = line.last().copied().unwrap_or((0.0, 0.0));
            let dist = |p: &(f64, f64)| (p.0 - tip.0).hypot(p.1 - tip.1);
            let far = line
                .iter()
                .copied()
                .max_by(|a, b| dist(a).total_cmp(&dist(b)));
            if let Some(far) = far {
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at(far)
                            + Text::new(
                                format!("arm @ point {k}"),
                                // Stacked away from the nearer edges, inside the plot.
                                (
                                    if far.0 > x_mid { -6 } else { 6 },
                                    if far.1 < y_mid {
                                        -20 - 15 * i as i32
                                    } else {
                                        4 + 15 * i as i32
                                    },
                                ),
                                font(13).color(&colour).pos(Pos::new(
                                    if far.0 > x_mid {
                                        HPos::Right
                                    } else {
                                        HPos::Left
                                    },
                                    VPos::Top,
                                )),
                            ),
                    ))
                    .map_err(drawing)?;
            }
        }
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((0.0, 0.0))
                    + Rectangle::new([(-5, -5), (5, 5)], BLACK.filled())
                    + Text::new("base origin", (-84, 8), font(13)),
            ))
            .map_err(drawing)?;
        if let Ok(c) = &d.rcm {
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at(mm(c))
                        + Circle::new((0, 0), 8, RCM_COLOUR.stroke_width(3))
                        + Text::new("RCM", (-40, -24), font(14).color(&RCM_COLOUR)),
                ))
                .map_err(drawing)?;
        }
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

/// The legend strip under the views, one sample per kind of mark.
fn draw_legend<DB: DrawingBackend>(
    d: &PathPlot,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), String> {
    let mut x = 24;
    let mut y = 18;
    let mut item = |sample: &dyn Fn(i32, i32) -> Result<(), String>, label: String| {
        let (w, _) = area
            .estimate_text_size(&label, &font(15))
            .map_err(drawing)?;
        let width = 50 + w as i32 + 30;
        if x + width > area.dim_in_pixel().0 as i32 - 10 {
            x = 24;
            y += 30;
        }
        sample(x, y)?;
        area.draw(&Text::new(label, (x + 50, y - 9), font(15)))
            .map_err(drawing)?;
        x += width;
        Ok::<(), String>(())
    };
    let line = |colour: RGBColor, w: u32, dashed: bool| {
        move |x: i32, y: i32| -> Result<(), String> {
            if dashed {
                for s in [0, 16, 32] {
                    area.draw(&PathElement::new(
                        vec![(x + s, y), (x + s + 10, y)],
                        colour.stroke_width(w),
                    ))
                    .map_err(drawing)?;
                }
                Ok(())
            } else {
                area.draw(&PathElement::new(
                    vec![(x, y), (x + 36, y)],
                    colour.stroke_width(w),
                ))
                .map_err(drawing)
            }
        }
    };
    item(&line(TARGET, 3, true), "target path".into())?;
    item(
        &line(ACHIEVED, 2, false),
        "achieved path (FK of the IK solutions)".into(),
    )?;
    for (i, (k, _)) in d.arms.iter().enumerate() {
        let colour = ARM_COLOURS[i % ARM_COLOURS.len()];
        item(
            &line(colour, 3, false),
            format!("arm (frame origins) @ point {k}"),
        )?;
    }
    item(
        &|x, y| {
            area.draw(&Rectangle::new(
                [(x + 13, y - 5), (x + 23, y + 5)],
                BLACK.filled(),
            ))
            .map_err(drawing)
        },
        "base origin".into(),
    )?;
    match &d.rcm {
        Ok(_) => item(
            &|x, y| {
                area.draw(&Circle::new((x + 18, y), 8, RCM_COLOUR.stroke_width(3)))
                    .map_err(drawing)
            },
            "remote centre of motion (RCM)".into(),
        )?,
        Err(why) => item(&|_, _| Ok(()), format!("no RCM drawn: {why}"))?,
    }
    item(
        &|x, y| {
            area.draw(&Cross::new((x + 18, y), 7, FAILED.stroke_width(3)))
                .map_err(drawing)
        },
        format!("not converged: {}", d.failed_text()),
    )?;
    let _ = y;
    Ok(())
}

/// Columns and rows for `n` panels.
pub(crate) fn joint_grid(n: usize) -> (usize, usize) {
    let cols = if n <= 4 { 2 } else { 3 };
    (cols, n.div_ceil(cols))
}

fn draw_joints<DB: DrawingBackend>(
    d: &PathPlot,
    root: &DrawingArea<DB, Shift>,
) -> Result<(), String> {
    let (top, body) = root.split_vertically(90);
    title(
        &top,
        &[
            d.header(),
            format!(
                "{}: joint values and errors per path point; {}",
                d.source,
                d.failed_text()
            ),
        ],
    )?;
    let n = d.converged.len();
    let (cols, rows) = joint_grid(d.joints.len() + 2);
    let panels = body.split_evenly((rows, cols));
    let x_range = -0.5..(n.max(1) as f64 - 0.5);
    let failed: Vec<usize> = (0..n).filter(|&k| !d.converged[k]).collect();
    for (j, panel) in d.joints.iter().zip(&panels) {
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
        let area = panel
            .margin(6, 6, 8, 12)
            .titled(&caption, font(16))
            .map_err(drawing)?;
        let fy = ticks(y1 - y0);
        let mut chart = ChartBuilder::on(&area)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(x_range.clone(), y0..y1)
            .map_err(drawing)?;
        chart
            .configure_mesh()
            .x_label_formatter(&|k| format!("{k:.0}"))
            .y_label_formatter(&fy)
            .x_desc("path point")
            .y_desc(unit)
            .x_labels(8)
            .y_labels(6)
            .label_style(font(13))
            .axis_desc_style(font(14))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(drawing)?;
        for limit in [lo, hi] {
            if limit > y0 && limit < y1 {
                chart
                    .draw_series(DashedLineSeries::new(
                        vec![(x_range.start, limit), (x_range.end, limit)],
                        8,
                        6,
                        RGBColor(120, 120, 120).stroke_width(2),
                    ))
                    .map_err(drawing)?;
            }
        }
        let line: Vec<(f64, f64)> = vals
            .iter()
            .enumerate()
            .map(|(k, &v)| (k as f64, v))
            .collect();
        chart
            .draw_series(segments(
                distinct_pixels(|p| chart.backend_coord(p), &line),
                TARGET.stroke_width(2),
            ))
            .map_err(drawing)?;
        chart
            .draw_series(
                failed
                    .iter()
                    .map(|&k| Cross::new(line[k], 6, FAILED.stroke_width(3))),
            )
            .map_err(drawing)?;
    }
    let errors = [
        ("position error (mm, log scale)", &d.position_error, 1e3),
        (
            "orientation error (rad, log scale)",
            &d.orientation_error,
            1.0,
        ),
    ];
    for ((caption, e, scale), panel) in errors.iter().zip(&panels[d.joints.len()..]) {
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
        let area = panel
            .margin(6, 6, 8, 12)
            .titled(&caption, font(16))
            .map_err(drawing)?;
        let mut chart = ChartBuilder::on(&area)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(x_range.clone(), (floor..top).log_scale())
            .map_err(drawing)?;
        chart
            .configure_mesh()
            .x_desc("path point")
            .y_desc(if *scale == 1.0 { "rad" } else { "mm" })
            .x_labels(8)
            .y_labels(6)
            .x_label_formatter(&|k| format!("{k:.0}"))
            .y_label_formatter(&|v| sci(*v))
            .label_style(font(13))
            .axis_desc_style(font(14))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(drawing)?;
        let line: Vec<(f64, f64)> = vals
            .iter()
            .enumerate()
            .map(|(k, &v)| (k as f64, if v == 0.0 { floor } else { v }))
            .collect();
        chart
            .draw_series(segments(
                distinct_pixels(|p| chart.backend_coord(p), &line),
                ACHIEVED.stroke_width(2),
            ))
            .map_err(drawing)?;
        chart
            .draw_series(
                failed
                    .iter()
                    .map(|&k| Cross::new(line[k], 6, FAILED.stroke_width(3))),
            )
            .map_err(drawing)?;
    }
    Ok(())
}

/// A polyline as separate two-point segments: the bitmap backend joins a wide polyline's
/// segments with miters, which shoot off to infinity where the line turns back on itself
/// (an arm drawn out to its far end and back to the tool).
pub(crate) fn segments(
    pts: Vec<(f64, f64)>,
    style: ShapeStyle,
) -> impl Iterator<Item = PathElement<(f64, f64)>> {
    let pairs: Vec<Vec<(f64, f64)>> = pts.windows(2).map(|w| w.to_vec()).collect();
    pairs.into_iter().map(move |w| PathElement::new(w, style))
}

/// `pts` without the points that land on the same pixel as the one before: the bitmap
/// backend draws a wide line's zero-length segment as a stray spike across the image.
pub(crate) fn distinct_pixels(
    map: impl Fn(&(f64, f64)) -> (i32, i32),
    pts: &[(f64, f64)],
) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(pts.len());
    let mut last = None;
    for p in pts {
        let px = map(p);
        if last != Some(px) {
            out.push(*p);
            last = Some(px);
        }
    }
    out
}

/// Tick labels with as many decimals as an axis spanning `span` needs ("0.05", "120"), and
/// no "-0".
pub(crate) fn ticks(span: f64) -> impl Fn(&f64) -> String {
    let decimals = (1.0 - span.abs().max(1e-12).log10().floor()).clamp(0.0, 12.0) as usize;
    move |v| {
        let s = format!("{v:.decimals$}");
        if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
            s[1..].to_string()
        } else {
            s
        }
    }
}

/// A number in short scientific form, "1.2e-15".
fn sci(v: f64) -> String {
    format!("{v:.1e}")
}

/// A limit with three decimals ("-1.571").
pub(crate) fn fixed(v: f64) -> String {
    format!("{v:.3}")
}
