//! One evaluation of `rulesets/park.ron` with each defuzzifier, and the precomputed surface
//! lookup. Inputs cycle through 256 points spread over both universes, so that every cell of
//! Table 1 and the branches of each shape are exercised.

use criterion::{criterion_group, criterion_main, Criterion};
use fuzzy_engine::{load_str, SurfaceTable};
use std::hint::black_box;

const PARK: &str = include_str!("../../rulesets/park.ron");

fn points() -> Vec<[f64; 2]> {
    (0..256)
        .map(|i| {
            let t = f64::from(i) / 255.0;
            // Two incommensurate sweeps: EOD over [-1.9, 1.9] m, EOA over [-95, 95] deg.
            [-1.9 + 3.8 * t, 95.0 * (7.3 * t).sin()]
        })
        .collect()
}

fn bench_defuzzifiers(c: &mut Criterion) {
    let pts = points();
    let mut group = c.benchmark_group("park_eval");
    for d in [
        "WeightedAverage",
        "WeightedSum",
        "Centroid(resolution: 1001)",
        "Bisector(resolution: 1001)",
        "MeanOfMaximum(resolution: 1001)",
        "SmallestOfMaximum(resolution: 1001)",
        "LargestOfMaximum(resolution: 1001)",
    ] {
        let text = PARK.replace(
            "defuzzifier: WeightedAverage,",
            &format!("defuzzifier: {d},"),
        );
        let loaded = load_str(&text, "park.ron").expect("park.ron with this defuzzifier is valid");
        let engine = loaded.engine.clone();
        let mut scratch = engine.scratch();
        let mut out = [0.0];
        let mut i = 0usize;
        let name = d.split('(').next().unwrap_or(d);
        group.bench_function(name, |b| {
            b.iter(|| {
                let p = &pts[i & 255];
                i += 1;
                engine
                    .evaluate(black_box(p), &mut out, &mut scratch)
                    .expect("evaluates");
                black_box(out[0])
            });
        });
    }
    group.finish();

    // The same integral defuzzifiers under each semantics, on park.ron and on MATLAB's tipper.
    let mut group = c.benchmark_group("semantics");
    let tipper = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../testdata/fuzzylite/engines/tipper.fll"
    ))
    .ok();
    for (semantics, resolution) in [
        ("Fuzzylite", 100),
        ("Fuzzylite", 1000),
        ("Matlab", 101),
        ("Exact", 1000),
    ] {
        let text = PARK.replace(
            "defuzzifier: WeightedAverage,",
            &format!("defuzzifier: Centroid(resolution: {resolution}), semantics: {semantics},"),
        );
        let loaded = load_str(&text, "park.ron").expect("valid");
        let engine = loaded.engine.clone();
        let mut scratch = engine.scratch();
        let mut out = [0.0];
        let mut i = 0usize;
        group.bench_function(format!("park_centroid_{semantics}_{resolution}"), |b| {
            b.iter(|| {
                let p = &pts[i & 255];
                i += 1;
                engine
                    .evaluate(black_box(p), &mut out, &mut scratch)
                    .expect("evaluates");
                black_box(out[0])
            });
        });
        if let Some(t) = &tipper {
            let import = fuzzy_engine::formats::import_str(
                t,
                fuzzy_engine::Format::Fll,
                std::path::Path::new("tipper.fll"),
            )
            .expect("tipper imports");
            let sem = match semantics {
                "Matlab" => fuzzy_engine::Semantics::Matlab,
                "Exact" => fuzzy_engine::Semantics::Exact,
                _ => fuzzy_engine::Semantics::Fuzzylite,
            };
            let engine = fuzzy_engine::from_system(
                import.with_semantics(sem, Some(resolution)).system,
                "",
                "tipper",
            )
            .expect("valid")
            .engine;
            let mut scratch = engine.scratch();
            let mut i = 0usize;
            group.bench_function(format!("tipper_{semantics}_{resolution}"), |b| {
                b.iter(|| {
                    let p = &pts[i & 255];
                    i += 1;
                    // service and food over [0, 10].
                    let x = [5.0 + 2.6 * p[0], 5.0 + 5.0 * (p[1] / 95.0)];
                    engine
                        .evaluate(black_box(&x), &mut out, &mut scratch)
                        .expect("evaluates");
                    black_box(out[0])
                });
            });
        }
    }
    group.finish();

    let loaded = load_str(PARK, "park.ron").expect("park.ron");
    let table = SurfaceTable::build(&loaded.engine, 0, 201, 181).expect("builds");
    let (err, x, y) = table.error_bound(&loaded.engine, 0, 4).expect("measures");
    eprintln!("park surface lookup 201x181: max |table - exact| = {err:.2e} at EOD {x:.4} m, EOA {y:.3} deg (4x finer grid)");
    let mut i = 0usize;
    c.bench_function("park_surface_lookup_201x181", |b| {
        b.iter(|| {
            let p = &pts[i & 255];
            i += 1;
            black_box(table.lookup(black_box(p[0]), black_box(p[1])))
        });
    });
}

/// A Takagi-Sugeno steering law and a Tsukamoto speed law (two rule blocks, the second
/// choosing its two highest rules) over the same input sweep.
fn bench_sugeno(c: &mut Criterion) {
    let pts = points();
    let loaded = load_str(
        include_str!("../tests/data/park-sugeno.ron"),
        "park-sugeno.ron",
    )
    .expect("park-sugeno.ron is valid");
    let engine = loaded.engine.clone();
    let mut scratch = engine.scratch();
    let mut out = [0.0; 2];
    let mut i = 0usize;
    c.bench_function("park_sugeno_eval", |b| {
        b.iter(|| {
            let p = &pts[i & 255];
            i += 1;
            let _ = engine.evaluate(black_box(p), &mut out, &mut scratch);
            black_box(out[0] + out[1])
        });
    });
}

/// A zero-order Takagi-Sugeno system as MATLAB writes it (Debian's `heart_disease_risk.fis`:
/// 15 rules, 5 constant conclusions, weighted average) beside the Mamdani park system.
fn bench_sugeno_fis(c: &mut Criterion) {
    use fuzzy_engine::formats::{self, Format};
    let path = std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../testdata/fuzzylite/sugeno/heart_disease_risk.fis"
    ));
    let text = std::fs::read_to_string(path).expect("test data");
    let imported = formats::import_str(&text, Format::Fis, path).expect("imports");
    let loaded = fuzzy_engine::from_system(imported.system, "", path).expect("valid");
    let engine = loaded.engine.clone();
    let mut scratch = engine.scratch();
    let mut out = [0.0];
    let pts: Vec<[f64; 2]> = (0..256)
        .map(|i| {
            let t = f64::from(i) / 255.0;
            [300.0 * t, 50.0 + 50.0 * (7.3 * t).sin()]
        })
        .collect();
    let mut i = 0usize;
    c.bench_function("heart_disease_risk_sugeno_eval", |b| {
        b.iter(|| {
            let p = &pts[i & 255];
            i += 1;
            let _ = engine.evaluate(black_box(p), &mut out, &mut scratch);
            black_box(out[0])
        });
    });
}

criterion_group!(benches, bench_defuzzifiers, bench_sugeno, bench_sugeno_fis);
criterion_main!(benches);
