//! Regularised Stokeslets with the nearest-neighbour discretisation.
//!
//! **Kernel** (Cortez, Fauci & Medovikov 2005, eqs. 9–10, blob φ_ε = 15ε⁴/[8π(r²+ε²)^{7/2}]):
//! a force f spread by φ_ε at X drives the velocity
//! u(x) = (1/8πμ) [f (r² + 2ε²) + (f·r) r] / (r² + ε²)^{3/2}, r = x − X,
//! exact for Stokes flow, finite at r = 0 (self term f/(4πμε)), and the Stokeslet
//! (I/r + r rᵀ/r³)/8πμ for r ≫ ε.
//!
//! **Why nearest-neighbour.** The boundary-integral equation u(x) = ∫ S^ε(x, X) f(X) dS_X has a
//! regularisation error of order ε (Cortez et al. 2005): on a sphere ≈ +0.3 ε/a in drag and
//! ≈ +0.9 ε/a in torque. The classic Nyström discretisation (force points = quadrature points)
//! needs the spacing h ≲ ε to integrate the near-singular kernel, so 1 % in torque would need
//! ε ≈ 0.01 a and ~10⁵ points: 3·10⁵ dense unknowns, unsolvable. Smith (2018, J. Comput. Phys.
//! 358, 88–102; Gallagher & Smith 2018, R. Soc. open sci. 5, 180889) decouple the two: the
//! traction is held piecewise constant on a *coarse* set of N force points, and the integral is
//! taken by a *fine* one-point quadrature whose every point is assigned to its nearest force
//! point. The dense system stays 3N × 3N; only the O(N·Q) assembly grows with the fine grid.
//!
//! **Extrapolation in ε.** The leading regularisation error is linear in ε, so two solves on
//! the same grids at ε and κε (κ = 2) combine by Richardson to R = (κ R(ε) − R(κε))/(κ − 1),
//! which leaves an O(ε²) error. The default takes the κ → 1 limit instead, R₀ = R − ε ∂R/∂ε
//! with the exact derivative of the discrete solution (one LU factorisation, reused for the
//! derivative solve, and half Richardson's ε² remainder). This lets ε be moderate — and the
//! fine grid correspondingly coarse — without tuning ε against any particular shape: the
//! cancellation is of the *linear term* for every body, not of a sphere's error constant.
//!
//! Matrices are assembled in parallel with rayon, column block by column block, and solved by
//! faer's LU with partial pivoting (the nearest-neighbour matrix is not symmetric; the Nyström
//! matrix with point forces is symmetric positive definite and is solved by Cholesky). From
//! [`MIXED_PRECISION_UNKNOWNS`] unknowns on, the LU runs in f32 and the solution is refined in
//! f64 (see [`Factor`]).

use super::{check_motion, check_viscosity, Centreline, Forces, Hydrodynamics, Motion, Resistance};
use crate::error::{Error, Result};
use crate::geometry::TriMesh;
use faer::prelude::*;
use faer::{Mat, Side};
use glam::DVec3;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Default number of force points on a body surface (a geodesic frequency-6 mesh: 362).
pub const DEFAULT_FORCE_POINTS: usize = 362;
/// Fewest force points accepted (a frequency-2 geodesic mesh: 42).
pub const MIN_FORCE_POINTS: usize = 42;
/// Default ε relative to the body thickness scale ℓ = 3V/A (ℓ = a for a sphere).
pub const DEFAULT_EPSILON_RATIO: f64 = 0.05;
/// Admissible range of the ε ratio. Above 0.2 the regularisation is no longer small against
/// the body and the extrapolation to ε → 0 fails: on a unit sphere (362 points) the drag and
/// torque errors are −0.11 %, −0.23 % at 0.05; −1.2 %, −2.8 % at 0.2; −2.2 %, −6.4 % at 0.3;
/// −5 %, −20 % at 0.5; and at 1 the torque changes sign (a matrix that is not positive
/// definite). Below 0.001 the fine quadrature (spacing ε) needs more than
/// [`crate::limits::QUADRATURE_POINTS`] points on any body.
pub const EPSILON_RATIO_RANGE: (f64, f64) = (1e-3, 0.2);
/// Default ratio of the smaller regularisation parameter to the fine-grid spacing, ε / h_q.
pub const DEFAULT_EPSILON_OVER_SPACING: f64 = 1.0;
/// Default regularisation of a flagellum line: ε = √e · a(s), which makes a line of
/// regularised Stokeslets reproduce the slender-body drag of a filament of radius a
/// (the Gray–Hancock logarithms ln(2ℓ/a) ∓ ½ follow from ∫ S^ε ds along a straight line).
pub const DEFAULT_LINE_EPSILON_OVER_RADIUS: f64 = 1.648_721_270_700_128_2;

/// The regularised Stokeslet 8π S^ε(r) = h₁ I + h₂ r rᵀ as (h₁, h₂), given r² and ε²
/// (Cortez, Fauci & Medovikov 2005, eq. 10): h₁ = (r² + 2ε²)/(r² + ε²)^{3/2},
/// h₂ = 1/(r² + ε²)^{3/2}.
#[inline]
pub fn kernel(r2: f64, eps2: f64) -> (f64, f64) {
    let d = r2 + eps2;
    let h2 = 1.0 / (d * d.sqrt());
    ((r2 + 2.0 * eps2) * h2, h2)
}

/// Velocity (m/s) at `x` induced by the regularised force `f` (N) at `y` in a fluid of
/// viscosity `mu` (Cortez, Fauci & Medovikov 2005, eq. 10).
pub fn velocity(x: DVec3, y: DVec3, f: DVec3, epsilon: f64, mu: f64) -> DVec3 {
    let r = x - y;
    let (h1, h2) = kernel(r.length_squared(), epsilon * epsilon);
    (f * h1 + r * (f.dot(r) * h2)) / (8.0 * PI * mu)
}

/// Parameters of the regularised-Stokeslet discretisation of a body surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StokesletParams {
    /// Requested number of surface force points (the nearest geodesic count 10n² + 2 is used).
    pub force_points: usize,
    /// ε / ℓ with ℓ = 3V/A the body's thickness scale (with Richardson, the smaller ε).
    pub epsilon_ratio: f64,
    /// ε / h_q: the fine quadrature spacing is h_q = ε / this.
    pub epsilon_over_spacing: f64,
    /// How the O(ε) regularisation error is removed.
    pub extrapolation: Extrapolation,
    /// ε of a flagellum line relative to its local radius.
    pub line_epsilon_over_radius: f64,
    /// Consecutive flagellum nodes sharing one force point (nearest-neighbour on the line: the
    /// force density is constant over the group, collocated at its middle node, integrated
    /// over every node's arclength cell). 1 = one force point per node.
    pub line_nodes_per_point: usize,
}

impl Default for StokesletParams {
    fn default() -> Self {
        StokesletParams {
            force_points: DEFAULT_FORCE_POINTS,
            epsilon_ratio: DEFAULT_EPSILON_RATIO,
            epsilon_over_spacing: DEFAULT_EPSILON_OVER_SPACING,
            extrapolation: Extrapolation::Derivative,
            line_epsilon_over_radius: DEFAULT_LINE_EPSILON_OVER_RADIUS,
            line_nodes_per_point: 1,
        }
    }
}

impl StokesletParams {
    /// Check every field; errors name the field.
    pub fn validate(&self) -> Result<()> {
        if self.force_points < MIN_FORCE_POINTS {
            return Err(Error::param(
                "points",
                self.force_points,
                format!("at least {MIN_FORCE_POINTS} force points are needed"),
            ));
        }
        crate::limits::FORCE_POINTS.check("points", self.force_points, self.force_points as f64)?;
        let (lo, hi) = EPSILON_RATIO_RANGE;
        if !(self.epsilon_ratio.is_finite() && (lo..=hi).contains(&self.epsilon_ratio)) {
            return Err(Error::param(
                "epsilon_ratio",
                self.epsilon_ratio,
                format!(
                    "must lie in [{lo}, {hi}]: above {hi} the regularisation is not small against \
                     the body and the ε → 0 extrapolation fails (docs/hydrodynamics.md)"
                ),
            ));
        }
        for (field, v) in [
            ("epsilon_ratio", self.epsilon_ratio),
            ("epsilon_over_spacing", self.epsilon_over_spacing),
            ("line_epsilon_over_radius", self.line_epsilon_over_radius),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::param(field, v, "must be positive"));
            }
        }
        if self.line_nodes_per_point == 0 {
            return Err(Error::param(
                "line_nodes_per_point",
                0,
                "at least one flagellum node per force point",
            ));
        }
        Ok(())
    }

    /// Geodesic frequency whose vertex count 10n² + 2 is nearest the requested force points.
    pub fn force_frequency(&self) -> usize {
        (((self.force_points.max(2) - 2) as f64 / 10.0)
            .sqrt()
            .round() as usize)
            .max(2)
    }

    /// Geodesic frequency of the fine grid for a surface of area `area` (m²) at regularisation
    /// `epsilon` (m): mean edge h ≈ 1.52 √(A / 20n²) ≤ ε / `epsilon_over_spacing`, and at least
    /// twice the force frequency so every force point owns several quadrature points.
    pub fn quadrature_frequency(&self, area: f64, epsilon: f64) -> usize {
        let h = epsilon / self.epsilon_over_spacing;
        let n = (1.52 * (area / 20.0).sqrt() / h).ceil() as usize;
        n.max(2 * self.force_frequency())
    }

    /// Check, before anything is built, that the grids of a surface of area `area` (m²) at
    /// regularisation `epsilon` (m) fit the [`crate::limits`]: the quadrature points
    /// (20 n_q² triangles) and the assembly's force × quadrature kernel evaluations.
    pub fn check_cost(&self, area: f64, epsilon: f64) -> Result<()> {
        let h = epsilon / self.epsilon_over_spacing;
        let nq = (1.52 * (area / 20.0).sqrt() / h)
            .ceil()
            .max(2.0 * self.force_frequency() as f64);
        let q = 20.0 * nq * nq;
        let nf = self.force_frequency() as f64;
        let n = 10.0 * nf * nf + 2.0;
        crate::limits::QUADRATURE_POINTS.check(
            "epsilon_ratio",
            format!(
                "{} (ε = {epsilon:.3e} m on a surface of {area:.3e} m²: the fine grid's spacing is ε)",
                self.epsilon_ratio
            ),
            q,
        )?;
        crate::limits::STOKESLET_KERNEL_EVALUATIONS.check(
            "points",
            format!(
                "{} at epsilon_ratio {}",
                self.force_points, self.epsilon_ratio
            ),
            n * q,
        )
    }
}

/// A discretised single-layer of regularised Stokeslets: collocation (target) points and source
/// clusters. Unknown k is the force density (N/m² on a surface, N/m on a line) of cluster k,
/// held constant over the cluster's quadrature points (Smith 2018's nearest-neighbour rule);
/// target k is where the velocity of cluster k's motion is imposed.
#[derive(Debug, Clone, Default)]
pub struct Discretisation {
    /// Collocation points (m), one per unknown 3-vector.
    pub targets: Vec<DVec3>,
    /// CSR offsets: cluster k owns quadrature points `start[k]..start[k+1]`.
    pub start: Vec<usize>,
    pub(crate) qx: Vec<f64>,
    pub(crate) qy: Vec<f64>,
    pub(crate) qz: Vec<f64>,
    /// Quadrature weights (m² or m).
    pub(crate) qw: Vec<f64>,
    /// ε² of each quadrature point (m²).
    pub(crate) qe2: Vec<f64>,
    /// ε of the point if it is a surface point whose ε extrapolation varies, else 0 (m).
    pub(crate) qvar: Vec<f64>,
    /// Far-field rule of the wall assembly ([`Kernel::Wall`]): a target farther than
    /// `far_ratio` × a cluster's radius from the cluster's centroid sees the cluster as one
    /// regularised Blakelet at the centroid carrying its whole weight (one-point rule, exact
    /// for linearly varying kernels; the neglected second moments are ~(ρ/d)² of that
    /// cluster's contribution). 0 (the default) never collapses.
    pub far_ratio: f64,
}

impl Discretisation {
    /// A discretisation with no clusters yet.
    pub fn empty() -> Self {
        Discretisation {
            start: vec![0],
            ..Default::default()
        }
    }

    /// Nearest-neighbour discretisation of a surface: `force_points` are the targets; each of
    /// the quadrature points (`quad_points`, weights `quad_weights`) joins the cluster of its
    /// nearest force point; every point is regularised with `epsilon`.
    pub fn nearest_neighbour(
        force_points: &[DVec3],
        quad_points: &[DVec3],
        quad_weights: &[f64],
        epsilon: f64,
    ) -> Result<Self> {
        let mut d = Discretisation {
            start: vec![0],
            ..Default::default()
        };
        d.add_surface(force_points, quad_points, quad_weights, epsilon)?;
        Ok(d)
    }

    /// Append a nearest-neighbour surface (see [`Discretisation::nearest_neighbour`]).
    pub fn add_surface(
        &mut self,
        force_points: &[DVec3],
        quad_points: &[DVec3],
        quad_weights: &[f64],
        epsilon: f64,
    ) -> Result<()> {
        if !(epsilon.is_finite() && epsilon > 0.0) {
            return Err(Error::param(
                "epsilon_m",
                epsilon,
                "the regularisation ε must be positive",
            ));
        }
        if force_points.is_empty() || quad_points.len() < force_points.len() {
            return Err(Error::param(
                "quadrature points",
                quad_points.len(),
                format!(
                    "need at least as many as force points ({})",
                    force_points.len()
                ),
            ));
        }
        if quad_points.len() != quad_weights.len() {
            return Err(Error::param(
                "quadrature weights",
                quad_weights.len(),
                "one per point",
            ));
        }
        let owner: Vec<usize> = quad_points
            .par_iter()
            .map(|q| {
                let mut best = 0;
                let mut best_d = f64::INFINITY;
                for (k, p) in force_points.iter().enumerate() {
                    let d = q.distance_squared(*p);
                    if d < best_d {
                        best_d = d;
                        best = k;
                    }
                }
                best
            })
            .collect();
        let mut members: Vec<Vec<usize>> = vec![Vec::new(); force_points.len()];
        for (q, &k) in owner.iter().enumerate() {
            members[k].push(q);
        }
        if let Some(k) = members.iter().position(|m| m.is_empty()) {
            return Err(Error::Numerical {
                method: "nearest-neighbour discretisation".into(),
                why: format!(
                    "force point {k} owns no quadrature point: refine the quadrature grid"
                ),
            });
        }
        let e2 = epsilon * epsilon;
        for (k, m) in members.iter().enumerate() {
            self.targets.push(force_points[k]);
            for &q in m {
                self.push_point(quad_points[q], quad_weights[q], e2, true);
            }
            self.start.push(self.qx.len());
        }
        Ok(())
    }

    /// Append one cluster of quadrature points sharing one force density: collocation target
    /// `x`, points (position, weight, ε) — e.g. a stretch of a regularised line.
    pub fn add_cluster(&mut self, x: DVec3, points: impl IntoIterator<Item = (DVec3, f64, f64)>) {
        self.targets.push(x);
        for (p, w, eps) in points {
            self.push_point(p, w, eps * eps, false);
        }
        self.start.push(self.qx.len());
    }

    fn push_point(&mut self, p: DVec3, w: f64, e2: f64, variable: bool) {
        self.qvar.push(if variable { e2.sqrt() } else { 0.0 });
        self.qx.push(p.x);
        self.qy.push(p.y);
        self.qz.push(p.z);
        self.qw.push(w);
        self.qe2.push(e2);
    }

    /// The same discretisation with every target and quadrature point moved by the rigid map
    /// `map` (weights and ε unchanged): e.g. from the body frame into the lab.
    pub fn transformed(&self, map: impl Fn(DVec3) -> DVec3) -> Discretisation {
        let mut d = self.clone();
        for t in d.targets.iter_mut() {
            *t = map(*t);
        }
        for q in 0..d.qx.len() {
            let p = map(DVec3::new(d.qx[q], d.qy[q], d.qz[q]));
            d.qx[q] = p.x;
            d.qy[q] = p.y;
            d.qz[q] = p.z;
        }
        d
    }

    /// Append the clusters of `other` after this one's.
    pub fn append(&mut self, other: &Discretisation) {
        let base = self.qx.len();
        self.targets.extend_from_slice(&other.targets);
        for k in 1..other.start.len() {
            self.start.push(base + other.start[k]);
        }
        self.qx.extend_from_slice(&other.qx);
        self.qy.extend_from_slice(&other.qy);
        self.qz.extend_from_slice(&other.qz);
        self.qw.extend_from_slice(&other.qw);
        self.qe2.extend_from_slice(&other.qe2);
        self.qvar.extend_from_slice(&other.qvar);
    }

    /// Smallest and largest z over targets and quadrature points (m).
    pub fn z_range(&self) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for z in self
            .targets
            .iter()
            .map(|t| t.z)
            .chain(self.qz.iter().copied())
        {
            lo = lo.min(z);
            hi = hi.max(z);
        }
        (lo, hi)
    }

    /// The velocity (m/s) at `x` of the solution `sol` of the system assembled from `kernel`
    /// (one 3-vector per cluster: force density / 8πμ, the unknowns of
    /// [`solve_extrapolated_in`]): Σₙ Σ_{q∈n} w_q 8πS(x, X_q) solₙ, with each point's own ε.
    pub fn flow_at(&self, kernel: Kernel, x: DVec3, sol: &[DVec3]) -> DVec3 {
        let fundamental = Fundamental::of(kernel);
        let mut u = DVec3::ZERO;
        for k in 0..self.len() {
            for q in self.start[k]..self.start[k + 1] {
                let y = [self.qx[q], self.qy[q], self.qz[q]];
                let s: [[f64; 3]; 3] = fundamental.eval8pi(x.to_array(), y, self.qe2[q]);
                let f = sol[k].to_array();
                for i in 0..3 {
                    u[i] += self.qw[q] * (s[i][0] * f[0] + s[i][1] * f[1] + s[i][2] * f[2]);
                }
            }
        }
        u
    }

    /// Number of clusters (unknown 3-vectors).
    pub fn len(&self) -> usize {
        self.targets.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.targets.is_empty()
    }

    /// Number of quadrature points.
    pub fn quadrature_len(&self) -> usize {
        self.qx.len()
    }

    /// Total weight (area or length) of cluster `k` and its first moment Σ w (X − c) about `c`.
    pub fn cluster_moments(&self, k: usize, c: DVec3) -> (f64, DVec3) {
        let mut w = 0.0;
        let mut m = DVec3::ZERO;
        for q in self.start[k]..self.start[k + 1] {
            w += self.qw[q];
            m += (DVec3::new(self.qx[q], self.qy[q], self.qz[q]) - c) * self.qw[q];
        }
        (w, m)
    }

    /// Multiply ε of the surface (variable-ε) quadrature points of `clusters` by `factor`;
    /// line points keep their physical ε.
    pub fn scale_epsilon(&mut self, clusters: std::ops::Range<usize>, factor: f64) {
        let f2 = factor * factor;
        for q in self.start[clusters.start]..self.start[clusters.end] {
            if self.qvar[q] > 0.0 {
                self.qe2[q] *= f2;
                self.qvar[q] *= factor;
            }
        }
    }

    /// The dense 3N × 3N matrix 8πμ·A with u(target m) = Σₙ A_mn fₙ (f the cluster force
    /// densities): A_mn = (1/8πμ) Σ_{q∈n} w_q S^ε(x_m − X_q). Column blocks are filled in
    /// parallel; the cost is 3N·Q kernel evaluations.
    pub fn assemble(&self) -> Mat<f64> {
        self.assemble_impl(false).0
    }

    /// The matrix of [`Discretisation::assemble`] and its derivative with respect to ε of the
    /// points marked variable (surface points; line points keep their physical ε), from
    /// ∂h₁/∂ε = ε(r² − 2ε²)/(r² + ε²)^{5/2} and ∂h₂/∂ε = −3ε/(r² + ε²)^{5/2}.
    pub fn assemble_with_derivative(&self) -> (Mat<f64>, Mat<f64>) {
        let (a, d) = self.assemble_impl(true);
        (a, d.expect("derivative requested"))
    }

    /// The matrix 8πμ·A of `kernel` (and with `derivative` its ε-derivative, as in
    /// [`Discretisation::assemble_with_derivative`]). [`Kernel::Free`] is exactly
    /// [`Discretisation::assemble`]; [`Kernel::Wall`] uses the regularised Blakelet
    /// ([`super::blakelet`]), whose 3×3 blocks are not symmetric, so all nine entries are
    /// accumulated. Targets and quadrature points must be on the fluid side of the wall.
    pub fn assemble_kernel(
        &self,
        kernel: Kernel,
        derivative: bool,
    ) -> (Mat<f64>, Option<Mat<f64>>) {
        match kernel {
            Kernel::Free => self.assemble_impl(derivative),
            _ => self.assemble_wall(Fundamental::of(kernel), derivative),
        }
    }

    fn assemble_wall(&self, walls: Fundamental, derivative: bool) -> (Mat<f64>, Option<Mat<f64>>) {
        use super::blakelet::Dual;
        let n3 = 3 * self.len();
        let tx: Vec<[f64; 3]> = self.targets.iter().map(|t| t.to_array()).collect();
        // Accumulate w·8πS(x, y) (and its ε-derivative when `varies`) into s (and t).
        let add = |s: &mut [[f64; 3]; 3],
                   t: &mut [[f64; 3]; 3],
                   x: &[f64; 3],
                   y: [f64; 3],
                   w: f64,
                   q: usize,
                   varies: bool| {
            if varies {
                let e = Dual {
                    v: self.qe2[q],
                    d: 2.0 * self.qvar[q],
                };
                let g = walls.eval8pi(*x, y, e);
                for i in 0..3 {
                    for j in 0..3 {
                        s[i][j] += w * g[i][j].v;
                        t[i][j] += w * g[i][j].d;
                    }
                }
            } else {
                let g: [[f64; 3]; 3] = walls.eval8pi(*x, y, self.qe2[q]);
                for i in 0..3 {
                    for j in 0..3 {
                        s[i][j] += w * g[i][j];
                    }
                }
            }
        };
        let fill =
            |k: usize, mut block: faer::MatMut<'_, f64>, dblock: Option<faer::MatMut<'_, f64>>| {
                let mut dblock = dblock;
                let range = self.start[k]..self.start[k + 1];
                // Columns of fixed-ε points (lines, plates) have no ε-derivative.
                let varies = derivative && range.clone().any(|q| self.qvar[q] > 0.0);
                // The cluster seen from afar: centroid, total weight, radius.
                let mut wsum = 0.0;
                let mut c = [0.0; 3];
                for q in range.clone() {
                    wsum += self.qw[q];
                    c[0] += self.qw[q] * self.qx[q];
                    c[1] += self.qw[q] * self.qy[q];
                    c[2] += self.qw[q] * self.qz[q];
                }
                let c = c.map(|v| v / wsum);
                let mut rho2 = 0.0_f64;
                let mut uniform = true;
                for q in range.clone() {
                    let d = [self.qx[q] - c[0], self.qy[q] - c[1], self.qz[q] - c[2]];
                    rho2 = rho2.max(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
                    uniform &= self.qe2[q] == self.qe2[range.start]
                        && self.qvar[q] == self.qvar[range.start];
                }
                let far2 = if self.far_ratio > 0.0 && uniform {
                    self.far_ratio * self.far_ratio * rho2
                } else {
                    f64::INFINITY
                };
                for (m, x) in tx.iter().enumerate() {
                    let mut s = [[0.0_f64; 3]; 3];
                    let mut t = [[0.0_f64; 3]; 3];
                    let dc = [x[0] - c[0], x[1] - c[1], x[2] - c[2]];
                    if dc[0] * dc[0] + dc[1] * dc[1] + dc[2] * dc[2] > far2 {
                        add(&mut s, &mut t, x, c, wsum, range.start, varies);
                    } else {
                        for q in range.clone() {
                            let y = [self.qx[q], self.qy[q], self.qz[q]];
                            add(&mut s, &mut t, x, y, self.qw[q], q, varies);
                        }
                    }
                    for i in 0..3 {
                        for j in 0..3 {
                            block[(3 * m + i, j)] = s[i][j];
                        }
                    }
                    if let Some(db) = dblock.as_mut() {
                        for i in 0..3 {
                            for j in 0..3 {
                                db[(3 * m + i, j)] = t[i][j];
                            }
                        }
                    }
                }
            };
        fill_columns(n3, derivative, fill)
    }

    fn assemble_impl(&self, derivative: bool) -> (Mat<f64>, Option<Mat<f64>>) {
        let n = self.len();
        let n3 = 3 * n;
        let tx: Vec<[f64; 3]> = self.targets.iter().map(|t| t.to_array()).collect();
        let fill =
            |k: usize, block: faer::MatMut<'_, f64>, dblock: Option<faer::MatMut<'_, f64>>| {
                let r = self.start[k]..self.start[k + 1];
                let (qx, qy, qz) = (
                    &self.qx[r.clone()],
                    &self.qy[r.clone()],
                    &self.qz[r.clone()],
                );
                let (qw, qe2, qv) = (&self.qw[r.clone()], &self.qe2[r.clone()], &self.qvar[r]);
                let mut block = block;
                let mut dblock = dblock;
                for (m, x) in tx.iter().enumerate() {
                    let mut s = [0.0_f64; 6];
                    let mut t = [0.0_f64; 6];
                    for q in 0..qx.len() {
                        let dx = x[0] - qx[q];
                        let dy = x[1] - qy[q];
                        let dz = x[2] - qz[q];
                        let r2 = dx * dx + dy * dy + dz * dz;
                        let e2 = qe2[q];
                        let d = r2 + e2;
                        let rd = 1.0 / d;
                        let inv = rd * rd.sqrt();
                        let h2 = qw[q] * inv;
                        let h1 = (r2 + 2.0 * e2) * h2;
                        s[0] += h1 + dx * dx * h2;
                        s[1] += h1 + dy * dy * h2;
                        s[2] += h1 + dz * dz * h2;
                        s[3] += dx * dy * h2;
                        s[4] += dx * dz * h2;
                        s[5] += dy * dz * h2;
                        if derivative {
                            let g = qw[q] * qv[q] * inv * rd;
                            let g1 = (r2 - 2.0 * e2) * g;
                            let g2 = -3.0 * g;
                            t[0] += g1 + dx * dx * g2;
                            t[1] += g1 + dy * dy * g2;
                            t[2] += g1 + dz * dz * g2;
                            t[3] += dx * dy * g2;
                            t[4] += dx * dz * g2;
                            t[5] += dy * dz * g2;
                        }
                    }
                    let i = 3 * m;
                    let put = |b: &mut faer::MatMut<'_, f64>, s: &[f64; 6]| {
                        b[(i, 0)] = s[0];
                        b[(i + 1, 0)] = s[3];
                        b[(i + 2, 0)] = s[4];
                        b[(i, 1)] = s[3];
                        b[(i + 1, 1)] = s[1];
                        b[(i + 2, 1)] = s[5];
                        b[(i, 2)] = s[4];
                        b[(i + 1, 2)] = s[5];
                        b[(i + 2, 2)] = s[2];
                    };
                    put(&mut block, &s);
                    if let Some(db) = dblock.as_mut() {
                        put(db, &t);
                    }
                }
            };
        fill_columns(n3, derivative, fill)
    }
}

/// Systems with at least this many unknowns are factorised in single precision and solved
/// to double-precision accuracy by iterative refinement (Wilkinson 1963; Moler 1967): the
/// O(n³) factorisation runs twice as fast in f32 (twice the SIMD lanes, half the memory
/// traffic) while each O(n²) refinement step uses the f64 matrix.
pub const MIXED_PRECISION_UNKNOWNS: usize = 3000;

/// Relative residual ‖b − A x‖_max / ‖b‖_max at which refinement stops: seven orders below
/// the discretisation error, reached after one or two corrections.
const REFINE_TOL: f64 = 1e-10;

/// An LU factorisation of a dense matrix, in f64 or in f32 with f64 refinement.
pub enum Factor<'a> {
    /// Double-precision LU with partial pivoting.
    Double(faer::linalg::solvers::PartialPivLu<f64>),
    /// Single-precision LU of `a`, refined against `a` in double precision.
    Mixed {
        /// The f32 factors.
        lu: faer::linalg::solvers::PartialPivLu<f32>,
        /// The f64 matrix the residuals are taken with.
        a: &'a Mat<f64>,
    },
}

fn max_abs(m: &Mat<f64>) -> f64 {
    m.col_iter()
        .flat_map(|c| c.iter().copied())
        .fold(0.0, |x: f64, v| x.max(v.abs()))
}

fn not_finite(m: &Mat<f64>) -> bool {
    m.col_iter().any(|c| c.iter().any(|v| !v.is_finite()))
}

fn singular() -> Error {
    Error::Numerical {
        method: "regularised Stokeslet LU solve".into(),
        why: "singular matrix (coincident force points or degenerate surface)".into(),
    }
}

impl<'a> Factor<'a> {
    /// Factorise `a`, in mixed precision when it has at least [`MIXED_PRECISION_UNKNOWNS`]
    /// rows.
    pub fn new(a: &'a Mat<f64>) -> Self {
        Self::with_precision(a, a.nrows() >= MIXED_PRECISION_UNKNOWNS)
    }

    /// Factorise `a` in mixed precision (`mixed`) or in f64.
    pub fn with_precision(a: &'a Mat<f64>, mixed: bool) -> Self {
        if mixed {
            let mut a32 = Mat::<f32>::zeros(a.nrows(), a.ncols());
            a32.par_col_chunks_mut(1)
                .enumerate()
                .for_each(|(j, mut c)| {
                    for i in 0..a.nrows() {
                        c[(i, 0)] = a[(i, j)] as f32;
                    }
                });
            Factor::Mixed {
                lu: a32.partial_piv_lu(),
                a,
            }
        } else {
            Factor::Double(a.partial_piv_lu())
        }
    }

    /// Solve A x = b, checking that the answer is finite (and, in mixed precision, that the
    /// refinement converged; if it does not, the matrix is refactorised in f64).
    pub fn solve(&self, b: &Mat<f64>) -> Result<Mat<f64>> {
        match self {
            Factor::Double(lu) => {
                let x = lu.solve(b);
                if not_finite(&x) {
                    return Err(singular());
                }
                Ok(x)
            }
            Factor::Mixed { lu, a } => {
                let to32 = |m: &Mat<f64>| {
                    Mat::<f32>::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)] as f32)
                };
                let to64 = |m: &Mat<f32>| {
                    Mat::<f64>::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)] as f64)
                };
                let scale = max_abs(b).max(f64::MIN_POSITIVE);
                let mut x = to64(&lu.solve(&to32(b)));
                for _ in 0..20 {
                    let r = b - *a * &x;
                    let res = max_abs(&r) / scale;
                    if !res.is_finite() {
                        break;
                    }
                    if res < REFINE_TOL {
                        return Ok(x);
                    }
                    // Scale the residual into f32's range before the correction solve.
                    let rs = max_abs(&r);
                    let d = to64(&lu.solve(&to32(&(&r * Scale(1.0 / rs)))));
                    x += &d * Scale(rs);
                }
                // Too ill-conditioned for single precision: fall back to f64.
                Factor::Double(a.partial_piv_lu()).solve(b)
            }
        }
    }
}

/// Solve A x = b for the right-hand sides `rhs` (3N × k), checking the answer is finite.
fn solve_lu(a: &Mat<f64>, rhs: &Mat<f64>) -> Result<Mat<f64>> {
    Factor::new(a).solve(rhs)
}

/// Right-hand sides of the six rigid unit motions about `c` at the targets of `d`.
pub fn rigid_rhs(d: &Discretisation, c: DVec3, rows: usize) -> Mat<f64> {
    let mut b = Mat::<f64>::zeros(rows, 6);
    for (m, x) in d.targets.iter().enumerate() {
        let r = *x - c;
        for k in 0..3 {
            b[(3 * m + k, k)] = 1.0;
            let mut e = DVec3::ZERO;
            e[k] = 1.0;
            let u = e.cross(r);
            for i in 0..3 {
                b[(3 * m + i, 3 + k)] = u[i];
            }
        }
    }
    b
}

/// A [`Kernel`] ready to evaluate (a channel's table fetched once).
enum Fundamental {
    Free,
    Wall(f64),
    Channel(super::channel::ChannelKernel),
}

impl Fundamental {
    fn of(kernel: Kernel) -> Fundamental {
        match kernel {
            Kernel::Free => Fundamental::Free,
            Kernel::Wall { z } => Fundamental::Wall(z),
            Kernel::Channel { z, depth } => Fundamental::Channel(
                super::channel::ChannelKernel::new(z, depth)
                    .expect("a channel's depth is validated with its boundary"),
            ),
        }
    }

    /// 8π times the kernel at field point `x` of a source at `y`, blob ε² = `e2`.
    fn eval8pi<T: super::blakelet::Scalar>(&self, x: [f64; 3], y: [f64; 3], e2: T) -> [[T; 3]; 3] {
        match self {
            Fundamental::Free => {
                super::blakelet::stokeslet8pi([x[0] - y[0], x[1] - y[1], x[2] - y[2]], e2)
            }
            Fundamental::Wall(z) => super::blakelet::blakelet8pi(x, y, *z, e2),
            Fundamental::Channel(k) => k.kernel8pi(x, y, e2),
        }
    }
}

/// The fundamental solution a discretisation is assembled with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kernel {
    /// The regularised Stokeslet of unbounded fluid.
    Free,
    /// The regularised Blakelet of a no-slip plane wall z = `z` (m), fluid above it.
    Wall {
        /// Height of the wall (m).
        z: f64,
    },
    /// The channel between no-slip walls z = `z` and z = `z + depth` (m): both walls'
    /// regularised Blakelet images and their tabulated mutual reflections
    /// ([`super::channel`]).
    Channel {
        /// Height of the lower wall (m).
        z: f64,
        /// Depth (m).
        depth: f64,
    },
}

/// How the O(ε) regularisation error is removed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Extrapolation {
    /// None: the answer at ε, with its O(ε) error.
    None,
    /// Richardson: solves at ε and 2ε, x₀ = 2x(ε) − x(2ε). Two LU factorisations.
    Richardson,
    /// First-order extrapolation with the exact ε-derivative of the discrete solution,
    /// x₀ = x − ε ∂x/∂ε, ∂x/∂ε = −A⁻¹ (∂A/∂ε) x: the κ → 1 limit of Richardson, one LU
    /// factorisation (the derivative reuses it) and half Richardson's O(ε²) remainder.
    #[default]
    Derivative,
}

/// Solve A(ε) x = b on `d` (surface ε = `epsilon`, the points marked variable) and return
/// (x extrapolated to ε → 0, x at ε).
pub fn solve_extrapolated(
    d: &Discretisation,
    epsilon: f64,
    b: &Mat<f64>,
    extrapolation: Extrapolation,
) -> Result<(Mat<f64>, Mat<f64>)> {
    solve_extrapolated_in(d, Kernel::Free, epsilon, b, extrapolation)
}

/// [`solve_extrapolated`] with the matrix assembled from `kernel` (free space, or the
/// regularised Blakelet of a wall).
pub fn solve_extrapolated_in(
    d: &Discretisation,
    kernel: Kernel,
    epsilon: f64,
    b: &Mat<f64>,
    extrapolation: Extrapolation,
) -> Result<(Mat<f64>, Mat<f64>)> {
    match extrapolation {
        Extrapolation::None => {
            let x = solve_lu(&d.assemble_kernel(kernel, false).0, b)?;
            Ok((x.clone(), x))
        }
        Extrapolation::Richardson => {
            let x1 = solve_lu(&d.assemble_kernel(kernel, false).0, b)?;
            let mut d2 = d.clone();
            let n = d2.len();
            d2.scale_epsilon(0..n, 2.0);
            let x2 = solve_lu(&d2.assemble_kernel(kernel, false).0, b)?;
            Ok((&x1 * Scale(2.0) - &x2, x1))
        }
        Extrapolation::Derivative => {
            let (a, da) = d.assemble_kernel(kernel, true);
            let da = da.expect("derivative requested");
            let lu = Factor::new(&a);
            let x = lu.solve(b)?;
            let y = &da * &x;
            let dx = lu.solve(&y)?;
            // x₀ = x − ε x', x' = −A⁻¹ A' x.
            let x0 = &x + &dx * Scale(epsilon);
            if not_finite(&x0) {
                return Err(singular());
            }
            Ok((x0, x))
        }
    }
}

/// Integrate the rigid-motion solutions `x` (3N × 6, force densities / 8πμ) into a resistance
/// about `c`: F = Σₙ fₙ Wₙ, T = Σₙ Mₙ × fₙ with Wₙ, Mₙ the cluster weights and first moments.
fn integrate(d: &Discretisation, x: &Mat<f64>, c: DVec3, mu: f64) -> Resistance {
    let mut r = [[0.0; 6]; 6];
    for k in 0..d.len() {
        let (w, m) = d.cluster_moments(k, c);
        for col in 0..6 {
            let f = DVec3::new(x[(3 * k, col)], x[(3 * k + 1, col)], x[(3 * k + 2, col)])
                * (8.0 * PI * mu);
            let force = f * w;
            let torque = m.cross(f);
            for i in 0..3 {
                r[i][col] += force[i];
                r[3 + i][col] += torque[i];
            }
        }
    }
    Resistance { matrix: r }
}

/// Resistance of a rigid body discretised by `d` (all clusters on the body, surface ε =
/// `epsilon`) about `c` in a fluid of viscosity `mu`: solve A f = V for the six rigid unit
/// motions V and integrate. Returns (extrapolated, at ε).
pub fn rigid_resistance(
    d: &Discretisation,
    epsilon: f64,
    c: DVec3,
    mu: f64,
    extrapolation: Extrapolation,
) -> Result<(Resistance, Resistance)> {
    rigid_resistance_in(d, Kernel::Free, epsilon, c, mu, extrapolation)
}

/// [`rigid_resistance`] in the fluid of `kernel` (e.g. above a no-slip wall).
pub fn rigid_resistance_in(
    d: &Discretisation,
    kernel: Kernel,
    epsilon: f64,
    c: DVec3,
    mu: f64,
    extrapolation: Extrapolation,
) -> Result<(Resistance, Resistance)> {
    check_viscosity(mu)?;
    let b = rigid_rhs(d, c, 3 * d.len());
    let (x0, x) = solve_extrapolated_in(d, kernel, epsilon, &b, extrapolation)?;
    Ok((integrate(d, &x0, c, mu), integrate(d, &x, c, mu)))
}

/// Nyström (classic) regularised Stokeslets with point forces: force points = quadrature
/// points = `points`, the unknowns the forces themselves. The matrix S^ε(x_m − x_n) is symmetric
/// positive definite, solved by Cholesky, and the resistance R = Vᵀ S⁻¹ V is symmetric to
/// round-off (Cortez, Fauci & Medovikov 2005, §3). It needs h ≲ ε and converges slowly; it is
/// kept as the reference symmetric discretisation.
pub fn nystrom_resistance(points: &[DVec3], epsilon: f64, c: DVec3, mu: f64) -> Result<Resistance> {
    check_viscosity(mu)?;
    if !(epsilon.is_finite() && epsilon > 0.0) {
        return Err(Error::param(
            "epsilon_m",
            epsilon,
            "the regularisation ε must be positive",
        ));
    }
    let mut d = Discretisation {
        start: vec![0],
        ..Default::default()
    };
    for p in points {
        d.targets.push(*p);
        d.push_point(*p, 1.0, epsilon * epsilon, true);
        d.start.push(d.qx.len());
    }
    let a = d.assemble();
    let b = rigid_rhs(&d, c, 3 * d.len());
    let llt = a.llt(Side::Lower).map_err(|e| Error::Numerical {
        method: "regularised Stokeslet Cholesky".into(),
        why: format!("matrix not positive definite ({e:?}): coincident points?"),
    })?;
    let x = llt.solve(&b);
    // R = Vᵀ x (unknowns are forces, not densities): entry (i, j) = Σ V_i · f_j.
    let mut r = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in 0..6 {
            r[i][j] = (0..b.nrows()).map(|k| b[(k, i)] * x[(k, j)]).sum::<f64>() * (8.0 * PI * mu);
        }
    }
    Ok(Resistance { matrix: r })
}

/// Result of a surface resistance computation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceResistance {
    /// The (extrapolated) resistance about the requested point.
    pub resistance: Resistance,
    /// Force points used.
    pub force_points: usize,
    /// Quadrature points used.
    pub quadrature_points: usize,
    /// The regularisation parameter ε of the solve (m); with Richardson, the smaller one.
    pub epsilon_m: f64,
    /// Resistance at ε alone (no extrapolation).
    pub at_epsilon: Resistance,
}

/// Nearest-neighbour resistance of the closed surface sampled by `coarse` (force points = its
/// vertices) and `fine` (quadrature = its triangle centroids and areas) about `c`, at
/// regularisation `epsilon`, extrapolated to ε → 0 as `extrapolation` says.
pub fn surface_resistance(
    coarse: &TriMesh,
    fine: &TriMesh,
    epsilon: f64,
    extrapolation: Extrapolation,
    c: DVec3,
    mu: f64,
) -> Result<SurfaceResistance> {
    surface_resistance_in(coarse, fine, epsilon, extrapolation, c, mu, Kernel::Free)
}

/// [`surface_resistance`] in the fluid of `kernel`: with [`Kernel::Wall`] the meshes are in
/// the lab frame and must lie above the wall.
pub fn surface_resistance_in(
    coarse: &TriMesh,
    fine: &TriMesh,
    epsilon: f64,
    extrapolation: Extrapolation,
    c: DVec3,
    mu: f64,
    kernel: Kernel,
) -> Result<SurfaceResistance> {
    check_viscosity(mu)?;
    coarse.check_closed("force-point mesh")?;
    fine.check_closed("quadrature mesh")?;
    let (qp, qw) = fine.quadrature();
    let d = Discretisation::nearest_neighbour(&coarse.vertices, &qp, &qw, epsilon)?;
    let (resistance, at_epsilon) = rigid_resistance_in(&d, kernel, epsilon, c, mu, extrapolation)?;
    resistance.check_physical("regularised-Stokeslet surface resistance")?;
    Ok(SurfaceResistance {
        resistance,
        force_points: coarse.vertices.len(),
        quadrature_points: qp.len(),
        epsilon_m: epsilon,
        at_epsilon,
    })
}

/// Thickness scale ℓ = 3V/A of a closed mesh (m): the radius for a sphere, ≈ the short
/// semi-axis for slender bodies. ε is set relative to it.
pub fn thickness_scale(mesh: &TriMesh) -> f64 {
    3.0 * mesh.signed_volume() / mesh.area()
}

/// How the flagellum's nodes map onto the clusters of a cell discretisation.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LineMap {
    /// The cluster each node belongs to.
    pub cluster: Vec<usize>,
    /// (cluster, node) for each line cluster: the node its velocity is imposed at.
    pub collocation: Vec<(usize, usize)>,
}

/// Nonlocal hydrodynamics: the head surface (nearest-neighbour regularised Stokeslets) and the
/// flagellum centreline (a line of regularised Stokeslets with ε = `line_epsilon_over_radius`
/// · a(s), each node's arclength cell sampled by sub-points) in one dense system, so head and
/// flagellum feel each other's flow. With `params.extrapolation`, the head part is
/// extrapolated in ε as for the resistance matrix (the line ε is physical — it sets the
/// filament radius — and is not extrapolated).
#[derive(Debug, Clone)]
pub struct StokesletHydro {
    /// Head force points (m, body frame: centroid at the origin).
    pub head_points: Vec<DVec3>,
    /// Head quadrature points and weights.
    pub head_quadrature: (Vec<DVec3>, Vec<f64>),
    /// Head regularisation ε (m).
    pub epsilon_m: f64,
    /// Parameters.
    pub params: StokesletParams,
    /// Viscosity (Pa·s).
    pub viscosity: f64,
    /// The head's own resistance (from the same discretisation).
    pub head: Resistance,
    /// The head's nearest-neighbour clusters (body frame), assigned once: the assignment of
    /// every quadrature point to its nearest force point is O(N·Q) and the head is rigid.
    head_clusters: Discretisation,
}

impl StokesletHydro {
    /// Build from a head force-point mesh and a fine quadrature mesh, both in the body frame
    /// (head centroid at the origin).
    pub fn new(
        coarse: &TriMesh,
        fine: &TriMesh,
        epsilon: f64,
        params: StokesletParams,
        mu: f64,
    ) -> Result<Self> {
        params.validate()?;
        let head =
            surface_resistance(coarse, fine, epsilon, params.extrapolation, DVec3::ZERO, mu)?
                .resistance;
        let head_quadrature = fine.quadrature();
        let head_clusters = Discretisation::nearest_neighbour(
            &coarse.vertices,
            &head_quadrature.0,
            &head_quadrature.1,
            epsilon,
        )?;
        Ok(StokesletHydro {
            head_points: coarse.vertices.clone(),
            head_quadrature,
            epsilon_m: epsilon,
            params,
            viscosity: mu,
            head,
            head_clusters,
        })
    }

    /// The head's nearest-neighbour discretisation (body frame): the cached one, rebuilt if the
    /// public head fields were changed after construction.
    pub fn head_discretisation(&self) -> Result<Discretisation> {
        let c = &self.head_clusters;
        let same = c.targets == self.head_points
            && c.qx.len() == self.head_quadrature.0.len()
            && c.qe2.first() == Some(&(self.epsilon_m * self.epsilon_m));
        if same {
            return Ok(c.clone());
        }
        let (qp, qw) = &self.head_quadrature;
        Discretisation::nearest_neighbour(&self.head_points, qp, qw, self.epsilon_m)
    }

    /// The head's force points (body frame) with the area of the surface each one owns in the
    /// nearest-neighbour discretisation (m²): the head as a set of surface patches, e.g. for a
    /// contact model.
    pub fn head_patches(&self) -> Result<Vec<(DVec3, f64)>> {
        let d = self.head_discretisation()?;
        Ok((0..d.len())
            .map(|k| (self.head_points[k], d.cluster_moments(k, DVec3::ZERO).0))
            .collect())
    }

    /// The head surface and the flagellum `line` as one discretisation, body frame, and how the
    /// flagellum nodes map onto its clusters.
    ///
    /// The nodes form [`LineClusters`]: stretches at least [`LINE_CLUSTER_OVER_EPSILON`] line ε
    /// long (and at least `line_nodes_per_point` nodes), each node's arclength cell sampled on
    /// the polygon, one-sided at the ends. A node closer to the head surface (its force and
    /// quadrature points) than its own line ε is never a collocation target: a collocation
    /// point on the head's own forces makes the dense system near-singular (a flagellum whose
    /// base node sat on a head vertex, as geodesic meshes of even frequency have on the long
    /// axis, amplified round-off to ~3e-3 in the swimming velocity), and whether it does
    /// depended on the mesh. Its cluster reaches on to the next eligible node, so its stretch
    /// of flagellum keeps its force.
    pub(crate) fn discretise(&self, line: &Centreline<'_>) -> Result<(Discretisation, LineMap)> {
        let mut d = self.head_discretisation()?;
        let n = line.len();
        let ratio = self.params.line_epsilon_over_radius;
        // The head's extent about the body origin, to skip nodes that cannot be near it.
        let (qp, _) = &self.head_quadrature;
        let reach = qp
            .iter()
            .chain(&self.head_points)
            .map(|p| p.length())
            .fold(0.0, f64::max);
        let eligible: Vec<bool> = (0..n)
            .map(|i| {
                let x = line.positions[i];
                let eps = ratio * line.radii[i];
                if x.length() > reach + eps {
                    return true;
                }
                let near = qp
                    .iter()
                    .chain(&self.head_points)
                    .map(|p| p.distance_squared(x))
                    .fold(f64::INFINITY, f64::min);
                near >= eps * eps
            })
            .collect();
        let clusters = LineClusters::build(
            line,
            ratio,
            self.params.line_nodes_per_point.max(1),
            &eligible,
        )?;
        let mut map = LineMap {
            cluster: vec![0; n],
            collocation: Vec::new(),
        };
        let x = line.positions;
        for (r, &t) in clusters.ranges.iter().zip(&clusters.target) {
            let c = d.len();
            let mut points = Vec::new();
            for i in r.clone() {
                let eps = ratio * line.radii[i];
                // The node's arclength cell on the polygon: half the segment to each neighbour
                // (one-sided at the ends, so no quadrature point leaves the flagellum).
                let halves = [
                    (i > 0).then(|| (x[i - 1].midpoint(x[i]), x[i])),
                    (i + 1 < n).then(|| (x[i], x[i].midpoint(x[i + 1]))),
                ];
                let chord: f64 = halves.iter().flatten().map(|(a, b)| a.distance(*b)).sum();
                for (a, b) in halves.into_iter().flatten() {
                    // Each half carries its share of the node's arclength weight.
                    let w = if chord > 0.0 {
                        line.weights[i] * a.distance(b) / chord
                    } else {
                        0.5 * line.weights[i]
                    };
                    // Sub-points at most ε/2 apart so the near-singular line integral is resolved.
                    let sub = ((2.0 * w / eps).ceil() as usize).clamp(1, 64);
                    for j in 0..sub {
                        let u = (j as f64 + 0.5) / sub as f64;
                        points.push((a.lerp(b, u), w / sub as f64, eps));
                    }
                }
                map.cluster[i] = c;
            }
            d.add_cluster(x[t], points);
            map.collocation.push((c, t));
        }
        Ok((d, map))
    }

    /// Right-hand sides (`rows` × motions) of the cell's clusters: head force points move
    /// rigidly, each line cluster with the velocity of its collocation node, each vector mapped
    /// by `to_frame` (identity in the body frame, the body → lab rotation for a walled fluid);
    /// rows beyond the cell stay zero.
    pub(crate) fn cell_rhs(
        &self,
        map: &LineMap,
        motions: &[Motion<'_>],
        rows: usize,
        to_frame: impl Fn(DVec3) -> DVec3,
    ) -> Mat<f64> {
        let mut b = Mat::<f64>::zeros(rows, motions.len());
        for (j, m) in motions.iter().enumerate() {
            let u = DVec3::from_slice(&m.head[..3]);
            let w = DVec3::from_slice(&m.head[3..]);
            for (k, x) in self.head_points.iter().enumerate() {
                let v = to_frame(u + w.cross(*x));
                for i in 0..3 {
                    b[(3 * k + i, j)] = v[i];
                }
            }
            for &(c, k) in &map.collocation {
                let v = to_frame(m.nodes[k]);
                for i in 0..3 {
                    b[(3 * c + i, j)] = v[i];
                }
            }
        }
        b
    }

    fn solve(
        &self,
        d: &Discretisation,
        map: &LineMap,
        line: &Centreline<'_>,
        motions: &[Motion<'_>],
    ) -> Result<Vec<Forces>> {
        let b = self.cell_rhs(map, motions, 3 * d.len(), |v| v);
        let (x, _) = solve_extrapolated(d, self.epsilon_m, &b, self.params.extrapolation)?;
        Ok(self.collect_forces(d, map, &x, line, motions.len()))
    }

    /// The fluid's force on head (total force and torque about the centroid) and nodes from the
    /// solution `x` (force densities / 8πμ, body frame, one column per motion) on the
    /// discretisation `d` whose first clusters are the head's and next the line's.
    pub(crate) fn collect_forces(
        &self,
        d: &Discretisation,
        map: &LineMap,
        x: &Mat<f64>,
        line: &Centreline<'_>,
        count: usize,
    ) -> Vec<Forces> {
        let nh = self.head_points.len();
        let s = 8.0 * PI * self.viscosity;
        let moments: Vec<(f64, DVec3)> =
            (0..nh).map(|k| d.cluster_moments(k, DVec3::ZERO)).collect();
        (0..count)
            .map(|j| {
                let f =
                    |k: usize| DVec3::new(x[(3 * k, j)], x[(3 * k + 1, j)], x[(3 * k + 2, j)]) * s;
                let mut hf = DVec3::ZERO;
                let mut ht = DVec3::ZERO;
                for (k, (w, mom)) in moments.iter().enumerate() {
                    hf -= f(k) * *w;
                    ht -= mom.cross(f(k));
                }
                let nodes = (0..line.len())
                    .map(|k| -f(map.cluster[k]) * line.weights[k])
                    .collect();
                Forces {
                    head: [hf.x, hf.y, hf.z, ht.x, ht.y, ht.z],
                    nodes,
                }
            })
            .collect()
    }
}

/// Shortest stretch of flagellum that carries one force density, in units of its line ε.
///
/// With one unknown per node and the node spacing h near ε, collocation of the piecewise-
/// constant line density is singular: the discrete symbol of the alternating (node-to-node
/// sawtooth) mode, Σₙ (−1)ⁿ ∫_{cell n} S^ε, crosses zero at h ≈ 0.97 ε (measured on preset L:
/// the free-swimming speed goes to ±9× the RFT value there and is off by > 5 % from h ≈ 0.7 ε to
/// 1.4 ε). Grouping consecutive nodes into clusters at least this many ε long — Smith's
/// nearest-neighbour idea (Smith 2018, J. Comput. Phys. 358:88; Gallagher & Smith 2018,
/// Phys. Rev. Fluids 3:053101) on the line: a coarse force grid, the fine node grid as quadrature —
/// keeps the collocation well posed whatever the beat's node count; at 2ε the speed is
/// independent of the node count to 0.1 % (crates/spermsim/tests/agreement.rs).
pub const LINE_CLUSTER_OVER_EPSILON: f64 = 2.0;

/// Consecutive flagellum nodes grouped into force clusters (see [`LINE_CLUSTER_OVER_EPSILON`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LineClusters {
    /// Node ranges of the clusters, base to tip, covering every node once.
    pub ranges: Vec<std::ops::Range<usize>>,
    /// The collocation node of each cluster: the one nearest its arclength midpoint.
    pub target: Vec<usize>,
}

impl LineClusters {
    /// Group the nodes of `line` (radii a(s), line ε = `epsilon_over_radius` · a) greedily from
    /// the base into stretches of arclength ≥ [`LINE_CLUSTER_OVER_EPSILON`] × their largest ε;
    /// a short remainder at the tip joins the last cluster.
    pub fn new(line: &Centreline<'_>, epsilon_over_radius: f64) -> Self {
        Self::build(line, epsilon_over_radius, 1, &vec![true; line.len()])
            .expect("every node is eligible")
    }

    /// [`LineClusters::new`] with clusters of at least `min_nodes` nodes whose collocation
    /// targets are only nodes marked `eligible` (a node on the head's force points is not; see
    /// [`StokesletHydro::discretise`]): a cluster closes only once it holds an eligible node,
    /// and its target is the eligible node nearest its arclength midpoint. Errors when no node
    /// is eligible.
    pub fn build(
        line: &Centreline<'_>,
        epsilon_over_radius: f64,
        min_nodes: usize,
        eligible: &[bool],
    ) -> Result<Self> {
        let n = line.len();
        if !eligible.iter().any(|&e| e) {
            return Err(Error::Numerical {
                method: "regularised Stokeslets".into(),
                why: "every flagellum node lies on the head's force points".into(),
            });
        }
        let mut ranges: Vec<std::ops::Range<usize>> = Vec::new();
        let mut start = 0;
        let mut len = 0.0;
        let mut eps: f64 = 0.0;
        let mut has_target = false;
        for i in 0..n {
            len += line.weights[i];
            eps = eps.max(epsilon_over_radius * line.radii[i]);
            has_target |= eligible[i];
            if has_target && len >= LINE_CLUSTER_OVER_EPSILON * eps && i + 1 - start >= min_nodes {
                ranges.push(start..i + 1);
                start = i + 1;
                len = 0.0;
                eps = 0.0;
                has_target = false;
            }
        }
        if start < n {
            match ranges.last_mut() {
                Some(last) => last.end = n,
                None => ranges.push(0..n),
            }
        }
        let target = ranges
            .iter()
            .map(|r| {
                let w: f64 = r.clone().map(|i| line.weights[i]).sum();
                let mut acc = 0.0;
                let mut best = r.start;
                let mut best_d = f64::INFINITY;
                for i in r.clone() {
                    let mid = acc + 0.5 * line.weights[i];
                    let d = (mid - 0.5 * w).abs();
                    if eligible[i] && d < best_d {
                        best_d = d;
                        best = i;
                    }
                    acc += line.weights[i];
                }
                best
            })
            .collect();
        Ok(LineClusters { ranges, target })
    }
}

impl Hydrodynamics for StokesletHydro {
    fn name(&self) -> &'static str {
        "stokeslet"
    }

    fn head_resistance(&self) -> &Resistance {
        &self.head
    }

    fn forces(&self, line: &Centreline<'_>, motions: &[Motion<'_>]) -> Result<Vec<Forces>> {
        line.validate()?;
        for m in motions {
            check_motion(m, line.len())?;
        }
        let (d, map) = self.discretise(line)?;
        self.solve(&d, &map, line, motions)
    }
}

/// The n3 × n3 matrix (and, with `derivative`, its ε-derivative) filled in parallel by
/// `fill(k, columns, derivative columns)` for each block of three columns (force point k).
fn fill_columns<F>(n3: usize, derivative: bool, fill: F) -> (Mat<f64>, Option<Mat<f64>>)
where
    F: Fn(usize, faer::MatMut<'_, f64>, Option<faer::MatMut<'_, f64>>) + Sync,
{
    let mut a = Mat::<f64>::zeros(n3, n3);
    if derivative {
        let mut da = Mat::<f64>::zeros(n3, n3);
        a.par_col_chunks_mut(3)
            .zip(da.par_col_chunks_mut(3))
            .enumerate()
            .for_each(|(k, (b, db))| fill(k, b, Some(db)));
        (a, Some(da))
    } else {
        a.par_col_chunks_mut(3)
            .enumerate()
            .for_each(|(k, b)| fill(k, b, None));
        (a, None)
    }
}
