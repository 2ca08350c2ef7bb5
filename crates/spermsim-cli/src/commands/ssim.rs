//! `spermsim ssim`: the structural similarity of two images, or of a cell model and an image
//! (docs/images.md).
//!
//! Two images: same size and bit depth, or `--register` to lay the second onto the first
//! (translation, rotation, scale) before comparing. One image with `--cell`/`--preset`: the
//! model is rendered at the image's pixel size (from `--pixel-um`, else the file's metadata;
//! when neither gives it the scale is registered too), registered onto the image with a fitted
//! gain and offset, and the SSIM is reported for the head and the tail separately — each the
//! mean of the local map over the part's silhouette widened by the window radius — as the
//! paper does. `--map` writes the local map with a colour bar; `--figure` the image, the model
//! and the map side by side. Every output path is checked before any work.

use crate::commands::image_io::{figure, read_image, write_rgb_png, Panel};
use crate::commands::render::{ModeArg, ViewArg};
use crate::export::output_dir::OutputFile;
use crate::input::cell_from_args;
use anyhow::{anyhow, Result};
use spermsim::geometry::{CellGeometry, MeshOptions};
use spermsim::imaging::register::register;
use spermsim::imaging::render::{frame, render_geometry, PartSelection, RenderOptions};
use spermsim::imaging::ssim::{ssim, Ssim, WINDOW_RADIUS};
use spermsim::imaging::{warp, Gray};
use std::path::{Path, PathBuf};

/// Arguments of `spermsim ssim`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Two images (A B), or one image with --cell/--preset.
    #[arg(num_args = 1..=2, required = true)]
    pub images: Vec<PathBuf>,
    /// Compare a cell file with the image.
    #[arg(long, conflicts_with = "preset")]
    pub cell: Option<PathBuf>,
    /// Compare a preset (id A–O or slug) with the image.
    #[arg(long)]
    pub preset: Option<String>,
    /// Register the second image onto the first (translation, rotation, scale) before comparing.
    #[arg(long)]
    pub register: bool,
    /// Pixel size of the image (µm), for a model comparison; default: from the file.
    #[arg(long)]
    pub pixel_um: Option<f64>,
    /// PSF FWHM of the model (µm).
    #[arg(long, default_value_t = 0.3)]
    pub psf_um: f64,
    /// What the image shows (model comparison).
    #[arg(long, value_enum, default_value = "absorbance")]
    pub mode: ModeArg,
    /// Direction of view of the model.
    #[arg(long, value_enum, default_value = "top")]
    pub view: ViewArg,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Write the local SSIM map with a colour bar (PNG).
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// Write image, model (or second image) and map side by side (PNG).
    #[arg(long)]
    pub figure: Option<PathBuf>,
    /// Replace --map/--figure even when spermsim did not write them.
    #[arg(long)]
    pub force: bool,
}

fn check_paths(args: &Args) -> Result<(Option<OutputFile>, Option<OutputFile>)> {
    let map = args
        .map
        .as_deref()
        .map(|p| OutputFile::prepare(p, args.force))
        .transpose()?;
    let fig = args
        .figure
        .as_deref()
        .map(|p| OutputFile::prepare(p, args.force))
        .transpose()?;
    if let (Some(a), Some(b)) = (&args.map, &args.figure) {
        if a == b {
            return Err(anyhow!(
                "--map and --figure name the same file {}",
                a.display()
            ));
        }
    }
    Ok((map, fig))
}

fn lib(path: &Path) -> impl Fn(spermsim::Error) -> anyhow::Error + '_ {
    move |e| anyhow!("{}: {e}", path.display())
}

/// Run `spermsim ssim`.
pub fn run(args: &Args) -> Result<()> {
    let (map_out, fig_out) = check_paths(args)?;
    let model = args.cell.is_some() || args.preset.is_some();
    match (model, args.images.len()) {
        (true, 1) => compare_model(args, map_out, fig_out),
        (true, _) => Err(anyhow!(
            "with --cell or --preset give one image, not {}",
            args.images.len()
        )),
        (false, 2) => compare_images(args, map_out, fig_out),
        (false, n) => Err(anyhow!(
            "give two images, or one image with --cell/--preset (got {n})"
        )),
    }
}

fn write_outputs(
    map_out: Option<OutputFile>,
    fig_out: Option<OutputFile>,
    s: &Ssim,
    left: (&str, &Gray),
    right: (&str, &Gray),
    caption: &str,
) -> Result<()> {
    let Some(map) = s.map.as_ref() else {
        return Ok(());
    };
    if let Some(out) = map_out {
        let (w, h, rgb) = figure(
            &[Panel::ssim_map("local SSIM", map, s.width, s.height)],
            caption,
        );
        write_rgb_png(out, w, h, &rgb)?;
    }
    if let Some(out) = fig_out {
        let (w, h, rgb) = figure(
            &[
                Panel::gray(left.0, left.1),
                Panel::gray(right.0, right.1),
                Panel::ssim_map("local SSIM", map, s.width, s.height),
            ],
            caption,
        );
        write_rgb_png(out, w, h, &rgb)?;
    }
    Ok(())
}

fn compare_images(
    args: &Args,
    map_out: Option<OutputFile>,
    fig_out: Option<OutputFile>,
) -> Result<()> {
    let (pa, pb) = (&args.images[0], &args.images[1]);
    let a = read_image(pa)?;
    let b = read_image(pb)?;
    let want_map = map_out.is_some() || fig_out.is_some();
    let (b_img, reg) = if args.register {
        a.gray
            .check_has_structure("the first image")
            .map_err(lib(pa))?;
        b.gray
            .check_has_structure("the second image")
            .map_err(lib(pb))?;
        let r = register(&a.gray, &b.gray, true, false).map_err(|e| anyhow!("{e}"))?;
        let mut w = r.warped.clone();
        w.bits = a.gray.bits;
        (w, Some(r))
    } else {
        (b.gray.clone(), None)
    };
    let s = ssim(&a.gray, &b_img, want_map)
        .map_err(|e| anyhow!("{} and {}: {e}", pa.display(), pb.display()))?;
    let caption = format!("mean SSIM {:.4}", s.mean);
    write_outputs(
        map_out,
        fig_out,
        &s,
        ("first", &a.gray),
        ("second", &b_img),
        &caption,
    )?;
    if args.json {
        let mut j = serde_json::json!({
            "a": pa.display().to_string(),
            "b": pb.display().to_string(),
            "width": s.width,
            "height": s.height,
            "bits": a.gray.bits,
            "ssim": s.mean,
            "window": {"sigma_px": 1.5, "size": 11, "k1": 0.01, "k2": 0.03,
                       "mean_over": format!("the map cropped by {WINDOW_RADIUS} px on each side")},
        });
        if let Some(r) = &reg {
            j["registration"] = serde_json::json!({
                "shift_px": [r.transform.centre_to.0 - r.transform.centre_from.0,
                             r.transform.centre_to.1 - r.transform.centre_from.1],
                "rotation_deg": r.transform.angle.to_degrees(),
                "scale": r.transform.scale,
            });
        }
        crate::stdout::print(&(serde_json::to_string_pretty(&j)? + "\n"))
    } else {
        let extra = reg.map_or(String::new(), |r| {
            format!(
                " (after registering: rotation {:.2}°, scale {:.4})",
                r.transform.angle.to_degrees(),
                r.transform.scale
            )
        });
        crate::stdout::print(&format!(
            "SSIM {:.6} ({}×{}, {}-bit){extra}\n",
            s.mean,
            s.width,
            s.height,
            a.gray.bits.unwrap_or(8)
        ))
    }
}

/// Dilate a mask by a square of radius `r`.
fn dilate(mask: &[bool], w: usize, h: usize, r: usize) -> Vec<bool> {
    let mut rows = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            let (a, b) = (x.saturating_sub(r), (x + r).min(w - 1));
            rows[y * w + x] = mask[y * w + a..=y * w + b].iter().any(|&m| m);
        }
    }
    let mut out = vec![false; w * h];
    for y in 0..h {
        let (a, b) = (y.saturating_sub(r), (y + r).min(h - 1));
        for x in 0..w {
            out[y * w + x] = (a..=b).any(|yy| rows[yy * w + x]);
        }
    }
    out
}

fn compare_model(
    args: &Args,
    map_out: Option<OutputFile>,
    fig_out: Option<OutputFile>,
) -> Result<()> {
    let path = &args.images[0];
    let cell = cell_from_args(args.preset.as_deref(), args.cell.as_deref())?;
    if let Some(p) = args.pixel_um {
        if !(p.is_finite() && p > 0.0) {
            return Err(anyhow!("--pixel-um {p}: must be a positive number"));
        }
    }
    let img = read_image(path)?;
    img.gray
        .check_has_structure("the image")
        .map_err(lib(path))?;
    let pixel_um = args.pixel_um.or(img.pixel_um);
    let opts = RenderOptions {
        view: args.view.into(),
        part: PartSelection::Cell,
        mode: args.mode.into(),
        pixel_m: pixel_um.unwrap_or(0.1) * 1e-6,
        psf_fwhm_m: args.psf_um * 1e-6,
        supersample: 4,
        resolution: 16,
    };
    opts.validate().map_err(|e| anyhow!("{e}"))?;
    let geom =
        CellGeometry::build(&cell, None, &MeshOptions::default()).map_err(|e| anyhow!("{e}"))?;
    let (w, h, cam) = frame(&geom, &opts, 0.0, false).map_err(|e| anyhow!("{e}"))?;
    let rendered = render_geometry(&geom, &opts, &cam, w, h).map_err(|e| anyhow!("{e}"))?;
    let reg = register(&img.gray, &rendered.image, pixel_um.is_none(), true)
        .map_err(|e| anyhow!("{}: {e}", path.display()))?;
    let (iw, ih) = (img.gray.width, img.gray.height);
    let warp_mask = |m: &[bool]| {
        let g = Gray {
            width: w,
            height: h,
            pixels: m.iter().map(|&b| if b { 1.0 } else { 0.0 }).collect(),
            bits: None,
        };
        let wm = warp(&g, &reg.transform, iw, ih, 0.0);
        let m: Vec<bool> = wm.pixels.iter().map(|&v| v >= 0.5).collect();
        dilate(&m, iw, ih, WINDOW_RADIUS)
    };
    let head = warp_mask(&rendered.head_mask);
    let tail = warp_mask(&rendered.tail_mask);
    let s = ssim(&img.gray, &reg.warped, true).map_err(lib(path))?;
    let head_ssim = s.mean_over(&head);
    let tail_ssim = s.mean_over(&tail);
    let t = &reg.transform;
    let scale_um = pixel_um.unwrap_or(0.1 / t.scale);
    let fmt =
        |v: Option<f64>| v.map_or("none (not in the image)".to_string(), |v| format!("{v:.4}"));
    let caption = format!(
        "{}: head SSIM {}, tail SSIM {}, whole {:.4}",
        cell.name,
        fmt(head_ssim),
        fmt(tail_ssim),
        s.mean
    );
    write_outputs(
        map_out,
        fig_out,
        &s,
        ("image", &img.gray),
        ("model", &reg.warped),
        &caption,
    )?;
    if args.json {
        let j = serde_json::json!({
            "image": path.display().to_string(),
            "cell": cell.name,
            "ssim_head": head_ssim,
            "ssim_tail": tail_ssim,
            "ssim_whole": s.mean,
            "head_pixels": head.iter().filter(|&&b| b).count(),
            "tail_pixels": tail.iter().filter(|&&b| b).count(),
            "pixel_um": scale_um,
            "pixel_um_from": if args.pixel_um.is_some() { "--pixel-um" } else if img.pixel_um.is_some() { "file" } else { "registered scale" },
            "registration": {
                "head_centroid_px": [t.centre_to.0 + (cam.origin_px.0 - t.centre_from.0) * t.scale * t.angle.cos() + (cam.origin_px.1 - t.centre_from.1) * t.scale * t.angle.sin(),
                                     t.centre_to.1 - (cam.origin_px.0 - t.centre_from.0) * t.scale * t.angle.sin() + (cam.origin_px.1 - t.centre_from.1) * t.scale * t.angle.cos()],
                "rotation_deg": t.angle.to_degrees(),
                "scale": t.scale,
            },
        });
        crate::stdout::print(&(serde_json::to_string_pretty(&j)? + "\n"))
    } else {
        crate::stdout::print(&format!(
            "{}\nregistered: rotation {:.2}°, scale {:.4}, pixel {:.4} µm ({})\n",
            caption,
            t.angle.to_degrees(),
            t.scale,
            scale_um,
            if args.pixel_um.is_some() {
                "--pixel-um"
            } else if img.pixel_um.is_some() {
                "from the file"
            } else {
                "from the registered scale"
            }
        ))
    }
}
