//! Placeholder until the solver lands.

use crate::solve::{Solution, SolveOptions};
use crate::{Error, Plan, Plateau, Result};

pub fn solve(_plan: &Plan, _plateaus: &[Plateau], _options: &SolveOptions) -> Result<Solution> {
    Err(Error::data("the lsq solver is not built yet"))
}
