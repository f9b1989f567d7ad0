//! The benches' threaded read: ranges parsed on worker threads, in whatever order they finish,
//! merged in file order by the core's `OrderedRanges` (the CLI's reading drives it the same way).

use accelcal::raw::SampleBlock;
use accelcal::raw::reader::{OrderedRanges, RangeParts};
use std::sync::{Mutex, mpsc};

/// Feeds the ranges `next` gives (in file order, cut anywhere) through `merge`, parsed on `threads`
/// threads once the layout is known, and hands every block to `each` in file order.
pub fn read_threaded(
    merge: &mut OrderedRanges,
    threads: usize,
    mut next: impl FnMut() -> Option<Vec<u8>>,
    mut each: impl FnMut(SampleBlock) -> Result<(), String>,
) -> Result<(), String> {
    let text = |error: accelcal::Error| error.to_string();
    let parser = loop {
        if let Some(parser) = merge.range_parser() {
            break parser;
        }
        let Some(bytes) = next() else { return Ok(()) };
        each(merge.push(&bytes).map_err(text)?)?;
    };
    let (to_workers, from_driver) = mpsc::channel::<(u64, Vec<u8>)>();
    let from_driver = Mutex::new(from_driver);
    let (to_driver, from_workers) = mpsc::channel::<(u64, RangeParts)>();
    std::thread::scope(|scope| {
        for _ in 0..threads.max(1) {
            let (from_driver, to_driver, parser) = (&from_driver, to_driver.clone(), &parser);
            scope.spawn(move || {
                while let Some((index, bytes)) = from_driver.lock().ok().and_then(|r| r.recv().ok()) {
                    if to_driver.send((index, parser.parse_parts(&bytes))).is_err() {
                        break;
                    }
                }
            });
        }
        drop(to_driver);
        // Dropped at any return, which ends the workers.
        let to_workers = to_workers;
        let mut more = true;
        loop {
            while let Some(block) = merge.next_block() {
                each(block.map_err(text)?)?;
            }
            if more && merge.room() {
                match next() {
                    Some(bytes) => {
                        let index = merge.hand_out().ok_or("no room for a range")?;
                        to_workers.send((index, bytes)).map_err(|_| "the workers stopped")?;
                    }
                    None => more = false,
                }
            } else if merge.outstanding() == 0 {
                return Ok(());
            } else {
                let (index, parts) = from_workers.recv().map_err(|_| "the workers stopped")?;
                merge.accept(index, parts).map_err(text)?;
            }
        }
    })
}
