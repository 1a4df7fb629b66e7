//! The Python exception hierarchy and the mapping of the core error enums
//! onto it, variant by variant.
//!
//! ```text
//! ValueError
//! └── HsaError              every error raised by hsa
//!     ├── ParameterError    a setting or parameter out of range
//!     ├── DataError         input data unusable: non-finite, too short, degenerate
//!     ├── IntegrationError  the simulation went non-finite
//!     └── NotFittedError    (python/hsa: also an AttributeError) use before fit
//! ```

use hsa_assess::AssessError;
use hsa_plant::PlantError;
use pyo3::PyErr;
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;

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

/// Maps a plant error onto its Python exception.
pub fn plant_error(err: PlantError) -> PyErr {
    let message = err.to_string();
    match err {
        PlantError::InvalidParameter { .. }
        | PlantError::UnknownScenario(_)
        | PlantError::InvalidCommand(_) => ParameterError::new_err(message),
        PlantError::NonFinite { .. } => IntegrationError::new_err(message),
        PlantError::Cancelled { .. } => HsaError::new_err(message),
    }
}

/// Maps an assessment error onto its Python exception.
pub fn assess_error(err: AssessError) -> PyErr {
    let message = err.to_string();
    match err {
        AssessError::InvalidSetting { .. } => ParameterError::new_err(message),
        AssessError::NonFinite { .. }
        | AssessError::Shape { .. }
        | AssessError::TooShort { .. }
        | AssessError::ZeroEnergy { .. }
        | AssessError::Degenerate { .. }
        | AssessError::Singular(_)
        | AssessError::ModelFile(_) => DataError::new_err(message),
        AssessError::Numerical(_) | AssessError::Cancelled => HsaError::new_err(message),
    }
}

/// Runs `work` without the GIL, handing it a monitor that takes the GIL
/// back between steps to let Ctrl-C through: a pending KeyboardInterrupt
/// stops the work and is raised instead of its result.
pub fn interruptible<T: Send>(
    py: pyo3::Python<'_>,
    work: impl FnOnce(&mut dyn FnMut(usize) -> std::ops::ControlFlow<()>) -> T + Send,
) -> Result<T, PyErr> {
    let (result, interrupt) = py.detach(|| {
        let mut interrupt = None;
        let result = work(
            &mut |_| match pyo3::Python::attach(|py| py.check_signals()) {
                Ok(()) => std::ops::ControlFlow::Continue(()),
                Err(err) => {
                    interrupt = Some(err);
                    std::ops::ControlFlow::Break(())
                }
            },
        );
        (result, interrupt)
    });
    match interrupt {
        Some(err) => Err(err),
        None => Ok(result),
    }
}
