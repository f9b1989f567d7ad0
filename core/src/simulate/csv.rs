//! CSV text for sample blocks: header `t,ux,uy,uz` (or `ux,uy,uz` without time), six decimals.
//!
//! Values are rounded to a multiple of 10⁻⁶ and printed from an integer, which is several times faster
//! than `format!` on floats; the benchmarks write hundreds of megabytes this way.

use crate::raw::SampleBlock;

/// Decimals printed for every value.
pub const DECIMALS: u32 = 6;
const SCALE: f64 = 1e6;
/// Above this magnitude the fixed-point path would overflow; such values fall back to `write!`.
const FIXED_LIMIT: f64 = 9.0e12;

/// The header line, with its newline.
pub fn header(time_column: bool) -> &'static str {
    if time_column { "t,ux,uy,uz\n" } else { "ux,uy,uz\n" }
}

/// The header line, with a `temperature_c` column last when the log carries temperatures.
pub fn header_with_temperature(time_column: bool, temperature: bool) -> String {
    let mut text = header(time_column).trim_end().to_string();
    if temperature {
        text.push_str(",temperature_c");
    }
    text.push('\n');
    text
}

/// Appends `value` with six decimals. Non-finite values are written as `nan`, `inf` or `-inf`.
pub fn push_fixed(out: &mut Vec<u8>, value: f64) {
    if !value.is_finite() || value.abs() >= FIXED_LIMIT {
        use std::io::Write;
        let _ = write!(out, "{value:.6}");
        return;
    }
    let scaled = (value * SCALE).round();
    let negative = scaled < 0.0;
    let mut integer = scaled.abs() as u64;
    if negative && integer != 0 {
        out.push(b'-');
    }
    // Digits from the right, two at a time; at least DECIMALS + 1 so that 0.000001 keeps its zeros.
    let mut digits = [b'0'; 24];
    let mut position = digits.len();
    while integer >= 100 {
        let pair = (integer % 100) as usize * 2;
        integer /= 100;
        position -= 2;
        digits[position..position + 2].copy_from_slice(&PAIRS[pair..pair + 2]);
    }
    if integer >= 10 {
        let pair = integer as usize * 2;
        position -= 2;
        digits[position..position + 2].copy_from_slice(&PAIRS[pair..pair + 2]);
    } else {
        position -= 1;
        digits[position] = b'0' + integer as u8;
    }
    let start = position.min(digits.len() - DECIMALS as usize - 1);
    let point = digits.len() - DECIMALS as usize;
    out.extend_from_slice(&digits[start..point]);
    out.push(b'.');
    out.extend_from_slice(&digits[point..]);
}

/// "00" to "99", for printing two digits at a time.
const PAIRS: &[u8; 200] = b"00010203040506070809101112131415161718192021222324252627282930313233343536373839\
404142434445464748495051525354555657585960616263646566676869707172737475767778798081828384858687888990919293949596979899";

/// Appends the rows of `block`: `t,ux,uy,uz` when it has times and `time_column` is set.
pub fn write_block(out: &mut Vec<u8>, block: &SampleBlock, time_column: bool) {
    let with_time = time_column && block.time_s.len() == block.len();
    out.reserve(block.len() * if with_time { 40 } else { 30 });
    for i in 0..block.len() {
        if with_time {
            push_fixed(out, block.time_s[i]);
            out.push(b',');
        }
        push_fixed(out, block.channels[0][i]);
        out.push(b',');
        push_fixed(out, block.channels[1][i]);
        out.push(b',');
        push_fixed(out, block.channels[2][i]);
        if block.temperature_c.len() == block.len() {
            out.push(b',');
            push_fixed(out, block.temperature_c[i]);
        }
        out.push(b'\n');
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(value: f64, expected: &str) {
        let mut out = Vec::new();
        push_fixed(&mut out, value);
        assert_eq!(String::from_utf8(out).unwrap(), expected);
        assert_eq!(
            format!("{value:.6}").trim_start_matches('-').len(),
            expected.trim_start_matches('-').len()
        );
    }

    #[test]
    fn fixed_decimals() {
        check(0.0, "0.000000");
        check(-0.0, "0.000000");
        check(2.44773, "2.447730");
        check(-0.000123, "-0.000123");
        check(0.0000004, "0.000000");
        check(-0.0000004, "0.000000");
        check(1234.567891, "1234.567891");
        check(-0.0000006, "-0.000001");
        check(1e13, "10000000000000.000000");
    }

    #[test]
    fn agrees_with_format_on_many_values() {
        let mut state = 1u64;
        for _ in 0..20_000 {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let magnitude = 10f64.powi((state >> 60) as i32 - 3);
            let k = ((state >> 11) % 2_000_000_000) as i64 - 1_000_000_000;
            let value = (k as f64 * magnitude).round() / 1e6;
            let mut out = Vec::new();
            push_fixed(&mut out, value);
            let expected = format!("{value:.6}");
            let expected = if expected == "-0.000000" { "0.000000".to_string() } else { expected };
            assert_eq!(String::from_utf8(out).unwrap(), expected);
        }
    }

    #[test]
    fn rows() {
        let block = SampleBlock {
            first_sample: 0,
            time_s: vec![0.0, 0.001],
            channels: [vec![1.0, 2.0], vec![-1.5, 0.25], vec![3.0, 4.0]],
            labels: vec![],
            omega_rad_s: vec![],
            temperature_c: vec![],
        };
        let mut out = Vec::new();
        write_block(&mut out, &block, true);
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "0.000000,1.000000,-1.500000,3.000000\n0.001000,2.000000,0.250000,4.000000\n"
        );
    }
}
