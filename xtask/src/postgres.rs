//! A PostgreSQL server for the record store's tests (issue 18): the one named by
//! `ACCELCAL_TEST_POSTGRES` when set, else one started here from PostgreSQL's `initdb` and `pg_ctl`
//! (on PATH or Debian's `/usr/lib/postgresql/*/bin`) in a temporary folder, on a loopback port, with
//! trust authentication for the local user; else none, and the caller says that the PostgreSQL half
//! was skipped. A server started here is stopped when the [`Server`] is dropped.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The environment variable the store's PostgreSQL tests read.
pub const URL_VARIABLE: &str = "ACCELCAL_TEST_POSTGRES";

#[derive(Debug)]
pub struct Server {
    pub url: String,
    /// Set when this process started it: its data folder and `pg_ctl`.
    started: Option<(PathBuf, PathBuf)>,
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Some((data, pg_ctl)) = &self.started {
            let _ =
                as_postgres(pg_ctl, &["-D", &data.to_string_lossy(), "-m", "fast", "-w", "stop"]).status();
            let _ = std::fs::remove_dir_all(data.parent().unwrap_or(data));
        }
    }
}

/// The folder holding PostgreSQL's server programs.
fn bin_dir() -> Option<PathBuf> {
    let on_path = std::env::var_os("PATH")
        .into_iter()
        .flat_map(|p| std::env::split_paths(&p).collect::<Vec<_>>())
        .find(|dir| dir.join("pg_ctl").exists() && dir.join("initdb").exists());
    if on_path.is_some() {
        return on_path;
    }
    let mut versions: Vec<PathBuf> = std::fs::read_dir("/usr/lib/postgresql")
        .ok()?
        .flatten()
        .map(|e| e.path().join("bin"))
        .filter(|bin| bin.join("pg_ctl").exists())
        .collect();
    versions.sort();
    versions.pop()
}

fn is_root() -> bool {
    Command::new("id").arg("-u").output().is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

/// `program args` as the `postgres` user when this runs as root (the server refuses root).
fn as_postgres(program: &Path, args: &[&str]) -> Command {
    if is_root() {
        let mut command = Command::new("runuser");
        command.args(["-u", "postgres", "--"]).arg(program).args(args);
        command
    } else {
        let mut command = Command::new(program);
        command.args(args);
        command
    }
}

/// The server to test against, or why there is none.
pub fn find_or_start() -> Result<Server, String> {
    if let Ok(url) = std::env::var(URL_VARIABLE)
        && !url.trim().is_empty()
    {
        return Ok(Server { url, started: None });
    }
    let bin = bin_dir()
        .ok_or("no PostgreSQL server programs (initdb, pg_ctl) found: install Debian's postgresql")?;
    let folder = std::env::temp_dir().join(format!("accelcal-postgres-{}", std::process::id()));
    let data = folder.join("data");
    std::fs::create_dir_all(&folder).map_err(|e| format!("cannot create {}: {e}", folder.display()))?;
    if is_root() {
        let chown = Command::new("chown").args(["postgres:"]).arg(&folder).status();
        if !chown.is_ok_and(|s| s.success()) {
            return Err("running as root, but the folder cannot be given to the postgres user".into());
        }
    }
    let user = if is_root() {
        "postgres".to_string()
    } else {
        std::env::var("USER").unwrap_or_else(|_| "postgres".into())
    };
    let data_text = data.to_string_lossy().into_owned();
    let initdb =
        as_postgres(&bin.join("initdb"), &["-D", &data_text, "-A", "trust", "-U", &user, "--no-sync"])
            .output();
    if !initdb.as_ref().is_ok_and(|o| o.status.success()) {
        return Err(format!(
            "initdb failed: {}",
            initdb.map(|o| String::from_utf8_lossy(&o.stderr).into_owned()).unwrap_or_else(|e| e.to_string())
        ));
    }
    let port = 55_000 + std::process::id() % 5000;
    let options = format!("-k {} -p {port} -c listen_addresses=127.0.0.1 -c fsync=off", folder.display());
    let log = folder.join("log").to_string_lossy().into_owned();
    let pg_ctl = bin.join("pg_ctl");
    let start = as_postgres(&pg_ctl, &["-D", &data_text, "-l", &log, "-o", &options, "-w", "start"]).output();
    let server =
        Server { url: format!("postgres://{user}@127.0.0.1:{port}/postgres"), started: Some((data, pg_ctl)) };
    match start {
        Ok(output) if output.status.success() => Ok(server),
        Ok(output) => Err(format!("pg_ctl start failed: {}", String::from_utf8_lossy(&output.stderr))),
        Err(error) => Err(format!("pg_ctl start failed: {error}")),
    }
}
