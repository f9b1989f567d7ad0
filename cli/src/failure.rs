//! How the CLI fails: a message for stderr and an exit code.
//!
//! Exit codes: 0 success, 1 bad input (the message names the file and the line and column, or the
//! parameter), 2 usage (clap's own errors, and option combinations that make no sense).

use std::fmt;
use std::path::Path;

/// Exit code for bad input.
pub const BAD_INPUT: u8 = 1;
/// Exit code for a usage error.
pub const USAGE: u8 = 2;

#[derive(Debug)]
pub struct Failure {
    pub message: String,
    pub code: u8,
}

pub type CliResult<T = ()> = Result<T, Failure>;

impl Failure {
    /// Bad input not tied to a file (an option's value, a combination of inputs).
    pub fn input(message: impl Into<String>) -> Failure {
        Failure { message: message.into(), code: BAD_INPUT }
    }

    /// Options that do not go together.
    pub fn usage(message: impl Into<String>) -> Failure {
        Failure { message: message.into(), code: USAGE }
    }

    /// An error of the core about the contents of `path`: `path: line 3, column 5: ...`.
    pub fn in_file(path: &Path, error: accelcal::Error) -> Failure {
        Failure::input(format!("{}: {error}", path.display()))
    }

    /// A failed read or write of `path`.
    pub fn io(path: &Path, action: &str, error: std::io::Error) -> Failure {
        Failure::input(format!("{}: cannot {action}: {error}", path.display()))
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

/// Adds a file name to core errors.
pub trait InFile<T> {
    fn in_file(self, path: &Path) -> CliResult<T>;
}

impl<T> InFile<T> for accelcal::Result<T> {
    fn in_file(self, path: &Path) -> CliResult<T> {
        self.map_err(|error| Failure::in_file(path, error))
    }
}

/// Core errors about options or combined inputs, without a file.
pub trait Plain<T> {
    fn plain(self) -> CliResult<T>;
}

impl<T> Plain<T> for accelcal::Result<T> {
    fn plain(self) -> CliResult<T> {
        self.map_err(|error| Failure::input(error.to_string()))
    }
}
