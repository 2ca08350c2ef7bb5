//! Verification of the beat stage: invariants of the Lie-group integrator, the exact helix,
//! the switch-point model's geometry and asymmetry, convergence in N, the measured-waveform
//! import and the beat measures.

use glam::{DMat3, DQuat, DVec3};
use spermsim::beat::integrate::{darboux_from_paper, integrate};
use spermsim::beat::measures::{curvature_vector, max_amplitude};
use spermsim::beat::switch_point::{doublet_positions, group_moments};
use spermsim::beat::*;
use spermsim::morphology::preset;
use spermsim::scenario::{build_model, BeatConfig};
use spermsim::{CellParams, Error};
use std::f64::consts::PI;

fn normal() -> CellParams {
    CellParams::normal()
}

fn switch(p: SwitchPointParams) -> SwitchPoint {
    let cell = normal();
    SwitchPoint::new(&cell, &p, flagellum_base(&cell).unwrap()).unwrap()
}

fn orthonormal_error(m: &DMat3) -> f64 {
    let e = m.transpose() * *m - DMat3::IDENTITY;
    let det = (m.determinant() - 1.0).abs();
    e.to_cols_array().iter().fold(det, |a, v| a.max(v.abs()))
}

fn curvature_driven() -> Vec<Box<dyn BeatModel>> {
    let cell = normal();
    let base = flagellum_base(&cell).unwrap();
    let len = cell.tail_length_m();
    vec![
        Box::new(switch(SwitchPointParams::default())),
        Box::new(switch(SwitchPointParams {
            roll_frequency_hz: 5.0,
            twist_deg_per_um: 2.0,
            ..Default::default()
        })),
        Box::new(PlanarWave::new(&PlanarWaveParams::default(), len, base).unwrap()),
        Box::new(HelicalWave::new(&HelicalWaveParams::default(), len, base).unwrap()),
    ]
}

#[test]
fn arclength_kept_and_frames_orthonormal() {
    for m in curvature_driven() {
        let mut st = m.new_state();
        let len = m.length();
        let mut worst_len: f64 = 0.0;
        let mut worst_frame: f64 = 0.0;
        let mut worst_tangent: f64 = 0.0;
        for j in 0..40 {
            m.evaluate(j as f64 * 0.0037, &mut st);
            worst_len = worst_len.max((st.polygon_length() - len).abs() / len);
            for f in &st.frames {
                worst_frame = worst_frame.max(orthonormal_error(f));
            }
            // Segment directions lie between the end frames' tangents (midpoint rule).
            for i in 0..st.r.len() - 1 {
                let d = (st.r[i + 1] - st.r[i]).normalize();
                let tm = (st.frames[i].z_axis + st.frames[i + 1].z_axis).normalize();
                worst_tangent = worst_tangent.max((d - tm).length());
            }
        }
        eprintln!(
            "{}: length {worst_len:.2e}, frames {worst_frame:.2e}, tangent {worst_tangent:.2e}",
            m.name()
        );
        assert!(
            worst_len < 1e-6,
            "{}: arclength error {worst_len}",
            m.name()
        );
        assert!(
            worst_frame < 1e-10,
            "{}: frame error {worst_frame}",
            m.name()
        );
        assert!(
            worst_tangent < 1e-2,
            "{}: tangent mismatch {worst_tangent}",
            m.name()
        );
        assert!((st.r[0] - flagellum_base(&normal()).unwrap()).length() < 1e-18);
        assert!((st.frames[0].z_axis - DVec3::NEG_X).length() < 1e-15);
    }
}

/// Exact position on the helix with constant material Darboux vector ω from (r0, R0).
fn exact_helix(r0: DVec3, r_0: DMat3, w: DVec3, s: f64) -> DVec3 {
    let wn = w.length();
    let a = w / wn;
    let e3 = DVec3::Z;
    let par = a.dot(e3);
    let perp = e3 - par * a;
    let th = wn * s;
    r0 + r_0 * (s * par * a + th.sin() / wn * perp + (1.0 - th.cos()) / wn * a.cross(e3))
}

fn circumradius(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (ab, bc, ca) = ((b - a).length(), (c - b).length(), (a - c).length());
    ab * bc * ca / (2.0 * (b - a).cross(c - a).length())
}

#[test]
fn constant_curvature_and_torsion_converge_to_the_exact_helix() {
    let (kappa, tau) = (0.2e6, 0.1e6); // 1/m
    let len = 50e-6;
    let w = darboux_from_paper(kappa, tau, 0.0, 0.0);
    let radius = kappa / (kappa * kappa + tau * tau);
    let pitch = 2.0 * PI * tau / (kappa * kappa + tau * tau);
    let r0 = DVec3::new(-3e-6, 0.0, 0.0);
    let q0 = DQuat::from_mat3(&base_frame());
    let mut prev: Option<(f64, f64)> = None;
    let mut orders = Vec::new();
    for n in [10usize, 20, 40, 80, 160, 320] {
        let s: Vec<f64> = (0..=n).map(|i| len * i as f64 / n as f64).collect();
        let h = len / n as f64;
        let rot = vec![h * w; n];
        let zero = vec![DVec3::ZERO; n];
        let mut r = vec![DVec3::ZERO; n + 1];
        let mut fr = vec![DMat3::IDENTITY; n + 1];
        integrate(&s, r0, q0, &rot, &zero, &mut r, &mut fr, None);
        let tip_err = (r[n] - exact_helix(r0, base_frame(), w, len)).length();
        // Frames at the nodes are exact for constant ω.
        let exact_frame =
            base_frame() * DMat3::from_quat(spermsim::beat::integrate::quat_exp(len * w));
        let frame_err = (fr[n] - exact_frame)
            .to_cols_array()
            .iter()
            .fold(0.0f64, |a, v| a.max(v.abs()));
        assert!(frame_err < 1e-12, "frame error {frame_err}");
        // Radius: circumradius of consecutive nodes projected on the plane normal to the axis.
        let axis = (base_frame() * w).normalize();
        let proj = |p: DVec3| p - p.dot(axis) * axis;
        let rad = circumradius(proj(r[n / 2 - 1]), proj(r[n / 2]), proj(r[n / 2 + 1]));
        let rad_err = (rad - radius).abs() / radius;
        // Pitch: axial advance per 2π of turning.
        let advance = (r[n] - r[0]).dot(axis) / (len * w.length()) * 2.0 * PI;
        assert!(
            (advance - pitch).abs() < 1e-10 * pitch,
            "pitch {advance} vs {pitch}"
        );
        eprintln!("helix n = {n:4}: tip error {tip_err:.3e} m, radius error {rad_err:.3e}");
        if let Some((e0, r0e)) = prev {
            orders.push(((e0 / tip_err).log2(), (r0e / rad_err).log2()));
        }
        prev = Some((tip_err, rad_err));
    }
    for (o_tip, o_rad) in &orders {
        assert!((o_tip - 2.0).abs() < 0.1, "tip order {o_tip}");
        assert!((o_rad - 2.0).abs() < 0.1, "radius order {o_rad}");
    }
}

#[test]
fn zero_activity_gives_a_straight_flagellum() {
    for p in [
        SwitchPointParams {
            activation_amplitude: 0.0,
            ..Default::default()
        },
        SwitchPointParams {
            force_per_doublet_pn: 0.0,
            ..Default::default()
        },
    ] {
        let m = switch(p);
        let base = flagellum_base(&normal()).unwrap();
        let mut st = m.new_state();
        m.evaluate(0.0123, &mut st);
        for (i, (&s, r)) in m.arclengths().iter().zip(&st.r).enumerate() {
            let want = base + s * DVec3::NEG_X;
            assert!((*r - want).length() < 1e-18, "node {i}");
            assert!((st.frames[i] - base_frame())
                .to_cols_array()
                .iter()
                .all(|v| v.abs() < 1e-15));
            assert_eq!(st.dr_dt[i], DVec3::ZERO);
        }
    }
}

#[test]
fn doublet_groups_give_equal_and_opposite_moments() {
    let cell = normal();
    let rho = doublet_positions(&cell);
    let sum: DVec3 = rho.iter().copied().sum();
    let r = cell.axoneme_doublet_ring_radius_m();
    assert!(sum.length() < 1e-14 * r, "doublet vectors sum to {sum:?}");
    // Neighbours 40° apart, chord d + g = 70 nm.
    assert!(((rho[1] - rho[0]).length() - 70e-9).abs() < 1e-18);
    let f = 1e-10;
    let (m3, m6) = group_moments(&cell, f, f);
    assert!((m3 + m6).length() < 1e-12 * m3.length(), "{m3:?} vs {m6:?}");
    // Contiguous group: lever 2R sin(π/3) (the paper's sin(π/3)).
    assert!((m3.length() - f * 2.0 * r * (PI / 3.0).sin()).abs() < 1e-12 * m3.length());
    // Moments are perpendicular to the axis (pure bending, no twist).
    assert!(m3.x.abs() < 1e-12 * m3.length());
    // Another contiguous choice: still equal and opposite.
    let mut c2 = cell.clone();
    c2.axoneme.group_three = [6, 7, 8];
    let (a, b) = group_moments(&c2, f, f);
    assert!((a + b).length() < 1e-12 * a.length());
    // Doublets 1, 4, 7 are symmetric under 120° rotation: they give no moment at all, and the
    // model refuses them.
    c2.axoneme.group_three = [1, 4, 7];
    let (a, b) = group_moments(&c2, f, f);
    assert!(a.length() < 1e-12 * m3.length() && b.length() < 1e-12 * m3.length());
    let err = SwitchPoint::new(&c2, &SwitchPointParams::default(), DVec3::ZERO).unwrap_err();
    assert!(
        matches!(err, Error::InvalidParameter { ref field, .. } if field == "axoneme.group_three")
    );
    // Unequal forces scale the moments.
    let (m3, m6) = group_moments(&cell, f, 0.6 * f);
    assert!((m6.length() / m3.length() - 0.6).abs() < 1e-12);
}

#[test]
fn asymmetry_sets_the_principal_to_reverse_ratio() {
    for ratio in [1.0, 0.6, 0.25] {
        let m = switch(SwitchPointParams {
            reverse_to_principal: ratio,
            twist_deg_per_um: 0.0,
            switch_width: 0.0,
            ..Default::default()
        });
        assert!((m.reverse_curvature() / m.principal_curvature() - ratio).abs() < 1e-14);
        let p = m.params();
        let (k, w) = (
            2.0 * PI / (p.wavelength_um * 1e-6),
            2.0 * PI * p.frequency_hz,
        );
        let i = m.dynein_nodes() / 2;
        let si = (i as f64 + 0.5) * m.length() / m.dynein_nodes() as f64;
        // Times of the principal crest (δ = +A) and the reverse crest (δ = −A) at node i.
        let t_p = (k * si - PI / 2.0) / w;
        let t_r = (k * si + PI / 2.0) / w;
        let kp = m.signed_curvature(i, t_p);
        let kr = m.signed_curvature(i, t_r);
        assert!(kp > 0.0 && kr < 0.0);
        assert!((-kr / kp - ratio).abs() < 1e-12, "ratio {}", -kr / kp);
        // The integrated curve bends by exactly that much: rotation angle between the frames.
        let mut st = m.new_state();
        let h = m.length() / m.dynein_nodes() as f64;
        let mut angle = |t: f64| {
            m.evaluate(t, &mut st);
            let rel = st.frames[i].transpose() * st.frames[i + 1];
            (((rel.x_axis.x + rel.y_axis.y + rel.z_axis.z) - 1.0) / 2.0)
                .clamp(-1.0, 1.0)
                .acos()
                / h
        };
        let (ap, ar) = (angle(t_p), angle(t_r));
        assert!((ap - kp).abs() < 1e-6 * kp, "{ap} vs {kp}");
        assert!(
            (ar / ap - ratio).abs() < 1e-6,
            "integrated ratio {}",
            ar / ap
        );
        // Principal bends towards +y (the head's flat plane) by default.
        assert!(curvature_vector(&st.r, m.arclengths(), i + 1).y.abs() > 0.0);
    }
}

#[test]
fn roll_sense_mirrors_the_beat_and_the_period_is_common() {
    let a = switch(SwitchPointParams::default());
    let b = switch(SwitchPointParams {
        roll_sense: -1.0,
        ..Default::default()
    });
    let (mut sa, mut sb) = (a.new_state(), b.new_state());
    a.evaluate(0.021, &mut sa);
    b.evaluate(0.021, &mut sb);
    let mut zmax: f64 = 0.0;
    for (p, q) in sa.r.iter().zip(&sb.r) {
        assert!((*p - DVec3::new(q.x, q.y, -q.z)).length() < 1e-15);
        zmax = zmax.max(p.z.abs());
    }
    assert!(zmax > 0.5e-6, "the default beat is 3D (|z| up to {zmax})");
    // Roll at a third of the beat frequency: the common period is 3/f.
    let m = switch(SwitchPointParams {
        roll_frequency_hz: 5.0,
        ..Default::default()
    });
    let t = m.period().unwrap();
    assert!((t - 0.2).abs() < 1e-15);
    let mut s1 = m.new_state();
    let mut s2 = m.new_state();
    m.evaluate(0.013, &mut s1);
    m.evaluate(0.013 + t, &mut s2);
    for (p, q) in s1.r.iter().zip(&s2.r) {
        assert!((*p - *q).length() < 1e-16);
    }
    m.evaluate(0.013 + t / 3.0, &mut s2);
    assert!(s1
        .r
        .iter()
        .zip(&s2.r)
        .any(|(p, q)| (*p - *q).length() > 1e-7));
    // Incommensurate roll: no period.
    let m = switch(SwitchPointParams {
        roll_frequency_hz: 15.0 / std::f64::consts::E,
        ..Default::default()
    });
    assert!(m.period().is_none());
}

#[test]
fn time_derivative_matches_finite_differences() {
    let mut models = curvature_driven();
    let cell = normal();
    let base = flagellum_base(&cell).unwrap();
    models.push(Box::new(
        ActivatedWave::new(&ActivatedWaveParams::default(), cell.tail_length_m(), base).unwrap(),
    ));
    for m in models {
        let t = 0.01731;
        let dt = 1e-7;
        let (mut s0, mut sp, mut sm) = (m.new_state(), m.new_state(), m.new_state());
        m.evaluate(t, &mut s0);
        m.evaluate(t + dt, &mut sp);
        m.evaluate(t - dt, &mut sm);
        let vmax = s0.dr_dt.iter().map(|v| v.length()).fold(0.0, f64::max);
        let mut err: f64 = 0.0;
        for i in 0..s0.r.len() {
            let fd = (sp.r[i] - sm.r[i]) / (2.0 * dt);
            err = err.max((fd - s0.dr_dt[i]).length());
        }
        eprintln!(
            "{}: max |∂tξ| {vmax:.3e} m/s, FD mismatch {:.2e}",
            m.name(),
            err / vmax
        );
        assert!(vmax > 1e-5, "{} does not move", m.name());
        assert!(
            err < 1e-6 * vmax,
            "{}: ∂tξ off by {err} (max {vmax})",
            m.name()
        );
    }
}

fn measures_of(m: &dyn BeatModel, n: usize) -> BeatMeasures {
    beat_measures(&sample_period(m, n).unwrap()).unwrap()
}

#[test]
fn default_switch_point_beat_is_calibrated() {
    let m = switch(SwitchPointParams::default());
    assert_eq!(m.dynein_nodes(), 100);
    let b = measures_of(&m, 200);
    eprintln!("normal: {b:?}");
    // Calibrated defaults (docs/swimming.md): 20 Hz, λ = 55 µm, head-frame amplitude 14.3 µm
    // (7.3 µm in the swimming frame, checked by the CLI run test).
    assert!((b.beat_frequency_hz - 20.0).abs() < 1e-9);
    assert!(
        (b.max_amplitude_um - 14.3).abs() < 0.25,
        "amplitude {}",
        b.max_amplitude_um
    );
    assert!(
        (b.flagellar_wavelength_um - 55.0).abs() < 5.0,
        "wavelength {}",
        b.flagellar_wavelength_um
    );
    // A shorter tail keeps the wave in absolute units: fewer motors, same wavelength.
    let cell = preset("tail-50").unwrap().cell;
    let short = SwitchPoint::new(
        &cell,
        &SwitchPointParams::default(),
        flagellum_base(&cell).unwrap(),
    )
    .unwrap();
    assert_eq!(short.dynein_nodes(), 50);
    assert!(
        (short.principal_curvature() - m.principal_curvature()).abs()
            < 1e-9 * m.principal_curvature()
    );
    let bs = measures_of(&short, 200);
    eprintln!("tail-50: {bs:?}");
    assert!(bs.max_amplitude_um < b.max_amplitude_um);
}

#[test]
fn convergence_in_the_number_of_dynein_nodes() {
    let mut rows = Vec::new();
    for n in [25usize, 50, 100, 200, 400] {
        let m = switch(SwitchPointParams {
            dynein_nodes: Some(n),
            ..Default::default()
        });
        let samples = sample_period(&m, 100).unwrap();
        let amp = max_amplitude(&samples) * 1e6;
        // RMS over the period of |κ| at mid-flagellum (node n/2, s = L/2).
        let kmid = (samples
            .r
            .iter()
            .map(|r| curvature_vector(r, &samples.s, n / 2).length_squared())
            .sum::<f64>()
            / samples.r.len() as f64)
            .sqrt()
            * 1e-6;
        rows.push((n, amp, kmid));
    }
    let (_, a_ref, k_ref) = rows[4];
    eprintln!("| N | max amplitude (µm) | Δ vs N=400 | mid RMS curvature (1/µm) | Δ vs N=400 |");
    for &(n, a, k) in &rows {
        eprintln!(
            "| {n} | {a:.4} | {:.2e} | {k:.5} | {:.2e} |",
            (a - a_ref) / a_ref,
            (k - k_ref) / k_ref
        );
    }
    // Differences to the finest resolution shrink monotonically.
    for w in rows.windows(2).take(3) {
        assert!(
            (w[1].1 - a_ref).abs() < (w[0].1 - a_ref).abs(),
            "amplitude not converging: {rows:?}"
        );
        assert!(
            (w[1].2 - k_ref).abs() <= (w[0].2 - k_ref).abs(),
            "curvature not converging: {rows:?}"
        );
    }
    // N = 100 within 1 % of N = 400.
    assert!(((rows[2].1 - a_ref) / a_ref).abs() < 0.01);
    assert!(((rows[2].2 - k_ref) / k_ref).abs() < 0.01);
}

fn to_rows(samples: &WaveformSamples) -> Vec<WaveformRow> {
    let mut rows = Vec::new();
    let mut line = 2;
    for (t, r) in samples.t.iter().zip(&samples.r) {
        for (s, p) in samples.s.iter().zip(r) {
            rows.push(WaveformRow {
                line,
                t_s: *t,
                s_um: s * 1e6,
                x_um: p.x * 1e6,
                y_um: p.y * 1e6,
                z_um: p.z * 1e6,
            });
            line += 1;
        }
    }
    rows
}

fn roundtrip_error(m: &dyn BeatModel, snapshots: usize) -> (f64, f64, f64) {
    let samples = sample_period(m, snapshots).unwrap();
    let w = MeasuredWaveform::from_rows(&to_rows(&samples), samples.period).unwrap();
    assert!(w.warnings().is_empty(), "{:?}", w.warnings());
    assert_eq!(w.arclengths().len(), m.arclengths().len());
    let (mut a, mut b) = (m.new_state(), w.new_state());
    let (mut ep, mut ev, mut ef): (f64, f64, f64) = (0.0, 0.0, 0.0);
    let vmax = (0..10)
        .map(|j| {
            let t = samples.period * (j as f64 + 0.37) / 10.0;
            m.evaluate(t, &mut a);
            w.evaluate(t, &mut b);
            for i in 0..a.r.len() {
                ep = ep.max((a.r[i] - b.r[i]).length());
                ev = ev.max((a.dr_dt[i] - b.dr_dt[i]).length());
                ef = ef.max((a.frames[i].z_axis - b.frames[i].z_axis).length());
                assert!(orthonormal_error(&b.frames[i]) < 1e-10);
            }
            a.dr_dt.iter().map(|v| v.length()).fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    (ep / m.length(), ev / vmax, ef)
}

#[test]
fn csv_export_import_reproduces_the_generator() {
    let cell = normal();
    let base = flagellum_base(&cell).unwrap();
    // Smooth in t: trigonometric interpolation is spectrally accurate.
    let planar = PlanarWave::new(&PlanarWaveParams::default(), cell.tail_length_m(), base).unwrap();
    let (ep, ev, ef) = roundtrip_error(&planar, 40);
    eprintln!(
        "planar wave, 40 snapshots: position {ep:.2e} L, velocity {ev:.2e}, tangent {ef:.2e}"
    );
    assert!(ep < 3e-5 && ev < 3e-4 && ef < 1e-3);
    // The switch-point beat has a kink in time where the groups switch (asymmetric force):
    // interpolation converges algebraically.
    let sw = switch(SwitchPointParams::default());
    let (ep, ev, ef) = roundtrip_error(&sw, 200);
    eprintln!(
        "switch point, 200 snapshots: position {ep:.2e} L, velocity {ev:.2e}, tangent {ef:.2e}"
    );
    assert!(ep < 1e-5 && ev < 1e-2 && ef < 1e-3);
}

#[test]
fn measured_waveform_warns_when_the_length_varies() {
    let cell = normal();
    let base = flagellum_base(&cell).unwrap();
    let planar = PlanarWave::new(&PlanarWaveParams::default(), cell.tail_length_m(), base).unwrap();
    let samples = sample_period(&planar, 20).unwrap();
    let mut rows = to_rows(&samples);
    let k = samples.s.len();
    // Stretch the 5th snapshot by 3 % about the base.
    for r in &mut rows[4 * k..5 * k] {
        let b = base * 1e6;
        r.x_um = b.x + 1.03 * (r.x_um - b.x);
        r.y_um = b.y + 1.03 * (r.y_um - b.y);
        r.z_um = b.z + 1.03 * (r.z_um - b.z);
    }
    let w = MeasuredWaveform::from_rows(&rows, samples.period).unwrap();
    assert_eq!(w.warnings().len(), 1);
    assert!(
        w.warnings()[0].contains("varies by 3.0"),
        "{}",
        w.warnings()[0]
    );
    let l = w.snapshot_lengths();
    eprintln!("lengths {:?}", &l[..6]);
    assert!((l[4] / l[3] - 1.03).abs() < 1e-3);
}

#[test]
fn bad_waveform_data_name_the_line() {
    let cell = normal();
    let base = flagellum_base(&cell).unwrap();
    let planar = PlanarWave::new(
        &PlanarWaveParams {
            nodes: 11,
            ..Default::default()
        },
        cell.tail_length_m(),
        base,
    )
    .unwrap();
    let samples = sample_period(&planar, 6).unwrap();
    let good = to_rows(&samples);
    let period = samples.period;
    assert!(MeasuredWaveform::from_rows(&good, period).is_ok());
    let line_of = |rows: &[WaveformRow]| match MeasuredWaveform::from_rows(rows, period) {
        Err(Error::InvalidData { line, why }) => (line, why),
        other => panic!("expected InvalidData, got {other:?}"),
    };
    // NaN.
    let mut r = good.clone();
    r[17].y_um = f64::NAN;
    assert_eq!(line_of(&r).0, r[17].line);
    // Unequal node counts: drop a node of the third snapshot.
    let mut r = good.clone();
    r.remove(25);
    let (l, why) = line_of(&r);
    assert_eq!(l, good[22].line, "{why}");
    assert!(why.contains("10 nodes"), "{why}");
    // Non-monotonic s.
    let mut r = good.clone();
    r[14].s_um = r[13].s_um - 0.1;
    assert_eq!(line_of(&r).0, r[14].line);
    // A node set that is not a connected curve: a node 20 µm off.
    let mut r = good.clone();
    r[30].z_um += 20.0;
    let (l, why) = line_of(&r);
    assert_eq!(l, r[30].line);
    assert!(why.contains("connected"), "{why}");
    // Node sets differing between snapshots.
    let mut r = good.clone();
    r[40].s_um += 0.5;
    assert_eq!(line_of(&r).0, r[40].line);
    // Snapshots not evenly spaced.
    let mut r = good.clone();
    for row in &mut r[33..44] {
        row.t_s += 0.3 * period / 6.0;
    }
    assert_eq!(line_of(&r).0, r[33].line);
    // Bad period.
    assert!(matches!(
        MeasuredWaveform::from_rows(&good, -1.0),
        Err(Error::InvalidParameter { ref field, .. }) if field == "beat.period_s"
    ));
}

#[test]
fn measures_of_analytic_waves() {
    let cell = normal();
    let base = flagellum_base(&cell).unwrap();
    let len = cell.tail_length_m();
    let p = PlanarWave::new(
        &PlanarWaveParams {
            tangent_angle_amplitude_deg: 10.0,
            ..Default::default()
        },
        len,
        base,
    )
    .unwrap();
    let b = measures_of(&p, 64);
    eprintln!("planar ψ0 = 10°: {b:?}");
    assert!((b.beat_frequency_hz - 15.0).abs() < 1e-9);
    assert!(
        (b.flagellar_wavelength_um - 50.0).abs() < 0.5,
        "{}",
        b.flagellar_wavelength_um
    );
    // Small amplitude: lateral position y ≈ ∫ψ ds; its largest half peak-to-peak over the
    // nodes is bounded by ψ0·(2/k + L).
    let psi0 = 10f64.to_radians();
    assert!(b.max_amplitude_um < psi0 * (2.0 * 50.0 / (2.0 * PI) + 55.0));
    let h = HelicalWave::new(&HelicalWaveParams::default(), len, base).unwrap();
    let b = measures_of(&h, 64);
    eprintln!("helical: {b:?}");
    assert!((b.beat_frequency_hz - 15.0).abs() < 1e-9);
    let a = ActivatedWave::new(&ActivatedWaveParams::default(), len, base).unwrap();
    let b = measures_of(&a, 64);
    eprintln!("activated: {b:?}");
    assert!((b.beat_frequency_hz - 15.0).abs() < 1e-9);
    // One wave per flagellum length in x (k = 2π/L), a little less along the arclength.
    assert!(b.flagellar_wavelength_um > 45.0 && b.flagellar_wavelength_um < 70.0);
    let mut st = a.new_state();
    a.evaluate(0.01, &mut st);
    let l = st.polygon_length();
    assert!(
        l <= len && l > 0.998 * len,
        "activated polygon {l} vs {len}"
    );
    for f in &st.frames {
        assert!(orthonormal_error(f) < 1e-10);
    }
}

#[test]
fn config_parses_with_defaults_and_rejects_unknown_keys() {
    let c: BeatConfig = toml::from_str("model = \"switch_point\"\nfrequency_hz = 12.0\n").unwrap();
    match &c {
        BeatConfig::SwitchPoint(p) => {
            assert_eq!(p.frequency_hz, 12.0);
            assert_eq!(p.wavelength_um, SwitchPointParams::default().wavelength_um);
        }
        other => panic!("{other:?}"),
    }
    assert!(build_model(&normal(), &c).is_ok());
    let e =
        toml::from_str::<BeatConfig>("model = \"switch_point\"\nfrequncy_hz = 12.0\n").unwrap_err();
    assert!(e.to_string().contains("frequncy_hz"), "{e}");
    let e = toml::from_str::<BeatConfig>("model = \"spline\"\n").unwrap_err();
    assert!(e.to_string().contains("spline"), "{e}");
    let c: BeatConfig =
        toml::from_str("model = \"waveform_csv\"\npath = \"w.csv\"\nperiod_s = 0.05\n").unwrap();
    assert!(matches!(c, BeatConfig::WaveformCsv(ref w) if w.period_s == 0.05));
    for m in ["planar_wave", "helical_wave", "activated_wave"] {
        let c: BeatConfig = toml::from_str(&format!("model = \"{m}\"\n")).unwrap();
        assert!(build_model(&normal(), &c).is_ok());
    }
    let c: BeatConfig = toml::from_str("model = \"planar_wave\"\nfrequency_hz = -1.0\n").unwrap();
    assert!(
        matches!(build_model(&normal(), &c), Err(Error::InvalidParameter { ref field, .. }) if field == "beat.frequency_hz")
    );
}

/// Curvature and torsion of a polyline at node i from central differences of the positions.
fn curvature_torsion(r: &[DVec3], h: f64, i: usize) -> (f64, f64) {
    let d1 = (r[i + 1] - r[i - 1]) / (2.0 * h);
    let d2 = (r[i + 1] - 2.0 * r[i] + r[i - 1]) / (h * h);
    let d3 = (r[i + 2] - 2.0 * r[i + 1] + 2.0 * r[i - 1] - r[i - 2]) / (2.0 * h * h * h);
    let c = d1.cross(d2);
    (
        c.length() / d1.length().powi(3),
        c.dot(d3) / c.length_squared(),
    )
}

#[test]
fn helical_wave_has_the_stated_curvature_and_handedness() {
    let cell = normal();
    let base = flagellum_base(&cell).unwrap();
    for chi in [1.0, -1.0] {
        let p = HelicalWaveParams {
            envelope_length_um: 0.5,
            handedness: chi,
            nodes: 401,
            ..Default::default()
        };
        let m = HelicalWave::new(&p, cell.tail_length_m(), base).unwrap();
        let mut st = m.new_state();
        m.evaluate(0.0071, &mut st);
        let h = m.arclengths()[1];
        let (kap, tau) = curvature_torsion(&st.r, h, 200);
        let k = 2.0 * PI / (p.wavelength_um * 1e-6);
        let k0 = p.curvature_per_um * 1e6;
        assert!((kap - k0).abs() < 1e-3 * k0, "κ {kap} vs {k0}");
        assert!((tau - chi * k).abs() < 1e-3 * k, "τ {tau} vs {}", chi * k);
    }
    // The switch-point beat's torsion where it bends strongly: τ = χq (q = twist rate).
    let m = switch(SwitchPointParams {
        dynein_nodes: Some(800),
        twist_deg_per_um: 3.0,
        reverse_to_principal: 1.0,
        ..Default::default()
    });
    let mut st = m.new_state();
    let p = m.params();
    let (k, w) = (
        2.0 * PI / (p.wavelength_um * 1e-6),
        2.0 * PI * p.frequency_hz,
    );
    let i = 400;
    let si = m.arclengths()[i];
    m.evaluate((k * si - PI / 2.0) / w, &mut st);
    let (_, tau) = curvature_torsion(&st.r, m.arclengths()[1], i);
    let q = 3f64.to_radians() * 1e6;
    assert!((tau - q).abs() < 0.02 * q, "τ {tau} vs {q}");
}

/// The smoothed principal ↔ reverse switch (default width 0.2): the crest curvatures keep the
/// ratio to within (1 − r)·2e^{−2A/w}, and the curvature rate is continuous through δ = 0 —
/// the exact rate the beat reports equals a centred difference of the curvature there, where
/// the sharp switch's one-sided rates differ by (1 − r)κ̇.
#[test]
fn smooth_switch_keeps_the_ratio_and_a_continuous_rate() {
    let r = 0.6;
    let m = switch(SwitchPointParams {
        reverse_to_principal: r,
        twist_deg_per_um: 0.0,
        ..Default::default()
    });
    let p = m.params();
    assert_eq!(p.switch_width, 0.2);
    let (k, w) = (
        2.0 * PI / (p.wavelength_um * 1e-6),
        2.0 * PI * p.frequency_hz,
    );
    let i = m.dynein_nodes() / 2;
    let si = (i as f64 + 0.5) * m.length() / m.dynein_nodes() as f64;
    let kp = m.signed_curvature(i, (k * si - PI / 2.0) / w);
    let kr = m.signed_curvature(i, (k * si + PI / 2.0) / w);
    let bound = (1.0 - r) * 2.0 * (-2.0f64 / 0.2).exp();
    assert!((-kr / kp - r).abs() < bound, "ratio {}", -kr / kp);
    // Through the switch δ = 0 (falling, principal → reverse): t0 with k s − ω t0 = 0. The
    // one-sided rates agree for the smooth switch and differ by the factor r for the sharp one.
    let t0 = k * si / w;
    let dt = 1e-6 / w;
    let sides = |m: &spermsim::beat::SwitchPoint| {
        let c = m.signed_curvature(i, t0);
        (
            (c - m.signed_curvature(i, t0 - dt)) / dt,
            (m.signed_curvature(i, t0 + dt) - c) / dt,
        )
    };
    let (before, after) = sides(&m);
    assert!((after / before - 1.0).abs() < 1e-4, "{before} vs {after}");
    // The slope there is the mean of the two sides: (1 + r)/2 of the principal one.
    let envelope = 1.0 - (1.0 - p.envelope_base) * (-si / (p.envelope_length_um * 1e-6)).exp();
    let principal_slope = m.principal_curvature() * w * p.activation_amplitude * envelope;
    assert!((before.abs() / principal_slope - 0.5 * (1.0 + r)).abs() < 1e-4);
    let sharp = switch(SwitchPointParams {
        reverse_to_principal: r,
        twist_deg_per_um: 0.0,
        switch_width: 0.0,
        ..Default::default()
    });
    let (before, after) = sides(&sharp);
    assert!((after / before - r).abs() < 1e-4, "{before} vs {after}");
}
