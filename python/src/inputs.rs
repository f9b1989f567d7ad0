//! `accelcal.calibrate` and `accelcal.detect`: each data item (a path, a numpy array, a pandas
//! DataFrame) read into the core's `DataSet` (paths by the CLI's own reading code), then one record.

use crate::calibration::Calibration;
use crate::errors::{self, Pending};
use crate::options::Options;
use crate::plans::Plan;
use crate::samples::{Column, Samples};
use accelcal::export::views::LogViews;
use accelcal::record::{CalibrationRecord, DataSet};
use accelcal_cli::commands::calibrate::{self as cli, Args};
use accelcal_cli::failure::{CliResult, Failure};
use accelcal_cli::input::DataKind;
use accelcal_cli::pipeline::{refuse_unused_flags, session_of};
use numpy::ndarray::Axis;
use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use std::path::PathBuf;
use std::sync::Arc;

/// One column of a DataFrame or array, held (and borrowed read-only) while the work runs.
enum Held<'py> {
    Numbers(PyReadonlyArray1<'py, f64>),
    Labels(PyReadonlyArray1<'py, i64>, Vec<String>),
    Other,
}

/// Where one data item's samples are.
enum Source<'py> {
    Path(PathBuf),
    Array { name: String, array: PyReadonlyArray2<'py, f64> },
    Frame { name: String, names: Vec<String>, columns: Vec<Held<'py>>, rows: usize },
}

impl Source<'_> {
    fn name(&self) -> String {
        match self {
            Source::Path(path) => path.display().to_string(),
            Source::Array { name, .. } | Source::Frame { name, .. } => name.clone(),
        }
    }

    /// The samples in place, for the session.
    fn samples(&self) -> Option<Samples<'_>> {
        match self {
            Source::Path(_) => None,
            Source::Array { name, array } => {
                let view = array.as_array();
                let names: Vec<String> = match view.ncols() {
                    3 => ["x", "y", "z"].map(String::from).to_vec(),
                    _ => ["time_s", "x", "y", "z"].map(String::from).to_vec(),
                };
                let columns =
                    (0..view.ncols()).map(|j| Column::Numbers(view.index_axis_move(Axis(1), j))).collect();
                Some(Samples { name: name.clone(), names, columns, rows: view.nrows() })
            }
            Source::Frame { name, names, columns, rows } => Some(Samples {
                name: name.clone(),
                names: names.clone(),
                columns: columns
                    .iter()
                    .map(|held| match held {
                        Held::Numbers(values) => Column::Numbers(values.as_array()),
                        Held::Labels(codes, names) => {
                            Column::Labels { codes: codes.as_array(), names: names.clone() }
                        }
                        Held::Other => Column::Other,
                    })
                    .collect(),
                rows: *rows,
            }),
        }
    }
}

/// A plan keyword: a preset name or a plan TOML file as the CLI takes it, or an `accelcal.Plan`
/// (written to a temporary TOML file that the CLI reads, removed afterwards).
struct PlanText {
    text: String,
    temporary: Option<PathBuf>,
}

impl Drop for PlanText {
    fn drop(&mut self) {
        if let Some(path) = &self.temporary {
            let _ = std::fs::remove_file(path);
        }
    }
}

fn plan_text(value: &Bound<'_, PyAny>) -> PyResult<PlanText> {
    if let Ok(plan) = value.cast::<Plan>() {
        use std::sync::atomic::{AtomicU64, Ordering};
        static COUNT: AtomicU64 = AtomicU64::new(0);
        let path = std::env::temp_dir().join(format!(
            "accelcal-plan-{}-{}.toml",
            std::process::id(),
            COUNT.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::write(&path, plan.get().toml()).map_err(|error| {
            errors::message(format!("cannot write the plan to {}: {error}", path.display()))
        })?;
        return Ok(PlanText { text: path.display().to_string(), temporary: Some(path) });
    }
    if let Ok(text) = value.extract::<String>() {
        return Ok(PlanText { text, temporary: None });
    }
    if let Ok(path) = value.extract::<PathBuf>() {
        return Ok(PlanText { text: path.display().to_string(), temporary: None });
    }
    Err(errors::message("plan must be a preset name, a plan TOML file or an accelcal.Plan"))
}

/// A data item as given: a path (str or os.PathLike), a numpy array, or a pandas DataFrame.
fn source<'py>(data: &Bound<'py, PyAny>, label: Option<&str>, name: Option<&str>) -> PyResult<Source<'py>> {
    let py = data.py();
    let type_module: String = data.get_type().getattr("__module__")?.extract().unwrap_or_default();
    if type_module.starts_with("pandas") && data.hasattr("columns")? {
        return frame(data, label, name.unwrap_or("DataFrame"));
    }
    if let Ok(text) = data.extract::<String>() {
        return Ok(Source::Path(PathBuf::from(text)));
    }
    if data.hasattr("__fspath__")? {
        let path: PathBuf = py.import("os")?.call_method1("fspath", (data,))?.extract()?;
        return Ok(Source::Path(path));
    }
    if type_module.starts_with("numpy") || data.hasattr("__array__")? {
        let numpy = py.import("numpy")?;
        let array = match data.extract::<PyReadonlyArray2<'py, f64>>() {
            Ok(array) => array,
            // Another dtype (or a sequence): converted once to float64.
            Err(_) => numpy
                .call_method1("asarray", (data, numpy.getattr("float64")?))
                .and_then(|a| a.extract::<PyReadonlyArray2<'py, f64>>())
                .map_err(|_| {
                    errors::message(
                        "an array must be two-dimensional and numeric: N×3, or N×4 with time first",
                    )
                })?,
        };
        let shape = array.shape();
        if shape[1] != 3 && shape[1] != 4 {
            return Err(errors::message(format!(
                "an array must be N×3 (x, y, z) or N×4 (time in s, x, y, z), not {}×{}",
                shape[0], shape[1]
            )));
        }
        return Ok(Source::Array { name: name.unwrap_or("array").to_string(), array });
    }
    Err(errors::message(format!(
        "data must be a path, a numpy array, a pandas DataFrame or a list of (data, plan) pairs, not {}",
        data.get_type().name()?
    )))
}

/// A DataFrame's columns: numeric ones viewed as float64 (without a copy when they are float64),
/// the label column (`label`, by name or 1-based number) as pandas' factorize codes and names.
fn frame<'py>(data: &Bound<'py, PyAny>, label: Option<&str>, name: &str) -> PyResult<Source<'py>> {
    let py = data.py();
    let pandas = py.import("pandas")?;
    let numpy = py.import("numpy")?;
    let float64 = numpy.getattr("float64")?;
    let column_list = data.getattr("columns")?;
    let count: usize = column_list.len()?;
    let rows: usize = data.len()?;
    let mut names = Vec::with_capacity(count);
    for j in 0..count {
        let text: String = column_list.get_item(j)?.str()?.extract()?;
        // A name that reads as a number would make the header look like data.
        names.push(if text.trim().parse::<f64>().is_ok() { format!("column {text}") } else { text });
    }
    let label_column = label.and_then(|label| {
        names
            .iter()
            .position(|n| n == label)
            .or_else(|| label.parse::<usize>().ok().filter(|&i| (1..=count).contains(&i)).map(|i| i - 1))
    });
    if let (Some(label), None) = (label, label_column) {
        return Err(errors::message(format!(
            "label: the DataFrame has no column {label:?}; its columns: {}",
            names.join(", ")
        )));
    }
    let iloc = data.getattr("iloc")?;
    let mut columns = Vec::with_capacity(count);
    for j in 0..count {
        let series = iloc.get_item((pyo3::types::PySlice::full(py), j))?;
        if Some(j) == label_column {
            let factorized = pandas.call_method1("factorize", (&series,))?;
            let codes = numpy.call_method1("asarray", (factorized.get_item(0)?, numpy.getattr("int64")?))?;
            let uniques = factorized.get_item(1)?;
            let mut label_names = Vec::new();
            for unique in uniques.try_iter()? {
                label_names.push(unique?.str()?.extract::<String>()?);
            }
            columns.push(Held::Labels(codes.extract::<PyReadonlyArray1<'py, i64>>()?, label_names));
            continue;
        }
        let kind: String = series.getattr("dtype")?.getattr("kind")?.extract()?;
        if "fiub".contains(kind.as_str()) && !kind.is_empty() {
            let kwargs = PyDict::new(py);
            kwargs.set_item("dtype", &float64)?;
            kwargs.set_item("copy", false)?;
            let values = series.call_method("to_numpy", (), Some(&kwargs))?;
            columns.push(Held::Numbers(values.extract::<PyReadonlyArray1<'py, f64>>()?));
        } else {
            columns.push(Held::Other);
        }
    }
    Ok(Source::Frame { name: name.to_string(), names, columns, rows })
}

/// Tells the caller's `progress(done, total)` and checks for Ctrl-C, from a thread without the GIL.
struct Progress {
    callback: Option<Py<PyAny>>,
    pending: Pending,
}

impl Progress {
    fn tell(&self, done: u64, total: u64) -> CliResult {
        Python::attach(|py| {
            py.check_signals().map_err(|error| self.pending.keep(error))?;
            if let Some(callback) = &self.callback {
                callback.call1(py, (done, total)).map_err(|error| self.pending.keep(error))?;
            }
            Ok(())
        })
    }
}

/// How reading or calibrating stopped.
enum Stop {
    Failed(Failure),
    Refused(String),
}

impl From<Failure> for Stop {
    fn from(failure: Failure) -> Stop {
        Stop::Failed(failure)
    }
}

/// What one data item gave: its data set and, for a log read from a file, its views.
struct Read {
    data: DataSet,
    views: Option<LogViews>,
    report: String,
}

/// One item as the work without the GIL takes it: a path, or samples viewed in place.
enum Prepared<'a> {
    Path(PathBuf),
    Samples(Samples<'a>),
}

impl Source<'_> {
    fn prepared(&self) -> Prepared<'_> {
        match (self, self.samples()) {
            (_, Some(samples)) => Prepared::Samples(samples),
            (Source::Path(path), None) => Prepared::Path(path.clone()),
            (_, None) => Prepared::Path(PathBuf::from(self.name())),
        }
    }
}

/// Reads one item under `args` with its own plan (else `args`' plan, else recognised); a refusal
/// is [`Stop::Refused`] with the CLI's message.
fn read_item(
    args: &Args,
    source: &Prepared<'_>,
    plan: Option<&str>,
    progress: &Arc<Progress>,
) -> Result<Read, Stop> {
    let read = match source {
        Prepared::Path(path) => {
            let found = cli::read_file(args, path, plan)?;
            Read { data: found.data, views: found.views, report: found.report }
        }
        Prepared::Samples(samples) => {
            // As for a file: a flag with no effect on this kind of data is an error naming it.
            let kind = if args.label.is_some() { DataKind::Labelled } else { DataKind::Raw };
            refuse_unused_flags(kind, &args.log.read, &args.log.detect)?;
            let spec = args.plan.spec(plan)?;
            let session = session_of(&spec, &args.log.read, args.label.as_deref(), &args.log.detect)?;
            let mut tell = |done, total| progress.tell(done, total);
            let data = samples.data_set(session, &mut tell)?;
            let report =
                format!("{}: {} samples, {} plateaus\n", samples.name, samples.rows, data.plateaus.len());
            Read { data, views: None, report }
        }
    };
    match read.data.refusal() {
        Some(finding) => Err(Stop::Refused(format!("{}: {}", read.data.name, finding.message))),
        None => Ok(read),
    }
}

/// The items of `data`: one, or a list of `(data, plan)` pairs (or bare items) for a joint fit.
fn items<'py>(
    data: &Bound<'py, PyAny>,
    label: Option<&str>,
    name: Option<&str>,
) -> PyResult<Vec<(Source<'py>, Option<PlanText>)>> {
    if let Ok(list) = data.cast::<PyList>() {
        if list.is_empty() {
            return Err(errors::message("data: the list is empty; give at least one (data, plan) pair"));
        }
        let mut items = Vec::new();
        for (index, item) in list.iter().enumerate() {
            let default_name = format!("{}[{index}]", name.unwrap_or("data"));
            let (item, plan) = match item.cast::<PyTuple>() {
                Ok(pair) if pair.len() == 2 => (pair.get_item(0)?, Some(pair.get_item(1)?)),
                Ok(_) => return Err(errors::message(format!("data[{index}]: expected a (data, plan) pair"))),
                Err(_) => (item.clone(), None),
            };
            let plan = match plan {
                Some(plan) if !plan.is_none() => Some(plan_text(&plan)?),
                _ => None,
            };
            items.push((source(&item, label, Some(&default_name))?, plan));
        }
        return Ok(items);
    }
    Ok(vec![(source(data, label, name)?, None)])
}

/// The keywords `detect` takes; `calibrate` takes them too, with [`SOLVING_KEYWORDS`].
const READING_KEYWORDS: [&str; 17] = [
    "columns",
    "label",
    "rate",
    "gravity",
    "allow_partial",
    "white_noise_type_a",
    "delimiter",
    "rate_column",
    "temperature_column",
    "min_duration",
    "noise",
    "settle",
    "band",
    "max_error",
    "max_tilt",
    "name",
    "progress",
];

/// The keywords of the solver, `calibrate`'s only.
const SOLVING_KEYWORDS: [&str; 10] = [
    "method",
    "model",
    "unit",
    "meta",
    "exclude",
    "rails",
    "outlier_threshold",
    "allow_exact",
    "thermal",
    "reference_temperature",
];

/// The keyword arguments as the CLI's flags take them, the item name and the progress callback.
/// A keyword that is not in `allowed` is a `TypeError`, as Python's own; None leaves a default.
fn keywords(
    function: &str,
    given: &Bound<'_, PyDict>,
    allowed: &[&str],
) -> PyResult<(Options, Option<String>, Option<Py<PyAny>>)> {
    let mut options =
        Options { method: "lsq".to_string(), model: "auto".to_string(), hash: true, ..Options::default() };
    let (mut name, mut progress) = (None, None);
    for (key, value) in given.iter() {
        let key: String = key.extract()?;
        if !allowed.contains(&key.as_str()) {
            return Err(PyTypeError::new_err(format!(
                "{function}() got an unexpected keyword argument '{key}'"
            )));
        }
        if value.is_none() {
            continue;
        }
        let kind = || value.get_type().name().map(|n| n.to_string()).unwrap_or_default();
        let text = || {
            value
                .extract::<String>()
                .map_err(|_| errors::message(format!("{key}: expected a str, got {}", kind())))
        };
        let flag = || {
            value
                .extract::<bool>()
                .map_err(|_| errors::message(format!("{key}: expected a bool, got {}", kind())))
        };
        let number = || {
            value
                .extract::<f64>()
                .map_err(|_| errors::message(format!("{key}: expected a number, got {}", kind())))
        };
        let texts = || -> PyResult<Vec<String>> {
            if let Ok(one) = value.extract::<String>() {
                return Ok(vec![one]);
            }
            value.try_iter()?.map(|item| item?.str()?.extract::<String>()).collect()
        };
        match key.as_str() {
            "method" => options.method = text()?,
            "model" => options.model = text()?,
            "unit" => options.unit = Some(text()?),
            "label" => options.label = Some(text()?),
            "delimiter" => options.delimiter = Some(text()?),
            "rate_column" => options.rate_column = Some(text()?),
            "temperature_column" => options.temperature_column = Some(text()?),
            "name" => name = Some(text()?),
            "columns" => options.columns = Some(texts()?.join(",")),
            "exclude" => options.exclude = texts()?,
            "allow_exact" => options.allow_exact = flag()?,
            "thermal" => options.thermal = flag()?,
            "allow_partial" => options.allow_partial = flag()?,
            "white_noise_type_a" => options.white_noise_type_a = flag()?,
            "rails" => {
                options.rails =
                    Some(value.extract::<(f64, f64)>().map_err(|_| {
                        errors::message(format!("rails: expected (low, high), got {}", kind()))
                    })?)
            }
            "meta" => {
                let meta = value.cast::<PyDict>().map_err(|_| errors::message("meta: expected a dict"))?;
                for (key, value) in meta.iter() {
                    options.meta.insert(key.str()?.extract()?, value.str()?.extract()?);
                }
            }
            "progress" => progress = Some(value.unbind()),
            numeric => {
                let slot = match numeric {
                    "rate" => &mut options.rate,
                    "gravity" => &mut options.gravity,
                    "outlier_threshold" => &mut options.outlier_threshold,
                    "min_duration" => &mut options.min_duration,
                    "noise" => &mut options.noise,
                    "settle" => &mut options.settle,
                    "band" => &mut options.band,
                    "max_error" => &mut options.max_error,
                    "reference_temperature" => &mut options.reference_temperature,
                    _ => &mut options.max_tilt,
                };
                *slot = Some(number()?);
            }
        }
    }
    Ok((options, name, progress))
}

/// Runs `work` without the GIL, with the progress hook on the CLI's byte bars, and raises what it
/// stopped with: the callback's exception or Ctrl-C first, then a refusal, then a failure.
fn run<T: Send>(
    py: Python<'_>,
    progress: Option<Py<PyAny>>,
    work: impl FnOnce(&Arc<Progress>) -> Result<T, Stop> + Send,
) -> PyResult<T> {
    let progress = Arc::new(Progress { callback: progress, pending: Pending::default() });
    let outcome = py.detach(|| {
        let hook_progress = Arc::clone(&progress);
        let hook = Box::new(move |done, total| hook_progress.tell(done, total));
        accelcal_cli::progress::with_hook(hook, || work(&progress))
    });
    if let Some(error) = progress.pending.take() {
        return Err(error);
    }
    outcome.map_err(|stop| match stop {
        Stop::Refused(message) => errors::refused(&message),
        Stop::Failed(failure) => errors::failure(failure),
    })
}

/// Calibrates an accelerometer from `data`: one call of the core for the whole record.
///
/// `data` is a path (plateau table, labelled log with `label=`, or raw log), a numpy array (N×3, or
/// N×4 with time in s first), a pandas DataFrame (columns by name; `label=` for a labelled
/// session), or a list of `(data, plan)` pairs fitted jointly. Keywords are the flags of
/// `accelcal calibrate` (`max_error=` is `--max-error`), with the same defaults and checks; besides
/// those, `name=` names an array in messages and `progress=` is called with (done, total): bytes of
/// a file, rows of an array.
#[pyfunction]
#[pyo3(signature = (
    data, plan=None, method=None, model=None, columns=None, label=None, rate=None, gravity=None,
    unit=None, meta=None, **keywords
))]
#[allow(clippy::too_many_arguments)]
pub fn calibrate<'py>(
    py: Python<'py>,
    data: &Bound<'py, PyAny>,
    plan: Option<&Bound<'py, PyAny>>,
    method: Option<&Bound<'py, PyAny>>,
    model: Option<&Bound<'py, PyAny>>,
    columns: Option<&Bound<'py, PyAny>>,
    label: Option<&Bound<'py, PyAny>>,
    rate: Option<&Bound<'py, PyAny>>,
    gravity: Option<&Bound<'py, PyAny>>,
    unit: Option<&Bound<'py, PyAny>>,
    meta: Option<&Bound<'py, PyAny>>,
    keywords: Option<&Bound<'py, PyDict>>,
) -> PyResult<Calibration> {
    let given = PyDict::new(py);
    let named =
        [("method", method), ("model", model), ("columns", columns), ("label", label), ("rate", rate)];
    for (key, value) in named.into_iter().chain([("gravity", gravity), ("unit", unit), ("meta", meta)]) {
        given.set_item(key, value)?;
    }
    if let Some(keywords) = keywords {
        given.update(keywords.as_mapping())?;
    }
    let allowed: Vec<&str> = READING_KEYWORDS.iter().chain(&SOLVING_KEYWORDS).copied().collect();
    let (mut options, name, progress) = self::keywords("calibrate", &given, &allowed)?;
    let plan = plan.filter(|p| !p.is_none()).map(plan_text).transpose()?;
    options.plan = plan.as_ref().map(|p| p.text.clone());
    let items = items(data, options.label.as_deref(), name.as_deref())?;
    let names: Vec<String> = items.iter().map(|(source, _)| source.name()).collect();
    let args = options.args(&names)?;
    let prepared: Vec<(Prepared<'_>, Option<&str>)> = items
        .iter()
        .map(|(source, plan)| (source.prepared(), plan.as_ref().map(|p| p.text.as_str())))
        .collect();
    let (record, views) =
        run(py, progress, |progress| -> Result<(CalibrationRecord, Option<LogViews>), Stop> {
            cli::check(&args)?;
            let mut read = Vec::with_capacity(prepared.len());
            for (source, plan) in &prepared {
                read.push(read_item(&args, source, *plan, progress)?);
            }
            let data: Vec<DataSet> = read.iter().map(|r| r.data.clone()).collect();
            let record = cli::record_of(&args, &data)?;
            let views = match read.as_mut_slice() {
                [one] => one.views.take(),
                _ => None,
            };
            Ok((record, views))
        })?;
    drop(prepared);
    drop(plan);
    Ok(Calibration::new(record, views))
}

/// Finds the plateaus of `data` (or averages a labelled session) for its plan, without fitting;
/// takes the reading and detection keywords of `calibrate`.
///
/// Returns a dict: `plan`, `plan_choice` (the plan recognised and why, or None), `plateaus` (one
/// dict per plateau: position, label, set_g, mean, std, count), `findings`, `report`. A log that
/// does not fit its plan raises `RefusedError`.
#[pyfunction]
#[pyo3(signature = (data, plan=None, **keywords))]
pub fn detect<'py>(
    py: Python<'py>,
    data: &Bound<'py, PyAny>,
    plan: Option<&Bound<'py, PyAny>>,
    keywords: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let given = keywords.cloned().unwrap_or_else(|| PyDict::new(py));
    let (mut options, name, progress) = self::keywords("detect", &given, &READING_KEYWORDS)?;
    options.hash = false;
    let plan = plan.filter(|p| !p.is_none()).map(plan_text).transpose()?;
    options.plan = plan.as_ref().map(|p| p.text.clone());
    let source = source(data, options.label.as_deref(), name.as_deref())?;
    let args = options.args(&[source.name()])?;
    let prepared = source.prepared();
    let read = run(py, progress, |progress| {
        args.log.validate()?;
        read_item(&args, &prepared, None, progress)
    })?;
    drop(plan);
    let data = &read.data;
    let out = PyDict::new(py);
    out.set_item("plan", &data.plan.name)?;
    let choice = match &data.plan_choice {
        Some(choice) => {
            let d = PyDict::new(py);
            d.set_item("plan", &choice.plan.name)?;
            d.set_item("reason", &choice.reason)?;
            Some(d)
        }
        None => None,
    };
    out.set_item("plan_choice", choice)?;
    out.set_item("plateaus", crate::calibration::plateau_dicts(py, &data.plan, &data.plateaus)?)?;
    out.set_item("findings", crate::calibration::finding_dicts(py, &data.findings)?)?;
    out.set_item("report", &read.report)?;
    Ok(out)
}
