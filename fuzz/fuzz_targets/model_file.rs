//! `Assessor::from_json` on arbitrary text (the bytes UTF-8-lossy). It must
//! never panic. A model it accepts must write itself back and read back
//! equal, and must assess and stream a short synthetic run (clean, and with
//! non-finite samples) without panicking, the stream's spots in sequence
//! and equal to the batch assessment's.
#![no_main]

use hsa_assess::Assessor;
use hsa_fuzz::{Checks, check_spots, synthetic_run};
use libfuzzer_sys::fuzz_target;

/// Longest synthetic run, samples (a model file may ask for windows of up
/// to 2^20 samples: those get no spot, but still a stream).
const MAX_RUN: usize = 1200;

fuzz_target!(init: hsa_fuzz::one_thread(), |data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let Ok(model) = Assessor::from_json(&text) else {
        return;
    };

    let written = model.to_json().expect("an accepted model writes itself");
    let back = Assessor::from_json(&written).expect("a written model reads back");
    assert_eq!(back, model, "the model file does not round-trip");

    let window = model.config.window;
    let n = window.saturating_mul(3).saturating_add(7).min(MAX_RUN);
    let (r, y) = synthetic_run(n, 0.3);
    let _ = model.assess(&r, &y);
    let _ = model.assess_strict(&r, &y);
    check_spots(&model, &r, &y, Checks { values: false });

    // a non-finite sample in the second spot, an infinite one in the third
    let (mut r, mut y) = (r, y);
    if let Some(v) = y.get_mut(window + 1) {
        *v = f64::NAN;
    }
    if let Some(v) = r.get_mut(2 * window + 2) {
        *v = f64::INFINITY;
    }
    let _ = model.assess(&r, &y);
    let _ = model.assess_strict(&r, &y);
    check_spots(&model, &r, &y, Checks { values: false });
});
