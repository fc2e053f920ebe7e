//! Properties of the shipped rulesets, checked on random points with a fixed seed.

use std::sync::{Arc, LazyLock};

use fuzzy_engine::{load_file, Engine, Evaluator};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

static PARK: LazyLock<Arc<Engine>> =
    LazyLock::new(|| load_file("../rulesets/park.ron").expect("park.ron").engine);
static PARK_LIST: LazyLock<Arc<Engine>> = LazyLock::new(|| {
    load_file("../rulesets/park-list.ron")
        .expect("park-list.ron")
        .engine
});

fn cte(engine: &Arc<Engine>, eod: f64, eoa: f64) -> f64 {
    Evaluator::new(Arc::clone(engine))
        .evaluate(&[eod, eoa])
        .expect("evaluates")[0]
}

fn config() -> Config {
    Config {
        cases: 2000,
        rng_seed: RngSeed::Fixed(0x7061_726b),
        failure_persistence: None,
        ..Config::default()
    }
}

/// Slightly wider than the universes, so that clamping is exercised too.
fn eod() -> impl Strategy<Value = f64> {
    -2.5..2.5f64
}
fn eoa() -> impl Strategy<Value = f64> {
    -120.0..120.0f64
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn monotone_non_decreasing_in_eod(a in eod(), b in eod(), y in eoa()) {
        let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
        prop_assert!(cte(&PARK, lo, y) <= cte(&PARK, hi, y) + 1e-12, "EOD {lo} -> {hi} at EOA {y}");
    }

    #[test]
    fn monotone_non_decreasing_in_eoa(x in eod(), a in eoa(), b in eoa()) {
        let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
        prop_assert!(cte(&PARK, x, lo) <= cte(&PARK, x, hi) + 1e-12, "EOA {lo} -> {hi} at EOD {x}");
    }

    #[test]
    fn odd_symmetric(x in eod(), y in eoa()) {
        let (p, n) = (cte(&PARK, x, y), cte(&PARK, -x, -y));
        prop_assert!((p + n).abs() < 1e-12, "CTE({x}, {y}) = {p}, CTE(-x, -y) = {n}");
    }

    #[test]
    fn table_and_list_forms_agree_exactly(x in eod(), y in eoa()) {
        prop_assert_eq!(cte(&PARK, x, y).to_bits(), cte(&PARK_LIST, x, y).to_bits());
    }
}

/// Every shipped ruleset keeps every output inside its universe, for inputs inside and outside
/// theirs, whatever its defuzzifier.
#[test]
fn outputs_stay_inside_the_output_universe() {
    let mut runner = proptest::test_runner::TestRunner::new(config());
    for entry in std::fs::read_dir("../rulesets").expect("rulesets/") {
        let path = entry.expect("entry").path();
        if path.extension().and_then(|e| e.to_str()) != Some("ron") {
            continue;
        }
        let loaded = load_file(&path).expect("loads");
        let engine = Arc::clone(&loaded.engine);
        let ranges: Vec<(f64, f64)> = engine
            .inputs()
            .iter()
            .map(|v| {
                (
                    v.universe.min - 0.5 * v.universe.width(),
                    v.universe.max + 0.5 * v.universe.width(),
                )
            })
            .collect();
        let strategy = ranges.iter().map(|&(a, b)| a..b).collect::<Vec<_>>();
        runner
            .run(&strategy, |point| {
                let mut ev = Evaluator::new(Arc::clone(&engine));
                let out = ev.evaluate(&point).expect("evaluates").to_vec();
                for (o, v) in engine.outputs().iter().zip(out) {
                    prop_assert!(
                        v >= o.var.universe.min && v <= o.var.universe.max,
                        "{}: {} = {v} at {point:?}",
                        path.display(),
                        o.var.name
                    );
                }
                Ok(())
            })
            .expect("property holds");
    }
}
