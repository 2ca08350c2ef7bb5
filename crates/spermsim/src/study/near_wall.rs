//! The study near a surface: the 15 models started a few micrometres above a no-slip wall (or
//! in a channel), how each one moves along it, whether it stays at the surface or leaves, and
//! where it is after 15 minutes.
//!
//! **Why a different pipeline.** In unbounded fluid a periodic beat repeats one rigid
//! displacement per period and the 15-minute path is a screw composition. Near a wall the
//! displacement depends on the height and attitude, so there is no screw: every model is
//! (1) swum directly for a short window with the error-controlled nonlocal driver
//! ([`crate::swim::bounded`]: regularised Stokeslets and Blakelets, contact repulsion,
//! no-crossing checks), which gives the microscope's view and CASA of the projected path;
//! (2) predicted for 15 minutes by its **period map** ([`crate::swim::period_map`]): the
//! one-period displacement as a function of (height, pitch, roll), tabulated on demand by
//! one-period direct runs and iterated; (3) the map is *checked against the direct window* for
//! every model — the same start, period by period — and that mismatch is the tolerance the
//! 15-minute distances are ranked with.
//!
//! The hydrodynamics are the nonlocal cell with the coarse head (42 force points, converged
//! for swimming to 1e-5 in speed: docs/boundaries.md), the flagellum discretised as in
//! free space.
//!
//! The library does no I/O: the command line writes the tables, figures and report.

use super::model::ModelOptions;
use crate::analysis::casa::{measure_continuous, CasaOptions, CasaOutcome, View};
use crate::error::{Error, Result};
use crate::hydro::Boundary;
use crate::scenario::BeatConfig;
use crate::scenario::HydroMethod;
use crate::scenario::Scenario;
use crate::swim::bounded::{simulate, BoundarySummary, BoundedOptions};
use crate::swim::period_map::{wrap, LazyMapCost, LazyPeriodMap, MapGrid, StepSource, WallState};
use crate::swim::{Mode, Pose};
use crate::CellParams;
use glam::{DQuat, DVec3};
use rayon::prelude::*;
use serde::Serialize;
use std::f64::consts::TAU;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant as Clock;

/// The surface the cells swim near: the study's choice among the fluid's boundaries (its lower
/// wall always at z = 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Surface {
    /// One plane wall z = 0.
    Wall,
    /// Two walls, z = 0 and z = depth.
    Channel {
        /// Depth (m).
        depth_m: f64,
    },
}

impl Surface {
    /// The fluid's boundary (SI, as a run config's `[boundary]` gives it): the one type every
    /// scenario is built with, and checked by.
    pub fn boundary(self) -> Boundary {
        match self {
            Surface::Wall => Boundary::Wall { z_m: 0.0 },
            Surface::Channel { depth_m } => Boundary::Channel { z_m: 0.0, depth_m },
        }
    }
}

/// Everything the near-wall study needs; [`NearWallConfig::default`] is the 15 presets 10 µm
/// above one wall.
#[derive(Debug, Clone)]
pub struct NearWallConfig {
    /// The cells: (id, parameters). Default: the 15 presets A–O.
    pub cells: Vec<(String, CellParams)>,
    /// Viscosity (Pa·s).
    pub viscosity_pa_s: f64,
    /// The beat.
    pub beat: BeatConfig,
    /// The surface.
    pub surface: Surface,
    /// Height of the head centroid above the (lower) wall at the start (m); the head axis
    /// parallel to the wall, the head's flat side facing it.
    pub start_height_m: f64,
    /// The directly simulated window (s, rounded to whole periods per model).
    pub direct_s: f64,
    /// The prediction (s, rounded to whole periods per model).
    pub prediction_s: f64,
    /// Interval of the kept predicted states (s, rounded to whole periods).
    pub sample_interval_s: f64,
    /// Force points of the head surface.
    pub force_points: usize,
    /// Local error tolerance of the direct driver, window and map nodes alike (m).
    pub tolerance_m: f64,
    /// Heights of the map's grid (m); `None`: [`default_heights`].
    pub heights_m: Option<Vec<f64>>,
    /// Pitches of the map's grid (rad).
    pub pitches_rad: Vec<f64>,
    /// Rolls of the map's grid, evenly spaced over one turn.
    pub rolls: usize,
    /// Periods per model the map may hand to the direct driver where its table cannot
    /// answer, before the model's prediction stops with an error.
    pub max_direct_periods: usize,
    /// Distance from the start, in the plane of the wall, the ranking asks the cell to reach (m).
    pub target_distance_m: f64,
    /// CASA of the projected direct path.
    pub casa: CasaOptions,
    /// "Near the wall" (m).
    pub near_wall_m: f64,
}

impl Default for NearWallConfig {
    fn default() -> Self {
        NearWallConfig {
            cells: crate::morphology::presets()
                .into_iter()
                .map(|p| (p.id.to_string(), p.cell))
                .collect(),
            viscosity_pa_s: crate::units::SALINE_VISCOSITY_PA_S,
            beat: BeatConfig::default(),
            surface: Surface::Wall,
            start_height_m: 10e-6,
            direct_s: 1.0,
            prediction_s: 900.0,
            sample_interval_s: 1.0,
            force_points: 42,
            tolerance_m: 2e-9,
            heights_m: None,
            pitches_rad: [
                -30.0, -20.0, -14.0, -10.0, -8.0, -6.0, -4.0, -2.0, 0.0, 2.0, 4.0, 6.0, 8.0, 10.0,
                14.0, 20.0, 30.0_f64,
            ]
            .iter()
            .map(|d| d.to_radians())
            .collect(),
            rolls: 8,
            max_direct_periods: 400,
            target_distance_m: 500e-6,
            casa: CasaOptions::default(),
            near_wall_m: 5e-6,
        }
    }
}

/// Heights above one wall the map is tabulated at (m): fine near the wall, where the
/// increments change fastest, coarser up to 200 µm; above it the free-space displacement is
/// composed. The top is that high because the wall keeps turning a climbing cell long after
/// it stops changing its speed: with the top at 30 µm the map of preset B climbed 17 % faster
/// between 10 and 20 s than the direct run (docs/boundaries.md). In a channel of depth D the
/// same spacing from both walls, up to the mid-plane.
pub fn default_heights(surface: Surface) -> Vec<f64> {
    let one = [
        1.5, 2.0, 3.0, 4.0, 5.5, 7.5, 10.0, 13.0, 17.0, 22.0, 30.0, 40.0, 55.0, 75.0, 100.0, 140.0,
        200.0,
    ];
    match surface {
        Surface::Wall => one.iter().map(|h| h * 1e-6).collect(),
        Surface::Channel { depth_m } => {
            let d = depth_m * 1e6;
            let mut h: Vec<f64> = one.iter().copied().filter(|h| *h < 0.5 * d - 0.5).collect();
            let upper: Vec<f64> = h.iter().rev().map(|h| d - h).collect();
            h.push(0.5 * d);
            h.extend(upper);
            h.into_iter().map(|h| h * 1e-6).collect()
        }
    }
}

impl NearWallConfig {
    /// Check the fields; errors name the option.
    pub fn validate(&self) -> Result<()> {
        if self.cells.is_empty() {
            return Err(Error::param(
                "cells",
                0,
                "the study needs at least one cell",
            ));
        }
        crate::scenario::Fluid::new(self.viscosity_pa_s)?;
        for (name, v) in [
            ("start_height_um", self.start_height_m * 1e6),
            ("direct_s", self.direct_s),
            ("prediction_s", self.prediction_s),
            ("sample_interval_s", self.sample_interval_s),
            ("tolerance_m", self.tolerance_m),
            ("target_um", self.target_distance_m * 1e6),
            ("near_wall_um", self.near_wall_m * 1e6),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::param(name, v, "must be positive"));
            }
        }
        // The boundary's own check, with its one limit; the study's option is `depth_um`.
        self.surface.boundary().validate().map_err(|e| match e {
            Error::InvalidParameter { field, value, why } => Error::InvalidParameter {
                field: field.trim_start_matches("boundary.").to_string(),
                value,
                why,
            },
            other => other,
        })?;
        if let Surface::Channel { depth_m } = self.surface {
            if self.start_height_m >= depth_m {
                return Err(Error::param(
                    "start_height_um",
                    self.start_height_m * 1e6,
                    format!("must lie inside the {:.1} µm deep channel", depth_m * 1e6),
                ));
            }
        }
        if self.force_points < 42 {
            return Err(Error::param(
                "force_points",
                self.force_points,
                "at least 42",
            ));
        }
        if self.rolls < 3 {
            return Err(Error::param("rolls", self.rolls, "at least 3"));
        }
        self.grid().validate()
    }

    /// The map's grid.
    pub fn grid(&self) -> MapGrid {
        let n = self.rolls.max(1);
        MapGrid {
            heights_m: self
                .heights_m
                .clone()
                .unwrap_or_else(|| default_heights(self.surface)),
            pitches_rad: self.pitches_rad.clone(),
            rolls_rad: (0..n).map(|k| TAU * k as f64 / n as f64).collect(),
            roll_periodic: true,
        }
    }

    /// Distance of a head centroid at `height_m` from the nearest wall (m).
    pub fn wall_distance(&self, height_m: f64) -> f64 {
        match self.surface {
            Surface::Wall => height_m,
            Surface::Channel { depth_m } => height_m.min(depth_m - height_m),
        }
    }
}

/// The period map against the direct window, period by period from the same start.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MapCheck {
    /// Periods compared.
    pub periods: usize,
    /// Largest height difference (m).
    pub height_m: f64,
    /// Largest distance between the positions in the plane of the wall (m).
    pub position_m: f64,
    /// Largest difference of yaw, pitch or roll (rad).
    pub angle_rad: f64,
    /// In-plane distance the direct window covered, period end to period end (m).
    pub path_m: f64,
    /// `position_m / path_m`: the relative tolerance the 15-minute distances carry.
    pub relative: f64,
}

/// How a cell ends up relative to the surface (thresholds in [`classify`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Accumulation {
    /// At least half of the last third of the window within `near_wall_m` of a wall.
    AtSurface,
    /// Farther than 60 µm from every wall at the end (one wall only).
    Escaped,
    /// Neither: in the fluid near the surface but not at it.
    Nearby,
}

/// How the path seen from above turns (the beat-averaged path: one point per period).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Turning {
    /// Turned at least one full circle about the wall normal in the window.
    Circles,
    /// Turned 30° to 360°.
    Curves,
    /// Turned less than 30°.
    Straight,
}

/// The 15-minute prediction of one model.
#[derive(Debug, Clone, Serialize)]
pub struct NearWallPrediction {
    /// Time the prediction reached (s): the window, unless it stopped with `failure`.
    pub until_s: f64,
    /// Why it stopped early.
    pub failure: Option<String>,
    /// Kept states (every `sample_interval_s`): t (s), x, y of the swimming axis (m), height
    /// of the head centroid (m), pitch of the swimming axis (rad), its yaw (rad).
    pub samples: Vec<[f64; 6]>,
    /// Time-averaged height of the head centroid (m), at the period starts.
    pub mean_height_m: f64,
    /// Final height (m).
    pub final_height_m: f64,
    /// Fraction of the periods started within `near_wall_m` of a wall.
    pub fraction_near_wall: f64,
    /// The same over the last third of the window.
    pub fraction_near_wall_late: f64,
    /// In-plane distance of the end from the start (m).
    pub distance_m: f64,
    /// In-plane length of the beat-averaged path (m).
    pub path_m: f64,
    /// Total turn about the wall normal (rad, signed: + anticlockwise seen from above).
    pub turn_rad: f64,
    /// Radius of the beat-averaged path's curvature (m): mean step / mean turn per period;
    /// infinite for no turn.
    pub radius_m: f64,
    /// First time the in-plane distance from the start reached the target (s).
    pub reach_s: Option<f64>,
    /// Where the cell ends up relative to the surface.
    pub accumulation: Accumulation,
    /// How its path turns.
    pub turning: Turning,
    /// Periods from the table, above it (free space) and simulated directly.
    pub periods_table: usize,
    /// Periods above the table.
    pub periods_free_space: usize,
    /// Periods simulated directly.
    pub periods_direct: usize,
    /// What the table cost.
    pub cost: LazyMapCost,
}

/// One model near the surface.
#[derive(Debug, Clone, Serialize)]
pub struct NearWallModel {
    /// Id (A–O).
    pub id: String,
    /// Name.
    pub name: String,
    /// Beat period (s).
    pub period_s: f64,
    /// The direct window: sample times (s).
    pub t: Vec<f64>,
    /// Its head-centroid positions (m, lab).
    pub positions: Vec<DVec3>,
    /// Its heights (m).
    pub height_m: Vec<f64>,
    /// Its pitches (degrees).
    pub pitch_deg: Vec<f64>,
    /// Its near-wall summary.
    pub direct: BoundarySummary,
    /// Accepted and rejected steps and mobility solves of the window.
    pub direct_steps: (usize, usize, usize),
    /// CASA of the projected window, as a chamber records it.
    pub casa: CasaOutcome,
    /// The map against the window.
    pub check: MapCheck,
    /// The prediction.
    pub prediction: NearWallPrediction,
    /// Progression speed of the same cell by the same nonlocal method far from the walls (m/s):
    /// one period 1 mm above a single wall — free space — or on a channel's mid-plane (the
    /// period map's base displacement). The wall's effect is the window's speed against it.
    pub baseline_speed_m_s: f64,
    /// Wall time of this model (s).
    pub seconds: f64,
}

/// A row of the near-wall Table 1 analog.
#[derive(Debug, Clone, Serialize)]
pub struct NearWallRow {
    /// Id.
    pub id: String,
    /// Best and worst rank the tolerances allow (equal where resolved).
    pub rank: (usize, usize),
    /// 15-minute in-plane distance from the start (m) and its tolerance (m).
    pub distance_m: (f64, f64),
}

/// The whole near-wall study.
#[derive(Debug, Clone, Serialize)]
pub struct NearWallResult {
    /// The surface.
    pub surface: Surface,
    /// Start height (m).
    pub start_height_m: f64,
    /// The models, in the config's order.
    pub models: Vec<NearWallModel>,
    /// Table 1 analog, best first.
    pub table1: Vec<NearWallRow>,
    /// Wall time (s).
    pub seconds: f64,
}

/// The ranking rule near a surface, as the report states it.
pub const RANKING_RULE: &str = "ranked by the in-plane distance from the start after the prediction window (farther first); two models are ordered only where their distances differ by more than the sum of their tolerances (each the map's relative mismatch with the direct window, at least 1 %, times the model's path length), otherwise they share a rank range";

/// Smallest relative tolerance a 15-minute distance carries.
pub const MIN_RELATIVE_TOLERANCE: f64 = 0.01;

/// Run the near-wall study; `progress(done, total)` counts finished models.
pub fn run_near_wall(
    cfg: &NearWallConfig,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<NearWallResult> {
    cfg.validate()?;
    let t0 = Clock::now();
    let done = AtomicUsize::new(0);
    let total = cfg.cells.len();
    progress(0, total);
    // Every model is assembled (and its start checked against the walls) before any swims,
    // so a start through a wall costs nothing.
    let scenarios = cfg
        .cells
        .par_iter()
        .map(|(id, cell)| build(cell, cfg).map_err(|e| in_model(id, e)))
        .collect::<Result<Vec<_>>>()?;
    let models = cfg
        .cells
        .par_iter()
        .zip(&scenarios)
        .map(|((id, cell), sc)| {
            let m = one_model(id, cell, sc, cfg).map_err(|e| in_model(id, e))?;
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            Ok(m)
        })
        .collect::<Result<Vec<_>>>()?;
    let table1 = rank(&models);
    Ok(NearWallResult {
        surface: cfg.surface,
        start_height_m: cfg.start_height_m,
        models,
        table1,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

fn in_model(id: &str, e: Error) -> Error {
    match e {
        Error::InvalidParameter { field, value, why } => Error::InvalidParameter {
            field: if field == "run.initial_position_um" {
                "start_height_um".into()
            } else {
                format!("model {id}: {field}")
            },
            value,
            why: format!("model {id}: {why}"),
        },
        Error::Numerical { method, why } => Error::Numerical {
            method,
            why: format!("model {id}: {why}"),
        },
        other => other,
    }
}

/// The nonlocal model of `cell` at the study's start above the surface.
fn build(cell: &CellParams, cfg: &NearWallConfig) -> Result<Scenario> {
    let opts = ModelOptions {
        hydro: HydroMethod::Stokeslet,
        viscosity_pa_s: cfg.viscosity_pa_s,
        beat: cfg.beat.clone(),
        ..ModelOptions::default()
    };
    let mut spec = opts.spec(cell);
    spec.hydro.force_points = Some(cfg.force_points);
    spec.boundary = cfg.surface.boundary();
    spec.run.initial_position_um = [0.0, 0.0, cfg.start_height_m * 1e6];
    Scenario::build(&spec)
}

fn one_model(
    id: &str,
    cell: &CellParams,
    sc: &Scenario,
    cfg: &NearWallConfig,
) -> Result<NearWallModel> {
    let t0 = Clock::now();
    let swimmer = sc.swimmer(Mode::Free)?;
    let body = sc
        .contact_body
        .as_ref()
        .ok_or_else(|| Error::Unsupported("a cell near walls needs its contact body".into()))?;
    let period = sc
        .beat
        .period()
        .ok_or_else(|| Error::Unsupported("near walls the beat must be periodic".into()))?;
    let start = Pose {
        position: sc.initial_position,
        orientation: DQuat::IDENTITY,
    };
    let bounded = BoundedOptions {
        tolerance_m: cfg.tolerance_m,
        near_wall_m: cfg.near_wall_m,
        ..BoundedOptions::default()
    };

    // (1) The direct window.
    let n_direct = ((cfg.direct_s / period).round() as usize).max(1);
    let spp = bounded.samples_per_period;
    let run = simulate(
        &swimmer,
        body,
        &start,
        &BoundedOptions {
            duration_s: n_direct as f64 * period,
            ..bounded
        },
        &mut |_| {},
    )?;
    let positions: Vec<DVec3> = run.poses.iter().map(|p| p.position).collect();
    let casa = measure_continuous(&run.t, &positions, &cfg.casa, View::Xy)?;

    // (2) The period map, (3) checked against the window.
    let map = LazyPeriodMap::new(&swimmer, body, cfg.grid(), &bounded, cfg.max_direct_periods)?;
    let s0 = map.state_of(&start);
    let prediction = predict(&map, &s0, cfg);
    let direct_states: Vec<WallState> = run.poses.iter().map(|p| map.state_of(p)).collect();
    let check = check_map(&prediction.1, &direct_states, spp, n_direct);
    let mut prediction = prediction.0;
    prediction.cost = map.cost();
    Ok(NearWallModel {
        id: id.to_string(),
        name: cell.name.clone(),
        period_s: period,
        t: run.t.clone(),
        positions,
        height_m: run.height_m.clone(),
        pitch_deg: run.pitch_deg.clone(),
        direct: run.summary,
        direct_steps: (run.steps, run.rejected, run.evaluations),
        casa,
        check,
        prediction,
        baseline_speed_m_s: map.base_screw().progression_speed_m_s,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// Compare the map's first states with the direct window's period ends.
fn check_map(
    map_states: &[WallState],
    direct: &[WallState],
    spp: usize,
    periods: usize,
) -> MapCheck {
    let mut c = MapCheck {
        periods: 0,
        height_m: 0.0,
        position_m: 0.0,
        angle_rad: 0.0,
        path_m: 0.0,
        relative: f64::NAN,
    };
    let mut prev: Option<WallState> = None;
    for (k, m) in map_states.iter().enumerate().take(periods + 1) {
        let Some(&d) = direct.get(spp * k) else {
            break;
        };
        c.periods = k;
        c.height_m = c.height_m.max((d.height_m - m.height_m).abs());
        c.position_m = c.position_m.max((d.x_m - m.x_m).hypot(d.y_m - m.y_m));
        c.angle_rad = c.angle_rad.max(
            wrap(d.yaw_rad - m.yaw_rad)
                .abs()
                .max((d.pitch_rad - m.pitch_rad).abs())
                .max(wrap(d.roll_rad - m.roll_rad).abs()),
        );
        if let Some(q) = prev {
            c.path_m += (d.x_m - q.x_m).hypot(d.y_m - q.y_m);
        }
        prev = Some(d);
    }
    c.relative = if c.path_m > 0.0 {
        c.position_m / c.path_m
    } else {
        f64::NAN
    };
    c
}

/// Iterate the map over the prediction window: the summary, and the first states (for the
/// check against the direct window).
fn predict(
    map: &LazyPeriodMap<'_>,
    s0: &WallState,
    cfg: &NearWallConfig,
) -> (NearWallPrediction, Vec<WallState>) {
    let period = map.period_s();
    let periods = ((cfg.prediction_s / period).round() as usize).max(1);
    let keep_every = ((cfg.sample_interval_s / period).round() as usize).max(1);
    let keep_first = ((cfg.direct_s / period).round() as usize).max(1) + 1;
    let late_from = periods - periods / 3;
    // The map's height is its swimming axis'; what is kept and classified is the head
    // centroid's, as the direct window reports it.
    let head = |s: &WallState| map.pose_of(s).position.z;
    let row = |t: f64, s: &WallState| [t, s.x_m, s.y_m, head(s), s.pitch_rad, s.yaw_rad];
    let mut first = vec![*s0];
    let mut samples = vec![row(0.0, s0)];
    let mut s = *s0;
    let (mut sum_h, mut near, mut near_late, mut path, mut turn) = (0.0, 0usize, 0usize, 0.0, 0.0);
    let (mut n_table, mut n_free, mut n_direct) = (0usize, 0usize, 0usize);
    let mut reach_s = None;
    let mut failure = None;
    let mut done = 0usize;
    for k in 0..periods {
        let h = head(&s);
        sum_h += h;
        if cfg.wall_distance(h) < cfg.near_wall_m {
            near += 1;
            if k >= late_from {
                near_late += 1;
            }
        }
        let (next, source) = match map.step(&s) {
            Ok(x) => x,
            Err(e) => {
                failure = Some(e.to_string());
                break;
            }
        };
        match source {
            StepSource::Table => n_table += 1,
            StepSource::FreeSpace => n_free += 1,
            StepSource::Direct => n_direct += 1,
        }
        if !(next.x_m.is_finite() && next.height_m.is_finite()) {
            failure = Some(format!("non-finite state after {} periods", k + 1));
            break;
        }
        path += (next.x_m - s.x_m).hypot(next.y_m - s.y_m);
        turn += wrap(next.yaw_rad - s.yaw_rad);
        s = next;
        done = k + 1;
        let t = done as f64 * period;
        if first.len() < keep_first {
            first.push(s);
        }
        if done % keep_every == 0 || done == periods {
            samples.push(row(t, &s));
        }
        if reach_s.is_none() && (s.x_m - s0.x_m).hypot(s.y_m - s0.y_m) >= cfg.target_distance_m {
            reach_s = Some(t);
        }
    }
    let n = done.max(1) as f64;
    let late = (done.saturating_sub(late_from)).max(1) as f64;
    let turned = turn.abs();
    let radius = if turned > 0.0 {
        path / turned
    } else {
        f64::INFINITY
    };
    let final_h = head(&s);
    let accumulation = classify(
        near_late as f64 / late,
        cfg.surface,
        final_h,
        BoundedOptions::default().escape_m,
    );
    let turning = if turned >= TAU {
        Turning::Circles
    } else if turned >= 30f64.to_radians() {
        Turning::Curves
    } else {
        Turning::Straight
    };
    (
        NearWallPrediction {
            until_s: done as f64 * period,
            failure,
            samples,
            mean_height_m: sum_h / n,
            final_height_m: final_h,
            fraction_near_wall: near as f64 / n,
            fraction_near_wall_late: near_late as f64 / late,
            distance_m: (s.x_m - s0.x_m).hypot(s.y_m - s0.y_m),
            path_m: path,
            turn_rad: turn,
            radius_m: radius,
            reach_s,
            accumulation,
            turning,
            periods_table: n_table,
            periods_free_space: n_free,
            periods_direct: n_direct,
            cost: LazyMapCost::default(),
        },
        first,
    )
}

/// At the surface when at least half of the last third of the window was spent within the
/// near-wall distance; escaped when the cell ends more than `escape_m` above one wall;
/// otherwise nearby.
pub fn classify(
    late_fraction_near: f64,
    surface: Surface,
    final_height_m: f64,
    escape_m: f64,
) -> Accumulation {
    if late_fraction_near >= 0.5 {
        Accumulation::AtSurface
    } else if surface == Surface::Wall && final_height_m > escape_m {
        Accumulation::Escaped
    } else {
        Accumulation::Nearby
    }
}

/// Tolerance of a model's 15-minute distance (m).
pub fn distance_tolerance(m: &NearWallModel) -> f64 {
    let rel = if m.check.relative.is_finite() {
        m.check.relative.max(MIN_RELATIVE_TOLERANCE)
    } else {
        MIN_RELATIVE_TOLERANCE
    };
    rel * m.prediction.path_m
}

/// One model as the ranking sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct Ranked {
    /// Id.
    pub id: String,
    /// Whether its prediction reached the end of the window.
    pub complete: bool,
    /// Its distance from the start (m).
    pub distance_m: f64,
    /// The distance's tolerance (m).
    pub tolerance_m: f64,
}

fn rank(models: &[NearWallModel]) -> Vec<NearWallRow> {
    let items: Vec<Ranked> = models
        .iter()
        .map(|m| Ranked {
            id: m.id.clone(),
            complete: m.prediction.failure.is_none(),
            distance_m: m.prediction.distance_m,
            tolerance_m: distance_tolerance(m),
        })
        .collect();
    rank_rows(&items)
}

/// The Table 1 analog near a surface ([`RANKING_RULE`]), best first. A model whose
/// prediction stopped early ranks after every completed one. Each row's rank range is
/// (1 + the models certainly ahead, 1 + the models that may be ahead): two models are
/// ordered for certain only when their distances differ by more than the sum of their
/// tolerances.
pub fn rank_rows(items: &[Ranked]) -> Vec<NearWallRow> {
    let mut order: Vec<usize> = (0..items.len()).collect();
    order.sort_by(|&a, &b| {
        let (x, y) = (&items[a], &items[b]);
        y.complete
            .cmp(&x.complete)
            .then(y.distance_m.total_cmp(&x.distance_m))
    });
    let separated = |a: &Ranked, b: &Ranked| {
        a.complete != b.complete
            || (a.distance_m - b.distance_m).abs() > a.tolerance_m + b.tolerance_m
    };
    order
        .iter()
        .enumerate()
        .map(|(pos, &i)| {
            let me = &items[i];
            let ahead = order[..pos]
                .iter()
                .filter(|&&j| separated(me, &items[j]))
                .count();
            let may_be_ahead = pos
                + order[pos + 1..]
                    .iter()
                    .filter(|&&j| !separated(me, &items[j]))
                    .count();
            NearWallRow {
                id: me.id.clone(),
                rank: (ahead + 1, may_be_ahead + 1),
                distance_m: (me.distance_m, me.tolerance_m),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn item(id: &str, d: f64, t: f64) -> Ranked {
        Ranked {
            id: id.into(),
            complete: true,
            distance_m: d,
            tolerance_m: t,
        }
    }

    #[test]
    fn ranks_are_resolved_only_beyond_the_tolerances() {
        let rows = rank_rows(&[
            item("A", 100.0, 1.0),
            item("B", 50.0, 1.0),
            item("C", 51.5, 1.0),
            Ranked {
                complete: false,
                ..item("D", 1000.0, 1.0)
            },
        ]);
        let got: Vec<(&str, (usize, usize))> =
            rows.iter().map(|r| (r.id.as_str(), r.rank)).collect();
        // A is clear; B and C overlap (1.5 < 2); D stopped early and ranks last.
        assert_eq!(
            got,
            vec![("A", (1, 1)), ("C", (2, 3)), ("B", (2, 3)), ("D", (4, 4))]
        );
    }

    #[test]
    fn the_default_grid_is_valid_and_a_channel_spans_its_depth() {
        let c = NearWallConfig::default();
        c.validate().unwrap();
        let h = default_heights(Surface::Channel { depth_m: 20e-6 });
        assert!((h[0] - 1.5e-6).abs() < 1e-12);
        assert!((h.last().unwrap() - 18.5e-6).abs() < 1e-12);
        let w = default_heights(Surface::Wall);
        assert!((w.last().unwrap() - 200e-6).abs() < 1e-12);
        assert!(h.windows(2).all(|w| w[1] > w[0]));
        assert!(h.iter().any(|x| (x - 10e-6).abs() < 1e-12));
    }

    #[test]
    fn accumulation_classes_follow_their_thresholds() {
        assert_eq!(
            classify(0.5, Surface::Wall, 100e-6, 60e-6),
            Accumulation::AtSurface
        );
        assert_eq!(
            classify(0.49, Surface::Wall, 100e-6, 60e-6),
            Accumulation::Escaped
        );
        assert_eq!(
            classify(0.1, Surface::Wall, 30e-6, 60e-6),
            Accumulation::Nearby
        );
        assert_eq!(
            classify(0.1, Surface::Channel { depth_m: 200e-6 }, 100e-6, 60e-6),
            Accumulation::Nearby
        );
    }
}
