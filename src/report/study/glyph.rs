//! Text for the bitmap figures. plotters 0.3.7 draws bitmap text only through its `ttf`
//! feature, which finds fonts through the system's fontconfig at run time (and links it):
//! a machine without it, or with other fonts, would draw no text or other text. Instead
//! [`GlyphBackend`] wraps plotters' bitmap backend and draws text itself with `ab_glyph`
//! from a font compiled into the binary, DejaVu Sans (`font/DejaVuSans.ttf`, its licence in
//! `font/LICENSE-DejaVu.txt`): the same pixels on every machine, offline. The SVG figures
//! keep their text as `<text>` elements (the viewer's sans-serif font).

use std::sync::OnceLock;

use ab_glyph::{Font, FontRef, Glyph, PxScale, ScaleFont, point};
use plotters::prelude::*;
use plotters_backend::{BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind};
use plotters_backend::text_anchor::{HPos, VPos};

static FONT_BYTES: &[u8] = include_bytes!("font/DejaVuSans.ttf");

/// The bundled font (parsed once).
pub fn font() -> Result<&'static FontRef<'static>, String> {
    static FONT: OnceLock<Result<FontRef<'static>, String>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(FONT_BYTES).map_err(|e| format!("the bundled font cannot be read: {e}"))).as_ref().map_err(Clone::clone)
}

/// The glyphs of `text` at `size` px, laid out from the origin on the baseline `ascent`;
/// and the box's width and height (px).
fn layout(font: &FontRef<'static>, text: &str, size: f64) -> (Vec<Glyph>, f32, f32) {
    let scaled = font.as_scaled(PxScale::from(size as f32));
    let mut x = 0.0f32;
    let mut prev = None;
    let mut glyphs = Vec::with_capacity(text.len());
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = prev {
            x += scaled.kern(p, id);
        }
        glyphs.push(id.with_scale_and_position(scaled.scale(), point(x, scaled.ascent())));
        x += scaled.h_advance(id);
        prev = Some(id);
    }
    (glyphs, x, scaled.ascent() - scaled.descent())
}

/// A bitmap backend whose text is drawn with the bundled font.
pub struct GlyphBackend<'a>(pub BitMapBackend<'a>);

type Err<'a> = DrawingErrorKind<<BitMapBackend<'a> as DrawingBackend>::ErrorType>;

fn font_error<E: std::error::Error + Send + Sync>(m: String) -> DrawingErrorKind<E> {
    DrawingErrorKind::FontError(m.into())
}

impl<'a> DrawingBackend for GlyphBackend<'a> {
    type ErrorType = <BitMapBackend<'a> as DrawingBackend>::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), Err<'a>> {
        self.0.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), Err<'a>> {
        self.0.present()
    }

    fn draw_pixel(&mut self, point: BackendCoord, color: BackendColor) -> Result<(), Err<'a>> {
        self.0.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(&mut self, from: BackendCoord, to: BackendCoord, style: &S) -> Result<(), Err<'a>> {
        self.0.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(&mut self, ul: BackendCoord, br: BackendCoord, style: &S, fill: bool) -> Result<(), Err<'a>> {
        self.0.draw_rect(ul, br, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(&mut self, path: I, style: &S) -> Result<(), Err<'a>> {
        self.0.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(&mut self, c: BackendCoord, r: u32, style: &S, fill: bool) -> Result<(), Err<'a>> {
        self.0.draw_circle(c, r, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(&mut self, vert: I, style: &S) -> Result<(), Err<'a>> {
        self.0.fill_polygon(vert, style)
    }

    fn blit_bitmap(&mut self, pos: BackendCoord, size: (u32, u32), src: &[u8]) -> Result<(), Err<'a>> {
        self.0.blit_bitmap(pos, size, src)
    }

    fn estimate_text_size<S: BackendTextStyle>(&self, text: &str, style: &S) -> Result<(u32, u32), Err<'a>> {
        let f = font().map_err(font_error)?;
        let (_, w, h) = layout(f, text, style.size());
        Ok((w.ceil() as u32, h.ceil() as u32))
    }

    fn draw_text<S: BackendTextStyle>(&mut self, text: &str, style: &S, pos: BackendCoord) -> Result<(), Err<'a>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let f = font().map_err(font_error)?;
        let (glyphs, w, h) = layout(f, text, style.size());
        let (w, h) = (w.round() as i32, h.round() as i32);
        let anchor = style.anchor();
        let dx = match anchor.h_pos {
            HPos::Left => 0,
            HPos::Right => -w,
            HPos::Center => -w / 2,
        };
        let dy = match anchor.v_pos {
            VPos::Top => 0,
            VPos::Center => -h / 2,
            VPos::Bottom => -h,
        };
        let trans = style.transform();
        let (bw, bh) = self.get_size();
        let mut result = Ok(());
        for g in glyphs {
            let Some(outlined) = f.outline_glyph(g) else { continue };
            let b = outlined.px_bounds();
            outlined.draw(|gx, gy, coverage| {
                if result.is_err() || coverage <= 0.0 {
                    return;
                }
                let (x, y) = trans.transform(b.min.x as i32 + gx as i32 + dx, b.min.y as i32 + gy as i32 + dy);
                let (x, y) = (pos.0 + x, pos.1 + y);
                if x >= 0 && y >= 0 && x < bw as i32 && y < bh as i32 {
                    let c = BackendColor { alpha: color.alpha * f64::from(coverage.min(1.0)), rgb: color.rgb };
                    result = self.0.draw_pixel((x, y), c);
                }
            });
        }
        result
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bundled_font_lays_out_text() {
        let f = font().unwrap();
        let (g, w, h) = layout(f, "time (s)", 20.0);
        assert_eq!(g.len(), 8);
        // DejaVu Sans at 20 px: a line about 23 px high, 8 glyphs about 70 px wide.
        assert!((20.0..30.0).contains(&h), "{h}");
        assert!((50.0..100.0).contains(&w), "{w}");
    }

    #[test]
    fn text_is_drawn_into_the_bitmap() {
        let mut buf = vec![255u8; 200 * 50 * 3];
        {
            let mut b = GlyphBackend(BitMapBackend::with_buffer(&mut buf, (200, 50)));
            let style = TextStyle::from(("sans-serif", 24).into_font()).color(&BLACK);
            b.draw_text("Power", &style, (10, 10)).unwrap();
            b.present().unwrap();
        }
        let dark = buf.chunks(3).filter(|p| p[0] < 128).count();
        assert!(dark > 100, "{dark} dark pixels: the text was not drawn");
    }
}
