//! The parts of fuzzylite's vocabulary the independent generator
//! (`fuzzylite_vocabulary.rs`) found missing or read differently, each as a minimised system
//! with its value worked out by hand from fuzzylite 6's definitions (and checked against its
//! CLI when the vocabulary sweep ran).

use std::path::Path;

use fuzzy_engine::formats::{import_str, Format};
use fuzzy_engine::from_system;

/// The outputs of `fll` at `inputs` (NaN where an output has no value).
fn eval(fll: &str, inputs: &[f64]) -> Vec<f64> {
    let imported = import_str(fll, Format::Fll, Path::new("t.fll")).expect("imports");
    let engine = from_system(imported.system, "", "t.fll")
        .expect("valid")
        .engine;
    let mut out = vec![f64::NAN; engine.outputs().len()];
    let mut scratch = engine.scratch();
    let _ = engine.evaluate(inputs, &mut out, &mut scratch);
    out
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

const HEAD: &str =
    "Engine: t\nInputVariable: x\n  range: 0 10\n  term: A Constant 1\n  term: T Triangle 0 5 10\n";

fn output(name: &str, defuzzifier: &str, extra: &str, terms: &str) -> String {
    format!("OutputVariable: {name}\n  range: 0 10\n  defuzzifier: {defuzzifier}\n  default: nan\n{extra}{terms}")
}

const BLOCK: &str =
    "RuleBlock: b\n  conjunction: Minimum\n  disjunction: Maximum\n  implication: Minimum\n";

/// fuzzylite 6's `WeightedAverage Automatic` inverts every monotonic term, even when a
/// Takagi-Sugeno term fired first (it infers the type from the Activated term, never a
/// Constant or Linear): (1 x 5 + 0.5 x 3) / 1.5 = 13/3, not (5 + 0.5 sig(0.5)) / 1.5.
#[test]
fn automatic_weighting_inverts_monotonic_terms_whatever_fired_first() {
    let fll = format!(
        "{HEAD}{}{BLOCK}  rule: if x is A then y is L\n  rule: if x is A then y is S with 0.5\n",
        output(
            "y",
            "WeightedAverage Automatic",
            "  aggregation: none\n",
            "  term: L Linear 0 5\n  term: S Sigmoid 3 2\n"
        )
    );
    let y = eval(&fll, &[0.5])[0];
    assert!(close(y, 13.0 / 3.0), "{y}");
    // Explicitly TakagiSugeno: the Sigmoid gives its membership at w.
    let ts = fll.replace("Automatic", "TakagiSugeno");
    let sig = 1.0 / (1.0 + (-2.0f64 * (0.5 - 3.0)).exp());
    let y = eval(&ts, &[0.5])[0];
    assert!(close(y, (5.0 + 0.5 * sig) / 1.5), "{y}");
}

/// An output without an aggregation line has none in fuzzylite: a chained rule reads the sum
/// of its term's degrees (0.3 + 0.4), not their maximum.
#[test]
fn a_chained_rule_reads_the_sum_when_no_aggregation_is_written() {
    let fll = format!(
        "{HEAD}{}{}{BLOCK}  rule: if x is A then y is C with 0.3\n  rule: if x is A then y is C with 0.4\n  rule: if y is C then z is C\n",
        output("y", "WeightedSum", "", "  term: C Constant 1\n"),
        output("z", "WeightedSum", "", "  term: C Constant 1\n"),
    );
    let out = eval(&fll, &[0.5]);
    assert!(close(out[0], 0.7) && close(out[1], 0.7), "{out:?}");
}

/// A term's height scales its membership (`Triangle 0 5 10 0.5` at 2.5 is 0.25), a Discrete's
/// odd last value is its height, and a Concave's Tsukamoto inverse reads its scaled membership.
#[test]
fn heights_scale_memberships() {
    let head = "Engine: t\nInputVariable: x\n  range: 0 10\n  term: H Triangle 0 5 10 0.5\n  term: D Discrete 0 0 10 1 0.5\n";
    let fll = format!(
        "{head}{}{}{BLOCK}  rule: if x is H then y is C\n  rule: if x is D then z is C\n",
        output("y", "WeightedSum", "", "  term: C Constant 1\n"),
        output("z", "WeightedSum", "", "  term: C Constant 1\n"),
    );
    let out = eval(&fll, &[2.5]);
    assert!(close(out[0], 0.25) && close(out[1], 0.125), "{out:?}");
}

/// `enabled: false`: a condition on a disabled input is 0 whatever its hedges (`not` too), a
/// disabled output is NaN whatever its default, a disabled rule block never fires.
#[test]
fn disabled_variables_and_blocks() {
    let fll = format!(
        "{HEAD}InputVariable: off\n  enabled: false\n  range: 0 1\n  term: B Constant 1\n{}{}{BLOCK}  rule: if off is not B then y is C\n  rule: if x is A then w is C\nRuleBlock: later\n  enabled: false\n  conjunction: Minimum\n  implication: Minimum\n  rule: if x is A then y is C\n",
        output("y", "WeightedSum", "", "  term: C Constant 1\n").replace("default: nan", "default: 7"),
        output("w", "WeightedSum", "  enabled: false\n", "  term: C Constant 1\n")
            .replace("default: nan", "default: 3"),
    );
    let out = eval(&fll, &[0.5, 0.5]);
    assert!(close(out[0], 7.0), "{out:?}");
    assert!(out[1].is_nan(), "{out:?}");
}

/// `lock-range: false` on an input (fuzzylite's default): terms are read at the value as
/// given; `true` clamps it first.
#[test]
fn input_lock_range() {
    let fll = format!(
        "{}{}{BLOCK}  rule: if x is R then y is C\n",
        "Engine: t\nInputVariable: x\n  range: 0 10\n  lock-range: false\n  term: R Ramp 0 20\n",
        output("y", "WeightedSum", "", "  term: C Constant 1\n"),
    );
    assert!(close(eval(&fll, &[15.0])[0], 0.75));
    let locked = fll.replace("lock-range: false", "lock-range: true");
    assert!(close(eval(&locked, &[15.0])[0], 0.5));
}

/// Hedges before `any` apply to its 1 (`not any` is 0, so the rule does not fire); `not` as
/// a consequent hedge gives 1 - w.
#[test]
fn hedged_any_and_a_negated_consequent() {
    let fll = format!(
        "{HEAD}{}{}{BLOCK}  rule: if x is not any then y is C\n  rule: if x is very any and x is T then z is not C\n",
        output("y", "WeightedSum", "", "  term: C Constant 1\n").replace("default: nan", "default: 9"),
        output("z", "WeightedSum", "", "  term: C Constant 1\n"),
    );
    let out = eval(&fll, &[2.5]);
    assert!(close(out[0], 9.0), "{out:?}");
    // T at 2.5 is 0.5; `not` makes the conclusion's degree 0.5 and WeightedSum 0.5 x 1.
    assert!(close(out[1], 0.5), "{out:?}");
}

/// Degenerate supports as fuzzylite reads them: a Triangle from 2 to 2 to 2 is 1 at 2 only, a
/// Rectangle whose start lies past its end is empty, a one-point Discrete is constant.
#[test]
fn degenerate_shapes() {
    let head = "Engine: t\nInputVariable: x\n  range: 0 10\n  term: P Triangle 2 2 2\n  term: E Rectangle 6 4\n  term: D Discrete 5 0.7\n";
    let fll = format!(
        "{head}{}{}{}{BLOCK}  rule: if x is P then a is C\n  rule: if x is E then b is C\n  rule: if x is D then c is C\n",
        output("a", "WeightedSum", "", "  term: C Constant 1\n").replace("default: nan", "default: 0"),
        output("b", "WeightedSum", "", "  term: C Constant 1\n").replace("default: nan", "default: 0"),
        output("c", "WeightedSum", "", "  term: C Constant 1\n").replace("default: nan", "default: 0"),
    );
    let at2 = eval(&fll, &[2.0]);
    let at5 = eval(&fll, &[5.0]);
    assert!(close(at2[0], 1.0) && close(at5[0], 0.0), "{at2:?} {at5:?}");
    assert!(close(at5[1], 0.0), "{at5:?}");
    assert!(close(at2[2], 0.7) && close(at5[2], 0.7), "{at2:?} {at5:?}");
}

/// fuzzylite evaluates an input no rule reads and an output no rule concludes (which then
/// takes its default); both are warnings on import, not errors. fuzzylite 6 at (2.5, 0.3):
/// y = 4, z = 7.
#[test]
fn unread_input_and_unconcluded_output_load_as_in_fuzzylite() {
    let fll = "Engine: t\nInputVariable: a\n  range: 0 10\n  term: T Triangle 0 5 10\n\
        InputVariable: u\n  range: 0 1\n  term: U Triangle 0 0.5 1\n\
        OutputVariable: y\n  range: 0 10\n  defuzzifier: WeightedAverage\n  default: nan\n  term: K Constant 4\n\
        OutputVariable: z\n  range: 0 10\n  aggregation: Maximum\n  defuzzifier: Centroid 100\n  default: 7\n  term: Z Triangle 0 5 10\n\
        RuleBlock: b\n  conjunction: Minimum\n  disjunction: Maximum\n  implication: Minimum\n  rule: if a is T then y is K\n";
    assert_eq!(eval(fll, &[2.5, 0.3]), vec![4.0, 7.0]);
}

/// A Linear input term's membership is its plane at the inputs, negative here (-0.1 a): the
/// zero shortcut of plain conjunctions does not hold for it. fuzzylite 6 at a = 5:
/// EinsteinProduct(-0.5, -0.5) = 0.25 / 3.25 > 0, so the rule fires: 2 x 0.25 / 3.25.
#[test]
fn a_negative_linear_input_membership_is_folded_by_the_t_norm() {
    let fll = "Engine: t\nInputVariable: a\n  range: 0 10\n  term: L Linear -0.1 0\n\
        OutputVariable: y\n  range: 0 10\n  defuzzifier: WeightedSum\n  default: nan\n  term: C Constant 2\n\
        RuleBlock: b\n  conjunction: EinsteinProduct\n  disjunction: Maximum\n  implication: Minimum\n\
        rule: if a is L and a is L then y is C\n";
    let y = eval(fll, &[5.0])[0];
    assert!(close(y, 2.0 * 0.25 / 3.25), "{y}");
}

/// Under an integral defuzzifier fuzzylite reads a Function term's value at x (here x / 10,
/// a ramp) and a Linear term's plane at the inputs (0.05 a = 0.25, flat) as memberships:
/// the centroid of max(x / 10, 0.25) at fuzzylite's 100 midpoints, 6.3234117647 (its CLI
/// gives the same at a = 5).
#[test]
fn function_and_linear_terms_under_a_centroid_are_memberships() {
    let fll = "Engine: t\nInputVariable: a\n  range: 0 10\n  term: T Triangle 0 5 10\n\
        OutputVariable: y\n  range: 0 10\n  aggregation: Maximum\n  defuzzifier: Centroid 100\n  default: nan\n\
        term: F Function x / 10\n  term: C Linear 0.05 0\n\
        RuleBlock: b\n  conjunction: Minimum\n  disjunction: Maximum\n  implication: Minimum\n\
        rule: if a is T then y is F\n  rule: if a is T then y is C\n";
    let xs: Vec<f64> = (0..100).map(|i| (f64::from(i) + 0.5) / 10.0).collect();
    let mu: Vec<f64> = xs.iter().map(|x| (x / 10.0).max(0.25)).collect();
    let want = xs.iter().zip(&mu).map(|(x, m)| x * m).sum::<f64>() / mu.iter().sum::<f64>();
    let y = eval(fll, &[5.0])[0];
    assert!(close(y, want), "{y} {want}");
    assert!(close(want, 6.323_411_764_705_883), "{want}");
}

/// A set made negative by a Function term (x / 10 - 0.7, summed by UnboundedSum): fuzzylite
/// 6's Centroid and Bisector divide whatever the area. The centroid at its 100 midpoints is
/// 0.83375; the Bisector's left front takes every sample (its area never exceeds the right
/// one's 0), so the inverse-weighted average is the right end, 10 (both checked with its CLI
/// at a = 5). We gave NaN.
#[test]
fn centroid_and_bisector_of_a_negative_set_as_fuzzylite() {
    let fll = |d: &str| {
        format!(
            "Engine: t\nInputVariable: a\n  range: 0 10\n  term: T Triangle 0 5 10\n\
        OutputVariable: y\n  range: 0 10\n  aggregation: UnboundedSum\n  defuzzifier: {d}\n  default: nan\n\
        term: F Function x / 10 - 0.7\n\
        RuleBlock: b\n  conjunction: Minimum\n  disjunction: Maximum\n  implication: AlgebraicProduct\n\
        rule: if a is T then y is F\n"
        )
    };
    let xs: Vec<f64> = (0..100).map(|i| (f64::from(i) + 0.5) / 10.0).collect();
    let mu: Vec<f64> = xs.iter().map(|x| x / 10.0 - 0.7).collect();
    let want = xs.iter().zip(&mu).map(|(x, m)| x * m).sum::<f64>() / mu.iter().sum::<f64>();
    let y = eval(&fll("Centroid 100"), &[5.0])[0];
    assert!(close(y, want) && close(want, 0.83375), "{y} {want}");
    let y = eval(&fll("Bisector 100"), &[5.0])[0];
    assert!(close(y, 10.0), "{y}");
}

/// `vpt rules check` on the systems above (an unconcluded output, a Linear input term, a
/// negative output set) reports rather than panics.
#[test]
fn rules_check_reads_the_widened_vocabulary() {
    let systems = [
        "Engine: t\nInputVariable: a\n  range: 0 10\n  term: T Triangle 0 5 10\n\
        InputVariable: u\n  range: 0 1\n  term: U Triangle 0 0.5 1\n  term: L Linear -0.1 0.2 0\n\
        OutputVariable: y\n  range: 0 10\n  defuzzifier: WeightedAverage\n  default: nan\n  term: K Constant 4\n\
        OutputVariable: z\n  range: 0 10\n  aggregation: Maximum\n  defuzzifier: Centroid 100\n  default: 7\n  term: Z Triangle 0 5 10\n\
        OutputVariable: w\n  range: 0 10\n  aggregation: UnboundedSum\n  defuzzifier: Bisector 100\n  default: nan\n  term: F Function x / 10 - 0.7\n\
        RuleBlock: b\n  conjunction: EinsteinProduct\n  disjunction: Maximum\n  implication: Minimum\n\
        rule: if a is T then y is K\n  rule: if a is T and u is L then w is F\n",
    ];
    for fll in systems {
        let imported = import_str(fll, Format::Fll, Path::new("t.fll")).expect("imports");
        let loaded = from_system(imported.system, "", "t.fll").expect("valid");
        let analysis = fuzzy_engine::Analysis::of(
            &loaded,
            fuzzy_engine::analysis::Options {
                grid: 21,
                ..fuzzy_engine::analysis::Options::default()
            },
        );
        if let Ok(a) = analysis {
            assert!(!a.to_string().is_empty());
        }
    }
}
