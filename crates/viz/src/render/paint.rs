//! Plotters styles from the crate's `[r, g, b]` colours (fills, strokes and text), and the outlined
//! and dashed shapes every layer draws with them.

use super::DrawResult;
use crate::font::FAMILY;
use plotters::coord::Shift;
use plotters::element::{DashedPathElement, PathElement, Polygon};
use plotters::prelude::{DrawingArea, DrawingBackend};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{Color, IntoFont, RGBColor, ShapeStyle, TextStyle};

/// A plotters colour.
pub(super) fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// A filled shape, `alpha` opaque.
pub(super) fn fill(c: [u8; 3], alpha: f64) -> ShapeStyle {
    ShapeStyle {
        color: rgb(c).mix(alpha),
        filled: true,
        stroke_width: 0,
    }
}

/// An outline `width` canvas px wide, `alpha` opaque.
pub(super) fn stroke(c: [u8; 3], alpha: f64, width: u32) -> ShapeStyle {
    ShapeStyle {
        color: rgb(c).mix(alpha),
        filled: false,
        stroke_width: width,
    }
}

/// Text in the embedded font, `size` canvas px, anchored at `(h, v)`.
pub(super) fn text_style(size: f64, c: [u8; 3], h: HPos, v: VPos) -> TextStyle<'static> {
    TextStyle {
        font: (FAMILY, size).into_font(),
        color: rgb(c).to_backend_color(),
        pos: Pos::new(h, v),
    }
}

/// A polygon filled with `inside` and, with `edge`, outlined (the outline closes the ring).
pub(super) fn draw_filled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    ring: Vec<(i32, i32)>,
    inside: ShapeStyle,
    edge: Option<ShapeStyle>,
) -> DrawResult<DB> {
    root.draw(&Polygon::new(ring.clone(), inside))?;
    if let Some(edge) = edge {
        let mut closed = ring;
        if let Some(first) = closed.first().copied() {
            closed.push(first);
        }
        root.draw(&PathElement::new(closed, edge))?;
    }
    Ok(())
}

/// A dashed path; dash and gap lengths in canvas px (rounded, at least 1 px).
pub(super) fn draw_dashed<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    pts: Vec<(i32, i32)>,
    dash: f64,
    gap: f64,
    style: ShapeStyle,
) -> DrawResult<DB> {
    root.draw(&DashedPathElement::new(
        pts,
        (dash.round() as i32).max(1),
        (gap.round() as i32).max(1),
        style,
    ))
}
