//! The 3D emergent beat (`[beat] model = "elastohydrodynamic"`, `rod = "3d"`): the planar limit
//! against the planar emergent beat, periodicity and ∂tξ, the prescribed-shape swimmer against
//! the 3D rod's own swimming, the rolling (non-planar) beat, and the config rejections
//! (docs/mechanics.md, "The 3D emergent beat", lists the measured numbers).

use glam::DVec3;
use spermsim::beat::{flagellum_base, BeatModel, BeatState};
use spermsim::hydro::{head_resistance, Resistance, Rft, RftCoefficients, StokesletParams};
use spermsim::mechanics::config::{initial_perturbation, initial_perturbation_3d};
use spermsim::mechanics::{
    limit_cycle, limit_cycle_3d, ElastohydrodynamicParams, EmergentBeat, EmergentBeat3d, RodKind,
    StepOptions,
};
use spermsim::morphology::preset;
use spermsim::scenario::{build_model, BeatConfig, BeatContext};
use spermsim::swim::{Mode, RunParams, Swimmer};
use spermsim::units::SALINE_VISCOSITY_PA_S;
use spermsim::CellParams;

fn cell_and_ctx() -> (CellParams, BeatContext, Resistance) {
    let cell = preset("A").unwrap().cell;
    let mu = SALINE_VISCOSITY_PA_S;
    let head = head_resistance(&cell.head, &StokesletParams::default(), mu)
        .unwrap()
        .resistance;
    let m = head.matrix;
    let d = (0..6).map(|i| m[i][i]).collect::<Vec<_>>();
    let inplane = [0usize, 1, 5];
    let mut worst: f64 = 0.0;
    for i in 0..6 {
        for j in 0..6 {
            if inplane.contains(&i) != inplane.contains(&j) {
                worst = worst.max(m[i][j].abs() / (d[i] * d[j]).sqrt());
            }
        }
    }
    println!("head 6×6: largest in-plane/out-of-plane coupling {worst:.2e} (of sqrt(R_ii R_jj))");
    let ctx = BeatContext {
        viscosity_pa_s: mu,
        head_resistance: Some(head),
    };
    (cell, ctx, head)
}

/// The head matrix with its couplings between in-plane (U_x, U_y, Ω_z) and out-of-plane
/// (U_z, Ω_x, Ω_y) motion zeroed: the head mirror-symmetric in its x–y plane.
fn mirror_symmetric(mut r: Resistance) -> Resistance {
    let inplane = [0usize, 1, 5];
    for i in 0..6 {
        for j in 0..6 {
            if inplane.contains(&i) != inplane.contains(&j) {
                r.matrix[i][j] = 0.0;
            }
        }
    }
    r
}

fn params(toml_text: &str) -> ElastohydrodynamicParams {
    match toml::from_str::<BeatConfig>(toml_text).unwrap() {
        BeatConfig::Elastohydrodynamic(p) => p,
        other => panic!("{other:?}"),
    }
}

fn shape(beat: &dyn BeatModel, t: f64) -> BeatState {
    let mut st = beat.new_state();
    beat.evaluate(t, &mut st);
    st
}

fn max_diff(a: &[DVec3], b: &[DVec3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (*p - *q).length())
        .fold(0.0, f64::max)
}

/// Shape at t and t + T agree; ∂tξ against a central difference of the shape.
fn check_periodic_and_derivative(beat: &dyn BeatModel, label: &str) -> (f64, f64) {
    let period = beat.period().unwrap();
    let mut worst_drift: f64 = 0.0;
    let mut worst_rel: f64 = 0.0;
    for frac in [0.013, 0.37, 0.81] {
        let t = frac * period;
        let a = shape(beat, t);
        let b = shape(beat, t + period);
        worst_drift = worst_drift.max(max_diff(&a.r, &b.r) / beat.length());
        let h = 1e-6 * period;
        let (m, p) = (shape(beat, t - h), shape(beat, t + h));
        let fd: Vec<DVec3> = (0..a.r.len())
            .map(|i| (p.r[i] - m.r[i]) / (2.0 * h))
            .collect();
        let scale = a.dr_dt.iter().map(|v| v.length()).fold(0.0, f64::max);
        worst_rel = worst_rel.max(max_diff(&fd, &a.dr_dt) / scale);
        // Inextensible and conventional at every t.
        assert!((a.polygon_length() / beat.length() - 1.0).abs() < 1e-12);
        assert!((a.frames[0].z_axis - DVec3::NEG_X).length() < 1e-12);
        let n = a.r.len() - 1;
        let seg = |i: usize| (a.r[i + 1] - a.r[i]).normalize();
        for i in 1..n {
            // d₃ of an interior node frame is half-way between the adjacent segments.
            let f = a.frames[i];
            let (d0, d1) = (f.z_axis.dot(seg(i - 1)), f.z_axis.dot(seg(i)));
            assert!((d0 - d1).abs() < 1e-12 && d0 > 0.0, "{label}: frame {i}");
            assert!(
                (f.transpose() * f - glam::DMat3::IDENTITY).abs_diff_eq(glam::DMat3::ZERO, 1e-12)
            );
            assert!((f.determinant() - 1.0).abs() < 1e-12);
        }
        assert!(
            (a.frames[n].z_axis - seg(n - 1)).length() < 1e-12,
            "{label}: tip frame"
        );
    }
    println!("{label}: periodicity {worst_drift:.1e} L, ∂tξ vs central difference {worst_rel:.1e}");
    assert!(
        worst_drift < 1e-12,
        "{label}: not periodic ({worst_drift:e} L)"
    );
    assert!(worst_rel < 1e-4, "{label}: ∂tξ mismatch {worst_rel:e}");
    (worst_drift, worst_rel)
}

/// `rod = "3d"` with a bending plane that neither twists nor rolls reproduces the planar
/// emergent beat of the same prescribed switch: same frequency, same nodes, no z.
#[test]
fn planar_limit_reproduces_the_planar_emergent_beat() {
    let (cell, ctx, head) = cell_and_ctx();
    let ctx_sym = BeatContext {
        head_resistance: Some(mirror_symmetric(head)),
        ..ctx
    };
    let common = "model = \"elastohydrodynamic\"\ncontrol = \"prescribed\"\nfrequency_hz = 15.0\n\
                  segments = 50\nsettle_s = 0.3\n";
    let planar = params(common);
    let three = params(&format!("{common}rod = \"3d\"\n"));
    assert_eq!(planar.rod, RodKind::Planar);
    assert_eq!(three.rod, RodKind::ThreeD);
    let p = planar.build(&cell, &ctx_sym).unwrap();
    let q = three.build_3d(&cell, &ctx_sym).unwrap();
    let q_raw = three.build_3d(&cell, &ctx).unwrap();
    let z_raw = (0..16)
        .map(|i| shape(&q_raw, i as f64 / 16.0 / 15.0))
        .flat_map(|s| s.r.into_iter().map(|r| r.z.abs()))
        .fold(0.0, f64::max);
    println!(
        "surface head as computed: max |z| {:.2e} L",
        z_raw / p.length()
    );
    assert!(q.warnings().is_empty(), "{:?}", q.warnings());
    assert_eq!(p.period(), q.period(), "frequency exactly");
    assert_eq!(q.period(), Some(1.0 / 15.0));
    let l = p.length();
    assert!((q.length() / l - 1.0).abs() < 1e-12);
    let base = flagellum_base(&cell).unwrap();
    let (mut worst, mut zmax, mut amp): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for i in 0..16 {
        let t = i as f64 / 16.0 / 15.0;
        let (a, b) = (shape(&p, t), shape(&q, t));
        worst = worst.max(max_diff(&a.r, &b.r) / l);
        zmax = b.r.iter().fold(zmax, |m, r| m.max((r.z - base.z).abs()));
        amp = a.r.iter().fold(amp, |m, r| m.max((r.y - base.y).abs()));
    }
    println!(
        "planar limit: max |Δr| {worst:.2e} L, max |z| {:.2e} L, planar lateral extent {:.3} L",
        zmax / l,
        amp / l
    );
    assert!(amp / l > 0.05, "the planar beat must beat ({amp})");
    assert!(worst < 1e-3, "nodes differ by {worst:e} L");
    assert!(zmax / l < 1e-6, "left the plane by {zmax:e} m");
    // The difference is the steppers' error: at 100× tighter tolerances it shrinks ~100×.
    let mut opts = three.cycle_options().unwrap();
    opts.step = StepOptions {
        rtol: 1e-6,
        atol: 1e-7,
        ..opts.step
    };
    let (angles, activity) = initial_perturbation(planar.segments);
    let pc = limit_cycle(
        &planar.rod(&cell, &ctx_sym).unwrap(),
        &angles,
        Some(&activity),
        &opts,
    )
    .unwrap();
    let p2 = EmergentBeat::new(&pc, base).unwrap();
    let qc = limit_cycle_3d(
        &three.rod_3d(&cell, &ctx_sym).unwrap(),
        &initial_perturbation_3d(three.segments),
        &opts,
    )
    .unwrap();
    let q2 = EmergentBeat3d::new(&qc, base).unwrap();
    let tight = (0..16)
        .map(|i| {
            let t = i as f64 / 16.0 / 15.0;
            max_diff(&shape(&p2, t).r, &shape(&q2, t).r) / l
        })
        .fold(0.0, f64::max);
    println!(
        "planar limit at rtol 1e-6: max |Δr| {tight:.2e} L; speeds planar {:.4} µm/s, 3D {:.4} µm/s",
        pc.speed_m_s * 1e6,
        qc.speed_m_s * 1e6
    );
    assert!(
        tight < 2e-5,
        "nodes differ by {tight:e} L at tight tolerances"
    );
    // Measured 3.5e-5 (28.6921 vs 28.6931 µm/s).
    assert!((qc.speed_m_s / pc.speed_m_s - 1.0).abs() < 2e-4);
}

/// A bending plane twisting along s (one turn over the flagellum): the shape leaves the head's
/// plane, the head rolls, and the RFT swimmer driven by the exposed shape swims and rolls like
/// the 3D rod itself.
#[test]
fn twisted_bending_plane_gives_a_rolling_beat_that_swims_like_the_rod() {
    let (cell, ctx, head) = cell_and_ctx();
    let l_um = cell.tail_length_m() * 1e6;
    let p = params(&format!(
        "model = \"elastohydrodynamic\"\ncontrol = \"prescribed\"\nfrequency_hz = 15.0\n\
         segments = 50\nsettle_s = 0.3\nrod = \"3d\"\nplane_twist_rad_per_um = {}\n",
        2.0 * std::f64::consts::PI / l_um
    ));
    let rod = p.rod_3d(&cell, &ctx).unwrap();
    let cycle = limit_cycle_3d(
        &rod,
        &initial_perturbation_3d(p.segments),
        &p.cycle_options().unwrap(),
    )
    .unwrap();
    assert_eq!(cycle.beat_periods, 1);
    assert!(cycle.warnings.is_empty(), "{:?}", cycle.warnings);
    let beat = EmergentBeat3d::new(&cycle, flagellum_base(&cell).unwrap()).unwrap();
    check_periodic_and_derivative(&beat, "twisted plane");
    let l = cell.tail_length_m();
    println!(
        "twisted plane: {:.3} Hz, closure {:.2e} rad, amplitude {:.3} µm, max |z| {:.3} µm \
         ({:.3} L), rod speed {:.3} µm/s, roll {:+.3} rad/s",
        cycle.frequency_hz(),
        cycle.closure_rad,
        cycle.amplitude_m * 1e6,
        cycle.out_of_plane_m * 1e6,
        cycle.out_of_plane_m / l,
        cycle.speed_m_s * 1e6,
        cycle.roll_rate_rad_s
    );
    assert!(cycle.out_of_plane_m / l > 0.02, "non-planar");
    // The shape in the model is the cycle's.
    let st = shape(&beat, 0.0);
    let zb =
        st.r.iter()
            .map(|r| r.z)
            .fold(0.0, |m: f64, z| m.max(z.abs()));
    assert!(zb > 0.0 && zb <= cycle.out_of_plane_m * 1.05);
    // Same RFT law and head matrix as the rod.
    let rft = Rft::new(RftCoefficients::default(), ctx.viscosity_pa_s, head).unwrap();
    let sw = Swimmer::new(
        &beat,
        &rft,
        |s| cell.tail_radius_m(s),
        DVec3::ZERO,
        Mode::Free,
    )
    .unwrap();
    let period = beat.period().unwrap();
    let tr = sw
        .run(
            &RunParams {
                duration_s: period,
                steps_per_period: 200,
                ..Default::default()
            },
            &mut |_| {},
        )
        .unwrap();
    let v = tr.per_period.position.length() / period;
    let roll = tr
        .period_table
        .iter()
        .map(|i| i.angular_velocity.x)
        .sum::<f64>()
        / tr.period_table.len() as f64;
    let (ev, er) = (
        v / cycle.speed_m_s - 1.0,
        roll / cycle.roll_rate_rad_s - 1.0,
    );
    println!(
        "swimmer {:.3} µm/s ({ev:+.2e}), roll {roll:+.3} rad/s ({er:+.2e})",
        v * 1e6
    );
    assert!(cycle.speed_m_s > 5e-6, "the rod must swim");
    assert!(ev.abs() < 0.02, "speed {ev}");
    // A positive twist (q > 0) rolls the head right-handed about +x (from +y towards +z).
    assert!(cycle.roll_rate_rad_s > 0.5, "{}", cycle.roll_rate_rad_s);
    // Measured −6.1e-4 (the speed: +8.4e-3, the swimmer's node drag against the rod's
    // segment drag); the roll bound keeps an 8× margin.
    assert!(er.abs() < 5e-3, "roll {er}");
}

/// A bending plane rotating at f/2 in the head frame: the shape repeats after two beat periods
/// (not one), and that is the exposed period.
#[test]
fn rotating_bending_plane_is_sampled_over_the_common_period() {
    let (cell, ctx, _) = cell_and_ctx();
    let p = params(
        "model = \"elastohydrodynamic\"\ncontrol = \"prescribed\"\nfrequency_hz = 15.0\n\
         segments = 30\nsettle_s = 0.2\nsamples_per_period = 32\nrod = \"3d\"\n\
         plane_rotation_hz = 7.5\n",
    );
    let beat = build_model(&cell, &BeatConfig::Elastohydrodynamic(p.clone()));
    // build_model (saline, head from its surface) and build_3d with the same head agree.
    let beat = beat.unwrap();
    let direct = p.build_3d(&cell, &ctx).unwrap();
    assert!((beat.period().unwrap() - 2.0 / 15.0).abs() < 1e-15);
    assert_eq!(direct.period(), beat.period());
    check_periodic_and_derivative(&direct, "rotating plane");
    let t_half = 1.0 / 15.0;
    let (a, b) = (shape(&direct, 0.01), shape(&direct, 0.01 + t_half));
    let d = max_diff(&a.r, &b.r) / direct.length();
    let zmax = (0..32)
        .map(|i| shape(&direct, i as f64 / 32.0 * 2.0 / 15.0))
        .flat_map(|s| s.r.into_iter().map(|r| r.z.abs()))
        .fold(0.0, f64::max);
    println!(
        "rotating plane: shape after one beat period differs by {d:.3} L; max |z| {:.3} L",
        zmax / direct.length()
    );
    assert!(d > 0.05, "one beat period is not the period here ({d})");
    assert!(zmax / direct.length() > 0.05);
}

#[test]
fn config_rejections_name_the_key() {
    let cell = preset("A").unwrap().cell;
    // Parse errors: unknown keys and values.
    for (text, word) in [
        (
            "rod = \"3d\"\ncontrol = \"prescribed\"\nplane_roll_hz = 1.0\n",
            "plane_roll_hz",
        ),
        ("rod = \"4d\"\n", "4d"),
    ] {
        let e = toml::from_str::<BeatConfig>(&format!("model = \"elastohydrodynamic\"\n{text}"))
            .unwrap_err();
        assert!(e.to_string().contains(word), "{text}: {e}");
    }
    // Build errors (before any run or head computation).
    for (text, key) in [
        ("rod = \"3d\"\n", "beat.rod"),
        ("rod = \"3d\"\ncontrol = \"curvature\"\n", "beat.rod"),
        (
            "control = \"prescribed\"\nplane_twist_rad_per_um = 0.1\n",
            "beat.plane_twist_rad_per_um",
        ),
        ("plane_angle_rad = 0.1\n", "beat.plane_angle_rad"),
        (
            "rod = \"3d\"\ncontrol = \"prescribed\"\nplane_rotation_hz = 4.0\n",
            "beat.plane_rotation_hz",
        ),
        (
            "rod = \"3d\"\ncontrol = \"prescribed\"\nthreshold_per_um = 0.1\n",
            "beat.threshold_per_um",
        ),
        (
            "rod = \"3d\"\ncontrol = \"prescribed\"\nfrequency_hz = -2.0\n",
            "beat.frequency_hz",
        ),
        (
            "rod = \"3d\"\ncontrol = \"prescribed\"\nsegments = 3\n",
            "beat.segments",
        ),
    ] {
        let c: BeatConfig =
            toml::from_str(&format!("model = \"elastohydrodynamic\"\n{text}")).unwrap();
        let e = build_model(&cell, &c).err().unwrap().to_string();
        println!("{e}");
        assert!(e.contains(key), "{text}: {e}");
        assert_eq!(e.lines().count(), 1, "{e}");
    }
    // The default stays planar and serialises as before (no rod or plane keys).
    let d = ElastohydrodynamicParams::default();
    assert_eq!(d.rod, RodKind::Planar);
    let text = toml::to_string(&d).unwrap();
    assert!(!text.contains("rod") && !text.contains("plane"), "{text}");
    assert_eq!(
        params("model = \"elastohydrodynamic\"\nrod = \"planar\"\n"),
        d
    );
    // A 3D table round-trips through serialisation (the study writes its config).
    let p3 = params(
        "model = \"elastohydrodynamic\"\ncontrol = \"prescribed\"\nrod = \"3d\"\n\
         plane_twist_rad_per_um = 0.1\nplane_rotation_hz = 7.5\n",
    );
    let c3 = BeatConfig::Elastohydrodynamic(p3.clone());
    let text = toml::to_string(&c3).unwrap();
    assert!(text.contains("rod = \"3d\""), "{text}");
    assert_eq!(toml::from_str::<BeatConfig>(&text).unwrap(), c3);
    let plane = p3.plane().unwrap();
    assert_eq!(plane.twist_rad_per_m, 0.1e6);
    assert_eq!(plane.rotation_hz, 7.5);
    assert_eq!(plane.angle_rad, 0.0);
}
