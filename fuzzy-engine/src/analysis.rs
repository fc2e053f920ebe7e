//! Formal properties of a rule base: what it guarantees before it drives.
//!
//! - **Coverage**: every input point fires some rule with at least a threshold strength.
//! - **Consistency**: no two rules share an antecedent but conclude differently.
//! - **Continuity**: neighbouring cells of a rule table differ by at most one output term.
//! - **Completeness**: every table cell filled, every term used.
//! - **Monotonicity**: of each table's consequents along rows and columns, and of the evaluated
//!   surface along each input.
//! - **Symmetry**: whether the system is odd, output(-x) = -output(x).
//! - **Gain bounds**: the largest slope of each output along each input, and the output range
//!   actually reached.
//!
//! Surfaces are checked on grids; coverage is checked, for piecewise-linear inputs, on the grid of
//! every breakpoint and crossing of the terms, with the level crossings along its grid lines (where
//! the strength of a Minimum-AND rule base has its minima), and on a dense grid besides.

use std::fmt;

use crate::engine::{Engine, RuleOrigin};
use crate::error::EvalError;
use crate::span::Seg;
use crate::surface::{fmt_num, grid};
use crate::system::{Promises, RuleItem, System, EMPTY_CELL};
use crate::Loaded;

pub mod weighted;

/// Grid sizes and tolerances of an analysis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Points per axis of the dense grids for two inputs (fewer per axis for more inputs, the
    /// same total).
    pub grid: usize,
    /// Differences at or below this count as zero (relative to the output range for surfaces).
    pub tolerance: f64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            grid: 101,
            tolerance: 1e-9,
        }
    }
}

/// The worst-covered input point.
#[derive(Debug, Clone, PartialEq)]
pub struct Coverage {
    /// The strength every point must reach.
    pub threshold: f64,
    /// The smallest of the points' largest rule strengths.
    pub worst_strength: f64,
    /// Where it occurs.
    pub worst_point: Vec<f64>,
    /// How it was computed.
    pub method: String,
}

/// Two rules with the same antecedent and different consequents.
#[derive(Debug, Clone, PartialEq)]
pub struct Conflict {
    /// The antecedent in words.
    pub antecedent: String,
    /// The first rule, its consequents in words and its weight.
    pub first: (RuleOrigin, String, f64),
    /// The second rule, likewise.
    pub second: (RuleOrigin, String, f64),
}

/// Neighbouring table cells whose output terms are more than one term apart.
#[derive(Debug, Clone, PartialEq)]
pub struct Jump {
    /// Index of the table in `rules`.
    pub table: usize,
    /// `(row, column)` of the first cell and its term.
    pub from: (String, String, String),
    /// `(row, column)` of its neighbour and its term.
    pub to: (String, String, String),
    /// How many output terms apart they are.
    pub steps: usize,
}

/// Something a complete rule base would have.
#[derive(Debug, Clone, PartialEq)]
pub enum Gap {
    /// A table cell written `"-"`.
    EmptyCell {
        /// Index of the table in `rules`.
        table: usize,
        /// Row label.
        row: String,
        /// Column label.
        column: String,
    },
    /// An input term no rule mentions.
    UnusedInputTerm {
        /// Input name.
        input: String,
        /// Term name.
        term: String,
    },
    /// An output term no rule concludes.
    UnusedOutputTerm {
        /// Output name.
        output: String,
        /// Term name.
        term: String,
    },
}

/// The direction of a sequence or a surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Never decreases (and somewhere increases).
    Increasing,
    /// Never increases (and somewhere decreases).
    Decreasing,
    /// Never changes.
    Constant,
    /// Both increases and decreases.
    Mixed,
}

impl fmt::Display for Direction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Increasing => "non-decreasing",
            Self::Decreasing => "non-increasing",
            Self::Constant => "constant",
            Self::Mixed => "not monotone",
        })
    }
}

/// Monotonicity of one table's consequents (as term indices in the output's order).
#[derive(Debug, Clone, PartialEq)]
pub struct TableMonotonicity {
    /// Index of the table in `rules`.
    pub table: usize,
    /// The column input and the direction of every row read left to right.
    pub along_columns: (String, Direction),
    /// The row input and the direction of every column read top to bottom.
    pub along_rows: (String, Direction),
    /// The first cells that break the dominant direction, in words.
    pub violations: Vec<String>,
}

/// Monotonicity of an output along one input, on the dense grid.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceMonotonicity {
    /// Input name.
    pub input: String,
    /// Output name.
    pub output: String,
    /// Direction found.
    pub direction: Direction,
    /// Largest step against the dominant direction (0 when monotone).
    pub worst_violation: f64,
    /// Where that step starts.
    pub at: Vec<f64>,
}

/// Odd symmetry of the system.
#[derive(Debug, Clone, PartialEq)]
pub struct Symmetry {
    /// Variables whose universe is not symmetric about 0.
    pub asymmetric_universes: Vec<String>,
    /// Terms whose mirror image (term n-1-k at -x) differs.
    pub unmirrored_terms: Vec<String>,
    /// Rules whose mirrored rule is missing, in words.
    pub unmirrored_rules: Vec<String>,
    /// Rules not checked (not plain conjunctions).
    pub unchecked_rules: usize,
    /// Largest |f(x) + f(-x)| over the dense grid, for each output.
    pub surface_worst: Vec<(String, f64, Vec<f64>)>,
}

/// The largest slope of an output along an input.
#[derive(Debug, Clone, PartialEq)]
pub struct Gain {
    /// Input name and unit.
    pub input: (String, String),
    /// Output name and unit.
    pub output: (String, String),
    /// Largest |d output / d input| between neighbouring grid points.
    pub max_slope: f64,
    /// Where it starts.
    pub at: Vec<f64>,
    /// The grids searched (the dense grid, and for piecewise-linear terms the lines of the
    /// breakpoint grid subdivided between its points).
    pub method: String,
}

/// Subdivisions of each breakpoint-grid interval when searching slopes along its lines.
const GAIN_SUBDIVISIONS: usize = 8;
/// Largest number of evaluations spent on the breakpoint-grid slope search.
const GAIN_BUDGET: usize = 400_000;

/// The properties of one system.
#[derive(Debug, Clone, PartialEq)]
pub struct Analysis {
    /// What the ruleset promises (or the defaults).
    pub promises: Promises,
    /// Whether the ruleset stated its promises.
    pub promised: bool,
    /// Points per axis of the dense grid used.
    pub grid_points: usize,
    /// Coverage.
    pub coverage: Coverage,
    /// Conflicting rule pairs.
    pub conflicts: Vec<Conflict>,
    /// Continuity jumps in tables.
    pub jumps: Vec<Jump>,
    /// Incompleteness.
    pub gaps: Vec<Gap>,
    /// Per table.
    pub tables: Vec<TableMonotonicity>,
    /// Per output and input.
    pub surface: Vec<SurfaceMonotonicity>,
    /// Odd symmetry.
    pub symmetry: Symmetry,
    /// Per output and input.
    pub gains: Vec<Gain>,
    /// Per output: the smallest and largest value reached on the grid.
    pub reach: Vec<(String, f64, f64)>,
    /// Per output read rule by rule (Takagi-Sugeno, Tsukamoto): its proven range and
    /// continuity, or what was only estimated.
    pub weighted: Vec<weighted::WeightedOutput>,
    /// Rule tables whose consequents are not checked term by term, and why.
    pub unchecked_tables: Vec<String>,
    /// Input names, for printing points.
    pub input_names: Vec<String>,
    tolerance: f64,
}

impl Symmetry {
    /// True when the system is odd in every respect checked.
    #[must_use]
    pub fn is_odd(&self, tolerance: f64) -> bool {
        self.asymmetric_universes.is_empty()
            && self.unmirrored_terms.is_empty()
            && self.unmirrored_rules.is_empty()
            && self.surface_worst.iter().all(|(_, w, _)| *w <= tolerance)
    }
}

/// A dense grid over all inputs: per-axis values and the flat point list.
struct Grid {
    axes: Vec<Vec<f64>>,
    points: usize,
}

impl Grid {
    fn new(engine: &Engine, per_axis_two: usize) -> Self {
        let n = engine.inputs().len();
        let budget = (per_axis_two * per_axis_two) as f64;
        let per_axis = match n {
            1 => per_axis_two * per_axis_two,
            2 => per_axis_two,
            _ => (budget.powf(1.0 / n as f64).floor() as usize).max(3),
        };
        let axes: Vec<Vec<f64>> = engine
            .inputs()
            .iter()
            .map(|v| grid(v.universe.min, v.universe.max, per_axis))
            .collect();
        let points = axes.iter().map(Vec::len).product();
        Self { axes, points }
    }

    /// The point with flat index `k` (last axis fastest).
    fn point(&self, mut k: usize, out: &mut [f64]) {
        for (i, axis) in self.axes.iter().enumerate().rev() {
            out[i] = axis[k % axis.len()];
            k /= axis.len();
        }
    }

    /// Flat index stride of axis `i`.
    fn stride(&self, i: usize) -> usize {
        self.axes[i + 1..].iter().map(Vec::len).product()
    }
}

impl Analysis {
    /// Analyses a loaded ruleset.
    ///
    /// # Errors
    /// Only if evaluation fails on a grid point for a reason other than no rule firing.
    pub fn of(loaded: &Loaded, options: Options) -> Result<Self, EvalError> {
        Self::analyze(&loaded.system, &loaded.engine, options)
    }

    /// Analyses `system`, compiled as `engine`.
    ///
    /// # Errors
    /// As [`Analysis::of`].
    pub fn analyze(system: &System, engine: &Engine, options: Options) -> Result<Self, EvalError> {
        let promises = system.properties.unwrap_or_default();
        let grid = Grid::new(engine, options.grid.max(3));
        let n_out = engine.outputs().len();
        // Every output at every grid point (`values[point][output]`), and the coverage there.
        let mut values: Vec<Vec<f64>> = Vec::with_capacity(grid.points);
        let mut scratch = engine.scratch();
        let mut out = vec![0.0; n_out];
        let mut p = vec![0.0; engine.inputs().len()];
        let mut dense_worst = (f64::INFINITY, Vec::new());
        for k in 0..grid.points {
            grid.point(k, &mut p);
            match engine.evaluate(&p, &mut out, &mut scratch) {
                Ok(_) | Err(EvalError::NoRuleFired { .. }) => {}
                Err(e) => return Err(e),
            }
            values.push(out.clone());
            let c = scratch.strengths().iter().copied().fold(0.0, f64::max);
            if c < dense_worst.0 {
                dense_worst = (c, p.clone());
            }
        }
        let coverage = coverage(engine, promises.coverage, &grid, dense_worst)?;
        let mut analysis = Self {
            promises,
            promised: system.properties.is_some(),
            grid_points: grid.axes.first().map_or(0, Vec::len),
            coverage,
            conflicts: conflicts(engine),
            jumps: Vec::new(),
            gaps: gaps(system, engine),
            tables: Vec::new(),
            surface: Vec::new(),
            symmetry: symmetry(engine, &grid, &values, options.tolerance)?,
            gains: Vec::new(),
            reach: Vec::new(),
            weighted: weighted::analyze(system, engine, &grid, &values, options.tolerance)?,
            unchecked_tables: Vec::new(),
            input_names: engine.inputs().iter().map(|v| v.name.clone()).collect(),
            tolerance: options.tolerance,
        };
        for (item, rule) in system.rules.iter().enumerate() {
            if let RuleItem::Table(t) = rule {
                let Some(o) = engine.output_index(&t.output) else {
                    continue;
                };
                let out_var = &engine.outputs()[o].var;
                // Read rule by rule, the term order says nothing of the conclusions' values
                // unless they are all constants: then their values order them.
                let by_value: Option<Vec<usize>> = if weighted::is_weighted(&engine.outputs()[o]) {
                    let values: Option<Vec<f64>> = out_var
                        .terms
                        .iter()
                        .map(|t| match t.mf {
                            crate::membership::MembershipFunction::Constant { value } => {
                                Some(value)
                            }
                            _ => None,
                        })
                        .collect();
                    let Some(values) = values else {
                        analysis.unchecked_tables.push(format!(
                            "rules[{item}] concludes {} rule by rule with terms that are not all constants: its continuity and monotonicity are those of the surface",
                            out_var.name
                        ));
                        continue;
                    };
                    analysis.unchecked_tables.push(format!(
                        "rules[{item}] concludes {} rule by rule with constants: its monotonicity is that of their values, its continuity the surface's",
                        out_var.name
                    ));
                    Some(
                        values
                            .iter()
                            .map(|v| values.iter().filter(|w| *w < v).count())
                            .collect(),
                    )
                } else {
                    None
                };
                let index = |term: &str| {
                    let k = out_var.term_index(term)?;
                    Some(by_value.as_ref().map_or(k, |r| r[k]))
                };
                let col_var = engine.input_index(&t.columns).map(|i| &engine.inputs()[i]);
                let row_var = engine.input_index(&t.rows).map(|i| &engine.inputs()[i]);
                let (Some(col_var), Some(row_var)) = (col_var, row_var) else {
                    continue;
                };
                // Cells in the variables' term order, whatever order the file wrote.
                let cells: Vec<Vec<Option<usize>>> = row_var
                    .terms
                    .iter()
                    .map(|rt| {
                        let row = t.cells.iter().find(|(label, _)| *label == rt.name);
                        col_var
                            .terms
                            .iter()
                            .map(|ct| {
                                let j = t.header.iter().position(|h| *h == ct.name)?;
                                let cell = row?.1.get(j)?;
                                if cell == EMPTY_CELL {
                                    None
                                } else {
                                    index(cell)
                                }
                            })
                            .collect()
                    })
                    .collect();
                let rn: Vec<&str> = row_var.terms.iter().map(|t| t.name.as_str()).collect();
                let cn: Vec<&str> = col_var.terms.iter().map(|t| t.name.as_str()).collect();
                let term_name = |k: usize| match &by_value {
                    Some(r) => r
                        .iter()
                        .position(|&x| x == k)
                        .map_or_else(String::new, |t| out_var.terms[t].name.clone()),
                    None => out_var.terms[k].name.clone(),
                };
                // Neighbouring Takagi-Sugeno conclusions join continuously whatever their values.
                for r in 0..if by_value.is_some() { 0 } else { cells.len() } {
                    for c in 0..cells[r].len() {
                        let Some(a) = cells[r][c] else { continue };
                        for (r2, c2) in [(r, c + 1), (r + 1, c)] {
                            let Some(b) =
                                cells.get(r2).and_then(|row| row.get(c2)).copied().flatten()
                            else {
                                continue;
                            };
                            if a.abs_diff(b) > 1 {
                                analysis.jumps.push(Jump {
                                    table: item,
                                    from: (rn[r].into(), cn[c].into(), term_name(a)),
                                    to: (rn[r2].into(), cn[c2].into(), term_name(b)),
                                    steps: a.abs_diff(b),
                                });
                            }
                        }
                    }
                }
                let (along_columns, mut violations) =
                    table_direction(&cells, false, &rn, &cn, &term_name);
                let (along_rows, v2) = table_direction(&cells, true, &rn, &cn, &term_name);
                violations.extend(v2);
                analysis.tables.push(TableMonotonicity {
                    table: item,
                    along_columns: (col_var.name.clone(), along_columns),
                    along_rows: (row_var.name.clone(), along_rows),
                    violations,
                });
            }
        }
        let pieces: Option<Vec<Vec<f64>>> = (0..engine.inputs().len())
            .map(|i| candidates(engine, i))
            .collect();
        for (o, output) in engine.outputs().iter().enumerate() {
            let column: Vec<f64> = values.iter().map(|v| v[o]).collect();
            let finite = column.iter().copied().filter(|v| v.is_finite());
            let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
            analysis.reach.push((output.var.name.clone(), lo, hi));
            let scale = output.var.universe.width();
            for (i, input) in engine.inputs().iter().enumerate() {
                let (m, g) = along_input(&grid, &column, i, scale * options.tolerance);
                let mut at = vec![0.0; engine.inputs().len()];
                grid.point(m.2, &mut at);
                analysis.surface.push(SurfaceMonotonicity {
                    input: input.name.clone(),
                    output: output.var.name.clone(),
                    direction: m.0,
                    worst_violation: m.1,
                    at,
                });
                let mut at = vec![0.0; engine.inputs().len()];
                grid.point(g.1, &mut at);
                let mut gain = Gain {
                    input: (input.name.clone(), input.unit.clone()),
                    output: (output.var.name.clone(), output.var.unit.clone()),
                    max_slope: g.0,
                    at,
                    method: format!("{}-point grid", grid.points),
                };
                if let Some(cands) = &pieces {
                    if let Some((slope, at)) = breakpoint_slope(engine, cands, i, o)? {
                        gain.method.push_str(&format!(
                            " and the breakpoint grid's lines, {GAIN_SUBDIVISIONS}x subdivided"
                        ));
                        if slope > gain.max_slope {
                            gain.max_slope = slope;
                            gain.at = at;
                        }
                    }
                }
                analysis.gains.push(gain);
            }
        }
        Ok(analysis)
    }

    /// Everything that breaks a guarantee: coverage below the threshold, conflicts, jumps,
    /// gaps, and any promised property (monotone, odd) that does not hold.
    #[must_use]
    pub fn violations(&self) -> Vec<String> {
        self.located_violations(None)
            .into_iter()
            .map(|(_, text)| text)
            .collect()
    }

    /// [`Analysis::violations`], each with where in `system`'s RON it stands (the path of a
    /// rule, a table cell, a term or the promises), for a file:line:column message; the path
    /// is empty where the violation has no place (coverage) or no system is given.
    #[must_use]
    pub fn located_violations(&self, system: Option<&System>) -> Vec<(Vec<Seg>, String)> {
        let place =
            |f: &dyn Fn(&System) -> Option<Vec<Seg>>| system.and_then(f).unwrap_or_default();
        let mut v = Vec::new();
        if self.coverage.worst_strength < self.coverage.threshold - self.tolerance {
            v.push((
                Vec::new(),
                format!(
                    "coverage {} below {}",
                    fmt_num(self.coverage.worst_strength, 4),
                    self.coverage.threshold
                ),
            ));
        }
        for c in &self.conflicts {
            v.push((
                place(&|s| origin_path(s, &c.second.0)),
                format!("conflict: {} and {}", c.first.0, c.second.0),
            ));
        }
        for j in &self.jumps {
            v.push((
                place(&|s| cell_path(s, j.table, &j.to.0, &j.to.1)),
                format!(
                    "continuity: rules[{}] [{}][{}] -> [{}][{}] jumps {} terms",
                    j.table, j.from.0, j.from.1, j.to.0, j.to.1, j.steps
                ),
            ));
        }
        for g in &self.gaps {
            let at = match g {
                Gap::EmptyCell { table, row, column } => {
                    place(&|s| cell_path(s, *table, row, column))
                }
                Gap::UnusedInputTerm { input, term } => place(&|s| {
                    let i = s.inputs.iter().position(|v| v.name == *input)?;
                    let k = s.inputs[i].terms.iter().position(|t| t.name == *term)?;
                    Some(vec![
                        Seg::Field("inputs"),
                        Seg::Index(i),
                        Seg::Field("terms"),
                        Seg::Index(k),
                    ])
                }),
                Gap::UnusedOutputTerm { output, term } => place(&|s| {
                    let i = s.outputs.iter().position(|v| v.name == *output)?;
                    let k = s.outputs[i].terms.iter().position(|t| t.name == *term)?;
                    Some(vec![
                        Seg::Field("outputs"),
                        Seg::Index(i),
                        Seg::Field("terms"),
                        Seg::Index(k),
                    ])
                }),
            };
            v.push((at, gap_text(g)));
        }
        let promises = || place(&|_| Some(vec![Seg::Field("properties")]));
        if self.promises.monotone {
            for t in &self.tables {
                for (name, d) in [&t.along_columns, &t.along_rows] {
                    if *d == Direction::Mixed {
                        v.push((
                            place(&|_| Some(vec![Seg::Field("rules"), Seg::Index(t.table)])),
                            format!("monotone promised: rules[{}] consequents are not monotone along {name}", t.table),
                        ));
                    }
                }
            }
            for s in &self.surface {
                if s.direction == Direction::Mixed {
                    v.push((
                        promises(),
                        format!(
                            "monotone promised: {} is not monotone in {}",
                            s.output, s.input
                        ),
                    ));
                }
            }
        }
        for w in &self.weighted {
            if let Some(j) = &w.jump {
                v.push((
                    Vec::new(),
                    format!(
                        "continuity: {} jumps by {} along {}",
                        w.output,
                        fmt_num(j.size, 6),
                        j.input
                    ),
                ));
            }
            if !w.within_bound(self.tolerance) {
                v.push((
                    Vec::new(),
                    format!("range: {} leaves its proven bound", w.output),
                ));
            }
        }
        if self.promises.odd && !self.symmetry.is_odd(self.tolerance) {
            v.push((promises(), "odd symmetry promised but not held".to_string()));
        }
        v
    }
}

/// The RON path of a rule: a list rule's item, a table cell's, or a rule of a block.
fn origin_path(system: &System, origin: &RuleOrigin) -> Option<Vec<Seg>> {
    match origin {
        RuleOrigin::ListRule { item } => Some(vec![Seg::Field("rules"), Seg::Index(*item)]),
        RuleOrigin::TableCell { item, row, column } => cell_path(system, *item, row, column),
        RuleOrigin::BlockRule { block, rule } => Some(vec![
            Seg::Field("blocks"),
            Seg::Index(*block),
            Seg::Field("rules"),
            Seg::Index(*rule),
        ]),
    }
}

/// The RON path of cell (`row`, `column`) of the table at `rules[table]`: its row's tuple, then
/// the cell in the row's list.
fn cell_path(system: &System, table: usize, row: &str, column: &str) -> Option<Vec<Seg>> {
    let Some(RuleItem::Table(t)) = system.rules.get(table) else {
        return None;
    };
    let r = t.cells.iter().position(|(label, _)| label == row)?;
    let c = t.header.iter().position(|h| h == column)?;
    Some(vec![
        Seg::Field("rules"),
        Seg::Index(table),
        Seg::Field("cells"),
        Seg::Index(r),
        Seg::Index(1),
        Seg::Index(c),
    ])
}

fn gap_text(g: &Gap) -> String {
    match g {
        Gap::EmptyCell { table, row, column } => {
            format!("incomplete: rules[{table}].cells[{row}][{column}] is empty")
        }
        Gap::UnusedInputTerm { input, term } => {
            format!("incomplete: no rule uses {input} is {term}")
        }
        Gap::UnusedOutputTerm { output, term } => {
            format!("incomplete: no rule concludes {output} is {term}")
        }
    }
}

/// Direction of the rows (`down == false`: each row left to right) or of the columns.
fn table_direction(
    cells: &[Vec<Option<usize>>],
    down: bool,
    rn: &[&str],
    cn: &[&str],
    term: &dyn Fn(usize) -> String,
) -> (Direction, Vec<String>) {
    let (mut up, mut dn) = (Vec::new(), Vec::new());
    let rows = cells.len();
    let cols = cells.first().map_or(0, Vec::len);
    let lines = if down { cols } else { rows };
    let len = if down { rows } else { cols };
    for l in 0..lines {
        let at = |k: usize| if down { (k, l) } else { (l, k) };
        let mut prev: Option<(usize, (usize, usize))> = None;
        for k in 0..len {
            let (r, c) = at(k);
            let Some(v) = cells[r][c] else { continue };
            if let Some((p, (pr, pc))) = prev {
                let text = format!(
                    "[{}][{}] {} -> [{}][{}] {}",
                    rn[pr],
                    cn[pc],
                    term(p),
                    rn[r],
                    cn[c],
                    term(v)
                );
                if v > p {
                    up.push(text);
                } else if v < p {
                    dn.push(text);
                }
            }
            prev = Some((v, (r, c)));
        }
    }
    match (up.is_empty(), dn.is_empty()) {
        (true, true) => (Direction::Constant, Vec::new()),
        (false, true) => (Direction::Increasing, Vec::new()),
        (true, false) => (Direction::Decreasing, Vec::new()),
        // The minority direction names the cells that break the majority's.
        (false, false) => (Direction::Mixed, if up.len() >= dn.len() { dn } else { up }),
    }
}

/// ((direction, worst violation, where), (max slope, where)) of `values` along axis `i`.
fn along_input(
    grid: &Grid,
    values: &[f64],
    i: usize,
    tol: f64,
) -> ((Direction, f64, usize), (f64, usize)) {
    let stride = grid.stride(i);
    let axis = &grid.axes[i];
    let (mut worst_down, mut worst_up) = ((0.0, 0usize), (0.0, 0usize));
    let mut slope = (0.0, 0usize);
    let (mut any_up, mut any_down) = (false, false);
    for k in 0..grid.points {
        let idx = (k / stride) % axis.len();
        if idx + 1 >= axis.len() {
            continue;
        }
        let (a, b) = (values[k], values[k + stride]);
        if !a.is_finite() || !b.is_finite() {
            continue;
        }
        let d = b - a;
        let h = axis[idx + 1] - axis[idx];
        if (d / h).abs() > slope.0 {
            slope = ((d / h).abs(), k);
        }
        if d > tol {
            any_up = true;
            if d > worst_up.0 {
                worst_up = (d, k);
            }
        } else if d < -tol {
            any_down = true;
            if -d > worst_down.0 {
                worst_down = (-d, k);
            }
        }
    }
    let m = match (any_up, any_down) {
        (false, false) => (Direction::Constant, 0.0, 0),
        (true, false) => (Direction::Increasing, 0.0, 0),
        (false, true) => (Direction::Decreasing, 0.0, 0),
        (true, true) if worst_up.0 >= worst_down.0 => {
            (Direction::Mixed, worst_down.0, worst_down.1)
        }
        (true, true) => (Direction::Mixed, worst_up.0, worst_up.1),
    };
    (m, slope)
}

/// Largest firing strength at `p`.
fn strength_at(engine: &Engine, p: &[f64], scratch: &mut crate::Scratch) -> Result<f64, EvalError> {
    engine.fire_rules(p, scratch)?;
    Ok(scratch.strengths().iter().copied().fold(0.0, f64::max))
}

/// Largest slope of output `o` along input `i` on the lines of the breakpoint grid `cands`,
/// each interval subdivided; `None` when that grid is too large.
fn breakpoint_slope(
    engine: &Engine,
    cands: &[Vec<f64>],
    i: usize,
    o: usize,
) -> Result<Option<(f64, Vec<f64>)>, EvalError> {
    let mut axis = Vec::new();
    for w in cands[i].windows(2) {
        for k in 0..GAIN_SUBDIVISIONS {
            axis.push(w[0] + (w[1] - w[0]) * k as f64 / GAIN_SUBDIVISIONS as f64);
        }
    }
    if let Some(&last) = cands[i].last() {
        axis.push(last);
    }
    let lines: usize = cands
        .iter()
        .enumerate()
        .filter(|(j, _)| *j != i)
        .map(|(_, c)| c.len())
        .product();
    if lines * axis.len() > GAIN_BUDGET {
        return Ok(None);
    }
    let mut scratch = engine.scratch();
    let mut out = vec![0.0; engine.outputs().len()];
    let mut p = vec![0.0; cands.len()];
    let mut best: Option<(f64, Vec<f64>)> = None;
    for line in 0..lines {
        let mut r = line;
        for (j, c) in cands.iter().enumerate().rev() {
            if j != i {
                p[j] = c[r % c.len()];
                r /= c.len();
            }
        }
        let mut prev: Option<(f64, f64)> = None;
        for &x in &axis {
            p[i] = x;
            let v = match engine.evaluate(&p, &mut out, &mut scratch) {
                Ok(_) => out[o],
                Err(EvalError::NoRuleFired { .. }) => f64::NAN,
                Err(e) => return Err(e),
            };
            if let Some((px, pv)) = prev {
                let slope = ((v - pv) / (x - px)).abs();
                if x > px && slope.is_finite() && best.as_ref().is_none_or(|b| slope > b.0) {
                    let mut at = p.clone();
                    at[i] = px;
                    best = Some((slope, at));
                }
            }
            prev = Some((x, v));
        }
    }
    Ok(best)
}

/// Candidate coordinates of input `i`: universe ends, breakpoints, pairwise crossings of its
/// terms, and points just beside each breakpoint (for the jumps of rectangles and singletons).
///
/// Every piecewise-linear term is constant outside its breakpoints' hull, so within a segment
/// between neighbouring candidates only the terms whose hull spans it can slope; the others
/// are flat at a few values (0 and 1, mostly), and two flat lines never cross. A sweep over the
/// segments keeps the spanning terms and a count of the flat values, so that each segment
/// costs its few sloping terms, not every pair of the variable's terms (a variable of 2000
/// terms took 10 s, one of 8000 nine minutes).
fn candidates(engine: &Engine, i: usize) -> Option<Vec<f64>> {
    let v = &engine.inputs()[i];
    let (lo, hi) = (v.universe.min, v.universe.max);
    // Beside a breakpoint, and past the numbers' own rounding where the universe lies far
    // from 0 (on [1e9, 1e9 + 1], 1e-9 of its width is below a step of its numbers).
    let eps = (1e-9 * v.universe.width()).max(8.0 * f64::EPSILON * lo.abs().max(hi.abs()));
    let mut xs = vec![lo, hi];
    // Each term's hull (first and last breakpoint) and its values left and right of it.
    let mut hulls = Vec::with_capacity(v.terms.len());
    let mut always_flat = Vec::new();
    for (k, t) in v.terms.iter().enumerate() {
        let bs = t.mf.breakpoints()?;
        let first = bs.iter().copied().fold(f64::INFINITY, f64::min);
        let last = bs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        for b in bs {
            xs.extend([b, b - eps, b + eps]);
        }
        if first.is_finite() && last.is_finite() {
            hulls.push((first, last, k));
        } else {
            // No breakpoint (an empty table): the same value everywhere.
            always_flat.push(t.mf.eval(lo));
        }
    }
    xs.retain(|x| *x >= lo && *x <= hi);
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    // Terms by where their hull starts (entering the sweep) and ends (leaving it).
    let mut by_start = hulls.clone();
    by_start.sort_by(|p, q| p.0.total_cmp(&q.0));
    let mut by_end = hulls;
    by_end.sort_by(|p, q| p.1.total_cmp(&q.1));
    // The flat values of the terms not spanning the segment, counted (by their bits): at
    // first every term is left of its hull, at its left value.
    let mut flat: std::collections::BTreeMap<u64, usize> = std::collections::BTreeMap::new();
    for y in always_flat {
        *flat.entry(y.to_bits()).or_insert(0) += 1;
    }
    // A point left (right) of every breakpoint of a term, where it has its constant value.
    let left_of = |x: f64| (x - 1.0 - x.abs()).max(f64::MIN);
    let right_of = |x: f64| (x + 1.0 + x.abs()).min(f64::MAX);
    let value_left = |k: usize, first: f64| v.terms[k].mf.eval(left_of(first));
    for &(first, _, k) in &by_start {
        let y = value_left(k, first);
        *flat.entry(y.to_bits()).or_insert(0) += 1;
    }
    let remove = |flat: &mut std::collections::BTreeMap<u64, usize>, y: f64| {
        if let Some(c) = flat.get_mut(&y.to_bits()) {
            *c -= 1;
            if *c == 0 {
                flat.remove(&y.to_bits());
            }
        }
    };
    let (mut next_start, mut next_end) = (0, 0);
    let mut spanning: Vec<usize> = Vec::new();
    let mut crossings = Vec::new();
    let mut lines: Vec<(f64, f64)> = Vec::new();
    for w in xs.windows(2) {
        let (a, b) = (w[0], w[1]);
        // Terms whose hull has begun by `a` span the segment until it ends by `a`.
        while next_start < by_start.len() && by_start[next_start].0 <= a {
            let (first, _, k) = by_start[next_start];
            remove(&mut flat, value_left(k, first));
            spanning.push(k);
            next_start += 1;
        }
        while next_end < by_end.len() && by_end[next_end].1 <= a {
            let (_, last, k) = by_end[next_end];
            if let Some(pos) = spanning.iter().position(|&s| s == k) {
                spanning.swap_remove(pos);
                let y = v.terms[k].mf.eval(right_of(last));
                *flat.entry(y.to_bits()).or_insert(0) += 1;
            }
            next_end += 1;
        }
        if b - a <= 2.0 * eps {
            continue;
        }
        let (a1, b1) = (a + eps, b - eps);
        lines.clear();
        lines.extend(
            spanning
                .iter()
                .map(|&k| (v.terms[k].mf.eval(a1), v.terms[k].mf.eval(b1))),
        );
        lines.extend(
            flat.keys()
                .map(|&bits| (f64::from_bits(bits), f64::from_bits(bits))),
        );
        for (j, &(ya, yb)) in lines.iter().enumerate() {
            for &(za, zb) in &lines[j + 1..] {
                let (d0, d1) = (ya - za, yb - zb);
                if d0 * d1 < 0.0 {
                    crossings.push(a1 + (b1 - a1) * d0 / (d0 - d1));
                }
            }
        }
    }
    xs.extend(crossings);
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    Some(xs)
}

/// Most work the exact coverage search over the breakpoint grid may take, in rule firings and
/// term-level crossings: 5e7, about a second (a variable of 8000 terms and as many rules asked
/// 72,000 points of 8000 rules, 40 s); past it the dense grid's figure stands, and the report
/// says so.
const COVERAGE_BUDGET: usize = 50_000_000;

fn coverage(
    engine: &Engine,
    threshold: f64,
    grid: &Grid,
    dense: (f64, Vec<f64>),
) -> Result<Coverage, EvalError> {
    let dense_text = format!("dense {}-point grid", grid.points);
    let cands: Option<Vec<Vec<f64>>> = (0..engine.inputs().len())
        .map(|i| candidates(engine, i))
        .collect();
    let total: Option<usize> = cands
        .as_ref()
        .map(|c| c.iter().map(Vec::len).fold(1usize, usize::saturating_mul));
    let (Some(cands), Some(total)) = (cands, total) else {
        return Ok(Coverage {
            threshold,
            worst_strength: dense.0,
            worst_point: dense.1,
            method: format!("{dense_text} (terms are not all piecewise linear)"),
        });
    };
    // Each point fires every rule, and along each input's grid line crosses its terms with
    // the other inputs' membership levels there: the grid's work is its points times both.
    let terms: Vec<usize> = engine.inputs().iter().map(|v| v.terms.len()).collect();
    let all_terms: usize = terms.iter().sum();
    let crossings: usize = terms
        .iter()
        .map(|t| t.saturating_mul(all_terms - t))
        .fold(0usize, usize::saturating_add);
    let work = total.saturating_mul(engine.rule_count().max(1).saturating_add(crossings));
    if total > 2_000_000 || work > COVERAGE_BUDGET {
        return Ok(Coverage {
            threshold,
            worst_strength: dense.0,
            worst_point: dense.1,
            method: format!(
                "{dense_text} (breakpoint grid too large: {} points of {} rules)",
                if total == usize::MAX {
                    "over 1.8e19".to_string()
                } else {
                    total.to_string()
                },
                engine.rule_count()
            ),
        });
    }
    let mut worst = dense;
    let mut scratch = engine.scratch();
    let n = cands.len();
    let mut p = vec![0.0; n];
    // Each input's candidate index at this point (searching for it was linear per point).
    let mut at = vec![0usize; n];
    let mut levels = Vec::new();
    for k in 0..total {
        let mut r = k;
        for i in (0..n).rev() {
            at[i] = r % cands[i].len();
            p[i] = cands[i][at[i]];
            r /= cands[i].len();
        }
        let c = strength_at(engine, &p, &mut scratch)?;
        if c < worst.0 {
            worst = (c, p.clone());
        }
        // Along each grid line from this point: where a term of that input reaches a membership
        // value of the other inputs here, the Minimum-AND strength can have a minimum.
        for i in 0..n {
            let Some(&next) = cands[i].get(at[i] + 1) else {
                continue;
            };
            levels.clear();
            for (j, v) in engine.inputs().iter().enumerate() {
                if j != i {
                    levels.extend(
                        v.terms
                            .iter()
                            .map(|t| t.mf.eval(p[j]))
                            .filter(|m| *m > 0.0 && *m < 1.0),
                    );
                }
            }
            let start = p[i];
            let terms = &engine.inputs()[i].terms;
            for t in terms {
                let (ya, yb) = (t.mf.eval(start), t.mf.eval(next));
                for &level in &levels {
                    if (ya - level) * (yb - level) < 0.0 {
                        let mut q = p.clone();
                        q[i] = start + (next - start) * (level - ya) / (yb - ya);
                        let c = strength_at(engine, &q, &mut scratch)?;
                        if c < worst.0 {
                            worst = (c, q);
                        }
                    }
                }
            }
        }
    }
    let sizes: Vec<String> = cands.iter().map(|c| c.len().to_string()).collect();
    Ok(Coverage {
        threshold,
        worst_strength: worst.0,
        worst_point: worst.1,
        method: format!("piecewise linear: {} grid of breakpoints and crossings with the level crossings along its lines, and a {dense_text}", sizes.join("x")),
    })
}

/// One consequent of a rule: (output, term), indices.
type Consequent = (usize, usize);

fn conflicts(engine: &Engine) -> Vec<Conflict> {
    let shapes: Vec<_> = (0..engine.rule_count())
        .filter_map(|r| engine.rule_shape(r))
        .collect();
    let key = |s: &crate::engine::RuleShape| -> String {
        match &s.clauses {
            Some(c) => {
                let mut c = c.clone();
                c.sort_unstable();
                format!("{c:?}")
            }
            None => s.text.split(" then ").next().unwrap_or("").to_string(),
        }
    };
    let words =
        |s: &crate::engine::RuleShape| s.text.split(" then ").nth(1).unwrap_or("").to_string();
    // Each rule's antecedent key and sorted consequents, once: compared pair by pair (with a
    // key formatted for every pair), 8000 rules took minutes.
    let keys: Vec<String> = shapes.iter().map(key).collect();
    let then: Vec<Vec<(usize, usize)>> = shapes
        .iter()
        .map(|s| {
            let mut c = s.consequents.clone();
            c.sort_unstable();
            c
        })
        .collect();
    // Two rules clash where an output both conclude gets other terms from each.
    let clash = |a: &[(usize, usize)], b: &[(usize, usize)]| {
        let on = |c: &[(usize, usize)], o: usize| -> Vec<usize> {
            c.iter().filter(|x| x.0 == o).map(|x| x.1).collect()
        };
        a.iter().any(|&(o, _)| {
            let tb = on(b, o);
            !tb.is_empty() && on(a, o) != tb
        })
    };
    // Only rules of one antecedent can conflict; of those, rules concluding the same can not.
    let mut groups: std::collections::HashMap<&str, Vec<usize>> = std::collections::HashMap::new();
    for (i, k) in keys.iter().enumerate() {
        groups.entry(k.as_str()).or_default().push(i);
    }
    let mut pairs = Vec::new();
    for members in groups.values().filter(|m| m.len() > 1) {
        // (consequents, the rules concluding them), in rule order.
        let mut alike: Vec<(&[Consequent], Vec<usize>)> = Vec::new();
        for &m in members {
            match alike.iter_mut().find(|(c, _)| *c == then[m].as_slice()) {
                Some((_, rules)) => rules.push(m),
                None => alike.push((then[m].as_slice(), vec![m])),
            }
        }
        for (x, (cx, rx)) in alike.iter().enumerate() {
            for (cy, ry) in &alike[x + 1..] {
                if clash(cx, cy) {
                    for &a in rx {
                        for &b in ry {
                            pairs.push((a.min(b), a.max(b)));
                        }
                    }
                }
            }
        }
    }
    pairs.sort_unstable();
    pairs
        .into_iter()
        .map(|(a, b)| {
            let (sa, sb) = (&shapes[a], &shapes[b]);
            Conflict {
                antecedent: sa
                    .text
                    .split(" then ")
                    .next()
                    .unwrap_or("")
                    .trim_start_matches("if ")
                    .to_string(),
                first: (sa.origin.clone(), words(sa), sa.weight),
                second: (sb.origin.clone(), words(sb), sb.weight),
            }
        })
        .collect()
}

fn gaps(system: &System, engine: &Engine) -> Vec<Gap> {
    let mut gaps = Vec::new();
    for (item, rule) in system.rules.iter().enumerate() {
        if let RuleItem::Table(t) = rule {
            for (row, cells) in &t.cells {
                for (column, cell) in t.header.iter().zip(cells) {
                    if cell == EMPTY_CELL {
                        gaps.push(Gap::EmptyCell {
                            table: item,
                            row: row.clone(),
                            column: column.clone(),
                        });
                    }
                }
            }
        }
    }
    let shapes: Vec<_> = (0..engine.rule_count())
        .filter_map(|r| engine.rule_shape(r))
        .collect();
    let mut mentioned: Vec<(String, String)> = Vec::new();
    for rule in &system.rules {
        match rule {
            RuleItem::Table(t) => {
                mentioned.extend(t.cells.iter().map(|(r, _)| (t.rows.clone(), r.clone())));
                mentioned.extend(t.header.iter().map(|c| (t.columns.clone(), c.clone())));
            }
            RuleItem::Rule(r) => mentioned.extend(
                r.antecedent
                    .clauses()
                    .into_iter()
                    .map(|(v, t)| (v.to_string(), t.to_string())),
            ),
        }
    }
    for v in engine.inputs() {
        for t in &v.terms {
            if !mentioned
                .iter()
                .any(|(mv, mt)| *mv == v.name && *mt == t.name)
            {
                gaps.push(Gap::UnusedInputTerm {
                    input: v.name.clone(),
                    term: t.name.clone(),
                });
            }
        }
    }
    for (o, out) in engine.outputs().iter().enumerate() {
        for (k, t) in out.var.terms.iter().enumerate() {
            if !shapes.iter().any(|s| s.consequents.contains(&(o, k))) {
                gaps.push(Gap::UnusedOutputTerm {
                    output: out.var.name.clone(),
                    term: t.name.clone(),
                });
            }
        }
    }
    gaps
}

fn symmetry(
    engine: &Engine,
    grid: &Grid,
    values: &[Vec<f64>],
    tolerance: f64,
) -> Result<Symmetry, EvalError> {
    let mut s = Symmetry {
        asymmetric_universes: Vec::new(),
        unmirrored_terms: Vec::new(),
        unmirrored_rules: Vec::new(),
        unchecked_rules: 0,
        surface_worst: Vec::new(),
    };
    let vars = engine.inputs().iter().map(|v| (v, false)).chain(
        engine
            .outputs()
            .iter()
            .map(|o| (&o.var, weighted::is_weighted(o))),
    );
    let n_inputs = engine.inputs().len();
    for (v, per_rule) in vars {
        let u = v.universe;
        if (u.min + u.max).abs() > tolerance * u.width() {
            s.asymmetric_universes.push(v.name.clone());
            continue;
        }
        let n = v.terms.len();
        for (k, t) in v.terms.iter().enumerate() {
            let mirror = &v.terms[n - 1 - k];
            // A conclusion read rule by rule mirrors when its value at -x is minus the
            // other's at x: opposite constants, planes with equal slopes and opposite
            // offsets; a Function is not checked (counted as unmirrored). A
            // comparison with NaN counts as a difference.
            let differs = if per_rule && (t.mf.is_sugeno() || mirror.mf.is_sugeno()) {
                weighted::sugeno_unmirrored(&t.mf, &mirror.mf, n_inputs, tolerance)
            } else {
                grid_points(u.min, u.max).any(|x| {
                    let d = (t.mf.eval(x) - mirror.mf.eval(-x)).abs();
                    d.is_nan() || d > tolerance
                })
            };
            if differs {
                s.unmirrored_terms
                    .push(format!("{}.{} vs {}", v.name, t.name, mirror.name));
            }
        }
    }
    let shapes: Vec<_> = (0..engine.rule_count())
        .filter_map(|r| engine.rule_shape(r))
        .collect();
    let mirror_in = |i: usize, k: usize| (i, engine.inputs()[i].terms.len() - 1 - k);
    let mirror_out = |o: usize, k: usize| (o, engine.outputs()[o].var.terms.len() - 1 - k);
    let normal = |mut c: Vec<(usize, usize)>| {
        c.sort_unstable();
        c
    };
    // (sorted clauses, sorted consequents) of each plain conjunction.
    type Key = (Vec<(usize, usize)>, Vec<(usize, usize)>);
    let keys: Vec<Option<Key>> = shapes
        .iter()
        .map(|sh| {
            sh.clauses
                .as_ref()
                .map(|c| (normal(c.clone()), normal(sh.consequents.clone())))
        })
        .collect();
    for (sh, key) in shapes.iter().zip(&keys) {
        let Some((clauses, then)) = key else {
            s.unchecked_rules += 1;
            continue;
        };
        let mc = normal(clauses.iter().map(|&(i, k)| mirror_in(i, k)).collect());
        let mt = normal(then.iter().map(|&(o, k)| mirror_out(o, k)).collect());
        let found = keys.iter().zip(&shapes).any(|(k, other)| {
            k.as_ref().is_some_and(|(c, t)| *c == mc && *t == mt)
                && (other.weight - sh.weight).abs() <= tolerance
        });
        if !found {
            s.unmirrored_rules.push(sh.text.clone());
        }
    }
    if s.asymmetric_universes.is_empty() {
        let mut scratch = engine.scratch();
        let mut out = vec![0.0; engine.outputs().len()];
        let mut p = vec![0.0; engine.inputs().len()];
        let mut worst = vec![(0.0, Vec::new()); engine.outputs().len()];
        for (k, vals) in values.iter().enumerate() {
            grid.point(k, &mut p);
            let neg: Vec<f64> = p.iter().map(|x| -x).collect();
            match engine.evaluate(&neg, &mut out, &mut scratch) {
                Ok(_) | Err(EvalError::NoRuleFired { .. }) => {}
                Err(e) => return Err(e),
            }
            for (o, w) in worst.iter_mut().enumerate() {
                let d = (vals[o] + out[o]).abs();
                if d > w.0 || (d.is_nan() && !w.0.is_nan()) {
                    *w = (d, p.clone());
                }
            }
        }
        for (o, (w, at)) in worst.into_iter().enumerate() {
            s.surface_worst
                .push((engine.outputs()[o].var.name.clone(), w, at));
        }
    }
    Ok(s)
}

fn grid_points(min: f64, max: f64) -> impl Iterator<Item = f64> {
    grid(min, max, 1001).into_iter()
}

impl fmt::Display for Analysis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let ok = |b: bool| if b { "ok" } else { "VIOLATED" };
        let c = &self.coverage;
        let cov_ok = c.worst_strength >= c.threshold - self.tolerance;
        let engine_point = |p: &[f64]| {
            self.input_names
                .iter()
                .zip(p)
                .map(|(n, x)| format!("{n}={}", fmt_num(*x, 4)))
                .collect::<Vec<_>>()
                .join(", ")
        };
        writeln!(
            f,
            "properties{}:",
            if self.promised {
                format!(
                    " (promised: coverage {}{}{})",
                    c.threshold,
                    if self.promises.monotone {
                        ", monotone"
                    } else {
                        ""
                    },
                    if self.promises.odd { ", odd" } else { "" }
                )
            } else {
                String::new()
            }
        )?;
        writeln!(
            f,
            "  coverage: {}: every point fires a rule with strength >= {} (worst {} at ({})); {}",
            ok(cov_ok),
            c.threshold,
            fmt_num(c.worst_strength, 4),
            engine_point(&c.worst_point),
            c.method
        )?;
        if self.conflicts.is_empty() {
            writeln!(
                f,
                "  consistency: ok: no two rules share an antecedent with different consequents"
            )?;
        } else {
            writeln!(
                f,
                "  consistency: VIOLATED: {} conflicts",
                self.conflicts.len()
            )?;
            for k in &self.conflicts {
                writeln!(
                    f,
                    "    if {}: {} (weight {}, {}) vs {} (weight {}, {})",
                    k.antecedent,
                    k.first.1,
                    k.first.2,
                    k.first.0,
                    k.second.1,
                    k.second.2,
                    k.second.0
                )?;
            }
        }
        let tables = self.tables.len();
        for note in &self.unchecked_tables {
            writeln!(f, "  tables: {note}")?;
        }
        if tables == 0 {
            if self.unchecked_tables.is_empty() {
                // The table test (neighbouring cells a term apart) needs a table; a weighted
                // output's own continuity is proven or estimated in its section below.
                if self.weighted.is_empty() {
                    writeln!(f, "  continuity: no rule tables")?;
                } else {
                    writeln!(
                        f,
                        "  continuity: no rule tables (each weighted output's own continuity is below)"
                    )?;
                }
            }
        } else if self.jumps.is_empty() {
            writeln!(
                f,
                "  continuity: ok: neighbouring cells differ by at most one output term"
            )?;
        } else {
            writeln!(f, "  continuity: VIOLATED: {} jumps", self.jumps.len())?;
            for j in &self.jumps {
                writeln!(
                    f,
                    "    rules[{}]: [{}][{}] {} -> [{}][{}] {}: {} terms apart",
                    j.table, j.from.0, j.from.1, j.from.2, j.to.0, j.to.1, j.to.2, j.steps
                )?;
            }
        }
        if self.gaps.is_empty() {
            writeln!(f, "  completeness: ok: every table cell filled, every input term used, every output term concluded")?;
        } else {
            writeln!(f, "  completeness: VIOLATED: {} gaps", self.gaps.len())?;
            for g in &self.gaps {
                writeln!(f, "    {}", gap_text(g))?;
            }
        }
        for t in &self.tables {
            writeln!(
                f,
                "  monotonicity: rules[{}] consequents {} along {} and {} along {}",
                t.table, t.along_columns.1, t.along_columns.0, t.along_rows.1, t.along_rows.0
            )?;
            for v in t.violations.iter().take(5) {
                writeln!(f, "    against the trend: {v}")?;
            }
        }
        for s in &self.surface {
            if s.direction == Direction::Mixed {
                writeln!(f, "  monotonicity: {} is not monotone in {}: worst step against the trend {} at ({})", s.output, s.input, fmt_num(s.worst_violation, 6), engine_point(&s.at))?;
            } else {
                writeln!(
                    f,
                    "  monotonicity: {} is {} in {} ({}-point grid)",
                    s.output, s.direction, s.input, self.grid_points
                )?;
            }
        }
        let sym = &self.symmetry;
        if sym.is_odd(self.tolerance) {
            writeln!(f, "  symmetry: odd: universes and terms mirror about 0, every rule has its mirror{}, and |f(x) + f(-x)| <= {} on the grid", if sym.unchecked_rules > 0 { format!(" ({} rules not checked)", sym.unchecked_rules) } else { String::new() }, self.tolerance)?;
        } else {
            let mut why = Vec::new();
            if !sym.asymmetric_universes.is_empty() {
                why.push(format!(
                    "universes not symmetric about 0: {}",
                    sym.asymmetric_universes.join(", ")
                ));
            }
            if !sym.unmirrored_terms.is_empty() {
                why.push(format!(
                    "terms not mirrored: {}",
                    sym.unmirrored_terms.join(", ")
                ));
            }
            if !sym.unmirrored_rules.is_empty() {
                why.push(format!(
                    "{} rules without a mirror, first: {}",
                    sym.unmirrored_rules.len(),
                    sym.unmirrored_rules[0]
                ));
            }
            for (o, w, at) in &sym.surface_worst {
                if *w > self.tolerance {
                    why.push(format!(
                        "|{o}(x) + {o}(-x)| up to {} at ({})",
                        fmt_num(*w, 6),
                        engine_point(at)
                    ));
                }
            }
            writeln!(f, "  symmetry: not odd: {}", why.join("; "))?;
        }
        for g in &self.gains {
            let per = if g.input.1.is_empty() {
                String::new()
            } else {
                format!(" per {}", g.input.1)
            };
            writeln!(
                f,
                "  gain: |d{}/d{}| <= {}{per} (largest slope on the {}, at ({}))",
                g.output.0,
                g.input.0,
                fmt_num(g.max_slope, 4),
                g.method,
                engine_point(&g.at)
            )?;
        }
        for (o, lo, hi) in &self.reach {
            writeln!(
                f,
                "  reach: {o} takes values in [{}, {}]",
                fmt_num(*lo, 4),
                fmt_num(*hi, 4)
            )?;
        }
        if !self.weighted.is_empty() {
            writeln!(f, "weighted outputs (proven from the system's form, or estimated on the grid where said):")?;
        }
        for w in &self.weighted {
            for line in weighted::describe(w, &self.input_names, self.tolerance) {
                writeln!(f, "{line}")?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The candidates as they were found before the sweep: every pair of terms in every
    /// segment (cubic in the terms), the reference the sweep must give back bit for bit.
    fn candidates_all_pairs(engine: &Engine, i: usize) -> Option<Vec<f64>> {
        let v = &engine.inputs()[i];
        let (lo, hi) = (v.universe.min, v.universe.max);
        let eps = (1e-9 * v.universe.width()).max(8.0 * f64::EPSILON * lo.abs().max(hi.abs()));
        let mut xs = vec![lo, hi];
        for t in &v.terms {
            for b in t.mf.breakpoints()? {
                xs.extend([b, b - eps, b + eps]);
            }
        }
        xs.retain(|x| *x >= lo && *x <= hi);
        xs.sort_by(f64::total_cmp);
        xs.dedup();
        let mut crossings = Vec::new();
        for w in xs.windows(2) {
            let (a, b) = (w[0], w[1]);
            if b - a <= 2.0 * eps {
                continue;
            }
            let (a1, b1) = (a + eps, b - eps);
            let lines: Vec<(f64, f64)> = v
                .terms
                .iter()
                .map(|t| (t.mf.eval(a1), t.mf.eval(b1)))
                .collect();
            for (j, &(ya, yb)) in lines.iter().enumerate() {
                for &(za, zb) in &lines[j + 1..] {
                    let (d0, d1) = (ya - za, yb - zb);
                    if d0 * d1 < 0.0 {
                        crossings.push(a1 + (b1 - a1) * d0 / (d0 - d1));
                    }
                }
            }
        }
        xs.extend(crossings);
        xs.sort_by(f64::total_cmp);
        xs.dedup();
        Some(xs)
    }

    /// A system of one input whose terms are drawn from `seed`: triangles, trapezoids, ramps
    /// either way, rectangles, tables and binaries, some reaching past the universe.
    fn random_system(seed: u64, terms: usize, offset: f64) -> crate::Loaded {
        let mut state = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut x = move || f64::from((next() % 1200) as u32) / 10.0 - 10.0;
        let mut text = format!(
            "Engine: random\nInputVariable: a\n  enabled: true\n  range: {offset} {}\n",
            offset + 100.0
        );
        for k in 0..terms {
            let mut p: Vec<f64> = (0..4).map(|_| x()).collect();
            p.sort_by(f64::total_cmp);
            // Strictly increasing, as tables need.
            for (j, v) in p.iter_mut().enumerate() {
                *v += 0.1 * j as f64 + offset;
            }
            let shape = match k % 7 {
                0 => format!("Triangle {} {} {}", p[0], p[1], p[2]),
                1 => format!("Trapezoid {} {} {} {}", p[0], p[1], p[2], p[3]),
                2 => format!("Ramp {} {}", p[0], p[2]),
                3 => format!("Ramp {} {}", p[3], p[1]),
                4 => format!("Rectangle {} {}", p[1], p[2]),
                5 => format!("Discrete {} 0.2 {} 0.9 {} 0.4", p[0], p[1], p[3]),
                _ => format!("Binary {} 1", p[1]),
            };
            text += &format!("  term: t{k} {shape}\n");
        }
        text += "OutputVariable: y\n  enabled: true\n  range: 0.000 1.000\n  aggregation: Maximum\n  defuzzifier: Centroid 100\n  default: nan\n  term: lo Triangle 0 0.5 1\nRuleBlock: rb\n  enabled: true\n  conjunction: Minimum\n  disjunction: Maximum\n  implication: Minimum\n  activation: General\n  rule: if a is t0 then y is lo\n";
        let file = std::path::Path::new("random.fll");
        let import = crate::formats::import_str(&text, crate::formats::Format::Fll, file)
            .expect("a valid system");
        crate::from_system(import.system, "", file).expect("it compiles")
    }

    /// Conflicts as they were found before the grouping: every pair of rules.
    fn conflicts_all_pairs(engine: &Engine) -> Vec<Conflict> {
        let shapes: Vec<_> = (0..engine.rule_count())
            .filter_map(|r| engine.rule_shape(r))
            .collect();
        let key = |s: &crate::engine::RuleShape| -> String {
            match &s.clauses {
                Some(c) => {
                    let mut c = c.clone();
                    c.sort_unstable();
                    format!("{c:?}")
                }
                None => s.text.split(" then ").next().unwrap_or("").to_string(),
            }
        };
        let then = |s: &crate::engine::RuleShape| -> Vec<(usize, usize)> {
            let mut c = s.consequents.clone();
            c.sort_unstable();
            c
        };
        let words =
            |s: &crate::engine::RuleShape| s.text.split(" then ").nth(1).unwrap_or("").to_string();
        let mut out = Vec::new();
        for (a, sa) in shapes.iter().enumerate() {
            for sb in &shapes[a + 1..] {
                // Rules concluding different outputs do not conflict.
                let clash = then(sa).iter().any(|&(o, _)| {
                    let on = |s: &crate::engine::RuleShape| -> Vec<usize> {
                        s.consequents
                            .iter()
                            .filter(|c| c.0 == o)
                            .map(|c| c.1)
                            .collect()
                    };
                    let b = on(sb);
                    !b.is_empty() && {
                        let mut a = on(sa);
                        let mut b = b;
                        a.sort_unstable();
                        b.sort_unstable();
                        a != b
                    }
                });
                if key(sa) == key(sb) && clash {
                    out.push(Conflict {
                        antecedent: sa
                            .text
                            .split(" then ")
                            .next()
                            .unwrap_or("")
                            .trim_start_matches("if ")
                            .to_string(),
                        first: (sa.origin.clone(), words(sa), sa.weight),
                        second: (sb.origin.clone(), words(sb), sb.weight),
                    });
                }
            }
        }
        out
    }

    #[test]
    fn grouped_conflicts_are_the_pairs_every_pair_finds() {
        for seed in 0..60u64 {
            let mut state = seed.wrapping_mul(2_862_933_555_777_941_757).wrapping_add(3);
            let mut next = move |n: u64| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                state % n
            };
            let mut text = String::from(
                "Engine: rules\nInputVariable: a\n  enabled: true\n  range: 0 1\n  term: x Triangle 0 0.2 0.4\n  term: z Triangle 0.3 0.6 1\nInputVariable: b\n  enabled: true\n  range: 0 1\n  term: x Ramp 0 1\n  term: z Ramp 1 0\n",
            );
            for out in ["y", "w"] {
                text += &format!("OutputVariable: {out}\n  enabled: true\n  range: 0 1\n  aggregation: Maximum\n  defuzzifier: Centroid 100\n  default: nan\n  term: lo Triangle 0 0.2 0.5\n  term: mid Triangle 0.2 0.5 0.8\n  term: hi Triangle 0.5 0.8 1\n");
            }
            text += "RuleBlock: rb\n  enabled: true\n  conjunction: Minimum\n  disjunction: Maximum\n  implication: Minimum\n  activation: General\n";
            let terms = ["lo", "mid", "hi"];
            for _ in 0..(5 + next(40)) {
                let (ta, tb) = (["x", "z"][next(2) as usize], ["x", "z"][next(2) as usize]);
                let mut then = format!("y is {}", terms[next(3) as usize]);
                if next(2) == 0 {
                    then += &format!(" and w is {}", terms[next(3) as usize]);
                }
                text += &match next(3) {
                    0 => format!("  rule: if a is {ta} then {then}\n"),
                    1 => format!("  rule: if b is {tb} and a is {ta} then {then}\n"),
                    _ => format!("  rule: if a is {ta} and b is {tb} then {then}\n"),
                };
            }
            let file = std::path::Path::new("rules.fll");
            let import = crate::formats::import_str(&text, crate::formats::Format::Fll, file)
                .expect("a valid system");
            let loaded = crate::from_system(import.system, "", file).expect("it compiles");
            let grouped = conflicts(&loaded.engine);
            let pairs = conflicts_all_pairs(&loaded.engine);
            assert_eq!(grouped, pairs, "seed {seed}");
            if seed == 0 {
                assert!(!pairs.is_empty(), "some seeds give conflicts");
            }
        }
    }

    #[test]
    fn the_sweep_finds_the_candidates_every_pair_finds() {
        // Also far from 0, where 1e-9 of the universe's width is below its numbers' rounding.
        for (seed, offset) in (0..200).flat_map(|s| [(s, 0.0), (s, 1e9), (s, -1e12)]) {
            let loaded = random_system(seed, 1 + (seed as usize % 23), offset);
            let sweep = candidates(&loaded.engine, 0).expect("piecewise linear");
            let pairs = candidates_all_pairs(&loaded.engine, 0).expect("piecewise linear");
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&sweep), bits(&pairs), "seed {seed}, offset {offset}");
        }
    }
}
