//! The confidence value (spec `method.md` section 6; the paper's Eq. 17).

use crate::error::{AssessError, Result, check_finite};

/// `CV = 1 - (atan(d + a) - atan(a)) / (pi/2 - atan(a))` (Eq. 17): 1 at
/// d = 0, decreasing towards 0, 0.5 at d = sqrt(1 + a^2).
pub fn confidence_value(distance: f64, shape: f64) -> f64 {
    let atan_a = shape.atan();
    1.0 - ((distance + shape).atan() - atan_a) / (std::f64::consts::FRAC_PI_2 - atan_a)
}

/// The median, averaging the middle two of an even count.
pub fn median(values: &[f64]) -> Result<f64> {
    if values.is_empty() {
        return Err(AssessError::TooShort {
            what: "distances",
            needed: 1,
            got: 0,
        });
    }
    check_finite("distances", values, |i| format!("index {i}"))?;
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    Ok(if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    })
}

/// The shape a >= 0 at which the median reference distance has the
/// confidence value `level` (0.9 by default in the method).
///
/// CV(m, a) tends to 1 as a grows; when CV(m, 0) < level exactly one a >= 0
/// reaches the level, found by bisection to full precision. Otherwise (a
/// median at or below tan((1 - level) pi / 2)) no a >= 0 can: an error.
pub fn calibrate_shape(reference_distances: &[f64], level: f64) -> Result<f64> {
    if !(level > 0.0 && level < 1.0) {
        return Err(AssessError::setting(
            "reference_level",
            level,
            "must be in (0, 1)",
        ));
    }
    let m = median(reference_distances)?;
    let f = |a: f64| confidence_value(m, a) - level;
    if f(0.0) >= 0.0 {
        return Err(AssessError::Numerical(format!(
            "the median reference distance {m} already has CV >= {level} at a = 0; \
             no shape a >= 0 gives the level"
        )));
    }
    let mut hi = 1.0;
    while f(hi) < 0.0 {
        hi *= 2.0;
        if hi > 1e12 {
            return Err(AssessError::Numerical(format!(
                "no shape a below 1e12 gives CV({m}) = {level}"
            )));
        }
    }
    let mut lo = 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_points() {
        for a in [0.0, 0.5, 3.0, 20.0] {
            assert_eq!(confidence_value(0.0, a), 1.0);
            assert!((confidence_value((1.0f64 + a * a).sqrt(), a) - 0.5).abs() < 1e-14);
        }
    }

    #[test]
    fn calibration_hits_the_level() {
        let d = [0.2, 0.9, 0.5, 1.4, 0.7, 3.0];
        let a = calibrate_shape(&d, 0.9).unwrap();
        assert!((confidence_value(0.8, a) - 0.9).abs() < 1e-12, "median 0.8");
        assert!(calibrate_shape(&[0.01, 0.02], 0.9).is_err());
        assert!(calibrate_shape(&d, 1.0).is_err());
    }
}
