//! The run config (`spermsim run CONFIG`): TOML tables `[cell]`, `[beat]`, `[head]`, `[fluid]`,
//! `[hydro]`, `[run]`, `[output]`, `[casa]`, documented key by key in docs/config.md.
//!
//! The physics tables are the library's ([`spermsim::scenario`]), which assembles them into a
//! model for every caller; this module adds what only the command line has: the three forms of
//! `[cell]` (a preset, a file, inline tables) and the `[output]` table.

use serde::{Deserialize, Serialize};
use spermsim::scenario::BeatConfig;
pub use spermsim::scenario::{
    BoundaryKind, BoundarySection, CellScales, FluidSection, HeadResistance, HeadSection,
    HydroMethod, HydroSection, PivotKind, RftLaw, RunMode, RunSection,
};
use spermsim::CellParams;

/// The whole config as written (every table optional; `[cell]` is read separately because it
/// is one of three forms).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// `[cell]`: `preset = "A"`, `file = "cell.toml"`, or the cell tables inline.
    #[serde(default)]
    pub cell: Option<toml::Table>,
    /// `[beat]`: the beat model and its parameters.
    #[serde(default)]
    pub beat: Option<BeatConfig>,
    /// `[head]`: how the head's resistance is obtained.
    #[serde(default)]
    pub head: HeadSection,
    /// `[fluid]`: viscosity or temperature.
    #[serde(default)]
    pub fluid: FluidSection,
    /// `[hydro]`: RFT or regularised Stokeslets.
    #[serde(default)]
    pub hydro: HydroSection,
    /// `[run]`: mode, pivot, duration, steps.
    #[serde(default)]
    pub run: RunSection,
    /// `[output]`: snapshots and figures.
    #[serde(default)]
    pub output: OutputSection,
    /// `[casa]`: options of the CASA measures (frame rate, smoothing, conventions).
    #[serde(default)]
    pub casa: spermsim::analysis::casa::CasaOptions,
    /// `[boundary]`: no-slip walls (none, one wall, a channel).
    #[serde(default)]
    pub boundary: BoundarySection,
}

/// The three forms of `[cell]`: `preset = "A"` (with optional `head_scale`, `tail_scale`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellPreset {
    /// Preset id A–O or slug.
    pub preset: String,
    /// Factor on every linear head dimension.
    pub head_scale: Option<f64>,
    /// Factor on the lengths of midpiece, principal and terminal piece.
    pub tail_scale: Option<f64>,
}

/// `[cell] file = "cell.toml"` (relative to the config file), with optional `head_scale`,
/// `tail_scale`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellFile {
    /// Path of a cell TOML file.
    pub file: String,
    /// Factor on every linear head dimension.
    pub head_scale: Option<f64>,
    /// Factor on the lengths of midpiece, principal and terminal piece.
    pub tail_scale: Option<f64>,
}

/// A config whose `[cell]` holds the cell tables inline (the other tables are checked by
/// [`RunConfig`]).
#[derive(Debug, Clone, Deserialize)]
pub struct InlineCell {
    /// The cell.
    pub cell: CellParams,
}

fn default_snapshot_rate() -> f64 {
    30.0
}
fn default_true() -> bool {
    true
}
fn default_gif_frames() -> usize {
    100
}

/// `[output]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSection {
    /// Flagellum snapshots per second in snapshots.csv (Hz), default 30.
    #[serde(default = "default_snapshot_rate")]
    pub snapshot_rate_hz: f64,
    /// Write the head-path figure (PNG + SVG).
    #[serde(default = "default_true")]
    pub figures: bool,
    /// Write the animated GIF.
    #[serde(default = "default_true")]
    pub gif: bool,
    /// Frames of the GIF, spread over the run.
    #[serde(default = "default_gif_frames")]
    pub gif_frames: usize,
    /// Write viewer.html, the run as an interactive 3D page (docs/viewer.md).
    #[serde(default = "default_true")]
    pub viewer: bool,
}

impl Default for OutputSection {
    fn default() -> Self {
        OutputSection {
            snapshot_rate_hz: default_snapshot_rate(),
            figures: true,
            gif: true,
            gif_frames: default_gif_frames(),
            viewer: true,
        }
    }
}

/// The commented example printed by `spermsim run --example-config`.
pub const EXAMPLE_CONFIG: &str = r#"# spermsim run config (every key is optional; values shown are the defaults).
# Lengths in µm, times in s, viscosities in Pa·s. See docs/config.md.

[cell]
preset = "A"                 # id A–O or slug; or: file = "cell.toml"; or the cell tables inline
# head_scale = 1.0           # every linear head dimension × this (preset or file cells)
# tail_scale = 1.0           # midpiece, principal and terminal piece lengths × this

[beat]
model = "switch_point"       # switch_point | planar_wave | helical_wave | activated_wave | waveform_csv | elastohydrodynamic
frequency_hz = 20.0          # other keys belong to the model (docs/beat.md);
                             # waveform_csv takes path = "beat.csv" and period_s = 0.05

[head]
resistance = "stokeslet"     # stokeslet (the head surface) | exact (ellipsoid) | sphere | none
# radius_um = 1.5            # for sphere
# semi_axes_um = [2.1, 1.425, 0.75]   # for exact (along body x, y, z); default: the head's

[fluid]
viscosity_pa_s = 1.02e-3     # saline at 25 °C; or temperature_c = 37.0 (not both)

[hydro]
method = "rft"               # rft | stokeslet (head and flagellum together, nonlocal)
rft = "gray_hancock"         # gray_hancock | lighthill | custom
# cn_pa_s = 2.0e-3           # for custom
# ct_pa_s = 1.0e-3           # for custom
# wavelength_um = 55.0       # wavelength in the coefficients' logarithm
# force_points = 42         # head force points (≥ 42); default: chosen from tolerance (stokeslet), 362 (rft)
# tolerance = 1e-3          # relative error of the per-beat displacement and rotation the discretisation is chosen for

[run]
mode = "free"                # free | clamped
pivot = "tip"                # clamped only: tip | centroid | fixed (no rotation either)
duration_s = 17.0
# steps_per_period = 20     # default: chosen from hydro.tolerance (stokeslet, free space), otherwise 100
initial_orientation = [1.0, 0.0, 0.0, 0.0]   # [qw, qx, qy, qz], body → lab
initial_position_um = [0.0, 0.0, 0.0]        # head centroid at the start, lab frame
seed = 0

[boundary]                   # no-slip walls (docs/boundaries.md); needs method = "stokeslet"
kind = "none"                # none | wall | channel
# wall_z_um = 0.0            # the wall z = wall_z_um (a channel's lower wall); wall or channel
# depth_um = 20.0            # channel only (required): the upper wall at wall_z_um + depth_um

[output]
snapshot_rate_hz = 30.0      # flagellum snapshots in snapshots.csv
figures = true               # head_path.png / .svg
gif = true                   # swimming.gif
gif_frames = 100
viewer = true                # viewer.html: the run as an interactive 3D page (docs/viewer.md)

[casa]                       # CASA of the head track (docs/casa.md)
frame_rate_hz = 60.0         # the track is sampled at this rate
smoothing_points = 5         # moving-average window of the average path
"#;
