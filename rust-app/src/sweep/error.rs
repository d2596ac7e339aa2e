//! Errors of a sweep that cannot start: a sweep file or a base case that cannot be used, or a
//! run directory that cannot be written. Each names the file, and where it applies the
//! dotted key, the value and what was expected. (A run that fails is not an error of the
//! sweep: it is a [`super::RunStatus::Failed`] and the other runs go on.)

use capsule_case::case::CaseError;
use std::path::PathBuf;

/// A sweep that cannot be expanded or whose results cannot be written.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error("{}: cannot read the sweep file: {cause}", path.display())]
    Read {
        path: PathBuf,
        cause: std::io::Error,
    },
    /// TOML syntax or a wrong type (the message is toml's).
    #[error("{}: {message}", path.display())]
    Syntax { path: PathBuf, message: String },
    /// A key of the sweep file itself (`base`, `grid`, `set`, `name`, `fluid`) is wrong.
    #[error("{}: `{key}` = {value}: expected {expected}", path.display())]
    Invalid {
        path: PathBuf,
        key: String,
        value: String,
        expected: String,
    },
    /// The base case does not read or does not validate on its own.
    #[error("{}: `base`: the base case is not valid: {cause}", path.display())]
    Base {
        path: PathBuf,
        cause: Box<CaseError>,
    },
    /// A dotted key of `[grid]` or `[set]` cannot be set into the case: its path runs
    /// through a value that is not a table, or indexes past an array of tables.
    #[error("{}: `{table}.\"{key}\"`: cannot set `{key}` in the case: {reason}", path.display())]
    KeyPath {
        path: PathBuf,
        table: &'static str,
        key: String,
        reason: super::grid::NotATable,
    },
    /// A run's case does not validate. `key` is the sweep key the case error is about (an
    /// unknown key, a value out of range), when it is one of the sweep's keys.
    #[error("{}: {}run `{run}`: {cause}", path.display(), KeyPrefix(key.as_deref()))]
    Case {
        path: PathBuf,
        key: Option<String>,
        run: String,
        cause: Box<CaseError>,
    },
    /// Two runs of the grid have the same run id (a value listed twice, or two values that
    /// print the same).
    #[error("{}: runs {first} and {second} of the grid both have the id `{id}`: expected distinct values in each `[grid]` list", path.display())]
    DuplicateRun {
        path: PathBuf,
        id: String,
        first: usize,
        second: usize,
    },
    /// A file of the sweep directory cannot be written or read.
    #[error("{}: cannot {action}: {cause}", path.display())]
    Io {
        path: PathBuf,
        action: &'static str,
        cause: std::io::Error,
    },
}

impl SweepError {
    /// The dotted key the error is about, if any.
    pub fn key(&self) -> Option<&str> {
        match self {
            SweepError::Invalid { key, .. } | SweepError::KeyPath { key, .. } => Some(key),
            SweepError::Case { key, .. } => key.as_deref(),
            _ => None,
        }
    }

    /// Whether the error is the user's input (the CLI exits 2) rather than the file system.
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, SweepError::Io { .. })
    }
}

struct KeyPrefix<'a>(Option<&'a str>);

impl std::fmt::Display for KeyPrefix<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.0 {
            Some(key) => write!(f, "`{key}`: "),
            None => Ok(()),
        }
    }
}
