//! Fuzzy operators: t-norms for AND, s-norms for OR, implication and aggregation.
//!
//! Definitions as in Klement, Mesiar and Pap, *Triangular Norms* (2000), and as fuzzylite names
//! them, so imported systems keep their meaning.

use serde::{Deserialize, Serialize};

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
    /// Combines two degrees.
    #[must_use]
    #[inline]
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Self::Minimum => a.min(b),
            Self::AlgebraicProduct => a * b,
            Self::BoundedDifference => (a + b - 1.0).max(0.0),
            Self::DrasticProduct => {
                if a.max(b) == 1.0 {
                    a.min(b)
                } else {
                    0.0
                }
            }
            Self::EinsteinProduct => a * b / (2.0 - (a + b - a * b)),
            Self::HamacherProduct => {
                let den = a + b - a * b;
                if den == 0.0 {
                    0.0
                } else {
                    a * b / den
                }
            }
            Self::NilpotentMinimum => {
                if a + b > 1.0 {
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
}

impl SNorm {
    /// Combines two degrees.
    #[must_use]
    #[inline]
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Self::Maximum => a.max(b),
            Self::ProbabilisticSum => a + b - a * b,
            Self::BoundedSum => (a + b).min(1.0),
            Self::DrasticSum => {
                if a.min(b) == 0.0 {
                    a.max(b)
                } else {
                    1.0
                }
            }
            Self::EinsteinSum => (a + b) / (1.0 + a * b),
            Self::HamacherSum => {
                if a * b == 1.0 {
                    1.0
                } else {
                    (a + b - 2.0 * a * b) / (1.0 - a * b)
                }
            }
            Self::NilpotentMaximum => {
                if a + b < 1.0 {
                    a.max(b)
                } else {
                    1.0
                }
            }
        }
    }
}

/// Implication: how a rule's activation shapes its consequent term.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Implication {
    /// Clip the term at the activation (Mamdani).
    #[default]
    Minimum,
    /// Scale the term by the activation (Larsen).
    Product,
}

impl Implication {
    /// The implied membership of a consequent term of membership `mu` under activation `a`.
    #[must_use]
    #[inline]
    pub fn apply(self, activation: f64, mu: f64) -> f64 {
        match self {
            Self::Minimum => activation.min(mu),
            Self::Product => activation * mu,
        }
    }
}

/// Aggregation: how the implied sets of all rules for one output combine into one set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Aggregation {
    /// max: the classic Mamdani union.
    #[default]
    Maximum,
    /// Unbounded sum (additive model: overlapping conclusions reinforce).
    Sum,
    /// min(1, sum).
    BoundedSum,
    /// a + b - a b.
    ProbabilisticSum,
}

impl Aggregation {
    /// Adds one implied degree `b` to the aggregate `a`.
    #[must_use]
    #[inline]
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Self::Maximum => a.max(b),
            Self::Sum => a + b,
            Self::BoundedSum => (a + b).min(1.0),
            Self::ProbabilisticSum => a + b - a * b,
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
    /// Aggregation of the implied sets.
    pub aggregation: Aggregation,
    /// A rule whose activation does not exceed this counts as not fired (0: any positive
    /// activation fires). fuzzylite uses its machine epsilon, 1e-6; its importers set that.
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
    const S_NORMS: [SNorm; 7] = [
        SNorm::HamacherSum,
        SNorm::NilpotentMaximum,
        SNorm::Maximum,
        SNorm::ProbabilisticSum,
        SNorm::BoundedSum,
        SNorm::DrasticSum,
        SNorm::EinsteinSum,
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
