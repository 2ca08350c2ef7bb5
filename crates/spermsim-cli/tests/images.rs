//! `spermsim render`, `ssim` and `fit-head`: agreement with scikit-image's SSIM on recorded
//! pairs, exact self-similarity and symmetry, pixel sizes through PNG and TIFF metadata, the
//! colour rule, the fitted cell file, and bad inputs (one-line error, exit 2, nothing written).

use serde_json::Value;
use spermsim::imaging::ssim::ssim;
use spermsim_cli::commands::image_io::read_image;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tmp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("spermsim-images-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn spermsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_spermsim"))
        .args(args)
        .output()
        .unwrap()
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout.clone()).unwrap()
}

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/ssim")
        .join(name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn ssim_agrees_with_scikit_image_on_the_recorded_pairs() {
    let text = std::fs::read_to_string(data("reference.json")).unwrap();
    let refs: Value = serde_json::from_str(&text).unwrap();
    let pairs = refs["pairs"].as_array().unwrap();
    assert_eq!(pairs.len(), 6);
    let mut worst: f64 = 0.0;
    for p in pairs {
        let a = read_image(&data(p["a"].as_str().unwrap())).unwrap();
        let b = read_image(&data(p["b"].as_str().unwrap())).unwrap();
        assert_eq!(a.gray.bits, Some(p["bits"].as_u64().unwrap() as u8));
        let got = ssim(&a.gray, &b.gray, false).unwrap().mean;
        let want = p["ssim"].as_f64().unwrap();
        worst = worst.max((got - want).abs());
        assert!((got - want).abs() < 1e-3, "{}: {got} vs {want}", p["b"]);
    }
    // Same definition and borders: agreement to round-off, far inside the 1e-3 band.
    assert!(worst < 1e-9, "worst difference {worst}");
    // Through the binary, with JSON.
    let out = spermsim(&[
        "ssim",
        s(&data("reference_8.png")),
        s(&data("blur_8.png")),
        "--json",
    ]);
    let j: Value = serde_json::from_str(&ok(&out)).unwrap();
    let want = pairs[1]["ssim"].as_f64().unwrap();
    assert!((j["ssim"].as_f64().unwrap() - want).abs() < 1e-9);
}

#[test]
fn an_image_with_itself_is_one_and_the_index_is_symmetric() {
    let a = s(&data("reference_16.png")).to_string();
    let b = s(&data("noise_16.png")).to_string();
    let val = |x: &str, y: &str| -> f64 {
        let j: Value = serde_json::from_str(&ok(&spermsim(&["ssim", x, y, "--json"]))).unwrap();
        j["ssim"].as_f64().unwrap()
    };
    assert_eq!(val(&a, &a), 1.0);
    assert_eq!(val(&a, &b), val(&b, &a));
    assert!(val(&a, &b) < 0.6);
}

#[test]
fn render_records_the_pixel_size_and_fit_head_writes_a_valid_cell() {
    let d = tmp_dir("render");
    let png = d.join("e.png");
    ok(&spermsim(&[
        "render",
        "--preset",
        "E",
        "--part",
        "head",
        "--pixel-um",
        "0.08",
        "--angle-deg",
        "40",
        "--snr",
        "10",
        "--bits",
        "16",
        "--out",
        s(&png),
    ]));
    // pHYs in pixels per metre and the exact value in tEXt, read by the png crate.
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&png).unwrap()));
    let r = dec.read_info().unwrap();
    let dims = r.info().pixel_dims.unwrap();
    assert_eq!(dims.xppu, 12_500_000);
    assert_eq!(r.info().bit_depth, png::BitDepth::Sixteen);
    let meta: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("e.json")).unwrap()).unwrap();
    assert_eq!(meta["pixel_um"].as_f64(), Some(0.08));
    assert_eq!(read_image(&png).unwrap().pixel_um, Some(0.08));
    // fit-head takes the pixel size from the file.
    let toml_path = d.join("fit.toml");
    let out = ok(&spermsim(&[
        "fit-head",
        s(&png),
        "--out",
        s(&toml_path),
        "--figure",
        s(&d.join("fit.png")),
        "--json",
    ]));
    let j: Value = serde_json::from_str(&out).unwrap();
    let l = j["who"]["length_um"]["value"].as_f64().unwrap();
    let w = j["who"]["width_um"]["value"].as_f64().unwrap();
    assert!((l / 2.1 - 1.0).abs() < 0.05, "{l}");
    assert!((w / 1.425 - 1.0).abs() < 0.05, "{w}");
    assert_eq!(j["who"]["category"], "small head (E)");
    // The cell file is complete: `cell show` validates it as `run` does.
    let shown = ok(&spermsim(&["cell", "show", "--cell", s(&toml_path)]));
    assert!(shown.contains("length_um"), "{shown}");
    assert!(d.join("fit.png").exists());
}

#[test]
fn a_model_is_registered_to_its_own_rotated_image() {
    let d = tmp_dir("model");
    let png = d.join("a.png");
    ok(&spermsim(&[
        "render",
        "--preset",
        "A",
        "--angle-deg",
        "25",
        "--snr",
        "20",
        "--out",
        s(&png),
    ]));
    let fig = d.join("cmp.png");
    let out = ok(&spermsim(&[
        "ssim",
        "--preset",
        "A",
        s(&png),
        "--json",
        "--figure",
        s(&fig),
    ]));
    let j: Value = serde_json::from_str(&out).unwrap();
    let rot = j["registration"]["rotation_deg"].as_f64().unwrap();
    assert!((rot - 25.0).abs() < 1.0, "{rot}");
    assert_eq!(j["pixel_um_from"], "file");
    let head = j["ssim_head"].as_f64().unwrap();
    let tail = j["ssim_tail"].as_f64().unwrap();
    assert!(head > 0.5 && head < 1.0, "{head}");
    assert!(tail > 0.3 && tail < 1.0, "{tail}");
    let f = image::open(&fig).unwrap();
    assert!(f.width() > 3 * 256 / 2);
}

#[test]
fn tiff_resolution_tags_give_the_pixel_size_and_rgb_becomes_rec709_luma() {
    let d = tmp_dir("tiff");
    let (w, h) = (32u32, 24u32);
    let px: Vec<u16> = (0..w * h).map(|i| ((i * 97) % 65536) as u16).collect();
    for (unit, res, want) in [
        (tiff::tags::ResolutionUnit::Centimeter, 50_000u32, 0.2),
        (tiff::tags::ResolutionUnit::Inch, 254_000u32, 0.1),
    ] {
        let path = d.join(format!("{want}.tif"));
        let mut f = std::fs::File::create(&path).unwrap();
        let mut enc = tiff::encoder::TiffEncoder::new(&mut f).unwrap();
        let mut im = enc
            .new_image::<tiff::encoder::colortype::Gray16>(w, h)
            .unwrap();
        im.resolution(unit, tiff::encoder::Rational { n: res, d: 1 });
        im.write_data(&px).unwrap();
        drop(f);
        let img = read_image(&path).unwrap();
        assert_eq!(img.gray.bits, Some(16));
        let p = img.pixel_um.unwrap();
        assert!((p - want).abs() < 1e-12, "{p} vs {want}");
        assert_eq!(img.gray.at(5, 0), (5 * 97) as f64 / 65535.0);
    }
    // RGB: Y = 0.2126 R + 0.7152 G + 0.0722 B.
    let path = d.join("rgb.png");
    let mut buf = image::RgbImage::new(16, 16);
    for (x, _, p) in buf.enumerate_pixels_mut() {
        *p = image::Rgb([200, (x * 10) as u8, 30]);
    }
    buf.save(&path).unwrap();
    let img = read_image(&path).unwrap();
    assert!(img.from_colour);
    let want = (0.2126 * 200.0 + 0.7152 * 30.0 + 0.0722 * 30.0) / 255.0;
    assert!((img.gray.at(3, 7) - want).abs() < 1e-12);
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for &b in bytes {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

/// A PNG signature and IHDR claiming `w × h` 8-bit gray pixels, an empty IDAT and IEND.
fn png_header_only(w: u32, h: u32) -> Vec<u8> {
    let mut v = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut chunk = b"IHDR".to_vec();
    chunk.extend_from_slice(&w.to_be_bytes());
    chunk.extend_from_slice(&h.to_be_bytes());
    chunk.extend_from_slice(&[8, 0, 0, 0, 0]);
    v.extend_from_slice(&13u32.to_be_bytes());
    v.extend_from_slice(&chunk);
    v.extend_from_slice(&crc32(&chunk).to_be_bytes());
    for name in [b"IDAT", b"IEND"] {
        v.extend_from_slice(&0u32.to_be_bytes());
        v.extend_from_slice(name);
        v.extend_from_slice(&crc32(name).to_be_bytes());
    }
    v
}

#[test]
fn bad_images_are_one_line_errors_and_write_nothing() {
    let d = tmp_dir("bad");
    let text = d.join("notes.png");
    std::fs::write(&text, "this is not an image\n").unwrap();
    let empty = d.join("empty.png");
    std::fs::write(&empty, "").unwrap();
    let tiny = d.join("tiny.png");
    image::GrayImage::new(1, 1).save(&tiny).unwrap();
    let huge = d.join("huge.png");
    std::fs::write(&huge, png_header_only(100_000, 100_000)).unwrap();
    let black = d.join("black.png");
    image::GrayImage::new(64, 64).save(&black).unwrap();
    let good = data("reference_8.png");
    let map = d.join("map.png");
    for (file, needle) in [
        (&text, "not a PNG or TIFF"),
        (&empty, "empty"),
        (&tiny, "smaller than the 11×11"),
        (&huge, "limit"),
        (&black, "uniform"),
    ] {
        let out = spermsim(&["ssim", s(&good), s(file), "--map", s(&map)]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{}: {err}", file.display());
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(needle), "{}: {err}", file.display());
        assert!(err.contains(s(file)), "names the file: {err}");
        assert!(!map.exists(), "no partial output");
        let fit = d.join("fit.toml");
        let out = spermsim(&["fit-head", s(file), "--pixel-um", "0.1", "--out", s(&fit)]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains(needle), "fit-head {}: {err}", file.display());
        assert!(!fit.exists());
    }
    // Different sizes or depths are an error unless registered.
    let out = spermsim(&["ssim", s(&good), s(&data("reference_16.png"))]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        err.contains("bit depth") && err.contains("register"),
        "{err}"
    );
    // Registered first, the same picture at two depths is the same image.
    let out = ok(&spermsim(&[
        "ssim",
        s(&good),
        s(&data("reference_16.png")),
        "--register",
        "--json",
    ]));
    let j: Value = serde_json::from_str(&out).unwrap();
    assert!(j["ssim"].as_f64().unwrap() > 0.99, "{out}");
    // No pixel size in the file and none given.
    let out = spermsim(&["fit-head", s(&good), "--out", s(&d.join("f.toml"))]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert!(err.contains("--pixel-um"), "{err}");
    let out = spermsim(&[
        "render",
        "--preset",
        "A",
        "--pixel-um",
        "0.0011",
        "--out",
        s(&d.join("x.png")),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert!(err.contains("--pixel-um") && err.contains("limit"), "{err}");
    assert!(!d.join("x.png").exists() && !d.join("x.json").exists());
}
