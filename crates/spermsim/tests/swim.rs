//! Verification of the swimmer against exact results and invariants (REFERENCES.md).

use glam::{DMat3, DQuat, DVec3};
use spermsim::beat::{BeatModel, BeatState, PlanarWave, PlanarWaveParams, SwitchPointParams};
use spermsim::hydro::{exact_ellipsoid, Resistance, Rft, RftCoefficients};
use spermsim::morphology::preset;
use spermsim::scenario::{build_model, BeatConfig};
use spermsim::swim::{fluid, Mode, Pose, RunParams, Swimmer, Trajectory};
use spermsim::units::um;
use std::f64::consts::PI;

const CN: f64 = 2.0e-3;
const CT: f64 = 1.0e-3;

fn custom_rft(head: Resistance) -> Rft {
    Rft::new(
        RftCoefficients::Custom {
            normal_pa_s: CN,
            tangential_pa_s: CT,
        },
        1e-3,
        head,
    )
    .unwrap()
}

fn run(beat: &dyn BeatModel, rft: &Rft, offset: DVec3, mode: Mode, p: RunParams) -> Trajectory {
    let sw = Swimmer::new(beat, rft, |_| 0.25e-6, offset, mode).unwrap();
    sw.run(&p, &mut |_| {}).unwrap()
}

fn planar(wavelengths: f64, psi0_deg: f64) -> PlanarWave {
    let lambda = 20.0;
    let p = PlanarWaveParams {
        frequency_hz: 10.0,
        wavelength_um: lambda,
        tangent_angle_amplitude_deg: psi0_deg,
        beat_plane_deg: 0.0,
        nodes: (40.0 * wavelengths) as usize + 1,
    };
    PlanarWave::new(&p, um(lambda * wavelengths), DVec3::ZERO).unwrap()
}

/// ⟨f(ψ₀ sin φ)⟩ over one wavelength.
fn wave_mean(psi0: f64, f: impl Fn(f64) -> f64) -> f64 {
    let m = 4000;
    (0..m)
        .map(|i| f(psi0 * (2.0 * PI * i as f64 / m as f64).sin()))
        .sum::<f64>()
        / m as f64
}

#[test]
fn headless_planar_wave_approaches_infinite_filament_speed() {
    let psi0 = 40f64.to_radians();
    let s2 = wave_mean(psi0, |th| th.sin().powi(2));
    let cos = wave_mean(psi0, f64::cos);
    let c = 10.0 * 20e-6 * cos; // wave speed along the swimming direction: f Λ ⟨cos θ⟩
    let rho = CN / CT;
    let v_exact = c * (rho - 1.0) * s2 / (1.0 + (rho - 1.0) * s2);
    let rft = custom_rft(Resistance::ZERO);
    let p = RunParams {
        duration_s: 0.1,
        steps_per_period: 80,
        ..RunParams::default()
    };
    let mut errs = Vec::new();
    for n in [2.0, 4.0, 8.0] {
        let beat = planar(n, 40.0);
        let tr = run(&beat, &rft, DVec3::ZERO, Mode::Free, p);
        let v = tr.screw.progression_speed_m_s;
        let err = (v - v_exact).abs() / v_exact;
        println!("{n} wavelengths: V = {v:e}, exact {v_exact:e}, rel err {err:.4}");
        errs.push(err);
    }
    assert!(errs[1] < 0.02, "4 wavelengths: {:.4}", errs[1]);
    assert!(errs[2] < errs[1] && errs[1] < errs[0], "{errs:?}");
}

/// Plays a beat forth and back: shape at phase τ(t) = (T₀/4)(1 − cos 2πt/T), a reciprocal stroke.
struct BackAndForth<'a> {
    inner: &'a dyn BeatModel,
    period: f64,
}

impl BeatModel for BackAndForth<'_> {
    fn name(&self) -> &'static str {
        "back_and_forth"
    }
    fn arclengths(&self) -> &[f64] {
        self.inner.arclengths()
    }
    fn period(&self) -> Option<f64> {
        Some(self.period)
    }
    fn evaluate(&self, t: f64, st: &mut BeatState) {
        let t0 = self.inner.period().unwrap();
        let w = 2.0 * PI / self.period;
        let tau = 0.25 * t0 * (1.0 - (w * t).cos());
        let dtau = 0.25 * t0 * w * (w * t).sin();
        self.inner.evaluate(tau, st);
        for v in st.dr_dt.iter_mut() {
            *v *= dtau;
        }
    }
}

#[test]
fn reciprocal_stroke_gives_no_net_displacement() {
    let cell = preset("A").unwrap().cell;
    let inner = build_model(&cell, &BeatConfig::default()).unwrap();
    let beat = BackAndForth {
        inner: inner.as_ref(),
        period: 0.1,
    };
    let head = exact_ellipsoid(DVec3::new(2.1e-6, 1.425e-6, 0.75e-6), 1e-3).unwrap();
    let rft = custom_rft(head);
    let sw = Swimmer::new(&beat, &rft, |_| 0.25e-6, DVec3::ZERO, Mode::Free).unwrap();
    let tr = sw
        .run(
            &RunParams {
                duration_s: 0.1,
                steps_per_period: 400,
                ..RunParams::default()
            },
            &mut |_| {},
        )
        .unwrap();
    // Stroke size: the largest excursion of the head centroid during the stroke.
    let stroke = tr
        .poses
        .iter()
        .map(|p| p.position.length())
        .fold(0.0, f64::max);
    let net = tr.per_period.position.length();
    let turn = tr.per_period.orientation.angle_between(DQuat::IDENTITY);
    println!("stroke {stroke:e} m, net {net:e} m, net turn {turn:e} rad");
    assert!(stroke > 1e-7, "the stroke must move the head: {stroke:e}");
    assert!(net < 1e-6 * stroke, "net {net:e} vs stroke {stroke:e}");
    assert!(turn < 1e-6, "net rotation {turn:e}");
}

fn preset_swim(
    beat: &BeatConfig,
    mu: f64,
    q0: DQuat,
    duration: f64,
    mode: Mode,
) -> (Trajectory, Box<dyn BeatModel>) {
    let cell = preset("A").unwrap().cell;
    let model = build_model(&cell, beat).unwrap();
    let head = exact_ellipsoid(DVec3::new(2.1e-6, 1.425e-6, 0.75e-6), mu).unwrap();
    let rft = Rft::new(RftCoefficients::default(), mu, head).unwrap();
    let sw = Swimmer::new(
        model.as_ref(),
        &rft,
        |s| cell.tail_radius_m(s),
        DVec3::ZERO,
        mode,
    )
    .unwrap();
    let tr = sw
        .run(
            &RunParams {
                duration_s: duration,
                steps_per_period: 60,
                initial_orientation: q0,
            },
            &mut |_| {},
        )
        .unwrap();
    (tr, model)
}

#[test]
fn rotating_the_initial_orientation_rotates_the_trajectory() {
    let q = DQuat::from_axis_angle(DVec3::new(1.0, -2.0, 0.5).normalize(), 1.1);
    let (a, _) = preset_swim(
        &BeatConfig::default(),
        1e-3,
        DQuat::IDENTITY,
        1.0,
        Mode::Free,
    );
    let (b, _) = preset_swim(&BeatConfig::default(), 1e-3, q, 1.0, Mode::Free);
    let scale = a.poses.last().unwrap().position.length();
    let worst = a
        .poses
        .iter()
        .zip(&b.poses)
        .map(|(pa, pb)| (q * pa.position - pb.position).length())
        .fold(0.0, f64::max);
    println!("path {scale:e} m, worst mismatch {worst:e} m");
    assert!(scale > 5e-6);
    assert!(worst < 1e-10 * scale);
    let qa = q * a.poses.last().unwrap().orientation;
    assert!(qa.angle_between(b.poses.last().unwrap().orientation) < 1e-10);
}

#[test]
fn doubling_viscosity_leaves_the_path_unchanged() {
    let (a, _) = preset_swim(
        &BeatConfig::default(),
        1e-3,
        DQuat::IDENTITY,
        1.0,
        Mode::Free,
    );
    let (b, _) = preset_swim(
        &BeatConfig::default(),
        2e-3,
        DQuat::IDENTITY,
        1.0,
        Mode::Free,
    );
    let scale = a.poses.last().unwrap().position.length();
    let worst = a
        .poses
        .iter()
        .zip(&b.poses)
        .map(|(pa, pb)| (pa.position - pb.position).length())
        .fold(0.0, f64::max);
    assert!(worst < 1e-10 * scale, "{worst:e} vs {scale:e}");
    // … while the dissipated power doubles.
    let pa: f64 = a.period_table.iter().map(|i| i.dissipation_w).sum();
    let pb: f64 = b.period_table.iter().map(|i| i.dissipation_w).sum();
    assert!((pb / pa - 2.0).abs() < 1e-9, "{}", pb / pa);
}

/// y = b sin(ks − ωt) along −x from the origin (small amplitude, not inextensible).
struct SmallWave {
    s: Vec<f64>,
    b: f64,
    k: f64,
    omega: f64,
}

impl BeatModel for SmallWave {
    fn name(&self) -> &'static str {
        "small_wave"
    }
    fn arclengths(&self) -> &[f64] {
        &self.s
    }
    fn period(&self) -> Option<f64> {
        Some(2.0 * PI / self.omega)
    }
    fn evaluate(&self, t: f64, st: &mut BeatState) {
        st.ensure(self.s.len());
        for (i, &s) in self.s.iter().enumerate() {
            let ph = self.k * s - self.omega * t;
            st.r[i] = DVec3::new(-s, self.b * ph.sin(), 0.0);
            st.dr_dt[i] = DVec3::new(0.0, -self.b * self.omega * ph.cos(), 0.0);
            let tan = DVec3::new(-1.0, self.b * self.k * ph.cos(), 0.0).normalize();
            let d1 = DVec3::Z.cross(tan).normalize();
            st.frames[i] = DMat3::from_cols(d1, tan.cross(d1), tan);
        }
    }
}

#[test]
fn fixed_clamp_thrust_matches_small_amplitude_theory() {
    let lambda = 10e-6;
    let k = 2.0 * PI / lambda;
    let b = 0.02 / k; // kb = 0.02
    let n = 8.0;
    let nodes = 801;
    let len = n * lambda;
    let beat = SmallWave {
        s: (0..nodes)
            .map(|i| len * i as f64 / (nodes - 1) as f64)
            .collect(),
        b,
        k,
        omega: 2.0 * PI * 20.0,
    };
    let rft = custom_rft(Resistance::ZERO);
    let tr = run(
        &beat,
        &rft,
        DVec3::ZERO,
        Mode::Fixed,
        RunParams {
            duration_s: 0.05,
            steps_per_period: 32,
            ..RunParams::default()
        },
    );
    let thrust = tr
        .period_table
        .iter()
        .map(|i| i.fluid_wrench[0])
        .sum::<f64>()
        / tr.period_table.len() as f64;
    let exact = 0.5 * (CN - CT) * beat.omega * k * b * b * len;
    let err = (thrust - exact).abs() / exact;
    println!("thrust {thrust:e} N, theory {exact:e} N, rel err {err:.5}");
    assert!(err < 0.02);
    assert!(tr.poses.last().unwrap().position.length() == 0.0);
}

fn planar_switch_point(reverse_to_principal: f64) -> BeatConfig {
    BeatConfig::SwitchPoint(SwitchPointParams {
        reverse_to_principal,
        twist_deg_per_um: 0.0,
        roll_frequency_hz: 0.0,
        ..SwitchPointParams::default()
    })
}

fn mean_yaw(tr: &Trajectory) -> (f64, f64) {
    let n = tr.period_table.len() as f64;
    let mean = tr
        .period_table
        .iter()
        .map(|i| i.angular_velocity.z)
        .sum::<f64>()
        / n;
    let rms = (tr
        .period_table
        .iter()
        .map(|i| i.angular_velocity.z.powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    (mean, rms)
}

#[test]
fn clamped_at_the_tip_symmetric_beat_has_no_mean_yaw() {
    let cell = preset("A").unwrap().cell;
    let tip = DVec3::new(2.1e-6, 0.0, 0.0)
        - spermsim::geometry::cell::head_centroid_in_profile(&cell).unwrap();
    let mode = Mode::Clamped { pivot: tip };
    let (sym, _) = preset_swim(&planar_switch_point(1.0), 1e-3, DQuat::IDENTITY, 0.2, mode);
    let (asym, _) = preset_swim(&planar_switch_point(0.3), 1e-3, DQuat::IDENTITY, 0.2, mode);
    let (ms, rs) = mean_yaw(&sym);
    let (ma, ra) = mean_yaw(&asym);
    println!("symmetric: mean yaw {ms:e} rad/s (rms {rs:e}); asymmetric: {ma:e} (rms {ra:e})");
    assert!(rs > 1.0, "the clamped head must wobble: rms {rs}");
    assert!(ms.abs() < 1e-9 * rs);
    assert!(ma.abs() > 1e-3 * ra && ma.abs() > 1e6 * ms.abs());
    // The pivot stays put in the lab.
    for p in &sym.poses {
        assert!((p.apply(tip) - tip).length() < 1e-9 * tip.length());
    }
}

#[test]
fn symmetric_planar_beat_swims_straight_asymmetric_circles() {
    let (sym, _) = preset_swim(
        &planar_switch_point(1.0),
        1e-3,
        DQuat::IDENTITY,
        0.5,
        Mode::Free,
    );
    let (asym, _) = preset_swim(
        &planar_switch_point(0.6),
        1e-3,
        DQuat::IDENTITY,
        0.5,
        Mode::Free,
    );
    println!(
        "symmetric: turn/period {:e} rad, speed {:e}; asymmetric turn {:e}",
        sym.screw.angle_per_period_rad,
        sym.screw.progression_speed_m_s,
        asym.screw.angle_per_period_rad
    );
    assert!(sym.screw.angle_per_period_rad.abs() < 1e-9);
    assert!(sym.screw.progression_speed_m_s > 5e-6);
    // Stroboscopic points on one straight line.
    let g = sym.per_period;
    let a = g.power(1).position;
    for k in 2..20u64 {
        let x = g.power(k).position;
        assert!(x.cross(a).length() < 1e-9 * x.length() * a.length());
    }
    assert!(asym.screw.angle_per_period_rad.abs() > 1e-3);
}

#[test]
fn default_beat_rolls_the_head_counter_clockwise_seen_from_the_head() {
    let (tr, _) = preset_swim(
        &BeatConfig::default(),
        1e-3,
        DQuat::IDENTITY,
        0.2,
        Mode::Free,
    );
    let n = tr.period_table.len() as f64;
    let roll = tr
        .period_table
        .iter()
        .map(|i| i.angular_velocity.x)
        .sum::<f64>()
        / n;
    println!(
        "mean Ω·x̂ = {roll:.3} rad/s = {:.3} Hz, speed {:.2} µm/s",
        roll / (2.0 * PI),
        tr.screw.progression_speed_m_s * 1e6
    );
    assert!(roll > 0.0);
}

#[test]
fn screw_composition_matches_direct_integration() {
    let (tr, _) = preset_swim(
        &BeatConfig::default(),
        1e-3,
        DQuat::IDENTITY,
        100.0 / 20.0, // 100 periods of the default 20 Hz beat
        Mode::Free,
    );
    assert_eq!(tr.poses.len(), 100 * 60 + 1);
    let direct = tr.poses.last().unwrap();
    let start = tr.poses[0];
    let composed = start.compose(&tr.per_period.power(100));
    let screw = tr.screw.pose_after(&start, 100.0);
    let scale = direct.position.length();
    println!(
        "100 periods: |X| = {scale:e} m; power err {:e}, screw err {:e}",
        (composed.position - direct.position).length() / scale,
        (screw.position - direct.position).length() / scale
    );
    assert!((composed.position - direct.position).length() < 1e-6 * scale);
    assert!((screw.position - direct.position).length() < 1e-6 * scale);
    assert!(screw.orientation.angle_between(direct.orientation) < 1e-6);
    // The stroboscopic helix has the screw's radius.
    let r = tr.screw.distance_from_axis(tr.poses[60 * 37].position);
    assert!((r - tr.screw.radius_m).abs() < 1e-6 * scale);
}

#[test]
fn pose_power_and_inverse() {
    let g = Pose {
        position: DVec3::new(1.0, 0.2, -0.3),
        orientation: DQuat::from_axis_angle(DVec3::new(0.3, 1.0, 0.2).normalize(), 0.7),
    };
    let mut direct = Pose::IDENTITY;
    for _ in 0..37 {
        direct = direct.compose(&g);
    }
    assert!((g.power(37).position - direct.position).length() < 1e-12 * direct.position.length());
    let id = g.compose(&g.inverse());
    assert!(id.position.length() < 1e-15 && id.orientation.angle_between(DQuat::IDENTITY) < 1e-12);
}

#[test]
fn saline_viscosity_follows_water() {
    assert!((fluid::saline_viscosity_pa_s(25.0).unwrap() - 1.02e-3).abs() < 1e-12);
    // Water: 0.8900 mPa·s at 25 °C and 0.6913 at 37 °C (IAPWS); the correlation within 1 %.
    assert!((fluid::water_viscosity_pa_s(25.0) / 0.8900e-3 - 1.0).abs() < 0.01);
    assert!((fluid::water_viscosity_pa_s(37.0) / 0.6913e-3 - 1.0).abs() < 0.01);
    let r = fluid::saline_viscosity_pa_s(37.0).unwrap() / 1.02e-3;
    assert!((r - 0.6913 / 0.8900).abs() < 0.01, "{r}");
    assert!(fluid::saline_viscosity_pa_s(-5.0).is_err());
}

#[test]
fn straight_planar_swimmer_has_a_well_posed_screw() {
    // The symmetric activated wave swims straight in its plane: the rotation per period is
    // round-off, and the screw must be the translation, not an axis through a huge circle.
    let beat = BeatConfig::ActivatedWave(Default::default());
    let (tr, _) = preset_swim(&beat, 1e-3, DQuat::IDENTITY, 1.0, Mode::Free);
    let s = tr.screw;
    println!(
        "turn {:e} rad/period, speed {:e} m/s, radius {:e} m",
        s.angle_per_period_rad, s.progression_speed_m_s, s.radius_m
    );
    let d = tr.per_period.position.length() / tr.period_s;
    assert!((s.progression_speed_m_s - d).abs() < 1e-9 * d);
    assert!(s.radius_m < 1e-6);
    let r = tr
        .poses
        .iter()
        .map(|p| s.distance_from_axis(p.position))
        .fold(0.0, f64::max);
    assert!(r < 10e-6, "the head stays within 10 µm of the axis: {r:e}");
}

/// The swimming-frame amplitude evaluates the beat once per phase; it equals the definition
/// evaluated at every sample (to round-off), and a trajectory off the step grid falls back to
/// every sample. A calibrated run passes the sanity checks; an absurd one does not.
#[test]
fn swimming_frame_amplitude_per_phase_equals_every_step_and_sanity() {
    use spermsim::swim::{progression_axis, sanity, swimming_frame_amplitude_m};
    let cell = preset("A").unwrap().cell;
    let beat = BeatConfig::default();
    let model = build_model(&cell, &beat).unwrap();
    let head = exact_ellipsoid(
        DVec3::new(2.1e-6, 1.425e-6, 0.75e-6),
        spermsim::units::SALINE_VISCOSITY_PA_S,
    )
    .unwrap();
    let rft = Rft::new(
        RftCoefficients::default(),
        spermsim::units::SALINE_VISCOSITY_PA_S,
        head,
    )
    .unwrap();
    let sw = Swimmer::new(
        model.as_ref(),
        &rft,
        |s| cell.tail_radius_m(s),
        DVec3::ZERO,
        Mode::Free,
    )
    .unwrap();
    let mut tr = sw
        .run(
            &RunParams {
                duration_s: 0.3,
                steps_per_period: 40,
                initial_orientation: DQuat::IDENTITY,
            },
            &mut |_| {},
        )
        .unwrap();
    let brute = |tr: &Trajectory| {
        let (n, a) = progression_axis(tr);
        let mut st = model.new_state();
        let mut best = 0.0f64;
        for (k, pose) in tr.poses.iter().enumerate() {
            for x in sw.centreline(tr.t[k], &mut st) {
                let r = pose.apply(x) - a;
                best = best.max((r - n * r.dot(n)).length());
            }
        }
        best
    };
    let cached = swimming_frame_amplitude_m(&sw, &tr);
    let every = brute(&tr);
    assert!((cached / every - 1.0).abs() < 1e-9, "{cached} vs {every}");
    tr.t[5] += 0.25 * tr.step_s; // off the grid: every sample is evaluated as it stands
    assert!((swimming_frame_amplitude_m(&sw, &tr) / brute(&tr) - 1.0).abs() < 1e-12);
    tr.t[5] -= 0.25 * tr.step_s;

    let bm =
        spermsim::beat::beat_measures(&spermsim::beat::sample_period(model.as_ref(), 64).unwrap())
            .unwrap();
    let m = spermsim::swim::swim_measures(
        &tr,
        &spermsim::swim::MeasureInputs {
            beat: bm,
            mass_kg: 2.3e-14,
            swimming_frame_amplitude_m: cached,
        },
    );
    let w = sanity::check_run(&tr, &m, beat.configured_frequency_hz());
    assert!(w.is_empty(), "{w:?}");
    let mut absurd = m;
    absurd.linear_velocity_um_s = 3e5;
    absurd.beat_frequency_hz = 600.0;
    let w = sanity::check_run(&tr, &absurd, Some(20.0));
    assert_eq!(w.len(), 2, "{w:?}");
    absurd.kinetic_energy_j = f64::NAN;
    assert_eq!(sanity::check_run(&tr, &absurd, Some(20.0)).len(), 3);
}
