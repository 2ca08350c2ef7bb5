//! Structural similarity (SSIM) of Wang, Bovik, Sheikh & Simoncelli (2004), "Image quality
//! assessment: from error visibility to structural similarity", IEEE Trans. Image Process.
//! 13(4), 600–612, eq. (13):
//!
//! SSIM(x, y) = (2 μx μy + C₁)(2 σxy + C₂) / ((μx² + μy² + C₁)(σx² + σy² + C₂)),
//!
//! with local means, variances and covariance weighted by a Gaussian window (σ = 1.5 px,
//! truncated to 11 × 11, normalised), C₁ = (K₁L)², C₂ = (K₂L)², K₁ = 0.01, K₂ = 0.03 and L the
//! data range. Images here hold values in [0, 1] (the stored integer over 2ᵇ − 1), so L = 1 for
//! every bit depth b; this is the same SSIM as L = 2ᵇ − 1 on the integers.
//!
//! The variances are the population ones (weights summing to 1, no N/(N−1)), as in the paper.
//! Borders follow scikit-image's `structural_similarity(gaussian_weights=True, sigma=1.5,
//! use_sample_covariance=False, data_range=…)`: the filters reflect the image at its edges
//! (scipy's mode `reflect`) and the mean is taken over the map cropped by the window radius
//! (5 px each side). The recorded values in `crates/spermsim/tests/data/ssim/` check the
//! agreement.
//!
//! Speed: the window is separable, so each of the five filtered quantities (x, y, x², y², xy)
//! costs 2 × 11 products a pixel; blocks of rows run in parallel (rayon), each filtering its
//! rows horizontally into a small buffer and then vertically, so nothing image-sized is
//! allocated besides the optional map. Blocks are summed in order: the same bits on any number
//! of threads.

use super::{gaussian_kernel, reflect_index, Gray};
use crate::error::{Error, Result};
use rayon::prelude::*;

/// K₁ of the paper.
pub const K1: f64 = 0.01;
/// K₂ of the paper.
pub const K2: f64 = 0.03;
/// Standard deviation of the Gaussian window (px).
pub const WINDOW_SIGMA: f64 = 1.5;
/// Radius of the window (px): ⌊3.5σ + 0.5⌋ = 5, an 11 × 11 window (scikit-image's truncate 3.5).
pub const WINDOW_RADIUS: usize = 5;

/// Rows per parallel block.
const BLOCK_ROWS: usize = 32;

/// Result of [`ssim`].
#[derive(Debug, Clone, PartialEq)]
pub struct Ssim {
    /// Mean SSIM over the map cropped by [`WINDOW_RADIUS`] on each side.
    pub mean: f64,
    /// The local SSIM map (same size as the images), if asked for.
    pub map: Option<Vec<f64>>,
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
}

impl Ssim {
    /// Mean of the map over the pixels where `mask` is true (`None` when the mask is empty or
    /// there is no map).
    pub fn mean_over(&self, mask: &[bool]) -> Option<f64> {
        let map = self.map.as_ref()?;
        let (s, n) = map
            .iter()
            .zip(mask)
            .filter(|(_, &m)| m)
            .fold((0.0, 0usize), |(s, n), (v, _)| (s + v, n + 1));
        (n > 0).then(|| s / n as f64)
    }
}

/// Check that two images can be compared: same size, same bit depth, each with structure.
pub fn check_comparable(a: &Gray, b: &Gray) -> Result<()> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(Error::Unsupported(format!(
            "the images differ in size ({}×{} and {}×{}); register them first",
            a.width, a.height, b.width, b.height
        )));
    }
    if let (Some(x), Some(y)) = (a.bits, b.bits) {
        if x != y {
            return Err(Error::Unsupported(format!(
                "the images differ in bit depth ({x} and {y} bit), so their data ranges differ; register them first"
            )));
        }
    }
    super::check_dimensions(a.width, a.height)?;
    a.check_has_structure("the first image")?;
    b.check_has_structure("the second image")
}

/// SSIM of `a` and `b` (module docs), with the local map when `want_map`.
pub fn ssim(a: &Gray, b: &Gray, want_map: bool) -> Result<Ssim> {
    check_comparable(a, b)?;
    Ok(ssim_unchecked(a, b, want_map))
}

/// [`ssim`] without the checks (same size assumed; for the inner loops of registration and
/// fitting, whose images are checked once).
pub fn ssim_unchecked(a: &Gray, b: &Gray, want_map: bool) -> Ssim {
    let (w, h) = (a.width, a.height);
    let k = gaussian_kernel(WINDOW_SIGMA, WINDOW_RADIUS);
    let nblocks = h.div_ceil(BLOCK_ROWS);
    let mut map = want_map.then(|| vec![0.0; w * h]);
    let sums: Vec<f64> = match map.as_mut() {
        Some(m) => m
            .par_chunks_mut(BLOCK_ROWS * w)
            .enumerate()
            .map(|(bi, out)| block(a, b, &k, bi, Some(out)))
            .collect(),
        None => (0..nblocks)
            .into_par_iter()
            .map(|bi| block(a, b, &k, bi, None))
            .collect(),
    };
    let r = WINDOW_RADIUS;
    let n = (w.saturating_sub(2 * r)) * (h.saturating_sub(2 * r));
    let mean = sums.iter().sum::<f64>() / n.max(1) as f64;
    Ssim {
        mean,
        map,
        width: w,
        height: h,
    }
}

/// One block of rows: fills `out` (the block's rows of the map) if given; returns the sum of
/// the SSIM over the block's pixels inside the cropped region.
fn block(a: &Gray, b: &Gray, k: &[f64], bi: usize, mut out: Option<&mut [f64]>) -> f64 {
    let (w, h) = (a.width, a.height);
    let r = WINDOW_RADIUS as isize;
    let y0 = bi * BLOCK_ROWS;
    let y1 = (y0 + BLOCK_ROWS).min(h);
    let rows = y1 - y0 + 2 * WINDOW_RADIUS;
    // Horizontally filtered rows y0 − r … y1 + r of the five quantities.
    let mut hf = vec![0.0; 5 * rows * w];
    let mut pad = vec![0.0; 5 * (w + 2 * WINDOW_RADIUS)];
    let pw = w + 2 * WINDOW_RADIUS;
    for (ri, yy) in (y0 as isize - r..y1 as isize + r).enumerate() {
        let ys = reflect_index(yy, h);
        let ra = &a.pixels[ys * w..(ys + 1) * w];
        let rb = &b.pixels[ys * w..(ys + 1) * w];
        for (i, xx) in (-r..w as isize + r).enumerate() {
            // Reflect only at the edges (the modulo is the slow part).
            let xs = if xx >= 0 && (xx as usize) < w {
                xx as usize
            } else {
                reflect_index(xx, w)
            };
            let (x, y) = (ra[xs], rb[xs]);
            pad[i] = x;
            pad[pw + i] = y;
            pad[2 * pw + i] = x * x;
            pad[3 * pw + i] = y * y;
            pad[4 * pw + i] = x * y;
        }
        for q in 0..5 {
            let src = &pad[q * pw..(q + 1) * pw];
            let dst = &mut hf[(q * rows + ri) * w..(q * rows + ri + 1) * w];
            symmetric_taps(k, |j| &src[j..j + w], dst);
        }
    }
    let c1 = K1 * K1;
    let c2 = K2 * K2;
    let mut v = vec![0.0; 5 * w];
    let rr = WINDOW_RADIUS;
    let mut sum = 0.0;
    for y in y0..y1 {
        for q in 0..5 {
            let dst = &mut v[q * w..(q + 1) * w];
            let base = q * rows + (y - y0);
            symmetric_taps(k, |j| &hf[(base + j) * w..(base + j + 1) * w], dst);
        }
        let inside_row = y >= rr && y + rr < h;
        let mut row_sum = 0.0;
        for x in 0..w {
            let (mx, my) = (v[x], v[w + x]);
            let sxx = v[2 * w + x] - mx * mx;
            let syy = v[3 * w + x] - my * my;
            let sxy = v[4 * w + x] - mx * my;
            let s = ((2.0 * mx * my + c1) * (2.0 * sxy + c2))
                / ((mx * mx + my * my + c1) * (sxx + syy + c2));
            if let Some(o) = out.as_deref_mut() {
                o[(y - y0) * w + x] = s;
            }
            if inside_row && x >= rr && x + rr < w {
                row_sum += s;
            }
        }
        sum += row_sum;
    }
    sum
}

/// `dst[i] = Σⱼ k[j]·src(j)[i]` for a symmetric kernel (k[j] = k[n−1−j]): the mirrored taps
/// are added before they are weighted, 6 products instead of 11 for the 11-tap window.
fn symmetric_taps<'a>(k: &[f64], src: impl Fn(usize) -> &'a [f64], dst: &mut [f64]) {
    let n = k.len();
    let mid = n / 2;
    let centre = src(mid);
    for (d, c) in dst.iter_mut().zip(centre) {
        *d = k[mid] * c;
    }
    for j in 0..mid {
        let (a, b, kj) = (src(j), src(n - 1 - j), k[j]);
        for ((d, x), y) in dst.iter_mut().zip(a).zip(b) {
            *d += kj * (x + y);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pattern(w: usize, h: usize, phase: f64) -> Gray {
        let px = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f64, (i / w) as f64);
                0.5 + 0.4 * (0.3 * x + phase).sin() * (0.2 * y).cos()
            })
            .collect();
        Gray::new(w, h, px, Some(8)).unwrap()
    }

    #[test]
    fn an_image_with_itself_is_exactly_one_and_the_index_is_symmetric() {
        let a = pattern(70, 45, 0.0);
        let b = pattern(70, 45, 0.9);
        let s = ssim(&a, &a, true).unwrap();
        assert_eq!(s.mean, 1.0);
        assert!(s.map.unwrap().iter().all(|&v| v == 1.0));
        let ab = ssim(&a, &b, false).unwrap().mean;
        let ba = ssim(&b, &a, false).unwrap().mean;
        assert_eq!(ab, ba);
        assert!(ab < 0.9, "{ab}");
    }

    #[test]
    fn block_boundaries_do_not_matter() {
        // The sum over blocks equals a direct per-pixel evaluation of eq. (13).
        let a = pattern(23, 71, 0.0);
        let b = pattern(23, 71, 0.4);
        let s = ssim(&a, &b, true).unwrap();
        let k = gaussian_kernel(WINDOW_SIGMA, WINDOW_RADIUS);
        let r = WINDOW_RADIUS as isize;
        let (w, h) = (23usize, 71usize);
        let filt = |f: &dyn Fn(usize) -> f64, x: usize, y: usize| {
            let mut acc = 0.0;
            for (j, kj) in k.iter().enumerate() {
                for (i, ki) in k.iter().enumerate() {
                    let yy = reflect_index(y as isize + j as isize - r, h);
                    let xx = reflect_index(x as isize + i as isize - r, w);
                    acc += kj * ki * f(yy * w + xx);
                }
            }
            acc
        };
        let map = s.map.as_ref().unwrap();
        for &(x, y) in &[(0, 0), (5, 31), (22, 70), (11, 32), (3, 64)] {
            let mx = filt(&|i| a.pixels[i], x, y);
            let my = filt(&|i| b.pixels[i], x, y);
            let sxx = filt(&|i| a.pixels[i] * a.pixels[i], x, y) - mx * mx;
            let syy = filt(&|i| b.pixels[i] * b.pixels[i], x, y) - my * my;
            let sxy = filt(&|i| a.pixels[i] * b.pixels[i], x, y) - mx * my;
            let (c1, c2) = (K1 * K1, K2 * K2);
            let want = ((2.0 * mx * my + c1) * (2.0 * sxy + c2))
                / ((mx * mx + my * my + c1) * (sxx + syy + c2));
            assert!((map[y * w + x] - want).abs() < 1e-12, "({x},{y})");
        }
    }

    #[test]
    fn uniform_and_mismatched_images_are_errors() {
        let a = pattern(30, 30, 0.0);
        let black = Gray::filled(30, 30, 0.0);
        let e = ssim(&a, &black, false).unwrap_err().to_string();
        assert!(e.contains("uniform"), "{e}");
        let b = pattern(31, 30, 0.0);
        assert!(ssim(&a, &b, false)
            .unwrap_err()
            .to_string()
            .contains("size"));
        let mut c = pattern(30, 30, 0.0);
        c.bits = Some(16);
        assert!(ssim(&a, &c, false)
            .unwrap_err()
            .to_string()
            .contains("bit depth"));
    }
}
