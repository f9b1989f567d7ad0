//! The raw-log reader on small hand-made files, on imucal's session and on a simulated campaign.
//!
//! Each case renders the reader's result (or its error) as text and compares it with the expected
//! text. Every case is also read with the input split at every byte position, and byte by byte: the
//! rendering must not change. Larger files are read in random chunk sizes and in ranges that arrive
//! out of order and are merged in order (`OrderedRanges`): the same blocks as one whole read.

use accelcal::raw::SampleBlock;
use accelcal::raw::reader::{
    ColumnRef, Delimiter, RawReader, ReadOptions, ReaderHeader, TimeSource, append_block, read_all,
};
use std::fmt::Write;

const IMUCAL_SESSION: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/imucal/annotated_session.csv");

/// Reads `input` fed as the given pieces; returns the header and all rows, or the first error.
fn read_pieces(options: &ReadOptions, pieces: &[&[u8]]) -> accelcal::Result<(ReaderHeader, SampleBlock)> {
    let mut reader = RawReader::new(options.clone());
    let mut all = SampleBlock::default();
    for piece in pieces {
        append_block(&mut all, reader.push(piece)?);
    }
    append_block(&mut all, reader.finish()?);
    let header = reader.header().cloned().ok_or_else(|| accelcal::Error::data("no header"))?;
    Ok((header, all))
}

fn render(result: &accelcal::Result<(ReaderHeader, SampleBlock)>) -> String {
    let (header, block) = match result {
        Ok(ok) => ok,
        Err(error) => return format!("error: {error}"),
    };
    let names = header.channel_names();
    let mut text = format!("{} ({}); {}", names.join(","), header.channel_reason, header.time_reason);
    if header.decimal_comma {
        text.push_str("; decimal comma");
    }
    let _ = write!(text, "; {}", header.delimiter);
    for i in 0..block.len() {
        let _ = write!(text, "\n{} {} {}", block.channels[0][i], block.channels[1][i], block.channels[2][i]);
        if let Some(t) = block.time_s.get(i) {
            let _ = write!(text, " t={t}");
        }
        if let Some(&label) = block.labels.get(i) {
            let _ = write!(text, " [{}]", header.labels[label as usize]);
        }
    }
    text
}

#[track_caller]
fn check(input: &[u8], options: ReadOptions, expected: &str) {
    let whole = read_pieces(&options, &[input]);
    let rendered = render(&whole);
    assert_eq!(rendered, expected.trim_matches('\n'), "input {:?}", String::from_utf8_lossy(input));
    for split in 0..=input.len() {
        let (a, b) = input.split_at(split);
        let pieces = read_pieces(&options, &[a, b]);
        assert_eq!(pieces, whole, "split at byte {split} of {:?}", String::from_utf8_lossy(input));
    }
    let bytes: Vec<&[u8]> = input.chunks(1).collect();
    assert_eq!(read_pieces(&options, &bytes), whole, "byte by byte");
    // Every block, empty or not, starts where the previous one ended.
    let mut reader = RawReader::new(options.clone());
    let mut next_sample = 0;
    for piece in &bytes {
        let Ok(block) = reader.push(piece) else { return };
        assert_eq!(block.first_sample, next_sample);
        next_sample += block.len() as u64;
    }
}

fn options() -> ReadOptions {
    ReadOptions::default()
}

#[test]
fn delimiters_and_headers() {
    let cases: [(&[u8], &str); 5] = [
        (
            &b"t,ux,uy,uz\n0,1,2,3\n0.001,4.5,-5,6e-3\n"[..],
            "
ux,uy,uz (named like ux/uy/uz); time from column t (named like a time); comma
1 2 3 t=0
4.5 -5 0.006 t=0.001",
        ),
        (
            &b"time\tx\ty\tz\n0\t1\t2\t3\n1\t4\t5\t6\n"[..],
            "
x,y,z (named like x/y/z); time from column time (named like a time); tab
1 2 3 t=0
4 5 6 t=1",
        ),
        (
            &b"  t   x  y  z\n 0  1 2 3\n0.5 4\t5   6  \n"[..],
            "
x,y,z (named like x/y/z); time from column t (named like a time); whitespace
1 2 3 t=0
4 5 6 t=0.5",
        ),
        (
            &b"1,2,3\n4,5,6\n"[..],
            "
column 1,column 2,column 3 (the last three numeric columns (the file has no header)); no time: no column is named like a time and no rate was given; comma
1 2 3
4 5 6",
        ),
        (
            &b"\"Time [ms]\",\"A\",\"B\",\"C\",\"D\"\n0,9,1,2,3\n2,9,4,5,6\n"[..],
            "
B,C,D (the last three numeric columns (none are named like ux/uy/uz, x/y/z or acc_x/acc_y/acc_z)); time from column Time [ms] (named like a time), scaled by 0.001 to s; comma
1 2 3 t=0
4 5 6 t=0.002",
        ),
    ];
    for (input, expected) in cases {
        check(input, options(), expected);
    }
}

#[test]
fn bom_crlf_comments_and_blank_lines() {
    check(
        b"\xef\xbb\xbf# logger v2\r\n# rate 1 kHz\r\n\r\nt,x,y,z\r\n0,1,2,3\r\n   \r\n# pause\r\n1,4,5,6",
        options(),
        "
x,y,z (named like x/y/z); time from column t (named like a time); comma
1 2 3 t=0
4 5 6 t=1",
    );
}

#[test]
fn decimal_comma() {
    check(
        b"zeit;x;y;z\n0,5;1,25;-2;3,5\n1,5;4;5,75;6\n",
        options(),
        "
x,y,z (named like x/y/z); no time: no column is named like a time and no rate was given; decimal comma; semicolon
1.25 -2 3.5
4 5.75 6",
    );
    check(
        b"t\tacc_x\tacc_y\tacc_z\n0,001\t1,5\t2\t3\n",
        options(),
        "
acc_x,acc_y,acc_z (named like acc_x/acc_y/acc_z); time from column t (named like a time); decimal comma; tab
1.5 2 3 t=0.001",
    );
    check(
        b"a;b;c\n1,5;2;3\n",
        ReadOptions { decimal_comma: Some(false), ..options() },
        r#"error: line 2, column 1: expected a number, found "1,5""#,
    );
    check(
        b"1;2;3\n4;5;6,5\n",
        ReadOptions { decimal_comma: Some(false), ..options() },
        r#"error: line 2, column 3: expected a number, found "6,5""#,
    );
    check(
        b"a,b,c\n1,2,3\n",
        ReadOptions { decimal_comma: Some(true), ..options() },
        "error: invalid decimal comma: a decimal comma needs a semicolon or tab delimiter, not comma",
    );
}

#[test]
fn integer_counts_labels_and_column_choice() {
    let imucal_like = b"part,samples,acc_x,acc_y,acc_z,gyr_x\nx_a,1028,-2052.0,-28.0,-73.0,1.0\nx_a,1029,-2059,-29,-77,2\nx_p,1030,2054,25,71,3\n";
    check(
        imucal_like,
        ReadOptions { label: Some(ColumnRef::Name("part".into())), ..options() },
        "
acc_x,acc_y,acc_z (named like acc_x/acc_y/acc_z); no time: no column is named like a time and no rate was given; comma
-2052 -28 -73 [x_a]
-2059 -29 -77 [x_a]
2054 25 71 [x_p]",
    );
    check(
        imucal_like,
        ReadOptions {
            columns: vec![
                ColumnRef::Name("GYR_X".into()),
                ColumnRef::Index(3),
                ColumnRef::Name("samples".into()),
            ],
            label: Some(ColumnRef::Index(1)),
            ..options()
        },
        "
gyr_x,acc_x,samples (as given); no time: no column is named like a time and no rate was given; comma
1 -2052 1028 [x_a]
2 -2059 1029 [x_a]
3 2054 1030 [x_p]",
    );
    check(
        imucal_like,
        ReadOptions { columns: vec![ColumnRef::Name("acc_w".into()); 3], ..options() },
        "error: invalid columns: no column named \"acc_w\"; the columns are: part, samples, acc_x, acc_y, acc_z, gyr_x",
    );
    check(
        imucal_like,
        ReadOptions {
            columns: vec![ColumnRef::Index(7), ColumnRef::Index(1), ColumnRef::Index(2)],
            ..options()
        },
        "error: invalid columns: column 7 does not exist: the file has 6 columns",
    );
    check(
        imucal_like,
        ReadOptions {
            columns: vec![ColumnRef::Index(1), ColumnRef::Index(3), ColumnRef::Index(4)],
            ..options()
        },
        r#"error: line 2, column 1: expected a number, found "x_a""#,
    );
    check(
        b"a,b\n1,2\n",
        options(),
        "error: invalid columns: no columns are named like ux/uy/uz, x/y/z or acc_x/acc_y/acc_z, and three channel columns are needed but there are only 2; the columns are: a, b",
    );
}

#[test]
fn time_column_or_rate() {
    check(
        b"t_us,x,y,z\n0,1,2,3\n500,4,5,6\n",
        options(),
        "
x,y,z (named like x/y/z); time from column t_us (named like a time), scaled by 0.000001 to s; comma
1 2 3 t=0
4 5 6 t=0.0005",
    );
    check(
        b"t,x,y,z\n0,1,2,3\n9,4,5,6\n7,7,8,9\n",
        ReadOptions { time: TimeSource::Rate(4.0), ..options() },
        "
x,y,z (named like x/y/z); time from the given rate, 4 Hz; comma
1 2 3 t=0
4 5 6 t=0.25
7 8 9 t=0.5",
    );
    check(
        b"t,a,b,c\n0,1,2,3\n9,4,5,6\n",
        ReadOptions { time: TimeSource::Rate(2.0), ..options() },
        "
a,b,c (the last three numeric columns (none are named like ux/uy/uz, x/y/z or acc_x/acc_y/acc_z)); time from the given rate, 2 Hz; comma
1 2 3 t=0
4 5 6 t=0.5",
    );
    check(
        b"clock,x,y,z\n10,1,2,3\n",
        ReadOptions { time: TimeSource::Column(ColumnRef::Name("clock".into())), ..options() },
        "
x,y,z (named like x/y/z); time from column clock as given; comma
1 2 3 t=10",
    );
    check(
        b"t,x,y,z\n10,1,2,3\n",
        ReadOptions { time: TimeSource::None, ..options() },
        "
x,y,z (named like x/y/z); no time: none asked for; comma
1 2 3",
    );
    check(
        b"x,y,z\n1,2,3\n",
        ReadOptions { time: TimeSource::Rate(0.0), ..options() },
        "error: invalid rate: must be in [0.001, 1000000000] Hz, got 0",
    );
}

#[test]
fn forced_layout() {
    check(
        b"1;2;3\n4;5;6\n",
        ReadOptions { delimiter: Some(Delimiter::Comma), ..options() },
        "error: invalid columns: no columns are named like ux/uy/uz, x/y/z or acc_x/acc_y/acc_z, and three channel columns are needed but there are only 1; the columns are: column 1",
    );
    check(
        b"x,y,z\n1,2,3\n",
        ReadOptions { header: Some(false), ..options() },
        r#"error: line 1, column 1: expected a number, found "x""#,
    );
    check(
        b"1,\"2\",3\n",
        options(),
        "
column 1,column 2,column 3 (the last three numeric columns (the file has no header)); no time: no column is named like a time and no rate was given; comma
1 2 3",
    );
    check(
        b"1,2,3\n4,5,6\n",
        ReadOptions { header: Some(true), ..options() },
        "
1,2,3 (the last three numeric columns (none are named like ux/uy/uz, x/y/z or acc_x/acc_y/acc_z)); no time: no column is named like a time and no rate was given; comma
4 5 6",
    );
}

#[test]
fn bad_inputs_name_line_and_column() {
    let header = "t,x,y,z\n0,1,2,3\n";
    let cases = [
        ("1,abc,3,4", r#"line 3, column 2: expected a number, found "abc""#),
        ("1,2,NaN,4", r#"line 3, column 3: expected a finite number, found "NaN""#),
        ("1,2,3,-inf", r#"line 3, column 4: expected a finite number, found "-inf""#),
        ("1,1e999,3,4", r#"line 3, column 2: expected a finite number, found "1e999""#),
        ("1,,3,4", "line 3, column 2: expected a number, found an empty field"),
        ("1,2,3,4,", "line 3: expected 4 fields, found 5"),
        ("1,2,3", "line 3: expected 4 fields, found 3"),
        ("1,2,3,4,5", "line 3: expected 4 fields, found 5"),
        (
            "1,2,3,4\x00",
            "the input has a NUL byte on line 3: it looks like binary data or UTF-16 text, not a text log",
        ),
        ("1,2,3,\u{fffd}", "line 3, column 4: expected a number, found \"\u{fffd}\""),
    ];
    for (row, message) in cases {
        check(format!("{header}{row}\n").as_bytes(), options(), &format!("error: {message}"));
    }
    // Late errors are found on the streaming path, after the sniffer.
    let mut long = String::from("x,y,z\n");
    for i in 0..200 {
        long.push_str(&format!("{i},{i},{i}\n"));
    }
    check(
        format!("{long}1,2,oops\n").as_bytes(),
        options(),
        r#"error: line 202, column 3: expected a number, found "oops""#,
    );
    check(
        format!("{long}1,2\x00,3\n").as_bytes(),
        options(),
        r#"error: line 202, column 2: expected a number, found "2\0""#,
    );
    check(format!("{long}1,2\n").as_bytes(), options(), "error: line 202: expected 3 fields, found 2");
}

#[test]
fn not_text_logs() {
    let utf16: Vec<u8> = "\u{feff}x,y,z\n1,2,3\n".encode_utf16().flat_map(u16::to_le_bytes).collect();
    check(
        &utf16,
        options(),
        "error: the input is UTF-16 text (it starts with a UTF-16 byte order mark); save it as UTF-8",
    );
    check(
        b"x,y,z\n\x00\x01\x02\xff\xfe\n",
        options(),
        "error: the input has a NUL byte on line 2: it looks like binary data or UTF-16 text, not a text log",
    );
    check(b"", options(), "error: the input has no data: it is empty or holds only comments");
    check(b"# nothing\n\n", options(), "error: the input has no data: it is empty or holds only comments");
    check(b"t,x,y,z\n", options(), "error: the input has no data rows after the header");
    check(
        b"abc\n",
        options(),
        "error: line 1: cannot tell the delimiter: no tab, semicolon, comma or whitespace splits the first lines into the same number of fields (at least two)",
    );
}

#[test]
fn never_panics_on_arbitrary_bytes() {
    let mut state: u64 = 42;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let alphabet = b"0123456789.,;\t -+eE\n\r#\"xyzt\xef\xbb\xbf\x00\xff";
    for _ in 0..300 {
        let len = (next() % 200) as usize;
        let input: Vec<u8> = (0..len).map(|_| alphabet[(next() % alphabet.len() as u64) as usize]).collect();
        let whole = read_pieces(&options(), &[&input]);
        let cut = (next() as usize) % (input.len() + 1);
        assert_eq!(read_pieces(&options(), &[&input[..cut], &input[cut..]]), whole);
    }
}

#[test]
fn sniffing_does_not_depend_on_chunks() {
    // Long comment lines push the first data rows past the sniffer's byte window.
    let comment = format!("# {}\n", "c".repeat(100_000));
    let mut text = comment.repeat(12);
    text.push_str("t,x,y,z\n");
    for i in 0..100 {
        text.push_str(&format!("{i},{i},1,2\n"));
    }
    let expected = read_pieces(&options(), &[text.as_bytes()]);
    assert!(
        expected.as_ref().is_err_and(|e| e.to_string().contains("no complete data line")),
        "{expected:?}"
    );
    for max in [1000, 65_536, 700_000] {
        let mut pieces = Vec::new();
        let mut rest = text.as_bytes();
        while !rest.is_empty() {
            let (piece, tail) = rest.split_at(max.min(rest.len()));
            pieces.push(piece);
            rest = tail;
        }
        assert_eq!(read_pieces(&options(), &pieces), expected, "chunks of {max}");
    }
    // Fewer comments: the sniffer sees the header and the rows, in any chunking.
    let short = text[comment.len() * 8..].to_string();
    let (header, block) = read_pieces(&options(), &[short.as_bytes()]).unwrap();
    assert_eq!((header.channel_names(), block.len()), (["x", "y", "z"], 100));
    let (_, chunked) = read_random_chunks(&options(), short.as_bytes(), 5, 3000);
    assert_eq!(chunked, block);
}

/// Reads `bytes` in chunks whose sizes come from a seeded generator.
fn read_random_chunks(
    options: &ReadOptions,
    bytes: &[u8],
    seed: u64,
    max: u64,
) -> (ReaderHeader, SampleBlock) {
    let mut state = seed;
    let mut pieces = Vec::new();
    let mut rest = bytes;
    while !rest.is_empty() {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let size = (1 + state % max) as usize;
        let (piece, tail) = rest.split_at(size.min(rest.len()));
        pieces.push(piece);
        rest = tail;
    }
    read_pieces(options, &pieces).unwrap()
}

#[test]
fn imucal_session_in_random_chunks_and_in_ranges() {
    let bytes = std::fs::read(IMUCAL_SESSION).unwrap();
    let options = ReadOptions { label: Some(ColumnRef::Name("part".into())), ..options() };
    let (header, whole) = read_all(options.clone(), &bytes).unwrap();
    assert_eq!(header.channel_names(), ["acc_x", "acc_y", "acc_z"]);
    assert_eq!(whole.len(), 9414);
    assert_eq!(header.labels, ["x_a", "x_p", "x_rot", "y_a", "y_p", "y_rot", "z_a", "z_p", "z_rot"]);
    assert_eq!((whole.channels[0][0], whole.channels[2][0]), (-2052.0, -73.0));
    for (seed, max) in [(1, 7), (2, 100), (3, 5000), (4, 70_000)] {
        let (_, chunked) = read_random_chunks(&options, &bytes, seed, max);
        assert_eq!(chunked, whole, "seed {seed}");
    }
    let ranged = read_in_ranges(&options, &bytes, 20_000, 100_000).unwrap();
    assert_eq!(ranged, (header, whole));
}

/// A simulated campaign log of a few megabytes (the paper's sensor, noise, ramps, handling), made once.
fn campaign_log() -> Vec<u8> {
    use accelcal::simulate::{Simulation, SimulationConfig, csv};
    static LOG: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    let log = LOG.get_or_init(|| {
        let config =
            SimulationConfig { hold_s: 2.0, rest_s: 2.0, handling_s: 3.0, ..SimulationConfig::default() };
        let mut simulation = Simulation::new(&accelcal::plan::centrifuge12(), &config).unwrap();
        let mut text = csv::header(true).as_bytes().to_vec();
        while let Some(block) = simulation.next_block(10_000) {
            csv::write_block(&mut text, &block, true);
        }
        text
    });
    log.clone()
}

#[test]
fn random_chunks_equal_one_read() {
    let bytes = campaign_log();
    assert!(bytes.len() > 4 << 20, "the log should be large enough to be split: {} bytes", bytes.len());
    let (header, whole) = read_all(ReadOptions::default(), &bytes).unwrap();
    assert_eq!(header.channel_names(), ["ux", "uy", "uz"]);
    assert_eq!(whole.time_s.len(), whole.len());
    let (_, chunked) = read_random_chunks(&ReadOptions::default(), &bytes, 9, 1 << 18);
    assert_eq!(chunked, whole);
}

#[test]
fn chunking_does_not_change_detected_plateaus() {
    use accelcal::raw::detect::{DetectOptions, Detector};
    let bytes = campaign_log();
    let detect = |pieces: &[&[u8]]| {
        let mut reader = RawReader::new(ReadOptions::default());
        let mut detector = Detector::new(DetectOptions::default()).unwrap();
        for piece in pieces {
            detector.push(&reader.push(piece).unwrap()).unwrap();
        }
        detector.push(&reader.finish().unwrap()).unwrap();
        detector.finish().unwrap()
    };
    let whole = detect(&[&bytes]);
    assert!(whole.plateaus.len() >= 48, "at least the 48 steps: {}", whole.plateaus.len());
    let mut state = 77u64;
    let mut pieces = Vec::new();
    let mut rest = bytes.as_slice();
    while !rest.is_empty() {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let (piece, tail) = rest.split_at(((1 + state % 300_000) as usize).min(rest.len()));
        pieces.push(piece);
        rest = tail;
    }
    assert_eq!(detect(&pieces), whole, "random chunks");
    let (_, blocks) = ranged_blocks(&ReadOptions::default(), &bytes, 1 << 20, 1 << 20).unwrap();
    assert!(blocks.len() > 4, "{} blocks", blocks.len());
    let mut detector = Detector::new(DetectOptions::default()).unwrap();
    for block in &blocks {
        detector.push(block).unwrap();
    }
    assert_eq!(detector.finish().unwrap(), whole, "blocks of ranges merged in order");
}

/// Reads `bytes` as the CLI's threads and the page's workers do, through the core's
/// `OrderedRanges`: the first `first` bytes pushed, then ranges of `range` bytes, each cut at its
/// first and last line end and its whole lines parsed by a `RangeParser` (as a helper would, with
/// the layout as text), accepted newest first (each waits for those before it), merged in order.
fn ranged_blocks(
    options: &ReadOptions,
    bytes: &[u8],
    first: usize,
    range: usize,
) -> accelcal::Result<(ReaderHeader, Vec<SampleBlock>)> {
    use accelcal::raw::reader::{OrderedRanges, RangeParser};
    let mut merge = OrderedRanges::new(RawReader::new(options.clone()), 4);
    let first = first.min(bytes.len());
    let mut blocks = vec![merge.push(&bytes[..first])?];
    let parser = RangeParser::from_text(&merge.range_parser().expect("layout known").to_text())?;
    let mut ranges = bytes[first..].chunks(range.max(1)).peekable();
    let mut pending = Vec::new();
    loop {
        while let Some(block) = merge.next_block() {
            blocks.push(block?);
        }
        while ranges.peek().is_some() && merge.room() {
            let index = merge.hand_out().expect("room");
            pending.push((index, parser.parse_parts(ranges.next().expect("peeked"))));
        }
        let Some((index, parts)) = pending.pop() else { break };
        merge.accept(index, parts)?;
    }
    blocks.push(merge.finish()?);
    let header = merge.header().cloned().ok_or_else(|| accelcal::Error::data("no header"))?;
    Ok((header, blocks))
}

/// [`ranged_blocks`] joined.
fn read_in_ranges(
    options: &ReadOptions,
    bytes: &[u8],
    first: usize,
    range: usize,
) -> accelcal::Result<(ReaderHeader, SampleBlock)> {
    let (header, blocks) = ranged_blocks(options, bytes, first, range)?;
    let mut all = SampleBlock::default();
    for block in blocks {
        append_block(&mut all, block);
    }
    Ok((header, all))
}

#[test]
fn ranges_merged_in_order_equal_one_read() {
    let bytes = campaign_log();
    let whole = read_all(ReadOptions::default(), &bytes).unwrap();
    for (first, range) in [(1 << 20, 1 << 20), (70_000, 333_333), (2 << 20, 37), (100_000, 8 << 20)] {
        let ranged = read_in_ranges(&ReadOptions::default(), &bytes, first, range).unwrap();
        assert_eq!(ranged, whole, "first {first}, ranges of {range}");
    }
    // Labels: each range has its own table, renumbered in order of first appearance.
    let imucal = std::fs::read(IMUCAL_SESSION).unwrap();
    let options = ReadOptions { label: Some(ColumnRef::Name("part".into())), ..options() };
    let whole = read_all(options.clone(), &imucal).unwrap();
    for range in [1000, 4096, 50_000] {
        assert_eq!(read_in_ranges(&options, &imucal, 20_000, range).unwrap(), whole, "ranges of {range}");
    }
}

#[test]
fn ranges_report_the_errors_of_one_read() {
    let bytes = campaign_log();
    let line_end = |from: usize| from + bytes[from..].iter().position(|&b| b == b'\n').unwrap() + 1;
    // A bad number deep in the file, and a time that goes back at a range's first row.
    let mut bad_number = bytes.clone();
    let at = line_end(bytes.len() * 3 / 4);
    bad_number.splice(at..at, b"0.5,1.0,2.0,x\n".iter().copied());
    let mut time_back = bytes.clone();
    let at = line_end(3 << 20);
    time_back.splice(at..at, b"0.0,1.0,2.0,3.0\n".iter().copied());
    // The second range starts on the line end before the bad row: the row is the first the helper parses.
    let cut = at - (2 << 20) - 1;
    for (broken, expected) in [(&bad_number, "expected a number"), (&time_back, "the time goes back")] {
        let single = read_all(ReadOptions::default(), broken).unwrap_err();
        assert!(single.to_string().contains(expected), "{single}");
        // Cut so that the bad line is the first of a range's whole lines, and elsewhere.
        for range in [cut, 1 << 20, 777_777] {
            let ranged = read_in_ranges(&ReadOptions::default(), broken, 2 << 20, range).unwrap_err();
            assert_eq!(ranged, single, "ranges of {range}");
        }
    }
}
