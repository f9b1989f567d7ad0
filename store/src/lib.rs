//! The record store of accelcal: calibrations kept append-only, in SQLite (a file, the default) or
//! PostgreSQL (several stations sharing one store), behind one trait, [`RecordStore`].
//!
//! A record is a version 2 calibration JSON exactly as given, its SHA-256, the source file's SHA-256,
//! when and by whom it was added, and the serial and date of its meta (ISO/IEC 17025 §7.5, §8.4:
//! records kept, never changed in place). A correction is a new record that names the one it supersedes
//! and why. Nothing is updated or deleted: the schema's triggers refuse it. Adding the same document
//! twice adds nothing ([`Added::Duplicate`]).
//!
//! One schema with versioned migrations ([`schema`]): a store of a newer version than this build
//! knows is refused with a message.

pub mod pg;
pub mod schema;
pub mod sqlite;

use std::fmt;

/// A failure of the store, with what was being done.
#[derive(Debug, Clone, PartialEq)]
pub struct StoreError(pub String);

impl fmt::Display for StoreError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for StoreError {}

pub type Result<T> = std::result::Result<T, StoreError>;

/// A record to add.
#[derive(Debug, Clone, PartialEq)]
pub struct NewRecord {
    /// The version 2 calibration JSON, byte for byte as given.
    pub document: String,
    /// SHA-256 of `document`, lower-case hex.
    pub sha256: String,
    pub source_sha256: Option<String>,
    pub serial: String,
    /// `YYYY-MM-DD`.
    pub date: String,
    /// UTC, `YYYY-MM-DDTHH:MM:SSZ`.
    pub added_at: String,
    pub added_by: String,
    /// The record this one corrects, with the reason.
    pub supersedes: Option<(i64, String)>,
}

impl NewRecord {
    /// Checks the document (a version 2 calibration JSON with `meta.serial` and `meta.date`) and hashes it.
    pub fn from_document(
        document: &str,
        added_by: &str,
        added_at: &str,
    ) -> std::result::Result<NewRecord, accelcal::Error> {
        let (_, extras, serial, date) = accelcal::history::read_record(document)?;
        Ok(NewRecord {
            document: document.to_string(),
            sha256: sha256_hex(document.as_bytes()),
            source_sha256: extras.source_sha256,
            serial,
            date: date.to_string(),
            added_at: added_at.to_string(),
            added_by: added_by.to_string(),
            supersedes: None,
        })
    }
}

/// A record as stored: the export's record document, field for field.
pub use accelcal::formats::history_json::RecordDocument as StoredRecord;

/// What an add did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Added {
    New(i64),
    /// The same document (by SHA-256) was already there, as this record.
    Duplicate(i64),
}

/// The record store: every backend keeps the same records with the same ids' meaning.
pub trait RecordStore {
    /// `sqlite` or `postgresql`.
    fn backend(&self) -> &'static str;
    /// The schema version of the store (after the migrations that opening ran).
    fn schema_version(&mut self) -> Result<u32>;
    /// Adds one record in one transaction: whole or not at all.
    fn add(&mut self, record: &NewRecord) -> Result<Added>;
    /// Every record, by id.
    fn records(&mut self) -> Result<Vec<StoredRecord>>;
    /// The records of one serial, by id.
    fn records_of(&mut self, serial: &str) -> Result<Vec<StoredRecord>>;
}

/// Opens `db`: a `postgres://` or `postgresql://` URL, or the path of an SQLite file (made when missing).
pub fn open(db: &str) -> Result<Box<dyn RecordStore>> {
    if db.starts_with("postgres://") || db.starts_with("postgresql://") {
        Ok(Box::new(pg::PgStore::open(db)?))
    } else {
        Ok(Box::new(sqlite::SqliteStore::open(std::path::Path::new(db))?))
    }
}

/// SHA-256 as lower-case hex (the core's, as the certificate names documents).
pub use accelcal::hash::sha256_hex;

/// A record whose document no longer hashes to its stored SHA-256.
#[derive(Debug, Clone, PartialEq)]
pub struct Changed {
    pub id: i64,
    pub serial: String,
    pub stored: String,
    pub actual: String,
}

/// Re-hashes every record; returns how many were checked and those that changed.
pub fn verify(store: &mut dyn RecordStore) -> Result<(usize, Vec<Changed>)> {
    let records = store.records()?;
    let changed = records
        .iter()
        .filter_map(|r| {
            let actual = sha256_hex(r.document.as_bytes());
            (actual != r.sha256).then(|| Changed {
                id: r.id,
                serial: r.serial.clone(),
                stored: r.sha256.clone(),
                actual,
            })
        })
        .collect();
    Ok((records.len(), changed))
}

/// The records no other record supersedes.
pub fn current(records: Vec<StoredRecord>) -> Vec<StoredRecord> {
    let superseded: std::collections::HashSet<i64> = records.iter().filter_map(|r| r.supersedes).collect();
    records.into_iter().filter(|r| !superseded.contains(&r.id)).collect()
}

/// The current time in UTC as `YYYY-MM-DDTHH:MM:SSZ`.
pub fn now_utc() -> String {
    let seconds = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    let date = accelcal::history::Date { days: seconds.div_euclid(86_400) };
    let second = seconds.rem_euclid(86_400);
    format!("{date}T{:02}:{:02}:{:02}Z", second / 3600, second / 60 % 60, second % 60)
}

/// Today's date in UTC.
pub fn today_utc() -> accelcal::history::Date {
    let seconds = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    accelcal::history::Date { days: seconds.div_euclid(86_400) }
}

/// Who is adding: `ACCELCAL_USER`, else `USER`, else `unknown`, with the host name when known.
pub fn current_user() -> String {
    let user = std::env::var("ACCELCAL_USER")
        .or_else(|_| std::env::var("USER"))
        .ok()
        .filter(|u| !u.trim().is_empty())
        .unwrap_or_else(|| "unknown".to_string());
    match std::fs::read_to_string("/etc/hostname")
        .ok()
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
    {
        Some(host) if !user.contains('@') => format!("{user}@{host}"),
        _ => user,
    }
}
