//! Verification of the elastohydrodynamic rod (docs/mechanics.md lists the measured numbers).

use spermsim::mechanics::{
    limit_cycle, Base, CycleOptions, Drag, Dynein, Filament, HeadDrag, RodConfig, Simulation,
    StepOptions, DEFAULT_LOCAL_CURVATURE_CONTROL,
};
use std::f64::consts::PI;

const L: f64 = 50e-6;
const EI: f64 = 1e-21;
const CN: f64 = 2e-3;
const CT: f64 = 1e-3;
const N: usize = 100;

fn drag() -> Drag {
    Drag {
        normal_pa_s: CN,
        tangential_pa_s: CT,
    }
}

fn filament(ei: f64) -> Filament {
    Filament::uniform(L, N, ei, drag()).unwrap()
}

fn tight() -> StepOptions {
    StepOptions {
        rtol: 1e-7,
        atol: 1e-11,
        max_step_s: 1.0,
        initial_step_s: 1e-7,
    }
}

/// Relaxation time τ = ζL⁴/EI of the uniform test rod (s).
fn tau() -> f64 {
    CN * L.powi(4) / EI
}

/// Clamped–free beam mode n: φ(x) = cosh βx − cos βx − σ(sinh βx − sin βx), x = s/L;
/// returns φ'(x) (slope per unit x).
fn mode_slope(beta: f64, x: f64) -> f64 {
    let sigma = (beta.cosh() + beta.cos()) / (beta.sinh() + beta.sin());
    beta * (beta * x).sinh() + beta * (beta * x).sin()
        - sigma * (beta * (beta * x).cosh() - beta * (beta * x).cos())
}

fn mode_angles(beta: f64, eps: f64) -> Vec<f64> {
    (0..N)
        .map(|k| eps * mode_slope(beta, (k as f64 + 0.5) / N as f64))
        .collect()
}

fn tip_y(sim: &Simulation) -> f64 {
    *sim.state().nodes_m.last().map(|p| &p[1]).unwrap()
}

/// Decay (or growth) rate of the tip deflection between t1 and t2 (s⁻¹).
fn rate(sim: &mut Simulation, t1: f64, t2: f64) -> f64 {
    sim.advance_to(t1).unwrap();
    let y1 = sim.state_at(t1).nodes_m[N][1];
    sim.advance_to(t2).unwrap();
    let y2 = sim.state_at(t2).nodes_m[N][1];
    (y2 / y1).ln() / (t2 - t1)
}

#[test]
fn passive_relaxation_matches_clamped_free_modes() {
    // Linear theory: ζ y_t = −EI y_ssss, rates σ_n = EI β_n⁴/(ζ L⁴).
    for (beta, name) in [(1.875_104_068_7, "mode 1"), (4.694_091_132_9, "mode 2")] {
        let cfg = RodConfig {
            filament: filament(EI),
            base: Base::clamped(),
            dynein: Dynein::Passive,
            tip_force_n: [0.0, 0.0],
        };
        let mut sim = Simulation::new(&cfg, &mode_angles(beta, 1e-4), None, tight()).unwrap();
        let sigma = beta.powi(4) / tau();
        let measured = -rate(&mut sim, 0.3 / sigma, 2.0 / sigma);
        let err = measured / sigma - 1.0;
        println!("{name}: σ = {sigma:.4e} s⁻¹, measured {measured:.4e}, error {err:+.3e}");
        assert!(err.abs() < 0.02, "{name}: relative error {err}");
        assert!(tip_y(&sim).abs() < 1e-4 * L);
    }
}

#[test]
fn euler_buckling_at_the_clamped_free_critical_load() {
    let pc = PI * PI * EI / (4.0 * L * L);
    let sigma1 = 1.875_104_068_7f64.powi(4) / tau();
    let mut rates = Vec::new();
    for f in [0.97, 1.03] {
        let cfg = RodConfig {
            filament: filament(EI),
            base: Base::clamped(),
            dynein: Dynein::Passive,
            tip_force_n: [-f * pc, 0.0],
        };
        let mut sim =
            Simulation::new(&cfg, &mode_angles(1.875_104_068_7, 1e-5), None, tight()).unwrap();
        rates.push(rate(&mut sim, 0.5 / sigma1, 3.0 / sigma1));
    }
    println!(
        "growth rates at 0.97, 1.03 Pc: {:?} (σ1 = {sigma1:.3e})",
        rates
    );
    assert!(rates[0] < 0.0, "below Pc the straight rod must be stable");
    assert!(rates[1] > 0.0, "above Pc the straight rod must buckle");
    let f_star = 0.97 + 0.06 * (-rates[0]) / (rates[1] - rates[0]);
    println!("critical load / (π²EI/4L²) = {f_star:.5}");
    assert!((f_star - 1.0).abs() < 0.02, "critical load ratio {f_star}");
}

/// Closed-form envelope |h(s)| of the clamped-angle, heaved end (Wiggins & Goldstein 1998):
/// h'''' = −i h/ℓ⁴ with h(0) = a, h'(0) = 0, h''(L) = h'''(L) = 0 (time factor e^{iωt}).
fn machin_envelope(sp: f64, a: f64, x: &[f64]) -> Vec<f64> {
    type C = (f64, f64);
    let mul = |p: C, q: C| (p.0 * q.0 - p.1 * q.1, p.0 * q.1 + p.1 * q.0);
    let cexp = |p: C| {
        let m = p.0.exp();
        (m * p.1.cos(), m * p.1.sin())
    };
    // Roots λ (per unit x = s/L): λ⁴ = −i Sp⁴.
    let lam: Vec<C> = (0..4)
        .map(|k| {
            let ang = -PI / 8.0 + k as f64 * PI / 2.0;
            (sp * ang.cos(), sp * ang.sin())
        })
        .collect();
    let pow = |p: C, n: usize| (0..n).fold((1.0, 0.0), |acc, _| mul(acc, p));
    // Rows: h(0), h'(0), h''(1), h'''(1).
    let mut m = [[(0.0, 0.0); 5]; 4];
    for k in 0..4 {
        let e1 = cexp(lam[k]);
        m[0][k] = (1.0, 0.0);
        m[1][k] = lam[k];
        m[2][k] = mul(pow(lam[k], 2), e1);
        m[3][k] = mul(pow(lam[k], 3), e1);
    }
    m[0][4] = (a, 0.0);
    // Complex Gaussian elimination with partial pivoting.
    let cdiv = |p: C, q: C| {
        let d = q.0 * q.0 + q.1 * q.1;
        ((p.0 * q.0 + p.1 * q.1) / d, (p.1 * q.0 - p.0 * q.1) / d)
    };
    for c in 0..4 {
        let piv = (c..4)
            .max_by(|&i, &j| {
                let ni = m[i][c].0.hypot(m[i][c].1);
                let nj = m[j][c].0.hypot(m[j][c].1);
                ni.partial_cmp(&nj).unwrap()
            })
            .unwrap();
        m.swap(c, piv);
        for r in 0..4 {
            if r != c {
                let f = cdiv(m[r][c], m[c][c]);
                for k in c..5 {
                    let t = mul(f, m[c][k]);
                    m[r][k] = (m[r][k].0 - t.0, m[r][k].1 - t.1);
                }
            }
        }
    }
    let coef: Vec<C> = (0..4).map(|k| cdiv(m[k][4], m[k][k])).collect();
    x.iter()
        .map(|&x| {
            let h = (0..4).fold((0.0, 0.0), |acc, k| {
                let t = mul(coef[k], cexp((lam[k].0 * x, lam[k].1 * x)));
                (acc.0 + t.0, acc.1 + t.1)
            });
            h.0.hypot(h.1)
        })
        .collect()
}

#[test]
fn driven_end_envelope_matches_machin() {
    for sp in [2.0f64, 5.0, 10.0] {
        let omega = sp.powi(4) / tau();
        let f = omega / (2.0 * PI);
        let a = 1e-3 * L;
        let cfg = RodConfig {
            filament: filament(EI),
            base: Base::Clamped {
                heave_amplitude_m: a,
                heave_frequency_hz: f,
            },
            dynein: Dynein::Passive,
            tip_force_n: [0.0, 0.0],
        };
        let period = 1.0 / f;
        let opts = StepOptions {
            rtol: 1e-6,
            atol: 1e-9,
            max_step_s: period / 200.0,
            initial_step_s: period * 1e-5,
        };
        let mut sim = Simulation::new(&cfg, &vec![0.0; N], None, opts).unwrap();
        // Transients decay at ≥ σ₁ = 12.36/τ; sample after 1.2 τ, at least 3 and at most 6
        // periods (at high Sp the slow remainder leaks into the ω-component only ∝ σ₁/ω).
        let t0 = (1.2 * tau()).min(6.0 * period).max(3.0 * period);
        let m = 64;
        let mut re = vec![0.0; N + 1];
        let mut im = vec![0.0; N + 1];
        for i in 0..m {
            let t = t0 + period * i as f64 / m as f64;
            sim.advance_to(t).unwrap();
            let st = sim.state_at(t);
            let ph = omega * t;
            for (k, p) in st.nodes_m.iter().enumerate() {
                re[k] += 2.0 / m as f64 * p[1] * ph.sin();
                im[k] += 2.0 / m as f64 * p[1] * ph.cos();
            }
        }
        let x: Vec<f64> = (0..=N).map(|k| k as f64 / N as f64).collect();
        let exact = machin_envelope(sp, a, &x);
        let worst = (0..=N)
            .map(|k| (re[k].hypot(im[k]) - exact[k]).abs() / a)
            .fold(0.0, f64::max);
        println!(
            "Sp = {sp}: tip envelope {:.4} a (exact {:.4} a), max error {worst:.2e} a, steps {}",
            re[N].hypot(im[N]) / a,
            exact[N] / a,
            sim.stats().steps
        );
        assert!(worst < 0.05, "Sp = {sp}: envelope error {worst}");
    }
}

#[test]
fn power_balance_over_a_beat() {
    let cell = spermsim::morphology::preset("A").unwrap().cell;
    let fil = Filament::from_cell(
        &cell,
        &Default::default(),
        N,
        1e-3,
        &spermsim::mechanics::GrayHancock {
            wavelength_m: 55e-6,
        },
    )
    .unwrap();
    let freq = 15.0;
    let cfg = RodConfig {
        filament: fil,
        base: Base::Free(HeadDrag::sphere(2e-6, 1e-3, 2.5e-6)),
        dynein: Dynein::Travelling {
            moment_n_m: 4e-17,
            wavelength_m: 55e-6,
            frequency_hz: freq,
            steepness: 3.0,
        },
        tip_force_n: [0.0, 0.0],
    };
    let opts = StepOptions {
        rtol: 1e-5,
        atol: 1e-7,
        max_step_s: 1e-3,
        initial_step_s: 1e-7,
    };
    let mut sim = Simulation::new(&cfg, &vec![0.0; N], None, opts).unwrap();
    sim.advance_to(1.0 / freq).unwrap();
    let a = sim.ledger();
    sim.advance_to(2.0 / freq).unwrap();
    let b = sim.ledger();
    let wa = b.active_work_j - a.active_work_j;
    let d = b.dissipated_j - a.dissipated_j;
    let de = b.elastic_j - a.elastic_j;
    let imbalance = (wa - d - de) / wa;
    println!(
        "active {wa:.4e} J, dissipated {d:.4e} J, ΔE {de:.4e} J, imbalance {imbalance:+.2e}, steps {}",
        sim.stats().steps
    );
    assert!(wa > 0.0 && d > 0.0);
    assert!(imbalance.abs() < 0.01, "imbalance {imbalance}");
}

/// Swimming speed of the prescribed-shape filament with angle ψ(s,t) = θ_b + ∫κ₀, force- and
/// torque-free under RFT (independent of the mechanics module: midpoint quadrature, RK4).
fn prescribed_shape_speed(amp: f64, k: f64, omega: f64) -> f64 {
    let m = 1000;
    let ds = L / m as f64;
    let velocity = |t: f64, th: f64| -> [f64; 3] {
        // Body-frame points, their deformation velocities and tangents.
        let mut a = [[0.0; 3]; 3];
        let mut b = [0.0; 3];
        let (mut x, mut y, mut vx, mut vy) = (0.0, 0.0, 0.0, 0.0);
        for i in 0..m {
            let s = (i as f64 + 0.5) * ds;
            let psi = |s: f64| th + amp / k * ((omega * t).cos() - (k * s - omega * t).cos());
            let psit =
                |s: f64| amp / k * (-omega * (omega * t).sin() - omega * (k * s - omega * t).sin());
            // Integrate position and deformation velocity to the midpoint of element i.
            let s0 = i as f64 * ds;
            let p0 = psi(s0 + 0.25 * ds);
            let (px, py) = (x + 0.5 * ds * p0.cos(), y + 0.5 * ds * p0.sin());
            let w0 = psit(s0 + 0.25 * ds);
            let (ux, uy) = (vx - 0.5 * ds * w0 * p0.sin(), vy + 0.5 * ds * w0 * p0.cos());
            let p1 = psi(s0 + 0.75 * ds);
            let w1 = psit(s0 + 0.75 * ds);
            x = px + 0.5 * ds * p1.cos();
            y = py + 0.5 * ds * p1.sin();
            vx = ux - 0.5 * ds * w1 * p1.sin();
            vy = uy + 0.5 * ds * w1 * p1.cos();
            let ps = psi(s);
            let t_ = [ps.cos(), ps.sin()];
            // f = −K(U + Ω ẑ×r + u_def); unknowns (Ux, Uy, Ω).
            let kmul = |u: [f64; 2]| {
                let ut = t_[0] * u[0] + t_[1] * u[1];
                [
                    CN * u[0] + (CT - CN) * ut * t_[0],
                    CN * u[1] + (CT - CN) * ut * t_[1],
                ]
            };
            let cols = [kmul([1.0, 0.0]), kmul([0.0, 1.0]), kmul([-py, px])];
            let fd = kmul([ux, uy]);
            for r in 0..3 {
                let row = |f: [f64; 2]| if r < 2 { f[r] } else { px * f[1] - py * f[0] };
                for c in 0..3 {
                    a[r][c] += row(cols[c]) * ds;
                }
                b[r] -= row(fd) * ds;
            }
        }
        // Solve the 3×3 (Cramer).
        let det = |m: [[f64; 3]; 3]| {
            m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
        };
        let d = det(a);
        let mut sol = [0.0; 3];
        for c in 0..3 {
            let mut mc = a;
            for r in 0..3 {
                mc[r][c] = b[r];
            }
            sol[c] = det(mc) / d;
        }
        sol
    };
    let period = 2.0 * PI / omega;
    let steps = 400;
    let h = period / steps as f64;
    let mut z = [0.0f64; 3];
    for i in 0..steps {
        let t = i as f64 * h;
        let f = |t: f64, z: [f64; 3]| velocity(t, z[2]);
        let k1 = f(t, z);
        let add =
            |z: [f64; 3], k: [f64; 3], c: f64| [z[0] + c * k[0], z[1] + c * k[1], z[2] + c * k[2]];
        let k2 = f(t + 0.5 * h, add(z, k1, 0.5 * h));
        let k3 = f(t + 0.5 * h, add(z, k2, 0.5 * h));
        let k4 = f(t + h, add(z, k3, h));
        for j in 0..3 {
            z[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
    }
    z[0].hypot(z[1]) / period
}

#[test]
fn stiff_rod_reproduces_the_prescribed_shape_swimmer() {
    let k = 2.0 * PI / L;
    let amp = 0.5 * k;
    let freq = 10.0;
    let omega = 2.0 * PI * freq;
    let target = prescribed_shape_speed(amp, k, omega);
    // EI so large that Sp = 0.2.
    let ei = CN * omega * L.powi(4) / 0.2f64.powi(4);
    let cfg = RodConfig {
        filament: filament(ei),
        base: Base::FreeNoHead,
        dynein: Dynein::PreferredCurvature {
            amplitude_per_m: amp,
            wavelength_m: L,
            frequency_hz: freq,
        },
        tip_force_n: [0.0, 0.0],
    };
    // Start on the prescribed shape at t = 0.
    let angles: Vec<f64> = (0..N)
        .map(|i| {
            let s = (i as f64 + 0.5) * L / N as f64;
            amp / k * (1.0 - (k * s).cos())
        })
        .collect();
    let opts = StepOptions {
        rtol: 1e-6,
        atol: 1e-8,
        max_step_s: 1e-3 / freq,
        initial_step_s: 1e-6 / freq,
    };
    let mut sim = Simulation::new(&cfg, &angles, None, opts).unwrap();
    let period = 1.0 / freq;
    sim.advance_to(period).unwrap();
    let a = sim.state_at(period).nodes_m[0];
    sim.advance_to(2.0 * period).unwrap();
    let b = sim.state_at(2.0 * period).nodes_m[0];
    let speed = (b[0] - a[0]).hypot(b[1] - a[1]) / period;
    let err = speed / target - 1.0;
    println!(
        "prescribed-shape speed {:.4} µm/s, stiff rod {:.4} µm/s, error {err:+.2e}",
        target * 1e6,
        speed * 1e6
    );
    assert!(err.abs() < 0.01, "speed error {err}");
}

/// Emergent beat of the curvature-controlled preset-A flagellum with the local-moment law of
/// the first calibration ([`DEFAULT_LOCAL_CURVATURE_CONTROL`]; the default sliding-force law
/// is tested in tests/mechanics_sliding.rs), free swimming with its real head: (frequency (Hz),
/// head-frame tip amplitude (m)) of the limit cycle reached from the given start.
fn curvature_controlled_beat(viscosity: f64, angles: &[f64], activity: &[f64]) -> (f64, f64) {
    let cell = spermsim::morphology::preset("A").unwrap().cell;
    let head = HeadDrag::from_head_surface(&cell, viscosity).unwrap();
    let cfg =
        RodConfig::for_cell(&cell, N, viscosity, head, DEFAULT_LOCAL_CURVATURE_CONTROL).unwrap();
    let c = limit_cycle(&cfg, angles, Some(activity), &CycleOptions::default()).unwrap();
    println!(
        "f {:.4} Hz, tip amplitude {:.4} µm, swimming-frame {:.3} µm, spread {:.1e}, {:?}",
        c.frequency_hz(),
        c.tip_amplitude_m * 1e6,
        c.swimming_tip_amplitude_m * 1e6,
        c.period_spread,
        c.warnings
    );
    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
    (c.frequency_hz(), c.tip_amplitude_m)
}

#[test]
fn curvature_control_self_organises_a_unique_limit_cycle() {
    // The library's start (the load table's and the [beat] build's), and a different one.
    let (a1, p1) = spermsim::mechanics::config::initial_perturbation(N);
    let a2: Vec<f64> = (0..N).map(|k| -0.02 * k as f64 / N as f64).collect();
    let p2: Vec<f64> = vec![0.3; N];
    let mu = spermsim::units::SALINE_VISCOSITY_PA_S;
    let (f1, amp1) = curvature_controlled_beat(mu, &a1, &p1);
    let (f2, amp2) = curvature_controlled_beat(mu, &a2, &p2);
    println!(
        "perturbation 1: {f1:.4} Hz, {:.4} µm; perturbation 2: {f2:.4} Hz, {:.4} µm",
        amp1 * 1e6,
        amp2 * 1e6
    );
    assert!((f1 / f2 - 1.0).abs() < 0.01, "frequencies {f1} vs {f2}");
    assert!(
        (amp1 / amp2 - 1.0).abs() < 0.01,
        "amplitudes {amp1} vs {amp2}"
    );
    // The calibration: human sperm beat at 15–25 Hz.
    assert!((15.0..25.0).contains(&f1), "calibrated frequency {f1}");
    let (f3, amp3) = curvature_controlled_beat(2.0 * mu, &a1, &p1);
    println!("viscosity ×2: {f3:.4} Hz, {:.4} µm", amp3 * 1e6);
    assert!(
        f3 < 0.9 * f1,
        "frequency must fall as viscosity rises: {f1} → {f3}"
    );
}

#[test]
fn preset_a_steps_exceed_1e_4_s_and_stay_accurate() {
    let cell = spermsim::morphology::preset("A").unwrap().cell;
    let cfg = RodConfig::default_travelling(&cell, N, 1.02e-3).unwrap();
    let run = |opts: StepOptions| {
        let mut sim = Simulation::new(&cfg, &vec![0.0; N], None, opts).unwrap();
        let period = 1.0 / 15.0;
        sim.advance_to(period).unwrap();
        let s0 = sim.stats().steps;
        let t0 = sim.time_s();
        sim.advance_to(3.0 * period).unwrap();
        let mean_step = (sim.time_s() - t0) / (sim.stats().steps - s0) as f64;
        let st = sim.state_at(3.0 * period);
        (mean_step, st.nodes_m[0], st.nodes_m[N])
    };
    let (h, base, tip) = run(StepOptions::default());
    let reference = StepOptions {
        rtol: 1e-7,
        atol: 1e-9,
        ..Default::default()
    };
    let (h_ref, base_ref, tip_ref) = run(reference);
    let l = cfg.filament.length_m;
    let err = (tip[0] - tip_ref[0])
        .hypot(tip[1] - tip_ref[1])
        .max((base[0] - base_ref[0]).hypot(base[1] - base_ref[1]))
        / l;
    println!("mean step {h:.3e} s (reference {h_ref:.3e} s), position error {err:.2e} L");
    assert!(h >= 1e-4, "mean step {h}");
    assert!(err < 3e-3, "error {err} L");
}

#[test]
fn bad_parameters_are_rejected_with_the_field_named() {
    let mut cfg = RodConfig {
        filament: filament(EI),
        base: Base::clamped(),
        dynein: Dynein::Travelling {
            moment_n_m: f64::NAN,
            wavelength_m: L,
            frequency_hz: 10.0,
            steepness: 3.0,
        },
        tip_force_n: [0.0, 0.0],
    };
    let e = Simulation::new(&cfg, &vec![0.0; N], None, StepOptions::default())
        .err()
        .unwrap();
    assert!(e.to_string().contains("dynein.moment_n_m"), "{e}");
    cfg.dynein = Dynein::Passive;
    let e = Simulation::new(&cfg, &[0.0; 3], None, StepOptions::default())
        .err()
        .unwrap();
    assert!(e.to_string().contains("angles_rad"), "{e}");
    assert!(Filament::uniform(L, N, -1.0, drag()).is_err());
}

mod stepper {
    use spermsim::mechanics::bdf::{Bdf2, BdfOptions, ImplicitSystem};
    use spermsim::Error;

    /// y' = −50 (y − cos t) (stiff, exact solution known) or y' = y² (blows up at t = 1).
    struct Scalar {
        blow_up: bool,
    }

    impl ImplicitSystem for Scalar {
        fn dim(&self) -> usize {
            1
        }
        fn residual(&self, t: f64, y: &[f64], yd: &[f64], out: &mut [f64]) {
            out[0] = if self.blow_up {
                yd[0] - y[0] * y[0]
            } else {
                yd[0] + 50.0 * (y[0] - t.cos())
            };
        }
    }

    fn exact(t: f64) -> f64 {
        // y(0) = 0: y = (2500 cos t + 50 sin t)/2501 − (2500/2501) e^{−50t}.
        (2500.0 * t.cos() + 50.0 * t.sin()) / 2501.0 - 2500.0 / 2501.0 * (-50.0 * t).exp()
    }

    #[test]
    fn bdf2_error_falls_with_the_tolerance_at_second_order_cost() {
        let mut errs = Vec::new();
        for rtol in [1e-4, 1e-6] {
            let sys = Scalar { blow_up: false };
            let opts = BdfOptions {
                rtol,
                atol: rtol,
                initial_step: 1e-6,
                ..Default::default()
            };
            let mut s = Bdf2::new(&sys, 0.0, vec![0.0], opts).unwrap();
            while s.t() < 3.0 {
                s.step(&sys).unwrap();
            }
            let e = (s.interpolate(3.0)[0] - exact(3.0)).abs();
            errs.push((e, s.stats().steps));
        }
        println!("global error / steps at rtol 1e-4, 1e-6: {errs:?}");
        // A tolerance 100× tighter costs ≈ 100^{1/3} ≈ 4.6× the steps of a 2nd-order method.
        let ratio = errs[1].1 as f64 / errs[0].1 as f64;
        assert!((3.0..7.0).contains(&ratio), "step ratio {ratio}");
        assert!(errs[0].0 < 1e-3 && errs[1].0 < 2e-5, "{errs:?}");
        assert!(errs[1].0 < errs[0].0 / 20.0);
    }

    #[test]
    fn step_collapse_reports_the_time_reached() {
        let sys = Scalar { blow_up: true };
        let mut s = Bdf2::new(&sys, 0.0, vec![1.0], BdfOptions::default()).unwrap();
        let err = loop {
            match s.step(&sys) {
                Ok(_) => assert!(s.t() < 1.0, "passed the blow-up at t = 1"),
                Err(e) => break e,
            }
        };
        println!("{err}");
        match &err {
            Error::Numerical { method, why } => {
                assert_eq!(method, "BDF2");
                assert!(why.contains("t = 9.9"), "{why}");
            }
            e => panic!("unexpected error {e}"),
        }
    }
}

/// Rigid limits with a sphere head: an axial tip pull translates the free swimmer at
/// U = F/(C_T L + 6πμa); a transverse tip force turns the pinned one at
/// Ω = F L/(C_N L³/3 + 8πμa³ + 6πμa d²) (head centred d ahead of the pin).
#[test]
fn head_drag_in_the_rigid_limits() {
    let (mu, a, d) = (1e-3, 2e-6, 3e-6);
    let head = HeadDrag::sphere(a, mu, d);
    let stiff = filament(1e-15);
    let f = 1e-12;
    let opts = StepOptions {
        rtol: 1e-8,
        atol: 1e-12,
        max_step_s: 1e-3,
        initial_step_s: 1e-6,
    };
    let cfg = RodConfig {
        filament: stiff.clone(),
        base: Base::Free(head),
        dynein: Dynein::Passive,
        tip_force_n: [f, 0.0],
    };
    let mut sim = Simulation::new(&cfg, &vec![0.0; N], None, opts).unwrap();
    let t = 0.01;
    sim.advance_to(t).unwrap();
    let u = sim.state_at(t).nodes_m[0][0] / t;
    let u_exact = f / (CT * L + 6.0 * PI * mu * a);
    println!("axial pull: U = {u:.6e} m/s, exact {u_exact:.6e}");
    assert!((u / u_exact - 1.0).abs() < 1e-5, "{u} vs {u_exact}");

    let cfg = RodConfig {
        filament: stiff,
        base: Base::Pinned(head),
        dynein: Dynein::Passive,
        tip_force_n: [0.0, f],
    };
    let mut sim = Simulation::new(&cfg, &vec![0.0; N], None, opts).unwrap();
    // Small rotation so the lever arm stays ≈ L.
    let t = 1e-3;
    sim.advance_to(t).unwrap();
    let st = sim.state_at(t);
    let omega = st.base_angle_rad / t;
    let omega_exact =
        f * L / (CN * L.powi(3) / 3.0 + 8.0 * PI * mu * a.powi(3) + 6.0 * PI * mu * a * d * d);
    println!(
        "pinned turn: Ω = {omega:.6e} rad/s, exact {omega_exact:.6e}, angle {:.2e}",
        st.base_angle_rad
    );
    assert!(st.nodes_m[0] == [0.0, 0.0]);
    assert!(
        (omega / omega_exact - 1.0).abs() < 1e-3,
        "{omega} vs {omega_exact}"
    );
}
