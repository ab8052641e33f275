//! The figure of `poekin identify`: measured and predicted torque per joint over time, one
//! panel per joint, one line per method (validation data when given, else training data).

use plotters::coord::Shift;
use plotters::prelude::*;

use poekin::identify::Identification;

use crate::cli::plot::{
    Format, distinct_pixels, drawing, encode_png, font, joint_grid, register_font, segments, ticks,
    title,
};

const MEASURED: RGBColor = RGBColor(40, 40, 40);
const METHOD_COLOURS: [RGBColor; 3] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
];

/// Renders the figure to `file` (.svg or .png by extension).
pub(crate) fn write(id: &Identification, file: &str) -> Result<(), String> {
    let format = if file.to_ascii_lowercase().ends_with(".png") {
        Format::Png
    } else if file.to_ascii_lowercase().ends_with(".svg") {
        Format::Svg
    } else {
        return Err(format!(
            "--plot {file}: the file name must end in .svg or .png"
        ));
    };
    let bytes = render(id, format)?;
    std::fs::write(file, bytes).map_err(|e| format!("cannot write {file}: {e}"))
}

/// Renders the figure in memory.
pub(crate) fn render(id: &Identification, format: Format) -> Result<Vec<u8>, String> {
    register_font()?;
    let n = id.train.n;
    let (_, rows) = joint_grid(n);
    let size = (1400, 110 + 300 * rows as u32);
    match format {
        Format::Svg => {
            let mut s = String::new();
            {
                let root = SVGBackend::with_string(&mut s, size).into_drawing_area();
                draw(id, &root)?;
                root.present().map_err(drawing)?;
            }
            Ok(s.into_bytes())
        }
        Format::Png => {
            let mut buf = vec![0u8; size.0 as usize * size.1 as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
                draw(id, &root)?;
                root.present().map_err(drawing)?;
            }
            encode_png(&buf, size)
        }
    }
}

fn draw<DB: DrawingBackend>(
    id: &Identification,
    root: &DrawingArea<DB, Shift>,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(drawing)?;
    let r = &id.report;
    let (data, which) = match &id.validation {
        Some(v) => (v, "validation"),
        None => (&id.train, "training"),
    };
    let preds: Vec<_> = id
        .predictions
        .iter()
        .map(|(t, v)| {
            if id.validation.is_some() {
                v.as_ref()
            } else {
                Some(t)
            }
        })
        .collect();
    let (top, body) = root.split_vertically(90);
    let legend: Vec<String> = r
        .methods
        .iter()
        .enumerate()
        .map(|(k, m)| format!("{} ({})", m.method, ["blue", "orange", "green"][k % 3]))
        .collect();
    title(
        &top,
        &[
            format!("{}: measured vs predicted joint torque", r.robot),
            format!(
                "{which} data {}; measured (black), {}",
                data.source,
                legend.join(", ")
            ),
        ],
    )?;
    let n = data.n;
    let samples = data.samples();
    let (cols, rows) = joint_grid(n);
    let panels = body.split_evenly((rows, cols));
    // Sample rate is not kept in the stacked data; the x axis is the sample index.
    let x_range = 0.0..(samples.max(2) - 1) as f64;
    for (j, panel) in panels.iter().enumerate().take(n) {
        let measured: Vec<f64> = (0..samples).map(|k| data.tau[k * n + j]).collect();
        let mut all = measured.clone();
        for p in preds.iter().flatten() {
            all.extend((0..samples).map(|k| p[k * n + j]));
        }
        let (mut y0, mut y1) = all
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let pad = ((y1 - y0) * 0.1).max(1e-6);
        y0 -= pad;
        y1 += pad;
        let unit = if r.joints[j] == "insertion" {
            "N"
        } else {
            "N m"
        };
        let errs: Vec<String> = r
            .methods
            .iter()
            .map(|m| {
                let e = if id.validation.is_some() {
                    m.validation_rms.as_ref().map_or(f64::NAN, |v| v[j])
                } else {
                    m.train_rms[j]
                };
                format!("{} {e:.3}", m.method)
            })
            .collect();
        let caption = format!("{} ({unit}); rel. RMS {}", r.joints[j], errs.join(", "));
        let area = panel
            .margin(6, 6, 8, 12)
            .titled(&caption, font(15))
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
            .x_desc("sample")
            .y_desc(unit)
            .x_labels(6)
            .y_labels(6)
            .label_style(font(13))
            .axis_desc_style(font(14))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(drawing)?;
        let line = |v: Vec<f64>| -> Vec<(f64, f64)> {
            v.into_iter()
                .enumerate()
                .map(|(k, y)| (k as f64, y))
                .collect()
        };
        let m = line(measured);
        chart
            .draw_series(segments(
                distinct_pixels(|p| chart.backend_coord(p), &m),
                MEASURED.stroke_width(2),
            ))
            .map_err(drawing)?;
        for (k, p) in preds.iter().enumerate() {
            let Some(p) = p else { continue };
            let l = line((0..samples).map(|s| p[s * n + j]).collect());
            chart
                .draw_series(segments(
                    distinct_pixels(|q| chart.backend_coord(q), &l),
                    METHOD_COLOURS[k % 3].stroke_width(1),
                ))
                .map_err(drawing)?;
        }
    }
    Ok(())
}
