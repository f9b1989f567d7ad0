//! The human-readable assignment report.

// Loops over the three channels read best with an index.
#![allow(clippy::needless_range_loop)]

use super::{Assignment, StepAssignment};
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

    /// The step each detected plateau was assigned to, in the order detected (`None`: unused).
    pub fn step_of_each(&self) -> Vec<Option<&StepAssignment>> {
        let mut step_of = vec![None; self.detected.len()];
        for step in &self.steps {
            if let Some(slot) = step.plateau.and_then(|index| step_of.get_mut(index)) {
                *slot = Some(step);
            }
        }
        step_of
    }

    /// One line per missing step: "position 3 at 10 g".
    pub fn missing_lines(&self) -> Vec<String> {
        self.missing().map(|s| format!("position {} at {} g", s.label, s.set_g)).collect()
    }

    /// One line per unused plateau, where it lies and why: "12.0–15.5 s: …" (samples without times).
    pub fn unused_lines(&self) -> Vec<String> {
        let line = |u: &super::UnusedPlateau| match self.detected.get(u.index) {
            Some(p) => match (p.start_time_s, p.end_time_s) {
                (Some(a), Some(b)) => format!("{a:.1}–{b:.1} s: {}", u.reason),
                _ => format!("samples {}–{}: {}", p.start, p.end, u.reason),
            },
            None => u.reason.clone(),
        };
        self.unused.iter().map(line).collect()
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
