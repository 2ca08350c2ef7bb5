//! The elastohydrodynamic beat as a `BeatModel` (`[beat] model = "elastohydrodynamic"`): config,
//! frame conventions, emergent period, and the prescribed-shape swimmer driven by the emergent
//! shape against the rod's own free-swimming speed.

use glam::DVec3;
use spermsim::beat::{beat_measures, flagellum_base, sample_period, BeatModel};
use spermsim::hydro::{head_resistance, Rft, RftCoefficients, StokesletParams};
use spermsim::mechanics::config::initial_perturbation;
use spermsim::mechanics::{limit_cycle, Control, ElastohydrodynamicParams, EmergentBeat};
use spermsim::morphology::preset;
use spermsim::scenario::{
    build_model, build_model_with, elastohydrodynamic_default, BeatConfig, BeatContext,
};
use spermsim::swim::{Mode, RunParams, Swimmer};
use spermsim::units::SALINE_VISCOSITY_PA_S;

#[test]
fn config_parses_validates_and_names_fields() {
    let c: BeatConfig = toml::from_str(
        "model = \"elastohydrodynamic\"\ncontrol = \"prescribed\"\nfrequency_hz = 12.0\n",
    )
    .unwrap();
    match &c {
        BeatConfig::Elastohydrodynamic(p) => {
            assert_eq!(p.control, Control::Prescribed);
            assert_eq!(p.frequency_hz, Some(12.0));
            assert_eq!(p.segments, 100);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(
        elastohydrodynamic_default(),
        BeatConfig::Elastohydrodynamic(ElastohydrodynamicParams::default())
    );
    let e = toml::from_str::<BeatConfig>("model = \"elastohydrodynamic\"\nthreshhold = 1.0\n")
        .unwrap_err();
    assert!(e.to_string().contains("threshhold"), "{e}");
    let e = toml::from_str::<BeatConfig>("model = \"elastohydrodynamic\"\ncontrol = \"sliding\"\n")
        .unwrap_err();
    assert!(e.to_string().contains("sliding"), "{e}");
    let cell = preset("A").unwrap().cell;
    // A key of the other mode, and a bad value: errors name the key.
    for (text, key) in [
        (
            "model = \"elastohydrodynamic\"\nfrequency_hz = 20.0\n",
            "beat.frequency_hz",
        ),
        (
            "model = \"elastohydrodynamic\"\ntime_constant_ms = -1.0\n",
            "beat.time_constant_ms",
        ),
        (
            "model = \"elastohydrodynamic\"\ncontrol = \"prescribed\"\nthreshold_per_um = 0.1\n",
            "beat.threshold_per_um",
        ),
        (
            "model = \"elastohydrodynamic\"\nsegments = 3\n",
            "beat.segments",
        ),
        (
            "model = \"elastohydrodynamic\"\nsettle_s = 0.0\n",
            "beat.settle_s",
        ),
    ] {
        let c: BeatConfig = toml::from_str(text).unwrap();
        let e = build_model(&cell, &c).err().unwrap();
        println!("{e}");
        assert!(e.to_string().contains(key), "{text}: {e}");
    }
}

/// Curvature control (defaults), preset A in saline: the emergent beat follows the frame
/// conventions of every beat, its period is the emergent one, and the RFT swimmer driven by it
/// swims within 2 % of the rod's own speed.
#[test]
fn emergent_beat_is_a_periodic_beat_model_and_swims_like_the_rod() {
    let cell = preset("A").unwrap().cell;
    let mu = SALINE_VISCOSITY_PA_S;
    let head = head_resistance(&cell.head, &StokesletParams::default(), mu)
        .unwrap()
        .resistance;
    let ctx = BeatContext {
        viscosity_pa_s: mu,
        head_resistance: Some(head),
    };
    let params = ElastohydrodynamicParams::default();
    let rod = params.rod(&cell, &ctx).unwrap();
    let (angles, activity) = initial_perturbation(params.segments);
    let cycle = limit_cycle(
        &rod,
        &angles,
        Some(&activity),
        &params.cycle_options().unwrap(),
    )
    .unwrap();
    let base = flagellum_base(&cell).unwrap();
    let beat = EmergentBeat::new(&cycle, base).unwrap();
    assert!(beat.warnings().is_empty(), "{:?}", beat.warnings());
    // Conventions: N + 1 nodes from the base, leaving along −x, arclength = tail length.
    let mut st = beat.new_state();
    beat.evaluate(0.013, &mut st);
    assert_eq!(st.r.len(), params.segments + 1);
    assert!((st.r[0] - base).length() < 1e-15);
    assert!((st.frames[0].z_axis - DVec3::NEG_X).length() < 1e-12);
    assert!((beat.length() / cell.tail_length_m() - 1.0).abs() < 1e-12);
    assert!((st.polygon_length() / cell.tail_length_m() - 1.0).abs() < 1e-12);
    assert!(
        st.r.iter().all(|p| p.z == base.z),
        "planar in the head's x–y plane"
    );
    // Periodic, with ∂tξ consistent with the shape (central difference).
    let t_period = beat.period().unwrap();
    assert!((t_period - cycle.period_s).abs() < 1e-15);
    let mut st2 = beat.new_state();
    beat.evaluate(0.013 + t_period, &mut st2);
    let drift = (0..st.r.len())
        .map(|i| (st.r[i] - st2.r[i]).length())
        .fold(0.0, f64::max);
    assert!(drift < 1e-12, "not periodic: {drift:e}");
    let h = 1e-6 * t_period;
    let (mut a, mut b) = (beat.new_state(), beat.new_state());
    beat.evaluate(0.013 - h, &mut a);
    beat.evaluate(0.013 + h, &mut b);
    let worst = (0..st.r.len())
        .map(|i| ((b.r[i] - a.r[i]) / (2.0 * h) - st.dr_dt[i]).length())
        .fold(0.0, f64::max);
    let scale = st.dr_dt.iter().map(|v| v.length()).fold(0.0, f64::max);
    assert!(worst < 1e-5 * scale, "∂tξ mismatch {worst:e} of {scale:e}");
    // The beat measures see the emergent frequency.
    let m = beat_measures(&sample_period(&beat, 64).unwrap()).unwrap();
    println!(
        "emergent: {:.3} Hz (beat.json {:.3} Hz), head-frame amplitude {:.2} µm \
         (cycle {:.2} µm), λ {:.1} µm, rod speed {:.3} µm/s",
        cycle.frequency_hz(),
        m.beat_frequency_hz,
        m.max_amplitude_um,
        cycle.amplitude_m * 1e6,
        m.flagellar_wavelength_um,
        cycle.speed_m_s * 1e6
    );
    assert!((m.beat_frequency_hz / cycle.frequency_hz() - 1.0).abs() < 1e-3);
    assert!((m.max_amplitude_um / (cycle.amplitude_m * 1e6) - 1.0).abs() < 0.02);
    // Prescribed-shape swimmer, same RFT law and head matrix.
    let rft = Rft::new(RftCoefficients::default(), mu, head).unwrap();
    let sw = Swimmer::new(
        &beat,
        &rft,
        |s| cell.tail_radius_m(s),
        DVec3::ZERO,
        Mode::Free,
    )
    .unwrap();
    let tr = sw
        .run(
            &RunParams {
                duration_s: t_period,
                steps_per_period: 200,
                ..Default::default()
            },
            &mut |_| {},
        )
        .unwrap();
    let v = tr.per_period.position.length() / t_period;
    let err = v / cycle.speed_m_s - 1.0;
    println!(
        "swimmer {:.3} µm/s vs rod {:.3} µm/s: {err:+.2e}",
        v * 1e6,
        cycle.speed_m_s * 1e6
    );
    assert!(err.abs() < 0.02, "{err}");
    // build_model_with gives the same beat.
    let c = elastohydrodynamic_default();
    let built = build_model_with(&cell, &c, &ctx).unwrap();
    assert_eq!(built.name(), "elastohydrodynamic");
    assert!((built.period().unwrap() / t_period - 1.0).abs() < 1e-12);
}
