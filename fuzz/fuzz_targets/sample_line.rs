//! `Columns::from_header` on the input's first line and `Columns::parse`
//! (with the header's columns, and with the default `r,y` columns) on every
//! line after it (the bytes UTF-8-lossy). Never a panic, and the answers
//! must agree with the lines: a header names distinct columns inside its
//! field count; an Ok sample came from a line of exactly that many fields,
//! holding the numbers of its r, y (and t) fields; a FieldCount error gives
//! the line's real field count; a NotANumber error names a wanted field
//! that does not parse.
#![no_main]

use hsa_assess::samples::{Columns, DEFAULT_NAMES, LineError};
use libfuzzer_sys::fuzz_target;

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

fn check(columns: &Columns, line: &str) {
    let result = columns.parse(line);
    let fields: Vec<&str> = line.trim_end_matches(['\r', '\n']).split(',').collect();
    let number = |i: usize| fields[i].trim().parse::<f64>();
    match result {
        Ok(sample) => {
            assert_eq!(
                fields.len(),
                columns.count,
                "{line:?}: Ok with a wrong count"
            );
            assert!(same(sample.r, number(columns.r).unwrap()), "{line:?}: r");
            assert!(same(sample.y, number(columns.y).unwrap()), "{line:?}: y");
            match (columns.t, sample.t) {
                (Some(i), Some(t)) => assert!(same(t, number(i).unwrap()), "{line:?}: t"),
                (None, None) => {}
                other => panic!("{line:?}: t {other:?}"),
            }
        }
        Err(LineError::FieldCount { found, expected }) => {
            assert_eq!(found, fields.len(), "{line:?}: found");
            assert_eq!(expected, columns.count, "{line:?}: expected");
            assert_ne!(found, expected, "{line:?}: count error on the right count");
        }
        Err(LineError::NotANumber { field }) => {
            assert!(
                field >= 1 && field <= columns.count.min(fields.len()),
                "{line:?}"
            );
            let i = field - 1;
            assert!(
                i == columns.r || i == columns.y || Some(i) == columns.t,
                "{line:?}: field {field} is not wanted"
            );
            assert!(number(i).is_err(), "{line:?}: field {field} parses");
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let mut lines = text.split_inclusive('\n');
    let header = lines.next().unwrap_or("");
    // the default names (t, r, y): an error for a header without r or y,
    // None for a line of numbers (no header)
    let parsed = Columns::from_header(header, &DEFAULT_NAMES).ok().flatten();
    if let Some(c) = parsed {
        assert!(
            c.r != c.y && Some(c.r) != c.t && Some(c.y) != c.t,
            "{header:?}: {c:?}"
        );
        assert!(c.r < c.count && c.y < c.count, "{header:?}: {c:?}");
        assert!(c.t.is_none_or(|t| t < c.count), "{header:?}: {c:?}");
    }
    let columns = parsed.unwrap_or_default();
    check(&columns, header);
    for line in lines {
        check(&columns, line);
        check(&Columns::default(), line);
    }
});
