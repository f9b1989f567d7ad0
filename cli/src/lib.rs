//! The `accelcal` command line as a library: the binary (`main.rs`) parses arguments and runs a
//! command, and the Python package reads data files through the same code (`pipeline::plateaus_of`,
//! `commands::calibrate::record_of_files`), so a path gives the CLI's record byte for byte.

pub mod checks;
pub mod commands;
pub mod failure;
pub mod input;
pub mod output;
pub mod pipeline;
pub mod progress;
pub mod report;
