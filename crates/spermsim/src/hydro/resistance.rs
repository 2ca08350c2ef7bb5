//! Grand resistance matrices of rigid bodies: heads from their surface mesh, ellipsoids exactly.
//!
//! The 6×6 matrix R about the head centroid, in body axes (x the long axis towards the tip, y
//! the width, z the thickness), is what the swimmer needs of the head. For any of the 15 preset
//! heads it is computed from the head surface by nearest-neighbour regularised Stokeslets with
//! Richardson extrapolation in ε ([`super::stokeslet`]). Both grids are geodesic spheres mapped
//! onto the surface by [`HeadProfile::map_direction`] (or diag(a) for an ellipsoid), so points
//! are spread evenly with no pole clustering.
//!
//! For ellipsoids R is known in closed form (Oberbeck 1876; Edwardes 1892; Jeffery 1922): with
//! Δ(λ) = √((a₁²+λ)(a₂²+λ)(a₃²+λ)), χ = ∫₀^∞ dλ/Δ and αᵢ = ∫₀^∞ dλ/((aᵢ²+λ)Δ),
//! Fᵢ = 16πμUᵢ/(χ + αᵢaᵢ²) and Tᵢ = (16πμ/3)(aⱼ²+aₖ²)/(aⱼ²αⱼ+aₖ²αₖ)·Ωᵢ, no coupling. The
//! integrals are Carlson's: χ = 2 R_F(a₁², a₂², a₃²) (substitute t = λ in DLMF 19.16.1) and
//! αᵢ = (2/3) R_D(aⱼ², aₖ², aᵢ²) (DLMF 19.16.5 with the distinguished argument last).

use super::stokeslet::{
    surface_resistance, thickness_scale, StokesletHydro, StokesletParams, SurfaceResistance,
};
use super::{check_viscosity, Resistance};
use crate::error::{Error, Result};
use crate::geometry::{geodesic_sphere, HeadProfile, TriMesh};
use crate::morphology::HeadParams;
use crate::special::{carlson_rd, carlson_rf};
use glam::DVec3;
use std::f64::consts::PI;

/// How a resistance matrix is computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Nearest-neighbour regularised Stokeslets on the body surface.
    Stokeslet(StokesletParams),
    /// Closed form (ellipsoids only).
    Exact,
}

impl Method {
    /// Name used on the command line and in JSON (`stokeslet`, `exact`).
    pub fn name(&self) -> &'static str {
        match self {
            Method::Stokeslet(_) => "stokeslet",
            Method::Exact => "exact",
        }
    }
}

/// Every semi-axis of `a` positive and finite, or an error naming `semi_axes[i]`.
pub(crate) fn check_axes(a: DVec3) -> Result<()> {
    for (i, v) in a.to_array().into_iter().enumerate() {
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::param(
                format!("semi_axes[{i}]"),
                v,
                "a semi-axis must be positive (m)",
            ));
        }
    }
    Ok(())
}

/// The Oberbeck/Jeffery integrals (χ, [α₁, α₂, α₃]) of the ellipsoid with semi-axes `a` (m).
pub fn ellipsoid_integrals(a: DVec3) -> (f64, [f64; 3]) {
    let s = [a.x * a.x, a.y * a.y, a.z * a.z];
    let chi = 2.0 * carlson_rf(s[0], s[1], s[2]);
    let alpha =
        std::array::from_fn(|i| (2.0 / 3.0) * carlson_rd(s[(i + 1) % 3], s[(i + 2) % 3], s[i]));
    (chi, alpha)
}

/// Exact resistance of the ellipsoid with semi-axes `a` (m, along x, y, z) about its centre in
/// a fluid of viscosity `mu` (Oberbeck 1876; Jeffery 1922): diagonal, see the module docs.
pub fn exact_ellipsoid(a: DVec3, mu: f64) -> Result<Resistance> {
    check_axes(a)?;
    check_viscosity(mu)?;
    let (chi, alpha) = ellipsoid_integrals(a);
    let s = [a.x * a.x, a.y * a.y, a.z * a.z];
    let mut r = Resistance::ZERO;
    for i in 0..3 {
        let (j, k) = ((i + 1) % 3, (i + 2) % 3);
        r.matrix[i][i] = 16.0 * PI * mu / (chi + alpha[i] * s[i]);
        r.matrix[3 + i][3 + i] =
            16.0 * PI * mu / 3.0 * (s[j] + s[k]) / (s[j] * alpha[j] + s[k] * alpha[k]);
    }
    r.check_physical("exact ellipsoid resistance")
        .map_err(|e| match e {
            Error::Numerical { method, why } => Error::Numerical {
                method,
                why: format!(
                    "{why} (semi-axes {:e}, {:e}, {:e} m: the integrals over- or underflow; \
                 give axes within ~10¹⁵ of each other)",
                    a.x, a.y, a.z
                ),
            },
            e => e,
        })?;
    Ok(r)
}

/// Chwang & Wu (1975) prolate spheroid, semi-axes a > b = c, as the SI coefficients
/// (F∥/U, F⊥/U, T∥/Ω, T⊥/Ω) = (6πμa X_A, 6πμa Y_A, 8πμa³ X_C, 8πμa³ Y_C), e = √(1 − b²/a²),
/// Lₑ = ln((1+e)/(1−e)).
pub fn chwang_wu_prolate(a: f64, b: f64, mu: f64) -> [f64; 4] {
    let e = (1.0 - b * b / (a * a)).sqrt();
    let l = ((1.0 + e) / (1.0 - e)).ln();
    let e2 = e * e;
    let e3 = e2 * e;
    let xa = (8.0 / 3.0) * e3 / (-2.0 * e + (1.0 + e2) * l);
    let ya = (16.0 / 3.0) * e3 / (2.0 * e + (3.0 * e2 - 1.0) * l);
    let xc = (4.0 / 3.0) * e3 * (1.0 - e2) / (2.0 * e - (1.0 - e2) * l);
    let yc = (4.0 / 3.0) * e3 * (2.0 - e2) / (-2.0 * e + (1.0 + e2) * l);
    [
        6.0 * PI * mu * a * xa,
        6.0 * PI * mu * a * ya,
        8.0 * PI * mu * a.powi(3) * xc,
        8.0 * PI * mu * a.powi(3) * yc,
    ]
}

/// The coarse (force-point) and fine (quadrature) meshes of the star-shaped surface `map`
/// (unit-sphere direction → surface point) for `params`, both shifted so the enclosed solid's
/// centroid is at the origin, and ε (m).
pub fn body_meshes(
    map: impl Fn(DVec3) -> DVec3,
    params: &StokesletParams,
) -> Result<(TriMesh, TriMesh, f64)> {
    params.validate()?;
    let mapped = |n: usize| {
        let mut m = geodesic_sphere(n);
        m.map_vertices(&map);
        m
    };
    // Area, volume and centroid from a reference mesh fine enough for 1e-4 accuracy.
    let probe = mapped(32);
    probe.check_closed("body surface")?;
    let eps = params.epsilon_ratio * thickness_scale(&probe);
    if !(eps.is_finite() && eps > 0.0 && probe.area().is_finite()) {
        return Err(Error::Numerical {
            method: "regularised-Stokeslet surface".into(),
            why: format!(
                "the body's thickness scale 3V/A is {:e} m and its area {:e} m²: not a \
                 resolvable closed surface",
                thickness_scale(&probe),
                probe.area()
            ),
        });
    }
    params.check_cost(probe.area(), eps)?;
    let nq = params.quadrature_frequency(probe.area(), eps);
    let mut coarse = mapped(params.force_frequency());
    let mut fine = mapped(nq);
    let c = fine.mass_properties(1.0).centroid;
    coarse.map_vertices(|v| v - c);
    fine.map_vertices(|v| v - c);
    Ok((coarse, fine, eps))
}

/// Regularised-Stokeslet resistance of the ellipsoid with semi-axes `a` (m) about its centre.
pub fn ellipsoid_resistance(
    a: DVec3,
    params: &StokesletParams,
    mu: f64,
) -> Result<SurfaceResistance> {
    check_axes(a)?;
    let (coarse, fine, eps) = body_meshes(|u| u * a, params)?;
    surface_resistance(&coarse, &fine, eps, params.extrapolation, DVec3::ZERO, mu)
}

/// Regularised-Stokeslet resistance of a head about its centroid, body axes (x to the tip).
pub fn head_resistance(
    head: &HeadParams,
    params: &StokesletParams,
    mu: f64,
) -> Result<SurfaceResistance> {
    let profile = HeadProfile::new(head)?;
    let (coarse, fine, eps) = body_meshes(|u| profile.map_direction(u), params)?;
    surface_resistance(&coarse, &fine, eps, params.extrapolation, DVec3::ZERO, mu)
}

/// Head force-point and quadrature meshes in the body frame (centroid at the origin) and ε, for
/// building a [`super::StokesletHydro`].
pub fn head_meshes(head: &HeadParams, params: &StokesletParams) -> Result<(TriMesh, TriMesh, f64)> {
    let profile = HeadProfile::new(head)?;
    body_meshes(|u| profile.map_direction(u), params)
}

impl StokesletHydro {
    /// Build for a head: its force-point and quadrature meshes in the body frame and ε from
    /// `params` ([`head_meshes`]). Here rather than beside [`StokesletHydro::new`] so that the
    /// solver does not depend on the head's meshing (the dependency points one way:
    /// `resistance` → `stokeslet`).
    pub fn for_head(head: &HeadParams, params: StokesletParams, mu: f64) -> Result<Self> {
        let (coarse, fine, eps) = head_meshes(head, &params)?;
        Self::new(&coarse, &fine, eps, params, mu)
    }
}
