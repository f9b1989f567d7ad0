//! Throughput of the whole pipeline on one in-memory log: read, detect, assign and fit (bytes/s).
//!
//! The log is a simulated centrifuge12 campaign of about 30 MB; the figure to compare with
//! `cargo xtask bench`, which runs the same stages through the CLI on a file of 300 MB or more.

use accelcal::plan::centrifuge12;
use accelcal::raw::SampleBlock;
use accelcal::raw::reader::OrderedRanges;
use accelcal::session::{Session, SessionOptions, calibrate};
use accelcal::simulate::{Simulation, SimulationConfig, csv};
use accelcal::solve::{ModelKind, SolveOptions};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;

#[path = "support/threaded.rs"]
mod threaded;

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
/// With `threads` above one, the ranges are parsed on worker threads and merged in order.
fn run_pipeline(bytes: &[u8], threads: usize) -> usize {
    let session = Session::new(centrifuge12(), SessionOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let (reader, mut analysis) = session.into_parts();
    let mut merge = OrderedRanges::new(reader, 2 * threads);
    let mut pieces = bytes.chunks(PUSH);
    let mut each = |block: SampleBlock| analysis.push_block(&block).map_err(|e| e.to_string());
    if threads > 1 {
        threaded::read_threaded(&mut merge, threads, || pieces.next().map(<[u8]>::to_vec), &mut each)
    } else {
        pieces.try_for_each(|piece| merge.push(piece).map_err(|e| e.to_string()).and_then(&mut each))
    }
    .unwrap_or_else(|e| panic!("{e}"));
    analysis.push_block(&merge.finish().unwrap_or_else(|e| panic!("{e}"))).unwrap_or_else(|e| panic!("{e}"));
    let result = analysis.finish(merge.header().cloned()).unwrap_or_else(|e| panic!("{e}"));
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
        b.iter(|| run_pipeline(black_box(&bytes), 1))
    });
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
    group.bench_function("read, detect, assign, fit (ranges on threads)", |b| {
        b.iter(|| run_pipeline(black_box(&bytes), threads))
    });
    group.finish();
}

criterion_group!(benches, pipeline);
criterion_main!(benches);
