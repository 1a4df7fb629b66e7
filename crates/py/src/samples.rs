//! Bindings of the layout of a logged run as text (`hsa_assess::samples`)
//! and its time base's tolerances (`hsa_assess::sampling`): the one
//! contract `hsa.read_log` shares with the `stream` example.

use hsa_assess::{samples, sampling};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::assess_error;

/// The index of column `name` in `header`: exact, else the one column
/// differing only in case; an error naming the columns there are (and
/// `named_with`, the option that named a column other than t, r, y).
#[pyfunction]
#[pyo3(signature = (header, name, named_with=None))]
pub fn find_column(header: Vec<String>, name: &str, named_with: Option<&str>) -> PyResult<usize> {
    samples::find_column(&header, name, named_with).map_err(assess_error)
}

/// The field separator of a header line: ",", else ";" or a tab.
#[pyfunction]
pub fn delimiter(header: &str) -> String {
    samples::delimiter(header).to_string()
}

/// What stamps `ratio` sample times of a model's apart suggest (a time
/// unit), or None.
#[pyfunction]
pub fn rate_hint(ratio: f64) -> Option<&'static str> {
    sampling::rate_hint(ratio)
}

/// The units and tolerances as module constants.
pub fn add_constants(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let table = |units: &[(&str, f64)]| -> PyResult<Bound<'_, PyDict>> {
        let d = PyDict::new(py);
        for (name, scale) in units {
            d.set_item(name, scale)?;
        }
        Ok(d)
    };
    m.add("LENGTH_UNITS", table(&samples::LENGTH_UNITS)?)?;
    m.add("TIME_UNITS", table(&samples::TIME_UNITS)?)?;
    m.add("DEFAULT_JITTER", sampling::DEFAULT_JITTER)?;
    m.add("REPORTED_JITTER", sampling::REPORTED_JITTER)?;
    Ok(())
}
