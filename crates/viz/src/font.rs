//! The embedded font (DejaVu Sans, `assets/fonts/`), registered with plotters' ab_glyph text
//! renderer on first use, so that pictures never depend on the fonts of the machine.

use crate::error::VizError;
use plotters::style::{FontStyle, register_font};
use std::sync::OnceLock;

/// The family name every text in this crate uses; SVG output names it too, so viewers fall back to
/// their own sans-serif font.
pub(crate) const FAMILY: &str = "sans-serif";

static DEJAVU_SANS: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
static REGISTERED: OnceLock<bool> = OnceLock::new();

/// Registers the embedded font once per process.
pub(crate) fn ensure_registered() -> Result<(), VizError> {
    let ok =
        *REGISTERED.get_or_init(|| register_font(FAMILY, FontStyle::Normal, DEJAVU_SANS).is_ok());
    if ok { Ok(()) } else { Err(VizError::Font) }
}
