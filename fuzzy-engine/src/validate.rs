//! Meaning checks of a parsed system: every name resolves, every shape is well-formed.

use std::collections::HashSet;

use crate::error::{Problem, Warning};
use crate::span::{Position, Seg};
use crate::system::{
    Antecedent, RuleItem, RuleTable, System, Term, Universe, EMPTY_CELL, MAX_NESTING,
};

/// Largest sampling resolution accepted: beyond it a typo would allocate gigabytes.
pub const MAX_RESOLUTION: usize = 1_000_000;
/// Samples per universe for the coverage warning.
const COVERAGE_SAMPLES: usize = 2001;
/// Membership below this counts as "not covered".
const COVERAGE_EPS: f64 = 1e-9;

struct Checker<'a> {
    locate: &'a dyn Fn(&[Seg]) -> Position,
    problems: Vec<Problem>,
    warnings: Vec<Warning>,
}

impl Checker<'_> {
    fn problem(&mut self, segs: &[Seg], path: impl Into<String>, message: impl Into<String>) {
        let pos = (self.locate)(segs);
        self.problems.push(Problem {
            line: pos.line,
            column: pos.column,
            path: path.into(),
            message: message.into(),
        });
    }

    fn warn(&mut self, path: impl Into<String>, message: impl Into<String>) {
        self.warnings.push(Warning {
            path: path.into(),
            message: message.into(),
        });
    }
}

/// Checks `system`, whose items `locate` finds in its source (a RON text's source map, or the
/// lines an importer read them from); warnings on success, all problems otherwise.
pub(crate) fn validate(
    system: &System,
    locate: &dyn Fn(&[Seg]) -> Position,
) -> Result<Vec<Warning>, Vec<Problem>> {
    let mut c = Checker {
        locate,
        problems: Vec::new(),
        warnings: Vec::new(),
    };
    if system.inputs.is_empty() {
        c.problem(
            &[Seg::Field("inputs")],
            "inputs",
            "a system needs at least one input",
        );
    }
    if system.outputs.is_empty() {
        c.problem(
            &[Seg::Field("outputs")],
            "outputs",
            "a system needs at least one output",
        );
    }
    if system.rules.is_empty() && system.blocks.iter().all(|b| b.rules.is_empty()) {
        c.problem(
            &[Seg::Field("rules")],
            "rules",
            "a system needs at least one rule",
        );
    }
    let mut names = HashSet::new();
    for (i, v) in system.inputs.iter().enumerate() {
        let segs = [Seg::Field("inputs"), Seg::Index(i)];
        let path = format!("inputs[{i}] '{}'", v.name);
        check_variable(&mut c, &segs, &path, &v.name, &v.universe, &v.terms);
        // A Linear or Function input term is fuzzylite's: its value at the inputs (and x)
        // is the membership. Its formula must compile.
        check_formulas(&mut c, system, &segs, &path, &v.terms);
        if !names.insert(v.name.as_str()) {
            c.problem(&segs, path, format!("duplicate variable name '{}'", v.name));
        }
    }
    for (i, v) in system.outputs.iter().enumerate() {
        let segs = [Seg::Field("outputs"), Seg::Index(i)];
        let path = format!("outputs[{i}] '{}'", v.name);
        check_variable(&mut c, &segs, &path, &v.name, &v.universe, &v.terms);
        if !names.insert(v.name.as_str()) {
            c.problem(
                &segs,
                path.clone(),
                format!("duplicate variable name '{}'", v.name),
            );
        }
        if let Some(res) = v.defuzzifier.resolution() {
            if !(2..=MAX_RESOLUTION).contains(&res) {
                c.problem(
                    &[segs[0].clone(), segs[1].clone(), Seg::Field("defuzzifier")],
                    format!("{path}.defuzzifier"),
                    format!("resolution must lie in 2..={MAX_RESOLUTION}, got {res}"),
                );
            }
            for t in v
                .terms
                .iter()
                .filter(|t| t.mf.support().is_some_and(|s| s.0 == s.1))
            {
                c.warn(
                    format!("{path}.terms '{}'", t.name),
                    format!(
                        "a singleton has no area: the {} defuzzifier cannot see it",
                        v.defuzzifier.kind()
                    ),
                );
            }
        }
        if let Some(d) = v.default {
            // NaN is a declared "no value" (fuzzylite's `default: nan`); infinities are not.
            if d.is_infinite() {
                c.problem(
                    &[segs[0].clone(), segs[1].clone(), Seg::Field("default")],
                    format!("{path}.default"),
                    format!("the default value must be a finite number or NaN, got {d}"),
                );
            }
        }
        let aggregation = v.aggregation.unwrap_or(system.operators.aggregation);
        let integral = v.defuzzifier.resolution().is_some();
        if integral && aggregation == crate::operators::Aggregation::None {
            c.problem(
                &[segs[0].clone(), segs[1].clone(), Seg::Field("aggregation")],
                format!("{path}.aggregation"),
                format!(
                    "the {} defuzzifier needs an aggregation to build the output set (None is for weighted defuzzifiers)",
                    v.defuzzifier.kind()
                ),
            );
        }
        let peaks = matches!(v.weighting, crate::system::Weighting::Peaks);
        check_formulas(&mut c, system, &segs, &path, &v.terms);
        let valued = |t: &&Term| {
            matches!(
                t.mf,
                crate::membership::MembershipFunction::Linear { .. }
                    | crate::membership::MembershipFunction::Function { .. }
            )
        };
        // Sampled (fuzzylite's and MATLAB's semantics), a Linear or Function term's value at
        // the inputs and x is its membership, as fuzzylite reads it; the exact integration
        // and the term-peak average have no such shape.
        let exact = v.semantics == crate::system::Semantics::Exact;
        if let Some(t) = v.terms.iter().find(valued) {
            if (integral && exact) || peaks {
                c.problem(
                    &[segs[0].clone(), segs[1].clone(), Seg::Field("terms")],
                    format!("{path}.terms '{}'", t.name),
                    format!(
                        "a {} term has a value, not a membership: only WeightedAverage or WeightedSum read by rule can use it",
                        t.mf.kind()
                    ),
                );
            }
        }
    }

    if let Some(p) = system.properties {
        if !(p.coverage > 0.0 && p.coverage <= 1.0) {
            c.problem(
                &[Seg::Field("properties"), Seg::Field("coverage")],
                "properties.coverage",
                format!(
                    "the coverage threshold must lie in (0, 1], got {}",
                    p.coverage
                ),
            );
        }
    }
    let mut used_inputs = vec![false; system.inputs.len()];
    let mut used_outputs = vec![false; system.outputs.len()];
    for (i, item) in system.rules.iter().enumerate() {
        let segs = vec![Seg::Field("rules"), Seg::Index(i)];
        match item {
            RuleItem::Table(t) => {
                check_table(
                    &mut c,
                    system,
                    t,
                    i,
                    &segs,
                    &mut used_inputs,
                    &mut used_outputs,
                );
            }
            RuleItem::Rule(r) => {
                let mut s = segs.clone();
                s.push(Seg::Field("if"));
                // Measured first and without recursion: the checks below, compilation and
                // descriptions walk the condition recursively.
                let nesting = r.antecedent.nesting();
                if nesting > MAX_NESTING {
                    c.problem(
                        &s,
                        format!("rules[{i}].if"),
                        format!(
                            "the condition is nested {nesting} levels deep, deeper than {MAX_NESTING}"
                        ),
                    );
                    mark_used(system, &r.antecedent, &mut used_inputs);
                } else {
                    check_antecedent(
                        &mut c,
                        system,
                        &r.antecedent,
                        &s,
                        &format!("rules[{i}].if"),
                        &mut used_inputs,
                    );
                }
                if r.then.is_empty() {
                    let mut s = segs.clone();
                    s.push(Seg::Field("then"));
                    c.problem(
                        &s,
                        format!("rules[{i}].then"),
                        "a rule needs at least one consequent",
                    );
                }
                for (k, (out, term)) in r.then.iter().enumerate() {
                    let mut s = segs.clone();
                    s.extend([Seg::Field("then"), Seg::Index(k)]);
                    let path = format!("rules[{i}].then[{k}]");
                    check_output_term(&mut c, system, out, term, &s, &path, &mut used_outputs);
                }
                check_weight(&mut c, r.weight, &segs, &format!("rules[{i}]"));
            }
        }
    }
    for (b, block) in system.blocks.iter().enumerate() {
        for (i, r) in block.rules.iter().enumerate() {
            let segs = vec![
                Seg::Field("blocks"),
                Seg::Index(b),
                Seg::Field("rules"),
                Seg::Index(i),
            ];
            let path = format!("blocks[{b}].rules[{i}]");
            let mut s = segs.clone();
            s.push(Seg::Field("if"));
            let nesting = r.antecedent.nesting();
            if nesting > MAX_NESTING {
                c.problem(
                    &s,
                    format!("{path}.if"),
                    format!(
                        "the condition is nested {nesting} levels deep, deeper than {MAX_NESTING}"
                    ),
                );
                mark_used(system, &r.antecedent, &mut used_inputs);
            } else {
                check_antecedent(
                    &mut c,
                    system,
                    &r.antecedent,
                    &s,
                    &format!("{path}.if"),
                    &mut used_inputs,
                );
            }
            if r.then.is_empty() {
                c.problem(
                    &segs,
                    format!("{path}.then"),
                    "a rule needs at least one consequent",
                );
            }
            for (k, (out, term)) in r.then.iter().enumerate() {
                let mut s = segs.clone();
                s.extend([Seg::Field("then"), Seg::Index(k)]);
                let p = format!("{path}.then[{k}]");
                check_output_term(&mut c, system, out, term, &s, &p, &mut used_outputs);
            }
            check_weight(&mut c, r.weight, &segs, &path);
        }
    }
    // A Takagi-Sugeno plane reads the inputs it has coefficients for.
    for t in system.outputs.iter().flat_map(|o| &o.terms) {
        if let crate::membership::MembershipFunction::Linear { coefficients } = &t.mf {
            for (u, _) in used_inputs.iter_mut().zip(coefficients) {
                *u = true;
            }
        }
    }
    for (i, used) in used_inputs.iter().enumerate() {
        if !used {
            let name = &system.inputs[i].name;
            let (path, message) = (
                format!("inputs[{i}] '{name}'"),
                format!("no rule uses input '{name}'"),
            );
            if system.allow_unused {
                c.warn(path, message);
            } else {
                c.problem(&[Seg::Field("inputs"), Seg::Index(i)], path, message);
            }
        }
    }
    for (i, used) in used_outputs.iter().enumerate() {
        if !used {
            let name = &system.outputs[i].name;
            let (path, message) = (
                format!("outputs[{i}] '{name}'"),
                format!("no rule concludes output '{name}'"),
            );
            if system.allow_unused {
                c.warn(path, format!("{message}: it takes its default"));
            } else {
                c.problem(&[Seg::Field("outputs"), Seg::Index(i)], path, message);
            }
        }
    }
    if c.problems.is_empty() {
        Ok(c.warnings)
    } else {
        c.problems.sort_by_key(|p| (p.line, p.column));
        Err(c.problems)
    }
}

/// Every Function term of one variable (`segs`, `path`) compiles over the system's input and
/// output names.
fn check_formulas(c: &mut Checker<'_>, system: &System, segs: &[Seg], path: &str, terms: &[Term]) {
    let inputs: Vec<&str> = system.inputs.iter().map(|v| v.name.as_str()).collect();
    let outputs: Vec<&str> = system.outputs.iter().map(|v| v.name.as_str()).collect();
    for (k, t) in terms.iter().enumerate() {
        if let crate::membership::MembershipFunction::Function { formula } = &t.mf {
            if let Err(m) = crate::formula::Formula::compile(formula, &inputs, &outputs) {
                let at: Vec<Seg> = segs
                    .iter()
                    .cloned()
                    .chain([Seg::Field("terms"), Seg::Index(k)])
                    .collect();
                c.problem(
                    &at,
                    format!("{path}.terms '{}'", t.name),
                    format!("formula '{formula}': {m}"),
                );
            }
        }
    }
}

fn check_variable(
    c: &mut Checker<'_>,
    segs: &[Seg],
    path: &str,
    name: &str,
    universe: &Universe,
    terms: &[Term],
) {
    let at =
        |extra: &[Seg]| -> Vec<Seg> { segs.iter().cloned().chain(extra.iter().cloned()).collect() };
    if name.trim().is_empty() {
        c.problem(&at(&[Seg::Field("name")]), path, "a variable needs a name");
    }
    let ordered =
        universe.min.is_finite() && universe.max.is_finite() && universe.min < universe.max;
    // Two finite ends can still be inf apart (-1e308 and 1e308): every sampling step would
    // then be inf and every sample NaN.
    let universe_ok = ordered && universe.width().is_finite();
    if !ordered {
        c.problem(
            &at(&[Seg::Field("universe")]),
            format!("{path}.universe"),
            format!(
                "universe must have finite min < max, got [{}, {}]",
                universe.min, universe.max
            ),
        );
    } else if !universe_ok {
        c.problem(
            &at(&[Seg::Field("universe")]),
            format!("{path}.universe"),
            format!(
                "universe must have a finite width, got [{:?}, {:?}] (max - min overflows to {})",
                universe.min,
                universe.max,
                universe.width()
            ),
        );
    }
    if terms.is_empty() {
        c.problem(
            &at(&[Seg::Field("terms")]),
            format!("{path}.terms"),
            "a variable needs at least one term",
        );
    }
    let mut seen: Vec<&str> = Vec::new();
    let mut shapes_ok = true;
    for (k, t) in terms.iter().enumerate() {
        let tpath = format!("{path}.terms[{k}] '{}'", t.name);
        if let Some(first) = seen.iter().position(|n| *n == t.name) {
            c.problem(
                &at(&[Seg::Field("terms"), Seg::Index(k), Seg::Field("name")]),
                tpath.clone(),
                format!("duplicate term '{}' (also terms[{first}])", t.name),
            );
        }
        if t.name.trim().is_empty() || t.name == EMPTY_CELL {
            c.problem(
                &at(&[Seg::Field("terms"), Seg::Index(k), Seg::Field("name")]),
                tpath.clone(),
                format!("'{}' cannot name a term", t.name),
            );
        }
        seen.push(&t.name);
        if let Err(msg) = t.mf.validate() {
            shapes_ok = false;
            c.problem(
                &at(&[Seg::Field("terms"), Seg::Index(k), Seg::Field("mf")]),
                format!("{tpath}.mf"),
                msg,
            );
        }
    }
    if universe_ok && shapes_ok && !terms.is_empty() {
        for (lo, hi) in uncovered(universe, terms) {
            c.warn(
                path.to_string(),
                format!(
                    "no term covers [{lo:.6}, {hi:.6}] of the universe: inputs there fire no rule"
                ),
            );
        }
    }
}

/// Intervals of the universe where every term's membership is (numerically) zero.
fn uncovered(universe: &Universe, terms: &[Term]) -> Vec<(f64, f64)> {
    let step = universe.width() / (COVERAGE_SAMPLES - 1) as f64;
    let mut gaps = Vec::new();
    let mut start: Option<f64> = None;
    let mut last = universe.min;
    for i in 0..COVERAGE_SAMPLES {
        let x = universe.min + step * i as f64;
        let covered = terms.iter().any(|t| t.mf.eval(x) > COVERAGE_EPS);
        match (covered, start) {
            (false, None) => start = Some(x),
            (true, Some(s)) => {
                // A lone zero sample is where two feet meet, or a foot at the universe's end.
                if last > s {
                    gaps.push((s, last));
                }
                start = None;
            }
            _ => {}
        }
        last = x;
    }
    if let Some(s) = start.filter(|&s| s < universe.max) {
        gaps.push((s, universe.max));
    }
    gaps
}

fn check_weight(c: &mut Checker<'_>, weight: f64, segs: &[Seg], path: &str) {
    if !(0.0..=1.0).contains(&weight) {
        let mut s = segs.to_vec();
        s.push(Seg::Field("weight"));
        c.problem(
            &s,
            format!("{path}.weight"),
            format!("weight must lie in [0, 1], got {weight}"),
        );
    }
}

fn input_index(system: &System, name: &str) -> Option<usize> {
    system.inputs.iter().position(|v| v.name == name)
}

fn names(terms: &[Term]) -> String {
    terms
        .iter()
        .map(|t| t.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

fn check_antecedent(
    c: &mut Checker<'_>,
    system: &System,
    a: &Antecedent,
    segs: &[Seg],
    path: &str,
    used: &mut [bool],
) {
    match a {
        Antecedent::Is(var, _) | Antecedent::Any(var) => {
            let input = input_index(system, var);
            let output = system.outputs.iter().position(|v| v.name == *var);
            let terms = match (input, output) {
                (Some(i), _) => {
                    used[i] = true;
                    &system.inputs[i].terms
                }
                (None, Some(o)) => &system.outputs[o].terms,
                (None, None) => {
                    let mut s = segs.to_vec();
                    s.push(Seg::Index(0));
                    let names: Vec<&str> = system
                        .inputs
                        .iter()
                        .map(|v| v.name.as_str())
                        .chain(system.outputs.iter().map(|v| v.name.as_str()))
                        .collect();
                    c.problem(
                        &s,
                        path,
                        format!("unknown input '{var}' (variables: {})", names.join(", ")),
                    );
                    return;
                }
            };
            if let Antecedent::Is(_, term) = a {
                if !terms.iter().any(|t| t.name == *term) {
                    let mut s = segs.to_vec();
                    s.push(Seg::Index(1));
                    let role = if input.is_some() { "input" } else { "output" };
                    c.problem(
                        &s,
                        path,
                        format!(
                            "unknown term '{term}' of {role} '{var}' (terms: {})",
                            names(terms)
                        ),
                    );
                }
            }
        }
        Antecedent::Not(inner) => {
            let mut s = segs.to_vec();
            s.push(Seg::Index(0));
            check_antecedent(c, system, inner, &s, &format!("{path}.not"), used);
        }
        Antecedent::Hedge(h, inner) => {
            let mut s = segs.to_vec();
            s.push(Seg::Index(1));
            check_antecedent(c, system, inner, &s, &format!("{path}.{}", h.word()), used);
        }
        Antecedent::And(items) | Antecedent::Or(items) => {
            if items.is_empty() {
                c.problem(segs, path, "an And or Or needs at least one clause");
            }
            for (k, item) in items.iter().enumerate() {
                let mut s = segs.to_vec();
                s.extend([Seg::Index(0), Seg::Index(k)]);
                check_antecedent(c, system, item, &s, &format!("{path}[{k}]"), used);
            }
        }
    }
}

/// Marks the inputs `a` names, without recursion (for a condition too deep to check).
fn mark_used(system: &System, a: &Antecedent, used: &mut [bool]) {
    let mut pending = vec![a];
    while let Some(a) = pending.pop() {
        match a {
            Antecedent::Is(var, _) | Antecedent::Any(var) => {
                if let Some(i) = input_index(system, var) {
                    used[i] = true;
                }
            }
            Antecedent::Not(inner) | Antecedent::Hedge(_, inner) => pending.push(inner),
            Antecedent::And(items) | Antecedent::Or(items) => pending.extend(items.iter()),
        }
    }
}

fn check_output_term(
    c: &mut Checker<'_>,
    system: &System,
    out: &str,
    term: &str,
    segs: &[Seg],
    path: &str,
    used: &mut [bool],
) {
    match system.outputs.iter().position(|v| v.name == out) {
        None => {
            let outputs = system
                .outputs
                .iter()
                .map(|v| v.name.as_str())
                .collect::<Vec<_>>()
                .join(", ");
            c.problem(
                segs,
                path,
                format!("unknown output '{out}' (outputs: {outputs})"),
            );
        }
        Some(o) => {
            used[o] = true;
            let v = &system.outputs[o];
            if !v.terms.iter().any(|t| t.name == term) {
                c.problem(
                    segs,
                    path,
                    format!(
                        "unknown term '{term}' of output '{out}' (terms: {})",
                        names(&v.terms)
                    ),
                );
            }
        }
    }
}

fn check_table(
    c: &mut Checker<'_>,
    system: &System,
    t: &RuleTable,
    i: usize,
    segs: &[Seg],
    used_inputs: &mut [bool],
    used_outputs: &mut [bool],
) {
    let at =
        |extra: &[Seg]| -> Vec<Seg> { segs.iter().cloned().chain(extra.iter().cloned()).collect() };
    let path = format!("rules[{i}]");
    check_weight(c, t.weight, segs, &path);
    let rows = input_index(system, &t.rows);
    let cols = input_index(system, &t.columns);
    let inputs = system
        .inputs
        .iter()
        .map(|v| v.name.as_str())
        .collect::<Vec<_>>()
        .join(", ");
    if rows.is_none() {
        c.problem(
            &at(&[Seg::Field("rows")]),
            format!("{path}.rows"),
            format!("unknown input '{}' (inputs: {inputs})", t.rows),
        );
    }
    if cols.is_none() {
        c.problem(
            &at(&[Seg::Field("columns")]),
            format!("{path}.columns"),
            format!("unknown input '{}' (inputs: {inputs})", t.columns),
        );
    }
    if rows.is_some() && rows == cols {
        c.problem(
            &at(&[Seg::Field("columns")]),
            format!("{path}.columns"),
            "rows and columns must be different inputs",
        );
    }
    let output = system.outputs.iter().position(|v| v.name == t.output);
    match output {
        None => {
            let outputs = system
                .outputs
                .iter()
                .map(|v| v.name.as_str())
                .collect::<Vec<_>>()
                .join(", ");
            c.problem(
                &at(&[Seg::Field("output")]),
                format!("{path}.output"),
                format!("unknown output '{}' (outputs: {outputs})", t.output),
            );
        }
        Some(o) => used_outputs[o] = true,
    }
    for i in [rows, cols].into_iter().flatten() {
        used_inputs[i] = true;
    }
    let (Some(r), Some(k)) = (rows, cols) else {
        return;
    };
    let row_var = &system.inputs[r];
    let col_var = &system.inputs[k];

    // Header: every column term exactly once.
    let mut header_ok = true;
    for (j, h) in t.header.iter().enumerate() {
        if !col_var.terms.iter().any(|term| term.name == *h) {
            header_ok = false;
            c.problem(
                &at(&[Seg::Field("header"), Seg::Index(j)]),
                format!("{path}.header[{j}]"),
                format!(
                    "unknown term '{h}' of input '{}' (terms: {})",
                    col_var.name,
                    names(&col_var.terms)
                ),
            );
        } else if t.header[..j].contains(h) {
            header_ok = false;
            c.problem(
                &at(&[Seg::Field("header"), Seg::Index(j)]),
                format!("{path}.header[{j}]"),
                format!("column '{h}' appears twice"),
            );
        }
    }
    let missing: Vec<&str> = col_var
        .terms
        .iter()
        .map(|t| t.name.as_str())
        .filter(|n| !t.header.iter().any(|h| h == n))
        .collect();
    if !missing.is_empty() {
        c.problem(
            &at(&[Seg::Field("header")]),
            format!("{path}.header"),
            format!(
                "the header has {} columns but input '{}' has {} terms; missing: {}",
                t.header.len(),
                col_var.name,
                col_var.terms.len(),
                missing.join(", ")
            ),
        );
    }
    let width = t.header.len();
    if t.cells.len() != row_var.terms.len() {
        let missing: Vec<&str> = row_var
            .terms
            .iter()
            .map(|t| t.name.as_str())
            .filter(|n| !t.cells.iter().any(|(r, _)| r == n))
            .collect();
        c.problem(
            &at(&[Seg::Field("cells")]),
            format!("{path}.cells"),
            format!(
                "a table of {}x{width}: input '{}' has {} terms, so the table needs {}x{} cells{}",
                t.cells.len(),
                row_var.name,
                row_var.terms.len(),
                row_var.terms.len(),
                col_var.terms.len(),
                if missing.is_empty() {
                    String::new()
                } else {
                    format!("; missing rows: {}", missing.join(", "))
                }
            ),
        );
    }
    let out_terms = output.map(|o| &system.outputs[o]);
    for (ri, (label, cells)) in t.cells.iter().enumerate() {
        let row_segs = at(&[Seg::Field("cells"), Seg::Index(ri)]);
        if !row_var.terms.iter().any(|term| term.name == *label) {
            c.problem(
                &row_segs,
                format!("{path}.cells[{ri}]"),
                format!(
                    "unknown term '{label}' of input '{}' (terms: {})",
                    row_var.name,
                    names(&row_var.terms)
                ),
            );
        } else if t.cells[..ri].iter().any(|(l, _)| l == label) {
            c.problem(
                &row_segs,
                format!("{path}.cells[{ri}]"),
                format!("row '{label}' appears twice"),
            );
        }
        if cells.len() != width {
            c.problem(
                &row_segs,
                format!("{path}.cells[{label}]"),
                format!(
                    "a table of {}x{}: row '{label}' has {} cells but the header has {width} columns",
                    t.cells.len(),
                    cells.len(),
                    cells.len()
                ),
            );
        }
        let Some(out) = out_terms else { continue };
        for (ci, cell) in cells.iter().enumerate() {
            if cell == EMPTY_CELL || out.terms.iter().any(|term| term.name == *cell) {
                continue;
            }
            let col = if header_ok {
                t.header.get(ci).map_or("?", String::as_str)
            } else {
                "?"
            };
            let mut s = row_segs.clone();
            s.extend([Seg::Index(1), Seg::Index(ci)]);
            c.problem(
                &s,
                format!("{path}.cells[{label}][{col}]"),
                format!(
                    "unknown term '{cell}' of output '{}' (terms: {})",
                    out.name,
                    names(&out.terms)
                ),
            );
        }
    }
}
