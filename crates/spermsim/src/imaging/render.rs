//! A cell as a microscope sees it: the projected thickness of its closed surface meshes, or a
//! brightfield-like transmitted intensity, blurred by a Gaussian point-spread function.
//!
//! Projection. Every part of [`CellGeometry`] is a closed, outward-oriented triangle shell, so
//! along any ray the thickness of material is Σ (depth where the ray leaves) − Σ (depth where
//! it enters). Each triangle is rasterised at the pixel centres of a grid `supersample` times
//! finer than the image and adds ±(its depth there), + for a face turned away from the viewer
//! (the ray leaves), − for one turned towards it; a pixel centre on an edge shared by two
//! triangles counts for exactly one of them (a half-plane tie rule), so every ray crosses an
//! even number of faces and the sum is the exact chord length of the piecewise-planar shell.
//! The fine grid is box-averaged down to the image's pixels.
//!
//! Modes. `thickness`: the projected thickness of the outer shells (head, midpiece, principal
//! and terminal piece), scaled so that the thickest pixel is 1 (the scale is returned).
//! `absorbance`: Beer–Lambert, I = I₀·exp(−κ t − κₙ tₙ − κₐ tₐ) with t the outer thickness,
//! tₙ and tₐ the nucleus' and acrosome's thickness, κ = [`KAPPA_CELL_PER_UM`],
//! κₙ = [`KAPPA_NUCLEUS_PER_UM`], κₐ = [`KAPPA_ACROSOME_PER_UM`], I₀ = [`BRIGHTFIELD_LEVEL`]:
//! a dark head whose chromatin-stained nucleus is darker than the acrosome, on a bright
//! background, as in a stained smear under brightfield.
//!
//! Blur. The intensity (or thickness) is convolved with a Gaussian whose full width at half
//! maximum is `psf_fwhm_m` (σ = FWHM / 2√(2 ln 2)), borders reflected.
//!
//! Views: `top` looks down −z onto the head's flat x–y face (tip to the right, +y up); `side`
//! looks along +y onto the narrow x–z side (+z up); `front` looks along −x at the tip (+y right,
//! +z up).

use super::{gaussian_blur, Gray};
use crate::error::{Error, Result};
use crate::geometry::{CellGeometry, MeshOptions, PartKind, TriMesh};
use crate::limits;
use crate::morphology::CellParams;
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Attenuation of the cell's material (per µm of outer thickness).
pub const KAPPA_CELL_PER_UM: f64 = 0.25;
/// Extra attenuation of the stained nucleus (per µm of nucleus thickness).
pub const KAPPA_NUCLEUS_PER_UM: f64 = 0.5;
/// Extra attenuation of the acrosome (per µm): none, so the acrosome shows lighter.
pub const KAPPA_ACROSOME_PER_UM: f64 = 0.0;
/// Background intensity of the brightfield mode (fraction of the range; below 1 so that noise
/// on the background does not clip).
pub const BRIGHTFIELD_LEVEL: f64 = 0.9;

/// Full width at half maximum over σ of a Gaussian: 2√(2 ln 2).
pub const FWHM_PER_SIGMA: f64 = 2.354_820_045_030_949;

/// Direction of view.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum View {
    /// Onto the head's flat x–y face.
    Top,
    /// Onto the narrow x–z side.
    Side,
    /// Along the long axis, at the tip.
    Front,
}

/// Which parts are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PartSelection {
    /// Head (membrane, nucleus, acrosome).
    Head,
    /// Midpiece, principal and terminal piece.
    Tail,
    /// Everything.
    Cell,
}

/// What a pixel shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Projected thickness, thickest pixel = 1.
    Thickness,
    /// Brightfield transmitted intensity (Beer–Lambert).
    Absorbance,
}

/// How to render.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderOptions {
    /// Direction of view.
    pub view: View,
    /// Parts drawn.
    pub part: PartSelection,
    /// Thickness or absorbance.
    pub mode: Mode,
    /// Pixel size (m).
    pub pixel_m: f64,
    /// FWHM of the Gaussian PSF (m); 0 for none.
    pub psf_fwhm_m: f64,
    /// Sub-pixel samples per pixel side (1 … 8).
    pub supersample: usize,
    /// Mesh resolution (see [`MeshOptions::resolution`]).
    pub resolution: usize,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            view: View::Top,
            part: PartSelection::Cell,
            mode: Mode::Absorbance,
            pixel_m: 0.1e-6,
            psf_fwhm_m: 0.3e-6,
            supersample: 4,
            resolution: 16,
        }
    }
}

impl RenderOptions {
    /// Check the options (names are the command line's).
    pub fn validate(&self) -> Result<()> {
        let um = self.pixel_m * 1e6;
        if !(um.is_finite() && (1e-3..=100.0).contains(&um)) {
            return Err(Error::param(
                "--pixel-um",
                um,
                "must lie in [0.001, 100] µm",
            ));
        }
        let psf = self.psf_fwhm_m * 1e6;
        if !(psf.is_finite() && (0.0..=100.0).contains(&psf)) {
            return Err(Error::param("--psf-um", psf, "must lie in [0, 100] µm"));
        }
        if !(1..=8).contains(&self.supersample) {
            return Err(Error::param(
                "supersample",
                self.supersample,
                "must lie in 1 … 8",
            ));
        }
        Ok(())
    }

    /// σ of the PSF in pixels.
    pub fn psf_sigma_px(&self) -> f64 {
        self.psf_fwhm_m / FWHM_PER_SIGMA / self.pixel_m
    }
}

/// Where the cell lies in the image: the body-frame origin (head centroid) lands at
/// `origin_px`; the view is turned by `angle` (rad, counter-clockwise as seen) and mirrored
/// top-to-bottom first when `mirror` (the cell lying on its other face).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Rotation in the image plane (rad, counter-clockwise as seen).
    pub angle: f64,
    /// Mirror the view's vertical axis before turning.
    pub mirror: bool,
    /// Pixel position (column, row; centres at integers) of the head centroid.
    pub origin_px: (f64, f64),
}

/// A rendered image and the masks of its parts.
#[derive(Debug, Clone, PartialEq)]
pub struct Rendered {
    /// The image, values in [0, 1].
    pub image: Gray,
    /// Pixels at least half covered by the head's silhouette (before the blur).
    pub head_mask: Vec<bool>,
    /// Pixels at least half covered by the tail's silhouette (before the blur).
    pub tail_mask: Vec<bool>,
    /// Thickness mode: the thickness (m) a value of 1 stands for.
    pub full_scale_m: Option<f64>,
    /// Where the cell was placed.
    pub camera: Camera,
}

/// Unit vectors (right, down, into the screen) of a view, in the body frame; right-handed.
fn basis(view: View) -> (DVec3, DVec3, DVec3) {
    match view {
        View::Top => (DVec3::X, -DVec3::Y, -DVec3::Z),
        View::Side => (DVec3::X, -DVec3::Z, DVec3::Y),
        View::Front => (DVec3::Y, -DVec3::Z, -DVec3::X),
    }
}

/// Thickness layers on a grid: outer head, nucleus, acrosome, tail (m).
struct Layers {
    head: Vec<f64>,
    nucleus: Vec<f64>,
    acrosome: Vec<f64>,
    tail: Vec<f64>,
    head_cover: Vec<f64>,
    tail_cover: Vec<f64>,
}

/// Add the signed depths of `mesh` to `acc` (a `w × h` grid of pixel size `px` m), the body
/// point p landing at pixel `cam.origin_px + R·(p·right, ±p·down)/px`.
fn rasterise(
    mesh: &TriMesh,
    view: View,
    cam: &Camera,
    px: f64,
    w: usize,
    h: usize,
    acc: &mut [f64],
) {
    let (ur, vd, dd) = basis(view);
    let (s, c) = cam.angle.sin_cos();
    let msign = if cam.mirror { -1.0 } else { 1.0 };
    let screen: Vec<(f64, f64, f64)> = mesh
        .vertices
        .iter()
        .map(|&p| {
            let u = p.dot(ur) / px;
            let v = msign * p.dot(vd) / px;
            // Counter-clockwise as seen with rows running down.
            let x = c * u + s * v;
            let y = -s * u + c * v;
            (cam.origin_px.0 + x, cam.origin_px.1 + y, p.dot(dd))
        })
        .collect();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let n = mesh.area_vector(t).dot(dd);
        if n == 0.0 {
            continue;
        }
        let sign = if n > 0.0 { 1.0 } else { -1.0 };
        let mut p = [
            screen[tri[0] as usize],
            screen[tri[1] as usize],
            screen[tri[2] as usize],
        ];
        let area = (p[1].0 - p[0].0) * (p[2].1 - p[0].1) - (p[1].1 - p[0].1) * (p[2].0 - p[0].0);
        if area == 0.0 {
            continue;
        }
        if area < 0.0 {
            p.swap(1, 2);
        }
        let area = area.abs();
        let xmin = p.iter().map(|q| q.0).fold(f64::INFINITY, f64::min);
        let xmax = p.iter().map(|q| q.0).fold(f64::NEG_INFINITY, f64::max);
        let ymin = p.iter().map(|q| q.1).fold(f64::INFINITY, f64::min);
        let ymax = p.iter().map(|q| q.1).fold(f64::NEG_INFINITY, f64::max);
        if xmax < 0.0 || ymax < 0.0 || xmin > (w - 1) as f64 || ymin > (h - 1) as f64 {
            continue;
        }
        let x0 = xmin.ceil().max(0.0) as usize;
        let x1 = (xmax.floor().min((w - 1) as f64)) as usize;
        let y0 = ymin.ceil().max(0.0) as usize;
        let y1 = (ymax.floor().min((h - 1) as f64)) as usize;
        // Edge i runs from p[i] to p[i+1]; with positive area the inside is where every edge
        // function is positive. A tie counts for an edge with ey > 0 (or ey = 0, ex < 0) only:
        // the opposite edge of a neighbour fails that test, so each point counts once.
        let edges: [(f64, f64, f64, f64, bool); 3] = std::array::from_fn(|i| {
            let a = p[i];
            let b = p[(i + 1) % 3];
            let (ex, ey) = (b.0 - a.0, b.1 - a.1);
            (a.0, a.1, ex, ey, ey > 0.0 || (ey == 0.0 && ex < 0.0))
        });
        for y in y0..=y1 {
            let yf = y as f64;
            for x in x0..=x1 {
                let xf = x as f64;
                let mut wts = [0.0; 3];
                let mut inside = true;
                for (i, &(ax, ay, ex, ey, tie)) in edges.iter().enumerate() {
                    let e = ex * (yf - ay) - ey * (xf - ax);
                    // Positive area in (x right, y down) means e ≥ 0 is the left (inner)
                    // side of each edge.
                    if e > 0.0 || (e == 0.0 && tie) {
                        wts[(i + 2) % 3] = e;
                    } else {
                        inside = false;
                        break;
                    }
                }
                if inside {
                    let depth = (wts[0] * p[0].2 + wts[1] * p[1].2 + wts[2] * p[2].2) / area;
                    acc[y * w + x] += sign * depth;
                }
            }
        }
    }
}

/// Average `s × s` blocks of a fine grid (`w·s × h·s`) down to `w × h`; with each pixel's
/// covered fraction (fine samples holding material).
fn downsample(fine: &[f64], w: usize, h: usize, s: usize) -> (Vec<f64>, Vec<f64>) {
    let fw = w * s;
    let mut out = vec![0.0; w * h];
    let mut cover = vec![0.0; w * h];
    let inv = 1.0 / (s * s) as f64;
    // Sub-nanometre sums are round-off of cancelling faces, not material.
    let eps = 1e-12;
    for y in 0..h {
        for x in 0..w {
            let (mut acc, mut n) = (0.0, 0usize);
            for j in 0..s {
                let row = (y * s + j) * fw + x * s;
                for v in &fine[row..row + s] {
                    acc += v;
                    n += usize::from(*v > eps);
                }
            }
            out[y * w + x] = acc * inv;
            cover[y * w + x] = n as f64 * inv;
        }
    }
    (out, cover)
}

fn layers(geom: &CellGeometry, opts: &RenderOptions, cam: &Camera, w: usize, h: usize) -> Layers {
    let s = opts.supersample.max(1);
    let (fw, fh) = (w * s, h * s);
    let fine_px = opts.pixel_m / s as f64;
    // Pixel centre (x, y) of the image is fine centre (s·x + (s−1)/2).
    let off = 0.5 * (s as f64 - 1.0);
    let fcam = Camera {
        origin_px: (
            cam.origin_px.0 * s as f64 + off,
            cam.origin_px.1 * s as f64 + off,
        ),
        ..*cam
    };
    let want_head = matches!(opts.part, PartSelection::Head | PartSelection::Cell);
    let want_tail = matches!(opts.part, PartSelection::Tail | PartSelection::Cell);
    let mut grids = [
        vec![0.0; fw * fh],
        vec![0.0; fw * fh],
        vec![0.0; fw * fh],
        vec![0.0; fw * fh],
    ];
    for part in &geom.parts {
        let slot = match part.kind {
            PartKind::Head if want_head => 0,
            PartKind::Nucleus if want_head => 1,
            PartKind::Acrosome if want_head => 2,
            PartKind::Midpiece | PartKind::PrincipalPiece | PartKind::TerminalPiece
                if want_tail =>
            {
                3
            }
            _ => continue,
        };
        rasterise(
            &part.mesh,
            opts.view,
            &fcam,
            fine_px,
            fw,
            fh,
            &mut grids[slot],
        );
    }
    let [a, b, c, d] = grids;
    let (head, head_cover) = downsample(&a, w, h, s);
    let (tail, tail_cover) = downsample(&d, w, h, s);
    Layers {
        head,
        nucleus: downsample(&b, w, h, s).0,
        acrosome: downsample(&c, w, h, s).0,
        tail,
        head_cover,
        tail_cover,
    }
}

/// Render `geom` onto a `width × height` image placed by `cam` (module docs).
pub fn render_geometry(
    geom: &CellGeometry,
    opts: &RenderOptions,
    cam: &Camera,
    width: usize,
    height: usize,
) -> Result<Rendered> {
    opts.validate()?;
    super::check_dimensions(width, height)?;
    let l = layers(geom, opts, cam, width, height);
    let head_mask: Vec<bool> = l.head_cover.iter().map(|&c| c >= 0.5).collect();
    let tail_mask: Vec<bool> = l.tail_cover.iter().map(|&c| c >= 0.5).collect();
    let (pixels, full_scale_m) = match opts.mode {
        Mode::Thickness => {
            let t: Vec<f64> = l
                .head
                .iter()
                .zip(&l.tail)
                .map(|(a, b)| (a + b).max(0.0))
                .collect();
            let max = t.iter().copied().fold(0.0, f64::max);
            let scale = if max > 0.0 { max } else { 1.0 };
            (t.iter().map(|v| v / scale).collect(), Some(scale))
        }
        Mode::Absorbance => {
            let per_m = 1e6;
            let px = (0..width * height)
                .map(|i| {
                    let od = per_m
                        * (KAPPA_CELL_PER_UM * (l.head[i] + l.tail[i]).max(0.0)
                            + KAPPA_NUCLEUS_PER_UM * l.nucleus[i].max(0.0)
                            + KAPPA_ACROSOME_PER_UM * l.acrosome[i].max(0.0));
                    BRIGHTFIELD_LEVEL * (-od).exp()
                })
                .collect();
            (px, None)
        }
    };
    let img = Gray {
        width,
        height,
        pixels,
        bits: None,
    };
    let mut image = gaussian_blur(&img, opts.psf_sigma_px());
    image.pixels.iter_mut().for_each(|v| *v = v.clamp(0.0, 1.0));
    Ok(Rendered {
        image,
        head_mask,
        tail_mask,
        full_scale_m,
        camera: *cam,
    })
}

/// Image size and head-centroid position that frame the selected parts of `geom` seen with
/// `angle`/`mirror`, with a margin of 3σ of the PSF + 6 pixels + 0.5 µm on each side.
pub fn frame(
    geom: &CellGeometry,
    opts: &RenderOptions,
    angle: f64,
    mirror: bool,
) -> Result<(usize, usize, Camera)> {
    opts.validate()?;
    let probe = Camera {
        angle,
        mirror,
        origin_px: (0.0, 0.0),
    };
    let (ur, vd, _) = basis(opts.view);
    let (s, c) = angle.sin_cos();
    let msign = if mirror { -1.0 } else { 1.0 };
    let want_head = matches!(opts.part, PartSelection::Head | PartSelection::Cell);
    let want_tail = matches!(opts.part, PartSelection::Tail | PartSelection::Cell);
    let (mut lo, mut hi) = (
        (f64::INFINITY, f64::INFINITY),
        (f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    for part in &geom.parts {
        let keep = match part.kind {
            PartKind::Head => want_head,
            PartKind::Midpiece | PartKind::PrincipalPiece | PartKind::TerminalPiece => want_tail,
            _ => false,
        };
        if !keep {
            continue;
        }
        for &p in &part.mesh.vertices {
            let u = p.dot(ur) / opts.pixel_m;
            let v = msign * p.dot(vd) / opts.pixel_m;
            let x = c * u + s * v;
            let y = -s * u + c * v;
            lo = (lo.0.min(x), lo.1.min(y));
            hi = (hi.0.max(x), hi.1.max(y));
        }
    }
    if !lo.0.is_finite() {
        return Err(Error::Unsupported("nothing to render".into()));
    }
    let margin = 3.0 * opts.psf_sigma_px() + 6.0 + 0.5e-6 / opts.pixel_m;
    let wf = (hi.0 - lo.0 + 2.0 * margin).ceil();
    let hf = (hi.1 - lo.1 + 2.0 * margin).ceil();
    let pixels = wf * hf;
    limits::IMAGE_PIXELS.check(
        "--pixel-um",
        opts.pixel_m * 1e6,
        if pixels.is_finite() {
            pixels
        } else {
            f64::INFINITY
        },
    )?;
    let (w, h) = (
        (wf as usize).max(limits::MIN_IMAGE_SIDE),
        (hf as usize).max(limits::MIN_IMAGE_SIDE),
    );
    if w > limits::MAX_IMAGE_SIDE || h > limits::MAX_IMAGE_SIDE {
        return Err(Error::param(
            "--pixel-um",
            opts.pixel_m * 1e6,
            format!(
                "the image would be {w}×{h} pixels; the limit is {} on a side",
                limits::MAX_IMAGE_SIDE
            ),
        ));
    }
    // Centre the bounding box.
    let cx = 0.5 * (w as f64 - 1.0) - 0.5 * (lo.0 + hi.0);
    let cy = 0.5 * (h as f64 - 1.0) - 0.5 * (lo.1 + hi.1);
    Ok((
        w,
        h,
        Camera {
            origin_px: (cx, cy),
            ..probe
        },
    ))
}

/// Mesh `cell` (straight tail) and render it framed, unrotated (module docs).
pub fn render_cell(cell: &CellParams, opts: &RenderOptions) -> Result<Rendered> {
    opts.validate()?;
    let geom = CellGeometry::build(
        cell,
        None,
        &MeshOptions {
            resolution: opts.resolution,
            axoneme: false,
        },
    )?;
    let (w, h, cam) = frame(&geom, opts, 0.0, false)?;
    render_geometry(&geom, opts, &cam, w, h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::ellipsoid;

    fn one_part(mesh: TriMesh) -> CellGeometry {
        CellGeometry {
            parts: vec![crate::geometry::Part {
                name: "head".into(),
                kind: PartKind::Head,
                density: 1000.0,
                mesh,
            }],
            base: DVec3::ZERO,
        }
    }

    #[test]
    fn projected_thickness_of_an_ellipsoid_is_its_chord() {
        // Semi-axes 3, 2, 1 µm seen from the top: t(x, y) = 2c·√(1 − x²/a² − y²/b²).
        let (a, b, c) = (3e-6, 2e-6, 1e-6);
        let g = one_part(ellipsoid(DVec3::new(a, b, c), 48));
        let opts = RenderOptions {
            mode: Mode::Thickness,
            psf_fwhm_m: 0.0,
            supersample: 1,
            part: PartSelection::Head,
            ..Default::default()
        };
        let (w, h, cam) = frame(&g, &opts, 0.0, false).unwrap();
        let r = render_geometry(&g, &opts, &cam, w, h).unwrap();
        let scale = r.full_scale_m.unwrap();
        assert!((scale - 2.0 * c).abs() < 0.01 * c, "{scale}");
        let mut worst: f64 = 0.0;
        let mut vol = 0.0;
        for y in 0..h {
            for x in 0..w {
                let u = (x as f64 - cam.origin_px.0) * opts.pixel_m;
                let v = -(y as f64 - cam.origin_px.1) * opts.pixel_m;
                let q = 1.0 - (u / a).powi(2) - (v / b).powi(2);
                let t = r.image.at(x, y) * scale;
                vol += t * opts.pixel_m * opts.pixel_m;
                if q > 0.05 {
                    worst = worst.max((t - 2.0 * c * q.sqrt()).abs());
                }
            }
        }
        // A 48-frequency geodesic ellipsoid is within ~0.5 % of the smooth one in the interior.
        assert!(worst < 0.03 * c, "worst {worst}");
        let exact = 4.0 / 3.0 * std::f64::consts::PI * a * b * c;
        assert!((vol / exact - 1.0).abs() < 0.01, "{} vs {}", vol, exact);
    }

    #[test]
    fn the_sum_of_thickness_is_the_volume_at_any_angle() {
        let g = one_part(ellipsoid(DVec3::new(2e-6, 1e-6, 0.7e-6), 16));
        let v = g.parts[0].mesh.signed_volume();
        for &(angle, mirror, ss) in &[(0.0, false, 1), (0.63, true, 3), (2.0, false, 2)] {
            let opts = RenderOptions {
                mode: Mode::Thickness,
                psf_fwhm_m: 0.0,
                supersample: ss,
                part: PartSelection::Head,
                ..Default::default()
            };
            let (w, h, cam) = frame(&g, &opts, angle, mirror).unwrap();
            let r = render_geometry(&g, &opts, &cam, w, h).unwrap();
            let s = r.full_scale_m.unwrap();
            let vol: f64 = r.image.pixels.iter().sum::<f64>() * s * opts.pixel_m.powi(2);
            assert!((vol / v - 1.0).abs() < 0.01, "angle {angle}: {vol} vs {v}");
        }
    }

    #[test]
    fn brightfield_head_is_darker_than_background_and_views_differ() {
        let cell = CellParams::normal();
        let opts = RenderOptions {
            part: PartSelection::Head,
            ..Default::default()
        };
        let r = render_cell(&cell, &opts).unwrap();
        let (lo, hi) = r.image.range();
        assert!((hi - BRIGHTFIELD_LEVEL).abs() < 1e-9, "{hi}");
        assert!(lo < 0.5 && lo > 0.1, "{lo}");
        // The top view frames 4.2 µm of length, the front view 2.85 µm of width.
        let front = render_cell(
            &cell,
            &RenderOptions {
                view: View::Front,
                ..opts
            },
        )
        .unwrap();
        assert!(front.image.width < r.image.width);
        let count = |m: &[bool]| m.iter().filter(|&&b| b).count() as f64;
        // Face-on head area ≈ its outline's area; edge-on ≈ π/4·W·T.
        let area_top = count(&r.head_mask) * 0.01;
        let area_front = count(&front.head_mask) * 0.01;
        assert!(area_top > 8.0 && area_top < 10.0, "{area_top}");
        let want = std::f64::consts::PI / 4.0 * 2.85 * 1.5;
        assert!(
            (area_front / want - 1.0).abs() < 0.03,
            "{area_front} vs {want}"
        );
    }
}
