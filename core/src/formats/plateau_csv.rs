//! The plateau table as CSV: `position,set_g,ux,uy,uz`, optionally with `n` and `sx,sy,sz`.
//!
//! `position` is a position label of the plan (`x_p`) or its 1-based number; `set_g` the set point
//! in g; `ux,uy,uz` the mean outputs; `n` the sample count and `sx,sy,sz` the standard deviations.
//! A centrifuge table may carry the rig's measured mean rate per plateau, `omega_rad_s` (rad/s) or
//! `rpm`: the inputs then follow from it ([`crate::Plan::plateau_inputs`]) and the set point only
//! names the step. `vx,vy,vz` carry the variance of each mean when batch means gave it for
//! correlated noise ([`Plateau::mean_variance`]); without them the variance is `s²/n`.
//! `temperature_c` is the sensor's mean temperature over the plateau (°C).
//! Columns may come in any order; optional cells may be empty. Blank lines and `#` comment lines
//! are skipped. Numbers are written in Rust's shortest round-trip form, so writing and reading
//! back gives the same values bit for bit.

use crate::raw::reader::Delimiter;
use crate::raw::reader::lines::{LineParser, is_blank_or_comment, parse_number, quoted};
use crate::{Error, Plan, Plateau, Result};
use std::fmt::Write;

const REQUIRED: [&str; 5] = ["position", "set_g", "ux", "uy", "uz"];
const OPTIONAL: [&str; 10] = ["n", "sx", "sy", "sz", "omega_rad_s", "rpm", "vx", "vy", "vz", "temperature_c"];

/// Column indexes (0-based) of each known name.
#[derive(Debug, Default)]
struct Columns {
    required: [usize; 5],
    count: Option<usize>,
    std: Option<[usize; 3]>,
    /// The measured rate's column and its factor to rad/s.
    rate: Option<(usize, f64)>,
    /// The variance of the mean per channel (batch means).
    mean_variance: Option<[usize; 3]>,
    /// The mean temperature (°C).
    temperature: Option<usize>,
    total: usize,
}

fn header_columns(parser: &LineParser, count: usize, line_no: u64) -> Result<Columns> {
    let mut found: [Option<usize>; 15] = [None; 15];
    for index in 0..count {
        let name = String::from_utf8_lossy(parser.field(index)).to_ascii_lowercase();
        let Some(slot) = REQUIRED.iter().chain(OPTIONAL.iter()).position(|known| *known == name) else {
            return Err(Error::parse(
                line_no,
                Some(index as u64 + 1),
                format!(
                    "unknown column {}; expected {} and optionally {}",
                    quoted(parser.field(index)),
                    REQUIRED.join(","),
                    OPTIONAL.join(",")
                ),
            ));
        };
        if found[slot].is_some() {
            return Err(Error::parse(
                line_no,
                Some(index as u64 + 1),
                format!("column {name} appears twice"),
            ));
        }
        found[slot] = Some(index);
    }
    let mut required = [0; 5];
    for (k, slot) in required.iter_mut().enumerate() {
        *slot = found[k].ok_or_else(|| {
            Error::parse(line_no, None, format!("the header has no column {}", REQUIRED[k]))
        })?;
    }
    let std = match (found[6], found[7], found[8]) {
        (Some(x), Some(y), Some(z)) => Some([x, y, z]),
        (None, None, None) => None,
        _ => return Err(Error::parse(line_no, None, "give all of sx, sy, sz or none of them")),
    };
    let rate = match (found[9], found[10]) {
        (Some(_), Some(_)) => return Err(Error::parse(line_no, None, "give omega_rad_s or rpm, not both")),
        (Some(index), None) => Some((index, 1.0)),
        (None, Some(index)) => Some((index, std::f64::consts::TAU / 60.0)),
        (None, None) => None,
    };
    let mean_variance = match (found[11], found[12], found[13]) {
        (Some(x), Some(y), Some(z)) => Some([x, y, z]),
        (None, None, None) => None,
        _ => return Err(Error::parse(line_no, None, "give all of vx, vy, vz or none of them")),
    };
    Ok(Columns { required, count: found[5], std, rate, mean_variance, temperature: found[14], total: count })
}

/// The delimiter of a table, from its header: a tab or a semicolon when it has one, else a comma.
fn table_delimiter(bytes: &[u8]) -> Delimiter {
    let header = bytes.split(|&b| b == b'\n').find(|line| !is_blank_or_comment(line)).unwrap_or_default();
    if header.contains(&b'\t') {
        Delimiter::Tab
    } else if header.contains(&b';') {
        Delimiter::Semicolon
    } else {
        Delimiter::Comma
    }
}

/// Reads a plateau table for `plan`.
pub fn read_plateau_csv(bytes: &[u8], plan: &Plan) -> Result<Vec<Plateau>> {
    let bytes = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    crate::raw::reader::check_encoding(bytes)?;
    let delimiter = table_delimiter(bytes);
    // Decimal commas only where the delimiter is not a comma, as in raw logs.
    let decimal_comma = delimiter != Delimiter::Comma;
    let mut parser = LineParser::new(delimiter);
    let mut scratch = Vec::new();
    let mut columns: Option<Columns> = None;
    let mut plateaus = Vec::new();
    for (k, line) in bytes.split(|&b| b == b'\n').enumerate() {
        let line_no = k as u64 + 1;
        if is_blank_or_comment(line) {
            continue;
        }
        let count = parser.split(delimiter, line, line_no)?;
        let Some(columns) = columns.as_ref() else {
            columns = Some(header_columns(&parser, count, line_no)?);
            continue;
        };
        if count != columns.total {
            return Err(Error::parse(
                line_no,
                None,
                format!("expected {} fields, found {count}", columns.total),
            ));
        }
        let column_no = |index: usize| Some(index as u64 + 1);
        let mut number = |index: usize| -> Result<f64> {
            parse_number(parser.field(index), decimal_comma, &mut scratch).map_err(|problem| {
                Error::parse(line_no, column_no(index), problem.message(parser.field(index)))
            })
        };
        let [position_column, set_column, x, y, z] = columns.required;
        let set_g = number(set_column)?;
        let mean = [number(x)?, number(y)?, number(z)?];
        let std = match columns.std {
            Some(indexes) if indexes.iter().all(|&i| parser.field(i).is_empty()) => None,
            Some(indexes) => {
                let mut std = [0.0; 3];
                for (value, index) in std.iter_mut().zip(indexes) {
                    *value = number(index)?;
                    if *value < 0.0 {
                        return Err(Error::parse(
                            line_no,
                            column_no(index),
                            "a standard deviation cannot be negative",
                        ));
                    }
                }
                Some(std)
            }
            None => None,
        };
        let mean_variance = match columns.mean_variance {
            Some(indexes) if indexes.iter().all(|&i| parser.field(i).is_empty()) => None,
            Some(indexes) => {
                let mut variance = [0.0; 3];
                for (value, index) in variance.iter_mut().zip(indexes) {
                    *value = number(index)?;
                    if *value <= 0.0 {
                        return Err(Error::parse(
                            line_no,
                            column_no(index),
                            "a variance of the mean must be positive",
                        ));
                    }
                }
                Some(variance)
            }
            None => None,
        };
        let count = match columns.count {
            Some(index) if !parser.field(index).is_empty() => {
                let text = parser.field(index);
                match std::str::from_utf8(text).ok().and_then(|t| t.parse::<u64>().ok()) {
                    Some(n) if n >= 1 => Some(n),
                    _ => {
                        return Err(Error::parse(
                            line_no,
                            column_no(index),
                            format!(
                                "expected a sample count (a whole number from 1), found {}",
                                quoted(text)
                            ),
                        ));
                    }
                }
            }
            _ => None,
        };
        let position_text = String::from_utf8_lossy(parser.field(position_column)).into_owned();
        // A free plan has no positions: each row is one static interval, numbered in file order.
        let free_index = plan.is_free().then_some(plateaus.len());
        let Some(position) = free_index.or_else(|| plan.position_index(&position_text)) else {
            let labels: Vec<&str> = plan.positions.iter().map(|p| p.label.as_str()).collect();
            return Err(Error::parse(
                line_no,
                column_no(position_column),
                format!(
                    "no position {position_text:?} in plan {}: use a label ({}) or a number from 1 to {}",
                    plan.name,
                    labels.join(", "),
                    plan.positions.len()
                ),
            ));
        };
        if plan.is_free() && set_g != 0.0 {
            return Err(Error::parse(
                line_no,
                column_no(set_column),
                format!("{set_g} g: a free plan has static intervals only (set_g 0)"),
            ));
        }
        if !plan.is_free() && plan.step_index(position, set_g).is_none() {
            let steps: Vec<String> =
                plan.positions[position].steps_g.iter().map(|s| format!("{s}")).collect();
            return Err(Error::parse(
                line_no,
                column_no(set_column),
                format!(
                    "{set_g} g is not a step of position {} (its steps: {} g)",
                    plan.positions[position].label,
                    steps.join(", ")
                ),
            ));
        }
        let omega_rad_s = match columns.rate {
            Some((index, _)) if parser.field(index).is_empty() => None,
            Some((index, factor)) => {
                if !matches!(plan.rig, crate::plan::Rig::Centrifuge(_)) {
                    return Err(Error::parse(
                        line_no,
                        column_no(index),
                        format!(
                            "a measured rate needs a centrifuge plan; {} is a gravity-field plan",
                            plan.name
                        ),
                    ));
                }
                let omega = number(index)? * factor;
                if !(omega.is_finite() && (0.0..=1e4).contains(&omega)) {
                    return Err(Error::parse(
                        line_no,
                        column_no(index),
                        format!("a rate of {omega} rad/s is outside 0 to 10000 rad/s"),
                    ));
                }
                Some(omega)
            }
            None => None,
        };
        let temperature_c = match columns.temperature {
            Some(index) if parser.field(index).is_empty() => None,
            Some(index) => {
                let temperature = number(index)?;
                crate::limits::check_temperature("temperature_c", temperature)
                    .map_err(|problem| Error::parse(line_no, column_no(index), problem.to_string()))?;
                Some(temperature)
            }
            None => None,
        };
        plateaus.push(Plateau {
            position,
            set_g,
            mean,
            std,
            count,
            mean_variance,
            span: None,
            omega_rad_s,
            temperature_c,
        });
    }
    if columns.is_none() {
        return Err(Error::Format(format!(
            "the plateau table is empty: expected a header {}",
            REQUIRED.join(",")
        )));
    }
    if plateaus.is_empty() {
        return Err(Error::Format("the plateau table has a header but no rows".to_string()));
    }
    Ok(plateaus)
}

/// Writes a plateau table; `n` and `sx,sy,sz` appear when any plateau has them.
pub fn write_plateau_csv(plan: &Plan, plateaus: &[Plateau]) -> String {
    let with_count = plateaus.iter().any(|p| p.count.is_some());
    let with_std = plateaus.iter().any(|p| p.std.is_some());
    let with_rate = plateaus.iter().any(|p| p.omega_rad_s.is_some());
    let with_variance = plateaus.iter().any(|p| p.mean_variance.is_some());
    let with_temperature = plateaus.iter().any(|p| p.temperature_c.is_some());
    let mut text = String::from("position,set_g,ux,uy,uz");
    if with_count {
        text.push_str(",n");
    }
    if with_std {
        text.push_str(",sx,sy,sz");
    }
    if with_rate {
        text.push_str(",omega_rad_s");
    }
    if with_variance {
        text.push_str(",vx,vy,vz");
    }
    if with_temperature {
        text.push_str(",temperature_c");
    }
    text.push('\n');
    for plateau in plateaus {
        let label = match plan.positions.get(plateau.position) {
            Some(position) => csv_text(&position.label),
            None => (plateau.position + 1).to_string(),
        };
        let [x, y, z] = plateau.mean;
        let _ = write!(text, "{label},{},{x},{y},{z}", plateau.set_g);
        if with_count {
            text.push(',');
            if let Some(n) = plateau.count {
                let _ = write!(text, "{n}");
            }
        }
        if with_std {
            match plateau.std {
                Some([sx, sy, sz]) => {
                    let _ = write!(text, ",{sx},{sy},{sz}");
                }
                None => text.push_str(",,,"),
            }
        }
        if with_rate {
            text.push(',');
            if let Some(omega) = plateau.omega_rad_s {
                let _ = write!(text, "{omega}");
            }
        }
        if with_variance {
            match plateau.mean_variance {
                Some([vx, vy, vz]) => {
                    let _ = write!(text, ",{vx},{vy},{vz}");
                }
                None => text.push_str(",,,"),
            }
        }
        if with_temperature {
            text.push(',');
            if let Some(temperature) = plateau.temperature_c {
                let _ = write!(text, "{temperature}");
            }
        }
        text.push('\n');
    }
    text
}

/// A label as a CSV field, quoted when it holds a delimiter, quote or line break.
fn csv_text(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r', '#']) || text.trim() != text {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::{centrifuge12, tumble6};

    fn check_error(text: &str, line: u64, column: Option<u64>, part: &str) {
        match read_plateau_csv(text.as_bytes(), &centrifuge12()) {
            Err(Error::Parse { location, message }) => {
                assert_eq!((location.line, location.column), (line, column), "{text:?}: {message}");
                assert!(message.contains(part), "{text:?}: {message}");
            }
            other => panic!("{text:?}: expected a parse error, got {other:?}"),
        }
    }

    #[test]
    fn bad_tables_name_line_and_column() {
        let header = "position,set_g,ux,uy,uz\n";
        check_error("position,set_g,ux,uy\n1,0,1,2\n", 1, None, "no column uz");
        check_error("position,set_g,ux,uy,uz,w\n", 1, Some(6), "unknown column \"w\"");
        check_error(&format!("{header}1,0,1,2\n"), 2, None, "expected 5 fields, found 4");
        check_error(&format!("{header}# note\n1,0,1,abc,3\n"), 3, Some(4), "found \"abc\"");
        check_error(&format!("{header}13,0,1,2,3\n"), 2, Some(1), "no position \"13\"");
        check_error(&format!("{header}1,25,1,2,3\n"), 2, Some(2), "25 g is not a step of position 1");
        check_error(&format!("{header}1,0,1,2,NaN\n"), 2, Some(5), "finite");
        check_error("position,set_g,ux,uy,uz,n\n1,0,1,2,3,1.5\n", 2, Some(6), "sample count");
        check_error("position,set_g,ux,uy,uz,sx,sy,sz\n1,0,1,2,3,1,-1,1\n", 2, Some(7), "negative");
        check_error("position,set_g,ux,uy,uz,sx,sy\n", 1, None, "all of sx, sy, sz");
    }

    #[test]
    fn reads_labels_numbers_any_order_and_crlf() {
        let text = "\u{feff}uz,uy,ux,set_g,position\r\n3,2,1,0,x_a\r\n\r\n6,5,4,0,1\r\n";
        let plateaus = read_plateau_csv(text.as_bytes(), &tumble6()).unwrap();
        assert_eq!(
            plateaus,
            vec![Plateau::new(1, 0.0, [1.0, 2.0, 3.0]), Plateau::new(0, 0.0, [4.0, 5.0, 6.0])]
        );
    }

    #[test]
    fn round_trips_bit_for_bit() {
        let plan = centrifuge12();
        let awkward = [0.1 + 0.2, -0.0, 1e-300, 123_456_789.123_456_79, f64::MIN_POSITIVE, 1e300, -2.5e-7];
        let mut plateaus = Vec::new();
        for (k, position) in plan.positions.iter().enumerate() {
            for &set_g in &position.steps_g {
                let v = awkward[(k + plateaus.len()) % awkward.len()];
                let mut plateau = Plateau::new(k, set_g, [v, v * 3.0, -v / 7.0]);
                if k % 2 == 0 {
                    plateau.count = Some(1000 + k as u64);
                    plateau.std = Some([v.abs() / 3.0, 0.001, 1.0 / 3.0]);
                }
                plateaus.push(plateau);
            }
        }
        let text = write_plateau_csv(&plan, &plateaus);
        let back = read_plateau_csv(text.as_bytes(), &plan).unwrap();
        assert_eq!(back.len(), plateaus.len());
        for (a, b) in back.iter().zip(&plateaus) {
            assert_eq!(a.mean.map(f64::to_bits), b.mean.map(f64::to_bits));
            assert_eq!(a.std.map(|s| s.map(f64::to_bits)), b.std.map(|s| s.map(f64::to_bits)));
            assert_eq!((a.position, a.set_g.to_bits(), a.count), (b.position, b.set_g.to_bits(), b.count));
        }
        assert!(text.starts_with("position,set_g,ux,uy,uz,n,sx,sy,sz\n1,0,"));
        // Batch-means variances of the means round-trip too.
        plateaus[3].mean_variance = Some([0.1 + 0.2, 1e-300, 2.5e-7]);
        let text = write_plateau_csv(&plan, &plateaus);
        assert!(text.starts_with("position,set_g,ux,uy,uz,n,sx,sy,sz,vx,vy,vz\n"));
        let back = read_plateau_csv(text.as_bytes(), &plan).unwrap();
        let bits = |p: &Plateau| p.mean_variance.map(|v| v.map(f64::to_bits));
        assert!(back.iter().zip(&plateaus).all(|(a, b)| bits(a) == bits(b)));
        // So do the plateau temperatures, empty cells where a plateau has none.
        plateaus[0].temperature_c = Some(-40.0 + 0.1);
        plateaus[5].temperature_c = Some(85.25);
        let text = write_plateau_csv(&plan, &plateaus);
        assert!(text.starts_with("position,set_g,ux,uy,uz,n,sx,sy,sz,vx,vy,vz,temperature_c\n"));
        let back = read_plateau_csv(text.as_bytes(), &plan).unwrap();
        let bits = |p: &Plateau| p.temperature_c.map(f64::to_bits);
        assert!(back.iter().zip(&plateaus).all(|(a, b)| bits(a) == bits(b)));
        assert_eq!(back[1].temperature_c, None);
        let cold = "position,set_g,ux,uy,uz,temperature_c\n1,0,1,2,3,-300\n";
        check_error(cold, 2, Some(6), "temperature_c");
        let bad = "position,set_g,ux,uy,uz,vx,vy,vz\nx_p,0,1,2,3,1e-9,0,1e-9\n";
        assert!(
            read_plateau_csv(bad.as_bytes(), &plan).unwrap_err().to_string().contains("must be positive")
        );
    }
}
