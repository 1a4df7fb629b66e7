//! Keyword arguments <-> the core's serde structures: a Python settings
//! object is built from `**kwargs` by deserializing them onto the Rust
//! defaults, so the field list lives in one place (the Rust struct).

use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};

use crate::errors::ParameterError;

/// `base` with the numeric `kwargs` laid over it. Unknown names,
/// non-numbers and non-finite numbers are a `ParameterError` naming them.
pub fn with_overrides<T: Serialize + DeserializeOwned>(
    what: &str,
    base: &T,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<T> {
    let mut map = to_map(base);
    if let Some(kwargs) = kwargs {
        for (key, value) in kwargs.iter() {
            let key: String = key.extract()?;
            let number: f64 = value.extract().map_err(|_| {
                ParameterError::new_err(format!("{what}: `{key}` must be a number, got {value}"))
            })?;
            if !number.is_finite() {
                return Err(ParameterError::new_err(format!(
                    "{what}: `{key}` must be finite, got {number}"
                )));
            }
            map.insert(key, Value::from(number));
        }
    }
    serde_json::from_value(Value::Object(map))
        .map_err(|e| ParameterError::new_err(format!("{what}: {e}")))
}

/// The fields of a serde struct as a JSON map (`None` fields are `null`).
pub fn to_map<T: Serialize>(value: &T) -> Map<String, Value> {
    match serde_json::to_value(value) {
        Ok(Value::Object(map)) => map,
        _ => Map::new(),
    }
}

/// The numeric fields of a serde struct as a Python dict, skipping `None`.
pub fn to_dict<'py, T: Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    for (key, value) in to_map(value) {
        if let Some(number) = value.as_f64() {
            dict.set_item(key, number)?;
        }
    }
    Ok(dict)
}
