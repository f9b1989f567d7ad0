//! Plots of a fit: output against input per channel, and residuals per plateau.

use super::{
    AXIS_TEXT, Area, CHANNEL_COLORS, DrawResult, GRID, LABEL_SIZE, PlotSize, Swatch, TICK_SIZE, axis,
    draw_mesh, finite_range, padded, render, rounded_axis, scaled_unit, shortened, text, tick_label,
    titled_with_legend,
};
use crate::solve::{Calibration, PlateauResidual};
use crate::{AXIS_NAMES, Error, Plan, Plateau, Result, Vec3};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// One plateau as the fit plots see it.
struct FitPoint {
    /// Input along channel i's own axis at element i (g).
    own_input: Vec3,
    output: Vec3,
    residual: Vec3,
}

/// Pairs each plateau with its inputs and residual; residuals missing from `residuals` are computed
/// from the calibration's model with the per-element inputs.
fn fit_points(
    plan: &Plan,
    plateaus: &[Plateau],
    calibration: &Calibration,
    residuals: Option<&[PlateauResidual]>,
) -> Result<Vec<FitPoint>> {
    if plateaus.is_empty() {
        return Err(Error::data("there are no plateaus to plot"));
    }
    let mut points = Vec::with_capacity(plateaus.len());
    for (index, plateau) in plateaus.iter().enumerate() {
        let Some(_) = plan.positions.get(plateau.position) else {
            return Err(Error::invalid(
                format!("plateau {}", index + 1),
                format!(
                    "refers to position {}, but the plan has {} positions",
                    plateau.position + 1,
                    plan.positions.len()
                ),
            ));
        };
        let inputs = plan.plateau_inputs(plateau);
        let given = residuals.and_then(|all| all.iter().find(|r| r.plateau == index));
        let residual = match given {
            Some(r) => r.residual,
            None => {
                let predicted = calibration.model.output_per_element(&inputs);
                let mean = plateau.mean;
                [mean[0] - predicted[0], mean[1] - predicted[1], mean[2] - predicted[2]]
            }
        };
        points.push(FitPoint {
            own_input: [inputs[0][0], inputs[1][1], inputs[2][2]],
            output: plateau.mean,
            residual,
        });
    }
    let finite = points.iter().any(|p| {
        (0..3).any(|i| p.own_input[i].is_finite() && p.output[i].is_finite() && p.residual[i].is_finite())
    });
    if !finite {
        return Err(Error::data("no plateau has a finite mean to plot"));
    }
    Ok(points)
}

/// Output against input per channel, with the fitted response and the residuals below.
///
/// Each channel i is drawn against the specific force along its own axis at its own element. The line
/// is the own-axis response `U0ᵢ + kᵢᵢ·a (+ k2ᵢ·a²)`; cross-axis terms (≤ 1 g on a centrifuge or in a
/// tumble) move the points off it by `k_ij` at most, which the residual panels show in full. Residuals
/// come from `residuals` (a solver's [`PlateauResidual`]s) where given, else from the calibration's model.
pub fn output_vs_input(
    plan: &Plan,
    plateaus: &[Plateau],
    calibration: &Calibration,
    residuals: Option<&[PlateauResidual]>,
    size: PlotSize,
) -> Result<String> {
    let points = fit_points(plan, plateaus, calibration, residuals)?;
    let unit = calibration.output_unit.as_str();
    let residual_max = finite_range(points.iter().flat_map(|p| p.residual.iter().map(|r| r.abs())))
        .map(|(_, hi)| hi)
        .unwrap_or(0.0);
    let (residual_factor, residual_unit) = scaled_unit(residual_max, unit);
    let model = &calibration.model;
    let title = format!(
        "Output vs input — {} ({}, {})",
        shortened(&calibration.source, 48),
        calibration.method,
        calibration.model_kind().name()
    );
    let fit_label = if model.second_order.is_some() { "fit: U0 + k·a + k2·a²" } else { "fit: U0 + k·a" };
    render(size, &title, |root| {
        let body = titled_with_legend(
            root,
            &title,
            &[
                ("plateau mean".to_string(), AXIS_TEXT, Swatch::Dot),
                (fit_label.to_string(), AXIS_TEXT, Swatch::Line),
            ],
        )?;
        let body_height = body.dim_in_pixel().1;
        let (top, bottom) = body.split_vertically(body_height * 62 / 100);
        let tops = top.split_evenly((1, 3));
        let bottoms = bottom.split_evenly((1, 3));
        for channel in 0..3 {
            let color = CHANNEL_COLORS[channel];
            let xy: Vec<(f64, f64)> = points
                .iter()
                .map(|p| (p.own_input[channel], p.output[channel]))
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect();
            let Some(x_range) = finite_range(xy.iter().map(|p| p.0)) else { continue };
            let x_range = padded(x_range, 0.06);
            let line: Vec<(f64, f64)> = (0..=64)
                .map(|k| {
                    let a = x_range.0 + (x_range.1 - x_range.0) * f64::from(k) / 64.0;
                    let mut u = model.bias[channel] + model.matrix[channel][channel] * a;
                    if let Some(k2) = model.second_order {
                        u += k2[channel] * a * a;
                    }
                    (a, u)
                })
                .filter(|(_, u)| u.is_finite())
                .collect();
            let y_range = finite_range(xy.iter().chain(line.iter()).map(|p| p.1)).unwrap_or((0.0, 1.0));
            let y_range = padded(y_range, 0.06);
            let name = AXIS_NAMES[channel];
            draw_scatter_panel(
                &tops[channel],
                &format!("channel {name}"),
                x_range,
                y_range,
                &format!("input along {name} (g)"),
                &format!("output {name} ({unit})"),
                &xy,
                &line,
                color,
            )?;
            let residual_xy: Vec<(f64, f64)> = points
                .iter()
                .map(|p| (p.own_input[channel], p.residual[channel] * residual_factor))
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect();
            let bound = finite_range(residual_xy.iter().map(|p| p.1.abs())).map(|r| r.1).unwrap_or(0.0);
            let bound = if bound > 0.0 { bound * 1.15 } else { 1.0 };
            draw_residual_panel(
                &bottoms[channel],
                x_range,
                (-bound, bound),
                &format!("input along {name} (g)"),
                &format!("residual ({residual_unit})"),
                &residual_xy,
                color,
            )?;
        }
        Ok(())
    })
}

#[allow(clippy::too_many_arguments)]
fn draw_scatter_panel(
    area: &Area<'_>,
    caption: &str,
    x_range: (f64, f64),
    y_range: (f64, f64),
    x_desc: &str,
    y_desc: &str,
    points: &[(f64, f64)],
    line: &[(f64, f64)],
    color: RGBColor,
) -> DrawResult {
    let (x_axis, x_step) = axis(x_range, 6);
    let (y_axis, y_step) = axis(y_range, 6);
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .margin_right(14)
        .caption(caption, text(LABEL_SIZE))
        .x_label_area_size(40)
        .y_label_area_size(62)
        .build_cartesian_2d(x_axis, y_axis)?;
    draw_mesh(&mut chart, (x_step, y_step), Some(x_desc), y_desc)?;
    chart.draw_series(LineSeries::new(line.iter().copied(), AXIS_TEXT.stroke_width(1)))?;
    chart.draw_series(points.iter().map(|&p| Circle::new(p, 4, color.filled())))?;
    Ok(())
}

fn draw_residual_panel(
    area: &Area<'_>,
    x_range: (f64, f64),
    y_range: (f64, f64),
    x_desc: &str,
    y_desc: &str,
    points: &[(f64, f64)],
    color: RGBColor,
) -> DrawResult {
    let (x_axis, x_step) = axis(x_range, 6);
    let (y_axis, y_step) = axis(y_range, 5);
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .margin_right(14)
        .x_label_area_size(40)
        .y_label_area_size(62)
        .build_cartesian_2d(x_axis, y_axis)?;
    draw_mesh(&mut chart, (x_step, y_step), Some(x_desc), y_desc)?;
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(x_range.0, 0.0), (x_range.1, 0.0)],
        AXIS_TEXT.stroke_width(1),
    )))?;
    chart.draw_series(
        points.iter().map(|&(x, y)| PathElement::new(vec![(x, 0.0), (x, y)], color.mix(0.6).stroke_width(1))),
    )?;
    chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, color.filled())))?;
    Ok(())
}

/// The residual of every plateau per channel as bars, grouped by plan position.
///
/// When every residual carries a normalized value (residual over its standard deviation), those are
/// drawn in units of σ with ±3σ guides; otherwise the residuals are drawn in the output unit.
pub fn residual_per_plateau(
    plan: &Plan,
    plateaus: &[Plateau],
    residuals: &[PlateauResidual],
    output_unit: &str,
    size: PlotSize,
) -> Result<String> {
    let mut rows: Vec<(usize, Vec3)> = Vec::with_capacity(residuals.len());
    let normalized = !residuals.is_empty()
        && residuals.iter().all(|r| r.normalized.is_some_and(|n| n.iter().all(|v| v.is_finite())));
    for residual in residuals {
        let Some(plateau) = plateaus.get(residual.plateau) else {
            return Err(Error::invalid(
                "residuals",
                format!("refer to plateau {}, but there are {}", residual.plateau + 1, plateaus.len()),
            ));
        };
        let values = match (normalized, residual.normalized) {
            (true, Some(n)) => n,
            _ => residual.residual,
        };
        rows.push((plateau.position, values));
    }
    if rows.is_empty() {
        return Err(Error::data("there are no residuals to plot"));
    }
    let max_abs = finite_range(rows.iter().flat_map(|r| r.1.iter().map(|v| v.abs()))).map_or(0.0, |r| r.1);
    let (factor, unit) = if normalized { (1.0, "σ".to_string()) } else { scaled_unit(max_abs, output_unit) };
    let bound = if max_abs * factor > 0.0 { max_abs * factor * 1.12 } else { 1.0 };
    let bound = if normalized { bound.max(3.5) } else { bound };
    let count = rows.len();
    let title = format!("Residual per plateau — {}", shortened(&plan.name, 40));
    let y_desc =
        if normalized { "normalized residual (σ)".to_string() } else { format!("residual ({unit})") };
    render(size, &title, |root| {
        let entries: Vec<(String, RGBColor, Swatch)> =
            (0..3).map(|i| (format!("channel {}", AXIS_NAMES[i]), CHANNEL_COLORS[i], Swatch::Bar)).collect();
        let body = titled_with_legend(root, &title, &entries)?;
        let (y_axis, y_step) = rounded_axis((-bound, bound), 8);
        let std::ops::Range { start: y_low, end: y_high } = plotters::coord::ranged1d::Ranged::range(&y_axis);
        let mut chart = ChartBuilder::on(&body)
            .margin(10)
            .margin_right(20)
            .x_label_area_size(56)
            .y_label_area_size(70)
            .build_cartesian_2d(-0.5..count as f64 - 0.5, y_axis)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(0)
            .light_line_style(GRID.mix(0.5))
            .bold_line_style(GRID)
            .y_label_formatter(&|v| tick_label(*v, y_step))
            .label_style(text(TICK_SIZE))
            .axis_desc_style(text(LABEL_SIZE))
            .x_desc("plateau, grouped by plan position (steps in plan order)")
            .y_desc(y_desc.as_str())
            .draw()?;
        // Separators and labels per run of plateaus in the same position.
        let mut groups: Vec<(usize, usize, usize)> = Vec::new();
        for (k, &(position, _)) in rows.iter().enumerate() {
            match groups.last_mut() {
                Some(last) if last.0 == position => last.2 = k,
                _ => groups.push((position, k, k)),
            }
        }
        for &(_, first, _) in groups.iter().skip(1) {
            let x = first as f64 - 0.5;
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x, y_low), (x, y_high)],
                GRID.stroke_width(1),
            )))?;
        }
        if normalized {
            for level in [-3.0, 3.0] {
                chart.draw_series(DashedLineSeries::new(
                    vec![(-0.5, level), (count as f64 - 0.5, level)],
                    6,
                    4,
                    AXIS_TEXT.mix(0.6).stroke_width(1),
                ))?;
            }
        }
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(-0.5, 0.0), (count as f64 - 0.5, 0.0)],
            AXIS_TEXT.stroke_width(1),
        )))?;
        let bar = 0.8 / 3.0;
        for (k, (_, values)) in rows.iter().enumerate() {
            for (channel, value) in values.iter().enumerate() {
                let value = value * factor;
                if !value.is_finite() {
                    continue;
                }
                let x0 = k as f64 - 0.4 + bar * channel as f64;
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(x0, 0.0), (x0 + bar * 0.9, value.clamp(y_low, y_high))],
                    CHANNEL_COLORS[channel].filled(),
                )))?;
            }
        }
        // Position labels below the axis, thinned when they would collide.
        let metrics = super::backend::FontMetrics::new();
        let style = text(TICK_SIZE).pos(Pos::new(HPos::Center, VPos::Top));
        let mut right_edge = i32::MIN;
        for &(position, first, last) in &groups {
            let label = plan.positions.get(position).map_or("?", |p| p.label.as_str());
            let label = shortened(label, 12);
            let centre = (first + last) as f64 / 2.0;
            let (x, y) = chart.backend_coord(&(centre, y_low));
            let half = (metrics.plotters_text_width(&label, TICK_SIZE) / 2.0).ceil() as i32;
            if x - half <= right_edge + 4 {
                continue;
            }
            root.draw(&Text::new(label, (x, y + 6), style.clone()))?;
            right_edge = x + half;
        }
        Ok(())
    })
}
