//! `spermsim casa TRACKS.csv`: the CASA measures of head tracks measured elsewhere.
//!
//! Two inputs, told apart by their header: plain CSV with columns `t_s,x_um,y_um` (optional
//! `z_um`, `track_id`, in any order; spermsim's own `trajectory.csv` is read too, its x–y
//! projection, the other columns ignored), and the spot table that TrackMate (Fiji) exports, whose
//! first row holds the feature keys (`TRACK_ID`, `POSITION_X`, `POSITION_Y`, `POSITION_T`, …)
//! and, since TrackMate 7, three more header rows: feature names, short names, and units in
//! parentheses (`(micron)`, `(pixel)`, `(sec)`, `(frame)`). Units are read from that row;
//! pixel or frame units, or a file without the units row, need a scale from the user
//! (`--pixel-size-um`, `--frame-interval-s` or `--frame-rate`), never a guess. The measures
//! are those of [`spermsim::analysis::casa`]; every track too short to measure gets a reason.

use anyhow::{anyhow, bail, Result};
use clap::{Args, ValueEnum};
use glam::DVec3;
use serde::Serialize;
use spermsim::analysis::casa::{
    measure, resample, AlhConvention, CasaMeasures, CasaOptions, CasaOutcome, TimeBase, VapTimeBase,
};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Command-line arguments of `spermsim casa`.
#[derive(Debug, Clone, Args)]
pub struct CasaArgs {
    /// Track file: CSV `t_s,x_um,y_um[,z_um][,track_id]`, spermsim's own `trajectory.csv`
    /// (its x–y projection, as a microscope sees it), or a TrackMate spot export.
    pub tracks: PathBuf,
    /// Recording frame rate (Hz): consecutive points of a track are one frame apart and their
    /// times only order them (OpenCASA convention; frame gaps are ignored). Without it, the
    /// file's times are used.
    #[arg(long, value_name = "HZ")]
    pub frame_rate: Option<f64>,
    /// Points of the moving average that defines the average path (VAP, ALH, BCF).
    #[arg(long, value_name = "N", default_value_t = 5)]
    pub smoothing: usize,
    /// Print a JSON array (one object per track) instead of a table.
    #[arg(long)]
    pub json: bool,
    /// µm per length unit of a TrackMate file in pixels (or without a units row).
    #[arg(long, value_name = "UM")]
    pub pixel_size_um: Option<f64>,
    /// Seconds per time unit of a TrackMate file in frames (or without a units row).
    #[arg(long, value_name = "S")]
    pub frame_interval_s: Option<f64>,
    /// Duration VAP is taken over: the average path's own (OpenCASA) or the full track's.
    #[arg(long, value_enum, default_value_t = VapBase::AveragePath)]
    pub vap_time_base: VapBase,
    /// ALH as the displacement to one side (amplitude) or the full width (2×).
    #[arg(long, value_enum, default_value_t = Alh::Amplitude)]
    pub alh: Alh,
    /// Resample each track at this CASA frame rate (Hz, linear interpolation) first.
    #[arg(long, value_name = "HZ")]
    pub resample_hz: Option<f64>,
}

/// `--vap-time-base` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum VapBase {
    /// (n − w)/f: the average path's own duration.
    AveragePath,
    /// (n − 1)/f: the full track's duration.
    FullTrack,
}

/// `--alh` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Alh {
    /// Lateral displacement to one side of the average path.
    Amplitude,
    /// Twice that.
    PeakToPeak,
}

/// One track read from a file: times (s), positions (µm) and the file line of each point.
#[derive(Debug, Clone, PartialEq)]
pub struct InputTrack {
    /// Track id as written in the file (`1` for a plain file without `track_id`).
    pub id: String,
    /// Times (s), or frame counts times the frame interval; sorted.
    pub t_s: Vec<f64>,
    /// Positions (µm).
    pub pos_um: Vec<DVec3>,
    /// 1-based file line of each point.
    pub lines: Vec<usize>,
}

/// How to turn a file's units into µm and s.
#[derive(Debug, Clone, Copy, Default)]
pub struct Scales {
    /// µm per pixel / per unknown length unit.
    pub pixel_size_um: Option<f64>,
    /// s per frame / per unknown time unit.
    pub frame_interval_s: Option<f64>,
    /// Times only order the points (a frame rate was given), so time units do not matter.
    pub times_only_order: bool,
}

/// Input format, detected from the header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `t_s,x_um,y_um[,z_um][,track_id]`.
    Plain,
    /// TrackMate spot export.
    TrackMate,
}

/// One output row: the measures, or why there are none.
#[derive(Debug, Clone, Serialize)]
pub struct CasaRow {
    /// Track id.
    pub track_id: String,
    /// Points measured (after resampling, if any).
    pub points: usize,
    /// The measures.
    #[serde(flatten)]
    pub measures: Option<CasaMeasures>,
    /// Why the track was not measured.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

/// Decode a file: UTF-8, else ISO-8859-1 (older exports write `µ` as one byte).
fn decode(bytes: Vec<u8>) -> String {
    match String::from_utf8(bytes) {
        Ok(s) => s,
        Err(e) => e.into_bytes().iter().map(|&b| b as char).collect(),
    }
}

/// Read a track file (either format).
pub fn read_track_file(path: &Path, scales: &Scales) -> Result<(Format, Vec<InputTrack>)> {
    let bytes = crate::input::read_bounded(path, "track file", &spermsim::limits::DATA_FILE_BYTES)?;
    parse_tracks(&decode(bytes), path, scales)
}

fn reader(text: &str) -> csv::Reader<&[u8]> {
    csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes())
}

/// Parse track-file text; `path` only names the file in errors.
pub fn parse_tracks(text: &str, path: &Path, scales: &Scales) -> Result<(Format, Vec<InputTrack>)> {
    let file = path.display().to_string();
    let mut records = Vec::new();
    for r in reader(text.trim_start_matches('\u{feff}')).records() {
        let r = r.map_err(|e| {
            let line = e
                .position()
                .map(|p| format!(", line {}", p.line()))
                .unwrap_or_default();
            anyhow!("{file}{line}: malformed CSV: {e}")
        })?;
        let line = r.position().map(|p| p.line() as usize).unwrap_or(0);
        if r.iter().all(|f| f.is_empty()) || r.get(0).is_some_and(|f| f.starts_with('#')) {
            continue;
        }
        records.push((line, r));
    }
    let Some((hline, header)) = records.first() else {
        bail!("{file}: empty file: expected a header `t_s,x_um,y_um` or a TrackMate spot export");
    };
    let cols: Vec<String> = header.iter().map(|s| s.to_string()).collect();
    let has = |n: &str| cols.iter().any(|c| c == n);
    let (format, points) = if has("POSITION_X") || has("TRACK_ID") {
        (
            Format::TrackMate,
            trackmate_points(&file, &cols, &records[1..], scales)?,
        )
    } else if has("t_s") || has("x_um") {
        (
            Format::Plain,
            plain_points(&file, &cols, *hline, &records[1..], scales)?,
        )
    } else {
        bail!(
            "{file}, line {hline}: unrecognised header `{}`: expected `t_s,x_um,y_um[,z_um][,track_id]` \
             or a TrackMate spot export (TRACK_ID, POSITION_X, POSITION_Y, POSITION_T)",
            crate::input::shown(&cols.join(","))
        );
    };
    Ok((format, group(&file, points)?))
}

/// A parsed point: track id, t (s), position (µm), file line.
type Point = (String, f64, DVec3, usize);

/// A point of one track: t (s), position (µm), file line.
type TimedPoint = (f64, DVec3, usize);

fn col_index(file: &str, cols: &[String], name: &str, line: usize) -> Result<usize> {
    cols.iter()
        .position(|c| c == name)
        .ok_or_else(|| anyhow!("{file}, line {line}: missing column `{name}`"))
}

fn number(file: &str, rec: &csv::StringRecord, i: usize, name: &str, line: usize) -> Result<f64> {
    let s = rec.get(i).unwrap_or("");
    let v: f64 = s.parse().map_err(|_| {
        anyhow!(
            "{file}, line {line}: {name} `{}` is not a number",
            crate::input::shown(s)
        )
    })?;
    if !v.is_finite() {
        bail!(
            "{file}, line {line}: {name} `{}` is not finite",
            crate::input::shown(s)
        );
    }
    Ok(v)
}

/// Columns that mark spermsim's own `trajectory.csv` (beside `t_s,x_um,y_um,z_um`).
const SPERMSIM_TRAJECTORY: [&str; 4] = ["qw", "qx", "qy", "qz"];

fn plain_points(
    file: &str,
    cols: &[String],
    hline: usize,
    rows: &[(usize, csv::StringRecord)],
    scales: &Scales,
) -> Result<Vec<Point>> {
    if scales.pixel_size_um.is_some() || scales.frame_interval_s.is_some() {
        bail!(
            "{file}: --pixel-size-um and --frame-interval-s apply to TrackMate files only; the \
             columns of a plain file are in µm and s"
        );
    }
    const KNOWN: [&str; 5] = ["t_s", "x_um", "y_um", "z_um", "track_id"];
    // spermsim's own `trajectory.csv` (`spermsim run`): its head orientation (qw…qz),
    // velocities and heights are not track columns; its track is read as a microscope sees it,
    // the x–y projection (the `casa` set of its summary.json).
    let trajectory = SPERMSIM_TRAJECTORY
        .iter()
        .all(|k| cols.iter().any(|c| c == k));
    if let Some(c) = cols
        .iter()
        .find(|c| !trajectory && !KNOWN.contains(&c.as_str()))
    {
        bail!(
            "{file}, line {hline}: unknown column `{}` (expected {})",
            crate::input::shown(c),
            KNOWN.join(", ")
        );
    }
    let ct = col_index(file, cols, "t_s", hline)?;
    let cx = col_index(file, cols, "x_um", hline)?;
    let cy = col_index(file, cols, "y_um", hline)?;
    let cz = cols
        .iter()
        .position(|c| c == "z_um")
        .filter(|_| !trajectory);
    let cid = cols.iter().position(|c| c == "track_id");
    let mut out = Vec::with_capacity(rows.len());
    for (line, r) in rows {
        let line = *line;
        if r.len() != cols.len() {
            bail!(
                "{file}, line {line}: {} fields, the header has {}",
                r.len(),
                cols.len()
            );
        }
        let t = number(file, r, ct, "t_s", line)?;
        let x = number(file, r, cx, "x_um", line)?;
        let y = number(file, r, cy, "y_um", line)?;
        let z = match cz {
            Some(i) => number(file, r, i, "z_um", line)?,
            None => 0.0,
        };
        let id = match cid {
            Some(i) => {
                let s = r.get(i).unwrap_or("");
                if s.is_empty() {
                    bail!("{file}, line {line}: empty track_id");
                }
                s.to_string()
            }
            None => "1".to_string(),
        };
        out.push((id, t, DVec3::new(x, y, z), line));
    }
    Ok(out)
}

/// µm per unit of a TrackMate length unit (None: pixels, which need a pixel size).
fn length_unit_um(u: &str) -> Option<Option<f64>> {
    match u.to_lowercase().as_str() {
        "micron" | "microns" | "µm" | "μm" | "um" | "micrometer" | "micrometers" | "micrometre"
        | "micrometres" => Some(Some(1.0)),
        "nm" | "nanometer" | "nanometers" | "nanometre" | "nanometres" => Some(Some(1e-3)),
        "mm" | "millimeter" | "millimeters" | "millimetre" | "millimetres" => Some(Some(1e3)),
        "pixel" | "pixels" | "px" => Some(None),
        _ => None,
    }
}

/// Seconds per unit of a TrackMate time unit (None: frames, which need an interval).
fn time_unit_s(u: &str) -> Option<Option<f64>> {
    match u.to_lowercase().as_str() {
        "s" | "sec" | "secs" | "second" | "seconds" => Some(Some(1.0)),
        "ms" | "msec" | "millisecond" | "milliseconds" => Some(Some(1e-3)),
        "min" | "minute" | "minutes" => Some(Some(60.0)),
        "frame" | "frames" => Some(None),
        _ => None,
    }
}

fn trackmate_points(
    file: &str,
    cols: &[String],
    rows: &[(usize, csv::StringRecord)],
    scales: &Scales,
) -> Result<Vec<Point>> {
    let hline = 1;
    let cid = col_index(file, cols, "TRACK_ID", hline)?;
    let cx = col_index(file, cols, "POSITION_X", hline)?;
    let cy = col_index(file, cols, "POSITION_Y", hline)?;
    let ct = col_index(file, cols, "POSITION_T", hline)?;
    let cz = cols.iter().position(|c| c == "POSITION_Z");
    // TrackMate ≥ 7 writes up to three more header rows (names, short names, units): rows
    // whose POSITION_X is not a number. The units row has "(unit)" entries.
    let mut first_data = 0;
    let mut units: Option<(&csv::StringRecord, usize)> = None;
    while first_data < rows.len() && first_data < 3 {
        let (line, r) = &rows[first_data];
        let fx = r.get(cx).unwrap_or("");
        if fx.parse::<f64>().is_ok() {
            break;
        }
        let is_unit = |i: usize| {
            let s = r.get(i).unwrap_or("").trim();
            s.starts_with('(') && s.ends_with(')')
        };
        if is_unit(cx) && is_unit(ct) {
            units = Some((r, *line));
        }
        first_data += 1;
    }
    let unit_of = |i: usize| -> Option<String> {
        let (r, _) = units?;
        let s = r.get(i).unwrap_or("").trim();
        s.strip_prefix('(')
            .and_then(|s| s.strip_suffix(')'))
            .map(str::to_string)
    };
    let uline = units.map_or(hline, |(_, l)| l);
    let unknown_len = "the file has no units row (TrackMate ≥ 7 writes one)".to_string();
    if let Some(px) = scales.pixel_size_um {
        if !(px.is_finite() && px > 0.0) {
            bail!("--pixel-size-um {px}: must be a positive length");
        }
    }
    if let Some(dt) = scales.frame_interval_s {
        if !(dt.is_finite() && dt > 0.0) {
            bail!("--frame-interval-s {dt}: must be a positive time");
        }
    }
    // Length scale of each position column: its own unit is converted (micron, nm, mm) or
    // needs --pixel-size-um (pixel, or no units row). Columns in different known units are
    // each converted; --pixel-size-um given for a file without pixel columns is refused.
    let mut pixel_used = false;
    let mut length_scale = |col: usize, key: &str| -> Result<f64> {
        match unit_of(col) {
            None if units.is_some() => bail!(
                "{file}, line {uline}: {key} has no unit in the units row (expected e.g. `(micron)`)"
            ),
            None => {
                pixel_used = true;
                scales.pixel_size_um.ok_or_else(|| {
                    anyhow!("{file}: {unknown_len}: give --pixel-size-um UM (µm per length unit of the file)")
                })
            }
            Some(u) => match length_unit_um(&u) {
                Some(Some(s)) => Ok(s),
                Some(None) => {
                    pixel_used = true;
                    scales.pixel_size_um.ok_or_else(|| {
                        anyhow!(
                            "{file}, line {uline}: {key} is in {}: give --pixel-size-um UM (µm per pixel)",
                            crate::input::shown(&u)
                        )
                    })
                }
                None => bail!(
                    "{file}, line {uline}: unknown length unit `{}` of {key} (known: micron, µm, nm, mm, pixel)",
                    crate::input::shown(&u)
                ),
            },
        }
    };
    let sx = length_scale(cx, "POSITION_X")?;
    let sy = length_scale(cy, "POSITION_Y")?;
    let sz = match cz {
        Some(i) => length_scale(i, "POSITION_Z")?,
        None => 1.0,
    };
    if scales.pixel_size_um.is_some() && !pixel_used {
        bail!(
            "{file}, line {uline}: the positions are in {}; --pixel-size-um applies only to \
             pixel units or a file without units",
            unit_of(cx)
                .map(|u| crate::input::shown(&u))
                .unwrap_or_default()
        );
    }
    // Time scale (irrelevant when a frame rate orders the points).
    let s_per = if scales.times_only_order {
        1.0
    } else {
        match unit_of(ct) {
            Some(u) => match time_unit_s(&u) {
                Some(Some(s)) => {
                    if scales.frame_interval_s.is_some() {
                        bail!(
                            "{file}, line {uline}: POSITION_T is in {}; --frame-interval-s applies only \
                             to frame units or a file without units",
                            crate::input::shown(&u)
                        );
                    }
                    s
                }
                Some(None) => scales.frame_interval_s.ok_or_else(|| {
                    anyhow!(
                        "{file}, line {uline}: POSITION_T is in {}: give --frame-rate HZ or --frame-interval-s S",
                        crate::input::shown(&u)
                    )
                })?,
                None => bail!(
                    "{file}, line {uline}: unknown time unit `{}` of POSITION_T (known: sec, ms, min, frame)",
                    crate::input::shown(&u)
                ),
            },
            None => scales.frame_interval_s.ok_or_else(|| {
                anyhow!("{file}: {unknown_len}: give --frame-rate HZ or --frame-interval-s S")
            })?,
        }
    };
    let mut out = Vec::new();
    for (line, r) in &rows[first_data..] {
        let line = *line;
        let id = r.get(cid).unwrap_or("").trim();
        // Spots that belong to no track.
        if id.is_empty() || id.eq_ignore_ascii_case("none") {
            continue;
        }
        let x = number(file, r, cx, "POSITION_X", line)?;
        let y = number(file, r, cy, "POSITION_Y", line)?;
        let z = match cz {
            Some(i) => number(file, r, i, "POSITION_Z", line)?,
            None => 0.0,
        };
        let t = number(file, r, ct, "POSITION_T", line)?;
        let p = DVec3::new(x * sx, y * sy, z * sz);
        let t = t * s_per;
        if !(p.is_finite() && t.is_finite()) {
            bail!("{file}, line {line}: the position or time overflows when converted to µm and s");
        }
        out.push((id.to_string(), t, p, line));
    }
    Ok(out)
}

/// Group points into tracks, sort each by time, and order the tracks by id.
fn group(file: &str, points: Vec<Point>) -> Result<Vec<InputTrack>> {
    if points.is_empty() {
        bail!("{file}: no track points");
    }
    let mut index: HashMap<String, usize> = HashMap::new();
    let mut groups: Vec<(String, Vec<TimedPoint>)> = Vec::new();
    for (id, t, p, line) in points {
        let k = *index.entry(id.clone()).or_insert_with(|| {
            groups.push((id, Vec::new()));
            groups.len() - 1
        });
        groups[k].1.push((t, p, line));
    }
    let mut tracks = Vec::with_capacity(groups.len());
    for (id, mut pts) in groups {
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        for w in pts.windows(2) {
            if w[0].0 == w[1].0 {
                bail!(
                    "{file}, line {}: track {} has a second point at t = {} s (line {}); a \
                     CASA track needs one point per frame (split tracks are not supported)",
                    w[0].2.max(w[1].2),
                    crate::input::shown(&id),
                    w[1].0,
                    w[0].2.min(w[1].2)
                );
            }
        }
        tracks.push(InputTrack {
            id,
            t_s: pts.iter().map(|p| p.0).collect(),
            pos_um: pts.iter().map(|p| p.1).collect(),
            lines: pts.iter().map(|p| p.2).collect(),
        });
    }
    // Order by id (numerically when all ids are integers), not by file order: TrackMate
    // does not sort its export.
    if tracks.iter().all(|t| t.id.parse::<u64>().is_ok()) {
        tracks.sort_by_key(|t| t.id.parse::<u64>().unwrap_or(0));
    } else {
        tracks.sort_by(|a, b| a.id.cmp(&b.id));
    }
    Ok(tracks)
}

/// CASA options from the arguments.
pub fn options(args: &CasaArgs) -> Result<CasaOptions> {
    let mut o = CasaOptions {
        smoothing_points: args.smoothing,
        vap_time_base: match args.vap_time_base {
            VapBase::AveragePath => VapTimeBase::AveragePath,
            VapBase::FullTrack => VapTimeBase::FullTrack,
        },
        alh: match args.alh {
            Alh::Amplitude => AlhConvention::Amplitude,
            Alh::PeakToPeak => AlhConvention::PeakToPeak,
        },
        ..CasaOptions::default()
    };
    if let Some(f) = args.frame_rate {
        o.frame_rate_hz = f;
        o.time_base = TimeBase::FrameCount;
    }
    if args.frame_rate.is_some() && args.resample_hz.is_some() {
        bail!("give --frame-rate (points one frame apart) or --resample-hz (resample the times), not both");
    }
    if let Some(f) = args.resample_hz {
        o.frame_rate_hz = f;
    }
    let rate_flag = if args.resample_hz.is_some() {
        "--resample-hz"
    } else {
        "--frame-rate"
    };
    o.validate().map_err(|e| {
        anyhow!(
            "{}",
            e.to_string()
                .replace("casa.frame_rate_hz", rate_flag)
                .replace("casa.smoothing_points", "--smoothing")
        )
    })?;
    Ok(o)
}

/// Measure every track of a file.
pub fn casa_rows(args: &CasaArgs) -> Result<Vec<CasaRow>> {
    let opts = options(args)?;
    let scales = Scales {
        pixel_size_um: args.pixel_size_um,
        frame_interval_s: args.frame_interval_s,
        times_only_order: args.frame_rate.is_some(),
    };
    let (_, tracks) = read_track_file(&args.tracks, &scales)?;
    let file = args.tracks.display().to_string();
    let mut rows = Vec::with_capacity(tracks.len());
    for tr in &tracks {
        let p_m: Vec<DVec3> = tr.pos_um.iter().map(|p| *p * 1e-6).collect();
        let (t, p) = match args.resample_hz {
            Some(hz) => resample(&tr.t_s, &p_m, hz).map_err(|e| {
                anyhow!(
                    "{file}: track {}: {}",
                    crate::input::shown(&tr.id),
                    e.to_string().replace("casa.frame_rate_hz", "--resample-hz")
                )
            })?,
            None => (tr.t_s.clone(), p_m),
        };
        let outcome = measure(&t, &p, &opts).map_err(|e| match e {
            spermsim::Error::InvalidData { line, why }
                if line > 0 && args.resample_hz.is_none() =>
            {
                anyhow!(
                    "{file}, line {}: track {}: {why}",
                    tr.lines[line - 1],
                    crate::input::shown(&tr.id)
                )
            }
            e => anyhow!(
                "{file}: track {}: {}",
                crate::input::shown(&tr.id),
                e.to_string()
                    .replace("casa.smoothing_points", "--smoothing")
                    .replace("casa.frame_rate_hz", "--frame-rate")
            ),
        })?;
        if let CasaOutcome::Measured(m) = &outcome {
            let limit = spermsim::swim::sanity::MAX_SPEED_M_S * 1e6;
            if m.vcl_um_s > limit {
                eprintln!(
                    "warning: {file}: track {}: VCL = {:.4e} µm/s, faster than {limit} µm/s (no \
                     sperm swims faster than ≈ 300 µm/s): are the positions in µm and the times in s?",
                    crate::input::shown(&tr.id),
                    m.vcl_um_s
                );
            }
        }
        rows.push(match outcome {
            CasaOutcome::Measured(m) => CasaRow {
                track_id: tr.id.clone(),
                points: t.len(),
                measures: Some(m),
                reason: None,
            },
            CasaOutcome::Unmeasurable(u) => CasaRow {
                track_id: tr.id.clone(),
                points: t.len(),
                measures: None,
                reason: Some(u.to_string()),
            },
        });
    }
    Ok(rows)
}

/// The table printed without `--json`.
pub fn table(rows: &[CasaRow]) -> String {
    let heads = [
        "vcl_um_s",
        "vsl_um_s",
        "vap_um_s",
        "lin",
        "str",
        "wob",
        "alh_mean_um",
        "alh_max_um",
        "bcf_hz",
        "mad_deg",
        "frame_rate_hz",
    ];
    let idw = rows
        .iter()
        .map(|r| r.track_id.len())
        .max()
        .unwrap_or(0)
        .max(8);
    let mut s = format!("{:<idw$} {:>6}", "track_id", "points");
    for h in heads {
        s += &format!(" {h:>13}");
    }
    s += "  grade\n";
    let num = |x: f64| {
        if x.is_finite() {
            format!("{x:.3}")
        } else {
            "-".to_string()
        }
    };
    for r in rows {
        s += &format!("{:<idw$} {:>6}", r.track_id, r.points);
        match (&r.measures, &r.reason) {
            (Some(m), _) => {
                for x in [
                    m.vcl_um_s,
                    m.vsl_um_s,
                    m.vap_um_s,
                    m.lin,
                    m.str,
                    m.wob,
                    m.alh_mean_um,
                    m.alh_max_um,
                    m.bcf_hz,
                    m.mad_deg,
                    m.frame_rate_hz,
                ] {
                    s += &format!(" {:>13}", num(x));
                }
                s += &format!("  {}\n", m.grade);
            }
            (None, reason) => s += &format!("  {}\n", reason.as_deref().unwrap_or("not measured")),
        }
    }
    s
}

/// Run `spermsim casa`.
pub fn run(args: &CasaArgs) -> Result<()> {
    let rows = casa_rows(args)?;
    if args.json {
        crate::stdout::print(&(serde_json::to_string_pretty(&rows)? + "\n"))
    } else {
        crate::stdout::print(&table(&rows))
    }
}
