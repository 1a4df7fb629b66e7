//! Bindings of the time base of logged runs (`hsa_assess::sampling`).

use hsa_assess::sampling::{self, Sampling};
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{count, real, signal};
use crate::errors::{assess_error, guard};

/// The sample time (s) and gaps of time stamps `t`, and `t` and each of
/// `signals` with the gaps filled (regular stamps; NaN samples). Returns a
/// dict: sample_time, jitter (the largest deviation of a step from the
/// grid, in sample times), gaps (a list of (index, after_s, missing)), t,
/// signals.
#[pyfunction]
#[pyo3(signature = (t, signals, jitter))]
pub fn fill_gaps<'py>(
    py: Python<'py>,
    t: &Bound<'py, PyAny>,
    signals: Vec<Bound<'py, PyAny>>,
    jitter: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let t = signal(t, "t")?;
    let jitter = real(jitter, "jitter")?;
    let signals = signals
        .iter()
        .enumerate()
        .map(|(i, s)| signal(s, &format!("signal {i}")))
        .collect::<PyResult<Vec<_>>>()?;
    let (found, times, filled) = guard(|| {
        let found = Sampling::of(&t, jitter).map_err(assess_error)?;
        let times = found.fill_times(&t).map_err(assess_error)?;
        let filled = signals
            .iter()
            .map(|s| found.fill(s).map_err(assess_error))
            .collect::<PyResult<Vec<_>>>()?;
        Ok((found, times, filled))
    })?;
    let out = PyDict::new(py);
    out.set_item("sample_time", found.sample_time)?;
    out.set_item("jitter", found.jitter)?;
    let gaps: Vec<(usize, f64, usize)> = found
        .gaps
        .iter()
        .map(|g| (g.index, g.after, g.missing))
        .collect();
    out.set_item("gaps", gaps)?;
    out.set_item("t", times.into_pyarray(py))?;
    let filled: Vec<_> = filled.into_iter().map(|s| s.into_pyarray(py)).collect();
    out.set_item("signals", filled)?;
    Ok(out)
}

/// `x` low-pass filtered and every `factor`-th sample kept (anti-aliased
/// decimation, `hsa_assess::sampling::decimate`).
#[pyfunction]
pub fn decimate<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    factor: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (x, factor) = (signal(x, "x")?, count(factor, "factor")?);
    let out = py.detach(|| guard(|| sampling::decimate(&x, factor).map_err(assess_error)))?;
    Ok(out.into_pyarray(py))
}
