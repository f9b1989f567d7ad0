//! `cargo xtask fuzz`.

use crate::Outcome;

pub fn run(_args: &[String]) -> Outcome {
    Err("not built yet".to_string())
}
