//! A thin wrapper around a plotters backend that typesets text with the embedded DejaVu Sans
//! and, on bitmaps, anti-aliases wide polylines.
//!
//! Why not plotters' own `ab_glyph` feature: in plotters 0.3.7 it drops each glyph's left-side
//! bearing (so "projection" renders as "pro jection") and reports text heights that misplace
//! titles. Here the same font metrics serve both outputs — the PNG is rasterised with
//! `ab_glyph` directly, the SVG keeps real `<text>` elements — so the layout of the PNG and the
//! SVG is identical. Wide lines (≥ 2 px, not axis-aligned) and filled discs are drawn with
//! coverage-based anti-aliasing, because plotters fills them as hard-edged polygons that look
//! jagged on curves.

use ab_glyph::{point, Font, FontRef, PxScale, ScaleFont};
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
    FontStyle,
};
use std::sync::OnceLock;

struct Fonts {
    regular: FontRef<'static>,
    bold: FontRef<'static>,
}

fn fonts() -> Result<&'static Fonts, String> {
    static FONTS: OnceLock<Result<Fonts, String>> = OnceLock::new();
    FONTS
        .get_or_init(|| {
            let load = |bytes: &'static [u8]| {
                FontRef::try_from_slice(bytes).map_err(|e| format!("embedded DejaVu Sans: {e}"))
            };
            Ok(Fonts {
                regular: load(dejavu::sans::regular())?,
                bold: load(dejavu::sans::bold())?,
            })
        })
        .as_ref()
        .map_err(Clone::clone)
}

#[derive(Debug)]
struct FontFailure(String);
impl std::fmt::Display for FontFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for FontFailure {}

fn font_err<E: std::error::Error + Send + Sync>(why: String) -> DrawingErrorKind<E> {
    DrawingErrorKind::FontError(Box::new(FontFailure(why)))
}

/// The font and scale for a plotters text size. Plotters (and its SVG backend, which writes
/// `font-size = size / 1.24`) treat `size` as 1.24 em; the same em is used for the raster.
fn face(style_bold: bool, size: f64) -> Result<(&'static FontRef<'static>, PxScale), String> {
    let f = fonts()?;
    let font = if style_bold { &f.bold } else { &f.regular };
    let em = size / 1.24;
    let upem = font.units_per_em().unwrap_or(2048.0) as f64;
    let scale = (em * font.height_unscaled() as f64 / upem) as f32;
    Ok((font, PxScale::from(scale)))
}

/// Width (advances plus kerning) and height (ascent − descent) of `text`, in pixels.
fn measure(text: &str, bold: bool, size: f64) -> Result<(f32, f32), String> {
    let (font, scale) = face(bold, size)?;
    let sf = font.as_scaled(scale);
    let mut w = 0.0;
    let mut prev = None;
    for ch in text.chars() {
        let id = font.glyph_id(ch);
        if let Some(p) = prev {
            w += sf.kern(p, id);
        }
        w += sf.h_advance(id);
        prev = Some(id);
    }
    Ok((w, sf.ascent() - sf.descent()))
}

/// A text laid out on a raster canvas: the string, its layout box (advance width × line
/// height, after rotation) in canvas pixels, and the canvas size.
#[derive(Debug, Clone, PartialEq)]
pub struct TextBox {
    /// The text.
    pub text: String,
    /// Left, top, right, bottom (pixels).
    pub bounds: [i32; 4],
    /// Width and height of the canvas (pixels).
    pub canvas: (u32, u32),
}

impl TextBox {
    /// Whether the box lies on the canvas (1 px of rounding allowed).
    pub fn fits(&self) -> bool {
        let [x0, y0, x1, y1] = self.bounds;
        x0 >= -1 && y0 >= -1 && x1 <= self.canvas.0 as i32 + 1 && y1 <= self.canvas.1 as i32 + 1
    }
}

static RECORDED: std::sync::Mutex<Option<Vec<TextBox>>> = std::sync::Mutex::new(None);
static AXES: std::sync::Mutex<Option<Vec<AxisLabels>>> = std::sync::Mutex::new(None);

/// The two axis titles of one drawn panel (an empty string: the axis has no title), recorded
/// by [`record_layout`] so that tests can check that every axis names its quantity and unit.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisLabels {
    /// Title of the horizontal axis.
    pub x: String,
    /// Title of the vertical axis.
    pub y: String,
}

/// Notes the axis titles of a panel being drawn (only while [`record_layout`] runs). Each of
/// PNG and SVG draws the panel, so every panel is noted twice.
pub(crate) fn note_axes(x: &str, y: &str) {
    if let Some(v) = AXES.lock().unwrap_or_else(|e| e.into_inner()).as_mut() {
        v.push(AxisLabels {
            x: x.to_string(),
            y: y.to_string(),
        });
    }
}

/// Like [`record_texts`], and also returns the axis titles of every panel drawn meanwhile.
pub fn record_layout<R>(f: impl FnOnce() -> R) -> (R, Vec<TextBox>, Vec<AxisLabels>) {
    *AXES.lock().unwrap_or_else(|e| e.into_inner()) = Some(Vec::new());
    let (r, texts) = record_texts(f);
    let axes = AXES
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .take()
        .unwrap_or_default();
    (r, texts, axes)
}

/// Run `f` and return, with its result, every text laid out on a raster canvas meanwhile (on
/// any thread). Meant for tests of the layout; recordings do not nest.
pub fn record_texts<R>(f: impl FnOnce() -> R) -> (R, Vec<TextBox>) {
    *RECORDED.lock().unwrap_or_else(|e| e.into_inner()) = Some(Vec::new());
    let r = f();
    let texts = RECORDED
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .take()
        .unwrap_or_default();
    (r, texts)
}

/// A plotters backend that typesets text itself; `raster` selects glyph rasterisation (bitmap
/// backends) versus passing text through (SVG).
pub(crate) struct Typeset<B> {
    pub inner: B,
    pub raster: bool,
}

impl<B: DrawingBackend> Typeset<B> {
    fn aa_path(
        &mut self,
        pts: &[BackendCoord],
        color: BackendColor,
        width: f64,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        let (w, h) = self.inner.get_size();
        let r = width / 2.0;
        let pad = (r + 1.0).ceil() as i32;
        let (mut x0, mut y0, mut x1, mut y1) = (i32::MAX, i32::MAX, i32::MIN, i32::MIN);
        for p in pts {
            x0 = x0.min(p.0 - pad);
            y0 = y0.min(p.1 - pad);
            x1 = x1.max(p.0 + pad);
            y1 = y1.max(p.1 + pad);
        }
        let (x0, y0) = (x0.max(0), y0.max(0));
        let (x1, y1) = (x1.min(w as i32 - 1), y1.min(h as i32 - 1));
        if x1 < x0 || y1 < y0 {
            return Ok(());
        }
        let bw = (x1 - x0 + 1) as usize;
        let mut mask = vec![0f32; bw * (y1 - y0 + 1) as usize];
        let mut touched = Vec::new();
        let seg = |a: BackendCoord, b: BackendCoord| (a, b);
        let segments: Vec<(BackendCoord, BackendCoord)> = if pts.len() == 1 {
            vec![seg(pts[0], pts[0])]
        } else {
            pts.windows(2).map(|s| seg(s[0], s[1])).collect()
        };
        for (a, b) in segments {
            let (ax, ay, bx, by) = (a.0 as f64, a.1 as f64, b.0 as f64, b.1 as f64);
            let (dx, dy) = (bx - ax, by - ay);
            let len2 = dx * dx + dy * dy;
            let sx0 = (a.0.min(b.0) - pad).max(x0);
            let sx1 = (a.0.max(b.0) + pad).min(x1);
            let sy0 = (a.1.min(b.1) - pad).max(y0);
            let sy1 = (a.1.max(b.1) + pad).min(y1);
            for y in sy0..=sy1 {
                for x in sx0..=sx1 {
                    let (px, py) = (x as f64 - ax, y as f64 - ay);
                    let t = if len2 > 0.0 {
                        ((px * dx + py * dy) / len2).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    let d = (px - t * dx).hypot(py - t * dy);
                    let cov = (r + 0.5 - d).clamp(0.0, 1.0) as f32;
                    if cov > 0.0 {
                        let i = (y - y0) as usize * bw + (x - x0) as usize;
                        if mask[i] == 0.0 {
                            touched.push(i);
                        }
                        mask[i] = mask[i].max(cov);
                    }
                }
            }
        }
        for i in touched {
            let (x, y) = (x0 + (i % bw) as i32, y0 + (i / bw) as i32);
            let c = BackendColor {
                alpha: color.alpha * mask[i] as f64,
                rgb: color.rgb,
            };
            self.inner.draw_pixel((x, y), c)?;
        }
        Ok(())
    }
}

impl<B: DrawingBackend> DrawingBackend for Typeset<B> {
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
        if !self.raster || style.stroke_width() < 2 {
            return self.inner.draw_path(path, style);
        }
        let pts: Vec<BackendCoord> = path.into_iter().collect();
        let axis_aligned = pts.windows(2).all(|s| s[0].0 == s[1].0 || s[0].1 == s[1].1);
        if axis_aligned {
            return self.inner.draw_path(pts, style);
        }
        self.aa_path(&pts, style.color(), style.stroke_width() as f64)
    }
    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        if !(self.raster && fill && radius >= 2) {
            return self.inner.draw_circle(center, radius, style, fill);
        }
        // Anti-aliased disc: coverage from the distance of each pixel centre to the rim.
        let color = style.color();
        let r = radius as f64;
        let ri = radius as i32 + 1;
        for y in -ri..=ri {
            for x in -ri..=ri {
                let cov = (r + 0.5 - (x as f64).hypot(y as f64)).clamp(0.0, 1.0);
                if cov > 0.0 {
                    let c = BackendColor {
                        alpha: color.alpha * cov,
                        rgb: color.rgb,
                    };
                    self.inner.draw_pixel((center.0 + x, center.1 + y), c)?;
                }
            }
        }
        Ok(())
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
        let bold = matches!(style.style(), FontStyle::Bold);
        let (w, h) = measure(text, bold, style.size()).map_err(font_err)?;
        Ok((w.ceil() as u32, h.ceil() as u32))
    }

    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        if !self.raster {
            return self.inner.draw_text(text, style, pos);
        }
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let bold = matches!(style.style(), FontStyle::Bold);
        let (font, scale) = face(bold, style.size()).map_err(font_err)?;
        let (w, h) = measure(text, bold, style.size()).map_err(font_err)?;
        let anchor = style.anchor();
        let dx = match anchor.h_pos {
            HPos::Left => 0.0,
            HPos::Center => -w / 2.0,
            HPos::Right => -w,
        };
        let dy = match anchor.v_pos {
            VPos::Top => 0.0,
            VPos::Center => -h / 2.0,
            VPos::Bottom => -h,
        };
        let sf = font.as_scaled(scale);
        let trans = style.transform();
        if let Some(rec) = RECORDED.lock().unwrap_or_else(|e| e.into_inner()).as_mut() {
            let corners = [(dx, dy), (dx + w, dy), (dx, dy + h), (dx + w, dy + h)]
                .map(|(x, y)| trans.transform(x.round() as i32, y.round() as i32));
            let xs = corners.map(|c| pos.0 + c.0);
            let ys = corners.map(|c| pos.1 + c.1);
            rec.push(TextBox {
                text: text.to_string(),
                bounds: [
                    xs.iter().copied().min().unwrap_or(0),
                    ys.iter().copied().min().unwrap_or(0),
                    xs.iter().copied().max().unwrap_or(0),
                    ys.iter().copied().max().unwrap_or(0),
                ],
                canvas: self.inner.get_size(),
            });
        }
        let mut ink: Vec<(i32, i32, f32)> = Vec::new();
        let mut caret = 0.0;
        let mut prev = None;
        for ch in text.chars() {
            let id = font.glyph_id(ch);
            if let Some(p) = prev {
                caret += sf.kern(p, id);
            }
            let glyph = id.with_scale_and_position(scale, point(caret + dx, sf.ascent() + dy));
            if let Some(outline) = font.outline_glyph(glyph) {
                let b = outline.px_bounds();
                outline.draw(|x, y, c| {
                    let lx = (b.min.x + x as f32).round() as i32;
                    let ly = (b.min.y + y as f32).round() as i32;
                    let (tx, ty) = trans.transform(lx, ly);
                    ink.push((pos.0 + tx, pos.1 + ty, c));
                });
            }
            caret += sf.h_advance(id);
            prev = Some(id);
        }
        for (x, y, c) in ink {
            if c > 0.0 {
                let c = BackendColor {
                    alpha: color.alpha * c.min(1.0) as f64,
                    rgb: color.rgb,
                };
                self.inner.draw_pixel((x, y), c)?;
            }
        }
        Ok(())
    }
}
