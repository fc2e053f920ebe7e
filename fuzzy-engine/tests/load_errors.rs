//! Bad rulesets: each is refused with the file, the line and column of the offending item, and
//! its name. The cases edit the shipped `rulesets/park.ron`, so they test the real file's shape.

use fuzzy_engine::{load_str, LoadError};

const PARK: &str = include_str!("../../rulesets/park.ron");
const FILE: &str = "rulesets/park.ron";

/// Replaces the one occurrence of `from` (asserting it is unique) with `to`.
fn edit(from: &str, to: &str) -> String {
    assert_eq!(
        PARK.matches(from).count(),
        1,
        "'{from}' must occur once in park.ron"
    );
    PARK.replacen(from, to, 1)
}

/// Line and column (1-based) of the first occurrence of `needle` after `after` in `text`.
fn position_of(text: &str, after: &str, needle: &str) -> (usize, usize) {
    let start = text.find(after).expect("anchor present");
    let at = start + text[start..].find(needle).expect("needle present");
    let line = text[..at].matches('\n').count() + 1;
    let column = at - text[..at].rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

fn error_of(text: &str) -> LoadError {
    match load_str(text, FILE) {
        Ok(_) => panic!("the edited ruleset must be refused"),
        Err(e) => e,
    }
}

/// The one problem of an invalid ruleset, as (line, column, path, message).
fn single_problem(text: &str) -> (usize, usize, String, String) {
    match error_of(text) {
        LoadError::Invalid { problems, file } => {
            assert_eq!(file.to_str(), Some(FILE));
            assert_eq!(problems.len(), 1, "{problems:#?}");
            let p = &problems[0];
            (p.line, p.column, p.path.clone(), p.message.clone())
        }
        other => panic!("expected a validation error, got {other}"),
    }
}

#[test]
fn the_shipped_ruleset_loads() {
    let loaded = load_str(PARK, FILE).expect("park.ron is valid");
    assert_eq!(loaded.engine.rule_count(), 49);
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
}

#[test]
fn unknown_term_in_a_cell_names_the_cell_and_points_at_it() {
    // Row NS (EOA), column PM (EOD) holds PS in Table 1.
    let row = r#"("NS", ["NMB",  "NM", "NMS",  "NS",  "ZO",  "PS", "PMS"]),"#;
    let bad = edit(row, &row.replace(r#""PS", "PMS""#, r#""PX", "PMS""#));
    let (line, column, path, message) = single_problem(&bad);
    assert_eq!(path, "rules[0].cells[NS][PM]");
    assert!(
        message.contains("unknown term 'PX' of output 'CTE'"),
        "{message}"
    );
    assert!(
        message.contains("NBX, NB, NMB"),
        "lists the valid terms: {message}"
    );
    assert_eq!(
        (line, column),
        position_of(&bad, r#"("NS", ["NMB""#, r#""PX""#)
    );
    let shown = error_of(&bad).to_string();
    assert!(
        shown.contains(&format!("{FILE}:{line}:{column}: rules[0].cells[NS][PM]")),
        "{shown}"
    );
}

#[test]
fn a_row_with_a_missing_cell_is_a_7x6_table() {
    let row = r#"("ZO", [ "NM", "NMS",  "NS",  "ZO",  "PS", "PMS",  "PM"]),"#;
    let bad = edit(
        row,
        r#"("ZO", [ "NM", "NMS",  "NS",  "ZO",  "PS", "PMS"]),"#,
    );
    let (line, column, path, message) = single_problem(&bad);
    assert_eq!(path, "rules[0].cells[ZO]");
    assert!(message.contains("a table of 7x6"), "{message}");
    assert!(
        message.contains("row 'ZO' has 6 cells but the header has 7 columns"),
        "{message}"
    );
    assert_eq!((line, column), position_of(&bad, "cells: [", r#"("ZO""#));
}

#[test]
fn a_missing_row_names_it() {
    let row = "                (\"PM\", [ \"NS\",  \"ZO\",  \"PS\", \"PMS\",  \"PM\", \"PMB\",  \"PB\"]),\n";
    let bad = edit(row, "");
    let (_, _, path, message) = single_problem(&bad);
    assert_eq!(path, "rules[0].cells");
    assert!(message.contains("a table of 6x7"), "{message}");
    assert!(message.contains("missing rows: PM"), "{message}");
}

#[test]
fn universe_with_min_not_below_max() {
    let bad = edit(
        "universe: (min: -90.0, max: 90.0)",
        "universe: (min: 90.0, max: 90.0)",
    );
    let (line, column, path, message) = single_problem(&bad);
    assert_eq!(path, "inputs[1] 'EOA'.universe");
    assert!(message.contains("min < max, got [90, 90]"), "{message}");
    assert_eq!(
        (line, column),
        position_of(&bad, r#"name: "EOA""#, "(min: 90.0")
    );
}

#[test]
fn membership_function_with_unordered_parameters() {
    let bad = edit(
        r#"(name: "NS", mf: Triangle(a: -0.7, b: -0.35, c: 0.0))"#,
        r#"(name: "NS", mf: Triangle(a: -0.35, b: -0.7, c: 0.0))"#,
    );
    let (line, column, path, message) = single_problem(&bad);
    assert_eq!(path, "inputs[0] 'EOD'.terms[2] 'NS'.mf");
    assert!(
        message.contains("Triangle parameters must be ordered a <= b <= c"),
        "{message}"
    );
    assert_eq!(
        (line, column),
        position_of(&bad, r#"(name: "NS", mf: Triangle(a: -0.35"#, "Triangle")
    );
}

#[test]
fn duplicate_term() {
    let bad = edit(
        r#"(name: "PMS", mf: Triangle(a: 0.5, b: 1.0, c: 1.5))"#,
        r#"(name: "PS", mf: Triangle(a: 0.5, b: 1.0, c: 1.5))"#,
    );
    match error_of(&bad) {
        LoadError::Invalid { problems, .. } => {
            let dup = problems
                .iter()
                .find(|p| p.message.contains("duplicate term 'PS'"))
                .expect("duplicate reported");
            assert_eq!(dup.path, "outputs[0] 'CTE'.terms[8] 'PS'");
            assert!(dup.message.contains("also terms[7]"), "{}", dup.message);
            assert_eq!(
                (dup.line, dup.column),
                position_of(&bad, r#"(name: "PS", mf: Triangle(a: 0.5"#, r#""PS""#)
            );
            // The table's cells that named PMS are now unknown terms: reported too, by cell.
            assert!(problems
                .iter()
                .any(|p| p.path == "rules[0].cells[ZO][PM]" && p.message.contains("'PMS'")));
        }
        other => panic!("expected validation errors, got {other}"),
    }
}

#[test]
fn input_that_no_rule_uses() {
    // A third input nobody refers to.
    let extra = r#"        (
            name: "SPEED",
            unit: "m/s",
            universe: (min: 0.0, max: 10.0),
            terms: [(name: "ANY", mf: Rectangle(start: 0.0, end: 10.0))],
        ),
    ],
    outputs: ["#;
    let bad = edit("    ],\n    outputs: [", extra);
    let (line, column, path, message) = single_problem(&bad);
    assert_eq!(path, "inputs[2] 'SPEED'");
    assert_eq!(message, "no rule uses input 'SPEED'");
    assert_eq!(
        (line, column),
        position_of(&bad, r#"name: "EOA""#, "(\n            name: \"SPEED\"")
    );
}

#[test]
fn unknown_input_in_a_table() {
    let bad = edit(r#"rows: "EOA","#, r#"rows: "EOX","#);
    match error_of(&bad) {
        LoadError::Invalid { problems, .. } => {
            let p = problems
                .iter()
                .find(|p| p.path == "rules[0].rows")
                .expect("rows reported");
            assert!(
                p.message.contains("unknown input 'EOX' (inputs: EOD, EOA)"),
                "{}",
                p.message
            );
            assert_eq!((p.line, p.column), position_of(&bad, "Table(", r#""EOX""#));
            // Without a row input, EOA is now unused: said as such, not silently.
            assert!(problems
                .iter()
                .any(|p| p.message == "no rule uses input 'EOA'"));
        }
        other => panic!("expected validation errors, got {other}"),
    }
}

#[test]
fn misspelled_field_is_a_syntax_error_with_ron_position() {
    let bad = edit(
        "            defuzzifier: WeightedAverage,",
        "            defuzifier: WeightedAverage,",
    );
    match error_of(&bad) {
        LoadError::Syntax {
            line,
            column,
            message,
            file,
        } => {
            assert_eq!(file.to_str(), Some(FILE));
            assert!(message.contains("defuzifier"), "{message}");
            let (l, _) = position_of(&bad, "outputs: [", "defuzifier");
            assert_eq!(line, l);
            assert!(column > 1);
        }
        other => panic!("expected a syntax error, got {other}"),
    }
}

#[test]
fn bad_weight_and_resolution() {
    let bad = edit(
        "defuzzifier: WeightedAverage,",
        "defuzzifier: Centroid(resolution: 100000000),",
    );
    let (_, _, path, message) = single_problem(&bad);
    assert_eq!(path, "outputs[0] 'CTE'.defuzzifier");
    assert!(
        message.contains("resolution must lie in 2..=1000000"),
        "{message}"
    );
    let bad = edit(
        r#"output: "CTE","#,
        "output: \"CTE\",\n            weight: 1.5,",
    );
    let (_, _, path, message) = single_problem(&bad);
    assert_eq!(path, "rules[0].weight");
    assert!(message.contains("[0, 1], got 1.5"), "{message}");
}

#[test]
fn list_rule_with_unknown_term_points_into_the_clause() {
    let list = include_str!("../../rulesets/park-list.ron");
    let from = r#"Rule(if: And([Is("EOA", "PS"), Is("EOD", "NB")]), then: [("CTE", "NMS")]),"#;
    assert_eq!(list.matches(from).count(), 1);
    let bad = list.replacen(
        from,
        r#"Rule(if: And([Is("EOA", "PS"), Is("EOD", "NQ")]), then: [("CTE", "NMS")]),"#,
        1,
    );
    match load_str(&bad, "park-list.ron") {
        Err(LoadError::Invalid { problems, .. }) => {
            assert_eq!(problems.len(), 1, "{problems:#?}");
            let p = &problems[0];
            assert_eq!(p.path, "rules[28].if[1]");
            assert!(
                p.message.contains("unknown term 'NQ' of input 'EOD'"),
                "{}",
                p.message
            );
            assert_eq!(
                (p.line, p.column),
                position_of(&bad, r#"Is("EOA", "PS"), Is("EOD", "NQ")"#, r#""NQ""#)
            );
        }
        other => panic!("expected a validation error, got {other:?}"),
    }
}

#[test]
fn coverage_gap_is_a_warning_not_an_error() {
    // Narrow ZO so that it no longer meets NS and PS: EOD near +-0.1 m then fires nothing.
    let text = edit(
        r#"(name: "ZO", mf: Triangle(a: -0.35, b: 0.0, c: 0.35))"#,
        r#"(name: "ZO", mf: Triangle(a: -0.1, b: 0.0, c: 0.1))"#,
    );
    let text = text
        .replacen(
            r#"(name: "NS", mf: Triangle(a: -0.7, b: -0.35, c: 0.0))"#,
            r#"(name: "NS", mf: Triangle(a: -0.7, b: -0.35, c: -0.2))"#,
            1,
        )
        .replacen(
            r#"(name: "PS", mf: Triangle(a: 0.0, b: 0.35, c: 0.7))"#,
            r#"(name: "PS", mf: Triangle(a: 0.2, b: 0.35, c: 0.7))"#,
            1,
        );
    let loaded = load_str(&text, FILE).expect("a gap does not stop loading");
    assert_eq!(loaded.warnings.len(), 2, "{:?}", loaded.warnings);
    assert!(loaded
        .warnings
        .iter()
        .all(|w| w.path == "inputs[0] 'EOD'" && w.message.contains("no term covers")));
    assert!(
        loaded.warnings[0].message.contains("[-0.19"),
        "{}",
        loaded.warnings[0]
    );
}

#[test]
fn io_error_names_the_file() {
    let e = fuzzy_engine::load_file("does/not/exist.ron").expect_err("missing file");
    assert!(
        e.to_string().starts_with("does/not/exist.ron: cannot read"),
        "{e}"
    );
}

/// The problems of a ruleset in another format, as (line, column, path).
fn imported_problems(
    text: &str,
    format: fuzzy_engine::formats::Format,
    file: &str,
) -> Vec<(usize, usize, String)> {
    let file = std::path::Path::new(file);
    let import = fuzzy_engine::formats::import_str(text, format, file).expect("it parses");
    match import.load(file) {
        Ok(_) => panic!("the ruleset must be refused"),
        Err(LoadError::Invalid { problems, .. }) => problems
            .into_iter()
            .map(|p| (p.line, p.column, p.path))
            .collect(),
        Err(e) => panic!("not a meaning error: {e}"),
    }
}

/// A meaning error in an FLL file (a duplicate term, a Gaussian of sigma 0, a rule's weight
/// past 1) is located at the line the item was read from, where its text begins (all were at
/// 1:1).
#[test]
fn fll_meaning_errors_are_located_at_their_line() {
    let text = [
        "Engine: dup",
        "InputVariable: a",
        "  range: 0 1",
        "  term: lo Triangle 0 0.2 0.5",
        "  term: hi Triangle 0.5 0.8 1",
        "  term: lo Gaussian 0.5 0",
        "OutputVariable: y",
        "  range: 0 1",
        "  aggregation: Maximum",
        "  defuzzifier: Centroid 100",
        "  term: lo Triangle 0 0.5 1",
        "RuleBlock: rb",
        "  conjunction: Minimum",
        "  activation: General",
        "  rule: if a is lo then y is lo",
        "  rule: if a is hi then y is lo with 2.0",
    ]
    .join("\n");
    let text = text.as_str();
    let problems = imported_problems(text, fuzzy_engine::formats::Format::Fll, "dup.fll");
    let at = |path: &str| {
        problems
            .iter()
            .find(|p| p.2.starts_with(path))
            .map(|p| (p.0, p.1))
            .unwrap_or_else(|| panic!("no problem at {path}: {problems:?}"))
    };
    assert_eq!(at("inputs[0] 'a'.terms[2]"), (6, 3), "{problems:?}");
    assert_eq!(at("rules[1]"), (16, 3), "{problems:?}");
    assert!(problems.iter().all(|p| p.0 > 1), "{problems:?}");
}

/// The same in a MATLAB FIS file: a duplicate membership function at its `MFn=` line.
#[test]
fn fis_meaning_errors_are_located_at_their_line() {
    let text = "[System]\nName='dup'\nType='mamdani'\nNumInputs=1\nNumOutputs=1\nNumRules=1\n\
AndMethod='min'\nOrMethod='max'\nImpMethod='min'\nAggMethod='max'\nDefuzzMethod='centroid'\n\n\
[Input1]\nName='a'\nRange=[0 1]\nNumMFs=2\nMF1='lo':'trimf',[0 0.2 0.5]\nMF2='lo':'gaussmf',[0 0.5]\n\n\
[Output1]\nName='y'\nRange=[0 1]\nNumMFs=1\nMF1='lo':'trimf',[0 0.5 1]\n\n[Rules]\n1, 1 (1) : 1\n";
    let problems = imported_problems(text, fuzzy_engine::formats::Format::Fis, "dup.fis");
    assert!(!problems.is_empty());
    for p in &problems {
        assert_eq!((p.0, p.1), (18, 1), "{problems:?}");
        assert!(p.2.starts_with("inputs[0] 'a'.terms[1]"), "{problems:?}");
    }
}

/// The same in an IEC 61131-7 FCL file: a duplicate term at its `TERM` line.
#[test]
fn fcl_meaning_errors_are_located_at_their_line() {
    let text = [
        "FUNCTION_BLOCK dup",
        "VAR_INPUT",
        "  a : REAL;",
        "END_VAR",
        "VAR_OUTPUT",
        "  y : REAL;",
        "END_VAR",
        "FUZZIFY a",
        "  RANGE := (0 .. 1);",
        "  TERM lo := Triangle 0 0.2 0.5;",
        "  TERM lo := Triangle 0.5 0.8 1;",
        "END_FUZZIFY",
        "DEFUZZIFY y",
        "  RANGE := (0 .. 1);",
        "  TERM lo := Triangle 0 0.5 1;",
        "  METHOD : COG;",
        "END_DEFUZZIFY",
        "RULEBLOCK rb",
        "  AND : MIN;",
        "  RULE 1 : IF a IS lo THEN y IS lo;",
        "END_RULEBLOCK",
        "END_FUNCTION_BLOCK",
    ]
    .join("\n");
    let problems = imported_problems(&text, fuzzy_engine::formats::Format::Fcl, "dup.fcl");
    assert!(!problems.is_empty());
    for p in &problems {
        assert_eq!((p.0, p.1), (11, 3), "{problems:?}");
        assert!(p.2.starts_with("inputs[0] 'a'.terms[1]"), "{problems:?}");
    }
}
