//! Raw logger files: streaming import, plateau detection and assignment to a plan.
//!
//! Data flows one way: bytes → [`reader`] → [`SampleBlock`]s → [`detect`] (plateaus and an envelope)
//! → [`assign`] (plateaus matched to the plan's steps) → the plateau table the solvers take.
//! Every stage is push-based and holds bounded state, so a file of any size streams through in
//! fixed-size chunks, natively and in the browser alike.

pub mod assign;
pub mod batch;
pub mod detect;
pub mod envelope;
pub mod free;
pub mod labelled;
pub mod preview;
pub mod reader;
pub mod unit;

/// Consecutive samples of the three output channels, columnar.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SampleBlock {
    /// Index of the first sample in the whole log (0-based).
    pub first_sample: u64,
    /// Time of each sample (s); empty when the log has no time column and no rate was given.
    pub time_s: Vec<f64>,
    /// The three output channels, each of the same length.
    pub channels: [Vec<f64>; 3],
    /// Label of each sample, as an index into the reader's label table; empty for unlabelled logs.
    pub labels: Vec<u32>,
    /// The rig's measured angular rate (rad/s) of each sample; empty without a rate column.
    pub omega_rad_s: Vec<f64>,
    /// The sensor's temperature (°C) of each sample; empty without a temperature column.
    pub temperature_c: Vec<f64>,
}

impl SampleBlock {
    pub fn len(&self) -> usize {
        self.channels[0].len()
    }

    pub fn is_empty(&self) -> bool {
        self.channels[0].is_empty()
    }
}
