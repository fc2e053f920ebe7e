//! `vpt rules check` on systems read rule by rule (Takagi-Sugeno, Tsukamoto): for each
//! property a small system where it holds and one where it fails.

use fuzzy_engine::analysis::weighted::Reading;
use fuzzy_engine::analysis::{Direction, Options};
use fuzzy_engine::{load_str, Analysis};

fn analyse(text: &str) -> Analysis {
    let loaded = load_str(text, "t.ron").expect("valid ruleset");
    Analysis::of(
        &loaded,
        Options {
            grid: 41,
            ..Options::default()
        },
    )
    .expect("analyses")
}

/// A two-input zero-order Takagi-Sugeno system: `x` and `y` each with terms N Z P (`x_terms`,
/// `y_terms` replace them), a 3x3 table of `cells` over the output terms `out_terms`.
fn sugeno(x_terms: &str, out_terms: &str, cells: [[&str; 3]; 3], extra: &str) -> String {
    let row = |r: [&str; 3]| format!("[\"{}\", \"{}\", \"{}\"]", r[0], r[1], r[2]);
    format!(
        r#"(
    name: "ts",
    operators: (and: Minimum, or: Maximum, implication: Minimum, aggregation: None),
    inputs: [
        (name: "x", universe: (min: -1.0, max: 1.0), terms: [{x_terms}]),
        (name: "y", universe: (min: -1.0, max: 1.0), terms: [
            (name: "N", mf: Trapezoid(a: -2.0, b: -1.0, c: -1.0, d: 0.0)),
            (name: "Z", mf: Triangle(a: -1.0, b: 0.0, c: 1.0)),
            (name: "P", mf: Trapezoid(a: 0.0, b: 1.0, c: 1.0, d: 2.0)),
        ]),
    ],
    outputs: [
        (name: "u", universe: (min: -1.0, max: 1.0), defuzzifier: WeightedAverage,
         default: 0.0, terms: [{out_terms}]),
    ],
    rules: [
        Table(rows: "x", columns: "y", output: "u", header: ["N", "Z", "P"], cells: [
            ("N", {}), ("Z", {}), ("P", {}),
        ]),
    ],
    {extra}
)"#,
        row(cells[0]),
        row(cells[1]),
        row(cells[2])
    )
}

const X_COVERING: &str = r#"
    (name: "N", mf: Trapezoid(a: -2.0, b: -1.0, c: -1.0, d: 0.0)),
    (name: "Z", mf: Triangle(a: -1.0, b: 0.0, c: 1.0)),
    (name: "P", mf: Trapezoid(a: 0.0, b: 1.0, c: 1.0, d: 2.0)),"#;

/// Z narrowed so that x in (-0.6, -0.4) and (0.4, 0.6) fires nothing.
const X_GAPPED: &str = r#"
    (name: "N", mf: Trapezoid(a: -2.0, b: -1.0, c: -1.0, d: -0.6)),
    (name: "Z", mf: Triangle(a: -0.4, b: 0.0, c: 0.4)),
    (name: "P", mf: Trapezoid(a: 0.6, b: 1.0, c: 1.0, d: 2.0)),"#;

/// Z a rectangle: the antecedent jumps at x = +-0.5.
const X_RECTANGLE: &str = r#"
    (name: "N", mf: Trapezoid(a: -2.0, b: -1.0, c: -1.0, d: 0.0)),
    (name: "Z", mf: Rectangle(start: -0.5, end: 0.5)),
    (name: "P", mf: Trapezoid(a: 0.0, b: 1.0, c: 1.0, d: 2.0)),"#;

const ODD_CONSTANTS: &str = r#"
    (name: "NB", mf: Constant(value: -0.8)),
    (name: "NS", mf: Constant(value: -0.3)),
    (name: "ZO", mf: Constant(value: 0.0)),
    (name: "PS", mf: Constant(value: 0.3)),
    (name: "PB", mf: Constant(value: 0.8)),"#;

/// Monotone along both inputs and odd.
const ODD_TABLE: [[&str; 3]; 3] = [["NB", "NS", "ZO"], ["NS", "ZO", "PS"], ["ZO", "PS", "PB"]];

#[test]
fn covering_constant_system_is_proven_continuous_bounded_monotone_and_odd() {
    let a = analyse(&sugeno(X_COVERING, ODD_CONSTANTS, ODD_TABLE, ""));
    assert!(a.violations().is_empty(), "{:?}", a.violations());
    let w = &a.weighted[0];
    assert_eq!(w.reading, Reading::TakagiSugeno);
    assert!(w.continuity_proven(), "{w:?}");
    assert!(w.vanish_exact && w.vanishes_at.is_none());
    assert!(w.jump.is_none());
    let b = w.bound.as_ref().expect("a bound for constants");
    assert_eq!((b.lo, b.hi), (-0.8, 0.8));
    assert!(w.within_bound(1e-9));
    // The reach is inside the hull and the corners reach its ends.
    assert!((w.reach.0 + 0.8).abs() < 1e-9 && (w.reach.1 - 0.8).abs() < 1e-9);
    for s in &a.surface {
        assert_eq!(s.direction, Direction::Increasing, "{s:?}");
    }
    assert!(a.symmetry.is_odd(1e-9), "{:?}", a.symmetry);
    // The table is ranked by the constants' values: monotone both ways.
    assert_eq!(a.tables[0].along_columns.1, Direction::Increasing);
    let text = a.to_string();
    assert!(text.contains("continuity: proven"), "{text}");
    assert!(text.contains("proven within [-0.8000, 0.8000]"), "{text}");
}

#[test]
fn a_gap_in_coverage_is_found_and_the_jump_to_the_default_reported() {
    let a = analyse(&sugeno(X_GAPPED, ODD_CONSTANTS, ODD_TABLE, ""));
    let w = &a.weighted[0];
    assert!(w.vanish_exact);
    let at = w.vanishes_at.as_ref().expect("vanishes in the gap");
    // The first point found: the foot of N at -0.6, where N is 0 and Z not yet positive.
    assert!(at[0].abs() >= 0.4 && at[0].abs() <= 0.6, "{at:?}");
    assert!(!w.continuity_proven());
    // Beside the gap the output is about -0.3 / +0.3 or +-0.8 but 0 inside: no jump there
    // where the neighbour is 0 (ZO); a jump where it is not.
    let j = w.jump.as_ref().expect("a jump at the gap's edge");
    assert_eq!(j.input, "x");
    assert!(j.size > 0.1, "{j:?}");
    assert!(a
        .violations()
        .iter()
        .any(|v| v.starts_with("continuity: u jumps")));
    // The default joins the proven range.
    let b = w.bound.as_ref().expect("bound");
    assert_eq!((b.lo, b.hi), (-0.8, 0.8));
}

#[test]
fn a_discontinuous_antecedent_breaks_the_proof_and_the_jump_is_found() {
    let a = analyse(&sugeno(X_RECTANGLE, ODD_CONSTANTS, ODD_TABLE, ""));
    let w = &a.weighted[0];
    assert!(
        w.unproven
            .iter()
            .any(|u| u.contains("x.Z (Rectangle) jumps")),
        "{:?}",
        w.unproven
    );
    let j = w.jump.as_ref().expect("the rectangle's edge");
    // fuzzylite compares with its tolerance 1e-6: the edge is where that comparison turns.
    assert!((j.at[0].abs() - 0.5).abs() < 2e-6, "{j:?}");
    assert!((j.size - 1.0 / 3.0).abs() < 1e-5, "{j:?}");
}

#[test]
fn a_selecting_activation_method_is_not_proven_continuous() {
    let text = sugeno(
        X_COVERING,
        ODD_CONSTANTS,
        ODD_TABLE,
        "activation: Highest(rules: 1),",
    );
    let a = analyse(&text);
    let w = &a.weighted[0];
    assert!(
        w.unproven.iter().any(|u| u.contains("Highest")),
        "{:?}",
        w.unproven
    );
    // Only the strongest rule: the output steps between constants.
    assert!(w.jump.is_some());
}

#[test]
fn monotonicity_and_symmetry_fail_where_the_constants_do() {
    let bumped = ODD_CONSTANTS.replace("value: 0.3)", "value: 0.9)");
    let a = analyse(&sugeno(X_COVERING, &bumped, ODD_TABLE, ""));
    // PS = 0.9 > PB = 0.8: the PS cells break monotonicity towards PB.
    assert!(a.surface.iter().any(|s| s.direction == Direction::Mixed));
    assert_eq!(a.tables[0].along_columns.1, Direction::Mixed);
    assert!(!a.symmetry.is_odd(1e-9));
    assert!(
        a.symmetry
            .unmirrored_terms
            .iter()
            .any(|t| t.contains("u.NS vs PS")),
        "{:?}",
        a.symmetry.unmirrored_terms
    );
    // Still continuous and inside its (wider) hull.
    assert!(a.weighted[0].continuity_proven());
    let b = a.weighted[0].bound.as_ref().expect("bound");
    assert_eq!((b.lo, b.hi), (-0.8, 0.9));
}

#[test]
fn linear_conclusions_are_bounded_by_their_planes_over_the_box_and_mirror_by_slopes() {
    // u = 0.2 x + 0.1 y -/+ 0.3 at the ends, 0.2 x + 0.1 y in the middle: odd.
    let planes = r#"
        (name: "L", mf: Linear(coefficients: [0.2, 0.1, -0.3])),
        (name: "M", mf: Linear(coefficients: [0.2, 0.1])),
        (name: "R", mf: Linear(coefficients: [0.2, 0.1, 0.3])),"#;
    let table = [["L", "L", "M"], ["L", "M", "R"], ["M", "R", "R"]];
    let a = analyse(&sugeno(X_COVERING, planes, table, ""));
    assert!(a.violations().is_empty(), "{:?}", a.violations());
    let w = &a.weighted[0];
    assert!(w.continuity_proven());
    let b = w.bound.as_ref().expect("bound");
    assert!(
        (b.lo + 0.6).abs() < 1e-12 && (b.hi - 0.6).abs() < 1e-12,
        "{b:?}"
    );
    assert!(a.symmetry.is_odd(1e-9), "{:?}", a.symmetry);
    assert!(a.unchecked_tables[0].contains("not all constants"));
    // Different slopes do not mirror.
    let skew = planes.replace("[0.2, 0.1, 0.3]", "[0.25, 0.1, 0.3]");
    let a = analyse(&sugeno(X_COVERING, &skew, table, ""));
    assert!(!a.symmetry.is_odd(1e-9));
}

#[test]
fn tsukamoto_ramps_are_bounded_and_continuous() {
    let ramps = r#"
        (name: "down", mf: Ramp(start: 0.5, end: -1.0)),
        (name: "up", mf: Ramp(start: -0.5, end: 1.0)),"#;
    let table = [
        ["down", "down", "up"],
        ["down", "up", "up"],
        ["up", "up", "up"],
    ];
    let a = analyse(&sugeno(X_COVERING, ramps, table, ""));
    let w = &a.weighted[0];
    assert_eq!(w.reading, Reading::Tsukamoto);
    assert!(w.continuity_proven(), "{w:?}");
    let b = w.bound.as_ref().expect("ramps are bounded");
    assert_eq!((b.lo, b.hi), (-1.0, 1.0));
    assert!(w.within_bound(1e-9));
    // An SShape's inverse is not proven either way.
    let s = ramps.replace(
        "Ramp(start: -0.5, end: 1.0)",
        "SShape(start: -0.5, end: 1.0)",
    );
    let a = analyse(&sugeno(X_COVERING, &s, table, ""));
    assert!(a.weighted[0].bound.is_err());
    assert!(!a.weighted[0].continuity_proven());
}

#[test]
fn rules_on_different_outputs_do_not_conflict() {
    let text = include_str!("data/park-sugeno.ron");
    let a = analyse(text);
    // The same antecedent concluding steer in one block and speed in another is no conflict;
    // `hard` beside `left` on the same output is.
    assert_eq!(a.conflicts.len(), 1, "{:?}", a.conflicts);
    assert!(a.conflicts[0].second.1.contains("hard"));
    // Its Highest-activation speed block steps between conclusions.
    let speed = a
        .weighted
        .iter()
        .find(|w| w.output == "speed")
        .expect("speed");
    assert!(speed.unproven.iter().any(|u| u.contains("Highest")));
    let steer = a
        .weighted
        .iter()
        .find(|w| w.output == "steer")
        .expect("steer");
    assert!(!steer.unproven.iter().any(|u| u.contains("Highest")));
    assert!(steer.within_bound(1e-9));
}

#[test]
fn mamdani_systems_have_no_weighted_section() {
    let a = analyse(include_str!("../../rulesets/park.ron"));
    assert!(a.weighted.is_empty() && a.unchecked_tables.is_empty());
    assert!(!a.to_string().contains("weighted outputs"));
}
