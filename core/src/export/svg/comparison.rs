//! Absolute error per input for several calibrations as grouped bars (the paper's Table 4).

use super::backend::FontMetrics;
use super::{
    GRID, LABEL_SIZE, PALETTE, PlotSize, Swatch, TICK_SIZE, finite_range, format_tick, log_axis, render,
    shortened, text, tick_label, titled_with_legend,
};
use crate::{AXIS_NAMES, Error, Result};
use plotters::coord::ranged1d::Ranged;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// One reference input: the absolute error each calibration leaves after compensation.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorRow {
    /// Axis the input is applied along (0 = x).
    pub axis: usize,
    /// The reference input (g).
    pub input_g: f64,
    /// |compensated − reference| (g), one per calibration in [`ErrorComparison::calibrations`] order;
    /// a non-finite value is left out of the plot.
    pub abs_error_g: Vec<f64>,
}

/// The Table 4 comparison: names of the calibrations and one row per reference input.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorComparison {
    pub calibrations: Vec<String>,
    pub rows: Vec<ErrorRow>,
}

/// One panel per axis, a group of bars per reference input (in row order), one bar per calibration.
pub fn error_comparison(comparison: &ErrorComparison, size: PlotSize) -> Result<String> {
    let count = comparison.calibrations.len();
    if count == 0 || comparison.rows.is_empty() {
        return Err(Error::data("there is no calibration or no input to compare"));
    }
    if count > PALETTE.len() {
        return Err(Error::invalid(
            "calibrations",
            format!("{count} are too many to compare in one plot; at most {}", PALETTE.len()),
        ));
    }
    for (index, row) in comparison.rows.iter().enumerate() {
        if row.axis > 2 || row.abs_error_g.len() != count {
            return Err(Error::invalid(
                format!("comparison row {}", index + 1),
                format!(
                    "has axis {} and {} errors; expected an axis 0-2 and {count} errors",
                    row.axis,
                    row.abs_error_g.len()
                ),
            ));
        }
    }
    let positive = finite_range(
        comparison.rows.iter().flat_map(|r| r.abs_error_g.iter().map(|e| e.abs())).filter(|e| *e > 0.0),
    );
    let max = positive.map_or(0.0, |r| r.1);
    let top = if max > 0.0 { max * 1.12 } else { 1.0 };
    // Errors spanning more than two decades go on a logarithmic axis, so the small ones stay visible.
    let logarithmic = positive.is_some_and(|(lo, hi)| hi > 100.0 * lo);
    let bottom = if logarithmic { positive.map_or(0.0, |r| r.0) } else { 0.0 };
    render(size, "Absolute error after compensation", |root| {
        let entries: Vec<(String, RGBColor, Swatch)> = comparison
            .calibrations
            .iter()
            .enumerate()
            .map(|(i, name)| (shortened(name, 32), PALETTE[i], Swatch::Bar))
            .collect();
        let body = titled_with_legend(root, "Absolute error after compensation", &entries)?;
        let panels = body.split_evenly((1, 3));
        let metrics = FontMetrics::new();
        for axis in 0..3 {
            let rows: Vec<&ErrorRow> = comparison.rows.iter().filter(|r| r.axis == axis).collect();
            let groups = rows.len().max(1);
            let (y_axis, y_step) =
                if logarithmic { (log_axis((bottom, max)), 0.0) } else { super::rounded_axis((0.0, top), 6) };
            let floor = if logarithmic { y_axis.range().start } else { 0.0 };
            let ceiling = y_axis.range().end;
            let mut chart = ChartBuilder::on(&panels[axis])
                .margin(8)
                .margin_right(12)
                .caption(format!("input along {}", AXIS_NAMES[axis]), text(LABEL_SIZE))
                .x_label_area_size(62)
                .y_label_area_size(if axis == 0 { 70 } else { 52 })
                .build_cartesian_2d(-0.5..groups as f64 - 0.5, y_axis)?;
            let y_format = |v: &f64| if logarithmic { tick_label(*v, *v) } else { tick_label(*v, y_step) };
            let mut mesh = chart.configure_mesh();
            mesh.disable_x_mesh()
                .x_labels(0)
                .light_line_style(GRID.mix(0.5))
                .bold_line_style(GRID)
                .y_label_formatter(&y_format)
                .label_style(text(TICK_SIZE))
                .axis_desc_style(text(LABEL_SIZE))
                .x_desc("reference input (g)");
            if axis == 0 {
                mesh.y_desc(if logarithmic {
                    "absolute error (g, logarithmic)"
                } else {
                    "absolute error (g)"
                });
            }
            mesh.draw()?;
            let width = 0.8 / count as f64;
            for (group, row) in rows.iter().enumerate() {
                for (k, error) in row.abs_error_g.iter().enumerate() {
                    let error = error.abs();
                    if !error.is_finite() {
                        continue;
                    }
                    let x0 = group as f64 - 0.4 + width * k as f64;
                    chart.draw_series(std::iter::once(Rectangle::new(
                        [(x0, floor), (x0 + width * 0.9, error.clamp(floor, ceiling))],
                        PALETTE[k].filled(),
                    )))?;
                }
            }
            let style = text(TICK_SIZE).pos(Pos::new(HPos::Center, VPos::Top));
            // One row of labels, or two alternating rows when neighbours would touch.
            let placed: Vec<(String, i32, i32, i32)> = rows
                .iter()
                .enumerate()
                .map(|(group, row)| {
                    let label = format_tick(row.input_g, 1.0);
                    let (x, y) = chart.backend_coord(&(group as f64, floor));
                    let half = (metrics.plotters_text_width(&label, TICK_SIZE) / 2.0).ceil() as i32;
                    (label, x, y, half)
                })
                .collect();
            let crowded = placed.windows(2).any(|w| w[0].1 + w[0].3 + 3 >= w[1].1 - w[1].3);
            for (index, (label, x, y, _)) in placed.into_iter().enumerate() {
                let line = if crowded { (index % 2) as i32 } else { 0 };
                root.draw(&Text::new(label, (x, y + 5 + 16 * line), style.clone()))?;
            }
        }
        Ok(())
    })
}
