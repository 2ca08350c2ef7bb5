//! The number and caption of every figure spermsim writes, in one table.
//!
//! Why one table: a figure's title (which starts with its number), the report's list of
//! figures and the figure tests must agree. The figure code takes the number from here, the
//! reports print the captions from here, and a test checks that every figure written by a
//! study, a run, a sweep and the wall study has an entry.

use std::fmt::Write as _;
use std::path::Path;

/// Number and caption of one figure, keyed by its file stem (`fig4_clamped_beat` for
/// `figures/fig4_clamped_beat.png`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Caption {
    /// File stem, without folder or extension.
    pub stem: &'static str,
    /// Figure number as printed in its title, e.g. `"4"`, `"5a"`, `"W1"`.
    pub number: &'static str,
    /// The caption: what is shown, in which units, and what the colours mean.
    pub caption: &'static str,
}

const fn c(stem: &'static str, number: &'static str, caption: &'static str) -> Caption {
    Caption {
        stem,
        number,
        caption,
    }
}

/// Every figure: the free-space study (numbers follow the paper's Figs. 4–8, then 9–12), the
/// study near a wall (W1–W5), a single run (R1–R4) and a sweep's map (S1).
pub const CAPTIONS: &[Caption] = &[
    c("fig4_clamped_beat", "4", "The normal cell clamped at its head tip (paper Fig. 4): twelve flagellar centrelines and head outlines equally spaced over the clamped run, coloured from dark (first frame) to yellow (last; times in the key). (a) oblique 3D view; (b)–(d) the x–y, x–z and y–z projections, each at equal aspect on its own scale. Lengths in µm."),
    c("fig5_normal_swimming", "5a", "The normal cell swimming freely (paper Fig. 5a): three frames over one turn of its helix, each in its own colour (times in the key), and the head centroid's path over three turns in black (six frames tangle into one knot). (a) oblique 3D view; (b)–(d) projections at equal aspect, each on its own scale. Lengths in µm."),
    c("fig5_normal_head_path", "5b", "The normal cell's head centroid path (paper Fig. 5b–e). (a), (b): the whole run in the x–y and x–z planes, the raw path in grey under its average over one turn of the helix in blue, axes fitted to the data (the vertical stretch is stated). (c), (d): the first three beat periods enlarged, at equal aspect. Lengths in µm."),
    c("fig6_paths", "6", "Head paths of every model over the free-swimming run (paper Fig. 6), one row per model (labelled at the left), rows offset vertically by the stated spacing. The raw path is grey; its average over each beat period is in the model's colour. (a) forward plane x–y; (b) upward plane x–z. Lengths in µm; the scale bar gives the vertical scale."),
    c("fig7_kinetics", "7", "Beat and swimming measures of every model (paper Fig. 7), one bar per model in its colour: (a) maximum amplitude in the swimming frame, (b) the paper's wavelength λ = v/f with f the head-rotation frequency, (c) that frequency, (d) distance along the progression axis, (e) the paper's angular velocity w = v/r, (f) linear velocity, (g) the body-frame beat frequency (not the paper's f), (h) RMS forward (dark grey) and lateral (light grey) momentum m·v in pg·µm/s."),
    c("fig8_15min_paths", "8a", "Predicted paths of every model over the prediction window by exact screw composition (paper Fig. 8), in mm, colours as in the key. (a) x–y, (b) x–z; axes fitted to the data, with the vertical exaggeration stated in each panel caption (angles are steeper than in reality by that factor)."),
    c("fig8_polynomial_paths", "8b", "The paper's method for comparison: a polynomial fitted to the free-swimming run and extrapolated over the prediction window, in mm, colours as in the key. (a) x–y and (b) x–z over the whole extent; (c), (d) the region near the origin enlarged to the paths that reach at most a fifth as far as the longest (the slow models')."),
    c("prediction_error", "9", "How far the predictions are from the exact path, as a fraction of the distance travelled. (a) at the end of the window: the polynomial after the prediction window (solid bars) and the screw composition at the end of the direct check (light bars), one pair per model. (b) over time, logarithmic axes: the normal cell in colour (polynomial solid, screw dashed), every other model in grey."),
    c("population_progress", "10", "Progress along the normal cell's axis at the end of the prediction window in the noisy population, per model: bar from the 25th to the 75th percentile, black line at the median, whiskers from the 5th to the 95th percentile; the dashed line is the target distance. Reaching the target counts a first passage at any time, so a model can reach it more often than its median end point suggests. Progress in µm."),
    c("population_paths_normal", "11", "Paths of the normal cell's noisy population over the prediction window, every simulated cell in one colour, starting at the origin; (a) x–y and (b) x–z at equal aspect. Lengths in µm."),
    c("sensitivity", "12", "Which conclusions of the study survive each variant (columns: rotational diffusion Dᵣ scaled, the beat envelope proportional to tail length, other noise seeds). Green: the conclusion holds; orange: it changes, and the cell lists the models whose result changes; red: contradicted; grey: not computed."),
    c("accumulation", "W1", "Head centroid height above the surface for every model over the prediction window, colours as in the key. (a) the whole range; (b) the first 10 µm enlarged, a dark line at 5 µm: below it lies the band where an accumulating cell would stay. Height in µm, time in minutes."),
    c("accumulation_first_minute", "W2", "Head centroid height above the surface in the first minute of the prediction, where a cell either settles at the surface or leaves it; colours as in the key. Height in µm, time in s."),
    c("window_height", "W3", "Head centroid height above the surface during the directly simulated window, one panel per model. Height in µm, time in s."),
    c("paths_from_above", "W4", "Paths over the prediction window seen from above (x–y at equal aspect), one panel per model, starting at the dot. Lengths in µm."),
    c("window_from_above", "W5", "Paths during the directly simulated window: (a) seen from above (x–y) and (b) from the side (x–z, z the height), at equal aspect; colours as in the key. Lengths in µm."),
    c("head_path", "R1", "Head centroid path of the run: (a) oblique 3D view and (b)–(d) the x–y, x–z and y–z projections, at equal aspect. Lengths in µm."),
    c("height", "R2", "Head centroid height above the wall against time. Height in µm, time in s."),
    c("pitch", "R3", "Pitch of the head axis to the wall against time; positive when the head points away from the wall. Angle in degrees, time in s."),
    c("path_from_above", "R4", "Head centroid path seen from above (x–y at equal aspect), as a microscope over the wall sees it. Lengths in µm."),
    c("map", "S1", "A two-axis sweep as heat maps over the grid: each cell is one sweep point, the axes are the swept values (categorical: cells are equally spaced whatever the values), colours as in each panel's colour bar. In a fraction panel, a hatched cell has a 95 % Wilson interval wider than 0.2, so its colour is uncertain. Grey: the point failed or has no value."),
];

/// The entry of figure `stem`, if it has one.
pub fn caption(stem: &str) -> Option<&'static Caption> {
    CAPTIONS.iter().find(|c| c.stem == stem)
}

/// The number of figure `stem` (`"?"` for an unknown stem, which a test forbids).
pub fn number(stem: &str) -> &'static str {
    caption(stem).map(|c| c.number).unwrap_or("?")
}

/// A markdown "Figures" section listing the `figures` (paths of stems, e.g.
/// `figures/fig4_clamped_beat`, with or without extension) with their numbers and captions,
/// in the table's order. Empty when none of them has an entry.
pub fn figures_section(figures: &[impl AsRef<Path>]) -> String {
    let mut s = String::new();
    let stem_of = |p: &Path| {
        p.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let have: Vec<(String, String)> = figures
        .iter()
        .map(|p| {
            let p = p.as_ref();
            let base = p.with_extension("");
            (stem_of(p), base.display().to_string())
        })
        .collect();
    for c in CAPTIONS {
        if let Some((_, base)) = have.iter().find(|(s, _)| s == c.stem) {
            if s.is_empty() {
                s.push_str("## Figures\n\n");
            }
            let _ = writeln!(
                s,
                "- **Fig. {}** ([{base}.png]({base}.png), [svg]({base}.svg)): {}",
                c.number, c.caption
            );
        }
    }
    if !s.is_empty() {
        s.push('\n');
    }
    s
}
