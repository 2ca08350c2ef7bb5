//! `spermsim fit-head`: fit a head to a micrograph and write a complete cell file
//! (docs/images.md, "Fitting a head").
//!
//! The image is read (PNG or TIFF), the head fitted by `spermsim::imaging::fit` at the pixel
//! size given by `--pixel-um` (or the file's metadata), and the fitted cell — the template
//! cell with the fitted head — written as a TOML cell file that `spermsim run` accepts. The
//! WHO head measurements are printed with their standard uncertainties and the category.
//! Output paths are checked before any work; nothing is written when the fit fails.

use crate::commands::image_io::{figure, read_image, write_rgb_png, Panel};
use crate::commands::render::ModeArg;
use crate::export::output_dir::OutputFile;
use crate::input::cell_from_args;
use anyhow::{anyhow, Result};
use spermsim::imaging::fit::{
    fit_head, FitOptions, Objective, WHO_LENGTH_UM, WHO_RATIO, WHO_WIDTH_UM,
};
use spermsim::imaging::ssim::ssim_unchecked;
use spermsim::imaging::Gray;
use std::path::PathBuf;

/// What the fit optimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ObjectiveArg {
    /// Gaussian likelihood of the pixels (least squares): unbiased under white noise.
    Likelihood,
    /// 1 − SSIM (biased towards larger heads under noise).
    Ssim,
}

/// Arguments of `spermsim fit-head`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The image (PNG or TIFF) of one head.
    pub image: PathBuf,
    /// Pixel size (µm); default: from the file's metadata.
    #[arg(long)]
    pub pixel_um: Option<f64>,
    /// PSF FWHM of the microscope (µm).
    #[arg(long, default_value_t = 0.3)]
    pub psf_um: f64,
    /// What the image shows.
    #[arg(long, value_enum, default_value = "absorbance")]
    pub mode: ModeArg,
    /// What the fit optimises.
    #[arg(long, value_enum, default_value = "likelihood")]
    pub objective: ObjectiveArg,
    /// Template cell (tail, thickness ratio, taper, membrane fraction): a preset …
    #[arg(long, conflicts_with = "template_cell")]
    pub template: Option<String>,
    /// … or a cell file. Default: the normal cell.
    #[arg(long)]
    pub template_cell: Option<PathBuf>,
    /// The fitted cell file (TOML).
    #[arg(long)]
    pub out: PathBuf,
    /// Also write image, model and SSIM map side by side (PNG).
    #[arg(long)]
    pub figure: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Replace the outputs even when spermsim did not write them.
    #[arg(long)]
    pub force: bool,
}

/// Run `spermsim fit-head`.
pub fn run(args: &Args) -> Result<()> {
    let out = OutputFile::prepare(&args.out, args.force)?;
    let fig = args
        .figure
        .as_deref()
        .map(|p| OutputFile::prepare(p, args.force))
        .transpose()?;
    if args.figure.as_ref() == Some(&args.out) {
        return Err(anyhow!("--figure and --out name the same file"));
    }
    if let Some(p) = args.pixel_um {
        if !(p.is_finite() && p > 0.0) {
            return Err(anyhow!("--pixel-um {p}: must be a positive number"));
        }
    }
    let template = match (&args.template, &args.template_cell) {
        (None, None) => spermsim::CellParams::normal(),
        (p, c) => cell_from_args(p.as_deref(), c.as_deref())?,
    };
    let img = read_image(&args.image)?;
    let shown = args.image.display();
    let pixel_um = args
        .pixel_um
        .or(img.pixel_um)
        .ok_or_else(|| anyhow!("image {shown}: no pixel size in the file; give --pixel-um"))?;
    let opts = FitOptions {
        pixel_m: pixel_um * 1e-6,
        psf_fwhm_m: args.psf_um * 1e-6,
        mode: args.mode.into(),
        template,
        objective: match args.objective {
            ObjectiveArg::Likelihood => Objective::Likelihood,
            ObjectiveArg::Ssim => Objective::Ssim,
        },
        ..Default::default()
    };
    let fit = fit_head(&img.gray, &opts).map_err(|e| anyhow!("image {shown}: {e}"))?;
    let toml_text = format!(
        "# spermsim cell file: lengths in µm, densities in kg/m³; every key is required.\n\
         # Head fitted by spermsim fit-head to {} at {} µm/px (SSIM {:.4}).\n{}",
        args.image.display(),
        pixel_um,
        fit.ssim,
        toml::to_string(&fit.cell)?
    );
    let w = &fit.who;
    if let Some(f) = fig {
        let (x0, y0, ww, hh) = fit.window;
        let mut crop = Vec::with_capacity(ww * hh);
        for y in y0..y0 + hh {
            crop.extend_from_slice(
                &img.gray.pixels[y * img.gray.width + x0..y * img.gray.width + x0 + ww],
            );
        }
        let crop = Gray {
            width: ww,
            height: hh,
            pixels: crop,
            bits: img.gray.bits,
        };
        let s = ssim_unchecked(&crop, &fit.model, true);
        let (fw, fh, rgb) = figure(
            &[
                Panel::gray("image", &crop),
                Panel::gray("fitted model", &fit.model),
                Panel::ssim_map("local SSIM", s.map.as_ref().expect("map"), ww, hh),
            ],
            &format!(
                "L {:.2} µm, W {:.2} µm, {}; SSIM {:.3}",
                w.length_um.value, w.width_um.value, w.category, fit.ssim
            ),
        );
        write_rgb_png(f, fw, fh, &rgb)?;
    }
    out.write(|o| {
        o.write_all(toml_text.as_bytes())?;
        Ok(())
    })?;
    if args.json {
        let j = serde_json::json!({
            "image": args.image.display().to_string(),
            "cell_file": args.out.display().to_string(),
            "pixel_um": pixel_um,
            "who": w,
            "acrosome_volume_fraction": fit.acrosome_fraction,
            "asymmetry_y": fit.cell.head.asymmetry_y,
            "mirrored": fit.mirrored,
            "angle_deg": {"value": fit.angle_rad.value.to_degrees(), "sd": fit.angle_rad.sd.to_degrees()},
            "centre_px": [fit.centre_px.0, fit.centre_px.1],
            "ssim": fit.ssim,
            "iterations": fit.iterations,
        });
        crate::stdout::print(&(serde_json::to_string_pretty(&j)? + "\n"))
    } else {
        let m = |x: spermsim::imaging::fit::Measure, d: usize| {
            format!("{:.d$} ± {:.d$}", x.value, x.sd, d = d)
        };
        crate::stdout::print(&format!(
            "head length      {} µm   (WHO normal {}–{})\n\
             head width       {} µm   (WHO normal {}–{})\n\
             length/width     {}      (WHO normal {}–{})\n\
             head area        {} µm²\n\
             acrosome area    {} % of the head (WHO normal 40–70)\n\
             neck offset      {} µm   (asymmetry_y {:.3}{})\n\
             orientation      {:.1} ± {:.1}°, centre ({:.1}, {:.1}) px\n\
             category         {}\n\
             SSIM {:.4} over the {}×{} px window; wrote {}\n",
            m(w.length_um, 3),
            WHO_LENGTH_UM.0,
            WHO_LENGTH_UM.1,
            m(w.width_um, 3),
            WHO_WIDTH_UM.0,
            WHO_WIDTH_UM.1,
            m(w.ratio, 3),
            WHO_RATIO.0,
            WHO_RATIO.1,
            m(w.area_um2, 2),
            m(w.acrosome_area_percent, 1),
            m(w.neck_offset_um, 3),
            fit.cell.head.asymmetry_y,
            if fit.mirrored { ", seen mirrored" } else { "" },
            fit.angle_rad.value.to_degrees(),
            fit.angle_rad.sd.to_degrees(),
            fit.centre_px.0,
            fit.centre_px.1,
            w.category,
            fit.ssim,
            fit.window.2,
            fit.window.3,
            args.out.display()
        ))
    }
}
