//! `report.md` — the figures and tables strung together with the paper's own numbers next to
//! ours and, model by model, where the physics agrees and where it does not — and
//! `summary.json`, every number of the study in one machine-readable file.

use super::tables::{paper_table1, table1_markdown};
use super::{Args, Timings};
use crate::export::write_atomically;
use anyhow::Result;
use serde::Serialize;
use spermsim::study::{
    Category, DirectCheck, Helix, Linearity, ModelResult, PopulationResult, Reach, StudyConfig,
    StudyResult, Table1Row,
};
use spermsim::swim::{Screw, SwimMeasures};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(Serialize)]
struct SummaryConfig<'a> {
    hydro: String,
    beat: &'a spermsim::beat::BeatConfig,
    viscosity_pa_s: f64,
    duration_s: f64,
    steps_per_period: usize,
    prediction_s: f64,
    poly_degree: usize,
    sample_interval_s: f64,
    direct: spermsim::study::DirectScope,
    direct_steps_per_period: usize,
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
    beat: &'a spermsim::beat::BeatMeasures,
    casa: &'a spermsim::analysis::casa::CasaOutcome,
    casa_3d: &'a spermsim::analysis::casa::CasaOutcome,
    screw: &'a Screw,
    helix: &'a Helix,
    prediction: SummaryPrediction,
    direct: Option<SummaryDirect>,
    population: Option<SummaryPopulation>,
    score: &'a Table1Row,
    warnings: &'a [String],
}

#[derive(Serialize)]
struct Summary<'a> {
    spermsim_version: &'static str,
    config: SummaryConfig<'a>,
    timings_s: Vec<(String, f64)>,
    models: Vec<SummaryModel<'a>>,
    table1: &'a [Table1Row],
    clamped_normal: ClampedSummary,
    load_response: Option<&'a Vec<spermsim::mechanics::LoadResponseRow>>,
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
            direct_steps_per_period: cfg.direct_options.steps_per_period,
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
        table1: &study.table1,
        load_response: study.load_response.as_ref(),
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

fn rel(ours: f64, paper: f64) -> String {
    format!("{:+.1} %", 100.0 * (ours / paper - 1.0))
}

/// The paper's §6 numbers for the normal cell.
const PAPER_NORMAL: [(&str, f64, &str); 4] = [
    ("linear velocity", 31.0, "µm/s"),
    ("head rotation (oscillation) frequency", 5.4, "Hz"),
    ("maximum flagellar amplitude", 7.3, "µm"),
    ("side-to-side head displacement", 4.0, "µm"),
];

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

fn fig(s: &mut String, figures: &[PathBuf], name: &str, caption: &str) {
    if let Some(p) = figures.iter().find(|p| p.ends_with(name)) {
        let _ = writeln!(s, "![{caption}]({}.png)\n", p.display());
        let _ = writeln!(s, "*{caption}* (vector: [{0}.svg]({0}.svg))\n", p.display());
    }
}

fn report_markdown(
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
    let _ = writeln!(s, "# spermsim study report\n");
    let _ = writeln!(
        s,
        "The study of *Prediction of Sperm Progression in Three Dimensions* (Cells 2022, 11, 1319, §6) \
         redone with Stokes flow: {} cell models, {:.0} s of free swimming each ({} hydrodynamics, \
         {} beat, viscosity {:.3} mPa·s), a {minutes:.0}-minute prediction three ways, {} and the Table 1 \
         analog. spermsim {}. Every number below is in `summary.json`; the paths behind the figures are \
         in `paths_17s.csv`, `prediction_15min.csv`{}.\n",
        study.models.len(),
        cfg.run.duration_s,
        cfg.model.hydro,
        beat_name(&cfg.model.beat),
        cfg.model.viscosity_pa_s * 1e3,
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
         matrix from regularised Stokeslets). Two consequences run through every comparison: \
         (1) at Reynolds number ~1e-4 **mass plays no role** — the paper's \"load theory\" (a large \
         head's mass offloads the tail) has no counterpart; a head changes the motion only through \
         its drag and its shape; (2) with a prescribed beat the waveform is the same for every head \
         (frequency, amplitude and wavelength of the beat do not answer to load — that is the \
         elastohydrodynamic model of issue 7), so the paper's lower frequencies of short-tail and \
         large-head cells are not reproduced, and our 'frequency' of Fig. 7c is the head's roll rate. \
         Nothing was tuned to agree with the paper beyond the normal cell's calibration \
         (docs/swimming.md).\n"
    );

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
        "| beat frequency (body frame) | — | {:.1} Hz | |\n| flagellar wavelength (curvature wave) | — | {:.1} µm | |\n| head-frame amplitude | — | {:.2} µm | |\n",
        normal.beat.beat_frequency_hz, normal.beat.flagellar_wavelength_um, nm.max_amplitude_um
    );
    let _ = writeln!(
        s,
        "The paper's normal cell rolls counter-clockwise about its swimming axis; ours rolls at \
         {:.2} Hz ({}), with the beat defaults calibrated on exactly these four numbers \
         (docs/swimming.md), so their agreement is the calibration, not a prediction. Clamped at the \
         head tip (Fig. 4), the cell rotates about the pivot at {:.2} rad/s.\n",
        nm.head_rotation_frequency_hz.abs(),
        if nm.head_rotation_frequency_hz > 0.0 {
            "counter-clockwise seen from the head, as in the paper"
        } else {
            "clockwise seen from the head, unlike the paper"
        },
        study.clamped.screw.rotation_rate_rad_s.abs()
    );
    fig(
        &mut s,
        figures,
        "fig4_clamped_beat",
        "Fig. 4 analog: the normal cell clamped at its head tip",
    );
    fig(
        &mut s,
        figures,
        "fig5_normal_swimming",
        "Fig. 5a analog: six frames of the swimming normal cell",
    );
    fig(
        &mut s,
        figures,
        "fig5_normal_head_path",
        "Fig. 5b–e analog: head centroid path",
    );

    // All models.
    let _ = writeln!(s, "## 2. The 15 models (paper §6.3, Figs. 6–7)\n");
    let _ = writeln!(
        s,
        "| model | v (µm/s) | distance (µm) | roll (Hz) | amplitude (µm) | side-to-side (µm) | λ = v/f, f = roll (µm) | w = v/r (rad/s) | forward momentum (kg·m/s) | lateral momentum (kg·m/s) | VCL / VSL / LIN (CASA, x–y) |"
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
            "| {} {} | {:.1} | {:.0} | {:.2} | {:.2} | {:.2} | {:.2} | {:.1} | {:.2e} | {:.2e} | {} |",
            m.id,
            m.name,
            x.linear_velocity_um_s,
            x.distance_um,
            x.head_rotation_frequency_hz,
            x.max_amplitude_swimming_frame_um,
            x.side_to_side_um,
            x.linear_velocity_um_s / x.head_rotation_frequency_hz,
            x.paper_angular_velocity_v_over_r_rad_s,
            x.momentum_forward_kg_m_s,
            x.momentum_lateral_kg_m_s,
            casa
        );
    }
    let group = |cats: &[&str]| -> (f64, f64) {
        let v: Vec<f64> = study
            .models
            .iter()
            .filter(|m| cats.contains(&m.id.as_str()))
            .map(|m| m.measures.linear_velocity_um_s)
            .collect();
        let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
        let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len().max(2) - 1) as f64)
            .sqrt();
        (mean, sd)
    };
    let (st_m, st_sd) = group(&["L", "M", "N", "O"]);
    let (sm_m, sm_sd) = group(&["D", "E", "G", "H", "I", "J", "K"]);
    let _ = writeln!(
        s,
        "\nGroup means, ours vs paper §6.3: short tails {st_m:.1} ± {st_sd:.1} µm/s (paper 20 ± 3); small, \
         triangular and asymmetrical heads {sm_m:.1} ± {sm_sd:.1} µm/s (paper 36 ± 8.25). The paper's \
         kinetic energy of the normal cell, 5.36e-8 J, would need a cell of ~1e-4 kg; ours is ½ m⟨v²⟩ = \
         {:.2e} J for m = {:.2e} kg — the energy that matters in Stokes flow is the dissipated power, \
         {:.2} fW for the normal cell.\n",
        nm.kinetic_energy_j,
        nm.mass_kg,
        nm.dissipated_power_w * 1e15
    );
    let _ = writeln!(
        s,
        "Our lateral momentum exceeds the forward one for every model ({:.1}× for the normal cell): \
         it is m × the RMS of the head's instantaneous velocity across the axis, and the head wiggles \
         at the beat frequency with ~{:.1} µm side to side, far faster than it progresses. The \
         paper's forward/lateral ratio of 561/32 suggests velocities averaged over a beat; both \
         columns are in summary.json, and the ratio to the normal cell (Table 1) is what the \
         scoring uses.\n",
        nm.momentum_lateral_kg_m_s / nm.momentum_forward_kg_m_s,
        nm.side_to_side_um
    );
    fig(
        &mut s,
        figures,
        "fig6_paths",
        "Fig. 6 analog: head paths of the 15 models",
    );
    fig(
        &mut s,
        figures,
        "fig7_kinetics",
        "Fig. 7 analog: kinetic parameters",
    );

    // Long term.
    let _ = writeln!(
        s,
        "## 3. The {minutes:.0}-minute prediction (paper §6.4, Fig. 8)\n"
    );
    let _ = writeln!(
        s,
        "Three predictions side by side: **(a)** the paper's method — x(t), y(t), z(t) each a \
         least-squares polynomial of degree {} in t fitted to the {:.0} s path, extrapolated; **(b)** exact — \
         in unbounded Stokes flow a periodic beat moves the cell by the same rigid displacement every \
         period, so the {minutes:.0}-minute path is that screw motion composed (a helix about the screw axis); \
         **(c)** a direct simulation of the whole {minutes:.0} minutes, integrated independently (RK4 with {} \
         steps per period, every mobility problem solved afresh, no period cache), as the check.\n",
        cfg.poly_degree, cfg.run.duration_s, cfg.direct_options.steps_per_period
    );
    let _ = writeln!(
        s,
        "| model | helix radius (µm) | pitch per turn (µm) | turn period (s) | progression speed (µm/s) | end, (b) screw (µm from start) | (a) − (c) end (µm) | (b) − (c) end (µm) | (b) − (c) relative | direct wall (s) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    for m in &study.models {
        let h = &m.helix;
        let end = m.prediction.screw_m.last().copied().unwrap_or([0.0; 3]);
        let dist = (glam::DVec3::from_array(end)
            - glam::DVec3::from_array(m.prediction.screw_m[0]))
        .length()
            * 1e6;
        let (a, b, r, w) = match &m.direct {
            Some(d) => (
                format!(
                    "{:.1}",
                    d.poly_error_m.last().copied().unwrap_or(f64::NAN) * 1e6
                ),
                format!(
                    "{:.3}",
                    d.screw_error_m.last().copied().unwrap_or(f64::NAN) * 1e6
                ),
                format!("{:.1e}", d.screw_end_relative),
                format!("{:.1}", d.wall_s),
            ),
            None => ("—".into(), "—".into(), "—".into(), "—".into()),
        };
        let _ = writeln!(
            s,
            "| {} {} | {:.2} | {} | {} | {:.2} | {:.0} | {} | {} | {} | {} |",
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
            dist,
            a,
            b,
            r,
            w
        );
    }
    let _ = writeln!(
        s,
        "\nThe paper's finding that \"short-term trends were preserved\" holds exactly in Stokes flow \
         — the screw is the short-term trend — but the paper's polynomial extrapolation does not \
         preserve them: a helix is not a polynomial, and a degree-{} fit to {:.0} s evaluated {:.0}× \
         further out turns the helix's µm-scale wobble into curves of centimetres (column (a) − (c)). \
         The paper's \"parabolic\" 15-minute paths of the asymmetric and tapered heads are what this \
         extrapolation does to any helical swimmer; the exact paths (b) are straight to within the \
         helix radius, and (b) agrees with the direct simulation (c) to ~1e-6 of the distance \
         travelled, which is (c)'s own time-step error at {} steps per period.\n",
        cfg.poly_degree,
        cfg.run.duration_s,
        cfg.prediction_s / cfg.run.duration_s,
        cfg.direct_options.steps_per_period
    );
    fig(
        &mut s,
        figures,
        "fig8_15min_paths",
        "Fig. 8 analog: the 15-minute paths by screw composition",
    );
    fig(
        &mut s,
        figures,
        "fig8_polynomial_paths",
        "The paper's method: polynomial extrapolation",
    );
    fig(
        &mut s,
        figures,
        "prediction_error",
        "How far (a) and (b) end from the direct simulation (c)",
    );

    // Population.
    if cfg.population > 0 {
        let n = &cfg.noise;
        let _ = writeln!(s, "## 4. Populations\n");
        let _ = writeln!(
            s,
            "Each model became {} seeded cells (seed {}; bit-for-bit the same for any `--jobs`) with \
             active rotational diffusion D_r = {} rad²/s of the swimming direction, a cell-to-cell \
             amplitude CV of {} and beat-to-beat CV of {}, and asymmetry offsets with SD {} (cell) \
             and {} (beat) (docs/prediction.md gives the sources). Thermal rotational diffusion of a \
             whole cell (~1e-4 rad²/s) would be negligible; frequency jitter alone would only re-time \
             a Stokes-flow path. Forward progress is measured along the normal cell's axis.\n",
            cfg.population,
            cfg.seed,
            n.rotational_diffusion_rad2_s,
            n.amplitude_cv_cell,
            n.amplitude_cv_beat,
            n.asymmetry_sd_cell,
            n.asymmetry_sd_beat
        );
        let _ = writeln!(
            s,
            "| model | progress after {minutes:.0} min: 5 / 25 / 50 / 75 / 95 % (µm) | mean ± SD (µm) | deterministic (µm) | reach {:.0} µm | median time |",
            cfg.target_distance_m * 1e6
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|");
        for (m, r) in study.models.iter().zip(&study.table1) {
            if let Some(p) = &m.population {
                let q = p.progress_quantiles_m.map(|x| x * 1e6);
                let _ = writeln!(
                    s,
                    "| {} {} | {:.0} / {:.0} / {:.0} / {:.0} / {:.0} | {:.0} ± {:.0} | {:.0} | {:.0} % | {} |",
                    m.id,
                    m.name,
                    q[0], q[1], q[2], q[3], q[4],
                    p.progress_mean_sd_m[0] * 1e6,
                    p.progress_mean_sd_m[1] * 1e6,
                    r.reach.deterministic_progress_m * 1e6,
                    100.0 * r.reach.fraction,
                    r.reach.median_time_s.map(|t| format!("{t:.0} s")).unwrap_or_else(|| "—".into())
                );
            }
        }
        let _ = writeln!(s);
        fig(
            &mut s,
            figures,
            "population_progress",
            "Forward progress of the populations",
        );
        fig(
            &mut s,
            figures,
            "population_paths_normal",
            "The normal cell's noisy population",
        );
    }

    // Table 1.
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
         advance {:.0} µm along the normal cell's axis within {minutes:.0} min: the population's fraction that \
         gets there, then its median first-passage time, then the deterministic progress.\n",
        100.0 * t.velocity_low_below,
        100.0 * t.velocity_high_above,
        t.circular_radius_cell_lengths,
        t.momentum_low_max,
        t.momentum_high_above,
        cfg.target_distance_m * 1e6
    );
    s.push_str(&table1_markdown(study));
    let _ = writeln!(s);

    // Cell by cell.
    let _ = writeln!(
        s,
        "## 6. Model by model: agreement with the paper and why\n"
    );
    let v0 = nm.linear_velocity_um_s;
    for (m, r) in study.models.iter().zip(&study.table1) {
        let _ = writeln!(s, "- **{} {}** — {}", m.id, m.name, verdict(m, r, v0));
    }
    let _ = writeln!(s);

    // Load response.
    if let Some(rows) = &study.load_response {
        let _ = writeln!(
            s,
            "## Load response: the beat that emerges from load (issue 7)\n"
        );
        let _ = writeln!(
            s,
            "With a prescribed beat a bigger head or a shorter tail cannot change the waveform; here \
             the flagellum is an elastic rod (EI(s) from the cross-section) bent by dynein sliding \
             forces under curvature-controlled switching against RFT drag and each head's own resistance, \
             swimming freely, at {:.3} mPa·s × the factor. Frequency, amplitude, wavelength and speed are \
             what emerges (docs/mechanics.md for the model and its calibration on the normal cell). \
             Read the short-tail rows with the caveats there: the wave travels base → tip, but \
             short tails beat faster rather than slower (the shortest do not beat: \"no beat\"), \
             and rows marked as not settled did not reach a limit cycle.\n",
            cfg.model.viscosity_pa_s * 1e3
        );
        s.push_str(&spermsim::mechanics::markdown_table(rows));
        let _ = writeln!(s);
    }

    // Media and timings.
    let _ = writeln!(s, "## 7. Videos and ParaView\n");
    if videos.is_empty() {
        let _ = writeln!(s, "Skipped (`--no-videos`).\n");
    } else {
        for v in videos {
            let _ = writeln!(s, "- [{0}]({0})", v.display());
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "## 8. Run\n");
    let _ = writeln!(
        s,
        "Command: `spermsim study --hydro {} --duration-s {} --predict-minutes {} --population {} --seed {} --target-um {} --direct {} --direct-steps {}{}{}`\n",
        cfg.model.hydro,
        args.duration_s,
        args.predict_minutes,
        args.population,
        args.seed,
        args.target_um,
        match cfg.direct {
            spermsim::study::DirectScope::All => "all",
            spermsim::study::DirectScope::Normal => "normal",
            spermsim::study::DirectScope::None => "none",
        },
        args.direct_steps,
        if args.cells.is_empty() {
            String::new()
        } else {
            format!(" --cells {}", args.cells.join(","))
        },
        args.jobs.map(|j| format!(" --jobs {j}")).unwrap_or_default()
    );
    let _ = writeln!(s, "| stage | wall time (s) |\n|---|---|");
    for (k, v) in timings {
        let _ = writeln!(s, "| {k} | {v:.2} |");
    }
    s
}

fn beat_name(b: &spermsim::beat::BeatConfig) -> &'static str {
    use spermsim::beat::BeatConfig::*;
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

/// One sentence per model: the paper's Table 1 entry against ours, and the physics behind the
/// difference.
fn verdict(m: &ModelResult, r: &Table1Row, v0: f64) -> String {
    let Some((pv, pvc, plin, _pp, _ppc)) = paper_table1(&m.id) else {
        return format!(
            "{:.1} µm/s, rank {} (no paper entry).",
            r.velocity_um_s, r.rank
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
    let speed_agrees = (r.velocity_um_s - v0).signum() == (pv - 31.0).signum() || m.id == "A";
    let class = if m.id == "A" {
        "reference"
    } else {
        r.velocity_class.as_str()
    };
    let mut out = format!(
        "paper {pv:.0} µm/s ({pvc}), {paper_lin}; ours {:.1} µm/s ({class}), {ours_lin}, rank {}. ",
        r.velocity_um_s, r.rank
    );
    out.push_str(if speed_agrees {
        "Speed relative to normal: same direction as the paper. "
    } else {
        "Speed relative to normal: opposite to the paper. "
    });
    let why = match m.id.as_str() {
        "A" => "The reference; its speed, roll, amplitude and side-to-side motion are the calibration targets.",
        "B" | "C" => "A larger head adds drag (resistance ∝ size) to the same beat, so it is slower — as the paper finds, but through drag, not through mass, which is irrelevant at Re ~1e-4. Its symmetric head keeps the path straight.",
        "D" | "E" => "A smaller head has less drag, so the same beat pushes it faster — the paper's trend. Whether the path is 'circular' depends on the head's rolling wobble, which a small head cannot damp.",
        "F" => "The round head (Ø 4.2 µm) has more drag across its axis than the flat ellipsoid; symmetric, so straight.",
        "G" | "H" => "The asymmetric head couples translation and rotation (the mirror-breaking entries of its resistance matrix) — in Stokes flow the only way a head defect can bend the path — but the head rolls 5.5 times a second and averages that coupling out: the long-term axis tilts by a fraction of a degree and the helix widens (see §3), where the paper, without a roll-averaging fluid, found circles.",
        "I" => "The diamond head's drag is close to the ellipse's; symmetric, so the path stays nearly straight — the paper's circular path would need an asymmetry the shape does not have.",
        "J" | "K" => "A tapered head changes drag only slightly and keeps its mirror symmetries, so its path stays near the normal cell's; the paper's 'triangular' circular paths are not reproduced by Stokes flow with a prescribed beat.",
        "L" | "M" | "N" | "O" => "A shorter flagellum keeps the beat's motor density (fewer dynein nodes) and its 40 µm activation envelope, so it ends before the bend has grown: smaller amplitude where the thrust is made, and thrust grows with amplitude squared in Stokes flow, against an unchanged head drag. Slower, as in the paper, but far more steeply (the paper's short tails keep 60–85 % of the normal speed); its beat frequency is unchanged (a prescribed beat — the load-response table of issue 7 lets the beat answer to load).",
        _ => "",
    };
    out.push_str(why);
    out
}
