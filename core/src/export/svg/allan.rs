//! The Allan deviation on log-log axes: per channel the points with their 95 % intervals, the fitted
//! asymptotes (white `N/√τ`, the floor `0.664·B`, random walk `K·√(τ/3)`) dashed, and their sum.
//!
//! Drawn as plain SVG (lines and text), so it needs no font metrics.

use crate::error::{Error, Result};
use crate::export::escape::escape;
use crate::noise::NamedNoise;
use crate::noise::terms::BIAS_INSTABILITY_FACTOR;
use std::fmt::Write;

const COLORS: [&str; 3] = ["#1f77b4", "#d62728", "#2ca02c"];

/// The plot of `channels` (one unit); an error when there is nothing finite and positive to draw.
pub fn allan_svg(channels: &[&NamedNoise], title: &str, width: u32, height: u32) -> Result<String> {
    let mut taus = Vec::new();
    let mut values = Vec::new();
    for channel in channels {
        for p in &channel.noise.allan.points {
            if p.adev > 0.0 {
                taus.push(p.tau_s);
                values.push(p.adev);
                if p.adev_low > 0.0 {
                    values.push(p.adev_low);
                }
                if p.adev_high < f64::MAX {
                    values.push(p.adev_high);
                }
            }
        }
    }
    let range = |v: &[f64]| {
        let lo = v.iter().copied().filter(|x| x.is_finite() && *x > 0.0).fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().filter(|x| x.is_finite() && *x > 0.0).fold(0.0f64, f64::max);
        (lo.is_finite() && hi > 0.0).then_some((lo.log10().floor(), hi.log10().ceil()))
    };
    let (Some((x_lo, x_hi)), Some((y_lo, y_hi))) = (range(&taus), range(&values)) else {
        return Err(Error::data("the Allan deviation has no positive value to plot"));
    };
    let (x_hi, y_hi) = (x_hi.max(x_lo + 1.0), y_hi.max(y_lo + 1.0));
    let unit = channels.first().map_or("", |c| c.unit.as_str());
    let (w, h) = (f64::from(width.max(240)), f64::from(height.max(180)));
    let (left, right, top, bottom) = (64.0, 12.0, 30.0, 40.0);
    let (plot_w, plot_h) = (w - left - right, h - top - bottom);
    let x = |tau: f64| left + (tau.log10() - x_lo) / (x_hi - x_lo) * plot_w;
    let y = |v: f64| top + plot_h - (v.max(1e-300).log10() - y_lo) / (y_hi - y_lo) * plot_h;
    let clip_y = |v: f64| y(v).clamp(top, top + plot_h);
    let mut svg = String::new();
    let _ = write!(
        svg,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" \
         font-family=\"sans-serif\" font-size=\"11\" role=\"img\"><title>{}</title>",
        escape(title)
    );
    let _ = write!(svg, "<rect x=\"0\" y=\"0\" width=\"{w}\" height=\"{h}\" fill=\"white\"/>");
    let _ = write!(
        svg,
        "<text x=\"{left}\" y=\"18\" font-size=\"13\" font-weight=\"bold\">{}</text>",
        escape(title)
    );
    for decade in (x_lo as i32)..=(x_hi as i32) {
        let px = x(10f64.powi(decade));
        let _ = write!(
            svg,
            "<line x1=\"{px:.1}\" x2=\"{px:.1}\" y1=\"{top}\" y2=\"{:.1}\" stroke=\"#ddd\"/><text x=\"{px:.1}\" \
             y=\"{:.1}\" text-anchor=\"middle\">1e{decade}</text>",
            top + plot_h,
            top + plot_h + 14.0
        );
    }
    for decade in (y_lo as i32)..=(y_hi as i32) {
        let py = y(10f64.powi(decade));
        let _ = write!(
            svg,
            "<line x1=\"{left}\" x2=\"{:.1}\" y1=\"{py:.1}\" y2=\"{py:.1}\" stroke=\"#ddd\"/><text x=\"{:.1}\" \
             y=\"{:.1}\" text-anchor=\"end\">1e{decade}</text>",
            left + plot_w,
            left - 4.0,
            py + 4.0
        );
    }
    let _ = write!(
        svg,
        "<rect x=\"{left}\" y=\"{top}\" width=\"{plot_w}\" height=\"{plot_h}\" fill=\"none\" stroke=\"#333\"/>"
    );
    super::axis_titles(
        &mut svg,
        [left, top, plot_w, plot_h],
        h,
        "τ (s)",
        &format!("Allan deviation ({})", escape(unit)),
    );
    let tau_range = (10f64.powf(x_lo), 10f64.powf(x_hi));
    let curve = |f: &dyn Fn(f64) -> f64| -> String {
        (0..=60)
            .map(|i| {
                let tau = tau_range.0 * (tau_range.1 / tau_range.0).powf(f64::from(i) / 60.0);
                format!("{:.1},{:.1}", x(tau), clip_y(f(tau)))
            })
            .collect::<Vec<_>>()
            .join(" ")
    };
    for (index, channel) in channels.iter().enumerate() {
        let color = COLORS[index % COLORS.len()];
        let terms = &channel.noise.terms;
        let dashed = |points: String| {
            format!(
                "<polyline fill=\"none\" stroke=\"{color}\" stroke-width=\"1\" stroke-dasharray=\"4 3\" \
                 opacity=\"0.8\" points=\"{points}\"/>"
            )
        };
        if let Some(n) = &terms.velocity_random_walk {
            svg.push_str(&dashed(curve(&|tau| n.value / tau.sqrt())));
        }
        if let Some(k) = &terms.rate_random_walk {
            svg.push_str(&dashed(curve(&|tau| k.value * (tau / 3.0).sqrt())));
        }
        if let Some(b) = &terms.bias_instability {
            svg.push_str(&dashed(curve(&|_| b.value * BIAS_INSTABILITY_FACTOR)));
        }
        if terms.fit_dof > 0 {
            let _ = write!(
                svg,
                "<polyline fill=\"none\" stroke=\"{color}\" stroke-width=\"1\" opacity=\"0.5\" points=\"{}\"/>",
                curve(&|tau| terms.fitted_adev(tau))
            );
        }
        let points: Vec<_> = channel.noise.allan.points.iter().filter(|p| p.adev > 0.0).collect();
        for p in &points {
            let px = x(p.tau_s);
            let _ = write!(
                svg,
                "<line x1=\"{px:.1}\" x2=\"{px:.1}\" y1=\"{:.1}\" y2=\"{:.1}\" stroke=\"{color}\"/>\
                 <circle cx=\"{px:.1}\" cy=\"{:.1}\" r=\"2.5\" fill=\"{color}\"/>",
                clip_y(p.adev_low),
                clip_y(p.adev_high),
                clip_y(p.adev)
            );
        }
        let line: Vec<String> =
            points.iter().map(|p| format!("{:.1},{:.1}", x(p.tau_s), clip_y(p.adev))).collect();
        let _ = write!(
            svg,
            "<polyline fill=\"none\" stroke=\"{color}\" stroke-width=\"1.6\" points=\"{}\"/>",
            line.join(" ")
        );
        let _ = write!(
            svg,
            "<text x=\"{:.1}\" y=\"{:.1}\" fill=\"{color}\">{}</text>",
            left + 8.0 + 56.0 * index as f64,
            top + 14.0,
            escape(&channel.name)
        );
    }
    let _ = write!(
        svg,
        "<text x=\"{:.1}\" y=\"{:.1}\" fill=\"#555\" text-anchor=\"end\">bars: 95 % intervals; dashed: \
         fitted N, B, K</text>",
        left + plot_w - 6.0,
        top + plot_h - 8.0
    );
    svg.push_str("</svg>");
    Ok(svg)
}
