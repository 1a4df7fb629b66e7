//! Python values -> Rust values, each failure an `hsa` error naming the
//! argument: arrays of numbers through numpy (lists, tuples, pandas
//! Series and numpy arrays of any real dtype, a masked array's masked
//! values as NaN; never complex, boolean, text or objects), counts and real
//! numbers (never booleans).

use hsa_assess::Matrix;
use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyFloat, PyInt};

use crate::errors::{DataError, ParameterError, assess_error};

/// `value` as a float64 ndarray of `ndim` dimensions (1-D for `ndim = 1`;
/// 1-D or 2-D for `ndim = 2`).
fn float_array<'py>(
    value: &Bound<'py, PyAny>,
    name: &str,
    ndim: usize,
) -> PyResult<Bound<'py, PyAny>> {
    let py = value.py();
    let numpy = py.import("numpy")?;
    // a masked array's masked values are missing, as NaN is (its plain
    // values would otherwise be read, the mask dropped)
    let filled;
    let value = if value.is_instance(&numpy.getattr("ma")?.getattr("MaskedArray")?)?
        && matches!(
            value
                .getattr("dtype")?
                .getattr("kind")?
                .extract::<String>()?
                .as_str(),
            "f" | "i" | "u"
        ) {
        filled = value
            .call_method1("astype", ("float64",))?
            .call_method1("filled", (f64::NAN,))?;
        &filled
    } else {
        value
    };
    // a float64 array of the right shape passes every check below as it is
    if value.cast::<numpy::PyArray1<f64>>().is_ok()
        || (ndim == 2 && value.cast::<numpy::PyArray2<f64>>().is_ok())
    {
        return Ok(value.clone());
    }
    let array = numpy.call_method1("asarray", (value,)).map_err(|e| {
        DataError::new_err(format!("{name} cannot be read as an array of numbers: {e}"))
    })?;
    let dtype = array.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    match kind.as_str() {
        "f" | "i" | "u" => {}
        "c" => {
            return Err(DataError::new_err(format!(
                "{name} is complex ({dtype}); pass real numbers (e.g. the real part, np.real(...))"
            )));
        }
        "b" => {
            return Err(DataError::new_err(format!(
                "{name} is boolean; pass numbers"
            )));
        }
        _ => {
            return Err(DataError::new_err(format!(
                "{name} must hold numbers, got dtype {dtype}"
            )));
        }
    }
    let dims: usize = array.getattr("ndim")?.extract()?;
    let shape = array.getattr("shape")?;
    if dims > ndim || dims == 0 {
        let want = if ndim == 1 {
            "1-D (one value per sample)"
        } else {
            "1-D or 2-D (one row per sample)"
        };
        let hint = if ndim == 1 && dims == 2 {
            "; pass one column, e.g. frame[\"y\"] or array[:, 0]"
        } else {
            ""
        };
        return Err(DataError::new_err(format!(
            "{name} must be {want}, got shape {shape}{hint}"
        )));
    }
    numpy.call_method1("asarray", (array, "float64"))
}

/// A 1-D signal (one value per sample).
pub fn signal(value: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let array = float_array(value, name, 1)?;
    let array: PyReadonlyArray1<'_, f64> = array.extract()?;
    // one copy of the memory when it is contiguous (most arrays)
    Ok(match array.as_slice() {
        Ok(values) => values.to_vec(),
        Err(_) => array.as_array().iter().copied().collect(),
    })
}

/// Rows x columns; a 1-D array is one column.
pub fn matrix(value: &Bound<'_, PyAny>, name: &str) -> PyResult<Matrix> {
    let array = float_array(value, name, 2)?;
    if array.getattr("ndim")?.extract::<usize>()? == 1 {
        let column = signal(&array, name)?;
        return Ok(Matrix::column(column));
    }
    let array: PyReadonlyArray2<'_, f64> = array.extract()?;
    let (rows, cols) = (array.shape()[0], array.shape()[1]);
    // row-major: one copy of the memory when it is C-contiguous
    let values = match array.as_slice() {
        Ok(values) if array.is_c_contiguous() => values.to_vec(),
        _ => array.as_array().iter().copied().collect(),
    };
    Matrix::new(rows, cols, values).map_err(assess_error)
}

/// Whether `value` is a Python or numpy boolean.
pub fn is_boolean(value: &Bound<'_, PyAny>) -> PyResult<bool> {
    if value.is_instance_of::<PyBool>() {
        return Ok(true);
    }
    let numpy_bool = value.py().import("numpy")?.getattr("bool_")?;
    value.is_instance(&numpy_bool)
}

/// A flag: True or False (or a numpy boolean); None is `default`.
pub fn flag(value: Option<&Bound<'_, PyAny>>, name: &str, default: bool) -> PyResult<bool> {
    let Some(value) = value.filter(|v| !v.is_none()) else {
        return Ok(default);
    };
    let bad = || {
        ParameterError::new_err(format!(
            "{name} must be True or False, got {}",
            value.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
    };
    if is_boolean(value)? {
        return value.is_truthy();
    }
    Err(bad())
}

/// A non-negative integer (Python int or numpy integer; not bool, not float).
/// The least value a setting takes is the core's range check.
pub fn count(value: &Bound<'_, PyAny>, name: &str) -> PyResult<usize> {
    let bad = || {
        ParameterError::new_err(format!(
            "{name} must be a non-negative integer, got {}",
            value.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
    };
    if is_boolean(value)? || value.is_instance_of::<PyFloat>() {
        return Err(bad());
    }
    let index = value.call_method0("__index__").map_err(|_| bad())?;
    if index.lt(0)? {
        // the least value allowed is the core's to say (an order takes 1)
        return Err(ParameterError::new_err(format!(
            "{name} = {index} is out of range: it is negative"
        )));
    }
    index
        .extract::<u64>()
        .ok()
        .and_then(|v| usize::try_from(v).ok())
        .ok_or_else(|| {
            ParameterError::new_err(format!("{name} = {index} is too large (at most 2**64 - 1)"))
        })
}

/// [`count`] as a u64 (seeds).
pub fn seed(value: &Bound<'_, PyAny>, name: &str) -> PyResult<u64> {
    count(value, name).map(|v| v as u64)
}

/// A real number (int, float or numpy scalar; not bool). Range checks are
/// the core's.
pub fn real(value: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    let bad = || {
        ParameterError::new_err(format!(
            "{name} must be a real number, got {}",
            value.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
    };
    if is_boolean(value)? || is_complex(value) {
        return Err(bad());
    }
    if value.is_instance_of::<PyInt>() {
        // exact for every int a float can hold; huge ones become +-inf
        // and fail the core's finiteness check
        return value.extract::<f64>().or_else(|_| {
            Ok(if value.lt(0)? {
                f64::NEG_INFINITY
            } else {
                f64::INFINITY
            })
        });
    }
    value
        .call_method0("__float__")
        .and_then(|f| f.extract::<f64>())
        .map_err(|_| bad())
}

/// A complex number: Python's, or a numpy complex scalar (whose `__float__`
/// would drop the imaginary part with only a warning).
fn is_complex(value: &Bound<'_, PyAny>) -> bool {
    value.is_instance_of::<pyo3::types::PyComplex>()
        || value
            .getattr("dtype")
            .and_then(|d| d.getattr("kind"))
            .and_then(|k| k.extract::<String>())
            .is_ok_and(|kind| kind == "c")
}

/// [`real`] of an optional argument, `default` when absent.
pub fn real_or(value: Option<&Bound<'_, PyAny>>, name: &str, default: f64) -> PyResult<f64> {
    value.map_or(Ok(default), |v| real(v, name))
}
