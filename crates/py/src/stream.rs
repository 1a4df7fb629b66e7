//! Bindings of the streaming assessor.

use hsa_assess::diagnosis::Diagnoser;
use hsa_assess::sampling::{Clock, DEFAULT_JITTER};
use hsa_assess::{Spot, SpotOutcome, Stream};
use pyo3::prelude::*;

use std::sync::{Mutex, MutexGuard, TryLockError};

use crate::convert::{real, signal};
use crate::errors::{DataError, HsaError, SignalCheck, assess_error, guard};

/// One spot of a stream. `status` is "assessed", "invalid" (bad samples,
/// counted in `bad_samples`: non-finite, or beyond 100 training spans),
/// "degenerate" (no AR model of its window) or "standing" (the axis stood
/// still, as in the batch); a stream has no "unmatched" spot (the batch's
/// cycle of another move than the training's); md, cv, severity and
/// health are NaN and alarm False unless assessed; health and alarm are
/// None for a version-1 model (no health calibration). `fault` is the label
/// a stream with a diagnoser names the spot with (None without one, or for
/// a spot it does not name).
#[pyclass(frozen, get_all, eq, module = "hsa._core", name = "Spot")]
#[derive(PartialEq)]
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
pub struct PyStream(Mutex<State>);

/// A stream and, once it takes time stamps, the clock that checks them.
#[derive(Clone)]
struct State {
    stream: Stream,
    clock: Option<Clock>,
    /// Whether samples were taken without stamps (then none may have one).
    unstamped: bool,
}

impl State {
    /// The clock the next stamps go to (a new one at the first stamp), or
    /// why the stream cannot take stamps.
    fn clock(&self) -> PyResult<Clock> {
        if self.unstamped {
            return Err(DataError::new_err(
                "this stream took samples without time stamps: give every sample a stamp or none",
            ));
        }
        match &self.clock {
            Some(clock) => Ok(clock.clone()),
            None => Clock::new(self.stream.model().config.sample_time, DEFAULT_JITTER)
                .map_err(assess_error),
        }
    }

    /// Notes samples without stamps, or why this stream cannot take them.
    fn unstamped(&mut self) -> PyResult<()> {
        if self.clock.is_some() {
            return Err(DataError::new_err(
                "this stream's samples are stamped: give each its time stamp (push_many(r, y, t=...))",
            ));
        }
        self.unstamped = true;
        Ok(())
    }
}

impl PyStream {
    pub fn new(stream: Stream) -> Self {
        Self(Mutex::new(State {
            stream,
            clock: None,
            unstamped: false,
        }))
    }

    /// The stream, waiting without the GIL if another thread has it.
    fn lock<'a>(&'a self, py: Python<'_>) -> PyResult<MutexGuard<'a, State>> {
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
        let mut state = self.lock(py)?;
        state.unstamped()?;
        let stream = &mut state.stream;
        let calibrated = stream.model().health.is_some();
        guard(|| {
            let spot = stream.push(r, y);
            Ok(spot.map(|spot| PySpot::new(spot, calibrated, stream.diagnoser())))
        })
    }

    /// Many samples; the spots they complete, in order. GIL released;
    /// Ctrl-C stops it and leaves the stream as it was before the call
    /// (none of the samples taken: push them again). With `t`, each
    /// sample's time stamp (s): checked as a log's are (the model's sample
    /// time, within the jitter), a gap's samples taken as NaN, the spots'
    /// times the stamps'; a stamp refused is an error naming it, and none
    /// of the samples is taken.
    #[pyo3(signature = (r, y, t = None))]
    fn push_many(
        &self,
        py: Python<'_>,
        r: &Bound<'_, PyAny>,
        y: &Bound<'_, PyAny>,
        t: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Vec<PySpot>> {
        let (r, y) = (signal(r, "r")?, signal(y, "y")?);
        let t = t.map(|t| signal(t, "t")).transpose()?;
        if r.len() != y.len() || t.as_ref().is_some_and(|t| t.len() != r.len()) {
            return Err(DataError::new_err(format!(
                "r has {} samples, y has {}{}",
                r.len(),
                y.len(),
                t.as_ref()
                    .map_or(String::new(), |t| format!(", t has {}", t.len()))
            )));
        }
        let (calibrated, diagnoser) = {
            let state = self.lock(py)?;
            (
                state.stream.model().health.is_some(),
                state.stream.diagnoser().cloned(),
            )
        };
        let spots = py.detach(|| {
            let mut state = self.0.lock().map_err(|_| {
                HsaError::new_err("this stream is unusable after an internal error")
            })?;
            if let Some(t) = &t {
                // every stamp checked before any sample is taken
                let start = state.clock()?;
                let mut clock = start.clone();
                for (i, &stamp) in t.iter().enumerate() {
                    clock
                        .tick(stamp)
                        .map_err(|err| DataError::new_err(format!("t[{i}]: {err}")))?;
                }
                state.clock = Some(start);
            } else {
                state.unstamped()?;
            }
            let mut signals = SignalCheck::default();
            let mut spots = Vec::new();
            // 2^18 samples take about 0.1 s: look for Ctrl-C between chunks,
            // and undo the chunks taken (a copy of the stream, its model
            // with it, is small beside them)
            const CHUNK: usize = 1 << 18;
            let before = (r.len() > CHUNK).then(|| state.clone());
            let State { stream, clock, .. } = &mut *state;
            for (k, (r, y)) in r.chunks(CHUNK).zip(y.chunks(CHUNK)).enumerate() {
                guard(|| {
                    match (&t, clock.as_mut()) {
                        (Some(t), Some(clock)) => {
                            let stamps = &t[k * CHUNK..k * CHUNK + r.len()];
                            for ((&t, &r), &y) in stamps.iter().zip(r).zip(y) {
                                stream
                                    .push_stamped(clock, t, r, y, |spot| spots.push(spot))
                                    .map_err(assess_error)?;
                            }
                        }
                        _ => spots.extend(r.iter().zip(y).filter_map(|(r, y)| stream.push(*r, *y))),
                    }
                    Ok(())
                })?;
                if signals.check().is_break() {
                    break;
                }
            }
            match signals.interrupt {
                Some(err) => {
                    if let Some(before) = before {
                        *state = before;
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
