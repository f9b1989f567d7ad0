//! The calibration certificate (issue 9): one self-contained HTML file with an A4 print stylesheet
//! (1 to 4 pages when printed from Chromium). It holds the sensor's identity and conditions (the
//! calibration's `meta`), the method, the plan and a traceability statement, the results with
//! expanded uncertainties and the coverage factor, the budget per source, the compensated-reading
//! uncertainty plot, the Table 4 style check on the calibration's own plateaus, and the SHA-256 of the
//! calibration JSON and of the source file.

use super::parameters::paper_order;
use crate::error::Result;
use crate::evaluate::self_check;
use crate::export::escape::escape;
use crate::export::figures::{FigureKind, FigureSources, figure_html, figures};
use crate::export::format::{self, html};
use crate::export::html_report::Report;
use crate::formats::calibration_json::{CalibrationExtras, write_calibration_record};
use crate::solve::Calibration;
use crate::uncertainty::{Source, TYPE_A_ONLY, parameter_vector};
use crate::{AXIS_NAMES, Plan};
use std::fmt::Write;

/// The metadata keys the certificate shows first, in this order; others follow.
pub const META_KEYS: [&str; 9] =
    ["sensor", "serial", "customer", "operator", "date", "temperature_c", "rig", "traceability", "notes"];

pub use crate::hash::{Sha256Stream, sha256_hex};

/// A `key=value` argument of `--meta`, checked: the key is a lowercase identifier.
pub fn parse_meta(text: &str) -> std::result::Result<(String, String), String> {
    let Some((key, value)) = text.split_once('=') else {
        return Err(format!("expected KEY=VALUE, got \"{text}\""));
    };
    let key = key.trim();
    if key.is_empty() || !key.bytes().all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_') {
        return Err(format!("the key \"{key}\" must be lowercase letters, digits and _"));
    }
    Ok((key.to_string(), value.trim().to_string()))
}

const STYLE: &str = "\
@page { size: A4; margin: 14mm 13mm; }
body { font-family: 'DejaVu Sans', Arial, sans-serif; font-size: 9.5pt; color: #111; max-width: 185mm; margin: auto; }
h1 { font-size: 15pt; margin: 0 0 2mm; } h2 { font-size: 11pt; margin: 5mm 0 1.5mm; border-bottom: 1px solid #999; }
table { border-collapse: collapse; width: 100%; margin: 1mm 0; page-break-inside: auto; }
tr { page-break-inside: avoid; }
th, td { border: 1px solid #bbb; padding: 0.6mm 1.4mm; text-align: right; font-variant-numeric: tabular-nums; }
th { background: #f0f0f0; } td.l, th.l { text-align: left; }
.scope { font-weight: bold; color: #8a3b00; } .small { font-size: 8pt; color: #444; }
.hash { font-family: 'DejaVu Sans Mono', monospace; font-size: 7.5pt; word-break: break-all; }
svg { max-width: 100%; height: auto; } figure { margin: 0; } figcaption { font-size: 8pt; color: #444; }
.keep { page-break-inside: avoid; }
.warn { background: #fff6e0; border-left: 3px solid #e69f00; padding: 1mm 2mm; }
ul.selection { font-size: 8pt; color: #444; margin: 1mm 0; }
section.thermal h3 { font-size: 10pt; margin: 3mm 0 1mm; } section.thermal figure { page-break-inside: avoid; }
.scroll { overflow-x: auto; }
";

/// An uncertainty or an error: three significant digits ([`format::significant`], in HTML).
fn short(value: f64) -> String {
    html(&format::significant(value, 3))
}

/// The certificate. `extras` holds the budget, meta, plateaus and source hash; the calibration
/// JSON whose SHA-256 it prints is [`write_calibration_record`] of the same calibration and extras.
pub fn certificate(calibration: &Calibration, extras: &CalibrationExtras) -> Result<String> {
    let json = write_calibration_record(calibration, extras);
    let json_hash = sha256_hex(json.as_bytes());
    let plan: &Plan = &calibration.plan;
    let unit = escape(&calibration.output_unit);
    let mut out = String::new();
    let title = match extras.meta.get("serial") {
        Some(serial) => format!("Calibration certificate: serial {}", escape(serial)),
        None => "Calibration certificate".to_string(),
    };
    let _ = write!(
        out,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{title}</title><style>{STYLE}</style></head><body>\n<h1>{title}</h1>\n"
    );

    // Identity and conditions.
    out.push_str("<h2>Item and conditions</h2><table>");
    let mut keys: Vec<&str> = META_KEYS.iter().copied().filter(|k| extras.meta.contains_key(*k)).collect();
    for key in extras.meta.keys() {
        if !META_KEYS.contains(&key.as_str()) {
            keys.push(key);
        }
    }
    if keys.is_empty() {
        out.push_str(
            "<tr><td class=\"l\">No identity or conditions were given (--meta KEY=VALUE).</td></tr>",
        );
    }
    for key in keys {
        let _ = write!(
            out,
            "<tr><th class=\"l\" style=\"width:30%\">{}</th><td class=\"l\">{}</td></tr>",
            escape(&key.replace('_', " ")),
            escape(&extras.meta[key])
        );
    }
    out.push_str("</table>");

    // Method, plan, traceability.
    let inputs = |values: &[f64]| values.iter().map(|v| format::input(*v)).collect::<Vec<_>>().join(", ");
    let rig = match &plan.rig {
        crate::plan::Rig::Centrifuge(c) => {
            let offsets: Vec<String> =
                c.element_positions_m.iter().map(|p| format!("({})", inputs(p))).collect();
            format!(
                "centrifuge, R0 = {} m, g = {} m/s², element offsets {} m",
                format::input(c.radius_m),
                format::exact(c.gravity_m_s2),
                offsets.join(", ")
            )
        }
        crate::plan::Rig::GravityField { gravity_m_s2 } => {
            format!("gravity field, g = {} m/s²", format::exact(*gravity_m_s2))
        }
    };
    let steps: Vec<String> = plan
        .positions
        .iter()
        .map(|p| {
            let toward = p.toward_centre.map(|t| format!("{t} in, ")).unwrap_or_default();
            format!("{}: {toward}{} up", p.label, p.up)
        })
        .collect();
    let _ = write!(
        out,
        "<h2>Method and plan</h2><p>Method <b>{}</b>, {} model U = K·a + U0{} (a in g of {} m/s², U in {unit}); \
         {} plateaus used; residual RMS {} {unit}{}.</p><p>Plan <b>{}</b>: {}; {} positions ({}); set points {} g.</p>",
        calibration.method,
        calibration.model_kind().name(),
        if calibration.model.second_order.is_some() { " + K2∘a²" } else { "" },
        html(&format::exact(calibration.gravity_m_s2)),
        calibration.fit.plateaus,
        short(calibration.fit.residual_rms),
        calibration.fit.chi2_dof.map(|c| format!(", χ²/dof {c:.2}")).unwrap_or_default(),
        escape(&plan.name),
        escape(&rig),
        plan.positions.len(),
        escape(&steps.join("; ")),
        plan.positions.first().map(|p| inputs(&p.steps_g)).unwrap_or_default()
    );
    let tolerances = plan
        .rig_uncertainty
        .as_ref()
        .map(|u| u.stated().iter().map(|(k, v)| format!("{k} = {v}")).collect::<Vec<_>>().join(", "))
        .filter(|t| !t.is_empty())
        .unwrap_or_else(|| "none stated".to_string());
    let _ = write!(out, "<p>Rig standard uncertainties (k = 1): {}.</p>", escape(&tolerances));
    let traceability = extras.meta.get("traceability").map(String::as_str).unwrap_or(
        "not stated: give --meta traceability=\"...\" (the references of the rig's radius, rate and local g)",
    );
    let _ = write!(out, "<p><b>Traceability:</b> {}</p>", escape(traceability));

    // Results.
    let kind = calibration.model_kind();
    let values = parameter_vector(&calibration.model, kind);
    let names = crate::solve::lsq::parameter_names(kind);
    let (standard, k, scope) = match &extras.budget {
        Some(b) => (Some(b.standard()), b.coverage_factor, b.scope.statement()),
        None => (
            calibration.uncertainty.as_ref().map(|u| {
                let mut v = Vec::new();
                for c in 0..3 {
                    v.push(u.bias[c]);
                    v.extend_from_slice(&u.matrix[c]);
                    if let Some(k2) = u.second_order {
                        v.push(k2[c]);
                    }
                }
                v
            }),
            crate::uncertainty::COVERAGE_FACTOR,
            TYPE_A_ONLY.to_string(),
        ),
    };
    let _ = write!(
        out,
        "<h2>Results</h2><p class=\"scope\">{}</p><p>Expanded uncertainties U = k·u with coverage factor <b>k = {k}</b> \
         (about 95% for a normal distribution). k_ij is the effect of input axis i on output axis j.</p>\
         {}<table><tr><th class=\"l\">parameter</th><th>value</th><th>unit</th><th>u (k = 1)</th><th>U (k = {k})</th></tr>",
        escape(&scope),
        if extras.thermal.is_some() {
            "<p><b>This calibration has a thermal model.</b> The table below is one model over all temperatures; \
             the parameters as functions of temperature, with their own uncertainties, are in the section \
             “Temperature: the thermal model”.</p>"
        } else {
            ""
        }
    );
    // Rows in the paper's order (the vectors are in the solver's).
    for p in paper_order(&names) {
        let name = &names[p];
        let param_unit = if name.starts_with("U0") {
            unit.clone()
        } else if name.starts_with("k2") {
            format!("{unit}/g²")
        } else {
            format!("{unit}/g")
        };
        let sigma = standard.as_ref().and_then(|s| s.get(p)).copied();
        let (u, expanded) = match sigma {
            Some(u) => (short(u), short(k * u)),
            None => ("unknown".to_string(), "unknown".to_string()),
        };
        let (value, _) = format::value_and_sigma(values.get(p).copied().unwrap_or(0.0), sigma);
        let _ = write!(
            out,
            "<tr><td class=\"l\">{name}</td><td>{}</td><td>{param_unit}</td><td>{u}</td><td>{expanded}</td></tr>",
            html(&value)
        );
    }
    out.push_str("</table>");

    // Budget.
    if let Some(b) = &extras.budget {
        let sources: Vec<Source> = Source::ALL.into_iter().filter(|s| b.contribution(*s).is_some()).collect();
        out.push_str("<h2>Uncertainty budget</h2><p>Standard uncertainty (k = 1) from each source, in the parameter's unit; \
                      combined = root sum of squares with the correlations of the full covariance.</p><table><tr><th class=\"l\">parameter</th>");
        for s in &sources {
            let _ = write!(out, "<th>{}</th>", s.title());
        }
        out.push_str("<th>combined</th></tr>");
        let combined = b.standard();
        for p in paper_order(&b.parameter_names) {
            let _ = write!(out, "<tr><td class=\"l\">{}</td>", escape(&b.parameter_names[p]));
            for s in &sources {
                let value = b.contribution(*s).and_then(|c| c.standard.get(p)).copied().unwrap_or(0.0);
                let _ = write!(out, "<td>{}</td>", short(value));
            }
            let _ = write!(out, "<td><b>{}</b></td></tr>", short(combined.get(p).copied().unwrap_or(0.0)));
        }
        out.push_str("</table>");
        for note in &b.notes {
            let _ = write!(out, "<p class=\"small\">{}</p>", escape(note));
        }
        // The compensated-reading plot, from the one figure list.
        let report = Report { plateaus: &extras.plateaus, budget: Some(b), ..Report::new(calibration) };
        let sources = FigureSources { report: Some(&report), noise: None };
        for figure in figures(&sources, Some(&[FigureKind::ReadingUncertainty])) {
            let _ = write!(
                out,
                "<div class=\"keep\"><h2>Uncertainty of a compensated reading</h2>{}</div>",
                figure_html(&figure)
            );
        }
    }

    // The thermal model: its own section; the main table above stays the single model.
    if let Some(thermal) = &extras.thermal {
        let report = Report { thermal: Some(thermal), ..Report::new(calibration) };
        let sources = FigureSources { report: Some(&report), noise: None };
        let drawn = figures(&sources, Some(&[FigureKind::Thermal]));
        out.push_str(&crate::export::thermal_section::thermal_section(
            thermal,
            &calibration.output_unit,
            drawn.first(),
        ));
    }

    // Table 4 style check.
    if !extras.plateaus.is_empty() {
        let evaluation = self_check(plan, &extras.plateaus, calibration, extras.thermal.as_ref());
        let model =
            if extras.thermal.is_some() { " (the thermal model at each plateau's temperature)" } else { "" };
        match evaluation {
            Ok(evaluation) => {
                let summary = &evaluation.summaries[0];
                let _ = write!(
                    out,
                    "<h2>Check on the calibration's own plateaus (Table 4 style)</h2><p>Compensated input{model} \
                     against the plan's specific force at the active element: largest error {} g, RMS {} g over {} \
                     plateaus (per axis, largest: x {} g, y {} g, z {} g).</p>",
                    short(summary.headline().0),
                    short(summary.headline().1),
                    evaluation.rows.len(),
                    short(summary.max_active_by_axis[0]),
                    short(summary.max_active_by_axis[1]),
                    short(summary.max_active_by_axis[2])
                );
                out.push_str("<table><tr><th class=\"l\">position</th><th>set (g)</th><th>axis</th><th>input (g)</th><th>compensated (g)</th><th>error (g)</th></tr>");
                for row in &evaluation.rows {
                    let axis = row.main_axis();
                    let label = plan.positions.get(row.position).map(|p| p.label.as_str()).unwrap_or("?");
                    let _ = write!(
                        out,
                        "<tr><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{:.5}</td><td>{:.5}</td><td>{}</td></tr>",
                        escape(label),
                        html(&format::input(row.set_g)),
                        AXIS_NAMES[axis],
                        row.input[axis],
                        row.compensated[0][axis],
                        short(row.error[0][axis])
                    );
                }
                out.push_str("</table>");
            }
            Err(error) => {
                let _ = write!(out, "<p>The check could not be made: {}</p>", escape(&error.to_string()));
            }
        }
    }

    // Hashes.
    let _ = write!(
        out,
        "<h2>What this certifies</h2><table><tr><th class=\"l\">calibration JSON (version {}), SHA-256</th><td class=\"l hash\">{json_hash}</td></tr>\
         <tr><th class=\"l\">source {}, SHA-256</th><td class=\"l hash\">{}</td></tr></table>\
         <p class=\"small\">The calibration JSON is embedded below; hash it (sha256sum) after saving it byte for byte.</p>\
         <script type=\"application/json\" id=\"calibration\">{}</script>\n</body></html>\n",
        if extras.thermal.is_some() {
            crate::formats::calibration_json::THERMAL_VERSION
        } else {
            crate::formats::calibration_json::FORMAT_VERSION
        },
        escape(&calibration.source),
        extras.source_sha256.as_deref().unwrap_or("not recorded"),
        crate::export::escape::json_for_script(&json)
    );
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sha256_of_a_known_text() {
        // FIPS 180-2, appendix B.1.
        assert_eq!(sha256_hex(b"abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
        let mut stream = Sha256Stream::new();
        stream.update(b"a");
        stream.update(b"bc");
        assert_eq!(stream.finish(), sha256_hex(b"abc"));
    }

    #[test]
    fn meta_arguments() {
        assert_eq!(parse_meta("serial= A 12 ").unwrap(), ("serial".to_string(), "A 12".to_string()));
        assert!(parse_meta("serial").is_err());
        assert!(parse_meta("Serial=1").unwrap_err().contains("lowercase"));
    }

    #[test]
    fn a_certificate_names_the_serial_and_the_budget() {
        let mut plan = crate::plan::centrifuge12();
        plan.rig_uncertainty =
            Some(crate::plan::RigUncertainty { alignment_deg: Some(0.05), ..Default::default() });
        let (solution, mut extras) = crate::export::test_support::budgeted_fit(&plan, 1);
        extras.meta.insert("serial".to_string(), "SN<42>".to_string());
        let html = certificate(&solution.calibration, &extras).unwrap();
        assert!(html.contains("serial SN&lt;42&gt;"));
        assert!(html.contains("k = 2") && html.contains("alignment") && html.contains("<svg"));
        assert!(html.contains("Table 4 style"));
        let json = write_calibration_record(&solution.calibration, &extras);
        assert!(html.contains(&sha256_hex(json.as_bytes())));
        // Both tables list the parameters in the paper's order (Zhang et al. 2022, Table 2).
        let results = &html[html.find("<h2>Results").unwrap()..];
        let budget = &html[html.find("<h2>Uncertainty budget").unwrap()..];
        for table in [results, budget] {
            let at = |name: &str| table.find(&format!(">{name}</td>")).unwrap_or(usize::MAX);
            let order =
                ["U0x", "U0y", "U0z", "k_xx", "k_yy", "k_zz", "k_yx", "k_zx", "k_xy", "k_zy", "k_xz", "k_yz"];
            assert!(order.windows(2).all(|w| at(w[0]) < at(w[1])), "{}", &table[..400.min(table.len())]);
        }
        // Without a budget: type A only, next to the numbers.
        let bare = certificate(&solution.calibration, &CalibrationExtras::default()).unwrap();
        assert!(bare.contains(TYPE_A_ONLY));
    }
}
