//! Golden results of `spermsim run`: every preset's summary measures with RFT (and a few
//! variants of the normal cell: clamped, another viscosity, a temperature, Lighthill's
//! coefficients, the elastohydrodynamic beat, a short run above a wall) compared with the values
//! recorded in `tests/data/golden_run.json`, and the trajectory and snapshot files compared by
//! their FNV-1a hashes.
//!
//! The comparison is bitwise (every number of `measures`, `screw`, `casa`, `casa_3d`,
//! `boundary`, `period_s`, `step_s`, `duration_s` equal to the recorded one, and the two CSV
//! files byte-identical), except the run above a wall, whose mobility solves go through the fast
//! nonlocal solver and are compared within a relative [`WALL_TOLERANCE`]. A refactor that
//! changes no arithmetic keeps these; one that does must say so and re-record with
//! `SPERMSIM_GOLDEN=write cargo test --release -p spermsim-cli --test golden`.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Relative tolerance of the run above a wall (every other case is bitwise).
const WALL_TOLERANCE: f64 = 1e-9;

const OUTPUT: &str = "[output]\nfigures = false\ngif = false\n";

/// (case, config). Steps per period are pinned so a change of the defaults is not taken for
/// a change of the arithmetic.
fn cases() -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = "ABCDEFGHIJKLMNO"
        .chars()
        .map(|p| {
            (
                format!("preset {p}"),
                format!("[cell]\npreset = \"{p}\"\n[run]\nsteps_per_period = 100\n{OUTPUT}"),
            )
        })
        .collect();
    let a = |extra: &str| format!("[cell]\npreset = \"A\"\n{extra}{OUTPUT}");
    v.push((
        "A clamped".into(),
        a("[run]\nmode = \"clamped\"\nduration_s = 2.0\nsteps_per_period = 100\n"),
    ));
    v.push((
        "A viscosity".into(),
        a("[fluid]\nviscosity_pa_s = 2.04e-3\n[run]\nduration_s = 4.0\nsteps_per_period = 100\n"),
    ));
    v.push((
        "A temperature".into(),
        a("[fluid]\ntemperature_c = 37.0\n[run]\nduration_s = 4.0\nsteps_per_period = 100\n"),
    ));
    v.push((
        "A lighthill exact head".into(),
        a(
            "[head]\nresistance = \"exact\"\n[hydro]\nrft = \"lighthill\"\nwavelength_um = 50.0\n\
           [run]\nduration_s = 4.0\nsteps_per_period = 100\n",
        ),
    ));
    v.push((
        "A elastohydrodynamic".into(),
        a("[beat]\nmodel = \"elastohydrodynamic\"\n[run]\nduration_s = 1.0\nsteps_per_period = 100\n"),
    ));
    v.push((
        "A wall".into(),
        a(
            "[hydro]\nmethod = \"stokeslet\"\nforce_points = 42\n[boundary]\nkind = \"wall\"\n\
           [run]\nduration_s = 0.2\nsteps_per_period = 20\ninitial_position_um = [0.0, 0.0, 8.0]\n",
        ),
    ));
    v
}

const KEYS: [&str; 8] = [
    "measures",
    "screw",
    "casa",
    "casa_3d",
    "boundary",
    "period_s",
    "step_s",
    "duration_s",
];

fn fnv1a(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

fn golden_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/golden_run.json")
}

/// The recorded part of one run's outputs.
fn observe(dir: &Path, config: &str) -> Value {
    std::fs::create_dir_all(dir).unwrap();
    let cfg = dir.join("run.toml");
    std::fs::write(&cfg, config).unwrap();
    let out = dir.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_spermsim"))
        .args(["run", cfg.to_str().unwrap(), "--quiet", "--force", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{config}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let mut m = serde_json::Map::new();
    for k in KEYS {
        m.insert(k.into(), s.get(k).cloned().unwrap_or(Value::Null));
    }
    for f in ["trajectory.csv", "snapshots.csv"] {
        m.insert(f.into(), fnv1a(&std::fs::read(out.join(f)).unwrap()).into());
    }
    Value::Object(m)
}

/// Differences of `got` from `want` (paths), numbers within `tol` relative.
fn diff(path: &str, want: &Value, got: &Value, tol: f64, out: &mut Vec<String>) {
    match (want, got) {
        (Value::Object(a), Value::Object(b)) => {
            for (k, v) in a {
                diff(
                    &format!("{path}.{k}"),
                    v,
                    b.get(k).unwrap_or(&Value::Null),
                    tol,
                    out,
                );
            }
            for k in b.keys().filter(|k| !a.contains_key(*k)) {
                out.push(format!("{path}.{k}: not recorded"));
            }
        }
        (Value::Array(a), Value::Array(b)) if a.len() == b.len() => {
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                diff(&format!("{path}[{i}]"), x, y, tol, out);
            }
        }
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            let ok = if tol == 0.0 {
                x.to_bits() == y.to_bits()
            } else {
                (x - y).abs() <= tol * x.abs().max(y.abs())
            };
            if !ok {
                out.push(format!("{path}: recorded {x:e}, now {y:e}"));
            }
        }
        (a, b) if a == b => {}
        (a, b) => out.push(format!("{path}: recorded {a}, now {b}")),
    }
}

#[test]
fn run_summaries_match_the_recorded_golden_results() {
    let root = std::env::temp_dir().join(format!("spermsim-golden-run-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let observed: Vec<(String, Value)> = cases()
        .into_iter()
        .enumerate()
        .map(|(i, (name, cfg))| {
            let v = observe(&root.join(i.to_string()), &cfg);
            (name, v)
        })
        .collect();
    let _ = std::fs::remove_dir_all(&root);
    if std::env::var("SPERMSIM_GOLDEN").as_deref() == Ok("write") {
        let m: serde_json::Map<String, Value> = observed.into_iter().collect();
        std::fs::write(
            golden_path(),
            serde_json::to_string_pretty(&Value::Object(m)).unwrap() + "\n",
        )
        .unwrap();
        return;
    }
    let golden: Value =
        serde_json::from_str(&std::fs::read_to_string(golden_path()).unwrap()).unwrap();
    let golden = golden.as_object().unwrap();
    assert_eq!(golden.len(), observed.len(), "recorded cases");
    let mut bad = Vec::new();
    for (name, got) in &observed {
        let want = golden
            .get(name)
            .unwrap_or_else(|| panic!("{name}: not recorded"));
        let tol = if name == "A wall" {
            WALL_TOLERANCE
        } else {
            0.0
        };
        let mut d = Vec::new();
        let (mut w, mut g) = (want.clone(), got.clone());
        if tol > 0.0 {
            // Hashes of a run compared within a tolerance say nothing.
            for f in ["trajectory.csv", "snapshots.csv"] {
                w.as_object_mut().unwrap().remove(f);
                g.as_object_mut().unwrap().remove(f);
            }
        }
        diff(name, &w, &g, tol, &mut d);
        bad.extend(d);
    }
    assert!(bad.is_empty(), "changed:\n{}", bad.join("\n"));
}
