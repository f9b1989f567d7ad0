//! The one error type of the core.
//!
//! The core does not know file names: the edge (CLI, wasm) prefixes them.

use std::fmt;

/// A place in a text input: 1-based line and column (column in fields, or bytes where stated).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Location {
    pub line: u64,
    pub column: Option<u64>,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.column {
            Some(column) => write!(f, "line {}, column {}", self.line, column),
            None => write!(f, "line {}", self.line),
        }
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// Malformed input text at a known place.
    #[error("{location}: {message}")]
    Parse { location: Location, message: String },
    /// Malformed input without a line structure (JSON, TOML, whole-file problems).
    #[error("{0}")]
    Format(String),
    /// A plan, option or parameter value out of its domain.
    #[error("invalid {parameter}: {message}")]
    InvalidParameter { parameter: String, message: String },
    /// The data cannot determine these parameters.
    #[error("the data cannot determine {}: {reason}", parameters.join(", "))]
    Undetermined { parameters: Vec<String>, reason: String },
    /// Something in the data makes the requested computation impossible (singular matrix, no plateaus...).
    #[error("{0}")]
    Data(String),
}

impl Error {
    pub fn parse(line: u64, column: Option<u64>, message: impl Into<String>) -> Error {
        Error::Parse { location: Location { line, column }, message: message.into() }
    }

    pub fn invalid(parameter: impl Into<String>, message: impl Into<String>) -> Error {
        Error::InvalidParameter { parameter: parameter.into(), message: message.into() }
    }

    pub fn data(message: impl Into<String>) -> Error {
        Error::Data(message.into())
    }

    /// The error with `context` ("joint fit of a.csv, b.csv") put before its message, as data.
    pub fn context(self, context: impl fmt::Display) -> Error {
        Error::Data(format!("{context}: {self}"))
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
