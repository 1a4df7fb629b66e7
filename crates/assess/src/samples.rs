//! How a logged run is laid out as text: the one contract of `hsa.read_log`
//! (and so `hsa fit` / `hsa assess`) and of the `stream` example. A header
//! line names the columns, fields are separated by commas (or, in a header
//! without a comma, by semicolons or tabs), the columns of t, r and y are
//! found by name ([`find_column`]), r and y are in a length unit and t in a
//! time unit ([`LENGTH_UNITS`], [`TIME_UNITS`]). [`Columns`] parses each
//! later line as one sample with no allocation.

use crate::error::{AssessError, Result};

/// The default column names of the time stamps, the command and the
/// measured position (`hsa simulate --csv` writes `t,r,y,...`).
pub const DEFAULT_NAMES: ColumnNames<'static> = ColumnNames {
    t: "t",
    r: "r",
    y: "y",
};

/// Units of r and y, in metres per unit.
pub const LENGTH_UNITS: [(&str, f64); 3] = [("m", 1.0), ("mm", 1e-3), ("um", 1e-6)];

/// Units of t, in seconds per unit.
pub const TIME_UNITS: [(&str, f64); 2] = [("s", 1.0), ("ms", 1e-3)];

/// Metres per unit of `name` (one of [`LENGTH_UNITS`]).
pub fn length_unit(name: &str) -> Result<f64> {
    unit(&LENGTH_UNITS, name, "units", "must be m, mm or um")
}

/// Seconds per unit of `name` (one of [`TIME_UNITS`]).
pub fn time_unit(name: &str) -> Result<f64> {
    unit(&TIME_UNITS, name, "time_units", "must be s or ms")
}

fn unit(
    table: &[(&str, f64)],
    name: &str,
    setting: &'static str,
    reason: &'static str,
) -> Result<f64> {
    table
        .iter()
        .find(|(unit, _)| *unit == name)
        .map(|(_, scale)| *scale)
        .ok_or_else(|| AssessError::InvalidSetting {
            name: setting,
            value: format!("{name:?}"),
            reason,
        })
}

/// The names of the t, r and y columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ColumnNames<'a> {
    pub t: &'a str,
    pub r: &'a str,
    pub y: &'a str,
}

/// The field separator of a header line: a comma, unless the header has
/// none and a semicolon or a tab instead.
pub fn delimiter(header: &str) -> char {
    if !header.contains(',') {
        for candidate in [';', '\t'] {
            if header.contains(candidate) {
                return candidate;
            }
        }
    }
    ','
}

/// The index of column `name` in `header` (names trimmed): the column of
/// exactly that name, else the one column whose name differs only in case
/// (`T,R,Y` for `t,r,y`). A name found in no column, in two, or (without
/// an exact match) in two differing only in case is an error naming the
/// columns there are. `named_with` is the option that named a column
/// other than the method's signals (`"aux= (hsa fit/assess --aux)"`), for
/// the message when it is missing; `None` for t, r and y, whose message
/// says how to name them.
pub fn find_column<S: AsRef<str>>(
    header: &[S],
    name: &str,
    named_with: Option<&str>,
) -> Result<usize> {
    let names = || {
        header
            .iter()
            .map(|h| h.as_ref().trim())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let matching = |same: &dyn Fn(&str) -> bool| {
        header
            .iter()
            .enumerate()
            .filter(|(_, h)| same(h.as_ref().trim()))
            .map(|(i, _)| i)
            .collect::<Vec<_>>()
    };
    let exact = matching(&|h| h == name);
    let found = if exact.is_empty() {
        matching(&|h| h.eq_ignore_ascii_case(name))
    } else {
        exact
    };
    match found.as_slice() {
        [index] => Ok(*index),
        [] => Err(AssessError::Column {
            name: name.to_string(),
            detail: match named_with {
                Some(option) => format!(
                    "not in the header (columns: {}); it is named with {option}",
                    names()
                ),
                None => format!(
                    "not in the header (columns: {}); name the columns with t=, r=, y= \
                     (or error=, a tracking error r - y, in place of y; hsa fit/assess: --t, \
                     --r, --y or --error; the stream example: --t, --r, --y)",
                    names()
                ),
            },
        }),
        _ => Err(AssessError::Column {
            name: name.to_string(),
            detail: format!(
                "appears more than once in the header (columns: {}): which one is meant is not \
                 clear; rename the others",
                names()
            ),
        }),
    }
}

/// Where r, y (and t, if present) are in a line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Columns {
    /// Column of the command r.
    pub r: usize,
    /// Column of the measured position y.
    pub y: usize,
    /// Column of the time stamp, if any.
    pub t: Option<usize>,
    /// Number of columns a line must have.
    pub count: usize,
    /// The field separator.
    pub delimiter: char,
    /// Metres per unit of r and y.
    pub length_unit: f64,
    /// Seconds per unit of t.
    pub time_unit: f64,
}

/// One parsed sample (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time stamp, s, if the lines carry one.
    pub t: Option<f64>,
    /// Command r, m.
    pub r: f64,
    /// Measured position y, m.
    pub y: f64,
}

/// Why a line is not a sample.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LineError {
    /// The line has the wrong number of fields.
    #[error("{found} fields, expected {expected}")]
    FieldCount { found: usize, expected: usize },
    /// A field is not a number.
    #[error("field {field} is not a number")]
    NotANumber { field: usize },
}

impl Default for Columns {
    /// Headerless `r,y` lines in SI.
    fn default() -> Self {
        Self {
            r: 0,
            y: 1,
            t: None,
            count: 2,
            delimiter: ',',
            length_unit: 1.0,
            time_unit: 1.0,
        }
    }
}

impl Columns {
    /// The columns of a header line: r and y by name (an error if either
    /// is not there, [`find_column`]), t by name if the header has it (with
    /// a name other than the default `t`, it must); `Ok(None)` if every
    /// field of the line is a number (no header: the line is data, `r,y`,
    /// which only the default names allow). A UTF-8 byte-order mark before
    /// the header is not part of its first name (a spreadsheet's CSV);
    /// names that pick one column for two of t, r and y are an error.
    pub fn from_header(line: &str, names: &ColumnNames<'_>) -> Result<Option<Self>> {
        let line = line.trim_end_matches(['\r', '\n']);
        let line = line.strip_prefix('\u{feff}').unwrap_or(line);
        let delimiter = delimiter(line);
        let header: Vec<&str> = line.split(delimiter).collect();
        if header.iter().all(|h| h.trim().parse::<f64>().is_ok()) {
            return if *names == DEFAULT_NAMES {
                Ok(None)
            } else {
                Err(AssessError::Column {
                    name: names.r.to_string(),
                    detail: "the first line is not a header naming the columns".into(),
                })
            };
        }
        let r = find_column(&header, names.r, None)?;
        let y = find_column(&header, names.y, None)?;
        let t = match find_column(&header, names.t, None) {
            Ok(t) => Some(t),
            Err(_) if names.t == DEFAULT_NAMES.t => None,
            Err(err) => return Err(err),
        };
        for (column, name, other, other_name) in [
            (Some(r), names.r, Some(y), names.y),
            (t, names.t, Some(r), names.r),
            (t, names.t, Some(y), names.y),
        ] {
            if column.is_some() && column == other {
                return Err(AssessError::Column {
                    name: name.to_string(),
                    detail: format!(
                        "it is column {} of the header, which {other_name:?} names too: \
                         t, r and y are three columns",
                        column.unwrap_or(0)
                    ),
                });
            }
        }
        Ok(Some(Self {
            r,
            y,
            t,
            count: header.len(),
            delimiter,
            ..Self::default()
        }))
    }

    /// The same columns read in `length_unit` m and `time_unit` s per
    /// unit (`hsa.read_log`'s `units=`, `time_units=`).
    pub fn in_units(self, length_unit: f64, time_unit: f64) -> Self {
        Self {
            length_unit,
            time_unit,
            ..self
        }
    }

    /// One data line as a sample in SI. Non-finite numbers ("nan", "inf")
    /// are samples (the stream reports their spot invalid); text is an
    /// error.
    pub fn parse(&self, line: &str) -> Result<Sample, LineError> {
        let line = line.trim_end_matches(['\r', '\n']);
        let (mut r, mut y, mut t) = (f64::NAN, f64::NAN, None);
        let mut found = 0;
        for (i, field) in line.split(self.delimiter).enumerate() {
            found += 1;
            if i >= self.count {
                continue;
            }
            let wanted = i == self.r || i == self.y || Some(i) == self.t;
            if !wanted {
                continue;
            }
            let value: f64 = field
                .trim()
                .parse()
                .map_err(|_| LineError::NotANumber { field: i + 1 })?;
            if i == self.r {
                r = value * self.length_unit;
            }
            if i == self.y {
                y = value * self.length_unit;
            }
            if Some(i) == self.t {
                t = Some(value * self.time_unit);
            }
        }
        if found != self.count {
            return Err(LineError::FieldCount {
                found,
                expected: self.count,
            });
        }
        Ok(Sample { t, r, y })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(line: &str) -> Option<Columns> {
        Columns::from_header(line, &DEFAULT_NAMES).unwrap()
    }

    #[test]
    fn headers_name_the_columns() {
        let plain = header("r,y").unwrap();
        assert_eq!((plain.r, plain.y, plain.t, plain.count), (0, 1, None, 2));
        let sim = header("t,r,y,x,force,current\n").unwrap();
        assert_eq!((sim.t, sim.r, sim.y, sim.count), (Some(0), 1, 2, 6));
        let spaced = header(" T , R ,Y\r").unwrap();
        assert_eq!((spaced.t, spaced.r, spaced.y), (Some(0), 1, 2));
        let tabs = header("t\tr\ty").unwrap();
        assert_eq!((tabs.delimiter, tabs.y), ('\t', 2));
        assert_eq!(header("t;r;y").unwrap().delimiter, ';');
        assert_eq!(header("0.1,0.2"), None);
        let err = Columns::from_header("time,command", &DEFAULT_NAMES).unwrap_err();
        assert!(err.to_string().contains("columns: time, command"), "{err}");
        let named = ColumnNames {
            t: "time",
            r: "cmd",
            y: "pos",
        };
        let renamed = Columns::from_header("time,cmd,pos", &named)
            .unwrap()
            .unwrap();
        assert_eq!((renamed.t, renamed.r, renamed.y), (Some(0), 1, 2));
        // a named time column must be there; data without a header too
        assert!(Columns::from_header("cmd,pos", &named).is_err());
        assert!(Columns::from_header("0.1,0.2", &named).is_err());
        // a spreadsheet's byte-order mark is not part of the first name
        // (it dropped the time column)
        let marked = header("\u{feff}t,r,y").unwrap();
        assert_eq!((marked.t, marked.r, marked.y), (Some(0), 1, 2));
        assert!(header("\u{feff}r,y").is_some());
        // one column for two signals
        for (t, r, y) in [
            ("t", "pos", "pos"),
            ("pos", "cmd", "pos"),
            ("cmd", "cmd", "pos"),
        ] {
            let err = Columns::from_header("t,cmd,pos", &ColumnNames { t, r, y }).unwrap_err();
            assert!(
                err.to_string().contains("three columns"),
                "{t} {r} {y}: {err}"
            );
        }
    }

    #[test]
    fn a_column_is_found_exactly_else_by_case() {
        assert_eq!(find_column(&["t", "T", "r"], "T", None).unwrap(), 1);
        assert_eq!(find_column(&[" Y "], "y", None).unwrap(), 0);
        let twice = find_column(&["y", "r", "y"], "y", None)
            .unwrap_err()
            .to_string();
        assert!(twice.contains("more than once"), "{twice}");
        let cased = find_column(&["Y", "r", "yy", "y "], "Y", None).unwrap();
        assert_eq!(cased, 0);
        assert!(find_column(&["Y", "r"], "YY", None).is_err());
        assert!(find_column(&["Pos", "POS"], "pos", None).is_err());
    }

    #[test]
    fn a_missing_column_says_what_named_it() {
        let header = ["t", "r", "y", "current (A)"];
        let signal = find_column(&header, "x", None).unwrap_err().to_string();
        assert!(signal.ends_with("--t, --r, --y)"), "{signal}");
        let extra = find_column(&header, "current", Some("aux= (hsa fit/assess --aux)"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            extra,
            "column \"current\": not in the header (columns: t, r, y, current (A)); \
             it is named with aux= (hsa fit/assess --aux)"
        );
    }

    #[test]
    fn units_have_names() {
        assert_eq!(length_unit("mm").unwrap(), 1e-3);
        assert_eq!(time_unit("ms").unwrap(), 1e-3);
        assert!(
            length_unit("inch")
                .unwrap_err()
                .to_string()
                .contains("units")
        );
        assert!(time_unit("h").is_err());
    }

    #[test]
    fn lines_parse_or_say_why_not() {
        let c = header("t,r,y").unwrap();
        assert_eq!(
            c.parse("0.5,0.01,-0.02\r\n"),
            Ok(Sample {
                t: Some(0.5),
                r: 0.01,
                y: -0.02
            })
        );
        assert!(c.parse("0.5,nan,1").unwrap().r.is_nan());
        assert_eq!(
            c.parse("0.5,0.01"),
            Err(LineError::FieldCount {
                found: 2,
                expected: 3
            })
        );
        assert_eq!(
            c.parse("0.5,abc,1"),
            Err(LineError::NotANumber { field: 2 })
        );
        assert!(Columns::default().parse("").is_err());
        let mm = header("t\tr\ty").unwrap().in_units(1e-3, 1e-3);
        let s = mm.parse("20\t1\t-2").unwrap();
        assert_eq!((s.t, s.r, s.y), (Some(20.0 * 1e-3), 1e-3, -2.0 * 1e-3));
    }
}
