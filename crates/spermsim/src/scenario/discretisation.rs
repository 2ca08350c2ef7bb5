//! Accuracy-driven discretisation: `[hydro] tolerance` → head force points, time steps per
//! period (free space) or the bounded driver's step tolerance (near walls).
//!
//! **Why.** The nonlocal cell's swimming converges far faster than its head resistance matrix
//! does: on NEAT's cell and preset A the distance per beat changes by ≤ 1.5e-4 from 42 to 642
//! head force points, where the resistance matrix still moves by 0.3 %; RK4 on SE(3) at 20 steps
//! per period is within 3e-4 of 40. A default picked for the resistance matrix (362 points, 100
//! steps) cost a user 10–30× for no accuracy. Here the user states the accuracy instead — the
//! relative error of the per-beat displacement and rotation — and the discretisation follows.
//!
//! **The rule** (docs/hydrodynamics.md, "Accuracy-driven defaults", with its measured table):
//! the error budget is split: three quarters for the head surface, one quarter for time.
//!
//! * *Head force points* (`method = "stokeslet"`), a posteriori ([`settle`]): one free-space
//!   beat at a rung of [`LADDER`] (42 → 162 → 362) and at the next; the rung is accepted when
//!   the two per-beat displacements differ by at most [`HEAD_SHARE`] of the tolerance (that
//!   difference is its error estimate), else one rung up. The first rung is the coarsest whose
//!   measured error (preset A, NEAT's cell) is within the share. A fixed table would not do: the
//!   short-tailed preset O needs 162 points where A and NEAT's cell need 42 (its head carries
//!   more of the drag). The flagellum's nodes are the beat's own (its line force clusters are at
//!   least 2 ε long whatever the node count, `hydro::stokeslet::LINE_CLUSTER_OVER_EPSILON`).
//! * *Steps per period* (free space, `method = "stokeslet"`): 20 at 1e-3 (40, 100 finer). After
//!   the run the error is estimated at no extra solve: the period is recomposed at half the
//!   steps from the same mobility table (every other half-step time), and the RK4 error of the
//!   run is |g(n) − g(n/2)| / (2⁴ − 1) ([`time_step_error`]). summary.json records it; above
//!   its quarter of the tolerance a warning says so.
//! * *Near walls* the bounded driver's local error per step (err = max(|δX|, ℓ|δq|)) is the
//!   time's quarter of the tolerance times the free beat's displacement (0.56 nm for preset A,
//!   0.04 nm for O, which moves 0.16 µm per beat); with given force points
//!   [`STEP_TOLERANCE_PER_UNIT_M`] × tolerance.
//!
//! With resistive-force theory nothing is chosen (RFT has no surface to refine and 100 steps per
//! period cost milliseconds): the head resistance keeps its 362 force points and the run its 100
//! steps, so every RFT result is unchanged; the a-posteriori time estimate is still recorded. An
//! explicit `hydro.force_points` or `run.steps_per_period` always overrides the rule.

use super::sections::{HydroMethod, HydroSection, RunSection};
use crate::error::{Error, Result};
use crate::hydro::stokeslet::DEFAULT_FORCE_POINTS;
use crate::swim::{rk4_increment, Pose, Trajectory};
use serde::Serialize;

/// Default `[hydro] tolerance`: relative error of the per-beat displacement and rotation.
pub const DEFAULT_TOLERANCE: f64 = 1e-3;
/// Admissible tolerances: below 1e-5 the measured table cannot vouch for any rung (the finest
/// levels agree to ~1e-5); above 0.1 the answer is not a simulation result.
pub const TOLERANCE_RANGE: (f64, f64) = (1e-5, 0.1);
/// Share of the tolerance allotted to the head surface's discretisation (the rest, a quarter,
/// to the time step).
pub const HEAD_SHARE: f64 = 0.75;
/// Steps per period when nothing is chosen (resistive-force theory) and none are given.
pub const DEFAULT_STEPS_PER_PERIOD: usize = 100;
/// Bounded driver's local tolerance per unit of `[hydro] tolerance` (m) when the force points are
/// given (no free beat to scale it by): 2 nm at 1e-3. Settled, it is the tolerance times the free
/// beat's displacement ([`settle`]).
pub const STEP_TOLERANCE_PER_UNIT_M: f64 = 2e-6;

/// One rung of the discretisation ladder.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Level {
    /// Head surface force points (geodesic 10n² + 2).
    pub force_points: usize,
    /// RK4 steps per beat period (free space).
    pub steps_per_period: usize,
    /// Measured relative error of the per-beat displacement or rotation at these force points
    /// (the largest over the cells of the table in docs/hydrodynamics.md).
    pub head_error: f64,
}

/// The ladder, coarse to fine (docs/hydrodynamics.md, "Accuracy-driven defaults"): preset A's
/// rotation per beat changes by 5.1e-4 from 42 to 362 force points and by 6e-5 from 162; NEAT's
/// distance per beat by 1.2e-4 from 42 to 642 and 1.5e-5 from 362.
pub const LADDER: [Level; 3] = [
    Level {
        force_points: 42,
        steps_per_period: 20,
        head_error: 5.1e-4,
    },
    Level {
        force_points: 162,
        steps_per_period: 40,
        head_error: 6e-5,
    },
    Level {
        force_points: 362,
        steps_per_period: 100,
        head_error: 1.5e-5,
    },
];

/// Where a number of the discretisation came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// Chosen from `[hydro] tolerance` by the rule.
    Tolerance,
    /// Given in the config (`hydro.force_points`, `run.steps_per_period`).
    Config,
    /// The fixed default of a method that chooses nothing (resistive-force theory).
    Default,
}

/// The discretisation a scenario runs at and what it rests on (summary.json `discretisation`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Choice {
    /// `[hydro] tolerance`.
    pub tolerance: f64,
    /// Head surface force points (the nonlocal cell's, and the head resistance's).
    pub head_force_points: usize,
    /// Where `head_force_points` came from.
    pub head_force_points_from: Source,
    /// Measured relative error of the answer at these force points (the ladder's), when the
    /// nonlocal cell uses them and they are a rung of the ladder.
    pub head_error_estimate: Option<f64>,
    /// Time steps per period (free space: RK4 steps; near walls: samples written per period).
    pub steps_per_period: usize,
    /// Where `steps_per_period` came from.
    pub steps_per_period_from: Source,
    /// Near walls: the bounded driver's local error tolerance per step (m).
    pub step_tolerance_m: Option<f64>,
    /// The a-posteriori head checks that settled `head_force_points` ([`settle`]): one free
    /// beat at consecutive rungs, coarse to fine.
    pub head_checks: Vec<HeadCheck>,
}

/// One comparison of [`settle`]: the per-beat displacement at `coarse` and `fine` force points.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HeadCheck {
    /// Force points of the coarse rung.
    pub coarse: usize,
    /// Force points of the next rung.
    pub fine: usize,
    /// [`relative_difference`] of the two per-beat displacements.
    pub difference: f64,
}

/// RK4 steps of the one free beat of a head check: both rungs use the same steps, so their RK4
/// errors (2.7e-4 of preset A's beat at 10 steps, 1.7e-5 at 20) cancel in the difference to
/// O(head error × time error); half the run's 20 steps halves the check's cost.
pub const CHECK_STEPS_PER_PERIOD: usize = 10;

/// Settle the head's force points a posteriori (`method = "stokeslet"`, no `hydro.force_points`):
/// starting at the rung of [`level_for`], swim one free-space beat at that rung and at the next;
/// accept the rung when the two per-beat displacements differ by at most [`HEAD_SHARE`] of the
/// tolerance (that difference is its error estimate), else move one rung up. Near walls the check
/// is made in free space too: it measures the head surface's discretisation, which the wall's
/// image does not refine. A beat without a period is not checked (the ladder's measured error
/// stands). `build` assembles a scenario at a choice.
pub(crate) fn settle(
    spec: &super::ScenarioSpec,
    choice: Choice,
    build: impl Fn(&super::ScenarioSpec, Choice) -> Result<super::Scenario>,
    rehydro: impl Fn(&super::Scenario, usize) -> Result<Box<dyn crate::hydro::Hydrodynamics>>,
) -> Result<super::Scenario> {
    use crate::hydro::Hydrodynamics;
    let unbounded = spec.boundary.is_unbounded();
    let free = if unbounded {
        spec.clone()
    } else {
        super::ScenarioSpec {
            boundary: Default::default(),
            ..spec.clone()
        }
    };
    let at = |k: usize, checks: &[HeadCheck]| Choice {
        head_force_points: LADDER[k].force_points,
        head_error_estimate: Some(LADDER[k].head_error),
        head_checks: checks.to_vec(),
        ..choice.clone()
    };
    let first = LADDER
        .iter()
        .position(|l| l.force_points == choice.head_force_points)
        .unwrap_or(0);
    // The scenario is built once (its beat may be an expensive emergent one); the other rungs
    // only replace its hydrodynamics.
    let mut sc = build(&free, at(first, &[]))?;
    let beat = |sc: &super::Scenario, hydro: &dyn Hydrodynamics| -> Result<Option<Pose>> {
        let Some(period) = sc.beat.period() else {
            return Ok(None);
        };
        let length = sc.beat.length();
        let sw = crate::swim::Swimmer::new(
            sc.beat.as_ref(),
            hydro,
            |s| sc.radius_at(s, length),
            sc.offset,
            crate::swim::Mode::Free,
        )?;
        let params = crate::swim::RunParams {
            duration_s: period,
            steps_per_period: CHECK_STEPS_PER_PERIOD,
            ..Default::default()
        };
        Ok(Some(sw.run(&params, &mut |_| {})?.per_period))
    };
    let mut g = beat(&sc, sc.hydro.as_ref())?;
    let (mut k, mut checks) = (first, Vec::new());
    let estimate = loop {
        let (Some(gk), true) = (g, k + 1 < LADDER.len()) else {
            break None;
        };
        let h1 = rehydro(&sc, LADDER[k + 1].force_points)?;
        let g1 = beat(&sc, h1.as_ref())?.expect("the same beat has a period");
        let difference = relative_difference(&g1, &gk, sc.beat.length());
        checks.push(HeadCheck {
            coarse: LADDER[k].force_points,
            fine: LADDER[k + 1].force_points,
            difference,
        });
        if difference <= HEAD_SHARE * choice.tolerance {
            break Some(difference);
        }
        (k, sc.hydro, g) = (k + 1, h1, Some(g1));
    };
    let mut settled = at(k, &checks);
    if let (true, Some(g)) = (settled.step_tolerance_m.is_some(), g) {
        // Near walls the driver's local tolerance is the time step's share of the tolerance of
        // the free beat's displacement.
        let scale = g.position.length().max(1e-3 * sc.beat.length());
        settled.step_tolerance_m = Some((1.0 - HEAD_SHARE) * choice.tolerance * scale);
    }
    if let Some(e) = estimate {
        settled.head_error_estimate = Some(e);
    } else if let Some(last) = checks.last() {
        // The finest rung: its error is at most the last difference, which did not pass.
        settled.head_error_estimate = Some(last.difference.max(LADDER[k].head_error));
    }
    if unbounded {
        sc.discretisation = settled;
        Ok(sc)
    } else {
        build(spec, settled)
    }
}

/// Check `[hydro] tolerance`; errors name `hydro.tolerance`.
pub fn tolerance(hydro: &HydroSection) -> Result<f64> {
    let t = hydro.tolerance.unwrap_or(DEFAULT_TOLERANCE);
    let (lo, hi) = TOLERANCE_RANGE;
    if t.is_finite() && (lo..=hi).contains(&t) {
        Ok(t)
    } else {
        Err(Error::param(
            "hydro.tolerance",
            t,
            format!(
                "must be a relative error in [{lo:e}, {hi}] (the measured convergence table \
                 cannot vouch for less; docs/hydrodynamics.md)"
            ),
        ))
    }
}

/// The coarsest rung of [`LADDER`] whose head error is at most [`HEAD_SHARE`] of `tolerance`.
pub fn level_for(tolerance: f64) -> Level {
    LADDER
        .iter()
        .copied()
        .find(|l| l.head_error <= HEAD_SHARE * tolerance)
        .unwrap_or(LADDER[LADDER.len() - 1])
}

/// The discretisation of a run config (see the module docs): `walls` when the fluid is bounded.
pub fn choose(hydro: &HydroSection, run: &RunSection, walls: bool) -> Result<Choice> {
    let tol = tolerance(hydro)?;
    let nonlocal = hydro.method == HydroMethod::Stokeslet;
    let level = level_for(tol);
    let (head_force_points, head_force_points_from) = match (hydro.force_points, nonlocal) {
        (Some(p), _) => (p, Source::Config),
        (None, true) => (level.force_points, Source::Tolerance),
        (None, false) => (DEFAULT_FORCE_POINTS, Source::Default),
    };
    let head_error_estimate = if nonlocal {
        LADDER
            .iter()
            .filter(|l| l.force_points <= head_force_points)
            .map(|l| l.head_error)
            .reduce(f64::min)
    } else {
        None
    };
    let (steps_per_period, steps_per_period_from) = match (run.steps_per_period, nonlocal) {
        (Some(n), _) => (n, Source::Config),
        // Near walls the driver's tolerance sets the steps; samples stay at the default rate.
        (None, true) if !walls => (level.steps_per_period, Source::Tolerance),
        (None, _) => (DEFAULT_STEPS_PER_PERIOD, Source::Default),
    };
    Ok(Choice {
        tolerance: tol,
        head_force_points,
        head_force_points_from,
        head_error_estimate,
        steps_per_period,
        steps_per_period_from,
        step_tolerance_m: walls.then_some(STEP_TOLERANCE_PER_UNIT_M * tol),
        head_checks: Vec::new(),
    })
}

/// Relative difference of two per-beat displacements g, h (body frame): the larger of
/// |ΔX_g − ΔX_h| / |ΔX_g| and the angle between their rotations over max(θ_g, |ΔX_g| / ℓ) —
/// the rotation measured against the one that would move a point `length_m` away by the
/// displacement, so a beat that swims straight is not held to a relative error of its zero
/// rotation.
pub fn relative_difference(g: &Pose, h: &Pose, length_m: f64) -> f64 {
    let d = g.position.length().max(f64::MIN_POSITIVE);
    let dx = (g.position - h.position).length() / d;
    let angle = |q: glam::DQuat| 2.0 * q.xyz().length().atan2(q.w.abs());
    let dq = angle(g.orientation.conjugate() * h.orientation);
    let scale = angle(g.orientation).max(d / length_m.max(f64::MIN_POSITIVE));
    dx.max(dq / scale)
}

/// A-posteriori estimate of the time-step error of a free run's per-beat displacement
/// (relative, as [`relative_difference`] with the flagellum length `length_m`): the period
/// recomposed at half the steps from every other entry of the run's own mobility table, and
/// Richardson's |g(n) − g(n/2)| / (2⁴ − 1) for RK4. `None` for an odd step count, or in clamped
/// mode (`free` false), where the pivot constraint replaces the position increments.
pub fn time_step_error(traj: &Trajectory, length_m: f64, free: bool) -> Option<f64> {
    let n = traj.steps_per_period;
    if !free || n % 2 != 0 || n < 4 || traj.period_table.len() != 2 * n {
        return None;
    }
    let tab = &traj.period_table;
    let vel = |k: usize| {
        let i = &tab[k % (2 * n)];
        (i.velocity, i.angular_velocity)
    };
    let coarse = (0..n / 2)
        .map(|k| {
            rk4_increment(
                vel(4 * k),
                vel(4 * k + 2),
                vel(4 * k + 4),
                2.0 * traj.step_s,
            )
        })
        .fold(Pose::IDENTITY, |acc, d| acc.compose(&d));
    let e = relative_difference(&traj.per_period, &coarse, length_m) / 15.0;
    e.is_finite().then_some(e)
}

/// summary.json's `discretisation` block: the choice, the flagellum's nodes and the error
/// estimate it rests on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Record {
    /// What was chosen (or given) and from where.
    #[serde(flatten)]
    pub choice: Choice,
    /// Flagellum centreline nodes (the beat's own).
    pub flagellum_nodes: usize,
    /// A-posteriori RK4 error of the per-beat displacement and rotation (free space,
    /// [`time_step_error`]); near walls the driver's local tolerance controls it instead.
    pub time_step_error_estimate: Option<f64>,
    /// The estimate of the answer's relative error the choice rests on: the ladder's head error
    /// plus the time-step estimate (what is known of the two).
    pub error_estimate: Option<f64>,
    /// Where the rule and its evidence are documented.
    pub rule: &'static str,
}

impl Record {
    /// The record of a scenario after its run (`traj`: the free run, if any).
    pub fn of(sc: &super::Scenario, traj: Option<&Trajectory>) -> Record {
        let free = matches!(sc.mode, crate::swim::Mode::Free);
        let time = traj.and_then(|t| time_step_error(t, sc.beat.length(), free));
        let error_estimate = match (sc.discretisation.head_error_estimate, time) {
            (None, None) => None,
            (h, t) => Some(h.unwrap_or(0.0) + t.unwrap_or(0.0)),
        };
        Record {
            choice: sc.discretisation.clone(),
            flagellum_nodes: sc.beat.arclengths().len(),
            time_step_error_estimate: time,
            error_estimate,
            rule: "docs/hydrodynamics.md, \"Accuracy-driven defaults\"",
        }
    }

    /// A warning when the estimate exceeds the tolerance (given keys can do that), or the time
    /// step alone uses more than its quarter of it.
    pub fn warning(&self) -> Option<String> {
        let tol = self.choice.tolerance;
        if let Some(e) = self.error_estimate.filter(|e| *e > tol) {
            return Some(format!(
                "the estimated relative error of the per-beat displacement and rotation, {e:.1e}, \
                 exceeds hydro.tolerance = {tol:e} (discretisation in summary.json)"
            ));
        }
        self.time_step_error_estimate
            .filter(|e| *e > (1.0 - HEAD_SHARE) * tol)
            .map(|e| {
                format!(
                    "the time step's estimated relative error {e:.1e} exceeds a quarter of \
                     hydro.tolerance = {tol:e}: raise run.steps_per_period"
                )
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rule_picks_the_coarsest_rung_within_half_the_tolerance() {
        assert_eq!(level_for(1e-3).force_points, 42);
        assert_eq!(level_for(1e-3).steps_per_period, 20);
        assert_eq!(level_for(5e-4).force_points, 162);
        assert_eq!(level_for(1e-4).force_points, 162);
        assert_eq!(level_for(5e-5).force_points, 362);
        assert_eq!(level_for(1e-5).force_points, 362);
        for l in LADDER.windows(2) {
            assert!(l[1].head_error < l[0].head_error && l[1].force_points > l[0].force_points);
        }
    }

    #[test]
    fn explicit_keys_override_and_rft_keeps_its_defaults() {
        let mut h = HydroSection {
            method: HydroMethod::Stokeslet,
            ..Default::default()
        };
        let mut r = RunSection::default();
        let c = choose(&h, &r, false).unwrap();
        assert_eq!((c.head_force_points, c.steps_per_period), (42, 20));
        assert_eq!(c.head_force_points_from, Source::Tolerance);
        assert_eq!(c.step_tolerance_m, None);
        let w = choose(&h, &r, true).unwrap();
        assert_eq!(w.steps_per_period, DEFAULT_STEPS_PER_PERIOD);
        assert!((w.step_tolerance_m.unwrap() - 2e-9).abs() < 1e-20);
        h.force_points = Some(92);
        r.steps_per_period = Some(30);
        let c = choose(&h, &r, false).unwrap();
        assert_eq!((c.head_force_points, c.steps_per_period), (92, 30));
        assert_eq!(c.head_error_estimate, Some(5.1e-4));
        assert_eq!(c.steps_per_period_from, Source::Config);
        let rft = choose(&HydroSection::default(), &RunSection::default(), false).unwrap();
        assert_eq!(
            (rft.head_force_points, rft.steps_per_period),
            (DEFAULT_FORCE_POINTS, 100)
        );
        assert_eq!(rft.head_error_estimate, None);
    }

    #[test]
    fn a_tolerance_outside_its_range_is_named() {
        for t in [0.0, -1.0, 1e-6, 0.5, f64::NAN] {
            let h = HydroSection {
                tolerance: Some(t),
                ..Default::default()
            };
            let e = choose(&h, &RunSection::default(), false)
                .unwrap_err()
                .to_string();
            assert!(e.contains("hydro.tolerance"), "{e}");
        }
    }

    #[test]
    fn relative_difference_is_zero_for_equal_and_scales_with_the_offset() {
        let g = Pose {
            position: glam::DVec3::new(3e-6, 0.0, 0.0),
            orientation: glam::DQuat::IDENTITY,
        };
        assert_eq!(relative_difference(&g, &g, 50e-6), 0.0);
        let h = Pose {
            position: glam::DVec3::new(3.003e-6, 0.0, 0.0),
            ..g
        };
        assert!((relative_difference(&g, &h, 50e-6) - 1e-3).abs() < 1e-9);
        // A rotation of 1e-3 × (|ΔX| / ℓ) is a relative error of 1e-3.
        let k = Pose {
            orientation: glam::DQuat::from_rotation_z(1e-3 * 3e-6 / 50e-6),
            ..g
        };
        assert!((relative_difference(&g, &k, 50e-6) - 1e-3).abs() < 1e-9);
    }
}
