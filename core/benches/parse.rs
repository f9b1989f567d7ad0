//! Parse throughput of the raw-log reader, on one thread and in ranges on all cores (merged in order).
//!
//! The input is a deterministic CSV like a logger's: a time column and three channels with six
//! decimals, about 40 bytes a line. Run with `cargo bench -p accelcal --bench parse`.

use accelcal::raw::SampleBlock;
use accelcal::raw::reader::{OrderedRanges, RawReader, ReadOptions};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;

#[path = "support/threaded.rs"]
mod threaded;

/// Bytes fed per push, as the CLI does.
const CHUNK: usize = 16 << 20;
/// Bytes per range on the threads, as the CLI's.
const RANGE: usize = 4 << 20;

fn log_text(lines: usize) -> Vec<u8> {
    use std::fmt::Write;
    let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut text = String::from("time,ux,uy,uz\n");
    for i in 0..lines {
        let t = i as f64 / 5000.0;
        let _ = writeln!(
            text,
            "{t:.4},{:.6},{:.6},{:.6}",
            0.12 + 0.01 * next(),
            2.5 + 0.01 * next(),
            -0.7 + 0.01 * next()
        );
    }
    text.into_bytes()
}

fn consume(block: SampleBlock) -> usize {
    black_box(&block);
    block.len()
}

fn parse(c: &mut Criterion) {
    let text = log_text(800_000);
    let mut group = c.benchmark_group("parse");
    group.throughput(Throughput::Bytes(text.len() as u64));
    group.sample_size(10);
    group.bench_function("single_thread", |b| {
        b.iter(|| {
            let mut reader = RawReader::new(ReadOptions::default());
            let mut rows = 0;
            for chunk in text.chunks(CHUNK) {
                rows += consume(reader.push(chunk).unwrap());
            }
            rows + consume(reader.finish().unwrap())
        })
    });
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
    group.bench_function("ranges", |b| {
        b.iter(|| {
            let mut merge = OrderedRanges::new(RawReader::new(ReadOptions::default()), 2 * threads);
            let mut rows = 0;
            let mut ranges = text.chunks(RANGE);
            threaded::read_threaded(
                &mut merge,
                threads,
                || ranges.next().map(<[u8]>::to_vec),
                |block| {
                    rows += consume(block);
                    Ok(())
                },
            )
            .unwrap();
            rows + consume(merge.finish().unwrap())
        })
    });
    group.finish();
}

criterion_group!(benches, parse);
criterion_main!(benches);
