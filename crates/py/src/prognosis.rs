//! Bindings of the forecast (`hsa_assess::prognosis`).

use hsa_assess::prognosis::{self, Forecast, Index};
use pyo3::prelude::*;

use crate::convert::{real, signal};
use crate::errors::{ParameterError, assess_error, guard};

/// When an axis reaches a limit (docs/prognosis.md): the `time` a run
/// reaches it (the median), the interval `low`..`high` at `confidence`
/// (None: open), `remaining` (time - last run's time), the exponential
/// model's `rate` and its standard error `rate_se` (per time unit), the
/// posterior mean `power` of S (0 exponential, 1 linear, 2 slowing), the
/// posterior probability `logarithmic` of the powers of e^S, `runs`
/// (those the trend is fitted to: the later half), `last`, `model`.
#[pyclass(frozen, module = "hsa._core", name = "Forecast")]
pub struct PyForecast(pub Forecast);

#[pymethods]
impl PyForecast {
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
    fn confidence(&self) -> f64 {
        self.0.confidence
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
            "Forecast(time={}, low={}, high={}, remaining={}, confidence={}, runs={})",
            shown(f.time),
            shown(f.low),
            shown(f.high),
            shown(f.remaining),
            f.confidence,
            f.runs
        )
    }
}

/// A forecast of when `values` (one per run at `times`, increasing) reach
/// `limit`; `on` is "health" or "severity".
#[pyfunction]
#[pyo3(signature = (times, values, *, limit, on = "health", confidence = None))]
pub fn forecast(
    times: &Bound<'_, PyAny>,
    values: &Bound<'_, PyAny>,
    limit: &Bound<'_, PyAny>,
    on: &str,
    confidence: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyForecast> {
    let index = match on {
        "health" => Index::Health,
        "severity" => Index::Severity,
        other => {
            return Err(ParameterError::new_err(format!(
                "on must be \"health\" or \"severity\", not {other:?}"
            )));
        }
    };
    let (times, values) = (signal(times, "times")?, signal(values, "values")?);
    let limit = real(limit, "limit")?;
    let confidence = match confidence {
        Some(c) => real(c, "confidence")?,
        None => 0.9,
    };
    guard(|| {
        prognosis::forecast(&times, &values, index, limit, confidence)
            .map(PyForecast)
            .map_err(assess_error)
    })
}
