//! `spermsim beat (--preset X | --cell FILE) [--beat FILE] --out DIR`: the flagellar beat of one
//! cell with the head held fixed, over one period.
//!
//! `--beat` is a TOML file with a `[beat]` table (as in run configs; see
//! `spermsim::scenario::BeatConfig`) or directly a waveform CSV (`t_s,s_um,x_um,y_um,z_um`, period
//! inferred as the number of snapshots × their spacing). Without `--beat` the default dynein
//! switch-point model is used. A `[fluid]` table beside `[beat]` sets the fluid as in run
//! configs (`viscosity_pa_s` or `temperature_c`; default saline at 25 °C): the prescribed beats
//! do not feel it, the elastohydrodynamic beat does. The beat is built by the cell's
//! [`spermsim::scenario::Scenario`], as `spermsim run` builds it.
//!
//! Writes into DIR: `waveform.csv` (snapshots over one period, in the import format, so it can
//! be fed back with `--beat`), `beat.json` (`beat_frequency_hz`, `max_amplitude_um`,
//! `flagellar_wavelength_um`, context and warnings) and the plots. DIR is checked before any
//! work ([`crate::export::output_dir`]: written into only when it is empty or a previous
//! `spermsim beat` output, or with `--force`; only spermsim's files are ever replaced), everything is written into a staging sibling and swapped in at
//! the end, so a failed or interrupted run never leaves a complete-looking DIR or loses the
//! previous one. The counts the options imply (snapshots, snapshots × nodes) are checked
//! against [`spermsim::limits`] before the beat is sampled, and the measured beat is checked
//! for plausibility ([`spermsim::swim::sanity`]): warnings go to stderr and `beat.json`.

use crate::export::output_dir::OutputDir;
use crate::input::{cell_from_args, parse_toml};
use anyhow::{anyhow, bail, Context, Result};
use clap::Args;
use serde::{Deserialize, Serialize};
use spermsim::beat::{
    beat_measures, sample_period, BeatModel, MeasuredWaveform, WaveformRow, WaveformSamples,
};
use spermsim::scenario::{BeatConfig, BeatSource, FluidSection, Scenario, ScenarioSpec};
use spermsim::swim::sanity;
use spermsim::{limits, CellParams, Error};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Arguments of `spermsim beat`.
#[derive(Debug, Args)]
pub struct BeatArgs {
    /// Preset cell: id A–O or slug (e.g. `normal`, `tail-50`).
    #[arg(long)]
    pub preset: Option<String>,
    /// Cell file (TOML).
    #[arg(long)]
    pub cell: Option<PathBuf>,
    /// Beat: TOML file with a `[beat]` table, or a waveform CSV (t_s,s_um,x_um,y_um,z_um).
    #[arg(long)]
    pub beat: Option<PathBuf>,
    /// Output directory (created; a previous `spermsim beat` output in it is replaced, any
    /// other non-empty directory is refused without `--force`). Only the files spermsim
    /// writes are ever replaced: every other file and folder in it is kept.
    #[arg(long)]
    pub out: PathBuf,
    /// Snapshots per period written to waveform.csv and used for the measures (8 … 100 000,
    /// and at most 5·10⁶ snapshots × nodes).
    #[arg(long, default_value_t = 200)]
    pub snapshots: usize,
    /// Write into `--out` even if it is not a previous `spermsim beat` output. spermsim's
    /// files replace same-named files; every other file and folder in it is kept, and a
    /// file, link or device at `--out` is never replaced.
    #[arg(long)]
    pub force: bool,
}

/// Column names of the waveform CSV, in the order written.
pub const CSV_COLUMNS: [&str; 5] = ["t_s", "s_um", "x_um", "y_um", "z_um"];

/// A file holding a `[beat]` table and optionally a `[fluid]` table (the other tables of a run
/// config are ignored here).
#[derive(Debug, Deserialize)]
struct BeatFile {
    beat: Option<BeatConfig>,
    fluid: Option<FluidSection>,
}

/// Contents of `beat.json`.
#[derive(Debug, Serialize, Deserialize)]
pub struct BeatReport {
    /// Beat frequency from the FFT of mid-flagellum curvature (Hz).
    pub beat_frequency_hz: f64,
    /// Largest lateral excursion from the head axis, half of peak-to-peak (µm).
    pub max_amplitude_um: f64,
    /// Wavelength along the arclength fitted from the curvature phase (µm).
    pub flagellar_wavelength_um: f64,
    /// Model name.
    pub model: String,
    /// Cell name.
    pub cell: String,
    /// Period sampled (s).
    pub period_s: f64,
    /// Snapshots in waveform.csv.
    pub snapshots: usize,
    /// Centreline nodes per snapshot.
    pub nodes: usize,
    /// Flagellum length (µm).
    pub flagellum_length_um: f64,
    /// Warnings about the input (e.g. a measured length varying by more than 1 %).
    pub warnings: Vec<String>,
}

/// Run the subcommand.
pub fn run(args: &BeatArgs) -> Result<()> {
    // --out first: a refused directory costs nothing.
    let out = OutputDir::prepare(&args.out, "beat", args.force)?;
    let cell = cell_from_args(args.preset.as_deref(), args.cell.as_deref())?;
    if args.snapshots < 8 {
        bail!(
            "--snapshots {}: at least 8 snapshots per period",
            args.snapshots
        );
    }
    let limit_err = |e: Error| anyhow!("{}", e.to_string().replace("`snapshots`", "`--snapshots`"));
    limits::SNAPSHOTS_PER_PERIOD
        .check_value("snapshots", args.snapshots as f64)
        .map_err(limit_err)?;
    let (model, configured_hz) = load_model_and_frequency(&cell, args.beat.as_deref())?;
    let nodes = model.arclengths().len();
    limits::BEAT_SAMPLES
        .check(
            "snapshots",
            format!("{} of {nodes} nodes", args.snapshots),
            args.snapshots as f64 * nodes as f64,
        )
        .map_err(limit_err)?;
    let samples = sample_period(model.as_ref(), args.snapshots).map_err(|e| anyhow!("{e}"))?;
    let m = beat_measures(&samples).map_err(|e| anyhow!("{e}"))?;
    let mut warnings = model.warnings().to_vec();
    warnings.extend(sanity::check_samples(&samples));
    warnings.extend(sanity::check_beat(&m, configured_hz));
    let report = BeatReport {
        beat_frequency_hz: m.beat_frequency_hz,
        max_amplitude_um: m.max_amplitude_um,
        flagellar_wavelength_um: m.flagellar_wavelength_um,
        model: model.name().to_string(),
        cell: cell.name.clone(),
        period_s: samples.period,
        snapshots: samples.t.len(),
        nodes: samples.s.len(),
        flagellum_length_um: model.length() * 1e6,
        warnings,
    };
    for w in &report.warnings {
        eprintln!("warning: {w}");
    }

    let dir = out.path();
    write_waveform_csv(&dir.join("waveform.csv"), &samples)?;
    write_plots(
        dir,
        &samples,
        &format!("{} — {} beat", cell.name, model.name()),
    )?;
    let json = serde_json::to_string_pretty(&report)?;
    std::fs::write(dir.join("beat.json"), json + "\n").context("cannot write beat.json")?;
    out.commit()?;
    crate::stdout::print(&format!(
        "{}: {} beat, f = {:.3} Hz, max amplitude {:.3} µm, wavelength {:.2} µm → {}\n",
        cell.name,
        report.model,
        report.beat_frequency_hz,
        report.max_amplitude_um,
        report.flagellar_wavelength_um,
        args.out.display()
    ))
}

/// The beat model from `--beat` (or the default switch-point model).
pub fn load_model(cell: &CellParams, beat: Option<&Path>) -> Result<Box<dyn BeatModel>> {
    Ok(load_model_and_frequency(cell, beat)?.0)
}

/// [`load_model`] and the beat frequency the input prescribes
/// ([`BeatConfig::configured_frequency_hz`]; 1/period for a waveform CSV).
///
/// A model beat is the one of the cell's [`Scenario`], as `spermsim run` builds it: the same
/// placement and checks, and the elastohydrodynamic beat against the cell's head in the fluid
/// of the file's `[fluid]` table (saline at 25 °C without one). A measured waveform is measured
/// as it is, whatever the cell: `spermsim beat` describes a shape, and only a run attaches it
/// to a head (where [`Scenario::build`] checks that it fits).
pub fn load_model_and_frequency(
    cell: &CellParams,
    beat: Option<&Path>,
) -> Result<(Box<dyn BeatModel>, Option<f64>)> {
    let mut spec = ScenarioSpec::for_cell(cell.clone());
    let Some(path) = beat else {
        return scenario_beat(&spec).map_err(|e| anyhow!("{e}"));
    };
    let is_csv = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    if is_csv {
        let rows = read_waveform_csv(path)?;
        let period = infer_period(&rows).map_err(|e| lib_err(path, e))?;
        let w = MeasuredWaveform::from_rows(&rows, period).map_err(|e| lib_err(path, e))?;
        let hz = w.period().map(|p| 1.0 / p);
        return Ok((Box::new(w), hz));
    }
    let text = crate::input::read_config_text(path, "beat file")?;
    let file = read_beat_file(&text, path)?;
    let located = |e: Error| crate::input::located(e, &text, path);
    spec.viscosity_pa_s = file
        .fluid
        .unwrap_or_default()
        .viscosity_pa_s()
        .map_err(located)?;
    match &file.beat {
        BeatConfig::WaveformCsv(w) => {
            let csv = path.parent().unwrap_or(Path::new(".")).join(&w.path);
            let rows = read_waveform_csv(&csv)?;
            let m = MeasuredWaveform::from_rows(&rows, w.period_s).map_err(|e| lib_err(&csv, e))?;
            Ok((Box::new(m), file.beat.configured_frequency_hz()))
        }
        // A parameter error names its `beat.key` (or `fluid.key`): point at its line.
        c => {
            spec.beat = BeatSource::Config(c.clone());
            scenario_beat(&spec).map_err(located)
        }
    }
}

/// The beat of the scenario of `spec`, and the frequency its input prescribes.
fn scenario_beat(spec: &ScenarioSpec) -> spermsim::Result<(Box<dyn BeatModel>, Option<f64>)> {
    let sc = Scenario::build(spec)?;
    Ok((sc.beat, sc.configured_frequency_hz))
}

/// The `[beat]` and `[fluid]` tables of a beat file (its text read from `path`).
fn read_beat_file(text: &str, path: &Path) -> Result<BeatFileTables> {
    let file: BeatFile = parse_toml(text, path).map_err(|e| locate_unknown_field(e, text))?;
    let beat = file.beat.ok_or_else(|| {
        anyhow!(
            "{}: no [beat] table (expected e.g. `[beat]` / `model = \"switch_point\"`)",
            path.display()
        )
    })?;
    Ok(BeatFileTables {
        beat,
        fluid: file.fluid,
    })
}

/// The tables of a beat file `spermsim beat` uses.
struct BeatFileTables {
    beat: BeatConfig,
    fluid: Option<FluidSection>,
}

/// The `[beat]` table of a TOML beat file, parse errors as one line naming the file and line.
pub fn read_beat_config(path: &Path) -> Result<BeatConfig> {
    let text = crate::input::read_config_text(path, "beat file")?;
    Ok(read_beat_file(&text, path)?.beat)
}

/// serde reports an unknown key of the internally tagged `[beat]` table at the table's start;
/// point at the line of the key itself.
fn locate_unknown_field(e: anyhow::Error, text: &str) -> anyhow::Error {
    let msg = e.to_string();
    let Some(rest) = msg.split("unknown field `").nth(1) else {
        return e;
    };
    let key = rest.split('`').next().unwrap_or("");
    let line = text.lines().position(|l| {
        let l = l.trim_start();
        l.strip_prefix(key)
            .is_some_and(|r| r.trim_start().starts_with('='))
    });
    match (line, msg.split_once(", line ")) {
        (Some(n), Some((file, tail))) => {
            let tail = tail.split_once(':').map_or("", |(_, t)| t);
            anyhow!("{file}, line {}:{tail}", n + 1)
        }
        _ => e,
    }
}

/// A library error as one line naming the file (and the line for data errors; a problem of
/// the whole data set names no line).
fn lib_err(path: &Path, e: Error) -> anyhow::Error {
    match e {
        Error::InvalidData { line, why } if line > 0 => {
            anyhow!("{}, line {line}: {why}", path.display())
        }
        Error::InvalidData { why, .. } => anyhow!("{}: {why}", path.display()),
        other => anyhow!("{}: {other}", path.display()),
    }
}

/// Period of CSV snapshots given without a config: M snapshots spanning t₀ … t_{M−1} are taken
/// as evenly spaced on one period, T = (t_{M−1} − t₀)·M/(M − 1).
pub fn infer_period(rows: &[WaveformRow]) -> spermsim::Result<f64> {
    let mut times: Vec<f64> = Vec::new();
    for r in rows {
        if times.last() != Some(&r.t_s) {
            times.push(r.t_s);
        }
    }
    if times.len() < 3 {
        return Err(Error::InvalidData {
            line: 0,
            why: format!(
                "{} snapshot(s): at least 3 over the period are needed",
                times.len()
            ),
        });
    }
    let dt = times[1] - times[0];
    if dt.is_nan() || dt <= 0.0 {
        let line = rows
            .iter()
            .find(|r| r.t_s == times[1])
            .map_or(0, |r| r.line);
        return Err(Error::InvalidData {
            line,
            why: format!(
                "snapshot times must increase (t_s = {} after {})",
                times[1], times[0]
            ),
        });
    }
    let m = times.len() as f64;
    Ok((times[times.len() - 1] - times[0]) * m / (m - 1.0))
}

/// Read a waveform CSV with a header naming the columns `t_s,s_um,x_um,y_um,z_um` (any order,
/// extra columns ignored). Errors name the file and the 1-based line.
pub fn read_waveform_csv(path: &Path) -> Result<Vec<WaveformRow>> {
    let bytes = crate::input::read_bounded(path, "waveform CSV", &limits::DATA_FILE_BYTES)?;
    let mut rd = csv::ReaderBuilder::new()
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(bytes.as_slice());
    let headers = rd
        .headers()
        .map_err(|e| anyhow!("{}, line 1: {e}", path.display()))?
        .clone();
    let mut idx = [0usize; 5];
    for (k, name) in CSV_COLUMNS.iter().enumerate() {
        idx[k] = headers.iter().position(|h| h == *name).ok_or_else(|| {
            anyhow!(
                "{}, line 1: missing column `{name}` (the header must name {})",
                path.display(),
                CSV_COLUMNS.join(",")
            )
        })?;
    }
    let mut rows = Vec::new();
    for rec in rd.records() {
        let rec = rec.map_err(|e| match e.position() {
            Some(p) => anyhow!("{}, line {}: {e}", path.display(), p.line()),
            None => anyhow!("{}: {e}", path.display()),
        })?;
        let line = rec.position().map_or(0, |p| p.line()) as usize;
        if rec.iter().all(|f| f.is_empty()) {
            continue;
        }
        if rows.len() as f64 >= limits::BEAT_SAMPLES.max {
            bail!(
                "{}, line {line}: more than {} rows; {}",
                path.display(),
                limits::format_count(limits::BEAT_SAMPLES.max),
                limits::BEAT_SAMPLES.describe(limits::BEAT_SAMPLES.max + 1.0)
            );
        }
        let mut v = [0.0; 5];
        for (k, name) in CSV_COLUMNS.iter().enumerate() {
            let field = rec.get(idx[k]).filter(|f| !f.is_empty()).ok_or_else(|| {
                anyhow!("{}, line {line}: missing column `{name}`", path.display())
            })?;
            v[k] = field.parse::<f64>().map_err(|_| {
                anyhow!(
                    "{}, line {line}: column `{name}`: `{}` is not a number",
                    path.display(),
                    crate::input::shown(field)
                )
            })?;
            if !v[k].is_finite() {
                bail!(
                    "{}, line {line}: column `{name}`: `{}` is not a finite number",
                    path.display(),
                    crate::input::shown(field)
                );
            }
        }
        rows.push(WaveformRow {
            line,
            t_s: v[0],
            s_um: v[1],
            x_um: v[2],
            y_um: v[3],
            z_um: v[4],
        });
    }
    if rows.is_empty() {
        bail!("{}: no data rows after the header", path.display());
    }
    Ok(rows)
}

/// Write snapshots in the import format: t to 1e-12 s, lengths to 1e-6 µm (1 pm).
pub fn write_waveform_csv(path: &Path, samples: &WaveformSamples) -> Result<()> {
    let f =
        std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let mut w = std::io::BufWriter::new(f);
    writeln!(w, "{}", CSV_COLUMNS.join(","))?;
    for (t, r) in samples.t.iter().zip(&samples.r) {
        for (s, p) in samples.s.iter().zip(r) {
            writeln!(
                w,
                "{t:.12},{:.6},{:.6},{:.6},{:.6}",
                s * 1e6,
                p.x * 1e6,
                p.y * 1e6,
                p.z * 1e6
            )?;
        }
    }
    w.flush()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

/// PLOTS — the single place where the plots are made. The lead wires `spermsim_cli::plot` in
/// here after merging: `projections_3d(dir/"waveform", title, ["x (µm)", "y (µm)", "z (µm)"],
/// curves)` for the 3D waveform and its x–y, x–z, y–z projections (PNG + SVG, like the paper's
/// Fig. 4) and `animate_gif(dir/"beat.gif", frames, view, delay_ms)` for one beat. `curves` /
/// `frames` are the snapshots of `samples` converted to µm.
fn write_plots(dir: &Path, samples: &WaveformSamples, title: &str) -> Result<()> {
    use crate::plot::{animate_gif_captioned, projections_3d, sequential, Curve3, Projection};
    let n = samples.r.len();
    if n == 0 {
        bail!("no snapshots to plot");
    }
    let to_um = |r: &[glam::DVec3]| {
        r.iter()
            .map(|p| [p.x * 1e6, p.y * 1e6, p.z * 1e6])
            .collect::<Vec<_>>()
    };
    let labels = ["x (µm)", "y (µm)", "z (µm)"];
    // Fig. 4 analog: 12 snapshots over one period, coloured by phase.
    let shown = 12.min(n);
    let curves: Vec<Curve3> = (0..shown)
        .map(|k| {
            let i = k * n / shown;
            Curve3::new("", to_um(&samples.r[i])).with_color(sequential(k as f64 / shown as f64))
        })
        .collect();
    projections_3d(&dir.join("waveform"), title, labels, &curves)?;
    // One beat as an animation (at most 40 frames).
    let frames_n = 40.min(n);
    let idx: Vec<usize> = (0..frames_n).map(|k| k * n / frames_n).collect();
    let frames: Vec<Vec<Curve3>> = idx
        .iter()
        .map(|&i| vec![Curve3::new("", to_um(&samples.r[i]))])
        .collect();
    let captions: Vec<String> = idx
        .iter()
        .map(|&i| format!("t = {:.1} ms", samples.t[i] * 1e3))
        .collect();
    let delay = ((samples.period * 1e3 / frames_n as f64) * 4.0).clamp(20.0, 200.0) as u16;
    animate_gif_captioned(
        &dir.join("beat.gif"),
        title,
        labels,
        &frames,
        &captions,
        Projection::Oblique,
        delay,
    )?;
    Ok(())
}
