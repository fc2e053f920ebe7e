//! No input file makes loading panic: random edits of the shipped ruleset (deleted, inserted
//! and replaced characters, truncations) either load or are refused with an error.

use fuzzy_engine::load_str;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

const PARK: &str = include_str!("../../rulesets/park.ron");
const LIST: &str = include_str!("../../rulesets/park-list.ron");

#[derive(Debug, Clone)]
enum Edit {
    Delete(usize, usize),
    Insert(usize, String),
    Truncate(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    let pieces = prop::sample::select(vec![
        "(",
        ")",
        "[",
        "]",
        ",",
        ":",
        "\"",
        "-",
        "1e308",
        "NaN",
        "inf",
        "0.0",
        "Triangle",
        "Points([])",
        "Not(",
        "And([])",
        "\"NB\"",
        "//",
        "/*",
        "r#\"",
        "'",
        "\n",
        "Some(",
        "99999999999999999999",
    ]);
    prop_oneof![
        (0..PARK.len(), 1..40usize).prop_map(|(at, n)| Edit::Delete(at, n)),
        (0..PARK.len(), pieces).prop_map(|(at, p)| Edit::Insert(at, p.to_string())),
        (0..PARK.len(), "[ -~]{1,8}").prop_map(|(at, s)| Edit::Insert(at, s)),
        (0..PARK.len()).prop_map(Edit::Truncate),
    ]
}

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut s = text.to_string();
    for e in edits {
        let clamp = |i: usize, s: &str| {
            let mut i = i.min(s.len());
            while !s.is_char_boundary(i) {
                i -= 1;
            }
            i
        };
        match e {
            Edit::Delete(at, n) => {
                let a = clamp(*at, &s);
                let b = clamp(a + n, &s);
                s.replace_range(a..b, "");
            }
            Edit::Insert(at, p) => {
                let a = clamp(*at, &s);
                s.insert_str(a, p);
            }
            Edit::Truncate(at) => {
                let a = clamp(*at, &s);
                s.truncate(a);
            }
        }
    }
    s
}

proptest! {
    #![proptest_config(Config { cases: 1500, rng_seed: RngSeed::Fixed(7), failure_persistence: None, ..Config::default() })]

    #[test]
    fn edited_rulesets_load_or_fail_cleanly(edits in prop::collection::vec(edit(), 1..4), list in any::<bool>()) {
        let text = apply(if list { LIST } else { PARK }, &edits);
        match load_str(&text, "edited.ron") {
            Ok(loaded) => {
                // Whatever loaded must evaluate without panicking too.
                let mut ev = loaded.evaluator();
                let n = loaded.engine.inputs().len();
                let _ = ev.evaluate(&vec![0.1; n]);
            }
            Err(e) => prop_assert!(e.to_string().starts_with("edited.ron:"), "{e}"),
        }
    }
}
