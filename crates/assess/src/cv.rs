//! The confidence value (spec `method.md` section 6; the paper's Eq. 17).

use crate::error::{AssessError, Result, check_finite, readable};

use crate::math::atan;

/// `CV = 1 - (atan(d + a) - atan(a)) / (pi/2 - atan(a))` (Eq. 17): 1 at
/// d = 0, decreasing towards 0, 0.5 at d = sqrt(1 + a^2).
///
/// For a > 0 it is evaluated in the equivalent form
/// `1 - atan(x) / atan(1/a)`, `x = (1/a) / (1 + 1/(a d) + a/d)`
/// (atan u - atan v = atan((u - v)/(1 + uv)), pi/2 - atan a = atan(1/a)),
/// which neither cancels nor overflows: it stays in [0, 1] for every
/// distance in [0, inf] and every finite shape (Eq. 17 as written is NaN
/// from a = 1e16 on). A distance below 0 (only rounding can make an MD
/// negative) counts as 0; NaN gives NaN.
pub fn confidence_value(distance: f64, shape: f64) -> f64 {
    let d = if distance < 0.0 { 0.0 } else { distance };
    if shape > 0.0 {
        let x = (1.0 / shape) / (1.0 + 1.0 / (shape * d) + shape / d);
        (1.0 - atan(x) / atan(1.0 / shape)).clamp(0.0, 1.0)
    } else if shape == 0.0 {
        1.0 - atan(d) / std::f64::consts::FRAC_PI_2
    } else {
        let atan_a = atan(shape);
        1.0 - (atan(d + shape) - atan_a) / (std::f64::consts::FRAC_PI_2 - atan_a)
    }
}

/// Distances are numbers >= 0 (+inf allowed).
fn check_distances(distances: &[f64]) -> Result<()> {
    if let Some(i) = distances.iter().position(|d| d.is_nan()) {
        return Err(AssessError::NonFinite {
            what: "distances",
            position: format!("index {i}"),
            value: distances[i],
        });
    }
    if let Some(i) = distances.iter().position(|d| *d < 0.0) {
        return Err(AssessError::OutOfRange {
            what: "distance",
            position: format!("index {i}"),
            value: distances[i],
            reason: "a Mahalanobis distance is >= 0".into(),
        });
    }
    Ok(())
}

/// [`confidence_value`] of every distance, checked: distances must be
/// non-negative (or +inf, CV 0) and the shape finite.
pub fn confidence_values(distances: &[f64], shape: f64) -> Result<Vec<f64>> {
    if !shape.is_finite() {
        return Err(AssessError::setting("shape", shape, "must be finite"));
    }
    check_distances(distances)?;
    Ok(distances
        .iter()
        .map(|d| confidence_value(*d, shape))
        .collect())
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
    check_distances(reference_distances)?;
    let m = median(reference_distances)?;
    let f = |a: f64| confidence_value(m, a) - level;
    if f(0.0) >= 0.0 {
        let lowest = ((1.0 - level) * std::f64::consts::FRAC_PI_2).tan();
        return Err(AssessError::OutOfRange {
            what: "the median training distance",
            position: "the training spots".into(),
            value: m,
            reason: format!(
                "at or below tan((1 - {level}) pi/2) = {}, its CV is {level} or more for every \
                 shape a >= 0 (the distances are mostly near 0 and a few far: a run without \
                 measurement noise?); fit on a run with its noise, or pass the shape a directly",
                readable(lowest),
                level = readable(level)
            ),
        });
    }
    let mut hi = 1.0;
    while f(hi) < 0.0 {
        hi *= 2.0;
        if hi > 1e12 {
            return Err(AssessError::Numerical(format!(
                "no shape a below 1e12 gives CV({}) = {}",
                readable(m),
                readable(level)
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
        for a in [0.0, 0.5, 3.0, 20.0, -0.7] {
            assert_eq!(confidence_value(0.0, a), 1.0);
            assert!((confidence_value((1.0f64 + a * a).sqrt(), a) - 0.5).abs() < 1e-14);
            assert_eq!(confidence_value(f64::INFINITY, a), 0.0);
        }
    }

    #[test]
    fn the_stable_form_is_eq_17() {
        let eq17 = |d: f64, a: f64| {
            1.0 - ((d + a).atan() - a.atan()) / (std::f64::consts::FRAC_PI_2 - a.atan())
        };
        for a in [0.0, 0.3, 2.0, 5.255, 40.0] {
            for d in [1e-6, 0.1, 0.9, 3.0, 50.0, 1e4] {
                assert!(
                    (confidence_value(d, a) - eq17(d, a)).abs() < 1e-13,
                    "{d} {a}"
                );
            }
        }
    }

    #[test]
    fn extreme_shapes_stay_in_range() {
        // Eq. 17 as written gives NaN here (pi/2 - atan(1e16) is 0)
        for a in [1e16, 1e200, f64::MAX] {
            let c = confidence_value(a, a);
            assert!((0.0..=1.0).contains(&c), "{a}: {c}");
            assert!((c - 0.5).abs() < 1e-6, "{a}: CV(a) tends to 1/2, got {c}");
        }
        assert!(confidence_values(&[-1.0], 1.0).is_err());
        assert!(confidence_values(&[f64::NAN], 1.0).is_err());
        assert!(confidence_values(&[1.0], f64::NAN).is_err());
        assert_eq!(confidence_values(&[f64::INFINITY], 1.0).unwrap(), vec![0.0]);
    }

    #[test]
    fn calibration_hits_the_level() {
        let d = [0.2, 0.9, 0.5, 1.4, 0.7, 3.0];
        let a = calibrate_shape(&d, 0.9).unwrap();
        assert!((confidence_value(0.8, a) - 0.9).abs() < 1e-12, "median 0.8");
        let low = calibrate_shape(&[0.01, 0.02], 0.9).unwrap_err();
        assert!(
            matches!(low, AssessError::OutOfRange { value, .. } if value == 0.015),
            "{low}"
        );
        // just above tan(0.05 pi) = 0.1584 a shape exists
        assert!(calibrate_shape(&[0.159], 0.9).is_ok());
        assert!(calibrate_shape(&[0.158], 0.9).is_err());
        assert!(calibrate_shape(&d, 1.0).is_err());
    }
}
