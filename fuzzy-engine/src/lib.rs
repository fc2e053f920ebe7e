//! A general, data-driven Mamdani fuzzy inference engine.
//!
//! A system is data: linguistic variables with universes and terms, operators, and rules in
//! table or list form, written in RON and loaded at run time, so that rule tables change without
//! recompiling. Loading validates every name and shape and reports each problem with its file,
//! line and column; the validated system is compiled into an [`Engine`] whose rules are index
//! arrays, and evaluation through a [`Scratch`] allocates nothing.
//!
//! ```
//! use fuzzy_engine::load_str;
//!
//! let text = r#"(
//!     name: "tiny",
//!     inputs: [(name: "e", universe: (min: -1.0, max: 1.0), terms: [
//!         (name: "N", mf: Triangle(a: -2.0, b: -1.0, c: 1.0)),
//!         (name: "P", mf: Triangle(a: -1.0, b: 1.0, c: 2.0)),
//!     ])],
//!     outputs: [(name: "u", universe: (min: -1.0, max: 1.0), defuzzifier: WeightedAverage, terms: [
//!         (name: "N", mf: Triangle(a: -2.0, b: -1.0, c: 0.0)),
//!         (name: "P", mf: Triangle(a: 0.0, b: 1.0, c: 2.0)),
//!     ])],
//!     rules: [
//!         Rule(if: Is("e", "N"), then: [("u", "N")]),
//!         Rule(if: Is("e", "P"), then: [("u", "P")]),
//!     ],
//! )"#;
//! let loaded = load_str(text, "tiny.ron")?;
//! let mut eval = loaded.evaluator();
//! let u = eval.evaluate(&[0.5])?[0];
//! assert!((u - 0.5).abs() < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Conventions
//! - Integral defuzzifiers sample the output universe at `resolution` midpoints (fuzzylite's
//!   convention); term-peak defuzzifiers ([`Defuzzifier::WeightedAverage`], the paper's eq 3-5
//!   with its denominator read as the sum of memberships) use each term's peak.
//! - Inputs outside their universe are clamped and flagged in [`EvalStatus`]; a NaN input is an
//!   [`EvalError`], never a NaN output.
//!
//! # Hand-written parts
//! The engine itself (no maintained Rust crate implements Mamdani inference with these operators,
//! table rules and position-carrying validation), and a small RON structure scanner
//! ([`span`]) that finds the line and column of a validated item, since serde keeps no spans.

#![deny(missing_docs)]
#![cfg_attr(not(test), warn(clippy::unwrap_used, clippy::expect_used))]

pub mod analysis;
pub mod engine;
pub mod error;
pub mod formats;
pub mod formula;
pub mod membership;
pub mod operators;
/// Source positions of RON values (the workspace's `ron-span` crate).
pub use ron_span as span;
pub mod surface;
pub mod system;
mod validate;

use std::path::{Path, PathBuf};
use std::sync::Arc;

pub use analysis::Analysis;
pub use engine::{Engine, EvalStatus, Explanation, RuleOrigin, RuleShape, Scratch};
pub use error::{EvalError, LoadError, Problem, Warning};
pub use formats::{load_path, Format};
pub use membership::MembershipFunction;
pub use operators::{Activation, Aggregation, Comparison, Implication, Operators, SNorm, TNorm};
pub use surface::{Surface, SurfaceTable};
pub use system::{
    Antecedent, Defuzzifier, Hedge, InputVariable, OutputVariable, Promises, Rule, RuleBlock,
    RuleItem, RuleTable, Semantics, System, Term, Universe, Weighting, MAX_NESTING,
};
pub use validate::MAX_RESOLUTION;

/// A loaded ruleset: the system as written, its compiled engine and the warnings of loading.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// Where it came from.
    pub file: PathBuf,
    /// The system as parsed.
    pub system: System,
    /// The compiled engine, shared by evaluators.
    pub engine: Arc<Engine>,
    /// Conditions worth a look that did not stop loading.
    pub warnings: Vec<Warning>,
}

impl Loaded {
    /// An evaluator with its own buffers over the shared engine.
    #[must_use]
    pub fn evaluator(&self) -> Evaluator {
        Evaluator::new(Arc::clone(&self.engine))
    }
}

/// The RON options rulesets are read with: newtype variants unwrapped, so a file writes
/// `Table(rows: ...)` rather than `Table((rows: ...))`, and optional fields given without
/// `Some(...)` (`default: 0.0`).
#[must_use]
pub fn ron_options() -> ron::Options {
    use ron::extensions::Extensions;
    ron::Options::default()
        .with_default_extension(Extensions::UNWRAP_VARIANT_NEWTYPES | Extensions::IMPLICIT_SOME)
}

/// Parses, validates and compiles a ruleset from text; `file` names it in messages.
///
/// # Errors
/// [`LoadError::Syntax`] with ron's position and message, or [`LoadError::Invalid`] with every
/// problem found.
pub fn load_str(text: &str, file: impl AsRef<Path>) -> Result<Loaded, LoadError> {
    let file = file.as_ref().to_path_buf();
    let system: System = ron_options()
        .from_str(text)
        .map_err(|e| LoadError::Syntax {
            file: file.clone(),
            line: e.span.start.line,
            column: e.span.start.col,
            message: span::name_position(text, e.span.start.line, e.span.start.col, &e.code),
        })?;
    from_system(system, text, file)
}

/// Validates and compiles a system built in code or by an importer; `source` is its RON text
/// when there is one (for positions), or empty.
///
/// # Errors
/// [`LoadError::Invalid`] with every problem found.
pub fn from_system(
    system: System,
    source: &str,
    file: impl AsRef<Path>,
) -> Result<Loaded, LoadError> {
    let map = span::SourceMap::new(source);
    from_system_located(system, &|segs| map.locate(segs), file)
}

/// [`from_system`] for a system read from another format, whose items `locate` finds at the
/// lines they were read from ([`formats::Import::positions`]).
///
/// # Errors
/// As [`from_system`].
pub fn from_system_located(
    system: System,
    locate: &dyn Fn(&[span::Seg]) -> span::Position,
    file: impl AsRef<Path>,
) -> Result<Loaded, LoadError> {
    let file = file.as_ref().to_path_buf();
    let warnings = validate::validate(&system, locate).map_err(|problems| LoadError::Invalid {
        file: file.clone(),
        problems,
    })?;
    let engine = Arc::new(Engine::compile(&system));
    Ok(Loaded {
        file,
        system,
        engine,
        warnings,
    })
}

/// Reads, validates and compiles a ruleset file.
///
/// # Errors
/// As [`load_str`], plus [`LoadError::Io`] when the file cannot be read.
pub fn load_file(path: impl AsRef<Path>) -> Result<Loaded, LoadError> {
    let path = path.as_ref();
    let text = ron_span::input::read_text(path).map_err(|source| LoadError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    load_str(&text, path)
}

/// An engine with its own evaluation buffers: the convenient way to evaluate repeatedly.
#[derive(Debug, Clone)]
pub struct Evaluator {
    engine: Arc<Engine>,
    scratch: Scratch,
    outputs: Vec<f64>,
    status: EvalStatus,
}

impl Evaluator {
    /// Buffers for `engine`.
    #[must_use]
    pub fn new(engine: Arc<Engine>) -> Self {
        let scratch = engine.scratch();
        let outputs = vec![0.0; engine.outputs().len()];
        Self {
            engine,
            scratch,
            outputs,
            status: EvalStatus::default(),
        }
    }

    /// The engine evaluated.
    #[must_use]
    pub fn engine(&self) -> &Arc<Engine> {
        &self.engine
    }

    /// Evaluates `inputs`; the outputs, in output order, borrow the evaluator's buffer.
    ///
    /// # Errors
    /// As [`Engine::evaluate`].
    pub fn evaluate(&mut self, inputs: &[f64]) -> Result<&[f64], EvalError> {
        self.status = self
            .engine
            .evaluate(inputs, &mut self.outputs, &mut self.scratch)?;
        Ok(&self.outputs)
    }

    /// The status of the last successful evaluation (which inputs were clamped).
    #[must_use]
    pub fn status(&self) -> EvalStatus {
        self.status
    }
}
