//! Unattended use: whatever samples arrive, and whatever a damaged model
//! file holds, the batch assessor and the stream return a value or an
//! error (never a panic), and what they report as assessed is in range.
#![cfg(feature = "train")]

mod common;

use std::sync::OnceLock;

use common::{model, simulate, unsealed};
use hsa_assess::{Assessment, Assessor, Diagnoser, SpotOutcome, SpotStatus, Stream};
use hsa_plant::Scenario;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use serde_json::Value;

/// The first 2000 samples (40 spots) of a healthy run of another seed.
fn later() -> &'static (Vec<f64>, Vec<f64>) {
    static RUN: OnceLock<(Vec<f64>, Vec<f64>)> = OnceLock::new();
    RUN.get_or_init(|| {
        let run = simulate(Scenario::Normal, 7);
        (run.r[..2000].to_vec(), run.y[..2000].to_vec())
    })
}

/// The shared diagnoser of the amplifier and leakage faults, and 20 spots
/// of a leak (from its onset at 150 s on) to name.
fn diagnoser() -> &'static (Diagnoser, Vec<f64>, Vec<f64>) {
    static DIAGNOSER: OnceLock<(Diagnoser, Vec<f64>, Vec<f64>)> = OnceLock::new();
    DIAGNOSER.get_or_init(|| {
        let run = simulate(Scenario::Leakage, 22);
        let w = model().config.window;
        let part = 30 * w..50 * w;
        (
            common::diagnoser().clone(),
            run.r[part.clone()].to_vec(),
            run.y[part].to_vec(),
        )
    })
}

/// Values a sensor, a bus or a bug can deliver.
fn nasty() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(f64::MAX),
        Just(f64::MIN),
        Just(f64::MIN_POSITIVE),
        Just(-f64::MIN_POSITIVE / 4.0), // subnormal
        Just(0.0),
        Just(-0.0),
        Just(1e300),
        Just(-1e12),
        -1.0f64..1.0,
    ]
}

/// Every assessed spot of the stream over `r`, `y` is in range; with
/// `numbers`, each value is a number too (a damaged model file may give
/// NaN: its numbers are not checked for sense, only for being finite).
fn check_stream(
    model: &Assessor,
    r: &[f64],
    y: &[f64],
    numbers: bool,
) -> Result<(), TestCaseError> {
    let mut stream = model
        .stream()
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
    for (&r, &y) in r.iter().zip(y) {
        if let Some(spot) = stream.push(r, y) {
            if let SpotOutcome::Assessed {
                md,
                cv,
                severity,
                health,
                ..
            } = spot.outcome
            {
                prop_assert!(!(md < 0.0 || md == f64::INFINITY), "stream md {md}");
                prop_assert!(cv.is_nan() || (0.0..=1.0).contains(&cv), "stream cv {cv}");
                if let Some(h) = health {
                    prop_assert!(h.is_nan() || (0.0..=1.0).contains(&h), "stream health {h}");
                }
                if numbers {
                    prop_assert!(
                        !(md.is_nan() || cv.is_nan() || severity.is_nan()),
                        "stream NaN"
                    );
                    prop_assert!(!health.is_some_and(f64::is_nan), "stream health NaN");
                }
            }
        }
    }
    Ok(())
}

/// Every spot the batch calls assessed is in range (and a number, with
/// `numbers`), and every other spot has no value.
fn check_batch(a: &Assessment, numbers: bool) -> Result<(), TestCaseError> {
    for (k, status) in a.status.iter().enumerate() {
        if *status == SpotStatus::Assessed {
            let (md, cv) = (a.md[k], a.cv[k]);
            prop_assert!(!(md < 0.0 || md == f64::INFINITY), "md {md}");
            prop_assert!(cv.is_nan() || (0.0..=1.0).contains(&cv), "cv {cv}");
            let h = a.health.as_ref().map(|h| h[k]);
            if let Some(h) = h {
                prop_assert!(h.is_nan() || (0.0..=1.0).contains(&h), "health {h}");
            }
            if numbers {
                prop_assert!(
                    !(md.is_nan() || cv.is_nan() || a.severity[k].is_nan()),
                    "NaN at spot {k}"
                );
                prop_assert!(!h.is_some_and(f64::is_nan), "health NaN at spot {k}");
            }
        } else {
            prop_assert!(
                a.md[k].is_nan() && a.cv[k].is_nan(),
                "{status:?} spot {k} has a value"
            );
        }
    }
    Ok(())
}

/// `cases` cases from a fixed seed: the same on every run and machine.
fn fixed(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        rng_seed: RngSeed::Fixed(20261225),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(fixed(256))]

    /// A run with a few samples replaced by anything, or scaled or shifted
    /// as a wrong unit or a drifting offset would.
    #[test]
    fn any_samples_give_values_in_range_or_an_error(
        hits in proptest::collection::vec((0usize..2000, nasty(), any::<bool>()), 0..6),
        scale in prop_oneof![Just(1.0), 1e-6f64..1e6],
        offset in prop_oneof![Just(0.0), -1.0f64..1.0],
    ) {
        let (r0, y0) = later();
        let (mut r, mut y) = (r0.clone(), y0.iter().map(|v| v * scale + offset).collect::<Vec<_>>());
        for (at, value, on_r) in hits {
            if on_r { r[at] = value } else { y[at] = value }
        }
        check_stream(model(), &r, &y, true)?;
        if let Ok(a) = model().assess(&r, &y) {
            check_batch(&a, true)?;
        }
    }

    /// A model file edited by hand (its checksum deleted, as the message
    /// of a damaged file says to) with one number changed to anything JSON
    /// can hold either loads and assesses in range, or is refused.
    #[test]
    fn any_damaged_model_file_loads_and_assesses_in_range_or_is_an_error(
        pick in any::<prop::sample::Index>(),
        value in prop_oneof![
            Just(0.0), Just(-1.0), Just(1.0), Just(3.0), Just(1e308), Just(-1e308),
            Just(1e-308), Just(1e20), -1e3f64..1e3,
        ],
    ) {
        static LEAVES: OnceLock<(Value, usize)> = OnceLock::new();
        let (good, count) = LEAVES.get_or_init(|| {
            let good = unsealed(&model().to_json().unwrap());
            let count = numbers(&good).len();
            (good, count)
        });
        let mut damaged = good.clone();
        let target = pick.index(*count);
        let mut seen = 0;
        set_number(&mut damaged, target, &mut seen, value);
        let text = serde_json::to_string(&damaged).unwrap();
        if let Ok(loaded) = Assessor::from_json(&text) {
            let (r, y) = later();
            check_stream(&loaded, r, y, false)?;
            if let Ok(a) = loaded.assess(r, y) {
                check_batch(&a, false)?;
            }
        }
    }
}

proptest! {
    #![proptest_config(fixed(64))]

    /// A diagnoser file edited by hand (no checksum) with one number
    /// changed either loads and names spots with probabilities in [0, 1],
    /// or is refused.
    #[test]
    fn any_damaged_diagnoser_file_names_in_range_or_is_an_error(
        pick in any::<prop::sample::Index>(),
        value in prop_oneof![
            Just(0.0), Just(-1.0), Just(1.0), Just(1e308), Just(-1e308), Just(1e-308), Just(1e20),
            -1e3f64..1e3,
        ],
    ) {
        let (diagnoser, r, y) = diagnoser();
        let good = unsealed(&diagnoser.to_json().unwrap());
        let mut damaged = good.clone();
        let target = pick.index(numbers(&good).len());
        set_number(&mut damaged, target, &mut 0, value);
        let text = serde_json::to_string(&damaged).unwrap();
        let Ok(loaded) = Diagnoser::from_json(&text) else { return Ok(()) };
        let Ok(mut stream) = Stream::with_diagnoser(model(), &loaded) else { return Ok(()) };
        for (&r, &y) in r.iter().zip(y) {
            if stream.push(r, y).is_some() {
                for p in stream.probabilities() {
                    prop_assert!(p.is_nan() || (0.0..=1.0).contains(p), "probability {p}");
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(fixed(256))]

    /// A model or diagnoser file as written, one number of it changed (on
    /// disk, in transit): refused by its checksum, whichever number it is.
    #[test]
    fn any_change_to_a_file_as_written_is_refused(
        pick in any::<prop::sample::Index>(),
        value in prop_oneof![Just(0.0), Just(1.0), Just(1e308), -1e3f64..1e3],
        which in 0..2usize,
    ) {
        let text = if which == 0 { model().to_json() } else { diagnoser().0.to_json() }.unwrap();
        let good: Value = serde_json::from_str(&text).unwrap();
        let mut damaged = good.clone();
        set_number(&mut damaged, pick.index(numbers(&good).len()), &mut 0, value);
        prop_assume!(damaged != good);
        let text = serde_json::to_string(&damaged).unwrap();
        let err = if which == 0 {
            Assessor::from_json(&text).map(|_| ()).unwrap_err()
        } else {
            Diagnoser::from_json(&text).map(|_| ()).unwrap_err()
        };
        // the version changed is refused before the checksum is read
        let same_version = damaged["version"] == good["version"];
        prop_assert!(!same_version || err.to_string().contains("damaged"), "{err}");
    }
}

/// The numbers of a JSON value, depth first.
fn numbers(v: &Value) -> Vec<f64> {
    match v {
        Value::Number(n) => vec![n.as_f64().unwrap_or(0.0)],
        Value::Array(a) => a.iter().flat_map(numbers).collect(),
        Value::Object(o) => o.values().flat_map(numbers).collect(),
        _ => Vec::new(),
    }
}

/// Replaces the `target`-th number (depth first, as [`numbers`] counts).
fn set_number(v: &mut Value, target: usize, seen: &mut usize, value: f64) {
    match v {
        Value::Number(n) => {
            if *seen == target {
                // an integer field gets an integer (saturating: 1e308 is
                // i64::MAX, a size to refuse before allocating it)
                *v = if n.is_f64() {
                    serde_json::Number::from_f64(value).map_or(Value::Null, Value::Number)
                } else {
                    Value::from(value as i64)
                };
            }
            *seen += 1;
        }
        Value::Array(a) => a
            .iter_mut()
            .for_each(|x| set_number(x, target, seen, value)),
        Value::Object(o) => o
            .values_mut()
            .for_each(|x| set_number(x, target, seen, value)),
        _ => {}
    }
}

/// The spots a fresh stream makes of `r`, `y`.
fn streamed(model: &Assessor, r: &[f64], y: &[f64]) -> Vec<SpotOutcome> {
    let mut stream = model.stream().unwrap();
    r.iter()
        .zip(y)
        .filter_map(|(r, y)| stream.push(*r, *y))
        .map(|s| s.outcome)
        .collect()
}

#[test]
fn a_sample_the_batch_would_refuse_its_run_for_is_a_bad_sample_of_the_stream() {
    let (r0, y0) = later();
    let envelope = model().envelope.unwrap();
    let spans = [envelope.r[1] - envelope.r[0], envelope.y[1] - envelope.y[0]];
    for (channel, glitch) in [(0, 1e300), (1, 1e300), (0, -1e3), (1, 101.0 * spans[1])] {
        let (mut r, mut y) = (r0.clone(), y0.clone());
        [&mut r, &mut y][channel][3] = glitch;
        assert!(model().assess(&r, &y).is_err(), "{channel} {glitch}");
        let spots = streamed(model(), &r, &y);
        assert_eq!(
            spots[0],
            SpotOutcome::Invalid { bad_samples: 1 },
            "{channel} {glitch}"
        );
    }
    // within 100 spans: assessed (and far out of health)
    let mut y = y0.clone();
    y[3] = envelope.y[1] + 90.0 * spans[1];
    let SpotOutcome::Assessed { health, alarm, .. } = streamed(model(), r0, &y)[0] else {
        panic!("not assessed")
    };
    assert!(health.unwrap() < 0.5 && alarm == Some(true), "{health:?}");
    // the spans count, not where they lie: a whole run 101 spans off the
    // training range is assessed by both, the same
    let shifted: Vec<f64> = y0.iter().map(|v| v + 101.0 * spans[1]).collect();
    let batch = model().assess(r0, &shifted).unwrap();
    for (k, spot) in streamed(model(), r0, &shifted).iter().enumerate() {
        let SpotOutcome::Assessed { md, .. } = spot else {
            panic!("spot {k}: {spot:?}")
        };
        assert_eq!(*md, batch.md[k], "spot {k}");
    }
}

/// An axis far off the training envelope (the command and the position
/// 10 m away, about 50 training spans: within the units check): the
/// observer's output is a constant there, the residual window exactly
/// predictable, and its Fisher z infinite. Such a spot has no place in the
/// health space; it is in alarm with health 0, in the batch and the stream.
#[test]
fn a_spot_without_a_health_input_is_in_alarm() {
    let (r0, y0) = later();
    let r: Vec<f64> = r0.iter().map(|v| v + 10.0).collect();
    let y: Vec<f64> = y0.iter().map(|v| v + 10.0).collect();
    let batch = model().assess(&r, &y).unwrap();
    let (health, alarm) = (batch.health.unwrap(), batch.alarm.unwrap());
    let without: Vec<usize> = (0..batch.md.len())
        .filter(|&k| batch.status[k] == SpotStatus::Assessed && batch.severity[k].is_nan())
        .collect();
    assert!(
        without.len() > 10,
        "{} spots without a health input",
        without.len()
    );
    for &k in &without {
        assert!(health[k] == 0.0 && alarm[k], "spot {k}");
    }
    for (k, spot) in streamed(model(), &r, &y).iter().enumerate() {
        if let SpotOutcome::Assessed {
            health: h,
            alarm: a,
            severity,
            ..
        } = spot
        {
            assert_eq!((h.unwrap(), a.unwrap()), (health[k], alarm[k]), "spot {k}");
            assert!(severity.is_nan() == batch.severity[k].is_nan(), "spot {k}");
        }
    }
}

/// The fuzzed diagnoser files name spots: the undamaged one names most of
/// the leak's 20 spots (so the property above exercises the naming).
#[test]
fn the_leak_the_diagnoser_files_are_tried_on_is_named() {
    let (diagnoser, r, y) = diagnoser();
    let mut stream = Stream::with_diagnoser(model(), diagnoser).unwrap();
    let named = r
        .iter()
        .zip(y)
        .filter_map(|(r, y)| stream.push(*r, *y))
        .filter(|s| matches!(s.outcome, SpotOutcome::Assessed { fault: Some(_), .. }))
        .count();
    assert!(named >= 15, "{named} of 20 named");
}
