//! The thermal model's parameters against temperature (issue 19): one row of panels per parameter
//! group (the bias and the scale factors always, the cross-couplings and second-order terms when
//! their degree is above 0), one panel per output axis, each parameter's polynomial over the
//! calibrated range with its ±2u band from the thermal fit's covariance
//! ([`ThermalModel::parameter_at`]), the data's temperatures marked and `T_ref` dashed.

use super::{
    Area, DrawResult, LABEL_SIZE, PALETTE, PlotSize, Swatch, TICK_SIZE, axis, draw_mesh, finite_range,
    padded, render, scaled_unit, shortened, text, titled_with_legend,
};
use crate::solve::thermal::ThermalModel;
use crate::{Error, Result};
use plotters::prelude::*;

/// Points per curve.
const SAMPLES: usize = 81;

/// One parameter's curve: its name, its regressor (see [`ThermalModel::polynomial`]) and
/// `(T, value, u)` over the calibrated range.
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalCurve {
    pub name: String,
    pub regressor: usize,
    pub points: Vec<(f64, f64, f64)>,
}

/// One row of the plot: a parameter group, its unit, and per output axis the curves of its panel.
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalRow {
    pub group: &'static str,
    pub unit: String,
    pub degree: usize,
    pub panels: [Vec<ThermalCurve>; 3],
}

/// The rows the plot draws (see the module documentation), `output_unit` the calibration's.
pub fn thermal_rows(thermal: &ThermalModel, output_unit: &str) -> Vec<ThermalRow> {
    let (low, high) = thermal.range_c;
    let span = if high > low { high - low } else { 1.0 };
    let temperatures: Vec<f64> = (0..SAMPLES).map(|i| low + span * i as f64 / (SAMPLES - 1) as f64).collect();
    let quadratic = thermal.model == crate::calibration::ModelKind::Quadratic;
    let curve = |channel: usize, regressor: usize| -> Option<ThermalCurve> {
        let names = crate::solve::lsq::channel_parameter_names(channel, thermal.model);
        let points = temperatures
            .iter()
            .map(|&t| thermal.parameter_at(channel, regressor, t).map(|(v, u)| (t, v, u)))
            .collect::<Option<Vec<_>>>()?;
        Some(ThermalCurve { name: names.get(regressor)?.clone(), regressor, points })
    };
    let mut rows = Vec::new();
    let groups: [(usize, &str, String); 4] = [
        (0, "bias", output_unit.to_string()),
        (1, "scale factors", format!("{output_unit}/g")),
        (2, "cross-couplings", format!("{output_unit}/g")),
        (3, "second-order terms", format!("{output_unit}/g²")),
    ];
    for (group, name, unit) in groups {
        let degree = thermal.degrees[group];
        let shown = match group {
            0 | 1 => true,
            2 => degree > 0,
            _ => quadratic && degree > 0,
        };
        if !shown {
            continue;
        }
        let panels = [0, 1, 2].map(|c| {
            let regressors: Vec<usize> = match group {
                0 => vec![0],
                1 => vec![c + 1],
                2 => (1..=3).filter(|r| *r != c + 1).collect(),
                _ => vec![4],
            };
            regressors.into_iter().filter_map(|r| curve(c, r)).collect()
        });
        rows.push(ThermalRow { group: name, unit, degree, panels });
    }
    rows
}

/// The plot's height for `rows` rows at `size.width`: the title, the legend and 230 px a row.
pub fn thermal_height(rows: usize) -> u32 {
    70 + 230 * rows.max(1) as u32
}

/// The plot of `thermal` (`size.height` is replaced by [`thermal_height`] of its rows).
pub fn thermal_plot(thermal: &ThermalModel, output_unit: &str, size: PlotSize) -> Result<String> {
    let rows = thermal_rows(thermal, output_unit);
    if rows.is_empty() || rows.iter().any(|r| r.panels.iter().any(Vec::is_empty)) {
        return Err(Error::data("the thermal model has no parameter to plot"));
    }
    let values = rows.iter().flat_map(|r| r.panels.iter().flatten()).flat_map(|c| &c.points);
    if !values.clone().all(|p| p.0.is_finite() && p.1.is_finite() && p.2.is_finite()) {
        return Err(Error::data("the thermal plot has values that are not finite"));
    }
    let size = PlotSize { height: thermal_height(rows.len()), ..size };
    let title = format!(
        "Parameters against temperature (T_ref {} °C)",
        crate::session::trimmed(thermal.reference_c, 2)
    );
    render(size, &title, |root| {
        let entries = vec![
            ("value".to_string(), PALETTE[0], Swatch::Line),
            ("± 2u (thermal fit)".to_string(), PALETTE[0], Swatch::Band),
            ("data's temperatures".to_string(), PALETTE[6], Swatch::Dot),
        ];
        let body = titled_with_legend(root, &title, &entries)?;
        let areas = body.split_evenly((rows.len(), 3));
        for (r, row) in rows.iter().enumerate() {
            for (c, curves) in row.panels.iter().enumerate() {
                let last = r + 1 == rows.len();
                panel(&areas[3 * r + c], thermal, row, curves, c, last)?;
            }
        }
        Ok(())
    })
}

fn panel(
    area: &Area<'_>,
    thermal: &ThermalModel,
    row: &ThermalRow,
    curves: &[ThermalCurve],
    channel: usize,
    last: bool,
) -> DrawResult {
    let (low, high) = thermal.range_c;
    let x_range = if high > low { padded((low, high), 0.03) } else { padded((low, high), 0.5) };
    let raw =
        finite_range(curves.iter().flat_map(|c| &c.points).flat_map(|p| [p.1 - 2.0 * p.2, p.1 + 2.0 * p.2]))
            .unwrap_or((-1.0, 1.0));
    let raw = padded(raw, 0.08);
    // A unit prefix for small values (V → mV); a parameter near a large constant keeps its unit.
    let (factor, unit) = prefixed(raw.0.abs().max(raw.1.abs()), &row.unit);
    let y_range = (raw.0 * factor, raw.1 * factor);
    let (x_axis, x_step) = axis(x_range, 8);
    let (y_axis, y_step) = axis(y_range, 5);
    let names: Vec<&str> = curves.iter().map(|c| c.name.as_str()).collect();
    let caption = format!("{} (degree {}): {}", row.group, row.degree, names.join(", "));
    let mut chart = ChartBuilder::on(area)
        .margin(6)
        .margin_right(12)
        .caption(shortened(&caption, 44), text(LABEL_SIZE * 0.9))
        .x_label_area_size(if last { 40 } else { 24 })
        .y_label_area_size(70)
        .build_cartesian_2d(x_axis, y_axis)?;
    let y_desc = if channel == 0 { shortened(&unit, 16) } else { String::new() };
    let x_desc = last.then_some("temperature (°C)");
    draw_mesh(&mut chart, (x_step, y_step), x_desc, &y_desc)?;
    // T_ref, dashed.
    let reference = thermal.reference_c;
    if reference >= x_range.0 && reference <= x_range.1 {
        chart.draw_series(DashedLineSeries::new(
            [(reference, y_range.0), (reference, y_range.1)],
            4,
            3,
            PALETTE[6].mix(0.7).stroke_width(1),
        ))?;
    }
    for (index, curve) in curves.iter().enumerate() {
        let color = if curves.len() > 1 { PALETTE[index * 2 + 1] } else { PALETTE[0] };
        let mut band: Vec<(f64, f64)> =
            curve.points.iter().map(|p| (p.0, (p.1 + 2.0 * p.2) * factor)).collect();
        band.extend(curve.points.iter().rev().map(|p| (p.0, (p.1 - 2.0 * p.2) * factor)));
        chart.draw_series(std::iter::once(Polygon::new(band, color.mix(0.2).filled())))?;
        chart.draw_series(LineSeries::new(
            curve.points.iter().map(|p| (p.0, p.1 * factor)),
            color.stroke_width(2),
        ))?;
        let marks = thermal
            .temperatures_c
            .iter()
            .filter_map(|&t| thermal.parameter_at(channel, curve.regressor, t).map(|(v, _)| (t, v * factor)));
        chart.draw_series(marks.map(|p| Circle::new(p, 3, PALETTE[6].filled())))?;
        // Two parameters share a cross-coupling panel: each named in its colour at its first point.
        if curves.len() > 1
            && let Some(first) = curve.points.first()
        {
            let style = text(TICK_SIZE).color(&color);
            chart.draw_series(std::iter::once(Text::new(
                curve.name.clone(),
                (first.0, first.1 * factor),
                style,
            )))?;
        }
    }
    Ok(())
}

/// [`scaled_unit`] of a unit such as `V/g`: the prefix on its numerator (`mV/g`) when that takes one.
fn prefixed(max_abs: f64, unit: &str) -> (f64, String) {
    match unit.split_once('/') {
        Some((numerator, rest)) => {
            let (factor, scaled) = scaled_unit(max_abs, numerator);
            if scaled.starts_with('×') {
                scaled_unit(max_abs, unit)
            } else {
                (factor, format!("{scaled}/{rest}"))
            }
        }
        None => scaled_unit(max_abs, unit),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bias and scale-factor rows always; a cross-coupling row, two parameters a panel each
    /// named, once their degree is above 0; values at T_ref are the degree-0 coefficients.
    #[test]
    fn rows_follow_the_degrees() {
        let mut model = crate::solve::thermal::example_model();
        let rows = thermal_rows(&model, "V");
        assert_eq!(rows.iter().map(|r| r.group).collect::<Vec<_>>(), ["bias", "scale factors"]);
        assert_eq!(rows[1].unit, "V/g");
        let at_reference = rows[0].panels[2][0].points.iter().find(|p| p.0 == 25.0).unwrap();
        assert_eq!((at_reference.1, at_reference.2), (2.5, 1e-5));
        model.degrees[2] = 1;
        for (c, channel) in model.channels.iter_mut().enumerate() {
            for r in (1..=3).filter(|r| *r != c + 1) {
                channel.terms.push((r, 1));
                channel.values.push(2e-6);
            }
            let n = channel.terms.len();
            channel.covariance.iter_mut().for_each(|row| row.resize(n, 0.0));
            channel.covariance.resize(n, vec![0.0; n]);
            for k in 5..n {
                channel.covariance[k][k] = 1e-16;
            }
        }
        let rows = thermal_rows(&model, "V");
        assert_eq!(rows.len(), 3);
        let names: Vec<&str> = rows[2].panels[0].iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["k_yx", "k_zx"]);
        let svg = thermal_plot(&model, "V", PlotSize { width: 960, height: 400 }).unwrap();
        assert!(svg.contains("k_yx") && svg.contains("cross-couplings (degree 1)") && !svg.contains("NaN"));
        assert!(svg.contains(&format!("height=\"{}\"", thermal_height(3))));
    }
}
