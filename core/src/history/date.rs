//! Calendar dates as whole days since 1970-01-01 (proleptic Gregorian), with no clock: today comes in
//! as a value. The algorithm is Howard Hinnant's `days_from_civil` / `civil_from_days`.

use crate::error::{Error, Result};
use std::fmt;

/// Days in a mean Gregorian year: what "per year" means in the drift rates.
pub const DAYS_PER_YEAR: f64 = 365.2425;

/// A calendar day.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Date {
    /// Days since 1970-01-01.
    pub days: i64,
}

impl Date {
    /// The day `year-month-day`, or `None` when it does not exist (2023-02-29) or is outside 1900..=9999.
    pub fn from_civil(year: i64, month: u32, day: u32) -> Option<Date> {
        if !(1900..=9999).contains(&year) || !(1..=12).contains(&month) || day == 0 {
            return None;
        }
        let leap = (year % 4 == 0 && year % 100 != 0) || year % 400 == 0;
        let lengths = [31, if leap { 29 } else { 28 }, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31];
        if day > lengths[(month - 1) as usize] {
            return None;
        }
        let y = if month <= 2 { year - 1 } else { year };
        let era = y.div_euclid(400);
        let yoe = y - era * 400;
        let m = i64::from(month);
        let doy = (153 * (if m > 2 { m - 3 } else { m + 9 }) + 2) / 5 + i64::from(day) - 1;
        let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
        Some(Date { days: era * 146_097 + doe - 719_468 })
    }

    /// Year, month and day.
    pub fn civil(self) -> (i64, u32, u32) {
        let z = self.days + 719_468;
        let era = z.div_euclid(146_097);
        let doe = z - era * 146_097;
        let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
        let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
        let mp = (5 * doy + 2) / 153;
        let day = (doy - (153 * mp + 2) / 5 + 1) as u32;
        let month = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
        let year = yoe + era * 400 + i64::from(month <= 2);
        (year, month, day)
    }

    /// Reads `YYYY-MM-DD`, optionally followed by a time (`T…` or a space), which is ignored.
    /// `what` names the value in the error (`meta.date`).
    pub fn parse(text: &str, what: &str) -> Result<Date> {
        let bad = || Error::invalid(what, format!("expected a date YYYY-MM-DD, got \"{text}\""));
        let head = text.trim().get(..10).ok_or_else(bad)?;
        let rest = &text.trim()[10..];
        if !(rest.is_empty() || rest.starts_with('T') || rest.starts_with(' ')) {
            return Err(bad());
        }
        let bytes = head.as_bytes();
        if bytes[4] != b'-' || bytes[7] != b'-' {
            return Err(bad());
        }
        let number = |range: std::ops::Range<usize>| -> Option<i64> {
            let part = &head[range];
            part.bytes().all(|b| b.is_ascii_digit()).then(|| part.parse().ok()).flatten()
        };
        let (year, month, day) = (number(0..4), number(5..7), number(8..10));
        match (year, month, day) {
            (Some(y), Some(m), Some(d)) => Date::from_civil(y, m as u32, d as u32).ok_or_else(bad),
            _ => Err(bad()),
        }
    }

    /// The date `days` later (earlier when negative).
    pub fn plus_days(self, days: i64) -> Date {
        Date { days: self.days.saturating_add(days) }
    }

    /// Years (of [`DAYS_PER_YEAR`]) from `origin` to this date.
    pub fn years_since(self, origin: Date) -> f64 {
        (self.days - origin.days) as f64 / DAYS_PER_YEAR
    }
}

impl fmt::Display for Date {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (year, month, day) = self.civil();
        write!(f, "{year:04}-{month:02}-{day:02}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_days_and_round_trips() {
        // 2000-03-01 is day 11017 (a worked value of Hinnant's paper); 1970-01-01 is day 0.
        assert_eq!(Date::from_civil(2000, 3, 1).unwrap().days, 11_017);
        assert_eq!(Date::from_civil(1970, 1, 1).unwrap().days, 0);
        for days in (-20_000..60_000).step_by(37) {
            let date = Date { days };
            let (y, m, d) = date.civil();
            assert_eq!(Date::from_civil(y, m, d), Some(date));
            assert_eq!(Date::parse(&date.to_string(), "date").unwrap(), date);
        }
        assert_eq!(Date::parse("2024-02-29T10:00:00Z", "date").unwrap().to_string(), "2024-02-29");
        for bad in ["2023-02-29", "2024-13-01", "24-01-01", "2024/01/01", "2024-01-01x", "", "２０２４-01-01"]
        {
            assert!(Date::parse(bad, "meta.date").is_err(), "{bad}");
        }
    }
}
