//! Errors of the sensor-model crate.

use std::path::PathBuf;

/// A sensor parameter file that cannot be used: which file, which field, what was expected.
/// Opaque, as urdf-rs's error is: its kind is private, so a new kind of failure is not a
/// breaking change.
#[derive(Debug, thiserror::Error)]
#[error(transparent)]
pub struct ParamError(#[from] Kind);

impl ParamError {
    /// Whether the file could not be read at all (as opposed to read and found wrong).
    pub fn is_unreadable(&self) -> bool {
        matches!(self.0, Kind::Io { .. })
    }
}

/// The kinds of [`ParamError`].
#[derive(Debug, thiserror::Error)]
pub(crate) enum Kind {
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not valid TOML for this sensor's parameters.
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message, naming the field.
        message: String,
    },
    /// A parameter is outside its physical range.
    #[error("{path}: field `{field}`: expected {expected}, got {got}")]
    OutOfRange {
        /// The file (or `<built-in>`).
        path: PathBuf,
        /// The offending field.
        field: String,
        /// The accepted range, in words with units.
        expected: String,
        /// The value found.
        got: String,
    },
}
