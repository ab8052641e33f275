//! The legend strip under the path figure's views: one sample per kind of mark.

use plotters::prelude::*;

use super::{ACHIEVED, ARM_COLOURS, FAILED, PathPlot, RCM_COLOUR, TARGET};
use crate::render::{Area, drawing, font};

/// The legend strip under the views, one sample per kind of mark.
pub(super) fn draw(d: &PathPlot, area: &Area) -> Result<(), String> {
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
