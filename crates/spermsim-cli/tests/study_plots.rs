//! Tests of the study figures, videos and ParaView series (`plot::study`, `export::pvd`): each
//! figure decodes at its promised size with every model's colour present and its texts in the
//! SVG; bad input is a `PlotError`; the tiled GIF has one frame per input frame; the MP4 path
//! returns `Ok(None)` without ffmpeg and an error naming ffmpeg's complaint when it fails; the
//! `.pvd` lists every frame and each `.vtu` holds the rigidly placed vertices. Output lands in
//! `target/tmp/study-plots/` for looking at.

use glam::{DQuat, DVec3};
use spermsim::geometry::{CellGeometry, MeshOptions};
use spermsim_cli::export::pvd::write_pvd_series;
use spermsim_cli::plot::study::{
    decade_label, find_ffmpeg, kinetics_figure, prediction_error_figure, tiled_frame_size,
    tiled_gif, tiled_mp4, tiled_mp4_using, BarPanel, ErrorCurve, ModelStyle, TileLines,
    GROUPED_COLORS, KINETICS_SIZE, PREDICTION_SIZE,
};
use spermsim_cli::plot::{palette_color, PlotError};
use std::path::{Path, PathBuf};

const IDS: [&str; 15] = [
    "A", "B", "C", "D", "E", "F", "G", "H", "I", "J", "K", "L", "M", "N", "O",
];

fn out_dir() -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("study-plots");
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn models(n: usize) -> Vec<ModelStyle> {
    let names = [
        "normal",
        "large round head",
        "small head",
        "large head",
        "very large head",
        "tapered head",
        "asymmetrical head",
        "triangular head",
        "pyriform head",
        "amorphous head",
        "thick midpiece",
        "short tail",
        "shorter tail",
        "very short tail",
        "stump tail",
    ];
    (0..n)
        .map(|i| ModelStyle {
            id: IDS[i].to_string(),
            label: format!("{} {}", IDS[i], names[i]),
            color: palette_color(i),
        })
        .collect()
}

/// Decoded RGB pixels and size of a PNG.
fn png_pixels(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let px = buf[..info.buffer_size()]
        .chunks_exact(3)
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    (info.width, info.height, px)
}

fn count(px: &[[u8; 3]], c: [u8; 3]) -> usize {
    px.iter().filter(|p| **p == c).count()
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

/// Checks the PNG size, that each colour covers at least `min_px` exact pixels, and that the
/// SVG has the size and every text.
fn assert_figure(
    files: &[PathBuf],
    size: (u32, u32),
    colours: &[[u8; 3]],
    min_px: usize,
    texts: &[&str],
) {
    assert_eq!(files.len(), 2);
    let (w, h, px) = png_pixels(&files[0]);
    assert_eq!((w, h), size);
    for c in colours {
        let n = count(&px, *c);
        assert!(n >= min_px, "colour {c:?}: only {n} pixels");
    }
    let svg = std::fs::read_to_string(&files[1]).unwrap();
    assert!(svg.starts_with("<svg"));
    assert!(svg.contains(&format!(r#"width="{}""#, size.0)));
    assert!(svg.contains(&format!(r#"height="{}""#, size.1)));
    let have = svg_texts(&svg);
    for t in texts {
        assert!(have.iter().any(|h| h == t), "SVG lacks text `{t}`");
    }
}

fn kinetics_panels(n: usize) -> Vec<BarPanel> {
    let p = |title: &str, unit: &str, f: &dyn Fn(usize) -> f64| BarPanel {
        title: title.into(),
        y_label: unit.into(),
        values: (0..n).map(f).collect(),
    };
    vec![
        p("(a) maximum amplitude", "amplitude (µm)", &|i| {
            5.0 + 0.3 * i as f64
        }),
        p("(b) wavelength", "wavelength (µm)", &|i| 30.0 - i as f64),
        p("(c) beat frequency", "frequency (Hz)", &|_| 20.0),
        p("(d) distance in 17 s", "distance (µm)", &|i| {
            800.0 - 40.0 * i as f64
        }),
        p("(e) angular velocity", "ω (rad/s)", &|i| {
            (i as f64 - 5.0) * 0.7
        }),
        p("(f) linear velocity", "speed (µm/s)", &|i| {
            50.0 - 2.0 * i as f64
        }),
        p("(g) Lighthill efficiency", "efficiency (%)", &|i| {
            1.0 + 0.05 * i as f64
        }),
    ]
}

#[test]
fn kinetics_figure_has_every_model_and_panel() {
    let m = models(15);
    let panels = kinetics_panels(15);
    let fwd: Vec<f64> = (0..15).map(|i| 3e-17 - 1e-18 * i as f64).collect();
    let lat: Vec<f64> = (0..15).map(|i| 5e-18 + 3e-19 * i as f64).collect();
    let t0 = std::time::Instant::now();
    let files = kinetics_figure(
        &out_dir().join("fig7_kinetics"),
        "Beat and swimming measures of the 15 cell models",
        &m,
        &panels,
        Some((
            "(h) forward vs lateral momentum",
            "momentum (kg m/s)",
            ("forward", &fwd),
            ("lateral", &lat),
        )),
    )
    .unwrap();
    eprintln!("kinetics figure: {:.3} s", t0.elapsed().as_secs_f64());
    let mut colours: Vec<[u8; 3]> = m.iter().map(|m| m.color).collect();
    colours.extend(GROUPED_COLORS);
    let mut texts: Vec<&str> = vec![
        "Beat and swimming measures of the 15 cell models",
        "(h) forward vs lateral momentum",
        "forward",
        "lateral",
        "momentum (kg m/s)",
    ];
    texts.extend(panels.iter().map(|p| p.title.as_str()));
    texts.extend(panels.iter().map(|p| p.y_label.as_str()));
    texts.extend(m.iter().map(|m| m.label.as_str()));
    texts.extend(IDS);
    // Seven one-bar-per-model panels: every model colour covers a lot of area.
    assert_figure(&files, KINETICS_SIZE, &colours, 2000, &texts);
    // Each id is written under the bars of all eight panels.
    let svg = std::fs::read_to_string(&files[1]).unwrap();
    let n_e = svg_texts(&svg).iter().filter(|t| *t == "E").count();
    assert_eq!(n_e, 8, "id `E` under each of the 8 panels");
}

#[test]
fn kinetics_figure_rejects_bad_input() {
    let m = models(3);
    let stem = out_dir().join("bad_kinetics");
    let mut panels = kinetics_panels(3);
    panels[1].values.pop();
    assert!(matches!(
        kinetics_figure(&stem, "t", &m, &panels, None),
        Err(PlotError::Invalid(msg)) if msg.contains("(b) wavelength") && msg.contains("2 values for 3 models")
    ));
    let mut panels = kinetics_panels(3);
    panels[2].values[1] = f64::NAN;
    assert!(matches!(
        kinetics_figure(&stem, "t", &m, &panels, None),
        Err(PlotError::NonFinite { what, index: 1 }) if what.contains("(c) beat frequency")
    ));
    let good = kinetics_panels(3);
    let short = [1.0, 2.0];
    assert!(matches!(
        kinetics_figure(
            &stem,
            "t",
            &m,
            &good,
            Some(("g", "y", ("f", &[1.0, 2.0, 3.0]), ("l", &short)))
        ),
        Err(PlotError::Invalid(_))
    ));
    assert!(matches!(
        kinetics_figure(&stem, "t", &[], &good, None),
        Err(PlotError::Empty(_))
    ));
    assert!(matches!(
        kinetics_figure(&stem, "t", &m, &[], None),
        Err(PlotError::Empty(_))
    ));
    assert!(
        !stem.with_extension("png").exists(),
        "nothing written on bad input"
    );
}

#[test]
fn prediction_error_figure_log_bars_and_curves() {
    let m = models(15);
    // Polynomial errors span decades; the screw composition is exact for model C (0).
    let poly: Vec<f64> = (0..15).map(|i| 10f64.powf(1.0 + 0.2 * i as f64)).collect();
    let screw: Vec<f64> = (0..15)
        .map(|i| if i == 2 { 0.0 } else { 1e-4 * (1.0 + i as f64) })
        .collect();
    let mut curves = Vec::new();
    for i in 0..15 {
        let pts: Vec<(f64, f64)> = (1..=90)
            .map(|k| {
                let t = 10.0 * k as f64;
                (t, poly[i] * (t / 900.0).powi(3))
            })
            .collect();
        curves.push((i, pts, "polynomial (paper §6.4)".to_string()));
        let pts: Vec<(f64, f64)> = (1..=90)
            .map(|k| (10.0 * k as f64, 1e-6 * k as f64 * (1.0 + i as f64)))
            .collect();
        curves.push((i, pts, "screw composition".to_string()));
    }
    let files = prediction_error_figure(
        &out_dir().join("prediction_error"),
        "15-minute predictions against the direct simulation",
        &m,
        &[
            ("polynomial (paper §6.4)", poly),
            ("screw composition", screw),
        ],
        &curves,
    )
    .unwrap();
    let colours: Vec<[u8; 3]> = m.iter().map(|m| m.color).collect();
    let mut texts = vec![
        "15-minute predictions against the direct simulation",
        "polynomial (paper §6.4)",
        "screw composition",
        "end-point distance (µm)",
        "t (s)",
        "distance (µm)",
        // Decade ticks of the log axes, plain and superscript.
        "10⁻³",
        "10⁰",
        "10³",
        "10⁻⁵",
        "○ = distance ≤ 0 (no error), drawn at the axis floor: C (screw composition)",
    ];
    texts.extend(m.iter().map(|m| m.label.as_str()));
    assert_figure(&files, PREDICTION_SIZE, &colours, 150, &texts);

    // Without curves: one panel, still every model colour.
    let files = prediction_error_figure(
        &out_dir().join("prediction_error_bars"),
        "End-point error",
        &m[..4],
        &[("polynomial", vec![3.0, 30.0, 300.0, 0.5])],
        &[],
    )
    .unwrap();
    assert_figure(
        &files,
        PREDICTION_SIZE,
        &colours[..4],
        2000,
        &["End-point error", "polynomial", "10⁻¹", "10³"],
    );
}

#[test]
fn prediction_error_figure_rejects_bad_input() {
    let m = models(2);
    let stem = out_dir().join("bad_prediction");
    let run = |series: &[(&str, Vec<f64>)], curves: &[ErrorCurve]| {
        prediction_error_figure(&stem, "t", &m, series, curves)
    };
    assert!(matches!(
        run(&[("p", vec![1.0])], &[]),
        Err(PlotError::Invalid(_))
    ));
    assert!(matches!(
        run(&[("p", vec![1.0, f64::INFINITY])], &[]),
        Err(PlotError::NonFinite { index: 1, .. })
    ));
    assert!(matches!(run(&[], &[]), Err(PlotError::Empty(_))));
    let ok = [("p", vec![1.0, 2.0])];
    assert!(matches!(
        run(&ok, &[(2, vec![(0.0, 1.0)], "s".into())]),
        Err(PlotError::Invalid(msg)) if msg.contains("model 2 of 2")
    ));
    assert!(matches!(
        run(&ok, &[(0, vec![(0.0, 1.0), (1.0, f64::NAN)], "s".into())]),
        Err(PlotError::NonFinite { index: 1, .. })
    ));
    assert!(matches!(
        run(&ok, &[(0, vec![], "s".into())]),
        Err(PlotError::Empty(_))
    ));
}

#[test]
fn decade_labels() {
    // One notation on every axis: never "0.001" beside "10⁻⁴".
    assert_eq!(decade_label(-3), "10⁻³");
    assert_eq!(decade_label(-4), "10⁻⁴");
    assert_eq!(decade_label(0), "10⁰");
    assert_eq!(decade_label(4), "10⁴");
    assert_eq!(decade_label(5), "10⁵");
    assert_eq!(decade_label(-12), "10⁻¹²");
}

/// Fifteen cells swimming along +x at different speeds, each a wavy 50 µm flagellum behind an
/// elliptical head outline.
fn swimming_frames(n_cells: usize, n_frames: usize) -> (Vec<Vec<TileLines>>, Vec<String>) {
    let mut trails: Vec<Vec<[f64; 3]>> = vec![Vec::new(); n_cells];
    let mut frames = Vec::new();
    let mut captions = Vec::new();
    for f in 0..n_frames {
        let t = f as f64 * 0.05;
        let mut tiles = Vec::new();
        for c in 0..n_cells {
            let v = 20.0 + 3.0 * c as f64;
            let head = [v * t, 8.0 * (0.7 * t + c as f64).sin(), 0.0];
            trails[c].push(head);
            let phase = 2.0 * std::f64::consts::PI * 20.0 * t;
            let flag: Vec<[f64; 3]> = (0..=40)
                .map(|k| {
                    let s = 50.0 * k as f64 / 40.0;
                    [
                        head[0] - 3.0 - s,
                        head[1] + 0.12 * s * (0.2 * s - phase).sin(),
                        0.0,
                    ]
                })
                .collect();
            let outline: Vec<[f64; 3]> = (0..=24)
                .map(|k| {
                    let a = 2.0 * std::f64::consts::PI * k as f64 / 24.0;
                    [head[0] + 2.5 * a.cos(), head[1] + 1.5 * a.sin(), 0.0]
                })
                .collect();
            tiles.push(TileLines {
                lines: vec![flag, outline],
                trail: trails[c].clone(),
                centre: head,
            });
        }
        frames.push(tiles);
        captions.push(format!("t = {t:.2} s"));
    }
    (frames, captions)
}

#[test]
fn tiled_gif_frames_and_size() {
    let m = models(15);
    let (frames, captions) = swimming_frames(15, 12);
    let path = out_dir().join("s1_tiles.gif");
    let t0 = std::time::Instant::now();
    tiled_gif(
        &path,
        "15 cell models swimming (co-moving views)",
        &m,
        &frames,
        &captions,
        120.0,
        50,
    )
    .unwrap();
    eprintln!("tiled gif, 12 frames: {:.3} s", t0.elapsed().as_secs_f64());
    let size = tiled_frame_size(15);
    assert_eq!(size, (1200, 852));
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts
        .read_info(std::io::BufReader::new(std::fs::File::open(&path).unwrap()))
        .unwrap();
    assert_eq!((dec.width() as u32, dec.height() as u32), size);
    let mut n = 0;
    let mut first: Option<Vec<u8>> = None;
    while let Some(frame) = dec.read_next_frame().unwrap() {
        assert_eq!(frame.delay, 5);
        if n == 0 {
            assert_eq!((frame.width as u32, frame.height as u32), size);
            first = Some(frame.buffer.to_vec());
        }
        n += 1;
    }
    assert_eq!(n, 12);
    // The first frame shows every model's colour (tile swatch and cell lines).
    let first = first.unwrap();
    for mm in &m {
        let c = mm.color;
        let k = first
            .chunks_exact(4)
            .filter(|p| p[0] == c[0] && p[1] == c[1] && p[2] == c[2])
            .count();
        assert!(k >= 150, "model {} colour: {k} pixels", mm.id);
    }
}

#[test]
fn tiled_gif_rejects_bad_input() {
    let m = models(3);
    let path = out_dir().join("bad_tiles.gif");
    let (frames, captions) = swimming_frames(3, 2);
    assert!(matches!(
        tiled_gif(&path, "t", &m[..2], &frames, &captions, 100.0, 50),
        Err(PlotError::Invalid(msg)) if msg.contains("3 tiles for 2 models")
    ));
    assert!(matches!(
        tiled_gif(&path, "t", &m, &frames, &captions[..1], 100.0, 50),
        Err(PlotError::Invalid(_))
    ));
    assert!(matches!(
        tiled_gif(&path, "t", &m, &frames, &captions, 0.0, 50),
        Err(PlotError::Invalid(_))
    ));
    assert!(matches!(
        tiled_gif(&path, "t", &m, &[], &[], 100.0, 50),
        Err(PlotError::Empty(_))
    ));
    let mut bad = frames.clone();
    bad[1][2].trail[0][1] = f64::NAN;
    assert!(matches!(
        tiled_gif(&path, "t", &m, &bad, &captions, 100.0, 50),
        Err(PlotError::NonFinite { what, index: 0 }) if what.contains("frame 1 cell 2 (C) trail")
    ));
    assert!(!path.exists());
}

#[test]
fn ffmpeg_lookup_and_mp4_rules() {
    let dir = out_dir().join("fake-bin");
    let empty = out_dir().join("empty-bin");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::create_dir_all(&empty).unwrap();
    // An empty PATH directory, or no PATH at all: no ffmpeg.
    assert_eq!(find_ffmpeg(Some(empty.as_os_str())), None);
    assert_eq!(find_ffmpeg(None), None);
    let m = models(2);
    let (frames, captions) = swimming_frames(2, 3);
    let out = out_dir().join("none.mp4");
    let r = tiled_mp4_using(None, &out, "t", &m, &frames, &captions, 100.0, 10).unwrap();
    assert_eq!(r, None);
    assert!(!out.exists());
    // A failing "ffmpeg" is found on the PATH and its stderr tail is reported.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let fake = dir.join("ffmpeg");
        std::fs::write(
            &fake,
            "#!/bin/sh\necho 'line one' >&2\necho 'Unknown encoder x' >&2\nexit 3\n",
        )
        .unwrap();
        std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
        let path_var = std::env::join_paths([empty.clone(), dir.clone()]).unwrap();
        assert_eq!(find_ffmpeg(Some(&path_var)), Some(fake.clone()));
        let out = out_dir().join("fails.mp4");
        let err =
            tiled_mp4_using(Some(&fake), &out, "t", &m, &frames, &captions, 100.0, 10).unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains("Unknown encoder x") && msg.contains("line one"),
            "{msg}"
        );
        assert!(!out.exists());
        // The frame scratch directory is cleaned up.
        let leftovers = std::fs::read_dir(out_dir())
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .starts_with(".fails.mp4.frames-")
            })
            .count();
        assert_eq!(leftovers, 0);
    }
    // A real ffmpeg, if this machine has one: a playable file appears.
    if find_ffmpeg(std::env::var_os("PATH").as_deref()).is_some() {
        let out = out_dir().join("s1_tiles.mp4");
        let r = tiled_mp4(&out, "t", &m, &frames, &captions, 100.0, 10).unwrap();
        assert_eq!(r.as_deref(), Some(out.as_path()));
        let bytes = std::fs::read(&out).unwrap();
        assert!(bytes.len() > 1000 && &bytes[4..8] == b"ftyp", "not an MP4");
    }
}

#[test]
fn pvd_series_lists_frames_and_places_vertices() {
    use quick_xml::events::Event;
    use vtkio::model::DataSet;
    let cell = spermsim::morphology::preset("A").unwrap().cell;
    let opts = MeshOptions {
        resolution: 4,
        axoneme: false,
    };
    let geo = CellGeometry::build(&cell, None, &opts).unwrap();
    let frames: Vec<(f64, Vec<spermsim::geometry::Part>, DQuat, DVec3)> = (0..4)
        .map(|i| {
            let t = 0.025 * i as f64;
            let q = DQuat::from_axis_angle(DVec3::new(0.3, -0.2, 1.0).normalize(), 0.4 * i as f64);
            let tr = DVec3::new(40e-6 * t, 5e-6 * (3.0 * t).sin(), -2e-6 * t);
            (t, geo.parts.clone(), q, tr)
        })
        .collect();
    let dir = out_dir().join("pvd");
    let _ = std::fs::remove_dir_all(&dir);
    let pvd = write_pvd_series(&dir, "normal", &frames).unwrap();
    assert_eq!(pvd, dir.join("normal.pvd"));
    let xml = std::fs::read_to_string(&pvd).unwrap();
    let mut reader = quick_xml::Reader::from_str(&xml);
    let (mut collection, mut sets) = (false, Vec::new());
    loop {
        match reader.read_event().unwrap() {
            Event::Start(e) if e.name().as_ref() == "VTKFile" => {
                let ty = e.try_get_attribute("type").unwrap().unwrap();
                collection = ty.value.as_ref() == "Collection";
            }
            Event::Empty(e) if e.name().as_ref() == "DataSet" => {
                let get = |k: &str| e.try_get_attribute(k).unwrap().unwrap().value.to_string();
                sets.push((get("timestep").parse::<f64>().unwrap(), get("file")));
            }
            Event::Eof => break,
            _ => {}
        }
    }
    assert!(collection);
    assert_eq!(sets.len(), 4);
    for (i, (t, file)) in sets.iter().enumerate() {
        assert_eq!(*t, frames[i].0, "time of frame {i}");
        assert_eq!(file, &format!("normal_{i:05}.vtu"));
        let vtk = vtkio::Vtk::import(dir.join(file)).unwrap();
        let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
            panic!("not an unstructured grid")
        };
        let piece = pieces[0].load_piece_data(None).unwrap();
        let pts: Vec<f64> = piece.points.cast_into::<f64>().unwrap();
        let n_vertices: usize = geo.parts.iter().map(|p| p.mesh.vertices.len()).sum();
        assert_eq!(pts.len(), 3 * n_vertices);
        // Vertex 7 of the head and the last vertex of the last part, placed by q·v + t (µm).
        let (_, parts, q, tr) = &frames[i];
        let last = parts.last().unwrap().mesh.vertices.len() - 1;
        for (k, v) in [
            (7, parts[0].mesh.vertices[7]),
            (n_vertices - 1, parts.last().unwrap().mesh.vertices[last]),
        ] {
            let want = (*q * v + *tr) * 1e6;
            let got = DVec3::new(pts[3 * k], pts[3 * k + 1], pts[3 * k + 2]);
            // Six decimals in µm: exact to 0.5e-6 µm.
            assert!(
                (got - want).abs().max_element() <= 0.51e-6,
                "frame {i} vertex {k}: {got} vs {want}"
            );
        }
    }
    // Bad frames are errors naming the frame.
    let mut bad = frames.clone();
    bad[2].0 = 0.0;
    let e = write_pvd_series(&dir, "bad", &bad).unwrap_err().to_string();
    assert!(e.contains("frame 2") && e.contains("before"), "{e}");
    let mut bad = frames.clone();
    bad[1].3.x = f64::NAN;
    assert!(write_pvd_series(&dir, "bad", &bad)
        .unwrap_err()
        .to_string()
        .contains("frame 1"));
    let mut bad = frames.clone();
    bad[3].2 = DQuat::from_xyzw(0.0, 0.0, 0.0, 2.0);
    assert!(write_pvd_series(&dir, "bad", &bad)
        .unwrap_err()
        .to_string()
        .contains("unit quaternion"));
    assert!(write_pvd_series(&dir, "bad", &[]).is_err());
    assert!(!dir.join("bad.pvd").exists());
}

#[test]
fn animation_mp4_rules() {
    use spermsim_cli::plot::study::{animation_mp4, animation_mp4_using};
    use spermsim_cli::plot::{Curve3, Projection};
    let frames: Vec<Vec<Curve3>> = (0..4)
        .map(|f| {
            let pts = (0..=30)
                .map(|k| {
                    let s = k as f64;
                    [s, 3.0 * (0.3 * s - 0.8 * f as f64).sin(), 0.0]
                })
                .collect();
            vec![Curve3::new("normal", pts)]
        })
        .collect();
    let captions: Vec<String> = (0..4).map(|f| format!("t = {f}")).collect();
    let labels = ["x (µm)", "y (µm)", "z (µm)"];
    let out = out_dir().join("s5.mp4");
    let none = animation_mp4_using(
        None,
        &out,
        "t",
        labels,
        &frames,
        &captions,
        Projection::Xy,
        10,
    );
    assert_eq!(none.unwrap(), None);
    // Bad input is an error whether or not ffmpeg exists.
    assert!(matches!(
        animation_mp4_using(
            None,
            &out,
            "t",
            labels,
            &frames,
            &captions[..2],
            Projection::Xy,
            10
        ),
        Err(PlotError::Invalid(_))
    ));
    let mut bad = frames.clone();
    bad[3][0].points[5][2] = f64::NAN;
    assert!(matches!(
        animation_mp4_using(None, &out, "t", labels, &bad, &captions, Projection::Xy, 10),
        Err(PlotError::NonFinite { index: 5, .. })
    ));
    if find_ffmpeg(std::env::var_os("PATH").as_deref()).is_some() {
        let r = animation_mp4(&out, "t", labels, &frames, &captions, Projection::Xy, 10).unwrap();
        assert_eq!(r.as_deref(), Some(out.as_path()));
        let bytes = std::fs::read(&out).unwrap();
        assert!(bytes.len() > 1000 && &bytes[4..8] == b"ftyp", "not an MP4");
        assert!(matches!(
            animation_mp4(&out, "t", labels, &frames, &captions, Projection::Xy, 0),
            Err(PlotError::Invalid(_))
        ));
    }
}

/// Decodes a GIF into full RGBA canvases, one per frame (frames are composited onto the
/// previous canvas, as the GIF's `Keep` disposal says).
fn gif_canvases(path: &Path) -> Vec<Vec<u8>> {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts
        .read_info(std::io::BufReader::new(std::fs::File::open(path).unwrap()))
        .unwrap();
    let (w, h) = (dec.width() as usize, dec.height() as usize);
    let mut canvas = vec![0u8; w * h * 4];
    let mut out = Vec::new();
    while let Some(f) = dec.read_next_frame().unwrap() {
        let (l, t, fw) = (f.left as usize, f.top as usize, f.width as usize);
        for y in 0..f.height as usize {
            let src = &f.buffer[y * fw * 4..(y + 1) * fw * 4];
            let at = ((t + y) * w + l) * 4;
            canvas[at..at + fw * 4].copy_from_slice(src);
        }
        out.push(canvas.clone());
    }
    out
}

#[test]
fn tiled_gif_parallel_encoding_keeps_frame_order() {
    // 30 frames span two parallel batches; every composited frame must equal that frame
    // rendered alone.
    let m = models(6);
    let (frames, captions) = swimming_frames(6, 30);
    let path = out_dir().join("order.gif");
    tiled_gif(&path, "order", &m, &frames, &captions, 90.0, 20).unwrap();
    let all = gif_canvases(&path);
    assert_eq!(all.len(), 30);
    for k in [0, 1, 23, 24, 29] {
        let single = out_dir().join(format!("order_{k}.gif"));
        tiled_gif(
            &single,
            "order",
            &m,
            &frames[k..k + 1],
            &captions[k..k + 1],
            90.0,
            20,
        )
        .unwrap();
        let alone = gif_canvases(&single);
        assert!(
            all[k] == alone[0],
            "frame {k} differs from its lone rendering"
        );
        if k > 0 {
            assert!(all[k] != all[k - 1], "frame {k} repeats frame {}", k - 1);
        }
    }
}

#[test]
fn kinetics_figure_one_model_and_ten_panels() {
    // One model, two panels: a one-row grid, and the legend still names the model.
    let m = models(1);
    let panels = vec![
        BarPanel {
            title: "(a) speed".into(),
            y_label: "speed (µm/s)".into(),
            values: vec![48.0],
        },
        BarPanel {
            title: "(b) angular velocity".into(),
            y_label: "ω (rad/s)".into(),
            values: vec![0.0],
        },
    ];
    let files = kinetics_figure(
        &out_dir().join("kinetics_one"),
        "One model",
        &m,
        &panels,
        None,
    )
    .unwrap();
    assert_figure(
        &files,
        KINETICS_SIZE,
        &[m[0].color],
        5000,
        &["A normal", "(b) angular velocity"],
    );
    // Fifteen models, nine panels and the grouped one: a 4 × 3 grid.
    let m = models(15);
    let mut panels = kinetics_panels(15);
    panels.push(BarPanel {
        title: "(h) a measure with a rather long title that must shrink to fit".into(),
        y_label: "power (W)".into(),
        values: (0..15).map(|i| 1e-15 * (1.0 + i as f64)).collect(),
    });
    panels.push(BarPanel {
        title: "(i) signed".into(),
        y_label: "value (1)".into(),
        values: (0..15).map(|i| -(i as f64)).collect(),
    });
    let f: Vec<f64> = (0..15).map(|i| 1.0 + i as f64).collect();
    let files = kinetics_figure(
        &out_dir().join("kinetics_ten"),
        "Ten panels",
        &m,
        &panels,
        Some((
            "(j) grouped",
            "momentum (kg m/s)",
            ("forward", &f),
            ("lateral", &f),
        )),
    )
    .unwrap();
    let colours: Vec<[u8; 3]> = m.iter().map(|m| m.color).collect();
    assert_figure(
        &files,
        KINETICS_SIZE,
        &colours,
        1000,
        &["(i) signed", "(j) grouped", "power (W)"],
    );
}

/// Every PNG directly in `dir` (figure stems, sorted).
fn png_stems(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "png").then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    v.sort();
    v
}

/// Whether an axis title names its unit: `quantity (unit)`, or is the categorical model axis.
fn has_unit(label: &str) -> bool {
    label == "<categories>"
        || label == "cell model"
        || (label.ends_with(')') && label.contains(" (") && {
            let inner = &label[label.rfind(" (").unwrap() + 2..label.len() - 1];
            !inner.trim().is_empty()
        })
}

#[derive(clap::Parser)]
struct StudyCli {
    #[command(flatten)]
    args: spermsim_cli::commands::study::Args,
}

/// Renders every figure of a small study, a wall run, a small sweep and the wall study in one
/// recording, and checks that no text leaves its canvas, that every axis title names a unit,
/// that every figure has a number and caption in `plot::captions` which its title starts with,
/// and that the two study reports print each caption.
#[test]
fn every_figure_is_numbered_captioned_unclipped_and_has_units() {
    use clap::Parser;
    use spermsim_cli::plot::captions::{caption, CAPTIONS};
    let root = out_dir().join("all-figures");
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    let (study_dir, wall_dir, run_dir, sweep_dir) = (
        root.join("study"),
        root.join("wall"),
        root.join("run"),
        root.join("sweep"),
    );
    // The sweep's points run in the binary (its own process); its map is redrawn in the
    // recording by `collect` below.
    let sweep_toml = root.join("sweep.toml");
    std::fs::write(
        &sweep_toml,
        "keep = \"summary\"\n[base.cell]\npreset = \"A\"\n[base.hydro]\nmethod = \"rft\"\n\
         [base.run]\nduration_s = 0.3\n[base.output]\nfigures = false\ngif = false\n\
         [design]\nkind = \"grid\"\nseed = 1\nseeds = \"common\"\n\
         [[axis]]\nkey = \"cell.head_scale\"\nvalues = [0.8, 1.0]\n\
         [[axis]]\nkey = \"cell.tail_scale\"\nvalues = [0.8, 1.0]\n\
         [reach]\ndistance_um = 50.0\nwindow_s = 20.0\ncells = 10\n",
    )
    .unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_spermsim"))
        .arg("sweep")
        .arg(&sweep_toml)
        .arg("--out")
        .arg(&sweep_dir)
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let run_toml = root.join("wall-run.toml");
    std::fs::write(
        &run_toml,
        "[cell]\npreset = \"A\"\n[hydro]\nmethod = \"stokeslet\"\n[boundary]\nkind = \"wall\"\n\
         wall_z_um = -2.0\n[run]\nduration_s = 0.03\nsteps_per_period = 40\n\
         initial_position_um = [5.0, -3.0, 6.0]\n[output]\ngif = false\n",
    )
    .unwrap();
    let study = |extra: &[&str], out: &Path| {
        let mut argv: Vec<String> = vec!["study".into(), "--quiet".into(), "--out".into()];
        argv.push(out.display().to_string());
        argv.extend(extra.iter().map(|s| s.to_string()));
        StudyCli::try_parse_from(argv).unwrap().args
    };
    let free = study(
        &[
            "--cells",
            "A,O",
            "--duration-s",
            "1",
            "--predict-minutes",
            "1",
            "--population",
            "6",
            "--direct",
            "quick",
            "--direct-horizon-s",
            "1",
            "--sensitivity",
            "cheap",
            "--seeds",
            "2",
            "--no-videos",
        ],
        &study_dir,
    );
    // The wall study through the library with a coarse period map (36 nodes instead of
    // 2312): the same figure and report code, a fraction of the cost.
    let mut wall_cfg = spermsim::study::near_wall::NearWallConfig::default();
    wall_cfg.cells.retain(|(id, _)| id == "A");
    wall_cfg.direct_s = 0.1;
    wall_cfg.prediction_s = 30.0;
    wall_cfg.heights_m = Some(vec![5e-6, 10e-6, 20e-6, 40e-6]);
    wall_cfg.pitches_rad = [-10.0f64, 0.0, 10.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    wall_cfg.rolls = 3;
    let run = spermsim_cli::commands::run::Args::try_parse_from([
        "run".to_string(),
        run_toml.display().to_string(),
        "--out".into(),
        run_dir.display().to_string(),
        "--quiet".into(),
    ])
    .unwrap();
    let (r, texts, axes) = spermsim_cli::plot::record_layout(|| {
        spermsim_cli::commands::study::run(&free)?;
        let w = spermsim::study::near_wall::run_near_wall(&wall_cfg, &|_, _| {})
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        std::fs::create_dir_all(&wall_dir)?;
        let figs =
            spermsim_cli::commands::study::near_wall::write_figures(&wall_dir, &w, &wall_cfg)?;
        spermsim_cli::commands::study::near_wall::write_report(
            &wall_dir, &w, &wall_cfg, &figs, 1.0,
        )?;
        spermsim_cli::commands::run::run(&run)?;
        spermsim_cli::commands::sweep::collect::collect(&sweep_dir)?;
        anyhow::Ok(())
    });
    r.unwrap();

    // Which figures exist: each must have an entry, and its title must start with the number.
    let sets = [
        (study_dir.join("figures"), Some(study_dir.join("report.md"))),
        (wall_dir.join("figures"), Some(wall_dir.join("report.md"))),
        (run_dir.clone(), None),
        (sweep_dir.clone(), None),
    ];
    let mut seen = Vec::new();
    for (dir, report) in &sets {
        let stems = png_stems(dir);
        assert!(!stems.is_empty(), "no figure in {}", dir.display());
        let report = report.as_ref().map(|r| std::fs::read_to_string(r).unwrap());
        for stem in stems {
            let c = caption(&stem).unwrap_or_else(|| panic!("{stem}: no entry in plot::captions"));
            let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
            let title = format!("Fig. {}: ", c.number);
            assert!(
                svg_texts(&svg).iter().any(|t| t.starts_with(&title)),
                "{stem}: no title starting with `{title}`"
            );
            if let Some(md) = &report {
                assert!(
                    md.contains(&format!("Fig. {}", c.number)) && md.contains(c.caption),
                    "{stem}: the report lacks its caption"
                );
            }
            seen.push(stem);
        }
    }
    // Every expected figure was drawn, and every caption belongs to a figure that was.
    for stem in [
        "fig4_clamped_beat",
        "fig5_normal_swimming",
        "fig5_normal_head_path",
        "fig6_paths",
        "fig7_kinetics",
        "fig8_15min_paths",
        "fig8_polynomial_paths",
        "prediction_error",
        "population_progress",
        "population_paths_normal",
        "sensitivity",
        "accumulation",
        "window_height",
        "paths_from_above",
        "window_from_above",
        "head_path",
        "height",
        "pitch",
        "path_from_above",
        "map",
    ] {
        assert!(
            seen.iter().any(|s| s == stem),
            "{stem} was not drawn: {seen:?}"
        );
    }
    for c in CAPTIONS {
        assert!(
            seen.iter().any(|s| s == c.stem),
            "caption of an undrawn figure {}",
            c.stem
        );
        assert!(
            !c.caption.is_empty() && c.caption.ends_with('.'),
            "{}",
            c.stem
        );
        let first = c.caption.chars().next().unwrap();
        assert!(first.is_uppercase(), "{}: caption in sentence case", c.stem);
    }

    // No text leaves its canvas.
    assert!(texts.len() > 500, "{} texts recorded", texts.len());
    let off: Vec<String> = texts
        .iter()
        .filter(|t| !t.fits())
        .map(|t| format!("{:?} at {:?} on {:?}", t.text, t.bounds, t.canvas))
        .collect();
    assert!(
        off.is_empty(),
        "{} texts off the canvas:\n{}",
        off.len(),
        off.join("\n")
    );
    // Every axis names its quantity and unit.
    assert!(axes.len() > 60, "{} panels recorded", axes.len());
    let bad: Vec<String> = axes
        .iter()
        .flat_map(|a| [&a.x, &a.y])
        .filter(|l| !has_unit(l))
        .map(|l| format!("{l:?}"))
        .collect();
    assert!(
        bad.is_empty(),
        "axis titles without a unit: {}",
        bad.join(", ")
    );
}

#[test]
fn axis_unit_rule() {
    assert!(has_unit("x (µm)"));
    assert!(has_unit("error / distance travelled (fraction)"));
    assert!(has_unit("cell model"));
    assert!(!has_unit("progress"));
    assert!(!has_unit("µm"));
    assert!(!has_unit("x ()"));
    assert!(!has_unit(""));
}
