//! Prognosis (beyond the paper; the paper's conclusion asks for it): when
//! a degrading axis reaches a limit of its health index or severity, from
//! the runs recorded so far. docs/prognosis.md defines it; the NumPy
//! reference `tests/reference/prognosis.py` is written from that page.
//!
//! The model is the exponential degradation model of condition monitoring
//! (Gebraeel 2005; MATLAB's `exponentialDegradationModel` with `φ = 0`):
//! a degradation signal `S(t) = θ·exp(β t + e)`, `e ~ N(0, σ²)` per run,
//! with the non-informative prior on `(ln θ, β, ln σ)`, so that the
//! posterior of the trend `ln θ + β t` is Student's t with `n − 2` degrees
//! of freedom about the least-squares line. The signal is the one both
//! outputs already are the logarithm of:
//!
//! - health `h` (docs/health.md): `S = (1 − h)/h = D / D½`, the spot's
//!   Mahalanobis distance in units of the half-health distance, so
//!   `ln S = −logit h`: health falls on a logistic curve in time;
//! - severity in dB: `S = 10^(severity/10)`, the residual's power over the
//!   threshold's, so severity rises on a straight line in time.
//!
//! The axis reaches the limit when the trend does. `time` is where the
//! fitted line crosses the limit; `low` and `high` are the
//! `(1 ∓ confidence)/2` quantiles of that crossing time under the posterior
//! (`P(T ≤ t) = P(trend(t) ≥ limit)`); `high` is `None` when the posterior
//! gives the trend too much chance of never getting there.

use statrs::distribution::{ContinuousCDF, StudentsT};

use crate::error::{AssessError, Result};

/// Which output is forecast.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Index {
    /// The health index, in (0, 1]: it degrades downwards.
    Health,
    /// The severity, dB: it degrades upwards.
    Severity,
}

impl Index {
    /// The logarithm of the degradation signal `S` of a value of this index.
    pub fn log_signal(self, value: f64) -> f64 {
        match self {
            // health 0 (too far to compute) and 1 (at the mean) are the
            // ends of the logit: kept finite, a millionth from each end
            Index::Health => {
                let h = value.clamp(1e-6, 1.0 - 1e-6);
                ((1.0 - h) / h).ln()
            }
            Index::Severity => value * std::f64::consts::LN_10 / 10.0,
        }
    }
}

/// When the index will reach its limit.
#[derive(Debug, Clone, PartialEq)]
pub struct Forecast {
    /// The time the trend reaches the limit (the posterior median, in the
    /// runs' time unit), or `None` when it is not heading there.
    pub time: Option<f64>,
    /// The lower end of the interval (may lie before the last run: the
    /// limit may be reached already); `None` when the posterior leaves it
    /// unbounded (a trend so uncertain it may have crossed long before).
    pub low: Option<f64>,
    /// The upper end, `None` when the interval is open (the trend may
    /// never reach the limit at this confidence).
    pub high: Option<f64>,
    /// `time` minus the last run's time.
    pub remaining: Option<f64>,
    /// The interval's probability.
    pub confidence: f64,
    /// The degradation rate `β` of `S` (per unit of time) and its
    /// standard error.
    pub rate: f64,
    pub rate_se: f64,
    /// The runs the forecast is made from, and the last one's time.
    pub runs: usize,
    pub last: f64,
}

/// The model's name, as a history stores it.
pub const MODEL: &str = "exponential degradation, non-informative prior";

/// The fewest runs a forecast needs: two for the line, one for its noise.
pub const MIN_RUNS: usize = 3;

/// A forecast of when `values` (one per run, at `times`, strictly
/// increasing) reach `limit`, at the interval probability `confidence`.
pub fn forecast(
    times: &[f64],
    values: &[f64],
    index: Index,
    limit: f64,
    confidence: f64,
) -> Result<Forecast> {
    check(times, values, index, limit, confidence)?;
    let n = times.len();
    let last = times[n - 1];
    // time from the last run, in units of the history's span (conditioning)
    let span = last - times[0];
    let x: Vec<f64> = times.iter().map(|t| (t - last) / span).collect();
    let z: Vec<f64> = values.iter().map(|&v| index.log_signal(v)).collect();
    let level = index.log_signal(limit);

    // least squares of z on [1, x]
    let nf = n as f64;
    let mx = x.iter().sum::<f64>() / nf;
    let mz = z.iter().sum::<f64>() / nf;
    let sxx: f64 = x.iter().map(|xi| (xi - mx) * (xi - mx)).sum();
    let sxz: f64 = x.iter().zip(&z).map(|(xi, zi)| (xi - mx) * (zi - mz)).sum();
    let slope = sxz / sxx;
    let intercept = mz - slope * mx; // the trend at the last run (x = 0)
    let rss: f64 = x
        .iter()
        .zip(&z)
        .map(|(xi, zi)| {
            let e = zi - intercept - slope * xi;
            e * e
        })
        .sum();
    let dof = nf - 2.0;
    let s2 = (rss / dof).max(f64::MIN_POSITIVE);
    // posterior scale of the trend at x: s² (1/n + (x − mx)²/sxx)
    let se = |at: f64| (s2 * (1.0 / nf + (at - mx) * (at - mx) / sxx)).sqrt();
    let t = StudentsT::new(0.0, 1.0, dof)
        .map_err(|e| AssessError::Numerical(format!("Student's t with {dof} dof: {e}")))?;

    let rate = slope / span;
    let rate_se = (s2 / sxx).sqrt() / span;
    let mut result = Forecast {
        time: None,
        low: None,
        high: None,
        remaining: None,
        confidence,
        rate,
        rate_se,
        runs: n,
        last,
    };
    if slope <= 0.0 {
        return Ok(result); // not heading to the limit
    }
    let median = (level - intercept) / slope;
    // P(crossed by x) = P(trend(x) ≥ level) = T(g(x)), with
    // g(x) = (trend(x) − level) / se(x): one stationary point, at
    // u* = slope·sxx / (n·c) from the data's centre (c = the trend there
    // minus the level), a minimum left of the centre while the centre is
    // short of the limit, a maximum right of it once it is past. Between
    // that point and the median, and beyond, g is monotone.
    let crossed = |at: f64| t.cdf((intercept + slope * at - level) / se(at));
    let centre = intercept + slope * mx - level;
    let stationary = mx + slope * sxx / (nf * centre);
    let back = x[0] - 1e3; // a thousand spans before the first run
    let ahead = 1e3; // and after the last
    let from = if centre < 0.0 {
        stationary.max(back)
    } else {
        back
    };
    let to = if centre > 0.0 {
        stationary.min(ahead)
    } else {
        ahead
    };
    let tail = (1.0 - confidence) / 2.0;
    let at = |x: f64| last + x * span;
    if median >= from && crossed(from) <= tail {
        result.low = Some(at(bisect(&crossed, from, median, tail)));
    }
    if median <= to && crossed(to) >= 1.0 - tail {
        result.high = Some(at(bisect(&crossed, median, to, 1.0 - tail)));
    }
    result.time = Some(at(median));
    result.remaining = Some(median * span);
    Ok(result)
}

/// The `x` in `[a, b]` where the increasing `f` reaches `target`.
fn bisect(f: &impl Fn(f64) -> f64, mut a: f64, mut b: f64, target: f64) -> f64 {
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        if f(m) < target {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

fn check(times: &[f64], values: &[f64], index: Index, limit: f64, confidence: f64) -> Result<()> {
    if times.len() != values.len() {
        return Err(AssessError::Shape {
            what: "forecast",
            detail: format!("{} times for {} values", times.len(), values.len()),
        });
    }
    if times.len() < MIN_RUNS {
        return Err(AssessError::TooShort {
            what: "the history (runs)",
            needed: MIN_RUNS,
            got: times.len(),
        });
    }
    for (what, series) in [("times", times), ("values", values)] {
        if let Some(i) = series.iter().position(|v| !v.is_finite()) {
            return Err(AssessError::NonFinite {
                what,
                position: format!("run {i}"),
                value: series[i],
            });
        }
    }
    if let Some(i) = times.windows(2).position(|w| w[1] <= w[0]) {
        return Err(AssessError::OutOfRange {
            what: "time",
            position: format!("run {}", i + 1),
            value: times[i + 1],
            reason: format!(
                "runs must be in time order, one time each (run {i} is at {})",
                times[i]
            ),
        });
    }
    let health = index == Index::Health;
    if health {
        if let Some(i) = values.iter().position(|v| !(0.0..=1.0).contains(v)) {
            return Err(AssessError::OutOfRange {
                what: "health",
                position: format!("run {i}"),
                value: values[i],
                reason: "health lies in [0, 1]".into(),
            });
        }
    }
    if !limit.is_finite() || (health && !(limit > 0.0 && limit < 1.0)) {
        return Err(AssessError::setting(
            "limit",
            limit,
            "a health limit lies in (0, 1), a severity limit is finite",
        ));
    }
    if !(confidence > 0.0 && confidence < 1.0) {
        return Err(AssessError::setting(
            "confidence",
            confidence,
            "lies in (0, 1)",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Health on an exact logistic curve: `ln S = −2 + 0.1 t`.
    fn logistic(t: f64) -> f64 {
        1.0 / (1.0 + (-2.0 + 0.1 * t).exp())
    }

    #[test]
    fn an_exact_trend_is_forecast_where_it_crosses() {
        let times: Vec<f64> = (0..10).map(|d| d as f64).collect();
        let health: Vec<f64> = times.iter().map(|&t| logistic(t)).collect();
        // health 0.35 at ln S = ln(0.65/0.35): t = (2 + 0.619) / 0.1
        let truth = (2.0 + (0.65f64 / 0.35).ln()) / 0.1;
        let f = forecast(&times, &health, Index::Health, 0.35, 0.9).unwrap();
        assert!((f.time.unwrap() - truth).abs() < 1e-6, "{f:?}");
        assert!((f.remaining.unwrap() - (truth - 9.0)).abs() < 1e-6);
        assert!((f.rate - 0.1).abs() < 1e-9);
        // no noise: the interval closes on the point
        assert!((f.high.unwrap() - truth).abs() < 1e-3 && (f.low.unwrap() - truth).abs() < 1e-3);
    }

    #[test]
    fn severity_on_a_line_in_db_is_forecast_where_it_crosses() {
        let times = [0.0, 86400.0, 2.0 * 86400.0, 3.0 * 86400.0];
        let severity = [-9.0, -7.0, -5.0, -3.0];
        let f = forecast(&times, &severity, Index::Severity, 3.0, 0.9).unwrap();
        assert!((f.time.unwrap() - 6.0 * 86400.0).abs() < 1e-3, "{f:?}");
    }

    #[test]
    fn an_axis_not_degrading_has_no_time_or_an_open_interval_and_noise_widens_it() {
        let times: Vec<f64> = (0..8).map(|d| d as f64).collect();
        let mending = [0.88, 0.9, 0.89, 0.9, 0.91, 0.9, 0.91, 0.92];
        assert_eq!(
            forecast(&times, &mending[..], Index::Health, 0.35, 0.9)
                .unwrap()
                .time,
            None
        );
        // level, with a slope that is not told apart from 0: a time far
        // off, and an open interval
        let flat = [0.9, 0.91, 0.9, 0.89, 0.9, 0.91, 0.9, 0.9];
        let f = forecast(&times, &flat[..], Index::Health, 0.35, 0.9).unwrap();
        assert!(f.time.unwrap() > 100.0 && f.high.is_none(), "{f:?}");
        let jitter = [0.0, 0.05, -0.05, 0.03, -0.04, 0.02, -0.01, 0.0];
        let noisy: Vec<f64> = times
            .iter()
            .zip(jitter)
            .map(|(&t, e)| 1.0 / (1.0 + (-2.0 + 0.1 * t + e).exp()))
            .collect();
        let f = forecast(&times, &noisy, Index::Health, 0.35, 0.9).unwrap();
        let (low, high) = (f.low.unwrap(), f.high.unwrap());
        assert!(low < f.time.unwrap() && f.time.unwrap() < high, "{f:?}");
        let wide = forecast(&times, &noisy, Index::Health, 0.35, 0.99).unwrap();
        assert!(wide.low.unwrap() < low && wide.high.unwrap() > high);
    }

    #[test]
    fn bad_histories_are_errors() {
        let t = [0.0, 1.0, 2.0];
        assert!(matches!(
            forecast(&t[..2], &[0.9, 0.8], Index::Health, 0.35, 0.9),
            Err(AssessError::TooShort { .. })
        ));
        assert!(forecast(&[0.0, 2.0, 1.0], &[0.9, 0.8, 0.7], Index::Health, 0.35, 0.9).is_err());
        assert!(forecast(&t, &[0.9, f64::NAN, 0.7], Index::Health, 0.35, 0.9).is_err());
        assert!(forecast(&t, &[0.9, 1.2, 0.7], Index::Health, 0.35, 0.9).is_err());
        assert!(forecast(&t, &[0.9, 0.8, 0.7], Index::Health, 1.5, 0.9).is_err());
        assert!(forecast(&t, &[0.9, 0.8, 0.7], Index::Health, 0.35, 1.0).is_err());
        assert!(forecast(&t, &[0.9, 0.8], Index::Health, 0.35, 0.9).is_err());
    }
}
