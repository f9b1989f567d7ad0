//! The raw-log reader on arbitrary bytes, cut into arbitrary chunks.
//!
//! Input layout: byte 0 and 1 pick the read options, byte 2 seeds the chunk sizes, the rest is the
//! log. Checks: no panic; every `Ok` block has finite samples and times, consistent lengths and
//! contiguous sample numbers; and the chunked read gives exactly what the one-piece read gives (the
//! same samples, or the same error).
#![no_main]

use accelcal::raw::SampleBlock;
use accelcal::raw::reader::{RawReader, append_block, read_all};
use accelcal_fuzz::{check_block, chunk_sizes, chunks, read_options};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|input: &[u8]| {
    if input.len() < 3 {
        return;
    }
    let options = read_options(input[0], input[1]);
    let sizes = chunk_sizes(input[2]);
    let data = &input[3..];

    let whole = read_all(options.clone(), data);

    let mut reader = RawReader::new(options);
    let mut all = SampleBlock::default();
    let mut expected_first = 0u64;
    let mut outcome = Ok(());
    for chunk in chunks(data, &sizes) {
        match reader.push(chunk) {
            Ok(block) => {
                check_block(&block);
                if !block.is_empty() {
                    assert_eq!(block.first_sample, expected_first, "blocks are not contiguous");
                }
                expected_first += block.len() as u64;
                append_block(&mut all, block);
            }
            Err(e) => {
                outcome = Err(e);
                break;
            }
        }
    }
    if outcome.is_ok() {
        match reader.finish() {
            Ok(block) => {
                check_block(&block);
                append_block(&mut all, block);
            }
            Err(e) => outcome = Err(e),
        }
    }

    match (&whole, &outcome) {
        (Ok((header, one_piece)), Ok(())) => {
            check_block(one_piece);
            assert_eq!(one_piece, &all, "chunking changed the samples");
            assert_eq!(Some(header), reader.header(), "chunking changed the header");
        }
        (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string(), "chunking changed the error"),
        (Ok(_), Err(e)) => panic!("the chunked read failed where the one-piece read worked: {e}"),
        (Err(e), Ok(())) => panic!("the one-piece read failed where the chunked read worked: {e}"),
    }
    // A reader that failed or finished refuses more input instead of panicking.
    assert!(reader.push(b"1,2,3\n").is_err());
});
