//! The human-readable assignment report.

// Loops over the three channels read best with an index.
#![allow(clippy::needless_range_loop)]

use super::Assignment;
use crate::raw::detect::DetectedPlateau;
use std::fmt::Write;

impl Assignment {
    /// A human-readable report: each step and its plateau (or missing), each unused plateau and why.
    pub fn report(&self) -> String {
        let mut text = String::new();
        let found = self.steps.iter().filter(|s| s.plateau.is_some()).count();
        let _ = writeln!(
            text,
            "{} of {} steps of plan {} assigned; {} detected plateaus, {} unused.",
            found,
            self.steps.len(),
            self.plan_name,
            self.detected.len(),
            self.unused.len()
        );
        for step in &self.steps {
            match step.plateau.and_then(|i| self.detected.get(i).map(|p| (i, p))) {
                Some((index, plateau)) => {
                    let _ = write!(
                        text,
                        "  position {:>4} at {:>6} g: plateau {:>3}, samples {}..{}{}, n = {}, off by {:.3} g",
                        step.label,
                        format_g(step.set_g),
                        index,
                        plateau.start,
                        plateau.end,
                        format_times(plateau),
                        plateau.count,
                        step.error_g.unwrap_or(0.0)
                    );
                    if !step.merged.is_empty() {
                        let list: Vec<String> = step.merged.iter().map(|i| i.to_string()).collect();
                        let _ = write!(text, " (merged with {})", list.join(", "));
                    }
                    text.push('\n');
                }
                None => {
                    let _ = writeln!(
                        text,
                        "  position {:>4} at {:>6} g: MISSING",
                        step.label,
                        format_g(step.set_g)
                    );
                }
            }
        }
        for unused in &self.unused {
            if let Some(p) = self.detected.get(unused.index) {
                let _ = writeln!(
                    text,
                    "  unused plateau {:>3}, samples {}..{}{}: {}",
                    unused.index,
                    p.start,
                    p.end,
                    format_times(p),
                    unused.reason
                );
            }
        }
        text
    }
}

pub(super) fn format_g(value: f64) -> String {
    let text = format!("{value:.3}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    text.to_string()
}

pub(super) fn format_times(p: &DetectedPlateau) -> String {
    match (p.start_time_s, p.end_time_s) {
        (Some(a), Some(b)) => format!(" ({a:.2}-{b:.2} s)"),
        _ => String::new(),
    }
}
