//! Bindings of the streaming assessor.

use hsa_assess::diagnosis::Diagnoser;
use hsa_assess::{Spot, SpotOutcome, Stream};
use pyo3::prelude::*;

use std::sync::{Mutex, MutexGuard, TryLockError};

use crate::convert::{real, signal};
use crate::errors::{DataError, HsaError, SignalCheck, guard};

/// One spot of a stream. `status` is "assessed", "invalid" (bad samples,
/// counted in `bad_samples`: non-finite, or beyond 100 training spans),
/// "degenerate" (no AR model of its window) or "standing" (the axis stood
/// still, as in the batch); a stream has no "unmatched" spot (the batch's
/// cycle of another move than the training's); md, cv, severity and
/// health are NaN and alarm False unless assessed; health and alarm are
/// None for a version-1 model (no health calibration). `fault` is the label
/// a stream with a diagnoser names the spot with (None without one, or for
/// a spot it does not name).
#[pyclass(frozen, get_all, module = "hsa._core", name = "Spot")]
pub struct PySpot {
    index: usize,
    time: f64,
    md: f64,
    cv: f64,
    severity: f64,
    health: Option<f64>,
    alarm: Option<bool>,
    status: &'static str,
    bad_samples: usize,
    fault: Option<String>,
}

impl PySpot {
    /// The spot of a stream whose model has (`calibrated`) or lacks a
    /// health calibration.
    fn new(spot: Spot, calibrated: bool, diagnoser: Option<&Diagnoser>) -> Self {
        let status = spot.outcome.status().name();
        let nan = f64::NAN;
        let (none_health, none_alarm) = (calibrated.then_some(nan), calibrated.then_some(false));
        let mut fault = None;
        let (md, cv, severity, health, alarm, bad_samples) = match spot.outcome {
            SpotOutcome::Assessed {
                md,
                cv,
                severity,
                health,
                alarm,
                fault: named,
            } => {
                fault = named.zip(diagnoser).map(|(f, d)| d.label(f).to_string());
                (md, cv, severity, health, alarm, 0)
            }
            SpotOutcome::Invalid { bad_samples } => {
                (nan, nan, nan, none_health, none_alarm, bad_samples)
            }
            SpotOutcome::Degenerate | SpotOutcome::Standing => {
                (nan, nan, nan, none_health, none_alarm, 0)
            }
        };
        Self {
            index: spot.index,
            time: spot.time,
            md,
            cv,
            severity,
            health,
            alarm,
            status,
            bad_samples,
            fault,
        }
    }
}

#[pymethods]
impl PySpot {
    fn __repr__(&self) -> String {
        format!(
            "Spot(index={}, time={}, md={}, cv={}, severity={}, health={}, alarm={}, \
             status={:?}, bad_samples={}, fault={})",
            self.index,
            self.time,
            self.md,
            self.cv,
            self.severity,
            self.health.map_or("None".to_string(), |h| h.to_string()),
            self.alarm
                .map_or("None", |a| if a { "True" } else { "False" }),
            self.status,
            self.bad_samples,
            self.fault
                .as_ref()
                .map_or("None".to_string(), |f| format!("{f:?}"))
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
    /// non-finite sample, or one taking its spot's span of r or y beyond
    /// 100 times the training run's, makes its spot invalid.
    fn push(
        &self,
        py: Python<'_>,
        r: &Bound<'_, PyAny>,
        y: &Bound<'_, PyAny>,
    ) -> PyResult<Option<PySpot>> {
        let (r, y) = (real(r, "r")?, real(y, "y")?);
        let mut stream = self.lock(py)?;
        let calibrated = stream.model().health.is_some();
        guard(|| {
            let spot = stream.push(r, y);
            Ok(spot.map(|spot| PySpot::new(spot, calibrated, stream.diagnoser())))
        })
    }

    /// Many samples; the spots they complete, in order. GIL released;
    /// Ctrl-C stops it and leaves the stream as it was before the call
    /// (none of the samples taken: push them again).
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
        let (calibrated, diagnoser) = {
            let stream = self.lock(py)?;
            (stream.model().health.is_some(), stream.diagnoser().cloned())
        };
        let spots = py.detach(|| {
            let mut stream = self.0.lock().map_err(|_| {
                HsaError::new_err("this stream is unusable after an internal error")
            })?;
            let mut signals = SignalCheck::default();
            let mut spots = Vec::new();
            // 2^18 samples take about 0.1 s: look for Ctrl-C between chunks,
            // and undo the chunks taken (a stream's state is small)
            const CHUNK: usize = 1 << 18;
            let before = (r.len() > CHUNK).then(|| stream.clone());
            for (r, y) in r.chunks(CHUNK).zip(y.chunks(CHUNK)) {
                guard(|| {
                    spots.extend(r.iter().zip(y).filter_map(|(r, y)| stream.push(*r, *y)));
                    Ok(())
                })?;
                if signals.check().is_break() {
                    break;
                }
            }
            match signals.interrupt {
                Some(err) => {
                    if let Some(before) = before {
                        *stream = before;
                    }
                    Err(err)
                }
                None => Ok(spots),
            }
        })?;
        Ok(spots
            .into_iter()
            .map(|spot| PySpot::new(spot, calibrated, diagnoser.as_ref()))
            .collect())
    }
}
