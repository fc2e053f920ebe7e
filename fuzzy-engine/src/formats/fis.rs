//! MATLAB Fuzzy Logic Toolbox files (FIS): `[System]`, `[InputN]`, `[OutputN]` and `[Rules]`
//! sections of `Key=value` lines, as MATLAB and fuzzylite write them.
//!
//! FIS carries no resolution and no value for "no rule fired" (MATLAB then returns the middle of
//! the output range): the importer sets that middle as the output's default and notes it. vpt
//! writes the resolution as a comment line `# vpt: resolution N`, which its importer reads.

use std::path::Path;

use super::{lookup, name_of, num, parse_num, syntax, with_resolution, ExportError, Import};
use crate::error::LoadError;
use crate::membership::MembershipFunction as Mf;
use crate::operators::{Aggregation, Implication, Operators, SNorm, TNorm};
use crate::system::{
    Antecedent, Defuzzifier, InputVariable, OutputVariable, Rule, RuleItem, Semantics, System,
    Term, Universe, EMPTY_CELL,
};

/// MATLAB's sample count, used as the nominal resolution of imported integral defuzzifiers.
const MATLAB_RESOLUTION: usize = 101;
const RESOLUTION_COMMENT: &str = "# vpt: resolution ";

const AND_METHODS: [(&str, TNorm); 7] = [
    ("min", TNorm::Minimum),
    ("prod", TNorm::AlgebraicProduct),
    ("bounded_difference", TNorm::BoundedDifference),
    ("drastic_product", TNorm::DrasticProduct),
    ("einstein_product", TNorm::EinsteinProduct),
    ("hamacher_product", TNorm::HamacherProduct),
    ("nilpotent_minimum", TNorm::NilpotentMinimum),
];
const OR_METHODS: [(&str, SNorm); 7] = [
    ("max", SNorm::Maximum),
    ("probor", SNorm::ProbabilisticSum),
    ("bounded_sum", SNorm::BoundedSum),
    ("drastic_sum", SNorm::DrasticSum),
    ("einstein_sum", SNorm::EinsteinSum),
    ("hamacher_sum", SNorm::HamacherSum),
    ("nilpotent_maximum", SNorm::NilpotentMaximum),
];
const AGG_METHODS: [(&str, Aggregation); 4] = [
    ("max", Aggregation::Maximum),
    ("probor", Aggregation::ProbabilisticSum),
    ("sum", Aggregation::Sum),
    ("bounded_sum", Aggregation::BoundedSum),
];
const IMP_METHODS: [(&str, Implication); 2] = [
    ("min", Implication::Minimum),
    ("prod", Implication::Product),
];

fn unquote(v: &str) -> &str {
    v.trim().trim_matches('\'')
}

fn numbers(v: &str) -> Option<Vec<f64>> {
    v.trim()
        .trim_start_matches('[')
        .trim_end_matches(']')
        .split_whitespace()
        .map(parse_num)
        .collect()
}

fn parse_mf(kind: &str, p: &[f64]) -> Result<Mf, String> {
    let need = |n: usize| {
        if p.len() == n {
            Ok(())
        } else {
            Err(format!("{kind} takes {n} parameters, got {}", p.len()))
        }
    };
    Ok(match kind {
        "trimf" => {
            need(3)?;
            Mf::Triangle {
                a: p[0],
                b: p[1],
                c: p[2],
            }
        }
        "trapmf" => {
            need(4)?;
            Mf::Trapezoid {
                a: p[0],
                b: p[1],
                c: p[2],
                d: p[3],
            }
        }
        "gaussmf" => {
            need(2)?;
            Mf::Gaussian {
                mean: p[1],
                sigma: p[0],
            }
        }
        "gauss2mf" => {
            need(4)?;
            Mf::Gaussian2 {
                mean1: p[1],
                sigma1: p[0],
                mean2: p[3],
                sigma2: p[2],
            }
        }
        "gbellmf" => {
            need(3)?;
            Mf::Bell {
                center: p[2],
                width: p[0],
                slope: p[1],
            }
        }
        "sigmf" => {
            need(2)?;
            Mf::Sigmoid {
                inflection: p[1],
                slope: p[0],
            }
        }
        "dsigmf" => {
            need(4)?;
            Mf::SigmoidDifference {
                left: p[1],
                rising: p[0],
                falling: p[2],
                right: p[3],
            }
        }
        "psigmf" => {
            need(4)?;
            Mf::SigmoidProduct {
                left: p[1],
                rising: p[0],
                falling: p[2],
                right: p[3],
            }
        }
        "smf" => {
            need(2)?;
            Mf::SShape {
                start: p[0],
                end: p[1],
            }
        }
        "zmf" => {
            need(2)?;
            Mf::ZShape {
                start: p[0],
                end: p[1],
            }
        }
        "pimf" => {
            need(4)?;
            Mf::PiShape {
                a: p[0],
                b: p[1],
                c: p[2],
                d: p[3],
            }
        }
        // fuzzylite's names for its own shapes.
        "rampmf" => {
            need(2)?;
            Mf::Ramp {
                start: p[0],
                end: p[1],
            }
        }
        "rectmf" => {
            need(2)?;
            Mf::Rectangle {
                start: p[0].min(p[1]),
                end: p[0].max(p[1]),
            }
        }
        "concavemf" => {
            need(2)?;
            Mf::Concave {
                inflection: p[0],
                end: p[1],
            }
        }
        "cosinemf" => {
            need(2)?;
            Mf::Cosine {
                center: p[0],
                width: p[1],
            }
        }
        "spikemf" => {
            need(2)?;
            Mf::Spike {
                center: p[0],
                width: p[1],
            }
        }
        "binarymf" => {
            need(2)?;
            Mf::Binary {
                start: p[0],
                direction: p[1],
            }
        }
        "arcmf" => {
            need(2)?;
            Mf::Arc {
                start: p[0],
                end: p[1],
            }
        }
        "semiellipsemf" => {
            need(2)?;
            Mf::SemiEllipse {
                start: p[0],
                end: p[1],
            }
        }
        "discretemf" => {
            if p.len() % 2 == 1 {
                return Err("discretemf needs (x, y) pairs".into());
            }
            Mf::Points(p.chunks(2).map(|c| (c[0], c[1])).collect())
        }
        "constant" => {
            need(1)?;
            Mf::Constant { value: p[0] }
        }
        "linear" => {
            if p.is_empty() {
                return Err("linear takes one coefficient per input and a constant".into());
            }
            Mf::Linear {
                coefficients: p.to_vec(),
            }
        }
        other => return Err(format!("unknown membership function type '{other}'")),
    })
}

fn mf_text(mf: &Mf) -> (&'static str, Vec<f64>) {
    match mf {
        Mf::Constant { value } => ("constant", vec![*value]),
        Mf::Linear { coefficients } => ("linear", coefficients.clone()),
        // FIS has no formulas.
        Mf::Function { .. } => ("function", Vec::new()),
        // Refused before export (FIS has no heights).
        Mf::Scaled { shape, .. } => mf_text(shape),
        Mf::Triangle { a, b, c } => ("trimf", vec![*a, *b, *c]),
        Mf::Trapezoid { a, b, c, d } => ("trapmf", vec![*a, *b, *c, *d]),
        Mf::Gaussian { mean, sigma } => ("gaussmf", vec![*sigma, *mean]),
        Mf::Gaussian2 {
            mean1,
            sigma1,
            mean2,
            sigma2,
        } => ("gauss2mf", vec![*sigma1, *mean1, *sigma2, *mean2]),
        Mf::Bell {
            center,
            width,
            slope,
        } => ("gbellmf", vec![*width, *slope, *center]),
        Mf::Sigmoid { inflection, slope } => ("sigmf", vec![*slope, *inflection]),
        Mf::SigmoidDifference {
            left,
            rising,
            falling,
            right,
        } => ("dsigmf", vec![*rising, *left, *falling, *right]),
        Mf::SigmoidProduct {
            left,
            rising,
            falling,
            right,
        } => ("psigmf", vec![*rising, *left, *falling, *right]),
        Mf::SShape { start, end } => ("smf", vec![*start, *end]),
        Mf::ZShape { start, end } => ("zmf", vec![*start, *end]),
        Mf::PiShape { a, b, c, d } => ("pimf", vec![*a, *b, *c, *d]),
        Mf::Ramp { start, end } => ("rampmf", vec![*start, *end]),
        Mf::Rectangle { start, end } => ("rectmf", vec![*start, *end]),
        Mf::Concave { inflection, end } => ("concavemf", vec![*inflection, *end]),
        Mf::Cosine { center, width } => ("cosinemf", vec![*center, *width]),
        Mf::Spike { center, width } => ("spikemf", vec![*center, *width]),
        Mf::Binary { start, direction } => ("binarymf", vec![*start, *direction]),
        Mf::Arc { start, end } => ("arcmf", vec![*start, *end]),
        Mf::SemiEllipse { start, end } => ("semiellipsemf", vec![*start, *end]),
        Mf::Singleton { value } => ("discretemf", vec![*value, 1.0]),
        Mf::Points(points) => (
            "discretemf",
            points.iter().flat_map(|&(x, y)| [x, y]).collect(),
        ),
    }
}

enum Section {
    None,
    System,
    Input(usize),
    Output(usize),
    Rules,
}

/// Reads a FIS text.
///
/// # Errors
/// A line that is not FIS, or a construct the engine does not have, with its line.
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
    let mut defuzz = Defuzzifier::Centroid {
        resolution: MATLAB_RESOLUTION,
    };
    let mut resolution: Option<usize> = None;
    let mut section = Section::None;
    let mut positions = super::Positions::default();
    for (k, raw) in text.lines().enumerate() {
        let line_no = k + 1;
        // Where the line's text begins: an item read from it is located there.
        let column = super::text_column(raw);
        let err = |m: String| syntax(file, line_no, m);
        let trimmed = raw.trim();
        if let Some(r) = trimmed.strip_prefix(RESOLUTION_COMMENT) {
            resolution = Some(
                r.trim()
                    .parse()
                    .map_err(|_| err(format!("'{r}' is not a resolution")))?,
            );
            continue;
        }
        if trimmed.is_empty() || trimmed.starts_with('#') || trimmed.starts_with('%') {
            continue;
        }
        if trimmed.starts_with('[') && trimmed.ends_with(']') {
            let name = &trimmed[1..trimmed.len() - 1];
            section = if name == "System" {
                Section::System
            } else if name == "Rules" {
                Section::Rules
            } else if let Some(n) = name
                .strip_prefix("Input")
                .and_then(|n| n.parse::<usize>().ok())
            {
                if n != system.inputs.len() + 1 {
                    return Err(err(format!("[{name}] out of order")));
                }
                system.inputs.push(InputVariable {
                    name: String::new(),
                    unit: String::new(),
                    universe: Universe { min: 0.0, max: 1.0 },
                    terms: Vec::new(),
                    lock_range: true,
                    enabled: true,
                });
                positions.variable("inputs", n - 1, (line_no, column));
                Section::Input(n - 1)
            } else if let Some(n) = name
                .strip_prefix("Output")
                .and_then(|n| n.parse::<usize>().ok())
            {
                if n != system.outputs.len() + 1 {
                    return Err(err(format!("[{name}] out of order")));
                }
                system.outputs.push(OutputVariable {
                    name: String::new(),
                    unit: String::new(),
                    universe: Universe { min: 0.0, max: 1.0 },
                    terms: Vec::new(),
                    defuzzifier: defuzz,
                    default: None,
                    semantics: Semantics::Matlab,
                    lock_range: false,
                    lock_previous: false,
                    aggregation: None,
                    weighting: crate::system::Weighting::Auto,
                    enabled: true,
                });
                positions.variable("outputs", n - 1, (line_no, column));
                Section::Output(n - 1)
            } else {
                return Err(err(format!("unknown section [{name}]")));
            };
            continue;
        }
        if let Section::Rules = section {
            let rule = parse_fis_rule(trimmed, &system)
                .map_err(|m| err(format!("rule '{trimmed}': {m}")))?;
            positions.rule(system.rules.len(), (line_no, column));
            system.rules.push(RuleItem::Rule(rule));
            continue;
        }
        let (key, value) = trimmed
            .split_once('=')
            .ok_or_else(|| err(format!("expected Key=value, found '{trimmed}'")))?;
        let (key, value) = (key.trim(), value.trim());
        match section {
            Section::System => match key {
                "Name" => system.name = unquote(value).to_string(),
                // A sugeno system's constant and linear outputs are read per rule by its
                // weighted defuzzifier (`Weighting::Auto` sees the Sugeno terms).
                "Type" if !matches!(unquote(value), "mamdani" | "sugeno") => {
                    return Err(err(format!(
                        "Type '{}' is not supported: only mamdani and sugeno systems",
                        unquote(value)
                    )));
                }
                "AndMethod" => {
                    system.operators.and =
                        lookup(&AND_METHODS, unquote(value)).ok_or_else(|| {
                            err(format!("AndMethod '{}' is not supported", unquote(value)))
                        })?
                }
                "OrMethod" => {
                    system.operators.or = lookup(&OR_METHODS, unquote(value)).ok_or_else(|| {
                        err(format!("OrMethod '{}' is not supported", unquote(value)))
                    })?
                }
                "ImpMethod" => {
                    system.operators.implication =
                        lookup(&IMP_METHODS, unquote(value)).ok_or_else(|| {
                            err(format!("ImpMethod '{}' is not supported", unquote(value)))
                        })?
                }
                "AggMethod" => {
                    system.operators.aggregation =
                        lookup(&AGG_METHODS, unquote(value)).ok_or_else(|| {
                            err(format!("AggMethod '{}' is not supported", unquote(value)))
                        })?
                }
                "DefuzzMethod" => {
                    let r = MATLAB_RESOLUTION;
                    defuzz = match unquote(value) {
                        "centroid" => Defuzzifier::Centroid { resolution: r },
                        "bisector" => Defuzzifier::Bisector { resolution: r },
                        "mom" => Defuzzifier::MeanOfMaximum { resolution: r },
                        "som" => Defuzzifier::SmallestOfMaximum { resolution: r },
                        "lom" => Defuzzifier::LargestOfMaximum { resolution: r },
                        "wtaver" => Defuzzifier::WeightedAverage,
                        "wtsum" => Defuzzifier::WeightedSum,
                        other => {
                            return Err(err(format!("DefuzzMethod '{other}' is not supported")))
                        }
                    };
                }
                _ => {}
            },
            Section::Input(i) | Section::Output(i) => {
                let is_input = matches!(section, Section::Input(_));
                let (name, universe, terms) = if is_input {
                    let v = &mut system.inputs[i];
                    (&mut v.name, &mut v.universe, &mut v.terms)
                } else {
                    let v = &mut system.outputs[i];
                    (&mut v.name, &mut v.universe, &mut v.terms)
                };
                match key {
                    "Name" => *name = unquote(value).to_string(),
                    "Range" => match numbers(value).as_deref() {
                        Some([a, b]) => *universe = super::universe(*a, *b).map_err(err)?,
                        _ => return Err(err(format!("Range '{value}' is not [min max]"))),
                    },
                    "NumMFs" => {}
                    k if k.starts_with("MF") => {
                        let (tname, rest) = value
                            .strip_prefix('\'')
                            .and_then(|v| v.split_once('\''))
                            .ok_or_else(|| err(format!("{k}: expected 'name':'type',[params]")))?;
                        let rest = rest.trim_start_matches(':');
                        let (kind, params) = rest
                            .split_once(',')
                            .ok_or_else(|| err(format!("{k}: expected 'type',[params]")))?;
                        let params = numbers(params).ok_or_else(|| {
                            err(format!("{k}: parameters '{params}' are not numbers"))
                        })?;
                        let mf = parse_mf(unquote(kind), &params)
                            .and_then(|mf| mf.check_finite().map(|()| mf))
                            .map_err(|m| err(format!("{k} '{tname}': {m}")))?;
                        let field = if is_input { "inputs" } else { "outputs" };
                        positions.term(field, (i, terms.len()), (line_no, column));
                        terms.push(Term {
                            name: tname.to_string(),
                            mf,
                        });
                    }
                    _ => {}
                }
            }
            Section::None | Section::Rules => {
                return Err(err(format!("'{key}' outside a section")))
            }
        }
    }
    for o in &mut system.outputs {
        o.defuzzifier = defuzz;
        if let Some(r) = resolution {
            o.defuzzifier = with_resolution(o.defuzzifier, r);
        }
        // MATLAB returns the middle of the range when no rule fires.
        o.default = Some(0.5 * (o.universe.min + o.universe.max));
        notes.push(format!(
            "output '{}': no rule fired gives the middle of its range, {}, as MATLAB does",
            o.name,
            num(0.5 * (o.universe.min + o.universe.max))
        ));
    }
    if resolution.is_none() {
        notes.push(format!(
            "FIS has no resolution: integral defuzzifiers use MATLAB's {MATLAB_RESOLUTION} points"
        ));
    }
    Ok(Import {
        system,
        notes,
        positions,
    })
}

fn parse_fis_rule(line: &str, system: &System) -> Result<Rule, String> {
    let (ante, rest) = line
        .split_once(',')
        .ok_or("expected 'antecedents , consequents (weight) : connective'")?;
    let (cons, rest) = rest.split_once('(').ok_or("expected '(weight)'")?;
    let (weight, conn) = rest.split_once(')').ok_or("expected ')'")?;
    let weight = parse_num(weight).ok_or_else(|| format!("weight '{weight}' is not a number"))?;
    let conn = conn.trim().trim_start_matches(':').trim();
    let index = |v: &str| -> Result<i64, String> {
        let x = parse_num(v).ok_or_else(|| format!("'{v}' is not an index"))?;
        // Beyond any term count (and i64's range, where -x would overflow): not an index.
        if x.is_nan() || x.abs() > 1e9 {
            return Err(format!("'{v}' is not an index"));
        }
        if x.fract() != 0.0 {
            return Err(format!(
                "fractional index {v} (a hedge encoding) is not supported"
            ));
        }
        Ok(x as i64)
    };
    let ante: Vec<i64> = ante
        .split_whitespace()
        .map(index)
        .collect::<Result<_, _>>()?;
    let cons: Vec<i64> = cons
        .split_whitespace()
        .map(index)
        .collect::<Result<_, _>>()?;
    if ante.len() != system.inputs.len() || cons.len() != system.outputs.len() {
        return Err(format!(
            "expected {} antecedent and {} consequent indices",
            system.inputs.len(),
            system.outputs.len()
        ));
    }
    let mut clauses = Vec::new();
    for (i, &k) in ante.iter().enumerate() {
        if k == 0 {
            continue;
        }
        let v = &system.inputs[i];
        let t = v
            .terms
            .get(k.unsigned_abs() as usize - 1)
            .ok_or_else(|| format!("input '{}' has no term {}", v.name, k.abs()))?;
        let is = Antecedent::Is(v.name.clone(), t.name.clone());
        clauses.push(if k < 0 {
            Antecedent::Not(Box::new(is))
        } else {
            is
        });
    }
    let antecedent = match clauses.len() {
        0 => return Err("no antecedent (fuzzylite writes its rules on output variables this way): not supported".into()),
        1 => clauses.remove(0),
        _ => match conn {
            "1" => Antecedent::And(clauses),
            "2" => Antecedent::Or(clauses),
            other => return Err(format!("connective '{other}' is not 1 (and) or 2 (or)")),
        },
    };
    let mut then = Vec::new();
    for (o, &k) in cons.iter().enumerate() {
        if k == 0 {
            continue;
        }
        if k < 0 {
            return Err("negated consequents are not supported".into());
        }
        let v = &system.outputs[o];
        let t = v
            .terms
            .get(k as usize - 1)
            .ok_or_else(|| format!("output '{}' has no term {k}", v.name))?;
        then.push((v.name.clone(), t.name.clone()));
    }
    if then.is_empty() {
        return Err("no consequent".into());
    }
    Ok(Rule {
        antecedent,
        then,
        weight,
        then_hedges: Vec::new(),
    })
}

/// Writes `system` as FIS, with its resolution in a `# vpt: resolution N` comment.
///
/// # Errors
/// What FIS cannot carry: outputs with different defuzzifiers, rules that are not one
/// connective over plain or negated clauses, rules on output variables, hedges.
pub fn export(system: &System) -> Result<String, ExportError> {
    let fail = |message: String| ExportError {
        format: "FIS",
        message,
    };
    // What FIS has no words for is refused rather than dropped.
    if !system.blocks.is_empty() {
        return Err(fail("several rule blocks: FIS has one rule list".into()));
    }
    if system.activation != crate::operators::Activation::General {
        return Err(fail(
            "an activation method other than General: FIS fires every rule".into(),
        ));
    }
    if let Some(t) = system
        .outputs
        .iter()
        .flat_map(|o| &o.terms)
        .find(|t| matches!(t.mf, Mf::Function { .. }))
    {
        return Err(fail(format!(
            "term '{}' is a formula: FIS has none",
            t.name
        )));
    }
    if let Some(t) = system
        .inputs
        .iter()
        .flat_map(|v| &v.terms)
        .chain(system.outputs.iter().flat_map(|o| &o.terms))
        .find(|t| matches!(t.mf, Mf::Scaled { .. }))
    {
        return Err(fail(format!(
            "term '{}' has a height below 1: FIS has no heights",
            t.name
        )));
    }
    if system.inputs.iter().any(|v| !v.enabled)
        || system.outputs.iter().any(|o| !o.enabled)
        || system.blocks.iter().any(|b| !b.enabled)
    {
        return Err(fail(
            "a disabled variable or rule block: FIS has no such flag".into(),
        ));
    }
    if system.rules.iter().any(|r| {
        matches!(r, crate::system::RuleItem::Rule(r) if r.then_hedges.iter().any(|h| !h.is_empty()))
    }) {
        return Err(fail("a hedged consequent: FIS has none".into()));
    }
    let first = system.outputs.first().map(|o| o.defuzzifier);
    if let Some(d) = first {
        if system
            .outputs
            .iter()
            .any(|o| std::mem::discriminant(&o.defuzzifier) != std::mem::discriminant(&d))
        {
            return Err(fail(
                "outputs with different defuzzifiers: FIS has one DefuzzMethod".into(),
            ));
        }
    }
    let resolutions: Vec<usize> = system
        .outputs
        .iter()
        .filter_map(|o| o.defuzzifier.resolution())
        .collect();
    if resolutions.windows(2).any(|w| w[0] != w[1]) {
        return Err(fail(
            "outputs with different resolutions: FIS has one".into(),
        ));
    }
    // Rules first, so that a rule FIS cannot carry stops the export.
    let mut rules = Vec::new();
    let input_index = |name: &str| system.inputs.iter().position(|v| v.name == name);
    let mut rule_line = |clauses: &[(usize, i64)],
                         conn: u8,
                         then: &[(String, String)],
                         weight: f64|
     -> Result<(), ExportError> {
        let mut ante = vec![0i64; system.inputs.len()];
        for &(i, k) in clauses {
            if ante[i] != 0 {
                return Err(fail(format!(
                    "input '{}' appears twice in one rule",
                    system.inputs[i].name
                )));
            }
            ante[i] = k;
        }
        let mut cons = vec![0i64; system.outputs.len()];
        for (o, t) in then {
            let oi = system
                .outputs
                .iter()
                .position(|v| v.name == *o)
                .ok_or_else(|| fail(format!("unknown output '{o}'")))?;
            let ti = system.outputs[oi]
                .terms
                .iter()
                .position(|x| x.name == *t)
                .ok_or_else(|| fail(format!("unknown term '{t}'")))?;
            cons[oi] = ti as i64 + 1;
        }
        let a: Vec<String> = ante.iter().map(|k| k.to_string()).collect();
        let c: Vec<String> = cons.iter().map(|k| k.to_string()).collect();
        rules.push(format!(
            "{}, {} ({}) : {conn}",
            a.join(" "),
            c.join(" "),
            num(weight)
        ));
        Ok(())
    };
    let clause = |a: &Antecedent| -> Result<(usize, i64), ExportError> {
        let (neg, inner) = match a {
            Antecedent::Not(inner) => (true, inner.as_ref()),
            other => (false, other),
        };
        match inner {
            Antecedent::Is(v, t) => {
                let i = input_index(v)
                    .ok_or_else(|| fail(format!("a rule on '{v}', which is not an input")))?;
                let k = system.inputs[i]
                    .terms
                    .iter()
                    .position(|x| x.name == *t)
                    .ok_or_else(|| fail(format!("unknown term '{t}'")))?
                    as i64
                    + 1;
                Ok((i, if neg { -k } else { k }))
            }
            other => Err(fail(format!(
                "'{}' has no FIS form (only plain or negated clauses)",
                other.describe()
            ))),
        }
    };
    for rule in &system.rules {
        match rule {
            RuleItem::Rule(r) => {
                let (items, conn): (Vec<&Antecedent>, u8) = match &r.antecedent {
                    Antecedent::And(items) => (items.iter().collect(), 1),
                    Antecedent::Or(items) => (items.iter().collect(), 2),
                    other => (vec![other], 1),
                };
                let clauses: Vec<(usize, i64)> =
                    items.into_iter().map(&clause).collect::<Result<_, _>>()?;
                rule_line(&clauses, conn, &r.then, r.weight)?;
            }
            RuleItem::Table(t) => {
                let (ri, ci) = (input_index(&t.rows), input_index(&t.columns));
                let (Some(ri), Some(ci)) = (ri, ci) else {
                    return Err(fail("a table on unknown inputs".into()));
                };
                for (row, cells) in &t.cells {
                    for (col, cell) in t.header.iter().zip(cells) {
                        if cell == EMPTY_CELL {
                            continue;
                        }
                        let rk = system.inputs[ri]
                            .terms
                            .iter()
                            .position(|x| x.name == *row)
                            .unwrap_or(0) as i64
                            + 1;
                        let ck = system.inputs[ci]
                            .terms
                            .iter()
                            .position(|x| x.name == *col)
                            .unwrap_or(0) as i64
                            + 1;
                        rule_line(
                            &[(ri, rk), (ci, ck)],
                            1,
                            &[(t.output.clone(), cell.clone())],
                            t.weight,
                        )?;
                    }
                }
            }
        }
    }
    let ops = system.operators;
    let defuzz = match first {
        Some(Defuzzifier::Centroid { .. }) | None => "centroid",
        Some(Defuzzifier::Bisector { .. }) => "bisector",
        Some(Defuzzifier::MeanOfMaximum { .. }) => "mom",
        Some(Defuzzifier::SmallestOfMaximum { .. }) => "som",
        Some(Defuzzifier::LargestOfMaximum { .. }) => "lom",
        Some(Defuzzifier::WeightedAverage) => "wtaver",
        Some(Defuzzifier::WeightedSum) => "wtsum",
    };
    let mut s = String::from("# Written by vpt.\n");
    if let Some(r) = resolutions.first() {
        s.push_str(&format!("{RESOLUTION_COMMENT}{r}\n"));
    }
    let kind = if system
        .outputs
        .iter()
        .flat_map(|o| &o.terms)
        .any(|t| t.mf.is_sugeno())
    {
        "sugeno"
    } else {
        "mamdani"
    };
    s.push_str(&format!(
        "\n[System]\nName='{}'\nType='{kind}'\nVersion=2.0\nNumInputs={}\nNumOutputs={}\nNumRules={}\nAndMethod='{}'\nOrMethod='{}'\nImpMethod='{}'\nAggMethod='{}'\nDefuzzMethod='{defuzz}'\n",
        system.name,
        system.inputs.len(),
        system.outputs.len(),
        rules.len(),
        name_of(&AND_METHODS, ops.and).unwrap_or("min"),
        name_of(&OR_METHODS, ops.or).unwrap_or("max"),
        name_of(&IMP_METHODS, ops.implication).unwrap_or("min"),
        name_of(&AGG_METHODS, ops.aggregation).unwrap_or("max"),
    ));
    let var = |s: &mut String, header: String, name: &str, u: Universe, terms: &[Term]| {
        s.push_str(&format!(
            "\n[{header}]\nName='{name}'\nRange=[{} {}]\nNumMFs={}\n",
            num(u.min),
            num(u.max),
            terms.len()
        ));
        for (k, t) in terms.iter().enumerate() {
            let (kind, p) = mf_text(&t.mf);
            let p: Vec<String> = p.into_iter().map(num).collect();
            s.push_str(&format!(
                "MF{}='{}':'{kind}',[{}]\n",
                k + 1,
                t.name,
                p.join(" ")
            ));
        }
    };
    for (i, v) in system.inputs.iter().enumerate() {
        var(
            &mut s,
            format!("Input{}", i + 1),
            &v.name,
            v.universe,
            &v.terms,
        );
    }
    for (i, v) in system.outputs.iter().enumerate() {
        var(
            &mut s,
            format!("Output{}", i + 1),
            &v.name,
            v.universe,
            &v.terms,
        );
    }
    s.push_str("\n[Rules]\n");
    for r in rules {
        s.push_str(&r);
        s.push('\n');
    }
    // MATLAB takes wtaver and wtsum only in Sugeno systems, and a Mamdani output is not one
    // (the paper's eq 3-5, over aggregated term activations, is not even a per-rule average,
    // where two rules concluding one term count twice). Checked last, so that a construct FIS
    // has no words for at all is named first.
    if let Some(o) = system.outputs.iter().find(|o| {
        matches!(
            o.defuzzifier,
            Defuzzifier::WeightedAverage | Defuzzifier::WeightedSum
        ) && !o.terms.iter().any(|t| t.mf.is_sugeno())
    }) {
        return Err(fail(format!(
            "output '{}' is a Mamdani output defuzzified by a weighted average, which MATLAB \
             accepts only in Sugeno systems: give the output a Centroid defuzzifier",
            o.name
        )));
    }
    Ok(s)
}
