//! The formal properties: hand-made rule bases that break each one, and the paper's system,
//! which has them all.

use fuzzy_engine::analysis::{Direction, Gap, Options};
use fuzzy_engine::{load_str, Analysis};

const PARK: &str = include_str!("../../rulesets/park.ron");
const LIST: &str = include_str!("../../rulesets/park-list.ron");

fn analyse(text: &str) -> Analysis {
    let loaded = load_str(text, "t.ron").expect("valid ruleset");
    Analysis::of(
        &loaded,
        Options {
            grid: 61,
            ..Options::default()
        },
    )
    .expect("analyses")
}

fn edit(text: &str, from: &str, to: &str) -> String {
    assert_eq!(text.matches(from).count(), 1, "'{from}' must occur once");
    text.replacen(from, to, 1)
}

/// Row ZO of Table 1 with its PS column cell changed to `cell`.
fn park_with_zo_ps(cell: &str) -> String {
    let row = r#"("ZO", [ "NM", "NMS",  "NS",  "ZO",  "PS", "PMS",  "PM"]),"#;
    edit(
        PARK,
        row,
        &format!(r#"("ZO", [ "NM", "NMS",  "NS",  "ZO", "{cell}", "PMS",  "PM"]),"#),
    )
}

#[test]
fn park_has_every_property() {
    let a = analyse(PARK);
    assert!(a.violations().is_empty(), "{:?}", a.violations());
    assert!(a.promised && a.promises.monotone && a.promises.odd);
    // Coverage: the worst point sits where two pairs of terms cross at 0.5.
    assert!(
        (a.coverage.worst_strength - 0.5).abs() < 1e-9,
        "{}",
        a.coverage.worst_strength
    );
    assert!(
        a.coverage.method.starts_with("piecewise linear"),
        "{}",
        a.coverage.method
    );
    assert!(a.conflicts.is_empty());
    assert!(a.jumps.is_empty());
    assert!(a.gaps.is_empty());
    let t = &a.tables[0];
    assert_eq!(t.along_columns, ("EOD".to_string(), Direction::Increasing));
    assert_eq!(t.along_rows, ("EOA".to_string(), Direction::Increasing));
    assert!(
        a.surface
            .iter()
            .all(|s| s.direction == Direction::Increasing),
        "{:?}",
        a.surface
    );
    assert!(a.symmetry.is_odd(1e-9), "{:?}", a.symmetry);
    assert_eq!(a.reach, vec![("CTE".to_string(), -3.0, 3.0)]);
    // Gains: at least the slope of the linear part (0.5 CTE per 0.35 m, per 20 deg), and finite.
    let g = |input: &str| {
        a.gains
            .iter()
            .find(|g| g.input.0 == input)
            .map(|g| g.max_slope)
            .unwrap_or(0.0)
    };
    assert!(
        g("EOD") >= 0.5 / 0.35 - 1e-9 && g("EOD") < 10.0,
        "{}",
        g("EOD")
    );
    assert!(
        g("EOA") >= 0.5 / 20.0 - 1e-9 && g("EOA") < 1.0,
        "{}",
        g("EOA")
    );
    let report = a.to_string();
    assert!(report.contains("coverage: ok"), "{report}");
    assert!(report.contains("symmetry: odd"), "{report}");
}

#[test]
fn coverage_gap_is_found_with_its_point() {
    // ZO narrowed to +-0.1 m and its neighbours pulled back: EOD = +-0.15 m fires nothing.
    let text = edit(
        PARK,
        r#"(name: "ZO", mf: Triangle(a: -0.35, b: 0.0, c: 0.35))"#,
        r#"(name: "ZO", mf: Triangle(a: -0.1, b: 0.0, c: 0.1))"#,
    );
    let text = edit(
        &text,
        r#"(name: "NS", mf: Triangle(a: -0.7, b: -0.35, c: 0.0))"#,
        r#"(name: "NS", mf: Triangle(a: -0.7, b: -0.35, c: -0.2))"#,
    );
    let a = analyse(&text);
    assert_eq!(a.coverage.worst_strength, 0.0);
    let eod = a.coverage.worst_point[0];
    assert!((-0.2..=-0.1).contains(&eod), "worst EOD {eod}");
    assert!(
        a.violations()
            .iter()
            .any(|v| v.starts_with("coverage 0.0000 below 0.5")),
        "{:?}",
        a.violations()
    );
}

#[test]
fn conflicting_rules_are_named() {
    let from = r#"Rule(if: And([Is("EOA", "ZO"), Is("EOD", "PS")]), then: [("CTE", "PS")]),"#;
    let text = edit(LIST, from, &format!("{from}\n        Rule(if: And([Is(\"EOD\", \"PS\"), Is(\"EOA\", \"ZO\")]), then: [(\"CTE\", \"PM\")], weight: 0.5),"));
    let a = analyse(&text);
    assert_eq!(a.conflicts.len(), 1, "{:?}", a.conflicts);
    let c = &a.conflicts[0];
    assert_eq!(c.first.0.to_string(), "rules[25]");
    assert_eq!(c.second.0.to_string(), "rules[26]");
    assert_eq!(
        (c.first.1.as_str(), c.second.1.as_str()),
        ("CTE is PS", "CTE is PM")
    );
    assert_eq!(c.second.2, 0.5);
    assert!(a.to_string().contains("consistency: VIOLATED: 1 conflicts"));
}

#[test]
fn one_broken_cell_breaks_continuity_monotonicity_and_symmetry() {
    let a = analyse(&park_with_zo_ps("NS"));
    // ZO ZO (ZO) -> ZO PS (NS) is one step; ZO PS (NS) -> ZO PM (PMS) is three.
    let j: Vec<_> = a
        .jumps
        .iter()
        .map(|j| {
            (
                j.from.0.as_str(),
                j.from.1.as_str(),
                j.to.0.as_str(),
                j.to.1.as_str(),
                j.steps,
            )
        })
        .collect();
    assert!(j.contains(&("ZO", "PS", "ZO", "PM", 3)), "{j:?}");
    assert!(j.contains(&("ZO", "PS", "PS", "PS", 3)), "{j:?}");
    assert_eq!(
        j.len(),
        2,
        "the two other neighbours are one step away: {j:?}"
    );
    let t = &a.tables[0];
    assert_eq!(t.along_columns.1, Direction::Mixed);
    assert!(
        t.violations
            .iter()
            .any(|v| v.contains("[ZO][ZO] ZO -> [ZO][PS] NS")),
        "{:?}",
        t.violations
    );
    assert!(a
        .surface
        .iter()
        .any(|s| s.direction == Direction::Mixed && s.worst_violation > 0.1));
    assert!(!a.symmetry.is_odd(1e-9));
    assert_eq!(
        a.symmetry.unmirrored_rules.len(),
        2,
        "{:?}",
        a.symmetry.unmirrored_rules
    );
    let v = a.violations();
    assert!(v.iter().any(|v| v.starts_with("continuity")));
    assert!(v.iter().any(|v| v.starts_with("monotone promised")));
    assert!(v.iter().any(|v| v == "odd symmetry promised but not held"));
}

#[test]
fn empty_cells_and_unused_terms_are_incomplete() {
    let a = analyse(&park_with_zo_ps("-"));
    assert!(
        a.gaps.contains(&Gap::EmptyCell {
            table: 0,
            row: "ZO".into(),
            column: "PS".into()
        }),
        "{:?}",
        a.gaps
    );
    // A list rule base without the seven rules on EOD is PB: PB unused, and PBX (PB and PB)
    // no longer concluded.
    let without_pb: String = LIST
        .lines()
        .filter(|l| !l.contains(r#"Is("EOD", "PB")"#))
        .collect::<Vec<_>>()
        .join("\n");
    let a = analyse(&without_pb);
    assert!(
        a.gaps.contains(&Gap::UnusedInputTerm {
            input: "EOD".into(),
            term: "PB".into()
        }),
        "{:?}",
        a.gaps
    );
    assert!(
        a.gaps.contains(&Gap::UnusedOutputTerm {
            output: "CTE".into(),
            term: "PBX".into()
        }),
        "{:?}",
        a.gaps
    );
    assert_eq!(a.gaps.len(), 2, "{:?}", a.gaps);
    assert!(a.to_string().contains("completeness: VIOLATED"));
}

#[test]
fn a_lopsided_term_breaks_symmetry_only() {
    let text = edit(
        PARK,
        r#"(name: "PS", mf: Triangle(a: 0.0, b: 0.35, c: 0.7))"#,
        r#"(name: "PS", mf: Triangle(a: 0.0, b: 0.4, c: 0.7))"#,
    );
    let a = analyse(&text);
    assert_eq!(
        a.symmetry.unmirrored_terms,
        vec!["EOD.NS vs PS".to_string(), "EOD.PS vs NS".to_string()]
    );
    assert!(a.symmetry.unmirrored_rules.is_empty());
    assert!(a.symmetry.surface_worst[0].1 > 1e-3);
    assert!(a.jumps.is_empty() && a.conflicts.is_empty());
}

#[test]
fn gain_of_a_linear_system_is_its_slope() {
    // y = 2 x on [-1, 1]: a triangle partition with outputs at the doubled peaks.
    let text = r#"(
    name: "linear",
    inputs: [(name: "x", unit: "m", universe: (min: -1.0, max: 1.0), terms: [
        (name: "N", mf: Triangle(a: -2.0, b: -1.0, c: 0.0)),
        (name: "Z", mf: Triangle(a: -1.0, b: 0.0, c: 1.0)),
        (name: "P", mf: Triangle(a: 0.0, b: 1.0, c: 2.0)),
    ])],
    outputs: [(name: "y", universe: (min: -2.0, max: 2.0), defuzzifier: WeightedAverage, terms: [
        (name: "N", mf: Triangle(a: -3.0, b: -2.0, c: -1.0)),
        (name: "Z", mf: Triangle(a: -1.0, b: 0.0, c: 1.0)),
        (name: "P", mf: Triangle(a: 1.0, b: 2.0, c: 3.0)),
    ])],
    rules: [
        Rule(if: Is("x", "N"), then: [("y", "N")]),
        Rule(if: Is("x", "Z"), then: [("y", "Z")]),
        Rule(if: Is("x", "P"), then: [("y", "P")]),
    ],
)"#;
    let a = analyse(text);
    assert!(
        (a.gains[0].max_slope - 2.0).abs() < 1e-9,
        "{}",
        a.gains[0].max_slope
    );
    assert_eq!(a.reach, vec![("y".to_string(), -2.0, 2.0)]);
    assert!(a.tables.is_empty());
    assert!(a.symmetry.is_odd(1e-9));
    assert!(
        a.to_string().contains("gain: |dy/dx| <= 2.0000 per m"),
        "{a}"
    );
}
