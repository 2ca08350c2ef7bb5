//! Sliding-force curvature control (`Dynein::SlidingControl`, Brokaw 1971): the distal-integral
//! active moment, its wiring into the rod, the self-organised base → tip wave of preset A and
//! its `[beat]` configuration (docs/mechanics.md, "Sliding-force curvature control").

use spermsim::mechanics::{
    distal_moment, limit_cycle, Base, CycleOptions, Drag, Dynein, ElastohydrodynamicParams,
    Feedback, Filament, HeadDrag, LimitCycle, RodConfig, Simulation, StepOptions,
    DEFAULT_CURVATURE_CONTROL, DEFAULT_LOCAL_CURVATURE_CONTROL, DEFAULT_SLIDING_CONTROL,
};
use spermsim::morphology::preset;
use spermsim::scenario::{
    build_model, load_response, markdown_table, BeatConfig, LoadResponseOptions,
};
use spermsim::units::SALINE_VISCOSITY_PA_S;

const N: usize = 100;

#[test]
fn distal_moment_is_the_hand_computed_distal_sum() {
    // f₀(2p − 1)Δs = 2·(1, −1, ½, 0)·½ = (1, −1, ½, 0); sums from each joint to the tip.
    let mut ma = [f64::NAN; 4];
    distal_moment(2.0, 0.5, &[1.0, 0.0, 0.75, 0.5], &mut ma);
    assert_eq!(ma, [0.5, -0.5, 0.5, 0.0]);
    // Uniform activity: m_a(s_j) = f₀(L − s_j), zero beyond the tip.
    let mut ma = [0.0; 5];
    distal_moment(3.0, 0.25, &[1.0; 5], &mut ma);
    assert_eq!(ma, [3.75, 3.0, 2.25, 1.5, 0.75]);
}

/// A clamped rod whose motors are frozen (τ_a ≫ the run) relaxes to the state of zero internal
/// moment, EI κ_j = m_a(s_j) at every joint: the rod really carries the distal sum of the
/// sliding moments (and not the local one).
#[test]
fn clamped_rod_with_frozen_motors_bends_to_the_distal_moment() {
    let (l, n, ei) = (20e-6, 20, 1e-21);
    let drag = Drag {
        normal_pa_s: 2e-3,
        tangential_pa_s: 1e-3,
    };
    let f0 = 2e-12;
    let cfg = RodConfig {
        filament: Filament::uniform(l, n, ei, drag).unwrap(),
        base: Base::clamped(),
        dynein: Dynein::SlidingControl {
            moment_per_length_n: f0,
            threshold_per_m: 1e5,
            time_constant_s: 1e9,
            steepness: 8.0,
        },
        tip_force_n: [0.0, 0.0],
    };
    let p: Vec<f64> = (0..n).map(|k| 0.5 + 0.4 * (0.7 * k as f64).sin()).collect();
    let mut sim = Simulation::new(&cfg, &vec![0.0; n], Some(&p), StepOptions::default()).unwrap();
    // τ = ζL⁴/EI = 0.32 s; the slowest mode decays at ≈ 12.4/τ: 1 s is e^-39.
    sim.advance_to(1.0).unwrap();
    let st = sim.state();
    let mut ma = vec![0.0; n];
    distal_moment(f0, l / n as f64, &st.activity, &mut ma);
    let scale = ma.iter().fold(0.0f64, |a, m| a.max(m.abs()));
    let err = (0..n)
        .map(|j| (ei * st.curvature_per_m[j] - ma[j]).abs() / scale)
        .fold(0.0, f64::max);
    let drift = (0..n)
        .map(|k| (st.activity[k] - p[k]).abs())
        .fold(0.0, f64::max);
    println!("max |EIκ − m_a| / max|m_a| = {err:.2e}, activity drift {drift:.1e}");
    assert!(drift < 1e-8, "motors moved: {drift}");
    assert!(err < 1e-4, "EI κ ≠ distal moment: {err:e}");
    // The local law with m₀ = f₀L would give EI κ_j = f₀L(2p_j − 1): not this shape.
    let local_err = (0..n)
        .map(|j| (ei * st.curvature_per_m[j] - f0 * l * (2.0 * p[j] - 1.0)).abs() / scale)
        .fold(0.0, f64::max);
    assert!(local_err > 0.1, "{local_err}");
}

fn cycle(dynein: Dynein, mu: f64, angles: &[f64], activity: &[f64]) -> LimitCycle {
    let cell = preset("A").unwrap().cell;
    let head = HeadDrag::from_head_surface(&cell, mu).unwrap();
    let cfg = RodConfig::for_cell(&cell, N, mu, head, dynein).unwrap();
    let c = limit_cycle(&cfg, angles, Some(activity), &CycleOptions::default()).unwrap();
    println!(
        "µ {mu:.3e}: f {:.4} Hz, amplitude {:.3} µm, tip {:.4} µm, λ {:.2} µm, speed {:.2} µm/s, \
         spread {:.1e}, base → tip {}, {:?}",
        c.frequency_hz(),
        c.amplitude_m * 1e6,
        c.tip_amplitude_m * 1e6,
        c.wavelength_m * 1e6,
        c.speed_m_s * 1e6,
        c.period_spread,
        c.travels_base_to_tip(),
        c.warnings
    );
    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
    c
}

/// The default curvature control (sliding force) for preset A free swimming with its real
/// head: from two different starts the same limit cycle (frequency and amplitude within 1 %),
/// a wave travelling base → tip at 15–25 Hz with λ in 30–80 µm swimming at 20–60 µm/s, and a
/// frequency that falls at twice the viscosity. The three runs go in parallel.
#[test]
fn sliding_control_beats_base_to_tip_on_a_unique_limit_cycle() {
    assert_eq!(DEFAULT_CURVATURE_CONTROL, DEFAULT_SLIDING_CONTROL);
    // The library's start (the load table's and the [beat] build's), and a different one.
    let (a1, p1) = spermsim::mechanics::config::initial_perturbation(N);
    let a2: Vec<f64> = (0..N).map(|k| -0.02 * k as f64 / N as f64).collect();
    let p2: Vec<f64> = vec![0.3; N];
    let mu = SALINE_VISCOSITY_PA_S;
    let d = DEFAULT_CURVATURE_CONTROL;
    let (c1, c2, c3) = std::thread::scope(|s| {
        let h1 = s.spawn(|| cycle(d, mu, &a1, &p1));
        let h2 = s.spawn(|| cycle(d, mu, &a2, &p2));
        let c3 = cycle(d, 2.0 * mu, &a1, &p1);
        (h1.join().unwrap(), h2.join().unwrap(), c3)
    });
    let (f1, f2, f3) = (c1.frequency_hz(), c2.frequency_hz(), c3.frequency_hz());
    assert!((f1 / f2 - 1.0).abs() < 0.01, "frequencies {f1} vs {f2}");
    assert!(
        (c1.tip_amplitude_m / c2.tip_amplitude_m - 1.0).abs() < 0.01,
        "amplitudes {} vs {}",
        c1.tip_amplitude_m,
        c2.tip_amplitude_m
    );
    for c in [&c1, &c2, &c3] {
        assert!(c.travels_base_to_tip(), "slope {}", c.phase_slope_rad_per_m);
    }
    assert!((15.0..25.0).contains(&f1), "frequency {f1}");
    let lambda = c1.wavelength_m * 1e6;
    assert!((30.0..80.0).contains(&lambda), "wavelength {lambda} µm");
    let speed = c1.speed_m_s * 1e6;
    assert!((20.0..60.0).contains(&speed), "speed {speed} µm/s");
    assert!(
        f3 < 0.9 * f1,
        "frequency must fall with viscosity: {f1} → {f3}"
    );
}

#[test]
fn feedback_key_selects_the_law_and_errors_name_keys() {
    let parse = |extra: &str| -> BeatConfig {
        toml::from_str(&format!("model = \"elastohydrodynamic\"\n{extra}")).unwrap()
    };
    let params = |c: &BeatConfig| match c {
        BeatConfig::Elastohydrodynamic(p) => p.clone(),
        other => panic!("{other:?}"),
    };
    // Defaults: sliding feedback with its calibration; "local" gives the first calibration.
    let p = params(&parse(""));
    assert_eq!(p.feedback, None);
    assert_eq!(p.dynein().unwrap(), DEFAULT_SLIDING_CONTROL);
    let p = params(&parse("feedback = \"sliding\"\n"));
    assert_eq!(p.feedback, Some(Feedback::Sliding));
    assert_eq!(p.dynein().unwrap(), DEFAULT_SLIDING_CONTROL);
    let p = params(&parse("feedback = \"local\"\n"));
    assert_eq!(p.dynein().unwrap(), DEFAULT_LOCAL_CURVATURE_CONTROL);
    // Given values are converted: 5 pN = 5e-12 N; 0.03 /µm; 2 ms; β = 6.
    let p = params(&parse(
        "sliding_force_pn = 5.0\nthreshold_per_um = 0.03\ntime_constant_ms = 2.0\nsteepness = 6.0\n",
    ));
    match p.dynein().unwrap() {
        Dynein::SlidingControl {
            moment_per_length_n,
            threshold_per_m,
            time_constant_s,
            steepness,
        } => {
            assert!((moment_per_length_n / 5e-12 - 1.0).abs() < 1e-14);
            assert!((threshold_per_m / 3e4 - 1.0).abs() < 1e-14);
            assert!((time_constant_s / 2e-3 - 1.0).abs() < 1e-14);
            assert_eq!(steepness, 6.0);
        }
        other => panic!("{other:?}"),
    }
    let _ = ElastohydrodynamicParams::default();
    // An unknown feedback value is a parse error that shows the key and the value.
    let e = toml::from_str::<BeatConfig>("model = \"elastohydrodynamic\"\nfeedback = \"both\"\n")
        .unwrap_err()
        .to_string();
    println!("{e}");
    assert!(e.contains("feedback") && e.contains("both"), "{e}");
    // Keys of the other law or mode: errors naming the key.
    let cell = preset("A").unwrap().cell;
    for (extra, key) in [
        ("active_moment_pn_um = 200.0\n", "beat.active_moment_pn_um"),
        (
            "feedback = \"local\"\nsliding_force_pn = 8.0\n",
            "beat.sliding_force_pn",
        ),
        (
            "control = \"prescribed\"\nfeedback = \"local\"\n",
            "beat.feedback",
        ),
        (
            "control = \"prescribed\"\nsliding_force_pn = 8.0\n",
            "beat.sliding_force_pn",
        ),
        ("sliding_force_pn = -1.0\n", "beat.sliding_force_pn"),
    ] {
        let e = build_model(&cell, &parse(extra)).err().unwrap().to_string();
        println!("{e}");
        assert!(e.contains(key), "{extra}: {e}");
    }
}

/// A flagellum at rest is a row without a beat in the load-response table, not an error and
/// not a "beat" of the stepper's noise: a passive rod kicked off straight only relaxes.
#[test]
fn a_rod_at_rest_is_a_row_without_a_beat() {
    let cell = preset("O").unwrap().cell;
    let opts = LoadResponseOptions {
        dynein: Dynein::Passive,
        segments: 20,
        cycle: CycleOptions {
            settle_s: 0.1,
            max_probe_s: 0.4,
            ..CycleOptions::default()
        },
        ..LoadResponseOptions::default()
    };
    let rows = load_response(&[("O".into(), cell)], &[1.0], &opts).unwrap();
    assert_eq!(rows.len(), 1);
    let r = &rows[0];
    assert!(r.frequency_hz.is_nan() && r.speed_um_s.is_nan(), "{r:?}");
    assert!(
        r.warnings[0].contains("no sustained oscillation"),
        "{:?}",
        r.warnings
    );
    let table = markdown_table(&rows);
    assert!(
        table.contains("| O | ×1 | — |") && table.contains("no beat"),
        "{table}"
    );
    // Every line of the table has the header's cells (the note column included), so a
    // Markdown renderer does not drop the reason.
    let cells = |l: &str| l.matches('|').count();
    let header = cells(table.lines().next().unwrap());
    assert!(table.lines().all(|l| cells(l) == header), "{table}");
}
