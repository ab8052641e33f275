//! The figure of `poekin identify`: measured and predicted torque per joint over time, one
//! panel per joint, one line per method (validation data when given, else training data).

use plotters::prelude::*;

use poekin::identify::Identification;

use crate::render::marks::{distinct_pixels, segments, ticks};
use crate::render::panel::{self, Axis};
use crate::render::{self, Area, Format, drawing};

const MEASURED: RGBColor = RGBColor(40, 40, 40);
const METHOD_COLOURS: [RGBColor; 3] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
];

/// Renders the figure to `file` (.svg or .png by extension).
pub(crate) fn write(id: &Identification, file: &str) -> Result<(), String> {
    let format = Format::from_extension(file).map_err(|e| format!("--plot {e}"))?;
    render::write(file, format, panel::size(id.train.n), |root| draw(id, root))
}

fn draw(id: &Identification, root: &Area) -> Result<(), String> {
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
    let legend: Vec<String> = r
        .methods
        .iter()
        .enumerate()
        .map(|(k, m)| format!("{} ({})", m.method, ["blue", "orange", "green"][k % 3]))
        .collect();
    let n = data.n;
    let panels = panel::panels(
        root,
        &[
            format!("{}: measured vs predicted joint torque", r.robot),
            format!(
                "{which} data {}; measured (black), {}",
                data.source,
                legend.join(", ")
            ),
        ],
        n,
    )?;
    let samples = data.samples();
    // Sample rate is not kept in the stacked data; the x axis is the sample index.
    let x_range = 0.0..(samples.max(2) - 1) as f64;
    for (j, area) in panels.iter().enumerate().take(n) {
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
        let fy = ticks(y1 - y0);
        let mut chart = panel::chart(area, &caption, 15, x_range.clone(), y0..y1)?;
        let sample = Axis {
            desc: "sample",
            labels: 6,
            format: &|k| format!("{k:.0}"),
        };
        let torque = Axis {
            desc: unit,
            labels: 6,
            format: &fy,
        };
        panel::draw_mesh(&mut chart, sample, torque)?;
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
