//! The package's exceptions and the one mapping of the CLI's and the core's errors onto them.

use accelcal_cli::failure::Failure;
use pyo3::PyErr;
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use std::sync::{Arc, Mutex};

create_exception!(
    accelcal,
    AccelcalError,
    PyValueError,
    "Bad input or options: the message names the file and line, the row, or the keyword argument."
);
create_exception!(
    accelcal,
    RefusedError,
    AccelcalError,
    "The data does not fit its plan (a session finding of severity error); the message names the plan to try."
);

/// A failure of the CLI's reading or of the record, as an `AccelcalError`.
pub fn failure(failure: Failure) -> PyErr {
    AccelcalError::new_err(pythonic(&failure.message))
}

/// A refusal: the data does not fit its plan.
pub fn refused(message: &str) -> PyErr {
    RefusedError::new_err(pythonic(message))
}

/// A core error, as an `AccelcalError`.
pub fn core(error: accelcal::Error) -> PyErr {
    AccelcalError::new_err(pythonic(&error.to_string()))
}

/// A message of ours, as an `AccelcalError`.
pub fn message(text: impl Into<String>) -> PyErr {
    AccelcalError::new_err(text.into())
}

/// The CLI's words for options in keyword form: `--plan tumble6` becomes `plan="tumble6"`, and
/// `--max-error` becomes `max_error`.
pub fn pythonic(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find("--") {
        let (before, flag_and_after) = rest.split_at(start);
        out.push_str(before);
        let after = &flag_and_after[2..];
        let name_len = after.find(|c: char| !(c.is_ascii_lowercase() || c == '-')).unwrap_or(after.len());
        let name = &after[..name_len];
        if name.is_empty() || !name.starts_with(|c: char| c.is_ascii_lowercase()) {
            out.push_str("--");
            rest = after;
            continue;
        }
        let keyword = name.trim_end_matches('-').replace('-', "_");
        let tail = &after[name_len..];
        // `--plan NAME`: the name a preset or a word; quoted as a Python string.
        if keyword == "plan"
            && let Some(value) = tail.strip_prefix(' ')
        {
            let value_len = value
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '.'))
                .unwrap_or(value.len());
            if value_len > 0 && !value[..value_len].eq_ignore_ascii_case("name") {
                out.push_str(&format!("plan=\"{}\"", &value[..value_len]));
                rest = &value[value_len..];
                continue;
            }
        }
        out.push_str(&keyword);
        rest = tail;
    }
    out.push_str(rest);
    out
}

/// A Python exception raised where the library runs without the GIL (the progress callback, or a
/// signal such as Ctrl-C), kept to be raised again once the GIL is back.
#[derive(Debug, Clone, Default)]
pub struct Pending(Arc<Mutex<Option<PyErr>>>);

impl Pending {
    /// Keeps `error` (the first one) and returns the failure that stops the reading.
    pub fn keep(&self, error: PyErr) -> Failure {
        if let Ok(mut slot) = self.0.lock()
            && slot.is_none()
        {
            *slot = Some(error);
        }
        Failure::input("interrupted")
    }

    /// The exception kept, if any.
    pub fn take(&self) -> Option<PyErr> {
        self.0.lock().ok().and_then(|mut slot| slot.take())
    }
}

#[cfg(test)]
mod tests {
    use super::pythonic;

    #[test]
    fn flags_read_as_keywords() {
        let check = |cli: &str, python: &str| assert_eq!(pythonic(cli), python, "{cli}");
        check(
            "try a centrifuge plan such as --plan centrifuge12",
            "try a centrifuge plan such as plan=\"centrifuge12\"",
        );
        check("try --plan tumble6, or --plan free for", "try plan=\"tumble6\", or plan=\"free\" for");
        check("invalid --max-error: must be > 0", "invalid max_error: must be > 0");
        check("this command needs --plan NAME|FILE", "this command needs plan NAME|FILE");
        check("a -- b", "a -- b");
    }
}
