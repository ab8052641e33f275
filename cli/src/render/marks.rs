//! Line and label helpers every figure uses: polylines the bitmap backend draws cleanly, and
//! tick and limit labels.

use plotters::prelude::*;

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

/// A limit with three decimals ("-1.571").
pub(crate) fn fixed(v: f64) -> String {
    format!("{v:.3}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_take_the_decimals_of_the_span_and_drop_the_minus_of_zero() {
        assert_eq!(ticks(0.5)(&0.05), "0.05");
        assert_eq!(ticks(300.0)(&120.0), "120");
        assert_eq!(ticks(0.5)(&-0.001), "0.00");
        assert_eq!(ticks(0.5)(&-0.25), "-0.25");
    }

    #[test]
    fn repeated_pixels_are_dropped_and_segments_pair_neighbours() {
        let pts = [(0.0, 0.0), (0.2, 0.0), (1.0, 0.0), (1.0, 1.0)];
        let kept = distinct_pixels(|p| (p.0 as i32, p.1 as i32), &pts);
        assert_eq!(kept, vec![(0.0, 0.0), (1.0, 0.0), (1.0, 1.0)]);
        assert_eq!(segments(kept, BLACK.into()).count(), 2);
    }
}
