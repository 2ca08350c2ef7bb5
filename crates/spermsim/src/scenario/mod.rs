//! One way from a config to a model: the cell, its beat, the head body and its resistance, the
//! hydrodynamics, the placement of the flagellum, the mass and how the cell is held, assembled
//! and checked in one place for `spermsim run`, the study, sweeps and every other caller.
//!
//! **Why one place.** Each caller used to assemble its own model, and the copies diverged: a
//! measured waveform shorter than the cell's tail took its radii from the cell and its head from
//! another copy of the same logic, and nothing checked that the waveform and the head were the
//! same cell. Here the rules are stated once:
//!
//! * **The beat's own centreline is the flagellum** in every method and mode. A model beat is
//!   built for the cell (its length is the tail's, its base the neck 0.05 µm behind the head's
//!   rear pole). A measured waveform brings its own length ℓ; the cell's tail pieces (midpiece,
//!   principal and terminal piece, with their diameters) are laid onto it in proportion, so the
//!   radii a(s) the hydrodynamics see are `tail_radius(s · L/ℓ)` and the tail's mass scales by
//!   ℓ/L (L the cell's tail length). A mismatch beyond [`LENGTH_WARNING_FRACTION`] is a warning;
//!   beyond the ratio range [`LENGTH_RATIO_RANGE`] it is an error naming `beat.path`.
//! * **The flagellum starts at the head.** A measured waveform's base must lie within
//!   [`BASE_TOLERANCE_M`] of the neck of the head actually simulated, and no node further than
//!   that along the flagellum may lie inside the head: the CSV is in the body frame (origin at the
//!   head centroid). Otherwise it is an error: under RFT such a flagellum would swim, under
//!   regularised Stokeslets its nodes would sit on the head's own forces.
//! * **The head body** (the cell's surface, an ellipsoid standing in for it, a custom sphere or
//!   ellipsoid, or none) defines the head's resistance for RFT, the surface for Stokeslets, the
//!   elastohydrodynamic beat's load, the clamp's tip, the mass and the outline drawn — one body
//!   for all of them. A custom body sits at the body origin with the flagellum moved to its rear
//!   pole; the ellipsoid standing in for the cell's head sits where that head is.
//! * **Counts are bounded before work** ([`limits`], against [`crate::limits`]): steps,
//!   mobility solves, nodes, the dense system.
//!
//! The library reads no files: the caller parses the config and the waveform CSV and passes a
//! [`ScenarioSpec`].

pub mod beat_config;
pub mod discretisation;
pub mod limits;
pub mod load;
pub mod sections;
pub mod simulate;

pub use load::{load_response, markdown_table, LoadResponseOptions, LoadResponseRow};
pub use simulate::{Outcome, SwimPath, BEAT_SAMPLES};

pub use beat_config::{
    build_model, build_model_with, elastohydrodynamic_default, BeatConfig, BeatContext,
    ElastohydrodynamicParams, WaveformCsvConfig,
};

pub use sections::{
    BoundaryKind, BoundarySection, CellScales, Fluid, FluidSection, HeadResistance, HeadSection,
    HydroMethod, HydroSection, PivotKind, RftLaw, RunMode, RunSection,
};

use crate::beat::{sample_period, BeatModel, MeasuredWaveform};
use crate::error::{Error, Result};
use crate::geometry::cell::{flagellum_base, head_centroid_in_profile, CellGeometry, NECK_GAP_M};
use crate::geometry::{geodesic_sphere, HeadProfile, MeshOptions, PartKind, TriMesh};
use crate::hydro::resistance::{body_meshes, head_meshes};
use crate::hydro::{
    exact_ellipsoid, head_resistance, Boundary, FastStokeslets, Hydrodynamics, Resistance, Rft,
    RftCoefficients, StokesletHydro, StokesletParams,
};
use crate::swim::bounded::{check_start, ContactBody};
use crate::swim::{Mode, Pose, RunParams, Swimmer};
use crate::units::um;
use crate::CellParams;
use glam::{DQuat, DVec3};

/// A measured flagellum whose length differs from the cell's tail by more than this fraction
/// gets a warning (the cell's tail pieces are fitted onto the measured length).
pub const LENGTH_WARNING_FRACTION: f64 = 0.02;

/// Accepted range of ℓ/L, a measured flagellum's length over the cell's tail length: outside
/// it the waveform is not of this cell.
pub const LENGTH_RATIO_RANGE: (f64, f64) = (0.5, 2.0);

/// Largest distance (m) of a measured waveform's base from the neck of the simulated head, and
/// the arclength from the base within which nodes may touch the head.
pub const BASE_TOLERANCE_M: f64 = 0.5e-6;

/// Where the beat comes from.
#[derive(Debug, Clone)]
pub enum BeatSource {
    /// A model built from its `[beat]` table for the cell.
    Config(BeatConfig),
    /// A measured waveform, parsed by the caller from its CSV (`[beat] model = "waveform_csv"`).
    Measured(Box<MeasuredWaveform>),
}

/// Everything a scenario is built from: the resolved config (the cell already read and scaled,
/// the waveform already parsed, the viscosity resolved).
#[derive(Debug, Clone)]
pub struct ScenarioSpec {
    /// The cell.
    pub cell: CellParams,
    /// The beat.
    pub beat: BeatSource,
    /// `[head]`.
    pub head: HeadSection,
    /// Viscosity (Pa·s).
    pub viscosity_pa_s: f64,
    /// `[hydro]`.
    pub hydro: HydroSection,
    /// Regularised-Stokeslet discretisation of the head (and of the flagellum with
    /// `hydro.method = "stokeslet"`).
    pub stokeslet: StokesletParams,
    /// `[run]`.
    pub run: RunSection,
    /// The walls of the fluid (SI; a run config's `[boundary]` table becomes one by
    /// [`BoundarySection::boundary`], the near-wall study's surface by its own conversion):
    /// no walls, one wall or a channel. Checked by [`Boundary::validate`].
    pub boundary: Boundary,
}

impl ScenarioSpec {
    /// The defaults of a run config for `cell`: the calibrated switch-point beat, the head's
    /// Stokeslet resistance, RFT (Gray–Hancock), saline at 25 °C, 17 s free swimming.
    pub fn for_cell(cell: CellParams) -> Self {
        ScenarioSpec {
            cell,
            beat: BeatSource::Config(BeatConfig::default()),
            head: HeadSection::default(),
            viscosity_pa_s: crate::units::SALINE_VISCOSITY_PA_S,
            hydro: HydroSection::default(),
            stokeslet: StokesletParams::default(),
            run: RunSection::default(),
            boundary: Boundary::None,
        }
    }
}

/// The head body actually simulated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HeadBody {
    /// The cell's own head surface (its centroid at the body origin).
    Surface,
    /// An ellipsoid of semi-axes `axes` (m, body x, y, z) centred at `centre` (body frame):
    /// at the origin for a custom sphere or ellipsoid, where the cell's head is for the
    /// ellipsoid standing in for it.
    Ellipsoid {
        /// Semi-axes (m).
        axes: DVec3,
        /// Centre (m, body frame).
        centre: DVec3,
    },
    /// No head: a bare filament.
    None,
}

/// A cell ready to swim, assembled by [`Scenario::build`].
pub struct Scenario {
    /// The cell.
    pub cell: CellParams,
    /// The beat driving the flagellum (its own frame; `offset` moves it into the body frame).
    pub beat: Box<dyn BeatModel>,
    /// Hydrodynamics of the whole cell.
    pub hydro: Box<dyn Hydrodynamics>,
    /// The head body simulated.
    pub head_body: HeadBody,
    /// The head's 6×6 resistance about the body origin, body axes (zero without a head).
    pub head_resistance: Resistance,
    /// Shift of the beat's centreline into the body frame (m).
    pub offset: DVec3,
    /// Front tip of the head in the body frame (m): the pivot of the clamped beat (paper §4).
    pub tip: DVec3,
    /// How the cell is held (`[run] mode`, `pivot`).
    pub mode: Mode,
    /// Duration, steps, initial orientation (`[run]`).
    pub params: RunParams,
    /// Mass of the whole cell (kg): head body plus the tail pieces fitted onto the beat.
    pub mass_kg: f64,
    /// Head outline in the body frame (m), for drawing: the x–y section through the centre.
    pub head_outline: Vec<DVec3>,
    /// Viscosity (Pa·s).
    pub viscosity_pa_s: f64,
    /// Warnings about the input (the beat's own, and the scenario's).
    pub warnings: Vec<String>,
    /// The walls of the fluid (`[boundary]`); with any, the cell swims by
    /// [`crate::swim::bounded::simulate`] rather than the period cache.
    pub boundary: Boundary,
    /// Start of the head centroid in the lab (m, `run.initial_position_um`).
    pub initial_position: DVec3,
    /// The head as the wall contact and the crossing check see it (with walls only).
    pub contact_body: Option<ContactBody>,
    /// The beat frequency the input prescribes (Hz; `None` for the elastohydrodynamic beat,
    /// whose frequency emerges): the sanity checks compare the measured one with it.
    pub configured_frequency_hz: Option<f64>,
    /// The discretisation chosen from `[hydro] tolerance` (or given) and what it rests on.
    pub discretisation: discretisation::Choice,
}

impl std::fmt::Debug for Scenario {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Scenario")
            .field("cell", &self.cell.name)
            .field("beat", &self.beat.name())
            .field("hydro", &self.hydro.name())
            .field("head_body", &self.head_body)
            .field("offset", &self.offset)
            .field("mode", &self.mode)
            .finish_non_exhaustive()
    }
}

impl Scenario {
    /// Assemble and check the scenario of `spec`. Errors name the user-facing key
    /// (`head.radius_um`, `hydro.cn_pa_s`, `beat.path`, `run.steps_per_period`, …).
    ///
    /// The discretisation follows `[hydro] tolerance` ([`discretisation`]): with
    /// `method = "stokeslet"` and no `hydro.force_points`, the head's force points are settled
    /// by one free-space beat at consecutive rungs of the ladder.
    pub fn build(spec: &ScenarioSpec) -> Result<Scenario> {
        // The discretisation from `[hydro] tolerance`; explicit keys override it.
        let choice = discretisation::choose(&spec.hydro, &spec.run, !spec.boundary.is_unbounded())?;
        if choice.head_force_points_from != discretisation::Source::Tolerance {
            return Self::build_with(spec, choice);
        }
        discretisation::settle(spec, choice, Self::build_with, |sc, force_points| {
            let free = ScenarioSpec {
                boundary: Boundary::None,
                ..spec.clone()
            };
            let nodes = sc.beat.arclengths().len();
            let (hydro, _) = hydrodynamics(
                &free,
                &sc.cell,
                sc.head_body,
                sc.head_resistance,
                sc.viscosity_pa_s,
                nodes,
                Boundary::None,
                force_points,
            )?;
            Ok(hydro)
        })
    }

    /// [`Scenario::build`] at the discretisation `choice`.
    pub(crate) fn build_with(
        spec: &ScenarioSpec,
        choice: discretisation::Choice,
    ) -> Result<Scenario> {
        let cell = &spec.cell;
        cell.validate()?;
        let mu = Fluid::named(spec.viscosity_pa_s, "fluid.viscosity_pa_s")?.viscosity_pa_s();
        // `[hydro] force_points` overrides the head discretisation's force points.
        let stokeslet = StokesletParams {
            force_points: spec
                .hydro
                .force_points
                .unwrap_or(spec.stokeslet.force_points),
            ..spec.stokeslet
        };
        stokeslet.validate().map_err(|e| match e {
            Error::InvalidParameter { field, value, why }
                if field == "points" && spec.hydro.force_points.is_some() =>
            {
                Error::InvalidParameter {
                    field: "hydro.force_points".into(),
                    value,
                    why,
                }
            }
            other => other,
        })?;
        let spec = &ScenarioSpec {
            stokeslet,
            ..spec.clone()
        };
        let head_body = head_body(cell, &spec.head)?;
        let head_resistance = match head_body {
            HeadBody::Surface => head_resistance(&cell.head, &spec.stokeslet, mu)?.resistance,
            // The exact resistance is about the ellipsoid's centre; the body origin is
            // O = centre + (−centre).
            HeadBody::Ellipsoid { axes, centre } => exact_ellipsoid(axes, mu)?.about(-centre),
            HeadBody::None => Resistance::ZERO,
        };
        let base = flagellum_base(cell)?;
        let neck = neck_point(cell, head_body)?;
        let tail_length = cell.tail_length_m();

        // The beat, and where its centreline sits in the body frame.
        let mut warnings = Vec::new();
        // The frequency the input prescribes, for the sanity check of the measured beat.
        let configured_frequency_hz = match &spec.beat {
            BeatSource::Config(c) => c.configured_frequency_hz(),
            BeatSource::Measured(w) => w.period().map(|p| 1.0 / p),
        };
        let (beat, offset): (Box<dyn BeatModel>, DVec3) =
            match &spec.beat {
                BeatSource::Config(BeatConfig::WaveformCsv(_)) => return Err(Error::Unsupported(
                    "a waveform_csv beat is passed as BeatSource::Measured (parsed from its file)"
                        .into(),
                )),
                BeatSource::Config(c) => {
                    // A model beat starts at the cell's neck (`base`); move it to the simulated
                    // head's neck. The elastohydrodynamic beat feels this head's resistance about
                    // the point its own frame calls the origin.
                    let offset = neck.unwrap_or(DVec3::ZERO) - base;
                    let ctx = BeatContext {
                        viscosity_pa_s: mu,
                        head_resistance: Some(head_resistance.about(offset)),
                    };
                    (build_model_with(cell, c, &ctx)?, offset)
                }
                BeatSource::Measured(w) => {
                    let w: Box<dyn BeatModel> = w.clone();
                    if let Some(period) = w.period() {
                        let f = 1.0 / period;
                        if f > crate::limits::MAX_BEAT_FREQUENCY_HZ {
                            return Err(Error::param(
                                "beat.period_s",
                                period,
                                format!(
                                    "a beat of {f:.4e} Hz; at most {} Hz",
                                    crate::limits::MAX_BEAT_FREQUENCY_HZ
                                ),
                            ));
                        }
                    }
                    check_measured(w.as_ref(), neck, tail_length, &mut warnings)?;
                    (w, DVec3::ZERO)
                }
            };
        if let HeadBody::None = head_body {
            if spec.hydro.method == HydroMethod::Stokeslet {
                return Err(Error::param(
                    "head.resistance",
                    "none",
                    "method = \"stokeslet\" needs a head surface (stokeslet, exact or sphere)",
                ));
            }
        }
        check_outside_head(beat.as_ref(), offset, cell, head_body)?;

        let boundary = spec.boundary;
        boundary.validate()?;
        let initial_position = spec.run.initial_position_m()?;
        if !boundary.is_unbounded() {
            if spec.hydro.method != HydroMethod::Stokeslet {
                return Err(Error::param(
                    "boundary.kind",
                    boundary.kind(),
                    "walls need hydro.method = \"stokeslet\": resistive-force theory has no \
                     wall correction (docs/boundaries.md)",
                ));
            }
            if spec.run.mode != RunMode::Free {
                return Err(Error::param(
                    "run.mode",
                    "clamped",
                    "near walls the cell swims free (mode = \"free\"): the bounded driver \
                     integrates the free swimmer",
                ));
            }
            if beat.period().is_none() {
                return Err(Error::param(
                    "beat",
                    beat.name(),
                    "near walls the beat must be periodic (the driver's step scale is its period)",
                ));
            }
        }
        let nodes = beat.arclengths().len();
        let (hydro, contact_body) = hydrodynamics(
            spec,
            cell,
            head_body,
            head_resistance,
            mu,
            nodes,
            boundary,
            choice.head_force_points,
        )?;
        let centroid = head_centroid_in_profile(cell)?;
        let tip = match head_body {
            HeadBody::Surface => DVec3::new(0.5 * um(cell.head.length_um), 0.0, 0.0) - centroid,
            HeadBody::Ellipsoid { axes, centre } => centre + DVec3::new(axes.x, 0.0, 0.0),
            HeadBody::None => DVec3::ZERO,
        };
        let mode = match (spec.run.mode, spec.run.pivot) {
            (RunMode::Free, _) => Mode::Free,
            (RunMode::Clamped, PivotKind::Tip) => Mode::Clamped { pivot: tip },
            (RunMode::Clamped, PivotKind::Centroid) => Mode::Clamped { pivot: DVec3::ZERO },
            (RunMode::Clamped, PivotKind::Fixed) => Mode::Fixed,
        };
        let [qw, qx, qy, qz] = spec.run.initial_orientation;
        let params = RunParams {
            duration_s: spec.run.duration_s,
            steps_per_period: choice.steps_per_period,
            initial_orientation: DQuat::from_xyzw(qx, qy, qz, qw),
        };
        params.validate()?;
        if let Some(body) = &contact_body {
            check_walls_at_start(
                cell,
                beat.as_ref(),
                hydro.as_ref(),
                offset,
                body,
                &Pose {
                    position: initial_position,
                    orientation: params.initial_orientation.normalize(),
                },
                boundary,
            )?;
        }
        limits::check_run(
            &params,
            beat.period(),
            spec.hydro.method,
            beat.arclengths().len(),
        )?;
        if !boundary.is_unbounded() {
            limits::check_bounded(params.duration_s, beat.period().unwrap_or(f64::NAN))?;
        }

        let (head_mass, tail_mass) = masses(cell, head_body)?;
        let mass_kg = head_mass + tail_mass * beat.length() / tail_length;
        let head_outline = outline(cell, head_body, centroid);
        warnings.splice(0..0, beat.warnings().iter().cloned());
        Ok(Scenario {
            cell: cell.clone(),
            beat,
            hydro,
            head_body,
            head_resistance,
            offset,
            tip,
            mode,
            params,
            mass_kg,
            head_outline,
            viscosity_pa_s: mu,
            warnings,
            boundary,
            initial_position,
            contact_body,
            configured_frequency_hz,
            discretisation: choice,
        })
    }

    /// Flagellum radius (m) at arclength `s` of a beat of length `length`: the cell's tail
    /// profile laid onto the beat in proportion.
    pub fn radius_at(&self, s: f64, length: f64) -> f64 {
        let scale = if length > 0.0 {
            self.cell.tail_length_m() / length
        } else {
            1.0
        };
        self.cell.tail_radius_m(s * scale)
    }

    /// A swimmer of this scenario's body and fluid held as `mode` (`self.mode` is what `[run]`
    /// asked for).
    pub fn swimmer(&self, mode: Mode) -> Result<Swimmer<'_>> {
        self.swimmer_with(self.beat.as_ref(), mode)
    }

    /// A swimmer of this scenario's body and fluid driven by another beat of the same cell
    /// (e.g. a perturbed waveform of a population cell), held as `mode`.
    pub fn swimmer_with<'a>(&'a self, beat: &'a dyn BeatModel, mode: Mode) -> Result<Swimmer<'a>> {
        let length = beat.length();
        Swimmer::new(
            beat,
            self.hydro.as_ref(),
            |s| self.radius_at(s, length),
            self.offset,
            mode,
        )
    }

    /// The beat of `config` for this cell in a fluid of viscosity `viscosity_pa_s` against this
    /// scenario's head, placed like the scenario's own beat (a waveform CSV needs file input and
    /// is refused).
    pub fn beat_with(
        &self,
        config: &BeatConfig,
        viscosity_pa_s: f64,
    ) -> Result<Box<dyn BeatModel>> {
        let r = self.head_resistance.about(self.offset);
        build_model_with(
            &self.cell,
            config,
            &BeatContext {
                viscosity_pa_s,
                head_resistance: Some(Resistance {
                    matrix: r
                        .matrix
                        .map(|row| row.map(|x| x * viscosity_pa_s / self.viscosity_pa_s)),
                }),
            },
        )
    }
}

/// The head body `[head]` asks for (the one rule [`Scenario::build`] uses; its errors name
/// `head.radius_um`, `head.semi_axes_um` or `head.resistance`).
pub fn head_body(cell: &CellParams, head: &HeadSection) -> Result<HeadBody> {
    if head.radius_um.is_some() && head.resistance != HeadResistance::Sphere {
        return Err(Error::param(
            "head.radius_um",
            head.radius_um.unwrap_or_default(),
            "only for resistance = \"sphere\"",
        ));
    }
    if head.semi_axes_um.is_some() && head.resistance != HeadResistance::Exact {
        return Err(Error::param(
            "head.semi_axes_um",
            format!("{:?}", head.semi_axes_um.unwrap_or_default()),
            "only for resistance = \"exact\"",
        ));
    }
    let limit = crate::limits::MAX_HEAD_SIZE_UM;
    Ok(match head.resistance {
        HeadResistance::Stokeslet => HeadBody::Surface,
        HeadResistance::None => HeadBody::None,
        HeadResistance::Sphere => {
            let r = head.radius_um.ok_or_else(|| {
                Error::param(
                    "head.resistance",
                    "sphere",
                    "needs `head.radius_um` (the sphere's radius, µm)",
                )
            })?;
            if !(r.is_finite() && r > 0.0 && r <= limit) {
                return Err(Error::param(
                    "head.radius_um",
                    r,
                    format!("must be a positive radius (µm), at most {limit}"),
                ));
            }
            HeadBody::Ellipsoid {
                axes: DVec3::splat(um(r)),
                centre: DVec3::ZERO,
            }
        }
        HeadResistance::Exact => match head.semi_axes_um {
            Some(a) => {
                for (i, v) in a.iter().enumerate() {
                    if !(v.is_finite() && *v > 0.0 && *v <= limit) {
                        return Err(Error::param(
                            "head.semi_axes_um",
                            format!("{a:?}"),
                            format!(
                                "semi-axis {} = {v} must be positive (µm), at most {limit}",
                                i + 1
                            ),
                        ));
                    }
                }
                let (lo, hi) = a
                    .iter()
                    .fold((f64::MAX, 0.0_f64), |(l, h), v| (l.min(*v), h.max(*v)));
                if hi / lo > crate::limits::MAX_HEAD_ASPECT {
                    return Err(Error::param(
                        "head.semi_axes_um",
                        format!("{a:?}"),
                        format!(
                            "aspect ratio {:.3e} is beyond {} (the exact resistance loses its \
                             digits; a needle or a disc is not a sperm head)",
                            hi / lo,
                            crate::limits::MAX_HEAD_ASPECT
                        ),
                    ));
                }
                HeadBody::Ellipsoid {
                    axes: DVec3::new(um(a[0]), um(a[1]), um(a[2])),
                    centre: DVec3::ZERO,
                }
            }
            None => HeadBody::Ellipsoid {
                axes: DVec3::new(
                    0.5 * um(cell.head.length_um),
                    0.5 * um(cell.head.width_um),
                    0.5 * um(cell.head.thickness_um),
                ),
                // The profile's geometric centre, seen from the head centroid.
                centre: -head_centroid_in_profile(cell)?,
            },
        },
    })
}

/// Where the flagellum leaves the simulated head (body frame, m): the neck 0.05 µm behind its
/// rear pole. `None` without a head.
fn neck_point(cell: &CellParams, head: HeadBody) -> Result<Option<DVec3>> {
    Ok(match head {
        HeadBody::Surface => Some(flagellum_base(cell)?),
        HeadBody::Ellipsoid { axes, centre } => {
            Some(centre - DVec3::new(axes.x + NECK_GAP_M, 0.0, 0.0))
        }
        HeadBody::None => None,
    })
}

/// A measured waveform: its base at the neck, its length within range of the cell's tail.
fn check_measured(
    w: &dyn BeatModel,
    neck: Option<DVec3>,
    tail_length: f64,
    warnings: &mut Vec<String>,
) -> Result<()> {
    let len = w.length();
    let ratio = len / tail_length;
    if !(ratio.is_finite() && ratio >= LENGTH_RATIO_RANGE.0 && ratio <= LENGTH_RATIO_RANGE.1) {
        return Err(Error::param(
            "beat.path",
            format!("a {:.2} µm flagellum", len * 1e6),
            format!(
                "the cell's tail is {:.2} µm; a measured flagellum of {:.2}–{:.2}× the tail is \
                 accepted (give the cell the waveform was measured on)",
                tail_length * 1e6,
                LENGTH_RATIO_RANGE.0,
                LENGTH_RATIO_RANGE.1
            ),
        ));
    }
    if (ratio - 1.0).abs() > LENGTH_WARNING_FRACTION {
        warnings.push(format!(
            "the measured flagellum is {:.2} µm and the cell's tail {:.2} µm: the waveform \
             defines the flagellum, and the cell's midpiece, principal and terminal piece are \
             fitted onto it in proportion (their lengths and mass × {:.3})",
            len * 1e6,
            tail_length * 1e6,
            ratio
        ));
    }
    let Some(neck) = neck else { return Ok(()) };
    let mut st = w.new_state();
    w.evaluate(0.0, &mut st);
    let b = st.r[0];
    if (b - neck).length() > BASE_TOLERANCE_M {
        return Err(Error::param(
            "beat.path",
            format!(
                "a base at ({:.3}, {:.3}, {:.3}) µm",
                b.x * 1e6,
                b.y * 1e6,
                b.z * 1e6
            ),
            format!(
                "the flagellum must leave the head at its neck ({:.3}, {:.3}, {:.3}) µm, within \
                 {} µm: the waveform is in the body frame, origin at the head centroid, x \
                 towards the head's tip",
                neck.x * 1e6,
                neck.y * 1e6,
                neck.z * 1e6,
                BASE_TOLERANCE_M * 1e6
            ),
        ));
    }
    Ok(())
}

/// Phases of one period at which the flagellum is checked against the head.
const CONTACT_PHASES: usize = 16;

/// No node beyond [`BASE_TOLERANCE_M`] of arclength lies inside the head body at any of
/// [`CONTACT_PHASES`] phases of the period.
fn check_outside_head(
    beat: &dyn BeatModel,
    offset: DVec3,
    cell: &CellParams,
    head: HeadBody,
) -> Result<()> {
    let inside: Box<dyn Fn(DVec3) -> bool> = match head {
        HeadBody::None => return Ok(()),
        HeadBody::Ellipsoid { axes, centre } => Box::new(move |x: DVec3| {
            let u = (x - centre) / axes;
            u.length_squared() < 1.0
        }),
        HeadBody::Surface => {
            let profile = HeadProfile::new(&cell.head)?;
            let c = profile.centroid();
            let mut mesh: TriMesh = geodesic_sphere(8);
            mesh.map_vertices(|u| profile.map_direction(u) - c);
            // Most nodes are far from the head: the bounding sphere spares them the winding
            // number (one atan2 per triangle).
            let reach = mesh.vertices.iter().map(|v| v.length()).fold(0.0, f64::max);
            Box::new(move |x: DVec3| x.length() <= reach && mesh.winding_number(x) > 0.5)
        }
    };
    let phases = if beat.period().is_some() {
        CONTACT_PHASES
    } else {
        1
    };
    let samples = sample_period(beat, phases).ok();
    let s = beat.arclengths();
    let mut st = beat.new_state();
    for k in 0..phases {
        let t = samples.as_ref().map_or(0.0, |p| p.t[k]);
        beat.evaluate(t, &mut st);
        for (i, r) in st.r.iter().enumerate() {
            if s[i] > BASE_TOLERANCE_M && inside(*r + offset) {
                let x = (*r + offset) * 1e6;
                return Err(Error::param(
                    "beat",
                    format!("node {i} (s = {:.2} µm) at t = {t:.4e} s", s[i] * 1e6),
                    format!(
                        "lies inside the head at ({:.2}, {:.2}, {:.2}) µm: the flagellum must \
                         stay outside the head it is attached to",
                        x.x, x.y, x.z
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The hydrodynamics of `[hydro]` for this head body (the nonlocal cell at `force_points`).
#[allow(clippy::too_many_arguments)]
fn hydrodynamics(
    spec: &ScenarioSpec,
    cell: &CellParams,
    head: HeadBody,
    head_resistance: Resistance,
    mu: f64,
    nodes: usize,
    boundary: Boundary,
    force_points: usize,
) -> Result<(Box<dyn Hydrodynamics>, Option<ContactBody>)> {
    let h = &spec.hydro;
    if h.rft != RftLaw::Custom && (h.cn_pa_s.is_some() || h.ct_pa_s.is_some()) {
        let key = if h.cn_pa_s.is_some() {
            "hydro.cn_pa_s"
        } else {
            "hydro.ct_pa_s"
        };
        return Err(Error::param(
            key,
            h.cn_pa_s.or(h.ct_pa_s).unwrap_or_default(),
            "cn_pa_s / ct_pa_s only apply with rft = \"custom\"",
        ));
    }
    let wavelength = match h.wavelength_um {
        Some(w) => {
            if !(w.is_finite() && w > 0.0 && w <= crate::limits::MAX_CELL_LENGTH_UM) {
                return Err(Error::param(
                    "hydro.wavelength_um",
                    w,
                    format!(
                        "must be a positive wavelength (µm), at most {}",
                        crate::limits::MAX_CELL_LENGTH_UM
                    ),
                ));
            }
            um(w)
        }
        None => um(crate::hydro::rft::DEFAULT_WAVELENGTH_UM),
    };
    Ok(match h.method {
        HydroMethod::Rft => {
            let coefficients = match h.rft {
                RftLaw::GrayHancock => RftCoefficients::GrayHancock {
                    wavelength_m: wavelength,
                },
                RftLaw::Lighthill => RftCoefficients::Lighthill {
                    wavelength_m: wavelength,
                },
                RftLaw::Custom => {
                    let need = |v: Option<f64>, k: &str| {
                        v.ok_or_else(|| {
                            Error::param("hydro.rft", "custom", format!("needs `hydro.{k}` (Pa·s)"))
                        })
                    };
                    RftCoefficients::Custom {
                        normal_pa_s: need(h.cn_pa_s, "cn_pa_s")?,
                        tangential_pa_s: need(h.ct_pa_s, "ct_pa_s")?,
                    }
                }
            };
            let rft: Box<dyn Hydrodynamics> = Box::new(
                Rft::new(coefficients, mu, head_resistance).map_err(|e| match e {
                    Error::InvalidParameter { field, value, why } => Error::InvalidParameter {
                        field: format!(
                            "hydro.{}",
                            field
                                .replace("normal_pa_s", "cn_pa_s")
                                .replace("tangential_pa_s", "ct_pa_s")
                                .replace("wavelength_m", "wavelength_um")
                        ),
                        value,
                        why,
                    },
                    other => other,
                })?,
            );
            (rft, None)
        }
        HydroMethod::Stokeslet => {
            // The nonlocal cell at the force points of the discretisation's choice.
            let sp = &StokesletParams {
                force_points,
                ..spec.stokeslet
            };
            let (coarse, fine, eps) = match head {
                HeadBody::Surface => head_meshes(&cell.head, sp)?,
                HeadBody::Ellipsoid { axes, centre } => {
                    let (mut c, mut f, e) = body_meshes(|u| u * axes, sp)?;
                    c.map_vertices(|v| v + centre);
                    f.map_vertices(|v| v + centre);
                    (c, f, e)
                }
                HeadBody::None => unreachable!("refused above"),
            };
            limits::check_stokeslet_points(coarse.vertices.len(), nodes)?;
            let cell = StokesletHydro::new(&coarse, &fine, eps, *sp, mu)?;
            // The fast solver (head–head block once, far clusters collapsed) in free space, above
            // a wall or in a channel.
            let body = match boundary {
                Boundary::None => None,
                _ => Some(ContactBody::of(&cell)?),
            };
            (Box::new(FastStokeslets::new(cell, boundary)?), body)
        }
    })
}

/// A cell near walls must start inside the fluid with every surface point off the walls. The
/// error names `run.initial_position_um`, or `boundary.depth_um` when the cell is taller at the
/// start than the channel is deep.
fn check_walls_at_start(
    cell: &CellParams,
    beat: &dyn BeatModel,
    hydro: &dyn Hydrodynamics,
    offset: DVec3,
    body: &ContactBody,
    start: &Pose,
    boundary: Boundary,
) -> Result<()> {
    let length = beat.length();
    let tail = cell.tail_length_m();
    let radius = |s: f64| cell.tail_radius_m(s * tail / length.max(f64::MIN_POSITIVE));
    let sw = Swimmer::new(beat, hydro, radius, offset, Mode::Free)?;
    check_start(&sw, body, start, "run.initial_position_um").map_err(|e| {
        let Boundary::Channel { depth_m, .. } = boundary else {
            return e;
        };
        let mut st = beat.new_state();
        let nodes = sw.centreline(0.0, &mut st);
        let r = sw.node_radii();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in &body.surface {
            let z = start.apply(*p).z;
            (lo, hi) = (lo.min(z), hi.max(z));
        }
        for (x, r) in nodes.iter().zip(r) {
            let z = start.apply(*x).z;
            (lo, hi) = (lo.min(z - r), hi.max(z + r));
        }
        if hi - lo >= depth_m {
            Error::param(
                "boundary.depth_um",
                depth_m * 1e6,
                format!(
                    "the cell spans {:.2} µm vertically at the start: a channel that shallow \
                     cannot hold it (or turn it with run.initial_orientation)",
                    (hi - lo) * 1e6
                ),
            )
        } else {
            e
        }
    })
}

/// Masses (kg) of the cell's head and of its tail pieces (midpiece, principal, terminal), from
/// their meshes at their densities, and of the head body simulated in its place.
fn masses(cell: &CellParams, head: HeadBody) -> Result<(f64, f64)> {
    let geom = CellGeometry::build(cell, None, &MeshOptions::default())?;
    let mass = |keep: &dyn Fn(PartKind) -> bool| -> f64 {
        geom.parts
            .iter()
            .filter(|p| keep(p.kind))
            .map(|p| p.mesh.mass_properties(p.density).mass)
            .sum()
    };
    let tail = mass(&|k| {
        matches!(
            k,
            PartKind::Midpiece | PartKind::PrincipalPiece | PartKind::TerminalPiece
        )
    });
    let head_mass = match head {
        HeadBody::Surface => mass(&|k| k == PartKind::Head),
        HeadBody::Ellipsoid { axes, .. } => {
            4.0 / 3.0 * std::f64::consts::PI * axes.x * axes.y * axes.z * cell.density.head_kg_m3
        }
        HeadBody::None => 0.0,
    };
    Ok((head_mass, tail))
}

/// The x–y outline of the head body through its centre (m, body frame).
fn outline(cell: &CellParams, head: HeadBody, centroid: DVec3) -> Vec<DVec3> {
    let (a, b, c) = match head {
        HeadBody::Surface => (
            0.5 * um(cell.head.length_um),
            0.5 * um(cell.head.width_um),
            -centroid,
        ),
        HeadBody::Ellipsoid { axes, centre } => (axes.x, axes.y, centre),
        HeadBody::None => return Vec::new(),
    };
    (0..=48)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / 48.0;
            c + DVec3::new(a * t.cos(), b * t.sin(), 0.0)
        })
        .collect()
}
