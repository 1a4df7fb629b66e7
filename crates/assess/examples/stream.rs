//! Assess a CSV stream of samples with a model file, one line per spot.
//!
//! ```sh
//! cargo run --release -p hsa-assess --no-default-features --example stream -- MODEL.json < samples.csv
//! ```
//!
//! stdin: an optional header naming the columns (`r,y`, `t,r,y`, or any
//! header with `r` and `y`, such as `hsa simulate --csv` writes), then one
//! sample per line (SI units; without a header, `r,y`). stdout:
//! `spot,time_s,md,cv,severity_db,health,alarm`, one line per spot (an
//! invalid or degenerate spot has empty values and a note on stderr; health
//! and alarm are empty for a version-1 model). A malformed line is reported
//! on stderr with its line number and skipped; if every line was
//! malformed the exit status is 1. With a `t` column, the stamps must be
//! the model's sample time apart: a gap is reported on stderr and its
//! samples count as missing (their spots invalid, times kept); a stamp off
//! that grid (another sample rate, time running backwards) stops the
//! stream with exit status 1.

use std::io::{BufRead, BufWriter, Write};
use std::process::ExitCode;

use hsa_assess::samples::Columns;
use hsa_assess::sampling::{Clock, DEFAULT_JITTER};
use hsa_assess::{Assessor, Spot, SpotOutcome};

const USAGE: &str = "usage: stream MODEL.json < samples.csv

Reads samples from stdin: an optional header naming the columns (r,y or
t,r,y, or any header with r and y), then one sample per line, in SI units.
Writes spot,time_s,md,cv,severity_db,health,alarm to stdout, one line
per spot (alarm is 1 or 0). Malformed lines are
reported on stderr and skipped; exit status 1 if no line was a sample,
2 for a bad command line or model file. With a t column, a gap in the
stamps makes its spots invalid, and a stamp off the model's sample time
stops the stream (exit status 1).";

/// A note on stderr; a closed stderr is not an error.
fn note(message: std::fmt::Arguments<'_>) {
    let _ = writeln!(std::io::stderr(), "stream: {message}");
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "-h" || a == "--help") {
        let _ = writeln!(std::io::stdout(), "{USAGE}");
        return ExitCode::SUCCESS;
    }
    let [path] = args.as_slice() else {
        let _ = writeln!(std::io::stderr(), "{USAGE}");
        return ExitCode::from(2);
    };
    let model = match Assessor::load(std::path::Path::new(path)) {
        Ok(model) => model,
        Err(err) => {
            note(format_args!("{path}: {err}"));
            return ExitCode::from(2);
        }
    };
    let mut stream = match model.stream() {
        Ok(stream) => stream,
        Err(err) => {
            note(format_args!("{path}: {err}"));
            return ExitCode::from(2);
        }
    };
    let stdout = std::io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    if writeln!(out, "spot,time_s,md,cv,severity_db,health,alarm").is_err() {
        return ExitCode::FAILURE;
    }
    let mut columns = Columns::default();
    let mut clock: Option<Clock> = None;
    let (mut samples, mut malformed) = (0usize, 0usize);
    for (number, line) in std::io::stdin().lock().lines().enumerate() {
        let number = number + 1;
        let Ok(line) = line else {
            note(format_args!("line {number}: not text, skipped"));
            malformed += 1;
            continue;
        };
        if number == 1
            && let Some(header) = Columns::from_header(&line)
        {
            columns = header;
            if columns.t.is_some() {
                match Clock::new(model.config.sample_time, DEFAULT_JITTER) {
                    Ok(started) => clock = Some(started),
                    Err(err) => {
                        note(format_args!("{path}: {err}"));
                        return ExitCode::from(2);
                    }
                }
            }
            continue;
        }
        let sample = match columns.parse(&line) {
            Ok(sample) => sample,
            Err(err) => {
                note(format_args!("line {number}: {err}: {line:?}, skipped"));
                malformed += 1;
                continue;
            }
        };
        if let (Some(clock), Some(t)) = (clock.as_mut(), sample.t) {
            match clock.tick(t) {
                Ok(0) => {}
                Ok(missing) => {
                    note(format_args!(
                        "line {number}: a gap, {missing} samples missing before t = {t} s: \
                         their spots are invalid"
                    ));
                    for _ in 0..missing {
                        if let Some(spot) = stream.push(f64::NAN, f64::NAN)
                            && write_spot(&mut out, &spot).is_err()
                        {
                            return ExitCode::FAILURE;
                        }
                    }
                }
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
        samples += 1;
        let Some(spot) = stream.push(sample.r, sample.y) else {
            continue;
        };
        if write_spot(&mut out, &spot).is_err() {
            return ExitCode::FAILURE;
        }
    }
    if out.flush().is_err() {
        return ExitCode::FAILURE;
    }
    if samples == 0 && malformed > 0 {
        note(format_args!("no line of the input was a sample"));
        return ExitCode::FAILURE;
    }
    ExitCode::SUCCESS
}

/// One line of stdout for a spot (an invalid or degenerate one also a
/// note on stderr).
fn write_spot(out: &mut impl Write, spot: &Spot) -> std::io::Result<()> {
    match spot.outcome {
        SpotOutcome::Assessed {
            md,
            cv,
            severity,
            health,
            alarm,
        } => {
            let health = health.map_or(String::new(), |h| h.to_string());
            let alarm = alarm.map_or("", |a| if a { "1" } else { "0" });
            writeln!(
                out,
                "{},{},{md},{cv},{severity},{health},{alarm}",
                spot.index, spot.time
            )
        }
        SpotOutcome::Invalid { bad_samples } => {
            note(format_args!(
                "spot {}: {bad_samples} non-finite samples",
                spot.index
            ));
            writeln!(out, "{},{},,,,,", spot.index, spot.time)
        }
        SpotOutcome::Degenerate => {
            note(format_args!("spot {}: degenerate window", spot.index));
            writeln!(out, "{},{},,,,,", spot.index, spot.time)
        }
    }
}
