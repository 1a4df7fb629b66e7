//! Bindings of the forecast (`hsa_assess::prognosis`).

use hsa_assess::prognosis::{self, Calibration, Forecast, Index};
use pyo3::prelude::*;

use crate::convert::{real, real_or, signal};
use crate::errors::{ParameterError, assess_error, guard, interruptible};

/// When an axis reaches a limit (docs/prognosis.md): the `time` a run
/// reaches it (the median), the interval `low`..`high` at `confidence`
/// (None: open), `remaining` (time - last run's time), `reached` (the
/// last run is at or past the limit), the exponential
/// model's `rate` and its standard error `rate_se` (per time unit), the
/// posterior mean `power` of S (0 exponential, 1 linear, 2 slowing), the
/// posterior probability `logarithmic` of the powers of e^S, `runs`
/// (those the trend is fitted to: the later half), `last`, `model`.
#[pyclass(frozen, module = "hsa._core", name = "Forecast")]
pub struct PyForecast(pub Forecast);

#[pymethods]
impl PyForecast {
    /// A forecast from its fields as `__reduce__` gives them (what
    /// unpickling calls; `hsa.forecast` is the way to make one):
    /// `(time, low, high, remaining)`, `reached`, `confidence`, `levels`,
    /// `(rate, rate_se)`, `(power, logarithmic)`, `runs`, `last`.
    #[new]
    #[allow(clippy::too_many_arguments)]
    fn new(
        times: (Option<f64>, Option<f64>, Option<f64>, Option<f64>),
        reached: bool,
        confidence: f64,
        levels: (f64, f64),
        rates: (f64, f64),
        shape: (f64, f64),
        runs: i64,
        last: f64,
    ) -> PyResult<Self> {
        let ((time, low, high, remaining), (rate, rate_se), (power, logarithmic)) =
            (times, rates, shape);
        let runs = count("runs", runs)?;
        Ok(PyForecast(Forecast {
            time,
            low,
            high,
            remaining,
            reached,
            confidence,
            levels,
            rate,
            rate_se,
            power,
            logarithmic,
            runs,
            last,
        }))
    }
    /// Pickling: the class and its fields, in the order of `new`.
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> (
        Bound<'py, pyo3::types::PyType>,
        (
            (Option<f64>, Option<f64>, Option<f64>, Option<f64>),
            bool,
            f64,
            (f64, f64),
            (f64, f64),
            (f64, f64),
            usize,
            f64,
        ),
    ) {
        let f = &slf.get().0;
        (
            slf.get_type(),
            (
                (f.time, f.low, f.high, f.remaining),
                f.reached,
                f.confidence,
                f.levels,
                (f.rate, f.rate_se),
                (f.power, f.logarithmic),
                f.runs,
                f.last,
            ),
        )
    }
    #[getter]
    fn time(&self) -> Option<f64> {
        self.0.time
    }
    #[getter]
    fn low(&self) -> Option<f64> {
        self.0.low
    }
    #[getter]
    fn high(&self) -> Option<f64> {
        self.0.high
    }
    #[getter]
    fn remaining(&self) -> Option<f64> {
        self.0.remaining
    }
    #[getter]
    fn reached(&self) -> bool {
        self.0.reached
    }
    #[getter]
    fn confidence(&self) -> f64 {
        self.0.confidence
    }
    #[getter]
    fn levels(&self) -> (f64, f64) {
        self.0.levels
    }
    #[getter]
    fn rate(&self) -> f64 {
        self.0.rate
    }
    #[getter]
    fn rate_se(&self) -> f64 {
        self.0.rate_se
    }
    #[getter]
    fn power(&self) -> f64 {
        self.0.power
    }
    #[getter]
    fn logarithmic(&self) -> f64 {
        self.0.logarithmic
    }
    #[getter]
    fn runs(&self) -> usize {
        self.0.runs
    }
    #[getter]
    fn last(&self) -> f64 {
        self.0.last
    }
    #[getter]
    fn model(&self) -> &'static str {
        prognosis::MODEL
    }
    fn __repr__(&self) -> String {
        let f = &self.0;
        let shown = |v: Option<f64>| v.map_or("None".to_string(), |v| format!("{v}"));
        format!(
            "Forecast(time={}, low={}, high={}, remaining={}, reached={}, confidence={}, runs={})",
            shown(f.time),
            shown(f.low),
            shown(f.high),
            shown(f.remaining),
            if f.reached { "True" } else { "False" },
            f.confidence,
            f.runs
        )
    }
}

/// The interval's levels learned from axes that have reached the limit
/// (`calibrate`; docs/prognosis.md): `levels`, the `median` level the
/// forecast's time is taken at, the `confidence`, the `forecasts` and
/// `axes` they come from, and the `limit` and `on` they were made for.
#[pyclass(frozen, module = "hsa._core", name = "Calibration")]
pub struct PyCalibration(pub Calibration);

#[pymethods]
impl PyCalibration {
    /// A calibration from its parts (as pickling stores it; a `median`
    /// level of 0.5 when not given, as before there was one).
    #[new]
    #[pyo3(signature = (levels, limit, on, confidence, forecasts, axes, median = 0.5))]
    fn new(
        levels: (f64, f64),
        limit: f64,
        on: &str,
        confidence: f64,
        forecasts: i64,
        axes: i64,
        median: f64,
    ) -> PyResult<Self> {
        let (forecasts, axes) = (count("forecasts", forecasts)?, count("axes", axes)?);
        let (low, high) = levels;
        if !(0.0..=1.0).contains(&low) || !(low..=1.0).contains(&high) {
            return Err(ParameterError::new_err(format!(
                "levels are two probabilities, the low one first, not ({low}, {high})"
            )));
        }
        if !(low..=high).contains(&median) {
            return Err(ParameterError::new_err(format!(
                "the median level lies between the levels ({low}, {high}), not at {median}"
            )));
        }
        if !(confidence > 0.0 && confidence < 1.0 && limit.is_finite()) {
            return Err(ParameterError::new_err(format!(
                "a calibration's confidence lies in (0, 1) and its limit is finite, not {confidence} and {limit}"
            )));
        }
        Ok(PyCalibration(Calibration {
            index: index_named(on)?,
            limit,
            confidence,
            levels,
            median,
            forecasts,
            axes,
        }))
    }
    fn __getnewargs__(&self) -> ((f64, f64), f64, &'static str, f64, usize, usize, f64) {
        let c = &self.0;
        (
            c.levels,
            c.limit,
            self.on(),
            c.confidence,
            c.forecasts,
            c.axes,
            c.median,
        )
    }
    #[getter]
    fn levels(&self) -> (f64, f64) {
        self.0.levels
    }
    /// The probability the forecast's time is taken at (the calibration
    /// forecasts' median probability of the truth).
    #[getter]
    fn median(&self) -> f64 {
        self.0.median
    }
    #[getter]
    fn confidence(&self) -> f64 {
        self.0.confidence
    }
    #[getter]
    fn forecasts(&self) -> usize {
        self.0.forecasts
    }
    #[getter]
    fn axes(&self) -> usize {
        self.0.axes
    }
    #[getter]
    fn limit(&self) -> f64 {
        self.0.limit
    }
    #[getter]
    fn on(&self) -> &'static str {
        match self.0.index {
            Index::Health => "health",
            Index::Severity => "severity",
        }
    }
    fn __repr__(&self) -> String {
        let c = &self.0;
        format!(
            "Calibration(levels=({}, {}), median={}, confidence={}, forecasts={}, axes={})",
            c.levels.0, c.levels.1, c.median, c.confidence, c.forecasts, c.axes
        )
    }
}

fn index_named(on: &str) -> PyResult<Index> {
    match on {
        "health" => Ok(Index::Health),
        "severity" => Ok(Index::Severity),
        other => Err(ParameterError::new_err(format!(
            "on must be \"health\" or \"severity\", not {other:?}"
        ))),
    }
}

/// The index `on` names ("health" when not given).
fn index_of(on: Option<&Bound<'_, PyAny>>) -> PyResult<Index> {
    let Some(on) = on else {
        return Ok(Index::Health);
    };
    on.extract::<&str>()
        .map_err(|_| {
            ParameterError::new_err(format!(
                "on must be \"health\" or \"severity\", not {}",
                on.repr().map(|r| r.to_string()).unwrap_or_default()
            ))
        })
        .and_then(index_named)
}

/// `axes` as (times, values) pairs, each pair's kind checked.
fn pairs<'py>(axes: &Bound<'py, PyAny>) -> PyResult<Vec<(Bound<'py, PyAny>, Bound<'py, PyAny>)>> {
    let bad = |what: String| {
        ParameterError::new_err(format!(
            "axes must be a list of (times, values) pairs: {what}"
        ))
    };
    if axes.is_instance_of::<pyo3::types::PyString>() {
        return Err(bad("got a str".into()));
    }
    let items = axes.try_iter().map_err(|_| {
        bad(format!(
            "got {}",
            axes.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    })?;
    items
        .enumerate()
        .map(|(i, item)| {
            let item = item?;
            item.extract::<(Bound<'py, PyAny>, Bound<'py, PyAny>)>()
                .map_err(|_| {
                    bad(format!(
                        "axes[{i}] is {}",
                        item.repr().map(|r| r.to_string()).unwrap_or_default()
                    ))
                })
        })
        .collect()
}

/// The interval's levels from `axes` (a list of (times, values) pairs, one
/// per axis): the forecasts each made before it reached `limit`, at least
/// 2/(1 − confidence) of them.
#[pyfunction]
#[pyo3(signature = (axes, *, limit, on = None, confidence = None))]
pub fn calibrate(
    py: Python<'_>,
    axes: &Bound<'_, PyAny>,
    limit: &Bound<'_, PyAny>,
    on: Option<&Bound<'_, PyAny>>,
    confidence: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyCalibration> {
    let index = index_of(on)?;
    let series = pairs(axes)?
        .iter()
        .enumerate()
        .map(|(i, (times, values))| {
            Ok((
                signal(times, &format!("axes[{i}] times"))?,
                signal(values, &format!("axes[{i}] values"))?,
            ))
        })
        .collect::<PyResult<Vec<_>>>()?;
    let limit = real(limit, "limit")?;
    let confidence = real_or(confidence, "confidence", 0.9)?;
    let borrowed: Vec<(&[f64], &[f64])> = series.iter().map(|(t, v)| (&t[..], &v[..])).collect();
    interruptible(py, |monitor| {
        Calibration::fit_with(&borrowed, index, limit, confidence, monitor)
    })?
    .map(PyCalibration)
    .map_err(assess_error)
}

/// A forecast of when `values` (one per run at `times`, increasing) reach
/// `limit`; `on` is "health" or "severity"; with a `calibration`, its
/// interval at the calibration's levels.
#[pyfunction]
#[pyo3(signature = (times, values, *, limit, on = None, confidence = None, calibration = None))]
pub fn forecast(
    times: &Bound<'_, PyAny>,
    values: &Bound<'_, PyAny>,
    limit: &Bound<'_, PyAny>,
    on: Option<&Bound<'_, PyAny>>,
    confidence: Option<&Bound<'_, PyAny>>,
    calibration: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyForecast> {
    let index = index_of(on)?;
    let calibration = calibration
        .map(|c| {
            c.extract::<PyRef<'_, PyCalibration>>().map_err(|_| {
                ParameterError::new_err(format!(
                    "calibration must be an hsa.Calibration (hsa.calibrate), got {}",
                    c.get_type()
                        .name()
                        .map(|n| n.to_string())
                        .unwrap_or_default()
                ))
            })
        })
        .transpose()?;
    let (times, values) = (signal(times, "times")?, signal(values, "values")?);
    let limit = real(limit, "limit")?;
    if calibration.is_some() && confidence.is_some() {
        return Err(ParameterError::new_err(
            "a calibrated forecast's confidence is its calibration's: give one or the other",
        ));
    }
    let confidence = real_or(confidence, "confidence", 0.9)?;
    guard(|| {
        match &calibration {
            Some(c) => prognosis::calibrated_forecast(&times, &values, index, limit, &c.0),
            None => prognosis::forecast(&times, &values, index, limit, confidence),
        }
        .map(PyForecast)
        .map_err(assess_error)
    })
}

/// A count given from Python (a pickle's field): not negative.
fn count(name: &str, value: i64) -> PyResult<usize> {
    usize::try_from(value)
        .map_err(|_| ParameterError::new_err(format!("{name} is a count, not {value}")))
}
