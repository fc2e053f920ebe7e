//! Errors and warnings of loading and evaluating a fuzzy system.

use std::fmt;
use std::path::PathBuf;

/// One thing wrong with a ruleset, at a position in its source.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// Line of the offending item, from 1.
    pub line: usize,
    /// Column of the offending item, from 1.
    pub column: usize,
    /// Where in the system, as `rules[0].cells[NS][PM]` or `inputs[1] 'EOA'.terms[2]`.
    pub path: String,
    /// What is wrong, naming the values involved.
    pub message: String,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}: {}: {}",
            self.line, self.column, self.path, self.message
        )
    }
}

/// Why a ruleset could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be read.
    #[error("{}: cannot read: {source}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The operating system's reason.
        #[source]
        source: std::io::Error,
    },
    /// The text is not RON of the ruleset's shape (ron's own message, with its span).
    #[error("{}:{line}:{column}: {message}", file.display())]
    Syntax {
        /// The file.
        file: PathBuf,
        /// Line, from 1.
        line: usize,
        /// Column, from 1.
        column: usize,
        /// ron's description, which names the field or variant involved.
        message: String,
    },
    /// The text parsed, but the system it describes is not valid.
    #[error("{}", invalid_message(file, problems))]
    Invalid {
        /// The file.
        file: PathBuf,
        /// Every problem found, in source order.
        problems: Vec<Problem>,
    },
}

fn invalid_message(file: &std::path::Path, problems: &[Problem]) -> String {
    let n = problems.len();
    let mut s = format!(
        "{}: invalid ruleset ({n} problem{})",
        file.display(),
        if n == 1 { "" } else { "s" }
    );
    for p in problems {
        s.push_str(&format!("\n  {}:{p}", file.display()));
    }
    s
}

/// A condition that does not stop loading but deserves the user's attention.
#[derive(Debug, Clone, PartialEq)]
pub struct Warning {
    /// Where, as for a [`Problem`].
    pub path: String,
    /// What was noticed.
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "warning: {}: {}", self.path, self.message)
    }
}

/// Why one evaluation produced no value.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum EvalError {
    /// An input value was NaN.
    #[error("input '{input}' is NaN")]
    NanInput {
        /// The input's name.
        input: String,
    },
    /// The number of values given differs from the number of inputs or outputs.
    #[error("expected {expected} {what}, got {got}")]
    Arity {
        /// `inputs` or `outputs`.
        what: &'static str,
        /// How many the system has.
        expected: usize,
        /// How many were given.
        got: usize,
    },
    /// Rules concluding this output fired but its defuzzifier found no value (an aggregated
    /// set that is zero at every sample): the output is NaN, as fuzzylite computes it.
    #[error("rules fired for output '{output}' but its aggregated set is empty: its value is NaN")]
    EmptySet {
        /// The output's name.
        output: String,
    },
    /// No rule concluding this output fired and the output has no default value.
    #[error("no rule fired for output '{output}' and it has no default")]
    NoRuleFired {
        /// The output's name.
        output: String,
    },
}
