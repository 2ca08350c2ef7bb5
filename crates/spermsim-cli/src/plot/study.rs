//! The figures and videos of the fifteen-cell study (`spermsim study`): the Fig. 7 analog (a
//! grid of bar charts, one bar per cell model), the prediction-error figure (log-scale bars and
//! curves), the side-by-side swimming video (Video S1 analog: one co-moving tile per cell) as
//! GIF and MP4, and MP4 of any single-view animation.
//!
//! # Why a module of its own
//! The generic functions of [`crate::plot`] colour items by their position in one slice. A study
//! figure instead has *models* with a fixed identity — id, legend label and colour — that must
//! look the same in every panel of every figure: a bar for model `E` is model E's colour in
//! each of Fig. 7's panels, in the prediction-error bars and curves, and in its video tile.
//! [`ModelStyle`] carries that identity and every function here takes the list of models once.
//!
//! # Conventions (in addition to those of [`crate::plot`])
//! - Every figure has a legend column naming each model (`"A normal"`), whatever their number.
//! - Bar panels put the model ids (`A`, `B`, …) under the bars, so fifteen models stay legible;
//!   the legend maps ids to names.
//! - Where two or more series share a panel, they are told apart by a row of swatches under
//!   the panel title (fill and outline for bars, solid / dashed / dotted for curves), not by
//!   colour, which is the model's.
//! - Logarithmic axes have a tick at every decade (every second or third when there are many)
//!   and minor ticks at 2–9 × 10^k when the decades are one tick apart;
//!   values ≤ 0 cannot be shown on them and are drawn as a hollow circle at the axis floor,
//!   with a note under the panel naming them.
//! - Videos are GIFs (always) and MP4s (when `ffmpeg` is on the `PATH`; see [`find_ffmpeg`]).
//!   GIF frames are rendered and LZW-compressed in parallel with rayon, then written in order.

use super::panels::{
    self, frame, Entry, Swatch, TickedAxis, M_BOTTOM, M_LEFT, M_RIGHT, M_TOP, N_TICKS,
};
use super::render::{self, changed_rect, make_parent, re, Scene};
use super::style::{self, rgb, AXIS, AXIS_PX, CAPTION_PX, GRID, PANE_EDGE, TEXT, TICK_PX};
use super::{Curve3, PlotError, Projection, Rgb};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use rayon::prelude::*;
use std::ffi::OsStr;
use std::path::{Path, PathBuf};

/// Size of the Fig. 7 analog (pixels / SVG user units): room for a 3 × 3 grid of bar panels of
/// fifteen bars each and the legend.
pub const KINETICS_SIZE: (u32, u32) = (1800, 1400);
/// Size of the prediction-error figure.
pub const PREDICTION_SIZE: (u32, u32) = (1800, 1300);
/// Tiles per row of the tiled video.
pub const TILE_COLUMNS: usize = 5;
/// Size of one tile of the tiled video (pixels): a label row over a square co-moving view.
pub const TILE_SIZE: (u32, u32) = (236, 262);
const TILE_LABEL_H: u32 = 30;
const TILE_VIEW: u32 = 224;
const TILE_HEADER_H: u32 = 56;
const TILE_MARGIN: u32 = 10;

/// Forward (dark grey) and lateral (light grey) bars of the grouped panel of
/// [`kinetics_figure`]: greys, so that they cannot be mistaken for the models' colours.
pub const GROUPED_COLORS: [Rgb; 2] = [[0x3a, 0x3a, 0x3a], [0xb0, 0xb0, 0xb0]];

/// Colour of the models other than the highlighted one in the prediction-error curves.
pub const OTHER_MODELS_GREY: Rgb = [0xbd, 0xbd, 0xbd];

/// Colour of the raw head paths under the beat-averaged ones in the offset-paths figure.
pub const RAW_PATH_GREY: Rgb = [0xa8, 0xa8, 0xa8];

/// One model in a study figure: id (`"A"`), legend label (`"A normal"`), colour
/// (`palette_color(i)`).
#[derive(Debug, Clone)]
pub struct ModelStyle {
    /// Short id written under the bars.
    pub id: String,
    /// Legend text.
    pub label: String,
    /// Colour of the model's bars, curves and video tile.
    pub color: Rgb,
}

/// One labelled bar panel: title (`"(a) maximum amplitude"`), unit axis label (`"µm"`), one
/// value per model.
#[derive(Debug, Clone)]
pub struct BarPanel {
    /// Panel title.
    pub title: String,
    /// Y axis label with its unit.
    pub y_label: String,
    /// One value per model, in model order.
    pub values: Vec<f64>,
}

/// What one cell of the tiled video shows at one frame, in µm (lab frame).
#[derive(Debug, Clone, Default)]
pub struct TileLines {
    /// Polylines of the cell (flagellar centreline, head outline, …), drawn in the model's
    /// colour.
    pub lines: Vec<Vec<[f64; 3]>>,
    /// The head's path so far, drawn in a light tint of the model's colour.
    pub trail: Vec<[f64; 3]>,
    /// Centre of the tile's view (usually the head centroid at this frame).
    pub centre: [f64; 3],
}

// ---------------------------------------------------------------------------------------------
// Validation.

fn check_models(models: &[ModelStyle]) -> Result<(), PlotError> {
    if models.is_empty() {
        return Err(PlotError::Empty("no model to plot".into()));
    }
    Ok(())
}

fn check_values(what: &str, values: &[f64], n_models: usize) -> Result<(), PlotError> {
    if values.len() != n_models {
        return Err(PlotError::Invalid(format!(
            "{what} has {} values for {n_models} models",
            values.len()
        )));
    }
    for (i, v) in values.iter().enumerate() {
        if !v.is_finite() {
            return Err(PlotError::NonFinite {
                what: what.to_string(),
                index: i,
            });
        }
    }
    Ok(())
}

fn check_points3(what: &str, pts: &[[f64; 3]]) -> Result<(), PlotError> {
    for (k, p) in pts.iter().enumerate() {
        if !p.iter().all(|v| v.is_finite()) {
            return Err(PlotError::NonFinite {
                what: what.to_string(),
                index: k,
            });
        }
    }
    Ok(())
}

fn model_legend(models: &[ModelStyle]) -> Vec<Entry> {
    models
        .iter()
        .map(|m| (m.label.clone(), rgb(m.color), Swatch::Block))
        .collect()
}

/// `c` blended towards white by `t` (0 = `c`, 1 = white).
fn tint(c: Rgb, t: f64) -> Rgb {
    c.map(|v| (v as f64 + (255.0 - v as f64) * t).round() as u8)
}

// ---------------------------------------------------------------------------------------------
// Text helpers.

/// Regular text of `px` pixels, shrunk so that `text` is at most `max_w` pixels wide.
fn fitted<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    px: f64,
    max_w: f64,
    bold: bool,
) -> Result<TextStyle<'static>, String> {
    let mk = |p: f64| {
        if bold {
            panels::bold(p)
        } else {
            panels::font(p)
        }
    };
    let w = area.estimate_text_size(text, &mk(px)).map_err(re)?.0 as f64;
    if w <= max_w || w == 0.0 {
        return Ok(mk(px));
    }
    Ok(mk((px * max_w / w).max(10.0)))
}

/// Smallest size a caption is shrunk to; beyond that it is shortened with an ellipsis.
const MIN_CAPTION_PX: f64 = 21.0;

/// `area` under a caption of at most [`CAPTION_PX`], shrunk to fit the area's width (down to
/// [`MIN_CAPTION_PX`], then shortened with "…" so that it never runs into a neighbour).
fn captioned<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    caption: &str,
) -> Result<DrawingArea<DB, Shift>, String> {
    let (w, _) = area.dim_in_pixel();
    let max_w = w as f64 - 20.0;
    let mut style = fitted(area, caption, CAPTION_PX, max_w, false)?;
    let mut text = caption.to_string();
    if style.font.get_size() < MIN_CAPTION_PX {
        style = panels::font(MIN_CAPTION_PX);
        let mut chars: Vec<char> = caption.chars().collect();
        while chars.len() > 1 {
            chars.pop();
            let t: String = chars.iter().collect::<String>().trim_end().to_string() + "…";
            if area.estimate_text_size(&t, &style).map_err(re)?.0 as f64 <= max_w {
                text = t;
                break;
            }
        }
    }
    area.titled(&text, style).map_err(re)
}

/// Label of the decade 10^k on a logarithmic axis: always `10` with a superscript exponent
/// (`10⁻³`, `10⁰`, `10⁴`), so that the labels of one axis never mix two notations.
pub fn decade_label(k: i32) -> String {
    const SUP: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::from("10");
    if k < 0 {
        s.push('⁻');
    }
    for d in k.unsigned_abs().to_string().bytes() {
        s.push(SUP[(d - b'0') as usize]);
    }
    s
}

/// A y axis: its range (in log10 units when logarithmic), labelled ticks and base of the bars.
struct YAxis {
    lo: f64,
    hi: f64,
    ticks: Vec<(f64, String)>,
    log: bool,
}

impl YAxis {
    /// A linear axis through zero and the values, 5 % headroom.
    fn linear(values: impl Iterator<Item = f64>) -> Self {
        let (mut ymin, mut ymax) = (0.0f64, 0.0f64);
        for v in values {
            ymin = ymin.min(v);
            ymax = ymax.max(v);
        }
        let span = ymax - ymin;
        let (lo, hi) = if span > 0.0 {
            (
                if ymin < 0.0 { ymin - 0.05 * span } else { 0.0 },
                if ymax > 0.0 { ymax + 0.05 * span } else { 0.0 },
            )
        } else {
            (0.0, 1.0)
        };
        let t = style::ticks(lo, hi, N_TICKS);
        YAxis {
            lo,
            hi,
            ticks: t.values.iter().map(|&v| (v, t.format.format(v))).collect(),
            log: false,
        }
    }

    /// A logarithmic axis spanning whole decades around the positive values; one decade lower
    /// when some value is ≤ 0 (those are drawn at the floor).
    fn log(values: impl Iterator<Item = f64>) -> Self {
        let (mut pmin, mut pmax, mut nonpos) = (f64::MAX, f64::MIN, false);
        for v in values {
            if v > 0.0 {
                pmin = pmin.min(v);
                pmax = pmax.max(v);
            } else {
                nonpos = true;
            }
        }
        let (mut klo, mut khi) = if pmax >= pmin {
            (
                (pmin.log10() + 1e-9).floor() as i32,
                (pmax.log10() - 1e-9).ceil() as i32,
            )
        } else {
            (-3, 0)
        };
        if nonpos {
            klo -= 1;
        }
        if khi <= klo {
            khi = klo + 1;
        }
        let step = ((khi - klo) as usize).div_ceil(8).max(1) as i32;
        let ticks = (klo..=khi)
            .filter(|k| (k - klo) % step == 0)
            .map(|k| (k as f64, decade_label(k)))
            .collect();
        YAxis {
            lo: klo as f64,
            hi: khi as f64,
            ticks,
            log: true,
        }
    }

    /// Axis coordinate of a value (log10 on a log axis; ≤ 0 goes to the floor).
    fn at(&self, v: f64) -> f64 {
        if !self.log {
            v
        } else if v > 0.0 {
            v.log10().max(self.lo)
        } else {
            self.lo
        }
    }

    /// Where bars start.
    fn base(&self) -> f64 {
        if self.log {
            self.lo
        } else {
            0.0
        }
    }

    fn area_width<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<u32, String> {
        let style = panels::font(TICK_PX);
        let mut w = 0;
        for (_, s) in &self.ticks {
            w = w.max(area.estimate_text_size(s, &style).map_err(re)?.0);
        }
        Ok(w + 12 + AXIS_PX as u32 + 8)
    }

    fn axis(&self) -> TickedAxis {
        TickedAxis::new(self.lo, self.hi, self.ticks.iter().map(|t| t.0).collect())
    }

    fn label_of(&self, v: f64) -> String {
        self.ticks
            .iter()
            .min_by(|a, b| (a.0 - v).abs().total_cmp(&(b.0 - v).abs()))
            .map(|t| t.1.clone())
            .unwrap_or_default()
    }
}

// ---------------------------------------------------------------------------------------------
// Panels.

/// One bar: value, fill, optional outline.
#[derive(Clone, Copy, Debug)]
struct Bar {
    value: f64,
    fill: RGBColor,
    edge: Option<RGBColor>,
}

/// How a legend entry of an in-panel key row shows its series.
#[derive(Clone, Copy, Debug)]
enum Key {
    Block {
        fill: RGBColor,
        edge: Option<RGBColor>,
    },
    Line {
        dash: usize,
    },
}

/// Dash patterns (on, off, on, off … pixels) of curve series 0, 1, 2, 3.
const DASHES: [&[f64]; 4] = [&[], &[16.0, 9.0], &[3.0, 6.0], &[16.0, 6.0, 3.0, 6.0]];

/// Splits a pixel polyline into the dashes of pattern `dash`.
fn dashed(pts: &[(f64, f64)], dash: usize) -> Vec<Vec<(i32, i32)>> {
    let round = |p: (f64, f64)| (p.0.round() as i32, p.1.round() as i32);
    let pattern = DASHES[dash % DASHES.len()];
    if pattern.is_empty() || pts.len() < 2 {
        return vec![pts.iter().copied().map(round).collect()];
    }
    let mut out = Vec::new();
    let mut cur: Vec<(i32, i32)> = vec![round(pts[0])];
    let (mut k, mut left, mut on) = (0usize, pattern[0], true);
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = (b.0 - a.0).hypot(b.1 - a.1);
        let mut s = 0.0;
        while len - s > left {
            s += left;
            let p = (a.0 + (b.0 - a.0) * s / len, a.1 + (b.1 - a.1) * s / len);
            if on {
                cur.push(round(p));
                out.push(std::mem::take(&mut cur));
            } else {
                cur = vec![round(p)];
            }
            on = !on;
            k = (k + 1) % pattern.len();
            left = pattern[k];
        }
        left -= len - s;
        if on {
            cur.push(round(b));
        }
    }
    if on && cur.len() > 1 {
        out.push(cur);
    }
    out
}

/// Draws a centred row of key entries (swatch + text) across `area`.
fn draw_key_row<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, Key)],
) -> Result<(), String> {
    let style = panels::font(style::LEGEND_PX).pos(Pos::new(HPos::Left, VPos::Center));
    let (w, h) = area.dim_in_pixel();
    let sw = 40i32;
    let gap = 28i32;
    let mut widths = Vec::new();
    for (t, _) in entries {
        widths.push(area.estimate_text_size(t, &style).map_err(re)?.0 as i32);
    }
    let total: i32 =
        widths.iter().map(|tw| sw + 8 + tw).sum::<i32>() + gap * (entries.len() as i32 - 1).max(0);
    let mut x = ((w as i32 - total) / 2).max(4);
    let y = h as i32 / 2;
    for ((text, key), tw) in entries.iter().zip(&widths) {
        match *key {
            Key::Block { fill, edge } => {
                area.draw(&Rectangle::new(
                    [(x + 6, y - 9), (x + sw - 6, y + 9)],
                    fill.filled(),
                ))
                .map_err(re)?;
                if let Some(e) = edge {
                    area.draw(&Rectangle::new(
                        [(x + 6, y - 9), (x + sw - 6, y + 9)],
                        e.stroke_width(2),
                    ))
                    .map_err(re)?;
                }
            }
            Key::Line { dash } => {
                let pts = [(x as f64, y as f64), ((x + sw) as f64, y as f64)];
                for seg in dashed(&pts, dash) {
                    area.draw(&PathElement::new(seg, TEXT.stroke_width(3)))
                        .map_err(re)?;
                }
            }
        }
        area.draw(&Text::new(text.clone(), (x + sw + 8, y), style.clone()))
            .map_err(re)?;
        x += sw + 8 + tw + gap;
    }
    Ok(())
}

/// Draws a bar panel: one slot per model id, `bars[g][i]` the bar of group `g` for model `i`,
/// side by side within 80 % of the slot, from zero (linear) or the floor (log). Values ≤ 0 on a
/// log axis are drawn as hollow circles at the floor.
fn draw_bar_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    y_label: &str,
    ids: &[String],
    bars: &[Vec<Bar>],
    y: &YAxis,
) -> Result<(), String> {
    let n = ids.len();
    let y_area = y.area_width(area)?;
    let (pw, _) = panels::plot_dims(area.dim_in_pixel(), y_area);
    // Id labels, in order of preference: full size; shrunk to fit (down to 17 px); full size in
    // two staggered rows; rotated.
    let slot_px = pw / n as f64;
    let mut widest = 0u32;
    for c in ids {
        let w = area
            .estimate_text_size(c, &panels::font(TICK_PX))
            .map_err(re)?
            .0;
        widest = widest.max(w);
    }
    let wf = widest as f64 + 4.0;
    let (id_px, stagger, rotate) = if wf <= slot_px {
        (TICK_PX, false, false)
    } else if wf * 17.0 / TICK_PX <= slot_px {
        (TICK_PX * slot_px / wf, false, false)
    } else if wf <= 2.0 * slot_px {
        (TICK_PX, true, false)
    } else {
        (TICK_PX, false, true)
    };
    let tick_style = panels::font(id_px);
    let x_area = if rotate {
        (widest + 24).min(area.dim_in_pixel().1 / 3)
    } else if stagger {
        2 * TICK_PX as u32 + 22
    } else {
        TICK_PX as u32 + 18
    };
    let mut chart = ChartBuilder::on(area)
        .margin_top(M_TOP)
        .margin_right(M_RIGHT)
        .margin_left(M_LEFT)
        .margin_bottom(M_BOTTOM)
        .x_label_area_size(x_area)
        .y_label_area_size(y_area)
        .build_cartesian_2d(-0.5..(n as f64 - 0.5), y.axis())
        .map_err(re)?;
    let fmt_y = |v: &f64| y.label_of(*v);
    super::raster::note_axes("<categories>", y_label);
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .y_labels(y.ticks.len())
        .y_label_formatter(&fmt_y)
        .y_desc(y_label)
        .label_style(panels::font(TICK_PX))
        .axis_desc_style(panels::font(AXIS_PX))
        .bold_line_style(GRID.stroke_width(1))
        .light_line_style(TRANSPARENT)
        .axis_style(AXIS.stroke_width(2))
        .set_all_tick_mark_size(6)
        .draw()
        .map_err(re)?;
    let g = bars.len().max(1) as f64;
    let slot = 0.8 / g;
    let base = y.base();
    for (k, group) in bars.iter().enumerate() {
        for (i, b) in group.iter().enumerate() {
            let x0 = i as f64 - 0.4 + k as f64 * slot + 0.06 * slot;
            let x1 = x0 + 0.88 * slot;
            if y.log && b.value <= 0.0 {
                let c = b.edge.unwrap_or(b.fill);
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at((0.5 * (x0 + x1), base))
                            + Circle::new((0, -8), 5, c.stroke_width(2)),
                    ))
                    .map_err(re)?;
                continue;
            }
            let top = y.at(b.value);
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x0, base), (x1, top)],
                    b.fill.filled(),
                )))
                .map_err(re)?;
            if let Some(e) = b.edge {
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x0, base), (x1, top)],
                        e.stroke_width(2),
                    )))
                    .map_err(re)?;
            }
        }
    }
    if !y.log && y.lo < 0.0 {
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
    let yl = (pa.get_base_pixel().1 - ay0) + ph as i32 + 10;
    for (i, c) in ids.iter().enumerate() {
        let (x, _) = chart.backend_coord(&(i as f64, y.lo));
        let dy = if stagger && i % 2 == 1 {
            TICK_PX as i32 + 4
        } else {
            0
        };
        area.draw(&Text::new(
            c.clone(),
            (x - ax0, yl + dy),
            label_style.clone(),
        ))
        .map_err(re)?;
    }
    minor_log_ticks(&pa, y)?;
    frame(&pa)
}

/// Minor ticks of a logarithmic axis (2 … 9 × 10^k) on the left spine of the plotting
/// rectangle `pa`, when ticks are one decade apart.
fn minor_log_ticks<DB: DrawingBackend>(
    pa: &DrawingArea<DB, Shift>,
    y: &YAxis,
) -> Result<(), String> {
    if !y.log || y.ticks.len() < 2 || (y.ticks[1].0 - y.ticks[0].0) > 1.5 {
        return Ok(());
    }
    let (_, h) = pa.dim_in_pixel();
    let h = h as f64 - 1.0;
    for k in (y.lo as i32)..(y.hi as i32) {
        for m in 2..=9 {
            let v = k as f64 + (m as f64).log10();
            let py = (h * (y.hi - v) / (y.hi - y.lo)).round() as i32;
            pa.draw(&PathElement::new(
                vec![(0, py), (4, py)],
                AXIS.stroke_width(1),
            ))
            .map_err(re)?;
        }
    }
    Ok(())
}

/// One curve of a log-y panel: `(t, value)` points, colour, dash pattern index.
struct LogCurve {
    pts: Vec<(f64, f64)>,
    color: RGBColor,
    dash: usize,
}

/// Draws curves against a linear (or, with `log_x`, logarithmic: points at x ≤ 0 left out) x
/// axis and the logarithmic axis `y`.
fn draw_log_curves<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    x_label: &str,
    y_label: &str,
    curves: &[LogCurve],
    y: &YAxis,
    log_x: bool,
) -> Result<(), String> {
    let (mut x0, mut x1) = (f64::MAX, f64::MIN);
    for c in curves {
        for p in &c.pts {
            if log_x && p.0 <= 0.0 {
                continue;
            }
            x0 = x0.min(p.0);
            x1 = x1.max(p.0);
        }
    }
    let x_log_axis = log_x.then(|| {
        YAxis::log(
            curves
                .iter()
                .flat_map(|c| c.pts.iter().map(|p| p.0))
                .filter(|x| *x > 0.0),
        )
    });
    let tx = match &x_log_axis {
        Some(_) => style::ticks(0.0, 1.0, N_TICKS),
        None => {
            let xr = panels::pad_range(x0, x1, 0.02);
            style::ticks(xr.0, xr.1, N_TICKS)
        }
    };
    let x_axis = match &x_log_axis {
        Some(a) => a.axis(),
        None => {
            let xr = panels::pad_range(x0, x1, 0.02);
            TickedAxis::new(xr.0, xr.1, tx.values.clone())
        }
    };
    let x_at = |v: f64| if log_x { v.log10() } else { v };
    let fx = tx.format;
    let nx = match &x_log_axis {
        Some(a) => a.ticks.len(),
        None => tx.values.len(),
    };
    let y_area = y.area_width(area)?;
    let mut chart = ChartBuilder::on(area)
        .margin_top(M_TOP)
        .margin_right(M_RIGHT)
        .margin_left(M_LEFT)
        .margin_bottom(M_BOTTOM)
        .x_label_area_size(panels::X_AREA)
        .y_label_area_size(y_area)
        .build_cartesian_2d(x_axis, y.axis())
        .map_err(re)?;
    let fmt_x = |v: &f64| match &x_log_axis {
        Some(a) => a.label_of(*v),
        None => fx.format(*v),
    };
    let fmt_y = |v: &f64| y.label_of(*v);
    super::raster::note_axes(x_label, y_label);
    chart
        .configure_mesh()
        .x_labels(nx)
        .y_labels(y.ticks.len())
        .x_label_formatter(&fmt_x)
        .y_label_formatter(&fmt_y)
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(panels::font(TICK_PX))
        .axis_desc_style(panels::font(AXIS_PX))
        .bold_line_style(GRID.stroke_width(1))
        .light_line_style(TRANSPARENT)
        .axis_style(AXIS.stroke_width(2))
        .set_all_tick_mark_size(6)
        .draw()
        .map_err(re)?;
    let pa = chart.plotting_area().strip_coord_spec();
    let (bx, by) = pa.get_base_pixel();
    for c in curves {
        let px: Vec<(f64, f64)> = c
            .pts
            .iter()
            .filter(|p| !log_x || p.0 > 0.0)
            .map(|&(t, v)| {
                let (x, yy) = chart.backend_coord(&(x_at(t), y.at(v)));
                ((x - bx) as f64, (yy - by) as f64)
            })
            .collect();
        for seg in dashed(&px, c.dash) {
            pa.draw(&PathElement::new(seg, c.color.stroke_width(3)))
                .map_err(re)?;
        }
    }
    minor_log_ticks(&pa, y)?;
    frame(&pa)
}

/// A note line at the bottom of `area` (left-aligned).
fn draw_note<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, note: &str) -> Result<(), String> {
    let (w, _) = area.dim_in_pixel();
    let style = fitted(area, note, TICK_PX, w as f64 - 30.0, false)?
        .pos(Pos::new(HPos::Left, VPos::Center));
    area.draw(&Text::new(note.to_string(), (20, 14), style))
        .map_err(re)
}

// ---------------------------------------------------------------------------------------------
// Fig. 7 analog.

/// Title, y label and the two named series of the grouped panel.
type GroupedOwned = (String, String, [(String, Vec<f64>); 2]);

struct Kinetics {
    title: String,
    ids: Vec<String>,
    colors: Vec<RGBColor>,
    legend: Vec<Entry>,
    panels: Vec<BarPanel>,
    grouped: Option<GroupedOwned>,
}

/// Rows and columns of a grid of `n` panels: one row up to three, then as square as possible.
fn grid(n: usize) -> (usize, usize) {
    if n <= 3 {
        return (1, n.max(1));
    }
    let cols = (n as f64).sqrt().ceil() as usize;
    (n.div_ceil(cols), cols)
}

impl Scene for Kinetics {
    fn size(&self) -> (u32, u32) {
        KINETICS_SIZE
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let body = super::body_and_legend(root, &self.title, &self.legend)?;
        let n = self.panels.len() + usize::from(self.grouped.is_some());
        let cells = body.split_evenly(grid(n));
        for (p, cell) in self.panels.iter().zip(&cells) {
            let area = captioned(cell, &p.title)?.margin(0, 0, 0, 8);
            let bars = vec![self
                .colors
                .iter()
                .zip(&p.values)
                .map(|(&c, &v)| Bar {
                    value: v,
                    fill: c,
                    edge: None,
                })
                .collect::<Vec<_>>()];
            let y = YAxis::linear(p.values.iter().copied());
            draw_bar_panel(&area, &p.y_label, &self.ids, &bars, &y)?;
        }
        if let Some((title, y_label, series)) = &self.grouped {
            let cell = &cells[self.panels.len()];
            let area = captioned(cell, title)?.margin(0, 0, 0, 8);
            let (keys, plot) = area.split_vertically(34);
            let colors = GROUPED_COLORS.map(rgb);
            let entries: Vec<(String, Key)> = series
                .iter()
                .zip(colors)
                .map(|((name, _), c)| {
                    (
                        name.clone(),
                        Key::Block {
                            fill: c,
                            edge: None,
                        },
                    )
                })
                .collect();
            draw_key_row(&keys, &entries)?;
            let bars: Vec<Vec<Bar>> = series
                .iter()
                .zip(colors)
                .map(|((_, vals), c)| {
                    vals.iter()
                        .map(|&v| Bar {
                            value: v,
                            fill: c,
                            edge: None,
                        })
                        .collect()
                })
                .collect();
            let y = YAxis::linear(series.iter().flat_map(|s| s.1.iter().copied()));
            draw_bar_panel(&plot, y_label, &self.ids, &bars, &y)?;
        }
        Ok(())
    }
}

/// The grouped panel of [`kinetics_figure`]: title, y label, and two named series of one value
/// per model (e.g. forward and lateral momentum).
pub type GroupedPanel<'a> = (&'a str, &'a str, (&'a str, &'a [f64]), (&'a str, &'a [f64]));

/// Fig. 7 analog: a grid of bar panels (one bar per model, coloured by model, x tick labels =
/// ids), plus a last grouped panel comparing two series per model (forward red vs lateral blue
/// momentum, with its own key) if `grouped` is `Some((title, y_label, (name1, values1), (name2,
/// values2)))`. Writes `stem.png` and `stem.svg` ([`KINETICS_SIZE`], a 3 × 3 grid for 7–9
/// panels) with a legend mapping ids to labels.
pub fn kinetics_figure(
    stem: &Path,
    title: &str,
    models: &[ModelStyle],
    panels: &[BarPanel],
    grouped: Option<GroupedPanel<'_>>,
) -> Result<Vec<PathBuf>, PlotError> {
    check_models(models)?;
    if panels.is_empty() && grouped.is_none() {
        return Err(PlotError::Empty("kinetics figure has no panel".into()));
    }
    for p in panels {
        check_values(&format!("panel `{}`", p.title), &p.values, models.len())?;
    }
    let grouped = match grouped {
        Some((t, yl, (n1, v1), (n2, v2))) => {
            check_values(&format!("panel `{t}` series `{n1}`"), v1, models.len())?;
            check_values(&format!("panel `{t}` series `{n2}`"), v2, models.len())?;
            Some((
                t.to_string(),
                yl.to_string(),
                [(n1.to_string(), v1.to_vec()), (n2.to_string(), v2.to_vec())],
            ))
        }
        None => None,
    };
    let scene = Kinetics {
        title: title.to_string(),
        ids: models.iter().map(|m| m.id.clone()).collect(),
        colors: models.iter().map(|m| rgb(m.color)).collect(),
        legend: model_legend(models),
        panels: panels.to_vec(),
        grouped,
    };
    render::write_png_svg(stem, &scene)
}

// ---------------------------------------------------------------------------------------------
// Prediction-error figure.

/// One curve of the prediction-error figure: model index, `(t_s, distance_um)` points, series
/// name.
pub type ErrorCurve = (usize, Vec<(f64, f64)>, String);

struct Prediction {
    title: String,
    ids: Vec<String>,
    legend: Vec<Entry>,
    series_names: Vec<String>,
    bars: Vec<Vec<Bar>>,
    floored: Vec<String>,
    curve_names: Vec<String>,
    curves: Vec<LogCurve>,
    labels: PredictionLabels,
}

/// Captions and axis labels of the prediction-error figure, and whether its time axis is
/// logarithmic.
#[derive(Debug, Clone)]
pub struct PredictionLabels {
    /// Caption of the bar panel.
    pub bars_caption: String,
    /// Y label of the bar panel.
    pub bars_y: String,
    /// Caption of the curve panel.
    pub curves_caption: String,
    /// X label of the curve panel.
    pub curves_x: String,
    /// Y label of the curve panel.
    pub curves_y: String,
    /// Logarithmic time axis (points at t ≤ 0 left out).
    pub log_x: bool,
    /// Draw only this model's curves in its colour and every other model's thin and grey
    /// underneath (fifteen coloured curves on one panel cannot be told apart); `None`: all in
    /// their colours.
    pub highlight: Option<usize>,
}

impl Default for PredictionLabels {
    fn default() -> Self {
        PredictionLabels {
            bars_caption: "end-point distance from the direct simulation".into(),
            bars_y: "end-point distance (µm)".into(),
            curves_caption: "distance from the direct simulation over time".into(),
            curves_x: "t (s)".into(),
            curves_y: "distance (µm)".into(),
            log_x: false,
            highlight: None,
        }
    }
}

/// Fill and outline of series `k` of `n` in a model's colour: the first solid, the others
/// increasingly light tints outlined in the model's colour.
fn series_look(c: Rgb, k: usize, n: usize) -> (RGBColor, Option<RGBColor>) {
    if k == 0 {
        return (rgb(c), None);
    }
    let t = 0.55 + 0.35 * (k - 1) as f64 / (n.max(3) - 2) as f64;
    (rgb(tint(c, t)), Some(rgb(c)))
}

impl Scene for Prediction {
    fn size(&self) -> (u32, u32) {
        PREDICTION_SIZE
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let body = super::body_and_legend(root, &self.title, &self.legend)?;
        let (_, h) = body.dim_in_pixel();
        let (top, bottom) = if self.curves.is_empty() {
            (body.clone(), None)
        } else {
            let (a, b) = body.split_vertically((h as f64 * 0.52) as u32);
            (a, Some(b))
        };
        let caption = if bottom.is_some() {
            format!("(a) {}", self.labels.bars_caption)
        } else {
            self.labels.bars_caption.clone()
        };
        let area = captioned(&top, &caption)?.margin(0, 0, 0, 8);
        let (keys, rest) = area.split_vertically(34);
        let grey = [0x50, 0x50, 0x50];
        let entries: Vec<(String, Key)> = self
            .series_names
            .iter()
            .enumerate()
            .map(|(k, s)| {
                let (fill, edge) = series_look(grey, k, self.series_names.len());
                (s.clone(), Key::Block { fill, edge })
            })
            .collect();
        draw_key_row(&keys, &entries)?;
        let plot = if self.floored.is_empty() {
            rest
        } else {
            let (_, rh) = rest.dim_in_pixel();
            let (plot, note) = rest.split_vertically(rh - 30);
            draw_note(
                &note,
                &format!(
                    "○ = distance ≤ 0 (no error), drawn at the axis floor: {}",
                    self.floored.join(", ")
                ),
            )?;
            plot
        };
        let y = YAxis::log(self.bars.iter().flatten().map(|b| b.value));
        draw_bar_panel(&plot, &self.labels.bars_y, &self.ids, &self.bars, &y)?;
        if let Some(bottom) = bottom {
            let area = captioned(&bottom, &format!("(b) {}", self.labels.curves_caption))?
                .margin(0, 0, 0, 8);
            let (keys, plot) = area.split_vertically(34);
            let entries: Vec<(String, Key)> = self
                .curve_names
                .iter()
                .enumerate()
                .map(|(k, s)| (s.clone(), Key::Line { dash: k }))
                .collect();
            draw_key_row(&keys, &entries)?;
            let y = YAxis::log(self.curves.iter().flat_map(|c| c.pts.iter().map(|p| p.1)));
            draw_log_curves(
                &plot,
                &self.labels.curves_x,
                &self.labels.curves_y,
                &self.curves,
                &y,
                self.labels.log_x,
            )?;
        }
        Ok(())
    }
}

/// Prediction-error figure: for each model, grouped bars of the end-point distance (µm) of the
/// predictions in `series` (e.g. `("polynomial (paper §6.4)", d)`, `("screw composition", d)`)
/// from the direct simulation, on a logarithmic y axis (values ≤ 0 drawn at the axis floor and
/// noted); and, if `curves` is non-empty, a second panel of distance against time, one curve
/// per entry `(model index, [(t_s, distance_um)], series name)` in the model's colour, dashed
/// by series name (order of first appearance), log y. Writes `stem.png` and `stem.svg`
/// ([`PREDICTION_SIZE`]).
pub fn prediction_error_figure(
    stem: &Path,
    title: &str,
    models: &[ModelStyle],
    series: &[(&str, Vec<f64>)],
    curves: &[ErrorCurve],
) -> Result<Vec<PathBuf>, PlotError> {
    prediction_error_figure_with(
        stem,
        title,
        models,
        series,
        curves,
        &PredictionLabels::default(),
    )
}

/// [`prediction_error_figure`] with other captions and axis labels, and optionally a
/// logarithmic time axis.
pub fn prediction_error_figure_with(
    stem: &Path,
    title: &str,
    models: &[ModelStyle],
    series: &[(&str, Vec<f64>)],
    curves: &[ErrorCurve],
    labels: &PredictionLabels,
) -> Result<Vec<PathBuf>, PlotError> {
    check_models(models)?;
    if series.is_empty() {
        return Err(PlotError::Empty(
            "prediction-error figure has no series".into(),
        ));
    }
    for (name, vals) in series {
        check_values(&format!("series `{name}`"), vals, models.len())?;
    }
    let mut curve_names: Vec<String> = Vec::new();
    let mut lc = Vec::new();
    for (i, (m, pts, name)) in curves.iter().enumerate() {
        if *m >= models.len() {
            return Err(PlotError::Invalid(format!(
                "curve {i} `{name}` refers to model {m} of {}",
                models.len()
            )));
        }
        if pts.is_empty() {
            return Err(PlotError::Empty(format!("curve {i} `{name}` has no point")));
        }
        for (k, p) in pts.iter().enumerate() {
            if !(p.0.is_finite() && p.1.is_finite()) {
                return Err(PlotError::NonFinite {
                    what: format!("curve {i} `{name}`"),
                    index: k,
                });
            }
        }
        let dash = match curve_names.iter().position(|n| n == name) {
            Some(d) => d,
            None => {
                curve_names.push(name.clone());
                curve_names.len() - 1
            }
        };
        let grey = labels.highlight.is_some_and(|h| h != *m);
        lc.push(LogCurve {
            pts: super::thin(pts),
            color: if grey {
                rgb(OTHER_MODELS_GREY)
            } else {
                rgb(models[*m].color)
            },
            dash,
        });
    }
    // The grey curves first, so that the highlighted ones lie on top.
    if labels.highlight.is_some() {
        lc.sort_by_key(|c| c.color != rgb(OTHER_MODELS_GREY));
    }
    let n = series.len();
    let bars: Vec<Vec<Bar>> = series
        .iter()
        .enumerate()
        .map(|(k, (_, vals))| {
            vals.iter()
                .zip(models)
                .map(|(&v, m)| {
                    let (fill, edge) = series_look(m.color, k, n);
                    Bar {
                        value: v,
                        fill,
                        edge,
                    }
                })
                .collect()
        })
        .collect();
    let mut floored = Vec::new();
    for (name, vals) in series {
        let ids: Vec<&str> = vals
            .iter()
            .zip(models)
            .filter(|(v, _)| **v <= 0.0)
            .map(|(_, m)| m.id.as_str())
            .collect();
        if !ids.is_empty() {
            floored.push(format!("{} ({name})", ids.join(" ")));
        }
    }
    let scene = Prediction {
        title: title.to_string(),
        ids: models.iter().map(|m| m.id.clone()).collect(),
        legend: model_legend(models),
        series_names: series.iter().map(|s| s.0.to_string()).collect(),
        bars,
        floored,
        curve_names,
        curves: lc,
        labels: labels.clone(),
    };
    render::write_png_svg(stem, &scene)
}

// ---------------------------------------------------------------------------------------------
// Tiled video (Video S1 analog).

/// Liang–Barsky: the part of segment `a`–`b` inside the rectangle `[x0, x1] × [y0, y1]`.
fn clip(a: (f64, f64), b: (f64, f64), r: (f64, f64, f64, f64)) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - r.0),
        (dx, r.1 - a.0),
        (-dy, a.1 - r.2),
        (dy, r.3 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    (t0 <= t1).then_some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

/// Clips a pixel polyline to a rectangle, returning the visible pieces.
fn clip_polyline(pts: &[(f64, f64)], r: (f64, f64, f64, f64)) -> Vec<Vec<(i32, i32)>> {
    let round = |p: (f64, f64)| (p.0.round() as i32, p.1.round() as i32);
    let mut out: Vec<Vec<(i32, i32)>> = Vec::new();
    let mut cur: Vec<(i32, i32)> = Vec::new();
    if pts.len() == 1 {
        let p = pts[0];
        if p.0 >= r.0 && p.0 <= r.1 && p.1 >= r.2 && p.1 <= r.3 {
            out.push(vec![round(p)]);
        }
        return out;
    }
    for w in pts.windows(2) {
        match clip(w[0], w[1], r) {
            Some((a, b)) => {
                let (ra, rb) = (round(a), round(b));
                if cur.last() != Some(&ra) {
                    if cur.len() > 1 {
                        out.push(std::mem::take(&mut cur));
                    }
                    cur = vec![ra];
                }
                cur.push(rb);
            }
            None => {
                if cur.len() > 1 {
                    out.push(std::mem::take(&mut cur));
                }
                cur.clear();
            }
        }
    }
    if cur.len() > 1 {
        out.push(cur);
    }
    out
}

/// A 1-2-5 length close to `x`, rounded down.
fn nice_below(x: f64) -> f64 {
    let p = 10f64.powf(x.log10().floor());
    [5.0, 2.0, 1.0]
        .iter()
        .map(|m| m * p)
        .find(|s| *s <= x * (1.0 + 1e-9))
        .unwrap_or(p)
}

fn format_length(v: f64) -> String {
    if v >= 1.0 {
        format!("{v:.0} µm")
    } else {
        let d = (-(v.log10()).floor()) as usize;
        format!("{v:.d$} µm")
    }
}

/// Pixel size of a tiled frame of `n` tiles.
pub fn tiled_frame_size(n: usize) -> (u32, u32) {
    let cols = n.clamp(1, TILE_COLUMNS) as u32;
    let rows = n.div_ceil(TILE_COLUMNS).max(1) as u32;
    (
        2 * TILE_MARGIN + cols * TILE_SIZE.0,
        TILE_HEADER_H + rows * TILE_SIZE.1 + TILE_MARGIN,
    )
}

struct Tiled<'a> {
    title: &'a str,
    models: &'a [ModelStyle],
    tiles: &'a [TileLines],
    caption: Option<&'a str>,
    span_um: f64,
}

impl Scene for Tiled<'_> {
    fn size(&self) -> (u32, u32) {
        tiled_frame_size(self.models.len())
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (w, _) = root.dim_in_pixel();
        let title_style = fitted(root, self.title, 32.0, w as f64 * 0.72, true)?
            .pos(Pos::new(HPos::Left, VPos::Center));
        root.draw(&Text::new(
            self.title.to_string(),
            (TILE_MARGIN as i32 + 6, TILE_HEADER_H as i32 / 2),
            title_style,
        ))
        .map_err(re)?;
        if let Some(c) = self.caption {
            let style = panels::font(CAPTION_PX).pos(Pos::new(HPos::Right, VPos::Center));
            root.draw(&Text::new(
                c.to_string(),
                (w as i32 - TILE_MARGIN as i32 - 6, TILE_HEADER_H as i32 / 2),
                style,
            ))
            .map_err(re)?;
        }
        let view = TILE_VIEW as f64;
        let ppu = view / self.span_um;
        let step = nice_below(self.span_um / 4.0);
        let small = panels::font(18.0).pos(Pos::new(HPos::Left, VPos::Bottom));
        for (c, (m, tile)) in self.models.iter().zip(self.tiles).enumerate() {
            let col = (c % TILE_COLUMNS) as u32;
            let row = (c / TILE_COLUMNS) as u32;
            let ox = (TILE_MARGIN + col * TILE_SIZE.0) as i32;
            let oy = (TILE_HEADER_H + row * TILE_SIZE.1) as i32;
            let vx = ox + ((TILE_SIZE.0 - TILE_VIEW) / 2) as i32;
            let vy = oy + TILE_LABEL_H as i32;
            let color = rgb(m.color);
            // Label: colour swatch and model name.
            root.draw(&Rectangle::new(
                [(vx, vy - 22), (vx + 14, vy - 8)],
                color.filled(),
            ))
            .map_err(re)?;
            let ls = fitted(root, &m.label, 21.0, view - 22.0, false)?
                .pos(Pos::new(HPos::Left, VPos::Center));
            root.draw(&Text::new(m.label.clone(), (vx + 20, vy - 15), ls))
                .map_err(re)?;
            // Co-moving view: lab grid lines at multiples of the scale-bar length.
            let (cx, cy) = (tile.centre[0], tile.centre[1]);
            let half = 0.5 * self.span_um;
            let to_px = |p: &[f64; 3]| {
                (
                    vx as f64 + view / 2.0 + (p[0] - cx) * ppu,
                    vy as f64 + view / 2.0 - (p[1] - cy) * ppu,
                )
            };
            let rect = (
                vx as f64,
                vx as f64 + view - 1.0,
                vy as f64,
                vy as f64 + view - 1.0,
            );
            let (kx0, kx1) = (
                ((cx - half) / step).ceil() as i64,
                ((cx + half) / step).floor() as i64,
            );
            for k in kx0..=kx1 {
                let x = (vx as f64 + view / 2.0 + (k as f64 * step - cx) * ppu).round() as i32;
                root.draw(&PathElement::new(
                    vec![(x, vy), (x, vy + TILE_VIEW as i32 - 1)],
                    GRID.stroke_width(1),
                ))
                .map_err(re)?;
            }
            let (ky0, ky1) = (
                ((cy - half) / step).ceil() as i64,
                ((cy + half) / step).floor() as i64,
            );
            for k in ky0..=ky1 {
                let y = (vy as f64 + view / 2.0 - (k as f64 * step - cy) * ppu).round() as i32;
                root.draw(&PathElement::new(
                    vec![(vx, y), (vx + TILE_VIEW as i32 - 1, y)],
                    GRID.stroke_width(1),
                ))
                .map_err(re)?;
            }
            let trail: Vec<(f64, f64)> = tile.trail.iter().map(to_px).collect();
            let trail_color = rgb(tint(m.color, 0.5));
            for piece in clip_polyline(&trail, rect) {
                root.draw(&PathElement::new(piece, trail_color.stroke_width(2)))
                    .map_err(re)?;
            }
            for line in &tile.lines {
                let px: Vec<(f64, f64)> = line.iter().map(to_px).collect();
                for piece in clip_polyline(&px, rect) {
                    root.draw(&PathElement::new(piece, color.stroke_width(2)))
                        .map_err(re)?;
                }
            }
            root.draw(&Rectangle::new(
                [
                    (vx, vy),
                    (vx + TILE_VIEW as i32 - 1, vy + TILE_VIEW as i32 - 1),
                ],
                PANE_EDGE.stroke_width(1),
            ))
            .map_err(re)?;
            // Scale bar, bottom left.
            let bar = (step * ppu).round() as i32;
            let (bx, by) = (vx + 10, vy + TILE_VIEW as i32 - 12);
            root.draw(&Rectangle::new(
                [(bx, by - 1), (bx + bar, by + 2)],
                TEXT.filled(),
            ))
            .map_err(re)?;
            root.draw(&Text::new(format_length(step), (bx, by - 4), small.clone()))
                .map_err(re)?;
        }
        Ok(())
    }
}

fn check_tiled(
    models: &[ModelStyle],
    frames: &[Vec<TileLines>],
    captions: &[String],
    tile_span_um: f64,
) -> Result<(), PlotError> {
    check_models(models)?;
    if frames.is_empty() {
        return Err(PlotError::Empty("tiled animation has no frames".into()));
    }
    if !captions.is_empty() && captions.len() != frames.len() {
        return Err(PlotError::Invalid(format!(
            "{} captions for {} frames",
            captions.len(),
            frames.len()
        )));
    }
    if !(tile_span_um.is_finite() && tile_span_um > 0.0) {
        return Err(PlotError::Invalid(format!(
            "tile_span_um = {tile_span_um}: must be a positive length"
        )));
    }
    for (f, tiles) in frames.iter().enumerate() {
        if tiles.len() != models.len() {
            return Err(PlotError::Invalid(format!(
                "frame {f} has {} tiles for {} models",
                tiles.len(),
                models.len()
            )));
        }
        for (c, t) in tiles.iter().enumerate() {
            let what = |part: &str| format!("frame {f} cell {c} ({}) {part}", models[c].id);
            check_points3(&what("centre"), &[t.centre])?;
            check_points3(&what("trail"), &t.trail)?;
            for (l, line) in t.lines.iter().enumerate() {
                check_points3(&what(&format!("line {l}")), line)?;
            }
        }
    }
    Ok(())
}

fn tiled_scenes<'a>(
    title: &'a str,
    models: &'a [ModelStyle],
    frames: &'a [Vec<TileLines>],
    captions: &'a [String],
    tile_span_um: f64,
) -> Vec<Tiled<'a>> {
    frames
        .iter()
        .enumerate()
        .map(|(f, tiles)| Tiled {
            title,
            models,
            tiles,
            caption: captions.get(f).map(String::as_str),
            span_um: tile_span_um,
        })
        .collect()
}

/// Video S1 analog: an endlessly looping GIF at `path` with one tile per cell (five columns,
/// three rows for fifteen; [`TILE_SIZE`] each), each tile a co-moving x–y view centred on that
/// cell's `centre` at that frame, `tile_span_um` wide, with light lab-frame grid lines (which
/// show the motion), a scale bar, the cell's polylines in the model's colour, its head trail in
/// a tint of it and the model's label; the frame's caption (e.g. `"t = 1.25 s"`) at the top
/// right. `frames[f][c]` is cell `c` at frame `f`; `captions` is empty or has one entry per
/// frame. `delay_ms` per frame, rounded up to GIF's 10 ms.
pub fn tiled_gif(
    path: &Path,
    title: &str,
    models: &[ModelStyle],
    frames: &[Vec<TileLines>],
    captions: &[String],
    tile_span_um: f64,
    delay_ms: u16,
) -> Result<PathBuf, PlotError> {
    check_tiled(models, frames, captions, tile_span_um)?;
    let scenes = tiled_scenes(title, models, frames, captions, tile_span_um);
    let colors: Vec<Rgb> = models.iter().map(|m| m.color).collect();
    write_gif_parallel(path, &scenes, &colors, delay_ms)
}

// ---------------------------------------------------------------------------------------------
// Parallel GIF encoding.

/// The fixed palette of a video: white, and black, the greys and every model colour each
/// blended with white in twelve steps (anti-aliased edges and text fall on these blends).
fn video_palette(colors: &[Rgb]) -> Vec<[u8; 3]> {
    let mut bases: Vec<Rgb> = vec![[0, 0, 0], [TEXT.0, TEXT.1, TEXT.2]];
    for c in [GRID, PANE_EDGE, AXIS] {
        bases.push([c.0, c.1, c.2]);
    }
    for c in colors.iter().chain(&GROUPED_COLORS) {
        if !bases.contains(c) {
            bases.push(*c);
        }
    }
    let mut pal = vec![[255u8; 3]];
    for b in bases {
        for k in 0..12 {
            let c = tint(b, k as f64 / 12.0);
            if !pal.contains(&c) {
                pal.push(c);
            }
        }
    }
    pal.truncate(256);
    pal
}

/// Nearest palette index of every pixel (white is index 0). Memoised in a direct-mapped cache
/// of 16 384 colours keyed by a multiplicative hash: frames have a few thousand distinct colours
/// (anti-aliased blends of the palette), so nearly every pixel is one table probe.
fn quantise(buf: &[u8], palette: &[[u8; 3]]) -> Vec<u8> {
    const BITS: u32 = 14;
    let mut keys = vec![u32::MAX; 1 << BITS];
    let mut vals = vec![0u8; 1 << BITS];
    buf.chunks_exact(3)
        .map(|p| {
            let c = [p[0], p[1], p[2]];
            if c == [255, 255, 255] {
                return 0;
            }
            let key = (c[0] as u32) << 16 | (c[1] as u32) << 8 | c[2] as u32;
            let slot = (key.wrapping_mul(0x9E37_79B1) >> (32 - BITS)) as usize;
            if keys[slot] == key {
                return vals[slot];
            }
            let d2 =
                |q: &[u8; 3]| -> i32 { (0..3).map(|k| (q[k] as i32 - c[k] as i32).pow(2)).sum() };
            let best = (0..palette.len())
                .min_by_key(|&i| d2(&palette[i]))
                .unwrap_or(0) as u8;
            keys[slot] = key;
            vals[slot] = best;
            best
        })
        .collect()
}

/// Frames rendered per parallel batch (bounds memory to a batch of index buffers).
const GIF_BATCH: usize = 24;

/// Writes `scenes` as an endlessly looping GIF. Frames are rendered, quantised and
/// LZW-compressed in parallel (batches of [`GIF_BATCH`]) and written in order; frames after
/// the first store only the rectangle that changed.
fn write_gif_parallel<S: Scene + Sync>(
    path: &Path,
    scenes: &[S],
    colors: &[Rgb],
    delay_ms: u16,
) -> Result<PathBuf, PlotError> {
    write_gif_palette(path, scenes, video_palette(colors), delay_ms)
}

/// [`write_gif_parallel`] with a given fixed palette (white first).
pub(crate) fn write_gif_palette<S: Scene + Sync>(
    path: &Path,
    scenes: &[S],
    palette: Vec<[u8; 3]>,
    delay_ms: u16,
) -> Result<PathBuf, PlotError> {
    let (w, h) = scenes
        .first()
        .map(|s| s.size())
        .ok_or_else(|| PlotError::Empty("animation has no frames".into()))?;
    if w > u16::MAX as u32 || h > u16::MAX as u32 {
        return Err(PlotError::Invalid(format!(
            "GIF frame {w} × {h} px too large"
        )));
    }
    make_parent(path)?;
    let flat: Vec<u8> = palette.iter().flatten().copied().collect();
    let fail = |e: gif::EncodingError| PlotError::Render {
        path: path.to_path_buf(),
        why: e.to_string(),
    };
    let io = |source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    };
    let tmp = partial_path(path);
    let file = std::fs::File::create(&tmp).map_err(io)?;
    let result = (|| {
        let mut enc = gif::Encoder::new(std::io::BufWriter::new(file), w as u16, h as u16, &flat)
            .map_err(fail)?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(fail)?;
        let delay_cs = delay_ms.div_ceil(10).max(1);
        let (wu, hu) = (w as usize, h as usize);
        let mut prev: Option<Vec<u8>> = None;
        for batch in scenes.chunks(GIF_BATCH) {
            let idx: Vec<Vec<u8>> = batch
                .par_iter()
                .map(|s| Ok(quantise(&render::render_rgb(s, path)?, &palette)))
                .collect::<Result<_, PlotError>>()?;
            let encoded: Vec<gif::Frame<'static>> = (0..idx.len())
                .into_par_iter()
                .map(|k| {
                    let before = if k == 0 {
                        prev.as_ref()
                    } else {
                        Some(&idx[k - 1])
                    };
                    let (x0, y0, x1, y1) = match before {
                        Some(p) => changed_rect(&idx[k], p, wu, hu),
                        None => (0, 0, wu, hu),
                    };
                    let mut sub = Vec::with_capacity((x1 - x0) * (y1 - y0));
                    for y in y0..y1 {
                        sub.extend_from_slice(&idx[k][y * wu + x0..y * wu + x1]);
                    }
                    let mut frame = gif::Frame {
                        left: x0 as u16,
                        top: y0 as u16,
                        width: (x1 - x0) as u16,
                        height: (y1 - y0) as u16,
                        delay: delay_cs,
                        dispose: gif::DisposalMethod::Keep,
                        buffer: std::borrow::Cow::Owned(sub),
                        ..gif::Frame::default()
                    };
                    frame.make_lzw_pre_encoded();
                    frame
                })
                .collect();
            for frame in &encoded {
                enc.write_lzw_pre_encoded_frame(frame).map_err(fail)?;
            }
            prev = idx.into_iter().last();
        }
        enc.into_inner().map_err(fail)?;
        Ok(())
    })();
    finish_partial(&tmp, path, result)
}

/// `dir/.name.partial.ext` beside `path` (the extension kept, so tools infer the format).
fn partial_path(path: &Path) -> PathBuf {
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.partial{ext}"))
}

/// Renames `tmp` to `path` on success, removes it on failure.
fn finish_partial(
    tmp: &Path,
    path: &Path,
    result: Result<(), PlotError>,
) -> Result<PathBuf, PlotError> {
    match result {
        Ok(()) => {
            std::fs::rename(tmp, path).map_err(|source| PlotError::Io {
                path: path.to_path_buf(),
                source,
            })?;
            Ok(path.to_path_buf())
        }
        Err(e) => {
            let _ = std::fs::remove_file(tmp);
            Err(e)
        }
    }
}

// ---------------------------------------------------------------------------------------------
// MP4 through ffmpeg.

/// The `ffmpeg` executable on the search path `path_var` (the value of `PATH`), if any: the
/// first directory holding an executable file `ffmpeg` (`ffmpeg.exe` on Windows).
pub fn find_ffmpeg(path_var: Option<&OsStr>) -> Option<PathBuf> {
    let name = if cfg!(windows) {
        "ffmpeg.exe"
    } else {
        "ffmpeg"
    };
    std::env::split_paths(path_var?)
        .filter(|d| !d.as_os_str().is_empty())
        .map(|d| d.join(name))
        .find(|p| is_executable(p))
}

#[cfg(unix)]
fn is_executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(p).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

#[cfg(not(unix))]
fn is_executable(p: &Path) -> bool {
    p.is_file()
}

/// The `ffmpeg` of the current `PATH`.
fn ffmpeg_on_path() -> Option<PathBuf> {
    find_ffmpeg(std::env::var_os("PATH").as_deref())
}

fn write_png_fast(path: &Path, w: u32, h: u32, buf: &[u8]) -> Result<(), PlotError> {
    let file = std::fs::File::create(path).map_err(|source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::Fast);
    let fail = |e: png::EncodingError| PlotError::Render {
        path: path.to_path_buf(),
        why: e.to_string(),
    };
    let mut writer = enc.write_header().map_err(fail)?;
    writer.write_image_data(buf).map_err(fail)?;
    writer.finish().map_err(fail)
}

/// Renders `scenes` as `frame_00000.png …` into a scratch directory beside `path` and runs
/// `ffmpeg -y -nostdin -loglevel error -framerate F -i frame_%05d.png -pix_fmt yuv420p -preset
/// veryfast -vf pad=ceil(iw/2)*2:ceil(ih/2)*2 path` (`-preset veryfast` halves libx264's time
/// for these flat-coloured frames; other encoders ignore it). `Ok(None)`
/// without `ffmpeg`; an error with the tail of ffmpeg's stderr when it fails.
fn encode_mp4<S: Scene + Sync>(
    ffmpeg: Option<&Path>,
    path: &Path,
    scenes: &[S],
    fps: u32,
) -> Result<Option<PathBuf>, PlotError> {
    let Some(ffmpeg) = ffmpeg else {
        return Ok(None);
    };
    if fps == 0 {
        return Err(PlotError::Invalid("fps = 0: must be at least 1".into()));
    }
    make_parent(path)?;
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "video".into());
    let scratch = path.with_file_name(format!(".{name}.frames-{}", std::process::id()));
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |source| PlotError::Io { path: p, source }
    };
    if scratch.exists() {
        std::fs::remove_dir_all(&scratch).map_err(io(&scratch))?;
    }
    std::fs::create_dir_all(&scratch).map_err(io(&scratch))?;
    let tmp = partial_path(path);
    let result = (|| {
        scenes
            .par_iter()
            .enumerate()
            .try_for_each(|(f, s)| -> Result<(), PlotError> {
                let (w, h) = s.size();
                let png = scratch.join(format!("frame_{f:05}.png"));
                let buf = render::render_rgb(s, &png)?;
                write_png_fast(&png, w, h, &buf)
            })?;
        let out = std::process::Command::new(ffmpeg)
            .arg("-y")
            .arg("-nostdin")
            .args(["-loglevel", "error"])
            .args(["-framerate", &fps.to_string()])
            .arg("-i")
            .arg(scratch.join("frame_%05d.png"))
            .args(["-pix_fmt", "yuv420p"])
            .args(["-preset", "veryfast"])
            .args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
            .arg(&tmp)
            .output()
            .map_err(|e| PlotError::Render {
                path: path.to_path_buf(),
                why: format!("cannot run {}: {e}", ffmpeg.display()),
            })?;
        if !out.status.success() {
            let err = String::from_utf8_lossy(&out.stderr);
            let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
            let tail = lines[lines.len().saturating_sub(6)..].join(" | ");
            return Err(PlotError::Render {
                path: path.to_path_buf(),
                why: format!("{} failed ({}): {tail}", ffmpeg.display(), out.status),
            });
        }
        if !tmp.is_file() {
            return Err(PlotError::Render {
                path: path.to_path_buf(),
                why: format!("{} reported success but wrote no file", ffmpeg.display()),
            });
        }
        Ok(())
    })();
    let _ = std::fs::remove_dir_all(&scratch);
    finish_partial(&tmp, path, result).map(Some)
}

/// MP4 of the tiled video of [`tiled_gif`] when `ffmpeg` is on the `PATH`: the same frames as
/// PNGs in a scratch directory, then `ffmpeg -y -framerate fps -i frame_%05d.png -pix_fmt
/// yuv420p -vf pad=ceil(iw/2)*2:ceil(ih/2)*2 path`. `Ok(None)` when ffmpeg is not found (no
/// error); `Err` when it exists but fails (the tail of its stderr in the message).
pub fn tiled_mp4(
    path: &Path,
    title: &str,
    models: &[ModelStyle],
    frames: &[Vec<TileLines>],
    captions: &[String],
    tile_span_um: f64,
    fps: u32,
) -> Result<Option<PathBuf>, PlotError> {
    tiled_mp4_using(
        ffmpeg_on_path().as_deref(),
        path,
        title,
        models,
        frames,
        captions,
        tile_span_um,
        fps,
    )
}

/// [`tiled_mp4`] with an explicit ffmpeg executable (`None`: none available, `Ok(None)`).
pub fn tiled_mp4_using(
    ffmpeg: Option<&Path>,
    path: &Path,
    title: &str,
    models: &[ModelStyle],
    frames: &[Vec<TileLines>],
    captions: &[String],
    tile_span_um: f64,
    fps: u32,
) -> Result<Option<PathBuf>, PlotError> {
    check_tiled(models, frames, captions, tile_span_um)?;
    let scenes = tiled_scenes(title, models, frames, captions, tile_span_um);
    encode_mp4(ffmpeg, path, &scenes, fps)
}

/// MP4 of a single-view animation (the inputs of [`super::animate_gif_captioned`]) when
/// `ffmpeg` is on the `PATH`, with the rules of [`tiled_mp4`].
pub fn animation_mp4(
    path: &Path,
    title: &str,
    axis_labels: [&str; 3],
    frames: &[Vec<Curve3>],
    captions: &[String],
    view: Projection,
    fps: u32,
) -> Result<Option<PathBuf>, PlotError> {
    animation_mp4_using(
        ffmpeg_on_path().as_deref(),
        path,
        title,
        axis_labels,
        frames,
        captions,
        view,
        fps,
    )
}

/// [`animation_mp4`] with an explicit ffmpeg executable (`None`: none available, `Ok(None)`).
pub fn animation_mp4_using(
    ffmpeg: Option<&Path>,
    path: &Path,
    title: &str,
    axis_labels: [&str; 3],
    frames: &[Vec<Curve3>],
    captions: &[String],
    view: Projection,
    fps: u32,
) -> Result<Option<PathBuf>, PlotError> {
    let scenes = animation_scenes(title, axis_labels, frames, captions, view)?;
    encode_mp4(ffmpeg, path, &scenes, fps)
}

/// The frames of [`super::animate_gif_captioned`] and [`animation_mp4`]: validated (frames,
/// captions, finite points), one axis box over all frames, the first frame's legend.
pub(crate) fn animation_scenes(
    title: &str,
    axis_labels: [&str; 3],
    frames: &[Vec<Curve3>],
    captions: &[String],
    view: Projection,
) -> Result<Vec<super::Projections>, PlotError> {
    if frames.is_empty() {
        return Err(PlotError::Empty("animation has no frames".into()));
    }
    if !captions.is_empty() && captions.len() != frames.len() {
        return Err(PlotError::Invalid(format!(
            "{} captions for {} frames",
            captions.len(),
            frames.len()
        )));
    }
    for (f, curves) in frames.iter().enumerate() {
        super::check_curves(curves, &format!("frame {f}: ")).map_err(|e| match e {
            PlotError::Empty(_) => PlotError::Empty(format!("frame {f} has no point")),
            other => other,
        })?;
    }
    let bounds = super::Bounds3::of(frames.iter().flatten().map(|c| c.points.as_slice()))
        .ok_or_else(|| PlotError::Empty("animation has no point".into()))?;
    let first_legend = super::legend_of(frames[0].iter().enumerate().map(|(i, c)| {
        (
            c.label.as_str(),
            render::series_color(i, c.color),
            Swatch::Line,
        )
    }));
    Ok(frames
        .iter()
        .enumerate()
        .map(|(f, curves)| {
            let mut s = super::projections_scene(
                super::ANIMATION_SIZE,
                title,
                axis_labels,
                curves,
                &[view],
                true,
                bounds,
            );
            s.legend = first_legend.clone();
            s.note = captions.get(f).cloned();
            s
        })
        .collect())
}

// ---------------------------------------------------------------------------------------------
// Fig. 6 analog: offset paths.

/// Size of the offset-paths figure: two stacked panels of one row per model.
pub const OFFSET_PATHS_SIZE: (u32, u32) = (1500, 1500);

/// One model's path in one projection (µm): the raw head path and its average over one beat
/// period, drawn over it.
#[derive(Debug, Clone, Default)]
pub struct OffsetPath {
    /// Raw path.
    pub raw: Vec<(f64, f64)>,
    /// Beat-averaged path.
    pub averaged: Vec<(f64, f64)>,
}

/// One panel of the offset-paths figure: caption, x label, y label, one path per model.
#[derive(Debug, Clone)]
pub struct OffsetPanel {
    /// Caption over the panel.
    pub caption: String,
    /// X axis label with its unit.
    pub x_label: String,
    /// Y axis label (the offset is added to it).
    pub y_label: String,
    /// One path per model, in model order.
    pub paths: Vec<OffsetPath>,
}

struct OffsetPaths {
    title: String,
    legend: Vec<Entry>,
    ids: Vec<String>,
    colors: Vec<Rgb>,
    panels: Vec<OffsetPanel>,
    spacing: f64,
}

impl Scene for OffsetPaths {
    fn size(&self) -> (u32, u32) {
        OFFSET_PATHS_SIZE
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let body = super::body_and_legend(root, &self.title, &self.legend)?;
        let cells = body.split_evenly((self.panels.len().max(1), 1));
        let n = self.ids.len();
        // One x range for every panel (the same forward axis), rows `spacing` apart.
        let (mut x0, mut x1) = (f64::MAX, f64::MIN);
        for p in &self.panels {
            for q in &p.paths {
                for pt in q.raw.iter().chain(&q.averaged) {
                    x0 = x0.min(pt.0);
                    x1 = x1.max(pt.0);
                }
            }
        }
        let xr = panels::pad_range(x0, x1, 0.02);
        let tx = style::ticks(xr.0, xr.1, N_TICKS);
        let fx = tx.format;
        let nx = tx.values.len();
        let yr = (-(n as f64 - 0.5) * self.spacing, 0.5 * self.spacing);
        for (panel, cell) in self.panels.iter().zip(&cells) {
            let area = captioned(cell, &panel.caption)?.margin(0, 0, 0, 8);
            let mut chart = ChartBuilder::on(&area)
                .margin_top(M_TOP)
                .margin_right(M_RIGHT + 70)
                .margin_left(M_LEFT)
                .margin_bottom(M_BOTTOM)
                .x_label_area_size(panels::X_AREA)
                .y_label_area_size(70)
                .build_cartesian_2d(TickedAxis::new(xr.0, xr.1, tx.values.clone()), yr.0..yr.1)
                .map_err(re)?;
            let fmt_x = move |v: &f64| fx.format(*v);
            super::raster::note_axes(&panel.x_label, &panel.y_label);
            chart
                .configure_mesh()
                .x_labels(nx)
                .y_labels(0)
                .x_label_formatter(&fmt_x)
                .x_desc(panel.x_label.as_str())
                .y_desc(panel.y_label.as_str())
                .label_style(panels::font(TICK_PX))
                .axis_desc_style(panels::font(AXIS_PX))
                .bold_line_style(GRID.stroke_width(1))
                .light_line_style(TRANSPARENT)
                .axis_style(AXIS.stroke_width(2))
                .set_all_tick_mark_size(6)
                .disable_y_mesh()
                .draw()
                .map_err(re)?;
            for (i, path) in panel.paths.iter().enumerate() {
                let off = -(i as f64) * self.spacing;
                let c = self.colors[i];
                let shift = |pts: &[(f64, f64)]| -> Vec<(f64, f64)> {
                    super::thin(pts).iter().map(|p| (p.0, p.1 + off)).collect()
                };
                // A faint baseline for the row, then the raw path, then its beat average.
                chart
                    .draw_series(LineSeries::new(
                        [(xr.0, off), (xr.1, off)],
                        GRID.stroke_width(1),
                    ))
                    .map_err(re)?;
                chart
                    .draw_series(LineSeries::new(
                        shift(&path.raw),
                        rgb(RAW_PATH_GREY).stroke_width(1),
                    ))
                    .map_err(re)?;
                chart
                    .draw_series(LineSeries::new(
                        shift(&path.averaged),
                        rgb(c).stroke_width(3),
                    ))
                    .map_err(re)?;
                // The model's id at the left of its row.
                let (px, py) = chart.backend_coord(&(xr.0, off));
                let (bx, by) = area.get_base_pixel();
                area.draw(&Text::new(
                    self.ids[i].clone(),
                    (px - bx - 12, py - by),
                    panels::font(TICK_PX).pos(Pos::new(HPos::Right, VPos::Center)),
                ))
                .map_err(re)?;
            }
            // A scale bar at the right of the bottom row.
            let bar = nice_below(0.8 * self.spacing);
            let base = yr.0 + 0.1 * self.spacing;
            let (px0, py0) = chart.backend_coord(&(xr.1, base));
            let (_, py1) = chart.backend_coord(&(xr.1, base + bar));
            let (bx, by) = area.get_base_pixel();
            let x = px0 - bx + 16;
            area.draw(&PathElement::new(
                vec![(x, py0 - by), (x, py1 - by)],
                TEXT.stroke_width(3),
            ))
            .map_err(re)?;
            area.draw(&Text::new(
                format_length(bar),
                (x + 8, (py0 + py1) / 2 - by),
                panels::font(TICK_PX).pos(Pos::new(HPos::Left, VPos::Center)),
            ))
            .map_err(re)?;
            frame(&chart.plotting_area().strip_coord_spec())?;
        }
        Ok(())
    }
}

/// Fig. 6 analog as offset paths: for each panel (e.g. the x–y and x–z projections), one row
/// per model, `spacing` µm apart along the panel's vertical axis (model order from the top),
/// the raw head path in grey ([`RAW_PATH_GREY`]) and its beat-averaged path over it in the
/// model's colour; ids at the left of the rows, a scale bar for the vertical axis, and a key of
/// the two line styles (the rows already name the models). Both axes keep their units but not equal aspect (the rows' few µm of
/// wiggle over hundreds of µm of progress would not be visible). Writes `stem.png` and
/// `stem.svg` ([`OFFSET_PATHS_SIZE`]).
pub fn offset_paths_figure(
    stem: &Path,
    title: &str,
    models: &[ModelStyle],
    panels_in: &[OffsetPanel],
    spacing: f64,
) -> Result<Vec<PathBuf>, PlotError> {
    check_models(models)?;
    if panels_in.is_empty() {
        return Err(PlotError::Empty("offset-paths figure has no panel".into()));
    }
    if !(spacing.is_finite() && spacing > 0.0) {
        return Err(PlotError::Invalid(format!(
            "offset-paths row spacing {spacing} must be positive"
        )));
    }
    for p in panels_in {
        if p.paths.len() != models.len() {
            return Err(PlotError::Invalid(format!(
                "panel `{}` has {} paths for {} models",
                p.caption,
                p.paths.len(),
                models.len()
            )));
        }
        for (i, q) in p.paths.iter().enumerate() {
            if q.raw.is_empty() && q.averaged.is_empty() {
                return Err(PlotError::Empty(format!(
                    "panel `{}`: model {} has no point",
                    p.caption, models[i].id
                )));
            }
            for (k, pt) in q.raw.iter().chain(&q.averaged).enumerate() {
                if !(pt.0.is_finite() && pt.1.is_finite()) {
                    return Err(PlotError::NonFinite {
                        what: format!("panel `{}` model {}", p.caption, models[i].id),
                        index: k,
                    });
                }
            }
        }
    }
    let scene = OffsetPaths {
        title: title.to_string(),
        // The rows carry the ids; the key explains the two line styles instead.
        legend: vec![
            ("raw path".to_string(), rgb(RAW_PATH_GREY), Swatch::Line),
            (
                "beat-averaged (model colour)".to_string(),
                rgb(models[0].color),
                Swatch::Line,
            ),
        ],
        ids: models.iter().map(|m| m.id.clone()).collect(),
        colors: models.iter().map(|m| m.color).collect(),
        panels: panels_in.to_vec(),
        spacing,
    };
    render::write_png_svg(stem, &scene)
}

// ---------------------------------------------------------------------------------------------
// Which conclusions survive which variant.

/// Size of the survival grid.
pub const SURVIVAL_SIZE: (u32, u32) = (1800, 900);

/// The state of one cell of the survival grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Survival {
    /// The conclusion holds.
    Holds,
    /// Some models change.
    Changes,
    /// A conclusion is reversed.
    Contradicted,
    /// Not computed under this variant.
    NotComputed,
}

impl Survival {
    fn fill(self) -> Rgb {
        match self {
            Survival::Holds => [0xa6, 0xdb, 0xa0],
            Survival::Changes => [0xfd, 0xd4, 0x9e],
            Survival::Contradicted => [0xf4, 0xa5, 0x82],
            Survival::NotComputed => [0xee, 0xee, 0xee],
        }
    }

    fn word(self) -> &'static str {
        match self {
            Survival::Holds => "holds",
            Survival::Changes => "changes",
            Survival::Contradicted => "contradicted",
            Survival::NotComputed => "not computed",
        }
    }
}

struct SurvivalGrid {
    title: String,
    rows: Vec<String>,
    columns: Vec<String>,
    cells: Vec<Vec<(Survival, String)>>,
}

impl Scene for SurvivalGrid {
    fn size(&self) -> (u32, u32) {
        SURVIVAL_SIZE
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let legend: Vec<Entry> = [
            Survival::Holds,
            Survival::Changes,
            Survival::Contradicted,
            Survival::NotComputed,
        ]
        .iter()
        .map(|s| (s.word().to_string(), rgb(s.fill()), Swatch::Block))
        .collect();
        let body = super::body_and_legend(root, &self.title, &legend)?;
        let (w, h) = body.dim_in_pixel();
        let label_w = 300i32;
        let head_h = 70i32;
        let nc = self.columns.len().max(1) as i32;
        let nr = self.rows.len().max(1) as i32;
        let cw = (w as i32 - label_w - 20) / nc;
        let ch = ((h as i32 - head_h - 20) / nr).min(170);
        for (j, c) in self.columns.iter().enumerate() {
            let x = label_w + j as i32 * cw + cw / 2;
            let (text, style) = panels::fit_line(&body, c, AXIS_PX, 16.0, cw as f64 - 12.0, true)?;
            body.draw(&Text::new(
                text,
                (x, head_h / 2),
                style.pos(Pos::new(HPos::Center, VPos::Center)),
            ))
            .map_err(re)?;
        }
        for (i, r) in self.rows.iter().enumerate() {
            let y = head_h + i as i32 * ch;
            let (text, style) =
                panels::fit_line(&body, r, AXIS_PX, 16.0, label_w as f64 - 16.0, false)?;
            body.draw(&Text::new(
                text,
                (label_w - 12, y + ch / 2),
                style.pos(Pos::new(HPos::Right, VPos::Center)),
            ))
            .map_err(re)?;
            for (j, (state, note)) in self.cells[i].iter().enumerate() {
                let x = label_w + j as i32 * cw;
                body.draw(&Rectangle::new(
                    [(x + 3, y + 3), (x + cw - 3, y + ch - 3)],
                    rgb(state.fill()).filled(),
                ))
                .map_err(re)?;
                body.draw(&Rectangle::new(
                    [(x + 3, y + 3), (x + cw - 3, y + ch - 3)],
                    PANE_EDGE.stroke_width(1),
                ))
                .map_err(re)?;
                let (word, ws) = panels::fit_line(
                    &body,
                    state.word(),
                    LEGEND_W_PX,
                    14.0,
                    cw as f64 - 16.0,
                    true,
                )?;
                let lines: Vec<&str> = if note.is_empty() {
                    vec![]
                } else {
                    vec![note.as_str()]
                };
                let cy = y + ch / 2 - if lines.is_empty() { 0 } else { 14 };
                body.draw(&Text::new(
                    word,
                    (x + cw / 2, cy),
                    ws.pos(Pos::new(HPos::Center, VPos::Center)),
                ))
                .map_err(re)?;
                for l in lines {
                    let (t, st) =
                        panels::fit_line(&body, l, TICK_PX - 2.0, 13.0, cw as f64 - 16.0, false)?;
                    body.draw(&Text::new(
                        t,
                        (x + cw / 2, cy + 30),
                        st.pos(Pos::new(HPos::Center, VPos::Center)),
                    ))
                    .map_err(re)?;
                }
            }
        }
        Ok(())
    }
}

const LEGEND_W_PX: f64 = 24.0;

/// The survival grid: one row per conclusion, one column per variant, each cell coloured by
/// whether the conclusion holds, changes, is contradicted or was not computed, with its word
/// and a short note (the models that change). `cells[row][column]`. Writes `stem.png` and
/// `stem.svg` ([`SURVIVAL_SIZE`]).
pub fn survival_figure(
    stem: &Path,
    title: &str,
    rows: &[String],
    columns: &[String],
    cells: &[Vec<(Survival, String)>],
) -> Result<Vec<PathBuf>, PlotError> {
    if rows.is_empty() || columns.is_empty() {
        return Err(PlotError::Empty(
            "survival grid has no row or column".into(),
        ));
    }
    if cells.len() != rows.len() || cells.iter().any(|r| r.len() != columns.len()) {
        return Err(PlotError::Invalid(format!(
            "survival grid needs {} rows of {} cells",
            rows.len(),
            columns.len()
        )));
    }
    let scene = SurvivalGrid {
        title: title.to_string(),
        rows: rows.to_vec(),
        columns: columns.to_vec(),
        cells: cells.to_vec(),
    };
    render::write_png_svg(stem, &scene)
}
