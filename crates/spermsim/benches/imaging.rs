//! Images: SSIM of two 2048 × 2048 images (goal ≤ 0.2 s on 2 cores) and fitting a head to a
//! 512 × 512 brightfield image (goal ≤ 5 s).
//!
//! `cargo bench -p spermsim --bench imaging`

use spermsim::imaging::fit::{fit_head, FitOptions};
use spermsim::imaging::render::{frame, render_geometry, Camera, PartSelection, RenderOptions};
use spermsim::imaging::ssim::ssim;
use spermsim::imaging::{add_noise, fit::head_geometry, Gray};
use spermsim::CellParams;

fn main() {
    divan::main();
}

fn pattern(n: usize, phase: f64) -> Gray {
    let px = (0..n * n)
        .map(|i| {
            let (x, y) = ((i % n) as f64, (i / n) as f64);
            0.5 + 0.3 * (0.05 * x + phase).sin() * (0.031 * y).cos()
        })
        .collect();
    let mut g = Gray::new(n, n, px, Some(16)).unwrap();
    add_noise(&mut g, 0.05, 7);
    g
}

#[divan::bench(sample_count = 10)]
fn ssim_2048(bencher: divan::Bencher) {
    let a = pattern(2048, 0.0);
    let b = pattern(2048, 0.3);
    bencher.bench(|| ssim(&a, &b, false).unwrap().mean);
}

#[divan::bench(sample_count = 10)]
fn ssim_2048_with_map(bencher: divan::Bencher) {
    let a = pattern(2048, 0.0);
    let b = pattern(2048, 0.3);
    bencher.bench(|| ssim(&a, &b, true).unwrap().mean);
}

#[divan::bench(sample_count = 3)]
fn fit_head_512(bencher: divan::Bencher) {
    let cell = CellParams::normal();
    let g = head_geometry(&cell, 16).unwrap();
    let opts = RenderOptions {
        part: PartSelection::Head,
        ..Default::default()
    };
    let (_, _, cam) = frame(&g, &opts, 0.4, false).unwrap();
    let cam = Camera {
        origin_px: (260.3, 247.8),
        ..cam
    };
    let mut img = render_geometry(&g, &opts, &cam, 512, 512).unwrap().image;
    add_noise(&mut img, 0.05, 3);
    bencher.bench(|| {
        fit_head(&img, &FitOptions::default())
            .unwrap()
            .who
            .length_um
            .value
    });
}
