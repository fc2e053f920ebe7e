//! The compiled engine: rules as index arrays, evaluation without allocation.
//!
//! Mamdani inference (Mamdani and Assilian, 1975): fuzzify each input over its terms, fire each
//! rule (t-norm for AND, s-norm for OR, 1 - mu for NOT, times the rule weight), imply each
//! consequent term, aggregate per output, defuzzify.

use crate::error::EvalError;
use crate::membership::MembershipFunction;
use crate::operators::{
    is_eq, is_ge, is_gt, is_le, is_lt, Activation, Aggregation, Implication, Operators, SNorm,
    TNorm,
};
use crate::system::{
    Antecedent, Defuzzifier, RuleItem, Semantics, System, Universe, Weighting, EMPTY_CELL,
};

/// The tolerance of the maxima defuzzifiers under [`Semantics::Matlab`].
const MAX_TOLERANCE: f64 = 1e-9;
/// MATLAB's `evalfis` samples the output universe at this many points, ends included.
const MATLAB_POINTS: usize = 101;
/// Room for this many crossing points per breakpoint in the exact integration's buffer before
/// it grows (and allocates).
const EXACT_CROSSINGS: usize = 16;

mod exact;
/// Samples of the aggregated set shown by [`Engine::explain`] for term-peak defuzzifiers.
const EXPLAIN_SAMPLES: usize = 201;

/// A term of a compiled variable.
#[derive(Debug, Clone, PartialEq)]
pub struct CompiledTerm {
    /// Term name.
    pub name: String,
    /// Membership function.
    pub mf: MembershipFunction,
    /// Representative value for weighted-average defuzzification.
    pub peak: f64,
    /// Non-zero interval, `None` when unbounded.
    pub support: Option<(f64, f64)>,
    /// Sorted breakpoints (piecewise-linear shapes) or finite support ends (others).
    pub breakpoints: Vec<f64>,
    /// The compiled formula of a Function term.
    pub formula: Option<crate::formula::Formula>,
}

impl CompiledTerm {
    /// A Linear or Function term: its value reads the variables' values (not only x), and it
    /// may be negative, so it is no membership degree in [0, 1].
    fn reads_variables(&self) -> bool {
        matches!(
            self.mf,
            MembershipFunction::Linear { .. } | MembershipFunction::Function { .. }
        )
    }
}

/// A compiled linguistic variable (input or output).
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Name.
    pub name: String,
    /// Unit of the crisp value.
    pub unit: String,
    /// The universe.
    pub universe: Universe,
    /// The terms, in file order.
    pub terms: Vec<CompiledTerm>,
    /// An input outside the universe is clamped to it (inputs only; outputs have
    /// [`Output::lock_range`]).
    pub lock_range: bool,
    /// False for a disabled variable: conditions on it are 0.
    pub enabled: bool,
    /// Index of the first term in the engine's flat membership arrays.
    offset: usize,
}

impl Variable {
    /// Index of the term called `name`.
    #[must_use]
    pub fn term_index(&self, name: &str) -> Option<usize> {
        self.terms.iter().position(|t| t.name == name)
    }
}

/// A compiled output: a variable with its defuzzifier and default.
#[derive(Debug, Clone, PartialEq)]
pub struct Output {
    /// The variable.
    pub var: Variable,
    /// How its aggregated set becomes a value.
    pub defuzzifier: Defuzzifier,
    /// Value when no rule fires.
    pub default: Option<f64>,
    /// Sampling or integration of the integral defuzzifiers.
    pub semantics: crate::system::Semantics,
    /// Clamp the value to the universe.
    pub lock_range: bool,
    /// Keep the last value when no rule fires.
    pub lock_previous: bool,
    /// How its implied sets combine.
    pub aggregation: Aggregation,
    /// Weighted defuzzifiers read each fired conclusion (fuzzylite's Takagi-Sugeno and
    /// Tsukamoto) rather than the term peaks.
    pub per_rule: bool,
    /// The weighting as written (which type a per-rule reading takes).
    pub weighting: Weighting,
    /// Its fired conclusions are kept one by one (per-rule weighting, or a set that is not
    /// the implication of each term's largest degree); otherwise the term degrees suffice.
    keep_fired: bool,
}

/// Where a compiled rule came from in the ruleset.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RuleOrigin {
    /// Cell (row term, column term) of the table at `rules[item]`.
    TableCell {
        /// Index in the ruleset's `rules` list.
        item: usize,
        /// Row label.
        row: String,
        /// Column label.
        column: String,
    },
    /// The list-form rule at `rules[item]`.
    ListRule {
        /// Index in the ruleset's `rules` list.
        item: usize,
    },
    /// Rule `rule` of the further rule block `blocks[block]`.
    BlockRule {
        /// Index in the ruleset's `blocks` list.
        block: usize,
        /// Index in that block's `rules`.
        rule: usize,
    },
}

impl std::fmt::Display for RuleOrigin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::TableCell { item, row, column } => {
                write!(f, "rules[{item}].cells[{row}][{column}]")
            }
            Self::ListRule { item } => write!(f, "rules[{item}]"),
            Self::BlockRule { block, rule } => write!(f, "blocks[{block}].rules[{rule}]"),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Op {
    /// Push the membership at this flat index.
    Load(u32),
    /// Replace the top by its complement.
    Not,
    /// Fold the top n values with the t-norm.
    And(u32),
    /// Fold the top n values with the s-norm.
    Or(u32),
    /// Replace the top by its hedged value.
    Hedge(crate::system::Hedge),
    /// Push 1 (`variable is any`).
    One,
    /// Push 0 (a condition on a disabled variable).
    Zero,
    /// Push the activation so far of the output term at this flat index (chained rules).
    LoadOutput(u32),
}

/// What evaluation needs of a rule, kept small so the rule loop stays in cache.
#[derive(Debug, Clone, Copy, PartialEq)]
struct HotRule {
    /// Range in `ops`, or in `clauses` for a plain conjunction.
    code: (u32, u32),
    /// A plain conjunction of `input is term` clauses: fired without the stack machine,
    /// stopping at the first zero membership (every t-norm maps 0 to 0).
    conjunction: bool,
    consequents: (u32, u32),
    weight: f64,
    /// Index of its rule block.
    block: u32,
}

/// A compiled rule block: its operators, activation method and range of rules.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Block {
    and: TNorm,
    or: SNorm,
    implication: Implication,
    activation: Activation,
    rules: (u32, u32),
}

/// One fired conclusion: fuzzylite's `Activated` term.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Fired {
    output: u32,
    /// Index of the term within its output.
    term: u32,
    degree: f64,
    implication: Implication,
}

/// What a person needs of a rule.
#[derive(Debug, Clone, PartialEq)]
struct CompiledRule {
    hot: HotRule,
    origin: RuleOrigin,
    text: String,
}

/// A validated system compiled for evaluation. Immutable; evaluate through a [`Scratch`] or an
/// [`crate::Evaluator`].
#[derive(Debug, Clone, PartialEq)]
pub struct Engine {
    name: String,
    description: String,
    operators: Operators,
    inputs: Vec<Variable>,
    outputs: Vec<Output>,
    ops: Vec<Op>,
    /// Flat membership indices of plain conjunctions.
    clauses: Vec<u32>,
    hot: Vec<HotRule>,
    rules: Vec<CompiledRule>,
    /// `(output, flat output-term index)` for each rule consequent.
    consequents: Vec<(u32, u32)>,
    /// For each consequent, its range in `hedges` (applied in reverse, as fuzzylite does).
    consequent_hedges: Vec<(u32, u32)>,
    hedges: Vec<crate::system::Hedge>,
    n_memberships: usize,
    n_output_terms: usize,
    max_stack: usize,
    max_resolution: usize,
    /// Capacity of the exact integration's breakpoint buffer.
    max_points: usize,
    /// Deepest stack a formula needs.
    max_formula_depth: usize,
    max_activated: usize,
    blocks: Vec<Block>,
    /// Every block implies by Minimum or every block by Product: with Maximum aggregation
    /// an output's set is then the implication of each term's largest degree.
    one_monotone_implication: Option<Implication>,
    /// Some input term is a Linear or Function term (its membership reads every input), so
    /// fuzzification goes through the general per-term dispatch.
    inputs_read_inputs: bool,
}

/// The reusable buffers of evaluation; make one with [`Engine::scratch`].
#[derive(Debug, Clone)]
pub struct Scratch {
    memberships: Vec<f64>,
    stack: Vec<f64>,
    strengths: Vec<f64>,
    activations: Vec<f64>,
    term_activation: Vec<f64>,
    aggregate: Vec<f64>,
    /// Breakpoints of the exact integration.
    points: Vec<f64>,
    /// `(term index in its output, activation, implication)` of the terms concluded.
    activated: Vec<(usize, f64, Implication)>,
    /// The fired conclusions of the last evaluation, in firing order.
    fired: Vec<Fired>,
    /// The inputs as used (clamped), for Takagi-Sugeno planes.
    inputs: Vec<f64>,
    /// Rule indices of the Highest and Lowest activation methods' heap.
    heap: Vec<u32>,
    /// Each output's last finite value, for `lock_previous` (NaN before the first).
    previous: Vec<f64>,
    /// Each output's current value as formulas read it: this evaluation's for the outputs
    /// before, the last evaluation's for the others (fuzzylite's order).
    values: Vec<f64>,
    /// The stack of formula evaluation.
    formula_stack: Vec<f64>,
    /// How many conclusions each output received at the last evaluation.
    concluded: Vec<u32>,
}

impl Scratch {
    /// Firing strength of each compiled rule (before its weight) at the last evaluation.
    #[must_use]
    pub fn strengths(&self) -> &[f64] {
        &self.strengths
    }

    /// Activation (strength times weight) of each compiled rule at the last evaluation.
    #[must_use]
    pub fn activations(&self) -> &[f64] {
        &self.activations
    }
}

/// What an evaluation did besides computing the outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EvalStatus {
    /// Bit i set when input i lay outside its universe and was clamped (inputs beyond 64 fold
    /// onto bit 63).
    pub clamped: u64,
}

impl EvalStatus {
    /// True when input `i` was clamped.
    #[must_use]
    pub fn was_clamped(&self, i: usize) -> bool {
        self.clamped & (1 << i.min(63)) != 0
    }
}

impl Engine {
    /// Compiles a system that [`crate::validate`] accepted.
    ///
    /// # Panics
    /// Never for a validated system; unresolved names are skipped rather than indexed.
    #[must_use]
    pub(crate) fn compile(system: &System) -> Self {
        let input_names: Vec<&str> = system.inputs.iter().map(|v| v.name.as_str()).collect();
        let output_names: Vec<&str> = system.outputs.iter().map(|v| v.name.as_str()).collect();
        let names = (input_names.as_slice(), output_names.as_slice());
        let mut offset = 0;
        let inputs: Vec<Variable> = system
            .inputs
            .iter()
            .map(|v| {
                let mut var =
                    compile_variable(&v.name, &v.unit, v.universe, &v.terms, offset, names);
                var.lock_range = v.lock_range;
                var.enabled = v.enabled;
                offset += var.terms.len();
                var
            })
            .collect();
        let n_memberships = offset;
        let mut offset = 0;
        let outputs: Vec<Output> = system
            .outputs
            .iter()
            .map(|v| {
                let mut var =
                    compile_variable(&v.name, &v.unit, v.universe, &v.terms, offset, names);
                var.enabled = v.enabled;
                offset += var.terms.len();
                Output {
                    var,
                    defuzzifier: v.defuzzifier,
                    default: v.default,
                    semantics: v.semantics,
                    lock_range: v.lock_range,
                    lock_previous: v.lock_previous,
                    aggregation: v.aggregation.unwrap_or(system.operators.aggregation),
                    weighting: v.weighting,
                    keep_fired: true,
                    per_rule: v.weighs_per_rule(),
                }
            })
            .collect();
        let n_output_terms = offset;

        let mut engine = Self {
            name: system.name.clone(),
            description: system.description.clone(),
            operators: system.operators,
            inputs,
            outputs,
            ops: Vec::new(),
            clauses: Vec::new(),
            hot: Vec::new(),
            rules: Vec::new(),
            consequents: Vec::new(),
            consequent_hedges: Vec::new(),
            hedges: Vec::new(),
            n_memberships,
            n_output_terms,
            max_stack: 1,
            max_resolution: 0,
            max_points: 0,
            max_formula_depth: 1,
            max_activated: 0,
            blocks: Vec::new(),
            one_monotone_implication: None,
            inputs_read_inputs: false,
        };
        engine.inputs_read_inputs = engine
            .inputs
            .iter()
            .any(|v| v.terms.iter().any(CompiledTerm::reads_variables));
        engine.max_resolution = engine
            .outputs
            .iter()
            .filter_map(|o| {
                o.defuzzifier.resolution().map(|r| match o.semantics {
                    crate::system::Semantics::Matlab => MATLAB_POINTS,
                    _ => r,
                })
            })
            .max()
            .unwrap_or(0);
        let breakpoints: usize = engine
            .outputs
            .iter()
            .map(|o| {
                o.var
                    .terms
                    .iter()
                    .map(|t| t.breakpoints.len() + 1)
                    .sum::<usize>()
            })
            .max()
            .unwrap_or(0);
        engine.max_points = 4 + 2 * breakpoints + EXACT_CROSSINGS * (breakpoints + 2);
        engine.max_formula_depth = engine
            .outputs
            .iter()
            .flat_map(|o| &o.var.terms)
            .filter_map(|t| t.formula.as_ref().map(crate::formula::Formula::depth))
            .max()
            .unwrap_or(1);

        let ops = system.operators;
        engine.blocks.push(Block {
            and: ops.and,
            or: ops.or,
            implication: ops.implication,
            activation: system.activation,
            rules: (0, 0),
        });
        for (item, rule) in system.rules.iter().enumerate() {
            match rule {
                RuleItem::Table(t) => {
                    let (Some(r), Some(c), Some(o)) = (
                        engine.input_index(&t.rows),
                        engine.input_index(&t.columns),
                        engine.output_index(&t.output),
                    ) else {
                        continue;
                    };
                    for (row, cells) in &t.cells {
                        for (column, cell) in t.header.iter().zip(cells) {
                            if cell == EMPTY_CELL {
                                continue;
                            }
                            let antecedent = Antecedent::And(vec![
                                Antecedent::Is(engine.inputs[r].name.clone(), row.clone()),
                                Antecedent::Is(engine.inputs[c].name.clone(), column.clone()),
                            ]);
                            let then = vec![(engine.outputs[o].var.name.clone(), cell.clone())];
                            let origin = RuleOrigin::TableCell {
                                item,
                                row: row.clone(),
                                column: column.clone(),
                            };
                            engine.push_rule(&antecedent, &then, &[], t.weight, origin);
                        }
                    }
                }
                RuleItem::Rule(r) => {
                    engine.push_rule(
                        &r.antecedent,
                        &r.then,
                        &r.then_hedges,
                        r.weight,
                        RuleOrigin::ListRule { item },
                    );
                }
            }
        }
        engine.blocks[0].rules.1 = engine.hot.len() as u32;
        for (b, block) in system.blocks.iter().enumerate() {
            // A disabled block is never evaluated (fuzzylite's `enabled: false`).
            if !block.enabled {
                continue;
            }
            let start = engine.hot.len() as u32;
            engine.blocks.push(Block {
                and: block.and.unwrap_or(ops.and),
                or: block.or.unwrap_or(ops.or),
                implication: block.implication.unwrap_or(ops.implication),
                activation: block.activation,
                rules: (start, start),
            });
            for (item, r) in block.rules.iter().enumerate() {
                engine.push_rule(
                    &r.antecedent,
                    &r.then,
                    &r.then_hedges,
                    r.weight,
                    RuleOrigin::BlockRule {
                        block: b,
                        rule: item,
                    },
                );
            }
            if let Some(last) = engine.blocks.last_mut() {
                last.rules.1 = engine.hot.len() as u32;
            }
        }
        let first = engine.blocks[0].implication;
        engine.one_monotone_implication =
            (matches!(first, Implication::Minimum | Implication::Product)
                && engine.blocks.iter().all(|b| b.implication == first))
            .then_some(first);
        let grouped = engine.one_monotone_implication.is_some();
        for o in &mut engine.outputs {
            o.keep_fired = o.per_rule || !(grouped && o.aggregation == Aggregation::Maximum);
        }
        // Activated terms: one per term (Maximum) or one per fired consequent.
        engine.max_activated = engine.consequents.len().max(n_output_terms).max(1);
        engine
    }

    fn push_rule(
        &mut self,
        antecedent: &Antecedent,
        then: &[(String, String)],
        then_hedges: &[Vec<crate::system::Hedge>],
        weight: f64,
        origin: RuleOrigin,
    ) {
        let (code, conjunction) = match self.plain_conjunction(antecedent) {
            Some(indices) => {
                let start = self.clauses.len() as u32;
                self.clauses.extend(indices);
                ((start, self.clauses.len() as u32), true)
            }
            None => {
                let start = self.ops.len() as u32;
                let depth = self.emit(antecedent);
                self.max_stack = self.max_stack.max(depth);
                ((start, self.ops.len() as u32), false)
            }
        };
        let cstart = self.consequents.len() as u32;
        for (k, (out, term)) in then.iter().enumerate() {
            let Some(o) = self.output_index(out) else {
                continue;
            };
            let Some(t) = self.outputs[o].var.term_index(term) else {
                continue;
            };
            // fuzzylite skips a disabled output's conclusion, its hedges included.
            if !self.outputs[o].var.enabled {
                continue;
            }
            self.consequents
                .push((o as u32, (self.outputs[o].var.offset + t) as u32));
            let start = self.hedges.len() as u32;
            if let Some(h) = then_hedges.get(k) {
                self.hedges.extend(h.iter().copied());
            }
            self.consequent_hedges
                .push((start, self.hedges.len() as u32));
        }
        let consequents = (cstart, self.consequents.len() as u32);
        let text = format!(
            "if {} then {}",
            antecedent.describe(),
            then.iter()
                .enumerate()
                .map(|(k, (o, t))| {
                    let words: String = then_hedges
                        .get(k)
                        .map(|h| h.iter().map(|h| format!("{} ", h.word())).collect())
                        .unwrap_or_default();
                    format!("{o} is {words}{t}")
                })
                .collect::<Vec<_>>()
                .join(" and ")
        );
        let hot = HotRule {
            code,
            conjunction,
            consequents,
            weight,
            block: self.blocks.len().saturating_sub(1) as u32,
        };
        self.hot.push(hot);
        self.rules.push(CompiledRule { hot, origin, text });
    }

    /// The flat membership index of `input is term`.
    fn clause_index(&self, var: &str, term: &str) -> u32 {
        self.input_index(var)
            .and_then(|i| {
                self.inputs[i]
                    .term_index(term)
                    .map(|t| self.inputs[i].offset + t)
            })
            .unwrap_or(0) as u32
    }

    /// The clause indices of an antecedent made only of `input is term` clauses joined by AND.
    /// A Linear or Function input term is left to the stack machine: its value may be
    /// negative, where the shortcut at a zero membership does not hold (min(-0.5, 0) is not 0).
    fn plain_conjunction(&self, a: &Antecedent) -> Option<Vec<u32>> {
        let clause = |a: &Antecedent| match a {
            Antecedent::Is(v, t) => {
                let i = self.input_index(v).filter(|&i| self.inputs[i].enabled)?;
                if self.inputs[i].terms[self.inputs[i].term_index(t)?].reads_variables() {
                    return None;
                }
                Some(self.clause_index(v, t))
            }
            _ => None,
        };
        match a {
            Antecedent::Is(..) => clause(a).map(|c| vec![c]),
            Antecedent::And(items) if !items.is_empty() => items.iter().map(clause).collect(),
            _ => None,
        }
    }

    /// Emits postfix code for `a`; returns the stack depth it needs.
    fn emit(&mut self, a: &Antecedent) -> usize {
        // A condition on a disabled variable is 0 whatever its hedges (fuzzylite).
        if let Some((var, _, _)) = a.proposition() {
            if !self.is_enabled(var) {
                self.ops.push(Op::Zero);
                return 1;
            }
        }
        match a {
            Antecedent::Is(var, term) => {
                let op = match self.output_index(var) {
                    Some(o) if self.input_index(var).is_none() => {
                        let out = &self.outputs[o].var;
                        Op::LoadOutput((out.offset + out.term_index(term).unwrap_or(0)) as u32)
                    }
                    _ => Op::Load(self.clause_index(var, term)),
                };
                self.ops.push(op);
                1
            }
            Antecedent::Any(_) => {
                self.ops.push(Op::One);
                1
            }
            Antecedent::Not(inner) => {
                let d = self.emit(inner);
                self.ops.push(Op::Not);
                d
            }
            Antecedent::Hedge(h, inner) => {
                let d = self.emit(inner);
                self.ops.push(Op::Hedge(*h));
                d
            }
            Antecedent::And(items) | Antecedent::Or(items) => {
                let mut depth = 0;
                for (k, item) in items.iter().enumerate() {
                    depth = depth.max(k + self.emit(item));
                }
                let n = items.len() as u32;
                self.ops.push(if matches!(a, Antecedent::And(_)) {
                    Op::And(n)
                } else {
                    Op::Or(n)
                });
                depth.max(1)
            }
        }
    }

    /// False when `var` names a disabled input or output.
    fn is_enabled(&self, var: &str) -> bool {
        match self.input_index(var) {
            Some(i) => self.inputs[i].enabled,
            None => self
                .output_index(var)
                .is_none_or(|o| self.outputs[o].var.enabled),
        }
    }

    /// The system's name.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The system's description.
    #[must_use]
    pub fn description(&self) -> &str {
        &self.description
    }

    /// The operators.
    #[must_use]
    pub fn operators(&self) -> Operators {
        self.operators
    }

    /// The inputs, in argument order.
    #[must_use]
    pub fn inputs(&self) -> &[Variable] {
        &self.inputs
    }

    /// The outputs, in result order.
    #[must_use]
    pub fn outputs(&self) -> &[Output] {
        &self.outputs
    }

    /// Number of compiled rules (a 7x7 table counts 49).
    #[must_use]
    pub fn rule_count(&self) -> usize {
        self.rules.len()
    }

    /// Each rule in words with its origin in the ruleset, in evaluation order.
    pub fn rules(&self) -> impl Iterator<Item = (&RuleOrigin, &str)> {
        self.rules.iter().map(|r| (&r.origin, r.text.as_str()))
    }

    /// The structure of compiled rule `r`: for a plain conjunction its `(input, term)`
    /// clauses, and its `(output, term)` consequents.
    #[must_use]
    pub fn rule_shape(&self, r: usize) -> Option<RuleShape> {
        let rule = self.rules.get(r)?;
        let hot = rule.hot;
        let input_term = |flat: u32| {
            let flat = flat as usize;
            self.inputs
                .iter()
                .position(|v| flat >= v.offset && flat < v.offset + v.terms.len())
                .map(|i| (i, flat - self.inputs[i].offset))
        };
        let clauses = hot.conjunction.then(|| {
            self.clauses[hot.code.0 as usize..hot.code.1 as usize]
                .iter()
                .filter_map(|&k| input_term(k))
                .collect()
        });
        let consequents = self.consequents[hot.consequents.0 as usize..hot.consequents.1 as usize]
            .iter()
            .map(|&(o, t)| (o as usize, t as usize - self.outputs[o as usize].var.offset))
            .collect();
        Some(RuleShape {
            origin: rule.origin.clone(),
            text: rule.text.clone(),
            weight: hot.weight,
            clauses,
            consequents,
        })
    }

    /// Index of the input called `name`.
    #[must_use]
    pub fn input_index(&self, name: &str) -> Option<usize> {
        self.inputs.iter().position(|v| v.name == name)
    }

    /// Index of the output called `name`.
    #[must_use]
    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|v| v.var.name == name)
    }

    /// Buffers sized for this engine; evaluation through them allocates nothing.
    #[must_use]
    pub fn scratch(&self) -> Scratch {
        Scratch {
            memberships: vec![0.0; self.n_memberships],
            stack: Vec::with_capacity(self.max_stack),
            strengths: vec![0.0; self.rules.len()],
            activations: vec![0.0; self.rules.len()],
            term_activation: vec![0.0; self.n_output_terms],
            aggregate: vec![0.0; self.max_resolution],
            points: Vec::with_capacity(self.max_points),
            activated: Vec::with_capacity(self.max_activated),
            fired: Vec::with_capacity(self.consequents.len()),
            inputs: vec![0.0; self.inputs.len()],
            heap: Vec::with_capacity(self.rules.len()),
            previous: vec![f64::NAN; self.outputs.len()],
            values: vec![f64::NAN; self.outputs.len()],
            formula_stack: Vec::with_capacity(self.max_formula_depth),
            concluded: vec![0; self.outputs.len()],
        }
    }

    /// Evaluates the system: `inputs` in input order, results written to `outputs` in output
    /// order. Inputs outside their universe are clamped (unless the input's `lock_range` is
    /// false) and flagged in the status.
    ///
    /// # Errors
    /// A NaN input, wrong slice lengths, or an output with no rule fired and no default. The
    /// other outputs are still written when one output has no rule fired.
    pub fn evaluate(
        &self,
        inputs: &[f64],
        outputs: &mut [f64],
        scratch: &mut Scratch,
    ) -> Result<EvalStatus, EvalError> {
        let status = self.fire(inputs, scratch)?;
        if outputs.len() != self.outputs.len() {
            return Err(EvalError::Arity {
                what: "outputs",
                expected: self.outputs.len(),
                got: outputs.len(),
            });
        }
        let mut first_error = None;
        for (o, slot) in outputs.iter_mut().enumerate() {
            let out = &self.outputs[o];
            // fuzzylite never computes a disabled output: it keeps its initial NaN.
            if !out.var.enabled {
                scratch.values[o] = f64::NAN;
                *slot = f64::NAN;
                continue;
            }
            let value = match self.defuzzify(o, scratch) {
                Some(v) if v.is_nan() && !out.default.is_some_and(f64::is_nan) => {
                    first_error.get_or_insert_with(|| EvalError::EmptySet {
                        output: out.var.name.clone(),
                    });
                    v
                }
                Some(v) => v,
                None if out.lock_previous && !scratch.previous[o].is_nan() => scratch.previous[o],
                None => match out.default {
                    Some(d) => d,
                    None => {
                        first_error.get_or_insert_with(|| EvalError::NoRuleFired {
                            output: out.var.name.clone(),
                        });
                        f64::NAN
                    }
                },
            };
            let value = if out.lock_range {
                bound(value, out.var.universe)
            } else {
                value
            };
            if value.is_finite() {
                scratch.previous[o] = value;
            }
            scratch.values[o] = value;
            *slot = value;
        }
        match first_error {
            Some(e) => Err(e),
            None => Ok(status),
        }
    }

    /// Fuzzifies the inputs and fires every rule, without defuzzifying: the firing strengths
    /// and activations are then in [`Scratch::strengths`] and [`Scratch::activations`].
    ///
    /// # Errors
    /// A NaN input or a wrong number of inputs.
    pub fn fire_rules(
        &self,
        inputs: &[f64],
        scratch: &mut Scratch,
    ) -> Result<EvalStatus, EvalError> {
        self.fire(inputs, scratch)
    }

    /// Fuzzifies the inputs and fires every rule into `scratch`.
    fn fire(&self, inputs: &[f64], s: &mut Scratch) -> Result<EvalStatus, EvalError> {
        if inputs.len() != self.inputs.len() {
            return Err(EvalError::Arity {
                what: "inputs",
                expected: self.inputs.len(),
                got: inputs.len(),
            });
        }
        let mut status = EvalStatus::default();
        for (i, (var, &x)) in self.inputs.iter().zip(inputs).enumerate() {
            if x.is_nan() {
                return Err(EvalError::NanInput {
                    input: var.name.clone(),
                });
            }
            let xc = if var.lock_range {
                var.universe.clamp(x)
            } else {
                x
            };
            if xc != x {
                status.clamped |= 1 << i.min(63);
            }
            s.inputs[i] = xc;
        }
        // Every input is set before any is fuzzified: a Linear or Function input term reads
        // them all, as in fuzzylite.
        let Scratch {
            memberships,
            inputs: used,
            values,
            formula_stack,
            ..
        } = s;
        if self.inputs_read_inputs {
            for (var, &xc) in self.inputs.iter().zip(used.iter()) {
                for (k, t) in var.terms.iter().enumerate() {
                    memberships[var.offset + k] =
                        membership(t, xc, used, values, formula_stack, true);
                }
            }
        } else {
            // The common case (shapes only): the membership is the shape's, no dispatch.
            for (var, &xc) in self.inputs.iter().zip(used.iter()) {
                for (k, t) in var.terms.iter().enumerate() {
                    memberships[var.offset + k] = t.mf.eval_fuzzylite(xc);
                }
            }
        }
        s.term_activation.fill(0.0);
        s.fired.clear();
        s.concluded.fill(0);
        for (b, block) in self.blocks.iter().enumerate() {
            self.fire_block(b, block, s);
        }
        Ok(status)
    }

    /// The activation (firing strength times weight) of rule `r`, recorded in `s`.
    ///
    /// Inlined into each activation method's loop: it runs for every rule of every
    /// evaluation, and an out-of-line call per rule (with the stack machine inlined into it)
    /// doubled the park system's evaluation time (see docs/fuzzy-engine.md).
    #[inline(always)]
    fn activate(&self, r: usize, block: &Block, s: &mut Scratch) -> f64 {
        let rule = &self.hot[r];
        let (start, end) = (rule.code.0 as usize, rule.code.1 as usize);
        let strength = if rule.conjunction {
            let clauses = &self.clauses[start..end];
            let mut acc = s.memberships[clauses[0] as usize];
            if acc > 0.0 {
                for &k in &clauses[1..] {
                    let mu = s.memberships[k as usize];
                    if mu == 0.0 {
                        acc = 0.0;
                        break;
                    }
                    acc = block.and.apply(acc, mu);
                }
            }
            acc
        } else {
            self.run_program(&self.ops[start..end], block, s)
        };
        let activation = rule.weight * strength;
        s.strengths[r] = strength;
        s.activations[r] = activation;
        activation
    }

    /// Fires rule `r` with `activation`: each consequent joins its output's conclusions. A
    /// rule fires only when its activation is positive and not below the threshold
    /// (fuzzylite: not within its epsilon of 0).
    ///
    /// Only the test is inlined: most rules of a table do not fire, and the conclusion's
    /// work stays out of the rule loop.
    #[inline(always)]
    fn trigger(&self, r: usize, activation: f64, block: &Block, s: &mut Scratch) {
        let threshold = self.operators.activation_threshold;
        if activation > 0.0 && activation >= threshold {
            self.conclude(r, activation, block, s);
        }
    }

    /// Each consequent of rule `r`, fired with `activation`, joins its output's conclusions.
    #[inline(never)]
    fn conclude(&self, r: usize, activation: f64, block: &Block, s: &mut Scratch) {
        let rule = &self.hot[r];
        let range = rule.consequents.0 as usize..rule.consequents.1 as usize;
        // fuzzylite hedges the rule's degree itself: a hedged consequent's degree carries on
        // to the consequents after it.
        let mut degree = activation;
        for (&(o, t), &(h0, h1)) in self.consequents[range.clone()]
            .iter()
            .zip(&self.consequent_hedges[range])
        {
            for h in self.hedges[h0 as usize..h1 as usize].iter().rev() {
                degree = h.apply(degree);
            }
            let out = &self.outputs[o as usize];
            let k = &mut s.term_activation[t as usize];
            *k = out.aggregation.apply(*k, degree);
            s.concluded[o as usize] += 1;
            if out.keep_fired {
                s.fired.push(Fired {
                    output: o,
                    term: t - out.var.offset as u32,
                    degree,
                    implication: block.implication,
                });
            }
        }
    }

    /// Activates the rules of one block by its activation method (fuzzylite 6's `General`,
    /// `First`, `Last`, `Highest`, `Lowest`, `Proportional`, `Threshold`).
    fn fire_block(&self, _b: usize, block: &Block, s: &mut Scratch) {
        let (start, end) = (block.rules.0 as usize, block.rules.1 as usize);
        match block.activation {
            Activation::General => {
                for r in start..end {
                    let a = self.activate(r, block, s);
                    self.trigger(r, a, block, s);
                }
            }
            Activation::First { rules, threshold } | Activation::Last { rules, threshold } => {
                let mut fired = 0usize;
                let forward = matches!(block.activation, Activation::First { .. });
                for k in 0..end - start {
                    let r = if forward { start + k } else { end - 1 - k };
                    let a = self.activate(r, block, s);
                    if fired < rules && is_gt(a, 0.0) && is_ge(a, threshold) {
                        self.trigger(r, a, block, s);
                        fired += 1;
                    }
                }
            }
            Activation::Highest { rules } | Activation::Lowest { rules } => {
                let highest = matches!(block.activation, Activation::Highest { .. });
                // std::priority_queue as libstdc++ keeps it, so that ties pop in fuzzylite's
                // order: Highest pops the largest activation, Lowest the smallest.
                let mut heap = std::mem::take(&mut s.heap);
                heap.clear();
                for r in start..end {
                    let a = self.activate(r, block, s);
                    if is_gt(a, 0.0) {
                        heap_push(&mut heap, r as u32, &s.activations, highest);
                    }
                }
                let mut fired = 0usize;
                while !heap.is_empty() && fired < rules {
                    fired += 1;
                    let r = heap[0] as usize;
                    self.trigger(r, s.activations[r], block, s);
                    heap_pop(&mut heap, &s.activations, highest);
                }
                s.heap = heap;
            }
            Activation::Proportional => {
                let mut sum = 0.0;
                for r in start..end {
                    sum += self.activate(r, block, s);
                }
                for r in start..end {
                    let a = s.activations[r] / sum;
                    s.activations[r] = a;
                    self.trigger(r, a, block, s);
                }
            }
            Activation::Threshold { comparison, value } => {
                for r in start..end {
                    let a = self.activate(r, block, s);
                    if comparison.holds(a, value) {
                        self.trigger(r, a, block, s);
                    }
                }
            }
        }
    }

    /// Runs a postfix antecedent program on the memberships in `s`; its firing strength.
    /// Out of line so that the plain conjunctions' loop stays small.
    #[inline(never)]
    fn run_program(&self, ops: &[Op], block: &Block, s: &mut Scratch) -> f64 {
        let (and, or) = (block.and, block.or);
        s.stack.clear();
        for op in ops {
            match *op {
                Op::Load(idx) => s.stack.push(s.memberships[idx as usize]),
                Op::LoadOutput(idx) => s.stack.push(s.term_activation[idx as usize]),
                Op::One => s.stack.push(1.0),
                Op::Zero => s.stack.push(0.0),
                Op::Not => {
                    if let Some(top) = s.stack.last_mut() {
                        *top = 1.0 - *top;
                    }
                }
                Op::Hedge(h) => {
                    if let Some(top) = s.stack.last_mut() {
                        *top = h.apply(*top);
                    }
                }
                Op::And(n) | Op::Or(n) => {
                    let base = s.stack.len().saturating_sub(n as usize);
                    let mut acc = s.stack.get(base).copied().unwrap_or(0.0);
                    for &v in &s.stack[(base + 1).min(s.stack.len())..] {
                        acc = if matches!(op, Op::And(_)) {
                            and.apply(acc, v)
                        } else {
                            or.apply(acc, v)
                        };
                    }
                    s.stack.truncate(base);
                    s.stack.push(acc);
                }
            }
        }
        s.stack.last().copied().unwrap_or(0.0)
    }

    /// Where output `o`'s integral defuzzifier samples its set.
    fn samples(&self, o: usize) -> Samples {
        let out = &self.outputs[o];
        let u = out.var.universe;
        let resolution = out.defuzzifier.resolution().unwrap_or(EXPLAIN_SAMPLES);
        match out.semantics {
            crate::system::Semantics::Matlab => Samples {
                min: u.min,
                dx: u.width() / (MATLAB_POINTS - 1) as f64,
                offset: 0.0,
                n: MATLAB_POINTS,
                matlab: true,
                max: u.max,
            },
            _ => Samples {
                min: u.min,
                dx: u.width() / resolution as f64,
                offset: 0.5,
                n: resolution,
                matlab: false,
                max: u.max,
            },
        }
    }

    /// Fills `s.aggregate[..grid.n]` with output `o`'s aggregated set at the sample points.
    fn aggregate(&self, o: usize, grid: Samples, s: &mut Scratch) {
        let out = &self.outputs[o];
        let Scratch {
            aggregate,
            term_activation,
            fired,
            inputs,
            values,
            formula_stack,
            ..
        } = s;
        let buf = &mut aggregate[..grid.n];
        buf.fill(0.0);
        let agg = out.aggregation;
        let fuzzylite = out.semantics == Semantics::Fuzzylite;
        let view = ScratchView {
            term_activation,
            fired,
        };
        self.for_each_activated_view(o, &view, |k, activation, imp| {
            let term = &out.var.terms[k];
            // Only the samples inside the term's support can change the aggregate: an
            // implication maps membership 0 to 0 and every aggregation keeps a 0 out.
            // (An activation above 1, from an unbounded OR, can break that: the Einstein
            // product of 0 and 2 is 0/0. Such terms are sampled everywhere.)
            let support = term.support.filter(|_| imp.apply(activation, 0.0) == 0.0);
            let (lo, hi) = match support {
                Some((a, b)) => {
                    let lo = ((a - grid.min) / grid.dx - grid.offset).ceil().max(0.0);
                    let hi = ((b - grid.min) / grid.dx - grid.offset)
                        .floor()
                        .min(grid.n as f64 - 1.0);
                    if hi < lo {
                        return;
                    }
                    (lo as usize, hi as usize)
                }
                None => (0, grid.n - 1),
            };
            for (i, slot) in buf.iter_mut().enumerate().take(hi + 1).skip(lo) {
                let x = grid.x(i);
                let mu = membership(term, x, inputs, values, formula_stack, fuzzylite);
                *slot = agg.apply(*slot, imp.apply(activation, mu));
            }
        });
    }

    /// Calls `f(term, activation, implication)` for every activated term of output `o`: once
    /// per term with its aggregated activation when aggregation is Maximum and one monotone
    /// implication serves every block (max_r imp(a_r, mu) = imp(max_r a_r, mu)), else once
    /// per fired conclusion, in firing order.
    fn for_each_activated_view(
        &self,
        o: usize,
        s: &ScratchView<'_>,
        mut f: impl FnMut(usize, f64, Implication),
    ) {
        let out = &self.outputs[o];
        match self.one_monotone_implication {
            Some(imp) if out.aggregation == Aggregation::Maximum => {
                for k in 0..out.var.terms.len() {
                    let a = s.term_activation[out.var.offset + k];
                    if a > 0.0 {
                        f(k, a, imp);
                    }
                }
            }
            _ => {
                for c in s.fired.iter().filter(|c| c.output as usize == o) {
                    f(c.term as usize, c.degree, c.implication);
                }
            }
        }
    }

    /// The crisp value of output `o` from the fired rules in `s`, before `lock_range`;
    /// `None` when no rule concluding it fired; NaN when rules fired but the defuzzifier
    /// found nothing (an aggregated set that is zero at every sample, as fuzzylite gives).
    fn defuzzify(&self, o: usize, s: &mut Scratch) -> Option<f64> {
        let out = &self.outputs[o];
        if s.concluded[o] == 0 {
            return None;
        }
        match out.defuzzifier {
            Defuzzifier::WeightedAverage | Defuzzifier::WeightedSum if out.per_rule => {
                Some(self.weighted_per_rule(o, s))
            }
            Defuzzifier::WeightedAverage | Defuzzifier::WeightedSum => {
                let acts = &s.term_activation[out.var.offset..out.var.offset + out.var.terms.len()];
                let (mut num, mut den) = (0.0, 0.0);
                for (t, &k) in out.var.terms.iter().zip(acts) {
                    num += t.peak * k;
                    den += k;
                }
                if den <= 0.0 {
                    None
                } else if matches!(out.defuzzifier, Defuzzifier::WeightedAverage) {
                    Some(num / den)
                } else {
                    Some(num)
                }
            }
            d => {
                let exact = out.semantics == Semantics::Exact
                    && matches!(
                        d,
                        Defuzzifier::Centroid { .. } | Defuzzifier::Bisector { .. }
                    );
                let value = if exact {
                    self.exact_defuzzify(o, s)
                } else {
                    let grid = self.samples(o);
                    self.aggregate(o, grid, s);
                    integral_defuzzify(d, &s.aggregate[..grid.n], grid, out.semantics)
                };
                Some(value.unwrap_or(f64::NAN))
            }
        }
    }

    /// fuzzylite 6's WeightedAverage and WeightedSum over output `o`'s fired conclusions: z
    /// the inverse of a monotonic term at w (Tsukamoto), the value of a Constant, Linear or
    /// Function term, the membership at w of any other; under
    /// [`Weighting::TakagiSugeno`] no term is inverted.
    fn weighted_per_rule(&self, o: usize, s: &mut Scratch) -> f64 {
        let out = &self.outputs[o];
        let u = out.var.universe;
        let Scratch {
            fired,
            inputs,
            values,
            formula_stack,
            ..
        } = s;
        let mut fired = fired.iter().filter(|c| c.output as usize == o);
        // fuzzylite 6 infers the type of `Automatic` from its Activated term, which is never
        // a Constant, Linear or Function: it always takes the Tsukamoto path, where a term
        // that is not monotonic gives its value (or membership) at w.
        let sugeno = matches!(out.weighting, Weighting::TakagiSugeno);
        let (mut sum, mut weights) = (0.0, 0.0);
        for c in fired.by_ref() {
            let term = &out.var.terms[c.term as usize];
            let mf = &term.mf;
            let w = c.degree;
            let z = if let Some(f) = &term.formula {
                f.eval(w, inputs, values, formula_stack)
            } else if sugeno || !mf.is_monotonic() {
                mf.value_at(w, inputs)
            } else {
                mf.tsukamoto(w, u.min, u.max)
            };
            sum += w * z;
            weights += w;
        }
        if matches!(out.defuzzifier, Defuzzifier::WeightedAverage) {
            sum / weights
        } else {
            sum
        }
    }

    /// Everything an evaluation computes, for a person asking why an output is what it is.
    ///
    /// # Errors
    /// As for [`Engine::evaluate`], except that outputs with no rule fired are reported as `None`
    /// values instead of an error.
    pub fn explain(&self, inputs: &[f64]) -> Result<Explanation, EvalError> {
        let mut s = self.scratch();
        let status = self.fire(inputs, &mut s)?;
        let explained_inputs = self
            .inputs
            .iter()
            .enumerate()
            .map(|(i, var)| InputExplanation {
                name: var.name.clone(),
                value: inputs[i],
                used: if var.lock_range {
                    var.universe.clamp(inputs[i])
                } else {
                    inputs[i]
                },
                clamped: status.was_clamped(i),
                memberships: var
                    .terms
                    .iter()
                    .enumerate()
                    .map(|(k, t)| (t.name.clone(), s.memberships[var.offset + k]))
                    .collect(),
            })
            .collect();
        let rules = self
            .rules
            .iter()
            .zip(&s.activations)
            .map(|(r, &a)| RuleFiring {
                origin: r.origin.clone(),
                text: r.text.clone(),
                weight: r.hot.weight,
                activation: a,
            })
            .collect();
        let mut outputs = Vec::new();
        for (o, out) in self.outputs.iter().enumerate() {
            let value = self
                .defuzzify(o, &mut s)
                .or(out.default)
                .filter(|_| out.var.enabled)
                .map(|v| {
                    if out.lock_range {
                        bound(v, out.var.universe)
                    } else {
                        v
                    }
                });
            let grid = self.samples(o);
            let mut scratch = s.clone();
            scratch
                .aggregate
                .resize(grid.n.max(scratch.aggregate.len()), 0.0);
            self.aggregate(o, grid, &mut scratch);
            outputs.push(OutputExplanation {
                name: out.var.name.clone(),
                value,
                term_activations: out
                    .var
                    .terms
                    .iter()
                    .enumerate()
                    .map(|(k, t)| (t.name.clone(), s.term_activation[out.var.offset + k]))
                    .collect(),
                aggregated: scratch.aggregate[..grid.n]
                    .iter()
                    .enumerate()
                    .map(|(i, &mu)| (grid.x(i), mu))
                    .collect(),
            });
        }
        Ok(Explanation {
            inputs: explained_inputs,
            rules,
            outputs,
        })
    }
}

fn compile_variable(
    name: &str,
    unit: &str,
    universe: Universe,
    terms: &[crate::system::Term],
    offset: usize,
    names: (&[&str], &[&str]),
) -> Variable {
    Variable {
        name: name.to_string(),
        unit: unit.to_string(),
        universe,
        terms: terms
            .iter()
            .map(|t| CompiledTerm {
                name: t.name.clone(),
                mf: t.mf.clone(),
                peak: t.mf.peak(universe.min, universe.max),
                support: t.mf.support(),
                breakpoints: {
                    let mut b = t.mf.breakpoints().unwrap_or_else(|| {
                        t.mf.support()
                            .map(|(a, b)| vec![a, b])
                            .unwrap_or_default()
                            .into_iter()
                            .filter(|x| x.is_finite())
                            .collect()
                    });
                    b.sort_by(f64::total_cmp);
                    b
                },
                // Validated: a formula that does not compile never gets here.
                formula: match &t.mf {
                    MembershipFunction::Function { formula } => {
                        crate::formula::Formula::compile(formula, names.0, names.1).ok()
                    }
                    _ => None,
                },
            })
            .collect(),
        lock_range: true,
        enabled: true,
        offset,
    }
}

/// The sample points of an integral defuzzifier: `x_i = min + (i + offset) dx`, `i < n`.
#[derive(Debug, Clone, Copy)]
struct Samples {
    min: f64,
    dx: f64,
    offset: f64,
    n: usize,
    matlab: bool,
    /// The universe's end (fuzzylite's Bisector starts its right front there).
    max: f64,
}

impl Samples {
    #[inline]
    fn x(&self, i: usize) -> f64 {
        self.min + (i as f64 + self.offset) * self.dx
    }
}

/// The parts of the scratch that activation enumeration reads, borrowed apart from the rest.
struct ScratchView<'a> {
    term_activation: &'a [f64],
    fired: &'a [Fired],
}

/// The membership of `term` at `x` as fuzzylite reads it (`fuzzylite`: its tolerant
/// Rectangle edges): a Function term's formula at x and the current variable values, a
/// Linear term's plane at the inputs, else the shape's membership.
#[inline]
fn membership(
    term: &CompiledTerm,
    x: f64,
    inputs: &[f64],
    values: &[f64],
    stack: &mut Vec<f64>,
    fuzzylite: bool,
) -> f64 {
    match (&term.formula, &term.mf) {
        (Some(f), _) => f.eval(x, inputs, values, stack),
        (None, MembershipFunction::Linear { .. }) => term.mf.value_at(x, inputs),
        _ if fuzzylite => term.mf.eval_fuzzylite(x),
        _ => term.mf.eval(x),
    }
}

/// fuzzylite's `Op::bound`: `x` limited to the universe, with its tolerance.
fn bound(x: f64, u: Universe) -> f64 {
    if is_gt(x, u.max) {
        u.max
    } else if is_lt(x, u.min) {
        u.min
    } else {
        x
    }
}

/// libstdc++'s `std::push_heap` of rule `r` (by activation; a max-heap when `highest`).
fn heap_push(heap: &mut Vec<u32>, r: u32, key: &[f64], highest: bool) {
    let less = |a: u32, b: u32| {
        let (x, y) = (key[a as usize], key[b as usize]);
        if highest {
            x < y
        } else {
            x > y
        }
    };
    heap.push(r);
    let mut hole = heap.len() - 1;
    while hole > 0 {
        let parent = (hole - 1) / 2;
        if !less(heap[parent], r) {
            break;
        }
        heap[hole] = heap[parent];
        hole = parent;
    }
    heap[hole] = r;
}

/// libstdc++'s `std::pop_heap` then `pop_back`.
fn heap_pop(heap: &mut Vec<u32>, key: &[f64], highest: bool) {
    let less = |a: u32, b: u32| {
        let (x, y) = (key[a as usize], key[b as usize]);
        if highest {
            x < y
        } else {
            x > y
        }
    };
    let len = heap.len();
    if len > 1 {
        let last = len - 1;
        let value = heap[last];
        heap[last] = heap[0];
        // __adjust_heap(first, 0, last, value)
        let n = last;
        let mut hole = 0usize;
        let mut child = 0usize;
        while child < n.saturating_sub(1) / 2 {
            child = 2 * (child + 1);
            if less(heap[child], heap[child - 1]) {
                child -= 1;
            }
            heap[hole] = heap[child];
            hole = child;
        }
        if n & 1 == 0 && n >= 2 && child == (n - 2) / 2 {
            child = 2 * (child + 1);
            heap[hole] = heap[child - 1];
            hole = child - 1;
        }
        // __push_heap(first, hole, 0, value)
        while hole > 0 {
            let parent = (hole - 1) / 2;
            if !less(heap[parent], value) {
                break;
            }
            heap[hole] = heap[parent];
            hole = parent;
        }
        heap[hole] = value;
    }
    heap.pop();
}

/// Defuzzifies a sampled set `y` at the points of `grid`; `None` when the set is empty.
fn integral_defuzzify(
    d: Defuzzifier,
    y: &[f64],
    grid: Samples,
    semantics: Semantics,
) -> Option<f64> {
    let n = y.len();
    let x = |i: usize| grid.x(i);
    match d {
        Defuzzifier::Centroid { .. } => {
            let (mut num, mut den) = (0.0, 0.0);
            for (i, &mu) in y.iter().enumerate() {
                num += x(i) * mu;
                den += mu;
            }
            if grid.matlab {
                (den > 0.0).then(|| num / den)
            } else {
                // fuzzylite divides whatever the area: a set made negative by a Linear or
                // Function term has a centroid too (and a zero area with a moment gives
                // an infinity that lock-range bounds). A fired set whose samples are all 0
                // is 0 / 0, NaN, as fuzzylite gives it (an EmptySet error unless the
                // declared default is NaN), not the default.
                Some(num / den)
            }
        }
        Defuzzifier::Bisector { .. } if grid.matlab => {
            // defuzz.m: the first point where the running sum reaches half the total.
            let total: f64 = y.iter().sum();
            if total <= 0.0 {
                return None;
            }
            let mut run = 0.0;
            for (i, &mu) in y.iter().enumerate() {
                run += mu;
                if run >= 0.5 * total {
                    return Some(x(i));
                }
            }
            Some(x(n - 1))
        }
        Defuzzifier::Bisector { .. } => {
            // fuzzylite's two-ended sweep, then an inverse-weighted average of the two fronts.
            let (mut left, mut right) = (0usize, 0usize);
            let (mut left_area, mut right_area) = (0.0f64, 0.0f64);
            // The fronts start at the universe's ends, as in fuzzylite: a front that never
            // moves weighs its end.
            let (mut x_left, mut x_right) = (grid.min, grid.max);
            for _ in 0..n {
                if is_le(left_area, right_area) {
                    x_left = x(left);
                    left_area += y[left];
                    left += 1;
                } else {
                    x_right = grid.max - (right as f64 + 0.5) * grid.dx;
                    right_area += y[n - 1 - right];
                    right += 1;
                }
            }
            // Divided whatever the area, as fuzzylite does (see Centroid).
            let total = left_area + right_area;
            Some((left_area * x_right + right_area * x_left) / total)
        }
        Defuzzifier::SmallestOfMaximum { .. } if semantics != Semantics::Matlab => {
            // fuzzylite 6: a later sample replaces the maximum only when it is higher by
            // more than its tolerance, so ties within 1e-6 go to the first.
            let (mut ymax, mut best) = (-1.0, grid.min);
            for (i, &mu) in y.iter().enumerate() {
                if is_gt(mu, ymax) {
                    ymax = mu;
                    best = x(i);
                }
            }
            // An all-zero set still has a first sample, as in fuzzylite.
            Some(best)
        }
        Defuzzifier::LargestOfMaximum { .. } if semantics != Semantics::Matlab => {
            // fuzzylite 6: any sample not below the running maximum by its tolerance takes
            // over (and becomes the maximum), so ties within 1e-6 go to the last.
            let (mut ymax, mut best) = (-1.0, grid.max);
            for (i, &mu) in y.iter().enumerate() {
                if is_ge(mu, ymax) {
                    ymax = mu;
                    best = x(i);
                }
            }
            Some(best)
        }
        Defuzzifier::MeanOfMaximum { .. } if semantics != Semantics::Matlab => {
            // fuzzylite 6: the middle of the first plateau of maximal samples.
            // Its plateau starts as the whole universe (a set of NaN never moves it).
            let (mut ymax, mut small, mut large) = (-1.0, grid.min, grid.max);
            let mut plateau = false;
            for (i, &mu) in y.iter().enumerate() {
                if is_gt(mu, ymax) {
                    ymax = mu;
                    small = x(i);
                    large = x(i);
                    plateau = true;
                } else if is_eq(mu, ymax) && plateau {
                    large = x(i);
                } else if is_lt(mu, ymax) {
                    plateau = false;
                }
            }
            Some(0.5 * (large + small))
        }
        Defuzzifier::MeanOfMaximum { .. }
        | Defuzzifier::SmallestOfMaximum { .. }
        | Defuzzifier::LargestOfMaximum { .. } => {
            let ymax = y.iter().copied().fold(0.0, f64::max);
            if ymax <= 0.0 {
                return None;
            }
            let (mut first, mut last, mut sum, mut count) = (None, 0, 0.0, 0usize);
            let (mut smallest_abs, mut largest_abs) = (f64::INFINITY, -1.0f64);
            let (mut x_small, mut x_large) = (0.0, 0.0);
            for (i, &mu) in y.iter().enumerate() {
                if (mu - ymax).abs() <= MAX_TOLERANCE {
                    first.get_or_insert(i);
                    last = i;
                    sum += x(i);
                    count += 1;
                    if x(i).abs() < smallest_abs {
                        smallest_abs = x(i).abs();
                        x_small = x(i);
                    }
                    if x(i).abs() > largest_abs {
                        largest_abs = x(i).abs();
                        x_large = x(i);
                    }
                }
            }
            match d {
                Defuzzifier::SmallestOfMaximum { .. } if grid.matlab => Some(x_small),
                Defuzzifier::LargestOfMaximum { .. } if grid.matlab => Some(x_large),
                Defuzzifier::SmallestOfMaximum { .. } => first.map(x),
                Defuzzifier::LargestOfMaximum { .. } => Some(x(last)),
                _ => Some(sum / count as f64),
            }
        }
        Defuzzifier::WeightedAverage | Defuzzifier::WeightedSum => None,
    }
}

/// The structure of one compiled rule, for analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct RuleShape {
    /// Where it is in the ruleset.
    pub origin: RuleOrigin,
    /// The rule in words.
    pub text: String,
    /// Its weight.
    pub weight: f64,
    /// `(input, term)` clauses when the antecedent is a plain conjunction of `Is` clauses.
    pub clauses: Option<Vec<(usize, usize)>>,
    /// `(output, term)` consequents.
    pub consequents: Vec<(usize, usize)>,
}

/// The fuzzification of one input.
#[derive(Debug, Clone, PartialEq)]
pub struct InputExplanation {
    /// Input name.
    pub name: String,
    /// The value given.
    pub value: f64,
    /// The value used (clamped to the universe).
    pub used: f64,
    /// Whether it was clamped.
    pub clamped: bool,
    /// Membership in each term.
    pub memberships: Vec<(String, f64)>,
}

/// How strongly one rule fired.
#[derive(Debug, Clone, PartialEq)]
pub struct RuleFiring {
    /// Where it is in the ruleset.
    pub origin: RuleOrigin,
    /// The rule in words.
    pub text: String,
    /// Its weight.
    pub weight: f64,
    /// Firing strength times weight.
    pub activation: f64,
}

/// The aggregated set and value of one output.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputExplanation {
    /// Output name.
    pub name: String,
    /// The crisp value, `None` when no rule fired and there is no default.
    pub value: Option<f64>,
    /// Aggregated activation of each term (the K_i of eq 3-5).
    pub term_activations: Vec<(String, f64)>,
    /// The aggregated set at the defuzzifier's sample points, `(x, mu)`.
    pub aggregated: Vec<(f64, f64)>,
}

/// The whole inference for one input vector.
#[derive(Debug, Clone, PartialEq)]
pub struct Explanation {
    /// Per input.
    pub inputs: Vec<InputExplanation>,
    /// Per compiled rule, in order.
    pub rules: Vec<RuleFiring>,
    /// Per output.
    pub outputs: Vec<OutputExplanation>,
}

impl std::fmt::Display for Explanation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for i in &self.inputs {
            write!(f, "{} = {}", i.name, i.value)?;
            if i.clamped {
                write!(f, " (clamped to {})", i.used)?;
            }
            let ms: Vec<String> = i
                .memberships
                .iter()
                .filter(|(_, m)| *m > 0.0)
                .map(|(t, m)| format!("{t} {m:.4}"))
                .collect();
            writeln!(f, ": {}", ms.join(", "))?;
        }
        writeln!(f, "rules fired:")?;
        for r in self.rules.iter().filter(|r| r.activation > 0.0) {
            writeln!(f, "  {:.4}  {}  [{}]", r.activation, r.text, r.origin)?;
        }
        for o in &self.outputs {
            let ks: Vec<String> = o
                .term_activations
                .iter()
                .filter(|(_, k)| *k > 0.0)
                .map(|(t, k)| format!("{t} {k:.4}"))
                .collect();
            match o.value {
                Some(v) => writeln!(f, "{} = {v:.6}  (terms: {})", o.name, ks.join(", "))?,
                None => writeln!(f, "{} = none: no rule fired", o.name)?,
            }
        }
        Ok(())
    }
}
