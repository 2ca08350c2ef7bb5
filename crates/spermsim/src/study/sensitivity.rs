//! How far the study's conclusions can be trusted: the same conclusions recomputed under the
//! assumptions the paper does not fix, and the ranks over further population seeds.
//!
//! **Why.** Every long-term conclusion of the study rests on choices the paper leaves open: how
//! fast a cell's swimming direction wanders (the active rotational diffusion D_r, taken from a
//! several-second persistence of human sperm tracks), whether the dynein activation envelope
//! rises over a fixed 40 µm or over the same fraction of every tail (the short tails' speed
//! collapse comes from the fixed envelope), whether the beat is prescribed or emerges from the
//! elastic flagellum under load, and how the fluid acts on the flagellum (local resistive-force
//! theory or nonlocal regularised Stokeslets). A conclusion that survives all of them is about
//! the cells; one that does not is about the assumption.
//!
//! **The conclusions** ([`Conclusion`]), each compared with the baseline study:
//! * *speed classes* — every model's Low / Medium / High velocity class (a change by one class
//!   "changes" the conclusion, Low ↔ High "contradicts" it);
//! * *reach fraction* — every model's fraction of the population that advances the target
//!   distance, against the baseline's: it "changes" when the two Wilson 95 % intervals do not
//!   overlap (a second estimate of the same fraction falls outside the first's interval ~17 % of
//!   the time by chance, so that alone would not be a change);
//! * *rank groups* — the resolved ranks and tied ranges of [`score::rank_ranges`] (identical:
//!   "holds"; merged or split without reversing a resolved order: "changes"; a pair resolved in
//!   opposite orders: "contradicts");
//! * *straight vs circular* — every model's linearity class.
//!
//! **The variants** ([`SensitivityScope`]). Cheap (the default of `spermsim study`, seconds):
//! D_r × each of `rotational_diffusion_factors` (the populations recomposed on the baseline's
//! waveform grids with the other D_r), the activation envelope scaled with the tail (ℓ_e × L/55 µm,
//! rerunning only the models whose tail is not 55 µm), and the ranks over `seeds − 1` further
//! seeds. Full adds the expensive ones (minutes): the emergent (elastohydrodynamic) beat for
//! every model (its population has rotational diffusion only: the waveform noise is defined on
//! the switch-point parameters), and regularised Stokeslets on head and flagellum for the
//! deterministic swimmers (reach and ranks need populations and are not computed there).

use super::score::{self, Level, Linearity, ScoreInput, Table1Row};
use super::{
    in_model, predict_one, reach_on, score_input, swim_one, swim_with, waveform_grid, CellModel,
    HydroChoice, ModelOptions, PopulationResult, Prediction, Progress, Stage, StudyConfig, SwimOne,
};
use crate::error::{Error, Result};
use crate::morphology::REFERENCE_FLAGELLUM_LENGTH_M;
use crate::scenario::BeatConfig;
use crate::swim::{progression_axis, Pose};
use glam::DVec3;
use rayon::prelude::*;
use serde::Serialize;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant as Clock;

/// Which variants the study runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SensitivityScope {
    /// None.
    None,
    /// D_r factors, the envelope scaled with the tail and further seeds (seconds).
    Cheap,
    /// Cheap plus the emergent beat and regularised Stokeslets (minutes).
    Full,
}

/// Options of the sensitivity stage.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensitivityOptions {
    /// Which variants.
    pub scope: SensitivityScope,
    /// Factors on the rotational diffusion coefficient (default 0.2 and 5).
    pub rotational_diffusion_factors: Vec<f64>,
    /// Population seeds over which the ranks are compared, the study's own included (default
    /// 5: the study's seed and the four after it).
    pub seeds: usize,
}

impl Default for SensitivityOptions {
    fn default() -> Self {
        SensitivityOptions {
            scope: SensitivityScope::None,
            rotational_diffusion_factors: vec![0.2, 5.0],
            seeds: 5,
        }
    }
}

/// Most seeds of the rank-stability check.
pub const MAX_SEEDS: usize = 50;

impl SensitivityOptions {
    /// Check the fields; errors name the option.
    pub fn validate(&self) -> Result<()> {
        for &f in &self.rotational_diffusion_factors {
            if !(f.is_finite() && f > 0.0 && f <= 100.0) {
                return Err(Error::param(
                    "sensitivity.rotational_diffusion_factors",
                    f,
                    "must be in (0, 100]",
                ));
            }
        }
        if self.seeds == 0 || self.seeds > MAX_SEEDS {
            return Err(Error::param(
                "sensitivity.seeds",
                self.seeds,
                format!("must be 1 to {MAX_SEEDS}"),
            ));
        }
        Ok(())
    }
}

/// A conclusion of the study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Conclusion {
    /// Every model's velocity class.
    SpeedClasses,
    /// Every model's reach fraction, against the baseline's (non-overlapping 95 % intervals).
    ReachFraction,
    /// The resolved ranks and tied ranges.
    RankGroups,
    /// Every model's linearity class.
    StraightVsCircular,
}

impl Conclusion {
    /// All of them, in report order.
    pub const ALL: [Conclusion; 4] = [
        Conclusion::SpeedClasses,
        Conclusion::ReachFraction,
        Conclusion::RankGroups,
        Conclusion::StraightVsCircular,
    ];

    /// Report wording.
    pub fn label(self) -> &'static str {
        match self {
            Conclusion::SpeedClasses => "speed classes",
            Conclusion::ReachFraction => "reach fraction",
            Conclusion::RankGroups => "rank groups",
            Conclusion::StraightVsCircular => "straight vs circular",
        }
    }
}

/// What a variant does to a conclusion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The conclusion is the same.
    Holds,
    /// Some models change (see the module docs for what counts).
    Changes,
    /// Some model's conclusion is reversed.
    Contradicts,
    /// The variant cannot say (e.g. no population).
    NotComputed,
}

impl Verdict {
    /// Report wording.
    pub fn label(self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::Changes => "changes",
            Verdict::Contradicts => "contradicted",
            Verdict::NotComputed => "not computed",
        }
    }

    fn severity(self) -> u8 {
        match self {
            Verdict::NotComputed => 0,
            Verdict::Holds => 1,
            Verdict::Changes => 2,
            Verdict::Contradicts => 3,
        }
    }
}

/// One conclusion under one variant.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VerdictRow {
    /// The conclusion.
    pub conclusion: Conclusion,
    /// What the variant does to it.
    pub verdict: Verdict,
    /// Which models change and how, in a few words.
    pub detail: String,
    /// The ids of the models that change (empty when it holds or was not computed).
    pub models: Vec<String>,
}

/// The study's conclusions under one variant.
#[derive(Debug, Clone, Serialize)]
pub struct VariantResult {
    /// Short machine name (`rotational_diffusion_x0.2`, `envelope_scaled`, `emergent_beat`,
    /// `stokeslets`).
    pub key: String,
    /// Report label (`D_r × 0.2`).
    pub label: String,
    /// What changes.
    pub description: String,
    /// Whether it belongs to `--sensitivity full`.
    pub expensive: bool,
    /// Whether its reach comes from a population.
    pub with_population: bool,
    /// The Table 1 analog under the variant, in model order.
    pub table1: Vec<Table1Row>,
    /// One row per [`Conclusion::ALL`].
    pub verdicts: Vec<VerdictRow>,
    /// Things a reader needs to read the rows (models that do not beat, warnings).
    pub notes: Vec<String>,
    /// Wall time (s).
    pub wall_s: f64,
}

/// The ranks over several population seeds.
#[derive(Debug, Clone, Serialize)]
pub struct SeedStability {
    /// The seeds, the study's own first.
    pub seeds: Vec<u64>,
    /// Model ids, in model order.
    pub ids: Vec<String>,
    /// Rank of each model under each seed: `ranks[seed][model]`.
    pub ranks: Vec<Vec<usize>>,
    /// Rank range of each model under each seed.
    pub rank_ranges: Vec<Vec<[usize; 2]>>,
    /// Reach fraction of each model under each seed.
    pub fractions: Vec<Vec<f64>>,
    /// Reach fraction and rank groups of the further seeds against the study's seed (the
    /// worst over the seeds); speed and linearity do not depend on the seed.
    pub verdicts: Vec<VerdictRow>,
}

impl SeedStability {
    /// Lowest and highest rank model `i` takes over the seeds.
    pub fn rank_span(&self, i: usize) -> [usize; 2] {
        let r = self.ranks.iter().map(|s| s[i]);
        [r.clone().min().unwrap_or(0), r.max().unwrap_or(0)]
    }

    /// Best and worst end of model `i`'s rank range over the seeds.
    pub fn range_span(&self, i: usize) -> [usize; 2] {
        [
            self.rank_ranges.iter().map(|s| s[i][0]).min().unwrap_or(0),
            self.rank_ranges.iter().map(|s| s[i][1]).max().unwrap_or(0),
        ]
    }

    /// How many seeds give exactly the study seed's rank ranges (the study's own included).
    pub fn seeds_with_same_groups(&self) -> usize {
        self.rank_ranges
            .iter()
            .filter(|r| **r == self.rank_ranges[0])
            .count()
    }
}

/// Everything the sensitivity stage found.
#[derive(Debug, Clone, Serialize)]
pub struct SensitivityResult {
    /// The scope that was run.
    pub scope: SensitivityScope,
    /// One result per variant, cheap ones first.
    pub variants: Vec<VariantResult>,
    /// The ranks over several seeds (with a population and more than one seed).
    pub seeds: Option<SeedStability>,
}

/// The baseline study the variants are compared with (borrowed from `run_study`).
pub(super) struct Baseline<'a> {
    pub(super) cfg: &'a StudyConfig,
    pub(super) models: &'a [CellModel],
    pub(super) swum: &'a [SwimOne],
    pub(super) predictions: &'a [Prediction],
    pub(super) populations: &'a [Option<PopulationResult>],
    pub(super) inputs: &'a [ScoreInput],
    pub(super) table1: &'a [Table1Row],
    pub(super) normal: usize,
    pub(super) normal_axis: DVec3,
    pub(super) start: Pose,
}

impl Baseline<'_> {
    fn with_population(&self) -> bool {
        self.cfg.population > 0 && self.populations.iter().all(|p| p.is_some())
    }

    fn score(&self, inputs: &[ScoreInput]) -> Vec<Table1Row> {
        score::score(
            inputs,
            self.normal,
            self.predictions[self.normal].duration_s,
            &self.cfg.thresholds,
        )
    }
}

/// The models whose tail differs from the 55 µm reference (the envelope variant reruns them).
fn short_or_long_tails(b: &Baseline) -> Vec<usize> {
    b.cfg
        .cells
        .iter()
        .enumerate()
        .filter(|(_, (_, c))| (c.tail_length_m() / REFERENCE_FLAGELLUM_LENGTH_M - 1.0).abs() > 1e-9)
        .map(|(i, _)| i)
        .collect()
}

/// Run the variants of `b.cfg.sensitivity`. `progress` gets one unit per model and variant.
pub(super) fn run(b: &Baseline, progress: &(dyn Fn(Progress) + Sync)) -> Result<SensitivityResult> {
    let opts = &b.cfg.sensitivity;
    let n = b.cfg.cells.len();
    let pop = b.with_population();
    let envelope = short_or_long_tails(b);
    let switch_point = matches!(b.cfg.model.beat, BeatConfig::SwitchPoint(_));
    let full = opts.scope == SensitivityScope::Full;
    let factors: &[f64] = if pop {
        &opts.rotational_diffusion_factors
    } else {
        &[]
    };
    let extra_seeds = if pop { opts.seeds.saturating_sub(1) } else { 0 };
    let total = factors.len() * n
        + if switch_point { envelope.len() } else { 0 }
        + extra_seeds * n
        + if full { 2 * n } else { 0 };
    let done = AtomicUsize::new(0);
    progress(Progress {
        stage: Stage::Sensitivity,
        done: 0,
        total,
    });
    let tick = || {
        let d = done.fetch_add(1, Ordering::Relaxed) + 1;
        progress(Progress {
            stage: Stage::Sensitivity,
            done: d,
            total,
        });
    };

    let mut variants = Vec::new();
    for &f in factors {
        let t0 = Clock::now();
        let mut noise = b.cfg.noise;
        noise.rotational_diffusion_rad2_s *= f;
        let table1 = b.score(&noise_inputs(b, &noise, b.cfg.seed, &tick)?);
        variants.push(finish(
            b,
            format!("rotational_diffusion_x{f}"),
            format!("D_r × {f}"),
            format!(
                "rotational diffusion {} rad²/s instead of {} (persistence time {:.1} s instead of {:.1} s)",
                fmt_g(noise.rotational_diffusion_rad2_s),
                fmt_g(b.cfg.noise.rotational_diffusion_rad2_s),
                1.0 / (2.0 * noise.rotational_diffusion_rad2_s),
                1.0 / (2.0 * b.cfg.noise.rotational_diffusion_rad2_s)
            ),
            false,
            true,
            table1,
            Vec::new(),
            t0,
        ));
    }
    if switch_point {
        let t0 = Clock::now();
        let (table1, notes) = envelope_variant(b, &envelope, &tick)?;
        variants.push(finish(
            b,
            "envelope_scaled".into(),
            "envelope ∝ tail".into(),
            "the dynein activation envelope rises over ℓ_e × L/55 µm of each tail instead of a \
             fixed ℓ_e"
                .into(),
            false,
            pop,
            table1,
            notes,
            t0,
        ));
    }
    if full {
        let t0 = Clock::now();
        let mut opts = b.cfg.model.clone();
        opts.beat = crate::scenario::elastohydrodynamic_default();
        let (table1, notes) = model_variant(b, &opts, pop, &tick)?;
        variants.push(finish(
            b,
            "emergent_beat".into(),
            "emergent beat".into(),
            "the beat that emerges from the elastic flagellum under curvature-controlled dynein \
             against each head (planar; populations with rotational diffusion only)"
                .into(),
            true,
            pop,
            table1,
            notes,
            t0,
        ));
        let t0 = Clock::now();
        let mut opts = b.cfg.model.clone();
        opts.hydro = HydroChoice::Stokeslet;
        let (table1, notes) = model_variant(b, &opts, false, &tick)?;
        variants.push(finish(
            b,
            "stokeslets".into(),
            "Stokeslets".into(),
            "regularised Stokeslets on head and flagellum instead of resistive-force theory \
             (deterministic swimmers only)"
                .into(),
            true,
            false,
            table1,
            notes,
            t0,
        ));
    }

    let seeds = if extra_seeds > 0 {
        let mut ranks = vec![b.table1.iter().map(|r| r.rank).collect::<Vec<_>>()];
        let mut ranges = vec![b.table1.iter().map(|r| r.rank_range).collect::<Vec<_>>()];
        let mut fractions = vec![b
            .table1
            .iter()
            .map(|r| r.reach.fraction)
            .collect::<Vec<_>>()];
        let mut seeds = vec![b.cfg.seed];
        let mut worst: Vec<VerdictRow> = Vec::new();
        for k in 1..=extra_seeds as u64 {
            let seed = b.cfg.seed.wrapping_add(k);
            let t = b.score(&noise_inputs(b, &b.cfg.noise, seed, &tick)?);
            let v = verdicts(b.table1, &t, true, true, b.normal);
            worst = if worst.is_empty() {
                v
            } else {
                worst
                    .into_iter()
                    .zip(v)
                    .map(|(w, v)| {
                        if v.verdict.severity() > w.verdict.severity() {
                            VerdictRow {
                                detail: format!("seed {seed}: {}", v.detail),
                                ..v
                            }
                        } else {
                            w
                        }
                    })
                    .collect()
            };
            seeds.push(seed);
            ranks.push(t.iter().map(|r| r.rank).collect());
            ranges.push(t.iter().map(|r| r.rank_range).collect());
            fractions.push(t.iter().map(|r| r.reach.fraction).collect());
        }
        for w in worst.iter_mut() {
            if matches!(
                w.conclusion,
                Conclusion::SpeedClasses | Conclusion::StraightVsCircular
            ) {
                w.verdict = Verdict::NotComputed;
                w.detail = "does not depend on the population seed".into();
                w.models.clear();
            }
        }
        Some(SeedStability {
            seeds,
            ids: b.cfg.cells.iter().map(|(id, _)| id.clone()).collect(),
            ranks,
            rank_ranges: ranges,
            fractions,
            verdicts: worst,
        })
    } else {
        None
    };
    Ok(SensitivityResult {
        scope: opts.scope,
        variants,
        seeds,
    })
}

#[allow(clippy::too_many_arguments)]
fn finish(
    b: &Baseline,
    key: String,
    label: String,
    description: String,
    expensive: bool,
    with_population: bool,
    table1: Vec<Table1Row>,
    notes: Vec<String>,
    t0: Clock,
) -> VariantResult {
    let verdicts = verdicts(
        b.table1,
        &table1,
        b.with_population(),
        with_population,
        b.normal,
    );
    VariantResult {
        key,
        label,
        description,
        expensive,
        with_population,
        table1,
        verdicts,
        notes,
        wall_s: t0.elapsed().as_secs_f64(),
    }
}

/// `x` with up to three significant digits, no trailing zeros.
fn fmt_g(x: f64) -> String {
    let s = format!("{x:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// The baseline's score inputs with every population recomposed with `noise` and `seed` on the
/// baseline's own waveform grids.
fn noise_inputs(
    b: &Baseline,
    noise: &crate::predict::NoiseModel,
    seed: u64,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<ScoreInput>> {
    (0..b.cfg.cells.len())
        .into_par_iter()
        .map(|i| {
            let Some(base) = b.populations[i].as_ref() else {
                tick();
                return Ok(b.inputs[i].clone());
            };
            let traj = &b.swum[i].traj;
            let p = &b.predictions[i];
            let mut input = b.inputs[i].clone();
            input.reach = reach_on(
                &base.waveform_grid,
                traj,
                p,
                b.cfg,
                noise,
                seed,
                b.normal_axis,
            )
            .map_err(|e| in_model(&b.cfg.cells[i].0, e))?;
            tick();
            Ok(input)
        })
        .collect()
}

/// The activation envelope scaled with each tail: the models with a tail other than 55 µm are
/// rebuilt with ℓ_e × L/55 µm and swum, predicted and populated again.
fn envelope_variant(
    b: &Baseline,
    changed: &[usize],
    tick: &(dyn Fn() + Sync),
) -> Result<(Vec<Table1Row>, Vec<String>)> {
    let BeatConfig::SwitchPoint(base) = &b.cfg.model.beat else {
        return Err(Error::Unsupported(
            "the envelope variant needs the switch-point beat".into(),
        ));
    };
    let redone: Vec<(usize, ScoreInput, f64)> = changed
        .par_iter()
        .map(|&i| {
            let (id, cell) = &b.cfg.cells[i];
            let r = (|| {
                let mut q = base.clone();
                let l = q.envelope_length_um * cell.tail_length_m() / REFERENCE_FLAGELLUM_LENGTH_M;
                q.envelope_length_um = l;
                // The same body and fluid (head resistance) with the rescaled beat.
                let m = &b.models[i];
                let config = BeatConfig::SwitchPoint(q);
                let beat = m.beat_with(&config, b.cfg.model.viscosity_pa_s)?;
                let s = swim_with(m, beat.as_ref(), b.cfg)?;
                let p = predict_one(&s.traj, b.cfg)?;
                let mut input = score_input(
                    &b.cfg.cells[i],
                    &s,
                    &p,
                    None,
                    b.start.position,
                    b.normal_axis,
                    b.cfg,
                );
                if b.with_population() {
                    let grid = waveform_grid(m, &s.traj, &config, b.cfg)?;
                    input.reach = reach_on(
                        &grid,
                        &s.traj,
                        &p,
                        b.cfg,
                        &b.cfg.noise,
                        b.cfg.seed,
                        b.normal_axis,
                    )?;
                }
                Ok((i, input, l))
            })()
            .map_err(|e| in_model(id, e));
            tick();
            r
        })
        .collect::<Result<_>>()?;
    let mut inputs = b.inputs.to_vec();
    let mut notes = Vec::new();
    for (i, input, l) in redone {
        notes.push(format!(
            "{}: ℓ_e {:.1} µm, {:.1} → {:.1} µm/s",
            b.cfg.cells[i].0, l, b.inputs[i].velocity_um_s, input.velocity_um_s
        ));
        inputs[i] = input;
    }
    Ok((b.score(&inputs), notes))
}

/// Every model rebuilt with other model options (beat or hydrodynamics), swum, predicted and —
/// with `population` — populated again, the normal axis being the variant's own normal cell's.
fn model_variant(
    b: &Baseline,
    opts: &ModelOptions,
    population: bool,
    tick: &(dyn Fn() + Sync),
) -> Result<(Vec<Table1Row>, Vec<String>)> {
    let cfg = b.cfg;
    // Swim every model (a model that does not beat is `None`).
    let swum: Vec<Option<(CellModel, SwimOne, Prediction)>> = cfg
        .cells
        .par_iter()
        .map(|(id, cell)| {
            let r = (|| {
                let m = match CellModel::from_options(cell, opts) {
                    Ok(m) => m,
                    Err(Error::NoOscillation(_)) => return Ok(None),
                    Err(e) => return Err(e),
                };
                let s = swim_one(&m, cfg)?;
                let p = predict_one(&s.traj, cfg)?;
                Ok(Some((m, s, p)))
            })()
            .map_err(|e| in_model(id, e));
            tick();
            r
        })
        .collect::<Result<_>>()?;
    let normal_axis = swum[b.normal]
        .as_ref()
        .map(|(_, s, _)| progression_axis(&s.traj).0)
        .unwrap_or(b.normal_axis);
    let mut notes = Vec::new();
    let still: Vec<&str> = cfg
        .cells
        .iter()
        .zip(&swum)
        .filter(|(_, s)| s.is_none())
        .map(|(c, _)| c.0.as_str())
        .collect();
    if !still.is_empty() {
        notes.push(format!(
            "{} do not beat (no oscillation): counted as not swimming",
            still.join(", ")
        ));
    }
    for ((id, _), s) in cfg.cells.iter().zip(&swum) {
        if let Some((m, _, _)) = s {
            for w in m.beat.warnings() {
                notes.push(format!("{id}: {w}"));
            }
        }
    }
    let inputs: Vec<ScoreInput> = cfg
        .cells
        .par_iter()
        .zip(&swum)
        .enumerate()
        .map(|(i, (c, s))| match s {
            Some((m, s, p)) => (|| {
                let mut input = score_input(c, s, p, None, b.start.position, normal_axis, cfg);
                if population {
                    let grid = waveform_grid(m, &s.traj, &opts.beat, cfg)?;
                    input.reach =
                        reach_on(&grid, &s.traj, p, cfg, &cfg.noise, cfg.seed, normal_axis)?;
                }
                Ok(input)
            })()
            .map_err(|e| in_model(&c.0, e)),
            None => Ok(not_swimming(&b.inputs[i], normal_axis, population, cfg)),
        })
        .collect::<Result<_>>()?;
    let table1 = score::score(
        &inputs,
        b.normal,
        b.predictions[b.normal].duration_s,
        &cfg.thresholds,
    );
    Ok((table1, notes))
}

/// The score input of a model that does not beat: it stays where it is.
fn not_swimming(base: &ScoreInput, axis: DVec3, population: bool, cfg: &StudyConfig) -> ScoreInput {
    let cells = if population { cfg.population } else { 0 };
    ScoreInput {
        velocity_um_s: 0.0,
        axis,
        helix_radius_m: 0.0,
        progression_speed_m_s: 0.0,
        rotation_rate_rad_s: 0.0,
        lateral_momentum_kg_m_s: 0.0,
        dissipated_power_w: 0.0,
        lighthill_efficiency: 0.0,
        reach: score::Reach {
            fraction: 0.0,
            fraction_ci95: if cells > 0 {
                score::wilson_interval(0, cells)
            } else {
                [0.0, 1.0]
            },
            median_time_s: None,
            time_iqr_s: None,
            deterministic_time_s: None,
            deterministic_progress_m: 0.0,
            cells,
        },
        ..base.clone()
    }
}

/// The tied groups of a table: "A B C 1–3 · D 4 · E F 5–6", by their best rank.
pub fn groups_text(rows: &[Table1Row]) -> String {
    let mut ranges: Vec<[usize; 2]> = rows.iter().map(|r| r.rank_range).collect();
    ranges.sort();
    ranges.dedup();
    ranges
        .iter()
        .map(|g| {
            let mut ids: Vec<(usize, &str)> = rows
                .iter()
                .filter(|r| r.rank_range == *g)
                .map(|r| (r.rank, r.id.as_str()))
                .collect();
            ids.sort();
            let ids: Vec<&str> = ids.into_iter().map(|(_, id)| id).collect();
            format!("{} {}", ids.join(" "), score::rank_label(*g))
        })
        .collect::<Vec<_>>()
        .join(" · ")
}

/// The verdicts of `var` against `base` (both in model order; `normal` is the reference
/// model, whose velocity class is not a conclusion).
pub fn verdicts(
    base: &[Table1Row],
    var: &[Table1Row],
    base_population: bool,
    var_population: bool,
    normal: usize,
) -> Vec<VerdictRow> {
    let pairs = || {
        base.iter()
            .zip(var)
            .enumerate()
            .filter(|(i, _)| *i != normal)
    };
    // Speed classes.
    let mut changed = Vec::new();
    let mut ids = Vec::new();
    let mut jump = false;
    for (_, (a, v)) in pairs() {
        if a.velocity_class != v.velocity_class {
            ids.push(a.id.clone());
            jump |= matches!(
                (a.velocity_class, v.velocity_class),
                (Level::Low, Level::High) | (Level::High, Level::Low)
            );
            changed.push(format!(
                "{} {} → {}",
                a.id,
                a.velocity_class.as_str(),
                v.velocity_class.as_str()
            ));
        }
    }
    let speed = VerdictRow {
        conclusion: Conclusion::SpeedClasses,
        verdict: if changed.is_empty() {
            Verdict::Holds
        } else if jump {
            Verdict::Contradicts
        } else {
            Verdict::Changes
        },
        detail: if changed.is_empty() {
            "every class as in the study".into()
        } else {
            changed.join(", ")
        },
        models: ids,
    };
    // Straight vs circular.
    let changed: Vec<String> = base
        .iter()
        .zip(var)
        .filter(|(a, v)| a.linearity_class != v.linearity_class)
        .map(|(a, v)| {
            format!(
                "{} {} → {}",
                a.id,
                a.linearity_class.as_str(),
                v.linearity_class.as_str()
            )
        })
        .collect();
    let straight_ids: Vec<String> = base
        .iter()
        .zip(var)
        .filter(|(a, v)| a.linearity_class != v.linearity_class)
        .map(|(a, _)| a.id.clone())
        .collect();
    let circular = var
        .iter()
        .filter(|r| r.linearity_class == Linearity::Circular)
        .count();
    let straight = VerdictRow {
        conclusion: Conclusion::StraightVsCircular,
        verdict: if changed.is_empty() {
            Verdict::Holds
        } else {
            Verdict::Changes
        },
        detail: if changed.is_empty() {
            format!("{circular} of {} circular, as in the study", var.len())
        } else {
            changed.join(", ")
        },
        models: straight_ids,
    };
    if !(base_population && var_population) {
        let na = |c| VerdictRow {
            conclusion: c,
            verdict: Verdict::NotComputed,
            detail: "needs populations (deterministic swimmers only)".into(),
            models: Vec::new(),
        };
        return vec![
            speed,
            na(Conclusion::ReachFraction),
            na(Conclusion::RankGroups),
            straight,
        ];
    }
    // Reach fraction against the baseline's interval.
    // Two estimates differ when their 95 % intervals do not overlap (a second estimate of the
    // same fraction falls outside the first's interval ~17 % of the time by chance alone).
    let is_outside = |a: &Table1Row, v: &Table1Row| {
        v.reach.fraction_ci95[1] < a.reach.fraction_ci95[0] - 1e-12
            || v.reach.fraction_ci95[0] > a.reach.fraction_ci95[1] + 1e-12
    };
    let outside_ids: Vec<String> = base
        .iter()
        .zip(var)
        .filter(|(a, v)| is_outside(a, v))
        .map(|(a, _)| a.id.clone())
        .collect();
    let outside: Vec<String> = base
        .iter()
        .zip(var)
        .filter(|(a, v)| is_outside(a, v))
        .map(|(a, v)| {
            format!(
                "{} {:.0} → {:.0} %",
                a.id,
                100.0 * a.reach.fraction,
                100.0 * v.reach.fraction
            )
        })
        .collect();
    let reach = VerdictRow {
        conclusion: Conclusion::ReachFraction,
        verdict: if outside.is_empty() {
            Verdict::Holds
        } else {
            Verdict::Changes
        },
        detail: if outside.is_empty() {
            "every fraction's 95 % interval overlaps the study's".into()
        } else {
            format!(
                "{} of {} with a 95 % interval apart from the study's: {}",
                outside.len(),
                base.len(),
                outside.join(", ")
            )
        },
        models: outside_ids,
    };
    // Rank groups.
    let same = base
        .iter()
        .zip(var)
        .all(|(a, v)| a.rank_range == v.rank_range);
    let above =
        |rows: &[Table1Row], i: usize, j: usize| rows[i].rank_range[1] < rows[j].rank_range[0];
    let mut reversed = Vec::new();
    for i in 0..base.len() {
        for j in 0..base.len() {
            if above(base, i, j) && above(var, j, i) {
                reversed.push(format!("{} above {}", var[j].id, var[i].id));
            }
        }
    }
    let moved: Vec<String> = base
        .iter()
        .zip(var)
        .filter(|(a, v)| a.rank_range != v.rank_range)
        .map(|(a, _)| a.id.clone())
        .collect();
    let ranks = VerdictRow {
        conclusion: Conclusion::RankGroups,
        verdict: if same {
            Verdict::Holds
        } else if reversed.is_empty() {
            Verdict::Changes
        } else {
            Verdict::Contradicts
        },
        detail: if same {
            format!("as in the study: {}", groups_text(var))
        } else if reversed.is_empty() {
            groups_text(var)
        } else {
            format!("{} (reversed: {})", groups_text(var), reversed.join(", "))
        },
        models: moved,
    };
    vec![speed, reach, ranks, straight]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::{Category, Reach};

    fn row(
        id: &str,
        v: Level,
        lin: Linearity,
        f: f64,
        ci: [f64; 2],
        range: [usize; 2],
    ) -> Table1Row {
        Table1Row {
            id: id.into(),
            name: id.into(),
            category: Category::Other,
            velocity_um_s: 1.0,
            velocity_class: v,
            linearity_deg: Some(0.0),
            linearity_class: lin,
            lateral_momentum_kg_m_s: 1.0,
            lateral_momentum_rel: 1.0,
            lateral_momentum_class: Level::Low,
            dissipated_power_w: 1.0,
            lighthill_efficiency: 0.01,
            reach: Reach {
                fraction: f,
                fraction_ci95: ci,
                median_time_s: None,
                time_iqr_s: None,
                deterministic_time_s: None,
                deterministic_progress_m: 0.0,
                cells: 100,
            },
            rank: range[0],
            rank_range: range,
        }
    }

    #[test]
    fn verdicts_name_what_changes() {
        use Level::*;
        use Linearity::*;
        let base = vec![
            row("A", Medium, Linear, 0.8, [0.7, 0.87], [1, 2]),
            row("B", Medium, Linear, 0.75, [0.66, 0.83], [1, 2]),
            row("C", Low, Linear, 0.1, [0.05, 0.17], [3, 3]),
        ];
        // Same conclusions.
        let v = verdicts(&base, &base, true, true, 0);
        assert!(v.iter().all(|r| r.verdict == Verdict::Holds), "{v:?}");
        assert!(
            v[2].detail.contains("A B 1\u{2013}2 · C 3"),
            "{}",
            v[2].detail
        );
        // C becomes High and circular, overtakes A and B.
        let mut var = base.clone();
        var[2] = row("C", High, Circular, 0.95, [0.89, 0.98], [1, 1]);
        var[0].rank_range = [2, 3];
        var[1].rank_range = [2, 3];
        let v = verdicts(&base, &var, true, true, 0);
        assert_eq!(v[0].verdict, Verdict::Contradicts);
        assert!(v[0].detail.contains("C low → high"));
        assert_eq!(v[1].verdict, Verdict::Changes);
        assert!(v[1].detail.contains("C 10 → 95 %"), "{}", v[1].detail);
        assert_eq!(v[2].verdict, Verdict::Contradicts);
        assert!(v[2].detail.contains("C above A"), "{}", v[2].detail);
        assert_eq!(v[3].verdict, Verdict::Changes);
        // Without populations reach and ranks are not computed.
        let v = verdicts(&base, &base, true, false, 0);
        assert_eq!(v[1].verdict, Verdict::NotComputed);
        assert_eq!(v[2].verdict, Verdict::NotComputed);
        assert_eq!(v[0].verdict, Verdict::Holds);
    }
}
