//! The 3D emergent beat: run the 3D rod ([`super::rod3d`]) free swimming to its periodic regime
//! and expose one period of its body-frame shape as a periodic [`BeatModel`].
//!
//! Why: the planar [`super::EmergentBeat`] loses everything out of the head's x–y plane — a
//! bending plane that twists along the flagellum or rolls in time, and the roll of the head it
//! drives. The 3D rod keeps it; once settled, its shape in the head frame is periodic and the
//! rest of the pipeline (swimmer, CASA, study) consumes it like any other beat.
//!
//! **Only a prescribed dynein frequency f** (the 3D rod has no curvature control), so there is
//! no period detection: the rod runs for the settle time rounded up to whole *common periods*
//! (below) and one common period is sampled.
//!
//! **Periodicity.** The forcing of the rod in the head frame is m_a(s, t) along the direction
//! θ(s, t) = θ₀ + q s + 2π f_r t of the [`BendingPlane`] (rod3d module docs). m_a has period
//! 1/f; the direction has period 1/|f_r|. Both repeat after T_c = n/f when n f_r/f is an
//! integer, so the exposed beat has period **T_c = n/f, n the smallest integer in
//! 1 … [`MAX_COMMON_PERIODS`] with n f_r/f integral** (to 1e-9); any other f_r is refused,
//! because its body-frame shape is not periodic (only quasi-periodic) and no periodic beat can
//! represent it. f_r = 0 or f_r = ±f, ±2f … give n = 1 (the beat period itself); the twist q
//! along s never affects periodicity.
//!
//! **Representation.** The shape in the body frame is a function of the joint bends
//! (a_j, b_j) alone (the rotation vectors of the rod's Bishop-frame chain, rod3d module docs),
//! so the exposed model is the **temporal Fourier series of the 2N bends** over M = n ·
//! `samples_per_period` snapshots (harmonics 0 … M/2 − 1 of 2π/T_c, trigonometric
//! interpolation without the Nyquist term), put through the rod's own chain
//! D_k = D_{k−1} exp(φ̂_k), r_{k+1} = r_k + Δs t_k: inextensible exactly, smooth and exactly
//! periodic. ∂tξ is the exact derivative of that chain: the segment frames spin with
//! Ω_k = Σ_{j≤k} D_{j−1} J_l(φ_j) φ̇_j (J_l the left Jacobian of SO(3)), ṙ_{k+1} = ṙ_k + Δs
//! Ω_k × t_k.
//!
//! **Frames** (every beat's, [`crate::beat`]): origin at the head centroid, x to the head's tip;
//! the base frame of the rod is the head frame turned by π about z, so a base-frame vector
//! (x, y, z) is (−x, −y, z) in the body frame and the flagellum leaves the base point along −x.
//! Node frames: the base frame at the base, D_{k−1} exp(φ̂_k/2) (the half-way rotation of
//! joint k) at interior nodes, the last segment's at the tip; material (d₁, d₂, d₃) =
//! (−d1, −d2, t) of the rod frame, which is (ŷ, −ẑ, −x̂) at the base as [`crate::beat::base_frame`].

use super::emergent::Series;
use super::rod3d::{bend_maps, BendingPlane, Rod3dConfig, Rod3dState, Simulation3d};
use super::{CycleOptions, Dynein};
use crate::beat::{BeatModel, BeatState};
use crate::error::{Error, Result};
use glam::{DMat3, DQuat, DVec3};
use std::f64::consts::PI;

/// Most beat periods a common period may span (see the module docs).
pub const MAX_COMMON_PERIODS: usize = 8;

/// The smallest n ≤ [`MAX_COMMON_PERIODS`] with n·`rotation_hz`/`frequency_hz` an integer
/// (relative tolerance 1e-9), i.e. the body-frame shape repeats after n beat periods; `None`
/// when there is none.
pub fn common_periods(frequency_hz: f64, rotation_hz: f64) -> Option<usize> {
    if !(frequency_hz > 0.0 && frequency_hz.is_finite() && rotation_hz.is_finite()) {
        return None;
    }
    (1..=MAX_COMMON_PERIODS).find(|&n| {
        let x = n as f64 * rotation_hz / frequency_hz;
        (x - x.round()).abs() <= 1e-9 * x.abs().max(1.0)
    })
}

/// One common period of the settled 3D rod and its measures (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct LimitCycle3d {
    /// The period T_c of the body-frame shape (s): `beat_periods` periods of the dynein.
    pub period_s: f64,
    /// Dynein periods in T_c (n of the module docs).
    pub beat_periods: usize,
    /// The dynein frequency f (Hz).
    pub dynein_frequency_hz: f64,
    /// Segment length Δs (m).
    pub segment_m: f64,
    /// Joint bends (a_j, b_j) (rad) at the M snapshots t₀ + iT_c/M, i = 0 … M−1
    /// (`bends[i][j]`).
    pub bends: Vec<Vec<[f64; 2]>>,
    /// Time of the first snapshot (s since the start of the run; whole periods T_c).
    pub start_s: f64,
    /// Swimming speed of the head centroid over T_c: |Δr_c|/T_c (m/s).
    pub speed_m_s: f64,
    /// Mean head roll rate over T_c: body-frame angular velocity about the head's long axis
    /// (x, towards its tip), summed from the orientation increments between snapshots (rad/s);
    /// positive = right-handed about +x, from +y towards +z (the body convention of
    /// [`crate::beat`]: counter-clockwise seen from the head looking towards the tail).
    pub roll_rate_rad_s: f64,
    /// Head-frame amplitude: max over nodes of half the peak-to-peak body-frame y (m).
    pub amplitude_m: f64,
    /// Largest |z| of any node in the head frame over the period, from the base point (m).
    pub out_of_plane_m: f64,
    /// Largest change of any bend between the start and the end of the sampled period (rad).
    pub closure_rad: f64,
    /// Warnings (period not closed).
    pub warnings: Vec<String>,
}

impl LimitCycle3d {
    /// The frequency of the exposed shape 1/T_c (Hz); the dynein frequency when n = 1.
    pub fn frequency_hz(&self) -> f64 {
        1.0 / self.period_s
    }
}

/// The body-frame chain of the rod: node positions relative to the base point (base frame
/// coordinates) for bends `bends`.
fn chain_nodes(bends: &[[f64; 2]], ds: f64) -> Vec<DVec3> {
    let mut d = DMat3::IDENTITY;
    let mut r = DVec3::ZERO;
    let mut out = Vec::with_capacity(bends.len() + 1);
    out.push(r);
    for b in bends {
        d *= bend_maps(b[0], b[1]).0;
        r += ds * d.x_axis;
        out.push(r);
    }
    out
}

/// Base-frame vector → body (head) frame: a half turn about z.
fn flip(v: DVec3) -> DVec3 {
    DVec3::new(-v.x, -v.y, v.z)
}

/// Run the 3D rod `cfg` from the joint bends `bends_rad` to its periodic regime and sample one
/// common period (module docs): the settle time `opts.settle_s` is rounded up to whole common
/// periods (at least one), then M = n · `opts.samples_per_period` snapshots are taken.
pub fn limit_cycle_3d(
    cfg: &Rod3dConfig,
    bends_rad: &[[f64; 2]],
    opts: &CycleOptions,
) -> Result<LimitCycle3d> {
    if !(opts.settle_s.is_finite() && opts.settle_s > 0.0) {
        return Err(Error::param(
            "cycle.settle_s",
            opts.settle_s,
            "must be positive",
        ));
    }
    if opts.samples_per_period < 8 {
        return Err(Error::param(
            "cycle.samples_per_period",
            opts.samples_per_period,
            "need at least 8",
        ));
    }
    let f = match cfg.dynein {
        Dynein::Travelling { frequency_hz, .. }
        | Dynein::PreferredCurvature { frequency_hz, .. } => frequency_hz,
        _ => {
            return Err(Error::Unsupported(
                "the 3D limit cycle needs a prescribed dynein frequency (travelling switch or \
                 preferred curvature)"
                    .into(),
            ))
        }
    };
    if !(f.is_finite() && f > 0.0) {
        return Err(Error::param("dynein.frequency_hz", f, "must be positive"));
    }
    let BendingPlane { rotation_hz, .. } = cfg.plane;
    let n_per = common_periods(f, rotation_hz).ok_or_else(|| {
        Error::param(
            "plane.rotation_hz",
            rotation_hz,
            format!(
                "the body-frame shape is periodic only when n·rotation_hz/frequency_hz is an \
                 integer for some n ≤ {MAX_COMMON_PERIODS} (frequency_hz = {f})"
            ),
        )
    })?;
    let period = n_per as f64 / f;
    let m = opts.samples_per_period * n_per;
    let mut sim = Simulation3d::new(cfg, bends_rad, opts.step)?;
    let start = (opts.settle_s / period).ceil().max(1.0) * period;
    sim.advance_to(start)?;
    let mut states: Vec<Rod3dState> = Vec::with_capacity(m + 1);
    for i in 0..=m {
        let t = start + period * i as f64 / m as f64;
        sim.advance_to(t)?;
        states.push(sim.state_at(t));
    }
    let nseg = cfg.filament.segments();
    let ds = cfg.filament.length_m / nseg as f64;
    let closure = (0..nseg)
        .flat_map(|j| (0..2).map(move |c| (j, c)))
        .map(|(j, c)| (states[m].bends_rad[j][c] - states[0].bends_rad[j][c]).abs())
        .fold(0.0, f64::max);
    let bmax = states[..m]
        .iter()
        .flat_map(|s| s.bends_rad.iter())
        .map(|b| b[0].hypot(b[1]))
        .fold(0.0, f64::max);
    let mut warnings = Vec::new();
    if closure > 0.05 * bmax {
        warnings.push(format!(
            "the sampled period does not close: joint bends change by up to {closure:.2e} rad \
             over one period (largest bend {bmax:.2e} rad)"
        ));
    }
    // Head-frame excursions.
    let mut lo = vec![f64::INFINITY; nseg + 1];
    let mut hi = vec![f64::NEG_INFINITY; nseg + 1];
    let mut zmax: f64 = 0.0;
    for st in &states[..m] {
        for (k, p) in chain_nodes(&st.bends_rad, ds).into_iter().enumerate() {
            let b = flip(p);
            lo[k] = lo[k].min(b.y);
            hi[k] = hi[k].max(b.y);
            zmax = zmax.max(b.z.abs());
        }
    }
    let amplitude = (0..=nseg)
        .map(|k| 0.5 * (hi[k] - lo[k]))
        .fold(0.0, f64::max);
    let c0 = sim.head_centroid_m(&states[0]);
    let c1 = sim.head_centroid_m(&states[m]);
    let mut roll = 0.0;
    for w in states.windows(2) {
        let mut dq: DQuat = w[0].base_orientation.inverse() * w[1].base_orientation;
        if dq.w < 0.0 {
            dq = -dq;
        }
        roll -= dq.to_scaled_axis().x; // head x = −(base x)
    }
    Ok(LimitCycle3d {
        period_s: period,
        beat_periods: n_per,
        dynein_frequency_hz: f,
        segment_m: ds,
        bends: states[..m].iter().map(|s| s.bends_rad.clone()).collect(),
        start_s: start,
        speed_m_s: (c1 - c0).length() / period,
        roll_rate_rad_s: roll / period,
        amplitude_m: amplitude,
        out_of_plane_m: zmax,
        closure_rad: closure,
        warnings,
    })
}

/// One common period of a 3D limit cycle as a periodic [`BeatModel`] (`elastohydrodynamic`);
/// see the module docs for the representation and the frames.
#[derive(Debug, Clone)]
pub struct EmergentBeat3d {
    s: Vec<f64>,
    ds: f64,
    base: DVec3,
    omega: f64,
    /// Per joint, per component (a, b).
    coeffs: Vec<[Series; 2]>,
    warnings: Vec<String>,
}

impl EmergentBeat3d {
    /// From a 3D limit cycle, the flagellum starting at `base` (body frame, m).
    pub fn new(cycle: &LimitCycle3d, base: DVec3) -> Result<Self> {
        let m = cycle.bends.len();
        if m < 8 {
            return Err(Error::param("cycle.bends", m, "need at least 8 snapshots"));
        }
        if !(cycle.period_s > 0.0 && cycle.period_s.is_finite()) {
            return Err(Error::param(
                "cycle.period_s",
                cycle.period_s,
                "must be positive",
            ));
        }
        let n = cycle.bends[0].len();
        if cycle.bends.iter().any(|b| b.len() != n) || n == 0 {
            return Err(Error::param(
                "cycle.bends",
                n,
                "every snapshot needs the same, non-zero number of joints",
            ));
        }
        let series = |j: usize, c: usize| {
            Series::fit(&cycle.bends.iter().map(|b| b[j][c]).collect::<Vec<_>>())
        };
        Ok(EmergentBeat3d {
            s: (0..=n).map(|k| k as f64 * cycle.segment_m).collect(),
            ds: cycle.segment_m,
            base,
            omega: 2.0 * PI / cycle.period_s,
            coeffs: (0..n).map(|j| [series(j, 0), series(j, 1)]).collect(),
            warnings: cycle.warnings.clone(),
        })
    }

    /// Bend (a_j, b_j) of joint j and its rate at time t (rad, rad/s).
    pub fn bend(&self, j: usize, t: f64) -> ([f64; 2], [f64; 2]) {
        let sc = (self.omega * t).sin_cos();
        let [(va, da), (vb, db)] = self.coeffs[j].each_ref().map(|c| c.eval(sc, self.omega));
        ([va, vb], [da, db])
    }
}

impl BeatModel for EmergentBeat3d {
    fn name(&self) -> &'static str {
        "elastohydrodynamic"
    }
    fn arclengths(&self) -> &[f64] {
        &self.s
    }
    fn period(&self) -> Option<f64> {
        Some(2.0 * PI / self.omega)
    }
    fn evaluate(&self, t: f64, st: &mut BeatState) {
        let n = self.coeffs.len();
        st.ensure(n + 1);
        st.t = t;
        // Rod frame (t, d1, d2) → material (d₁, d₂, d₃) = (−d1, −d2, t), then to the body.
        let material =
            |d: DMat3| DMat3::from_cols(flip(-d.y_axis), flip(-d.z_axis), flip(d.x_axis));
        let mut d = DMat3::IDENTITY;
        let mut om = DVec3::ZERO;
        let mut r = DVec3::ZERO;
        let mut v = DVec3::ZERO;
        st.r[0] = self.base;
        st.dr_dt[0] = DVec3::ZERO;
        st.frames[0] = material(d);
        for k in 0..n {
            let ([pa, pb], [pad, pbd]) = self.bend(k, t);
            // The rod's own chain and spin (rod3d::bend_maps).
            let (e, jy, jz) = bend_maps(pa, pb);
            om += d * jy * pad + d * jz * pbd;
            if k > 0 {
                st.frames[k] = material(d * bend_maps(0.5 * pa, 0.5 * pb).0);
            }
            d *= e;
            let tk = d.x_axis;
            v += self.ds * om.cross(tk);
            r += self.ds * tk;
            st.r[k + 1] = self.base + flip(r);
            st.dr_dt[k + 1] = flip(v);
        }
        st.frames[n] = material(d);
    }
    fn warnings(&self) -> &[String] {
        &self.warnings
    }
}
