//! Loading and checking sensor parameter files (TOML, SI units unless a field says otherwise).

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;

use crate::error::ParamError;

/// Reads a TOML parameter file into `T`; unknown or mistyped fields name the file and field.
pub fn load_toml<T: DeserializeOwned>(path: &Path) -> Result<T, ParamError> {
    let text = std::fs::read_to_string(path).map_err(|source| {
        ParamError::from(crate::error::Kind::Io {
            path: path.to_path_buf(),
            source,
        })
    })?;
    parse_toml(&text, path)
}

/// Parses TOML `text` that came from `origin` (used in messages).
pub fn parse_toml<T: DeserializeOwned>(text: &str, origin: &Path) -> Result<T, ParamError> {
    toml::from_str(text).map_err(|e| {
        ParamError::from(crate::error::Kind::Parse {
            path: origin.to_path_buf(),
            message: one_line(&e.to_string()),
        })
    })
}

/// Collapses a multi-line parser message (TOML errors quote the source) into one line.
pub(crate) fn one_line(msg: &str) -> String {
    let mut parts = msg.lines().map(str::trim).filter(|l| {
        !l.is_empty() && !l.starts_with('|') && !l.chars().all(|c| c == '^' || c == ' ')
    });
    let mut out = String::new();
    for p in parts.by_ref() {
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(
            p.trim_start_matches(|c: char| c.is_ascii_digit() || c == '|')
                .trim(),
        );
    }
    out
}

/// Range checks for one parameter file, collecting the first violation.
#[derive(Debug)]
pub struct Checker {
    path: PathBuf,
    error: Option<ParamError>,
}

impl Checker {
    /// Checks for the parameters that came from `path`.
    pub fn new(path: &Path) -> Self {
        Self {
            path: path.to_path_buf(),
            error: None,
        }
    }

    fn fail(&mut self, field: &str, expected: String, got: String) {
        if self.error.is_none() {
            self.error = Some(ParamError::from(crate::error::Kind::OutOfRange {
                path: self.path.clone(),
                field: field.into(),
                expected,
                got,
            }));
        }
    }

    /// `lo < v <= hi` (a positive physical quantity with an upper plausibility bound).
    pub fn positive(&mut self, field: &str, v: f64, hi: f64, unit: &str) -> &mut Self {
        if !(v.is_finite() && v > 0.0 && v <= hi) {
            self.fail(field, format!("a value in (0, {hi}] {unit}"), v.to_string());
        }
        self
    }

    /// `lo <= v <= hi`.
    pub fn within(&mut self, field: &str, v: f64, lo: f64, hi: f64, unit: &str) -> &mut Self {
        if !(v.is_finite() && v >= lo && v <= hi) {
            self.fail(
                field,
                format!("a value in [{lo}, {hi}] {unit}"),
                v.to_string(),
            );
        }
        self
    }

    /// An integer count in `lo..=hi`.
    pub fn count(&mut self, field: &str, v: usize, lo: usize, hi: usize) -> &mut Self {
        if v < lo || v > hi {
            self.fail(field, format!("an integer in [{lo}, {hi}]"), v.to_string());
        }
        self
    }

    /// A custom condition.
    pub fn require(&mut self, field: &str, ok: bool, expected: &str, got: String) -> &mut Self {
        if !ok {
            self.fail(field, expected.into(), got);
        }
        self
    }

    /// The first violation, if any.
    pub fn finish(&mut self) -> Result<(), ParamError> {
        match self.error.take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

/// The origin name used for built-in (compiled-in) parameters.
pub fn builtin(name: &str) -> PathBuf {
    PathBuf::from(format!("<built-in {name}>"))
}

/// A sensor's parameter file: its name, the shipped copy, and its physical range checks.
pub trait SensorParams: DeserializeOwned + Sized {
    /// File name under `assets/sensors/`.
    const FILE: &'static str;
    /// The text of the shipped file (compiled in).
    const SHIPPED: &'static str;

    /// Checks every field against its physical range; `origin` names the file in errors.
    fn validate(&self, origin: &Path) -> Result<(), ParamError>;

    /// The shipped parameters.
    fn builtin() -> Self {
        let origin = builtin(Self::FILE);
        let p: Self = parse_toml(Self::SHIPPED, &origin)
            .unwrap_or_else(|e| panic!("the shipped {} does not parse: {e}", Self::FILE));
        p.validate(&origin)
            .unwrap_or_else(|e| panic!("the shipped {} is out of range: {e}", Self::FILE));
        p
    }

    /// Loads and validates a parameter file.
    fn load(path: &Path) -> Result<Self, ParamError> {
        let p: Self = load_toml(path)?;
        p.validate(path)?;
        Ok(p)
    }
}
