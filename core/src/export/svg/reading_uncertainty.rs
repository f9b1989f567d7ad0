//! The standard uncertainty of a compensated reading against the input, per axis (issue 9): from
//! the calibration's full covariance ([`crate::uncertainty::compensated_uncertainty`]), over the
//! calibrated range and past it, the extrapolation beyond the highest set point shaded.
//!
//! Drawn as plain SVG (lines and text), so it needs no font metrics.

use crate::error::{Error, Result};
use crate::uncertainty::compensated_uncertainty;
use crate::{AXIS_NAMES, SensorModel, Vec3};
use std::fmt::Write;

/// Points per curve.
const SAMPLES: usize = 121;
const COLORS: [&str; 3] = ["#1f77b4", "#d62728", "#2ca02c"];

/// u(a_axis) (g, k = 1) for inputs along each axis from `−extent` to `+extent` (g).
pub fn reading_uncertainty_curves(
    model: &SensorModel,
    covariance: &[Vec<f64>],
    extent: f64,
) -> Result<Vec<Vec<(f64, f64)>>> {
    if !(extent.is_finite() && extent > 0.0) {
        return Err(Error::invalid("extent", format!("must be a positive number of g, got {extent}")));
    }
    let mut curves = Vec::with_capacity(3);
    for axis in 0..3 {
        let mut curve = Vec::with_capacity(SAMPLES);
        for i in 0..SAMPLES {
            let t = -extent + 2.0 * extent * i as f64 / (SAMPLES - 1) as f64;
            let mut input: Vec3 = [0.0; 3];
            input[axis] = t;
            let u = compensated_uncertainty(model, covariance, input)?;
            curve.push((t, u[axis]));
        }
        curves.push(curve);
    }
    Ok(curves)
}

/// The plot: `range[axis]` is the highest calibrated input on that axis (g); the plot spans 1.5× the
/// largest and shades what lies beyond each axis' range. `note` is printed under the title (the
/// budget's scope).
pub fn reading_uncertainty_svg(
    model: &SensorModel,
    covariance: &[Vec<f64>],
    range: Vec3,
    note: &str,
    width: u32,
    height: u32,
) -> Result<String> {
    let top_range = range.iter().fold(0.0f64, |m, v| m.max(*v));
    let extent = if top_range > 0.0 { 1.5 * top_range } else { 1.5 };
    let curves = reading_uncertainty_curves(model, covariance, extent)?;
    if !curves.iter().flatten().all(|p| p.1.is_finite()) {
        return Err(Error::data("the reading-uncertainty plot has values that are not finite"));
    }
    let y_max = curves.iter().flatten().map(|p| p.1).fold(0.0f64, f64::max);
    let y_max = if y_max > 0.0 { y_max * 1.1 } else { 1.0 };
    // Scale the values to a readable unit (mg or µg).
    let (factor, unit) = if y_max >= 1e-3 { (1e3, "mg") } else { (1e6, "µg") };
    let (w, h) = (width.max(200) as f64, height.max(150) as f64);
    let (left, right, top, bottom) = (62.0, 12.0, 42.0, 40.0);
    let plot_w = w - left - right;
    let plot_h = h - top - bottom;
    let x = |v: f64| left + (v + extent) / (2.0 * extent) * plot_w;
    let y = |v: f64| top + plot_h - v / y_max * plot_h;
    let mut svg = String::new();
    let _ = write!(
        svg,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" \
         font-family=\"sans-serif\" font-size=\"11\">"
    );
    let _ = write!(svg, "<rect x=\"0\" y=\"0\" width=\"{w}\" height=\"{h}\" fill=\"white\"/>");
    let _ = write!(
        svg,
        "<text x=\"{left}\" y=\"16\" font-size=\"13\" font-weight=\"bold\">Standard uncertainty of a compensated \
         reading (k = 1), input along one axis</text>"
    );
    let _ = write!(
        svg,
        "<text x=\"{left}\" y=\"31\" fill=\"#555\">{}</text>",
        crate::export::escape::escape(note)
    );
    // Extrapolation: beyond the largest calibrated range.
    let edge = top_range.max(1e-9).min(extent);
    for (from, to) in [(-extent, -edge), (edge, extent)] {
        let _ = write!(
            svg,
            "<rect x=\"{:.1}\" y=\"{top}\" width=\"{:.1}\" height=\"{plot_h}\" fill=\"#eee\"/>",
            x(from),
            x(to) - x(from)
        );
    }
    let _ = write!(
        svg,
        "<text x=\"{:.1}\" y=\"{:.1}\" fill=\"#777\">extrapolated</text>",
        x(edge) + 4.0,
        top + 12.0
    );
    let _ = write!(
        svg,
        "<rect x=\"{left}\" y=\"{top}\" width=\"{plot_w}\" height=\"{plot_h}\" fill=\"none\" stroke=\"#333\"/>"
    );
    for i in 0..=4 {
        let value = y_max * i as f64 / 4.0;
        let _ = write!(
            svg,
            "<line x1=\"{left}\" x2=\"{:.1}\" y1=\"{:.1}\" y2=\"{:.1}\" stroke=\"#ddd\"/><text x=\"{:.1}\" y=\"{:.1}\" \
             text-anchor=\"end\">{:.3}</text>",
            left + plot_w,
            y(value),
            y(value),
            left - 4.0,
            y(value) + 4.0,
            value * factor
        );
    }
    for i in 0..=6 {
        let value = -extent + 2.0 * extent * i as f64 / 6.0;
        let _ = write!(
            svg,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{:.1}</text>",
            x(value),
            top + plot_h + 14.0,
            value
        );
    }
    super::axis_titles(
        &mut svg,
        [left, top, plot_w, plot_h],
        h,
        "input along the axis (g)",
        &format!("u ({unit})"),
    );
    for (axis, curve) in curves.iter().enumerate() {
        let points: Vec<String> = curve.iter().map(|&(t, u)| format!("{:.1},{:.1}", x(t), y(u))).collect();
        let _ = write!(
            svg,
            "<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"1.6\" points=\"{}\"/>",
            COLORS[axis],
            points.join(" ")
        );
        let _ = write!(
            svg,
            "<text x=\"{:.1}\" y=\"{:.1}\" fill=\"{}\">{} axis</text>",
            left + 8.0 + 60.0 * axis as f64,
            top + plot_h - 8.0,
            COLORS[axis],
            AXIS_NAMES[axis]
        );
    }
    svg.push_str("</svg>");
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curves_grow_away_from_zero_and_the_plot_marks_extrapolation() {
        let model =
            SensorModel::linear([2.5; 3], [[0.022, 0.0, 0.0], [0.0, 0.0436, 0.0], [0.0, 0.0, 0.0437]]);
        let mut covariance = vec![vec![0.0; 12]; 12];
        for c in 0..3 {
            covariance[4 * c][4 * c] = 1e-8;
            covariance[4 * c + 1 + c][4 * c + 1 + c] = 1e-10;
        }
        let curves = reading_uncertainty_curves(&model, &covariance, 45.0).unwrap();
        let middle = curves[0][SAMPLES / 2].1;
        // √(1e-8 + 45²·1e-10)/√1e-8 = 4.6.
        assert!(curves[0][0].1 > 4.5 * middle, "{} vs {middle}", curves[0][0].1);
        let svg = reading_uncertainty_svg(&model, &covariance, [30.0; 3], "type A <only>", 640, 300).unwrap();
        assert!(svg.contains("extrapolated") && svg.contains("&lt;only&gt;"));
        assert_eq!(svg.matches("<polyline").count(), 3);
        assert!(reading_uncertainty_svg(&model, &covariance[..3], [30.0; 3], "", 640, 300).is_err());
    }
}
