//! The one font every figure uses: DejaVu Sans, bundled in the binary (`fonts/`, with its
//! licence), so a figure's text needs no font installed on the machine. The PNG is rasterized
//! from it and the SVG's layout (label areas, legend) uses its metrics; the SVG names it, with
//! `sans-serif` as the viewer's fallback.

use plotters::style::FontStyle;
use std::sync::OnceLock;

/// DejaVu Sans 2.37 (Debian `fonts-dejavu-core`), Bitstream Vera licence: `fonts/README.md`.
pub const FONT_TTF: &[u8] = include_bytes!("fonts/DejaVuSans.ttf");

/// The family name every text element carries: the name the bundled font is registered under
/// with plotters, and the SVG `font-family` (a CSS list: the viewer falls back to its sans-serif).
pub const FONT_FAMILY: &str = "DejaVu Sans, sans-serif";

/// Register the bundled font with plotters (once per process) under [`FONT_FAMILY`] and under
/// plotters' default `sans-serif`, so no text of a chart can fall through to another font; an
/// error if the bundled bytes do not parse as a font.
pub fn family() -> std::io::Result<&'static str> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        [FONT_FAMILY, "sans-serif"]
            .iter()
            .all(|name| plotters::style::register_font(name, FontStyle::Normal, FONT_TTF).is_ok())
    });
    if ok {
        Ok(FONT_FAMILY)
    } else {
        Err(std::io::Error::new(std::io::ErrorKind::InvalidData, "the bundled font DejaVuSans.ttf does not parse"))
    }
}
