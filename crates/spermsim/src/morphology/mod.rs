//! Cell morphology: the parameters that define one sperm cell, and the 15 WHO models of the paper.
//!
//! A [`CellParams`] is plain serde data (the TOML cell file is its serialisation). Lengths are
//! stored in micrometres with the unit in the field name, because that is the unit andrologists
//! read and write; every accessor used by the numerics returns SI (`*_m()` methods).
//!
//! The geometry of the paper (§2, Figs. 1–3): a flattened, tapering ellipsoidal head 4.2 µm long,
//! 2.85 µm wide with a 0.46 µm tip radius, containing nucleus / acrosome / membrane in volume
//! fractions 56.75 / 28.4 / 14.86 %; a 55 µm tail made of a 4 µm midpiece (Ø 1 µm), a 46 µm
//! principal piece (Ø 0.5 µm) and a 5 µm terminal piece (Ø 0.5 → 0.1 µm); a 9+2 axoneme with
//! N = 100 dynein nodes per outer doublet, the doublets split into groups of 3 and 6.
//! Where the paper is silent we choose (and document): head thickness 1.5 µm, uniform density
//! 1.1 g/cm³ (the paper assumes uniform density, §4).

mod presets;
pub mod stiffness;

pub use presets::{preset, presets, Preset, PRESET_SLUGS};

use crate::error::{Error, Result};
use crate::limits;
use crate::units::um;
use serde::{Deserialize, Serialize};

/// Length of the paper's normal flagellum (m), on which it places N = 100 dynein nodes: the
/// reference for the motor density `axoneme.dynein_nodes / REFERENCE_FLAGELLUM_LENGTH_M` (the
/// switch-point beat, [`crate::beat::switch_point`]) and for the tail-scaled activation envelope.
pub const REFERENCE_FLAGELLUM_LENGTH_M: f64 = 55e-6;

/// Outline family of the head in its face (x–y) view.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HeadShape {
    /// Egg-shaped (tapered ellipse): a smooth outline whose osculating radius at the front is
    /// `tip_radius_um` and at the rear `base_radius_um`. An untapered ellipse has end radii
    /// (W/2)²/(L/2); smaller radii taper that end.
    Ovoid,
    /// Rhombic outline, widest at mid-length, with its front and rear corners rounded by
    /// circular arcs of radius `tip_radius_um` and `base_radius_um`.
    Diamond,
}

/// The head: outline, size, lateral asymmetry and internal composition.
///
/// Body axes: x along the long axis towards the tip, y across the width (the flat face is the
/// x–y plane), z through the thickness. Every cross-section normal to x is made of four quarter
/// ellipses, with half-widths `w₊`, `w₋ = asymmetry_y·w₊` and half-thicknesses `t₊`,
/// `t₋ = asymmetry_z·t₊`, scaled so that the full width and thickness stay `width_um` and
/// `thickness_um`. `asymmetry_y < 1` breaks the x–z mirror plane (one flank flattened, seen on the
/// head's flat face); `asymmetry_z < 1` breaks the x–y mirror plane (seen on its narrow side).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeadParams {
    /// Outline family.
    pub shape: HeadShape,
    /// Length along x (µm). Paper: 4.2 µm.
    pub length_um: f64,
    /// Largest width along y (µm). Paper: 2.85 µm.
    pub width_um: f64,
    /// Largest thickness along z (µm). Not in the paper; human heads are 1–1.5 µm thick.
    pub thickness_um: f64,
    /// Radius of the front (acrosomal) end of the outline in the x–y plane (µm). Paper: 0.46 µm.
    pub tip_radius_um: f64,
    /// Radius of the rear (neck) end of the outline in the x–y plane (µm).
    pub base_radius_um: f64,
    /// Ratio of the −y half-width to the +y half-width (1 = mirror-symmetric face).
    pub asymmetry_y: f64,
    /// Ratio of the −z half-thickness to the +z half-thickness (1 = mirror-symmetric edge).
    pub asymmetry_z: f64,
    /// Volume fraction of the nucleus (paper: 56.75 %).
    pub nucleus_fraction: f64,
    /// Volume fraction of the acrosome (paper: 28.4 %).
    pub acrosome_fraction: f64,
    /// Volume fraction of the membrane and cytoplasm shell (paper: 14.86 %).
    pub membrane_fraction: f64,
}

/// A straight tail segment of uniform or linearly tapering diameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TailPiece {
    /// Length along the centreline (µm).
    pub length_um: f64,
    /// Diameter where the piece starts, on the head side (µm).
    pub diameter_start_um: f64,
    /// Diameter where the piece ends, distally (µm).
    pub diameter_end_um: f64,
}

/// The 9+2 axoneme: the motor and filament layout the beat and the stiffness are built from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxonemeParams {
    /// Number of outer doublets (9 in every motile flagellum).
    pub doublets: usize,
    /// Number of central singlets (the central pair: 2).
    pub central_singlets: usize,
    /// Dynein nodes per doublet along the flagellum (paper: N = 100).
    pub dynein_nodes: usize,
    /// The three doublets (1-based, numbered counter-clockwise seen from the head) that form the
    /// 3-doublet group; the other six form the opposite group (paper §3, switch-point principle).
    pub group_three: [usize; 3],
    /// Outer diameter of one doublet (µm). Paper: 0.05 µm.
    pub doublet_diameter_um: f64,
    /// Gap between neighbouring doublets (µm). Paper: 0.02 µm.
    pub doublet_gap_um: f64,
}

/// Material densities (the paper assumes one uniform density).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Densities {
    /// Density of the head (kg/m³).
    pub head_kg_m3: f64,
    /// Density of the tail (kg/m³).
    pub tail_kg_m3: f64,
}

/// Everything that defines one cell's morphology.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellParams {
    /// Human-readable name.
    pub name: String,
    /// The head.
    pub head: HeadParams,
    /// Midpiece (mitochondrial sheath), paper: 4 µm long, Ø 1 µm.
    pub midpiece: TailPiece,
    /// Principal piece (fibrous sheath), paper: 46 µm long, Ø 0.5 µm.
    pub principal_piece: TailPiece,
    /// Terminal (end) piece, paper: 5 µm long, Ø 0.5 → 0.1 µm.
    pub terminal_piece: TailPiece,
    /// The axoneme.
    pub axoneme: AxonemeParams,
    /// Densities.
    pub density: Densities,
}

impl Default for CellParams {
    fn default() -> Self {
        Self::normal()
    }
}

impl CellParams {
    /// The paper's normal cell (model A).
    pub fn normal() -> Self {
        CellParams {
            name: "normal".into(),
            head: HeadParams {
                shape: HeadShape::Ovoid,
                length_um: 4.2,
                width_um: 2.85,
                thickness_um: 1.5,
                tip_radius_um: 0.46,
                base_radius_um: 0.97,
                asymmetry_y: 1.0,
                asymmetry_z: 1.0,
                nucleus_fraction: 0.5675,
                acrosome_fraction: 0.284,
                membrane_fraction: 0.1486,
            },
            midpiece: TailPiece {
                length_um: 4.0,
                diameter_start_um: 1.0,
                diameter_end_um: 1.0,
            },
            principal_piece: TailPiece {
                length_um: 46.0,
                diameter_start_um: 0.5,
                diameter_end_um: 0.5,
            },
            terminal_piece: TailPiece {
                length_um: 5.0,
                diameter_start_um: 0.5,
                diameter_end_um: 0.1,
            },
            axoneme: AxonemeParams {
                doublets: 9,
                central_singlets: 2,
                dynein_nodes: 100,
                group_three: [2, 3, 4],
                doublet_diameter_um: 0.05,
                doublet_gap_um: 0.02,
            },
            density: Densities {
                head_kg_m3: 1100.0,
                tail_kg_m3: 1100.0,
            },
        }
    }

    /// Tail pieces from the head outwards, with their names.
    pub fn tail_pieces(&self) -> [(&'static str, &TailPiece); 3] {
        [
            ("midpiece", &self.midpiece),
            ("principal_piece", &self.principal_piece),
            ("terminal_piece", &self.terminal_piece),
        ]
    }

    /// Total flagellum length, midpiece included (m).
    pub fn tail_length_m(&self) -> f64 {
        um(
            self.midpiece.length_um
                + self.principal_piece.length_um
                + self.terminal_piece.length_um,
        )
    }

    /// Flagellum radius at arclength `s_m` from the head (m); the midpiece is part of the flagellum.
    /// Beyond the ends the radius of the nearest end is returned.
    pub fn tail_radius_m(&self, s_m: f64) -> f64 {
        let mut s0 = 0.0;
        let pieces = self.tail_pieces();
        for (i, (_, p)) in pieces.iter().enumerate() {
            let l = um(p.length_um);
            if s_m <= s0 + l || i == pieces.len() - 1 {
                let u = ((s_m - s0) / l).clamp(0.0, 1.0);
                return 0.5
                    * um(p.diameter_start_um + u * (p.diameter_end_um - p.diameter_start_um));
            }
            s0 += l;
        }
        unreachable!("three tail pieces")
    }

    /// Scale every linear head dimension by `factor` (the paper's "head size %", linear convention).
    pub fn scale_head_linear(&mut self, factor: f64) {
        let h = &mut self.head;
        h.length_um *= factor;
        h.width_um *= factor;
        h.thickness_um *= factor;
        h.tip_radius_um *= factor;
        h.base_radius_um *= factor;
    }

    /// Scale the head so that its *volume* changes by `factor` (linear factor `factor^(1/3)`),
    /// the alternative reading of "head size %".
    pub fn scale_head_volume(&mut self, factor: f64) {
        self.scale_head_linear(factor.cbrt());
    }

    /// Scale midpiece, principal and terminal piece lengths alike (diameters unchanged).
    pub fn scale_tail_length(&mut self, factor: f64) {
        self.midpiece.length_um *= factor;
        self.principal_piece.length_um *= factor;
        self.terminal_piece.length_um *= factor;
    }

    /// Check every rule; the first violation is returned with the field's dotted name.
    ///
    /// Besides the geometric rules, every length lies in
    /// [[`limits::MIN_CELL_LENGTH_UM`], [`limits::MAX_CELL_LENGTH_UM`]] µm, the head's aspect
    /// ratio is at most [`limits::MAX_HEAD_ASPECT`], densities are at most
    /// [`limits::MAX_DENSITY_KG_M3`], and the counts (doublets, singlets, dynein nodes and the
    /// switch-point nodes they imply on this tail) are within [`crate::limits`]: a cell file
    /// accepted here is one every command can mesh, beat and swim.
    pub fn validate(&self) -> Result<()> {
        let h = &self.head;
        if self.name.chars().count() > limits::MAX_NAME_CHARS {
            return Err(Error::param(
                "name",
                format!(
                    "{}…",
                    self.name
                        .chars()
                        .take(40)
                        .collect::<String>()
                        .escape_debug()
                ),
                format!("longer than {} characters", limits::MAX_NAME_CHARS),
            ));
        }
        if self.name.chars().any(char::is_control) {
            return Err(Error::param(
                "name",
                format!("\"{}\"", self.name.escape_debug()),
                "may not contain control characters (newlines, tabs, escapes)",
            ));
        }
        let pos = |field: &str, v: f64| -> Result<()> {
            if !v.is_finite() || v <= 0.0 {
                Err(Error::param(field, v, "must be a positive, finite number"))
            } else if field.ends_with("_um")
                && !(limits::MIN_CELL_LENGTH_UM..=limits::MAX_CELL_LENGTH_UM).contains(&v)
            {
                Err(Error::param(
                    field,
                    v,
                    format!(
                        "a cell length must lie in [{}, {}] µm",
                        limits::MIN_CELL_LENGTH_UM,
                        limits::MAX_CELL_LENGTH_UM
                    ),
                ))
            } else if field.ends_with("_kg_m3") && v > limits::MAX_DENSITY_KG_M3 {
                Err(Error::param(
                    field,
                    v,
                    format!(
                        "a density may not exceed {} kg/m³",
                        limits::MAX_DENSITY_KG_M3
                    ),
                ))
            } else {
                Ok(())
            }
        };
        pos("head.length_um", h.length_um)?;
        pos("head.width_um", h.width_um)?;
        pos("head.thickness_um", h.thickness_um)?;
        pos("head.tip_radius_um", h.tip_radius_um)?;
        pos("head.base_radius_um", h.base_radius_um)?;
        if h.thickness_um > h.width_um {
            return Err(Error::param(
                "head.thickness_um",
                h.thickness_um,
                format!(
                    "must not exceed head.width_um = {} (z is the thin axis)",
                    h.width_um
                ),
            ));
        }
        let aspect = h.length_um.max(h.width_um) / h.thickness_um;
        if aspect > limits::MAX_HEAD_ASPECT {
            return Err(Error::param(
                "head.thickness_um",
                h.thickness_um,
                format!(
                    "the head's largest dimension is {aspect:.3e} times its thickness; at most {} is accepted",
                    limits::MAX_HEAD_ASPECT
                ),
            ));
        }
        if h.length_um > limits::MAX_HEAD_ASPECT * h.width_um {
            return Err(Error::param(
                "head.width_um",
                h.width_um,
                format!(
                    "the head is more than {} times longer than wide",
                    limits::MAX_HEAD_ASPECT
                ),
            ));
        }
        if h.width_um > 2.0 * h.length_um {
            return Err(Error::param(
                "head.width_um",
                h.width_um,
                format!("must not exceed twice head.length_um = {}", h.length_um),
            ));
        }
        for (field, r) in [
            ("head.tip_radius_um", h.tip_radius_um),
            ("head.base_radius_um", h.base_radius_um),
        ] {
            if r > 0.5 * h.width_um {
                return Err(Error::param(
                    field,
                    r,
                    format!(
                        "end radius may not exceed the head's half-width {}",
                        0.5 * h.width_um
                    ),
                ));
            }
            if r > 0.5 * h.length_um {
                return Err(Error::param(
                    field,
                    r,
                    format!(
                        "end radius may not exceed the head's half-length {}",
                        0.5 * h.length_um
                    ),
                ));
            }
        }
        for (field, a) in [
            ("head.asymmetry_y", h.asymmetry_y),
            ("head.asymmetry_z", h.asymmetry_z),
        ] {
            if !a.is_finite() || !(0.2..=1.0).contains(&a) {
                return Err(Error::param(
                    field,
                    a,
                    "must lie in [0.2, 1] (1 = symmetric)",
                ));
            }
        }
        for (field, f) in [
            ("head.nucleus_fraction", h.nucleus_fraction),
            ("head.acrosome_fraction", h.acrosome_fraction),
            ("head.membrane_fraction", h.membrane_fraction),
        ] {
            if !f.is_finite() || f <= 0.0 || f >= 1.0 {
                return Err(Error::param(
                    field,
                    f,
                    "a volume fraction must lie in (0, 1)",
                ));
            }
        }
        let sum = h.nucleus_fraction + h.acrosome_fraction + h.membrane_fraction;
        if (sum - 1.0).abs() > 1e-3 {
            return Err(Error::param(
                "head.membrane_fraction",
                h.membrane_fraction,
                format!(
                    "nucleus + acrosome + membrane fractions sum to {sum:.5}, not 1 within 0.001"
                ),
            ));
        }
        for (name, p) in self.tail_pieces() {
            pos(&format!("{name}.length_um"), p.length_um)?;
            if p.length_um < limits::MIN_TAIL_PIECE_UM {
                return Err(Error::param(
                    format!("{name}.length_um"),
                    p.length_um,
                    format!(
                        "a tail piece must be at least {} µm long",
                        limits::MIN_TAIL_PIECE_UM
                    ),
                ));
            }
            pos(&format!("{name}.diameter_start_um"), p.diameter_start_um)?;
            pos(&format!("{name}.diameter_end_um"), p.diameter_end_um)?;
            if p.diameter_end_um > p.diameter_start_um {
                return Err(Error::param(
                    format!("{name}.diameter_end_um"),
                    p.diameter_end_um,
                    format!(
                        "a tail piece may not widen distally (starts at {})",
                        p.diameter_start_um
                    ),
                ));
            }
        }
        if self.principal_piece.length_um + self.terminal_piece.length_um < self.midpiece.length_um
        {
            return Err(Error::param(
                "principal_piece.length_um",
                self.principal_piece.length_um,
                format!(
                    "the tail beyond the midpiece ({} µm) is shorter than the midpiece ({} µm)",
                    self.principal_piece.length_um + self.terminal_piece.length_um,
                    self.midpiece.length_um
                ),
            ));
        }
        if self.midpiece.diameter_start_um > h.width_um {
            return Err(Error::param(
                "midpiece.diameter_start_um",
                self.midpiece.diameter_start_um,
                format!("wider than the head ({} µm)", h.width_um),
            ));
        }
        let a = &self.axoneme;
        if a.doublets < 3 {
            return Err(Error::param(
                "axoneme.doublets",
                a.doublets,
                "at least 3 doublets are needed to bend in 3D",
            ));
        }
        limits::DOUBLETS.check_value("axoneme.doublets", a.doublets as f64)?;
        limits::CENTRAL_SINGLETS
            .check_value("axoneme.central_singlets", a.central_singlets as f64)?;
        if a.dynein_nodes < 2 {
            return Err(Error::param(
                "axoneme.dynein_nodes",
                a.dynein_nodes,
                "N must be at least 2",
            ));
        }
        limits::DYNEIN_NODES.check_value("axoneme.dynein_nodes", a.dynein_nodes as f64)?;
        let tail_um = self.midpiece.length_um
            + self.principal_piece.length_um
            + self.terminal_piece.length_um;
        if tail_um > limits::MAX_CELL_LENGTH_UM {
            return Err(Error::param(
                "principal_piece.length_um",
                self.principal_piece.length_um,
                format!(
                    "the tail is {tail_um} µm long; at most {} µm is accepted",
                    limits::MAX_CELL_LENGTH_UM
                ),
            ));
        }
        // The switch-point beat keeps the paper's motor density: N·L/55 µm nodes on this tail.
        let implied = a.dynein_nodes as f64 * um(tail_um) / REFERENCE_FLAGELLUM_LENGTH_M;
        limits::FLAGELLUM_NODES.check("axoneme.dynein_nodes", a.dynein_nodes, implied.round())?;
        let mut seen = vec![false; a.doublets + 1];
        for &d in &a.group_three {
            if d == 0 || d > a.doublets {
                return Err(Error::param(
                    "axoneme.group_three",
                    format!("{:?}", a.group_three),
                    format!("doublet numbers run from 1 to {}", a.doublets),
                ));
            }
            if seen[d] {
                return Err(Error::param(
                    "axoneme.group_three",
                    format!("{:?}", a.group_three),
                    "doublet numbers must be distinct",
                ));
            }
            seen[d] = true;
        }
        pos("axoneme.doublet_diameter_um", a.doublet_diameter_um)?;
        if !a.doublet_gap_um.is_finite() || a.doublet_gap_um < 0.0 {
            return Err(Error::param(
                "axoneme.doublet_gap_um",
                a.doublet_gap_um,
                "must be ≥ 0",
            ));
        }
        let outer = self.axoneme_outer_radius_m() * 1e6;
        if 2.0 * outer >= self.principal_piece.diameter_start_um {
            return Err(Error::param(
                "axoneme.doublet_diameter_um",
                a.doublet_diameter_um,
                format!(
                    "the axoneme (Ø {:.3} µm) does not fit in the principal piece (Ø {} µm)",
                    2.0 * outer,
                    self.principal_piece.diameter_start_um
                ),
            ));
        }
        pos("density.head_kg_m3", self.density.head_kg_m3)?;
        pos("density.tail_kg_m3", self.density.tail_kg_m3)?;
        Ok(())
    }

    /// Radius of the circle through the doublet centres (m): neighbouring doublets of diameter d
    /// separated by gap g sit on a circle with chord d + g = 2R sin(π/n).
    pub fn axoneme_doublet_ring_radius_m(&self) -> f64 {
        let a = &self.axoneme;
        um(a.doublet_diameter_um + a.doublet_gap_um)
            / (2.0 * (std::f64::consts::PI / a.doublets as f64).sin())
    }

    /// Outer radius of the axoneme (m): ring radius plus one doublet radius.
    pub fn axoneme_outer_radius_m(&self) -> f64 {
        self.axoneme_doublet_ring_radius_m() + 0.5 * um(self.axoneme.doublet_diameter_um)
    }

    /// Angle of doublet `k` (1-based) about the flagellum axis, measured from the body y axis
    /// towards z (rad): doublets sit 2π/n apart, doublet 1 at +y.
    pub fn doublet_angle(&self, k: usize) -> f64 {
        2.0 * std::f64::consts::PI * (k as f64 - 1.0) / self.axoneme.doublets as f64
    }
}
