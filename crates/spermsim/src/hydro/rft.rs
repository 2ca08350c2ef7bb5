//! Resistive force theory (RFT): local, anisotropic drag on a slender filament.
//!
//! A slender filament moving with local velocity u feels, per unit length, the force
//! f = −[C_N I + (C_T − C_N) t tᵀ] u from the fluid (Gray & Hancock 1955): drag C_T along the
//! tangent t and C_N across it, with C_N ≈ 2 C_T. RFT neglects the interaction between distant
//! parts of the filament and between filament and head, which is why it is fast (O(N) per step)
//! and why the regularised Stokeslets of [`super::stokeslet`] exist as the nonlocal alternative.
//!
//! The coefficients follow from the *local* radius a(s) — 0.5 µm in the midpiece, 0.25 µm in
//! the principal piece, tapering to 0.05 µm along the terminal piece — so the end piece drags
//! less per unit length than the rest. The wavelength Λ enters only logarithmically; its default
//! [`DEFAULT_WAVELENGTH_UM`] = 55 µm is the normal flagellum's length, because a human sperm
//! carries about one wavelength on its flagellum (REFERENCES.md, "Sperm kinematics").

use super::{check_motion, check_viscosity, Centreline, Forces, Hydrodynamics, Motion, Resistance};
use crate::error::{Error, Result};
use glam::DVec3;
use std::f64::consts::PI;

/// Default wavelength in the coefficients' logarithm (µm, the unit of the config key
/// `hydro.wavelength_um`): one wavelength on the normal flagellum
/// ([`crate::morphology::REFERENCE_FLAGELLUM_LENGTH_M`]). The one definition of this default,
/// for run configs, the study and the elastohydrodynamic rod.
pub const DEFAULT_WAVELENGTH_UM: f64 = 55.0;

/// Normal and tangential drag coefficients per unit length (Pa·s = N·s/m²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DragCoefficients {
    /// C_N: drag per unit length per unit normal velocity (Pa·s).
    pub normal: f64,
    /// C_T: drag per unit length per unit tangential velocity (Pa·s).
    pub tangential: f64,
}

impl DragCoefficients {
    /// The force the fluid exerts per unit length on a filament element with unit tangent `t`
    /// moving with velocity `u`: −[C_N I + (C_T − C_N) t tᵀ] u (Gray & Hancock 1955, eq. 2).
    #[inline]
    pub fn force_density(&self, t: DVec3, u: DVec3) -> DVec3 {
        let ut = t * t.dot(u);
        -(self.normal * (u - ut) + self.tangential * ut)
    }

    /// ρ = C_N / C_T, the drag anisotropy that drives swimming.
    pub fn ratio(&self) -> f64 {
        self.normal / self.tangential
    }
}

/// How C_N and C_T are obtained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RftCoefficients {
    /// Gray & Hancock (1955): C_N = 4πμ/(ln(2λ/a) + ½), C_T = 2πμ/(ln(2λ/a) − ½),
    /// λ the wavelength, a the local radius.
    GrayHancock {
        /// Wavelength λ along the filament (m).
        wavelength_m: f64,
    },
    /// Lighthill (1976): C_N = 4πμ/(ln(2q/a) + ½), C_T = 2πμ/ln(2q/a), q = 0.09 Λ.
    Lighthill {
        /// Wavelength Λ along the filament (m).
        wavelength_m: f64,
    },
    /// User-given coefficients, independent of radius and viscosity.
    Custom {
        /// C_N (Pa·s).
        normal_pa_s: f64,
        /// C_T (Pa·s).
        tangential_pa_s: f64,
    },
}

impl Default for RftCoefficients {
    fn default() -> Self {
        RftCoefficients::GrayHancock {
            // Divided, not multiplied by 1e-6: bitwise the 55e-6 m the rod has always used.
            wavelength_m: DEFAULT_WAVELENGTH_UM / 1e6,
        }
    }
}

impl RftCoefficients {
    /// C_N and C_T for a filament of local radius `radius_m` in a fluid of viscosity `mu`
    /// (Pa·s). Errors when the logarithm makes a coefficient non-positive (radius not small
    /// against the wavelength) or an input is not positive.
    pub fn at_radius(&self, radius_m: f64, mu: f64) -> Result<DragCoefficients> {
        check_viscosity(mu)?;
        let slender = |wavelength: f64, field: &str| -> Result<()> {
            if !(wavelength.is_finite() && wavelength > 0.0) {
                return Err(Error::param(
                    field,
                    wavelength,
                    "must be a positive wavelength (m)",
                ));
            }
            if !(radius_m.is_finite() && radius_m > 0.0) {
                return Err(Error::param(
                    "radius_m",
                    radius_m,
                    "must be a positive radius (m)",
                ));
            }
            Ok(())
        };
        let c = match *self {
            RftCoefficients::GrayHancock { wavelength_m } => {
                slender(wavelength_m, "wavelength_m")?;
                let l = (2.0 * wavelength_m / radius_m).ln();
                if l <= 0.5 {
                    return Err(Error::param(
                        "radius_m",
                        radius_m,
                        format!(
                            "Gray–Hancock needs ln(2λ/a) > ½ (a ≪ λ = {wavelength_m:e} m); the filament is not slender"
                        ),
                    ));
                }
                DragCoefficients {
                    normal: 4.0 * PI * mu / (l + 0.5),
                    tangential: 2.0 * PI * mu / (l - 0.5),
                }
            }
            RftCoefficients::Lighthill { wavelength_m } => {
                slender(wavelength_m, "wavelength_m")?;
                let l = (2.0 * 0.09 * wavelength_m / radius_m).ln();
                if l <= 0.0 {
                    return Err(Error::param(
                        "radius_m",
                        radius_m,
                        format!(
                            "Lighthill needs ln(2q/a) > 0, q = 0.09Λ (a ≪ Λ = {wavelength_m:e} m); the filament is not slender"
                        ),
                    ));
                }
                DragCoefficients {
                    normal: 4.0 * PI * mu / (l + 0.5),
                    tangential: 2.0 * PI * mu / l,
                }
            }
            RftCoefficients::Custom {
                normal_pa_s,
                tangential_pa_s,
            } => {
                for (field, v) in [
                    ("normal_pa_s", normal_pa_s),
                    ("tangential_pa_s", tangential_pa_s),
                ] {
                    if !(v.is_finite() && v > 0.0) {
                        return Err(Error::param(
                            field,
                            v,
                            "a drag coefficient must be positive (Pa·s)",
                        ));
                    }
                }
                DragCoefficients {
                    normal: normal_pa_s,
                    tangential: tangential_pa_s,
                }
            }
        };
        Ok(c)
    }
}

/// Resistive force theory for the flagellum plus the head's grand resistance matrix.
#[derive(Debug, Clone)]
pub struct Rft {
    /// How C_N, C_T are computed.
    pub coefficients: RftCoefficients,
    /// Viscosity (Pa·s).
    pub viscosity: f64,
    /// The head's resistance about its centroid (body frame).
    pub head: Resistance,
}

impl Rft {
    /// RFT with the given coefficients, viscosity (Pa·s) and head resistance.
    pub fn new(coefficients: RftCoefficients, viscosity: f64, head: Resistance) -> Result<Self> {
        check_viscosity(viscosity)?;
        // Validate a custom override up front (radius-dependent laws are checked per node).
        if let RftCoefficients::Custom { .. } = coefficients {
            coefficients.at_radius(1.0, viscosity)?;
        }
        Ok(Rft {
            coefficients,
            viscosity,
            head,
        })
    }

    /// Drag coefficients at every node of `line`.
    pub fn node_coefficients(&self, line: &Centreline<'_>) -> Result<Vec<DragCoefficients>> {
        line.radii
            .iter()
            .map(|&a| self.coefficients.at_radius(a, self.viscosity))
            .collect()
    }
}

impl Hydrodynamics for Rft {
    fn name(&self) -> &'static str {
        "rft"
    }

    fn head_resistance(&self) -> &Resistance {
        &self.head
    }

    fn forces(&self, line: &Centreline<'_>, motions: &[Motion<'_>]) -> Result<Vec<Forces>> {
        line.validate()?;
        let coeffs = self.node_coefficients(line)?;
        motions
            .iter()
            .map(|m| {
                check_motion(m, line.len())?;
                let r = self.head.apply(m.head);
                let nodes = (0..line.len())
                    .map(|i| {
                        coeffs[i].force_density(line.tangents[i], m.nodes[i]) * line.weights[i]
                    })
                    .collect();
                Ok(Forces {
                    head: r.map(|x| -x),
                    nodes,
                })
            })
            .collect()
    }
}
