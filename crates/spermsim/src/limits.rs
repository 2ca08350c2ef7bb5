//! Bounded work: the largest count each input may imply, in one place.
//!
//! Every number a user gives — snapshots, force points, frames, mesh resolution, dynein nodes,
//! lengths — implies an amount of memory and time. A count that would allocate terabytes
//! aborts the process (Rust's allocator cannot report failure), and one that merely needs tens
//! of gigabytes swaps a shared machine for minutes before it fails. So the count is computed
//! *before* the work and compared with a documented limit here; over the limit it is an
//! [`Error::InvalidParameter`] naming the user-facing key, what the input would need ("would
//! need 4.0e9 samples ≈ 89 GiB") and the limit. The command-line front end, the study and any
//! other caller use the same constants and the same [`Limit::check`], so a limit is stated
//! once and every message has the same shape.
//!
//! The limits are generous for science (each is 10–1000× the default) and small enough that the
//! largest accepted input runs in minutes within a few GiB on a 2-core machine.

use crate::error::{Error, Result};

/// One bounded quantity: its name, its largest accepted count, and the memory one item costs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limit {
    /// What is counted, plural ("samples", "triangles").
    pub what: &'static str,
    /// Largest accepted count.
    pub max: f64,
    /// Bytes one item occupies (0 when the cost is time, not memory).
    pub bytes_each: f64,
}

/// Snapshots per period of `spermsim beat` (`--snapshots`). Default 200.
pub const SNAPSHOTS_PER_PERIOD: Limit = Limit {
    what: "snapshots per period",
    max: 100_000.0,
    bytes_each: 0.0,
};

/// Centreline samples of one period (snapshots × nodes) held in memory and written to
/// `waveform.csv` (24 B each in memory, ≈ 60 B on disk). Default 200 × 101 ≈ 2·10⁴.
pub const BEAT_SAMPLES: Limit = Limit {
    what: "centreline samples (snapshots × nodes)",
    max: 5.0e6,
    bytes_each: 84.0,
};

/// Work of fitting a measured waveform: 6 trigonometric series per node, each a direct
/// transform of M snapshots (6·K·M² products; ≈ 1 ns each). 100 snapshots of 100 nodes: 6·10⁶.
pub const MEASURED_WAVEFORM_WORK: Limit = Limit {
    what: "products to fit the waveform (6 × nodes × snapshots²)",
    max: 1.0e10,
    bytes_each: 0.0,
};

/// Nodes of a flagellum centreline (dynein nodes of the switch-point model, `nodes` of the
/// analytic waves, nodes of a measured waveform). Default ≈ 100.
pub const FLAGELLUM_NODES: Limit = Limit {
    what: "flagellum nodes",
    max: 10_000.0,
    bytes_each: 0.0,
};

/// Dynein nodes per doublet of a cell file (`axoneme.dynein_nodes`). Paper: 100.
pub const DYNEIN_NODES: Limit = Limit {
    what: "dynein nodes per doublet",
    max: 10_000.0,
    bytes_each: 0.0,
};

/// Outer doublets of a cell file (`axoneme.doublets`). Every motile flagellum has 9.
pub const DOUBLETS: Limit = Limit {
    what: "outer doublets",
    max: 64.0,
    bytes_each: 0.0,
};

/// Central singlets of a cell file (`axoneme.central_singlets`). Normal: 2.
pub const CENTRAL_SINGLETS: Limit = Limit {
    what: "central singlets",
    max: 16.0,
    bytes_each: 0.0,
};

/// Triangles of one exported cell mesh (`spermsim mesh`; ≈ 50 B per triangle in memory and in
/// an STL file). Preset A at the default resolution 16: 14 400.
pub const MESH_TRIANGLES: Limit = Limit {
    what: "mesh triangles",
    max: 1.0e7,
    bytes_each: 50.0,
};

/// Mesh resolution R (`--resolution`): the head is a geodesic sphere of frequency R.
pub const MESH_RESOLUTION: Limit = Limit {
    what: "mesh resolution",
    max: 256.0,
    bytes_each: 0.0,
};

/// Surface force points of a regularised-Stokeslet body (`--points`): the dense system has
/// 3N unknowns, (3N)² × 8 B per matrix and two matrices with the ε-derivative. Default 362.
pub const FORCE_POINTS: Limit = Limit {
    what: "force points",
    max: 4_000.0,
    bytes_each: 2.0 * 9.0 * 8.0 * 4_000.0,
};

/// Quadrature points of a regularised-Stokeslet surface (set by ε: the spacing is ε, so the
/// count grows as 1/ε²); 32 B each, and the assembly costs force points × quadrature points.
pub const QUADRATURE_POINTS: Limit = Limit {
    what: "quadrature points",
    max: 4.0e6,
    bytes_each: 32.0,
};

/// Kernel evaluations of one regularised-Stokeslet assembly (force × quadrature points):
/// ≈ 40–60 ns each with the ε-derivative on the 2-core development machine (a unit sphere at
/// `--epsilon-ratio 0.005`, 4.2·10⁸ evaluations, takes 16 s), so the limit is about a minute.
pub const STOKESLET_KERNEL_EVALUATIONS: Limit = Limit {
    what: "kernel evaluations (force points × quadrature points)",
    max: 1.0e9,
    bytes_each: 0.0,
};

/// Points of one CASA track after resampling (`--resample-hz` × duration); 32 B each.
pub const CASA_FRAMES: Limit = Limit {
    what: "frames",
    max: 1.0e7,
    bytes_each: 32.0,
};

/// Highest CASA frame rate (`--frame-rate`, `--resample-hz`, `[casa] frame_rate_hz`, Hz).
pub const MAX_CASA_FRAME_RATE_HZ: f64 = 1.0e6;

/// Points of the CASA moving average (`--smoothing`); the average path and the lateral
/// deviation cost points × window.
pub const CASA_SMOOTHING: Limit = Limit {
    what: "points in the smoothing window",
    max: 1_000.0,
    bytes_each: 0.0,
};

/// Work of one CASA track: points × smoothing window.
pub const CASA_WORK: Limit = Limit {
    what: "operations (points × smoothing window)",
    max: 2.0e9,
    bytes_each: 0.0,
};

/// Longest settling run of the elastohydrodynamic beat before its period is measured
/// (`[beat] settle_s`, s). Default 0.5 s; 17 s of the planar rod take 2–7 s on one core.
pub const MAX_SETTLE_S: f64 = 10.0;

/// Highest prescribed frequency of the elastohydrodynamic beat (`[beat] frequency_hz`, Hz):
/// the implicit stepper takes a number of steps per period, so the work grows with it.
pub const MAX_BEAT_FREQUENCY_HZ: f64 = 500.0;

/// Largest configuration file read (cell files, `[beat]` files, run configs): 16 MiB, a
/// thousand times any real one.
pub const CONFIG_FILE_BYTES: Limit = Limit {
    what: "bytes of configuration",
    max: 16.0 * 1024.0 * 1024.0,
    bytes_each: 1.0,
};

/// Largest data file read (waveform CSVs, CASA tracks, TrackMate exports): 512 MiB (the
/// parsed rows take about three times the file's size).
pub const DATA_FILE_BYTES: Limit = Limit {
    what: "bytes of data",
    max: 512.0 * 1024.0 * 1024.0,
    bytes_each: 1.0,
};

/// Largest length of any cell dimension (µm): 1 mm, 20× a human sperm.
pub const MAX_CELL_LENGTH_UM: f64 = 1_000.0;

/// Smallest length of any cell dimension (µm): 10 nm, a fifth of a doublet microtubule.
pub const MIN_CELL_LENGTH_UM: f64 = 0.01;

/// Shortest tail piece (µm): ten times the 10 nm gap the meshes leave between pieces.
pub const MIN_TAIL_PIECE_UM: f64 = 0.1;

/// Largest ratio of the head's largest dimension (length or width) to its thickness: beyond it
/// the head is a sheet the surface meshes and quadratures do not resolve. (A tail piece's
/// length-to-diameter ratio is not bounded: tubes are meshed ring by ring along their length.)
pub const MAX_HEAD_ASPECT: f64 = 100.0;

/// Largest density of a cell part (kg/m³): 10⁵, four times osmium's.
pub const MAX_DENSITY_KG_M3: f64 = 1.0e5;

/// Longest cell name (characters): names become file names and appear in every message.
pub const MAX_NAME_CHARS: usize = 200;

/// Time steps of one run (`run.duration_s` over the step of the beat at
/// `run.steps_per_period`); each keeps a pose in memory (64 B) and a row of trajectory.csv
/// (≈ 150 B). 17 s of a 20 Hz beat at 100 steps per period: 34 000.
pub const RUN_STEPS: Limit = Limit {
    what: "time steps",
    max: 5.0e6,
    bytes_each: 64.0,
};

/// `run.steps_per_period` with resistive-force theory: two mobility solves per step of the
/// precomputed period, ≈ 20 µs each.
pub const STEPS_PER_PERIOD_RFT: Limit = Limit {
    what: "steps per period (2 mobility solves each, ≈ 20 µs with RFT)",
    max: 100_000.0,
    bytes_each: 0.0,
};

/// `run.steps_per_period` with regularised Stokeslets: two dense solves per step, ≈ 0.1 s each.
pub const STEPS_PER_PERIOD_STOKESLET: Limit = Limit {
    what: "steps per period (2 dense solves each, ≈ 0.1 s with Stokeslets)",
    max: 2_000.0,
    bytes_each: 0.0,
};

/// Mobility solves of a run near walls (`run.duration_s`): the error-controlled driver takes at
/// least 4 steps per beat period of 6 solves each, ≈ 0.05–0.3 s per solve.
pub const BOUNDED_SOLVES: Limit = Limit {
    what: "mobility solves near walls (at least 24 per beat period)",
    max: 2.0e5,
    bytes_each: 0.0,
};

/// Regularised-Stokeslet points of the nonlocal swimmer (head force points + flagellum force
/// clusters): the dense system has 3 unknowns per point, 72 B per matrix entry pair row.
pub const STOKESLET_POINTS: Limit = Limit {
    what: "regularised-Stokeslet points (head + flagellum)",
    max: 5_000.0,
    bytes_each: 0.0,
};

/// Rows of snapshots.csv (snapshots × nodes, ≈ 60 B each).
pub const SNAPSHOT_ROWS: Limit = Limit {
    what: "rows of snapshots.csv (snapshots × nodes)",
    max: 5.0e6,
    bytes_each: 60.0,
};

/// Frames of swimming.gif (each holds the head path drawn so far, up to 20 000 points).
pub const GIF_FRAMES: Limit = Limit {
    what: "GIF frames",
    max: 500.0,
    bytes_each: 0.0,
};

/// Largest radius or semi-axis of a custom head (`head.radius_um`, `head.semi_axes_um`, µm).
pub const MAX_HEAD_SIZE_UM: f64 = 1_000.0;

/// Largest viscosity (Pa·s): Stokes flow is linear in μ, so any value is physics, but beyond
/// this every speed is a rounding error of the one in water.
pub const MAX_VISCOSITY_PA_S: f64 = 1e4;

/// Largest coordinate of a start position or a wall (µm): 1 cm, far beyond any chamber, and
/// small enough that a micrometre step keeps 10 significant digits.
pub const MAX_POSITION_UM: f64 = 1.0e4;

/// Pixels of one image read, rendered or compared (`spermsim render`, `ssim`, `fit-head`):
/// 4096 × 4096. The decoded image, its f64 copy and the SSIM's map and filtered rows take
/// about 40 B a pixel. The CLI checks the dimensions from the file's header before decoding.
pub const IMAGE_PIXELS: Limit = Limit {
    what: "pixels",
    max: 4096.0 * 4096.0,
    bytes_each: 40.0,
};

/// Longest side of an image (pixels): a 1 × 16 M strip is as much work as a square but
/// no microscope makes one.
pub const MAX_IMAGE_SIDE: usize = 16_384;

/// Shortest side of an image SSIM can compare (pixels): the 11 × 11 Gaussian window.
pub const MIN_IMAGE_SIDE: usize = 11;

/// Format a byte count as B, KiB, MiB, GiB or TiB with three significant digits.
pub fn format_bytes(bytes: f64) -> String {
    const UNITS: [&str; 6] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB"];
    if !bytes.is_finite() {
        return "an unbounded amount of memory".into();
    }
    let mut v = bytes.max(0.0);
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 {
        format!("{v:.0} {}", UNITS[u])
    } else {
        format!("{v:.3} {}", UNITS[u])
    }
}

/// Format a count compactly: integers below 10⁶ as they are, larger ones as 1.23e9.
pub fn format_count(n: f64) -> String {
    if !n.is_finite() {
        "an unbounded number of".into()
    } else if n.abs() < 1e6 {
        format!("{}", n.round())
    } else {
        format!("{n:.3e}")
    }
}

impl Limit {
    /// The sentence "would need N what ≈ X GiB; the limit is M (Y GiB)".
    pub fn describe(&self, count: f64) -> String {
        let mem = |n: f64| {
            if self.bytes_each > 0.0 {
                format!(" ≈ {}", format_bytes(n * self.bytes_each))
            } else {
                String::new()
            }
        };
        format!(
            "would need {} {}{}; the limit is {}{}",
            format_count(count),
            self.what,
            mem(count),
            format_count(self.max),
            mem(self.max)
        )
    }

    /// `Ok` when `count` (as implied by the input `field` = `value`) is within the limit,
    /// else an [`Error::InvalidParameter`] naming the field, the need and the limit. A
    /// non-finite or negative count (an overflowed product) is over any limit.
    pub fn check(&self, field: &str, value: impl std::fmt::Display, count: f64) -> Result<()> {
        if count.is_finite() && count >= 0.0 && count <= self.max {
            Ok(())
        } else {
            Err(Error::param(field, value, self.describe(count)))
        }
    }

    /// [`Limit::check`] for a count that is the input itself.
    pub fn check_value(&self, field: &str, value: f64) -> Result<()> {
        self.check(field, value, value)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_state_need_and_limit() {
        let e = BEAT_SAMPLES
            .check("--snapshots", 1_000_000, 1.01e8)
            .unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("`--snapshots` = 1000000"), "{msg}");
        assert!(
            msg.contains("would need 1.010e8 centreline samples"),
            "{msg}"
        );
        assert!(msg.contains("≈ 7.901 GiB"), "{msg}");
        assert!(msg.contains("the limit is 5.000e6"), "{msg}");
        assert!(BEAT_SAMPLES.check("x", 1, 5.0e6).is_ok());
        assert!(BEAT_SAMPLES.check("x", 1, f64::INFINITY).is_err());
        assert!(BEAT_SAMPLES.check("x", 1, f64::NAN).is_err());
        assert!(BEAT_SAMPLES.check("x", 1, -1.0).is_err());
    }

    #[test]
    fn bytes_and_counts_format() {
        assert_eq!(format_bytes(512.0), "512 B");
        assert_eq!(format_bytes(1536.0), "1.500 KiB");
        assert_eq!(format_bytes(3.0 * 1024f64.powi(4)), "3.000 TiB");
        assert_eq!(format_count(42.0), "42");
        assert_eq!(format_count(2.5e9), "2.500e9");
    }
}
