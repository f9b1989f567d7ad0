//! The one list of figures: which figures exist, their ids, captions and sizes, and what each is
//! drawn from. The HTML report, the certificate, the noise report and the page (through the wasm
//! crate's `figures`) all take their figures from [`figures`], so a figure has the same id and
//! caption wherever it appears.
//!
//! # Invariant
//!
//! A figure is listed when its inputs are there (a fit figure needs plateaus, the reading
//! uncertainty a budget, the thermal figure a thermal model, the Allan deviation a noise analysis); one that cannot be drawn from
//! them is still listed, with the reason in place of its SVG, so no front end drops a figure quietly.

use crate::export::html_report::Report;
use crate::export::svg::{self, PlotSize, allan::allan_svg};
use crate::noise::{NamedNoise, NoiseReport};
use crate::{Error, Result};

/// Every kind of figure, in the order the reports show them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FigureKind {
    Fit,
    Residuals,
    Detection,
    TimeSeries,
    Errors,
    ReadingUncertainty,
    Orientation,
    Thermal,
    Allan,
}

impl FigureKind {
    pub const ALL: [FigureKind; 9] = [
        FigureKind::Fit,
        FigureKind::Residuals,
        FigureKind::Detection,
        FigureKind::TimeSeries,
        FigureKind::Errors,
        FigureKind::ReadingUncertainty,
        FigureKind::Orientation,
        FigureKind::Thermal,
        FigureKind::Allan,
    ];

    /// The figure's id: the page's `data-plot`, the reports' `data-figure`, the SVG file's suffix.
    pub fn id(self) -> &'static str {
        match self {
            FigureKind::Fit => "fit",
            FigureKind::Residuals => "residuals",
            FigureKind::Detection => "detection",
            FigureKind::TimeSeries => "time-series",
            FigureKind::Errors => "errors",
            FigureKind::ReadingUncertainty => "reading-uncertainty",
            FigureKind::Thermal => "thermal",
            FigureKind::Orientation => "orientation",
            FigureKind::Allan => "allan",
        }
    }

    /// The caption every front end prints under the figure.
    pub fn caption(self) -> &'static str {
        match self {
            FigureKind::Fit => "Output against input per axis, with the fit and its residuals",
            FigureKind::Residuals => "Residual per plateau, grouped by position",
            FigureKind::Detection => "Envelope of the three channels with the detected plateaus shaded",
            FigureKind::TimeSeries => "Raw output and compensated input over time (after the paper's Fig. 4)",
            FigureKind::Errors => {
                "Absolute error per input for every compared calibration (the paper's Table 4 as bars)"
            }
            FigureKind::ReadingUncertainty => {
                "Standard uncertainty of a compensated reading per axis over the input, from the \
                 calibration's covariance alone (the reading's own noise adds to it); shaded: beyond the \
                 highest calibrated input"
            }
            FigureKind::Thermal => {
                "Each parameter group of the thermal model against temperature over the calibrated range, \
                 per output axis, with its ±2u band from the thermal model's covariance (type A, and the rig's \
                 type B where the plan states it); dots: the data's temperatures, dashed: T_ref"
            }
            FigureKind::Orientation => {
                "Gravity directions of the static plateaus on equal-area discs (upper and lower hemisphere)"
            }
            FigureKind::Allan => {
                "Overlapping Allan deviation per channel with its 95 % intervals and the fitted noise \
                 asymptotes (N, B, K)"
            }
        }
    }

    /// The size it is drawn at (SVG units; the pages scale it to their width).
    pub fn size(self) -> PlotSize {
        match self {
            // Three panels of up to sixteen labelled groups each.
            FigureKind::Errors => PlotSize { width: 1400, height: 640 },
            // Short, so that the certificate prints on few pages.
            FigureKind::ReadingUncertainty => PlotSize { width: 800, height: 340 },
            FigureKind::Allan => PlotSize { width: 900, height: 480 },
            // Two rows of panels (bias, scale factors); a row more for each further group drawn.
            FigureKind::Thermal => PlotSize { width: 960, height: svg::thermal::thermal_height(2) },
            _ => PlotSize { width: 960, height: 600 },
        }
    }

    /// The kind of an id, `None` for an id no figure has.
    pub fn parse(id: &str) -> Option<FigureKind> {
        FigureKind::ALL.into_iter().find(|k| k.id() == id)
    }

    /// The kinds of `ids`, or an error naming the first id of no figure.
    pub fn parse_list(ids: &[String]) -> crate::Result<Vec<FigureKind>> {
        let kind = |id: &String| {
            FigureKind::parse(id)
                .ok_or_else(|| crate::Error::invalid("figure", format!("no figure has the id {id:?}")))
        };
        ids.iter().map(kind).collect()
    }
}

/// One figure: its id, its caption and its SVG, or why it could not be drawn.
#[derive(Debug)]
pub struct Figure {
    pub kind: FigureKind,
    /// The kind's id, with the unit for a noise figure of a second unit (`allan-g`).
    pub id: String,
    pub caption: String,
    pub svg: Result<String>,
}

/// What figures are drawn from: a calibration's report and a noise analysis, each optional.
#[derive(Debug, Clone, Copy, Default)]
pub struct FigureSources<'a> {
    pub report: Option<&'a Report<'a>>,
    pub noise: Option<&'a NoiseReport>,
}

/// The figures of `sources` in [`FigureKind::ALL`]'s order; `only` keeps those kinds (none drawn
/// for the others).
pub fn figures(sources: &FigureSources<'_>, only: Option<&[FigureKind]>) -> Vec<Figure> {
    let wanted = |kind: FigureKind| only.is_none_or(|list| list.contains(&kind));
    let mut out = Vec::new();
    for kind in FigureKind::ALL.into_iter().filter(|&k| wanted(k)) {
        if kind == FigureKind::Allan {
            if let Some(noise) = sources.noise {
                out.extend(allan_figures(noise));
            }
        } else if let Some(report) = sources.report
            && let Some(svg) = draw(kind, report)
        {
            out.push(Figure { kind, id: kind.id().to_string(), caption: kind.caption().to_string(), svg });
        }
    }
    out
}

/// A calibration figure of `report`, `None` when the report lacks its inputs.
fn draw(kind: FigureKind, report: &Report<'_>) -> Option<Result<String>> {
    let calibration = report.calibration;
    let plan = &calibration.plan;
    let size = kind.size();
    let fitted = !report.plateaus.is_empty();
    match kind {
        FigureKind::Fit => {
            fitted.then(|| svg::output_vs_input(plan, report.plateaus, calibration, report.residuals, size))
        }
        FigureKind::Residuals => fitted.then(|| {
            let computed;
            let residuals = match report.residuals {
                Some(residuals) => residuals,
                None => {
                    computed = crate::solve::model_residuals(plan, &calibration.model, report.plateaus);
                    &computed
                }
            };
            svg::residual_per_plateau(plan, report.plateaus, residuals, &calibration.output_unit, size)
        }),
        FigureKind::Detection => report.envelope.map(|trace| svg::envelope(trace, size)),
        FigureKind::TimeSeries => report.time_series.map(|series| svg::raw_vs_compensated(series, size)),
        FigureKind::Errors => report.comparison.map(|comparison| svg::error_comparison(comparison, size)),
        FigureKind::ReadingUncertainty => report.budget.map(|budget| {
            svg::reading_uncertainty::reading_uncertainty_svg(
                &calibration.model,
                &budget.covariance,
                crate::uncertainty::calibrated_range(plan),
                &budget.scope.statement(),
                size.width,
                size.height,
            )
        }),
        FigureKind::Thermal => {
            report.thermal.map(|thermal| svg::thermal::thermal_plot(thermal, &calibration.output_unit, size))
        }
        FigureKind::Orientation => svg::gravity_directions(calibration, report.plateaus)
            .map(|directions| svg::orientation_plot(&directions, size)),
        FigureKind::Allan => None,
    }
}

/// One Allan-deviation figure per unit of the noise report (the log's, then g through a
/// calibration); the first is `allan`, the others `allan-UNIT`.
fn allan_figures(noise: &NoiseReport) -> Vec<Figure> {
    let kind = FigureKind::Allan;
    let mut units: Vec<&str> = Vec::new();
    for channel in &noise.channels {
        if !units.contains(&channel.unit.as_str()) {
            units.push(&channel.unit);
        }
    }
    if units.is_empty() {
        let svg = Err(Error::data("the noise analysis has no channel"));
        return vec![Figure { kind, id: kind.id().to_string(), caption: kind.caption().to_string(), svg }];
    }
    units
        .iter()
        .enumerate()
        .map(|(index, unit)| {
            let channels: Vec<&NamedNoise> = noise.channels.iter().filter(|c| c.unit == *unit).collect();
            let size = kind.size();
            let svg = allan_svg(&channels, &format!("Allan deviation ({unit})"), size.width, size.height);
            let id =
                if index == 0 { kind.id().to_string() } else { format!("{}-{}", kind.id(), id_part(unit)) };
            Figure { kind, id, caption: format!("{} in {unit}", kind.caption()), svg }
        })
        .collect()
}

/// A unit as a part of an id: letters and digits, the rest as `-`.
fn id_part(unit: &str) -> String {
    unit.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '-' }).collect()
}

/// A figure as HTML: `<figure data-figure="id">` with the SVG (or the reason it is missing) and its
/// caption. The SVG comes from this crate's plot functions, which escape their text.
pub fn figure_html(figure: &Figure) -> String {
    use crate::export::escape::escape;
    let caption = escape(&figure.caption);
    let body = match &figure.svg {
        Ok(svg) => svg.trim().to_string(),
        Err(error) => {
            format!("<p class=\"warn\">This figure could not be drawn: {}</p>", escape(&error.to_string()))
        }
    };
    format!(
        "<figure data-figure=\"{}\" aria-label=\"{caption}\">\n{body}\n<figcaption>{caption}</figcaption>\n</figure>\n",
        escape(&figure.id)
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::certificate::certificate;
    use crate::export::html_report::html_report;
    use crate::export::test_support;

    /// The `(id, caption)` of every `<figure data-figure>` of a page, in order.
    fn listed(html: &str) -> Vec<(String, String)> {
        let mut out = Vec::new();
        for part in html.split("<figure data-figure=\"").skip(1) {
            let id = part.split('"').next().unwrap_or("").to_string();
            let caption = part
                .split("<figcaption>")
                .nth(1)
                .and_then(|c| c.split("</figcaption>").next())
                .unwrap_or("")
                .to_string();
            out.push((id, caption));
        }
        out
    }

    fn ids_and_captions(figures: &[Figure]) -> Vec<(String, String)> {
        figures.iter().map(|f| (f.id.clone(), crate::export::escape::escape(&f.caption))).collect()
    }

    /// The HTML report and the certificate show the list's figures, with its ids and captions.
    #[test]
    fn the_report_the_certificate_and_the_list_agree() {
        let mut plan = crate::plan::centrifuge12();
        plan.rig_uncertainty =
            Some(crate::plan::RigUncertainty { alignment_deg: Some(0.05), ..Default::default() });
        let (solution, extras) = test_support::budgeted_fit(&plan, 1);
        let calibration = &solution.calibration;
        let trace = test_support::envelope_trace();
        let series = test_support::time_series();
        let comparison = test_support::comparison();
        let report = Report {
            plateaus: &extras.plateaus,
            residuals: Some(&solution.residuals),
            envelope: Some(&trace),
            time_series: Some(&series),
            comparison: Some(&comparison),
            budget: extras.budget.as_ref(),
            ..Report::new(calibration)
        };
        let list = figures(&FigureSources { report: Some(&report), noise: None }, None);
        let ids: Vec<&str> = list.iter().map(|f| f.id.as_str()).collect();
        assert_eq!(
            ids,
            ["fit", "residuals", "detection", "time-series", "errors", "reading-uncertainty"],
            "a centrifuge plan has no orientation figure"
        );
        assert!(list.iter().all(|f| f.svg.as_ref().is_ok_and(|s| s.contains("<svg"))));
        let html = html_report(&report).unwrap();
        assert_eq!(listed(&html), ids_and_captions(&list));
        let certificate = certificate(calibration, &extras).unwrap();
        let reading: Vec<_> =
            ids_and_captions(&list).into_iter().filter(|(id, _)| id == "reading-uncertainty").collect();
        assert_eq!(listed(&certificate), reading);
        // `only` draws the kinds asked for.
        let only =
            figures(&FigureSources { report: Some(&report), noise: None }, Some(&[FigureKind::Errors]));
        assert_eq!(only.iter().map(|f| f.id.as_str()).collect::<Vec<_>>(), ["errors"]);
        // Every id names one kind.
        for kind in FigureKind::ALL {
            assert_eq!(FigureKind::parse(kind.id()), Some(kind));
        }
        assert_eq!(FigureKind::parse("nothing"), None);
    }

    /// A report with a thermal model lists the `thermal` figure, drawn, after the others; the HTML
    /// report shows it inside its thermal section, and the certificate too.
    #[test]
    fn the_thermal_figure_comes_with_a_thermal_model() {
        let calibration = test_support::calibration();
        let thermal = crate::solve::thermal::example_model();
        let report = Report { thermal: Some(&thermal), ..Report::new(&calibration) };
        let list = figures(&FigureSources { report: Some(&report), noise: None }, None);
        assert_eq!(list.iter().map(|f| f.id.as_str()).collect::<Vec<_>>(), ["thermal"]);
        let svg = list[0].svg.as_ref().unwrap();
        assert!(svg.contains("<svg") && svg.contains("U0x") && svg.contains("k_zz"), "{svg}");
        assert!(!svg.contains("NaN"));
        let html = html_report(&report).unwrap();
        let section = &html[html.find("<section class=\"thermal\">").unwrap()..];
        assert_eq!(listed(section), ids_and_captions(&list));
        let extras = crate::formats::calibration_json::CalibrationExtras {
            thermal: Some(thermal.clone()),
            ..Default::default()
        };
        assert_eq!(listed(&certificate(&calibration, &extras).unwrap()), ids_and_captions(&list));
        let without = figures(&FigureSources { report: Some(&Report::new(&calibration)), noise: None }, None);
        assert!(without.iter().all(|f| f.id != "thermal"));
    }

    /// The noise report shows one Allan figure per unit, as the list has them.
    #[test]
    fn the_noise_report_and_the_list_agree() {
        let calibration = crate::simulate::plateaus::paper_calibration("table3").unwrap();
        let report = crate::export::test_support::noise_report("static.csv", 3000, 50.0, Some(&calibration));
        let list = figures(&FigureSources { report: None, noise: Some(&report) }, None);
        assert_eq!(list.iter().map(|f| f.id.as_str()).collect::<Vec<_>>(), ["allan", "allan-g"]);
        let page = crate::export::noise_report::noise_report_html(&report);
        assert_eq!(listed(&page), ids_and_captions(&list));
        let empty = NoiseReport { channels: Vec::new(), ..report };
        let list = figures(&FigureSources { report: None, noise: Some(&empty) }, None);
        assert!(list.len() == 1 && list[0].svg.is_err());
    }
}
