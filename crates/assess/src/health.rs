//! Beyond the paper: a severity that grades every fault, a health index and
//! an alarm with a stated false-alarm rate, beside the paper's confidence
//! value (which stays as it is).
//!
//! The paper's features are AR coefficients of a spot's residual and
//! threshold. They describe a window's shape, not its size, so they cannot
//! grade faults that only make the residual larger (the three leakage
//! levels all give CV ~0.47). Per spot:
//!
//! - **severity**, dB: `10 log10(sum eps^2 / sum tau^2)` over the spot's
//!   window, the residual's power against the adaptive threshold's (0 dB:
//!   the residual's RMS is the threshold's; a healthy axis sits near -4 dB,
//!   the paper's leakage faults at 22, 24 and 26 dB). No calibration.
//! - **health** in [0, 1]: the Mahalanobis distance `D = sqrt(z' C^-1 z)`
//!   of `[phi(eps) - phi(tau), severity]` (the paper's features and the
//!   severity) to the training spots, mapped by `D_half / (D_half + D)` with
//!   `D_half = 9 median(D_train)`: the median training spot has health 0.9,
//!   health 1/2 is 9 times as far, and it decays like 1/D without
//!   saturating (Eq. 17 on a 4-feature MD collapses every leakage to ~0.02).
//! - **alarm**: severity above `mean + k sd` of the training spots' severity,
//!   k the one-sided normal tolerance factor (Natrella's closed form) for a
//!   false-alarm probability `alpha` per spot at confidence `c` over
//!   training runs. A healthy spot's severity is the log of a mean of
//!   squares: its upper tail is lighter than a Gaussian's, and the spots
//!   are nearly uncorrelated, so alpha is an upper bound (measured: 7e-5
//!   at the default 1e-3 over 57 600 healthy spots).
//!
//! Start-up: the first spot after a start (of a run, a stream, or after an
//! invalid spot) leaves out its first `settle_samples` samples for these
//! outputs. From rest the plant has no tracking lag for ~0.3 s, the
//! threshold network sees that through its input yhat, and Burg, fitting
//! the nearly constant threshold window without mean removal, amplifies the
//! sub-micrometre transient into a feature far from the training spots
//! (the paper's CV of the training run's own spot 0 is 0.26 on seed 1).

use serde::{Deserialize, Serialize};

use crate::error::{AssessError, Result, check_finite};
#[cfg(feature = "train")]
use crate::matrix::Matrix;
use crate::mts::MahalanobisSpace;

/// 10 / ln 10: dB of a power ratio from its natural log.
const DB_PER_NEPER: f64 = 4.342_944_819_032_518;

/// The severity of a spot, dB: `10 log10(sum e^2 / sum t^2)`. NaN when the
/// threshold's power is 0 or a sum is not finite.
pub fn severity(residual: &[f64], threshold: &[f64]) -> f64 {
    let power = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>();
    let (e, t) = (power(residual), power(threshold));
    if !(e.is_finite() && t.is_finite() && t > 0.0) {
        return f64::NAN;
    }
    if e == 0.0 {
        return f64::NEG_INFINITY;
    }
    DB_PER_NEPER * (hsa_math::ln(e) - hsa_math::ln(t))
}

/// The one-sided normal tolerance factor k: with confidence `confidence`
/// over samples of `n`, at most a fraction `alpha` of the population lies
/// above `mean + k sd` (Natrella 1963, Experimental Statistics 2-14:
/// `k = (z_p + sqrt(z_p^2 - a b)) / a`, `a = 1 - z_c^2 / (2 (n - 1))`,
/// `b = z_p^2 - z_c^2 / n`; 3.396 for n = 120, alpha 1e-3, c 0.9 against
/// the exact 3.400 of the noncentral t).
pub fn tolerance_factor(n: usize, alpha: f64, confidence: f64) -> Result<f64> {
    let zp = hsa_math::normal_quantile(1.0 - alpha);
    let zc = hsa_math::normal_quantile(confidence);
    let nf = n as f64;
    let a = 1.0 - zc * zc / (2.0 * (nf - 1.0));
    let b = zp * zp - zc * zc / nf;
    let k = (zp + (zp * zp - a * b).sqrt()) / a;
    if n < 3 || !(a > 0.0 && k.is_finite()) {
        return Err(AssessError::TooShort {
            what: "training spots for the alarm limit",
            needed: 3.max((zc * zc / 2.0 + 1.0).ceil() as usize + 1),
            got: n,
        });
    }
    Ok(k)
}

/// Monotonicity of a sequence, the prognostics literature's
/// `|#increases - #decreases| / (n - 1)`: 1 for a strictly monotone one.
/// An error for fewer than 2 values or a non-finite one.
pub fn monotonicity(values: &[f64]) -> Result<f64> {
    if values.len() < 2 {
        return Err(AssessError::TooShort {
            what: "values for a monotonicity",
            needed: 2,
            got: values.len(),
        });
    }
    check_finite("values", values, |i| format!("index {i}"))?;
    let (mut up, mut down) = (0i64, 0i64);
    for pair in values.windows(2) {
        if pair[1] > pair[0] {
            up += 1;
        } else if pair[1] < pair[0] {
            down += 1;
        }
    }
    Ok((up - down).abs() as f64 / (values.len() - 1) as f64)
}

/// The calibrated health index and alarm of a fitted assessor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HealthModel {
    /// Mahalanobis space of `[phi(eps) - phi(tau), severity]` over the
    /// training spots.
    pub space: MahalanobisSpace,
    /// D at which health is 1/2.
    pub half_distance: f64,
    /// Mean and sample standard deviation of the training spots' severity, dB.
    pub severity_mean: f64,
    pub severity_std: f64,
    /// The alarm limit on severity, dB.
    pub alarm_limit: f64,
}

impl HealthModel {
    /// Calibrates on the training spots' health inputs (n x (p + 1): the
    /// settled features and the severity, in its last column).
    #[cfg(feature = "train")]
    pub fn fit(inputs: &Matrix, level: f64, alpha: f64, confidence: f64) -> Result<Self> {
        let space = MahalanobisSpace::fit(inputs)?;
        let k = space.n_features();
        let n = inputs.rows();
        let mut distances = (0..n)
            .map(|i| {
                space
                    .distance(inputs.row(i))
                    .map(|md| (md * k as f64).sqrt())
            })
            .collect::<Result<Vec<f64>>>()?;
        let median = crate::cv::median(&distances)?;
        distances.clear();
        // health(median) = level: D_half / (D_half + median) = level
        let half_distance = level / (1.0 - level) * median;
        let severity: Vec<f64> = (0..n).map(|i| inputs.get(i, k - 1)).collect();
        let mean = severity.iter().sum::<f64>() / n as f64;
        let std =
            (severity.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / (n as f64 - 1.0)).sqrt();
        let model = Self {
            space,
            half_distance,
            severity_mean: mean,
            severity_std: std,
            alarm_limit: mean + tolerance_factor(n, alpha, confidence)? * std,
        };
        model.validate(k - 1)?;
        Ok(model)
    }

    /// Checks a model read from a file (p AR features).
    pub fn validate(&self, order: usize) -> Result<()> {
        self.space.validate(order + 1).map_err(|e| match e {
            AssessError::ModelFile(what) => AssessError::ModelFile(format!("health: {what}")),
            other => other,
        })?;
        let numbers = [
            self.half_distance,
            self.severity_mean,
            self.severity_std,
            self.alarm_limit,
        ];
        if numbers.iter().any(|v| !v.is_finite()) || self.half_distance <= 0.0 {
            return Err(AssessError::ModelFile(
                "health: a non-finite number or a non-positive half distance".into(),
            ));
        }
        Ok(())
    }

    /// Health in [0, 1] of a spot's input `[features, severity]`: 0 when the
    /// spot is beyond the floating-point range of the space.
    pub fn health(&self, input: &[f64]) -> Result<f64> {
        let k = self.space.n_features() as f64;
        match self.space.distance(input) {
            Ok(md) => Ok(self.half_distance / (self.half_distance + (md * k).sqrt())),
            Err(AssessError::OutOfRange { .. }) => Ok(0.0),
            Err(err) => Err(err),
        }
    }

    /// Whether a spot of this severity is in alarm.
    pub fn alarm(&self, severity: f64) -> bool {
        severity > self.alarm_limit
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn severity_is_the_power_ratio_in_db() {
        let e = [1.0, -1.0, 1.0, -1.0];
        let t = [0.1; 4];
        assert!((severity(&e, &t) - 20.0).abs() < 1e-12);
        assert!((severity(&t, &t)).abs() < 1e-12);
        assert!(severity(&e, &[0.0; 4]).is_nan());
        assert_eq!(severity(&[0.0; 4], &t), f64::NEG_INFINITY);
    }

    #[test]
    fn tolerance_factor_is_natrellas() {
        // the exact noncentral-t factor is 3.400 (scipy.stats.nct)
        let k = tolerance_factor(120, 1e-3, 0.9).unwrap();
        assert!((k - 3.396).abs() < 2e-3, "{k}");
        // more confidence, fewer spots or fewer false alarms: a larger k
        assert!(tolerance_factor(120, 1e-3, 0.99).unwrap() > k);
        assert!(tolerance_factor(30, 1e-3, 0.9).unwrap() > k);
        assert!(tolerance_factor(120, 1e-4, 0.9).unwrap() > k);
        assert!(tolerance_factor(2, 1e-3, 0.9).is_err());
    }

    #[test]
    fn monotonicity_counts_steps() {
        let m = |v: &[f64]| monotonicity(v).unwrap();
        assert_eq!(m(&[1.0, 2.0, 3.0, 4.0]), 1.0);
        assert_eq!(m(&[4.0, 3.0, 2.0, 1.0]), 1.0);
        assert_eq!(m(&[1.0, 2.0, 1.0, 2.0]), 1.0 / 3.0);
        assert_eq!(m(&[1.0, 1.0, 1.0]), 0.0);
        assert!(monotonicity(&[1.0]).is_err());
        assert!(monotonicity(&[1.0, f64::NAN]).is_err());
    }
}
