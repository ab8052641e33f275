//! The one place where figures become files: `write` sets up the SVG or PNG backend, hands the
//! drawing closure a white page, encodes the result and writes it, every error naming the file.
//! PNG text uses the DejaVu Sans subset embedded from `fonts/`, so no system font is read.
//! `panel` lays out grids of titled charts; `marks` holds the line and label helpers the
//! figures share.

mod backend;
pub(crate) mod marks;
pub(crate) mod panel;

use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

pub(crate) use backend::Backend;

/// The drawing area a figure's closure draws on, whichever the output format.
pub(crate) type Area<'a> = DrawingArea<Backend<'a>, Shift>;

/// Font family name the embedded font is registered under (also what SVG viewers are told).
const FONT: &str = "sans-serif";

/// Output format of a figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Format {
    Svg,
    Png,
}

impl Format {
    /// The format `file`'s extension names (.svg or .png, any case).
    pub(crate) fn from_extension(file: &str) -> Result<Format, String> {
        let lower = file.to_ascii_lowercase();
        if lower.ends_with(".png") {
            Ok(Format::Png)
        } else if lower.ends_with(".svg") {
            Ok(Format::Svg)
        } else {
            Err(format!("{file}: the file name must end in .svg or .png"))
        }
    }
}

/// Draws a `size` (pixels) figure with `draw` on a white page and writes it to `file` as
/// `format`.
pub(crate) fn write(
    file: &str,
    format: Format,
    size: (u32, u32),
    draw: impl FnOnce(&Area) -> Result<(), String>,
) -> Result<(), String> {
    let bytes = render(format, size, draw).map_err(|e| format!("{file}: {e}"))?;
    std::fs::write(file, bytes).map_err(|e| format!("cannot write {file}: {e}"))
}

/// Draws the figure in memory: the SVG text or the PNG file's bytes.
fn render(
    format: Format,
    size: (u32, u32),
    draw: impl FnOnce(&Area) -> Result<(), String>,
) -> Result<Vec<u8>, String> {
    register_font()?;
    let paint = |backend: Backend| -> Result<(), String> {
        let root = backend.into_drawing_area();
        root.fill(&WHITE).map_err(drawing)?;
        draw(&root)?;
        root.present().map_err(drawing)
    };
    match format {
        Format::Svg => {
            let mut s = String::new();
            paint(Backend::Svg(SVGBackend::with_string(&mut s, size)))?;
            Ok(s.into_bytes())
        }
        Format::Png => {
            let mut buf = vec![0u8; size.0 as usize * size.1 as usize * 3];
            paint(Backend::Png(BitMapBackend::with_buffer(&mut buf, size)))?;
            encode_png(&buf, size)
        }
    }
}

/// plotters' ab_glyph text needs a registered font; registering it once per process.
fn register_font() -> Result<(), String> {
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

fn encode_png(rgb: &[u8], (w, h): (u32, u32)) -> Result<Vec<u8>, String> {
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

/// The error of a drawing call, for `map_err`.
pub(crate) fn drawing<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> String {
    format!("cannot draw the plot: {e}")
}

/// The embedded font at `size` (pixels), black.
pub(crate) fn font(size: u32) -> TextStyle<'static> {
    (FONT, size).into_font().color(&BLACK)
}

/// Title lines of a figure at the top of `area`: the first large, the rest smaller.
pub(crate) fn title(area: &Area, lines: &[String]) -> Result<(), String> {
    for (i, l) in lines.iter().enumerate() {
        let size = if i == 0 { 24 } else { 18 };
        area.draw(&Text::new(l.clone(), (20, 12 + 30 * i as i32), font(size)))
            .map_err(drawing)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A figure that draws one line of text and one red stroke.
    fn sample(area: &Area) -> Result<(), String> {
        title(area, &["sample".to_string()])?;
        area.draw(&PathElement::new(
            vec![(10, 60), (90, 60)],
            RGBColor(214, 0, 0).stroke_width(3),
        ))
        .map_err(drawing)
    }

    #[test]
    fn formats_follow_the_extension_in_any_case() {
        assert_eq!(Format::from_extension("a.svg"), Ok(Format::Svg));
        assert_eq!(Format::from_extension("dir.png/A.SVG"), Ok(Format::Svg));
        assert_eq!(Format::from_extension("a.Png"), Ok(Format::Png));
        assert!(Format::from_extension("a.svg.txt").is_err());
    }

    #[test]
    fn both_formats_render_the_drawing() {
        let svg = String::from_utf8(render(Format::Svg, (120, 80), sample).unwrap()).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains("<text") && svg.contains("sample"), "{svg}");
        assert!(svg.contains("stroke=\"#D60000\""), "{svg}");
        let png = render(Format::Png, (120, 80), sample).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
        assert_eq!((be(&png[16..20]), be(&png[20..24])), (120, 80));
    }

    /// The messages a user sees for a bad figure file, each naming the file.
    #[test]
    fn errors_name_the_file() {
        let dir = std::env::temp_dir();
        let dir = dir.to_str().unwrap();
        let cases = [
            (
                "missing directory",
                write("/nonexistent-dir/a.svg", Format::Svg, (120, 80), sample),
            ),
            (
                "directory",
                write(dir, Format::Png, (120, 80), sample).map_err(|e| e.replace(dir, "<tmp>")),
            ),
            (
                "drawing fails",
                write("/nonexistent-dir/b.png", Format::Png, (120, 80), |_| {
                    Err("cannot draw the plot: no data".into())
                }),
            ),
            ("extension", Format::from_extension("fit.txt").map(|_| ())),
            ("no extension", Format::from_extension("fit").map(|_| ())),
        ];
        let report: Vec<String> = cases
            .into_iter()
            .map(|(what, r)| format!("{what}: {}", r.expect_err(what)))
            .collect();
        insta::assert_snapshot!(report.join("\n"));
    }
}
