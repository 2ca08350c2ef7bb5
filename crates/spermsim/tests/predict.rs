//! Verification of the long-term predictions (docs/prediction.md): the screw against direct integration,
//! the polynomial fit against polynomial paths, the population against the exact statistics of
//! rotational diffusion, and reproducibility.

use glam::{DQuat, DVec3};
use spermsim::beat::{BeatModel, SwitchPointParams};
use spermsim::hydro::{exact_ellipsoid, Rft, RftCoefficients};
use spermsim::morphology::preset;
use spermsim::predict::population::thermal_rotational_diffusion_rad2_s;
use spermsim::predict::{
    cell_seed, compose_periods, direct_simulation, simulate_population, DirectOptions, NoiseModel,
    PolyFit, PopulationParams, WaveformGrid,
};
use spermsim::scenario::{build_model, BeatConfig};
use spermsim::swim::{Mode, Pose, RunParams, Screw, Swimmer};
use spermsim::Error;

/// Preset A with the switch-point beat (twisted: the head rolls, so the path is a genuine
/// helix), RFT flagellum and the exact ellipsoid head; `reverse_to_principal` = 1 is a
/// symmetric beat.
fn preset_a(reverse_to_principal: f64) -> (Box<dyn BeatModel>, Rft, spermsim::CellParams) {
    let cell = preset("A").unwrap().cell;
    let cfg = BeatConfig::SwitchPoint(SwitchPointParams {
        reverse_to_principal,
        ..SwitchPointParams::default()
    });
    let beat = build_model(&cell, &cfg).unwrap();
    let head = exact_ellipsoid(DVec3::new(2.1e-6, 1.425e-6, 0.75e-6), 1e-3).unwrap();
    let rft = Rft::new(RftCoefficients::default(), 1e-3, head).unwrap();
    (beat, rft, cell)
}

fn start() -> Pose {
    Pose {
        position: DVec3::new(1e-6, -2e-6, 0.5e-6),
        orientation: DQuat::from_axis_angle(DVec3::new(0.3, 1.0, -0.2).normalize(), 0.4),
    }
}

/// Per-period displacement of `sw` with `steps` RK4 steps per period (Swimmer::run).
fn per_period(sw: &Swimmer<'_>, period: f64, steps: usize) -> Pose {
    sw.run(
        &RunParams {
            duration_s: period,
            steps_per_period: steps,
            initial_orientation: DQuat::IDENTITY,
        },
        &mut |_| {},
    )
    .unwrap()
    .per_period
}

/// Final pose of the direct integration of `periods` periods from `p0`.
fn direct_end(sw: &Swimmer<'_>, p0: &Pose, period: f64, periods: usize, steps: usize) -> Pose {
    let opts = DirectOptions {
        steps_per_period: steps,
        sample_interval_s: 1.0,
    };
    let duration = periods as f64 * period;
    let mut calls = 0;
    let path = direct_simulation(sw, p0, duration, &opts, &mut |_| calls += 1).unwrap();
    assert_eq!(path.steps, steps * periods);
    assert_eq!(path.evaluations, 1 + 2 * path.steps);
    assert!(calls > 10);
    assert!((path.t_s.last().unwrap() - duration).abs() < 1e-12 * duration);
    assert_eq!(path.t_s.len(), path.poses.len());
    assert_eq!(path.t_s[0], 0.0);
    *path.poses.last().unwrap()
}

#[test]
fn screw_composition_reproduces_direct_simulation_over_100_periods() {
    let (beat, rft, cell) = preset_a(1.0);
    let r = |s: f64| cell.tail_radius_m(s);
    let sw = Swimmer::new(beat.as_ref(), &rft, r, DVec3::ZERO, Mode::Free).unwrap();
    let period = beat.period().unwrap();
    let p0 = start();
    // (b): the screw of the lab motion from p0 with the swimmer's 100 steps per period.
    let g100 = per_period(&sw, period, 100);
    let screw = Screw::new(&p0, &g100, period);
    let composed = screw.pose_after(&p0, 100.0);
    let power = p0.compose(&g100.power(100));
    assert!((power.position - composed.position).length() < 1e-12);
    println!(
        "helix: radius {:.3} µm, pitch {:.4} µm/period, {:.4} rad/period, {:.2} µm/s",
        screw.radius_m * 1e6,
        screw.pitch_m * 1e6,
        screw.angle_per_period_rad,
        screw.progression_speed_m_s * 1e6
    );
    assert!(
        screw.angle_per_period_rad.abs() > 1.0 && screw.radius_m > 1e-7,
        "the path must be a genuine helix"
    );
    // (c): direct integration, 128 steps per period (64 fails the orientation bound, below).
    let travelled = (composed.position - p0.position).length();
    let d128 = direct_end(&sw, &p0, period, 100, 128);
    let rel = (d128.position - composed.position).length() / travelled;
    let turn = d128.orientation.angle_between(composed.orientation);
    println!(
        "100 periods, travelled {:.2} µm: screw (100 steps/period) vs direct (128): position \
         {rel:.2e} relative, orientation {turn:.2e} rad",
        travelled * 1e6
    );
    assert!(travelled > 100e-6, "travelled {travelled:e} m");
    assert!(rel < 1e-6, "{rel:e}");
    assert!(turn < 1e-6, "{turn:e}");

    // RK4 order: against a fine composition (1600 steps/period) the direct error falls ~h⁴.
    let reference = p0.compose(&per_period(&sw, period, 1600).power(100));
    let err = |p: Pose| {
        (
            (p.position - reference.position).length() / travelled,
            p.orientation.angle_between(reference.orientation),
        )
    };
    let (e64, a64) = err(direct_end(&sw, &p0, period, 100, 64));
    let (e128, a128) = err(d128);
    let (e100, a100) = err(composed);
    println!(
        "against 1600 steps/period: direct 64 {e64:.2e} ({a64:.2e} rad), direct 128 {e128:.2e} \
         ({a128:.2e} rad), ratio {:.1}; screw at 100 steps {e100:.2e} ({a100:.2e} rad)",
        e64 / e128
    );
    assert!(e64 / e128 > 8.0, "RK4 order: ratio {}", e64 / e128);
    assert!(
        a64 / a128 > 8.0,
        "RK4 order (orientation): ratio {}",
        a64 / a128
    );
    assert!(e64 < 1e-6 && e128 < 1e-7 && e100 < 1e-7);
}

/// The beat with reverse/principal `r` and principal ↔ reverse switch width `w`.
fn preset_a_switch(r: f64, w: f64) -> (Box<dyn BeatModel>, Rft, spermsim::CellParams) {
    let cell = preset("A").unwrap().cell;
    let cfg = BeatConfig::SwitchPoint(SwitchPointParams {
        reverse_to_principal: r,
        switch_width: w,
        ..SwitchPointParams::default()
    });
    let beat = build_model(&cell, &cfg).unwrap();
    let head = exact_ellipsoid(DVec3::new(2.1e-6, 1.425e-6, 0.75e-6), 1e-3).unwrap();
    let rft = Rft::new(RftCoefficients::default(), 1e-3, head).unwrap();
    (beat, rft, cell)
}

#[test]
fn asymmetric_beat_is_fourth_order_with_the_smooth_switch_first_order_with_the_sharp_one() {
    // With a sharp switch (width 0) a dynein node's curvature scale jumps from the principal to
    // the reverse value where its activation changes sign: κ is continuous but ∂tκ jumps, so
    // (U, Ω) jump ~200 times per period and RK4 drops to first order. The default smooth switch
    // (width 0.2) restores fourth order, and the screw composition reproduces the direct check
    // over 100 periods to 1e-6 on the study's own default beat.
    for (w, lo, hi) in [(0.0, 1.5, 3.0), (0.2, 8.0, 40.0)] {
        let (beat, rft, cell) = preset_a_switch(0.9, w);
        let r = |s: f64| cell.tail_radius_m(s);
        let sw = Swimmer::new(beat.as_ref(), &rft, r, DVec3::ZERO, Mode::Free).unwrap();
        let period = beat.period().unwrap();
        let p0 = Pose::IDENTITY;
        let end = |steps: usize| p0.compose(&per_period(&sw, period, steps).power(100));
        let (e100, e200, e400, e800) = (end(100), end(200), end(400), end(800));
        let travelled = e800.position.length();
        let d = |a: Pose, b: Pose| (a.position - b.position).length() / travelled;
        // Successive differences fall by 2^p per doubling for order p.
        let ratio = d(e200, e400) / d(e400, e800);
        let direct = direct_end(&sw, &p0, period, 100, 128);
        println!(
            "switch width {w}: successive differences 100→200→400→800 steps: {:.2e} {:.2e} {:.2e} \
             (ratio {ratio:.2}); screw (100) vs direct (128): {:.2e} relative, {:.2e} rad",
            d(e100, e200),
            d(e200, e400),
            d(e400, e800),
            d(e100, direct),
            e100.orientation.angle_between(direct.orientation)
        );
        assert!(ratio > lo && ratio < hi, "width {w}: ratio {ratio}");
        if w > 0.0 {
            assert!(d(e100, direct) < 1e-6, "{}", d(e100, direct));
            assert!(e100.orientation.angle_between(direct.orientation) < 1e-5);
        } else {
            assert!(d(e100, direct) < 2e-3);
        }
    }
}

#[test]
fn direct_simulation_rejects_bad_input() {
    let (beat, rft, cell) = preset_a(1.0);
    let r = |s: f64| cell.tail_radius_m(s);
    let free = Swimmer::new(beat.as_ref(), &rft, r, DVec3::ZERO, Mode::Free).unwrap();
    let p0 = Pose::IDENTITY;
    let opts = DirectOptions::default();
    let field = |e: Error| match e {
        Error::InvalidParameter { field, .. } => field,
        other => panic!("unexpected {other:?}"),
    };
    let e = direct_simulation(&free, &p0, -1.0, &opts, &mut |_| {}).unwrap_err();
    assert_eq!(field(e), "predict.duration_s");
    let bad = DirectOptions {
        steps_per_period: 2,
        ..opts
    };
    let e = direct_simulation(&free, &p0, 1.0, &bad, &mut |_| {}).unwrap_err();
    assert_eq!(field(e), "predict.direct.steps_per_period");
    let fixed = Swimmer::new(beat.as_ref(), &rft, r, DVec3::ZERO, Mode::Fixed).unwrap();
    let e = direct_simulation(&fixed, &p0, 1.0, &opts, &mut |_| {}).unwrap_err();
    assert!(matches!(e, Error::Unsupported(_)));
}

/// A path whose coordinates are polynomials of degree `d` in t (m), far from trivial.
fn poly_path(t: f64, d: usize) -> DVec3 {
    let c = [
        [3e-6, 3.1e-5, -2e-6, 4e-7, -3e-8],
        [-1e-6, 2e-6, 5e-7, -6e-8, 2e-9],
        [2e-6, -1e-6, 8e-8, 1.5e-8, 1e-9],
    ];
    let e = |k: usize| (0..=d).rev().fold(0.0, |acc, i| acc * t + c[k][i]);
    DVec3::new(e(0), e(1), e(2))
}

#[test]
fn polynomial_fit_reproduces_polynomial_paths_and_extrapolates() {
    for d in [3usize, 4] {
        // 17 s window (as the study), 200 samples; extrapolate to 50 windows.
        let t: Vec<f64> = (0..200).map(|i| 17.0 * i as f64 / 199.0).collect();
        let x: Vec<DVec3> = t.iter().map(|&t| poly_path(t, d)).collect();
        let fit = PolyFit::fit(&t, &x, d).unwrap();
        assert_eq!(fit.coefficients[0].len(), d + 1);
        let mut worst = 0.0_f64;
        for k in 0..=500 {
            let tt = 17.0 * 50.0 * k as f64 / 500.0;
            let exact = poly_path(tt, d);
            worst = worst.max((fit.eval(tt) - exact).length() / exact.length());
        }
        println!(
            "degree {d}: rms residual {:.2e} m, worst relative error to 50× the window {worst:.2e}",
            fit.rms_residual_m
        );
        assert!(worst < 1e-9, "degree {d}: {worst:e}");
        assert!(fit.rms_residual_m < 1e-18, "{:e}", fit.rms_residual_m);
        // Velocity is the derivative.
        let h = 1e-4;
        let fd = (poly_path(30.0 + h, d) - poly_path(30.0 - h, d)) / (2.0 * h);
        assert!((fit.velocity(30.0) - fd).length() < 1e-6 * fd.length());
    }
    // Least squares, not interpolation: a cubic fit of a quartic leaves a residual.
    let t: Vec<f64> = (0..200).map(|i| 17.0 * i as f64 / 199.0).collect();
    let x: Vec<DVec3> = t.iter().map(|&t| poly_path(t, 4)).collect();
    assert!(PolyFit::fit(&t, &x, 3).unwrap().rms_residual_m > 1e-7);
}

#[test]
fn polynomial_fit_is_well_conditioned_in_scaled_time() {
    // Degree 6 over 0..17 s at 100 samples per 20 Hz period (34 000 samples): a naive
    // Vandermonde in t spans 17⁶ ≈ 2.4e7 and its normal equations would lose ~15 digits.
    let n = 34_001;
    let coef = [1e-6, 3e-5, -4e-6, 5e-7, -3e-8, 8e-10, -7e-12];
    let f = |t: f64| coef.iter().rev().fold(0.0, |acc, c| acc * t + c);
    let t: Vec<f64> = (0..n).map(|i| 17.0 * i as f64 / (n - 1) as f64).collect();
    let x: Vec<DVec3> = t
        .iter()
        .map(|&t| DVec3::new(f(t), -2.0 * f(t), 0.5 * f(t) + 1e-6))
        .collect();
    let fit = PolyFit::fit(&t, &x, 6).unwrap();
    let mut worst = 0.0_f64;
    for k in 0..=100 {
        let tt = 17.0 * k as f64 / 100.0;
        let exact = DVec3::new(f(tt), -2.0 * f(tt), 0.5 * f(tt) + 1e-6);
        worst = worst.max((fit.eval(tt) - exact).length() / exact.length());
    }
    println!("degree 6, 34 001 samples over 17 s: worst relative error {worst:.2e}");
    assert!(worst < 1e-10, "{worst:e}");
}

#[test]
fn polynomial_fit_rejects_bad_input() {
    let t = [0.0, 1.0, 2.0, 3.0];
    let x = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
    let field = |e: Error| match e {
        Error::InvalidParameter { field, .. } => field,
        other => panic!("unexpected {other:?}"),
    };
    assert_eq!(
        field(PolyFit::fit(&t, &x, 4).unwrap_err()),
        "predict.degree"
    );
    assert_eq!(
        field(PolyFit::fit(&t, &x, 99).unwrap_err()),
        "predict.degree"
    );
    assert!(PolyFit::fit(&t, &x, 3).is_ok());
    assert_eq!(
        field(PolyFit::fit(&t, &x[..3], 1).unwrap_err()),
        "predict.samples"
    );
    let mut nan = x;
    nan[2].y = f64::NAN;
    assert_eq!(
        PolyFit::fit(&t, &nan, 1).unwrap_err(),
        Error::InvalidData {
            line: 3,
            why: "non-finite sample for the polynomial fit: t = 2 s, x = DVec3(0.0, NaN, 0.0) m"
                .into()
        }
    );
    // Duplicate times: only two distinct times for a quadratic.
    let td = [0.0, 0.0, 1.0, 1.0];
    assert!(matches!(
        PolyFit::fit(&td, &x, 2).unwrap_err(),
        Error::Numerical { .. }
    ));
}

/// A helical per-period displacement (a little rotation about a skew axis and a step forward).
fn helical_g() -> Pose {
    Pose {
        position: DVec3::new(1.5e-6, 0.2e-6, -0.1e-6),
        orientation: DQuat::from_axis_angle(DVec3::new(1.0, 0.2, 0.1).normalize(), 0.05),
    }
}

/// A grid whose displacement depends smoothly on (a, b): the step scales with a, the turn with b.
fn toy_grid() -> WaveformGrid {
    let per = |a: f64, b: f64| -> spermsim::Result<(Pose, f64)> {
        let g = helical_g();
        Ok((
            Pose {
                position: g.position * a,
                orientation: g.orientation
                    * DQuat::from_axis_angle(
                        DVec3::new(0.0, 0.3, 1.0).normalize(),
                        b + 0.3 * (a - 1.0),
                    ),
            },
            0.05,
        ))
    };
    WaveformGrid::tabulate(&[0.8, 1.0, 1.2], &[-0.1, 0.0, 0.1], &per).unwrap()
}

fn params(cells: usize, seed: u64, noise: NoiseModel) -> PopulationParams {
    PopulationParams {
        cells,
        seed,
        model_index: 3,
        duration_s: 10.0,
        sample_interval_s: 1.0,
        noise,
        start: start(),
    }
}

#[test]
fn population_is_reproducible_whatever_the_threads_and_seeded() {
    let grid = toy_grid();
    let p = params(40, 7, NoiseModel::default());
    let run = |threads: usize, p: &PopulationParams| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| simulate_population(&grid, p).unwrap())
    };
    let one = run(1, &p);
    let two = run(2, &p);
    assert_eq!(one.len(), 40);
    for (a, b) in one.iter().zip(&two) {
        assert_eq!(a.index, b.index);
        assert_eq!(a.t_s, b.t_s);
        assert_eq!(a.positions_m, b.positions_m);
        assert_eq!(a.final_orientation, b.final_orientation);
        assert_eq!(a.amplitude_factor.to_bits(), b.amplitude_factor.to_bits());
    }
    assert!(one.iter().enumerate().all(|(i, c)| c.index == i));
    // Samples at whole periods nearest to 0, 1, …, 10 s.
    assert_eq!(one[0].t_s.len(), 11);
    assert!((one[0].t_s[10] - 10.0).abs() < 1e-12);
    // Another seed, or another model, gives other cells; the noise spreads the paths.
    let other = run(2, &PopulationParams { seed: 8, ..p });
    let model = run(
        2,
        &PopulationParams {
            model_index: 4,
            ..p
        },
    );
    for c in [&other, &model] {
        assert!(one
            .iter()
            .zip(c.iter())
            .all(|(a, b)| a.positions_m[10] != b.positions_m[10]));
    }
    let ends: Vec<DVec3> = one
        .iter()
        .map(|c| DVec3::from_array(*c.positions_m.last().unwrap()))
        .collect();
    let mean = ends.iter().copied().sum::<DVec3>() / ends.len() as f64;
    let spread = (ends
        .iter()
        .map(|e| (*e - mean).length_squared())
        .sum::<f64>()
        / ends.len() as f64)
        .sqrt();
    println!("40 cells, 10 s: end-point spread {:.2} µm", spread * 1e6);
    assert!(spread > 1e-6, "{spread:e}");
    // Cell factors have the stated spread (loosely, 40 cells).
    let a: Vec<f64> = one.iter().map(|c| c.amplitude_factor).collect();
    let ma = a.iter().sum::<f64>() / 40.0;
    let sa = (a.iter().map(|x| (x - ma).powi(2)).sum::<f64>() / 39.0).sqrt();
    assert!(
        (ma - 1.0).abs() < 0.05 && (sa - 0.1).abs() < 0.04,
        "{ma} {sa}"
    );
    // Seeds: distinct over cells and models, stable.
    assert_ne!(cell_seed(1, 0, 0), cell_seed(1, 0, 1));
    assert_ne!(cell_seed(1, 0, 1), cell_seed(1, 1, 0));
    assert_eq!(cell_seed(1, 2, 3), cell_seed(1, 2, 3));
}

#[test]
fn zero_noise_single_cell_equals_the_deterministic_path_bit_for_bit() {
    let g = helical_g();
    let p0 = start();
    let (t, x) = compose_periods(&p0, &g, 0.05, 10.0, 1.0);
    for grid in [WaveformGrid::single(g, 0.05), toy_grid()] {
        let cells = simulate_population(&grid, &params(1, 99, NoiseModel::none())).unwrap();
        assert_eq!(cells[0].t_s, t);
        assert_eq!(cells[0].positions_m, x);
        assert_eq!(cells[0].amplitude_factor, 1.0);
    }
    // And the composition is the screw motion.
    let screw = Screw::new(&p0, &g, 0.05);
    let exact = screw.pose_after(&p0, 200.0).position;
    assert!((DVec3::from_array(x[10]) - exact).length() < 1e-9 * exact.length());
    assert!(NoiseModel::none().is_zero() && !NoiseModel::default().is_zero());
}

#[test]
fn rotational_diffusion_decorrelates_the_heading_as_exp_minus_2dt() {
    // A straight swimmer: g = pure translation v T along body x. Heading e = q x̂.
    let (v, period, d) = (40e-6, 0.05, 0.2);
    let g = Pose {
        position: DVec3::new(v * period, 0.0, 0.0),
        orientation: DQuat::IDENTITY,
    };
    let grid = WaveformGrid::single(g, period);
    let noise = NoiseModel {
        rotational_diffusion_rad2_s: d,
        ..NoiseModel::none()
    };
    let n = 20_000;
    let t_end = 2.5;
    let p = PopulationParams {
        cells: n,
        seed: 2026,
        model_index: 0,
        duration_s: t_end,
        sample_interval_s: 0.25,
        noise,
        start: Pose::IDENTITY,
    };
    let cells = simulate_population(&grid, &p).unwrap();
    // Heading at the end from the final orientation; progress along x at the samples.
    let heading: Vec<f64> = cells
        .iter()
        .map(|c| {
            let [w, x, y, z] = c.final_orientation;
            (DQuat::from_xyzw(x, y, z, w) * DVec3::X).x
        })
        .collect();
    let stats = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
        (m, (var / v.len() as f64).sqrt())
    };
    let (mc, sc) = stats(&heading);
    let expected = (-2.0 * d * t_end).exp();
    println!(
        "⟨e(t)·e(0)⟩ at {t_end} s: {mc:.4} ± {sc:.4} (s.e.), exp(−2Dt) = {expected:.4}, \
         relative {:.3}",
        (mc - expected).abs() / expected
    );
    assert!((mc - expected).abs() < 0.05 * expected);
    assert!((mc - expected).abs() < 4.0 * sc);
    // Forward progress at every sample against v(1 − e^{−2Dt})/(2D).
    for (k, &t) in cells[0].t_s.iter().enumerate().skip(1) {
        let xs: Vec<f64> = cells.iter().map(|c| c.positions_m[k][0]).collect();
        let (mx, sx) = stats(&xs);
        let exact = v * (1.0 - (-2.0 * d * t).exp()) / (2.0 * d);
        // Discrete walk: displacement taken before each turn — exact mean v T Σ f^j.
        let s2 = 2.0 * d * period;
        let f = (1.0 + 2.0 * (1.0 - s2) * (-0.5 * s2).exp()) / 3.0;
        let kk = (t / period).round() as i32;
        let discrete = v * period * (1.0 - f.powi(kk)) / (1.0 - f);
        if k == 10 {
            println!(
                "⟨x⟩ at {t} s: {:.3} ± {:.3} µm, continuum {:.3} µm, discrete {:.3} µm",
                mx * 1e6,
                sx * 1e6,
                exact * 1e6,
                discrete * 1e6
            );
        }
        assert!(
            (mx - exact).abs() < 0.05 * exact,
            "t = {t}: {mx:e} vs {exact:e}"
        );
        assert!((mx - discrete).abs() < 4.0 * sx + 1e-12, "t = {t}");
    }
    // The paths spread: without noise every cell would end at x = v t.
    let x_end: Vec<f64> = cells.iter().map(|c| c.positions_m[10][0]).collect();
    assert!(x_end.iter().all(|&x| x <= v * t_end * (1.0 + 1e-12)));
    assert!(stats(&x_end).1 * (n as f64).sqrt() > 1e-6);
}

#[test]
fn thermal_rotational_diffusion_is_negligible() {
    let d = thermal_rotational_diffusion_rad2_s(55e-6, 0.5e-6, 1e-3, 310.0);
    println!("thermal rotational diffusion of a 55 µm cell: {d:.2e} rad²/s");
    assert!(d > 5e-5 && d < 2e-4, "{d:e}");
    assert!(d < 1e-2 * NoiseModel::default().rotational_diffusion_rad2_s);
}

#[test]
fn waveform_grid_interpolates_exactly_at_nodes_and_between_them() {
    let grid = toy_grid();
    for (i, &a) in grid.amplitudes.iter().enumerate() {
        for (j, &b) in grid.asymmetries.iter().enumerate() {
            let g = grid.displacement(a, b);
            let n = grid.node(i, j);
            assert_eq!(g.position.to_array(), n.position.to_array());
            assert_eq!(g.orientation.to_array(), n.orientation.to_array());
        }
    }
    // Midway between two nodes along each axis: in between, half the rotation from each.
    let pairs = [
        ((1.0, 0.0), (1.2, 0.0), (1.1, 0.0)),
        ((1.0, 0.0), (1.0, 0.1), (1.0, 0.05)),
    ];
    for ((a0, b0), (a1, b1), (am, bm)) in pairs {
        let (p, q, m) = (
            grid.displacement(a0, b0),
            grid.displacement(a1, b1),
            grid.displacement(am, bm),
        );
        for k in 0..3 {
            let (lo, hi) = (
                p.position[k].min(q.position[k]),
                p.position[k].max(q.position[k]),
            );
            assert!(m.position[k] >= lo && m.position[k] <= hi);
        }
        let (d0, d1) = (
            m.orientation.angle_between(p.orientation),
            m.orientation.angle_between(q.orientation),
        );
        let whole = p.orientation.angle_between(q.orientation);
        assert!(whole > 1e-3);
        assert!((d0 - 0.5 * whole).abs() < 1e-9 && (d1 - 0.5 * whole).abs() < 1e-9);
    }
    // Clamped outside the grid.
    let edge = grid.displacement(1.2, 0.1);
    assert_eq!(grid.displacement(5.0, 3.0).position, edge.position);
    // Tabulation errors.
    let per = |_: f64, _: f64| Ok((Pose::IDENTITY, 0.05));
    let field = |e: Error| match e {
        Error::InvalidParameter { field, .. } => field,
        other => panic!("unexpected {other:?}"),
    };
    let e = WaveformGrid::tabulate(&[0.9, 1.1], &[0.0], &per).unwrap_err();
    assert_eq!(field(e), "predict.grid.amplitudes");
    let e = WaveformGrid::tabulate(&[1.0], &[-0.1, 0.1], &per).unwrap_err();
    assert_eq!(field(e), "predict.grid.asymmetries");
    let e = WaveformGrid::tabulate(&[1.0, 0.9], &[0.0], &per).unwrap_err();
    assert_eq!(field(e), "predict.grid.amplitudes");
    let varying = |a: f64, _: f64| Ok((Pose::IDENTITY, 0.05 * a));
    let e = WaveformGrid::tabulate(&[1.0, 1.1], &[0.0], &varying).unwrap_err();
    assert_eq!(field(e), "predict.grid.period_s");
    let failing = |a: f64, _: f64| {
        if a > 1.0 {
            Err(Error::Unsupported("no beat".into()))
        } else {
            Ok((Pose::IDENTITY, 0.05))
        }
    };
    assert!(WaveformGrid::tabulate(&[1.0, 1.1], &[0.0], &failing).is_err());
}

#[test]
fn population_rejects_bad_input() {
    let grid = WaveformGrid::single(helical_g(), 0.05);
    let field = |p: PopulationParams| match simulate_population(&grid, &p).unwrap_err() {
        Error::InvalidParameter { field, .. } => field,
        other => panic!("unexpected {other:?}"),
    };
    let p = params(2, 1, NoiseModel::default());
    assert_eq!(
        field(PopulationParams { cells: 0, ..p }),
        "predict.population.cells"
    );
    assert_eq!(
        field(PopulationParams {
            duration_s: f64::NAN,
            ..p
        }),
        "predict.duration_s"
    );
    assert_eq!(
        field(PopulationParams {
            sample_interval_s: 0.0,
            ..p
        }),
        "predict.sample_interval_s"
    );
    let noise = NoiseModel {
        amplitude_cv_beat: -0.1,
        ..NoiseModel::default()
    };
    assert_eq!(
        field(PopulationParams { noise, ..p }),
        "noise.amplitude_cv_beat"
    );
    let noise = NoiseModel {
        rotational_diffusion_rad2_s: f64::INFINITY,
        ..NoiseModel::default()
    };
    assert_eq!(
        field(PopulationParams { noise, ..p }),
        "noise.rotational_diffusion_rad2_s"
    );
}
