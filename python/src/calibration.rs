//! `accelcal.Calibration`: the core's calibration record, and its views (arrays, dicts, the JSON,
//! imucal's JSON, the HTML report, the certificate, compensation), each made by the core.

use crate::errors;
use accelcal::export::certificate::certificate;
use accelcal::export::escape::escape;
use accelcal::export::format::html;
use accelcal::export::html_report::{Report, html_report};
use accelcal::export::parameters::parameter_rows;
use accelcal::export::views::LogViews;
use accelcal::formats::imucal_json::write_imucal_json_of;
use accelcal::record::CalibrationRecord;
use accelcal::session::Finding;
use accelcal::{Plan, Plateau};
use numpy::ndarray::{Array2, Axis};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// A calibration: the model, its uncertainties and budget, the fit, the plateaus, the findings and
/// provenance, as one record of the core. Make one with `accelcal.calibrate(...)` or
/// `Calibration.from_json(text)`.
#[derive(Debug)]
#[pyclass(frozen, module = "accelcal")]
pub struct Calibration {
    record: CalibrationRecord,
    /// A log's views (its envelope with the plateaus marked, its preview), for the HTML report's
    /// detection and raw-versus-compensated plots (as the CLI's).
    views: Option<LogViews>,
}

impl Calibration {
    pub fn new(record: CalibrationRecord, views: Option<LogViews>) -> Calibration {
        Calibration { record, views }
    }

    /// A member of the calibration JSON, as Python objects.
    fn json_member<'py>(&self, py: Python<'py>, member: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
        let document = py.import("json")?.call_method1("loads", (self.record.to_json(),))?;
        let value = document.call_method1("get", (member,))?;
        Ok((!value.is_none()).then_some(value))
    }
}

/// Writes `text` to `path`, or returns it when no path is given.
fn written(py: Python<'_>, text: String, path: Option<PathBuf>) -> PyResult<Option<Py<PyAny>>> {
    match path {
        Some(path) => {
            std::fs::write(&path, text)
                .map_err(|error| errors::message(format!("{}: cannot write: {error}", path.display())))?;
            Ok(None)
        }
        None => Ok(Some(text.into_pyobject(py)?.into_any().unbind())),
    }
}

/// The members of the calibration JSON that the budget writes.
const BUDGET_MEMBERS: [&str; 6] = [
    "uncertainty_scope",
    "uncertainty_budget",
    "coverage_factor",
    "expanded",
    "parameter_names",
    "covariance",
];

#[pymethods]
impl Calibration {
    /// The bias U0 (output unit), x y z.
    #[getter]
    fn bias<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.record.calibration.model.bias)
    }

    /// The matrix K (output unit per g), row = output axis, column = input axis.
    #[getter]
    fn matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let m = self.record.calibration.model.matrix;
        Array2::from_shape_fn((3, 3), |(i, j)| m[i][j]).into_pyarray(py)
    }

    /// The own-axis second-order terms K2 (output unit per g²), or None for a linear model.
    #[getter]
    fn k2<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.record.calibration.model.second_order.map(|k2| PyArray1::from_slice(py, &k2))
    }

    /// The parameters' combined covariance (k = 1) in `parameter_names` order: the budget's, else
    /// the solver's; None when there is neither.
    #[getter]
    fn covariance<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        let rows = match (&self.record.extras.budget, &self.record.solution) {
            (Some(budget), _) => Some(budget.covariance.clone()),
            (None, Some(solution)) => solution.covariance.clone(),
            (None, None) => None,
        };
        rows.map(|rows| PyArray2::from_vec2(py, &rows).map_err(|e| errors::message(e.to_string())))
            .transpose()
    }

    /// Names of the covariance's rows and columns.
    #[getter]
    fn parameter_names(&self) -> Vec<String> {
        match (&self.record.extras.budget, &self.record.solution) {
            (Some(budget), _) => budget.parameter_names.clone(),
            (None, Some(solution)) if solution.covariance.is_some() => solution.parameter_names.clone(),
            _ => Vec::new(),
        }
    }

    /// Standard uncertainties by parameter name (`U0x`, `k_xx`, `k_yx`, `k2_x`...), in the paper's order.
    #[getter]
    fn u<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        for row in parameter_rows(&self.record.calibration) {
            if let Some(sigma) = row.sigma {
                out.set_item(row.name, sigma)?;
            }
        }
        Ok(out)
    }

    /// The GUM uncertainty budget, or None: the calibration JSON's members `uncertainty_scope`
    /// (what it covers), `uncertainty_budget` (each parameter's components), `coverage_factor`,
    /// `expanded`, `parameter_names` and `covariance`, in one dict.
    #[getter]
    fn budget<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        if self.record.extras.budget.is_none() {
            return Ok(None);
        }
        let out = PyDict::new(py);
        for member in BUDGET_MEMBERS {
            if let Some(value) = self.json_member(py, member)? {
                out.set_item(member, value)?;
            }
        }
        Ok(Some(out))
    }

    /// The fit summary (the calibration JSON's `fit`): residual rms, χ² per degree of freedom,
    /// condition, adequacy, model selection, exclusions.
    #[getter]
    fn fit<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.json_member(py, "fit")
    }

    /// The thermal model (the calibration JSON's `thermal`, made with `thermal=True`), or None: a dict
    /// of `reference_c` (T_ref, °C), `range_c` (the calibrated range), `temperatures_c`, `degrees`
    /// (each group's), `coefficients` (dicts of parameter, degree, value and standard uncertainty u:
    /// the coefficient of (T − T_ref)^degree), `channels`, `adequate`, `selection` and the rest.
    #[getter]
    fn thermal<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let Some(thermal) = self.json_member(py, "thermal")? else { return Ok(None) };
        let coefficients = PyList::empty(py);
        for channel in thermal.get_item("channels")?.try_iter()? {
            for term in channel?.get_item("terms")?.try_iter()? {
                coefficients.append(term?)?;
            }
        }
        thermal.set_item("coefficients", coefficients)?;
        Ok(Some(thermal))
    }

    /// Every warning: the data's first, then the solver's and the budget's.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.record.warnings().to_vec()
    }

    /// What the sessions found in the logs: dicts of kind, severity, message, plateaus.
    #[getter]
    fn findings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        finding_dicts(py, &self.record.findings)
    }

    /// Whether the model passed its χ² test; None without plateau variances.
    #[getter]
    fn adequate(&self) -> Option<bool> {
        self.record.calibration.fit.adequate
    }

    /// The error model: "linear" or "quadratic".
    #[getter]
    fn model(&self) -> &'static str {
        self.record.calibration.model_kind().name()
    }

    /// The solver: "lsq", "paper", "ferraris" or "ellipsoid".
    #[getter]
    fn method(&self) -> &'static str {
        self.record.calibration.method.name()
    }

    /// The name of the plan fitted (for a joint fit, the merged plan).
    #[getter]
    fn plan(&self) -> String {
        self.record.calibration.plan.name.clone()
    }

    /// Local gravity (m/s²) of the plan.
    #[getter]
    fn gravity(&self) -> f64 {
        self.record.calibration.gravity_m_s2
    }

    /// The output unit of the channels.
    #[getter]
    fn unit(&self) -> String {
        self.record.calibration.output_unit.clone()
    }

    /// The data the calibration came from, as the JSON's `source` names it.
    #[getter]
    fn source(&self) -> String {
        self.record.calibration.source.clone()
    }

    /// Identity and conditions stored with the calibration.
    #[getter]
    fn meta(&self) -> BTreeMap<String, String> {
        self.record.extras.meta.clone()
    }

    /// The plateau table given to the solver: dicts of position, label, set_g, mean, std, count.
    #[getter]
    fn plateaus<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        plateau_dicts(py, &self.record.calibration.plan, &self.record.plateaus)
    }

    /// The headline error (g) of the calibration's check on its own plateaus, or None.
    #[getter]
    fn headline_error(&self) -> Option<f64> {
        self.record.headline_error()
    }

    /// The version 2 calibration JSON: byte for byte the CLI's `--json` for the same input and options.
    fn to_json(&self) -> String {
        self.record.to_json()
    }

    /// A calibration read back from its JSON (version 1 or 2).
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Calibration> {
        CalibrationRecord::from_json(text).map(|record| Calibration::new(record, None)).map_err(errors::core)
    }

    /// The inputs (g) that produced the outputs `array` (N×3, or one reading of 3): the model's
    /// inverse, `a = K⁻¹(U − U0)`, by Newton's method with K2. A thermal calibration needs
    /// `temperature` (°C: one value, or one per row) and compensates each row at its temperature,
    /// as `accelcal compensate` does, warning with the count of rows outside the calibrated range;
    /// a calibration without a thermal model refuses a temperature.
    #[pyo3(signature = (array, temperature=None))]
    fn compensate<'py>(
        &self,
        py: Python<'py>,
        array: &Bound<'py, PyAny>,
        temperature: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let temperature = temperature.filter(|t| !t.is_none());
        let thermal = self.record.extras.thermal.as_ref();
        match (thermal, temperature.is_some()) {
            (Some(_), false) => {
                return Err(errors::message(
                    "temperature: the calibration has a thermal model: give the readings' temperature (°C) \
                     with temperature=, one value or one per row",
                ));
            }
            (None, true) => {
                return Err(errors::message(
                    "temperature: the calibration has no thermal model (calibrate with thermal=True for one); \
                     compensate without temperature=",
                ));
            }
            _ => {}
        }
        let numpy = py.import("numpy")?;
        let array = numpy.call_method1("asarray", (array, numpy.getattr("float64")?))?;
        let one = array.getattr("ndim")?.extract::<usize>()? == 1;
        let array = if one { array.call_method1("reshape", (1, -1))? } else { array };
        let array: PyReadonlyArray2<'_, f64> = array
            .extract()
            .map_err(|_| errors::message("compensate takes an N×3 array of outputs (or one reading of 3)"))?;
        if array.shape()[1] != 3 {
            return Err(errors::message(format!(
                "compensate takes an N×3 array of outputs, not {}×{}",
                array.shape()[0],
                array.shape()[1]
            )));
        }
        let rows = array.shape()[0];
        let temperatures = match (thermal, temperature) {
            (Some(_), Some(t)) => Some(temperatures(py, t, rows)?),
            _ => None,
        };
        let model = &self.record.calibration.model;
        let view = array.as_array();
        let out = py.detach(|| -> accelcal::Result<(Vec<f64>, usize)> {
            let inverse = model.inverse_matrix()?;
            let mut out = Vec::with_capacity(view.nrows() * 3);
            // The model and its inverse at the last temperature seen, as the CLI's writer keeps them.
            let mut last: Option<(f64, accelcal::SensorModel, accelcal::Mat3)> = None;
            let mut outside = 0;
            for (row, u) in view.axis_iter(Axis(0)).enumerate() {
                let in_row = |error: accelcal::Error| accelcal::Error::data(format!("row {row}: {error}"));
                let u = [u[0], u[1], u[2]];
                let a = match (thermal, &temperatures) {
                    (Some(thermal), Some(t)) => {
                        let t = t[row];
                        outside += usize::from(!thermal.covers(t));
                        if last.as_ref().is_none_or(|(seen, _, _)| *seen != t) {
                            let at = thermal.model_at(t);
                            let inverse = at.inverse_matrix().map_err(in_row)?;
                            last = Some((t, at, inverse));
                        }
                        match &last {
                            Some((_, at, inverse)) => at.compensate_with_inverse(inverse, u),
                            None => Err(accelcal::Error::data("no thermal model")),
                        }
                    }
                    _ => model.compensate_with_inverse(&inverse, u),
                }
                .map_err(in_row)?;
                if !a.iter().all(|v| v.is_finite()) {
                    return Err(accelcal::Error::data(format!("row {row}: the compensated value overflows")));
                }
                out.extend_from_slice(&a);
            }
            Ok((out, outside))
        });
        let (out, outside) = out.map_err(errors::core)?;
        if let Some(thermal) = thermal.filter(|_| outside > 0) {
            let message = format!(
                "{outside} of {rows} samples lie outside the calibrated temperature range {} to {} °C: their \
                 compensation extrapolates the thermal polynomials and is not covered by the calibration",
                accelcal::session::trimmed(thermal.range_c.0, 2),
                accelcal::session::trimmed(thermal.range_c.1, 2)
            );
            let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
            py.import("warnings")?.call_method1("warn", (message, category, 1))?;
        }
        let rows = out.len() / 3;
        let result = Array2::from_shape_vec((rows, 3), out).map_err(|e| errors::message(e.to_string()))?;
        let result = result.into_pyarray(py).into_any();
        if one { result.call_method1("reshape", (3,)) } else { Ok(result) }
    }

    /// imucal's calibration JSON (K_a, R_a, b_a), loadable by `imucal.management.load_calibration_info`.
    fn to_imucal(&self) -> PyResult<String> {
        write_imucal_json_of(&self.record.calibration, &self.record.extras).map_err(errors::core)
    }

    /// The self-contained HTML report (parameters, fit, plots, the calibration JSON): written to
    /// `path`, or returned as text without one.
    #[pyo3(signature = (path=None))]
    fn report(&self, py: Python<'_>, path: Option<PathBuf>) -> PyResult<Option<Py<PyAny>>> {
        let mut report = Report::of_record(&self.record);
        let (envelope, series) =
            self.views.as_ref().map(|v| v.report_parts(&self.record.calibration)).unwrap_or_default();
        report.envelope = envelope.as_ref();
        report.time_series = series.as_ref();
        let text = py.detach(|| html_report(&report)).map_err(errors::core)?;
        written(py, text, path)
    }

    /// The calibration certificate (self-contained HTML, A4): written to `path`, or returned as
    /// text. `meta` (sensor, serial, customer, operator, date, temperature_c, rig, traceability,
    /// notes) adds to and replaces the calibration's own.
    #[pyo3(signature = (path=None, meta=None))]
    fn certificate(
        &self,
        py: Python<'_>,
        path: Option<PathBuf>,
        meta: Option<BTreeMap<String, String>>,
    ) -> PyResult<Option<Py<PyAny>>> {
        let mut extras = self.record.extras.clone();
        for (key, value) in meta.unwrap_or_default() {
            let (key, value) = accelcal::export::certificate::parse_meta(&format!("{key}={value}"))
                .map_err(|error| errors::message(format!("meta: {error}")))?;
            extras.meta.insert(key, value);
        }
        let text = certificate(&self.record.calibration, &extras).map_err(errors::core)?;
        written(py, text, path)
    }

    /// The parameters with their standard uncertainties, as an HTML table (Jupyter).
    fn _repr_html_(&self) -> String {
        let calibration = &self.record.calibration;
        let mut out = String::from("<div class=\"accelcal-calibration\">");
        out.push_str(&format!(
            "<p><b>accelcal calibration</b>: {} ({} model), plan {}, {} plateaus{}</p>",
            escape(calibration.method.describe()),
            calibration.model_kind().name(),
            escape(&calibration.plan.name),
            calibration.fit.plateaus,
            match calibration.fit.adequate {
                Some(true) => ", model adequate (χ² test passed)",
                Some(false) => ", <b>model inadequate</b> (χ² test failed)",
                None => "",
            }
        ));
        out.push_str("<table><thead><tr><th>parameter</th><th>value</th><th>u (k = 1)</th><th>unit</th></tr></thead><tbody>");
        for row in parameter_rows(calibration) {
            out.push_str(&format!(
                "<tr><td>{}</td><td style=\"text-align:right\">{}</td><td style=\"text-align:right\">{}</td><td>{}</td></tr>",
                escape(&row.name),
                html(&row.value_text),
                html(&row.sigma_text),
                escape(&row.unit)
            ));
        }
        out.push_str("</tbody></table>");
        if !calibration.warnings.is_empty() {
            out.push_str("<ul>");
            for warning in &calibration.warnings {
                out.push_str(&format!("<li>warning: {}</li>", escape(warning)));
            }
            out.push_str("</ul>");
        }
        out.push_str("</div>");
        out
    }

    fn __repr__(&self) -> String {
        let calibration = &self.record.calibration;
        format!(
            "<accelcal.Calibration {} {} plan={} plateaus={} warnings={}>",
            calibration.method.name(),
            calibration.model_kind().name(),
            calibration.plan.name,
            calibration.fit.plateaus,
            calibration.warnings.len()
        )
    }
}

/// `temperature` (°C) for `rows` readings: one number for all, or one per row; each finite, a single
/// value within the core's physical bounds.
fn temperatures(py: Python<'_>, temperature: &Bound<'_, PyAny>, rows: usize) -> PyResult<Vec<f64>> {
    let numpy = py.import("numpy")?;
    let refused = || errors::message("temperature: expected a number (°C) or an array of one per row");
    let values =
        numpy.call_method1("asarray", (temperature, numpy.getattr("float64")?)).map_err(|_| refused())?;
    match values.getattr("ndim")?.extract::<usize>()? {
        0 => {
            let t: f64 = values.extract().map_err(|_| refused())?;
            accelcal::limits::check_temperature("temperature", t).map_err(errors::core)?;
            Ok(vec![t; rows])
        }
        1 => {
            let t: Vec<f64> = values.call_method0("tolist")?.extract().map_err(|_| refused())?;
            if t.len() != rows {
                return Err(errors::message(format!(
                    "temperature: {} values for {rows} rows: give one per row, or one for all",
                    t.len()
                )));
            }
            if let Some(row) = t.iter().position(|v| !v.is_finite()) {
                return Err(errors::message(format!(
                    "temperature: row {row}: {} is not a finite number",
                    t[row]
                )));
            }
            Ok(t)
        }
        _ => Err(refused()),
    }
}

/// Findings as dicts: kind, severity, message, plateaus.
pub fn finding_dicts<'py>(py: Python<'py>, findings: &[Finding]) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(py);
    for finding in findings {
        let d = PyDict::new(py);
        d.set_item("kind", finding.kind.name())?;
        d.set_item("severity", finding.severity.name())?;
        d.set_item("message", &finding.message)?;
        d.set_item("plateaus", &finding.plateaus)?;
        list.append(d)?;
    }
    Ok(list)
}

/// Plateaus as dicts: position (0-based), label, set_g, mean, std, count, omega_rad_s, temperature_c.
pub fn plateau_dicts<'py>(
    py: Python<'py>,
    plan: &Plan,
    plateaus: &[Plateau],
) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(py);
    for plateau in plateaus {
        let d = PyDict::new(py);
        d.set_item("position", plateau.position)?;
        d.set_item("label", plan.positions.get(plateau.position).map(|p| p.label.clone()))?;
        d.set_item("set_g", plateau.set_g)?;
        d.set_item("mean", plateau.mean.to_vec())?;
        d.set_item("std", plateau.std.map(|s| s.to_vec()))?;
        d.set_item("count", plateau.count)?;
        d.set_item("omega_rad_s", plateau.omega_rad_s)?;
        d.set_item("temperature_c", plateau.temperature_c)?;
        list.append(d)?;
    }
    Ok(list)
}
