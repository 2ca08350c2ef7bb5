//! Robustness: every reader returns `Ok` or a typed error on any input — never a panic, never
//! an unbounded allocation — and every bad input through the binary is a one-line exit-2 error
//! that leaves nothing behind, interrupted runs included.
//!
//! * Property tests (proptest) feed the readers arbitrary bytes and structurally valid inputs
//!   with extreme values: run configs (through the same `run::load` as `spermsim run`), cell
//!   files, `[beat]` files, waveform CSVs, CASA CSVs and TrackMate exports. The test binary runs under a capped global allocator ([`ALLOCATOR`], 1 GiB), so
//!   an input that makes a reader try to allocate more aborts the test instead of passing.
//! * The table test runs the binary on bad inputs of `presets`, `cell`, `mesh`, `resistance`,
//!   `beat`, `casa` and `run`, each in a fresh directory, and asserts the exit status, a one-line
//!   message naming the file, line and key where there is one, no raw control bytes on stderr,
//!   and that the directory holds exactly what it held before.
//! * SIGINT/SIGTERM sent to a running `spermsim beat` / `mesh` leaves no staging directory or
//!   partial file, and the previous output survives.

use cap::Cap;
use proptest::prelude::*;
use spermsim::beat::MeasuredWaveform;
use spermsim::geometry::{CellGeometry, MeshOptions};
use spermsim::scenario::{build_model, BeatConfig};
use spermsim::CellParams;
use spermsim_cli::commands::beat::{infer_period, read_beat_config, read_waveform_csv};
use spermsim_cli::commands::casa::{parse_tracks, Scales};
use spermsim_cli::input::parse_toml;
use std::alloc;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The test process may hold at most 1 GiB: an input that implies more aborts the test.
#[global_allocator]
static ALLOCATOR: Cap<alloc::System> = Cap::new(alloc::System, 1 << 30);

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("spermsim-robust-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_spermsim"))
}

fn normal_cell_toml() -> String {
    let out = bin()
        .args(["cell", "show", "--preset", "A"])
        .output()
        .unwrap();
    assert!(out.status.success());
    String::from_utf8(out.stdout).unwrap()
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: 48,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// A value that is typical, on the edge or absurd.
fn extreme() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => 0.01f64..100.0,
        1 => Just(0.0),
        1 => Just(-1.0),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(1e-300),
        1 => Just(1e300),
        1 => Just(f64::MAX),
        1 => 100.0f64..2000.0,
    ]
}

fn count() -> impl Strategy<Value = usize> {
    prop_oneof![
        3 => 0usize..200,
        1 => Just(usize::MAX),
        1 => 1_000usize..20_000,
        1 => Just(1usize << 40),
    ]
}

fn cell_strategy() -> impl Strategy<Value = CellParams> {
    (
        proptest::collection::vec(extreme(), 16),
        proptest::collection::vec(proptest::bool::weighted(0.12), 16),
        (count(), count(), count()),
        ".{0,12}",
    )
        .prop_map(|(v, wild, (doublets, singlets, nodes), name)| {
            let mut c = CellParams::normal();
            c.name = name;
            // Each value is extreme with probability 0.12, so that validation passes often
            // and the builders run.
            let pick = |i: usize, normal: f64| if wild[i] { v[i] } else { normal };
            let within =
                |x: f64, lo: f64, hi: f64| if x.is_finite() { x.clamp(lo, hi) } else { lo };
            c.head.length_um = pick(0, within(v[0], 1.0, 20.0));
            c.head.width_um = pick(1, c.head.length_um * 0.6);
            c.head.thickness_um = pick(2, c.head.width_um * 0.5);
            c.head.tip_radius_um = pick(3, 0.3);
            c.head.base_radius_um = pick(8, 0.3 * c.head.width_um);
            c.midpiece.length_um = pick(4, within(v[4], 0.5, 50.0));
            c.principal_piece.length_um = pick(5, within(v[5], 5.0, 900.0));
            c.terminal_piece.length_um = pick(6, within(v[6], 0.2, 50.0));
            c.principal_piece.diameter_start_um = pick(7, 0.5);
            c.density.head_kg_m3 = pick(9, 1100.0);
            c.axoneme.doublets = if wild[10] { doublets } else { 9 };
            c.axoneme.central_singlets = if wild[11] { singlets } else { 2 };
            c.axoneme.dynein_nodes = if wild[12] { nodes } else { 100 };
            c
        })
}

proptest! {
    #![proptest_config(config())]

    /// Arbitrary bytes as a cell file: a parse error or a cell; a cell that validates meshes.
    #[test]
    fn cell_files_of_arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let text = String::from_utf8_lossy(&bytes);
        if let Ok(cell) = parse_toml::<CellParams>(&text, Path::new("x.toml")) {
            if cell.validate().is_ok() {
                let opts = MeshOptions { resolution: 4, axoneme: false };
                prop_assert!(CellGeometry::build(&cell, None, &opts).is_ok());
            }
        }
    }

    /// Structurally valid cells with extreme values: validation decides, and everything it
    /// accepts meshes (with the size computed up front) and beats.
    #[test]
    fn cells_with_extreme_values(cell in cell_strategy()) {
        let text = toml::to_string(&cell).unwrap_or_default();
        let back = parse_toml::<CellParams>(&text, Path::new("x.toml"));
        if cell.validate().is_ok() {
            let back = back.unwrap();
            prop_assert!(back.validate().is_ok());
            let opts = MeshOptions { resolution: 3, axoneme: true };
            let n = CellGeometry::triangle_count(&cell, &opts);
            prop_assert!(n.is_finite() && n < 1e7, "{n}");
            let g = CellGeometry::build(&cell, None, &opts).unwrap();
            let actual: usize = g.parts.iter().map(|p| p.mesh.triangles.len()).sum();
            prop_assert_eq!(actual as f64, n);
            let model = build_model(&cell, &BeatConfig::default());
            prop_assert!(model.is_ok(), "a valid cell that does not beat: {:?}", model.err());
            prop_assert!(model.unwrap().arclengths().len() <= 10_001);
        }
    }

    /// `[beat]` files: arbitrary bytes, and every model with an extreme value for one key.
    #[test]
    fn beat_files(
        bytes in proptest::collection::vec(any::<u8>(), 0..300),
        model in prop_oneof![
            Just("switch_point"), Just("planar_wave"), Just("helical_wave"),
            Just("activated_wave"), Just("waveform_csv"), Just("elastohydrodynamic"), Just("x")
        ],
        key in prop_oneof![
            Just("frequency_hz"), Just("nodes"), Just("wavelength_um"), Just("dynein_nodes"),
            Just("settle_s"), Just("samples_per_period"), Just("segments"), Just("period_s"),
            Just("curvature_per_um"), Just("tangent_angle_amplitude_deg")
        ],
        value in prop_oneof![
            Just("1e300".to_string()), Just("-1".to_string()), Just("nan".to_string()),
            Just("inf".to_string()), Just("0".to_string()), Just("18446744073709551615".to_string()),
            Just("1000000000".to_string()), Just("\"text\"".to_string()), Just("7".to_string())
        ],
    ) {
        let d = scratch("beatprop");
        let raw = d.join("raw.toml");
        std::fs::write(&raw, &bytes).unwrap();
        let _ = read_beat_config(&raw);
        let file = d.join("beat.toml");
        std::fs::write(&file, format!("[beat]\nmodel = \"{model}\"\n{key} = {value}\n")).unwrap();
        if let Ok(cfg) = read_beat_config(&file) {
            // The elastohydrodynamic beat integrates a rod to its limit cycle (seconds); its
            // bounds are checked by its own validation, which is what runs first.
            if !matches!(cfg, BeatConfig::Elastohydrodynamic(_)) {
                let _ = build_model(&CellParams::normal(), &cfg);
            }
        }
        let _ = std::fs::remove_dir_all(&d);
    }

    /// Waveform CSVs: arbitrary bytes, and grids of snapshots × nodes with extreme values.
    #[test]
    fn waveform_csvs(
        bytes in proptest::collection::vec(any::<u8>(), 0..400),
        m in 0usize..12,
        k in 0usize..12,
        values in proptest::collection::vec(extreme(), 8),
    ) {
        let d = scratch("waveprop");
        let raw = d.join("raw.csv");
        std::fs::write(&raw, &bytes).unwrap();
        if let Ok(rows) = read_waveform_csv(&raw) {
            if let Ok(p) = infer_period(&rows) {
                let _ = MeasuredWaveform::from_rows(&rows, p);
            }
        }
        let mut text = String::from("t_s,s_um,x_um,y_um,z_um\n");
        for i in 0..m {
            for j in 0..k {
                let bad = values[(i * k + j) % 8];
                let t = if j == 3 { bad } else { i as f64 * 0.005 };
                let s = j as f64;
                let y = if (i + j) % 5 == 0 { bad } else { 0.1 * i as f64 };
                text += &format!("{t},{s},{},{y},0\n", -(j as f64));
            }
        }
        let grid = d.join("grid.csv");
        std::fs::write(&grid, text).unwrap();
        if let Ok(rows) = read_waveform_csv(&grid) {
            if let Ok(p) = infer_period(&rows) {
                if let Ok(w) = MeasuredWaveform::from_rows(&rows, p) {
                    let mut st = spermsim::beat::BeatModel::new_state(&w);
                    spermsim::beat::BeatModel::evaluate(&w, 0.001, &mut st);
                    prop_assert!(st.r.iter().all(|r| r.is_finite()));
                }
            }
        }
        let _ = std::fs::remove_dir_all(&d);
    }

    /// CASA CSVs and TrackMate exports: arbitrary bytes, and tables with extreme values and
    /// unit rows. A track that is measured has finite speeds.
    #[test]
    fn track_files(
        bytes in proptest::collection::vec(any::<u8>(), 0..400),
        values in proptest::collection::vec(extreme(), 24),
        ux in prop_oneof![Just("micron"), Just("nm"), Just("pixel"), Just("furlong"), Just("")],
        uy in prop_oneof![Just("micron"), Just("mm"), Just("pixel")],
        ut in prop_oneof![Just("sec"), Just("frame"), Just("ms"), Just("?")],
        px in prop_oneof![Just(None), Just(Some(0.5)), Just(Some(-1.0)), Just(Some(f64::NAN))],
    ) {
        let scales = Scales { pixel_size_um: px, frame_interval_s: px.map(|p| p * 0.1), times_only_order: false };
        let text = String::from_utf8_lossy(&bytes);
        let _ = parse_tracks(&text, Path::new("t.csv"), &Scales::default());
        let _ = parse_tracks(&text, Path::new("t.csv"), &scales);
        let mut plain = String::from("track_id,t_s,x_um,y_um\n");
        let mut tm = format!(
            "TRACK_ID,POSITION_X,POSITION_Y,POSITION_T\nTrack ID,X,Y,T\nTrack ID,X,Y,T\n,({ux}),({uy}),({ut})\n"
        );
        for i in 0..24 {
            let t = if i == 7 { values[i] } else { i as f64 / 60.0 };
            let x = if i % 4 == 0 { values[i] } else { i as f64 };
            plain += &format!("1,{t},{x},{}\n", values[(i + 5) % 24]);
            tm += &format!("0,{x},{},{t}\n", values[(i + 3) % 24]);
        }
        for (file, scales) in [(plain, Scales::default()), (tm, scales)] {
            if let Ok((_, tracks)) = parse_tracks(&file, Path::new("t.csv"), &scales) {
                for tr in tracks {
                    let p: Vec<glam::DVec3> = tr.pos_um.iter().map(|p| *p * 1e-6).collect();
                    if let Ok(spermsim::analysis::casa::CasaOutcome::Measured(m)) =
                        spermsim::analysis::casa::measure(&tr.t_s, &p, &Default::default())
                    {
                        prop_assert!(m.vcl_um_s.is_finite() && m.vsl_um_s.is_finite());
                    }
                }
            }
        }
    }

    /// Run configs: arbitrary bytes, and every key of every table with an extreme value, through
    /// the same `load` that `spermsim run` and sweeps use (parse, cell, scenario, limits).
    #[test]
    fn run_configs(
        bytes in proptest::collection::vec(any::<u8>(), 0..400),
        key in prop_oneof![
            Just("run.duration_s"), Just("run.steps_per_period"), Just("run.seed"),
            Just("output.snapshot_rate_hz"), Just("output.gif_frames"), Just("casa.frame_rate_hz"),
            Just("casa.smoothing_points"), Just("fluid.viscosity_pa_s"), Just("fluid.temperature_c"),
            Just("hydro.wavelength_um"), Just("head.radius_um"), Just("cell.head_scale"),
            Just("cell.tail_scale"), Just("beat.frequency_hz"), Just("beat.nodes")
        ],
        value in prop_oneof![
            Just("1e300".to_string()), Just("-1".to_string()), Just("nan".to_string()),
            Just("inf".to_string()), Just("0".to_string()), Just("18446744073709551615".to_string()),
            Just("1000000000".to_string()), Just("\"text\"".to_string()), Just("1e-300".to_string()),
            Just("[1, 2]".to_string())
        ],
    ) {
        let d = scratch("runprop");
        let raw = d.join("raw.toml");
        std::fs::write(&raw, &bytes).unwrap();
        let _ = spermsim_cli::commands::run::load(&raw);
        let (table, k) = key.split_once('.').unwrap();
        let head = if key == "head.radius_um" { "resistance = \"sphere\"\n" } else { "" };
        let beat = if table == "beat" { "model = \"planar_wave\"\n" } else { "" };
        let cell = if table == "cell" { "preset = \"A\"\n" } else { "" };
        let text = format!("[{table}]\n{head}{beat}{cell}{k} = {value}\n");
        let file = d.join("run.toml");
        std::fs::write(&file, text).unwrap();
        let _ = spermsim_cli::commands::run::load(&file);
        let _ = std::fs::remove_dir_all(&d);
    }
}

// ---------------------------------------------------------------------------------------------
// The table of bad inputs through the binary.

/// What a case expects.
struct Case {
    /// Name in failure messages.
    name: &'static str,
    /// Arguments.
    args: Vec<String>,
    /// Files to create first (relative path, contents).
    files: Vec<(&'static str, Vec<u8>)>,
    /// Expected exit status.
    status: i32,
    /// Texts the (one-line) error must contain.
    contains: Vec<&'static str>,
    /// Entries that may appear in the directory (a success case's output).
    creates: Vec<&'static str>,
}

fn case(name: &'static str, args: &[&str], contains: &[&'static str]) -> Case {
    Case {
        name,
        args: args.iter().map(|s| s.to_string()).collect(),
        files: Vec::new(),
        status: 2,
        contains: contains.to_vec(),
        creates: Vec::new(),
    }
}

impl Case {
    fn with(mut self, path: &'static str, contents: impl Into<Vec<u8>>) -> Case {
        self.files.push((path, contents.into()));
        self
    }
    fn ok(mut self, creates: &[&'static str]) -> Case {
        self.status = 0;
        self.creates = creates.to_vec();
        self
    }
}

fn listing(dir: &Path) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            out.insert(p.strip_prefix(dir).unwrap().to_string_lossy().into_owned());
            if e.file_type().unwrap().is_dir() {
                stack.push(p);
            }
        }
    }
    out
}

fn run_case(c: &Case, root: &Path) -> Result<(), String> {
    let dir = root.join(c.name);
    std::fs::create_dir_all(&dir).unwrap();
    for (p, bytes) in &c.files {
        let path = dir.join(p);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).unwrap();
        }
        std::fs::write(path, bytes).unwrap();
    }
    let before = listing(&dir);
    let started = Instant::now();
    let out = bin().args(&c.args).current_dir(&dir).output().unwrap();
    let took = started.elapsed();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    let code = out.status.code().unwrap_or(-1);
    let mut problems = Vec::new();
    if code != c.status {
        problems.push(format!("exit status {code}, expected {}", c.status));
    }
    if err.contains("panicked") || err.contains("stack backtrace") || err.contains("RUST_BACKTRACE")
    {
        problems.push("a panic".into());
    }
    if out
        .stderr
        .iter()
        .any(|&b| (b < 0x20 && b != b'\n') || b == 0x7f)
    {
        problems.push("raw control bytes on stderr".into());
    }
    if c.status == 2 {
        let lines: Vec<&str> = err.trim_end().lines().collect();
        if lines.len() != 1 || !lines[0].starts_with("error: ") {
            problems.push(format!("not a one-line error: {err:?}"));
        }
        if !out.stdout.is_empty() {
            problems.push("output on stdout".into());
        }
    }
    for want in &c.contains {
        if !err.contains(want) {
            problems.push(format!("stderr lacks `{want}`"));
        }
    }
    let after = listing(&dir);
    let new: Vec<&String> = after
        .difference(&before)
        .filter(|e| !c.creates.contains(&e.as_str()))
        .collect();
    if !new.is_empty() {
        problems.push(format!("left behind: {new:?}"));
    }
    let lost: Vec<&String> = before.difference(&after).collect();
    if !lost.is_empty() {
        problems.push(format!("lost: {lost:?}"));
    }
    if took > Duration::from_secs(30) {
        problems.push(format!("took {took:?}"));
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "{}: {} — stderr: {err}",
            c.name,
            problems.join("; ")
        ))
    }
}

fn bad_cells(normal: &str) -> Vec<Case> {
    let edit = |from: &str, to: &str| -> Vec<u8> {
        assert!(normal.contains(from), "{from}");
        normal.replacen(from, to, 1).into_bytes()
    };
    let show = |name: &'static str, contents: Vec<u8>, want: &[&'static str]| {
        case(name, &["cell", "show", "--cell", "c.toml"], want).with("c.toml", contents)
    };
    vec![
        case("cell-none", &["cell", "show"], &["give a cell"]),
        case(
            "cell-unknown-preset",
            &["cell", "show", "--preset", "Z"],
            &["unknown preset `Z`"],
        ),
        case(
            "cell-missing-file",
            &["cell", "show", "--cell", "nope.toml"],
            &["nope.toml"],
        ),
        show(
            "cell-binary",
            b"\x00\x1b[2J\xff\xfe\x01garbage\x07".to_vec(),
            &["c.toml"],
        ),
        show("cell-empty", Vec::new(), &["c.toml", "missing field"]),
        show(
            "cell-unknown-key",
            edit("length_um = 4.2", "length_um = 4.2\nlenght_um = 1"),
            &["c.toml, line", "lenght_um"],
        ),
        show(
            "cell-negative",
            edit("length_um = 4.2", "length_um = -4.2"),
            &["c.toml, line", "head.length_um"],
        ),
        show(
            "cell-nan",
            edit("length_um = 4.2", "length_um = nan"),
            &["c.toml, line", "head.length_um"],
        ),
        show(
            "cell-dynein-huge",
            edit("dynein_nodes = 100", "dynein_nodes = 1000000"),
            &["c.toml, line", "axoneme.dynein_nodes", "the limit is"],
        ),
        show(
            "cell-dynein-overflow",
            edit(
                "dynein_nodes = 100",
                "dynein_nodes = 100000000000000000000000",
            ),
            &["c.toml, line", "dynein_nodes"],
        ),
        show(
            "cell-doublets-100",
            edit("doublets = 9", "doublets = 100"),
            &["c.toml, line", "axoneme.doublets", "the limit is 64"],
        ),
        show(
            "cell-group-beyond",
            edit("group_three = [2, 3, 4]", "group_three = [70, 71, 72]"),
            &["c.toml, line", "axoneme.group_three"],
        ),
        show(
            "cell-tail-km",
            edit("length_um = 46.0", "length_um = 1e9"),
            &["c.toml, line", "principal_piece.length_um"],
        ),
        show(
            "cell-name-escape",
            edit("name = \"normal\"", "name = \"a\\u001b[31mred\""),
            &["c.toml, line", "`name`", "control characters"],
        ),
        show(
            "cell-thin-head",
            edit("thickness_um = 1.5", "thickness_um = 0.011"),
            &["c.toml, line", "head.thickness_um"],
        ),
        show(
            "cell-density",
            edit("head_kg_m3 = 1100.0", "head_kg_m3 = 1e12"),
            &["c.toml, line", "density.head_kg_m3"],
        ),
        case(
            "cell-device",
            &["cell", "show", "--cell", "/dev/zero"],
            &["/dev/zero", "not a regular file"],
        ),
        case(
            "cell-directory",
            &["cell", "show", "--cell", "d"],
            &["cell file d", "not a regular file"],
        )
        .with("d/x", "1"),
        show(
            "cell-latin1",
            b"name = \"t\xeate\"\n".to_vec(),
            &["c.toml", "not UTF-8"],
        ),
        show(
            "cell-wrong-type",
            edit("doublets = 9", "doublets = \"nine\""),
            &["c.toml, line", "doublets"],
        ),
    ]
}

fn bad_meshes(normal: &str) -> Vec<Case> {
    let named = |n: &str| normal.replacen("name = \"normal\"", &format!("name = \"{n}\""), 1);
    let long = normal.replacen("length_um = 46.0", "length_um = 900.0", 1);
    vec![
        case(
            "mesh-resolution",
            &["mesh", "--preset", "A", "--resolution", "100000"],
            &["--resolution"],
        ),
        case(
            "mesh-triangles",
            &[
                "mesh",
                "--cell",
                "long.toml",
                "--resolution",
                "256",
                "--axoneme",
            ],
            &[
                "--resolution",
                "would need",
                "mesh triangles",
                "the limit is",
            ],
        )
        .with("long.toml", long),
        case(
            "mesh-device",
            &["mesh", "--preset", "A", "--out", "/dev/null"],
            &["/dev/null", "is a device"],
        ),
        case(
            "mesh-directory",
            &["mesh", "--preset", "A", "--out", "d"],
            &["--out d", "is a directory"],
        )
        .with("d/keep.txt", "mine"),
        case(
            "mesh-foreign-file",
            &["mesh", "--preset", "A", "--out", "x.stl"],
            &["not written by spermsim", "--force"],
        )
        .with("x.stl", "my own data"),
        case(
            "mesh-no-parent",
            &["mesh", "--preset", "A", "--out", "no/such/x.stl"],
            &["does not exist"],
        ),
        case(
            "mesh-dotdot",
            &["mesh", "--preset", "A", "--out", ".."],
            &["--out"],
        ),
        case("mesh-name-traversal", &["mesh", "--cell", "c.toml"], &[])
            .with("c.toml", named("../../escape"))
            .ok(&["_.._escape.stl"]),
        // An empty name labels no output: refused where the cell is read.
        case(
            "mesh-name-empty",
            &["mesh", "--cell", "c.toml"],
            &["c.toml, line 2", "`name`", "needs a name"],
        )
        .with("c.toml", named("")),
        case(
            "mesh-name-hidden",
            &["mesh", "--cell", "c.toml", "--format", "obj"],
            &[],
        )
        .with("c.toml", named(".hidden"))
        .ok(&["hidden.obj"]),
        case("mesh-name-absolute", &["mesh", "--cell", "c.toml"], &[])
            .with("c.toml", named("/tmp/owned"))
            .ok(&["_tmp_owned.stl"]),
        case(
            "mesh-bad-cell",
            &["mesh", "--cell", "c.toml"],
            &["c.toml, line", "axoneme.dynein_nodes"],
        )
        .with(
            "c.toml",
            normal.replacen("dynein_nodes = 100", "dynein_nodes = 0", 1),
        ),
    ]
}

fn bad_resistances() -> Vec<Case> {
    let r = |name: &'static str, args: &[&str], want: &[&'static str]| {
        let mut a = vec!["resistance"];
        a.extend_from_slice(args);
        case(name, &a, want)
    };
    vec![
        r(
            "res-points-huge",
            &["--sphere", "1", "--points", "1000000000"],
            &["`--points`", "would need", "the limit is 4000"],
        ),
        r(
            "res-points-few",
            &["--sphere", "1", "--points", "10"],
            &["`--points`", "at least 42"],
        ),
        r(
            "res-eps-big",
            &["--sphere", "1", "--epsilon-ratio", "1"],
            &["`--epsilon-ratio`", "[0.001, 0.2]"],
        ),
        r(
            "res-eps-tiny",
            &["--sphere", "1", "--epsilon-ratio", "1e-9"],
            &["`--epsilon-ratio`"],
        ),
        r(
            "res-eps-nan",
            &["--sphere", "1", "--epsilon-ratio", "NaN"],
            &["`--epsilon-ratio`"],
        ),
        r(
            "res-eps-sliver",
            &["--ellipsoid", "1,1,1e-5"],
            &["would need"],
        ),
        r(
            "res-exact-overflow",
            &["--ellipsoid", "1e300,1,1", "--method", "exact"],
            &["exact ellipsoid resistance", "semi-axes"],
        ),
        r(
            "res-exact-underflow",
            &["--ellipsoid", "1e-300,1e-300,1e300", "--method", "exact"],
            &["semi-axes"],
        ),
        r(
            "res-ellipsoid-two",
            &["--ellipsoid", "1,2"],
            &["--ellipsoid", "three positive semi-axes"],
        ),
        r(
            "res-ellipsoid-text",
            &["--ellipsoid", "a,b,c"],
            &["--ellipsoid"],
        ),
        r("res-sphere-negative", &["--sphere", "-1"], &["--sphere -1"]),
        r(
            "res-viscosity-zero",
            &["--sphere", "1", "--viscosity", "0"],
            &["--viscosity"],
        ),
        r(
            "res-viscosity-overflow",
            &["--sphere", "1", "--method", "exact", "--viscosity", "1e308"],
            &["`--viscosity`", "at most 1e4"],
        ),
        r(
            "res-exact-preset",
            &["--preset", "A", "--method", "exact"],
            &["only to ellipsoids"],
        ),
        r("res-bad-cell", &["--cell", "c.toml"], &["c.toml"]).with("c.toml", "name = 3\n"),
    ]
}

fn bad_beats(normal: &str) -> Vec<Case> {
    let b =
        |name: &'static str, beat: &'static str, contents: &'static str, want: &[&'static str]| {
            case(
                name,
                &["beat", "--preset", "A", "--beat", beat, "--out", "o"],
                want,
            )
            .with(beat, contents)
        };
    vec![
        case(
            "beat-snapshots-huge",
            &[
                "beat",
                "--preset",
                "A",
                "--snapshots",
                "1000000000",
                "--out",
                "o",
            ],
            &["`--snapshots`", "the limit is"],
        ),
        case(
            "beat-snapshots-few",
            &["beat", "--preset", "A", "--snapshots", "3", "--out", "o"],
            &["--snapshots 3"],
        ),
        b(
            "beat-samples",
            "p.toml",
            "[beat]\nmodel = \"planar_wave\"\nnodes = 9000\n",
            &["`--snapshots`", "would need", "centreline samples"],
        )
        .tap_args(&["--snapshots", "90000"]),
        case(
            "beat-missing",
            &["beat", "--preset", "A", "--beat", "nope.toml", "--out", "o"],
            &["nope.toml"],
        ),
        b(
            "beat-unresolved",
            "b.toml",
            // Coiled too tightly for its nodes, yet clear of the head (the scenario refuses a
            // flagellum through the head it is attached to).
            "[beat]\nmodel = \"helical_wave\"\ncurvature_per_um = 5\n",
            &["warning: the centreline turns by", "not resolved"],
        )
        .ok(&[
            "o",
            "o/beat.json",
            "o/waveform.csv",
            "o/waveform.png",
            "o/waveform.svg",
            "o/beat.gif",
            "o/.spermsim-output",
        ]),
        b(
            "beat-no-table",
            "b.toml",
            "[run]\nduration_s = 1\n",
            &["b.toml", "no [beat] table"],
        ),
        b(
            "beat-unknown-model",
            "b.toml",
            "[beat]\nmodel = \"wiggle\"\n",
            &["b.toml, line"],
        ),
        b(
            "beat-nodes-huge",
            "b.toml",
            "[beat]\nmodel = \"planar_wave\"\nnodes = 10000000\n",
            &["b.toml, line 3", "beat.nodes", "the limit is"],
        ),
        b(
            "beat-frequency",
            "b.toml",
            "[beat]\nmodel = \"switch_point\"\nfrequency_hz = -1\n",
            &["b.toml, line 3", "frequency_hz"],
        ),
        b(
            "beat-unknown-key",
            "b.toml",
            "[beat]\nmodel = \"switch_point\"\nfrequncy_hz = 20\n",
            &["b.toml, line 3", "frequncy_hz"],
        ),
        b(
            "beat-settle",
            "b.toml",
            "[beat]\nmodel = \"elastohydrodynamic\"\nsettle_s = 1e6\n",
            &["b.toml", "beat.settle_s", "the limit is"],
        ),
        b(
            "beat-ehd-samples",
            "b.toml",
            "[beat]\nmodel = \"elastohydrodynamic\"\nsamples_per_period = 100000000\n",
            &["b.toml", "beat.samples_per_period"],
        ),
        b(
            "beat-csv-binary",
            "w.csv",
            "\x00\x01\x1b[2J\x7f\n\x02,\x03\n",
            &["w.csv"],
        ),
        b(
            "beat-csv-one-row",
            "w.csv",
            "t_s,s_um,x_um,y_um,z_um\n0,0,0,0,0\n",
            &["w.csv: ", "at least 3"],
        ),
        b(
            "beat-csv-nan",
            "w.csv",
            "t_s,s_um,x_um,y_um,z_um\n0,0,0,NaN,0\n0,1,-1,0,0\n",
            &["w.csv, line 2", "finite"],
        ),
        b(
            "beat-csv-text",
            "w.csv",
            "t_s,s_um,x_um,y_um,z_um\n0,0,\x1b[31m,0,0\n",
            &["w.csv, line 2", "is not a number", "\\u{1b}"],
        ),
        b(
            "beat-csv-header",
            "w.csv",
            "a,b,c\n1,2,3\n",
            &["w.csv, line 1", "missing column `t_s`"],
        ),
        case(
            "beat-over-study",
            &["beat", "--preset", "A", "--out", "s"],
            &["holds the output of `spermsim study`"],
        )
        .with("s/summary.json", "{}")
        .with("s/report.md", "# study"),
        case(
            "beat-over-run",
            &["beat", "--preset", "A", "--out", "r"],
            &["holds the output of `spermsim run`"],
        )
        .with("r/summary.json", "{}")
        .with("r/trajectory.csv", "t"),
        case(
            "beat-over-user-dir",
            &["beat", "--preset", "A", "--out", "mine"],
            &["is not a previous `spermsim beat` output", "--force"],
        )
        .with("mine/thesis.tex", "precious"),
        case(
            "beat-over-file",
            &["beat", "--preset", "A", "--out", "f"],
            &["is a file"],
        )
        .with("f", "data"),
        case(
            "beat-bad-cell",
            &["beat", "--cell", "c.toml", "--out", "o"],
            &["c.toml, line", "head.length_um"],
        )
        .with(
            "c.toml",
            normal.replacen("length_um = 4.2", "length_um = 0", 1),
        ),
        case(
            "beat-no-parent",
            &["beat", "--preset", "A", "--out", "a/b/c"],
            &["does not exist"],
        ),
    ]
}

trait TapArgs {
    fn tap_args(self, extra: &[&str]) -> Self;
}

impl TapArgs for Case {
    fn tap_args(mut self, extra: &[&str]) -> Self {
        self.args.extend(extra.iter().map(|s| s.to_string()));
        self
    }
}

fn trackmate(units: &str, rows: &str) -> String {
    format!(
        "TRACK_ID,POSITION_X,POSITION_Y,POSITION_T\nTrack ID,X,Y,T\nTrack ID,X,Y,T\n{units}\n{rows}"
    )
}

fn track_rows(n: usize, f: impl Fn(usize) -> String) -> String {
    (0..n).map(|i| f(i) + "\n").collect()
}

fn bad_casas() -> Vec<Case> {
    let c = |name: &'static str, contents: String, extra: &[&str], want: &[&'static str]| {
        let mut a = vec!["casa", "t.csv"];
        a.extend_from_slice(extra);
        case(name, &a, want).with("t.csv", contents)
    };
    let walk = track_rows(30, |i| {
        format!("{},{},{}", i as f64 / 60.0, i, (i % 3) as f64)
    });
    vec![
        case("casa-missing", &["casa", "nope.csv"], &["nope.csv"]),
        case(
            "casa-device",
            &["casa", "/dev/zero"],
            &["/dev/zero", "not a regular file"],
        ),
        case(
            "beat-csv-device",
            &["beat", "--preset", "A", "--beat", "/dev/zero", "--out", "o"],
            &["/dev/zero", "not a regular file"],
        ),
        c("casa-empty", String::new(), &[], &["t.csv", "empty file"]),
        c(
            "casa-binary",
            "\x00\x1b[2J\x07\x01\x02\n\x03\x04".into(),
            &[],
            &["t.csv"],
        ),
        c(
            "casa-header",
            "time,x,y\n0,0,0\n".into(),
            &[],
            &["t.csv, line 1", "unrecognised header"],
        ),
        c(
            "casa-overflow",
            "t_s,x_um,y_um\n".to_string()
                + &track_rows(30, |i| {
                    format!(
                        "{},{},0",
                        i as f64 / 60.0,
                        if i % 2 == 0 { "1e308" } else { "-1e308" }
                    )
                }),
            &[],
            &["t.csv: track 1", "VCL is inf"],
        ),
        c(
            "casa-tiny-steps",
            "t_s,x_um,y_um\n".to_string()
                + &track_rows(30, |i| format!("{:e},{},0", i as f64 * 1e-310, i)),
            &[],
            &["t.csv: track 1", "CASA"],
        ),
        c(
            "casa-nan",
            "t_s,x_um,y_um\n0,0,0\n0.1,nan,0\n".into(),
            &[],
            &["t.csv, line 3", "x_um", "not finite"],
        ),
        c(
            "casa-resample",
            "t_s,x_um,y_um\n".to_string()
                + &track_rows(30, |i| format!("{},{},0", i as f64 * 4.0, i)),
            &["--resample-hz", "1e6"],
            &["--resample-hz", "would need", "frames"],
        ),
        c(
            "casa-smoothing",
            "t_s,x_um,y_um\n".to_string() + &walk,
            &["--smoothing", "100000"],
            &["--smoothing", "the limit is 1000"],
        ),
        c(
            "casa-frame-rate",
            "t_s,x_um,y_um\n".to_string() + &walk,
            &["--frame-rate", "0"],
            &["--frame-rate"],
        ),
        c(
            "casa-resample-absurd",
            "t_s,x_um,y_um\n".to_string() + &walk,
            &["--resample-hz", "1e12"],
            &["--resample-hz", "at most 1000000"],
        ),
        c(
            "casa-frame-rate-absurd",
            "t_s,x_um,y_um\n".to_string() + &walk,
            &["--frame-rate", "1e308"],
            &["--frame-rate", "at most 1000000"],
        ),
        c(
            "casa-mixed-pixel",
            trackmate(
                ",(micron),(pixel),(sec)",
                &track_rows(30, |i| format!("0,{i},{i},{}", i as f64 / 60.0)),
            ),
            &[],
            &["t.csv, line 4", "POSITION_Y is in pixel", "--pixel-size-um"],
        ),
        c(
            "casa-unknown-unit",
            trackmate(
                ",(furlong),(furlong),(sec)",
                &track_rows(30, |i| format!("0,{i},{i},{}", i as f64 / 60.0)),
            ),
            &[],
            &["t.csv, line 4", "unknown length unit `furlong`"],
        ),
        c(
            "casa-pixel-negative",
            trackmate(
                ",(pixel),(pixel),(sec)",
                &track_rows(30, |i| format!("0,{i},{i},{}", i as f64 / 60.0)),
            ),
            &["--pixel-size-um=-1"],
            &["--pixel-size-um -1"],
        ),
        c(
            "casa-pixel-for-microns",
            trackmate(
                ",(micron),(micron),(sec)",
                &track_rows(30, |i| format!("0,{i},{i},{}", i as f64 / 60.0)),
            ),
            &["--pixel-size-um", "0.5"],
            &["--pixel-size-um applies only"],
        ),
        c(
            "casa-track-id-escape",
            "track_id,t_s,x_um,y_um\n\x1b[1m,0,0,0\n\x1b[1m,0,1,0\n".into(),
            &[],
            &["t.csv, line 3", "\\u{1b}"],
        ),
    ]
}

/// A quick run config with `extra` appended (later tables may repeat none of these).
fn run_toml(extra: &str) -> Vec<u8> {
    format!(
        "[cell]\npreset = \"A\"\n[head]\nresistance = \"exact\"\n[output]\nfigures = false\n\
         gif = false\n{extra}"
    )
    .into_bytes()
}

/// A waveform CSV of `nodes` nodes over `snapshots` snapshots of a straight flagellum of
/// `len_um` starting at x = `x0_um` (body frame), bending slightly.
fn waveform(x0_um: f64, len_um: f64, snapshots: usize, nodes: usize) -> Vec<u8> {
    let mut t = String::from("t_s,s_um,x_um,y_um,z_um\n");
    for m in 0..snapshots {
        for i in 0..nodes {
            let s = len_um * i as f64 / (nodes - 1) as f64;
            let tm = 0.05 * m as f64 / snapshots as f64;
            let y = 0.3
                * (s / 10.0).powi(2)
                * (std::f64::consts::TAU * m as f64 / snapshots as f64).sin();
            t += &format!("{tm},{s},{},{y},0\n", x0_um - s);
        }
    }
    t.into_bytes()
}

fn bad_runs(normal: &str) -> Vec<Case> {
    let run = |name: &'static str, extra: &str, want: &[&'static str]| {
        case(name, &["run", "r.toml", "--out", "o", "--quiet"], want)
            .with("r.toml", run_toml(extra))
    };
    let raw = |name: &'static str, text: &[u8], want: &[&'static str]| {
        case(name, &["run", "r.toml", "--out", "o", "--quiet"], want).with("r.toml", text.to_vec())
    };
    let neck = -2.019_582;
    let csv_beat = "[beat]\nmodel = \"waveform_csv\"\npath = \"w.csv\"\nperiod_s = 0.05\n";
    vec![
        run("run-unknown-key", "[run]\ndurations = 1.0\n", &["r.toml, line 9", "run.durations"]),
        run("run-wrong-type", "[run]\nduration_s = \"long\"\n", &["line 9", "run.duration_s"]),
        run("run-negative-duration", "[run]\nduration_s = -1.0\n", &["line 9", "run.duration_s"]),
        run("run-huge-duration", "[run]\nduration_s = 1e12\n", &["line 9", "run.duration_s", "time steps", "limit"]),
        run("run-huge-steps", "[run]\nsteps_per_period = 1000000000\n", &["line 9", "run.steps_per_period", "limit"]),
        run("run-few-steps", "[run]\nsteps_per_period = 3\n", &["run.steps_per_period", "at least 4"]),
        run("run-stokeslet-steps", "[hydro]\nmethod = \"stokeslet\"\n[run]\nsteps_per_period = 5000\n", &["line 11", "run.steps_per_period", "limit"]),
        run("run-zero-quaternion", "[run]\ninitial_orientation = [0.0, 0.0, 0.0, 0.0]\n", &["line 9", "run.initial_orientation"]),
        run("run-huge-frequency", "[beat]\nmodel = \"planar_wave\"\nfrequency_hz = 1e12\n", &["r.toml, line 10", "beat.frequency_hz", "at most"]),
        run("run-huge-nodes", "[beat]\nmodel = \"planar_wave\"\nnodes = 1000000000\n", &["beat.nodes"]),
        run("run-huge-snapshots", "snapshot_rate_hz = 1e12\n", &["line 8", "output.snapshot_rate_hz", "limit"]),
        run("run-zero-snapshots", "snapshot_rate_hz = 0.0\n", &["line 8", "output.snapshot_rate_hz"]),
        run("run-huge-gif", "gif_frames = 1000000000\n", &["line 8", "output.gif_frames", "limit"]),
        run("run-huge-casa-rate", "[casa]\nframe_rate_hz = 1e12\n", &["line 9", "casa.frame_rate_hz"]),
        run("run-wall-rft", "[boundary]\nkind = \"wall\"\n", &["line 9", "boundary.kind", "method = \"stokeslet\""]),
        run("run-channel-no-depth", "[hydro]\nmethod = \"stokeslet\"\n[boundary]\nkind = \"channel\"\n", &["line 11", "boundary.kind", "depth_um"]),
        run("run-wall-start-inside", "[hydro]\nmethod = \"stokeslet\"\n[boundary]\nkind = \"wall\"\n[run]\ninitial_position_um = [0.0, 0.0, 0.5]\n", &["line 13", "run.initial_position_um", "inside or through a wall"]),
        run("run-boundary-unknown-key", "[boundary]\nkind = \"wall\"\nz_um = 1.0\n", &["line 10", "boundary.z_um"]),
        run("run-depth-on-wall", "[hydro]\nmethod = \"stokeslet\"\n[boundary]\nkind = \"wall\"\ndepth_um = 10.0\n", &["line 12", "boundary.depth_um", "channel"]),
        run("run-boundary-kind", "[boundary]\nkind = \"floor\"\n", &["line 9", "boundary.kind", "floor"]),
        run("run-few-force-points", "[hydro]\nmethod = \"stokeslet\"\nforce_points = 10\n", &["line 10", "hydro.force_points", "at least 42"]),
        case("run-unknown-preset", &["run", "r.toml", "--out", "o"], &["r.toml, line 2", "cell.preset", "unknown preset `Z`"])
            .with("r.toml", b"[cell]\npreset = \"Z\"\n".to_vec()),
        case("run-missing-cell-file", &["run", "r.toml", "--out", "o"], &["r.toml, line 2", "cell.file"])
            .with("r.toml", b"[cell]\nfile = \"nope.toml\"\n".to_vec()),
        case("run-bad-cell-file", &["run", "r.toml", "--out", "o"], &["c.toml, line", "head.length_um", "r.toml, line 2, key `cell.file`"])
            .with("r.toml", b"[cell]\nfile = \"c.toml\"\n".to_vec())
            .with("c.toml", normal.replacen("length_um = 4.2", "length_um = -4.2", 1).into_bytes()),
        case("run-bad-inline-cell", &["run", "r.toml", "--out", "o"], &["cell.axoneme.dynein_nodes"])
            .with("r.toml", normal
                .replace("[head]", "[cell.head]").replace("[midpiece]", "[cell.midpiece]")
                .replace("[principal_piece]", "[cell.principal_piece]")
                .replace("[terminal_piece]", "[cell.terminal_piece]")
                .replace("[axoneme]", "[cell.axoneme]").replace("[density]", "[cell.density]")
                .replace("name = ", "[cell]\nname = ")
                .replace("dynein_nodes = 100", "dynein_nodes = 100000000")
                .into_bytes()),
        case("run-scale-too-big", &["run", "r.toml", "--out", "o"], &["r.toml, line 3", "cell.head_scale"])
            .with("r.toml", b"[cell]\npreset = \"A\"\nhead_scale = 100.0\n".to_vec()),
        case("run-scale-zero", &["run", "r.toml", "--out", "o"], &["r.toml, line 3", "cell.tail_scale"])
            .with("r.toml", b"[cell]\npreset = \"A\"\ntail_scale = 0\n".to_vec()),
        case("run-scale-inline", &["run", "r.toml", "--out", "o"], &["cell.head_scale", "inline"])
            .with("r.toml", b"[cell]\nname = \"x\"\nhead_scale = 1.2\n".to_vec()),
        raw("run-radius-without-sphere", b"[head]\nradius_um = 1.5\n", &["r.toml, line 2", "head.radius_um"]),
        raw("run-huge-sphere", b"[head]\nresistance = \"sphere\"\nradius_um = 1e9\n", &["line 3", "head.radius_um"]),
        raw("run-needle-head", b"[head]\nresistance = \"exact\"\nsemi_axes_um = [1e3, 1e-3, 1.0]\n", &["line 3", "head.semi_axes_um", "aspect"]),
        raw("run-stokeslet-no-head", b"[head]\nresistance = \"none\"\n[hydro]\nmethod = \"stokeslet\"\n", &["line 2", "head.resistance"]),
        raw("run-viscosity-and-temperature", b"[fluid]\nviscosity_pa_s = 1e-3\ntemperature_c = 37.0\n", &["line 3", "fluid.temperature_c"]),
        raw("run-huge-viscosity", b"[fluid]\nviscosity_pa_s = 1e30\n", &["line 2", "fluid.viscosity_pa_s"]),
        raw("run-boiling", b"[fluid]\ntemperature_c = 200.0\n", &["line 2", "fluid.temperature_c"]),
        raw("run-cn-without-custom", b"[hydro]\ncn_pa_s = 2e-3\n", &["line 2", "hydro.cn_pa_s"]),
        raw("run-custom-without-cn", b"[hydro]\nrft = \"custom\"\n", &["line 2", "hydro.rft", "cn_pa_s"]),
        raw("run-negative-wavelength", b"[hydro]\nwavelength_um = -5.0\n", &["line 2", "hydro.wavelength_um"]),
        run("run-missing-waveform", csv_beat, &["line 10", "beat.path", "w.csv"]),
        run("run-waveform-off-neck", csv_beat, &["line 10", "beat.path", "neck"])
            .with("w.csv", waveform(0.0, 55.0, 8, 21)),
        run("run-waveform-too-long", csv_beat, &["line 10", "beat.path", "tail"])
            .with("w.csv", waveform(neck, 165.0, 8, 61)),
        run("run-waveform-binary", csv_beat, &["w.csv"])
            .with("w.csv", b"\x00\x1b[2J\xff\xfe garbage\x07\n".to_vec()),
        run("run-waveform-one-row", csv_beat, &["w.csv"])
            .with("w.csv", b"t_s,s_um,x_um,y_um,z_um\n0,0,-2.02,0,0\n".to_vec()),
        raw("run-not-utf8", b"[run]\nduration_s = 1.0 \xff\xfe\n", &["r.toml", "UTF-8"]),
        case("run-config-is-dir", &["run", "cfgdir", "--out", "o"], &["cfgdir"]).with("cfgdir/x", b"".to_vec()),
        case("run-config-dev-zero", &["run", "/dev/zero", "--out", "o"], &["/dev/zero"]),
        case("run-out-foreign-dir", &["run", "r.toml", "--out", "mine", "--quiet"], &["--out", "mine"])
            .with("r.toml", run_toml("[run]\nduration_s = 0.1\n"))
            .with("mine/thesis.tex", b"my thesis".to_vec()),
        case("run-out-over-study", &["run", "r.toml", "--out", "st", "--quiet"], &["--out", "st"])
            .with("r.toml", run_toml("[run]\nduration_s = 0.1\n"))
            .with("st/.spermsim-output", b"{\"command\": \"study\", \"spermsim_version\": \"0.1.0\", \"files\": [\"report.md\"]}\n".to_vec())
            .with("st/report.md", b"the study".to_vec()),
        case("run-out-is-file", &["run", "r.toml", "--out", "notes.txt", "--quiet"], &["notes.txt"])
            .with("r.toml", run_toml("[run]\nduration_s = 0.1\n"))
            .with("notes.txt", b"my notes".to_vec()),
        case("run-ok", &["run", "r.toml", "--out", "o", "--quiet"], &[])
            .with("r.toml", run_toml("[run]\nduration_s = 0.1\n"))
            .ok(&["o", "o/.spermsim-output", "o/summary.json", "o/trajectory.csv", "o/snapshots.csv", "o/viewer.html"]),
    ]
}

/// Bad study options: every count is refused before any work, and `--out` is checked first.
fn bad_studies() -> Vec<Case> {
    let study = |name, extra: &[&str], contains: &[&'static str]| {
        let mut args = vec!["study", "--quiet", "--out", "st"];
        args.extend_from_slice(extra);
        case(name, &args, contains)
    };
    vec![
        study("study-huge-population", &["--population", "100000"], &["--population", "at most"]),
        study("study-population-memory", &["--population", "10000", "--predict-minutes", "1440"], &["GB of memory", "limit"]),
        study("study-huge-duration", &["--duration-s", "1e12"], &["--duration-s", "at most"]),
        study("study-huge-prediction", &["--predict-minutes", "1e9"], &["--predict-minutes", "at most"]),
        study("study-unknown-cell", &["--cells", "A,Z"], &["--cells", "`Z`"]),
        study("study-many-seeds", &["--seeds", "100000"], &["--seeds"]),
        study("study-negative-target", &["--target-um", "-5"], &["--target-um", "positive"]),
        study("study-boiling", &["--temperature-c", "300"], &["--temperature-c"]),
        study("study-nan-viscosity", &["--viscosity-mpa-s", "nan"], &["--viscosity-mpa-s"]),
        study("study-huge-direct-steps", &["--direct-steps", "1000000"], &["--direct-steps", "at most"]),
        study("study-negative-horizon", &["--direct-horizon-s", "-1"], &["--direct-horizon-s"]),
        study("study-beat-file-missing", &["--beat", "elastohydrodynamic", "--beat-file", "nope.toml"], &["nope.toml"]),
        study("study-beat-file-bad-key", &["--beat", "elastohydrodynamic", "--beat-file", "b.toml"], &["b.toml, line 3", "bogus"])
            .with("b.toml", b"[beat]\nmodel = \"elastohydrodynamic\"\nbogus = 1\n".to_vec()),
        study("study-wall-depth", &["--boundary", "wall", "--depth-um", "20"], &["--depth-um", "channel"]),
        study("study-wall-low", &["--boundary", "wall", "--start-height-um", "0.3"], &["start_height_um", "through a wall"]),
        study("study-wall-negative-height", &["--boundary", "wall", "--start-height-um", "-4"], &["--start-height-um", "positive"]),
        study("study-wall-far", &["--boundary", "wall", "--start-height-um", "5000"], &["--start-height-um", "at most"]),
        study("study-wall-window", &["--boundary", "wall", "--wall-window-s", "100"], &["--wall-window-s", "at most"]),
        study("study-channel-outside", &["--boundary", "channel", "--depth-um", "20", "--start-height-um", "25"], &["--start-height-um", "inside"]),
        study("study-channel-thin", &["--boundary", "channel", "--depth-um", "2"], &["--depth-um"]),
        study("study-channel-high", &["--boundary", "channel", "--depth-um", "20", "--start-height-um", "19.7"], &["start_height_um", "through a wall"]),
        // A foreign `--out` is refused before the study runs (the table's time limit holds).
        study("study-out-foreign-dir", &[], &["--out", "st"]).with("st/thesis.tex", b"my thesis".to_vec()),
        study("study-out-over-run", &[], &["--out", "st"])
            .with("st/.spermsim-output", b"{\"command\": \"run\", \"spermsim_version\": \"0.1.0\", \"files\": [\"summary.json\"]}\n".to_vec())
            .with("st/summary.json", b"{}".to_vec()),
    ]
}

/// More than 80 bad inputs of presets, cell, mesh, resistance, beat, casa, run and study.
#[test]
fn bad_inputs_through_the_binary() {
    let normal = normal_cell_toml();
    let mut cases = vec![
        case("presets-flag", &["presets", "--bogus"], &["--bogus"]),
        case("no-command", &[], &[]),
        // The free-space pipeline's options do not apply near a surface, and the near-wall
        // options need `--boundary`.
        case(
            "study-wall-population",
            &["study", "--boundary", "wall", "--population", "5"],
            &["--population"],
        ),
        case(
            "study-wall-hydro",
            &["study", "--boundary", "wall", "--hydro", "rft"],
            &["--hydro"],
        ),
        case(
            "study-height-without-boundary",
            &["study", "--start-height-um", "5"],
            &["--boundary"],
        ),
        case(
            "study-unknown-boundary",
            &["study", "--boundary", "moat"],
            &["moat"],
        ),
    ];
    // clap's own usage errors are several lines: only their status and the first line count.
    let clap_cases = cases.len();
    cases.extend(bad_cells(&normal));
    cases.extend(bad_meshes(&normal));
    cases.extend(bad_resistances());
    cases.extend(bad_beats(&normal));
    cases.extend(bad_casas());
    cases.extend(bad_runs(&normal));
    cases.extend(bad_studies());
    assert!(cases.len() >= 80, "{} cases", cases.len());
    eprintln!("{} bad inputs through the binary", cases.len());
    let root = scratch("table");
    let mut failures = Vec::new();
    for (i, c) in cases.iter().enumerate() {
        if i < clap_cases {
            let out = bin().args(&c.args).output().unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            // A usage error, or the help for a missing subcommand: status 2, no panic.
            if out.status.code() != Some(2) || err.contains("panicked") || err.is_empty() {
                failures.push(format!("{}: status {:?}: {err}", c.name, out.status.code()));
            }
            continue;
        }
        if let Err(e) = run_case(c, &root) {
            failures.push(e);
        }
    }
    // Path traversal in a cell name never writes outside the working directory.
    assert!(
        !root.join("escape.stl").exists() && !root.parent().unwrap().join("escape.stl").exists()
    );
    let _ = std::fs::remove_dir_all(&root);
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

/// Mixed but known TrackMate units are converted: Y in nm gives the same measures as Y in µm.
#[test]
fn trackmate_mixed_known_units_are_converted() {
    let d = scratch("units");
    let rows = |scale: f64| {
        track_rows(40, |i| {
            let t = i as f64 / 50.0;
            format!(
                "0,{},{},{t}",
                60.0 * t,
                scale * 2.0 * (2.0 * std::f64::consts::PI * 8.0 * t).sin()
            )
        })
    };
    std::fs::write(
        d.join("um.csv"),
        trackmate(",(micron),(micron),(sec)", &rows(1.0)),
    )
    .unwrap();
    std::fs::write(
        d.join("nm.csv"),
        trackmate(",(micron),(nm),(sec)", &rows(1000.0)),
    )
    .unwrap();
    let json = |f: &str| -> serde_json::Value {
        let out = bin()
            .args(["casa", f, "--json"])
            .current_dir(&d)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let (a, b) = (json("um.csv"), json("nm.csv"));
    for key in ["vcl_um_s", "vsl_um_s", "alh_max_um"] {
        let (x, y) = (a[0][key].as_f64().unwrap(), b[0][key].as_f64().unwrap());
        assert!((x / y - 1.0).abs() < 1e-12, "{key}: {x} vs {y}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// A closed stdout ends every printing command quietly: status 141, nothing on stderr.
#[test]
fn closed_pipes_exit_quietly() {
    let d = scratch("pipes");
    std::fs::write(
        d.join("t.csv"),
        "t_s,x_um,y_um\n".to_string()
            + &track_rows(400, |i| format!("{},{},0", i as f64 / 60.0, i)),
    )
    .unwrap();
    for args in [
        vec!["presets"],
        vec!["presets", "--json"],
        vec!["cell", "show", "--preset", "A"],
        vec!["resistance", "--sphere", "1", "--method", "exact", "--json"],
        vec!["casa", "t.csv", "--json"],
        vec!["casa", "t.csv"],
        vec!["run", "--example-config"],
    ] {
        let mut child = bin()
            .args(&args)
            .current_dir(&d)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take()); // the reader goes away at once
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            matches!(out.status.code(), Some(0) | Some(141)) && err.is_empty(),
            "{args:?}: status {:?}, stderr {err}",
            out.status.code()
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// Wait until `pred` holds (at most `secs`).
fn wait_for(secs: f64, mut pred: impl FnMut() -> bool) -> bool {
    let t0 = Instant::now();
    while t0.elapsed().as_secs_f64() < secs {
        if pred() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    false
}

fn signal(pid: u32, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &pid.to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
}

/// SIGINT or SIGTERM during a rerun of `spermsim beat` removes the staging directory and the
/// previous output survives; a stale staging directory of a dead process is swept.
#[test]
fn interrupted_beat_keeps_the_previous_output() {
    let d = scratch("interrupt-beat");
    let first = bin()
        .args(["beat", "--preset", "A", "--snapshots", "16", "--out", "o"])
        .current_dir(&d)
        .output()
        .unwrap();
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let before = std::fs::read(d.join("o/beat.json")).unwrap();
    // The elastohydrodynamic beat integrates the rod to its limit cycle (seconds) after the
    // staging directory exists: the signal lands in the middle of the work.
    std::fs::write(
        d.join("ehd.toml"),
        "[beat]\nmodel = \"elastohydrodynamic\"\n",
    )
    .unwrap();
    for sig in ["-INT", "-TERM"] {
        let child = bin()
            .args(["beat", "--preset", "A", "--beat", "ehd.toml", "--out", "o"])
            .current_dir(&d)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let staging = d.join(format!(".o.spermsim-staging-{}", child.id()));
        assert!(
            wait_for(20.0, || staging.exists()),
            "no staging directory appeared"
        );
        signal(child.id(), sig);
        let out = child.wait_with_output().unwrap();
        assert!(
            !out.status.success(),
            "{sig}: the run finished before the signal"
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{err}");
        let left: Vec<String> = listing(&d)
            .into_iter()
            .filter(|e| e.starts_with('.'))
            .collect();
        assert!(left.is_empty(), "{sig}: left behind {left:?}");
        // Ended by the signal itself (as a shell sees it), not by an error exit.
        #[cfg(unix)]
        {
            use std::os::unix::process::ExitStatusExt;
            let want = if sig == "-INT" { 2 } else { 15 };
            assert!(
                out.status.signal() == Some(want) || out.status.code() == Some(128 + want),
                "{sig}: {:?}",
                out.status
            );
        }
        assert_eq!(
            std::fs::read(d.join("o/beat.json")).unwrap(),
            before,
            "{sig}"
        );
    }
    // A staging directory of a process that no longer runs is removed by the next run.
    let stale = d.join(".o.spermsim-staging-4000000000");
    std::fs::create_dir(&stale).unwrap();
    std::fs::write(stale.join("waveform.csv"), "x").unwrap();
    let again = bin()
        .args(["beat", "--preset", "A", "--snapshots", "16", "--out", "o"])
        .current_dir(&d)
        .output()
        .unwrap();
    assert!(again.status.success());
    assert!(!stale.exists());
    let _ = std::fs::remove_dir_all(&d);
}

/// SIGTERM while `spermsim mesh` writes leaves no partial file and the previous mesh intact.
#[test]
fn interrupted_mesh_keeps_the_previous_file() {
    let d = scratch("interrupt-mesh");
    let first = bin()
        .args([
            "mesh",
            "--preset",
            "A",
            "--resolution",
            "4",
            "--out",
            "a.obj",
            "--format",
            "obj",
        ])
        .current_dir(&d)
        .output()
        .unwrap();
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let before = std::fs::read(d.join("a.obj")).unwrap();
    let child = bin()
        .args([
            "mesh",
            "--preset",
            "A",
            "--resolution",
            "128",
            "--axoneme",
            "--out",
            "a.obj",
            "--format",
            "obj",
        ])
        .current_dir(&d)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let partial = d.join(format!(".a.obj.spermsim-partial-{}", child.id()));
    let writing = wait_for(60.0, || partial.exists());
    signal(child.id(), "-TERM");
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    if writing {
        assert!(!out.status.success(), "the mesh finished before the signal");
    }
    let left: Vec<String> = listing(&d)
        .into_iter()
        .filter(|e| e.starts_with('.'))
        .collect();
    assert!(left.is_empty(), "left behind {left:?}");
    assert_eq!(std::fs::read(d.join("a.obj")).unwrap(), before);
    let _ = std::fs::remove_dir_all(&d);
}

/// SIGINT or SIGTERM during a rerun of `spermsim run` (a nonlocal run: seconds of dense solves
/// after the staging directory exists) removes the staging directory, and the previous output
/// survives byte for byte.
#[test]
fn interrupted_run_keeps_the_previous_output() {
    let d = scratch("interrupt-run");
    std::fs::write(d.join("quick.toml"), run_toml("[run]\nduration_s = 0.1\n")).unwrap();
    std::fs::write(
        d.join("slow.toml"),
        run_toml(
            "[hydro]\nmethod = \"stokeslet\"\n[run]\nduration_s = 0.1\nsteps_per_period = 400\n",
        ),
    )
    .unwrap();
    let first = bin()
        .args(["run", "quick.toml", "--out", "o", "--quiet"])
        .current_dir(&d)
        .output()
        .unwrap();
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let before = std::fs::read(d.join("o/summary.json")).unwrap();
    for sig in ["-INT", "-TERM"] {
        let child = bin()
            .args(["run", "slow.toml", "--out", "o", "--quiet"])
            .current_dir(&d)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let staging = d.join(format!(".o.spermsim-staging-{}", child.id()));
        assert!(
            wait_for(20.0, || staging.exists()),
            "no staging directory appeared"
        );
        std::thread::sleep(Duration::from_millis(300));
        signal(child.id(), sig);
        let out = child.wait_with_output().unwrap();
        assert!(
            !out.status.success(),
            "{sig}: the run finished before the signal"
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{err}");
        let left: Vec<String> = listing(&d)
            .into_iter()
            .filter(|e| e.starts_with('.'))
            .collect();
        assert!(left.is_empty(), "{sig}: left behind {left:?}");
        assert_eq!(
            std::fs::read(d.join("o/summary.json")).unwrap(),
            before,
            "{sig}"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}
