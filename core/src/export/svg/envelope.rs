//! The raw channels' envelope with the detected plateaus shaded and labelled.

use super::backend::FontMetrics;
use super::{
    CHANNEL_COLORS, PALETTE, PlotSize, Swatch, TICK_SIZE, axis, check_channels, draw_mesh, finite_range,
    padded, render, shortened, text, titled_with_legend,
};
use crate::{AXIS_NAMES, Error, Result};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// A shaded span of the envelope plot: one detected plateau.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateauMark {
    /// Start and end along the x axis, in the trace's x unit.
    pub start: f64,
    pub end: f64,
    /// Shown above the span, such as "3 · 20 g" (position 3, step 20 g).
    pub label: String,
    /// False for a plateau that matched no step of the plan: drawn grey.
    pub assigned: bool,
}

/// Min/max per bucket of the three raw channels, and the plateaus to mark.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvelopeTrace {
    /// Start of each bucket along the x axis (seconds, or sample index), increasing.
    pub x: Vec<f64>,
    /// Smallest and largest sample per bucket and channel; each as long as `x`.
    pub min: [Vec<f64>; 3],
    pub max: [Vec<f64>; 3],
    /// Name of the x axis with its unit, such as "time (s)" or "sample".
    pub x_label: String,
    pub output_unit: String,
    pub marks: Vec<PlateauMark>,
}

/// Rows of plateau labels above the plot.
const LABEL_ROWS: usize = 3;

/// "3 · 20 g" written as "3·20".
fn compact_label(label: &str) -> String {
    label.trim_end_matches(" g").replace(" · ", "·")
}

/// Buckets kept at most; longer traces are merged (min of mins, max of maxes) to this many.
const MAX_BUCKETS: usize = 1500;

struct Bucket {
    x: f64,
    min: [f64; 3],
    max: [f64; 3],
}

fn merged_buckets(trace: &EnvelopeTrace) -> Vec<Bucket> {
    let n = trace.x.len();
    let per = n.div_ceil(MAX_BUCKETS).max(1);
    let mut out = Vec::with_capacity(n / per + 1);
    let mut start = 0;
    while start < n {
        let end = (start + per).min(n);
        let mut bucket = Bucket { x: trace.x[start], min: [f64::INFINITY; 3], max: [f64::NEG_INFINITY; 3] };
        for k in start..end {
            for channel in 0..3 {
                let (lo, hi) = (trace.min[channel][k], trace.max[channel][k]);
                if lo.is_finite() && hi.is_finite() {
                    bucket.min[channel] = bucket.min[channel].min(lo.min(hi));
                    bucket.max[channel] = bucket.max[channel].max(lo.max(hi));
                }
            }
        }
        if bucket.x.is_finite() {
            out.push(bucket);
        }
        start = end;
    }
    out
}

/// The three channels' envelopes stacked, sharing the x axis, with plateaus shaded and labelled.
///
/// Labels that would overlap go to a second row, and are left out when both rows are taken there.
pub fn envelope(trace: &EnvelopeTrace, size: PlotSize) -> Result<String> {
    check_channels("envelope", trace.x.len(), (&trace.min, &trace.max), ("minima", "maxima"), "buckets")?;
    let buckets = merged_buckets(trace);
    let marks: Vec<&PlateauMark> =
        trace.marks.iter().filter(|m| m.start.is_finite() && m.end.is_finite() && m.end >= m.start).collect();
    let x_range =
        finite_range(buckets.iter().map(|b| b.x).chain(marks.iter().flat_map(|m| [m.start, m.end])))
            .ok_or_else(|| Error::data("the envelope has no finite position to plot"))?;
    let x_range = if x_range.1 > x_range.0 { x_range } else { padded(x_range, 0.05) };
    let unit = trace.output_unit.as_str();
    let x_label = shortened(&trace.x_label, 40);
    render(size, "Raw channels and detected plateaus", |root| {
        let body = titled_with_legend(
            root,
            "Raw channels and detected plateaus",
            &[
                ("min–max envelope".to_string(), CHANNEL_COLORS[0], Swatch::Band),
                ("plateau".to_string(), PALETTE[4], Swatch::Band),
                ("not in the plan".to_string(), PALETTE[6], Swatch::Band),
            ],
        )?;
        let (label_strip, body) = body.split_vertically(16 * LABEL_ROWS as u32 + 4);
        let panels = body.split_evenly((3, 1));
        let mut label_positions: Vec<(i32, i32)> = Vec::new();
        for channel in 0..3 {
            let y_range = finite_range(buckets.iter().flat_map(|b| [b.min[channel], b.max[channel]]))
                .map_or((-1.0, 1.0), |r| padded(r, 0.08));
            let last = channel == 2;
            // Plateau shading marks the time axis already; light grid lines would only stripe it.
            let (x_axis, x_step) = axis(x_range, 8);
            let x_axis = x_axis.without_light_lines();
            let (y_axis, y_step) = axis(y_range, 4);
            let mut chart = ChartBuilder::on(&panels[channel])
                .margin_left(8)
                .margin_right(16)
                .margin_top(4)
                .margin_bottom(if last { 4 } else { 8 })
                .x_label_area_size(if last { 44 } else { 0 })
                .y_label_area_size(72)
                .build_cartesian_2d(x_axis, y_axis)?;
            let y_desc = format!("{} ({unit})", AXIS_NAMES[channel]);
            draw_mesh(&mut chart, (x_step, y_step), last.then_some(x_label.as_str()), &y_desc)?;
            for mark in &marks {
                let color = if mark.assigned { PALETTE[4] } else { PALETTE[6] };
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(mark.start, y_range.0), (mark.end, y_range.1)],
                    color.mix(0.22).filled(),
                )))?;
            }
            let band: Vec<(f64, f64)> = buckets
                .iter()
                .filter(|b| b.max[channel] >= b.min[channel])
                .map(|b| (b.x, b.max[channel]))
                .chain(
                    buckets
                        .iter()
                        .rev()
                        .filter(|b| b.max[channel] >= b.min[channel])
                        .map(|b| (b.x, b.min[channel])),
                )
                .collect();
            let color = CHANNEL_COLORS[channel];
            if band.len() >= 2 {
                chart.draw_series(std::iter::once(Polygon::new(band, color.mix(0.35).filled())))?;
            }
            let middle: Vec<(f64, f64)> = buckets
                .iter()
                .filter(|b| b.max[channel] >= b.min[channel])
                .map(|b| (b.x, (b.min[channel] + b.max[channel]) / 2.0))
                .collect();
            chart.draw_series(LineSeries::new(middle, color.stroke_width(1)))?;
            if channel == 0 {
                label_positions = marks
                    .iter()
                    .map(|m| {
                        let (left, _) = chart.backend_coord(&(m.start, y_range.1));
                        let (right, _) = chart.backend_coord(&(m.end, y_range.1));
                        (left, right)
                    })
                    .collect();
            }
        }
        // Labels of assigned plateaus above the top panel, in up to three rows. When the full labels
        // do not all fit, every label is written compactly ("3·20" for "3 · 20 g").
        let (strip_x, strip_y) = label_strip.get_base_pixel();
        let (strip_width, _) = label_strip.dim_in_pixel();
        let metrics = FontMetrics::new();
        let labelled: Vec<(String, i32)> = marks
            .iter()
            .zip(&label_positions)
            .filter(|(mark, _)| mark.assigned)
            .map(|(mark, &(left, right))| (shortened(&mark.label, 16), (left + right) / 2))
            .collect();
        let place = |labels: &[(String, i32)]| -> (usize, Vec<(String, i32, usize)>) {
            let mut row_edges = [i32::MIN; LABEL_ROWS];
            let mut placed = Vec::with_capacity(labels.len());
            let mut dropped = 0;
            for (label, centre) in labels {
                let half = (metrics.plotters_text_width(label, TICK_SIZE) / 2.0).ceil() as i32;
                let inside = centre - half >= strip_x && centre + half <= strip_x + strip_width as i32;
                match (0..LABEL_ROWS).find(|&r| centre - half > row_edges[r] + 3) {
                    Some(row) if inside => {
                        row_edges[row] = centre + half;
                        placed.push((label.clone(), *centre, row));
                    }
                    _ => dropped += 1,
                }
            }
            (dropped, placed)
        };
        let (dropped, mut placed) = place(&labelled);
        if dropped > 0 {
            let compact: Vec<(String, i32)> =
                labelled.iter().map(|(label, centre)| (compact_label(label), *centre)).collect();
            placed = place(&compact).1;
        }
        let style = text(TICK_SIZE).pos(Pos::new(HPos::Center, VPos::Center));
        for (label, centre, row) in placed {
            let y = strip_y + 9 + row as i32 * 16;
            root.draw(&Text::new(label, (centre, y), style.clone()))?;
        }
        Ok(())
    })
}
