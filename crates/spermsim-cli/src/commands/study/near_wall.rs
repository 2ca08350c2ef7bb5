//! `spermsim study --boundary wall|channel`: the 15 models started near a surface — their
//! direct window (the microscope's view and CASA of the projected path), the 15-minute
//! prediction by each model's period map checked against that window, surface accumulation,
//! and the near-wall Table 1 analog (library: `spermsim::study::near_wall`).

use super::Args;
use crate::export::output_dir::OutputDir;
use crate::plot::{self, Curve3, Projection, Series2};
use anyhow::{anyhow, bail, Context, Result};
use serde::Serialize;
use spermsim::analysis::casa::CasaOutcome;
use spermsim::study::near_wall::{
    distance_tolerance, run_near_wall, Accumulation, NearWallConfig, NearWallModel, NearWallResult,
    Surface, Turning, MIN_RELATIVE_TOLERANCE, RANKING_RULE,
};
use std::fmt::Write as _;
use std::io::{IsTerminal, Write};
use std::path::Path;
use std::time::Instant;

/// The surface of `--boundary`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BoundaryArg {
    /// One no-slip plane wall at z = 0.
    Wall,
    /// Two walls, z = 0 and z = `--depth-um` (default 20 µm, a counting chamber's).
    Channel,
}

impl BoundaryArg {
    /// The command named in the output marker: a wall study and a channel study are outputs
    /// of different commands, so neither replaces the other (nor the free-space study).
    pub fn marker_command(self) -> &'static str {
        match self {
            BoundaryArg::Wall => "study --boundary wall",
            BoundaryArg::Channel => "study --boundary channel",
        }
    }

    /// The default `--out`.
    pub fn default_out(self) -> &'static str {
        match self {
            BoundaryArg::Wall => "study-wall",
            BoundaryArg::Channel => "study-channel",
        }
    }
}

/// `--depth-um` of a channel when it is not given: a counting chamber's 20 µm.
const DEFAULT_DEPTH_UM: f64 = 20.0;

/// The near-wall study config from the arguments; errors name the option.
pub fn config_from_args(a: &Args, boundary: BoundaryArg) -> Result<NearWallConfig> {
    let mut cfg = NearWallConfig::default();
    if !a.cells.is_empty() {
        cfg.cells = super::cells_from_args(&a.cells)?;
    }
    use super::positive;
    let depth_um = match boundary {
        BoundaryArg::Wall => None,
        BoundaryArg::Channel => Some(a.depth_um.unwrap_or(DEFAULT_DEPTH_UM)),
    };
    let start_height_um = a
        .start_height_um
        .unwrap_or_else(|| depth_um.map_or(10.0, |d| 0.5 * d));
    positive("start-height-um", start_height_um)?;
    positive("wall-window-s", a.wall_window_s)?;
    positive("predict-minutes", a.predict_minutes)?;
    positive("target-um", a.target_um)?;
    if start_height_um > 1000.0 {
        bail!(
            "--start-height-um {start_height_um}: at most 1000 µm (beyond it a wall no longer matters; use the free-space study)"
        );
    }
    if a.wall_window_s > 10.0 {
        bail!(
            "--wall-window-s {}: at most 10 s (each second costs about 7 s of one core per model)",
            a.wall_window_s
        );
    }
    if a.predict_minutes > 1440.0 {
        bail!(
            "--predict-minutes {}: at most 1440 (one day)",
            a.predict_minutes
        );
    }
    cfg.surface = match depth_um {
        None => {
            if a.depth_um.is_some() {
                bail!("--depth-um: only with --boundary channel");
            }
            Surface::Wall
        }
        Some(d) => {
            if !(d.is_finite() && (5.0..=1000.0).contains(&d)) {
                bail!("--depth-um {d}: a channel 5 to 1000 µm deep");
            }
            if start_height_um >= d {
                bail!(
                    "--start-height-um {start_height_um}: must lie inside the {d} µm deep channel"
                );
            }
            Surface::Channel { depth_m: d * 1e-6 }
        }
    };
    if let Some(mu) = super::viscosity_from_args(a)? {
        cfg.viscosity_pa_s = mu;
    }
    if a.jobs == Some(0) {
        bail!("--jobs 0: at least one worker thread");
    }
    cfg.start_height_m = start_height_um * 1e-6;
    cfg.direct_s = a.wall_window_s;
    cfg.prediction_s = a.predict_minutes * 60.0;
    cfg.target_distance_m = a.target_um * 1e-6;
    cfg.validate().map_err(|e| anyhow!("{e}"))?;
    Ok(cfg)
}

/// `spermsim study --boundary …`.
pub fn run(a: &Args, boundary: BoundaryArg) -> Result<()> {
    let cfg = config_from_args(a, boundary)?;
    let pool = super::worker_pool(a.jobs)?;
    let out = a.out_dir();
    let staged = OutputDir::prepare(&out, boundary.marker_command(), a.force)?;
    let t0 = Instant::now();
    let bar = if a.quiet || !std::io::stderr().is_terminal() {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::new(cfg.cells.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "near wall [{bar:40}] {pos}/{len} models ({elapsed}, {mean_eta})",
            )
            .map_err(|e| anyhow!("{e}"))?
            // The time left from the mean time per finished model, not indicatif's recent
            // rate: models finish in bursts on a few cores, which made that estimate jump.
            .with_key(
                "mean_eta",
                |st: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                    let done = st.pos();
                    let text = match st.len() {
                        Some(len) if done > 0 && len >= done => {
                            let per = st.elapsed().as_secs_f64() / done as f64;
                            let left = per * (len - done) as f64;
                            format!(
                                "~{:.0} min {:02.0} s left",
                                (left / 60.0).floor(),
                                left % 60.0
                            )
                        }
                        _ => "time left: after the first model".to_string(),
                    };
                    let _ = w.write_str(&text);
                },
            )
            .progress_chars("=> "),
        );
        b
    };
    let study = pool
        .install(|| run_near_wall(&cfg, &|d, _| bar.set_position(d as u64)))
        .map_err(|e| anyhow!("{e}"))?;
    bar.finish_and_clear();
    let dir = staged.path();
    write_tables(dir, &study, &cfg)?;
    let figs = write_figures(dir, &study, &cfg)?;
    let seconds = t0.elapsed().as_secs_f64();
    write_report(dir, &study, &cfg, &figs, seconds)?;
    write_summary(dir, &study, &cfg, seconds)?;
    staged.commit()?;
    for w in warnings(&study) {
        eprintln!("warning: {w}");
    }
    if !a.quiet {
        let at = study
            .models
            .iter()
            .filter(|m| m.prediction.accumulation == Accumulation::AtSurface)
            .count();
        eprintln!(
            "near-wall study of {} models in {:.1} s: {} of them at the surface after {:.0} min → {}",
            study.models.len(),
            seconds,
            at,
            cfg.prediction_s / 60.0,
            out.display()
        );
    }
    Ok(())
}

fn surface_text(s: Surface) -> String {
    match s {
        Surface::Wall => "one no-slip wall (z = 0)".into(),
        Surface::Channel { depth_m } => {
            format!(
                "a channel {:.1} µm deep (walls z = 0 and z = {:.1} µm)",
                depth_m * 1e6,
                depth_m * 1e6
            )
        }
    }
}

/// Where the start height is measured from: the wall, or a channel's lower wall.
fn start_text(s: Surface) -> String {
    match s {
        Surface::Wall => "above one no-slip wall (z = 0)".into(),
        Surface::Channel { .. } => format!("above the lower wall of {}", surface_text(s)),
    }
}

/// Why the window's BCF takes few values: it is an integer count of crossings over the
/// window's span (steps of 1/span), and at the CASA frame rate a beat of a few frames cannot
/// show its two crossings per beat, so the count follows the sampling more than the cell.
fn bcf_note(study: &NearWallResult, cfg: &NearWallConfig) -> Option<String> {
    let bcfs: Vec<(f64, f64)> = study
        .models
        .iter()
        .filter_map(|m| m.casa.measured().map(|c| (c.bcf_hz, m.period_s)))
        .collect();
    if bcfs.is_empty() {
        return None;
    }
    let fs = cfg.casa.frame_rate_hz;
    let w = cfg.casa.smoothing_points as f64;
    let span = cfg.direct_s - w / fs;
    let mut most = (0usize, 0.0);
    for &(b, _) in &bcfs {
        let n = bcfs.iter().filter(|(x, _)| (x - b).abs() < 1e-6).count();
        if n > most.0 {
            most = (n, b);
        }
    }
    let beat_hz = bcfs.iter().map(|(_, p)| 1.0 / p).fold(0.0, f64::max);
    Some(format!(
        "BCF counts the crossings of the average path in the window: a whole number over the \
         window's span (≈ {span:.2} s at {fs:.0} frames/s after the {w:.0}-point average), so it \
         moves in steps of ≈ {:.1} Hz. A beat of up to {beat_hz:.0} Hz is only {:.1} frames per beat \
         at {fs:.0} frames/s, too few for the {w:.0}-point average path to follow the head's two \
         crossings per beat: models with the same beat frequency, sampled alike, then count the \
         same crossings whatever their shape. So {} of the {} models share BCF = {:.2} Hz: a \
         property of the frame rate, the window and the shared beat frequency, not a difference \
         (or a likeness) of the cells. The beat frequency itself is 1/`period_s` in `models.csv`.",
        1.0 / span,
        fs / beat_hz,
        most.0,
        bcfs.len(),
        most.1
    ))
}

fn accumulation_text(a: Accumulation) -> &'static str {
    match a {
        Accumulation::AtSurface => "at the surface",
        Accumulation::Escaped => "escaped",
        Accumulation::Nearby => "nearby",
    }
}

fn turning_text(t: Turning) -> &'static str {
    match t {
        Turning::Circles => "circles",
        Turning::Curves => "curves",
        Turning::Straight => "straight",
    }
}

fn rank_text(r: (usize, usize)) -> String {
    if r.0 == r.1 {
        format!("{}", r.0)
    } else {
        format!("{}–{}", r.0, r.1)
    }
}

fn reach_text(m: &NearWallModel) -> String {
    match m.prediction.reach_s {
        Some(t) => format!("{:.2}", t / 60.0),
        None => String::new(),
    }
}

fn casa_row(c: &CasaOutcome) -> [String; 6] {
    match c.measured() {
        Some(m) => [
            format!("{:.2}", m.vcl_um_s),
            format!("{:.2}", m.vsl_um_s),
            format!("{:.2}", m.vap_um_s),
            format!("{:.3}", m.lin),
            format!("{:.2}", m.alh_mean_um),
            format!("{:.2}", m.bcf_hz),
        ],
        None => Default::default(),
    }
}

fn model_by_id<'a>(study: &'a NearWallResult, id: &str) -> &'a NearWallModel {
    study
        .models
        .iter()
        .find(|m| m.id == id)
        .expect("every Table 1 row names a model")
}

fn write_tables(dir: &Path, study: &NearWallResult, cfg: &NearWallConfig) -> Result<()> {
    let mut t = String::from(
        "rank,rank_best,rank_worst,id,name,accumulation,turning,mean_height_um,final_height_um,fraction_within_5_um,distance_um,distance_tolerance_um,reach_target_min,predicted_until_s,failure\n",
    );
    for row in &study.table1 {
        let m = model_by_id(study, &row.id);
        let p = &m.prediction;
        writeln!(
            t,
            "{},{},{},{},\"{}\",{},{},{:.3},{:.3},{:.4},{:.2},{:.2},{},{:.2},\"{}\"",
            rank_text(row.rank),
            row.rank.0,
            row.rank.1,
            m.id,
            m.name,
            accumulation_text(p.accumulation),
            turning_text(p.turning),
            p.mean_height_m * 1e6,
            p.final_height_m * 1e6,
            p.fraction_near_wall,
            row.distance_m.0 * 1e6,
            row.distance_m.1 * 1e6,
            reach_text(m),
            p.until_s,
            p.failure.clone().unwrap_or_default().replace('"', "'")
        )?;
    }
    std::fs::write(dir.join("table1.csv"), t).context("table1.csv")?;

    let mut t = String::from(
        "id,name,period_s,window_s,min_gap_um,mean_height_um,final_height_um,mean_pitch_deg,time_within_5_um_s,vcl_um_s,vsl_um_s,vap_um_s,lin,alh_um,bcf_hz,check_periods,check_height_um,check_position_um,check_angle_deg,check_relative,nodes_tabulated,nodes_blocked,substituted_lookups,direct_periods,mobility_solves,seconds\n",
    );
    for m in &study.models {
        let d = &m.direct;
        let c = &m.check;
        let cost = &m.prediction.cost;
        let casa = casa_row(&m.casa);
        writeln!(
            t,
            "{},\"{}\",{:.5},{:.3},{:.4},{:.3},{:.3},{:.2},{:.3},{},{},{:.4},{:.4},{:.3},{:.2e},{},{},{},{},{},{:.1}",
            m.id,
            m.name,
            m.period_s,
            m.t.last().copied().unwrap_or(0.0),
            d.min_gap_m * 1e6,
            d.mean_height_m * 1e6,
            d.final_height_m * 1e6,
            d.mean_pitch_deg,
            d.time_near_wall_s,
            casa.join(","),
            c.periods,
            c.height_m * 1e6,
            c.position_m * 1e6,
            c.angle_rad.to_degrees(),
            c.relative,
            cost.tabulated,
            cost.missing,
            cost.substituted,
            cost.direct_periods,
            cost.evaluations + m.direct_steps.2,
            m.seconds
        )?;
    }
    std::fs::write(dir.join("models.csv"), t).context("models.csv")?;

    // Height of every model's head centroid against time, one row per kept sample.
    let n = study
        .models
        .iter()
        .map(|m| m.prediction.samples.len())
        .max()
        .unwrap_or(0);
    let mut t = String::from("t_s");
    for m in &study.models {
        write!(t, ",{}_height_um", m.id)?;
    }
    t.push('\n');
    for k in 0..n {
        // Kept every whole number of periods nearest the interval, and at the end: the time
        // of the first model that has the row (the models share the beat period).
        let time = study
            .models
            .iter()
            .find_map(|m| m.prediction.samples.get(k).map(|s| s[0]))
            .unwrap_or(k as f64 * cfg.sample_interval_s);
        write!(t, "{time:.3}")?;
        for m in &study.models {
            match m.prediction.samples.get(k) {
                Some(s) => write!(t, ",{:.4}", s[3] * 1e6)?,
                None => t.push(','),
            }
        }
        t.push('\n');
    }
    std::fs::write(dir.join("accumulation.csv"), t).context("accumulation.csv")?;
    Ok(())
}

/// One series per model, labelled by its id.
fn lines(
    study: &NearWallResult,
    points: impl Fn(&NearWallModel) -> Vec<(f64, f64)>,
) -> Vec<Series2> {
    study
        .models
        .iter()
        .map(|m| Series2::line(m.id.clone(), points(m)))
        .collect()
}

/// One 3D curve per model, labelled by its id.
fn curves(study: &NearWallResult, points: impl Fn(&NearWallModel) -> Vec<[f64; 3]>) -> Vec<Curve3> {
    study
        .models
        .iter()
        .map(|m| Curve3::new(m.id.clone(), points(m)))
        .collect()
}

/// Columns of a small-multiples figure of `n` panels, and its canvas size.
fn multiples(n: usize) -> (usize, (u32, u32)) {
    let cols = (n as f64).sqrt().ceil().max(1.0) as usize;
    let rows = n.div_ceil(cols);
    let w = (520 * cols as u32).clamp(1200, 2400);
    let h = (430 * rows as u32 + 80).clamp(700, 2400);
    (cols, (w, h))
}

/// The wall study's figures (numbers and captions in `plot::captions`): height against time
/// (whole range and the first 10 µm), the first minute, and small multiples — one panel per
/// model — of the direct window's height and of the paths seen from above.
pub fn write_figures(
    dir: &Path,
    study: &NearWallResult,
    cfg: &NearWallConfig,
) -> Result<Vec<String>> {
    use crate::plot::captions::number;
    use crate::plot::grid::{panel_grid, Aspect, GridPanel};
    let fdir = dir.join("figures");
    std::fs::create_dir_all(&fdir)?;
    let minutes = cfg.prediction_s / 60.0;
    let (where_, surface) = match study.surface {
        Surface::Wall => ("above a wall".to_string(), "the wall"),
        Surface::Channel { depth_m } => (
            format!("in a {:.0} µm channel", depth_m * 1e6),
            "the lower wall",
        ),
    };
    let height = "head centroid height (µm)";
    let kept = |m: &NearWallModel, until_s: f64, t_scale: f64| -> Vec<(f64, f64)> {
        m.prediction
            .samples
            .iter()
            .filter(|s| s[0] <= until_s + 1e-9)
            .map(|s| (s[0] * t_scale, s[3] * 1e6))
            .collect()
    };
    let legend: Vec<(String, plot::Rgb)> = study
        .models
        .iter()
        .enumerate()
        .map(|(i, m)| (m.id.clone(), plot::palette_color(i)))
        .collect();
    let coloured = |pts: Vec<Vec<(f64, f64)>>| -> Vec<Series2> {
        pts.into_iter()
            .enumerate()
            .map(|(i, p)| {
                Series2::line("", p).with_style(
                    plot::Style::line()
                        .with_color(plot::palette_color(i))
                        .with_width(2),
                )
            })
            .collect()
    };
    let whole: Vec<Vec<(f64, f64)>> = study
        .models
        .iter()
        .map(|m| kept(m, f64::INFINITY, 1.0 / 60.0))
        .collect();
    let t_end = whole
        .iter()
        .flatten()
        .map(|p| p.0)
        .fold(0.0f64, f64::max)
        .max(1e-6);
    // The 0–5 µm band, where an accumulating cell stays, as a dark line at 5 µm in panel (b).
    let mut near = coloured(whole.clone());
    near.push(
        Series2::line("", vec![(0.0, 5.0), (t_end, 5.0)]).with_style(
            plot::Style::line()
                .with_color([0x30, 0x30, 0x30])
                .with_width(2),
        ),
    );
    panel_grid(
        &fdir.join("accumulation"),
        &format!(
            "Fig. {}: height of the head {where_}{}, {minutes:.0} min",
            number("accumulation"),
            if surface == "the wall" {
                String::new()
            } else {
                format!(" (above {surface})")
            }
        ),
        (1200, 1000),
        1,
        &[
            GridPanel::new(
                "(a) whole range",
                "t (min)",
                height,
                coloured(whole.clone()),
            ),
            GridPanel::new(
                format!("(b) the first 10 µm (line: 5 µm above {surface})"),
                "t (min)",
                height,
                near,
            )
            .with_y_range(0.0, 10.0),
        ],
        &legend,
    )
    .map_err(|e| anyhow!("accumulation figure: {e}"))?;
    // The first minute, where a cell either settles at the surface or leaves it.
    let early_s = 60.0_f64.min(cfg.prediction_s);
    plot::line_plot(
        &fdir.join("accumulation_first_minute"),
        &format!(
            "Fig. {}: height of the head {where_}, first {early_s:.0} s",
            number("accumulation_first_minute")
        ),
        "t (s)",
        height,
        &lines(study, |m| kept(m, early_s, 1.0)),
    )
    .map_err(|e| anyhow!("accumulation figure: {e}"))?;
    let (cols, size) = multiples(study.models.len());
    let one = |i: usize, pts: Vec<(f64, f64)>| {
        vec![Series2::line("", pts).with_style(
            plot::Style::line()
                .with_color(plot::palette_color(i))
                .with_width(2),
        )]
    };
    let panels: Vec<GridPanel> = study
        .models
        .iter()
        .enumerate()
        .map(|(i, m)| {
            GridPanel::new(
                format!("({}) {}", letter(i), m.id),
                "t (s)",
                height,
                one(
                    i,
                    m.t.iter()
                        .zip(&m.height_m)
                        .map(|(t, h)| (*t, h * 1e6))
                        .collect(),
                ),
            )
        })
        .collect();
    panel_grid(
        &fdir.join("window_height"),
        &format!(
            "Fig. {}: height of the head {where_} in the direct window",
            number("window_height")
        ),
        size,
        cols,
        &panels,
        &[],
    )
    .map_err(|e| anyhow!("window figure: {e}"))?;
    let panels: Vec<GridPanel> = study
        .models
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let xy: Vec<(f64, f64)> = m
                .prediction
                .samples
                .iter()
                .map(|s| (s[1] * 1e6, s[2] * 1e6))
                .collect();
            let mut series = one(i, xy.clone());
            if let Some(p0) = xy.first() {
                series.push(
                    Series2::points("", vec![*p0])
                        .with_style(plot::Style::points().with_color([0x20, 0x20, 0x20])),
                );
            }
            GridPanel::new(
                format!("({}) {}", letter(i), m.id),
                "x (µm)",
                "y (µm)",
                series,
            )
            .with_aspect(Aspect::Equal)
        })
        .collect();
    panel_grid(
        &fdir.join("paths_from_above"),
        &format!(
            "Fig. {}: paths seen from above, {minutes:.0} min {where_}",
            number("paths_from_above")
        ),
        size,
        cols,
        &panels,
        &[],
    )
    .map_err(|e| anyhow!("path figure: {e}"))?;
    let um = |p: [f64; 3]| p.map(|v| v * 1e6);
    plot::projections(
        &fdir.join("window_from_above"),
        &format!(
            "Fig. {}: direct window {where_}, (a) from above, (b) from the side",
            number("window_from_above")
        ),
        ["x (µm)", "y (µm)", "z (µm)"],
        &curves(study, |m| {
            m.positions.iter().map(|p| um(p.to_array())).collect()
        }),
        &[Projection::Xy, Projection::Xz],
        true,
    )
    .map_err(|e| anyhow!("window path figure: {e}"))?;
    Ok([
        "accumulation",
        "accumulation_first_minute",
        "window_height",
        "paths_from_above",
        "window_from_above",
    ]
    .iter()
    .map(|s| format!("figures/{s}.png"))
    .collect())
}

/// Panel letter `i` (a, b, …, z, then aa, ab, …).
fn letter(i: usize) -> String {
    let a = |k: usize| (b'a' + k as u8) as char;
    if i < 26 {
        a(i).to_string()
    } else {
        format!("{}{}", a(i / 26 - 1), a(i % 26))
    }
}

/// Where a model's 15-minute numbers rest on less than the window check shows: the map
/// borrowed blocked nodes in more than a tenth of its look-ups, handed periods to the direct
/// driver, or stopped early; in a channel, the model's predicted path came within the
/// near-wall distance of a wall after its window (measured: there the map and a direct run
/// part within a minute, docs/boundaries.md "The study near a wall").
pub fn warnings(study: &NearWallResult) -> Vec<String> {
    let mut w = Vec::new();
    for m in &study.models {
        let p = &m.prediction;
        let c = &p.cost;
        if matches!(study.surface, Surface::Channel { .. }) && p.fraction_near_wall > 0.0 {
            w.push(format!(
                "model {}: in the channel its predicted path reaches a wall ({:.0} % of the time within the near-wall distance); there the map is not established — checked against a 90 s direct run of preset M, it followed to 0.5 µm for 20 s and then picked the other wall (docs/boundaries.md) — so its class, wall, turning and distance are indicative, not results",
                m.id,
                100.0 * p.fraction_near_wall
            ));
        }
        if c.substituted > p.periods_table / 10 {
            w.push(format!(
                "model {}: {} of the map's look-ups borrowed a blocked node's value ({} periods from the table): the cell lived next to states it cannot start from, where the map is least exact; its window check ({:.2} %) may understate the error",
                m.id, c.substituted, p.periods_table, 100.0 * m.check.relative
            ));
        }
        if p.periods_direct > 0 {
            w.push(format!(
                "model {}: {} periods were outside the table and simulated directly",
                m.id, p.periods_direct
            ));
        }
        if let Some(f) = &p.failure {
            w.push(format!(
                "model {}: the prediction stopped at {:.1} s: {f}",
                m.id, p.until_s
            ));
        }
    }
    w
}

/// `report.md` of the study near a surface, the figures `figs` (from [`write_figures`]) with
/// their numbers and captions.
pub fn write_report(
    dir: &Path,
    study: &NearWallResult,
    cfg: &NearWallConfig,
    figs: &[String],
    seconds: f64,
) -> Result<()> {
    let mut r = String::new();
    let minutes = cfg.prediction_s / 60.0;
    writeln!(r, "# spermsim study near a surface\n")?;
    writeln!(
        r,
        "{} models started with the head centroid {:.1} µm {}, head axis parallel to the wall, flat side facing it, at beat phase 0; viscosity {:.3} mPa·s. Wall time {:.1} s (spermsim {}).\n",
        study.models.len(),
        cfg.start_height_m * 1e6,
        start_text(study.surface),
        cfg.viscosity_pa_s * 1e3,
        seconds,
        env!("CARGO_PKG_VERSION")
    )?;
    writeln!(r, "## Method\n")?;
    writeln!(
        r,
        "* **Hydrodynamics**: regularised Stokeslets on head ({} force points) and flagellum, {} (docs/boundaries.md); contact by the short-range repulsion; no surface point may cross a wall.",
        cfg.force_points,
        match study.surface {
            Surface::Wall => "the wall by regularised Blakelets",
            Surface::Channel { .. } =>
                "each wall by its regularised Blakelet image and the walls' mutual reflections by the channel's tabulated exact remainder",
        }
    )?;
    writeln!(
        r,
        "* **Direct window**: {:.2} s per model by the Dormand–Prince 5(4) driver at {:.1} nm per step; CASA of the path projected on the wall (what a chamber records).",
        cfg.direct_s,
        cfg.tolerance_m * 1e9
    )?;
    writeln!(
        r,
        "* **{minutes:.0}-minute prediction**: each model's period map — the one-period displacement tabulated on demand over height × pitch × roll ({} heights {:.1}–{:.1} µm, pitches {:.0}° to {:.0}°, {} rolls), the wall's part interpolated (bilinear in height and pitch, trigonometric in roll) on top of {}, iterated once per beat period. {}Where the table has no answer the period is simulated directly (at most {} per model).",
        cfg.grid().heights_m.len(),
        cfg.grid().heights_m[0] * 1e6,
        cfg.grid().heights_m.last().unwrap_or(&0.0) * 1e6,
        cfg.pitches_rad.first().unwrap_or(&0.0).to_degrees(),
        cfg.pitches_rad.last().unwrap_or(&0.0).to_degrees(),
        cfg.rolls,
        match study.surface {
            Surface::Wall => "the exact free-space displacement",
            Surface::Channel { .. } => "the displacement of one period on the mid-plane",
        },
        match study.surface {
            Surface::Wall => "Above the table's top the free-space displacement is composed. ",
            Surface::Channel { .. } => "",
        },
        cfg.max_direct_periods
    )?;
    writeln!(
        r,
        "* **Check**: every model's map is iterated from the same start as its direct window and compared period by period; the largest in-plane position mismatch over the window's path length is the relative tolerance of that model's distances (at least {:.0} %).\n",
        MIN_RELATIVE_TOLERANCE * 100.0
    )?;

    writeln!(r, "## Table 1 analog near the surface\n")?;
    writeln!(r, "The ranking rule: {RANKING_RULE}.\n")?;
    writeln!(
        r,
        "| rank | model | at the end | path | mean height (µm) | time within {:.0} µm | distance after {minutes:.0} min (µm) | reaches {:.0} µm at (min) |",
        cfg.near_wall_m * 1e6,
        cfg.target_distance_m * 1e6
    )?;
    writeln!(r, "| --- | --- | --- | --- | --- | --- | --- | --- |")?;
    for row in &study.table1 {
        let m = model_by_id(study, &row.id);
        let p = &m.prediction;
        let stopped = match &p.failure {
            Some(f) => format!(" (stopped at {:.0} s: {f})", p.until_s),
            None => String::new(),
        };
        writeln!(
            r,
            "| {} | {} {} | {}{} | {} | {:.1} | {:.1} % | {:.0} ± {:.0} | {} |",
            rank_text(row.rank),
            m.id,
            m.name,
            accumulation_text(p.accumulation),
            stopped,
            turning_text(p.turning),
            p.mean_height_m * 1e6,
            100.0 * p.fraction_near_wall,
            row.distance_m.0 * 1e6,
            row.distance_m.1 * 1e6,
            match p.reach_s {
                Some(t) => format!("{:.2}", t / 60.0),
                None => "not reached".into(),
            }
        )?;
    }
    writeln!(
        r,
        "\n\"At the surface\": at least half of the last third of the window within {:.0} µm of a wall; {}. Path from above: \"circles\" turned at least 360° about the wall normal, \"curves\" 30°–360°, \"straight\" less.\n",
        cfg.near_wall_m * 1e6,
        match study.surface {
            Surface::Wall =>
                "\"escaped\": more than 60 µm above the wall at the end; \"nearby\": neither",
            Surface::Channel { .. } =>
                "\"nearby\": otherwise (in a channel a cell cannot escape: it stays between the walls)",
        }
    )?;
    let at: Vec<&str> = study
        .models
        .iter()
        .filter(|m| m.prediction.accumulation == Accumulation::AtSurface)
        .map(|m| m.id.as_str())
        .collect();
    let circles: Vec<&str> = study
        .models
        .iter()
        .filter(|m| m.prediction.turning == Turning::Circles)
        .map(|m| m.id.as_str())
        .collect();
    writeln!(
        r,
        "**Accumulation**: {} of {} models end at the surface ({}). **Circling near the surface** (the paper's claim for asymmetric and small heads): {} ({}).\n",
        at.len(),
        study.models.len(),
        if at.is_empty() { "none".into() } else { at.join(", ") },
        if circles.is_empty() { "no model circles".to_string() } else { format!("{} circle", circles.len()) },
        if circles.is_empty() { "—".into() } else { circles.join(", ") }
    )?;

    let warns = warnings(study);
    if !warns.is_empty() {
        writeln!(r, "## Warnings\n")?;
        for w in &warns {
            writeln!(r, "* {w}")?;
        }
        writeln!(r)?;
    }
    writeln!(r, "## The direct window (CASA of the projected path)\n")?;
    let far = match study.surface {
        spermsim::study::near_wall::Surface::Channel { .. } => "on the mid-plane",
        spermsim::study::near_wall::Surface::Wall => "far from the wall",
    };
    writeln!(
        r,
        "The wall's effect is told apart from the method's by the same cell swum by the same \
         nonlocal method {far} (one period of the period map's base): its progression speed \
         is the baseline column, and the window's VSL is to be read against it, not against \
         the free-space RFT study.\n"
    )?;
    writeln!(r, "| model | closest gap (µm) | mean height (µm) | final height (µm) | mean pitch (°) | VCL (µm/s) | VSL (µm/s) | baseline speed {far} (µm/s) | LIN | ALH (µm) | BCF (Hz) |")?;
    writeln!(
        r,
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    )?;
    for m in &study.models {
        let d = &m.direct;
        let c = casa_row(&m.casa);
        writeln!(
            r,
            "| {} | {:.2} | {:.2} | {:.2} | {:.1} | {} | {} | {:.2} | {} | {} | {} |",
            m.id,
            d.min_gap_m * 1e6,
            d.mean_height_m * 1e6,
            d.final_height_m * 1e6,
            d.mean_pitch_deg,
            c[0],
            c[1],
            m.baseline_speed_m_s * 1e6,
            c[3],
            c[4],
            c[5]
        )?;
    }
    if let Some(note) = bcf_note(study, cfg) {
        writeln!(r, "\n{note}")?;
    }
    writeln!(r, "\n## The period map against the direct window\n")?;
    writeln!(r, "| model | periods | height (µm) | position (µm) | angle (°) | relative | nodes (blocked) | substituted look-ups | direct periods | solves | seconds |")?;
    writeln!(
        r,
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    )?;
    for m in &study.models {
        let c = &m.check;
        let k = &m.prediction.cost;
        writeln!(
            r,
            "| {} | {} | {:.3} | {:.3} | {:.2} | {:.2} % | {} ({}) | {} | {} | {} | {:.1} |",
            m.id,
            c.periods,
            c.height_m * 1e6,
            c.position_m * 1e6,
            c.angle_rad.to_degrees(),
            100.0 * c.relative,
            k.tabulated,
            k.missing,
            k.substituted,
            k.direct_periods,
            k.evaluations + m.direct_steps.2,
            m.seconds
        )?;
    }
    writeln!(
        r,
        "\nA blocked node is a state the cell cannot start from (part of it through a wall); a look-up that needs one uses the wall's part of the nearest clear node at the same height and roll (docs/boundaries.md). Tolerances of the distances in Table 1: {}.\n",
        study
            .models
            .iter()
            .map(|m| format!("{} ±{:.0} µm", m.id, distance_tolerance(m) * 1e6))
            .collect::<Vec<_>>()
            .join(", ")
    )?;
    writeln!(r, "## Figures\n")?;
    for f in figs {
        let stem = Path::new(f)
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("");
        match crate::plot::captions::caption(stem) {
            Some(c) => writeln!(
                r,
                "![Fig. {}]({f})\n\n*Fig. {}.* {}\n",
                c.number, c.number, c.caption
            )?,
            None => writeln!(r, "![{f}]({f})")?,
        }
    }
    writeln!(
        r,
        "\nTables: `table1.csv`, `models.csv`, `accumulation.csv` (height of every model against time); `summary.json` has every number."
    )?;
    let mut f = std::fs::File::create(dir.join("report.md")).context("report.md")?;
    f.write_all(r.as_bytes())?;
    Ok(())
}

#[derive(Serialize)]
struct Summary<'a> {
    spermsim_version: &'static str,
    surface: Surface,
    start_height_um: f64,
    window_s: f64,
    prediction_s: f64,
    viscosity_pa_s: f64,
    force_points: usize,
    tolerance_um: f64,
    ranking_rule: &'static str,
    seconds: f64,
    warnings: Vec<String>,
    table1: Vec<SummaryRow<'a>>,
}

#[derive(Serialize)]
struct SummaryRow<'a> {
    id: &'a str,
    name: &'a str,
    rank_best: usize,
    rank_worst: usize,
    accumulation: Accumulation,
    turning: Turning,
    distance_um: f64,
    distance_tolerance_um: f64,
    reach_target_s: Option<f64>,
    mean_height_um: f64,
    final_height_um: f64,
    fraction_within_near_wall: f64,
    turn_deg: f64,
    radius_um: Option<f64>,
    predicted_until_s: f64,
    failure: Option<&'a str>,
    window: &'a spermsim::swim::bounded::BoundarySummary,
    casa: &'a CasaOutcome,
    check: &'a spermsim::study::near_wall::MapCheck,
    cost: &'a spermsim::swim::period_map::LazyMapCost,
}

fn write_summary(
    dir: &Path,
    study: &NearWallResult,
    cfg: &NearWallConfig,
    seconds: f64,
) -> Result<()> {
    let rows = study
        .table1
        .iter()
        .map(|row| {
            let m = model_by_id(study, &row.id);
            let p = &m.prediction;
            SummaryRow {
                id: &m.id,
                name: &m.name,
                rank_best: row.rank.0,
                rank_worst: row.rank.1,
                accumulation: p.accumulation,
                turning: p.turning,
                distance_um: row.distance_m.0 * 1e6,
                distance_tolerance_um: row.distance_m.1 * 1e6,
                reach_target_s: p.reach_s,
                mean_height_um: p.mean_height_m * 1e6,
                final_height_um: p.final_height_m * 1e6,
                fraction_within_near_wall: p.fraction_near_wall,
                turn_deg: p.turn_rad.to_degrees(),
                radius_um: p.radius_m.is_finite().then_some(p.radius_m * 1e6),
                predicted_until_s: p.until_s,
                failure: p.failure.as_deref(),
                window: &m.direct,
                casa: &m.casa,
                check: &m.check,
                cost: &p.cost,
            }
        })
        .collect();
    let s = Summary {
        spermsim_version: env!("CARGO_PKG_VERSION"),
        surface: study.surface,
        start_height_um: cfg.start_height_m * 1e6,
        window_s: cfg.direct_s,
        prediction_s: cfg.prediction_s,
        viscosity_pa_s: cfg.viscosity_pa_s,
        force_points: cfg.force_points,
        tolerance_um: cfg.tolerance_m * 1e6,
        ranking_rule: RANKING_RULE,
        seconds,
        warnings: warnings(study),
        table1: rows,
    };
    let f = std::fs::File::create(dir.join("summary.json")).context("summary.json")?;
    serde_json::to_writer_pretty(std::io::BufWriter::new(f), &s)?;
    Ok(())
}
