//! Samples as CSV text lines, for streaming on an edge device (the `stream`
//! example): a header names the columns (`r,y`, `t,r,y`, or any set that
//! holds `r` and `y`, such as `hsa simulate --csv`'s `t,r,y,x,force,current`);
//! each later line is one sample. No allocation per line.

/// Where r, y (and t, if present) are in a line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Columns {
    /// Column of the command r.
    pub r: usize,
    /// Column of the measured position y.
    pub y: usize,
    /// Column of the time stamp, if any.
    pub t: Option<usize>,
    /// Number of columns a line must have.
    pub count: usize,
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
    /// Headerless `r,y` lines.
    fn default() -> Self {
        Self {
            r: 0,
            y: 1,
            t: None,
            count: 2,
        }
    }
}

impl Columns {
    /// The columns named by a header line (names are trimmed and compared
    /// without case); `None` if it does not name both `r` and `y` (then the
    /// line is data, or malformed).
    pub fn from_header(line: &str) -> Option<Self> {
        let (mut r, mut y, mut t, mut count) = (None, None, None, 0);
        for (i, name) in line.trim_end_matches(['\r', '\n']).split(',').enumerate() {
            count += 1;
            let name = name.trim();
            if name.eq_ignore_ascii_case("r") {
                r = r.or(Some(i));
            } else if name.eq_ignore_ascii_case("y") {
                y = y.or(Some(i));
            } else if name.eq_ignore_ascii_case("t") {
                t = t.or(Some(i));
            }
        }
        Some(Self {
            r: r?,
            y: y?,
            t,
            count,
        })
    }

    /// One data line as a sample. Non-finite numbers ("nan", "inf") are
    /// samples (the stream reports their spot invalid); text is an error.
    pub fn parse(&self, line: &str) -> Result<Sample, LineError> {
        let line = line.trim_end_matches(['\r', '\n']);
        let (mut r, mut y, mut t) = (f64::NAN, f64::NAN, None);
        let mut found = 0;
        for (i, field) in line.split(',').enumerate() {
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
                r = value;
            }
            if i == self.y {
                y = value;
            }
            if Some(i) == self.t {
                t = Some(value);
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

    #[test]
    fn headers_name_the_columns() {
        assert_eq!(Columns::from_header("r,y"), Some(Columns::default()));
        let sim = Columns::from_header("t,r,y,x,force,current\n").unwrap();
        assert_eq!((sim.t, sim.r, sim.y, sim.count), (Some(0), 1, 2, 6));
        let spaced = Columns::from_header(" T , R ,Y\r").unwrap();
        assert_eq!((spaced.t, spaced.r, spaced.y), (Some(0), 1, 2));
        assert_eq!(Columns::from_header("0.1,0.2"), None);
        assert_eq!(Columns::from_header("time,command"), None);
    }

    #[test]
    fn lines_parse_or_say_why_not() {
        let c = Columns::from_header("t,r,y").unwrap();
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
    }
}
