//! Image files for `render`, `ssim` and `fit-head`: PNG and TIFF in, PNG out, and the
//! figures of SSIM maps.
//!
//! Reading: the file is read whole through [`read_bounded`] (a regular file of at most
//! [`spermsim::limits::DATA_FILE_BYTES`]); its format is recognised from its first bytes, and
//! its dimensions are read from the header and checked ([`spermsim::imaging::check_dimensions`])
//! before anything is decoded, so a small file claiming a huge image costs nothing. 8- and
//! 16-bit grayscale is taken as it is; RGB(A) is converted to luma with the Rec. 709 weights
//! Y = 0.2126 R + 0.7152 G + 0.0722 B on the stored values (no linearisation: a camera's
//! gamma-encoded values, as the SSIM papers compare them); alpha is dropped. Floating-point
//! samples are refused (their range is unknown).
//!
//! Pixel size, in this order: the `spermsim:pixel_um` tEXt chunk that `render` writes; a PNG's
//! pHYs chunk in pixels per metre; a TIFF's XResolution with ResolutionUnit inch or centimetre,
//! or with no unit and an ImageJ description saying `unit=micron` (ImageJ stores pixels per
//! µm that way).
//!
//! Writing: grayscale PNG of 8 or 16 bit with the pixel size in pHYs (pixels per metre,
//! rounded) and exactly in a tEXt chunk, and `Software = spermsim` (which lets
//! [`OutputFile`] replace it later).

use crate::export::output_dir::OutputFile;
use crate::input::read_bounded;
use anyhow::{anyhow, Context, Result};
use spermsim::imaging::{check_dimensions, Gray};
use std::io::Cursor;
use std::path::Path;

/// Keyword of the tEXt chunk holding the pixel size (µm).
pub const PIXEL_TEXT_KEY: &str = "spermsim:pixel_um";

/// An image read from a file.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The pixels, values in [0, 1].
    pub gray: Gray,
    /// Pixel size from the file's metadata (µm).
    pub pixel_um: Option<f64>,
    /// Was colour converted to luma.
    pub from_colour: bool,
}

/// Read a PNG or TIFF (module docs).
pub fn read_image(path: &Path) -> Result<Loaded> {
    let bytes = read_bounded(path, "image", &spermsim::limits::DATA_FILE_BYTES)?;
    let shown = path.display();
    if bytes.is_empty() {
        return Err(anyhow!("image {shown}: the file is empty"));
    }
    let reader = image::ImageReader::new(Cursor::new(&bytes))
        .with_guessed_format()
        .with_context(|| format!("image {shown}"))?;
    let format = match reader.format() {
        Some(f @ (image::ImageFormat::Png | image::ImageFormat::Tiff)) => f,
        Some(f) => {
            return Err(anyhow!(
                "image {shown}: {f:?} is not supported; use PNG or TIFF"
            ))
        }
        None => return Err(anyhow!("image {shown}: not a PNG or TIFF image")),
    };
    let (w, h) = reader
        .into_dimensions()
        .map_err(|e| anyhow!("image {shown}: cannot read its header: {e}"))?;
    check_dimensions(w as usize, h as usize).map_err(|e| anyhow!("image {shown}: {e}"))?;
    let mut reader = image::ImageReader::with_format(Cursor::new(&bytes), format);
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(w);
    limits.max_image_height = Some(h);
    limits.max_alloc = Some(1 << 30);
    reader.limits(limits);
    let img = reader
        .decode()
        .map_err(|e| anyhow!("image {shown}: cannot decode: {e}"))?;
    let (width, height) = (img.width() as usize, img.height() as usize);
    use image::DynamicImage as D;
    let luma = |r: f64, g: f64, b: f64| 0.2126 * r + 0.7152 * g + 0.0722 * b;
    let (pixels, bits, from_colour): (Vec<f64>, u8, bool) = match &img {
        D::ImageLuma8(b) => (
            b.pixels().map(|p| p.0[0] as f64 / 255.0).collect(),
            8,
            false,
        ),
        D::ImageLumaA8(b) => (
            b.pixels().map(|p| p.0[0] as f64 / 255.0).collect(),
            8,
            false,
        ),
        D::ImageLuma16(b) => (
            b.pixels().map(|p| p.0[0] as f64 / 65535.0).collect(),
            16,
            false,
        ),
        D::ImageLumaA16(b) => (
            b.pixels().map(|p| p.0[0] as f64 / 65535.0).collect(),
            16,
            false,
        ),
        D::ImageRgb8(b) => (
            b.pixels()
                .map(|p| luma(p.0[0] as f64, p.0[1] as f64, p.0[2] as f64) / 255.0)
                .collect(),
            8,
            true,
        ),
        D::ImageRgba8(b) => (
            b.pixels()
                .map(|p| luma(p.0[0] as f64, p.0[1] as f64, p.0[2] as f64) / 255.0)
                .collect(),
            8,
            true,
        ),
        D::ImageRgb16(b) => (
            b.pixels()
                .map(|p| luma(p.0[0] as f64, p.0[1] as f64, p.0[2] as f64) / 65535.0)
                .collect(),
            16,
            true,
        ),
        D::ImageRgba16(b) => (
            b.pixels()
                .map(|p| luma(p.0[0] as f64, p.0[1] as f64, p.0[2] as f64) / 65535.0)
                .collect(),
            16,
            true,
        ),
        other => {
            return Err(anyhow!(
                "image {shown}: {:?} samples are not supported; use 8- or 16-bit gray or RGB",
                other.color()
            ))
        }
    };
    let gray =
        Gray::new(width, height, pixels, Some(bits)).map_err(|e| anyhow!("image {shown}: {e}"))?;
    let pixel_um = match format {
        image::ImageFormat::Png => png_pixel_um(&bytes),
        _ => tiff_pixel_um(&bytes),
    }
    .filter(|p| p.is_finite() && *p > 0.0);
    Ok(Loaded {
        gray,
        pixel_um,
        from_colour,
    })
}

fn png_pixel_um(bytes: &[u8]) -> Option<f64> {
    let dec = png::Decoder::new(Cursor::new(bytes));
    let reader = dec.read_info().ok()?;
    let info = reader.info();
    if let Some(t) = info
        .uncompressed_latin1_text
        .iter()
        .find(|t| t.keyword == PIXEL_TEXT_KEY)
    {
        if let Ok(v) = t.text.trim().parse::<f64>() {
            return Some(v);
        }
    }
    let d = info.pixel_dims?;
    (d.unit == png::Unit::Meter && d.xppu > 0).then(|| 1e6 / d.xppu as f64)
}

fn tiff_pixel_um(bytes: &[u8]) -> Option<f64> {
    use tiff::decoder::ifd::Value;
    use tiff::tags::Tag;
    let mut dec = tiff::decoder::Decoder::new(Cursor::new(bytes)).ok()?;
    let xres = match dec.find_tag(Tag::XResolution).ok()?? {
        Value::Rational(n, d) if d > 0 => n as f64 / d as f64,
        Value::Float(v) => v as f64,
        Value::Double(v) => v,
        _ => return None,
    };
    if xres <= 0.0 {
        return None;
    }
    let unit = dec
        .find_tag_unsigned::<u16>(Tag::ResolutionUnit)
        .ok()
        .flatten()
        .unwrap_or(2);
    match unit {
        2 => Some(25_400.0 / xres),
        3 => Some(10_000.0 / xres),
        _ => {
            let desc = match dec.find_tag(Tag::ImageDescription).ok()?? {
                Value::Ascii(s) => s,
                _ => return None,
            };
            let micron = desc.lines().any(|l| {
                matches!(
                    l.trim(),
                    "unit=micron" | "unit=um" | "unit=µm" | "unit=\\u00B5m"
                )
            });
            micron.then(|| 1.0 / xres)
        }
    }
}

/// Quantise to `bits` (8 or 16) and write a grayscale PNG through `out` (module docs).
pub fn write_png(out: OutputFile, img: &Gray, bits: u8, pixel_um: Option<f64>) -> Result<()> {
    let top = if bits == 16 { 65535.0 } else { 255.0 };
    let data: Vec<u8> = if bits == 16 {
        img.pixels
            .iter()
            .flat_map(|v| ((v.clamp(0.0, 1.0) * top).round() as u16).to_be_bytes())
            .collect()
    } else {
        img.pixels
            .iter()
            .map(|v| (v.clamp(0.0, 1.0) * top).round() as u8)
            .collect()
    };
    write_png_raw(
        out,
        img.width as u32,
        img.height as u32,
        png::ColorType::Grayscale,
        if bits == 16 {
            png::BitDepth::Sixteen
        } else {
            png::BitDepth::Eight
        },
        &data,
        pixel_um,
    )
}

/// Write an 8-bit RGB PNG (a figure).
pub fn write_rgb_png(out: OutputFile, width: u32, height: u32, rgb: &[u8]) -> Result<()> {
    write_png_raw(
        out,
        width,
        height,
        png::ColorType::Rgb,
        png::BitDepth::Eight,
        rgb,
        None,
    )
}

fn write_png_raw(
    out: OutputFile,
    width: u32,
    height: u32,
    color: png::ColorType,
    depth: png::BitDepth,
    data: &[u8],
    pixel_um: Option<f64>,
) -> Result<()> {
    let shown = out.path().display().to_string();
    out.write(|w| {
        let mut enc = png::Encoder::new(w, width, height);
        enc.set_color(color);
        enc.set_depth(depth);
        enc.add_text_chunk("Software".into(), "spermsim".into())
            .map_err(|e| anyhow!("{shown}: {e}"))?;
        if let Some(p) = pixel_um {
            enc.set_pixel_dims(Some(png::PixelDimensions {
                xppu: (1e6 / p).round() as u32,
                yppu: (1e6 / p).round() as u32,
                unit: png::Unit::Meter,
            }));
            enc.add_text_chunk(PIXEL_TEXT_KEY.into(), format!("{p}"))
                .map_err(|e| anyhow!("{shown}: {e}"))?;
        }
        let mut wr = enc
            .write_header()
            .map_err(|e| anyhow!("cannot write {shown}: {e}"))?;
        wr.write_image_data(data)
            .map_err(|e| anyhow!("cannot write {shown}: {e}"))?;
        wr.finish()
            .map_err(|e| anyhow!("cannot write {shown}: {e}"))?;
        Ok(())
    })
}

/// A panel of a figure: a title and an RGB raster.
pub struct Panel {
    /// Title above the panel.
    pub title: String,
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// RGB bytes.
    pub rgb: Vec<u8>,
}

impl Panel {
    /// A grayscale image as a panel.
    pub fn gray(title: &str, img: &Gray) -> Panel {
        let rgb = img
            .pixels
            .iter()
            .flat_map(|v| {
                let b = (v.clamp(0.0, 1.0) * 255.0).round() as u8;
                [b, b, b]
            })
            .collect();
        Panel {
            title: title.into(),
            width: img.width,
            height: img.height,
            rgb,
        }
    }

    /// An SSIM map as a panel, coloured by viridis over [0, 1] (negative values as 0).
    pub fn ssim_map(title: &str, map: &[f64], width: usize, height: usize) -> Panel {
        let rgb = map
            .iter()
            .flat_map(|&v| crate::plot::sequential(v))
            .collect();
        Panel {
            title: title.into(),
            width,
            height,
            rgb,
        }
    }
}

/// Compose panels side by side (each scaled up by the same integer factor to at least 256
/// pixels tall), a title above each, and a colour bar for the SSIM map at the right (0 … 1,
/// viridis) with ticks 0, 0.25, 0.5, 0.75, 1. Returns (width, height, RGB).
pub fn figure(panels: &[Panel], caption: &str) -> (u32, u32, Vec<u8>) {
    let tallest = panels.iter().map(|p| p.height).max().unwrap_or(1);
    let widest = panels.iter().map(|p| p.width).max().unwrap_or(1);
    let zoom = (256 / tallest).clamp(1, 16).min((600 / widest).max(1));
    let (pad, title_h, caption_h, bar_w, bar_labels) =
        (16usize, 28usize, 28usize, 18usize, 44usize);
    let inner_h = tallest * zoom;
    let width =
        pad + panels.iter().map(|p| p.width * zoom + pad).sum::<usize>() + bar_w + bar_labels + pad;
    let height = pad + title_h + inner_h + caption_h + pad;
    let mut buf = vec![255u8; width * height * 3];
    let mut x0 = pad;
    for p in panels {
        let y0 = pad + title_h;
        for y in 0..p.height * zoom {
            for x in 0..p.width * zoom {
                let s = ((y / zoom) * p.width + x / zoom) * 3;
                let d = ((y0 + y) * width + x0 + x) * 3;
                buf[d..d + 3].copy_from_slice(&p.rgb[s..s + 3]);
            }
        }
        text(
            &mut buf,
            width,
            height,
            x0 as f32,
            (pad + 20) as f32,
            &p.title,
            16.0,
        );
        x0 += p.width * zoom + pad;
    }
    // Colour bar.
    let (bx, by) = (x0, pad + title_h);
    for y in 0..inner_h {
        let t = 1.0 - y as f64 / (inner_h.max(2) - 1) as f64;
        let c = crate::plot::sequential(t);
        for x in 0..bar_w {
            let d = ((by + y) * width + bx + x) * 3;
            buf[d..d + 3].copy_from_slice(&c);
        }
    }
    for k in 0..=4 {
        let t = k as f64 / 4.0;
        let y = by as f64 + (1.0 - t) * (inner_h as f64 - 1.0);
        text(
            &mut buf,
            width,
            height,
            (bx + bar_w + 4) as f32,
            (y + 5.0) as f32,
            &format!("{t:.2}"),
            13.0,
        );
    }
    text(
        &mut buf,
        width,
        height,
        bx as f32,
        (pad + 20) as f32,
        "SSIM",
        14.0,
    );
    text(
        &mut buf,
        width,
        height,
        pad as f32,
        (pad + title_h + inner_h + 20) as f32,
        caption,
        14.0,
    );
    (width as u32, height as u32, buf)
}

/// Draw `s` in black with its baseline at (x, y), DejaVu Sans of `size` px; clipped to the canvas.
fn text(buf: &mut [u8], w: usize, h: usize, x: f32, y: f32, s: &str, size: f32) {
    use ab_glyph::{Font, FontRef, PxScale, ScaleFont};
    let Ok(font) = FontRef::try_from_slice(dejavu::sans::regular()) else {
        return;
    };
    let scaled = font.as_scaled(PxScale::from(size));
    let mut pen = x;
    let mut prev = None;
    for ch in s.chars() {
        let id = font.glyph_id(ch);
        if let Some(p) = prev {
            pen += scaled.kern(p, id);
        }
        let glyph = id.with_scale_and_position(PxScale::from(size), ab_glyph::point(pen, y));
        pen += scaled.h_advance(id);
        prev = Some(id);
        if let Some(o) = font.outline_glyph(glyph) {
            let b = o.px_bounds();
            o.draw(|gx, gy, c| {
                let px = b.min.x as i64 + gx as i64;
                let py = b.min.y as i64 + gy as i64;
                if px >= 0 && py >= 0 && (px as usize) < w && (py as usize) < h {
                    let d = (py as usize * w + px as usize) * 3;
                    for v in &mut buf[d..d + 3] {
                        *v = (*v as f32 * (1.0 - c)).round() as u8;
                    }
                }
            });
        }
    }
}
