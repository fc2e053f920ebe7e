//! fuzzylite language (FLL): `Engine:`, `InputVariable:`, `OutputVariable:` and `RuleBlock:`
//! sections of `key: value` lines.

use std::path::Path;

use super::rules::{column_in, parse_rule, write_antecedent};
use super::{
    lookup, name_of, num, parse_num, syntax, syntax_at, ExportError, Import, AGGREGATIONS,
    IMPLICATIONS, S_NORMS, T_NORMS,
};
use crate::error::LoadError;
use crate::membership::MembershipFunction as Mf;
use crate::operators::Operators;
use crate::system::{
    Defuzzifier, InputVariable, OutputVariable, RuleItem, Semantics, System, Term, Universe,
    EMPTY_CELL,
};

/// fuzzylite triggers a rule only when its activation exceeds this (its `macheps`).
pub const FUZZYLITE_EPSILON: f64 = 1e-6;

/// fuzzylite 7 and later read a bare integral defuzzifier name with this resolution.
pub const DEFAULT_RESOLUTION: usize = 1000;

/// Parses `TYPE p1 p2 ...` (fuzzylite term syntax) into a membership function.
pub(crate) fn parse_term(kind: &str, params: &[f64]) -> Result<Mf, String> {
    let need = |n: usize| -> Result<&[f64], String> {
        match params.len() {
            k if k == n => Ok(params),
            k if k == n + 1 => {
                if (params[n] - 1.0).abs() < 1e-12 {
                    Ok(&params[..n])
                } else {
                    Err(format!(
                        "{kind} with height {} is not supported (only height 1)",
                        params[n]
                    ))
                }
            }
            k => Err(format!("{kind} takes {n} parameters, got {k}")),
        }
    };
    Ok(match kind {
        "Triangle" => {
            let p = need(3)?;
            Mf::Triangle {
                a: p[0],
                b: p[1],
                c: p[2],
            }
        }
        "Trapezoid" => {
            let p = need(4)?;
            Mf::Trapezoid {
                a: p[0],
                b: p[1],
                c: p[2],
                d: p[3],
            }
        }
        "Rectangle" => {
            let p = need(2)?;
            Mf::Rectangle {
                start: p[0].min(p[1]),
                end: p[0].max(p[1]),
            }
        }
        "Gaussian" => {
            let p = need(2)?;
            Mf::Gaussian {
                mean: p[0],
                sigma: p[1],
            }
        }
        "GaussianProduct" => {
            let p = need(4)?;
            Mf::Gaussian2 {
                mean1: p[0],
                sigma1: p[1],
                mean2: p[2],
                sigma2: p[3],
            }
        }
        "Bell" => {
            let p = need(3)?;
            Mf::Bell {
                center: p[0],
                width: p[1],
                slope: p[2],
            }
        }
        "Sigmoid" => {
            let p = need(2)?;
            Mf::Sigmoid {
                inflection: p[0],
                slope: p[1],
            }
        }
        "SigmoidDifference" => {
            let p = need(4)?;
            Mf::SigmoidDifference {
                left: p[0],
                rising: p[1],
                falling: p[2],
                right: p[3],
            }
        }
        "SigmoidProduct" => {
            let p = need(4)?;
            Mf::SigmoidProduct {
                left: p[0],
                rising: p[1],
                falling: p[2],
                right: p[3],
            }
        }
        "SShape" => {
            let p = need(2)?;
            Mf::SShape {
                start: p[0],
                end: p[1],
            }
        }
        "ZShape" => {
            let p = need(2)?;
            Mf::ZShape {
                start: p[0],
                end: p[1],
            }
        }
        "PiShape" => {
            let p = need(4)?;
            Mf::PiShape {
                a: p[0],
                b: p[1],
                c: p[2],
                d: p[3],
            }
        }
        "Ramp" => {
            let p = need(2)?;
            Mf::Ramp {
                start: p[0],
                end: p[1],
            }
        }
        "Concave" => {
            let p = need(2)?;
            Mf::Concave {
                inflection: p[0],
                end: p[1],
            }
        }
        "Cosine" => {
            let p = need(2)?;
            Mf::Cosine {
                center: p[0],
                width: p[1],
            }
        }
        "Spike" => {
            let p = need(2)?;
            Mf::Spike {
                center: p[0],
                width: p[1],
            }
        }
        "Binary" => {
            let p = need(2)?;
            Mf::Binary {
                start: p[0],
                direction: p[1],
            }
        }
        "Arc" => {
            let p = need(2)?;
            Mf::Arc {
                start: p[0],
                end: p[1],
            }
        }
        "SemiEllipse" => {
            let p = need(2)?;
            Mf::SemiEllipse {
                start: p[0],
                end: p[1],
            }
        }
        "Discrete" => {
            if params.len() % 2 == 1 {
                return Err("Discrete with a height is not supported (only height 1)".into());
            }
            Mf::Points(params.chunks(2).map(|c| (c[0], c[1])).collect())
        }
        "Constant" | "Linear" | "Function" => {
            return Err(format!(
                "{kind} is a Takagi-Sugeno term, not Mamdani: not supported"
            ));
        }
        other => return Err(format!("unknown term type '{other}'")),
    })
}

/// The fuzzylite name and parameters of a membership function.
pub(crate) fn term_text(mf: &Mf) -> (&'static str, Vec<f64>) {
    match mf {
        Mf::Triangle { a, b, c } => ("Triangle", vec![*a, *b, *c]),
        Mf::Trapezoid { a, b, c, d } => ("Trapezoid", vec![*a, *b, *c, *d]),
        Mf::Rectangle { start, end } => ("Rectangle", vec![*start, *end]),
        Mf::Gaussian { mean, sigma } => ("Gaussian", vec![*mean, *sigma]),
        Mf::Gaussian2 {
            mean1,
            sigma1,
            mean2,
            sigma2,
        } => ("GaussianProduct", vec![*mean1, *sigma1, *mean2, *sigma2]),
        Mf::Bell {
            center,
            width,
            slope,
        } => ("Bell", vec![*center, *width, *slope]),
        Mf::Sigmoid { inflection, slope } => ("Sigmoid", vec![*inflection, *slope]),
        Mf::SigmoidDifference {
            left,
            rising,
            falling,
            right,
        } => ("SigmoidDifference", vec![*left, *rising, *falling, *right]),
        Mf::SigmoidProduct {
            left,
            rising,
            falling,
            right,
        } => ("SigmoidProduct", vec![*left, *rising, *falling, *right]),
        Mf::SShape { start, end } => ("SShape", vec![*start, *end]),
        Mf::ZShape { start, end } => ("ZShape", vec![*start, *end]),
        Mf::PiShape { a, b, c, d } => ("PiShape", vec![*a, *b, *c, *d]),
        Mf::Ramp { start, end } => ("Ramp", vec![*start, *end]),
        Mf::Concave { inflection, end } => ("Concave", vec![*inflection, *end]),
        Mf::Cosine { center, width } => ("Cosine", vec![*center, *width]),
        Mf::Spike { center, width } => ("Spike", vec![*center, *width]),
        Mf::Binary { start, direction } => ("Binary", vec![*start, *direction]),
        Mf::Arc { start, end } => ("Arc", vec![*start, *end]),
        Mf::SemiEllipse { start, end } => ("SemiEllipse", vec![*start, *end]),
        // fuzzylite has no singleton for Mamdani outputs: a one-point Discrete is the same set.
        Mf::Singleton { value } => ("Discrete", vec![*value, 1.0]),
        Mf::Points(points) => (
            "Discrete",
            points.iter().flat_map(|&(x, y)| [x, y]).collect(),
        ),
    }
}

pub(crate) fn parse_defuzzifier(text: &str) -> Result<(Defuzzifier, Option<String>), String> {
    let mut parts = text.split_whitespace();
    let name = parts.next().unwrap_or("");
    let arg = parts.next();
    let resolution = match arg {
        Some(r) => r
            .parse::<usize>()
            .map_err(|_| format!("resolution '{r}' is not a whole number"))?,
        None => DEFAULT_RESOLUTION,
    };
    let note = arg.is_none().then(|| {
        format!(
            "{name} without a resolution: {DEFAULT_RESOLUTION}, as fuzzylite 7 and later read it"
        )
    });
    let d = match name {
        "Centroid" => Defuzzifier::Centroid { resolution },
        "Bisector" => Defuzzifier::Bisector { resolution },
        "MeanOfMaximum" => Defuzzifier::MeanOfMaximum { resolution },
        "SmallestOfMaximum" => Defuzzifier::SmallestOfMaximum { resolution },
        "LargestOfMaximum" => Defuzzifier::LargestOfMaximum { resolution },
        "WeightedAverage" => return Ok((Defuzzifier::WeightedAverage, None)),
        "WeightedSum" => return Ok((Defuzzifier::WeightedSum, None)),
        other => return Err(format!("unknown defuzzifier '{other}'")),
    };
    Ok((d, note))
}

fn range(value: &str) -> Result<Universe, String> {
    let v: Vec<f64> = value
        .split_whitespace()
        .map(parse_num)
        .collect::<Option<_>>()
        .ok_or_else(|| format!("range '{value}' is not two numbers"))?;
    match v.as_slice() {
        [min, max] => super::universe(*min, *max),
        _ => Err(format!("range '{value}' is not two numbers")),
    }
}

fn boolean(value: &str) -> Result<bool, String> {
    match value {
        "true" => Ok(true),
        "false" => Ok(false),
        other => Err(format!("'{other}' is not true or false")),
    }
}

#[derive(PartialEq)]
enum Section {
    None,
    Engine,
    Input,
    Output,
    Rules,
}

/// Reads an FLL text.
///
/// # Errors
/// A line that is not FLL, or a construct the engine does not have, with its line.
pub fn import(text: &str, file: &Path) -> Result<Import, LoadError> {
    let mut system = System {
        name: String::new(),
        description: String::new(),
        operators: Operators::default(),
        inputs: Vec::new(),
        outputs: Vec::new(),
        rules: Vec::new(),
        properties: None,
    };
    let mut notes = Vec::new();
    let mut section = Section::None;
    // Each rule with its line number and the line as written (for the column of an error).
    let mut rule_lines: Vec<(usize, &str, String)> = Vec::new();
    let mut block_ops: Option<(usize, Operators)> = None;
    let mut current_ops = Operators::default();
    let mut aggregation: Option<(usize, crate::operators::Aggregation)> = None;
    for (k, raw) in text.lines().enumerate() {
        let line_no = k + 1;
        let err = |m: String| syntax(file, line_no, m);
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let (key, value) = line
            .split_once(':')
            .ok_or_else(|| err(format!("expected 'key: value', found '{line}'")))?;
        let (key, value) = (key.trim(), value.trim());
        match key {
            "Engine" => {
                section = Section::Engine;
                system.name = value.to_string();
                continue;
            }
            "InputVariable" => {
                section = Section::Input;
                system.inputs.push(InputVariable {
                    name: value.to_string(),
                    unit: String::new(),
                    universe: Universe { min: 0.0, max: 1.0 },
                    terms: Vec::new(),
                });
                continue;
            }
            "OutputVariable" => {
                section = Section::Output;
                system.outputs.push(OutputVariable {
                    name: value.to_string(),
                    unit: String::new(),
                    universe: Universe { min: 0.0, max: 1.0 },
                    terms: Vec::new(),
                    defuzzifier: Defuzzifier::Centroid {
                        resolution: DEFAULT_RESOLUTION,
                    },
                    default: None,
                    semantics: Semantics::Fuzzylite,
                    lock_range: false,
                });
                continue;
            }
            "RuleBlock" => {
                if let Some((first, ops)) = block_ops {
                    if ops != current_ops {
                        return Err(err(format!("a second rule block with other operators than the block of line {first}: one set of operators per system is supported")));
                    }
                }
                block_ops.get_or_insert((line_no, current_ops));
                section = Section::Rules;
                continue;
            }
            _ => {}
        }
        match (&section, key) {
            (_, "description") => {
                if section == Section::Engine {
                    system.description = value.to_string();
                }
            }
            (_, "enabled") => {
                if !boolean(value).map_err(err)? {
                    return Err(err(
                        "disabled (enabled: false) variables and rule blocks are not supported"
                            .into(),
                    ));
                }
            }
            (Section::Input | Section::Output, "range") => {
                let u = range(value).map_err(err)?;
                match section {
                    Section::Input => system.inputs.last_mut().map(|v| v.universe = u),
                    _ => system.outputs.last_mut().map(|v| v.universe = u),
                };
            }
            (Section::Input, "lock-range") => {
                boolean(value).map_err(err)?;
                // Inputs are always clamped to their range here (and reported as clamped).
            }
            (Section::Output, "lock-range") => {
                let b = boolean(value).map_err(err)?;
                if let Some(o) = system.outputs.last_mut() {
                    o.lock_range = b;
                }
            }
            (Section::Input | Section::Output, "term") => {
                let mut parts = value.split_whitespace();
                let name = parts
                    .next()
                    .ok_or_else(|| err("a term needs a name".into()))?
                    .to_string();
                let kind = parts
                    .next()
                    .ok_or_else(|| err(format!("term '{name}' needs a type")))?;
                let params: Vec<f64> = parts
                    .map(|p| {
                        parse_num(p)
                            .ok_or_else(|| err(format!("term '{name}': '{p}' is not a number")))
                    })
                    .collect::<Result<_, _>>()?;
                let mf = parse_term(kind, &params)
                    .and_then(|mf| mf.check_finite().map(|()| mf))
                    .map_err(|m| err(format!("term '{name}': {m}")))?;
                let term = Term { name, mf };
                match section {
                    Section::Input => system.inputs.last_mut().map(|v| v.terms.push(term)),
                    _ => system.outputs.last_mut().map(|v| v.terms.push(term)),
                };
            }
            (Section::Output, "aggregation") => {
                let a = lookup(&AGGREGATIONS, value).ok_or_else(|| err(format!("aggregation '{value}' is not supported (supported: Maximum, AlgebraicSum, BoundedSum, UnboundedSum)")))?;
                if let Some((first, prev)) = aggregation {
                    if prev != a {
                        return Err(err(format!("aggregation {value} differs from the one of line {first}: one aggregation per system is supported")));
                    }
                }
                aggregation = Some((line_no, a));
                system.operators.aggregation = a;
            }
            (Section::Output, "defuzzifier") => {
                let (d, note) = parse_defuzzifier(value).map_err(err)?;
                if let Some(n) = note {
                    notes.push(format!("line {line_no}: {n}"));
                }
                if let Some(o) = system.outputs.last_mut() {
                    o.defuzzifier = d;
                }
            }
            (Section::Output, "default") => {
                let v = parse_num(value)
                    .ok_or_else(|| err(format!("default '{value}' is not a number")))?;
                if v.is_infinite() {
                    return Err(err(format!(
                        "default '{value}' is not a finite number (nan means none)"
                    )));
                }
                if let Some(o) = system.outputs.last_mut() {
                    o.default = if v.is_nan() { None } else { Some(v) };
                }
            }
            (Section::Output, "lock-previous" | "lock-valid") => {
                if boolean(value).map_err(err)? {
                    return Err(err(format!("{key}: true is not supported")));
                }
            }
            (Section::Rules, "conjunction") => {
                if value != "none" {
                    current_ops.and = lookup(&T_NORMS, value)
                        .ok_or_else(|| err(format!("conjunction '{value}' is not supported")))?;
                }
            }
            (Section::Rules, "disjunction") => {
                if value != "none" {
                    current_ops.or = lookup(&S_NORMS, value)
                        .ok_or_else(|| err(format!("disjunction '{value}' is not supported")))?;
                }
            }
            (Section::Rules, "implication") => {
                if value != "none" {
                    current_ops.implication = lookup(&IMPLICATIONS, value).ok_or_else(|| err(format!("implication '{value}' is not supported (supported: Minimum, AlgebraicProduct)")))?;
                }
            }
            (Section::Rules, "activation") => {
                if !value.is_empty() && value != "General" && value != "none" {
                    return Err(err(format!(
                        "activation '{value}' is not supported (only General)"
                    )));
                }
            }
            (Section::Rules, "rule") => rule_lines.push((line_no, raw, value.to_string())),
            (_, other) => return Err(err(format!("unexpected '{other}' here"))),
        }
    }
    system.operators.activation_threshold = FUZZYLITE_EPSILON;
    system.operators.and = current_ops.and;
    system.operators.or = current_ops.or;
    system.operators.implication = current_ops.implication;
    for (line_no, raw, text) in rule_lines {
        let rule = parse_rule(&text, &system).map_err(|e| {
            let column = column_in(raw, &text, e.at);
            syntax_at(file, line_no, column, format!("rule: {}", e.message))
        })?;
        system.rules.push(RuleItem::Rule(rule));
    }
    Ok(Import { system, notes })
}

/// Writes `system` as FLL, every resolution explicit.
///
/// # Errors
/// A rule whose condition has no FLL form (a hedge over a compound condition).
pub fn export(system: &System) -> Result<String, ExportError> {
    let fail = |message: String| ExportError {
        format: "FLL",
        message,
    };
    let mut s = format!("Engine: {}\n", system.name);
    if !system.description.is_empty() {
        s.push_str(&format!(
            "  description: {}\n",
            system.description.replace('\n', " ")
        ));
    }
    let terms = |s: &mut String, terms: &[Term]| {
        for t in terms {
            let (kind, params) = term_text(&t.mf);
            let p: Vec<String> = params.into_iter().map(num).collect();
            s.push_str(&format!("  term: {} {kind} {}\n", t.name, p.join(" ")));
        }
    };
    for v in &system.inputs {
        s.push_str(&format!(
            "InputVariable: {}\n  enabled: true\n  range: {} {}\n  lock-range: false\n",
            v.name,
            num(v.universe.min),
            num(v.universe.max)
        ));
        terms(&mut s, &v.terms);
    }
    let agg = name_of(&AGGREGATIONS, system.operators.aggregation).unwrap_or("Maximum");
    for o in &system.outputs {
        let d = match o.defuzzifier {
            Defuzzifier::Centroid { resolution } => format!("Centroid {resolution}"),
            Defuzzifier::Bisector { resolution } => format!("Bisector {resolution}"),
            Defuzzifier::MeanOfMaximum { resolution } => format!("MeanOfMaximum {resolution}"),
            Defuzzifier::SmallestOfMaximum { resolution } => {
                format!("SmallestOfMaximum {resolution}")
            }
            Defuzzifier::LargestOfMaximum { resolution } => {
                format!("LargestOfMaximum {resolution}")
            }
            Defuzzifier::WeightedAverage => "WeightedAverage".into(),
            Defuzzifier::WeightedSum => "WeightedSum".into(),
        };
        s.push_str(&format!(
            "OutputVariable: {}\n  enabled: true\n  range: {} {}\n  lock-range: {}\n  aggregation: {agg}\n  defuzzifier: {d}\n  default: {}\n  lock-previous: false\n",
            o.name,
            num(o.universe.min),
            num(o.universe.max),
            o.lock_range,
            o.default.map_or_else(|| "nan".to_string(), num)
        ));
        terms(&mut s, &o.terms);
    }
    let ops = system.operators;
    s.push_str(&format!(
        "RuleBlock: \n  enabled: true\n  conjunction: {}\n  disjunction: {}\n  implication: {}\n  activation: General\n",
        name_of(&T_NORMS, ops.and).unwrap_or("Minimum"),
        name_of(&S_NORMS, ops.or).unwrap_or("Maximum"),
        name_of(&IMPLICATIONS, ops.implication).unwrap_or("Minimum"),
    ));
    for rule in &system.rules {
        let mut write = |antecedent: String, then: &[(String, String)], weight: f64| {
            let cons: Vec<String> = then.iter().map(|(o, t)| format!("{o} is {t}")).collect();
            let w = if weight == 1.0 {
                String::new()
            } else {
                format!(" with {}", num(weight))
            };
            s.push_str(&format!(
                "  rule: if {antecedent} then {}{w}\n",
                cons.join(" and ")
            ));
        };
        match rule {
            RuleItem::Rule(r) => write(
                write_antecedent(&r.antecedent, true).map_err(fail)?,
                &r.then,
                r.weight,
            ),
            RuleItem::Table(t) => {
                for (row, cells) in &t.cells {
                    for (col, cell) in t.header.iter().zip(cells) {
                        if cell != EMPTY_CELL {
                            write(
                                format!("{} is {row} and {} is {col}", t.rows, t.columns),
                                &[(t.output.clone(), cell.clone())],
                                t.weight,
                            );
                        }
                    }
                }
            }
        }
    }
    Ok(s)
}
