//! `spermsim run CONFIG --out DIR`: swim one cell (free or clamped) and write its trajectory,
//! flagellum snapshots, outcome measures, head-path figure and an animated GIF.
//!
//! Everything is written into a temporary directory next to DIR and renamed at the end, so a
//! failed or interrupted run never leaves an output directory that looks complete.

use super::beat::read_waveform_csv;
use super::run_config::{CellFile, CellPreset, CellScales, InlineCell, RunConfig, EXAMPLE_CONFIG};
use crate::export::output_dir::OutputDir;
use crate::export::viewer;
use crate::input::{load_preset, parse_toml};
use crate::plot::{self, Curve3, Projection};
use anyhow::{anyhow, bail, Context, Result};
use clap::Parser;
use glam::DVec3;
use serde::Serialize;
use spermsim::analysis::casa::{measure_continuous, CasaOptions, CasaOutcome, View};
use spermsim::beat::MeasuredWaveform;
use spermsim::hydro::StokesletParams;
use spermsim::limits;
use spermsim::scenario::BeatConfig;
use spermsim::scenario::{BeatSource, Scenario, ScenarioSpec};
use spermsim::scenario::{Outcome, SwimPath};
use spermsim::swim::bounded::{BoundedOptions, BoundedRun};
use spermsim::swim::{Mode, Pose, Screw, SwimMeasures, Swimmer, Trajectory};
use spermsim::CellParams;
use std::io::{BufWriter, IsTerminal, Write};
use std::path::{Path, PathBuf};

/// Arguments of `spermsim run`.
#[derive(Debug, Parser)]
#[command(
    override_usage = "spermsim run <CONFIG> --out <DIR> [--quiet] [--force]\n       \
                            spermsim run --example-config"
)]
pub struct Args {
    /// Run config (TOML; required); see `--example-config` and docs/config.md.
    #[arg(required_unless_present = "example_config", value_name = "CONFIG")]
    pub config: Option<PathBuf>,
    /// Output directory (required; created; a previous `spermsim run` output in it is
    /// replaced, any other non-empty directory is refused without `--force`). Only the files
    /// spermsim writes are ever replaced: every other file and folder in it is kept.
    #[arg(long, required_unless_present = "example_config", value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Print a commented example config and exit.
    #[arg(long)]
    pub example_config: bool,
    /// Write into `--out` even if it is not a previous `spermsim run` output. spermsim's
    /// files replace same-named files; every other file and folder in it is kept, and a
    /// file, link or device at `--out` is never replaced.
    #[arg(long)]
    pub force: bool,
}

/// The config with every default filled in and the cell resolved: `summary.json`'s `config`.
#[derive(Debug, Serialize)]
pub struct ResolvedConfig {
    /// The cell.
    pub cell: CellParams,
    /// Where the cell came from (`preset A`, a file, `inline`), with its modifiers.
    pub cell_source: String,
    /// `[cell] head_scale`, `tail_scale` (already applied to `cell`).
    pub cell_scales: CellScales,
    /// The beat.
    pub beat: BeatConfig,
    /// The `[head]` table.
    pub head: super::run_config::HeadSection,
    /// Resolved viscosity (Pa·s).
    pub viscosity_pa_s: f64,
    /// The `[fluid]` table as given.
    pub fluid: super::run_config::FluidSection,
    /// The `[hydro]` table.
    pub hydro: super::run_config::HydroSection,
    /// The `[run]` table.
    pub run: super::run_config::RunSection,
    /// The `[output]` table.
    pub output: super::run_config::OutputSection,
    /// The `[casa]` table.
    pub casa: CasaOptions,
    /// The `[boundary]` table.
    pub boundary: super::run_config::BoundarySection,
}

/// `summary.json`.
#[derive(Debug, Serialize)]
pub struct Summary {
    /// spermsim version.
    pub spermsim_version: &'static str,
    /// Seed of the run.
    pub seed: u64,
    /// The full resolved config.
    pub config: ResolvedConfig,
    /// Outcome measures (paper §5; docs/swimming.md). Free space only: near walls there is no
    /// periodic swimming state they describe (see `boundary`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub measures: Option<SwimMeasures>,
    /// CASA measures of the x–y projection (what a microscope sees) at the CASA frame rate.
    pub casa: CasaOutcome,
    /// CASA measures of the 3D track.
    pub casa_3d: CasaOutcome,
    /// Screw motion per beat period (axis, pitch, radius, progression speed). Free space only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub screw: Option<Screw>,
    /// The run near walls (`[boundary]` kind wall or channel): heights, pitch, contact.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub boundary: Option<BoundaryBlock>,
    /// Beat period (s), time step (s), steps, duration simulated (s).
    pub period_s: f64,
    /// Time step (s).
    pub step_s: f64,
    /// Duration simulated (s), a whole number of steps.
    pub duration_s: f64,
    /// Pivot in the body frame (µm), clamped mode.
    pub pivot_um: Option<[f64; 3]>,
    /// The discretisation chosen from `[hydro] tolerance` (or given) and the error estimate it
    /// rests on (docs/hydrodynamics.md, "Accuracy-driven defaults").
    pub discretisation: spermsim::scenario::discretisation::Record,
    /// Warnings about the input.
    pub warnings: Vec<String>,
}

/// `summary.json`'s `boundary` block: the near-wall run (docs/boundaries.md).
#[derive(Debug, Clone, Serialize)]
pub struct BoundaryBlock {
    /// `wall` or `channel`.
    pub kind: &'static str,
    /// Height of the (lower) wall (µm).
    pub wall_z_um: f64,
    /// Depth of a channel (µm).
    pub depth_um: Option<f64>,
    /// Smallest gap between any surface point of the cell and a wall, over every stage of
    /// every accepted step (µm).
    pub min_gap_um: f64,
    /// Time-averaged height of the head centroid above the (lower) wall (µm).
    pub mean_height_um: f64,
    /// Final height (µm).
    pub final_height_um: f64,
    /// Time-averaged pitch of the head axis to the wall plane (degrees, positive away from the
    /// lower wall).
    pub mean_pitch_deg: f64,
    /// Final pitch (degrees).
    pub final_pitch_deg: f64,
    /// Time the head centroid spent within 5 µm of a wall (s).
    pub time_within_5_um_s: f64,
    /// Whether the head centroid ends farther than 60 µm from every wall.
    pub escaped: bool,
    /// Accepted steps of the Dormand–Prince 5(4) driver.
    pub steps: usize,
    /// Rejected steps (error too large, or a stage touching a wall).
    pub rejected_steps: usize,
    /// Mobility solves.
    pub mobility_solves: usize,
    /// Local error tolerance per step (µm).
    pub tolerance_um: f64,
}

/// Everything needed to run, built from a config: the resolved config and the library's
/// scenario (beat, hydrodynamics, head, placement, mass, mode, run parameters).
pub struct Setup {
    /// Resolved config.
    pub resolved: ResolvedConfig,
    /// The assembled model.
    pub scenario: Scenario,
}

/// Entry point: `--out` is checked before any work, the results are staged and committed
/// only when complete.
pub fn run(args: &Args) -> Result<()> {
    if args.example_config {
        return crate::stdout::print(EXAMPLE_CONFIG);
    }
    let config = args.config.as_deref().expect("clap requires CONFIG");
    let out = args.out.as_deref().expect("clap requires --out");
    let staged = OutputDir::prepare(out, "run", args.force)?;
    let setup = load(config)?;
    let summary = execute(&setup, staged.path(), args.quiet)?;
    staged.commit()?;
    for w in &summary.warnings {
        eprintln!("warning: {w}");
    }
    if !args.quiet {
        if let Some(b) = &summary.boundary {
            eprintln!(
                "{}: near a {} — height {:.2} µm at the end (mean {:.2}), pitch {:.1}°, {:.2} s \
                 within 5 µm of a wall, closest gap {:.3} µm → {}",
                setup.resolved.cell.name,
                b.kind,
                b.final_height_um,
                b.mean_height_um,
                b.final_pitch_deg,
                b.time_within_5_um_s,
                b.min_gap_um,
                out.display()
            );
        }
    }
    if let (false, Some(m)) = (args.quiet, &summary.measures) {
        eprintln!(
            "{}: {:.2} µm/s forward, roll {:.2} Hz, amplitude {:.2} µm swimming frame \
             ({:.2} µm head frame), side-to-side {:.2} µm → {}",
            setup.resolved.cell.name,
            m.linear_velocity_um_s,
            m.head_rotation_frequency_hz,
            m.max_amplitude_swimming_frame_um,
            m.max_amplitude_um,
            m.side_to_side_um,
            out.display()
        );
    }
    Ok(())
}

/// serde reports an unknown key of the internally tagged `[beat]` table at the table's start;
/// point at the line of the key itself.
fn locate_unknown_field(e: anyhow::Error, text: &str, path: &Path) -> anyhow::Error {
    let msg = e.to_string();
    let Some(rest) = msg.split("unknown field `").nth(1) else {
        return e;
    };
    let key = rest.split('`').next().unwrap_or("");
    let mut table = String::new();
    for (i, l) in text.lines().enumerate() {
        let l = l.trim();
        if l.starts_with('[') {
            table = l.trim_matches(|c| c == '[' || c == ']').to_string();
        } else if l
            .strip_prefix(key)
            .is_some_and(|r| r.trim_start().starts_with('='))
        {
            let why = msg.rsplit_once(": ").map_or(msg.as_str(), |(_, w)| w);
            return anyhow!(
                "{}, line {}, key `{table}.{key}`: {why}",
                path.display(),
                i + 1
            );
        }
    }
    e
}

/// Where the cell of a run config came from, for locating errors in its keys.
enum CellOrigin<'a> {
    /// A preset: its keys have no line.
    Preset,
    /// A cell file: its keys are in that file.
    File(PathBuf, String),
    /// Inline `[cell]` tables of the config: its keys are `cell.*` there.
    Inline(&'a str),
}

/// Tables of a cell file (the first segment of a `CellParams` field).
const CELL_TABLES: [&str; 7] = [
    "name",
    "head",
    "midpiece",
    "principal_piece",
    "terminal_piece",
    "axoneme",
    "density",
];

/// Turn a library error of the scenario into one line naming the file, line and the key the
/// user wrote: keys of the cell are found in the cell's own source, the others in the config;
/// a key the config does not spell out (a default) is located at its table's header.
fn locate_scenario_error(
    e: spermsim::Error,
    text: &str,
    path: &Path,
    origin: &CellOrigin<'_>,
) -> anyhow::Error {
    if let spermsim::Error::InvalidParameter { field, .. } = &e {
        let first = field.split(['.', '[']).next().unwrap_or("");
        // `[head]` of a run config (how the head's resistance is obtained) shares its name with
        // the cell's `[head]` table (its dimensions).
        let run_head =
            ["head.resistance", "head.radius_um", "head.semi_axes_um"].contains(&field.as_str());
        if CELL_TABLES.contains(&first) && !run_head {
            return match origin {
                CellOrigin::Preset => anyhow!("{}: [cell]: {e}", path.display()),
                CellOrigin::File(p, t) => crate::input::located(e, t, p).context(format!(
                    "{}, line {}, key `cell.file`",
                    path.display(),
                    crate::input::locate_key(text, "cell.file").unwrap_or(1)
                )),
                CellOrigin::Inline(t) => {
                    let spermsim::Error::InvalidParameter { field, value, why } = e else {
                        unreachable!()
                    };
                    crate::input::located(
                        spermsim::Error::InvalidParameter {
                            field: format!("cell.{field}"),
                            value,
                            why,
                        },
                        t,
                        path,
                    )
                }
            };
        }
        let line = crate::input::locate_key(text, field).or_else(|| {
            let table = field.split('.').next().unwrap_or("");
            crate::input::locate_table(text, table)
        });
        return match line {
            Some(l) => anyhow!("{}, line {l}: {e}", path.display()),
            None => anyhow!("{}: {e}", path.display()),
        };
    }
    anyhow!("{}: {e}", path.display())
}

/// The `[cell]` table `t` of a preset or file form (`form` is its defining key) as `T`; a wrong
/// type or an unknown key is located at its own line. Integer scale factors (`head_scale = 2`)
/// are read as numbers.
fn cell_form<T: serde::de::DeserializeOwned>(
    t: &toml::Table,
    text: &str,
    path: &Path,
    form: &str,
) -> Result<T> {
    let mut t = t.clone();
    for key in ["head_scale", "tail_scale"] {
        if let Some(toml::Value::Integer(i)) = t.get(key) {
            let v = *i as f64;
            t.insert(key.to_string(), toml::Value::Float(v));
        }
    }
    let at = |key: &str| crate::input::locate_key(text, &format!("cell.{key}"));
    toml::Value::Table(t.clone())
        .try_into()
        .map_err(|e: toml::de::Error| {
            let msg = e.message().to_string();
            let key = msg
                .split("unknown field `")
                .nth(1)
                .and_then(|r| r.split('`').next())
                .map(str::to_string)
                .or_else(|| {
                    ["head_scale", "tail_scale", form]
                        .into_iter()
                        .find(|k| {
                            t.get(*k)
                                .is_some_and(|v| !(v.is_float() || (*k == form && v.is_str())))
                        })
                        .map(str::to_string)
                })
                .unwrap_or_else(|| form.to_string());
            let line = at(&key).or_else(|| at(form)).unwrap_or(1);
            anyhow!(
                "{}, line {line}, key `cell.{key}`: {}",
                path.display(),
                msg.lines().next().unwrap_or("")
            )
        })
}

/// Read and check a config; assemble its scenario (beat, hydrodynamics, head) with the library's
/// [`Scenario::build`], the one assembly `run`, the study and sweeps share.
pub fn load(path: &Path) -> Result<Setup> {
    let text = crate::input::read_config_text(path, "run config")?;
    let cfg: RunConfig =
        parse_toml(&text, path).map_err(|e| locate_unknown_field(e, &text, path))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let at = |key: &str| crate::input::locate_key(&text, key).unwrap_or(0);

    // [cell]: a preset, a file or inline tables, then the morphology modifiers.
    let (cell, cell_source, scales, origin) = match &cfg.cell {
        None => (
            load_preset("A")?,
            "preset A (default)".to_string(),
            CellScales::default(),
            CellOrigin::Preset,
        ),
        Some(t) if t.contains_key("preset") => {
            let c: CellPreset = cell_form(t, &text, path, "preset")?;
            let cell = load_preset(&c.preset).with_context(|| {
                format!(
                    "{}, line {}, key `cell.preset`",
                    path.display(),
                    at("cell.preset")
                )
            })?;
            (
                cell,
                format!("preset {}", c.preset),
                CellScales {
                    head_scale: c.head_scale,
                    tail_scale: c.tail_scale,
                },
                CellOrigin::Preset,
            )
        }
        Some(t) if t.contains_key("file") => {
            let c: CellFile = cell_form(t, &text, path, "file")?;
            let f = dir.join(&c.file);
            let cell_text = crate::input::read_config_text(&f, "cell file").with_context(|| {
                format!(
                    "{}, line {}, key `cell.file`",
                    path.display(),
                    at("cell.file")
                )
            })?;
            let cell = crate::input::cell_from_text(&cell_text, &f).with_context(|| {
                format!(
                    "{}, line {}, key `cell.file`",
                    path.display(),
                    at("cell.file")
                )
            })?;
            (
                cell,
                format!("file {}", c.file),
                CellScales {
                    head_scale: c.head_scale,
                    tail_scale: c.tail_scale,
                },
                CellOrigin::File(f, cell_text),
            )
        }
        Some(t) => {
            for key in ["head_scale", "tail_scale"] {
                if t.contains_key(key) {
                    bail!(
                        "{}, line {}, key `cell.{key}`: applies to a preset or file cell; an \
                         inline cell gives its dimensions directly",
                        path.display(),
                        at(&format!("cell.{key}"))
                    );
                }
            }
            let c: InlineCell = parse_toml(&text, path)?;
            (
                c.cell,
                "inline".to_string(),
                CellScales::default(),
                CellOrigin::Inline(&text),
            )
        }
    };
    let lib = |e: spermsim::Error| locate_scenario_error(e, &text, path, &origin);
    cell.validate().map_err(lib)?;
    let cell = scales.apply(&cell).map_err(lib)?;
    let cell_source = if scales.is_identity() {
        cell_source
    } else {
        format!(
            "{cell_source}, head ×{}, tail ×{}",
            scales.head_scale.unwrap_or(1.0),
            scales.tail_scale.unwrap_or(1.0)
        )
    };

    // [fluid]
    let mu = cfg.fluid.viscosity_pa_s().map_err(lib)?;

    // [beat]
    let beat_cfg = cfg.beat.clone().unwrap_or_default();
    let beat = match &beat_cfg {
        BeatConfig::WaveformCsv(w) => {
            let csv = dir.join(&w.path);
            if !csv.is_file() {
                bail!(
                    "{}, line {}, key `beat.path`: waveform file {} does not exist",
                    path.display(),
                    at("beat.path"),
                    csv.display()
                );
            }
            let rows = read_waveform_csv(&csv)?;
            BeatSource::Measured(Box::new(
                MeasuredWaveform::from_rows(&rows, w.period_s).map_err(|e| match e {
                    spermsim::Error::InvalidData { line: 0, why } => {
                        anyhow!("{}: {why}", csv.display())
                    }
                    spermsim::Error::InvalidData { line, why } => {
                        anyhow!("{}, line {line}: {why}", csv.display())
                    }
                    other => lib(other),
                })?,
            ))
        }
        c => BeatSource::Config(c.clone()),
    };

    let spec = ScenarioSpec {
        cell: cell.clone(),
        beat,
        head: cfg.head.clone(),
        viscosity_pa_s: mu,
        hydro: cfg.hydro.clone(),
        stokeslet: StokesletParams::default(),
        run: cfg.run.clone(),
        boundary: cfg.boundary.boundary().map_err(lib)?,
    };
    let scenario = Scenario::build(&spec).map_err(lib)?;

    // [output] and [casa]: the counts they imply, before any work.
    let o = &cfg.output;
    let duration = cfg.run.duration_s;
    if !(o.snapshot_rate_hz.is_finite() && o.snapshot_rate_hz > 0.0) {
        return Err(lib(spermsim::Error::param(
            "output.snapshot_rate_hz",
            o.snapshot_rate_hz,
            "must be a positive rate (Hz)",
        )));
    }
    let nodes = scenario.beat.arclengths().len() as f64;
    let snapshot_rows = (duration * o.snapshot_rate_hz).floor() * nodes;
    limits::SNAPSHOT_ROWS
        .check("output.snapshot_rate_hz", o.snapshot_rate_hz, snapshot_rows)
        .map_err(lib)?;
    if o.gif_frames == 0 {
        return Err(lib(spermsim::Error::param(
            "output.gif_frames",
            0,
            "at least one frame",
        )));
    }
    limits::GIF_FRAMES
        .check_value("output.gif_frames", o.gif_frames as f64)
        .map_err(lib)?;
    cfg.casa.validate().map_err(lib)?;
    limits::CASA_FRAMES
        .check(
            "casa.frame_rate_hz",
            cfg.casa.frame_rate_hz,
            duration * cfg.casa.frame_rate_hz,
        )
        .map_err(lib)?;

    Ok(Setup {
        resolved: ResolvedConfig {
            cell,
            cell_source,
            cell_scales: scales,
            beat: beat_cfg,
            head: cfg.head.clone(),
            viscosity_pa_s: mu,
            fluid: cfg.fluid.clone(),
            hydro: cfg.hydro.clone(),
            run: cfg.run.clone(),
            output: cfg.output.clone(),
            casa: cfg.casa.clone(),
            boundary: cfg.boundary.clone(),
        },
        scenario,
    })
}

/// Run the simulation ([`Scenario::simulate`]: the integrator, the measures and the warnings
/// are the library's) and write every file into `dir`.
pub fn execute(setup: &Setup, dir: &Path, quiet: bool) -> Result<Summary> {
    let sc = &setup.scenario;
    let bar = progress_bar(quiet)?;
    let outcome = sc
        .simulate(&mut |f| bar.set_position((f * 1000.0) as u64))
        .map_err(|e| anyhow!("{e}"))?;
    bar.finish_and_clear();
    match &outcome.path {
        SwimPath::Periodic(traj) => write_free(setup, dir, traj, &outcome),
        SwimPath::Bounded { run, options, .. } => write_bounded(setup, dir, run, options, &outcome),
    }
}

/// The outputs of a run in unbounded fluid.
fn write_free(setup: &Setup, dir: &Path, traj: &Trajectory, outcome: &Outcome) -> Result<Summary> {
    let sc = &setup.scenario;
    let cell = &setup.resolved.cell;
    let swimmer = sc.swimmer(sc.mode).map_err(|e| anyhow!("{e}"))?;
    let path = Track {
        t: &traj.t,
        poses: &traj.poses,
    };
    write_trajectory(
        &dir.join("trajectory.csv"),
        &path,
        |k| traj.lab_velocity(k),
        |k| traj.instant(k).angular_velocity,
    )?;
    let snaps = snapshot_indices(&path, setup.resolved.output.snapshot_rate_hz);
    write_snapshots(&dir.join("snapshots.csv"), &swimmer, &path, &snaps)?;
    if setup.resolved.output.figures {
        write_head_path(dir, &path, &cell.name)?;
    }
    if setup.resolved.output.gif {
        write_gif(dir, &swimmer, &path, setup, "free swimming")?;
    }
    let pos: Vec<DVec3> = traj.poses.iter().map(|p| p.position).collect();
    let opts = &setup.resolved.casa;
    let casa =
        measure_continuous(&traj.t, &pos, opts, View::Xy).map_err(|e| anyhow!("CASA: {e}"))?;
    if setup.resolved.output.viewer {
        let measures = viewer::swim_measures(outcome.measures.as_ref(), casa.measured());
        write_viewer(dir, setup, &path, measures)?;
    }
    let casa_3d =
        measure_continuous(&traj.t, &pos, opts, View::ThreeD).map_err(|e| anyhow!("CASA: {e}"))?;
    let pivot_um = match sc.mode {
        Mode::Clamped { pivot } => Some((pivot * 1e6).to_array()),
        _ => None,
    };
    let summary = Summary {
        spermsim_version: env!("CARGO_PKG_VERSION"),
        seed: setup.resolved.run.seed,
        config: clone_resolved(&setup.resolved),
        measures: outcome.measures,
        casa,
        casa_3d,
        screw: Some(traj.screw),
        boundary: None,
        period_s: traj.period_s,
        step_s: traj.step_s,
        duration_s: traj.duration_s(),
        pivot_um,
        discretisation: outcome.discretisation.clone(),
        warnings: outcome.warnings.clone(),
    };
    write_summary(dir, &summary)?;
    Ok(summary)
}

/// The progress bar of a run (hidden when quiet or not on a terminal).
fn progress_bar(quiet: bool) -> Result<indicatif::ProgressBar> {
    Ok(if quiet || !std::io::stderr().is_terminal() {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::new(1000);
        b.set_style(
            indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {percent}% ({eta})")
                .map_err(|e| anyhow!("{e}"))?,
        );
        b.set_message("swimming");
        b
    })
}

fn write_summary(dir: &Path, summary: &Summary) -> Result<()> {
    let f = std::fs::File::create(dir.join("summary.json"))
        .with_context(|| format!("cannot write {}", dir.join("summary.json").display()))?;
    serde_json::to_writer_pretty(BufWriter::new(f), summary)?;
    Ok(())
}

/// The outputs of a run near walls (the error-controlled 6-DOF driver instead of the period
/// cache): the same trajectory columns, the `boundary` block, height and pitch figures and the
/// path seen from above; CASA of the (x, y) projection as a chamber records it.
fn write_bounded(
    setup: &Setup,
    dir: &Path,
    run: &BoundedRun,
    opts: &BoundedOptions,
    outcome: &Outcome,
) -> Result<Summary> {
    let sc = &setup.scenario;
    let cell = &setup.resolved.cell;
    let swimmer = sc.swimmer(Mode::Free).map_err(|e| anyhow!("{e}"))?;
    let path = Track {
        t: &run.t,
        poses: &run.poses,
    };
    write_trajectory(
        &dir.join("trajectory.csv"),
        &path,
        |k| run.velocity[k],
        |k| run.angular_velocity[k],
    )?;
    let snaps = snapshot_indices(&path, setup.resolved.output.snapshot_rate_hz);
    write_snapshots(&dir.join("snapshots.csv"), &swimmer, &path, &snaps)?;
    if setup.resolved.output.figures {
        write_head_path(dir, &path, &cell.name)?;
        write_wall_figures(dir, run, setup)?;
    }
    if setup.resolved.output.gif {
        write_gif(dir, &swimmer, &path, setup, "near a wall, seen from above")?;
    }
    let pos: Vec<DVec3> = run.poses.iter().map(|p| p.position).collect();
    let copts = &setup.resolved.casa;
    let casa =
        measure_continuous(&run.t, &pos, copts, View::Xy).map_err(|e| anyhow!("CASA: {e}"))?;
    if setup.resolved.output.viewer {
        write_viewer(
            dir,
            setup,
            &path,
            viewer::swim_measures(None, casa.measured()),
        )?;
    }
    let casa_3d =
        measure_continuous(&run.t, &pos, copts, View::ThreeD).map_err(|e| anyhow!("CASA: {e}"))?;
    let s = &run.summary;
    let (wall_z_um, depth_um) = match sc.boundary {
        spermsim::hydro::Boundary::Wall { z_m } => (z_m * 1e6, None),
        spermsim::hydro::Boundary::Channel { z_m, depth_m } => (z_m * 1e6, Some(depth_m * 1e6)),
        spermsim::hydro::Boundary::None => unreachable!("checked by execute"),
    };
    let boundary = BoundaryBlock {
        kind: setup.resolved.boundary.kind.as_str(),
        wall_z_um,
        depth_um,
        min_gap_um: s.min_gap_m * 1e6,
        mean_height_um: s.mean_height_m * 1e6,
        final_height_um: s.final_height_m * 1e6,
        mean_pitch_deg: s.mean_pitch_deg,
        final_pitch_deg: s.final_pitch_deg,
        time_within_5_um_s: s.time_near_wall_s,
        escaped: s.escaped,
        steps: run.steps,
        rejected_steps: run.rejected,
        mobility_solves: run.evaluations,
        tolerance_um: opts.tolerance_m * 1e6,
    };
    let summary = Summary {
        spermsim_version: env!("CARGO_PKG_VERSION"),
        seed: setup.resolved.run.seed,
        config: clone_resolved(&setup.resolved),
        measures: None,
        casa,
        casa_3d,
        screw: None,
        boundary: Some(boundary),
        period_s: outcome.period_s(),
        step_s: outcome.step_s(),
        duration_s: outcome.duration_s(),
        pivot_um: None,
        discretisation: outcome.discretisation.clone(),
        warnings: outcome.warnings.clone(),
    };
    write_summary(dir, &summary)?;
    Ok(summary)
}

/// viewer.html: the run as an interactive 3D page, from the swim in memory (the flagellum over
/// one body-frame period posed by the head).
fn write_viewer(
    dir: &Path,
    setup: &Setup,
    path: &Track<'_>,
    measures: Vec<(String, String)>,
) -> Result<()> {
    let sc = &setup.scenario;
    let cell = &setup.resolved.cell;
    let opts = viewer::ViewerOptions::default();
    let model = viewer::ViewerModel::from_swim(
        &cell.name, &cell.name, sc, path.t, path.poses, measures, &opts,
    )?;
    let duration = path.t.last().copied().unwrap_or(0.0);
    let scene = viewer::ViewerScene {
        title: format!("{}: {duration:.1} s of swimming", cell.name),
        note: format!(
            "The flagellum over one body-frame beat period posed by the head ({} poses per \
             period).",
            opts.poses_per_period
        ),
        walls_z_um: crate::commands::view::walls(&setup.resolved.boundary),
        spacing_um: 0.0,
        models: vec![model],
    };
    viewer::write(&dir.join("viewer.html"), &scene)
}

/// height.png/svg, pitch.png/svg (against time) and path_from_above.png/svg (the x–y path as a
/// microscope over the wall sees it).
fn write_wall_figures(dir: &Path, run: &BoundedRun, setup: &Setup) -> Result<()> {
    let name = &setup.resolved.cell.name;
    let thin = |v: &[f64]| -> Vec<(f64, f64)> {
        let stride = (run.t.len() / 20_000).max(1);
        run.t
            .iter()
            .zip(v)
            .step_by(stride)
            .map(|(t, y)| (*t, *y))
            .collect()
    };
    let h_um: Vec<f64> = run.height_m.iter().map(|h| h * 1e6).collect();
    plot::line_plot(
        &dir.join("height"),
        &format!(
            "Fig. {}: {name}, height of the head centroid above the wall",
            plot::captions::number("height")
        ),
        "t (s)",
        "height (µm)",
        &[plot::Series2::line("head centroid", thin(&h_um))],
    )
    .map_err(|e| anyhow!("height figure: {e}"))?;
    plot::line_plot(
        &dir.join("pitch"),
        &format!(
            "Fig. {}: {name}, pitch of the head axis to the wall",
            plot::captions::number("pitch")
        ),
        "t (s)",
        "pitch (°, + away from the wall)",
        &[plot::Series2::line("head axis", thin(&run.pitch_deg))],
    )
    .map_err(|e| anyhow!("pitch figure: {e}"))?;
    let track = Track {
        t: &run.t,
        poses: &run.poses,
    };
    plot::projections(
        &dir.join("path_from_above"),
        &format!(
            "Fig. {}: {name}, path seen from above, {:.1} s",
            plot::captions::number("path_from_above"),
            run.t.last().unwrap_or(&0.0)
        ),
        ["x (µm)", "y (µm)", "z (µm)"],
        &[Curve3::new("head centroid", head_path_points(&track))],
        &[Projection::Xy],
        true,
    )
    .map_err(|e| anyhow!("path figure: {e}"))?;
    Ok(())
}

/// A sampled path: times and poses (free-space trajectory or a run near walls).
struct Track<'a> {
    t: &'a [f64],
    poses: &'a [Pose],
}

fn clone_resolved(r: &ResolvedConfig) -> ResolvedConfig {
    ResolvedConfig {
        cell: r.cell.clone(),
        cell_source: r.cell_source.clone(),
        cell_scales: r.cell_scales,
        beat: r.beat.clone(),
        head: r.head.clone(),
        viscosity_pa_s: r.viscosity_pa_s,
        fluid: r.fluid.clone(),
        hydro: r.hydro.clone(),
        run: r.run.clone(),
        output: r.output.clone(),
        casa: r.casa.clone(),
        boundary: r.boundary.clone(),
    }
}

fn write_trajectory(
    path: &Path,
    track: &Track<'_>,
    velocity: impl Fn(usize) -> DVec3,
    angular_velocity: impl Fn(usize) -> DVec3,
) -> Result<()> {
    let f =
        std::fs::File::create(path).with_context(|| format!("cannot write {}", path.display()))?;
    let mut w = BufWriter::new(f);
    writeln!(
        w,
        "t_s,x_um,y_um,z_um,qw,qx,qy,qz,vx_um_s,vy_um_s,vz_um_s,wx_rad_s,wy_rad_s,wz_rad_s"
    )?;
    for (k, p) in track.poses.iter().enumerate() {
        let x = p.position * 1e6;
        let q = p.orientation;
        let v = velocity(k) * 1e6;
        let om = angular_velocity(k);
        writeln!(
            w,
            "{:.9},{:.6},{:.6},{:.6},{:.9},{:.9},{:.9},{:.9},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}",
            track.t[k], x.x, x.y, x.z, q.w, q.x, q.y, q.z, v.x, v.y, v.z, om.x, om.y, om.z
        )?;
    }
    w.flush()?;
    Ok(())
}

/// Sample indices at `rate` Hz (nearest step), first sample included.
fn snapshot_indices(traj: &Track<'_>, rate: f64) -> Vec<usize> {
    let n = traj.poses.len();
    let step = if n > 1 { traj.t[1] - traj.t[0] } else { 1.0 };
    let mut out: Vec<usize> = Vec::new();
    let mut j = 0usize;
    loop {
        let k = ((j as f64 / rate) / step).round() as usize;
        if k >= n {
            break;
        }
        if out.last() != Some(&k) {
            out.push(k);
        }
        j += 1;
    }
    out
}

fn lab_centreline(swimmer: &Swimmer<'_>, traj: &Track<'_>, k: usize) -> Vec<DVec3> {
    let mut st = swimmer.beat().new_state();
    let pose = traj.poses[k];
    swimmer
        .centreline(traj.t[k], &mut st)
        .into_iter()
        .map(|x| pose.apply(x))
        .collect()
}

fn write_snapshots(
    path: &Path,
    swimmer: &Swimmer<'_>,
    traj: &Track<'_>,
    idx: &[usize],
) -> Result<()> {
    let f =
        std::fs::File::create(path).with_context(|| format!("cannot write {}", path.display()))?;
    let mut w = BufWriter::new(f);
    writeln!(w, "t_s,s_um,x_um,y_um,z_um")?;
    let s = swimmer.beat().arclengths();
    for &k in idx {
        for (si, x) in s.iter().zip(lab_centreline(swimmer, traj, k)) {
            let x = x * 1e6;
            writeln!(
                w,
                "{:.9},{:.4},{:.6},{:.6},{:.6}",
                traj.t[k],
                si * 1e6,
                x.x,
                x.y,
                x.z
            )?;
        }
    }
    w.flush()?;
    Ok(())
}

fn head_path_points(traj: &Track<'_>) -> Vec<[f64; 3]> {
    let stride = (traj.poses.len() / 20_000).max(1);
    traj.poses
        .iter()
        .step_by(stride)
        .map(|p| (p.position * 1e6).to_array())
        .collect()
}

fn write_head_path(dir: &Path, traj: &Track<'_>, name: &str) -> Result<()> {
    let curve = Curve3::new("head centroid", head_path_points(traj));
    plot::projections_3d(
        &dir.join("head_path"),
        &format!(
            "Fig. {}: {name}, head path, {:.1} s",
            plot::captions::number("head_path"),
            traj.t.last().copied().unwrap_or(0.0)
        ),
        ["x (µm)", "y (µm)", "z (µm)"],
        &[curve],
    )
    .map_err(|e| anyhow!("head path figure: {e}"))?;
    Ok(())
}

fn write_gif(
    dir: &Path,
    swimmer: &Swimmer<'_>,
    traj: &Track<'_>,
    setup: &Setup,
    what: &str,
) -> Result<()> {
    let n = traj.poses.len();
    let frames_n = setup.resolved.output.gif_frames.min(n);
    let path_pts = head_path_points(traj);
    let mut frames = Vec::with_capacity(frames_n);
    let mut captions = Vec::with_capacity(frames_n);
    for f in 0..frames_n {
        let k = if frames_n > 1 {
            f * (n - 1) / (frames_n - 1)
        } else {
            0
        };
        let pose = traj.poses[k];
        let flag: Vec<[f64; 3]> = lab_centreline(swimmer, traj, k)
            .into_iter()
            .map(|x| (x * 1e6).to_array())
            .collect();
        let upto = (path_pts.len() * k / (n - 1).max(1)).max(1);
        // The path first, so the flagellum (which trails along it) is drawn on top.
        let mut curves = vec![
            Curve3::new("head path", path_pts[..upto].to_vec()).with_color([170, 170, 170]),
            Curve3::new("flagellum", flag),
        ];
        if !setup.scenario.head_outline.is_empty() {
            curves.push(Curve3::new(
                "head",
                setup
                    .scenario
                    .head_outline
                    .iter()
                    .map(|x| (pose.apply(*x) * 1e6).to_array())
                    .collect(),
            ));
        }
        frames.push(curves);
        captions.push(format!("t = {:.2} s", traj.t[k]));
    }
    plot::animate_gif_captioned(
        &dir.join("swimming.gif"),
        &format!("{}: {what}", setup.resolved.cell.name),
        ["x (µm)", "y (µm)", "z (µm)"],
        &frames,
        &captions,
        Projection::Xy,
        80,
    )
    .map_err(|e| anyhow!("animation: {e}"))?;
    Ok(())
}
