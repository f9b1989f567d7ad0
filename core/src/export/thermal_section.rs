//! The thermal section of the HTML report and the certificate (issue 19): `T_ref`, the calibrated
//! temperature range and the data's temperatures, each group's degree with how it was chosen, the
//! χ² test per channel, every coefficient with its standard uncertainty and what that covers, the
//! compensated reading's uncertainty at the range's ends and `T_ref`, and the `thermal` figure.
//!
//! The section says plainly that the main table is one model over all temperatures and that the
//! thermal uncertainties are the thermal fit's ([`ThermalModel::uncertainty_statement`]). Every
//! user string is HTML-escaped; numbers go through [`crate::export::format`].

use crate::export::c_header::reading_temperatures;
use crate::export::escape::escape;
use crate::export::figures::{Figure, figure_html};
use crate::export::format::{self, html};
use crate::solve::thermal::{GROUPS, ThermalModel, group_of};
use crate::uncertainty::Source;
use crate::{AXIS_NAMES, calibration::ModelKind};
use std::fmt::Write;

/// The id of the section's heading (`<h2 id=…>`).
pub const SECTION_ID: &str = "thermal-model";

/// The section's HTML; `figure` is the list's `thermal` figure when drawn.
pub fn thermal_section(thermal: &ThermalModel, output_unit: &str, figure: Option<&Figure>) -> String {
    let mut out = String::new();
    // Writing to a String cannot fail.
    let _ = write_section(&mut out, thermal, output_unit, figure);
    out
}

fn temperature(value: f64) -> String {
    html(&format::input(value))
}

/// `unit` per °C to the `degree`, with `per_g` g-powers under it (0, 1 or 2).
fn coefficient_unit(unit: &str, per_g: usize, degree: usize) -> String {
    let g = match per_g {
        0 => "",
        1 => "g",
        _ => "g²",
    };
    let celsius = match degree {
        0 => "",
        1 => "°C",
        2 => "°C²",
        _ => "°C³",
    };
    match (g.is_empty(), celsius.is_empty()) {
        (true, true) => unit.to_string(),
        (false, true) => format!("{unit}/{g}"),
        (true, false) => format!("{unit}/{celsius}"),
        (false, false) => format!("{unit}/({g}·{celsius})"),
    }
}

fn write_section(
    out: &mut String,
    thermal: &ThermalModel,
    output_unit: &str,
    figure: Option<&Figure>,
) -> std::fmt::Result {
    let unit = escape(output_unit);
    let (low, high) = thermal.range_c;
    let quadratic = thermal.model == ModelKind::Quadratic;
    writeln!(out, "<section class=\"thermal\">")?;
    writeln!(out, "<h2 id=\"{SECTION_ID}\">Temperature: the thermal model</h2>")?;
    writeln!(
        out,
        "<p class=\"warn\">The parameters and uncertainties of the main table are one model fitted over all \
         temperatures. Compensation follows each sample's temperature through the polynomials below; outside \
         {} to {} °C they are extrapolated and not covered by this calibration.</p>",
        temperature(low),
        temperature(high)
    )?;
    let temperatures: Vec<String> = thermal.temperatures_c.iter().map(|t| temperature(*t)).collect();
    let groups = if quadratic { 4 } else { 3 };
    writeln!(out, "<div class=\"scroll\"><table class=\"num facts\"><tbody>")?;
    let mut rows = vec![
        ("T_ref".to_string(), format!("{} °C", temperature(thermal.reference_c))),
        ("Calibrated range".to_string(), format!("{} to {} °C", temperature(low), temperature(high))),
        ("Temperatures in the data".to_string(), format!("{} °C", temperatures.join(", "))),
        (
            "Model".to_string(),
            format!("{}, each parameter a polynomial in T − T_ref", escape(thermal.model.name())),
        ),
    ];
    for (group, name) in GROUPS.iter().enumerate().take(groups) {
        rows.push((format!("Degree of the {name}"), thermal.degrees[group].to_string()));
    }
    for (name, value) in rows {
        writeln!(out, "<tr><th class=\"l\">{}</th><td class=\"l\">{value}</td></tr>", escape(&name))?;
    }
    writeln!(out, "</tbody></table></div>")?;
    writeln!(out, "<p>How the degrees were chosen:</p><ul class=\"selection\">")?;
    for line in &thermal.selection {
        writeln!(out, "<li>{}</li>", escape(line))?;
    }
    writeln!(out, "</ul>")?;

    // The χ² test per channel.
    let test = if !thermal.weighted {
        "without plateau variances the χ² test cannot be made; the residual scatter scales the covariance"
            .to_string()
    } else if thermal.adequate {
        "every channel passes its χ² test at 99.9 %".to_string()
    } else {
        "the thermal model fails its χ² test at 99.9 %: its uncertainties are scaled by the Birge ratio"
            .to_string()
    };
    writeln!(out, "<p>Adequacy: {}.</p>", escape(&test))?;
    writeln!(
        out,
        "<div class=\"scroll\"><table class=\"num\"><thead><tr><th class=\"l\">Channel</th><th>{}</th>\
         <th>dof</th><th>{}</th></tr></thead><tbody>",
        if thermal.weighted { "χ²" } else { "Residual sum of squares" },
        if thermal.weighted { "χ²/dof" } else { "per dof" }
    )?;
    for (c, channel) in thermal.channels.iter().enumerate() {
        let per = if channel.dof > 0 { channel.chi2 / channel.dof as f64 } else { f64::NAN };
        writeln!(
            out,
            "<tr><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            AXIS_NAMES[c],
            html(&format::significant(channel.chi2, 4)),
            channel.dof,
            html(&format::significant(per, 3))
        )?;
    }
    writeln!(out, "</tbody></table></div>")?;

    // Coefficients.
    let statement = thermal.uncertainty_statement();
    writeln!(out, "<h3>Coefficients</h3>")?;
    writeln!(
        out,
        "<p>Each parameter is p(T) = Σ c_d·(T − T_ref)^d. Each ± is a standard uncertainty (k = 1), <b>{}</b>.</p>",
        escape(&statement)
    )?;
    // Each source's share, as the main budget table gives it, where the fit made the breakdown.
    let mut sources: Vec<Source> = Vec::new();
    for (source, _) in thermal.channels.iter().flat_map(|c| &c.budget) {
        if !sources.contains(source) {
            sources.push(*source);
        }
    }
    sources.sort_by_key(|source| Source::ALL.iter().position(|s| s == source));
    let source_heads: String = sources.iter().map(|s| format!("<th>u: {}</th>", escape(s.title()))).collect();
    writeln!(
        out,
        "<div class=\"scroll\"><table class=\"num\"><thead><tr><th class=\"l\">Parameter</th>\
         <th>d</th><th>c_d</th><th>u (k = 1)</th>{source_heads}<th class=\"l\">Unit</th></tr></thead><tbody>"
    )?;
    // The paper's order: the biases, the scale factors, the cross-couplings, the second-order terms.
    let mut terms: Vec<(usize, usize, usize, usize)> = Vec::new();
    for (c, channel) in thermal.channels.iter().enumerate() {
        for (k, &(regressor, _)) in channel.terms.iter().enumerate() {
            terms.push((group_of(regressor, c), c, k, regressor));
        }
    }
    terms.sort_by_key(|&(group, c, k, regressor)| (group, c, regressor, k));
    for (_, c, k, regressor) in terms {
        let channel = &thermal.channels[c];
        let degree = channel.terms[k].1;
        let names = crate::solve::lsq::channel_parameter_names(c, thermal.model);
        let sigma = channel.covariance[k][k].max(0.0).sqrt();
        let (value, sigma_text) = format::value_and_sigma(channel.values[k], Some(sigma));
        let per_g = match regressor {
            0 => 0,
            1..=3 => 1,
            _ => 2,
        };
        let shares: String = sources
            .iter()
            .map(|source| {
                let share = channel.budget.iter().find(|(s, _)| s == source).and_then(|(_, u)| u.get(k));
                format!(
                    "<td>{}</td>",
                    share.map_or(format::MISSING.to_string(), |u| html(&format::significant(*u, 2)))
                )
            })
            .collect();
        writeln!(
            out,
            "<tr><td class=\"l\">{}</td><td>{degree}</td><td>{}</td><td>{}</td>{shares}<td class=\"l\">{}</td></tr>",
            escape(names.get(regressor).map_or("?", String::as_str)),
            html(&value),
            html(&sigma_text),
            coefficient_unit(&unit, per_g, degree)
        )?;
    }
    writeln!(out, "</tbody></table></div>")?;

    // The compensated reading's uncertainty over input and temperature.
    writeln!(out, "<h3>Uncertainty of a compensated reading over input and temperature</h3>")?;
    writeln!(
        out,
        "<p>Standard uncertainty (k = 1, g) of the compensated reading along an axis for an input along that \
         axis, from the thermal model alone ({}); the reading's own noise adds to it.</p>",
        escape(&statement)
    )?;
    writeln!(
        out,
        "<div class=\"scroll\"><table class=\"num\"><thead><tr><th class=\"l\">Temperature</th><th>Input (g)</th>\
         <th>u(a_x)</th><th>u(a_y)</th><th>u(a_z)</th></tr></thead><tbody>"
    )?;
    for (t, label) in reading_temperatures(thermal) {
        for input in [0.0, 1.0] {
            let cells: Vec<String> = (0..3)
                .map(|axis| {
                    let mut a = [0.0; 3];
                    a[axis] = input;
                    let output = thermal.model_at(t).output(a);
                    thermal.reading_uncertainty(output, t).map_or_else(
                        |_| format::MISSING.to_string(),
                        |u| html(&format::significant(u[axis], 3)),
                    )
                })
                .collect();
            writeln!(
                out,
                "<tr><td class=\"l\">{} °C{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                temperature(t),
                escape(label),
                format::input(input),
                cells[0],
                cells[1],
                cells[2]
            )?;
        }
    }
    writeln!(out, "</tbody></table></div>")?;
    if let Some(figure) = figure {
        out.push_str(&figure_html(figure));
    }
    writeln!(out, "</section>")
}
