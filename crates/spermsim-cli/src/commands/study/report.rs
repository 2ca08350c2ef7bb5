//! `report.md` — the figures and tables strung together with the paper's own numbers next to
//! ours and, model by model, where the physics agrees and where it does not — and
//! `summary.json`, every number of the study in one machine-readable file.

use super::tables::{paper_table1, table1_markdown};
use super::{Args, Timings};
use crate::export::write_atomically;
use anyhow::Result;
use serde::Serialize;
use spermsim::study::score::RANKING_RULE;
use spermsim::study::sensitivity::groups_text;
use spermsim::study::{
    Category, Conclusion, DirectCheck, Helix, Linearity, ModelResult, PopulationResult, Reach,
    SensitivityResult, StudyConfig, StudyResult, Table1Row, Verdict,
};
use spermsim::swim::{Screw, SwimMeasures};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(Serialize)]
struct SummaryConfig<'a> {
    hydro: String,
    beat: &'a spermsim::scenario::BeatConfig,
    viscosity_pa_s: f64,
    duration_s: f64,
    steps_per_period: usize,
    prediction_s: f64,
    poly_degree: usize,
    sample_interval_s: f64,
    direct: spermsim::study::DirectScope,
    direct_horizon_s: Option<f64>,
    direct_steps_per_period: usize,
    temperature_c: Option<f64>,
    sensitivity: &'a spermsim::study::SensitivityOptions,
    population: usize,
    seed: u64,
    jobs: Option<usize>,
    noise: &'a spermsim::predict::NoiseModel,
    target_distance_um: f64,
    thresholds: &'a spermsim::study::Thresholds,
    cells: Vec<&'a str>,
}

#[derive(Serialize)]
struct SummaryPrediction {
    periods: u64,
    duration_s: f64,
    end_screw_um: [f64; 3],
    end_polynomial_um: [f64; 3],
    polynomial: spermsim::predict::PolyFit,
}

#[derive(Serialize)]
struct SummaryDirect {
    duration_s: f64,
    end_direct_um: [f64; 3],
    end_screw_error_um: f64,
    end_polynomial_error_um: f64,
    screw_end_relative: f64,
    screw_end_angle_rad: f64,
    steps: usize,
    evaluations: usize,
    wall_s: f64,
}

#[derive(Serialize)]
struct SummaryPopulation {
    cells: usize,
    progress_quantiles_um: [f64; 5],
    progress_mean_um: f64,
    progress_sd_um: f64,
    fraction_reaching_target: f64,
    grid_nodes: [usize; 2],
}

#[derive(Serialize)]
struct SummaryModel<'a> {
    id: &'a str,
    name: &'a str,
    category: Category,
    mass_kg: f64,
    head_resistance_si: [[f64; 6]; 6],
    measures: &'a SwimMeasures,
    paper_measures: PaperMeasures,
    beat: &'a spermsim::beat::BeatMeasures,
    casa: &'a spermsim::analysis::casa::CasaOutcome,
    casa_3d: &'a spermsim::analysis::casa::CasaOutcome,
    screw: &'a Screw,
    helix: &'a Helix,
    prediction: SummaryPrediction,
    direct: Option<SummaryDirect>,
    population: Option<SummaryPopulation>,
    score: &'a Table1Row,
    /// The discretisation the model swam at (`[hydro] tolerance`, or given) and the error
    /// estimate it rests on.
    discretisation: spermsim::scenario::discretisation::Record,
    warnings: &'a [String],
}

/// The paper's §5 measures with the paper's own frequency, the head's rotation rate (§6.1:
/// "the head model completed 5.4 cycles (rotation of 360° for each cycle) per second").
#[derive(Serialize)]
struct PaperMeasures {
    frequency_head_rotation_hz: f64,
    wavelength_v_over_head_rotation_um: f64,
    angular_velocity_v_over_r_rad_s: f64,
}

fn paper_measures(m: &SwimMeasures) -> PaperMeasures {
    PaperMeasures {
        frequency_head_rotation_hz: m.head_rotation_frequency_hz,
        wavelength_v_over_head_rotation_um: m.linear_velocity_um_s / m.head_rotation_frequency_hz,
        angular_velocity_v_over_r_rad_s: m.paper_angular_velocity_v_over_r_rad_s,
    }
}

/// The paper's energy and momentum numbers, and what they imply.
#[derive(Serialize)]
struct PaperComparison {
    kinetic_energy_j: f64,
    speed_um_s: f64,
    mass_for_the_kinetic_energy_kg: f64,
    forward_momentum_read_as_pg_um_s: f64,
    mass_from_the_forward_momentum_pg: f64,
    normal_mass_pg: f64,
    normal_forward_momentum_pg_um_s: f64,
}

fn paper_comparison(study: &StudyResult) -> PaperComparison {
    let nm = &study.models[study.normal].measures;
    let v = PAPER_NORMAL_SPEED_UM_S * 1e-6;
    PaperComparison {
        kinetic_energy_j: PAPER_KINETIC_ENERGY_J,
        speed_um_s: PAPER_NORMAL_SPEED_UM_S,
        mass_for_the_kinetic_energy_kg: 2.0 * PAPER_KINETIC_ENERGY_J / (v * v),
        forward_momentum_read_as_pg_um_s: PAPER_FORWARD_MOMENTUM,
        mass_from_the_forward_momentum_pg: PAPER_FORWARD_MOMENTUM / PAPER_NORMAL_SPEED_UM_S,
        normal_mass_pg: nm.mass_kg * 1e15,
        normal_forward_momentum_pg_um_s: nm.momentum_forward_kg_m_s * 1e21,
    }
}

#[derive(Serialize)]
struct Summary<'a> {
    spermsim_version: &'static str,
    config: SummaryConfig<'a>,
    timings_s: Vec<(String, f64)>,
    models: Vec<SummaryModel<'a>>,
    ranking_rule: &'static str,
    direction_tolerance: f64,
    table1: &'a [Table1Row],
    paper_comparison: PaperComparison,
    clamped_normal: ClampedSummary,
    load_response: Option<&'a Vec<spermsim::scenario::LoadResponseRow>>,
    sensitivity: Option<&'a SensitivityResult>,
}

#[derive(Serialize)]
struct ClampedSummary {
    duration_s: f64,
    pivot: &'static str,
    roll_rate_rad_s: f64,
}

fn um3(p: [f64; 3]) -> [f64; 3] {
    [p[0] * 1e6, p[1] * 1e6, p[2] * 1e6]
}

fn direct_summary(d: &DirectCheck) -> SummaryDirect {
    SummaryDirect {
        duration_s: d.duration_s,
        end_direct_um: um3(*d.direct_m.last().unwrap_or(&[0.0; 3])),
        end_screw_error_um: d.screw_error_m.last().copied().unwrap_or(f64::NAN) * 1e6,
        end_polynomial_error_um: d.poly_error_m.last().copied().unwrap_or(f64::NAN) * 1e6,
        screw_end_relative: d.screw_end_relative,
        screw_end_angle_rad: d.screw_end_angle_rad,
        steps: d.steps,
        evaluations: d.evaluations,
        wall_s: d.wall_s,
    }
}

fn population_summary(p: &PopulationResult, reach: &Reach) -> SummaryPopulation {
    SummaryPopulation {
        cells: p.cells,
        progress_quantiles_um: p.progress_quantiles_m.map(|x| x * 1e6),
        progress_mean_um: p.progress_mean_sd_m[0] * 1e6,
        progress_sd_um: p.progress_mean_sd_m[1] * 1e6,
        fraction_reaching_target: reach.fraction,
        grid_nodes: p.grid,
    }
}

/// Write `summary.json`.
pub fn write_summary(
    dir: &Path,
    study: &StudyResult,
    cfg: &StudyConfig,
    args: &Args,
    timings: &Timings,
) -> Result<()> {
    let models: Vec<SummaryModel> = study
        .models
        .iter()
        .zip(&study.table1)
        .map(|(m, row)| SummaryModel {
            id: &m.id,
            name: &m.name,
            category: m.category,
            mass_kg: m.model.mass_kg,
            head_resistance_si: m.model.head_resistance.matrix,
            measures: &m.measures,
            paper_measures: paper_measures(&m.measures),
            beat: &m.beat,
            casa: &m.casa,
            casa_3d: &m.casa_3d,
            screw: &m.trajectory.screw,
            helix: &m.helix,
            prediction: SummaryPrediction {
                periods: m.prediction.periods,
                duration_s: m.prediction.duration_s,
                end_screw_um: um3(*m.prediction.screw_m.last().unwrap_or(&[0.0; 3])),
                end_polynomial_um: um3(*m.prediction.poly_m.last().unwrap_or(&[0.0; 3])),
                polynomial: m.prediction.poly.clone(),
            },
            direct: m.direct.as_ref().map(direct_summary),
            population: m
                .population
                .as_ref()
                .map(|p| population_summary(p, &row.reach)),
            score: row,
            discretisation: spermsim::scenario::discretisation::Record::of(
                &m.model,
                Some(&m.trajectory),
            ),
            warnings: &m.warnings,
        })
        .collect();
    let c = &study.clamped;
    let summary = Summary {
        spermsim_version: env!("CARGO_PKG_VERSION"),
        config: SummaryConfig {
            hydro: cfg.model.hydro.to_string(),
            beat: &cfg.model.beat,
            viscosity_pa_s: cfg.model.viscosity_pa_s,
            duration_s: cfg.run.duration_s,
            steps_per_period: cfg.run.steps_per_period,
            prediction_s: cfg.prediction_s,
            poly_degree: cfg.poly_degree,
            sample_interval_s: cfg.sample_interval_s,
            direct: cfg.direct,
            direct_horizon_s: cfg.direct_horizon_s,
            direct_steps_per_period: cfg.direct_options.steps_per_period,
            temperature_c: args.temperature_c,
            sensitivity: &cfg.sensitivity,
            population: cfg.population,
            seed: cfg.seed,
            jobs: args.jobs,
            noise: &cfg.noise,
            target_distance_um: cfg.target_distance_m * 1e6,
            thresholds: &cfg.thresholds,
            cells: cfg.cells.iter().map(|(id, _)| id.as_str()).collect(),
        },
        timings_s: timings.clone(),
        models,
        ranking_rule: RANKING_RULE,
        direction_tolerance: DIRECTION_TOLERANCE,
        table1: &study.table1,
        paper_comparison: paper_comparison(study),
        load_response: study.load_response.as_ref(),
        sensitivity: study.sensitivity.as_ref(),
        clamped_normal: ClampedSummary {
            duration_s: c.duration_s(),
            pivot: "head tip",
            roll_rate_rad_s: c.screw.rotation_rate_rad_s,
        },
    };
    write_atomically(&dir.join("summary.json"), |w| {
        serde_json::to_writer_pretty(&mut *w, &summary)?;
        writeln!(w)?;
        Ok(())
    })
}

/// A relative difference within ±this of the normal cell's counts as no direction: neither
/// faster nor slower (the paper rounds its speeds to 1 µm/s, 3 % of its normal cell's 31).
pub const DIRECTION_TOLERANCE: f64 = 0.02;
/// The paper's normal cell: linear velocity (µm/s, §6.1).
const PAPER_NORMAL_SPEED_UM_S: f64 = 31.0;
/// The paper's normal cell's kinetic energy (J, §6.3).
const PAPER_KINETIC_ENERGY_J: f64 = 5.36e-8;
/// The paper's normal cell's forward momentum, "561 g × µm/s" (§6.3), read as pg·µm/s.
const PAPER_FORWARD_MOMENTUM: f64 = 561.0;
/// The paper's normal cell's lateral momentum, "32 g × µm/s".
const PAPER_LATERAL_MOMENTUM: f64 = 32.0;

fn rel(ours: f64, paper: f64) -> String {
    format!("{:+.1} %", 100.0 * (ours / paper - 1.0))
}

/// The paper's §6 numbers for the normal cell.
const PAPER_NORMAL: [(&str, f64, &str); 4] = [
    ("linear velocity", 31.0, "µm/s"),
    ("frequency: head rotation (§6.1)", 5.4, "Hz"),
    ("maximum flagellar amplitude", 7.3, "µm"),
    ("side-to-side head displacement", 4.0, "µm"),
];

/// A quantity of the paper's §6.3 group comparison: name, unit, the paper's group mean and SD,
/// ours per model, the paper's normal cell (if given).
struct GroupQuantity {
    name: &'static str,
    unit: &'static str,
    of: fn(&SwimMeasures) -> f64,
    paper_normal: Option<f64>,
}

const GROUP_QUANTITIES: [GroupQuantity; 5] = [
    GroupQuantity {
        name: "linear velocity",
        unit: "µm/s",
        of: |m| m.linear_velocity_um_s,
        paper_normal: Some(31.0),
    },
    GroupQuantity {
        name: "angular velocity w = v/r",
        unit: "1/s",
        of: |m| m.paper_angular_velocity_v_over_r_rad_s,
        paper_normal: None,
    },
    GroupQuantity {
        name: "frequency f (head rotation)",
        unit: "Hz",
        of: |m| m.head_rotation_frequency_hz,
        paper_normal: Some(5.4),
    },
    GroupQuantity {
        name: "distance per head rotation λ_rot = v/f_rot (the paper's λ = v/f)",
        unit: "µm",
        of: |m| m.linear_velocity_um_s / m.head_rotation_frequency_hz,
        // The paper's own definition applied to its normal cell: 31 / 5.4.
        paper_normal: Some(31.0 / 5.4),
    },
    GroupQuantity {
        name: "maximum amplitude",
        unit: "µm",
        of: |m| m.max_amplitude_swimming_frame_um,
        paper_normal: Some(7.3),
    },
];

/// A paper group: name, model ids, (mean, SD) per [`GROUP_QUANTITIES`] entry.
type PaperGroup = (&'static str, &'static [&'static str], [(f64, f64); 5]);

/// The paper's §6.3 groups.
const PAPER_GROUPS: [PaperGroup; 2] = [
    (
        "short tails",
        &["L", "M", "N", "O"],
        [
            (20.0, 3.0),
            (26.3, 3.0),
            (4.2, 0.5),
            (5.4, 0.72),
            (6.11, 0.35),
        ],
    ),
    (
        "small, triangular and asymmetrical heads",
        &["D", "E", "G", "H", "I", "J", "K"],
        [
            (36.0, 8.25),
            (47.0, 11.8),
            (7.5, 1.9),
            (7.0, 0.5),
            (10.9, 3.2),
        ],
    ),
];

/// Sign of a relative difference beyond [`DIRECTION_TOLERANCE`]: +1, −1 or 0.
fn direction(rel: f64) -> i8 {
    if rel > DIRECTION_TOLERANCE {
        1
    } else if rel < -DIRECTION_TOLERANCE {
        -1
    } else {
        0
    }
}

/// "same direction as the paper", "opposite to the paper", or why there is no direction.
pub fn direction_label(ours_rel: f64, paper_rel: f64) -> String {
    let pct = |x: f64| format!("{:+.1} %", 100.0 * x);
    match (direction(ours_rel), direction(paper_rel)) {
        (0, 0) => format!(
            "both within ±{:.0} % of the normal cell (ours {}, paper {})",
            100.0 * DIRECTION_TOLERANCE,
            pct(ours_rel),
            pct(paper_rel)
        ),
        (0, _) => format!(
            "ours within ±{:.0} % of the normal cell ({}), the paper's {}: no direction to compare",
            100.0 * DIRECTION_TOLERANCE,
            pct(ours_rel),
            pct(paper_rel)
        ),
        (_, 0) => format!(
            "the paper's within ±{:.0} % of its normal cell ({}), ours {}: no direction to compare",
            100.0 * DIRECTION_TOLERANCE,
            pct(paper_rel),
            pct(ours_rel)
        ),
        (a, b) if a == b => format!(
            "same direction as the paper (ours {}, paper {})",
            pct(ours_rel),
            pct(paper_rel)
        ),
        _ => format!(
            "opposite to the paper (ours {}, paper {})",
            pct(ours_rel),
            pct(paper_rel)
        ),
    }
}

/// Write `report.md`.
pub fn write_report(
    dir: &Path,
    study: &StudyResult,
    cfg: &StudyConfig,
    args: &Args,
    figures: &[PathBuf],
    videos: &[PathBuf],
    timings: &Timings,
) -> Result<()> {
    let md = report_markdown(study, cfg, args, figures, videos, timings);
    write_atomically(&dir.join("report.md"), |w| {
        w.write_all(md.as_bytes())?;
        Ok(())
    })
}

/// The figure `name` inline, under its number and caption from the one caption table
/// (`plot::captions`).
fn fig(s: &mut String, figures: &[PathBuf], name: &str) {
    let caption = match crate::plot::captions::caption(name) {
        Some(c) => format!("Fig. {}: {}", c.number, c.caption),
        None => name.replace('_', " "),
    };
    if let Some(p) = figures.iter().find(|p| p.ends_with(name)) {
        let _ = writeln!(s, "![{caption}]({}.png)\n", p.display());
        let _ = writeln!(s, "*{caption}* (vector: [{0}.svg]({0}.svg))\n", p.display());
    }
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
    let sd =
        (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len().max(2) - 1) as f64).sqrt();
    (mean, sd)
}

fn range_of(v: impl Iterator<Item = f64>) -> (f64, f64) {
    v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    })
}

/// The report, as markdown (public so that tests regenerate it from a study).
pub fn report_markdown(
    study: &StudyResult,
    cfg: &StudyConfig,
    args: &Args,
    figures: &[PathBuf],
    videos: &[PathBuf],
    timings: &Timings,
) -> String {
    let mut s = String::new();
    let normal = &study.models[study.normal];
    let nm = &normal.measures;
    let minutes = cfg.prediction_s / 60.0;
    let mu_mpa_s = cfg.model.viscosity_pa_s * 1e3;
    let _ = writeln!(s, "# spermsim study report\n");
    let _ = writeln!(
        s,
        "The study of *Prediction of Sperm Progression in Three Dimensions* (Cells 2022, 11, 1319, §6) \
         redone with Stokes flow: {} cell models, {:.0} s of free swimming each ({} hydrodynamics, \
         {} beat, viscosity {mu_mpa_s:.3} mPa·s{}), a {minutes:.0}-minute prediction three ways, {} and the Table 1 \
         analog, with every conclusion tested against the assumptions it rests on (§6). spermsim {}. \
         Every number below is in `summary.json`; the paths behind the figures are \
         in `paths_17s.csv`, `prediction_15min.csv`{}.\n",
        study.models.len(),
        cfg.run.duration_s,
        cfg.model.hydro,
        beat_name(&cfg.model.beat),
        match (args.temperature_c, args.viscosity_mpa_s) {
            (Some(t), _) => format!(", saline at {t} °C"),
            (None, Some(_)) => ", set with --viscosity-mpa-s".to_string(),
            (None, None) => ", the paper's saline at 25 °C".to_string(),
        },
        if cfg.population > 0 {
            format!("populations of {} noisy cells per model (seed {})", cfg.population, cfg.seed)
        } else {
            "no population".to_string()
        },
        env!("CARGO_PKG_VERSION"),
        if cfg.population > 0 { " and `population.csv`" } else { "" }
    );
    let _ = writeln!(
        s,
        "**What differs from the paper, by design.** The paper moved SolidWorks models in Blender \
         against a fixed \"shear force\"; here each instant is a force- and torque-free Stokes \
         problem (resistive-force theory on the flagellum with each head's own 6×6 resistance \
         matrix from regularised Stokeslets). Three consequences run through every comparison: \
         (1) at Reynolds number ~1e-4 **mass plays no role** — the paper's \"load theory\" (a large \
         head's mass offloads the tail) has no counterpart; a head changes the motion only through \
         its drag and its shape. (2) **\"Frequency\" is the head's rotation.** The paper's frequency \
         is the rate at which the head turns about the swimming axis (§6.1: \"the head model \
         completed 5.4 cycles (rotation of 360° for each cycle) per second\"), and so is ours \
         wherever this report compares with the paper (the \"f: head rotation\" columns, Fig. 7c): it answers to \
         the load through the drag even though the beat is prescribed. The body-frame beat \
         frequency of the flagellum ({:.1} Hz for every model with the prescribed beat) is a \
         different quantity the paper does not report; it is never compared with the paper's. \
         (3) **Viscosity.** The default is the paper's 1.02 mPa·s (saline at 25 °C, §4); real \
         saline is ≈ 0.89–0.90 mPa·s at 25 °C and ≈ 0.70 mPa·s at 37 °C (`--viscosity-mpa-s`, or \
         `--temperature-c`, which scales the paper's value by water's temperature dependence). With \
         a prescribed beat in Stokes flow the viscosity changes no speed, path, class or rank — \
         every force is proportional to it, so the force-free motion is not — only the forces and \
         the dissipated power. Nothing was tuned to agree with the paper beyond the normal cell's \
         calibration (docs/swimming.md).\n",
        normal.beat.beat_frequency_hz
    );

    s.push_str(&findings_section(study, cfg));

    // Normal cell.
    let _ = writeln!(s, "## 1. The normal cell (paper §6.1–6.2, Figs. 4–5)\n");
    let _ = writeln!(s, "| quantity | paper | spermsim | difference |");
    let _ = writeln!(s, "|---|---|---|---|");
    let ours = [
        nm.linear_velocity_um_s,
        nm.head_rotation_frequency_hz,
        nm.max_amplitude_swimming_frame_um,
        nm.side_to_side_um,
    ];
    for ((q, p, u), o) in PAPER_NORMAL.iter().zip(ours) {
        let _ = writeln!(s, "| {q} | {p} {u} | {o:.2} {u} | {} |", rel(o, *p));
    }
    let _ = writeln!(
        s,
        "| body-frame beat frequency (not the paper's f) | — | {:.1} Hz | |\n| flagellar wavelength (curvature wave) | — | {:.1} µm | |\n| head-frame amplitude | — | {:.2} µm | |\n",
        normal.beat.beat_frequency_hz, normal.beat.flagellar_wavelength_um, nm.max_amplitude_um
    );
    let close: Vec<&str> = PAPER_NORMAL
        .iter()
        .zip(ours)
        .filter(|((_, p, _), o)| (o / p - 1.0).abs() <= 0.02)
        .map(|((q, _, _), _)| *q)
        .collect();
    let far: Vec<String> = PAPER_NORMAL
        .iter()
        .zip(ours)
        .filter(|((_, p, _), o)| (o / p - 1.0).abs() > 0.02)
        .map(|((q, p, _), o)| format!("the {q} ({})", rel(o, *p)))
        .collect();
    let _ = writeln!(
        s,
        "The beat defaults were calibrated on these four numbers (docs/swimming.md), so their \
         agreement is the calibration, not a prediction: {} of them within 2 %{}. The paper's \
         normal cell rolls counter-clockwise about its swimming axis; ours rolls at {:.2} Hz ({}). \
         Clamped at the head tip (Fig. 4), the cell rotates about the pivot at {:.2} rad/s.\n",
        close.len(),
        if far.is_empty() {
            String::new()
        } else {
            format!(", {} off", far.join(", "))
        },
        nm.head_rotation_frequency_hz.abs(),
        if nm.head_rotation_frequency_hz > 0.0 {
            "counter-clockwise seen from the head, as in the paper"
        } else {
            "clockwise seen from the head, unlike the paper"
        },
        study.clamped.screw.rotation_rate_rad_s.abs()
    );
    fig(&mut s, figures, "fig4_clamped_beat");
    fig(&mut s, figures, "fig5_normal_swimming");
    fig(&mut s, figures, "fig5_normal_head_path");

    // All models.
    let _ = writeln!(
        s,
        "## 2. The {} models (paper §6.3, Figs. 6–7)\n",
        study.models.len()
    );
    let _ = writeln!(
        s,
        "| model | v (µm/s) | distance (µm) | f: head rotation (Hz) | amplitude (µm) | side-to-side (µm) | λ_rot = v/f_rot (µm) | w = v/r (rad/s) | forward momentum (pg·µm/s) | lateral momentum (pg·µm/s) | VCL / VSL / LIN (CASA, x–y) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|");
    for m in &study.models {
        let x = &m.measures;
        let casa = m
            .casa
            .measured()
            .map(|c| format!("{:.1} / {:.1} / {:.2}", c.vcl_um_s, c.vsl_um_s, c.lin))
            .unwrap_or_else(|| "—".into());
        let _ = writeln!(
            s,
            "| {} {} | {:.1} | {:.0} | {:.2} | {:.2} | {:.2} | {:.2} | {:.1} | {:.1} | {:.2} | {} |",
            m.id,
            m.name,
            x.linear_velocity_um_s,
            x.distance_um,
            x.head_rotation_frequency_hz,
            x.max_amplitude_swimming_frame_um,
            x.side_to_side_um,
            x.linear_velocity_um_s / x.head_rotation_frequency_hz,
            x.paper_angular_velocity_v_over_r_rad_s,
            x.momentum_forward_kg_m_s * super::tables::PG_UM_S_PER_KG_M_S,
            x.momentum_lateral_kg_m_s * super::tables::PG_UM_S_PER_KG_M_S,
            casa
        );
    }
    let _ = writeln!(
        s,
        "\nThe paper's λ = v/f names two different distances in spermsim. Here, as in the paper, \
         f is the head's rotation: **λ_rot = v/f_rot**, the distance per head rotation ({:.2} µm for \
         the normal cell). `spermsim run`'s summary.json (`paper_wavelength_v_over_f_um`) and the \
         sweep's table divide by the body-frame beat frequency instead: **λ_beat = v/f_beat**, the \
         distance per beat ({:.2} µm here). Momenta are in pg·µm/s (1 pg·µm/s = 1e-21 kg·m/s; the \
         paper's \"g × µm/s\" read as picograms).\n",
        nm.linear_velocity_um_s / nm.head_rotation_frequency_hz,
        nm.linear_velocity_um_s / normal.beat.beat_frequency_hz
    );
    group_comparison(&mut s, study);
    let pc = paper_comparison(study);
    let _ = writeln!(
        s,
        "**Energy and momentum.** The paper's kinetic energy of the normal cell, {:.2e} J, would \
         need a cell of 2E/v² = {:.0} kg at its {:.0} µm/s; ours is ½ m⟨v²⟩ = {:.2e} J for \
         m = {:.2e} kg — the energy that matters in Stokes flow is the dissipated power, {:.2} fW \
         for the normal cell. The paper's momenta in \"g × µm/s\", read as picograms × µm/s, are \
         roughly consistent with a real cell: its forward {PAPER_FORWARD_MOMENTUM:.0} pg·µm/s at \
         {PAPER_NORMAL_SPEED_UM_S:.0} µm/s is a cell of {:.1} pg (ours weighs {:.1} pg and carries \
         {:.0} pg·µm/s forward).\n",
        pc.kinetic_energy_j,
        pc.mass_for_the_kinetic_energy_kg,
        pc.speed_um_s,
        nm.kinetic_energy_j,
        nm.mass_kg,
        nm.dissipated_power_w * 1e15,
        pc.mass_from_the_forward_momentum_pg,
        pc.normal_mass_pg,
        pc.normal_forward_momentum_pg_um_s
    );
    let lateral_larger = study
        .models
        .iter()
        .filter(|m| m.measures.momentum_lateral_kg_m_s > m.measures.momentum_forward_kg_m_s)
        .count();
    let _ = writeln!(
        s,
        "Our lateral momentum exceeds the forward one for {lateral_larger} of the {} models ({:.1}× \
         for the normal cell): it is m × the RMS of the head's instantaneous velocity across the \
         axis, and the head wiggles at the beat frequency with ~{:.1} µm side to side, far faster \
         than it progresses. The paper's lateral {PAPER_LATERAL_MOMENTUM:.0} pg·µm/s (a lateral \
         speed of {:.1} µm/s for its {:.0} pg cell) must be averaged over the beat, so the two \
         lateral columns are not the same measure; only the ratio to the normal cell (Table 1) is \
         used for the scoring.\n",
        study.models.len(),
        nm.momentum_lateral_kg_m_s / nm.momentum_forward_kg_m_s,
        nm.side_to_side_um,
        PAPER_LATERAL_MOMENTUM / pc.mass_from_the_forward_momentum_pg,
        pc.mass_from_the_forward_momentum_pg
    );
    fig(&mut s, figures, "fig6_paths");
    fig(&mut s, figures, "fig7_kinetics");

    // Long term.
    prediction_section(&mut s, study, cfg, figures);

    // Population.
    if cfg.population > 0 {
        let n = &cfg.noise;
        let _ = writeln!(s, "## 4. Populations\n");
        let v = nm.linear_velocity_um_s;
        let _ = writeln!(
            s,
            "Each model became {} seeded cells (seed {}; bit-for-bit the same for any `--jobs`) with \
             active rotational diffusion D_r = {} rad²/s of the swimming direction, a cell-to-cell \
             amplitude CV of {} and beat-to-beat CV of {}, and asymmetry offsets with SD {} (cell) \
             and {} (beat) (docs/prediction.md gives the sources). Thermal rotational diffusion of a \
             whole cell (~1e-4 rad²/s) would be negligible; frequency jitter alone would only re-time \
             a Stokes-flow path. With D_r the long-term motion is a persistent random walk: the \
             normal cell keeps its direction over a persistence length v/(2D_r) ≈ {:.0} µm, so the \
             fraction that advances {:.0} µm along the normal cell's axis is set as much by D_r as by \
             the model — §6 shows how much. Forward progress is measured along the normal cell's axis.\n",
            cfg.population,
            cfg.seed,
            n.rotational_diffusion_rad2_s,
            n.amplitude_cv_cell,
            n.amplitude_cv_beat,
            n.asymmetry_sd_cell,
            n.asymmetry_sd_beat,
            v / (2.0 * n.rotational_diffusion_rad2_s),
            cfg.target_distance_m * 1e6
        );
        let _ = writeln!(
            s,
            "| model | progress after {minutes:.0} min: 5 / 25 / 50 / 75 / 95 % (µm) | mean ± SD (µm) | deterministic (µm) | reach {:.0} µm: first passage at any time (95 % CI) | median time of first passage |",
            cfg.target_distance_m * 1e6
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|");
        for (m, r) in study.models.iter().zip(&study.table1) {
            if let Some(p) = &m.population {
                let q = p.progress_quantiles_m.map(|x| x * 1e6);
                let _ = writeln!(
                    s,
                    "| {} {} | {:.0} / {:.0} / {:.0} / {:.0} / {:.0} | {:.0} ± {:.0} | {:.0} | {:.0} % ({:.0}–{:.0}) | {} |",
                    m.id,
                    m.name,
                    q[0], q[1], q[2], q[3], q[4],
                    p.progress_mean_sd_m[0] * 1e6,
                    p.progress_mean_sd_m[1] * 1e6,
                    r.reach.deterministic_progress_m * 1e6,
                    100.0 * r.reach.fraction,
                    100.0 * r.reach.fraction_ci95[0],
                    100.0 * r.reach.fraction_ci95[1],
                    r.reach.median_time_s.map(|t| format!("{t:.0} s")).unwrap_or_else(|| "—".into())
                );
            }
        }
        let _ = writeln!(s);
        fig(&mut s, figures, "population_progress");
        fig(&mut s, figures, "population_paths_normal");
    }

    // Table 1.
    table1_section(&mut s, study, cfg);

    // Sensitivity.
    if let Some(sens) = &study.sensitivity {
        sensitivity_section(&mut s, study, cfg, sens, figures);
    }

    // Cell by cell.
    let _ = writeln!(
        s,
        "## 7. Model by model: agreement with the paper and why\n"
    );
    let _ = writeln!(
        s,
        "Directions are relative to each one's normal cell; a difference within ±{:.0} % is no \
         direction.\n",
        100.0 * DIRECTION_TOLERANCE
    );
    for (m, r) in study.models.iter().zip(&study.table1) {
        let _ = writeln!(
            s,
            "- **{} {}** — {}",
            m.id,
            m.name,
            verdict(study, cfg, m, r)
        );
    }
    let _ = writeln!(s);

    // Load response.
    if let Some(rows) = &study.load_response {
        let _ = writeln!(s, "## Load response: the beat that emerges from load\n");
        let _ = writeln!(
            s,
            "With a prescribed beat a bigger head or a shorter tail cannot change the waveform; here \
             the flagellum is an elastic rod (EI(s) from the cross-section) bent by dynein sliding \
             forces under curvature-controlled switching against RFT drag and each head's own resistance, \
             swimming freely, at {mu_mpa_s:.3} mPa·s × the factor. Frequency, amplitude, wavelength and speed are \
             what emerges (docs/mechanics.md for the model and its calibration on the normal cell). \
             The frequency here is the body-frame beat of the flagellum: the planar rod does not roll, \
             so it has no head rotation to set beside the paper's frequency, and the two are not \
             compared. Short tails beat at a higher body-frame frequency than the normal tail (the \
             shortest do not beat: \"no beat\"), and rows marked as not settled did not reach a \
             limit cycle.\n"
        );
        s.push_str(&spermsim::scenario::markdown_table(rows));
        let _ = writeln!(s);
    }

    // Every figure's number and caption (plot::captions).
    s.push_str(&crate::plot::captions::figures_section(figures));

    // Media and timings.
    let _ = writeln!(s, "## 8. Videos and ParaView\n");
    if videos.is_empty() {
        let _ = writeln!(s, "Skipped (`--no-videos`).\n");
    } else {
        for v in videos {
            let _ = writeln!(s, "- [{0}]({0})", v.display());
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "## 9. Run\n");
    let _ = writeln!(s, "Command: `{}`\n", command_line(cfg, args));
    let _ = writeln!(s, "| stage | wall time (s) |\n|---|---|");
    for (k, v) in timings {
        let _ = writeln!(s, "| {k} | {v:.2} |");
    }
    s
}

/// The command line that reproduces the study.
fn command_line(cfg: &StudyConfig, args: &Args) -> String {
    let mut c = format!(
        "spermsim study --hydro {} --duration-s {} --predict-minutes {} --population {} --seed {} --target-um {} --direct {}",
        cfg.model.hydro,
        args.duration_s,
        args.predict_minutes,
        args.population,
        args.seed,
        args.target_um,
        match (cfg.direct, cfg.direct_horizon_s) {
            (spermsim::study::DirectScope::All, Some(_)) => "quick",
            (spermsim::study::DirectScope::All, None) => "all",
            (spermsim::study::DirectScope::Normal, _) => "normal",
            (spermsim::study::DirectScope::None, _) => "none",
        },
    );
    if let (spermsim::study::DirectScope::All, Some(h)) = (cfg.direct, cfg.direct_horizon_s) {
        let _ = write!(c, " --direct-horizon-s {h}");
    }
    let _ = write!(
        c,
        " --direct-steps {} --sensitivity {} --seeds {}",
        args.direct_steps,
        match cfg.sensitivity.scope {
            spermsim::study::SensitivityScope::None => "none",
            spermsim::study::SensitivityScope::Cheap => "cheap",
            spermsim::study::SensitivityScope::Full => "full",
        },
        args.seeds
    );
    if let Some(t) = args.temperature_c {
        let _ = write!(c, " --temperature-c {t}");
    }
    if let Some(v) = args.viscosity_mpa_s {
        let _ = write!(c, " --viscosity-mpa-s {v}");
    }
    if !args.cells.is_empty() {
        let _ = write!(c, " --cells {}", args.cells.join(","));
    }
    if let Some(j) = args.jobs {
        let _ = write!(c, " --jobs {j}");
    }
    c
}

/// The paper's §6.3 group means against ours, like with like.
fn group_comparison(s: &mut String, study: &StudyResult) {
    let nm = &study.models[study.normal].measures;
    let _ = writeln!(
        s,
        "\n**The paper's groups (§6.3), like with like.** The paper gives means ± SD over two \
         groups; here are ours over the same models, with the frequency the head's rotation in \
         both. \"Direction\" compares each group with its own normal cell.\n"
    );
    let _ = writeln!(
        s,
        "| group | quantity | paper | ours | paper vs its normal | ours vs our normal | direction |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for (group, ids, paper) in PAPER_GROUPS {
        let members: Vec<&ModelResult> = study
            .models
            .iter()
            .filter(|m| ids.contains(&m.id.as_str()))
            .collect();
        if members.is_empty() {
            continue;
        }
        for (q, (pm, psd)) in GROUP_QUANTITIES.iter().zip(paper) {
            let v: Vec<f64> = members.iter().map(|m| (q.of)(&m.measures)).collect();
            let (om, osd) = mean_sd(&v);
            let ours_rel = om / (q.of)(nm) - 1.0;
            let (paper_vs, dir) = match q.paper_normal {
                Some(n) => {
                    let pr = pm / n - 1.0;
                    (
                        format!("{:+.0} %", 100.0 * pr),
                        direction_label(ours_rel, pr),
                    )
                }
                None => ("— (not given)".to_string(), "—".to_string()),
            };
            let _ = writeln!(
                s,
                "| {group} ({}) | {} | {pm} ± {psd} {} | {om:.2} ± {osd:.2} {} | {paper_vs} | {:+.1} % | {dir} |",
                ids.join(", "),
                q.name,
                q.unit,
                q.unit,
                100.0 * ours_rel
            );
        }
    }
    let _ = writeln!(s);
}

fn prediction_section(s: &mut String, study: &StudyResult, cfg: &StudyConfig, figures: &[PathBuf]) {
    let minutes = cfg.prediction_s / 60.0;
    let _ = writeln!(
        s,
        "## 3. The {minutes:.0}-minute prediction (paper §6.4, Fig. 8)\n"
    );
    let check = match (cfg.direct, cfg.direct_horizon_s) {
        (spermsim::study::DirectScope::None, _) => "not run (`--direct none`)".to_string(),
        (_, Some(h)) => format!(
            "over the first {h:.0} s of every model (`--direct quick`, the default: {} periods of \
             the normal cell; a composition error would grow in proportion to the periods \
             composed, so the relative agreement over them tests what the whole window would; \
             `--direct all` runs the whole {minutes:.0} minutes)",
            study.models[study.normal]
                .direct
                .as_ref()
                .map(|d| (d.duration_s / study.models[study.normal].trajectory.period_s).round())
                .unwrap_or(0.0)
        ),
        (spermsim::study::DirectScope::Normal, None) => {
            format!("over the whole {minutes:.0} minutes of the normal cell")
        }
        (spermsim::study::DirectScope::All, None) => {
            format!("over the whole {minutes:.0} minutes of every model")
        }
    };
    let _ = writeln!(
        s,
        "Three predictions side by side: **(a)** the paper's method — x(t), y(t), z(t) each a \
         least-squares polynomial of degree {} in t fitted to the {:.0} s path, extrapolated; **(b)** exact — \
         in unbounded Stokes flow a periodic beat moves the cell by the same rigid displacement every \
         period, so the {minutes:.0}-minute path is that screw motion composed (a helix about the screw axis); \
         **(c)** a direct simulation, integrated independently (RK4 with {} steps per period, every \
         mobility problem solved afresh, no period cache), as the check on (b), {check}.\n",
        cfg.poly_degree, cfg.run.duration_s, cfg.direct_options.steps_per_period
    );
    let _ = writeln!(
        s,
        "| model | helix radius (µm) | pitch per turn (µm) | turn period (s) | progression speed (µm/s) | end, (b) screw (µm from start) | (a) − (b) at {minutes:.0} min (µm) | (a) − (b) relative | check (s) | (b) − (c) at its end (µm) | (b) − (c) relative | direct wall (s) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut poly_rel = Vec::new();
    let mut screw_rel = Vec::new();
    for m in &study.models {
        let h = &m.helix;
        let p = &m.prediction;
        let start = glam::DVec3::from_array(p.screw_m[0]);
        let end = glam::DVec3::from_array(*p.screw_m.last().unwrap_or(&p.screw_m[0]));
        let dist = (end - start).length();
        let poly_end = glam::DVec3::from_array(*p.poly_m.last().unwrap_or(&p.poly_m[0]));
        let a_b = (poly_end - end).length();
        poly_rel.push(a_b / dist.max(f64::MIN_POSITIVE));
        let (h_s, b, r, w) = match &m.direct {
            Some(d) => {
                screw_rel.push(d.screw_end_relative);
                (
                    format!("{:.1}", d.duration_s),
                    format!(
                        "{:.2e}",
                        d.screw_error_m.last().copied().unwrap_or(f64::NAN) * 1e6
                    ),
                    format!("{:.1e}", d.screw_end_relative),
                    format!("{:.2}", d.wall_s),
                )
            }
            None => ("—".into(), "—".into(), "—".into(), "—".into()),
        };
        let _ = writeln!(
            s,
            "| {} {} | {:.2} | {} | {} | {:.2} | {:.0} | {:.0} | {:.2} | {} | {} | {} | {} |",
            m.id,
            m.name,
            h.radius_um,
            if h.pitch_per_turn_um.is_finite() {
                format!("{:.1}", h.pitch_per_turn_um)
            } else {
                "∞".into()
            },
            if h.turn_period_s.is_finite() {
                format!("{:.2}", h.turn_period_s)
            } else {
                "∞".into()
            },
            h.progression_speed_um_s,
            dist * 1e6,
            a_b * 1e6,
            a_b / dist.max(f64::MIN_POSITIVE),
            h_s,
            b,
            r,
            w
        );
    }
    let (plo, phi) = range_of(poly_rel.iter().copied());
    let agreement = if screw_rel.is_empty() {
        "(b) was not checked against (c) in this run".to_string()
    } else {
        let (slo, shi) = range_of(screw_rel.iter().copied());
        format!(
            "(b) agrees with the direct simulation (c) to {slo:.1e}–{shi:.1e} of the distance \
             travelled over the check, which is (c)'s own time-step error at {} steps per period \
             (it falls 16× per halving of the step; docs/prediction.md)",
            cfg.direct_options.steps_per_period
        )
    };
    let _ = writeln!(
        s,
        "\nThe paper's finding that \"short-term trends were preserved\" holds exactly in Stokes flow \
         — the screw is the short-term trend — but the paper's polynomial extrapolation does not \
         preserve them: a helix is not a polynomial, and a degree-{} fit to {:.0} s evaluated {:.0}× \
         further out ends {:.2}–{:.2} of the distance travelled away from the exact path (column \
         (a) − (b)). The paper's \"parabolic\" 15-minute paths of the asymmetric and tapered heads are \
         what this extrapolation does to any helical swimmer; the exact paths (b) are straight to \
         within the helix radius, and {agreement}.\n",
        cfg.poly_degree,
        cfg.run.duration_s,
        cfg.prediction_s / cfg.run.duration_s,
        plo,
        phi
    );
    fig(s, figures, "fig8_15min_paths");
    fig(s, figures, "fig8_polynomial_paths");
    fig(s, figures, "prediction_error");
}

fn table1_section(s: &mut String, study: &StudyResult, cfg: &StudyConfig) {
    let minutes = cfg.prediction_s / 60.0;
    let _ = writeln!(
        s,
        "## 5. Table 1 analog: scoring the pathologies (paper §6.5)\n"
    );
    let t = &cfg.thresholds;
    let _ = writeln!(
        s,
        "Stated criteria (src `spermsim::study::score`): velocity Low below {:.0} % of the normal \
         cell's, High above {:.0} %; linearity = angle of the long-term progression axis from the \
         normal cell's, `circular` when the path turns at least once in {minutes:.0} min about a helix of \
         radius ≥ {} cell length and flatter than 45°; wasted energy = lateral momentum m × RMS \
         lateral velocity, Low up to {}× the normal cell's, High above {}×. **Rank** = chance to \
         advance {:.0} µm along the normal cell's axis within {minutes:.0} min, ordered by {RANKING_RULE}.\n",
        100.0 * t.velocity_low_below,
        100.0 * t.velocity_high_above,
        t.circular_radius_cell_lengths,
        t.momentum_low_max,
        t.momentum_high_above,
        cfg.target_distance_m * 1e6
    );
    let populated = study.table1.iter().any(|r| r.reach.cells > 0);
    if populated {
        let _ = writeln!(
            s,
            "**Resolved ranks.** A population of {} cells measures each fraction only to its Wilson 95 % \
             interval, so a rank is shown as a rank only where the intervals separate it from every \
             other model's; otherwise as the tied range the model can take: no better than 1 + the \
             number of models whose interval lies wholly above its own, no worse than the count \
             minus those wholly below.\n",
            cfg.population
        );
    } else {
        let _ = writeln!(
            s,
            "**Ranks.** Without a population the ranks order the deterministic paths (no sampling \
             error: every rank is exact).\n"
        );
    }
    s.push_str(&table1_markdown(study));
    let _ = writeln!(s);
    let resolved: Vec<String> = {
        let mut v: Vec<&Table1Row> = study.table1.iter().filter(|r| r.rank_resolved()).collect();
        v.sort_by_key(|r| r.rank);
        v.iter().map(|r| format!("{} {}", r.id, r.rank)).collect()
    };
    let tied: Vec<String> = {
        let mut ranges: Vec<[usize; 2]> = study
            .table1
            .iter()
            .filter(|r| !r.rank_resolved())
            .map(|r| r.rank_range)
            .collect();
        ranges.sort();
        ranges.dedup();
        ranges
            .iter()
            .map(|g| {
                let ids: Vec<&str> = study
                    .table1
                    .iter()
                    .filter(|r| r.rank_range == *g)
                    .map(|r| r.id.as_str())
                    .collect();
                if ids.len() == 1 {
                    format!(
                        "{} may take {}",
                        ids[0],
                        spermsim::study::score::rank_label(*g)
                    )
                } else {
                    format!(
                        "{} share {}",
                        ids.join(", "),
                        spermsim::study::score::rank_label(*g)
                    )
                }
            })
            .collect()
    };
    let _ = writeln!(
        s,
        "Resolved: {}. Tied: {}.\n",
        if resolved.is_empty() {
            "none".to_string()
        } else {
            resolved.join(", ")
        },
        if tied.is_empty() {
            "none".to_string()
        } else {
            tied.join("; ")
        }
    );
    if let Some(st) = study.sensitivity.as_ref().and_then(|x| x.seeds.as_ref()) {
        let _ = writeln!(
            s,
            "**Across seeds.** The same study with the population seeds {}: the ranks each model \
             takes, and the ends of its tied range over all of them. {} of the {} seeds (the \
             study's own included) {} exactly these tied groups.\n",
            st.seeds
                .iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(", "),
            st.seeds_with_same_groups(),
            st.seeds.len(),
            if st.seeds_with_same_groups() == 1 {
                "gives"
            } else {
                "give"
            }
        );
        let _ = writeln!(
            s,
            "| model | rank (seed {}) | ranks over the seeds | tied range over the seeds | reach over the seeds |",
            st.seeds[0]
        );
        let _ = writeln!(s, "|---|---|---|---|---|");
        for (i, r) in study.table1.iter().enumerate() {
            let span = st.rank_span(i);
            let range = st.range_span(i);
            let (flo, fhi) = range_of(st.fractions.iter().map(|f| f[i]));
            let _ = writeln!(
                s,
                "| {} {} | {} | {} | {} | {:.0}–{:.0} % |",
                r.id,
                r.name,
                r.rank_label(),
                spermsim::study::score::rank_label(span),
                spermsim::study::score::rank_label(range),
                100.0 * flo,
                100.0 * fhi
            );
        }
        let _ = writeln!(s);
    }
}

fn verdict_cell(v: &spermsim::study::VerdictRow) -> String {
    match v.verdict {
        Verdict::Holds => "holds".into(),
        Verdict::NotComputed if v.detail.is_empty() => "not computed".into(),
        Verdict::NotComputed => format!("not computed ({})", v.detail),
        other => format!("{}: {}", other.label(), v.detail),
    }
}

fn sensitivity_section(
    s: &mut String,
    study: &StudyResult,
    cfg: &StudyConfig,
    sens: &SensitivityResult,
    figures: &[PathBuf],
) {
    let _ = writeln!(s, "## 6. How far the conclusions can be trusted\n");
    let _ = writeln!(
        s,
        "Every long-term conclusion rests on choices the paper does not fix. Each variant below \
         changes one of them and recomputes the conclusions; a conclusion **holds** when it is the \
         same, **changes** when some models move (a velocity class by one step, a reach fraction \
         whose 95 % interval no longer overlaps the study's, tied groups that merge or split, a \
         linearity class), \
         and is **contradicted** when a model's conclusion is reversed (Low ↔ High velocity, or two \
         models whose ranks the study resolves come out in the opposite order). The study itself \
         is: {}.\n",
        groups_text(&study.table1)
    );
    let _ = writeln!(
        s,
        "| variant | what changes | {} |",
        Conclusion::ALL.map(|c| c.label()).join(" | ")
    );
    let _ = writeln!(s, "|---|---|{}", "---|".repeat(Conclusion::ALL.len()));
    for v in &sens.variants {
        let cells: Vec<String> = v.verdicts.iter().map(verdict_cell).collect();
        let _ = writeln!(
            s,
            "| {} | {} | {} |",
            v.label,
            v.description,
            cells.join(" | ")
        );
    }
    if let Some(st) = &sens.seeds {
        let cells: Vec<String> = st.verdicts.iter().map(verdict_cell).collect();
        let _ = writeln!(
            s,
            "| seeds {}–{} | another population seed | {} |",
            st.seeds.get(1).copied().unwrap_or(0),
            st.seeds.last().copied().unwrap_or(0),
            cells.join(" | ")
        );
    }
    let _ = writeln!(s);
    fig(s, figures, "sensitivity");
    // What each variant says, in numbers.
    for v in &sens.variants {
        let speeds = |rows: &[Table1Row], ids: &[&str]| -> String {
            rows.iter()
                .filter(|r| ids.contains(&r.id.as_str()))
                .map(|r| format!("{} {:.1}", r.id, r.velocity_um_s))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let reach = |rows: &[Table1Row]| {
            let (lo, hi) = range_of(rows.iter().map(|r| r.reach.fraction));
            format!("{:.0}–{:.0} %", 100.0 * lo, 100.0 * hi)
        };
        let mut line = format!("- **{}** ({:.1} s): ", v.label, v.wall_s);
        if v.with_population {
            let _ = write!(
                line,
                "reach fractions {} (the study: {}); groups {}. ",
                reach(&v.table1),
                reach(&study.table1),
                groups_text(&v.table1)
            );
        }
        let _ = write!(
            line,
            "Speeds (µm/s) {} (the study: {}).",
            speeds(&v.table1, &["A", "B", "E", "L", "O"]),
            speeds(&study.table1, &["A", "B", "E", "L", "O"])
        );
        if !v.notes.is_empty() {
            let _ = write!(line, " {}.", v.notes.join("; "));
        }
        let _ = writeln!(s, "{line}");
    }
    let _ = writeln!(s);
    if sens.scope != spermsim::study::SensitivityScope::Full {
        let _ = writeln!(
            s,
            "The expensive variants — the emergent (elastohydrodynamic) beat and regularised \
             Stokeslets on head and flagellum — run with `--sensitivity full` (minutes).\n"
        );
    }
    let _ = cfg;
}

fn beat_name(b: &spermsim::scenario::BeatConfig) -> &'static str {
    use spermsim::scenario::BeatConfig::*;
    match b {
        SwitchPoint(_) => "dynein switch-point",
        PlanarWave(_) => "planar-wave",
        HelicalWave(_) => "helical-wave",
        ActivatedWave(_) => "activated-wave",
        WaveformCsv(_) => "measured",
        Elastohydrodynamic(p) if p.rod == spermsim::mechanics::RodKind::ThreeD => {
            "elastohydrodynamic (emergent, 3D rod)"
        }
        Elastohydrodynamic(_) => "elastohydrodynamic (emergent)",
        #[allow(unreachable_patterns)]
        _ => "other",
    }
}

/// One paragraph per model: the paper's Table 1 entry against ours, and the physics behind the
/// difference, every number from this study.
fn verdict(study: &StudyResult, cfg: &StudyConfig, m: &ModelResult, r: &Table1Row) -> String {
    let normal = &study.models[study.normal];
    let v0 = normal.measures.linear_velocity_um_s;
    let f0 = normal.measures.head_rotation_frequency_hz;
    let Some((pv, pvc, plin, _pp, _ppc)) = paper_table1(&m.id) else {
        return format!(
            "{:.1} µm/s, rank {} (no paper entry).",
            r.velocity_um_s,
            r.rank_label()
        );
    };
    let ours_lin = match (r.linearity_class, r.linearity_deg) {
        (Linearity::Circular, _) => "circular".to_string(),
        (_, Some(d)) => format!("linear ({d:.1}°)"),
        _ => "linear".to_string(),
    };
    let paper_lin = plin
        .map(|d| format!("linear ({d}°)"))
        .unwrap_or_else(|| "circular".into());
    let class = if m.id == normal.id {
        "reference"
    } else {
        r.velocity_class.as_str()
    };
    let mut out = format!(
        "paper {pv:.0} µm/s ({pvc}), {paper_lin}; ours {:.1} µm/s ({class}), {ours_lin}, rank {}. ",
        r.velocity_um_s,
        r.rank_label()
    );
    if m.id != normal.id {
        let _ = write!(
            out,
            "Speed relative to normal: {}. ",
            direction_label(
                r.velocity_um_s / v0 - 1.0,
                pv / PAPER_NORMAL_SPEED_UM_S - 1.0
            )
        );
    }
    let f = m.measures.head_rotation_frequency_hz;
    let dr = |x: f64, x0: f64| format!("{:+.1} %", 100.0 * (x / x0 - 1.0));
    let radius0 = normal.helix.radius_um;
    let envelope = study.sensitivity.as_ref().and_then(|s| {
        s.variants
            .iter()
            .find(|v| v.key == "envelope_scaled")
            .and_then(|v| v.table1.iter().find(|x| x.id == m.id))
            .map(|x| x.velocity_um_s)
    });
    let why = match m.id.as_str() {
        "A" => "The reference; its speed, head rotation, amplitude and side-to-side motion are the calibration targets.".to_string(),
        "B" | "C" => format!(
            "A larger head adds drag (resistance ∝ size) to the same beat, so it is slower — as the paper finds, but through drag, not through mass, which is irrelevant at Re ~1e-4; its head also rotates more slowly ({f:.2} Hz, {} against the normal cell). Its symmetric head keeps the path straight.",
            dr(f, f0)
        ),
        "D" | "E" => format!(
            "A smaller head has less drag, so the same beat pushes it faster — the paper's trend — and its head rotates at {f:.2} Hz ({}). Its path is straight: a symmetric head cannot turn the long-term axis in Stokes flow, so the paper's 'circular' small heads are not reproduced.",
            dr(f, f0)
        ),
        "F" => "The round head (Ø 4.2 µm) has more drag across its axis than the flat ellipsoid; symmetric, so straight.".to_string(),
        "G" | "H" => format!(
            "The asymmetric head couples translation and rotation (the mirror-breaking entries of its resistance matrix) — in Stokes flow the only way a head defect can bend the path — but the head rotates {f:.2} times a second and averages that coupling out: the long-term axis tilts by {} from the normal cell's and the helix is {:.2} µm wide against {radius0:.2} µm ({}; see §3), where the paper, without a rotation-averaging fluid, found circles.",
            r.linearity_deg.map(|d| format!("{d:.2}°")).unwrap_or_else(|| "—".into()),
            m.helix.radius_um,
            dr(m.helix.radius_um, radius0)
        ),
        "I" => "The diamond head's drag is close to the ellipse's; symmetric, so the path stays nearly straight — the paper's circular path would need an asymmetry the shape does not have.".to_string(),
        "J" | "K" => "A tapered head changes drag only slightly and keeps its mirror symmetries, so its path stays near the normal cell's; the paper's 'triangular' circular paths are not reproduced by Stokes flow with a prescribed beat.".to_string(),
        "L" | "M" | "N" | "O" => format!(
            "A shorter flagellum keeps the beat's motor density (fewer dynein nodes) and its {:.0} µm activation envelope, so it ends before the bend has grown: smaller amplitude where the thrust is made, and thrust grows with amplitude squared in Stokes flow, against an unchanged head drag. Slower, as in the paper, but far more steeply (the paper's short tails keep 60–85 % of the normal speed){}. Its body-frame beat is prescribed and unchanged, but its head rotates at {f:.2} Hz against the normal cell's {f0:.2} Hz ({}) — slower, as the paper's short tails (4.2 ± 0.5 Hz against 5.4 Hz).",
            envelope_length_um(cfg),
            envelope
                .map(|v| {
                    let (fixed, scaled) = (r.velocity_um_s / v0, v / v0);
                    format!(
                        "; with the envelope scaled with the tail instead it swims {v:.1} µm/s, {:.0} % of the normal speed instead of {:.0} % (§6), so the fixed envelope makes {}",
                        100.0 * scaled,
                        100.0 * fixed,
                        if scaled >= 0.6 {
                            "all of the collapse beyond the paper's range (scaled, it keeps at least 60 %)"
                        } else {
                            "part of the collapse (scaled, it still keeps less than the paper's 60 %)"
                        }
                    )
                })
                .unwrap_or_default(),
            dr(f, f0)
        ),
        _ => String::new(),
    };
    out.push_str(&why);
    out
}

/// The switch-point beat's activation envelope length (µm), or the default's.
fn envelope_length_um(cfg: &StudyConfig) -> f64 {
    match &cfg.model.beat {
        spermsim::scenario::BeatConfig::SwitchPoint(p) => p.envelope_length_um,
        _ => spermsim::beat::switch_point::SwitchPointParams::default().envelope_length_um,
    }
}

/// The models that share the best rank by chance to reach the target, and whether the 95 %
/// intervals single one out: (ids with names, resolved).
pub fn best_reach(table1: &[Table1Row]) -> (Vec<String>, bool) {
    let top: Vec<&Table1Row> = table1.iter().filter(|r| r.rank_range[0] == 1).collect();
    let resolved = top.len() == 1 && top[0].rank_resolved();
    let names = top.iter().map(|r| format!("{} {}", r.id, r.name)).collect();
    (names, resolved)
}

/// The closing line's reach clause: a winner only when the intervals separate it, else the
/// tie with its range.
pub fn best_reach_phrase(table1: &[Table1Row], target_um: f64) -> String {
    let (names, resolved) = best_reach(table1);
    match names.as_slice() {
        [] => format!("no ranking by chance to reach {target_um:.0} µm"),
        [one] if resolved => format!("best chance to reach {target_um:.0} µm: {one}"),
        many => {
            let worst = table1
                .iter()
                .filter(|r| r.rank_range[0] == 1)
                .map(|r| r.rank_range[1])
                .max()
                .unwrap_or(1);
            let ids: Vec<&str> = many
                .iter()
                .map(|n| n.split(' ').next().unwrap_or(""))
                .collect();
            format!(
                "chance to reach {target_um:.0} µm: {} tied at ranks 1–{worst} (the 95 % intervals do not separate them)",
                ids.join(", ")
            )
        }
    }
}

/// `(min, id of min, max, id of max)` of `f` over `rows`.
fn extremes<'a>(
    rows: impl Iterator<Item = &'a Table1Row>,
    f: impl Fn(&Table1Row) -> f64,
) -> Option<(f64, &'a str, f64, &'a str)> {
    let mut out: Option<(f64, &str, f64, &str)> = None;
    for r in rows {
        let v = f(r);
        out = Some(match out {
            None => (v, &r.id, v, &r.id),
            Some((lo, li, hi, hi_id)) => {
                let (lo, li) = if v < lo { (v, r.id.as_str()) } else { (lo, li) };
                let (hi, hi_id) = if v > hi {
                    (v, r.id.as_str())
                } else {
                    (hi, hi_id)
                };
                (lo, li, hi, hi_id)
            }
        });
    }
    out
}

/// The half-page summary of findings that opens the report: each headline conclusion with
/// its uncertainty and what decides it, all computed from the results.
pub fn findings_section(study: &StudyResult, cfg: &StudyConfig) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "## Summary of findings\n");
    let t = &study.table1;
    let Some(normal) = t
        .iter()
        .find(|r| r.category == Category::Normal)
        .or(t.first())
    else {
        return s;
    };
    let v0 = normal.velocity_um_s;
    let target_um = cfg.target_distance_m * 1e6;
    let minutes = cfg.prediction_s / 60.0;
    let change = |cat: Category| {
        extremes(t.iter().filter(|r| r.category == cat), |r| {
            100.0 * (r.velocity_um_s / v0 - 1.0)
        })
    };
    let heads: Vec<(f64, &str, f64, &str)> = [
        Category::LargeHead,
        Category::SmallHead,
        Category::AsymmetricalTriangular,
    ]
    .into_iter()
    .filter_map(change)
    .collect();
    let tail = change(Category::ShortTail);
    // 1. Speed: what moves it, and by how much.
    let head_max = heads
        .iter()
        .flat_map(|(lo, li, hi, hi_id)| [(lo.abs(), *li), (hi.abs(), *hi_id)])
        .fold((0.0, ""), |a, b| if b.0 > a.0 { b } else { a });
    let mut line = format!(
        "- **Speed.** The normal cell swims {v0:.1} µm/s (calibrated on the paper's 31 µm/s). "
    );
    if let Some((lo, li, hi, hi_id)) = tail {
        let tail_max = lo.abs().max(hi.abs());
        let dominant = if tail_max > head_max.0 {
            "tail length dominates"
        } else {
            "head shape and size dominate"
        };
        let _ = write!(
            line,
            "Of the morphology, {dominant}: the short tails change the speed by {lo:+.0} % ({li}) to \
             {hi:+.0} % ({hi_id}); the head variants by at most {:.0} % ({}). ",
            head_max.0, head_max.1
        );
    }
    let _ = write!(
        line,
        "These are deterministic Stokes-flow results for a prescribed beat; what decides them is \
         the beat (the sensitivity section's emergent-beat variant) and the hydrodynamic model, \
         not noise."
    );
    let _ = writeln!(s, "{line}");
    // 2. Reach: fractions, intervals, what decides the ranking.
    let populated = t.iter().any(|r| r.reach.cells > 0);
    if populated {
        let (lo, lo_id, hi, hi_id) =
            extremes(t.iter(), |r| r.reach.fraction).unwrap_or((0.0, "", 0.0, ""));
        let widest = t
            .iter()
            .map(|r| r.reach.fraction_ci95[1] - r.reach.fraction_ci95[0])
            .fold(0.0, f64::max);
        let (top, resolved) = best_reach(t);
        let rank_text = if resolved {
            format!(
                "{} ranks first, separated from the others by its interval",
                top[0]
            )
        } else {
            format!(
                "{} models share rank 1 (their intervals overlap), so no single best model is \
                 claimed",
                top.len()
            )
        };
        let _ = writeln!(
            s,
            "- **Chance to reach {target_um:.0} µm in {minutes:.0} min** ({} noisy cells per model): \
             from {:.0} % ({lo_id}) to {:.0} % ({hi_id}), each ±{:.0} points at most (Wilson 95 % \
             interval); {rank_text}. *Reach* counts a cell once its head has passed {target_um:.0} µm \
             along the normal cell's axis at any time in the {minutes:.0} minutes (first passage), so \
             it can be high while the median *progress* at the end (§4) is below {target_um:.0} µm — \
             a cell that got there may have turned back. The fractions rest on the assumed rotational \
             diffusion of the swimming direction and on the population size (the sensitivity \
             section).",
            cfg.population,
            100.0 * lo,
            100.0 * hi,
            50.0 * widest
        );
    }
    // 3. Sensitivity: which conclusions change under which variant.
    if let Some(sens) = &study.sensitivity {
        let mut moved: Vec<String> = Vec::new();
        for c in spermsim::study::Conclusion::ALL {
            let by: Vec<&str> = sens
                .variants
                .iter()
                .filter(|v| {
                    v.verdicts.iter().any(|x| {
                        x.conclusion == c
                            && matches!(x.verdict, Verdict::Changes | Verdict::Contradicts)
                    })
                })
                .map(|v| v.label.as_str())
                .collect();
            if by.is_empty() {
                moved.push(format!("{}: hold under every variant", c.label()));
            } else {
                moved.push(format!("{}: change under {}", c.label(), by.join(", ")));
            }
        }
        let _ = writeln!(
            s,
            "- **How robust.** Recomputed under {} variants of what the paper does not fix: {}.",
            sens.variants.len(),
            moved.join("; ")
        );
    }
    // 4. The direct check of the prediction.
    let horizon_s = study
        .models
        .iter()
        .filter_map(|m| m.direct.as_ref().map(|d| d.duration_s))
        .fold(0.0, f64::max);
    let checked: Vec<(&str, f64)> = study
        .models
        .iter()
        .filter_map(|m| {
            m.direct.as_ref().map(|d| {
                let worst = d.screw_error_m.iter().cloned().fold(0.0, f64::max);
                (m.id.as_str(), worst * 1e6)
            })
        })
        .collect();
    if let Some((id, worst)) = checked
        .iter()
        .copied()
        .fold(None, |a: Option<(&str, f64)>, b| match a {
            Some(a) if a.1 >= b.1 => Some(a),
            _ => Some(b),
        })
    {
        let _ = writeln!(
            s,
            "- **The {minutes:.0}-minute paths** come from composing each model's one-period screw \
             motion; a direct simulation of {} model(s) over {} agrees with it to {} at worst \
             ({id}): the long-term paths are as good as the swimming behind them, and their \
             uncertainty is the model's (beat, hydrodynamics), not the composition's.",
            checked.len(),
            if horizon_s >= cfg.prediction_s - 1e-9 {
                format!("the whole {minutes:.0} minutes")
            } else {
                format!("the first {horizon_s:.0} s")
            },
            if worst < 0.01 {
                "< 0.01 µm".to_string()
            } else {
                format!("{worst:.2} µm")
            }
        );
    }
    let _ = writeln!(
        s,
        "\nDetails, the paper's numbers beside ours and the per-model sections follow.\n"
    );
    s
}
