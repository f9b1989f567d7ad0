//! Writing to stdout and to files.
//!
//! stdout is written with `write_all`, never `println!`, so a closed pipe (`accelcal ... | head`) ends
//! the program quietly instead of panicking.

use crate::failure::{CliResult, Failure};
use std::io::{ErrorKind, Write};
use std::path::Path;

/// Prints `text` to stdout. A closed pipe is not an error.
pub fn print(text: &str) -> CliResult {
    let mut stdout = std::io::stdout().lock();
    match stdout.write_all(text.as_bytes()).and_then(|()| stdout.flush()) {
        Ok(()) => Ok(()),
        Err(error) if error.kind() == ErrorKind::BrokenPipe => Ok(()),
        Err(error) => Err(Failure::input(format!("cannot write to standard output: {error}"))),
    }
}

/// Writes a whole file.
pub fn write_file(path: &Path, contents: &[u8]) -> CliResult {
    std::fs::write(path, contents).map_err(|error| Failure::io(path, "write", error))
}

/// Prints a note to stderr unless quiet.
pub fn note(quiet: bool, text: &str) {
    if !quiet {
        let mut stderr = std::io::stderr().lock();
        let _ = stderr.write_all(text.as_bytes());
        if !text.ends_with('\n') {
            let _ = stderr.write_all(b"\n");
        }
    }
}
