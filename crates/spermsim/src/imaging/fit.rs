//! Fit a head to a micrograph: the length, width, acrosome fraction, neck offset and
//! orientation whose rendered model has the largest SSIM with the image.
//!
//! The model is the template cell (the normal cell unless given) with its head's length L and
//! width W replaced; the outline keeps the template's taper (tip and rear radii in the same
//! ratio to the untapered ellipse's end radius (W/2)²/(L/2)) and its thickness-to-width ratio
//! (the thickness is not seen face-on). The acrosome's volume fraction is fitted, the
//! membrane's kept, the nucleus takes the rest. The neck offset is the lateral distance of the
//! head's long axis (through the neck) from the middle of its width:
//! (w₊ − w₋)/2 = (W/2)(1 − a)/(1 + a) with a = `asymmetry_y`; a cell lying on its other face is
//! the mirror image (a > 1 on the parameter's log scale, written back as 1/a, mirrored).
//!
//! Objective, over a square window of the image around the cell (fixed from the image moments
//! before the search, so the objective does not jump), the model rendered at the image's pixel
//! size with the stated PSF and mapped onto the image's values by the least-squares gain and
//! offset: by default the Gaussian likelihood of the pixels (the residual sum of squares, the
//! maximum-likelihood estimate under white noise), or 1 − SSIM ([`Objective`]). The SSIM is
//! biased under noise: its contrast term rewards a model whose variance matches the noisy
//! image's, and at SNR 10 it makes heads 3–5 % too long; the likelihood does not
//! (docs/images.md). The SSIM of the best model is reported either way. Search: argmin's
//! Nelder–Mead over (ln L, ln W, f_acrosome, ln a, θ, x, y) from the moments' start (both
//! senses of the axis are tried), restarted once from its best point with a fresh simplex.
//!
//! Uncertainty: the Gauss–Newton covariance σ̂²(JᵀJ)⁻¹ of the least-squares problem at the
//! optimum, J the model's derivatives (central differences) with respect to the parameters and
//! the gain and offset, σ̂² the residual variance. It assumes white pixel noise; noise
//! correlated between pixels (a blurred camera) makes it an underestimate.
//!
//! Category: WHO laboratory manual, 5th ed. (2010), normal head: length 3.7–4.7 µm, width
//! 2.5–3.2 µm, length/width 1.3–1.8; we add asymmetry a ≥ 0.8. A head outside is named as the
//! nearest head preset B–G by (ln L, ln W, a) distance, e.g. "small head (E)".

use super::register::{gain_offset, moments, nelder_mead};
use super::render::{render_geometry, Camera, Mode, PartSelection, RenderOptions, View};
use super::ssim::ssim_unchecked;
use super::Gray;
use crate::error::{Error, Result};
use crate::geometry::{CellGeometry, HeadProfile, Part, PartKind};
use crate::morphology::{presets, CellParams};
use glam::DVec3;
use serde::Serialize;

/// WHO normal head length (µm).
pub const WHO_LENGTH_UM: (f64, f64) = (3.7, 4.7);
/// WHO normal head width (µm).
pub const WHO_WIDTH_UM: (f64, f64) = (2.5, 3.2);
/// WHO normal length / width.
pub const WHO_RATIO: (f64, f64) = (1.3, 1.8);
/// WHO normal acrosome area (% of the head's area; reported, not used for the category:
/// the model's acrosome is a volume fraction).
pub const WHO_ACROSOME_AREA_PERCENT: (f64, f64) = (40.0, 70.0);
/// Smallest `asymmetry_y` still called symmetric.
pub const SYMMETRIC_ASYMMETRY: f64 = 0.8;

/// How to fit.
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// Pixel size (m).
    pub pixel_m: f64,
    /// PSF FWHM (m) of the microscope.
    pub psf_fwhm_m: f64,
    /// What the image shows (absorbance: brightfield; thickness: a projection).
    pub mode: Mode,
    /// The cell whose tail, thickness ratio, taper and membrane fraction the fit keeps.
    pub template: CellParams,
    /// Nelder–Mead iterations per run (two runs).
    pub max_iters: u64,
    /// Mesh resolution of the model.
    pub resolution: usize,
    /// Sub-pixel samples per side.
    pub supersample: usize,
    /// What the search optimises.
    pub objective: Objective,
}

/// What [`fit_head`] optimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Objective {
    /// The Gaussian likelihood of the pixels (least squares after the gain and offset): the
    /// maximum-likelihood estimate under white noise. The default.
    Likelihood,
    /// 1 − SSIM. Biased under noise: the SSIM's contrast term rewards a model whose local
    /// variance matches the noisy image's, so heads come out too large (docs/images.md).
    Ssim,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            pixel_m: 0.1e-6,
            psf_fwhm_m: 0.3e-6,
            mode: Mode::Absorbance,
            template: CellParams::normal(),
            max_iters: 400,
            resolution: 10,
            supersample: 2,
            objective: Objective::Likelihood,
        }
    }
}

/// A value and its standard uncertainty.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Measure {
    /// Value.
    pub value: f64,
    /// Standard uncertainty (1σ).
    pub sd: f64,
}

/// WHO head measurements.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WhoHead {
    /// Head length (µm).
    pub length_um: Measure,
    /// Head width (µm).
    pub width_um: Measure,
    /// Length / width.
    pub ratio: Measure,
    /// Projected head area (µm²).
    pub area_um2: Measure,
    /// Acrosome's share of the projected head area (%).
    pub acrosome_area_percent: Measure,
    /// Lateral offset of the neck from the middle of the head's width (µm; + towards the
    /// wider flank seen).
    pub neck_offset_um: Measure,
    /// Inside the WHO normal ranges of length, width and ratio and symmetric.
    pub normal: bool,
    /// "normal (A)" or the nearest preset's category and id, e.g. "small head (E)".
    pub category: String,
}

/// Result of [`fit_head`].
#[derive(Debug, Clone, PartialEq)]
pub struct HeadFit {
    /// The complete fitted cell (the template with the fitted head).
    pub cell: CellParams,
    /// WHO measurements with uncertainties.
    pub who: WhoHead,
    /// Acrosome volume fraction.
    pub acrosome_fraction: Measure,
    /// Orientation of the head's axis (rear → tip) in the image (rad, counter-clockwise as
    /// seen, 0 = pointing right).
    pub angle_rad: Measure,
    /// The cell lies on its other face (seen mirrored).
    pub mirrored: bool,
    /// Head centroid in the image (column, row).
    pub centre_px: (f64, f64),
    /// SSIM of the image and the (gain-matched) model in the fitting window.
    pub ssim: f64,
    /// The window (x0, y0, width, height) in the image.
    pub window: (usize, usize, usize, usize),
    /// The model in the window, gain-matched to the image.
    pub model: Gray,
    /// Nelder–Mead iterations of both runs.
    pub iterations: u64,
}

/// The head's three shells (membrane, nucleus, acrosome) in the body frame.
pub fn head_geometry(cell: &CellParams, resolution: usize) -> Result<CellGeometry> {
    let profile = HeadProfile::new(&cell.head)?;
    let c = profile.centroid();
    let mut head = profile.mesh(resolution);
    let (mut nucleus, mut acrosome) = profile.inner_shells(
        cell.head.nucleus_fraction,
        cell.head.acrosome_fraction,
        resolution.max(4),
    )?;
    for m in [&mut head, &mut nucleus, &mut acrosome] {
        m.map_vertices(|v| v - c);
    }
    let part = |name: &str, kind, mesh| Part {
        name: name.into(),
        kind,
        density: cell.density.head_kg_m3,
        mesh,
    };
    Ok(CellGeometry {
        parts: vec![
            part("head", PartKind::Head, head),
            part("nucleus", PartKind::Nucleus, nucleus),
            part("acrosome", PartKind::Acrosome, acrosome),
        ],
        base: DVec3::ZERO,
    })
}

/// Fitted quantities in physical form.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Params {
    length_um: f64,
    width_um: f64,
    acrosome: f64,
    /// `asymmetry_y` on a log scale extended past 1 by mirroring.
    asym_signed: f64,
    angle: f64,
    x: f64,
    y: f64,
}

impl Params {
    fn from_vec(p: &[f64]) -> Self {
        Params {
            length_um: p[0].exp(),
            width_um: p[1].exp(),
            acrosome: p[2],
            asym_signed: p[3].exp(),
            angle: p[4],
            x: p[5],
            y: p[6],
        }
    }
    fn to_vec(self) -> Vec<f64> {
        vec![
            self.length_um.ln(),
            self.width_um.ln(),
            self.acrosome,
            self.asym_signed.ln(),
            self.angle,
            self.x,
            self.y,
        ]
    }
    fn asymmetry(&self) -> (f64, bool) {
        if self.asym_signed <= 1.0 {
            (self.asym_signed, false)
        } else {
            (1.0 / self.asym_signed, true)
        }
    }
}

/// The template with a head of length `l`, width `w`, acrosome fraction `fa`, asymmetry `a`.
fn cell_with(template: &CellParams, l: f64, w: f64, fa: f64, a: f64) -> CellParams {
    let mut c = template.clone();
    let h0 = &template.head;
    let e0 = (0.5 * h0.width_um).powi(2) / (0.5 * h0.length_um);
    let e = (0.5 * w).powi(2) / (0.5 * l);
    c.head.tip_radius_um = h0.tip_radius_um / e0 * e;
    c.head.base_radius_um = h0.base_radius_um / e0 * e;
    c.head.thickness_um = h0.thickness_um / h0.width_um * w;
    c.head.length_um = l;
    c.head.width_um = w;
    c.head.asymmetry_y = a;
    c.head.acrosome_fraction = fa;
    c.head.nucleus_fraction = 1.0 - h0.membrane_fraction - fa;
    c
}

struct Problem<'a> {
    roi: Gray,
    /// Σ (pixel − mean)² of the window.
    roi_ss: f64,
    x0: usize,
    y0: usize,
    opts: &'a FitOptions,
    render: RenderOptions,
}

impl Problem<'_> {
    fn cell(&self, p: &Params) -> Option<CellParams> {
        let (a, _) = p.asymmetry();
        if !(0.05..=0.8).contains(&p.acrosome) || a < 0.2 {
            return None;
        }
        let c = cell_with(&self.opts.template, p.length_um, p.width_um, p.acrosome, a);
        c.validate().ok()?;
        Some(c)
    }

    /// The raw model in the window (None for an invalid head).
    fn model(&self, p: &Params) -> Option<(super::render::Rendered, CellParams)> {
        let c = self.cell(p)?;
        let g = head_geometry(&c, self.opts.resolution).ok()?;
        let (_, mirror) = p.asymmetry();
        let cam = Camera {
            angle: p.angle,
            mirror,
            origin_px: (p.x - self.x0 as f64, p.y - self.y0 as f64),
        };
        let r = render_geometry(&g, &self.render, &cam, self.roi.width, self.roi.height).ok()?;
        Some((r, c))
    }

    fn cost(&self, v: &[f64]) -> f64 {
        let p = Params::from_vec(v);
        let Some((r, _)) = self.model(&p) else {
            return 2.0;
        };
        let (a, b) = gain_offset(&r.image.pixels, &self.roi.pixels);
        let c = match self.opts.objective {
            Objective::Ssim => {
                let m = Gray {
                    pixels: r.image.pixels.iter().map(|v| a * v + b).collect(),
                    ..r.image
                };
                1.0 - ssim_unchecked(&self.roi, &m, false).mean
            }
            Objective::Likelihood => {
                // Residual variance over the image's variance (1 for a flat model).
                let rss: f64 = r
                    .image
                    .pixels
                    .iter()
                    .zip(&self.roi.pixels)
                    .map(|(m, t)| (t - (a * m + b)).powi(2))
                    .sum();
                rss / self.roi_ss
            }
        };
        if c.is_finite() {
            c
        } else {
            2.0
        }
    }
}

/// Fit a head to `image` (module docs).
pub fn fit_head(image: &Gray, opts: &FitOptions) -> Result<HeadFit> {
    image.check_has_structure("the image")?;
    super::check_dimensions(image.width, image.height)?;
    let render = RenderOptions {
        view: View::Top,
        part: PartSelection::Head,
        mode: opts.mode,
        pixel_m: opts.pixel_m,
        psf_fwhm_m: opts.psf_fwhm_m,
        supersample: opts.supersample,
        resolution: opts.resolution,
    };
    render.validate()?;
    opts.template.validate()?;
    let m = moments(image)?;
    let px_um = opts.pixel_m * 1e6;
    // A uniform ellipse of semi-axes A, B has standard deviations A/2, B/2.
    let l0 = (4.0 * m.sd_major * px_um).max(0.5);
    let w0 = (4.0 * m.sd_minor * px_um).max(0.3).min(l0);
    if m.count < 9 {
        return Err(Error::Unsupported(
            "the image shows no head: fewer than 9 pixels stand out from the background".into(),
        ));
    }
    let half = (1.2 * l0 / px_um + 3.0 * render.psf_sigma_px() + 8.0).ceil() as isize;
    let x0 = (m.centre.0.round() as isize - half).max(0) as usize;
    let y0 = (m.centre.1.round() as isize - half).max(0) as usize;
    let x1 = ((m.centre.0.round() as isize + half) as usize).min(image.width - 1);
    let y1 = ((m.centre.1.round() as isize + half) as usize).min(image.height - 1);
    let (rw, rh) = (x1 + 1 - x0, y1 + 1 - y0);
    super::check_dimensions(rw, rh)?;
    let mut roi = Vec::with_capacity(rw * rh);
    for y in y0..=y1 {
        roi.extend_from_slice(&image.pixels[y * image.width + x0..y * image.width + x1 + 1]);
    }
    let roi = Gray {
        width: rw,
        height: rh,
        pixels: roi,
        bits: image.bits,
    };
    roi.check_has_structure("the window around the head")?;
    let mean = roi.pixels.iter().sum::<f64>() / roi.pixels.len() as f64;
    let roi_ss = roi.pixels.iter().map(|v| (v - mean).powi(2)).sum::<f64>();
    let prob = Problem {
        roi_ss,
        roi,
        x0,
        y0,
        opts,
        render,
    };
    let start = |angle: f64| Params {
        length_um: l0,
        width_um: w0,
        acrosome: opts.template.head.acrosome_fraction,
        asym_signed: 1.0,
        angle,
        x: m.centre.0,
        y: m.centre.1,
    };
    let cost = |v: &[f64]| prob.cost(v);
    let steps = [0.08, 0.08, 0.08, 0.25, 0.15, 1.0, 1.0];
    let tol = 1e-6;
    let mut best: Option<(Vec<f64>, f64, u64)> = None;
    for angle in [m.angle, m.angle + std::f64::consts::PI] {
        let r = nelder_mead(
            cost,
            &start(angle).to_vec(),
            &steps,
            opts.max_iters / 2,
            tol,
        )?;
        if best.as_ref().is_none_or(|b| r.1 < b.1) {
            best = Some(r);
        }
    }
    let (p1, _, it1) = best.expect("two starts");
    let half_steps: Vec<f64> = steps.iter().map(|s| 0.5 * s).collect();
    let (pbest, _, it2) = nelder_mead(cost, &p1, &half_steps, opts.max_iters, tol)?;
    let p = Params::from_vec(&pbest);
    let (rendered, cell) = prob.model(&p).ok_or_else(|| Error::Numerical {
        method: "fit-head".into(),
        why: "the best head is not a valid cell".into(),
    })?;
    let (ga, gb) = gain_offset(&rendered.image.pixels, &prob.roi.pixels);
    let model = Gray {
        pixels: rendered
            .image
            .pixels
            .iter()
            .map(|v| (ga * v + gb).clamp(0.0, 1.0))
            .collect(),
        bits: image.bits,
        ..rendered.image.clone()
    };

    // Gauss–Newton covariance of (L, W, f_a, a_signed, θ, x, y, gain, offset).
    let base = rendered.image.pixels.clone();
    let n = base.len();
    let phys = [
        p.length_um,
        p.width_um,
        p.acrosome,
        p.asym_signed,
        p.angle,
        p.x,
        p.y,
    ];
    let hsteps = [
        0.01 * p.length_um,
        0.01 * p.width_um,
        0.01,
        0.02,
        0.01,
        0.1,
        0.1,
    ];
    let to_params = |q: &[f64; 7]| Params {
        length_um: q[0],
        width_um: q[1],
        acrosome: q[2],
        asym_signed: q[3],
        angle: q[4],
        x: q[5],
        y: q[6],
    };
    let np = 9;
    let mut jac = vec![vec![0.0; n]; np];
    for k in 0..7 {
        let mut qp = phys;
        let mut qm = phys;
        qp[k] += hsteps[k];
        qm[k] -= hsteps[k];
        let (rp, rm) = (prob.model(&to_params(&qp)), prob.model(&to_params(&qm)));
        let (col, span) = match (rp, rm) {
            (Some((a, _)), Some((b, _))) => (
                a.image
                    .pixels
                    .iter()
                    .zip(&b.image.pixels)
                    .map(|(x, y)| x - y)
                    .collect::<Vec<_>>(),
                2.0 * hsteps[k],
            ),
            (Some((a, _)), None) => (
                a.image
                    .pixels
                    .iter()
                    .zip(&base)
                    .map(|(x, y)| x - y)
                    .collect(),
                hsteps[k],
            ),
            (None, Some((b, _))) => (
                base.iter()
                    .zip(&b.image.pixels)
                    .map(|(x, y)| x - y)
                    .collect(),
                hsteps[k],
            ),
            (None, None) => (vec![0.0; n], 1.0),
        };
        jac[k] = col.iter().map(|d| ga * d / span).collect();
    }
    jac[7] = base.clone();
    jac[8] = vec![1.0; n];
    let rss: f64 = base
        .iter()
        .zip(&prob.roi.pixels)
        .map(|(m, t)| (t - (ga * m + gb)).powi(2))
        .sum();
    let sigma2 = rss / (n.saturating_sub(np)).max(1) as f64;
    let mut jtj = vec![vec![0.0; np]; np];
    for i in 0..np {
        for j in i..np {
            let s: f64 = jac[i].iter().zip(&jac[j]).map(|(a, b)| a * b).sum();
            jtj[i][j] = s;
            jtj[j][i] = s;
        }
    }
    let cov = invert(jtj).map(|m| {
        m.into_iter()
            .map(|r| r.into_iter().map(|v| v * sigma2).collect::<Vec<_>>())
            .collect::<Vec<_>>()
    });
    let var = |i: usize| cov.as_ref().map_or(f64::NAN, |c| c[i][i].max(0.0));
    let covij = |i: usize, j: usize| cov.as_ref().map_or(f64::NAN, |c| c[i][j]);
    let (l, w) = (p.length_um, p.width_um);
    let (a, mirrored) = p.asymmetry();
    let ratio = l / w;
    let ratio_sd = ratio
        * (var(0) / (l * l) + var(1) / (w * w) - 2.0 * covij(0, 1) / (l * w))
            .max(0.0)
            .sqrt();
    // Areas from the model's silhouettes (px²).
    let area_px = rendered.head_mask.iter().filter(|&&b| b).count() as f64;
    let px2 = px_um * px_um;
    let area = area_px * px2;
    let area_sd = area
        * (var(0) / (l * l) + var(1) / (w * w) + 2.0 * covij(0, 1) / (l * w))
            .max(0.0)
            .sqrt();
    let acro_pct = acrosome_area_percent(&cell, opts, &render)?;
    let dfa = 0.02;
    let acro_slope = {
        let up = cell_with(&opts.template, l, w, (p.acrosome + dfa).min(0.8), a);
        let dn = cell_with(&opts.template, l, w, (p.acrosome - dfa).max(0.05), a);
        match (
            acrosome_area_percent(&up, opts, &render),
            acrosome_area_percent(&dn, opts, &render),
        ) {
            (Ok(u), Ok(d)) => {
                (u - d) / ((p.acrosome + dfa).min(0.8) - (p.acrosome - dfa).max(0.05))
            }
            _ => 0.0,
        }
    };
    // Neck offset (W/2)(1 − a)/(1 + a); its derivative in a_signed via a.
    let offset = |a: f64| 0.5 * w * (1.0 - a) / (1.0 + a);
    let neck = offset(a);
    let da_ds = if mirrored { -a * a } else { 1.0 };
    let dneck_da = -w / (1.0 + a).powi(2);
    let neck_sd = ((dneck_da * da_ds).powi(2) * var(3) + (neck / w).powi(2) * var(1)).sqrt();
    let normal = (WHO_LENGTH_UM.0..=WHO_LENGTH_UM.1).contains(&l)
        && (WHO_WIDTH_UM.0..=WHO_WIDTH_UM.1).contains(&w)
        && (WHO_RATIO.0..=WHO_RATIO.1).contains(&ratio)
        && a >= SYMMETRIC_ASYMMETRY;
    let category = classify(l, w, a, normal);
    let mut cell = cell;
    cell.name = "fitted".into();
    Ok(HeadFit {
        who: WhoHead {
            length_um: Measure {
                value: l,
                sd: var(0).sqrt(),
            },
            width_um: Measure {
                value: w,
                sd: var(1).sqrt(),
            },
            ratio: Measure {
                value: ratio,
                sd: ratio_sd,
            },
            area_um2: Measure {
                value: area,
                sd: area_sd,
            },
            acrosome_area_percent: Measure {
                value: acro_pct,
                sd: (acro_slope * var(2).sqrt()).abs(),
            },
            neck_offset_um: Measure {
                value: neck,
                sd: neck_sd,
            },
            normal,
            category,
        },
        cell,
        acrosome_fraction: Measure {
            value: p.acrosome,
            sd: var(2).sqrt(),
        },
        angle_rad: Measure {
            value: p.angle,
            sd: var(4).sqrt(),
        },
        mirrored,
        centre_px: (p.x, p.y),
        ssim: ssim_unchecked(&prob.roi, &model, false).mean,
        window: (x0, y0, rw, rh),
        model,
        iterations: it1 + it2,
    })
}

/// The acrosome's share (%) of the head's projected area seen from the top.
fn acrosome_area_percent(
    cell: &CellParams,
    opts: &FitOptions,
    render: &RenderOptions,
) -> Result<f64> {
    let g = head_geometry(cell, opts.resolution)?;
    let acro = CellGeometry {
        parts: vec![Part {
            kind: PartKind::Head,
            ..g.parts[2].clone()
        }],
        base: DVec3::ZERO,
    };
    let ro = RenderOptions {
        psf_fwhm_m: 0.0,
        mode: Mode::Thickness,
        supersample: 4,
        ..*render
    };
    let (w, h, cam) = super::render::frame(&g, &ro, 0.0, false)?;
    let head = render_geometry(&g, &ro, &cam, w, h)?;
    let a = render_geometry(&acro, &ro, &cam, w, h)?;
    let count = |m: &[bool]| m.iter().filter(|&&b| b).count() as f64;
    Ok(100.0 * count(&a.head_mask) / count(&head.head_mask).max(1.0))
}

/// "normal (A)" when `normal`, else the nearest head preset B–G (module docs).
pub fn classify(length_um: f64, width_um: f64, asymmetry: f64, normal: bool) -> String {
    let all = presets();
    if normal {
        let a = &all[0];
        return format!("{} ({})", a.category, a.id);
    }
    all.iter()
        .filter(|p| ('B'..='G').contains(&p.id))
        .map(|p| {
            let h = &p.cell.head;
            let d = ((length_um / h.length_um).ln() / 0.1).powi(2)
                + ((width_um / h.width_um).ln() / 0.1).powi(2)
                + ((asymmetry - h.asymmetry_y) / 0.2).powi(2);
            (d, p)
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, p)| format!("{} ({})", p.category, p.id))
        .expect("presets B–G exist")
}

/// Inverse of a small symmetric positive matrix by Gauss–Jordan with partial pivoting; `None`
/// when singular.
fn invert(mut a: Vec<Vec<f64>>) -> Option<Vec<Vec<f64>>> {
    let n = a.len();
    let mut inv: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
        .collect();
    for c in 0..n {
        let piv = (c..n).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[piv][c].abs() < 1e-300 {
            return None;
        }
        a.swap(c, piv);
        inv.swap(c, piv);
        let d = a[c][c];
        for j in 0..n {
            a[c][j] /= d;
            inv[c][j] /= d;
        }
        for r in 0..n {
            if r != c {
                let f = a[r][c];
                if f != 0.0 {
                    for j in 0..n {
                        a[r][j] -= f * a[c][j];
                        inv[r][j] -= f * inv[c][j];
                    }
                }
            }
        }
    }
    Some(inv)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classification_names_the_nearest_preset() {
        assert_eq!(classify(4.2, 2.85, 1.0, true), "normal (A)");
        assert_eq!(classify(2.1, 1.43, 1.0, false), "small head (E)");
        assert_eq!(classify(6.2, 4.3, 1.0, false), "large head (B)");
        assert_eq!(
            classify(4.2, 2.85, 0.6, false),
            "asymmetrical & triangular head (G)"
        );
    }

    #[test]
    fn the_fitted_cell_keeps_the_template_taper_and_is_valid() {
        let t = CellParams::normal();
        let c = cell_with(&t, 2.1, 1.425, 0.284, 1.0);
        c.validate().unwrap();
        let e = presets()[4].cell.clone();
        assert!((c.head.tip_radius_um - e.head.tip_radius_um).abs() < 0.01);
        assert!((c.head.thickness_um - e.head.thickness_um).abs() < 1e-9);
    }

    #[test]
    fn inverse_of_a_small_matrix() {
        let a = vec![vec![4.0, 1.0], vec![1.0, 3.0]];
        let i = invert(a).unwrap();
        assert!((i[0][0] - 3.0 / 11.0).abs() < 1e-15 && (i[0][1] + 1.0 / 11.0).abs() < 1e-15);
    }
}
