//! Active elastic flagellum: the beat emerges from dynein moments, bending elasticity and
//! viscous drag (elastohydrodynamics, docs/mechanics.md).
//!
//! With a prescribed beat a bigger head or a shorter tail cannot change the waveform; here the
//! flagellum is an inextensible elastic rod bent by internal active moments against resistive
//! drag, so shape, amplitude and (with curvature control) frequency answer to the load.
//!
//! **This module: planar motion** (the rod stays in the x–y plane, twist is absent). The 3D rod
//! — two bend angles per joint in a rotation-minimising frame, a quaternion base, the head's
//! full 6×6 resistance, twist quasi-static — is [`rod3d`], built from the same pieces.
//!
//! # Model (coarse-grained rod, Moreau, Giraldi & Gadêlha 2018, J. R. Soc. Interface 15:20180235)
//! The flagellum of length L is N straight segments of length Δs = L/N with tangent angles
//! θ_1 … θ_N; the base (head–tail junction) has position r₀ and orientation θ_b (the head's
//! axis is −t(θ_b)). Inextensibility is exact by construction: r_k = r₀ + Δs Σ_{j≤k} t_j.
//! The generalised coordinates are q = (x₀, y₀, θ_b, θ_1, …, θ_N).
//!
//! * **Elasticity** (Kirchhoff/Euler–Bernoulli): curvature at the joints κ_j = (θ_{j+1} − θ_j)/h_j,
//!   j = 0 … N−1 (θ_0 ≡ θ_b, h_0 = Δs/2 — the half cell between the base and the first
//!   segment's midpoint — h_j = Δs otherwise); energy E = Σ_j ½ EI(s_j) h_j κ_j², s_j = jΔs.
//! * **Active moment** of the dynein motors in the two doublet groups: the internal moment is
//!   M = EI κ − m_a (Brokaw 1971 J. Exp. Biol. 55:289; Riedel-Kruse, Hilfinger, Howard &
//!   Jülicher 2007 HFSP J. 1:192, eq. 1 with the sliding force written as an active moment
//!   density), with m_a = m₀(ρ_A − ρ_B) the difference of the two groups' activities. A
//!   prescribed preferred curvature κ₀(s,t) is the special case m_a = EI κ₀ (moment
//!   EI(κ − κ₀)). Active power P_a = Σ_j m_a,j h_j κ̇_j.
//! * **Drag**: resistive force theory per unit length f = −[C_N I + (C_T − C_N) t tᵀ] u
//!   (Gray & Hancock 1955), integrated exactly along each segment (the velocity is linear in
//!   arclength on a rigid segment); the head, when present, adds its planar 3×3 resistance
//!   (translation along/across its axis and rotation about z, about its centroid).
//! * **Overdamped balance** (principle of virtual work): R(q) q̇ = Q(q, t) with R the
//!   generalised drag matrix (symmetric positive definite, viscous dissipation D = q̇ᵀRq̇) and
//!   Q = −∂E/∂q + active + end-load generalised forces: Q_{θ_k} = M_k − M_{k−1} (M_N = 0, free
//!   end), Q_{θ_b} = M_0, plus Δs F·n_k and F on r₀ for a tip force F. Energy balance holds
//!   exactly in continuous time: dE/dt = P_a − D (+ F·ṙ_N).
//!
//! # Nondimensionalisation
//! Lengths by L, time by τ = ζ L⁴/EI_ref (ζ = mean C_N, EI_ref = mean EI over the joints),
//! forces by EI_ref/L², moments and energies by EI_ref/L. The sperm number is
//! Sp = L(ζω/EI_ref)^{1/4} = (ωτ)^{1/4}. The stepper works in these units (angles in rad,
//! positions in L), which makes its tolerances meaningful; every public quantity is SI.
//!
//! # Dynein control
//! See [`Dynein`]: passive, a prescribed preferred-curvature wave, a prescribed travelling
//! switch of the two groups (smoothed square wave), or curvature-controlled switching (a
//! geometric-clutch relay: Lindemann 1994 J. Theor. Biol. 168:175; Bayly & Wilson 2014
//! J. R. Soc. Interface 11:20140079; Sartori, Geyer, Scholich, Jülicher & Howard 2016 eLife
//! 5:e13258 for curvature control) in two forms: the relay's activity producing a local moment
//! ([`Dynein::CurvatureControl`]), or a sliding force whose distal integral is the moment
//! ([`Dynein::SlidingControl`], Brokaw 1971 J. Exp. Biol. 55:289, the default
//! [`DEFAULT_CURVATURE_CONTROL`]: only this one propagates the wave base → tip).

pub mod bdf;
pub mod config;
pub mod emergent;
pub mod emergent3d;
pub mod rod3d;

pub use config::{BeatContext, Control, ElastohydrodynamicParams, Feedback, RodKind};

pub use emergent::{limit_cycle, CycleOptions, EmergentBeat, LimitCycle};
pub use emergent3d::{limit_cycle_3d, EmergentBeat3d, LimitCycle3d};

use crate::error::{Error, Result};
use crate::hydro::{
    exact_ellipsoid, head_resistance, Resistance, RftCoefficients, StokesletParams,
};
use crate::morphology::stiffness::StiffnessModel;
use crate::morphology::CellParams;
use bdf::{Bdf2, BdfOptions, BdfStats, ImplicitSystem};
use std::f64::consts::PI;

/// Local RFT drag per unit length (Pa·s = N·s/m²) on one segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drag {
    /// C_N: normal drag coefficient.
    pub normal_pa_s: f64,
    /// C_T: tangential drag coefficient.
    pub tangential_pa_s: f64,
}

/// The seam to the hydrodynamics module: drag coefficients from the local radius.
///
/// Implemented for the hydrodynamics module's [`RftCoefficients`] (Gray–Hancock, Lighthill or
/// custom, the default), and for the stand-alone [`GrayHancock`].
pub trait LocalDrag {
    /// (C_N, C_T) for a filament of radius `radius_m` in a fluid of viscosity `mu` (Pa·s).
    fn coefficients(&self, radius_m: f64, mu: f64) -> Result<Drag>;
}

impl LocalDrag for RftCoefficients {
    fn coefficients(&self, radius_m: f64, mu: f64) -> Result<Drag> {
        let c = self.at_radius(radius_m, mu)?;
        Ok(Drag {
            normal_pa_s: c.normal,
            tangential_pa_s: c.tangential,
        })
    }
}

/// Gray & Hancock (1955) coefficients: C_N = 4πμ/(ln(2λ/a) + ½), C_T = 2πμ/(ln(2λ/a) − ½).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GrayHancock {
    /// Wavelength λ along the filament (m).
    pub wavelength_m: f64,
}

impl LocalDrag for GrayHancock {
    /// The hydrodynamics module's [`RftCoefficients::GrayHancock`]: the coefficients are
    /// computed in one place.
    fn coefficients(&self, radius_m: f64, mu: f64) -> Result<Drag> {
        RftCoefficients::GrayHancock {
            wavelength_m: self.wavelength_m,
        }
        .coefficients(radius_m, mu)
    }
}

/// The 6×6 resistance of `cell`'s own head surface about its centroid in a fluid of viscosity
/// `viscosity_pa_s` ([`head_resistance`] with the default regularised-Stokeslet parameters,
/// ≈ 1 s per head): the head a rod feels when no scenario passes its own (a scenario passes the
/// head it simulates, [`BeatContext::head_resistance`]). The one place the planar and the 3D
/// rod build it.
pub fn head_surface_resistance(cell: &CellParams, viscosity_pa_s: f64) -> Result<Resistance> {
    Ok(head_resistance(&cell.head, &StokesletParams::default(), viscosity_pa_s)?.resistance)
}

/// The cheaper fallback of both rods: the exact ellipsoid ([`exact_ellipsoid`],
/// Oberbeck/Jeffery) of the head's length, width and thickness, about its centre.
pub fn head_ellipsoid_resistance(cell: &CellParams, viscosity_pa_s: f64) -> Result<Resistance> {
    let h = &cell.head;
    let axes = glam::DVec3::new(h.length_um, h.width_um, h.thickness_um) * 0.5e-6;
    exact_ellipsoid(axes, viscosity_pa_s)
}

/// The discretised flagellum (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct Filament {
    /// Length L (m).
    pub length_m: f64,
    /// EI at the joints s_j = jL/N, j = 0 … N−1 (N m²); its length is the segment count N.
    pub bending_stiffness_n_m2: Vec<f64>,
    /// RFT coefficients per segment (N entries).
    pub drag: Vec<Drag>,
}

impl Filament {
    /// A uniform filament of `segments` segments.
    pub fn uniform(length_m: f64, segments: usize, ei_n_m2: f64, drag: Drag) -> Result<Self> {
        let f = Filament {
            length_m,
            bending_stiffness_n_m2: vec![ei_n_m2; segments],
            drag: vec![drag; segments],
        };
        f.validate()?;
        Ok(f)
    }

    /// The flagellum of `cell`: EI(s) from the cross-section model, RFT coefficients from the
    /// local radius (segment midpoints).
    pub fn from_cell(
        cell: &CellParams,
        stiffness: &StiffnessModel,
        segments: usize,
        viscosity_pa_s: f64,
        law: &dyn LocalDrag,
    ) -> Result<Self> {
        if segments < 4 {
            return Err(Error::param("segments", segments, "need at least 4"));
        }
        let l = cell.tail_length_m();
        let ds = l / segments as f64;
        let ei = (0..segments)
            .map(|j| stiffness.bending_stiffness(cell, j as f64 * ds))
            .collect();
        let drag = (0..segments)
            .map(|k| law.coefficients(cell.tail_radius_m((k as f64 + 0.5) * ds), viscosity_pa_s))
            .collect::<Result<Vec<_>>>()?;
        let f = Filament {
            length_m: l,
            bending_stiffness_n_m2: ei,
            drag,
        };
        f.validate()?;
        Ok(f)
    }

    /// Number of segments N.
    pub fn segments(&self) -> usize {
        self.bending_stiffness_n_m2.len()
    }

    fn validate(&self) -> Result<()> {
        let n = self.segments();
        if n < 4 {
            return Err(Error::param("segments", n, "need at least 4"));
        }
        if self.drag.len() != n {
            return Err(Error::param(
                "drag",
                self.drag.len(),
                format!("need one drag entry per segment ({n})"),
            ));
        }
        if !(self.length_m > 0.0 && self.length_m.is_finite()) {
            return Err(Error::param("length_m", self.length_m, "must be positive"));
        }
        if let Some(e) = self
            .bending_stiffness_n_m2
            .iter()
            .find(|e| !(**e > 0.0 && e.is_finite()))
        {
            return Err(Error::param(
                "bending_stiffness_n_m2",
                e,
                "must be positive",
            ));
        }
        for d in &self.drag {
            if !(d.normal_pa_s > 0.0 && d.tangential_pa_s > 0.0) {
                return Err(Error::param(
                    "drag",
                    format!("({}, {})", d.normal_pa_s, d.tangential_pa_s),
                    "coefficients must be positive",
                ));
            }
        }
        Ok(())
    }

    /// Sperm number Sp = L (C_N ω / EI)^{1/4} with the mean C_N and mean EI, at `frequency_hz`.
    pub fn sperm_number(&self, frequency_hz: f64) -> f64 {
        let (zeta, ei) = self.reference();
        self.length_m * (zeta * 2.0 * PI * frequency_hz / ei).powf(0.25)
    }

    fn reference(&self) -> (f64, f64) {
        let n = self.segments() as f64;
        let zeta = self.drag.iter().map(|d| d.normal_pa_s).sum::<f64>() / n;
        let ei = self.bending_stiffness_n_m2.iter().sum::<f64>() / n;
        (zeta, ei)
    }
}

/// Planar resistance of the head about its centroid, in the head frame (x along the head's axis
/// towards its tip, y across, rotation about z): (F_x, F_y, T_z) = −R (U_x, U_y, Ω_z).
///
/// The head frame is the body frame of [`crate::beat`] (x to the head's tip, y across its
/// width, z through its thickness) and the rod beats in its x–y plane; the out-of-plane rows of
/// a 6×6 resistance (couplings of an asymmetric head to U_z, Ω_x, Ω_y) are dropped, which is
/// the planar restriction of this module.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadDrag {
    /// The 3×3 resistance (N s/m, N s, N m s entries).
    pub matrix: [[f64; 3]; 3],
    /// Distance from the head–tail junction to the centroid along the head's axis (m).
    pub offset_m: f64,
    /// Offset of the centroid from the junction across the head (head-frame y, m): non-zero
    /// for heads whose centroid lies off the long axis the flagellum leaves along.
    pub lateral_offset_m: f64,
}

impl HeadDrag {
    /// A sphere of radius `radius_m` centred `offset_m` ahead of the junction: 6πμa, 8πμa³.
    pub fn sphere(radius_m: f64, viscosity_pa_s: f64, offset_m: f64) -> Self {
        let t = 6.0 * PI * viscosity_pa_s * radius_m;
        let r = 8.0 * PI * viscosity_pa_s * radius_m.powi(3);
        HeadDrag {
            matrix: [[t, 0.0, 0.0], [0.0, t, 0.0], [0.0, 0.0, r]],
            offset_m,
            lateral_offset_m: 0.0,
        }
    }

    /// The planar block (rows/columns x, y, rz) of a 6×6 grand resistance matrix ordered
    /// (F, T) = −R (U, Ω) about the centroid in the head's profile frame.
    pub fn from_resistance_6x6(m: &[[f64; 6]; 6], offset_m: f64) -> Self {
        let idx = [0, 1, 5];
        let mut matrix = [[0.0; 3]; 3];
        for (a, &i) in idx.iter().enumerate() {
            for (b, &j) in idx.iter().enumerate() {
                matrix[a][b] = m[i][j];
            }
        }
        HeadDrag {
            matrix,
            offset_m,
            lateral_offset_m: 0.0,
        }
    }

    /// The head of `cell` from any 6×6 resistance `r` about the head's centroid in the body
    /// frame (e.g. [`crate::hydro::head_resistance`] or [`exact_ellipsoid`]), placed where the
    /// swimmer places it: the junction is [`crate::beat::flagellum_base`] (the rear pole plus
    /// the 0.05 µm neck, relative to the centroid), so the centroid sits at −base from it.
    pub fn for_cell(cell: &CellParams, r: &Resistance) -> Result<Self> {
        let base = crate::beat::flagellum_base(cell)?;
        let mut h = HeadDrag::from_resistance_6x6(&r.matrix, -base.x);
        h.lateral_offset_m = -base.y;
        Ok(h)
    }

    /// The head of `cell` in a fluid of viscosity `viscosity_pa_s` from its surface
    /// ([`crate::hydro::head_resistance`] with the default regularised-Stokeslet parameters,
    /// ≈ 1 s per head): the real head shape, so presets F–K differ from A.
    pub fn from_head_surface(cell: &CellParams, viscosity_pa_s: f64) -> Result<Self> {
        HeadDrag::for_cell(cell, &head_surface_resistance(cell, viscosity_pa_s)?)
    }

    /// The cheaper fallback: the exact ellipsoid ([`exact_ellipsoid`], Oberbeck/Jeffery) of
    /// the head's length, width and thickness, centred on its centroid, placed as
    /// [`HeadDrag::for_cell`] does. Same-size heads of different shape (F–K) coincide here.
    pub fn ellipsoid_of_head(cell: &CellParams, viscosity_pa_s: f64) -> Result<Self> {
        HeadDrag::for_cell(cell, &head_ellipsoid_resistance(cell, viscosity_pa_s)?)
    }

    /// The same head in a fluid `factor` times as viscous (Stokes drag is linear in μ).
    pub fn scaled(&self, factor: f64) -> Self {
        let mut h = *self;
        h.matrix.iter_mut().flatten().for_each(|v| *v *= factor);
        h
    }
}

/// How the base (head–tail junction) moves. The unloaded rod lies along +x from the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Base {
    /// Position and angle imposed; with `heave_amplitude_m` ≠ 0 the base is driven sideways,
    /// y₀ = a sin(2πf t) (the driven end of Machin 1958 / Wiggins & Goldstein 1998).
    Clamped {
        /// Lateral heave amplitude (m).
        heave_amplitude_m: f64,
        /// Heave frequency (Hz).
        heave_frequency_hz: f64,
    },
    /// Junction held in place, free to rotate against the head's rotational drag.
    Pinned(HeadDrag),
    /// Free swimming: force- and torque-free head + flagellum.
    Free(HeadDrag),
    /// Free swimming without a head (force- and torque-free filament alone).
    FreeNoHead,
}

impl Base {
    /// A clamped, motionless base.
    pub fn clamped() -> Self {
        Base::Clamped {
            heave_amplitude_m: 0.0,
            heave_frequency_hz: 0.0,
        }
    }
}

/// Dynein activity: the internal active moment m_a(s, t) (N m) of the two doublet groups.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Dynein {
    /// No motors: passive elastic rod.
    Passive,
    /// Preferred-curvature wave κ₀ = A sin(2πs/λ − 2πft), m_a = EI(s) κ₀ (Brokaw's prescribed
    /// bending; the moment is EI(κ − κ₀)).
    PreferredCurvature {
        /// Curvature amplitude A (1/m).
        amplitude_per_m: f64,
        /// Wavelength λ (m).
        wavelength_m: f64,
        /// Frequency f (Hz).
        frequency_hz: f64,
    },
    /// Prescribed travelling switch between the groups: m_a = m₀ tanh(β sin(2πs/λ − 2πft)),
    /// i.e. group A fully on where the phase is positive, B where it is negative, with
    /// switch points travelling at λf, smoothed by the steepness β.
    Travelling {
        /// Moment of one fully active group, m₀ (N m).
        moment_n_m: f64,
        /// Wavelength λ (m).
        wavelength_m: f64,
        /// Frequency f (Hz).
        frequency_hz: f64,
        /// Sigmoid steepness β (dimensionless; ≳ 5 is nearly a square wave).
        steepness: f64,
    },
    /// Curvature-controlled switching (geometric clutch): the activity p ∈ [0, 1] of group A
    /// at each joint (group B has 1 − p; m_a = m₀(2p − 1)) relaxes with the motor time
    /// constant τ_a towards a relay with hysteresis, τ_a ṗ = S(β[κ_c(2p − 1) − κ]/κ_c) − p,
    /// S the logistic function: group A switches off once the curvature it drives exceeds
    /// +κ_c, group B once it falls below −κ_c. Frequency and wave then self-organise.
    CurvatureControl {
        /// Moment of one fully active group, m₀ (N m).
        moment_n_m: f64,
        /// Switching curvature κ_c (1/m).
        threshold_per_m: f64,
        /// Motor switching time τ_a (s).
        time_constant_s: f64,
        /// Sigmoid steepness β.
        steepness: f64,
    },
    /// Sliding-force curvature control (Brokaw 1971 J. Exp. Biol. 55:289; Brokaw 1972 Biophys.
    /// J. 12:564): the same relay as [`Dynein::CurvatureControl`] sets the activity p_k at each
    /// joint, but what the motors there produce is a sliding force, i.e. an active moment *per
    /// unit length* f_a = f₀(2p − 1); the active bending moment is its integral over the
    /// distal part, m_a(s) = ∫_s^L f_a ds' (zero at the free tip), discretely
    /// m_a(s_j) = Σ_{k ≥ j} f₀(2p_k − 1) Δs. A bent region thus loads every joint proximal to
    /// it, which gives the self-organised wave a direction (docs/mechanics.md, "Sliding-force
    /// curvature control").
    SlidingControl {
        /// Active moment per unit length of one fully active group, f₀ (N m/m = N).
        moment_per_length_n: f64,
        /// Switching curvature κ_c (1/m).
        threshold_per_m: f64,
        /// Motor switching time τ_a (s).
        time_constant_s: f64,
        /// Sigmoid steepness β.
        steepness: f64,
    },
    /// The muscle-torque wave of Gazzola, Dudte, McCormick & Mahadevan 2018 (R. Soc. Open Sci.
    /// 5:171628, §5.2.1; PyElastica's `MuscleTorques` with `with_spline`), as an internal
    /// active moment: m_a(s, t) = r(t) β(σ) sin(2πft − 2πσL/λ) with σ = 1 − s/L (PyElastica
    /// applies the profile from the far end), β the cubic B-spline with coefficients
    /// `coefficients_n_m` on the open uniform knots (0,0,0,0,⅓,⅔,1,1,1,1) and the ramp
    /// r(t) = min(1, t/t_r). A couple on two adjacent elements is exactly an internal moment
    /// at their joint, so this reproduces the peer's activation.
    MuscleTorque {
        /// B-spline coefficients β₀ … β₅ (N m; PyElastica sets the first and last to 0).
        coefficients_n_m: [f64; 6],
        /// Wavelength λ (m).
        wavelength_m: f64,
        /// Frequency f (Hz).
        frequency_hz: f64,
        /// Ramp-up time t_r (s).
        ramp_up_s: f64,
    },
}

/// Cubic B-spline of [`Dynein::MuscleTorque`] at σ ∈ [0, 1] (Cox–de Boor recursion).
pub fn muscle_spline(c: &[f64; 6], x: f64) -> f64 {
    const T: [f64; 10] = [0.0, 0.0, 0.0, 0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0, 1.0, 1.0, 1.0];
    let x = x.clamp(0.0, 1.0);
    // Knot span μ with T[μ] ≤ x < T[μ+1] (the last span is closed at x = 1).
    let mu = (3..6).rev().find(|&i| x >= T[i]).unwrap_or(3);
    // de Boor's algorithm, degree 3.
    let mut d: [f64; 4] = std::array::from_fn(|j| c[mu - 3 + j]);
    for r in 1..=3 {
        for j in (r..=3).rev() {
            let i = mu - 3 + j;
            let den = T[i + 4 - r] - T[i];
            let a = if den > 0.0 { (x - T[i]) / den } else { 0.0 };
            d[j] = (1.0 - a) * d[j - 1] + a * d[j];
        }
    }
    d[3]
}

/// Everything that defines a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RodConfig {
    /// The flagellum.
    pub filament: Filament,
    /// Base condition.
    pub base: Base,
    /// Dynein activity.
    pub dynein: Dynein,
    /// Constant force on the free tip, world frame (N); (−P, 0) compresses a rod along +x.
    pub tip_force_n: [f64; 2],
}

/// The prescribed travelling dynein switch of the default swimmer: m₀ = 1.5e-16 N m,
/// λ = 55 µm, 15 Hz, β = 3.
pub const DEFAULT_TRAVELLING: Dynein = Dynein::Travelling {
    moment_n_m: 1.5e-16,
    wavelength_m: 55e-6,
    frequency_hz: 15.0,
    steepness: 3.0,
};

/// The local-moment curvature control of the first calibration (docs/mechanics.md,
/// "Calibration"): m₀ = 2e-16 N m, κ_c = 6e4 m⁻¹, τ_a = 1.5 ms, β = 8. Preset A free swimming
/// in saline (1.02 mPa·s, real head, N = 100) beats at 21.2 Hz with a swimming-frame tip
/// amplitude of 7.4 µm, but its wave travels tip → base (λ ≈ 130 µm) and short tails beat
/// faster; kept selectable (`feedback = "local"`), no longer the default.
pub const DEFAULT_LOCAL_CURVATURE_CONTROL: Dynein = Dynein::CurvatureControl {
    moment_n_m: 2e-16,
    threshold_per_m: 6e4,
    time_constant_s: 1.5e-3,
    steepness: 8.0,
};

/// The calibrated sliding-force curvature control, the default curvature control
/// (docs/mechanics.md, "Sliding-force curvature control"): f₀ = 8e-12 N (8 pN µm/µm),
/// κ_c = 2.5e4 m⁻¹, τ_a = 3.5 ms, β = 8. Preset A free swimming in saline (real head,
/// N = 100) beats at 22.7 Hz with a base → tip wave of λ ≈ 75 µm, head-frame amplitude
/// 17.3 µm and 21.6 µm/s; chosen from the scan of `examples/curvature_scan.rs`
/// (`FEEDBACK=sliding`).
pub const DEFAULT_SLIDING_CONTROL: Dynein = Dynein::SlidingControl {
    moment_per_length_n: 8e-12,
    threshold_per_m: 2.5e4,
    time_constant_s: 3.5e-3,
    steepness: 8.0,
};

/// The default curvature control: [`DEFAULT_SLIDING_CONTROL`] (its wave travels base → tip;
/// the local-moment law [`DEFAULT_LOCAL_CURVATURE_CONTROL`] does not).
pub const DEFAULT_CURVATURE_CONTROL: Dynein = DEFAULT_SLIDING_CONTROL;

impl RodConfig {
    /// The active flagellum of `cell` at N = `segments`, free swimming in a fluid of viscosity
    /// `viscosity_pa_s` with the head `head` (e.g. [`HeadDrag::from_head_surface`] or
    /// [`HeadDrag::for_cell`] with a resistance computed elsewhere) and the motors `dynein`:
    /// EI(s) from the default cross-section model, the hydro module's default RFT
    /// coefficients (Gray–Hancock, λ = 55 µm) from the local radius.
    pub fn for_cell(
        cell: &CellParams,
        segments: usize,
        viscosity_pa_s: f64,
        head: HeadDrag,
        dynein: Dynein,
    ) -> Result<Self> {
        let filament = Filament::from_cell(
            cell,
            &StiffnessModel::default(),
            segments,
            viscosity_pa_s,
            &RftCoefficients::default(),
        )?;
        Ok(RodConfig {
            filament,
            base: Base::Free(head),
            dynein,
            tip_force_n: [0.0, 0.0],
        })
    }

    /// The default active flagellum of `cell` ([`RodConfig::for_cell`]) with the real head
    /// ([`HeadDrag::from_head_surface`]: regularised-Stokeslet resistance of the head surface,
    /// ≈ 0.1 s) and the travelling dynein switch [`DEFAULT_TRAVELLING`] (normal cell: ≈ 28
    /// µm/s head-first, tip ≈ 9 µm off axis).
    pub fn default_travelling(
        cell: &CellParams,
        segments: usize,
        viscosity_pa_s: f64,
    ) -> Result<Self> {
        let head = HeadDrag::from_head_surface(cell, viscosity_pa_s)?;
        RodConfig::for_cell(cell, segments, viscosity_pa_s, head, DEFAULT_TRAVELLING)
    }
}

/// Tolerances of the time stepper. Errors are measured on angles (rad), positions in units of
/// L and dynein activities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOptions {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance (rad, or L for positions).
    pub atol: f64,
    /// Largest step (s).
    pub max_step_s: f64,
    /// First step (s).
    pub initial_step_s: f64,
}

impl Default for StepOptions {
    fn default() -> Self {
        StepOptions {
            rtol: 1e-4,
            atol: 1e-5,
            max_step_s: 1e-2,
            initial_step_s: 1e-6,
        }
    }
}

/// The rod in nondimensional form (see the module docs) and its residual.
struct Rod {
    n: usize,
    ds: f64,
    h: Vec<f64>,
    ei: Vec<f64>,
    cn: Vec<f64>,
    ct: Vec<f64>,
    /// Head resistance (nondimensional), axial and lateral centroid offsets (units of L).
    head: Option<([[f64; 3]; 3], f64, f64)>,
    /// Which base DOFs (x₀, y₀, θ_b) are imposed.
    fixed: [bool; 3],
    heave: (f64, f64),
    dynein: DyneinNd,
    tip: [f64; 2],
    /// Number of dynein state variables (N for curvature control, 0 otherwise).
    np: usize,
    /// Free base DOF indices into q.
    free_base: Vec<usize>,
    /// No head and a free base: the base is a free end (zero moment, θ_b ≡ θ_1, not a DOF).
    free_end_base: bool,
    /// The state-independent active moments of the last time asked for, (t, m_a): the
    /// finite-difference Jacobian evaluates the residual 2N + 4 times at one t, and the
    /// B-spline and trigonometry of the prescribed laws were most of its cost.
    ma_cache: std::cell::RefCell<(f64, Vec<f64>)>,
    /// Buffers of the residual, reused across evaluations.
    scratch: std::cell::RefCell<Option<Work>>,
}

#[derive(Clone, Copy)]
enum DyneinNd {
    Passive,
    Curvature {
        amp: f64,
        k: f64,
        w: f64,
    },
    Travelling {
        m0: f64,
        k: f64,
        w: f64,
        beta: f64,
    },
    Control {
        m0: f64,
        kc: f64,
        tau: f64,
        beta: f64,
        /// Sliding-force feedback: m_a is the distal sum of m₀(2p − 1)Δs (m₀ then a moment per
        /// unit length) instead of the local m₀(2p − 1).
        distal: bool,
    },
    Muscle {
        coef: [f64; 6],
        k: f64,
        w: f64,
        ramp: f64,
    },
}

/// The sliding-force active moment of [`Dynein::SlidingControl`] (Brokaw 1971): the distal sum
/// m_a(s_j) = Σ_{k ≥ j} f₀(2p_k − 1) Δs, the discrete m_a(s) = ∫_s^L f_a(s') ds', into `ma`.
pub fn distal_moment(f0: f64, ds: f64, p: &[f64], ma: &mut [f64]) {
    let mut acc = 0.0;
    for (m, pk) in ma.iter_mut().zip(p).rev() {
        acc += f0 * (2.0 * pk - 1.0) * ds;
        *m = acc;
    }
}

fn logistic(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

struct Work {
    q: Vec<f64>,
    qd: Vec<f64>,
    qf: Vec<f64>,
    qc: Vec<f64>,
    kappa: Vec<f64>,
    ma: Vec<f64>,
}

impl Rod {
    fn dim(&self) -> usize {
        self.free_base.len() + self.n + self.np
    }

    /// Imposed base pose and velocity at nondimensional time t.
    fn base_motion(&self, t: f64) -> ([f64; 3], [f64; 3]) {
        let (a, w) = self.heave;
        (
            [0.0, a * (w * t).sin(), 0.0],
            [0.0, a * w * (w * t).cos(), 0.0],
        )
    }

    /// Full q, q̇ and dynein state from the unknowns.
    fn unpack(&self, t: f64, y: &[f64], yd: &[f64], q: &mut [f64], qd: &mut [f64]) {
        let (p0, v0) = self.base_motion(t);
        q[..3].copy_from_slice(&p0);
        qd[..3].copy_from_slice(&v0);
        for (m, &i) in self.free_base.iter().enumerate() {
            q[i] = y[m];
            qd[i] = yd[m];
        }
        let o = self.free_base.len();
        q[3..3 + self.n].copy_from_slice(&y[o..o + self.n]);
        qd[3..3 + self.n].copy_from_slice(&yd[o..o + self.n]);
        if self.free_end_base {
            q[2] = q[3];
            qd[2] = qd[3];
        }
    }

    /// Generalised drag forces −R q̇ into `out` (length N+3).
    fn drag_forces(&self, q: &[f64], qd: &[f64], out: &mut [f64]) {
        let n = self.n;
        let ds = self.ds;
        out.iter_mut().for_each(|v| *v = 0.0);
        // Velocity at the start node of each segment, accumulated from the base.
        let mut v = [qd[0], qd[1]];
        let mut fseg = vec![[0.0f64; 2]; n];
        let mut sseg = vec![[0.0f64; 2]; n];
        for k in 0..n {
            let (s, c) = q[3 + k].sin_cos();
            let t = [c, s];
            let nn = [-s, c];
            let w = qd[3 + k];
            let b = [w * nn[0], w * nn[1]];
            let kmul = |u: [f64; 2]| -> [f64; 2] {
                let ut = t[0] * u[0] + t[1] * u[1];
                let (cn, ct) = (self.cn[k], self.ct[k]);
                [
                    cn * u[0] + (ct - cn) * ut * t[0],
                    cn * u[1] + (ct - cn) * ut * t[1],
                ]
            };
            let ka = kmul(v);
            let kb = kmul(b);
            fseg[k] = [
                -(ds * ka[0] + 0.5 * ds * ds * kb[0]),
                -(ds * ka[1] + 0.5 * ds * ds * kb[1]),
            ];
            sseg[k] = [
                -(0.5 * ds * ds * ka[0] + ds * ds * ds / 3.0 * kb[0]),
                -(0.5 * ds * ds * ka[1] + ds * ds * ds / 3.0 * kb[1]),
            ];
            v = [v[0] + ds * b[0], v[1] + ds * b[1]];
        }
        let mut g = [0.0, 0.0];
        for k in (0..n).rev() {
            let (s, c) = q[3 + k].sin_cos();
            let nn = [-s, c];
            out[3 + k] = nn[0] * (ds * g[0] + sseg[k][0]) + nn[1] * (ds * g[1] + sseg[k][1]);
            g[0] += fseg[k][0];
            g[1] += fseg[k][1];
        }
        out[0] = g[0];
        out[1] = g[1];
        if let Some((r, d, dl)) = &self.head {
            let (s, c) = q[2].sin_cos();
            // Head frame: e1 along the head's axis (to its tip), e2 = ẑ × e1 across it.
            let e1 = [-c, -s];
            let e2 = [s, -c];
            let wb = qd[2];
            // Centroid at r₀ + d e1 + d_l e2 moves with ṙ₀ + ω ẑ × (d e1 + d_l e2).
            let cd = [
                qd[0] + wb * (d * e2[0] - dl * e1[0]),
                qd[1] + wb * (d * e2[1] - dl * e1[1]),
            ];
            let u = [
                e1[0] * cd[0] + e1[1] * cd[1],
                e2[0] * cd[0] + e2[1] * cd[1],
                wb,
            ];
            let mut f = [0.0; 3];
            for i in 0..3 {
                f[i] = -(r[i][0] * u[0] + r[i][1] * u[1] + r[i][2] * u[2]);
            }
            let fw = [f[0] * e1[0] + f[1] * e2[0], f[0] * e1[1] + f[1] * e2[1]];
            out[0] += fw[0];
            out[1] += fw[1];
            // Torque about the junction: T_c + (d e1 + d_l e2) × F = T_c + d F_y − d_l F_x.
            out[2] += f[2] + d * f[1] - dl * f[0];
        }
    }

    /// Curvatures at the joints and the active moments there.
    fn joints(&self, t: f64, q: &[f64], p: &[f64], kappa: &mut [f64], ma: &mut [f64]) {
        for j in 0..self.n {
            kappa[j] = if j == 0 && self.free_end_base {
                0.0
            } else {
                (q[3 + j] - q[2 + j]) / self.h[j]
            };
        }
        match self.dynein {
            DyneinNd::Control {
                m0, distal: true, ..
            } => distal_moment(m0, self.ds, p, ma),
            DyneinNd::Control {
                m0, distal: false, ..
            } => {
                for (m, pj) in ma.iter_mut().zip(p) {
                    *m = m0 * (2.0 * pj - 1.0);
                }
            }
            _ => {
                let mut cache = self.ma_cache.borrow_mut();
                if cache.0 != t {
                    self.prescribed_moments(t, &mut cache.1);
                    cache.0 = t;
                }
                ma.copy_from_slice(&cache.1);
            }
        }
        if self.free_end_base {
            ma[0] = 0.0;
        }
    }

    /// The active moments of the state-independent laws at time t.
    fn prescribed_moments(&self, t: f64, ma: &mut [f64]) {
        for (j, m) in ma.iter_mut().enumerate() {
            let s = j as f64 * self.ds;
            *m = match self.dynein {
                DyneinNd::Passive | DyneinNd::Control { .. } => 0.0,
                DyneinNd::Curvature { amp, k, w } => self.ei[j] * amp * (k * s - w * t).sin(),
                DyneinNd::Travelling { m0, k, w, beta } => {
                    m0 * (beta * (k * s - w * t).sin()).tanh()
                }
                DyneinNd::Muscle { coef, k, w, ramp } => {
                    let sigma = 1.0 - s;
                    (t / ramp).min(1.0) * muscle_spline(&coef, sigma) * (w * t - k * sigma).sin()
                }
            };
        }
    }

    /// Conservative + active + load generalised forces Q into `out` (length N+3).
    fn forces(&self, q: &[f64], kappa: &[f64], ma: &[f64], out: &mut [f64]) {
        let n = self.n;
        out.iter_mut().for_each(|v| *v = 0.0);
        let m = |j: usize| -> f64 {
            if j < n && !(j == 0 && self.free_end_base) {
                self.ei[j] * kappa[j] - ma[j]
            } else {
                0.0
            }
        };
        out[2] = m(0);
        for k in 1..=n {
            out[2 + k] = m(k) - m(k - 1);
        }
        if self.tip != [0.0, 0.0] {
            out[0] += self.tip[0];
            out[1] += self.tip[1];
            for k in 0..n {
                let (s, c) = q[3 + k].sin_cos();
                out[3 + k] += self.ds * (-s * self.tip[0] + c * self.tip[1]);
            }
        }
    }

    fn eval(&self, t: f64, y: &[f64], yd: &[f64], w: &mut Work, out: &mut [f64]) {
        let n = self.n;
        let o = self.free_base.len();
        self.unpack(t, y, yd, &mut w.q, &mut w.qd);
        let p = &y[o + n..];
        self.joints(t, &w.q, p, &mut w.kappa, &mut w.ma);
        self.drag_forces(&w.q, &w.qd, &mut w.qf);
        let qc = &mut w.qc;
        self.forces(&w.q, &w.kappa, &w.ma, qc);
        // R q̇ − Q = −(drag) − Q on the free rows.
        for (m, &i) in self.free_base.iter().enumerate() {
            out[m] = -w.qf[i] - qc[i];
        }
        for k in 0..n {
            out[o + k] = -w.qf[3 + k] - qc[3 + k];
        }
        if let DyneinNd::Control { kc, tau, beta, .. } = self.dynein {
            let pd = &yd[o + n..];
            for j in 0..self.np {
                let target = logistic(beta * (kc * (2.0 * p[j] - 1.0) - w.kappa[j]) / kc);
                out[o + n + j] = tau * pd[j] - (target - p[j]);
            }
        }
    }

    fn work(&self) -> Work {
        Work {
            q: vec![0.0; self.n + 3],
            qd: vec![0.0; self.n + 3],
            qf: vec![0.0; self.n + 3],
            qc: vec![0.0; self.n + 3],
            kappa: vec![0.0; self.n],
            ma: vec![0.0; self.n],
        }
    }
}

impl ImplicitSystem for Rod {
    fn dim(&self) -> usize {
        Rod::dim(self)
    }
    fn residual(&self, t: f64, y: &[f64], yd: &[f64], out: &mut [f64]) {
        let mut scratch = self.scratch.borrow_mut();
        let w = scratch.get_or_insert_with(|| self.work());
        self.eval(t, y, yd, w, out);
    }
}

/// A picture of the rod at one instant (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct RodState {
    /// Time (s).
    pub time_s: f64,
    /// Node positions r_0 … r_N (m).
    pub nodes_m: Vec<[f64; 2]>,
    /// Segment tangent angles θ_1 … θ_N (rad).
    pub angles_rad: Vec<f64>,
    /// Base (head) orientation θ_b (rad).
    pub base_angle_rad: f64,
    /// Curvature at the joints s_j = jL/N, j = 0 … N−1 (1/m).
    pub curvature_per_m: Vec<f64>,
    /// Activity of group A at the joints (curvature control only; empty otherwise).
    pub activity: Vec<f64>,
}

/// Energy bookkeeping (J), integrated with the trapezoidal rule over accepted steps.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EnergyLedger {
    /// Elastic energy now, Σ ½ EI h κ² (J).
    pub elastic_j: f64,
    /// Work done by the motors since the start, ∫ P_a dt (J).
    pub active_work_j: f64,
    /// Energy dissipated by drag since the start, ∫ q̇ᵀRq̇ dt (J).
    pub dissipated_j: f64,
    /// Work done by the tip force since the start (J).
    pub load_work_j: f64,
}

/// A running elastohydrodynamic simulation.
pub struct Simulation {
    rod: Rod,
    solver: Bdf2,
    length: f64,
    tau: f64,
    ei_ref: f64,
    ledger: EnergyLedger,
    powers: [f64; 3],
}

impl Simulation {
    /// Start from the straight rod along +x perturbed by the segment angles `angles_rad`
    /// (N entries; the base angle starts at 0) and, for curvature control, the activities
    /// `activity` (N entries in [0, 1]; ignored otherwise).
    pub fn new(
        config: &RodConfig,
        angles_rad: &[f64],
        activity: Option<&[f64]>,
        options: StepOptions,
    ) -> Result<Self> {
        let f = &config.filament;
        f.validate()?;
        let n = f.segments();
        if angles_rad.len() != n {
            return Err(Error::param(
                "angles_rad",
                angles_rad.len(),
                format!("need one angle per segment ({n})"),
            ));
        }
        let (zeta, ei_ref) = f.reference();
        let l = f.length_m;
        let tau = zeta * l.powi(4) / ei_ref;
        let ds = 1.0 / n as f64;
        let mut h = vec![ds; n];
        h[0] = 0.5 * ds;
        let m_scale = ei_ref / l;
        let dynein = nondimensional_dynein(&config.dynein, l, tau, m_scale)?;
        let (fixed, head, heave) = match config.base {
            Base::Clamped {
                heave_amplitude_m,
                heave_frequency_hz,
            } => (
                [true; 3],
                None,
                (heave_amplitude_m / l, 2.0 * PI * heave_frequency_hz * tau),
            ),
            Base::Pinned(hd) => ([true, true, false], Some(hd), (0.0, 0.0)),
            Base::Free(hd) => ([false; 3], Some(hd), (0.0, 0.0)),
            Base::FreeNoHead => ([false; 3], None, (0.0, 0.0)),
        };
        let head = head.map(|hd| {
            let r = hd.matrix;
            let mut m = [[0.0; 3]; 3];
            // Scale: translation ζL, coupling ζL², rotation ζL³.
            for i in 0..3 {
                for j in 0..3 {
                    let power = 1 + (i == 2) as i32 + (j == 2) as i32;
                    m[i][j] = r[i][j] / (zeta * l.powi(power));
                }
            }
            (m, hd.offset_m / l, hd.lateral_offset_m / l)
        });
        let free_end_base = head.is_none() && !fixed[2];
        let free_base: Vec<usize> = (0..3)
            .filter(|&i| !(fixed[i] || i == 2 && free_end_base))
            .collect();
        let np = if matches!(dynein, DyneinNd::Control { .. }) {
            n
        } else {
            0
        };
        let rod = Rod {
            n,
            ds,
            h,
            ei: f
                .bending_stiffness_n_m2
                .iter()
                .map(|e| e / ei_ref)
                .collect(),
            cn: f.drag.iter().map(|d| d.normal_pa_s / zeta).collect(),
            ct: f.drag.iter().map(|d| d.tangential_pa_s / zeta).collect(),
            head,
            fixed,
            heave,
            dynein,
            tip: [
                config.tip_force_n[0] * l * l / ei_ref,
                config.tip_force_n[1] * l * l / ei_ref,
            ],
            np,
            free_base,
            free_end_base,
            ma_cache: std::cell::RefCell::new((f64::NAN, vec![0.0; n])),
            scratch: std::cell::RefCell::new(None),
        };
        let mut y0 = vec![0.0; rod.dim()];
        let o = rod.free_base.len();
        y0[o..o + n].copy_from_slice(angles_rad);
        if np > 0 {
            match activity {
                Some(a) if a.len() == n => y0[o + n..].copy_from_slice(a),
                Some(a) => {
                    return Err(Error::param(
                        "activity",
                        a.len(),
                        format!("need one activity per joint ({n})"),
                    ))
                }
                None => y0[o + n..].iter_mut().for_each(|v| *v = 0.5),
            }
        }
        let opts = BdfOptions {
            rtol: options.rtol,
            atol: options.atol,
            initial_step: options.initial_step_s / tau,
            max_step: options.max_step_s / tau,
            min_step: 1e-12 * options.max_step_s / tau,
        };
        let solver = Bdf2::new(&rod, 0.0, y0, opts)?;
        let mut sim = Simulation {
            rod,
            solver,
            length: l,
            tau,
            ei_ref,
            ledger: EnergyLedger::default(),
            powers: [0.0; 3],
        };
        sim.powers = sim.current_powers();
        sim.ledger.elastic_j = sim.elastic_energy();
        Ok(sim)
    }

    /// The relaxation time τ = ζL⁴/EI_ref (s) used as the time unit.
    pub fn time_unit_s(&self) -> f64 {
        self.tau
    }

    /// Current time (s).
    pub fn time_s(&self) -> f64 {
        self.solver.t() * self.tau
    }

    /// Stepper counters.
    pub fn stats(&self) -> BdfStats {
        self.solver.stats()
    }

    /// Energy bookkeeping so far.
    pub fn ledger(&self) -> EnergyLedger {
        self.ledger
    }

    /// (P_a, D, P_load) nondimensional at the current point.
    fn current_powers(&self) -> [f64; 3] {
        let rod = &self.rod;
        let n = rod.n;
        let mut w = rod.work();
        let t = self.solver.t();
        let y = self.solver.y();
        let yd = self.solver.yd();
        rod.unpack(t, y, yd, &mut w.q, &mut w.qd);
        let o = rod.free_base.len();
        rod.joints(t, &w.q, &y[o + n..], &mut w.kappa, &mut w.ma);
        rod.drag_forces(&w.q, &w.qd, &mut w.qf);
        let diss: f64 = -(0..n + 3).map(|i| w.qf[i] * w.qd[i]).sum::<f64>();
        let mut pa = 0.0;
        for j in 0..n {
            pa += w.ma[j] * (w.qd[3 + j] - w.qd[2 + j]);
        }
        // Tip velocity.
        let mut vt = [w.qd[0], w.qd[1]];
        for k in 0..n {
            let (s, c) = w.q[3 + k].sin_cos();
            vt[0] += -rod.ds * s * w.qd[3 + k];
            vt[1] += rod.ds * c * w.qd[3 + k];
        }
        let pl = rod.tip[0] * vt[0] + rod.tip[1] * vt[1];
        [pa, diss, pl]
    }

    fn elastic_energy(&self) -> f64 {
        let s = self.state();
        let l = self.length;
        let n = self.rod.n;
        let ei = self.ei_ref;
        (0..n)
            .map(|j| 0.5 * self.rod.ei[j] * ei * self.rod.h[j] * l * s.curvature_per_m[j].powi(2))
            .sum()
    }

    /// Take one adaptive step; returns its length (s).
    pub fn step(&mut self) -> Result<f64> {
        let t0 = self.solver.t();
        let h = self.solver.step(&self.rod).map_err(|e| match e {
            Error::Numerical { method, why } => Error::Numerical {
                method,
                why: format!(
                    "{why} in units of τ = {:e} s, i.e. at t = {:e} s",
                    self.tau,
                    t0 * self.tau
                ),
            },
            e => e,
        })?;
        let p = self.current_powers();
        let e_unit = self.ei_ref / self.length; // energy unit
        for (i, acc) in [
            &mut self.ledger.active_work_j,
            &mut self.ledger.dissipated_j,
            &mut self.ledger.load_work_j,
        ]
        .into_iter()
        .enumerate()
        {
            *acc += 0.5 * (p[i] + self.powers[i]) * h * e_unit;
        }
        self.powers = p;
        self.ledger.elastic_j = self.elastic_energy();
        Ok(h * self.tau)
    }

    /// Step until the current time reaches `t_s` (the last step may overshoot it; use
    /// [`Simulation::state_at`] for the state at `t_s` itself).
    pub fn advance_to(&mut self, t_s: f64) -> Result<()> {
        while self.time_s() < t_s {
            self.step()?;
        }
        Ok(())
    }

    /// The current state.
    pub fn state(&self) -> RodState {
        self.state_from(self.solver.t(), self.solver.y())
    }

    /// The state at `t_s` within the last step (quadratic interpolation of the unknowns).
    pub fn state_at(&self, t_s: f64) -> RodState {
        let t = t_s / self.tau;
        self.state_from(t, &self.solver.interpolate(t))
    }

    fn state_from(&self, t: f64, y: &[f64]) -> RodState {
        let rod = &self.rod;
        let n = rod.n;
        let l = self.length;
        let mut q = vec![0.0; n + 3];
        let mut qd = vec![0.0; n + 3];
        let zero = vec![0.0; y.len()];
        rod.unpack(t, y, &zero, &mut q, &mut qd);
        let mut nodes = Vec::with_capacity(n + 1);
        let mut r = [q[0], q[1]];
        nodes.push([r[0] * l, r[1] * l]);
        for k in 0..n {
            let (s, c) = q[3 + k].sin_cos();
            r = [r[0] + rod.ds * c, r[1] + rod.ds * s];
            nodes.push([r[0] * l, r[1] * l]);
        }
        let o = rod.free_base.len();
        let mut kappa = vec![0.0; n];
        let mut ma = vec![0.0; n];
        rod.joints(t, &q, &y[o + n..], &mut kappa, &mut ma);
        let _ = rod.fixed;
        RodState {
            time_s: t * self.tau,
            nodes_m: nodes,
            angles_rad: q[3..].to_vec(),
            base_angle_rad: q[2],
            curvature_per_m: kappa.iter().map(|k| k / l).collect(),
            activity: y[o + n..].to_vec(),
        }
    }
}

/// The dynein law in the stepper's units (lengths by L, time by τ, moments by EI_ref/L), its
/// fields checked and named; shared by the planar and the 3D rod.
fn nondimensional_dynein(dynein: &Dynein, l: f64, tau: f64, m_scale: f64) -> Result<DyneinNd> {
    let positive = |field: &str, v: f64| -> Result<f64> {
        if v > 0.0 && v.is_finite() {
            Ok(v)
        } else {
            Err(Error::param(field, v, "must be positive"))
        }
    };
    let finite = |field: &str, v: f64| -> Result<f64> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(Error::param(field, v, "must be finite"))
        }
    };
    Ok(match *dynein {
        Dynein::Passive => DyneinNd::Passive,
        Dynein::PreferredCurvature {
            amplitude_per_m,
            wavelength_m,
            frequency_hz,
        } => DyneinNd::Curvature {
            amp: finite("dynein.amplitude_per_m", amplitude_per_m)? * l,
            k: 2.0 * PI * l / positive("dynein.wavelength_m", wavelength_m)?,
            w: 2.0 * PI * finite("dynein.frequency_hz", frequency_hz)? * tau,
        },
        Dynein::Travelling {
            moment_n_m,
            wavelength_m,
            frequency_hz,
            steepness,
        } => DyneinNd::Travelling {
            m0: finite("dynein.moment_n_m", moment_n_m)? / m_scale,
            k: 2.0 * PI * l / positive("dynein.wavelength_m", wavelength_m)?,
            w: 2.0 * PI * finite("dynein.frequency_hz", frequency_hz)? * tau,
            beta: positive("dynein.steepness", steepness)?,
        },
        Dynein::MuscleTorque {
            coefficients_n_m,
            wavelength_m,
            frequency_hz,
            ramp_up_s,
        } => {
            let mut coef = [0.0; 6];
            for (i, c) in coefficients_n_m.iter().enumerate() {
                coef[i] = finite("dynein.coefficients_n_m", *c)? / m_scale;
            }
            DyneinNd::Muscle {
                coef,
                k: 2.0 * PI * l / positive("dynein.wavelength_m", wavelength_m)?,
                w: 2.0 * PI * finite("dynein.frequency_hz", frequency_hz)? * tau,
                ramp: positive("dynein.ramp_up_s", ramp_up_s)? / tau,
            }
        }
        Dynein::CurvatureControl {
            moment_n_m,
            threshold_per_m,
            time_constant_s,
            steepness,
        } => DyneinNd::Control {
            m0: finite("dynein.moment_n_m", moment_n_m)? / m_scale,
            kc: positive("dynein.threshold_per_m", threshold_per_m)? * l,
            tau: positive("dynein.time_constant_s", time_constant_s)? / tau,
            beta: positive("dynein.steepness", steepness)?,
            distal: false,
        },
        Dynein::SlidingControl {
            moment_per_length_n,
            threshold_per_m,
            time_constant_s,
            steepness,
        } => DyneinNd::Control {
            // A moment per unit length: scale EI_ref/L², i.e. m_scale / L.
            m0: finite("dynein.moment_per_length_n", moment_per_length_n)? * l / m_scale,
            kc: positive("dynein.threshold_per_m", threshold_per_m)? * l,
            tau: positive("dynein.time_constant_s", time_constant_s)? / tau,
            beta: positive("dynein.steepness", steepness)?,
            distal: true,
        },
    })
}
