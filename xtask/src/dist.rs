//! `cargo xtask dist`: the deployable static site in `dist/`.
//!
//! The site is `web/` (HTML, the entry module `app.js` with its modules under `src/`, a worker, CSS)
//! plus `pkg/`, the wasm-bindgen output of the `accelcal-wasm` crate, built by [`build_pkg`].

use crate::Outcome;
use crate::tools::{build_pkg, repo_root};
use std::fs;
use std::path::{Path, PathBuf};

/// Files of `web/` that make the site (the rest of `web/` is tests and tooling).
const SITE_FILES: [&str; 5] = ["index.html", "app.js", "worker.js", "style.css", "favicon.svg"];

/// Folders of `web/` whose `.js` modules the site imports (copied with their subfolders).
const SITE_MODULE_DIRS: [&str; 1] = ["src"];

pub fn run(args: &[String]) -> Outcome {
    if let Some(extra) = args.first() {
        return Err(format!("unexpected argument {extra:?}; usage: cargo xtask dist"));
    }
    let dist = build_dist()?;
    println!("wrote {}", dist.display());
    Ok(())
}

/// Builds the wasm package into `web/pkg` and copies the site into `dist/`.
pub fn build_dist() -> Result<PathBuf, String> {
    let root = repo_root();
    build_pkg(&root)?;
    let dist = root.join("dist");
    if dist.exists() {
        fs::remove_dir_all(&dist).map_err(|e| format!("cannot clear {}: {e}", dist.display()))?;
    }
    let pkg_out = dist.join("pkg");
    fs::create_dir_all(&pkg_out).map_err(|e| format!("cannot create {}: {e}", pkg_out.display()))?;
    for name in SITE_FILES {
        copy(&root.join("web").join(name), &dist.join(name))?;
    }
    for name in SITE_MODULE_DIRS {
        copy_modules(&root.join("web").join(name), &dist.join(name))?;
    }
    let pkg = root.join("web").join("pkg");
    let entries = fs::read_dir(&pkg).map_err(|e| format!("cannot list {}: {e}", pkg.display()))?;
    for entry in entries {
        let entry = entry.map_err(|e| format!("cannot list {}: {e}", pkg.display()))?;
        let path = entry.path();
        if path.is_file() {
            copy(&path, &pkg_out.join(entry.file_name()))?;
        }
    }
    Ok(dist)
}

/// Copies the `.js` files of `from` and its subfolders into `to`.
fn copy_modules(from: &Path, to: &Path) -> Result<(), String> {
    fs::create_dir_all(to).map_err(|e| format!("cannot create {}: {e}", to.display()))?;
    let entries = fs::read_dir(from).map_err(|e| format!("cannot list {}: {e}", from.display()))?;
    for entry in entries {
        let entry = entry.map_err(|e| format!("cannot list {}: {e}", from.display()))?;
        let path = entry.path();
        if path.is_dir() {
            copy_modules(&path, &to.join(entry.file_name()))?;
        } else if path.extension().is_some_and(|e| e == "js") {
            copy(&path, &to.join(entry.file_name()))?;
        }
    }
    Ok(())
}

fn copy(from: &Path, to: &Path) -> Result<(), String> {
    fs::copy(from, to)
        .map(|_| ())
        .map_err(|e| format!("cannot copy {} to {}: {e}", from.display(), to.display()))
}
