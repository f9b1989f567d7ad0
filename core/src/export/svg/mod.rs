//! Plots as SVG strings, drawn with plotters.
//!
//! Every plot is a function from plain values to `Result<String>`: the same input gives the same bytes,
//! no NaN or infinity reaches the file, and input with nothing to draw gives an [`Error`]. Text is laid
//! out with the advance widths of an embedded DejaVu Sans subset (see [`backend`]), so the plots render
//! on wasm32 in a Web Worker, where plotters' own text measurement would need the DOM.
//!
//! - [`output_vs_input`]: each channel's plateau means against the input along its own axis, with the
//!   fitted response and the residuals.
//! - [`residual_per_plateau`]: the residual of every plateau per channel, normalized when possible.
//! - [`envelope`]: the raw channels' min/max envelope with the detected plateaus shaded and labelled.
//! - [`raw_vs_compensated`]: raw output and compensated acceleration over time (the paper's Fig. 4).
//! - [`error_comparison`]: absolute error per input for several calibrations as grouped bars (the
//!   paper's Table 4), on a logarithmic axis when the errors span more than two decades.
//! - [`orientation_plot`]: the gravity directions of a free session on two equal-area discs.
//! - [`thermal::thermal_plot`]: a thermal model's parameters against temperature with their ±2u bands.
//!
//! The inputs are small structs of plain arrays; [`EnvelopeTrace::from_detection`],
//! [`ErrorComparison::from_evaluation`] and [`TimeSeries::from_block`] make them from the core's
//! detection, evaluation and sample blocks. Axes tick on 1-2-5 steps over their whole range, labels that
//! would collide are staggered or thinned using the measured text widths, and every document carries
//! `role="img"` and a `<title>`.

mod adapters;
pub mod allan;
pub mod backend;
mod comparison;
pub mod drift;
mod envelope;
mod fit;
mod orientation;
pub mod reading_uncertainty;
pub mod thermal;
mod time_series;

pub use adapters::gravity_directions;
pub use comparison::{ErrorComparison, ErrorRow, error_comparison};
pub use envelope::{EnvelopeTrace, PlateauMark, envelope};
pub use fit::{output_vs_input, residual_per_plateau};
pub use orientation::orientation_plot;
pub use time_series::{TimeSeries, raw_vs_compensated};

use crate::export::escape::escape;
use crate::{Error, Result};
use backend::{FontMetrics, MeasuredSvg};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::prelude::*;

/// Size of a plot in pixels (the SVG's width and height).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlotSize {
    pub width: u32,
    pub height: u32,
}

impl Default for PlotSize {
    fn default() -> PlotSize {
        PlotSize { width: 960, height: 640 }
    }
}

impl PlotSize {
    /// Refuses sizes too small to hold axes or too large to be sensible.
    fn checked(self) -> Result<PlotSize> {
        if !(320..=8000).contains(&self.width) || !(240..=8000).contains(&self.height) {
            return Err(Error::invalid(
                "plot size",
                format!("{}×{} px is outside 320×240 to 8000×8000", self.width, self.height),
            ));
        }
        Ok(self)
    }
}

/// Font families written into the SVG; the first is the embedded font the layout is measured with.
pub(crate) const FONT_FAMILY: &str = "DejaVu Sans, Verdana, Arial, sans-serif";

/// Okabe-Ito colours: distinguishable with the common colour-vision deficiencies.
pub(crate) const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(120, 120, 120),
];

/// Colour of channel x, y, z.
pub(crate) const CHANNEL_COLORS: [RGBColor; 3] = [PALETTE[0], PALETTE[1], PALETTE[2]];

pub(crate) const GRID: RGBColor = RGBColor(225, 225, 225);
pub(crate) const AXIS_TEXT: RGBColor = RGBColor(40, 40, 40);

/// Nominal plotters text sizes (the SVG font size is this / 1.24).
pub(crate) const TITLE_SIZE: f64 = 17.0 * 1.24;
pub(crate) const LABEL_SIZE: f64 = 13.5 * 1.24;
pub(crate) const TICK_SIZE: f64 = 12.0 * 1.24;

pub(crate) type Area<'a> = DrawingArea<MeasuredSvg<'a>, Shift>;

/// The titles of a hand-drawn plot's axes: `x` under the plot area, `y` turned along its left side.
/// Both are written as given (escape user text first).
pub(crate) fn axis_titles(svg: &mut String, area: [f64; 4], height: f64, x: &str, y: &str) {
    use std::fmt::Write as _;
    let [left, top, width, plot_height] = area;
    let _ = write!(
        svg,
        "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{x}</text>\
         <text transform=\"translate(14 {:.1}) rotate(-90)\" text-anchor=\"middle\">{y}</text>",
        left + width / 2.0,
        height - 6.0,
        top + plot_height / 2.0
    );
}

pub(crate) type DrawResult = std::result::Result<(), DrawingAreaErrorKind<std::io::Error>>;

pub(crate) fn text(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT_FAMILY, size).into_font()).color(&AXIS_TEXT)
}

/// Draws into a fresh SVG document of `size` and returns its text.
///
/// plotters writes coordinates as integers, so a NaN can only reach the file through a style value;
/// all of those are constants here.
///
/// The document gets `role="img"` and a `<title>` with `title`, which screen readers announce and
/// browsers show as a tooltip.
pub(crate) fn render(
    size: PlotSize,
    title: &str,
    draw: impl FnOnce(&Area<'_>) -> DrawResult,
) -> Result<String> {
    let size = size.checked()?;
    let mut buffer = String::new();
    {
        let root = MeasuredSvg::new(&mut buffer, (size.width, size.height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        draw(&root).map_err(draw_error)?;
        root.present().map_err(draw_error)?;
    }
    // The opening tag ends at the first '>' (an ASCII byte, so the split is on a character boundary).
    let opening = buffer.find('>').and_then(|end| Some((buffer.get(5..=end)?, buffer.get(end + 1..)?)));
    match opening {
        Some((attributes, rest)) if buffer.starts_with("<svg ") => {
            Ok(format!("<svg role=\"img\" {attributes}<title>{}</title>{rest}", escape(title)))
        }
        _ => Ok(buffer),
    }
}

fn draw_error(error: DrawingAreaErrorKind<std::io::Error>) -> Error {
    Error::data(format!("could not draw the plot: {error}"))
}

/// An axis over `range` with at most about `max_ticks` labelled ticks on a 1-2-5 step, and lighter
/// grid lines between them. Returns the axis and its tick step (for [`tick_label`]).
///
/// plotters chooses its own ticks for plain `f64` ranges and sometimes drops the last one; giving the
/// ticks makes every axis show its full range.
pub(crate) fn axis(range: (f64, f64), max_ticks: usize) -> (Ticked, f64) {
    let (lo, hi) = range;
    let span = hi - lo;
    let raw = span / max_ticks.max(1) as f64;
    let magnitude = 10f64.powf(raw.log10().floor());
    let (multiple, step) = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| (m, m * magnitude))
        .find(|&(_, step)| step >= raw)
        .unwrap_or((10.0, 10.0 * magnitude));
    let light_step = if multiple == 2.0 { step / 4.0 } else { step / 5.0 };
    let points = |step: f64| -> Vec<f64> {
        if !(step.is_finite() && step > 0.0) {
            return Vec::new();
        }
        let first = (lo / step).ceil() as i64;
        let last = (hi / step).floor() as i64;
        if last < first || last - first > 1000 {
            return Vec::new();
        }
        (first..=last).map(|k| k as f64 * step).collect()
    };
    let bold = points(step);
    let light = points(light_step);
    (Ticked { lo, hi, log: false, bold, light }, step)
}

/// As [`axis`], with the ends moved out to whole ticks (for bars, whose top tick should be labelled).
pub(crate) fn rounded_axis(range: (f64, f64), max_ticks: usize) -> (Ticked, f64) {
    let (_, step) = axis(range, max_ticks);
    let lo = (range.0 / step).floor() * step;
    let hi = (range.1 / step).ceil() * step;
    if lo.is_finite() && hi.is_finite() && hi > lo {
        axis((lo, hi), max_ticks)
    } else {
        axis(range, max_ticks)
    }
}

/// A logarithmic axis from the power of ten below `range.0` to the one above `range.1` (both > 0),
/// with a tick at every power of ten.
pub(crate) fn log_axis(range: (f64, f64)) -> Ticked {
    // Half the smallest value, so that a bar at a power of ten still shows.
    let low = (range.0 / 2.0).max(1e-300).log10().floor().clamp(-300.0, 300.0) as i32;
    let high = (range.1.max(1e-300).log10().ceil().clamp(-300.0, 300.0) as i32).max(low + 1);
    let bold: Vec<f64> = (low..=high).map(|e| 10f64.powi(e)).collect();
    let light: Vec<f64> =
        (low..high).flat_map(|e| (2..10).map(move |m| f64::from(m) * 10f64.powi(e))).collect();
    Ticked { lo: 10f64.powi(low), hi: 10f64.powi(high), log: true, bold, light }
}

/// A linear `f64` axis with given ticks (plotters' own `f64` axis picks its ticks itself).
#[derive(Debug, Clone)]
pub(crate) struct Ticked {
    lo: f64,
    hi: f64,
    log: bool,
    bold: Vec<f64>,
    light: Vec<f64>,
}

impl Ticked {
    /// The same axis with grid lines at the labelled ticks only.
    pub(crate) fn without_light_lines(mut self) -> Ticked {
        self.light.clear();
        self
    }

    #[cfg(test)]
    fn bold_points(&self) -> &[f64] {
        &self.bold
    }
}

impl Ranged for Ticked {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let (lo, hi, value) = if self.log {
            // Zero and negative values sit at the bottom of a logarithmic axis.
            (self.lo.log10(), self.hi.log10(), value.max(self.lo).log10())
        } else {
            (self.lo, self.hi, *value)
        };
        let span = hi - lo;
        let pixels = f64::from(limit.1) - f64::from(limit.0);
        if span.is_nan() || span <= 0.0 || pixels == 0.0 {
            return limit.1;
        }
        let offset = (value - lo) / span * pixels;
        // `as` saturates, so a far-off value lands outside the plot, never wraps.
        limit.0.saturating_add((offset + 1e-3).floor() as i32)
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() { self.light.clone() } else { self.bold.clone() }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// Label of a tick on an axis with tick step `step`: as many decimals as the step needs.
pub(crate) fn tick_label(value: f64, step: f64) -> String {
    if !(value.is_finite() && step.is_finite() && step > 0.0) {
        return String::new();
    }
    if value != 0.0 && (value.abs() >= 1e6 || value.abs() < 1e-4) {
        return minus(format!("{value:.1e}"));
    }
    let decimals = (-(step.log10().floor())).clamp(0.0, 12.0) as usize;
    let text = format!("{value:.decimals$}");
    if text.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        // Zero: "0.0" among "0.1", "0.2"; plain "0" among powers of ten.
        return if step < 1e-4 { "0".to_string() } else { text.trim_start_matches('-').to_string() };
    }
    minus(text)
}

fn minus(text: String) -> String {
    match text.strip_prefix('-') {
        Some(rest) => format!("−{rest}"),
        None => text,
    }
}

/// Smallest and largest finite value, or `None` when there is none.
pub(crate) fn finite_range(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values.into_iter().filter(|v| v.is_finite()).fold(None, |range, v| match range {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

/// Widens `(lo, hi)` by `fraction` of its span on each side; a zero span gets a visible one.
pub(crate) fn padded(range: (f64, f64), fraction: f64) -> (f64, f64) {
    let (lo, hi) = range;
    let span = hi - lo;
    let span = if span > 0.0 && span.is_finite() {
        span
    } else {
        let scale = lo.abs().max(hi.abs());
        if scale > 0.0 && scale.is_finite() { scale * 0.1 } else { 1.0 }
    };
    let pad = span * fraction;
    let (lo, hi) = if hi > lo { (lo - pad, hi + pad) } else { (lo - span / 2.0, hi + span / 2.0) };
    if lo.is_finite() && hi.is_finite() && hi > lo { (lo, hi) } else { (-1.0, 1.0) }
}

/// Tick label for `value` on an axis spanning `span`: enough decimals to tell ticks apart, a real
/// minus sign, and no "-0".
pub(crate) fn format_tick(value: f64, span: f64) -> String {
    if !value.is_finite() {
        return String::new();
    }
    let step = (span.abs() / 8.0).max(f64::MIN_POSITIVE);
    let mut decimals = (-step.log10().floor()).clamp(0.0, 12.0) as usize;
    // Ticks sit on 1-2-5 steps: add decimals until the label says the value (2.5, not 2).
    while decimals < 12 {
        let shown: f64 = format!("{value:.decimals$}").parse().unwrap_or(value);
        if (shown - value).abs() <= step * 0.01 {
            break;
        }
        decimals += 1;
    }
    let magnitude = value.abs();
    let text = if magnitude != 0.0 && (magnitude >= 1e6 || (magnitude < 1e-4 && step < 1e-4)) {
        format!("{value:.2e}")
    } else {
        format!("{value:.decimals$}")
    };
    let text = if text.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        text.trim_start_matches('-').to_string()
    } else {
        text
    };
    match text.strip_prefix('-') {
        Some(rest) => format!("−{rest}"),
        None => text,
    }
}

/// A unit with an SI prefix so that values of magnitude `max_abs` read as plain numbers.
///
/// Returns the factor to multiply values by and the unit label: 0.0021 V reads as 2.1 mV. Units that
/// take no prefix ("counts", "g"...) get a power of ten instead: "×10⁻³ counts".
pub(crate) fn scaled_unit(max_abs: f64, unit: &str) -> (f64, String) {
    if !(max_abs.is_finite() && max_abs > 0.0) {
        return (1.0, unit.to_string());
    }
    let exponent = (max_abs.log10() / 3.0).floor() as i32 * 3;
    if exponent == 0 || !(-12..=12).contains(&exponent) {
        return (1.0, unit.to_string());
    }
    let factor = 10f64.powi(-exponent);
    let prefixable = matches!(unit, "V" | "A" | "m/s²" | "m/s^2");
    if prefixable {
        let prefix = match exponent {
            -12 => "p",
            -9 => "n",
            -6 => "µ",
            -3 => "m",
            3 => "k",
            6 => "M",
            9 => "G",
            _ => "T",
        };
        (factor, format!("{prefix}{unit}"))
    } else {
        (factor, format!("×10{} {unit}", superscript(exponent)).trim_end().to_string())
    }
}

fn superscript(value: i32) -> String {
    value
        .to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            _ => '⁹',
        })
        .collect()
}

/// At most `max_chars` characters of `text`, with an ellipsis when cut.
pub(crate) fn shortened(text: &str, max_chars: usize) -> String {
    let text = text.trim();
    if text.chars().count() <= max_chars {
        return text.to_string();
    }
    let mut out: String = text.chars().take(max_chars.saturating_sub(1)).collect();
    out.push('…');
    out
}

/// How a legend entry is drawn.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Swatch {
    Line,
    Dot,
    Bar,
    Band,
}

/// Draws a one-row legend centred at `(centre_x, y)` (pixels of `area`), measured with the embedded font.
pub(crate) fn draw_legend(
    area: &Area<'_>,
    centre_x: i32,
    y: i32,
    entries: &[(String, RGBColor, Swatch)],
) -> DrawResult {
    let metrics = FontMetrics::new();
    let swatch_width = 22;
    let gap = 18;
    let widths: Vec<i32> = entries
        .iter()
        .map(|(label, _, _)| metrics.plotters_text_width(label, LABEL_SIZE).ceil() as i32 + swatch_width + 6)
        .collect();
    let total: i32 = widths.iter().sum::<i32>() + gap * (entries.len() as i32 - 1).max(0);
    let mut x = centre_x - total / 2;
    let style = text(LABEL_SIZE).pos(plotters::style::text_anchor::Pos::new(
        plotters::style::text_anchor::HPos::Left,
        plotters::style::text_anchor::VPos::Center,
    ));
    for ((label, color, swatch), width) in entries.iter().zip(widths) {
        match swatch {
            Swatch::Line => {
                area.draw(&PathElement::new(vec![(x, y), (x + swatch_width, y)], color.stroke_width(2)))?
            }
            Swatch::Dot => area.draw(&Circle::new((x + swatch_width / 2, y), 4, color.filled()))?,
            Swatch::Bar => {
                area.draw(&Rectangle::new([(x + 4, y - 6), (x + swatch_width - 4, y + 6)], color.filled()))?
            }
            Swatch::Band => {
                area.draw(&Rectangle::new([(x, y - 6), (x + swatch_width, y + 6)], color.mix(0.35).filled()))?
            }
        }
        area.draw(&Text::new(label.clone(), (x + swatch_width + 6, y), style.clone()))?;
        x += width + gap;
    }
    Ok(())
}

/// Draws `title` centred in the top `height` pixels of `area` and returns the rest.
pub(crate) fn titled<'a>(area: &Area<'a>, title: &str, height: u32) -> (Area<'a>, Area<'a>) {
    let (top, rest) = area.split_vertically(height);
    let (width, _) = top.dim_in_pixel();
    let style = text(TITLE_SIZE).pos(plotters::style::text_anchor::Pos::new(
        plotters::style::text_anchor::HPos::Center,
        plotters::style::text_anchor::VPos::Center,
    ));
    // A failed title is not worth failing the plot over; the SVG backend does not fail here.
    let _ = top.draw(&Text::new(title.to_string(), (width as i32 / 2, height as i32 / 2), style));
    (top, rest)
}

/// Draws `title`, then a one-row legend of `entries` under it, and returns the rest of `area`.
pub(crate) fn titled_with_legend<'a>(
    area: &Area<'a>,
    title: &str,
    entries: &[(String, RGBColor, Swatch)],
) -> std::result::Result<Area<'a>, DrawingAreaErrorKind<std::io::Error>> {
    let (_, body) = titled(area, title, 40);
    let (legend, body) = body.split_vertically(30);
    let (legend_width, _) = legend.dim_in_pixel();
    draw_legend(&legend, legend_width as i32 / 2, 15, entries)?;
    Ok(body)
}

/// A panel's grid, tick labels (`steps` apart on x and y) and axis descriptions in the plots' style;
/// `x_desc` only on a panel that shows the x axis.
pub(crate) fn draw_mesh(
    chart: &mut ChartContext<'_, MeasuredSvg<'_>, Cartesian2d<Ticked, Ticked>>,
    steps: (f64, f64),
    x_desc: Option<&str>,
    y_desc: &str,
) -> DrawResult {
    let x_format = |v: &f64| tick_label(*v, steps.0);
    let y_format = |v: &f64| tick_label(*v, steps.1);
    let mut mesh = chart.configure_mesh();
    mesh.light_line_style(GRID.mix(0.5))
        .bold_line_style(GRID)
        .x_label_formatter(&x_format)
        .y_label_formatter(&y_format)
        .label_style(text(TICK_SIZE))
        .axis_desc_style(text(LABEL_SIZE))
        .y_desc(y_desc);
    if let Some(x_desc) = x_desc {
        mesh.x_desc(x_desc);
    }
    mesh.draw()
}

/// Checks that a plot's input has `n > 0` x values and, per channel, one value of each of its two
/// series per x; `what` names the input, `names` the series and `per` the x values in the message.
pub(crate) fn check_channels(
    what: &str,
    n: usize,
    series: (&[Vec<f64>; 3], &[Vec<f64>; 3]),
    names: (&str, &str),
    per: &str,
) -> Result<()> {
    if n == 0 {
        return Err(Error::data(format!("the {what} is empty: there is nothing to plot")));
    }
    for ((name, a), b) in crate::AXIS_NAMES.iter().zip(series.0).zip(series.1) {
        if a.len() != n || b.len() != n {
            return Err(Error::invalid(
                format!("{what} channel {name}"),
                format!("has {} {} and {} {} for {n} {per}", a.len(), names.0, b.len(), names.1),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_are_short_and_signed() {
        let cases: &[(f64, f64, &str)] = &[
            (0.0, 1.0, "0.0"),
            (-0.0, 1.0, "0.0"),
            (2.5, 10.0, "2.5"),
            (-30.0, 60.0, "−30"),
            (0.0021, 0.01, "0.0021"),
            (2.45, 0.5, "2.45"),
            (2.4, 0.5, "2.40"),
            (1.5e-6, 1e-5, "1.50e-6"),
        ];
        for &(value, span, expected) in cases {
            assert_eq!(format_tick(value, span), expected, "{value} on a span of {span}");
        }
        assert_eq!(format_tick(f64::NAN, 1.0), "");
    }

    #[test]
    fn axes_tick_on_1_2_5_steps_over_the_whole_range() {
        type Case = ((f64, f64), usize, f64, &'static [&'static str]);
        let cases: &[Case] = &[
            ((2.43, 3.10), 6, 0.2, &["2.6", "2.8", "3.0"]),
            ((2.43, 3.10), 8, 0.1, &["2.5", "2.6", "2.7", "2.8", "2.9", "3.0", "3.1"]),
            ((-35.0, 31.0), 6, 20.0, &["−20", "0", "20"]),
            ((0.0, 0.336), 6, 0.1, &["0.0", "0.1", "0.2", "0.3"]),
            ((-4.6e-6, 4.6e-6), 5, 2e-6, &["−4.0e-6", "−2.0e-6", "0", "2.0e-6", "4.0e-6"]),
        ];
        for &(range, max, step, labels) in cases {
            let (axis, got_step) = axis(range, max);
            assert!((got_step - step).abs() < step * 1e-9, "{range:?}: step {got_step}");
            let shown: Vec<String> = axis.bold_points().iter().map(|v| tick_label(*v, got_step)).collect();
            assert_eq!(shown, labels, "{range:?}");
        }
    }

    #[test]
    fn units_take_prefixes_or_powers_of_ten() {
        assert_eq!(scaled_unit(0.0021, "V"), (1e3, "mV".to_string()));
        assert_eq!(scaled_unit(2.1e-6, "V"), (1e6, "µV".to_string()));
        assert_eq!(scaled_unit(0.5, "V"), (1e3, "mV".to_string()));
        assert_eq!(scaled_unit(2.0, "V"), (1.0, "V".to_string()));
        assert_eq!(scaled_unit(0.004, "counts"), (1e3, "×10⁻³ counts".to_string()));
        assert_eq!(scaled_unit(0.0, "V"), (1.0, "V".to_string()));
        assert_eq!(scaled_unit(f64::NAN, "V"), (1.0, "V".to_string()));
    }

    #[test]
    fn ranges_are_finite_and_open() {
        assert_eq!(finite_range([f64::NAN, 2.0, -1.0, f64::INFINITY]), Some((-1.0, 2.0)));
        assert_eq!(finite_range([f64::NAN]), None);
        let (lo, hi) = padded((3.0, 3.0), 0.05);
        assert!(lo < 3.0 && hi > 3.0);
        let (lo, hi) = padded((0.0, 0.0), 0.05);
        assert!(lo < 0.0 && hi > 0.0);
        assert_eq!(padded((0.0, 10.0), 0.1), (-1.0, 11.0));
        assert_eq!(shortened("abcdef", 4), "abc…");
        assert_eq!(shortened("abc", 4), "abc");
    }

    #[test]
    fn sizes_out_of_range_are_refused() {
        assert!(render(PlotSize { width: 10, height: 10 }, "", |_| Ok(())).is_err());
        let svg = render(PlotSize::default(), "a <b> & c", |_| Ok(())).unwrap();
        assert!(svg.starts_with("<svg role=\"img\" ") && svg.contains("width=\"960\""), "{svg}");
        assert!(svg.contains("svg\"><title>a &lt;b&gt; &amp; c</title>\n<rect"), "{svg}");
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod plot_tests {
    use super::*;
    use crate::export::test_support::{self, comparison, envelope_trace, time_series};
    use crate::plan::centrifuge12;

    /// Every plot's SVG: well formed enough, deterministic, free of NaN, with its text present.
    fn check(name: &str, make: &dyn Fn() -> Result<String>, must_contain: &[&str]) {
        let svg = make().unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(make().unwrap(), svg, "{name}: not deterministic");
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"), "{name}: not an SVG document");
        for bad in ["NaN", "inf\"", "=\"-2147483648\""] {
            assert!(!svg.contains(bad), "{name}: contains {bad}");
        }
        for text in must_contain {
            assert!(svg.contains(text), "{name}: lacks {text:?}");
        }
        if let Ok(dir) = std::env::var("ACCELCAL_PLOT_DIR") {
            std::fs::write(format!("{dir}/{name}.svg"), &svg).unwrap();
        }
    }

    #[test]
    fn every_plot_renders() {
        let plan = centrifuge12();
        let plateaus = test_support::plateaus(&plan);
        let calibration = test_support::calibration();
        let residuals = test_support::residuals(&plan, &plateaus, &calibration);
        let size = PlotSize::default();
        check(
            "output_vs_input",
            &|| output_vs_input(&plan, &plateaus, &calibration, Some(&residuals), size),
            &["channel x", "input along z (g)", "output y (V)", "residual (µV)", "run-07.csv"],
        );
        check(
            "output_vs_input_computed_residuals",
            &|| output_vs_input(&plan, &plateaus, &calibration, None, size),
            &["residual (µV)"],
        );
        check(
            "residual_per_plateau",
            &|| residual_per_plateau(&plan, &plateaus, &residuals, "V", size),
            &["normalized residual (σ)", ">\n12\n</text>"],
        );
        let mut raw_residuals = residuals.clone();
        raw_residuals[0].normalized = None;
        check(
            "residual_per_plateau_raw",
            &|| residual_per_plateau(&plan, &plateaus, &raw_residuals, "V", size),
            &["residual (µV)"],
        );
        let trace = envelope_trace();
        check("envelope", &|| envelope(&trace, size), &["1 · 10 g", "x (V)", "time (s)"]);
        let series = time_series();
        check(
            "raw_vs_compensated",
            &|| raw_vs_compensated(&series, size),
            &["acceleration (g)", "output (V)"],
        );
        let table4 = comparison();
        check(
            "error_comparison",
            &|| error_comparison(&table4, size),
            &[
                "centrifuge (Table 2)",
                "absolute error (g, logarithmic)",
                "−32.22",
                ">\n0.001\n<",
                ">\n0.1\n<",
            ],
        );
        // Errors within two decades stay on a linear axis from zero.
        let mut close = table4.clone();
        close.rows.retain(|r| r.abs_error_g.iter().all(|e| *e >= 0.01));
        check(
            "error_comparison_linear",
            &|| error_comparison(&close, size),
            &["absolute error (g)", ">\n0.00\n<"],
        );
    }

    #[test]
    fn empty_or_mismatched_input_is_an_error() {
        let plan = centrifuge12();
        let calibration = test_support::calibration();
        let size = PlotSize::default();
        assert!(output_vs_input(&plan, &[], &calibration, None, size).is_err());
        let stray = [crate::Plateau::new(40, 0.0, [1.0; 3])];
        let message = output_vs_input(&plan, &stray, &calibration, None, size).unwrap_err().to_string();
        assert!(message.contains("plateau 1") && message.contains("41"), "{message}");
        let nan = [crate::Plateau::new(0, 0.0, [f64::NAN; 3])];
        assert!(output_vs_input(&plan, &nan, &calibration, None, size).is_err());
        assert!(residual_per_plateau(&plan, &[], &[], "V", size).is_err());
        let mut trace = envelope_trace();
        trace.min[1].pop();
        assert!(envelope(&trace, size).unwrap_err().to_string().contains("channel y"));
        let empty = EnvelopeTrace { x: vec![], ..envelope_trace() };
        assert!(envelope(&empty, size).is_err());
        let mut series = time_series();
        series.compensated[2].clear();
        assert!(raw_vs_compensated(&series, size).is_err());
        let mut table4 = comparison();
        table4.rows[3].abs_error_g.pop();
        assert!(error_comparison(&table4, size).unwrap_err().to_string().contains("row 4"));
        assert!(error_comparison(&ErrorComparison { calibrations: vec![], rows: vec![] }, size).is_err());
    }

    #[test]
    fn non_finite_values_are_left_out() {
        let mut trace = envelope_trace();
        trace.min[0][5] = f64::NAN;
        trace.max[2][9] = f64::INFINITY;
        trace.marks.push(PlateauMark { start: f64::NAN, end: 3.0, label: "bad".into(), assigned: true });
        let svg = envelope(&trace, PlotSize::default()).unwrap();
        assert!(!svg.contains("NaN") && !svg.contains(">bad<"));
        let mut series = time_series();
        series.raw[1][3] = f64::NAN;
        series.compensated[0][7] = f64::NEG_INFINITY;
        assert!(!raw_vs_compensated(&series, PlotSize::default()).unwrap().contains("NaN"));
        let mut table4 = comparison();
        table4.rows[0].abs_error_g[0] = f64::NAN;
        assert!(!error_comparison(&table4, PlotSize::default()).unwrap().contains("NaN"));
    }

    #[test]
    fn user_text_is_escaped() {
        let mut table4 = comparison();
        table4.calibrations[0] = "<script>alert(1)</script>".to_string();
        let svg = error_comparison(&table4, PlotSize::default()).unwrap();
        assert!(!svg.contains("<script>") && svg.contains("&lt;script&gt;"), "{svg}");
    }
}

#[cfg(test)]
mod robustness {
    use super::*;
    use proptest::prelude::*;

    /// Values that stress ranges and pixel mapping.
    fn value() -> impl Strategy<Value = f64> {
        prop_oneof![
            -1e3..1e3f64,
            Just(0.0),
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            Just(1e308),
            Just(-1e308),
            Just(5e-324),
            Just(1e-300),
        ]
    }

    fn column(n: usize) -> impl Strategy<Value = Vec<f64>> {
        proptest::collection::vec(value(), n)
    }

    fn no_nan(svg: &str) {
        assert!(!svg.contains("NaN") && !svg.contains("inf\""), "a non-finite value reached the SVG");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        #[test]
        fn envelope_never_panics(
            x in column(12), lo in column(12), hi in column(12),
            start in value(), end in value(), label in ".{0,20}",
        ) {
            let trace = EnvelopeTrace {
                x,
                min: [lo.clone(), lo.clone(), lo],
                max: [hi.clone(), hi.clone(), hi],
                x_label: label.clone(),
                output_unit: label.clone(),
                marks: vec![PlateauMark { start, end, label, assigned: true }],
            };
            if let Ok(svg) = envelope(&trace, PlotSize::default()) { no_nan(&svg) }
        }

        #[test]
        fn time_series_never_panics(time in column(9), raw in column(9), compensated in column(9)) {
            let series = TimeSeries {
                time,
                raw: [raw.clone(), raw.clone(), raw],
                compensated: [compensated.clone(), compensated.clone(), compensated],
                output_unit: "V".into(),
                time_label: "time (s)".into(),
            };
            if let Ok(svg) = raw_vs_compensated(&series, PlotSize::default()) { no_nan(&svg) }
        }

        #[test]
        fn comparison_never_panics(inputs in column(6), errors in column(12), axes in proptest::collection::vec(0usize..3, 6)) {
            let rows = (0..6)
                .map(|k| ErrorRow { axis: axes[k], input_g: inputs[k], abs_error_g: vec![errors[2 * k], errors[2 * k + 1]] })
                .collect();
            let comparison = ErrorComparison { calibrations: vec!["a".into(), "b".into()], rows };
            if let Ok(svg) = error_comparison(&comparison, PlotSize::default()) { no_nan(&svg) }
        }

        #[test]
        fn fit_plots_never_panic(means in column(12), bias in value(), scale in value()) {
            let plan = crate::plan::centrifuge12();
            let mut calibration = crate::export::test_support::calibration();
            calibration.model.bias[0] = bias;
            calibration.model.matrix[0][0] = scale;
            let plateaus: Vec<crate::Plateau> = (0..4)
                .map(|k| crate::Plateau::new(k, 10.0, [means[3 * k], means[3 * k + 1], means[3 * k + 2]]))
                .collect();
            if let Ok(svg) = output_vs_input(&plan, &plateaus, &calibration, None, PlotSize::default()) { no_nan(&svg) }
            let residuals: Vec<crate::solve::PlateauResidual> = (0..4)
                .map(|k| crate::solve::PlateauResidual {
                    plateau: k,
                    residual: [means[3 * k], means[3 * k + 1], means[3 * k + 2]],
                    normalized: None,
                })
                .collect();
            if let Ok(svg) = residual_per_plateau(&plan, &plateaus, &residuals, "V", PlotSize::default()) { no_nan(&svg) }
        }
    }
}

#[cfg(test)]
mod gravity_field {
    use super::*;
    use crate::export::test_support;
    use crate::plan::tumble6;
    use crate::simulate::plateaus::{Physics, plateaus_from_model};

    #[test]
    fn a_tumble_plan_plots_its_six_positions() {
        let plan = tumble6();
        let mut calibration = test_support::calibration();
        calibration.plan = plan.clone();
        calibration.model.second_order = None;
        let plateaus = plateaus_from_model(&plan, &calibration.model, Physics::PerElement);
        let size = PlotSize::default();
        let fit = output_vs_input(&plan, &plateaus, &calibration, None, size).unwrap();
        let residuals = test_support::residuals(&plan, &plateaus, &calibration);
        let bars = residual_per_plateau(&plan, &plateaus, &residuals, "V", size).unwrap();
        for label in ["x_p", "x_a", "z_a"] {
            assert!(bars.contains(&format!(">\n{label}\n</text>")), "{label} missing");
        }
        assert!(fit.contains("input along x (g)") && fit.contains("fit: U0 + k·a"));
        if let Ok(dir) = std::env::var("ACCELCAL_PLOT_DIR") {
            std::fs::write(format!("{dir}/tumble_fit.svg"), &fit).unwrap();
            std::fs::write(format!("{dir}/tumble_residuals.svg"), &bars).unwrap();
        }
    }
}
