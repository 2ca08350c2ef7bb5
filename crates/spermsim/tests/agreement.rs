//! Method agreement: every beat model swum by resistive-force theory (local) and by regularised
//! Stokeslets (nonlocal), free and clamped, through the one scenario assembly every caller uses.
//!
//! The two methods solve the same Stokes problem at different fidelity, so they must agree
//! within bands set by the physics they differ in:
//!
//! * **Free swimming speed, nonlocal/local, planar-like beats** (switch point, planar, activated,
//!   measured, elastohydrodynamic planar and rolling-plane): Gray–Hancock RFT neglects the
//!   interaction along the flagellum and between head and flagellum; resolved nonlocal models of
//!   sperm swim 10–25 % faster than it (Johnson & Brokaw 1979, Biophys. J. 25:113, compare RFT
//!   with slender-body theory; Gallagher & Smith 2018's NEAT sperm at 0.0648 L per beat against
//!   spermsim's RFT 0.0546 for the same cell, +19 %): band [`PLANAR_SPEED_RATIO`].
//! * **Helical beats** go the other way: for a helix the turns screen each other and RFT
//!   over-predicts the thrust (Rodenborn, Chen, Swinney, Liu & Zhang 2013, PNAS 110:E338): band
//!   [`HELICAL_SPEED_RATIO`].
//! * **Net rotation per period** — a beat whose period is mirror-symmetric swims straight under
//!   both methods (|Δθ| ≤ [`STRAIGHT_ROTATION_RAD`]); a beat that rolls the cell turns it by the
//!   flagellum's axial torque over the head's rotational drag. The same screening lowers the
//!   axial torque of a rolling or helical flagellum in the nonlocal model, never raises it
//!   beyond discretisation error: band [`ROLL_RATIO`].
//! * **Clamped at the head's tip** (paper §4) — the head only rotates about the pivot, at the
//!   flagellum's torque over the head's rotational drag about the tip; the interaction changes
//!   both alike: band [`CLAMPED_RATIO`] on the mean angular speed, and the straight/rolling rule
//!   on the net rotation.
//!
//! The measured waveform (a CSV sampled from the activated wave) is swum at the tail's length and
//! at ±20 %: the waveform's own centreline defines the flagellum in both methods, so its ratio
//! matches the analytic beat's at every length. (Before the line clusters of
//! `hydro::stokeslet::LineClusters`, the −20 % waveform's node spacing sat near the line ε and
//! the nonlocal speed came out 1.43× — and 9× at 110 nodes — the RFT value.)

use glam::DVec3;
use spermsim::beat::{sample_period, MeasuredWaveform, WaveformRow};
use spermsim::morphology::preset;
use spermsim::scenario::BeatConfig;
use spermsim::scenario::{BeatSource, HydroMethod, RunMode, Scenario, ScenarioSpec};
use spermsim::swim::{Mode, RunParams};
use spermsim::CellParams;

/// Nonlocal/local free-swimming speed of planar-like beats (measured 1.14–1.20).
const PLANAR_SPEED_RATIO: (f64, f64) = (1.10, 1.30);
/// Nonlocal/local free-swimming speed of a helical beat (measured 0.78).
const HELICAL_SPEED_RATIO: (f64, f64) = (0.6, 1.0);
/// |Net rotation per period| of a mirror-symmetric beat (rad; measured ≤ 6e-6).
const STRAIGHT_ROTATION_RAD: f64 = 1e-4;
/// Nonlocal/local net rotation per period of a rolling beat (measured 0.59–0.98).
const ROLL_RATIO: (f64, f64) = (0.5, 1.1);
/// Nonlocal/local mean angular speed of the clamped head (measured 0.998–1.028).
const CLAMPED_RATIO: (f64, f64) = (0.95, 1.10);

/// Steps of the one period swum (RK4 on SE(3)); the per-period displacement is converged to
/// ≲ 1e-4 here (docs/swimming.md, time-step convergence).
const STEPS: usize = 16;

fn beat_config(text: &str) -> BeatConfig {
    toml::from_str(text).expect("beat table")
}

/// A measured waveform: 64 snapshots of the activated wave on a cell whose tail is `factor` ×
/// preset A's, as a waveform CSV would hold them (µm, s, 1-based lines).
fn measured(factor: f64) -> MeasuredWaveform {
    let mut cell = preset("A").unwrap().cell;
    cell.scale_tail_length(factor);
    let beat = spermsim::scenario::build_model(
        &cell,
        &beat_config("model = \"activated_wave\"\nfrequency_hz = 15.0\n"),
    )
    .unwrap();
    let w = sample_period(beat.as_ref(), 64).unwrap();
    let mut rows = Vec::new();
    for (t, r) in w.t.iter().zip(&w.r) {
        for (s, x) in w.s.iter().zip(r) {
            rows.push(WaveformRow {
                line: rows.len() + 2,
                t_s: *t,
                s_um: s * 1e6,
                x_um: x.x * 1e6,
                y_um: x.y * 1e6,
                z_um: x.z * 1e6,
            });
        }
    }
    MeasuredWaveform::from_rows(&rows, w.period).unwrap()
}

/// One beat swum for one period: per-period displacement |ΔX| / T (m/s), net rotation angle
/// (rad) and mean angular speed (rad/s).
#[derive(Debug, Clone, Copy)]
struct Outcome {
    speed: f64,
    rotation: f64,
    angular_speed: f64,
}

fn swim(sc: &Scenario, mode: Mode) -> Outcome {
    let swimmer = sc.swimmer(mode).unwrap();
    let period = sc.beat.period().unwrap();
    let tr = swimmer
        .run(
            &RunParams {
                duration_s: period,
                steps_per_period: STEPS,
                ..RunParams::default()
            },
            &mut |_| {},
        )
        .unwrap();
    let g = tr.per_period;
    let angle = 2.0 * g.orientation.xyz().length().atan2(g.orientation.w.abs());
    let w = tr
        .period_table
        .iter()
        .map(|i| i.angular_velocity.length())
        .sum::<f64>()
        / tr.period_table.len() as f64;
    Outcome {
        speed: g.position.length() / period,
        rotation: angle,
        angular_speed: w,
    }
}

struct Case {
    name: &'static str,
    beat: BeatSource,
    /// The beat rolls the cell (a net rotation per period is physics, not an error).
    rolls: bool,
    /// Band of the nonlocal/local free-swimming speed.
    speed: (f64, f64),
}

fn cases() -> Vec<Case> {
    let cfg = |name, text: &str, rolls| Case {
        name,
        beat: BeatSource::Config(beat_config(text)),
        rolls,
        speed: PLANAR_SPEED_RATIO,
    };
    let measured_case = |name, factor| Case {
        name,
        beat: BeatSource::Measured(Box::new(measured(factor))),
        rolls: false,
        speed: PLANAR_SPEED_RATIO,
    };
    vec![
        cfg("switch point", "model = \"switch_point\"\n", true),
        cfg("planar wave", "model = \"planar_wave\"\n", false),
        Case {
            speed: HELICAL_SPEED_RATIO,
            ..cfg("helical wave", "model = \"helical_wave\"\n", true)
        },
        cfg("activated wave", "model = \"activated_wave\"\n", false),
        measured_case("measured CSV, tail length", 1.0),
        measured_case("measured CSV, tail −20 %", 0.8),
        measured_case("measured CSV, tail +20 %", 1.2),
        cfg(
            "elastohydrodynamic, planar",
            "model = \"elastohydrodynamic\"\nsegments = 40\n",
            false,
        ),
        cfg(
            "elastohydrodynamic, 3D rolling plane",
            "model = \"elastohydrodynamic\"\ncontrol = \"prescribed\"\nfrequency_hz = 15.0\n\
             segments = 30\nsettle_s = 0.2\nsamples_per_period = 32\nrod = \"3d\"\n\
             plane_rotation_hz = 7.5\n",
            true,
        ),
    ]
}

fn scenario(cell: &CellParams, beat: &BeatSource, method: HydroMethod) -> Scenario {
    let mut spec = ScenarioSpec::for_cell(cell.clone());
    spec.beat = beat.clone();
    spec.hydro.method = method;
    spec.run.mode = RunMode::Free;
    Scenario::build(&spec).unwrap_or_else(|e| panic!("{method}: {e}"))
}

fn within(x: f64, (lo, hi): (f64, f64)) -> bool {
    x.is_finite() && x >= lo && x <= hi
}

#[test]
fn every_beat_agrees_between_local_and_nonlocal_hydrodynamics_free_and_clamped() {
    let cell = preset("A").unwrap().cell;
    let mut failures = Vec::new();
    println!(
        "{:<38} {:>9} {:>9} {:>7} {:>10} {:>10} {:>9} {:>9} {:>7}",
        "beat", "v rft", "v nonloc", "ratio", "θ rft", "θ nonloc", "ω̄ clamp", "ω̄ nonloc", "ratio"
    );
    for case in cases() {
        let local = scenario(&cell, &case.beat, HydroMethod::Rft);
        let nonlocal = scenario(&cell, &case.beat, HydroMethod::Stokeslet);
        let (lf, nf) = (swim(&local, Mode::Free), swim(&nonlocal, Mode::Free));
        let (lc, nc) = (
            swim(&local, Mode::Clamped { pivot: local.tip }),
            swim(
                &nonlocal,
                Mode::Clamped {
                    pivot: nonlocal.tip,
                },
            ),
        );
        let speed_ratio = nf.speed / lf.speed;
        let clamp_ratio = nc.angular_speed / lc.angular_speed;
        println!(
            "{:<38} {:>9.3} {:>9.3} {:>7.3} {:>10.3e} {:>10.3e} {:>9.3} {:>9.3} {:>7.3}",
            case.name,
            lf.speed * 1e6,
            nf.speed * 1e6,
            speed_ratio,
            lf.rotation,
            nf.rotation,
            lc.angular_speed,
            nc.angular_speed,
            clamp_ratio
        );
        if !within(speed_ratio, case.speed) {
            failures.push(format!(
                "{}: free speed ratio {speed_ratio:.3} outside {:?}",
                case.name, case.speed
            ));
        }
        if !within(clamp_ratio, CLAMPED_RATIO) {
            failures.push(format!(
                "{}: clamped angular speed ratio {clamp_ratio:.3} outside {CLAMPED_RATIO:?}",
                case.name
            ));
        }
        for (mode, l, n) in [("free", lf, nf), ("clamped", lc, nc)] {
            if case.rolls {
                let r = n.rotation / l.rotation;
                if !within(r, ROLL_RATIO) {
                    failures.push(format!(
                        "{} ({mode}): net rotation per period {:.3e} vs {:.3e} rad, ratio {r:.3} \
                         outside {ROLL_RATIO:?}",
                        case.name, n.rotation, l.rotation
                    ));
                }
            } else {
                for (m, o) in [("rft", l), ("stokeslet", n)] {
                    if o.rotation.is_nan() || o.rotation.abs() > STRAIGHT_ROTATION_RAD {
                        failures.push(format!(
                            "{} ({mode}, {m}): a mirror-symmetric beat turns {:.3e} rad per \
                             period (bound {STRAIGHT_ROTATION_RAD:e})",
                            case.name, o.rotation
                        ));
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The waveform defines the flagellum: a measured beat 20 % shorter than the cell's tail swims
/// on a flagellum of its own length, with the tail's pieces fitted onto it, under both methods.
#[test]
fn a_shorter_measured_flagellum_is_the_waveforms_own() {
    let cell = preset("A").unwrap().cell;
    let w = BeatSource::Measured(Box::new(measured(0.8)));
    for method in [HydroMethod::Rft, HydroMethod::Stokeslet] {
        let sc = scenario(&cell, &w, method);
        let len = sc.beat.length();
        assert!((len / cell.tail_length_m() - 0.8).abs() < 1e-3, "{len}");
        // The terminal piece's taper sits at the waveform's end, not 20 % beyond it.
        let tip = sc.radius_at(len, len);
        assert!((tip - 0.05e-6).abs() < 1e-12, "tip radius {tip}");
        assert!(
            sc.warnings.iter().any(|w| w.contains("fitted onto it")),
            "{:?}",
            sc.warnings
        );
        let node0 = {
            let mut st = sc.beat.new_state();
            sc.beat.evaluate(0.0, &mut st);
            st.r[0] + sc.offset
        };
        let neck = spermsim::geometry::cell::flagellum_base(&cell).unwrap();
        assert!((node0 - neck).length() < 1e-9, "{node0:?} vs {neck:?}");
    }
}

/// A waveform that is not in the body frame (its base at the head centroid) is refused under
/// every method, naming `beat.path`; so is one whose flagellum runs through the head.
#[test]
fn a_waveform_off_the_head_is_an_error_in_every_method() {
    let cell = preset("A").unwrap().cell;
    let w = measured(1.0);
    let mapped = |f: &dyn Fn(DVec3) -> DVec3| {
        let s = sample_period(&w, 32).unwrap();
        let rows: Vec<WaveformRow> =
            s.t.iter()
                .zip(&s.r)
                .flat_map(|(t, r)| s.s.iter().zip(r).map(move |(si, x)| (*t, *si, f(*x))))
                .enumerate()
                .map(|(i, (t, si, x))| WaveformRow {
                    line: i + 2,
                    t_s: t,
                    s_um: si * 1e6,
                    x_um: x.x * 1e6,
                    y_um: x.y * 1e6,
                    z_um: x.z * 1e6,
                })
                .collect();
        BeatSource::Measured(Box::new(
            MeasuredWaveform::from_rows(&rows, s.period).unwrap(),
        ))
    };
    let neck = spermsim::geometry::cell::flagellum_base(&cell).unwrap();
    let at_origin = mapped(&|x| x - neck);
    // Mirrored about the neck: the base stays, the flagellum points forward through the head.
    let through_head = mapped(&|x| DVec3::new(2.0 * neck.x - x.x, x.y, x.z));
    for method in [HydroMethod::Rft, HydroMethod::Stokeslet] {
        for (what, beat, key) in [
            ("base at the centroid", &at_origin, "beat.path"),
            ("flagellum through the head", &through_head, "beat"),
        ] {
            let mut spec = ScenarioSpec::for_cell(cell.clone());
            spec.beat = beat.clone();
            spec.hydro.method = method;
            match Scenario::build(&spec) {
                Err(spermsim::Error::InvalidParameter { field, .. }) => {
                    assert_eq!(field, key, "{what}, {method}")
                }
                Err(e) => panic!("{what}, {method}: wrong error {e}"),
                Ok(_) => panic!("{what}, {method}: accepted"),
            }
        }
    }
}

/// The scenario's beat for a model config is placed at the simulated head's neck, and a
/// custom head (sphere) moves the flagellum to its rear pole.
#[test]
fn model_beats_start_at_the_neck_of_the_simulated_head() {
    let cell = preset("A").unwrap().cell;
    let mut spec = ScenarioSpec::for_cell(cell.clone());
    spec.head.resistance = spermsim::scenario::HeadResistance::Sphere;
    spec.head.radius_um = Some(1.5);
    let sc = Scenario::build(&spec).unwrap();
    let mut st = sc.beat.new_state();
    sc.beat.evaluate(0.0, &mut st);
    let x = st.r[0] + sc.offset;
    assert!(
        (x - DVec3::new(-1.55e-6, 0.0, 0.0)).length() < 1e-12,
        "{x:?}"
    );
    assert!((sc.tip - DVec3::new(1.5e-6, 0.0, 0.0)).length() < 1e-15);
    let m = 4.0 / 3.0 * std::f64::consts::PI * 1.5e-6_f64.powi(3) * cell.density.head_kg_m3;
    assert!(sc.mass_kg > m, "mass {} vs head {m}", sc.mass_kg);
}

/// The nonlocal speed does not depend on how many nodes the beat has: with one force density
/// per node, preset L's speed went to 9× the RFT value at 110 nodes (node spacing ≈ line ε);
/// with the line clusters it stays within 1.5 % from 51 to 201 nodes (measured 0.9 %).
#[test]
fn the_nonlocal_speed_is_independent_of_the_beats_node_count() {
    let cell = preset("L").unwrap().cell;
    let speeds: Vec<f64> = [51, 101, 110, 201]
        .iter()
        .map(|n| {
            let beat = BeatSource::Config(beat_config(&format!(
                "model = \"activated_wave\"\nfrequency_hz = 15.0\nnodes = {n}\n"
            )));
            let sc = scenario(&cell, &beat, HydroMethod::Stokeslet);
            let sw = sc.swimmer(Mode::Free).unwrap();
            let mut st = sc.beat.new_state();
            (0..8)
                .map(|i| {
                    sw.instant(i as f64 / 8.0 / 15.0, &mut st)
                        .unwrap()
                        .velocity
                        .x
                        / 8.0
                })
                .sum()
        })
        .collect();
    let mean = speeds.iter().sum::<f64>() / speeds.len() as f64;
    let spread = speeds.iter().fold(0.0_f64, |m, v| m.max((v - mean).abs())) / mean;
    println!("mean forward speed by node count: {speeds:?} m/s, spread {spread:.2e}");
    assert!(spread < 0.015, "{speeds:?}");
}

/// Line clusters cover every node once, base to tip, each at least 2 ε long, with its
/// collocation node inside it.
#[test]
fn line_clusters_are_at_least_two_epsilon_long() {
    use spermsim::hydro::stokeslet::{LineClusters, LINE_CLUSTER_OVER_EPSILON};
    use spermsim::hydro::Centreline;
    let cell = preset("A").unwrap().cell;
    for n in [3, 20, 101, 137, 401] {
        let len = cell.tail_length_m();
        let s: Vec<f64> = (0..n).map(|i| len * i as f64 / (n - 1) as f64).collect();
        let pos: Vec<DVec3> = s.iter().map(|x| DVec3::new(-x, 0.0, 0.0)).collect();
        let tan = vec![DVec3::NEG_X; n];
        let radii: Vec<f64> = s.iter().map(|x| cell.tail_radius_m(*x)).collect();
        let weights = spermsim::swim::trapezoid_weights(&s);
        let line = Centreline {
            positions: &pos,
            tangents: &tan,
            radii: &radii,
            weights: &weights,
        };
        let ratio = spermsim::hydro::stokeslet::DEFAULT_LINE_EPSILON_OVER_RADIUS;
        let c = LineClusters::new(&line, ratio);
        assert_eq!(c.ranges.first().unwrap().start, 0);
        assert_eq!(c.ranges.last().unwrap().end, n);
        for (k, r) in c.ranges.iter().enumerate() {
            if k > 0 {
                assert_eq!(r.start, c.ranges[k - 1].end);
            }
            assert!(r.contains(&c.target[k]));
            let l: f64 = r.clone().map(|i| weights[i]).sum();
            let eps = r.clone().map(|i| ratio * radii[i]).fold(0.0, f64::max);
            // Only a flagellum shorter than 2ε overall may have a shorter (single) cluster.
            assert!(
                l >= LINE_CLUSTER_OVER_EPSILON * eps * (1.0 - 1e-12) || c.ranges.len() == 1,
                "n = {n}, cluster {k}: {l:e} m for ε {eps:e} m"
            );
        }
    }
}
