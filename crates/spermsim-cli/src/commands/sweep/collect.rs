//! `spermsim sweep collect DIR`: one tidy table of every point — `results.csv` and
//! `results.parquet` — and, for a grid over two numeric keys, the heat maps of progression
//! speed and chance to reach (`map.png`, `map.svg`).
//!
//! **Columns**, one row per point in index order: `point`, `id`, the swept keys (one column
//! each, named by the dotted key), `status` (`done`, `failed`, `pending`), `wall_s`, `error`,
//! `seed`, `host`, `slurm_job_id`, then every measure of the run flattened with dotted names:
//! `measures.*` (paper §5, docs/swimming.md), `casa.*` and `casa_3d.*` (docs/casa.md), `screw.*`
//! (arrays as `.0`, `.1`, `.2`), `period_s`, `step_s`, `duration_s`, `reach.*`
//! (docs/sweep.md) and `warnings` (joined by "; "). Numbers keep every bit: the CSV writes
//! shortest round-trip decimals (`NaN`, `inf` spelled out), the Parquet file IEEE doubles.
//! Collecting again from the same results writes the same bytes.

use super::layout::{read_manifest, statuses, Manifest, PointResult, Status};
use crate::plot::heatmap::{heat_maps, HeatPanel, MapMarker};
use anyhow::{anyhow, Context, Result};
use parquet::basic::{Compression, LogicalType, Repetition, Type as PhysicalType};
use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;
use serde_json::Value;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// One cell of the table.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// Missing.
    Null,
    /// A float.
    F(f64),
    /// An integer.
    I(i64),
    /// Text.
    S(String),
    /// A flag.
    B(bool),
}

/// The table: column names and cells, `columns[c][row]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Column names.
    pub names: Vec<String>,
    /// Cells by column.
    pub columns: Vec<Vec<Cell>>,
}

/// The type a column is written with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Int,
    Double,
    Bool,
    Text,
}

fn kind(cells: &[Cell]) -> Kind {
    let (mut i, mut f, mut b, mut s) = (false, false, false, false);
    for c in cells {
        match c {
            Cell::Null => {}
            Cell::I(_) => i = true,
            Cell::F(_) => f = true,
            Cell::B(_) => b = true,
            Cell::S(_) => s = true,
        }
    }
    match (i, f, b, s) {
        (_, _, _, true) => Kind::Text,
        (_, _, true, false) if i || f => Kind::Text,
        (_, _, true, false) => Kind::Bool,
        (true, false, false, false) => Kind::Int,
        (_, true, false, false) => Kind::Double,
        // Every cell missing: a text column of nulls.
        _ => Kind::Text,
    }
}

/// Shortest round-trip decimal of `x` (`NaN`, `inf`, `-inf` spelled out).
fn float_text(x: f64) -> String {
    format!("{x:?}")
}

fn cell_text(c: &Cell, k: Kind) -> String {
    match (c, k) {
        (Cell::Null, _) => String::new(),
        (Cell::F(x), _) => float_text(*x),
        (Cell::I(i), Kind::Double) => float_text(*i as f64),
        (Cell::I(i), _) => i.to_string(),
        (Cell::S(s), _) => s.clone(),
        (Cell::B(b), _) => b.to_string(),
    }
}

fn json_cell(v: &Value) -> Cell {
    match v {
        Value::Null => Cell::Null,
        Value::Bool(b) => Cell::B(*b),
        Value::Number(n) => match (n.as_i64(), n.as_f64()) {
            (Some(i), _) if !n.is_f64() => Cell::I(i),
            (_, Some(f)) => Cell::F(f),
            _ => Cell::S(n.to_string()),
        },
        Value::String(s) => Cell::S(s.clone()),
        other => Cell::S(other.to_string()),
    }
}

/// Flatten `v` into dotted (name, cell) pairs; arrays of strings are joined by "; ".
fn flatten(prefix: &str, v: &Value, out: &mut Vec<(String, Cell)>) {
    let name = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                flatten(&name(k), x, out);
            }
        }
        Value::Array(a) if a.iter().all(Value::is_string) => {
            let joined: Vec<&str> = a.iter().filter_map(Value::as_str).collect();
            out.push((prefix.to_string(), Cell::S(joined.join("; "))));
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                flatten(&name(&i.to_string()), x, out);
            }
        }
        _ => out.push((prefix.to_string(), json_cell(v))),
    }
}

fn row(m: &Manifest, index: usize, r: Option<&PointResult>) -> Vec<(String, Cell)> {
    let e = &m.points[index];
    let mut out: Vec<(String, Cell)> = vec![
        ("point".into(), Cell::I(index as i64)),
        ("id".into(), Cell::S(e.id.clone())),
    ];
    for (k, v) in m.axes.iter().zip(&e.values) {
        out.push((k.clone(), json_cell(v)));
    }
    let status = r.map_or("pending", |r| r.status.as_str());
    out.push(("status".into(), Cell::S(status.into())));
    out.push(("wall_s".into(), r.map_or(Cell::Null, |r| Cell::F(r.wall_s))));
    out.push((
        "error".into(),
        r.and_then(|r| r.error.clone()).map_or(Cell::Null, Cell::S),
    ));
    out.push(("seed".into(), Cell::I(e.seed as i64)));
    out.push((
        "host".into(),
        r.map_or(Cell::Null, |r| Cell::S(r.runner.host.clone())),
    ));
    out.push((
        "slurm_job_id".into(),
        r.and_then(|r| r.runner.slurm_job_id.clone())
            .map_or(Cell::Null, Cell::S),
    ));
    if let Some(o) = r.and_then(|r| r.outcome.as_ref()) {
        flatten("", o, &mut out);
    }
    out
}

/// Build the table from the manifest and the points' results (in manifest order).
pub fn table(m: &Manifest, results: &[Option<PointResult>]) -> Table {
    use rayon::prelude::*;
    let rows: Vec<Vec<(String, Cell)>> = results
        .par_iter()
        .enumerate()
        .map(|(i, r)| row(m, i, r.as_ref()))
        .collect();
    let mut index: HashMap<String, usize> = HashMap::new();
    let mut names: Vec<String> = Vec::new();
    for r in &rows {
        for (k, _) in r {
            if !index.contains_key(k) {
                index.insert(k.clone(), names.len());
                names.push(k.clone());
            }
        }
    }
    let n = rows.len();
    let mut columns: Vec<Vec<Cell>> = vec![vec![Cell::Null; n]; names.len()];
    for (i, r) in rows.into_iter().enumerate() {
        for (k, c) in r {
            columns[index[&k]][i] = c;
        }
    }
    Table { names, columns }
}

/// The table as CSV text.
pub fn csv_bytes(t: &Table) -> Result<Vec<u8>> {
    let kinds: Vec<Kind> = t.columns.iter().map(|c| kind(c)).collect();
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&t.names)?;
    let n = t.columns.first().map_or(0, Vec::len);
    let mut rec: Vec<String> = Vec::with_capacity(t.names.len());
    for i in 0..n {
        rec.clear();
        for (c, k) in t.columns.iter().zip(&kinds) {
            rec.push(cell_text(&c[i], *k));
        }
        w.write_record(&rec)?;
    }
    w.into_inner().map_err(|e| anyhow!("CSV: {e}"))
}

/// The table as a Parquet file (one row group, Snappy; every column optional: INT64, DOUBLE,
/// BOOLEAN or UTF-8 BYTE_ARRAY).
pub fn parquet_bytes(t: &Table) -> Result<Vec<u8>> {
    let kinds: Vec<Kind> = t.columns.iter().map(|c| kind(c)).collect();
    let fields = t
        .names
        .iter()
        .zip(&kinds)
        .map(|(name, k)| {
            let (phys, logical) = match k {
                Kind::Int => (PhysicalType::INT64, None),
                Kind::Double => (PhysicalType::DOUBLE, None),
                Kind::Bool => (PhysicalType::BOOLEAN, None),
                Kind::Text => (PhysicalType::BYTE_ARRAY, Some(LogicalType::String)),
            };
            Type::primitive_type_builder(name, phys)
                .with_repetition(Repetition::OPTIONAL)
                .with_logical_type(logical)
                .build()
                .map(Arc::new)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let schema = Arc::new(
        Type::group_type_builder("spermsim_sweep")
            .with_fields(fields)
            .build()?,
    );
    let props = Arc::new(
        WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .build(),
    );
    let mut buf: Vec<u8> = Vec::new();
    {
        let mut w = SerializedFileWriter::new(&mut buf, schema, props)?;
        let mut rg = w.next_row_group()?;
        let mut c = 0usize;
        while let Some(mut col) = rg.next_column()? {
            let cells = &t.columns[c];
            let def: Vec<i16> = cells
                .iter()
                .map(|x| i16::from(!matches!(x, Cell::Null)))
                .collect();
            match kinds[c] {
                Kind::Int => {
                    let v: Vec<i64> = cells
                        .iter()
                        .filter_map(|x| match x {
                            Cell::I(i) => Some(*i),
                            _ => None,
                        })
                        .collect();
                    col.typed::<Int64Type>().write_batch(&v, Some(&def), None)?;
                }
                Kind::Double => {
                    let v: Vec<f64> = cells
                        .iter()
                        .filter_map(|x| match x {
                            Cell::F(f) => Some(*f),
                            Cell::I(i) => Some(*i as f64),
                            _ => None,
                        })
                        .collect();
                    col.typed::<DoubleType>()
                        .write_batch(&v, Some(&def), None)?;
                }
                Kind::Bool => {
                    let v: Vec<bool> = cells
                        .iter()
                        .filter_map(|x| match x {
                            Cell::B(b) => Some(*b),
                            _ => None,
                        })
                        .collect();
                    col.typed::<BoolType>().write_batch(&v, Some(&def), None)?;
                }
                Kind::Text => {
                    let v: Vec<ByteArray> = cells
                        .iter()
                        .filter(|x| !matches!(x, Cell::Null))
                        .map(|x| ByteArray::from(cell_text(x, Kind::Text).into_bytes()))
                        .collect();
                    col.typed::<ByteArrayType>()
                        .write_batch(&v, Some(&def), None)?;
                }
            }
            col.close()?;
            c += 1;
        }
        rg.close()?;
        w.close()?;
    }
    Ok(buf)
}

/// What `collect` wrote.
#[derive(Debug, Clone)]
pub struct Collected {
    /// Done / failed / pending.
    pub counts: super::layout::Counts,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// Collect the sweep in `dir`: tables, and the heat maps for a two-axis grid.
pub fn collect(dir: &Path) -> Result<Collected> {
    let m = read_manifest(dir)?;
    let results = statuses(dir, &m)?;
    let counts = super::layout::count(&results);
    let t = table(&m, &results);
    let csv_path = dir.join("results.csv");
    super::layout::write_durable(&csv_path, &csv_bytes(&t)?)?;
    let pq_path = dir.join("results.parquet");
    super::layout::write_durable(&pq_path, &parquet_bytes(&t)?)?;
    let mut files = vec![csv_path, pq_path];
    files.extend(map_figure(dir, &m, &results)?);
    Ok(Collected { counts, files })
}

/// Volume-equivalent head scale and tail scale of every preset relative to the normal cell
/// A: (L·W·T / L_A·W_A·T_A)^(1/3) and tail length / tail length of A.
pub fn preset_scales() -> Vec<(char, f64, f64)> {
    let all = spermsim::morphology::presets();
    let a = &all[0].cell;
    let box_of =
        |c: &spermsim::CellParams| c.head.length_um * c.head.width_um * c.head.thickness_um;
    all.iter()
        .map(|p| {
            (
                p.id,
                (box_of(&p.cell) / box_of(a)).cbrt(),
                p.cell.tail_length_m() / a.tail_length_m(),
            )
        })
        .collect()
}

/// Labels for presets at the same place: `A, G–K`.
fn join_ids(ids: &[char]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < ids.len() {
        let mut j = i;
        while j + 1 < ids.len() && ids[j + 1] as u32 == ids[j] as u32 + 1 {
            j += 1;
        }
        parts.push(match j - i {
            0 => ids[i].to_string(),
            1 => format!("{}, {}", ids[i], ids[j]),
            _ => format!("{}\u{2013}{}", ids[i], ids[j]),
        });
        i = j + 1;
    }
    parts.join(", ")
}

/// The 15 presets as markers in (head scale, tail scale), grouped where they coincide (to
/// 1e-9); filled for the presets that are scalings of A, open for the other head shapes.
pub fn preset_markers(head_first: bool) -> Vec<MapMarker> {
    let mut groups: Vec<(f64, f64, Vec<char>)> = Vec::new();
    for (id, h, t) in preset_scales() {
        match groups
            .iter_mut()
            .find(|g| (g.0 - h).abs() < 1e-9 && (g.1 - t).abs() < 1e-9)
        {
            Some(g) => g.2.push(id),
            None => groups.push((h, t, vec![id])),
        }
    }
    groups
        .into_iter()
        .map(|(h, t, ids)| {
            let shape = ids.iter().all(|c| ('F'..='K').contains(c));
            let (x, y) = if head_first { (h, t) } else { (t, h) };
            MapMarker {
                x,
                y,
                label: join_ids(&ids),
                filled: !shape,
            }
        })
        .collect()
}

fn as_f64(v: &Value) -> Option<f64> {
    v.as_f64()
}

fn outcome_number(r: &PointResult, path: &[&str]) -> Option<f64> {
    let mut v = r.outcome.as_ref()?;
    for p in path {
        v = v.get(*p)?;
    }
    v.as_f64()
}

/// The heat maps of a two-axis grid over numeric keys (`map.png`, `map.svg`); nothing for
/// other sweeps.
fn map_figure(dir: &Path, m: &Manifest, results: &[Option<PointResult>]) -> Result<Vec<PathBuf>> {
    let Some(shape) = &m.grid_shape else {
        return Ok(Vec::new());
    };
    if shape.len() != 2 || shape[0] < 2 || shape[1] < 2 {
        return Ok(Vec::new());
    }
    let (n0, n1) = (shape[0], shape[1]);
    // Axis values: the first axis varies slowest.
    let xs: Option<Vec<f64>> = (0..n0)
        .map(|i| as_f64(&m.points[i * n1].values[0]))
        .collect();
    let ys: Option<Vec<f64>> = (0..n1).map(|j| as_f64(&m.points[j].values[1])).collect();
    let (Some(xs), Some(ys)) = (xs, ys) else {
        return Ok(Vec::new());
    };
    // values[iy · nx + ix] with x the first axis.
    let pick = |path: &[&str], scale: f64| -> Vec<Option<f64>> {
        let mut v = vec![None; n0 * n1];
        for ix in 0..n0 {
            for iy in 0..n1 {
                let r = results[ix * n1 + iy]
                    .as_ref()
                    .filter(|r| r.status == Status::Done);
                v[iy * n0 + ix] = r.and_then(|r| outcome_number(r, path)).map(|x| x * scale);
            }
        }
        v
    };
    let reach = &m.reach;
    let panels = [
        HeatPanel {
            title: "progression speed along the screw axis".into(),
            unit: "µm/s".into(),
            values: pick(&["screw", "progression_speed_m_s"], 1e6),
            range: None,
            uncertain: Vec::new(),
        },
        HeatPanel {
            title: format!(
                "chance to reach {} µm in {}{}",
                crate::plot::heatmap::short_number(reach.distance_um),
                duration_text(reach.window_s),
                if reach.cells > 0 {
                    format!(" ({} cells)", reach.cells)
                } else {
                    " (deterministic)".to_string()
                }
            ),
            unit: "fraction".into(),
            values: pick(&["reach", "fraction"], 1.0),
            range: Some((0.0, 1.0)),
            // Hatched where the 95 % Wilson interval of the fraction (reach.fraction_ci95_*)
            // is wider than 0.2, i.e. spans about two of the colour bar's five classes.
            uncertain: pick(&["reach", "fraction_ci95_low"], 1.0)
                .iter()
                .zip(pick(&["reach", "fraction_ci95_high"], 1.0))
                .map(|(lo, hi)| matches!((lo, hi), (Some(a), Some(b)) if b - a > UNCERTAIN_WIDTH))
                .collect(),
        },
    ];
    let morpho = |a: &str, b: &str| m.axes[0] == a && m.axes[1] == b;
    let (markers, note) = if morpho("cell.head_scale", "cell.tail_scale")
        || morpho("cell.tail_scale", "cell.head_scale")
    {
        (
            preset_markers(m.axes[0] == "cell.head_scale"),
            Some(
                "● presets scaled from A (head: every linear dimension; tail: its length)   \
                 ○ other head shapes, at the cube root of their L·W·T relative to A",
            ),
        )
    } else {
        (Vec::new(), None)
    };
    let failed = results
        .iter()
        .any(|r| r.as_ref().is_none_or(|r| r.status != Status::Done));
    let (x_label, y_label) = (axis_title(&m.axes[0]), axis_title(&m.axes[1]));
    let title = format!(
        "Fig. {}: {} against {}{}",
        crate::plot::captions::number("map"),
        y_label.split(" (").next().unwrap_or(&y_label),
        x_label.split(" (").next().unwrap_or(&x_label),
        if failed { " (grey: no result)" } else { "" }
    );
    let hatched = panels.iter().any(|p| p.uncertain.iter().any(|u| *u));
    // The widest 95 % interval of the fraction, stated under the maps.
    let widest = pick(&["reach", "fraction_ci95_low"], 1.0)
        .iter()
        .zip(pick(&["reach", "fraction_ci95_high"], 1.0))
        .filter_map(|(lo, hi)| Some(hi? - (*lo)?))
        .fold(None, |m: Option<f64>, w| Some(m.map_or(w, |m| m.max(w))));
    let mut extra = Vec::new();
    if let Some(w) = widest.filter(|_| reach.cells > 0) {
        extra.push(format!("(b): 95 % intervals at most ±{:.2}", 0.5 * w));
    }
    if hatched {
        extra.push(format!("hatched: interval wider than {UNCERTAIN_WIDTH}"));
    }
    let note: Option<String> = match (note, extra.is_empty()) {
        (n, true) => n.map(str::to_string),
        (Some(n), false) => Some(format!("{n}\n{}", extra.join("; "))),
        (None, false) => Some(extra.join("; ")),
    };
    let stem = dir.join("map");
    heat_maps(
        &stem,
        &title,
        &x_label,
        &y_label,
        &xs,
        &ys,
        &panels,
        &markers,
        note.as_deref(),
    )
    .map_err(|e| anyhow!("map figure: {e}"))
    .with_context(|| format!("in {}", dir.display()))
}

/// Hatch a fraction cell of the map whose 95 % Wilson interval is wider than this.
const UNCERTAIN_WIDTH: f64 = 0.2;

/// A readable axis title for a swept config key, with its unit and a note that the grid's
/// values are categories (equally spaced cells): `cell.head_scale` → "head scale (× base
/// cell, categorical)", `fluid.viscosity_pa_s` → "viscosity (Pa·s, categorical)".
pub fn axis_title(key: &str) -> String {
    let last = key.rsplit('.').next().unwrap_or(key);
    let named = match key {
        "cell.head_scale" => Some(("head scale", "× base cell")),
        "cell.tail_scale" => Some(("tail length scale", "× base cell")),
        _ => None,
    };
    let (name, unit) = match named {
        Some((n, u)) => (n.to_string(), u.to_string()),
        None => {
            const UNITS: [(&str, &str); 10] = [
                ("_mpa_s", "mPa·s"),
                ("_pa_s", "Pa·s"),
                ("_um_s", "µm/s"),
                ("_m_s", "m/s"),
                ("_um", "µm"),
                ("_hz", "Hz"),
                ("_deg", "°"),
                ("_c", "°C"),
                ("_s", "s"),
                ("_scale", "× reference"),
            ];
            match UNITS.iter().find(|(suffix, _)| last.ends_with(suffix)) {
                Some((suffix, unit)) => (
                    last[..last.len() - suffix.len()].replace('_', " "),
                    unit.to_string(),
                ),
                None => (last.replace('_', " "), "value".to_string()),
            }
        }
    };
    format!("{name} ({unit}, categorical)")
}

fn duration_text(s: f64) -> String {
    if s >= 60.0 && (s / 60.0).fract() == 0.0 {
        format!("{} min", s / 60.0)
    } else {
        format!("{} s", crate::plot::heatmap::short_number(s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_titles_name_quantity_and_unit() {
        assert_eq!(
            axis_title("cell.head_scale"),
            "head scale (× base cell, categorical)"
        );
        assert_eq!(
            axis_title("fluid.viscosity_pa_s"),
            "viscosity (Pa·s, categorical)"
        );
        assert_eq!(
            axis_title("fluid.viscosity_mpa_s"),
            "viscosity (mPa·s, categorical)"
        );
        assert_eq!(
            axis_title("beat.frequency_hz"),
            "frequency (Hz, categorical)"
        );
        assert_eq!(axis_title("run.duration_s"), "duration (s, categorical)");
        assert_eq!(
            axis_title("run.steps_per_period"),
            "steps per period (value, categorical)"
        );
    }

    #[test]
    fn column_kinds() {
        assert_eq!(kind(&[Cell::I(1), Cell::Null]), Kind::Int);
        assert_eq!(kind(&[Cell::I(1), Cell::F(0.5)]), Kind::Double);
        assert_eq!(kind(&[Cell::B(true)]), Kind::Bool);
        assert_eq!(kind(&[Cell::F(1.0), Cell::S("x".into())]), Kind::Text);
        assert_eq!(kind(&[Cell::Null]), Kind::Text);
    }

    #[test]
    fn floats_round_trip_through_text() {
        for x in [0.1 + 0.2, 2.334e-14, 1e300, -0.0, 31.249_999_999_999_996] {
            let s = float_text(x);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
        }
        assert_eq!(float_text(f64::NAN), "NaN");
    }

    #[test]
    fn flattening_names_nested_values() {
        let v = serde_json::json!({"a": {"b": 1.5, "c": [1.0, 2.0]}, "w": ["x", "y"], "n": null});
        let mut out = Vec::new();
        flatten("", &v, &mut out);
        let names: Vec<&str> = out.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(names, ["a.b", "a.c.0", "a.c.1", "w", "n"]);
        assert_eq!(out[3].1, Cell::S("x; y".into()));
        assert_eq!(out[4].1, Cell::Null);
    }

    #[test]
    fn presets_group_where_they_coincide() {
        let m = preset_markers(true);
        let labels: Vec<&str> = m.iter().map(|k| k.label.as_str()).collect();
        // A and the same-size shapes G–K at (1, 1); F (round, wider) apart; B–E and L–O on
        // the axes.
        assert!(labels.contains(&"A, G\u{2013}K"), "{labels:?}");
        assert!(labels.contains(&"F"));
        assert_eq!(m.len(), 10);
        let b = m.iter().find(|k| k.label == "B").unwrap();
        assert!((b.x - 1.5).abs() < 1e-12 && (b.y - 1.0).abs() < 1e-12);
        let o = m.iter().find(|k| k.label == "O").unwrap();
        assert!((o.x - 1.0).abs() < 1e-12 && (o.y - 0.5).abs() < 1e-12);
        assert_eq!(join_ids(&['A', 'B']), "A, B");
    }
}
