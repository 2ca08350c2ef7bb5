//! `spermsim sweep`: the sweep file's errors, local runs that resume after a kill, the tidy
//! table (CSV and Parquet, read back by the csv and parquet crates), the heat maps, and — on a
//! real Slurm cluster — job arrays whose table equals the local one bit for bit, and a killed
//! array task that a re-run completes.
//!
//! The Slurm tests need a cluster answering `sinfo` (`.ci/run` starts one). Without it they
//! print why and pass, unless SPERMSIM_SLURM_REQUIRED=1, when they fail.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_spermsim"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("spermsim-sweep-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn sweep(args: &[&str]) -> Output {
    bin().arg("sweep").args(args).output().unwrap()
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "status {:?}\nstdout: {}\nstderr: {}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A fast base run: exact ellipsoid head (no Stokeslet solve), 0.5 s at 40 steps per period.
const BASE: &str = r#"
[cell]
preset = "A"
[beat]
model = "switch_point"
[head]
resistance = "exact"
[run]
duration_s = 0.5
steps_per_period = 40
[output]
figures = false
gif = false
"#;

/// Write `run.toml` (BASE) and `sweep.toml` (`body` after `base = "run.toml"`) into `dir`.
fn files(dir: &Path, body: &str) -> PathBuf {
    std::fs::write(dir.join("run.toml"), BASE).unwrap();
    let p = dir.join("sweep.toml");
    std::fs::write(&p, format!("base = \"run.toml\"\n{body}")).unwrap();
    p
}

/// 3 viscosities × 4 beat frequencies, a small chance-to-reach population.
const TWELVE: &str = r#"
[design]
kind = "grid"
seed = 3
[[axis]]
key = "fluid.viscosity_pa_s"
range = { from = 1e-3, to = 4e-3, n = 3, scale = "log" }
[[axis]]
key = "beat.frequency_hz"
values = [15.0, 20.0, 25.0, 30.0]
[reach]
cells = 20
window_s = 120.0
"#;

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r
        .records()
        .map(|rec| rec.unwrap().iter().map(str::to_string).collect())
        .collect();
    (header, rows)
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Columns that say where and how long a point ran, not what it computed.
const RUNNER_COLUMNS: [&str; 3] = ["wall_s", "host", "slurm_job_id"];

/// The table without the runner columns, by point id.
fn measures_by_point(path: &Path) -> BTreeMap<String, Vec<(String, String)>> {
    let (h, rows) = read_csv(path);
    let id = h.iter().position(|c| c == "id").unwrap();
    rows.into_iter()
        .map(|r| {
            let kept = h
                .iter()
                .zip(&r)
                .filter(|(c, _)| !RUNNER_COLUMNS.contains(&c.as_str()))
                .map(|(c, v)| (c.clone(), v.clone()))
                .collect();
            (r[id].clone(), kept)
        })
        .collect()
}

/// Runs a bad sweep; returns its one-line error and checks that nothing was created.
fn sweep_err(name: &str, body: &str) -> String {
    let dir = scratch(name);
    let f = files(&dir, body);
    let out = dir.join("out");
    let o = sweep(&[s(&f), "--out", s(&out), "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{name}: {o:?}");
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(err.trim_end().lines().count(), 1, "{name}: one line: {err}");
    assert!(!err.contains("panicked"), "{err}");
    let left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "run.toml" && n != "sweep.toml")
        .collect();
    assert!(left.is_empty(), "{name}: left behind {left:?}");
    err
}

#[test]
fn sweep_file_errors_name_the_file_line_and_key() {
    let cases: [(&str, &str, &[&str]); 10] = [
        (
            "unknown-top-key",
            "[design]\nkind = \"grid\"\nsize = 3\n[[axis]]\nkey = \"run.duration_s\"\nvalues = [1.0]\n",
            &["sweep.toml, line 4", "design.size", "unknown field"],
        ),
        (
            "not-a-run-key",
            "[[axis]]\nkey = \"fluid.viscosity\"\nvalues = [1e-3, 2e-3]\n",
            &["sweep.toml, line 3", "axis `fluid.viscosity`", "unknown field"],
        ),
        (
            "wrong-type",
            "[[axis]]\nkey = \"fluid.viscosity_pa_s\"\nvalues = [1e-3, \"thick\"]\n",
            &["sweep.toml, line 3", "axis `fluid.viscosity_pa_s` = \"thick\"", "point 0001"],
        ),
        (
            "out-of-range",
            "[[axis]]\nkey = \"run.duration_s\"\nvalues = [1.0, -1.0]\n",
            &["sweep.toml, line 3", "axis `run.duration_s` = -1.0", "point 0001"],
        ),
        (
            "log-range-at-zero",
            "[[axis]]\nkey = \"fluid.viscosity_pa_s\"\nrange = { from = 0.0, to = 1e-3, n = 3, scale = \"log\" }\n",
            &["sweep.toml, line 4", "axis `fluid.viscosity_pa_s`", "log range"],
        ),
        (
            "grid-range-without-n",
            "[[axis]]\nkey = \"fluid.viscosity_pa_s\"\nrange = { from = 1e-3, to = 2e-3 }\n",
            &["sweep.toml, line 4", "needs `n`"],
        ),
        (
            "n-in-a-grid",
            "[design]\nn = 8\n[[axis]]\nkey = \"run.duration_s\"\nvalues = [1.0]\n",
            &["sweep.toml, line 3", "design.n"],
        ),
        (
            "no-axis",
            "[design]\nkind = \"latin\"\nn = 4\n",
            &["sweep.toml", "no [[axis]]"],
        ),
        (
            "latin-without-n",
            "[design]\nkind = \"latin\"\n[[axis]]\nkey = \"run.duration_s\"\nrange = { from = 0.5, to = 1.0 }\n",
            &["sweep.toml", "design.n"],
        ),
        (
            "bad-reach",
            "[[axis]]\nkey = \"run.duration_s\"\nvalues = [0.5]\n[reach]\ndistance_um = -5.0\n",
            &["sweep.toml, line 6", "reach.distance_um"],
        ),
    ];
    for (name, body, want) in cases {
        let err = sweep_err(name, body);
        for w in want {
            assert!(err.contains(w), "{name}: `{w}` not in: {err}");
        }
    }
    // An error of the base config itself is located in the base file.
    let dir = scratch("bad-base");
    std::fs::write(
        dir.join("run.toml"),
        "[fluid]\nviscosity_pa_s = -1.0\n[output]\ngif = false\n",
    )
    .unwrap();
    let f = dir.join("sweep.toml");
    std::fs::write(
        &f,
        "base = \"run.toml\"\n[[axis]]\nkey = \"run.duration_s\"\nvalues = [0.5]\n",
    )
    .unwrap();
    let o = sweep(&[s(&f), "--out", s(&dir.join("out")), "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("run.toml, line 2") && err.contains("fluid.viscosity_pa_s"),
        "{err}"
    );
    assert!(!dir.join("out").exists());
}

#[test]
fn an_inline_base_reports_errors_at_the_sweep_file_lines() {
    let dir = scratch("inline");
    let f = dir.join("sweep.toml");
    std::fs::write(
        &f,
        "[base.cell]\npreset = \"A\"\n[base.head]\nresistance = \"exact\"\n[base.run]\n\
         duration_s = 0.5\nsteps_per_period = 3\n[[axis]]\nkey = \"fluid.viscosity_pa_s\"\nvalues = [1e-3]\n",
    )
    .unwrap();
    let o = sweep(&[s(&f), "--out", s(&dir.join("out")), "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("sweep.toml, line 7") && err.contains("run.steps_per_period"),
        "{err}"
    );
}

#[test]
fn a_local_sweep_collects_one_tidy_table_that_reproduces_and_resumes() {
    let dir = scratch("local");
    let f = files(&dir, TWELVE);
    let out = dir.join("out");
    ok(&sweep(&[s(&f), "--out", s(&out), "--quiet"]));

    // Status: all 12 done.
    let st = sweep(&["status", s(&out), "--json"]);
    ok(&st);
    let v: serde_json::Value = serde_json::from_slice(&st.stdout).unwrap();
    assert_eq!(
        (v["points"].as_u64(), v["done"].as_u64()),
        (Some(12), Some(12))
    );

    // The table: 12 rows, swept keys, status, measures and CASA columns.
    let (h, rows) = read_csv(&out.join("results.csv"));
    assert_eq!(rows.len(), 12);
    for c in [
        "point",
        "id",
        "fluid.viscosity_pa_s",
        "beat.frequency_hz",
        "status",
        "wall_s",
        "error",
        "seed",
        "measures.linear_velocity_um_s",
        "measures.head_rotation_frequency_hz",
        "casa.vcl_um_s",
        "casa.vsl_um_s",
        "casa.alh_max_um",
        "casa.grade",
        "casa_3d.vap_um_s",
        "screw.progression_speed_m_s",
        "screw.axis.0",
        "reach.fraction",
        "reach.fraction_ci95_low",
        "reach.median_time_s",
    ] {
        assert!(h.iter().any(|x| x == c), "column {c} missing from {h:?}");
    }
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    for r in &rows {
        assert_eq!(r[col("status")], "done");
        assert_eq!(r[col("error")], "");
    }
    // The grid: the first axis slowest, log-spaced from 1e-3 to 4e-3 (middle 2e-3).
    let mu: Vec<f64> = rows
        .iter()
        .map(|r| r[col("fluid.viscosity_pa_s")].parse().unwrap())
        .collect();
    assert_eq!(mu[0], 1e-3);
    assert!((mu[4] - 2e-3).abs() < 1e-15, "{mu:?}");
    assert_eq!(mu[11], 4e-3);
    assert_eq!(rows[1][col("beat.frequency_hz")], "20.0");
    // Physics across the grid: in Stokes flow the speed depends on the beat, not the viscosity
    // (same stroke, same path): equal within 1e-9 relative at one frequency; and it grows with
    // the frequency.
    let v_at = |i: usize| -> f64 {
        rows[i][col("measures.linear_velocity_um_s")]
            .parse()
            .unwrap()
    };
    for k in 0..4 {
        let (a, b) = (v_at(k), v_at(8 + k));
        assert!(
            (a - b).abs() <= 1e-9 * a.abs(),
            "viscosity changed the speed: {a} vs {b}"
        );
    }
    assert!(v_at(0) < v_at(1) && v_at(1) < v_at(2) && v_at(2) < v_at(3));

    // Parquet read back by the parquet crate: the same columns and the same numbers, bit for bit.
    {
        use parquet::file::reader::{FileReader, SerializedFileReader};
        use parquet::record::Field;
        let r =
            SerializedFileReader::new(std::fs::File::open(out.join("results.parquet")).unwrap())
                .unwrap();
        assert_eq!(r.metadata().file_metadata().num_rows(), 12);
        for (i, row) in r.get_row_iter(None).unwrap().enumerate() {
            let row = row.unwrap();
            for (name, field) in row.get_column_iter() {
                let csv_cell = &rows[i][col(name)];
                match field {
                    Field::Double(x) => {
                        let y: f64 = csv_cell.parse().unwrap();
                        assert_eq!(x.to_bits(), y.to_bits(), "{name} row {i}");
                    }
                    Field::Long(x) => assert_eq!(x.to_string(), *csv_cell, "{name}"),
                    Field::Str(t) => assert_eq!(t, csv_cell, "{name}"),
                    Field::Null => assert_eq!(csv_cell, "", "{name}"),
                    Field::Bool(b) => assert_eq!(b.to_string(), *csv_cell),
                    other => panic!("{name}: unexpected parquet field {other:?}"),
                }
            }
        }
    }

    // A point's config is complete: `spermsim run` on it gives the same measures, bit for bit.
    let p5 = out.join("points").join("0005");
    let rerun = dir.join("rerun");
    let o = bin()
        .args([
            "run",
            s(&p5.join("config.toml")),
            "--out",
            s(&rerun),
            "--quiet",
        ])
        .output()
        .unwrap();
    ok(&o);
    let a = json(&rerun.join("summary.json"));
    let b = json(&p5.join("result.json"));
    for k in ["measures", "casa", "casa_3d", "screw"] {
        assert_eq!(a[k], b["outcome"][k], "{k}");
    }
    assert_eq!(a["seed"], b["seed"]);

    // Re-running the same sweep runs nothing again; collect is idempotent.
    let before = std::fs::read(p5.join("result.json")).unwrap();
    let csv1 = std::fs::read(out.join("results.csv")).unwrap();
    let pq1 = std::fs::read(out.join("results.parquet")).unwrap();
    ok(&sweep(&[s(&f), "--out", s(&out), "--quiet"]));
    assert_eq!(std::fs::read(p5.join("result.json")).unwrap(), before);
    ok(&sweep(&["collect", s(&out), "--quiet"]));
    assert_eq!(std::fs::read(out.join("results.csv")).unwrap(), csv1);
    assert_eq!(std::fs::read(out.join("results.parquet")).unwrap(), pq1);

    // A different sweep into the same directory is refused, and changes nothing.
    let g = dir.join("other.toml");
    std::fs::write(
        &g,
        format!(
            "base = \"run.toml\"\n{}",
            TWELVE.replace("seed = 3", "seed = 4")
        ),
    )
    .unwrap();
    let o = sweep(&[s(&g), "--out", s(&out), "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("holds another sweep"),
        "{o:?}"
    );
    assert_eq!(std::fs::read(out.join("results.csv")).unwrap(), csv1);
    // So is a directory that is not a sweep's.
    let o = sweep(&[s(&f), "--out", s(&dir), "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn random_and_latin_designs_draw_their_points_once() {
    let dir = scratch("latin");
    let f = files(
        &dir,
        "[design]\nkind = \"latin\"\nn = 5\nseed = 11\n[[axis]]\nkey = \"beat.frequency_hz\"\n\
         range = { from = 15.0, to = 25.0 }\n[[axis]]\nkey = \"run.steps_per_period\"\n\
         range = { from = 30, to = 60 }\n[reach]\ncells = 0\n",
    );
    let out = dir.join("out");
    ok(&sweep(&[s(&f), "--out", s(&out), "--quiet"]));
    let (h, rows) = read_csv(&out.join("results.csv"));
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let mut strata: Vec<usize> = rows
        .iter()
        .map(|r| {
            let fq: f64 = r[col("beat.frequency_hz")].parse().unwrap();
            assert!((15.0..25.0).contains(&fq));
            ((fq - 15.0) / 2.0) as usize
        })
        .collect();
    strata.sort();
    assert_eq!(strata, [0, 1, 2, 3, 4], "one point per stratum");
    // Integer ends give integer values (a usize key of the run config).
    for r in &rows {
        let n: i64 = r[col("run.steps_per_period")].parse().unwrap();
        assert!((30..=60).contains(&n));
        assert_eq!(r[col("status")], "done");
    }
    // Without a population the chance is the deterministic 0 or 1.
    for r in &rows {
        let f: f64 = r[col("reach.fraction")].parse().unwrap();
        assert!(f == 0.0 || f == 1.0);
    }
}

#[test]
fn a_failing_point_is_recorded_and_the_sweep_goes_on() {
    let dir = scratch("failing");
    // A measured waveform file that disappears between the up-front check and the run makes
    // that point fail at run time.
    let wave = dir.join("wave.csv");
    let mut csv = String::from("t_s,s_um,x_um,y_um,z_um\n");
    for k in 0..8 {
        let t = k as f64 * 0.05 / 8.0;
        for i in 0..=20 {
            let sx = i as f64 * 2.5;
            let y = 2.0 * (2.0 * std::f64::consts::PI * (sx / 50.0 - t / 0.05)).sin() * sx / 50.0;
            csv.push_str(&format!("{t},{sx},{},{y},0\n", -2.2 - sx));
        }
    }
    std::fs::write(&wave, &csv).unwrap();
    std::fs::write(dir.join("wave2.csv"), &csv).unwrap();
    std::fs::write(
        dir.join("run.toml"),
        "[beat]\nmodel = \"waveform_csv\"\npath = \"wave.csv\"\nperiod_s = 0.05\n[head]\n\
         resistance = \"exact\"\n[run]\nduration_s = 0.3\nsteps_per_period = 40\n[output]\n\
         figures = false\ngif = false\n",
    )
    .unwrap();
    let f = dir.join("sweep.toml");
    std::fs::write(
        &f,
        "base = \"run.toml\"\n[[axis]]\nkey = \"beat.path\"\nvalues = [\"wave.csv\", \"wave2.csv\"]\n\
         [reach]\ncells = 0\n",
    )
    .unwrap();
    let out = dir.join("out");
    // Check and lay out the sweep (dry run of the Slurm executor), then remove one file.
    ok(&sweep(&[
        s(&f),
        "--out",
        s(&out),
        "--slurm",
        "--dry-run",
        "--quiet",
    ]));
    std::fs::remove_file(dir.join("wave2.csv")).unwrap();
    // The hash of the sweep covers the files it names: it is now another sweep.
    let o = sweep(&[s(&f), "--out", s(&out), "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    // Run the array tasks by hand, as Slurm would: point 0 works, point 1 fails.
    let t0 = bin()
        .args(["sweep", "run-task", s(&out), "--task", "0", "--tasks", "2"])
        .output()
        .unwrap();
    ok(&t0);
    let t1 = bin()
        .args(["sweep", "run-task", s(&out), "--task", "1", "--tasks", "2"])
        .output()
        .unwrap();
    assert_eq!(t1.status.code(), Some(1), "{t1:?}");
    assert!(String::from_utf8_lossy(&t1.stdout).contains("point 0001 failed"));
    let st = sweep(&["status", s(&out)]);
    ok(&st);
    let text = String::from_utf8_lossy(&st.stdout);
    assert!(
        text.contains("2 points: 1 done, 1 failed, 0 pending"),
        "{text}"
    );
    assert!(
        text.contains("failed 0001") && text.contains("wave2.csv"),
        "{text}"
    );
    ok(&sweep(&["collect", s(&out), "--quiet"]));
    let (h, rows) = read_csv(&out.join("results.csv"));
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    assert_eq!(rows[0][col("status")], "done");
    assert_eq!(rows[1][col("status")], "failed");
    assert!(rows[1][col("error")].contains("wave2.csv"));
    assert_eq!(rows[1][col("measures.linear_velocity_um_s")], "");
    assert!(!rows[0][col("measures.linear_velocity_um_s")].is_empty());
}

/// Poll `cond` every 100 ms for up to `secs`.
fn wait_for(secs: u64, mut cond: impl FnMut() -> bool) -> bool {
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(secs) {
        if cond() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    false
}

fn results_in(out: &Path) -> Vec<serde_json::Value> {
    let Ok(d) = std::fs::read_dir(out.join("points")) else {
        return Vec::new();
    };
    let mut v: Vec<serde_json::Value> = d
        .flatten()
        .filter_map(|e| std::fs::read_to_string(e.path().join("result.json")).ok())
        .map(|t| serde_json::from_str(&t).unwrap())
        .collect();
    v.sort_by_key(|r| r["point"].as_u64());
    v
}

/// Slow points (≈ 2 s of one core each): a large chance-to-reach population.
const SLOW: &str = r#"
[[axis]]
key = "beat.frequency_hz"
values = [16.0, 17.0, 18.0, 19.0, 20.0, 21.0, 22.0, 23.0]
[reach]
cells = 800
window_s = 600.0
"#;

#[test]
fn a_killed_local_sweep_loses_only_the_points_in_flight() {
    let dir = scratch("killed");
    let f = files(&dir, SLOW);
    let out = dir.join("out");
    let mut child = bin()
        .args(["sweep", s(&f), "--out", s(&out), "--quiet"])
        .env("RAYON_NUM_THREADS", "1")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let first_pid = child.id();
    assert!(
        wait_for(120, || !results_in(&out).is_empty()),
        "no point finished in 120 s"
    );
    child.kill().unwrap();
    child.wait().unwrap();
    let before = results_in(&out);
    assert!(
        !before.is_empty() && before.len() < 8,
        "{} finished",
        before.len()
    );
    let st = sweep(&["status", s(&out), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&st.stdout).unwrap();
    assert_eq!(v["done"].as_u64(), Some(before.len() as u64));
    assert_eq!(v["pending"].as_u64(), Some(8 - before.len() as u64));
    // The re-run completes the rest and leaves the finished points alone.
    ok(&sweep(&[s(&f), "--out", s(&out), "--quiet"]));
    let after = results_in(&out);
    assert_eq!(after.len(), 8);
    for b in &before {
        let a = &after[b["point"].as_u64().unwrap() as usize];
        assert_eq!(a, b, "a finished point was run again");
        assert_eq!(a["runner"]["pid"].as_u64(), Some(first_pid as u64));
    }
    for p in std::fs::read_dir(out.join("points")).unwrap().flatten() {
        for e in std::fs::read_dir(p.path()).unwrap().flatten() {
            let n = e.file_name().to_string_lossy().into_owned();
            assert!(!n.starts_with('.'), "left behind: {}", e.path().display());
        }
    }
}

#[test]
fn a_two_axis_grid_draws_its_heat_maps() {
    let dir = scratch("map");
    let f = files(
        &dir,
        "[[axis]]\nkey = \"beat.frequency_hz\"\nvalues = [15.0, 20.0, 25.0]\n[[axis]]\n\
         key = \"fluid.viscosity_pa_s\"\nvalues = [1e-3, 2e-3]\n[reach]\ncells = 10\nwindow_s = 60.0\n",
    );
    let out = dir.join("out");
    ok(&sweep(&[s(&f), "--out", s(&out), "--quiet"]));
    let png = std::fs::read(out.join("map.png")).unwrap();
    let dec = png::Decoder::new(std::io::Cursor::new(png));
    let info = dec.read_info().unwrap();
    assert_eq!((info.info().width, info.info().height), (1840, 900));
    let svg = std::fs::read_to_string(out.join("map.svg")).unwrap();
    for t in [
        "Fig. S1: viscosity against frequency",
        "frequency (Hz, categorical)",
        "viscosity (Pa·s, categorical)",
        "progression speed",
        "chance to reach 500 µm in 1 min",
        "µm/s",
    ] {
        assert!(svg.contains(t), "`{t}` not in the SVG");
    }
}

#[test]
fn the_morphospace_scales_are_the_presets_scalings() {
    // Head 1.0 / 1.5 × tail 0.5 / 1.0 of preset A: the points (1, 0.5), (1, 1), (1.5, 1) are
    // presets O, A and B, which the map marks there; run on their own they give the same
    // measures, bit for bit.
    let dir = scratch("morpho-presets");
    let f = files(
        &dir,
        "[[axis]]\nkey = \"cell.head_scale\"\nvalues = [1.0, 1.5]\n[[axis]]\n\
         key = \"cell.tail_scale\"\nvalues = [0.5, 1.0]\n[reach]\ncells = 0\n",
    );
    let out = dir.join("out");
    ok(&sweep(&[s(&f), "--out", s(&out), "--quiet"]));
    for (point, preset) in [("0000", "O"), ("0001", "A"), ("0003", "B")] {
        let cfg = dir.join(format!("{preset}.toml"));
        std::fs::write(
            &cfg,
            BASE.replace("preset = \"A\"", &format!("preset = \"{preset}\"")),
        )
        .unwrap();
        let o = dir.join(format!("run-{preset}"));
        ok(&bin()
            .args(["run", s(&cfg), "--out", s(&o), "--quiet"])
            .output()
            .unwrap());
        let a = json(&o.join("summary.json"));
        let b = json(&out.join("points").join(point).join("result.json"));
        for k in ["measures", "casa", "screw"] {
            assert_eq!(a[k], b["outcome"][k], "preset {preset}, {k}");
        }
    }
    // The heat maps mark the presets.
    let svg = std::fs::read_to_string(out.join("map.svg")).unwrap();
    let texts: Vec<&str> = svg
        .split("<text")
        .skip(1)
        .filter_map(|t| t.split_once('>').and_then(|(_, r)| r.split_once("</text>")))
        .map(|(inner, _)| inner.trim())
        .collect();
    for label in ["B", "O", "A, G\u{2013}K"] {
        assert!(texts.contains(&label), "{label} not marked: {texts:?}");
    }
}

#[test]
fn the_morphospace_example_checks_its_64_points() {
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/morphospace.toml");
    let dir = scratch("morpho-example");
    let out = dir.join("out");
    ok(&sweep(&[
        s(&example),
        "--out",
        s(&out),
        "--slurm",
        "--dry-run",
        "--quiet",
    ]));
    let m = json(&out.join("sweep.json"));
    assert_eq!(m["points"].as_array().unwrap().len(), 64);
    assert_eq!(
        m["axes"],
        serde_json::json!(["cell.head_scale", "cell.tail_scale"])
    );
    assert_eq!(m["grid_shape"], serde_json::json!([8, 8]));
    // Common random numbers: every point's run.seed is the sweep seed.
    assert!(m["points"]
        .as_array()
        .unwrap()
        .iter()
        .all(|p| p["seed"] == 1));
    let script = std::fs::read_to_string(out.join("sweep.sbatch")).unwrap();
    assert!(script.contains("#SBATCH --array=0-63"), "{script}");
    let cfg = std::fs::read_to_string(out.join("points/0063/config.toml")).unwrap();
    assert!(
        cfg.contains("head_scale = 1.5") && cfg.contains("tail_scale = 1.2"),
        "{cfg}"
    );
}

// ---------------------------------------------------------------- Slurm

/// Is a Slurm cluster answering? Without one: print why and skip, unless
/// SPERMSIM_SLURM_REQUIRED=1 (CI), then fail.
fn slurm_available(test: &str) -> bool {
    let required = std::env::var("SPERMSIM_SLURM_REQUIRED").is_ok_and(|v| v == "1");
    let probe = Command::new("sinfo").args(["-h", "-o", "%t"]).output();
    let why = match &probe {
        Err(e) => Some(format!("sinfo cannot run ({e})")),
        Ok(o) if !o.status.success() => Some(format!(
            "sinfo failed: {}",
            String::from_utf8_lossy(&o.stderr).trim()
        )),
        Ok(_) => None,
    };
    match why {
        None => true,
        Some(w) if required => {
            panic!("{test}: SPERMSIM_SLURM_REQUIRED=1 but no Slurm cluster answers: {w}")
        }
        Some(w) => {
            eprintln!(
                "{test}: skipped, no Slurm cluster ({w}); .ci/run starts one (SLURM_CONF), and \
                 SPERMSIM_SLURM_REQUIRED=1 makes this a failure"
            );
            false
        }
    }
}

fn squeue_has(job: &str) -> bool {
    let o = Command::new("squeue")
        .args(["-h", "-r", "-j", job, "-o", "%i"])
        .output()
        .unwrap();
    o.status.success() && !String::from_utf8_lossy(&o.stdout).trim().is_empty()
}

#[test]
fn a_slurm_array_gives_the_local_table_bit_for_bit() {
    if !slurm_available("a_slurm_array_gives_the_local_table_bit_for_bit") {
        return;
    }
    let dir = scratch("slurm-equal");
    let f = files(&dir, TWELVE);
    let local = dir.join("local");
    let on_slurm = dir.join("slurm");
    ok(&sweep(&[s(&f), "--out", s(&local), "--quiet"]));
    let o = sweep(&[
        s(&f),
        "--out",
        s(&on_slurm),
        "--slurm",
        "--tasks",
        "4",
        "--sbatch-arg=--time=00:10:00",
        "--wait",
        "--quiet",
    ]);
    ok(&o);
    let script = std::fs::read_to_string(on_slurm.join("sweep.sbatch")).unwrap();
    assert!(script.contains("#SBATCH --array=0-3"), "{script}");
    assert!(script.contains("#SBATCH --time=00:10:00"));
    assert!(script.contains("sweep run-task"));
    let jobs = json(&on_slurm.join("slurm").join("jobs.json"));
    let job = jobs[0]["job_id"].as_str().unwrap().to_string();
    // Every point ran in an array task of that job, four tasks in all.
    let results = results_in(&on_slurm);
    assert_eq!(results.len(), 12);
    let mut tasks: Vec<String> = results
        .iter()
        .map(|r| {
            assert_eq!(r["runner"]["slurm_job_id"].as_str(), Some(job.as_str()));
            r["runner"]["slurm_array_task_id"]
                .as_str()
                .unwrap()
                .to_string()
        })
        .collect();
    tasks.sort();
    tasks.dedup();
    assert_eq!(tasks, ["0", "1", "2", "3"]);
    // The tables agree in every measure, bit for bit (shortest round-trip decimals).
    let a = measures_by_point(&local.join("results.csv"));
    let b = measures_by_point(&on_slurm.join("results.csv"));
    assert_eq!(a.len(), 12);
    assert_eq!(a, b);
    // Status names the job.
    let st = sweep(&["status", s(&on_slurm)]);
    ok(&st);
    let text = String::from_utf8_lossy(&st.stdout);
    assert!(
        text.contains("12 points: 12 done") && text.contains(&format!("Slurm job {job}")),
        "{text}"
    );
}

#[test]
fn a_killed_slurm_task_is_completed_by_the_rerun() {
    if !slurm_available("a_killed_slurm_task_is_completed_by_the_rerun") {
        return;
    }
    let dir = scratch("slurm-kill");
    let f = files(&dir, SLOW);
    let out = dir.join("out");
    ok(&sweep(&[
        s(&f),
        "--out",
        s(&out),
        "--slurm",
        "--tasks",
        "2",
        "--quiet",
    ]));
    let jobs = json(&out.join("slurm").join("jobs.json"));
    let job = jobs[0]["job_id"].as_str().unwrap().to_string();
    // Task 0 runs points 0, 2, 4, 6: cancel it once its first point is done.
    let task0_done = || {
        results_in(&out)
            .iter()
            .any(|r| r["runner"]["slurm_array_task_id"].as_str() == Some("0"))
    };
    assert!(
        wait_for(300, task0_done),
        "task 0 finished no point in 300 s"
    );
    let c = Command::new("scancel")
        .arg(format!("{job}_0"))
        .output()
        .unwrap();
    ok(&c);
    assert!(
        wait_for(300, || !squeue_has(&job)),
        "job {job} still queued after 300 s"
    );
    let first = results_in(&out);
    let from_task0 = first
        .iter()
        .filter(|r| r["point"].as_u64().unwrap() % 2 == 0)
        .count();
    assert!(
        (1..4).contains(&from_task0),
        "task 0 was cancelled mid-way: {from_task0} of its 4 points finished"
    );
    let st = sweep(&["status", s(&out), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&st.stdout).unwrap();
    assert!(v["pending"].as_u64().unwrap() >= 1, "{v}");
    // The re-run submits only the unfinished task and completes it.
    let o = sweep(&[
        s(&f),
        "--out",
        s(&out),
        "--slurm",
        "--tasks",
        "2",
        "--wait",
        "--quiet",
    ]);
    ok(&o);
    let jobs = json(&out.join("slurm").join("jobs.json"));
    assert_eq!(jobs.as_array().unwrap().len(), 2);
    assert_eq!(jobs[1]["array"].as_str(), Some("0"));
    let second = jobs[1]["job_id"].as_str().unwrap();
    let after = results_in(&out);
    assert_eq!(after.len(), 8);
    for r in &after {
        assert_eq!(r["status"].as_str(), Some("done"));
    }
    for b in &first {
        let a = &after[b["point"].as_u64().unwrap() as usize];
        assert_eq!(a, b, "a finished point was run again");
    }
    let rerun: Vec<&serde_json::Value> = after
        .iter()
        .filter(|r| r["runner"]["slurm_job_id"].as_str() == Some(second))
        .collect();
    assert_eq!(rerun.len(), 8 - first.len());
    for p in std::fs::read_dir(out.join("points")).unwrap().flatten() {
        for e in std::fs::read_dir(p.path()).unwrap().flatten() {
            let n = e.file_name().to_string_lossy().into_owned();
            assert!(!n.starts_with('.'), "left behind: {}", e.path().display());
        }
    }
}
