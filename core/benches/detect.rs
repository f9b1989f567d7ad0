//! Throughput of plateau detection (samples/s) on a simulated centrifuge campaign, and of the
//! simulator with its CSV writer (bytes/s).

use accelcal::plan::centrifuge12;
use accelcal::raw::SampleBlock;
use accelcal::raw::detect::{DetectOptions, Detector};
use accelcal::simulate::{Simulation, SimulationConfig, csv};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;

const BLOCK: usize = 1 << 16;

fn campaign() -> SimulationConfig {
    // About 1.5 million samples: the default campaign at 2 kHz.
    SimulationConfig { rate_hz: 2000.0, ..Default::default() }
}

fn blocks() -> Vec<SampleBlock> {
    let mut simulation = Simulation::new(&centrifuge12(), &campaign()).unwrap_or_else(|e| panic!("{e}"));
    let mut blocks = Vec::new();
    while let Some(block) = simulation.next_block(BLOCK) {
        blocks.push(block);
    }
    blocks
}

fn detect(c: &mut Criterion) {
    let blocks = blocks();
    let samples: u64 = blocks.iter().map(|b| b.len() as u64).sum();
    let mut group = c.benchmark_group("detect");
    group.sample_size(10);
    group.throughput(Throughput::Elements(samples));
    group.bench_function("centrifuge12 campaign", |b| {
        b.iter(|| {
            let mut detector = Detector::new(DetectOptions::default()).unwrap_or_else(|e| panic!("{e}"));
            for block in &blocks {
                detector.push(black_box(block)).unwrap_or_else(|e| panic!("{e}"));
            }
            let detection = detector.finish().unwrap_or_else(|e| panic!("{e}"));
            assert!(detection.plateaus.len() >= 48);
            detection.plateaus.len()
        })
    });
    group.finish();
}

fn simulate_csv(c: &mut Criterion) {
    let plan = centrifuge12();
    let config = SimulationConfig { rate_hz: 500.0, ..Default::default() };
    let mut bytes = 0u64;
    let mut simulation = Simulation::new(&plan, &config).unwrap_or_else(|e| panic!("{e}"));
    let mut out = Vec::new();
    while let Some(block) = simulation.next_block(BLOCK) {
        out.clear();
        csv::write_block(&mut out, &block, true);
        bytes += out.len() as u64;
    }
    let mut group = c.benchmark_group("simulate");
    group.sample_size(10);
    group.throughput(Throughput::Bytes(bytes));
    group.bench_function("centrifuge12 campaign to CSV", |b| {
        b.iter(|| {
            let mut simulation = Simulation::new(&plan, &config).unwrap_or_else(|e| panic!("{e}"));
            let mut block = SampleBlock::default();
            let mut out = Vec::with_capacity(BLOCK * 40);
            let mut total = 0;
            while simulation.fill_block(&mut block, BLOCK) {
                out.clear();
                csv::write_block(&mut out, &block, true);
                total += out.len();
            }
            black_box(total)
        })
    });
    group.finish();
}

criterion_group!(benches, detect, simulate_csv);
criterion_main!(benches);
