//! Near-wall benchmarks: `cargo bench -p spermsim --bench walls`.
//!
//! The peer case (swim::neat: NEAT's own sperm, DK beat, ellipsoid head (2.0, 1.6, 1.0) µm,
//! 45 µm flagellum, ε = 0.25 µm) swims one beat with the fast nonlocal solver (hydro::fast) at
//! the discretisation docs/boundaries.md's convergence table selects (42 head force points; the
//! distance per beat within 0.1 % of the converged value): in free space by the period cache
//! (101 flagellum nodes, 20 RK4 steps per period, 40 solves), 10 µm above a wall by the
//! error-controlled driver (151 nodes, swim::bounded at its 2 nm tolerance), and on the
//! mid-plane of a 20 µm channel by the same driver with the channel kernel. NEAT itself takes
//! about 6 s per beat (Octave, 414 unknowns). The figures are in docs/boundaries.md and the
//! README.

use glam::{DQuat, DVec3};
use spermsim::hydro::stokeslet::StokesletParams;
use spermsim::hydro::{fast::DEFAULT_FAST_FAR_RATIO, Boundary, PlatePatch};
use spermsim::swim::bounded::{simulate, BoundedOptions};
use spermsim::swim::neat::{NeatCase, NeatResolution};
use spermsim::swim::{Pose, RunParams};

fn main() {
    divan::main();
}

const PERIOD: f64 = 1.0 / 15.0;

fn resolution(flagellum_nodes: usize) -> NeatResolution {
    NeatResolution {
        head: StokesletParams {
            force_points: 42,
            ..Default::default()
        },
        flagellum_nodes,
        fast: Some(DEFAULT_FAST_FAR_RATIO),
    }
}

/// One beat in free space: the period cache at 20 steps per period.
#[divan::bench(sample_count = 3)]
fn neat_one_beat_free_space(bencher: divan::Bencher) {
    let case = NeatCase::new(&resolution(101), Boundary::None, PlatePatch::default()).unwrap();
    bencher.bench(|| {
        let sw = case.swimmer().unwrap();
        sw.run(
            &RunParams {
                duration_s: PERIOD,
                steps_per_period: 20,
                initial_orientation: DQuat::IDENTITY,
            },
            &mut |_| {},
        )
        .unwrap()
    });
}

/// One beat of the bounded driver at its default tolerance, head centroid 10 µm above the
/// (lower) wall of `boundary`.
fn one_bounded_beat(bencher: divan::Bencher, boundary: Boundary) {
    let case = NeatCase::new(&resolution(151), boundary, PlatePatch::default()).unwrap();
    let body = case.contact_body().unwrap();
    let start = Pose {
        position: DVec3::new(0.0, 0.0, 10e-6),
        orientation: DQuat::IDENTITY,
    };
    bencher.bench(|| {
        let sw = case.swimmer().unwrap();
        simulate(
            &sw,
            &body,
            &start,
            &BoundedOptions {
                duration_s: PERIOD,
                ..Default::default()
            },
            &mut |_| {},
        )
        .unwrap()
    });
}

/// One beat 10 µm above a wall: the bounded driver at its default tolerance.
#[divan::bench(sample_count = 3)]
fn neat_one_beat_near_a_wall(bencher: divan::Bencher) {
    one_bounded_beat(bencher, Boundary::Wall { z_m: 0.0 });
}

/// One beat on the mid-plane of a 20 µm channel (walls 10 µm above and below): the bounded
/// driver with the channel kernel (both walls' Blakelet images and their tabulated mutual
/// reflections; the table is built before timing).
#[divan::bench(sample_count = 3)]
fn neat_one_beat_in_a_channel(bencher: divan::Bencher) {
    spermsim::hydro::channel::ChannelTable::get();
    one_bounded_beat(
        bencher,
        Boundary::Channel {
            z_m: 0.0,
            depth_m: 20e-6,
        },
    );
}

/// NEAT's cell as a run config states it (`spermsim run`): an exact ellipsoidal head, a 45 µm
/// flagellum of uniform radius ε/√e, the Dresdner–Katz beat on 101 nodes, `method =
/// "stokeslet"` and nothing else — the discretisation chosen from the default tolerance.
fn neat_defaults(wall: bool) -> spermsim::scenario::ScenarioSpec {
    use spermsim::scenario::{BeatSource, HeadResistance, HydroMethod};
    let mut cell = spermsim::morphology::preset("A").unwrap().cell;
    (
        cell.head.length_um,
        cell.head.width_um,
        cell.head.thickness_um,
    ) = (4.0, 3.2, 2.0);
    let d = 2.0 * spermsim::swim::neat::flagellum_radius_m() * 1e6;
    for (p, len) in [
        (&mut cell.midpiece, 4.0),
        (&mut cell.principal_piece, 36.0),
        (&mut cell.terminal_piece, 5.0),
    ] {
        (p.length_um, p.diameter_start_um, p.diameter_end_um) = (len, d, d);
    }
    let mut spec = spermsim::scenario::ScenarioSpec::for_cell(cell);
    spec.head.resistance = HeadResistance::Exact;
    spec.head.semi_axes_um = Some([2.0, 1.6, 1.0]);
    spec.beat =
        BeatSource::Config(toml::from_str("model = \"activated_wave\"\nnodes = 101\n").unwrap());
    spec.hydro.method = HydroMethod::Stokeslet;
    if wall {
        spec.boundary = spermsim::hydro::Boundary::Wall { z_m: 0.0 };
        spec.run.initial_position_um = [0.0, 0.0, 10.0];
    }
    spec
}

/// The library part of `spermsim run` on NEAT's free-space case at the defaults, 3 beats (NEAT:
/// 14.2 s in Octave): the scenario with its a-posteriori head check (one free beat at 42 and
/// one at 162 force points) and the run (20 steps per period, composed).
#[divan::bench(sample_count = 3)]
fn neat_three_beats_at_the_defaults(bencher: divan::Bencher) {
    let spec = neat_defaults(false);
    bencher.bench(|| {
        let sc = spermsim::scenario::Scenario::build(&spec).unwrap();
        let sw = sc.swimmer(sc.mode).unwrap();
        let params = RunParams {
            duration_s: 3.0 * PERIOD,
            ..sc.params
        };
        sw.run(&params, &mut |_| {}).unwrap().per_period
    });
}

/// The same cell 10 µm above a wall at the defaults, one beat: the scenario (with its free head
/// check) and one beat of the bounded driver at the chosen local tolerance.
#[divan::bench(sample_count = 3)]
fn neat_one_beat_near_a_wall_at_the_defaults(bencher: divan::Bencher) {
    let spec = neat_defaults(true);
    bencher.bench(|| {
        let sc = spermsim::scenario::Scenario::build(&spec).unwrap();
        let sw = sc.swimmer(sc.mode).unwrap();
        let start = Pose {
            position: sc.initial_position,
            orientation: DQuat::IDENTITY,
        };
        let opts = BoundedOptions {
            duration_s: PERIOD,
            tolerance_m: sc.discretisation.step_tolerance_m.unwrap(),
            ..Default::default()
        };
        simulate(
            &sw,
            sc.contact_body.as_ref().unwrap(),
            &start,
            &opts,
            &mut |_| {},
        )
        .unwrap()
    });
}
