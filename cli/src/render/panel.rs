//! Figures of titled panels: the title strip, the grid of panels under it, and the chart and
//! mesh style of one panel (a time or path-point axis against a value).

use std::ops::Range;

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::{Area, Backend, drawing, font, title};

/// Width (pixels) of every figure.
const WIDTH: u32 = 1400;
/// Height (pixels) of the title strip and of one grid row.
const TITLE: u32 = 90;
const ROW: u32 = 300;

/// A panel's chart over `X` and `Y` coordinates.
pub(crate) type Chart<'a, X, Y> = ChartContext<'static, Backend<'a>, Cartesian2d<X, Y>>;

/// Columns and rows for `n` panels: two columns up to four panels, else three; at least one
/// row.
pub(crate) fn grid(n: usize) -> (usize, usize) {
    let cols = if n <= 4 { 2 } else { 3 };
    (cols, n.div_ceil(cols).max(1))
}

/// The size (pixels) of a figure of a title strip over a grid of `n` panels.
pub(crate) fn size(n: usize) -> (u32, u32) {
    let (_, rows) = grid(n);
    (WIDTH, TITLE + 20 + ROW * rows as u32)
}

/// Draws the title `lines` in the strip at the top of `root` and returns the area under it.
pub(crate) fn titled<'a>(root: &Area<'a>, lines: &[String]) -> Result<Area<'a>, String> {
    let (top, body) = root.split_vertically(TITLE);
    title(&top, lines)?;
    Ok(body)
}

/// The title strip with `lines` and the grid of `n` panels under it, row by row.
pub(crate) fn panels<'a>(
    root: &Area<'a>,
    lines: &[String],
    n: usize,
) -> Result<Vec<Area<'a>>, String> {
    let (cols, rows) = grid(n);
    Ok(titled(root, lines)?.split_evenly((rows, cols)))
}

/// The chart of one panel: `caption` (`caption_size` pixels) above, 40 pixels of x labels and
/// 70 of y labels, over `x` and `y`.
pub(crate) fn chart<'a, X: AsRangedCoord, Y: AsRangedCoord>(
    panel: &Area<'a>,
    caption: &str,
    caption_size: u32,
    x: X,
    y: Y,
) -> Result<Chart<'a, X::CoordDescType, Y::CoordDescType>, String> {
    let area = panel
        .margin(6, 6, 8, 12)
        .titled(caption, font(caption_size))
        .map_err(drawing)?;
    ChartBuilder::on(&area)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x, y)
        .map_err(drawing)
}

/// One axis of a panel: its description, how many labels it gets, and how a label reads.
pub(crate) struct Axis<'f> {
    pub desc: &'f str,
    pub labels: usize,
    pub format: &'f dyn Fn(&f64) -> String,
}

/// Draws the mesh of a panel's chart in the figures' style (13-pixel labels, 14-pixel axis
/// descriptions, light grey grid) with axes `x` and `y`.
pub(crate) fn draw_mesh<X, Y>(chart: &mut Chart<'_, X, Y>, x: Axis, y: Axis) -> Result<(), String>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    chart
        .configure_mesh()
        .x_label_formatter(x.format)
        .y_label_formatter(y.format)
        .x_desc(x.desc)
        .y_desc(y.desc)
        .x_labels(x.labels)
        .y_labels(y.labels)
        .label_style(font(13))
        .axis_desc_style(font(14))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(drawing)
}

/// Dashed grey lines across `x` at each of `levels` (a joint's limits).
pub(crate) fn limit_lines(
    chart: &mut Chart<'_, RangedCoordf64, RangedCoordf64>,
    x: &Range<f64>,
    levels: impl IntoIterator<Item = f64>,
) -> Result<(), String> {
    for level in levels {
        chart
            .draw_series(DashedLineSeries::new(
                vec![(x.start, level), (x.end, level)],
                8,
                6,
                RGBColor(120, 120, 120).stroke_width(2),
            ))
            .map_err(drawing)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_fill_rows_of_two_or_three() {
        assert_eq!(grid(0), (2, 1));
        assert_eq!(grid(1), (2, 1));
        assert_eq!(grid(4), (2, 2));
        assert_eq!(grid(5), (3, 2));
        assert_eq!(grid(8), (3, 3));
        assert_eq!(grid(9), (3, 3));
        assert_eq!(grid(10), (3, 4));
        assert_eq!(size(7), (1400, 110 + 900));
    }
}
