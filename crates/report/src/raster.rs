//! The PNG backend: plotters' bitmap backend with text drawn by our own glyph placement.
//!
//! plotters 0.3.7's `ab_glyph` text drops each glyph's left-side bearing and rounds the pen
//! position glyph by glyph, which spaces letters unevenly in bitmaps ("tim e"). Here every
//! glyph is positioned at the exact pen position with its outline's pixel bounds (ab_glyph's
//! own layout), anti-aliased by coverage. Lines and polylines are anti-aliased too (the bitmap
//! backend draws them aliased): a pixel's coverage is its distance to the nearest segment of
//! the path, so overlapping segments of a dense polyline do not darken it. Everything else is
//! the bitmap backend's.

use ab_glyph::{point, Font, FontRef, ScaleFont};
use plotters::prelude::BitMapBackend;
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
};

/// A bitmap backend over an RGB buffer whose text is drawn with the bundled font.
pub(crate) struct TextBitMap<'a> {
    inner: BitMapBackend<'a>,
    font: &'static FontRef<'static>,
}

impl<'a> TextBitMap<'a> {
    pub(crate) fn with_buffer(
        buf: &'a mut [u8],
        size: (u32, u32),
        font: &'static FontRef<'static>,
    ) -> Self {
        TextBitMap {
            inner: BitMapBackend::with_buffer(buf, size),
            font,
        }
    }

    /// Width of `text` at `size` px (kerned advances) and the line height.
    fn layout(&self, text: &str, size: f32) -> (f32, f32) {
        let font = self.font.as_scaled(size);
        let mut width = 0.0;
        let mut prev = None;
        for c in text.chars() {
            let id = font.glyph_id(c);
            if let Some(p) = prev {
                width += font.kern(p, id);
            }
            width += font.h_advance(id);
            prev = Some(id);
        }
        (width, font.ascent() - font.descent())
    }
}

impl TextBitMap<'_> {
    /// Strokes the polyline `points` anti-aliased: coverage = clamp(w/2 + 1/2 − d, 0, 1), d the
    /// distance from the pixel to the nearest segment (round joins and caps).
    fn stroke<S: BackendStyle>(
        &mut self,
        points: &[BackendCoord],
        style: &S,
    ) -> Result<(), DrawingErrorKind<<Self as DrawingBackend>::ErrorType>> {
        let colour = style.color();
        if colour.alpha == 0.0 || points.is_empty() {
            return Ok(());
        }
        // Thin axis-aligned lines (grids, ticks) on whole pixels have nothing to smooth.
        let axis_aligned = points
            .windows(2)
            .all(|s| s[0].0 == s[1].0 || s[0].1 == s[1].1);
        if style.stroke_width() <= 1 && axis_aligned {
            return self.inner.draw_path(points.iter().copied(), style);
        }
        let half = 0.5 * f64::from(style.stroke_width().max(1));
        let reach = (half + 1.0).ceil() as i32;
        let outer2 = (half + 0.5) * (half + 0.5);
        let (w, h) = self.get_size();
        let (w, h) = (w as i32, h as i32);
        let x0 = points.iter().map(|p| p.0).min().unwrap_or(0) - reach;
        let x1 = points.iter().map(|p| p.0).max().unwrap_or(0) + reach;
        let y0 = points.iter().map(|p| p.1).min().unwrap_or(0) - reach;
        let y1 = points.iter().map(|p| p.1).max().unwrap_or(0) + reach;
        let (x0, y0, x1, y1) = (x0.max(0), y0.max(0), x1.min(w - 1), y1.min(h - 1));
        if x0 > x1 || y0 > y1 {
            return Ok(());
        }
        let stride = (x1 - x0 + 1) as usize;
        let mut coverage = vec![0f32; stride * (y1 - y0 + 1) as usize];
        let segments = points
            .windows(2)
            .map(|s| (s[0], s[1]))
            .chain((points.len() == 1).then(|| (points[0], points[0])));
        for (a, b) in segments {
            let (ax, ay) = (f64::from(a.0), f64::from(a.1));
            let (dx, dy) = (f64::from(b.0 - a.0), f64::from(b.1 - a.1));
            let len2 = dx * dx + dy * dy;
            let sx0 = (a.0.min(b.0) - reach).max(x0);
            let sx1 = (a.0.max(b.0) + reach).min(x1);
            let sy0 = (a.1.min(b.1) - reach).max(y0);
            let sy1 = (a.1.max(b.1) + reach).min(y1);
            for y in sy0..=sy1 {
                for x in sx0..=sx1 {
                    let (px, py) = (f64::from(x) - ax, f64::from(y) - ay);
                    let t = if len2 > 0.0 {
                        ((px * dx + py * dy) / len2).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    let (ex, ey) = (px - t * dx, py - t * dy);
                    let d2 = ex * ex + ey * ey;
                    if d2 >= outer2 {
                        continue;
                    }
                    let c = (half + 0.5 - d2.sqrt()).clamp(0.0, 1.0) as f32;
                    let cell = &mut coverage[(y - y0) as usize * stride + (x - x0) as usize];
                    *cell = cell.max(c);
                }
            }
        }
        for (i, &c) in coverage.iter().enumerate() {
            if c > 0.0 {
                let (x, y) = (x0 + (i % stride) as i32, y0 + (i / stride) as i32);
                let pixel = BackendColor {
                    alpha: colour.alpha * f64::from(c),
                    rgb: colour.rgb,
                };
                self.inner.draw_pixel((x, y), pixel)?;
            }
        }
        Ok(())
    }
}

impl TextBitMap<'_> {
    /// A disc or a ring of the style's width, anti-aliased by the distance to its edge.
    fn circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<<Self as DrawingBackend>::ErrorType>> {
        let colour = style.color();
        let r = f64::from(radius);
        let half = 0.5 * f64::from(style.stroke_width().max(1));
        let reach = (r + half + 1.0).ceil() as i32;
        for y in center.1 - reach..=center.1 + reach {
            for x in center.0 - reach..=center.0 + reach {
                let (ex, ey) = (f64::from(x - center.0), f64::from(y - center.1));
                let d = (ex * ex + ey * ey).sqrt();
                let c = if fill {
                    (r + 0.5 - d).clamp(0.0, 1.0)
                } else {
                    (half + 0.5 - (d - r).abs()).clamp(0.0, 1.0)
                };
                if c > 0.0 {
                    let pixel = BackendColor {
                        alpha: colour.alpha * c,
                        rgb: colour.rgb,
                    };
                    self.inner.draw_pixel((x, y), pixel)?;
                }
            }
        }
        Ok(())
    }
}

impl DrawingBackend for TextBitMap<'_> {
    type ErrorType = <BitMapBackend<'static> as DrawingBackend>::ErrorType;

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
        self.stroke(&[from, to], style)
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
        let points: Vec<BackendCoord> = path.into_iter().collect();
        self.stroke(&points, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.circle(center, radius, style, fill)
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
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.blit_bitmap(pos, size, src)
    }

    fn estimate_text_size<TStyle: BackendTextStyle>(
        &self,
        text: &str,
        style: &TStyle,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        let (w, h) = self.layout(text, style.size() as f32);
        Ok((w.ceil() as u32, h.ceil() as u32))
    }

    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let colour = style.color();
        if colour.alpha == 0.0 {
            return Ok(());
        }
        let size = style.size() as f32;
        let (width, height) = self.layout(text, size);
        // The anchor, in the text's own (unrotated) frame; the pen starts at the baseline.
        let dx = match style.anchor().h_pos {
            HPos::Left => 0.0,
            HPos::Center => -width / 2.0,
            HPos::Right => -width,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0.0,
            VPos::Center => -height / 2.0,
            VPos::Bottom => -height,
        };
        let font = self.font.as_scaled(size);
        let transform = style.transform();
        let mut caret = dx;
        let mut prev = None;
        for c in text.chars() {
            let id = font.glyph_id(c);
            if let Some(p) = prev {
                caret += font.kern(p, id);
            }
            prev = Some(id);
            let glyph = id.with_scale_and_position(size, point(caret, dy + font.ascent()));
            caret += font.h_advance(id);
            let Some(outline) = self.font.outline_glyph(glyph) else {
                continue;
            };
            let bounds = outline.px_bounds();
            let (x0, y0) = (bounds.min.x as i32, bounds.min.y as i32);
            let mut result = Ok(());
            outline.draw(|x, y, coverage| {
                if result.is_err() || coverage <= 0.0 {
                    return;
                }
                let (x, y) = transform.transform(x0 + x as i32, y0 + y as i32);
                let pixel = BackendColor {
                    alpha: colour.alpha * f64::from(coverage.min(1.0)),
                    rgb: colour.rgb,
                };
                result = self.inner.draw_pixel((pos.0 + x, pos.1 + y), pixel);
            });
            result?;
        }
        Ok(())
    }
}
