//! Golden results of the study: the Table 1 analog of a shortened study of the 15 presets
//! (4 s swims, a one-minute prediction, 40 cells per population) and the elastohydrodynamic
//! load-response table of two cells, compared with the values recorded in
//! `tests/data/golden_study.json` bitwise (every number equal, every class and rank the same).
//! A change that changes no arithmetic keeps them; one that does must say so and re-record
//! with `SPERMSIM_GOLDEN=write cargo test --release -p spermsim --test golden`.

use serde_json::Value;
use spermsim::study::{run_study, DirectScope, StudyConfig};
use std::path::{Path, PathBuf};

fn golden_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/golden_study.json")
}

fn study() -> Value {
    let mut c = StudyConfig::default();
    c.run.duration_s = 4.0;
    c.prediction_s = 60.0;
    c.direct = DirectScope::None;
    c.population = 40;
    let table1 = run_study(&c, &|_| {}).unwrap().table1;

    let mut l = StudyConfig::default();
    l.cells.retain(|(id, _)| id == "A" || id == "O");
    l.run.duration_s = 1.0;
    l.prediction_s = 10.0;
    l.direct = DirectScope::None;
    l.population = 0;
    l.load_response = Some(vec![1.0, 3.0]);
    let load = run_study(&l, &|_| {}).unwrap().load_response.unwrap();
    serde_json::json!({ "table1": table1, "load_response": load })
}

fn diff(path: &str, want: &Value, got: &Value, out: &mut Vec<String>) {
    match (want, got) {
        (Value::Object(a), Value::Object(b)) if a.len() == b.len() => {
            for (k, v) in a {
                diff(
                    &format!("{path}.{k}"),
                    v,
                    b.get(k).unwrap_or(&Value::Null),
                    out,
                );
            }
        }
        (Value::Array(a), Value::Array(b)) if a.len() == b.len() => {
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                diff(&format!("{path}[{i}]"), x, y, out);
            }
        }
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            if x.to_bits() != y.to_bits() {
                out.push(format!("{path}: recorded {x:e}, now {y:e}"));
            }
        }
        (a, b) if a == b => {}
        (a, b) => out.push(format!("{path}: recorded {a}, now {b}")),
    }
}

#[test]
fn table1_and_load_response_match_the_recorded_golden_results() {
    let got = study();
    if std::env::var("SPERMSIM_GOLDEN").as_deref() == Ok("write") {
        std::fs::write(
            golden_path(),
            serde_json::to_string_pretty(&got).unwrap() + "\n",
        )
        .unwrap();
        return;
    }
    let want: Value =
        serde_json::from_str(&std::fs::read_to_string(golden_path()).unwrap()).unwrap();
    let mut bad = Vec::new();
    diff("study", &want, &got, &mut bad);
    assert!(bad.is_empty(), "changed:\n{}", bad.join("\n"));
}
