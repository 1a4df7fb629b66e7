//! Bindings of the whole method: `fit_assessor`, the fitted `Assessor` and
//! its assessments.

use std::path::PathBuf;

use hsa_assess::{Assessment, Assessor, AssessorConfig, Recording};
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::assess::{PyMahalanobisSpace, PyRbfNetwork, to_pyarray2};
use crate::convert::signal;
use crate::errors::{DataError, assess_error, guard, interruptible_reporting};
use crate::settings::with_overrides;

/// A spot status as numpy's `U10` (the longest name has 10 letters).
type Status = numpy::PyFixedUnicode<10>;

/// `name` as a [`Status`].
fn fixed_unicode(name: &str) -> Status {
    let mut code_points = [0; 10];
    for (c, ch) in code_points.iter_mut().zip(name.chars()) {
        *c = ch as u32;
    }
    Status::from(code_points)
}

/// The one place that lists an assessment's fields for Python: a dict of
/// float64 arrays (status: an array of str), which the facade turns into
/// its frozen `hsa.Assessment` dataclass.
fn assessment_dict<'py>(py: Python<'py>, a: Assessment) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    dict.set_item("residual", a.residual.into_pyarray(py))?;
    dict.set_item("threshold", a.threshold.into_pyarray(py))?;
    dict.set_item("features", to_pyarray2(py, &a.features)?)?;
    dict.set_item("md", a.md.into_pyarray(py))?;
    dict.set_item("cv", a.cv.into_pyarray(py))?;
    dict.set_item("spot_time", a.spot_time.into_pyarray(py))?;
    dict.set_item("contributions", to_pyarray2(py, &a.contributions)?)?;
    let status: Vec<Status> = a.status.iter().map(|s| fixed_unicode(s.name())).collect();
    dict.set_item("status", status.into_pyarray(py))?;
    // int64, as the spots' other counts and a fleet's table (a spot has
    // at most MAX_WINDOW samples)
    let bad: Vec<i64> = a.bad_samples.iter().map(|&n| n as i64).collect();
    dict.set_item("bad_samples", bad.into_pyarray(py))?;
    dict.set_item("severity", a.severity.into_pyarray(py))?;
    dict.set_item("tail_samples", a.tail_samples)?;
    let cycle: Vec<u64> = a.cycle.iter().map(|&c| c as u64).collect();
    dict.set_item("cycle", cycle.into_pyarray(py))?;
    let channels: Vec<_> = a
        .channel_residuals
        .into_iter()
        .map(|c| c.into_pyarray(py))
        .collect();
    dict.set_item("channel_residuals", channels)?;
    match a.deviation {
        Some(deviation) => dict.set_item("deviation", to_pyarray2(py, &deviation)?)?,
        None => dict.set_item("deviation", py.None())?,
    }
    match (a.health, a.alarm) {
        (Some(health), Some(alarm)) => {
            dict.set_item("health", health.into_pyarray(py))?;
            dict.set_item("alarm", alarm.into_pyarray(py))?;
        }
        _ => {
            dict.set_item("health", py.None())?;
            dict.set_item("alarm", py.None())?;
        }
    }
    Ok(dict)
}

/// The extra channels (a list of 1-D arrays, the model's order) and the
/// cycles' lengths (a list of ints) of a call, checked and converted.
fn channels_and_cycles(
    channels: Option<&Bound<'_, PyAny>>,
    cycles: Option<&Bound<'_, PyAny>>,
) -> PyResult<(Vec<Vec<f64>>, Vec<usize>)> {
    let channels = match channels {
        None => Vec::new(),
        Some(list) => list
            .try_iter()
            .map_err(|_| {
                crate::errors::ParameterError::new_err("channels must be a list of 1-D arrays")
            })?
            .enumerate()
            .map(|(i, c)| signal(&c?, &format!("channel {i}")))
            .collect::<PyResult<_>>()?,
    };
    let cycles = match cycles {
        None => Vec::new(),
        Some(c) => c.extract::<Vec<usize>>().map_err(|_| {
            crate::errors::ParameterError::new_err(
                "cycles must be a list of the cycles' lengths (ints >= 1)",
            )
        })?,
    };
    Ok((channels, cycles))
}

/// A fitted assessor (immutable): observer, threshold network, Mahalanobis
/// space, shape and settings. Pickles through its model-file JSON.
#[pyclass(frozen, module = "hsa._core", name = "Assessor")]
pub struct PyAssessor(pub Assessor);

#[pymethods]
impl PyAssessor {
    /// Reads a model file's JSON text (validated).
    #[new]
    fn new(json: &Bound<'_, PyAny>) -> PyResult<Self> {
        let json = crate::assess::json_text(json, "model file")?;
        guard(|| Assessor::from_json(&json).map(Self).map_err(assess_error))
    }

    /// Reads a model file (validated).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        guard(|| Assessor::load(&path).map(Self).map_err(assess_error))
    }

    /// Assesses a run (r, y in SI); GIL released. Spots with non-finite
    /// samples are reported invalid unless `strict`, which raises.
    /// `channels`: the model's extra channels, in its order; `cycles`: the
    /// cycles' lengths (a plain run is one cycle), `cycle_names` what an
    /// error calls them.
    #[pyo3(signature = (r, y, strict = None, channels = None, cycles = None, cycle_names = None))]
    #[allow(clippy::too_many_arguments)]
    fn assess<'py>(
        &self,
        py: Python<'py>,
        r: &Bound<'py, PyAny>,
        y: &Bound<'py, PyAny>,
        strict: Option<&Bound<'py, PyAny>>,
        channels: Option<&Bound<'py, PyAny>>,
        cycles: Option<&Bound<'py, PyAny>>,
        cycle_names: Option<Vec<String>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (r, y) = (signal(r, "r")?, signal(y, "y")?);
        let strict = crate::convert::flag(strict, "strict", false)?;
        let (aux, cycles) = channels_and_cycles(channels, cycles)?;
        let aux: Vec<&[f64]> = aux.iter().map(Vec::as_slice).collect();
        let recording = Recording {
            r: &r,
            y: &y,
            aux: &aux,
            cycles: &cycles,
            cycle_names: cycle_names.as_deref().unwrap_or_default(),
        };
        let result = py.detach(|| {
            guard(|| {
                self.0
                    .assess_recording(&recording, strict)
                    .map_err(assess_error)
            })
        })?;
        assessment_dict(py, result)
    }

    /// Assesses many runs in parallel, the GIL released once: `runs` is a
    /// list of (r, y) pairs or of objects with `r` and `y` (an hsa.Run).
    /// One result dict per run, in order.
    #[pyo3(signature = (runs, strict = None))]
    fn assess_many<'py>(
        &self,
        py: Python<'py>,
        runs: &Bound<'py, PyAny>,
        strict: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let strict = crate::convert::flag(strict, "strict", false)?;
        let bad = || {
            crate::errors::ParameterError::new_err(
                "runs must be a list of (r, y) pairs or of objects with r and y",
            )
        };
        let mut signals = Vec::new();
        for (i, run) in runs.try_iter().map_err(|_| bad())?.enumerate() {
            let run = run?;
            let (r, y) = match (run.getattr("r"), run.getattr("y")) {
                (Ok(r), Ok(y)) => (r, y),
                _ => {
                    let pair: (Bound<'py, PyAny>, Bound<'py, PyAny>) =
                        run.extract().map_err(|_| bad())?;
                    pair
                }
            };
            let name = |s: &str| format!("run {i}: {s}");
            signals.push((signal(&r, &name("r"))?, signal(&y, &name("y"))?));
        }
        let pairs: Vec<(&[f64], &[f64])> = signals
            .iter()
            .map(|(r, y)| (r.as_slice(), y.as_slice()))
            .collect();
        let results = py.detach(|| guard(|| Ok(self.0.assess_many(&pairs, strict))))?;
        results
            .into_iter()
            .enumerate()
            .map(|(i, result)| {
                let result = result.map_err(|err| {
                    let err = assess_error(err);
                    let message = format!("run {i}: {}", err.value(py));
                    PyErr::from_type(err.get_type(py), message)
                })?;
                assessment_dict(py, result)
            })
            .collect()
    }

    /// The versioned model-file JSON.
    fn to_json(&self) -> PyResult<String> {
        self.0.to_json().map_err(assess_error)
    }

    /// Writes the model file atomically (the old file or the whole new one).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        guard(|| self.0.save(&path).map_err(assess_error))
    }

    /// The settings as a JSON object text.
    fn settings_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.0.config).map_err(|e| DataError::new_err(e.to_string()))
    }

    #[getter]
    fn observer(&self) -> PyRbfNetwork {
        PyRbfNetwork(self.0.observer.clone())
    }

    #[getter]
    fn threshold(&self) -> PyRbfNetwork {
        PyRbfNetwork(self.0.threshold.clone())
    }

    #[getter]
    fn space(&self) -> PyMahalanobisSpace {
        PyMahalanobisSpace(self.0.space.clone())
    }

    #[getter]
    fn shape(&self) -> f64 {
        self.0.shape
    }

    /// The alarm limit on severity, dB (None for a version-1 model).
    #[getter]
    fn alarm_limit(&self) -> Option<f64> {
        self.0.health.as_ref().map(|h| h.alarm_limit)
    }

    /// The lower alarm limit on severity, dB (None before version 3).
    #[getter]
    fn severity_low_limit(&self) -> Option<f64> {
        self.0.health.as_ref().and_then(|h| h.severity_low_limit)
    }

    /// The health below which a spot is in alarm (None before version 3).
    #[getter]
    fn health_limit(&self) -> Option<f64> {
        self.0.health.as_ref().and_then(|h| h.health_limit())
    }

    /// The training cycles averaged into the synchronous average, None
    /// for a model without one (hsa_assess::synchronous).
    #[getter]
    fn synchronous_cycles(&self) -> Option<usize> {
        self.0.synchronous.as_ref().map(|s| s.cycles)
    }

    /// The model file's version this model is written as.
    #[getter]
    fn file_version(&self) -> u32 {
        self.0.file_version()
    }

    /// The names of the features (and contributions): phi1..phip, then the
    /// extra channels'.
    #[getter]
    fn feature_names(&self) -> Vec<String> {
        self.0.feature_names()
    }

    /// The extra channels' names, in order.
    #[getter]
    fn channel_names(&self) -> Vec<String> {
        self.0
            .channel_names()
            .into_iter()
            .map(str::to_owned)
            .collect()
    }

    fn __getnewargs__(&self) -> PyResult<(String,)> {
        Ok((self.to_json()?,))
    }

    /// A streaming assessor over this model; with a diagnoser it names the
    /// fault of each spot in alarm.
    #[pyo3(signature = (diagnoser = None))]
    fn stream(
        &self,
        diagnoser: Option<&crate::diagnosis::PyDiagnoser>,
    ) -> PyResult<crate::stream::PyStream> {
        match diagnoser {
            Some(d) => hsa_assess::Stream::with_diagnoser(&self.0, &d.0),
            None => self.0.stream(),
        }
        .map(crate::stream::PyStream::new)
        .map_err(assess_error)
    }

    /// The names of the health features (the deviation's columns).
    #[getter]
    fn health_feature_names(&self) -> Vec<String> {
        self.0.health_feature_names()
    }
}

/// Fits the method on a normal run; returns the fitted assessor, the
/// assessment of the training run (a dict, see `assess`) and why the model
/// has no synchronous average though its settings ask for one (or None).
/// GIL released;
/// `progress(neurons)` is called after every neuron of any network.
/// `channel_names` and `channels`: the extra channels' names and samples;
/// `cycles`: the cycles' lengths, `cycle_names` what an error calls them.
#[pyfunction]
#[pyo3(signature = (r, y, progress=None, channel_names=None, channels=None, cycles=None, cycle_names=None, **settings))]
#[allow(clippy::too_many_arguments)]
pub fn fit_assessor<'py>(
    py: Python<'py>,
    r: &Bound<'py, PyAny>,
    y: &Bound<'py, PyAny>,
    progress: Option<Py<PyAny>>,
    channel_names: Option<Vec<String>>,
    channels: Option<&Bound<'py, PyAny>>,
    cycles: Option<&Bound<'py, PyAny>>,
    cycle_names: Option<Vec<String>>,
    settings: Option<&Bound<'py, PyDict>>,
) -> PyResult<(PyAssessor, Bound<'py, PyDict>, Option<String>)> {
    let config: AssessorConfig = with_overrides("Assessor", &AssessorConfig::default(), settings)?;
    let (r, y) = (signal(r, "r")?, signal(y, "y")?);
    let (aux, cycles) = channels_and_cycles(channels, cycles)?;
    let aux: Vec<&[f64]> = aux.iter().map(Vec::as_slice).collect();
    let names = channel_names.unwrap_or_default();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let recording = Recording {
        r: &r,
        y: &y,
        aux: &aux,
        cycles: &cycles,
        cycle_names: cycle_names.as_deref().unwrap_or_default(),
    };
    let fitted = interruptible_reporting(py, progress, |monitor| {
        config.fit_recording(&recording, &names, monitor)
    })?
    .map_err(assess_error)?;
    Ok((
        PyAssessor(fitted.assessor),
        assessment_dict(py, fitted.training)?,
        fitted.not_synchronous,
    ))
}

/// Writes `data` (str, as UTF-8, or bytes) to `path` atomically, as
/// `Assessor.save` does: a temporary file in the same folder, synced, then
/// renamed over `path` (which holds the old file or the whole new one,
/// never a part; a failed write leaves no temporary file).
#[pyfunction]
pub fn write_atomically(path: PathBuf, data: &Bound<'_, PyAny>) -> PyResult<()> {
    let bytes: Vec<u8> = match data.extract::<String>() {
        Ok(text) => text.into_bytes(),
        Err(_) => data.extract::<Vec<u8>>().map_err(|_| {
            crate::errors::ParameterError::new_err("write_atomically takes a str or bytes")
        })?,
    };
    guard(|| hsa_assess::model_file::write_atomically(&path, &bytes).map_err(assess_error))
}
