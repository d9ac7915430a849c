//! Conversions between Python objects and the `f64` buffers of the Rust core.
//!
//! Every input goes through [`array`]: float64 arrays are read directly, other numeric
//! arrays, lists, tuples and scalars go through `numpy.asarray` and are cast to float64.
//! Strings, booleans, complex numbers and objects are refused with `TypeError`; ragged
//! nesting, wrong shapes and non-finite values with `ValueError`, naming the argument.

use numpy::{
    PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyBytes, PyDict, PyList, PyString, PyTuple};

/// An input array copied out of Python: its shape and its values in row-major order.
pub struct Arr {
    pub shape: Vec<usize>,
    pub data: Vec<f64>,
}

/// `(3, 4)`-style text of a shape, as numpy prints it.
pub fn shape_str(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// The Python type name of `obj`, for messages.
pub fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

fn asarray<'py>(py: Python<'py>) -> PyResult<&'py Bound<'py, PyAny>> {
    static ASARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
    ASARRAY.import(py, "numpy", "asarray")
}

/// `obj` as a float64 numpy array (a new array unless it already is one).
pub fn float_array<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        return Ok(a.clone());
    }
    let refuse = || {
        PyTypeError::new_err(format!(
            "{name} must be an array (or list) of real numbers, got {}",
            type_name(obj)
        ))
    };
    if obj.is_none()
        || obj.is_instance_of::<PyString>()
        || obj.is_instance_of::<PyBytes>()
        || obj.is_instance_of::<PyDict>()
        || obj.is_instance_of::<PyBool>()
    {
        return Err(refuse());
    }
    let py = obj.py();
    let arr = asarray(py)?.call1((obj,)).map_err(|e| {
        if e.is_instance_of::<PyValueError>(py) {
            PyValueError::new_err(format!("{name}: {}", e.value(py)))
        } else {
            PyTypeError::new_err(format!(
                "{name} must be an array (or list) of real numbers, got {}: {}",
                type_name(obj),
                e.value(py)
            ))
        }
    })?;
    let dtype = arr.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "f" | "i" | "u") {
        let what = dtype.str().map(|s| s.to_string()).unwrap_or_default();
        return Err(PyTypeError::new_err(format!(
            "{name} must hold real numbers, got an array of dtype {what} (from {})",
            type_name(obj)
        )));
    }
    let arr = asarray(py)?.call1((arr, "float64"))?;
    arr.cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| PyTypeError::new_err(format!("{name}: could not convert to a float64 array")))
}

/// `obj` as a float64 array borrowed for reading ([`float_array`]; `ValueError` naming
/// `name` when numpy cannot lend it).
pub fn readonly<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    float_array(obj, name)?
        .try_readonly()
        .map_err(|e| PyValueError::new_err(format!("{name}: {e}")))
}

/// Copies `obj` out as float64 values with its shape; refuses NaN and infinities.
pub fn array(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Arr> {
    let ro = readonly(obj, name)?;
    let shape = ro.shape().to_vec();
    // numpy's as_slice also accepts Fortran order; ndarray's only C order (row-major).
    let view = ro.as_array();
    let data: Vec<f64> = match view.as_slice() {
        Some(s) => s.to_vec(),
        None => view.iter().copied().collect(),
    };
    let out = Arr { shape, data };
    finite(&out, name)?;
    Ok(out)
}

/// `ValueError` naming the first non-finite entry, e.g. `Y[12, 0] is nan`.
pub fn finite(a: &Arr, name: &str) -> PyResult<()> {
    if dmpkit_core::simd::all_finite(&a.data) {
        return Ok(());
    }
    if let Some((k, bad)) = a.data.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        let mut idx = vec![0usize; a.shape.len()];
        let mut rest = k;
        for (slot, &n) in idx.iter_mut().zip(&a.shape).rev() {
            if n > 0 {
                *slot = rest % n;
                rest /= n;
            }
        }
        let at = if idx.is_empty() {
            String::new()
        } else {
            format!(
                "[{}]",
                idx.iter()
                    .map(|v| v.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        return Err(PyValueError::new_err(format!(
            "{name}{at} is {bad}: values must be finite"
        )));
    }
    Ok(())
}

/// One value per DOF: shape `(d,)`, or a scalar when `d == 1`.
pub fn vector(obj: &Bound<'_, PyAny>, name: &str, d: usize) -> PyResult<Vec<f64>> {
    let a = array(obj, name)?;
    let ok = a.shape == [d] || (d == 1 && a.shape.is_empty());
    if !ok {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape ({d},) (one value per DOF), got shape {}",
            shape_str(&a.shape)
        )));
    }
    Ok(a.data)
}

/// Fills `buf` with one value per DOF from `obj` without allocating when `obj` is a
/// contiguous float64 array (the fast path of `step`).
pub fn vector_into(
    obj: &Bound<'_, PyAny>,
    name: &str,
    buf: &mut Vec<f64>,
    d: usize,
) -> PyResult<()> {
    if let Ok(a) = obj.cast::<numpy::PyArray1<f64>>() {
        // SAFETY: the values are copied at once while the GIL is held, so no Python code
        // runs meanwhile; Rust holds no mutable borrow of a Python array. This skips
        // numpy's borrow tracking, which costs about as much as the rest of the call.
        if let Ok(s) = unsafe { a.as_slice() } {
            if s.len() != d {
                return Err(PyValueError::new_err(format!(
                    "{name} must have shape ({d},) (one value per DOF), got shape ({},)",
                    s.len()
                )));
            }
            if let Some((k, bad)) = s.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(PyValueError::new_err(format!(
                    "{name}[{k}] is {bad}: values must be finite"
                )));
            }
            buf.clear();
            buf.extend_from_slice(s);
            return Ok(());
        }
    }
    let v = vector(obj, name, d)?;
    buf.clear();
    buf.extend_from_slice(&v);
    Ok(())
}

/// A strictly positive, finite scalar.
pub fn positive(name: &str, v: f64) -> PyResult<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "{name} must be finite and > 0, got {v}"
        )))
    }
}

/// An optional [`positive`] scalar (`None`: not given).
pub fn positive_or_none(name: &str, v: Option<f64>) -> PyResult<Option<f64>> {
    v.map(|v| positive(name, v)).transpose()
}

/// `v` if finite and ≥ 0, else `ValueError` naming `name`.
pub fn non_negative(name: &str, v: f64) -> PyResult<f64> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "{name} must be finite and ≥ 0, got {v}"
        )))
    }
}

/// `v` if finite, else `ValueError` naming `name`.
pub fn finite_value(name: &str, v: f64) -> PyResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "{name} must be finite, got {v}"
        )))
    }
}

/// A count in `1..=max` from a Python int (`TypeError` for other types; out-of-range and
/// huge ints give `ValueError`, never `OverflowError`).
pub fn count(obj: &Bound<'_, PyAny>, name: &str, max: usize) -> PyResult<usize> {
    let py = obj.py();
    if obj.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "{name} must be an int, got bool"
        )));
    }
    let v: i64 = match obj.extract::<i64>() {
        Ok(v) => v,
        Err(e) if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(py) => i64::MAX,
        Err(_) => {
            return Err(PyTypeError::new_err(format!(
                "{name} must be an int, got {}",
                type_name(obj)
            )))
        }
    };
    if v < 1 || v as u64 > max as u64 {
        return Err(PyValueError::new_err(format!(
            "{name} must be between 1 and {max}, got {obj}"
        )));
    }
    Ok(v as usize)
}

/// The gain of a first-order filter (`goal_filter`, `amplitude_filter`): `None`, `False`
/// or 0 switch it off (`None` out), `True` gives `on` (the paper's `α_z / 2`), any other
/// real number must be finite and > 0. Other types are a `TypeError`.
pub fn filter_gain(obj: &Bound<'_, PyAny>, name: &str, on: f64) -> PyResult<Option<f64>> {
    if obj.is_none() {
        return Ok(None);
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(b.is_true().then_some(on));
    }
    if matches!(type_name(obj).as_str(), "bool" | "bool_") {
        // numpy.bool_ (not a Python bool, but would convert to 1.0)
        return Ok(obj.is_truthy()?.then_some(on));
    }
    if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBytes>() {
        return Err(filter_type_error(obj, name));
    }
    let v: f64 = obj.extract().map_err(|_| filter_type_error(obj, name))?;
    if !(v.is_finite() && v >= 0.0) {
        return Err(PyValueError::new_err(format!(
            "{name} must be a finite gain > 0 (or 0, None or False to switch the filter off), \
             got {v}"
        )));
    }
    Ok((v > 0.0).then_some(v))
}

fn filter_type_error(obj: &Bound<'_, PyAny>, name: &str) -> PyErr {
    PyTypeError::new_err(format!(
        "{name} must be a number (the filter gain), True (alpha_z / 2) or None (off), got {}",
        type_name(obj)
    ))
}

/// The times of a demonstration: `t` (converted by [`array`] as `name`) of shape (P,).
pub fn times(t: Arr, name: &str) -> PyResult<Vec<f64>> {
    if t.shape.len() != 1 {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape (P,) (one time per sample), got shape {}",
            shape_str(&t.shape)
        )));
    }
    Ok(t.data)
}

/// Whether positions of `shape` are `p` samples of `d` DOFs: (p, d), or (p,) for d = 1.
pub fn samples_of(shape: &[usize], p: usize, d: usize) -> bool {
    match shape {
        [rows, cols] => *rows == p && *cols == d,
        [rows] => d == 1 && *rows == p,
        _ => false,
    }
}

/// `o` unless it is Python's `None` (an optional argument given as `None` is not given).
pub fn given<'a, 'py>(o: Option<&'a Bound<'py, PyAny>>) -> Option<&'a Bound<'py, PyAny>> {
    o.filter(|v| !v.is_none())
}

/// The items of a list or tuple; `None` for any other object.
pub fn items<'py>(obj: &Bound<'py, PyAny>) -> Option<Vec<Bound<'py, PyAny>>> {
    if let Ok(l) = obj.cast::<PyList>() {
        Some(l.iter().collect())
    } else if let Ok(t) = obj.cast::<PyTuple>() {
        Some(t.iter().collect())
    } else {
        None
    }
}

/// The first `N` values of `v` (zeros past its end).
pub fn fixed<const N: usize>(v: &[f64]) -> [f64; N] {
    let mut out = [0.0; N];
    out.iter_mut().zip(v).for_each(|(o, x)| *o = *x);
    out
}

/// Row-major values as a float64 array of shape `(rows, cols)`: small ones copied into
/// numpy's memory, large ones handed over without a copy (the owner object numpy then
/// keeps costs more than copying a few thousand values: the `weights` getter, 7 × 50,
/// measured 0.6 µs copied, 0.9–1.5 µs handed over).
pub fn matrix<'py>(
    py: Python<'py>,
    v: Vec<f64>,
    [rows, cols]: [usize; 2],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    if v.len() <= 4096 {
        PyArray1::from_slice(py, &v).reshape([rows, cols])
    } else {
        PyArray1::from_vec(py, v).reshape([rows, cols])
    }
}

// ---------------------------------------------------------------------------------------
// Pickling

/// Item `k` of a pickled dict (`None` when absent or None).
pub fn item<'py>(d: &Bound<'py, PyDict>, k: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
    Ok(d.get_item(k)?.filter(|v| !v.is_none()))
}

/// The dict item `k` of a pickled dict, if there (`TypeError` naming it `what` when it is
/// something else).
pub fn sub<'py>(
    d: &Bound<'py, PyDict>,
    k: &str,
    what: &str,
) -> PyResult<Option<Bound<'py, PyDict>>> {
    item(d, k)?
        .map(|v| {
            v.cast_into::<PyDict>()
                .map_err(|_| PyTypeError::new_err(format!("pickled {what} must be a dict")))
        })
        .transpose()
}

/// The state handed to `__setstate__` as the dict `__reduce__` made.
pub fn state_dict<'a, 'py>(state: &'a Bound<'py, PyAny>) -> PyResult<&'a Bound<'py, PyDict>> {
    state
        .cast::<PyDict>()
        .map_err(|_| PyTypeError::new_err("__setstate__ expects the dict made by __reduce__"))
}

/// `__reduce__`'s `(class, args[, state])`: `T(*args)` then `__setstate__(state)` remakes
/// the object.
pub fn reduce_tuple<'py, T: pyo3::PyTypeInfo>(
    py: Python<'py>,
    args: Bound<'py, PyAny>,
    state: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyTuple>> {
    let cls = py.get_type::<T>().into_any();
    match state {
        Some(s) => PyTuple::new(py, [cls, args, s]),
        None => PyTuple::new(py, [cls, args]),
    }
}
