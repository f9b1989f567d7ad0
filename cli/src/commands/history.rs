//! `accelcal history`: the calibration record store (SQLite by default, or PostgreSQL): add, list,
//! show, verify, export, and a static site of it.

use crate::failure::{CliResult, Failure, Plain};
use crate::input::read_text;
use crate::output::{note, print, write_file};
use accelcal::export::history_site::{index_page, record_page_names, sensor_page, sensor_page_name};
use accelcal::formats::history_json::{
    EXPORT_FORMAT, HistoryExportDocument, SensorDocument, SensorSummaryDocument, to_json,
};
use accelcal::history::{Date, HistoryRecord, SensorHistory, ToleranceSpec, read_record, sensor_history};
use accelcal_store::{
    Added, NewRecord, RecordStore, StoredRecord, current, current_user, now_utc, today_utc,
};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The default store: a file in the working folder.
pub const DEFAULT_DB: &str = "accelcal.db";

#[derive(Debug, Clone, Default, clap::Args)]
pub struct StoreArgs {
    /// The record store: an SQLite file (made when missing) or a postgres:// URL. Default: the
    /// ACCELCAL_DB environment variable, else accelcal.db in the working folder.
    #[arg(long, value_name = "PATH|URL")]
    pub db: Option<String>,
}

impl StoreArgs {
    pub fn location(&self) -> String {
        self.db
            .clone()
            .or_else(|| std::env::var("ACCELCAL_DB").ok().filter(|v| !v.trim().is_empty()))
            .unwrap_or_else(|| DEFAULT_DB.to_string())
    }

    pub fn open(&self) -> CliResult<Box<dyn RecordStore>> {
        accelcal_store::open(&self.location()).map_err(|e| Failure::input(e.to_string()))
    }
}

/// What `list` and `show` take: the output form, the rules of status, the store.
#[derive(Debug, Clone, clap::Args)]
pub struct ViewArgs {
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    status: StatusArgs,
    #[command(flatten)]
    store: StoreArgs,
}

#[derive(Debug, Clone, Default, clap::Args)]
pub struct StatusArgs {
    /// Tolerances and interval rules per serial or sensor model (TOML; see the README).
    #[arg(long, value_name = "FILE")]
    pub spec: Option<PathBuf>,
    /// The day the status is judged on (YYYY-MM-DD); default today (UTC).
    #[arg(long, value_name = "DATE")]
    pub today: Option<String>,
}

impl StatusArgs {
    fn spec(&self) -> CliResult<Option<ToleranceSpec>> {
        match &self.spec {
            None => Ok(None),
            Some(path) => {
                let text = read_text(path)?;
                accelcal::formats::tolerance_toml::read_tolerance_spec(&text)
                    .map(Some)
                    .map_err(|e| Failure::in_file(path, e))
            }
        }
    }

    fn today(&self) -> CliResult<Date> {
        match &self.today {
            None => Ok(today_utc()),
            Some(text) => Date::parse(text, "--today").plain(),
        }
    }
}

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub command: HistoryCommand,
}

#[derive(Debug, clap::Subcommand)]
pub enum HistoryCommand {
    /// Add version 2 calibration JSONs (with meta serial and date) to the store.
    Add {
        #[arg(value_name = "CAL.json", required = true, num_args = 1..)]
        files: Vec<PathBuf>,
        /// The record this one corrects (one file only; needs --reason).
        #[arg(long, value_name = "ID", requires = "reason")]
        supersedes: Option<i64>,
        /// Why the correction was made.
        #[arg(long, value_name = "TEXT", requires = "supersedes")]
        reason: Option<String>,
        #[command(flatten)]
        store: StoreArgs,
        #[arg(long, short)]
        quiet: bool,
    },
    /// Every sensor with its last calibration, status and next due date.
    List {
        #[command(flatten)]
        view: ViewArgs,
    },
    /// Every calibration of one sensor and each parameter's drift.
    Show {
        serial: String,
        #[command(flatten)]
        view: ViewArgs,
    },
    /// Re-hash every record and name any that changed (exit 1 then).
    Verify {
        #[command(flatten)]
        store: StoreArgs,
    },
    /// Write every record and every sensor's history to one JSON file.
    Export {
        #[arg(value_name = "FILE.json")]
        file: PathBuf,
        #[command(flatten)]
        status: StatusArgs,
        #[command(flatten)]
        store: StoreArgs,
    },
    /// Write a static site of the store into DIR (opens from file://).
    Site {
        #[arg(value_name = "DIR")]
        dir: PathBuf,
        #[command(flatten)]
        status: StatusArgs,
        #[command(flatten)]
        store: StoreArgs,
        #[arg(long, short)]
        quiet: bool,
    },
}

pub fn run(args: &Args) -> CliResult {
    match &args.command {
        HistoryCommand::Add { files, supersedes, reason, store, quiet } => {
            add(files, supersedes, reason, store, *quiet)
        }
        HistoryCommand::List { view } => list(view.json, &view.status, &view.store),
        HistoryCommand::Show { serial, view } => show(serial, view.json, &view.status, &view.store),
        HistoryCommand::Verify { store } => verify(store),
        HistoryCommand::Export { file, status, store } => export(file, status, store),
        HistoryCommand::Site { dir, status, store, quiet } => site(dir, status, store, *quiet),
    }
}

/// Adds one calibration JSON text to an open store; `source` names it in messages. Returns the line
/// to print.
pub fn add_document(
    store: &mut dyn RecordStore,
    text: &str,
    source: &str,
    supersedes: Option<(i64, String)>,
) -> CliResult<String> {
    let mut record = NewRecord::from_document(text, &current_user(), &now_utc())
        .map_err(|e| Failure::input(format!("{source}: {e}")))?;
    record.supersedes = supersedes;
    match store.add(&record).map_err(|e| Failure::input(format!("{source}: {e}")))? {
        Added::New(id) => {
            Ok(format!("added record {id}: {source} (serial {}, {})", record.serial, record.date))
        }
        Added::Duplicate(id) => Ok(format!("already recorded as record {id}, nothing added: {source}")),
    }
}

/// `calibrate … --record`: adds the calibration JSON just made.
pub fn record_calibration(store: &StoreArgs, json: &str, source: &str, quiet: bool) -> CliResult {
    let mut opened = store.open()?;
    let line = add_document(opened.as_mut(), json, source, None)?;
    note(quiet, &line);
    Ok(())
}

fn add(
    files: &[PathBuf],
    supersedes: &Option<i64>,
    reason: &Option<String>,
    store: &StoreArgs,
    quiet: bool,
) -> CliResult {
    if supersedes.is_some() && files.len() != 1 {
        return Err(Failure::usage("--supersedes corrects one record: give one file"));
    }
    let mut opened = store.open()?;
    let correction = supersedes.map(|id| (id, reason.clone().unwrap_or_default()));
    let mut failures = Vec::new();
    for path in files {
        let outcome = read_text(path).and_then(|text| {
            add_document(opened.as_mut(), &text, &path.display().to_string(), correction.clone())
        });
        match outcome {
            Ok(line) => note(quiet, &line),
            Err(failure) => {
                eprintln!("accelcal: error: {failure}");
                failures.push(path.display().to_string());
            }
        }
    }
    if failures.is_empty() {
        Ok(())
    } else {
        Err(Failure::input(format!(
            "{} of {} files not added: {}",
            failures.len(),
            files.len(),
            failures.join(", ")
        )))
    }
}

/// Notes per serial.
type Notes = BTreeMap<String, Vec<String>>;

/// The current records grouped by serial (in serial order), with a note per superseded record.
fn grouped(store: &mut dyn RecordStore) -> CliResult<(BTreeMap<String, Vec<StoredRecord>>, Notes)> {
    let all = store.records().map_err(|e| Failure::input(e.to_string()))?;
    let mut notes: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for record in &all {
        if let Some(target) = record.supersedes {
            notes.entry(record.serial.clone()).or_default().push(format!(
                "record {} supersedes record {target}: {}",
                record.id,
                record.reason.as_deref().unwrap_or("")
            ));
        }
    }
    let mut groups: BTreeMap<String, Vec<StoredRecord>> = BTreeMap::new();
    for record in current(all) {
        groups.entry(record.serial.clone()).or_default().push(record);
    }
    Ok((groups, notes))
}

fn parsed(records: &[StoredRecord]) -> CliResult<Vec<HistoryRecord>> {
    records
        .iter()
        .map(|r| {
            let (calibration, extras, _, date) = read_record(&r.document)
                .map_err(|e| Failure::input(format!("record {} of {}: {e}", r.id, r.serial)))?;
            Ok(HistoryRecord { id: r.id, sha256: r.sha256.clone(), date, calibration, extras })
        })
        .collect()
}

fn histories(
    store: &mut dyn RecordStore,
    status: &StatusArgs,
    only: Option<&str>,
) -> CliResult<Vec<SensorHistory>> {
    let spec = status.spec()?;
    let today = status.today()?;
    let (groups, notes) = grouped(store)?;
    let mut out = Vec::new();
    for (serial, records) in groups {
        if only.is_some_and(|o| o != serial) {
            continue;
        }
        let mut history = sensor_history(&serial, parsed(&records)?, spec.as_ref(), today).plain()?;
        history.notes.extend(notes.get(&serial).cloned().unwrap_or_default());
        out.push(history);
    }
    Ok(out)
}

fn list(json: bool, status: &StatusArgs, store: &StoreArgs) -> CliResult {
    let mut opened = store.open()?;
    let sensors: Vec<SensorSummaryDocument> =
        histories(opened.as_mut(), status, None)?.iter().map(SensorSummaryDocument::from_history).collect();
    if json {
        return print(&to_json(&sensors));
    }
    let mut text = format!(
        "{:<24} {:<14} {:>5}  {:<10}  {:<16}  {:<10}\n",
        "serial", "sensor", "cals", "last", "status", "next due"
    );
    for s in &sensors {
        text.push_str(&format!(
            "{:<24} {:<14} {:>5}  {:<10}  {:<16}  {:<10}\n",
            s.serial,
            s.sensor.as_deref().unwrap_or("-"),
            s.calibrations,
            s.last_calibration,
            s.status,
            s.next_due
        ));
    }
    if sensors.is_empty() {
        text = format!("no records in {}\n", store.location());
    }
    print(&text)
}

fn show(serial: &str, json: bool, status: &StatusArgs, store: &StoreArgs) -> CliResult {
    let mut opened = store.open()?;
    let found = histories(opened.as_mut(), status, Some(serial))?;
    let Some(history) = found.first() else {
        return Err(Failure::input(format!("no calibration of sensor \"{serial}\" in {}", store.location())));
    };
    let document = SensorDocument::from_history(history);
    if json {
        return print(&to_json(&document));
    }
    let mut text = format!(
        "sensor {} ({}): {}; last calibration {}, next due {}\n{}\n\ncalibrations:\n",
        document.serial,
        document.sensor.as_deref().unwrap_or("model not stated"),
        document.status,
        document.last_calibration,
        document.next_due,
        document.interval.explanation
    );
    for (c, step) in document.calibrations.iter().zip(&document.interval.steps) {
        let found = match step.in_tolerance {
            Some(true) => "in tolerance",
            Some(false) => "OUT of tolerance",
            None => "-",
        };
        text.push_str(&format!(
            "  record {:>5}  {}  {} {}  {found}  sha256 {}\n",
            c.id, c.date, c.method, c.model, c.sha256
        ));
    }
    text.push_str(&format!(
        "\ndrift (weighted trend per year):\n  {:<7} {:>13} {:>13} {:>8} {:>8}  leaves tolerance\n",
        "param", "rate/yr", "u(rate)/yr", "chi2/dof", "p"
    ));
    let show =
        |v: Option<f64>| v.map(|v| accelcal::export::format::significant(v, 4)).unwrap_or_else(|| "-".into());
    for d in &document.drift {
        let leaves = match (&d.leaves_tolerance, d.u_leaves_tolerance_days) {
            (Some(date), Some(u)) => format!("{date} (u {u:.0} d)"),
            _ => "-".into(),
        };
        text.push_str(&format!(
            "  {:<7} {:>13} {:>13} {:>8} {:>8}  {leaves}\n",
            d.parameter,
            show(d.rate_per_year),
            show(d.u_rate_per_year),
            show(d.chi2_dof),
            show(d.p_value)
        ));
    }
    for n in &document.notes {
        text.push_str(&format!("note: {n}\n"));
    }
    print(&text)
}

fn verify(store: &StoreArgs) -> CliResult {
    let mut opened = store.open()?;
    let (checked, changed) =
        accelcal_store::verify(opened.as_mut()).map_err(|e| Failure::input(e.to_string()))?;
    if changed.is_empty() {
        return print(&format!("{checked} records verified: every one hashes to its stored SHA-256\n"));
    }
    for c in &changed {
        eprintln!(
            "accelcal: changed: record {} of {}: stored sha256 {}, now {}",
            c.id, c.serial, c.stored, c.actual
        );
    }
    Err(Failure::input(format!("{} of {checked} records changed since they were added", changed.len())))
}

fn export(file: &Path, status: &StatusArgs, store: &StoreArgs) -> CliResult {
    let mut opened = store.open()?;
    let sensors =
        histories(opened.as_mut(), status, None)?.iter().map(SensorDocument::from_history).collect();
    let records = opened.records().map_err(|e| Failure::input(e.to_string()))?;
    let document = HistoryExportDocument {
        format: EXPORT_FORMAT.to_string(),
        version: 1,
        today: status.today()?.to_string(),
        sensors,
        records,
    };
    write_file(file, to_json(&document).as_bytes())
}

fn site(dir: &Path, status: &StatusArgs, store: &StoreArgs, quiet: bool) -> CliResult {
    let mut opened = store.open()?;
    let histories = histories(opened.as_mut(), status, None)?;
    std::fs::create_dir_all(dir).map_err(|e| Failure::io(dir, "create the folder", e))?;
    let today = status.today()?.to_string();
    let summaries: Vec<SensorSummaryDocument> =
        histories.iter().map(SensorSummaryDocument::from_history).collect();
    write_file(&dir.join("index.html"), index_page(&summaries, &today).as_bytes())?;
    let mut pages = 1;
    for history in &histories {
        write_file(&dir.join(sensor_page_name(&history.serial)), sensor_page(history).as_bytes())?;
        pages += 1;
        for record in &history.records {
            let (report_name, certificate_name) = record_page_names(record.id);
            let files = [record.calibration.source.clone()];
            let report = accelcal::export::html_report::Report {
                plateaus: &record.extras.plateaus,
                budget: record.extras.budget.as_ref(),
                thermal: record.extras.thermal.as_ref(),
                files: &files,
                ..accelcal::export::html_report::Report::new(&record.calibration)
            };
            let html = accelcal::export::html_report::html_report(&report).plain()?;
            write_file(&dir.join(report_name), html.as_bytes())?;
            let certificate =
                accelcal::export::certificate::certificate(&record.calibration, &record.extras).plain()?;
            write_file(&dir.join(certificate_name), certificate.as_bytes())?;
            pages += 2;
        }
    }
    note(quiet, &format!("wrote {pages} pages for {} sensors into {}", histories.len(), dir.display()));
    Ok(())
}
