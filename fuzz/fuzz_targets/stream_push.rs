//! A fresh stream of a fixed fitted model (the default settings on 400
//! samples of the synthetic run, fitted once), fed (r, y) pairs read from
//! the input as little-endian f64 (16 bytes a pair: NaN, inf, subnormals
//! and huge values all occur). Every spot must be in sequence (indices
//! 0, 1, 2, ...), `Invalid` with 1 <= bad_samples <= window, `Assessed`
//! with a finite md >= -1e-9 and cv in [0, 1]; and the spots must equal
//! those of `Assessor::assess` on the same samples. Never a panic.
#![no_main]

use hsa_fuzz::{Checks, check_spots, fixed_model, pairs};
use libfuzzer_sys::fuzz_target;

fuzz_target!(
    init: {
        hsa_fuzz::one_thread();
        fixed_model();
    },
    |data: &[u8]| {
        let (r, y) = pairs(data);
        check_spots(fixed_model(), &r, &y, Checks { values: true });
    }
);
