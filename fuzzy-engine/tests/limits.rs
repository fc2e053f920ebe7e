//! Inputs that used to overflow the stack or panic: deeply nested and long-hedged rules in every
//! format, universes too wide to sample, and values that are not finite. Each is refused with
//! its file, line and column, or evaluates without a panic.
//!
//! The cases run on a thread with a small stack (256 KiB, like a worker thread that reloads a
//! ruleset), so that a recursion which the limits do not stop fails here instead of passing on
//! the main thread's 8 MiB.

use std::path::Path;

use fuzzy_engine::formats::{import_str, Format};
use fuzzy_engine::{from_system, load_str, Antecedent, LoadError, MembershipFunction, MAX_NESTING};

const STACK: usize = 256 * 1024;

/// Runs `f` on a thread with a small stack and returns its result.
fn small_stack<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    std::thread::Builder::new()
        .stack_size(STACK)
        .spawn(f)
        .expect("spawns")
        .join()
        .expect("no panic")
}

/// A one-input FLL system whose only rule has the condition `condition` (on line 12).
fn fll(condition: &str) -> String {
    format!(
        "Engine: deep
InputVariable: x
  range: 0 1
  term: lo Ramp 1 0
  term: hi Ramp 0 1
OutputVariable: y
  range: 0 1
  defuzzifier: Centroid 100
  default: nan
  term: a Triangle 0 0.5 1
RuleBlock: r
  rule: if {condition} then y is a
"
    )
}

/// The same system in FCL, the rule on line 19.
fn fcl(condition: &str) -> String {
    format!(
        "FUNCTION_BLOCK deep
VAR_INPUT
  x: REAL;
END_VAR
VAR_OUTPUT
  y: REAL;
END_VAR
FUZZIFY x
  RANGE := (0 .. 1);
  TERM lo := Ramp 1 0;
  TERM hi := Ramp 0 1;
END_FUZZIFY
DEFUZZIFY y
  RANGE := (0 .. 1);
  TERM a := Triangle 0 0.5 1;
  METHOD : COG;
END_DEFUZZIFY
RULEBLOCK
  RULE 1 : if {condition} then y is a
END_RULEBLOCK
END_FUNCTION_BLOCK
"
    )
}

fn parens(n: usize) -> String {
    format!("{}x is hi{}", "(".repeat(n), ")".repeat(n))
}

fn hedges(n: usize) -> String {
    format!("x is {}hi", "very ".repeat(n))
}

/// `x is hi and (x is hi and (... x is hi and x is lo))`: `n` parentheses, nesting `n + 1`.
fn groups(n: usize) -> String {
    let mut s = "x is hi and x is lo".to_string();
    for _ in 0..n {
        s = format!("x is hi and ({s})");
    }
    s
}

/// The error of importing `text` as `format`, as shown to the user, or "loads".
fn import_message(text: String, format: Format, file: &'static str) -> String {
    small_stack(move || {
        match import_str(&text, format, Path::new(file))
            .and_then(|i| from_system(i.system, "", file))
        {
            Ok(loaded) => {
                let mut ev = loaded.evaluator();
                // At 1 every hedge of `hi` is 1, at 0.5 `hi and lo` is 0.5: one of them fires.
                assert!(ev.evaluate(&[1.0]).is_ok() || ev.evaluate(&[0.5]).is_ok());
                "loads".to_string()
            }
            Err(e) => e.to_string(),
        }
    })
}

/// The 1-based column of the `nth` (from 1) occurrence of `needle` in `line`.
fn column(line: &str, needle: &str, nth: usize) -> usize {
    let at = line
        .match_indices(needle)
        .nth(nth - 1)
        .map(|(i, _)| i)
        .expect("occurs");
    line[..at].chars().count() + 1
}

#[test]
fn fll_rule_with_3000_parentheses_is_refused_at_the_65th() {
    let text = fll(&parens(3000));
    let line = text.lines().nth(11).expect("rule line").to_string();
    let col = column(&line, "(", MAX_NESTING + 1);
    assert_eq!(
        import_message(text, Format::Fll, "deep.fll"),
        format!("deep.fll:12:{col}: rule: parentheses nested deeper than 64 levels")
    );
    // The limit itself is allowed.
    assert_eq!(
        import_message(fll(&parens(64)), Format::Fll, "deep.fll"),
        "loads"
    );
    assert_eq!(
        import_message(fll(&parens(65)), Format::Fll, "deep.fll"),
        format!("deep.fll:12:{col}: rule: parentheses nested deeper than 64 levels")
    );
}

#[test]
fn fll_rule_with_6000_hedges_is_refused_at_the_65th() {
    let text = fll(&hedges(6000));
    let line = text.lines().nth(11).expect("rule line").to_string();
    let col = column(&line, "very", MAX_NESTING + 1);
    assert_eq!(
        import_message(text, Format::Fll, "deep.fll"),
        format!("deep.fll:12:{col}: rule: hedges on 'x' nested deeper than 64 levels")
    );
    assert_eq!(
        import_message(fll(&hedges(64)), Format::Fll, "deep.fll"),
        "loads"
    );
    // NOT counts like a hedge.
    let nots = format!("x is {}hi", "not ".repeat(6000));
    let message = import_message(fll(&nots), Format::Fll, "deep.fll");
    assert!(
        message.starts_with("deep.fll:12:") && message.ends_with("nested deeper than 64 levels"),
        "{message}"
    );
}

#[test]
fn fll_rule_whose_groups_nest_deeper_than_64_is_refused() {
    assert_eq!(
        import_message(fll(&groups(63)), Format::Fll, "deep.fll"),
        "loads"
    );
    // 64 parentheses are allowed, but the and-groups inside them nest 65 deep.
    assert_eq!(
        import_message(fll(&groups(64)), Format::Fll, "deep.fll"),
        "deep.fll:12:12: rule: the condition is nested deeper than 64 levels"
    );
}

#[test]
fn fcl_rules_nested_too_deep_are_refused_with_their_column() {
    let text = fcl(&parens(3000));
    let line = text.lines().nth(18).expect("rule line").to_string();
    let col = column(&line, "(", MAX_NESTING + 1);
    assert_eq!(
        import_message(text, Format::Fcl, "deep.fcl"),
        format!("deep.fcl:19:{col}: RULE: parentheses nested deeper than 64 levels")
    );
    let text = fcl(&hedges(6000));
    let line = text.lines().nth(18).expect("rule line").to_string();
    let col = column(&line, "very", MAX_NESTING + 1);
    assert_eq!(
        import_message(text, Format::Fcl, "deep.fcl"),
        format!("deep.fcl:19:{col}: RULE: hedges on 'x' nested deeper than 64 levels")
    );
    assert_eq!(
        import_message(fcl(&parens(64)), Format::Fcl, "deep.fcl"),
        "loads"
    );
}

/// A RON system whose one list rule has `condition`.
fn ron(condition: &str) -> String {
    format!(
        r#"(
    name: "deep",
    inputs: [(name: "x", universe: (min: 0.0, max: 1.0), terms: [
        (name: "lo", mf: Ramp(start: 1.0, end: 0.0)),
        (name: "hi", mf: Ramp(start: 0.0, end: 1.0)),
    ])],
    outputs: [(name: "y", universe: (min: 0.0, max: 1.0), defuzzifier: Centroid(resolution: 100),
        terms: [(name: "a", mf: Triangle(a: 0.0, b: 0.5, c: 1.0))])],
    rules: [
        Rule(if: {condition}, then: [("y", "a")]),
    ],
)"#
    )
}

fn nots(n: usize) -> String {
    format!("{}Is(\"x\", \"hi\"){}", "Not(".repeat(n), ")".repeat(n))
}

#[test]
fn ron_condition_nested_3000_deep_is_a_located_syntax_error() {
    let text = ron(&nots(3000));
    let e = small_stack(move || {
        load_str(&text, "deep.ron")
            .map(|_| ())
            .map_err(|e| e.to_string())
    })
    .expect_err("refused");
    // ron stops at its recursion limit, on the rule's line, inside the nesting.
    assert!(e.starts_with("deep.ron:10:"), "{e}");
    assert!(e.contains("recursion limit"), "{e}");
}

#[test]
fn ron_stops_nesting_before_the_engine_limit() {
    // Each Not( is two of ron's 128 recursion levels: ron refuses a condition ~60 deep
    // itself, so from RON only code-built systems can reach MAX_NESTING (next test).
    let text = ron(&nots(50));
    let loads = small_stack(move || {
        load_str(&text, "deep.ron")
            .map(|l| l.system.rules.len())
            .map_err(|e| e.to_string())
    });
    assert_eq!(loads, Ok(1));
    let text = ron(&nots(MAX_NESTING + 1));
    let e = small_stack(move || {
        load_str(&text, "deep.ron")
            .map(|_| ())
            .map_err(|e| e.to_string())
    })
    .expect_err("refused");
    assert!(e.starts_with("deep.ron:10:"), "{e}");
    assert!(e.contains("recursion limit"), "{e}");
}

#[test]
fn a_deep_condition_built_in_code_is_refused_by_from_system() {
    let system = small_stack(|| {
        let mut loaded = load_str(&ron(&nots(1)), "deep.ron").expect("loads");
        let mut a = Antecedent::Is("x".into(), "hi".into());
        for _ in 0..2000 {
            a = Antecedent::Not(Box::new(a));
        }
        assert_eq!(a.nesting(), 2000);
        if let fuzzy_engine::RuleItem::Rule(r) = &mut loaded.system.rules[0] {
            r.antecedent = a;
        }
        let e = from_system(loaded.system, "", "built").expect_err("refused");
        e.to_string()
    });
    assert!(
        system.contains("rules[0].if: the condition is nested 2000 levels deep"),
        "{system}"
    );
}

#[test]
fn a_universe_1e308_wide_is_refused_in_every_format() {
    // RON: at the universe, with its path.
    let text = ron("Is(\"x\", \"hi\")").replace(
        "universe: (min: 0.0, max: 1.0), terms: [\n",
        "universe: (min: -1e308, max: 1e308), terms: [\n",
    );
    match load_str(&text, "wide.ron") {
        Err(LoadError::Invalid { problems, .. }) => {
            assert_eq!(problems.len(), 1, "{problems:#?}");
            let p = &problems[0];
            assert_eq!(p.path, "inputs[0] 'x'.universe");
            assert!(
                p.message.contains("finite width, got [-1e308, 1e308]"),
                "{}",
                p.message
            );
            let line = text.lines().nth(2).expect("line 3");
            assert_eq!((p.line, p.column), (3, column(line, "(min: -1e308", 1)));
        }
        other => panic!("expected a validation error, got {other:?}"),
    }
    let fll_text = fll("x is hi").replace(
        "  range: 0 1\n  term: lo",
        "  range: -1e308 1e308\n  term: lo",
    );
    assert_eq!(
        import_message(fll_text, Format::Fll, "wide.fll"),
        "wide.fll:3:1: range [-1e308, 1e308] is too wide: max - min overflows to inf"
    );
    let fcl_text = fcl("x is hi").replacen("RANGE := (0 .. 1);", "RANGE := (-1e308 .. 1e308);", 1);
    assert_eq!(
        import_message(fcl_text, Format::Fcl, "wide.fcl"),
        "wide.fcl:9:1: RANGE: range [-1e308, 1e308] is too wide: max - min overflows to inf"
    );
    let fis_text = "[System]\nName='w'\nType='mamdani'\n\n[Input1]\nName='x'\nRange=[-1e308 1e308]\nNumMFs=1\nMF1='a':'trimf',[0 0.5 1]\n";
    assert_eq!(
        import_message(fis_text.to_string(), Format::Fis, "wide.fis"),
        "wide.fis:7:1: range [-1e308, 1e308] is too wide: max - min overflows to inf"
    );
}

#[test]
fn a_1e308_wide_universe_with_points_is_refused_not_a_panic() {
    // Sampling such a universe steps by inf: every sample was NaN, and Points indexed with it.
    let text = ron("Is(\"x\", \"hi\")")
        .replace(
            "universe: (min: 0.0, max: 1.0), terms: [\n",
            "universe: (min: -1e308, max: 1e308), terms: [\n",
        )
        .replace(
            "mf: Ramp(start: 0.0, end: 1.0)",
            "mf: Points([(0.0, 0.0), (1.0, 1.0)])",
        );
    let e = small_stack(move || {
        load_str(&text, "wide.ron")
            .map(|_| ())
            .map_err(|e| e.to_string())
    })
    .expect_err("refused");
    assert!(
        e.contains("wide.ron:3:")
            && e.contains("inputs[0] 'x'.universe: universe must have a finite width"),
        "{e}"
    );
}

#[test]
fn numbers_that_are_not_finite_are_refused_at_their_line() {
    let text = fll("x is hi").replace("term: a Triangle 0 0.5 1", "term: a Triangle 0 0.5 inf");
    assert_eq!(
        import_message(text, Format::Fll, "inf.fll"),
        "inf.fll:10:1: term 'a': Triangle has a parameter that is not a finite number (inf)"
    );
    let text = fll("x is hi").replace("range: 0 1\n  term: lo", "range: nan 1\n  term: lo");
    assert_eq!(
        import_message(text, Format::Fll, "nan.fll"),
        "nan.fll:3:1: range [NaN, 1.0] must have finite min < max"
    );
    let text = fll("x is hi").replace("default: nan", "default: -inf");
    assert_eq!(
        import_message(text, Format::Fll, "inf.fll"),
        "inf.fll:9:1: default '-inf' is not a finite number or nan"
    );
    let text = fcl("x is hi").replace("TERM a := Triangle 0 0.5 1;", "TERM a := (0, 0) (nan, 1);");
    assert_eq!(
        import_message(text, Format::Fcl, "nan.fcl"),
        "nan.fcl:15:1: TERM a: Points has a parameter that is not a finite number (NaN)"
    );
    let fis = "[System]\nName='w'\nType='mamdani'\n\n[Input1]\nName='x'\nRange=[0 1]\nNumMFs=1\nMF1='a':'gaussmf',[inf 0.5]\n";
    assert_eq!(
        import_message(fis.to_string(), Format::Fis, "inf.fis"),
        "inf.fis:9:1: MF1 'a': Gaussian has a parameter that is not a finite number (inf)"
    );
}

#[test]
fn points_membership_of_nan_is_zero_not_a_panic() {
    let p = MembershipFunction::Points(vec![(0.0, 0.0), (1.0, 1.0), (2.0, 0.0)]);
    assert_eq!(p.eval(f64::NAN), 0.0);
    assert_eq!(p.eval(f64::INFINITY), 0.0);
    assert_eq!(p.eval(f64::NEG_INFINITY), 0.0);
    assert!((p.eval(0.5) - 0.5).abs() < 1e-12);
}

#[test]
fn a_widest_finite_universe_evaluates_at_any_input() {
    // max - min = 1.6e308 is finite: sampled and evaluated without NaN or panic.
    let text = fll("x is hi").replace(
        "range: 0 1\n  term: lo Ramp 1 0\n  term: hi Ramp 0 1",
        "range: -8e307 8e307\n  term: lo Ramp 1 0\n  term: hi Discrete -8e307 0 0 0.5 8e307 1",
    );
    let ok = small_stack(move || {
        let loaded = import_str(&text, Format::Fll, Path::new("wide.fll"))
            .and_then(|i| from_system(i.system, "", "wide.fll"))
            .expect("loads");
        let mut ev = loaded.evaluator();
        for x in [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MAX,
            1e308,
            -1e308,
            0.0,
            8e307,
        ] {
            // The file declares `default: nan`: NaN where no rule fires, finite elsewhere.
            let declared_nan = loaded.engine.outputs()[0].default.is_some_and(f64::is_nan);
            if let Ok(y) = ev.evaluate(&[x]) {
                assert!(y[0].is_finite() || declared_nan, "{x} -> {y:?}");
            }
        }
        ev.evaluate(&[f64::NAN]).is_err()
    });
    assert!(ok, "a NaN input is an error");
}

#[test]
fn fis_rule_indices_that_are_not_term_numbers_are_refused() {
    let fis = "[System]\nName='w'\nType='mamdani'\n\n[Input1]\nName='x'\nRange=[0 1]\nNumMFs=1\nMF1='a':'trimf',[0 0.5 1]\n\n[Output1]\nName='y'\nRange=[0 1]\nNumMFs=1\nMF1='b':'trimf',[0 0.5 1]\n\n[Rules]\nINDEX, 1 (1) : 1\n";
    // -1e308 became i64::MIN, whose absolute value overflowed in the message: a panic.
    for (index, why) in [
        ("-1e308", "'-1e308' is not an index"),
        ("inf", "'inf' is not an index"),
        ("nan", "'nan' is not an index"),
        ("-2", "input 'x' has no term 2"),
    ] {
        let text = fis.replace("INDEX", index);
        assert_eq!(
            import_message(text, Format::Fis, "i.fis"),
            format!("i.fis:18:1: rule '{index}, 1 (1) : 1': {why}")
        );
    }
}
