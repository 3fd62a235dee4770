//! The bundled font. plotters' `ab_glyph` text backend knows no system fonts: every family a
//! figure names must be registered first, or text is measured and drawn as nothing. A clean
//! machine has no fonts at all, so the crate carries DejaVu Sans (Bitstream Vera licence, see
//! `assets/DejaVuSans-LICENSE.txt`) and registers it once, before the first figure.

use plotters::style::FontStyle;
use std::sync::OnceLock;

/// The family every figure uses; also what an SVG viewer is asked for (`font-family`).
pub const FAMILY: &str = "sans-serif";

static DEJAVU_SANS: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The bundled font for our own glyph rendering (the PNG backend, [`crate::raster`]).
pub(crate) fn glyphs() -> Result<&'static ab_glyph::FontRef<'static>, crate::ReportError> {
    static FONT: OnceLock<Option<ab_glyph::FontRef<'static>>> = OnceLock::new();
    FONT.get_or_init(|| ab_glyph::FontRef::try_from_slice(DEJAVU_SANS).ok())
        .as_ref()
        .ok_or(crate::ReportError::Font)
}

/// Registers the bundled font under [`FAMILY`] (every style falls back to it); idempotent.
pub fn ensure_registered() -> Result<(), crate::ReportError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, DEJAVU_SANS).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(crate::ReportError::Font)
    }
}
