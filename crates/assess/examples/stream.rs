//! Assess a CSV stream of samples with a model file, one line per spot.
//!
//! ```sh
//! cargo run --release -p hsa-assess --no-default-features --example stream -- MODEL.json < samples.csv
//! ```
//!
//! stdin: a log as `hsa assess` reads it (`hsa_assess::samples`: a header
//! naming the columns, `t,r,y` by default or `--t/--r/--y`, fields
//! separated by commas, semicolons or tabs; without a header, `r,y`), r and
//! y in `--units`, t in `--time-units`. stdout:
//! `spot,time_s,md,cv,severity_db,health,alarm`, one line per spot, its
//! time the log's first stamp plus the spot's start (as `hsa assess`); an
//! invalid, degenerate or standing spot has empty values and a note on
//! stderr; health and alarm are empty for a version-1 model. With
//! `--diagnoser FILE` (written by `hsa signatures` or `Diagnoser.save`)
//! each line ends with the fault named (empty for a spot not named). A malformed
//! line is reported on stderr with its line number and skipped; if every
//! line was malformed the exit status is 1. With a `t` column, the stamps
//! must be the model's sample time apart (within `--jitter` sample times,
//! the largest jitter reported): a gap is reported on stderr and its
//! samples count as missing (their spots invalid, times kept); a stamp off
//! that grid (another sample rate, time running backwards) stops the
//! stream with exit status 1.

use std::io::{BufRead, BufWriter, Write};
use std::process::ExitCode;

use hsa_assess::diagnosis::{Diagnoser, Fault};
use hsa_assess::samples::{self, ColumnNames, Columns, DEFAULT_NAMES};
use hsa_assess::sampling::{Clock, DEFAULT_JITTER, REPORTED_JITTER};
use hsa_assess::{Assessor, Spot, SpotOutcome, Stream};

const USAGE: &str = "usage: stream [OPTIONS] MODEL.json < samples.csv

Reads a log from stdin as hsa assess does: a header naming the columns
(t,r,y by default; without a header, r,y lines), then one sample per line.
Writes spot,time_s,md,cv,severity_db,health,alarm to stdout, one line
per spot (alarm is 1 or 0). Malformed lines are reported on stderr and
skipped; exit status 1 if no line was a sample, 2 for a bad command line,
model file or header. With a t column, a gap in the stamps makes its spots
invalid, and a stamp off the model's sample time stops the stream (exit
status 1).

options (as hsa fit/assess):
  --t NAME             time column (default t)
  --r NAME             command column (default r)
  --y NAME             measured position column (default y)
  --units UNIT         unit of r and y: m, mm or um (default m)
  --time-units UNIT    unit of t: s or ms (default s)
  --jitter X           tolerated stamp jitter, sample times (default 0.05)
  --diagnoser FILE     name the fault of each spot in alarm: a fault column";

/// A note on stderr; a closed stderr is not an error.
fn note(message: std::fmt::Arguments<'_>) {
    let _ = writeln!(std::io::stderr(), "stream: {message}");
}

/// The command line.
struct Options {
    model: String,
    t: String,
    r: String,
    y: String,
    length_unit: f64,
    time_unit: f64,
    jitter: f64,
    diagnoser: Option<String>,
}

impl Options {
    fn parse(args: &[String]) -> Result<Self, String> {
        let mut options = Options {
            model: String::new(),
            t: DEFAULT_NAMES.t.into(),
            r: DEFAULT_NAMES.r.into(),
            y: DEFAULT_NAMES.y.into(),
            length_unit: 1.0,
            time_unit: 1.0,
            jitter: DEFAULT_JITTER,
            diagnoser: None,
        };
        let mut model = None;
        let mut args = args.iter();
        while let Some(arg) = args.next() {
            let (flag, inline) = match arg.split_once('=') {
                Some((flag, value)) if flag.starts_with("--") => (flag, Some(value.to_string())),
                _ => (arg.as_str(), None),
            };
            if !flag.starts_with("--") {
                if model.replace(arg.clone()).is_some() {
                    return Err("one model file".into());
                }
                continue;
            }
            let value = match inline {
                Some(value) => value,
                None => args.next().ok_or(format!("{flag} needs a value"))?.clone(),
            };
            match flag {
                "--t" => options.t = value,
                "--r" => options.r = value,
                "--y" => options.y = value,
                "--units" => {
                    options.length_unit = samples::length_unit(&value).map_err(|e| e.to_string())?
                }
                "--time-units" => {
                    options.time_unit = samples::time_unit(&value).map_err(|e| e.to_string())?
                }
                "--jitter" => {
                    options.jitter = value
                        .parse()
                        .map_err(|_| format!("--jitter {value:?} is not a number"))?
                }
                "--diagnoser" => options.diagnoser = Some(value),
                _ => return Err(format!("unknown option {flag}")),
            }
        }
        options.model = model.ok_or("a model file")?;
        Ok(options)
    }

    fn names(&self) -> ColumnNames<'_> {
        ColumnNames {
            t: &self.t,
            r: &self.r,
            y: &self.y,
        }
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "-h" || a == "--help") {
        let _ = writeln!(std::io::stdout(), "{USAGE}");
        return ExitCode::SUCCESS;
    }
    let options = match Options::parse(&args) {
        Ok(options) => options,
        Err(err) => {
            let _ = writeln!(std::io::stderr(), "stream: {err}\n\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    let path = &options.model;
    let model = match Assessor::load(std::path::Path::new(path)) {
        Ok(model) => model,
        Err(err) => {
            note(format_args!("{path}: {err}"));
            return ExitCode::from(2);
        }
    };
    let diagnoser = match &options.diagnoser {
        None => None,
        Some(file) => match Diagnoser::load(std::path::Path::new(file)) {
            Ok(diagnoser) => Some(diagnoser),
            Err(err) => {
                note(format_args!("{file}: {err}"));
                return ExitCode::from(2);
            }
        },
    };
    let stream = match &diagnoser {
        Some(d) => Stream::with_diagnoser(&model, d),
        None => model.stream(),
    };
    let mut stream = match stream {
        Ok(stream) => stream,
        Err(err) => {
            note(format_args!("{path}: {err}"));
            return ExitCode::from(2);
        }
    };
    let mut clock = match Clock::new(model.config.sample_time, options.jitter) {
        Ok(clock) => clock,
        Err(err) => {
            note(format_args!("{err}"));
            return ExitCode::from(2);
        }
    };
    let stdout = std::io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    let fault = if diagnoser.is_some() { ",fault" } else { "" };
    if writeln!(out, "spot,time_s,md,cv,severity_db,health,alarm{fault}").is_err() {
        return ExitCode::FAILURE;
    }
    let mut columns = Columns::default().in_units(options.length_unit, options.time_unit);
    let (mut samples, mut malformed) = (0usize, 0usize);
    for (number, line) in std::io::stdin().lock().lines().enumerate() {
        let number = number + 1;
        let Ok(line) = line else {
            note(format_args!("line {number}: not text, skipped"));
            malformed += 1;
            continue;
        };
        if number == 1 {
            match Columns::from_header(&line, &options.names()) {
                Ok(Some(header)) => {
                    columns = header.in_units(options.length_unit, options.time_unit);
                    continue;
                }
                Ok(None) => {}
                Err(err) => {
                    note(format_args!("line 1: {err}"));
                    return ExitCode::from(2);
                }
            }
        }
        let sample = match columns.parse(&line) {
            Ok(sample) => sample,
            Err(err) => {
                note(format_args!("line {number}: {err}: {line:?}, skipped"));
                malformed += 1;
                continue;
            }
        };
        samples += 1;
        let Some(t) = sample.t else {
            let Some(spot) = stream.push(sample.r, sample.y) else {
                continue;
            };
            if write_spot(&mut out, &spot, diagnoser.as_ref()).is_err() {
                return ExitCode::FAILURE;
            }
            continue;
        };
        // the spots a stamp completes (a gap's as well), their times the stamps'
        let mut written = Ok(());
        let pushed = stream.push_stamped(&mut clock, t, sample.r, sample.y, |spot| {
            if written.is_ok() {
                written = write_spot(&mut out, &spot, diagnoser.as_ref());
            }
        });
        if written.is_err() {
            return ExitCode::FAILURE;
        }
        match pushed {
            Ok(0) => {}
            Ok(missing) => note(format_args!(
                "line {number}: a gap, {missing} samples missing before t = {t} s: \
                 their spots are invalid"
            )),
            Err(err) => {
                note(format_args!(
                    "line {number}: {err}; stopped: the stamps must be the model's sample \
                     time ({} s) apart",
                    model.config.sample_time
                ));
                let _ = out.flush();
                return ExitCode::FAILURE;
            }
        }
    }
    if out.flush().is_err() {
        return ExitCode::FAILURE;
    }
    if clock.jitter() > REPORTED_JITTER {
        note(format_args!(
            "the stamps jitter by up to {:.1} % of the sample time (accepted up to {} %, --jitter)",
            100.0 * clock.jitter(),
            100.0 * options.jitter
        ));
    }
    if samples == 0 && malformed > 0 {
        note(format_args!("no line of the input was a sample"));
        return ExitCode::FAILURE;
    }
    ExitCode::SUCCESS
}

/// One line of stdout for a spot, its time after the log's `first` stamp
/// (an invalid, degenerate or standing one also a note on stderr).
fn write_spot(
    out: &mut impl Write,
    spot: &Spot,
    diagnoser: Option<&Diagnoser>,
) -> std::io::Result<()> {
    let named = |fault: Option<Fault>| match (diagnoser, fault) {
        (None, _) => String::new(),
        (Some(d), Some(f)) => format!(",{}", d.label(f)),
        (Some(_), None) => ",".into(),
    };
    let time = spot.time;
    match spot.outcome {
        SpotOutcome::Assessed {
            md,
            cv,
            severity,
            health,
            alarm,
            fault,
        } => {
            let health = health.map_or(String::new(), |h| h.to_string());
            let alarm = alarm.map_or("", |a| if a { "1" } else { "0" });
            let fault = named(fault);
            writeln!(
                out,
                "{},{},{md},{cv},{severity},{health},{alarm}{fault}",
                spot.index, time
            )
        }
        SpotOutcome::Invalid { bad_samples } => {
            note(format_args!(
                "spot {}: {bad_samples} bad samples (not finite, or beyond 100 training spans)",
                spot.index
            ));
            writeln!(out, "{},{},,,,,{}", spot.index, time, named(None))
        }
        SpotOutcome::Degenerate => {
            note(format_args!("spot {}: degenerate window", spot.index));
            writeln!(out, "{},{},,,,,{}", spot.index, time, named(None))
        }
        SpotOutcome::Standing => {
            note(format_args!(
                "spot {}: the axis stands still, not assessed",
                spot.index
            ));
            writeln!(out, "{},{},,,,,{}", spot.index, time, named(None))
        }
    }
}
