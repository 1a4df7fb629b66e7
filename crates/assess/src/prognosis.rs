//! Prognosis (beyond the paper; the paper's conclusion asks for it): when
//! a degrading axis reaches a limit of its health index or severity, from
//! the runs recorded so far. docs/prognosis.md defines it; the NumPy/SciPy
//! reference `tests/reference/prognosis.py` is written from that page.
//!
//! The degradation signal is the quantity both outputs already are the
//! logarithm of:
//!
//! - health `h` (docs/health.md): `S = (1 − h)/h = D / D½`, the spot's
//!   Mahalanobis distance in units of the half-health distance;
//! - severity in dB: `S = 10^(severity/10)`, the residual's power over the
//!   threshold's.
//!
//! The model is power-law degradation, `S(t)^λ` on a straight line in time
//! (the Box–Cox family, `(S^λ − 1)/λ`, `ln S` at `λ = 0`) with normal noise
//! per run: `λ = 0` is the exponential degradation model of condition
//! monitoring (Gebraeel 2005; MATLAB's `exponentialDegradationModel`),
//! `λ = 1` linear degradation, and between them `S ∝ (t − t0)^(1/λ)`, a
//! power law with an onset before the history; above 1 the growth slows,
//! as a distance made of logarithmic features (the severity in dB) does
//! when the fault's power grows as a power of time. Each `λ` of a grid on
//! [0, 2] gets the non-informative prior on its line and noise, under which
//! the posterior of its trend is Student's t with `n − 2` degrees of
//! freedom about the least-squares line, and the grid a uniform prior:
//! the forecast averages them by their marginal likelihood (Bayesian model
//! averaging). `P(T ≤ t) = Σ w_λ P(trend_λ(t) ≥ limit_λ)`; `time` is its
//! median, `low` and `high` its `(1 ∓ confidence)/2` quantiles.
//!
//! The lines are fitted to the later half of the runs ([`fitted_runs`]):
//! the index of a young fault is mostly the healthy scatter, which follows
//! another law than the fault's growth, and a share of the history (not a
//! time window) makes the same forecast of the same degradation at any
//! speed, in any time unit.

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
    /// runs' time unit), or `None` when the posterior gives it less than
    /// even odds of ever getting there.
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
    /// The exponential model's (`λ = 0`) degradation rate `β` of `S`
    /// (per unit of time) and its standard error.
    pub rate: f64,
    pub rate_se: f64,
    /// The posterior mean of the power `λ` (0: exponential, 1: linear, 2:
    /// the square root of a line).
    pub power: f64,
    /// The runs the lines are fitted to (the later half of the history,
    /// [`fitted_runs`]), and the last one's time.
    pub runs: usize,
    pub last: f64,
}

/// The model's name, as a history stores it.
pub const MODEL: &str =
    "power-law degradation (Box-Cox 0..2, Bayesian model average) of the later half of the runs";

/// The powers `λ` averaged over: 0, 0.05, …, 2.
pub const POWERS: usize = 41;

/// The largest power `λ` of the grid.
const TOP_POWER: f64 = 2.0;

/// The fewest runs a forecast needs: two for the line, one for its noise.
pub const MIN_RUNS: usize = 3;

/// How many of a history's `n` runs the lines are fitted to: its later
/// half, `⌈n/2⌉`, and at least [`MIN_RUNS`].
pub fn fitted_runs(n: usize) -> usize {
    n.div_ceil(2).max(MIN_RUNS).min(n)
}

/// A forecast of when `values` (one per run, at `times`, strictly
/// increasing) reach `limit`, at the interval probability `confidence`,
/// from the later half of the runs ([`fitted_runs`]).
pub fn forecast(
    times: &[f64],
    values: &[f64],
    index: Index,
    limit: f64,
    confidence: f64,
) -> Result<Forecast> {
    check(times, values, index, limit, confidence)?;
    let first = times.len() - fitted_runs(times.len());
    let (times, values) = (&times[first..], &values[first..]);
    let n = times.len();
    let nf = n as f64;
    let last = times[n - 1];
    // time from the last run, in units of the history's span (conditioning)
    let span = last - times[0];
    let x: Vec<f64> = times.iter().map(|t| (t - last) / span).collect();
    let log_s: Vec<f64> = values.iter().map(|&v| index.log_signal(v)).collect();
    let log_limit = index.log_signal(limit);
    let jacobian: f64 = log_s.iter().sum();
    let t = StudentsT::new(0.0, 1.0, nf - 2.0)
        .map_err(|e| AssessError::Numerical(format!("Student's t with {} dof: {e}", nf - 2.0)))?;

    let lines: Vec<Line> = (0..POWERS)
        .map(|k| {
            let power = TOP_POWER * k as f64 / (POWERS - 1) as f64;
            let y: Vec<f64> = log_s.iter().map(|&l| box_cox(l, power)).collect();
            Line::fit(&x, &y, box_cox(log_limit, power), power, jacobian)
        })
        .collect();
    // posterior weights of the powers, from their log marginal likelihoods
    let top = lines
        .iter()
        .map(|l| l.log_evidence)
        .fold(f64::NEG_INFINITY, f64::max);
    let weights: Vec<f64> = lines.iter().map(|l| (l.log_evidence - top).exp()).collect();
    let total: f64 = weights.iter().sum();
    // the powers that carry the posterior: one of weight below 1e-12 of the
    // total moves P(T ≤ t) by less than that (and the grid's 41 by less
    // than 5e-11), at a Student's t CDF per power and per bisection step
    let carrying: Vec<(&Line, f64)> = lines
        .iter()
        .zip(&weights)
        .filter(|&(_, &w)| w >= 1e-12 * total)
        .map(|(line, &w)| (line, w))
        .collect();
    let crossed = |at: f64| {
        carrying
            .iter()
            .map(|(line, w)| w * line.crossed(&t, at))
            .sum::<f64>()
            / total
    };
    let exponential = &lines[0];
    let mut result = Forecast {
        time: None,
        low: None,
        high: None,
        remaining: None,
        confidence,
        rate: exponential.slope / span,
        rate_se: (exponential.s2 / exponential.sxx).sqrt() / span,
        power: lines
            .iter()
            .zip(&weights)
            .map(|(l, w)| w * l.power)
            .sum::<f64>()
            / total,
        runs: n,
        last,
    };
    let back = x[0] - 1e3; // a thousand spans before the first run
    let ahead = 1e3; // and after the last
    // the p-quantile of T between a and b, None when P(T ≤ x) does not
    // reach p there
    // reach p there; as the bracket (below p, at or above p) that holds it
    let quantile = |p: f64, a: f64, b: f64| {
        (crossed(a) <= p && crossed(b) >= p).then(|| bisect(&crossed, a, b, p))
    };
    let mid = |(a, b): (f64, f64)| last + 0.5 * (a + b) * span;
    let tail = (1.0 - confidence) / 2.0;
    if let Some((below, above)) = quantile(0.5, back, ahead) {
        let median = 0.5 * (below + above);
        result.time = Some(last + median * span);
        result.remaining = Some(median * span);
        result.low = quantile(tail, back, above).map(mid);
        result.high = quantile(1.0 - tail, below, ahead).map(mid);
    }
    Ok(result)
}

/// `(S^λ − 1)/λ` of `ln S`, `ln S` at `λ = 0`.
fn box_cox(log_s: f64, power: f64) -> f64 {
    if power == 0.0 {
        log_s
    } else {
        ((power * log_s).exp() - 1.0) / power
    }
}

/// One power's least-squares line, its posterior and its evidence.
struct Line {
    power: f64,
    intercept: f64, // the trend at the last run (x = 0)
    slope: f64,
    s2: f64,
    n: f64,
    mx: f64,
    sxx: f64,
    level: f64,
    // g's monotone range (see `crossed`)
    from: f64,
    to: f64,
    log_evidence: f64,
}

impl Line {
    fn fit(x: &[f64], y: &[f64], level: f64, power: f64, jacobian: f64) -> Self {
        let n = x.len() as f64;
        let mx = x.iter().sum::<f64>() / n;
        let my = y.iter().sum::<f64>() / n;
        let sxx: f64 = x.iter().map(|xi| (xi - mx) * (xi - mx)).sum();
        let sxy: f64 = x.iter().zip(y).map(|(xi, yi)| (xi - mx) * (yi - my)).sum();
        let slope = sxy / sxx;
        let intercept = my - slope * mx;
        let rss: f64 = x
            .iter()
            .zip(y)
            .map(|(xi, yi)| (yi - intercept - slope * xi).powi(2))
            .sum::<f64>()
            .max(f64::MIN_POSITIVE);
        // P(crossed by x) = T(g(x)), g(x) = (trend(x) − level) / se(x), has
        // one stationary point, at slope·sxx / (n·c) from the data's centre
        // (c = the trend there minus the level): a minimum left of the
        // centre while the centre is short of the limit, a maximum right of
        // it once it is past. `crossed` holds g at that point beyond it, so
        // that each power's P(T ≤ x) is non-decreasing, as a CDF is.
        let centre = intercept + slope * mx - level;
        let stationary = mx + slope * sxx / (n * centre);
        Line {
            power,
            intercept,
            slope,
            s2: rss / (n - 2.0),
            n,
            mx,
            sxx,
            level,
            from: if centre < 0.0 {
                stationary
            } else {
                f64::NEG_INFINITY
            },
            to: if centre > 0.0 {
                stationary
            } else {
                f64::INFINITY
            },
            // the marginal likelihood of y under the non-informative prior,
            // up to a constant shared by every power, with the Jacobian of
            // the transform (Box & Cox 1964): Σ (λ − 1) ln S
            log_evidence: -0.5 * (n - 2.0) * rss.ln() + (power - 1.0) * jacobian,
        }
    }

    /// `P(trend(x) ≥ level)` under this line's posterior.
    fn crossed(&self, t: &StudentsT, x: f64) -> f64 {
        let x = x.clamp(self.from, self.to);
        let se = (self.s2 * (1.0 / self.n + (x - self.mx).powi(2) / self.sxx)).sqrt();
        t.cdf((self.intercept + self.slope * x - self.level) / se)
    }
}

/// The bracket `(a, b)`, `f(a) < target ≤ f(b)` as far as the ends allow,
/// 1e-10 wide (history spans: a second in three centuries of daily runs),
/// where the non-decreasing `f` reaches `target` in `[a, b]`.
fn bisect(f: &impl Fn(f64) -> f64, mut a: f64, mut b: f64, target: f64) -> (f64, f64) {
    while b - a > 1e-10 {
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
    (a, b)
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
    fn the_lines_are_fitted_to_the_later_half_of_the_runs() {
        assert_eq!(
            [3, 4, 5, 6, 7, 20, 21].map(fitted_runs),
            [3, 3, 3, 3, 4, 10, 11]
        );
        // ten runs of healthy scatter about ln S = −2.2, then ten on the
        // line ln S = −2 + 0.1 t: the forecast is the line's crossing, as
        // if the scatter had not been recorded
        let times: Vec<f64> = (0..20).map(|d| d as f64).collect();
        let scatter: [f64; 10] = [0.1, -0.1, 0.05, 0.0, -0.05, 0.1, -0.1, 0.0, 0.05, -0.05];
        let health: Vec<f64> = times
            .iter()
            .map(|&t| match scatter.get(t as usize) {
                Some(e) => 1.0 / (1.0 + (-2.2 + e).exp()),
                None => logistic(t),
            })
            .collect();
        let f = forecast(&times, &health, Index::Health, 0.35, 0.9).unwrap();
        let truth = (2.0 + (0.65f64 / 0.35).ln()) / 0.1;
        assert!((f.time.unwrap() - truth).abs() < 1e-6, "{f:?}");
        assert_eq!(f.runs, 10);
    }

    #[test]
    fn a_growth_that_slows_is_followed_beyond_a_line() {
        // S = sqrt(0.1 t + 0.2): S² on a line, λ = 2 at the top of the grid
        let times: Vec<f64> = (0..12).map(|d| d as f64).collect();
        let health: Vec<f64> = times
            .iter()
            .map(|&t| 1.0 / (1.0 + (0.1 * t + 0.2).sqrt()))
            .collect();
        let f = forecast(&times, &health, Index::Health, 0.35, 0.9).unwrap();
        let truth = ((0.65f64 / 0.35).powi(2) - 0.2) / 0.1;
        assert!((f.time.unwrap() - truth).abs() < 1e-6, "{f:?}");
        assert!((f.power - 2.0).abs() < 1e-9, "{f:?}");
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
        assert!(
            f.time.is_none_or(|t| t > 100.0) && f.high.is_none(),
            "{f:?}"
        );
        // sixteen runs: the lines see the later eight
        let times: Vec<f64> = (0..16).map(|d| d as f64).collect();
        let jitter = [0.0, 0.05, -0.05, 0.03, -0.04, 0.02, -0.01, 0.0];
        let noisy: Vec<f64> = times
            .iter()
            .zip(jitter.iter().cycle())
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
