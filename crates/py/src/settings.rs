//! Keyword arguments <-> the core's serde structures: a Python settings
//! object is built from `**kwargs` by deserializing them onto the Rust
//! defaults, so the field list lives in one place (the Rust struct).

use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};

use crate::errors::ParameterError;

/// `base` with `kwargs` laid over it (numbers, booleans, None, strings).
/// Unknown names, wrong types (a boolean where a number belongs, a
/// negative count, ...) and non-finite numbers are a `ParameterError`
/// naming them.
pub fn with_overrides<T: Serialize + DeserializeOwned>(
    what: &str,
    base: &T,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<T> {
    let base = to_map(base);
    let mut map = base.clone();
    if let Some(kwargs) = kwargs {
        for (key, value) in kwargs.iter() {
            let key: String = key.extract().map_err(|_| {
                ParameterError::new_err(format!("{what}: setting names are strings"))
            })?;
            let value = to_json_value(what, &key, &value)?;
            // each setting alone on the base, so that an error names it
            let mut alone = base.clone();
            alone.insert(key.clone(), value.clone());
            if let Err(e) = serde_json::from_value::<T>(Value::Object(alone)) {
                return Err(ParameterError::new_err(format!("{what}: `{key}`: {e}")));
            }
            map.insert(key, value);
        }
    }
    serde_json::from_value(Value::Object(map))
        .map_err(|e| ParameterError::new_err(format!("{what}: {e}")))
}

fn to_json_value(what: &str, key: &str, value: &Bound<'_, PyAny>) -> PyResult<Value> {
    if value.is_none() {
        return Ok(Value::Null);
    }
    if crate::convert::is_boolean(value)? {
        return Ok(Value::Bool(value.is_truthy()?));
    }
    if let Ok(text) = value.extract::<String>() {
        return Ok(Value::from(text));
    }
    if value.is_instance_of::<pyo3::types::PyInt>() || value.hasattr("__index__")? {
        if let Ok(integer) = value.extract::<i64>() {
            return Ok(Value::from(integer));
        }
        if let Ok(integer) = value.extract::<u64>() {
            return Ok(Value::from(integer));
        }
        return Err(ParameterError::new_err(format!(
            "{what}: `{key}` = {value} is out of range"
        )));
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
