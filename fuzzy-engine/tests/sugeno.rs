//! Takagi-Sugeno and Tsukamoto systems written in RON: loading, hand-computed values, rule
//! blocks and activation methods, NaN defaults, and their FLL and FIS round trips.

use std::path::Path;

use fuzzy_engine::formats::{self, Format};
use fuzzy_engine::{from_system, load_str, Loaded};

const PARK_SUGENO: &str = include_str!("data/park-sugeno.ron");

fn load(text: &str) -> Loaded {
    load_str(text, "park-sugeno.ron").unwrap_or_else(|e| panic!("{e}"))
}

fn eval(l: &Loaded, x: [f64; 2]) -> Vec<f64> {
    let mut out = vec![0.0; l.engine.outputs().len()];
    let mut s = l.engine.scratch();
    let _ = l.engine.evaluate(&x, &mut out, &mut s);
    out
}

fn tri(x: f64, a: f64, b: f64, c: f64) -> f64 {
    if x <= a || x >= c {
        0.0
    } else if x <= b {
        (x - a) / (b - a)
    } else {
        (c - x) / (c - b)
    }
}

#[test]
fn steering_is_the_activation_weighted_mean_of_the_fired_planes() {
    let l = load(PARK_SUGENO);
    let (eod, eoa) = (0.4, 30.0);
    // Memberships by hand: EOD Z = 0.6, P = 0.4 (N = 0); EOA Z = exp(-0.5), P = 0.3 (N = 0).
    let (z_d, p_d): (f64, f64) = (tri(eod, -1.0, 0.0, 1.0), 0.4);
    let (z_a, p_a): (f64, f64) = ((-0.5f64).exp(), 0.3);
    // ("left" fires nowhere here: EOD N = EOA N = 0.)
    let straight = 0.25 * eod + 0.005 * eoa;
    let right = 0.3 * eod + 0.004 * eoa - 0.2;
    // Fired cells (Minimum AND): (Z, Z) straight, (Z, P) right, (P, Z) right, (P, P) right.
    let fired = [
        (z_d.min(z_a), straight),
        (z_d.min(p_a), right),
        (p_d.min(z_a), right),
        (p_d.min(p_a), right),
    ];
    let num: f64 = fired.iter().map(|(w, z)| w * z).sum();
    let den: f64 = fired.iter().map(|(w, _)| w).sum();
    let got = eval(&l, [eod, eoa]);
    assert!(
        (got[0] - num / den).abs() < 1e-12,
        "{} vs {}",
        got[0],
        num / den
    );
}

#[test]
fn tsukamoto_speed_inverts_the_highest_rules() {
    let l = load(PARK_SUGENO);
    let (eod, eoa) = (0.0f64, 0.0f64);
    // Block "speed" (AlgebraicProduct AND, Highest 2): EOA Z = 1 fires "fast" with 1, the
    // third rule fires "fast" with 0.8 x 1 x 1; "slow" has 0 (EOA N = P = 0 at 0 deg).
    // Tsukamoto as fuzzylite 6 computes it for an SShape 0.5..2: of its two candidates
    // start + sqrt(w d^2 / 2) and end + sqrt(d^2 (w - 1) / -2) (d = 1.5), the one whose
    // membership is nearer w. For w = 1 that is the end, 2; for w = 0.8 the first,
    // 0.5 + sqrt(0.9) (membership 0.73; the second lies beyond the end, membership 1).
    let z1 = 2.0;
    let z2 = 0.5 + (0.8 * 1.5f64 * 1.5 / 2.0).sqrt();
    let want = (1.0 * z1 + 0.8 * z2) / 1.8;
    let got = eval(&l, [eod, eoa]);
    assert!((got[1] - want).abs() < 1e-9, "{} vs {want}", got[1]);
    // With Highest 1, only the first "fast" rule counts.
    let one = load(&PARK_SUGENO.replace("Highest(rules: 2)", "Highest(rules: 1)"));
    assert!((eval(&one, [eod, eoa])[1] - z1).abs() < 1e-9);
}

#[test]
fn a_declared_nan_default_is_an_output_not_an_error() {
    // No rule concludes "steer" when every rule of it is below the Threshold.
    let text = PARK_SUGENO.replace(
        "    blocks: [",
        "    activation: Threshold(comparison: GreaterThan, value: 2.0),\n    blocks: [",
    );
    let l = load(&text);
    let mut out = [0.0; 2];
    let mut s = l.engine.scratch();
    let status = l.engine.evaluate(&[0.3, 10.0], &mut out, &mut s);
    assert!(status.is_ok(), "{status:?}");
    assert!(out[0].is_nan());
    assert!(out[1].is_finite());
}

#[test]
fn fll_round_trip_keeps_every_output() {
    let l = load(PARK_SUGENO);
    let fll = formats::export(&l.system, Format::Fll).expect("exports");
    assert!(fll.contains("activation: Highest 2"), "{fll}");
    assert!(fll.contains("aggregation: none"), "{fll}");
    assert!(fll.contains("term: left Linear 0.3 0.004 0.2"), "{fll}");
    let back = formats::import_str(&fll, Format::Fll, Path::new("back.fll")).expect("imports");
    let back = from_system(back.system, "", "back.fll").expect("valid");
    for i in 0..200 {
        let x = [
            -2.0 + 0.02 * f64::from(i),
            100.0 * (0.1 * f64::from(i)).sin(),
        ];
        let (a, b) = (eval(&l, x), eval(&back, x));
        for (p, q) in a.iter().zip(&b) {
            assert!(
                (p.is_nan() && q.is_nan()) || (p - q).abs() < 1e-12,
                "{x:?}: {a:?} {b:?}"
            );
        }
    }
}

#[test]
fn matlab_sugeno_fis_round_trips() {
    // One output and one block: what FIS can say.
    let text = PARK_SUGENO
        .split("        (name: \"speed\", unit: \"m/s\"")
        .next()
        .expect("steer part")
        .to_string()
        + "    ],\n    rules: [\n        Table(rows: \"EOD\", columns: \"EOA\", output: \"steer\", header: [\"N\", \"Z\", \"P\"], cells: [\n            (\"N\", [\"left\", \"left\", \"straight\"]),\n            (\"Z\", [\"left\", \"straight\", \"right\"]),\n            (\"P\", [\"straight\", \"right\", \"right\"]),\n        ]),\n    ],\n)\n";
    let text = text
        .replace(
            "Ramp(start: 0.0, end: -100.0)",
            "Trapezoid(a: -200.0, b: -100.0, c: -100.0, d: 0.0)",
        )
        .replace(
            "Ramp(start: 0.0, end: 100.0)",
            "Trapezoid(a: 0.0, b: 100.0, c: 100.0, d: 200.0)",
        )
        .replace("default: NaN,", "default: 0.0,")
        .replace(
            "            (name: \"hard\", mf: Constant(value: 0.9)),\n",
            "",
        );
    let l = load(&text);
    let fis = formats::export(&l.system, Format::Fis).expect("exports");
    assert!(fis.contains("Type='sugeno'"), "{fis}");
    assert!(fis.contains("'left':'linear',[0.3 0.004 0.2]"), "{fis}");
    let back = formats::import_str(&fis, Format::Fis, Path::new("back.fis")).expect("imports");
    let back = from_system(back.system, "", "back.fis").expect("valid");
    let again = formats::export(&back.system, Format::Fis).expect("exports again");
    assert_eq!(fis, again);
    for i in 0..100 {
        let x = [
            -1.9 + 0.038 * f64::from(i),
            90.0 * (0.13 * f64::from(i)).cos(),
        ];
        let (a, b) = (eval(&l, x)[0], eval(&back, x)[0]);
        assert!((a - b).abs() < 1e-12, "{x:?}: {a} {b}");
    }
}

#[test]
fn fis_export_refuses_what_it_cannot_say() {
    let l = load(PARK_SUGENO);
    let e = formats::export(&l.system, Format::Fis).expect_err("two blocks");
    assert!(e.to_string().contains("several rule blocks"), "{e}");
}

/// `vpt rules check` runs on a Takagi-Sugeno system (its checks sample the surface; what
/// they prove for Mamdani tables is not claimed here).
#[test]
fn the_analysis_runs_on_a_sugeno_system() {
    use fuzzy_engine::analysis::{Analysis, Options};
    let l = load(PARK_SUGENO);
    let a = Analysis::of(
        &l,
        Options {
            grid: 9,
            tolerance: 1e-9,
        },
    );
    // An output NaN somewhere (the declared default) may stop it with an error: no panic.
    if let Ok(a) = a {
        let _ = a.to_string();
    }
}

/// MATLAB `Type='sugeno'` files as fuzzylite writes them (constant and linear outputs):
/// imported, they match fuzzylite's own outputs; exported and imported again, they evaluate
/// identically and export to the same text.
#[test]
fn matlab_sugeno_files_round_trip_import_export_import() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../testdata/fuzzylite/sugeno");
    for name in ["linear_tip_calculator", "heart_disease_risk"] {
        let path = dir.join(format!("{name}.fis"));
        let text = std::fs::read_to_string(&path).expect("test data");
        let first = formats::import_str(&text, Format::Fis, &path).expect("imports");
        let first = from_system(first.system, "", &path).expect("valid");
        let fis = formats::export(&first.system, Format::Fis).expect("exports");
        assert!(fis.contains("Type='sugeno'"), "{fis}");
        let back = formats::import_str(&fis, Format::Fis, Path::new("back.fis")).expect("again");
        let back = from_system(back.system, "", "back.fis").expect("valid");
        assert_eq!(
            fis,
            formats::export(&back.system, Format::Fis).expect("exports again"),
            "{name}"
        );
        let fld = std::fs::read_to_string(dir.join(format!("{name}.fld"))).expect("fld");
        let n_out = first.engine.outputs().len();
        let mut rows = 0;
        for line in fld.lines().skip(1) {
            let v: Vec<f64> = line
                .split_whitespace()
                .map(|x| x.parse().expect("number"))
                .collect();
            let x = [v[0], v[1]];
            let (a, b) = (eval(&first, x), eval(&back, x));
            for o in 0..n_out {
                let want = v[2 + o];
                let range = first.engine.outputs()[o].var.universe.width();
                assert!(
                    (a[o] - want).abs() <= 1e-6 * range,
                    "{name} at {x:?}: output {o} {} vs fuzzylite {want}",
                    a[o]
                );
                assert!((a[o] - b[o]).abs() < 1e-12, "{name} at {x:?}: {a:?} {b:?}");
            }
            rows += 1;
        }
        assert_eq!(rows, 1024, "{name}");
    }
}
