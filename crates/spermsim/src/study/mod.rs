//! The study (paper §6, Figs. 4–8, Table 1): the 15 cell models swum for 17 s, their paths
//! predicted for 15 minutes three ways, populations with noise, and the pathologies scored by
//! their chance to reach the egg.
//!
//! **Pipeline.** Each stage runs the models in parallel (rayon) and is timed:
//! 1. *models* — each cell's head resistance (regularised Stokeslets on its own head surface),
//!    beat, hydrodynamics and mass ([`model::CellModel`]);
//! 2. *swim* — 17 s of force- and torque-free swimming with every outcome measure (paper §5) and
//!    CASA; the normal cell also clamped at its head tip (paper §4, Fig. 4);
//! 3. *predict* — the 15-minute path (paper §6.4) by (a) the paper's method, a least-squares
//!    polynomial in t per coordinate fitted to the 17 s path and extrapolated
//!    ([`crate::predict::PolyFit`]), and (b) the exact screw composition of the rigid
//!    displacement per beat period ([`crate::swim::Screw`]): in unbounded Stokes flow a periodic
//!    beat moves the body by the same displacement g ∈ SE(3) every period, so the long-term path
//!    is a helix about the screw axis;
//! 4. *population* — with `population > 0`, N seeded cells per model with active rotational
//!    diffusion and cell-to-cell and beat-to-beat waveform variability
//!    ([`crate::predict::population`]);
//! 5. *direct* — (c) an independent direct simulation (no period cache, a different time step,
//!    [`crate::predict::direct_simulation`]) as the check on (b), over the whole window or, by
//!    default, its first seconds (`direct_horizon_s`): a composition error of g would grow in
//!    proportion to the periods composed, so the relative agreement over a few hundred periods
//!    checks the same thing as over 18 000, at 1/90 of the cost;
//! 6. *score* — the Table 1 analog ([`score`]);
//! 7. *sensitivity* — the study's conclusions recomputed under the assumptions the paper does
//!    not fix, and the ranks over further population seeds ([`sensitivity`]).
//!
//! The library does no I/O: the command line writes the tables, figures, videos and report.

pub mod model;
pub mod near_wall;
pub mod score;
pub mod sensitivity;

pub use model::{CellModel, HydroChoice, ModelOptions};
pub use score::{Category, Level, Linearity, Reach, Table1Row, Thresholds};
pub use sensitivity::{
    Conclusion, SeedStability, SensitivityOptions, SensitivityResult, SensitivityScope,
    VariantResult, Verdict, VerdictRow,
};

use crate::analysis::casa::{measure_continuous, CasaOptions, CasaOutcome, View};
use crate::beat::{beat_measures, sample_period, BeatMeasures, BeatModel};
use crate::error::{Error, Result};
use crate::predict::{
    direct_simulation, simulate_population, CellPath, DirectOptions, DirectPath, NoiseModel,
    PolyFit, PopulationParams, WaveformGrid,
};
use crate::scenario::BeatConfig;
use crate::swim::{
    progression_axis, swim_measures, swimming_frame_amplitude_m, MeasureInputs, Mode, Pose,
    RunParams, Screw, SwimMeasures, Trajectory,
};
use crate::CellParams;
use glam::{DQuat, DVec3};
use rayon::prelude::*;
use serde::Serialize;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant as Clock;

/// Which models get the direct 15-minute check.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DirectScope {
    /// None (the check is skipped).
    None,
    /// The normal cell only.
    Normal,
    /// Every model.
    All,
}

/// Everything a study needs; [`StudyConfig::default`] is the paper's study.
#[derive(Debug, Clone)]
pub struct StudyConfig {
    /// The cells: (id, parameters). Default: the 15 presets A–O.
    pub cells: Vec<(String, CellParams)>,
    /// Physics shared by every model.
    pub model: ModelOptions,
    /// The short run (paper: 17 s, identity orientation).
    pub run: RunParams,
    /// Duration of the long-term prediction (s), rounded to whole beat periods per model.
    pub prediction_s: f64,
    /// Degree of the paper's polynomial fit.
    pub poly_degree: usize,
    /// Sampling of the predicted paths (s), rounded to whole beat periods per model.
    pub sample_interval_s: f64,
    /// Which models get the direct check.
    pub direct: DirectScope,
    /// Duration of the direct check (s, rounded to whole periods per model); `None`: the whole
    /// prediction window. Default 5 s.
    pub direct_horizon_s: Option<f64>,
    /// Steps of the direct check.
    pub direct_options: DirectOptions,
    /// Cells per model in the population (0: none).
    pub population: usize,
    /// Seed of the population.
    pub seed: u64,
    /// Noise of the population.
    pub noise: NoiseModel,
    /// Distance to advance along the normal cell's axis for the ranking (m).
    pub target_distance_m: f64,
    /// Class thresholds.
    pub thresholds: Thresholds,
    /// Duration of the clamped run of the normal cell (s).
    pub clamped_s: f64,
    /// CASA options for the short run.
    pub casa: CasaOptions,
    /// Viscosity factors of the elastohydrodynamic load-response table for the
    /// study's cells; `None` skips it.
    pub load_response: Option<Vec<f64>>,
    /// Turn the lab frame (the common initial orientation of every cell) so that the normal
    /// cell's long-term progression axis is +x — the paper's "forward direction along x".
    pub align_to_normal: bool,
    /// Which conclusions are recomputed under which variant ([`sensitivity`]).
    pub sensitivity: SensitivityOptions,
}

impl Default for StudyConfig {
    fn default() -> Self {
        StudyConfig {
            cells: crate::morphology::presets()
                .into_iter()
                .map(|p| (p.id.to_string(), p.cell))
                .collect(),
            model: ModelOptions::default(),
            run: RunParams::default(),
            prediction_s: 900.0,
            poly_degree: 3,
            sample_interval_s: 1.0,
            direct: DirectScope::All,
            direct_horizon_s: Some(DEFAULT_DIRECT_HORIZON_S),
            direct_options: DirectOptions::default(),
            population: 0,
            seed: 1,
            noise: NoiseModel::default(),
            target_distance_m: 500e-6,
            thresholds: Thresholds::default(),
            clamped_s: 1.0,
            casa: CasaOptions::default(),
            load_response: None,
            align_to_normal: true,
            sensitivity: SensitivityOptions::default(),
        }
    }
}

/// Default duration of the direct check (s): 100 periods of the normal cell.
pub const DEFAULT_DIRECT_HORIZON_S: f64 = 5.0;

impl StudyConfig {
    /// Check the fields; errors name the option.
    pub fn validate(&self) -> Result<()> {
        if self.cells.is_empty() {
            return Err(Error::param(
                "cells",
                0,
                "the study needs at least one cell",
            ));
        }
        self.model.validate()?;
        self.run.validate()?;
        let positive = |name: &str, v: f64, what: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::param(name, v, what))
            }
        };
        positive(
            "prediction_s",
            self.prediction_s,
            "must be a positive duration (s)",
        )?;
        positive(
            "sample_interval_s",
            self.sample_interval_s,
            "must be a positive interval (s)",
        )?;
        positive(
            "target_distance_m",
            self.target_distance_m,
            "must be a positive distance (m)",
        )?;
        positive(
            "clamped_s",
            self.clamped_s,
            "must be a positive duration (s)",
        )?;
        if let Some(h) = self.direct_horizon_s {
            positive("direct_horizon_s", h, "must be a positive duration (s)")?;
        }
        self.sensitivity.validate()?;
        if self.poly_degree > 12 {
            return Err(Error::param(
                "poly_degree",
                self.poly_degree,
                "at most 12 (higher degrees only fit noise and explode when extrapolated)",
            ));
        }
        self.noise.validate()?;
        self.casa.validate()
    }

    /// Index of the normal cell (id `A`, else the first cell).
    pub fn normal_index(&self) -> usize {
        self.cells.iter().position(|(id, _)| id == "A").unwrap_or(0)
    }
}

/// A stage of the pipeline, for progress and timings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// Head resistances, beats, masses.
    Models,
    /// One period of the normal cell, to turn the lab frame along its axis.
    Frame,
    /// 17 s free swimming (+ the clamped normal cell).
    Swim,
    /// Polynomial and screw predictions.
    Predict,
    /// Populations.
    Population,
    /// The direct 15-minute check.
    Direct,
    /// The elastohydrodynamic load-response table.
    LoadResponse,
    /// Table 1.
    Score,
    /// The conclusions under the sensitivity variants and further seeds.
    Sensitivity,
}

impl Stage {
    /// Lower-case name.
    pub fn as_str(self) -> &'static str {
        match self {
            Stage::Models => "models",
            Stage::Frame => "frame",
            Stage::Swim => "swim",
            Stage::Predict => "predict",
            Stage::Population => "population",
            Stage::Direct => "direct",
            Stage::LoadResponse => "load_response",
            Stage::Score => "score",
            Stage::Sensitivity => "sensitivity",
        }
    }
}

/// Progress of a study: `done` of `total` units of `stage`.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    /// The stage.
    pub stage: Stage,
    /// Units done.
    pub done: usize,
    /// Units in the stage.
    pub total: usize,
}

/// The helix of the long-term path (screw motion per period).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Helix {
    /// Unit axis (lab).
    pub axis: [f64; 3],
    /// A point of the axis (µm).
    pub axis_point_um: [f64; 3],
    /// Radius of the stroboscopic head helix (µm).
    pub radius_um: f64,
    /// Advance along the axis per turn (µm); infinite for a non-rotating cell.
    pub pitch_per_turn_um: f64,
    /// Advance along the axis per beat period (µm).
    pub pitch_per_period_um: f64,
    /// Progression speed along the axis (µm/s).
    pub progression_speed_um_s: f64,
    /// Rotation rate about the axis (rad/s, right-handed about `axis`).
    pub rotation_rate_rad_s: f64,
    /// Time of one turn about the axis (s); infinite if it does not turn.
    pub turn_period_s: f64,
}

impl Helix {
    /// The helix of a screw.
    pub fn of(s: &Screw) -> Helix {
        let w = s.rotation_rate_rad_s;
        let turn = if w.abs() > 0.0 {
            2.0 * std::f64::consts::PI / w.abs()
        } else {
            f64::INFINITY
        };
        Helix {
            axis: s.axis,
            axis_point_um: (DVec3::from_array(s.axis_point_m) * 1e6).to_array(),
            radius_um: s.radius_m * 1e6,
            pitch_per_turn_um: s.progression_speed_m_s * turn * 1e6,
            pitch_per_period_um: s.pitch_m * 1e6,
            progression_speed_um_s: s.progression_speed_m_s * 1e6,
            rotation_rate_rad_s: w,
            turn_period_s: turn,
        }
    }
}

/// The long-term prediction of one model: (a) polynomial and (b) screw, sampled together.
#[derive(Debug, Clone, Serialize)]
pub struct Prediction {
    /// Whole beat periods predicted.
    pub periods: u64,
    /// Duration predicted (s): `periods` × the beat period.
    pub duration_s: f64,
    /// Sample times (s), whole periods.
    pub t_s: Vec<f64>,
    /// (b) exact: head centroid by screw composition (m).
    pub screw_m: Vec<[f64; 3]>,
    /// (a) paper: the polynomial fit evaluated at the same times (m).
    pub poly_m: Vec<[f64; 3]>,
    /// The polynomial.
    pub poly: PolyFit,
    /// Final pose by screw composition.
    #[serde(skip)]
    pub screw_end: Pose,
}

/// The direct check of one model against (a) and (b).
#[derive(Debug, Clone, Serialize)]
pub struct DirectCheck {
    /// Sample times (s).
    pub t_s: Vec<f64>,
    /// Head centroid of the direct simulation (m).
    pub direct_m: Vec<[f64; 3]>,
    /// Distance of (b) screw from (c) direct at each sample (m).
    pub screw_error_m: Vec<f64>,
    /// Distance of (a) polynomial from (c) direct at each sample (m).
    pub poly_error_m: Vec<f64>,
    /// End distance of (b) from (c), relative to the distance travelled.
    pub screw_end_relative: f64,
    /// End orientation difference of (b) and (c) (rad).
    pub screw_end_angle_rad: f64,
    /// Duration of the check (s, whole periods).
    pub duration_s: f64,
    /// RK4 steps of the direct simulation.
    pub steps: usize,
    /// Mobility solves of the direct simulation.
    pub evaluations: usize,
    /// Wall time of this model's direct simulation (s).
    pub wall_s: f64,
}

/// The population of one model.
#[derive(Debug, Clone, Serialize)]
pub struct PopulationResult {
    /// Cells.
    pub cells: usize,
    /// Forward progress of each cell along the normal cell's axis at the end (m).
    pub progress_m: Vec<f64>,
    /// First-passage time of each cell to the target distance (s), `None` if not reached.
    pub first_passage_s: Vec<Option<f64>>,
    /// Quantiles 5, 25, 50, 75, 95 % of the progress (m).
    pub progress_quantiles_m: [f64; 5],
    /// Mean and standard deviation of the progress (m).
    pub progress_mean_sd_m: [f64; 2],
    /// Waveform grid nodes used (amplitude factors × asymmetry offsets).
    pub grid: [usize; 2],
    /// Paths of the cells (sampled like the prediction).
    #[serde(skip)]
    pub paths: Vec<CellPath>,
    /// The tabulated per-period displacements the cells were composed from (reused by the
    /// sensitivity variants that change only the noise or the seed).
    #[serde(skip)]
    pub waveform_grid: WaveformGrid,
}

/// Everything the study found about one model.
pub struct ModelResult {
    /// Id (A–O).
    pub id: String,
    /// Name.
    pub name: String,
    /// Category.
    pub category: Category,
    /// The assembled model.
    pub model: CellModel,
    /// The 17 s free-swimming run.
    pub trajectory: Trajectory,
    /// Body-frame beat measures.
    pub beat: BeatMeasures,
    /// Outcome measures (paper §5).
    pub measures: SwimMeasures,
    /// CASA of the x–y projection (what a microscope sees).
    pub casa: CasaOutcome,
    /// CASA of the 3D track.
    pub casa_3d: CasaOutcome,
    /// Long-term progression axis of the short run (unit, lab) and a point of it (m).
    pub progression: (DVec3, DVec3),
    /// Helix of the screw motion.
    pub helix: Helix,
    /// (a) and (b).
    pub prediction: Prediction,
    /// (c), if run.
    pub direct: Option<DirectCheck>,
    /// The population, if any.
    pub population: Option<PopulationResult>,
    /// Warnings (beat, population).
    pub warnings: Vec<String>,
}

/// The whole study.
pub struct StudyResult {
    /// One result per cell, in config order.
    pub models: Vec<ModelResult>,
    /// Index of the normal cell.
    pub normal: usize,
    /// The normal cell clamped at its head tip (Fig. 4).
    pub clamped: Trajectory,
    /// Table 1 analog, in model order.
    pub table1: Vec<Table1Row>,
    /// The elastohydrodynamic load-response table, if asked for.
    pub load_response: Option<Vec<crate::scenario::LoadResponseRow>>,
    /// The conclusions under the sensitivity variants and further seeds, if asked for.
    pub sensitivity: Option<SensitivityResult>,
    /// Wall time of each stage (s).
    pub timings: Vec<(Stage, f64)>,
}

fn timed<T>(
    timings: &mut Vec<(Stage, f64)>,
    stage: Stage,
    f: impl FnOnce() -> Result<T>,
) -> Result<T> {
    let t0 = Clock::now();
    let r = f()?;
    timings.push((stage, t0.elapsed().as_secs_f64()));
    Ok(r)
}

/// Whole periods of `period` closest to `duration` (at least 1).
fn whole_periods(duration: f64, period: f64) -> u64 {
    (duration / period).round().max(1.0) as u64
}

/// Run the study. `progress` is called from worker threads as units finish.
pub fn run_study(cfg: &StudyConfig, progress: &(dyn Fn(Progress) + Sync)) -> Result<StudyResult> {
    cfg.validate()?;
    let n = cfg.cells.len();
    let normal = cfg.normal_index();
    let mut timings = Vec::new();
    let tick = |stage: Stage, total: usize| {
        let done = AtomicUsize::new(0);
        progress(Progress {
            stage,
            done: 0,
            total,
        });
        move || {
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress(Progress {
                stage,
                done: d,
                total,
            });
        }
    };

    // 1. Models.
    let models: Vec<CellModel> = timed(&mut timings, Stage::Models, || {
        let t = tick(Stage::Models, n);
        cfg.cells
            .par_iter()
            .map(|(id, cell)| {
                let m = CellModel::from_options(cell, &cfg.model).map_err(|e| in_model(id, e));
                t();
                m
            })
            .collect()
    })?;

    // The lab frame: the normal cell's screw axis along +x (one period of its mobility problem).
    let mut cfg_aligned;
    let cfg = if cfg.align_to_normal {
        let q_cfg = cfg.run.initial_orientation.normalize();
        let one = timed(&mut timings, Stage::Frame, || {
            models[normal]
                .swimmer(Mode::Free)?
                .run(
                    &RunParams {
                        duration_s: models[normal].beat.period().unwrap_or(cfg.run.duration_s),
                        initial_orientation: q_cfg,
                        ..cfg.run
                    },
                    &mut |_| {},
                )
                .map_err(|e| in_model(&cfg.cells[normal].0, e))
        })?;
        cfg_aligned = cfg.clone();
        cfg_aligned.run.initial_orientation =
            DQuat::from_rotation_arc(one.screw.axis(), DVec3::X) * q_cfg;
        &cfg_aligned
    } else {
        cfg
    };

    // 2. Swim.
    let (swum, clamped): (Vec<SwimOne>, Trajectory) = timed(&mut timings, Stage::Swim, || {
        let t = tick(Stage::Swim, n + 1);
        let swum: Vec<SwimOne> = models
            .par_iter()
            .zip(&cfg.cells)
            .map(|(m, (id, _))| {
                let r = swim_one(m, cfg).map_err(|e| in_model(id, e));
                t();
                r
            })
            .collect::<Result<_>>()?;
        let m = &models[normal];
        let clamped = m
            .swimmer(Mode::Clamped { pivot: m.tip })?
            .run(
                &RunParams {
                    duration_s: cfg.clamped_s,
                    ..cfg.run
                },
                &mut |_| {},
            )
            .map_err(|e| in_model(&cfg.cells[normal].0, e))?;
        t();
        Ok((swum, clamped))
    })?;
    let (normal_axis, _) = progression_axis(&swum[normal].traj);
    let start = swum[normal].traj.poses[0];

    // 3. Predict.
    let predictions: Vec<Prediction> = timed(&mut timings, Stage::Predict, || {
        let t = tick(Stage::Predict, n);
        swum.par_iter()
            .zip(&cfg.cells)
            .map(|(s, (id, _))| {
                let p = predict_one(&s.traj, cfg).map_err(|e| in_model(id, e));
                t();
                p
            })
            .collect()
    })?;

    // 4. Population.
    let populations: Vec<Option<PopulationResult>> = if cfg.population > 0 {
        timed(&mut timings, Stage::Population, || {
            let t = tick(Stage::Population, n);
            models
                .iter()
                .zip(&swum)
                .zip(&predictions)
                .enumerate()
                .map(|(i, ((m, s), p))| {
                    let r = waveform_grid(m, &s.traj, &cfg.model.beat, cfg)
                        .and_then(|grid| {
                            population_on(grid, &s.traj, p, cfg, &cfg.noise, cfg.seed, normal_axis)
                        })
                        .map_err(|e| in_model(&cfg.cells[i].0, e));
                    t();
                    r.map(Some)
                })
                .collect()
        })?
    } else {
        vec![None; n]
    };

    // 5. Direct.
    let wanted: Vec<usize> = match cfg.direct {
        DirectScope::None => vec![],
        DirectScope::Normal => vec![normal],
        DirectScope::All => (0..n).collect(),
    };
    let mut directs: Vec<Option<DirectCheck>> = vec![None; n];
    if !wanted.is_empty() {
        let checks: Vec<(usize, DirectCheck)> = timed(&mut timings, Stage::Direct, || {
            let t = tick(Stage::Direct, wanted.len());
            wanted
                .par_iter()
                .map(|&i| {
                    let r = direct_one(&models[i], &swum[i].traj, &predictions[i], cfg)
                        .map_err(|e| in_model(&cfg.cells[i].0, e));
                    t();
                    r.map(|c| (i, c))
                })
                .collect()
        })?;
        for (i, c) in checks {
            directs[i] = Some(c);
        }
    }

    // Load response: the beat that emerges from load, per cell and viscosity.
    let load_response = match &cfg.load_response {
        Some(factors) if !factors.is_empty() => {
            let rows = timed(&mut timings, Stage::LoadResponse, || {
                progress(Progress {
                    stage: Stage::LoadResponse,
                    done: 0,
                    total: 1,
                });
                let opts = crate::scenario::LoadResponseOptions {
                    base_viscosity_pa_s: cfg.model.viscosity_pa_s,
                    ..Default::default()
                };
                let r = crate::scenario::load_response(&cfg.cells, factors, &opts);
                progress(Progress {
                    stage: Stage::LoadResponse,
                    done: 1,
                    total: 1,
                });
                r
            })?;
            Some(rows)
        }
        _ => None,
    };

    // 6. Score.
    let t0 = Clock::now();
    let inputs: Vec<score::ScoreInput> = (0..n)
        .map(|i| {
            score_input(
                &cfg.cells[i],
                &swum[i],
                &predictions[i],
                populations[i].as_ref(),
                start.position,
                normal_axis,
                cfg,
            )
        })
        .collect();
    let table1 = score::score(
        &inputs,
        normal,
        predictions[normal].duration_s,
        &cfg.thresholds,
    );
    timings.push((Stage::Score, t0.elapsed().as_secs_f64()));

    // 7. Sensitivity.
    let sensitivity = if cfg.sensitivity.scope == SensitivityScope::None {
        None
    } else {
        let base = sensitivity::Baseline {
            cfg,
            models: &models,
            swum: &swum,
            predictions: &predictions,
            populations: &populations,
            inputs: &inputs,
            table1: &table1,
            normal,
            normal_axis,
            start,
        };
        Some(timed(&mut timings, Stage::Sensitivity, || {
            sensitivity::run(&base, progress)
        })?)
    };

    let models = models
        .into_iter()
        .zip(swum)
        .zip(predictions)
        .zip(directs)
        .zip(populations)
        .zip(&cfg.cells)
        .map(
            |(((((model, s), prediction), direct), population), (id, cell))| {
                let mut warnings = model.beat.warnings().to_vec();
                if cfg.population > 0 && !matches!(cfg.model.beat, BeatConfig::SwitchPoint(_)) {
                    warnings.push(
                        "waveform variability needs the switch-point beat; the population has \
                     rotational diffusion only"
                            .into(),
                    );
                }
                ModelResult {
                    id: id.clone(),
                    name: cell.name.clone(),
                    category: Category::of_preset(id),
                    progression: progression_axis(&s.traj),
                    helix: Helix::of(&s.traj.screw),
                    model,
                    trajectory: s.traj,
                    beat: s.beat,
                    measures: s.measures,
                    casa: s.casa,
                    casa_3d: s.casa_3d,
                    prediction,
                    direct,
                    population,
                    warnings,
                }
            },
        )
        .collect();
    Ok(StudyResult {
        models,
        normal,
        clamped,
        table1,
        load_response,
        sensitivity,
        timings,
    })
}

/// What the score needs of model `cell` from its swim, prediction and population.
fn score_input(
    (id, cell): &(String, CellParams),
    s: &SwimOne,
    p: &Prediction,
    population: Option<&PopulationResult>,
    origin: DVec3,
    normal_axis: DVec3,
    cfg: &StudyConfig,
) -> score::ScoreInput {
    let screw = &s.traj.screw;
    score::ScoreInput {
        id: id.clone(),
        name: cell.name.clone(),
        category: Category::of_preset(id),
        velocity_um_s: s.measures.linear_velocity_um_s,
        axis: long_term_axis(&s.traj, p),
        helix_radius_m: screw.radius_m,
        progression_speed_m_s: screw.progression_speed_m_s,
        rotation_rate_rad_s: screw.rotation_rate_rad_s,
        cell_length_m: crate::units::um(cell.head.length_um) + cell.tail_length_m(),
        lateral_momentum_kg_m_s: s.measures.momentum_lateral_kg_m_s,
        dissipated_power_w: s.measures.dissipated_power_w,
        lighthill_efficiency: s.measures.lighthill_efficiency,
        reach: reach_of(p, population, origin, normal_axis, cfg),
    }
}

/// Prefix an error with the model it came from.
fn in_model(id: &str, e: Error) -> Error {
    match e {
        Error::InvalidParameter { field, value, why } => Error::InvalidParameter {
            field: format!("model {id}: {field}"),
            value,
            why,
        },
        Error::Numerical { method, why } => Error::Numerical {
            method,
            why: format!("model {id}: {why}"),
        },
        other => other,
    }
}

fn swim_one(m: &CellModel, cfg: &StudyConfig) -> Result<SwimOne> {
    swim_with(m, m.beat.as_ref(), cfg)
}

/// [`swim_one`] with another beat on the same body and fluid.
fn swim_with(m: &CellModel, beat: &dyn BeatModel, cfg: &StudyConfig) -> Result<SwimOne> {
    let swimmer = m.swimmer_with(beat, Mode::Free)?;
    let traj = swimmer.run(&cfg.run, &mut |_| {})?;
    let samples = sample_period(beat, 128)?;
    let beat = beat_measures(&samples)?;
    let measures = swim_measures(
        &traj,
        &MeasureInputs {
            beat,
            mass_kg: m.mass_kg,
            swimming_frame_amplitude_m: swimming_frame_amplitude_m(&swimmer, &traj),
        },
    );
    let pos: Vec<DVec3> = traj.poses.iter().map(|p| p.position).collect();
    let casa = measure_continuous(&traj.t, &pos, &cfg.casa, View::Xy)?;
    let casa_3d = measure_continuous(&traj.t, &pos, &cfg.casa, View::ThreeD)?;
    Ok(SwimOne {
        traj,
        beat,
        measures,
        casa,
        casa_3d,
    })
}

struct SwimOne {
    traj: Trajectory,
    beat: BeatMeasures,
    measures: SwimMeasures,
    casa: CasaOutcome,
    casa_3d: CasaOutcome,
}

/// Sample spacing in whole periods.
fn sample_periods(cfg: &StudyConfig, period: f64) -> u64 {
    whole_periods(cfg.sample_interval_s, period)
}

fn predict_one(traj: &Trajectory, cfg: &StudyConfig) -> Result<Prediction> {
    let period = traj.period_s;
    let periods = whole_periods(cfg.prediction_s, period);
    let every = sample_periods(cfg, period);
    let start = traj.poses[0];
    let pos: Vec<DVec3> = traj.poses.iter().map(|p| p.position).collect();
    let poly = PolyFit::fit(&traj.t, &pos, cfg.poly_degree)?;
    let mut ks: Vec<u64> = (0..=periods / every).map(|k| k * every).collect();
    if *ks.last().unwrap_or(&0) != periods {
        ks.push(periods);
    }
    let t_s: Vec<f64> = ks.iter().map(|&k| k as f64 * period).collect();
    let screw_m = ks
        .iter()
        .map(|&k| traj.screw.pose_after(&start, k as f64).position.to_array())
        .collect();
    let poly_m = t_s.iter().map(|&t| poly.eval(t).to_array()).collect();
    Ok(Prediction {
        periods,
        duration_s: periods as f64 * period,
        t_s,
        screw_m,
        poly_m,
        poly,
        screw_end: traj.screw.pose_after(&start, periods as f64),
    })
}

/// Long-term progression direction: the screw axis when the cell turns at least once about it
/// within the prediction window, else the chord of the predicted path.
fn long_term_axis(traj: &Trajectory, p: &Prediction) -> DVec3 {
    let s = &traj.screw;
    if s.angle_per_period_rad.abs() * p.periods as f64 >= 2.0 * std::f64::consts::PI {
        return s.axis();
    }
    let a = DVec3::from_array(p.screw_m[0]);
    let b = DVec3::from_array(*p.screw_m.last().unwrap_or(&p.screw_m[0]));
    if (b - a).length() > 0.0 {
        (b - a).normalize()
    } else {
        s.axis()
    }
}

fn direct_one(
    m: &CellModel,
    traj: &Trajectory,
    p: &Prediction,
    cfg: &StudyConfig,
) -> Result<DirectCheck> {
    let t0 = Clock::now();
    let period = traj.period_s;
    let swimmer = m.swimmer(Mode::Free)?;
    let start = traj.poses[0];
    let periods = match cfg.direct_horizon_s {
        Some(h) => whole_periods(h, period).min(p.periods),
        None => p.periods,
    };
    let duration_s = periods as f64 * period;
    // Samples every whole period over a short check, every `sample_interval_s` otherwise.
    let every = sample_periods(cfg, period).min(periods.div_ceil(50).max(1));
    let opts = DirectOptions {
        sample_interval_s: every as f64 * period,
        ..cfg.direct_options
    };
    let d: DirectPath = direct_simulation(&swimmer, &start, duration_s, &opts, &mut |_| {})?;
    let mut screw_error_m = Vec::with_capacity(d.t_s.len());
    let mut poly_error_m = Vec::with_capacity(d.t_s.len());
    for (t, pose) in d.t_s.iter().zip(&d.poses) {
        let k = (t / period).round();
        let exact = traj.screw.pose_after(&start, k);
        screw_error_m.push((exact.position - pose.position).length());
        poly_error_m.push((p.poly.eval(*t) - pose.position).length());
    }
    let end = d.poses.last().copied().unwrap_or(start);
    let travelled = (end.position - start.position)
        .length()
        .max(f64::MIN_POSITIVE);
    let exact_end = traj.screw.pose_after(&start, periods as f64);
    let screw_end_relative = (exact_end.position - end.position).length() / travelled;
    let screw_end_angle_rad = quat_angle(exact_end.orientation, end.orientation);
    Ok(DirectCheck {
        direct_m: d.poses.iter().map(|q| q.position.to_array()).collect(),
        t_s: d.t_s,
        screw_error_m,
        poly_error_m,
        screw_end_relative,
        screw_end_angle_rad,
        duration_s,
        steps: d.steps,
        evaluations: d.evaluations,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// Angle of the rotation taking `a` to `b` (rad).
fn quat_angle(a: DQuat, b: DQuat) -> f64 {
    2.0 * a.normalize().dot(b.normalize()).abs().min(1.0).acos()
}

/// Amplitude-factor and asymmetry-offset nodes of the waveform grid: 0, ±1.5σ, ±3σ of the
/// combined cell-to-cell and beat-to-beat spread (one node when there is none).
fn grid_nodes(cell_sd: f64, beat_sd: f64, centre: f64, lowest: f64) -> Vec<f64> {
    let sd = cell_sd.hypot(beat_sd);
    if sd == 0.0 {
        return vec![centre];
    }
    let mut v: Vec<f64> = [-3.0, -1.5, 0.0, 1.5, 3.0]
        .iter()
        .map(|k| (centre + k * sd).max(lowest))
        .collect();
    v.dedup();
    v
}

/// The per-period displacements of `m` on the waveform grid of the population noise, with the
/// beat `beat` (the switch-point model; any other beat gives the one-node grid of `traj`: the
/// population then has rotational diffusion only).
fn waveform_grid(
    m: &CellModel,
    traj: &Trajectory,
    beat: &BeatConfig,
    cfg: &StudyConfig,
) -> Result<WaveformGrid> {
    let period = traj.period_s;
    let noise = cfg.noise;
    match beat {
        BeatConfig::SwitchPoint(base) if !noise.is_zero() => {
            let amps = grid_nodes(noise.amplitude_cv_cell, noise.amplitude_cv_beat, 1.0, 0.2);
            // The asymmetry offset is added to reverse_to_principal, which must stay ≥ 0.
            let asym = grid_nodes(
                noise.asymmetry_sd_cell,
                noise.asymmetry_sd_beat,
                0.0,
                -base.reverse_to_principal,
            );
            let run = RunParams {
                duration_s: period,
                ..cfg.run
            };
            let per_period = |a: f64, b: f64| -> Result<(Pose, f64)> {
                // The switch-point curvature is the dynein sliding moment over EI, linear in
                // the motor force: the force factor is the amplitude factor.
                let mut q = base.clone();
                q.force_per_doublet_pn *= a;
                q.reverse_to_principal += b;
                let beat: Box<dyn BeatModel> =
                    m.beat_with(&BeatConfig::SwitchPoint(q), cfg.model.viscosity_pa_s)?;
                let t = m
                    .swimmer_with(beat.as_ref(), Mode::Free)?
                    .run(&run, &mut |_| {})?;
                Ok((t.per_period, t.period_s))
            };
            WaveformGrid::tabulate(&amps, &asym, &per_period)
        }
        _ => Ok(WaveformGrid::single(traj.per_period, period)),
    }
}

/// The population of one model on `grid` with `noise` and `seed`.
fn population_on(
    grid: WaveformGrid,
    traj: &Trajectory,
    p: &Prediction,
    cfg: &StudyConfig,
    noise: &NoiseModel,
    seed: u64,
    normal_axis: DVec3,
) -> Result<PopulationResult> {
    let params = population_params(traj, p, cfg, noise, seed);
    let paths = simulate_population(&grid, &params)?;
    let origin = params.start.position;
    let progress_m: Vec<f64> = paths
        .iter()
        .map(|c| {
            let end = c.positions_m.last().copied().unwrap_or(origin.to_array());
            (DVec3::from_array(end) - origin).dot(normal_axis)
        })
        .collect();
    let first_passage_s = first_passages(&paths, origin, normal_axis, cfg);
    let q = |x: f64| score::quantile(&progress_m, x).unwrap_or(f64::NAN);
    let mean = progress_m.iter().sum::<f64>() / progress_m.len().max(1) as f64;
    let var = progress_m.iter().map(|x| (x - mean).powi(2)).sum::<f64>()
        / (progress_m.len().max(2) - 1) as f64;
    Ok(PopulationResult {
        cells: paths.len(),
        progress_quantiles_m: [q(0.05), q(0.25), q(0.5), q(0.75), q(0.95)],
        progress_mean_sd_m: [mean, var.sqrt()],
        grid: [grid.amplitudes.len(), grid.asymmetries.len()],
        progress_m,
        first_passage_s,
        paths,
        waveform_grid: grid,
    })
}

/// The reach of a population of one model on `grid` with `noise` and `seed`, each cell
/// composed only until it arrives (the same first passages as the full run).
fn reach_on(
    grid: &WaveformGrid,
    traj: &Trajectory,
    p: &Prediction,
    cfg: &StudyConfig,
    noise: &NoiseModel,
    seed: u64,
    normal_axis: DVec3,
) -> Result<Reach> {
    let params = population_params(traj, p, cfg, noise, seed);
    let origin = params.start.position;
    let paths = crate::predict::simulate_population_until(
        grid,
        &params,
        &crate::predict::StopAt {
            origin,
            axis: normal_axis,
            distance_m: cfg.target_distance_m,
        },
    )?;
    let first_passage_s = first_passages(&paths, origin, normal_axis, cfg);
    Ok(reach_from(p, &first_passage_s, origin, normal_axis, cfg))
}

/// The population of one model: `cfg.population` cells from the run's first pose over the
/// prediction window, sampled every `sample_periods` periods.
fn population_params(
    traj: &Trajectory,
    p: &Prediction,
    cfg: &StudyConfig,
    noise: &NoiseModel,
    seed: u64,
) -> PopulationParams {
    let period = traj.period_s;
    PopulationParams {
        cells: cfg.population,
        seed,
        // Common random numbers: cell i of every model gets the same noise stream, so the
        // models are compared on the same N realisations (a paired comparison: differences
        // between models are the models', not the draws').
        model_index: 0,
        duration_s: p.duration_s,
        sample_interval_s: sample_periods(cfg, period) as f64 * period,
        noise: *noise,
        start: traj.poses[0],
    }
}

/// Each cell's first passage of the target distance along `axis` from `origin` (s), if any.
fn first_passages(
    paths: &[crate::predict::CellPath],
    origin: DVec3,
    axis: DVec3,
    cfg: &StudyConfig,
) -> Vec<Option<f64>> {
    paths
        .iter()
        .map(|c| {
            score::first_passage_s(&c.t_s, &c.positions_m, origin, axis, cfg.target_distance_m)
        })
        .collect()
}

fn reach_of(
    p: &Prediction,
    pop: Option<&PopulationResult>,
    origin: DVec3,
    axis: DVec3,
    cfg: &StudyConfig,
) -> Reach {
    match pop {
        Some(pop) if pop.cells > 0 => reach_from(p, &pop.first_passage_s, origin, axis, cfg),
        _ => {
            let det =
                score::first_passage_s(&p.t_s, &p.screw_m, origin, axis, cfg.target_distance_m);
            Reach {
                fraction: if det.is_some() { 1.0 } else { 0.0 },
                fraction_ci95: [0.0, 1.0],
                median_time_s: det,
                time_iqr_s: None,
                deterministic_time_s: det,
                deterministic_progress_m: (p.screw_end.position - origin).dot(axis),
                cells: 0,
            }
        }
    }
}

/// The reach of a population from its cells' first-passage times.
fn reach_from(
    p: &Prediction,
    first_passage_s: &[Option<f64>],
    origin: DVec3,
    axis: DVec3,
    cfg: &StudyConfig,
) -> Reach {
    let det = score::first_passage_s(&p.t_s, &p.screw_m, origin, axis, cfg.target_distance_m);
    let det_progress = (p.screw_end.position - origin).dot(axis);
    let cells = first_passage_s.len();
    // Cells that do not arrive within the window arrive after it: +∞ in the quantiles.
    let times: Vec<f64> = first_passage_s
        .iter()
        .map(|t| t.unwrap_or(f64::INFINITY))
        .collect();
    let arrived = times.iter().filter(|t| t.is_finite()).count();
    let finite = |q: f64| score::quantile(&times, q).filter(|t| t.is_finite());
    let iqr = match (finite(0.25), finite(0.75)) {
        (Some(a), Some(b)) => Some([a, b]),
        _ => None,
    };
    Reach {
        fraction: arrived as f64 / cells.max(1) as f64,
        fraction_ci95: score::wilson_interval(arrived, cells),
        median_time_s: finite(0.5),
        time_iqr_s: iqr,
        deterministic_time_s: det,
        deterministic_progress_m: det_progress,
        cells,
    }
}
