//! `hsa._core`: the Python face of `hsa-plant` and `hsa-assess`. This crate
//! only converts types and errors; every computation lives in the core
//! crates.

mod assess;
mod convert;
mod diagnosis;
mod errors;
mod method;
mod plant;
mod prognosis;
mod samples;
mod sampling;
mod settings;
mod stream;

use pyo3::prelude::*;

/// The vector levels this CPU runs ("baseline", "avx2", "avx512"), lowest
/// first; every level gives bit-identical models.
#[pyfunction]
fn simd_levels() -> Vec<&'static str> {
    hsa_assess::simd::Level::available()
        .into_iter()
        .map(|l| l.name())
        .collect()
}

/// The vector level in force (the best available, or `HSA_SIMD`).
#[pyfunction]
fn simd_level() -> &'static str {
    hsa_assess::simd::Level::active().name()
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("HsaError", py.get_type::<errors::HsaError>())?;
    m.add("ParameterError", py.get_type::<errors::ParameterError>())?;
    m.add("DataError", py.get_type::<errors::DataError>())?;
    m.add(
        "IntegrationError",
        py.get_type::<errors::IntegrationError>(),
    )?;
    m.add("FileError", errors::file_error_type(py)?)?;
    m.add("MAX_WINDOW", hsa_assess::method::MAX_WINDOW)?;
    m.add(
        "SCENARIOS",
        pyo3::types::PyTuple::new(py, hsa_plant::Scenario::NAMES)?,
    )?;
    m.add_class::<plant::PyPlantParams>()?;
    m.add_class::<plant::PyFault>()?;
    m.add_class::<plant::PyCommand>()?;
    m.add_class::<plant::PyRun>()?;
    m.add_function(wrap_pyfunction!(plant::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(plant::simulate_many, m)?)?;
    m.add_class::<assess::PyRbfNetwork>()?;
    m.add_class::<assess::PyMahalanobisSpace>()?;
    m.add_function(wrap_pyfunction!(assess::train_rbf, m)?)?;
    m.add_function(wrap_pyfunction!(assess::burg, m)?)?;
    m.add_function(wrap_pyfunction!(assess::reflection_coefficients, m)?)?;
    m.add_function(wrap_pyfunction!(assess::aic, m)?)?;
    m.add_function(wrap_pyfunction!(assess::aic_order, m)?)?;
    m.add_function(wrap_pyfunction!(assess::fit_mahalanobis, m)?)?;
    m.add_function(wrap_pyfunction!(assess::confidence_values, m)?)?;
    m.add_function(wrap_pyfunction!(assess::calibrate_shape, m)?)?;
    m.add_function(wrap_pyfunction!(assess::monotonicity, m)?)?;
    m.add_class::<method::PyAssessor>()?;
    m.add_function(wrap_pyfunction!(simd_levels, m)?)?;
    m.add_function(wrap_pyfunction!(simd_level, m)?)?;
    m.add_function(wrap_pyfunction!(method::fit_assessor, m)?)?;
    m.add_function(wrap_pyfunction!(method::write_atomically, m)?)?;
    m.add_class::<stream::PyStream>()?;
    m.add_class::<stream::PySpot>()?;
    m.add_function(wrap_pyfunction!(sampling::fill_gaps, m)?)?;
    m.add_function(wrap_pyfunction!(sampling::decimate, m)?)?;
    m.add_function(wrap_pyfunction!(samples::find_column, m)?)?;
    m.add_function(wrap_pyfunction!(samples::delimiter, m)?)?;
    m.add_function(wrap_pyfunction!(samples::rate_hint, m)?)?;
    m.add_class::<diagnosis::PyDiagnoser>()?;
    m.add_function(wrap_pyfunction!(diagnosis::fit_diagnoser, m)?)?;
    m.add_class::<prognosis::PyForecast>()?;
    m.add_function(wrap_pyfunction!(prognosis::forecast, m)?)?;
    m.add_class::<prognosis::PyCalibration>()?;
    m.add_function(wrap_pyfunction!(prognosis::calibrate, m)?)?;
    samples::add_constants(m)?;
    Ok(())
}
