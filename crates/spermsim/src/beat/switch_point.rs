//! Dynein switch-point model of the beat (paper §3, eqs. 9–16), made dimensionally consistent.
//!
//! **Axoneme.** Nine outer doublets sit on a ring of radius R (from the doublet diameter and gap,
//! [`CellParams::axoneme_doublet_ring_radius_m`]) at the angles of
//! [`CellParams::doublet_angle`], 40° apart. `axoneme.group_three` names the three doublets of
//! one group; the other six form the opposite group (paper §3, refs. 29–32).
//!
//! **Sliding moment.** Dynein on doublet k pushes its neighbour k+1 (mod 9) distally. A sliding
//! force pair F (tipward on k+1 at ρ_{k+1}, baseward on k at ρ_k) exerts on the cross-section
//! the bending moment M = F t × (ρ_{k+1} − ρ_k), which bends the flagellum towards k+1 (the
//! doublet pushed distally ends up on the concave side). A group G with per-doublet force F_G
//! gives M_G = F_G t × Σ_{k∈G}(ρ_{k+1} − ρ_k). The nine inter-doublet chords close a polygon,
//! Σ_k (ρ_{k+1} − ρ_k) = 0 (equivalently the nine doublet vectors ρ_k sum to zero), so for equal
//! per-doublet force the 3- and 6-groups' moments are exactly equal and opposite
//! ([`group_moments`]). For a contiguous 3-group the chord sum is ρ_{k+3} − ρ_k, of length
//! 2R sin(3·20°) = 2R sin(π/3): the sin(π/3) of the paper's eq. 15 is this lever arm.
//!
//! **Asymmetry.** Real sperm bend more in the principal than in the reverse direction. With
//! equal forces the geometry cannot produce that, so it is an explicit parameter:
//! the 6-group's per-doublet force is `reverse_to_principal` × the 3-group's, and reverse bends
//! have exactly that ratio of curvature to principal bends.
//!
//! **Activation and switching** (paper eq. 16, made a staircase): at the N dynein nodes (the
//! midpoints s_i of N equal segments) δ_i(t) = A sin(2π s_i/λ − 2πft), constant over each
//! segment. Where δ > 0 the 3-group is active with force F_P·δ per doublet, where δ < 0 the
//! 6-group with F_R·|δ|; the active group switches exactly where δ changes sign, and the
//! passive group contributes nothing (paper: "δ_N = κ = ω = 0 along the inactive filaments").
//!
//! **Curvature** (replaces the paper's eq. 15): κ_i = E(s_i)·|M_G(δ_i)|/EI, i.e.
//! κ = E(s) (F_G |δ| 2R sin(π/3))/EI, with the envelope E(s) = 1 − (1 − e₀) e^{−s/ℓ_e} (the stiff
//! midpiece bends less than the principal piece).
//!
//! **3D: intrinsic twist.** The bending direction is the active group's, rotated about the
//! tangent by the intrinsic twist φ(s,t) = −χ(q s + 2π f_r t) (body convention), added to the
//! base beat-plane angle ψ₀. In the paper's eqs. 12–14 that is ω_N = κ sin θ, ω_B = κ cos θ with
//! θ = ψ₀ + φ, and ω_T = τ + ∂sφ = 0 (the doublets run parallel to the axis, no material twist),
//! so the centreline's torsion is τ = −∂sφ = χq: a non-zero q makes the beat non-planar, f_r
//! precesses the beat plane in the body frame. Both roll the bending plane.
//!
//! **Roll sense χ** (`roll_sense`, +1 by default). The head must roll counter-clockwise seen
//! from head to tail (Ω·x̂ > 0). Reasoning for the default (confirmed in free swimming, docs/swimming.md): for small amplitude the curvature κ₀ sin(ks − ωt)e^{iθ(s)} with θ = q′s (complex
//! notation in the y–z plane) is the sum of two circularly polarised travelling waves,
//! e^{i((k+q′)s − ωt)} whose points circle the axis clockwise (about −x) and
//! e^{i(−(k−q′)s + ωt)} whose points circle counter-clockwise (about +x). Their displacements
//! scale as 1/wavenumber², so for q′ > 0 the counter-clockwise one dominates the drag torque on
//! the tail, and torque balance makes the body counter-rotate: Ω·x̂ < 0. Hence θ = −χq s with
//! χ = +1 (q′ = −q < 0) gives Ω·x̂ > 0. A precessing plane θ = −χ2πf_r t likewise makes the head
//! counter-rotate, Ω·x̂ > 0 for χ = +1. If free swimming shows the opposite, flip `roll_sense`.
//!
//! **Where the paper's values were replaced and why** (they are dimensionally inconsistent):
//! * A = 0.63 L (a length) → `activation_amplitude` A, the dimensionless fraction of motors
//!   active at the crest (default 1); curvature follows from force × lever / EI.
//! * λ = 0.05 r_head (≈ 0.07 µm, a thousandth of the flagellum) → `wavelength_um` = 55 µm, one
//!   wave on the 55 µm flagellum as in human sperm.
//! * ω = 0.05 Hz (a 20 s beat) → `frequency_hz` = 20 Hz (human sperm beat at 10–20 Hz; the
//!   paper's 5.4 Hz is the head's rotation rate).
//! * eq. 15's s² factor (m², making κ grow ∝ s² and vanish at the base) → the dimensionless
//!   envelope E(s); sin(π/3)⁻¹ → the geometric lever 2R sin(π/3) of the active group.
//!
//! **Defaults** are in absolute units and do not depend on the tail length: a shorter tail keeps
//! wavelength, frequency, force and curvature amplitude and has fewer motors (the node count
//! follows the motor density of the paper's N = 100 on the 55 µm normal flagellum). The
//! defaults (20 Hz, λ = 55 µm, 565 pN per doublet, envelope e₀ = 0 rising over 40 µm,
//! twist 0.78 °/µm, reverse/principal 0.9) are calibrated so that preset A swims like the
//! paper's normal model (≈ 31 µm/s, 5.4 Hz roll, 7.3 µm swimming-frame amplitude); the
//! scan and the trade-offs are in docs/swimming.md.

use super::integrate::integrate;
use super::{base_frame, BeatModel, BeatState};
use crate::error::{Error, Result};
use crate::units::um;
use crate::CellParams;
use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

use crate::morphology::REFERENCE_FLAGELLUM_LENGTH_M;

/// Parameters of the switch-point model (the `[beat]` table with `model = "switch_point"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SwitchPointParams {
    /// Beat frequency f (Hz); paper eq. 16's ω (given there as 0.05 Hz). Default 20 Hz (calibrated).
    pub frequency_hz: f64,
    /// Wavelength λ of the activation along the arclength (µm); paper eq. 16's λ
    /// (given there as 0.05 r_head). Default 55 µm (calibrated).
    pub wavelength_um: f64,
    /// Activation amplitude A of eq. 16: the fraction of a group's motors active at the crest
    /// (dimensionless, (0, 1]); the paper's A = 0.63 L. Default 1.
    pub activation_amplitude: f64,
    /// Sliding force per doublet of the principal (3-doublet) group at full activation (pN):
    /// the summed force of the active motors across one inter-doublet gap. Default 565 pN,
    /// calibrated to the paper's normal swimmer (docs/swimming.md).
    pub force_per_doublet_pn: f64,
    /// Ratio of the 6-group's per-doublet force to the 3-group's = reverse/principal curvature
    /// ratio (1 = symmetric beat). Default 0.9.
    pub reverse_to_principal: f64,
    /// Width w of the principal ↔ reverse switch, in units of the activation δ (≥ 0): the
    /// curvature per unit activation blends smoothly from the reverse to the principal value
    /// as κ ∝ δ[(1 + r)/2 + (1 − r)/2 tanh(δ/w)] (r = `reverse_to_principal`), instead of
    /// jumping at δ = 0. Dynein switching is not instantaneous, and a jump in the curvature
    /// rate at every node twice a period makes any time integrator of the swimmer first order.
    /// 0 restores the sharp switch. Default 0.2 (≤ 1 % change of the swimming speed; see
    /// docs/beat.md).
    pub switch_width: f64,
    /// Bending stiffness EI that turns the active moment into curvature (N m²). Default 1e-21,
    /// a bare axoneme (REFERENCES.md).
    pub bending_stiffness_n_m2: f64,
    /// Envelope E(s) = 1 − (1 − e₀) e^{−s/ℓ_e} at the base, e₀ ∈ [0, 1] (replaces eq. 15's s²).
    /// Default 0 (calibrated: the bend grows from the base).
    pub envelope_base: f64,
    /// Envelope rise length ℓ_e (µm). Default 40 µm (calibrated: the bend grows along the
    /// flagellum, so the tip swings wide while the head wobbles little).
    pub envelope_length_um: f64,
    /// Rate q at which the intrinsic twist φ rotates the bending plane along the flagellum
    /// (degrees per µm of arclength, ≥ 0; the sense is `roll_sense`). Default 0.78 °/µm (calibrated
    /// to the paper's 5.4 Hz head rotation).
    pub twist_deg_per_um: f64,
    /// Rate f_r at which φ precesses the beat plane in the body frame (Hz, ≥ 0). Default 0.
    pub roll_frequency_hz: f64,
    /// Sense χ = ±1 of the roll: +1 is chosen so that the free-swimming head rolls
    /// counter-clockwise seen from head to tail (Ω·x̂ > 0). See the module docs.
    pub roll_sense: f64,
    /// Angle ψ₀ of the principal bend direction at the base, about +x from +y towards +z
    /// (degrees); 0 puts the base beat plane in the head's flat x–y plane.
    pub beat_plane_deg: f64,
    /// Number N of dynein nodes per doublet; default (None): the motor density of the paper's
    /// N = `axoneme.dynein_nodes` on a 55 µm flagellum, so shorter tails get fewer motors.
    pub dynein_nodes: Option<usize>,
}

impl Default for SwitchPointParams {
    fn default() -> Self {
        SwitchPointParams {
            frequency_hz: 20.0,
            wavelength_um: 55.0,
            activation_amplitude: 1.0,
            force_per_doublet_pn: DEFAULT_FORCE_PN,
            reverse_to_principal: 0.9,
            switch_width: DEFAULT_SWITCH_WIDTH,
            bending_stiffness_n_m2: 1e-21,
            envelope_base: 0.0,
            envelope_length_um: 40.0,
            twist_deg_per_um: 0.78,
            roll_frequency_hz: 0.0,
            roll_sense: 1.0,
            beat_plane_deg: 0.0,
            dynein_nodes: None,
        }
    }
}

/// Default width of the principal ↔ reverse switch (activation units): resolved by ~60 time
/// steps per period, so the swimmer's RK4 keeps its fourth order.
pub const DEFAULT_SWITCH_WIDTH: f64 = 0.2;

/// Default per-doublet force (pN), calibrated with the other defaults so that preset A swims
/// like the paper's normal model (§6.1: ≈ 31 µm/s, 7.3 µm maximum amplitude in the swimming
/// frame); see docs/swimming.md, "Calibration".
pub const DEFAULT_FORCE_PN: f64 = 565.0;

/// Doublet centre vectors ρ_k (k = 0..n−1 for doublets 1..n) in the cross-section, body frame at
/// the base (x = 0, doublet 1 at +y, numbered towards +z), in metres.
pub fn doublet_positions(cell: &CellParams) -> Vec<DVec3> {
    let r = cell.axoneme_doublet_ring_radius_m();
    (1..=cell.axoneme.doublets)
        .map(|k| {
            let a = cell.doublet_angle(k);
            DVec3::new(0.0, r * a.cos(), r * a.sin())
        })
        .collect()
}

/// Bending moments (N m, body frame at the base, tangent t = −x̂) of the 3-doublet group and of
/// the opposite 6-doublet group when every motor of a group pushes with the given per-doublet
/// force: M_G = F_G t × Σ_{k∈G}(ρ_{k+1} − ρ_k).
pub fn group_moments(cell: &CellParams, force_three_n: f64, force_six_n: f64) -> (DVec3, DVec3) {
    let rho = doublet_positions(cell);
    let n = rho.len();
    let t = DVec3::NEG_X;
    let (mut c3, mut c6) = (DVec3::ZERO, DVec3::ZERO);
    for k in 0..n {
        let chord = rho[(k + 1) % n] - rho[k];
        if cell.axoneme.group_three.contains(&(k + 1)) {
            c3 += chord;
        } else {
            c6 += chord;
        }
    }
    (force_three_n * t.cross(c3), force_six_n * t.cross(c6))
}

/// The dynein switch-point beat of one cell.
#[derive(Debug, Clone)]
pub struct SwitchPoint {
    params: SwitchPointParams,
    s: Vec<f64>,
    s_mid: Vec<f64>,
    envelope: Vec<f64>,
    base: DVec3,
    q0: DQuat,
    k: f64,
    omega: f64,
    kappa_principal: f64,
    kappa_reverse: f64,
    psi0: f64,
    twist: f64,
    roll_rate: f64,
    period: Option<f64>,
}

fn check(field: &str, v: f64, ok: bool, why: &str) -> Result<()> {
    if v.is_finite() && ok {
        Ok(())
    } else {
        Err(Error::param(format!("beat.{field}"), v, why))
    }
}

impl SwitchPoint {
    /// Build the model for `cell` with its flagellum starting at `base` (body frame, m; use
    /// [`super::flagellum_base`]).
    pub fn new(cell: &CellParams, p: &SwitchPointParams, base: DVec3) -> Result<Self> {
        check(
            "frequency_hz",
            p.frequency_hz,
            p.frequency_hz > 0.0,
            "must be > 0",
        )?;
        check(
            "wavelength_um",
            p.wavelength_um,
            p.wavelength_um > 0.0,
            "must be > 0",
        )?;
        check(
            "activation_amplitude",
            p.activation_amplitude,
            p.activation_amplitude >= 0.0 && p.activation_amplitude <= 1.0,
            "is a fraction of active motors, in [0, 1]",
        )?;
        check(
            "force_per_doublet_pn",
            p.force_per_doublet_pn,
            p.force_per_doublet_pn >= 0.0,
            "must be ≥ 0",
        )?;
        check(
            "reverse_to_principal",
            p.reverse_to_principal,
            p.reverse_to_principal >= 0.0,
            "must be ≥ 0",
        )?;
        check(
            "switch_width",
            p.switch_width,
            p.switch_width >= 0.0 && p.switch_width.is_finite(),
            "must be ≥ 0 (0: sharp switch)",
        )?;
        check(
            "bending_stiffness_n_m2",
            p.bending_stiffness_n_m2,
            p.bending_stiffness_n_m2 > 0.0,
            "must be > 0",
        )?;
        check(
            "envelope_base",
            p.envelope_base,
            (0.0..=1.0).contains(&p.envelope_base),
            "must lie in [0, 1]",
        )?;
        check(
            "envelope_length_um",
            p.envelope_length_um,
            p.envelope_length_um > 0.0,
            "must be > 0",
        )?;
        check(
            "twist_deg_per_um",
            p.twist_deg_per_um,
            p.twist_deg_per_um >= 0.0,
            "must be ≥ 0 (the sense is roll_sense)",
        )?;
        check(
            "roll_frequency_hz",
            p.roll_frequency_hz,
            p.roll_frequency_hz >= 0.0,
            "must be ≥ 0 (the sense is roll_sense)",
        )?;
        check(
            "roll_sense",
            p.roll_sense,
            p.roll_sense == 1.0 || p.roll_sense == -1.0,
            "must be +1 or -1",
        )?;
        check("beat_plane_deg", p.beat_plane_deg, true, "must be finite")?;
        if !base.is_finite() {
            return Err(Error::param(
                "beat.base",
                format!("{base:?}"),
                "must be finite",
            ));
        }
        let len = cell.tail_length_m();
        let n = match p.dynein_nodes {
            Some(n) if n >= 2 => {
                crate::limits::FLAGELLUM_NODES.check_value("beat.dynein_nodes", n as f64)?;
                n
            }
            Some(n) => return Err(Error::param("beat.dynein_nodes", n, "at least 2 nodes")),
            None => {
                let density = cell.axoneme.dynein_nodes as f64 / REFERENCE_FLAGELLUM_LENGTH_M;
                ((density * len).round() as usize).max(2)
            }
        };
        let h = len / n as f64;
        let s: Vec<f64> = (0..=n).map(|i| i as f64 * h).collect();
        let s_mid: Vec<f64> = (0..n).map(|i| (i as f64 + 0.5) * h).collect();
        let le = um(p.envelope_length_um);
        let envelope = s_mid
            .iter()
            .map(|&x| 1.0 - (1.0 - p.envelope_base) * (-x / le).exp())
            .collect();

        let (m3, _) = group_moments(cell, 1.0, 1.0);
        let lever = m3.length();
        // Unit force: the lever arm (m). Symmetric groups (e.g. 1, 4, 7) cancel to round-off.
        if lever < 1e-9 * cell.axoneme_doublet_ring_radius_m() {
            return Err(Error::param(
                "axoneme.group_three",
                format!("{:?}", cell.axoneme.group_three),
                "this group produces no bending moment",
            ));
        }
        let kappa_principal = p.force_per_doublet_pn * 1e-12 * lever / p.bending_stiffness_n_m2;
        let kappa_reverse = p.reverse_to_principal * kappa_principal;
        let period = common_period(p.frequency_hz, p.roll_frequency_hz);
        Ok(SwitchPoint {
            params: p.clone(),
            s,
            s_mid,
            envelope,
            base,
            q0: DQuat::from_mat3(&base_frame()),
            k: 2.0 * PI / um(p.wavelength_um),
            omega: 2.0 * PI * p.frequency_hz,
            kappa_principal,
            kappa_reverse,
            psi0: p.beat_plane_deg.to_radians(),
            twist: p.roll_sense * p.twist_deg_per_um.to_radians() / um(1.0),
            roll_rate: p.roll_sense * 2.0 * PI * p.roll_frequency_hz,
            period,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &SwitchPointParams {
        &self.params
    }

    /// Number N of dynein nodes (segments).
    pub fn dynein_nodes(&self) -> usize {
        self.s_mid.len()
    }

    /// Curvature amplitude of a principal bend at full activation, before the envelope (1/m):
    /// F_P·|Σ chords|/EI.
    pub fn principal_curvature(&self) -> f64 {
        self.kappa_principal
    }

    /// Curvature amplitude of a reverse bend (1/m).
    pub fn reverse_curvature(&self) -> f64 {
        self.kappa_reverse
    }

    /// Signed curvature at dynein node `i` and time `t` (1/m): > 0 principal bend (3-group
    /// active), < 0 reverse bend (6-group active).
    pub fn signed_curvature(&self, i: usize, t: f64) -> f64 {
        let d = self.params.activation_amplitude * (self.k * self.s_mid[i] - self.omega * t).sin();
        self.kappa_principal * d * self.switch_gain(d).0 * self.envelope[i]
    }

    /// The curvature gain g(δ) of a unit of activation δ (1 for a principal bend, r for a
    /// reverse bend, blended over the switch width) and its derivative dg/dδ.
    fn switch_gain(&self, d: f64) -> (f64, f64) {
        let r = self.params.reverse_to_principal;
        let w = self.params.switch_width;
        if w == 0.0 {
            return (if d >= 0.0 { 1.0 } else { r }, 0.0);
        }
        let th = (d / w).tanh();
        (
            0.5 * (1.0 + r) + 0.5 * (1.0 - r) * th,
            0.5 * (1.0 - r) * (1.0 - th * th) / w,
        )
    }
}

/// Common period of the beat (f) and of the roll (f_r): T = m/f when f/f_r = m/n with n ≤ 1000.
fn common_period(f: f64, fr: f64) -> Option<f64> {
    if fr == 0.0 {
        return Some(1.0 / f);
    }
    let ratio = f / fr;
    (1..=1000usize).find_map(|n| {
        let m = (ratio * n as f64).round();
        ((ratio * n as f64 - m).abs() < 1e-9 * m.max(1.0) && m >= 1.0).then(|| m / f)
    })
}

impl BeatModel for SwitchPoint {
    fn name(&self) -> &'static str {
        "switch_point"
    }

    fn arclengths(&self) -> &[f64] {
        &self.s
    }

    fn period(&self) -> Option<f64> {
        self.period
    }

    fn evaluate(&self, t: f64, st: &mut BeatState) {
        st.ensure(self.s.len());
        st.t = t;
        let a = self.params.activation_amplitude;
        for i in 0..self.s_mid.len() {
            let h = self.s[i + 1] - self.s[i];
            let (sn, cs) = (self.k * self.s_mid[i] - self.omega * t).sin_cos();
            let d = a * sn;
            let d_dot = -a * self.omega * cs;
            let (g, dg) = self.switch_gain(d);
            let c = self.kappa_principal * self.envelope[i];
            let kap = c * d * g;
            let kap_dot = c * d_dot * (g + d * dg);
            // Bending direction θ = ψ₀ + φ, φ = −χ(q s + 2π f_r t) (body convention).
            let th = self.psi0 - self.twist * self.s_mid[i] - self.roll_rate * t;
            let th_dot = -self.roll_rate;
            let (st_, ct) = th.sin_cos();
            // Paper eqs. 12–14: (ω_N, ω_B, ω_T) = (κ sin θ, κ cos θ, 0).
            st.rot[i] = h * DVec3::new(kap * st_, kap * ct, 0.0);
            st.rot_dot[i] = h * DVec3::new(
                kap_dot * st_ + kap * th_dot * ct,
                kap_dot * ct - kap * th_dot * st_,
                0.0,
            );
        }
        integrate(
            &self.s,
            self.base,
            self.q0,
            &st.rot,
            &st.rot_dot,
            &mut st.r,
            &mut st.frames,
            Some(&mut st.dr_dt),
        );
    }
}
