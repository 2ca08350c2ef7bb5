//! The tables of a run config that describe physics (`[head]`, `[fluid]`, `[hydro]`, `[run]`
//! and the morphology modifiers of `[cell]`), as serde data. Key by key in docs/config.md.
//!
//! They live in the library, not the command line, because the same tables are assembled into
//! a model by [`super::Scenario::build`] for `spermsim run`, the study, sweeps and any other
//! caller: one definition of what a key means.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// How the head's 6×6 resistance is obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HeadResistance {
    /// Regularised Stokeslets on the cell's own head surface.
    #[default]
    Stokeslet,
    /// Exact ellipsoid (Oberbeck/Jeffery): `semi_axes_um`, or the head's half length, width and
    /// thickness.
    Exact,
    /// A sphere of `radius_um` (exact: 6πμa, 8πμa³).
    Sphere,
    /// No head: a bare filament.
    None,
}

/// `[head]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeadSection {
    /// `stokeslet | exact | sphere | none`.
    #[serde(default)]
    pub resistance: HeadResistance,
    /// Sphere radius (µm), for `sphere`.
    pub radius_um: Option<f64>,
    /// Ellipsoid semi-axes along body x, y, z (µm), for `exact`.
    pub semi_axes_um: Option<[f64; 3]>,
}

/// `[fluid]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidSection {
    /// Viscosity (Pa·s); default 1.02e-3 (saline, 25 °C).
    pub viscosity_pa_s: Option<f64>,
    /// The same viscosity in mPa·s (the unit a biologist reads), instead of `viscosity_pa_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscosity_mpa_s: Option<f64>,
    /// Temperature (°C): saline viscosity from water's correlation.
    pub temperature_c: Option<f64>,
}

impl FluidSection {
    /// The fluid this table asks for: `viscosity_pa_s`, the saline viscosity at
    /// `temperature_c` ([`crate::swim::fluid::saline_viscosity_pa_s`]), or saline at 25 °C;
    /// errors name `fluid.viscosity_pa_s` or `fluid.temperature_c`.
    pub fn fluid(&self) -> Result<Fluid> {
        if let Some(m) = self.viscosity_mpa_s {
            if self.viscosity_pa_s.is_some() || self.temperature_c.is_some() {
                return Err(Error::param(
                    "fluid.viscosity_mpa_s",
                    m,
                    "give one of `fluid.viscosity_mpa_s`, `fluid.viscosity_pa_s` or \
                     `fluid.temperature_c`",
                ));
            }
            // The one check and its one limit, stated in the key's own unit.
            return Fluid::named(m * 1e-3, "fluid.viscosity_mpa_s").map_err(|_| {
                Error::param(
                    "fluid.viscosity_mpa_s",
                    m,
                    format!(
                        "must be a positive viscosity (mPa·s), at most {:e}",
                        MAX_VISCOSITY_PA_S * 1e3
                    ),
                )
            });
        }
        match (self.viscosity_pa_s, self.temperature_c) {
            (Some(_), Some(t)) => Err(Error::param(
                "fluid.temperature_c",
                t,
                "give either `fluid.viscosity_pa_s` or `fluid.temperature_c`, not both",
            )),
            (Some(v), None) => Fluid::named(v, "fluid.viscosity_pa_s"),
            (None, Some(t)) => Fluid::named(
                crate::swim::fluid::saline_viscosity_pa_s(t)?,
                "fluid.temperature_c",
            ),
            (None, None) => Ok(Fluid::SALINE),
        }
    }

    /// The viscosity of [`FluidSection::fluid`] (Pa·s).
    pub fn viscosity_pa_s(&self) -> Result<f64> {
        Ok(self.fluid()?.viscosity_pa_s())
    }
}

/// The fluid the cell swims in, validated once: a Newtonian viscosity, positive, finite and at
/// most [`MAX_VISCOSITY_PA_S`]. Its field is private, so a `Fluid` is valid wherever it is
/// passed; `spermsim run`, `beat`, `resistance`, the study and sweeps all make theirs here, with
/// the one limit. (A medium with more properties — viscoelastic, a mucus — would extend this
/// type rather than add another.)
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Fluid {
    viscosity_pa_s: f64,
}

impl Fluid {
    /// Saline at 25 °C ([`crate::units::SALINE_VISCOSITY_PA_S`]), the paper's medium.
    pub const SALINE: Fluid = Fluid {
        viscosity_pa_s: crate::units::SALINE_VISCOSITY_PA_S,
    };

    /// A fluid of viscosity `viscosity_pa_s`; an error names `viscosity_pa_s`.
    pub fn new(viscosity_pa_s: f64) -> Result<Fluid> {
        Fluid::named(viscosity_pa_s, "viscosity_pa_s")
    }

    /// A fluid of viscosity `viscosity_pa_s` (Pa·s); an error names `key`, the user's key or
    /// option (`fluid.viscosity_pa_s`, `--viscosity`).
    pub fn named(viscosity_pa_s: f64, key: &str) -> Result<Fluid> {
        let v = viscosity_pa_s;
        if v.is_finite() && v > 0.0 && v <= MAX_VISCOSITY_PA_S {
            Ok(Fluid { viscosity_pa_s: v })
        } else {
            Err(Error::param(
                key,
                v,
                format!(
                    "must be a positive viscosity (Pa·s), at most {MAX_VISCOSITY_PA_S:e} \
                     (a thousand times honey)"
                ),
            ))
        }
    }

    /// Viscosity μ (Pa·s).
    pub fn viscosity_pa_s(self) -> f64 {
        self.viscosity_pa_s
    }
}

pub use crate::limits::MAX_VISCOSITY_PA_S;

/// `[hydro] method`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HydroMethod {
    /// Resistive force theory + the head's resistance matrix.
    #[default]
    Rft,
    /// Regularised Stokeslets on head and flagellum together.
    Stokeslet,
}

impl HydroMethod {
    /// Name as in configs (`rft`, `stokeslet`).
    pub fn as_str(self) -> &'static str {
        match self {
            HydroMethod::Rft => "rft",
            HydroMethod::Stokeslet => "stokeslet",
        }
    }
}

impl std::fmt::Display for HydroMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// `[hydro] rft`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RftLaw {
    /// Gray & Hancock (1955).
    #[default]
    GrayHancock,
    /// Lighthill (1976).
    Lighthill,
    /// `cn_pa_s`, `ct_pa_s`.
    Custom,
}

/// `[hydro]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HydroSection {
    /// `rft | stokeslet`.
    #[serde(default)]
    pub method: HydroMethod,
    /// `gray_hancock | lighthill | custom`.
    #[serde(default)]
    pub rft: RftLaw,
    /// C_N (Pa·s), for `custom`.
    pub cn_pa_s: Option<f64>,
    /// C_T (Pa·s), for `custom`.
    pub ct_pa_s: Option<f64>,
    /// Wavelength in the coefficients' logarithm (µm); default 55.
    pub wavelength_um: Option<f64>,
    /// Force points on the head surface (at least 42). Default: with `method = "stokeslet"`
    /// chosen from `tolerance` ([`super::discretisation`]); with RFT 362 (the head resistance).
    pub force_points: Option<usize>,
    /// Relative error of the per-beat displacement and rotation the discretisation is chosen
    /// for (default 1e-3; [`super::discretisation`], docs/hydrodynamics.md).
    pub tolerance: Option<f64>,
}

/// `[run] mode`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunMode {
    /// Force- and torque-free.
    #[default]
    Free,
    /// Head held at the pivot.
    Clamped,
}

/// `[run] pivot`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PivotKind {
    /// The head's front tip (paper §4).
    #[default]
    Tip,
    /// The head centroid.
    Centroid,
    /// No rotation either.
    Fixed,
}

fn default_duration() -> f64 {
    17.0
}
fn default_orientation() -> [f64; 4] {
    [1.0, 0.0, 0.0, 0.0]
}
fn default_position() -> [f64; 3] {
    [0.0, 0.0, 0.0]
}

/// `[run]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSection {
    /// `free | clamped`.
    #[serde(default)]
    pub mode: RunMode,
    /// `tip | centroid | fixed` (clamped mode).
    #[serde(default)]
    pub pivot: PivotKind,
    /// Duration (s), default 17.
    #[serde(default = "default_duration")]
    pub duration_s: f64,
    /// Steps per beat period. Default: with `hydro.method = "stokeslet"` in free space chosen
    /// from `hydro.tolerance` ([`super::discretisation`]), otherwise 100.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps_per_period: Option<usize>,
    /// Initial orientation, unit quaternion `[qw, qx, qy, qz]` (body → lab).
    #[serde(default = "default_orientation")]
    pub initial_orientation: [f64; 4],
    /// Initial position of the head centroid in the lab frame (µm), default the origin. Near
    /// walls it sets the starting height (`z`); in free space it only shifts the path.
    #[serde(default = "default_position")]
    pub initial_position_um: [f64; 3],
    /// Seed of the random number generator (recorded; the deterministic run uses none).
    #[serde(default)]
    pub seed: u64,
}

impl Default for RunSection {
    fn default() -> Self {
        RunSection {
            mode: RunMode::Free,
            pivot: PivotKind::Tip,
            duration_s: default_duration(),
            steps_per_period: None,
            initial_orientation: default_orientation(),
            initial_position_um: default_position(),
            seed: 0,
        }
    }
}

impl RunSection {
    /// `initial_position_um` in metres, checked (finite, within [`MAX_POSITION_UM`] of the
    /// origin); errors name `run.initial_position_um`.
    pub fn initial_position_m(&self) -> Result<glam::DVec3> {
        let p = self.initial_position_um;
        if p.iter()
            .any(|v| !(v.is_finite() && v.abs() <= MAX_POSITION_UM))
        {
            return Err(Error::param(
                "run.initial_position_um",
                format!("{p:?}"),
                format!("must be three finite coordinates (µm), each within ±{MAX_POSITION_UM:e}"),
            ));
        }
        Ok(glam::DVec3::from_array(p) * 1e-6)
    }
}

pub use crate::limits::MAX_POSITION_UM;

/// `[boundary] kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundaryKind {
    /// Unbounded fluid.
    #[default]
    None,
    /// One no-slip plane wall z = `wall_z_um`, fluid above it.
    Wall,
    /// Two parallel no-slip walls, z = `wall_z_um` and z = `wall_z_um` + `depth_um`.
    Channel,
}

impl BoundaryKind {
    /// Name as in configs (`none`, `wall`, `channel`).
    pub fn as_str(self) -> &'static str {
        match self {
            BoundaryKind::None => "none",
            BoundaryKind::Wall => "wall",
            BoundaryKind::Channel => "channel",
        }
    }
}

/// `[boundary]`: the no-slip walls of the fluid (docs/boundaries.md).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundarySection {
    /// `none | wall | channel`.
    #[serde(default)]
    pub kind: BoundaryKind,
    /// Height of the (lower) wall (µm), default 0.
    pub wall_z_um: Option<f64>,
    /// Depth of a channel (µm): its upper wall is at `wall_z_um + depth_um`. Channel only, and
    /// required there.
    pub depth_um: Option<f64>,
}

impl BoundarySection {
    /// The boundary this table asks for (SI), every key checked; errors name
    /// `boundary.kind`, `boundary.wall_z_um` or `boundary.depth_um`.
    pub fn boundary(&self) -> Result<crate::hydro::Boundary> {
        use crate::hydro::Boundary;
        let only = |key: &str, v: f64, kinds: &str| {
            Err(Error::param(
                key,
                v,
                format!(
                    "applies only with kind = {kinds} (kind is \"{}\")",
                    self.kind.as_str()
                ),
            ))
        };
        if let (BoundaryKind::None, Some(z)) = (self.kind, self.wall_z_um) {
            return only("boundary.wall_z_um", z, "\"wall\" or \"channel\"");
        }
        if let (BoundaryKind::None | BoundaryKind::Wall, Some(d)) = (self.kind, self.depth_um) {
            return only("boundary.depth_um", d, "\"channel\"");
        }
        let z_m = self.wall_z_um.unwrap_or(0.0) * 1e-6;
        let b = match self.kind {
            BoundaryKind::None => Boundary::None,
            BoundaryKind::Wall => Boundary::Wall { z_m },
            BoundaryKind::Channel => {
                let d = self.depth_um.ok_or_else(|| {
                    Error::param(
                        "boundary.kind",
                        "channel",
                        "needs `boundary.depth_um` (the distance between the walls, µm)",
                    )
                })?;
                Boundary::Channel {
                    z_m,
                    depth_m: d * 1e-6,
                }
            }
        };
        // The numbers are checked once, by the boundary itself, with its one limit.
        b.validate()?;
        Ok(b)
    }
}

/// The morphology modifiers of `[cell]`: `head_scale` multiplies every linear head dimension
/// (the presets' "head size %", linear convention), `tail_scale` the lengths of midpiece,
/// principal and terminal piece alike (diameters unchanged, as the short-tail presets do).
/// They apply to any form of `[cell]` (preset, file or inline), so morphospace can be swept
/// continuously.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellScales {
    /// Factor on every linear head dimension (default 1).
    pub head_scale: Option<f64>,
    /// Factor on the lengths of the three tail pieces (default 1).
    pub tail_scale: Option<f64>,
}

/// Accepted range of `cell.head_scale` and `cell.tail_scale`: a factor of ten either way of the
/// normal cell already leaves every human morphology behind.
pub const SCALE_RANGE: (f64, f64) = (0.1, 10.0);

impl CellScales {
    /// True when neither factor is given (or both are 1).
    pub fn is_identity(&self) -> bool {
        self.head_scale.unwrap_or(1.0) == 1.0 && self.tail_scale.unwrap_or(1.0) == 1.0
    }

    /// `cell` with the factors applied (errors name `cell.head_scale` / `cell.tail_scale`); the
    /// result is validated again, so a scaled cell obeys every limit of a cell file.
    pub fn apply(&self, cell: &crate::CellParams) -> Result<crate::CellParams> {
        let mut c = cell.clone();
        for (key, v) in [
            ("cell.head_scale", self.head_scale),
            ("cell.tail_scale", self.tail_scale),
        ] {
            if let Some(f) = v {
                if !(f.is_finite() && f >= SCALE_RANGE.0 && f <= SCALE_RANGE.1) {
                    return Err(Error::param(
                        key,
                        f,
                        format!(
                            "must be a factor between {} and {}",
                            SCALE_RANGE.0, SCALE_RANGE.1
                        ),
                    ));
                }
            }
        }
        if let Some(f) = self.head_scale {
            c.scale_head_linear(f);
        }
        if let Some(f) = self.tail_scale {
            c.scale_tail_length(f);
        }
        c.validate().map_err(|e| match e {
            Error::InvalidParameter { field, value, why } => {
                let key = if field.starts_with("head") {
                    "cell.head_scale"
                } else {
                    "cell.tail_scale"
                };
                Error::param(key, value, format!("the scaled cell's `{field}` {why}"))
            }
            other => other,
        })?;
        Ok(c)
    }
}
