//! `spermsim render`: a cell as a microscope sees it (docs/images.md): the projected thickness
//! or brightfield absorbance of its meshes, blurred by a Gaussian PSF, as an 8- or 16-bit
//! grayscale PNG with the pixel size in its metadata and a JSON file beside it (same name,
//! `.json`).
//!
//! Both output paths are checked before any work ([`OutputFile`]); nothing is written when
//! anything fails. Optional noise (`--snr`) and rotation (`--angle-deg`) make test images for
//! `fit-head` and `ssim`.

use crate::commands::image_io::write_png;
use crate::export::output_dir::OutputFile;
use crate::input::cell_from_args;
use anyhow::{anyhow, Result};
use spermsim::geometry::{CellGeometry, MeshOptions};
use spermsim::imaging::render::{frame, render_geometry, Mode, PartSelection, RenderOptions, View};
use spermsim::imaging::{add_noise, noise_sd_for_snr};
use std::path::PathBuf;

/// Direction of view.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ViewArg {
    /// Onto the head's flat face (x–y).
    Top,
    /// Onto its narrow side (x–z).
    Side,
    /// Along the long axis, at the tip.
    Front,
}

/// Parts drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PartArg {
    /// The head.
    Head,
    /// The tail.
    Tail,
    /// Head and tail.
    Cell,
}

/// What a pixel shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModeArg {
    /// Projected thickness (thickest pixel = white).
    Thickness,
    /// Brightfield transmitted intensity (Beer–Lambert; dark cell on a bright background).
    Absorbance,
}

impl From<ViewArg> for View {
    fn from(v: ViewArg) -> View {
        match v {
            ViewArg::Top => View::Top,
            ViewArg::Side => View::Side,
            ViewArg::Front => View::Front,
        }
    }
}

impl From<PartArg> for PartSelection {
    fn from(v: PartArg) -> PartSelection {
        match v {
            PartArg::Head => PartSelection::Head,
            PartArg::Tail => PartSelection::Tail,
            PartArg::Cell => PartSelection::Cell,
        }
    }
}

impl From<ModeArg> for Mode {
    fn from(v: ModeArg) -> Mode {
        match v {
            ModeArg::Thickness => Mode::Thickness,
            ModeArg::Absorbance => Mode::Absorbance,
        }
    }
}

/// Arguments of `spermsim render`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Preset id (A–O) or slug.
    #[arg(long, conflicts_with = "cell")]
    pub preset: Option<String>,
    /// A TOML cell file.
    #[arg(long)]
    pub cell: Option<PathBuf>,
    /// Direction of view.
    #[arg(long, value_enum, default_value = "top")]
    pub view: ViewArg,
    /// Pixel size (µm).
    #[arg(long, default_value_t = 0.1)]
    pub pixel_um: f64,
    /// Full width at half maximum of the Gaussian point-spread function (µm); 0 for none.
    #[arg(long, default_value_t = 0.3)]
    pub psf_um: f64,
    /// Parts drawn.
    #[arg(long, value_enum, default_value = "cell")]
    pub part: PartArg,
    /// Projected thickness or brightfield absorbance.
    #[arg(long, value_enum, default_value = "absorbance")]
    pub mode: ModeArg,
    /// Bits per pixel of the PNG (8 or 16).
    #[arg(long, default_value_t = 8)]
    pub bits: u8,
    /// Turn the cell in the image plane (degrees, counter-clockwise).
    #[arg(long, default_value_t = 0.0)]
    pub angle_deg: f64,
    /// Add white Gaussian noise: the image's contrast over this signal-to-noise ratio is its σ.
    #[arg(long)]
    pub snr: Option<f64>,
    /// Seed of the noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Mesh resolution, 2 … 64.
    #[arg(long, default_value_t = 16)]
    pub resolution: usize,
    /// Output PNG; a JSON file with the same name and extension `.json` is written beside it.
    #[arg(long)]
    pub out: PathBuf,
    /// Replace the outputs even when spermsim did not write them.
    #[arg(long)]
    pub force: bool,
}

/// Run `spermsim render`.
pub fn run(args: &Args) -> Result<()> {
    if args.bits != 8 && args.bits != 16 {
        return Err(anyhow!("--bits {}: use 8 or 16", args.bits));
    }
    if !(2..=64).contains(&args.resolution) {
        return Err(anyhow!(
            "--resolution {} is out of range: use 2 … 64",
            args.resolution
        ));
    }
    if !args.angle_deg.is_finite() {
        return Err(anyhow!("--angle-deg {} is not a number", args.angle_deg));
    }
    if let Some(s) = args.snr {
        if !(s.is_finite() && s > 0.0) {
            return Err(anyhow!("--snr {s}: must be a positive number"));
        }
    }
    let json_path = args.out.with_extension("json");
    if json_path == args.out {
        return Err(anyhow!(
            "--out {}: give the PNG a .png extension (the JSON beside it is .json)",
            args.out.display()
        ));
    }
    let png_out = OutputFile::prepare(&args.out, args.force)?;
    let json_out = OutputFile::prepare(&json_path, args.force)?;
    let cell = cell_from_args(args.preset.as_deref(), args.cell.as_deref())?;
    let opts = RenderOptions {
        view: args.view.into(),
        part: args.part.into(),
        mode: args.mode.into(),
        pixel_m: args.pixel_um * 1e-6,
        psf_fwhm_m: args.psf_um * 1e-6,
        supersample: 4,
        resolution: args.resolution,
    };
    opts.validate().map_err(|e| anyhow!("{e}"))?;
    let geom = CellGeometry::build(
        &cell,
        None,
        &MeshOptions {
            resolution: args.resolution,
            axoneme: false,
        },
    )
    .map_err(|e| anyhow!("{e}"))?;
    let angle = args.angle_deg.to_radians();
    let (w, h, cam) = frame(&geom, &opts, angle, false).map_err(|e| anyhow!("{e}"))?;
    let mut r = render_geometry(&geom, &opts, &cam, w, h).map_err(|e| anyhow!("{e}"))?;
    let noise_sd = args.snr.map(|s| noise_sd_for_snr(&r.image, s));
    if let Some(sd) = noise_sd {
        add_noise(&mut r.image, sd, args.seed);
    }
    let meta = serde_json::json!({
        "generator": "spermsim render",
        "cell": cell.name,
        "width": w,
        "height": h,
        "bits": args.bits,
        "pixel_um": args.pixel_um,
        "psf_fwhm_um": args.psf_um,
        "view": format!("{:?}", args.view).to_lowercase(),
        "part": format!("{:?}", args.part).to_lowercase(),
        "mode": format!("{:?}", args.mode).to_lowercase(),
        "thickness_full_scale_um": r.full_scale_m.map(|m| m * 1e6),
        "brightfield_level": (args.mode == ModeArg::Absorbance).then_some(spermsim::imaging::render::BRIGHTFIELD_LEVEL),
        "head_centroid_px": [cam.origin_px.0, cam.origin_px.1],
        "angle_deg": args.angle_deg,
        "snr": args.snr,
        "noise_sd": noise_sd,
        "seed": args.snr.map(|_| args.seed),
        "resolution": args.resolution,
    });
    let text = serde_json::to_string_pretty(&meta)? + "\n";
    write_png(png_out, &r.image, args.bits, Some(args.pixel_um))?;
    json_out.write(|w| {
        w.write_all(text.as_bytes())?;
        Ok(())
    })?;
    eprintln!(
        "wrote {} ({w}×{h} px, {} bit, {} µm/px) and {}",
        args.out.display(),
        args.bits,
        args.pixel_um,
        json_path.display()
    );
    Ok(())
}
