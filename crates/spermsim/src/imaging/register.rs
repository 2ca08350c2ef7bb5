//! Registration: the similarity transform (translation, rotation, optionally scale) that lays
//! one image onto another, and the Nelder–Mead minimiser the fitting shares.
//!
//! Start: image moments of the cell's contrast against its background (the median of the
//! border pixels), after a 1-pixel blur and a threshold at 20 % of the largest contrast so that
//! noise does not weigh in: the centroid gives the translation, the principal axis the rotation
//! (both senses are tried, an axis has no direction), and the ratio of the second moments the
//! scale. The search keeps the scale within a factor 1.5 of the moments' and the shift within a
//! quarter of the image: beyond, a cell shrunk to a dot on a uniform background can outscore
//! the true pose against a noisy image, because uniform windows agree perfectly. Refinement: argmin's Nelder–Mead on 1 − SSIM of the fixed image and the warped
//! (bilinear) moving one, optionally after the least-squares gain and offset that map the
//! moving image's values onto the fixed one's (a model's intensities are in arbitrary units).

use super::ssim::ssim_unchecked;
use super::{gaussian_blur, warp, Gray, Similarity};
use crate::error::{Error, Result};
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;

/// Moments of an image's contrast against its background.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moments {
    /// Centroid (column, row).
    pub centre: (f64, f64),
    /// Principal axis (rad, counter-clockwise as seen; defined modulo π).
    pub angle: f64,
    /// Standard deviation along the principal axis (px).
    pub sd_major: f64,
    /// Standard deviation across it (px).
    pub sd_minor: f64,
    /// Background (median of the border).
    pub background: f64,
    /// Pixels in the thresholded mask.
    pub count: usize,
}

/// [`Moments`] of the thresholded mask of `img` (module docs).
pub fn moments(img: &Gray) -> Result<Moments> {
    let bg = img.border_median();
    let b = gaussian_blur(img, 1.0);
    let contrast: Vec<f64> = b.pixels.iter().map(|v| (v - bg).abs()).collect();
    let max = contrast.iter().copied().fold(0.0, f64::max);
    if max <= 0.0 {
        return Err(Error::Unsupported(
            "the image has no contrast against its border: no cell to find".into(),
        ));
    }
    let thr = 0.2 * max;
    let (mut n, mut sx, mut sy) = (0usize, 0.0, 0.0);
    for (i, &c) in contrast.iter().enumerate() {
        if c > thr {
            n += 1;
            sx += (i % img.width) as f64;
            sy += (i / img.width) as f64;
        }
    }
    let (cx, cy) = (sx / n as f64, sy / n as f64);
    let (mut xx, mut yy, mut xy) = (0.0, 0.0, 0.0);
    for (i, &c) in contrast.iter().enumerate() {
        if c > thr {
            let dx = (i % img.width) as f64 - cx;
            let dy = (i / img.width) as f64 - cy;
            xx += dx * dx;
            yy += dy * dy;
            xy += dx * dy;
        }
    }
    let (xx, yy, xy) = (xx / n as f64, yy / n as f64, xy / n as f64);
    let tr = xx + yy;
    let det = xx * yy - xy * xy;
    let disc = (0.25 * tr * tr - det).max(0.0).sqrt();
    let (l1, l2) = (0.5 * tr + disc, (0.5 * tr - disc).max(0.0));
    // Direction (cos θ, sin θ) in (column, row); rows run down, so as seen it is −θ.
    let theta = 0.5 * (2.0 * xy).atan2(xx - yy);
    Ok(Moments {
        centre: (cx, cy),
        angle: -theta,
        sd_major: l1.sqrt(),
        sd_minor: l2.sqrt(),
        background: bg,
        count: n,
    })
}

/// Least-squares gain a and offset b with `target ≈ a·model + b`.
pub fn gain_offset(model: &[f64], target: &[f64]) -> (f64, f64) {
    let n = model.len() as f64;
    let mm = model.iter().sum::<f64>() / n;
    let mt = target.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (m, t) in model.iter().zip(target) {
        sxy += (m - mm) * (t - mt);
        sxx += (m - mm) * (m - mm);
    }
    let a = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    (a, mt - a * mm)
}

/// `model` mapped by [`gain_offset`] onto `target`'s values, clamped to [0, 1].
pub fn matched(model: &Gray, target: &Gray) -> Gray {
    let (a, b) = gain_offset(&model.pixels, &target.pixels);
    Gray {
        pixels: model
            .pixels
            .iter()
            .map(|m| (a * m + b).clamp(0.0, 1.0))
            .collect(),
        bits: target.bits,
        ..model.clone()
    }
}

struct Closure<F: Fn(&[f64]) -> f64>(F);

impl<F: Fn(&[f64]) -> f64> CostFunction for Closure<F> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, p: &Self::Param) -> std::result::Result<f64, argmin::core::Error> {
        Ok((self.0)(p))
    }
}

/// Minimise `f` by argmin's Nelder–Mead from `x0`, the initial simplex `x0` and `x0 + steps[i]·eᵢ`,
/// until the costs of the simplex' vertices have a standard deviation below `tol` or after
/// `max_iters`. Returns the best point, its cost and the iterations.
pub fn nelder_mead(
    f: impl Fn(&[f64]) -> f64,
    x0: &[f64],
    steps: &[f64],
    max_iters: u64,
    tol: f64,
) -> Result<(Vec<f64>, f64, u64)> {
    let mut simplex = vec![x0.to_vec()];
    for (i, s) in steps.iter().enumerate() {
        let mut v = x0.to_vec();
        v[i] += s;
        simplex.push(v);
    }
    let fail = |e: argmin::core::Error| Error::Numerical {
        method: "Nelder–Mead".into(),
        why: e.to_string(),
    };
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(tol)
        .map_err(fail)?;
    let res = Executor::new(Closure(f), solver)
        .configure(|s| s.max_iters(max_iters))
        .run()
        .map_err(fail)?;
    let st = res.state();
    let best = st
        .get_best_param()
        .cloned()
        .ok_or_else(|| Error::Numerical {
            method: "Nelder–Mead".into(),
            why: "no point evaluated".into(),
        })?;
    Ok((best, st.get_best_cost(), st.get_iter()))
}

/// A registration's result.
#[derive(Debug, Clone, PartialEq)]
pub struct Registration {
    /// Moving → fixed.
    pub transform: Similarity,
    /// The moving image on the fixed image's grid (gain-matched when asked).
    pub warped: Gray,
    /// Mean SSIM of the fixed image and `warped` over the pixels both images cover.
    pub ssim: f64,
    /// Nelder–Mead iterations.
    pub iterations: u64,
}

/// Register `moving` onto `fixed` (module docs); `scale` lets the scale vary, `match_gain`
/// fits gain and offset.
pub fn register(
    fixed: &Gray,
    moving: &Gray,
    scale: bool,
    match_gain: bool,
) -> Result<Registration> {
    fixed.check_has_structure("the image")?;
    moving.check_has_structure("the image to register")?;
    let mf = moments(fixed)?;
    let mm = moments(moving)?;
    let s0 = if scale {
        (mf.sd_major / mm.sd_major).max(1e-3)
    } else {
        1.0
    };
    let outside = mm.background;
    let make = |p: &[f64]| Similarity {
        centre_from: mm.centre,
        centre_to: (mf.centre.0 + p[0], mf.centre.1 + p[1]),
        angle: p[2],
        scale: if scale { s0 * p[3].exp() } else { 1.0 },
    };
    let render = |p: &[f64]| {
        let w = warp(moving, &make(p), fixed.width, fixed.height, outside);
        if match_gain {
            matched(&w, fixed)
        } else {
            w
        }
    };
    // Fixed pixels whose source lies inside the moving image.
    let covered = |p: &[f64]| -> Vec<bool> {
        let t = make(p);
        (0..fixed.width * fixed.height)
            .map(|i| {
                let (x, y) = t.inverse((i % fixed.width) as f64, (i / fixed.width) as f64);
                x >= 0.0
                    && y >= 0.0
                    && x <= (moving.width - 1) as f64
                    && y <= (moving.height - 1) as f64
            })
            .collect()
    };
    let r0 = super::ssim::WINDOW_RADIUS;
    let interior: Vec<bool> = (0..fixed.width * fixed.height)
        .map(|i| {
            let (x, y) = (i % fixed.width, i / fixed.width);
            x >= r0 && y >= r0 && x + r0 < fixed.width && y + r0 < fixed.height
        })
        .collect();
    let n_interior = interior.iter().filter(|&&b| b).count();
    // The moments' scale is trusted within a factor 1.5 and the shift within a quarter of the
    // image: outside, shrinking the cell to a dot on a uniform background can score well
    // against a noisy image (uniform windows agree perfectly).
    let reach = 0.25 * fixed.width.max(fixed.height) as f64;
    let cost = |p: &[f64]| {
        if (scale && p[3].abs() > 1.5f64.ln()) || p[0].hypot(p[1]) > reach {
            return 2.0;
        }
        let mask: Vec<bool> = covered(p)
            .iter()
            .zip(&interior)
            .map(|(&a, &b)| a && b)
            .collect();
        if mask.iter().filter(|&&b| b).count() * 2 < n_interior {
            return 2.0;
        }
        let s = ssim_unchecked(fixed, &render(p), true);
        1.0 - s.mean_over(&mask).unwrap_or(-1.0)
    };
    let a0 = mf.angle - mm.angle;
    let mut best: Option<(Vec<f64>, f64, u64)> = None;
    for a in [a0, a0 + std::f64::consts::PI] {
        let mut x0 = vec![0.0, 0.0, a];
        let mut steps = vec![1.0, 1.0, 0.1];
        if scale {
            x0.push(0.0);
            steps.push(0.05);
        }
        let r = nelder_mead(cost, &x0, &steps, 150, 1e-7)?;
        if best.as_ref().is_none_or(|b| r.1 < b.1) {
            best = Some(r);
        }
    }
    let (p, c, it) = best.expect("two starts");
    let warped = render(&p);
    Ok(Registration {
        transform: make(&p),
        warped,
        ssim: 1.0 - c,
        iterations: it,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blob(w: usize, h: usize, cx: f64, cy: f64, angle: f64, egg: f64) -> Gray {
        let (s, c) = angle.sin_cos();
        let px = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f64 - cx, (i / w) as f64 - cy);
                // Axis (c, −s) as seen counter-clockwise; an egg: wider towards +u.
                let u = c * x - s * y;
                let v = s * x + c * y;
                let r2 = (u / 12.0).powi(2) + (v / (5.0 + egg * u)).powi(2);
                0.1 + 0.8 * (-r2).exp()
            })
            .collect();
        Gray::new(w, h, px, Some(8)).unwrap()
    }

    #[test]
    fn moments_find_centre_and_axis() {
        let m = moments(&blob(80, 70, 41.0, 30.5, 0.5, 0.0)).unwrap();
        assert!((m.centre.0 - 41.0).abs() < 1.5 && (m.centre.1 - 30.5).abs() < 1.5);
        let d = (m.angle - 0.5).rem_euclid(std::f64::consts::PI);
        assert!(d.min(std::f64::consts::PI - d) < 0.05, "{}", m.angle);
    }

    #[test]
    fn registration_recovers_a_rotation_and_shift() {
        let fixed = blob(80, 70, 44.0, 33.0, 0.9, 0.15);
        let moving = blob(80, 70, 38.0, 36.0, -0.3, 0.15);
        let r = register(&fixed, &moving, false, false).unwrap();
        assert!(r.ssim > 0.99, "{}", r.ssim);
        let d = (r.transform.angle - 1.2).rem_euclid(2.0 * std::f64::consts::PI);
        assert!(
            d.min(2.0 * std::f64::consts::PI - d) < 0.03,
            "{}",
            r.transform.angle
        );
    }

    #[test]
    fn gain_and_offset_are_exact_for_a_linear_map() {
        let m = [0.0, 0.2, 0.5, 0.9];
        let t: Vec<f64> = m.iter().map(|v| 0.7 - 0.5 * v).collect();
        let (a, b) = gain_offset(&m, &t);
        assert!((a + 0.5).abs() < 1e-12 && (b - 0.7).abs() < 1e-12);
    }
}
