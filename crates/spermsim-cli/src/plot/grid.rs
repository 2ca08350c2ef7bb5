//! Small multiples: a grid of independent 2D panels, each with its own data, axes and caption,
//! under one title and one legend.
//!
//! Why: several figures must show different data side by side — a whole path next to a few
//! beats of it enlarged, a zoom on the origin beside the full extent, one panel per cell model
//! instead of fifteen overlaid lines. The projection figures cannot (every panel there shows
//! the same curves). Each panel chooses how its axes relate: fitted to the data, equal aspect
//! (one µm as long on both axes), or fitted with the vertical exaggeration stated in its
//! caption, so that a stretched panel never misleads about angles.

use super::panels::{self, Entry, Line2, Swatch};
use super::render::{self, re, Scene};
use super::style::{self, rgb, CAPTION_PX};
use super::{check_series, thin, PlotError, Series2};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

/// How the two axes of a grid panel are scaled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Aspect {
    /// Each axis fits its data.
    #[default]
    Fit,
    /// One data unit is as long on both axes (paths in a plane).
    Equal,
    /// Each axis fits its data, and the caption states how much the vertical axis is stretched
    /// relative to the horizontal one (when more than 1.5×).
    FitStated,
}

/// One panel of a [`panel_grid`].
#[derive(Clone, Debug, PartialEq)]
pub struct GridPanel {
    /// Caption above the panel, e.g. `"(a) x–y, whole path"`.
    pub caption: String,
    /// Horizontal axis label with its unit.
    pub x_label: String,
    /// Vertical axis label with its unit.
    pub y_label: String,
    /// The data; series without an explicit colour take the palette colour of their position.
    pub series: Vec<Series2>,
    /// Axis scaling.
    pub aspect: Aspect,
    /// Fixed horizontal range (data units) instead of the data's.
    pub x_range: Option<(f64, f64)>,
    /// Fixed vertical range (data units) instead of the data's.
    pub y_range: Option<(f64, f64)>,
}

impl GridPanel {
    /// A panel fitted to its data.
    pub fn new(
        caption: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        series: Vec<Series2>,
    ) -> Self {
        GridPanel {
            caption: caption.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series,
            aspect: Aspect::Fit,
            x_range: None,
            y_range: None,
        }
    }
    /// The same panel with another axis scaling.
    pub fn with_aspect(self, aspect: Aspect) -> Self {
        GridPanel { aspect, ..self }
    }
    /// The same panel with a fixed vertical range.
    pub fn with_y_range(self, lo: f64, hi: f64) -> Self {
        GridPanel {
            y_range: Some((lo, hi)),
            ..self
        }
    }
    /// The same panel with a fixed horizontal range.
    pub fn with_x_range(self, lo: f64, hi: f64) -> Self {
        GridPanel {
            x_range: Some((lo, hi)),
            ..self
        }
    }
}

/// The vertical exaggeration of a panel whose axes fit `x` and `y` on `pw` × `ph` pixels: how
/// many times longer one data unit is vertically than horizontally.
pub fn stretch(x: (f64, f64), y: (f64, f64), pw: f64, ph: f64) -> f64 {
    let (sx, sy) = (x.1 - x.0, y.1 - y.0);
    if sx <= 0.0 || sy <= 0.0 {
        return 1.0;
    }
    (ph / sy) / (pw / sx)
}

struct Grid {
    size: (u32, u32),
    title: String,
    cols: usize,
    panels: Vec<(GridPanel, Vec<Line2>)>,
    legend: Vec<Entry>,
}

fn data_range(lines: &[Line2], k: usize) -> (f64, f64) {
    let mut lo = f64::MAX;
    let mut hi = f64::MIN;
    for l in lines {
        for p in &l.pts {
            let v = if k == 0 { p.0 } else { p.1 };
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if lo > hi {
        (0.0, 1.0)
    } else {
        (lo, hi)
    }
}

impl Scene for Grid {
    fn size(&self) -> (u32, u32) {
        self.size
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let body = super::body_and_legend(root, &self.title, &self.legend)?;
        let cols = self.cols.max(1);
        let rows = self.panels.len().div_ceil(cols);
        let cells = body.split_evenly((rows, cols));
        let cap_h = (CAPTION_PX * 1.45) as u32;
        for ((panel, lines), cell) in self.panels.iter().zip(&cells) {
            let area = cell.margin(cap_h, 0, 0, 0);
            let mut xr = panel.x_range.unwrap_or_else(|| {
                let r = data_range(lines, 0);
                panels::pad_range(r.0, r.1, 0.03)
            });
            let mut yr = panel.y_range.unwrap_or_else(|| {
                let r = data_range(lines, 1);
                panels::pad_range(r.0, r.1, 0.05)
            });
            let y_area = panels::y_area_width(&area, &style::ticks(yr.0, yr.1, panels::N_TICKS))?;
            let (pw, ph) = panels::plot_dims(area.dim_in_pixel(), y_area);
            let mut caption = panel.caption.clone();
            match panel.aspect {
                Aspect::Fit => {}
                Aspect::Equal => {
                    let scale = ((xr.1 - xr.0) / pw).max((yr.1 - yr.0) / ph);
                    if scale > 0.0 {
                        let cx = 0.5 * (xr.0 + xr.1);
                        let cy = 0.5 * (yr.0 + yr.1);
                        xr = (cx - 0.5 * scale * pw, cx + 0.5 * scale * pw);
                        yr = (cy - 0.5 * scale * ph, cy + 0.5 * scale * ph);
                    }
                }
                Aspect::FitStated => {
                    let s = stretch(xr, yr, pw, ph);
                    if s > 1.5 {
                        caption.push_str(&format!(", vertical scale ×{}", round_sig(s)));
                    } else if s < 1.0 / 1.5 {
                        caption.push_str(&format!(", horizontal scale ×{}", round_sig(1.0 / s)));
                    }
                }
            }
            let (cw, _) = cell.dim_in_pixel();
            let (text, st) =
                panels::fit_line(cell, &caption, CAPTION_PX, 18.0, cw as f64 - 8.0, false)?;
            cell.draw(&Text::new(
                text,
                (cw as i32 / 2, 2),
                st.pos(Pos::new(HPos::Center, VPos::Top)),
            ))
            .map_err(re)?;
            // Plotters clamps points outside the axes onto the frame, which would draw false
            // lines along it; clip each polyline to the visible rectangle instead.
            let clipped: Vec<Line2> = lines
                .iter()
                .flat_map(|l| {
                    if l.mark == super::Mark::Points {
                        let pts = l
                            .pts
                            .iter()
                            .copied()
                            .filter(|p| inside(*p, xr, yr))
                            .collect();
                        return vec![Line2 { pts, ..l.clone() }];
                    }
                    clip_polyline(&l.pts, xr, yr)
                        .into_iter()
                        .map(|pts| Line2 { pts, ..l.clone() })
                        .collect()
                })
                .collect();
            panels::draw_panel2(&area, &panel.x_label, &panel.y_label, xr, yr, &clipped)?;
        }
        Ok(())
    }
}

fn inside(p: (f64, f64), xr: (f64, f64), yr: (f64, f64)) -> bool {
    p.0 >= xr.0 && p.0 <= xr.1 && p.1 >= yr.0 && p.1 <= yr.1
}

/// The parts of the polyline `pts` inside the rectangle `xr` × `yr`, each segment cut at the
/// rectangle's edges (Liang–Barsky); a polyline wholly inside comes back unchanged.
pub fn clip_polyline(pts: &[(f64, f64)], xr: (f64, f64), yr: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    if pts.iter().all(|p| inside(*p, xr, yr)) {
        return vec![pts.to_vec()];
    }
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let mut visible = true;
        for (p, q) in [
            (-dx, a.0 - xr.0),
            (dx, xr.1 - a.0),
            (-dy, a.1 - yr.0),
            (dy, yr.1 - a.1),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    visible = false;
                    break;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
            }
        }
        if !visible || t0 > t1 {
            if cur.len() > 1 {
                out.push(std::mem::take(&mut cur));
            }
            cur.clear();
            continue;
        }
        let p0 = (a.0 + t0 * dx, a.1 + t0 * dy);
        let p1 = (a.0 + t1 * dx, a.1 + t1 * dy);
        if cur.last() != Some(&p0) {
            if cur.len() > 1 {
                out.push(std::mem::take(&mut cur));
            }
            cur.clear();
            cur.push(p0);
        }
        cur.push(p1);
        if t1 < 1.0 {
            out.push(std::mem::take(&mut cur));
        }
    }
    if cur.len() > 1 {
        out.push(cur);
    }
    out
}

/// `v` rounded to two significant figures, as an integer when ≥ 10.
fn round_sig(v: f64) -> String {
    if v >= 10.0 {
        let mag = 10f64.powf(v.log10().floor() - 1.0);
        format!("{:.0}", (v / mag).round() * mag)
    } else {
        format!("{:.1}", v)
    }
}

/// Writes `stem.png` and `stem.svg`: the `panels` in a grid of `cols` columns (filled row by
/// row) on a canvas of `size` pixels, under `title`, with a legend column listing `legend`
/// (label, colour) when it is not empty.
pub fn panel_grid(
    stem: &Path,
    title: &str,
    size: (u32, u32),
    cols: usize,
    panels: &[GridPanel],
    legend: &[(String, super::Rgb)],
) -> Result<Vec<PathBuf>, PlotError> {
    if panels.is_empty() {
        return Err(PlotError::Empty("panel grid without panels".into()));
    }
    let mut drawn = Vec::with_capacity(panels.len());
    for p in panels {
        check_series(&p.series)?;
        let lines: Vec<Line2> = p
            .series
            .iter()
            .enumerate()
            .map(|(i, s)| Line2 {
                pts: thin(&s.points),
                color: render::series_color(i, s.style.color),
                mark: s.style.mark,
                width: s.style.width.max(1),
            })
            .collect();
        drawn.push((p.clone(), lines));
    }
    let legend: Vec<Entry> = legend
        .iter()
        .map(|(l, c)| (l.clone(), rgb(*c), Swatch::Line))
        .collect();
    let scene = Grid {
        size,
        title: title.to_string(),
        cols,
        panels: drawn,
        legend,
    };
    render::write_png_svg(stem, &scene)
}
