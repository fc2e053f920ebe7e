//! Evaluation allocates nothing once the scratch buffers exist: counted by a global allocator.
//! (The one place with `unsafe`: a counting allocator must implement `GlobalAlloc`.)

#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; only counts on the calling thread.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

#[test]
fn evaluation_allocates_nothing_for_any_defuzzifier() {
    let text = std::fs::read_to_string("../rulesets/park.ron").expect("park.ron");
    for d in [
        "WeightedAverage",
        "WeightedSum",
        "Centroid(resolution: 1001)",
        "Bisector(resolution: 1001)",
        "MeanOfMaximum(resolution: 1001)",
        "SmallestOfMaximum(resolution: 1001)",
        "LargestOfMaximum(resolution: 1001)",
    ] {
        for (aggregation, semantics) in [
            ("Maximum", "Fuzzylite"),
            ("Sum", "Fuzzylite"),
            ("Maximum", "Matlab"),
            ("Maximum", "Exact"),
            ("Sum", "Exact"),
        ] {
            let t = text
                .replace(
                    "defuzzifier: WeightedAverage,",
                    &format!("defuzzifier: {d}, semantics: {semantics},"),
                )
                .replace(
                    "aggregation: Maximum,",
                    &format!("aggregation: {aggregation},"),
                );
            let loaded = fuzzy_engine::load_str(&t, "park.ron").expect("valid");
            let engine = &loaded.engine;
            let mut scratch = engine.scratch();
            let mut out = [0.0];
            let before = allocations();
            let mut sum = 0.0;
            for i in 0..2000 {
                let eod = -2.0 + 4.0 * f64::from(i) / 2000.0;
                let eoa = 100.0 - 0.1 * f64::from(i);
                engine
                    .evaluate(&[eod, eoa], &mut out, &mut scratch)
                    .expect("evaluates");
                sum += out[0];
            }
            let after = allocations();
            assert_eq!(
                after - before,
                0,
                "{d} with {aggregation}, {semantics} semantics allocated"
            );
            assert!(sum.is_finite());
        }
    }
}

#[test]
fn takagi_sugeno_tsukamoto_and_activation_methods_allocate_nothing() {
    let text = std::fs::read_to_string("tests/data/park-sugeno.ron").expect("park-sugeno.ron");
    for activation in [
        "Highest(rules: 2)",
        "Lowest(rules: 2)",
        "First(rules: 2, threshold: 0.1)",
        "Last(rules: 1, threshold: 0.0)",
        "Proportional",
        "Threshold(comparison: GreaterThan, value: 0.2)",
        "General",
    ] {
        let t = text.replace("Highest(rules: 2)", activation);
        let loaded = fuzzy_engine::load_str(&t, "park-sugeno.ron").expect("valid");
        let engine = &loaded.engine;
        let mut scratch = engine.scratch();
        let mut out = [0.0; 2];
        let before = allocations();
        let mut sum = 0.0;
        for i in 0..2000 {
            let eod = -2.0 + 4.0 * f64::from(i) / 2000.0;
            let eoa = 100.0 - 0.1 * f64::from(i);
            let _ = engine.evaluate(&[eod, eoa], &mut out, &mut scratch);
            sum += out[0];
        }
        let after = allocations();
        assert_eq!(after - before, 0, "{activation} allocated");
        assert!(sum.is_finite(), "{activation}");
    }
}
