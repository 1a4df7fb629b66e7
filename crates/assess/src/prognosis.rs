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
//! The model is degradation on a straight line in time after a transform
//! of `S` ([`Transform`]), with normal noise per run: a power of `S` (the
//! Box–Cox family, `(S^λ − 1)/λ`, `ln S` at `λ = 0`; `λ = 0` is the
//! exponential degradation model of condition monitoring, Gebraeel 2005,
//! MATLAB's `exponentialDegradationModel`; `λ = 1` linear; between them
//! `S ∝ (t − t0)^(1/λ)`; above 1 the growth slows), or a power of `e^S`
//! (`(e^(βS) − 1)/β`: `S` grows as the logarithm of a line, as a distance
//! made of logarithmic features does when the fault itself grows on one).
//! Each transform gets the non-informative prior on its line and noise,
//! under which a run's value is Student's t with `n − 2` degrees of
//! freedom about the least-squares line, and the transforms a uniform
//! prior: the forecast averages them by their marginal likelihood
//! (Bayesian model averaging). `P(T ≤ t) = Σ w P(run_k(t) ≥ limit_k)`;
//! `time` is its median, `low` and `high` its `(1 ∓ confidence)/2`
//! quantiles.
//!
//! The lines are fitted to the later half of the runs ([`fitted_runs`]):
//! the index of a young fault is mostly the healthy scatter, which follows
//! another law than the fault's growth, and a share of the history (not a
//! time window) makes the same forecast of the same degradation at any
//! speed, in any time unit.
//!
//! What the family misses at the horizon, axes that have reached the limit
//! show: a [`Calibration`] learns from their forecasts the levels at which
//! the interval holds the truth at its stated rate.

use std::cell::RefCell;
use std::ops::ControlFlow;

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
    /// Whether a run's `value` is at or past `limit`: health at or below
    /// it, severity at or above.
    pub fn is_past(self, value: f64, limit: f64) -> bool {
        match self {
            Index::Health => value <= limit,
            Index::Severity => value >= limit,
        }
    }

    /// The logarithm of the degradation signal `S` of a value of this index.
    pub fn log_signal(self, value: f64) -> f64 {
        match self {
            // health 0 (too far to compute) and 1 (at the mean) are the
            // ends of the logit: kept finite, a millionth from each end
            Index::Health => {
                let h = value.clamp(1e-6, 1.0 - 1e-6);
                hsa_math::ln((1.0 - h) / h)
            }
            Index::Severity => value * std::f64::consts::LN_10 / 10.0,
        }
    }
}

/// When the index will reach its limit.
#[derive(Debug, Clone, PartialEq)]
pub struct Forecast {
    /// The time the trend reaches the limit (the posterior median, or the
    /// quantile at a [`Calibration`]'s median level; in the runs' time
    /// unit), or `None` when the posterior does not reach that probability
    /// of ever getting there (less than even odds, uncalibrated).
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
    /// Whether the limit is reached already: the last run is at or past it
    /// (the truth of a [`Calibration`]). The trend may still put `time`
    /// after the last run (a run's noise), or before it (`remaining` < 0:
    /// the trend is past the limit); a history past the limit all along
    /// has no `time`.
    pub reached: bool,
    /// The interval's probability, and the probabilities of `T ≤ low` and
    /// `T ≤ high` under the forecast: `(1 ∓ confidence)/2`, or those of a
    /// [`Calibration`].
    pub confidence: f64,
    pub levels: (f64, f64),
    /// The exponential model's (`λ = 0`) degradation rate `β` of `S`
    /// (per unit of time) and its standard error.
    pub rate: f64,
    pub rate_se: f64,
    /// The posterior mean of the power `λ` among the powers of `S` (0:
    /// exponential, 1: linear, 2: the square root of a line), and the
    /// posterior probability of the powers of `e^S` (logarithmic growth).
    pub power: f64,
    pub logarithmic: f64,
    /// The runs the lines are fitted to (the later half of the history,
    /// [`fitted_runs`]), and the last one's time.
    pub runs: usize,
    pub last: f64,
}

/// The model's name, as a history stores it.
pub const MODEL: &str = "degradation on a line after a power of S (Box-Cox 0..2) or of e^S (0.05..2), \
     Bayesian model average, a run's noise, of the later half of the runs";

/// The powers of `S` averaged over: `λ` = 0, 0.05, …, 2.
pub const POWERS: usize = 41;

/// The powers of `e^S` averaged over: `β` = 0.05, 0.10, …, 2.
pub const EXPONENTIALS: usize = 40;

/// The grids' step.
const STEP: f64 = 0.05;

/// A transform of the degradation signal `S` under which it degrades on a
/// straight line in time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Transform {
    /// `(S^λ − 1)/λ`, `ln S` at `λ = 0` (Box & Cox 1964).
    Power(f64),
    /// `(e^(βS) − 1)/β`, `β > 0`: the Box–Cox transform of `e^S`.
    Exponential(f64),
}

impl Transform {
    /// The grids the forecast averages over: [`POWERS`] powers of `S`,
    /// then [`EXPONENTIALS`] of `e^S`.
    pub fn grid() -> impl Iterator<Item = Transform> {
        let powers = (0..POWERS).map(|k| Transform::Power(STEP * k as f64));
        let exponentials = (1..=EXPONENTIALS).map(|k| Transform::Exponential(STEP * k as f64));
        powers.chain(exponentials)
    }

    /// The transform of `S`, from `ln S`.
    pub fn apply(self, log_s: f64) -> f64 {
        match self {
            Transform::Power(0.0) => log_s,
            Transform::Power(power) => (hsa_math::exp(power * log_s) - 1.0) / power,
            Transform::Exponential(beta) => {
                (hsa_math::exp(beta * hsa_math::exp(log_s)) - 1.0) / beta
            }
        }
    }

    /// The log of the transform's Jacobian `Π dy/dS` over the runs, from
    /// their `ln S`: `Σ (λ − 1) ln S` or `Σ β S`.
    fn log_jacobian(self, log_s: &[f64]) -> f64 {
        match self {
            Transform::Power(power) => (power - 1.0) * log_s.iter().sum::<f64>(),
            Transform::Exponential(beta) => {
                beta * log_s.iter().map(|&l| hsa_math::exp(l)).sum::<f64>()
            }
        }
    }
}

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
    check_confidence(confidence)?;
    let tail = (1.0 - confidence) / 2.0;
    Ok(Posterior::fit(times, values, index, limit)?.forecast(confidence, (tail, 1.0 - tail), 0.5))
}

/// The forecast of [`forecast`] with its interval at the levels of a
/// [`Calibration`]: the quantiles at which the forecasts of axes that have
/// reached the limit held their true time at the calibration's confidence.
pub fn calibrated_forecast(
    times: &[f64],
    values: &[f64],
    index: Index,
    limit: f64,
    calibration: &Calibration,
) -> Result<Forecast> {
    if calibration.index != index || calibration.limit != limit {
        return Err(AssessError::setting(
            "calibration",
            calibration.limit,
            "was made for another index or limit than the forecast's",
        ));
    }
    Ok(Posterior::fit(times, values, index, limit)?.forecast(
        calibration.confidence,
        calibration.levels,
        calibration.median,
    ))
}

/// `P(T ≤ at)`: the probability the forecast from these runs gives the
/// limit's being reached by time `at` (the probability integral transform
/// of a true crossing time, where one is known).
pub fn probability(
    times: &[f64],
    values: &[f64],
    index: Index,
    limit: f64,
    at: f64,
) -> Result<f64> {
    if !at.is_finite() {
        return Err(AssessError::setting("at", at, "is a finite time"));
    }
    let posterior = Posterior::fit(times, values, index, limit)?;
    Ok(posterior.crossed((at - posterior.last) / posterior.span))
}

/// The interval's levels learned from axes that have reached the limit
/// (recalibration of the forecast's distribution, Kuleshov et al. 2018):
/// each such axis's forecasts from the middle of its life on (from the run
/// at half the runs before the limit, and at least [`MIN_RUNS`] runs), the
/// probability each gave the true time (the first run at or past the
/// limit), and the `(1 ∓ confidence)/2` quantiles of those probabilities.
/// Where the forecasts are calibrated the levels are `(1 ∓ confidence)/2`
/// themselves; where the truth falls late more often than they say, the
/// high level moves towards 1.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    pub index: Index,
    pub limit: f64,
    pub confidence: f64,
    /// The probabilities at which `low` and `high` are taken.
    pub levels: (f64, f64),
    /// The probability at which `time` is taken: the probabilities'
    /// median (the recalibrated forecast's median; 0.5 uncalibrated), so
    /// that the forecast lies within its interval.
    pub median: f64,
    /// The forecasts the levels are learned from, and the axes they come
    /// from.
    pub forecasts: usize,
    pub axes: usize,
}

impl Calibration {
    /// Learns the levels from `axes`, each its runs' times and values;
    /// axes that never reach the limit, or reach it (or end) before a
    /// forecast can be made, are passed over.
    pub fn fit(
        axes: &[(&[f64], &[f64])],
        index: Index,
        limit: f64,
        confidence: f64,
    ) -> Result<Self> {
        Self::fit_with(axes, index, limit, confidence, &mut |_| {
            ControlFlow::Continue(())
        })
    }

    /// [`Calibration::fit`], calling `monitor` with the number of axes done
    /// before each axis: a `Break` stops with [`AssessError::Cancelled`].
    pub fn fit_with(
        axes: &[(&[f64], &[f64])],
        index: Index,
        limit: f64,
        confidence: f64,
        monitor: &mut dyn FnMut(usize) -> ControlFlow<()>,
    ) -> Result<Self> {
        check_confidence(confidence)?;
        let mut probabilities = Vec::new();
        let mut used = 0;
        for (done, &(times, values)) in axes.iter().enumerate() {
            if monitor(done).is_break() {
                return Err(AssessError::Cancelled);
            }
            if times.len() == values.len() && times.len() < MIN_RUNS {
                continue; // too short for any forecast
            }
            check(times, values, index, limit).map_err(|error| on_axis(error, done))?;
            let Some(reached) = values.iter().position(|&v| index.is_past(v, limit)) else {
                continue;
            };
            let first = (reached / 2).max(MIN_RUNS - 1);
            if first >= reached {
                continue;
            }
            used += 1;
            for last in first..reached {
                let runs = last + 1;
                probabilities.push(probability(
                    &times[..runs],
                    &values[..runs],
                    index,
                    limit,
                    times[reached],
                )?);
            }
        }
        if probabilities.is_empty() {
            return Err(AssessError::TooShort {
                what: "the calibration's axes (those that reached the limit after their third \
                       run, whose earlier forecasts it learns from)",
                needed: 1,
                got: 0,
            });
        }
        // the (1 − c)/2 quantile of fewer than 1/((1 − c)/2) probabilities
        // is their lowest, or a share of the way to the next: one forecast
        // gave an interval of no width
        let tail = (1.0 - confidence) / 2.0;
        let needed = min_forecasts(confidence);
        if probabilities.len() < needed {
            return Err(AssessError::TooShort {
                what: "the calibration's forecasts (the interval's levels are their \
                       probabilities' (1 - confidence)/2 and (1 + confidence)/2 quantiles, \
                       which need at least 2/(1 - confidence) of them; from the axes that \
                       reached the limit, after their third run)",
                needed,
                got: probabilities.len(),
            });
        }
        probabilities.sort_by(f64::total_cmp);
        Ok(Calibration {
            index,
            limit,
            confidence,
            levels: (
                sample_quantile(&probabilities, tail),
                sample_quantile(&probabilities, 1.0 - tail),
            ),
            median: sample_quantile(&probabilities, 0.5),
            forecasts: probabilities.len(),
            axes: used,
        })
    }
}

/// The fewest forecasts a calibration at `confidence` learns from:
/// 2/(1 − confidence) (20 at 0.9), so that at least one probability is
/// expected beyond each level and the levels' sample quantiles are not
/// the lowest and highest probability, or one probability alone.
pub fn min_forecasts(confidence: f64) -> usize {
    // 2/(1 − 0.9) is 20.000000000000004 in floating point
    (2.0 / (1.0 - confidence) * (1.0 - 1e-12)).ceil() as usize
}

/// `error` of the history of axis `axis` (of several), saying which.
fn on_axis(error: AssessError, axis: usize) -> AssessError {
    match error {
        AssessError::NonFinite {
            what,
            position,
            value,
        } => AssessError::NonFinite {
            what,
            position: format!("axis {axis}, {position}"),
            value,
        },
        AssessError::OutOfRange {
            what,
            position,
            value,
            reason,
        } => AssessError::OutOfRange {
            what,
            position: format!("axis {axis}, {position}"),
            value,
            reason,
        },
        AssessError::Shape { what, detail } => AssessError::Shape {
            what,
            detail: format!("axis {axis}: {detail}"),
        },
        other => other,
    }
}

/// The `p`-quantile of sorted samples, interpolated linearly between order
/// statistics (Hyndman and Fan's type 7, numpy's default).
fn sample_quantile(sorted: &[f64], p: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * p;
    let below = h.floor() as usize;
    let above = (below + 1).min(sorted.len() - 1);
    sorted[below] + (h - below as f64) * (sorted[above] - sorted[below])
}

/// The posterior of the crossing time from one history: every transform's
/// line and its weight.
struct Posterior {
    lines: Vec<Line>,
    /// The lines that carry the posterior, as (index, weight).
    carrying: Vec<(usize, f64)>,
    power: f64,
    logarithmic: f64,
    /// Student's t's degrees of freedom, n − 2.
    dof: f64,
    n: usize,
    /// The first fitted run's time, in spans from the last (x of the first).
    first: f64,
    last: f64,
    span: f64,
    /// The last run is at or past the limit.
    reached: bool,
}

impl Posterior {
    fn fit(times: &[f64], values: &[f64], index: Index, limit: f64) -> Result<Self> {
        check(times, values, index, limit)?;
        let reached = index.is_past(values[values.len() - 1], limit);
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
        let dof = nf - 2.0;
        if dof <= 0.0 {
            return Err(AssessError::Numerical(format!(
                "Student's t with {dof} degrees of freedom"
            )));
        }
        // every transform's line; one whose values overflow (e^(βS) of a
        // large S) has no line, and no weight
        let lines: Vec<Line> = Transform::grid()
            .filter_map(|transform| {
                let y: Vec<f64> = log_s.iter().map(|&l| transform.apply(l)).collect();
                let level = transform.apply(log_limit);
                let jacobian = transform.log_jacobian(&log_s);
                (y.iter().all(|v| v.is_finite()) && level.is_finite() && jacobian.is_finite())
                    .then(|| Line::fit(&x, &y, level, transform, jacobian))
                    .filter(|line| line.log_evidence.is_finite())
            })
            .collect();
        let weights = posterior(lines.iter());
        // the transforms that carry the posterior: one of weight below 1e-12
        // moves P(T ≤ t) by less than that (and the grids' 81 by less than
        // 1e-10), at a Student's t CDF per transform and per step of the
        // search
        let carrying = weights
            .iter()
            .enumerate()
            .filter(|&(_, &w)| w >= 1e-12)
            .map(|(i, &w)| (i, w))
            .collect();
        let is_power = |l: &Line| matches!(l.transform, Transform::Power(_));
        // λ given that S's growth is a power law: the powers' weights among
        // themselves
        let powers: Vec<&Line> = lines.iter().filter(|l| is_power(l)).collect();
        let power = posterior(powers.iter().copied())
            .iter()
            .zip(&powers)
            .map(|(w, l)| match l.transform {
                Transform::Power(power) => w * power,
                Transform::Exponential(_) => 0.0,
            })
            .sum();
        let logarithmic = lines
            .iter()
            .zip(&weights)
            .filter(|(l, _)| !is_power(l))
            .map(|(_, w)| w)
            .sum();
        Ok(Posterior {
            lines,
            carrying,
            power,
            logarithmic,
            dof,
            n,
            first: x[0],
            last,
            span,
            reached,
        })
    }

    /// `P(T ≤ x)`, x in spans from the last run.
    fn crossed(&self, x: f64) -> f64 {
        self.carrying
            .iter()
            .map(|&(i, w)| w * self.lines[i].crossed(self.dof, x))
            .sum()
    }

    /// The median and the `levels` quantiles of T.
    /// The forecast: `time` the `median` quantile of T (0.5, or a
    /// calibration's), the interval at `levels`.
    fn forecast(&self, confidence: f64, levels: (f64, f64), median: f64) -> Forecast {
        let (last, span) = (self.last, self.span);
        let exponential = &self.lines[0]; // ln S, which never overflows
        let mut result = Forecast {
            time: None,
            low: None,
            high: None,
            remaining: None,
            reached: self.reached,
            confidence,
            levels,
            rate: exponential.slope / span,
            rate_se: (exponential.s2 / exponential.sxx).sqrt() / span,
            power: self.power,
            logarithmic: self.logarithmic,
            runs: self.n,
            last,
        };
        let back = self.first - 1e3; // a thousand spans before the first run
        let ahead = 1e3; // and after the last
        // P(T ≤ x) where the searches have been, so that each search starts
        // from the tightest bracket the others left
        let seen = RefCell::new(Vec::new());
        let evaluate = |at: f64| {
            let p = self.crossed(at);
            seen.borrow_mut().push((at, p));
            p
        };
        let (at_back, at_ahead) = (evaluate(back), evaluate(ahead));
        // where the weightier lines cross the level (each its own median):
        // the mixture's median lies about there, and the searches start
        // from the bracket they leave
        let crossings = self
            .carrying
            .iter()
            .filter(|&&(_, w)| w >= 1e-3)
            .map(|&(i, _)| {
                let line = &self.lines[i];
                (line.level - line.intercept) / line.slope
            })
            .filter(|x| *x > back && *x < ahead);
        let (earliest, latest) = crossings
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            });
        if earliest <= latest {
            evaluate(earliest);
            evaluate(latest);
        }
        // the p-quantile of T, None when P(T ≤ x) does not reach p between
        // back and ahead; as the bracket (below p, at or above p) that holds it
        let quantile = |p: f64| {
            (at_back <= p && at_ahead >= p).then(|| {
                let (mut a, mut b) = ((back, at_back), (ahead, at_ahead));
                for &(x, v) in seen.borrow().iter() {
                    if v < p && x > a.0 {
                        a = (x, v);
                    } else if v >= p && x < b.0 {
                        b = (x, v);
                    }
                }
                solve(&evaluate, a, b, p)
            })
        };
        let mid = |(a, b): (f64, f64)| last + 0.5 * (a + b) * span;
        if let Some((below, above)) = quantile(median) {
            let median = 0.5 * (below + above);
            result.time = Some(last + median * span);
            result.remaining = Some(median * span);
            result.low = quantile(levels.0).map(mid);
            result.high = quantile(levels.1).map(mid);
        }
        result
    }
}

/// The posterior weights of `lines`, from their log marginal likelihoods
/// (a uniform prior over them), summing to 1.
fn posterior<'a>(lines: impl Iterator<Item = &'a Line>) -> Vec<f64> {
    let lines: Vec<&Line> = lines.collect();
    let top = lines
        .iter()
        .map(|l| l.log_evidence)
        .fold(f64::NEG_INFINITY, f64::max);
    let weights: Vec<f64> = lines
        .iter()
        .map(|l| hsa_math::exp(l.log_evidence - top))
        .collect();
    let total: f64 = weights.iter().sum();
    weights.into_iter().map(|w| w / total).collect()
}

/// One transform's least-squares line, its posterior and its evidence.
struct Line {
    transform: Transform,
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
    fn fit(x: &[f64], y: &[f64], level: f64, transform: Transform, jacobian: f64) -> Self {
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
        // P(a run at x is past the level) = T(g(x)), g(x) = (trend(x) −
        // level) / se(x), se² = s²·(1 + 1/n + (x − mx)²/sxx) (a run's noise
        // and the line's uncertainty), has one stationary point, at
        // slope·(1 + 1/n)·sxx / c from the data's centre (c = the trend there
        // minus the level): a minimum left of the centre while the centre is
        // short of the limit, a maximum right of it once it is past.
        // `crossed` holds g at that point beyond it, so that each
        // transform's P(T ≤ x) is non-decreasing, as a CDF is.
        let centre = intercept + slope * mx - level;
        let stationary = mx + slope * (1.0 + 1.0 / n) * sxx / centre;
        Line {
            transform,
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
            // the marginal likelihood of S under the non-informative prior,
            // up to a constant shared by every transform (Box & Cox 1964,
            // their Bayesian analysis): the residuals of y scaled by the
            // Jacobian's geometric mean J^(1/n), which is what makes it the
            // same for S in any unit, ν = n − 2 of them free:
            // −ν/2 · ln(RSS / J^(2/n))
            log_evidence: -0.5 * (n - 2.0) * hsa_math::ln(rss) + (n - 2.0) / n * jacobian,
        }
    }

    /// `P(a run at x is at or past the level)` under this line's posterior,
    /// Student's t with `dof` degrees of freedom.
    fn crossed(&self, dof: f64, x: f64) -> f64 {
        let x = x.clamp(self.from, self.to);
        let se = (self.s2 * (1.0 + 1.0 / self.n + (x - self.mx).powi(2) / self.sxx)).sqrt();
        hsa_math::students_t_cdf((self.intercept + self.slope * x - self.level) / se, dof)
    }
}

/// The bracket `(a, b)`, `f(a) < target ≤ f(b)` as far as the ends allow,
/// [`WIDTH`] wide, where the non-decreasing `f` reaches `target` in `[a,
/// b]`, given `f` at the ends. Regula falsi with the Illinois rule (the end
/// kept twice has its value halved toward the target): where it has
/// converged (a step shorter than the width) one probe at half the width
/// on the root's other side closes the bracket; bisection after
/// [`SECANT_STEPS`] steps, which bounds the search whatever `f` is.
fn solve(
    f: &impl Fn(f64) -> f64,
    (mut a, fa): (f64, f64),
    (mut b, fb): (f64, f64),
    target: f64,
) -> (f64, f64) {
    // the ends' values less the target as the secant sees them (Illinois:
    // halved), and which end the last step kept
    let (mut ga, mut gb) = (fa - target, fb - target);
    let mut kept = 0i8; // −1: a was kept, 1: b was kept
    let mut previous = f64::NAN;
    let mut steps = 0;
    while b - a > WIDTH {
        let secant = a - (b - a) * ga / (gb - ga);
        let m = if steps < SECANT_STEPS && secant > a && secant < b {
            secant
        } else {
            0.5 * (a + b)
        };
        if m <= a || m >= b {
            break;
        }
        steps += 1;
        let converged = (m - previous).abs() < WIDTH;
        previous = m;
        let g = f(m) - target;
        let below = g < 0.0;
        if below {
            (a, ga) = (m, g);
        } else {
            (b, gb) = (m, g);
        }
        if converged {
            let probe = if below {
                m + 0.5 * WIDTH
            } else {
                m - 0.5 * WIDTH
            };
            if probe > a && probe < b {
                let g = f(probe) - target;
                if g < 0.0 {
                    (a, ga) = (probe, g);
                } else {
                    (b, gb) = (probe, g);
                }
            }
            continue;
        }
        if below {
            if kept == 1 {
                gb *= 0.5;
            }
            kept = 1;
        } else {
            if kept == -1 {
                ga *= 0.5;
            }
            kept = -1;
        }
    }
    (a, b)
}

/// The quantiles' precision, in history spans: a second in three centuries
/// of daily runs.
const WIDTH: f64 = 1e-10;

/// The regula falsi steps before [`solve`] bisects.
const SECANT_STEPS: usize = 100;

fn check(times: &[f64], values: &[f64], index: Index, limit: f64) -> Result<()> {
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
                "runs must be in time order, one time each (run {i} is at {}){}",
                times[i],
                if times[i + 1] == times[i] {
                    "; runs recorded at one time are one point: their median (as History.forecast takes them)"
                } else {
                    ""
                }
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
    Ok(())
}

fn check_confidence(confidence: f64) -> Result<()> {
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
    fn a_growth_as_the_log_of_a_line_is_followed() {
        // S = 2 ln(0.1 t + 1.5): e^(S/2) on a line, β = 0.5 of the grid of
        // e^S's powers; no power of S follows it
        let times: Vec<f64> = (0..9).map(|d| d as f64).collect();
        let health: Vec<f64> = times
            .iter()
            .map(|&t| 1.0 / (1.0 + 2.0 * (0.1 * t + 1.5f64).ln()))
            .collect();
        let f = forecast(&times, &health, Index::Health, 0.35, 0.9).unwrap();
        let truth = ((0.5 * 0.65f64 / 0.35).exp() - 1.5) / 0.1;
        assert!((f.time.unwrap() - truth).abs() < 1e-6, "{f:?}");
        assert!(f.logarithmic > 1.0 - 1e-9, "{f:?}");
    }

    #[test]
    fn a_signal_too_large_for_the_exponentials_is_forecast_by_the_powers() {
        // severity 40 dB to 52 dB: S = 1e4 to 1.6e5, e^(βS) overflows for
        // every β of the grid; 10 log10 of S on a line is ln S on a line
        let times: Vec<f64> = (0..6).map(|d| d as f64).collect();
        let severity: Vec<f64> = times.iter().map(|&t| 40.0 + 2.4 * t).collect();
        let f = forecast(&times, &severity, Index::Severity, 60.0, 0.9).unwrap();
        assert!((f.time.unwrap() - 20.0 / 2.4).abs() < 1e-6, "{f:?}");
        assert_eq!(f.logarithmic, 0.0);
        assert!(f.power < 1e-9, "{f:?}");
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

    /// Health 0.9 falling by `step` in ln S a run, with scatter.
    fn falling(runs: usize, step: f64) -> (Vec<f64>, Vec<f64>) {
        let jitter = [0.0, 0.05, -0.05, 0.03, -0.04, 0.02, -0.01, 0.0];
        let times: Vec<f64> = (0..runs).map(|d| d as f64).collect();
        let health = times
            .iter()
            .zip(jitter.iter().cycle())
            .map(|(&t, e)| 1.0 / (1.0 + (-2.2 + step * t + e).exp()))
            .collect();
        (times, health)
    }

    #[test]
    fn a_calibration_learns_from_the_axes_that_reached_the_limit() {
        // health 0.35 at ln S = 0.62: the first axis reaches it at run 29,
        // the second never does in its 20 runs
        let (t1, h1) = falling(40, 0.1);
        let (t2, h2) = falling(20, 0.05);
        let reached = h1.iter().position(|&h| h <= 0.35).unwrap();
        assert_eq!(reached, 29);
        let axes = [(&t1[..], &h1[..]), (&t2[..], &h2[..])];
        let c = Calibration::fit(&axes, Index::Health, 0.35, 0.8).unwrap();
        // forecasts from runs 0..=14 through 0..=28 of the first axis
        assert_eq!((c.axes, c.forecasts), (1, 15));
        let mut p: Vec<f64> = (14..reached)
            .map(|last| {
                probability(&t1[..=last], &h1[..=last], Index::Health, 0.35, t1[reached]).unwrap()
            })
            .collect();
        p.sort_by(f64::total_cmp);
        // type 7: h = 14 · 0.1 = 1.4 between the second and third, 12.6
        // between the thirteenth and fourteenth
        let low = p[1] + 0.4 * (p[2] - p[1]);
        let high = p[12] + 0.6 * (p[13] - p[12]);
        assert!(
            (c.levels.0 - low).abs() < 1e-15 && (c.levels.1 - high).abs() < 1e-15,
            "{c:?}"
        );
        // fewer forecasts than 2/(1 − c) (10 at 0.8, 20 at 0.9) place no
        // level: the 8 of an axis that reaches the limit at run 15 (one
        // alone gave an interval of no width)
        assert_eq!((min_forecasts(0.8), min_forecasts(0.9)), (10, 20));
        let (t3, h3) = falling(20, 0.2);
        assert!(matches!(
            Calibration::fit(&[(&t3[..], &h3[..])], Index::Health, 0.35, 0.8),
            Err(AssessError::TooShort {
                needed: 10,
                got: 8,
                ..
            })
        ));
        // the calibrated forecast takes its interval at those levels
        let f = calibrated_forecast(&t2, &h2, Index::Health, 0.35, &c).unwrap();
        assert_eq!((f.levels, f.confidence), (c.levels, 0.8));
        for (end, level) in [(f.low, c.levels.0), (f.high, c.levels.1)] {
            let at = probability(&t2, &h2, Index::Health, 0.35, end.unwrap()).unwrap();
            assert!((at - level).abs() < 1e-6, "{f:?}");
        }
        // levels (1 ∓ c)/2 are the plain forecast
        let tail = (1.0 - 0.8) / 2.0;
        let plain = Calibration {
            levels: (tail, 1.0 - tail),
            median: 0.5,
            ..c.clone()
        };
        assert_eq!(
            calibrated_forecast(&t2, &h2, Index::Health, 0.35, &plain).unwrap(),
            forecast(&t2, &h2, Index::Health, 0.35, 0.8).unwrap()
        );
        // no axis that reached the limit; another limit than the forecast's
        assert!(matches!(
            Calibration::fit(&axes[1..], Index::Health, 0.35, 0.8),
            Err(AssessError::TooShort { .. })
        ));
        assert!(calibrated_forecast(&t2, &h2, Index::Health, 0.3, &c).is_err());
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
