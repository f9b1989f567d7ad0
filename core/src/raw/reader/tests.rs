//! Unit checks of the reader; the data-driven cases live in the tests crate.

use super::*;

fn read(options: ReadOptions, text: &str) -> Result<(ReaderHeader, SampleBlock)> {
    read_all(options, text.as_bytes())
}

#[test]
fn reads_a_plain_csv_with_time() {
    let (header, block) = read(ReadOptions::default(), "t,ux,uy,uz\n0,1,2,3\n0.5,4,5,6\n").unwrap();
    assert_eq!(header.channels, [1, 2, 3]);
    assert_eq!(header.time_column, Some(0));
    assert_eq!(block.time_s, vec![0.0, 0.5]);
    assert_eq!(block.channels, [vec![1.0, 4.0], vec![2.0, 5.0], vec![3.0, 6.0]]);
}

#[test]
fn byte_by_byte_equals_whole() {
    let text = "\u{feff}# comment\r\ntime;x;y;z\r\n0,1;1,5;2;3\r\n\r\n0,2;4;5;6,25\r\n0,3;7;8;9";
    let (_, whole) = read(ReadOptions::default(), text).unwrap();
    let mut reader = RawReader::new(ReadOptions::default());
    let mut all = SampleBlock::default();
    for byte in text.as_bytes() {
        append_block(&mut all, reader.push(std::slice::from_ref(byte)).unwrap());
    }
    append_block(&mut all, reader.finish().unwrap());
    assert_eq!(all, whole);
    assert_eq!(whole.channels[2], vec![3.0, 6.25, 9.0]);
    assert_eq!(whole.time_s, vec![0.1, 0.2, 0.3]);
}

#[test]
fn errors_name_line_and_column() {
    let error = read(ReadOptions::default(), "x,y,z\n1,2,3\n4,abc,6\n").unwrap_err();
    assert_eq!(error, Error::parse(3, Some(2), "expected a number, found \"abc\""));
}

#[test]
fn reader_refuses_use_after_an_error() {
    let mut reader = RawReader::new(ReadOptions { header: Some(false), ..ReadOptions::default() });
    assert!(reader.push(b"1,2,3\nx,y,z\n").is_ok());
    assert!(reader.finish().is_err());
    assert!(reader.push(b"1,2,3\n").is_err());
}
