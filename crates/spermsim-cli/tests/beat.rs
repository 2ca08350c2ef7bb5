//! `spermsim beat`: outputs, CSV round trip, and one-line errors naming file and line.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_spermsim"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("spermsim-beat-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn report(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("beat.json")).unwrap()).unwrap()
}

fn run_ok(args: &[&str]) {
    let o = bin().args(args).output().unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn run_err(args: &[&str]) -> String {
    let o = bin().args(args).output().unwrap();
    assert!(!o.status.success(), "{args:?} should fail");
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one-line error expected: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    err
}

#[test]
fn default_beat_writes_csv_and_json_and_round_trips() {
    let d = scratch("default");
    let out = d.join("normal");
    run_ok(&["beat", "--preset", "normal", "--out", out.to_str().unwrap()]);
    let r = report(&out);
    // Calibrated defaults (docs/swimming.md): 20 Hz, λ = 55 µm, head-frame amplitude 14.3 µm.
    assert_eq!(r["beat_frequency_hz"].as_f64().unwrap(), 20.0);
    let amp = r["max_amplitude_um"].as_f64().unwrap();
    assert!((amp - 14.3).abs() < 0.25, "{amp}");
    let lam = r["flagellar_wavelength_um"].as_f64().unwrap();
    assert!((lam - 55.0).abs() < 5.0, "{lam}");
    let csv = std::fs::read_to_string(out.join("waveform.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), "t_s,s_um,x_um,y_um,z_um");
    assert_eq!(lines.count(), 200 * 101);
    // The Fig. 4 analog (PNG + SVG) and the one-beat animation.
    for f in ["waveform.png", "waveform.svg", "beat.gif"] {
        let len = std::fs::metadata(out.join(f)).map(|m| m.len()).unwrap_or(0);
        assert!(len > 10_000, "{f} missing or empty ({len} bytes)");
    }
    let svg = std::fs::read_to_string(out.join("waveform.svg")).unwrap();
    assert!(
        svg.contains("x–y projection") && svg.contains("µm"),
        "SVG lacks its panel text"
    );
    // No temporary directory is left behind.
    let left: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 1, "{left:?}");

    // Feed the CSV back in: the measures agree.
    let back = d.join("back");
    run_ok(&[
        "beat",
        "--preset",
        "normal",
        "--beat",
        out.join("waveform.csv").to_str().unwrap(),
        "--out",
        back.to_str().unwrap(),
    ]);
    let b = report(&back);
    assert_eq!(b["model"], "waveform_csv");
    assert!((b["beat_frequency_hz"].as_f64().unwrap() - 20.0).abs() < 1e-6);
    assert!((b["max_amplitude_um"].as_f64().unwrap() - amp).abs() < 1e-3 * amp);
    assert!((b["flagellar_wavelength_um"].as_f64().unwrap() - lam).abs() < 1e-2 * lam);
    assert!((b["period_s"].as_f64().unwrap() - r["period_s"].as_f64().unwrap()).abs() < 1e-9);

    // The same via a [beat] table with model = "waveform_csv"; a rerun replaces the output.
    let cfg = d.join("measured.toml");
    std::fs::write(
        &cfg,
        "[beat]\nmodel = \"waveform_csv\"\npath = \"normal/waveform.csv\"\nperiod_s = 0.05\n",
    )
    .unwrap();
    run_ok(&[
        "beat",
        "--preset",
        "A",
        "--beat",
        cfg.to_str().unwrap(),
        "--out",
        back.to_str().unwrap(),
    ]);
    assert_eq!(report(&back)["model"], "waveform_csv");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn beat_tables_select_the_model() {
    let d = scratch("models");
    for (m, extra) in [
        ("planar_wave", "frequency_hz = 12.0\n"),
        ("helical_wave", ""),
        ("activated_wave", ""),
        ("switch_point", "frequency_hz = 18.0\ndynein_nodes = 50\n"),
    ] {
        let cfg = d.join(format!("{m}.toml"));
        std::fs::write(
            &cfg,
            format!("[swim]\nduration_s = 1.0\n\n[beat]\nmodel = \"{m}\"\n{extra}"),
        )
        .unwrap();
        let out = d.join(m);
        run_ok(&[
            "beat",
            "--preset",
            "normal",
            "--beat",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--snapshots",
            "64",
        ]);
        let r = report(&out);
        assert_eq!(r["model"], m);
        let f = if m == "planar_wave" {
            12.0
        } else if m == "switch_point" {
            18.0
        } else {
            15.0
        };
        assert!(
            (r["beat_frequency_hz"].as_f64().unwrap() - f).abs() < 1e-9,
            "{m}: {r}"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_inputs_fail_with_one_line_naming_file_and_line() {
    let d = scratch("bad");
    let out = d.join("out");
    let o = out.to_str().unwrap();
    // A bad [beat] file: (contents, texts the one-line error must contain).
    let cfg = d.join("typo.toml");
    let cases: [(&str, &[&str]); 3] = [
        // Unknown key: names the file, the line of the key and the key.
        (
            "# beat\n[beat]\nmodel = \"switch_point\"\nfrequncy_hz = 3.0\n",
            &["typo.toml, line 4", "frequncy_hz"],
        ),
        // Out-of-range parameter.
        (
            "[beat]\nmodel = \"switch_point\"\nreverse_to_principal = -1\n",
            &["beat.reverse_to_principal"],
        ),
        // No [beat] table.
        ("[swim]\nduration_s = 1.0\n", &["no [beat] table"]),
    ];
    for (text, expected) in cases {
        std::fs::write(&cfg, text).unwrap();
        let e = run_err(&[
            "beat",
            "--preset",
            "normal",
            "--beat",
            cfg.to_str().unwrap(),
            "--out",
            o,
        ]);
        for x in expected {
            assert!(e.contains(x), "{text:?}: {e}");
        }
    }

    let csv = d.join("w.csv");
    let good = "t_s,s_um,x_um,y_um,z_um\n";
    let mut body = String::new();
    for m in 0..4 {
        for j in 0..5 {
            body += &format!(
                "{},{},{},{},0\n",
                m as f64 * 0.01,
                j as f64,
                -2.0 - j as f64,
                0.01 * m as f64 * j as f64
            );
        }
    }
    // Missing column in the header.
    std::fs::write(&csv, "t_s,s_um,x_um,y_um\n0,0,0,0\n").unwrap();
    let e = run_err(&[
        "beat",
        "--preset",
        "normal",
        "--beat",
        csv.to_str().unwrap(),
        "--out",
        o,
    ]);
    assert!(e.contains("w.csv, line 1") && e.contains("z_um"), "{e}");
    // A good file with one line replaced: (0-based line index, replacement, expected text).
    let cases = [
        (3, "0,2,-4,0", ["line 4", "z_um"]),    // missing field in a row
        (5, "0,4,-6,abc,0", ["line 6", "abc"]), // not a number
        (8, "0.01,2,-4,NaN,0", ["line 9", "finite"]), // NaN
        (11, "0.02,0,-2,30,0", ["line 13", "connected"]), // a jump: not a connected curve
    ];
    for (index, replacement, expected) in cases {
        let mut lines: Vec<String> = (good.to_string() + &body)
            .lines()
            .map(String::from)
            .collect();
        lines[index] = replacement.into();
        std::fs::write(&csv, lines.join("\n")).unwrap();
        let e = run_err(&[
            "beat",
            "--preset",
            "normal",
            "--beat",
            csv.to_str().unwrap(),
            "--out",
            o,
        ]);
        assert!(
            expected.iter().all(|x| e.contains(x)),
            "{expected:?} not in: {e}"
        );
    }
    // The good file works, and no failed run left an output directory.
    assert!(!out.exists());
    std::fs::write(&csv, good.to_string() + &body).unwrap();
    run_ok(&[
        "beat",
        "--preset",
        "normal",
        "--beat",
        csv.to_str().unwrap(),
        "--out",
        o,
        "--snapshots",
        "16",
    ]);
    assert!(out.join("beat.json").is_file());
    // Refuses to overwrite a directory that is not a beat output.
    let other = d.join("other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("keep.txt"), "x").unwrap();
    let e = run_err(&[
        "beat",
        "--preset",
        "normal",
        "--out",
        other.to_str().unwrap(),
    ]);
    assert!(e.contains("not a previous"), "{e}");
    assert!(other.join("keep.txt").is_file());
    // Cell selection errors.
    let e = run_err(&["beat", "--out", o]);
    assert!(e.contains("--preset"), "{e}");
    let e = run_err(&["beat", "--preset", "Z", "--out", o]);
    assert!(e.contains("unknown preset"), "{e}");
    let _ = std::fs::remove_dir_all(&d);
}

/// The elastohydrodynamic beat answers to the fluid of the beat file's `[fluid]` table: at three
/// times saline's viscosity its emergent frequency falls (the load-response table's trend,
/// docs/mechanics.md), and a bad viscosity is a one-line error naming the key and its line.
#[test]
fn beat_file_fluid_sets_the_viscosity_of_the_emergent_beat() {
    let d = scratch("fluid");
    let frequency = |name: &str, fluid: &str| -> f64 {
        let f = d.join(format!("{name}.toml"));
        std::fs::write(
            &f,
            format!("[beat]\nmodel = \"elastohydrodynamic\"\n{fluid}"),
        )
        .unwrap();
        let out = d.join(name);
        run_ok(&[
            "beat",
            "--preset",
            "A",
            "--beat",
            f.to_str().unwrap(),
            "--snapshots",
            "64",
            "--out",
            out.to_str().unwrap(),
        ]);
        report(&out)["beat_frequency_hz"].as_f64().unwrap()
    };
    let saline = frequency("saline", "");
    let same = frequency("same", "[fluid]\nviscosity_pa_s = 1.02e-3\n");
    let thick = frequency("thick", "[fluid]\nviscosity_pa_s = 3.06e-3\n");
    assert_eq!(saline, same, "saline by default");
    assert!(
        thick < 0.95 * saline,
        "three times the viscosity: {thick} Hz, saline {saline} Hz"
    );
    let f = d.join("bad.toml");
    std::fs::write(
        &f,
        "[beat]\nmodel = \"elastohydrodynamic\"\n[fluid]\nviscosity_pa_s = -1.0\n",
    )
    .unwrap();
    let err = run_err(&[
        "beat",
        "--preset",
        "A",
        "--beat",
        f.to_str().unwrap(),
        "--out",
        d.join("bad").to_str().unwrap(),
    ]);
    assert!(
        err.contains("line 4") && err.contains("fluid.viscosity_pa_s"),
        "{err}"
    );
}
