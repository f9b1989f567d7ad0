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

/// A column named like a temperature in °C is the temperature, and no channel; `--temperature-column`
/// names one; kelvin and fahrenheit columns are not taken; a bad cell names its line and column.
#[test]
fn reads_a_temperature_column() {
    for name in ["temperature_c", "temp", "Temp_C", "Temperature [°C]", "sensor_temp", "temp_degC"] {
        let text = format!("t,{name},x,y,z\n0,25.5,1,2,3\n0.5,26.5,4,5,6\n");
        let (header, block) = read(ReadOptions::default(), &text).unwrap();
        assert_eq!(header.temperature_column, Some(1), "{name}");
        assert_eq!(header.channels, [2, 3, 4], "{name}");
        assert_eq!(block.temperature_c, vec![25.5, 26.5], "{name}");
        assert!(header.describe().contains("temperature: column"), "{name}");
    }
    for name in ["temperature_k", "temp [F]", "tempo", "attempt"] {
        let text = format!("t,x,y,z,{name}\n0,1,2,3,300\n");
        let (header, block) = read(ReadOptions::default(), &text).unwrap();
        assert_eq!(header.temperature_column, None, "{name}");
        assert!(block.temperature_c.is_empty(), "{name}");
    }
    let given = ReadOptions {
        temperature: TemperatureSource::Column(ColumnRef::Name("chip".into())),
        ..ReadOptions::default()
    };
    let (header, block) = read(given, "t,x,y,z,chip\n0,1,2,3,-40\n1,1,2,3,-39.5\n").unwrap();
    assert_eq!((header.temperature_column, block.temperature_c), (Some(4), vec![-40.0, -39.5]));
    let none = ReadOptions { temperature: TemperatureSource::None, ..ReadOptions::default() };
    let (header, _) = read(none, "t,x,y,z,temp\n0,1,2,3,20\n").unwrap();
    assert_eq!(header.temperature_column, None);
    let clash = ReadOptions {
        temperature: TemperatureSource::Column(ColumnRef::Name("t".into())),
        ..ReadOptions::default()
    };
    let error = read(clash, "t,x,y,z\n0,1,2,3\n").unwrap_err().to_string();
    assert!(error.contains("temperature column"), "{error}");
    let named = ReadOptions {
        temperature: TemperatureSource::Column(ColumnRef::Name("temp".into())),
        ..ReadOptions::default()
    };
    let error = read(named, "t,x,y,z,temp\n0,1,2,3,20\n1,1,2,3,warm\n").unwrap_err();
    assert_eq!(error, Error::parse(3, Some(5), "expected a number, found \"warm\""));
}

/// A range parser handed to another worker carries the temperature column and gives the same rows.
#[test]
fn ranges_carry_the_temperature() {
    let mut text = String::from("t,x,y,z,temp\n");
    for i in 0..2000 {
        text.push_str(&format!("{i},1,2,3,{}\n", 20.0 + i as f64 / 8.0));
    }
    let text = text.as_str();
    let (_, whole) = read(ReadOptions::default(), text).unwrap();
    let mut reader = RawReader::new(ReadOptions::default());
    let cut = text.find("\n1000,").unwrap() + 1;
    let first = reader.push(&text.as_bytes()[..cut]).unwrap();
    let parser = RangeParser::from_text(&reader.range_parser().unwrap().to_text()).unwrap();
    let mut range = parser.parse(&text.as_bytes()[cut..]);
    assert_eq!(range.temperature_c[..2], [145.0, 145.125]);
    let mut all = first;
    append_block(&mut all, reader.push_parsed(&mut range).unwrap());
    append_block(&mut all, reader.finish().unwrap());
    assert_eq!(all.temperature_c, whole.temperature_c);
}
