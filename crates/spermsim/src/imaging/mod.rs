//! Cells as a microscope sees them: render a cell's meshes to an image, compare two images by
//! the structural similarity index (SSIM), register a model to an image, and fit a head's
//! size and shape to a micrograph.
//!
//! The paper checks its geometric models against optical images of real cells with SSIM (§2,
//! global 91.1 % for the head, 89.7 % for the tail, with local maps). This module makes that
//! check reproducible and turns it around: given an image, find the head that best explains it.
//!
//! Everything here is a pure function on in-memory images ([`Gray`]: values in [0, 1], row
//! major); the command-line front end decodes and encodes files. docs/images.md states the
//! renderer, the SSIM definition, the registration and the fit.
//!
//! - [`render`]: projected thickness or brightfield absorbance of the closed surface meshes of
//!   [`crate::geometry::CellGeometry`], rasterised per triangle and blurred by a Gaussian PSF.
//! - [`ssim`]: Wang, Bovik, Sheikh & Simoncelli (2004) with a Gaussian window, separable and
//!   parallel over rows; the border handling of scikit-image (mean over the map cropped by the
//!   window radius).
//! - [`register`]: a similarity transform (translation, rotation, optional scale) of one image
//!   onto another, from image moments refined by Nelder–Mead on the SSIM.
//! - [`fit`]: the head's length, width, acrosome fraction, neck offset and orientation that
//!   best explain the image (the pixels' likelihood by default, or the SSIM) through the rendered
//!   model (argmin's Nelder–Mead), its WHO measurements with uncertainties, and the nearest
//!   preset category.

pub mod fit;
pub mod register;
pub mod render;
pub mod ssim;

use crate::error::{Error, Result};
use crate::limits;
use rayon::prelude::*;

/// A grayscale image: `width × height` values in [0, 1], row major (row 0 at the top).
///
/// Values are the stored integer divided by the largest one (255 for 8 bit, 65 535 for 16 bit),
/// so the SSIM's data range L is 1 for every bit depth; `bits` keeps the depth so that images of
/// different depth are not compared by mistake.
#[derive(Debug, Clone, PartialEq)]
pub struct Gray {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// `width × height` values in [0, 1].
    pub pixels: Vec<f64>,
    /// Bit depth of the integers the values came from (8 or 16), or `None` for a computed image.
    pub bits: Option<u8>,
}

impl Gray {
    /// An image from its values; checks the size against [`limits::IMAGE_PIXELS`] and that the
    /// values are finite.
    pub fn new(width: usize, height: usize, pixels: Vec<f64>, bits: Option<u8>) -> Result<Self> {
        check_dimensions(width, height)?;
        if pixels.len() != width * height {
            return Err(Error::param(
                "image",
                format!("{width}×{height}"),
                format!("has {} values, not {}", pixels.len(), width * height),
            ));
        }
        if let Some(i) = pixels.iter().position(|v| !v.is_finite()) {
            return Err(Error::param(
                "image",
                format!("{width}×{height}"),
                format!(
                    "pixel ({}, {}) is not finite",
                    i % width.max(1),
                    i / width.max(1)
                ),
            ));
        }
        Ok(Gray {
            width,
            height,
            pixels,
            bits,
        })
    }

    /// A uniform image.
    pub fn filled(width: usize, height: usize, value: f64) -> Self {
        Gray {
            width,
            height,
            pixels: vec![value; width * height],
            bits: None,
        }
    }

    /// The value at column `x`, row `y`.
    pub fn at(&self, x: usize, y: usize) -> f64 {
        self.pixels[y * self.width + x]
    }

    /// Bilinear sample at a continuous position (pixel centres at integers); `outside` beyond
    /// the image.
    pub fn sample(&self, x: f64, y: f64, outside: f64) -> f64 {
        if !(x > -1.0 && y > -1.0 && x < self.width as f64 && y < self.height as f64) {
            return outside;
        }
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (x0, y0) = (x0 as isize, y0 as isize);
        let get = |xi: isize, yi: isize| {
            if xi < 0 || yi < 0 || xi >= self.width as isize || yi >= self.height as isize {
                outside
            } else {
                self.pixels[yi as usize * self.width + xi as usize]
            }
        };
        let top = get(x0, y0) * (1.0 - fx) + get(x0 + 1, y0) * fx;
        let bottom = get(x0, y0 + 1) * (1.0 - fx) + get(x0 + 1, y0 + 1) * fx;
        top * (1.0 - fy) + bottom * fy
    }

    /// Smallest and largest value.
    pub fn range(&self) -> (f64, f64) {
        self.pixels
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            })
    }

    /// Median of the pixels on the image's border (the background of a centred cell).
    pub fn border_median(&self) -> f64 {
        let (w, h) = (self.width, self.height);
        let mut v: Vec<f64> = Vec::with_capacity(2 * (w + h));
        for x in 0..w {
            v.push(self.at(x, 0));
            v.push(self.at(x, h - 1));
        }
        for y in 0..h {
            v.push(self.at(0, y));
            v.push(self.at(w - 1, y));
        }
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    }

    /// Error unless the image varies: a uniform image (all black, say) has no structure, and
    /// the SSIM's structure and contrast terms are then 0/0 regularised only by the constants.
    pub fn check_has_structure(&self, what: &str) -> Result<()> {
        let (lo, hi) = self.range();
        if hi - lo <= 0.0 {
            return Err(Error::Unsupported(format!(
                "{what} is uniform (every pixel {lo}): an image without structure has no SSIM \
                 (its contrast and structure terms are undefined)"
            )));
        }
        Ok(())
    }
}

/// Check image dimensions against [`limits::IMAGE_PIXELS`], [`limits::MAX_IMAGE_SIDE`] and
/// [`limits::MIN_IMAGE_SIDE`] (call it with the header's dimensions before decoding).
pub fn check_dimensions(width: usize, height: usize) -> Result<()> {
    let dims = format!("{width}×{height}");
    if width < limits::MIN_IMAGE_SIDE || height < limits::MIN_IMAGE_SIDE {
        return Err(Error::param(
            "image",
            dims,
            format!(
                "is smaller than the {0}×{0} SSIM window; images must be at least {0} pixels on each side",
                limits::MIN_IMAGE_SIDE
            ),
        ));
    }
    if width > limits::MAX_IMAGE_SIDE || height > limits::MAX_IMAGE_SIDE {
        return Err(Error::param(
            "image",
            dims,
            format!(
                "has a side longer than the limit of {} pixels",
                limits::MAX_IMAGE_SIDE
            ),
        ));
    }
    limits::IMAGE_PIXELS.check("image", dims, width as f64 * height as f64)
}

/// Normalised 1-D Gaussian weights exp(−k²/2σ²), k = −r … r, as `scipy.ndimage.gaussian_filter`
/// builds them (r = ⌊truncate·σ + 0.5⌋).
pub fn gaussian_kernel(sigma: f64, radius: usize) -> Vec<f64> {
    let r = radius as isize;
    let mut w: Vec<f64> = (-r..=r)
        .map(|k| (-0.5 * (k * k) as f64 / (sigma * sigma)).exp())
        .collect();
    let s: f64 = w.iter().sum();
    w.iter_mut().for_each(|v| *v /= s);
    w
}

/// Index reflected into 0 … n−1 the way `scipy.ndimage`'s mode `reflect` does
/// (d c b a | a b c d | d c b a: the edge pixel repeated).
pub fn reflect_index(i: isize, n: usize) -> usize {
    let n = n as isize;
    if n == 1 {
        return 0;
    }
    let period = 2 * n;
    let mut m = i.rem_euclid(period);
    if m >= n {
        m = period - 1 - m;
    }
    m as usize
}

/// Separable Gaussian blur of standard deviation `sigma_px` (truncated at 4σ), borders
/// reflected; rows in parallel. σ ≤ 0 returns the image unchanged.
pub fn gaussian_blur(img: &Gray, sigma_px: f64) -> Gray {
    if sigma_px <= 0.0 {
        return img.clone();
    }
    let radius = (4.0 * sigma_px + 0.5).floor().max(1.0) as usize;
    let k = gaussian_kernel(sigma_px, radius);
    let (w, h) = (img.width, img.height);
    let r = radius as isize;
    let mut tmp = vec![0.0; w * h];
    tmp.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        let src = &img.pixels[y * w..(y + 1) * w];
        for (x, out) in row.iter_mut().enumerate() {
            let mut s = 0.0;
            for (j, kj) in k.iter().enumerate() {
                s += kj * src[reflect_index(x as isize + j as isize - r, w)];
            }
            *out = s;
        }
    });
    let mut out = vec![0.0; w * h];
    out.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        for (j, kj) in k.iter().enumerate() {
            let yy = reflect_index(y as isize + j as isize - r, h);
            let src = &tmp[yy * w..(yy + 1) * w];
            for (o, s) in row.iter_mut().zip(src) {
                *o += kj * s;
            }
        }
    });
    Gray {
        width: w,
        height: h,
        pixels: out,
        bits: img.bits,
    }
}

/// A similarity transform of the image plane (pixels): a point p of the source maps to
/// `centre_to + scale·R(angle)·(p − centre_from)`, R turning +x towards −y (counter-clockwise
/// as seen, rows running down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Similarity {
    /// Source point that maps to `centre_to`.
    pub centre_from: (f64, f64),
    /// Where it lands.
    pub centre_to: (f64, f64),
    /// Rotation (rad, counter-clockwise as seen).
    pub angle: f64,
    /// Scale factor.
    pub scale: f64,
}

impl Similarity {
    /// Source position of target pixel (x, y).
    pub fn inverse(&self, x: f64, y: f64) -> (f64, f64) {
        let (dx, dy) = (x - self.centre_to.0, y - self.centre_to.1);
        let (s, c) = self.angle.sin_cos();
        // Forward (seen counter-clockwise with rows down): x' = c·u + s·v, y' = −s·u + c·v.
        let u = (c * dx - s * dy) / self.scale;
        let v = (s * dx + c * dy) / self.scale;
        (self.centre_from.0 + u, self.centre_from.1 + v)
    }
}

/// `src` resampled (bilinear) onto a `width × height` grid through `t`; `outside` where the
/// source has no pixel.
pub fn warp(src: &Gray, t: &Similarity, width: usize, height: usize, outside: f64) -> Gray {
    let mut pixels = vec![0.0; width * height];
    pixels
        .par_chunks_mut(width)
        .enumerate()
        .for_each(|(y, row)| {
            for (x, p) in row.iter_mut().enumerate() {
                let (sx, sy) = t.inverse(x as f64, y as f64);
                *p = src.sample(sx, sy, outside);
            }
        });
    Gray {
        width,
        height,
        pixels,
        bits: src.bits,
    }
}

/// Add white Gaussian noise of standard deviation `sd` (values clamped to [0, 1]), from a
/// splitmix64 stream seeded by `seed` and the Box–Muller transform: the same image for the same
/// seed on every machine.
pub fn add_noise(img: &mut Gray, sd: f64, seed: u64) {
    let mut state = seed;
    let mut next = move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        // (0, 1]: never 0, so the logarithm is finite.
        ((z >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    };
    for v in img.pixels.iter_mut() {
        let (u1, u2) = (next(), next());
        let g = (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
        *v = (*v + sd * g).clamp(0.0, 1.0);
    }
}

/// Noise standard deviation for a signal-to-noise ratio: the image's contrast (largest − smallest
/// value) over `snr`.
pub fn noise_sd_for_snr(img: &Gray, snr: f64) -> f64 {
    let (lo, hi) = img.range();
    (hi - lo) / snr
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflect_matches_scipy() {
        // scipy 'reflect' on n = 4: index −1 → 0, −2 → 1, 4 → 3, 5 → 2.
        let got: Vec<usize> = [-2, -1, 0, 3, 4, 5, 9]
            .iter()
            .map(|&i| reflect_index(i, 4))
            .collect();
        assert_eq!(got, vec![1, 0, 0, 3, 3, 2, 1]);
    }

    #[test]
    fn blur_keeps_the_mean_and_a_constant() {
        let mut img = Gray::filled(40, 30, 0.25);
        let b = gaussian_blur(&img, 2.0);
        assert!(b.pixels.iter().all(|v| (v - 0.25).abs() < 1e-15));
        img.pixels[15 * 40 + 20] = 1.0;
        let b = gaussian_blur(&img, 1.5);
        let sum_a: f64 = img.pixels.iter().sum();
        let sum_b: f64 = b.pixels.iter().sum();
        assert!((sum_a - sum_b).abs() < 1e-9, "{sum_a} vs {sum_b}");
    }

    #[test]
    fn similarity_inverse_undoes_the_forward_map() {
        let t = Similarity {
            centre_from: (10.0, 12.0),
            centre_to: (30.0, 20.0),
            angle: 0.7,
            scale: 1.3,
        };
        // A source point one pixel right of centre_from lands at angle 0.7 counter-clockwise.
        let (s, c) = 0.7f64.sin_cos();
        let target = (30.0 + 1.3 * c, 20.0 - 1.3 * s);
        let (x, y) = t.inverse(target.0, target.1);
        assert!((x - 11.0).abs() < 1e-12 && (y - 12.0).abs() < 1e-12);
    }

    #[test]
    fn dimensions_are_checked() {
        assert!(check_dimensions(1, 1).is_err());
        assert!(check_dimensions(11, 11).is_ok());
        assert!(check_dimensions(5000, 5000).is_err());
        assert!(check_dimensions(20_000, 12).is_err());
    }
}
