//! Limits on the counts a study's options imply, checked before anything runs, so that no
//! option can abort the run half-way, swap the machine or run for days: each option has a hard
//! limit, and the memory of the stored paths and the time of the two costly stages (the
//! populations and the direct check) are estimated from the options and refused above a limit,
//! with an error that names the options and says what they would need.
//!
//! The estimates use the costs measured on the 2-core development machine when idle
//! ([`SECONDS_PER_CELL_PERIOD`], [`SECONDS_PER_MOBILITY_SOLVE`]), so they are lower bounds on a
//! busy machine; the limits are generous against the defaults (the default study needs ~60 MB
//! and ~10 s).

use super::{Args, DirectArg, SensitivityArg};
use anyhow::{bail, Result};
use spermsim::scenario::BeatConfig;
use spermsim::study::{DirectScope, StudyConfig};

/// Longest free-swimming run (s): the trajectory keeps every step (~64 B × 100 steps per beat
/// period), 15 models × 300 s at 20 Hz ≈ 0.6 GB.
pub const MAX_DURATION_S: f64 = 300.0;
/// Longest prediction window (minutes): one day.
pub const MAX_PREDICT_MINUTES: f64 = 1440.0;
/// Most cells per model.
pub const MAX_POPULATION: usize = 10_000;
/// Most RK4 steps per beat period of the direct check.
pub const MAX_DIRECT_STEPS: usize = 1024;
/// Most memory the stored paths may take (bytes): 2 GiB.
pub const MAX_MEMORY_BYTES: f64 = 2.0 * 1024.0 * 1024.0 * 1024.0;
/// Longest estimated wall time of the populations and the direct check (s): 2 hours.
pub const MAX_ESTIMATED_S: f64 = 7200.0;
/// Cost of one population cell over one beat period (s, one core, idle machine).
pub const SECONDS_PER_CELL_PERIOD: f64 = 1.5e-7;
/// Cost of one mobility solve of the direct check (s, one core, RFT, idle machine).
pub const SECONDS_PER_MOBILITY_SOLVE: f64 = 1.4e-5;
/// Cost of one model under `--sensitivity full` (s, one core): its emergent beat (a limit cycle
/// of the elastic flagellum) and one beat period of regularised Stokeslets on head and
/// flagellum (measured: ~90 s per model on the loaded machine; the idle figure is lower).
pub const SECONDS_PER_FULL_VARIANT_MODEL: f64 = 45.0;
/// Bytes per stored trajectory step (pose + time).
const TRAJECTORY_STEP_BYTES: f64 = 64.0;
/// Bytes per stored population sample (time + position).
const POPULATION_SAMPLE_BYTES: f64 = 32.0;
/// Highest beat frequency assumed when the beat's own is not known in advance (Hz).
const MAX_EMERGENT_FREQUENCY_HZ: f64 = 40.0;

/// The command-line spelling of a value.
fn name(v: impl clap::ValueEnum) -> String {
    v.to_possible_value()
        .map(|p| p.get_name().to_string())
        .unwrap_or_default()
}

fn gb(bytes: f64) -> String {
    if bytes >= 1e9 {
        format!("{:.1} GB", bytes / 1e9)
    } else {
        format!("{:.0} MB", bytes / 1e6)
    }
}

fn duration(s: f64) -> String {
    if s >= 3600.0 {
        format!("{:.1} h", s / 3600.0)
    } else if s >= 60.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{s:.0} s")
    }
}

/// Check every count against its limit; `threads` is the number of worker threads.
pub fn check(a: &Args, cfg: &StudyConfig, threads: usize) -> Result<()> {
    if a.duration_s > MAX_DURATION_S {
        bail!(
            "--duration-s {}: at most {MAX_DURATION_S} s (every step of every model's run is kept)",
            a.duration_s
        );
    }
    if a.predict_minutes > MAX_PREDICT_MINUTES {
        bail!(
            "--predict-minutes {}: at most {MAX_PREDICT_MINUTES} (one day)",
            a.predict_minutes
        );
    }
    if a.population > MAX_POPULATION {
        bail!(
            "--population {}: at most {MAX_POPULATION} cells per model",
            a.population
        );
    }
    if a.direct_steps > MAX_DIRECT_STEPS {
        bail!(
            "--direct-steps {}: at most {MAX_DIRECT_STEPS} RK4 steps per beat period",
            a.direct_steps
        );
    }
    if a.direct_horizon_s > a.predict_minutes * 60.0 && matches!(a.direct, DirectArg::Quick) {
        bail!(
            "--direct-horizon-s {}: longer than the prediction window ({} s); use --direct all",
            a.direct_horizon_s,
            a.predict_minutes * 60.0
        );
    }
    let models = cfg.cells.len() as f64;
    let f_hz = match &cfg.model.beat {
        BeatConfig::SwitchPoint(p) => p.frequency_hz,
        _ => MAX_EMERGENT_FREQUENCY_HZ,
    };
    let periods = (cfg.prediction_s * f_hz).max(1.0);
    let samples = (cfg.prediction_s / cfg.sample_interval_s).ceil() + 2.0;
    let threads = threads.max(1) as f64;

    // Memory of the stored paths.
    let trajectory = models
        * cfg.run.duration_s
        * f_hz
        * cfg.run.steps_per_period as f64
        * TRAJECTORY_STEP_BYTES;
    let pop_cells = cfg.population as f64;
    // The study's populations are kept; a sensitivity variant holds up to one per thread more.
    let kept = if a.sensitivity == SensitivityArg::None {
        models
    } else {
        models + threads.min(models)
    };
    let population = kept * pop_cells * samples * POPULATION_SAMPLE_BYTES;
    let memory = trajectory + population;
    if memory > MAX_MEMORY_BYTES {
        bail!(
            "--population {} --duration-s {} --predict-minutes {} for {} models: the stored paths \
             would need {} of memory (trajectories {}, populations {}; limit {}): lower them",
            a.population,
            a.duration_s,
            a.predict_minutes,
            cfg.cells.len(),
            gb(memory),
            gb(trajectory),
            gb(population),
            gb(MAX_MEMORY_BYTES)
        );
    }

    // Time of the populations and the direct check.
    let runs = if cfg.population == 0 {
        0.0
    } else {
        1.0 + match a.sensitivity {
            SensitivityArg::None => 0.0,
            SensitivityArg::Cheap => {
                cfg.sensitivity.rotational_diffusion_factors.len() as f64
                    + (cfg.sensitivity.seeds.saturating_sub(1)) as f64
                    + 0.3
            }
            SensitivityArg::Full => {
                cfg.sensitivity.rotational_diffusion_factors.len() as f64
                    + (cfg.sensitivity.seeds.saturating_sub(1)) as f64
                    + 1.3
            }
        }
    };
    let pop_s = runs * models * pop_cells * periods * SECONDS_PER_CELL_PERIOD / threads;
    let checked = match cfg.direct {
        DirectScope::None => 0.0,
        DirectScope::Normal => 1.0,
        DirectScope::All => models,
    };
    let check_periods = match cfg.direct_horizon_s {
        Some(h) => (h * f_hz).min(periods),
        None => periods,
    };
    let solves = checked * check_periods * (2.0 * cfg.direct_options.steps_per_period as f64 + 1.0);
    let direct_s = solves * SECONDS_PER_MOBILITY_SOLVE / threads.min(checked.max(1.0));
    let full_s = if a.sensitivity == SensitivityArg::Full {
        models * SECONDS_PER_FULL_VARIANT_MODEL / threads.min(models)
    } else {
        0.0
    };
    let pop_s = pop_s + full_s;
    if pop_s + direct_s > MAX_ESTIMATED_S {
        bail!(
            "--population {} --predict-minutes {} --direct {} --sensitivity {}: the populations \
             and the direct check would take at least {} on {} threads (populations and variants {}, \
             direct {}; limit {}): lower them",
            a.population,
            a.predict_minutes,
            name(a.direct),
            name(a.sensitivity),
            duration(pop_s + direct_s),
            threads,
            duration(pop_s),
            duration(direct_s),
            duration(MAX_ESTIMATED_S)
        );
    }
    Ok(())
}
