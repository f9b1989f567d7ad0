//! The record store through the `accelcal` binary: batch over many logs, a killed `history add`, the
//! same `history show --json` on SQLite and PostgreSQL, supersede and verify.

use accelcal_store::RecordStore;
use accelcal_store::sqlite::SqliteStore;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("history-tests").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn accelcal(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_accelcal"))
        .args(args)
        .current_dir(dir)
        .env_remove("ACCELCAL_DB")
        .output()
        .unwrap()
}

/// Runs `accelcal args` in `dir`, checks the exit code and returns stdout and stderr.
fn check(dir: &Path, args: &[&str], code: i32) -> (String, String) {
    let output = accelcal(dir, args);
    let (stdout, stderr) = (
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    );
    assert_eq!(output.status.code(), Some(code), "accelcal {args:?}\nstdout:\n{stdout}\nstderr:\n{stderr}");
    (stdout, stderr)
}

/// A short simulated tumble6 log.
fn simulate(dir: &Path, name: &str, seed: u64) {
    let seed = seed.to_string();
    check(
        dir,
        &["simulate", "--plan", "tumble6", "-o", name, "--seed", &seed, "--hold", "4", "--rate", "100", "-q"],
        0,
    );
}

/// One calibration JSON with serial and date; the others are made from it by changing the meta.
fn base_calibration(dir: &Path) -> String {
    simulate(dir, "base.csv", 5);
    check(
        dir,
        &[
            "calibrate",
            "base.csv",
            "--plan",
            "tumble6",
            "-q",
            "--meta",
            "serial=BASE",
            "--meta",
            "date=2020-01-01",
            "-o",
            "base.json",
        ],
        0,
    );
    std::fs::read_to_string(dir.join("base.json")).unwrap()
}

fn with_meta(base: &str, serial: &str, date: &str) -> String {
    let text =
        base.replacen("\"serial\": \"BASE\"", &format!("\"serial\": {}", serde_json::json!(serial)), 1);
    text.replacen("\"date\": \"2020-01-01\"", &format!("\"date\": \"{date}\""), 1)
}

/// `accelcal batch` of tumble6 logs named SERIAL_DATE into the store `lab.db`.
const BATCH_INTO_STORE: [&str; 8] =
    ["batch", "--plan", "tumble6", "--record", "--db", "lab.db", "--name-pattern", "{serial}_{date}"];

#[test]
fn batch_calibrates_every_good_log_lists_every_bad_one_and_records_the_good() {
    let dir = scratch("batch");
    let mut names = Vec::new();
    let mut bad = Vec::new();
    for i in 0..50 {
        let name = format!("B{i:02}_2024-{:02}-{:02}.csv", 1 + i % 12, 1 + i % 28);
        match i % 10 {
            3 => {
                std::fs::write(dir.join(&name), "t,ux,uy,uz\n0,1,2\n").unwrap();
                bad.push(name.clone());
            }
            7 => {
                std::fs::write(dir.join(&name), "this is not a log\n").unwrap();
                bad.push(name.clone());
            }
            _ => simulate(&dir, &name, i as u64 + 1),
        }
        names.push(name);
    }
    // A good log whose name does not give a serial and date.
    simulate(&dir, "unnamed.csv", 99);
    names.push("unnamed.csv".into());
    bad.push("unnamed.csv".into());
    let mut args = BATCH_INTO_STORE.to_vec();
    args.extend(["--out-dir", "cal"]);
    args.extend(names.iter().map(String::as_str));
    let (stdout, stderr) = check(&dir, &args, 1);
    for name in &names {
        let line = stdout
            .lines()
            .find(|l| l.starts_with(&format!("{name}:")))
            .unwrap_or_else(|| panic!("no line for {name}:\n{stdout}"));
        if bad.contains(name) {
            assert!(line.contains("status failed"), "{line}");
            assert!(stderr.contains(&format!("failed: {name}:")), "{name} not listed:\n{stderr}");
        } else {
            assert!(
                line.contains("status ok") && line.contains("added record") && line.contains("plan tumble6"),
                "{line}"
            );
            assert!(dir.join("cal").join(name.replace(".csv", ".json")).exists());
        }
    }
    assert!(stderr.contains("does not match --name-pattern"), "{stderr}");
    assert!(stderr.contains(&format!("{} of {} files failed", bad.len(), names.len())), "{stderr}");
    let (list, _) = check(&dir, &["history", "list", "--json", "--db", "lab.db"], 0);
    let sensors: serde_json::Value = serde_json::from_str(&list).unwrap();
    assert_eq!(sensors.as_array().unwrap().len(), names.len() - bad.len());
    let (verified, _) = check(&dir, &["history", "verify", "--db", "lab.db"], 0);
    assert!(verified.contains(&format!("{} records verified", names.len() - bad.len())), "{verified}");
}

/// Every record of the store at `db` reads whole, the integrity check passes and `history verify`
/// re-hashes them all; returns how many there are.
fn every_record_whole(dir: &Path, db: &Path) -> usize {
    let mut store = SqliteStore::open(db).unwrap();
    assert_eq!(store.integrity_check().unwrap(), "ok");
    let records = store.records().unwrap();
    for record in &records {
        assert!(
            accelcal::history::read_record(&record.document).is_ok(),
            "record {} is not whole",
            record.id
        );
    }
    let (verified, _) = check(dir, &["history", "verify", "--db", "lab.db"], 0);
    assert!(verified.contains(&format!("{} records verified", records.len())), "{verified}");
    records.len()
}

/// Waits until the store at `db` holds at least `wanted` records (or about 40 s pass); how many it held.
fn records_reach(db: &Path, wanted: usize) -> usize {
    let mut seen = 0;
    for _ in 0..20_000 {
        if db.exists()
            && let Ok(mut store) = SqliteStore::open(db)
        {
            seen = store.records().map(|r| r.len()).unwrap_or(0);
            if seen >= wanted {
                break;
            }
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    seen
}

#[test]
fn a_killed_batch_leaves_every_record_whole_or_absent() {
    let dir = scratch("kill-batch");
    let names: Vec<String> = (0..80).map(|i| format!("S{i:02}_2024-03-{:02}.csv", 1 + i % 28)).collect();
    for (i, name) in names.iter().enumerate() {
        simulate(&dir, name, 100 + i as u64);
    }
    let db = dir.join("lab.db");
    let mut child = Command::new(env!("CARGO_BIN_EXE_accelcal"))
        .args(BATCH_INTO_STORE)
        .arg("-q")
        .args(&names)
        .current_dir(&dir)
        .env_remove("ACCELCAL_DB")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let seen = records_reach(&db, 5);
    assert!(
        child.try_wait().unwrap().is_none(),
        "batch finished before it could be killed ({seen} records seen)"
    );
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let whole = every_record_whole(&dir, &db);
    println!("killed batch with {whole} of {} records in; integrity check ok", names.len());
    assert!(whole >= 5 && whole < names.len(), "{whole} records");
}

#[test]
fn two_processes_adding_at_once_both_land() {
    let dir = scratch("two-processes");
    let base = base_calibration(&dir);
    let mut groups = [Vec::new(), Vec::new()];
    for i in 0..160 {
        let name = format!("p{i:03}.json");
        std::fs::write(dir.join(&name), with_meta(&base, &format!("P{i:03}"), "2024-05-06")).unwrap();
        groups[i % 2].push(name);
    }
    check(&dir, &["history", "list", "--db", "lab.db"], 0);
    let children: Vec<_> = groups
        .iter()
        .map(|files| {
            Command::new(env!("CARGO_BIN_EXE_accelcal"))
                .args(["history", "add", "-q", "--db", "lab.db"])
                .args(files)
                .current_dir(&dir)
                .env_remove("ACCELCAL_DB")
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for child in children {
        let output = child.wait_with_output().unwrap();
        assert!(output.status.success(), "history add: {}", String::from_utf8_lossy(&output.stderr));
    }
    assert_eq!(every_record_whole(&dir, &dir.join("lab.db")), 160);
}

#[test]
fn a_killed_history_add_leaves_every_listed_record_whole() {
    let dir = scratch("kill");
    let base = base_calibration(&dir);
    let mut files = Vec::new();
    for i in 0..200 {
        let name = format!("k{i:03}.json");
        std::fs::write(dir.join(&name), with_meta(&base, &format!("K{i:03}"), "2024-05-06")).unwrap();
        files.push(name);
    }
    let db = dir.join("lab.db");
    let mut child = Command::new(env!("CARGO_BIN_EXE_accelcal"))
        .args(["history", "add", "-q", "--db", "lab.db"])
        .args(&files)
        .current_dir(&dir)
        .spawn()
        .unwrap();
    // Kill it once some records landed and before the last.
    let mut seen = 0;
    for _ in 0..20_000 {
        if db.exists()
            && let Ok(mut store) = SqliteStore::open(&db)
        {
            seen = store.records().map(|r| r.len()).unwrap_or(0);
            if seen >= 20 {
                break;
            }
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    assert!(
        child.try_wait().unwrap().is_none(),
        "history add finished before it could be killed ({seen} records seen)"
    );
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let mut store = SqliteStore::open(&db).unwrap();
    assert_eq!(store.integrity_check().unwrap(), "ok");
    let records = store.records().unwrap();
    println!("killed history add with {} of 200 records in; integrity check ok", records.len());
    assert!(records.len() >= 20 && records.len() < 200, "{} records", records.len());
    for record in &records {
        assert!(
            accelcal::history::read_record(&record.document).is_ok(),
            "record {} is not whole",
            record.id
        );
    }
    let (verified, _) = check(&dir, &["history", "verify", "--db", "lab.db"], 0);
    assert!(verified.contains(&format!("{} records verified", records.len())), "{verified}");
    let (list, _) = check(&dir, &["history", "list", "--json", "--db", "lab.db"], 0);
    assert_eq!(
        serde_json::from_str::<serde_json::Value>(&list).unwrap().as_array().unwrap().len(),
        records.len()
    );
    // Adding all again completes the store; what was there is said to be there.
    let mut again = vec!["history", "add", "--db", "lab.db"];
    again.extend(files.iter().map(String::as_str));
    let (_, stderr) = check(&dir, &again, 0);
    assert_eq!(stderr.matches("already recorded").count(), records.len());
    assert_eq!(store.records().unwrap().len(), 200);
}

/// Five yearly calibrations of one sensor, a correction of the third, under a spec; the outputs of
/// `history show --json` and `history list --json` on the store `db`.
fn same_commands(dir: &Path, db: &str) -> (String, String) {
    let serial = "<img src=x onerror=alert(1)>";
    let mut files = Vec::new();
    for (i, date) in ["2020-01-01", "2021-01-05", "2022-01-03", "2023-01-09", "2024-01-08"].iter().enumerate()
    {
        let (log, name) = (format!("y{i}.csv"), format!("y{i}.json"));
        simulate(dir, &log, 40 + i as u64);
        let (serial, date) = (format!("serial={serial}"), format!("date={date}"));
        check(
            dir,
            &["calibrate", &log, "--plan", "tumble6", "-q", "--meta", &serial, "--meta", &date, "-o", &name],
            0,
        );
        files.push(name);
    }
    // The correction: the third calibration with its date mended.
    let base = std::fs::read_to_string(dir.join("y2.json")).unwrap().replacen(serial, "BASE", 1).replacen(
        "2022-01-03",
        "2020-01-01",
        1,
    );
    let mut add = vec!["history", "add", "--db", db];
    add.extend(files.iter().map(String::as_str));
    check(dir, &add, 0);
    let (_, again) = check(dir, &["history", "add", "--db", db, "y0.json"], 0);
    assert!(again.contains("already recorded as record 1"), "{again}");
    let corrected = with_meta(&base, "<img src=x onerror=alert(1)>", "2022-01-04");
    std::fs::write(dir.join("fix.json"), corrected).unwrap();
    check(
        dir,
        &["history", "add", "--db", db, "fix.json", "--supersedes", "3", "--reason", "date typed wrong"],
        0,
    );
    std::fs::write(
        dir.join("spec.toml"),
        "[default]\nmax_bias_change = 0.01\nmax_relative_scale_change = 0.002\nmax_cross_coupling = 0.02\n",
    )
    .unwrap();
    let common = ["--db", db, "--spec", "spec.toml", "--today", "2024-06-01"];
    let mut show = vec!["history", "show", "<img src=x onerror=alert(1)>", "--json"];
    show.extend(common);
    let (shown, _) = check(dir, &show, 0);
    let mut list = vec!["history", "list", "--json"];
    list.extend(common);
    let (listed, _) = check(dir, &list, 0);
    (shown, listed)
}

#[test]
fn show_json_states_drift_supersedes_and_the_interval() {
    let dir = scratch("show");
    let (shown, listed) = same_commands(&dir, "lab.db");
    let document: serde_json::Value = serde_json::from_str(&shown).unwrap();
    assert_eq!(document["calibrations"].as_array().unwrap().len(), 5);
    assert!(document["calibrations"].as_array().unwrap().iter().all(|c| c["id"] != 3));
    assert_eq!(document["drift"].as_array().unwrap().len(), 12);
    let first = &document["drift"][0];
    assert_eq!(first["parameter"], "U0x");
    for key in ["rate_per_year", "u_rate_per_year", "chi2_dof", "tolerance_low", "tolerance_high"] {
        assert!(first[key].is_number(), "{key}: {first}");
    }
    assert_eq!(document["interval"]["method"], "staircase");
    assert!(document["notes"].to_string().contains("record 6 supersedes record 3: date typed wrong"));
    assert!(listed.contains("\"calibrations\": 5"));
    // The static site under the same spec: the sensor's page names the tolerance and draws each
    // parameter's tolerance band.
    check(
        &dir,
        &["history", "site", "site", "--db", "lab.db", "--spec", "spec.toml", "--today", "2024-06-01", "-q"],
        0,
    );
    let pages: Vec<String> = std::fs::read_dir(dir.join("site"))
        .unwrap()
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|path| path.extension().is_some_and(|e| e == "html") && !path.ends_with("index.html"))
        .map(|path| std::fs::read_to_string(path).unwrap())
        .filter(|text| text.contains("u(rate) / year"))
        .collect();
    assert_eq!(pages.len(), 1, "one sensor page");
    // The spec's [default] section applies (without --spec the page says "none given (--spec)").
    assert!(pages[0].contains("<tr><th>tolerance</th><td>default"), "the spec's tolerance is named");
    assert_eq!(pages[0].matches("<title>tolerance band</title>").count(), 12, "a band per parameter");
    // ACCELCAL_DB names the store when --db is not given.
    let by_env = Command::new(env!("CARGO_BIN_EXE_accelcal"))
        .args(["history", "list", "--json", "--spec", "spec.toml", "--today", "2024-06-01"])
        .current_dir(&dir)
        .env("ACCELCAL_DB", "lab.db")
        .output()
        .unwrap();
    assert!(by_env.status.success(), "{}", String::from_utf8_lossy(&by_env.stderr));
    assert_eq!(String::from_utf8_lossy(&by_env.stdout), listed);
}

#[test]
#[ignore = "needs ACCELCAL_TEST_POSTGRES (cargo xtask test starts a server or says it skipped)"]
fn the_same_commands_give_the_same_show_json_on_sqlite_and_postgresql() {
    let url =
        std::env::var("ACCELCAL_TEST_POSTGRES").expect("ACCELCAL_TEST_POSTGRES names a PostgreSQL server");
    let database = format!("accelcal_cli_{}", std::process::id());
    let mut admin = postgres::Client::connect(&url, postgres::NoTls).unwrap();
    admin.batch_execute(&format!("DROP DATABASE IF EXISTS {database}")).unwrap();
    admin.batch_execute(&format!("CREATE DATABASE {database}")).unwrap();
    let (head, _) = url.rsplit_once('/').unwrap();
    let pg_url = format!("{head}/{database}");
    let sqlite = same_commands(&scratch("same-sqlite"), "lab.db");
    let postgres = same_commands(&scratch("same-postgres"), &pg_url);
    for (what, a, b) in [("show", &sqlite.0, &postgres.0), ("list", &sqlite.1, &postgres.1)] {
        let first = a.lines().zip(b.lines()).position(|(x, y)| x != y);
        assert!(
            a == b,
            "history {what} --json differs from line {first:?}: {:?}",
            first.map(|i| (a.lines().nth(i), b.lines().nth(i)))
        );
    }
    admin.batch_execute(&format!("DROP DATABASE IF EXISTS {database}")).unwrap();
}

#[test]
fn a_record_without_identity_is_refused_and_the_others_are_added() {
    let dir = scratch("refusals");
    let base = base_calibration(&dir);
    std::fs::write(dir.join("anon.json"), base.replacen("\"serial\": \"BASE\"", "\"operator\": \"BASE\"", 1))
        .unwrap();
    std::fs::write(dir.join("good.json"), &base).unwrap();
    let (_, stderr) = check(&dir, &["history", "add", "--db", "lab.db", "anon.json", "good.json"], 1);
    assert!(stderr.contains("anon.json") && stderr.contains("meta.serial"), "{stderr}");
    assert!(stderr.contains("added record 1: good.json"), "{stderr}");
}
