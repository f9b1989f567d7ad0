//! `cargo xtask test`: every check, in order, each step printed; the first failure stops with status 1.
//!
//! 1. `cargo fmt --check`, 2. clippy with `-D warnings` (native, and the wasm crate for wasm32),
//! 3. `cargo test --workspace`, 3b. the Python package's pytest suite (`python/tests`, in its own venv
//!    under `target/`, against the release CLI), 4. the wasm API tests in headless Chromium (wasm-bindgen-test),
//! 5. the page's import graph (no circle, layers one way: `imports.rs`), and its modules type-checked
//!    against the generated `.d.ts` (`tsc --noEmit`, with no `any`),
//! 6. `dist/` and the browser end-to-end test (playwright-core on the system Chromium, axe-core).
//!
//! It installs what it needs when missing: the wasm32 target, wasm-bindgen-cli at the locked version,
//! Debian's chromium and chromium-driver (as root), and playwright-core, axe-core and typescript from npm
//! (the versions in `web/e2e/package-lock.json`).
//!
//! `--only STEP` runs one step (fmt, clippy, native, python, wasm, typecheck, e2e). `--browser-bench` runs the E2E speed
//! measurement instead: a log of at least 300 MB, timed in the page and with the native CLI;
//! `--hold S` sets its hold per step (60 s by default; 220 s gives a log of about 1 GB).

use crate::Outcome;
use crate::dist::build_dist;
use crate::tools::{cargo, ensure_wasm_bindgen, ensure_wasm_target, output_of, repo_root, step, target_dir};
use std::path::{Path, PathBuf};
use std::process::Command;

const STEPS: [&str; 7] = ["fmt", "clippy", "native", "python", "wasm", "typecheck", "e2e"];

/// What the Python step installs from PyPI into its venv besides the package itself.
const PYTHON_PACKAGES: [&str; 5] = ["maturin", "pytest", "numpy", "pandas", "imucal"];

/// The npm packages of `web/e2e` the steps need; a missing one runs `npm ci`.
const NPM_PACKAGES: [&str; 3] = ["playwright-core", "axe-core", "typescript"];

/// Chromium as the tests run it: headless, as root, with no traffic of its own.
pub const CHROMIUM: &str = "/usr/bin/chromium";
pub const CHROMEDRIVER: &str = "/usr/bin/chromedriver";

pub fn run(args: &[String]) -> Outcome {
    let mut only: Option<String> = None;
    let mut browser_bench = false;
    let mut bench_hold_s = 60.0_f64;
    let mut rest = args.iter();
    while let Some(arg) = rest.next() {
        match arg.as_str() {
            "--only" => {
                let value = rest.next().ok_or("--only needs a step name")?;
                if !STEPS.contains(&value.as_str()) {
                    return Err(format!("unknown step {value:?}; the steps are {}", STEPS.join(", ")));
                }
                only = Some(value.clone());
            }
            "--browser-bench" => browser_bench = true,
            "--hold" => {
                let value = rest.next().ok_or("--hold needs seconds")?;
                bench_hold_s =
                    value.parse::<f64>().ok().filter(|h| h.is_finite() && *h > 0.0).ok_or_else(|| {
                        format!("--hold: expected a positive number of seconds, got {value:?}")
                    })?;
            }
            other => {
                return Err(format!(
                    "unexpected argument {other:?}; usage: cargo xtask test [--only STEP] [--browser-bench [--hold S]]"
                ));
            }
        }
    }
    let root = repo_root();
    if browser_bench {
        return e2e(&root, true, bench_hold_s);
    }
    let wanted = |name: &str| only.as_deref().is_none_or(|o| o == name);
    if wanted("fmt") {
        step(
            "cargo fmt --check",
            Command::new(cargo()).current_dir(&root).args(["fmt", "--all", "--check"]),
        )?;
    }
    if wanted("clippy") {
        step(
            "cargo clippy --all-targets -- -D warnings",
            Command::new(cargo()).current_dir(&root).args([
                "clippy",
                "--workspace",
                "--all-targets",
                "--",
                "-D",
                "warnings",
            ]),
        )?;
        ensure_wasm_target()?;
        step(
            "cargo clippy for wasm32 (accelcal-wasm)",
            Command::new(cargo()).current_dir(&root).args([
                "clippy",
                "--package",
                "accelcal-wasm",
                "--target",
                crate::tools::WASM_TARGET,
                "--all-targets",
                "--",
                "-D",
                "warnings",
            ]),
        )?;
    }
    if wanted("native") {
        step(
            "cargo test --workspace",
            Command::new(cargo()).current_dir(&root).args(["test", "--workspace"]),
        )?;
        postgres_tests(&root)?;
    }
    if wanted("python") {
        python_tests(&root)?;
    }
    if wanted("wasm") {
        wasm_tests(&root)?;
    }
    if wanted("typecheck") {
        typecheck(&root)?;
    }
    if wanted("e2e") {
        e2e(&root, false, bench_hold_s)?;
    }
    println!("xtask test: all steps passed");
    Ok(())
}

/// The record store's PostgreSQL half (the tests marked ignored for want of a server), against the
/// server of `ACCELCAL_TEST_POSTGRES` or one started here; without one it says so and goes on.
fn postgres_tests(root: &Path) -> Result<(), String> {
    let server = match crate::postgres::find_or_start() {
        Ok(server) => server,
        Err(why) => {
            println!("SKIPPED the PostgreSQL half of the record store's tests: no server was found ({why})");
            return Ok(());
        }
    };
    step(
        "the record store's tests against PostgreSQL",
        Command::new(cargo())
            .current_dir(root)
            .args(["test", "--package", "accelcal-store", "--package", "accelcal-cli", "--", "--ignored"])
            .env(crate::postgres::URL_VARIABLE, &server.url),
    )
}

/// Installs Debian's chromium and chromium-driver when missing (as root; otherwise says what to do).
fn ensure_chromium() -> Result<(), String> {
    if Path::new(CHROMIUM).exists() && Path::new(CHROMEDRIVER).exists() {
        return Ok(());
    }
    let root_user = output_of("id", &["-u"]).is_some_and(|id| id.trim() == "0");
    if !root_user {
        return Err(format!(
            "{CHROMIUM} or {CHROMEDRIVER} is missing: install Debian's chromium and chromium-driver"
        ));
    }
    step("apt-get update", Command::new("apt-get").arg("update"))?;
    step(
        "install chromium and chromium-driver",
        Command::new("apt-get").env("DEBIAN_FRONTEND", "noninteractive").args([
            "install",
            "-y",
            "chromium",
            "chromium-driver",
        ]),
    )
}

fn wasm_tests(root: &Path) -> Result<(), String> {
    ensure_wasm_target()?;
    ensure_wasm_bindgen(root)?;
    ensure_chromium()?;
    step(
        "wasm-bindgen-test in headless Chromium",
        Command::new(cargo())
            .current_dir(root)
            .env("CHROMEDRIVER", CHROMEDRIVER)
            .env("CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUNNER", "wasm-bindgen-test-runner")
            .env("WASM_BINDGEN_TEST_TIMEOUT", "120")
            .args(["test", "--package", "accelcal-wasm", "--target", crate::tools::WASM_TARGET]),
    )
}

/// The folder of the browser test, with its npm packages installed.
fn e2e_folder(root: &Path) -> Result<PathBuf, String> {
    let folder = root.join("web").join("e2e");
    if NPM_PACKAGES.iter().any(|name| !folder.join("node_modules").join(name).exists()) {
        let install = if folder.join("package-lock.json").exists() { "ci" } else { "install" };
        step(
            &format!("npm {install} ({})", NPM_PACKAGES.join(", ")),
            Command::new("npm").current_dir(&folder).args([install, "--no-audit", "--no-fund"]),
        )?;
    }
    Ok(folder)
}

/// The page's modules checked by TypeScript (`web/tsconfig.json`: strict, JSDoc types) against the
/// wasm crate's generated declarations; then no `any` may be written in a JSDoc type.
fn typecheck(root: &Path) -> Result<(), String> {
    let web = root.join("web");
    println!("==> the page's imports: no circle, one way through the layers (xtask/src/imports.rs)");
    crate::imports::check(&web.join("src"))?;
    let folder = e2e_folder(root)?;
    crate::tools::build_pkg(root)?;
    step(
        "type-check the page (tsc --noEmit -p web)",
        Command::new("node")
            .arg(folder.join("node_modules").join("typescript").join("bin").join("tsc"))
            .arg("--noEmit")
            .arg("-p")
            .arg(&web),
    )?;
    println!("==> no `any` in the page's JSDoc types");
    let mut offending = Vec::new();
    let mut files = vec![web.join("app.js")];
    collect_js(&web.join("src"), &mut files)?;
    for file in &files {
        let text =
            std::fs::read_to_string(file).map_err(|e| format!("cannot read {}: {e}", file.display()))?;
        for (number, line) in text.lines().enumerate() {
            if jsdoc_types(line)
                .any(|t| t.split(|c: char| !c.is_ascii_alphanumeric() && c != '_').any(|w| w == "any"))
            {
                offending.push(format!("{}:{}: {}", file.display(), number + 1, line.trim()));
            }
        }
    }
    if offending.is_empty() {
        Ok(())
    } else {
        Err(format!("`any` in a JSDoc type:\n{}", offending.join("\n")))
    }
}

/// The `{...}` type expressions of the JSDoc tags on a line.
fn jsdoc_types(line: &str) -> impl Iterator<Item = &str> {
    let tagged = line.trim_start().starts_with('*') || line.contains("/**");
    line.split('{')
        .skip(1)
        .filter(move |_| tagged && line.contains('@'))
        .map(|rest| rest.split('}').next().unwrap_or(""))
}

fn collect_js(folder: &Path, out: &mut Vec<PathBuf>) -> Result<(), String> {
    let entries = std::fs::read_dir(folder).map_err(|e| format!("cannot list {}: {e}", folder.display()))?;
    for entry in entries {
        let path = entry.map_err(|e| format!("cannot list {}: {e}", folder.display()))?.path();
        if path.is_dir() {
            collect_js(&path, out)?;
        } else if path.extension().is_some_and(|e| e == "js") {
            out.push(path);
        }
    }
    Ok(())
}

/// The Python package's tests: a venv under `target/` with maturin, pytest, numpy, pandas and imucal
/// from PyPI, `pip install ./python` (the wheel built by maturin, as a user's clone builds it), then
/// pytest with the release CLI as the peer the results are compared with. Fails, never skips.
fn python_tests(root: &Path) -> Result<(), String> {
    let cli = native_cli(root)?;
    let python = python_with_package(root)?;
    step(
        "pytest python/tests",
        Command::new(python).current_dir(root).env("ACCELCAL_CLI", &cli).args([
            "-m",
            "pytest",
            "-q",
            "python/tests",
        ]),
    )
}

/// The Python of the venv, with the package built from this tree installed (`pip install ./python`).
pub fn python_with_package(root: &Path) -> Result<PathBuf, String> {
    let venv = python_venv(root)?;
    step(
        "pip install ./python (maturin, release)",
        Command::new(venv.join("bin").join("pip")).current_dir(root).args([
            "install",
            "--quiet",
            "--force-reinstall",
            "--no-deps",
            "./python",
        ]),
    )?;
    Ok(venv.join("bin").join("python"))
}

/// The venv of the Python step (made once), with [`PYTHON_PACKAGES`] installed.
fn python_venv(root: &Path) -> Result<PathBuf, String> {
    let venv = target_dir(root).join("python-venv");
    if !venv.join("bin").join("python").exists() {
        step("python3 -m venv target/python-venv", Command::new("python3").args(["-m", "venv"]).arg(&venv))?;
    }
    step(
        "pip install maturin pytest numpy pandas imucal",
        Command::new(venv.join("bin").join("pip")).args(["install", "--quiet"]).args(PYTHON_PACKAGES),
    )?;
    Ok(venv)
}

/// The native CLI, built in release mode.
pub fn native_cli(root: &Path) -> Result<PathBuf, String> {
    step(
        "build the native CLI (release)",
        Command::new(cargo()).current_dir(root).args(["build", "--release", "--package", "accelcal-cli"]),
    )?;
    Ok(target_dir(root).join("release").join("accelcal"))
}

/// `hold_s` is the hold per step of the speed measurement's log (60 s gives about 300 MB).
fn e2e(root: &Path, bench: bool, hold_s: f64) -> Result<(), String> {
    ensure_chromium()?;
    let folder = e2e_folder(root)?;
    let dist = build_dist()?;
    let data = target_dir(root).join("e2e-data");
    let screens = target_dir(root).join("e2e-screens");
    std::fs::create_dir_all(&data).map_err(|e| format!("cannot create {}: {e}", data.display()))?;
    std::fs::create_dir_all(&screens).map_err(|e| format!("cannot create {}: {e}", screens.display()))?;

    // The log the page is given, and what the native pipeline makes of it.
    let (log, cal) = if bench {
        (data.join("bench-run.csv"), data.join("bench-native.json"))
    } else {
        (data.join("run.csv"), data.join("native.json"))
    };
    let cli = native_cli(root)?;
    let mut simulate = vec!["simulate".to_string(), "--plan".into(), "centrifuge12".into(), "--seed".into()];
    simulate.extend(["7".to_string(), "-o".into(), log.to_string_lossy().into_owned(), "--quiet".into()]);
    if bench {
        // About 300 MB with one-minute holds: twelve positions at 2.5 kHz.
        simulate.extend(["--rate".to_string(), "2500".into(), "--hold".into(), hold_s.to_string()]);
    }
    step("simulate a raw log with the native CLI", Command::new(&cli).args(&simulate))?;
    let log_bytes = std::fs::metadata(&log).map(|m| m.len()).unwrap_or(0);
    let log_text = log.to_string_lossy().into_owned();
    let cal_text = cal.to_string_lossy().into_owned();
    let calibrate = ["calibrate", &log_text, "--plan", "centrifuge12", "--quiet", "-o", &cal_text];
    if bench {
        // Like against like: the page reads a file that is on disk and in the page cache, so the timed
        // native run must not be the one right after `simulate`, which also waits for the just-written
        // log's writeback.
        step("warm up: calibrate once with the native CLI (not timed)", Command::new(&cli).args(calibrate))?;
    }
    let started = std::time::Instant::now();
    step("calibrate it with the native CLI", Command::new(&cli).args(calibrate))?;
    let native_seconds = started.elapsed().as_secs_f64();
    println!(
        "native CLI: {:.2} s for {:.1} MB ({:.1} MB/s)",
        native_seconds,
        log_bytes as f64 / 1e6,
        log_bytes as f64 / 1e6 / native_seconds.max(1e-9)
    );

    let url = crate::serve::spawn(dist)?;
    if !bench {
        certificate(&cli, &folder, &data, &log_text)?;
        history_site(&cli, &folder, &data, &screens)?;
    }
    step(
        if bench {
            "browser speed measurement (playwright-core, Chromium)"
        } else {
            "browser end-to-end test"
        },
        Command::new("node")
            .current_dir(&folder)
            .arg("e2e.mjs")
            .env("E2E_BASE_URL", &url)
            .env("E2E_CHROMIUM", CHROMIUM)
            .env("E2E_LOG", &log)
            .env("E2E_NATIVE_JSON", &cal)
            .env("E2E_CLI", &cli)
            .env("E2E_NATIVE_SECONDS", native_seconds.to_string())
            .env("E2E_SCREENS", &screens)
            .env("E2E_WORK", &data)
            .env("E2E_MODE", if bench { "bench" } else { "full" }),
    )
}

/// A record store of five calibrations of a sensor with a hostile serial, made with the native CLI,
/// written as a static site and opened from file:// in headless Chromium (web/e2e/history-site.mjs).
fn history_site(cli: &Path, folder: &Path, data: &Path, screens: &Path) -> Result<(), String> {
    let work = data.join("history");
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(&work).map_err(|e| format!("cannot create {}: {e}", work.display()))?;
    let serial = "<img src=x onerror=alert(1)>";
    for (i, date) in ["2021-02-01", "2022-02-03", "2023-02-01", "2024-01-30", "2025-02-04"].iter().enumerate()
    {
        let log = format!("cal{i}.csv");
        let seed = (20 + i).to_string();
        let simulate = [
            "simulate", "--plan", "tumble6", "-o", &log, "--seed", &seed, "--hold", "4", "--rate", "100",
            "-q",
        ];
        step("simulate a log for the record store", Command::new(cli).current_dir(&work).args(simulate))?;
        let (serial, date) = (format!("serial={serial}"), format!("date={date}"));
        let calibrate = [
            "calibrate",
            &log,
            "--plan",
            "tumble6",
            "-q",
            "--meta",
            &serial,
            "--meta",
            &date,
            "--record",
            "--db",
            "lab.db",
        ];
        step("calibrate it into the record store", Command::new(cli).current_dir(&work).args(calibrate))?;
    }
    step(
        "write the store's static site",
        Command::new(cli).current_dir(&work).args(["history", "site", "site", "--db", "lab.db", "-q"]),
    )?;
    step(
        "the static site from file:// in headless Chromium",
        Command::new("node")
            .current_dir(folder)
            .arg("history-site.mjs")
            .env("E2E_CHROMIUM", CHROMIUM)
            .env("SITE_DIR", work.join("site"))
            .env("SITE_SERIAL", serial)
            .env("SITE_SCREENS", screens),
    )
}

/// A certificate from the native CLI, under a plan that states its rig's tolerances, printed by
/// headless Chromium (web/e2e/certificate.mjs): at most four A4 pages, the serial, k = 2, the budget.
fn certificate(cli: &Path, folder: &Path, data: &Path, log: &str) -> Result<(), String> {
    let plan = data.join("toleranced-plan.toml");
    let cli_text = cli.to_string_lossy().into_owned();
    let shown = output_of(&cli_text, &["plan", "show", "centrifuge12"])
        .ok_or("`accelcal plan show centrifuge12` gave no plan")?;
    let toml = format!(
        "{shown}\n[rig.uncertainty]\nradius_m = 0.0002\nelement_positions_m = 0.0001\nrate_rel = 5e-5\n\
         alignment_deg = 0.05\ngravity_rel = 1e-5\n"
    );
    std::fs::write(&plan, toml).map_err(|e| format!("cannot write {}: {e}", plan.display()))?;
    let html = data.join("certificate.html");
    let serial = "SN-E2E-0042";
    let plan_text = plan.to_string_lossy().into_owned();
    let html_text = html.to_string_lossy().into_owned();
    let meta = format!("serial={serial}");
    step(
        "a certificate from the native CLI",
        Command::new(cli).args([
            "calibrate",
            log,
            "--plan",
            &plan_text,
            "--quiet",
            "--certificate",
            &html_text,
            "--meta",
            &meta,
        ]),
    )?;
    step(
        "the certificate printed by Chromium",
        Command::new("node")
            .current_dir(folder)
            .arg("certificate.mjs")
            .env("E2E_CHROMIUM", CHROMIUM)
            .env("CERT_HTML", &html)
            .env("CERT_SERIAL", serial),
    )
}
