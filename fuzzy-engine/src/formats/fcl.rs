//! IEC 61131-7 Fuzzy Control Language (FCL): `FUNCTION_BLOCK` with `VAR_INPUT`, `VAR_OUTPUT`,
//! `FUZZIFY`, `DEFUZZIFY` and `RULEBLOCK` blocks of `;`-terminated statements.
//!
//! FCL has no resolution: integral defuzzifiers get fuzzylite 6's default (100), noted. Terms
//! are read in both the standard's point form `(x, mu) (x, mu) ...` and fuzzylite's
//! `Type p1 p2 ...` form; a single number (the standard's singleton, `TERM LOW := 0.25;`) is
//! a Takagi-Sugeno `Constant`, and `METHOD : COGS` a weighted average over the fired rules,
//! as fuzzylite reads them.

use std::path::Path;

use super::fll::{parse_term, DEFAULT_RESOLUTION};
use super::rules::{column_in, parse_rule};
use super::{lookup, parse_num, syntax, syntax_at, Import};
use crate::error::LoadError;
use crate::membership::MembershipFunction as Mf;
use crate::operators::{Aggregation, Implication, Operators, SNorm, TNorm};
use crate::system::{
    Defuzzifier, InputVariable, OutputVariable, RuleItem, Semantics, System, Term, Universe,
};

const AND: [(&str, TNorm); 7] = [
    ("MIN", TNorm::Minimum),
    ("PROD", TNorm::AlgebraicProduct),
    ("BDIF", TNorm::BoundedDifference),
    ("DPROD", TNorm::DrasticProduct),
    ("EPROD", TNorm::EinsteinProduct),
    ("HPROD", TNorm::HamacherProduct),
    ("NMIN", TNorm::NilpotentMinimum),
];
const OR: [(&str, SNorm); 7] = [
    ("MAX", SNorm::Maximum),
    ("ASUM", SNorm::ProbabilisticSum),
    ("BSUM", SNorm::BoundedSum),
    ("DSUM", SNorm::DrasticSum),
    ("ESUM", SNorm::EinsteinSum),
    ("HSUM", SNorm::HamacherSum),
    ("NMAX", SNorm::NilpotentMaximum),
];
/// Aggregations by their FCL names, fuzzylite's included (`ESUM` for EinsteinSum, ...).
const ACCU: [(&str, Aggregation); 9] = [
    ("MAX", Aggregation::Maximum),
    ("ASUM", Aggregation::ProbabilisticSum),
    ("BSUM", Aggregation::BoundedSum),
    ("SUM", Aggregation::Sum),
    ("ESUM", Aggregation::EinsteinSum),
    ("HSUM", Aggregation::HamacherSum),
    ("DSUM", Aggregation::DrasticSum),
    ("NMAX", Aggregation::NilpotentMaximum),
    ("NSUM", Aggregation::NormalizedSum),
];
const ACT: [(&str, Implication); 7] = [
    ("MIN", Implication::Minimum),
    ("PROD", Implication::Product),
    ("BDIF", Implication::BoundedDifference),
    ("DPROD", Implication::DrasticProduct),
    ("EPROD", Implication::EinsteinProduct),
    ("HPROD", Implication::HamacherProduct),
    ("NMIN", Implication::NilpotentMinimum),
];

enum Block {
    Top,
    Inputs,
    Outputs,
    Fuzzify(usize),
    Defuzzify(usize),
    Rules,
}

fn term_body(body: &str) -> Result<Mf, String> {
    let body = body.trim();
    if body.starts_with('(') {
        let mut points = Vec::new();
        for pair in body.split(')').map(str::trim).filter(|p| !p.is_empty()) {
            let inner = pair.trim_start_matches('(');
            let (x, y) = inner
                .split_once(',')
                .ok_or_else(|| format!("point '{pair})' is not (x, mu)"))?;
            let (x, y) = (
                parse_num(x).ok_or("x is not a number")?,
                parse_num(y).ok_or("mu is not a number")?,
            );
            points.push((x, y));
        }
        return Ok(Mf::Points(points));
    }
    if let Some(v) = parse_num(body) {
        return Ok(Mf::Constant { value: v });
    }
    if let Some(formula) = body.strip_prefix("Function ") {
        // fuzzylite writes a formula term as its FLL line: the rest is the formula.
        return Ok(Mf::Function {
            formula: formula.trim().to_string(),
        });
    }
    let mut parts = body.split_whitespace();
    let kind = parts.next().ok_or("empty term")?;
    let params: Vec<f64> = parts
        .map(|p| parse_num(p).ok_or_else(|| format!("'{p}' is not a number")))
        .collect::<Result<_, _>>()?;
    parse_term(kind, &params)
}

/// Reads an FCL text.
///
/// # Errors
/// A statement that is not FCL, or a construct the engine does not have, with its line.
pub fn import(text: &str, file: &Path) -> Result<Import, LoadError> {
    let mut system = System {
        name: String::new(),
        description: String::new(),
        operators: Operators::default(),
        inputs: Vec::new(),
        outputs: Vec::new(),
        rules: Vec::new(),
        activation: crate::operators::Activation::General,
        blocks: Vec::new(),
        properties: None,
        allow_unused: true,
    };
    let mut notes = Vec::new();
    let mut block = Block::Top;
    let mut rules: Vec<(usize, String)> = Vec::new();
    // Statements end with ';'; keep each one's first line for messages.
    let mut statements: Vec<(usize, String)> = Vec::new();
    let mut pending = String::new();
    let mut start = 0;
    for (k, raw) in text.lines().enumerate() {
        let line = raw.split("//").next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        if pending.is_empty() {
            start = k + 1;
        }
        let words: Vec<&str> = line.split_whitespace().collect();
        let keyword = words
            .first()
            .map(|w| w.to_ascii_uppercase())
            .unwrap_or_default();
        let is_block_word = [
            "FUNCTION_BLOCK",
            "END_FUNCTION_BLOCK",
            "VAR_INPUT",
            "VAR_OUTPUT",
            "END_VAR",
            "FUZZIFY",
            "END_FUZZIFY",
            "DEFUZZIFY",
            "END_DEFUZZIFY",
            "RULEBLOCK",
            "END_RULEBLOCK",
        ]
        .contains(&keyword.as_str());
        if is_block_word && pending.is_empty() {
            statements.push((k + 1, line.to_string()));
            continue;
        }
        // fuzzylite writes one rule a line without the standard's ';'.
        if keyword == "RULE" && pending.is_empty() {
            statements.push((k + 1, line.trim_end_matches(';').trim().to_string()));
            continue;
        }
        pending.push(' ');
        pending.push_str(line);
        while let Some(end) = pending.find(';') {
            let stmt = pending[..end].trim().to_string();
            statements.push((start, stmt));
            pending = pending[end + 1..].to_string();
            start = k + 1;
        }
    }
    if !pending.trim().is_empty() {
        return Err(syntax(
            file,
            start,
            format!("statement without ';': '{}'", pending.trim()),
        ));
    }
    let lines: Vec<&str> = text.lines().collect();
    // Where a statement's line begins its text: an item read from it is located there.
    let column_of = |line_no: usize| {
        lines
            .get(line_no.wrapping_sub(1))
            .map_or(1, |raw| super::text_column(raw))
    };
    let mut positions = super::Positions::default();
    for (line_no, stmt) in statements {
        let err = |m: String| syntax(file, line_no, m);
        let words: Vec<&str> = stmt.split_whitespace().collect();
        let head = words
            .first()
            .map(|w| w.to_ascii_uppercase())
            .unwrap_or_default();
        let rest = |n: usize| words.get(n).copied().unwrap_or("").to_string();
        match head.as_str() {
            "FUNCTION_BLOCK" => system.name = rest(1),
            "END_FUNCTION_BLOCK" => {}
            "VAR_INPUT" => block = Block::Inputs,
            "VAR_OUTPUT" => block = Block::Outputs,
            "END_VAR" | "END_FUZZIFY" | "END_DEFUZZIFY" | "END_RULEBLOCK" => block = Block::Top,
            "FUZZIFY" => {
                let i = system
                    .inputs
                    .iter()
                    .position(|v| v.name == rest(1))
                    .ok_or_else(|| {
                        err(format!("FUZZIFY {}: not declared in VAR_INPUT", rest(1)))
                    })?;
                block = Block::Fuzzify(i);
            }
            "DEFUZZIFY" => {
                let o = system
                    .outputs
                    .iter()
                    .position(|v| v.name == rest(1))
                    .ok_or_else(|| {
                        err(format!("DEFUZZIFY {}: not declared in VAR_OUTPUT", rest(1)))
                    })?;
                block = Block::Defuzzify(o);
            }
            "RULEBLOCK" => block = Block::Rules,
            _ => match block {
                Block::Inputs | Block::Outputs => {
                    let (name, ty) = stmt
                        .split_once(':')
                        .ok_or_else(|| err(format!("expected 'name: REAL', found '{stmt}'")))?;
                    if !ty.trim().eq_ignore_ascii_case("REAL") {
                        return Err(err(format!(
                            "variable type '{}' is not supported (only REAL)",
                            ty.trim()
                        )));
                    }
                    let name = name.trim().to_string();
                    let (field, index) = if matches!(block, Block::Inputs) {
                        ("inputs", system.inputs.len())
                    } else {
                        ("outputs", system.outputs.len())
                    };
                    positions.variable(field, index, (line_no, column_of(line_no)));
                    if matches!(block, Block::Inputs) {
                        system.inputs.push(InputVariable {
                            name,
                            unit: String::new(),
                            universe: Universe { min: 0.0, max: 1.0 },
                            terms: Vec::new(),
                            lock_range: true,
                            enabled: true,
                        });
                    } else {
                        system.outputs.push(OutputVariable {
                            name,
                            unit: String::new(),
                            universe: Universe { min: 0.0, max: 1.0 },
                            terms: Vec::new(),
                            defuzzifier: Defuzzifier::Centroid {
                                resolution: DEFAULT_RESOLUTION,
                            },
                            default: None,
                            semantics: Semantics::Fuzzylite,
                            lock_range: false,
                            lock_previous: false,
                            aggregation: None,
                            weighting: crate::system::Weighting::Auto,
                            enabled: true,
                        });
                    }
                }
                Block::Fuzzify(i) | Block::Defuzzify(i) => {
                    let input = matches!(block, Block::Fuzzify(_));
                    if head == "RANGE" {
                        let body = stmt
                            .split_once(":=")
                            .map(|(_, b)| b)
                            .ok_or_else(|| err("RANGE needs ':='".into()))?;
                        let inner = body.trim().trim_start_matches('(').trim_end_matches(')');
                        let (a, b) = inner
                            .split_once("..")
                            .ok_or_else(|| err(format!("RANGE '{body}' is not (min .. max)")))?;
                        let u = super::universe(
                            parse_num(a).ok_or_else(|| err(format!("'{a}' is not a number")))?,
                            parse_num(b).ok_or_else(|| err(format!("'{b}' is not a number")))?,
                        )
                        .map_err(|m| err(format!("RANGE: {m}")))?;
                        if input {
                            system.inputs[i].universe = u;
                        } else {
                            system.outputs[i].universe = u;
                        }
                    } else if head == "TERM" {
                        let (lhs, body) = stmt
                            .split_once(":=")
                            .ok_or_else(|| err("TERM needs ':='".into()))?;
                        let name = lhs
                            .split_whitespace()
                            .nth(1)
                            .ok_or_else(|| err("TERM needs a name".into()))?
                            .to_string();
                        let mf = term_body(body)
                            .and_then(|mf| mf.check_finite().map(|()| mf))
                            .map_err(|m| err(format!("TERM {name}: {m}")))?;
                        let t = Term { name, mf };
                        let (field, terms) = if input {
                            ("inputs", &mut system.inputs[i].terms)
                        } else {
                            ("outputs", &mut system.outputs[i].terms)
                        };
                        positions.term(field, (i, terms.len()), (line_no, column_of(line_no)));
                        terms.push(t);
                    } else if !input && head == "METHOD" {
                        let m = stmt
                            .split_once(':')
                            .map(|(_, m)| m.trim().to_ascii_uppercase())
                            .unwrap_or_default();
                        let r = DEFAULT_RESOLUTION;
                        system.outputs[i].defuzzifier = match m.as_str() {
                            "COG" => Defuzzifier::Centroid { resolution: r },
                            "COA" => Defuzzifier::Bisector { resolution: r },
                            "MM" => Defuzzifier::MeanOfMaximum { resolution: r },
                            "LM" => Defuzzifier::SmallestOfMaximum { resolution: r },
                            "RM" => Defuzzifier::LargestOfMaximum { resolution: r },
                            "COGS" => Defuzzifier::WeightedAverage,
                            other => return Err(err(format!("METHOD {other} is not supported"))),
                        };
                        if system.outputs[i].defuzzifier.resolution().is_some() {
                            notes.push(format!(
                                "line {line_no}: FCL has no resolution: {r}, fuzzylite's default"
                            ));
                        }
                    } else if !input && head == "ACCU" {
                        let m = stmt
                            .split_once(':')
                            .map(|(_, m)| m.trim().to_ascii_uppercase())
                            .unwrap_or_default();
                        let a = lookup(&ACCU, &m)
                            .ok_or_else(|| err(format!("ACCU {m} is not supported")))?;
                        system.outputs[i].aggregation = Some(a);
                    } else if !input && head == "DEFAULT" {
                        let v = stmt.split_once(":=").map(|(_, v)| v.trim()).unwrap_or("");
                        let v = v.split('|').next().unwrap_or("").trim();
                        let value = parse_num(v)
                            .ok_or_else(|| err(format!("DEFAULT '{v}' is not a number")))?;
                        if value.is_infinite() {
                            return Err(err(format!(
                                "DEFAULT '{v}' is not a finite number (NAN means none)"
                            )));
                        }
                        // NAN is a declared default, as in FLL: the output is then NaN.
                        system.outputs[i].default = Some(value);
                    } else if !input && head == "LOCK" {
                        system.outputs[i].lock_range = stmt.to_ascii_uppercase().contains("RANGE");
                    } else {
                        return Err(err(format!(
                            "'{stmt}' is not supported in {}",
                            if input { "FUZZIFY" } else { "DEFUZZIFY" }
                        )));
                    }
                }
                Block::Rules => {
                    let value = stmt
                        .split_once(':')
                        .map(|(_, v)| v.trim().to_ascii_uppercase())
                        .unwrap_or_default();
                    match head.as_str() {
                        "AND" => {
                            system.operators.and = lookup(&AND, &value)
                                .ok_or_else(|| err(format!("AND {value} is not supported")))?
                        }
                        "OR" => {
                            system.operators.or = lookup(&OR, &value)
                                .ok_or_else(|| err(format!("OR {value} is not supported")))?
                        }
                        "ACT" => {
                            system.operators.implication = lookup(&ACT, &value)
                                .ok_or_else(|| err(format!("ACT {value} is not supported")))?
                        }
                        "RULE" => {
                            let body = stmt
                                .split_once(':')
                                .map(|(_, b)| b.trim())
                                .ok_or_else(|| err("RULE needs ':'".into()))?;
                            rules.push((line_no, body.to_string()));
                        }
                        other => {
                            return Err(err(format!("'{other}' is not supported in RULEBLOCK")))
                        }
                    }
                }
                Block::Top => return Err(err(format!("'{stmt}' outside a block"))),
            },
        }
    }
    // The FCL files of this field come from fuzzylite: its rule-trigger epsilon applies.
    system.operators.activation_threshold = super::fll::FUZZYLITE_EPSILON;
    for (line_no, body) in rules {
        let rule = parse_rule(&body, &system).map_err(|e| {
            let raw = lines.get(line_no - 1).copied().unwrap_or("");
            let column = column_in(raw, &body, e.at);
            syntax_at(file, line_no, column, format!("RULE: {}", e.message))
        })?;
        positions.rule(system.rules.len(), (line_no, column_of(line_no)));
        system.rules.push(RuleItem::Rule(rule));
    }
    Ok(Import {
        system,
        notes,
        positions,
    })
}
