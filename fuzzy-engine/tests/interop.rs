//! The field's formats, proven against the reference engines' outputs in
//! `testdata/fuzzylite` (see its README for the semantics that decide agreement).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use fuzzy_engine::formats::{self, Format, Import};
use fuzzy_engine::{from_system, Engine, EvalError, Semantics};

fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../testdata/fuzzylite")
}

fn import(path: &Path) -> Import {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let imported = formats::import_str(&text, Format::of(path).expect("known format"), path)
        .unwrap_or_else(|e| panic!("{e}"));
    // terms/ holds pyfuzzylite 8's outputs, which read a bare `Centroid` at 1000 samples
    // (the importer reads it as fuzzylite 6 does, 100); engines/ states its resolutions.
    if path
        .parent()
        .and_then(Path::file_name)
        .is_some_and(|d| d == "terms")
    {
        imported.with_semantics(Semantics::Fuzzylite, Some(1000))
    } else {
        imported
    }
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
    // terms/discrete.fll writes its Discrete points to 3 decimals, but its reference outputs
    // were computed from the unrounded points: the file cannot reproduce them to 1e-6 (see
    // `discrete_reference_is_off_by_the_files_rounding`).
    let bad: Vec<_> = table
        .iter()
        .filter(|t| t.0 != "discrete" && t.2 > 1e-6)
        .collect();
    assert!(bad.is_empty(), "{bad:?}");
    let discrete = table
        .iter()
        .find(|t| t.0 == "discrete")
        .expect("discrete tested");
    assert!(discrete.2 < 1e-4, "{discrete:?}");
}

/// The discrete system computed from the file's own (rounded) points, independently of the
/// engine: a clipped piecewise-linear set summed at 1000 midpoints.
#[test]
fn discrete_reference_is_off_by_the_files_rounding() {
    let fll = data().join("terms/discrete.fll");
    let text = std::fs::read_to_string(&fll).expect("fll");
    let points = |name: &str| -> Vec<(f64, f64)> {
        let line = text
            .lines()
            .rfind(|l| l.contains(&format!("term: {name} Discrete")))
            .expect("output term");
        let v: Vec<f64> = line
            .split_whitespace()
            .skip(3)
            .map(|x| x.parse().expect("number"))
            .collect();
        v.chunks(2).map(|c| (c[0], c[1])).collect()
    };
    let interp = |p: &[(f64, f64)], x: f64| {
        if x <= p[0].0 {
            return p[0].1;
        }
        for w in p.windows(2) {
            if x <= w[1].0 {
                return w[0].1 + (w[1].1 - w[0].1) * (x - w[0].0) / (w[1].0 - w[0].0);
            }
        }
        p[p.len() - 1].1
    };
    let (right, left) = (points("right"), points("left"));
    let e = engine(import(&fll));
    let (_, rows) = reference(&fll.with_extension("fld"));
    let got = outputs(&e, &rows);
    let mut worst_vs_independent = 0.0f64;
    for (row, g) in rows.iter().zip(&got) {
        let x = row[0];
        // obstacle is left -> steer is right; obstacle is right -> steer is left (triangles).
        let a_left = if x <= 0.333 {
            x / 0.333
        } else {
            ((0.666 - x) / 0.333).max(0.0)
        };
        let a_right = if x <= 0.333 {
            0.0
        } else if x <= 0.666 {
            (x - 0.333) / 0.333
        } else {
            ((1.0 - x) / 0.334).max(0.0)
        };
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..1000 {
            let y = (f64::from(i) + 0.5) / 1000.0;
            let mu = a_left
                .min(interp(&right, y))
                .max(a_right.min(interp(&left, y)));
            num += y * mu;
            den += mu;
        }
        if den > 0.0 && g[0].is_finite() {
            worst_vs_independent = worst_vs_independent.max((num / den - g[0]).abs());
        }
    }
    assert!(worst_vs_independent < 1e-9, "{worst_vs_independent}");
}

/// The same systems from .fis and .fcl, evaluated with fuzzylite semantics at the .fll's
/// resolution, give the .fll's outputs to 1e-9, except where the format cannot carry a
/// construct: those cases are listed and each is checked to be what the format lacks.
#[test]
fn fis_and_fcl_imports_agree_with_fll() {
    let mut exceptions = Vec::new();
    for fll in systems()
        .into_iter()
        .filter(|p| p.parent().is_some_and(|d| d.ends_with("engines")))
    {
        let from_fll = import(&fll);
        let resolution = from_fll.system.outputs[0].defuzzifier.resolution();
        let reference_engine = engine(from_fll.clone());
        let (_, rows) = reference(&fll.with_extension("fld"));
        let want = outputs(&reference_engine, &rows);
        let name = fll
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        for ext in ["fis", "fcl"] {
            let path = fll.with_extension(ext);
            let text = std::fs::read_to_string(&path).expect("file");
            let imported =
                match formats::import_str(&text, Format::of(&path).expect("format"), &path) {
                    Ok(i) => i,
                    Err(e) => {
                        exceptions.push(format!("{name}.{ext}: not importable: {e}"));
                        continue;
                    }
                };
            // Per-output resolutions of the .fll (FIS and FCL carry none).
            let mut imported = imported.with_semantics(Semantics::Fuzzylite, resolution);
            for (o, r) in imported
                .system
                .outputs
                .iter_mut()
                .zip(&from_fll.system.outputs)
            {
                o.defuzzifier = r.defuzzifier;
            }
            let e = engine(imported);
            let got = outputs(&e, &rows);
            let mut worst = 0.0f64;
            let mut no_rule_rows = 0;
            for (w, g) in want.iter().zip(&got) {
                for (o, (a, b)) in w.iter().zip(g).enumerate() {
                    if a.is_nan() {
                        // FIS has no "no rule fired" value: MATLAB returns the middle of the range.
                        let u = e.outputs()[o].var.universe;
                        if ext == "fis" && (b - 0.5 * (u.min + u.max)).abs() < 1e-12 {
                            no_rule_rows += 1;
                        } else {
                            assert!(b.is_nan(), "{name}.{ext}: nan expected, got {b}");
                        }
                    } else {
                        worst = worst.max((a - b).abs());
                    }
                }
            }
            assert!(worst <= 1e-9, "{name}.{ext}: differs from .fll by {worst}");
            if no_rule_rows > 0 {
                exceptions.push(format!("{name}.{ext}: {no_rule_rows} outputs where no rule fires give the middle of the range (FIS has no default)"));
            }
        }
    }
    println!("{}", exceptions.join("\n"));
    // Exactly these: the chained system's rules on an output, and the no-rule rows in FIS.
    assert!(
        exceptions
            .iter()
            .any(|e| e.starts_with("SimpleDimmerChained.fis: not importable")
                && e.contains("no antecedent")),
        "{exceptions:#?}"
    );
    assert!(
        exceptions.iter().all(|e| e.contains(".fis")),
        "FCL carries everything: {exceptions:#?}"
    );
}

/// Import, export to FLL and FIS, import again: identical outputs.
#[test]
fn round_trips_through_fll_and_fis_keep_every_output() {
    for fll in systems() {
        let original = import(&fll);
        let resolution = original.system.outputs[0].defuzzifier.resolution();
        let (_, rows) = reference(&fll.with_extension("fld"));
        let want = outputs(&engine(original.clone()), &rows);
        let name = fll.display().to_string();
        let ron = formats::to_ron(&original.system).unwrap_or_else(|e| panic!("{name}: {e}"));
        let from_ron = fuzzy_engine::load_str(&ron, "again.ron")
            .unwrap_or_else(|e| panic!("{name}: {e}\n{ron}"));
        assert_eq!(
            outputs(&from_ron.engine, &rows)
                .iter()
                .flatten()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>(),
            want.iter()
                .flatten()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>(),
            "{name} via RON"
        );
        let again = formats::export(&original.system, Format::Fll)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let back = formats::import_str(&again, Format::Fll, Path::new("again.fll"))
            .unwrap_or_else(|e| panic!("{name}: {e}\n{again}"));
        assert_eq!(
            outputs(&engine(back), &rows)
                .iter()
                .flatten()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>(),
            want.iter()
                .flatten()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>(),
            "{name} via FLL"
        );
        match formats::export(&original.system, Format::Fis) {
            Ok(fis) => {
                let back = formats::import_str(&fis, Format::Fis, Path::new("again.fis"))
                    .unwrap_or_else(|e| panic!("{name}: {e}\n{fis}"));
                assert_eq!(
                    back.system.outputs[0].defuzzifier.resolution(),
                    resolution,
                    "{name}: the resolution survives FIS"
                );
                let mut back = back.with_semantics(Semantics::Fuzzylite, None);
                for (o, r) in back.system.outputs.iter_mut().zip(&original.system.outputs) {
                    o.defuzzifier = r.defuzzifier;
                    o.default = r.default;
                }
                let got = outputs(&engine(back), &rows);
                assert_eq!(
                    got.iter()
                        .flatten()
                        .map(|v| v.to_bits())
                        .collect::<Vec<_>>(),
                    want.iter()
                        .flatten()
                        .map(|v| v.to_bits())
                        .collect::<Vec<_>>(),
                    "{name} via FIS"
                );
            }
            Err(e) => assert!(name.contains("SimpleDimmerChained"), "{name}: {e}"),
        }
    }
}

#[test]
fn matlab_tipper_value() {
    let e = engine(import(&data().join("engines/tipper.fis")));
    assert_eq!(e.outputs()[0].semantics, Semantics::Matlab);
    let mut out = [0.0];
    e.evaluate(&[2.0, 1.0], &mut out, &mut e.scratch())
        .expect("evaluates");
    assert_eq!(format!("{:.4}", out[0]), "7.0169", "{}", out[0]);
}

/// On the systems whose terms are all piecewise linear, `exact` and `fuzzylite` at resolution
/// 1e5 agree to 1e-6.
#[test]
fn exact_agrees_with_fine_sampling_on_piecewise_linear_systems() {
    let mut checked = Vec::new();
    for fll in systems() {
        let base = import(&fll);
        let pl = base
            .system
            .inputs
            .iter()
            .flat_map(|v| &v.terms)
            .chain(base.system.outputs.iter().flat_map(|v| &v.terms))
            .all(|t| t.mf.is_piecewise_linear());
        if !pl {
            continue;
        }
        let (_, rows) = reference(&fll.with_extension("fld"));
        let exact = outputs(
            &engine(base.clone().with_semantics(Semantics::Exact, None)),
            &rows,
        );
        let fine = outputs(
            &engine(
                base.clone()
                    .with_semantics(Semantics::Fuzzylite, Some(100_000)),
            ),
            &rows,
        );
        let e = engine(base);
        let mut worst = 0.0f64;
        for (a, b) in exact.iter().zip(&fine) {
            for (o, (x, y)) in a.iter().zip(b).enumerate() {
                assert_eq!(x.is_nan(), y.is_nan(), "{}", fll.display());
                if x.is_finite() {
                    worst = worst.max((x - y).abs() / e.outputs()[o].var.universe.width());
                }
            }
        }
        assert!(worst <= 1e-6, "{}: {worst}", fll.display());
        checked.push(
            fll.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
        );
    }
    assert!(checked.len() >= 5, "{checked:?}");
}

#[test]
fn unsupported_constructs_are_refused_by_name_with_their_line() {
    // A formula outside the sandboxed language is refused when the system is checked.
    let function = "Engine: s\nInputVariable: x\n  range: 0 1\n  term: a Triangle 0 0.5 1\nOutputVariable: y\n  range: 0 1\n  defuzzifier: WeightedAverage\n  aggregation: none\n  term: k Function system(x)\nRuleBlock: r\n  rule: if x is a then y is k\n";
    let imported = formats::import_str(function, Format::Fll, Path::new("s.fll")).expect("imports");
    let e = from_system(imported.system, "", "s.fll").expect_err("unknown function");
    assert!(
        e.to_string()
            .contains("formula 'system(x)': unknown function 'system'"),
        "{e}"
    );
    let fis = "[System]\nName='s'\nType='tsk'\n";
    let e = formats::import_str(fis, Format::Fis, Path::new("s.fis")).expect_err("tsk");
    assert_eq!(
        e.to_string(),
        "s.fis:3:1: Type 'tsk' is not supported: only mamdani and sugeno systems"
    );
    let bad_rule = "Engine: s\nInputVariable: x\n  range: 0 1\n  term: a Triangle 0 0.5 1\nOutputVariable: y\n  range: 0 1\n  term: b Triangle 0 0.5 1\nRuleBlock: r\n  rule: if x is c then y is b\n";
    let e =
        formats::import_str(bad_rule, Format::Fll, Path::new("r.fll")).expect_err("unknown term");
    assert_eq!(
        e.to_string(),
        "r.fll:9:1: rule: unknown term 'c' of 'x' (terms: a)"
    );
    let activation = bad_rule.replace("  rule: if x is c then y is b\n", "  activation: Best 2\n");
    let e =
        formats::import_str(&activation, Format::Fll, Path::new("r.fll")).expect_err("activation");
    assert_eq!(e.to_string(), "r.fll:9:1: unknown activation method 'Best'");
}

#[test]
fn hedges_and_weights_are_read_and_evaluated() {
    let text = "Engine: h\nInputVariable: x\n  range: 0 1\n  term: lo Ramp 1 0\n  term: hi Ramp 0 1\nOutputVariable: y\n  range: 0 1\n  defuzzifier: WeightedAverage\n  default: nan\n  term: a Triangle -1 0 1\n  term: b Triangle 0 1 2\nRuleBlock: r\n  conjunction: Minimum\n  disjunction: Maximum\n  implication: Minimum\n  rule: if x is very hi then y is b with 0.5\n  rule: if x is not hi or x is somewhat lo then y is a\n  rule: if x is any and x is extremely hi then y is b\n  rule: if x is seldom lo then y is a with 0.25\n";
    let imp = formats::import_str(text, Format::Fll, Path::new("h.fll")).expect("imports");
    let e = engine(imp.clone());
    let ex = e.explain(&[0.8]).expect("explains");
    let acts: Vec<f64> = ex.rules.iter().map(|r| r.activation).collect();
    // hi = 0.8, lo = 0.2: very hi = 0.64 (x 0.5), max(0.2, sqrt 0.2), extremely 0.8 = 0.92,
    // seldom 0.2 = sqrt(0.1) (x 0.25).
    let expect = [
        0.32,
        0.2f64.sqrt(),
        1.0 - 2.0 * 0.2 * 0.2,
        0.1f64.sqrt() * 0.25,
    ];
    for (a, b) in acts.iter().zip(expect) {
        assert!((a - b).abs() < 1e-12, "{acts:?}");
    }
    let fll = formats::export(&imp.system, Format::Fll).expect("exports");
    assert!(
        fll.contains("rule: if x is very hi then y is b with 0.5"),
        "{fll}"
    );
    assert!(
        fll.contains("rule: if x is not hi or x is somewhat lo then y is a"),
        "{fll}"
    );
    let fis = formats::export(&imp.system, Format::Fis).expect_err("FIS has no hedges");
    assert!(fis.to_string().contains("has no FIS form"), "{fis}");
}
