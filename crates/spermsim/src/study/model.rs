//! One cell model of the study, assembled from its [`CellParams`] and the study's shared
//! [`ModelOptions`] by the same [`Scenario::build`] that `spermsim run` and sweeps use: a study
//! model *is* the scenario of a run config on its defaults (head from its surface, free
//! swimming), so the two cannot diverge.
//!
//! The body origin is the head centroid and the head's 6×6 resistance is computed about it from
//! the real head surface (regularised Stokeslets, [`head_resistance`]), so every head defect
//! (size, shape, asymmetry, taper) reaches the fluid through its own resistance matrix and its
//! own mass.

use crate::error::{Error, Result};
use crate::hydro::StokesletParams;
use crate::scenario::BeatConfig;
use crate::scenario::{
    BeatSource, HeadSection, HydroMethod, HydroSection, RunSection, Scenario, ScenarioSpec,
};
use crate::CellParams;

/// Which hydrodynamics drives the flagellum: resistive-force theory on the flagellum with the
/// head's Stokeslet resistance matrix (fast, the study's default), or regularised Stokeslets on
/// head and flagellum together (nonlocal; ~10³× slower).
pub type HydroChoice = HydroMethod;

/// What every model of a study shares.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelOptions {
    /// Hydrodynamics.
    pub hydro: HydroChoice,
    /// Dynamic viscosity of the medium (Pa·s).
    pub viscosity_pa_s: f64,
    /// The beat (the calibrated switch-point model by default).
    pub beat: BeatConfig,
    /// Regularised-Stokeslet discretisation of the head (and of the flagellum with
    /// [`HydroChoice::Stokeslet`]).
    pub stokeslet: StokesletParams,
    /// Wavelength entering the Gray–Hancock coefficients (µm).
    pub rft_wavelength_um: f64,
}

impl Default for ModelOptions {
    fn default() -> Self {
        ModelOptions {
            hydro: HydroChoice::Rft,
            viscosity_pa_s: crate::units::SALINE_VISCOSITY_PA_S,
            beat: BeatConfig::default(),
            stokeslet: StokesletParams::default(),
            rft_wavelength_um: crate::hydro::rft::DEFAULT_WAVELENGTH_UM,
        }
    }
}

impl ModelOptions {
    /// Check the fields; errors name the option.
    pub fn validate(&self) -> Result<()> {
        crate::scenario::Fluid::new(self.viscosity_pa_s)?;
        if !(self.rft_wavelength_um.is_finite() && self.rft_wavelength_um > 0.0) {
            return Err(Error::param(
                "rft_wavelength_um",
                self.rft_wavelength_um,
                "must be a positive length (µm)",
            ));
        }
        self.stokeslet.validate()
    }
}

/// A cell ready to swim: its beat, hydrodynamics, mass and geometry in the body frame.
pub type CellModel = Scenario;

impl ModelOptions {
    /// The scenario spec of `cell` under these options: the head from its own surface
    /// (regularised Stokeslets), Gray–Hancock RFT or Stokeslets, free swimming.
    pub fn spec(&self, cell: &CellParams) -> ScenarioSpec {
        ScenarioSpec {
            cell: cell.clone(),
            beat: BeatSource::Config(self.beat.clone()),
            head: HeadSection::default(),
            viscosity_pa_s: self.viscosity_pa_s,
            hydro: HydroSection {
                method: self.hydro,
                wavelength_um: Some(self.rft_wavelength_um),
                ..HydroSection::default()
            },
            stokeslet: self.stokeslet,
            run: RunSection::default(),
            boundary: Default::default(),
        }
    }
}

impl Scenario {
    /// The study model of `cell`: [`Scenario::build`] of [`ModelOptions::spec`]. The head
    /// resistance is one dense Stokeslet solve (~0.1 s at the default discretisation), the rest
    /// is cheap.
    pub fn from_options(cell: &CellParams, opts: &ModelOptions) -> Result<CellModel> {
        opts.validate()?;
        Scenario::build(&opts.spec(cell))
    }
}
