//! Publication figures and animations of spermsim results: line plots, 3D curves with their
//! three plane projections, grouped bar charts and animated GIFs.
//!
//! # Why this module exists
//! The paper's results are figures — the clamped flagellar beat in 3D and its x–y, x–z, y–z
//! projections (Fig. 4), the head path likewise (Fig. 5), the fifteen cell models' paths in the
//! forward x–y and upward x–z planes (Figs. 6 and 8), bar charts of the beat and swimming
//! measures (Fig. 7) — and videos of beating and swimming cells (Videos S1–S5). Every
//! subcommand that produces such output calls the functions here, so all figures share one
//! look: the same font, type sizes, 15-colour palette, tick formatting and layout.
//!
//! # Conventions
//! - Inputs are plain `f64` already in display units (µm, µm/s, …); the caller names the unit
//!   in the axis label, e.g. `"x (µm)"`. Nothing here converts units.
//! - Every figure function takes a path *stem* and writes `stem.png` (1200 × 900 px, RGB) and
//!   `stem.svg` (same size, text kept as `<text>` elements) and returns the written paths.
//! - Series and curves are coloured by their position in the slice ([`PALETTE`], fifteen
//!   distinguishable colours) unless they carry an explicit colour; position `i` therefore has
//!   the same colour in every figure and animation of a study.
//! - A legend (a column at the right) is drawn when more than one series or curve has a
//!   non-empty label; unlabelled series are left out of it.
//! - Plane projections keep equal aspect (one µm is as long on both axes) and share one scale
//!   across the panels of a figure. The oblique 3D panel keeps true proportions except that an
//!   axis shorter than 35 % of the longest is stretched to 35 %; its tick labels give true
//!   values.
//! - Text is set in DejaVu Sans embedded in the binary (the `dejavu` crate) and rasterised with
//!   the pure-Rust `ab_glyph`: no system font or library is needed. The SVG keeps text as
//!   `<text font-family="sans-serif">`, laid out with the same DejaVu metrics.
//! - Empty input, non-finite values and mismatched lengths are reported as [`PlotError`]s,
//!   never panics. Series longer than [`MAX_POINTS`] are thinned by uniform striding (the last
//!   point kept) to keep SVGs small.

pub mod captions;
pub mod grid;
pub mod heatmap;
mod panels;
mod raster;
mod render;
pub mod study;
mod style;

pub use raster::{record_layout, record_texts, AxisLabels, TextBox};
pub use style::{palette_color, sequential, Rgb, PALETTE};

use panels::N_TICKS;
use panels::{Bounds3, Entry, Line2, Line3, Swatch};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use render::{re, series_color, Scene};
use std::path::{Path, PathBuf};
use style::{CAPTION_PX, TITLE_PX};

/// Figure size in pixels (PNG) and user units (SVG).
pub const FIGURE_SIZE: (u32, u32) = (1200, 900);
/// Frame size of animations in pixels.
pub const ANIMATION_SIZE: (u32, u32) = (960, 720);
/// Longest series drawn point by point; longer ones are thinned by uniform striding.
pub const MAX_POINTS: usize = 20_000;

/// Why a figure could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Nothing to draw.
    #[error("nothing to plot: {0}")]
    Empty(String),
    /// A coordinate is NaN or infinite.
    #[error("{what}: value {index} is not finite")]
    NonFinite {
        /// Which series or curve.
        what: String,
        /// Index of the offending point or value.
        index: usize,
    },
    /// Inconsistent input, e.g. a bar group with the wrong number of values.
    #[error("invalid plot input: {0}")]
    Invalid(String),
    /// A file could not be created or written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The drawing or the encoder failed.
    #[error("rendering {path} failed: {why}")]
    Render {
        /// The file being produced.
        path: PathBuf,
        /// The backend's message.
        why: String,
    },
}

/// How a 2D series is marked.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Mark {
    /// A polyline through the points.
    #[default]
    Line,
    /// A dot at each point.
    Points,
    /// Both.
    LinePoints,
}

/// Appearance of a 2D series.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Style {
    /// Line, points or both.
    pub mark: Mark,
    /// Explicit colour; `None` takes the palette colour of the series' position.
    pub color: Option<Rgb>,
    /// Line width in pixels.
    pub width: u32,
}

impl Default for Style {
    fn default() -> Self {
        Style {
            mark: Mark::Line,
            color: None,
            width: 3,
        }
    }
}

impl Style {
    /// A palette-coloured line.
    pub fn line() -> Self {
        Style::default()
    }
    /// Palette-coloured dots.
    pub fn points() -> Self {
        Style {
            mark: Mark::Points,
            ..Style::default()
        }
    }
    /// The same style in colour `c`.
    pub fn with_color(self, c: Rgb) -> Self {
        Style {
            color: Some(c),
            ..self
        }
    }
    /// The same style `px` pixels wide.
    pub fn with_width(self, px: u32) -> Self {
        Style {
            width: px.max(1),
            ..self
        }
    }
}

/// One named 2D data series, in display units.
#[derive(Clone, Debug, PartialEq)]
pub struct Series2 {
    /// Legend text; empty to leave the series out of the legend.
    pub label: String,
    /// `(x, y)` points, drawn in order.
    pub points: Vec<(f64, f64)>,
    /// Appearance.
    pub style: Style,
}

impl Series2 {
    /// A line series with the default style.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series2 {
            label: label.into(),
            points,
            style: Style::line(),
        }
    }
    /// A point series with the default style.
    pub fn points(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series2 {
            label: label.into(),
            points,
            style: Style::points(),
        }
    }
    /// The same series with another style.
    pub fn with_style(self, style: Style) -> Self {
        Series2 { style, ..self }
    }
}

/// One named 3D polyline (a flagellar centreline, a head path), in display units.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve3 {
    /// Legend text; empty to leave the curve out of the legend.
    pub label: String,
    /// `[x, y, z]` points, drawn in order.
    pub points: Vec<[f64; 3]>,
    /// Explicit colour; `None` takes the palette colour of the curve's position.
    pub color: Option<Rgb>,
    /// Line width in pixels (2 unless set).
    pub width: u32,
}

impl Curve3 {
    /// A palette-coloured curve.
    pub fn new(label: impl Into<String>, points: Vec<[f64; 3]>) -> Self {
        Curve3 {
            label: label.into(),
            points,
            color: None,
            width: 2,
        }
    }
    /// The same curve in colour `c`.
    pub fn with_color(self, c: Rgb) -> Self {
        Curve3 {
            color: Some(c),
            ..self
        }
    }
    /// The same curve drawn `px` pixels wide.
    pub fn with_width(self, px: u32) -> Self {
        Curve3 {
            width: px.max(1),
            ..self
        }
    }
}

/// A view of 3D data: the oblique 3D view or one coordinate plane.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Projection {
    /// Oblique 3D view (azimuth −60°, elevation 25°, z up).
    Oblique,
    /// x horizontal, y vertical.
    Xy,
    /// x horizontal, z vertical.
    Xz,
    /// y horizontal, z vertical.
    Yz,
}

impl Projection {
    /// Indices of the horizontal and vertical data axes of a plane view.
    fn axes(self) -> Option<(usize, usize)> {
        match self {
            Projection::Oblique => None,
            Projection::Xy => Some((0, 1)),
            Projection::Xz => Some((0, 2)),
            Projection::Yz => Some((1, 2)),
        }
    }
}

pub(crate) fn thin<T: Copy>(pts: &[T]) -> Vec<T> {
    if pts.len() <= MAX_POINTS {
        return pts.to_vec();
    }
    let stride = pts.len().div_ceil(MAX_POINTS - 1);
    let mut out: Vec<T> = pts.iter().step_by(stride).copied().collect();
    if (pts.len() - 1) % stride != 0 {
        out.push(pts[pts.len() - 1]);
    }
    out
}

fn check_finite<'a>(
    what: &str,
    values: impl IntoIterator<Item = &'a f64>,
) -> Result<(), PlotError> {
    for (i, v) in values.into_iter().enumerate() {
        if !v.is_finite() {
            return Err(PlotError::NonFinite {
                what: what.to_string(),
                index: i,
            });
        }
    }
    Ok(())
}

pub(crate) fn check_series(series: &[Series2]) -> Result<(), PlotError> {
    if series.iter().all(|s| s.points.is_empty()) {
        return Err(PlotError::Empty("no series has any point".into()));
    }
    for (i, s) in series.iter().enumerate() {
        let what = format!("series {i} `{}`", s.label);
        for (k, p) in s.points.iter().enumerate() {
            if !(p.0.is_finite() && p.1.is_finite()) {
                return Err(PlotError::NonFinite { what, index: k });
            }
        }
    }
    Ok(())
}

fn check_curves(curves: &[Curve3], context: &str) -> Result<(), PlotError> {
    if curves.iter().all(|c| c.points.is_empty()) {
        return Err(PlotError::Empty(format!(
            "{context}: no curve has any point"
        )));
    }
    for (i, c) in curves.iter().enumerate() {
        let what = format!("{context}curve {i} `{}`", c.label);
        for (k, p) in c.points.iter().enumerate() {
            if !p.iter().all(|v| v.is_finite()) {
                return Err(PlotError::NonFinite { what, index: k });
            }
        }
    }
    Ok(())
}

/// Legend entries: every labelled item, when more than one item is labelled.
fn legend_of<'a>(items: impl IntoIterator<Item = (&'a str, RGBColor, Swatch)>) -> Vec<Entry> {
    let v: Vec<Entry> = items
        .into_iter()
        .filter(|(l, _, _)| !l.is_empty())
        .map(|(l, c, s)| (l.to_string(), c, s))
        .collect();
    if v.len() > 1 {
        v
    } else {
        Vec::new()
    }
}

/// Smallest size a figure title is shrunk to so that it fits the width of the figure; beyond
/// that it is shortened with "…" (a title is never cut off at the edges).
const MIN_TITLE_PX: f64 = 24.0;

/// Splits the figure under its title into the plotting region and, if there is a legend, a
/// legend column on the right (already drawn). The title is shrunk to fit the figure's width.
pub(crate) fn body_and_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    legend: &[Entry],
) -> Result<DrawingArea<DB, Shift>, String> {
    let (w, _) = root.dim_in_pixel();
    let (text, style) =
        panels::fit_line(root, title, TITLE_PX, MIN_TITLE_PX, w as f64 - 24.0, true)?;
    let body = root.margin(6, 0, 0, 0).titled(&text, style).map_err(re)?;
    if legend.is_empty() {
        return Ok(body);
    }
    let lw = panels::legend_width(&body, legend)?;
    let (w, _) = body.dim_in_pixel();
    let (plot, side) = body.split_horizontally(w - lw);
    panels::draw_legend(&side, legend)?;
    Ok(plot)
}

struct LinePlot {
    title: String,
    x_label: String,
    y_label: String,
    lines: Vec<Line2>,
    legend: Vec<Entry>,
    x: (f64, f64),
    y: (f64, f64),
}

impl Scene for LinePlot {
    fn size(&self) -> (u32, u32) {
        FIGURE_SIZE
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let area = body_and_legend(root, &self.title, &self.legend)?;
        panels::draw_panel2(
            &area,
            &self.x_label,
            &self.y_label,
            self.x,
            self.y,
            &self.lines,
        )
    }
}

/// Writes `stem.png` and `stem.svg`: the `series` as lines and/or points on one pair of axes
/// (e.g. prediction error against time).
pub fn line_plot(
    stem: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series2],
) -> Result<Vec<PathBuf>, PlotError> {
    check_series(series)?;
    let all = || series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in all() {
        x0 = x0.min(p.0);
        x1 = x1.max(p.0);
        y0 = y0.min(p.1);
        y1 = y1.max(p.1);
    }
    let lines: Vec<Line2> = series
        .iter()
        .enumerate()
        .map(|(i, s)| Line2 {
            pts: thin(&s.points),
            color: series_color(i, s.style.color),
            mark: s.style.mark,
            width: s.style.width.max(1),
        })
        .collect();
    let legend = legend_of(
        series
            .iter()
            .zip(&lines)
            .map(|(s, l)| (s.label.as_str(), l.color, Swatch::from(l.mark))),
    );
    let scene = LinePlot {
        title: title.to_string(),
        x_label: x_label.to_string(),
        y_label: y_label.to_string(),
        lines,
        legend,
        x: panels::pad_range(x0, x1, 0.02),
        y: panels::pad_range(y0, y1, 0.05),
    };
    render::write_png_svg(stem, &scene)
}

pub(crate) struct Projections {
    size: (u32, u32),
    title: String,
    axis_labels: [String; 3],
    curves: Vec<Line3>,
    views: Vec<Projection>,
    equal_aspect: bool,
    own_scale: bool,
    bounds: Bounds3,
    legend: Vec<Entry>,
    note: Option<String>,
}

/// The name part of an axis label: `"x (µm)"` → `"x"`.
fn axis_name(label: &str) -> &str {
    label.split(" (").next().unwrap_or(label).trim()
}

impl Projections {
    fn caption(&self, k: usize, view: Projection) -> String {
        let letter = (b'a' + k as u8) as char;
        match view.axes() {
            None => format!("({letter}) 3D view"),
            Some((a, b)) => format!(
                "({letter}) {}\u{2013}{} projection",
                axis_name(&self.axis_labels[a]),
                axis_name(&self.axis_labels[b])
            ),
        }
    }
}

impl Scene for Projections {
    fn size(&self) -> (u32, u32) {
        self.size
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        if let Some(note) = &self.note {
            let (w, _) = root.dim_in_pixel();
            let style = panels::font(CAPTION_PX).pos(Pos::new(HPos::Right, VPos::Top));
            root.draw(&Text::new(note.clone(), (w as i32 - 16, 14), style))
                .map_err(re)?;
        }
        let body = body_and_legend(root, &self.title, &self.legend)?;
        let (rows, cols) = match self.views.len() {
            1 => (1, 1),
            2 => (2, 1),
            _ => (2, 2),
        };
        let cells = body.split_evenly((rows, cols));
        let mut inner = Vec::new();
        for (k, (&view, cell)) in self.views.iter().zip(&cells).enumerate() {
            let a = if self.views.len() > 1 {
                cell.titled(&self.caption(k, view), panels::font(CAPTION_PX))
                    .map_err(re)?
            } else {
                cell.clone()
            };
            inner.push(a);
        }
        // Plane panels: raw ranges, label areas and plotting sizes, then one common scale.
        let b = &self.bounds;
        let mut planes = Vec::new();
        for (area, &view) in inner.iter().zip(&self.views) {
            if let Some((i, j)) = view.axes() {
                let xr = panels::pad_range(b.lo[i], b.hi[i], 0.04);
                let yr = panels::pad_range(b.lo[j], b.hi[j], 0.04);
                let y_area = panels::y_area_width(area, &style::ticks(yr.0, yr.1, N_TICKS))?;
                let (pw, ph) = panels::plot_dims(area.dim_in_pixel(), y_area);
                planes.push((i, j, xr, yr, y_area, pw, ph));
            }
        }
        let scale = planes
            .iter()
            .map(|&(i, j, _, _, _, pw, ph)| {
                ((b.hi[i] - b.lo[i]) * 1.08 / pw).max((b.hi[j] - b.lo[j]) * 1.08 / ph)
            })
            .fold(0.0, f64::max);
        let mut plane_iter = planes.into_iter();
        for (area, &view) in inner.iter().zip(&self.views) {
            match view.axes() {
                None => {
                    let labels = [
                        self.axis_labels[0].as_str(),
                        self.axis_labels[1].as_str(),
                        self.axis_labels[2].as_str(),
                    ];
                    panels::draw_oblique(area, labels, b, &self.curves)?;
                }
                Some(_) => {
                    let (i, j, mut xr, mut yr, _, pw, ph) =
                        plane_iter.next().ok_or("plane bookkeeping")?;
                    let scale = if self.own_scale {
                        ((b.hi[i] - b.lo[i]) * 1.08 / pw).max((b.hi[j] - b.lo[j]) * 1.08 / ph)
                    } else {
                        scale
                    };
                    if self.equal_aspect && scale > 0.0 {
                        let cx = 0.5 * (b.lo[i] + b.hi[i]);
                        let cy = 0.5 * (b.lo[j] + b.hi[j]);
                        xr = (cx - 0.5 * scale * pw, cx + 0.5 * scale * pw);
                        yr = (cy - 0.5 * scale * ph, cy + 0.5 * scale * ph);
                    }
                    let lines: Vec<Line2> = self
                        .curves
                        .iter()
                        .map(|c| Line2 {
                            pts: c.pts.iter().map(|p| (p[i], p[j])).collect(),
                            color: c.color,
                            mark: Mark::Line,
                            width: c.width,
                        })
                        .collect();
                    panels::draw_panel2(
                        area,
                        &self.axis_labels[i],
                        &self.axis_labels[j],
                        xr,
                        yr,
                        &lines,
                    )?;
                }
            }
        }
        Ok(())
    }
}

fn projections_scene(
    size: (u32, u32),
    title: &str,
    axis_labels: [&str; 3],
    curves: &[Curve3],
    views: &[Projection],
    equal_aspect: bool,
    bounds: Bounds3,
) -> Projections {
    let lines: Vec<Line3> = curves
        .iter()
        .enumerate()
        .map(|(i, c)| Line3 {
            pts: thin(&c.points),
            color: series_color(i, c.color),
            width: c.width,
        })
        .collect();
    let legend = legend_of(
        curves
            .iter()
            .zip(&lines)
            .map(|(c, l)| (c.label.as_str(), l.color, Swatch::Line)),
    );
    Projections {
        size,
        title: title.to_string(),
        axis_labels: axis_labels.map(str::to_string),
        curves: lines,
        views: views.to_vec(),
        equal_aspect,
        own_scale: false,
        bounds,
        legend,
        note: None,
    }
}

/// Writes `stem.png` and `stem.svg`: the `curves` in an oblique 3D view and in the x–y, x–z and
/// y–z projections (Figs. 4 and 5), four panels, equal aspect in the projections.
pub fn projections_3d(
    stem: &Path,
    title: &str,
    axis_labels: [&str; 3],
    curves: &[Curve3],
) -> Result<Vec<PathBuf>, PlotError> {
    use Projection::*;
    projections(
        stem,
        title,
        axis_labels,
        curves,
        &[Oblique, Xy, Xz, Yz],
        true,
    )
}

/// Writes `stem.png` and `stem.svg` with the chosen `views` of the `curves` (one to four panels;
/// two are stacked, e.g. the x–y and x–z paths of Figs. 6 and 8). With `equal_aspect` the plane
/// panels share one length scale on both axes; without it each axis fits its data.
pub fn projections(
    stem: &Path,
    title: &str,
    axis_labels: [&str; 3],
    curves: &[Curve3],
    views: &[Projection],
    equal_aspect: bool,
) -> Result<Vec<PathBuf>, PlotError> {
    if views.is_empty() || views.len() > 4 {
        return Err(PlotError::Invalid(format!(
            "projections: {} views requested, 1 to 4 supported",
            views.len()
        )));
    }
    projections_scaled(
        stem,
        title,
        axis_labels,
        curves,
        views,
        if equal_aspect {
            PlaneScale::Shared
        } else {
            PlaneScale::Fit
        },
    )
}

/// How the plane panels of [`projections_scaled`] are scaled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlaneScale {
    /// Each axis fits its data.
    Fit,
    /// Equal aspect, one length scale shared by every plane panel.
    Shared,
    /// Equal aspect, each plane panel on its own scale (so that a small cross-section, e.g.
    /// the y–z view of a flagellum, fills its panel).
    Own,
}

/// As [`projections`], with the plane panels scaled as `scale` says.
pub fn projections_scaled(
    stem: &Path,
    title: &str,
    axis_labels: [&str; 3],
    curves: &[Curve3],
    views: &[Projection],
    scale: PlaneScale,
) -> Result<Vec<PathBuf>, PlotError> {
    if views.is_empty() || views.len() > 4 {
        return Err(PlotError::Invalid(format!(
            "projections: {} views requested, 1 to 4 supported",
            views.len()
        )));
    }
    check_curves(curves, "")?;
    let bounds = Bounds3::of(curves.iter().map(|c| c.points.as_slice()))
        .ok_or_else(|| PlotError::Empty("no curve has any point".into()))?;
    let mut scene = projections_scene(
        FIGURE_SIZE,
        title,
        axis_labels,
        curves,
        views,
        scale != PlaneScale::Fit,
        bounds,
    );
    scene.own_scale = scale == PlaneScale::Own;
    render::write_png_svg(stem, &scene)
}

struct Bars {
    title: String,
    y_label: String,
    categories: Vec<String>,
    groups: Vec<(Vec<f64>, RGBColor)>,
    legend: Vec<Entry>,
}

impl Scene for Bars {
    fn size(&self) -> (u32, u32) {
        FIGURE_SIZE
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let area = body_and_legend(root, &self.title, &self.legend)?;
        panels::draw_bars(&area, &self.y_label, &self.categories, &self.groups)
    }
}

/// Writes `stem.png` and `stem.svg`: a grouped bar chart with one slot per category and one bar
/// per group in each slot (e.g. forward and lateral momentum of each cell model, Fig. 7). Each
/// group's values are in category order; bars start at zero.
pub fn bar_chart<C: AsRef<str>, G: AsRef<str>>(
    stem: &Path,
    title: &str,
    y_label: &str,
    categories: &[C],
    groups: &[(G, Vec<f64>)],
) -> Result<Vec<PathBuf>, PlotError> {
    if categories.is_empty() {
        return Err(PlotError::Empty("bar chart has no category".into()));
    }
    if groups.is_empty() {
        return Err(PlotError::Empty("bar chart has no group of values".into()));
    }
    for (g, (label, vals)) in groups.iter().enumerate() {
        if vals.len() != categories.len() {
            return Err(PlotError::Invalid(format!(
                "bar group {g} `{}` has {} values for {} categories",
                label.as_ref(),
                vals.len(),
                categories.len()
            )));
        }
        check_finite(&format!("bar group {g} `{}`", label.as_ref()), vals)?;
    }
    let groups: Vec<(String, Vec<f64>, RGBColor)> = groups
        .iter()
        .enumerate()
        .map(|(i, (l, v))| (l.as_ref().to_string(), v.clone(), series_color(i, None)))
        .collect();
    let legend = legend_of(
        groups
            .iter()
            .map(|(l, _, c)| (l.as_str(), *c, Swatch::Block)),
    );
    let scene = Bars {
        title: title.to_string(),
        y_label: y_label.to_string(),
        categories: categories.iter().map(|c| c.as_ref().to_string()).collect(),
        groups: groups.into_iter().map(|(_, v, c)| (v, c)).collect(),
        legend,
    };
    render::write_png_svg(stem, &scene)
}

struct Ranges {
    title: String,
    x_label: String,
    y_label: String,
    categories: Vec<String>,
    span: panels::Span,
    reference: Option<(f64, String)>,
    legend: Vec<Entry>,
}

impl Scene for Ranges {
    fn size(&self) -> (u32, u32) {
        FIGURE_SIZE
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let area = body_and_legend(root, &self.title, &self.legend)?;
        raster::note_axes(
            if self.x_label.is_empty() {
                "<categories>"
            } else {
                &self.x_label
            },
            &self.y_label,
        );
        panels::draw_spans(
            &area,
            &self.x_label,
            &self.y_label,
            &self.categories,
            std::slice::from_ref(&self.span),
            self.reference.as_ref().map(|(v, l)| (*v, l.as_str())),
        )
    }
}

/// Writes `stem.png` and `stem.svg`: one interval per category — a bar from `low[i]` to
/// `high[i]` with `mid[i]` drawn across it (e.g. the interquartile range and median of a
/// population's progress) — and an optional dashed reference line (value, label), e.g. the
/// target distance. `range_label` and `mid_label` name the bar and the mark in the legend.
pub fn range_chart<C: AsRef<str>>(
    stem: &Path,
    title: &str,
    y_label: &str,
    categories: &[C],
    (range_label, low, high): (&str, &[f64], &[f64]),
    (mid_label, mid): (&str, &[f64]),
    reference: Option<(f64, &str)>,
) -> Result<Vec<PathBuf>, PlotError> {
    range_chart_with(
        stem,
        title,
        "",
        y_label,
        categories,
        (range_label, low, high),
        (mid_label, mid),
        None,
        reference,
    )
}

/// As [`range_chart`], with a horizontal axis title (`x_label`, e.g. `"cell model"`; empty for
/// none) and optional whiskers (legend label, low, high per category), e.g. the 5th and 95th
/// percentiles around the interquartile bar.
#[allow(clippy::too_many_arguments)]
pub fn range_chart_with<C: AsRef<str>>(
    stem: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    categories: &[C],
    (range_label, low, high): (&str, &[f64], &[f64]),
    (mid_label, mid): (&str, &[f64]),
    whiskers: Option<(&str, &[f64], &[f64])>,
    reference: Option<(f64, &str)>,
) -> Result<Vec<PathBuf>, PlotError> {
    if categories.is_empty() {
        return Err(PlotError::Empty("range chart has no category".into()));
    }
    let (w_label, w_lo, w_hi) = whiskers.unwrap_or(("", &[], &[]));
    let mut checks = vec![(range_label, low), (range_label, high), (mid_label, mid)];
    if whiskers.is_some() {
        checks.push((w_label, w_lo));
        checks.push((w_label, w_hi));
    }
    for (name, vals) in checks {
        if vals.len() != categories.len() {
            return Err(PlotError::Invalid(format!(
                "range chart `{name}` has {} values for {} categories",
                vals.len(),
                categories.len()
            )));
        }
        check_finite(&format!("range chart `{name}`"), vals)?;
    }
    if let Some((v, _)) = reference {
        check_finite("range chart reference", &[v])?;
    }
    let color = series_color(0, None);
    let legend = legend_of([
        (range_label, color, Swatch::Block),
        (mid_label, style::AXIS, Swatch::Line),
        (w_label, style::AXIS, Swatch::Line),
    ]);
    let scene = Ranges {
        title: title.to_string(),
        x_label: x_label.to_string(),
        y_label: y_label.to_string(),
        categories: categories.iter().map(|c| c.as_ref().to_string()).collect(),
        span: panels::Span {
            ranges: (0..categories.len())
                .map(|i| (low[i], high[i], Some(mid[i])))
                .collect(),
            whiskers: if whiskers.is_some() {
                (0..categories.len())
                    .map(|i| Some((w_lo[i], w_hi[i])))
                    .collect()
            } else {
                Vec::new()
            },
            color,
        },
        reference: reference.map(|(v, l)| (v, l.to_string())),
        legend,
    };
    render::write_png_svg(stem, &scene)
}

/// Writes an endlessly looping animated GIF at `path`, one frame per element of `frames`,
/// `delay_ms` per frame (rounded up to GIF's 10 ms resolution). Each frame holds the curves to
/// draw at that instant (e.g. the flagellar centreline, or the fifteen swimming cells); the axis
/// bounds are computed over all frames so the axes stay still. `view` picks the oblique 3D view
/// or one plane (equal aspect). Curves are coloured by their position within a frame; the
/// legend, if any, comes from the first frame's labels.
pub fn animate_gif(
    path: &Path,
    title: &str,
    axis_labels: [&str; 3],
    frames: &[Vec<Curve3>],
    view: Projection,
    delay_ms: u16,
) -> Result<PathBuf, PlotError> {
    animate_gif_captioned(path, title, axis_labels, frames, &[], view, delay_ms)
}

/// As [`animate_gif`], with a per-frame caption (e.g. `"t = 0.125 s"`) drawn at the top right
/// of each frame. `captions` is either empty or has one entry per frame.
pub fn animate_gif_captioned(
    path: &Path,
    title: &str,
    axis_labels: [&str; 3],
    frames: &[Vec<Curve3>],
    captions: &[String],
    view: Projection,
    delay_ms: u16,
) -> Result<PathBuf, PlotError> {
    let scenes = study::animation_scenes(title, axis_labels, frames, captions, view)?;
    study::write_gif_palette(path, &scenes, render::gif_palette(), delay_ms)
}
