//! The field's formats, proven against the reference engines' outputs in
//! `../shared/data/fuzzylite` (see its README for the semantics that decide agreement).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use fuzzy_engine::formats::{self, Format, Import};
use fuzzy_engine::{from_system, Engine, EvalError, Semantics};

fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/fuzzylite")
}

fn import(path: &Path) -> Import {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    formats::import_str(&text, Format::of(path).expect("known format"), path)
        .unwrap_or_else(|e| panic!("{e}"))
}

fn engine(import: Import) -> Arc<Engine> {
    from_system(import.system, "", "imported")
        .unwrap_or_else(|e| panic!("{e}"))
        .engine
}

/// The reference rows: inputs then outputs (`NaN` where the reference has `nan`).
fn reference(fld: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(fld).expect("fld");
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .expect("header")
        .split_whitespace()
        .map(str::to_string)
        .collect();
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            l.split_whitespace()
                .map(|v| {
                    if v == "nan" {
                        f64::NAN
                    } else {
                        v.parse().expect("number")
                    }
                })
                .collect()
        })
        .collect();
    (header, rows)
}

/// Outputs of `engine` for the input columns of `rows`; NaN where no rule fired.
fn outputs(engine: &Engine, rows: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let n_in = engine.inputs().len();
    let mut scratch = engine.scratch();
    let mut out = vec![0.0; engine.outputs().len()];
    rows.iter()
        .map(|row| {
            match engine.evaluate(&row[..n_in], &mut out, &mut scratch) {
                Ok(_) | Err(EvalError::NoRuleFired { .. }) => {}
                Err(e) => panic!("{e}"),
            }
            out.clone()
        })
        .collect()
}

/// Largest error relative to each output's range; `Err` on a NaN mismatch.
fn max_error(engine: &Engine, rows: &[Vec<f64>], got: &[Vec<f64>]) -> Result<f64, String> {
    let n_in = engine.inputs().len();
    let mut worst = 0.0f64;
    for (row, g) in rows.iter().zip(got) {
        for (o, out) in engine.outputs().iter().enumerate() {
            let (want, have) = (row[n_in + o], g[o]);
            if want.is_nan() != have.is_nan() {
                return Err(format!(
                    "{}: {want} vs {have} at {:?}",
                    out.var.name,
                    &row[..n_in]
                ));
            }
            if !want.is_nan() {
                worst = worst.max((want - have).abs() / out.var.universe.width());
            }
        }
    }
    Ok(worst)
}

fn systems() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = ["engines", "terms"]
        .iter()
        .flat_map(|d| {
            std::fs::read_dir(data().join(d))
                .expect("data folder")
                .map(|e| e.expect("entry").path())
        })
        .filter(|p| p.extension().is_some_and(|e| e == "fll"))
        .collect();
    v.sort();
    v
}

#[test]
fn fll_imports_agree_with_the_reference_outputs() {
    let mut table = Vec::new();
    for fll in systems() {
        let e = engine(import(&fll));
        let (_, rows) = reference(&fll.with_extension("fld"));
        let got = outputs(&e, &rows);
        let err = max_error(&e, &rows, &got).unwrap_or_else(|m| panic!("{}: {m}", fll.display()));
        table.push((
            fll.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            rows.len(),
            err,
        ));
    }
    println!(
        "{:<28} {:>10} {:>6} {:>12}",
        "system", "semantics", "rows", "max error"
    );
    for (name, rows, err) in &table {
        println!("{name:<28} {:>10} {rows:>6} {err:>12.3e}", "fuzzylite");
    }
    let bad: Vec<_> = table.iter().filter(|t| t.2 > 1e-6).collect();
    assert!(bad.is_empty(), "{bad:?}");
}

#[test]
#[ignore]
fn debug_worst_rows() {
    for name in ["terms/discrete.fll", "engines/tank.fll"] {
        let fll = data().join(name);
        let e = engine(import(&fll));
        let (_, rows) = reference(&fll.with_extension("fld"));
        let got = outputs(&e, &rows);
        let n_in = e.inputs().len();
        let mut errs: Vec<(f64, usize)> = rows
            .iter()
            .zip(&got)
            .enumerate()
            .map(|(i, (r, g))| ((r[n_in] - g[0]).abs(), i))
            .filter(|x| x.0.is_finite())
            .collect();
        errs.sort_by(|a, b| b.0.total_cmp(&a.0));
        for &(err, i) in errs.iter().take(5) {
            println!(
                "{name} row {i}: inputs {:?} want {} got {} err {err:e}",
                &rows[i][..n_in],
                rows[i][n_in],
                got[i][0]
            );
            let ex = e.explain(&rows[i][..n_in]).expect("explains");
            for r in ex.rules.iter().filter(|r| r.activation > 0.0) {
                println!("   {:e} {}", r.activation, r.text);
            }
        }
    }
}
