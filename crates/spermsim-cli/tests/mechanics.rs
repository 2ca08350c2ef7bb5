//! `[beat] model = "elastohydrodynamic"` through `spermsim beat` and `spermsim run`, and with
//! `rod = "3d"` through `beat`, `run` and `study --beat elastohydrodynamic --beat-file`
//! (arguments and pipeline).

use clap::Parser;
use spermsim::mechanics::RodKind;
use spermsim::scenario::BeatConfig;
use spermsim_cli::commands::study;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_spermsim"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("spermsim-ehd-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn beat(dir: &Path, table: &str) -> Output {
    let cfg = dir.join("beat.toml");
    std::fs::write(&cfg, table).unwrap();
    bin()
        .args(["beat", "--preset", "normal", "--beat"])
        .arg(&cfg)
        .arg("--out")
        .arg(dir.join("out"))
        .args(["--snapshots", "64"])
        .output()
        .unwrap()
}

/// `spermsim run CFG --out OUT --quiet`, asserted successful; its `summary.json`.
fn run_summary(cfg: &Path, out: &Path) -> serde_json::Value {
    let o = bin()
        .args(["run", cfg.to_str().unwrap(), "--out"])
        .arg(out)
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    json(&out.join("summary.json"))
}

#[test]
fn beat_command_builds_the_emergent_beat() {
    let d = scratch("beat");
    // Curvature control with the calibrated defaults (sliding force): the frequency emerges (≈ 22.7 Hz).
    let o = beat(&d, "[beat]\nmodel = \"elastohydrodynamic\"\n");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r = json(&d.join("out/beat.json"));
    println!("{r}");
    assert_eq!(r["model"], "elastohydrodynamic");
    let f = r["beat_frequency_hz"].as_f64().unwrap();
    assert!((15.0..25.0).contains(&f), "{f}");
    // Prescribed travelling switch: the frequency is the one imposed.
    let o = beat(
        &d,
        "[beat]\nmodel = \"elastohydrodynamic\"\ncontrol = \"prescribed\"\nfrequency_hz = 12.0\n",
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r = json(&d.join("out/beat.json"));
    let f = r["beat_frequency_hz"].as_f64().unwrap();
    assert!((f - 12.0).abs() < 1e-6, "{f}");
    // A key of the other control mode: one line naming it.
    let o = beat(
        &d,
        "[beat]\nmodel = \"elastohydrodynamic\"\nfrequency_hz = 12.0\n",
    );
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(e.trim_end().lines().count(), 1, "{e}");
    assert!(e.contains("frequency_hz") && !e.contains("panicked"), "{e}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn run_swims_with_the_emergent_beat_in_its_fluid() {
    let d = scratch("run");
    let cfg = d.join("run.toml");
    let speed = |mu: f64| {
        std::fs::write(
            &cfg,
            format!(
                "[cell]\npreset = \"A\"\n[fluid]\nviscosity_pa_s = {mu:e}\n[run]\n\
                 duration_s = 0.25\nsteps_per_period = 40\n[output]\nfigures = false\n\
                 gif = false\n[beat]\nmodel = \"elastohydrodynamic\"\ncontrol = \"prescribed\"\n\
                 frequency_hz = 20.0\nsettle_s = 0.2\n"
            ),
        )
        .unwrap();
        let s = run_summary(&cfg, &d.join("out"));
        let m = &s["measures"];
        println!("μ = {mu:e}: {m}");
        assert!((m["beat_frequency_hz"].as_f64().unwrap() - 20.0).abs() < 1e-6);
        m["linear_velocity_um_s"].as_f64().unwrap()
    };
    let (v1, v5) = (speed(1.02e-3), speed(5.1e-3));
    // The beat answers to the load: at 5× viscosity the same motors bend the tail less and
    // the cell swims slower (a prescribed shape would swim at the same speed).
    assert!(v1 > 10.0 && v5 < 0.6 * v1, "{v1} → {v5}");
    let _ = std::fs::remove_dir_all(&d);
}

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: study::Args,
}

/// The 3D rod, prescribed switch at 12 Hz, bending plane twisting once along the tail.
const BEAT_3D: &str = "[beat]\nmodel = \"elastohydrodynamic\"\ncontrol = \"prescribed\"\n\
                       frequency_hz = 12.0\nrod = \"3d\"\nplane_twist_rad_per_um = 0.1\n\
                       segments = 50\nsettle_s = 0.2\n";

#[test]
fn beat_command_builds_the_3d_emergent_beat() {
    let d = scratch("3d-beat");
    let o = beat(&d, BEAT_3D);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    println!("{stdout}");
    assert!(stdout.contains("f = 12.000 Hz"), "{stdout}");
    let r = json(&d.join("out/beat.json"));
    assert_eq!(r["model"], "elastohydrodynamic");
    let f = r["beat_frequency_hz"].as_f64().unwrap();
    assert!((f - 12.0).abs() < 1e-6, "{f}");
    // rod = "3d" keeps the default curvature control: one line naming beat.rod.
    let o = beat(&d, "[beat]\nmodel = \"elastohydrodynamic\"\nrod = \"3d\"\n");
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(e.trim_end().lines().count(), 1, "{e}");
    assert!(e.contains("beat.rod") && !e.contains("panicked"), "{e}");
    // A bending-plane key on the planar rod, and an unknown key: named.
    for (table, key) in [
        (
            "[beat]\nmodel = \"elastohydrodynamic\"\ncontrol = \"prescribed\"\nplane_rotation_hz = 3.0\n",
            "beat.plane_rotation_hz",
        ),
        (
            "[beat]\nmodel = \"elastohydrodynamic\"\nrod = \"3d\"\nplane_roll = 3.0\n",
            "plane_roll",
        ),
    ] {
        let o = beat(&d, table);
        assert!(!o.status.success());
        let e = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(e.trim_end().lines().count(), 1, "{e}");
        assert!(e.contains(key) && !e.contains("panicked"), "{e}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn run_and_study_swim_with_the_3d_emergent_beat() {
    let d = scratch("3d-run");
    let cfg = d.join("run.toml");
    std::fs::write(
        &cfg,
        format!(
            "[cell]\npreset = \"A\"\n[run]\nduration_s = 0.25\nsteps_per_period = 40\n\
             [output]\nfigures = false\ngif = false\n{BEAT_3D}"
        ),
    )
    .unwrap();
    let m = &run_summary(&cfg, &d.join("out"))["measures"];
    println!("run: {m}");
    assert!((m["beat_frequency_hz"].as_f64().unwrap() - 12.0).abs() < 1e-6);
    assert!(m["linear_velocity_um_s"].as_f64().unwrap() > 5.0);

    // The study: --beat-file switches its elastohydrodynamic beat to the 3D rod. The whole
    // command also runs the (planar, curvature-control) load-response table, ~13 s even for
    // one cell, so the arguments go through the command's own `config_from_args` and the
    // study pipeline runs without that table.
    let beat_file = d.join("beat3d.toml");
    std::fs::write(&beat_file, BEAT_3D).unwrap();
    let args = |extra: &[&str]| {
        let mut argv = vec!["study", "--cells", "A", "--duration-s", "0.5"];
        argv.extend_from_slice(&["--predict-minutes", "0.1", "--population", "0"]);
        argv.extend_from_slice(&["--direct", "none", "--beat-file"]);
        argv.push(beat_file.to_str().unwrap());
        argv.extend_from_slice(extra);
        Cli::parse_from(argv).args
    };
    let mut cfg = study::config_from_args(&args(&["--beat", "elastohydrodynamic"])).unwrap();
    match &cfg.model.beat {
        BeatConfig::Elastohydrodynamic(p) => assert_eq!(p.rod, RodKind::ThreeD),
        other => panic!("{other:?}"),
    }
    assert!(
        cfg.load_response.is_some(),
        "on with --beat elastohydrodynamic"
    );
    cfg.load_response = None;
    let r = spermsim::study::run_study(&cfg, &|_| {}).unwrap();
    let f = r.models[0].beat.beat_frequency_hz;
    let v = r.models[0].measures.linear_velocity_um_s;
    println!("study: {f} Hz, {v:.3} µm/s");
    assert!((f - 12.0).abs() < 1e-6, "{f}");
    assert!(v > 5.0, "{v}");
    // Without --beat elastohydrodynamic the file is refused, naming the option, by the binary
    // too (one line, before any work).
    let e = study::config_from_args(&args(&[])).unwrap_err().to_string();
    assert!(e.contains("--beat-file"), "{e}");
    let o = bin()
        .args(["study", "--cells", "A", "--quiet", "--beat-file"])
        .arg(&beat_file)
        .arg("--out")
        .arg(d.join("st"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(e.trim_end().lines().count(), 1, "{e}");
    assert!(e.contains("--beat-file"), "{e}");
    assert!(!d.join("st").exists());
    let _ = std::fs::remove_dir_all(&d);
}
