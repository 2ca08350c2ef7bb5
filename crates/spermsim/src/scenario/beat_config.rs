//! The `[beat]` table of run configs: which model drives the flagellum and its parameters, and
//! the one builder of a beat model from it.
//!
//! It lives here, beside the rest of a scenario's assembly, rather than in [`crate::beat`]:
//! the elastohydrodynamic beat is built by [`crate::mechanics`], which itself uses the beat
//! kinematics, so a builder inside `beat` would make `beat` and `mechanics` depend on each
//! other. Here the dependencies point one way: `scenario` → `mechanics` → `beat`.
//!
//! ```toml
//! [beat]
//! model = "switch_point"      # | "planar_wave" | "helical_wave" | "activated_wave" | "waveform_csv" | "elastohydrodynamic"
//! frequency_hz = 20.0         # every other key belongs to the chosen model; unknown keys are errors
//! ```
//!
//! For `model = "waveform_csv"` the keys are `path` (the CSV, relative to the config file) and
//! `period_s`; the library never reads files, so [`build_model`] refuses that variant and the
//! front end builds a [`crate::beat::MeasuredWaveform`] from the parsed rows.
//!
//! For `model = "elastohydrodynamic"` (keys: [`ElastohydrodynamicParams`]) the beat emerges from
//! the active elastic rod of [`crate::mechanics`], run free swimming to its limit cycle in the
//! fluid and with the head of the [`BeatContext`]; [`build_model`] uses saline and the head
//! computed from its surface, [`build_model_with`] what the caller passes.

use crate::beat::switch_point::{SwitchPoint, SwitchPointParams};
use crate::beat::waves::{
    ActivatedWave, ActivatedWaveParams, HelicalWave, HelicalWaveParams, PlanarWave,
    PlanarWaveParams,
};
use crate::beat::{flagellum_base, BeatModel};
use crate::error::{Error, Result};
pub use crate::mechanics::{BeatContext, ElastohydrodynamicParams};
use crate::CellParams;
use serde::{Deserialize, Serialize};

/// Which beat model, with its parameters (serde: internally tagged by `model`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum BeatConfig {
    /// Dynein switch-point model (paper §3).
    SwitchPoint(SwitchPointParams),
    /// Planar travelling wave of the tangent angle.
    PlanarWave(PlanarWaveParams),
    /// Helical wave.
    HelicalWave(HelicalWaveParams),
    /// Dresdner–Katz activated wave (Gallagher & Smith 2018).
    ActivatedWave(ActivatedWaveParams),
    /// Measured snapshots from a CSV file.
    WaveformCsv(WaveformCsvConfig),
    /// The beat that emerges from the active elastic rod ([`crate::mechanics`]).
    Elastohydrodynamic(ElastohydrodynamicParams),
}

/// The elastohydrodynamic beat with curvature-controlled dynein and the calibrated defaults
/// (`spermsim study --beat elastohydrodynamic`).
pub fn elastohydrodynamic_default() -> BeatConfig {
    BeatConfig::Elastohydrodynamic(ElastohydrodynamicParams::default())
}

impl BeatConfig {
    /// The beat frequency this config prescribes (Hz): `frequency_hz` of the analytic and
    /// switch-point models, 1/`period_s` of a measured waveform. `None` for the
    /// elastohydrodynamic beat, whose frequency emerges from the load. The sanity checks
    /// ([`crate::swim::sanity`]) compare the frequency measured from the shape with it.
    pub fn configured_frequency_hz(&self) -> Option<f64> {
        match self {
            BeatConfig::SwitchPoint(p) => Some(p.frequency_hz),
            BeatConfig::PlanarWave(p) => Some(p.frequency_hz),
            BeatConfig::HelicalWave(p) => Some(p.frequency_hz),
            BeatConfig::ActivatedWave(p) => Some(p.frequency_hz),
            BeatConfig::WaveformCsv(w) => Some(1.0 / w.period_s),
            BeatConfig::Elastohydrodynamic(_) => None,
        }
    }
}

impl Default for BeatConfig {
    fn default() -> Self {
        BeatConfig::SwitchPoint(SwitchPointParams::default())
    }
}

/// Where a measured waveform comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaveformCsvConfig {
    /// Path of the CSV (`t_s,s_um,x_um,y_um,z_um`), relative to the config file.
    pub path: String,
    /// Period of the beat (s); the snapshots are evenly spaced on [0, period_s).
    pub period_s: f64,
}

/// Build the model of `config` for `cell` (flagellum length `cell.tail_length_m()`, base point
/// [`flagellum_base`]). `waveform_csv` needs file input and is built by the caller.
pub fn build_model(cell: &CellParams, config: &BeatConfig) -> Result<Box<dyn BeatModel>> {
    build_model_with(cell, config, &BeatContext::default())
}

/// [`build_model`] with the fluid's viscosity and (optionally) the head's resistance, which
/// only the `elastohydrodynamic` beat uses: its shape answers to the load.
pub fn build_model_with(
    cell: &CellParams,
    config: &BeatConfig,
    ctx: &BeatContext,
) -> Result<Box<dyn BeatModel>> {
    if let Some(f) = config.configured_frequency_hz() {
        if f > crate::limits::MAX_BEAT_FREQUENCY_HZ {
            return Err(Error::param(
                "beat.frequency_hz",
                f,
                format!(
                    "at most {} Hz (human flagella beat at 10–30 Hz)",
                    crate::limits::MAX_BEAT_FREQUENCY_HZ
                ),
            ));
        }
    }
    let base = flagellum_base(cell)?;
    let len = cell.tail_length_m();
    Ok(match config {
        BeatConfig::SwitchPoint(p) => Box::new(SwitchPoint::new(cell, p, base)?),
        BeatConfig::PlanarWave(p) => Box::new(PlanarWave::new(p, len, base)?),
        BeatConfig::HelicalWave(p) => Box::new(HelicalWave::new(p, len, base)?),
        BeatConfig::ActivatedWave(p) => Box::new(ActivatedWave::new(p, len, base)?),
        BeatConfig::Elastohydrodynamic(p) => p.build_model(cell, ctx)?,
        BeatConfig::WaveformCsv(_) => {
            return Err(Error::Unsupported(
                "a waveform_csv beat is built from the parsed file (MeasuredWaveform::from_rows)"
                    .into(),
            ))
        }
    })
}
