//! The field's formats: fuzzylite's FLL, MATLAB's FIS and IEC 61131-7 FCL, read into the
//! engine's own [`System`], and FLL and FIS written from it.
//!
//! Hand-written: no Rust crate reads or writes any of these formats. Each importer picks the
//! defuzzification semantics of its format's origin ([`Semantics::Fuzzylite`] for FLL and FCL,
//! [`Semantics::Matlab`] for FIS); [`Import::with_semantics`] overrides it. Constructs the engine
//! does not have (Takagi-Sugeno terms, hedged consequents, other activation methods, term
//! heights) are refused by name with their line, never silently read as something else.

pub mod fcl;
pub mod fis;
pub mod fll;
mod rules;

use std::path::{Path, PathBuf};

use crate::error::LoadError;
use crate::operators::{Aggregation, Implication, SNorm, TNorm};
use crate::span::{Position, Seg};
use crate::system::{Defuzzifier, Semantics, System, Universe};
use crate::Loaded;

/// A ruleset file format, known by its extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// vpt's own RON rulesets (`.ron`).
    Ron,
    /// fuzzylite language (`.fll`).
    Fll,
    /// MATLAB Fuzzy Logic Toolbox (`.fis`).
    Fis,
    /// IEC 61131-7 Fuzzy Control Language (`.fcl`).
    Fcl,
}

impl Format {
    /// The format of `path` from its extension (case-insensitive); `None` for others.
    #[must_use]
    pub fn of(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "ron" => Some(Self::Ron),
            "fll" => Some(Self::Fll),
            "fis" => Some(Self::Fis),
            "fcl" => Some(Self::Fcl),
            _ => None,
        }
    }

    /// The usual extension.
    #[must_use]
    pub fn extension(self) -> &'static str {
        match self {
            Self::Ron => "ron",
            Self::Fll => "fll",
            Self::Fis => "fis",
            Self::Fcl => "fcl",
        }
    }
}

/// A system read from a foreign format.
#[derive(Debug, Clone, PartialEq)]
pub struct Import {
    /// The system.
    pub system: System,
    /// What the format could not say and the importer chose (shown to the user).
    pub notes: Vec<String>,
    /// Where in the file the system's items were read: a meaning error (a duplicate term, a
    /// Gaussian of sigma 0) is located at its item's line, not at 1:1.
    pub positions: Positions,
}

/// The lines an importer read a system's items from: its variables, terms and rules, each by
/// its path in the system (`inputs[0].terms[2]`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Positions {
    items: Vec<(Vec<Seg>, Position)>,
}

/// The column, from 1, where a line's text begins: an item read from the line is located
/// there.
pub(crate) fn text_column(line: &str) -> usize {
    line.chars().take_while(|c| c.is_whitespace()).count() + 1
}

impl Positions {
    /// Records that the item at `path` was read at `line` and `column` (from 1).
    pub fn record(&mut self, path: Vec<Seg>, line: usize, column: usize) {
        self.items.push((path, Position { line, column }));
    }

    /// Records variable `index` of `field` (`"inputs"` or `"outputs"`), read at `(line,
    /// column)`.
    pub fn variable(&mut self, field: &'static str, index: usize, (line, column): (usize, usize)) {
        self.record(vec![Seg::Field(field), Seg::Index(index)], line, column);
    }

    /// Records term `term` of variable `index` of `field`, read at `(line, column)`.
    pub fn term(
        &mut self,
        field: &'static str,
        (index, term): (usize, usize),
        (line, column): (usize, usize),
    ) {
        let path = vec![
            Seg::Field(field),
            Seg::Index(index),
            Seg::Field("terms"),
            Seg::Index(term),
        ];
        self.record(path, line, column);
    }

    /// Records the system's rule `index` (of its own rules, not a block's), read at `(line,
    /// column)`.
    pub fn rule(&mut self, index: usize, (line, column): (usize, usize)) {
        self.record(vec![Seg::Field("rules"), Seg::Index(index)], line, column);
    }

    /// Where the item at `path` was read, or the deepest recorded item it lies in; 1:1 where
    /// none was recorded.
    #[must_use]
    pub fn locate(&self, path: &[Seg]) -> Position {
        self.items
            .iter()
            .filter(|(p, _)| path.starts_with(p))
            .max_by_key(|(p, _)| p.len())
            .map_or(Position { line: 1, column: 1 }, |(_, at)| *at)
    }
}

impl Import {
    /// Validates and compiles the system, its meaning errors located at the lines its items
    /// were read from.
    ///
    /// # Errors
    /// As [`crate::from_system`].
    pub fn load(self, file: impl AsRef<Path>) -> Result<Loaded, LoadError> {
        let positions = self.positions;
        crate::from_system_located(self.system, &|p| positions.locate(p), file)
    }

    /// The same system with every output's semantics replaced, and, when given, every
    /// integral defuzzifier's resolution. fuzzylite semantics include its rule-trigger epsilon
    /// (a rule fires only above 1e-6); the others fire on any positive activation.
    #[must_use]
    pub fn with_semantics(mut self, semantics: Semantics, resolution: Option<usize>) -> Self {
        self.system.operators.activation_threshold = match semantics {
            Semantics::Fuzzylite => fll::FUZZYLITE_EPSILON,
            Semantics::Matlab | Semantics::Exact => 0.0,
        };
        for o in &mut self.system.outputs {
            o.semantics = semantics;
            if let Some(r) = resolution {
                o.defuzzifier = with_resolution(o.defuzzifier, r);
            }
        }
        self
    }
}

/// `d` with its resolution replaced (term-peak defuzzifiers are returned unchanged).
#[must_use]
pub fn with_resolution(d: Defuzzifier, resolution: usize) -> Defuzzifier {
    match d {
        Defuzzifier::Centroid { .. } => Defuzzifier::Centroid { resolution },
        Defuzzifier::Bisector { .. } => Defuzzifier::Bisector { resolution },
        Defuzzifier::MeanOfMaximum { .. } => Defuzzifier::MeanOfMaximum { resolution },
        Defuzzifier::SmallestOfMaximum { .. } => Defuzzifier::SmallestOfMaximum { resolution },
        Defuzzifier::LargestOfMaximum { .. } => Defuzzifier::LargestOfMaximum { resolution },
        other => other,
    }
}

/// Reads `text` in `format`; `file` names it in messages.
///
/// # Errors
/// [`LoadError::Syntax`] with the line and the construct.
pub fn import_str(text: &str, format: Format, file: &Path) -> Result<Import, LoadError> {
    match format {
        Format::Ron => {
            let loaded = crate::load_str(text, file)?;
            Ok(Import {
                system: loaded.system,
                notes: Vec::new(),
                positions: Positions::default(),
            })
        }
        Format::Fll => fll::import(text, file),
        Format::Fis => fis::import(text, file),
        Format::Fcl => fcl::import(text, file),
    }
}

/// Reads, validates and compiles a ruleset in any supported format (chosen by extension).
///
/// # Errors
/// An unknown extension, an unreadable file, or the format's errors.
pub fn load_path(path: impl AsRef<Path>) -> Result<Loaded, LoadError> {
    let path = path.as_ref();
    let format = Format::of(path).ok_or_else(|| LoadError::Syntax {
        file: path.to_path_buf(),
        line: 1,
        column: 1,
        message: "unknown ruleset format: expected the extension .ron, .fll, .fis or .fcl".into(),
    })?;
    if format == Format::Ron {
        return crate::load_file(path);
    }
    let text = ron_span::input::read_text(path).map_err(|source| LoadError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    import_str(&text, format, path)?.load(path)
}

/// The system as a RON ruleset, readable by [`crate::load_str`].
///
/// # Errors
/// Only if serialization fails (it does not for systems the importers make).
pub fn to_ron(system: &System) -> Result<String, ron::Error> {
    let config = ron::ser::PrettyConfig::new()
        .depth_limit(4)
        .struct_names(true);
    crate::ron_options().to_string_pretty(system, config)
}

/// Why a system cannot be written in a format.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("cannot write {format}: {message}")]
pub struct ExportError {
    /// The target format.
    pub format: &'static str,
    /// What it cannot carry.
    pub message: String,
}

/// Writes `system` in `format` (FLL or FIS), with every resolution stated explicitly.
///
/// # Errors
/// A construct the format cannot carry, named.
pub fn export(system: &System, format: Format) -> Result<String, ExportError> {
    let checked = |name: &'static str, text: String| {
        // What this writes, its own importer must read: a name or construct the target
        // format cannot hold is refused here, with the importer's reason, instead of becoming
        // a file that fails where it is read.
        import_str(&text, format, Path::new(name))
            .map(|_| text)
            .map_err(|e| ExportError {
                format: if format == Format::Fll { "FLL" } else { "FIS" },
                message: format!("the file would not read back: {e}"),
            })
    };
    match format {
        Format::Fll => {
            fll_names(system)?;
            checked("<the FLL export>", fll::export(system)?)
        }
        Format::Fis => checked("<the FIS export>", fis::export(system)?),
        Format::Ron => to_ron(system).map_err(|e| ExportError {
            format: "RON",
            message: e.to_string(),
        }),
        Format::Fcl => Err(ExportError {
            format: "FCL",
            message: "FCL is read, not written; export to FLL or FIS".into(),
        }),
    }
}

/// Words that FLL's rules and hedges give a meaning to: no variable or term may be called so.
const FLL_KEYWORDS: [&str; 12] = [
    "if",
    "is",
    "then",
    "and",
    "or",
    "with",
    "not",
    "any",
    "very",
    "somewhat",
    "seldom",
    "extremely",
];

/// Checks that every variable and term name is one fuzzylite can read: letters, digits, `_`
/// and `.` (fuzzylite's `Op::validName` drops anything else), not a rule keyword or hedge.
fn fll_names(system: &System) -> Result<(), ExportError> {
    let check = |what: String, name: &str| {
        let chars_ok = !name.is_empty()
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.');
        if !chars_ok {
            return Err(ExportError {
                format: "FLL",
                message: format!(
                    "{what} '{name}' is not an FLL name: use letters, digits, '_' and '.' only"
                ),
            });
        }
        if FLL_KEYWORDS.contains(&name) {
            return Err(ExportError {
                format: "FLL",
                message: format!("{what} '{name}' is a word of FLL's rules; rename it"),
            });
        }
        Ok(())
    };
    for v in &system.inputs {
        check("input".into(), &v.name)?;
        for t in &v.terms {
            check(format!("term of input {}", v.name), &t.name)?;
        }
    }
    for o in &system.outputs {
        check("output".into(), &o.name)?;
        for t in &o.terms {
            check(format!("term of output {}", o.name), &t.name)?;
        }
    }
    Ok(())
}

pub(crate) fn syntax(file: &Path, line: usize, message: impl Into<String>) -> LoadError {
    syntax_at(file, line, 1, message)
}

/// A syntax error at a known column.
pub(crate) fn syntax_at(
    file: &Path,
    line: usize,
    column: usize,
    message: impl Into<String>,
) -> LoadError {
    LoadError::Syntax {
        file: PathBuf::from(file),
        line,
        column,
        message: message.into(),
    }
}

/// A variable's range as a format writes it, refused where evaluation could not sample it:
/// ends that are not finite or not ordered, or a width that overflows (`-1e308 1e308`).
pub(crate) fn universe(min: f64, max: f64) -> Result<Universe, String> {
    let u = Universe { min, max };
    if !(min.is_finite() && max.is_finite() && min < max) {
        Err(format!(
            "range [{min:?}, {max:?}] must have finite min < max"
        ))
    } else if !u.width().is_finite() {
        Err(format!(
            "range [{min:?}, {max:?}] is too wide: max - min overflows to {}",
            u.width()
        ))
    } else {
        Ok(u)
    }
}

/// fuzzylite's class names of t-norms, and ours.
pub(crate) const T_NORMS: [(&str, TNorm); 7] = [
    ("Minimum", TNorm::Minimum),
    ("AlgebraicProduct", TNorm::AlgebraicProduct),
    ("BoundedDifference", TNorm::BoundedDifference),
    ("DrasticProduct", TNorm::DrasticProduct),
    ("EinsteinProduct", TNorm::EinsteinProduct),
    ("HamacherProduct", TNorm::HamacherProduct),
    ("NilpotentMinimum", TNorm::NilpotentMinimum),
];

/// fuzzylite's class names of s-norms, and ours.
pub(crate) const S_NORMS: [(&str, SNorm); 9] = [
    ("Maximum", SNorm::Maximum),
    ("NormalizedSum", SNorm::NormalizedSum),
    ("UnboundedSum", SNorm::UnboundedSum),
    ("AlgebraicSum", SNorm::ProbabilisticSum),
    ("BoundedSum", SNorm::BoundedSum),
    ("DrasticSum", SNorm::DrasticSum),
    ("EinsteinSum", SNorm::EinsteinSum),
    ("HamacherSum", SNorm::HamacherSum),
    ("NilpotentMaximum", SNorm::NilpotentMaximum),
];

/// fuzzylite's s-norm names usable as aggregation, and ours.
pub(crate) const AGGREGATIONS: [(&str, Aggregation); 10] = [
    ("Maximum", Aggregation::Maximum),
    ("AlgebraicSum", Aggregation::ProbabilisticSum),
    ("BoundedSum", Aggregation::BoundedSum),
    ("UnboundedSum", Aggregation::Sum),
    ("EinsteinSum", Aggregation::EinsteinSum),
    ("HamacherSum", Aggregation::HamacherSum),
    ("DrasticSum", Aggregation::DrasticSum),
    ("NilpotentMaximum", Aggregation::NilpotentMaximum),
    ("NormalizedSum", Aggregation::NormalizedSum),
    ("none", Aggregation::None),
];

/// fuzzylite's implication names (t-norms), and ours.
pub(crate) const IMPLICATIONS: [(&str, Implication); 7] = [
    ("Minimum", Implication::Minimum),
    ("AlgebraicProduct", Implication::Product),
    ("BoundedDifference", Implication::BoundedDifference),
    ("DrasticProduct", Implication::DrasticProduct),
    ("EinsteinProduct", Implication::EinsteinProduct),
    ("HamacherProduct", Implication::HamacherProduct),
    ("NilpotentMinimum", Implication::NilpotentMinimum),
];

pub(crate) fn lookup<T: Copy>(table: &[(&str, T)], name: &str) -> Option<T> {
    table.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
}

pub(crate) fn name_of<T: Copy + PartialEq>(
    table: &[(&'static str, T)],
    value: T,
) -> Option<&'static str> {
    table.iter().find(|(_, v)| *v == value).map(|(n, _)| *n)
}

/// Formats a number so that reading it back gives the same f64.
pub(crate) fn num(v: f64) -> String {
    if v == f64::INFINITY {
        "inf".into()
    } else if v == f64::NEG_INFINITY {
        "-inf".into()
    } else if v.is_nan() {
        "nan".into()
    } else {
        format!("{v:?}")
    }
}

/// Parses a number as the formats write them (`inf`, `-inf`, `nan` included).
pub(crate) fn parse_num(s: &str) -> Option<f64> {
    match s.trim().to_ascii_lowercase().as_str() {
        "inf" | "+inf" | "infinity" => Some(f64::INFINITY),
        "-inf" | "-infinity" => Some(f64::NEG_INFINITY),
        "nan" => Some(f64::NAN),
        t => t.parse().ok(),
    }
}
