//! Helpers the xtask commands share: the repository root, cargo, running a step, and the wasm build
//! (the wasm32 target through rustup and the wasm-bindgen CLI at exactly the version in Cargo.lock, so
//! the generated glue matches the crate).

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The target the browser build uses.
pub const WASM_TARGET: &str = "wasm32-unknown-unknown";

/// The repository root (the parent of `xtask/`).
pub fn repo_root() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest.parent().map(Path::to_path_buf).unwrap_or_else(|| manifest.to_path_buf())
}

/// Installs the tools when missing, builds the release wasm and runs wasm-bindgen into `web/pkg`.
pub fn build_pkg(root: &Path) -> Result<(), String> {
    ensure_wasm_target()?;
    ensure_wasm_bindgen(root)?;
    step(
        "build the wasm crate (release)",
        Command::new(cargo()).current_dir(root).args([
            "build",
            "--package",
            "accelcal-wasm",
            "--target",
            WASM_TARGET,
            "--release",
        ]),
    )?;
    let wasm = target_dir(root).join(WASM_TARGET).join("release").join("accelcal_wasm.wasm");
    let out = root.join("web").join("pkg");
    step(
        "generate the JS glue (wasm-bindgen --target web)",
        Command::new("wasm-bindgen").arg("--target").arg("web").arg("--out-dir").arg(&out).arg(&wasm),
    )?;
    tighten_typescript(&out.join("accelcal_wasm.d.ts"))?;
    let size = fs::metadata(out.join("accelcal_wasm_bg.wasm")).map(|m| m.len()).unwrap_or(0);
    println!("web/pkg/accelcal_wasm_bg.wasm: {:.1} KiB", size as f64 / 1024.0);
    Ok(())
}

/// Replaces `any` in the raw export signatures wasm-bindgen writes (`InitOutput`) by `unknown`, then
/// checks that no `any` is left in the declarations: every public type is spelled out.
fn tighten_typescript(path: &Path) -> Result<(), String> {
    let text = fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut out = String::with_capacity(text.len());
    for line in text.lines() {
        let trimmed = line.trim_start();
        if trimmed.starts_with("readonly ") && trimmed.contains("=>") {
            out.push_str(&line.replace(": any", ": unknown"));
        } else {
            out.push_str(line);
        }
        out.push('\n');
    }
    let offending: Vec<&str> = out
        .lines()
        .filter(|line| {
            let code = line.trim_start();
            !(code.starts_with('*') || code.starts_with("/*") || code.starts_with("//"))
                && code.split(|c: char| !c.is_ascii_alphanumeric() && c != '_').any(|word| word == "any")
        })
        .collect();
    if !offending.is_empty() {
        return Err(format!("{} still has `any`:\n{}", path.display(), offending.join("\n")));
    }
    fs::write(path, out).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// The cargo target directory (honours `CARGO_TARGET_DIR`).
pub fn target_dir(root: &Path) -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(dir) => PathBuf::from(dir),
        None => root.join("target"),
    }
}

/// The cargo that runs this xtask.
pub fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string())
}

/// Runs a command, printing what it is for; a failure names the step.
pub fn step(what: &str, command: &mut Command) -> Result<(), String> {
    println!("==> {what}");
    let status =
        command.status().map_err(|e| format!("{what}: cannot start {:?}: {e}", command.get_program()))?;
    if status.success() { Ok(()) } else { Err(format!("{what}: failed ({status})")) }
}

/// Output of a command that only reports (version checks); `None` when it cannot run or fails.
pub fn output_of(program: &str, args: &[&str]) -> Option<String> {
    let output = Command::new(program).args(args).output().ok()?;
    if !output.status.success() {
        return None;
    }
    Some(String::from_utf8_lossy(&output.stdout).into_owned())
}

/// Adds the wasm32 target through rustup when it is not installed.
pub fn ensure_wasm_target() -> Result<(), String> {
    let installed = output_of("rustup", &["target", "list", "--installed"]).unwrap_or_default();
    if installed.lines().any(|line| line.trim() == WASM_TARGET) {
        return Ok(());
    }
    step("install the wasm32 target", Command::new("rustup").args(["target", "add", WASM_TARGET]))
}

/// The wasm-bindgen version Cargo.lock pins.
pub fn locked_wasm_bindgen_version(root: &Path) -> Result<String, String> {
    let lock_path = root.join("Cargo.lock");
    let lock =
        fs::read_to_string(&lock_path).map_err(|e| format!("cannot read {}: {e}", lock_path.display()))?;
    let mut lines = lock.lines();
    while let Some(line) = lines.next() {
        if line.trim() == "name = \"wasm-bindgen\""
            && let Some(version) = lines.next().and_then(|l| l.trim().strip_prefix("version = "))
        {
            return Ok(version.trim_matches('"').to_string());
        }
    }
    Err("Cargo.lock has no wasm-bindgen package".to_string())
}

/// Installs wasm-bindgen-cli at the locked version when the one on PATH is missing or different.
pub fn ensure_wasm_bindgen(root: &Path) -> Result<(), String> {
    let version = locked_wasm_bindgen_version(root)?;
    let current = output_of("wasm-bindgen", &["--version"]).unwrap_or_default();
    let runner = output_of("wasm-bindgen-test-runner", &["--version"]).unwrap_or_default();
    let wanted = format!("wasm-bindgen {version}");
    if current.trim() == wanted && runner.contains(&version) {
        return Ok(());
    }
    step(
        &format!("install wasm-bindgen-cli {version}"),
        Command::new(cargo()).args(["install", "wasm-bindgen-cli", "--version", &version]),
    )
}
