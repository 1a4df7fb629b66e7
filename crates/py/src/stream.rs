//! Bindings of the streaming assessor.

use hsa_assess::{Spot, SpotOutcome, Stream};
use pyo3::prelude::*;

use std::sync::{Mutex, MutexGuard, TryLockError};

use crate::convert::{real, signal};
use crate::errors::{DataError, HsaError, SignalCheck, guard};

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

/// Sample-by-sample assessment with a fitted model (bounded memory). Safe
/// to share between threads: pushes are taken one call at a time.
#[pyclass(frozen, module = "hsa._core", name = "Stream")]
pub struct PyStream(Mutex<Stream>);

impl PyStream {
    pub fn new(stream: Stream) -> Self {
        Self(Mutex::new(stream))
    }

    /// The stream, waiting without the GIL if another thread has it.
    fn lock<'a>(&'a self, py: Python<'_>) -> PyResult<MutexGuard<'a, Stream>> {
        loop {
            match self.0.try_lock() {
                Ok(stream) => return Ok(stream),
                // wait for the other thread without the GIL, then try again
                Err(TryLockError::WouldBlock) => py.detach(|| drop(self.0.lock())),
                Err(TryLockError::Poisoned(_)) => {
                    return Err(HsaError::new_err(
                        "this stream is unusable after an internal error: make a new one",
                    ));
                }
            }
        }
    }
}

#[pymethods]
impl PyStream {
    /// One sample (SI); a Spot every `window` samples, else None. A
    /// non-finite sample makes its spot invalid.
    fn push(
        &self,
        py: Python<'_>,
        r: &Bound<'_, PyAny>,
        y: &Bound<'_, PyAny>,
    ) -> PyResult<Option<PySpot>> {
        let (r, y) = (real(r, "r")?, real(y, "y")?);
        let mut stream = self.lock(py)?;
        guard(|| Ok(stream.push(r, y).map(PySpot::from)))
    }

    /// Many samples; the spots they complete, in order. GIL released.
    fn push_many(
        &self,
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
        let spots = py.detach(|| {
            let mut stream = self.0.lock().map_err(|_| {
                HsaError::new_err("this stream is unusable after an internal error")
            })?;
            let mut signals = SignalCheck::default();
            let mut spots = Vec::new();
            // a million samples take about 0.2 s: look for Ctrl-C between chunks
            for (r, y) in r.chunks(1 << 20).zip(y.chunks(1 << 20)) {
                guard(|| {
                    spots.extend(r.iter().zip(y).filter_map(|(r, y)| stream.push(*r, *y)));
                    Ok(())
                })?;
                if signals.check().is_break() {
                    break;
                }
            }
            match signals.interrupt {
                Some(err) => Err(err),
                None => Ok(spots),
            }
        })?;
        Ok(spots.into_iter().map(PySpot::from).collect())
    }
}
