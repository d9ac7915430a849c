//! Rotation conversions for quaternion arrays (docs/MODEL.md §14), over the core's
//! `Quaternion`: rotation matrices, rotation vectors and axis–angle to and from unit
//! quaternions `(w, x, y, z)` (scalar first).
//!
//! Every function works row by row over any leading dimensions: a `(3, 3)` matrix gives
//! a `(4,)` quaternion, `(n, 3, 3)` gives `(n, 4)`, `(a, b, 3, 3)` gives `(a, b, 4)`.
//! Errors name the row (`R[4]`, `Q[1, 2]`).
//!
//! Hemisphere: `q` and `−q` are the same rotation. Quaternions made from matrices have
//! `w ≥ 0`; from rotation vectors, `exp(r/2)` (`w = cos(|r|/2)`, negative past half a
//! turn, so a continuous path of rotation vectors gives a continuous path of
//! quaternions). Rotation vectors and axis–angle made from quaternions have the angle in
//! `[0, π]` (`q` and `−q` give the same).

use dmpkit_core::Quaternion;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::convert::{array, fixed, shape_str};

/// Smallest quaternion or axis norm accepted (the core's `MIN_NORM`).
const MIN_NORM: f64 = dmpkit_core::quaternion::MIN_NORM;

/// The rows of `obj` (shape `(..., *tail)`): the leading shape and the values.
fn rows_of(
    obj: &Bound<'_, PyAny>,
    name: &str,
    tail: &[usize],
    what: &str,
) -> PyResult<(Vec<usize>, Vec<f64>)> {
    let a = array(obj, name)?;
    let k = a.shape.len();
    if k < tail.len() || a.shape.get(k - tail.len()..) != Some(tail) {
        let one = shape_str(tail);
        let dims = one
            .trim_start_matches('(')
            .trim_end_matches(')')
            .trim_end_matches(',');
        return Err(PyValueError::new_err(format!(
            "{name} must have shape {one} or (..., {dims}) ({what}), got shape {}",
            shape_str(&a.shape)
        )));
    }
    let mut lead = a.shape;
    lead.truncate(k - tail.len());
    Ok((lead, a.data))
}

/// `[i, j]` of row `k` of an array with leading shape `lead` (empty for no leading dims).
fn at(lead: &[usize], k: usize) -> String {
    if lead.is_empty() {
        return String::new();
    }
    let mut idx = vec![0usize; lead.len()];
    let mut rest = k;
    for (slot, &n) in idx.iter_mut().zip(lead).rev() {
        if n > 0 {
            *slot = rest % n;
            rest /= n;
        }
    }
    let idx: Vec<String> = idx.iter().map(|v| v.to_string()).collect();
    format!("[{}]", idx.join(", "))
}

/// A float64 array of shape `lead + tail` holding `data`.
fn shaped<'py>(
    py: Python<'py>,
    data: Vec<f64>,
    lead: &[usize],
    tail: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    let mut shape = lead.to_vec();
    shape.extend_from_slice(tail);
    Ok(PyArray1::from_vec(py, data).reshape(shape)?.into_any())
}

/// Applies `f` to each row of `I` values of `obj` (shape `(..., *tail)`), making rows of
/// `O` values (shape `(..., *out)`); `f`'s error text follows the row's name.
#[allow(clippy::too_many_arguments)]
fn map_rows<'py, const I: usize, const O: usize>(
    py: Python<'py>,
    obj: &Bound<'py, PyAny>,
    name: &str,
    (tail, what): (&[usize], &str),
    out: &[usize],
    f: impl Fn([f64; I]) -> Result<[f64; O], String>,
) -> PyResult<Bound<'py, PyAny>> {
    let (lead, data) = rows_of(obj, name, tail, what)?;
    let mut res = Vec::with_capacity(data.len() / I * O);
    for (k, row) in data.chunks_exact(I).enumerate() {
        let v = f(fixed(row))
            .map_err(|e| PyValueError::new_err(format!("{name}{} {e}", at(&lead, k))))?;
        res.extend_from_slice(&v);
    }
    shaped(py, res, &lead, out)
}

/// `q / |q|` of 4 finite values; `Err(|q|)` when `|q| < MIN_NORM`. Values whose squares
/// overflow (norm beyond 1e154) are divided by the largest first.
pub(crate) fn unit_quaternion(q: &[f64]) -> Result<[f64; 4], f64> {
    let mut v: [f64; 4] = fixed(q);
    let norm = |v: &[f64; 4]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut n = norm(&v);
    if n.is_infinite() {
        let m = v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        v.iter_mut().for_each(|x| *x /= m);
        n = norm(&v);
    }
    if n.is_nan() || n < MIN_NORM {
        return Err(n);
    }
    v.iter_mut().for_each(|x| *x /= n);
    Ok(v)
}

/// The unit quaternion of `q`, or the error text of a (near) zero one.
fn unit(q: [f64; 4]) -> Result<Quaternion, String> {
    unit_quaternion(&q)
        .map(Quaternion::from_array)
        .map_err(|n| format!("has norm {n:e}: a quaternion must be nonzero (norm >= {MIN_NORM:e})"))
}

/// `q` in the hemisphere `w ≥ 0` (the rotation angle `2 atan2(|v|, w)` in `[0, π]`).
fn upper(q: Quaternion) -> Quaternion {
    if q.w < 0.0 {
        -q
    } else {
        q
    }
}

/// quaternions_from_matrices(R) -> Q
///
/// Unit quaternions (..., 4) w, x, y, z with w >= 0 of rotation matrices R (3, 3) or
/// (..., 3, 3) (Shepperd's method). Each matrix must be a rotation to 1e-6: every entry of
/// RᵀR − I and det R − 1 within 1e-6 in magnitude, else a ValueError naming the row.
#[pyfunction]
#[pyo3(name = "quaternions_from_matrices", signature = (R))]
#[allow(non_snake_case)]
fn from_matrices<'py>(py: Python<'py>, R: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    map_rows::<9, 4>(py, R, "R", (&[3, 3], "rotation matrices"), &[4], |m| {
        let [a, b, c, d, e, f, g, h, i] = m;
        Quaternion::from_matrix([[a, b, c], [d, e, f], [g, h, i]])
            .map(|q| q.to_array())
            .map_err(|e| {
                format!(
                    "is not a rotation matrix ({e}; every entry of RᵀR − I and det R − 1 must be \
                     within 1e-6)"
                )
            })
    })
}

/// matrices_from_quaternions(Q) -> R
///
/// Rotation matrices (..., 3, 3) of quaternions Q (4,) or (..., 4) w, x, y, z (either
/// sign; normalised, so any norm >= 1e-6; a smaller one is a ValueError naming the row).
#[pyfunction]
#[pyo3(name = "matrices_from_quaternions", signature = (Q))]
#[allow(non_snake_case)]
fn to_matrices<'py>(py: Python<'py>, Q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    map_rows::<4, 9>(py, Q, "Q", (&[4], "quaternions w, x, y, z"), &[3, 3], |q| {
        let [r0, r1, r2] = unit(q)?.to_matrix();
        let mut out = [0.0; 9];
        out.iter_mut()
            .zip(r0.iter().chain(&r1).chain(&r2))
            .for_each(|(o, v)| *o = *v);
        Ok(out)
    })
}

/// quaternions_from_rotation_vectors(V) -> Q
///
/// Unit quaternions (..., 4) w, x, y, z of rotation vectors V (3,) or (..., 3) (axis times
/// angle in radians): exp(V/2), so w = cos(|V|/2) is negative past half a turn and a
/// continuous path of rotation vectors gives a continuous path of quaternions.
#[pyfunction]
#[pyo3(name = "quaternions_from_rotation_vectors", signature = (V))]
#[allow(non_snake_case)]
fn from_rotation_vectors<'py>(
    py: Python<'py>,
    V: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    map_rows::<3, 4>(py, V, "V", (&[3], "rotation vectors"), &[4], |v| {
        Ok(Quaternion::from_rotation_vector(v).to_array())
    })
}

/// rotation_vectors_from_quaternions(Q) -> V
///
/// Rotation vectors (..., 3) (axis times angle, the angle in [0, π]) of quaternions Q (4,)
/// or (..., 4) w, x, y, z (either sign, the same vector for q and −q; normalised, norm >=
/// 1e-6).
#[pyfunction]
#[pyo3(name = "rotation_vectors_from_quaternions", signature = (Q))]
#[allow(non_snake_case)]
fn to_rotation_vectors<'py>(py: Python<'py>, Q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    map_rows::<4, 3>(py, Q, "Q", (&[4], "quaternions w, x, y, z"), &[3], |q| {
        Ok(upper(unit(q)?).to_rotation_vector())
    })
}

/// quaternions_from_axis_angle(axis, angle) -> Q
///
/// Unit quaternions (..., 4) w, x, y, z of rotations by angle (radians; a scalar, or one
/// per row: shape (...)) about axis (3,) or (..., 3) (normalised; norm >= 1e-6, else a
/// ValueError naming the row): (cos(angle/2), sin(angle/2) axis/|axis|). One axis (3,)
/// with angles (...) turns about that axis by each angle.
#[pyfunction]
#[pyo3(name = "quaternions_from_axis_angle", signature = (axis, angle))]
fn from_axis_angle<'py>(
    py: Python<'py>,
    axis: &Bound<'py, PyAny>,
    angle: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let (mut lead, mut data) = rows_of(axis, "axis", &[3], "rotation axes")?;
    let a = array(angle, "angle")?;
    if lead.is_empty() && !a.shape.is_empty() {
        // one axis for every angle
        data = data.repeat(a.data.len());
        lead.clone_from(&a.shape);
    }
    if !(a.shape.is_empty() || a.shape == lead) {
        return Err(PyValueError::new_err(format!(
            "angle must be a scalar or have shape {} (one angle per axis), got shape {}",
            shape_str(&lead),
            shape_str(&a.shape)
        )));
    }
    let mut res = Vec::with_capacity(data.len() / 3 * 4);
    for (k, row) in data.chunks_exact(3).enumerate() {
        let ax: [f64; 3] = fixed(row);
        let norm = ax.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm < MIN_NORM {
            return Err(PyValueError::new_err(format!(
                "axis{} has norm {norm:e}: a rotation axis must be nonzero (norm >= {MIN_NORM:e})",
                at(&lead, k)
            )));
        }
        let th = if a.shape.is_empty() {
            a.data.first()
        } else {
            a.data.get(k)
        };
        let q = Quaternion::from_axis_angle(ax, th.copied().unwrap_or(0.0))
            .map_err(|e| PyValueError::new_err(format!("axis{}: {e}", at(&lead, k))))?;
        res.extend_from_slice(&q.to_array());
    }
    shaped(py, res, &lead, &[4])
}

/// axis_angle_from_quaternions(Q) -> (axis, angle)
///
/// Unit axes (..., 3) and angles (...) in [0, π] of quaternions Q (4,) or (..., 4) w, x,
/// y, z (either sign, the same for q and −q; normalised, norm >= 1e-6). No rotation
/// (angle 0) has the axis (1, 0, 0).
#[pyfunction]
#[pyo3(name = "axis_angle_from_quaternions", signature = (Q))]
#[allow(non_snake_case)]
fn to_axis_angle<'py>(py: Python<'py>, Q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyTuple>> {
    let (lead, data) = rows_of(Q, "Q", &[4], "quaternions w, x, y, z")?;
    let n = data.len() / 4;
    let (mut axes, mut angles) = (Vec::with_capacity(3 * n), Vec::with_capacity(n));
    for (k, row) in data.chunks_exact(4).enumerate() {
        let q = unit(fixed(row))
            .map_err(|e| PyValueError::new_err(format!("Q{} {e}", at(&lead, k))))?;
        let r = upper(q).to_rotation_vector();
        let th = r.iter().map(|v| v * v).sum::<f64>().sqrt();
        if th > 0.0 {
            axes.extend(r.iter().map(|v| v / th));
        } else {
            axes.extend_from_slice(&[1.0, 0.0, 0.0]);
        }
        angles.push(th);
    }
    PyTuple::new(
        py,
        [
            shaped(py, axes, &lead, &[3])?,
            shaped(py, angles, &lead, &[])?,
        ],
    )
}

/// Adds the conversions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(from_matrices, m)?)?;
    m.add_function(wrap_pyfunction!(to_matrices, m)?)?;
    m.add_function(wrap_pyfunction!(from_rotation_vectors, m)?)?;
    m.add_function(wrap_pyfunction!(to_rotation_vectors, m)?)?;
    m.add_function(wrap_pyfunction!(from_axis_angle, m)?)?;
    m.add_function(wrap_pyfunction!(to_axis_angle, m)?)?;
    Ok(())
}
