//! Fit recovery: presets A, B, E and G rendered as brightfield images, turned by a random
//! angle, shifted by a random sub-pixel offset, blurred by the PSF and given Gaussian noise at
//! SNR 10; `fit_head` must recover the head's length and width within 5 % and name the
//! preset's category.

use spermsim::imaging::fit::{fit_head, head_geometry, FitOptions};
use spermsim::imaging::render::{render_geometry, Camera, PartSelection, RenderOptions};
use spermsim::imaging::{add_noise, noise_sd_for_snr};
use spermsim::morphology::preset;

/// A deterministic "random" number in [0, 1) from an integer (splitmix64).
fn unit(seed: u64) -> f64 {
    let mut z = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

#[test]
fn fit_head_recovers_length_width_and_category_of_presets_a_b_e_g() {
    let size = 112;
    for (k, (id, category)) in [
        ("A", "normal (A)"),
        ("B", "large head (B)"),
        ("E", "small head (E)"),
        ("G", "asymmetrical & triangular head (G)"),
    ]
    .iter()
    .enumerate()
    {
        let cell = preset(id).unwrap().cell;
        let opts = RenderOptions {
            part: PartSelection::Head,
            resolution: 24,
            supersample: 4,
            ..Default::default()
        };
        let g = head_geometry(&cell, 24).unwrap();
        let s = 17 + k as u64;
        let cam = Camera {
            angle: 2.0 * std::f64::consts::PI * unit(s),
            mirror: false,
            origin_px: (
                0.5 * size as f64 + 6.0 * (unit(s + 100) - 0.5),
                0.5 * size as f64 + 6.0 * (unit(s + 200) - 0.5),
            ),
        };
        let mut img = render_geometry(&g, &opts, &cam, size, size).unwrap().image;
        let sd = noise_sd_for_snr(&img, 10.0);
        add_noise(&mut img, sd, s);
        let t = std::time::Instant::now();
        let fit = fit_head(&img, &FitOptions::default()).unwrap();
        let (l, w) = (fit.who.length_um.value, fit.who.width_um.value);
        eprintln!(
            "{id}: L {l:.3} ± {:.3} (true {}), W {w:.3} ± {:.3} (true {}), a {:.3}, angle {:.3} (true {:.3}), SSIM {:.4}, {} iterations, {:.2} s, {}",
            fit.who.length_um.sd,
            cell.head.length_um,
            fit.who.width_um.sd,
            cell.head.width_um,
            fit.cell.head.asymmetry_y,
            fit.angle_rad.value,
            cam.angle,
            fit.ssim,
            fit.iterations,
            t.elapsed().as_secs_f64(),
            fit.who.category
        );
        assert!(
            (l / cell.head.length_um - 1.0).abs() < 0.05,
            "{id}: length {l}"
        );
        assert!(
            (w / cell.head.width_um - 1.0).abs() < 0.05,
            "{id}: width {w}"
        );
        assert_eq!(fit.who.category, *category, "{id}");
        assert!(
            fit.who.length_um.sd > 0.0 && fit.who.length_um.sd < 0.2,
            "{id}"
        );
        fit.cell.validate().unwrap();
    }
}
