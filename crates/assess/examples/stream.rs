//! Assess a CSV stream of samples with a model file, one line per spot.
//!
//! ```sh
//! cargo run --release -p hsa-assess --example stream -- MODEL.json < samples.csv
//! ```
//!
//! stdin: a header `r,y`, then one sample per line (SI units). stdout:
//! `spot,time_s,md,cv`, one line per spot (an invalid or degenerate spot
//! has empty md and cv and a note on stderr). A malformed line is reported
//! on stderr with its line number and skipped.

use std::io::{BufRead, BufWriter, Write};
use std::process::ExitCode;

use hsa_assess::{Assessor, SpotOutcome};

fn main() -> ExitCode {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: stream MODEL.json < samples.csv");
        return ExitCode::from(2);
    };
    let model = match std::fs::read_to_string(&path)
        .map_err(|e| e.to_string())
        .and_then(|text| Assessor::from_json(&text).map_err(|e| e.to_string()))
    {
        Ok(model) => model,
        Err(err) => {
            eprintln!("stream: {path}: {err}");
            return ExitCode::from(2);
        }
    };
    let mut stream = model.stream().unwrap();
    let stdout = std::io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    if writeln!(out, "spot,time_s,md,cv").is_err() {
        return ExitCode::FAILURE;
    }
    for (number, line) in std::io::stdin().lock().lines().enumerate() {
        let number = number + 1;
        let Ok(line) = line else {
            eprintln!("stream: line {number}: not text, skipped");
            continue;
        };
        if number == 1 && line.trim() == "r,y" {
            continue;
        }
        let parsed: Option<(f64, f64)> = line
            .split_once(',')
            .and_then(|(r, y)| Some((r.trim().parse().ok()?, y.trim().parse().ok()?)));
        let Some((r, y)) = parsed else {
            eprintln!("stream: line {number}: malformed {line:?}, skipped");
            continue;
        };
        let Some(spot) = stream.push(r, y) else {
            continue;
        };
        let written = match spot.outcome {
            SpotOutcome::Assessed { md, cv } => {
                writeln!(out, "{},{},{md},{cv}", spot.index, spot.time)
            }
            SpotOutcome::Invalid { bad_samples } => {
                eprintln!(
                    "stream: spot {}: {bad_samples} non-finite samples",
                    spot.index
                );
                writeln!(out, "{},{},,", spot.index, spot.time)
            }
            SpotOutcome::Degenerate => {
                eprintln!("stream: spot {}: degenerate window", spot.index);
                writeln!(out, "{},{},,", spot.index, spot.time)
            }
        };
        if written.is_err() {
            return ExitCode::FAILURE;
        }
    }
    if out.flush().is_err() {
        return ExitCode::FAILURE;
    }
    ExitCode::SUCCESS
}
