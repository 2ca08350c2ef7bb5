//! Long-term prediction benchmarks: `cargo bench -p spermsim --bench predict`.
//!
//! The direct 15-minute check (docs/prediction.md) integrates 15 minutes re-solving the mobility problem at
//! every RK4 stage; its cost per period, times 18 000 periods (15 min at 20 Hz), is the projected
//! cost per cell. Populations compose tabulated per-period displacements instead.

use glam::{DQuat, DVec3};
use spermsim::beat::SwitchPointParams;
use spermsim::hydro::{exact_ellipsoid, Rft, RftCoefficients};
use spermsim::morphology::preset;
use spermsim::predict::{
    direct_simulation, simulate_population, DirectOptions, NoiseModel, PolyFit, PopulationParams,
    WaveformGrid,
};
use spermsim::scenario::{build_model, BeatConfig};
use spermsim::swim::{Mode, Pose, RunParams, Swimmer};

fn main() {
    divan::main();
}

fn rft() -> Rft {
    let head = exact_ellipsoid(DVec3::new(2.1e-6, 1.425e-6, 0.75e-6), 1.02e-3).unwrap();
    Rft::new(RftCoefficients::default(), 1.02e-3, head).unwrap()
}

/// Direct RK4 of preset A (default switch-point beat, RFT), 64 steps per period, over
/// `periods` beat periods (129 or 1281 mobility solves).
#[divan::bench(args = [1, 10], sample_count = 10)]
fn direct_preset_a_rft(bencher: divan::Bencher, periods: usize) {
    let cell = preset("A").unwrap().cell;
    let beat = build_model(&cell, &BeatConfig::default()).unwrap();
    let hydro = rft();
    let sw = Swimmer::new(
        beat.as_ref(),
        &hydro,
        |s| cell.tail_radius_m(s),
        DVec3::ZERO,
        Mode::Free,
    )
    .unwrap();
    let duration = periods as f64 * beat.period().unwrap();
    let opts = DirectOptions::default();
    bencher.bench_local(|| {
        direct_simulation(&sw, &Pose::IDENTITY, duration, &opts, &mut |_| {}).unwrap()
    });
}

/// 100 cells × 15 min (18 000 periods each) with the default noise, on a 3 × 3 waveform grid
/// of preset A (amplitude factor a scales the dynein force, asymmetry offset b is added to the
/// reverse/principal ratio), both threads.
#[divan::bench(sample_count = 3)]
fn population_100_cells_15_min(bencher: divan::Bencher) {
    let cell = preset("A").unwrap().cell;
    let hydro = rft();
    let per = |a: f64, b: f64| -> spermsim::Result<(Pose, f64)> {
        let d = SwitchPointParams::default();
        let cfg = BeatConfig::SwitchPoint(SwitchPointParams {
            force_per_doublet_pn: d.force_per_doublet_pn * a,
            reverse_to_principal: d.reverse_to_principal + b,
            ..d
        });
        let beat = build_model(&cell, &cfg)?;
        let sw = Swimmer::new(
            beat.as_ref(),
            &hydro,
            |s| cell.tail_radius_m(s),
            DVec3::ZERO,
            Mode::Free,
        )?;
        let period = beat.period().unwrap();
        let tr = sw.run(
            &RunParams {
                duration_s: period,
                steps_per_period: 100,
                initial_orientation: DQuat::IDENTITY,
            },
            &mut |_| {},
        )?;
        Ok((tr.per_period, period))
    };
    let grid = WaveformGrid::tabulate(&[0.8, 1.0, 1.2], &[-0.1, 0.0, 0.1], &per).unwrap();
    let params = PopulationParams {
        cells: 100,
        seed: 1,
        model_index: 0,
        duration_s: 900.0,
        sample_interval_s: 1.0,
        noise: NoiseModel::default(),
        start: Pose::IDENTITY,
    };
    bencher.bench(|| simulate_population(&grid, &params).unwrap());
}

/// The paper's cubic fit of a 17 s path sampled at 100 samples per 20 Hz period (34 001).
#[divan::bench(sample_count = 20)]
fn polyfit_17s_34001_samples_degree_3(bencher: divan::Bencher) {
    let n = 34_001;
    let t: Vec<f64> = (0..n).map(|i| 17.0 * i as f64 / (n - 1) as f64).collect();
    let x: Vec<DVec3> = t
        .iter()
        .map(|&t| {
            DVec3::new(
                31e-6 * t,
                2e-6 * (40.0 * t).sin(),
                2e-6 * (40.0 * t).cos() + 1e-8 * t * t,
            )
        })
        .collect();
    bencher.bench(|| PolyFit::fit(&t, &x, 3).unwrap());
}
