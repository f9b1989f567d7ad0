//! The PostgreSQL backend (the sync `postgres` crate): each add in one transaction; concurrent adds of
//! the same document are settled by the unique hash (`ON CONFLICT DO NOTHING`), migrations by an
//! advisory lock.

use crate::schema::{CURRENT_VERSION, Dialect, check_supersede, migrations, too_new};
use crate::{Added, NewRecord, RecordStore, Result, StoreError, StoredRecord};
use postgres::{Client, NoTls};

/// The advisory lock key the migrations hold.
const MIGRATION_LOCK: i64 = 0x6163_6365_6c63_616c;

pub struct PgStore {
    client: Client,
    /// The URL with any password left out, for messages.
    name: String,
}

impl std::fmt::Debug for PgStore {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PgStore").field("name", &self.name).finish()
    }
}

/// `url` without its password.
fn redacted(url: &str) -> String {
    match (url.find("://"), url.rfind('@')) {
        (Some(scheme), Some(at)) if at > scheme => {
            let credentials = &url[scheme + 3..at];
            let user = credentials.split(':').next().unwrap_or("");
            format!("{}{user}@{}", &url[..scheme + 3], &url[at + 1..])
        }
        _ => url.to_string(),
    }
}

const COLUMNS: &str =
    "id, serial, date, document, sha256, source_sha256, added_at, added_by, supersedes, reason";

impl PgStore {
    /// Connects to `url` and runs the migrations it lacks, in the default schema.
    pub fn open(url: &str) -> Result<PgStore> {
        PgStore::open_in_schema(url, None)
    }

    /// As [`PgStore::open`], with the tables in `schema` (made when missing): several stores in one
    /// database, as the tests use.
    pub fn open_in_schema(url: &str, schema: Option<&str>) -> Result<PgStore> {
        let name = redacted(url);
        let client =
            Client::connect(url, NoTls).map_err(|e| StoreError(format!("{name}: cannot connect: {e}")))?;
        let mut store = PgStore { client, name };
        if let Some(schema) = schema {
            if !schema.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_') {
                return Err(StoreError(format!("invalid schema name {schema:?}")));
            }
            store
                .client
                .batch_execute(&format!("CREATE SCHEMA IF NOT EXISTS {schema}; SET search_path TO {schema}"))
                .map_err(|e| store.fail("choosing the schema", e))?;
        }
        store.migrate()?;
        Ok(store)
    }

    fn fail(&self, what: &str, e: postgres::Error) -> StoreError {
        StoreError(format!("{}: {what}: {e}", self.name))
    }

    fn migrate(&mut self) -> Result<()> {
        let name = self.name.clone();
        let fail = |e: postgres::Error| StoreError(format!("{name}: migrating the schema: {e}"));
        let mut transaction = self.client.transaction().map_err(fail)?;
        transaction.execute("SELECT pg_advisory_xact_lock($1)", &[&MIGRATION_LOCK]).map_err(fail)?;
        transaction
            .batch_execute("CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT NULL)")
            .map_err(fail)?;
        let version = transaction
            .query_opt("SELECT version FROM schema_version", &[])
            .map_err(fail)?
            .map(|row| row.get::<_, i32>(0))
            .unwrap_or(0)
            .max(0) as u32;
        if version > CURRENT_VERSION {
            return Err(too_new(&name, version));
        }
        if version == CURRENT_VERSION {
            return transaction.commit().map_err(fail);
        }
        for migration in &migrations(Dialect::Postgres)[version as usize..] {
            transaction.batch_execute(migration).map_err(fail)?;
        }
        transaction.execute("DELETE FROM schema_version", &[]).map_err(fail)?;
        transaction
            .execute("INSERT INTO schema_version (version) VALUES ($1)", &[&(CURRENT_VERSION as i32)])
            .map_err(fail)?;
        transaction.commit().map_err(fail)
    }

    fn select(&mut self, filter: &str, value: Option<&str>) -> Result<Vec<StoredRecord>> {
        let sql = format!("SELECT {COLUMNS} FROM records {filter} ORDER BY id");
        let rows = match value {
            Some(v) => self.client.query(&sql, &[&v]),
            None => self.client.query(&sql, &[]),
        }
        .map_err(|e| StoreError(format!("{}: reading records: {e}", self.name)))?;
        Ok(rows
            .iter()
            .map(|row| StoredRecord {
                id: row.get(0),
                serial: row.get(1),
                date: row.get(2),
                document: row.get(3),
                sha256: row.get(4),
                source_sha256: row.get(5),
                added_at: row.get(6),
                added_by: row.get(7),
                supersedes: row.get(8),
                reason: row.get(9),
            })
            .collect())
    }
}

impl RecordStore for PgStore {
    fn backend(&self) -> &'static str {
        "postgresql"
    }

    fn schema_version(&mut self) -> Result<u32> {
        let row = self
            .client
            .query_opt("SELECT version FROM schema_version", &[])
            .map_err(|e| self.fail("reading the schema version", e))?;
        Ok(row.map(|r| r.get::<_, i32>(0)).unwrap_or(0).max(0) as u32)
    }

    fn add(&mut self, record: &NewRecord) -> Result<Added> {
        check_supersede(record)?;
        let name = self.name.clone();
        let fail =
            |e: postgres::Error| StoreError(format!("{name}: adding a record of {}: {e}", record.serial));
        let mut transaction = self.client.transaction().map_err(fail)?;
        // Checked first so that a duplicate uses no id (a sequence value taken is never given back),
        // and ids run as SQLite's do; the ON CONFLICT below settles a race with another writer.
        if let Some(row) = transaction
            .query_opt("SELECT id FROM records WHERE sha256 = $1", &[&record.sha256])
            .map_err(fail)?
        {
            return Ok(Added::Duplicate(row.get(0)));
        }
        if let Some((target, _)) = &record.supersedes {
            if transaction
                .query_opt("SELECT id FROM records WHERE id = $1 FOR UPDATE", &[target])
                .map_err(fail)?
                .is_none()
            {
                return Err(StoreError(format!("{name}: record {target} to supersede does not exist")));
            }
            if let Some(row) = transaction
                .query_opt("SELECT id FROM records WHERE supersedes = $1", &[target])
                .map_err(fail)?
            {
                let by: i64 = row.get(0);
                return Err(StoreError(format!(
                    "{name}: record {target} is already superseded by record {by}"
                )));
            }
        }
        let inserted = transaction
            .query_opt(
                "INSERT INTO records (serial, date, document, sha256, source_sha256, added_at, added_by, supersedes, reason)
                 VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9) ON CONFLICT (sha256) DO NOTHING RETURNING id",
                &[
                    &record.serial,
                    &record.date,
                    &record.document,
                    &record.sha256,
                    &record.source_sha256,
                    &record.added_at,
                    &record.added_by,
                    &record.supersedes.as_ref().map(|s| s.0),
                    &record.supersedes.as_ref().map(|s| s.1.clone()),
                ],
            )
            .map_err(fail)?;
        let added = match inserted {
            Some(row) => Added::New(row.get(0)),
            None => {
                let row = transaction
                    .query_one("SELECT id FROM records WHERE sha256 = $1", &[&record.sha256])
                    .map_err(fail)?;
                Added::Duplicate(row.get(0))
            }
        };
        transaction.commit().map_err(fail)?;
        Ok(added)
    }

    fn records(&mut self) -> Result<Vec<StoredRecord>> {
        self.select("", None)
    }

    fn records_of(&mut self, serial: &str) -> Result<Vec<StoredRecord>> {
        self.select("WHERE serial = $1", Some(serial))
    }
}
