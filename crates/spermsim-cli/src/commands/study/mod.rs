//! `spermsim study`: the paper's whole result in one command (§6, Figs. 4–8, Table 1,
//! Videos S1–S5) — the 15 cell models swum for 17 s, their 15-minute paths predicted three ways
//! (the paper's polynomial, the exact screw composition, and a direct simulation as the check),
//! populations with noise, the Table 1 analog and a report that puts the paper's numbers next to
//! ours.
//!
//! Everything runs on embedded defaults; every option only changes a number. Output goes to a
//! temporary sibling of `--out` and is moved into place at the end, so an interrupted study never
//! leaves a complete-looking directory.

pub mod figures;
pub mod limits;
pub mod near_wall;
pub mod report;
mod tables;

use crate::export::output_dir::OutputDir;
use anyhow::{anyhow, bail, Context, Result};
use clap::{Args as ClapArgs, ValueEnum};
use spermsim::scenario::BeatConfig;
use spermsim::study::{
    run_study, DirectScope, HydroChoice, Progress, SensitivityScope, Stage, StudyConfig,
};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

/// Hydrodynamics of the study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum HydroArg {
    /// Resistive-force theory on the flagellum + the head's Stokeslet resistance matrix.
    Rft,
    /// Regularised Stokeslets on head and flagellum together (minutes per cell).
    Stokeslet,
}

/// Which models get the direct check, and over how long.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DirectArg {
    /// `quick` with RFT, `none` with Stokeslets.
    Auto,
    /// Every model over the first `--direct-horizon-s` seconds.
    Quick,
    /// Every model over the whole prediction window (minutes).
    All,
    /// The normal cell over the whole prediction window.
    Normal,
    /// None.
    None,
}

/// Which sensitivity variants run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SensitivityArg {
    /// None.
    None,
    /// Rotational diffusion ×0.2 and ×5, the activation envelope scaled with the tail, and the
    /// ranks over further seeds (seconds).
    Cheap,
    /// Cheap plus the emergent (elastohydrodynamic) beat and regularised Stokeslets (minutes).
    Full,
}

/// The beat driving the flagella.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BeatArg {
    /// The dynein switch-point model (paper §3), calibrated defaults.
    SwitchPoint,
    /// The beat that emerges from an elastic flagellum under curvature-controlled dynein
    /// switching, against each cell's own head in this fluid (docs/mechanics.md).
    Elastohydrodynamic,
}

/// Arguments of `spermsim study`.
#[derive(Debug, ClapArgs)]
pub struct Args {
    /// Output directory [default: `study`, `study-wall` with `--boundary wall`,
    /// `study-channel` with `--boundary channel`] (created; a previous output of the same
    /// study in it is replaced, any other non-empty directory — another study variant's
    /// output too — is refused without `--force`). Only the files spermsim writes are ever
    /// replaced: every other file and folder in it is kept.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Hydrodynamics.
    #[arg(long, value_enum, default_value_t = HydroArg::Rft)]
    pub hydro: HydroArg,
    /// The beat.
    #[arg(long, value_enum, default_value_t = BeatArg::SwitchPoint)]
    pub beat: BeatArg,
    /// With `--beat elastohydrodynamic`: the `[beat]` table (model = "elastohydrodynamic") of
    /// this TOML file instead of the calibrated planar defaults, e.g. `rod = "3d"` for the 3D
    /// emergent beat (docs/config.md).
    #[arg(long)]
    pub beat_file: Option<PathBuf>,
    /// Duration of the free-swimming runs (s; the paper: 17).
    #[arg(long, default_value_t = 17.0, allow_negative_numbers = true)]
    pub duration_s: f64,
    /// Long-term prediction (minutes; the paper: 15).
    #[arg(long, default_value_t = 15.0, allow_negative_numbers = true)]
    pub predict_minutes: f64,
    /// Degree of the paper's polynomial fit (§6.4).
    #[arg(long, default_value_t = 3)]
    pub poly_degree: usize,
    /// Cells per model in the noisy population (0: deterministic only).
    #[arg(long, default_value_t = 100)]
    pub population: usize,
    /// Seed of the population (results are identical for any --jobs).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Distance to advance along the normal cell's axis for the ranking (µm).
    #[arg(long, default_value_t = 500.0, allow_negative_numbers = true)]
    pub target_um: f64,
    /// Which models get the direct check of the screw prediction, and over how long.
    #[arg(long, value_enum, default_value_t = DirectArg::Auto)]
    pub direct: DirectArg,
    /// Duration of the quick direct check (s; whole beat periods).
    #[arg(long, default_value_t = spermsim::study::DEFAULT_DIRECT_HORIZON_S, allow_negative_numbers = true)]
    pub direct_horizon_s: f64,
    /// RK4 steps per beat period of the direct check (32: ~2e-6 of the distance travelled).
    #[arg(long, default_value_t = 32)]
    pub direct_steps: usize,
    /// Which sensitivity variants recompute the study's conclusions.
    #[arg(long, value_enum, default_value_t = SensitivityArg::Cheap)]
    pub sensitivity: SensitivityArg,
    /// Population seeds over which the ranks are compared (the study's seed and the ones after it).
    #[arg(long, default_value_t = 5)]
    pub seeds: usize,
    /// Temperature of the saline (°C): the paper's 1.02 mPa·s at 25 °C scaled by water's
    /// temperature dependence. Default: the paper's 1.02 mPa·s.
    #[arg(
        long,
        allow_negative_numbers = true,
        conflicts_with = "viscosity_mpa_s"
    )]
    pub temperature_c: Option<f64>,
    /// Viscosity of the medium (mPa·s). Default: the paper's 1.02 (saline at 25 °C).
    #[arg(long, allow_negative_numbers = true)]
    pub viscosity_mpa_s: Option<f64>,
    /// Only these models (comma-separated ids or slugs), e.g. `A,B,E`.
    #[arg(long, value_delimiter = ',')]
    pub cells: Vec<String>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Add the elastohydrodynamic load-response table (the models × viscosity ×1, 2, 5, 10:
    /// emergent frequency, amplitude, wavelength, speed; ~2 min for 15 models). On by default
    /// with `--beat elastohydrodynamic`.
    #[arg(long)]
    pub load_response: bool,
    /// Skip the videos, the ParaView series and the interactive 3D page (viewer.html).
    #[arg(long)]
    pub no_videos: bool,
    /// No progress bar and no closing summary.
    #[arg(long)]
    pub quiet: bool,
    /// Write into `--out` even if it is not a previous output of this study. spermsim's files
    /// replace same-named files; every other file and folder in it is kept, and a file, link
    /// or device at `--out` is never replaced.
    #[arg(long)]
    pub force: bool,
    /// Study the models near a surface instead of in unbounded fluid: one wall, or a channel
    /// of two (docs/boundaries.md). Nonlocal hydrodynamics, a direct window per model and the
    /// 15-minute path by each model's period map; the free-space pipeline's options (hydro,
    /// beat, population, direct check, sensitivity) do not apply.
    #[arg(long, value_enum, conflicts_with_all = [
        "hydro", "beat", "beat_file", "duration_s", "poly_degree", "population", "seed",
        "direct", "direct_horizon_s", "direct_steps", "sensitivity", "seeds", "load_response",
        "no_videos",
    ])]
    pub boundary: Option<near_wall::BoundaryArg>,
    /// Near a surface: starting height of the head centroid above the (lower) wall (µm;
    /// default 10 above one wall, the mid-plane of a channel).
    #[arg(long, allow_negative_numbers = true, requires = "boundary")]
    pub start_height_um: Option<f64>,
    /// With `--boundary channel`: its depth (µm; default 20, a counting chamber's).
    #[arg(long, allow_negative_numbers = true, requires = "boundary")]
    pub depth_um: Option<f64>,
    /// Near a surface: the directly simulated window per model (s; its CASA and the check of
    /// the period map).
    #[arg(
        long,
        default_value_t = 1.0,
        allow_negative_numbers = true,
        requires = "boundary"
    )]
    pub wall_window_s: f64,
}

/// `--NAME V` must be a positive finite number.
pub fn positive(name: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        bail!("--{name} {v}: must be positive")
    }
}

/// The viscosity (Pa·s) of `--temperature-c` or `--viscosity-mpa-s`, if either is given.
pub fn viscosity_from_args(a: &Args) -> Result<Option<f64>> {
    if let Some(t) = a.temperature_c {
        return Ok(Some(
            spermsim::swim::fluid::saline_viscosity_pa_s(t)
                .map_err(|_| anyhow!("--temperature-c {t}: must lie in 0–100 °C (liquid water)"))?,
        ));
    }
    if let Some(v) = a.viscosity_mpa_s {
        // The one fluid check and its one limit, in the option's unit.
        let fluid = spermsim::scenario::Fluid::new(v * 1e-3).map_err(|_| {
            anyhow!(
                "--viscosity-mpa-s {v}: must be a positive viscosity up to {:e} mPa·s",
                spermsim::limits::MAX_VISCOSITY_PA_S * 1e3
            )
        })?;
        return Ok(Some(fluid.viscosity_pa_s()));
    }
    Ok(None)
}

/// The models of `--cells` (ids or slugs), each once.
pub fn cells_from_args(keys: &[String]) -> Result<Vec<(String, spermsim::CellParams)>> {
    let mut cells = Vec::new();
    for key in keys {
        let p = spermsim::morphology::preset(key.trim()).ok_or_else(|| {
            anyhow!("--cells: unknown model `{key}` (ids A–O or slugs; see `spermsim presets`)")
        })?;
        let id = p.id.to_string();
        if cells.iter().any(|(c, _)| c == &id) {
            bail!("--cells: model {id} given twice");
        }
        cells.push((id, p.cell));
    }
    Ok(cells)
}

/// Wall time of each stage, library and front end (s).
pub type Timings = Vec<(String, f64)>;

/// Build the study config from the arguments; errors name the option.
pub fn config_from_args(a: &Args) -> Result<StudyConfig> {
    let mut cfg = StudyConfig::default();
    if !a.cells.is_empty() {
        cfg.cells = cells_from_args(&a.cells)?;
    }
    positive("duration-s", a.duration_s)?;
    positive("predict-minutes", a.predict_minutes)?;
    positive("target-um", a.target_um)?;
    if a.direct_steps < 8 {
        bail!(
            "--direct-steps {}: at least 8 RK4 steps per beat period",
            a.direct_steps
        );
    }
    if a.poly_degree > 12 {
        bail!(
            "--poly-degree {}: at most 12 (higher degrees only fit noise and explode when extrapolated)",
            a.poly_degree
        );
    }
    if a.jobs == Some(0) {
        bail!("--jobs 0: at least one worker thread");
    }
    if let Some(mu) = viscosity_from_args(a)? {
        cfg.model.viscosity_pa_s = mu;
    }
    cfg.model.hydro = match a.hydro {
        HydroArg::Rft => HydroChoice::Rft,
        HydroArg::Stokeslet => HydroChoice::Stokeslet,
    };
    cfg.model.beat = match (a.beat, &a.beat_file) {
        (BeatArg::SwitchPoint, None) => BeatConfig::default(),
        (BeatArg::Elastohydrodynamic, None) => spermsim::scenario::elastohydrodynamic_default(),
        (BeatArg::SwitchPoint, Some(_)) => {
            bail!("--beat-file: only with --beat elastohydrodynamic")
        }
        (BeatArg::Elastohydrodynamic, Some(path)) => {
            let c = crate::commands::beat::read_beat_config(path)?;
            if !matches!(c, BeatConfig::Elastohydrodynamic(_)) {
                bail!(
                    "--beat-file {}: the [beat] table needs model = \"elastohydrodynamic\" \
                     (the study's beat is --beat elastohydrodynamic)",
                    path.display()
                );
            }
            c
        }
    };
    cfg.load_response = (a.load_response || a.beat == BeatArg::Elastohydrodynamic)
        .then(|| vec![1.0, 2.0, 5.0, 10.0]);
    cfg.run.duration_s = a.duration_s;
    cfg.prediction_s = a.predict_minutes * 60.0;
    cfg.poly_degree = a.poly_degree;
    cfg.population = a.population;
    cfg.seed = a.seed;
    cfg.target_distance_m = a.target_um * 1e-6;
    positive("direct-horizon-s", a.direct_horizon_s)?;
    (cfg.direct, cfg.direct_horizon_s) = match (a.direct, a.hydro) {
        (DirectArg::Auto, HydroArg::Rft) | (DirectArg::Quick, _) => {
            (DirectScope::All, Some(a.direct_horizon_s))
        }
        (DirectArg::All, _) => (DirectScope::All, None),
        (DirectArg::Auto, HydroArg::Stokeslet) | (DirectArg::None, _) => (DirectScope::None, None),
        (DirectArg::Normal, _) => (DirectScope::Normal, None),
    };
    cfg.direct_options.steps_per_period = a.direct_steps;
    cfg.sensitivity.scope = match a.sensitivity {
        SensitivityArg::None => SensitivityScope::None,
        SensitivityArg::Cheap => SensitivityScope::Cheap,
        SensitivityArg::Full => SensitivityScope::Full,
    };
    if a.seeds == 0 || a.seeds > spermsim::study::sensitivity::MAX_SEEDS {
        bail!(
            "--seeds {}: 1 to {} population seeds",
            a.seeds,
            spermsim::study::sensitivity::MAX_SEEDS
        );
    }
    cfg.sensitivity.seeds = a.seeds;
    limits::check(a, &cfg, threads(a.jobs).0)?;
    cfg.validate().map_err(|e| anyhow!("{e}"))?;
    Ok(cfg)
}

/// Worker threads for `--jobs`: (threads, warning when clamped to the core count).
pub fn threads(jobs: Option<usize>) -> (usize, Option<String>) {
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    match jobs {
        Some(j) if j > cores => (
            cores,
            Some(format!(
                "warning: --jobs {j} is more than the {cores} cores of this machine; using {cores}"
            )),
        ),
        Some(j) => (j, None),
        None => (cores, None),
    }
}

impl Args {
    /// `--out`, or the study variant's own default folder (`study`, `study-wall`,
    /// `study-channel`), so that no variant replaces another's output by default.
    pub fn out_dir(&self) -> PathBuf {
        self.out.clone().unwrap_or_else(|| {
            PathBuf::from(
                self.boundary
                    .map_or("study", near_wall::BoundaryArg::default_out),
            )
        })
    }
}

/// The worker threads of `--jobs` (clamped to the cores, with the warning on stderr).
pub fn worker_pool(jobs: Option<usize>) -> Result<rayon::ThreadPool> {
    let (jobs, warning) = threads(jobs);
    if let Some(w) = warning {
        eprintln!("{w}");
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| anyhow!("cannot start {jobs} worker threads: {e}"))
}

/// `spermsim study`.
pub fn run(a: &Args) -> Result<()> {
    if let Some(b) = a.boundary {
        return near_wall::run(a, b);
    }
    let cfg = config_from_args(a)?;
    let pool = worker_pool(a.jobs)?;
    // `--out` is checked before any work: a refused directory costs nothing.
    let out = a.out_dir();
    let staged = OutputDir::prepare(&out, "study", a.force)?;
    let line = pool.install(|| execute(a, &cfg, staged.path()))?;
    staged.commit()?;
    if !a.quiet {
        eprintln!("{line} → {}", out.display());
    }
    Ok(())
}

/// One progress bar across the stages: each stage's share of the bar is its expected cost.
struct Bar {
    bar: indicatif::ProgressBar,
    state: Mutex<Option<Stage>>,
}

impl Bar {
    fn new(quiet: bool) -> Result<Bar> {
        let bar = if quiet || !std::io::stderr().is_terminal() {
            indicatif::ProgressBar::hidden()
        } else {
            let b = indicatif::ProgressBar::new(0);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{prefix:>11} [{bar:40}] {pos}/{len} {msg} ({elapsed}, ~{eta} left)",
                )
                .map_err(|e| anyhow!("{e}"))?
                .progress_chars("=> "),
            );
            b
        };
        Ok(Bar {
            bar,
            state: Mutex::new(None),
        })
    }

    fn update(&self, p: Progress) {
        let mut s = self.state.lock().unwrap_or_else(|e| e.into_inner());
        if *s != Some(p.stage) {
            *s = Some(p.stage);
            // A new stage: count and clock from zero, so neither the previous stage's count
            // (16/15) nor its rate (the time estimate) carries over.
            self.bar.reset();
            self.bar.set_prefix(p.stage.as_str());
            self.bar.set_length(p.total as u64);
            self.bar.set_message(match p.stage {
                Stage::Models => "head resistance matrices",
                Stage::Frame => "the normal cell's axis",
                Stage::Swim => "17 s free swimming",
                Stage::Predict => "polynomial + screw",
                Stage::Population => "noisy populations",
                Stage::Direct => "direct check of the screw",
                Stage::LoadResponse => "elastohydrodynamic load response",
                Stage::Score => "Table 1",
                Stage::Sensitivity => "conclusions under the variants",
            });
        }
        self.bar.set_position(p.done.min(p.total) as u64);
    }

    fn stage(&self, name: &'static str, total: u64) {
        let mut s = self.state.lock().unwrap_or_else(|e| e.into_inner());
        *s = None;
        self.bar.reset();
        self.bar.set_prefix(name);
        self.bar.set_length(total);
        self.bar.set_message("");
    }

    fn inc(&self) {
        self.bar.inc(1);
    }
}

fn execute(a: &Args, cfg: &StudyConfig, dir: &Path) -> Result<String> {
    let t_start = Instant::now();
    let bar = Bar::new(a.quiet)?;
    let study = run_study(cfg, &|p| bar.update(p)).map_err(|e| anyhow!("{e}"))?;
    let mut timings: Timings = study
        .timings
        .iter()
        .map(|(s, t)| (s.as_str().to_string(), *t))
        .collect();

    let t = Instant::now();
    tables::write_table1(dir, &study).context("table1")?;
    tables::write_csvs(dir, &study).context("CSV output")?;
    timings.push(("tables".into(), t.elapsed().as_secs_f64()));

    let t = Instant::now();
    bar.stage("figures", figures::FIGURES as u64);
    let figs = figures::write_figures(dir, &study, cfg, &|| bar.inc())?;
    timings.push(("figures".into(), t.elapsed().as_secs_f64()));

    let mut videos = Vec::new();
    if !a.no_videos {
        let t = Instant::now();
        bar.stage("videos", figures::VIDEOS as u64);
        videos = figures::write_videos(dir, &study, &|| bar.inc())?;
        let opts = crate::export::viewer::ViewerOptions::default();
        let scene = crate::export::viewer::study_scene(&study, &opts)?;
        crate::export::viewer::write(&dir.join("viewer.html"), &scene).context("viewer.html")?;
        timings.push(("videos".into(), t.elapsed().as_secs_f64()));
    }
    bar.bar.finish_and_clear();
    timings.push(("total".into(), t_start.elapsed().as_secs_f64()));
    report::write_report(dir, &study, cfg, a, &figs, &videos, &timings)?;
    report::write_summary(dir, &study, cfg, a, &timings)?;
    let normal = &study.models[study.normal];
    Ok(format!(
        "study of {} models in {:.1} s: normal cell {:.1} µm/s; {}",
        study.models.len(),
        t_start.elapsed().as_secs_f64(),
        normal.measures.linear_velocity_um_s,
        report::best_reach_phrase(&study.table1, cfg.target_distance_m * 1e6)
    ))
}
