//! Tests of the plotting module: every function writes decodable files of the promised size
//! that are not blank, SVGs keep their text, GIFs have one frame per input frame, and bad input
//! is an error rather than a panic. Output lands in Cargo's per-target temporary directory
//! (`target/tmp/plot-tests/`), where it can be looked at.

use spermsim_cli::plot::{
    animate_gif, animate_gif_captioned, bar_chart, line_plot, palette_color, projections,
    projections_3d, range_chart, sequential, Curve3, PlotError, Projection, Series2,
    ANIMATION_SIZE, FIGURE_SIZE, PALETTE,
};
use std::collections::HashSet;
use std::path::{Path, PathBuf};

fn out_dir() -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("plot-tests");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Decodes a PNG; returns (width, height, number of distinct colours, fraction of non-white
/// pixels).
fn png_stats(path: &Path) -> (u32, u32, usize, f64) {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let px = &buf[..info.buffer_size()];
    let colours: HashSet<[u8; 3]> = px.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
    let ink = px.chunks_exact(3).filter(|p| p != &[255, 255, 255]).count();
    let n = (info.width * info.height) as f64;
    (info.width, info.height, colours.len(), ink as f64 / n)
}

/// Counts pixels within `tol` of colour `c` in a PNG.
fn count_colour(path: &Path, c: [u8; 3], tol: i32) -> usize {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf[..info.buffer_size()]
        .chunks_exact(3)
        .filter(|p| (0..3).all(|k| (p[k] as i32 - c[k] as i32).abs() <= tol))
        .count()
}

/// The contents of every `<text>` element of an SVG, trimmed.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|chunk| {
            let body = &chunk[chunk.find('>')? + 1..];
            Some(body[..body.find("</text>")?].trim().to_string())
        })
        .collect()
}

fn assert_figure(files: &[PathBuf], texts: &[&str]) {
    assert_eq!(files.len(), 2);
    assert!(files[0].extension().unwrap() == "png" && files[1].extension().unwrap() == "svg");
    let (w, h, colours, ink) = png_stats(&files[0]);
    assert_eq!((w, h), FIGURE_SIZE);
    assert!(colours >= 8, "only {colours} colours: blank figure?");
    assert!(ink > 0.01 && ink < 0.6, "ink fraction {ink}");
    let svg = std::fs::read_to_string(&files[1]).unwrap();
    assert!(svg.starts_with("<svg"), "not an SVG");
    assert!(svg.contains(r#"width="1200""#) && svg.contains(r#"height="900""#));
    let have = svg_texts(&svg);
    for t in texts {
        assert!(have.iter().any(|h| h == t), "SVG lacks text `{t}`");
    }
}

/// A flagellar centreline: 50 µm long, travelling wave of amplitude 6 µm growing along the
/// length, a small out-of-plane component.
fn flagellum(phase: f64) -> Vec<[f64; 3]> {
    (0..=100)
        .map(|i| {
            let s = 50.0 * i as f64 / 100.0;
            let a = 6.0 * (0.3 + 0.7 * s / 50.0);
            let k = 2.0 * std::f64::consts::PI / 30.0;
            [
                s,
                a * (k * s - phase).sin(),
                1.5 * (k * s - phase).cos() * s / 50.0,
            ]
        })
        .collect()
}

fn helix(pitch: f64, radius: f64, turns: f64, tilt: f64) -> Vec<[f64; 3]> {
    (0..=2000)
        .map(|i| {
            let t = turns * 2.0 * std::f64::consts::PI * i as f64 / 2000.0;
            let x = pitch * t / (2.0 * std::f64::consts::PI);
            [
                x,
                radius * t.cos() + tilt * x,
                radius * t.sin() - 0.5 * tilt * x,
            ]
        })
        .collect()
}

#[test]
fn line_plot_writes_png_and_svg() {
    let stem = out_dir().join("prediction_error");
    let series = vec![
        Series2::line(
            "composed",
            (0..200)
                .map(|i| (i as f64 * 4.5, 1e-7 * (i as f64).powf(1.5)))
                .collect(),
        ),
        Series2::points(
            "direct",
            (0..20)
                .map(|i| (i as f64 * 45.0, 1.1e-7 * (10.0 * i as f64).powf(1.5)))
                .collect(),
        ),
    ];
    let files = line_plot(
        &stem,
        "Prediction error over 15 minutes",
        "t (s)",
        "position error (µm)",
        &series,
    )
    .unwrap();
    assert_figure(
        &files,
        &[
            "Prediction error over 15 minutes",
            "t (s)",
            "position error (µm)",
            "composed",
            "direct",
        ],
    );
    // The two series are drawn in the first two palette colours.
    assert!(count_colour(&files[0], PALETTE[0], 8) > 500);
    assert!(count_colour(&files[0], PALETTE[1], 8) > 200);
}

#[test]
fn single_series_has_no_legend() {
    let stem = out_dir().join("single");
    let files = line_plot(
        &stem,
        "One series",
        "x (µm)",
        "y (µm)",
        &[Series2::line(
            "only",
            vec![(0.0, 0.0), (1.0, 2.0), (2.0, 1.0)],
        )],
    )
    .unwrap();
    let svg = std::fs::read_to_string(&files[1]).unwrap();
    assert!(
        !svg_texts(&svg).contains(&"only".to_string()),
        "a single series needs no legend"
    );
}

#[test]
fn waveform_projections_3d() {
    let stem = out_dir().join("fig4_waveform");
    let curves: Vec<Curve3> = (0..8)
        .map(|k| {
            let t = k as f64 / 8.0;
            Curve3::new("", flagellum(2.0 * std::f64::consts::PI * t)).with_color(sequential(t))
        })
        .collect();
    let files = projections_3d(
        &stem,
        "Clamped beat of the normal cell",
        ["x (µm)", "y (µm)", "z (µm)"],
        &curves,
    )
    .unwrap();
    assert_figure(
        &files,
        &[
            "Clamped beat of the normal cell",
            "(a) 3D view",
            "(b) x\u{2013}y projection",
            "(c) x\u{2013}z projection",
            "(d) y\u{2013}z projection",
            "x (µm)",
            "y (µm)",
            "z (µm)",
        ],
    );
    // Explicit colours are honoured: the first and last snapshot colours are both present.
    assert!(count_colour(&files[0], sequential(0.0), 6) > 100);
    assert!(count_colour(&files[0], sequential(7.0 / 8.0), 6) > 100);
}

#[test]
fn fifteen_paths_in_two_planes_with_legend() {
    let stem = out_dir().join("fig6_paths");
    let curves: Vec<Curve3> = (0..15)
        .map(|k| {
            Curve3::new(
                format!("{} model {k}", (b'A' + k as u8) as char),
                helix(
                    4.0 + k as f64 * 0.3,
                    1.0 + 0.1 * k as f64,
                    12.0,
                    0.02 * k as f64 - 0.15,
                ),
            )
        })
        .collect();
    let files = projections(
        &stem,
        "Paths of the 15 cell models",
        ["x (µm)", "y (µm)", "z (µm)"],
        &curves,
        &[Projection::Xy, Projection::Xz],
        false,
    )
    .unwrap();
    assert_figure(
        &files,
        &["Paths of the 15 cell models", "A model 0", "O model 14"],
    );
    // Every one of the fifteen palette colours appears (as a legend swatch at least).
    for (i, c) in PALETTE.iter().enumerate() {
        assert!(
            count_colour(&files[0], *c, 4) > 40,
            "palette colour {i} missing"
        );
    }
    // The palette colours are pairwise distinct by a clear margin.
    for i in 0..15 {
        for j in 0..i {
            let (a, b) = (palette_color(i), palette_color(j));
            let d2: i32 = (0..3).map(|k| (a[k] as i32 - b[k] as i32).pow(2)).sum();
            assert!(d2 > 60 * 60, "colours {i} and {j} too close");
        }
    }
}

#[test]
fn grouped_bar_chart() {
    let stem = out_dir().join("fig7_momentum");
    let cats: Vec<String> = (0..15)
        .map(|k| format!("{}", (b'A' + k as u8) as char))
        .collect();
    let forward: Vec<f64> = (0..15).map(|k| 2.0e-15 + 1e-16 * k as f64).collect();
    let lateral: Vec<f64> = (0..15).map(|k| 0.5e-15 - 0.7e-16 * k as f64).collect();
    let files = bar_chart(
        &stem,
        "Forward and lateral momentum",
        "momentum (kg m/s)",
        &cats,
        &[("forward", forward), ("lateral", lateral)],
    )
    .unwrap();
    assert_figure(
        &files,
        &[
            "Forward and lateral momentum",
            "momentum (kg m/s)",
            "forward",
            "lateral",
            "A",
            "O",
        ],
    );
    let svg = std::fs::read_to_string(&files[1]).unwrap();
    assert!(
        svg_texts(&svg).iter().any(|t| t.ends_with("e\u{2212}15")),
        "tiny values get scientific tick labels"
    );
    // Long category names are still drawn (rotated).
    let long: Vec<String> = (0..15).map(|k| format!("pathological model {k}")).collect();
    let files = bar_chart(
        &out_dir().join("bars_long_names"),
        "Amplitude",
        "amplitude (µm)",
        &long,
        &[("amplitude", (0..15).map(|k| 3.0 + k as f64 * 0.2).collect())],
    )
    .unwrap();
    assert_figure(&files, &["pathological model 14"]);
}

#[test]
fn range_chart_of_percentiles() {
    let cats: Vec<String> = (0..15)
        .map(|k| format!("{}", (b'A' + k as u8) as char))
        .collect();
    let lo: Vec<f64> = (0..15).map(|k| -1000.0 + 50.0 * k as f64).collect();
    let hi: Vec<f64> = (0..15).map(|k| 1200.0 - 70.0 * k as f64).collect();
    let mid: Vec<f64> = lo.iter().zip(&hi).map(|(a, b)| 0.5 * (a + b)).collect();
    let files = range_chart(
        &out_dir().join("population_progress"),
        "Progress after 15 min",
        "progress (µm)",
        &cats,
        ("25th–75th percentile", &lo, &hi),
        ("median", &mid),
        Some((500.0, "target 500 µm")),
    )
    .unwrap();
    assert_figure(
        &files,
        &[
            "Progress after 15 min",
            "progress (µm)",
            "25th–75th percentile",
            "median",
            "target 500 µm",
            "A",
            "O",
        ],
    );
    // Lengths must match the categories; values must be finite.
    let dir = out_dir();
    let e = range_chart(
        &dir.join("r1"),
        "t",
        "y",
        &cats,
        ("r", &lo[..3], &hi),
        ("m", &mid),
        None,
    )
    .unwrap_err();
    assert!(matches!(e, PlotError::Invalid(_)), "{e}");
    let mut bad = mid.clone();
    bad[4] = f64::NAN;
    assert!(range_chart(
        &dir.join("r2"),
        "t",
        "y",
        &cats,
        ("r", &lo, &hi),
        ("m", &bad),
        None
    )
    .is_err());
    assert!(range_chart(
        &dir.join("r3"),
        "t",
        "y",
        &cats,
        ("r", &lo, &hi),
        ("m", &mid),
        Some((f64::INFINITY, "x"))
    )
    .is_err());
    assert!(!dir.join("r1.png").exists() && !dir.join("r2.png").exists());
}

/// Decodes a GIF: (width, height, frame count). The first frame, which covers the whole
/// picture, is checked for content and saved as `<name>.first.png` for inspection.
fn gif_frames(path: &Path) -> (u16, u16, usize) {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts.read_info(std::fs::File::open(path).unwrap()).unwrap();
    let (w, h) = (dec.width(), dec.height());
    let mut n = 0;
    while let Some(f) = dec.read_next_frame().unwrap() {
        assert!(f.delay >= 4, "delay {} cs", f.delay);
        if n == 0 {
            assert_eq!(
                (f.width, f.height),
                (w, h),
                "first frame covers the picture"
            );
            let rgb: Vec<u8> = f
                .buffer
                .chunks_exact(4)
                .flat_map(|p| [p[0], p[1], p[2]])
                .collect();
            let colours: HashSet<&[u8]> = rgb.chunks_exact(3).collect();
            assert!(
                colours.len() >= 8,
                "first frame has {} colours",
                colours.len()
            );
            let file = std::fs::File::create(path.with_extension("first.png")).unwrap();
            let mut enc = png::Encoder::new(file, w as u32, h as u32);
            enc.set_color(png::ColorType::Rgb);
            enc.write_header().unwrap().write_image_data(&rgb).unwrap();
        }
        n += 1;
    }
    (w, h, n)
}

#[test]
fn animated_gifs_have_one_frame_per_input() {
    let frames: Vec<Vec<Curve3>> = (0..12)
        .map(|k| {
            let phase = 2.0 * std::f64::consts::PI * k as f64 / 12.0;
            vec![Curve3::new("flagellum", flagellum(phase))]
        })
        .collect();
    let dir = out_dir();
    let p = animate_gif(
        &dir.join("beat_oblique.gif"),
        "One beat",
        ["x (µm)", "y (µm)", "z (µm)"],
        &frames,
        Projection::Oblique,
        40,
    )
    .unwrap();
    assert_eq!(
        gif_frames(&p),
        (ANIMATION_SIZE.0 as u16, ANIMATION_SIZE.1 as u16, 12)
    );

    // Three cells swimming, seen in the x–y plane, with a legend.
    let frames: Vec<Vec<Curve3>> = (0..7)
        .map(|k| {
            (0..3)
                .map(|c| {
                    let h = helix(5.0, 1.0, 1.0 + k as f64, 0.0);
                    let shift = 10.0 * c as f64;
                    Curve3::new(
                        format!("cell {c}"),
                        h.iter().map(|p| [p[0], p[1] + shift, p[2]]).collect(),
                    )
                })
                .collect()
        })
        .collect();
    let captions: Vec<String> = (0..7)
        .map(|k| format!("t = {:.1} s", 0.1 * k as f64))
        .collect();
    let p = animate_gif_captioned(
        &dir.join("swim_xy.gif"),
        "Swimming",
        ["x (µm)", "y (µm)", "z (µm)"],
        &frames,
        &captions,
        Projection::Xy,
        100,
    )
    .unwrap();
    assert_eq!(gif_frames(&p).2, 7);
    let e = animate_gif_captioned(
        &dir.join("bad_captions.gif"),
        "Swimming",
        ["x (µm)", "y (µm)", "z (µm)"],
        &frames,
        &captions[..3],
        Projection::Xy,
        100,
    )
    .unwrap_err();
    assert!(matches!(e, PlotError::Invalid(_)), "{e}");
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let dir = out_dir();
    let labels = ["x (µm)", "y (µm)", "z (µm)"];
    let e = line_plot(&dir.join("e1"), "t", "x", "y", &[]).unwrap_err();
    assert!(matches!(e, PlotError::Empty(_)), "{e}");
    let e = line_plot(
        &dir.join("e2"),
        "t",
        "x",
        "y",
        &[Series2::line("a", vec![])],
    )
    .unwrap_err();
    assert!(matches!(e, PlotError::Empty(_)), "{e}");
    let nan = vec![(0.0, 1.0), (1.0, f64::NAN)];
    let e = line_plot(&dir.join("e3"), "t", "x", "y", &[Series2::line("a", nan)]).unwrap_err();
    assert!(matches!(e, PlotError::NonFinite { index: 1, .. }), "{e}");
    assert!(e.to_string().contains("series 0 `a`"), "{e}");

    let e = projections_3d(&dir.join("e4"), "t", labels, &[]).unwrap_err();
    assert!(matches!(e, PlotError::Empty(_)), "{e}");
    let bad = Curve3::new("c", vec![[0.0, 0.0, 0.0], [1.0, f64::INFINITY, 0.0]]);
    let e = projections_3d(&dir.join("e5"), "t", labels, std::slice::from_ref(&bad)).unwrap_err();
    assert!(matches!(e, PlotError::NonFinite { index: 1, .. }), "{e}");
    let e = projections(
        &dir.join("e6"),
        "t",
        labels,
        std::slice::from_ref(&bad),
        &[],
        true,
    )
    .unwrap_err();
    assert!(matches!(e, PlotError::Invalid(_)), "{e}");

    let cats = ["a", "b"];
    let e = bar_chart(&dir.join("e7"), "t", "y", &cats, &[("g", vec![1.0])]).unwrap_err();
    assert!(matches!(e, PlotError::Invalid(_)), "{e}");
    let e = bar_chart(
        &dir.join("e8"),
        "t",
        "y",
        &cats,
        &[("g", vec![1.0, f64::NAN])],
    )
    .unwrap_err();
    assert!(matches!(e, PlotError::NonFinite { index: 1, .. }), "{e}");
    let e = bar_chart::<&str, &str>(&dir.join("e9"), "t", "y", &[], &[]).unwrap_err();
    assert!(matches!(e, PlotError::Empty(_)), "{e}");

    let e = animate_gif(&dir.join("e10.gif"), "t", labels, &[], Projection::Xy, 50).unwrap_err();
    assert!(matches!(e, PlotError::Empty(_)), "{e}");
    let frames = vec![vec![Curve3::new("c", vec![[0.0; 3]])], vec![bad]];
    let e = animate_gif(
        &dir.join("e11.gif"),
        "t",
        labels,
        &frames,
        Projection::Xy,
        50,
    )
    .unwrap_err();
    assert!(e.to_string().contains("frame 1"), "{e}");
    // Nothing was written for the failed calls.
    assert!(!dir.join("e3.png").exists() && !dir.join("e11.gif").exists());
}

#[test]
fn degenerate_but_finite_input_still_plots() {
    let dir = out_dir();
    let labels = ["x (µm)", "y (µm)", "z (µm)"];
    // A single point, and a perfectly planar curve (z = 0 everywhere).
    let files = projections_3d(
        &dir.join("one_point"),
        "One point",
        labels,
        &[Curve3::new("", vec![[1.0, 2.0, 3.0]])],
    )
    .unwrap();
    assert_eq!(png_stats(&files[0]).0, FIGURE_SIZE.0);
    let planar: Vec<[f64; 3]> = (0..50)
        .map(|i| [i as f64, (i as f64 * 0.3).sin(), 0.0])
        .collect();
    let files = projections_3d(
        &dir.join("planar"),
        "Planar",
        labels,
        &[Curve3::new("", planar)],
    )
    .unwrap();
    assert!(png_stats(&files[0]).2 >= 8);
    // A very long series is thinned but drawn.
    let long: Vec<(f64, f64)> = (0..100_000)
        .map(|i| (i as f64, (i as f64 * 1e-3).sin()))
        .collect();
    let files = line_plot(
        &dir.join("long"),
        "Long",
        "t (s)",
        "y",
        &[Series2::line("", long)],
    )
    .unwrap();
    let svg_len = std::fs::metadata(&files[1]).unwrap().len();
    assert!(svg_len < 2_000_000, "SVG of {svg_len} bytes");
}

#[test]
fn grid_clips_polylines_at_the_frame_and_states_stretch() {
    use spermsim_cli::plot::grid::{clip_polyline, stretch};
    // Wholly inside: unchanged.
    let inside = vec![(0.1, 0.1), (0.5, 0.9)];
    assert_eq!(
        clip_polyline(&inside, (0.0, 1.0), (0.0, 1.0)),
        vec![inside.clone()]
    );
    // Out through the top and back in: two parts, cut exactly at y = 1.
    let pts = [(0.0, 0.5), (1.0, 1.5), (2.0, 0.5)];
    let parts = clip_polyline(&pts, (0.0, 2.0), (0.0, 1.0));
    assert_eq!(parts.len(), 2, "{parts:?}");
    let close =
        |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12;
    assert!(close(parts[0][0], (0.0, 0.5)) && close(parts[0][1], (0.5, 1.0)));
    assert!(close(parts[1][0], (1.5, 1.0)) && close(parts[1][1], (2.0, 0.5)));
    // Wholly outside: nothing (and never a line along the frame).
    assert!(clip_polyline(&[(0.0, 2.0), (1.0, 3.0)], (0.0, 1.0), (0.0, 1.0)).is_empty());
    // 30 mm by 0.3 mm on a 3:1 panel: one mm is 33⅓ times longer vertically.
    assert!((stretch((0.0, 30.0), (0.0, 0.3), 900.0, 300.0) - 100.0 / 3.0).abs() < 1e-9);
    assert_eq!(stretch((0.0, 1.0), (0.0, 1.0), 500.0, 500.0), 1.0);
}

#[test]
fn grid_panels_write_png_and_svg_with_stated_stretch() {
    use spermsim_cli::plot::grid::{panel_grid, Aspect, GridPanel};
    use spermsim_cli::plot::Series2;
    let dir = std::env::temp_dir().join(format!("spermsim-grid-{}", std::process::id()));
    let long: Vec<(f64, f64)> = (0..=100)
        .map(|i| (i as f64, 0.01 * (i as f64).sin()))
        .collect();
    let files = panel_grid(
        &dir.join("grid"),
        "Fig. 1: a grid",
        (1200, 900),
        2,
        &[
            GridPanel::new(
                "(a) stretched",
                "x (mm)",
                "y (mm)",
                vec![Series2::line("", long.clone())],
            )
            .with_aspect(Aspect::FitStated),
            GridPanel::new(
                "(b) equal",
                "x (mm)",
                "y (mm)",
                vec![Series2::line("", long)],
            )
            .with_aspect(Aspect::Equal),
        ],
        &[("a path".to_string(), [0, 0, 0])],
    )
    .unwrap();
    assert_eq!(files.len(), 2);
    let svg = std::fs::read_to_string(&files[1]).unwrap();
    let lines: Vec<&str> = svg.lines().map(str::trim).collect();
    assert!(
        lines
            .iter()
            .any(|l| l.starts_with("(a) stretched, vertical scale ×")),
        "stretch not stated"
    );
    assert!(
        lines.contains(&"(b) equal"),
        "an equal-aspect panel states no stretch"
    );
    assert!(panel_grid(&dir.join("none"), "t", (400, 300), 1, &[], &[]).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}
