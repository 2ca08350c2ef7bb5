//! Heat maps of a two-axis sweep (`spermsim sweep`): one panel per measure over the grid of
//! the two swept keys, each with its colour bar, and labelled markers (e.g. the 15 presets in
//! the head scale × tail scale morphospace).
//!
//! The grid is drawn in index space — one equal cell per grid value, labelled with the value —
//! so a log-spaced or irregular list of values reads as evenly as a linear one; markers are
//! placed between cell centres by piecewise-linear interpolation of their coordinates. A cell
//! without a value (a failed or unfinished point) is grey and crossed out.

use super::panels::{bold, font, frame, TickedAxis};
use super::render::{re, write_png_svg, Scene};
use super::style::{rgb, sequential, ticks, AXIS, AXIS_PX, CAPTION_PX, TEXT, TICK_PX, TITLE_PX};
use super::PlotError;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

/// Size of a heat-map figure with `panels` panels side by side.
pub fn heat_map_size(panels: usize) -> (u32, u32) {
    (120 + 860 * panels.max(1) as u32, 900)
}

/// One panel: a measure over the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatPanel {
    /// Caption (`"progression speed"`).
    pub title: String,
    /// Label of the colour bar, with its unit (`"µm/s"`).
    pub unit: String,
    /// Values, `values[iy · nx + ix]`; `None` where there is none.
    pub values: Vec<Option<f64>>,
    /// Colour range; `None`: the finite values' minimum and maximum.
    pub range: Option<(f64, f64)>,
    /// Cells whose value is uncertain enough to span a colour class (e.g. a fraction whose
    /// 95 % Wilson interval is wider than 0.2), `uncertain[iy · nx + ix]`; they are hatched.
    /// Empty: none.
    pub uncertain: Vec<bool>,
}

/// A labelled point drawn over every panel.
#[derive(Debug, Clone, PartialEq)]
pub struct MapMarker {
    /// Coordinate along the x axis (in the axis' values).
    pub x: f64,
    /// Coordinate along the y axis.
    pub y: f64,
    /// Text beside it.
    pub label: String,
    /// Filled (on the grid's own family) or open (elsewhere).
    pub filled: bool,
}

struct HeatMaps {
    title: String,
    x_label: String,
    y_label: String,
    xs: Vec<f64>,
    ys: Vec<f64>,
    panels: Vec<HeatPanel>,
    ranges: Vec<(f64, f64)>,
    markers: Vec<(f64, f64, String, bool)>,
    note: Option<String>,
}

/// Position of `v` in index space of the monotone `axis` (piecewise linear), if inside it.
fn index_of(axis: &[f64], v: f64) -> Option<f64> {
    if axis.len() == 1 {
        return (v == axis[0]).then_some(0.0);
    }
    for i in 0..axis.len() - 1 {
        let (a, b) = (axis[i], axis[i + 1]);
        let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
        if v >= lo && v <= hi {
            return Some(if a == b {
                i as f64
            } else {
                i as f64 + (v - a) / (b - a)
            });
        }
    }
    None
}

/// A short label of a number: at most 4 significant digits, no trailing zeros (minus sign
/// U+2212).
pub fn short_number(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let mag = v.abs().log10().floor() as i32;
    let s = if !(-3..5).contains(&mag) {
        format!("{v:.2e}")
    } else {
        let decimals = (3 - mag).clamp(0, 6) as usize;
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    s.replace('-', "\u{2212}")
}

impl HeatMaps {
    fn draw_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        k: usize,
    ) -> Result<(), String> {
        let p = &self.panels[k];
        let (lo, hi) = self.ranges[k];
        let letter = (b'a' + k as u8) as char;
        let area = area
            .titled(&format!("({letter}) {}", p.title), font(CAPTION_PX))
            .map_err(re)?;
        let (w, _) = area.dim_in_pixel();
        let (main, bar) = area.split_horizontally(w.saturating_sub(150));
        let (nx, ny) = (self.xs.len(), self.ys.len());
        let every = |n: usize| n.div_ceil(12).max(1);
        let xt: Vec<f64> = (0..nx).step_by(every(nx)).map(|i| i as f64).collect();
        let yt: Vec<f64> = (0..ny).step_by(every(ny)).map(|i| i as f64).collect();
        let (xs, ys) = (self.xs.clone(), self.ys.clone());
        let fx = move |v: &f64| short_number(xs[(v.round() as usize).min(xs.len() - 1)]);
        let fy = move |v: &f64| short_number(ys[(v.round() as usize).min(ys.len() - 1)]);
        let y_area = {
            let style = font(TICK_PX);
            let mut wmax = 0;
            for &v in &yt {
                wmax = wmax.max(main.estimate_text_size(&fy(&v), &style).map_err(re)?.0);
            }
            wmax + 12 + AXIS_PX as u32 + 8
        };
        super::raster::note_axes(&self.x_label, &self.y_label);
        let mut chart = ChartBuilder::on(&main)
            .margin_top(10)
            .margin_right(14)
            .margin_left(6)
            .margin_bottom(4)
            .x_label_area_size(70)
            .y_label_area_size(y_area)
            .build_cartesian_2d(
                TickedAxis::new(-0.5, nx as f64 - 0.5, xt.clone()),
                TickedAxis::new(-0.5, ny as f64 - 0.5, yt.clone()),
            )
            .map_err(re)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(xt.len())
            .y_labels(yt.len())
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style(font(TICK_PX))
            .axis_desc_style(font(AXIS_PX))
            .axis_style(AXIS.stroke_width(2))
            .set_all_tick_mark_size(6)
            .draw()
            .map_err(re)?;
        let span = if hi > lo { hi - lo } else { 1.0 };
        let missing = RGBColor(0xdd, 0xdd, 0xdd);
        for iy in 0..ny {
            for ix in 0..nx {
                let (x, y) = (ix as f64, iy as f64);
                let rect = [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)];
                // A thin white gap around every cell: the axes are categories, not a continuum.
                let inner = [(x - 0.47, y - 0.47), (x + 0.47, y + 0.47)];
                match p.values[iy * nx + ix] {
                    Some(v) if v.is_finite() => {
                        let t = (v - lo) / span;
                        let c = sequential(t);
                        chart
                            .draw_series(std::iter::once(Rectangle::new(inner, rgb(c).filled())))
                            .map_err(re)?;
                        if p.uncertain.get(iy * nx + ix).copied().unwrap_or(false) {
                            // Diagonal hatching in a colour that contrasts with the cell.
                            let ink = if t > 0.6 { TEXT } else { WHITE };
                            let h: f64 = 0.47;
                            let lines: Vec<PathElement<(f64, f64)>> =
                                [-1.2f64, -0.6, 0.0, 0.6, 1.2]
                                    .iter()
                                    .map(|f| {
                                        // The segment of v = u + c inside the cell's square.
                                        let c = f * h;
                                        let u0 = (-h).max(-h - c);
                                        let u1 = h.min(h - c);
                                        PathElement::new(
                                            vec![(x + u0, y + u0 + c), (x + u1, y + u1 + c)],
                                            ink.stroke_width(2),
                                        )
                                    })
                                    .collect();
                            chart.draw_series(lines).map_err(re)?;
                        }
                    }
                    _ => {
                        let _ = rect;
                        chart
                            .draw_series(std::iter::once(Rectangle::new(inner, missing.filled())))
                            .map_err(re)?;
                        let s = AXIS.stroke_width(1);
                        chart
                            .draw_series([
                                PathElement::new(
                                    vec![(x - 0.35, y - 0.35), (x + 0.35, y + 0.35)],
                                    s,
                                ),
                                PathElement::new(
                                    vec![(x - 0.35, y + 0.35), (x + 0.35, y - 0.35)],
                                    s,
                                ),
                            ])
                            .map_err(re)?;
                    }
                }
            }
        }
        // Markers first, then each label at the first free corner (upper right, lower right,
        // upper left, lower left) so that no label covers a marker or another label.
        let style = bold(TICK_PX);
        let centres: Vec<(i32, i32)> = self
            .markers
            .iter()
            .map(|(mx, my, _, _)| chart.backend_coord(&(*mx, *my)))
            .collect();
        let mut taken: Vec<[i32; 4]> = centres
            .iter()
            .map(|&(x, y)| [x - 8, y - 8, x + 8, y + 8])
            .collect();
        for (mx, my, _, filled) in &self.markers {
            let fill = if *filled { TEXT } else { WHITE };
            let mark = EmptyElement::at((*mx, *my))
                + Circle::new((0, 0), 8, WHITE.filled())
                + Circle::new((0, 0), 6, fill.filled())
                + Circle::new((0, 0), 6, TEXT.stroke_width(2));
            chart.draw_series(std::iter::once(mark)).map_err(re)?;
        }
        let overlaps =
            |a: &[i32; 4], b: &[i32; 4]| a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3];
        for ((mx, my, label, _), &(cx, cy)) in self.markers.iter().zip(&centres) {
            let (tw, th) = main.estimate_text_size(label, &style).map_err(re)?;
            let (tw, th) = (tw as i32, th as i32);
            // (box relative to the marker, text anchor, text position)
            let corners = [
                (
                    [9, -12 - th, 13 + tw, -6],
                    (11, -8),
                    HPos::Left,
                    VPos::Bottom,
                ),
                ([9, 6, 13 + tw, 12 + th], (11, 8), HPos::Left, VPos::Top),
                (
                    [-13 - tw, -12 - th, -9, -6],
                    (-11, -8),
                    HPos::Right,
                    VPos::Bottom,
                ),
                ([-13 - tw, 6, -9, 12 + th], (-11, 8), HPos::Right, VPos::Top),
            ];
            let abs = |r: &[i32; 4]| [cx + r[0], cy + r[1], cx + r[2], cy + r[3]];
            let pick = corners
                .iter()
                .find(|c| !taken.iter().any(|t| overlaps(&abs(&c.0), t)))
                .unwrap_or(&corners[0]);
            taken.push(abs(&pick.0));
            let r = pick.0;
            // The label on a light box, readable over dark and light cells alike.
            let text = EmptyElement::at((*mx, *my))
                + Rectangle::new([(r[0], r[1]), (r[2], r[3])], WHITE.mix(0.8).filled())
                + Text::new(
                    label.clone(),
                    pick.1,
                    style.clone().pos(Pos::new(pick.2, pick.3)),
                );
            chart.draw_series(std::iter::once(text)).map_err(re)?;
        }
        frame(&chart.plotting_area().strip_coord_spec())?;
        self.draw_bar(&bar, k, lo, hi)
    }

    fn draw_bar<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        k: usize,
        lo: f64,
        hi: f64,
    ) -> Result<(), String> {
        let (_, h) = area.dim_in_pixel();
        // Align with the plotting rectangle: 10 px top margin, 70 + 4 px below.
        let (top, bottom) = (10i32, h as i32 - 74);
        let (x0, x1) = (12i32, 40i32);
        let steps = 120;
        for s in 0..steps {
            let t0 = s as f64 / steps as f64;
            let t1 = (s + 1) as f64 / steps as f64;
            let ya = bottom - ((bottom - top) as f64 * t1).round() as i32;
            let yb = bottom - ((bottom - top) as f64 * t0).round() as i32;
            let c = sequential(0.5 * (t0 + t1));
            area.draw(&Rectangle::new([(x0, ya), (x1, yb)], rgb(c).filled()))
                .map_err(re)?;
        }
        area.draw(&Rectangle::new(
            [(x0, top), (x1, bottom)],
            AXIS.stroke_width(1),
        ))
        .map_err(re)?;
        let t = ticks(lo, hi, 6);
        let span = if hi > lo { hi - lo } else { 1.0 };
        for &v in &t.values {
            let y = bottom - ((v - lo) / span * (bottom - top) as f64).round() as i32;
            area.draw(&PathElement::new(
                vec![(x1, y), (x1 + 6, y)],
                AXIS.stroke_width(1),
            ))
            .map_err(re)?;
            area.draw(&Text::new(
                t.format.format(v),
                (x1 + 10, y),
                font(TICK_PX).pos(Pos::new(HPos::Left, VPos::Center)),
            ))
            .map_err(re)?;
        }
        let unit = &self.panels[k].unit;
        area.draw(&Text::new(
            unit.clone(),
            (x0, bottom + 16),
            font(TICK_PX).pos(Pos::new(HPos::Left, VPos::Top)),
        ))
        .map_err(re)?;
        Ok(())
    }
}

impl Scene for HeatMaps {
    fn size(&self) -> (u32, u32) {
        heat_map_size(self.panels.len())
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let body = root
            .margin(6, 0, 0, 0)
            .titled(&self.title, bold(TITLE_PX))
            .map_err(re)?;
        let (_, h) = body.dim_in_pixel();
        // The note under the maps: one line per `\n`, each shrunk to fit the width.
        let note_lines: Vec<&str> = self
            .note
            .as_deref()
            .map(|n| n.lines().collect())
            .unwrap_or_default();
        let foot_h = 16 + 28 * note_lines.len() as u32;
        let (body, foot) = match &self.note {
            Some(_) => body.split_vertically(h.saturating_sub(foot_h)),
            None => (body.clone(), body.clone()),
        };
        let (fw, _) = foot.dim_in_pixel();
        for (i, line) in note_lines.iter().enumerate() {
            let (text, style) =
                super::panels::fit_line(&foot, line, TICK_PX, 14.0, fw as f64 - 40.0, false)?;
            foot.draw(&Text::new(
                text,
                (20, 8 + 28 * i as i32),
                style.pos(Pos::new(HPos::Left, VPos::Top)),
            ))
            .map_err(re)?;
        }
        let cells = body.split_evenly((1, self.panels.len()));
        for (k, cell) in cells.iter().enumerate() {
            self.draw_panel(cell, k)?;
        }
        Ok(())
    }
}

/// Writes `stem.png` and `stem.svg`: one heat map per panel over the `xs` × `ys` grid, with
/// `markers` on every panel and an optional `note` under them. Errors: no panels, empty or
/// non-finite axes, a panel of the wrong size, a non-finite marker coordinate. Markers outside
/// the grid are left out.
pub fn heat_maps(
    stem: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    xs: &[f64],
    ys: &[f64],
    panels: &[HeatPanel],
    markers: &[MapMarker],
    note: Option<&str>,
) -> Result<Vec<PathBuf>, PlotError> {
    if panels.is_empty() {
        return Err(PlotError::Empty("heat map without panels".into()));
    }
    if xs.is_empty() || ys.is_empty() {
        return Err(PlotError::Empty("heat map with an empty axis".into()));
    }
    for (what, axis) in [("x axis", xs), ("y axis", ys)] {
        if let Some(i) = axis.iter().position(|v| !v.is_finite()) {
            return Err(PlotError::NonFinite {
                what: what.into(),
                index: i,
            });
        }
    }
    let mut ranges = Vec::with_capacity(panels.len());
    for p in panels {
        if p.values.len() != xs.len() * ys.len() {
            return Err(PlotError::Invalid(format!(
                "panel `{}` has {} values for a {} × {} grid",
                p.title,
                p.values.len(),
                xs.len(),
                ys.len()
            )));
        }
        let range = match p.range {
            Some(r) => r,
            None => {
                let finite = p.values.iter().flatten().filter(|v| v.is_finite());
                let lo = finite.clone().fold(f64::INFINITY, |a, &b| a.min(b));
                let hi = finite.fold(f64::NEG_INFINITY, |a, &b| a.max(b));
                if lo.is_finite() {
                    (lo, hi)
                } else {
                    (0.0, 1.0)
                }
            }
        };
        ranges.push(range);
    }
    let mut placed = Vec::new();
    for (i, m) in markers.iter().enumerate() {
        if !(m.x.is_finite() && m.y.is_finite()) {
            return Err(PlotError::NonFinite {
                what: format!("marker `{}`", m.label),
                index: i,
            });
        }
        if let (Some(x), Some(y)) = (index_of(xs, m.x), index_of(ys, m.y)) {
            placed.push((x, y, m.label.clone(), m.filled));
        }
    }
    let scene = HeatMaps {
        title: title.to_string(),
        x_label: x_label.to_string(),
        y_label: y_label.to_string(),
        xs: xs.to_vec(),
        ys: ys.to_vec(),
        panels: panels.to_vec(),
        ranges,
        markers: placed,
        note: note.map(str::to_string),
    };
    write_png_svg(stem, &scene)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markers_interpolate_between_cells() {
        let axis = [0.5, 0.8, 1.0, 1.5];
        assert_eq!(index_of(&axis, 0.8), Some(1.0));
        assert!((index_of(&axis, 1.25).unwrap() - 2.5).abs() < 1e-12);
        assert_eq!(index_of(&axis, 2.0), None);
        let down = [3.0, 2.0, 1.0];
        assert!((index_of(&down, 2.5).unwrap() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn value_labels_are_short() {
        assert_eq!(short_number(0.65), "0.65");
        assert_eq!(short_number(1.0), "1");
        assert_eq!(short_number(0.001), "0.001");
        assert_eq!(short_number(31.25), "31.25");
        assert_eq!(short_number(1e-5), "1.00e\u{2212}5");
    }
}
