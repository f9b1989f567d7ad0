//! Raw output and compensated acceleration over time (the paper's Fig. 4).

use super::{
    Area, CHANNEL_COLORS, DrawResult, LABEL_SIZE, PlotSize, Swatch, axis, check_channels, draw_mesh,
    finite_range, padded, render, shortened, text, titled_with_legend,
};
use crate::{AXIS_NAMES, Error, Result};
use plotters::prelude::*;

/// Samples of the three channels before and after compensation.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeSeries {
    /// Time (s) or sample index of each sample, increasing.
    pub time: Vec<f64>,
    /// Raw output per channel, in `output_unit`; each as long as `time`.
    pub raw: [Vec<f64>; 3],
    /// Compensated acceleration per channel (g); each as long as `time`.
    pub compensated: [Vec<f64>; 3],
    pub output_unit: String,
    /// Name of the x axis with its unit, such as "time (s)".
    pub time_label: String,
}

/// Columns kept at most per panel: longer series keep each column's first, smallest, largest and last
/// sample in time order, so spikes stay visible.
const MAX_COLUMNS: usize = 1200;

fn decimated(time: &[f64], values: &[f64]) -> Vec<(f64, f64)> {
    let points: Vec<(f64, f64)> = time
        .iter()
        .zip(values)
        .map(|(&t, &v)| (t, v))
        .filter(|(t, v)| t.is_finite() && v.is_finite())
        .collect();
    if points.len() <= MAX_COLUMNS * 4 {
        return points;
    }
    let per = points.len().div_ceil(MAX_COLUMNS);
    let mut out = Vec::with_capacity(MAX_COLUMNS * 4);
    for column in points.chunks(per) {
        let (Some(&first), Some(&last)) = (column.first(), column.last()) else { continue };
        let mut low = first;
        let mut high = first;
        for &p in column {
            if p.1 < low.1 {
                low = p;
            }
            if p.1 > high.1 {
                high = p;
            }
        }
        let mut picks = [first, low, high, last];
        picks.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (i, p) in picks.iter().enumerate() {
            if i == 0 || picks[i - 1] != *p {
                out.push(*p);
            }
        }
    }
    out
}

/// Two panels sharing the time axis: the raw channels on top, the compensated input below.
pub fn raw_vs_compensated(series: &TimeSeries, size: PlotSize) -> Result<String> {
    let series_pair = (&series.raw, &series.compensated);
    check_channels("time series", series.time.len(), series_pair, ("raw", "compensated samples"), "times")?;
    let raw: Vec<Vec<(f64, f64)>> = series.raw.iter().map(|v| decimated(&series.time, v)).collect();
    let compensated: Vec<Vec<(f64, f64)>> =
        series.compensated.iter().map(|v| decimated(&series.time, v)).collect();
    let x_range = finite_range(raw.iter().chain(&compensated).flatten().map(|p| p.0))
        .ok_or_else(|| Error::data("the time series has no finite sample to plot"))?;
    let x_range = if x_range.1 > x_range.0 { x_range } else { padded(x_range, 0.05) };
    let time_label = shortened(&series.time_label, 40);
    render(size, "Before and after compensation", |root| {
        let entries: Vec<(String, RGBColor, Swatch)> =
            (0..3).map(|i| (format!("channel {}", AXIS_NAMES[i]), CHANNEL_COLORS[i], Swatch::Line)).collect();
        let body = titled_with_legend(root, "Before and after compensation", &entries)?;
        let panels = body.split_evenly((2, 1));
        panel(
            &panels[0],
            "raw output",
            x_range,
            &raw,
            &format!("output ({})", shortened(&series.output_unit, 12)),
            None,
        )?;
        panel(&panels[1], "compensated", x_range, &compensated, "acceleration (g)", Some(&time_label))
    })
}

fn panel(
    area: &Area<'_>,
    caption: &str,
    x_range: (f64, f64),
    lines: &[Vec<(f64, f64)>],
    y_desc: &str,
    x_desc: Option<&str>,
) -> DrawResult {
    let y_range = finite_range(lines.iter().flatten().map(|p| p.1)).map_or((-1.0, 1.0), |r| padded(r, 0.06));
    let (x_axis, x_step) = axis(x_range, 8);
    let (y_axis, y_step) = axis(y_range, 6);
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .margin_right(16)
        .caption(caption, text(LABEL_SIZE))
        .x_label_area_size(if x_desc.is_some() { 44 } else { 26 })
        .y_label_area_size(72)
        .build_cartesian_2d(x_axis, y_axis)?;
    draw_mesh(&mut chart, (x_step, y_step), x_desc, y_desc)?;
    for (channel, line) in lines.iter().enumerate() {
        chart.draw_series(LineSeries::new(line.iter().copied(), CHANNEL_COLORS[channel].stroke_width(1)))?;
    }
    Ok(())
}
