//! The period map: long near-wall runs from a table of one-period displacements.
//!
//! **Why it works.** In unbounded fluid a periodic beat repeats one body-frame displacement
//! (a screw, [`super::screw`]). Near a plane wall the fluid is still invariant to sliding along
//! the wall and to turning about its normal, so the displacement over one period, started at
//! beat phase 0, depends only on the cell's state *relative to the wall*: the height h of the
//! head centroid, the pitch θ of the head axis to the wall and the roll φ about it. The
//! stroboscopic path is therefore the iteration of one map of (h, θ, φ) — plus the horizontal
//! step and the turn about the normal it produces — which we tabulate once on a grid by direct
//! one-period integrations ([`super::bounded::simulate`]) and interpolate (trilinear in
//! (h, θ, φ), φ periodic when the grid spans a full turn). We interpolate the *increments*
//! (Δh, Δθ, Δφ, the step and the turn), which vary slowly, not the new state. A 15-minute run
//! is then 13 500 table look-ups.
//!
//! **Attitude.** The orientation is q = R_z(ψ) R_y(−θ) R_x(φ): yaw ψ about the wall normal,
//! then the head axis pitched up by θ, then rolled by φ about the head axis; x along the head
//! axis, z through the head's thickness. [`WallState`] converts to and from a [`Pose`].
//!
//! **Tabulated on demand** ([`LazyPeriodMap`], what the near-wall study uses): a node's period
//! is simulated the first time an iteration needs it. What is interpolated there is the wall's
//! part of the increments only — the tabulated increments less those of the free-space
//! displacement at the same node, which is composed exactly at the actual state — and in roll
//! the interpolant is trigonometric through all the nodes of a periodic axis. A node the cell
//! cannot start from (part of it through the wall) borrows the wall's part of its nearest
//! clear neighbour; a state outside the table is simulated directly.
//!
//! **A channel** of fixed depth keeps the same three state variables (the upper wall is at a
//! fixed height above the lower one, and its kernel is invariant to sliding and turning like
//! the lower one's), so its map spans the depth and has no free-space top; the base whose
//! increments are composed exactly is one period on the mid-plane instead of free space.
//!
//! The map is checked against a direct simulation of the same cell in tests/bounded.rs, and
//! in the near-wall study against every model's direct window.

use super::bounded::{simulate, BoundedOptions, ContactBody};
use super::{Pose, Swimmer};
use crate::error::{Error, Result};
use glam::{DMat3, DQuat, DVec3};
use rayon::prelude::*;
use serde::Serialize;
use std::f64::consts::{PI, TAU};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

/// A cell's state in the lab: position, yaw about the wall normal, and the wall-relative
/// attitude (SI, radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallState {
    /// Horizontal position of the head centroid (m).
    pub x_m: f64,
    /// Horizontal position of the head centroid (m).
    pub y_m: f64,
    /// Height of the head centroid above the lower wall (m).
    pub height_m: f64,
    /// Yaw of the head axis about the wall normal (rad).
    pub yaw_rad: f64,
    /// Pitch of the head axis to the wall (rad, positive away from the lower wall).
    pub pitch_rad: f64,
    /// Roll about the head axis (rad).
    pub roll_rad: f64,
}

impl WallState {
    /// The state (h, θ, φ) at the origin, heading +x: where every tabulated period starts.
    pub fn relative(height_m: f64, pitch_rad: f64, roll_rad: f64) -> WallState {
        WallState {
            x_m: 0.0,
            y_m: 0.0,
            height_m,
            yaw_rad: 0.0,
            pitch_rad,
            roll_rad,
        }
    }

    /// The pose of this state above the wall z = `wall_z`.
    pub fn pose(&self, wall_z: f64) -> Pose {
        Pose {
            position: DVec3::new(self.x_m, self.y_m, wall_z + self.height_m),
            orientation: DQuat::from_rotation_z(self.yaw_rad)
                * DQuat::from_rotation_y(-self.pitch_rad)
                * DQuat::from_rotation_x(self.roll_rad),
        }
    }

    /// The state of `pose` above the wall z = `wall_z`.
    pub fn from_pose(pose: &Pose, wall_z: f64) -> WallState {
        let m = DMat3::from_quat(pose.orientation.normalize());
        // Columns: body axes in the lab. M = R_z(ψ) R_y(β) R_x(φ), β = −θ.
        let ex = m.x_axis;
        let pitch = ex.z.clamp(-1.0, 1.0).asin();
        let yaw = ex.y.atan2(ex.x);
        // Roll from the body y and z axes' vertical components: (R_x(φ) ŷ)… in the pitched frame.
        let roll = m.y_axis.z.atan2(m.z_axis.z);
        WallState {
            x_m: pose.position.x,
            y_m: pose.position.y,
            height_m: pose.position.z - wall_z,
            yaw_rad: yaw,
            pitch_rad: pitch,
            roll_rad: roll,
        }
    }
}

/// The grid the map is tabulated on.
#[derive(Debug, Clone, PartialEq)]
pub struct MapGrid {
    /// Heights of the head centroid above the wall (m), increasing.
    pub heights_m: Vec<f64>,
    /// Pitches (rad), increasing.
    pub pitches_rad: Vec<f64>,
    /// Rolls (rad), increasing. With `roll_periodic` they must be evenly spaced over a full
    /// turn from the first (the last not repeated).
    pub rolls_rad: Vec<f64>,
    /// Whether roll wraps around.
    pub roll_periodic: bool,
}

impl MapGrid {
    /// Check the axes.
    pub fn validate(&self) -> Result<()> {
        for (f, v, min) in [
            ("map.heights_m", &self.heights_m, 2),
            ("map.pitches_rad", &self.pitches_rad, 2),
            (
                "map.rolls_rad",
                &self.rolls_rad,
                if self.roll_periodic { 3 } else { 2 },
            ),
        ] {
            if v.len() < min
                || v.windows(2)
                    .any(|w| w[0].is_nan() || w[1].is_nan() || w[1] <= w[0])
                || v.iter().any(|x| !x.is_finite())
            {
                return Err(Error::param(
                    f,
                    format!("{v:?}"),
                    format!("needs at least {min} increasing finite values"),
                ));
            }
        }
        if self.roll_periodic {
            let n = self.rolls_rad.len() as f64;
            let d = TAU / n;
            let even = self
                .rolls_rad
                .iter()
                .enumerate()
                .all(|(i, r)| (r - (self.rolls_rad[0] + d * i as f64)).abs() < 1e-9);
            if !even {
                return Err(Error::param(
                    "map.rolls_rad",
                    format!("{:?}", self.rolls_rad),
                    "a periodic roll axis must be evenly spaced over one turn",
                ));
            }
        }
        Ok(())
    }

    fn len(&self) -> usize {
        self.heights_m.len() * self.pitches_rad.len() * self.rolls_rad.len()
    }

    fn index(&self, i: usize, j: usize, k: usize) -> usize {
        (i * self.pitches_rad.len() + j) * self.rolls_rad.len() + k
    }

    /// (height, pitch, roll) of grid node `n`.
    fn state(&self, n: usize) -> (f64, f64, f64) {
        let nr = self.rolls_rad.len();
        let np = self.pitches_rad.len();
        (
            self.heights_m[n / (np * nr)],
            self.pitches_rad[(n / nr) % np],
            self.rolls_rad[n % nr],
        )
    }
}

/// `opts` for exactly one period, one sample at its end.
fn one_period(opts: &BoundedOptions, period: f64) -> BoundedOptions {
    BoundedOptions {
        duration_s: period,
        samples_per_period: 1,
        ..*opts
    }
}

/// One tabulated period: the increments of the state over one beat period started at phase 0,
/// the horizontal step in the frame of the initial heading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapEntry {
    /// Step along the initial heading (m).
    pub forward_m: f64,
    /// Step to the left of the initial heading (m).
    pub left_m: f64,
    /// Change of height (m).
    pub d_height_m: f64,
    /// Turn about the wall normal (rad).
    pub d_yaw_rad: f64,
    /// Change of pitch (rad).
    pub d_pitch_rad: f64,
    /// Change of roll (rad, wrapped to (−π, π]).
    pub d_roll_rad: f64,
}

impl MapEntry {
    /// No motion.
    pub const ZERO: MapEntry = MapEntry {
        forward_m: 0.0,
        left_m: 0.0,
        d_height_m: 0.0,
        d_yaw_rad: 0.0,
        d_pitch_rad: 0.0,
        d_roll_rad: 0.0,
    };

    /// The increments from `s0` (at the origin, heading +x, as [`WallState::relative`]) to
    /// `s1`.
    fn between(s0: &WallState, s1: &WallState) -> MapEntry {
        MapEntry {
            forward_m: s1.x_m,
            left_m: s1.y_m,
            d_height_m: s1.height_m - s0.height_m,
            d_yaw_rad: wrap(s1.yaw_rad),
            d_pitch_rad: s1.pitch_rad - s0.pitch_rad,
            d_roll_rad: wrap(s1.roll_rad - s0.roll_rad),
        }
    }

    /// self − o, the angles wrapped.
    fn minus(&self, o: &MapEntry) -> MapEntry {
        MapEntry {
            forward_m: self.forward_m - o.forward_m,
            left_m: self.left_m - o.left_m,
            d_height_m: self.d_height_m - o.d_height_m,
            d_yaw_rad: wrap(self.d_yaw_rad - o.d_yaw_rad),
            d_pitch_rad: self.d_pitch_rad - o.d_pitch_rad,
            d_roll_rad: wrap(self.d_roll_rad - o.d_roll_rad),
        }
    }

    /// self + o, the angles wrapped.
    fn plus(&self, o: &MapEntry) -> MapEntry {
        MapEntry {
            forward_m: self.forward_m + o.forward_m,
            left_m: self.left_m + o.left_m,
            d_height_m: self.d_height_m + o.d_height_m,
            d_yaw_rad: wrap(self.d_yaw_rad + o.d_yaw_rad),
            d_pitch_rad: self.d_pitch_rad + o.d_pitch_rad,
            d_roll_rad: wrap(self.d_roll_rad + o.d_roll_rad),
        }
    }

    /// Σ wᵢ eᵢ, the angle increments unwrapped to within π of the first entry's so a turn
    /// near ±π is not averaged with its wrapped image.
    fn weighted(terms: &[(f64, MapEntry)]) -> MapEntry {
        let (r_yaw, r_roll) = terms
            .first()
            .map_or((0.0, 0.0), |(_, e)| (e.d_yaw_rad, e.d_roll_rad));
        let near = |a: f64, r: f64| r + wrap(a - r);
        let mut o = MapEntry::ZERO;
        for (w, e) in terms {
            o.forward_m += w * e.forward_m;
            o.left_m += w * e.left_m;
            o.d_height_m += w * e.d_height_m;
            o.d_yaw_rad += w * near(e.d_yaw_rad, r_yaw);
            o.d_pitch_rad += w * e.d_pitch_rad;
            o.d_roll_rad += w * near(e.d_roll_rad, r_roll);
        }
        o.d_yaw_rad = wrap(o.d_yaw_rad);
        o.d_roll_rad = wrap(o.d_roll_rad);
        o
    }
}

/// Where a state falls in the grid: the grid nodes whose entries interpolate it and their
/// weights — bilinear in (height, pitch); in roll linear, or, on a periodic roll axis of N
/// evenly spaced nodes, the trigonometric interpolant through all N (exact for the harmonics
/// up to N/2 that a rolling beat's map is made of; Trefethen, *Spectral Methods in MATLAB*,
/// ch. 3: the periodic sinc sin(Nu/2) cot(u/2)/N for even N, sin(Nu/2)/(N sin(u/2)) for odd).
struct Stencil {
    nodes: Vec<(usize, f64)>,
}

impl Stencil {
    fn of(grid: &MapGrid, height_m: f64, pitch_rad: f64, roll_rad: f64) -> Result<Stencil> {
        let locate = |axis: &[f64], v: f64, name: &str| -> Result<(usize, f64)> {
            let n = axis.len();
            if !(v >= axis[0] && v <= axis[n - 1]) {
                return Err(Error::Numerical {
                    method: "period map".into(),
                    why: format!(
                        "the {name} {v:.6e} left the table [{:.6e}, {:.6e}]: tabulate a wider range",
                        axis[0],
                        axis[n - 1]
                    ),
                });
            }
            let i = axis.partition_point(|x| *x <= v).clamp(1, n - 1) - 1;
            Ok((i, (v - axis[i]) / (axis[i + 1] - axis[i])))
        };
        let (i, ti) = locate(&grid.heights_m, height_m, "height (m)")?;
        let (j, tj) = locate(&grid.pitches_rad, pitch_rad, "pitch (rad)")?;
        let nr = grid.rolls_rad.len();
        let rolls: Vec<(usize, f64)> = if grid.roll_periodic {
            let d = TAU / nr as f64;
            let u0 = (roll_rad - grid.rolls_rad[0]).rem_euclid(TAU);
            let exact = (0..nr).find(|k| {
                let u = wrap(u0 - d * *k as f64);
                u.abs() < 1e-12
            });
            match exact {
                Some(k) => vec![(k, 1.0)],
                None => (0..nr)
                    .map(|k| {
                        let u = u0 - d * k as f64;
                        let n = nr as f64;
                        let w = if nr % 2 == 0 {
                            (0.5 * n * u).sin() / ((0.5 * u).tan() * n)
                        } else {
                            (0.5 * n * u).sin() / ((0.5 * u).sin() * n)
                        };
                        (k, w)
                    })
                    .collect(),
            }
        } else {
            let (k, t) = locate(&grid.rolls_rad, roll_rad, "roll (rad)")?;
            vec![(k, 1.0 - t), (k + 1, t)]
        };
        let mut nodes = Vec::with_capacity(4 * rolls.len());
        for (a, wa) in [(i, 1.0 - ti), (i + 1, ti)] {
            for (b, wb) in [(j, 1.0 - tj), (j + 1, tj)] {
                for &(c, wc) in &rolls {
                    let w = wa * wb * wc;
                    if w != 0.0 {
                        nodes.push((grid.index(a, b, c), w));
                    }
                }
            }
        }
        Ok(Stencil { nodes })
    }

    /// The interpolated entry, `get` giving the entry of a grid node.
    fn apply(&self, get: impl Fn(usize) -> Result<MapEntry>) -> Result<MapEntry> {
        let terms = self
            .nodes
            .iter()
            .map(|&(n, w)| Ok((w, get(n)?)))
            .collect::<Result<Vec<_>>>()?;
        Ok(MapEntry::weighted(&terms))
    }
}

/// The missing-entry error of grid node `n`.
fn missing(grid: &MapGrid, n: usize) -> Error {
    let nr = grid.rolls_rad.len();
    let np = grid.pitches_rad.len();
    let (a, b, c) = (n / (np * nr), (n / nr) % np, n % nr);
    Error::Numerical {
        method: "period map".into(),
        why: format!(
            "no tabulated period at height {:.3} µm, pitch {:.2}°, roll {:.2}° (the cell would start through the wall)",
            grid.heights_m[a] * 1e6,
            grid.pitches_rad[b].to_degrees(),
            grid.rolls_rad[c].to_degrees()
        ),
    }
}

/// One tabulated grid node: its entry (`None` where the cell would start through the wall or
/// the period could not be integrated), the solves it took and the closest gap of its period.
#[derive(Debug, Clone, Copy)]
struct Node {
    entry: Option<MapEntry>,
    evaluations: usize,
    min_gap_m: f64,
}

/// One period of [`simulate`] from the wall-relative state (h, θ, φ) at the origin, heading +x.
fn tabulate(
    swimmer: &Swimmer<'_>,
    body: &ContactBody,
    wall_z: f64,
    one: &BoundedOptions,
    state: (f64, f64, f64),
) -> Node {
    tabulate_in(swimmer, body, wall_z, one, state, &Pose::IDENTITY)
}

/// [`tabulate`] with the state read in the frame `frame` of the body (the state is the pose
/// of body ∘ frame).
fn tabulate_in(
    swimmer: &Swimmer<'_>,
    body: &ContactBody,
    wall_z: f64,
    one: &BoundedOptions,
    (height_m, pitch_rad, roll_rad): (f64, f64, f64),
    frame: &Pose,
) -> Node {
    let s0 = WallState::relative(height_m, pitch_rad, roll_rad);
    let start = s0.pose(wall_z).compose(&frame.inverse());
    match simulate(swimmer, body, &start, one, &mut |_| {}) {
        Ok(run) => {
            let s1 = WallState::from_pose(&run.poses.last().unwrap().compose(frame), wall_z);
            Node {
                entry: Some(MapEntry::between(&s0, &s1)),
                evaluations: run.evaluations,
                min_gap_m: run.summary.min_gap_m,
            }
        }
        Err(_) => Node {
            entry: None,
            evaluations: 0,
            min_gap_m: f64::NAN,
        },
    }
}

/// The state after one period with increments `e` from `s`.
fn advance_state(s: &WallState, e: &MapEntry) -> WallState {
    let (sin, cos) = s.yaw_rad.sin_cos();
    WallState {
        x_m: s.x_m + cos * e.forward_m - sin * e.left_m,
        y_m: s.y_m + sin * e.forward_m + cos * e.left_m,
        height_m: s.height_m + e.d_height_m,
        yaw_rad: wrap(s.yaw_rad + e.d_yaw_rad),
        pitch_rad: s.pitch_rad + e.d_pitch_rad,
        roll_rad: wrap(s.roll_rad + e.d_roll_rad),
    }
}

/// The wall height and the beat period of a swimmer in a fluid bounded below by a wall (one
/// wall or a channel of fixed depth: the upper wall is then at a fixed height, so the state
/// relative to the walls is still (h, θ, φ)).
fn wall_and_period(swimmer: &Swimmer<'_>) -> Result<(f64, f64)> {
    let wall_z =
        swimmer.hydro().boundary().lower_z().ok_or_else(|| {
            Error::Unsupported("a period map needs a fluid bounded by a wall".into())
        })?;
    let period = swimmer
        .beat()
        .period()
        .ok_or_else(|| Error::Unsupported("a period map needs a periodic beat".into()))?;
    Ok((wall_z, period))
}

/// The angle `a` (rad) wrapped to (−π, π].
pub fn wrap(a: f64) -> f64 {
    let mut x = (a + PI).rem_euclid(TAU) - PI;
    if x <= -PI {
        x += TAU;
    }
    x
}

/// A tabulated period map (see the module docs).
#[derive(Debug, Clone)]
pub struct PeriodMap {
    /// The grid.
    pub grid: MapGrid,
    /// One entry per grid node (`None` where the cell would start through the wall or the
    /// period could not be integrated).
    pub entries: Vec<Option<MapEntry>>,
    /// The beat period (s).
    pub period_s: f64,
    /// Height of the wall (m).
    pub wall_z_m: f64,
    /// Smallest gap between the cell and the wall during each tabulated period (m): where
    /// it is below the contact range the repulsion acted and the map changes fast with the
    /// state, so the grid must be fine there.
    pub min_gap_m: Vec<f64>,
    /// Mobility solves spent building the table.
    pub evaluations: usize,
    /// Above the table: the body-frame displacement per period in unbounded fluid (the screw
    /// of [`super::Swimmer::run`]), composed as is for states higher than the table's top.
    pub free_space: Option<Pose>,
}

impl PeriodMap {
    /// Tabulate the map of `swimmer` (its fluid bounded by one wall) on `grid`: one period of
    /// [`simulate`] with `opts` (its duration is replaced by the period) from every node, in
    /// parallel. `progress(fraction)` is called as entries finish.
    pub fn build(
        swimmer: &Swimmer<'_>,
        body: &ContactBody,
        grid: MapGrid,
        opts: &BoundedOptions,
        progress: &(dyn Fn(f64) + Sync),
    ) -> Result<PeriodMap> {
        grid.validate()?;
        let (wall_z, period) = wall_and_period(swimmer)?;
        let one = one_period(opts, period);
        let done = std::sync::atomic::AtomicUsize::new(0);
        let total = grid.len();
        let results: Vec<Node> = (0..total)
            .into_par_iter()
            .map(|n| {
                let node = tabulate(swimmer, body, wall_z, &one, grid.state(n));
                let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                progress(k as f64 / total as f64);
                node
            })
            .collect();
        Ok(PeriodMap {
            min_gap_m: results.iter().map(|r| r.min_gap_m).collect(),
            evaluations: results.iter().map(|r| r.evaluations).sum(),
            entries: results.into_iter().map(|r| r.entry).collect(),
            grid,
            period_s: period,
            wall_z_m: wall_z,
            free_space: None,
        })
    }

    /// The interpolated increments at the wall-relative state (h, θ, φ); an error when the
    /// state is outside the grid or next to a missing entry.
    pub fn entry(&self, height_m: f64, pitch_rad: f64, roll_rad: f64) -> Result<MapEntry> {
        Stencil::of(&self.grid, height_m, pitch_rad, roll_rad)?
            .apply(|n| self.entries[n].ok_or_else(|| missing(&self.grid, n)))
    }

    /// Use `g`, the free-space body-frame displacement per period, for states above the
    /// table (the wall's effect there is below what the table resolves; choose the top of the
    /// grid accordingly — at 500 µm it changes the speed by < 1e-5).
    pub fn with_free_space(mut self, g: Pose) -> PeriodMap {
        self.free_space = Some(g);
        self
    }

    /// One period from `s`.
    pub fn step(&self, s: &WallState) -> Result<WallState> {
        if let (Some(g), Some(top)) = (self.free_space, self.grid.heights_m.last()) {
            if s.height_m > *top {
                let p = s.pose(self.wall_z_m).compose(&g);
                return Ok(WallState::from_pose(&p, self.wall_z_m));
            }
        }
        let e = self.entry(s.height_m, s.pitch_rad, s.roll_rad)?;
        Ok(advance_state(s, &e))
    }

    /// The stroboscopic states after 0, 1, …, `periods` periods from `start`.
    pub fn iterate(&self, start: &WallState, periods: usize) -> Result<Vec<WallState>> {
        let mut out = Vec::with_capacity(periods + 1);
        out.push(*start);
        let mut s = *start;
        for _ in 0..periods {
            s = self.step(&s)?;
            out.push(s);
        }
        Ok(out)
    }

    /// Number of grid nodes.
    pub fn len(&self) -> usize {
        self.grid.len()
    }

    /// True when the grid is empty (never, once built).
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}

/// The swimming frame of a cell whose body moves by `g` per period in unbounded fluid: its
/// x axis along the screw axis of g (the axis of its rotation, pointed along its step), its
/// origin on that axis (the point of it nearest the head centroid). In that frame the
/// free-space period is a roll about x and a step along x, so far from a wall the stroboscopic
/// height, pitch and yaw of the frame stay fixed instead of swinging with the roll as the head
/// centroid and head axis of a rolling cell do: the states a cell visits near a wall are then
/// all the rolls at a few heights and pitches, which is what the grid's nodes are. When g
/// hardly rotates the axis is the step's direction through the head centroid.
///
/// With R the rotation of g by α about n and d its step (body frame), a body point c maps to
/// d + R c; the axis is the set of c with (I − R) c = d⊥ = d − (d·n) n, whose point
/// perpendicular to n is c = ((1 − cos α) d⊥ + sin α n × d⊥) / (2 (1 − cos α)).
pub fn swimming_frame(g: &Pose) -> Pose {
    let (axis, angle) = g.orientation.normalize().to_axis_angle();
    let step = g.position;
    let rotates = angle.abs() > 1e-3 && axis.is_finite() && axis.length() > 0.5;
    let (dir, centre) = if rotates {
        let n = axis.normalize();
        let d_perp = step - n * step.dot(n);
        let (sin, cos) = angle.sin_cos();
        let c = (d_perp * (1.0 - cos) + n.cross(d_perp) * sin) / (2.0 * (1.0 - cos));
        (if n.dot(step) >= 0.0 { n } else { -n }, c)
    } else if step.length() > 0.0 {
        (step.normalize(), DVec3::ZERO)
    } else {
        (DVec3::X, DVec3::ZERO)
    };
    Pose {
        position: centre,
        orientation: DQuat::from_rotation_arc(DVec3::X, dir),
    }
}

/// How one period of a [`LazyPeriodMap`] was taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepSource {
    /// Interpolated from the table.
    Table,
    /// Above the table: the free-space displacement composed.
    FreeSpace,
    /// Simulated directly: the state was outside the table or next to a state the cell cannot
    /// start from.
    Direct,
}

/// What a [`LazyPeriodMap`] spent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct LazyMapCost {
    /// Grid nodes tabulated (each one period of the direct driver).
    pub tabulated: usize,
    /// Of them, nodes where the cell cannot start (through a wall) or the period failed.
    pub missing: usize,
    /// Periods simulated directly because the table could not answer.
    pub direct_periods: usize,
    /// Look-ups of a node the cell cannot start from, answered by its nearest node towards
    /// pitch 0 that it can.
    pub substituted: usize,
    /// Mobility solves over all of it.
    pub evaluations: usize,
}

/// A period map tabulated on demand: a grid node's period is simulated the first time an
/// iteration needs it, then kept. A deterministic cell visits a thin sheet of the
/// (h, θ, φ) box — an escaping cell climbs at a nearly fixed pitch, a captured one settles —
/// so only the nodes around its path are paid for. Where the table cannot answer (outside
/// its range, or next to a node the cell cannot start from), that period is simulated
/// directly (counted, and bounded by `max_direct_periods`); above the table's top the
/// free-space displacement is composed. Every period is therefore either interpolated
/// between direct one-period runs or is one.
pub struct LazyPeriodMap<'a> {
    swimmer: &'a Swimmer<'a>,
    body: &'a ContactBody,
    grid: MapGrid,
    one: BoundedOptions,
    wall_z: f64,
    period: f64,
    nodes: Vec<OnceLock<Node>>,
    /// The base displacement per period (swimming frame): free space above one wall, the
    /// mid-plane's in a channel.
    base: Pose,
    /// A channel's mid-plane height above the lower wall (m): blocked nodes borrow towards
    /// it, and the table spans the depth. `None` (one wall): above the table's top `base` is
    /// composed as is.
    mid_plane_m: Option<f64>,
    frame: Pose,
    max_direct_periods: usize,
    direct_periods: AtomicUsize,
    direct_evaluations: AtomicUsize,
    substituted: AtomicUsize,
}

impl<'a> LazyPeriodMap<'a> {
    /// The screw of the base displacement per period: one period far from every wall (1 mm
    /// above a single wall) — the cell's free-space swimming by the same nonlocal method — or,
    /// in a channel, on its mid-plane. Its progression speed is the baseline the wall's effect
    /// is measured against.
    pub fn base_screw(&self) -> crate::swim::Screw {
        crate::swim::Screw::new(&Pose::IDENTITY, &self.base, self.period)
    }

    /// An empty table of `swimmer` (a fluid bounded below by a wall, or a channel) on `grid`,
    /// each node one period of [`simulate`] with `opts`; above the grid's top height the
    /// free-space displacement per period is composed, measured once by one period 1 mm above
    /// the wall. In a channel the base displacement is one period on its mid-plane and the
    /// table spans the depth.
    pub fn new(
        swimmer: &'a Swimmer<'a>,
        body: &'a ContactBody,
        grid: MapGrid,
        opts: &BoundedOptions,
        max_direct_periods: usize,
    ) -> Result<LazyPeriodMap<'a>> {
        grid.validate()?;
        let (wall_z, period) = wall_and_period(swimmer)?;
        let one = one_period(opts, period);
        // One period far from every wall (1 mm above a single wall; a channel's mid-plane):
        // the free-space displacement g, and from it the swimming frame.
        let (far_m, channel) = match swimmer.hydro().boundary().upper_z() {
            Some(top) => (0.5 * (top - wall_z), true),
            None => (1e-3, false),
        };
        let p0 = WallState::relative(far_m, 0.0, 0.0).pose(wall_z);
        let run = simulate(swimmer, body, &p0, &one, &mut |_| {})?;
        let g = p0.inverse().compose(run.poses.last().unwrap());
        let frame = swimming_frame(&g);
        let base = frame.inverse().compose(&g).compose(&frame);
        let nodes = (0..grid.len()).map(|_| OnceLock::new()).collect();
        Ok(LazyPeriodMap {
            swimmer,
            body,
            grid,
            one,
            wall_z,
            period,
            nodes,
            base,
            mid_plane_m: channel.then_some(far_m),
            frame,
            max_direct_periods,
            direct_periods: AtomicUsize::new(0),
            direct_evaluations: AtomicUsize::new(0),
            substituted: AtomicUsize::new(0),
        })
    }

    /// The beat period (s).
    pub fn period_s(&self) -> f64 {
        self.period
    }

    /// The state of the cell at `pose` (head centroid and body axes) as this map reads it: the
    /// position and attitude of its swimming frame ([`swimming_frame`]) — `height_m` is the
    /// height of the swimming axis (through the point of it nearest the head centroid),
    /// `pitch_rad` the pitch of the swimming axis to the wall, `roll_rad` the roll about it.
    pub fn state_of(&self, pose: &Pose) -> WallState {
        WallState::from_pose(&pose.compose(&self.frame), self.wall_z)
    }

    /// The cell's pose (head centroid and body axes) at the map state `s`.
    pub fn pose_of(&self, s: &WallState) -> Pose {
        s.pose(self.wall_z).compose(&self.frame.inverse())
    }

    /// What the table and the direct periods have cost so far.
    pub fn cost(&self) -> LazyMapCost {
        let done: Vec<&Node> = self.nodes.iter().filter_map(|n| n.get()).collect();
        LazyMapCost {
            tabulated: done.len(),
            missing: done.iter().filter(|n| n.entry.is_none()).count(),
            direct_periods: self.direct_periods.load(Ordering::Relaxed),
            substituted: self.substituted.load(Ordering::Relaxed),
            evaluations: done.iter().map(|n| n.evaluations).sum::<usize>()
                + self.direct_evaluations.load(Ordering::Relaxed),
        }
    }

    /// The increments over one period from (h, θ, φ) of the base displacement alone: above
    /// one wall the free-space displacement, the part of the map the wall does not cause,
    /// known exactly; in a channel the mid-plane's, so the table holds only how the walls'
    /// effect changes away from it.
    fn free_entry(&self, height_m: f64, pitch_rad: f64, roll_rad: f64) -> MapEntry {
        let s0 = WallState::relative(height_m, pitch_rad, roll_rad);
        let s1 = WallState::from_pose(&s0.pose(self.wall_z).compose(&self.base), self.wall_z);
        MapEntry::between(&s0, &s1)
    }

    /// The node's tabulated period, computed now if it was not yet.
    fn node(&self, n: usize) -> &Node {
        self.nodes[n].get_or_init(|| {
            tabulate_in(
                self.swimmer,
                self.body,
                self.wall_z,
                &self.one,
                self.grid.state(n),
                &self.frame,
            )
        })
    }

    /// The wall's part of node `n`'s increments (its entry less the free-space increments at
    /// the node). Where the cell cannot start at the node (a point of it through the wall),
    /// the residual of the nearest node at the same height and roll where it can stands in
    /// (pitch one step nearer level first, then the other side, then farther; then the
    /// nodes towards the fluid's middle: above, or in a channel towards its mid-plane),
    /// counted in `substituted`. Such a node lies next to states where the
    /// flagellum touches the wall, so these look-ups carry the map's largest errors; the
    /// check against a direct run measures them.
    fn residual(&self, n: usize) -> Option<MapEntry> {
        let of = |m: usize| {
            self.node(m).entry.map(|e| {
                let (h, p, r) = self.grid.state(m);
                e.minus(&self.free_entry(h, p, r))
            })
        };
        if let Some(r) = of(n) {
            return Some(r);
        }
        let (nr, np) = (self.grid.rolls_rad.len(), self.grid.pitches_rad.len());
        let nh = self.grid.heights_m.len();
        let (i, j, k) = (n / (np * nr), (n / nr) % np, n % nr);
        // Same height and roll, pitch one step nearer level first (a level cell is the one
        // most likely clear of the wall), then the other side, then farther.
        let level_below = self.grid.pitches_rad[j] > 0.0;
        let mut candidates = Vec::new();
        for d in 1..np {
            let (near, far) = (j.checked_sub(d), (j + d < np).then_some(j + d));
            let (first, second) = if level_below {
                (near, far)
            } else {
                (far, near)
            };
            candidates.extend(first.into_iter().chain(second).map(|jj| (i, jj)));
        }
        // Then at the same pitch, away from the nearer wall.
        let away: Vec<usize> = match self.mid_plane_m {
            Some(mid) if self.grid.heights_m[i] > mid => (0..i).rev().collect(),
            _ => (i + 1..nh).collect(),
        };
        candidates.extend(away.into_iter().map(|ii| (ii, j)));
        for (ii, jj) in candidates {
            if let Some(r) = of(self.grid.index(ii, jj, k)) {
                self.substituted.fetch_add(1, Ordering::Relaxed);
                return Some(r);
            }
        }
        None
    }

    /// One period from `s` and how it was taken. Interpolated is the wall's part of the
    /// increments only (the residual after the free-space displacement, which is composed
    /// exactly at `s`): the head-axis pitch and roll of a rolling cell swing by tens of
    /// degrees within a few periods, and that swing is the free-space kinematics, not the
    /// wall's, so the residual varies far more gently over the grid than the increments.
    pub fn step(&self, s: &WallState) -> Result<(WallState, StepSource)> {
        if let (None, Some(top)) = (self.mid_plane_m, self.grid.heights_m.last()) {
            if s.height_m > *top {
                let p = s.pose(self.wall_z).compose(&self.base);
                return Ok((WallState::from_pose(&p, self.wall_z), StepSource::FreeSpace));
            }
        }
        if let Ok(st) = Stencil::of(&self.grid, s.height_m, s.pitch_rad, s.roll_rad) {
            st.nodes.par_iter().for_each(|&(n, _)| {
                self.node(n);
            });
            let residual = st.apply(|n| self.residual(n).ok_or_else(|| missing(&self.grid, n)));
            if let Ok(r) = residual {
                let e = self
                    .free_entry(s.height_m, s.pitch_rad, s.roll_rad)
                    .plus(&r);
                return Ok((advance_state(s, &e), StepSource::Table));
            }
        }
        let used = self.direct_periods.fetch_add(1, Ordering::Relaxed);
        if used >= self.max_direct_periods {
            return Err(Error::Numerical {
                method: "period map".into(),
                why: format!(
                    "the cell stays where the table cannot answer (height {:.2} µm, pitch {:.1}°): {} periods simulated directly, the limit",
                    s.height_m * 1e6,
                    s.pitch_rad.to_degrees(),
                    self.max_direct_periods
                ),
            });
        }
        let run = simulate(
            self.swimmer,
            self.body,
            &self.pose_of(s),
            &self.one,
            &mut |_| {},
        )?;
        self.direct_evaluations
            .fetch_add(run.evaluations, Ordering::Relaxed);
        Ok((self.state_of(run.poses.last().unwrap()), StepSource::Direct))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A map whose entries are a known function of (h, θ, φ).
    fn synthetic(nr: usize, f: impl Fn(f64, f64, f64) -> MapEntry) -> PeriodMap {
        let grid = MapGrid {
            heights_m: vec![2e-6, 4e-6, 8e-6],
            pitches_rad: vec![-0.2, 0.0, 0.2],
            rolls_rad: (0..nr).map(|k| TAU * k as f64 / nr as f64).collect(),
            roll_periodic: true,
        };
        let entries = (0..grid.len())
            .map(|n| {
                let (h, p, r) = grid.state(n);
                Some(f(h, p, r))
            })
            .collect();
        PeriodMap {
            min_gap_m: vec![1.0; grid.len()],
            grid,
            entries,
            period_s: 0.05,
            wall_z_m: 0.0,
            evaluations: 0,
            free_space: None,
        }
    }

    #[test]
    fn the_roll_interpolant_is_exact_for_low_harmonics_and_bilinear_in_height_and_pitch() {
        // Linear in h and θ, harmonics 0–3 in φ: reproduced to round-off between the nodes,
        // for even and odd node counts.
        let f = |h: f64, p: f64, r: f64| MapEntry {
            forward_m: 1e-6 + 0.3 * h + 2e-7 * p,
            left_m: 1e-7 * (r.cos() - 0.5 * (2.0 * r).sin()),
            d_height_m: 1e-8 * (0.2 + (3.0 * r).cos()) + 1e-3 * h,
            d_yaw_rad: 0.01 * r.sin(),
            d_pitch_rad: 0.02 * (2.0 * r).cos() + 0.1 * p,
            d_roll_rad: 1.5 + 0.1 * r.cos(),
        };
        for nr in [8, 9] {
            let map = synthetic(nr, f);
            for &(h, p, r) in &[(3e-6, 0.05, 0.4), (7.9e-6, -0.17, 5.9), (2e-6, 0.2, -2.0)] {
                let got = map.entry(h, p, r).unwrap();
                let want = f(h, p, r);
                for (g, w, scale) in [
                    (got.forward_m, want.forward_m, 1e-6),
                    (got.left_m, want.left_m, 1e-7),
                    (got.d_height_m, want.d_height_m, 1e-8),
                    (got.d_yaw_rad, want.d_yaw_rad, 0.01),
                    (got.d_pitch_rad, want.d_pitch_rad, 0.02),
                    (got.d_roll_rad, want.d_roll_rad, 0.1),
                ] {
                    assert!(
                        (g - w).abs() < 1e-9 * scale,
                        "N={nr} ({h}, {p}, {r}): {g} vs {w}"
                    );
                }
            }
        }
    }

    #[test]
    fn turns_near_half_a_revolution_are_not_averaged_with_their_wrapped_image() {
        // d_roll ≈ ±π on either side of the wrap: the interpolant stays near π, not 0.
        let map = synthetic(8, |_, _, r| MapEntry {
            d_roll_rad: wrap(PI - 0.05 + 0.1 * r.cos()),
            ..MapEntry::ZERO
        });
        let e = map.entry(3e-6, 0.0, 0.3).unwrap();
        assert!(e.d_roll_rad.abs() > 3.0, "{}", e.d_roll_rad);
        let want = wrap(PI - 0.05 + 0.1 * 0.3_f64.cos());
        assert!(wrap(e.d_roll_rad - want).abs() < 1e-9);
    }

    #[test]
    fn a_state_outside_the_table_or_next_to_a_blocked_node_is_an_error() {
        let mut map = synthetic(8, |_, _, _| MapEntry::ZERO);
        assert!(map.entry(1e-6, 0.0, 0.0).is_err());
        assert!(map.entry(3e-6, 0.3, 0.0).is_err());
        map.entries[0] = None;
        let e = map.entry(2.5e-6, -0.1, 0.2).unwrap_err().to_string();
        assert!(e.contains("through the wall"), "{e}");
    }

    #[test]
    fn wall_state_round_trips_through_a_pose() {
        for &(yaw, pitch, roll) in &[(0.3, 0.2, -1.1), (-2.9, -0.7, 2.5), (1.0, 0.0, 0.0)] {
            let s = WallState {
                x_m: 1.0,
                y_m: -2.0,
                height_m: 5e-6,
                yaw_rad: yaw,
                pitch_rad: pitch,
                roll_rad: roll,
            };
            let b = WallState::from_pose(&s.pose(0.5), 0.5);
            for (u, v) in [
                (s.yaw_rad, b.yaw_rad),
                (s.pitch_rad, b.pitch_rad),
                (s.roll_rad, b.roll_rad),
                (s.height_m, b.height_m),
            ] {
                assert!((u - v).abs() < 1e-12, "{s:?} {b:?}");
            }
            // Pitch is the head axis' elevation.
            let axis = s.pose(0.0).orientation * DVec3::X;
            assert!((axis.z - pitch.sin()).abs() < 1e-12);
        }
        assert!((wrap(3.5) - (3.5 - TAU)).abs() < 1e-15);
        assert_eq!(wrap(PI), PI);
    }
}
