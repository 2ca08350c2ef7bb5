//! The CASA (computer-assisted sperm analysis) kinematic measures of a head track.
//!
//! A CASA instrument films the head at a fixed frame rate, joins the centroids into a track and
//! reports velocities and shape measures of that track. The WHO laboratory manual (5th ed. 2010,
//! §3.5.2; 6th ed. 2021, §2.5 and §3.5) and Mortimer (Hum. Reprod. Update 3, 403–439, 1997;
//! Mortimer, Mortimer & van der Horst, Asian J. Androl. 17, 545–553, 2015) name them; their
//! numerical details (window of the average path, time base, ALH algorithm) differ between
//! instruments, so every such choice here is an option with a documented default. The defaults
//! follow OpenCASA (Alquézar-Baeta et al., PLoS Comput. Biol. 15, e1006691, 2019), whose
//! conventions also reproduce the 990 peer-measured tracks in `crates/spermsim/tests/data/casa-tracks`.
//!
//! Definitions (n track points p₀…p_{n−1} at times t₀…t_{n−1}, window w, T = t_{n−1} − t₀):
//! * VCL = Σ|p_{i+1} − p_i| / T (curvilinear velocity);
//! * VSL = |p_{n−1} − p₀| / T (straight-line velocity);
//! * average path a_j = (1/w) Σ_{k=j}^{j+w−1} p_k, j = 0…n−w (m = n − w + 1 points);
//!   VAP = Σ|a_{j+1} − a_j| / T_a with T_a = its own duration, (n − w)/f for frames at rate f
//!   ([`VapTimeBase::AveragePath`], OpenCASA), or T ([`VapTimeBase::FullTrack`]);
//! * LIN = VSL/VCL, STR = VSL/VAP, WOB = VAP/VCL (NaN, i.e. JSON `null`, if the divisor is 0);
//! * ALH: the distance dᵢ of each curvilinear point from the average path (the nearest point of
//!   the polyline a). WHO: "magnitude of lateral displacement of the sperm head about its
//!   average path … expressed as a maximum or an average of such displacements". ALH max =
//!   max dᵢ; ALH mean = the mean of the peaks of d, one per half-beat (the runs between two
//!   crossings of the average path). By default this is the *amplitude* (the displacement to one
//!   side, b for a path b sin(kx) about a straight average); Mortimer notes that some instruments
//!   (Hamilton-Thorn) report the full width, 2×, available as [`AlhConvention::PeakToPeak`];
//! * BCF = number of crossings of the average path by the curvilinear path per second, over
//!   the span of the points paired with average-path points (OpenCASA: crossings·f/(m − 1)).
//!   A sinusoid crosses its axis twice per period, so BCF = 2 × the head's oscillation
//!   frequency. In 2D a crossing is a change of side (sign of the cross product of the average
//!   path's direction with the deviation); in 3D, where a path can wind round its average
//!   without ever meeting it, the side is the sign of the deviation along its principal
//!   direction (the dominant lateral direction of the whole track);
//! * MAD = mean absolute turning angle (degrees, 0–180) between successive non-zero steps of the
//!   curvilinear path (Mortimer 1997: "the time-averaged absolute values of the instantaneous
//!   turning angle of the sperm head along its curvilinear trajectory");
//! * WHO 2021 grade from VSL: rapid progressive ≥ 25 µm/s, slow progressive 5–25 µm/s,
//!   non-progressive < 5 µm/s, immotile when VCL < [`CasaOptions::immotile_vcl_um_s`] (the
//!   WHO criterion, no tail beating, is invisible in a head track; this threshold is spermsim's).
//!
//! Positions are SI (m), times s; the result carries µm and µm/s in its field names.

use crate::{Error, Result};
use glam::DVec3;
use serde::{Deserialize, Deserializer, Serialize};

/// Over which duration the average-path length is divided to give VAP.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VapTimeBase {
    /// The average path's own duration, (n − w)/f for frames at rate f (OpenCASA and the peer
    /// tool of `crates/spermsim/tests/data/casa-tracks`).
    #[default]
    AveragePath,
    /// The full track's duration, (n − 1)/f, as VCL and VSL.
    FullTrack,
}

/// Where elapsed times come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeBase {
    /// The track's own time stamps (must increase strictly).
    #[default]
    Timestamps,
    /// Consecutive points are one frame apart at [`CasaOptions::frame_rate_hz`]; time stamps
    /// only order the points and frame gaps are ignored (OpenCASA; the peer tool).
    FrameCount,
}

/// Whether ALH is the lateral displacement (amplitude) or twice it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AlhConvention {
    /// Displacement of the head to one side of the average path (WHO wording; OpenCASA).
    #[default]
    Amplitude,
    /// Full side-to-side width, 2 × the amplitude (some commercial instruments).
    PeakToPeak,
}

/// Options of the CASA measures (serde: a `[casa]` table in a run config).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CasaOptions {
    /// Frame rate at which a continuous track is sampled ([`measure_continuous`]), and the
    /// frame rate of [`TimeBase::FrameCount`] (Hz). Default 60 Hz (WHO 2021: ≥ 50–60 Hz).
    pub frame_rate_hz: f64,
    /// Points of the moving average that defines the average path. Default 5 (OpenCASA).
    pub smoothing_points: usize,
    /// Duration over which VAP is taken. Default: the average path's own.
    pub vap_time_base: VapTimeBase,
    /// Where elapsed times come from. Default: the time stamps.
    pub time_base: TimeBase,
    /// Amplitude or peak-to-peak ALH. Default: amplitude.
    pub alh: AlhConvention,
    /// A track with VCL below this (µm/s) is graded immotile. Default 5 µm/s.
    pub immotile_vcl_um_s: f64,
}

impl Default for CasaOptions {
    fn default() -> Self {
        CasaOptions {
            frame_rate_hz: 60.0,
            smoothing_points: 5,
            vap_time_base: VapTimeBase::AveragePath,
            time_base: TimeBase::Timestamps,
            alh: AlhConvention::Amplitude,
            immotile_vcl_um_s: 5.0,
        }
    }
}

impl CasaOptions {
    /// Check the options; errors name the field.
    pub fn validate(&self) -> Result<()> {
        if !(self.frame_rate_hz.is_finite() && self.frame_rate_hz > 0.0) {
            return Err(Error::param(
                "casa.frame_rate_hz",
                self.frame_rate_hz,
                "must be a positive number of frames per second",
            ));
        }
        if self.frame_rate_hz > crate::limits::MAX_CASA_FRAME_RATE_HZ {
            return Err(Error::param(
                "casa.frame_rate_hz",
                self.frame_rate_hz,
                format!(
                    "at most {} frames per second (the fastest cameras film at 10⁵–10⁶ fps)",
                    crate::limits::MAX_CASA_FRAME_RATE_HZ
                ),
            ));
        }
        if self.smoothing_points == 0 {
            return Err(Error::param(
                "casa.smoothing_points",
                0,
                "the average path needs a window of at least 1 point",
            ));
        }
        crate::limits::CASA_SMOOTHING
            .check_value("casa.smoothing_points", self.smoothing_points as f64)?;
        if !(self.immotile_vcl_um_s.is_finite() && self.immotile_vcl_um_s >= 0.0) {
            return Err(Error::param(
                "casa.immotile_vcl_um_s",
                self.immotile_vcl_um_s,
                "must be a non-negative speed",
            ));
        }
        Ok(())
    }

    /// Fewest points a track needs: an average path of two points (w + 1) and one turn (3).
    pub fn min_points(&self) -> usize {
        (self.smoothing_points + 1).max(3)
    }
}

/// WHO 2021 motility grade (6th ed. §2.5.5: grades a, b, c, d).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WhoGrade {
    /// Grade a: VSL ≥ 25 µm/s.
    RapidProgressive,
    /// Grade b: 5 ≤ VSL < 25 µm/s.
    SlowProgressive,
    /// Grade c: VSL < 5 µm/s, moving.
    NonProgressive,
    /// Grade d: no movement (VCL below the immotile threshold).
    Immotile,
}

impl WhoGrade {
    /// Grade from VSL and VCL (µm/s) with the immotile threshold on VCL (µm/s).
    pub fn from_speeds(vsl_um_s: f64, vcl_um_s: f64, immotile_vcl_um_s: f64) -> Self {
        if vcl_um_s < immotile_vcl_um_s || vcl_um_s == 0.0 {
            WhoGrade::Immotile
        } else if vsl_um_s >= 25.0 {
            WhoGrade::RapidProgressive
        } else if vsl_um_s >= 5.0 {
            WhoGrade::SlowProgressive
        } else {
            WhoGrade::NonProgressive
        }
    }

    /// The snake_case name used in JSON and tables.
    pub fn as_str(self) -> &'static str {
        match self {
            WhoGrade::RapidProgressive => "rapid_progressive",
            WhoGrade::SlowProgressive => "slow_progressive",
            WhoGrade::NonProgressive => "non_progressive",
            WhoGrade::Immotile => "immotile",
        }
    }
}

impl std::fmt::Display for WhoGrade {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Serde helper: JSON has no NaN (serde_json writes `null`); read `null` back as NaN.
fn nan_if_null<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// The CASA measures of one track. Ratios are dimensionless fractions (not %).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CasaMeasures {
    /// Curvilinear velocity (µm/s).
    pub vcl_um_s: f64,
    /// Straight-line velocity (µm/s).
    pub vsl_um_s: f64,
    /// Average-path velocity (µm/s).
    pub vap_um_s: f64,
    /// Linearity VSL/VCL (NaN/null if VCL = 0).
    #[serde(deserialize_with = "nan_if_null")]
    pub lin: f64,
    /// Straightness VSL/VAP (NaN/null if VAP = 0).
    #[serde(deserialize_with = "nan_if_null")]
    pub str: f64,
    /// Wobble VAP/VCL (NaN/null if VCL = 0).
    #[serde(deserialize_with = "nan_if_null")]
    pub wob: f64,
    /// Mean amplitude of lateral head displacement (µm; per [`AlhConvention`]).
    pub alh_mean_um: f64,
    /// Maximum amplitude of lateral head displacement (µm; per [`AlhConvention`]).
    pub alh_max_um: f64,
    /// Beat-cross frequency: crossings of the average path per second (Hz).
    pub bcf_hz: f64,
    /// Mean absolute turning angle (degrees; NaN/null with fewer than two non-zero steps).
    #[serde(deserialize_with = "nan_if_null")]
    pub mad_deg: f64,
    /// Frame rate of the measured track (Hz): the option for [`TimeBase::FrameCount`], else
    /// the mean rate (n − 1)/T of the time stamps.
    pub frame_rate_hz: f64,
    /// WHO 2021 grade from VSL.
    pub grade: WhoGrade,
}

/// Why a track has no CASA measures.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, thiserror::Error)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum Unmeasurable {
    /// Fewer points than the average path and a turning angle need.
    #[error("too short: {points} points, need at least {needed} (smoothing window + 1, and ≥ 3)")]
    TooFewPoints {
        /// Points in the track.
        points: usize,
        /// Points needed.
        needed: usize,
    },
}

/// The CASA result of one track: measures, or the reason there are none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum CasaOutcome {
    /// The track was long enough.
    Measured(CasaMeasures),
    /// It was not.
    Unmeasurable(Unmeasurable),
}

impl CasaOutcome {
    /// The measures, if any.
    pub fn measured(&self) -> Option<&CasaMeasures> {
        match self {
            CasaOutcome::Measured(m) => Some(m),
            CasaOutcome::Unmeasurable(_) => None,
        }
    }
}

/// Which view of a 3D track a CASA instrument would see.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum View {
    /// The x–y projection (a microscope looking along z): the `casa` set.
    Xy,
    /// The full 3D track: the `casa_3d` set.
    ThreeD,
}

/// Project onto the x–y plane (z = 0).
pub fn project_xy(pos_m: &[DVec3]) -> Vec<DVec3> {
    pos_m.iter().map(|p| DVec3::new(p.x, p.y, 0.0)).collect()
}

/// Length of a polyline (m).
pub fn path_length(pos_m: &[DVec3]) -> f64 {
    pos_m.windows(2).map(|w| (w[1] - w[0]).length()).sum()
}

/// The `w`-point moving average a_j = (1/w) Σ_{k=j}^{j+w−1} p_k, j = 0…n−w (empty if n < w).
pub fn average_path(pos_m: &[DVec3], w: usize) -> Vec<DVec3> {
    moving_average(pos_m, w, DVec3::ZERO, |a, b| a + b, |a, s| a * s)
}

fn moving_average<T: Copy>(
    x: &[T],
    w: usize,
    zero: T,
    add: impl Fn(T, T) -> T,
    scale: impl Fn(T, f64) -> T,
) -> Vec<T> {
    if w == 0 || x.len() < w {
        return Vec::new();
    }
    // Direct sums (no running sum) so that round-off does not accumulate along long tracks.
    (0..=x.len() - w)
        .map(|j| {
            scale(
                x[j..j + w].iter().fold(zero, |s, &p| add(s, p)),
                1.0 / w as f64,
            )
        })
        .collect()
}

fn check_track(t_s: &[f64], pos_m: &[DVec3], need_increasing: bool) -> Result<()> {
    if t_s.len() != pos_m.len() {
        return Err(Error::InvalidData {
            line: 0,
            why: format!("{} times but {} positions", t_s.len(), pos_m.len()),
        });
    }
    for (i, (t, p)) in t_s.iter().zip(pos_m).enumerate() {
        if !t.is_finite() || !p.is_finite() {
            return Err(Error::InvalidData {
                line: i + 1,
                why: format!("point {} is not finite (t = {t}, p = {p})", i + 1),
            });
        }
        if need_increasing && i > 0 && *t <= t_s[i - 1] {
            return Err(Error::InvalidData {
                line: i + 1,
                why: format!(
                    "time {t} s of point {} does not follow {} s of the previous point",
                    i + 1,
                    t_s[i - 1]
                ),
            });
        }
    }
    Ok(())
}

/// Sample a continuous (finely integrated) track at a CASA frame rate by linear
/// interpolation: frames at t₀ + k/f, k = 0, 1, … while ≤ t_{n−1}.
pub fn resample(
    t_s: &[f64],
    pos_m: &[DVec3],
    frame_rate_hz: f64,
) -> Result<(Vec<f64>, Vec<DVec3>)> {
    if !(frame_rate_hz.is_finite() && frame_rate_hz > 0.0) {
        return Err(Error::param(
            "casa.frame_rate_hz",
            frame_rate_hz,
            "must be positive",
        ));
    }
    check_track(t_s, pos_m, true)?;
    if t_s.is_empty() {
        return Ok((Vec::new(), Vec::new()));
    }
    let t0 = t_s[0];
    let span = t_s[t_s.len() - 1] - t0;
    let frames_f = (span * frame_rate_hz * (1.0 + 1e-12) + 1e-9).floor() + 1.0;
    crate::limits::CASA_FRAMES.check(
        "casa.frame_rate_hz",
        format!("{frame_rate_hz} over {span} s"),
        frames_f,
    )?;
    let frames = frames_f as usize;
    let mut ts = Vec::with_capacity(frames);
    let mut ps = Vec::with_capacity(frames);
    let mut i = 0;
    for k in 0..frames {
        let t = (t0 + k as f64 / frame_rate_hz).min(t_s[t_s.len() - 1]);
        while i + 2 < t_s.len() && t_s[i + 1] < t {
            i += 1;
        }
        let p = if t_s.len() == 1 {
            pos_m[0]
        } else {
            let (ta, tb) = (t_s[i], t_s[i + 1]);
            let s = ((t - ta) / (tb - ta)).clamp(0.0, 1.0);
            pos_m[i].lerp(pos_m[i + 1], s)
        };
        ts.push(t0 + k as f64 / frame_rate_hz);
        ps.push(p);
    }
    Ok((ts, ps))
}

/// CASA of a continuous track (the swimmer's head-centroid path, SI): sample it at
/// `opts.frame_rate_hz` ([`resample`]), take the `view`, and [`measure`] it.
pub fn measure_continuous(
    t_s: &[f64],
    pos_m: &[DVec3],
    opts: &CasaOptions,
    view: View,
) -> Result<CasaOutcome> {
    opts.validate()?;
    let (ts, mut ps) = resample(t_s, pos_m, opts.frame_rate_hz)?;
    if view == View::Xy {
        ps = project_xy(&ps);
    }
    let mut o = opts.clone();
    o.time_base = TimeBase::FrameCount;
    measure(&ts, &ps, &o)
}

/// Lateral deviation of the curvilinear points from the average path: for the raw points
/// paired with average points (i = ⌊(w−1)/2⌋ … n−1−⌈(w−1)/2⌉), the distance to the nearest
/// point of the average polyline (searched within ±w segments) and the side (−1, 0, +1).
fn lateral_deviation(pos: &[DVec3], avg: &[DVec3], w: usize) -> (Vec<f64>, Vec<i8>) {
    let n = pos.len();
    let m = avg.len();
    let h_lo = (w - 1) / 2;
    let h_hi = w - 1 - h_lo;
    let planar = pos.iter().all(|p| p.z == pos[0].z);
    let mut dist = Vec::with_capacity(m);
    let mut dev = Vec::with_capacity(m);
    let mut dirs = Vec::with_capacity(m);
    for i in h_lo..n - h_hi {
        let c = i - h_lo;
        let lo = c.saturating_sub(w);
        let hi = (c + w).min(m - 2);
        let mut best = (f64::INFINITY, DVec3::ZERO, DVec3::ZERO);
        for s in lo..=hi {
            let (a, b) = (avg[s], avg[s + 1]);
            let d = b - a;
            let l2 = d.length_squared();
            // Feet beyond the ends of the average path fall on its extended end segments
            // (with an even window the paired point sits half a frame outside).
            let (u_lo, u_hi) = (
                if s == 0 { f64::NEG_INFINITY } else { 0.0 },
                if s + 2 == m { f64::INFINITY } else { 1.0 },
            );
            let u = if l2 > 0.0 {
                ((pos[i] - a).dot(d) / l2).clamp(u_lo, u_hi)
            } else {
                0.0
            };
            let e = pos[i] - (a + d * u);
            let el = e.length();
            if el < best.0 {
                best = (el, e, d);
            }
        }
        dist.push(best.0);
        dev.push(best.1);
        dirs.push(best.2);
    }
    // Deviations below 1e-9 of the track's scale (largest deviation or mean step) are
    // round-off: such points lie on the average path and have no side.
    let dmax = dist.iter().cloned().fold(0.0, f64::max);
    let step = path_length(pos) / (n - 1) as f64;
    let tol = 1e-9 * dmax.max(step);
    let side_of = |x: f64| -> i8 {
        if x > tol {
            1
        } else if x < -tol {
            -1
        } else {
            0
        }
    };
    let sides: Vec<i8> = if planar {
        dev.iter()
            .zip(&dirs)
            .zip(&dist)
            .map(|((e, d), &l)| {
                let dl = d.length();
                if dl == 0.0 || l <= tol {
                    0
                } else {
                    side_of(d.cross(*e).z / dl)
                }
            })
            .collect()
    } else {
        let u = principal_direction(&dev);
        dev.iter().map(|e| side_of(e.dot(u))).collect()
    };
    (dist, sides)
}

/// Unit eigenvector of the largest eigenvalue of Σ e eᵀ (power iteration; zero if all e = 0).
fn principal_direction(e: &[DVec3]) -> DVec3 {
    let (mut xx, mut xy, mut xz, mut yy, mut yz, mut zz) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for v in e {
        xx += v.x * v.x;
        xy += v.x * v.y;
        xz += v.x * v.z;
        yy += v.y * v.y;
        yz += v.y * v.z;
        zz += v.z * v.z;
    }
    let mul = |v: DVec3| {
        DVec3::new(
            xx * v.x + xy * v.y + xz * v.z,
            xy * v.x + yy * v.y + yz * v.z,
            xz * v.x + yz * v.y + zz * v.z,
        )
    };
    // Start from the largest deviation so the iteration never starts orthogonal to the answer.
    let mut v = e.iter().cloned().fold(DVec3::ZERO, |a, b| {
        if b.length_squared() > a.length_squared() {
            b
        } else {
            a
        }
    });
    if v.length_squared() == 0.0 {
        return DVec3::ZERO;
    }
    v = v.normalize();
    for _ in 0..200 {
        let nv = mul(v);
        let l = nv.length();
        if l == 0.0 {
            break;
        }
        let nv = nv / l;
        let done = (nv - v).length() < 1e-14;
        v = nv;
        if done {
            break;
        }
    }
    v
}

/// Crossings of the average path and the per-half-beat ALH peaks from the sides and distances.
fn crossings_and_peaks(dist: &[f64], sides: &[i8]) -> (usize, f64) {
    let mut runs: Vec<f64> = Vec::new();
    let mut cur_side = 0i8;
    let mut cur_max = 0.0f64;
    let mut crossings = 0;
    for (&d, &s) in dist.iter().zip(sides) {
        if s != 0 && cur_side != 0 && s != cur_side {
            crossings += 1;
            runs.push(cur_max);
            cur_max = 0.0;
        }
        if s != 0 {
            cur_side = s;
        }
        cur_max = cur_max.max(d);
    }
    runs.push(cur_max);
    // Runs bounded by two crossings are complete half-beats; the first and last are partial.
    let peaks: &[f64] = if runs.len() >= 3 {
        &runs[1..runs.len() - 1]
    } else {
        &runs
    };
    let mean = peaks.iter().sum::<f64>() / peaks.len() as f64;
    (crossings, mean)
}

/// Mean absolute turning angle (degrees) between successive non-zero steps.
fn mean_turning_angle_deg(pos: &[DVec3]) -> f64 {
    let steps: Vec<DVec3> = pos
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| d.length_squared() > 0.0)
        .collect();
    if steps.len() < 2 {
        return f64::NAN;
    }
    let sum: f64 = steps
        .windows(2)
        .map(|s| s[0].cross(s[1]).length().atan2(s[0].dot(s[1])))
        .sum();
    (sum / (steps.len() - 1) as f64).to_degrees()
}

/// The CASA measures of a sampled track (times s, positions m; for a 2D track give z = 0).
///
/// Errors: malformed input (lengths differ, non-finite values, times not increasing with
/// [`TimeBase::Timestamps`]; `line` is the 1-based point number) or invalid options. A track
/// too short to measure is not an error: it gives [`CasaOutcome::Unmeasurable`].
pub fn measure(t_s: &[f64], pos_m: &[DVec3], opts: &CasaOptions) -> Result<CasaOutcome> {
    opts.validate()?;
    check_track(t_s, pos_m, opts.time_base == TimeBase::Timestamps)?;
    let n = pos_m.len();
    let w = opts.smoothing_points;
    if n < opts.min_points() {
        return Ok(CasaOutcome::Unmeasurable(Unmeasurable::TooFewPoints {
            points: n,
            needed: opts.min_points(),
        }));
    }
    crate::limits::CASA_WORK.check(
        "casa.smoothing_points",
        format!("{w} on a track of {n} points"),
        n as f64 * w as f64,
    )?;
    let t: Vec<f64> = match opts.time_base {
        TimeBase::Timestamps => t_s.to_vec(),
        TimeBase::FrameCount => (0..n).map(|i| i as f64 / opts.frame_rate_hz).collect(),
    };
    let elapsed = t[n - 1] - t[0];
    let avg = average_path(pos_m, w);
    let t_avg = moving_average(&t, w, 0.0, |a, b| a + b, |a, s| a * s);
    let m = avg.len();

    let vcl = path_length(pos_m) / elapsed;
    let vsl = (pos_m[n - 1] - pos_m[0]).length() / elapsed;
    let vap_time = match opts.vap_time_base {
        VapTimeBase::AveragePath => t_avg[m - 1] - t_avg[0],
        VapTimeBase::FullTrack => elapsed,
    };
    let vap = path_length(&avg) / vap_time;

    let (dist, sides) = lateral_deviation(pos_m, &avg, w);
    let alh_max = dist.iter().cloned().fold(0.0, f64::max);
    let (crossings, alh_mean) = crossings_and_peaks(&dist, &sides);
    let h_lo = (w - 1) / 2;
    let bcf_span = t[h_lo + m - 1] - t[h_lo];
    let bcf = crossings as f64 / bcf_span;
    let alh_factor = match opts.alh {
        AlhConvention::Amplitude => 1.0,
        AlhConvention::PeakToPeak => 2.0,
    };
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { f64::NAN };
    let um = crate::units::to_um;
    let frame_rate_hz = match opts.time_base {
        TimeBase::FrameCount => opts.frame_rate_hz,
        TimeBase::Timestamps => (n - 1) as f64 / elapsed,
    };
    let measures = CasaMeasures {
        vcl_um_s: um(vcl),
        vsl_um_s: um(vsl),
        vap_um_s: um(vap),
        lin: ratio(vsl, vcl),
        str: ratio(vsl, vap),
        wob: ratio(vap, vcl),
        alh_mean_um: um(alh_mean) * alh_factor,
        alh_max_um: um(alh_max) * alh_factor,
        bcf_hz: bcf,
        mad_deg: mean_turning_angle_deg(pos_m),
        frame_rate_hz,
        grade: WhoGrade::from_speeds(um(vsl), um(vcl), opts.immotile_vcl_um_s),
    };
    // Overflowing coordinates or time steps below round-off give infinite or undefined
    // speeds: an error, never a grade (the ratios alone may be undefined, 0/0, for a track
    // that does not move).
    for (name, v) in [
        ("VCL", measures.vcl_um_s),
        ("VSL", measures.vsl_um_s),
        ("VAP", measures.vap_um_s),
        ("ALH", measures.alh_max_um),
        ("ALH mean", measures.alh_mean_um),
        ("BCF", measures.bcf_hz),
        ("frame rate", measures.frame_rate_hz),
    ] {
        if !v.is_finite() {
            return Err(Error::Numerical {
                method: "CASA".into(),
                why: format!(
                    "{name} is {v}: the track's coordinates or time steps are beyond double \
                     precision (elapsed {elapsed:e} s, path length {:e} m)",
                    path_length(pos_m)
                ),
            });
        }
    }
    Ok(CasaOutcome::Measured(measures))
}
