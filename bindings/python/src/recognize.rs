//! Movement recognition (docs/MODEL.md §8, paper section 3.3): module-level functions over
//! `dmpkit_core::recognize`. Only the translation of arguments, shapes and errors is done
//! here; fitting, features, correlations, DTW and the classifier are the core's.

use std::str::FromStr;

use dmpkit_core::recognize::{self as core, Feature, Matrix};
use dmpkit_core::Trajectory;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyList, PyString};

use crate::convert::{array, positive, samples_of, shape_str, times, type_name, Arr};
use crate::error::core_err;

/// The items of a list or tuple (`TypeError` naming `what` otherwise).
fn items<'py>(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<Vec<Bound<'py, PyAny>>> {
    crate::convert::items(obj).ok_or_else(|| PyTypeError::new_err(what.to_string()))
}

/// Number of DOFs of a position array: `(P,)` is one DOF, `(P, D)` is `D`.
fn dofs(y: &Arr) -> Option<usize> {
    match y.shape.as_slice() {
        [_] => Some(1),
        [_, d] => Some(*d),
        _ => None,
    }
}

/// Demonstration `i` (0-based) of `features`: `T` of shape `(P,)`, `Y` of shape `(P, D)`
/// (or `(P,)` when `D = 1`); `d` is the DOF count of the first one (`None` for it).
#[allow(non_snake_case)]
fn demo(item: &Bound<'_, PyAny>, i: usize, d: Option<usize>) -> PyResult<Trajectory> {
    let k = i + 1;
    let pair = items(
        item,
        &format!(
            "demonstration {k} must be a (T, Y) pair, got {}",
            type_name(item)
        ),
    )?;
    let [T, Y] = pair.as_slice() else {
        return Err(PyTypeError::new_err(format!(
            "demonstration {k} must be a (T, Y) pair, got {} items",
            pair.len()
        )));
    };
    let t = array(T, &format!("demonstration {k}: T"))?;
    let y = array(Y, &format!("demonstration {k}: Y"))?;
    let t = times(t, &format!("demonstration {k}: T"))?;
    let p = t.len();
    let want = d.or(dofs(&y)).unwrap_or(0);
    if !samples_of(&y.shape, p, want) || want == 0 {
        let why = match d {
            Some(d) => format!(
                " (demonstration 1 has {d} DOF{})",
                if d == 1 { "" } else { "s" }
            ),
            None if want == 0 && y.shape.len() == 2 => " (at least one DOF)".to_string(),
            None => String::new(),
        };
        let want = if want == 0 {
            "D".to_string()
        } else {
            want.to_string()
        };
        return Err(PyValueError::new_err(format!(
            "demonstration {k}: Y must have shape ({p}, {want}) to match T of shape ({p},){why}, \
             got shape {}",
            shape_str(&y.shape)
        )));
    }
    // sample count and increasing times are checked by the core (naming the demonstration)
    Ok(Trajectory {
        names: (1..=want).map(|j| format!("y{j}")).collect(),
        t,
        y: y.data,
        yd: None,
        ydd: None,
    })
}

fn parse_feature(s: &str) -> PyResult<Feature> {
    Feature::from_str(&s.to_ascii_lowercase()).map_err(|_| {
        PyValueError::new_err(format!(
            "feature must be 'forcing', 'weights' or 'gated', got {s:?}"
        ))
    })
}

/// features(demos, n_basis=20, feature="forcing", *, alpha_z=25.0) -> ndarray (M, F)
///
/// Fits one discrete DMP per demonstration (the core's recognition fit: default gains,
/// dt = 0.001, a DOF that ends where it starts scaled by its amplitude, eq. 2.19) and
/// returns one feature vector per row, in the order of `demos`.
///
/// demos: a list of (T, Y) pairs, T of shape (P,) and Y of shape (P, D) (or (P,) for one
/// DOF), the same D for all. feature: "forcing" (the forcing term at the kernel centres
/// but the last, divided per DOF by the DOF's position range: invariant to scaling each
/// axis and to the speed; F = D·(n_basis − 1)), "weights" (the paper's raw weights,
/// F = D·n_basis) or "gated" (the weights times the phase at their centre,
/// F = D·n_basis). Each row is DOF-major: the values of DOF 1, then DOF 2, …
#[pyfunction]
#[pyo3(signature = (demos, n_basis=None, feature="forcing", *, alpha_z=25.0))]
#[pyo3(text_signature = "(demos, n_basis=20, feature=\"forcing\", *, alpha_z=25.0)")]
fn features<'py>(
    py: Python<'py>,
    demos: &Bound<'py, PyAny>,
    n_basis: Option<&Bound<'py, PyAny>>,
    feature: &str,
    alpha_z: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let n = crate::basis_arg(n_basis)?;
    let feature = parse_feature(feature)?;
    let mut o = dmpkit_core::recognize::recognition_options(n);
    o.alpha_z = positive("alpha_z", alpha_z)?;
    // the per-kernel statistics are not part of any feature
    o.stats = false;
    let list = items(
        demos,
        &format!(
            "demos must be a list of (T, Y) pairs, got {}",
            type_name(demos)
        ),
    )?;
    let mut trajs: Vec<Trajectory> = Vec::with_capacity(list.len());
    for (i, item) in list.iter().enumerate() {
        let d = trajs.first().map(Trajectory::dims);
        trajs.push(demo(item, i, d)?);
    }
    if trajs.is_empty() {
        return Err(PyValueError::new_err(
            "demos is empty: give at least one (T, Y) demonstration",
        ));
    }
    let rows = py
        .detach(|| core::features(&trajs, &o, feature))
        .map_err(core_err)?;
    let m = rows.len();
    let f = rows.first().map_or(0, Vec::len);
    let flat: Vec<f64> = rows.into_iter().flatten().collect();
    PyArray1::from_vec(py, flat).reshape([m, f])
}

/// A 1-D feature vector.
fn feature_vector(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let a = array(obj, name)?;
    if a.shape.len() != 1 {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape (F,) (one feature vector), got shape {}",
            shape_str(&a.shape)
        )));
    }
    Ok(a.data)
}

/// correlation(a, b) -> float
///
/// The paper's similarity of two feature vectors, a·b / (|a| |b|), in [−1, 1]; 0 when
/// either vector is zero. a and b must have the same shape (F,).
#[pyfunction]
fn correlation(a: &Bound<'_, PyAny>, b: &Bound<'_, PyAny>) -> PyResult<f64> {
    let x = feature_vector(a, "a")?;
    let y = feature_vector(b, "b")?;
    if x.len() != y.len() {
        return Err(PyValueError::new_err(format!(
            "a and b must have the same length, got ({},) and ({},)",
            x.len(),
            y.len()
        )));
    }
    Ok(core::correlation(&x, &y))
}

/// The rows of a 2-D array.
fn rows(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<Vec<f64>>> {
    let a = array(obj, name)?;
    let [m, f] = a.shape.as_slice() else {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape (M, F) (one feature vector per row), got shape {}",
            shape_str(&a.shape)
        )));
    };
    let (m, f) = (*m, *f);
    if f == 0 {
        return Ok(vec![Vec::new(); m]);
    }
    Ok(a.data.chunks_exact(f).map(<[f64]>::to_vec).collect())
}

/// similarity(F) -> ndarray (M, M)
///
/// The correlation of every pair of rows of F (M feature vectors, shape (M, F)), as in
/// the paper's Figure 13: symmetric, 1 on the diagonal (0 for a zero row).
#[pyfunction]
#[pyo3(name = "similarity")]
#[allow(non_snake_case)]
fn similarity<'py>(py: Python<'py>, F: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let rows = rows(F, "F")?;
    let m = py.detach(|| core::similarity_matrix(&rows));
    PyArray1::from_vec(py, m.values).reshape([m.n, m.n])
}

/// A position sequence: shape `(P, D)` or `(P,)` (one DOF), at least one sample.
fn sequence(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<(Vec<f64>, usize)> {
    let a = array(obj, name)?;
    let (p, d) = match a.shape.as_slice() {
        [p] => (*p, 1),
        [p, d] => (*p, *d),
        _ => {
            return Err(PyValueError::new_err(format!(
                "{name} must have shape (P, D) (one position per row) or (P,), got shape {}",
                shape_str(&a.shape)
            )))
        }
    };
    if p == 0 || d == 0 {
        return Err(PyValueError::new_err(format!(
            "{name} must have at least one sample and one DOF, got shape {}",
            shape_str(&a.shape)
        )));
    }
    Ok((a.data, d))
}

/// A band half-width in samples: None, or an int >= 0.
fn band_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    let Some(obj) = crate::convert::given(obj) else {
        return Ok(None);
    };
    if obj.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(
            "band must be an int (samples) or None, got bool",
        ));
    }
    let v: i64 = match obj.extract::<i64>() {
        Ok(v) => v,
        Err(e) if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(obj.py()) => {
            if obj.gt(0)? {
                i64::MAX
            } else {
                -1
            }
        }
        Err(_) => {
            return Err(PyTypeError::new_err(format!(
                "band must be an int (samples) or None, got {}",
                type_name(obj)
            )))
        }
    };
    if v < 0 {
        return Err(PyValueError::new_err(format!(
            "band must be >= 0 (a half-width in samples) or None, got {obj}"
        )));
    }
    Ok(Some(usize::try_from(v).unwrap_or(usize::MAX)))
}

/// dtw(Y1, Y2, band=None) -> float
///
/// Dynamic time warping distance (Sakoe & Chiba 1978) between two position sequences of
/// shape (P1, D) and (P2, D) (or (P,) for one DOF): Euclidean local cost, steps (1,0),
/// (0,1), (1,1) of weight 1, the accumulated cost (not divided by the path length).
/// band: Sakoe–Chiba half-width in samples (None = no band); it is widened to |P1 − P2|
/// so that the end stays reachable. Subsample long recordings first (e.g. Y[::10]): the
/// cost is O(P1·P2).
#[pyfunction]
#[pyo3(signature = (Y1, Y2, band=None))]
#[allow(non_snake_case)]
fn dtw(
    py: Python<'_>,
    Y1: &Bound<'_, PyAny>,
    Y2: &Bound<'_, PyAny>,
    band: Option<&Bound<'_, PyAny>>,
) -> PyResult<f64> {
    let (a, d1) = sequence(Y1, "Y1")?;
    let (b, d2) = sequence(Y2, "Y2")?;
    if d1 != d2 {
        return Err(PyValueError::new_err(format!(
            "Y1 and Y2 must have the same number of DOFs (columns), got {d1} and {d2}"
        )));
    }
    let band = band_arg(band)?;
    Ok(py.detach(|| core::dtw(&a, &b, d1, band)))
}

/// dtw_matrix(sequences, band=None) -> ndarray (M, M)
///
/// Pairwise DTW distances (as dtw) of a list of position sequences, each of shape (P, D)
/// (or (P,) for one DOF), the same D for all: symmetric, zero diagonal, computed on all
/// cores without the GIL. band: Sakoe–Chiba half-width in samples for every pair (None =
/// no band), widened per pair to |P1 − P2|. Pass the result to
/// leave_one_out(D, labels, higher_is_better=False).
#[pyfunction]
#[pyo3(signature = (sequences, band=None))]
fn dtw_matrix<'py>(
    py: Python<'py>,
    sequences: &Bound<'py, PyAny>,
    band: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let list = items(
        sequences,
        &format!(
            "sequences must be a list of position arrays, got {}",
            type_name(sequences)
        ),
    )?;
    let mut seqs = Vec::with_capacity(list.len());
    let mut dims = None;
    for (i, obj) in list.iter().enumerate() {
        let (y, d) = sequence(obj, &format!("sequences[{i}]"))?;
        match dims {
            Some(d0) if d0 != d => {
                return Err(PyValueError::new_err(format!(
                    "sequences[{i}] has {d} DOFs (columns), sequences[0] has {d0}"
                )))
            }
            _ => dims = Some(d),
        }
        seqs.push(y);
    }
    let band = band_arg(band)?;
    let m = py.detach(|| core::dtw_pairs(&seqs, dims.unwrap_or(1), |_, _| band));
    PyArray1::from_vec(py, m.values).reshape([m.n, m.n])
}

/// Class indices of `labels` (in order of first appearance) and the distinct labels.
fn label_indices<'py>(
    py: Python<'py>,
    labels: &Bound<'py, PyAny>,
) -> PyResult<(Vec<usize>, Vec<Bound<'py, PyAny>>)> {
    if labels.is_instance_of::<PyString>() || labels.is_instance_of::<PyBytes>() {
        return Err(PyTypeError::new_err(
            "labels must be a sequence with one label per instance, got a string",
        ));
    }
    let iter = labels.try_iter().map_err(|_| {
        PyTypeError::new_err(format!(
            "labels must be a sequence with one label per instance, got {}",
            type_name(labels)
        ))
    })?;
    let index = PyDict::new(py);
    let mut classes = Vec::new();
    let mut out = Vec::new();
    for (i, label) in iter.enumerate() {
        let label = label?;
        let found = index.get_item(&label).map_err(|e| {
            PyTypeError::new_err(format!(
                "labels[{i}] must be hashable (e.g. an int or a str), got {}: {}",
                type_name(&label),
                e.value(py)
            ))
        })?;
        let c = match found {
            Some(c) => c.extract::<usize>()?,
            None => {
                index.set_item(&label, classes.len())?;
                classes.push(label);
                classes.len() - 1
            }
        };
        out.push(c);
    }
    Ok((out, classes))
}

/// leave_one_out(S, labels, *, higher_is_better=True) -> (accuracy, predicted, neighbours)
///
/// Leave-one-out 1-nearest-neighbour classification on a square score matrix S of shape
/// (M, M): each instance gets the label of the other instance with the highest score
/// (correlations, e.g. similarity(features(...))) or, with higher_is_better=False, the
/// lowest (distances, e.g. DTW); ties go to the lower index. labels: one hashable label
/// per instance (ints, strings, …), M >= 2. Returns the fraction classified right, the
/// predicted label of each instance (a list of the given label objects) and the index of
/// each instance's nearest neighbour (ndarray of int64).
#[pyfunction]
#[pyo3(signature = (S, labels, *, higher_is_better=true))]
#[allow(non_snake_case)]
fn leave_one_out<'py>(
    py: Python<'py>,
    S: &Bound<'py, PyAny>,
    labels: &Bound<'py, PyAny>,
    higher_is_better: bool,
) -> PyResult<(f64, Bound<'py, PyList>, Bound<'py, PyArray1<i64>>)> {
    let s = array(S, "S")?;
    let n = match s.shape.as_slice() {
        [r, c] if r == c => *r,
        _ => {
            return Err(PyValueError::new_err(format!(
                "S must be a square score matrix of shape (M, M), got shape {}",
                shape_str(&s.shape)
            )))
        }
    };
    let (idx, classes) = label_indices(py, labels)?;
    if idx.len() != n {
        return Err(PyValueError::new_err(format!(
            "labels must have one label per row of S: S has {n} rows, got {} labels",
            idx.len()
        )));
    }
    let m = Matrix { n, values: s.data };
    let r = py
        .detach(|| core::leave_one_out(&m, &idx, higher_is_better))
        .map_err(core_err)?;
    let predicted = PyList::empty(py);
    for c in &r.predicted {
        let label = classes
            .get(*c)
            .ok_or_else(|| PyValueError::new_err("predicted class out of range"))?;
        predicted.append(label)?;
    }
    let neighbours: Vec<i64> = r
        .neighbours
        .iter()
        .map(|&j| i64::try_from(j).unwrap_or(i64::MAX))
        .collect();
    Ok((r.accuracy, predicted, PyArray1::from_vec(py, neighbours)))
}

/// Adds the recognition functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(features, m)?)?;
    m.add_function(wrap_pyfunction!(correlation, m)?)?;
    m.add_function(wrap_pyfunction!(similarity, m)?)?;
    m.add_function(wrap_pyfunction!(dtw, m)?)?;
    m.add_function(wrap_pyfunction!(dtw_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(leave_one_out, m)?)?;
    Ok(())
}
