//! What a newcomer meets in the first hour, through the binary: `casa` reads spermsim's own
//! trajectory, the help says what spermsim is and what is required, a bad cell is refused
//! where it is read.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_spermsim"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("spermsim-first-hour-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn stdout_ok(o: &Output, what: &str) -> String {
    assert!(
        o.status.success(),
        "{what} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn one_line_error(o: &Output, what: &str) -> String {
    assert!(!o.status.success(), "{what} should fail");
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(err.trim_end().lines().count(), 1, "{what}: one line: {err}");
    assert!(!err.contains("panicked"), "{what}: {err}");
    err
}

/// `spermsim casa` on a run's `trajectory.csv` measures the x–y projection: the same numbers
/// as the run's summary.json `casa` (resampled at its frame rate), to 1e-6.
#[test]
fn casa_reads_spermsims_own_trajectory() {
    let d = scratch("casa");
    let cfg = d.join("run.toml");
    std::fs::write(
        &cfg,
        "[cell]\npreset = \"A\"\n[head]\nresistance = \"exact\"\n[run]\nduration_s = 1.5\n\
         steps_per_period = 24\n[output]\nfigures = false\ngif = false\n",
    )
    .unwrap();
    let out = d.join("r");
    stdout_ok(
        &bin()
            .args(["run", s(&cfg), "--out", s(&out), "--quiet"])
            .output()
            .unwrap(),
        "run",
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let traj = out.join("trajectory.csv");
    let header = std::fs::read_to_string(&traj).unwrap();
    assert!(
        header.starts_with("t_s,x_um,y_um,z_um,qw"),
        "{}",
        &header[..40]
    );
    let rate = summary["casa"]["frame_rate_hz"].as_f64().unwrap();
    let text = stdout_ok(
        &bin()
            .args([
                "casa",
                s(&traj),
                "--json",
                "--resample-hz",
                &rate.to_string(),
            ])
            .output()
            .unwrap(),
        "casa trajectory.csv",
    );
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let m = &v[0];
    for k in [
        "vcl_um_s",
        "vsl_um_s",
        "vap_um_s",
        "lin",
        "alh_mean_um",
        "bcf_hz",
    ] {
        let (a, b) = (m[k].as_f64().unwrap(), summary["casa"][k].as_f64().unwrap());
        assert!(
            (a - b).abs() <= 1e-6 * b.abs().max(1.0),
            "{k}: casa {a} vs run {b}"
        );
    }
    // A plain track file with an unknown column is still refused (a typo is not ignored).
    let bad = d.join("bad.csv");
    std::fs::write(&bad, "t_s,x_um,y_mu\n0,0,0\n").unwrap();
    let e = one_line_error(&bin().args(["casa", s(&bad)]).output().unwrap(), "typo");
    assert!(e.contains("unknown column `y_mu`"), "{e}");
    let _ = std::fs::remove_dir_all(&d);
}
