//! The 3D emergent beat: `cargo bench -p spermsim --bench mechanics_beat_3d`.
//!
//! Building it (settling the 3D rod and sampling one period) is a one-off per cell and fluid;
//! evaluating it is what the swimmer does 2 × steps_per_period times per period.

use divan::Bencher;
use spermsim::beat::{flagellum_base, BeatModel};
use spermsim::hydro::{head_resistance, StokesletParams};
use spermsim::mechanics::config::initial_perturbation_3d;
use spermsim::mechanics::{
    limit_cycle_3d, Control, ElastohydrodynamicParams, EmergentBeat3d, RodKind,
};
use spermsim::morphology::preset;
use spermsim::scenario::BeatContext;

fn main() {
    divan::main();
}

/// Preset A in saline, prescribed switch (15 Hz), bending plane twisting 0.1 rad/µm and
/// rotating at f/2 (common period two beats); the head 6×6 computed once, outside the timing.
fn setup(segments: usize) -> (ElastohydrodynamicParams, BeatContext) {
    let cell = preset("A").unwrap().cell;
    let mu = 1.02e-3;
    let head = head_resistance(&cell.head, &StokesletParams::default(), mu)
        .unwrap()
        .resistance;
    let p = ElastohydrodynamicParams {
        control: Control::Prescribed,
        rod: RodKind::ThreeD,
        segments,
        plane_twist_rad_per_um: Some(0.1),
        plane_rotation_hz: Some(7.5),
        ..Default::default()
    };
    let ctx = BeatContext {
        viscosity_pa_s: mu,
        head_resistance: Some(head),
    };
    (p, ctx)
}

/// Settle 0.5 s (rounded up to whole common periods) + sample one common period (128
/// snapshots).
#[divan::bench(args = [50, 100], sample_count = 3, sample_size = 1)]
fn build_limit_cycle_3d(bencher: Bencher, n: usize) {
    let (p, ctx) = setup(n);
    let cell = preset("A").unwrap().cell;
    let rod = p.rod_3d(&cell, &ctx).unwrap();
    let opts = p.cycle_options().unwrap();
    bencher.bench_local(|| {
        limit_cycle_3d(&rod, &initial_perturbation_3d(n), &opts)
            .unwrap()
            .speed_m_s
    });
}

/// One evaluation of the exposed shape, frames and ∂tξ.
#[divan::bench(args = [50, 100])]
fn evaluate_emergent_beat_3d(bencher: Bencher, n: usize) {
    let (p, ctx) = setup(n);
    let cell = preset("A").unwrap().cell;
    let rod = p.rod_3d(&cell, &ctx).unwrap();
    let cycle = limit_cycle_3d(
        &rod,
        &initial_perturbation_3d(n),
        &p.cycle_options().unwrap(),
    )
    .unwrap();
    let beat = EmergentBeat3d::new(&cycle, flagellum_base(&cell).unwrap()).unwrap();
    let mut st = beat.new_state();
    let mut t = 0.0;
    bencher.bench_local(|| {
        t += 1e-4;
        beat.evaluate(divan::black_box(t), &mut st);
        st.r[n].x
    });
}
