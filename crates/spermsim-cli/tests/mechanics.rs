//! `[beat] model = "elastohydrodynamic"` through `spermsim beat` and `spermsim run`.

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
        let o = bin()
            .args(["run", cfg.to_str().unwrap(), "--out"])
            .arg(d.join("out"))
            .arg("--quiet")
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let s = json(&d.join("out/summary.json"));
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
