//! Project automation: `cargo xtask <command>`.
//!
//! Each command lives in its own module; this file only dispatches.

mod bench;
mod dist;
mod fuzz;
mod imports;
mod postgres;
mod serve;
mod test;
mod tools;

use std::process::ExitCode;

/// What a command returns: `Err` carries the message printed before exiting with status 1.
pub type Outcome = Result<(), String>;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(command) = args.first() else {
        eprintln!("{USAGE}");
        return ExitCode::from(2);
    };
    let rest = &args[1..];
    let outcome = match command.as_str() {
        "test" => test::run(rest),
        "serve" => serve::run(rest),
        "dist" => dist::run(rest),
        "bench" => bench::run(rest),
        // The bench's helper: runs one program and prints the kernel's accounting of it.
        "rusage" => bench::rusage(rest),
        "fuzz" => fuzz::run(rest),
        "--help" | "-h" | "help" => {
            println!("{USAGE}");
            Ok(())
        }
        _ => {
            eprintln!("unknown command {command:?}\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("xtask {command}: {message}");
            ExitCode::FAILURE
        }
    }
}

const USAGE: &str = "usage: cargo xtask <command>
  test        run every check: fmt, clippy, unit and end-to-end tests, wasm tests in Chromium, the browser E2E
  serve       build the web app and serve it on http://127.0.0.1:8080
  dist        write the deployable static site to dist/
  bench       the whole CLI against polars.read_csv in alternating pairs on a large simulated log
  fuzz [S]    run every fuzz target for S seconds (nightly)";
