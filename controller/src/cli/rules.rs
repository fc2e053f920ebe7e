//! `vpt rules check | eval | surface | diff`: working on rulesets as a vehicle engineer does.

use std::collections::BTreeMap;
use std::io::{BufRead, Write};
use std::path::Path;
use std::process::ExitCode;

use crate::record::json_num;
use fuzzy_engine::formats::{self, Format, Import};
use fuzzy_engine::surface::fmt_num;
use fuzzy_engine::{
    load_path as load_file, Analysis, Engine, EvalError, Evaluator, Loaded, RuleItem, Surface,
};

use super::{ExportFormat, SemanticsArg};

use super::RulesCommand;
use crate::{Error, Result};

/// Runs one `vpt rules` command.
///
/// # Errors
/// A ruleset that does not load, bad input data, or a failed write.
pub fn run(cmd: RulesCommand, input: &mut dyn BufRead, out: &mut dyn Write) -> Result<ExitCode> {
    match cmd {
        RulesCommand::Check { file, strict, grid } => check(&file, strict, grid, out),
        RulesCommand::Eval {
            file,
            input: point,
            explain,
        } => {
            let loaded = load_file(&file)?;
            match point {
                Some(p) => eval_point(&loaded, &p, explain, out),
                None => eval_csv(&loaded, input, out),
            }
        }
        RulesCommand::Surface {
            file,
            n,
            x,
            y,
            output,
            decimals,
            png,
            format,
        } => {
            let loaded = load_file(&file)?;
            let surface = surface_of(
                &loaded.engine,
                x.as_deref(),
                y.as_deref(),
                output.as_deref(),
                n,
            )?;
            write_surface(&surface, format, decimals, out)?;
            if let Some(png) = png {
                let axes = crate::plot::SurfaceAxes::of(&loaded.engine, &surface);
                crate::plot::surface_png(&surface, &axes, &png)?;
                let mf = memberships_path(&png);
                crate::plot::memberships_png(&loaded.engine, &mf)?;
                writeln!(out, "wrote {} and {}", png.display(), mf.display())
                    .map_err(Error::stdio)?;
            }
            Ok(ExitCode::SUCCESS)
        }
        RulesCommand::Diff {
            a,
            b,
            n,
            tolerance,
            format,
            png,
        } => diff(&a, &b, n, tolerance, format, png.as_deref(), out),
        RulesCommand::Import {
            file,
            output,
            semantics,
        } => {
            let mut import = read_import(&file)?;
            if let Some(s) = semantics {
                import = import.with_semantics(s.into(), None);
            }
            // Validate before writing: an imported system must load as a ruleset.
            import.clone().load(&file)?;
            let ron = formats::to_ron(&import.system)
                .map_err(|e| Error::Usage(format!("cannot write RON: {e}")))?;
            let header: String = import.notes.iter().map(|n| format!("// {n}\n")).collect();
            let text = format!(
                "// Imported by vpt from {}.\n{header}{ron}\n",
                file.display()
            );
            write_output(output.as_deref(), &file, &text, out)?;
            for n in &import.notes {
                // Not `eprintln!`: a closed stderr would panic after the output was written.
                let _ = writeln!(std::io::stderr(), "note: {n}");
            }
            Ok(ExitCode::SUCCESS)
        }
        RulesCommand::Export { file, to, output } => {
            let loaded = load_file(&file)?;
            let format = match to {
                ExportFormat::Fll => Format::Fll,
                ExportFormat::Fis => Format::Fis,
            };
            let text =
                formats::export(&loaded.system, format).map_err(|e| Error::Usage(e.to_string()))?;
            write_output(output.as_deref(), &file, &text, out)?;
            Ok(ExitCode::SUCCESS)
        }
        RulesCommand::Verify {
            file,
            against,
            semantics,
            resolution,
        } => verify(&file, &against, semantics, resolution, out),
    }
}

/// A foreign-format file read as an import (a RON file read as itself).
fn read_import(file: &Path) -> Result<Import> {
    let format = Format::of(file).ok_or_else(|| {
        Error::Usage(format!(
            "{}: unknown format; expected .ron, .fll, .fis or .fcl",
            file.display()
        ))
    })?;
    let text = ron_span::input::read_text(file).map_err(|source| Error::Io {
        path: file.to_path_buf(),
        source,
    })?;
    Ok(formats::import_str(&text, format, file)?)
}

/// `text` to `path` (never onto `input`, the ruleset converted: `-o` naming it would replace
/// it with the other format), or to `out`.
fn write_output(path: Option<&Path>, input: &Path, text: &str, out: &mut dyn Write) -> Result<()> {
    match path {
        Some(p) => crate::outputs::refuse_inputs(p, "-o", &[(input, "the ruleset read")])
            .map_err(Error::Usage)
            .and_then(|()| {
                crate::outputs::write_replacing(p, text).map_err(|source| Error::Io {
                    path: p.to_path_buf(),
                    source,
                })
            }),
        None => write_all(out, text),
    }
}

/// Rows, worst error (relative to each output's range) and where, against a `.fld` dataset.
fn verify(
    file: &Path,
    against: &Path,
    semantics: Option<SemanticsArg>,
    resolution: Option<usize>,
    out: &mut dyn Write,
) -> Result<ExitCode> {
    let mut import = read_import(file)?;
    if semantics.is_some() || resolution.is_some() {
        let s = semantics.map(Into::into).unwrap_or(
            import
                .system
                .outputs
                .first()
                .map(|o| o.semantics)
                .unwrap_or_default(),
        );
        import = import.with_semantics(s, resolution);
    }
    let sem = import
        .system
        .outputs
        .first()
        .map(|o| o.semantics)
        .unwrap_or_default();
    let engine = import.load(file)?.engine;
    let text = ron_span::input::read_text(against).map_err(|source| Error::Io {
        path: against.to_path_buf(),
        source,
    })?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let header: Vec<&str> = lines
        .next()
        .map(|(_, l)| l.split_whitespace().collect())
        .unwrap_or_default();
    let (n_in, n_out) = (engine.inputs().len(), engine.outputs().len());
    let expected: Vec<&str> = engine
        .inputs()
        .iter()
        .map(|v| v.name.as_str())
        .chain(engine.outputs().iter().map(|o| o.var.name.as_str()))
        .collect();
    if header != expected {
        return Err(Error::Usage(format!(
            "{}: header {header:?} does not match the system's variables {expected:?}",
            against.display()
        )));
    }
    let mut scratch = engine.scratch();
    let mut values = vec![0.0; n_out];
    let (mut rows, mut worst, mut nan_mismatch) = (0usize, 0.0f64, 0usize);
    let mut worst_at = String::new();
    for (k, line) in lines {
        let row: Vec<f64> = line
            .split_whitespace()
            .map(|v| {
                if v == "nan" {
                    Ok(f64::NAN)
                } else {
                    v.parse::<f64>()
                }
            })
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| {
                Error::Usage(format!(
                    "{}:{}: not a row of numbers",
                    against.display(),
                    k + 1
                ))
            })?;
        if row.len() != n_in + n_out {
            return Err(Error::Usage(format!(
                "{}:{}: {} values, expected {}",
                against.display(),
                k + 1,
                row.len(),
                n_in + n_out
            )));
        }
        match engine.evaluate(&row[..n_in], &mut values, &mut scratch) {
            Ok(_) | Err(EvalError::NoRuleFired { .. }) => {}
            Err(e) => return Err(e.into()),
        }
        rows += 1;
        for (o, v) in values.iter().enumerate() {
            let want = row[n_in + o];
            if want.is_nan() != v.is_nan() {
                nan_mismatch += 1;
            } else if !want.is_nan() {
                let e = (want - v).abs() / engine.outputs()[o].var.universe.width();
                if e > worst {
                    worst = e;
                    worst_at = format!(
                        "line {}: {} = {v} against {want}",
                        k + 1,
                        engine.outputs()[o].var.name
                    );
                }
            }
        }
    }
    write_all(
        out,
        &format!(
            "{:<28} {:>10} {:>6} {:>12} {:>6}\n",
            "system", "semantics", "rows", "max error", "nan"
        ),
    )?;
    let name = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    write_all(
        out,
        &format!(
            "{name:<28} {:>10} {rows:>6} {worst:>12.3e} {nan_mismatch:>6}\n",
            format!("{sem:?}").to_lowercase()
        ),
    )?;
    if !worst_at.is_empty() {
        write_all(out, &format!("worst: {worst_at}\n"))?;
    }
    Ok(if nan_mismatch > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// `OUT.png` -> `OUT.memberships.png`.
#[must_use]
pub fn memberships_path(png: &Path) -> std::path::PathBuf {
    let stem = png
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "surface".into());
    png.with_file_name(format!("{stem}.memberships.png"))
}

fn write_all(out: &mut dyn Write, text: &str) -> Result<()> {
    out.write_all(text.as_bytes()).map_err(Error::stdio)
}

/// The summary `vpt rules check` prints for a valid ruleset.
#[must_use]
pub fn summary(loaded: &Loaded) -> String {
    let e = &loaded.engine;
    let ops = e.operators();
    let mut s = format!("{} ({})", e.name(), loaded.file.display());
    if !e.description().is_empty() {
        s.push_str(&format!(": {}", e.description()));
    }
    s.push('\n');
    s.push_str(&format!(
        "operators: and {:?}, or {:?}, implication {:?}, aggregation {:?}\n",
        ops.and, ops.or, ops.implication, ops.aggregation
    ));
    let unit = |u: &str| {
        if u.is_empty() {
            String::new()
        } else {
            format!(" [{u}]")
        }
    };
    s.push_str("inputs:\n");
    for v in e.inputs() {
        let terms: Vec<&str> = v.terms.iter().map(|t| t.name.as_str()).collect();
        s.push_str(&format!(
            "  {}{} in [{}, {}]: {} terms {}\n",
            v.name,
            unit(&v.unit),
            v.universe.min,
            v.universe.max,
            terms.len(),
            terms.join(" ")
        ));
    }
    s.push_str("outputs:\n");
    for o in e.outputs() {
        let v = &o.var;
        let terms: Vec<&str> = v.terms.iter().map(|t| t.name.as_str()).collect();
        let res = o
            .defuzzifier
            .resolution()
            .map(|r| format!("({r})"))
            .unwrap_or_default();
        s.push_str(&format!(
            "  {}{} in [{}, {}], {}{res}: {} terms {}\n",
            v.name,
            unit(&v.unit),
            v.universe.min,
            v.universe.max,
            o.defuzzifier.kind(),
            terms.len(),
            terms.join(" ")
        ));
    }
    let tables: Vec<String> = loaded
        .system
        .rules
        .iter()
        .filter_map(|r| match r {
            RuleItem::Table(t) => Some(format!(
                "{}x{} table {} x {} -> {}",
                t.cells.len(),
                t.header.len(),
                t.rows,
                t.columns,
                t.output
            )),
            RuleItem::Rule(_) => None,
        })
        .collect();
    let list = loaded
        .system
        .rules
        .iter()
        .filter(|r| matches!(r, RuleItem::Rule(_)))
        .count();
    s.push_str(&format!("rules: {} compiled", e.rule_count()));
    if !tables.is_empty() {
        s.push_str(&format!(" from {}", tables.join(", ")));
    }
    if list > 0 {
        s.push_str(&format!(
            "{}{list} list rules",
            if tables.is_empty() { " from " } else { " and " }
        ));
    }
    s.push('\n');
    for w in &loaded.warnings {
        s.push_str(&format!("{w}\n"));
    }
    s
}

fn check(file: &Path, strict: bool, grid: usize, out: &mut dyn Write) -> Result<ExitCode> {
    let loaded = load_file(file)?;
    write_all(out, &summary(&loaded))?;
    let options = fuzzy_engine::analysis::Options {
        grid: grid.max(3),
        ..Default::default()
    };
    let analysis = Analysis::of(&loaded, options)?;
    write_all(out, &analysis.to_string())?;
    // A RON ruleset's violations are located at the rule, cell or term they concern; other
    // formats are named by file.
    let ron_text = (Format::of(file) == Some(Format::Ron))
        .then(|| ron_span::input::read_text(file).ok())
        .flatten();
    let violations: Vec<String> = analysis
        .located_violations(Some(&loaded.system))
        .into_iter()
        .map(|(path, text)| match &ron_text {
            Some(src) if !path.is_empty() => {
                let at = fuzzy_engine::span::SourceMap::new(src).locate(&path);
                format!("{}:{}:{}: {text}", file.display(), at.line, at.column)
            }
            _ => format!("{}: {text}", file.display()),
        })
        .collect();
    if violations.is_empty() {
        write_all(out, "ok\n")?;
        return Ok(ExitCode::SUCCESS);
    }
    write_all(
        out,
        &format!(
            "{} violation{}:\n",
            violations.len(),
            if violations.len() == 1 { "" } else { "s" }
        ),
    )?;
    for v in &violations {
        write_all(out, &format!("  {v}\n"))?;
    }
    Ok(if strict {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// Parses `NAME=VALUE,...` into values in the engine's input order.
fn parse_point(engine: &Engine, text: &str) -> Result<Vec<f64>> {
    let mut values = vec![None; engine.inputs().len()];
    for pair in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (name, value) = pair
            .split_once('=')
            .ok_or_else(|| Error::Usage(format!("--input: '{pair}' is not NAME=VALUE")))?;
        let i = engine.input_index(name.trim()).ok_or_else(|| {
            Error::Usage(format!(
                "--input: unknown input '{}' (inputs: {})",
                name.trim(),
                input_names(engine)
            ))
        })?;
        let v: f64 = value.trim().parse().map_err(|_| {
            Error::Usage(format!(
                "--input: '{}' is not a number for {name}",
                value.trim()
            ))
        })?;
        values[i] = Some(v);
    }
    values
        .iter()
        .enumerate()
        .map(|(i, v)| {
            v.ok_or_else(|| {
                Error::Usage(format!(
                    "--input: no value for input '{}'",
                    engine.inputs()[i].name
                ))
            })
        })
        .collect()
}

fn input_names(engine: &Engine) -> String {
    engine
        .inputs()
        .iter()
        .map(|v| v.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

fn eval_point(loaded: &Loaded, text: &str, explain: bool, out: &mut dyn Write) -> Result<ExitCode> {
    let engine = &loaded.engine;
    let point = parse_point(engine, text)?;
    if explain {
        let ex = engine.explain(&point)?;
        write_all(out, &ex.to_string())?;
        return Ok(ExitCode::SUCCESS);
    }
    let mut ev = Evaluator::new(loaded.engine.clone());
    let values = ev.evaluate(&point)?.to_vec();
    for (o, v) in engine.outputs().iter().zip(values) {
        write_all(out, &format!("{}={v}\n", o.var.name))?;
    }
    let status = ev.status();
    for (i, var) in engine.inputs().iter().enumerate() {
        if status.was_clamped(i) {
            write_all(
                out,
                &format!(
                    "note: {} clamped to [{}, {}]\n",
                    var.name, var.universe.min, var.universe.max
                ),
            )?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// CSV in (header: input names in any order), CSV out (inputs, outputs, status). Rows that
/// cannot be evaluated keep their place with the reason in `status`; the exit code is then 1.
fn eval_csv(loaded: &Loaded, input: &mut dyn BufRead, out: &mut dyn Write) -> Result<ExitCode> {
    let engine = &loaded.engine;
    let mut lines = input.lines();
    let header = loop {
        match lines.next() {
            None => {
                return Err(Error::Usage(format!(
                    "no CSV header on stdin (expected the input names: {})",
                    input_names(engine)
                )))
            }
            Some(line) => {
                let line = line.map_err(Error::stdio)?;
                if !line.trim().is_empty() {
                    break line;
                }
            }
        }
    };
    let mut columns = Vec::new();
    for name in header.split(',').map(str::trim) {
        let i = engine.input_index(name).ok_or_else(|| {
            Error::Usage(format!(
                "CSV header: unknown column '{name}' (inputs: {})",
                input_names(engine)
            ))
        })?;
        if columns.contains(&i) {
            return Err(Error::Usage(format!(
                "CSV header: column '{name}' appears twice"
            )));
        }
        columns.push(i);
    }
    if columns.len() != engine.inputs().len() {
        let missing: Vec<&str> = engine
            .inputs()
            .iter()
            .enumerate()
            .filter(|(i, _)| !columns.contains(i))
            .map(|(_, v)| v.name.as_str())
            .collect();
        return Err(Error::Usage(format!(
            "CSV header: missing input columns: {}",
            missing.join(", ")
        )));
    }
    let mut head: Vec<&str> = engine.inputs().iter().map(|v| v.name.as_str()).collect();
    head.extend(engine.outputs().iter().map(|o| o.var.name.as_str()));
    head.push("status");
    write_all(out, &format!("{}\n", head.join(",")))?;
    let mut ev = Evaluator::new(engine.clone());
    let mut failed = 0usize;
    let mut point = vec![0.0; engine.inputs().len()];
    for (k, line) in lines.enumerate() {
        let line = line.map_err(Error::stdio)?;
        if line.trim().is_empty() {
            continue;
        }
        let line_no = k + 2;
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let parsed: std::result::Result<(), String> = if fields.len() == columns.len() {
            fields.iter().zip(&columns).try_for_each(|(f, &i)| {
                point[i] = f
                    .parse()
                    .map_err(|_| format!("line {line_no}: '{f}' is not a number"))?;
                Ok(())
            })
        } else {
            Err(format!(
                "line {line_no}: {} fields, expected {}",
                fields.len(),
                columns.len()
            ))
        };
        let row_inputs: Vec<String> = if parsed.is_ok() {
            point.iter().map(f64::to_string).collect()
        } else {
            (0..columns.len())
                .map(|i| fields.get(i).map_or_else(String::new, |f| (*f).to_string()))
                .collect()
        };
        let (values, status) = match parsed {
            Err(msg) => (None, msg),
            Ok(()) => match ev.evaluate(&point) {
                Ok(v) => {
                    let v = v.to_vec();
                    let st = ev.status();
                    let clamped: Vec<&str> = engine
                        .inputs()
                        .iter()
                        .enumerate()
                        .filter(|(i, _)| st.was_clamped(*i))
                        .map(|(_, v)| v.name.as_str())
                        .collect();
                    (
                        Some(v),
                        if clamped.is_empty() {
                            "ok".to_string()
                        } else {
                            format!("clamped {}", clamped.join(" "))
                        },
                    )
                }
                Err(e) => (None, e.to_string()),
            },
        };
        let mut row = row_inputs;
        match values {
            Some(v) => row.extend(v.iter().map(|x| x.to_string())),
            None => {
                failed += 1;
                row.extend(std::iter::repeat_n(String::new(), engine.outputs().len()));
            }
        }
        row.push(status.replace(',', ";"));
        write_all(out, &format!("{}\n", row.join(",")))?;
    }
    Ok(if failed > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// Most grid points a side `vpt rules surface` and `vpt rules diff` compute.
pub const MAX_SURFACE_N: usize = 2001;

/// The surface of `output` over inputs `x` and `y`, by name (defaults: first output, first
/// two inputs).
///
/// # Errors
/// An unknown name, or `n` outside [2, [`MAX_SURFACE_N`]].
pub fn surface_of(
    engine: &Engine,
    x: Option<&str>,
    y: Option<&str>,
    output: Option<&str>,
    n: usize,
) -> Result<Surface> {
    let find_input = |name: &str| {
        engine.input_index(name).ok_or_else(|| {
            Error::Usage(format!(
                "unknown input '{name}' (inputs: {})",
                input_names(engine)
            ))
        })
    };
    let xi = match x {
        Some(name) => find_input(name)?,
        None => 0,
    };
    let yi = match y {
        Some(name) => Some(find_input(name)?),
        None => (0..engine.inputs().len()).find(|&i| i != xi),
    };
    if yi == Some(xi) {
        return Err(Error::Usage("--x and --y must be different inputs".into()));
    }
    let oi = match output {
        Some(name) => engine
            .output_index(name)
            .ok_or_else(|| Error::Usage(format!("unknown output '{name}'")))?,
        None => 0,
    };
    // 2001 x 2001 points (4 million evaluations, seconds) is finer than any table or picture
    // shows; 10^6 a side asked for 10^12 and ran for ever.
    if !(2..=MAX_SURFACE_N).contains(&n) {
        return Err(Error::Usage(format!(
            "--n must lie in [2, {MAX_SURFACE_N}] grid points a side, got {n}"
        )));
    }
    Ok(Surface::compute(engine, xi, yi, oi, n, n)?)
}

/// A rule's meaning, for comparing rule bases written differently: a plain conjunction of
/// `input is term` clauses is its clauses sorted by input name, then its consequents and
/// weight (so `EOA is NB and EOD is PS` is `EOD is PS and EOA is NB`); any other rule is its
/// words.
fn rule_meaning(e: &Engine, r: usize) -> Option<String> {
    let shape = e.rule_shape(r)?;
    let Some(clauses) = &shape.clauses else {
        return Some(shape.text);
    };
    let mut ifs: Vec<String> = clauses
        .iter()
        .map(|&(i, t)| format!("{} is {}", e.inputs()[i].name, e.inputs()[i].terms[t].name))
        .collect();
    ifs.sort();
    let mut thens: Vec<String> = shape
        .consequents
        .iter()
        .map(|&(o, t)| {
            let v = &e.outputs()[o].var;
            format!("{} is {}", v.name, v.terms[t].name)
        })
        .collect();
    thens.sort();
    Some(format!(
        "if {} then {} with {}",
        ifs.join(" and "),
        thens.join(" and "),
        shape.weight
    ))
}

/// Every rule of `e` by its meaning: its words and where it stands.
fn rule_meanings(e: &Engine) -> BTreeMap<String, (String, String)> {
    (0..e.rule_count())
        .filter_map(|r| {
            let shape = e.rule_shape(r)?;
            Some((rule_meaning(e, r)?, (shape.text, shape.origin.to_string())))
        })
        .collect()
}

/// A surface as CSV, one grid point a row: `x_name,y_name,output` (a one-input system has no
/// y column); an empty cell where no rule fired.
fn surface_csv(s: &Surface) -> String {
    let mut text = match &s.y_name {
        Some(y) => format!("{},{y},{}\n", s.x_name, s.output_name),
        None => format!("{},{}\n", s.x_name, s.output_name),
    };
    for (r, y) in s.ys.iter().enumerate() {
        for (c, x) in s.xs.iter().enumerate() {
            let v = s.values[r][c];
            let v = if v.is_finite() {
                v.to_string()
            } else {
                String::new()
            };
            match s.y_name {
                Some(_) => text.push_str(&format!("{x},{y},{v}\n")),
                None => text.push_str(&format!("{x},{v}\n")),
            }
        }
    }
    text
}

/// A surface as JSON: `{output, x: {name, values}, y: {name, values} | null, values: [[...]]}`
/// with `values[row][column]`, null where no rule fired.
fn surface_json(s: &Surface) -> serde_json::Value {
    serde_json::json!({
        "output": s.output_name,
        "x": {"name": s.x_name, "values": s.xs},
        "y": s.y_name.as_ref().map(|name| serde_json::json!({"name": name, "values": s.ys})),
        "values": s.values.iter().map(|row| row.iter().map(|&v| json_num(v)).collect::<Vec<_>>()).collect::<Vec<_>>(),
    })
}

/// Writes a surface in `format`.
///
/// # Errors
/// A failed write.
pub fn write_surface(
    s: &Surface,
    format: super::TableFormat,
    decimals: usize,
    out: &mut dyn Write,
) -> Result<()> {
    let text = match format {
        super::TableFormat::Text => s.to_text(decimals),
        super::TableFormat::Csv => surface_csv(s),
        super::TableFormat::Json => format!("{:#}\n", surface_json(s)),
    };
    write_all(out, &text)
}

fn diff(
    a: &Path,
    b: &Path,
    n: usize,
    tolerance: f64,
    format: super::TableFormat,
    png: Option<&Path>,
    out: &mut dyn Write,
) -> Result<ExitCode> {
    if !(2..=MAX_SURFACE_N).contains(&n) {
        return Err(Error::Usage(format!(
            "--n must lie in [2, {MAX_SURFACE_N}] grid points a side, got {n}"
        )));
    }
    let la = load_file(a)?;
    let lb = load_file(b)?;
    let (ea, eb) = (&la.engine, &lb.engine);
    let names = |e: &Engine| {
        e.inputs()
            .iter()
            .map(|v| v.name.clone())
            .collect::<Vec<_>>()
    };
    if names(ea) != names(eb) || ea.outputs().len() != eb.outputs().len() {
        return Err(Error::Usage(format!(
            "{} and {} have different inputs or outputs ({} vs {}); diff compares rulesets of one system",
            a.display(),
            b.display(),
            input_names(ea),
            input_names(eb)
        )));
    }
    let mut report = String::new();
    // Rules that exist on one side only, in words: what a reviewer reads first.
    // Compared by meaning (a conjunction's clauses in any order; see `rule_meaning`), shown in
    // their own file's words with where each stands there.
    let rules_a = rule_meanings(ea);
    let rules_b = rule_meanings(eb);
    let removed: Vec<String> = rules_a
        .iter()
        .filter(|(k, _)| !rules_b.contains_key(*k))
        .map(|(_, (t, o))| format!("{t}  [{o}]"))
        .collect();
    let added: Vec<String> = rules_b
        .iter()
        .filter(|(k, _)| !rules_a.contains_key(*k))
        .map(|(_, (t, o))| format!("{t}  [{o}]"))
        .collect();
    report.push_str(&format!(
        "rules: {} only in {}, {} only in {}\n",
        removed.len(),
        a.display(),
        added.len(),
        b.display()
    ));
    for r in &removed {
        report.push_str(&format!("  - {r}\n"));
    }
    for r in &added {
        report.push_str(&format!("  + {r}\n"));
    }
    // The exit status follows the surfaces: rules written differently that infer the same
    // surface are listed, and are not a difference.
    let mut differs = false;
    let mut json_outputs = Vec::new();
    let mut csv = String::new();
    for (o, out_a) in ea.outputs().iter().enumerate() {
        let yi = (ea.inputs().len() > 1).then_some(1);
        let sa = Surface::compute(ea, 0, yi, o, n, n)?;
        let sb = Surface::compute(eb, 0, yi, o, n, n);
        let sb = match sb {
            Ok(s) if s.xs == sa.xs && s.ys.len() == sa.ys.len() => s,
            Ok(_) => {
                report.push_str(&format!(
                    "{}: the universes differ, surfaces not compared\n",
                    out_a.var.name
                ));
                json_outputs.push(serde_json::json!({
                    "output": out_a.var.name, "compared": false, "equal": false,
                }));
                differs = true;
                continue;
            }
            Err(e) => return Err(e.into()),
        };
        let mut changed = 0usize;
        let mut delta = sa.clone();
        for (r, row) in delta.values.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                let (x, y) = (sa.values[r][c], sb.values[r][c]);
                *v = if x.is_nan() && y.is_nan() { 0.0 } else { y - x };
                if v.is_nan() || v.abs() > tolerance {
                    changed += 1;
                }
            }
        }
        for (r, yv) in sa.ys.iter().enumerate() {
            for (c, xv) in sa.xs.iter().enumerate() {
                let cell = |v: f64| {
                    if v.is_finite() {
                        v.to_string()
                    } else {
                        String::new()
                    }
                };
                let (va, vb) = (sa.values[r][c], sb.values[r][c]);
                let y = if sa.y_name.is_some() {
                    yv.to_string()
                } else {
                    String::new()
                };
                csv.push_str(&format!(
                    "{},{xv},{y},{},{},{}\n",
                    out_a.var.name,
                    cell(va),
                    cell(vb),
                    cell(vb - va)
                ));
            }
        }
        if let Some(png) = png {
            let path = if ea.outputs().len() > 1 {
                png.with_extension(format!("{}.png", out_a.var.name))
            } else {
                png.to_path_buf()
            };
            let axes = crate::plot::SurfaceAxes::of(ea, &sa);
            crate::plot::surface_diff_png(&sa, &sb, &axes, &path)?;
        }
        let largest = sa.max_difference(&sb);
        json_outputs.push(serde_json::json!({
            "output": out_a.var.name,
            "compared": true,
            "equal": !largest.is_some_and(|(d, ..)| d > tolerance),
            "points": sa.xs.len() * sa.ys.len(),
            "changed": changed,
            "largest": largest.map(|(d, x, y, va, vb)| serde_json::json!({
                "difference": json_num(d), "x": json_num(x), "y": json_num(y), "a": json_num(va), "b": json_num(vb),
            })),
            "a": surface_json(&sa),
            "b": surface_json(&sb),
        }));
        match largest {
            Some((d, x, y, va, vb)) if d > tolerance => {
                differs = true;
                let at = if y.is_nan() {
                    format!("{}={}", sa.x_name, fmt_num(x, 4))
                } else {
                    format!(
                        "{}={}, {}={}",
                        sa.x_name,
                        fmt_num(x, 4),
                        sa.y_name.as_deref().unwrap_or(""),
                        fmt_num(y, 4)
                    )
                };
                report.push_str(&format!(
                    "{}: {changed} of {} grid points differ; largest |B - A| = {} at {at} ({} -> {})\n",
                    out_a.var.name,
                    sa.xs.len() * sa.ys.len(),
                    fmt_num(d, 6),
                    fmt_num(va, 6),
                    fmt_num(vb, 6)
                ));
                delta.output_name = format!("{} difference B - A", out_a.var.name);
                report.push_str(&delta.to_text(3));
            }
            _ => report.push_str(&format!(
                "{}: surfaces equal within {tolerance} on a {n}x{n} grid\n",
                out_a.var.name
            )),
        }
    }
    match format {
        super::TableFormat::Text => write_all(out, &report)?,
        super::TableFormat::Csv => write_all(
            out,
            &format!(
                "output,{},{},a,b,b_minus_a\n{csv}",
                ea.inputs()[0].name,
                ea.inputs().get(1).map_or("", |v| v.name.as_str())
            ),
        )?,
        super::TableFormat::Json => {
            let rules = |list: &[String]| list.to_vec();
            let value = serde_json::json!({
                "a": a.display().to_string(),
                "b": b.display().to_string(),
                "tolerance": tolerance,
                "grid": n,
                "rules_only_in_a": rules(&removed),
                "rules_only_in_b": rules(&added),
                "outputs": json_outputs,
                "surfaces_equal": !differs,
            });
            write_all(out, &format!("{value:#}\n"))?;
        }
    }
    Ok(if differs {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}
