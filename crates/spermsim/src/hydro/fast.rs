//! The fast nonlocal cell solver: the same discretisation as [`StokesletHydro`] /
//! [`WallStokeslets`], assembled in a fraction of the time, in free space, above one wall or in
//! a channel.
//!
//! **Where the time goes.** The nearest-neighbour method keeps the head's fine quadrature
//! (Q ≈ 10⁴–6·10⁴ points, spacing ≤ ε) only to integrate the kernel's near-singular core, yet a
//! direct assembly evaluates every target against every fine point: (N_h + N_f)·Q kernels per
//! instant, ~95 % of a free-swimming solve. Two facts remove almost all of it:
//!
//! 1. *The head is rigid.* In the body frame the free-space head–head block (and its
//!    ε-derivative) never changes: it is assembled once, at construction, exactly as
//!    [`StokesletHydro`] assembles it.
//! 2. *Far clusters are smooth.* A target farther than `far_ratio` × ρ from a cluster's
//!    centroid (ρ the cluster's radius) sees the cluster's integral ∫ S dA as one regularised
//!    Stokeslet at the centroid carrying the cluster's whole weight: the first moment vanishes
//!    about the centroid, and the neglected second moments are O((ρ/d)²) of that cluster's
//!    contribution. The wall's image terms are smooth on the scale of the distance to the image,
//!    so they use the same rule with the distance from the target to the cluster's *mirrored*
//!    centroid — near the wall the image part of the head–head block collapses too.
//!
//! The system is solved in the body frame: the free Stokeslet is frame-indifferent, and each
//! 3×3 image block is evaluated in the lab and rotated back (Rᵀ M R). The ε → 0 extrapolation
//! and the merging of a neck node into the head are those of [`StokesletHydro`]. With
//! `far_ratio` = 0 the answer is [`StokesletHydro`]'s / [`WallStokeslets`]'s to round-off
//! (tested); the default's effect on the swimming speed is in the convergence table of
//! docs/boundaries.md. In a channel the upper wall's image terms follow the same far rule
//! about the centroid mirrored in that wall, and the walls' mutual reflections
//! ([`super::channel`], smooth on the scale of the depth) are one table look-up per cluster
//! at its centroid; the reference solver represents the upper wall by a plate patch instead,
//! and the two agree within 2e-3 (tests/walls.rs).

use super::blakelet::{image8pi, stokeslet8pi, Dual, Scalar};
use super::boundary::Boundary;
use super::channel::{upper_image8pi, ChannelKernel};
use super::stokeslet::{Discretisation, Extrapolation, Factor, Kernel, StokesletHydro};
use super::{check_motion, Centreline, Forces, Hydrodynamics, Motion, Resistance};
use crate::error::{Error, Result};
use crate::pose::Pose;
use faer::prelude::*;
use faer::Mat;
use glam::{DMat3, DVec3};
use rayon::prelude::*;

/// Default far-field ratio of the fast solver (see the module docs and docs/boundaries.md).
pub const DEFAULT_FAST_FAR_RATIO: f64 = 6.0;

/// A cluster seen from afar.
#[derive(Debug, Clone, Copy)]
struct Summary {
    c: [f64; 3],
    w: f64,
    rho2: f64,
    e2: f64,
    var: f64,
    uniform: bool,
}

fn summarise(d: &Discretisation, k: usize) -> Summary {
    let r = d.start[k]..d.start[k + 1];
    let mut w = 0.0;
    let mut c = [0.0; 3];
    for q in r.clone() {
        w += d.qw[q];
        c[0] += d.qw[q] * d.qx[q];
        c[1] += d.qw[q] * d.qy[q];
        c[2] += d.qw[q] * d.qz[q];
    }
    let c = c.map(|v| v / w);
    let mut rho2 = 0.0_f64;
    let mut uniform = true;
    for q in r.clone() {
        let e = [d.qx[q] - c[0], d.qy[q] - c[1], d.qz[q] - c[2]];
        rho2 = rho2.max(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
        uniform &= d.qe2[q] == d.qe2[r.start] && d.qvar[q] == d.qvar[r.start];
    }
    Summary {
        c,
        w,
        rho2,
        e2: d.qe2[r.start],
        var: d.qvar[r.start],
        uniform,
    }
}

/// The fast nonlocal solver (see the module docs).
#[derive(Debug, Clone)]
pub struct FastStokeslets {
    /// The cell's discretisation and parameters (body frame).
    pub cell: StokesletHydro,
    /// No boundary, one wall or a channel.
    pub boundary: Boundary,
    /// A channel's kernel (the upper wall's image and the walls' mutual reflections).
    channel: Option<ChannelKernel>,
    /// Far-field ratio (0: every quadrature point always).
    pub far_ratio: f64,
    head: Discretisation,
    head_summary: Vec<Summary>,
    a_hh: Mat<f64>,
    da_hh: Mat<f64>,
}

/// Unknowns from which a system's columns are filled in parallel. Below it one column block
/// is too little work to hand to another thread: a cell near a wall (a few hundred unknowns,
/// tens of thousands of solves in a 17 s run) ran twice as long in wall time, and used four
/// times the CPU, with the fill and faer's LU on both cores of the 2-core machine as on one
/// (docs/benchmarks.md).
pub const PARALLEL_FILL_UNKNOWNS: usize = 3000;

impl FastStokeslets {
    /// The cell of `cell` in the fluid bounded by `boundary` (none or one wall), with the
    /// default far-field ratio. Assembles the head–head block once.
    pub fn new(cell: StokesletHydro, boundary: Boundary) -> Result<Self> {
        Self::with_far_ratio(cell, boundary, DEFAULT_FAST_FAR_RATIO)
    }

    /// [`FastStokeslets::new`] with a chosen far-field ratio.
    pub fn with_far_ratio(
        cell: StokesletHydro,
        boundary: Boundary,
        far_ratio: f64,
    ) -> Result<Self> {
        boundary.validate()?;
        let channel = match boundary {
            Boundary::Channel { z_m, depth_m } => Some(ChannelKernel::new(z_m, depth_m)?),
            _ => None,
        };
        if !(far_ratio.is_finite() && far_ratio >= 0.0) {
            return Err(Error::param("far_ratio", far_ratio, "must be ≥ 0"));
        }
        if cell.params.extrapolation == Extrapolation::Richardson {
            return Err(Error::Unsupported(
                "the fast solver extrapolates in ε by the derivative (or not at all), not by Richardson".into(),
            ));
        }
        let head = cell.head_discretisation()?;
        let (a_hh, da_hh) = head.assemble_kernel(Kernel::Free, true);
        let da_hh = da_hh.expect("derivative requested");
        let head_summary = (0..head.len()).map(|k| summarise(&head, k)).collect();
        Ok(FastStokeslets {
            cell,
            boundary,
            channel,
            far_ratio,
            head,
            head_summary,
            a_hh,
            da_hh,
        })
    }

    fn solve(
        &self,
        pose: Option<&Pose>,
        line: &Centreline<'_>,
        motions: &[Motion<'_>],
    ) -> Result<Vec<Forces>> {
        line.validate()?;
        for m in motions {
            check_motion(m, line.len())?;
        }
        let (d, map) = self.cell.discretise(line)?;
        let nh = self.head.len();
        let n = d.len();
        let wall = match (self.boundary.lower_z(), pose) {
            (Some(z), Some(p)) => Some((z, *p)),
            (Some(_), None) => {
                return Err(Error::Unsupported(
                    "a fluid bounded by walls needs the cell's pose: call forces_at".into(),
                ))
            }
            _ => None,
        };
        let derivative = self.cell.params.extrapolation == Extrapolation::Derivative;
        let summary: Vec<Summary> = (0..n)
            .map(|k| {
                if k < nh {
                    self.head_summary[k]
                } else {
                    summarise(&d, k)
                }
            })
            .collect();
        // Lab coordinates of every point for the image terms.
        let lab = wall.map(|(z, p)| {
            let r = DMat3::from_quat(p.orientation.normalize());
            let map = |v: [f64; 3]| (r * DVec3::from_array(v) + p.position).to_array();
            let t: Vec<[f64; 3]> = d.targets.iter().map(|t| map(t.to_array())).collect();
            let q: Vec<[f64; 3]> = (0..d.qx.len())
                .map(|i| map([d.qx[i], d.qy[i], d.qz[i]]))
                .collect();
            let c: Vec<[f64; 3]> = summary.iter().map(|s| map(s.c)).collect();
            (z, r, t, q, c)
        });
        if let Some((z, _, t, q, _)) = &lab {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            let (mut x0, mut x1, mut y0, mut y1) = (lo, hi, lo, hi);
            for v in t.iter().chain(q.iter()) {
                (lo, hi) = (lo.min(v[2]), hi.max(v[2]));
                (x0, x1) = (x0.min(v[0]), x1.max(v[0]));
                (y0, y1) = (y0.min(v[1]), y1.max(v[1]));
            }
            let outside = |which: &str, at: f64, gap: f64| {
                Error::Numerical {
                method: "regularised Blakelets (fast)".into(),
                why: format!(
                    "a point of the cell at z = {:.4} µm is not inside the fluid ({which} wall, gap {:.4} µm)",
                    at * 1e6,
                    gap * 1e6
                ),
            }
            };
            if lo.is_nan() || lo <= *z {
                return Err(outside("lower", lo, lo - z));
            }
            if let Some(ch) = &self.channel {
                let top = ch.upper_z();
                if hi.is_nan() || hi >= top {
                    return Err(outside("upper", hi, top - hi));
                }
                let span = ((x1 - x0).powi(2) + (y1 - y0).powi(2)).sqrt();
                if span > ch.max_span_m() {
                    return Err(Error::Unsupported(format!(
                        "the cell spans {:.1} µm along the walls, more than the channel kernel covers ({:.0} depths = {:.1} µm): use a deeper channel",
                        span * 1e6,
                        super::channel::MAX_SPAN_DEPTHS,
                        ch.max_span_m() * 1e6
                    )));
                }
            }
        }
        let n3 = 3 * n;
        let mut a = Mat::<f64>::zeros(n3, n3);
        let mut da = Mat::<f64>::zeros(n3, n3);
        let far2 = self.far_ratio * self.far_ratio;
        let tx: Vec<[f64; 3]> = d.targets.iter().map(|t| t.to_array()).collect();
        let fill = |k: usize, mut col: faer::MatMut<'_, f64>, mut dcol: faer::MatMut<'_, f64>| {
            let s = &summary[k];
            let varies = derivative && s.var > 0.0;
            let range = d.start[k]..d.start[k + 1];
            let collapse = far2 > 0.0 && s.uniform;
            for (m, x) in tx.iter().enumerate() {
                let mut g = [[0.0; 3]; 3];
                let mut dg = [[0.0; 3]; 3];
                if k < nh && m < nh {
                    for i in 0..3 {
                        for j in 0..3 {
                            g[i][j] = self.a_hh[(3 * m + i, 3 * k + j)];
                            dg[i][j] = self.da_hh[(3 * m + i, 3 * k + j)];
                        }
                    }
                } else {
                    let dc = [x[0] - s.c[0], x[1] - s.c[1], x[2] - s.c[2]];
                    let dist2 = dc[0] * dc[0] + dc[1] * dc[1] + dc[2] * dc[2];
                    if collapse && dist2 > far2 * s.rho2 {
                        accumulate(&mut g, &mut dg, varies, s.w, s.e2, s.var, Pair::Free(dc));
                    } else {
                        for q in range.clone() {
                            let r = [x[0] - d.qx[q], x[1] - d.qy[q], x[2] - d.qz[q]];
                            accumulate(
                                &mut g,
                                &mut dg,
                                varies,
                                d.qw[q],
                                d.qe2[q],
                                d.qvar[q],
                                Pair::Free(r),
                            );
                        }
                    }
                }
                if let Some((z, rot, lt, lq, lc)) = &lab {
                    // Image terms in the lab, rotated into the body frame.
                    let xl = lt[m];
                    let xz = xl[2] - z;
                    let cl = lc[k];
                    let mirror = [xl[0] - cl[0], xl[1] - cl[1], xl[2] + cl[2] - 2.0 * z];
                    let dist2 =
                        mirror[0] * mirror[0] + mirror[1] * mirror[1] + mirror[2] * mirror[2];
                    let mut gi = [[0.0; 3]; 3];
                    let mut dgi = [[0.0; 3]; 3];
                    if collapse && dist2 > far2 * s.rho2 {
                        let pair = Pair::Image(xl[0] - cl[0], xl[1] - cl[1], xz, cl[2] - z);
                        accumulate(&mut gi, &mut dgi, varies, s.w, s.e2, s.var, pair);
                    } else {
                        for q in range.clone() {
                            let y = lq[q];
                            let pair = Pair::Image(xl[0] - y[0], xl[1] - y[1], xz, y[2] - z);
                            accumulate(
                                &mut gi, &mut dgi, varies, d.qw[q], d.qe2[q], d.qvar[q], pair,
                            );
                        }
                    }
                    if let Some(ch) = &self.channel {
                        // The upper wall's image (the same far rule about the centroid
                        // mirrored in it) and the walls' mutual reflections, smooth on the
                        // scale of the depth: one look-up at the centroid.
                        let top = ch.upper_z();
                        let mz = xl[2] + cl[2] - 2.0 * top;
                        let up2 = mirror[0] * mirror[0] + mirror[1] * mirror[1] + mz * mz;
                        if collapse && up2 > far2 * s.rho2 {
                            let pair = Pair::Upper(xl, cl, top);
                            accumulate(&mut gi, &mut dgi, varies, s.w, s.e2, s.var, pair);
                        } else {
                            for q in range.clone() {
                                let pair = Pair::Upper(xl, lq[q], top);
                                accumulate(
                                    &mut gi, &mut dgi, varies, d.qw[q], d.qe2[q], d.qvar[q], pair,
                                );
                            }
                        }
                        let r = ch.remainder8pi(xl, cl);
                        for i in 0..3 {
                            for j in 0..3 {
                                gi[i][j] += s.w * r[i][j];
                            }
                        }
                    }
                    let rb = |mtx: &[[f64; 3]; 3]| -> [[f64; 3]; 3] {
                        let l = DMat3::from_cols_array_2d(mtx).transpose();
                        (rot.transpose() * l * *rot).transpose().to_cols_array_2d()
                    };
                    let gb = rb(&gi);
                    let dgb = rb(&dgi);
                    for i in 0..3 {
                        for j in 0..3 {
                            g[i][j] += gb[i][j];
                            dg[i][j] += dgb[i][j];
                        }
                    }
                }
                for i in 0..3 {
                    for j in 0..3 {
                        col[(3 * m + i, j)] = g[i][j];
                        dcol[(3 * m + i, j)] = dg[i][j];
                    }
                }
            }
        };
        if n3 >= PARALLEL_FILL_UNKNOWNS {
            a.par_col_chunks_mut(3)
                .zip(da.par_col_chunks_mut(3))
                .enumerate()
                .for_each(|(k, (c, dc))| fill(k, c, dc));
        } else {
            for k in 0..n3 / 3 {
                fill(
                    k,
                    a.as_mut().subcols_mut(3 * k, 3),
                    da.as_mut().subcols_mut(3 * k, 3),
                );
            }
        }
        let b = self.cell.cell_rhs(&map, motions, n3, |v| v);
        let lu = Factor::new(&a);
        let mut x = lu.solve(&b)?;
        if derivative {
            let y = &da * &x;
            let dx = lu.solve(&y)?;
            x += &dx * Scale(self.cell.epsilon_m);
        }
        if x.col_iter().any(|c| c.iter().any(|v| !v.is_finite())) {
            return Err(Error::Numerical {
                method: "regularised Stokeslets (fast)".into(),
                why: "non-finite solution".into(),
            });
        }
        Ok(self.cell.collect_forces(&d, &map, &x, line, motions.len()))
    }
}

/// Which kernel a pair evaluates.
#[derive(Clone, Copy)]
enum Pair {
    /// Free regularised Stokeslet of r = x − X.
    Free([f64; 3]),
    /// Image terms: horizontal offset (dx, dy), field height, source height above the wall.
    Image(f64, f64, f64, f64),
    /// A channel's upper-wall image terms: field point, source, height of the upper wall.
    Upper([f64; 3], [f64; 3], f64),
}

#[inline(always)]
fn eval<T: Scalar>(p: Pair, e2: T) -> [[T; 3]; 3] {
    match p {
        Pair::Free(r) => stokeslet8pi(r, e2),
        Pair::Image(dx, dy, xz, h) => image8pi(dx, dy, xz, h, e2),
        Pair::Upper(x, y, top) => upper_image8pi(x, y, top, e2),
    }
}

/// g += w·K(ε²), and dg += w·∂K/∂ε when the point's ε varies (dual number in ε²).
#[inline(always)]
fn accumulate(
    g: &mut [[f64; 3]; 3],
    dg: &mut [[f64; 3]; 3],
    varies: bool,
    w: f64,
    e2: f64,
    eps: f64,
    pair: Pair,
) {
    if varies {
        let k = eval(
            pair,
            Dual {
                v: e2,
                d: 2.0 * eps,
            },
        );
        for i in 0..3 {
            for j in 0..3 {
                g[i][j] += w * k[i][j].v;
                dg[i][j] += w * k[i][j].d;
            }
        }
    } else {
        let k: [[f64; 3]; 3] = eval(pair, e2);
        for i in 0..3 {
            for j in 0..3 {
                g[i][j] += w * k[i][j];
            }
        }
    }
}

impl Hydrodynamics for FastStokeslets {
    fn name(&self) -> &'static str {
        "stokeslet-fast"
    }

    fn head_resistance(&self) -> &Resistance {
        &self.cell.head
    }

    fn boundary(&self) -> Boundary {
        self.boundary
    }

    fn forces(&self, line: &Centreline<'_>, motions: &[Motion<'_>]) -> Result<Vec<Forces>> {
        self.solve(None, line, motions)
    }

    fn forces_at(
        &self,
        pose: &Pose,
        line: &Centreline<'_>,
        motions: &[Motion<'_>],
    ) -> Result<Vec<Forces>> {
        if !(pose.position.is_finite() && pose.orientation.is_finite()) {
            return Err(Error::param("pose", format!("{pose:?}"), "must be finite"));
        }
        self.solve(Some(pose), line, motions)
    }
}
