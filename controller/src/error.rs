//! Errors of the controller crate and the `vpt` command.

use std::path::PathBuf;

/// What can go wrong in a `vpt` command.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A ruleset failed to load (its message has file, line and column).
    #[error(transparent)]
    Load(#[from] fuzzy_engine::LoadError),
    /// An evaluation failed.
    #[error(transparent)]
    Eval(#[from] fuzzy_engine::EvalError),
    /// The command line or its input data asked for something impossible.
    #[error("{0}")]
    Usage(String),
    /// Reading or writing a stream or file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or stream (`-` for standard streams).
        path: PathBuf,
        /// The reason.
        #[source]
        source: std::io::Error,
    },
    /// Drawing a picture failed.
    #[error("cannot draw {}: {message}", path.display())]
    Plot {
        /// The picture's file.
        path: PathBuf,
        /// The drawing library's reason.
        message: String,
    },
}

/// Result of the controller crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An I/O error on the standard streams.
    pub(crate) fn stdio(source: std::io::Error) -> Self {
        Self::Io {
            path: PathBuf::from("-"),
            source,
        }
    }
}
