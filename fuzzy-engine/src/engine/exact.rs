//! Exact defuzzification: the integrals of the aggregated set, not a sampled sum.
//!
//! When every activated term is piecewise linear the aggregated set is, between its breakpoints
//! (term breakpoints, clip-level crossings under Minimum implication, and the crossings of the
//! implied terms under Maximum or BoundedSum aggregation), a polynomial of degree at most two,
//! so Simpson's rule on each piece is exact for both `mu` and `x mu`. Otherwise each piece is
//! integrated by adaptive Simpson quadrature to a relative tolerance of 1e-10.

use super::{Engine, Scratch, ScratchView};
use crate::operators::{Aggregation, Implication};
use crate::system::Defuzzifier;

/// Relative tolerance of the adaptive quadrature.
const TOLERANCE: f64 = 1e-10;
/// Deepest bisection of the adaptive quadrature.
const MAX_DEPTH: u32 = 32;
/// Bisection steps that locate the area bisector inside its piece.
const BISECTION_STEPS: u32 = 80;

/// `(integral of mu, integral of x mu)`.
type Moments = (f64, f64);

fn add(a: Moments, b: Moments) -> Moments {
    (a.0 + b.0, a.1 + b.1)
}

fn simpson(f: &dyn Fn(f64) -> f64, lo: f64, hi: f64) -> Moments {
    // The ends are taken just inside the piece: a jump (rectangle, binary) at a breakpoint
    // then counts with the value of the piece it bounds.
    let eps = 1e-13 * (hi - lo).abs().max(f64::MIN_POSITIVE);
    let (a, b) = (lo + eps, hi - eps);
    let m = 0.5 * (lo + hi);
    let (fa, fm, fb) = (f(a), f(m), f(b));
    let w = (hi - lo) / 6.0;
    (
        w * (fa + 4.0 * fm + fb),
        w * (lo * fa + 4.0 * m * fm + hi * fb),
    )
}

fn adaptive(
    f: &dyn Fn(f64) -> f64,
    lo: f64,
    hi: f64,
    whole: Moments,
    tol: f64,
    depth: u32,
) -> Moments {
    let m = 0.5 * (lo + hi);
    let left = simpson(f, lo, m);
    let right = simpson(f, m, hi);
    let both = add(left, right);
    let err = (both.0 - whole.0)
        .abs()
        .max((both.1 - whole.1).abs() / (lo.abs().max(hi.abs()).max(1.0)));
    if depth >= MAX_DEPTH || err <= 15.0 * tol {
        both
    } else {
        add(
            adaptive(f, lo, m, left, 0.5 * tol, depth + 1),
            adaptive(f, m, hi, right, 0.5 * tol, depth + 1),
        )
    }
}

/// Adds to `points` the root of `f` inside `(lo, hi)`, where `f` is linear.
fn crossing(points: &mut Vec<f64>, lo: f64, hi: f64, f: impl Fn(f64) -> f64) {
    let eps = 1e-12 * (hi - lo);
    let (a, b) = (lo + eps, hi - eps);
    let (fa, fb) = (f(a), f(b));
    if fa * fb < 0.0 {
        let x = a + (b - a) * fa / (fa - fb);
        if x > lo && x < hi {
            points.push(x);
        }
    }
}

fn sort_dedup(points: &mut Vec<f64>) {
    points.sort_unstable_by(f64::total_cmp);
    points.dedup_by(|a, b| (*a - *b).abs() <= 1e-15 * a.abs().max(1.0));
}

impl Engine {
    /// Exact Centroid or Bisector of output `o`; `None` when the aggregated set is empty.
    pub(super) fn exact_defuzzify(&self, o: usize, s: &mut Scratch) -> Option<f64> {
        let out = &self.outputs[o];
        let (min, max) = (out.var.universe.min, out.var.universe.max);
        let Scratch {
            term_activation,
            fired,
            activated,
            points,
            ..
        } = s;
        activated.clear();
        let view = ScratchView {
            term_activation,
            fired,
        };
        self.for_each_activated_view(o, &view, |k, a, imp| activated.push((k, a, imp)));
        if activated.is_empty() {
            return None;
        }
        let terms = &out.var.terms;
        let agg = out.aggregation;
        // Minimum and Product keep a piecewise-linear term piecewise polynomial of degree 1
        // (clipped) or 1 (scaled); the other t-norms do not.
        let linear = activated.iter().all(|&(k, _, imp)| {
            terms[k].mf.is_piecewise_linear()
                && matches!(imp, Implication::Minimum | Implication::Product)
        });
        points.clear();
        points.extend([min, max]);
        for &(k, a, imp) in activated.iter() {
            let t = &terms[k];
            points.extend(
                t.breakpoints
                    .iter()
                    .copied()
                    .filter(|b| *b > min && *b < max),
            );
            if linear && imp == Implication::Minimum && a < 1.0 {
                // The clip level a meets the term once at most on each of its linear pieces.
                let mut lo = min;
                for b in t.breakpoints.iter().copied().chain(std::iter::once(max)) {
                    let hi = b.min(max);
                    if hi > lo {
                        crossing(points, lo, hi, |x| t.mf.eval(x) - a);
                    }
                    lo = lo.max(hi);
                }
            }
        }
        sort_dedup(points);
        let implied =
            |k: usize, a: f64, imp: Implication, x: f64| imp.apply(a, terms[k].mf.eval(x));
        if linear && matches!(agg, Aggregation::Maximum | Aggregation::BoundedSum) {
            let n = points.len();
            for i in 0..n - 1 {
                let (lo, hi) = (points[i], points[i + 1]);
                if agg == Aggregation::BoundedSum {
                    let list = &*activated;
                    crossing(points, lo, hi, |x| {
                        list.iter()
                            .map(|&(k, a, i)| implied(k, a, i, x))
                            .sum::<f64>()
                            - 1.0
                    });
                    continue;
                }
                for (j, &(kj, aj, ij)) in activated.iter().enumerate() {
                    for &(kk, ak, ik) in &activated[j + 1..] {
                        crossing(points, lo, hi, |x| {
                            implied(kj, aj, ij, x) - implied(kk, ak, ik, x)
                        });
                    }
                }
            }
            sort_dedup(points);
        }
        let list = &*activated;
        let mu = |x: f64| {
            list.iter()
                .fold(0.0, |y, &(k, a, i)| agg.apply(y, implied(k, a, i, x)))
        };
        let tol = TOLERANCE * (max - min);
        let piece = |lo: f64, hi: f64| {
            let whole = simpson(&mu, lo, hi);
            if linear {
                whole
            } else {
                adaptive(&mu, lo, hi, whole, tol, 0)
            }
        };
        let mut total = (0.0, 0.0);
        for w in points.windows(2) {
            total = add(total, piece(w[0], w[1]));
        }
        if total.0 <= 0.0 {
            return None;
        }
        match out.defuzzifier {
            Defuzzifier::Bisector { .. } => {
                let half = 0.5 * total.0;
                let mut run = 0.0;
                for w in points.windows(2) {
                    let area = piece(w[0], w[1]).0;
                    if run + area >= half {
                        // Inside this piece the area grows monotonically with x: bisect it.
                        let (mut lo, mut hi) = (w[0], w[1]);
                        for _ in 0..BISECTION_STEPS {
                            let m = 0.5 * (lo + hi);
                            if run + piece(w[0], m).0 < half {
                                lo = m;
                            } else {
                                hi = m;
                            }
                        }
                        return Some(0.5 * (lo + hi));
                    }
                    run += area;
                }
                Some(max)
            }
            _ => Some(total.1 / total.0),
        }
    }
}
