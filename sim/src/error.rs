//! [`SimError`]: every way loading assets or running a grasp can fail, each a one-line message
//! that names the file (or config), the field and what was expected.

use std::path::{Path, PathBuf};

/// An error of the simulation crate. Its `Display` is one line naming the file (or config),
/// the field and what was expected. Opaque, as urdf-rs's error is: its kind is private, so a
/// new kind of failure is not a breaking change.
#[derive(Debug, thiserror::Error)]
#[error(transparent)]
pub struct SimError(#[from] Kind);

impl SimError {
    /// Whether a file could not be read at all (as opposed to read and found wrong).
    pub fn is_unreadable(&self) -> bool {
        matches!(self.0, Kind::Io { .. })
    }
}

/// The kinds of [`SimError`].
#[derive(Debug, thiserror::Error)]
pub(crate) enum Kind {
    /// A file could not be read.
    #[error("{}: cannot read: {reason}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        reason: String,
    },
    /// A file is not well-formed (XML or TOML syntax, or a field of the wrong type).
    #[error("{}: malformed {format}: {reason}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// "URDF" or "TOML".
        format: &'static str,
        /// The parser's message, on one line.
        reason: String,
    },
    /// A file parsed but one of its fields holds a value the simulation cannot use.
    #[error("{}: {field}: expected {expected}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Where in the file: e.g. `joint "panda_finger_joint2".mimic.joint`.
        field: String,
        /// What was expected, and what was found.
        expected: String,
    },
    /// An indentor was asked for by a name the catalogue does not hold.
    #[error("{}: no indentor named \"{name}\"; known: {}", path.display(), known.join(", "))]
    UnknownIndentor {
        /// The catalogue file.
        path: PathBuf,
        /// The name asked for.
        name: String,
        /// The names the catalogue holds.
        known: Vec<String>,
    },
    /// A protocol or physics configuration value is out of range.
    #[error("protocol config: {field}: expected {expected}")]
    Config {
        /// The field, e.g. `force_range`.
        field: String,
        /// What was expected, and what was found.
        expected: String,
    },
    /// The scene cannot be built for this gripper and indentor (e.g. the object does not fit).
    #[error("scene: {0}")]
    Scene(String),
}

impl SimError {
    pub(crate) fn invalid(
        path: &Path,
        field: impl Into<String>,
        expected: impl Into<String>,
    ) -> Self {
        SimError::from(Kind::Invalid {
            path: path.to_path_buf(),
            field: field.into(),
            expected: expected.into(),
        })
    }

    pub(crate) fn config(field: impl Into<String>, expected: impl Into<String>) -> Self {
        SimError::from(Kind::Config {
            field: field.into(),
            expected: expected.into(),
        })
    }

    pub(crate) fn io(path: &Path, err: &std::io::Error) -> Self {
        SimError::from(Kind::Io {
            path: path.to_path_buf(),
            reason: err.to_string(),
        })
    }
}

/// Squeezes a (possibly multi-line) parser message onto one line.
pub(crate) fn one_line(msg: &str) -> String {
    msg.split_whitespace().collect::<Vec<_>>().join(" ")
}
