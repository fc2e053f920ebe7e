//! The compiled engine: rules as index arrays, evaluation without allocation.
//!
//! Mamdani inference (Mamdani and Assilian, 1975): fuzzify each input over its terms, fire each
//! rule (t-norm for AND, s-norm for OR, 1 - mu for NOT, times the rule weight), imply each
//! consequent term, aggregate per output, defuzzify.

use crate::error::EvalError;
use crate::membership::MembershipFunction;
use crate::operators::{Aggregation, Operators};
use crate::system::{Antecedent, Defuzzifier, RuleItem, System, Universe, EMPTY_CELL};

/// fuzzylite's tolerance when comparing sampled memberships for the maxima defuzzifiers.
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
}

impl std::fmt::Display for RuleOrigin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::TableCell { item, row, column } => {
                write!(f, "rules[{item}].cells[{row}][{column}]")
            }
            Self::ListRule { item } => write!(f, "rules[{item}]"),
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
    n_memberships: usize,
    n_output_terms: usize,
    max_stack: usize,
    max_resolution: usize,
    /// Capacity of the exact integration's breakpoint buffer.
    max_points: usize,
    max_activated: usize,
    all_maximum: bool,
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
    /// `(term index in its output, activation)` of the terms the rules concluded.
    activated: Vec<(usize, f64)>,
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
        let mut offset = 0;
        let inputs: Vec<Variable> = system
            .inputs
            .iter()
            .map(|v| {
                let var = compile_variable(&v.name, &v.unit, v.universe, &v.terms, offset);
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
                let var = compile_variable(&v.name, &v.unit, v.universe, &v.terms, offset);
                offset += var.terms.len();
                Output {
                    var,
                    defuzzifier: v.defuzzifier,
                    default: v.default,
                    semantics: v.semantics,
                    lock_range: v.lock_range,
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
            n_memberships,
            n_output_terms,
            max_stack: 1,
            max_resolution: 0,
            max_points: 0,
            max_activated: 0,
            all_maximum: system.operators.aggregation == Aggregation::Maximum,
        };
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
                            engine.push_rule(&antecedent, &then, t.weight, origin);
                        }
                    }
                }
                RuleItem::Rule(r) => {
                    engine.push_rule(
                        &r.antecedent,
                        &r.then,
                        r.weight,
                        RuleOrigin::ListRule { item },
                    );
                }
            }
        }
        // Activated terms: one per term (Maximum) or one per fired consequent.
        engine.max_activated = engine.consequents.len().max(n_output_terms).max(1);
        engine
    }

    fn push_rule(
        &mut self,
        antecedent: &Antecedent,
        then: &[(String, String)],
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
        for (out, term) in then {
            let Some(o) = self.output_index(out) else {
                continue;
            };
            let Some(t) = self.outputs[o].var.term_index(term) else {
                continue;
            };
            self.consequents
                .push((o as u32, (self.outputs[o].var.offset + t) as u32));
        }
        let consequents = (cstart, self.consequents.len() as u32);
        let text = format!(
            "if {} then {}",
            antecedent.describe(),
            then.iter()
                .map(|(o, t)| format!("{o} is {t}"))
                .collect::<Vec<_>>()
                .join(" and ")
        );
        let hot = HotRule {
            code,
            conjunction,
            consequents,
            weight,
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
    fn plain_conjunction(&self, a: &Antecedent) -> Option<Vec<u32>> {
        let clause = |a: &Antecedent| match a {
            Antecedent::Is(v, t) if self.input_index(v).is_some() => Some(self.clause_index(v, t)),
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
        }
    }

    /// Evaluates the system: `inputs` in input order, results written to `outputs` in output
    /// order. Inputs outside their universe are clamped and flagged in the status.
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
            match self.defuzzify(o, scratch) {
                Some(v) => *slot = v,
                None => match self.outputs[o].default {
                    Some(d) => *slot = d,
                    None => {
                        *slot = f64::NAN;
                        first_error.get_or_insert_with(|| EvalError::NoRuleFired {
                            output: self.outputs[o].var.name.clone(),
                        });
                    }
                },
            }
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
            let xc = var.universe.clamp(x);
            if xc != x {
                status.clamped |= 1 << i.min(63);
            }
            for (k, t) in var.terms.iter().enumerate() {
                s.memberships[var.offset + k] = t.mf.eval(xc);
            }
        }
        s.term_activation.fill(0.0);
        let (and, agg) = (self.operators.and, self.operators.aggregation);
        for (r, rule) in self.hot.iter().enumerate() {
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
                        acc = and.apply(acc, mu);
                    }
                }
                acc
            } else {
                self.run_program(&self.ops[start..end], s)
            };
            let activation = strength * rule.weight;
            s.strengths[r] = strength;
            s.activations[r] = activation;
            // fuzzylite triggers a rule only above its machine epsilon; the default is 0.
            if activation > self.operators.activation_threshold {
                for &(_, t) in
                    &self.consequents[rule.consequents.0 as usize..rule.consequents.1 as usize]
                {
                    let k = &mut s.term_activation[t as usize];
                    *k = agg.apply(*k, activation);
                }
            }
        }
        Ok(status)
    }

    /// Runs a postfix antecedent program on the memberships in `s`; its firing strength.
    fn run_program(&self, ops: &[Op], s: &mut Scratch) -> f64 {
        let (and, or) = (self.operators.and, self.operators.or);
        s.stack.clear();
        for op in ops {
            match *op {
                Op::Load(idx) => s.stack.push(s.memberships[idx as usize]),
                Op::LoadOutput(idx) => s.stack.push(s.term_activation[idx as usize]),
                Op::One => s.stack.push(1.0),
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
            },
            _ => Samples {
                min: u.min,
                dx: u.width() / resolution as f64,
                offset: 0.5,
                n: resolution,
                matlab: false,
            },
        }
    }

    /// Fills `s.aggregate[..grid.n]` with output `o`'s aggregated set at the sample points.
    fn aggregate(&self, o: usize, grid: Samples, s: &mut Scratch) {
        let out = &self.outputs[o];
        let Scratch {
            aggregate,
            term_activation,
            activations,
            ..
        } = s;
        let buf = &mut aggregate[..grid.n];
        buf.fill(0.0);
        let imp = self.operators.implication;
        let agg = self.operators.aggregation;
        let view = ScratchView {
            term_activation,
            activations,
        };
        self.for_each_activated_view(o, &view, |k, activation| {
            let term = &out.var.terms[k];
            // Only the samples inside the term's support can change the aggregate.
            let (lo, hi) = match term.support {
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
                *slot = agg.apply(*slot, imp.apply(activation, term.mf.eval(grid.x(i))));
            }
        });
    }

    /// Calls `f(term, activation)` for every activated term of output `o`: once per term with
    /// its aggregated activation when aggregation is Maximum (max_r imp(a_r, mu) =
    /// imp(max_r a_r, mu)), else once per fired rule consequent.
    fn for_each_activated_view(
        &self,
        o: usize,
        s: &ScratchView<'_>,
        mut f: impl FnMut(usize, f64),
    ) {
        let out = &self.outputs[o];
        if self.all_maximum {
            for k in 0..out.var.terms.len() {
                let a = s.term_activation[out.var.offset + k];
                if a > 0.0 {
                    f(k, a);
                }
            }
        } else {
            for (rule, &a) in self.hot.iter().zip(s.activations.iter()) {
                if a <= self.operators.activation_threshold {
                    continue;
                }
                for &(co, t) in
                    &self.consequents[rule.consequents.0 as usize..rule.consequents.1 as usize]
                {
                    if co as usize == o {
                        f(t as usize - out.var.offset, a);
                    }
                }
            }
        }
    }

    /// The crisp value of output `o` from the fired rules in `s`; `None` when no rule fired.
    fn defuzzify(&self, o: usize, s: &mut Scratch) -> Option<f64> {
        let out = &self.outputs[o];
        let acts = &s.term_activation[out.var.offset..out.var.offset + out.var.terms.len()];
        let value = match out.defuzzifier {
            Defuzzifier::WeightedAverage | Defuzzifier::WeightedSum => {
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
                if acts.iter().all(|&k| k <= 0.0) {
                    return None;
                }
                let exact = out.semantics == crate::system::Semantics::Exact
                    && matches!(
                        d,
                        Defuzzifier::Centroid { .. } | Defuzzifier::Bisector { .. }
                    );
                if exact {
                    self.exact_defuzzify(o, s)
                } else {
                    let grid = self.samples(o);
                    self.aggregate(o, grid, s);
                    integral_defuzzify(d, &s.aggregate[..grid.n], grid)
                }
            }
        };
        if out.lock_range {
            value.map(|v| out.var.universe.clamp(v))
        } else {
            value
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
                used: var.universe.clamp(inputs[i]),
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
            let value = self.defuzzify(o, &mut s).or(out.default);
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
            })
            .collect(),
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
    activations: &'a [f64],
}

/// Defuzzifies a sampled set `y` at the points of `grid`; `None` when the set is empty.
fn integral_defuzzify(d: Defuzzifier, y: &[f64], grid: Samples) -> Option<f64> {
    let n = y.len();
    let x = |i: usize| grid.x(i);
    match d {
        Defuzzifier::Centroid { .. } => {
            let (mut num, mut den) = (0.0, 0.0);
            for (i, &mu) in y.iter().enumerate() {
                num += x(i) * mu;
                den += mu;
            }
            (den > 0.0).then(|| num / den)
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
            let (mut x_left, mut x_right) = (grid.x(0), grid.x(n - 1));
            for _ in 0..n {
                if left_area <= right_area || (left_area - right_area).abs() < 1e-6 {
                    x_left = x(left);
                    left_area += y[left];
                    left += 1;
                } else {
                    x_right = x(n - 1 - right);
                    right_area += y[n - 1 - right];
                    right += 1;
                }
            }
            let total = left_area + right_area;
            (total > 0.0).then(|| (left_area * x_right + right_area * x_left) / total)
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
