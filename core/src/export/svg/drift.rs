//! A parameter's history: each calibration's value with ±2u bars (u the combined standard uncertainty,
//! else the varying part), the weighted trend with its ±2u band, and the tolerance band, against the
//! date. Plain SVG (lines, rectangles and text), with `role="img"` and a `<title>`.

use crate::error::{Error, Result};
use crate::export::escape::escape;
use crate::history::{DAYS_PER_YEAR, Date, ParameterDrift};
use std::fmt::Write;

/// Each parameter's history of `history` as the history site and the page draw it (720×300, days
/// counted from its first calibration), in the parameters' order: the SVG, or why it could not be
/// drawn.
pub fn drift_plots(history: &crate::history::SensorHistory) -> Vec<Result<String>> {
    let origin = history.records.first().map(|r| r.date).unwrap_or(history.today);
    history.drift.iter().map(|drift| drift_plot(drift, origin, 720, 300)).collect()
}

/// The plot of `drift`, `width`×`height` pixels; `origin` is the date the trend's years count from
/// (the history's first calibration).
pub fn drift_plot(drift: &ParameterDrift, origin: Date, width: u32, height: u32) -> Result<String> {
    if drift.points.is_empty() {
        return Err(Error::data(format!("{}: no calibration to plot", drift.parameter)));
    }
    let (w, h) = (f64::from(width.clamp(320, 4000)), f64::from(height.clamp(200, 4000)));
    let (left, right, top, bottom) = (78.0, 16.0, 30.0, 40.0);
    let (plot_w, plot_h) = (w - left - right, h - top - bottom);
    let u_of = |p: &crate::history::HistoryPoint| p.u_total.unwrap_or(p.u_varying);
    let first = drift.points.iter().map(|p| p.date.days).min().unwrap_or(origin.days);
    let mut last = drift.points.iter().map(|p| p.date.days).max().unwrap_or(origin.days);
    if let Some((leaves, _)) = drift.leaves {
        last = last.max(leaves.days.min(last + 3 * 365));
    }
    let span_days = ((last - first) as f64).max(30.0);
    let (x_lo, x_hi) = (first as f64 - 0.05 * span_days, last as f64 + 0.05 * span_days);
    let mut values: Vec<f64> =
        drift.points.iter().flat_map(|p| [p.value - 2.0 * u_of(p), p.value + 2.0 * u_of(p)]).collect();
    if let Some((low, high)) = drift.band {
        values.extend([low, high]);
    }
    let (mut y_lo, mut y_hi) = values
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(*v), b.max(*v)));
    if !(y_lo.is_finite() && y_hi.is_finite()) {
        return Err(Error::data(format!("{}: the values are not finite", drift.parameter)));
    }
    let pad = if y_hi > y_lo { 0.08 * (y_hi - y_lo) } else { y_lo.abs().max(1e-12) * 0.01 };
    y_lo -= pad;
    y_hi += pad;
    let x = |days: f64| left + (days - x_lo) / (x_hi - x_lo) * plot_w;
    let y = |v: f64| top + plot_h - (v - y_lo) / (y_hi - y_lo) * plot_h;
    let clamp_y = |v: f64| y(v).clamp(top, top + plot_h);
    let mut svg = String::new();
    let title = format!("{} ({}) against time", drift.parameter, drift.unit);
    let _ = write!(
        svg,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" role=\"img\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" \
         font-family=\"sans-serif\" font-size=\"11\"><title>{}</title>",
        escape(&title)
    );
    let _ = write!(svg, "<rect x=\"0\" y=\"0\" width=\"{w}\" height=\"{h}\" fill=\"white\"/>");
    let _ = write!(
        svg,
        "<text x=\"{left}\" y=\"18\" font-size=\"13\" font-weight=\"bold\">{}</text>",
        escape(&title)
    );
    if let Some((low, high)) = drift.band {
        let (top_y, bottom_y) = (clamp_y(high), clamp_y(low));
        let _ = write!(
            svg,
            "<rect x=\"{left}\" y=\"{top_y:.1}\" width=\"{plot_w:.1}\" height=\"{:.1}\" fill=\"#e3f2e3\"><title>tolerance band</title></rect>",
            (bottom_y - top_y).max(0.0)
        );
    }
    let _ = write!(
        svg,
        "<rect x=\"{left}\" y=\"{top}\" width=\"{plot_w:.1}\" height=\"{plot_h:.1}\" fill=\"none\" stroke=\"#333\"/>"
    );
    // Enough digits that neighbouring ticks differ.
    let digits =
        ((y_lo.abs().max(y_hi.abs()) / ((y_hi - y_lo) / 4.0)).log10().ceil().max(0.0) as usize + 2).min(12);
    for i in 0..=4 {
        let value = y_lo + (y_hi - y_lo) * f64::from(i) / 4.0;
        let _ = write!(
            svg,
            "<line x1=\"{left}\" x2=\"{:.1}\" y1=\"{:.1}\" y2=\"{:.1}\" stroke=\"#ddd\"/><text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
            left + plot_w,
            y(value),
            y(value),
            left - 4.0,
            y(value) + 4.0,
            crate::export::format::significant(value, digits)
        );
    }
    for i in 0..=4 {
        let days = x_lo + (x_hi - x_lo) * f64::from(i) / 4.0;
        let date = Date { days: days.round() as i64 };
        let anchor = match i {
            0 => "start",
            4 => "end",
            _ => "middle",
        };
        let _ = write!(
            svg,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"{anchor}\">{date}</text>",
            x(days),
            top + plot_h + 16.0
        );
    }
    if let Some(trend) = &drift.trend {
        let years = |days: f64| (days - origin.days as f64) / DAYS_PER_YEAR;
        let samples = 40;
        let mut line = Vec::new();
        let mut upper = Vec::new();
        let mut lower = Vec::new();
        for i in 0..=samples {
            let days = x_lo + (x_hi - x_lo) * f64::from(i) / f64::from(samples);
            let (value, u) = (trend.value_at(years(days)), trend.u_at(years(days)));
            line.push(format!("{:.1},{:.1}", x(days), clamp_y(value)));
            upper.push(format!("{:.1},{:.1}", x(days), clamp_y(value + 2.0 * u)));
            lower.push(format!("{:.1},{:.1}", x(days), clamp_y(value - 2.0 * u)));
        }
        lower.reverse();
        let _ = write!(
            svg,
            "<polygon fill=\"#0072b2\" fill-opacity=\"0.12\" points=\"{} {}\"/>",
            upper.join(" "),
            lower.join(" ")
        );
        let _ = write!(
            svg,
            "<polyline fill=\"none\" stroke=\"#0072b2\" stroke-width=\"1.6\" points=\"{}\"/>",
            line.join(" ")
        );
    }
    for p in &drift.points {
        let (cx, u) = (x(p.date.days as f64), u_of(p));
        let _ = write!(
            svg,
            "<line x1=\"{cx:.1}\" x2=\"{cx:.1}\" y1=\"{:.1}\" y2=\"{:.1}\" stroke=\"#d55e00\"/><circle cx=\"{cx:.1}\" cy=\"{:.1}\" r=\"3.5\" fill=\"#d55e00\"><title>{} {}</title></circle>",
            clamp_y(p.value - 2.0 * u),
            clamp_y(p.value + 2.0 * u),
            clamp_y(p.value),
            p.date,
            escape(&crate::export::format::significant(p.value, 8))
        );
    }
    let legend_y = h - 6.0;
    let _ = write!(
        svg,
        "<text x=\"{left}\" y=\"{legend_y}\" fill=\"#d55e00\">● calibration ± 2u</text><text x=\"{:.1}\" y=\"{legend_y}\" fill=\"#0072b2\">— trend ± 2u</text><text x=\"{:.1}\" y=\"{legend_y}\" fill=\"#3a7a3a\">▇ tolerance</text>",
        left + 140.0,
        left + 250.0
    );
    svg.push_str("</svg>");
    if svg.contains("NaN") {
        return Err(Error::data(format!("{}: the plot has values that are not finite", drift.parameter)));
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::parameters::Group;
    use crate::history::{HistoryPoint, Point, drift::fit};

    #[test]
    fn points_trend_and_band_are_drawn() {
        let origin = Date::from_civil(2020, 1, 1).unwrap();
        let points: Vec<HistoryPoint> = (0..5)
            .map(|i| HistoryPoint {
                record: i,
                date: origin.plus_days(300 * i),
                value: 2.5 + 1e-4 * i as f64,
                u_varying: 2e-5,
                u_total: Some(3e-5),
            })
            .collect();
        let fitted: Vec<Point> = points
            .iter()
            .map(|p| Point { years: p.date.years_since(origin), value: p.value, u: p.u_varying })
            .collect();
        let drift = ParameterDrift {
            parameter: "U0x".into(),
            group: Group::Bias,
            unit: "V<&>".into(),
            trend: fit(&fitted).ok(),
            band: Some((2.499, 2.501)),
            leaves: None,
            points,
        };
        let svg = drift_plot(&drift, origin, 640, 320).unwrap();
        assert_eq!(svg.matches("<circle").count(), 5);
        assert!(
            svg.contains("<polyline") && svg.contains("tolerance band") && svg.contains("V&lt;&amp;&gt;")
        );
        assert!(svg.contains("2020-") && !svg.contains("NaN"));
        let empty = ParameterDrift { points: Vec::new(), ..drift };
        assert!(drift_plot(&empty, origin, 640, 320).is_err());
    }
}
