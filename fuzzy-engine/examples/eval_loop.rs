//! A fixed number of evaluations of `rulesets/park.ron`, over the same 256 inputs as the
//! `park_eval` bench: a workload whose instruction count does not depend on the machine's
//! load. On a shared or virtual machine (no hardware counters, wall time noisy by 2x) compare
//! two builds by valgrind's instruction count, the run with 0 evaluations subtracted:
//!
//! ```sh
//! cargo build --release -p fuzzy-engine --example eval_loop
//! valgrind --tool=cachegrind --cache-sim=no --cachegrind-out-file=/dev/null \
//!     target/release/examples/eval_loop WeightedAverage 100000
//! ```
//!
//! Arguments: the defuzzifier as park.ron's RON writes it (default `WeightedAverage`), and the
//! number of evaluations (default 1,000,000).

use fuzzy_engine::load_str;
use std::hint::black_box;

const PARK: &str = include_str!("../../rulesets/park.ron");

fn main() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let defuzzifier = args.next().unwrap_or_else(|| "WeightedAverage".into());
    let n: usize = match args.next() {
        Some(s) => s.parse().map_err(|e| format!("evaluations {s:?}: {e}"))?,
        None => 1_000_000,
    };
    let points: Vec<[f64; 2]> = (0..256)
        .map(|i| {
            let t = f64::from(i) / 255.0;
            [-1.9 + 3.8 * t, 95.0 * (7.3 * t).sin()]
        })
        .collect();
    let text = PARK.replace(
        "defuzzifier: WeightedAverage,",
        &format!("defuzzifier: {defuzzifier},"),
    );
    let loaded = load_str(&text, "park.ron").map_err(|e| e.to_string())?;
    let engine = loaded.engine;
    let mut scratch = engine.scratch();
    let mut out = [0.0];
    let mut sum = 0.0;
    for i in 0..n {
        engine
            .evaluate(black_box(&points[i & 255]), &mut out, &mut scratch)
            .map_err(|e| e.to_string())?;
        sum += black_box(out[0]);
    }
    println!("{n} evaluations, sum of the outputs {sum}");
    Ok(())
}
