//! Throughput of the whole pipeline on one in-memory log: read, detect, assign and fit (bytes/s).
//!
//! The log is a simulated centrifuge12 campaign of about 30 MB; the figure to compare with
//! `cargo xtask bench`, which runs the same stages through the CLI on a file of 300 MB or more.

use accelcal::plan::centrifuge12;
use accelcal::session::{Session, SessionOptions, calibrate};
use accelcal::simulate::{Simulation, SimulationConfig, csv};
use accelcal::solve::{ModelKind, SolveOptions};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;

/// Bytes pushed to the reader at a time, as the CLI does.
const PUSH: usize = 4 << 20;

fn campaign_csv() -> Vec<u8> {
    let config = SimulationConfig { rate_hz: 1000.0, ..Default::default() };
    let mut simulation = Simulation::new(&centrifuge12(), &config).unwrap_or_else(|e| panic!("{e}"));
    let mut bytes = Vec::new();
    bytes.extend_from_slice(csv::header(true).as_bytes());
    while let Some(block) = simulation.next_block(1 << 16) {
        csv::write_block(&mut bytes, &block, true);
    }
    bytes
}

/// Reads, detects, assigns and fits through the core's session, as every front end does; returns
/// the number of plateaus used.
fn run_pipeline(bytes: &[u8], parallel: bool) -> usize {
    let session = Session::new(centrifuge12(), SessionOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let (mut reader, mut analysis) = session.into_parts();
    for piece in bytes.chunks(PUSH) {
        let block = if parallel { reader.push_parallel(piece) } else { reader.push(piece) };
        analysis.push_block(&block.unwrap_or_else(|e| panic!("{e}"))).unwrap_or_else(|e| panic!("{e}"));
    }
    analysis.push_block(&reader.finish().unwrap_or_else(|e| panic!("{e}"))).unwrap_or_else(|e| panic!("{e}"));
    let result = analysis.finish(reader.header().cloned()).unwrap_or_else(|e| panic!("{e}"));
    let options = SolveOptions::default().with_model(ModelKind::Quadratic);
    let solution = calibrate(&result, &options).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(solution.calibration.fit.plateaus, 48);
    solution.calibration.fit.plateaus
}

fn pipeline(c: &mut Criterion) {
    let bytes = campaign_csv();
    let mut group = c.benchmark_group("pipeline");
    group.sample_size(10);
    group.throughput(Throughput::Bytes(bytes.len() as u64));
    group.bench_function("read, detect, assign, fit (1 thread)", |b| {
        b.iter(|| run_pipeline(black_box(&bytes), false))
    });
    group.bench_function("read, detect, assign, fit (parallel read)", |b| {
        b.iter(|| run_pipeline(black_box(&bytes), true))
    });
    group.finish();
}

criterion_group!(benches, pipeline);
criterion_main!(benches);
