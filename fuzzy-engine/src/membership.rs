//! Membership functions: the shapes that say how much a crisp value belongs to a linguistic term.
//!
//! Definitions follow the Fuzzy Logic Toolbox / fuzzylite conventions (`trimf`, `trapmf`,
//! `gaussmf`, `gauss2mf`, `gbellmf`, `sigmf`, `dsigmf`, `psigmf`, `smf`, `zmf`, `pimf`), so that
//! systems written for those tools mean the same here.

use serde::{Deserialize, Serialize};

/// Samples used to locate the maximum of shapes that have no closed-form peak.
const PEAK_SAMPLES: usize = 10_001;

/// A membership function mu(x) in [0, 1], as written in a RON ruleset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum MembershipFunction {
    /// Triangle rising from `a` to its peak at `b` and falling to `c` (`trimf`).
    Triangle {
        /// Left foot.
        a: f64,
        /// Peak.
        b: f64,
        /// Right foot.
        c: f64,
    },
    /// Trapezoid rising from `a` to `b`, flat to `c`, falling to `d` (`trapmf`); `a == b` gives a
    /// left shoulder, `c == d` a right shoulder.
    Trapezoid {
        /// Left foot.
        a: f64,
        /// Left end of the plateau.
        b: f64,
        /// Right end of the plateau.
        c: f64,
        /// Right foot.
        d: f64,
    },
    /// 1 on `[start, end]`, 0 elsewhere.
    Rectangle {
        /// First value of the plateau.
        start: f64,
        /// Last value of the plateau.
        end: f64,
    },
    /// exp(-(x - mean)^2 / (2 sigma^2)) (`gaussmf`).
    Gaussian {
        /// Centre.
        mean: f64,
        /// Standard deviation, > 0.
        sigma: f64,
    },
    /// Two-sided Gaussian (`gauss2mf`): the left half of one Gaussian up to `mean1`, 1 between the
    /// means, the right half of another from `mean2`.
    Gaussian2 {
        /// Centre of the left half.
        mean1: f64,
        /// Width of the left half, > 0.
        sigma1: f64,
        /// Centre of the right half.
        mean2: f64,
        /// Width of the right half, > 0.
        sigma2: f64,
    },
    /// Generalized bell 1 / (1 + |(x - center) / width|^(2 slope)) (`gbellmf`).
    Bell {
        /// Centre.
        center: f64,
        /// Half width at membership 0.5, > 0.
        width: f64,
        /// Steepness of the flanks.
        slope: f64,
    },
    /// 1 / (1 + exp(-slope (x - inflection))) (`sigmf`); a negative slope opens to the left.
    Sigmoid {
        /// Point of membership 0.5.
        inflection: f64,
        /// Steepness; its sign gives the direction.
        slope: f64,
    },
    /// |sig(rising, left) - sig(falling, right)| (`dsigmf`, fuzzylite's SigmoidDifference).
    SigmoidDifference {
        /// Inflection of the first sigmoid.
        left: f64,
        /// Slope of the first sigmoid.
        rising: f64,
        /// Slope of the second sigmoid.
        falling: f64,
        /// Inflection of the second sigmoid.
        right: f64,
    },
    /// sig(rising, left) * sig(falling, right) (`psigmf`, fuzzylite's SigmoidProduct).
    SigmoidProduct {
        /// Inflection of the first sigmoid.
        left: f64,
        /// Slope of the first sigmoid.
        rising: f64,
        /// Slope of the second sigmoid (negative to close the bump).
        falling: f64,
        /// Inflection of the second sigmoid.
        right: f64,
    },
    /// Spline-based S curve from 0 at `start` to 1 at `end` (`smf`).
    SShape {
        /// Last value of membership 0.
        start: f64,
        /// First value of membership 1.
        end: f64,
    },
    /// Spline-based Z curve from 1 at `start` to 0 at `end` (`zmf`).
    ZShape {
        /// Last value of membership 1.
        start: f64,
        /// First value of membership 0.
        end: f64,
    },
    /// Pi curve: an S curve from `a` to `b`, 1 to `c`, a Z curve to `d` (`pimf`).
    PiShape {
        /// Left foot.
        a: f64,
        /// Left shoulder.
        b: f64,
        /// Right shoulder.
        c: f64,
        /// Right foot.
        d: f64,
    },
    /// Linear from 0 at `start` to 1 at `end`, constant beyond (fuzzylite's Ramp); `start > end`
    /// makes a falling ramp.
    Ramp {
        /// Where membership leaves 0.
        start: f64,
        /// Where membership reaches 1.
        end: f64,
    },
    /// (e - i) / (2e - i - x) rising to 1 at `end` (or falling from it when `inflection > end`),
    /// 1 beyond (fuzzylite's Concave).
    Concave {
        /// Point of membership 0.5.
        inflection: f64,
        /// Point of membership 1.
        end: f64,
    },
    /// 0.5 (1 + cos(2 pi (x - center) / width)) within `center +- width / 2`, 0 outside
    /// (fuzzylite's Cosine).
    Cosine {
        /// Peak.
        center: f64,
        /// Full width of the support, > 0.
        width: f64,
    },
    /// exp(-|10 (x - center) / width|) (fuzzylite's Spike).
    Spike {
        /// Peak.
        center: f64,
        /// Width scale, > 0.
        width: f64,
    },
    /// 1 from `start` towards `direction` (+inf: x >= start, -inf: x <= start), else 0
    /// (fuzzylite's Binary).
    Binary {
        /// The edge.
        start: f64,
        /// Which side is 1: a value above `start` (usually +inf) or below (usually -inf).
        direction: f64,
    },
    /// A quarter circle from 0 at `start` to 1 at `end`, 1 beyond `end` (fuzzylite's Arc).
    Arc {
        /// Where membership is 0.
        start: f64,
        /// Where membership reaches 1.
        end: f64,
    },
    /// The upper half of an ellipse over `[start, end]`, 1 at its middle (fuzzylite's
    /// SemiEllipse).
    SemiEllipse {
        /// Left end.
        start: f64,
        /// Right end.
        end: f64,
    },
    /// 1 exactly at `value`, 0 elsewhere (a crisp output level for weighted-average systems).
    Singleton {
        /// The one value of full membership.
        value: f64,
    },
    /// Piecewise-linear through `(x, mu)` points with increasing x; constant beyond the ends.
    Points(Vec<(f64, f64)>),
    /// A Takagi-Sugeno output level: the value itself, whatever the inputs (fuzzylite's
    /// Constant).
    Constant {
        /// The value.
        value: f64,
    },
    /// A Takagi-Sugeno output plane: c_0 x_0 + ... + c_{n-1} x_{n-1} (+ c_n) over the inputs
    /// in input order (fuzzylite's Linear: one coefficient per input, and an optional
    /// constant after them).
    Linear {
        /// The coefficients.
        coefficients: Vec<f64>,
    },
    /// A Takagi-Sugeno output given by a formula over the inputs, the outputs (their current
    /// values) and `x` (the rule's activation), in the arithmetic of [`crate::formula`]
    /// (fuzzylite's Function, sandboxed).
    Function {
        /// The formula, as `sin(inputX) / inputX`.
        formula: String,
    },
    /// A shape scaled to a height: `height` times its membership (fuzzylite's optional last
    /// term parameter, `term: A Triangle 0 1 2 0.5`).
    Scaled {
        /// The peak membership, in [0, 1].
        height: f64,
        /// The shape scaled.
        shape: Box<MembershipFunction>,
    },
}

/// Where a membership function is non-zero: `None` when the support is the whole real line.
pub type Support = Option<(f64, f64)>;

#[inline]
fn sigmoid(x: f64, inflection: f64, slope: f64) -> f64 {
    1.0 / (1.0 + (-slope * (x - inflection)).exp())
}

/// fuzzylite 6's SShape, term by term (its comparisons with its 1e-6 tolerance, its formula
/// on each half), so that Tsukamoto inverses near 0 and 1 see the same degrees.
#[inline]
fn s_shape(x: f64, start: f64, end: f64) -> f64 {
    use crate::operators::{is_le, is_lt};
    if is_le(x, start) {
        0.0
    } else if is_le(x, 0.5 * (start + end)) {
        2.0 * ((x - start) / (end - start)).powi(2)
    } else if is_lt(x, end) {
        1.0 - 2.0 * ((x - end) / (end - start)).powi(2)
    } else {
        1.0
    }
}

/// fuzzylite 6's ZShape, term by term.
#[inline]
fn z_shape(x: f64, start: f64, end: f64) -> f64 {
    use crate::operators::{is_le, is_lt};
    if is_le(x, start) {
        1.0
    } else if is_le(x, 0.5 * (start + end)) {
        1.0 - 2.0 * ((x - start) / (end - start)).powi(2)
    } else if is_lt(x, end) {
        2.0 * ((x - end) / (end - start)).powi(2)
    } else {
        0.0
    }
}

impl MembershipFunction {
    /// The short kind name used in messages (`Triangle`, `Points`, ...).
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Triangle { .. } => "Triangle",
            Self::Trapezoid { .. } => "Trapezoid",
            Self::Rectangle { .. } => "Rectangle",
            Self::Gaussian { .. } => "Gaussian",
            Self::Gaussian2 { .. } => "Gaussian2",
            Self::Bell { .. } => "Bell",
            Self::Sigmoid { .. } => "Sigmoid",
            Self::SigmoidDifference { .. } => "SigmoidDifference",
            Self::SigmoidProduct { .. } => "SigmoidProduct",
            Self::SShape { .. } => "SShape",
            Self::ZShape { .. } => "ZShape",
            Self::PiShape { .. } => "PiShape",
            Self::Ramp { .. } => "Ramp",
            Self::Concave { .. } => "Concave",
            Self::Cosine { .. } => "Cosine",
            Self::Spike { .. } => "Spike",
            Self::Binary { .. } => "Binary",
            Self::Arc { .. } => "Arc",
            Self::SemiEllipse { .. } => "SemiEllipse",
            Self::Singleton { .. } => "Singleton",
            Self::Points(_) => "Points",
            Self::Constant { .. } => "Constant",
            Self::Linear { .. } => "Linear",
            Self::Function { .. } => "Function",
            Self::Scaled { .. } => "Scaled",
        }
    }

    /// Membership of `x`, in [0, 1].
    #[must_use]
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        match *self {
            // Triangle and Trapezoid are continuous, so fuzzylite's tolerance at their
            // vertices changes nothing measurable except a step of up to 1e-6 / width at the
            // peak and shoulders; they keep exact comparisons (gains stay exact).
            Self::Triangle { a, b, c } => {
                if x < a || x > c {
                    0.0
                } else if x < b {
                    (x - a) / (b - a)
                } else if x > b {
                    (c - x) / (c - b)
                } else {
                    1.0
                }
            }
            Self::Trapezoid { a, b, c, d } => {
                if x < a || x > d {
                    0.0
                } else if x < b {
                    (x - a) / (b - a)
                } else if x > c {
                    (d - x) / (d - c)
                } else {
                    1.0
                }
            }
            Self::Rectangle { start, end } => f64::from(u8::from(x >= start && x <= end)),
            Self::Gaussian { mean, sigma } => (-(x - mean).powi(2) / (2.0 * sigma * sigma)).exp(),
            Self::Gaussian2 {
                mean1,
                sigma1,
                mean2,
                sigma2,
            } => {
                let left = if x < mean1 {
                    (-(x - mean1).powi(2) / (2.0 * sigma1 * sigma1)).exp()
                } else {
                    1.0
                };
                let right = if x > mean2 {
                    (-(x - mean2).powi(2) / (2.0 * sigma2 * sigma2)).exp()
                } else {
                    1.0
                };
                left * right
            }
            Self::Bell {
                center,
                width,
                slope,
            } => 1.0 / (1.0 + ((x - center) / width).abs().powf(2.0 * slope)),
            Self::Sigmoid { inflection, slope } => sigmoid(x, inflection, slope),
            Self::SigmoidDifference {
                left,
                rising,
                falling,
                right,
            } => (sigmoid(x, left, rising) - sigmoid(x, right, falling)).abs(),
            Self::SigmoidProduct {
                left,
                rising,
                falling,
                right,
            } => {
                // As fuzzylite writes it: one division of the two denominators.
                let a = 1.0 + (-rising * (x - left)).exp();
                let b = 1.0 + (-falling * (x - right)).exp();
                1.0 / (a * b)
            }
            Self::SShape { start, end } => s_shape(x, start, end),
            Self::ZShape { start, end } => z_shape(x, start, end),
            Self::PiShape { a, b, c, d } => s_shape(x, a, b) * z_shape(x, c, d),
            // fuzzylite 6's Ramp, its edges compared within its tolerance.
            Self::Ramp { start, end } => {
                use crate::operators::{is_eq, is_ge, is_le, is_lt};
                if is_eq(start, end) {
                    0.0
                } else if is_lt(start, end) {
                    if is_le(x, start) {
                        0.0
                    } else if is_ge(x, end) {
                        1.0
                    } else {
                        (x - start) / (end - start)
                    }
                } else if is_ge(x, start) {
                    0.0
                } else if is_le(x, end) {
                    1.0
                } else {
                    (start - x) / (start - end)
                }
            }
            // fuzzylite 6's Concave, its comparisons within its tolerance.
            Self::Concave {
                inflection: i,
                end: e,
            } => {
                use crate::operators::{is_gt, is_le, is_lt};
                if is_le(i, e) {
                    if is_lt(x, e) {
                        return (e - i) / (2.0 * e - i - x);
                    }
                } else if is_gt(x, e) {
                    return (i - e) / (i - 2.0 * e + x);
                }
                1.0
            }
            Self::Cosine { center, width } => {
                if x < center - 0.5 * width || x > center + 0.5 * width {
                    0.0
                } else {
                    0.5 * (1.0 + (2.0 / width * std::f64::consts::PI * (x - center)).cos())
                }
            }
            Self::Spike { center, width } => (-(10.0 / width * (x - center)).abs()).exp(),
            Self::Binary { start, direction } => f64::from(u8::from(
                (direction > start && x >= start) || (direction < start && x <= start),
            )),
            Self::Arc { start: s, end: e } => {
                let r = e - s;
                let inside = if s < e {
                    s <= x && x <= e
                } else {
                    e <= x && x <= s
                };
                if inside {
                    (r * r - (x - e) * (x - e)).max(0.0).sqrt() / r.abs()
                } else {
                    f64::from(u8::from((s > e && x < e) || (s < e && x > e)))
                }
            }
            Self::SemiEllipse { start, end } => {
                let (s, e) = (start.min(end), start.max(end));
                if x < s || x > e {
                    0.0
                } else {
                    let r = 0.5 * (e - s);
                    let c = s + r;
                    (r * r - (x - c) * (x - c)).max(0.0).sqrt() / r
                }
            }
            Self::Singleton { value } => f64::from(u8::from(x == value)),
            Self::Points(ref points) => points_eval(points, x),
            Self::Constant { value } => value,
            // A plane or formula needs the inputs: the engine evaluates them.
            Self::Linear { .. } | Self::Function { .. } => f64::NAN,
            Self::Scaled { height, ref shape } => height * shape.eval(x),
        }
    }

    /// The interval outside which the membership is exactly 0, where there is one.
    #[must_use]
    pub fn support(&self) -> Support {
        match *self {
            Self::Triangle { a, c, .. } => Some((a, c)),
            Self::Trapezoid { a, d, .. } => Some((a, d)),
            Self::Rectangle { start, end } => Some((start, end)),
            Self::SShape { start, .. } => Some((start, f64::INFINITY)),
            Self::ZShape { end, .. } => Some((f64::NEG_INFINITY, end)),
            Self::PiShape { a, d, .. } => Some((a, d)),
            Self::Ramp { start, end } => Some(if start < end {
                (start, f64::INFINITY)
            } else {
                (f64::NEG_INFINITY, start)
            }),
            Self::Cosine { center, width } => Some((center - 0.5 * width, center + 0.5 * width)),
            Self::Binary { start, direction } => Some(if direction > start {
                (start, f64::INFINITY)
            } else {
                (f64::NEG_INFINITY, start)
            }),
            Self::Arc { start, end } => Some(if start < end {
                (start, f64::INFINITY)
            } else {
                (f64::NEG_INFINITY, start)
            }),
            Self::SemiEllipse { start, end } => Some((start.min(end), start.max(end))),
            Self::Singleton { value } => Some((value, value)),
            Self::Points(ref points) => points_support(points),
            Self::Scaled { ref shape, .. } => shape.support(),
            Self::Gaussian { .. }
            | Self::Gaussian2 { .. }
            | Self::Bell { .. }
            | Self::Sigmoid { .. }
            | Self::SigmoidDifference { .. }
            | Self::SigmoidProduct { .. }
            | Self::Concave { .. }
            | Self::Spike { .. }
            | Self::Constant { .. }
            | Self::Linear { .. }
            | Self::Function { .. } => None,
        }
    }

    /// Membership of `x` as fuzzylite 6 computes it: as [`Self::eval`], except that a
    /// Rectangle's edges are compared within fuzzylite's tolerance (an input 1 ulp past an
    /// edge counts). Used to fuzzify inputs and to sample sets under
    /// [`crate::Semantics::Fuzzylite`]; exact integration keeps the exact step.
    #[must_use]
    #[inline]
    pub fn eval_fuzzylite(&self, x: f64) -> f64 {
        use crate::operators::{is_ge, is_le};
        match *self {
            Self::Rectangle { start, end } => f64::from(u8::from(is_ge(x, start) && is_le(x, end))),
            Self::Scaled { height, ref shape } => height * shape.eval_fuzzylite(x),
            _ => self.eval(x),
        }
    }

    /// True for the Takagi-Sugeno terms (Constant, Linear), whose value is not a membership.
    #[must_use]
    pub fn is_sugeno(&self) -> bool {
        matches!(
            self,
            Self::Constant { .. } | Self::Linear { .. } | Self::Function { .. }
        )
    }

    /// True for the shapes fuzzylite inverts in Tsukamoto inference (Ramp, Sigmoid, SShape,
    /// ZShape, Concave).
    #[must_use]
    pub fn is_monotonic(&self) -> bool {
        if let Self::Scaled { shape, .. } = self {
            return shape.is_monotonic();
        }
        matches!(
            self,
            Self::Ramp { .. }
                | Self::Sigmoid { .. }
                | Self::SShape { .. }
                | Self::ZShape { .. }
                | Self::Concave { .. }
        )
    }

    /// The value of a Takagi-Sugeno term at the (clamped) inputs; the membership at `x` for
    /// the other shapes.
    #[must_use]
    #[inline]
    pub fn value_at(&self, x: f64, inputs: &[f64]) -> f64 {
        match self {
            Self::Linear { coefficients } => linear(coefficients, inputs),
            other => other.eval(x),
        }
    }

    /// fuzzylite 6's Tsukamoto value of a monotonic term at activation `w`: the z with
    /// mu(z) = w, as its `WeightedDefuzzifier::tsukamoto` computes it (its Concave formula
    /// included); the membership at `w` for the other shapes.
    #[must_use]
    pub fn tsukamoto(&self, w: f64, min: f64, max: f64) -> f64 {
        self.tsukamoto_scaled(w, min, max, 1.0)
    }

    /// [`Self::tsukamoto`] of the shape scaled to `height`: fuzzylite's formulas read the
    /// term's own (scaled) membership where they read one (SShape, ZShape, Concave).
    fn tsukamoto_scaled(&self, w: f64, min: f64, max: f64, height: f64) -> f64 {
        use crate::operators::{is_eq, is_ge};
        let mu = |x: f64| height * self.eval(x);
        match *self {
            // Op::scale(w, 0, 1, start, end), term by term as fuzzylite writes it.
            Self::Ramp { start, end } => (end - start) / (1.0 - 0.0) * (w - 0.0) + start,
            Self::Sigmoid { inflection, slope } => {
                if is_eq(w, 1.0) {
                    if is_ge(slope, 0.0) {
                        max
                    } else {
                        min
                    }
                } else if is_eq(w, 0.0) {
                    if is_ge(slope, 0.0) {
                        min
                    } else {
                        max
                    }
                } else {
                    inflection + ((1.0 / w - 1.0).ln() / -slope)
                }
            }
            Self::SShape { start, end } => {
                let d = end - start;
                let a = start + (w * d * d / 2.0).sqrt();
                let b = end + (d * d * (w - 1.0) / -2.0).sqrt();
                if (w - mu(a)).abs() < (w - mu(b)).abs() {
                    a
                } else {
                    b
                }
            }
            Self::ZShape { start, end } => {
                let d = end - start;
                let a = start + (d * d * (w - 1.0) / -2.0).sqrt();
                let b = end + (w * d * d / 2.0).sqrt();
                if (w - mu(a)).abs() < (w - mu(b)).abs() {
                    a
                } else {
                    b
                }
            }
            Self::Concave { inflection, end } => {
                (inflection - end) / mu(w) + 2.0 * end - inflection
            }
            Self::Scaled {
                height: h,
                ref shape,
            } => shape.tsukamoto_scaled(w, min, max, height * h),
            _ => mu(w),
        }
    }

    /// The representative value of the term for weighted-average defuzzification (the paper's
    /// u_i in eq 3-5): the middle of its region of maximal membership within `[min, max]`.
    #[must_use]
    pub fn peak(&self, min: f64, max: f64) -> f64 {
        match *self {
            Self::Triangle { b, .. } => b,
            Self::Trapezoid { b, c, .. } => 0.5 * (b + c),
            Self::Rectangle { start, end } => 0.5 * (start + end),
            Self::Gaussian { mean, .. } => mean,
            Self::Gaussian2 { mean1, mean2, .. } if mean1 <= mean2 => 0.5 * (mean1 + mean2),
            Self::Bell { center, .. } => center,
            Self::PiShape { b, c, .. } => 0.5 * (b + c),
            Self::Cosine { center, .. } | Self::Spike { center, .. } => center,
            Self::SemiEllipse { start, end } => 0.5 * (start + end),
            Self::Singleton { value } | Self::Constant { value } => value,
            Self::Linear { .. } | Self::Function { .. } => 0.5 * (min + max),
            Self::Scaled { ref shape, .. } => shape.peak(min, max),
            _ => self.sampled_peak(min, max),
        }
    }

    /// Mean of the positions of maximal membership on a fine grid of `[min, max]`.
    fn sampled_peak(&self, min: f64, max: f64) -> f64 {
        let step = (max - min) / (PEAK_SAMPLES - 1) as f64;
        let mut best = f64::NEG_INFINITY;
        let (mut sum, mut count) = (0.0, 0usize);
        for i in 0..PEAK_SAMPLES {
            let x = min + step * i as f64;
            let mu = self.eval(x);
            if mu > best + 1e-12 {
                best = mu;
                sum = x;
                count = 1;
            } else if (mu - best).abs() <= 1e-12 {
                sum += x;
                count += 1;
            }
        }
        if count == 0 {
            0.5 * (min + max)
        } else {
            sum / count as f64
        }
    }

    /// True when the shape is piecewise linear (triangle, trapezoid, rectangle, points,
    /// singleton): such systems allow exact analysis on their breakpoints.
    #[must_use]
    pub fn is_piecewise_linear(&self) -> bool {
        if let Self::Scaled { shape, .. } = self {
            return shape.is_piecewise_linear();
        }
        matches!(
            self,
            Self::Triangle { .. }
                | Self::Trapezoid { .. }
                | Self::Rectangle { .. }
                | Self::Singleton { .. }
                | Self::Points(_)
                | Self::Ramp { .. }
                | Self::Binary { .. }
        )
    }

    /// The x values where a piecewise-linear shape changes slope or jumps (`None` for curved
    /// shapes).
    #[must_use]
    pub fn breakpoints(&self) -> Option<Vec<f64>> {
        match *self {
            Self::Triangle { a, b, c } => Some(vec![a, b, c]),
            Self::Trapezoid { a, b, c, d } => Some(vec![a, b, c, d]),
            Self::Rectangle { start, end } => Some(vec![start, end]),
            Self::Singleton { value } => Some(vec![value]),
            Self::Points(ref points) => Some(points.iter().map(|p| p.0).collect()),
            Self::Ramp { start, end } => Some(vec![start, end]),
            Self::Binary { start, .. } => Some(vec![start]),
            Self::Scaled { ref shape, .. } => shape.breakpoints(),
            _ => None,
        }
    }

    /// The parameters, for the finiteness check.
    fn parameters(&self) -> Vec<f64> {
        match *self {
            Self::Triangle { a, b, c } => vec![a, b, c],
            Self::Trapezoid { a, b, c, d } | Self::PiShape { a, b, c, d } => vec![a, b, c, d],
            Self::Rectangle { start, end }
            | Self::SShape { start, end }
            | Self::ZShape { start, end } => vec![start, end],
            Self::Gaussian { mean, sigma } => vec![mean, sigma],
            Self::Gaussian2 {
                mean1,
                sigma1,
                mean2,
                sigma2,
            } => vec![mean1, sigma1, mean2, sigma2],
            Self::Bell {
                center,
                width,
                slope,
            } => vec![center, width, slope],
            Self::Sigmoid { inflection, slope } => vec![inflection, slope],
            Self::SigmoidDifference {
                left,
                rising,
                falling,
                right,
            }
            | Self::SigmoidProduct {
                left,
                rising,
                falling,
                right,
            } => vec![left, rising, falling, right],
            Self::Ramp { start, end }
            | Self::Arc { start, end }
            | Self::SemiEllipse { start, end } => vec![start, end],
            Self::Concave { inflection, end } => vec![inflection, end],
            Self::Cosine { center, width } | Self::Spike { center, width } => vec![center, width],
            // An infinite direction is the usual way to write a Binary edge.
            Self::Binary { start, .. } => vec![start],
            Self::Singleton { value } => vec![value],
            Self::Points(ref points) => points.iter().flat_map(|&(x, y)| [x, y]).collect(),
            Self::Constant { value } => vec![value],
            Self::Linear { ref coefficients } => coefficients.clone(),
            Self::Function { .. } => Vec::new(),
            Self::Scaled { height, ref shape } => {
                let mut p = shape.parameters();
                p.push(height);
                p
            }
        }
    }

    /// Checks that every parameter the shape computes with is a finite number (a Binary's
    /// direction may be infinite: it only says which side).
    ///
    /// # Errors
    /// A sentence naming the shape and the value.
    pub fn check_finite(&self) -> Result<(), String> {
        match self.parameters().into_iter().find(|p| !p.is_finite()) {
            Some(bad) => Err(format!(
                "{} has a parameter that is not a finite number ({bad})",
                self.kind()
            )),
            None => Ok(()),
        }
    }

    /// Checks the parameters: finite, ordered where the shape needs it, widths positive.
    ///
    /// # Errors
    /// A sentence naming the broken condition and the values involved.
    pub fn validate(&self) -> Result<(), String> {
        self.check_finite()?;
        // Points may coincide (a Triangle from 2 to 2 to 2 is 1 at 2 alone, as fuzzylite
        // reads it); they may not cross.
        let ordered = |names: &str, values: &[f64]| -> Result<(), String> {
            if values.windows(2).all(|w| w[0] <= w[1]) {
                Ok(())
            } else {
                Err(format!(
                    "{} parameters must be ordered {names}, got {values:?}",
                    self.kind()
                ))
            }
        };
        let positive = |name: &str, value: f64| -> Result<(), String> {
            if value > 0.0 {
                Ok(())
            } else {
                Err(format!("{} {name} must be > 0, got {value}", self.kind()))
            }
        };
        match *self {
            Self::Triangle { a, b, c } => ordered("a <= b <= c", &[a, b, c]),
            Self::Trapezoid { a, b, c, d } => ordered("a <= b <= c <= d", &[a, b, c, d]),
            // fuzzylite's formulas on any order: a Rectangle whose start lies past its end is
            // empty, an SShape, ZShape or PiShape of coinciding points a step.
            Self::Rectangle { .. }
            | Self::SShape { .. }
            | Self::ZShape { .. }
            | Self::PiShape { .. } => Ok(()),
            Self::Gaussian { sigma, .. } => positive("sigma", sigma),
            Self::Gaussian2 { sigma1, sigma2, .. } => {
                positive("sigma1", sigma1)?;
                positive("sigma2", sigma2)
            }
            Self::Bell { width, .. } => positive("width", width),
            Self::Cosine { width, .. } | Self::Spike { width, .. } => positive("width", width),
            // A Ramp from 2 to 2 is 0 everywhere (fuzzylite).
            Self::Ramp { .. } => Ok(()),
            Self::Arc { start, end } | Self::SemiEllipse { start, end } => {
                if start == end {
                    Err(format!(
                        "{} start and end must differ, both are {start}",
                        self.kind()
                    ))
                } else {
                    Ok(())
                }
            }
            // inflection == end: 0 before the end, 1 from it (fuzzylite).
            Self::Concave { .. } => Ok(()),
            Self::Binary { start, direction } => {
                if direction.is_nan() || direction == start {
                    Err(format!(
                        "Binary direction must lie above or below start {start}, got {direction}"
                    ))
                } else {
                    Ok(())
                }
            }
            Self::Sigmoid { .. }
            | Self::SigmoidDifference { .. }
            | Self::SigmoidProduct { .. }
            | Self::Singleton { .. }
            | Self::Constant { .. } => Ok(()),
            Self::Scaled { height, ref shape } => {
                if !(0.0..=1.0).contains(&height) {
                    return Err(format!("a term's height must lie in [0, 1], got {height}"));
                }
                if shape.is_sugeno() || matches!(**shape, Self::Scaled { .. }) {
                    return Err(format!("a {} term has no height", shape.kind()));
                }
                shape.validate()
            }
            Self::Function { ref formula } => {
                if formula.trim().is_empty() {
                    Err("Function needs a formula".into())
                } else {
                    Ok(())
                }
            }
            Self::Linear { ref coefficients } => {
                if coefficients.is_empty() {
                    Err("Linear needs at least one coefficient".into())
                } else {
                    Ok(())
                }
            }
            Self::Points(ref points) => {
                if points.is_empty() {
                    return Err("Points needs at least one (x, mu) point".into());
                }
                if let Some(w) = points.windows(2).find(|w| w[0].0 >= w[1].0) {
                    return Err(format!(
                        "Points x values must be strictly increasing, got {} then {}",
                        w[0].0, w[1].0
                    ));
                }
                if let Some(p) = points.iter().find(|p| !(0.0..=1.0).contains(&p.1)) {
                    return Err(format!(
                        "Points membership values must lie in [0, 1], got {} at x = {}",
                        p.1, p.0
                    ));
                }
                Ok(())
            }
        }
    }
}

/// fuzzylite's Linear: one coefficient per input, a last extra coefficient as the constant.
#[inline]
fn linear(coefficients: &[f64], inputs: &[f64]) -> f64 {
    let mut result = 0.0;
    for (c, x) in coefficients.iter().zip(inputs) {
        result += c * x;
    }
    if coefficients.len() > inputs.len() {
        if let Some(last) = coefficients.last() {
            result += last;
        }
    }
    result
}

fn points_eval(points: &[(f64, f64)], x: f64) -> f64 {
    let Some(&(x0, y0)) = points.first() else {
        return 0.0;
    };
    if x <= x0 {
        return y0;
    }
    // Validated points are few and sorted: a binary search keeps long tables cheap.
    let i = points.partition_point(|p| p.0 < x);
    if i == 0 {
        // Only a NaN x gets here (it is neither <= x0 nor > any point): no membership.
        return 0.0;
    }
    if i >= points.len() {
        return points[points.len() - 1].1;
    }
    let (xa, ya) = points[i - 1];
    let (xb, yb) = points[i];
    // fuzzylite's Op::scale, term by term, so that degrees agree to the last bit.
    (yb - ya) / (xb - xa) * (x - xa) + ya
}

fn points_support(points: &[(f64, f64)]) -> Support {
    let first = points.first()?;
    let last = points.last()?;
    let lo = if first.1 > 0.0 {
        f64::NEG_INFINITY
    } else {
        // The support starts at the last zero point before the first non-zero one.
        let k = points.iter().position(|p| p.1 > 0.0)?;
        points[k - 1].0
    };
    let hi = if last.1 > 0.0 {
        f64::INFINITY
    } else {
        let k = points.iter().rposition(|p| p.1 > 0.0)?;
        points[k + 1].0
    };
    Some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::MembershipFunction as Mf;

    const EPS: f64 = 1e-12;

    #[test]
    fn triangle_and_trapezoid_shapes() {
        let t = Mf::Triangle {
            a: 0.0,
            b: 1.0,
            c: 3.0,
        };
        assert!((t.eval(0.5) - 0.5).abs() < EPS);
        assert!((t.eval(1.0) - 1.0).abs() < EPS);
        assert!((t.eval(2.0) - 0.5).abs() < EPS);
        assert_eq!(t.eval(-0.1), 0.0);
        assert_eq!(t.eval(3.1), 0.0);
        let shoulder = Mf::Trapezoid {
            a: -2.0,
            b: -2.0,
            c: -1.0,
            d: 0.0,
        };
        assert_eq!(shoulder.eval(-2.0), 1.0);
        assert!((shoulder.eval(-0.5) - 0.5).abs() < EPS);
        assert_eq!(shoulder.peak(-2.0, 2.0), -1.5);
    }

    #[test]
    fn smooth_shapes_match_toolbox_definitions() {
        let g = Mf::Gaussian {
            mean: 1.0,
            sigma: 2.0,
        };
        assert!((g.eval(3.0) - (-0.5f64).exp()).abs() < EPS);
        let bell = Mf::Bell {
            center: 0.0,
            width: 2.0,
            slope: 3.0,
        };
        assert!((bell.eval(2.0) - 0.5).abs() < EPS);
        let s = Mf::SShape {
            start: 0.0,
            end: 2.0,
        };
        assert!((s.eval(1.0) - 0.5).abs() < EPS);
        assert!((s.eval(0.5) - 0.125).abs() < EPS);
        let z = Mf::ZShape {
            start: 0.0,
            end: 2.0,
        };
        assert!((z.eval(0.5) - 0.875).abs() < EPS);
        let sig = Mf::Sigmoid {
            inflection: 1.0,
            slope: 4.0,
        };
        assert!((sig.eval(1.0) - 0.5).abs() < EPS);
        let pi = Mf::PiShape {
            a: 0.0,
            b: 1.0,
            c: 2.0,
            d: 3.0,
        };
        assert_eq!(pi.eval(1.5), 1.0);
        assert!((pi.eval(2.5) - 0.5).abs() < EPS);
        let g2 = Mf::Gaussian2 {
            mean1: 0.0,
            sigma1: 1.0,
            mean2: 2.0,
            sigma2: 1.0,
        };
        assert_eq!(g2.eval(1.0), 1.0);
        assert!((g2.eval(3.0) - (-0.5f64).exp()).abs() < EPS);
    }

    #[test]
    fn points_interpolate_and_hold_the_ends() {
        let p = Mf::Points(vec![(0.0, 0.0), (1.0, 1.0), (2.0, 0.0)]);
        assert!((p.eval(0.25) - 0.25).abs() < EPS);
        assert!((p.eval(1.5) - 0.5).abs() < EPS);
        assert_eq!(p.eval(-5.0), 0.0);
        assert_eq!(p.eval(5.0), 0.0);
        assert_eq!(p.support(), Some((0.0, 2.0)));
        assert_eq!(p.peak(0.0, 2.0), 1.0);
    }

    #[test]
    fn validation_names_the_broken_condition() {
        let bad = Mf::Triangle {
            a: 1.0,
            b: 0.0,
            c: 2.0,
        };
        let msg = bad.validate().expect_err("unordered triangle");
        assert!(msg.contains("ordered a <= b <= c"), "{msg}");
        let bad = Mf::Gaussian {
            mean: 0.0,
            sigma: 0.0,
        };
        assert!(bad.validate().expect_err("zero sigma").contains("sigma"));
        let bad = Mf::Points(vec![(0.0, 0.0), (0.0, 1.0)]);
        assert!(bad
            .validate()
            .expect_err("repeated x")
            .contains("strictly increasing"));
        let bad = Mf::Rectangle {
            start: f64::NAN,
            end: 1.0,
        };
        assert!(bad.validate().expect_err("nan").contains("finite"));
    }

    #[test]
    fn sampled_peak_of_a_sigmoid_is_the_saturated_end() {
        let sig = Mf::Sigmoid {
            inflection: 0.0,
            slope: 50.0,
        };
        assert!(sig.peak(-1.0, 1.0) > 0.5);
    }
}
