//! The Python exception hierarchy and the mapping of the core error enums
//! onto it, variant by variant.
//!
//! ```text
//! ValueError
//! └── HsaError              every error raised by hsa
//!     ├── ParameterError    a setting or parameter out of range
//!     ├── DataError         input data unusable: non-finite, too short, too large, degenerate
//!     ├── IntegrationError  the simulation went non-finite or left the physical range
//!     ├── FileError         (also an OSError) a file could not be read or written
//!     └── NotFittedError    (python/hsa: also an AttributeError) use before fit
//! ```
//!
//! A panic in the core (a bug) does not reach Python as `PanicException`:
//! [`guard`] turns it into an `HsaError` with its message.

use hsa_assess::AssessError;
use hsa_plant::PlantError;
use pyo3::create_exception;
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyType};

create_exception!(
    hsa,
    HsaError,
    PyValueError,
    "Base class of every hsa error (a ValueError)."
);
create_exception!(
    hsa,
    ParameterError,
    HsaError,
    "A parameter or setting is invalid; the message names it."
);
create_exception!(
    hsa,
    DataError,
    HsaError,
    "Input data that cannot be used (non-finite, too short, zero energy, singular); the message says where."
);
create_exception!(
    hsa,
    IntegrationError,
    HsaError,
    "The simulation went non-finite; the message gives the time and suggests a smaller step."
);

/// `hsa.FileError(HsaError, OSError)`: two bases, so made by Python's
/// `type()` once (a `create_exception!` class has one base).
static FILE_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// The `FileError` class.
pub fn file_error_type(py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
    FILE_ERROR
        .get_or_try_init(py, || {
            let namespace = PyDict::new(py);
            namespace.set_item("__module__", "hsa")?;
            namespace.set_item(
                "__doc__",
                "A file could not be read or written (also an OSError); the message names it.",
            )?;
            let bases = (py.get_type::<HsaError>(), py.get_type::<PyOSError>());
            let class =
                py.import("builtins")?
                    .getattr("type")?
                    .call1(("FileError", bases, namespace))?;
            Ok::<_, PyErr>(class.cast_into::<PyType>()?.unbind())
        })
        .map(|class| class.bind(py))
}

/// A `FileError` with `message` (takes the GIL for a moment: errors are rare).
fn file_error(message: String) -> PyErr {
    Python::attach(|py| match file_error_type(py) {
        Ok(class) => PyErr::from_type(class.clone(), message),
        Err(err) => err,
    })
}

/// Maps a plant error onto its Python exception.
pub fn plant_error(err: PlantError) -> PyErr {
    let message = err.to_string();
    match err {
        PlantError::InvalidParameter { .. }
        | PlantError::UnknownScenario(_)
        | PlantError::InvalidCommand(_) => ParameterError::new_err(message),
        PlantError::NonFinite { .. } | PlantError::Diverged { .. } => {
            IntegrationError::new_err(message)
        }
        PlantError::Cancelled { .. } => HsaError::new_err(message),
    }
}

/// Maps an assessment error onto its Python exception.
pub fn assess_error(err: AssessError) -> PyErr {
    let message = err.to_string();
    match err {
        AssessError::InvalidSetting { .. } => ParameterError::new_err(message),
        AssessError::NonFinite { .. }
        | AssessError::OutOfRange { .. }
        | AssessError::Shape { .. }
        | AssessError::TooShort { .. }
        | AssessError::ZeroEnergy { .. }
        | AssessError::Degenerate { .. }
        | AssessError::Singular(_)
        | AssessError::TooLarge { .. }
        | AssessError::Column { .. }
        | AssessError::Label { .. }
        | AssessError::ModelFile(_)
        | AssessError::DiagnoserFile(_) => DataError::new_err(message),
        AssessError::Io { .. } => file_error(message),
        AssessError::Numerical(_) | AssessError::Cancelled => HsaError::new_err(message),
    }
}

/// Runs `work`, turning a panic into an `HsaError` (the last line of
/// defence: the core returns errors, a panic is a bug).
pub fn guard<T>(work: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(work)) {
        Ok(result) => result,
        Err(payload) => {
            let message = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(HsaError::new_err(format!(
                "internal error in hsa (please report it): {message}"
            )))
        }
    }
}

/// Interval between two checks for Ctrl-C in long work.
const SIGNAL_INTERVAL: std::time::Duration = std::time::Duration::from_millis(50);

/// A monitor for long work without the GIL: takes the GIL back to look for
/// a pending KeyboardInterrupt at most every [`SIGNAL_INTERVAL`], however
/// often it is called; remembers the interrupt to raise it afterwards.
pub struct SignalCheck {
    last: std::time::Instant,
    pub interrupt: Option<PyErr>,
}

impl Default for SignalCheck {
    fn default() -> Self {
        Self {
            last: std::time::Instant::now(),
            interrupt: None,
        }
    }
}

impl SignalCheck {
    /// `Break` once Ctrl-C was pressed.
    pub fn check(&mut self) -> std::ops::ControlFlow<()> {
        if self.interrupt.is_some() {
            return std::ops::ControlFlow::Break(());
        }
        if self.last.elapsed() < SIGNAL_INTERVAL {
            return std::ops::ControlFlow::Continue(());
        }
        self.last = std::time::Instant::now();
        match pyo3::Python::attach(|py| py.check_signals()) {
            Ok(()) => std::ops::ControlFlow::Continue(()),
            Err(err) => {
                self.interrupt = Some(err);
                std::ops::ControlFlow::Break(())
            }
        }
    }
}

/// Runs `work` without the GIL, handing it a monitor that looks for Ctrl-C
/// (see [`SignalCheck`]): a pending KeyboardInterrupt stops the work and is
/// raised instead of its result. Panics become `HsaError` ([`guard`]).
pub fn interruptible<T: Send>(
    py: pyo3::Python<'_>,
    work: impl FnOnce(&mut dyn FnMut(usize) -> std::ops::ControlFlow<()>) -> T + Send,
) -> Result<T, PyErr> {
    interruptible_reporting(py, None, work)
}

/// [`interruptible`], calling `progress` (a Python callable, with the GIL)
/// with the monitor's argument whenever it changes; an exception it raises
/// stops the work and is raised instead of its result.
pub fn interruptible_reporting<T: Send>(
    py: pyo3::Python<'_>,
    progress: Option<Py<PyAny>>,
    work: impl FnOnce(&mut dyn FnMut(usize) -> std::ops::ControlFlow<()>) -> T + Send,
) -> Result<T, PyErr> {
    let (result, interrupt) = py.detach(|| {
        let mut signals = SignalCheck::default();
        let mut last = None;
        let mut monitor = |n: usize| {
            if let Some(callback) = progress.as_ref().filter(|_| last != Some(n)) {
                last = Some(n);
                if let Err(err) = pyo3::Python::attach(|py| callback.call1(py, (n,)).map(drop)) {
                    signals.interrupt = Some(err);
                    return std::ops::ControlFlow::Break(());
                }
            }
            signals.check()
        };
        let result = guard(|| Ok(work(&mut monitor)));
        (result, signals.interrupt)
    });
    match interrupt {
        Some(err) => Err(err),
        None => result,
    }
}
