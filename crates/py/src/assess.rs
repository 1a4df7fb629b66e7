//! Bindings of `hsa-assess` sections 1, 4, 5, 6: RBF training, Burg AR,
//! AIC, the Mahalanobis space, the confidence value and the monotonicity of
//! a health sweep.

use hsa_assess::mts::MahalanobisSpace;
use hsa_assess::{GoalMetric, Matrix, RbfConfig, RbfNetwork, ar, cv};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::convert::{count, matrix, real, signal};
use crate::errors::{DataError, ParameterError, assess_error, guard, interruptible};

pub fn to_pyarray2<'py>(py: Python<'py>, m: &Matrix) -> PyResult<Bound<'py, PyArray2<f64>>> {
    PyArray1::from_slice(py, m.as_slice()).reshape([m.rows(), m.cols()])
}

fn to_json<T: Serialize>(value: &T) -> PyResult<String> {
    serde_json::to_string(value).map_err(|e| DataError::new_err(e.to_string()))
}

/// The JSON text argument of a constructor.
pub fn json_text(json: &Bound<'_, PyAny>, what: &str) -> PyResult<String> {
    json.extract::<String>()
        .map_err(|_| DataError::new_err(format!("{what}: the JSON form must be a str")))
}

fn from_json<T: DeserializeOwned>(what: &str, json: &str) -> PyResult<T> {
    serde_json::from_str(json).map_err(|e| DataError::new_err(format!("invalid {what} JSON: {e}")))
}

/// A trained RBF network (immutable). Built by `train_rbf`; pickles through
/// its JSON form, `RbfNetwork(json)`.
#[pyclass(frozen, module = "hsa._core", name = "RbfNetwork")]
pub struct PyRbfNetwork(pub RbfNetwork);

#[pymethods]
impl PyRbfNetwork {
    /// A network from its JSON form, checked (shapes, finite numbers).
    #[new]
    fn new(json: &Bound<'_, PyAny>) -> PyResult<Self> {
        let network: RbfNetwork = from_json("RBF network", &json_text(json, "RBF network")?)?;
        network.check("RBF network").map_err(assess_error)?;
        Ok(Self(network))
    }

    /// The network on every row of X (Q x R), giving Q x S.
    fn predict<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let x = matrix(x, "X")?;
        let y = py.detach(|| guard(|| self.0.predict(&x).map_err(assess_error)))?;
        to_pyarray2(py, &y)
    }

    #[getter]
    fn centers<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_pyarray2(py, &self.0.centers)
    }
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_pyarray2(py, &self.0.weights)
    }
    #[getter]
    fn bias<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.0.bias.clone().into_pyarray(py)
    }
    #[getter]
    fn width(&self) -> f64 {
        self.0.width
    }
    #[getter]
    fn selected(&self) -> Vec<usize> {
        self.0.selected.clone()
    }
    #[getter]
    fn mse_history<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.0.mse_history.clone().into_pyarray(py)
    }
    /// The error-reduction score of each pick.
    #[getter]
    fn pick_scores<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.0.pick_scores.clone().into_pyarray(py)
    }
    /// Bound on the error of each pick's score.
    #[getter]
    fn pick_tolerances<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.0.pick_tolerances.clone().into_pyarray(py)
    }
    /// Per pick, the candidates tied with it within the bounds.
    #[getter]
    fn pick_ties(&self) -> Vec<Vec<usize>> {
        self.0.pick_ties.clone()
    }
    #[getter]
    fn stop_reason(&self) -> PyResult<String> {
        Ok(to_json(&self.0.stop_reason)?.trim_matches('"').to_owned())
    }
    #[getter]
    fn n_inputs(&self) -> usize {
        self.0.n_inputs()
    }

    fn to_json(&self) -> PyResult<String> {
        to_json(&self.0)
    }

    fn __getnewargs__(&self) -> PyResult<(String,)> {
        Ok((to_json(&self.0)?,))
    }

    fn __repr__(&self) -> String {
        format!(
            "RbfNetwork(<{} neurons, {} inputs, {} outputs>)",
            self.0.n_neurons(),
            self.0.n_inputs(),
            self.0.n_outputs()
        )
    }
}

/// Trains an RBF network by OLS with newrb semantics (GIL released).
#[pyfunction]
#[pyo3(signature = (x, t, *, goal, spread, max_neurons, goal_metric, rank_tol, kernel_cache_mb))]
#[allow(clippy::too_many_arguments)]
pub fn train_rbf(
    py: Python<'_>,
    x: &Bound<'_, PyAny>,
    t: &Bound<'_, PyAny>,
    goal: &Bound<'_, PyAny>,
    spread: &Bound<'_, PyAny>,
    max_neurons: Option<&Bound<'_, PyAny>>,
    goal_metric: &Bound<'_, PyAny>,
    rank_tol: &Bound<'_, PyAny>,
    kernel_cache_mb: &Bound<'_, PyAny>,
) -> PyResult<PyRbfNetwork> {
    let goal_metric = match goal_metric.extract::<String>().as_deref() {
        Ok("mse") => GoalMetric::Mse,
        Ok("sse") => GoalMetric::Sse,
        _ => {
            return Err(ParameterError::new_err(format!(
                "goal_metric must be \"mse\" or \"sse\", got {goal_metric}"
            )));
        }
    };
    let config = RbfConfig {
        goal: real(goal, "goal")?,
        spread: real(spread, "spread")?,
        max_neurons: match max_neurons.filter(|v| !v.is_none()) {
            None => None,
            Some(v) => Some(count(v, "max_neurons")?),
        },
        goal_metric,
        rank_tol: real(rank_tol, "rank_tol")?,
        kernel_cache_mb: count(kernel_cache_mb, "kernel_cache_mb")?,
    };
    let (x, t) = (matrix(x, "X")?, matrix(t, "t")?);
    interruptible(py, |monitor| config.fit_with(&x, &t, monitor))?
        .map(PyRbfNetwork)
        .map_err(assess_error)
}

/// Burg's AR model of a series, with MATLAB `arburg` semantics (no mean
/// removal unless `demean`).
///
/// Parameters
/// ----------
/// x : 1-D array
///     The series (any unit; the coefficients do not depend on its scale).
/// order : int
///     The AR order p, 1 <= p < len(x).
/// demean : bool
///     Subtract the mean first (default False, as arburg).
///
/// Returns
/// -------
/// (phi, noise_variance)
///     phi = [phi_1 .. phi_p] with x(k) = sum phi_i x(k - i) + e(k) (the
///     paper's sign convention), and the variance of e in x's unit squared.
///
/// Raises
/// ------
/// DataError
///     Non-finite samples, too short a series, zero energy, or a series
///     that is exactly predictable (Burg's recursion breaks down).
///
/// Example
/// -------
/// >>> phi, var = hsa.burg(np.sin(0.3 * np.arange(200)) + 0.01 * noise, 3)
#[pyfunction]
#[pyo3(signature = (x, order, demean = None))]
pub fn burg<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    order: &Bound<'py, PyAny>,
    demean: Option<&Bound<'py, PyAny>>,
) -> PyResult<(Bound<'py, PyArray1<f64>>, f64)> {
    let (x, order) = (signal(x, "x")?, count(order, "order")?);
    let demean = crate::convert::flag(demean, "demean", false)?;
    let model = guard(|| {
        if demean {
            ar::burg_demeaned(&x, order)
        } else {
            ar::burg(&x, order)
        }
        .map_err(assess_error)
    })?;
    Ok((model.coefficients.into_pyarray(py), model.noise_variance))
}

/// Reflection coefficients of Burg's recursion (arburg's third output).
#[pyfunction]
pub fn reflection_coefficients<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    order: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (x, order) = (signal(x, "x")?, count(order, "order")?);
    let reflection = guard(|| ar::reflection(&x, order).map_err(assess_error))?;
    Ok(reflection.into_pyarray(py))
}

/// Akaike's information criterion of Burg AR models of x (the paper's
/// Eq. 15): AIC(n) = N ln sigma^2(n) + 2n for n = 1..max_order, sigma^2(n)
/// the noise variance of the order-n model, N = len(x).
///
/// Returns an array of max_order values (index 0 is order 1). Raises
/// DataError as `burg` does and for max_order >= N (too short a series),
/// ParameterError for max_order < 1.
///
/// Example: `hsa.aic(residual, 10).argmin() + 1` is `hsa.aic_order(residual, 10)`.
#[pyfunction]
pub fn aic<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    max_order: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (x, order) = (signal(x, "x")?, count(max_order, "max_order")?);
    let values = guard(|| ar::aic(&x, order).map_err(assess_error))?;
    Ok(values.into_pyarray(py))
}

/// The AR order at the global minimum of `aic(x, max_order)` (the paper
/// chose p = 3 so). Raises as `aic`.
///
/// Example: `hsa.aic_order(residual, max_order=10)`.
#[pyfunction]
pub fn aic_order(x: &Bound<'_, PyAny>, max_order: &Bound<'_, PyAny>) -> PyResult<usize> {
    let (x, order) = (signal(x, "x")?, count(max_order, "max_order")?);
    guard(|| ar::aic_order(&x, order).map_err(assess_error))
}

/// A fitted Mahalanobis space (immutable); pickles through its JSON form.
#[pyclass(frozen, module = "hsa._core", name = "MahalanobisSpace")]
pub struct PyMahalanobisSpace(pub MahalanobisSpace);

impl PyMahalanobisSpace {
    /// `f` on every spot, each adding `width` values.
    fn per_spot(
        &self,
        spots: &Bound<'_, PyAny>,
        width: usize,
        mut f: impl FnMut(&[f64], &mut Vec<f64>) -> hsa_assess::Result<()>,
    ) -> PyResult<Matrix> {
        let spots = matrix(spots, "spots")?;
        let mut out = Vec::new();
        for i in 0..spots.rows() {
            f(spots.row(i), &mut out).map_err(assess_error)?;
        }
        Matrix::new(spots.rows(), width, out).map_err(assess_error)
    }
}

#[pymethods]
impl PyMahalanobisSpace {
    /// A space from its JSON form, checked (shapes, finite numbers, an
    /// inverse that inverts the correlation).
    #[new]
    fn new(json: &Bound<'_, PyAny>) -> PyResult<Self> {
        let space: MahalanobisSpace =
            from_json("Mahalanobis space", &json_text(json, "Mahalanobis space")?)?;
        space.validate(space.n_features()).map_err(assess_error)?;
        Ok(Self(space))
    }

    /// Scaled distance z'C^-1 z / k of every spot (rows of F).
    fn distance<'py>(
        &self,
        py: Python<'py>,
        spots: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let d = self.per_spot(spots, 1, |spot, out| {
            out.push(self.0.distance(spot)?);
            Ok(())
        })?;
        Ok(d.into_vec().into_pyarray(py))
    }

    /// Per-feature terms of the distance of every spot (n x k).
    fn contributions<'py>(
        &self,
        py: Python<'py>,
        spots: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let k = self.0.n_features();
        let terms = self.per_spot(spots, k, |spot, out| {
            let start = out.len();
            out.resize(start + k, 0.0);
            self.0.contributions_into(spot, &mut out[start..])
        })?;
        to_pyarray2(py, &terms)
    }

    #[getter]
    fn mean<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.0.mean.clone().into_pyarray(py)
    }
    #[getter]
    fn std<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.0.std.clone().into_pyarray(py)
    }
    #[getter]
    fn correlation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_pyarray2(py, &self.0.correlation)
    }
    #[getter]
    fn inverse<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        to_pyarray2(py, &self.0.inverse)
    }
    #[getter]
    fn n_features(&self) -> usize {
        self.0.n_features()
    }

    fn to_json(&self) -> PyResult<String> {
        to_json(&self.0)
    }

    fn __getnewargs__(&self) -> PyResult<(String,)> {
        Ok((to_json(&self.0)?,))
    }
}

/// Builds the Mahalanobis space of reference spots F (n x k).
#[pyfunction]
pub fn fit_mahalanobis(spots: &Bound<'_, PyAny>) -> PyResult<PyMahalanobisSpace> {
    let spots = matrix(spots, "F")?;
    guard(|| {
        MahalanobisSpace::fit(&spots)
            .map(PyMahalanobisSpace)
            .map_err(assess_error)
    })
}

/// Eq. 17 on every distance (checked: distances >= 0, shape finite).
#[pyfunction]
pub fn confidence_values<'py>(
    py: Python<'py>,
    distances: &Bound<'py, PyAny>,
    shape: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (d, a) = (signal(distances, "d")?, real(shape, "a")?);
    let cv = cv::confidence_values(&d, a).map_err(assess_error)?;
    Ok(cv.into_pyarray(py))
}

/// Calibrates the confidence value's shape a (Eq. 17): the a >= 0 with
/// CV(median(reference_distances), a) = level (default 0.9), by bisection.
///
/// reference_distances: the scaled MDs of healthy reference spots (>= 0,
/// finite). Returns a float. Raises DataError for bad distances and for
/// a median so small that its CV is above the level at every a >= 0 (at or
/// below tan((1 - level) pi/2), 0.158 at 0.9), ParameterError for a level
/// outside (0, 1).
///
/// Example: `a = hsa.calibrate_shape(space.distance(training_features), 0.9)`.
#[pyfunction]
#[pyo3(signature = (reference_distances, level = None))]
pub fn calibrate_shape(
    reference_distances: &Bound<'_, PyAny>,
    level: Option<&Bound<'_, PyAny>>,
) -> PyResult<f64> {
    let d = signal(reference_distances, "reference_distances")?;
    let level = crate::convert::real_or(level, "level", 0.9)?;
    guard(|| cv::calibrate_shape(&d, level).map_err(assess_error))
}

/// Monotonicity `|#increases - #decreases| / (n - 1)` of a sequence (1 for a
/// strictly monotone one, 0 for as many rises as falls), the prognostics
/// literature's score of a degradation indicator, used to grade a severity
/// sweep. Raises DataError for fewer than 2 values or a non-finite one.
///
/// Example: `hsa.monotonicity([0.9, 0.8, 0.85, 0.5])` is 1/3.
#[pyfunction]
pub fn monotonicity(values: &Bound<'_, PyAny>) -> PyResult<f64> {
    let values = signal(values, "values")?;
    guard(|| hsa_assess::health::monotonicity(&values).map_err(assess_error))
}
