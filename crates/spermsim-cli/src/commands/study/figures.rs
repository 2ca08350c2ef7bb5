//! Figures and videos of the study: the paper's Figs. 4–8 (PNG + SVG), the prediction-error
//! figure, the population figure, Videos S1 (the 15 cells side by side) and S5 (the normal cell
//! close up) as animated GIFs (MP4 too when ffmpeg is on the PATH), and the ParaView time series
//! of the swimming normal cell with its surface mesh.

use crate::export::pvd::write_pvd_series;
use crate::plot::captions::number;
use crate::plot::grid::{panel_grid, Aspect, GridPanel};
use crate::plot::study::{
    self as study_plot, BarPanel, ErrorCurve, ModelStyle, OffsetPanel, OffsetPath,
    PredictionLabels, Survival, TileLines,
};
use crate::plot::{self, palette_color, sequential, Curve3, PlaneScale, Projection, Series2};
use anyhow::{anyhow, Result};
use glam::DVec3;
use rayon::prelude::*;
use spermsim::geometry::tube::Centreline;
use spermsim::geometry::{CellGeometry, MeshOptions};
use spermsim::study::{Conclusion, ModelResult, StudyConfig, StudyResult, Verdict};
use spermsim::swim::Trajectory;
use std::path::{Path, PathBuf};

/// Number of figure stages of [`write_figures`] (progress units).
pub const FIGURES: usize = 9;
/// Number of video stages of [`write_videos`].
pub const VIDEOS: usize = 3;

const LABELS: [&str; 3] = ["x (µm)", "y (µm)", "z (µm)"];

fn um(p: DVec3) -> [f64; 3] {
    (p * 1e6).to_array()
}

/// Legend label of a model.
pub fn label(m: &ModelResult) -> String {
    format!("{} {}", m.id, m.name)
}

/// Head path of a trajectory (µm), at most `max` points.
fn head_path(traj: &Trajectory, max: usize) -> Vec<[f64; 3]> {
    let stride = traj.poses.len().div_ceil(max).max(1);
    traj.poses
        .iter()
        .step_by(stride)
        .map(|p| um(p.position))
        .collect()
}

/// Lab-frame flagellum (µm) of model `m` at sample `k` of `traj`.
pub fn lab_flagellum(m: &ModelResult, traj: &Trajectory, k: usize) -> Result<Vec<[f64; 3]>> {
    let sw = m
        .model
        .swimmer(spermsim::swim::Mode::Free)
        .map_err(|e| anyhow!("{e}"))?;
    let mut st = m.model.beat.new_state();
    let pose = traj.poses[k];
    Ok(sw
        .centreline(traj.t[k], &mut st)
        .into_iter()
        .map(|x| um(pose.apply(x)))
        .collect())
}

/// Lab-frame head outline (µm) at sample `k`.
pub fn lab_head(m: &ModelResult, traj: &Trajectory, k: usize) -> Vec<[f64; 3]> {
    let pose = traj.poses[k];
    m.model
        .head_outline
        .iter()
        .map(|x| um(pose.apply(*x)))
        .collect()
}

fn plot_err(what: &str) -> impl Fn(plot::PlotError) -> anyhow::Error + '_ {
    move |e| anyhow!("{what}: {e}")
}

/// Write every figure into `dir/figures`; returns the stems written (relative to `dir`).
pub fn write_figures(
    dir: &Path,
    study: &StudyResult,
    cfg: &StudyConfig,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<PathBuf>> {
    let fdir = dir.join("figures");
    std::fs::create_dir_all(&fdir)?;
    let mut stems = Vec::new();
    let normal = &study.models[study.normal];
    let mut push = |name: &str| {
        stems.push(PathBuf::from("figures").join(name));
        fdir.join(name)
    };

    // Fig. 4: the normal cell clamped at its head tip, 12 frames over the clamped run.
    let c = &study.clamped;
    let n = c.poses.len();
    let frames = 12;
    let mut curves = Vec::new();
    for f in 0..frames {
        let k = f * (n - 1) / frames;
        let col = sequential(f as f64 / (frames - 1) as f64);
        // The flagella carry the key (time → colour); the heads share it unlabelled.
        curves.push(
            Curve3::new(format!("t = {:.3} s", c.t[k]), lab_flagellum(normal, c, k)?)
                .with_color(col),
        );
        curves.push(Curve3::new("", lab_head(normal, c, k)).with_color(col));
    }
    plot::projections_scaled(
        &push("fig4_clamped_beat"),
        &format!(
            "Fig. {}: cell {} ({}) clamped at the head tip, 12 frames over {:.2} s",
            number("fig4_clamped_beat"),
            normal.id,
            normal.name,
            c.duration_s()
        ),
        LABELS,
        &curves,
        &[
            Projection::Oblique,
            Projection::Xy,
            Projection::Xz,
            Projection::Yz,
        ],
        PlaneScale::Own,
    )
    .map_err(plot_err("Fig. 4"))?;
    tick();

    // Fig. 5: the normal cell swimming: (a) six frames over one turn of its helix (a close-up,
    // equal aspect), (b–e) its head path over the whole run (each axis fitted to the data, so
    // the few-µm side-to-side motion over hundreds of µm stays visible).
    let tr = &normal.trajectory;
    let n = tr.poses.len();
    let turn = normal.helix.turn_period_s.min(tr.duration_s());
    let last = ((turn / tr.step_s).round() as usize).clamp(5, n - 1);
    // Three frames (six tangle into one knot) and the head path over three turns, drawn wide
    // and black so that it stands out from the flagella.
    let path_end = ((3.0 * turn / tr.step_s).round() as usize).clamp(last, n - 1);
    let mut curves = vec![Curve3::new(
        "head centroid path (3 turns)",
        tr.poses[..=path_end]
            .iter()
            .map(|p| um(p.position))
            .collect(),
    )
    .with_color([0x20, 0x20, 0x20])
    .with_width(3)];
    for f in 0..3 {
        let k = f * last / 3;
        let col = palette_color([0, 1, 3][f]);
        let t = tr.t[k];
        curves.push(
            Curve3::new(format!("t = {:.3} s", t), lab_flagellum(normal, tr, k)?).with_color(col),
        );
        curves.push(Curve3::new("", lab_head(normal, tr, k)).with_color(col));
    }
    plot::projections_scaled(
        &push("fig5_normal_swimming"),
        &format!(
            "Fig. {}: cell {} ({}) swimming, three frames over one turn ({:.3} s)",
            number("fig5_normal_swimming"),
            normal.id,
            normal.name,
            tr.t[last]
        ),
        LABELS,
        &curves,
        &[
            Projection::Oblique,
            Projection::Xy,
            Projection::Xz,
            Projection::Yz,
        ],
        PlaneScale::Own,
    )
    .map_err(plot_err("Fig. 5"))?;
    write_head_path_figure(&push("fig5_normal_head_path"), normal)?;
    tick();

    // Fig. 6: all paths, forward (x–y) and upward (x–z), one row per model, the beat-averaged
    // path over the raw one.
    write_fig6(&push("fig6_paths"), study, cfg)?;
    tick();

    // Fig. 7: kinetic parameters.
    write_fig7(&push("fig7_kinetics"), study)?;
    tick();

    // Fig. 8: the 15-minute paths (exact screw composition), x–y and x–z.
    let minutes = study.models[study.normal].prediction.duration_s / 60.0;
    let screw = |m: &ModelResult| m.prediction.screw_m.clone();
    let stem8 = push("fig8_15min_paths");
    write_paths_mm(
        &stem8,
        &format!(
            "Fig. {}: predicted paths over {minutes:.0} min (exact screw composition)",
            number("fig8_15min_paths")
        ),
        study,
        &screw,
        false,
    )
    .map_err(plot_err("Fig. 8"))?;
    // The paper's method for comparison: the polynomial extrapolations.
    let poly = |m: &ModelResult| m.prediction.poly_m.clone();
    write_paths_mm(
        &push("fig8_polynomial_paths"),
        &format!(
            "Fig. {}: the paper's method, degree-{} fit to {:.0} s, extrapolated to {minutes:.0} min",
            number("fig8_polynomial_paths"),
            cfg.poly_degree,
            cfg.run.duration_s
        ),
        study,
        &poly,
        true,
    )
    .map_err(plot_err("Fig. 8 polynomial"))?;
    tick();

    // Prediction error: how far (a) ends from (b), and (b) from (c).
    write_prediction_error(&push("prediction_error"), study)?;
    tick();

    // Which conclusions survive which variant.
    if let Some(sens) = &study.sensitivity {
        if !sens.variants.is_empty() || sens.seeds.is_some() {
            write_sensitivity(&push("sensitivity"), sens)?;
        }
    }
    tick();

    // Population: the normal cell's noisy paths and every model's progress distribution.
    if study.models.iter().any(|m| m.population.is_some()) {
        write_population(
            &push("population_progress"),
            &push("population_paths_normal"),
            study,
            cfg,
        )?;
    }
    tick();
    Ok(stems)
}

/// The normal cell's head path: the whole run in x–y and x–z (axes fitted, stretch stated)
/// beside its first three beat periods enlarged at equal aspect.
fn write_head_path_figure(stem: &Path, normal: &ModelResult) -> Result<()> {
    let tr = &normal.trajectory;
    let whole = head_path(tr, 20_000);
    let beats = (3 * tr.steps_per_period.max(1)).min(tr.poses.len() - 1);
    let few: Vec<[f64; 3]> = tr.poses[..=beats].iter().map(|p| um(p.position)).collect();
    let plane = |pts: &[[f64; 3]], a: usize, b: usize| {
        vec![
            Series2::line("", pts.iter().map(|p| (p[a], p[b])).collect()).with_style(
                plot::Style::line()
                    .with_color(palette_color(0))
                    .with_width(2),
            ),
        ]
    };
    // The whole run: the raw path in grey (a band at this scale) under its average over one
    // turn of the helix (the beat and the head's rotation both averaged out), which shows the
    // drift the band hides.
    let all: Vec<[f64; 3]> = tr.poses.iter().map(|p| um(p.position)).collect();
    let turn_steps = (normal.helix.turn_period_s / tr.step_s).round();
    let turn_steps = if turn_steps.is_finite() && turn_steps >= 1.0 {
        (turn_steps as usize).min(all.len() / 2).max(1)
    } else {
        tr.steps_per_period
    };
    let avg = moving_average(&all, turn_steps);
    let whole_plane = |a: usize, b: usize| {
        vec![
            Series2::line("", whole.iter().map(|p| (p[a], p[b])).collect()).with_style(
                plot::Style::line()
                    .with_color(study_plot::RAW_PATH_GREY)
                    .with_width(1),
            ),
            Series2::line("", avg.iter().step_by(4).map(|p| (p[a], p[b])).collect()).with_style(
                plot::Style::line()
                    .with_color(palette_color(0))
                    .with_width(3),
            ),
        ]
    };
    let t_few = tr.t[beats];
    panel_grid(
        stem,
        &format!(
            "Fig. {}: head centroid path of cell {} ({}), {:.0} s",
            number("fig5_normal_head_path"),
            normal.id,
            normal.name,
            tr.duration_s()
        ),
        plot::FIGURE_SIZE,
        2,
        &[
            GridPanel::new(
                "(a) x–y, whole run",
                LABELS[0],
                LABELS[1],
                whole_plane(0, 1),
            )
            .with_aspect(Aspect::FitStated),
            GridPanel::new(
                "(b) x–z, whole run",
                LABELS[0],
                LABELS[2],
                whole_plane(0, 2),
            )
            .with_aspect(Aspect::FitStated),
            GridPanel::new(
                format!("(c) x–y, first 3 beats ({t_few:.2} s)"),
                LABELS[0],
                LABELS[1],
                plane(&few, 0, 1),
            )
            .with_aspect(Aspect::Equal),
            GridPanel::new(
                format!("(d) x–z, first 3 beats ({t_few:.2} s)"),
                LABELS[0],
                LABELS[2],
                plane(&few, 0, 2),
            )
            .with_aspect(Aspect::Equal),
        ],
        &[
            ("raw path".to_string(), study_plot::RAW_PATH_GREY),
            ("averaged over one turn".to_string(), palette_color(0)),
        ],
    )
    .map_err(plot_err("Fig. 5 head path"))?;
    Ok(())
}

/// Every model's predicted path in mm, x–y and x–z with the vertical exaggeration stated; with
/// `zoom`, also the region near the origin enlarged (where slow models' short paths lie).
fn write_paths_mm(
    stem: &Path,
    title: &str,
    study: &StudyResult,
    path_m: &dyn Fn(&ModelResult) -> Vec<[f64; 3]>,
    zoom: bool,
) -> std::result::Result<Vec<PathBuf>, plot::PlotError> {
    let mm: Vec<Vec<[f64; 3]>> = study
        .models
        .iter()
        .map(|m| path_m(m).iter().map(|p| p.map(|v| v * 1e3)).collect())
        .collect();
    let series = |a: usize, b: usize| -> Vec<Series2> {
        mm.iter()
            .enumerate()
            .map(|(i, p)| {
                Series2::line("", p.iter().map(|q| (q[a], q[b])).collect()).with_style(
                    plot::Style::line()
                        .with_color(palette_color(i))
                        .with_width(2),
                )
            })
            .collect()
    };
    let lab = ["x (mm)", "y (mm)", "z (mm)"];
    let mut panels = vec![
        GridPanel::new("(a) x–y", lab[0], lab[1], series(0, 1)).with_aspect(Aspect::FitStated),
        GridPanel::new("(b) x–z", lab[0], lab[2], series(0, 2)).with_aspect(Aspect::FitStated),
    ];
    let cols = if zoom {
        // The zoom holds the short paths: those reaching at most a fifth as far as the longest
        // (at least the shortest one).
        let reach = |p: &Vec<[f64; 3]>| {
            p.iter()
                .map(|q| q[0].abs().max(q[1].abs()).max(q[2].abs()))
                .fold(0.0, f64::max)
        };
        let mut ext: Vec<f64> = mm.iter().map(reach).collect();
        ext.sort_by(f64::total_cmp);
        let r = (0.2 * ext[ext.len() - 1]).max(ext[0]);
        let inside: Vec<&Vec<[f64; 3]>> = mm.iter().filter(|p| reach(p) <= r).collect();
        let bounds = |k: usize| {
            let (lo, hi) = inside
                .iter()
                .flat_map(|p| p.iter().map(move |q| q[k]))
                .fold((0.0f64, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
            let pad = 0.05 * (hi - lo).max(1e-6);
            (lo - pad, hi + pad)
        };
        let (xb, yb, zb) = (bounds(0), bounds(1), bounds(2));
        panels.push(
            GridPanel::new("(c) x–y near the origin", lab[0], lab[1], series(0, 1))
                .with_aspect(Aspect::FitStated)
                .with_x_range(xb.0, xb.1)
                .with_y_range(yb.0, yb.1),
        );
        panels.push(
            GridPanel::new("(d) x–z near the origin", lab[0], lab[2], series(0, 2))
                .with_aspect(Aspect::FitStated)
                .with_x_range(xb.0, xb.1)
                .with_y_range(zb.0, zb.1),
        );
        2
    } else {
        1
    };
    let legend: Vec<(String, plot::Rgb)> = study
        .models
        .iter()
        .enumerate()
        .map(|(i, m)| (label(m), palette_color(i)))
        .collect();
    let size = if zoom {
        (1600, 1000)
    } else {
        plot::FIGURE_SIZE
    };
    panel_grid(stem, title, size, cols, &panels, &legend)
}

/// Model styles (id, legend label, palette colour) in model order.
pub fn styles(study: &StudyResult) -> Vec<ModelStyle> {
    study
        .models
        .iter()
        .enumerate()
        .map(|(i, m)| ModelStyle {
            id: m.id.clone(),
            label: label(m),
            color: palette_color(i),
        })
        .collect()
}

fn write_fig7(stem: &Path, study: &StudyResult) -> Result<()> {
    let col = |f: &dyn Fn(&ModelResult) -> f64| study.models.iter().map(f).collect::<Vec<f64>>();
    let panel = |title: &str, unit: &str, values: Vec<f64>| BarPanel {
        title: title.to_string(),
        y_label: unit.to_string(),
        values,
    };
    let panels = [
        panel(
            "(a) maximum amplitude, swimming frame",
            "amplitude (µm)",
            col(&|m| m.measures.max_amplitude_swimming_frame_um),
        ),
        panel(
            "(b) wavelength λ = v/f (f: head rotation)",
            "λ (µm)",
            col(&|m| m.measures.linear_velocity_um_s / m.measures.head_rotation_frequency_hz),
        ),
        panel(
            "(c) frequency f: head rotation",
            "f (Hz)",
            col(&|m| m.measures.head_rotation_frequency_hz),
        ),
        panel(
            "(d) distance along the progression axis",
            "distance (µm)",
            col(&|m| m.measures.distance_um),
        ),
        panel(
            "(e) angular velocity w = v/r",
            "w (rad/s)",
            col(&|m| m.measures.paper_angular_velocity_v_over_r_rad_s),
        ),
        panel(
            "(f) linear velocity",
            "v (µm/s)",
            col(&|m| m.measures.linear_velocity_um_s),
        ),
        panel(
            "(g) body-frame beat (not the paper's f)",
            "beat frequency (Hz)",
            col(&|m| m.beat.beat_frequency_hz),
        ),
    ];
    // kg·m/s → pg·µm/s: 1 pg = 1e-15 kg, 1 µm/s = 1e-6 m/s.
    let fwd = col(&|m| m.measures.momentum_forward_kg_m_s * 1e21);
    let lat = col(&|m| m.measures.momentum_lateral_kg_m_s * 1e21);
    let run_s = study
        .models
        .first()
        .map(|m| m.trajectory.duration_s())
        .unwrap_or(0.0);
    study_plot::kinetics_figure(
        stem,
        &format!(
            "Fig. {}: kinetic parameters of the {} models ({run_s:.0} s of free swimming)",
            number("fig7_kinetics"),
            study.models.len()
        ),
        &styles(study),
        &panels,
        Some((
            "(h) momentum m·v: forward vs lateral (RMS)",
            "momentum (pg·µm/s)",
            ("forward", &fwd),
            ("lateral", &lat),
        )),
    )
    .map_err(plot_err("Fig. 7"))?;
    Ok(())
}

/// Moving average of `pts` over windows of `n` consecutive points (one beat period), one value
/// per window start.
fn moving_average(pts: &[[f64; 3]], n: usize) -> Vec<[f64; 3]> {
    if n <= 1 || pts.len() <= n {
        return pts.to_vec();
    }
    let mut sum = [0.0; 3];
    for p in &pts[..n] {
        for k in 0..3 {
            sum[k] += p[k];
        }
    }
    let mut out = Vec::with_capacity(pts.len() - n + 1);
    for i in 0..=pts.len() - n {
        out.push(sum.map(|v| v / n as f64));
        if i + n < pts.len() {
            for k in 0..3 {
                sum[k] += pts[i + n][k] - pts[i][k];
            }
        }
    }
    out
}

fn write_fig6(stem: &Path, study: &StudyResult, cfg: &StudyConfig) -> Result<()> {
    // Raw head paths (≤ 4000 points) and their averages over one beat period (≤ 1500 points).
    // (raw, beat-averaged) per model.
    type Paths = (Vec<[f64; 3]>, Vec<[f64; 3]>);
    let paths: Vec<Paths> = study
        .models
        .iter()
        .map(|m| {
            let tr = &m.trajectory;
            let all: Vec<[f64; 3]> = tr.poses.iter().map(|p| um(p.position)).collect();
            let avg = moving_average(&all, tr.steps_per_period);
            let thin = |v: Vec<[f64; 3]>, max: usize| -> Vec<[f64; 3]> {
                let stride = v.len().div_ceil(max).max(1);
                v.into_iter().step_by(stride).collect()
            };
            (thin(all, 4000), thin(avg, 1500))
        })
        .collect();
    // Rows far enough apart that no two models' paths overlap in either projection.
    let mut spread = 0.0f64;
    for (raw, _) in &paths {
        for k in [1, 2] {
            let (lo, hi) = raw
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p[k]), b.max(p[k])));
            spread = spread.max(hi - lo);
        }
    }
    let spacing = (1.1 * spread).max(1.0).ceil();
    let panel = |k: usize, caption: &str| OffsetPanel {
        caption: caption.to_string(),
        x_label: LABELS[0].to_string(),
        y_label: format!("{} (rows {spacing:.0} µm apart)", ["x", "y", "z"][k]),
        paths: paths
            .iter()
            .map(|(raw, avg)| {
                let start = raw.first().map(|p| p[k]).unwrap_or(0.0);
                OffsetPath {
                    raw: raw.iter().map(|p| (p[0], p[k] - start)).collect(),
                    averaged: avg.iter().map(|p| (p[0], p[k] - start)).collect(),
                }
            })
            .collect(),
    };
    study_plot::offset_paths_figure(
        stem,
        &format!(
            "Fig. {}: head paths over {:.0} s, raw (grey) and averaged over each beat",
            number("fig6_paths"),
            cfg.run.duration_s
        ),
        &styles(study),
        &[panel(1, "(a) forward: x–y"), panel(2, "(b) upward: x–z")],
        spacing,
    )
    .map_err(plot_err("Fig. 6"))?;
    Ok(())
}

fn write_sensitivity(stem: &Path, sens: &spermsim::study::SensitivityResult) -> Result<()> {
    // "D_r" is the rotational diffusion coefficient: a real subscript in the figure.
    let mut columns: Vec<String> = sens
        .variants
        .iter()
        .map(|v| v.label.replace("D_r", "Dᵣ"))
        .collect();
    let mut verdicts: Vec<&[spermsim::study::VerdictRow]> = sens
        .variants
        .iter()
        .map(|v| v.verdicts.as_slice())
        .collect();
    if let Some(st) = &sens.seeds {
        columns.push(format!(
            "seeds {}–{}",
            st.seeds.get(1).copied().unwrap_or(0),
            st.seeds.last().copied().unwrap_or(0)
        ));
        verdicts.push(&st.verdicts);
    }
    let rows: Vec<String> = Conclusion::ALL
        .iter()
        .map(|c| c.label().to_string())
        .collect();
    let cells: Vec<Vec<(Survival, String)>> = Conclusion::ALL
        .iter()
        .map(|c| {
            verdicts
                .iter()
                .map(|vs| {
                    let v = vs.iter().find(|v| v.conclusion == *c);
                    match v {
                        Some(v) => (
                            match v.verdict {
                                Verdict::Holds => Survival::Holds,
                                Verdict::Changes => Survival::Changes,
                                Verdict::Contradicts => Survival::Contradicted,
                                Verdict::NotComputed => Survival::NotComputed,
                            },
                            if v.models.is_empty() {
                                String::new()
                            } else {
                                v.models.join(" ")
                            },
                        ),
                        None => (Survival::NotComputed, String::new()),
                    }
                })
                .collect()
        })
        .collect();
    study_plot::survival_figure(
        stem,
        &format!(
            "Fig. {}: which conclusions survive each variant (cells: the models that change)",
            number("sensitivity")
        ),
        &rows,
        &columns,
        &cells,
    )
    .map_err(plot_err("sensitivity"))?;
    Ok(())
}

fn write_prediction_error(stem: &Path, study: &StudyResult) -> Result<()> {
    // (a) against the exact path (b) over the whole window, for every model; (b) against the
    // direct simulation (c) over the check, where it ran. Both relative to the distance
    // travelled, so that the two are comparable whatever the check's duration.
    let models = styles(study);
    let travelled = |m: &ModelResult, k: usize| {
        let p = &m.prediction;
        (glam::DVec3::from_array(p.screw_m[k]) - glam::DVec3::from_array(p.screw_m[0])).length()
    };
    let poly_rel = |m: &ModelResult, k: usize| {
        let p = &m.prediction;
        (glam::DVec3::from_array(p.poly_m[k]) - glam::DVec3::from_array(p.screw_m[k])).length()
            / travelled(m, k).max(f64::MIN_POSITIVE)
    };
    let end_poly: Vec<f64> = study
        .models
        .iter()
        .map(|m| poly_rel(m, m.prediction.t_s.len() - 1))
        .collect();
    let end_screw: Vec<f64> = study
        .models
        .iter()
        .map(|m| {
            m.direct
                .as_ref()
                .map(|d| d.screw_end_relative)
                .unwrap_or(0.0)
        })
        .collect();
    let mut curves: Vec<ErrorCurve> = Vec::new();
    for (i, m) in study.models.iter().enumerate() {
        let pts: Vec<(f64, f64)> = (1..m.prediction.t_s.len())
            .map(|k| (m.prediction.t_s[k], poly_rel(m, k)))
            .filter(|p| p.1 > 0.0)
            .collect();
        if !pts.is_empty() {
            curves.push((i, pts, "polynomial (paper §6.4) vs screw".into()));
        }
        if let Some(d) = &m.direct {
            let start = glam::DVec3::from_array(d.direct_m[0]);
            let pts: Vec<(f64, f64)> = d
                .t_s
                .iter()
                .zip(&d.screw_error_m)
                .zip(&d.direct_m)
                .skip(1)
                .map(|((t, e), x)| {
                    let dist = (glam::DVec3::from_array(*x) - start).length();
                    (*t, e / dist.max(f64::MIN_POSITIVE))
                })
                .filter(|p| p.1 > 0.0)
                .collect();
            if !pts.is_empty() {
                curves.push((i, pts, "screw vs direct simulation".into()));
            }
        }
    }
    let check = study
        .models
        .iter()
        .filter_map(|m| m.direct.as_ref().map(|d| d.duration_s))
        .fold(0.0f64, f64::max);
    let minutes = study.models[study.normal].prediction.duration_s / 60.0;
    let mut series = vec![("polynomial (paper §6.4) vs screw".to_string(), end_poly)];
    if end_screw.iter().any(|v| *v > 0.0) {
        series.push((
            format!("screw vs direct, end of the {check:.0} s check"),
            end_screw,
        ));
    }
    let series_ref: Vec<(&str, Vec<f64>)> = series
        .iter()
        .map(|(n, v)| (n.as_str(), v.clone()))
        .collect();
    study_plot::prediction_error_figure_with(
        stem,
        &format!(
            "Fig. {}: how far the predictions are from the exact path",
            number("prediction_error")
        ),
        &models,
        &series_ref,
        &curves,
        &PredictionLabels {
            bars_caption: format!("at the end: the polynomial after {minutes:.0} min, the screw after the direct check"),
            bars_y: "error / distance travelled (fraction)".into(),
            curves_caption: format!(
                "over time (logarithmic): {} in colour, the other models grey",
                label(&study.models[study.normal])
            ),
            curves_x: "t (s)".into(),
            curves_y: "error / distance travelled (fraction)".into(),
            log_x: true,
            highlight: Some(study.normal),
        },
    )
    .map_err(plot_err("prediction error"))?;
    Ok(())
}

fn write_population(
    stem: &Path,
    paths_stem: &Path,
    study: &StudyResult,
    cfg: &StudyConfig,
) -> Result<()> {
    let with: Vec<&ModelResult> = study
        .models
        .iter()
        .filter(|m| m.population.is_some())
        .collect();
    let ids: Vec<String> = with.iter().map(|m| m.id.clone()).collect();
    let q = |i: usize| {
        with.iter()
            .map(|m| {
                m.population
                    .as_ref()
                    .map(|p| p.progress_quantiles_m[i] * 1e6)
                    .unwrap_or(f64::NAN)
            })
            .collect::<Vec<f64>>()
    };
    let target = format!("target {:.0} µm", cfg.target_distance_m * 1e6);
    plot::range_chart_with(
        stem,
        &format!(
            "Fig. {}: progress along the normal axis after {:.0} min, {} cells per model",
            number("population_progress"),
            cfg.prediction_s / 60.0,
            cfg.population
        ),
        "cell model",
        "progress (µm)",
        &ids,
        ("25th–75th percentile", &q(1), &q(3)),
        ("median", &q(2)),
        Some(("5th–95th percentile", &q(0), &q(4))),
        Some((cfg.target_distance_m * 1e6, target.as_str())),
    )
    .map_err(plot_err("population"))?;
    let normal = &study.models[study.normal];
    if let Some(pop) = &normal.population {
        // Every simulated cell, one colour (the colour encodes nothing but the model), side by
        // side at equal aspect so that each panel's range is the data's.
        let plane = |a: usize, b: usize| -> Vec<Series2> {
            pop.paths
                .iter()
                .map(|c| {
                    Series2::line(
                        "",
                        c.positions_m
                            .iter()
                            .map(|p| (p[a] * 1e6, p[b] * 1e6))
                            .collect(),
                    )
                    .with_style(
                        plot::Style::line()
                            .with_color(palette_color(study.normal))
                            .with_width(1),
                    )
                })
                .collect()
        };
        panel_grid(
            paths_stem,
            &format!(
                "Fig. {}: all {} noisy {} cells over {:.0} min",
                number("population_paths_normal"),
                pop.paths.len(),
                normal.name,
                cfg.prediction_s / 60.0
            ),
            (1500, 800),
            2,
            &[
                GridPanel::new("(a) x–y", LABELS[0], LABELS[1], plane(0, 1))
                    .with_aspect(Aspect::Equal),
                GridPanel::new("(b) x–z", LABELS[0], LABELS[2], plane(0, 2))
                    .with_aspect(Aspect::Equal),
            ],
            &[],
        )
        .map_err(plot_err("population paths"))?;
    }
    Ok(())
}

/// Write the videos into `dir/videos` and the ParaView series into `dir/paraview`; returns the
/// files written (relative to `dir`). MP4s only when ffmpeg is on the PATH.
pub fn write_videos(
    dir: &Path,
    study: &StudyResult,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<PathBuf>> {
    let vdir = dir.join("videos");
    std::fs::create_dir_all(&vdir)?;
    let mut files = Vec::new();
    let normal = &study.models[study.normal];

    // S1: the 15 cells side by side, co-moving tiles, 0.6 s of swimming in 120 frames
    // (10 frames per beat at 20 Hz), played 10× slower than real time.
    let frames_n = 120usize;
    let span_s = 0.6f64.min(normal.trajectory.duration_s());
    let mut frames: Vec<Vec<TileLines>> = (0..frames_n)
        .map(|_| Vec::with_capacity(study.models.len()))
        .collect();
    for m in &study.models {
        let tr = &m.trajectory;
        let path: Vec<[f64; 3]> = tr.poses.iter().map(|p| um(p.position)).collect();
        // Each tile follows the middle of its cell: half the cell length behind the head
        // centroid along the body axis, so the whole cell stays in view.
        let cell = &m.model.cell;
        let half = 0.5 * (spermsim::units::um(cell.head.length_um) + cell.tail_length_m());
        for (f, frame) in frames.iter_mut().enumerate() {
            let k = ((f as f64 * span_s / frames_n as f64) / tr.step_s).round() as usize;
            let k = k.min(tr.poses.len() - 1);
            frame.push(TileLines {
                lines: vec![lab_flagellum(m, tr, k)?, lab_head(m, tr, k)],
                trail: path[..=k].to_vec(),
                centre: um(tr.poses[k].apply(DVec3::new(-half, 0.0, 0.0))),
            });
        }
    }
    let captions: Vec<String> = (0..frames_n)
        .map(|f| {
            format!(
                "t = {:.3} s (10× slow motion)",
                f as f64 * span_s / frames_n as f64
            )
        })
        .collect();
    let title = "Video S1 analog: the models swimming (x–y)";
    let delay = (1000.0 * span_s / frames_n as f64 * 10.0).round() as u16;
    study_plot::tiled_gif(
        &vdir.join("s1_models.gif"),
        title,
        &styles(study),
        &frames,
        &captions,
        80.0,
        delay,
    )
    .map_err(plot_err("Video S1"))?;
    files.push(PathBuf::from("videos/s1_models.gif"));
    let fps = (1000 / delay.max(1) as u32).max(1);
    if study_plot::tiled_mp4(
        &vdir.join("s1_models.mp4"),
        title,
        &styles(study),
        &frames,
        &captions,
        80.0,
        fps,
    )
    .map_err(plot_err("Video S1 (MP4)"))?
    .is_some()
    {
        files.push(PathBuf::from("videos/s1_models.mp4"));
    }
    tick();

    // S5: the normal cell close up, 2 s in 80 frames.
    let tr = &normal.trajectory;
    let frames_n = 80usize;
    let span = 2.0f64.min(tr.duration_s());
    let mut frames = Vec::with_capacity(frames_n);
    let mut captions = Vec::with_capacity(frames_n);
    let path = head_path(tr, 20_000);
    for f in 0..frames_n {
        let k = ((f as f64 * span / frames_n as f64) / tr.step_s).round() as usize;
        let k = k.min(tr.poses.len() - 1);
        let upto = (path.len() * k / (tr.poses.len() - 1).max(1)).max(1);
        frames.push(vec![
            Curve3::new("head path", path[..upto].to_vec()).with_color([170, 170, 170]),
            Curve3::new("flagellum", lab_flagellum(normal, tr, k)?).with_color(palette_color(0)),
            Curve3::new("head", lab_head(normal, tr, k)).with_color(palette_color(3)),
        ]);
        captions.push(format!("t = {:.3} s", tr.t[k]));
    }
    let title = format!("Video S5 analog: {} swimming (x–y)", normal.name);
    plot::animate_gif_captioned(
        &vdir.join("s5_normal_close_up.gif"),
        &title,
        LABELS,
        &frames,
        &captions,
        Projection::Xy,
        50,
    )
    .map_err(plot_err("Video S5"))?;
    files.push(PathBuf::from("videos/s5_normal_close_up.gif"));
    if study_plot::animation_mp4(
        &vdir.join("s5_normal_close_up.mp4"),
        &title,
        LABELS,
        &frames,
        &captions,
        Projection::Xy,
        20,
    )
    .map_err(plot_err("Video S5 (MP4)"))?
    .is_some()
    {
        files.push(PathBuf::from("videos/s5_normal_close_up.mp4"));
    }
    tick();

    // ParaView: the swimming normal cell with its surface mesh, two beat periods in 40 frames.
    let pdir = dir.join("paraview");
    std::fs::create_dir_all(&pdir)?;
    let sw = normal
        .model
        .swimmer(spermsim::swim::Mode::Free)
        .map_err(|e| anyhow!("{e}"))?;
    let opts = MeshOptions {
        resolution: 10,
        axoneme: false,
    };
    let frames_n = 40usize;
    let span = 2.0 * tr.period_s;
    // The frames' meshes are independent: build them in parallel, in frame order.
    let series = (0..frames_n)
        .into_par_iter()
        .map(|f| {
            let mut st = normal.model.beat.new_state();
            let k = ((f as f64 * span / frames_n as f64) / tr.step_s).round() as usize;
            let k = k.min(tr.poses.len() - 1);
            let line = Centreline::new(sw.centreline(tr.t[k], &mut st));
            let geom = CellGeometry::build(&normal.model.cell, Some(&line), &opts)
                .map_err(|e| anyhow!("ParaView mesh at t = {:.4} s: {e}", tr.t[k]))?;
            let pose = tr.poses[k];
            Ok((tr.t[k], geom.parts, pose.orientation, pose.position))
        })
        .collect::<Result<Vec<_>>>()?;
    write_pvd_series(&pdir, "normal_swimming", &series)?;
    files.push(PathBuf::from("paraview/normal_swimming.pvd"));
    tick();
    Ok(files)
}
