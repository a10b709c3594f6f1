//! What the plots (box plots, error-per-step plots) share.

use crate::font::FAMILY;
use crate::style::{INK, MUTED};
use plotters::coord::CoordTranslate;
use plotters::prelude::*;

/// A palette colour as plotters wants it.
pub(crate) fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// The legend of a plot's series, at `position`, in the plots' style.
pub(crate) fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.9))
        .border_style(rgb(MUTED))
        .label_font((FAMILY, 15).into_font().color(&rgb(INK)))
        .draw()
}
