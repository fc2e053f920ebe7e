//! A second, independent generator for the fuzzylite 6.0 oracle: random FLL *text* over the
//! whole of fuzzylite's vocabulary, written without this crate's types or exporter, so that
//! it says what fuzzylite users write, not what this crate can express.
//!
//! Every term type (Bell, Binary, Concave, Constant, Cosine, Discrete, Function, Gaussian,
//! GaussianProduct, Linear, PiShape, Ramp, Rectangle, SShape, Sigmoid, SigmoidDifference,
//! SigmoidProduct, Spike, Trapezoid, Triangle, ZShape) with and without a height, degenerate
//! supports (Triangle a = b = c, Rectangle of zero width, Discrete of one point); hedges
//! (`any`, `extremely`, `not`, `seldom`, `somewhat`, `very`) in chains, in antecedents and
//! consequents; every t-norm, s-norm and activation method; every defuzzifier with and
//! without its resolution or type; defaults (`nan`, numbers inside and outside the range);
//! `lock-previous`; `lock-range` on inputs and outputs, with inputs outside their range;
//! rule weights; `and`/`or` mixed with and without parentheses; chained rules on outputs;
//! `enabled: false` on variables and rule blocks; inputs exactly on term parameters;
//! `description:` lines; an input no rule reads and an output no rule concludes; Constant,
//! Linear and Function terms on inputs and under integral defuzzifiers (fuzzylite reads their
//! value as the membership).
//!
//! The systems fuzzylite itself refuses or fails on (a Centroid over `aggregation: none`) are
//! skipped and counted. `FUZZYLITE_VOCABULARY_SYSTEMS` and `FUZZYLITE_VOCABULARY_SEED` set
//! the count (default 200) and seed.

mod oracle;

use oracle::{cli, disagreement, import_fll, run_cli, run_ours, scratch_dir, Rng};

const T_NORMS: [&str; 7] = [
    "AlgebraicProduct",
    "BoundedDifference",
    "DrasticProduct",
    "EinsteinProduct",
    "HamacherProduct",
    "Minimum",
    "NilpotentMinimum",
];

const S_NORMS: [&str; 9] = [
    "AlgebraicSum",
    "BoundedSum",
    "DrasticSum",
    "EinsteinSum",
    "HamacherSum",
    "Maximum",
    "NilpotentMaximum",
    "NormalizedSum",
    "UnboundedSum",
];

const HEDGES: [&str; 5] = ["not", "very", "somewhat", "extremely", "seldom"];

/// A number as FLL writes it (3 decimals at most, so that ties and plateaus happen).
fn n(x: f64) -> String {
    let r = (x * 1000.0).round() / 1000.0;
    if r == 0.0 {
        "0".into()
    } else {
        format!("{r}")
    }
}

/// One generated system: its FLL text and the values worth feeding it (term parameters).
struct Written {
    fll: String,
    /// Per input: its range and the parameters of its terms (inputs exactly on them test
    /// fuzzylite's tolerant comparisons).
    inputs: Vec<(f64, f64, Vec<f64>)>,
}

struct Gen {
    rng: Rng,
}

impl Gen {
    /// `k` sorted values in `[lo, hi]`, made to coincide now and then (degenerate shapes).
    fn points(&mut self, k: usize, lo: f64, hi: f64) -> Vec<f64> {
        let mut v: Vec<f64> = (0..k).map(|_| self.rng.round(lo, hi)).collect();
        v.sort_by(f64::total_cmp);
        if self.rng.chance(0.12) {
            let i = self.rng.below(k);
            let j = self.rng.below(k);
            let (i, j) = (i.min(j), i.max(j));
            let x = v[i];
            for p in &mut v[i..=j] {
                *p = x;
            }
        }
        v
    }

    fn width(&mut self, w: f64) -> f64 {
        (self.rng.range(0.02, 0.5) * w * 1000.0).round().max(1.0) / 1000.0
    }

    /// A Mamdani shape over `[lo, hi]`: (type and parameters, the x values it bends at).
    fn shape(&mut self, lo: f64, hi: f64) -> (String, Vec<f64>) {
        let w = hi - lo;
        let (a, b) = (lo - 0.1 * w, hi + 0.1 * w);
        let r = &mut self.rng;
        let kind = r.below(17);
        let (text, xs): (String, Vec<f64>) = match kind {
            0 => {
                let p = self.points(3, a, b);
                (format!("Triangle {} {} {}", n(p[0]), n(p[1]), n(p[2])), p)
            }
            1 => {
                let p = self.points(4, a, b);
                (
                    format!("Trapezoid {} {} {} {}", n(p[0]), n(p[1]), n(p[2]), n(p[3])),
                    p,
                )
            }
            2 => {
                let mut p = self.points(2, a, b);
                if self.rng.chance(0.2) {
                    p.reverse();
                }
                (format!("Rectangle {} {}", n(p[0]), n(p[1])), p)
            }
            3 => {
                let m = self.rng.round(a, b);
                let s = self.width(w);
                (format!("Gaussian {} {}", n(m), n(s)), vec![m])
            }
            4 => {
                let p = self.points(2, a, b);
                let (s1, s2) = (self.width(w), self.width(w));
                let (m1, m2) = if self.rng.chance(0.15) {
                    (p[1], p[0])
                } else {
                    (p[0], p[1])
                };
                (
                    format!("GaussianProduct {} {} {} {}", n(m1), n(s1), n(m2), n(s2)),
                    p,
                )
            }
            5 => {
                let c = self.rng.round(a, b);
                let wd = self.width(w);
                let s = self.rng.round(0.5, 4.0);
                (format!("Bell {} {} {}", n(c), n(wd), n(s)), vec![c])
            }
            6 => {
                let p = self.points(4, a, b);
                (
                    format!("PiShape {} {} {} {}", n(p[0]), n(p[1]), n(p[2]), n(p[3])),
                    p,
                )
            }
            7 => {
                let i = self.rng.round(a, b);
                let s = self.rng.round(-30.0, 30.0) / w;
                (format!("Sigmoid {} {}", n(i), n(s)), vec![i])
            }
            8 | 9 => {
                let p = self.points(2, a, b);
                let rise = self.rng.round(1.0, 30.0) / w;
                let fall = self.rng.round(1.0, 30.0) / w;
                let (name, fall) = if kind == 8 {
                    ("SigmoidDifference", fall)
                } else {
                    ("SigmoidProduct", -fall)
                };
                (
                    format!("{name} {} {} {} {}", n(p[0]), n(rise), n(fall), n(p[1])),
                    p,
                )
            }
            10..=13 => {
                let mut p = self.points(2, a, b);
                if kind >= 12 && self.rng.chance(0.5) {
                    p.reverse();
                }
                let name = ["SShape", "ZShape", "Ramp", "Concave"][kind - 10];
                (format!("{name} {} {}", n(p[0]), n(p[1])), p)
            }
            14 | 15 => {
                let c = self.rng.round(a, b);
                let wd = self.width(2.0 * w);
                let name = if kind == 14 { "Cosine" } else { "Spike" };
                (format!("{name} {} {}", n(c), n(wd)), vec![c])
            }
            _ => {
                if self.rng.chance(0.4) {
                    let s = self.rng.round(a, b);
                    let dir = match self.rng.below(4) {
                        0 => "inf".to_string(),
                        1 => "-inf".to_string(),
                        _ => n(self.rng.round(a, b)),
                    };
                    (format!("Binary {} {dir}", n(s)), vec![s])
                } else {
                    let k = if self.rng.chance(0.15) {
                        1
                    } else {
                        2 + self.rng.below(4)
                    };
                    let mut xs = self.points(k, a, b);
                    xs.dedup();
                    let mut t = String::from("Discrete");
                    for &x in &xs {
                        t.push_str(&format!(" {} {}", n(x), n(self.rng.round(0.0, 1.0))));
                    }
                    (t, xs)
                }
            }
        };
        // A height now and then (the last parameter; Discrete's after its pairs).
        let text = if self.rng.chance(0.2) {
            format!("{text} {}", n(self.rng.pick(&[0.5, 0.25, 0.8, 0.999, 1.0])))
        } else {
            text
        };
        (text, xs)
    }

    /// A monotonic shape for Tsukamoto (Concave, Ramp, Sigmoid, SShape, ZShape).
    fn monotonic(&mut self, lo: f64, hi: f64) -> String {
        loop {
            let (t, _) = self.shape(lo, hi);
            let kind = t.split_whitespace().next().unwrap_or("");
            if ["Concave", "Ramp", "Sigmoid", "SShape", "ZShape"].contains(&kind) {
                return t;
            }
        }
    }

    /// A formula over the inputs (by name) and, for outputs, their own variables.
    fn formula(&mut self, n_in: usize) -> String {
        let var = |g: &mut Self| format!("in{}", g.rng.below(n_in));
        let c = |g: &mut Self| n(g.rng.round(0.0, 3.0));
        match self.rng.below(8) {
            0 => format!("{} * {} + {}", c(self), var(self), c(self)),
            1 => format!("sin({}) - {}", var(self), c(self)),
            2 => format!("fabs({} - {}) / ({} + 1)", var(self), c(self), c(self)),
            3 => format!("sqrt(fabs({})) * cos({})", var(self), var(self)),
            4 => format!(
                "({} + {}) * ({} - {})",
                c(self),
                var(self),
                var(self),
                c(self)
            ),
            5 => format!("{} ^ 2 - {}", var(self), var(self)),
            // fuzzylite 6's formulas have no unary minus ("operator <-> has arity 2").
            6 => format!("exp(0 - {} * {} / 10)", var(self), var(self)),
            _ => format!(
                "max({}, {}) + min({}, {})",
                var(self),
                c(self),
                var(self),
                c(self)
            ),
        }
    }

    fn system(&mut self) -> Written {
        let n_in = 1 + self.rng.below(3);
        let n_out = 1 + self.rng.below(3);
        // Now and then an input no rule reads and an output no rule concludes: fuzzylite
        // evaluates them (the output gets its default), and so must we.
        let n_unread = usize::from(self.rng.chance(0.1));
        let n_unconcluded = usize::from(self.rng.chance(0.1));
        let n_all_in = n_in + n_unread;
        let mut fll = String::from("Engine: vocabulary\n");
        if self.rng.chance(0.2) {
            fll.push_str("description: a generated engine\n");
        }
        let mut inputs = Vec::new();
        // Term names per variable, inputs then outputs.
        let mut names: Vec<(String, Vec<String>, bool)> = Vec::new();
        for i in 0..n_all_in {
            let lo = self.rng.round(-10.0, 10.0);
            let hi = lo + self.rng.round(0.5, 20.0);
            fll.push_str(&format!("InputVariable: in{i}\n"));
            if self.rng.chance(0.1) {
                fll.push_str(&format!("  description: input number {i}\n"));
            }
            if self.rng.chance(0.05) {
                fll.push_str("  enabled: false\n");
            } else if self.rng.chance(0.5) {
                fll.push_str("  enabled: true\n");
            }
            fll.push_str(&format!("  range: {} {}\n", n(lo), n(hi)));
            if self.rng.chance(0.8) {
                let lock = self.rng.chance(0.5);
                fll.push_str(&format!("  lock-range: {lock}\n"));
            }
            let mut params = Vec::new();
            let mut terms = Vec::new();
            for k in 0..2 + self.rng.below(3) {
                let name = format!("i{i}t{k}");
                // Takagi-Sugeno terms on an input: fuzzylite reads their value as the
                // membership (a Linear's of the inputs, a Function's of x and the inputs).
                let text = if self.rng.chance(0.04) {
                    format!("Constant {}", n(self.rng.round(0.0, 1.0)))
                } else if self.rng.chance(0.02) {
                    let c: Vec<String> = (0..n_all_in + 1)
                        .map(|_| n(self.rng.round(-0.2, 0.2)))
                        .collect();
                    format!("Linear {}", c.join(" "))
                } else if self.rng.chance(0.02) {
                    // Over x only: fuzzylite 6 gives an input's Function term no engine, so
                    // a variable in it is "unknown" (we would read the inputs).
                    let mut f = self.formula(n_in);
                    for k in 0..n_in {
                        f = f.replace(&format!("in{k}"), "x");
                    }
                    format!("Function {f}")
                } else {
                    let (t, xs) = self.shape(lo, hi);
                    params.extend(xs);
                    t
                };
                fll.push_str(&format!("  term: {name} {text}\n"));
                terms.push(name);
            }
            if i < n_in {
                names.push((format!("in{i}"), terms, true));
            }
            inputs.push((lo, hi, params));
        }
        let mut integral = Vec::new();
        for o in 0..n_out + n_unconcluded {
            let lo = self.rng.round(-10.0, 10.0);
            let hi = lo + self.rng.round(0.5, 20.0);
            fll.push_str(&format!("OutputVariable: out{o}\n"));
            if self.rng.chance(0.1) {
                fll.push_str(&format!("  description: output number {o}\n"));
            }
            if self.rng.chance(0.05) {
                fll.push_str("  enabled: false\n");
            }
            fll.push_str(&format!("  range: {} {}\n", n(lo), n(hi)));
            if self.rng.chance(0.8) {
                let lock = self.rng.chance(0.5);
                fll.push_str(&format!("  lock-range: {lock}\n"));
            }
            // 0 Mamdani, 1 Takagi-Sugeno, 2 Tsukamoto, 3 a mix of everything.
            let kind = self.rng.below(4);
            let weighted = match kind {
                0 => false,
                1 | 2 => true,
                _ => self.rng.chance(0.7),
            };
            integral.push(!weighted);
            let aggregation = if weighted && self.rng.chance(0.6) {
                "none".to_string()
            } else {
                self.rng.pick(&S_NORMS).to_string()
            };
            // Omitted, fuzzylite has no aggregation: fine for weighted defuzzifiers only.
            if !weighted || self.rng.chance(0.9) {
                fll.push_str(&format!("  aggregation: {aggregation}\n"));
            }
            let defuzzifier = if weighted {
                let name = self.rng.pick(&["WeightedAverage", "WeightedSum"]);
                let ty = self
                    .rng
                    .pick(&["", "", " Automatic", " TakagiSugeno", " Tsukamoto"]);
                format!("{name}{ty}")
            } else {
                let name = self.rng.pick(&[
                    "Centroid",
                    "Bisector",
                    "MeanOfMaximum",
                    "SmallestOfMaximum",
                    "LargestOfMaximum",
                ]);
                if self.rng.chance(0.8) {
                    format!("{name} {}", 10 + self.rng.below(400))
                } else {
                    name.to_string()
                }
            };
            fll.push_str(&format!("  defuzzifier: {defuzzifier}\n"));
            match self.rng.below(5) {
                0 => {}
                1 => fll.push_str("  default: nan\n"),
                2 => fll.push_str(&format!(
                    "  default: {}\n",
                    n(self.rng.round(lo - 5.0, hi + 5.0))
                )),
                _ => fll.push_str(&format!("  default: {}\n", n(self.rng.round(lo, hi)))),
            }
            if self.rng.chance(0.7) {
                let lock = self.rng.chance(0.3);
                fll.push_str(&format!("  lock-previous: {lock}\n"));
            }
            let mut terms = Vec::new();
            for k in 0..2 + self.rng.below(3) {
                let name = format!("o{o}t{k}");
                let ts = |g: &mut Self| match g.rng.below(7) {
                    0..=2 => format!("Constant {}", n(g.rng.round(lo, hi))),
                    3 => format!("Function {}", g.formula(n_in)),
                    _ => {
                        let k = n_all_in + usize::from(g.rng.chance(0.7));
                        let c: Vec<String> = (0..k).map(|_| n(g.rng.round(-1.0, 1.0))).collect();
                        format!("Linear {}", c.join(" "))
                    }
                };
                let text = match kind {
                    // A Takagi-Sugeno term under an integral defuzzifier: fuzzylite reads its
                    // value as the membership at every x.
                    0 if self.rng.chance(0.05) => ts(self),
                    0 => self.shape(lo, hi).0,
                    1 => ts(self),
                    2 => self.monotonic(lo, hi),
                    // A Takagi-Sugeno term has a value, not a membership: this crate refuses it
                    // under an integral defuzzifier (fuzzylite reads the value as a degree).
                    _ => match self.rng.below(3) {
                        1 if weighted || self.rng.chance(0.2) => ts(self),
                        0 | 1 => self.shape(lo, hi).0,
                        _ => self.monotonic(lo, hi),
                    },
                };
                fll.push_str(&format!("  term: {name} {text}\n"));
                terms.push(name);
            }
            names.push((format!("out{o}"), terms, false));
        }
        let n_blocks = 1 + usize::from(self.rng.chance(0.3)) + usize::from(self.rng.chance(0.1));
        for b in 0..n_blocks {
            fll.push_str(&format!("RuleBlock: b{b}\n"));
            if self.rng.chance(0.1) {
                fll.push_str("  description: rules\n");
            }
            if self.rng.chance(0.08) {
                fll.push_str("  enabled: false\n");
            }
            fll.push_str(&format!("  conjunction: {}\n", self.rng.pick(&T_NORMS)));
            fll.push_str(&format!("  disjunction: {}\n", self.rng.pick(&S_NORMS)));
            fll.push_str(&format!("  implication: {}\n", self.rng.pick(&T_NORMS)));
            // The first block uses every input and concludes every output: this crate refuses
            // a variable no rule reads or concludes (fuzzylite evaluates it).
            let n_rules = (2 + self.rng.below(6)).max(if b == 0 { n_in.max(n_out) } else { 0 });
            let activation = match self.rng.below(12) {
                0..=3 => "General".to_string(),
                4 => format!(
                    "First {} {}",
                    1 + self.rng.below(n_rules),
                    n(self.rng.pick(&[0.0, 0.1, 0.5]))
                ),
                5 => format!(
                    "Last {} {}",
                    1 + self.rng.below(n_rules),
                    n(self.rng.pick(&[0.0, 0.1, 0.5]))
                ),
                6 => format!("Highest {}", 1 + self.rng.below(n_rules)),
                7 => format!("Lowest {}", 1 + self.rng.below(n_rules)),
                8 => "Proportional".to_string(),
                9 => format!(
                    "Threshold {} {}",
                    self.rng.pick(&["<", "<=", "==", "!=", ">=", ">"]),
                    n(self.rng.pick(&[0.0, 0.25, 0.5, 0.75, 1.0]))
                ),
                10 => self
                    .rng
                    .pick(&["First", "Last", "Highest", "Lowest"])
                    .to_string(),
                _ => "Threshold".to_string(),
            };
            if self.rng.chance(0.9) {
                fll.push_str(&format!("  activation: {activation}\n"));
            }
            for r in 0..n_rules {
                let antecedent = self.antecedent(&names, n_in, b == 0 && r < n_in, r);
                let mut then = Vec::new();
                let first = if b == 0 && r < n_out {
                    r
                } else {
                    self.rng.below(n_out)
                };
                let mut outs = vec![first];
                if self.rng.chance(0.3) {
                    let o = self.rng.below(n_out);
                    if o != first {
                        outs.push(o);
                    }
                }
                for o in outs {
                    let (var, terms, _) = &names[n_in + o];
                    let term = terms[self.rng.below(terms.len())].clone();
                    let mut hedges = String::new();
                    if self.rng.chance(0.15) {
                        hedges.push_str(self.rng.pick(&HEDGES));
                        hedges.push(' ');
                    }
                    then.push(format!("{var} is {hedges}{term}"));
                }
                let weight = if self.rng.chance(0.2) {
                    format!(" with {}", n(self.rng.round(0.0, 1.0)))
                } else {
                    String::new()
                };
                fll.push_str(&format!(
                    "  rule: if {antecedent} then {}{weight}\n",
                    then.join(" and ")
                ));
            }
        }
        Written { fll, inputs }
    }

    fn proposition(&mut self, names: &[(String, Vec<String>, bool)], var: usize) -> String {
        let (v, terms, _) = &names[var];
        let mut hedges = Vec::new();
        for _ in 0..self.rng.below(3) {
            if self.rng.chance(0.5) {
                hedges.push(self.rng.pick(&HEDGES));
            }
        }
        let mut words = hedges.join(" ");
        if !words.is_empty() {
            words.push(' ');
        }
        if self.rng.chance(0.05) {
            return format!("{v} is {words}any");
        }
        format!("{v} is {words}{}", terms[self.rng.below(terms.len())])
    }

    /// 1-4 propositions joined by `and`/`or`, with parentheses around a random run of them
    /// now and then (and without: fuzzylite binds `and` tighter than `or`).
    fn antecedent(
        &mut self,
        names: &[(String, Vec<String>, bool)],
        n_in: usize,
        must: bool,
        r: usize,
    ) -> String {
        let k = 1 + self.rng.below(4);
        let props: Vec<String> = (0..k)
            .map(|j| {
                let var = if j == 0 && must {
                    r
                } else if self.rng.chance(0.1) {
                    // A chained rule on an output.
                    n_in + self.rng.below(names.len() - n_in)
                } else {
                    self.rng.below(n_in)
                };
                if j == 0 && must {
                    let (v, terms, _) = &names[var];
                    format!("{v} is {}", terms[self.rng.below(terms.len())])
                } else {
                    self.proposition(names, var)
                }
            })
            .collect();
        let ops: Vec<&str> = (1..k)
            .map(|_| if self.rng.chance(0.55) { "and" } else { "or" })
            .collect();
        let (open, close) = if k >= 2 && self.rng.chance(0.5) {
            let i = self.rng.below(k - 1);
            let j = i + 1 + self.rng.below(k - i - 1);
            (i, j)
        } else {
            (usize::MAX, usize::MAX)
        };
        let mut s = String::new();
        for (j, p) in props.iter().enumerate() {
            if j > 0 {
                s.push_str(&format!(" {} ", ops[j - 1]));
            }
            if j == open {
                s.push('(');
            }
            s.push_str(p);
            if j == close {
                s.push(')');
            }
        }
        s
    }
}

/// Input rows: inside the range mostly, outside it now and then, exactly on a term's
/// parameters or the range's ends sometimes.
fn rows(rng: &mut Rng, inputs: &[(f64, f64, Vec<f64>)], count: usize) -> Vec<Vec<f64>> {
    (0..count)
        .map(|_| {
            inputs
                .iter()
                .map(|(lo, hi, params)| {
                    let w = hi - lo;
                    match rng.below(20) {
                        0 | 1 => lo - 0.3 * w * rng.unit(),
                        2 | 3 => hi + 0.3 * w * rng.unit(),
                        4..=6 if !params.is_empty() => params[rng.below(params.len())],
                        7 => *lo,
                        8 => *hi,
                        _ => lo + w * rng.unit(),
                    }
                })
                .collect()
        })
        .collect()
}

/// The disagreement, if any, of `fll` on `rows`: `Err` when either side refuses it.
fn compare(
    cli: &std::path::Path,
    dir: &std::path::Path,
    fll: &str,
    rows: &[Vec<f64>],
) -> Result<Result<Option<String>, String>, String> {
    let theirs = run_cli(cli, dir, fll, rows)?;
    let engine = match import_fll(fll, "vocabulary.fll") {
        Ok(e) => e,
        Err(e) => return Ok(Err(e)),
    };
    let ours = run_ours(&engine, rows);
    Ok(Ok(disagreement(&engine, &ours, &theirs).map(
        |(i, o, x, y)| {
            format!(
                "row {i} {:?}: output '{}' ours {x} fuzzylite {y}",
                rows[i],
                engine.outputs()[o].var.name
            )
        },
    )))
}

/// Removes rule lines and rows while the disagreement stays.
fn minimise(
    cli: &std::path::Path,
    dir: &std::path::Path,
    fll: &str,
    rows: &[Vec<f64>],
) -> (String, Vec<Vec<f64>>) {
    let still = |f: &str, r: &[Vec<f64>]| matches!(compare(cli, dir, f, r), Ok(Ok(Some(_))));
    let mut rows = rows.to_vec();
    while rows.len() > 1 {
        let fewer = rows[1..].to_vec();
        if !still(fll, &fewer) {
            break;
        }
        rows = fewer;
    }
    while rows.len() > 1 {
        let fewer = rows[..rows.len() - 1].to_vec();
        if !still(fll, &fewer) {
            break;
        }
        rows = fewer;
    }
    let mut lines: Vec<String> = fll.lines().map(str::to_string).collect();
    let mut changed = true;
    while changed {
        changed = false;
        for k in (0..lines.len()).rev() {
            let l = lines[k].trim_start();
            if !(l.starts_with("rule:") || l.starts_with("term:")) {
                continue;
            }
            let mut fewer = lines.clone();
            fewer.remove(k);
            if still(&(fewer.join("\n") + "\n"), &rows) {
                lines = fewer;
                changed = true;
            }
        }
    }
    (lines.join("\n") + "\n", rows)
}

#[test]
fn vocabulary_systems_agree_with_fuzzylite() {
    let Some(cli) = cli() else {
        println!("NOTICE: no fuzzylite CLI on PATH (apt-get install -y fuzzylite): not run");
        return;
    };
    let count: u64 = std::env::var("FUZZYLITE_VOCABULARY_SYSTEMS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(200);
    let seed: u64 = std::env::var("FUZZYLITE_VOCABULARY_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(6);
    let dir = scratch_dir("vocabulary");
    let (mut compared, mut skipped) = (0, 0);
    let (mut refused, mut disagree) = (Vec::new(), Vec::new());
    // Why fuzzylite could not evaluate the skipped systems (its first error line), counted.
    let mut why_skipped = std::collections::BTreeMap::<String, usize>::new();
    for k in 0..count {
        let s = seed.wrapping_mul(7_000_003).wrapping_add(k);
        let mut g = Gen { rng: Rng(s) };
        let w = g.system();
        let rows = rows(&mut g.rng, &w.inputs, 30);
        match compare(&cli, &dir, &w.fll, &rows) {
            // fuzzylite itself cannot evaluate it (e.g. Centroid over `aggregation: none`).
            Err(e) => {
                skipped += 1;
                let line = e.lines().find(|l| l.contains("error")).unwrap_or(&e);
                *why_skipped.entry(line.trim().to_string()).or_default() += 1;
            }
            Ok(Err(e)) => refused.push(format!("system {s}: refused: {e}\n{}", w.fll)),
            Ok(Ok(None)) => compared += 1,
            Ok(Ok(Some(what))) => {
                compared += 1;
                let (small, rows) = minimise(&cli, &dir, &w.fll, &rows);
                disagree.push(format!("system {s}: {what}\n  inputs: {rows:?}\n{small}"));
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    println!(
        "vocabulary systems: {count} generated (seed {seed}), {compared} compared, {} disagree, {} refused by us, {skipped} that fuzzylite cannot evaluate",
        disagree.len(),
        refused.len()
    );
    for (why, k) in &why_skipped {
        println!("  skipped {k}: {why}");
    }
    for r in &refused {
        println!("REFUSED {r}");
    }
    for d in &disagree {
        println!("DISAGREEMENT {d}");
    }
    assert!(refused.is_empty() && disagree.is_empty());
}
