//! An SVG drawing backend whose text is measured with an embedded font.
//!
//! plotters measures text through its font module. On `wasm32-unknown-unknown` that module always asks
//! the browser's DOM (`window().document()...`), whatever the crate features: the `ab_glyph` and `ttf`
//! features are compiled out on that target. In a Web Worker there is no `window`, so the measurement
//! panics. This backend wraps plotters' [`SVGBackend`] and answers every size question itself from the
//! advance widths of an embedded DejaVu Sans subset, so nothing reaches the DOM, and the layout is the
//! same natively and on wasm32.
//!
//! The plots must only measure text through the backend: they never use plotters' series legend or
//! `MultiLineText`, which ask the font module directly.

use plotters::prelude::SVGBackend;
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
};

/// The embedded font: DejaVu Sans cut down to the characters plots use (see `core/assets/fonts`).
pub const FONT_BYTES: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans-subset.ttf");

/// plotters writes `font-size = size / 1.24` into the SVG; text is measured at that size.
const PLOTTERS_FONT_SCALE: f64 = 1.24;

/// Advance widths and vertical extent of the embedded font, in font units.
#[derive(Debug, Clone)]
pub struct FontMetrics {
    face: Option<ttf_parser::Face<'static>>,
    units_per_em: f64,
    line_height: f64,
}

impl Default for FontMetrics {
    fn default() -> FontMetrics {
        FontMetrics::new()
    }
}

impl FontMetrics {
    /// Parses the embedded font; if that ever failed, widths fall back to 0.6 em per character.
    pub fn new() -> FontMetrics {
        match ttf_parser::Face::parse(FONT_BYTES, 0) {
            Ok(face) => {
                let units_per_em = f64::from(face.units_per_em()).max(1.0);
                let line_height =
                    (f64::from(face.ascender()) - f64::from(face.descender())).max(units_per_em * 0.5);
                FontMetrics { face: Some(face), units_per_em, line_height }
            }
            Err(_) => FontMetrics { face: None, units_per_em: 1000.0, line_height: 1160.0 },
        }
    }

    /// Width (px) of `text` at a CSS font size of `font_px`.
    pub fn text_width(&self, text: &str, font_px: f64) -> f64 {
        let Some(face) = &self.face else {
            return text.chars().count() as f64 * 0.6 * font_px;
        };
        // Characters missing from the subset are measured as a wide glyph so labels never collide.
        let fallback = self.units_per_em * 0.7;
        let units: f64 = text
            .chars()
            .map(|c| {
                face.glyph_index(c)
                    .and_then(|glyph| face.glyph_hor_advance(glyph))
                    .map(f64::from)
                    .unwrap_or(fallback)
            })
            .sum();
        units / self.units_per_em * font_px
    }

    /// Line height (px) at a CSS font size of `font_px`.
    pub fn text_height(&self, font_px: f64) -> f64 {
        self.line_height / self.units_per_em * font_px
    }

    /// Width (px) of `text` drawn with plotters' nominal `size`.
    pub fn plotters_text_width(&self, text: &str, size: f64) -> f64 {
        self.text_width(text, size / PLOTTERS_FONT_SCALE)
    }
}

/// [`SVGBackend`] with text measured from the embedded font.
pub struct MeasuredSvg<'a> {
    inner: SVGBackend<'a>,
    metrics: FontMetrics,
}

impl std::fmt::Debug for MeasuredSvg<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MeasuredSvg").field("size", &self.inner.get_size()).finish()
    }
}

impl<'a> MeasuredSvg<'a> {
    pub fn new(buffer: &'a mut String, size: (u32, u32)) -> MeasuredSvg<'a> {
        MeasuredSvg { inner: SVGBackend::with_string(buffer, size), metrics: FontMetrics::new() }
    }
}

impl DrawingBackend for MeasuredSvg<'_> {
    type ErrorType = <SVGBackend<'static> as DrawingBackend>::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.fill_polygon(vert, style)
    }

    /// The SVG backend writes a `<text>` element and never measures it.
    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_text(text, style, pos)
    }

    /// Measures with the embedded font instead of plotters' font module.
    fn estimate_text_size<S: BackendTextStyle>(
        &self,
        text: &str,
        style: &S,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        let font_px = style.size() / PLOTTERS_FONT_SCALE;
        let width = self.metrics.text_width(text, font_px).ceil();
        let height = self.metrics.text_height(font_px).ceil();
        Ok((width.clamp(0.0, 1e6) as u32, height.clamp(0.0, 1e6) as u32))
    }

    fn blit_bitmap(
        &mut self,
        _pos: BackendCoord,
        _size: (u32, u32),
        _src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        // Plots never draw bitmaps; the SVG backend would need the `image` feature for them.
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// plotters APIs that measure text through its font module (the DOM on wasm32) instead of the
    /// backend. The plots must not use them; this keeps a later change from bringing one back.
    #[test]
    fn plots_measure_text_only_through_the_backend() {
        let sources = [
            ("mod.rs", include_str!("mod.rs")),
            ("fit.rs", include_str!("fit.rs")),
            ("envelope.rs", include_str!("envelope.rs")),
            ("time_series.rs", include_str!("time_series.rs")),
            ("comparison.rs", include_str!("comparison.rs")),
            ("adapters.rs", include_str!("adapters.rs")),
        ];
        let forbidden = [
            concat!("MultiLine", "Text"),
            concat!("configure_series", "_labels"),
            concat!("box", "_size("),
            concat!("layout", "_box("),
            concat!("estimate_", "dimension"),
            concat!("Pie", "::new"),
        ];
        for (file, source) in sources {
            for name in forbidden {
                assert!(
                    !source.contains(name),
                    "{file} uses {name}, which measures text through the DOM on wasm32"
                );
            }
        }
    }

    #[test]
    fn embedded_font_parses_and_measures_proportionally() {
        let metrics = FontMetrics::new();
        assert!(metrics.face.is_some(), "the embedded font must parse");
        let narrow = metrics.text_width("iiii", 12.0);
        let wide = metrics.text_width("WWWW", 12.0);
        assert!(narrow > 0.0 && wide > 2.0 * narrow, "{narrow} vs {wide}");
        // DejaVu Sans: digits are 0.636 em wide (1303 of 2048 units).
        let digit = metrics.text_width("0", 100.0);
        assert!((digit - 63.6).abs() < 0.2, "{digit}");
        assert!(metrics.text_width("±σχ²−", 10.0) > 0.0);
        assert_eq!(metrics.text_width("", 10.0), 0.0);
    }
}
