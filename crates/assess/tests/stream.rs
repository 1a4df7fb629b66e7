//! The streaming assessor against the batch one, its handling of bad
//! samples, and model files that must not load.
#![cfg(feature = "train")]
#![allow(clippy::needless_range_loop)]

mod common;

use common::{model, simulate, unsealed};
use hsa_assess::{Assessment, Assessor, Spot, SpotOutcome};
use hsa_plant::Scenario;

/// The spots of a fresh stream over `r`, `y`.
fn streamed(r: &[f64], y: &[f64]) -> Vec<Spot> {
    let mut stream = model().stream().unwrap();
    r.iter()
        .zip(y)
        .filter_map(|(r, y)| stream.push(*r, *y))
        .collect()
}

/// The batch's spot `k` as the stream reports it.
fn assessed(batch: &Assessment, k: usize) -> SpotOutcome {
    SpotOutcome::Assessed {
        md: batch.md[k],
        cv: batch.cv[k],
        severity: batch.severity[k],
        health: batch.health.as_ref().map(|h| h[k]),
        alarm: batch.alarm.as_ref().map(|a| a[k]),
        fault: None,
    }
}

#[test]
fn a_stream_with_a_diagnoser_names_spots_as_the_batch() {
    use hsa_assess::Stream;
    let diagnoser = common::diagnoser();
    let run = simulate(Scenario::Leakage, 22);
    // spot 40, in alarm, invalid: its probabilities are NaN (they were the
    // spot before's)
    let mut y = run.y.clone();
    y[2000] = f64::NAN;
    let batch = model().assess(&run.r, &y).unwrap();
    let (faults, probabilities) = diagnoser
        .name(
            batch.deviation.as_ref().unwrap().view(),
            batch.alarm.as_ref().unwrap(),
            false,
        )
        .unwrap();
    let mut stream = Stream::with_diagnoser(model(), diagnoser).unwrap();
    let mut named = 0;
    for (k, (r, y)) in run.r.iter().zip(&y).enumerate() {
        if let Some(spot) = stream.push(*r, *y) {
            let fault = match spot.outcome {
                SpotOutcome::Assessed { fault, .. } => fault,
                SpotOutcome::Invalid { .. } if spot.index == 40 => None,
                _ => panic!("spot {} not assessed", spot.index),
            };
            assert_eq!(fault, faults[spot.index], "spot {}", spot.index);
            let row = probabilities.row(spot.index);
            let same = stream
                .probabilities()
                .iter()
                .zip(row)
                .all(|(a, b)| a == b || (a.is_nan() && b.is_nan()));
            assert!(same, "spot {} at sample {k}", spot.index);
            if spot.index == 40 {
                assert!(row.iter().all(|p| p.is_nan()));
                assert!(stream.probabilities().iter().all(|p| p.is_nan()));
            }
            named += fault.is_some() as usize;
        }
    }
    // the leak from 150 s: its spots in alarm are named, most as leakage
    let leakage = diagnoser
        .labels()
        .iter()
        .position(|l| *l == "leakage")
        .unwrap();
    let right = faults
        .iter()
        .filter(|f| **f == Some(hsa_assess::diagnosis::Fault::Known(leakage)))
        .count();
    assert!(
        named >= 80 && right * 10 >= named * 9,
        "{named} named, {right} leakage"
    );
    // a diagnoser of other features is refused
    let mut other = diagnoser.clone();
    other.feature_names.push("current:phi1".into());
    assert!(Stream::with_diagnoser(model(), &other).is_err());
}

#[test]
fn stream_equals_batch_on_every_scenario() {
    for (i, scenario) in Scenario::ALL.into_iter().enumerate() {
        let run = simulate(scenario, 2 + i as u64);
        let batch = model().assess(&run.r, &run.y).unwrap();
        let spots = streamed(&run.r, &run.y);
        assert_eq!(spots.len(), 120, "{}", scenario.name());
        for (k, spot) in spots.iter().enumerate() {
            assert_eq!(spot.index, k);
            assert_eq!(spot.time, batch.spot_time[k]);
            assert_eq!(
                spot.outcome,
                assessed(&batch, k),
                "{} spot {k}",
                scenario.name()
            );
        }
    }
}

#[test]
fn bad_samples_invalidate_their_spot_only() {
    let run = simulate(Scenario::Normal, 9);
    let (mut r, y) = (run.r.clone(), run.y.clone());
    r[1010] = f64::NAN;
    r[1020] = f64::INFINITY;
    let spots = streamed(&r, &y);
    assert_eq!(spots.len(), 120);
    assert_eq!(spots[20].outcome, SpotOutcome::Invalid { bad_samples: 2 });
    // the spots before are untouched, and the next one starts clean: as a
    // batch assessment of a run that begins at its first sample
    let batch = model().assess(&run.r, &run.y).unwrap();
    for k in 0..20 {
        assert_eq!(spots[k].outcome, assessed(&batch, k));
    }
    let restart = model().assess(&run.r[1050..], &run.y[1050..]).unwrap();
    for k in 21..120 {
        assert_eq!(spots[k].outcome, assessed(&restart, k - 21));
        assert_eq!(spots[k].time, batch.spot_time[k]);
    }
}

#[test]
fn malformed_model_files_are_errors() {
    // edited by hand (the checksum deleted): each fault is found by the
    // reader's checks, not only by the checksum
    let sealed = model().to_json().unwrap();
    let good = serde_json::to_string_pretty(&unsealed(&sealed)).unwrap();
    assert!(Assessor::from_json(&good).is_ok());
    let cases: Vec<(&str, String)> = vec![
        ("damaged (a digit of the shape)", {
            // the top level's shape (the config's is null), whatever it is
            let at = sealed.find("\n  \"shape\": ").unwrap() + "\n  \"shape\": ".len();
            let digit = if sealed.as_bytes()[at] == b'1' {
                "2"
            } else {
                "1"
            };
            format!("{}{digit}{}", &sealed[..at], &sealed[at + 1..])
        }),
        ("truncated", good[..good.len() / 3].to_owned()),
        ("empty", String::new()),
        (
            "random bytes",
            String::from_utf8_lossy(&[0x9f, 0x12, 0xff, 0x00, 0x41]).into_owned(),
        ),
        (
            "wrong version",
            good.replacen("\"version\": 6", "\"version\": 7", 1),
        ),
        (
            "wrong format",
            good.replacen("hsa-assessor", "something-else", 1),
        ),
        ("NaN weight (JSON null)", null_first_weight(&good)),
        (
            "unknown field",
            good.replacen("\"weights\": {", "\"weights\": {\"nan\": 1,", 1),
        ),
        (
            "wrong shapes",
            good.replacen("\"order\": 3", "\"order\": 4", 1),
        ),
        ("negative width", {
            let width = format!("\"width\": {}", serde_json_width(&good));
            good.replacen(&width, "\"width\": -1.0", 1)
        }),
    ];
    for (name, text) in cases {
        assert_ne!(text, good, "{name}: the corruption did not apply");
        let err = Assessor::from_json(&text);
        assert!(err.is_err(), "{name} loaded");
        let message = err.unwrap_err().to_string();
        assert!(message.contains("model file"), "{name}: {message}");
    }
}

/// The observer's width as written in the file.
fn serde_json_width(text: &str) -> String {
    let start = text.find("\"width\": ").unwrap() + "\"width\": ".len();
    let end = start + text[start..].find([',', '\n']).unwrap();
    text[start..end].to_owned()
}

/// serde_json writes NaN as null: the first observer weight as null.
fn null_first_weight(text: &str) -> String {
    let weights = text.find("\"weights\"").unwrap();
    let data = weights + text[weights..].find("\"data\": [").unwrap() + "\"data\": [".len();
    let end = data + text[data..].find([',', ']']).unwrap();
    format!("{}null{}", &text[..data], &text[end..])
}

#[test]
fn a_standing_axis_is_not_scored_in_batch_or_stream() {
    let run = simulate(Scenario::Normal, 11);
    let (mut r, mut y) = (run.r.clone(), run.y.clone());
    // spots 30..40: the command holds and the position only wobbles by
    // 10 micrometres
    let window = model().config.window;
    let hold = 30 * window..40 * window;
    let (hold_r, hold_y) = (r[hold.start], y[hold.start]);
    for k in hold {
        r[k] = hold_r;
        y[k] = hold_y + 1e-5 * ((k % 7) as f64 - 3.0) / 3.0;
    }
    let batch = model().assess(&r, &y).unwrap();
    let standing: Vec<usize> = (0..batch.status.len())
        .filter(|&k| batch.status[k] == hsa_assess::SpotStatus::Standing)
        .collect();
    assert_eq!(standing, (30..40).collect::<Vec<_>>());
    assert!(standing.iter().all(|&k| batch.md[k].is_nan()));
    let spots = streamed(&r, &y);
    for (k, spot) in spots.iter().enumerate() {
        let expected = if standing.contains(&k) {
            SpotOutcome::Standing
        } else {
            assessed(&batch, k)
        };
        assert_eq!(spot.outcome, expected, "spot {k}");
    }
}

#[test]
fn a_run_in_another_unit_is_refused() {
    let run = simulate(Scenario::Normal, 12);
    let mm: Vec<Vec<f64>> = [&run.r, &run.y]
        .iter()
        .map(|v| v.iter().map(|x| x * 1e3).collect())
        .collect();
    let err = model().assess(&mm[0], &mm[1]).unwrap_err().to_string();
    assert!(
        err.contains("--units") && err.contains("command r"),
        "{err}"
    );
    // a model read back from its file keeps its envelope
    let back = Assessor::from_json(&model().to_json().unwrap()).unwrap();
    assert_eq!(back.envelope, model().envelope);
    assert!(back.assess(&mm[0], &mm[1]).is_err());
}
