//! Evaluation semantics, against values computed by hand.

use fuzzy_engine::{load_file, load_str, Antecedent, EvalError, Evaluator};

const PARK: &str = "../rulesets/park.ron";

/// A one-input, one-output system whose output terms and operators are spliced in.
fn single(output_terms: &str, defuzzifier: &str, operators: &str, rules: &str) -> String {
    format!(
        r#"(
    name: "t",
    operators: ({operators}),
    inputs: [(name: "x", universe: (min: 0.0, max: 1.0), terms: [
        (name: "LO", mf: Triangle(a: -1.0, b: 0.0, c: 1.0)),
        (name: "HI", mf: Triangle(a: 0.0, b: 1.0, c: 2.0)),
    ])],
    outputs: [(name: "y", universe: (min: 0.0, max: 10.0), defuzzifier: {defuzzifier}, terms: [{output_terms}])],
    rules: [{rules}],
)"#
    )
}

fn eval1(text: &str, x: f64) -> f64 {
    let loaded = load_str(text, "t.ron").expect("valid");
    let mut ev = loaded.evaluator();
    ev.evaluate(&[x]).expect("evaluates")[0]
}

#[test]
fn park_at_a_hand_computed_point() {
    // EOD = 0.3 m: ZO 1/7, PS 6/7. EOA = -2 deg: NS 0.1, ZO 0.9. Fired cells (EOA, EOD):
    // (NS,ZO)->NS 0.1, (NS,PS)->ZO 0.1, (ZO,ZO)->ZO 1/7, (ZO,PS)->PS 6/7. Max per term:
    // NS 0.1, ZO 1/7, PS 6/7; eq 3-5 over the peaks -0.5, 0, 0.5.
    let loaded = load_file(PARK).expect("park.ron");
    let mut ev = loaded.evaluator();
    let cte = ev.evaluate(&[0.3, -2.0]).expect("evaluates")[0];
    let (ns, zo, ps) = (0.1, 1.0 / 7.0, 6.0 / 7.0);
    let expected = (-0.5 * ns + 0.5 * ps) / (ns + zo + ps);
    assert!((cte - expected).abs() < 1e-12, "{cte} vs {expected}");
    // Centred, the output is exactly zero; both errors at PB give PBX = 3.
    assert_eq!(ev.evaluate(&[0.0, 0.0]).expect("evaluates")[0], 0.0);
    assert!((ev.evaluate(&[1.2, 70.0]).expect("evaluates")[0] - 3.0).abs() < 1e-12);
}

#[test]
fn out_of_universe_inputs_are_clamped_and_reported() {
    let loaded = load_file(PARK).expect("park.ron");
    let mut ev = loaded.evaluator();
    let at_edge = ev.evaluate(&[1.75, -90.0]).expect("evaluates")[0];
    assert!(!ev.status().was_clamped(0) && !ev.status().was_clamped(1));
    let beyond = ev.evaluate(&[9.0, -400.0]).expect("evaluates")[0];
    assert_eq!(beyond, at_edge);
    assert!(ev.status().was_clamped(0) && ev.status().was_clamped(1));
}

#[test]
fn nan_input_is_an_error_not_a_nan_output() {
    let loaded = load_file(PARK).expect("park.ron");
    let mut ev = loaded.evaluator();
    assert_eq!(
        ev.evaluate(&[f64::NAN, 0.0]),
        Err(EvalError::NanInput {
            input: "EOD".into()
        })
    );
    assert_eq!(
        ev.evaluate(&[0.0]),
        Err(EvalError::Arity {
            what: "inputs",
            expected: 2,
            got: 1
        })
    );
    // Infinite inputs are clamped like any other out-of-range value.
    assert!(ev
        .evaluate(&[f64::INFINITY, f64::NEG_INFINITY])
        .expect("evaluates")[0]
        .is_finite());
}

#[test]
fn integral_defuzzifiers_on_one_symmetric_term() {
    let terms = r#"(name: "MID", mf: Triangle(a: 2.0, b: 5.0, c: 8.0))"#;
    let rules = r#"Rule(if: Is("x", "LO"), then: [("y", "MID")])"#;
    for d in [
        "Centroid(resolution: 1000)",
        "Bisector(resolution: 1000)",
        "MeanOfMaximum(resolution: 1000)",
    ] {
        let y = eval1(&single(terms, d, "", rules), 0.5);
        assert!((y - 5.0).abs() < 1e-9, "{d}: {y}");
    }
    // Clipped at 0.5 the plateau runs from 3.5 to 6.5: smallest and largest of maximum sit at
    // the first and last samples inside it (midpoints of 0.01-wide cells).
    let s = eval1(
        &single(terms, "SmallestOfMaximum(resolution: 1000)", "", rules),
        0.5,
    );
    let l = eval1(
        &single(terms, "LargestOfMaximum(resolution: 1000)", "", rules),
        0.5,
    );
    assert!((s - 3.505).abs() < 1e-9, "{s}");
    assert!((l - 6.495).abs() < 1e-9, "{l}");
}

#[test]
fn centroid_of_an_asymmetric_set_matches_the_integral() {
    // A right triangle 0..10 rising: centroid 2/3 of the way, 6.667; the midpoint sum at
    // resolution 10000 is within 1e-6 of it.
    let terms = r#"(name: "UP", mf: Points([(0.0, 0.0), (10.0, 1.0)]))"#;
    let rules = r#"Rule(if: Is("x", "LO"), then: [("y", "UP")])"#;
    let y = eval1(
        &single(terms, "Centroid(resolution: 10000)", "", rules),
        0.0,
    );
    assert!((y - 20.0 / 3.0).abs() < 1e-6, "{y}");
}

#[test]
fn weighted_average_and_sum_use_term_peaks() {
    let terms = r#"(name: "A", mf: Triangle(a: 0.0, b: 2.0, c: 4.0)), (name: "B", mf: Trapezoid(a: 6.0, b: 7.0, c: 9.0, d: 10.0))"#;
    let rules = r#"Rule(if: Is("x", "LO"), then: [("y", "A")]), Rule(if: Is("x", "HI"), then: [("y", "B")])"#;
    // x = 0.25: LO 0.75, HI 0.25; peaks 2 and 8.
    let wa = eval1(&single(terms, "WeightedAverage", "", rules), 0.25);
    assert!((wa - (0.75 * 2.0 + 0.25 * 8.0)).abs() < 1e-12, "{wa}");
    let ws = eval1(&single(terms, "WeightedSum", "", rules), 0.25);
    assert!((ws - 3.5).abs() < 1e-12, "{ws}");
}

#[test]
fn not_or_weights_and_operators() {
    let terms = r#"(name: "A", mf: Triangle(a: 0.0, b: 2.0, c: 4.0)), (name: "B", mf: Triangle(a: 6.0, b: 8.0, c: 10.0))"#;
    // x = 0.25: LO 0.75, HI 0.25. NOT LO = 0.25. Weight halves rule 2.
    let rules = r#"Rule(if: Not(Is("x", "LO")), then: [("y", "A")]), Rule(if: Or([Is("x", "LO"), Is("x", "HI")]), then: [("y", "B")], weight: 0.5)"#;
    // A: 0.25, B: max(0.75, 0.25) * 0.5 = 0.375.
    let wa = eval1(&single(terms, "WeightedAverage", "", rules), 0.25);
    assert!(
        (wa - (0.25 * 2.0 + 0.375 * 8.0) / 0.625).abs() < 1e-12,
        "{wa}"
    );
    // With the probabilistic sum for OR, B = (0.75 + 0.25 - 0.1875) * 0.5 = 0.40625.
    let wa = eval1(
        &single(terms, "WeightedAverage", "or: ProbabilisticSum", rules),
        0.25,
    );
    assert!(
        (wa - (0.25 * 2.0 + 0.40625 * 8.0) / 0.65625).abs() < 1e-12,
        "{wa}"
    );
    // AND with the algebraic product: LO and HI = 0.1875.
    let rules = r#"Rule(if: And([Is("x", "LO"), Is("x", "HI")]), then: [("y", "B")])"#;
    let loaded = load_str(
        &single(terms, "WeightedAverage", "and: AlgebraicProduct", rules),
        "t.ron",
    )
    .expect("valid");
    let ex = loaded.engine.explain(&[0.25]).expect("explains");
    assert!((ex.rules[0].activation - 0.1875).abs() < 1e-12);
}

#[test]
fn sum_aggregation_differs_from_maximum_where_sets_overlap() {
    let terms = r#"(name: "A", mf: Triangle(a: 0.0, b: 3.0, c: 6.0)), (name: "B", mf: Triangle(a: 4.0, b: 7.0, c: 10.0))"#;
    let rules = r#"Rule(if: Is("x", "LO"), then: [("y", "A")]), Rule(if: Is("x", "LO"), then: [("y", "B")])"#;
    let max = eval1(
        &single(
            terms,
            "Centroid(resolution: 2000)",
            "aggregation: Maximum",
            rules,
        ),
        0.0,
    );
    let sum = eval1(
        &single(
            terms,
            "Centroid(resolution: 2000)",
            "aggregation: Sum",
            rules,
        ),
        0.0,
    );
    // Both symmetric about 5: the same centroid, computed by different paths.
    assert!(
        (max - 5.0).abs() < 1e-9 && (sum - 5.0).abs() < 1e-9,
        "{max} {sum}"
    );
    let loaded = load_str(
        &single(
            terms,
            "Centroid(resolution: 2000)",
            "aggregation: Sum",
            rules,
        ),
        "t.ron",
    )
    .expect("valid");
    let ex = loaded.engine.explain(&[0.0]).expect("explains");
    let peak = ex.outputs[0]
        .aggregated
        .iter()
        .map(|p| p.1)
        .fold(0.0, f64::max);
    let loaded = load_str(
        &single(
            terms,
            "Centroid(resolution: 2000)",
            "aggregation: Maximum",
            rules,
        ),
        "t.ron",
    )
    .expect("valid");
    let ex_max = loaded.engine.explain(&[0.0]).expect("explains");
    let at5 = |e: &fuzzy_engine::Explanation| {
        e.outputs[0]
            .aggregated
            .iter()
            .min_by(|a, b| (a.0 - 5.0).abs().total_cmp(&(b.0 - 5.0).abs()))
            .map(|p| p.1)
    };
    assert!((peak - 1.0).abs() < 1e-3, "{peak}");
    // At y = 5 both terms are 1/3: the sum gives 2/3, the maximum 1/3.
    assert!((at5(&ex).unwrap_or(0.0) - 2.0 / 3.0).abs() < 2e-3);
    assert!((at5(&ex_max).unwrap_or(0.0) - 1.0 / 3.0).abs() < 2e-3);
}

#[test]
fn no_rule_fired_uses_the_default_or_reports() {
    let terms = r#"(name: "A", mf: Triangle(a: 0.0, b: 2.0, c: 4.0))"#;
    let rules = r#"Rule(if: Is("x", "HI"), then: [("y", "A")])"#;
    let text = single(terms, "Centroid(resolution: 100)", "", rules);
    let loaded = load_str(&text, "t.ron").expect("valid");
    let mut ev = loaded.evaluator();
    assert_eq!(
        ev.evaluate(&[0.0]),
        Err(EvalError::NoRuleFired { output: "y".into() })
    );
    let with_default = text.replace(
        "defuzzifier: Centroid(resolution: 100),",
        "defuzzifier: Centroid(resolution: 100), default: Some(4.5),",
    );
    assert_eq!(eval1(&with_default, 0.0), 4.5);
}

#[test]
fn several_outputs_from_one_rule() {
    let text = r#"(
    name: "two",
    inputs: [(name: "x", universe: (min: 0.0, max: 1.0), terms: [(name: "ALL", mf: Rectangle(start: 0.0, end: 1.0))])],
    outputs: [
        (name: "a", universe: (min: 0.0, max: 1.0), defuzzifier: WeightedAverage, terms: [(name: "T", mf: Singleton(value: 0.25))]),
        (name: "b", universe: (min: -1.0, max: 1.0), defuzzifier: WeightedAverage, terms: [(name: "T", mf: Singleton(value: -0.5))]),
    ],
    rules: [Rule(if: Is("x", "ALL"), then: [("a", "T"), ("b", "T")])],
)"#;
    let loaded = load_str(text, "two.ron").expect("valid");
    let mut ev = loaded.evaluator();
    assert_eq!(ev.evaluate(&[0.3]).expect("evaluates"), &[0.25, -0.5]);
}

#[test]
fn explanation_shows_why() {
    let loaded = load_file(PARK).expect("park.ron");
    let ex = loaded.engine.explain(&[0.3, -2.0]).expect("explains");
    let fired: Vec<String> = ex
        .rules
        .iter()
        .filter(|r| r.activation > 0.0)
        .map(|r| r.origin.to_string())
        .collect();
    assert_eq!(
        fired,
        [
            "rules[0].cells[NS][ZO]",
            "rules[0].cells[NS][PS]",
            "rules[0].cells[ZO][ZO]",
            "rules[0].cells[ZO][PS]"
        ]
    );
    let text = ex.to_string();
    assert!(
        text.contains("if EOA is ZO and EOD is PS then CTE is PS"),
        "{text}"
    );
    assert!(text.contains("CTE = 0.344156"), "{text}");
    // The aggregated set's maximum is the strongest term activation.
    let top = ex.outputs[0]
        .aggregated
        .iter()
        .map(|p| p.1)
        .fold(0.0, f64::max);
    assert!((top - 6.0 / 7.0).abs() < 1e-9, "{top}");
}

#[test]
fn antecedent_description_parenthesises_nested_groups() {
    let a = Antecedent::And(vec![
        Antecedent::Is("a".into(), "X".into()),
        Antecedent::Or(vec![
            Antecedent::Is("b".into(), "Y".into()),
            Antecedent::Not(Box::new(Antecedent::Is("c".into(), "Z".into()))),
        ]),
    ]);
    assert_eq!(a.describe(), "a is X and (b is Y or c is not Z)");
}

#[test]
fn surface_table_lookup_is_exact_at_nodes_and_close_between() {
    let loaded = load_file(PARK).expect("park.ron");
    let table = fuzzy_engine::SurfaceTable::build(&loaded.engine, 0, 101, 91).expect("builds");
    let mut ev = Evaluator::new(loaded.engine.clone());
    // Grid nodes: x every 0.035 m, y every 2 deg.
    for (x, y) in [(-1.75, -90.0), (0.035, 2.0), (1.75, 90.0), (0.35, -20.0)] {
        let exact = ev.evaluate(&[x, y]).expect("evaluates")[0];
        assert!((table.lookup(x, y) - exact).abs() < 1e-9, "node ({x}, {y})");
    }
    let (err, _, _) = table.error_bound(&loaded.engine, 0, 4).expect("measures");
    assert!(err < 0.05, "interpolation error {err}");
    assert!(
        err > 0.0,
        "the weighted-average surface is not bilinear, so some error must show"
    );
}
