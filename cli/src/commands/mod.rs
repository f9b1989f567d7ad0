//! One module per subcommand: its clap arguments and its `run`.

pub mod batch;
pub mod calibrate;
pub mod compensate;
pub mod detect;
pub mod evaluate;
pub mod export;
pub mod history;
pub mod noise;
pub mod plan;
pub mod simulate;
