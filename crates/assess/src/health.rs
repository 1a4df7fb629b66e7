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
//!   of `[z(eps) - z(tau), severity]` (Fisher's z of the reflection
//!   coefficients, [`ArFeature`], and the severity) to the training spots,
//!   mapped by `D_half / (D_half + D)` with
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

use crate::ar::BurgWorkspace;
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
/// the exact 3.400 of the noncentral t). `confidence` in [0.5, 1): the
/// formula takes z_c², the same for c and 1 − c.
pub fn tolerance_factor(n: usize, alpha: f64, confidence: f64) -> Result<f64> {
    if !(0.5..1.0).contains(&confidence) {
        return Err(AssessError::setting(
            "confidence",
            confidence,
            "must be in [0.5, 1) for a tolerance factor",
        ));
    }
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

/// How a window's AR model enters the health input.
///
/// The paper's feature is the coefficient difference `phi(eps) - phi(tau)`
/// (Eq. 13), and its MD and CV stay so. The coefficients of a stable AR
/// model fill a curved region (the stability domain), and in its narrow
/// directions a spot's coefficients scatter with heavy tails: on the
/// simulator's healthy spots the MD of `[phi, severity]` has twice the
/// Gaussian kurtosis's excess there and 21 spots in 10 000 beyond the
/// Gaussian 0.9995 limit. Burg's reflection coefficients `k_m` are partial
/// autocorrelations, each in (-1, 1) and asymptotically independent with
/// variance `(1 - k_m^2) / N`; Fisher's z, `atanh k_m` (the variance-
/// stabilising transform of a correlation coefficient; a log-area ratio up
/// to the factor -2), makes them nearly Gaussian with a variance that does
/// not depend on k (measured: no spot beyond that limit, the kurtosis
/// Gaussian). The health space takes `atanh k(eps) - atanh k(tau)`, and a
/// channel's `atanh k(eps_c)` (docs/health.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ArFeature {
    /// The AR coefficients phi (model files of version 4 and older).
    #[default]
    Coefficients,
    /// Fisher's z of the reflection coefficients, `atanh k` (version 5).
    FisherZ,
}

impl ArFeature {
    /// The name of the m-th (from 1) AR feature, `phi1` or `z1`.
    pub fn name(self, m: usize) -> String {
        match self {
            Self::Coefficients => format!("phi{m}"),
            Self::FisherZ => format!("z{m}"),
        }
    }

    /// Whether this is the default (not written to a model file).
    pub fn is_coefficients(&self) -> bool {
        *self == Self::Coefficients
    }

    /// These AR features of `burg`'s last fit into `out` (its order's
    /// length): the coefficients phi, or Fisher's z of the reflection
    /// coefficients (infinite for |k| = 1; the callers check).
    pub(crate) fn of_fit_into(self, burg: &BurgWorkspace, out: &mut [f64]) {
        match self {
            Self::Coefficients => {
                for (o, phi) in out.iter_mut().zip(burg.coefficients()) {
                    *o = phi;
                }
            }
            Self::FisherZ => {
                for (o, k) in out.iter_mut().zip(burg.reflection()) {
                    *o = fisher_z(*k);
                }
            }
        }
    }
}

/// Fisher's z of a reflection coefficient, `atanh k = ln((1 + k) / (1 - k)) / 2`
/// (infinite at |k| = 1, an exactly predictable window).
pub fn fisher_z(k: f64) -> f64 {
    0.5 * (hsa_math::ln(1.0 + k) - hsa_math::ln(1.0 - k))
}

/// The calibrated health index and alarm of a fitted assessor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HealthModel {
    /// How the AR models enter the health inputs (model file version 5:
    /// Fisher's z; older files: the coefficients).
    #[serde(default, skip_serializing_if = "ArFeature::is_coefficients")]
    pub ar_feature: ArFeature,
    /// Mahalanobis space of the health inputs `[z(eps) - z(tau), severity,
    /// channel features]` over the training spots ([`ArFeature`]).
    pub space: MahalanobisSpace,
    /// D at which health is 1/2.
    pub half_distance: f64,
    /// Mean and sample standard deviation of the training spots' severity, dB.
    pub severity_mean: f64,
    pub severity_std: f64,
    /// The upper alarm limit on severity, dB.
    pub alarm_limit: f64,
    /// The lower alarm limit on severity, dB (model file version 3; a
    /// version-2 model's alarm is one-sided, on severity alone).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub severity_low_limit: Option<f64>,
    /// The alarm limit on the unscaled distance D of the health inputs
    /// (model file version 3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distance_limit: Option<f64>,
}

/// The exact leave-one-out form of the squared Mahalanobis distance: the
/// distance of spot i to the space of the other n - 1 spots, from its
/// distance `d2` to the space of all n (both unscaled, `z' C^-1 z`, with
/// n - 1 in the covariance). With `u = x_i - mean`, removing x_i moves the
/// mean by `-u / (n - 1)` and the scatter by `-n/(n-1) u u'`
/// (Sherman-Morrison):
///
/// `D2_(i) = n^2 (n - 2) d2 / ((n - 1) ((n - 1)^2 - n d2))`.
///
/// In-sample distances are optimistic (their mean is k (n - 1) / n, a new
/// spot's is about k (n + 1) / (n - k - 2) under normality); these are
/// what a spot not in the training set gives. `None` where the remaining
/// spots leave no room (`n d2 >= (n - 1)^2`, a spot that alone spans a
/// direction).
pub fn leave_one_out_distance(d2: f64, n: usize) -> Option<f64> {
    let nf = n as f64;
    let room = (nf - 1.0) * (nf - 1.0) - nf * d2;
    if n < 3 || room.is_nan() || room <= 0.0 {
        return None;
    }
    Some(nf * nf * (nf - 2.0) * d2 / ((nf - 1.0) * room))
}

/// The severity limits `(low, high)`, dB, each for a rate `alpha` with
/// confidence `confidence` over training runs (docs/health.md, "Alarm").
///
/// A severity is `10 log10` of a ratio of mean squares, close to a scaled
/// F or chi-square ratio: in dB its lower tail is the heavier (the log of a
/// small mean square), and the cube root of the power ratio, `w =
/// 10^(s/30)`, is close to normal (Wilson and Hilferty 1931). A healthy
/// severity's skew lies between the two, so each limit is the wider of the
/// one-sided normal tolerance bounds ([`tolerance_factor`]) on the two
/// scales: `mean -+ k sd` of the dB values and `mean(w) -+ k sd(w)` given
/// back in dB (the cube root's is the lower on both sides). A bound on w
/// not above 0 is taken at the smallest positive double (-9200 dB).
#[cfg(feature = "train")]
pub fn severity_limits(severity: &[f64], alpha: f64, confidence: f64) -> Result<(f64, f64)> {
    const DB_PER_ROOT_NEPER: f64 = 3.0 * DB_PER_NEPER;
    let k = tolerance_factor(severity.len(), alpha, confidence)?;
    let (mean, std) = mean_std(severity);
    let roots: Vec<f64> = severity
        .iter()
        .map(|s| hsa_math::exp(s / DB_PER_ROOT_NEPER))
        .collect();
    let (root_mean, root_std) = mean_std(&roots);
    let db = |w: f64| DB_PER_ROOT_NEPER * hsa_math::ln(w.max(f64::MIN_POSITIVE));
    Ok((
        (mean - k * std).min(db(root_mean - k * root_std)),
        (mean + k * std).max(db(root_mean + k * root_std)),
    ))
}

impl HealthModel {
    /// Calibrates on the training spots' health inputs (n x k: the settled
    /// features, the severity in column `severity_column`, the channels'
    /// features).
    ///
    /// The alarm is the union of three one-sided rules, each at a share of
    /// `alpha` (so that a healthy spot is in alarm with probability at most
    /// `alpha`): severity above or below its limits ([`severity_limits`],
    /// alpha / 4 each: a fault can lower the tracking error as well as
    /// raise it), and the distance D above its limit (alpha / 2). The
    /// distance limit is set out of sample: the exact leave-one-out
    /// distances of the training spots ([`leave_one_out_distance`]), on
    /// the log scale of Fisher's z (the log of an F-distributed ratio is
    /// close to normal), and the same one-sided normal tolerance factor as
    /// the severity's: `ln D2_lim = mean + k sd` of `ln D2_(i)`.
    #[cfg(feature = "train")]
    pub fn fit(
        inputs: &Matrix,
        severity_column: usize,
        level: f64,
        alpha: f64,
        confidence: f64,
    ) -> Result<Self> {
        let space = MahalanobisSpace::fit(inputs)?;
        let k = space.n_features();
        let n = inputs.rows();
        let squared = (0..n)
            .map(|i| space.distance(inputs.row(i)).map(|md| md * k as f64))
            .collect::<Result<Vec<f64>>>()?;
        let distances: Vec<f64> = squared.iter().map(|d2| d2.sqrt()).collect();
        let median = crate::cv::median(&distances)?;
        // health(median) = level: D_half / (D_half + median) = level
        let half_distance = level / (1.0 - level) * median;
        let severity: Vec<f64> = (0..n).map(|i| inputs.get(i, severity_column)).collect();
        let (mean, std) = mean_std(&severity);
        let (low, high) = severity_limits(&severity, alpha / 4.0, confidence)?;
        let log_loo = squared
            .iter()
            .map(|&d2| {
                leave_one_out_distance(d2, n)
                    .filter(|d| *d > 0.0)
                    .map(hsa_math::ln)
                    .ok_or_else(|| {
                        AssessError::Singular(format!(
                            "a training spot's leave-one-out distance is not defined \
                             ({n} spots for {k} health features: more training spots are needed)"
                        ))
                    })
            })
            .collect::<Result<Vec<f64>>>()?;
        let (log_mean, log_std) = mean_std(&log_loo);
        let log_limit = log_mean + tolerance_factor(n, alpha / 2.0, confidence)? * log_std;
        let model = Self {
            ar_feature: ArFeature::FisherZ,
            space,
            half_distance,
            severity_mean: mean,
            severity_std: std,
            alarm_limit: high,
            severity_low_limit: Some(low),
            distance_limit: Some(hsa_math::exp(0.5 * log_limit)),
        };
        model.validate(k)?;
        Ok(model)
    }

    /// Checks a model read from a file (k health features).
    pub fn validate(&self, features: usize) -> Result<()> {
        self.space.validate(features).map_err(|e| match e {
            AssessError::ModelFile(what) => AssessError::ModelFile(format!("health: {what}")),
            other => other,
        })?;
        let numbers = [
            self.half_distance,
            self.severity_mean,
            self.severity_std,
            self.alarm_limit,
            self.severity_low_limit.unwrap_or(0.0),
            self.distance_limit.unwrap_or(1.0),
        ];
        if numbers.iter().any(|v| !v.is_finite())
            || self.half_distance <= 0.0
            || self.distance_limit.is_some_and(|d| d <= 0.0)
            || self
                .severity_low_limit
                .is_some_and(|low| low > self.alarm_limit)
        {
            return Err(AssessError::ModelFile(
                "health: a non-finite number, a non-positive half distance or distance limit, \
                 or a lower severity limit above the upper one"
                    .into(),
            ));
        }
        Ok(())
    }

    /// The unscaled distance D of a spot's health input to the training
    /// spots: infinite when beyond the floating-point range of the space.
    pub fn distance(&self, input: &[f64]) -> Result<f64> {
        let k = self.space.n_features() as f64;
        match self.space.distance(input) {
            Ok(md) => Ok((md * k).sqrt()),
            Err(AssessError::OutOfRange { .. }) => Ok(f64::INFINITY),
            Err(err) => Err(err),
        }
    }

    /// Health in [0, 1] of a spot at distance D ([`Self::distance`]): 0
    /// beyond the floating-point range of the space.
    pub fn health_at(&self, distance: f64) -> f64 {
        if distance.is_finite() {
            self.half_distance / (self.half_distance + distance)
        } else {
            0.0
        }
    }

    /// Health in [0, 1] of a spot's health input.
    pub fn health(&self, input: &[f64]) -> Result<f64> {
        self.distance(input).map(|d| self.health_at(d))
    }

    /// The health below which a spot is in alarm (the distance limit as a
    /// health); `None` for a version-2 model.
    pub fn health_limit(&self) -> Option<f64> {
        self.distance_limit.map(|d| self.health_at(d))
    }

    /// Whether a spot of this severity (dB) and distance D is in alarm.
    /// A version-2 model alarms on the upper severity limit alone.
    pub fn alarm(&self, severity: f64, distance: f64) -> bool {
        severity > self.alarm_limit
            || self.severity_low_limit.is_some_and(|low| severity < low)
            || self.distance_limit.is_some_and(|limit| distance > limit)
    }
}

/// Mean and sample standard deviation (n - 1).
#[cfg(feature = "train")]
fn mean_std(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let ss = values.iter().map(|s| (s - mean).powi(2)).sum::<f64>();
    (mean, (ss / (n - 1.0)).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(feature = "train")]
    #[test]
    fn severity_limits_are_the_wider_of_the_db_and_the_cube_root_bounds() {
        // severities whose cube roots w = 10^(s/30) are 0.3 .. 0.7: below,
        // the cube root's bound is the wider; above, the dB values'
        let roots: Vec<f64> = (0..41).map(|j| 0.3 + j as f64 / 100.0).collect();
        let severity: Vec<f64> = roots.iter().map(|w| 30.0 * w.log10()).collect();
        let (low, high) = severity_limits(&severity, 1e-3, 0.9).unwrap();
        let k = tolerance_factor(41, 1e-3, 0.9).unwrap();
        let (mean, sd) = mean_std(&roots);
        assert!(
            (10f64.powf(low / 30.0) - (mean - k * sd)).abs() < 1e-12,
            "{low}"
        );
        let (mean, sd) = mean_std(&severity);
        assert!((high - (mean + k * sd)).abs() < 1e-12, "{high}");
        // a spread too wide for a bound on w above 0: the smallest double
        let wide: Vec<f64> = [0.01, 1.0, 0.02, 0.9, 0.5]
            .iter()
            .map(|w: &f64| 30.0 * w.log10())
            .collect();
        let (low, _) = severity_limits(&wide, 1e-3, 0.9).unwrap();
        assert!(
            (low - 30.0 * f64::MIN_POSITIVE.log10()).abs() < 1e-9,
            "{low}"
        );
    }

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
        // it took 0.1 for 0.9 (z_c² is the same)
        assert!(tolerance_factor(120, 1e-3, 0.1).is_err());
        assert!(tolerance_factor(120, 1e-3, 0.5).unwrap() < k);
    }

    #[test]
    #[cfg(feature = "train")]
    fn leave_one_out_distance_is_the_distance_to_the_others() {
        // 12 spots of 3 features from a fixed sequence
        let n = 12;
        let data: Vec<f64> = (0..n * 3)
            .map(|i| ((i * 7919 % 61) as f64 / 61.0 - 0.5) * (1.0 + (i % 3) as f64))
            .collect();
        let all = Matrix::new(n, 3, data.clone()).unwrap();
        let space = MahalanobisSpace::fit(&all).unwrap();
        for i in 0..n {
            let spot = &data[i * 3..i * 3 + 3];
            let others: Vec<f64> = (0..n)
                .filter(|&j| j != i)
                .flat_map(|j| data[j * 3..j * 3 + 3].to_vec())
                .collect();
            let rest = MahalanobisSpace::fit(&Matrix::new(n - 1, 3, others).unwrap()).unwrap();
            let direct = 3.0 * rest.distance(spot).unwrap();
            let d2 = 3.0 * space.distance(spot).unwrap();
            let loo = leave_one_out_distance(d2, n).unwrap();
            assert!(
                (loo - direct).abs() < 1e-9 * direct,
                "{i}: {loo} vs {direct}"
            );
            assert!(loo > d2);
        }
        assert!(leave_one_out_distance(121.0 / 12.0, 12).is_none());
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
