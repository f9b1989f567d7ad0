//! Raw logger files: streaming import, plateau detection and assignment to a plan.
