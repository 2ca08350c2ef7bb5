//! `spermsim sweep`: parameter and morphology sweeps, run locally on every core or as a Slurm
//! job array, collected into one tidy table (docs/sweep.md).
//!
//! **Why this shape.** A sweep is a list of complete run configs (points) derived from a base
//! config and axes. Each point is an independent job that runs through the same code as
//! `spermsim run` and writes its result atomically to its own file, so the two executors — a
//! local rayon pool and a Slurm array whose tasks call this binary again — run the same points
//! and give the same numbers, a killed sweep loses at most the points in flight, and
//! `collect` only reads files. Nothing is home-made that Slurm already does (queueing,
//! placement, requeueing); spermsim writes the script, submits it and reads the results.
//!
//! - `file` — the sweep file, checked key by key;
//! - `design` — grid, random and Latin points, per-point seeds;
//! - `prepare` — the points' run configs, the sweep hash, the up-front check of every config;
//! - `layout` — the directory: manifest, point directories, durable atomic writes;
//! - `exec` — running points (one, or many in parallel);
//! - `reach` — the chance to reach a distance, from one run's screw motion;
//! - `slurm` — the job array script, submission, the queue;
//! - `collect` — `results.csv`, `results.parquet` and the heat maps.

pub mod collect;
pub mod design;
pub mod exec;
pub mod file;
pub mod layout;
pub mod prepare;
pub mod reach;
pub mod slurm;

use crate::export::output_dir::{replace_dir, temp_dir_for};
use anyhow::{anyhow, bail, Context, Result};
use clap::{Parser, Subcommand};
use layout::{count, read_manifest, statuses, write_durable, Counts, Status, MANIFEST};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// A sweep that ended with points failed or unfinished: reported with exit status `code`
/// (1, or the Slurm array's own status), not the 2 of a user's mistake.
#[derive(Debug, thiserror::Error)]
#[error("{message}")]
pub struct Unfinished {
    /// Exit status.
    pub code: u8,
    /// What is left.
    pub message: String,
}

/// Arguments of `spermsim sweep`.
#[derive(Debug, Parser)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct Args {
    /// `status DIR`, `collect DIR`; without one: run the sweep file.
    #[command(subcommand)]
    pub command: Option<Sub>,
    /// Sweep file (TOML; docs/sweep.md).
    #[arg(required = true)]
    pub sweep: Option<PathBuf>,
    /// Output directory. Created; a re-run of the same sweep into it resumes (finished points
    /// are skipped); another sweep's directory is refused.
    #[arg(long, required = true)]
    pub out: Option<PathBuf>,
    /// Run the points as a Slurm job array (writes DIR/sweep.sbatch and submits it).
    #[arg(long)]
    pub slurm: bool,
    /// One extra `#SBATCH` option for the array, e.g. `--sbatch-arg=--time=01:00:00`
    /// (repeatable).
    #[arg(
        long = "sbatch-arg",
        requires = "slurm",
        allow_hyphen_values = true,
        value_name = "ARG"
    )]
    pub sbatch_args: Vec<String>,
    /// Array tasks; task i runs points i, i + N, … (default: one per point, at most 1000).
    #[arg(long, requires = "slurm", value_name = "N")]
    pub tasks: Option<usize>,
    /// Return when the array has finished (then collect), with its exit status.
    #[arg(long, requires = "slurm")]
    pub wait: bool,
    /// Only write DIR/sweep.sbatch; submit nothing.
    #[arg(long, requires = "slurm")]
    pub dry_run: bool,
    /// Run failed points again too (finished points are otherwise skipped).
    #[arg(long)]
    pub retry_failed: bool,
    /// No progress bar or summary line.
    #[arg(long)]
    pub quiet: bool,
}

/// The subcommands of `spermsim sweep`.
#[derive(Debug, Subcommand)]
pub enum Sub {
    /// Points done / failed / pending, and the Slurm job if one was submitted.
    Status {
        /// Sweep directory.
        dir: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Write DIR/results.csv and DIR/results.parquet (and the map figure of a two-axis grid).
    Collect {
        /// Sweep directory.
        dir: PathBuf,
        /// No summary line.
        #[arg(long)]
        quiet: bool,
    },
    /// Run one array task's share of the points (what DIR/sweep.sbatch calls).
    #[command(hide = true)]
    RunTask {
        /// Sweep directory.
        dir: PathBuf,
        /// This task's index, 0 … tasks − 1.
        #[arg(long)]
        task: usize,
        /// Number of tasks the points are shared among.
        #[arg(long)]
        tasks: usize,
        /// Run failed points again too.
        #[arg(long)]
        retry_failed: bool,
    },
}

/// Entry point.
pub fn run(args: &Args) -> Result<()> {
    match &args.command {
        Some(Sub::Status { dir, json }) => status(dir, *json),
        Some(Sub::Collect { dir, quiet }) => {
            let c = collect::collect(dir)?;
            if !quiet {
                eprintln!("{}: {} → {}", dir.display(), c.counts, names(&c.files));
            }
            Ok(())
        }
        Some(Sub::RunTask {
            dir,
            task,
            tasks,
            retry_failed,
        }) => run_task(dir, *task, *tasks, *retry_failed),
        None => start(args),
    }
}

fn names(files: &[PathBuf]) -> String {
    files
        .iter()
        .filter_map(|f| f.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A spinner for the checks before the first point runs (every point's config through the
/// run's own checks, each head's resistance: seconds for a large sweep), so the sweep is never
/// silent before its bar appears.
fn preparing(quiet: bool) -> indicatif::ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let s = indicatif::ProgressBar::new_spinner();
    s.set_message("sweep: checking every point's config before the first run…");
    s.enable_steady_tick(std::time::Duration::from_millis(120));
    s
}

fn bar(n: usize, quiet: bool) -> Result<indicatif::ProgressBar> {
    if quiet || !std::io::stderr().is_terminal() {
        return Ok(indicatif::ProgressBar::hidden());
    }
    let b = indicatif::ProgressBar::new(n as u64);
    b.set_style(
        indicatif::ProgressStyle::with_template(
            "sweep [{bar:40}] {pos}/{len} points {msg} ({elapsed}, {eta} left)",
        )
        .map_err(|e| anyhow!("{e}"))?
        .progress_chars("=> "),
    );
    Ok(b)
}

/// The points still to run: unfinished ones, and failed ones with `retry_failed`.
fn to_run(results: &[Option<layout::PointResult>], retry_failed: bool) -> Vec<usize> {
    results
        .iter()
        .enumerate()
        .filter(|(_, r)| match r {
            None => true,
            Some(r) => retry_failed && r.status == Status::Failed,
        })
        .map(|(i, _)| i)
        .collect()
}

fn is_empty_dir(p: &Path) -> bool {
    std::fs::read_dir(p)
        .map(|mut d| d.next().is_none())
        .unwrap_or(false)
}

fn unfinished(dir: &Path, c: &Counts, code: u8) -> anyhow::Error {
    anyhow::Error::new(Unfinished {
        code,
        message: format!(
            "{}: {c} (see `spermsim sweep status {}`)",
            dir.display(),
            dir.display()
        ),
    })
}

/// `spermsim sweep SWEEP.toml --out DIR [--slurm …]`.
fn start(args: &Args) -> Result<()> {
    let sweep_path = args.sweep.as_deref().expect("clap requires SWEEP");
    let out = args.out.as_deref().expect("clap requires --out");
    if args.slurm {
        slurm::check_sbatch_args(&args.sbatch_args)?;
        if args.tasks == Some(0) {
            bail!("--tasks 0: at least one array task");
        }
    }
    let spinner = preparing(args.quiet);
    let sweep = file::read(sweep_path)?;
    let sweep_text = sweep.text.clone();
    let prepared = prepare::prepare(sweep)?;
    let n = prepared.points.len();

    // The directory: a new one is built in a staging sibling and moved into place only once
    // every point's config has passed the run's own checks.
    let (todo, setups) = if out.join(MANIFEST).is_file() {
        let m = read_manifest(out)?;
        if m.sweep_hash != prepared.manifest.sweep_hash {
            bail!(
                "--out {}: holds another sweep (from {}); {} differs from it (points, base \
                 config, the files it names, or settings): choose another --out",
                out.display(),
                m.sweep_file,
                sweep_path.display()
            );
        }
        slurm::refuse_if_active(out)?;
        let results = statuses(out, &m)?;
        let todo = to_run(&results, args.retry_failed);
        prepare::write_configs(&prepared, out, &todo)?;
        let setups = prepare::validate(&prepared, out, &todo)?;
        (todo, setups)
    } else {
        if out.exists() && !(out.is_dir() && is_empty_dir(out)) {
            bail!(
                "--out {}: exists and is not a sweep directory (no {MANIFEST}); choose another directory",
                out.display()
            );
        }
        let tmp = temp_dir_for(out)?;
        let all: Vec<usize> = (0..n).collect();
        let built = (|| -> Result<Vec<crate::commands::run::Setup>> {
            prepare::write_configs(&prepared, &tmp, &all)?;
            let setups = prepare::validate(&prepared, &tmp, &all)?;
            write_durable(&tmp.join("sweep.toml"), sweep_text.as_bytes())?;
            write_durable(
                &tmp.join(MANIFEST),
                &serde_json::to_vec_pretty(&prepared.manifest)?,
            )?;
            Ok(setups)
        })();
        match built {
            Ok(s) => {
                replace_dir(&tmp, out, "sweep")?;
                (all, s)
            }
            Err(e) => {
                let _ = std::fs::remove_dir_all(&tmp);
                return Err(e);
            }
        }
    };
    spinner.finish_and_clear();
    let manifest = &prepared.manifest;

    if !args.slurm {
        let b = bar(todo.len(), args.quiet)?;
        let ran = exec::run_points(out, manifest, &todo, Some(setups), &b, false)?;
        b.finish_and_clear();
        let c = collect::collect(out)?;
        if !args.quiet {
            eprintln!(
                "{}: ran {} ({} failed); {} → {}",
                out.display(),
                ran.done + ran.failed,
                ran.failed,
                c.counts,
                names(&c.files)
            );
        }
        if c.counts.failed > 0 || c.counts.pending > 0 {
            return Err(unfinished(out, &c.counts, 1));
        }
        return Ok(());
    }

    // Slurm: the configs are checked; the tasks load them again where they run.
    drop(setups);
    let tasks = args.tasks.unwrap_or(n.clamp(1, 1000));
    let mut task_ids: Vec<usize> = todo.iter().map(|i| i % tasks).collect();
    task_ids.sort_unstable();
    task_ids.dedup();
    if task_ids.is_empty() {
        let c = collect::collect(out)?;
        if !args.quiet {
            eprintln!(
                "{}: nothing to run; {} → {}",
                out.display(),
                c.counts,
                names(&c.files)
            );
        }
        return Ok(());
    }
    let dir = file::absolute(out);
    let exe = std::env::current_exe().context("cannot find the spermsim binary")?;
    let spec = slurm::array_spec(&task_ids);
    let text = slurm::script(
        &dir,
        &exe,
        tasks,
        &spec,
        &args.sbatch_args,
        args.retry_failed,
    );
    std::fs::create_dir_all(dir.join("slurm"))
        .with_context(|| format!("cannot create {}", dir.join("slurm").display()))?;
    let script = dir.join("sweep.sbatch");
    write_durable(&script, text.as_bytes())?;
    if args.dry_run {
        if !args.quiet {
            eprintln!(
                "{}: {} array tasks over {} points to run (array {spec}); submit with `sbatch {}`",
                script.display(),
                task_ids.len(),
                todo.len(),
                script.display()
            );
        }
        return Ok(());
    }
    let (job, code) = slurm::submit(&dir, &script, tasks, &spec, args.wait)?;
    if !args.quiet {
        eprintln!(
            "submitted Slurm job {job}: {} array tasks over {} points (array {spec}){}",
            task_ids.len(),
            todo.len(),
            if args.wait { "; waiting" } else { "" }
        );
    }
    let Some(code) = code else {
        return Ok(());
    };
    let c = collect::collect(&dir)?;
    if !args.quiet {
        eprintln!(
            "job {job} finished with status {code}; {} → {}",
            c.counts,
            names(&c.files)
        );
    }
    if code != 0 || c.counts.failed > 0 || c.counts.pending > 0 {
        return Err(unfinished(out, &c.counts, code.clamp(1, 255) as u8));
    }
    Ok(())
}

/// `spermsim sweep run-task DIR --task i --tasks N`: the unfinished points i, i + N, … in
/// parallel on this task's CPUs, one log line each.
fn run_task(dir: &Path, task: usize, tasks: usize, retry_failed: bool) -> Result<()> {
    if tasks == 0 || task >= tasks {
        bail!("--task {task} --tasks {tasks}: need 0 ≤ task < tasks");
    }
    let m = read_manifest(dir)?;
    // Only this task's share is read: a thousand tasks do not each read every result.
    let mut todo: Vec<usize> = Vec::new();
    for i in (task..m.points.len()).step_by(tasks) {
        let pending = match layout::read_result(dir, &m.points[i].id)? {
            None => true,
            Some(r) => retry_failed && r.status == Status::Failed,
        };
        if pending {
            todo.push(i);
        }
    }
    println!(
        "spermsim sweep task {task} of {tasks} on {}: {} points to run",
        layout::hostname(),
        todo.len()
    );
    let c = exec::run_points(
        dir,
        &m,
        &todo,
        None,
        &indicatif::ProgressBar::hidden(),
        true,
    )?;
    if c.failed > 0 {
        return Err(anyhow::Error::new(Unfinished {
            code: 1,
            message: format!("task {task}: {} of {} points failed", c.failed, todo.len()),
        }));
    }
    Ok(())
}

/// `spermsim sweep status DIR`.
fn status(dir: &Path, json: bool) -> Result<()> {
    let m = read_manifest(dir)?;
    let results = statuses(dir, &m)?;
    let c = count(&results);
    let subs = slurm::submissions(dir)?;
    let last = subs.last();
    let queue = last.and_then(|s| slurm::queued(&s.job_id));
    let failed: Vec<(&str, &str)> = results
        .iter()
        .flatten()
        .filter(|r| r.status == Status::Failed)
        .map(|r| (r.id.as_str(), r.error.as_deref().unwrap_or("")))
        .collect();
    if json {
        let v = serde_json::json!({
            "dir": dir.display().to_string(),
            "points": c.total(),
            "done": c.done,
            "failed": c.failed,
            "pending": c.pending,
            "slurm": last.map(|s| serde_json::json!({
                "job_id": s.job_id,
                "tasks": s.tasks,
                "array": s.array,
                "queued": queue.as_ref().map(|q| q.iter().map(|(t, st)| serde_json::json!({"task": t, "state": st})).collect::<Vec<_>>()),
            })),
            "failed_points": failed.iter().map(|(id, e)| serde_json::json!({"id": id, "error": e})).collect::<Vec<_>>(),
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    println!("{}: {c}", dir.display());
    if let Some(s) = last {
        let state = match &queue {
            None => "queue unknown (squeue not available here)".to_string(),
            Some(q) if q.is_empty() => "not in the queue (finished)".to_string(),
            Some(q) => {
                let mut by: std::collections::BTreeMap<&str, usize> = Default::default();
                for (_, st) in q {
                    *by.entry(st.as_str()).or_default() += 1;
                }
                let parts: Vec<String> = by
                    .iter()
                    .map(|(st, k)| format!("{k} {}", st.to_lowercase()))
                    .collect();
                format!("in the queue: {}", parts.join(", "))
            }
        };
        println!(
            "Slurm job {} ({} tasks, array {}): {state}",
            s.job_id, s.tasks, s.array
        );
    }
    for (id, e) in failed.iter().take(10) {
        println!("failed {id}: {e}");
    }
    if failed.len() > 10 {
        println!("… and {} more failed points", failed.len() - 10);
    }
    Ok(())
}
