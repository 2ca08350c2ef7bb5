//! Swimming benchmarks: `cargo bench -p spermsim --bench swim`.
//!
//! Target: 17 s of free swimming of preset A at N = 100 with RFT in ≤ 0.5 s on one core
//! (release). The head's resistance matrix is a one-off per cell and is benchmarked apart.
//!
//! `run_17s_400_steps_*`: the run *and* its measures (beat measures, swimming-frame
//! amplitude) at 400 steps per period for the switch-point beat and for a measured waveform
//! of the same beat (100 snapshots of 101 nodes): a periodic beat is evaluated once per phase,
//! so the measured waveform must be within 2× of the switch-point run.

use glam::DVec3;
use spermsim::beat::{beat_measures, sample_period, BeatModel, MeasuredWaveform, WaveformRow};
use spermsim::hydro::{exact_ellipsoid, head_resistance, Rft, RftCoefficients, StokesletParams};
use spermsim::morphology::preset;
use spermsim::scenario::{build_model, BeatConfig};
use spermsim::swim::{
    swim_measures, swimming_frame_amplitude_m, MeasureInputs, Mode, RunParams, Swimmer,
};

fn main() {
    divan::main();
}

/// 17 s of preset A, switch-point beat (N = 100 dynein nodes, 101 centreline nodes), RFT
/// (Gray–Hancock) with the head's regularised-Stokeslet resistance computed beforehand,
/// 100 steps per beat period (25 500 steps).
#[divan::bench(sample_count = 10)]
fn free_swim_17s_preset_a_rft(bencher: divan::Bencher) {
    let cell = preset("A").unwrap().cell;
    let beat = build_model(&cell, &BeatConfig::default()).unwrap();
    let head = head_resistance(&cell.head, &StokesletParams::default(), 1.02e-3)
        .unwrap()
        .resistance;
    let rft = Rft::new(RftCoefficients::default(), 1.02e-3, head).unwrap();
    let params = RunParams::default();
    bencher.bench(|| {
        let sw = Swimmer::new(
            beat.as_ref(),
            &rft,
            |s| cell.tail_radius_m(s),
            DVec3::ZERO,
            Mode::Free,
        )
        .unwrap();
        sw.run(&params, &mut |_| {}).unwrap()
    });
}

/// One mobility solve (beat evaluation + RFT forces of 7 motions + 6×6 solve).
#[divan::bench]
fn one_mobility_solve_rft(bencher: divan::Bencher) {
    let cell = preset("A").unwrap().cell;
    let beat = build_model(&cell, &BeatConfig::default()).unwrap();
    let head = exact_ellipsoid(DVec3::new(2.1e-6, 1.425e-6, 0.75e-6), 1.02e-3).unwrap();
    let rft = Rft::new(RftCoefficients::default(), 1.02e-3, head).unwrap();
    let sw = Swimmer::new(
        beat.as_ref(),
        &rft,
        |s| cell.tail_radius_m(s),
        DVec3::ZERO,
        Mode::Free,
    )
    .unwrap();
    let mut st = beat.new_state();
    bencher.bench_local(|| sw.instant(divan::black_box(0.01), &mut st).unwrap());
}

/// The head's 6×6 resistance by regularised Stokeslets (once per cell).
#[divan::bench(sample_count = 5)]
fn head_resistance_stokeslet_preset_a(bencher: divan::Bencher) {
    let cell = preset("A").unwrap().cell;
    bencher.bench(|| head_resistance(&cell.head, &StokesletParams::default(), 1.02e-3).unwrap());
}

/// The switch-point beat of preset A sampled at 100 snapshots as a measured waveform.
fn measured_preset_a() -> MeasuredWaveform {
    let cell = preset("A").unwrap().cell;
    let beat = build_model(&cell, &BeatConfig::default()).unwrap();
    let samples = sample_period(beat.as_ref(), 100).unwrap();
    let mut rows = Vec::new();
    for (t, r) in samples.t.iter().zip(&samples.r) {
        for (s, p) in samples.s.iter().zip(r) {
            rows.push(WaveformRow {
                line: rows.len() + 2,
                t_s: *t,
                s_um: s * 1e6,
                x_um: p.x * 1e6,
                y_um: p.y * 1e6,
                z_um: p.z * 1e6,
            });
        }
    }
    MeasuredWaveform::from_rows(&rows, samples.period).unwrap()
}

/// 17 s at 400 steps per period with the measures a `spermsim run` computes.
fn run_with_measures(beat: &dyn BeatModel, rft: &Rft) -> f64 {
    let cell = preset("A").unwrap().cell;
    let sw = Swimmer::new(
        beat,
        rft,
        |s| cell.tail_radius_m(s),
        DVec3::ZERO,
        Mode::Free,
    )
    .unwrap();
    let params = RunParams {
        steps_per_period: 400,
        ..RunParams::default()
    };
    let traj = sw.run(&params, &mut |_| {}).unwrap();
    let bm = beat_measures(&sample_period(beat, 128).unwrap()).unwrap();
    let m = swim_measures(
        &traj,
        &MeasureInputs {
            beat: bm,
            mass_kg: 2.3e-14,
            swimming_frame_amplitude_m: swimming_frame_amplitude_m(&sw, &traj),
        },
    );
    m.linear_velocity_um_s
}

fn exact_rft() -> Rft {
    let head = exact_ellipsoid(DVec3::new(2.1e-6, 1.425e-6, 0.75e-6), 1.02e-3).unwrap();
    Rft::new(RftCoefficients::default(), 1.02e-3, head).unwrap()
}

/// 17 s of preset A, switch-point beat, 400 steps per period, with the run's measures.
#[divan::bench(sample_count = 5)]
fn run_17s_400_steps_switch_point(bencher: divan::Bencher) {
    let cell = preset("A").unwrap().cell;
    let beat = build_model(&cell, &BeatConfig::default()).unwrap();
    let rft = exact_rft();
    bencher.bench(|| run_with_measures(beat.as_ref(), &rft));
}

/// The same beat as a measured waveform (100 snapshots × 101 nodes), same run and measures.
#[divan::bench(sample_count = 5)]
fn run_17s_400_steps_measured_waveform(bencher: divan::Bencher) {
    let beat = measured_preset_a();
    let rft = exact_rft();
    bencher.bench(|| run_with_measures(&beat, &rft));
}
