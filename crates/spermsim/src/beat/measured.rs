//! A beat measured by imaging (holography, optical diffraction tomography — the paper's
//! 2000 fps optics): body-frame centreline snapshots over one period drive the model.
//!
//! Input: rows `t_s, s_um, x_um, y_um, z_um` (already parsed, each with its 1-based source line),
//! the same node set s in every snapshot, snapshots evenly spaced over one period `period_s`
//! (snapshot m at t₀ + mT/M). Construction:
//!
//! 1. **Arclength.** Measured curves are not exactly inextensible. Each snapshot is
//!    reparametrised by its *own* arclength: a natural cubic spline through the nodes on their
//!    chord-length parameter, then one refinement with the spline's arclength (3-point
//!    Gauss–Legendre per interval). The snapshot's length ℓₘ is recorded; when
//!    (max ℓ − min ℓ)/mean ℓ exceeds 1 % a warning is returned in [`BeatModel::warnings`].
//! 2. **In s**: each snapshot is resampled at the normalised arclengths uᵢ = i/(K−1) (K the
//!    number of data nodes) by its spline, positions and ∂ξ/∂u. The model's nodes are
//!    sᵢ = uᵢ·ℓ̄ with ℓ̄ the mean length.
//! 3. **In t**: every node coordinate is interpolated by the real trigonometric polynomial
//!    through the M samples (exact band-limited interpolation, periodic, analytic ∂t).
//!
//! Frames: the tangent is the interpolated ∂ξ/∂u, normalised; d₁, d₂ are transported along the
//! curve without twist (rotation-minimising / Bishop frame) from the base frame (ŷ, −ẑ, −x̂)
//! rotated onto the measured base tangent.
//!
//! Bad data — non-finite values, unequal node counts, non-monotonic s, a node set differing
//! between snapshots, snapshot times not evenly spaced, consecutive nodes further apart than the
//! data's s allows (not a connected curve) — give [`Error::InvalidData`] naming the line.

use super::spline::{CubicSpline, Trig};
use super::{base_frame, BeatModel, BeatState};
use crate::error::{Error, Result};
use crate::units::um;
use glam::{DMat3, DQuat, DVec3};

/// One parsed row of a waveform CSV (`t_s,s_um,x_um,y_um,z_um`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaveformRow {
    /// 1-based line in the source file.
    pub line: usize,
    /// Time of the snapshot (s).
    pub t_s: f64,
    /// Arclength coordinate of the node (µm).
    pub s_um: f64,
    /// Body-frame position (µm).
    pub x_um: f64,
    /// Body-frame position (µm).
    pub y_um: f64,
    /// Body-frame position (µm).
    pub z_um: f64,
}

/// Largest ratio of the distance between consecutive nodes to their s-spacing accepted as a
/// connected (if stretched) curve.
pub const MAX_STRETCH: f64 = 1.5;

/// Length variation over the period above which a warning is given.
pub const LENGTH_WARNING_FRACTION: f64 = 0.01;

/// A measured periodic beat.
#[derive(Debug, Clone)]
pub struct MeasuredWaveform {
    s: Vec<f64>,
    period: f64,
    t0: f64,
    pos: Vec<[Trig; 3]>,
    tan: Vec<[Trig; 3]>,
    harmonics: usize,
    lengths: Vec<f64>,
    warnings: Vec<String>,
}

fn bad(line: usize, why: impl Into<String>) -> Error {
    Error::InvalidData {
        line,
        why: why.into(),
    }
}

impl MeasuredWaveform {
    /// Build from parsed rows and the period (s).
    pub fn from_rows(rows: &[WaveformRow], period_s: f64) -> Result<Self> {
        if !period_s.is_finite() || period_s <= 0.0 {
            return Err(Error::param(
                "beat.period_s",
                period_s,
                "must be a positive, finite number",
            ));
        }
        if rows.is_empty() {
            return Err(bad(0, "no data rows"));
        }
        for r in rows {
            for (name, v) in [
                ("t_s", r.t_s),
                ("s_um", r.s_um),
                ("x_um", r.x_um),
                ("y_um", r.y_um),
                ("z_um", r.z_um),
            ] {
                if !v.is_finite() {
                    return Err(bad(r.line, format!("{name} = {v} is not a finite number")));
                }
            }
        }
        // Group into snapshots of equal t.
        let mut snaps: Vec<&[WaveformRow]> = Vec::new();
        let mut start = 0;
        for i in 1..=rows.len() {
            if i == rows.len() || rows[i].t_s != rows[start].t_s {
                if i < rows.len() && rows[i].t_s < rows[start].t_s {
                    return Err(bad(
                        rows[i].line,
                        format!(
                            "t_s = {} goes back in time (previous snapshot at {})",
                            rows[i].t_s, rows[start].t_s
                        ),
                    ));
                }
                snaps.push(&rows[start..i]);
                start = i;
            }
        }
        let m = snaps.len();
        if m < 3 {
            return Err(bad(
                0,
                format!("{m} snapshot(s): at least 3 over the period are needed"),
            ));
        }
        let k = snaps[0].len();
        if k < 4 {
            return Err(bad(
                snaps[0][0].line,
                format!("{k} nodes per snapshot: at least 4 are needed"),
            ));
        }
        crate::limits::FLAGELLUM_NODES.check("nodes per snapshot", k, k as f64)?;
        crate::limits::SNAPSHOTS_PER_PERIOD.check("snapshots", m, m as f64)?;
        // The trigonometric fit is a direct transform: nodes × 6 series × M² products.
        crate::limits::MEASURED_WAVEFORM_WORK.check(
            "snapshots",
            format!("{m} of {k} nodes"),
            6.0 * k as f64 * (m as f64).powi(2),
        )?;
        let s_range = snaps[0][k - 1].s_um - snaps[0][0].s_um;
        let dt = period_s / m as f64;
        let t0 = snaps[0][0].t_s;
        if t0 < 0.0 || t0 >= dt * (1.0 + 1e-6) {
            return Err(bad(
                snaps[0][0].line,
                format!("first snapshot at t_s = {t0}: snapshots must be evenly spaced on [0, period_s = {period_s})"),
            ));
        }
        for (mi, snap) in snaps.iter().enumerate() {
            if snap.len() != k {
                return Err(bad(
                    snap[0].line,
                    format!(
                        "snapshot at t_s = {} has {} nodes, the first has {k}",
                        snap[0].t_s,
                        snap.len()
                    ),
                ));
            }
            let want = t0 + mi as f64 * dt;
            if (snap[0].t_s - want).abs() > 1e-3 * dt {
                return Err(bad(
                    snap[0].line,
                    format!(
                        "snapshot {} at t_s = {} but {m} snapshots evenly spaced over period_s = {period_s} need t_s = {want}",
                        mi + 1,
                        snap[0].t_s
                    ),
                ));
            }
            for j in 0..k {
                let r = &snap[j];
                if (r.s_um - snaps[0][j].s_um).abs() > 1e-6 * s_range.abs().max(1e-300) {
                    return Err(bad(
                        r.line,
                        format!(
                            "s_um = {} differs from the first snapshot's node {} (s_um = {})",
                            r.s_um,
                            j + 1,
                            snaps[0][j].s_um
                        ),
                    ));
                }
                if j > 0 {
                    let ds = r.s_um - snap[j - 1].s_um;
                    if ds <= 0.0 {
                        return Err(bad(
                            r.line,
                            format!(
                                "s_um = {} does not increase (previous node {})",
                                r.s_um,
                                snap[j - 1].s_um
                            ),
                        ));
                    }
                    let p = DVec3::new(r.x_um, r.y_um, r.z_um);
                    let q = DVec3::new(snap[j - 1].x_um, snap[j - 1].y_um, snap[j - 1].z_um);
                    let d = (p - q).length();
                    if d > MAX_STRETCH * ds || d < 1e-6 * ds {
                        return Err(bad(
                            r.line,
                            format!(
                                "not a connected curve: this node is {d:.4} µm from the previous one while s advances {ds:.4} µm"
                            ),
                        ));
                    }
                }
            }
        }

        // 1–2: arclength reparametrisation and resampling of every snapshot.
        let u: Vec<f64> = (0..k).map(|i| i as f64 / (k - 1) as f64).collect();
        let mut pos_samples = vec![vec![[0.0; 3]; m]; k];
        let mut tan_samples = vec![vec![[0.0; 3]; m]; k];
        let mut lengths = Vec::with_capacity(m);
        for (mi, snap) in snaps.iter().enumerate() {
            let pts: Vec<DVec3> = snap
                .iter()
                .map(|r| um(1.0) * DVec3::new(r.x_um, r.y_um, r.z_um))
                .collect();
            let mut par = vec![0.0; k];
            for j in 1..k {
                par[j] = par[j - 1] + (pts[j] - pts[j - 1]).length();
            }
            let mut splines = fit3(&par, &pts);
            // One refinement: the spline's own arclength at the nodes.
            let mut arc = vec![0.0; k];
            for j in 1..k {
                arc[j] = arc[j - 1] + spline_arc(&splines, par[j - 1], par[j]);
            }
            splines = fit3(&arc, &pts);
            let mut total = 0.0;
            for j in 1..k {
                total += spline_arc(&splines, arc[j - 1], arc[j]);
            }
            lengths.push(total);
            let scale = arc[k - 1];
            for i in 0..k {
                let x = u[i] * scale;
                for c in 0..3 {
                    let (v, d) = splines[c].eval(x);
                    pos_samples[i][mi][c] = v;
                    tan_samples[i][mi][c] = d * scale;
                }
            }
        }
        let mean = lengths.iter().sum::<f64>() / m as f64;
        let (lo, hi) = lengths
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &l| {
                (a.min(l), b.max(l))
            });
        let mut warnings = Vec::new();
        if (hi - lo) / mean > LENGTH_WARNING_FRACTION {
            warnings.push(format!(
                "the measured flagellum length varies by {:.2} % over the period ({:.3}–{:.3} µm; more than {} %): \
                 each snapshot was reparametrised by its own arclength",
                100.0 * (hi - lo) / mean,
                lo * 1e6,
                hi * 1e6,
                100.0 * LENGTH_WARNING_FRACTION
            ));
        }
        // 3: trigonometric interpolation in t (the M roots of unity tabulated once: the fit
        // of 6 K series is then 6 K M²/2 multiply-adds, no trigonometric calls).
        let roots = RootsOfUnity::new(m);
        let fit = |samples: &Vec<[f64; 3]>| -> [Trig; 3] {
            let comp = |c: usize| roots.fit(&samples.iter().map(|v| v[c]).collect::<Vec<_>>());
            [comp(0), comp(1), comp(2)]
        };
        let pos: Vec<[Trig; 3]> = pos_samples.iter().map(fit).collect();
        let tan: Vec<[Trig; 3]> = tan_samples.iter().map(fit).collect();
        Ok(MeasuredWaveform {
            s: u.iter().map(|&x| x * mean).collect(),
            period: period_s,
            t0,
            harmonics: m / 2,
            pos,
            tan,
            lengths,
            warnings,
        })
    }

    /// Length of each snapshot along its own arclength (m).
    pub fn snapshot_lengths(&self) -> &[f64] {
        &self.lengths
    }
}

/// cos and sin of 2πj/M, j = 0..M: [`Trig::fit`] with its angles looked up, bitwise the same
/// coefficients (the angle 2π(hm mod M)/M is computed exactly as there).
struct RootsOfUnity {
    cos: Vec<f64>,
    sin: Vec<f64>,
}

impl RootsOfUnity {
    fn new(mm: usize) -> Self {
        let (cos, sin) = (0..mm)
            .map(|j| {
                let ang = 2.0 * std::f64::consts::PI * j as f64 / mm as f64;
                (ang.cos(), ang.sin())
            })
            .unzip();
        RootsOfUnity { cos, sin }
    }

    /// [`Trig::fit`] of `f` (M = the table's length samples).
    fn fit(&self, f: &[f64]) -> Trig {
        let mm = f.len();
        debug_assert_eq!(mm, self.cos.len());
        let nh = mm / 2;
        let mut cos = vec![0.0; nh];
        let mut sin = vec![0.0; nh];
        let mean = f.iter().sum::<f64>() / mm as f64;
        for h in 1..=nh {
            let (mut a, mut b) = (0.0, 0.0);
            for (m, &v) in f.iter().enumerate() {
                let j = h * m % mm;
                a += v * self.cos[j];
                b += v * self.sin[j];
            }
            let nyquist = mm % 2 == 0 && h == nh;
            let scale = if nyquist { 1.0 } else { 2.0 } / mm as f64;
            cos[h - 1] = a * scale;
            sin[h - 1] = if nyquist { 0.0 } else { b * scale };
        }
        Trig { mean, cos, sin }
    }
}

fn fit3(par: &[f64], pts: &[DVec3]) -> [CubicSpline; 3] {
    let c = |f: fn(&DVec3) -> f64| CubicSpline::new(par, &pts.iter().map(f).collect::<Vec<_>>());
    [c(|p| p.x), c(|p| p.y), c(|p| p.z)]
}

fn spline_arc(sp: &[CubicSpline; 3], a: f64, b: f64) -> f64 {
    const G: [(f64, f64); 3] = [
        (-0.774_596_669_241_483_4, 5.0 / 9.0),
        (0.0, 8.0 / 9.0),
        (0.774_596_669_241_483_4, 5.0 / 9.0),
    ];
    let (c, h) = (0.5 * (a + b), 0.5 * (b - a));
    G.iter()
        .map(|&(x, w)| {
            let t = c + h * x;
            w * DVec3::new(sp[0].eval(t).1, sp[1].eval(t).1, sp[2].eval(t).1).length()
        })
        .sum::<f64>()
        * h
}

impl BeatModel for MeasuredWaveform {
    fn name(&self) -> &'static str {
        "waveform_csv"
    }
    fn arclengths(&self) -> &[f64] {
        &self.s
    }
    fn period(&self) -> Option<f64> {
        Some(self.period)
    }
    fn warnings(&self) -> &[String] {
        &self.warnings
    }
    fn evaluate(&self, t: f64, st: &mut BeatState) {
        let n = self.s.len();
        st.ensure(n);
        st.t = t;
        let nh = self.harmonics;
        let omega = 2.0 * std::f64::consts::PI / self.period;
        st.scratch.resize(2 * nh, 0.0);
        let (cs, sn) = st.scratch.split_at_mut(nh);
        for h in 0..nh {
            let (s, c) = ((h + 1) as f64 * omega * (t - self.t0)).sin_cos();
            cs[h] = c;
            sn[h] = s;
        }
        let mut q = DQuat::IDENTITY;
        let mut prev_t = DVec3::NEG_X;
        let q_base = DQuat::from_mat3(&base_frame());
        for i in 0..n {
            let mut p = [0.0; 3];
            let mut v = [0.0; 3];
            let mut d = [0.0; 3];
            for c in 0..3 {
                (p[c], v[c]) = self.pos[i][c].eval_with(cs, sn, omega);
                // The tangent's value only (its time derivative is not needed).
                let tr = &self.tan[i][c];
                d[c] = tr
                    .cos
                    .iter()
                    .zip(&tr.sin)
                    .zip(cs.iter().zip(sn.iter()))
                    .fold(tr.mean, |v, ((a, b), (c, s))| v + (a * c + b * s));
            }
            st.r[i] = DVec3::from_array(p);
            st.dr_dt[i] = DVec3::from_array(v);
            let tang = DVec3::from_array(d).normalize_or(prev_t);
            q = (DQuat::from_rotation_arc(prev_t, tang) * q).normalize();
            prev_t = tang;
            st.frames[i] = DMat3::from_quat(q * q_base);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tabulated_fit_is_bitwise_the_direct_one() {
        for mm in [5, 8, 64, 101] {
            let f: Vec<f64> = (0..mm)
                .map(|m| (0.3 * m as f64).sin() + 0.1 * (m * m % 7) as f64)
                .collect();
            let (a, b) = (Trig::fit(&f), RootsOfUnity::new(mm).fit(&f));
            assert_eq!(a.mean.to_bits(), b.mean.to_bits());
            assert!(a
                .cos
                .iter()
                .zip(&b.cos)
                .all(|(x, y)| x.to_bits() == y.to_bits()));
            assert!(a
                .sin
                .iter()
                .zip(&b.sin)
                .all(|(x, y)| x.to_bits() == y.to_bits()));
        }
    }
}
