//! Shared pieces of the fuzz targets: the synthetic run, the fixed model,
//! and the checks a stream's spots must pass.

use std::sync::OnceLock;

use hsa_assess::{Assessor, AssessorConfig, SpotOutcome, SpotStatus};

/// One thread for rayon (the fitting and the batch prediction use it): a
/// fuzzer process keeps to one core. Call from a target's `init`.
pub fn one_thread() {
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build_global();
}

/// The synthetic "axis" of the crate's own tests: `r = 0.1 sin(0.0159 k)`,
/// `y` a first-order lag of `r` (gain per sample `gain`) plus a small
/// deterministic wobble standing in for noise.
pub fn synthetic_run(n: usize, gain: f64) -> (Vec<f64>, Vec<f64>) {
    let r: Vec<f64> = (0..n).map(|k| 0.1 * (k as f64 * 0.0159).sin()).collect();
    let mut y = vec![0.0; n];
    for k in 1..n {
        y[k] = y[k - 1] + gain * (r[k - 1] - y[k - 1]);
    }
    let y = y
        .iter()
        .enumerate()
        .map(|(k, v)| v + 2e-4 * ((k as f64 * 1.7).sin() + (k as f64 * 0.31).cos()))
        .collect();
    (r, y)
}

/// The default settings fitted on 400 samples of [`synthetic_run`].
pub fn fit_model() -> Assessor {
    let (r, y) = synthetic_run(400, 0.3);
    AssessorConfig::default()
        .fit(&r, &y)
        .expect("the synthetic run fits")
        .assessor
}

/// [`fit_model`], fitted once per process.
pub fn fixed_model() -> &'static Assessor {
    static MODEL: OnceLock<Assessor> = OnceLock::new();
    MODEL.get_or_init(fit_model)
}

/// Bitwise equality that takes every NaN as equal to every NaN.
fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// What [`check_spots`] checks beyond the stream's bookkeeping.
#[derive(Debug, Clone, Copy)]
pub struct Checks {
    /// Assessed spots: md >= -1e-9 and finite, cv in [0, 1]. Holds for a
    /// fitted model; a model file may hold any correlation matrix whose
    /// inverse checks out, so only the fixed model asks for it.
    pub values: bool,
}

/// Pushes every (r, y) into a fresh stream of `model` and checks each spot:
/// indices 0, 1, 2, ..., Invalid with 1 <= bad_samples <= window, and (if
/// `checks.values`) the ranges of md and cv. Then, where the batch
/// `Assessor::assess` of the same samples succeeds, the stream's spots must
/// equal its spots exactly (the stream's documented promise: "on clean data
/// the results equal Assessor::assess on the same samples exactly", and
/// batch assessment "reports invalid spots like the stream").
///
/// Returns the number of spots. Panics on any violation.
pub fn check_spots(model: &Assessor, r: &[f64], y: &[f64], checks: Checks) -> usize {
    assert_eq!(r.len(), y.len());
    let window = model.config.window;
    let Ok(mut stream) = model.stream() else {
        // stream() validates the model again; a model that from_json or
        // fit gave must pass.
        panic!(
            "stream() refused a validated model: {:?}",
            model.stream().err()
        );
    };
    let mut spots = Vec::new();
    for (k, (&rk, &yk)) in r.iter().zip(y).enumerate() {
        if let Some(spot) = stream.push(rk, yk) {
            assert_eq!(
                spot.index,
                spots.len(),
                "spot index out of sequence at sample {k}"
            );
            assert_eq!(
                (k + 1) % window,
                0,
                "spot {} at sample {k}, window {window}",
                spot.index
            );
            match spot.outcome {
                SpotOutcome::Invalid { bad_samples } => assert!(
                    (1..=window).contains(&bad_samples),
                    "spot {}: {bad_samples} bad samples, window {window}",
                    spot.index
                ),
                SpotOutcome::Assessed {
                    md,
                    cv,
                    severity,
                    health,
                    alarm,
                    ..
                } if checks.values => {
                    assert!(
                        md.is_finite() && md >= -1e-9,
                        "spot {}: md {md:e}",
                        spot.index
                    );
                    assert!((0.0..=1.0).contains(&cv), "spot {}: cv {cv:e}", spot.index);
                    // NaN only where the settled window has no AR model
                    assert!(!severity.is_infinite(), "spot {}: severity", spot.index);
                    if let Some(h) = health {
                        assert!(
                            h.is_nan() || (0.0..=1.0).contains(&h),
                            "spot {}: health {h:e}",
                            spot.index
                        );
                    }
                    assert_eq!(
                        health.is_some(),
                        model.health.is_some(),
                        "spot {}: health without a calibration or the reverse",
                        spot.index
                    );
                    assert_eq!(alarm.is_some(), health.is_some(), "spot {}", spot.index);
                }
                _ => {}
            }
            spots.push(spot);
        }
    }
    assert_eq!(
        spots.len(),
        r.len() / window,
        "spots of {} samples",
        r.len()
    );

    if let Ok(batch) = model.assess(r, y) {
        assert_eq!(batch.status.len(), spots.len(), "batch spots");
        for (i, spot) in spots.iter().enumerate() {
            let status = spot.outcome.status();
            assert_eq!(status, batch.status[i], "spot {i}: stream {spot:?}");
            assert!(
                same(spot.time, batch.spot_time[i]),
                "spot {i}: time {} vs batch {}",
                spot.time,
                batch.spot_time[i]
            );
            match spot.outcome {
                SpotOutcome::Assessed {
                    md,
                    cv,
                    severity,
                    health,
                    alarm,
                    ..
                } => {
                    assert!(
                        same(md, batch.md[i]) && same(cv, batch.cv[i]),
                        "spot {i}: stream md {md:e} cv {cv:e}, batch md {:e} cv {:e}",
                        batch.md[i],
                        batch.cv[i]
                    );
                    assert!(
                        same(severity, batch.severity[i]),
                        "spot {i}: stream severity {severity:e}, batch {:e}",
                        batch.severity[i]
                    );
                    let batch_health = batch.health.as_ref().map(|h| h[i]);
                    assert!(
                        match (health, batch_health) {
                            (Some(a), Some(b)) => same(a, b),
                            (None, None) => true,
                            _ => false,
                        },
                        "spot {i}: stream health {health:?}, batch {batch_health:?}"
                    );
                    let batch_alarm = batch.alarm.as_ref().map(|a| a[i]);
                    assert_eq!(alarm, batch_alarm, "spot {i}: alarm");
                }
                SpotOutcome::Invalid { bad_samples } => {
                    assert_eq!(bad_samples, batch.bad_samples[i], "spot {i}: bad samples");
                }
                SpotOutcome::Degenerate | SpotOutcome::Standing => {}
            }
            if status != SpotStatus::Invalid {
                assert_eq!(batch.bad_samples[i], 0, "spot {i}: batch bad samples");
            }
        }
    }
    spots.len()
}

/// f64 pairs (r, y) from 16-byte chunks, little-endian (a trailing partial
/// chunk is dropped).
pub fn pairs(data: &[u8]) -> (Vec<f64>, Vec<f64>) {
    let f = |b: &[u8]| f64::from_le_bytes(b.try_into().unwrap());
    data.chunks_exact(16)
        .map(|c| (f(&c[..8]), f(&c[8..])))
        .unzip()
}

/// The inverse of [`pairs`], for seeds.
pub fn pair_bytes(r: &[f64], y: &[f64]) -> Vec<u8> {
    r.iter()
        .zip(y)
        .flat_map(|(a, b)| a.to_le_bytes().into_iter().chain(b.to_le_bytes()))
        .collect()
}
