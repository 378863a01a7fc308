//! Backends and encoding: the embedded font, the PNG and SVG targets, and error conversion.

use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
};

use crate::{Format, RenderError, MAX_SIDE_PX};

/// The family name the embedded font is registered under (and written into SVG `font-family`).
pub(crate) const FONT: &str = "DejaVu Sans";

/// DejaVu Sans, embedded (Bitstream Vera licence, see `assets/DejaVu-LICENSE.txt`).
pub(crate) static DEJAVU_SANS: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Registers the embedded font once, under [`FONT`] and under plotters' default `sans-serif`
/// (so that no text, not even a default one, can fall back to a system font).
pub(crate) fn ensure_font() -> Result<(), RenderError> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            for name in [FONT, "sans-serif"] {
                register_font(name, FontStyle::Normal, DEJAVU_SANS)
                    .map_err(|_| format!("DejaVuSans.ttf is not a valid font ({name})"))?;
            }
            Ok(())
        })
        .clone()
        .map_err(RenderError::Font)
}

/// A text style in the embedded font at `size_px`.
pub(crate) fn font(size_px: u32) -> FontDesc<'static> {
    (FONT, f64::from(size_px)).into_font()
}

/// The width and height in pixels of `text` set at `size_px`.
pub(crate) fn text_size(text: &str, size_px: u32) -> Result<(u32, u32), RenderError> {
    font(size_px)
        .box_size(text)
        .map_err(|e| RenderError::Font(format!("{e:?}")))
}

/// Converts any plotters error into [`RenderError::Drawing`].
pub(crate) fn drawing_err<E: std::fmt::Display>(e: E) -> RenderError {
    RenderError::Drawing(e.to_string())
}

/// Something that draws itself on any plotters backend.
pub(crate) trait Painter {
    /// Draws on `root` (already filled white).
    fn paint<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), RenderError>;
}

/// Checks a picture size: both sides in `min..=MAX_SIDE_PX`.
pub(crate) fn check_size(
    width_px: u32,
    height_px: u32,
    min: (u32, u32),
) -> Result<(), RenderError> {
    if width_px < min.0 || height_px < min.1 {
        return Err(RenderError::BadSize {
            width_px,
            height_px,
            reason: format!("at least {} x {} px needed", min.0, min.1),
        });
    }
    if width_px > MAX_SIDE_PX || height_px > MAX_SIDE_PX {
        return Err(RenderError::BadSize {
            width_px,
            height_px,
            reason: format!("at most {MAX_SIDE_PX} px a side"),
        });
    }
    Ok(())
}

/// Draws `painter` on a white `width_px` x `height_px` canvas and encodes it as `format`.
pub(crate) fn render<P: Painter>(
    painter: &P,
    format: Format,
    width_px: u32,
    height_px: u32,
) -> Result<Vec<u8>, RenderError> {
    ensure_font()?;
    match format {
        Format::Svg => {
            let mut svg = String::new();
            {
                let root =
                    SVGBackend::with_string(&mut svg, (width_px, height_px)).into_drawing_area();
                root.fill(&WHITE).map_err(drawing_err)?;
                painter.paint(&root)?;
                root.present().map_err(drawing_err)?;
            }
            Ok(svg.into_bytes())
        }
        Format::Png => {
            let len = width_px as usize * height_px as usize * 3;
            let mut rgb = vec![255u8; len];
            {
                let backend = BitMapBackend::<plotters::backend::RGBPixel>::with_buffer_and_format(
                    &mut rgb,
                    (width_px, height_px),
                )
                .map_err(drawing_err)?;
                let root = EvenText::new(backend)?.into_drawing_area();
                painter.paint(&root)?;
                root.present().map_err(drawing_err)?;
            }
            encode_png(&rgb, width_px, height_px)
        }
    }
}

/// A raster backend whose text is laid out glyph by glyph at fractional pen positions.
///
/// plotters 0.3.7 draws each glyph's bitmap at the truncated pen position and drops the glyph's
/// left side bearing (`px_bounds().min.x`), so letters stand unevenly (a narrow glyph after a
/// wide one sits too far left). Here every glyph is positioned at `pen + kern` with its own
/// bounds, as the font's metrics say (advance widths and kerning from the `hmtx` and `kern`
/// tables through `ab_glyph`). The text box and anchors are plotters' own (its `layout_box`), and
/// capitals are centred vertically in that box. Everything else goes to the wrapped backend.
pub(crate) struct EvenText<B> {
    inner: B,
    font: ab_glyph::FontRef<'static>,
}

impl<B> EvenText<B> {
    pub(crate) fn new(inner: B) -> Result<Self, RenderError> {
        let font = ab_glyph::FontRef::try_from_slice(DEJAVU_SANS)
            .map_err(|_| RenderError::Font("DejaVuSans.ttf is not a valid font".into()))?;
        Ok(EvenText { inner, font })
    }
}

/// Pen positions of `text`'s glyphs at `size_px` (ab_glyph's scale: ascent - descent = size),
/// `(glyph, x)`, and the advance of the whole string.
pub(crate) fn glyph_positions(
    font: &ab_glyph::FontRef<'static>,
    text: &str,
    size_px: f32,
) -> (Vec<(ab_glyph::GlyphId, f32)>, f32) {
    use ab_glyph::{Font, ScaleFont};
    let scaled = font.as_scaled(size_px);
    let mut out = Vec::with_capacity(text.len());
    let mut x = 0.0f32;
    let mut prev: Option<ab_glyph::GlyphId> = None;
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = prev {
            x += scaled.kern(p, id);
        }
        out.push((id, x));
        x += scaled.h_advance(id);
        prev = Some(id);
    }
    (out, x)
}

impl<B: DrawingBackend> DrawingBackend for EvenText<B> {
    type ErrorType = B::ErrorType;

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
    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        (iw, ih): (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.blit_bitmap(pos, (iw, ih), src)
    }

    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        use ab_glyph::{point, Font, ScaleFont};
        use plotters_backend::text_anchor::{HPos, VPos};
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let ((min_x, min_y), (max_x, max_y)) = style
            .layout_box(text)
            .map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?;
        let (width, height) = (max_x - min_x, max_y - min_y);
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -width,
            HPos::Center => -width / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        let size = style.size() as f32;
        let scaled = self.font.as_scaled(size);
        // Cap height from the outline of 'H', so that capitals sit centred in the box.
        let cap = scaled
            .outline_glyph(scaled.scaled_glyph('H'))
            .map_or(0.7 * size, |g| -g.px_bounds().min.y);
        let baseline = (height as f32 + cap) / 2.0;
        let trans = style.transform();
        let (w, h) = self.get_size();
        let (glyphs, _) = glyph_positions(&self.font, text, size);
        for (id, x) in glyphs {
            let glyph = id.with_scale_and_position(size, point(x, baseline));
            let Some(outline) = self.font.outline_glyph(glyph) else {
                continue;
            };
            let b = outline.px_bounds();
            let (bx, by) = (b.min.x as i32, b.min.y as i32);
            let mut pixels = Vec::new();
            outline.draw(|gx, gy, cov| pixels.push((bx + gx as i32, by + gy as i32, cov)));
            for (px, py, cov) in pixels {
                if cov <= 0.0 {
                    continue;
                }
                let (tx, ty) = trans.transform(px + dx, py + dy);
                let (x, y) = (pos.0 + tx, pos.1 + ty);
                if x >= 0 && y >= 0 && x < w as i32 && y < h as i32 {
                    let c = BackendColor {
                        alpha: color.alpha * f64::from(cov.min(1.0)),
                        rgb: color.rgb,
                    };
                    self.inner.draw_pixel((x, y), c)?;
                }
            }
        }
        Ok(())
    }
}

/// Encodes 8-bit RGB rows as a PNG (no metadata, fixed settings: deterministic).
pub(crate) fn encode_png(
    rgb: &[u8],
    width_px: u32,
    height_px: u32,
) -> Result<Vec<u8>, RenderError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width_px, height_px);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Fast);
        let mut writer = enc
            .write_header()
            .map_err(|e| RenderError::Png(e.to_string()))?;
        writer
            .write_image_data(rgb)
            .map_err(|e| RenderError::Png(e.to_string()))?;
        writer
            .finish()
            .map_err(|e| RenderError::Png(e.to_string()))?;
    }
    Ok(out)
}

/// A tick label for `v` on an axis spanning `span`: as many decimals as a tick step of about
/// `span / 20` needs (`max(0, -floor(log10(span / 20)))`, at most 6); `-0` is written `0`.
pub(crate) fn tick_label(v: f64, span: f64) -> String {
    let step = (span / 20.0).abs();
    let decimals = if step.is_finite() && step > 0.0 && step < 1.0 {
        ((-step.log10().floor()) as usize).min(6)
    } else {
        0
    };
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_have_enough_decimals() {
        assert_eq!(tick_label(500.0, 2000.0), "500");
        assert_eq!(tick_label(0.25, 1.0), "0.25");
        assert_eq!(tick_label(12.5, 40.0), "12");
        assert_eq!(tick_label(12.5, 10.0), "12.5");
        assert_eq!(tick_label(-0.0001, 1.0), "0.00");
    }

    /// Ink columns of `text` drawn at `size` px through [`EvenText`].
    fn ink_columns(text: &str, size: f64) -> Vec<bool> {
        ensure_font().unwrap();
        let (w, h) = (400u32, 80u32);
        let mut rgb = vec![255u8; (w * h * 3) as usize];
        {
            let backend = BitMapBackend::<plotters::backend::RGBPixel>::with_buffer_and_format(
                &mut rgb,
                (w, h),
            )
            .unwrap();
            let root = EvenText::new(backend).unwrap().into_drawing_area();
            let style = font(size as u32).color(&BLACK);
            root.draw_text(text, &style, (10, 10)).unwrap();
            root.present().unwrap();
        }
        (0..w as usize)
            .map(|x| (0..h as usize).any(|y| rgb[(y * w as usize + x) * 3] < 128))
            .collect()
    }

    /// Runs of ink: (first column, one past the last).
    fn runs(cols: &[bool]) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        let mut start = None;
        for (x, &c) in cols.iter().enumerate() {
            match (c, start) {
                (true, None) => start = Some(x),
                (false, Some(s)) => {
                    out.push((s, x));
                    start = None;
                }
                _ => {}
            }
        }
        out
    }

    #[test]
    fn glyphs_stand_where_the_font_metrics_put_them() {
        use ab_glyph::{Font, ScaleFont};
        // "l.l.l": the dots' side bearings differ from the l's; plotters 0.3.7 dropped them.
        let size = 40.0;
        let r = runs(&ink_columns("l.l.l", size));
        assert_eq!(r.len(), 5, "{r:?}");
        let font = ab_glyph::FontRef::try_from_slice(DEJAVU_SANS).unwrap();
        let scaled = font.as_scaled(size as f32);
        let (glyphs, _) = glyph_positions(&font, "l.l.l", size as f32);
        for ((id, x), run) in glyphs.iter().zip(&r) {
            // Left ink edge = pen position + left side bearing (+ the 10 px text origin).
            let want = 10.0 + x + scaled.h_side_bearing(*id);
            assert!(
                (run.0 as f32 - want).abs() <= 1.0,
                "glyph at {x}: ink at {} px, metrics say {want}",
                run.0
            );
        }
        // Equal glyphs, equal spacing: the l's start 2 advances apart (±1 px).
        let adv = glyphs[2].1 - glyphs[0].1;
        assert!(((r[2].0 - r[0].0) as f32 - adv).abs() <= 1.0);
        assert!(((r[4].0 - r[2].0) as f32 - adv).abs() <= 1.0);
    }
}
