//! Every `spermsim` command of the README runs, from a directory laid out like the repository
//! root (its `examples/`), and every file it reads exists. A command the README marks *(long)*
//! is run in the shortened form listed in [`SHORTENED`] (same command, smaller input); one
//! marked *(Slurm)* runs where Slurm is installed. A README command that is neither runnable as
//! written nor listed fails the test, so the README cannot drift from what works.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_spermsim"))
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A long command with no input small enough for a test (the sensitivity's emergent-beat and
/// Stokeslet variants, the near-wall period maps: ≥ 40 s for one model): run as written
/// against an `--out` holding a file of the user's, so that every option is parsed and
/// validated and the command stops, refused, before any work. Their full runs are the study
/// benchmarks (`cargo bench -p spermsim-cli --bench study`).
const CHECKED_ONLY: &str = "";

/// The long README commands and the smaller input each is run on here.
const SHORTENED: &[(&str, &str)] = &[
    (
        "spermsim study --direct all --out study-full-check",
        "spermsim study --direct all --out study-full-check --cells A --duration-s 1 \
         --predict-minutes 0.1 --population 4 --sensitivity none --seeds 1 --no-videos",
    ),
    (
        "spermsim study --sensitivity full --out study-sensitivity",
        CHECKED_ONLY,
    ),
    (
        "spermsim study --temperature-c 37 --out study-37c",
        "spermsim study --temperature-c 37 --out study-37c --cells A,B --duration-s 1 \
         --predict-minutes 0.1 --population 4 --direct none --sensitivity none --seeds 1 \
         --no-videos",
    ),
    (
        "spermsim study --cells A,G,H --population 500 --out study-AGH",
        "spermsim study --cells A,G,H --population 500 --out study-AGH --duration-s 1 \
         --predict-minutes 0.1 --direct none --sensitivity none --seeds 1 --no-videos",
    ),
    (
        "spermsim study --beat elastohydrodynamic --cells A,B,L --direct none --out study-ehd",
        "spermsim study --beat elastohydrodynamic --cells A --direct none --out study-ehd \
         --duration-s 0.5 --predict-minutes 0.1 --population 4 --sensitivity none --seeds 1 \
         --no-videos",
    ),
    (
        "spermsim beat --preset normal --beat examples/ehd.toml --out beat-ehd",
        "spermsim beat --preset normal --beat examples/ehd.toml --out beat-ehd --snapshots 16",
    ),
    (
        "spermsim study --boundary wall --start-height-um 10 --out study-wall",
        CHECKED_ONLY,
    ),
    (
        "spermsim study --boundary channel --depth-um 20 --out study-channel",
        CHECKED_ONLY,
    ),
    (
        "spermsim sweep examples/morphospace.toml --out morphospace",
        "spermsim sweep morphospace-small.toml --out morphospace",
    ),
];

/// `spermsim …` lines of the README's `sh` blocks: (command, its comment).
fn readme_commands() -> Vec<(String, String)> {
    let text = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let mut out = Vec::new();
    let mut in_sh = false;
    for line in text.lines() {
        let l = line.trim();
        if l.starts_with("```") {
            in_sh = l == "```sh";
            continue;
        }
        if in_sh && l.starts_with("spermsim ") {
            let (cmd, comment) = l.split_once('#').unwrap_or((l, ""));
            out.push((cmd.trim().to_string(), comment.to_string()));
        }
    }
    out
}

/// The morphospace sweep on a 2 × 2 grid of 1 s runs with 10 cells: its smaller input.
fn small_morphospace(dir: &Path) {
    let text = std::fs::read_to_string(repo().join("examples/morphospace.toml")).unwrap();
    let small = text
        .replace("[0.5, 0.65, 0.8, 0.9, 1.0, 1.2, 1.35, 1.5]", "[0.8, 1.2]")
        .replace("[0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2]", "[0.7, 1.0]")
        .replace("duration_s = 17.0", "duration_s = 1.0")
        .replace("resistance = \"stokeslet\"", "resistance = \"exact\"")
        .replace("cells = 100", "cells = 10");
    assert_ne!(
        text, small,
        "the morphospace example changed: update its smaller input"
    );
    std::fs::write(dir.join("morphospace-small.toml"), small).unwrap();
}

fn has_slurm() -> bool {
    Command::new("sbatch")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

#[test]
fn every_readme_command_runs_and_the_files_it_names_exist() {
    let dir = std::env::temp_dir().join(format!("spermsim-readme-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink(
        repo().join("examples").canonicalize().unwrap(),
        dir.join("examples"),
    )
    .unwrap();
    small_morphospace(&dir);
    let commands = readme_commands();
    assert!(
        commands.len() >= 25,
        "README commands found: {}",
        commands.len()
    );
    for (short_of, _) in SHORTENED {
        assert!(
            commands.iter().any(|(c, _)| c == short_of),
            "SHORTENED lists `{short_of}`, which the README no longer has"
        );
    }
    for (cmd, comment) in &commands {
        let long = comment.contains("(long)");
        let slurm = comment.contains("(Slurm)");
        let shortened = SHORTENED.iter().find(|(c, _)| c == cmd).map(|(_, s)| *s);
        assert_eq!(
            long,
            shortened.is_some(),
            "`{cmd}`: marked (long) exactly when shortened here"
        );
        if slurm && !has_slurm() {
            eprintln!("skipped (no Slurm here): {cmd}");
            continue;
        }
        if shortened == Some(CHECKED_ONLY) {
            let args: Vec<&str> = cmd.split_whitespace().skip(1).collect();
            let i = args.iter().position(|a| *a == "--out").expect("--out");
            let out = dir.join(args[i + 1]);
            std::fs::create_dir_all(&out).unwrap();
            std::fs::write(out.join("mine.txt"), "mine").unwrap();
            let o = bin().args(&args).current_dir(&dir).output().unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(
                !o.status.success() && err.contains("--out") && err.contains("not a previous"),
                "`{cmd}`: its options must parse and validate, then --out refuse: {err}"
            );
            continue;
        }
        let line = shortened.unwrap_or(cmd);
        let (line, redirect) = match line.split_once(" > ") {
            Some((c, f)) => (c, Some(f.trim())),
            None => (line, None),
        };
        let args: Vec<&str> = line.split_whitespace().skip(1).collect();
        // The files it reads exist (every *.toml / *.csv argument that is not its output).
        for (i, a) in args.iter().enumerate() {
            let output = i > 0 && args[i - 1] == "--out";
            if !output && (a.ends_with(".toml") || a.ends_with(".csv")) {
                assert!(
                    dir.join(a).is_file(),
                    "`{cmd}` names {a}, which does not exist"
                );
            }
        }
        let t0 = std::time::Instant::now();
        let o = bin().args(&args).current_dir(&dir).output().unwrap();
        eprintln!("{:6.2} s  {line}", t0.elapsed().as_secs_f64());
        assert!(
            o.status.success(),
            "`{line}` failed: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        if let Some(f) = redirect {
            std::fs::write(dir.join(f), &o.stdout).unwrap();
        }
        if let Some(i) = args.iter().position(|a| *a == "--out") {
            assert!(
                dir.join(args[i + 1]).exists(),
                "`{line}` wrote no {}",
                args[i + 1]
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
