//! A log's output unit guessed from its numbers, when the user names none: the page's unit field,
//! the CLI's and Python's default for `--unit`/`unit=`.
//!
//! Integer samples are counts (a digital sensor's raw output). Otherwise the length of the mean
//! output at rest (the plateaus at 0 g, else all plateaus, else the samples) decides: about 9.81 is
//! m/s², about 1 is g, anything else volts (the paper's unit, an analogue sensor's output).

use crate::Plateau;

/// The standard acceleration of gravity (m/s²), the length a sensor in m/s² reads at rest.
const STANDARD_GRAVITY: f64 = 9.80665;

/// Samples looked at, at most, when no plateau gives the length at rest.
const SAMPLES_LOOKED_AT: usize = 2000;

/// The guessed unit and why, as the page shows it and the CLI notes it.
#[derive(Debug, Clone, PartialEq)]
pub struct UnitGuess {
    pub unit: String,
    pub reason: String,
}

/// The unit of a log whose channel columns are `names` (empty when unknown), from its samples (its
/// preview, say) when there are any, and its plateaus.
pub fn guess_unit(names: &[&str], samples: Option<&[Vec<f64>; 3]>, plateaus: &[Plateau]) -> UnitGuess {
    let columns = match names.iter().any(|n| !n.is_empty()) {
        true => format!("columns {}", names.join(", ")),
        false => "the columns".to_string(),
    };
    let guess = |unit: &str, reason: String| UnitGuess { unit: unit.to_string(), reason };
    if let Some(samples) = samples
        && samples.iter().all(|c| !c.is_empty() && c.iter().all(|v| v.fract() == 0.0))
    {
        return guess("counts", format!("{columns} hold integers"));
    }
    let magnitude = rest_magnitude(plateaus, samples);
    if (magnitude - STANDARD_GRAVITY).abs() < 1.5 {
        return guess("m/s²", format!("{columns} read {magnitude:.2} at rest, about 1 g in m/s²"));
    }
    if (magnitude - 1.0).abs() < 0.15 {
        return guess("g", format!("{columns} read {magnitude:.3} at rest, about 1 g"));
    }
    let at_rest = match magnitude.is_finite() {
        true => format!("; {} at rest", crate::export::format::significant(magnitude, 3)),
        false => String::new(),
    };
    guess("V", format!("{columns} are not integers, m/s² nor g{at_rest}"))
}

/// The median length of the mean output of the plateaus at rest (set point 0 g), or of all
/// plateaus when none is at rest, or of evenly spaced samples when there are no plateaus; NaN when
/// there is nothing.
fn rest_magnitude(plateaus: &[Plateau], samples: Option<&[Vec<f64>; 3]>) -> f64 {
    let length = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let at_rest: Vec<&Plateau> = plateaus.iter().filter(|p| p.set_g == 0.0).collect();
    let used = if at_rest.is_empty() { plateaus.iter().collect() } else { at_rest };
    let lengths: Vec<f64> = match (used.is_empty(), samples) {
        (false, _) => used.iter().map(|p| length(p.mean)).collect(),
        (true, Some([x, y, z])) => {
            let count = x.len().min(y.len()).min(z.len());
            let step = (count / SAMPLES_LOOKED_AT).max(1);
            (0..count).step_by(step).map(|i| length([x[i], y[i], z[i]])).collect()
        }
        (true, None) => Vec::new(),
    };
    median(lengths)
}

/// The upper median (NaN for none), as the page took it.
fn median(mut values: Vec<f64>) -> f64 {
    values.retain(|v| v.is_finite());
    values.sort_by(f64::total_cmp);
    values.get(values.len() / 2).copied().unwrap_or(f64::NAN)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The guess for these samples and plateau means: its unit, and a word of its reason.
    fn check(samples: Option<[Vec<f64>; 3]>, means: &[[f64; 3]], unit: &str, word: &str) {
        let plateaus: Vec<Plateau> = means.iter().map(|&m| Plateau::new(0, 0.0, m)).collect();
        let guess = guess_unit(&["ax", "ay", "az"], samples.as_ref(), &plateaus);
        assert_eq!(guess.unit, unit, "{guess:?}");
        assert!(guess.reason.contains(word) && guess.reason.contains("columns ax, ay, az"), "{guess:?}");
    }

    #[test]
    fn counts_m_s2_g_and_volts() {
        let integers = [vec![12.0, -4.0], vec![16384.0, 3.0], vec![0.0, 7.0]];
        check(Some(integers), &[], "counts", "integers");
        // Gravity's length at rest is g in m/s² (9.80665), 1 in g; an analogue sensor's 2.5 V biases
        // read about 4.3.
        check(None, &[[0.1, -0.2, 9.79], [9.8, 0.0, 0.3]], "m/s²", "9.80");
        check(Some([vec![0.01], vec![0.02], vec![1.001]]), &[], "g", "1.001");
        check(None, &[[2.44, 2.5, 2.5]], "V", "4.30 at rest");
        check(None, &[], "V", "not integers");
        // Plateaus at rest decide over the faster ones.
        let mut plateaus =
            vec![Plateau::new(0, 10.0, [50.0, 0.0, 0.0]), Plateau::new(1, 0.0, [0.0, 0.0, 9.8])];
        plateaus.push(Plateau::new(2, 20.0, [100.0, 0.0, 0.0]));
        assert_eq!(guess_unit(&[], None, &plateaus).unit, "m/s²");
        assert!(guess_unit(&[], None, &[]).reason.starts_with("the columns"));
    }
}
