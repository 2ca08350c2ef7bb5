//! Drawing of the building blocks of every figure: a 2D Cartesian panel, the oblique 3D panel,
//! grouped bars and the legend column.
//!
//! The 3D panel is projected by hand rather than with plotters' `Cartesian3d`, which maps every
//! axis onto the same cube edge (so a 50 µm flagellum with a 5 µm beat would look as tall as it
//! is long) and uses y as the vertical axis. Here z is up, the view is fixed (azimuth −60°,
//! elevation 25°, matplotlib's default camera), and every axis keeps its true length unless it
//! is shorter than [`MIN_BOX_FRACTION`] of the longest, in which case it is stretched to that
//! fraction so the shape stays visible; tick labels always give true values.

use super::render::re;
use super::style::*;
use super::Mark;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontStyle;

/// Regular text of `px` pixels in the embedded font.
pub(crate) fn font(px: f64) -> TextStyle<'static> {
    TextStyle::from((FONT, px).into_font()).color(&TEXT)
}

/// Bold text of `px` pixels in the embedded font.
pub(crate) fn bold(px: f64) -> TextStyle<'static> {
    TextStyle::from((FONT, px).into_font().style(FontStyle::Bold)).color(&TEXT)
}

/// `text` in a style of at most `px` pixels that is at most `max_w` pixels wide: the size
/// shrunk in proportion down to `min_px`, then the text shortened with "…" at `min_px`.
pub(crate) fn fit_line<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    px: f64,
    min_px: f64,
    max_w: f64,
    bold_face: bool,
) -> Result<(String, TextStyle<'static>), String> {
    let mk = |p: f64| if bold_face { bold(p) } else { font(p) };
    let width = |t: &str, p: f64| -> Result<f64, String> {
        Ok(area.estimate_text_size(t, &mk(p)).map_err(re)?.0 as f64)
    };
    let w = width(text, px)?;
    if w <= max_w || w == 0.0 {
        return Ok((text.to_string(), mk(px)));
    }
    // Shrink (a little extra for rounding of the glyph advances).
    let p = (px * max_w / w * 0.99).max(min_px);
    if width(text, p)? <= max_w {
        return Ok((text.to_string(), mk(p)));
    }
    let mut chars: Vec<char> = text.chars().collect();
    while chars.len() > 1 {
        chars.pop();
        let t: String = chars.iter().collect::<String>().trim_end().to_string() + "…";
        if width(&t, p)? <= max_w {
            return Ok((t, mk(p)));
        }
    }
    Ok(("…".to_string(), mk(p)))
}

fn centred(style: TextStyle<'static>) -> TextStyle<'static> {
    style.pos(Pos::new(HPos::Center, VPos::Center))
}

/// One polyline or point set of a 2D panel, in data coordinates.
#[derive(Clone, Debug)]
pub(crate) struct Line2 {
    pub pts: Vec<(f64, f64)>,
    pub color: RGBColor,
    pub mark: Mark,
    pub width: u32,
}

/// One polyline of a 3D panel, in data coordinates.
#[derive(Clone, Debug)]
pub(crate) struct Line3 {
    pub pts: Vec<[f64; 3]>,
    pub color: RGBColor,
    pub width: u32,
}

// Layout of a 2D panel, in pixels.
pub(crate) const M_TOP: u32 = 14;
pub(crate) const M_RIGHT: u32 = 30;
pub(crate) const M_LEFT: u32 = 6;
pub(crate) const M_BOTTOM: u32 = 4;
pub(crate) const X_AREA: u32 = 70;
pub(crate) const N_TICKS: usize = 7;

/// `lo..hi` widened by `frac` of its span on each side; a degenerate range is widened by 5 % of
/// its magnitude (or by 1 when it is zero).
pub(crate) fn pad_range(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    let span = hi - lo;
    if span > 0.0 {
        (lo - frac * span, hi + frac * span)
    } else {
        let p = if lo != 0.0 { 0.05 * lo.abs() } else { 1.0 };
        (lo - p, hi + p)
    }
}

/// Width of the y label area that fits the tick labels `t` and the rotated axis title.
pub(crate) fn y_area_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    t: &Ticks,
) -> Result<u32, String> {
    let style = font(TICK_PX);
    let mut w = 0;
    for &v in &t.values {
        let s = t.format.format(v);
        w = w.max(area.estimate_text_size(&s, &style).map_err(re)?.0);
    }
    Ok(w + 12 + AXIS_PX as u32 + 8)
}

/// Pixel size of the plotting rectangle of a 2D panel drawn on an area of `inner` pixels.
pub(crate) fn plot_dims(inner: (u32, u32), y_area: u32) -> (f64, f64) {
    let w = inner.0.saturating_sub(y_area + M_LEFT + M_RIGHT).max(10);
    let h = inner.1.saturating_sub(X_AREA + M_TOP + M_BOTTOM).max(10);
    (w as f64, h as f64)
}

/// Draws a 2D panel with axes, grid, tick labels, axis titles and the given lines.
pub(crate) fn draw_panel2<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    x_label: &str,
    y_label: &str,
    xr: (f64, f64),
    yr: (f64, f64),
    lines: &[Line2],
) -> Result<(), String> {
    super::raster::note_axes(x_label, y_label);
    let tx = ticks(xr.0, xr.1, N_TICKS);
    let ty = ticks(yr.0, yr.1, N_TICKS);
    let y_area = y_area_width(area, &ty)?;
    let (fx, fy) = (tx.format, ty.format);
    let (nx, ny) = (tx.values.len(), ty.values.len());
    let mut chart = ChartBuilder::on(area)
        .margin_top(M_TOP)
        .margin_right(M_RIGHT)
        .margin_left(M_LEFT)
        .margin_bottom(M_BOTTOM)
        .x_label_area_size(X_AREA)
        .y_label_area_size(y_area)
        .build_cartesian_2d(
            TickedAxis::new(xr.0, xr.1, tx.values),
            TickedAxis::new(yr.0, yr.1, ty.values),
        )
        .map_err(re)?;
    let fmt_x = move |v: &f64| fx.format(*v);
    let fmt_y = move |v: &f64| fy.format(*v);
    chart
        .configure_mesh()
        .x_labels(nx)
        .y_labels(ny)
        .x_label_formatter(&fmt_x)
        .y_label_formatter(&fmt_y)
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(font(TICK_PX))
        .axis_desc_style(font(AXIS_PX))
        .bold_line_style(GRID.stroke_width(1))
        .light_line_style(TRANSPARENT)
        .axis_style(AXIS.stroke_width(2))
        .set_all_tick_mark_size(6)
        .draw()
        .map_err(re)?;
    for l in lines {
        let style = l.color.stroke_width(l.width);
        if matches!(l.mark, Mark::Line | Mark::LinePoints) {
            chart
                .draw_series(LineSeries::new(l.pts.iter().copied(), style))
                .map_err(re)?;
        }
        if matches!(l.mark, Mark::Points | Mark::LinePoints) {
            let r = (l.width + 2).max(3);
            chart
                .draw_series(l.pts.iter().map(|&p| Circle::new(p, r, l.color.filled())))
                .map_err(re)?;
        }
    }
    frame(&chart.plotting_area().strip_coord_spec())
}

/// A thin frame around a plotting rectangle (the top and right spines).
pub(crate) fn frame<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>) -> Result<(), String> {
    let (w, h) = area.dim_in_pixel();
    let (w, h) = (w as i32 - 1, h as i32 - 1);
    area.draw(&PathElement::new(
        vec![(0, 0), (w, 0), (w, h)],
        AXIS.stroke_width(1),
    ))
    .map_err(re)
}

/// A linear f64 axis whose labelled ticks are exactly the given values (plotters'
/// `WithKeyPoints` would do, but it loses the default-formatting marker that `configure_mesh`
/// needs).
#[derive(Clone, Debug)]
pub(crate) struct TickedAxis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
}

impl TickedAxis {
    pub(crate) fn new(lo: f64, hi: f64, ticks: Vec<f64>) -> Self {
        TickedAxis { lo, hi, ticks }
    }
}

impl Ranged for TickedAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        if self.hi == self.lo {
            return (limit.0 + limit.1) / 2;
        }
        let t = (v - self.lo) / (self.hi - self.lo);
        let len = (limit.1 - limit.0) as f64;
        // Clamp far-outside values so that clipping, not integer overflow, handles them.
        let px = (limit.0 as f64 + len * t).clamp(-1e7, 1e7);
        px.round() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// Axis-aligned bounds of a 3D data set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Bounds3 {
    pub lo: [f64; 3],
    pub hi: [f64; 3],
}

impl Bounds3 {
    /// Bounds of every point of every curve (`None` when there is no point).
    pub(crate) fn of<'a>(curves: impl IntoIterator<Item = &'a [[f64; 3]]>) -> Option<Self> {
        let mut b: Option<Bounds3> = None;
        for c in curves {
            for p in c {
                let e = b.get_or_insert(Bounds3 { lo: *p, hi: *p });
                for i in 0..3 {
                    e.lo[i] = e.lo[i].min(p[i]);
                    e.hi[i] = e.hi[i].max(p[i]);
                }
            }
        }
        b
    }

    /// Bounds widened by 4 % of the largest span on every side, so that no axis is degenerate.
    fn padded(&self) -> Self {
        let spans: Vec<f64> = (0..3).map(|i| self.hi[i] - self.lo[i]).collect();
        let big = spans.iter().cloned().fold(0.0, f64::max);
        let pad = if big > 0.0 {
            0.04 * big
        } else {
            let m = self
                .lo
                .iter()
                .chain(&self.hi)
                .fold(0.0f64, |a, v| a.max(v.abs()));
            if m > 0.0 {
                0.05 * m
            } else {
                1.0
            }
        };
        let mut out = *self;
        for i in 0..3 {
            out.lo[i] -= pad;
            out.hi[i] += pad;
        }
        out
    }
}

/// Shortest displayed box edge of the 3D panel, as a fraction of the longest.
pub(crate) const MIN_BOX_FRACTION: f64 = 0.35;
const AZIMUTH_DEG: f64 = -60.0;
const ELEVATION_DEG: f64 = 25.0;

/// The fixed oblique projection of one 3D panel, from data coordinates to panel pixels.
struct Oblique {
    centre: [f64; 3],
    scale: [f64; 3],
    right: [f64; 3],
    up: [f64; 3],
    eye: [f64; 3],
    k: f64,
    origin: (f64, f64),
    uv_centre: (f64, f64),
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Oblique {
    /// Fits box `b` into a `w × h` panel, leaving the margins for tick and axis labels.
    fn new(b: &Bounds3, w: f64, h: f64) -> Self {
        let (az, el) = (AZIMUTH_DEG.to_radians(), ELEVATION_DEG.to_radians());
        let right = [-az.sin(), az.cos(), 0.0];
        let up = [-el.sin() * az.cos(), -el.sin() * az.sin(), el.cos()];
        let eye = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
        let spans: Vec<f64> = (0..3).map(|i| b.hi[i] - b.lo[i]).collect();
        let big = spans.iter().cloned().fold(0.0, f64::max);
        let mut scale = [0.0; 3];
        let mut centre = [0.0; 3];
        for i in 0..3 {
            centre[i] = 0.5 * (b.lo[i] + b.hi[i]);
            scale[i] = spans[i].max(MIN_BOX_FRACTION * big) / spans[i] / big;
        }
        let mut me = Oblique {
            centre,
            scale,
            right,
            up,
            eye,
            k: 1.0,
            origin: (0.0, 0.0),
            uv_centre: (0.0, 0.0),
        };
        let (mut umin, mut umax, mut vmin, mut vmax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for c in 0..8 {
            let p = [
                if c & 1 == 0 { b.lo[0] } else { b.hi[0] },
                if c & 2 == 0 { b.lo[1] } else { b.hi[1] },
                if c & 4 == 0 { b.lo[2] } else { b.hi[2] },
            ];
            let (u, v) = me.uv(p);
            umin = umin.min(u);
            umax = umax.max(u);
            vmin = vmin.min(v);
            vmax = vmax.max(v);
        }
        let (ml, mr, mt, mb) = (115.0, 105.0, 10.0, 105.0);
        let (aw, ah) = ((w - ml - mr).max(10.0), (h - mt - mb).max(10.0));
        me.k = (aw / (umax - umin)).min(ah / (vmax - vmin));
        me.origin = (ml + aw / 2.0, mt + ah / 2.0);
        me.uv_centre = (0.5 * (umin + umax), 0.5 * (vmin + vmax));
        me
    }

    fn uv(&self, p: [f64; 3]) -> (f64, f64) {
        let q = [
            (p[0] - self.centre[0]) * self.scale[0],
            (p[1] - self.centre[1]) * self.scale[1],
            (p[2] - self.centre[2]) * self.scale[2],
        ];
        (dot(q, self.right), dot(q, self.up))
    }

    fn px(&self, p: [f64; 3]) -> (i32, i32) {
        let (u, v) = self.uv(p);
        (
            (self.origin.0 + (u - self.uv_centre.0) * self.k).round() as i32,
            (self.origin.1 - (v - self.uv_centre.1) * self.k).round() as i32,
        )
    }

    /// Unit pixel direction of the data direction `d`.
    fn dir(&self, d: [f64; 3]) -> (f64, f64) {
        let (x, y) = (dot(d, self.right), -dot(d, self.up));
        let n = x.hypot(y).max(1e-12);
        (x / n, y / n)
    }
}

/// Draws the oblique 3D panel: three shaded back panes with grid lines, ticks and labels on the
/// three front edges, then the curves.
pub(crate) fn draw_oblique<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    axis_labels: [&str; 3],
    bounds: &Bounds3,
    curves: &[Line3],
) -> Result<(), String> {
    let b = bounds.padded();
    let (w, h) = area.dim_in_pixel();
    let pr = Oblique::new(&b, w as f64, h as f64);
    let (lo, hi) = (b.lo, b.hi);
    // A pane is at the far side of each axis: at `lo` when the camera looks from +axis.
    let back: [f64; 3] = std::array::from_fn(|i| if pr.eye[i] > 0.0 { lo[i] } else { hi[i] });
    let front: [f64; 3] = std::array::from_fn(|i| if pr.eye[i] > 0.0 { hi[i] } else { lo[i] });
    let sgn = |i: usize| if front[i] > back[i] { 1.0 } else { -1.0 };

    let panes = [
        [
            [back[0], lo[1], lo[2]],
            [back[0], hi[1], lo[2]],
            [back[0], hi[1], hi[2]],
            [back[0], lo[1], hi[2]],
        ],
        [
            [lo[0], back[1], lo[2]],
            [hi[0], back[1], lo[2]],
            [hi[0], back[1], hi[2]],
            [lo[0], back[1], hi[2]],
        ],
        [
            [lo[0], lo[1], back[2]],
            [hi[0], lo[1], back[2]],
            [hi[0], hi[1], back[2]],
            [lo[0], hi[1], back[2]],
        ],
    ];
    for pane in &panes {
        let pts: Vec<(i32, i32)> = pane.iter().map(|&p| pr.px(p)).collect();
        area.draw(&Polygon::new(pts.clone(), PANE.filled()))
            .map_err(re)?;
        let mut closed = pts;
        closed.push(closed[0]);
        area.draw(&PathElement::new(closed, PANE_EDGE.stroke_width(1)))
            .map_err(re)?;
    }

    // Tick-bearing edges: x and y along the front of the floor, z up the left-front corner.
    let edges: [([f64; 3], [f64; 3], [f64; 3]); 3] = [
        (
            [lo[0], front[1], back[2]],
            [hi[0], front[1], back[2]],
            [0.0, sgn(1), 0.0],
        ),
        (
            [front[0], lo[1], back[2]],
            [front[0], hi[1], back[2]],
            [sgn(0), 0.0, 0.0],
        ),
        (
            [back[0], front[1], lo[2]],
            [back[0], front[1], hi[2]],
            [-sgn(0), sgn(1), 0.0],
        ),
    ];
    let tick_style = font(TICK_PX);
    for axis in 0..3 {
        let (a, z, out) = edges[axis];
        let (pa, pz) = (pr.px(a), pr.px(z));
        let len = ((pz.0 - pa.0) as f64).hypot((pz.1 - pa.1) as f64);
        let mut n = ((len / 100.0).round() as usize).clamp(2, 6);
        let mut t = ticks(lo[axis], hi[axis], n);
        while t.values.len() < 2 && n < 12 {
            n += 1;
            t = ticks(lo[axis], hi[axis], n);
        }
        let (fmt, ticks) = (t.format, t.values);
        // Grid lines on the two panes that contain this axis.
        for &t in &ticks {
            for other in (0..3).filter(|&o| o != axis) {
                let third = 3 - axis - other;
                let mut p0 = [0.0; 3];
                p0[axis] = t;
                p0[third] = back[third];
                p0[other] = lo[other];
                let mut p1 = p0;
                p1[other] = hi[other];
                area.draw(&PathElement::new(
                    vec![pr.px(p0), pr.px(p1)],
                    GRID.stroke_width(1),
                ))
                .map_err(re)?;
            }
        }
        area.draw(&PathElement::new(vec![pa, pz], AXIS.stroke_width(2)))
            .map_err(re)?;
        let d = pr.dir(out);
        let mut max_extent: f64 = 0.0;
        for &t in &ticks {
            let mut p = a;
            p[axis] = t;
            let (x, y) = pr.px(p);
            let tip = (x + (7.0 * d.0) as i32, y + (7.0 * d.1) as i32);
            area.draw(&PathElement::new(vec![(x, y), tip], AXIS.stroke_width(1)))
                .map_err(re)?;
            let s = fmt.format(t);
            let (tw, th) = area.estimate_text_size(&s, &tick_style).map_err(re)?;
            let extent = d.0.abs() * tw as f64 / 2.0 + d.1.abs() * th as f64 / 2.0;
            max_extent = max_extent.max(extent);
            let at = (
                x as f64 + d.0 * (12.0 + extent),
                y as f64 + d.1 * (12.0 + extent),
            );
            area.draw(&Text::new(
                s,
                (at.0.round() as i32, at.1.round() as i32),
                centred(tick_style.clone()),
            ))
            .map_err(re)?;
        }
        let label = axis_labels[axis];
        let mut style = centred(font(AXIS_PX));
        let (lw, lh) = area.estimate_text_size(label, &style).map_err(re)?;
        let (mut ew, mut eh) = (lw as f64, lh as f64);
        if axis == 2 {
            style = style.transform(FontTransform::Rotate270);
            std::mem::swap(&mut ew, &mut eh);
        }
        let extent = d.0.abs() * ew / 2.0 + d.1.abs() * eh / 2.0;
        let mid = ((pa.0 + pz.0) as f64 / 2.0, (pa.1 + pz.1) as f64 / 2.0);
        let off = 12.0 + 2.0 * max_extent + 10.0 + extent;
        area.draw(&Text::new(
            label.to_string(),
            (
                (mid.0 + d.0 * off).round() as i32,
                (mid.1 + d.1 * off).round() as i32,
            ),
            style,
        ))
        .map_err(re)?;
    }

    for c in curves {
        let pts: Vec<(i32, i32)> = c.pts.iter().map(|&p| pr.px(p)).collect();
        area.draw(&PathElement::new(pts, c.color.stroke_width(c.width)))
            .map_err(re)?;
    }
    Ok(())
}

/// How a legend entry shows its colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Swatch {
    Line,
    Dot,
    LineDot,
    Block,
}

impl From<Mark> for Swatch {
    fn from(m: Mark) -> Self {
        match m {
            Mark::Line => Swatch::Line,
            Mark::Points => Swatch::Dot,
            Mark::LinePoints => Swatch::LineDot,
        }
    }
}

/// One legend entry: label, colour and swatch.
pub(crate) type Entry = (String, RGBColor, Swatch);

const SWATCH_W: u32 = 44;

/// Width of a legend column that fits the labels of `entries`.
pub(crate) fn legend_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
) -> Result<u32, String> {
    let style = font(LEGEND_PX);
    let mut w = 0;
    for (l, _, _) in entries {
        w = w.max(area.estimate_text_size(l, &style).map_err(re)?.0);
    }
    Ok((16 + SWATCH_W + 10 + w + 16).min(area.dim_in_pixel().0 / 3))
}

/// Draws the legend entries top-down in `area`, shrinking the rows if they would not fit.
pub(crate) fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
) -> Result<(), String> {
    let (_, h) = area.dim_in_pixel();
    let top = M_TOP as f64 + 6.0;
    let row = ((h as f64 - top) / entries.len().max(1) as f64).min(LEGEND_PX * 1.5);
    let px = (row / 1.5).min(LEGEND_PX);
    let style = font(px).pos(Pos::new(HPos::Left, VPos::Center));
    for (i, (label, color, swatch)) in entries.iter().enumerate() {
        let y = (top + row * (i as f64 + 0.5)).round() as i32;
        let x0 = 16;
        let xm = x0 + SWATCH_W as i32 / 2;
        if matches!(swatch, Swatch::Line | Swatch::LineDot) {
            area.draw(&PathElement::new(
                vec![(x0, y), (x0 + SWATCH_W as i32, y)],
                color.stroke_width(4),
            ))
            .map_err(re)?;
        }
        if matches!(swatch, Swatch::Dot | Swatch::LineDot) {
            area.draw(&Circle::new((xm, y), 6, color.filled()))
                .map_err(re)?;
        }
        if *swatch == Swatch::Block {
            area.draw(&Rectangle::new(
                [(x0 + 8, y - 9), (x0 + SWATCH_W as i32 - 8, y + 9)],
                color.filled(),
            ))
            .map_err(re)?;
        }
        area.draw(&Text::new(
            label.clone(),
            (x0 + SWATCH_W as i32 + 10, y),
            style.clone(),
        ))
        .map_err(re)?;
    }
    Ok(())
}

/// Draws grouped bars: category `i` centred at x = i, the groups side by side within 80 % of
/// the slot, bars from zero.
pub(crate) fn draw_bars<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    y_label: &str,
    categories: &[String],
    groups: &[(Vec<f64>, RGBColor)],
) -> Result<(), String> {
    let spans: Vec<Span> = groups
        .iter()
        .map(|(vals, color)| Span {
            ranges: vals.iter().map(|&v| (0.0, v, None)).collect(),
            whiskers: Vec::new(),
            color: *color,
        })
        .collect();
    super::raster::note_axes("<categories>", y_label);
    draw_spans(area, "", y_label, categories, &spans, None)
}

/// One group of [`draw_spans`]: per category a bar from `.0` to `.1` and an optional mark
/// (e.g. the median) across it.
pub(crate) struct Span {
    pub ranges: Vec<(f64, f64, Option<f64>)>,
    /// Per category an optional thin line between two values (e.g. the 5th and 95th
    /// percentiles), drawn behind the bar; empty for none.
    pub whiskers: Vec<Option<(f64, f64)>>,
    pub color: RGBColor,
}

/// Draws grouped spans: category `i` centred at x = i, the groups side by side within 80 % of
/// the slot, each a bar between its two ends with its mark drawn across it in black, and an
/// optional dashed horizontal reference line (value, label).
pub(crate) fn draw_spans<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    x_label: &str,
    y_label: &str,
    categories: &[String],
    groups: &[Span],
    reference: Option<(f64, &str)>,
) -> Result<(), String> {
    let n = categories.len();
    let (mut ymin, mut ymax) = (0.0f64, 0.0f64);
    for g in groups {
        for &(a, b, m) in &g.ranges {
            for v in [Some(a), Some(b), m].into_iter().flatten() {
                ymin = ymin.min(v);
                ymax = ymax.max(v);
            }
        }
        for &(a, b) in g.whiskers.iter().flatten() {
            ymin = ymin.min(a.min(b));
            ymax = ymax.max(a.max(b));
        }
    }
    if let Some((v, _)) = reference {
        ymin = ymin.min(v);
        ymax = ymax.max(v);
    }
    let span = ymax - ymin;
    let yr = if span > 0.0 {
        (
            if ymin < 0.0 { ymin - 0.05 * span } else { 0.0 },
            if ymax > 0.0 { ymax + 0.05 * span } else { 0.0 },
        )
    } else {
        (0.0, 1.0)
    };
    let ty = ticks(yr.0, yr.1, N_TICKS);
    let y_area = y_area_width(area, &ty)?;
    let (pw, _) = plot_dims(area.dim_in_pixel(), y_area);
    let tick_style = font(TICK_PX);
    let mut widest = 0u32;
    for c in categories {
        widest = widest.max(area.estimate_text_size(c, &tick_style).map_err(re)?.0);
    }
    let rotate = widest as f64 + 8.0 > pw / n as f64;
    let x_area = if rotate {
        (widest + 24).min(area.dim_in_pixel().1 / 3)
    } else {
        X_AREA - AXIS_PX as u32 - 10
    } + if x_label.is_empty() {
        0
    } else {
        AXIS_PX as u32 + 14
    };
    let mut chart = ChartBuilder::on(area)
        .margin_top(M_TOP)
        .margin_right(M_RIGHT)
        .margin_left(M_LEFT)
        .margin_bottom(M_BOTTOM)
        .x_label_area_size(x_area)
        .y_label_area_size(y_area)
        .build_cartesian_2d(
            -0.5..(n as f64 - 0.5),
            TickedAxis::new(yr.0, yr.1, ty.values.clone()),
        )
        .map_err(re)?;
    let fy = ty.format;
    let fmt_y = move |v: &f64| fy.format(*v);
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .y_labels(ty.values.len())
        .y_label_formatter(&fmt_y)
        .y_desc(y_label)
        .label_style(font(TICK_PX))
        .axis_desc_style(font(AXIS_PX))
        .bold_line_style(GRID.stroke_width(1))
        .light_line_style(TRANSPARENT)
        .axis_style(AXIS.stroke_width(2))
        .set_all_tick_mark_size(6)
        .draw()
        .map_err(re)?;
    let g = groups.len().max(1) as f64;
    let slot = 0.8 / g;
    let across = |i: usize, k: usize| {
        let x0 = i as f64 - 0.4 + k as f64 * slot + 0.04 * slot;
        (x0, x0 + 0.92 * slot)
    };
    for (k, span) in groups.iter().enumerate() {
        for (i, w) in span.whiskers.iter().enumerate() {
            if let Some((a, b)) = *w {
                let (x0, x1) = across(i, k);
                let xm = 0.5 * (x0 + x1);
                let cap = 0.15 * (x1 - x0);
                for seg in [
                    [(xm, a), (xm, b)],
                    [(xm - cap, a), (xm + cap, a)],
                    [(xm - cap, b), (xm + cap, b)],
                ] {
                    chart
                        .draw_series(LineSeries::new(seg, AXIS.stroke_width(2)))
                        .map_err(re)?;
                }
            }
        }
        chart
            .draw_series(span.ranges.iter().enumerate().map(|(i, &(a, b, _))| {
                let (x0, x1) = across(i, k);
                Rectangle::new([(x0, a), (x1, b)], span.color.filled())
            }))
            .map_err(re)?;
        for (i, &(_, _, m)) in span.ranges.iter().enumerate() {
            if let Some(m) = m {
                let (x0, x1) = across(i, k);
                chart
                    .draw_series(LineSeries::new([(x0, m), (x1, m)], AXIS.stroke_width(3)))
                    .map_err(re)?;
            }
        }
    }
    if let Some((v, label)) = reference {
        let dash = 0.12;
        let mut x = -0.5;
        while x < n as f64 - 0.5 {
            let x1 = (x + dash).min(n as f64 - 0.5);
            chart
                .draw_series(LineSeries::new([(x, v), (x1, v)], AXIS.stroke_width(2)))
                .map_err(re)?;
            x += 2.0 * dash;
        }
        let (px, py) = chart.backend_coord(&(n as f64 - 0.5, v));
        let (ax0, ay0) = area.get_base_pixel();
        area.draw(&Text::new(
            label.to_string(),
            (px - ax0 - 6, py - ay0 - 6),
            font(TICK_PX).pos(Pos::new(HPos::Right, VPos::Bottom)),
        ))
        .map_err(re)?;
    }
    if yr.0 < 0.0 {
        chart
            .draw_series(LineSeries::new(
                [(-0.5, 0.0), (n as f64 - 0.5, 0.0)],
                AXIS.stroke_width(1),
            ))
            .map_err(re)?;
    }
    let label_style = if rotate {
        tick_style
            .transform(FontTransform::Rotate270)
            .pos(Pos::new(HPos::Right, VPos::Center))
    } else {
        tick_style.pos(Pos::new(HPos::Center, VPos::Top))
    };
    let pa = chart.plotting_area().strip_coord_spec();
    let (_, ph) = pa.dim_in_pixel();
    let (ax0, ay0) = area.get_base_pixel();
    let y = (pa.get_base_pixel().1 - ay0) + ph as i32 + 10;
    for (i, c) in categories.iter().enumerate() {
        let (x, _) = chart.backend_coord(&(i as f64, yr.0));
        let x = x - ax0;
        area.draw(&Text::new(c.clone(), (x, y), label_style.clone()))
            .map_err(re)?;
    }
    if !x_label.is_empty() {
        let (pw, _) = pa.dim_in_pixel();
        let (_, ah) = area.dim_in_pixel();
        let x = pa.get_base_pixel().0 - ax0 + pw as i32 / 2;
        area.draw(&Text::new(
            x_label.to_string(),
            (x, ah as i32 - M_BOTTOM as i32 - 4),
            font(AXIS_PX).pos(Pos::new(HPos::Center, VPos::Bottom)),
        ))
        .map_err(re)?;
    }
    frame(&pa)
}
