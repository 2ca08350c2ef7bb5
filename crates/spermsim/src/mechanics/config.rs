//! The `[beat] model = "elastohydrodynamic"` table: the beat emerges from the active elastic
//! rod (this module) instead of being prescribed.
//!
//! ```toml
//! [beat]
//! model = "elastohydrodynamic"
//! control = "curvature"          # | "prescribed"
//! # curvature control (defaults: the calibrations of docs/mechanics.md)
//! feedback = "sliding"           # | "local"
//! sliding_force_pn = 8.0         # f₀, sliding moment per length of one group (sliding only)
//! # active_moment_pn_um = 200.0  # m₀, moment of one fully active group (local only)
//! threshold_per_um = 0.025       # κ_c, switching curvature (local: 0.06)
//! time_constant_ms = 3.5         # τ_a, motor switching time (local: 1.5)
//! steepness = 8.0                # β of the smoothed relay
//! # prescribed travelling switch (control = "prescribed"; m₀ default 150 pN µm)
//! # frequency_hz = 15.0
//! # wavelength_um = 55.0
//! segments = 100                 # N
//! settle_s = 0.5                 # run this long before measuring the period
//! samples_per_period = 64        # snapshots of the emergent period
//! # rod = "3d" (default "planar"; needs control = "prescribed"): the bending plane
//! # plane_angle_rad = 0.0         # θ₀
//! # plane_twist_rad_per_um = 0.0  # q, twist of the bending plane along s
//! # plane_rotation_hz = 0.0       # f_r, roll of the bending plane in time
//! ```
//!
//! `rod = "3d"` runs the 3D rod ([`super::rod3d`]) instead and exposes
//! [`super::EmergentBeat3d`] (docs: [`super::emergent3d`]); `rod = "planar"` is the planar rod,
//! bit for bit as before the key existed.
//!
//! Why a separate build step: the rod is run free swimming, head attached (so the head's load
//! shapes the beat), to its limit cycle; one period of its head-frame shape then becomes an
//! ordinary periodic [`crate::beat::BeatModel`] ([`super::EmergentBeat`]).

use super::emergent3d::{common_periods, limit_cycle_3d, EmergentBeat3d, MAX_COMMON_PERIODS};
use super::rod3d::{Base3d, BendingPlane, HeadDrag3d, Rod3dConfig};
use super::{
    limit_cycle, CycleOptions, Dynein, EmergentBeat, HeadDrag, RodConfig,
    DEFAULT_LOCAL_CURVATURE_CONTROL, DEFAULT_SLIDING_CONTROL, DEFAULT_TRAVELLING,
};
use crate::beat::{flagellum_base, BeatModel};
use crate::error::{Error, Result};
use crate::hydro::Resistance;
use crate::CellParams;
use serde::{Deserialize, Serialize};

/// How the dynein motors are controlled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Control {
    /// A prescribed travelling switch (frequency and wavelength imposed).
    Prescribed,
    /// Curvature-controlled switching: frequency and wave self-organise.
    #[default]
    Curvature,
}

/// Which rod runs the beat.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum RodKind {
    /// The planar rod ([`super::Simulation`]): the beat stays in the head's x–y plane.
    #[default]
    #[serde(rename = "planar")]
    Planar,
    /// The 3D rod ([`super::rod3d::Simulation3d`]) with a [`BendingPlane`]; prescribed
    /// control only.
    #[serde(rename = "3d")]
    ThreeD,
}

impl RodKind {
    fn is_planar(&self) -> bool {
        *self == RodKind::Planar
    }
}

/// What the curvature-controlled motors produce (curvature control only).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Feedback {
    /// A sliding force per unit length whose distal integral is the active moment
    /// ([`Dynein::SlidingControl`], Brokaw 1971): the wave travels base → tip.
    #[default]
    Sliding,
    /// A local active moment ([`Dynein::CurvatureControl`]): the first calibration, whose wave
    /// travels tip → base.
    Local,
}

/// `feedback = "…"`, its errors naming the key (the `[beat]` table is internally tagged, so
/// serde's own message would not say which key held the unknown value).
fn feedback_key<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> std::result::Result<Option<Feedback>, D::Error> {
    let s = String::deserialize(d)?;
    match s.as_str() {
        "sliding" => Ok(Some(Feedback::Sliding)),
        "local" => Ok(Some(Feedback::Local)),
        other => Err(serde::de::Error::custom(format!(
            "beat.feedback: unknown value \"{other}\", expected \"sliding\" or \"local\""
        ))),
    }
}

/// Parameters of the elastohydrodynamic beat (TOML keys; µm-based units as the other beats).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ElastohydrodynamicParams {
    /// Dynein control mode.
    pub control: Control,
    /// Curvature control only: sliding-force (default) or local-moment feedback.
    #[serde(deserialize_with = "feedback_key")]
    pub feedback: Option<Feedback>,
    /// m₀, moment of one fully active group (pN µm = 1e-18 N m), local curvature control or
    /// prescribed; default 200 (local) or 150 (prescribed).
    pub active_moment_pn_um: Option<f64>,
    /// f₀, sliding moment per unit length of one fully active group (pN µm/µm = pN = 1e-12 N),
    /// sliding-force curvature control only; default 8.
    pub sliding_force_pn: Option<f64>,
    /// κ_c (1/µm), curvature control only; default 0.025 (sliding) or 0.06 (local).
    pub threshold_per_um: Option<f64>,
    /// τ_a (ms), curvature control only; default 3.5 (sliding) or 1.5 (local).
    pub time_constant_ms: Option<f64>,
    /// β, the sigmoid steepness; default 8 (curvature) or 3 (prescribed).
    pub steepness: Option<f64>,
    /// Frequency of the travelling switch (Hz), prescribed only; default 15.
    pub frequency_hz: Option<f64>,
    /// Wavelength of the travelling switch (µm), prescribed only; default 55.
    pub wavelength_um: Option<f64>,
    /// Number of rod segments N (the beat has N + 1 nodes).
    pub segments: usize,
    /// Time run before the period is measured (s).
    pub settle_s: f64,
    /// Snapshots of the emergent period (per dynein period for `rod = "3d"`).
    pub samples_per_period: usize,
    /// Which rod: `"planar"` (default) or `"3d"`.
    #[serde(skip_serializing_if = "RodKind::is_planar")]
    pub rod: RodKind,
    /// θ₀, angle of the bending plane at the base from the head's x–y plane (rad), `rod = "3d"`
    /// only; default 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plane_angle_rad: Option<f64>,
    /// q, twist of the bending plane along the flagellum (rad/µm), `rod = "3d"` only; default 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plane_twist_rad_per_um: Option<f64>,
    /// f_r, rotation rate of the bending plane relative to the head (Hz), `rod = "3d"` only;
    /// default 0. n·f_r/frequency_hz must be an integer for some n ≤ 8 (the shape then repeats
    /// after n beat periods).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plane_rotation_hz: Option<f64>,
}

impl Default for ElastohydrodynamicParams {
    fn default() -> Self {
        ElastohydrodynamicParams {
            control: Control::Curvature,
            feedback: None,
            active_moment_pn_um: None,
            sliding_force_pn: None,
            threshold_per_um: None,
            time_constant_ms: None,
            steepness: None,
            frequency_hz: None,
            wavelength_um: None,
            segments: 100,
            settle_s: 0.5,
            samples_per_period: 64,
            rod: RodKind::Planar,
            plane_angle_rad: None,
            plane_twist_rad_per_um: None,
            plane_rotation_hz: None,
        }
    }
}

/// What the caller knows about the fluid and the head.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeatContext {
    /// Viscosity of the fluid (Pa·s).
    pub viscosity_pa_s: f64,
    /// The head's 6×6 resistance about its centroid, body frame, **in this fluid**; `None`:
    /// computed from the head surface ([`HeadDrag::from_head_surface`]).
    pub head_resistance: Option<Resistance>,
}

impl Default for BeatContext {
    fn default() -> Self {
        BeatContext {
            viscosity_pa_s: crate::units::SALINE_VISCOSITY_PA_S,
            head_resistance: None,
        }
    }
}

fn check(field: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(Error::param(
            format!("beat.{field}"),
            v,
            "must be a positive, finite number",
        ))
    }
}

/// A given value (checked, times `to_si`) or the SI default itself (no unit round trip).
fn given(field: &str, v: Option<f64>, to_si: f64, default: f64) -> Result<f64> {
    match v {
        Some(v) => Ok(check(field, v)? * to_si),
        None => Ok(default),
    }
}

/// A key that belongs to another mode: `beat.{field}` given while `{key}` is not `{mode}` is
/// an error naming the key and the mode it is for.
fn only_for(field: &str, given: bool, key: &str, mode: &str) -> Result<()> {
    if given {
        Err(Error::param(
            format!("beat.{field}"),
            "given",
            format!("only for {key} = \"{mode}\""),
        ))
    } else {
        Ok(())
    }
}

impl ElastohydrodynamicParams {
    /// The dynein of these parameters (SI), validated; keys of the other control mode are
    /// errors naming the key.
    pub fn dynein(&self) -> Result<Dynein> {
        self.check_rod_keys()?;
        let only = |field: &str, given: bool, mode: &str| only_for(field, given, "control", mode);
        match self.control {
            Control::Curvature => {
                only("frequency_hz", self.frequency_hz.is_some(), "prescribed")?;
                only("wavelength_um", self.wavelength_um.is_some(), "prescribed")?;
                let feedback = self.feedback.unwrap_or_default();
                let only_feedback =
                    |field: &str, given: bool, mode: &str| only_for(field, given, "feedback", mode);
                let (m0, kc, tau, beta) = match feedback {
                    Feedback::Sliding => {
                        let Dynein::SlidingControl {
                            moment_per_length_n,
                            threshold_per_m,
                            time_constant_s,
                            steepness,
                        } = DEFAULT_SLIDING_CONTROL
                        else {
                            unreachable!("the sliding default is sliding-force control")
                        };
                        only_feedback(
                            "active_moment_pn_um",
                            self.active_moment_pn_um.is_some(),
                            "local",
                        )?;
                        (
                            given(
                                "sliding_force_pn",
                                self.sliding_force_pn,
                                1e-12,
                                moment_per_length_n,
                            )?,
                            threshold_per_m,
                            time_constant_s,
                            steepness,
                        )
                    }
                    Feedback::Local => {
                        only_feedback(
                            "sliding_force_pn",
                            self.sliding_force_pn.is_some(),
                            "sliding",
                        )?;
                        let Dynein::CurvatureControl {
                            moment_n_m,
                            threshold_per_m,
                            time_constant_s,
                            steepness,
                        } = DEFAULT_LOCAL_CURVATURE_CONTROL
                        else {
                            unreachable!("the local default is local curvature control")
                        };
                        (
                            given(
                                "active_moment_pn_um",
                                self.active_moment_pn_um,
                                1e-18,
                                moment_n_m,
                            )?,
                            threshold_per_m,
                            time_constant_s,
                            steepness,
                        )
                    }
                };
                let threshold_per_m = given("threshold_per_um", self.threshold_per_um, 1e6, kc)?;
                let time_constant_s = given("time_constant_ms", self.time_constant_ms, 1e-3, tau)?;
                let steepness = given("steepness", self.steepness, 1.0, beta)?;
                Ok(match feedback {
                    Feedback::Sliding => Dynein::SlidingControl {
                        moment_per_length_n: m0,
                        threshold_per_m,
                        time_constant_s,
                        steepness,
                    },
                    Feedback::Local => Dynein::CurvatureControl {
                        moment_n_m: m0,
                        threshold_per_m,
                        time_constant_s,
                        steepness,
                    },
                })
            }
            Control::Prescribed => {
                only("feedback", self.feedback.is_some(), "curvature")?;
                only(
                    "sliding_force_pn",
                    self.sliding_force_pn.is_some(),
                    "curvature",
                )?;
                only(
                    "threshold_per_um",
                    self.threshold_per_um.is_some(),
                    "curvature",
                )?;
                only(
                    "time_constant_ms",
                    self.time_constant_ms.is_some(),
                    "curvature",
                )?;
                let Dynein::Travelling {
                    moment_n_m,
                    wavelength_m,
                    frequency_hz,
                    steepness,
                } = DEFAULT_TRAVELLING
                else {
                    unreachable!("the default is a travelling switch")
                };
                Ok(Dynein::Travelling {
                    moment_n_m: check(
                        "active_moment_pn_um",
                        self.active_moment_pn_um.unwrap_or(moment_n_m * 1e18),
                    )? * 1e-18,
                    wavelength_m: check(
                        "wavelength_um",
                        self.wavelength_um.unwrap_or(wavelength_m * 1e6),
                    )? * 1e-6,
                    frequency_hz: check("frequency_hz", self.frequency_hz.unwrap_or(frequency_hz))?,
                    steepness: check("steepness", self.steepness.unwrap_or(steepness))?,
                })
            }
        }
    }

    /// Settling and sampling options, validated.
    pub fn cycle_options(&self) -> Result<CycleOptions> {
        if self.samples_per_period < 8 {
            return Err(Error::param(
                "beat.samples_per_period",
                self.samples_per_period,
                "at least 8 snapshots",
            ));
        }
        crate::limits::SNAPSHOTS_PER_PERIOD
            .check_value("beat.samples_per_period", self.samples_per_period as f64)?;
        if self.settle_s > crate::limits::MAX_SETTLE_S {
            return Err(Error::param(
                "beat.settle_s",
                self.settle_s,
                format!(
                    "would integrate the rod for {} s before the period is measured; the limit \
                     is {} s (a limit cycle settles in well under 1 s)",
                    self.settle_s,
                    crate::limits::MAX_SETTLE_S
                ),
            ));
        }
        if let Some(f) = self.frequency_hz {
            if f > crate::limits::MAX_BEAT_FREQUENCY_HZ {
                return Err(Error::param(
                    "beat.frequency_hz",
                    f,
                    format!(
                        "the stepper's work grows with the frequency; the limit is {} Hz (sperm beat at 5–60 Hz)",
                        crate::limits::MAX_BEAT_FREQUENCY_HZ
                    ),
                ));
            }
        }
        Ok(CycleOptions {
            settle_s: check("settle_s", self.settle_s)?,
            samples_per_period: self.samples_per_period,
            ..Default::default()
        })
    }

    /// The context's viscosity, after checking the segment count (both rods need both).
    fn viscosity(&self, ctx: &BeatContext) -> Result<f64> {
        if !(8..=2000).contains(&self.segments) {
            return Err(Error::param(
                "beat.segments",
                self.segments,
                "between 8 and 2000 segments",
            ));
        }
        check("fluid.viscosity_pa_s", ctx.viscosity_pa_s)
    }

    /// The free-swimming planar rod of `cell` in the context's fluid with its head (whatever
    /// `rod` says; [`Self::rod_3d`] is the 3D one).
    pub fn rod(&self, cell: &CellParams, ctx: &BeatContext) -> Result<RodConfig> {
        let mu = self.viscosity(ctx)?;
        let head = match &ctx.head_resistance {
            Some(r) => HeadDrag::for_cell(cell, r)?,
            None => HeadDrag::from_head_surface(cell, mu)?,
        };
        RodConfig::for_cell(cell, self.segments, mu, head, self.dynein()?)
    }

    /// The bending-plane keys belong to `rod = "3d"`, and the 3D rod has no curvature control:
    /// errors name the key.
    fn check_rod_keys(&self) -> Result<()> {
        match self.rod {
            RodKind::Planar => {
                for (field, v) in [
                    ("plane_angle_rad", self.plane_angle_rad),
                    ("plane_twist_rad_per_um", self.plane_twist_rad_per_um),
                    ("plane_rotation_hz", self.plane_rotation_hz),
                ] {
                    only_for(field, v.is_some(), "rod", "3d")?;
                }
                Ok(())
            }
            RodKind::ThreeD => match self.control {
                Control::Prescribed => Ok(()),
                Control::Curvature => Err(Error::param(
                    "beat.rod",
                    "3d",
                    "the 3D rod has no curvature control: set control = \"prescribed\"",
                )),
            },
        }
    }

    /// The bending plane of `rod = "3d"` (SI), validated: finite values, and a rotation rate
    /// whose body-frame shape is periodic ([`common_periods`]).
    pub fn plane(&self) -> Result<BendingPlane> {
        self.check_rod_keys()?;
        let finite = |field: &str, v: Option<f64>| -> Result<f64> {
            match v {
                None => Ok(0.0),
                Some(x) if x.is_finite() => Ok(x),
                Some(x) => Err(Error::param(format!("beat.{field}"), x, "must be finite")),
            }
        };
        let plane = BendingPlane {
            angle_rad: finite("plane_angle_rad", self.plane_angle_rad)?,
            twist_rad_per_m: finite("plane_twist_rad_per_um", self.plane_twist_rad_per_um)? * 1e6,
            rotation_hz: finite("plane_rotation_hz", self.plane_rotation_hz)?,
        };
        if let Dynein::Travelling { frequency_hz, .. } = self.dynein()? {
            if common_periods(frequency_hz, plane.rotation_hz).is_none() {
                return Err(Error::param(
                    "beat.plane_rotation_hz",
                    plane.rotation_hz,
                    format!(
                        "the head-frame shape is periodic only when n × plane_rotation_hz / \
                         frequency_hz ({frequency_hz}) is an integer for some n ≤ \
                         {MAX_COMMON_PERIODS}"
                    ),
                ));
            }
        }
        Ok(plane)
    }

    /// The free-swimming 3D rod of `cell` (`rod = "3d"`) in the context's fluid with its head
    /// (the full 6×6 resistance).
    pub fn rod_3d(&self, cell: &CellParams, ctx: &BeatContext) -> Result<Rod3dConfig> {
        if self.rod != RodKind::ThreeD {
            return Err(Error::param(
                "beat.rod",
                "planar",
                "the 3D rod needs rod = \"3d\"",
            ));
        }
        let plane = self.plane()?;
        let mu = self.viscosity(ctx)?;
        let r = match &ctx.head_resistance {
            Some(r) => *r,
            None => super::head_surface_resistance(cell, mu)?,
        };
        let planar = RodConfig::for_cell(
            cell,
            self.segments,
            mu,
            HeadDrag::for_cell(cell, &r)?,
            self.dynein()?,
        )?;
        Ok(Rod3dConfig {
            filament: planar.filament,
            base: Base3d::Free(HeadDrag3d::for_cell(cell, &r)?),
            dynein: planar.dynein,
            plane,
        })
    }

    /// `rod = "3d"`: run the 3D rod to its periodic regime and return one period as a beat
    /// model ([`limit_cycle_3d`], [`EmergentBeat3d`]), started from
    /// [`initial_perturbation_3d`].
    pub fn build_3d(&self, cell: &CellParams, ctx: &BeatContext) -> Result<EmergentBeat3d> {
        let rod = self.rod_3d(cell, ctx)?;
        let opts = self.cycle_options()?;
        let cycle = limit_cycle_3d(&rod, &initial_perturbation_3d(self.segments), &opts)?;
        EmergentBeat3d::new(&cycle, flagellum_base(cell)?)
    }

    /// The beat of these parameters, planar or 3D by `rod`.
    pub fn build_model(&self, cell: &CellParams, ctx: &BeatContext) -> Result<Box<dyn BeatModel>> {
        Ok(match self.rod {
            RodKind::Planar => Box::new(self.build(cell, ctx)?),
            RodKind::ThreeD => Box::new(self.build_3d(cell, ctx)?),
        })
    }

    /// Run the planar rod to its limit cycle and return one period as a beat model
    /// (`rod = "planar"`; [`Self::build_model`] dispatches on `rod`).
    pub fn build(&self, cell: &CellParams, ctx: &BeatContext) -> Result<EmergentBeat> {
        if self.rod != RodKind::Planar {
            return Err(Error::param(
                "beat.rod",
                "3d",
                "the planar beat needs rod = \"planar\" (build_model dispatches)",
            ));
        }
        self.check_rod_keys()?;
        let rod = self.rod(cell, ctx)?;
        let opts = self.cycle_options()?;
        let (angles, activity) = initial_perturbation(self.segments);
        let cycle = limit_cycle(&rod, &angles, Some(&activity), &opts)?;
        EmergentBeat::new(&cycle, flagellum_base(cell)?)
    }
}

/// The start used to kick the rod off the straight state: tangent angles 0.05 sin(6s/L) and
/// group A active on the proximal half (ignored by a prescribed switch).
pub fn initial_perturbation(n: usize) -> (Vec<f64>, Vec<f64>) {
    (
        (0..n)
            .map(|k| 0.05 * (6.0 * k as f64 / n as f64).sin())
            .collect(),
        (0..n).map(|k| if k < n / 2 { 0.9 } else { 0.1 }).collect(),
    )
}

/// [`initial_perturbation`] as joint bends of the 3D rod: b_j = ψ_j − ψ_{j−1} (ψ_{−1} = 0)
/// about d2, so the start is the planar rod's, in the head's x–y plane.
pub fn initial_perturbation_3d(n: usize) -> Vec<[f64; 2]> {
    let (psi, _) = initial_perturbation(n);
    (0..n)
        .map(|j| [0.0, psi[j] - if j == 0 { 0.0 } else { psi[j - 1] }])
        .collect()
}
