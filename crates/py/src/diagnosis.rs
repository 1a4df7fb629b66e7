//! Bindings of fault diagnosis (`hsa_assess::diagnosis`): the fitted
//! diagnoser and its fit; the facade is `hsa.Diagnoser`.

use std::path::PathBuf;

use hsa_assess::diagnosis::{Diagnoser, DiagnoserConfig, Example};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::assess::to_pyarray2;
use crate::convert::{flag, matrix, real_or};
use crate::errors::{DataError, assess_error, guard};

/// Fault signatures learnt from labelled assessments (immutable). Pickles
/// through its file's JSON.
#[pyclass(frozen, module = "hsa._core", name = "Diagnoser")]
pub struct PyDiagnoser(pub Diagnoser);

#[pymethods]
impl PyDiagnoser {
    /// Reads a diagnoser file's JSON text (validated).
    #[new]
    fn new(json: &Bound<'_, PyAny>) -> PyResult<Self> {
        let json = crate::assess::json_text(json, "diagnoser file")?;
        guard(|| Diagnoser::from_json(&json).map(Self).map_err(assess_error))
    }

    /// Reads a diagnoser file (validated).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        guard(|| Diagnoser::load(&path).map(Self).map_err(assess_error))
    }

    /// Writes the diagnoser file atomically.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.0.save(&path).map_err(assess_error)
    }

    /// The versioned diagnoser-file JSON.
    fn to_json(&self) -> PyResult<String> {
        self.0.to_json().map_err(assess_error)
    }

    /// Names the spots of an assessment from its deviations and alarms:
    /// one label per spot (a fault's, "unknown", "normal", or "" for a
    /// spot not assessed), the probabilities (spots x labels) and the run's
    /// fault (the one most named spots are named; None if none is).
    #[pyo3(signature = (deviation, alarm, all_spots = None))]
    #[allow(clippy::type_complexity)]
    fn name<'py>(
        &self,
        py: Python<'py>,
        deviation: &Bound<'py, PyAny>,
        alarm: Vec<bool>,
        all_spots: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Vec<String>, Bound<'py, PyArray2<f64>>, Option<String>)> {
        let deviation = matrix(deviation, "deviation")?;
        let all_spots = flag(all_spots, "all_spots", self.0.config.all_spots)?;
        let (labels, probabilities, verdict) = py.detach(|| {
            guard(|| {
                let (labels, p, verdict) = self
                    .0
                    .name_labels(deviation.view(), &alarm, all_spots)
                    .map_err(assess_error)?;
                let labels: Vec<String> = labels.into_iter().map(str::to_owned).collect();
                Ok((labels, p, verdict.map(str::to_owned)))
            })
        })?;
        Ok((labels, to_pyarray2(py, &probabilities)?, verdict))
    }

    /// Checks that assessments with these health features can be named.
    fn check_features(&self, feature_names: Vec<String>) -> PyResult<()> {
        self.0.check_features(&feature_names).map_err(assess_error)
    }

    /// The fault labels, in the order of the probabilities.
    #[getter]
    fn labels(&self) -> Vec<String> {
        self.0.labels().into_iter().map(str::to_owned).collect()
    }

    /// The health features of the assessments it names, the severity aside.
    #[getter]
    fn feature_names(&self) -> Vec<String> {
        self.0.feature_names.clone()
    }

    /// The settings as JSON.
    fn settings_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.0.config)
            .map_err(|e| DataError::new_err(format!("diagnoser settings: {e}")))
    }

    /// Per component of every signature: its label, spots, shrinkage,
    /// median size and unknown limit.
    #[allow(clippy::type_complexity)]
    fn signature_table<'py>(
        &self,
        py: Python<'py>,
    ) -> (
        Vec<String>,
        Bound<'py, PyArray1<u64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
    ) {
        let rows: Vec<(&str, &hsa_assess::diagnosis::Component)> = self
            .0
            .signatures()
            .iter()
            .flat_map(|s| s.components.iter().map(move |c| (s.label.as_str(), c)))
            .collect();
        let column = |f: &dyn Fn(&hsa_assess::diagnosis::Component) -> f64| {
            rows.iter()
                .map(|(_, c)| f(c))
                .collect::<Vec<f64>>()
                .into_pyarray(py)
        };
        (
            rows.iter().map(|(l, _)| l.to_string()).collect(),
            rows.iter()
                .map(|(_, c)| c.spots as u64)
                .collect::<Vec<_>>()
                .into_pyarray(py),
            column(&|c| c.shrinkage),
            column(&|c| c.median_size),
            column(&|c| c.limit),
        )
    }

    /// The mean direction of each component's spots (components x
    /// deviations, in the order of `signature_table`).
    fn directions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let k = self.0.n_features();
        let data: Vec<f64> = self
            .0
            .signatures()
            .iter()
            .flat_map(|s| s.components.iter().flat_map(|c| c.mean.iter().copied()))
            .collect();
        let m = hsa_assess::Matrix::new(data.len() / k, k, data).map_err(assess_error)?;
        to_pyarray2(py, &m)
    }

    fn __getnewargs__(&self) -> PyResult<(String,)> {
        Ok((self.to_json()?,))
    }

    fn __repr__(&self) -> String {
        format!("Diagnoser(labels={:?})", self.0.labels())
    }
}

/// Learns a diagnoser: `labels[i]` names the fault of the assessment whose
/// deviations are `deviations[i]` and alarms `alarms[i]`; `feature_names`
/// are the assessments' health features (their models'
/// `health_feature_names`). GIL released.
#[pyfunction]
#[pyo3(signature = (feature_names, labels, deviations, alarms, *, unknown_rate = None, confidence = None, all_spots = None))]
#[allow(clippy::too_many_arguments)]
pub fn fit_diagnoser(
    py: Python<'_>,
    feature_names: Vec<String>,
    labels: Vec<String>,
    deviations: Vec<Bound<'_, PyAny>>,
    alarms: Vec<Vec<bool>>,
    unknown_rate: Option<&Bound<'_, PyAny>>,
    confidence: Option<&Bound<'_, PyAny>>,
    all_spots: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyDiagnoser> {
    let defaults = DiagnoserConfig::default();
    let config = DiagnoserConfig {
        unknown_rate: real_or(unknown_rate, "unknown_rate", defaults.unknown_rate)?,
        confidence: real_or(confidence, "confidence", defaults.confidence)?,
        all_spots: flag(all_spots, "all_spots", defaults.all_spots)?,
    };
    if labels.len() != deviations.len() || labels.len() != alarms.len() {
        return Err(DataError::new_err(format!(
            "{} labels for {} assessments: give one label per assessment",
            labels.len(),
            deviations.len()
        )));
    }
    let matrices = deviations
        .iter()
        .enumerate()
        .map(|(i, d)| matrix(d, &format!("assessment {i}: deviation")))
        .collect::<PyResult<Vec<_>>>()?;
    py.detach(|| {
        guard(|| {
            let examples: Vec<Example<'_>> = labels
                .iter()
                .zip(&matrices)
                .zip(&alarms)
                .map(|((label, deviation), alarm)| Example {
                    label,
                    deviation: deviation.view(),
                    alarm,
                })
                .collect();
            config
                .fit(feature_names, &examples)
                .map(PyDiagnoser)
                .map_err(assess_error)
        })
    })
}
