//! The noise report: one self-contained HTML file with the Allan deviation plot (per unit) and the
//! tables of τ, deviation and interval and of the fitted noise terms. No script, no network; every
//! string from the user is escaped.

use crate::export::escape::escape;
use crate::export::figures::{FigureSources, figure_html, figures};
use crate::export::format::{html, significant};
use crate::formats::noise_json::term_units;
use crate::noise::{NamedNoise, NoiseReport, NoiseTerm};
use std::fmt::Write;

const STYLE: &str = "body{font-family:'DejaVu Sans',Verdana,Arial,sans-serif;color:#222;margin:0 auto;\
max-width:1000px;padding:24px 20px 60px;line-height:1.45}h1{font-size:1.5em}h2{font-size:1.2em;\
border-bottom:1px solid #ddd}table{border-collapse:collapse;margin:8px 0}td,th{padding:2px 8px;\
text-align:right;border-bottom:1px solid #eee}th{background:#f4f4f4}.meta{color:#555}svg{max-width:100%;\
height:auto}figcaption{color:#555;font-size:.9em}.scroll{overflow-x:auto}";

fn number(value: f64) -> String {
    html(&significant(value, 4))
}

fn term_cell(term: &Option<NoiseTerm>, unit: &str) -> String {
    match term {
        Some(t) => format!(
            "{} ± {} {} (95 %: {} to {})",
            number(t.value),
            number(t.uncertainty),
            escape(unit),
            number(t.low),
            number(t.high)
        ),
        None => "not resolved".to_string(),
    }
}

/// The report as HTML.
pub fn noise_report_html(report: &NoiseReport) -> String {
    let mut out = String::new();
    let title =
        format!("Noise of {}", if report.source.is_empty() { "a static record" } else { &report.source });
    let _ = write!(
        out,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<meta name=\"viewport\" \
         content=\"width=device-width, initial-scale=1\">\n<title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n\
         <h1>{}</h1>\n",
        escape(&title),
        escape(&title)
    );
    let _ = writeln!(
        out,
        "<p class=\"meta\">{}: samples {} to {} ({} samples, {} s to {} s) at {} Hz. Overlapping Allan deviation \
         (IEEE 1139, NIST SP 1065 eq. 11) at octave-spaced τ up to a ninth of the record, 95 % χ² intervals with \
         Greenhall and Riley's equivalent degrees of freedom; noise terms per IEEE Std 952 / 1293.</p>",
        report.basis.name(),
        report.first_sample,
        report.first_sample + report.samples.saturating_sub(1),
        report.samples,
        significant(report.start_s, 6),
        significant(report.end_s, 6),
        significant(report.rate_hz, 6)
    );
    let mut units: Vec<&str> = Vec::new();
    for channel in &report.channels {
        if !units.contains(&channel.unit.as_str()) {
            units.push(&channel.unit);
        }
    }
    let _ = writeln!(out, "<p class=\"meta\">{}.</p>", escape(crate::noise::TERMS_UNCERTAINTY));
    // One figure per unit, in the order of the units.
    let plots = figures(&FigureSources { report: None, noise: Some(report) }, None);
    for (unit, figure) in units.into_iter().zip(&plots) {
        let channels: Vec<&NamedNoise> = report.channels.iter().filter(|c| c.unit == unit).collect();
        let _ = writeln!(out, "<h2>Allan deviation in {}</h2>", escape(unit));
        let _ = writeln!(out, "<div class=\"scroll\">{}</div>", figure_html(figure));
        let units = term_units(unit);
        let _ = writeln!(
            out,
            "<div class=\"scroll\"><table><tr><th>channel</th><th>velocity random walk N</th><th>bias instability B \
             (at τ)</th><th>rate random walk K</th></tr>"
        );
        for channel in &channels {
            let terms = &channel.noise.terms;
            let bias = match &terms.bias_instability {
                Some(b) => format!(
                    "{}{} {} at {} s (95 %: {} to {})",
                    if b.floor_reached { "" } else { "at most " },
                    number(b.value),
                    escape(&units[1]),
                    significant(b.tau_s, 4),
                    number(b.low),
                    number(b.high)
                ),
                None => "not resolved".to_string(),
            };
            let _ = writeln!(
                out,
                "<tr><th>{}</th><td>{}</td><td>{bias}</td><td>{}</td></tr>",
                escape(&channel.name),
                term_cell(&terms.velocity_random_walk, &units[0]),
                term_cell(&terms.rate_random_walk, &units[2])
            );
        }
        let _ = writeln!(out, "</table></div>");
        let _ = write!(out, "<div class=\"scroll\"><table><tr><th>τ (s)</th>");
        for channel in &channels {
            let _ = write!(out, "<th>{} σ</th><th>95 % interval</th>", escape(&channel.name));
        }
        let _ = writeln!(out, "</tr>");
        let rows = channels.iter().map(|c| c.noise.allan.points.len()).max().unwrap_or(0);
        for row in 0..rows {
            let tau = channels.iter().find_map(|c| c.noise.allan.points.get(row)).map_or(0.0, |p| p.tau_s);
            let _ = write!(out, "<tr><td>{}</td>", significant(tau, 4));
            for channel in &channels {
                match channel.noise.allan.points.get(row) {
                    Some(p) => {
                        let _ = write!(
                            out,
                            "<td>{}</td><td>{} to {}</td>",
                            number(p.adev),
                            number(p.adev_low),
                            number(p.adev_high)
                        );
                    }
                    None => out.push_str("<td></td><td></td>"),
                }
            }
            let _ = writeln!(out, "</tr>");
        }
        let _ = writeln!(out, "</table></div>");
    }
    out.push_str("</body>\n</html>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_report_escapes_and_plots() {
        let report = crate::export::test_support::noise_report("<log>.csv", 4000, 100.0, None);
        let page = noise_report_html(&report);
        assert!(page.contains("&lt;log&gt;.csv") && !page.contains("<log>"));
        assert!(page.contains("<svg") && page.contains("stroke-dasharray"));
        assert!(!page.contains("NaN") && !page.contains("inf"));
    }
}
