//! The interactive 3D page (`viewer.html`): written for a run, self-contained, small, and —
//! opened from disk in headless Chromium — drawn without a console error, with the cell's head
//! where the page says it projects, and with time advancing.
//!
//! The browser checks need Chromium (`/usr/bin/chromium`, Debian's package, which `.ci/run`
//! installs). Without it they are skipped with a note, unless `SPERMSIM_CHROMIUM_REQUIRED=1`
//! (set by `.ci/run`), where a missing browser is a failure.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_spermsim"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "spermsim-viewer-test-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const RUN: &str = r#"
[cell]
preset = "A"
[head]
resistance = "exact"
[run]
duration_s = 2.0
steps_per_period = 40
[output]
figures = false
gif = false
"#;

/// A short run and its page from `spermsim view`.
fn run_with_page(name: &str) -> (PathBuf, PathBuf) {
    let dir = scratch(name);
    let cfg = dir.join("run.toml");
    std::fs::write(&cfg, RUN).unwrap();
    let out = dir.join("out");
    let o = bin()
        .args(["run", cfg.to_str().unwrap(), "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = bin().arg("view").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let page = out.join("viewer.html");
    assert!(page.is_file());
    (out, page)
}

#[test]
fn view_writes_a_self_contained_page_listed_in_the_marker() {
    let (out, page) = run_with_page("page");
    let html = std::fs::read_to_string(&page).unwrap();
    let size = html.len();
    assert!(size < 5_000_000, "viewer.html is {size} bytes");
    // Self-contained: three.js inline, no network address, no external script or stylesheet.
    assert!(html.contains("Copyright 2010-2022 Three.js Authors"));
    assert!(html.contains("OrbitControls"));
    for bad in [
        "<script src",
        "<link ",
        "src=\"http",
        "href=\"http",
        "url(http",
    ] {
        assert!(!html.contains(bad), "the page refers outside itself: {bad}");
    }
    let marker = std::fs::read_to_string(out.join(".spermsim-output")).unwrap();
    assert!(marker.contains("\"viewer.html\""), "{marker}");
    // The page is spermsim's: a second `view` replaces it without --force.
    let o = bin().arg("view").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn view_refuses_what_is_not_a_run_with_one_line() {
    let dir = scratch("bad");
    for (what, setup) in [
        ("missing", None),
        ("empty", Some("")),
        ("not json", Some("{")),
    ] {
        let d = dir.join(what.replace(' ', "_"));
        if let Some(text) = setup {
            std::fs::create_dir_all(&d).unwrap();
            std::fs::write(d.join("summary.json"), text).unwrap();
        }
        let o = bin().arg("view").arg(&d).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{what}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{what}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(!d.join("viewer.html").exists(), "{what}: partial page left");
    }
}

// ---------------------------------------------------------------- in a real browser

fn chromium() -> Option<PathBuf> {
    let required = std::env::var("SPERMSIM_CHROMIUM_REQUIRED").is_ok_and(|v| v == "1");
    for p in ["/usr/bin/chromium", "/usr/bin/chromium-browser"] {
        if Path::new(p).exists() {
            return Some(PathBuf::from(p));
        }
    }
    assert!(
        !required,
        "SPERMSIM_CHROMIUM_REQUIRED=1 but no Chromium at /usr/bin/chromium"
    );
    eprintln!("note: Chromium not installed; the viewer's browser checks are skipped");
    None
}

/// Headless Chromium on `url` with `extra` arguments (a virtual time budget, a screenshot or
/// the DOM), as the machine's closed network needs it.
fn browse(chrome: &Path, profile: &Path, url: &str, extra: &[&str]) -> std::process::Output {
    Command::new(chrome)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--window-size=900,650",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(url)
        .output()
        .unwrap()
}

/// The page's own status line (`<pre id="status">`): JSON written every frame.
fn status(chrome: &Path, profile: &Path, url: &str, budget_ms: u32) -> serde_json::Value {
    let o = browse(
        chrome,
        profile,
        url,
        &["--dump-dom", &format!("--virtual-time-budget={budget_ms}")],
    );
    let dom = String::from_utf8_lossy(&o.stdout);
    let start = dom
        .find("<pre id=\"status\">")
        .unwrap_or_else(|| panic!("no status in the DOM:\n{}", &dom[..dom.len().min(2000)]))
        + "<pre id=\"status\">".len();
    let end = start + dom[start..].find("</pre>").unwrap();
    serde_json::from_str(&dom[start..end].replace("&quot;", "\"")).unwrap()
}

fn screenshot(chrome: &Path, profile: &Path, url: &str, file: &Path) -> (u32, u32, Vec<u8>) {
    let o = browse(
        chrome,
        profile,
        url,
        &[
            &format!("--screenshot={}", file.display()),
            "--virtual-time-budget=2000",
        ],
    );
    assert!(
        file.exists(),
        "no screenshot: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(file).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let rgb: Vec<u8> = buf[..info.buffer_size()]
        .chunks(channels)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    (info.width, info.height, rgb)
}

#[test]
fn the_page_draws_the_cell_and_plays_in_headless_chromium() {
    let Some(chrome) = chromium() else { return };
    let (out, page) = run_with_page("browser");
    let profile = out.join("chromium-profile");
    let url = format!("file://{}", page.display());

    // Paused at t = 1 s: no error, and the head drawn where the page projects it.
    let at = |t: f64| format!("{url}?t={t}&paused");
    let s = status(&chrome, &profile, &at(1.0), 1500);
    assert_eq!(s["errors"], serde_json::json!([]), "console errors: {s}");
    assert_eq!(s["ready"], true, "{s}");
    // As a fraction of the canvas: `--dump-dom` and `--screenshot` lay the page out in
    // viewports of different heights.
    let frac = s["head_frac"].as_array().unwrap();
    let (w, h, img) = screenshot(&chrome, &profile, &at(1.0), &out.join("a.png"));
    let hx = frac[0].as_f64().unwrap() * w as f64;
    let hy = frac[1].as_f64().unwrap() * h as f64;
    assert!(
        hx > 0.0 && hy > 0.0 && hx < w as f64 && hy < h as f64,
        "head at ({hx}, {hy})"
    );
    // The head's colour (#d9772b, shaded): red well above blue, within 8 px of its centre.
    let mut head_pixels = 0;
    for y in (hy as i64 - 8).max(0)..(hy as i64 + 8).min(h as i64) {
        for x in (hx as i64 - 8).max(0)..(hx as i64 + 8).min(w as i64) {
            let i = 3 * (y as usize * w as usize + x as usize);
            let (r, g, b) = (img[i] as i32, img[i + 1] as i32, img[i + 2] as i32);
            if r - b > 80 && r > g && g > b {
                head_pixels += 1;
            }
        }
    }
    assert!(
        head_pixels >= 20,
        "{head_pixels} head-coloured pixels around ({hx:.0}, {hy:.0})"
    );

    // Another time draws another picture.
    let (_, _, later) = screenshot(&chrome, &profile, &at(1.6), &out.join("b.png"));
    let differing = img
        .chunks(3)
        .zip(later.chunks(3))
        .filter(|(a, b)| a != b)
        .count();
    assert!(
        differing > 200,
        "{differing} pixels differ between t = 1 s and t = 1.6 s"
    );

    // Playing, time advances on its own.
    // A quarter of real time: 2.5 s of page time is 0.6 s of the 2 s run (it loops at the end).
    let s = status(&chrome, &profile, &format!("{url}?rate=0.25"), 2500);
    assert_eq!(s["errors"], serde_json::json!([]), "console errors: {s}");
    assert!(s["frames"].as_u64().unwrap() >= 2, "{s}");
    assert!(s["t"].as_f64().unwrap() > 0.05, "time did not advance: {s}");
}

#[test]
fn a_study_writes_its_models_side_by_side() {
    let dir = scratch("study");
    let out = dir.join("study");
    let o = bin()
        .args([
            "study",
            "--cells",
            "A,O",
            "--population",
            "0",
            "--sensitivity",
            "none",
            "--direct",
            "none",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let html = std::fs::read_to_string(out.join("viewer.html")).unwrap();
    assert!(html.len() < 5_000_000, "{} bytes", html.len());
    let start = html.find("id=\"data\">").unwrap() + "id=\"data\">".len();
    let end = start + html[start..].find("</script>").unwrap();
    let data: serde_json::Value = serde_json::from_str(&html[start..end]).unwrap();
    let models = data["models"].as_array().unwrap();
    assert_eq!(models.len(), 2);
    assert_eq!(models[0]["id"], "A");
    assert_eq!(models[1]["id"], "O");
    // One body-frame period of the flagellum, posed by the head at about 12 instants per
    // period (a whole number of the run's steps apart).
    assert_eq!(models[0]["period_s"].as_f64().unwrap(), 0.05);
    assert_eq!(models[0]["phases"], 32);
    let poses = models[0]["t"].as_str().unwrap().len() * 3 / 4 / 4;
    let per_period = poses as f64 / (17.0 / 0.05);
    assert!(
        (10.0..=14.0).contains(&per_period),
        "{poses} poses for 17 s"
    );
}
