//! The static site of a record store (`accelcal history site DIR`): an index of sensors that sorts
//! client-side, and a page per sensor with each parameter's history plotted
//! ([`crate::export::svg::drift::drift_plot`]), its drift figures, the interval and links to each
//! calibration's report and certificate (written beside it by the HTML report and certificate
//! exporters).
//!
//! Every page works from `file://` with no request outside it: one inline style and (the index) one
//! inline script, allowed by their SHA-256 in a strict Content-Security-Policy (`default-src 'none'`).
//! Every string from a record (serial, sensor, notes) is escaped with [`escape`]; the sort script only
//! reorders rows and reads `data-sort` attributes.

use crate::export::escape::escape;
use crate::export::format::significant;
use crate::export::svg::drift::drift_plots;
use crate::formats::history_json::SensorSummaryDocument;
use crate::history::SensorHistory;
use base64::Engine;
use sha2::{Digest, Sha256};
use std::fmt::Write;

const STYLE: &str = "body{font-family:system-ui,sans-serif;margin:1.5rem;max-width:72rem;color:#222}\
table{border-collapse:collapse;width:100%;margin:0.5rem 0 1rem}th,td{border-bottom:1px solid #ddd;padding:0.3rem 0.5rem;text-align:left;vertical-align:top}\
th button{font:inherit;font-weight:bold;background:none;border:none;cursor:pointer;padding:0}\
.num{text-align:right;font-variant-numeric:tabular-nums}.status{font-weight:bold}\
.s-overdue,.s-out{color:#b00020}.s-due{color:#a55a00}.s-drifting{color:#7a4b00}.s-in{color:#1b6e20}\
figure{margin:0 0 1rem;max-width:100%;overflow-x:auto}svg{max-width:100%;height:auto}\
.note{color:#555}.scroll{overflow-x:auto;max-width:100%}@media (max-width:420px){body{margin:0.6rem}th,td{padding:0.2rem}}";

/// Sorts the index table by a column: numbers and dates by `data-sort`, text otherwise.
const SORT_SCRIPT: &str = "\"use strict\";document.querySelectorAll(\"th button[data-column]\").forEach(function(b){\
b.addEventListener(\"click\",function(){var table=b.closest(\"table\");var body=table.tBodies[0];\
var column=Number(b.getAttribute(\"data-column\"));var up=b.getAttribute(\"aria-sort\")!==\"ascending\";\
table.querySelectorAll(\"th button\").forEach(function(o){o.removeAttribute(\"aria-sort\");});\
b.setAttribute(\"aria-sort\",up?\"ascending\":\"descending\");\
var rows=Array.prototype.slice.call(body.rows);rows.sort(function(x,y){\
var a=x.cells[column].getAttribute(\"data-sort\")||x.cells[column].textContent;\
var c=y.cells[column].getAttribute(\"data-sort\")||y.cells[column].textContent;\
var n=Number(a),m=Number(c);var r=(!isNaN(n)&&!isNaN(m))?n-m:a.localeCompare(c);return up?r:-r;});\
rows.forEach(function(r){body.appendChild(r);});});});";

fn csp_hash(text: &str) -> String {
    format!("'sha256-{}'", base64::engine::general_purpose::STANDARD.encode(Sha256::digest(text.as_bytes())))
}

/// The page head with its policy: only the inline style and, when given, the inline script.
fn head(title: &str, script: bool) -> String {
    let script_src = if script { csp_hash(SORT_SCRIPT) } else { "'none'".to_string() };
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\
         <meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; script-src {script_src}; \
         style-src {}; img-src data:; font-src data:; base-uri 'none'; form-action 'none'; object-src 'none'\">\
         <title>{}</title><style>{STYLE}</style></head><body>\n",
        csp_hash(STYLE),
        escape(title)
    )
}

/// The file name of a sensor's page: from the SHA-256 of its serial, so no serial reaches a path.
pub fn sensor_page_name(serial: &str) -> String {
    let digest = Sha256::digest(serial.as_bytes());
    let hex: String = digest.iter().take(8).map(|b| format!("{b:02x}")).collect();
    format!("sensor-{hex}.html")
}

/// The names of a record's report and certificate pages.
pub fn record_page_names(id: i64) -> (String, String) {
    (format!("record-{id}-report.html"), format!("record-{id}-certificate.html"))
}

fn status_class(status: &str) -> &'static str {
    match status {
        "overdue" => "s-overdue",
        "out of tolerance" => "s-out",
        "due" => "s-due",
        "drifting" => "s-drifting",
        _ => "s-in",
    }
}

/// The index of sensors; `generated` says when (a date given by the caller).
pub fn index_page(sensors: &[SensorSummaryDocument], generated: &str) -> String {
    let mut out = head("accelcal: calibration records", true);
    let _ = write!(
        out,
        "<h1>Calibration records</h1><p class=\"note\">{} sensors; status on {}. Click a heading to sort.</p>\
         <div class=\"scroll\"><table><thead><tr>",
        sensors.len(),
        escape(generated)
    );
    for (column, name) in
        ["serial", "sensor", "calibrations", "last calibration", "status", "next due", "interval method"]
            .iter()
            .enumerate()
    {
        let _ = write!(out, "<th><button type=\"button\" data-column=\"{column}\">{name}</button></th>");
    }
    out.push_str("</tr></thead><tbody>\n");
    for s in sensors {
        let _ = writeln!(
            out,
            "<tr><td><a href=\"{}\">{}</a></td><td>{}</td><td class=\"num\" data-sort=\"{}\">{}</td><td>{}</td>\
             <td class=\"status {}\">{}</td><td>{}</td><td>{}</td></tr>",
            sensor_page_name(&s.serial),
            escape(&s.serial),
            escape(s.sensor.as_deref().unwrap_or("")),
            s.calibrations,
            s.calibrations,
            escape(&s.last_calibration),
            status_class(&s.status),
            escape(&s.status),
            escape(&s.next_due),
            escape(&s.method)
        );
    }
    let _ = writeln!(out, "</tbody></table></div><script>{SORT_SCRIPT}</script></body></html>");
    out
}

fn number(value: Option<f64>) -> String {
    value.map(|v| significant(v, 4)).unwrap_or_else(|| "–".to_string())
}

/// A sensor's page.
pub fn sensor_page(history: &SensorHistory) -> String {
    let document = crate::formats::history_json::SensorDocument::from_history(history);
    let mut out = head(&format!("Sensor {}", history.serial), false);
    let _ = write!(
        out,
        "<p><a href=\"index.html\">All sensors</a></p><h1>Sensor {}</h1><table>\
         <tr><th>sensor model</th><td>{}</td></tr><tr><th>status</th><td class=\"status {}\">{}</td></tr>\
         <tr><th>last calibration</th><td>{}</td></tr><tr><th>next due</th><td>{}</td></tr>\
         <tr><th>tolerance</th><td>{}</td></tr><tr><th>interval</th><td>{:.0} days: {}</td></tr></table>",
        escape(&history.serial),
        escape(history.sensor_model.as_deref().unwrap_or("not stated")),
        status_class(&document.status),
        escape(&document.status),
        escape(&document.last_calibration),
        escape(&document.next_due),
        escape(history.tolerance_source.as_deref().unwrap_or("none given (--spec)")),
        history.interval.interval_days,
        escape(&history.interval.explanation)
    );
    out.push_str("<h2>Calibrations</h2><div class=\"scroll\"><table><thead><tr><th>record</th><th>date</th><th>method</th><th>model</th><th>as found</th><th>interval after (days)</th><th>report</th><th>certificate</th><th>SHA-256</th></tr></thead><tbody>");
    for (record, step) in history.records.iter().zip(&history.interval.steps) {
        let (report, certificate) = record_page_names(record.id);
        let found = match step.in_tolerance {
            Some(true) => "in tolerance",
            Some(false) => "out of tolerance",
            None => "–",
        };
        let _ = write!(
            out,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{found}</td><td class=\"num\">{:.0}</td>\
             <td><a href=\"{report}\">report</a></td><td><a href=\"{certificate}\">certificate</a></td><td><code>{}</code></td></tr>",
            record.id,
            record.date,
            record.calibration.method.name(),
            record.calibration.model_kind().name(),
            step.interval_days,
            escape(&record.sha256)
        );
    }
    out.push_str("</tbody></table></div><h2>Drift</h2><p class=\"note\">Weighted linear trend of each parameter against time; \
        the weights are the uncertainty components that vary between calibrations (noise, alignment). \
        Rates per year of 365.2425 days.</p><div class=\"scroll\"><table><thead><tr><th>parameter</th><th>unit</th><th>rate / year</th>\
        <th>u(rate) / year</th><th>χ²/dof</th><th>p</th><th>leaves tolerance</th></tr></thead><tbody>");
    for d in &document.drift {
        let leaves = match (&d.leaves_tolerance, d.u_leaves_tolerance_days) {
            (Some(date), Some(u)) => format!("{} (u = {:.0} days)", escape(date), u),
            _ => "–".to_string(),
        };
        let _ = write!(
            out,
            "<tr><td>{}</td><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td>{leaves}</td></tr>",
            escape(&d.parameter),
            escape(&d.unit),
            number(d.rate_per_year),
            number(d.u_rate_per_year),
            number(d.chi2_dof),
            number(d.p_value)
        );
    }
    out.push_str("</tbody></table></div><h2>History of each parameter</h2>");
    for plot in drift_plots(history) {
        match plot {
            Ok(svg) => {
                let _ = write!(out, "<figure>{svg}</figure>");
            }
            Err(error) => {
                let _ = write!(out, "<p class=\"note\">{}</p>", escape(&error.to_string()));
            }
        }
    }
    if !history.notes.is_empty() {
        out.push_str("<h2>Notes</h2><ul>");
        for note in &history.notes {
            let _ = write!(out, "<li>{}</li>", escape(note));
        }
        out.push_str("</ul>");
    }
    out.push_str("</body></html>\n");
    out
}
