//! The one rule of `--out` (export/output_dir.rs), through the binary, for every command that
//! takes `--out`: spermsim replaces only the files it writes; with or without `--force`, every
//! file and folder it did not write survives — at the top and inside spermsim's own folders.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_spermsim"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "spermsim-safety-test-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn ok(o: &Output, what: &str) {
    assert!(
        o.status.success(),
        "{what} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// The user's own files: `notes.txt` and `sub/x.txt` (the newcomer's case).
fn plant_user_files(dir: &Path) -> BTreeMap<PathBuf, String> {
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    let files: BTreeMap<PathBuf, String> = [
        (dir.join("notes.txt"), "my notes\n".to_string()),
        (dir.join("sub/x.txt"), "x\n".to_string()),
    ]
    .into_iter()
    .collect();
    for (p, t) in &files {
        std::fs::write(p, t).unwrap();
    }
    files
}

fn assert_kept(files: &BTreeMap<PathBuf, String>, what: &str) {
    for (p, t) in files {
        let got = std::fs::read_to_string(p)
            .unwrap_or_else(|e| panic!("{what}: {} lost: {e}", p.display()));
        assert_eq!(&got, t, "{what}: {} changed", p.display());
    }
}

/// For a directory command: refused without --force (user files untouched), written into
/// with --force (user files kept, spermsim's `signature` file present), and rerun over its own
/// output (user files, also one put in spermsim's folder `inner`, kept).
fn check_dir_command(name: &str, args: &[&str], signature: &str, inner: Option<&str>) {
    let d = scratch(name);
    let out = d.join("out");
    let mut mine = plant_user_files(&out);
    let run = |force: bool| {
        let mut c = bin();
        c.args(args).args(["--out", s(&out)]);
        if force {
            c.arg("--force");
        }
        c.output().unwrap()
    };
    let o = run(false);
    assert!(
        !o.status.success(),
        "{name}: a folder of the user's files is refused"
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--force") && err.contains("kept"),
        "{name}: {err}"
    );
    assert_kept(&mine, name);
    assert!(
        !out.join(signature).exists(),
        "{name}: nothing written on refusal"
    );
    ok(&run(true), name);
    assert_kept(&mine, &format!("{name} --force"));
    assert!(out.join(signature).is_file(), "{name}: {signature} written");
    if let Some(inner) = inner {
        let p = out.join(inner).join("mine.txt");
        std::fs::write(&p, "inside spermsim's folder\n").unwrap();
        mine.insert(p, "inside spermsim's folder\n".into());
    }
    // A rerun (its own output now: no --force needed) and a forced rerun keep them all.
    ok(&run(false), name);
    assert_kept(&mine, &format!("{name} rerun"));
    ok(&run(true), name);
    assert_kept(&mine, &format!("{name} --force rerun"));
    // A file at --out is never replaced by a directory, even with --force.
    let file = d.join("file.txt");
    std::fs::write(&file, "keep").unwrap();
    let o = bin()
        .args(args)
        .args(["--out", s(&file), "--force"])
        .output()
        .unwrap();
    assert!(!o.status.success(), "{name}: a file at --out");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep");
    let _ = std::fs::remove_dir_all(&d);
}

const QUICK_RUN: &str = r#"
[cell]
preset = "A"
[beat]
model = "switch_point"
[head]
resistance = "exact"
[run]
duration_s = 0.2
steps_per_period = 24
[output]
figures = false
gif = false
"#;

#[test]
fn run_force_keeps_the_users_files() {
    let d = scratch("run-cfg");
    let cfg = d.join("run.toml");
    std::fs::write(&cfg, QUICK_RUN).unwrap();
    check_dir_command("run", &["run", s(&cfg), "--quiet"], "summary.json", None);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn beat_force_keeps_the_users_files() {
    check_dir_command(
        "beat",
        &["beat", "--preset", "normal", "--snapshots", "16"],
        "beat.json",
        None,
    );
}

#[test]
fn study_force_keeps_the_users_files_and_variants_keep_apart() {
    let args = [
        "study",
        "--cells",
        "A",
        "--duration-s",
        "0.5",
        "--predict-minutes",
        "0.1",
        "--population",
        "0",
        "--direct",
        "none",
        "--sensitivity",
        "none",
        "--seeds",
        "1",
        "--no-videos",
        "--quiet",
    ];
    check_dir_command("study", &args, "report.md", Some("figures"));
    // A free-space study's output is not replaced by a wall study's (refused before any work,
    // --force or not would only add files), and each variant has its own default folder.
    let d = scratch("study-variant");
    let out = d.join("st");
    ok(
        &bin().args(args).args(["--out", s(&out)]).output().unwrap(),
        "study",
    );
    let before = std::fs::read(out.join("report.md")).unwrap();
    let o = bin()
        .args([
            "study",
            "--boundary",
            "wall",
            "--cells",
            "A",
            "--out",
            s(&out),
            "--quiet",
        ])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(
            "holds the output of `spermsim study`, not of `spermsim study --boundary wall`"
        ),
        "{err}"
    );
    assert_eq!(std::fs::read(out.join("report.md")).unwrap(), before);
    let help = String::from_utf8_lossy(&bin().args(["study", "--help"]).output().unwrap().stdout)
        .to_string();
    for f in ["`study`", "`study-wall`", "`study-channel`"] {
        assert!(help.contains(f), "study --help names the default {f}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn sweep_keeps_the_users_files() {
    let d = scratch("sweep");
    std::fs::write(d.join("run.toml"), QUICK_RUN).unwrap();
    let sweep = d.join("sweep.toml");
    std::fs::write(
        &sweep,
        "base = \"run.toml\"\n[design]\nkind = \"grid\"\n[[axis]]\nkey = \"beat.frequency_hz\"\nvalues = [20.0]\n",
    )
    .unwrap();
    let out = d.join("out");
    let mine = plant_user_files(&out);
    // A folder that is not a sweep's is refused and left as it was.
    let o = bin()
        .args(["sweep", s(&sweep), "--out", s(&out), "--quiet"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert_kept(&mine, "sweep refused");
    // A sweep directory: the user's files put in it survive a resume.
    let out2 = d.join("out2");
    ok(
        &bin()
            .args(["sweep", s(&sweep), "--out", s(&out2), "--quiet"])
            .output()
            .unwrap(),
        "sweep",
    );
    let mine2 = plant_user_files(&out2);
    ok(
        &bin()
            .args(["sweep", s(&sweep), "--out", s(&out2), "--quiet"])
            .output()
            .unwrap(),
        "sweep resume",
    );
    assert_kept(&mine2, "sweep resume");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn mesh_force_replaces_only_the_file_it_names() {
    let d = scratch("mesh");
    let mine = plant_user_files(&d);
    let target = d.join("cell.stl");
    std::fs::write(&target, "my own file").unwrap();
    let mesh = |force: bool, out: &Path| {
        let mut c = bin();
        c.args([
            "mesh",
            "--preset",
            "A",
            "--resolution",
            "2",
            "--out",
            s(out),
        ]);
        if force {
            c.arg("--force");
        }
        c.output().unwrap()
    };
    assert!(!mesh(false, &target).status.success());
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "my own file");
    ok(&mesh(true, &target), "mesh --force");
    assert!(std::fs::read(&target)
        .unwrap()
        .windows(8)
        .any(|w| w == b"spermsim"));
    assert_kept(&mine, "mesh --force");
    // A folder is never replaced by the mesh, even with --force.
    assert!(!mesh(true, &d.join("sub")).status.success());
    assert_kept(&mine, "mesh --force over a folder");
    let _ = std::fs::remove_dir_all(&d);
}
