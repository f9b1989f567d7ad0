//! A self-contained HTML report: one file that opens anywhere with no server and no network.
//!
//! The report holds the parameters in the layout of the paper's Table 2 (biases, scale factors,
//! cross-couplings, second-order terms) with ± standard uncertainties and units, the fit diagnostics,
//! the plateau and residual table, an evaluation table when given, the plots as inline SVG, and the
//! calibration JSON in a `<script type="application/json" id="accelcal-calibration">` block that tools
//! can read back. The style sheet is inline and the plot font is embedded as a data URI, so the text
//! renders with the metrics it was laid out with. There is no executable script.
//!
//! Every string that comes from the user (file names, labels, plan names, the source) is HTML-escaped.
//! In the JSON block every `<`, `>` and `&` is written as a `\u003c`-style escape, which JSON reads
//! as the same character and which cannot end the block (`</script>`) or open a comment (`<!--`).

pub use crate::export::escape::{escape, json_for_script};
use crate::export::figures::{Figure, FigureSources, figure_html, figures};
use crate::export::format::{self, html};
use crate::export::parameters::parameter_rows;
use crate::export::svg::{EnvelopeTrace, ErrorComparison, TimeSeries, backend::FONT_BYTES};
use crate::formats::calibration_json::write_calibration_json;
use crate::plan::Rig;
use crate::solve::{Calibration, PlateauResidual};
use crate::{AXIS_NAMES, Plateau, Result};
use base64::Engine;
use std::fmt::Write;

/// What goes into a report; only the calibration is required.
#[derive(Debug, Clone, Copy)]
pub struct Report<'a> {
    pub calibration: &'a Calibration,
    /// Heading of the page; the calibration's source when empty.
    pub title: &'a str,
    /// The plateau table the calibration was fitted to (indices match `residuals`).
    pub plateaus: &'a [Plateau],
    /// Residuals from the solver; computed from the model when `None`.
    pub residuals: Option<&'a [PlateauResidual]>,
    /// Notes from the solver (plateaus left out...).
    pub warnings: &'a [String],
    /// Names of the input files.
    pub files: &'a [String],
    /// Absolute errors of several calibrations (the paper's Table 4).
    pub comparison: Option<&'a ErrorComparison>,
    pub envelope: Option<&'a EnvelopeTrace>,
    pub time_series: Option<&'a TimeSeries>,
    /// The uncertainty budget, when one was made: its scope is stated next to the numbers and its
    /// covariance gives the compensated-reading plot.
    pub budget: Option<&'a crate::uncertainty::UncertaintyBudget>,
    /// The thermal model, when the calibration has one: its section and the `thermal` figure.
    pub thermal: Option<&'a crate::solve::thermal::ThermalModel>,
}

impl<'a> Report<'a> {
    pub fn new(calibration: &'a Calibration) -> Report<'a> {
        Report {
            calibration,
            title: "",
            plateaus: &[],
            residuals: None,
            warnings: &[],
            files: &[],
            comparison: None,
            envelope: None,
            time_series: None,
            budget: None,
            thermal: None,
        }
    }

    /// What a calibration record shows: its plateaus, residuals, warnings, files and budget.
    pub fn of_record(record: &'a crate::record::CalibrationRecord) -> Report<'a> {
        Report {
            plateaus: &record.plateaus,
            residuals: Some(&record.residuals),
            warnings: record.warnings(),
            files: &record.files,
            budget: record.extras.budget.as_ref(),
            thermal: record.extras.thermal.as_ref(),
            ..Report::new(&record.calibration)
        }
    }
}

/// Id of the script element that holds the calibration JSON.
pub const CALIBRATION_JSON_ID: &str = "accelcal-calibration";

/// The report as one HTML document.
///
/// A plot that cannot be drawn from the given data (mismatched lengths, nothing finite...) is replaced
/// by a note saying why, so the report itself is always made; the `Result` is kept for the inputs a
/// later version may refuse.
pub fn html_report(report: &Report<'_>) -> Result<String> {
    let plots = figures(&FigureSources { report: Some(report), noise: None }, None);
    let mut out = String::with_capacity(256 * 1024);
    // Writing to a String cannot fail.
    let _ = write_document(&mut out, report, &plots);
    Ok(out)
}

const STYLE: &str = "\
body{font-family:'DejaVu Sans',Verdana,Arial,sans-serif;color:#222;margin:0 auto;max-width:1000px;\
padding:24px 20px 60px;line-height:1.45}\
h1{font-size:1.6em;margin:0 0 4px}h2{font-size:1.25em;margin:32px 0 8px;border-bottom:1px solid #ddd;\
padding-bottom:4px}h3{font-size:1.05em;margin:18px 0 6px}\
.meta{color:#555;margin:0 0 12px}\
table{border-collapse:collapse;margin:6px 0 12px;font-size:.92em}\
th,td{padding:3px 10px;border-bottom:1px solid #e4e4e4;text-align:right;white-space:nowrap}\
th{background:#f4f4f4;font-weight:600}td.l,th.l{text-align:left}\
.num{font-variant-numeric:tabular-nums}\
.scroll{overflow-x:auto}\
figure{margin:16px 0}figcaption{color:#555;font-size:.9em}\
svg{max-width:100%;height:auto}\
details{margin:6px 0 12px}summary{cursor:pointer;color:#444}\
table.paper td{padding:4px 12px;vertical-align:top}.sigma{color:#666;font-size:.92em}\
.warn{background:#fff6e0;border-left:4px solid #e69f00;padding:6px 10px;margin:6px 0}\
table.facts td{white-space:normal}ul.selection{font-size:.92em;color:#444}\
footer{margin-top:40px;color:#777;font-size:.85em}";

fn write_document(out: &mut String, report: &Report<'_>, plots: &[Figure]) -> std::fmt::Result {
    let c = report.calibration;
    let unit = escape(&c.output_unit);
    let title = if report.title.trim().is_empty() {
        format!("Calibration of {}", if c.source.is_empty() { "an accelerometer" } else { &c.source })
    } else {
        report.title.to_string()
    };
    writeln!(out, "<!DOCTYPE html>")?;
    writeln!(out, "<html lang=\"en\">")?;
    writeln!(out, "<head>")?;
    writeln!(out, "<meta charset=\"utf-8\">")?;
    writeln!(out, "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">")?;
    writeln!(out, "<meta name=\"generator\" content=\"accelcal {}\">", env!("CARGO_PKG_VERSION"))?;
    writeln!(out, "<title>{}</title>", escape(&title))?;
    let font = base64::engine::general_purpose::STANDARD.encode(FONT_BYTES);
    writeln!(
        out,
        "<style>@font-face{{font-family:'DejaVu Sans';src:url(data:font/ttf;base64,{font}) format('truetype')}}"
    )?;
    writeln!(out, "{STYLE}</style>")?;
    writeln!(out, "</head>")?;
    writeln!(out, "<body>")?;
    writeln!(out, "<h1>{}</h1>", escape(&title))?;
    writeln!(
        out,
        "<p class=\"meta\">Method <b>{}</b>, {} model, plan <b>{}</b>, source <b>{}</b>.</p>",
        c.method,
        c.model_kind().name(),
        escape(&c.plan.name),
        escape(if c.source.is_empty() { "(not given)" } else { &c.source })
    )?;
    if !report.files.is_empty() {
        let files: Vec<String> = report.files.iter().map(|f| format!("<code>{}</code>", escape(f))).collect();
        writeln!(out, "<p class=\"meta\">Files: {}</p>", files.join(", "))?;
    }
    for warning in report.warnings {
        writeln!(out, "<p class=\"warn\">{}</p>", escape(warning))?;
    }

    writeln!(out, "<h2>Parameters</h2>")?;
    writeln!(
        out,
        "<p>Model <code>U = K·a + U0{}</code>, <code>a</code> in g (1 g = {} m/s²), <code>U</code> in {unit}. \
         <code>k_ij</code> is the effect of input axis i on output axis j (Zhang et al. 2022, eq. 5-6).</p>",
        if c.model.second_order.is_some() { " + K2∘a²" } else { "" },
        exact(c.gravity_m_s2)
    )?;
    if let Some(gauge) = c.gauge() {
        writeln!(out, "<p class=\"meta\">Gauge: {}</p>", escape(gauge))?;
    }
    let scope = match report.budget {
        Some(budget) => format!(
            "Each ± is a standard uncertainty (k = 1), {}; the expanded uncertainties (k = {}) and the budget per \
             source are in the calibration JSON and the certificate.",
            budget.scope.statement(),
            plain(budget.coverage_factor, 3)
        ),
        None => format!(
            "Each ± is a standard uncertainty (k = 1) from the fit ({}): {}.",
            c.fit.uncertainty_basis.name(),
            crate::uncertainty::TYPE_A_ONLY
        ),
    };
    writeln!(out, "<p class=\"scope\"><b>{}</b></p>", escape(&scope))?;
    write_paper_layout(out, c, &unit)?;
    writeln!(out, "<details><summary>Every parameter with its uncertainty</summary>")?;
    write_parameter_table(out, c)?;
    writeln!(out, "</details>")?;
    write_matrices(out, c, &unit)?;

    writeln!(out, "<h2>Fit</h2>")?;
    writeln!(out, "<table><tbody>")?;
    let chi2 = c.fit.chi2_dof.map_or_else(|| "not available".to_string(), |v| plain(v, 5));
    let rows = [
        ("Residual RMS", format!("{} {unit}", plain(c.fit.residual_rms, 5))),
        ("χ² per degree of freedom", chi2),
        ("Condition number", plain(c.fit.condition, 5)),
        ("Plateaus used", c.fit.plateaus.to_string()),
    ];
    for (name, value) in rows {
        writeln!(out, "<tr><th class=\"l\">{name}</th><td class=\"num\">{value}</td></tr>")?;
    }
    writeln!(out, "</tbody></table>")?;
    write_plan(out, c)?;

    if !report.plateaus.is_empty() {
        write_plateau_table(out, report, &unit)?;
    }
    if let Some(comparison) = report.comparison {
        write_comparison_table(out, comparison)?;
    }
    // The thermal figure goes in its section, after the plots (the list's order).
    let (thermal_figures, plots): (Vec<&Figure>, Vec<&Figure>) =
        plots.iter().partition(|f| f.kind == crate::export::figures::FigureKind::Thermal);
    if !plots.is_empty() {
        writeln!(out, "<h2>Plots</h2>")?;
        for figure in plots {
            out.push_str(&figure_html(figure));
        }
    }
    if let Some(thermal) = report.thermal {
        out.push_str(&crate::export::thermal_section::thermal_section(
            thermal,
            &c.output_unit,
            thermal_figures.first().copied(),
        ));
    }
    writeln!(out, "<h2>Calibration JSON</h2>")?;
    writeln!(
        out,
        "<p>The calibration is embedded below in the element <code>#{CALIBRATION_JSON_ID}</code>; \
         accelcal reads it back bit for bit.</p>"
    )?;
    writeln!(out, "<script type=\"application/json\" id=\"{CALIBRATION_JSON_ID}\">")?;
    // A thermal calibration's JSON carries its thermal model (version 3), so what is read back from the
    // report compensates as the report says.
    let json = match report.thermal {
        Some(thermal) => crate::formats::calibration_json::write_calibration_record(
            c,
            &crate::formats::calibration_json::CalibrationExtras {
                thermal: Some(thermal.clone()),
                ..Default::default()
            },
        ),
        None => write_calibration_json(c),
    };
    out.push_str(&json_for_script(&json));
    writeln!(out, "</script>")?;
    writeln!(out, "<footer>Made by accelcal {}.</footer>", env!("CARGO_PKG_VERSION"))?;
    writeln!(out, "</body>")?;
    writeln!(out, "</html>")?;
    Ok(())
}

/// The layout of the paper's Table 2: one row per output axis with its bias, scale factor and the two
/// cross-couplings onto it (Zhang et al. 2022, Table 2), plus the second-order term when fitted; the
/// cells are [`parameter_rows`] grouped by output axis.
fn write_paper_layout(out: &mut String, c: &Calibration, unit: &str) -> std::fmt::Result {
    let rows = parameter_rows(c);
    let quadratic = c.model.second_order.is_some();
    write!(
        out,
        "<div class=\"scroll\"><table class=\"num paper\"><thead><tr><th class=\"l\">Axis</th>\
         <th class=\"l\">Bias ({unit})</th><th class=\"l\">Scale factor ({unit}/g)</th>\
         <th class=\"l\" colspan=\"2\">Cross-coupling ({unit}/g)</th>"
    )?;
    if quadratic {
        write!(out, "<th class=\"l\">Second order ({unit}/g²)</th>")?;
    }
    writeln!(out, "</tr></thead><tbody>")?;
    for (output, axis) in AXIS_NAMES.iter().enumerate() {
        write!(out, "<tr><th class=\"l\">{axis}</th>")?;
        for row in rows.iter().filter(|r| r.output == output) {
            let value = html(&row.value_text);
            if row.sigma.is_some_and(|s| s.is_finite() && s > 0.0) {
                write!(
                    out,
                    "<td class=\"l\">{} = {value}<br><span class=\"sigma\">± {}</span></td>",
                    row.name,
                    html(&row.sigma_text)
                )?;
            } else {
                write!(out, "<td class=\"l\">{} = {value}</td>", row.name)?;
            }
        }
        writeln!(out, "</tr>")?;
    }
    writeln!(out, "</tbody></table></div>")
}

/// Every parameter in the paper's order with its uncertainty and unit: [`parameter_rows`].
fn write_parameter_table(out: &mut String, c: &Calibration) -> std::fmt::Result {
    writeln!(
        out,
        "<table class=\"num\"><thead><tr><th class=\"l\">Parameter</th><th>Value</th>\
                   <th>± 1σ</th><th class=\"l\">Unit</th></tr></thead><tbody>"
    )?;
    for row in parameter_rows(c) {
        writeln!(
            out,
            "<tr><td class=\"l\">{} <b>{}</b></td><td>{}</td><td>{}</td><td class=\"l\">{}</td></tr>",
            row.group.name(),
            row.name,
            html(&row.value_text),
            html(&row.sigma_text),
            escape(&row.unit)
        )?;
    }
    writeln!(out, "</tbody></table>")
}

fn write_matrices(out: &mut String, c: &Calibration, unit: &str) -> std::fmt::Result {
    writeln!(out, "<h3>K ({unit}/g; row = output axis, column = input axis)</h3>")?;
    write_matrix(out, &c.model.matrix)?;
    match c.model.inverse_matrix() {
        Ok(inverse) => {
            writeln!(out, "<h3>K⁻¹ (g/{unit})</h3>")?;
            write_matrix(out, &inverse)
        }
        Err(error) => writeln!(out, "<p class=\"warn\">K⁻¹: {}</p>", escape(&error.to_string())),
    }
}

fn write_matrix(out: &mut String, m: &crate::Mat3) -> std::fmt::Result {
    writeln!(
        out,
        "<table class=\"num\"><thead><tr><th></th><th>x</th><th>y</th><th>z</th></tr></thead><tbody>"
    )?;
    for (row, name) in m.iter().zip(AXIS_NAMES) {
        writeln!(
            out,
            "<tr><th>{name}</th><td>{}</td><td>{}</td><td>{}</td></tr>",
            plain(row[0], 6),
            plain(row[1], 6),
            plain(row[2], 6)
        )?;
    }
    writeln!(out, "</tbody></table>")
}

fn write_plan(out: &mut String, c: &Calibration) -> std::fmt::Result {
    let plan = &c.plan;
    writeln!(out, "<h3>Plan {}</h3>", escape(&plan.name))?;
    if !plan.description.trim().is_empty() {
        writeln!(out, "<p>{}</p>", escape(&plan.description))?;
    }
    match &plan.rig {
        Rig::Centrifuge(rig) => {
            let elements: Vec<String> = rig
                .element_positions_m
                .iter()
                .zip(AXIS_NAMES)
                .map(|(p, name)| format!("{name} ({}, {}, {})", input(p[0]), input(p[1]), input(p[2])))
                .collect();
            writeln!(
                out,
                "<p>Centrifuge, R0 = {} m, g = {} m/s², element positions (m): {}.</p>",
                input(rig.radius_m),
                exact(rig.gravity_m_s2),
                elements.join("; ")
            )
        }
        Rig::GravityField { gravity_m_s2 } => {
            writeln!(out, "<p>Gravity field (static positions), g = {} m/s².</p>", exact(*gravity_m_s2))
        }
    }
}

fn write_plateau_table(out: &mut String, report: &Report<'_>, unit: &str) -> std::fmt::Result {
    let c = report.calibration;
    let computed;
    let residuals = match report.residuals {
        Some(r) => r,
        None => {
            computed = crate::solve::model_residuals(&c.plan, &c.model, report.plateaus);
            &computed
        }
    };
    let max_abs = residuals
        .iter()
        .flat_map(|r| r.residual)
        .filter(|v| v.is_finite())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let (factor, residual_unit) = scaled_unit(max_abs, unit);
    let normalized = residuals.iter().any(|r| r.normalized.is_some());
    writeln!(out, "<h2>Plateaus and residuals</h2>")?;
    writeln!(
        out,
        "<div class=\"scroll\"><table class=\"num\"><thead><tr><th>#</th><th class=\"l\">Position</th>\
                   <th>Set point (g)</th><th>Mean x ({unit})</th><th>Mean y ({unit})</th><th>Mean z ({unit})</th>\
                   <th>Samples</th><th>Residual x ({residual_unit})</th><th>Residual y ({residual_unit})</th>\
                   <th>Residual z ({residual_unit})</th>{}</tr></thead><tbody>",
        if normalized { "<th>Normalized (σ)</th>" } else { "" }
    )?;
    for (index, plateau) in report.plateaus.iter().enumerate() {
        let label = c.plan.positions.get(plateau.position).map_or("?", |p| p.label.as_str());
        let residual = residuals.iter().find(|r| r.plateau == index);
        let cells: Vec<String> = match residual {
            Some(r) => r.residual.iter().map(|v| plain(v * factor, 4)).collect(),
            None => vec!["left out".to_string(), String::new(), String::new()],
        };
        write!(
            out,
            "<tr><td>{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>\
             <td>{}</td><td>{}</td><td>{}</td>",
            index + 1,
            escape(label),
            input(plateau.set_g),
            plain(plateau.mean[0], 7),
            plain(plateau.mean[1], 7),
            plain(plateau.mean[2], 7),
            plateau.count.map_or_else(String::new, |n| n.to_string()),
            cells[0],
            cells[1],
            cells[2]
        )?;
        if normalized {
            let text = residual.and_then(|r| r.normalized).map_or_else(String::new, |n| {
                format!("{}, {}, {}", plain(n[0], 3), plain(n[1], 3), plain(n[2], 3))
            });
            write!(out, "<td>{text}</td>")?;
        }
        writeln!(out, "</tr>")?;
    }
    writeln!(out, "</tbody></table></div>")
}

fn write_comparison_table(out: &mut String, comparison: &ErrorComparison) -> std::fmt::Result {
    writeln!(out, "<h2>Evaluation</h2>")?;
    writeln!(
        out,
        "<p>Absolute error |compensated − reference| (g) per reference input, as in Table 4 of \
                   Zhang et al. (2022).</p>"
    )?;
    write!(
        out,
        "<div class=\"scroll\"><table class=\"num\"><thead><tr><th class=\"l\">Axis</th><th>Input (g)</th>"
    )?;
    for name in &comparison.calibrations {
        write!(out, "<th>{}</th>", escape(name))?;
    }
    writeln!(out, "</tr></thead><tbody>")?;
    for row in &comparison.rows {
        write!(
            out,
            "<tr><td class=\"l\">{}</td><td>{}</td>",
            AXIS_NAMES.get(row.axis).unwrap_or(&"?"),
            input(row.input_g)
        )?;
        for error in &row.abs_error_g {
            write!(out, "<td>{}</td>", plain(*error, 3))?;
        }
        writeln!(out, "</tr>")?;
    }
    writeln!(out, "</tbody></table></div>")
}

/// The JSON text of the calibration block of a report made by [`html_report`].
pub fn extract_calibration_json(html: &str) -> Option<&str> {
    let open = format!("<script type=\"application/json\" id=\"{CALIBRATION_JSON_ID}\">");
    let start = html.find(&open)? + open.len();
    let length = html.get(start..)?.find("</script>")?;
    html.get(start..start + length)
}

/// [`format::significant`] in HTML.
fn plain(value: f64, digits: usize) -> String {
    html(&format::significant(value, digits))
}

/// [`format::exact`] in HTML (values stored exactly: g).
fn exact(value: f64) -> String {
    html(&format::exact(value))
}

/// [`format::input`] in HTML (set points, radii, inputs in g).
fn input(value: f64) -> String {
    html(&format::input(value))
}

/// Same prefix choice as the plots, so the table and the plot agree on the residual unit.
fn scaled_unit(max_abs: f64, unit: &str) -> (f64, String) {
    if !(max_abs.is_finite() && max_abs > 0.0) {
        return (1.0, unit.to_string());
    }
    let exponent = (max_abs.log10() / 3.0).floor() as i32 * 3;
    match (unit, exponent) {
        ("V", -3) => (1e3, "mV".to_string()),
        ("V", -6) => (1e6, "µV".to_string()),
        ("V", -9) => (1e9, "nV".to_string()),
        _ => (1.0, unit.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::test_support;
    use crate::formats::calibration_json::read_calibration_json;
    use crate::plan::centrifuge12;

    const PAYLOAD: &str = "<script>alert('x')</script><!--";

    fn check_escaped(html: &str) {
        assert!(!html.contains("<script>alert"), "a raw payload reached the page");
        assert!(!html.contains("<!--"), "a comment opener reached the page");
        assert_eq!(html.matches("<script").count(), 1, "only the JSON block is a script element");
        assert!(html.contains("&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt;&lt;!--"));
    }

    #[test]
    fn user_text_is_escaped_and_the_json_reads_back() {
        let mut calibration = test_support::calibration();
        calibration.source = PAYLOAD.to_string();
        calibration.plan.name = format!("plan {PAYLOAD}");
        calibration.plan.positions[0].label = format!("p{PAYLOAD}");
        let plateaus = test_support::plateaus(&calibration.plan);
        let files = vec![format!("{PAYLOAD}.csv")];
        let warnings = vec![format!("left out {PAYLOAD}")];
        let mut comparison = test_support::comparison();
        comparison.calibrations[0] = PAYLOAD.to_string();
        let report = Report {
            title: PAYLOAD,
            plateaus: &plateaus,
            files: &files,
            warnings: &warnings,
            comparison: Some(&comparison),
            ..Report::new(&calibration)
        };
        let html = html_report(&report).unwrap();
        check_escaped(&html);
        let json = extract_calibration_json(&html).unwrap();
        assert!(json.contains("\\u003cscript\\u003e"));
        let back = read_calibration_json(json).unwrap();
        assert_eq!(back, calibration);
        assert_eq!(write_calibration_json(&back), write_calibration_json(&calibration));
        assert_eq!(html_report(&report).unwrap(), html, "not deterministic");
    }

    #[test]
    fn parameters_show_six_significant_digits_and_uncertainties() {
        let calibration = test_support::calibration();
        let html = html_report(&Report::new(&calibration)).unwrap();
        // U0x = 2.44773 ± 1.1e-5 V: shown to the uncertainty's second digit.
        assert!(
            html.contains("<b>U0x</b></td><td>2.447730</td><td>0.000011</td><td class=\"l\">V</td>"),
            "{html}"
        );
        // k_yx = K[0][1] = −0.00032 V/g ± 3.0e-6.
        assert!(html.contains("<b>k_yx</b></td><td>−0.000320000</td><td>0.0000030</td>"));
        assert!(html.contains("<b>k2_y</b>") && html.contains("V/g²"));
        assert!(html.contains("χ² per degree of freedom</th><td class=\"num\">1.0400</td>"));
        assert!(!html.contains("NaN") && !html.contains("inf"));
    }

    #[test]
    fn the_page_needs_nothing_from_outside() {
        let calibration = test_support::calibration();
        let plateaus = test_support::plateaus(&calibration.plan);
        let trace = test_support::envelope_trace();
        let series = test_support::time_series();
        let comparison = test_support::comparison();
        let report = Report {
            plateaus: &plateaus,
            comparison: Some(&comparison),
            envelope: Some(&trace),
            time_series: Some(&series),
            ..Report::new(&calibration)
        };
        let html = html_report(&report).unwrap();
        if let Ok(dir) = std::env::var("ACCELCAL_PLOT_DIR") {
            std::fs::write(format!("{dir}/report.html"), &html).unwrap();
        }
        assert_eq!(html.matches("<svg").count(), 5);
        for outside in ["src=\"http", "href=", "<link", "<img", "<iframe", "@import", "url(http"] {
            assert!(!html.contains(outside), "the page refers to something outside: {outside}");
        }
        // The only URL is the SVG namespace, which browsers do not fetch.
        let urls = html.matches("http").count();
        assert_eq!(urls, html.matches("xmlns=\"http://www.w3.org/2000/svg\"").count());
        assert!(html.contains("url(data:font/ttf;base64,"));
        assert!(html.contains("<td class=\"l\">1</td>") && html.contains("Residual x (µV)"));
        let _ = centrifuge12();
    }

    #[test]
    fn a_plot_that_cannot_be_drawn_becomes_a_note() {
        let calibration = test_support::calibration();
        let stray = [crate::Plateau::new(99, 0.0, [1.0; 3])];
        let mut trace = test_support::envelope_trace();
        trace.max[0].clear();
        let report = Report { plateaus: &stray, envelope: Some(&trace), ..Report::new(&calibration) };
        let html = html_report(&report).unwrap();
        let fit = &html[html.find("data-figure=\"fit\"").unwrap()..];
        assert!(fit.contains("could not be drawn: invalid plateau 1"), "{html}");
        let detection = &html[html.find("data-figure=\"detection\"").unwrap()..];
        assert!(detection.contains("could not be drawn: invalid envelope channel x"));
        assert!(read_calibration_json(extract_calibration_json(&html).unwrap()).is_ok());
    }

    #[test]
    fn parameters_follow_the_papers_table_2_layout() {
        let calibration = test_support::calibration();
        let html = html_report(&Report::new(&calibration)).unwrap();
        // Row x: U0x, k_xx, then k_yx and k_zx (the effects of inputs y and z on output x).
        let sigma = |s: &str| format!("<br><span class=\"sigma\">± {s}</span></td>");
        let row = format!(
            "<tr><th class=\"l\">x</th><td class=\"l\">U0x = 2.447730{}<td class=\"l\">k_xx = 0.0220200{}\
             <td class=\"l\">k_yx = −0.000320000{}<td class=\"l\">k_zx = −0.000130000{}",
            sigma("0.000011"),
            sigma("0.0000021"),
            sigma("0.0000030"),
            sigma("0.0000031")
        );
        let start = html.find("<tr><th class=\"l\">x</th>").unwrap_or(0);
        assert!(html.contains(&row), "{}", &html[start..(start + 700).min(html.len())]);
        assert!(html.contains(&format!(
            "<td class=\"l\">k2_z = 5.70000×10<sup>−7</sup>{}",
            sigma("4.2×10<sup>−8</sup>")
        )));
    }

    #[test]
    fn numbers_are_formatted_for_reading() {
        assert_eq!(plain(0.02202, 6), "0.0220200");
        assert_eq!(plain(-2.5e-7, 3), "−2.50×10<sup>−7</sup>");
        assert_eq!(plain(412.5, 5), "412.50");
        assert_eq!(plain(f64::NAN, 5), "—");
        assert_eq!(input(10.120000000000001), "10.12");
        assert_eq!(input(-29.64), "−29.64");
    }
}
