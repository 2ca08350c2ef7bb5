//! Where the fluid ends: no boundary, one no-slip plane wall, or a channel of two.
//!
//! Walls are horizontal planes of the lab frame (normal +z): observation chambers and dishes
//! are, and it is what makes the problem invariant to sliding along the walls and turning about
//! their normal — the forces on a cell depend on its height and attitude only. The lower wall
//! enters the nonlocal solver exactly through its kernel, the regularised Blakelet
//! ([`super::blakelet`]). A channel's upper wall enters the fast solver the same way: its
//! mirrored Blakelet image plus the walls' mutual reflections, a smooth remainder computed
//! exactly and tabulated ([`super::channel`]). The reference solver keeps an independent
//! second wall to check it against, a [`PlatePatch`]: a square of regularised Stokeslets
//! (Blakelets of the lower wall, so the patch's own flow keeps the lower wall no-slip) centred
//! under the cell and turning with its heading, on which the no-slip condition is imposed at the
//! force points (Gallagher & Smith 2018 use finite plates); because it moves with the cell the
//! invariance is kept exactly. Its size and resolution are set by the convergence test in
//! docs/boundaries.md.

use crate::error::{Error, Result};
use crate::pose::Pose;
use glam::DVec3;

/// The boundary of the fluid (lab frame, SI).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Boundary {
    /// Unbounded fluid.
    #[default]
    None,
    /// One no-slip plane wall z = `z_m`, fluid above.
    Wall {
        /// Height of the wall (m).
        z_m: f64,
    },
    /// Two no-slip walls z = `z_m` and z = `z_m + depth_m`, fluid between.
    Channel {
        /// Height of the lower wall (m).
        z_m: f64,
        /// Distance between the walls (m).
        depth_m: f64,
    },
}

impl Boundary {
    /// Check the fields; errors name the config keys.
    pub fn validate(&self) -> Result<()> {
        let limit = crate::limits::MAX_POSITION_UM;
        let height = |z_m: f64| {
            if z_m.is_finite() && z_m.abs() <= limit * 1e-6 {
                Ok(())
            } else {
                Err(Error::param(
                    "boundary.wall_z_um",
                    z_m * 1e6,
                    format!("must be a finite height (µm) within ±{limit:e}"),
                ))
            }
        };
        match *self {
            Boundary::None => Ok(()),
            Boundary::Wall { z_m } => height(z_m),
            Boundary::Channel { z_m, depth_m } => {
                height(z_m)?;
                if !(depth_m.is_finite() && depth_m > 0.0 && depth_m <= limit * 1e-6) {
                    return Err(Error::param(
                        "boundary.depth_um",
                        depth_m * 1e6,
                        format!("must be a positive depth (µm), at most {limit:e}"),
                    ));
                }
                Ok(())
            }
        }
    }

    /// Name as in configs (`none`, `wall`, `channel`).
    pub fn kind(&self) -> &'static str {
        match self {
            Boundary::None => "none",
            Boundary::Wall { .. } => "wall",
            Boundary::Channel { .. } => "channel",
        }
    }

    /// True for unbounded fluid: forces do not depend on the pose, so a periodic beat repeats
    /// the same body-frame displacement every period.
    pub fn is_unbounded(&self) -> bool {
        matches!(self, Boundary::None)
    }

    /// The lower (or only) wall's height (m).
    pub fn lower_z(&self) -> Option<f64> {
        match *self {
            Boundary::None => None,
            Boundary::Wall { z_m } | Boundary::Channel { z_m, .. } => Some(z_m),
        }
    }

    /// The upper wall's height (m), for a channel.
    pub fn upper_z(&self) -> Option<f64> {
        match *self {
            Boundary::Channel { z_m, depth_m } => Some(z_m + depth_m),
            _ => None,
        }
    }

    /// Distance from the lab point `p` to the nearest wall (m): positive in the fluid,
    /// negative beyond a wall, +∞ without walls.
    pub fn gap(&self, p: DVec3) -> f64 {
        let mut g = f64::INFINITY;
        if let Some(z) = self.lower_z() {
            g = g.min(p.z - z);
        }
        if let Some(z) = self.upper_z() {
            g = g.min(z - p.z);
        }
        g
    }

    /// Unit normal of the wall nearest `p`, pointing into the fluid (zero without walls).
    pub fn normal_towards_fluid(&self, p: DVec3) -> DVec3 {
        match (self.lower_z(), self.upper_z()) {
            (None, _) => DVec3::ZERO,
            (Some(_), None) => DVec3::Z,
            (Some(lo), Some(hi)) => {
                if p.z - lo <= hi - p.z {
                    DVec3::Z
                } else {
                    -DVec3::Z
                }
            }
        }
    }
}

/// Discretisation of a channel's upper wall (see the module docs): a square patch in the
/// frame (e₁ the cell's horizontal heading, e₂ = ẑ × e₁, origin under the head centroid) of
/// coarse squares, those over the cell's footprint split into fine ones. Each square is one
/// nearest-neighbour force point at its centre owning `sub` × `sub` quadrature points, ε = its
/// quadrature spacing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlatePatch {
    /// Side of the square patch (m).
    pub side_m: f64,
    /// Side of the coarse squares (m).
    pub coarse_spacing_m: f64,
    /// Each coarse square that meets the footprint is split into `refine` × `refine`.
    pub refine: usize,
    /// Footprint: how far it reaches behind the head centroid along −e₁ (m).
    pub behind_m: f64,
    /// Footprint: how far it reaches ahead along +e₁ (m).
    pub ahead_m: f64,
    /// Footprint: half its width along e₂ (m).
    pub half_width_m: f64,
    /// Quadrature points per square side.
    pub sub: usize,
}

impl Default for PlatePatch {
    /// [`PlatePatch::for_channel`] of a 12 µm channel and a 45 µm flagellum.
    fn default() -> Self {
        PlatePatch::for_channel(12e-6, 45e-6)
    }
}

impl PlatePatch {
    /// The plate for a channel of depth `depth_m` and a cell with a flagellum of
    /// `flagellum_m`: fine squares of depth/12 (clamped to 1–8 µm) over a footprint reaching
    /// min(depth/2, 10 µm) beyond the cell (the flagellum behind the head, 3 µm of head ahead,
    /// a lateral excursion of 0.2 flagellum lengths), coarse squares of depth/1.5 (8–40 µm)
    /// elsewhere, a patch of
    /// side max(120 µm, 2.5 flagellum lengths), 8 × 8 quadrature points per square (so the
    /// plate's ε is 1/8 of a square). The convergence table in docs/boundaries.md is for this
    /// setting.
    pub fn for_channel(depth_m: f64, flagellum_m: f64) -> PlatePatch {
        let coarse = (depth_m / 1.5).clamp(8e-6, 40e-6);
        let fine = (depth_m / 12.0).clamp(1e-6, coarse);
        let margin = (0.5 * depth_m).min(10e-6);
        PlatePatch {
            side_m: (2.5 * flagellum_m).max(120e-6),
            coarse_spacing_m: coarse,
            refine: ((coarse / fine).round() as usize).max(1),
            behind_m: flagellum_m + margin,
            ahead_m: 3e-6 + margin,
            half_width_m: 0.2 * flagellum_m + margin,
            sub: 8,
        }
    }

    /// Check the fields.
    pub fn validate(&self) -> Result<()> {
        for (f, v) in [
            ("plate.side_m", self.side_m),
            ("plate.coarse_spacing_m", self.coarse_spacing_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::param(f, v, "must be positive"));
            }
        }
        if self.coarse_spacing_m > self.side_m {
            return Err(Error::param(
                "plate.coarse_spacing_m",
                self.coarse_spacing_m,
                "must be at most the side",
            ));
        }
        for (f, v) in [
            ("plate.behind_m", self.behind_m),
            ("plate.ahead_m", self.ahead_m),
            ("plate.half_width_m", self.half_width_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::param(f, v, "must be ≥ 0"));
            }
        }
        if self.sub == 0 || self.sub > 16 || self.refine == 0 || self.refine > 16 {
            return Err(Error::param(
                "plate.sub",
                format!("{} / refine {}", self.sub, self.refine),
                "sub and refine must be 1–16",
            ));
        }
        Ok(())
    }

    /// The squares of the patch in its own frame: (centre (u, v), side), coarse ones split
    /// over the footprint.
    pub fn squares(&self) -> Vec<(f64, f64, f64)> {
        let n = ((self.side_m / self.coarse_spacing_m).round() as usize).max(1);
        let h = self.side_m / n as f64;
        let half = 0.5 * self.side_m;
        let hf = h / self.refine as f64;
        let mut out = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let (u0, v0) = (i as f64 * h - half, j as f64 * h - half);
                let meets = u0 < self.ahead_m
                    && u0 + h > -self.behind_m
                    && v0 < self.half_width_m
                    && v0 + h > -self.half_width_m;
                if meets && self.refine > 1 {
                    for a in 0..self.refine {
                        for b in 0..self.refine {
                            out.push((u0 + (a as f64 + 0.5) * hf, v0 + (b as f64 + 0.5) * hf, hf));
                        }
                    }
                } else {
                    out.push((u0 + 0.5 * h, v0 + 0.5 * h, h));
                }
            }
        }
        out
    }

    /// The patch in the lab at height `z` (m) for the cell at `pose`: for each square its
    /// force point, quadrature points, quadrature weight and ε (m, m², m).
    pub fn lay_out(&self, z: f64, pose: &Pose) -> Vec<(DVec3, Vec<DVec3>, f64, f64)> {
        let mut e1 = pose.orientation * DVec3::X;
        e1.z = 0.0;
        if e1.length() < 1e-6 {
            e1 = pose.orientation * DVec3::Y;
            e1.z = 0.0;
        }
        let e1 = e1.normalize_or(DVec3::X);
        let e2 = DVec3::Z.cross(e1);
        let c = DVec3::new(pose.position.x, pose.position.y, z);
        self.squares()
            .into_iter()
            .map(|(u, v, h)| {
                let p = c + e1 * u + e2 * v;
                let hq = h / self.sub as f64;
                let mut q = Vec::with_capacity(self.sub * self.sub);
                for a in 0..self.sub {
                    for b in 0..self.sub {
                        let du = (a as f64 + 0.5) * hq - 0.5 * h;
                        let dv = (b as f64 + 0.5) * hq - 0.5 * h;
                        q.push(p + e1 * du + e2 * dv);
                    }
                }
                (p, q, hq * hq, hq)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_and_normals() {
        let c = Boundary::Channel {
            z_m: 1.0,
            depth_m: 4.0,
        };
        assert_eq!(c.gap(DVec3::new(0.0, 0.0, 2.0)), 1.0);
        assert_eq!(c.gap(DVec3::new(0.0, 0.0, 4.5)), 0.5);
        assert_eq!(c.normal_towards_fluid(DVec3::new(0.0, 0.0, 4.5)), -DVec3::Z);
        assert!(c.gap(DVec3::new(0.0, 0.0, 0.5)) < 0.0);
        assert_eq!(Boundary::None.gap(DVec3::ZERO), f64::INFINITY);
        let e = Boundary::Channel {
            z_m: 0.0,
            depth_m: -1e-6,
        }
        .validate()
        .unwrap_err();
        assert!(e.to_string().contains("boundary.depth_um"), "{e}");
    }

    #[test]
    fn plate_covers_its_square_evenly() {
        let p = PlatePatch {
            side_m: 8.0,
            coarse_spacing_m: 2.0,
            refine: 2,
            behind_m: 1.0,
            ahead_m: 0.5,
            half_width_m: 0.5,
            sub: 2,
        };
        let sq = p.squares();
        // 16 coarse squares, the 4 around the origin split in 4.
        assert_eq!(sq.len(), 12 + 16);
        let area: f64 = sq.iter().map(|s| s.2 * s.2).sum();
        assert!((area - 64.0).abs() < 1e-12);
        let pts = p.lay_out(3.0, &Pose::IDENTITY);
        let w: f64 = pts.iter().map(|(_, q, w, _)| w * q.len() as f64).sum();
        assert!((w - 64.0).abs() < 1e-12);
        let first: DVec3 = pts
            .iter()
            .map(|(_, q, w, _)| q.iter().copied().sum::<DVec3>() * *w)
            .sum::<DVec3>()
            / 64.0;
        assert!((first - DVec3::new(0.0, 0.0, 3.0)).length() < 1e-12);
    }
}
