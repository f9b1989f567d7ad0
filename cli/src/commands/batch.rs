//! `accelcal batch`: calibrates each file on its own, in parallel over files, with one summary line per
//! file; every failure is listed with its error and the rest go on; exit 1 when any failed. `--record`
//! adds each calibration to the record store as it is made (one transaction each, so a batch stopped
//! at any moment leaves every record whole or absent).

use crate::commands::calibrate;
use crate::commands::history::add_document;
use crate::failure::{CliResult, Failure};
use crate::output::{note, print, write_file};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;

#[derive(Debug, clap::Args)]
#[command(mut_arg("data", |arg| arg
    .value_name("LOG")
    .help("The logs (or plateau tables), each calibrated alone; LOG@PLAN gives one its own plan")))]
pub struct BatchArgs {
    /// Take each file's meta (serial, date, or any KEY) from its name without extension, e.g.
    /// '{serial}_{date}' for A123_2025-03-01.csv.
    #[arg(long, value_name = "PATTERN")]
    pub name_pattern: Option<String>,
    /// Also write each calibration JSON into this folder, as NAME.json (NAME the log's file name
    /// without extension).
    #[arg(long, value_name = "DIR")]
    pub out_dir: Option<PathBuf>,
    /// Files calibrated at once (default: the number of cores).
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Each LOG is calibrated alone with these options (those of `calibrate`).
    #[command(flatten)]
    pub calibrate: calibrate::Args,
}

/// What one file gave.
struct Done {
    line: String,
    /// The calibration JSON, to record.
    json: Option<String>,
}

/// The one call into `calibrate`: a file read as `calibrate` reads it, the core's record of it with
/// `meta`, and its summary fields.
fn calibrate_one(
    args: &calibrate::Args,
    data: &str,
    meta: &[(String, String)],
) -> CliResult<(String, String)> {
    let (_, found) = calibrate::read_data(args, data)?;
    let meta: std::collections::BTreeMap<String, String> = meta.iter().cloned().collect();
    let record = calibrate::record_of(args, std::slice::from_ref(&found.data))?.with_meta(&meta);
    let json = record.to_json();
    let largest = record
        .headline_error()
        .map(|v| format!("{} g", accelcal::export::format::significant(v, 3)))
        .unwrap_or_else(|| "-".to_string());
    let calibration = &record.calibration;
    let adequate = match calibration.fit.adequate {
        Some(true) => "yes",
        Some(false) => "no",
        None => "unknown",
    };
    let line = format!(
        "serial {}, plan {}, model {}, adequate {adequate}, largest error {largest}",
        record.extras.meta.get("serial").map(String::as_str).unwrap_or("-"),
        found.data.plan.name,
        calibration.model_kind().name()
    );
    Ok((json, line))
}

/// The fields of `pattern` read from `name`: literal text between `{field}`s, each field taking the
/// shortest text up to the next literal (the last one, the rest).
pub fn match_name(pattern: &str, name: &str) -> Result<Vec<(String, String)>, String> {
    let mut parts: Vec<(bool, String)> = Vec::new();
    let mut rest = pattern;
    while let Some(open) = rest.find('{') {
        if open > 0 {
            parts.push((false, rest[..open].to_string()));
        }
        let close = rest[open..]
            .find('}')
            .ok_or_else(|| format!("--name-pattern {pattern:?}: a '{{' is not closed"))?
            + open;
        let field = &rest[open + 1..close];
        if field.is_empty() || !field.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(format!(
                "--name-pattern {pattern:?}: field {{{field}}} must be letters, digits or _"
            ));
        }
        if parts.last().is_some_and(|(is_field, _)| *is_field) {
            return Err(format!("--name-pattern {pattern:?}: two fields need text between them"));
        }
        parts.push((true, field.to_string()));
        rest = &rest[close + 1..];
    }
    if !rest.is_empty() {
        parts.push((false, rest.to_string()));
    }
    matched(&parts, name)
        .ok_or_else(|| format!("file name {name:?} does not match --name-pattern {pattern:?}"))
}

/// `parts` matched against `text`, each field as long as the rest allows (so `{serial}_{date}` reads
/// `A_1_2025-03-01` as serial `A_1`); `None` when it cannot match.
fn matched(parts: &[(bool, String)], text: &str) -> Option<Vec<(String, String)>> {
    let Some(((is_field, part), rest)) = parts.split_first() else {
        return text.is_empty().then(Vec::new);
    };
    if !is_field {
        return matched(rest, text.strip_prefix(part.as_str())?);
    }
    let with = |value: &str, after: &str| -> Option<Vec<(String, String)>> {
        if value.is_empty() {
            return None;
        }
        let mut fields = vec![(part.clone(), value.to_string())];
        fields.extend(matched(rest, after)?);
        Some(fields)
    };
    match rest.first() {
        None => with(text, ""),
        Some((_, literal)) => text
            .match_indices(literal.as_str())
            .map(|(at, _)| at)
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .find_map(|at| with(&text[..at], &text[at..])),
    }
}

fn stem(path: &Path) -> String {
    path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
}

fn bar(total: u64, quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
    let style = ProgressStyle::with_template("batch [{bar:40}] {pos}/{len} files, eta {eta}")
        .map(|s| s.progress_chars("=> "))
        .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style);
    bar
}

pub fn run(args: &BatchArgs) -> CliResult {
    let options = &args.calibrate;
    if options.output.is_some() || options.json || options.save_plateaus.is_some() || options.exports.any() {
        return Err(Failure::usage(
            "batch writes no single output: use --out-dir for the calibration JSONs (--output, --json, \
             --save-plateaus and the exports are for calibrate)",
        ));
    }
    if args.jobs == Some(0) {
        return Err(Failure::usage("--jobs must be at least 1"));
    }
    options.log.validate()?;
    if let Some(pattern) = &args.name_pattern
        && let Err(error) = match_name(pattern, "")
        && !error.contains("does not match")
    {
        return Err(Failure::usage(error));
    }
    if let Some(dir) = &args.out_dir {
        std::fs::create_dir_all(dir).map_err(|e| Failure::io(dir, "create the folder", e))?;
    }
    // Each file alone, quietly: the summary line says what matters.
    let mut quiet = calibrate::Args { data: Vec::new(), ..clone_args(options) };
    quiet.log.quiet = true;
    quiet.record = false;
    let mut store = if options.record { Some(options.store.open()?) } else { None };
    let files = &options.data;
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .min(files.len())
        .max(1);
    let progress = bar(files.len() as u64, options.log.quiet);
    let next = AtomicUsize::new(0);
    let (sender, receiver) = mpsc::channel::<(usize, Result<Done, String>)>();
    let mut results: Vec<Option<Result<String, String>>> = vec![None; files.len()];
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            let sender = sender.clone();
            let (next, quiet, args) = (&next, &quiet, args);
            scope.spawn(move || {
                // With several files at once, each is read on its own thread (a pool of one): the
                // parallelism is over files, and the cores are not shared by two levels of it.
                let pool =
                    (jobs > 1).then(|| rayon::ThreadPoolBuilder::new().num_threads(1).build().ok()).flatten();
                loop {
                    let index = next.fetch_add(1, Ordering::Relaxed);
                    let Some(data) = files.get(index) else { break };
                    let path = crate::input::split_data_arg(data).0;
                    let outcome = (|| -> CliResult<Done> {
                        let meta = match &args.name_pattern {
                            Some(pattern) => match_name(pattern, &stem(&path)).map_err(Failure::input)?,
                            None => Vec::new(),
                        };
                        let (json, line) = match &pool {
                            Some(pool) => pool.install(|| calibrate_one(quiet, data, &meta))?,
                            None => calibrate_one(quiet, data, &meta)?,
                        };
                        if let Some(dir) = &args.out_dir {
                            write_file(&dir.join(format!("{}.json", stem(&path))), json.as_bytes())?;
                        }
                        Ok(Done { line, json: Some(json) })
                    })();
                    if sender.send((index, outcome.map_err(|f| f.message))).is_err() {
                        break;
                    }
                }
            });
        }
        drop(sender);
        for (index, outcome) in receiver {
            let name = &files[index];
            let result = match outcome {
                Ok(done) => {
                    let recorded = match (&mut store, &done.json) {
                        (Some(store), Some(json)) => {
                            add_document(store.as_mut(), json, name, None).map(|l| format!(", {l}"))
                        }
                        _ => Ok(String::new()),
                    };
                    match recorded {
                        Ok(tail) => Ok(format!("{name}: {}, status ok{tail}", done.line)),
                        Err(failure) => Err(format!("{name}: {}, status not recorded: {failure}", done.line)),
                    }
                }
                Err(message) => Err(format!("{name}: status failed: {message}")),
            };
            let line = match &result {
                Ok(line) | Err(line) => line.clone(),
            };
            progress.suspend(|| {
                let _ = print(&format!("{line}\n"));
            });
            progress.inc(1);
            results[index] = Some(result);
        }
    });
    progress.finish_and_clear();
    let failed: Vec<&String> = results.iter().flatten().filter_map(|r| r.as_ref().err()).collect();
    let done = results.iter().flatten().filter(|r| r.is_ok()).count();
    note(
        options.log.quiet,
        &format!("batch: {} files, {done} calibrated, {} failed", files.len(), failed.len()),
    );
    if failed.is_empty() {
        return Ok(());
    }
    for line in &failed {
        eprintln!("accelcal: failed: {line}");
    }
    Err(Failure::input(format!("{} of {} files failed", failed.len(), files.len())))
}

/// `calibrate::Args` has no `Clone`; the fields batch needs, copied.
fn clone_args(args: &calibrate::Args) -> calibrate::Args {
    calibrate::Args {
        data: args.data.clone(),
        plan: args.plan.clone(),
        method: args.method,
        model: args.model,
        exclude: args.exclude.clone(),
        allow_exact: args.allow_exact,
        label: args.label.clone(),
        unit: args.unit.clone(),
        rails: args.rails.clone(),
        outlier_threshold: args.outlier_threshold,
        output: None,
        json: false,
        save_plateaus: None,
        log: args.log.clone(),
        exports: args.exports.clone(),
        record: args.record,
        thermal: args.thermal,
        reference_temperature: args.reference_temperature,
        store: args.store.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::match_name;

    #[test]
    fn names_are_matched_field_by_field() {
        let fields = match_name("{serial}_{date}", "A_12_2025-03-01").unwrap();
        assert_eq!(fields, vec![("serial".into(), "A_12".into()), ("date".into(), "2025-03-01".into())]);
        assert_eq!(match_name("run-{serial}", "run-77").unwrap(), vec![("serial".into(), "77".into())]);
        assert!(match_name("{serial}_{date}", "A123").unwrap_err().contains("does not match"));
        assert!(match_name("{serial}{date}", "x").unwrap_err().contains("text between"));
        assert!(match_name("{ser ial}", "x").unwrap_err().contains("letters"));
    }
}
