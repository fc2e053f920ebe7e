//! Fuzzy operators: t-norms for AND, s-norms for OR, implication and aggregation.
//!
//! Definitions as in Klement, Mesiar and Pap, *Triangular Norms* (2000), and as fuzzylite 6
//! computes them, so imported systems keep their meaning: the norms whose definition has a
//! case split (drastic, nilpotent, Hamacher) compare with fuzzylite's tolerance [`MACHEPS`],
//! as its `Op::isEq`, `Op::isGt` and `Op::isLt` do.

use serde::{Deserialize, Serialize};

/// fuzzylite's `macheps`: two degrees closer than this are equal in its comparisons.
pub const MACHEPS: f64 = 1e-6;

/// fuzzylite's `Op::isEq`: equal, or closer than [`MACHEPS`].
#[must_use]
#[inline]
pub fn is_eq(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() < MACHEPS || (a.is_nan() && b.is_nan())
}

/// fuzzylite's `Op::isGt`: greater and not [`is_eq`].
#[must_use]
#[inline]
pub fn is_gt(a: f64, b: f64) -> bool {
    !is_eq(a, b) && a > b
}

/// fuzzylite's `Op::isLt`: smaller and not [`is_eq`].
#[must_use]
#[inline]
pub fn is_lt(a: f64, b: f64) -> bool {
    !is_eq(a, b) && a < b
}

/// fuzzylite's `Op::isGE`: [`is_eq`] or greater.
#[must_use]
#[inline]
pub fn is_ge(a: f64, b: f64) -> bool {
    is_eq(a, b) || a > b
}

/// fuzzylite's `Op::isLE`: [`is_eq`] or smaller.
#[must_use]
#[inline]
pub fn is_le(a: f64, b: f64) -> bool {
    is_eq(a, b) || a < b
}

/// A t-norm: how the degrees of clauses joined by AND combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum TNorm {
    /// min(a, b): Zadeh's AND, the paper's choice.
    #[default]
    Minimum,
    /// a b.
    AlgebraicProduct,
    /// max(0, a + b - 1) (Lukasiewicz).
    BoundedDifference,
    /// min(a, b) where max(a, b) = 1, else 0.
    DrasticProduct,
    /// a b / (2 - (a + b - a b)).
    EinsteinProduct,
    /// a b / (a + b - a b), 0 when both are 0.
    HamacherProduct,
    /// min(a, b) where a + b > 1, else 0.
    NilpotentMinimum,
}

impl TNorm {
    /// Every t-norm, in fuzzylite's alphabetical order.
    pub const ALL: [TNorm; 7] = [
        TNorm::AlgebraicProduct,
        TNorm::BoundedDifference,
        TNorm::DrasticProduct,
        TNorm::EinsteinProduct,
        TNorm::HamacherProduct,
        TNorm::Minimum,
        TNorm::NilpotentMinimum,
    ];

    /// Combines two degrees.
    #[must_use]
    #[inline]
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Self::Minimum => a.min(b),
            Self::AlgebraicProduct => a * b,
            Self::BoundedDifference => (a + b - 1.0).max(0.0),
            Self::DrasticProduct => {
                if is_eq(a.max(b), 1.0) {
                    a.min(b)
                } else {
                    0.0
                }
            }
            Self::EinsteinProduct => a * b / (2.0 - (a + b - a * b)),
            Self::HamacherProduct => {
                if is_eq(a + b, 0.0) {
                    0.0
                } else {
                    a * b / (a + b - a * b)
                }
            }
            Self::NilpotentMinimum => {
                if is_gt(a + b, 1.0) {
                    a.min(b)
                } else {
                    0.0
                }
            }
        }
    }
}

/// An s-norm: how the degrees of clauses joined by OR combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum SNorm {
    /// max(a, b): Zadeh's OR.
    #[default]
    Maximum,
    /// a + b - a b (fuzzylite's AlgebraicSum).
    ProbabilisticSum,
    /// min(1, a + b).
    BoundedSum,
    /// max(a, b) where min(a, b) = 0, else 1.
    DrasticSum,
    /// (a + b) / (1 + a b).
    EinsteinSum,
    /// (a + b - 2 a b) / (1 - a b), 1 when both are 1.
    HamacherSum,
    /// max(a, b) where a + b < 1, else 1.
    NilpotentMaximum,
    /// (a + b) / max(1, a + b) (fuzzylite's NormalizedSum).
    NormalizedSum,
    /// a + b, unbounded (fuzzylite's UnboundedSum).
    UnboundedSum,
}

impl SNorm {
    /// Every s-norm, in fuzzylite's alphabetical order.
    pub const ALL: [SNorm; 9] = [
        SNorm::ProbabilisticSum,
        SNorm::BoundedSum,
        SNorm::DrasticSum,
        SNorm::EinsteinSum,
        SNorm::HamacherSum,
        SNorm::Maximum,
        SNorm::NilpotentMaximum,
        SNorm::NormalizedSum,
        SNorm::UnboundedSum,
    ];

    /// Combines two degrees.
    #[must_use]
    #[inline]
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Self::Maximum => a.max(b),
            Self::ProbabilisticSum => a + b - a * b,
            Self::BoundedSum => (a + b).min(1.0),
            Self::DrasticSum => {
                if is_eq(a.min(b), 0.0) {
                    a.max(b)
                } else {
                    1.0
                }
            }
            Self::EinsteinSum => (a + b) / (1.0 + a * b),
            Self::HamacherSum => {
                if is_eq(a * b, 1.0) {
                    1.0
                } else {
                    (a + b - 2.0 * a * b) / (1.0 - a * b)
                }
            }
            Self::NilpotentMaximum => {
                if is_lt(a + b, 1.0) {
                    a.max(b)
                } else {
                    1.0
                }
            }
            Self::NormalizedSum => (a + b) / (a + b).max(1.0),
            Self::UnboundedSum => a + b,
        }
    }
}

/// Implication: how a rule's activation shapes its consequent term (any t-norm, as in
/// fuzzylite: `implication(mu, activation)`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Implication {
    /// Clip the term at the activation (Mamdani).
    #[default]
    Minimum,
    /// Scale the term by the activation (Larsen; fuzzylite's AlgebraicProduct).
    Product,
    /// max(0, mu + a - 1).
    BoundedDifference,
    /// The drastic product of mu and the activation.
    DrasticProduct,
    /// The Einstein product of mu and the activation.
    EinsteinProduct,
    /// The Hamacher product of mu and the activation.
    HamacherProduct,
    /// The nilpotent minimum of mu and the activation.
    NilpotentMinimum,
}

impl Implication {
    /// Every implication.
    pub const ALL: [Implication; 7] = [
        Implication::Minimum,
        Implication::Product,
        Implication::BoundedDifference,
        Implication::DrasticProduct,
        Implication::EinsteinProduct,
        Implication::HamacherProduct,
        Implication::NilpotentMinimum,
    ];

    /// The t-norm this implication applies.
    #[must_use]
    pub fn t_norm(self) -> TNorm {
        match self {
            Self::Minimum => TNorm::Minimum,
            Self::Product => TNorm::AlgebraicProduct,
            Self::BoundedDifference => TNorm::BoundedDifference,
            Self::DrasticProduct => TNorm::DrasticProduct,
            Self::EinsteinProduct => TNorm::EinsteinProduct,
            Self::HamacherProduct => TNorm::HamacherProduct,
            Self::NilpotentMinimum => TNorm::NilpotentMinimum,
        }
    }

    /// The implied membership of a consequent term of membership `mu` under activation `a`.
    #[must_use]
    #[inline]
    pub fn apply(self, activation: f64, mu: f64) -> f64 {
        match self {
            Self::Minimum => activation.min(mu),
            Self::Product => activation * mu,
            // fuzzylite computes implication(mu, activation): the order matters only for the
            // rounding of the non-symmetric formulas, kept as it writes them.
            other => other.t_norm().apply(mu, activation),
        }
    }
}

/// Aggregation: how the implied sets of all rules for one output combine into one set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Aggregation {
    /// max: the classic Mamdani union.
    #[default]
    Maximum,
    /// Unbounded sum (additive model: overlapping conclusions reinforce; fuzzylite's
    /// UnboundedSum).
    Sum,
    /// min(1, sum).
    BoundedSum,
    /// a + b - a b.
    ProbabilisticSum,
    /// (a + b) / (1 + a b).
    EinsteinSum,
    /// (a + b - 2 a b) / (1 - a b).
    HamacherSum,
    /// max(a, b) where min(a, b) = 0, else 1.
    DrasticSum,
    /// max(a, b) where a + b < 1, else 1.
    NilpotentMaximum,
    /// (a + b) / max(1, a + b).
    NormalizedSum,
    /// No aggregation (fuzzylite's `aggregation: none`): each fired rule's conclusion counts
    /// on its own, as Takagi-Sugeno and Tsukamoto outputs need; a term's degree read by a
    /// chained rule is the plain sum. Integral defuzzifiers cannot read such an output.
    None,
}

impl Aggregation {
    /// Every aggregation.
    pub const ALL: [Aggregation; 10] = [
        Aggregation::Maximum,
        Aggregation::Sum,
        Aggregation::BoundedSum,
        Aggregation::ProbabilisticSum,
        Aggregation::EinsteinSum,
        Aggregation::HamacherSum,
        Aggregation::DrasticSum,
        Aggregation::NilpotentMaximum,
        Aggregation::NormalizedSum,
        Aggregation::None,
    ];

    /// The s-norm this aggregation folds with (`None` for [`Aggregation::None`]).
    #[must_use]
    pub fn s_norm(self) -> Option<SNorm> {
        Some(match self {
            Self::Maximum => SNorm::Maximum,
            Self::Sum => SNorm::UnboundedSum,
            Self::BoundedSum => SNorm::BoundedSum,
            Self::ProbabilisticSum => SNorm::ProbabilisticSum,
            Self::EinsteinSum => SNorm::EinsteinSum,
            Self::HamacherSum => SNorm::HamacherSum,
            Self::DrasticSum => SNorm::DrasticSum,
            Self::NilpotentMaximum => SNorm::NilpotentMaximum,
            Self::NormalizedSum => SNorm::NormalizedSum,
            Self::None => return None,
        })
    }

    /// Adds one implied degree `b` to the aggregate `a` ([`Aggregation::None`] adds).
    #[must_use]
    #[inline]
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Self::Maximum => a.max(b),
            Self::Sum | Self::None => a + b,
            Self::BoundedSum => (a + b).min(1.0),
            Self::ProbabilisticSum => a + b - a * b,
            other => other.s_norm().map_or(a + b, |s| s.apply(a, b)),
        }
    }
}

/// How a rule block chooses which of its rules fire (fuzzylite 6's activation methods). Every
/// method first computes each rule's activation (weight times antecedent degree); a chosen
/// rule then fires only when its activation exceeds the trigger threshold.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Activation {
    /// Every rule, in order (each rule sees the conclusions of the rules before it).
    #[default]
    General,
    /// The first `rules` rules, in order, whose activation is at least `threshold`.
    First {
        /// How many rules at most.
        rules: usize,
        /// Least activation.
        threshold: f64,
    },
    /// The last `rules` rules, in reverse order, whose activation is at least `threshold`.
    Last {
        /// How many rules at most.
        rules: usize,
        /// Least activation.
        threshold: f64,
    },
    /// The `rules` rules of highest activation.
    Highest {
        /// How many rules at most.
        rules: usize,
    },
    /// The `rules` rules of lowest positive activation.
    Lowest {
        /// How many rules at most.
        rules: usize,
    },
    /// Every rule, with its activation divided by the sum of the block's activations.
    Proportional,
    /// The rules whose activation compares with `value` as `comparison` says.
    Threshold {
        /// The comparison.
        comparison: Comparison,
        /// The value compared with.
        value: f64,
    },
}

/// A comparison of an activation with a threshold, with fuzzylite's tolerance [`MACHEPS`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Comparison {
    /// `<`.
    LessThan,
    /// `<=`.
    LessThanOrEqualTo,
    /// `==`.
    EqualTo,
    /// `!=`.
    NotEqualTo,
    /// `>=`.
    GreaterThanOrEqualTo,
    /// `>`.
    GreaterThan,
}

impl Comparison {
    /// Every comparison.
    pub const ALL: [Comparison; 6] = [
        Comparison::LessThan,
        Comparison::LessThanOrEqualTo,
        Comparison::EqualTo,
        Comparison::NotEqualTo,
        Comparison::GreaterThanOrEqualTo,
        Comparison::GreaterThan,
    ];

    /// True when `a` compares with `b` so.
    #[must_use]
    pub fn holds(self, a: f64, b: f64) -> bool {
        match self {
            Self::LessThan => is_lt(a, b),
            Self::LessThanOrEqualTo => is_le(a, b),
            Self::EqualTo => is_eq(a, b),
            Self::NotEqualTo => !is_eq(a, b),
            Self::GreaterThanOrEqualTo => is_ge(a, b),
            Self::GreaterThan => is_gt(a, b),
        }
    }

    /// The operator as FLL writes it (`>=`).
    #[must_use]
    pub fn symbol(self) -> &'static str {
        match self {
            Self::LessThan => "<",
            Self::LessThanOrEqualTo => "<=",
            Self::EqualTo => "==",
            Self::NotEqualTo => "!=",
            Self::GreaterThanOrEqualTo => ">=",
            Self::GreaterThan => ">",
        }
    }
}

/// The operators of one system, as the `operators` block of a ruleset.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Operators {
    /// t-norm for AND (and for the cells of a rule table).
    pub and: TNorm,
    /// s-norm for OR.
    pub or: SNorm,
    /// Implication of each rule's consequent.
    pub implication: Implication,
    /// Aggregation of the implied sets (an output's own `aggregation` overrides it).
    pub aggregation: Aggregation,
    /// A rule whose activation is below this counts as not fired (0: any positive activation
    /// fires). fuzzylite uses its machine epsilon, 1e-6 (a rule fires when its activation is
    /// not within 1e-6 of 0); its importers set that.
    pub activation_threshold: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    const T_NORMS: [TNorm; 7] = [
        TNorm::NilpotentMinimum,
        TNorm::Minimum,
        TNorm::AlgebraicProduct,
        TNorm::BoundedDifference,
        TNorm::DrasticProduct,
        TNorm::EinsteinProduct,
        TNorm::HamacherProduct,
    ];
    const S_NORMS: [SNorm; 8] = [
        SNorm::HamacherSum,
        SNorm::NilpotentMaximum,
        SNorm::Maximum,
        SNorm::ProbabilisticSum,
        SNorm::BoundedSum,
        SNorm::DrasticSum,
        SNorm::EinsteinSum,
        SNorm::NormalizedSum,
    ];

    #[test]
    fn t_norms_have_identity_one_and_stay_below_minimum() {
        let grid: Vec<f64> = (0..=10).map(|i| f64::from(i) / 10.0).collect();
        for t in T_NORMS {
            for &a in &grid {
                assert!((t.apply(a, 1.0) - a).abs() < 1e-12, "{t:?} identity at {a}");
                for &b in &grid {
                    let v = t.apply(a, b);
                    assert!(v <= a.min(b) + 1e-12, "{t:?}({a},{b}) = {v}");
                    assert!((v - t.apply(b, a)).abs() < 1e-12, "{t:?} commutes");
                }
            }
        }
    }

    #[test]
    fn s_norms_have_identity_zero_and_stay_above_maximum() {
        let grid: Vec<f64> = (0..=10).map(|i| f64::from(i) / 10.0).collect();
        for s in S_NORMS {
            for &a in &grid {
                assert!((s.apply(a, 0.0) - a).abs() < 1e-12, "{s:?} identity at {a}");
                for &b in &grid {
                    let v = s.apply(a, b);
                    assert!(
                        v >= a.max(b) - 1e-12 && v <= 1.0 + 1e-12,
                        "{s:?}({a},{b}) = {v}"
                    );
                }
            }
        }
    }

    #[test]
    fn hand_computed_values() {
        assert!((TNorm::EinsteinProduct.apply(0.5, 0.5) - 0.2).abs() < 1e-12);
        assert!((TNorm::HamacherProduct.apply(0.5, 0.5) - 1.0 / 3.0).abs() < 1e-12);
        assert!((TNorm::BoundedDifference.apply(0.7, 0.6) - 0.3).abs() < 1e-12);
        assert!((SNorm::EinsteinSum.apply(0.5, 0.5) - 0.8).abs() < 1e-12);
        assert!((SNorm::ProbabilisticSum.apply(0.5, 0.5) - 0.75).abs() < 1e-12);
        assert_eq!(SNorm::DrasticSum.apply(0.2, 0.3), 1.0);
        assert_eq!(TNorm::DrasticProduct.apply(0.2, 0.3), 0.0);
        assert!((Aggregation::Sum.apply(0.7, 0.6) - 1.3).abs() < 1e-12);
        assert_eq!(Aggregation::BoundedSum.apply(0.7, 0.6), 1.0);
        assert_eq!(Implication::Product.apply(0.5, 0.5), 0.25);
    }
}
