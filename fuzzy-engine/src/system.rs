//! The data model of a Mamdani system, exactly as a RON ruleset writes it.
//!
//! Nothing here evaluates: [`crate::load_str`] parses and validates a [`System`], then compiles
//! it into an [`crate::Engine`].

use serde::{Deserialize, Serialize};

use crate::membership::MembershipFunction;
use crate::operators::{Activation, Aggregation, Implication, Operators, SNorm, TNorm};

/// A Mamdani fuzzy system: variables, operators and rules.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct System {
    /// Short name, shown in summaries.
    pub name: String,
    /// What the system is for.
    #[serde(default)]
    pub description: String,
    /// AND, OR, implication and aggregation operators.
    #[serde(default)]
    pub operators: Operators,
    /// Input linguistic variables, in the order of evaluation arguments.
    pub inputs: Vec<InputVariable>,
    /// Output linguistic variables, in the order of evaluation results.
    pub outputs: Vec<OutputVariable>,
    /// Rules, as tables and single rules in any mix: the first rule block, joined by
    /// `operators`.
    pub rules: Vec<RuleItem>,
    /// How the first rule block chooses the rules that fire (fuzzylite's activation methods).
    #[serde(default)]
    pub activation: Activation,
    /// Further rule blocks, each with its own operators and activation method, evaluated
    /// after `rules` in order (fuzzylite's several `RuleBlock:` sections).
    #[serde(default)]
    pub blocks: Vec<RuleBlock>,
    /// Properties the author promises; `vpt rules check --strict` fails when one does not hold.
    #[serde(default)]
    pub properties: Option<Promises>,
    /// An input no rule reads or an output no rule concludes is a warning instead of an
    /// error: fuzzylite and MATLAB evaluate such systems (the output gets its default), so
    /// the FLL, FCL and FIS importers set it; a hand-written ruleset keeps the error.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub allow_unused: bool,
}

/// A further rule block: list-form rules with their own operators and activation method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RuleBlock {
    /// Name, for messages.
    #[serde(default)]
    pub name: String,
    /// t-norm for AND; the system's when absent.
    #[serde(default)]
    pub and: Option<TNorm>,
    /// s-norm for OR; the system's when absent.
    #[serde(default)]
    pub or: Option<SNorm>,
    /// Implication of the block's consequents; the system's when absent.
    #[serde(default)]
    pub implication: Option<Implication>,
    /// Which of the block's rules fire.
    #[serde(default)]
    pub activation: Activation,
    /// The rules.
    pub rules: Vec<Rule>,
    /// A disabled block (fuzzylite's `enabled: false`) is never evaluated.
    #[serde(default = "yes", skip_serializing_if = "is_yes")]
    pub enabled: bool,
}

/// Properties a ruleset promises about itself (see [`crate::analysis`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Promises {
    /// Every input point fires some rule with at least this strength (default 0.5).
    #[serde(default = "half")]
    pub coverage: f64,
    /// The first output is monotone along each input, in the direction of the rule table.
    #[serde(default)]
    pub monotone: bool,
    /// The system is odd: output(-x) = -output(x).
    #[serde(default)]
    pub odd: bool,
}

impl Default for Promises {
    fn default() -> Self {
        Self {
            coverage: half(),
            monotone: false,
            odd: false,
        }
    }
}

fn half() -> f64 {
    0.5
}

/// The closed interval of values a variable takes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Universe {
    /// Smallest value.
    pub min: f64,
    /// Largest value; must exceed `min`.
    pub max: f64,
}

impl Universe {
    /// `max - min`.
    #[must_use]
    pub fn width(&self) -> f64 {
        self.max - self.min
    }

    /// `x` limited to the universe.
    #[must_use]
    pub fn clamp(&self, x: f64) -> f64 {
        x.clamp(self.min, self.max)
    }
}

/// A linguistic term: a name and its membership function.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Term {
    /// Name used by rules (`NB`, `ZO`, ...).
    pub name: String,
    /// Its membership function over the variable's universe.
    pub mf: MembershipFunction,
}

/// An input linguistic variable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputVariable {
    /// Name used by rules and by evaluation CSV headers.
    pub name: String,
    /// Physical unit of the crisp value (`m`, `deg`, or empty for a pure number).
    #[serde(default)]
    pub unit: String,
    /// Values outside it are clamped before fuzzification (unless `lock_range` is false).
    pub universe: Universe,
    /// The terms, in their natural order (negative to positive for signed quantities).
    pub terms: Vec<Term>,
    /// Clamp a value outside the universe to it before fuzzification (the default); when
    /// false the terms are read at the value as given (fuzzylite's `lock-range: false`).
    #[serde(default = "yes", skip_serializing_if = "is_yes")]
    pub lock_range: bool,
    /// A disabled input (fuzzylite's `enabled: false`): every condition on it is 0, whatever
    /// its hedges.
    #[serde(default = "yes", skip_serializing_if = "is_yes")]
    pub enabled: bool,
}

fn yes() -> bool {
    true
}

#[allow(clippy::trivially_copy_pass_by_ref)] // serde's skip_serializing_if passes a reference
fn is_yes(b: &bool) -> bool {
    *b
}

/// An output linguistic variable with its defuzzifier.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputVariable {
    /// Name used by rules and in results.
    pub name: String,
    /// Physical unit of the crisp value.
    #[serde(default)]
    pub unit: String,
    /// The values the output may take; integral defuzzifiers sample it.
    pub universe: Universe,
    /// The terms, in their natural order.
    pub terms: Vec<Term>,
    /// How the aggregated set becomes one crisp value.
    pub defuzzifier: Defuzzifier,
    /// Value returned when no rule fires; with none, that case is an evaluation error. NaN
    /// is a valid declared default (fuzzylite's `default: nan`): the output is then NaN.
    #[serde(default)]
    pub default: Option<f64>,
    /// When no rule fires, keep the last value computed instead of the default (fuzzylite's
    /// `lock-previous`); the evaluator remembers it in its scratch.
    #[serde(default)]
    pub lock_previous: bool,
    /// This output's aggregation; the system's `operators.aggregation` when absent.
    #[serde(default)]
    pub aggregation: Option<Aggregation>,
    /// How [`Defuzzifier::WeightedAverage`] and [`Defuzzifier::WeightedSum`] read the fired
    /// rules.
    #[serde(default)]
    pub weighting: Weighting,
    /// How integral defuzzifiers sample or integrate the aggregated set.
    #[serde(default)]
    pub semantics: Semantics,
    /// Clamp the crisp value to the universe (fuzzylite's `lock-range`).
    #[serde(default)]
    pub lock_range: bool,
    /// A disabled output (fuzzylite's `enabled: false`): no rule concludes it, conditions on
    /// it are 0, and its value is NaN.
    #[serde(default = "yes", skip_serializing_if = "is_yes")]
    pub enabled: bool,
}

impl OutputVariable {
    /// True when the weighted defuzzifiers read this output per fired rule (Takagi-Sugeno,
    /// Tsukamoto, fuzzylite's reading), false when over its terms' peaks and aggregated
    /// activations (the paper's eq 3-5), as [`Weighting`] decides.
    #[must_use]
    pub fn weighs_per_rule(&self) -> bool {
        match self.weighting {
            Weighting::Peaks => false,
            Weighting::PerRule | Weighting::TakagiSugeno | Weighting::Tsukamoto => true,
            Weighting::Auto => {
                self.terms.iter().any(|t| t.mf.is_sugeno())
                    || (!self.terms.is_empty() && self.terms.iter().all(|t| t.mf.is_monotonic()))
            }
        }
    }

    /// True when the output is defuzzified by a weighted average or sum over its terms'
    /// peaks (the paper's eq 3-5), which neither fuzzylite nor MATLAB has.
    #[must_use]
    pub fn averages_peaks(&self) -> bool {
        matches!(
            self.defuzzifier,
            Defuzzifier::WeightedAverage | Defuzzifier::WeightedSum
        ) && !self.weighs_per_rule()
    }
}

/// How the weighted defuzzifiers read an output's conclusions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Weighting {
    /// [`Weighting::Peaks`] when every term of the output is a Mamdani shape that is not
    /// monotonic; [`Weighting::PerRule`] when a term is Takagi-Sugeno (Constant, Linear) or
    /// every term is monotonic (Tsukamoto).
    #[default]
    Auto,
    /// sum(u_i K_i) / sum(K_i) over the output's terms, u_i a term's peak and K_i its
    /// aggregated activation (the paper's eq 3-5).
    Peaks,
    /// fuzzylite 6: each fired conclusion counts on its own, sum(w z) / sum(w), w its degree
    /// and z the term's value: a Takagi-Sugeno term's value at the inputs, the inverse of a
    /// monotonic term at w (Tsukamoto: Ramp, Sigmoid, SShape, ZShape, Concave), and otherwise
    /// the membership at w (as fuzzylite 6's `Automatic` computes it, whatever fired first).
    PerRule,
    /// As [`Weighting::PerRule`], every term read as Takagi-Sugeno (z = its value, or its
    /// membership at w: fuzzylite's `WeightedAverage TakagiSugeno`).
    TakagiSugeno,
    /// As [`Weighting::PerRule`], every monotonic term inverted (fuzzylite's
    /// `WeightedAverage Tsukamoto`).
    Tsukamoto,
}

/// How an integral defuzzifier reads the aggregated set: which reference engine it agrees with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Semantics {
    /// fuzzylite 6.0: `resolution` samples at the midpoints
    /// `min + (i + 0.5) (max - min) / resolution`; the maxima defuzzifiers compare memberships
    /// with its tolerance 1e-6 exactly as its loops do (SmallestOfMaximum keeps the first
    /// sample above the running maximum by more than 1e-6, LargestOfMaximum the last one not
    /// below it by 1e-6, MeanOfMaximum the middle of the first maximal plateau).
    #[default]
    Fuzzylite,
    /// MATLAB's `evalfis`: 101 points from min to max inclusive, whatever the resolution;
    /// SmallestOfMaximum and LargestOfMaximum by absolute value, as `defuzz` does.
    Matlab,
    /// The integral itself: Centroid and Bisector integrate the aggregated set analytically on
    /// its pieces when every term is piecewise linear, and by adaptive Simpson quadrature
    /// (relative tolerance 1e-10) otherwise. The maxima defuzzifiers sample as fuzzylite does.
    Exact,
}

/// How an aggregated output set becomes one crisp value.
///
/// Integral defuzzifiers sample the output universe at `resolution` midpoints
/// `x_i = min + (i + 0.5) (max - min) / resolution`, as fuzzylite does.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Defuzzifier {
    /// Centre of gravity of the aggregated set: sum(x mu) / sum(mu).
    Centroid {
        /// Samples over the universe.
        resolution: usize,
    },
    /// The value that splits the area of the aggregated set in two halves.
    Bisector {
        /// Samples over the universe.
        resolution: usize,
    },
    /// Mean of the samples of maximal membership.
    MeanOfMaximum {
        /// Samples over the universe.
        resolution: usize,
    },
    /// Smallest sample of maximal membership.
    SmallestOfMaximum {
        /// Samples over the universe.
        resolution: usize,
    },
    /// Largest sample of maximal membership.
    LargestOfMaximum {
        /// Samples over the universe.
        resolution: usize,
    },
    /// sum(u_i K_i) / sum(K_i) over the output terms, u_i a term's peak and K_i its aggregated
    /// activation: the paper's eq 3-5 with its denominator read as the sum of memberships.
    WeightedAverage,
    /// sum(u_i K_i) over the output terms.
    WeightedSum,
}

impl Defuzzifier {
    /// The sampling resolution of an integral defuzzifier, `None` for the term-peak ones.
    #[must_use]
    pub fn resolution(&self) -> Option<usize> {
        match *self {
            Self::Centroid { resolution }
            | Self::Bisector { resolution }
            | Self::MeanOfMaximum { resolution }
            | Self::SmallestOfMaximum { resolution }
            | Self::LargestOfMaximum { resolution } => Some(resolution),
            Self::WeightedAverage | Self::WeightedSum => None,
        }
    }

    /// The kind name, as written in RON.
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Centroid { .. } => "Centroid",
            Self::Bisector { .. } => "Bisector",
            Self::MeanOfMaximum { .. } => "MeanOfMaximum",
            Self::SmallestOfMaximum { .. } => "SmallestOfMaximum",
            Self::LargestOfMaximum { .. } => "LargestOfMaximum",
            Self::WeightedAverage => "WeightedAverage",
            Self::WeightedSum => "WeightedSum",
        }
    }
}

/// One entry of a ruleset's `rules` list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum RuleItem {
    /// A rule table: one rule per filled cell.
    Table(RuleTable),
    /// A single rule in list form.
    Rule(Rule),
}

/// The mark of an empty table cell: no rule for that pair of terms.
pub const EMPTY_CELL: &str = "-";

/// A two-input rule table, written as printed: each row a term of `rows`, each column a term of
/// `columns`, each cell the output term concluded when both hold (joined by the system's AND).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RuleTable {
    /// Input whose terms label the rows.
    pub rows: String,
    /// Input whose terms label the columns.
    pub columns: String,
    /// Output variable the cells name terms of.
    pub output: String,
    /// The column labels, in printed order: every term of `columns` once.
    pub header: Vec<String>,
    /// Each row: its label (a term of `rows`) and one cell per header column; `"-"` leaves a
    /// cell empty.
    pub cells: Vec<(String, Vec<String>)>,
    /// Weight of every rule of the table, in [0, 1].
    #[serde(default = "one")]
    pub weight: f64,
}

fn one() -> f64 {
    1.0
}

/// A rule in list form: `if` an antecedent `then` one or more output terms, with a weight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rule {
    /// The condition.
    #[serde(rename = "if")]
    pub antecedent: Antecedent,
    /// `(output, term)` pairs concluded when the condition holds.
    pub then: Vec<(String, String)>,
    /// Weight in [0, 1] that scales the firing strength.
    #[serde(default = "one")]
    pub weight: f64,
    /// Hedges of each consequent in reading order (`y is very A`), one list per entry of
    /// `then` (missing lists: none). As in fuzzylite, a consequent's hedges apply to the
    /// rule's activation, and the hedged activation carries on to the consequents after it.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub then_hedges: Vec<Vec<Hedge>>,
}

/// Deepest nesting of a rule condition: NOTs, hedges and AND/OR groups above its deepest
/// proposition, and parentheses in the text formats. Conditions are walked recursively when
/// they are validated, compiled and described; beyond this a written rule would only be a way
/// to exhaust the stack (a hot-reloaded file must not abort the vehicle loop).
pub const MAX_NESTING: usize = 64;

/// The condition of a rule: clauses joined by AND, OR and NOT, with hedges.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Antecedent {
    /// `variable is term`. The variable is usually an input; naming an output reads the degree
    /// to which the rules before this one concluded that output term (fuzzylite's chaining).
    Is(String, String),
    /// The complement 1 - mu of the inner condition.
    Not(Box<Antecedent>),
    /// A hedge applied to the inner condition's degree.
    Hedge(Hedge, Box<Antecedent>),
    /// `variable is any`: always 1 (fuzzylite's `any` hedge).
    Any(String),
    /// All of these, joined by the system's t-norm.
    And(Vec<Antecedent>),
    /// Any of these, joined by the system's s-norm.
    Or(Vec<Antecedent>),
}

/// A linguistic hedge: a function that sharpens or softens a degree (Zadeh; fuzzylite's set).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Hedge {
    /// mu^2.
    Very,
    /// sqrt(mu).
    Somewhat,
    /// 2 mu^2 below 0.5, 1 - 2 (1 - mu)^2 above.
    Extremely,
    /// sqrt(mu / 2) below 0.5, 1 - sqrt((1 - mu) / 2) above.
    Seldom,
    /// 1 - mu: fuzzylite's `not` as a consequent's hedge (in a condition, [`Antecedent::Not`]).
    Not,
    /// 1: fuzzylite's `any` as a consequent's hedge (in a condition, [`Antecedent::Any`]).
    Any,
}

impl Hedge {
    /// The hedged degree.
    #[must_use]
    #[inline]
    pub fn apply(self, mu: f64) -> f64 {
        match self {
            Self::Very => mu * mu,
            Self::Somewhat => mu.sqrt(),
            // fuzzylite compares with 0.5 within its tolerance.
            Self::Extremely => {
                if crate::operators::is_le(mu, 0.5) {
                    2.0 * mu * mu
                } else {
                    1.0 - 2.0 * (1.0 - mu) * (1.0 - mu)
                }
            }
            Self::Seldom => {
                if crate::operators::is_le(mu, 0.5) {
                    (0.5 * mu).sqrt()
                } else {
                    1.0 - (0.5 * (1.0 - mu)).sqrt()
                }
            }
            Self::Not => 1.0 - mu,
            Self::Any => 1.0,
        }
    }

    /// The word used in rules (`very`).
    #[must_use]
    pub fn word(self) -> &'static str {
        match self {
            Self::Very => "very",
            Self::Somewhat => "somewhat",
            Self::Extremely => "extremely",
            Self::Seldom => "seldom",
            Self::Not => "not",
            Self::Any => "any",
        }
    }
}

impl Antecedent {
    /// How many NOTs, hedges and AND/OR groups lie above the deepest proposition (`x is A` is
    /// 0, `x is very A` 1). Counted without recursion, so any depth can be measured.
    #[must_use]
    pub fn nesting(&self) -> usize {
        let mut deepest = 0;
        let mut pending = vec![(self, 0usize)];
        while let Some((a, depth)) = pending.pop() {
            deepest = deepest.max(depth);
            match a {
                Self::Is(..) | Self::Any(_) => {}
                Self::Not(inner) | Self::Hedge(_, inner) => pending.push((inner, depth + 1)),
                Self::And(items) | Self::Or(items) => {
                    pending.extend(items.iter().map(|i| (i, depth + 1)));
                }
            }
        }
        deepest
    }

    /// For a chain of hedges and NOTs over one `Is` (or `any`): the variable, the words in
    /// reading order and the term (`x is very not A`; `any` for `x is not any`).
    #[must_use]
    pub fn proposition(&self) -> Option<(&str, Vec<&'static str>, &str)> {
        match self {
            Self::Is(v, t) => Some((v, Vec::new(), t)),
            Self::Any(v) => Some((v, Vec::new(), "any")),
            Self::Not(inner) => inner.proposition().map(|(v, mut w, t)| {
                w.insert(0, "not");
                (v, w, t)
            }),
            Self::Hedge(h, inner) => inner.proposition().map(|(v, mut w, t)| {
                w.insert(0, h.word());
                (v, w, t)
            }),
            _ => None,
        }
    }

    /// Every `(variable, term)` the condition mentions, in order.
    #[must_use]
    pub fn clauses(&self) -> Vec<(&str, &str)> {
        match self {
            Self::Is(v, t) => vec![(v.as_str(), t.as_str())],
            Self::Not(inner) | Self::Hedge(_, inner) => inner.clauses(),
            Self::Any(_) => Vec::new(),
            Self::And(items) | Self::Or(items) => items.iter().flat_map(Self::clauses).collect(),
        }
    }

    /// The condition in words, as `EOD is NB and EOA is very ZO`.
    #[must_use]
    pub fn describe(&self) -> String {
        if let Some((v, words, t)) = self.proposition() {
            if !words.is_empty() {
                return format!("{v} is {} {t}", words.join(" "));
            }
        }
        match self {
            Self::Is(v, t) => format!("{v} is {t}"),
            Self::Not(inner) => format!("not ({})", inner.describe()),
            Self::Hedge(h, inner) => format!("{} ({})", h.word(), inner.describe()),
            Self::Any(v) => format!("{v} is any"),
            Self::And(items) => join(items, " and "),
            Self::Or(items) => join(items, " or "),
        }
    }
}

fn join(items: &[Antecedent], sep: &str) -> String {
    items
        .iter()
        .map(|a| match a {
            Antecedent::And(_) | Antecedent::Or(_) if items.len() > 1 => {
                format!("({})", a.describe())
            }
            _ => a.describe(),
        })
        .collect::<Vec<_>>()
        .join(sep)
}
