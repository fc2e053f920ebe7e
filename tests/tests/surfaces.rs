//! Snapshots pin the inference surface of every ruleset in `rulesets/`: a 21x21 table of the
//! first output over the first two inputs, the rules fired at a few named points, and the
//! formal properties report of `vpt rules check`. A rule edit shows up as a reviewed diff
//! (`cargo insta review`), with any property it breaks beside the surface.

use std::fmt::Write as _;

use fuzzy_engine::surface::fmt_num;
use fuzzy_engine::{load_file, Analysis, Engine, Loaded, Surface};

/// Named points as fractions of each input's universe (0 = min, 1 = max): the same for every
/// ruleset, so that any system gets a readable, stable set.
const NAMED_POINTS: [(&str, f64, f64); 5] = [
    ("centre", 0.5, 0.5),
    ("slightly right", 0.58, 0.5),
    ("right and turning right", 0.62, 0.6),
    ("left, turning hard left", 0.2, 0.15),
    ("beyond both universes", 1.3, -0.4),
];

fn at_fraction(engine: &Engine, fx: f64, fy: f64) -> Vec<f64> {
    engine
        .inputs()
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let f = match i {
                0 => fx,
                1 => fy,
                _ => 0.5,
            };
            v.universe.min + f * v.universe.width()
        })
        .collect()
}

fn report(loaded: &Loaded) -> String {
    let engine = &loaded.engine;
    let mut s = String::new();
    let surface = Surface::default_for(engine, 21).expect("surface");
    s.push_str(&surface.to_text(3));
    s.push('\n');
    for (name, fx, fy) in NAMED_POINTS {
        let point = at_fraction(engine, fx, fy);
        let ex = engine.explain(&point).expect("explains");
        let inputs: Vec<String> = ex
            .inputs
            .iter()
            .map(|i| {
                let clamp = if i.clamped {
                    format!(" (clamped to {})", fmt_num(i.used, 4))
                } else {
                    String::new()
                };
                format!("{} = {}{clamp}", i.name, fmt_num(i.value, 4))
            })
            .collect();
        let _ = writeln!(s, "{name}: {}", inputs.join(", "));
        // Activations of rounding size (1e-16 where a point sits on a foot) are noise.
        for r in ex.rules.iter().filter(|r| r.activation > 1e-9) {
            let _ = writeln!(s, "  {}  {}", fmt_num(r.activation, 4), r.text);
        }
        for o in &ex.outputs {
            let _ = writeln!(
                s,
                "  => {} = {}",
                o.name,
                o.value
                    .map_or_else(|| "none".to_string(), |v| fmt_num(v, 6))
            );
        }
    }
    s.push('\n');
    let analysis =
        Analysis::of(loaded, fuzzy_engine::analysis::Options::default()).expect("analyses");
    s.push_str(&analysis.to_string());
    s
}

#[test]
fn inference_surfaces() {
    insta::glob!("../../rulesets", "*.ron", |path| {
        let loaded = load_file(path).expect("every shipped ruleset loads");
        insta::assert_snapshot!(report(&loaded));
    });
}

/// The same report for Takagi-Sugeno systems: the MATLAB `sugeno` examples (constant and
/// linear conclusions) and the test suite's Takagi-Sugeno/Tsukamoto park system, with what
/// `vpt rules check` proves and estimates of their weighted outputs.
#[test]
fn sugeno_inference_surfaces() {
    use fuzzy_engine::formats::{self, Format};
    insta::glob!("../../testdata/fuzzylite/sugeno", "*.fis", |path| {
        let text = std::fs::read_to_string(path).expect("reads");
        let imported = formats::import_str(&text, Format::Fis, path).expect("imports");
        let loaded = fuzzy_engine::from_system(imported.system, "", path).expect("loads");
        insta::assert_snapshot!(report(&loaded));
    });
    let park = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fuzzy-engine/tests/data/park-sugeno.ron");
    let loaded = load_file(&park).expect("loads");
    insta::assert_snapshot!("park-sugeno", report(&loaded));
}
