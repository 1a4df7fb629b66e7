//! Bindings of the whole method: `fit_assessor`, the fitted `Assessor` and
//! its `Assessment`.

use hsa_assess::{Assessment, Assessor, AssessorConfig};
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLike1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::assess::{PyMahalanobisSpace, PyRbfNetwork, to_pyarray2};
use crate::errors::{assess_error, interruptible};
use crate::settings::with_overrides;

/// The result of assessing one run: float64 arrays (output units, i.e. mm
/// by default, for residual and threshold; one entry per spot for the rest).
#[pyclass(frozen, get_all, module = "hsa._core", name = "Assessment")]
pub struct PyAssessment {
    residual: Py<PyArray1<f64>>,
    threshold: Py<PyArray1<f64>>,
    features: Py<PyArray2<f64>>,
    md: Py<PyArray1<f64>>,
    cv: Py<PyArray1<f64>>,
    spot_time: Py<PyArray1<f64>>,
    contributions: Py<PyArray2<f64>>,
}

impl PyAssessment {
    fn from_core(py: Python<'_>, a: Assessment) -> PyResult<Self> {
        Ok(Self {
            residual: a.residual.into_pyarray(py).unbind(),
            threshold: a.threshold.into_pyarray(py).unbind(),
            features: to_pyarray2(py, &a.features)?.unbind(),
            md: a.md.into_pyarray(py).unbind(),
            cv: a.cv.into_pyarray(py).unbind(),
            spot_time: a.spot_time.into_pyarray(py).unbind(),
            contributions: to_pyarray2(py, &a.contributions)?.unbind(),
        })
    }
}

#[pymethods]
impl PyAssessment {
    /// Rebuilds a result from its arrays (used by pickle).
    #[new]
    #[allow(clippy::too_many_arguments)]
    fn new(
        residual: Py<PyArray1<f64>>,
        threshold: Py<PyArray1<f64>>,
        features: Py<PyArray2<f64>>,
        md: Py<PyArray1<f64>>,
        cv: Py<PyArray1<f64>>,
        spot_time: Py<PyArray1<f64>>,
        contributions: Py<PyArray2<f64>>,
    ) -> Self {
        Self {
            residual,
            threshold,
            features,
            md,
            cv,
            spot_time,
            contributions,
        }
    }

    #[allow(clippy::type_complexity)]
    fn __getnewargs__(
        &self,
        py: Python<'_>,
    ) -> (
        Py<PyArray1<f64>>,
        Py<PyArray1<f64>>,
        Py<PyArray2<f64>>,
        Py<PyArray1<f64>>,
        Py<PyArray1<f64>>,
        Py<PyArray1<f64>>,
        Py<PyArray2<f64>>,
    ) {
        (
            self.residual.clone_ref(py),
            self.threshold.clone_ref(py),
            self.features.clone_ref(py),
            self.md.clone_ref(py),
            self.cv.clone_ref(py),
            self.spot_time.clone_ref(py),
            self.contributions.clone_ref(py),
        )
    }

    fn __len__(&self, py: Python<'_>) -> usize {
        self.cv.bind(py).len().unwrap_or(0)
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!("Assessment(<{} spots>)", self.__len__(py))
    }
}

/// A fitted assessor (immutable): observer, threshold network, Mahalanobis
/// space, shape and settings. Pickles through its model-file JSON.
#[pyclass(frozen, module = "hsa._core", name = "Assessor")]
pub struct PyAssessor(pub Assessor);

fn signal(a: PyArrayLike1<'_, f64, AllowTypeChange>) -> Vec<f64> {
    a.as_array().iter().copied().collect()
}

#[pymethods]
impl PyAssessor {
    /// Reads a model file's JSON text (validated).
    #[new]
    fn new(json: &str) -> PyResult<Self> {
        Assessor::from_json(json).map(Self).map_err(assess_error)
    }

    /// Assesses a run (r, y in SI); GIL released.
    fn assess(
        &self,
        py: Python<'_>,
        r: PyArrayLike1<'_, f64, AllowTypeChange>,
        y: PyArrayLike1<'_, f64, AllowTypeChange>,
    ) -> PyResult<PyAssessment> {
        let (r, y) = (signal(r), signal(y));
        let result = py.detach(|| self.0.assess(&r, &y)).map_err(assess_error)?;
        PyAssessment::from_core(py, result)
    }

    /// The versioned model-file JSON.
    fn to_json(&self) -> PyResult<String> {
        self.0.to_json().map_err(assess_error)
    }

    /// The settings as a JSON object text.
    fn settings_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.0.config)
            .map_err(|e| crate::errors::DataError::new_err(e.to_string()))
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

    fn __getnewargs__(&self) -> PyResult<(String,)> {
        Ok((self.to_json()?,))
    }

    /// A streaming assessor over this model.
    fn stream(&self) -> crate::stream::PyStream {
        crate::stream::PyStream(self.0.stream())
    }
}

/// Fits the method on a normal run; returns the fitted assessor and the
/// assessment of the training run. GIL released.
#[pyfunction]
#[pyo3(signature = (r, y, **settings))]
pub fn fit_assessor(
    py: Python<'_>,
    r: PyArrayLike1<'_, f64, AllowTypeChange>,
    y: PyArrayLike1<'_, f64, AllowTypeChange>,
    settings: Option<&Bound<'_, PyDict>>,
) -> PyResult<(PyAssessor, PyAssessment)> {
    let config: AssessorConfig = with_overrides("Assessor", &AssessorConfig::default(), settings)?;
    let (r, y) = (signal(r), signal(y));
    let fitted =
        interruptible(py, |monitor| config.fit_with(&r, &y, monitor))?.map_err(assess_error)?;
    Ok((
        PyAssessor(fitted.assessor),
        PyAssessment::from_core(py, fitted.training)?,
    ))
}
