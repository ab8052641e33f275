//! The arm drawings of the path figure's full views: each drawn arm's frame origins joined
//! and labelled with its path point, the base origin and the remote centre of motion.

use nalgebra::Vector3;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{ARM_COLOURS, PathPlot, RCM_COLOUR};
use crate::render::marks::{distinct_pixels, segments};
use crate::render::panel::Chart;
use crate::render::{drawing, font};

/// Draws the arms, base origin and RCM of `d` on `chart`, `mm` projecting a point (m) into the
/// view (mm); `(x_mid, y_mid)` is the view's centre, which the arm labels keep to the inside of.
pub(super) fn draw(
    chart: &mut Chart<'_, RangedCoordf64, RangedCoordf64>,
    d: &PathPlot,
    mm: &dyn Fn(&Vector3<f64>) -> (f64, f64),
    (x_mid, y_mid): (f64, f64),
) -> Result<(), String> {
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
    Ok(())
}
