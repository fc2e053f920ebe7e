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
use crate::operators::{Activation, Comparison, Operators};
use crate::span::Seg;
use crate::system::{
    Defuzzifier, InputVariable, OutputVariable, RuleBlock, RuleItem, Semantics, System, Term,
    Universe, Weighting, EMPTY_CELL,
};

/// fuzzylite triggers a rule only when its activation exceeds this (its `macheps`).
pub const FUZZYLITE_EPSILON: f64 = 1e-6;

/// fuzzylite 6.0 (Debian's `fuzzylite`) reads a bare integral defuzzifier name with this
/// resolution (fuzzylite 7 and later read 1000).
pub const DEFAULT_RESOLUTION: usize = 100;

/// Parses `TYPE p1 p2 ...` (fuzzylite term syntax) into a membership function; a shape's
/// optional last parameter is its height, as fuzzylite reads it.
pub(crate) fn parse_term(kind: &str, params: &[f64]) -> Result<Mf, String> {
    let height = std::cell::Cell::new(None);
    let need = |n: usize| -> Result<&[f64], String> {
        match params.len() {
            k if k == n => Ok(params),
            k if k == n + 1 => {
                height.set(Some(params[n]));
                Ok(&params[..n])
            }
            k => Err(format!(
                "{kind} takes {n} parameters (and a height), got {k}"
            )),
        }
    };
    let shape = parse_shape(kind, params, &need, &height)?;
    Ok(match height.get() {
        Some(h) if h != 1.0 => Mf::Scaled {
            height: h,
            shape: Box::new(shape),
        },
        _ => shape,
    })
}

fn parse_shape<'p>(
    kind: &str,
    params: &'p [f64],
    need: &dyn Fn(usize) -> Result<&'p [f64], String>,
    height: &std::cell::Cell<Option<f64>>,
) -> Result<Mf, String> {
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
            // As written: fuzzylite reads a Rectangle whose start lies past its end as empty.
            Mf::Rectangle {
                start: p[0],
                end: p[1],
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
            // An odd count: the last value is the height.
            let pairs = if params.len() % 2 == 1 {
                height.set(params.last().copied());
                &params[..params.len() - 1]
            } else {
                params
            };
            Mf::Points(pairs.chunks(2).map(|c| (c[0], c[1])).collect())
        }
        "Constant" => match params {
            [v] => Mf::Constant { value: *v },
            _ => return Err(format!("Constant takes 1 parameter, got {}", params.len())),
        },
        "Linear" => Mf::Linear {
            coefficients: params.to_vec(),
        },
        "Function" => {
            return Err("a Function term is written with its formula".into());
        }
        other => return Err(format!("unknown term type '{other}'")),
    })
}

/// The fuzzylite name and parameters of a membership function.
pub(crate) fn term_text(mf: &Mf) -> (&'static str, Vec<f64>) {
    match mf {
        Mf::Constant { value } => ("Constant", vec![*value]),
        Mf::Linear { coefficients } => ("Linear", coefficients.clone()),
        Mf::Function { .. } => ("Function", Vec::new()),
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
        Mf::Scaled { height, shape } => {
            let (kind, mut p) = term_text(shape);
            p.push(*height);
            (kind, p)
        }
    }
}

pub(crate) fn parse_defuzzifier(text: &str) -> Result<(Defuzzifier, Option<String>), String> {
    let mut parts = text.split_whitespace();
    let name = parts.next().unwrap_or("");
    let arg = parts.next();
    // The weighted defuzzifiers' optional argument is their type, not a resolution.
    match name {
        "WeightedAverage" => return Ok((Defuzzifier::WeightedAverage, None)),
        "WeightedSum" => return Ok((Defuzzifier::WeightedSum, None)),
        _ => {}
    }
    let resolution = match arg {
        Some(r) => r
            .parse::<usize>()
            .map_err(|_| format!("resolution '{r}' is not a whole number"))?,
        None => DEFAULT_RESOLUTION,
    };
    let note = arg.is_none().then(|| {
        format!(
            "{name} without a resolution: {DEFAULT_RESOLUTION}, as fuzzylite 6 reads it (fuzzylite 7 and later read 1000)"
        )
    });
    let d = match name {
        "Centroid" => Defuzzifier::Centroid { resolution },
        "Bisector" => Defuzzifier::Bisector { resolution },
        "MeanOfMaximum" => Defuzzifier::MeanOfMaximum { resolution },
        "SmallestOfMaximum" => Defuzzifier::SmallestOfMaximum { resolution },
        "LargestOfMaximum" => Defuzzifier::LargestOfMaximum { resolution },
        // The optional type (Automatic, TakagiSugeno, Tsukamoto) is inferred per rule as
        // fuzzylite's Automatic does.
        "WeightedAverage" => return Ok((Defuzzifier::WeightedAverage, None)),
        "WeightedSum" => return Ok((Defuzzifier::WeightedSum, None)),
        other => return Err(format!("unknown defuzzifier '{other}'")),
    };
    Ok((d, note))
}

/// Parses fuzzylite's `activation:` value (`General`, `First 1 0.0`, `Highest 2`,
/// `Threshold >= 0.5`, ...), with fuzzylite's defaults for missing parameters.
pub(crate) fn parse_activation(value: &str) -> Result<Activation, String> {
    let mut parts = value.split_whitespace();
    let name = parts.next().unwrap_or("General");
    let args: Vec<&str> = parts.collect();
    let count = |i: usize| -> Result<usize, String> {
        args.get(i).map_or(Ok(1), |a| {
            parse_num(a)
                .filter(|v| v.is_finite() && *v >= 0.0)
                .map(|v| v as usize)
                .ok_or_else(|| format!("activation {name}: '{a}' is not a number of rules"))
        })
    };
    let number = |i: usize| -> Result<f64, String> {
        args.get(i).map_or(Ok(0.0), |a| {
            parse_num(a)
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("activation {name}: '{a}' is not a number"))
        })
    };
    Ok(match name {
        "General" | "none" => Activation::General,
        "First" => Activation::First {
            rules: count(0)?,
            threshold: number(1)?,
        },
        "Last" => Activation::Last {
            rules: count(0)?,
            threshold: number(1)?,
        },
        "Highest" => Activation::Highest { rules: count(0)? },
        "Lowest" => Activation::Lowest { rules: count(0)? },
        "Proportional" => Activation::Proportional,
        "Threshold" => {
            let comparison = match args.first() {
                None => Comparison::GreaterThanOrEqualTo,
                Some(c) => Comparison::ALL
                    .into_iter()
                    .find(|k| k.symbol() == *c)
                    .ok_or_else(|| format!("activation Threshold: unknown comparison '{c}'"))?,
            };
            Activation::Threshold {
                comparison,
                value: number(1)?,
            }
        }
        other => return Err(format!("unknown activation method '{other}'")),
    })
}

/// The FLL text of an activation method.
pub(crate) fn activation_text(a: Activation) -> String {
    match a {
        Activation::General => "General".into(),
        Activation::First { rules, threshold } => format!("First {rules} {}", num(threshold)),
        Activation::Last { rules, threshold } => format!("Last {rules} {}", num(threshold)),
        Activation::Highest { rules } => format!("Highest {rules}"),
        Activation::Lowest { rules } => format!("Lowest {rules}"),
        Activation::Proportional => "Proportional".into(),
        Activation::Threshold { comparison, value } => {
            format!("Threshold {} {}", comparison.symbol(), num(value))
        }
    }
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

/// A rule block as read: its name, operators, activation method, each rule with its line
/// number and the line as written, and whether it is enabled.
type BlockLines<'a> = (
    String,
    Operators,
    Activation,
    Vec<(usize, &'a str, String)>,
    bool,
);

#[derive(Clone, Copy, PartialEq)]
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
        activation: crate::operators::Activation::General,
        blocks: Vec::new(),
        properties: None,
        allow_unused: true,
    };
    let mut notes = Vec::new();
    let mut positions = super::Positions::default();
    let mut section = Section::None;
    // Each block: its name, operators, activation method and rules (each with its line
    // number and the line as written, for the column of an error).
    let mut blocks: Vec<BlockLines<'_>> = Vec::new();
    let mut first_aggregation = None;
    for (k, raw) in text.lines().enumerate() {
        let line_no = k + 1;
        // Where the line's text begins: an item read from it is located there.
        let column = super::text_column(raw);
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
                    // fuzzylite's default: an input is read as given.
                    lock_range: false,
                    enabled: true,
                });
                positions.variable("inputs", system.inputs.len() - 1, (line_no, column));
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
                    lock_previous: false,
                    aggregation: None,
                    weighting: crate::system::Weighting::Auto,
                    enabled: true,
                });
                positions.variable("outputs", system.outputs.len() - 1, (line_no, column));
                continue;
            }
            "RuleBlock" => {
                blocks.push((
                    value.to_string(),
                    Operators::default(),
                    Activation::General,
                    Vec::new(),
                    true,
                ));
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
                let on = boolean(value).map_err(err)?;
                match section {
                    Section::Input => {
                        if let Some(v) = system.inputs.last_mut() {
                            v.enabled = on;
                        }
                    }
                    Section::Output => {
                        if let Some(v) = system.outputs.last_mut() {
                            v.enabled = on;
                        }
                    }
                    Section::Rules => {
                        if let Some(b) = blocks.last_mut() {
                            b.4 = on;
                        }
                    }
                    Section::None | Section::Engine => {
                        return Err(err("'enabled' belongs to a variable or a rule block".into()))
                    }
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
                let b = boolean(value).map_err(err)?;
                if let Some(v) = system.inputs.last_mut() {
                    v.lock_range = b;
                }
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
                let mf = if kind == "Function" {
                    // The rest of the line is the formula (checked when the system is).
                    Mf::Function {
                        formula: parts.collect::<Vec<_>>().join(" "),
                    }
                } else {
                    let params: Vec<f64> = parts
                        .map(|p| {
                            parse_num(p)
                                .ok_or_else(|| err(format!("term '{name}': '{p}' is not a number")))
                        })
                        .collect::<Result<_, _>>()?;
                    parse_term(kind, &params)
                        .and_then(|mf| mf.check_finite().map(|()| mf))
                        .map_err(|m| err(format!("term '{name}': {m}")))?
                };
                let term = Term { name, mf };
                add_term(
                    &mut system,
                    &mut positions,
                    section,
                    term,
                    (line_no, column),
                );
            }
            (Section::Output, "aggregation") => {
                let a = lookup(&AGGREGATIONS, value).ok_or_else(|| {
                    let names: Vec<&str> = AGGREGATIONS.iter().map(|(n, _)| *n).collect();
                    err(format!(
                        "aggregation '{value}' is not supported (supported: {})",
                        names.join(", ")
                    ))
                })?;
                first_aggregation.get_or_insert(a);
                if let Some(o) = system.outputs.last_mut() {
                    o.aggregation = Some(a);
                }
            }
            (Section::Output, "defuzzifier") => {
                let (d, note) = parse_defuzzifier(value).map_err(err)?;
                if let Some(n) = note {
                    notes.push(format!("line {line_no}: {n}"));
                }
                if let Some(o) = system.outputs.last_mut() {
                    o.defuzzifier = d;
                    if matches!(d, Defuzzifier::WeightedAverage | Defuzzifier::WeightedSum) {
                        // fuzzylite's weighted defuzzifiers read each fired rule.
                        o.weighting = match value.split_whitespace().nth(1) {
                            Some("TakagiSugeno") => Weighting::TakagiSugeno,
                            Some("Tsukamoto") => Weighting::Tsukamoto,
                            _ => Weighting::PerRule,
                        };
                    }
                }
            }
            (Section::Output, "default") => {
                let v = parse_num(value)
                    .ok_or_else(|| err(format!("default '{value}' is not a number")))?;
                if v.is_infinite() {
                    return Err(err(format!(
                        "default '{value}' is not a finite number or nan"
                    )));
                }
                if let Some(o) = system.outputs.last_mut() {
                    // nan is a declared default: the output is NaN when no rule fires.
                    o.default = Some(v);
                }
            }
            (Section::Output, "lock-previous" | "lock-valid") => {
                let b = boolean(value).map_err(err)?;
                if let Some(o) = system.outputs.last_mut() {
                    o.lock_previous = b;
                }
            }
            (Section::Rules, "conjunction") => {
                if value != "none" {
                    let t = lookup(&T_NORMS, value)
                        .ok_or_else(|| err(format!("conjunction '{value}' is not supported")))?;
                    if let Some(b) = blocks.last_mut() {
                        b.1.and = t;
                    }
                }
            }
            (Section::Rules, "disjunction") => {
                if value != "none" {
                    let o = lookup(&S_NORMS, value)
                        .ok_or_else(|| err(format!("disjunction '{value}' is not supported")))?;
                    if let Some(b) = blocks.last_mut() {
                        b.1.or = o;
                    }
                }
            }
            (Section::Rules, "implication") => {
                if value != "none" {
                    let i = lookup(&IMPLICATIONS, value)
                        .ok_or_else(|| err(format!("implication '{value}' is not supported")))?;
                    if let Some(b) = blocks.last_mut() {
                        b.1.implication = i;
                    }
                }
            }
            (Section::Rules, "activation") => {
                let a = parse_activation(value).map_err(err)?;
                if let Some(b) = blocks.last_mut() {
                    b.2 = a;
                }
            }
            (Section::Rules, "rule") => {
                if let Some(b) = blocks.last_mut() {
                    b.3.push((line_no, raw, value.to_string()));
                }
            }
            (_, other) => return Err(err(format!("unexpected '{other}' here"))),
        }
    }
    system.operators.activation_threshold = FUZZYLITE_EPSILON;
    if let Some(a) = first_aggregation {
        system.operators.aggregation = a;
    }
    // An output without an aggregation has none in fuzzylite: a weighted defuzzifier does not
    // need one, and a chained rule then reads the plain sum of a term's degrees.
    for o in &mut system.outputs {
        if o.aggregation.is_none() && o.defuzzifier.resolution().is_none() {
            o.aggregation = Some(crate::operators::Aggregation::None);
        }
    }
    // A disabled block is never evaluated, so it may as well come last: the first enabled
    // block becomes the system's own rules (a disabled first block could not say so).
    blocks.sort_by_key(|b| !b.4);
    for (b, (name, ops, activation, lines, enabled)) in blocks.into_iter().enumerate() {
        let mut rules = Vec::new();
        // Where the block's rules go: the system's own rules, or the next of its blocks.
        let at = if b == 0 && enabled {
            vec![Seg::Field("rules")]
        } else {
            vec![
                Seg::Field("blocks"),
                Seg::Index(system.blocks.len()),
                Seg::Field("rules"),
            ]
        };
        for (line_no, raw, text) in lines {
            let rule = parse_rule(&text, &system).map_err(|e| {
                let column = column_in(raw, &text, e.at);
                syntax_at(file, line_no, column, format!("rule: {}", e.message))
            })?;
            let mut path = at.clone();
            path.push(Seg::Index(rules.len()));
            let column = super::text_column(raw);
            positions.record(path, line_no, column);
            rules.push(rule);
        }
        if b == 0 && enabled {
            system.operators.and = ops.and;
            system.operators.or = ops.or;
            system.operators.implication = ops.implication;
            system.activation = activation;
            system.rules = rules.into_iter().map(RuleItem::Rule).collect();
        } else {
            system.blocks.push(RuleBlock {
                name,
                and: Some(ops.and),
                or: Some(ops.or),
                implication: Some(ops.implication),
                activation,
                rules,
                enabled,
            });
        }
    }
    Ok(Import {
        system,
        notes,
        positions,
    })
}

/// Appends `term` to the variable of `section` read last, recording the line it was read at.
fn add_term(
    system: &mut System,
    positions: &mut super::Positions,
    section: Section,
    term: Term,
    (line_no, column): (usize, usize),
) {
    let (field, vars_len, terms) = match section {
        Section::Input => (
            "inputs",
            system.inputs.len(),
            system.inputs.last_mut().map(|v| &mut v.terms),
        ),
        _ => (
            "outputs",
            system.outputs.len(),
            system.outputs.last_mut().map(|v| &mut v.terms),
        ),
    };
    if let Some(terms) = terms {
        positions.term(field, (vars_len - 1, terms.len()), (line_no, column));
        terms.push(term);
    }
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
            if let Mf::Function { formula } = &t.mf {
                s.push_str(&format!("  term: {} Function {formula}\n", t.name));
                continue;
            }
            let (kind, params) = term_text(&t.mf);
            let p: Vec<String> = params.into_iter().map(num).collect();
            s.push_str(&format!("  term: {} {kind} {}\n", t.name, p.join(" ")));
        }
    };
    for v in &system.inputs {
        s.push_str(&format!(
            "InputVariable: {}\n  enabled: {}\n  range: {} {}\n  lock-range: {}\n",
            v.name,
            v.enabled,
            num(v.universe.min),
            num(v.universe.max),
            v.lock_range
        ));
        terms(&mut s, &v.terms);
    }
    for o in &system.outputs {
        if o.averages_peaks() {
            // fuzzylite reads WeightedAverage per fired rule: written as such, the file would
            // mean another system (park.ron's surface changes by up to its whole range).
            return Err(fail(format!(
                "output '{}' averages its terms' peaks over their aggregated activations (the \
                 paper's eq 3-5); fuzzylite's WeightedAverage averages per fired rule, so FLL \
                 cannot say it: give the output a Centroid defuzzifier, or Weighting PerRule",
                o.name
            )));
        }
        let agg = name_of(
            &AGGREGATIONS,
            o.aggregation.unwrap_or(system.operators.aggregation),
        )
        .unwrap_or("Maximum");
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
        let d = match o.weighting {
            Weighting::TakagiSugeno if d.starts_with("Weighted") => format!("{d} TakagiSugeno"),
            Weighting::Tsukamoto if d.starts_with("Weighted") => format!("{d} Tsukamoto"),
            _ => d,
        };
        s.push_str(&format!(
            "OutputVariable: {}\n  enabled: {}\n  range: {} {}\n  lock-range: {}\n  aggregation: {agg}\n  defuzzifier: {d}\n  default: {}\n  lock-previous: {}\n",
            o.name,
            o.enabled,
            num(o.universe.min),
            num(o.universe.max),
            o.lock_range,
            o.default
                .filter(|d| !d.is_nan())
                .map_or_else(|| "nan".to_string(), num),
            o.lock_previous
        ));
        terms(&mut s, &o.terms);
    }
    let ops = system.operators;
    let block_header = |s: &mut String, name: &str, and, or, imp, activation, enabled: bool| {
        s.push_str(&format!(
            "RuleBlock: {name}\n  enabled: {enabled}\n  conjunction: {}\n  disjunction: {}\n  implication: {}\n  activation: {}\n",
            name_of(&T_NORMS, and).unwrap_or("Minimum"),
            name_of(&S_NORMS, or).unwrap_or("Maximum"),
            name_of(&IMPLICATIONS, imp).unwrap_or("Minimum"),
            activation_text(activation),
        ));
    };
    block_header(
        &mut s,
        "",
        ops.and,
        ops.or,
        ops.implication,
        system.activation,
        true,
    );
    let extra: Vec<(usize, RuleItem)> = system
        .blocks
        .iter()
        .enumerate()
        .flat_map(|(b, block)| {
            block
                .rules
                .iter()
                .map(move |r| (b, RuleItem::Rule(r.clone())))
        })
        .collect();
    let mut current_block = None;
    for (block, rule) in system
        .rules
        .iter()
        .map(|r| (None, r))
        .chain(extra.iter().map(|(b, r)| (Some(*b), r)))
    {
        if block != current_block {
            if let Some(b) = block {
                let bl = &system.blocks[b];
                block_header(
                    &mut s,
                    &bl.name,
                    bl.and.unwrap_or(ops.and),
                    bl.or.unwrap_or(ops.or),
                    bl.implication.unwrap_or(ops.implication),
                    bl.activation,
                    bl.enabled,
                );
            }
            current_block = block;
        }
        let mut write = |antecedent: String,
                         then: &[(String, String)],
                         hedges: &[Vec<crate::system::Hedge>],
                         weight: f64| {
            let cons: Vec<String> = then
                .iter()
                .enumerate()
                .map(|(k, (o, t))| {
                    let words: String = hedges
                        .get(k)
                        .map(|h| h.iter().map(|h| format!("{} ", h.word())).collect())
                        .unwrap_or_default();
                    format!("{o} is {words}{t}")
                })
                .collect();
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
                &r.then_hedges,
                r.weight,
            ),
            RuleItem::Table(t) => {
                for (row, cells) in &t.cells {
                    for (col, cell) in t.header.iter().zip(cells) {
                        if cell != EMPTY_CELL {
                            write(
                                format!("{} is {row} and {} is {col}", t.rows, t.columns),
                                &[(t.output.clone(), cell.clone())],
                                &[],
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
