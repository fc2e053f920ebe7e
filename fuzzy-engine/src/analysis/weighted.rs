//! Properties of the outputs read rule by rule (Takagi-Sugeno, Tsukamoto): what can be proven
//! from the system's form and what is only estimated on grids.
//!
//! Such an output is `sum(w_r z_r) / sum(w_r)` (weighted average) or `sum(w_r z_r)` (weighted
//! sum) over the fired rules, `w_r` a rule's activation and `z_r` its conclusion's value at the
//! inputs. Hence:
//! - **Range**: a weighted average of values in `[lo, hi]` with non-negative weights lies in
//!   `[lo, hi]`. For Constant and Linear conclusions the hull of their values over the input box
//!   is exact arithmetic on the coefficients (a plane's extremes lie at the box's corners), so
//!   the bound is proven; the default joins it where no rule may fire.
//! - **Continuity**: the quotient of continuous functions is continuous where its denominator
//!   does not vanish. It is proven when every antecedent set, norm, activation method and
//!   conclusion is continuous and the total activation never vanishes in the domain; where it
//!   vanishes the output falls to its default. For piecewise-linear antecedents with t-norms
//!   that are positive on positive arguments, each membership is on every open cell of the
//!   breakpoint grid either 0 throughout or positive throughout, so evaluating the breakpoints
//!   and the cell midpoints decides exactly whether the activation vanishes; otherwise a dense
//!   grid only estimates it. Independently of the proof, the steepest steps of the grid are
//!   bisected: a step that does not shrink with its interval is a jump.

use crate::engine::{Engine, Output};
use crate::error::EvalError;
use crate::membership::MembershipFunction;
use crate::operators::{Activation, Aggregation, SNorm, TNorm};
use crate::surface::fmt_num;
use crate::system::{Defuzzifier, System, Weighting};

use super::{candidates, Grid};

/// How an output read rule by rule is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reading {
    /// Constant, Linear or Function conclusions, each the value at the inputs.
    TakagiSugeno,
    /// Monotonic conclusions, each inverted at its activation.
    Tsukamoto,
    /// Other shapes read at their activation (fuzzylite's fallback).
    Membership,
}

impl std::fmt::Display for Reading {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::TakagiSugeno => "Takagi-Sugeno",
            Self::Tsukamoto => "Tsukamoto",
            Self::Membership => "per-rule memberships",
        })
    }
}

/// A proven interval of an output's values over the whole input domain.
#[derive(Debug, Clone, PartialEq)]
pub struct Bound {
    /// Smallest value possible.
    pub lo: f64,
    /// Largest value possible.
    pub hi: f64,
    /// Why it holds, in words.
    pub how: String,
}

/// A discontinuity of an output found by bisection.
#[derive(Debug, Clone, PartialEq)]
pub struct Jump {
    /// Input along which the output jumps.
    pub input: String,
    /// Size of the jump (the difference across an interval of width ~1e-12 of the universe).
    pub size: f64,
    /// Where.
    pub at: Vec<f64>,
}

/// What is proven and estimated of one output read rule by rule.
#[derive(Debug, Clone, PartialEq)]
pub struct WeightedOutput {
    /// Output name.
    pub output: String,
    /// How its conclusions are read.
    pub reading: Reading,
    /// `WeightedAverage` or `WeightedSum`.
    pub defuzzifier: &'static str,
    /// The proven range, or why none is proven.
    pub bound: Result<Bound, String>,
    /// The conditions of the continuity proof that this system does not meet (empty: all met
    /// but possibly the activation's vanishing).
    pub unproven: Vec<String>,
    /// A point where no rule concluding this output fires, if one was found.
    pub vanishes_at: Option<Vec<f64>>,
    /// Whether the search for such a point was exhaustive (a proof either way).
    pub vanish_exact: bool,
    /// How the vanishing was searched.
    pub vanish_method: String,
    /// The largest discontinuity found by bisecting the steepest grid steps.
    pub jump: Option<Jump>,
    /// Smallest and largest value reached on the grid (finite values only).
    pub reach: (f64, f64),
}

impl WeightedOutput {
    /// True when continuity is proven: every condition met and the activation shown never to
    /// vanish.
    #[must_use]
    pub fn continuity_proven(&self) -> bool {
        self.unproven.is_empty() && self.vanish_exact && self.vanishes_at.is_none()
    }

    /// True when the values reached lie in the proven bound (within `tol` of the output range).
    #[must_use]
    pub fn within_bound(&self, tol: f64) -> bool {
        match &self.bound {
            Ok(b) => {
                let slack = tol * (b.hi - b.lo).abs().max(1.0);
                !(self.reach.0 < b.lo - slack || self.reach.1 > b.hi + slack)
            }
            Err(_) => true,
        }
    }
}

/// Bisection steps of a suspected jump: the interval shrinks by 2^-40.
const BISECTIONS: usize = 40;
/// Steepest grid steps bisected per input and output.
const STEEPEST: usize = 8;
/// Largest breakpoint-and-midpoint grid searched exhaustively for a vanishing activation.
const VANISH_BUDGET: usize = 2_000_000;

/// Whether `o` is read rule by rule by a weighted defuzzifier.
pub(super) fn is_weighted(o: &Output) -> bool {
    o.per_rule
        && matches!(
            o.defuzzifier,
            Defuzzifier::WeightedAverage | Defuzzifier::WeightedSum
        )
}

fn reading(o: &Output) -> Reading {
    let terms = &o.var.terms;
    match o.weighting {
        Weighting::TakagiSugeno => Reading::TakagiSugeno,
        Weighting::Tsukamoto => Reading::Tsukamoto,
        _ if terms.iter().any(|t| t.mf.is_sugeno()) => Reading::TakagiSugeno,
        _ if !terms.is_empty() && terms.iter().all(|t| t.mf.is_monotonic()) => Reading::Tsukamoto,
        _ => Reading::Membership,
    }
}

/// Whether an antecedent set is continuous over `[lo, hi]`: piecewise-linear shapes are
/// checked beside each breakpoint, the curved shapes are continuous by their formulas.
fn set_continuous(mf: &MembershipFunction, lo: f64, hi: f64) -> Option<bool> {
    if let MembershipFunction::Scaled { shape, .. } = mf {
        return set_continuous(shape, lo, hi);
    }
    if matches!(
        mf,
        MembershipFunction::Function { .. }
            | MembershipFunction::Linear { .. }
            | MembershipFunction::Constant { .. }
    ) {
        return None;
    }
    let Some(bps) = mf.breakpoints() else {
        return Some(true);
    };
    let d = 1e-12 * (hi - lo);
    Some(bps.iter().filter(|b| **b >= lo && **b <= hi).all(|&b| {
        let y = mf.eval(b);
        (b - d < lo || (mf.eval(b - d) - y).abs() <= 1e-6)
            && (b + d > hi || (mf.eval(b + d) - y).abs() <= 1e-6)
    }))
}

fn tnorm_continuous(t: TNorm) -> bool {
    !matches!(t, TNorm::DrasticProduct | TNorm::NilpotentMinimum)
}

/// t-norms positive wherever both arguments are: the zero set of a conjunction is then the
/// union of its clauses' zero sets.
fn tnorm_positive(t: TNorm) -> bool {
    matches!(
        t,
        TNorm::Minimum | TNorm::AlgebraicProduct | TNorm::EinsteinProduct | TNorm::HamacherProduct
    )
}

fn snorm_continuous(s: SNorm) -> bool {
    !matches!(s, SNorm::DrasticSum | SNorm::NilpotentMaximum)
}

/// The blocks' (and, or, activation) in block order: the first rule block, then `blocks`.
fn block_operators(system: &System) -> Vec<(TNorm, SNorm, Activation)> {
    let ops = system.operators;
    let mut v = vec![(ops.and, ops.or, system.activation)];
    for b in &system.blocks {
        v.push((
            b.and.unwrap_or(ops.and),
            b.or.unwrap_or(ops.or),
            b.activation,
        ));
    }
    v
}

fn block_of(origin: &crate::engine::RuleOrigin) -> usize {
    match origin {
        crate::engine::RuleOrigin::TableCell { .. }
        | crate::engine::RuleOrigin::ListRule { .. } => 0,
        crate::engine::RuleOrigin::BlockRule { block, .. } => block + 1,
    }
}

/// The hull of a Takagi-Sugeno conclusion's values over the input box, `None` for a Function.
fn term_hull(mf: &MembershipFunction, boxes: &[(f64, f64)]) -> Option<(f64, f64)> {
    match mf {
        MembershipFunction::Constant { value } => Some((*value, *value)),
        MembershipFunction::Linear { coefficients } => {
            let c0 = coefficients.get(boxes.len()).copied().unwrap_or(0.0);
            let (mut lo, mut hi) = (c0, c0);
            for (c, &(a, b)) in coefficients.iter().zip(boxes) {
                lo += (c * a).min(c * b);
                hi += (c * a).max(c * b);
            }
            Some((lo, hi))
        }
        MembershipFunction::Ramp { start, end } => Some((start.min(*end), start.max(*end))),
        _ => None,
    }
}

/// Analyses every output read rule by rule; `values[point][output]` are the dense grid's.
pub(super) fn analyze(
    system: &System,
    engine: &Engine,
    grid: &Grid,
    values: &[Vec<f64>],
    tolerance: f64,
) -> Result<Vec<WeightedOutput>, EvalError> {
    let weighted: Vec<usize> = (0..engine.outputs().len())
        .filter(|&o| is_weighted(&engine.outputs()[o]))
        .collect();
    if weighted.is_empty() {
        return Ok(Vec::new());
    }
    let shapes: Vec<_> = (0..engine.rule_count())
        .filter_map(|r| engine.rule_shape(r))
        .collect();
    let blocks = block_operators(system);
    let threshold = system.operators.activation_threshold;
    let boxes: Vec<(f64, f64)> = engine
        .inputs()
        .iter()
        .map(|v| (v.universe.min, v.universe.max))
        .collect();
    // Conditions shared by every output: the antecedent sets and the norms.
    let mut common = Vec::new();
    for v in engine.inputs() {
        for t in &v.terms {
            match set_continuous(&t.mf, v.universe.min, v.universe.max) {
                Some(true) => {}
                Some(false) => {
                    common.push(format!("{}.{} ({}) jumps", v.name, t.name, t.mf.kind()))
                }
                None => common.push(format!(
                    "{}.{} ({}) is not analysed",
                    v.name,
                    t.name,
                    t.mf.kind()
                )),
            }
        }
    }
    let exact_sets = engine
        .inputs()
        .iter()
        .all(|v| v.terms.iter().all(|t| t.mf.is_piecewise_linear()));
    // Per block: the conditions it breaks, and whether its conjunctions vanish only where a
    // clause does.
    let block_conditions: Vec<(Vec<String>, bool)> = blocks
        .iter()
        .enumerate()
        .map(|(b, &(and, or, activation))| {
            let name = if b == 0 {
                "the rules".to_string()
            } else {
                format!("blocks[{}]", b - 1)
            };
            let mut c = Vec::new();
            if !tnorm_continuous(and) {
                c.push(format!("{name}: AND {and:?} is discontinuous"));
            }
            if !snorm_continuous(or) {
                c.push(format!("{name}: OR {or:?} is discontinuous"));
            }
            if !matches!(activation, Activation::General | Activation::Proportional) {
                c.push(format!(
                    "{name}: the activation method {} selects rules",
                    activation_name(activation)
                ));
            }
            (c, tnorm_positive(and))
        })
        .collect();
    let mut scratch = engine.scratch();
    let mut out = vec![0.0; engine.outputs().len()];
    let n = engine.inputs().len();
    let mut result = Vec::new();
    for &o in &weighted {
        let output = &engine.outputs()[o];
        let read = reading(output);
        let rules: Vec<usize> = (0..shapes.len())
            .filter(|&r| shapes[r].consequents.iter().any(|&(oo, _)| oo == o))
            .collect();
        let concluded: Vec<usize> = {
            let mut k: Vec<usize> = shapes
                .iter()
                .flat_map(|s| s.consequents.iter())
                .filter(|&&(oo, _)| oo == o)
                .map(|&(_, k)| k)
                .collect();
            k.sort_unstable();
            k.dedup();
            k
        };
        let mut unproven = common.clone();
        let mut used_blocks: Vec<usize> =
            rules.iter().map(|&r| block_of(&shapes[r].origin)).collect();
        used_blocks.sort_unstable();
        used_blocks.dedup();
        let mut exact_zero_sets = exact_sets;
        for &b in &used_blocks {
            if let Some((c, positive)) = block_conditions.get(b) {
                unproven.extend(c.iter().cloned());
                exact_zero_sets &= *positive;
            }
        }
        if !matches!(
            output.aggregation,
            Aggregation::None
                | Aggregation::Maximum
                | Aggregation::Sum
                | Aggregation::BoundedSum
                | Aggregation::ProbabilisticSum
                | Aggregation::EinsteinSum
                | Aggregation::HamacherSum
                | Aggregation::NormalizedSum
        ) {
            unproven.push(format!(
                "its aggregation {:?} is discontinuous",
                output.aggregation
            ));
        }
        for &k in &concluded {
            let t = &output.var.terms[k];
            let ok = match read {
                Reading::TakagiSugeno => matches!(
                    t.mf,
                    MembershipFunction::Constant { .. } | MembershipFunction::Linear { .. }
                ),
                Reading::Tsukamoto => matches!(t.mf, MembershipFunction::Ramp { .. }),
                Reading::Membership => false,
            };
            if !ok {
                unproven.push(format!(
                    "{}.{}: the {read} value of a {} is not proven continuous",
                    output.var.name,
                    t.name,
                    t.mf.kind()
                ));
            }
        }
        // The range.
        let unbounded_or =
            blocks.iter().enumerate().any(|(b, &(_, or, _))| {
                used_blocks.contains(&b) && matches!(or, SNorm::UnboundedSum)
            }) || matches!(output.aggregation, Aggregation::Sum);
        let hulls: Option<Vec<(f64, f64)>> = concluded
            .iter()
            .map(|&k| {
                let mf = &output.var.terms[k].mf;
                match (read, mf) {
                    (Reading::TakagiSugeno, MembershipFunction::Ramp { .. }) => None,
                    (Reading::Tsukamoto, MembershipFunction::Ramp { .. }) if !unbounded_or => {
                        term_hull(mf, &boxes)
                    }
                    (Reading::Tsukamoto, _) => None,
                    _ => term_hull(mf, &boxes),
                }
            })
            .collect();
        let weighted_sum = matches!(output.defuzzifier, Defuzzifier::WeightedSum);
        let mut bound: Result<Bound, String> = match (&hulls, read) {
            (None, Reading::TakagiSugeno) => {
                Err("a Function conclusion is not bounded".to_string())
            }
            (None, Reading::Tsukamoto) => Err(
                "fuzzylite's inverses of shapes other than Ramp (or activations above 1) are not bounded"
                    .to_string(),
            ),
            (None, Reading::Membership) | (_, Reading::Membership) => {
                Err("memberships read at the activation are not bounded".to_string())
            }
            (Some(h), _) if h.is_empty() => Err("no rule concludes it".to_string()),
            (Some(h), _) if !weighted_sum => Ok(Bound {
                lo: h.iter().map(|x| x.0).fold(f64::INFINITY, f64::min),
                hi: h.iter().map(|x| x.1).fold(f64::NEG_INFINITY, f64::max),
                how: "hull of the conclusions' values over the input box (weighted average)"
                    .to_string(),
            }),
            (Some(_), _) if unbounded_or || !matches!(output.aggregation, Aggregation::None) => {
                Err("a weighted sum with aggregated or unbounded activations is not bounded"
                    .to_string())
            }
            (Some(_), _) => {
                // Each fired rule adds w z with w in [0, 1].
                let (mut lo, mut hi) = (0.0, 0.0);
                for &r in &rules {
                    for &(oo, k) in &shapes[r].consequents {
                        if oo == o {
                            if let Some((a, b)) = term_hull(&output.var.terms[k].mf, &boxes) {
                                lo += f64::min(0.0, a);
                                hi += f64::max(0.0, b);
                            }
                        }
                    }
                }
                Ok(Bound {
                    lo,
                    hi,
                    how: "sum over the rules of the conclusions' hulls with 0 (weighted sum, activations in [0, 1])".to_string(),
                })
            }
        };
        // Where the total activation vanishes.
        let fires = |p: &[f64], scratch: &mut crate::Scratch| -> Result<bool, EvalError> {
            engine.fire_rules(p, scratch)?;
            let a = scratch.activations();
            Ok(rules.iter().any(|&r| a[r] > threshold))
        };
        let mut vanishes_at = None;
        let mut p = vec![0.0; n];
        let cands: Option<Vec<Vec<f64>>> = (0..n).map(|i| candidates(engine, i)).collect();
        let cells: Option<Vec<Vec<f64>>> = cands.map(|c| {
            c.into_iter()
                .map(|xs| {
                    let mut v = xs.clone();
                    v.extend(xs.windows(2).map(|w| 0.5 * (w[0] + w[1])));
                    v.sort_by(f64::total_cmp);
                    v
                })
                .collect()
        });
        let total: Option<usize> = cells.as_ref().map(|c| c.iter().map(Vec::len).product());
        let (vanish_exact, vanish_method) = match (&cells, total) {
            (Some(cells), Some(total)) if exact_zero_sets && total <= VANISH_BUDGET => {
                for k in 0..total {
                    let mut r = k;
                    for i in (0..n).rev() {
                        p[i] = cells[i][r % cells[i].len()];
                        r /= cells[i].len();
                    }
                    if !fires(&p, &mut scratch)? {
                        vanishes_at = Some(p.clone());
                        break;
                    }
                }
                let sizes: Vec<String> = cells.iter().map(|c| c.len().to_string()).collect();
                (
                    true,
                    format!(
                        "exhaustive: the {} grid of breakpoints and cell midpoints",
                        sizes.join("x")
                    ),
                )
            }
            _ => {
                for k in 0..grid.points {
                    grid.point(k, &mut p);
                    if !fires(&p, &mut scratch)? {
                        vanishes_at = Some(p.clone());
                        break;
                    }
                }
                (
                    false,
                    format!(
                        "estimated on the {}-point grid ({})",
                        grid.points,
                        if exact_zero_sets {
                            "breakpoint grid too large"
                        } else {
                            "terms not all piecewise linear, or a t-norm that vanishes on positive arguments"
                        }
                    ),
                )
            }
        };
        let may_default = vanishes_at.is_some() || !vanish_exact;
        if let Ok(b) = &mut bound {
            if may_default {
                match output.default {
                    Some(d) if d.is_finite() => {
                        b.lo = b.lo.min(d);
                        b.hi = b.hi.max(d);
                        b.how.push_str(", with the default where no rule fires");
                    }
                    Some(_) => b.how.push_str(", or NaN (the default) where no rule fires"),
                    None => {}
                }
            }
            if output.lock_range {
                b.lo = b.lo.max(output.var.universe.min);
                b.hi = b.hi.min(output.var.universe.max);
                b.how.push_str(", clamped to the universe");
            }
        }
        // Jumps: bisect the steepest steps of the grid along each input.
        let column: Vec<f64> = values.iter().map(|v| v[o]).collect();
        let mut jump: Option<Jump> = None;
        let scale = output.var.universe.width().max(f64::MIN_POSITIVE);
        for i in 0..n {
            let stride = grid.stride(i);
            let axis = &grid.axes[i];
            let mut steps: Vec<(f64, usize)> = (0..grid.points)
                .filter(|k| (k / stride) % axis.len() + 1 < axis.len())
                .filter_map(|k| {
                    let d = (column[k + stride] - column[k]).abs();
                    d.is_finite().then_some((d, k))
                })
                .collect();
            steps.sort_by(|a, b| b.0.total_cmp(&a.0));
            for &(d, k) in steps.iter().take(STEEPEST) {
                if d <= tolerance * scale {
                    break;
                }
                grid.point(k, &mut p);
                let (mut a, mut b) = (p[i], p[i] + (axis[1] - axis[0]));
                let mut value = |x: f64, p: &mut [f64], scratch: &mut crate::Scratch| {
                    p[i] = x;
                    match engine.evaluate(p, &mut out, scratch) {
                        Ok(_) | Err(EvalError::NoRuleFired { .. }) => Ok(out[o]),
                        Err(e) => Err(e),
                    }
                };
                let (mut fa, mut fb) = (
                    value(a, &mut p, &mut scratch)?,
                    value(b, &mut p, &mut scratch)?,
                );
                for _ in 0..BISECTIONS {
                    let m = 0.5 * (a + b);
                    let fm = value(m, &mut p, &mut scratch)?;
                    let (left, right) = ((fm - fa).abs(), (fb - fm).abs());
                    if left.is_nan() || right.is_nan() {
                        break;
                    }
                    if left >= right {
                        (b, fb) = (m, fm);
                    } else {
                        (a, fa) = (m, fm);
                    }
                }
                let size = (fb - fa).abs();
                if size > 1e-6 * scale && jump.as_ref().is_none_or(|j| size > j.size) {
                    p[i] = a;
                    jump = Some(Jump {
                        input: engine.inputs()[i].name.clone(),
                        size,
                        at: p.clone(),
                    });
                }
            }
        }
        let finite = column.iter().copied().filter(|v| v.is_finite());
        let reach = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        result.push(WeightedOutput {
            output: output.var.name.clone(),
            reading: read,
            defuzzifier: output.defuzzifier.kind(),
            bound,
            unproven,
            vanishes_at,
            vanish_exact,
            vanish_method,
            jump,
            reach,
        });
    }
    Ok(result)
}

/// True unless conclusion `a` at `x` is minus conclusion `b` at `-x` for every `x`.
pub(super) fn sugeno_unmirrored(
    a: &MembershipFunction,
    b: &MembershipFunction,
    n_inputs: usize,
    tolerance: f64,
) -> bool {
    // Both as planes: (slopes, offset).
    let plane = |m: &MembershipFunction| -> Option<(Vec<f64>, f64)> {
        match m {
            MembershipFunction::Constant { value } => Some((vec![0.0; n_inputs], *value)),
            MembershipFunction::Linear { coefficients } => Some((
                (0..n_inputs)
                    .map(|i| coefficients.get(i).copied().unwrap_or(0.0))
                    .collect(),
                coefficients.get(n_inputs).copied().unwrap_or(0.0),
            )),
            _ => None,
        }
    };
    let (Some((sa, ca)), Some((sb, cb))) = (plane(a), plane(b)) else {
        return true;
    };
    !(sa.iter().zip(&sb).all(|(x, y)| (x - y).abs() <= tolerance) && (ca + cb).abs() <= tolerance)
}

fn activation_name(a: Activation) -> &'static str {
    match a {
        Activation::General => "General",
        Activation::First { .. } => "First",
        Activation::Last { .. } => "Last",
        Activation::Highest { .. } => "Highest",
        Activation::Lowest { .. } => "Lowest",
        Activation::Proportional => "Proportional",
        Activation::Threshold { .. } => "Threshold",
    }
}

/// Lines of `vpt rules check` for one output read rule by rule.
pub(super) fn describe(w: &WeightedOutput, names: &[String], tol: f64) -> Vec<String> {
    let point = |p: &[f64]| {
        names
            .iter()
            .zip(p)
            .map(|(n, x)| format!("{n}={}", fmt_num(*x, 4)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut lines = vec![format!(
        "  {} ({}, {}, read rule by rule):",
        w.output, w.reading, w.defuzzifier
    )];
    match &w.bound {
        Ok(b) => lines.push(format!(
            "    range: {}: proven within [{}, {}] ({}); reached [{}, {}] on the grid",
            if w.within_bound(tol) {
                "ok"
            } else {
                "VIOLATED"
            },
            fmt_num(b.lo, 4),
            fmt_num(b.hi, 4),
            b.how,
            fmt_num(w.reach.0, 4),
            fmt_num(w.reach.1, 4)
        )),
        Err(why) => lines.push(format!(
            "    range: not proven ({why}); estimated [{}, {}] on the grid",
            fmt_num(w.reach.0, 4),
            fmt_num(w.reach.1, 4)
        )),
    }
    let vanish = match &w.vanishes_at {
        Some(p) => format!(
            "no rule concluding it fires at ({}), where it takes its default",
            point(p)
        ),
        None if w.vanish_exact => "the total activation never vanishes".to_string(),
        None => "the total activation did not vanish on the grid".to_string(),
    };
    if let Some(j) = &w.jump {
        lines.push(format!(
            "    continuity: VIOLATED: jumps by {} along {} at ({}), found by bisection; {vanish} ({})",
            fmt_num(j.size, 6),
            j.input,
            point(&j.at),
            w.vanish_method
        ));
    } else if w.continuity_proven() {
        lines.push(format!(
            "    continuity: proven: continuous antecedent sets, norms and conclusions, and {vanish} ({})",
            w.vanish_method
        ));
    } else {
        let mut why = w.unproven.clone();
        if w.vanishes_at.is_some() || !w.vanish_exact {
            why.push(vanish);
        }
        lines.push(format!(
            "    continuity: not proven ({}; {}); estimated: no jump found bisecting the steepest grid steps",
            why.join("; "),
            w.vanish_method
        ));
    }
    lines
}
