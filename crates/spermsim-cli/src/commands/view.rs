//! `spermsim view DIR`: the interactive 3D page (`viewer.html`) of a run directory, rebuilt
//! from its files.
//!
//! `spermsim run` and `spermsim study` write `viewer.html` themselves (`[output] viewer`,
//! default on), from the swim in memory: the head's poses at twelve instants of every beat
//! period and the flagellum over one body-frame period. This command is for a run directory
//! written without it, or copied without it: it reads `summary.json` (the resolved config: the
//! cell, its head, the walls; the measures for the panel), `trajectory.csv` (the head's poses)
//! and `snapshots.csv` (the flagellum in the lab frame at `[output] snapshot_rate_hz`), and
//! draws the snapshots as they are — at 30 Hz a 20 Hz beat is aliased, and the page says so.
//! The page is added to the directory's output marker, so a later run over the directory
//! replaces it like its other files.

use crate::export::output_dir::{Marker, OutputFile, MARKER};
use crate::export::viewer::{self, ViewerModel, ViewerOptions, ViewerScene};
use anyhow::{anyhow, bail, Context, Result};
use glam::{DQuat, DVec3};
use spermsim::swim::Pose;
use std::path::{Path, PathBuf};

/// Arguments of `spermsim view`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A `spermsim run` output directory (summary.json, trajectory.csv, snapshots.csv).
    #[arg(value_name = "DIR")]
    pub dir: PathBuf,
    /// The page to write (default: DIR/viewer.html). An existing file is replaced only when
    /// spermsim wrote it.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace --out even when spermsim did not write it (never a directory, link or device).
    #[arg(long)]
    pub force: bool,
}

/// Entry point.
pub fn run(args: &Args) -> Result<()> {
    let dir = &args.dir;
    if !dir.is_dir() {
        bail!(
            "{}: not a directory (give a `spermsim run` output)",
            dir.display()
        );
    }
    if dir.join("report.md").exists() && !dir.join("trajectory.csv").exists() {
        bail!(
            "{}: a study output — `spermsim study` writes its viewer.html itself (the 15 \
             models side by side); `spermsim view` rebuilds the page of a run directory",
            dir.display()
        );
    }
    let out = args.out.clone().unwrap_or_else(|| dir.join("viewer.html"));
    let target = OutputFile::prepare(&out, args.force)?;
    let scene = scene_from_run_dir(dir)?;
    let html = viewer::render(&scene)?;
    target.write(|w| {
        w.write_all(html.as_bytes())?;
        Ok(())
    })?;
    if out.parent() == Some(dir.as_path()) {
        add_to_marker(dir, "viewer.html")?;
    }
    eprintln!(
        "viewer: {} ({:.1} MB) — open it in a browser",
        out.display(),
        html.len() as f64 / 1e6
    );
    Ok(())
}

/// List `file` in the output marker of `dir` (when there is one), so that the next output
/// over `dir` treats it as spermsim's.
fn add_to_marker(dir: &Path, file: &str) -> Result<()> {
    let path = dir.join(MARKER);
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(());
    };
    let mut marker: Marker = serde_json::from_str(&text)
        .with_context(|| format!("{}: not a spermsim output marker", path.display()))?;
    if !marker.files.iter().any(|f| f == file) {
        marker.files.push(file.to_string());
        marker.files.sort();
        let json = serde_json::to_string_pretty(&marker)?;
        crate::export::write_atomically(&path, |w| {
            w.write_all(json.as_bytes())?;
            Ok(())
        })?;
    }
    Ok(())
}

fn field<'a>(
    v: &'a serde_json::Value,
    path: &[&str],
    file: &Path,
) -> Result<&'a serde_json::Value> {
    let mut cur = v;
    for k in path {
        cur = cur.get(k).ok_or_else(|| {
            anyhow!(
                "{}: no `{}` (not a spermsim run summary)",
                file.display(),
                path.join(".")
            )
        })?;
    }
    Ok(cur)
}

/// Columns `names` of a CSV file with a header, as numbers; errors name the file and line.
fn read_columns(path: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or_else(|| anyhow!("{}: empty file", path.display()))?
        .split(',')
        .collect();
    let cols: Vec<usize> = names
        .iter()
        .map(|n| {
            header
                .iter()
                .position(|h| h.trim() == *n)
                .ok_or_else(|| anyhow!("{}: line 1: no column `{n}`", path.display()))
        })
        .collect::<Result<_>>()?;
    let mut out = vec![Vec::new(); names.len()];
    for (i, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        for (c, &j) in cols.iter().enumerate() {
            let v: f64 = f
                .get(j)
                .and_then(|s| s.trim().parse().ok())
                .filter(|v: &f64| v.is_finite())
                .ok_or_else(|| {
                    anyhow!(
                        "{}: line {}: `{}` is not a number",
                        path.display(),
                        i + 2,
                        names[c]
                    )
                })?;
            out[c].push(v);
        }
    }
    Ok(out)
}

/// The page of a run directory from its files.
pub fn scene_from_run_dir(dir: &Path) -> Result<ViewerScene> {
    let summary_path = dir.join("summary.json");
    let text = std::fs::read_to_string(&summary_path)
        .with_context(|| format!("cannot read {}", summary_path.display()))?;
    let summary: serde_json::Value = serde_json::from_str(&text)
        .with_context(|| format!("{}: not JSON", summary_path.display()))?;
    let cell: spermsim::CellParams =
        serde_json::from_value(field(&summary, &["config", "cell"], &summary_path)?.clone())
            .with_context(|| format!("{}: config.cell", summary_path.display()))?;
    let head: spermsim::scenario::HeadSection =
        serde_json::from_value(field(&summary, &["config", "head"], &summary_path)?.clone())
            .with_context(|| format!("{}: config.head", summary_path.display()))?;
    let boundary: spermsim::scenario::BoundarySection =
        serde_json::from_value(field(&summary, &["config", "boundary"], &summary_path)?.clone())
            .with_context(|| format!("{}: config.boundary", summary_path.display()))?;

    let traj_path = dir.join("trajectory.csv");
    let c = read_columns(
        &traj_path,
        &["t_s", "x_um", "y_um", "z_um", "qw", "qx", "qy", "qz"],
    )?;
    if c[0].len() < 2 {
        bail!("{}: fewer than 2 samples", traj_path.display());
    }
    let t = c[0].clone();
    let poses: Vec<Pose> = (0..t.len())
        .map(|k| Pose {
            position: DVec3::new(c[1][k], c[2][k], c[3][k]) * 1e-6,
            orientation: DQuat::from_xyzw(c[5][k], c[6][k], c[7][k], c[4][k]).normalize(),
        })
        .collect();

    let snap_path = dir.join("snapshots.csv");
    let s = read_columns(&snap_path, &["t_s", "s_um", "x_um", "y_um", "z_um"])?;
    let mut snap_t: Vec<f64> = Vec::new();
    let mut snaps: Vec<Vec<DVec3>> = Vec::new();
    let mut arclength: Vec<f64> = Vec::new();
    for k in 0..s[0].len() {
        if snap_t.last() != Some(&s[0][k]) {
            snap_t.push(s[0][k]);
            snaps.push(Vec::new());
        }
        if snaps.len() == 1 {
            arclength.push(s[1][k] * 1e-6);
        }
        snaps
            .last_mut()
            .expect("pushed above")
            .push(DVec3::new(s[2][k], s[3][k], s[4][k]) * 1e-6);
    }
    if snaps.len() < 2 {
        bail!("{}: fewer than 2 snapshots", snap_path.display());
    }
    let length = arclength.last().copied().unwrap_or(0.0);
    let tail = cell.tail_length_m();
    let radii: Vec<f64> = arclength
        .iter()
        .map(|&si| cell.tail_radius_m(if length > 0.0 { si * tail / length } else { si }))
        .collect();
    let opts = ViewerOptions::default();
    let head_mesh = viewer::head_of(&cell, &head, &opts)?;
    let rate = (snap_t.len() - 1) as f64 / (snap_t[snap_t.len() - 1] - snap_t[0]);
    let model = ViewerModel::from_files(
        &cell.name,
        &cell.name,
        head_mesh.as_ref(),
        &t,
        &poses,
        &snap_t,
        &snaps,
        &radii,
        run_measures(&summary),
        &opts,
    )?;
    Ok(ViewerScene {
        title: format!("{}: {:.1} s of swimming", cell.name, t[t.len() - 1]),
        note: format!(
            "Rebuilt from the run's files: the flagellum at its {rate:.0} Hz snapshots (a \
             faster beat is aliased; `spermsim run` writes the page from the swim itself)."
        ),
        walls_z_um: walls(&boundary),
        spacing_um: 0.0,
        models: vec![model],
    })
}

/// Heights of the walls of `[boundary]` (µm).
pub fn walls(b: &spermsim::scenario::BoundarySection) -> Vec<f64> {
    use spermsim::scenario::BoundaryKind;
    let z = b.wall_z_um.unwrap_or(0.0);
    match b.kind {
        BoundaryKind::None => vec![],
        BoundaryKind::Wall => vec![z],
        BoundaryKind::Channel => vec![z, z + b.depth_um.unwrap_or(0.0)],
    }
}

/// The panel's measures of a run summary (CASA of the 2D projection, speed, beat).
fn run_measures(summary: &serde_json::Value) -> Vec<(String, String)> {
    let num = |p: &[&str]| -> Option<f64> {
        let mut cur = summary;
        for k in p {
            cur = cur.get(k)?;
        }
        cur.as_f64()
    };
    let mut out = Vec::new();
    let mut add = |label: &str, p: &[&str], unit: &str, digits: usize| {
        if let Some(v) = num(p) {
            out.push((label.to_string(), format!("{v:.digits$}{unit}")));
        }
    };
    add(
        "progression speed",
        &["measures", "linear_velocity_um_s"],
        " µm/s",
        1,
    );
    add(
        "beat frequency",
        &["measures", "beat_frequency_hz"],
        " Hz",
        1,
    );
    add(
        "head roll",
        &["measures", "head_rotation_frequency_hz"],
        " Hz",
        2,
    );
    add("VCL", &["casa", "vcl_um_s"], " µm/s", 1);
    add("VSL", &["casa", "vsl_um_s"], " µm/s", 1);
    add("VAP", &["casa", "vap_um_s"], " µm/s", 1);
    add("LIN", &["casa", "lin"], "", 2);
    add("ALH", &["casa", "alh_mean_um"], " µm", 2);
    add("BCF", &["casa", "bcf_hz"], " Hz", 1);
    out
}
