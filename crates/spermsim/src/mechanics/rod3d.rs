//! The 3D elastohydrodynamic flagellum: the planar rod of [`super`] lifted to three dimensions,
//! so the bending plane of the dynein moment can roll along the flagellum and in time and the
//! head can roll, yaw and pitch (docs/mechanics.md: "inextensible Kirchhoff rod … coupled to RFT drag on
//! the flagellum and the head's 6×6 resistance matrix").
//!
//! # Model (coarse-grained rod, Moreau, Giraldi & Gadêlha 2018, J. R. Soc. Interface
//! 15:20180235, in 3D as in Walker, Ishimoto & Gaffney 2019, J. R. Soc. Interface 16:20190393)
//! The flagellum of length L is N straight segments of length Δs = L/N, each carrying an
//! orthonormal frame D_k = (t_k, d1_k, d2_k). The base (head–tail junction) has position r₀ and
//! orientation D_b (a quaternion); the unloaded rod lies along the base frame's x axis.
//! Segment frames are chained by one rotation per joint, D_k = D_{k−1} exp(φ̂_k), with the
//! rotation vector in the previous segment's frame restricted to its normal plane,
//! φ_k = a_k d1 + b_k d2 (**two angles per joint**). Inextensibility is exact by construction
//! (r_{k+1} = r_k + Δs t_k).
//!
//! **Twist is treated quasi-statically, with infinite twist rigidity and no axial rotational
//! drag**: a rotation about an axis perpendicular to t_{k−1} leaves that axis perpendicular to
//! t_k too, so the chain above is exact discrete parallel transport — the frames are the
//! rotation-minimising (Bishop) frame of the centreline and the material frame coincides with
//! it. The twist moment that keeps it so is a reaction carried to the head. The axial drag
//! 4πμa² per unit length is dropped: it is (a/L)² ≈ 10⁻⁴ of the bending drag C_N L².
//! The axoneme's intrinsic twist therefore enters only through the prescribed angle θ(s, t)
//! of the bending plane in that frame ([`BendingPlane`]), like the switch-point beat's roll.
//!
//! * **Elasticity**: curvature vector at joint j, κ_j = φ_j/h_j (h_0 = Δs/2, h_j = Δs as in the
//!   planar rod); energy E = Σ_j ½ EI(s_j) h_j |κ_j|² (Kirchhoff, isotropic bending).
//! * **Active moment** of the two doublet groups: the planar laws' scalar moment m_a(s, t)
//!   (Brokaw 1971; Riedel-Kruse et al. 2007, eq. 1) acting about the axis t × (cos θ d1 +
//!   sin θ d2), i.e. bending the rod towards cos θ d1 + sin θ d2: components
//!   m_j = m_a (−sin θ, cos θ) in (d1, d2). The preferred-curvature law is the moment
//!   EI(κ − κ₀) with κ₀ = m_a/EI along that axis. Generalised force −EI φ_j/h_j + m_j on
//!   (a_j, b_j); active power P_a = Σ_j m_j·φ̇_j.
//! * **Drag**: resistive force theory f = −[C_N I + (C_T − C_N) t tᵀ] u per unit length,
//!   integrated exactly along each rigid segment (u is linear in arclength); the head adds its
//!   full 6×6 resistance about its centroid in its own frame.
//! * **Overdamped balance** by virtual work, R(q) q̇ = Q: a joint rate φ̇_k spins the distal
//!   rod about node k with angular velocity Ω = D_{k−1} J_l(φ_k) φ̇_k (J_l the left Jacobian of
//!   SO(3)), so the generalised drag force on (a_k, b_k) is (D_{k−1} J_l e_y, D_{k−1} J_l e_z)·T_k,
//!   T_k the drag torque about node k of segments k … N−1. On the base: total force and total
//!   torque about r₀ (force- and torque-free swimming). The quaternion's four rates are closed
//!   by q·q̇ = 0 (its norm is constant; it is normalised when used). Energy balance holds in
//!   continuous time: dE/dt = P_a − D.
//!
//! Time stepping, units and tolerances are those of the planar rod ([`super::bdf::Bdf2`] on the
//! residual R q̇ − Q, lengths in L, time in τ = ζL⁴/EI_ref).

use super::bdf::{Bdf2, BdfOptions, BdfStats, ImplicitSystem};
use super::{Dynein, EnergyLedger, Filament, StepOptions};
use crate::error::{Error, Result};
use crate::hydro::Resistance;
use crate::morphology::CellParams;
use glam::{DMat3, DQuat, DVec3};
use std::cell::RefCell;
use std::f64::consts::PI;

/// Full resistance of the head about its centroid in the head frame (x to the head's tip,
/// y across its width, z through its thickness): (F, T) = −R (U, Ω).
///
/// The head frame is the base frame turned by π about its z axis (the flagellum leaves the
/// junction along −x of the head frame), as in the planar [`super::HeadDrag`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadDrag3d {
    /// The 6×6 resistance, rows/columns (U_x, U_y, U_z, Ω_x, Ω_y, Ω_z) (SI).
    pub matrix: [[f64; 6]; 6],
    /// Centroid relative to the junction, head frame (m).
    pub centroid_m: [f64; 3],
}

impl HeadDrag3d {
    /// A sphere of radius `radius_m` centred `offset_m` ahead of the junction: 6πμa, 8πμa³.
    pub fn sphere(radius_m: f64, viscosity_pa_s: f64, offset_m: f64) -> Self {
        let t = 6.0 * PI * viscosity_pa_s * radius_m;
        let r = 8.0 * PI * viscosity_pa_s * radius_m.powi(3);
        let mut m = [[0.0; 6]; 6];
        for (i, row) in m.iter_mut().enumerate() {
            row[i] = if i < 3 { t } else { r };
        }
        HeadDrag3d {
            matrix: m,
            centroid_m: [offset_m, 0.0, 0.0],
        }
    }

    /// The head of `cell` from a 6×6 resistance about its centroid in the body frame, placed
    /// where the swimmer places it ([`crate::beat::flagellum_base`]), like
    /// [`super::HeadDrag::for_cell`] but keeping every row.
    ///
    /// The centroid of a head that is symmetric about its long axis comes from a surface mesh
    /// ~1e-23 m off that axis; the stepper's error control amplifies such a seed into
    /// out-of-plane motion at the tolerance level (6e-5 L at rtol 1e-4, docs/mechanics.md), so
    /// lateral offsets below 1e-6 of the head length are roundoff and are put on the axis.
    pub fn for_cell(cell: &CellParams, r: &Resistance) -> Result<Self> {
        let mut centroid_m = (-crate::beat::flagellum_base(cell)?).to_array();
        let tiny = 1e-6 * cell.head.length_um * 1e-6;
        for c in &mut centroid_m[1..] {
            if c.abs() < tiny {
                *c = 0.0;
            }
        }
        Ok(HeadDrag3d {
            matrix: r.matrix,
            centroid_m,
        })
    }

    /// The head of `cell` from its surface ([`super::head_surface_resistance`]).
    pub fn from_head_surface(cell: &CellParams, viscosity_pa_s: f64) -> Result<Self> {
        HeadDrag3d::for_cell(cell, &super::head_surface_resistance(cell, viscosity_pa_s)?)
    }

    /// The exact ellipsoid of the head's length, width and thickness
    /// ([`super::head_ellipsoid_resistance`]).
    pub fn ellipsoid_of_head(cell: &CellParams, viscosity_pa_s: f64) -> Result<Self> {
        HeadDrag3d::for_cell(
            cell,
            &super::head_ellipsoid_resistance(cell, viscosity_pa_s)?,
        )
    }
}

/// How the base moves. The unloaded rod lies along the world x axis from the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Base3d {
    /// Position and orientation imposed (identity).
    Clamped,
    /// Junction held at the origin, free to rotate against the head's drag.
    Pinned(HeadDrag3d),
    /// Free swimming: force- and torque-free head + flagellum.
    Free(HeadDrag3d),
}

/// Direction of the dynein bending in the cross-section, in the Bishop frame (d1, d2):
/// θ(s, t) = θ₀ + q s + 2π f_r t; the rod bends towards cos θ d1 + sin θ d2. θ ≡ 0 bends in
/// the base frame's x–y plane (the planar rod).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BendingPlane {
    /// θ₀ (rad).
    pub angle_rad: f64,
    /// q: twist of the bending plane along the flagellum (rad/m).
    pub twist_rad_per_m: f64,
    /// f_r: rotation rate of the bending plane (Hz).
    pub rotation_hz: f64,
}

/// Everything that defines a 3D run.
#[derive(Debug, Clone, PartialEq)]
pub struct Rod3dConfig {
    /// The flagellum (EI(s) and RFT coefficients per segment, as for the planar rod).
    pub filament: Filament,
    /// Base condition.
    pub base: Base3d,
    /// Dynein activity: [`Dynein::Passive`], [`Dynein::PreferredCurvature`] or
    /// [`Dynein::Travelling`] (the others are planar-only for now).
    pub dynein: Dynein,
    /// Direction of the active moment in the cross-section.
    pub plane: BendingPlane,
}

#[derive(Clone, Copy)]
enum Act {
    Passive,
    Curvature { amp: f64, k: f64, w: f64 },
    Travelling { m0: f64, k: f64, w: f64, beta: f64 },
}

struct Rod3 {
    n: usize,
    ds: f64,
    h: Vec<f64>,
    ei: Vec<f64>,
    cn: Vec<f64>,
    ct: Vec<f64>,
    /// Head: 6×6 (nondimensional) and centroid (units of L) in the head frame.
    head: Option<([[f64; 6]; 6], DVec3)>,
    free_pos: bool,
    free_rot: bool,
    act: Act,
    /// θ₀, q L, 2π f_r τ.
    plane: (f64, f64, f64),
    /// The active moments at the last time asked for: they do not depend on the state, and
    /// the finite-difference Jacobian evaluates 2N + 7 residuals at one time.
    active_cache: RefCell<(f64, Vec<[f64; 2]>)>,
    /// Reusable buffers: per-segment kinematics, nodes, generalised joint drag forces.
    scratch: RefCell<Scratch>,
}

/// Per-evaluation kinematics and drag.
struct Eval {
    nodes: Vec<DVec3>,
    /// Generalised drag forces on (a_k, b_k).
    qa: Vec<[f64; 2]>,
    /// Total drag force and torque about r₀ (incl. head).
    force: DVec3,
    torque: DVec3,
    v0: DVec3,
    w0: DVec3,
}

/// The coefficients of exp(φ̂) = I + A φ̂ + B φ̂² and of the left Jacobian of SO(3),
/// J_l(φ) = I + B φ̂ + C φ̂²: A = sin θ/θ, B = (1 − cos θ)/θ², C = (θ − sin θ)/θ³, from θ².
fn so3_coefficients(th2: f64) -> (f64, f64, f64) {
    if th2 < 0.25 {
        // Taylor series in θ² to θ¹²: truncation error < 1e-16 for θ < ½ (the joint bends
        // here are ≲ 0.1 rad), no trigonometry.
        let x = th2;
        // Horner form with the reciprocals of the factorial ratios (no divisions).
        let f = |d: [f64; 6]| {
            1.0 - x
                * d[0]
                * (1.0
                    - x * d[1]
                        * (1.0 - x * d[2] * (1.0 - x * d[3] * (1.0 - x * d[4] * (1.0 - x * d[5])))))
        };
        const A: [f64; 6] = [
            1.0 / 6.0,
            1.0 / 20.0,
            1.0 / 42.0,
            1.0 / 72.0,
            1.0 / 110.0,
            1.0 / 156.0,
        ];
        const B: [f64; 6] = [
            1.0 / 12.0,
            1.0 / 30.0,
            1.0 / 56.0,
            1.0 / 90.0,
            1.0 / 132.0,
            1.0 / 182.0,
        ];
        const C: [f64; 6] = [
            1.0 / 20.0,
            1.0 / 42.0,
            1.0 / 72.0,
            1.0 / 110.0,
            1.0 / 156.0,
            1.0 / 210.0,
        ];
        (f(A), 0.5 * f(B), f(C) / 6.0)
    } else {
        let th = th2.sqrt();
        let (s, co) = th.sin_cos();
        (s / th, (1.0 - co) / th2, (th - s) / (th2 * th))
    }
}

/// For a joint bend φ = (0, a, b) (rad): exp(φ̂) and the y, z columns of the left Jacobian
/// J_l(φ) (coefficients of [`so3_coefficients`]; with φ̂² = φφᵀ − θ²I the entries are written
/// out). The rod's chain D_k = D_{k−1} exp(φ̂_k) and its spin Ω_k = Ω_{k−1} + D_{k−1} J_l φ̇_k
/// (Bishop-frame kinematics, module docs) use both; the 3D emergent beat replays them.
/// (`inline(always)`: called once per joint in every residual; left to the compiler it is not
/// inlined across the 15-value return and the 3D benchmark is 5 % slower, 12.9 vs 12.2 s.)
#[inline(always)]
pub(super) fn bend_maps(pa: f64, pb: f64) -> (DMat3, DVec3, DVec3) {
    let th2 = pa * pa + pb * pb;
    let (ca, cb, cc) = so3_coefficients(th2);
    let exp = DMat3::from_cols(
        DVec3::new(1.0 - cb * th2, ca * pb, -ca * pa),
        DVec3::new(-ca * pb, 1.0 - cb * pb * pb, cb * pa * pb),
        DVec3::new(ca * pa, cb * pa * pb, 1.0 - cb * pa * pa),
    );
    let jy = DVec3::new(-cb * pb, 1.0 - cc * pb * pb, cc * pa * pb);
    let jz = DVec3::new(cb * pa, cc * pa * pb, 1.0 - cc * pa * pa);
    (exp, jy, jz)
}

/// Reusable buffers of [`Rod3::kinematics`]: segments, nodes, joint drag forces.
type Scratch = (Vec<Seg>, Vec<DVec3>, Vec<[f64; 2]>);

/// Per-segment kinematics and drag: tangent, joint axes D_{k−1}J_l e_y, D_{k−1}J_l e_z,
/// drag force and drag torque about the segment's start node.
struct Seg {
    t: DVec3,
    ay: DVec3,
    az: DVec3,
    f: DVec3,
    tq: DVec3,
}

/// Head frame from the base frame: a half turn about the base z axis.
const HEAD_FLIP: DMat3 = DMat3::from_cols(
    DVec3::new(-1.0, 0.0, 0.0),
    DVec3::new(0.0, -1.0, 0.0),
    DVec3::new(0.0, 0.0, 1.0),
);

impl Rod3 {
    fn base_dofs(&self) -> usize {
        3 * self.free_pos as usize + 4 * self.free_rot as usize
    }

    fn dim(&self) -> usize {
        self.base_dofs() + 2 * self.n
    }

    /// Base pose and velocity from the unknowns: (r₀, q, ṙ₀, q̇).
    fn base(&self, y: &[f64], yd: &[f64]) -> (DVec3, DQuat, DVec3, DQuat) {
        let mut o = 0;
        let (r, v) = if self.free_pos {
            o = 3;
            (DVec3::from_slice(&y[..3]), DVec3::from_slice(&yd[..3]))
        } else {
            (DVec3::ZERO, DVec3::ZERO)
        };
        let (q, qd) = if self.free_rot {
            (
                DQuat::from_xyzw(y[o + 1], y[o + 2], y[o + 3], y[o]),
                DQuat::from_xyzw(yd[o + 1], yd[o + 2], yd[o + 3], yd[o]),
            )
        } else {
            (DQuat::IDENTITY, DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0))
        };
        (r, q, v, qd)
    }

    fn kinematics(&self, y: &[f64], yd: &[f64]) -> Eval {
        let n = self.n;
        let ds = self.ds;
        let (r0, q, v0, qd) = self.base(y, yd);
        let qn = q.length_squared();
        let db = DMat3::from_quat(q.normalize());
        // ω = 2 (q̇ q*)_vec / |q|² (world frame).
        let wq = qd * q.conjugate();
        let w0 = 2.0 * DVec3::new(wq.x, wq.y, wq.z) / qn;
        let o = self.base_dofs();
        // Reuse the buffers of earlier evaluations (the Jacobian takes 2N + 7 in a row).
        let mut scratch = self.scratch.borrow_mut();
        let (seg, nodes, mut qa) = {
            let (a, b, c) = &mut *scratch;
            (a, std::mem::take(b), std::mem::take(c))
        };
        let mut nodes = nodes;
        nodes.clear();
        nodes.push(r0);
        seg.clear();
        let mut d = db;
        let mut om = w0;
        let mut v = v0;
        let mut x = r0;
        for k in 0..n {
            // φ = (0, a, b) in the frame D = D_{k−1}.
            let (pa, pb) = (y[o + 2 * k], y[o + 2 * k + 1]);
            let (pad, pbd) = (yd[o + 2 * k], yd[o + 2 * k + 1]);
            let (e, jy, jz) = bend_maps(pa, pb);
            let (ay, az) = (d * jy, d * jz);
            om += ay * pad + az * pbd;
            d *= e;
            let t = d.x_axis;
            let w = om.cross(t);
            let (cn, ct) = (self.cn[k], self.ct[k]);
            let kmul = |u: DVec3| cn * u + (ct - cn) * u.dot(t) * t;
            let ka = kmul(v);
            let kb = kmul(w);
            seg.push(Seg {
                t,
                ay,
                az,
                f: -(ds * ka + 0.5 * ds * ds * kb),
                tq: t.cross(-(0.5 * ds * ds * ka + ds * ds * ds / 3.0 * kb)),
            });
            v += ds * w;
            x += ds * t;
            nodes.push(x);
        }
        qa.clear();
        qa.resize(n, [0.0; 2]);
        let mut g = DVec3::ZERO;
        let mut tq = DVec3::ZERO;
        for (k, sg) in seg.iter().enumerate().rev() {
            tq += sg.tq + (ds * sg.t).cross(g);
            g += sg.f;
            qa[k] = [sg.ay.dot(tq), sg.az.dot(tq)];
        }
        if let Some((r, c)) = &self.head {
            let dh = db * HEAD_FLIP;
            let cw = dh * *c;
            let uc = v0 + w0.cross(cw);
            let ub = dh.transpose() * uc;
            let wb = dh.transpose() * w0;
            let u = [ub.x, ub.y, ub.z, wb.x, wb.y, wb.z];
            let mut f = [0.0; 6];
            for i in 0..6 {
                f[i] = -(0..6).map(|j| r[i][j] * u[j]).sum::<f64>();
            }
            let fw = dh * DVec3::new(f[0], f[1], f[2]);
            let tw = dh * DVec3::new(f[3], f[4], f[5]);
            g += fw;
            tq += tw + cw.cross(fw);
        }
        Eval {
            nodes,
            qa,
            force: g,
            torque: tq,
            v0,
            w0,
        }
    }

    /// Hand an evaluation's buffers back for reuse.
    fn recycle(&self, e: Eval) {
        let mut s = self.scratch.borrow_mut();
        s.1 = e.nodes;
        s.2 = e.qa;
    }

    /// Active moment components (d1, d2) at joint j, nondimensional time t.
    fn active(&self, j: usize, t: f64) -> [f64; 2] {
        let s = j as f64 * self.ds;
        let m = match self.act {
            Act::Passive => return [0.0, 0.0],
            Act::Curvature { amp, k, w } => self.ei[j] * amp * (k * s - w * t).sin(),
            Act::Travelling { m0, k, w, beta } => m0 * (beta * (k * s - w * t).sin()).tanh(),
        };
        let (th0, q, wr) = self.plane;
        let (sn, cs) = (th0 + q * s + wr * t).sin_cos();
        [-sn * m, cs * m]
    }

    /// Fill the cache with the active moments at t.
    fn active_at(&self, t: f64) -> std::cell::Ref<'_, (f64, Vec<[f64; 2]>)> {
        {
            let mut c = self.active_cache.borrow_mut();
            if c.0 != t || c.1.len() != self.n {
                c.0 = t;
                c.1 = (0..self.n).map(|j| self.active(j, t)).collect();
            }
        }
        self.active_cache.borrow()
    }

    fn eval(&self, t: f64, y: &[f64], yd: &[f64], out: &mut [f64]) {
        let e = self.kinematics(y, yd);
        let act = self.active_at(t);
        let mut o = 0;
        if self.free_pos {
            out[..3].copy_from_slice(&(-e.force).to_array());
            o = 3;
        }
        if self.free_rot {
            out[o..o + 3].copy_from_slice(&(-e.torque).to_array());
            out[o + 3] = (0..4).map(|i| y[o + i] * yd[o + i]).sum();
            o += 4;
        }
        for k in 0..self.n {
            let m = act.1[k];
            for c in 0..2 {
                let phi = y[o + 2 * k + c];
                out[o + 2 * k + c] = -e.qa[k][c] + self.ei[k] * phi / self.h[k] - m[c];
            }
        }
        drop(act);
        self.recycle(e);
    }

    /// (P_a, D) nondimensional.
    fn powers(&self, t: f64, y: &[f64], yd: &[f64]) -> [f64; 2] {
        let e = self.kinematics(y, yd);
        let o = self.base_dofs();
        let mut pa = 0.0;
        let mut diss = -(e.force.dot(e.v0) + e.torque.dot(e.w0));
        for k in 0..self.n {
            let m = self.active(k, t);
            for c in 0..2 {
                let pd = yd[o + 2 * k + c];
                pa += m[c] * pd;
                diss -= e.qa[k][c] * pd;
            }
        }
        self.recycle(e);
        [pa, diss]
    }

    fn elastic(&self, y: &[f64]) -> f64 {
        let o = self.base_dofs();
        (0..self.n)
            .map(|k| {
                let (a, b) = (y[o + 2 * k], y[o + 2 * k + 1]);
                0.5 * self.ei[k] * (a * a + b * b) / self.h[k]
            })
            .sum()
    }
}

impl ImplicitSystem for Rod3 {
    fn dim(&self) -> usize {
        Rod3::dim(self)
    }
    fn residual(&self, t: f64, y: &[f64], yd: &[f64], out: &mut [f64]) {
        self.eval(t, y, yd, out);
    }
}

/// A picture of the 3D rod at one instant (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct Rod3dState {
    /// Time (s).
    pub time_s: f64,
    /// Node positions r_0 … r_N (m).
    pub nodes_m: Vec<DVec3>,
    /// Base (flagellum-start) frame as a unit quaternion (the integrated one, so its sign is
    /// continuous in time); the head frame is this frame turned by π about its z axis.
    pub base_orientation: DQuat,
    /// Joint bends (a_j, b_j) (rad): the rotation vectors in (d1, d2) of the previous frame.
    pub bends_rad: Vec<[f64; 2]>,
    /// Curvature vectors at the joints, components in (d1, d2) (1/m).
    pub curvature_per_m: Vec<[f64; 2]>,
}

/// Mean swimming of a free 3D rod over a time window ([`Simulation3d::swim`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Swim3d {
    /// |Δ head centroid| over the window / its duration (m/s).
    pub speed_m_s: f64,
    /// Mean head roll rate over the window: the body-frame angular velocity about the head's
    /// long axis (x of the head frame, towards its tip), from the orientation increments of the
    /// accepted steps (rad/s).
    pub roll_rate_rad_s: f64,
    /// The state at the end of the window.
    pub state: Rod3dState,
}

/// A running 3D elastohydrodynamic simulation.
pub struct Simulation3d {
    rod: Rod3,
    solver: Bdf2,
    length: f64,
    tau: f64,
    ei_ref: f64,
    ledger: EnergyLedger,
    powers: [f64; 2],
}

impl Simulation3d {
    /// Start from the rod along +x bent by the joint rotations `bends_rad` (N entries
    /// (a_j, b_j), rotation vector components in (d1, d2) of the previous segment's frame;
    /// all zero is straight), base at the origin with the identity orientation.
    pub fn new(config: &Rod3dConfig, bends_rad: &[[f64; 2]], options: StepOptions) -> Result<Self> {
        let f = &config.filament;
        let n = f.segments();
        if n < 4 || f.drag.len() != n || !(f.length_m > 0.0 && f.length_m.is_finite()) {
            return Err(Error::param(
                "filament",
                n,
                "need ≥ 4 segments, one drag entry per segment and a positive length",
            ));
        }
        if let Some(e) = f
            .bending_stiffness_n_m2
            .iter()
            .find(|e| !(**e > 0.0 && e.is_finite()))
        {
            return Err(Error::param(
                "bending_stiffness_n_m2",
                e,
                "must be positive",
            ));
        }
        if bends_rad.len() != n {
            return Err(Error::param(
                "bends_rad",
                bends_rad.len(),
                format!("need one bend per joint ({n})"),
            ));
        }
        let nf = n as f64;
        let zeta = f.drag.iter().map(|d| d.normal_pa_s).sum::<f64>() / nf;
        let ei_ref = f.bending_stiffness_n_m2.iter().sum::<f64>() / nf;
        if zeta.is_nan() || zeta <= 0.0 {
            return Err(Error::param("drag", zeta, "normal drag must be positive"));
        }
        let l = f.length_m;
        let tau = zeta * l.powi(4) / ei_ref;
        let ds = 1.0 / nf;
        let mut h = vec![ds; n];
        h[0] = 0.5 * ds;
        let m_scale = ei_ref / l;
        let finite = |field: &str, v: f64| -> Result<f64> {
            if v.is_finite() {
                Ok(v)
            } else {
                Err(Error::param(field, v, "must be finite"))
            }
        };
        let act = match super::nondimensional_dynein(&config.dynein, l, tau, m_scale)? {
            super::DyneinNd::Passive => Act::Passive,
            super::DyneinNd::Curvature { amp, k, w } => Act::Curvature { amp, k, w },
            super::DyneinNd::Travelling { m0, k, w, beta } => Act::Travelling { m0, k, w, beta },
            _ => {
                return Err(Error::Unsupported(
                    "the 3D rod supports the passive, preferred-curvature and travelling \
                     dynein laws only"
                        .into(),
                ))
            }
        };
        let p = config.plane;
        let plane = (
            finite("plane.angle_rad", p.angle_rad)?,
            finite("plane.twist_rad_per_m", p.twist_rad_per_m)? * l,
            2.0 * PI * finite("plane.rotation_hz", p.rotation_hz)? * tau,
        );
        let (free_pos, free_rot, head) = match config.base {
            Base3d::Clamped => (false, false, None),
            Base3d::Pinned(hd) => (false, true, Some(hd)),
            Base3d::Free(hd) => (true, true, Some(hd)),
        };
        let head = head.map(|hd| {
            let mut m = [[0.0; 6]; 6];
            // Translation ζL, coupling ζL², rotation ζL³.
            for (i, row) in m.iter_mut().enumerate() {
                for (j, v) in row.iter_mut().enumerate() {
                    let power = 1 + (i >= 3) as i32 + (j >= 3) as i32;
                    *v = hd.matrix[i][j] / (zeta * l.powi(power));
                }
            }
            (m, DVec3::from_array(hd.centroid_m) / l)
        });
        let rod = Rod3 {
            n,
            ds,
            h,
            ei: f
                .bending_stiffness_n_m2
                .iter()
                .map(|e| e / ei_ref)
                .collect(),
            cn: f.drag.iter().map(|d| d.normal_pa_s / zeta).collect(),
            ct: f.drag.iter().map(|d| d.tangential_pa_s / zeta).collect(),
            head,
            free_pos,
            free_rot,
            act,
            plane,
            active_cache: RefCell::new((f64::NAN, Vec::new())),
            scratch: RefCell::new((Vec::new(), Vec::new(), Vec::new())),
        };
        let mut y0 = vec![0.0; rod.dim()];
        let o = rod.base_dofs();
        if free_rot {
            y0[o - 4] = 1.0; // quaternion w
        }
        for (k, b) in bends_rad.iter().enumerate() {
            y0[o + 2 * k] = finite("bends_rad", b[0])?;
            y0[o + 2 * k + 1] = finite("bends_rad", b[1])?;
        }
        let opts = BdfOptions {
            rtol: options.rtol,
            atol: options.atol,
            initial_step: options.initial_step_s / tau,
            max_step: options.max_step_s / tau,
            min_step: 1e-12 * options.max_step_s / tau,
        };
        let solver = Bdf2::new(&rod, 0.0, y0, opts)?;
        let mut sim = Simulation3d {
            rod,
            solver,
            length: l,
            tau,
            ei_ref,
            ledger: EnergyLedger::default(),
            powers: [0.0; 2],
        };
        sim.powers = sim.rod.powers(0.0, sim.solver.y(), sim.solver.yd());
        sim.ledger.elastic_j = sim.rod.elastic(sim.solver.y()) * ei_ref / l;
        Ok(sim)
    }

    /// The relaxation time τ = ζL⁴/EI_ref (s) used as the time unit.
    pub fn time_unit_s(&self) -> f64 {
        self.tau
    }

    /// Run a free swimmer from `bends_rad` and measure its mean speed and head roll rate over
    /// [`from_s`, `to_s`] (see [`Swim3d`]).
    pub fn swim(
        config: &Rod3dConfig,
        bends_rad: &[[f64; 2]],
        options: StepOptions,
        from_s: f64,
        to_s: f64,
    ) -> Result<Swim3d> {
        if !matches!(config.base, Base3d::Free(_)) {
            return Err(Error::param("base", "not free", "swim needs a free base"));
        }
        if !(from_s >= 0.0 && to_s > from_s && to_s.is_finite()) {
            return Err(Error::param(
                "to_s",
                to_s,
                format!("need 0 ≤ from_s ({from_s}) < to_s"),
            ));
        }
        let mut sim = Simulation3d::new(config, bends_rad, options)?;
        sim.advance_to(from_s)?;
        let s1 = sim.state_at(from_s);
        let c1 = sim.head_centroid_m(&s1);
        let mut prev = s1.base_orientation;
        let mut roll = 0.0;
        loop {
            if sim.time_s() < to_s {
                sim.step()?;
            }
            let t = sim.time_s().min(to_s);
            let st = sim.state_at(t);
            let mut dq = prev.inverse() * st.base_orientation;
            if dq.w < 0.0 {
                dq = -dq;
            }
            roll -= dq.to_scaled_axis().x; // head x = −(base x)
            prev = st.base_orientation;
            if t >= to_s {
                let c2 = sim.head_centroid_m(&st);
                let dt = to_s - from_s;
                return Ok(Swim3d {
                    speed_m_s: (c2 - c1).length() / dt,
                    roll_rate_rad_s: roll / dt,
                    state: st,
                });
            }
        }
    }

    /// The head's centroid (m) in a state of this simulation (the junction without a head).
    pub fn head_centroid_m(&self, state: &Rod3dState) -> DVec3 {
        let c = self.rod.head.map(|(_, c)| c).unwrap_or(DVec3::ZERO) * self.length;
        state.nodes_m[0] + DMat3::from_quat(state.base_orientation) * (HEAD_FLIP * c)
    }

    /// Current time (s).
    pub fn time_s(&self) -> f64 {
        self.solver.t() * self.tau
    }

    /// Stepper counters.
    pub fn stats(&self) -> BdfStats {
        self.solver.stats()
    }

    /// Energy bookkeeping so far (the load-work entry stays 0: no end load in 3D).
    pub fn ledger(&self) -> EnergyLedger {
        self.ledger
    }

    /// Take one adaptive step; returns its length (s).
    pub fn step(&mut self) -> Result<f64> {
        let t0 = self.solver.t();
        let h = self.solver.step(&self.rod).map_err(|e| match e {
            Error::Numerical { method, why } => Error::Numerical {
                method,
                why: format!(
                    "{why} in units of τ = {:e} s, i.e. at t = {:e} s",
                    self.tau,
                    t0 * self.tau
                ),
            },
            e => e,
        })?;
        let p = self
            .rod
            .powers(self.solver.t(), self.solver.y(), self.solver.yd());
        let e_unit = self.ei_ref / self.length;
        self.ledger.active_work_j += 0.5 * (p[0] + self.powers[0]) * h * e_unit;
        self.ledger.dissipated_j += 0.5 * (p[1] + self.powers[1]) * h * e_unit;
        self.powers = p;
        self.ledger.elastic_j = self.rod.elastic(self.solver.y()) * e_unit;
        Ok(h * self.tau)
    }

    /// Step until the current time reaches `t_s` (the last step may overshoot it).
    pub fn advance_to(&mut self, t_s: f64) -> Result<()> {
        while self.time_s() < t_s {
            self.step()?;
        }
        Ok(())
    }

    /// The current state.
    pub fn state(&self) -> Rod3dState {
        self.state_from(self.solver.t(), self.solver.y())
    }

    /// The state at `t_s` within the last step (quadratic interpolation of the unknowns).
    pub fn state_at(&self, t_s: f64) -> Rod3dState {
        let t = t_s / self.tau;
        self.state_from(t, &self.solver.interpolate(t))
    }

    fn state_from(&self, t: f64, y: &[f64]) -> Rod3dState {
        let rod = &self.rod;
        let l = self.length;
        let zero = vec![0.0; y.len()];
        let e = rod.kinematics(y, &zero);
        let o = rod.base_dofs();
        let bends: Vec<[f64; 2]> = (0..rod.n)
            .map(|k| [y[o + 2 * k], y[o + 2 * k + 1]])
            .collect();
        Rod3dState {
            time_s: t * self.tau,
            nodes_m: e.nodes.iter().map(|p| *p * l).collect(),
            base_orientation: rod.base(y, &zero).1.normalize(),
            curvature_per_m: bends
                .iter()
                .zip(&rod.h)
                .map(|(b, h)| [b[0] / (h * l), b[1] / (h * l)])
                .collect(),
            bends_rad: bends,
        }
    }
}
