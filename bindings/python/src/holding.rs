//! Holding (paper eqs. 3.8–3.11) for both DMP classes: the `Holding` class holds the
//! core's `Holding` coupling term (gains and the filtered tracking error), and
//! `step(holding=..., y_actual=...)` runs the core's coupled step with it. Only arguments
//! and errors are translated here; the coupling term is the core's.

use dmpkit_core::coupling::{AdaptiveFrequency, Context, CouplingTerm, Holding, ObstacleAvoidance};
use dmpkit_core::{Basis, CanonicalSystem, Dmp, State};
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::convert::{count, non_negative, positive, reduce_tuple, vector};
use crate::MAX_DIMS;

/// Disturbance rejection while the robot is held (Ijspeert et al. 2013, eqs. 3.8–3.11).
///
/// Holding(n_dims, alpha_e=5.0, k_t=1000.0, k_c=10000.0)
///
/// Pass it with the measured position to every step:
/// dmp.step(holding=h, y_actual=y_measured). The filtered tracking error
/// e' = alpha_e (y_actual − y − e) feeds back as C_t = k_t e (the DMP is pulled towards
/// where the robot is) and slows the DMP, tau → tau (1 + k_c |e|²): while the robot is held,
/// the movement waits instead of running away, and resumes when it is released.
/// The defaults are the paper's gains. Mutable (it keeps e between steps); picklable.
#[pyclass(module = "dmpkit", name = "Holding")]
pub struct PyHolding {
    term: Holding,
}

impl PyHolding {
    /// The core's term for one step of a `dims`-DOF DMP, measuring `y_actual`.
    pub(crate) fn for_step(
        &mut self,
        dims: usize,
        y_actual: &Bound<'_, PyAny>,
    ) -> PyResult<&mut Holding> {
        if self.term.e.len() != dims {
            return Err(PyValueError::new_err(format!(
                "holding: made for {} DOFs (Holding(n_dims={})) but this DMP has {dims}",
                self.term.e.len(),
                self.term.e.len()
            )));
        }
        let ya = vector(y_actual, "y_actual", dims)?;
        self.term.actual = ya;
        Ok(&mut self.term)
    }
}

#[pymethods]
impl PyHolding {
    #[new]
    #[pyo3(signature = (n_dims, alpha_e=5.0, k_t=1000.0, k_c=10000.0))]
    fn new(n_dims: &Bound<'_, PyAny>, alpha_e: f64, k_t: f64, k_c: f64) -> PyResult<Self> {
        let d = count(n_dims, "n_dims", MAX_DIMS)?;
        let mut term = Holding::new(&vec![0.0; d]);
        term.alpha_e = positive("alpha_e", alpha_e)?;
        term.k_t = non_negative("k_t", k_t)?;
        term.k_c = non_negative("k_c", k_c)?;
        Ok(PyHolding { term })
    }

    /// The filtered tracking error e, a float64 array of shape (n_dims,) (a copy).
    #[getter]
    fn error<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.term.e)
    }

    /// The factor 1 + k_c |e|² by which the next step slows the DMP (eq. 3.11).
    #[getter]
    fn tau_factor(&self) -> f64 {
        1.0 + self.term.k_c * self.term.e.iter().map(|e| e * e).sum::<f64>()
    }

    /// Filter rate alpha_e (paper: 5).
    #[getter]
    fn alpha_e(&self) -> f64 {
        self.term.alpha_e
    }

    /// Feedback gain k_t of C_t = k_t e (paper: 1000).
    #[getter]
    fn k_t(&self) -> f64 {
        self.term.k_t
    }

    /// Slow-down gain k_c of tau (1 + k_c |e|²) (paper: 10000).
    #[getter]
    fn k_c(&self) -> f64 {
        self.term.k_c
    }

    /// Number of DOFs.
    #[getter]
    fn n_dims(&self) -> usize {
        self.term.e.len()
    }

    /// reset() -> None: sets the error back to zero (a new movement).
    fn reset(&mut self) {
        self.term.e.iter_mut().for_each(|e| *e = 0.0);
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let t = &self.term;
        let args = (t.e.len(), t.alpha_e, t.k_t, t.k_c)
            .into_pyobject(py)?
            .into_any();
        let state = PyArray1::from_slice(py, &t.e).into_any();
        reduce_tuple::<Self>(py, args, Some(state))
    }

    fn __setstate__(&mut self, state: &Bound<'_, PyAny>) -> PyResult<()> {
        let e = vector(state, "Holding state", self.term.e.len())?;
        self.term.e = e;
        Ok(())
    }

    fn __repr__(&self) -> String {
        let t = &self.term;
        format!(
            "Holding(n_dims={}, alpha_e={:?}, k_t={:?}, k_c={:?})",
            t.e.len(),
            t.alpha_e,
            t.k_t,
            t.k_c
        )
    }
}

/// `step()`'s own `coupling_t` and `coupling_c`, added to the coupling terms'.
struct Given<'a> {
    ct: &'a [f64],
    cc: f64,
}

impl CouplingTerm for Given<'_> {
    fn coupling(&mut self, _cx: &Context<'_>, ct: &mut [f64]) -> f64 {
        for (c, v) in ct.iter_mut().zip(self.ct) {
            *c += v;
        }
        self.cc
    }
}

/// The coupling terms of one `step()` besides its own `C_t`, `C_c`.
#[derive(Default)]
pub(crate) struct Terms<'a> {
    pub avoid: Option<&'a mut ObstacleAvoidance>,
    pub hold: Option<&'a mut Holding>,
    pub lock: Option<&'a mut AdaptiveFrequency>,
}

impl Terms<'_> {
    /// Which terms are present (for [`hint`], taken before the step consumes them).
    pub(crate) fn present(&self) -> [bool; 3] {
        [
            self.avoid.is_some(),
            self.hold.is_some(),
            self.lock.is_some(),
        ]
    }
}

/// What to look at when a step with the `present` terms overflows (built only then).
pub(crate) fn hint(present: [bool; 3]) -> String {
    let names = [
        "the obstacles' gamma / beta",
        "the holding gains",
        "the frequency gains",
    ];
    let what: Vec<&str> = names
        .into_iter()
        .zip(present)
        .filter_map(|(w, on)| on.then_some(w))
        .collect();
    if what.is_empty() {
        " (reset() to start over)".to_string()
    } else {
        format!(" (or {}; reset() to start over)", what.join(", "))
    }
}

/// A term that adds nothing (fills the unused places of `step_terms`' fixed list).
struct Null;

impl CouplingTerm for Null {
    fn coupling(&mut self, _cx: &Context<'_>, _ct: &mut [f64]) -> f64 {
        0.0
    }
}

/// One step of the core with the given `C_t`, `C_c` and the present terms (the core's
/// coupled step: every term's `C_t`, `C_c` and `τ` factor from the state before the step);
/// the plain step when there are none.
pub(crate) fn step_terms<C: CanonicalSystem, B: Basis>(
    dmp: &Dmp<C, B>,
    st: &mut State,
    dt: f64,
    (ct, cc): (&[f64], f64),
    terms: Terms<'_>,
) -> dmpkit_core::Result<()> {
    if terms.avoid.is_none() && terms.hold.is_none() && terms.lock.is_none() {
        return dmp.step(st, dt, &dmpkit_core::Coupling { ct, cc });
    }
    let mut given = Given { ct, cc };
    let present: [Option<&mut dyn CouplingTerm>; 4] = [
        terms.avoid.map(|a| a as &mut dyn CouplingTerm),
        terms.hold.map(|h| h as &mut dyn CouplingTerm),
        terms.lock.map(|l| l as &mut dyn CouplingTerm),
        (!ct.is_empty() || cc != 0.0).then_some(&mut given as &mut dyn CouplingTerm),
    ];
    // the present ones first, in this order, without allocating
    let (mut z0, mut z1, mut z2, mut z3) = (Null, Null, Null, Null);
    let mut list: [&mut dyn CouplingTerm; 4] = [&mut z0, &mut z1, &mut z2, &mut z3];
    let mut n = 0;
    for (slot, t) in list.iter_mut().zip(present.into_iter().flatten()) {
        *slot = t;
        n += 1;
    }
    dmp.step_coupled(st, dt, list.get_mut(..n).unwrap_or_default())
}
