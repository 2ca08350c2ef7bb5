//! Physical plausibility of a finished run or beat: warnings, never silent nonsense.
//!
//! Every input that passes validation still only *probably* gives a physical answer: an absurd
//! dynein force, a waveform far from what the cell can carry, or a numerical method pushed
//! outside its range can swim a cell at metres per second or beat it at thirty times the
//! configured frequency, and nothing in the mechanics forbids it. Such a run is not an error
//! (its numbers are what the model says) but it must never pass unremarked: these functions
//! return the warnings that the command line prints on stderr and writes into `summary.json`
//! / `beat.json`.
//!
//! The checks, with why each bound:
//! * every number finite (a NaN or ±∞ measure is a numerical failure upstream);
//! * forward speed and the largest instantaneous speed at most [`MAX_SPEED_M_S`] = 1 mm/s:
//!   the fastest mammalian sperm swim ≈ 0.3 mm/s, human ones 0.02–0.1 mm/s;
//! * the beat frequency measured from the shape (FFT of mid-flagellum curvature,
//!   [`crate::beat::beat_measures`]) within [`FREQUENCY_TOLERANCE`] = 10 % of the configured
//!   frequency: a larger mismatch means the shape is not the beat that was asked for (aliasing
//!   from too few steps, a wave that folds the flagellum, a waveform with its period wrong).

use super::{SwimMeasures, Trajectory};
use crate::beat::BeatMeasures;

/// Largest plausible swimming speed (m/s): 1 mm/s.
pub const MAX_SPEED_M_S: f64 = 1e-3;

/// Largest accepted relative difference between the measured and configured beat frequency.
pub const FREQUENCY_TOLERANCE: f64 = 0.10;

fn non_finite(names: &[(&str, f64)]) -> Vec<String> {
    let bad: Vec<String> = names
        .iter()
        .filter(|(_, v)| !v.is_finite())
        .map(|(n, v)| format!("{n} = {v}"))
        .collect();
    if bad.is_empty() {
        Vec::new()
    } else {
        vec![format!(
            "non-finite result: {} (a numerical failure; do not use these numbers)",
            bad.join(", ")
        )]
    }
}

fn frequency_warning(measured_hz: f64, configured_hz: Option<f64>) -> Option<String> {
    let f0 = configured_hz.filter(|f| f.is_finite() && *f > 0.0)?;
    if !measured_hz.is_finite() {
        return None; // reported as non-finite
    }
    let rel = (measured_hz - f0).abs() / f0;
    (rel > FREQUENCY_TOLERANCE).then(|| {
        format!(
            "the beat frequency measured from the shape is {measured_hz:.3} Hz, {:.0} % off the \
             configured {f0} Hz (more than {:.0} %): the flagellum is not beating as configured",
            100.0 * rel,
            100.0 * FREQUENCY_TOLERANCE
        )
    })
}

/// Largest angle (degrees) between consecutive segments of a sampled centreline before the
/// shape is called unresolved by its nodes.
pub const MAX_SEGMENT_TURN_DEG: f64 = 60.0;

/// Warnings about sampled shapes: a centreline that turns by more than
/// [`MAX_SEGMENT_TURN_DEG`] between consecutive segments anywhere in the period is not resolved
/// by its nodes (a curvature or amplitude far beyond a flagellum's), and everything computed
/// from it — forces, measures — is an artefact of the discretisation.
pub fn check_samples(samples: &crate::beat::WaveformSamples) -> Vec<String> {
    let mut worst = 0.0f64;
    let mut when = 0.0;
    for (t, r) in samples.t.iter().zip(&samples.r) {
        for w in r.windows(3) {
            let (a, b) = (w[1] - w[0], w[2] - w[1]);
            let angle = a.angle_between(b).to_degrees();
            if angle.is_nan() || angle > worst {
                worst = if angle.is_nan() { f64::INFINITY } else { angle };
                when = *t;
            }
        }
    }
    if worst > MAX_SEGMENT_TURN_DEG {
        vec![format!(
            "the centreline turns by {worst:.0}° between two segments (t = {when:.4e} s), more \
             than {MAX_SEGMENT_TURN_DEG}°: the shape is not resolved by its {} nodes and the \
             results are discretisation artefacts (curvature or amplitude far beyond a flagellum's)",
            samples.s.len()
        )]
    } else {
        Vec::new()
    }
}

/// Warnings about one period of a beat (`spermsim beat`): non-finite measures, a measured
/// frequency off `configured_hz` by more than [`FREQUENCY_TOLERANCE`].
pub fn check_beat(m: &BeatMeasures, configured_hz: Option<f64>) -> Vec<String> {
    let mut w = non_finite(&[
        ("beat_frequency_hz", m.beat_frequency_hz),
        ("max_amplitude_um", m.max_amplitude_um),
        ("flagellar_wavelength_um", m.flagellar_wavelength_um),
    ]);
    w.extend(frequency_warning(m.beat_frequency_hz, configured_hz));
    w
}

/// Warnings about a finished run: non-finite poses, velocities or measures, a forward or
/// instantaneous speed above [`MAX_SPEED_M_S`], and the beat checks of [`check_beat`] on the
/// measures' beat frequency against `configured_hz`.
pub fn check_run(traj: &Trajectory, m: &SwimMeasures, configured_hz: Option<f64>) -> Vec<String> {
    let mut w = Vec::new();
    if let Some(k) = traj
        .poses
        .iter()
        .position(|p| !(p.position.is_finite() && p.orientation.is_finite()))
    {
        w.push(format!(
            "non-finite pose at t = {} s (step {k}): a numerical failure; do not use this run",
            traj.t.get(k).copied().unwrap_or(f64::NAN)
        ));
    }
    // Measures that are legitimately undefined for some runs (v/r of a run on the axis, the
    // efficiency of a cell that spends no power) are NaN by definition and not checked.
    w.extend(non_finite(&[
        ("distance_um", m.distance_um),
        ("linear_velocity_um_s", m.linear_velocity_um_s),
        ("max_amplitude_um", m.max_amplitude_um),
        (
            "max_amplitude_swimming_frame_um",
            m.max_amplitude_swimming_frame_um,
        ),
        ("side_to_side_um", m.side_to_side_um),
        ("beat_frequency_hz", m.beat_frequency_hz),
        ("head_rotation_frequency_hz", m.head_rotation_frequency_hz),
        ("mean_angular_speed_rad_s", m.mean_angular_speed_rad_s),
        ("flagellar_wavelength_um", m.flagellar_wavelength_um),
        ("kinetic_energy_j", m.kinetic_energy_j),
        ("dissipated_power_w", m.dissipated_power_w),
    ]));
    let v = m.linear_velocity_um_s * 1e-6;
    if v.abs() > MAX_SPEED_M_S {
        w.push(format!(
            "the cell progresses at {:.4e} µm/s, faster than {} µm/s (no sperm swims faster \
             than ≈ 300 µm/s): check the beat's force and frequency",
            m.linear_velocity_um_s,
            MAX_SPEED_M_S * 1e6
        ));
    } else {
        let peak = traj
            .period_table
            .iter()
            .map(|i| i.velocity.length())
            .fold(0.0, f64::max);
        if peak > MAX_SPEED_M_S {
            w.push(format!(
                "the head reaches {:.4e} µm/s within a beat, faster than {} µm/s: check the \
                 beat's force and frequency",
                peak * 1e6,
                MAX_SPEED_M_S * 1e6
            ));
        }
    }
    w.extend(frequency_warning(m.beat_frequency_hz, configured_hz));
    w
}

/// Loud warnings about a run near walls ([`crate::swim::bounded`]): a non-finite pose or
/// velocity, a speed above [`MAX_SPEED_M_S`].
pub fn check_bounded_run(run: &crate::swim::bounded::BoundedRun) -> Vec<String> {
    let mut w = Vec::new();
    if let Some(k) =
        run.poses.iter().zip(&run.velocity).position(|(p, v)| {
            !(p.position.is_finite() && p.orientation.is_finite() && v.is_finite())
        })
    {
        w.push(format!(
            "non-finite pose or velocity at t = {} s (sample {k}): a numerical failure; do not \
             use this run",
            run.t[k]
        ));
    }
    let vmax = run.velocity.iter().map(|v| v.length()).fold(0.0, f64::max);
    if vmax > MAX_SPEED_M_S {
        w.push(format!(
            "the head moves at up to {:.0} µm/s, above {:.0} µm/s: check the beat and the \
             discretisation",
            vmax * 1e6,
            MAX_SPEED_M_S * 1e6
        ));
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn beat_warnings() {
        let ok = BeatMeasures {
            beat_frequency_hz: 20.5,
            max_amplitude_um: 7.0,
            flagellar_wavelength_um: 50.0,
        };
        assert!(check_beat(&ok, Some(20.0)).is_empty());
        assert!(check_beat(&ok, None).is_empty());
        let fast = BeatMeasures {
            beat_frequency_hz: 600.0,
            ..ok
        };
        let w = check_beat(&fast, Some(20.0));
        assert_eq!(w.len(), 1);
        assert!(w[0].contains("2900 % off the configured 20 Hz"), "{w:?}");
        // 10 % exactly passes, 10.5 % does not.
        let edge = BeatMeasures {
            beat_frequency_hz: 22.0,
            ..ok
        };
        assert!(check_beat(&edge, Some(20.0)).is_empty());
        let over = BeatMeasures {
            beat_frequency_hz: 22.1,
            ..ok
        };
        assert_eq!(check_beat(&over, Some(20.0)).len(), 1);
        let nan = BeatMeasures {
            max_amplitude_um: f64::NAN,
            ..ok
        };
        let w = check_beat(&nan, Some(20.0));
        assert!(w[0].contains("max_amplitude_um = NaN"), "{w:?}");
    }
}
