//! The gravity directions of a free session on two equal-area discs, one per hemisphere.
//!
//! Each direction (unit vector, sensor frame, the axis that pointed up) is drawn by the Lambert
//! azimuthal equal-area projection about +Z (left disc, z ≥ 0) or −Z (right disc, z < 0): a point at
//! angle θ from the disc's pole lies at radius `sin(θ/2)/sin(45°)` of the disc, so equal areas of the
//! sphere take equal areas of the disc and clusters and gaps look as large as they are. Both discs are
//! seen from +Z (x to the right, y up). Rings mark 30° and 60° from the pole; the rim is the equator.
//! When the largest gap is wider than [`crate::solve::free::GAP_WARNING_DEG`], its centre is marked
//! "add".

use super::{AXIS_TEXT, GRID, PALETTE, PlotSize, TICK_SIZE, TITLE_SIZE, render, text};
use crate::solve::free::{GAP_WARNING_DEG, coverage};
use crate::{Error, Result, Vec3};
use plotters::prelude::*;

/// Pixel position of `direction` on a disc of `radius` about `centre`, for the hemisphere of `pole`
/// (+1 or −1 along z).
fn project(direction: Vec3, pole: f64, centre: (f64, f64), radius: f64) -> (i32, i32) {
    let polar = (direction[2] * pole).clamp(-1.0, 1.0).acos();
    let r = (polar / 2.0).sin() / std::f64::consts::FRAC_PI_4.sin();
    let horizontal = (direction[0] * direction[0] + direction[1] * direction[1]).sqrt();
    let (dx, dy) =
        if horizontal > 0.0 { (direction[0] / horizontal, direction[1] / horizontal) } else { (0.0, 0.0) };
    ((centre.0 + radius * r * dx).round() as i32, (centre.1 - radius * r * dy).round() as i32)
}

/// The orientation plot of some gravity directions (normalised here; zero or non-finite ones are
/// skipped). An error when none is left.
pub fn orientation_plot(directions: &[Vec3], size: PlotSize) -> Result<String> {
    let units: Vec<Vec3> = directions
        .iter()
        .filter_map(|d| {
            let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            (n.is_finite() && n > 0.0).then(|| [d[0] / n, d[1] / n, d[2] / n])
        })
        .collect();
    if units.is_empty() {
        return Err(Error::data("orientation plot: no gravity direction to draw"));
    }
    let size = size.checked()?;
    let cover = coverage(&units);
    let upper = units.iter().filter(|d| d[2] >= 0.0).count();
    let title = format!(
        "Gravity directions of {} intervals (equal-area); largest gap {:.0}°",
        units.len(),
        cover.largest_gap_deg
    );
    let (w, h) = (size.width as f64, size.height as f64);
    let radius = (w / 4.0 - 30.0).min(h / 2.0 - 70.0).max(40.0);
    let centres = [(w / 4.0, h / 2.0 + 15.0), (3.0 * w / 4.0, h / 2.0 + 15.0)];
    render(size, &title, |root| {
        root.draw(&Text::new(title.clone(), (20, 12), text(TITLE_SIZE)))?;
        root.draw(&Text::new(
            "Both discs seen from +Z; rings at 30° and 60° from each disc's pole, the rim is the equator",
            (20, 40),
            text(TICK_SIZE),
        ))?;
        for (disc, &(pole, name, count)) in
            [(1.0, "+Z up hemisphere", upper), (-1.0, "−Z up hemisphere", units.len() - upper)]
                .iter()
                .enumerate()
        {
            let centre = centres[disc];
            let c = (centre.0.round() as i32, centre.1.round() as i32);
            for degrees in [30.0f64, 60.0] {
                let r = (degrees.to_radians() / 2.0).sin() / std::f64::consts::FRAC_PI_4.sin() * radius;
                root.draw(&Circle::new(c, r.round() as i32, ShapeStyle::from(&GRID).stroke_width(1)))?;
            }
            root.draw(&Circle::new(c, radius.round() as i32, ShapeStyle::from(&AXIS_TEXT).stroke_width(1)))?;
            let r = radius.round() as i32;
            root.draw(&PathElement::new(vec![(c.0 - r, c.1), (c.0 + r, c.1)], ShapeStyle::from(&GRID)))?;
            root.draw(&PathElement::new(vec![(c.0, c.1 - r), (c.0, c.1 + r)], ShapeStyle::from(&GRID)))?;
            root.draw(&Text::new("+X", (c.0 + r + 4, c.1 - 8), text(TICK_SIZE)))?;
            root.draw(&Text::new("+Y", (c.0 - 10, c.1 - r - 20), text(TICK_SIZE)))?;
            root.draw(&Text::new(format!("{name}: {count}"), (c.0 - r, c.1 + r + 8), text(TICK_SIZE)))?;
            for d in units.iter().filter(|d| (d[2] >= 0.0) == (pole > 0.0)) {
                let point = project(*d, pole, centre, radius);
                root.draw(&Circle::new(point, 5, ShapeStyle::from(&PALETTE[0]).filled()))?;
            }
            let gap = cover.gap_centre;
            if cover.largest_gap_deg > GAP_WARNING_DEG && (gap[2] >= 0.0) == (pole > 0.0) {
                let point = project(gap, pole, centre, radius);
                root.draw(&Circle::new(point, 9, ShapeStyle::from(&PALETTE[1]).stroke_width(2)))?;
                root.draw(&Text::new(
                    "add",
                    (point.0 + 11, point.1 - 8),
                    text(TICK_SIZE).color(&PALETTE[1]),
                ))?;
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_both_hemispheres_and_marks_the_gap() {
        let directions =
            [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.2], [0.5, 0.5, 0.7], [-1.0, 0.1, 0.1]];
        let svg = orientation_plot(&directions, PlotSize::default()).unwrap();
        assert!(svg.starts_with("<svg role=\"img\" "));
        assert!(svg.contains("+Z up hemisphere: 5") && svg.contains("−Z up hemisphere: 0"), "{svg}");
        assert!(svg.contains("add"), "the empty lower hemisphere is the gap: {svg}");
        assert!(!svg.contains("NaN"));
        assert!(orientation_plot(&[[0.0; 3]], PlotSize::default()).is_err());
    }

    #[test]
    fn the_projection_keeps_equal_areas() {
        // The equator lies on the rim, and the disc radius of a cap of angle θ is proportional to the
        // square root of its area on the sphere, 2π(1 − cos θ).
        let centre = (0.0, 0.0);
        let at = |theta: f64| project([theta.sin(), 0.0, theta.cos()], 1.0, centre, 1000.0).0 as f64;
        assert_eq!(at(std::f64::consts::FRAC_PI_2), 1000.0);
        for theta in [0.3f64, 0.8, 1.2] {
            let expected = (1.0 - theta.cos()).sqrt() * 1000.0;
            assert!((at(theta) - expected).abs() <= 1.0, "{theta}: {} vs {expected}", at(theta));
        }
        // The lower disc about −Z.
        assert_eq!(project([0.0, 0.0, -1.0], -1.0, centre, 100.0), (0, 0));
    }
}
