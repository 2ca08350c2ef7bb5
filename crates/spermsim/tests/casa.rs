//! CASA measures against exact solutions, invariants, and the 990 peer-measured real tracks.

use glam::DVec3;
use spermsim::analysis::casa::{
    measure, measure_continuous, resample, AlhConvention, CasaMeasures, CasaOptions, CasaOutcome,
    TimeBase, Unmeasurable, VapTimeBase, View, WhoGrade,
};
use spermsim::special::{carlson_rd, carlson_rf};
use spermsim::units::um;
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::PathBuf;

fn measured(o: CasaOutcome) -> CasaMeasures {
    match o {
        CasaOutcome::Measured(m) => m,
        CasaOutcome::Unmeasurable(u) => panic!("unexpectedly unmeasurable: {u}"),
    }
}

fn frames(opts: &CasaOptions) -> CasaOptions {
    CasaOptions {
        time_base: TimeBase::FrameCount,
        ..opts.clone()
    }
}

/// Track sampled at `fps` for `n` frames from a position function of time (µm).
fn sample(n: usize, fps: f64, f: impl Fn(f64) -> DVec3) -> (Vec<f64>, Vec<DVec3>) {
    let t: Vec<f64> = (0..n).map(|i| i as f64 / fps).collect();
    let p = t.iter().map(|&t| f(t) * 1e-6).collect();
    (t, p)
}

#[test]
fn straight_line_is_perfectly_linear() {
    let v = 40.0; // µm/s
    for dir in [
        DVec3::X,
        DVec3::new(1.0, 2.0, 0.0).normalize(),
        DVec3::new(1.0, -1.0, 2.0).normalize(),
    ] {
        let (t, p) = sample(31, 60.0, |t| DVec3::new(3.0, -2.0, 0.0) + dir * v * t);
        let m = measured(measure(&t, &p, &CasaOptions::default()).unwrap());
        for (name, x) in [("lin", m.lin), ("str", m.str), ("wob", m.wob)] {
            assert!((x - 1.0).abs() < 1e-12, "{name} = {x}");
        }
        for (name, x) in [
            ("vcl", m.vcl_um_s),
            ("vsl", m.vsl_um_s),
            ("vap", m.vap_um_s),
        ] {
            assert!((x - v).abs() < 1e-9, "{name} = {x}");
        }
        assert!(
            m.alh_max_um < 1e-9 && m.alh_mean_um < 1e-9,
            "alh {}",
            m.alh_max_um
        );
        assert_eq!(m.bcf_hz, 0.0);
        assert!(m.mad_deg.abs() < 1e-6, "mad {}", m.mad_deg);
        assert!((m.frame_rate_hz - 60.0).abs() < 1e-9);
        assert_eq!(m.grade, WhoGrade::RapidProgressive);
    }
    // VAP over the full duration instead: the (n − w)/(n − 1) shorter average path shows.
    let (t, p) = sample(31, 60.0, |t| DVec3::X * v * t);
    let o = CasaOptions {
        vap_time_base: VapTimeBase::FullTrack,
        ..CasaOptions::default()
    };
    let m = measured(measure(&t, &p, &o).unwrap());
    assert!(
        (m.vap_um_s - v * 26.0 / 30.0).abs() < 1e-9,
        "vap {}",
        m.vap_um_s
    );
}

/// Complete elliptic integral of the second kind E(m) = R_F(0, 1−m, 1) − (m/3) R_D(0, 1−m, 1)
/// (DLMF 19.25.1).
fn ellip_e(m: f64) -> f64 {
    carlson_rf(0.0, 1.0 - m, 1.0) - m / 3.0 * carlson_rd(0.0, 1.0 - m, 1.0)
}

/// Arc length of one wavelength of y = b sin(kx): (4/k) √(1 + a²) E(a²/(1 + a²)), a = bk.
fn sine_arc_per_wavelength(b: f64, k: f64) -> f64 {
    let a2 = (b * k).powi(2);
    4.0 / k * (1.0 + a2).sqrt() * ellip_e(a2 / (1.0 + a2))
}

#[test]
fn elliptic_arc_length_matches_quadrature() {
    // Independent check of the closed form: composite Simpson on 20 000 panels.
    let (b, k) = (2.0, 2.0 * PI / 20.0);
    let n = 20_000;
    let h = 20.0 / n as f64;
    let g = |x: f64| (1.0 + (b * k * (k * x).cos()).powi(2)).sqrt();
    let mut s = g(0.0) + g(20.0);
    for i in 1..n {
        s += g(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    let quad = s * h / 3.0;
    let exact = sine_arc_per_wavelength(b, k);
    assert!((quad - exact).abs() < 1e-10 * exact, "{quad} vs {exact}");
}

#[test]
fn sinusoid_vcl_vsl_match_closed_forms_with_second_order_convergence() {
    // y = b sin(kx), x = vt over exactly four wavelengths.
    let (b, lambda, v) = (2.0, 20.0, 50.0); // µm, µm, µm/s
    let k = 2.0 * PI / lambda;
    let duration = 4.0 * lambda / v;
    let vcl_exact = 4.0 * sine_arc_per_wavelength(b, k) / duration;
    let mut errs = Vec::new();
    for fps in [1000.0, 2000.0, 4000.0] {
        let n = (duration * fps).round() as usize + 1;
        let (t, p) = sample(n, fps, |t| DVec3::new(v * t, b * (k * v * t).sin(), 0.0));
        let m = measured(measure(&t, &p, &CasaOptions::default()).unwrap());
        assert!((m.vsl_um_s - v).abs() < 1e-9, "vsl {} vs {v}", m.vsl_um_s);
        errs.push((vcl_exact - m.vcl_um_s) / vcl_exact);
    }
    // The inscribed polygon is shorter than the arc by ∝ Δs²: error > 0, ratio 4 per halving.
    assert!(
        errs[0] > 0.0 && errs[0] < 2e-6,
        "relative VCL error {}",
        errs[0]
    );
    for w in errs.windows(2) {
        let r = w[0] / w[1];
        assert!((3.8..4.2).contains(&r), "convergence ratio {r} ({errs:?})");
    }
    println!("relative VCL error at 1, 2, 4 kHz: {errs:?}");
}

#[test]
fn sinusoid_alh_and_bcf_with_a_one_period_window() {
    // Window = one beat period (12 frames at 60 Hz, 5 Hz): the average path is exactly the
    // axis, so ALH = b (frames hit the peaks) and BCF = 2f.
    let (b, f, v, fps) = (1.5, 5.0, 100.0, 60.0);
    let n = 241; // 4 s
    let (t, p) = sample(n, fps, |t| {
        DVec3::new(v * t, b * (2.0 * PI * f * t).sin(), 0.0)
    });
    let o = CasaOptions {
        smoothing_points: 12,
        ..frames(&CasaOptions::default())
    };
    let m = measured(measure(&t, &p, &o).unwrap());
    assert!((m.alh_max_um - b).abs() < 1e-9, "alh max {}", m.alh_max_um);
    assert!(
        (m.alh_mean_um - b).abs() < 1e-9,
        "alh mean {}",
        m.alh_mean_um
    );
    let span = (n - 12) as f64 / fps;
    assert!(
        (m.bcf_hz - 2.0 * f).abs() <= 1.0 / span + 1e-9,
        "bcf {}",
        m.bcf_hz
    );
    assert!((m.vap_um_s - v).abs() < 1e-9, "vap {}", m.vap_um_s);
    // Peak-to-peak convention doubles ALH.
    let o2 = CasaOptions {
        alh: AlhConvention::PeakToPeak,
        ..o.clone()
    };
    let m2 = measured(measure(&t, &p, &o2).unwrap());
    assert!((m2.alh_max_um - 2.0 * b).abs() < 1e-9);
}

#[test]
fn sinusoid_alh_with_default_window_follows_the_moving_average_gain() {
    // A 5-point average of sin(ωt) sampled at Δ keeps the gain g = sin(5ωΔ/2)/(5 sin(ωΔ/2));
    // the head deviates from it by (1 − g) b (less the small tilt of the average path).
    let (b, f, v, fps) = (1.0, 5.0, 100.0, 60.0);
    let (t, p) = sample(241, fps, |t| {
        DVec3::new(v * t, b * (2.0 * PI * f * t).sin(), 0.0)
    });
    let m = measured(measure(&t, &p, &frames(&CasaOptions::default())).unwrap());
    let x = PI * f / fps;
    let g = (5.0 * x).sin() / (5.0 * x.sin());
    let dev = (1.0 - g) * b;
    assert!(
        m.alh_max_um <= dev * 1.0001 && m.alh_max_um > 0.9 * dev,
        "{} vs {dev}",
        m.alh_max_um
    );
    assert!(m.alh_mean_um <= m.alh_max_um && m.alh_mean_um > 0.9 * dev);
    assert!((m.bcf_hz - 2.0 * f).abs() <= 1.0 / 3.9, "bcf {}", m.bcf_hz);
}

#[test]
fn helix_casa_3d_and_its_projection() {
    // x = vt, y = r cos ωt, z = r sin ωt, window = one period: the average path is the axis.
    let (r, f, v, fps) = (2.0, 5.0, 60.0, 60.0);
    let w = 2.0 * PI * f;
    let n = 181;
    let (t, p) = sample(n, fps, |t| {
        DVec3::new(v * t, r * (w * t).cos(), r * (w * t).sin())
    });
    let o = CasaOptions {
        smoothing_points: 12,
        ..frames(&CasaOptions::default())
    };
    let m3 = measured(measure(&t, &p, &o).unwrap());
    // Every chord of the sampled helix has the same length.
    let dt = 1.0 / fps;
    let chord = ((v * dt).powi(2) + (2.0 * r * (w * dt / 2.0).sin()).powi(2)).sqrt();
    assert!(
        (m3.vcl_um_s - chord / dt).abs() < 1e-9 * m3.vcl_um_s,
        "vcl {}",
        m3.vcl_um_s
    );
    assert!(
        (m3.alh_max_um - r).abs() < 1e-9,
        "alh max 3d {}",
        m3.alh_max_um
    );
    assert!(
        (m3.alh_mean_um - r).abs() < 1e-9,
        "alh mean 3d {}",
        m3.alh_mean_um
    );
    let span = (n - 12) as f64 / fps;
    assert!(
        (m3.bcf_hz - 2.0 * f).abs() <= 1.0 / span + 1e-9,
        "bcf 3d {}",
        m3.bcf_hz
    );
    // Turning angle between consecutive chords, from their dot product.
    let c = |i: f64| {
        DVec3::new(
            v * dt,
            r * ((w * dt * (i + 1.0)).cos() - (w * dt * i).cos()),
            r * ((w * dt * (i + 1.0)).sin() - (w * dt * i).sin()),
        )
    };
    let turn = c(0.0).angle_between(c(1.0)).to_degrees();
    assert!(
        (m3.mad_deg - turn).abs() < 1e-9,
        "mad {} vs {turn}",
        m3.mad_deg
    );
    // The microscope's x–y view sees a cosine of amplitude r.
    let pxy = spermsim::analysis::casa::project_xy(&p);
    let m2 = measured(measure(&t, &pxy, &o).unwrap());
    assert!((m2.alh_max_um - r).abs() < 1e-9, "alh xy {}", m2.alh_max_um);
    assert!((m2.bcf_hz - 2.0 * f).abs() <= 1.0 / span + 1e-9);
    assert!(m2.vcl_um_s < m3.vcl_um_s);
    assert!((m2.vsl_um_s - m3.vsl_um_s).abs() < 1e-9);
}

#[test]
fn turning_angle_of_a_regular_polygon() {
    // A circle sampled at 24 points per turn turns by 15° at every frame.
    let (t, p) = sample(60, 60.0, |t| {
        let a = 2.0 * PI * t * 60.0 / 24.0;
        DVec3::new(10.0 * a.cos(), 10.0 * a.sin(), 0.0)
    });
    let m = measured(measure(&t, &p, &frames(&CasaOptions::default())).unwrap());
    assert!((m.mad_deg - 15.0).abs() < 1e-9, "mad {}", m.mad_deg);
    // A zig-zag at ±45° turns by 90°; repeated (zero) steps are skipped.
    let mut pts = Vec::new();
    for i in 0..12 {
        let q = DVec3::new(i as f64, (i % 2) as f64, 0.0) * 1e-6;
        pts.push(q);
        pts.push(q);
    }
    let tt: Vec<f64> = (0..pts.len()).map(|i| i as f64 / 60.0).collect();
    let m = measured(measure(&tt, &pts, &CasaOptions::default()).unwrap());
    assert!((m.mad_deg - 90.0).abs() < 1e-9, "mad {}", m.mad_deg);
}

#[test]
fn who_grades_at_their_thresholds() {
    let g = |vsl, vcl| WhoGrade::from_speeds(vsl, vcl, 5.0);
    assert_eq!(g(25.0, 80.0), WhoGrade::RapidProgressive);
    assert_eq!(g(24.999, 80.0), WhoGrade::SlowProgressive);
    assert_eq!(g(5.0, 80.0), WhoGrade::SlowProgressive);
    assert_eq!(g(4.999, 80.0), WhoGrade::NonProgressive);
    assert_eq!(g(1.0, 4.999), WhoGrade::Immotile);
    assert_eq!(WhoGrade::from_speeds(0.0, 0.0, 0.0), WhoGrade::Immotile);
    assert_eq!(
        serde_json::to_string(&WhoGrade::SlowProgressive).unwrap(),
        "\"slow_progressive\""
    );
}

#[test]
fn short_tracks_give_a_reason_and_bad_tracks_an_error() {
    let (t, p) = sample(5, 60.0, |t| DVec3::X * 30.0 * t);
    let o = CasaOptions::default();
    assert_eq!(
        measure(&t, &p, &o).unwrap(),
        CasaOutcome::Unmeasurable(Unmeasurable::TooFewPoints {
            points: 5,
            needed: 6
        })
    );
    let (t6, p6) = sample(6, 60.0, |t| DVec3::X * 30.0 * t);
    assert!(measure(&t6, &p6, &o).unwrap().measured().is_some());
    let json = serde_json::to_value(measure(&t, &p, &o).unwrap()).unwrap();
    assert_eq!(json["reason"], "too_few_points");
    // Times must increase: the error names the point.
    let mut tb = t6.clone();
    tb[2] = tb[1];
    match measure(&tb, &p6, &o) {
        Err(spermsim::Error::InvalidData { line, .. }) => assert_eq!(line, 3),
        other => panic!("expected InvalidData, got {other:?}"),
    }
    let bad = CasaOptions {
        smoothing_points: 0,
        ..o.clone()
    };
    assert!(matches!(
        measure(&t6, &p6, &bad),
        Err(spermsim::Error::InvalidParameter { .. })
    ));
    // A cell that never moves: ratios undefined (null in JSON), graded immotile.
    let still = vec![DVec3::ONE * 1e-6; 10];
    let ts: Vec<f64> = (0..10).map(|i| i as f64 / 60.0).collect();
    let m = measured(measure(&ts, &still, &o).unwrap());
    assert!(m.vcl_um_s == 0.0 && m.lin.is_nan() && m.mad_deg.is_nan());
    assert_eq!(m.grade, WhoGrade::Immotile);
    let j = serde_json::to_string(&m).unwrap();
    assert!(j.contains("\"lin\":null"), "{j}");
    let back: CasaMeasures = serde_json::from_str(&j).unwrap();
    assert!(back.lin.is_nan() && back.vcl_um_s == 0.0);
}

#[test]
fn measures_serialise_with_exactly_the_documented_keys() {
    let (t, p) = sample(30, 60.0, |t| DVec3::new(50.0 * t, (30.0 * t).sin(), 0.0));
    let m = measured(measure(&t, &p, &CasaOptions::default()).unwrap());
    let v = serde_json::to_value(&m).unwrap();
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(|s| s.as_str()).collect();
    let mut want = vec![
        "vcl_um_s",
        "vsl_um_s",
        "vap_um_s",
        "lin",
        "str",
        "wob",
        "alh_mean_um",
        "alh_max_um",
        "bcf_hz",
        "mad_deg",
        "frame_rate_hz",
        "grade",
    ];
    let mut got = keys.clone();
    want.sort();
    got.sort();
    assert_eq!(got, want);
    // Options from TOML, unknown keys refused.
    let o: CasaOptions = toml::from_str(
        "smoothing_points = 7\nvap_time_base = \"full_track\"\nalh = \"peak_to_peak\"",
    )
    .unwrap();
    assert_eq!(o.smoothing_points, 7);
    assert_eq!(o.vap_time_base, VapTimeBase::FullTrack);
    assert_eq!(o.frame_rate_hz, 60.0);
    assert!(toml::from_str::<CasaOptions>("smoothing = 3").is_err());
}

#[test]
fn resampling_a_continuous_track() {
    // A fine (20 kHz) sinusoid sampled at 60 Hz: linear interpolation is within Δt² max|ÿ|/8.
    let (b, f, v) = (2.0, 10.0, 80.0);
    let om = 2.0 * PI * f;
    let pos = |t: f64| DVec3::new(v * t, b * (om * t).sin(), 0.5 * t);
    let (tf, pf) = sample(20_001, 20_000.0, pos);
    let (ts, ps) = resample(&tf, &pf, 60.0).unwrap();
    assert_eq!(ts.len(), 61);
    let bound = (1.0f64 / 20_000.0).powi(2) * b * om * om / 8.0 * 1e-6;
    for (t, p) in ts.iter().zip(&ps) {
        assert!(
            (*p - pos(*t) * 1e-6).length() <= bound * 1.01 + 1e-18,
            "t = {t}"
        );
    }
    // measure_continuous = resample + view + measure at the frame rate.
    let o = CasaOptions::default();
    let m_xy = measured(measure_continuous(&tf, &pf, &o, View::Xy).unwrap());
    let m_3d = measured(measure_continuous(&tf, &pf, &o, View::ThreeD).unwrap());
    let direct = measured(measure(&ts, &spermsim::analysis::casa::project_xy(&ps), &o).unwrap());
    assert!((m_xy.vcl_um_s - direct.vcl_um_s).abs() < 1e-9);
    assert_eq!(m_xy.frame_rate_hz, 60.0);
    assert!(m_3d.vsl_um_s > m_xy.vsl_um_s); // z drift is invisible in the x–y view
}

// ---------------------------------------------------------------- real data

fn casa_tracks_dir() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/casa-tracks");
    assert!(
        dir.join("README.md").exists(),
        "real CASA tracks missing: expected {} (carried in the repository, MIT licence beside them)",
        dir.display()
    );
    dir
}

/// `*_trk_tracks.csv`: track id → (frame, x px, y px), in file order.
fn read_tracks(path: &std::path::Path) -> BTreeMap<u64, Vec<(f64, f64, f64)>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (cf, cx, cy, ct) = (col("frame"), col("x"), col("y"), col("track_id"));
    let mut out: BTreeMap<u64, Vec<(f64, f64, f64)>> = BTreeMap::new();
    for l in lines.filter(|l| !l.is_empty()) {
        let f: Vec<&str> = l.split(',').collect();
        let num = |i: usize| f[i].parse::<f64>().unwrap();
        out.entry(f[ct].parse().unwrap())
            .or_default()
            .push((num(cf), num(cx), num(cy)));
    }
    out
}

/// `*_ana_motility.csv`: track id → (VSL, VCL, VAP) µm/s.
fn read_reference(path: &std::path::Path) -> BTreeMap<u64, [f64; 3]> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let c = [col("VSL_um_s"), col("VCL_um_s"), col("VAP_um_s")];
    let ct = col("track_id");
    lines
        .filter(|l| !l.is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[ct].parse().unwrap(),
                c.map(|i| f[i].parse::<f64>().unwrap()),
            )
        })
        .collect()
}

#[test]
fn real_tracks_reproduce_the_peer_tool() {
    let dir = casa_tracks_dir();
    let (um_per_px, fps) = (0.17, 33.0);
    // The peer's conventions (its README): samples one frame apart at 33 fps regardless of
    // frame gaps, 5-point average path over its own duration — spermsim's FrameCount option.
    let opts = CasaOptions {
        frame_rate_hz: fps,
        smoothing_points: 5,
        time_base: TimeBase::FrameCount,
        vap_time_base: VapTimeBase::AveragePath,
        ..CasaOptions::default()
    };
    let mut max_err = [0.0f64; 3];
    let mut count = 0;
    let mut max_gap_effect = 0.0f64;
    for stem in ["Stream-2-crop-1200x1200-enhanced", "Stream-3-enhanced"] {
        let tracks = read_tracks(&dir.join(format!("{stem}_trk_tracks.csv")));
        let reference = read_reference(&dir.join(format!("{stem}_ana_motility.csv")));
        assert_eq!(tracks.len(), reference.len(), "{stem}: track count");
        for (id, pts) in &tracks {
            let t: Vec<f64> = pts.iter().map(|p| p.0 / fps).collect();
            let p: Vec<DVec3> = pts
                .iter()
                .map(|p| DVec3::new(um(p.1 * um_per_px), um(p.2 * um_per_px), 0.0))
                .collect();
            let m = measured(measure(&t, &p, &opts).unwrap());
            let r = reference[id];
            let got = [m.vsl_um_s, m.vcl_um_s, m.vap_um_s];
            for k in 0..3 {
                max_err[k] = max_err[k].max((got[k] - r[k]).abs());
            }
            // The default convention (real time stamps) differs where frames were skipped.
            let m_ts = measured(
                measure(
                    &t,
                    &p,
                    &CasaOptions {
                        time_base: TimeBase::Timestamps,
                        ..opts.clone()
                    },
                )
                .unwrap(),
            );
            if m.vcl_um_s > 0.0 {
                max_gap_effect = max_gap_effect.max(1.0 - m_ts.vcl_um_s / m.vcl_um_s);
            }
            count += 1;
        }
    }
    println!(
        "real tracks: {count}; max |Δ| VSL {:.2e}, VCL {:.2e}, VAP {:.2e} µm/s; \
         time-stamp convention lowers VCL by up to {:.1} %",
        max_err[0],
        max_err[1],
        max_err[2],
        100.0 * max_gap_effect
    );
    assert_eq!(count, 990);
    // The peer rounds to 3 decimals: its values are within 5e-4 of the exact ones.
    for (k, name) in ["VSL", "VCL", "VAP"].iter().enumerate() {
        assert!(
            max_err[k] <= 5.0001e-4,
            "{name}: max |Δ| = {} µm/s",
            max_err[k]
        );
    }
}

/// Overflowing coordinates or time steps below round-off give an error, never a grade; a
/// resampling rate or smoothing window that implies unbounded work is refused up front.
#[test]
fn non_finite_speeds_are_errors_and_work_is_bounded() {
    let opts = CasaOptions::default();
    let n = 30;
    let t: Vec<f64> = (0..n).map(|i| i as f64 / 60.0).collect();
    let wild: Vec<DVec3> = (0..n)
        .map(|i| DVec3::new(if i % 2 == 0 { 1e308 } else { -1e308 }, 0.0, 0.0))
        .collect();
    match measure(&t, &wild, &opts) {
        Err(spermsim::Error::Numerical { why, .. }) => assert!(why.contains("VCL"), "{why}"),
        other => panic!("expected an error, got {other:?}"),
    }
    let tiny: Vec<f64> = (0..n).map(|i| i as f64 * 1e-320).collect();
    let walk: Vec<DVec3> = (0..n)
        .map(|i| DVec3::new(i as f64 * 1e-6, 0.0, 0.0))
        .collect();
    assert!(measure(&tiny, &walk, &opts).is_err());
    // A still track is immotile, not an error.
    let still = vec![DVec3::ZERO; n];
    let m = measure(&t, &still, &opts).unwrap();
    assert_eq!(m.measured().unwrap().grade, WhoGrade::Immotile);
    let e = resample(&t, &walk, 1e12).unwrap_err().to_string();
    assert!(e.contains("would need") && e.contains("frames"), "{e}");
    let big = CasaOptions {
        smoothing_points: 5000,
        ..CasaOptions::default()
    };
    assert!(big.validate().is_err());
}
