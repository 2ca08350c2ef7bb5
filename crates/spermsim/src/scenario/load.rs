//! The load-response table (docs/mechanics.md, load response): for each cell and each viscosity factor,
//! the emergent beat frequency, amplitude, wavelength and swimming speed of the active rod.
//!
//! Why: with a prescribed beat a bigger head, a shorter tail or a more viscous medium cannot
//! change the waveform; here they do (paper §6.3: short tails beat at lower frequency and
//! amplitude, large heads "offload the tail"). Each run is [`limit_cycle`] of the free-swimming
//! rod of [`RodConfig::for_cell`] with the head of the cell's [`Scenario`] (the head resistance
//! every other method sees, computed once per cell at the base viscosity and scaled linearly
//! with μ — Stokes drag is linear in the viscosity). Runs are independent, so they go in
//! parallel (rayon).
//!
//! It lives in `scenario`, not in [`crate::mechanics`], because it asks a scenario for the
//! head: `scenario` depends on `mechanics`, never the other way.

use super::{Fluid, Scenario, ScenarioSpec};
use crate::error::{Error, Result};
use crate::mechanics::config::initial_perturbation;
use crate::mechanics::{
    limit_cycle, CycleOptions, Dynein, HeadDrag, RodConfig, DEFAULT_CURVATURE_CONTROL,
};
use crate::units::SALINE_VISCOSITY_PA_S;
use crate::CellParams;
use rayon::prelude::*;
use serde::Serialize;

/// Options of [`load_response`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadResponseOptions {
    /// The motors (the same in every cell and fluid).
    pub dynein: Dynein,
    /// Rod segments N.
    pub segments: usize,
    /// Viscosity of factor 1 (Pa·s).
    pub base_viscosity_pa_s: f64,
    /// Settling and sampling at factor 1; at factor φ the settling and probing times are
    /// scaled by √φ and φ (slower beats need longer to show three periods).
    pub cycle: CycleOptions,
}

impl Default for LoadResponseOptions {
    fn default() -> Self {
        LoadResponseOptions {
            dynein: DEFAULT_CURVATURE_CONTROL,
            segments: 100,
            base_viscosity_pa_s: SALINE_VISCOSITY_PA_S,
            cycle: CycleOptions::default(),
        }
    }
}

/// One row of the table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoadResponseRow {
    /// The cell's id (as passed in).
    pub id: String,
    /// Viscosity relative to the base viscosity.
    pub viscosity_factor: f64,
    /// Sperm number Sp = L(ζω/EI)^{1/4} at the emergent frequency.
    pub sperm_number: f64,
    /// Emergent beat frequency (Hz).
    pub frequency_hz: f64,
    /// Head-frame amplitude: max over nodes of half the peak-to-peak lateral excursion (µm).
    pub amplitude_um: f64,
    /// Swimming-frame amplitude of the tip (µm).
    pub swimming_tip_amplitude_um: f64,
    /// Flagellar wavelength along s from the curvature phase (µm).
    pub wavelength_um: f64,
    /// True when the curvature wave travels from the base to the tip.
    pub base_to_tip: bool,
    /// Swimming speed of the head centroid (µm/s).
    pub speed_um_s: f64,
    /// Warnings of the run (not settled, …); a run without a sustained oscillation has NaN
    /// measures (serialised as null) and the reason here.
    pub warnings: Vec<String>,
}

/// The load response of `cells` at the viscosity factors `viscosity_factors` (rows in the
/// order cell-major, factor-minor).
pub fn load_response(
    cells: &[(String, CellParams)],
    viscosity_factors: &[f64],
    opts: &LoadResponseOptions,
) -> Result<Vec<LoadResponseRow>> {
    if let Some(f) = viscosity_factors
        .iter()
        .find(|f| !(f.is_finite() && **f > 0.0))
    {
        return Err(Error::param("viscosity_factors", f, "must be positive"));
    }
    let mu0 = opts.base_viscosity_pa_s;
    let fluid = Fluid::named(mu0, "base_viscosity_pa_s")?;
    let heads = cells
        .par_iter()
        .map(|(_, c)| {
            let mut spec = ScenarioSpec::for_cell(c.clone());
            spec.viscosity_pa_s = fluid.viscosity_pa_s();
            let sc = Scenario::build(&spec)?;
            // The head's resistance about the point the rod's frame calls the origin.
            HeadDrag::for_cell(c, &sc.head_resistance.about(sc.offset))
        })
        .collect::<Result<Vec<_>>>()?;
    let jobs: Vec<(usize, f64)> = (0..cells.len())
        .flat_map(|i| viscosity_factors.iter().map(move |&f| (i, f)))
        .collect();
    jobs.par_iter()
        .map(|&(i, factor)| {
            let (id, cell) = &cells[i];
            let mu = mu0 * factor;
            let cfg = RodConfig::for_cell(
                cell,
                opts.segments,
                mu,
                heads[i].scaled(factor),
                opts.dynein,
            )?;
            let cycle_opts = CycleOptions {
                settle_s: opts.cycle.settle_s * factor.sqrt().max(1.0),
                max_probe_s: opts.cycle.max_probe_s * factor.max(1.0),
                ..opts.cycle
            };
            let (angles, activity) = initial_perturbation(opts.segments);
            let c = match limit_cycle(&cfg, &angles, Some(&activity), &cycle_opts) {
                Ok(c) => c,
                // A quiescent flagellum is a result of the load (not a failure of the table):
                // a row without a beat, the reason in its warnings.
                Err(e @ Error::NoOscillation(_)) => {
                    return Ok(LoadResponseRow {
                        id: id.clone(),
                        viscosity_factor: factor,
                        sperm_number: f64::NAN,
                        frequency_hz: f64::NAN,
                        amplitude_um: f64::NAN,
                        swimming_tip_amplitude_um: f64::NAN,
                        wavelength_um: f64::NAN,
                        base_to_tip: false,
                        speed_um_s: f64::NAN,
                        warnings: vec![e.to_string()],
                    })
                }
                Err(e) => return Err(e),
            };
            Ok(LoadResponseRow {
                id: id.clone(),
                viscosity_factor: factor,
                sperm_number: cfg.filament.sperm_number(c.frequency_hz()),
                frequency_hz: c.frequency_hz(),
                amplitude_um: c.amplitude_m * 1e6,
                swimming_tip_amplitude_um: c.swimming_tip_amplitude_m * 1e6,
                wavelength_um: c.wavelength_m * 1e6,
                base_to_tip: c.travels_base_to_tip(),
                speed_um_s: c.speed_m_s * 1e6,
                warnings: c.warnings,
            })
        })
        .collect()
}

/// The rows as a Markdown table.
pub fn markdown_table(rows: &[LoadResponseRow]) -> String {
    let mut s = String::from(
        "| cell | viscosity | Sp | frequency (Hz) | amplitude, head frame (µm) | tip amplitude, \
         swimming frame (µm) | wavelength (µm) | wave | speed (µm/s) | note |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let note = r.warnings.join("; ").replace('|', "/");
        if r.frequency_hz.is_nan() {
            s.push_str(&format!(
                "| {} | ×{} | — | — | — | — | — | no beat | — | {note} |\n",
                r.id, r.viscosity_factor,
            ));
            continue;
        }
        s.push_str(&format!(
            "| {} | ×{} | {:.1} | {:.2} | {:.2} | {:.2} | {:.1} | {} | {:.1} | {note} |\n",
            r.id,
            r.viscosity_factor,
            r.sperm_number,
            r.frequency_hz,
            r.amplitude_um,
            r.swimming_tip_amplitude_um,
            r.wavelength_um,
            if r.base_to_tip {
                "base → tip"
            } else {
                "tip → base"
            },
            r.speed_um_s,
        ));
    }
    s
}
