//! allantools (the peer for the Allan deviation) in a Python virtual environment under the target
//! directory, made on first use with `python3 -m venv` and pip from PyPI. A test that needs it fails,
//! loudly, when it cannot be made: it never skips.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;

/// The allantools release the comparison was written against.
pub const ALLANTOOLS: &str = "allantools==2024.6";

static SETUP: Mutex<()> = Mutex::new(());

fn target_dir() -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(dir) => PathBuf::from(dir),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join("target"),
    }
}

/// The script that runs allantools on a JSON request (`tests/python/allan_reference.py`).
pub fn reference_script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("python").join("allan_reference.py")
}

/// The venv's python with allantools importable; panics with what went wrong and how to fix it.
pub fn python() -> PathBuf {
    let _guard = SETUP.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    let venv = target_dir().join("allantools-venv");
    let python = venv.join("bin").join("python");
    let works = |python: &Path| {
        Command::new(python)
            .args(["-c", "import allantools, numpy, scipy"])
            .status()
            .is_ok_and(|status| status.success())
    };
    if works(&python) {
        return python;
    }
    let made = Command::new("python3").args(["-m", "venv"]).arg(&venv).status();
    assert!(
        made.is_ok_and(|s| s.success()),
        "could not make a Python venv at {} (python3 -m venv); install python3 and python3-venv",
        venv.display()
    );
    let installed = Command::new(&python)
        .args(["-m", "pip", "install", "--quiet", ALLANTOOLS, "numpy", "scipy"])
        .status();
    assert!(
        installed.is_ok_and(|s| s.success()) && works(&python),
        "could not install {ALLANTOOLS} into {} from PyPI; the Allan deviation is checked against it",
        venv.display()
    );
    python
}

/// Runs the reference script on `request` (JSON text) and returns its JSON answer.
pub fn reference(request: &str) -> serde_json::Value {
    let dir = target_dir().join("allantools-requests");
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("cannot create {}: {e}", dir.display()));
    let unique = format!("{}-{:?}.json", std::process::id(), std::thread::current().id());
    let path = dir.join(unique.replace(['(', ')'], ""));
    std::fs::write(&path, request).unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
    let output = Command::new(python())
        .arg(reference_script())
        .arg(&path)
        .output()
        .unwrap_or_else(|e| panic!("cannot run the allantools script: {e}"));
    assert!(output.status.success(), "allantools script failed: {}", String::from_utf8_lossy(&output.stderr));
    let _ = std::fs::remove_file(&path);
    serde_json::from_slice(&output.stdout)
        .unwrap_or_else(|e| panic!("allantools script printed no JSON: {e}"))
}
