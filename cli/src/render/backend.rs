//! One drawing backend type for both output formats, so that a figure's drawing code is a
//! plain closure over one concrete `DrawingArea` rather than a function generic over the
//! backend (a closure cannot be generic). Every method forwards to the wrapped plotters
//! backend, overridden or not, so the output is what that backend alone would produce.

use plotters::prelude::{BitMapBackend, DrawingBackend, SVGBackend};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
};

/// SVG into a string or RGB pixels into a buffer.
pub(crate) enum Backend<'a> {
    Svg(SVGBackend<'a>),
    Png(BitMapBackend<'a>),
}

/// The error of either backend, shown as that backend shows it.
#[derive(Debug)]
pub(crate) enum BackendError {
    Svg(<SVGBackend<'static> as DrawingBackend>::ErrorType),
    Png(<BitMapBackend<'static> as DrawingBackend>::ErrorType),
}

impl std::fmt::Display for BackendError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BackendError::Svg(e) => e.fmt(f),
            BackendError::Png(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for BackendError {}

type Result = std::result::Result<(), DrawingErrorKind<BackendError>>;

fn lift<E: std::error::Error + Send + Sync>(
    wrap: fn(E) -> BackendError,
) -> impl Fn(DrawingErrorKind<E>) -> DrawingErrorKind<BackendError> {
    move |e| match e {
        DrawingErrorKind::DrawingError(e) => DrawingErrorKind::DrawingError(wrap(e)),
        DrawingErrorKind::FontError(e) => DrawingErrorKind::FontError(e),
    }
}

/// Calls `$call` on the wrapped backend, whichever it is, with its error lifted.
macro_rules! forward {
    ($self:ident, $b:ident => $call:expr) => {
        match $self {
            Backend::Svg($b) => $call.map_err(lift(BackendError::Svg)),
            Backend::Png($b) => $call.map_err(lift(BackendError::Png)),
        }
    };
}

impl DrawingBackend for Backend<'_> {
    type ErrorType = BackendError;

    fn get_size(&self) -> (u32, u32) {
        match self {
            Backend::Svg(b) => b.get_size(),
            Backend::Png(b) => b.get_size(),
        }
    }

    fn ensure_prepared(&mut self) -> Result {
        forward!(self, b => b.ensure_prepared())
    }

    fn present(&mut self) -> Result {
        forward!(self, b => b.present())
    }

    fn draw_pixel(&mut self, point: BackendCoord, color: BackendColor) -> Result {
        forward!(self, b => b.draw_pixel(point, color))
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result {
        forward!(self, b => b.draw_line(from, to, style))
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result {
        forward!(self, b => b.draw_rect(upper_left, bottom_right, style, fill))
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result {
        forward!(self, b => b.draw_path(path, style))
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result {
        forward!(self, b => b.draw_circle(center, radius, style, fill))
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result {
        forward!(self, b => b.fill_polygon(vert, style))
    }

    fn draw_text<T: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &T,
        pos: BackendCoord,
    ) -> Result {
        forward!(self, b => b.draw_text(text, style, pos))
    }

    fn estimate_text_size<T: BackendTextStyle>(
        &self,
        text: &str,
        style: &T,
    ) -> std::result::Result<(u32, u32), DrawingErrorKind<BackendError>> {
        forward!(self, b => b.estimate_text_size(text, style))
    }

    fn blit_bitmap(&mut self, pos: BackendCoord, size: (u32, u32), src: &[u8]) -> Result {
        forward!(self, b => b.blit_bitmap(pos, size, src))
    }
}
