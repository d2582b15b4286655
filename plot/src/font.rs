//! The embedded DejaVu Sans font and its registration with plotters' `ab_glyph` support.

use std::sync::OnceLock;

use ab_glyph::Font;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{Color, FontDesc, FontFamily, FontStyle, IntoFont, RGBColor, TextStyle};

/// The font family all text is set in (registered with plotters, named in SVG output).
pub const FONT_FAMILY: &str = "DejaVu Sans";

/// DejaVu Sans (Bitstream Vera licence, see `assets/DejaVu-LICENSE.txt`).
pub(crate) static FONT_TTF: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Metrics needed to place SVG text where `ab_glyph` puts it in bitmaps.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Metrics {
    /// Em size (CSS `font-size`) per unit of plotters font size: `ab_glyph` scales a font so
    /// that ascent − descent equals the requested size.
    pub em_per_size: f64,
}

static REGISTERED: OnceLock<Result<Metrics, String>> = OnceLock::new();

/// Registers the font (once per process) under [`FONT_FAMILY`] and, as a safety net for any
/// text plotters styles by default, under `sans-serif`.
pub(crate) fn ensure_registered() -> Result<Metrics, String> {
    REGISTERED
        .get_or_init(|| {
            for name in [FONT_FAMILY, "sans-serif"] {
                plotters::style::register_font(name, FontStyle::Normal, FONT_TTF)
                    .map_err(|_| "the embedded DejaVu Sans font is invalid".to_string())?;
            }
            let font = ab_glyph::FontRef::try_from_slice(FONT_TTF)
                .map_err(|e| format!("the embedded DejaVu Sans font is invalid: {e}"))?;
            let upem = f64::from(font.units_per_em().unwrap_or(2048.0));
            let height = f64::from(font.height_unscaled());
            Ok(Metrics {
                em_per_size: upem / height,
            })
        })
        .clone()
}

/// Black text of the given size in the embedded font.
pub(crate) fn text(size: f64) -> TextStyle<'static> {
    text_color(size, RGBColor(0, 0, 0))
}

pub(crate) fn text_color(size: f64, color: RGBColor) -> TextStyle<'static> {
    let font: FontDesc<'static> = (FontFamily::Name(FONT_FAMILY), size).into_font();
    TextStyle {
        font,
        color: color.to_backend_color(),
        pos: Pos::new(HPos::Left, VPos::Top),
    }
}
