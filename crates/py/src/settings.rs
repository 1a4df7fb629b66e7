//! Keyword arguments <-> the core's serde structures: a Python settings
//! object is built from `**kwargs` by deserializing them onto the Rust
//! defaults, so the field list lives in one place (the Rust struct).

use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};

use crate::errors::ParameterError;

/// `base` with `kwargs` laid over it (numbers, None, strings). Unknown
/// names, wrong types and non-finite numbers are a `ParameterError` naming
/// them.
pub fn with_overrides<T: Serialize + DeserializeOwned>(
    what: &str,
    base: &T,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<T> {
    let mut map = to_map(base);
    if let Some(kwargs) = kwargs {
        for (key, value) in kwargs.iter() {
            let key: String = key.extract()?;
            map.insert(key.clone(), to_json_value(what, &key, &value)?);
        }
    }
    serde_json::from_value(Value::Object(map))
        .map_err(|e| ParameterError::new_err(format!("{what}: {e}")))
}

fn to_json_value(what: &str, key: &str, value: &Bound<'_, PyAny>) -> PyResult<Value> {
    if value.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(text) = value.extract::<String>() {
        return Ok(Value::from(text));
    }
    if !value.is_instance_of::<pyo3::types::PyBool>()
        && let Ok(integer) = value.extract::<i64>()
    {
        return Ok(Value::from(integer));
    }
    let number: f64 = value.extract().map_err(|_| {
        ParameterError::new_err(format!("{what}: `{key}` must be a number, got {value}"))
    })?;
    if !number.is_finite() {
        return Err(ParameterError::new_err(format!(
            "{what}: `{key}` must be finite, got {number}"
        )));
    }
    Ok(Value::from(number))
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
