//! Compiling and running a C program against an exported header, for the C header checks.

use std::path::Path;
use std::process::Command;

/// Writes `program` to `dir/name.c`, compiles it with gcc (C99, every warning an error, libm) and
/// returns what the program printed; panics with gcc's message when it refuses the program.
pub fn compile_and_run(dir: &Path, name: &str, program: &str) -> String {
    let source = dir.join(format!("{name}.c"));
    let binary = dir.join(name);
    std::fs::write(&source, program).unwrap();
    let compiled = Command::new("gcc")
        .args(["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-O2", "-o"])
        .arg(&binary)
        .arg(&source)
        .arg("-lm")
        .output()
        .unwrap_or_else(|error| {
            panic!("this test needs gcc to compile the exported C header, and running it failed: {error}")
        });
    assert!(
        compiled.status.success(),
        "gcc refused the header:\n{}",
        String::from_utf8_lossy(&compiled.stderr)
    );
    let run = Command::new(&binary).output().unwrap();
    assert!(run.status.success(), "the compiled program failed: {}", String::from_utf8_lossy(&run.stderr));
    String::from_utf8(run.stdout).unwrap()
}
