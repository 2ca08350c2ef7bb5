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

/// `cell show` refuses, on the line of the key, what every run would refuse or mislabel: a
/// symmetric active group, an empty name; fractions that do not sum to 1 are blamed on the
/// fraction that was changed.
#[test]
fn cell_show_refuses_what_no_run_can_use() {
    let d = scratch("cell");
    let normal = stdout_ok(
        &bin()
            .args(["cell", "show", "--preset", "A"])
            .output()
            .unwrap(),
        "cell show",
    );
    let line_of = |text: &str, key: &str| {
        1 + text
            .lines()
            .position(|l| l.trim_start().starts_with(key))
            .unwrap_or_else(|| panic!("{key} in the cell file"))
    };
    let name_line = normal.lines().find(|l| l.starts_with("name =")).unwrap();
    let group_line = normal
        .lines()
        .find(|l| l.starts_with("group_three ="))
        .unwrap();
    let nucleus_line = normal
        .lines()
        .find(|l| l.starts_with("nucleus_fraction ="))
        .unwrap();
    for (case, text, key, words) in [
        (
            "group",
            normal.replace(group_line, "group_three = [1, 4, 7]"),
            "group_three",
            "no bending moment",
        ),
        (
            "name",
            normal.replace(name_line, "name = \"  \""),
            "name",
            "needs a name",
        ),
        (
            "fraction",
            normal.replace(nucleus_line, "nucleus_fraction = 0.6"),
            "nucleus_fraction",
            "sum to",
        ),
    ] {
        let f = d.join(format!("{case}.toml"));
        std::fs::write(&f, &text).unwrap();
        let e = one_line_error(
            &bin()
                .args(["cell", "show", "--cell", s(&f)])
                .output()
                .unwrap(),
            case,
        );
        let line = line_of(&text, &format!("{key} ="));
        assert!(e.contains(&format!("line {line}")), "{case}: {e}");
        assert!(e.contains(key) && e.contains(words), "{case}: {e}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// The top-level help says what spermsim is; `run --help` shows CONFIG and --out as required.
#[test]
fn help_says_what_spermsim_is_and_what_is_required() {
    let top = stdout_ok(&bin().arg("--help").output().unwrap(), "--help");
    assert!(top.contains("simulate") && top.contains("sperm"), "{top}");
    let run = stdout_ok(
        &bin().args(["run", "--help"]).output().unwrap(),
        "run --help",
    );
    assert!(run.contains("spermsim run <CONFIG> --out <DIR>"), "{run}");
    for cmd in ["run", "study", "beat"] {
        let h = stdout_ok(&bin().args([cmd, "--help"]).output().unwrap(), cmd);
        let h = h.split_whitespace().collect::<Vec<_>>().join(" ");
        assert!(
            h.contains("every other file and folder in it is kept"),
            "{cmd} --help states the one rule of --out: {h}"
        );
        assert!(!h.contains("deleted"), "{cmd} --help");
    }
}

/// `resistance --viscosity-mpa-s` (the unit of every other interface) gives the same matrix as
/// `--viscosity` in Pa·s: 6πμa for a sphere, exactly.
#[test]
fn resistance_takes_the_viscosity_in_mpa_s() {
    let json = |args: &[&str]| -> serde_json::Value {
        let mut all = vec!["resistance", "--sphere", "1", "--method", "exact", "--json"];
        all.extend_from_slice(args);
        serde_json::from_str(&stdout_ok(
            &bin().args(&all).output().unwrap(),
            "resistance",
        ))
        .unwrap()
    };
    let a = json(&["--viscosity-mpa-s", "2"]);
    let b = json(&["--viscosity", "2e-3"]);
    assert_eq!(a["matrix"], b["matrix"]);
    let r00 = a["matrix"][0][0].as_f64().unwrap();
    let exact = 6.0 * std::f64::consts::PI * 2e-3 * 1e-6;
    assert!((r00 / exact - 1.0).abs() < 1e-12, "{r00} vs 6πμa = {exact}");
    let e = one_line_error(
        &bin()
            .args(["resistance", "--sphere", "1", "--viscosity-mpa-s", "0"])
            .output()
            .unwrap(),
        "zero",
    );
    assert!(
        e.contains("--viscosity-mpa-s 0") && e.contains("mPa·s"),
        "{e}"
    );
}

/// `[fluid] viscosity_mpa_s` is the same fluid as `viscosity_pa_s` (the resolved viscosity is
/// identical), a bad value names its own key and line, and it is refused together with the
/// SI key.
#[test]
fn run_config_takes_the_viscosity_in_mpa_s() {
    let dir = scratch("mpa");
    let run = |name: &str, fluid: &str| -> Output {
        let cfg = dir.join(format!("{name}.toml"));
        std::fs::write(
            &cfg,
            format!(
                "[cell]\npreset = \"A\"\n[head]\nresistance = \"exact\"\n[fluid]\n{fluid}\n\
                 [run]\nduration_s = 0.1\nsteps_per_period = 20\n[output]\nfigures = false\n\
                 gif = false\nviewer = false\n"
            ),
        )
        .unwrap();
        bin()
            .args(["run", s(&cfg), "--quiet", "--out"])
            .arg(dir.join(name))
            .output()
            .unwrap()
    };
    let viscosity = |name: &str| -> f64 {
        let v: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join(name).join("summary.json")).unwrap(),
        )
        .unwrap();
        v["config"]["viscosity_pa_s"].as_f64().unwrap()
    };
    assert!(run("mpa", "viscosity_mpa_s = 2.04").status.success());
    assert!(run("si", "viscosity_pa_s = 2.04e-3").status.success());
    assert_eq!(viscosity("mpa"), viscosity("si"));
    assert_eq!(viscosity("mpa"), 2.04e-3);
    let e = one_line_error(&run("neg", "viscosity_mpa_s = -1"), "negative");
    assert!(
        e.contains("fluid.viscosity_mpa_s") && e.contains("line 6"),
        "{e}"
    );
    let e = one_line_error(
        &run("both", "viscosity_mpa_s = 1\nviscosity_pa_s = 1e-3"),
        "both",
    );
    assert!(e.contains("fluid.viscosity_mpa_s"), "{e}");
}

/// The study's closing line names a best model only when its rank is resolved and it is the
/// only one that can rank first; else it names the tie. The report opens with the summary of
/// findings, and says that reach counts first passage.
#[test]
fn study_line_names_no_winner_the_intervals_do_not_separate() {
    let d = scratch("study-line");
    let out = d.join("st");
    let o = bin()
        .args([
            "study",
            "--cells",
            "A,B,E",
            "--duration-s",
            "1",
            "--predict-minutes",
            "2",
            "--population",
            "8",
            "--direct",
            "none",
            "--sensitivity",
            "none",
            "--seeds",
            "1",
            "--no-videos",
            "--out",
            s(&out),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let line = String::from_utf8_lossy(&o.stderr).into_owned();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let rows = summary["table1"].as_array().unwrap();
    let first: Vec<&serde_json::Value> = rows.iter().filter(|r| r["rank_range"][0] == 1).collect();
    let resolved = first.len() == 1 && first[0]["rank_range"][1] == 1;
    if resolved {
        assert!(line.contains("best chance to reach"), "{line}");
    } else {
        assert!(
            !line.contains("best chance"),
            "a tie named as a winner: {line}"
        );
        assert!(line.contains("tied at ranks 1–"), "{line}");
        for r in &first {
            assert!(line.contains(r["id"].as_str().unwrap()), "{line}");
        }
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    let first_section = report.find("\n## ").map(|i| &report[i..i + 30]).unwrap();
    assert!(
        first_section.contains("Summary of findings"),
        "{first_section}"
    );
    assert!(
        report.contains("first passage"),
        "reach is defined where it appears"
    );
    assert!(
        report.contains("pg·µm/s") && !report.contains("kg·m/s) |"),
        "momenta in pg·µm/s"
    );
    let _ = std::fs::remove_dir_all(&d);
}
