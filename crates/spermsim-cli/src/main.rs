//! `spermsim` — command-line front end.
//!
//! Every subcommand lives in its own module under `commands/` of the `spermsim_cli` library;
//! this file only parses the command line and turns errors into one-line messages with a
//! non-zero exit status (a user's mistake never ends in a panic or a backtrace).

use clap::{Parser, Subcommand};
use spermsim_cli::commands;
use std::io::Write;

/// spermsim simulates how a human sperm cell swims: its head and beating flagellum in the
/// viscous (Stokes) flow of a saline or a thicker medium, free or near a wall. It predicts the
/// path and the CASA measures (VCL, VSL, LIN, ALH, BCF) of the 15 WHO morphology models of
/// the paper or of your own cell, how far a cell gets in 15 minutes, and how a population
/// spreads. Start with `spermsim presets`, then `spermsim run --example-config`.
#[derive(Debug, Parser)]
#[command(
    name = "spermsim",
    version,
    about = "spermsim — simulate how human sperm cells of normal and abnormal morphology swim \
             (3D Stokes flow: head, beating flagellum, walls), with CASA measures, 15-minute \
             predictions and the paper's study of the 15 WHO models",
    after_help = "Typical first hour: `spermsim presets`; `spermsim run --example-config > \
                  my-run.toml`; `spermsim run my-run.toml --out run-A`; `spermsim study --out \
                  study`. Every command's options: `spermsim <COMMAND> --help`; the manual is in \
                  README.md and docs/."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// List the 15 WHO cell models of the paper (ids A–O) with sizes, volume and mass.
    Presets(commands::presets::Args),
    /// Print a preset, or a validated cell file, as a complete TOML cell file.
    Cell(commands::cell::Args),
    /// Export a cell's surface mesh (STL, OBJ, VTU, glTF).
    Mesh(commands::mesh::Args),
    /// 6×6 grand resistance matrix of a head or an ellipsoid (SI, about the centroid).
    Resistance(commands::resistance::Args),
    /// Swim one cell (free or clamped): trajectory, snapshots, measures, figures, GIF.
    Run(commands::run::Args),
    /// CASA measures (VCL, VSL, VAP, LIN, STR, WOB, ALH, BCF, MAD, WHO grade) of measured tracks.
    Casa(commands::casa::CasaArgs),
    /// Flagellar beat of one cell with the head held fixed: waveform CSV, plots, beat.json.
    Beat(commands::beat::BeatArgs),
    /// The paper's whole study: 15 models, 15-minute prediction, Table 1, figures, videos, report.
    Study(commands::study::Args),
    /// Parameter and morphology sweeps, locally or as a Slurm job array, in one table.
    Sweep(commands::sweep::Args),
    /// The interactive 3D page (viewer.html) of a run directory, rebuilt from its files.
    View(commands::view::Args),
    /// Render a cell as a microscope sees it (projected thickness or brightfield, Gaussian PSF) to a PNG.
    Render(commands::render::Args),
    /// Structural similarity (SSIM) of two images, or of a cell model and an image; local map.
    Ssim(commands::ssim::Args),
    /// Fit a head to a micrograph: WHO measurements with uncertainties and a complete cell file.
    FitHead(commands::fit_head::Args),
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Presets(a) => commands::presets::run(a),
        Command::Cell(a) => commands::cell::run(a),
        Command::Mesh(a) => commands::mesh::run(a),
        Command::Resistance(args) => commands::resistance::run(&args),
        Command::Run(a) => commands::run::run(&a),
        Command::Casa(a) => commands::casa::run(&a),
        Command::Beat(a) => commands::beat::run(&a),
        Command::Study(a) => commands::study::run(&a),
        Command::Sweep(a) => commands::sweep::run(&a),
        Command::View(a) => commands::view::run(&a),
        Command::Render(a) => commands::render::run(&a),
        Command::Ssim(a) => commands::ssim::run(&a),
        Command::FitHead(a) => commands::fit_head::run(&a),
    }
}

fn main() -> std::process::ExitCode {
    // Last line of defence for a closed pipe: a `print!` that slipped past
    // `spermsim_cli::stdout::print` panics with "failed printing to stdout"; end quietly as a
    // closed pipe does, not with a backtrace. Every other panic keeps the default report.
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let msg = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if msg.starts_with("failed printing to stdout") && msg.contains("Broken pipe") {
            std::process::exit(spermsim_cli::stdout::CLOSED_PIPE_STATUS.into());
        }
        default_hook(info);
    }));
    match run(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) if spermsim_cli::stdout::is_closed_pipe(&e) => {
            std::process::ExitCode::from(spermsim_cli::stdout::CLOSED_PIPE_STATUS)
        }
        Err(e) => {
            // A sweep with failed or unfinished points exits 1 (or its Slurm array's status);
            // every other error is the user's and exits 2.
            let code = e
                .downcast_ref::<commands::sweep::Unfinished>()
                .map_or(2, |u| u.code);
            // One line: the chain of contexts joined, no backtrace.
            let msg = e
                .chain()
                .map(|c| c.to_string())
                .collect::<Vec<_>>()
                .join(": ");
            let _ = writeln!(std::io::stderr(), "error: {msg}");
            std::process::ExitCode::from(code)
        }
    }
}
