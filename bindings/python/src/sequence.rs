//! Sequences of discrete DMPs without stops (docs/MODEL.md §13) and discrete DMPs that end
//! in motion (moving goal, docs/MODEL.md §12) for the Python module: the `Sequence` class
//! holds the core's `Sequence`, and `DiscreteDMP.configure(goal_yd=...)` makes open_loop()
//! run the core's `Dmp::rollout_moving_goal`. Only arguments and errors are translated
//! here; the dynamics are the core's.

use dmpkit_core::{Basis, CanonicalSystem, Dmp, RolloutOptions, Trajectory};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::convert::{given, matrix, positive_or_none};
use crate::error::core_err;
use crate::{setting, FilterArg, Live, PyDiscrete};

/// Item `k` of a `dmps` list, which must be a DiscreteDMP.
pub(crate) fn dmp_item<'py>(it: &Bound<'py, PyAny>, k: usize) -> PyResult<PyRef<'py, PyDiscrete>> {
    let p = it.cast::<PyDiscrete>().map_err(|_| {
        PyTypeError::new_err(format!(
            "dmps[{k}] must be a DiscreteDMP, got {}",
            it.get_type()
        ))
    })?;
    Ok(p.borrow())
}

/// configure()'s `goal_yd`: not given = unchanged, None or all zeros = the ordinary DMP
/// (no moving goal), else one final velocity per DOF.
pub(crate) fn goal_velocity_arg<C: CanonicalSystem, B: Basis>(
    live: &mut Live<C, B>,
    arg: FilterArg<'_, '_>,
    d: usize,
) -> PyResult<()> {
    let Some(v) = crate::keyword(arg, |v| setting(v, "goal_yd", d))? else {
        return Ok(());
    };
    live.goal_yd = v.filter(|v| v.iter().any(|x| *x != 0.0));
    Ok(())
}

/// The error of open_loop() when a goal velocity meets obstacles or limits: the core's
/// coupled and limited rollouts have no moving goal.
pub(crate) fn goal_velocity_conflict() -> PyErr {
    PyValueError::new_err(
        "goal_yd (a moving goal, docs/MODEL.md §12) cannot be combined with obstacles, \
         max_velocity or max_acceleration in open_loop(): configure(goal_yd=None) first",
    )
}

/// open_loop() with a goal velocity `gd` (eq. 12.1): the core's moving-goal rollout, from
/// the start velocity the ordinary open_loop() would start with.
pub(crate) fn rollout_moving_goal<C: CanonicalSystem, B: Basis>(
    dmp: &Dmp<C, B>,
    o: &RolloutOptions,
    gd: &[f64],
) -> dmpkit_core::Result<Trajectory> {
    if o.start_velocity.is_some() {
        return dmp.rollout_moving_goal(o, gd);
    }
    // the learned start velocity scaled with the movement, as Dmp::rollout starts with
    // (rollout_moving_goal alone would take the learned one unscaled)
    let mut st = dmp.start();
    dmp.start_at(&mut st, o)?;
    let o = RolloutOptions {
        start_velocity: Some(st.yd),
        ..o.clone()
    };
    dmp.rollout_moving_goal(&o, gd)
}

/// Sequence(dmps, goals=None)
///
/// Discrete primitives run one after another without stopping (docs/MODEL.md §13):
/// segment i starts from the position and velocity segment i − 1 reached and passes its
/// goal at t = its tau with a via velocity (the moving goal of eq. 12.1; the via velocity
/// is the chord from the previous goal to the next over the two segments' durations);
/// the last segment runs 1.5 tau and ends at rest at its goal.
///
/// dmps: a non-empty list of learned DiscreteDMP objects with the same n_dims; each
/// segment takes a copy of its learned model with its configured goal_y and tau (later
/// changes to the DiscreteDMP objects do not reach the sequence). The sequence starts at
/// rest at the first one's configured start_y; the others' start_y, and every segment's
/// amplitude, start_yd and goal_yd, do not apply (each segment starts from the state its
/// predecessor reached, and its final velocity is the via velocity). goals: None, or one
/// entry per segment, each None (that segment's configured goal) or one value per DOF.
///
/// open_loop() runs the whole sequence; reset() and step() run it one step at a time
/// (equal to open_loop() to 1e-12).
#[pyclass(module = "dmpkit", name = "Sequence")]
pub struct PySequence {
    seq: dmpkit_core::Sequence,
    start: Vec<f64>,
    /// The running state of step() (made by reset()).
    state: Option<dmpkit_core::SequenceState>,
}

#[pymethods]
impl PySequence {
    #[new]
    #[pyo3(signature = (dmps, goals=None))]
    fn new(dmps: &Bound<'_, PyAny>, goals: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let items: Vec<Bound<'_, PyAny>> = dmps
            .try_iter()
            .map_err(|_| PyTypeError::new_err("dmps must be a list of DiscreteDMP"))?
            .collect::<PyResult<_>>()?;
        if items.is_empty() {
            return Err(PyValueError::new_err(
                "dmps is empty: a Sequence needs at least one DiscreteDMP",
            ));
        }
        let mut models = Vec::with_capacity(items.len());
        let mut configured = Vec::with_capacity(items.len());
        let mut start = Vec::new();
        for (k, it) in items.iter().enumerate() {
            let p = dmp_item(it, k)?;
            let live = p.live.as_ref().ok_or_else(|| {
                PyValueError::new_err(format!(
                    "dmps[{k}] has not learned anything yet: call its imitate(T, Y) \
                         first (or load a model with DiscreteDMP.from_json)"
                ))
            })?;
            let live = live.world_discrete(&format!("dmps[{k}]: a Sequence"))?;
            let n = live.dims();
            if let Some(first) = models.first().map(|m: &dmpkit_core::DiscreteDmp| m.dims()) {
                if n != first {
                    return Err(PyValueError::new_err(format!(
                        "dmps[{k}] has n_dims={n}, dmps[0] has n_dims={first}: the \
                         primitives of a sequence share their DOFs"
                    )));
                }
            } else {
                start.clone_from(&live.start);
            }
            let mut m = live.dmp.clone();
            m.set_tau(live.tau).map_err(core_err)?;
            models.push(m);
            configured.push(live.goal.clone());
        }
        let n = models.len();
        let d = start.len();
        let mut seq = dmpkit_core::Sequence::new(models).map_err(core_err)?;
        let given: Option<Vec<Bound<'_, PyAny>>> = given(goals)
            .map(|g| {
                g.try_iter()
                    .map_err(|_| PyTypeError::new_err("goals must be a list (one per segment)"))?
                    .collect::<PyResult<_>>()
            })
            .transpose()?;
        if let Some(g) = &given {
            if g.len() != n {
                return Err(PyValueError::new_err(format!(
                    "goals has {} entries for {n} segments: one per DiscreteDMP (None: its \
                     configured goal)",
                    g.len()
                )));
            }
        }
        for (i, goal) in configured.iter().enumerate() {
            let goal = match given.as_ref().and_then(|g| g.get(i)) {
                Some(v) if !v.is_none() => setting(v, &format!("goals[{i}]"), d)?,
                _ => goal.clone(),
            };
            seq.set_goal(i, &goal).map_err(core_err)?;
        }
        Ok(PySequence {
            seq,
            start,
            state: None,
        })
    }

    /// open_loop(dt=None, derivatives=False, *, stops=False) -> (T, Y) or (T, Y, YD, YDD)
    ///
    /// Runs the whole sequence (docs/MODEL.md §13) every dt seconds (default: the first
    /// DiscreteDMP's dt) from rest at the first one's start_y: segment i for its tau
    /// (whole steps, so each junction is a sample), the last for 1.5 tau. Y, YD, YDD have
    /// shape (P, n_dims); a junction sample holds the state handed over (its YDD: the new
    /// segment's). stops=True: each primitive runs 1.5 tau from rest instead (for
    /// comparison).
    #[pyo3(signature = (dt=None, derivatives=false, *, stops=false))]
    fn open_loop<'py>(
        &self,
        py: Python<'py>,
        dt: Option<f64>,
        derivatives: bool,
        stops: bool,
    ) -> PyResult<Bound<'py, PyTuple>> {
        positive_or_none("dt", dt)?;
        let (seq, start) = (&self.seq, &self.start[..]);
        let tr = py
            .detach(|| {
                if stops {
                    seq.rollout_with_stops(Some(start), dt)
                } else {
                    seq.rollout(Some(start), dt)
                }
            })
            .map_err(core_err)?;
        crate::trajectory_tuple(py, tr, derivatives)
    }

    /// reset(dt=None, *, stops=False)
    ///
    /// Puts the running state of step() at the start of the sequence (as open_loop()
    /// with the same dt and stops starts): segment 0, at rest at start_y, t = 0.
    #[pyo3(signature = (dt=None, *, stops=false))]
    fn reset(&mut self, dt: Option<f64>, stops: bool) -> PyResult<()> {
        positive_or_none("dt", dt)?;
        let st = if stops {
            self.seq.start_with_stops(Some(&self.start), dt)
        } else {
            self.seq.start(Some(&self.start), dt)
        };
        self.state = Some(st.map_err(core_err)?);
        Ok(())
    }

    /// step() -> (y, yd, ydd)
    ///
    /// Advances the running state by one step of reset()'s dt (reset() first if it was
    /// never called): the current segment steps, and when it has run its steps the next
    /// one takes over its position and velocity, as open_loop() does. After the last
    /// segment's steps (finished) the last primitive keeps running at its goal. Returns
    /// position, velocity and acceleration after the step, shape (n_dims,).
    fn step<'py>(&mut self, py: Python<'py>) -> PyResult<crate::StepOut<'py>> {
        if self.state.is_none() {
            self.reset(None, false)?;
        }
        let st = self
            .state
            .as_mut()
            .ok_or_else(|| PyValueError::new_err("no running state: call reset()"))?;
        self.seq.step(st).map_err(core_err)?;
        Ok((
            PyArray1::from_slice(py, st.y()),
            PyArray1::from_slice(py, st.yd()),
            PyArray1::from_slice(py, st.ydd()),
        ))
    }

    /// The time of the running state since the start of the sequence, s (0 before reset()).
    #[getter]
    fn t(&self) -> f64 {
        self.state
            .as_ref()
            .map_or(0.0, dmpkit_core::SequenceState::t)
    }

    /// The index of the segment step() runs (0 before reset()).
    #[getter]
    fn segment(&self) -> usize {
        self.state
            .as_ref()
            .map_or(0, dmpkit_core::SequenceState::index)
    }

    /// Whether step() has run as many steps as open_loop() has samples after the first.
    #[getter]
    fn finished(&self) -> bool {
        self.state
            .as_ref()
            .is_some_and(dmpkit_core::SequenceState::finished)
    }

    /// Number of segments.
    #[getter]
    fn n_segments(&self) -> usize {
        self.seq.len()
    }

    /// Number of DOFs.
    #[getter]
    fn n_dims(&self) -> usize {
        self.seq.dims()
    }

    /// The start, shape (n_dims,): the first DiscreteDMP's configured start_y.
    #[getter]
    fn start_y<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.start)
    }

    /// The segments' goals, shape (n_segments, n_dims).
    #[getter]
    fn goals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows: Vec<f64> = (0..self.seq.len())
            .filter_map(|i| self.seq.goal(i))
            .flatten()
            .copied()
            .collect();
        matrix(py, rows, [self.seq.len(), self.seq.dims()])
    }

    /// The velocity with which each segment passes its goal, shape (n_segments, n_dims)
    /// (docs/MODEL.md §13: the Catmull–Rom tangent through the goals; zeros for the last).
    #[getter]
    fn via_velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let v: Vec<f64> = self
            .seq
            .via_velocities(&self.start)
            .into_iter()
            .flatten()
            .collect();
        matrix(py, v, [self.seq.len(), self.seq.dims()])
    }

    fn __len__(&self) -> usize {
        self.seq.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Sequence(n_segments={}, n_dims={})",
            self.seq.len(),
            self.seq.dims()
        )
    }
}
