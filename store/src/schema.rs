//! The schema, one list of migrations per backend with the same tables and meaning. Version `n` is
//! reached by running migrations `1..=n` in order; `schema_version` holds the version in one row.
//!
//! - 1: `records` (id, serial, date, document, sha256 unique, source_sha256, added_at, added_by).
//! - 2: `supersedes` (a record's id, at most once) and `reason`; an index by serial; triggers that
//!   refuse any UPDATE or DELETE of a record.

/// The version this build writes.
pub const CURRENT_VERSION: u32 = 2;

/// What the two backends spell differently; the rest of the schema is written once.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dialect {
    Sqlite,
    Postgres,
}

/// The migrations of `dialect`, the first at index 0.
pub fn migrations(dialect: Dialect) -> [String; CURRENT_VERSION as usize] {
    let (id, reference) = match dialect {
        Dialect::Sqlite => ("INTEGER PRIMARY KEY", "INTEGER"),
        Dialect::Postgres => ("BIGSERIAL PRIMARY KEY", "BIGINT"),
    };
    const REFUSAL: &str = "'records are append-only: a correction is a new record'";
    let append_only = match dialect {
        Dialect::Sqlite => format!(
            "CREATE TRIGGER records_no_update BEFORE UPDATE ON records
               BEGIN SELECT RAISE(ABORT, {REFUSAL}); END;
             CREATE TRIGGER records_no_delete BEFORE DELETE ON records
               BEGIN SELECT RAISE(ABORT, {REFUSAL}); END;"
        ),
        Dialect::Postgres => format!(
            "CREATE FUNCTION records_append_only() RETURNS trigger LANGUAGE plpgsql AS $$
               BEGIN RAISE EXCEPTION {REFUSAL}; END $$;
             CREATE TRIGGER records_no_change BEFORE UPDATE OR DELETE ON records
               FOR EACH ROW EXECUTE FUNCTION records_append_only();"
        ),
    };
    [
        format!(
            "CREATE TABLE records (
                id {id},
                serial TEXT NOT NULL,
                date TEXT NOT NULL,
                document TEXT NOT NULL,
                sha256 TEXT NOT NULL UNIQUE,
                source_sha256 TEXT,
                added_at TEXT NOT NULL,
                added_by TEXT NOT NULL
            );"
        ),
        format!(
            "ALTER TABLE records ADD COLUMN supersedes {reference} REFERENCES records(id);
             ALTER TABLE records ADD COLUMN reason TEXT;
             CREATE UNIQUE INDEX records_supersedes ON records(supersedes);
             CREATE INDEX records_serial ON records(serial);
             {append_only}"
        ),
    ]
}

/// The refusal of a store newer than this build.
pub fn too_new(where_: &str, version: u32) -> crate::StoreError {
    crate::StoreError(format!(
        "{where_}: the store has schema version {version}, newer than the {CURRENT_VERSION} this accelcal knows; \
         use a newer accelcal (the store is left unchanged)"
    ))
}

/// A supersede that is refused: no reason given.
pub fn check_supersede(record: &crate::NewRecord) -> crate::Result<()> {
    if let Some((_, reason)) = &record.supersedes
        && reason.trim().is_empty()
    {
        return Err(crate::StoreError("a correction needs a reason".to_string()));
    }
    Ok(())
}
