//! The flagellar beat: the body-frame shape ξ(s,t) of the flagellum, its material frames and
//! its rate ∂tξ (paper §3, eqs. 1–16).
//!
//! Why a separate stage: the swimming problem (Stokes flow, torque- and force-free) needs, at
//! every instant, only the shape of the flagellum in the frame of the head and how fast that
//! shape changes. Everything that decides the shape — dynein switching, analytic waveforms,
//! waveforms measured by holography/tomography — sits behind one seam, [`BeatModel`], so the
//! hydrodynamics never knows which one drives it.
//!
//! **Body frame** (every model): origin at the head centroid, x along the head's long axis
//! towards the tip, y across the head's width (the head's flat face is the x–y plane), z through
//! its thickness. The flagellum starts at the base point ([`flagellum_base`]) behind the head and
//! leaves it along −x. Angles about the flagellum are measured in the *body convention*: about
//! +x, from +y towards +z, i.e. counter-clockwise seen from the head looking towards the tail
//! (the convention of [`crate::CellParams::doublet_angle`]).
//!
//! **Material frame** at node i: the columns (d₁, d₂, d₃) of `frames[i]`, with d₃ the unit
//! tangent pointing distally (∂sξ = d₃). At the base (d₁, d₂, d₃) = (ŷ, −ẑ, −x̂). The frames
//! obey the paper's eq. 9, ∂s dₐ = Ω × dₐ, Ω = ω_N d₁ + ω_B d₂ + ω_T d₃ (the paper's i, j, k are
//! our d₁, d₂, d₃), integrated by [`integrate`] with the exponential map on SO(3).
//!
//! Models: [`SwitchPoint`] (dynein switch-point model, the paper's), [`PlanarWave`],
//! [`HelicalWave`], [`ActivatedWave`] (analytic), [`MeasuredWaveform`] (imported snapshots).
//! [`measures`] turns one period of samples into the numbers of `beat.json`.

pub mod integrate;
pub mod measured;
pub mod measures;
pub mod spline;
pub mod switch_point;
pub mod waves;

pub use measured::{MeasuredWaveform, WaveformRow};
pub use measures::{beat_measures, sample_period, BeatMeasures, WaveformSamples};
pub use switch_point::{SwitchPoint, SwitchPointParams};
pub use waves::{
    ActivatedWave, ActivatedWaveParams, HelicalWave, HelicalWaveParams, PlanarWave,
    PlanarWaveParams,
};

use glam::{DMat3, DVec3};

pub use crate::geometry::cell::{flagellum_base, NECK_GAP_M};

/// Material frame at the base of every model: (d₁, d₂, d₃) = (ŷ, −ẑ, −x̂) as matrix columns.
pub fn base_frame() -> DMat3 {
    DMat3::from_cols(DVec3::Y, DVec3::NEG_Z, DVec3::NEG_X)
}

/// The beat's state at one instant: a reusable output buffer filled by [`BeatModel::evaluate`].
///
/// All vectors are in the body frame, SI units. `r`, `frames` and `dr_dt` have one entry per
/// node; the scratch buffers belong to the models.
#[derive(Debug, Clone, Default)]
pub struct BeatState {
    /// Time of the last evaluation (s).
    pub t: f64,
    /// Centreline ξ(sᵢ, t) at the nodes (m).
    pub r: Vec<DVec3>,
    /// Material frames at the nodes, columns (d₁, d₂, d₃), d₃ the distal tangent.
    pub frames: Vec<DMat3>,
    /// ∂tξ(sᵢ, t) at the nodes (m/s).
    pub dr_dt: Vec<DVec3>,
    /// Per-segment rotation vectors (material components) — scratch of curvature-driven models.
    pub(crate) rot: Vec<DVec3>,
    /// Their time derivatives (1/s).
    pub(crate) rot_dot: Vec<DVec3>,
    /// Free scratch (measured waveforms keep their harmonics here).
    pub(crate) scratch: Vec<f64>,
    /// Free vector scratch (time differences).
    pub(crate) scratch_v: Vec<DVec3>,
}

impl BeatState {
    /// Buffers for `nodes` nodes.
    pub fn new(nodes: usize) -> Self {
        let seg = nodes.saturating_sub(1);
        BeatState {
            t: 0.0,
            r: vec![DVec3::ZERO; nodes],
            frames: vec![DMat3::IDENTITY; nodes],
            dr_dt: vec![DVec3::ZERO; nodes],
            rot: vec![DVec3::ZERO; seg],
            rot_dot: vec![DVec3::ZERO; seg],
            scratch: Vec::new(),
            scratch_v: Vec::new(),
        }
    }

    /// Make the buffers fit `nodes` nodes (allocates only when the size changes).
    pub fn ensure(&mut self, nodes: usize) {
        if self.r.len() != nodes {
            *self = BeatState::new(nodes);
        }
    }

    /// Sum of the segment lengths of the centreline polygon (m).
    pub fn polygon_length(&self) -> f64 {
        self.r.windows(2).map(|w| (w[1] - w[0]).length()).sum()
    }
}

/// A source of flagellar shapes: the seam between the beat and the hydrodynamics.
///
/// Implementations are immutable and thread-safe; all per-call storage lives in the
/// [`BeatState`] passed in, so evaluating never allocates once the state has the right size.
pub trait BeatModel: Send + Sync {
    /// Short name (`switch_point`, `planar_wave`, …).
    fn name(&self) -> &'static str;

    /// Arclength of each node from the base (m), increasing, first 0.
    fn arclengths(&self) -> &[f64];

    /// Period of the shape (s) when the beat is periodic in the body frame.
    fn period(&self) -> Option<f64>;

    /// Fill `state` with ξ, the frames and ∂tξ at time `t` (s).
    fn evaluate(&self, t: f64, state: &mut BeatState);

    /// Length of the flagellum (m).
    fn length(&self) -> f64 {
        *self.arclengths().last().unwrap_or(&0.0)
    }

    /// A state buffer of the right size.
    fn new_state(&self) -> BeatState {
        BeatState::new(self.arclengths().len())
    }

    /// Warnings about the model's input (e.g. a measured waveform that is not inextensible).
    fn warnings(&self) -> &[String] {
        &[]
    }
}
