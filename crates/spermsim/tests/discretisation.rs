//! The accuracy-driven defaults (`scenario::discretisation`): for three cells — preset A, the
//! short-tailed preset O and NEAT's peer cell — in free space and 10 µm above a no-slip wall, the
//! per-beat displacement and rotation at the discretisation chosen for the default tolerance
//! (1e-3) are within that tolerance of the answer at the next rung of the ladder — twice the
//! resolution from 42 points (geodesic frequency 2 → 4, 42 → 162 points), 1.5× from 162 (→ 362)
//! — with the time step halved in free space, and near the wall the bounded driver's local
//! tolerance divided by 2⁵ (the step of its fifth-order pair halved). The short tail's head
//! matters more (its tail carries less of the drag): the a-posteriori head check settles it on
//! 162 points, the others on 42. The comparison is `discretisation::relative_difference`: displacement relative to its
//! length, rotation relative to the larger of itself and |ΔX| / ℓ.

use spermsim::hydro::Boundary;
use spermsim::morphology::preset;
use spermsim::scenario::discretisation::{relative_difference, Source, DEFAULT_TOLERANCE, LADDER};
use spermsim::scenario::{
    BeatConfig, BeatSource, HeadResistance, HydroMethod, Scenario, ScenarioSpec,
};
use spermsim::swim::bounded::{simulate, BoundedOptions};
use spermsim::swim::{neat, Mode, Pose, RunParams};
use spermsim::CellParams;

/// NEAT's cell as a run config has it: an exact ellipsoidal head of semi-axes (2.0, 1.6, 1.0) µm,
/// a 45 µm flagellum of uniform radius ε/√e (ε = 0.25 µm), the Dresdner–Katz beat on 101 nodes.
fn neat_spec() -> ScenarioSpec {
    let mut cell: CellParams = preset("A").unwrap().cell;
    cell.name = "neat".into();
    cell.head.length_um = 4.0;
    cell.head.width_um = 3.2;
    cell.head.thickness_um = 2.0;
    let d = 2.0 * neat::flagellum_radius_m() * 1e6;
    for (p, len) in [
        (&mut cell.midpiece, 4.0),
        (&mut cell.principal_piece, 36.0),
        (&mut cell.terminal_piece, 5.0),
    ] {
        p.length_um = len;
        p.diameter_start_um = d;
        p.diameter_end_um = d;
    }
    let mut spec = ScenarioSpec::for_cell(cell);
    spec.head.resistance = HeadResistance::Exact;
    spec.head.semi_axes_um = Some([2.0, 1.6, 1.0]);
    spec.beat = BeatSource::Config(
        toml::from_str::<BeatConfig>("model = \"activated_wave\"\nnodes = 101\n").unwrap(),
    );
    spec
}

fn preset_spec(id: &str) -> ScenarioSpec {
    ScenarioSpec::for_cell(preset(id).unwrap().cell)
}

/// `spec` with the nonlocal method, near a wall 10 µm below the head centroid when `wall`, at the
/// tolerance's choice (`fine` None) or at `fine` force points and twice the steps.
fn build(spec: &ScenarioSpec, wall: bool, fine: Option<usize>) -> Scenario {
    let mut s = spec.clone();
    s.hydro.method = HydroMethod::Stokeslet;
    if wall {
        s.boundary = Boundary::Wall { z_m: 0.0 };
        s.run.initial_position_um = [0.0, 0.0, 10.0];
    }
    if let Some(points) = fine {
        s.hydro.force_points = Some(points);
        if !wall {
            s.run.steps_per_period = Some(40);
        }
    }
    Scenario::build(&s).unwrap()
}

/// The displacement over one beat period (body frame of the start).
fn one_beat(sc: &Scenario, wall: bool, step_tolerance_divisor: f64) -> Pose {
    let period = sc.beat.period().unwrap();
    let sw = sc.swimmer(Mode::Free).unwrap();
    if !wall {
        let params = RunParams {
            duration_s: period,
            ..sc.params
        };
        return sw.run(&params, &mut |_| {}).unwrap().per_period;
    }
    assert!(matches!(sc.hydro.boundary(), Boundary::Wall { .. }));
    let start = Pose {
        position: sc.initial_position,
        orientation: sc.params.initial_orientation,
    };
    let opts = BoundedOptions {
        duration_s: period,
        tolerance_m: sc.discretisation.step_tolerance_m.unwrap() / step_tolerance_divisor,
        samples_per_period: 4,
        ..Default::default()
    };
    let run = simulate(
        &sw,
        sc.contact_body.as_ref().unwrap(),
        &start,
        &opts,
        &mut |_| {},
    )
    .unwrap();
    start.inverse().compose(run.poses.last().unwrap())
}

/// The chosen discretisation of `spec` against the next rung of the ladder (42 → 162: twice the
/// resolution; 162 → 362: 1.5×) with twice the steps, `points` the force points the check must
/// settle on.
fn check(name: &str, spec: ScenarioSpec, wall: bool, points: usize) {
    let chosen = build(&spec, wall, None);
    let c = &chosen.discretisation;
    assert_eq!(c.tolerance, DEFAULT_TOLERANCE);
    println!("{name}: head checks {:?}", c.head_checks);
    assert_eq!(
        (c.head_force_points, c.head_force_points_from),
        (points, Source::Tolerance)
    );
    let next = LADDER
        .iter()
        .find(|l| l.force_points > points)
        .unwrap()
        .force_points;
    if wall {
        // A quarter of a thousandth of the free beat's displacement: A's 0.56 nm, O's 0.04 nm.
        let t = c.step_tolerance_m.unwrap();
        assert!(t > 2e-11 && t < 1e-9, "{t:e}");
    } else {
        assert_eq!(
            (c.steps_per_period, chosen.params.steps_per_period),
            (20, 20)
        );
    }
    let fine = build(&spec, wall, Some(next));
    assert_eq!(fine.discretisation.head_force_points, next);
    let g = one_beat(&chosen, wall, 1.0);
    let h = one_beat(&fine, wall, 32.0);
    let length = chosen.beat.length();
    let e = relative_difference(&h, &g, length);
    let angle = |p: &Pose| 2.0 * p.orientation.xyz().length().atan2(p.orientation.w.abs());
    println!(
        "{name} {}: |ΔX| {:.5} µm ({:.3e} µm apart), rotation {:.4e} rad ({:.2e} apart): relative {e:.2e}",
        if wall { "10 µm above a wall" } else { "free" },
        h.position.length() * 1e6,
        (h.position - g.position).length() * 1e6,
        angle(&h),
        angle(&(h.inverse().compose(&g))),
    );
    assert!(
        e.is_finite() && e <= DEFAULT_TOLERANCE,
        "{name}: the chosen discretisation is {e:.2e} from twice its resolution (tolerance {DEFAULT_TOLERANCE:e})"
    );
    // The answer moved: a comparison of two zeros would prove nothing.
    assert!(h.position.length() > 1e-3 * length, "{name}: {h:?}");
}

#[test]
fn preset_a_free_is_within_tolerance_of_twice_the_resolution() {
    check("A", preset_spec("A"), false, 42);
}

#[test]
fn preset_a_near_a_wall_is_within_tolerance_of_twice_the_resolution() {
    check("A", preset_spec("A"), true, 42);
}

#[test]
fn short_tail_free_is_within_tolerance_of_twice_the_resolution() {
    check("O", preset_spec("O"), false, 162);
}

#[test]
fn short_tail_near_a_wall_is_within_tolerance_of_twice_the_resolution() {
    check("O", preset_spec("O"), true, 162);
}

#[test]
fn neat_cell_free_is_within_tolerance_of_twice_the_resolution() {
    check("NEAT", neat_spec(), false, 42);
}

#[test]
fn neat_cell_near_a_wall_is_within_tolerance_of_twice_the_resolution() {
    check("NEAT", neat_spec(), true, 42);
}

/// The free run's a-posteriori time-step estimate is an estimate: at the chosen 20 steps it is
/// within a factor 3 of the true difference to 80 steps (or both below 1e-7).
#[test]
fn the_time_step_estimate_tracks_the_true_time_step_error() {
    use spermsim::scenario::discretisation::time_step_error;
    let sc = build(&preset_spec("A"), false, None);
    let sw = sc.swimmer(Mode::Free).unwrap();
    let period = sc.beat.period().unwrap();
    let run = |n: usize| {
        sw.run(
            &RunParams {
                duration_s: period,
                steps_per_period: n,
                ..sc.params
            },
            &mut |_| {},
        )
        .unwrap()
    };
    let (t20, t80) = (run(20), run(80));
    let length = sc.beat.length();
    let est = time_step_error(&t20, length, true).unwrap();
    let truth = relative_difference(&t80.per_period, &t20.per_period, length);
    println!("time step: estimate {est:.3e}, difference to 80 steps {truth:.3e}");
    assert!(
        (est < 1e-7 && truth < 1e-7) || (est / truth > 1.0 / 3.0 && est / truth < 3.0),
        "estimate {est:.3e} vs {truth:.3e}"
    );
    assert_eq!(time_step_error(&t20, length, false), None);
}
