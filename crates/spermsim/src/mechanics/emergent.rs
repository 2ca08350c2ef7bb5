//! The emergent beat: run the rod to its limit cycle, measure it, and expose one period of its
//! body-frame shape as a periodic [`BeatModel`].
//!
//! Why: the prescribed-shape pipeline (swimmer, CASA, study) consumes a [`BeatModel`]; the
//! elastohydrodynamic rod produces the shape from the load instead. Once the rod has settled on
//! its limit cycle the shape in the head frame is periodic, so one period of it, sampled and
//! written as a temporal Fourier series per segment, is an ordinary periodic beat whose
//! period is the *emergent* period — the rest of the pipeline needs nothing new.
//!
//! **Period detection.** With a prescribed dynein frequency the period is 1/f. With curvature
//! control the period is measured: after a settling time the curvature at the mid joint is
//! sampled every `probe_step_s`; its upward crossings of its own mean give successive periods,
//! the period is the mean of the last three, and the cycle counts as settled when those differ
//! by less than `settle_tolerance` (otherwise a warning is returned, not an error). A mid
//! curvature whose peak-to-peak stays below 1e-4 rad/L is a rod at rest (its crossings are the
//! stepper's noise): that is [`Error::NoOscillation`], not a beat.
//!
//! **Measures** (all over the sampled period):
//! * frequency 1/T;
//! * head-frame amplitude: max over nodes of half the peak-to-peak head-frame y (as
//!   `beat::measures::max_amplitude` for a planar beat); tip amplitude likewise at the tip;
//! * swimming-frame tip amplitude: half the peak-to-peak lab-frame distance of the tip from the
//!   line through the mean centroid along the period's displacement;
//! * wavelength 2π/|slope| of the phase of the curvature's first temporal Fourier mode along
//!   s (least squares over joints with at least 10 % of the largest modulus, as
//!   `beat::measures::flagellar_wavelength`); for κ ∝ cos(ks − ωt) the phase of
//!   Σ κ e^{−iωt} is −ks, so a **negative slope means a wave travelling base → tip**;
//! * speed |Δr_c|/T of the head centroid over the period (the centroid is a body-fixed point,
//!   so over a whole period this is the swimming speed for a swimmer that does not turn).

use super::{Base, Dynein, RodConfig, RodState, Simulation, StepOptions};
use crate::beat::{base_frame, BeatModel, BeatState};
use crate::error::{Error, Result};
use glam::{DMat3, DVec3};
use std::f64::consts::PI;

/// How [`limit_cycle`] settles and samples the rod.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleOptions {
    /// Time to run before measuring (s) — for a prescribed frequency, rounded up to whole
    /// periods.
    pub settle_s: f64,
    /// Longest extra time spent looking for three equal periods (s).
    pub max_probe_s: f64,
    /// Sampling interval of the mid-joint curvature while detecting the period (s).
    pub probe_step_s: f64,
    /// Relative spread of the last three periods below which the cycle counts as settled.
    pub settle_tolerance: f64,
    /// Snapshots of the final period.
    pub samples_per_period: usize,
    /// Stepper tolerances.
    pub step: StepOptions,
}

impl Default for CycleOptions {
    fn default() -> Self {
        CycleOptions {
            settle_s: 0.5,
            max_probe_s: 2.0,
            probe_step_s: 1e-4,
            settle_tolerance: 1e-2,
            samples_per_period: 64,
            step: StepOptions::default(),
        }
    }
}

/// One period of the settled beat and its measures (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct LimitCycle {
    /// The period T (s).
    pub period_s: f64,
    /// Segment length Δs (m).
    pub segment_m: f64,
    /// Head-frame tangent angles ψ_k = θ_k − θ_b of the N segments at the M snapshots
    /// t₀ + iT/M, i = 0 … M−1 (`shapes[i][k]`, rad).
    pub shapes: Vec<Vec<f64>>,
    /// Time of the first snapshot (s since the start of the run).
    pub start_s: f64,
    /// Head-frame amplitude: max over nodes of half the peak-to-peak lateral excursion (m).
    pub amplitude_m: f64,
    /// Head-frame amplitude of the tip (m).
    pub tip_amplitude_m: f64,
    /// Swimming-frame amplitude of the tip (m): lab frame, from the line of progression.
    pub swimming_tip_amplitude_m: f64,
    /// Flagellar wavelength along s (m).
    pub wavelength_m: f64,
    /// Slope of the curvature phase along s (rad/m): negative = wave travels base → tip.
    pub phase_slope_rad_per_m: f64,
    /// Swimming speed of the head centroid over the period (m/s).
    pub speed_m_s: f64,
    /// Net rotation of the head over the period (rad).
    pub rotation_per_period_rad: f64,
    /// Relative spread of the last three measured periods (0 for a prescribed frequency).
    pub period_spread: f64,
    /// Largest change of any ψ_k between the start and the end of the sampled period (rad).
    pub closure_rad: f64,
    /// Warnings (cycle not settled, not closed, no oscillation …).
    pub warnings: Vec<String>,
}

impl LimitCycle {
    /// The beat frequency 1/T (Hz).
    pub fn frequency_hz(&self) -> f64 {
        1.0 / self.period_s
    }

    /// True when the curvature wave travels from the base towards the tip.
    pub fn travels_base_to_tip(&self) -> bool {
        self.phase_slope_rad_per_m < 0.0
    }
}

/// Centroid of the head (junction for a headless rod) in the lab (m).
fn centroid(cfg: &RodConfig, st: &RodState) -> [f64; 2] {
    let (d, dl) = match cfg.base {
        Base::Free(h) | Base::Pinned(h) => (h.offset_m, h.lateral_offset_m),
        _ => (0.0, 0.0),
    };
    let (s, c) = st.base_angle_rad.sin_cos();
    let (e1, e2) = ([-c, -s], [s, -c]);
    let r0 = st.nodes_m[0];
    [
        r0[0] + d * e1[0] + dl * e2[0],
        r0[1] + d * e1[1] + dl * e2[1],
    ]
}

/// Run `cfg` from the straight rod perturbed by `angles_rad` (and the dynein `activity`, for
/// curvature control) to its limit cycle, then sample one period (see the module docs).
pub fn limit_cycle(
    cfg: &RodConfig,
    angles_rad: &[f64],
    activity: Option<&[f64]>,
    opts: &CycleOptions,
) -> Result<LimitCycle> {
    for (field, v) in [
        ("cycle.settle_s", opts.settle_s),
        ("cycle.max_probe_s", opts.max_probe_s),
        ("cycle.probe_step_s", opts.probe_step_s),
        ("cycle.settle_tolerance", opts.settle_tolerance),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::param(field, v, "must be positive"));
        }
    }
    let m = opts.samples_per_period;
    if m < 8 {
        return Err(Error::param(
            "cycle.samples_per_period",
            m,
            "need at least 8",
        ));
    }
    let n = cfg.filament.segments();
    let mut sim = Simulation::new(cfg, angles_rad, activity, opts.step)?;
    let mut warnings = Vec::new();
    let prescribed = match cfg.dynein {
        Dynein::Travelling { frequency_hz, .. }
        | Dynein::PreferredCurvature { frequency_hz, .. }
        | Dynein::MuscleTorque { frequency_hz, .. } => {
            if frequency_hz.is_nan() || frequency_hz <= 0.0 {
                return Err(Error::param(
                    "dynein.frequency_hz",
                    frequency_hz,
                    "must be positive",
                ));
            }
            Some(1.0 / frequency_hz)
        }
        _ => None,
    };
    let (period, start, spread) = if let Some(p) = prescribed {
        let t0 = (opts.settle_s / p).ceil().max(1.0) * p;
        sim.advance_to(t0)?;
        (p, t0, 0.0)
    } else {
        sim.advance_to(opts.settle_s)?;
        let mid = n / 2;
        // Peak-to-peak mid curvature below 1e-4 rad per length L: at rest, not a beat.
        let floor = 1e-4 / cfg.filament.length_m;
        let mut samples: Vec<(f64, f64)> = Vec::new();
        let mut t = opts.settle_s;
        let t_end = opts.settle_s + opts.max_probe_s;
        let mut result = None;
        while t < t_end {
            t += opts.probe_step_s;
            sim.advance_to(t)?;
            samples.push((t, sim.state_at(t).curvature_per_m[mid]));
            // Check every ~200 probes.
            if samples.len() % 200 != 0 {
                continue;
            }
            let ups = upward_crossings(&samples, floor);
            if ups.len() >= 5 {
                let k = ups.len();
                let p: Vec<f64> = (k - 3..k).map(|i| ups[i] - ups[i - 1]).collect();
                let mean = p.iter().sum::<f64>() / 3.0;
                let spread = p.iter().map(|x| (x / mean - 1.0).abs()).fold(0.0, f64::max);
                if spread < opts.settle_tolerance || t + opts.probe_step_s >= t_end {
                    result = Some((mean, ups[k - 1], spread));
                    break;
                }
            }
        }
        let (mean, last, spread) = match result {
            Some(r) => r,
            None => {
                let ups = upward_crossings(&samples, floor);
                let k = ups.len();
                if k < 3 {
                    return Err(Error::NoOscillation(format!(
                        "{k} upward crossings of the mid-flagellum curvature in {:.3} s after \
                         {:.3} s of settling",
                        opts.max_probe_s, opts.settle_s
                    )));
                }
                let p: Vec<f64> = (1..k).map(|i| ups[i] - ups[i - 1]).collect();
                let mean = p.iter().sum::<f64>() / p.len() as f64;
                let spread = p.iter().map(|x| (x / mean - 1.0).abs()).fold(0.0, f64::max);
                (mean, ups[k - 1], spread)
            }
        };
        if spread >= opts.settle_tolerance {
            warnings.push(format!(
                "the emergent beat did not settle: the last periods differ by {:.2} % \
                 (tolerance {:.2} %)",
                100.0 * spread,
                100.0 * opts.settle_tolerance
            ));
        }
        let now = sim.time_s();
        let start = last + ((now - last) / mean).ceil() * mean;
        (mean, start, spread)
    };
    // Sample one period (M + 1 snapshots: the last closes it).
    let mut states = Vec::with_capacity(m + 1);
    for i in 0..=m {
        let t = start + period * i as f64 / m as f64;
        sim.advance_to(t)?;
        states.push(sim.state_at(t));
    }
    let shapes: Vec<Vec<f64>> = states
        .iter()
        .map(|st| {
            st.angles_rad
                .iter()
                .map(|a| a - st.base_angle_rad)
                .collect()
        })
        .collect();
    let closure = (0..n)
        .map(|k| (shapes[m][k] - shapes[0][k]).abs())
        .fold(0.0, f64::max);
    if closure > 0.05 {
        warnings.push(format!(
            "the sampled period does not close: tangent angles change by up to {closure:.3} rad \
             over one period"
        ));
    }
    let ds = cfg.filament.length_m / n as f64;
    // Head-frame lateral excursion of every node.
    let mut lo = vec![f64::INFINITY; n + 1];
    let mut hi = vec![f64::NEG_INFINITY; n + 1];
    for sh in &shapes[..m] {
        let mut y = 0.0;
        for k in 0..=n {
            if k > 0 {
                y -= ds * sh[k - 1].sin();
            }
            lo[k] = lo[k].min(y);
            hi[k] = hi[k].max(y);
        }
    }
    let half: Vec<f64> = (0..=n).map(|k| 0.5 * (hi[k] - lo[k])).collect();
    let amplitude = half.iter().cloned().fold(0.0, f64::max);
    // Swimming frame and speed.
    let c0 = centroid(cfg, &states[0]);
    let c1 = centroid(cfg, &states[m]);
    let disp = [c1[0] - c0[0], c1[1] - c0[1]];
    let dist = disp[0].hypot(disp[1]);
    let dir = if dist > 0.0 {
        [disp[0] / dist, disp[1] / dist]
    } else {
        let (s, c) = states[0].base_angle_rad.sin_cos();
        [-c, -s]
    };
    let mut cm = [0.0, 0.0];
    for st in &states[..m] {
        let c = centroid(cfg, st);
        cm[0] += c[0] / m as f64;
        cm[1] += c[1] / m as f64;
    }
    let (mut slo, mut shi) = (f64::INFINITY, f64::NEG_INFINITY);
    for st in &states[..m] {
        let tip = st.nodes_m[n];
        let lat = -dir[1] * (tip[0] - cm[0]) + dir[0] * (tip[1] - cm[1]);
        slo = slo.min(lat);
        shi = shi.max(lat);
    }
    // Curvature phase along s.
    let mut modes = vec![(0.0, 0.0); n];
    for (i, st) in states[..m].iter().enumerate() {
        let (sn, cs) = (2.0 * PI * i as f64 / m as f64).sin_cos();
        for j in 1..n {
            modes[j].0 += st.curvature_per_m[j] * cs;
            modes[j].1 -= st.curvature_per_m[j] * sn;
        }
    }
    let slope = phase_slope(&modes[1..], ds, ds);
    let wavelength = match slope {
        Some(k) if k != 0.0 => 2.0 * PI / k.abs(),
        _ => {
            warnings.push("no travelling curvature wave: wavelength undefined".into());
            f64::NAN
        }
    };
    Ok(LimitCycle {
        period_s: period,
        segment_m: ds,
        shapes: shapes[..m].to_vec(),
        start_s: start,
        amplitude_m: amplitude,
        tip_amplitude_m: half[n],
        swimming_tip_amplitude_m: 0.5 * (shi - slo),
        wavelength_m: wavelength,
        phase_slope_rad_per_m: slope.unwrap_or(0.0),
        speed_m_s: dist / period,
        rotation_per_period_rad: states[m].base_angle_rad - states[0].base_angle_rad,
        period_spread: spread,
        closure_rad: closure,
        warnings,
    })
}

/// Upward crossings of the samples' own mean, linearly interpolated (s); none when their peak-to-peak is below `floor` (a rod
/// at rest whose curvature only carries the stepper's noise is not beating).
fn upward_crossings(samples: &[(f64, f64)], floor: f64) -> Vec<f64> {
    let (lo, hi) = samples
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    let range = hi - lo;
    if range.is_nan() || range < floor {
        return Vec::new();
    }
    let mean = samples.iter().map(|p| p.1).sum::<f64>() / samples.len().max(1) as f64;
    let mut ups = Vec::new();
    for w in samples.windows(2) {
        let (y0, y1) = (w[0].1 - mean, w[1].1 - mean);
        if y0 < 0.0 && y1 >= 0.0 {
            ups.push(w[0].0 + (w[1].0 - w[0].0) * (-y0) / (y1 - y0));
        }
    }
    ups
}

/// Least-squares slope (rad per m) of the unwrapped phase of the complex `modes` at
/// s = s0 + i·ds, over the entries with at least 10 % of the largest modulus.
fn phase_slope(modes: &[(f64, f64)], s0: f64, ds: f64) -> Option<f64> {
    let mag: Vec<f64> = modes.iter().map(|z| z.0.hypot(z.1)).collect();
    let mmax = mag.iter().cloned().fold(0.0, f64::max);
    if mmax <= 0.0 || modes.len() < 3 {
        return None;
    }
    let mut phase = vec![0.0; modes.len()];
    for i in 1..modes.len() {
        let (a, b) = modes[i];
        let (c, d) = modes[i - 1];
        phase[i] = phase[i - 1] + (b * c - a * d).atan2(a * c + b * d);
    }
    let (mut sw, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for i in 0..modes.len() {
        if mag[i] >= 0.1 * mmax {
            let x = s0 + i as f64 * ds;
            sw += 1.0;
            sx += x;
            sy += phase[i];
            sxx += x * x;
            sxy += x * phase[i];
        }
    }
    let den = sw * sxx - sx * sx;
    if sw < 3.0 || den <= 0.0 {
        return None;
    }
    Some((sw * sxy - sx * sy) / den)
}

/// One period of an emergent limit cycle as a periodic [`BeatModel`] (`elastohydrodynamic`).
///
/// Frame and nodes as every beat: body frame (origin at the head centroid, x to the head's
/// tip), flagellum from `base` leaving along −x, beating in the head's x–y plane; N + 1 nodes
/// at s_k = kΔs. The head-frame tangent angle of each segment is the temporal Fourier series
/// of its M snapshots (harmonics 0 … M/2 − 1, i.e. trigonometric interpolation without the
/// Nyquist term), so shape and ∂tξ are smooth and exactly periodic. Node k is the end of
/// segment k (exact polygon of the rod); the node tangents are the mean of the adjacent
/// segments' (the head's axis at the base, the last segment's at the tip); ∂tξ is exact for
/// the polygon.
#[derive(Debug, Clone)]
pub struct EmergentBeat {
    s: Vec<f64>,
    ds: f64,
    base: DVec3,
    omega: f64,
    /// Per segment: ψ_k(t) as a Fourier series.
    coeffs: Vec<Series>,
    warnings: Vec<String>,
}

/// A real Fourier series in time, x(t) = a₀ + Σ_h a_h cos hωt + b_h sin hωt, h = 1 … H: the
/// discrete Fourier transform of M equally spaced samples over one period (H = M/2 − 1, so the
/// Nyquist term, which has no derivative consistent with the samples, is dropped). Shared by
/// the planar and the 3D emergent beats.
#[derive(Debug, Clone)]
pub(super) struct Series {
    a0: f64,
    ab: Vec<(f64, f64)>,
}

impl Series {
    /// Fit to the samples x(iT/M), i = 0 … M − 1.
    pub(super) fn fit(samples: &[f64]) -> Self {
        let m = samples.len();
        let a0 = samples.iter().sum::<f64>() / m as f64;
        let ab = (1..(m / 2))
            .map(|h| {
                let (mut a, mut b) = (0.0, 0.0);
                for (i, x) in samples.iter().enumerate() {
                    let (si, co) = (2.0 * PI * ((h * i) % m) as f64 / m as f64).sin_cos();
                    a += 2.0 / m as f64 * x * co;
                    b += 2.0 / m as f64 * x * si;
                }
                (a, b)
            })
            .collect();
        Series { a0, ab }
    }

    /// (x(t), ẋ(t)) with `(s1, c1)` = (sin ωt, cos ωt); the harmonics by angle addition.
    pub(super) fn eval(&self, (s1, c1): (f64, f64), omega: f64) -> (f64, f64) {
        let (mut v, mut d) = (self.a0, 0.0);
        let (mut s, mut c) = (s1, c1);
        for (h, (a, b)) in self.ab.iter().enumerate() {
            let hw = (h + 1) as f64 * omega;
            v += a * c + b * s;
            d += hw * (b * c - a * s);
            let (sn, cn) = (s * c1 + c * s1, c * c1 - s * s1);
            s = sn;
            c = cn;
        }
        (v, d)
    }
}

impl EmergentBeat {
    /// From a limit cycle, the flagellum starting at `base` (body frame, m).
    pub fn new(cycle: &LimitCycle, base: DVec3) -> Result<Self> {
        let m = cycle.shapes.len();
        if m < 8 {
            return Err(Error::param("cycle.shapes", m, "need at least 8 snapshots"));
        }
        let n = cycle.shapes[0].len();
        if !(cycle.period_s > 0.0 && cycle.period_s.is_finite()) {
            return Err(Error::param(
                "cycle.period_s",
                cycle.period_s,
                "must be positive",
            ));
        }
        let coeffs = (0..n)
            .map(|k| Series::fit(&cycle.shapes.iter().map(|sh| sh[k]).collect::<Vec<_>>()))
            .collect();
        Ok(EmergentBeat {
            s: (0..=n).map(|k| k as f64 * cycle.segment_m).collect(),
            ds: cycle.segment_m,
            base,
            omega: 2.0 * PI / cycle.period_s,
            coeffs,
            warnings: cycle.warnings.clone(),
        })
    }

    /// Head-frame tangent angle of segment k and its rate at time t (rad, rad/s).
    pub fn segment_angle(&self, k: usize, t: f64) -> (f64, f64) {
        self.coeffs[k].eval((self.omega * t).sin_cos(), self.omega)
    }
}

impl BeatModel for EmergentBeat {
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
        let b0 = base_frame();
        let mut r = self.base;
        let mut v = DVec3::ZERO;
        let mut prev = 0.0;
        st.r[0] = r;
        st.dr_dt[0] = v;
        st.frames[0] = b0;
        for k in 0..n {
            let (psi, psid) = self.segment_angle(k, t);
            let (sn, cs) = psi.sin_cos();
            r += self.ds * DVec3::new(-cs, -sn, 0.0);
            v += self.ds * psid * DVec3::new(sn, -cs, 0.0);
            st.r[k + 1] = r;
            st.dr_dt[k + 1] = v;
            if k > 0 {
                st.frames[k] = DMat3::from_rotation_z(0.5 * (prev + psi)) * b0;
            }
            prev = psi;
        }
        st.frames[n] = DMat3::from_rotation_z(prev) * b0;
    }
    fn warnings(&self) -> &[String] {
        &self.warnings
    }
}
