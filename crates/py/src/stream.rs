//! Bindings of the streaming assessor.

use hsa_assess::{Spot, SpotOutcome, Stream};
use pyo3::prelude::*;

use crate::convert::{real, signal};
use crate::errors::{DataError, guard};

/// One spot of a stream. `status` is "assessed", "invalid" (non-finite
/// samples, counted in `bad_samples`) or "degenerate"; md and cv are NaN
/// unless assessed.
#[pyclass(frozen, get_all, module = "hsa._core", name = "Spot")]
pub struct PySpot {
    index: usize,
    time: f64,
    md: f64,
    cv: f64,
    status: &'static str,
    bad_samples: usize,
}

impl From<Spot> for PySpot {
    fn from(spot: Spot) -> Self {
        let status = spot.outcome.status().name();
        let (md, cv, bad_samples) = match spot.outcome {
            SpotOutcome::Assessed { md, cv } => (md, cv, 0),
            SpotOutcome::Invalid { bad_samples } => (f64::NAN, f64::NAN, bad_samples),
            SpotOutcome::Degenerate => (f64::NAN, f64::NAN, 0),
        };
        Self {
            index: spot.index,
            time: spot.time,
            md,
            cv,
            status,
            bad_samples,
        }
    }
}

#[pymethods]
impl PySpot {
    fn __repr__(&self) -> String {
        format!(
            "Spot(index={}, time={}, md={}, cv={}, status={:?}, bad_samples={})",
            self.index, self.time, self.md, self.cv, self.status, self.bad_samples
        )
    }
}

/// Sample-by-sample assessment with a fitted model (bounded memory).
#[pyclass(module = "hsa._core", name = "Stream")]
pub struct PyStream(pub Stream);

#[pymethods]
impl PyStream {
    /// One sample (SI); a Spot every `window` samples, else None. A
    /// non-finite sample makes its spot invalid.
    fn push(&mut self, r: &Bound<'_, PyAny>, y: &Bound<'_, PyAny>) -> PyResult<Option<PySpot>> {
        let (r, y) = (real(r, "r")?, real(y, "y")?);
        guard(|| Ok(self.0.push(r, y).map(PySpot::from)))
    }

    /// Many samples; the spots they complete, in order. GIL released.
    fn push_many(
        &mut self,
        py: Python<'_>,
        r: &Bound<'_, PyAny>,
        y: &Bound<'_, PyAny>,
    ) -> PyResult<Vec<PySpot>> {
        let (r, y) = (signal(r, "r")?, signal(y, "y")?);
        if r.len() != y.len() {
            return Err(DataError::new_err(format!(
                "r has {} samples, y has {}",
                r.len(),
                y.len()
            )));
        }
        let stream = &mut self.0;
        let spots = py.detach(|| {
            guard(|| {
                Ok(r.iter()
                    .zip(&y)
                    .filter_map(|(r, y)| stream.push(*r, *y))
                    .collect::<Vec<_>>())
            })
        })?;
        Ok(spots.into_iter().map(PySpot::from).collect())
    }
}
