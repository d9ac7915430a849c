//! `CartesianDMP`: a Cartesian pose DMP (position + unit quaternion on one phase,
//! docs/MODEL.md §14), discrete or rhythmic, over the core's `PoseDmp`.
//!
//! One class for both kinds: the core's model file (`PoseModel`) holds either, so
//! `CartesianDMP.from_json` loads whichever the file names, and every verb has the same
//! arguments for both (the rhythmic kind's goal is the anchor). A pose is the 7-vector
//! `x, y, z, qw, qx, qy, qz` (scalar-first quaternion), as in movement_primitives.

use dmpkit_core::learn::DEFAULT_RIDGE;
use dmpkit_core::model::PoseModel;
use dmpkit_core::pose::{Orientation, PoseRolloutOptions};
use dmpkit_core::{
    Basis, CanonicalSystem, CartesianDmp, Limits, Pose, PoseDmp, PoseState, Quaternion, Regression,
    RhythmicCartesianDmp, Trajectory,
};
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::{
    array, fixed, given, item, matrix, positive, positive_or_none, reduce_tuple, shape_str,
    state_dict, sub, times, vector, vector_into,
};
use crate::error::core_err;
use crate::{basis_arg, learn_options, option_name, parse_fit, parse_scaling, Fit};

/// Smallest quaternion norm accepted (the core's `MIN_NORM`).
const MIN_NORM: f64 = dmpkit_core::quaternion::MIN_NORM;

/// The columns of a pose 7-vector.
const POSE_COLUMNS: &str = "x, y, z, qw, qx, qy, qz";

/// Runs `$e` with `$p` bound to the discrete or rhythmic pose DMP of a `PoseModel`.
macro_rules! with_pose {
    ($m:expr, $p:ident => $e:expr) => {
        match $m {
            PoseModel::Discrete($p) => $e,
            PoseModel::Rhythmic($p) => $e,
        }
    };
}

/// `q / |q|`, or a `ValueError` naming `what` when `|q| < MIN_NORM`.
fn normalised(q: &[f64], what: &str) -> PyResult<[f64; 4]> {
    crate::rotations::unit_quaternion(q).map_err(|n| {
        PyValueError::new_err(format!(
            "{what} has norm {n:e}: a quaternion must be nonzero (norm >= {MIN_NORM:e})"
        ))
    })
}

/// A quaternion argument `(w, x, y, z)`: shape (4,), finite, norm ≥ 10⁻⁶ (normalised).
fn quaternion(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; 4]> {
    let a = array(obj, name)?;
    if a.shape != [4] {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape (4,) (a quaternion w, x, y, z), got shape {}",
            shape_str(&a.shape)
        )));
    }
    normalised(&a.data, name)
}

/// A pose argument `x, y, z, qw, qx, qy, qz`: shape (7,), finite, the quaternion part
/// of norm ≥ 10⁻⁶ (normalised; either sign).
fn pose7(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Pose> {
    let a = array(obj, name)?;
    if a.shape != [7] {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape (7,) (a pose {POSE_COLUMNS}), got shape {}",
            shape_str(&a.shape)
        )));
    }
    let (p, q) = a.data.split_at(3);
    Ok(Pose {
        position: first3(p),
        orientation: Quaternion::from_array(normalised(
            q,
            &format!("{name}[3:7] (the quaternion qw, qx, qy, qz)"),
        )?),
    })
}

/// A 3-vector argument.
fn vec3(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; 3]> {
    Ok(first3(&vector(obj, name, 3)?))
}

/// `(P, w)` rows of `name`, checked against `p` samples.
fn rows(obj: &Bound<'_, PyAny>, name: &str, w: usize, p: usize, what: &str) -> PyResult<Vec<f64>> {
    let a = array(obj, name)?;
    if a.shape != [p, w] {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape ({p}, {w}) ({what} per sample of T), got shape {}",
            shape_str(&a.shape)
        )));
    }
    Ok(a.data)
}

fn not_imitated() -> PyErr {
    PyValueError::new_err("CartesianDMP has no model yet: call imitate(T, Y) or from_json first")
}

/// `ValueError` for a pose given both whole (`y`) and in parts.
fn both(whole: &str, parts: &str) -> PyErr {
    PyValueError::new_err(format!(
        "give {whole} (the pose {POSE_COLUMNS}) or {parts}, not both"
    ))
}

/// Cartesian pose DMP (docs/MODEL.md §14).
#[pyclass(module = "dmpkit", name = "CartesianDMP")]
pub struct PyCartesian {
    n_basis: usize,
    dt: f64,
    rhythmic: bool,
    alpha_z: f64,
    regression: Regression,
    scaling: Option<dmpkit_core::ForcingScale>,
    model: Option<PoseModel>,
    state: Option<PoseState>,
    /// configure()'d start, goal and τ (`None`: the learned ones).
    config: PoseRolloutOptions,
    /// Scratch for the measured values of `step` (capacity 7: no allocation there).
    buf: Vec<f64>,
}

impl PyCartesian {
    fn model(&self) -> PyResult<&PoseModel> {
        self.model.as_ref().ok_or_else(not_imitated)
    }

    fn with_model(model: PoseModel) -> PyResult<Self> {
        let rhythmic = matches!(model, PoseModel::Rhythmic(_));
        let mut s = PyCartesian {
            n_basis: model.n_basis(),
            dt: model.dt(),
            rhythmic,
            alpha_z: with_pose!(&model, p => p.dmp().transformation().alpha_z),
            regression: Fit::LeastSquares.regression(DEFAULT_RIDGE),
            scaling: None,
            model: Some(model),
            state: None,
            config: PoseRolloutOptions::default(),
            buf: Vec::with_capacity(7),
        };
        s.reset()?;
        Ok(s)
    }

    /// Loads a pose model file (`CartesianDMP.from_json`, `dmpkit.from_json`).
    pub(crate) fn load(s: &str) -> PyResult<Self> {
        if !dmpkit_core::model::is_pose_file(s) {
            if let Ok(m) = dmpkit_core::Model::from_json(s) {
                let hint = match m {
                    dmpkit_core::Model::Discrete(_) | dmpkit_core::Model::Rhythmic(_) => {
                        ": load it with dmpkit.from_json"
                    }
                    _ => "",
                };
                return Err(PyValueError::new_err(format!(
                    "the model file holds a {} model, not a Cartesian pose model (kind \
                     cartesian or cartesian_rhythmic){hint}",
                    m.kind_name()
                )));
            }
        }
        Self::with_model(PoseModel::from_json(s).map_err(core_err)?)
    }

    /// A fresh state at the configured start.
    fn start_state(&self) -> PyResult<PoseState> {
        let m = self.model()?;
        with_pose!(m, p => {
            let mut st = p.start();
            p.start_at(&mut st, &self.config).map_err(core_err)?;
            Ok(st)
        })
    }

    /// A configured pose: the whole 7-vector `y`, or the given parts over the
    /// configured (or learned) ones.
    fn pose_arg(
        base: Pose,
        y: Option<&Bound<'_, PyAny>>,
        position: Option<&Bound<'_, PyAny>>,
        orientation: Option<&Bound<'_, PyAny>>,
        names: [&str; 3],
    ) -> PyResult<Pose> {
        let (y, position, orientation) = (given(y), given(position), given(orientation));
        if let Some(y) = y {
            if position.is_some() || orientation.is_some() {
                return Err(both(names[0], &format!("{}/{}", names[1], names[2])));
            }
            return pose7(y, names[0]);
        }
        let mut p = base;
        if let Some(v) = position {
            p.position = vec3(v, names[1])?;
        }
        if let Some(v) = orientation {
            p.orientation = Quaternion::from_array(quaternion(v, names[2])?);
        }
        Ok(p)
    }

    /// The configured (or learned) start and goal poses.
    fn poses(&self) -> PyResult<(Pose, Pose)> {
        let (s, g) = self.model()?.poses();
        Ok((
            self.config.start.unwrap_or(s),
            self.config.goal.unwrap_or(g),
        ))
    }

    /// `buf` filled from a measured array of `d` values (the fast read of
    /// `convert::vector_into` for contiguous float64 arrays).
    fn read<const N: usize>(
        buf: &mut Vec<f64>,
        obj: &Bound<'_, PyAny>,
        name: &str,
    ) -> PyResult<[f64; N]> {
        vector_into(obj, name, buf, N)?;
        Ok(fixed(buf))
    }
}

fn pose_array<'py>(py: Python<'py>, p: &Pose) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, &p.to_array())
}

#[pymethods]
impl PyCartesian {
    #[new]
    #[pyo3(signature = (n_basis=None, dt=0.001, *, rhythmic=false, alpha_z=25.0,
                        regression=String::from("least_squares"), scaling=None))]
    #[pyo3(
        text_signature = "(n_basis=20, dt=0.001, *, rhythmic=False, alpha_z=25.0, regression='least_squares', scaling=None)"
    )]
    fn new(
        n_basis: Option<&Bound<'_, PyAny>>,
        dt: f64,
        rhythmic: bool,
        alpha_z: f64,
        regression: String,
        scaling: Option<String>,
    ) -> PyResult<Self> {
        let regression = parse_fit(&regression)?.regression(DEFAULT_RIDGE);
        Ok(PyCartesian {
            n_basis: basis_arg(n_basis)?,
            dt: positive("dt", dt)?,
            rhythmic,
            alpha_z: positive("alpha_z", alpha_z)?,
            regression,
            scaling: parse_scaling(scaling.as_deref())?,
            model: None,
            state: None,
            config: PoseRolloutOptions::default(),
            buf: Vec::with_capacity(7),
        })
    }

    /// imitate(T, Y) or imitate(T, P, Q)
    ///
    /// Learns from one demonstration (docs/MODEL.md §14): T (P,) strictly increasing
    /// times (s) and Y (P, 7) poses x, y, z, qw, qx, qy, qz (scalar-first quaternion), or
    /// positions P (P, 3) and quaternions Q (P, 4) w, x, y, z apart. The quaternions may
    /// have any norm > 0 and either sign (the core makes them unit and continuous). Start,
    /// goal (rhythmic: anchor = mean orientation) and tau come from the demonstration.
    /// Resets the configuration and the running state.
    #[pyo3(signature = (T, Y=None, Q=None, *, P=None))]
    #[allow(non_snake_case)]
    fn imitate(
        &mut self,
        T: &Bound<'_, PyAny>,
        Y: Option<&Bound<'_, PyAny>>,
        Q: Option<&Bound<'_, PyAny>>,
        P: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let t = times(array(T, "T")?, "T")?;
        let n = t.len();
        let (y, q_name): (Vec<f64>, fn(usize) -> String) = match (given(Y), given(Q), given(P)) {
            (Some(_), _, Some(_)) => {
                return Err(PyValueError::new_err(
                    "give Y (P, 7) poses, or P (P, 3) positions with Q (P, 4) quaternions, \
                     not Y and P",
                ))
            }
            (Some(y), None, None) => (
                rows(y, "Y", 7, n, &format!("a pose {POSE_COLUMNS}"))?,
                (|k| format!("Y[{k}, 3:7] (the quaternion qw, qx, qy, qz)")) as fn(usize) -> String,
            ),
            (p, Some(q), p2) => {
                let Some(p) = p.or(p2) else {
                    return Err(PyValueError::new_err(
                        "imitate(T, P, Q) needs the positions P (P, 3) with Q",
                    ));
                };
                let pos = rows(p, "P", 3, n, "a position x, y, z")?;
                let quat = rows(q, "Q", 4, n, "a quaternion w, x, y, z")?;
                let mut y = Vec::with_capacity(7 * n);
                for (p, q) in pos.chunks(3).zip(quat.chunks(4)) {
                    y.extend_from_slice(p);
                    y.extend_from_slice(q);
                }
                (y, (|k| format!("Q[{k}]")) as fn(usize) -> String)
            }
            (None, None, Some(_)) => {
                return Err(PyValueError::new_err(
                    "imitate(T, P=...) needs the quaternions Q (P, 4) too, or give Y (P, 7)",
                ))
            }
            (None, None, None) => {
                return Err(PyValueError::new_err(format!(
                    "imitate(T, Y) needs Y (P, 7): one pose {POSE_COLUMNS} per sample of T"
                )))
            }
        };
        let mut y = y;
        for (k, row) in y.chunks_mut(7).enumerate() {
            if let Some(q) = row.get_mut(3..) {
                let u = normalised(q, &q_name(k))?;
                q.iter_mut().zip(u).for_each(|(o, v)| *o = v);
            }
        }
        let mut demo = Trajectory::new(t, y, 7).map_err(core_err)?;
        demo.names = ["x", "y", "z", "qw", "qx", "qy", "qz"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let o = learn_options(
            self.n_basis,
            self.alpha_z,
            self.dt,
            self.regression,
            self.scaling,
        );
        let demos = [demo];
        let model = if self.rhythmic {
            PoseModel::Rhythmic(RhythmicCartesianDmp::learn(&demos, &o).map_err(core_err)?)
        } else {
            PoseModel::Discrete(CartesianDmp::learn(&demos, &o).map_err(core_err)?)
        };
        self.model = Some(model);
        self.config = PoseRolloutOptions::default();
        self.reset()
    }

    /// configure(*, start_y=None, goal_y=None, tau=None, start_position=None,
    /// start_orientation=None, goal_position=None, goal_orientation=None)
    ///
    /// A new start pose, goal (rhythmic: anchor) pose and tau (docs/MODEL.md §14):
    /// start_y / goal_y are poses (7,) x, y, z, qw, qx, qy, qz, or give the parts, a
    /// position (3,) and a quaternion (4,) w, x, y, z (quaternions are normalised, either
    /// sign). A pose and its parts together are a ValueError. Arguments not given keep
    /// their configured (or learned) value. Resets the running state.
    #[pyo3(signature = (*, start_y=None, goal_y=None, tau=None, start_position=None,
                        start_orientation=None, goal_position=None, goal_orientation=None))]
    #[allow(clippy::too_many_arguments)]
    fn configure(
        &mut self,
        start_y: Option<&Bound<'_, PyAny>>,
        goal_y: Option<&Bound<'_, PyAny>>,
        tau: Option<f64>,
        start_position: Option<&Bound<'_, PyAny>>,
        start_orientation: Option<&Bound<'_, PyAny>>,
        goal_position: Option<&Bound<'_, PyAny>>,
        goal_orientation: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let (start, goal) = self.poses()?;
        let start = Self::pose_arg(
            start,
            start_y,
            start_position,
            start_orientation,
            ["start_y", "start_position", "start_orientation"],
        )?;
        let goal = Self::pose_arg(
            goal,
            goal_y,
            goal_position,
            goal_orientation,
            ["goal_y", "goal_position", "goal_orientation"],
        )?;
        let tau = match tau {
            Some(v) => Some(positive("tau", v)?),
            None => self.config.tau,
        };
        let saved = core::mem::take(&mut self.config);
        self.config = PoseRolloutOptions {
            start: Some(start),
            goal: Some(goal),
            tau,
            ..Default::default()
        };
        if let Err(e) = self.reset() {
            self.config = saved;
            return Err(e);
        }
        Ok(())
    }

    /// reset()
    ///
    /// Puts the running state at the configured start (phase 1, t = 0).
    fn reset(&mut self) -> PyResult<()> {
        let st = self.start_state()?;
        self.state = Some(st);
        Ok(())
    }

    /// step(position=None, velocity=None, orientation=None, angular_velocity=None,
    /// dt=None, *, y=None) -> (y, velocity, angular_velocity)
    ///
    /// One step of dt (default: the model's) from the running state (docs/MODEL.md §14).
    /// Closed loop: measured values given here replace the state's before the step
    /// (PoseDmp::set_measured; parts not given keep the state's own): the pose y (7,)
    /// x, y, z, qw, qx, qy, qz, or its parts position (3,) and orientation (4,) w, x, y,
    /// z (normalised, either sign; y with either part is a ValueError), velocity (3,),
    /// angular_velocity (3,) rad/s in the fixed frame. Returns the state at t + dt: the
    /// pose y (7,) (unit quaternion), the linear velocity (3,) and the angular velocity
    /// (3,) rad/s in the fixed frame.
    #[pyo3(signature = (position=None, velocity=None, orientation=None, angular_velocity=None,
                        dt=None, *, y=None))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        position: Option<&Bound<'py, PyAny>>,
        velocity: Option<&Bound<'py, PyAny>>,
        orientation: Option<&Bound<'py, PyAny>>,
        angular_velocity: Option<&Bound<'py, PyAny>>,
        dt: Option<f64>,
        y: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let dt = match dt {
            Some(v) => positive("dt", v)?,
            None => self.model()?.dt(),
        };
        let (y, position, velocity, orientation, angular_velocity) = (
            given(y),
            given(position),
            given(velocity),
            given(orientation),
            given(angular_velocity),
        );
        let measured = y.is_some()
            || position.is_some()
            || velocity.is_some()
            || orientation.is_some()
            || angular_velocity.is_some();
        if measured {
            let st = self.state.as_ref().ok_or_else(not_imitated)?;
            let buf = &mut self.buf;
            let (p, q) = match y {
                Some(y) => {
                    if position.is_some() || orientation.is_some() {
                        return Err(both("y", "position/orientation"));
                    }
                    let pose = Self::read::<7>(buf, y, "y")?;
                    let (p, q) = pose.split_at(3);
                    (
                        first3(p),
                        normalised(q, "y[3:7] (the quaternion qw, qx, qy, qz)")?,
                    )
                }
                None => (
                    match position {
                        Some(o) => Self::read::<3>(buf, o, "position")?,
                        None => first3(st.position()),
                    },
                    match orientation {
                        Some(o) => {
                            normalised(&Self::read::<4>(buf, o, "orientation")?, "orientation")?
                        }
                        None => st.orientation.to_array(),
                    },
                ),
            };
            let v = match velocity {
                Some(o) => Self::read::<3>(buf, o, "velocity")?,
                None => first3(st.velocity()),
            };
            let w = match angular_velocity {
                Some(o) => Self::read::<3>(buf, o, "angular_velocity")?,
                None => st.angular_velocity,
            };
            let model = self.model.as_ref().ok_or_else(not_imitated)?;
            let st = self.state.as_mut().ok_or_else(not_imitated)?;
            with_pose!(model, m => m.set_measured(st, (&p, &v), q, w).map_err(core_err)?);
        }
        let model = self.model.as_ref().ok_or_else(not_imitated)?;
        let st = self.state.as_mut().ok_or_else(not_imitated)?;
        with_pose!(model, m => m.step(st, dt).map_err(core_err)?);
        let out = [&st.state.y[..], &st.state.yd, &st.state.ydd];
        let finite = out.iter().all(|v| v.iter().all(|x| x.is_finite()))
            && st.angular_velocity.iter().all(|x| x.is_finite())
            && st.angular_acceleration.iter().all(|x| x.is_finite());
        if !finite {
            return Err(crate::overflow(
                "step",
                st.state.t,
                " (or the measured values; reset() to start over)",
            ));
        }
        PyTuple::new(
            py,
            [
                PyArray1::from_slice(py, &st.pose()),
                PyArray1::from_slice(py, st.velocity()),
                PyArray1::from_slice(py, &st.angular_velocity),
            ],
        )
    }

    /// open_loop(dt=None, duration=None, derivatives=False, *, max_velocity=None,
    /// max_acceleration=None)
    /// -> (T, Y[, velocities, accelerations, angular_velocities, angular_accelerations])
    ///
    /// The whole movement from the configured start (docs/MODEL.md §14): T (P,) and the
    /// poses Y (P, 7) x, y, z, qw, qx, qy, qz (unit quaternions), as movement_primitives'
    /// CartesianDMP; with derivatives=True also, in this order, the linear velocities and
    /// accelerations (P, 3) and the angular velocities (rad/s) and accelerations (rad/s²)
    /// (P, 3) in the fixed frame. Duration: tau (discrete), two periods (rhythmic). Does
    /// not change the running state.
    ///
    /// max_velocity / max_acceleration (6 values each: x, y, z per axis, then the angular
    /// wx, wy, wz in rad/s and rad/s²) slow the one phase so that no limit is exceeded while
    /// position and orientation keep their paths (docs/MODEL.md §11, §14); the movement then
    /// lasts longer than `duration`, which is its nominal time.
    #[pyo3(signature = (dt=None, duration=None, derivatives=false, *, max_velocity=None,
        max_acceleration=None))]
    fn open_loop<'py>(
        &self,
        py: Python<'py>,
        dt: Option<f64>,
        duration: Option<f64>,
        derivatives: bool,
        max_velocity: Option<&Bound<'py, PyAny>>,
        max_acceleration: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let o = PoseRolloutOptions {
            dt: positive_or_none("dt", dt)?,
            duration: positive_or_none("duration", duration)?,
            ..self.config.clone()
        };
        let given = |v: Option<&Bound<'py, PyAny>>, name: &str| -> PyResult<Vec<f64>> {
            match v.filter(|v| !v.is_none()) {
                None => Ok(Vec::new()),
                Some(v) => vector(v, name, 6),
            }
        };
        let (v, a) = (
            given(max_velocity, "max_velocity")?,
            given(max_acceleration, "max_acceleration")?,
        );
        let model = self.model()?;
        let r = if v.is_empty() && a.is_empty() {
            model.rollout(&o).map_err(core_err)?
        } else {
            let dt = o.dt.unwrap_or(model.dt());
            let mut limits = Limits::new(6, v, a, dt).map_err(core_err)?;
            model
                .rollout_limited(&o, &mut limits, &mut [])
                .map_err(core_err)?
                .trajectory
        };
        let n = r.t.len();
        let mut y = Vec::with_capacity(7 * n);
        for (p, q) in r.position.chunks(3).zip(r.orientation.chunks(4)) {
            y.extend_from_slice(p);
            y.extend_from_slice(q);
        }
        let mut out: Vec<Bound<'py, PyAny>> = vec![
            PyArray1::from_slice(py, &r.t).into_any(),
            matrix(py, y, [n, 7])?.into_any(),
        ];
        if derivatives {
            for v in [
                &r.velocity,
                &r.acceleration,
                &r.angular_velocity,
                &r.angular_acceleration,
            ] {
                out.push(matrix(py, v.clone(), [n, 3])?.into_any());
            }
        }
        PyTuple::new(py, out)
    }

    /// to_json() -> str
    ///
    /// The learned model as the core's pose model file (JSON, kind cartesian or
    /// cartesian_rhythmic, docs/MODEL.md §14); not the configure()'d values nor the
    /// running state (pickle keeps those).
    fn to_json(&self) -> PyResult<String> {
        Ok(self.model()?.to_json())
    }

    /// CartesianDMP.from_json(s) -> CartesianDMP
    ///
    /// Loads a pose model file (discrete or rhythmic) written by to_json() or the `dmp`
    /// tool; validates it.
    #[staticmethod]
    fn from_json(s: String) -> PyResult<Self> {
        Self::load(&s)
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let d = PyDict::new(py);
        let o = PyDict::new(py);
        o.set_item("n_basis", self.n_basis)?;
        o.set_item("dt", self.dt)?;
        o.set_item("rhythmic", self.rhythmic)?;
        o.set_item("alpha_z", self.alpha_z)?;
        let (name, ridge) = match self.regression {
            Regression::Lwr => ("lwr", None),
            Regression::LeastSquares { ridge } => ("least_squares", Some(ridge)),
        };
        o.set_item("regression", name)?;
        o.set_item("ridge", ridge)?;
        o.set_item("scaling", option_name(self.scaling))?;
        d.set_item("options", o)?;
        if let Some(m) = &self.model {
            d.set_item("model", m.to_json())?;
            // the learned start and goal quaternions bit for bit (loading the file
            // normalises them again, which may move them by an ulp)
            let (s, g) = m.poses();
            d.set_item(
                "orientation",
                (s.orientation.to_array(), g.orientation.to_array()),
            )?;
            let c = PyDict::new(py);
            c.set_item("start_y", self.config.start.map(|p| p.to_array()))?;
            c.set_item("goal_y", self.config.goal.map(|p| p.to_array()))?;
            c.set_item("tau", self.config.tau)?;
            d.set_item("config", c)?;
            if let Some(st) = &self.state {
                let r = PyDict::new(py);
                r.set_item("t", st.state.t)?;
                r.set_item("phase", st.state.phase)?;
                r.set_item("y", st.state.y.clone())?;
                r.set_item("z", st.state.z.clone())?;
                r.set_item("yd", st.state.yd.clone())?;
                r.set_item("ydd", st.state.ydd.clone())?;
                r.set_item("orientation", st.orientation.to_array())?;
                r.set_item("angular_velocity", st.angular_velocity)?;
                r.set_item("angular_acceleration", st.angular_acceleration)?;
                d.set_item("state", r)?;
            }
        }
        reduce_tuple::<Self>(py, PyTuple::empty(py).into_any(), Some(d.into_any()))
    }

    fn __setstate__(&mut self, state: &Bound<'_, PyAny>) -> PyResult<()> {
        let d = state_dict(state)?;
        let o = sub(d, "options", "options")?
            .ok_or_else(|| PyValueError::new_err("pickled state lacks options"))?;
        let mut new = Self::new(
            Some(&need(&o, "n_basis")?),
            need(&o, "dt")?.extract()?,
            need(&o, "rhythmic")?.extract()?,
            need(&o, "alpha_z")?.extract()?,
            need(&o, "regression")?.extract()?,
            item(&o, "scaling")?.map(|v| v.extract()).transpose()?,
        )?;
        if let (Regression::LeastSquares { ridge }, Some(r)) =
            (&mut new.regression, item(&o, "ridge")?)
        {
            let r: f64 = r.extract()?;
            if !(r.is_finite() && r >= 0.0) {
                return Err(PyValueError::new_err(format!(
                    "pickled ridge must be finite and >= 0, got {r}"
                )));
            }
            *ridge = r;
        }
        if let Some(json) = item(d, "model")? {
            let mut model = PoseModel::from_json(&json.extract::<String>()?).map_err(core_err)?;
            if matches!(model, PoseModel::Rhythmic(_)) != new.rhythmic {
                return Err(PyValueError::new_err(
                    "pickled options (rhythmic) do not match the pickled model's kind",
                ));
            }
            if let Some(q) = item(d, "orientation")? {
                let (s, g): ([f64; 4], [f64; 4]) = q.extract()?;
                model = exact_orientation(model, s, g)?;
            }
            new.model = Some(model);
            if let Some(c) = sub(d, "config", "config")? {
                let pose = |k: &str| item(&c, k)?.map(|v| pose7(&v, k)).transpose();
                new.config = PoseRolloutOptions {
                    start: pose("start_y")?,
                    goal: pose("goal_y")?,
                    tau: item(&c, "tau")?
                        .map(|v| positive("tau", v.extract()?))
                        .transpose()?,
                    ..Default::default()
                };
            }
            new.reset()?;
            if let Some(r) = sub(d, "state", "state")? {
                let st = new.state.as_mut().ok_or_else(not_imitated)?;
                restore(st, &r)?;
            }
        }
        *self = new;
        Ok(())
    }

    /// Whether the model is rhythmic (a limit cycle around the anchor pose).
    #[getter]
    fn rhythmic(&self) -> bool {
        self.rhythmic
    }

    /// Kernels per DOF.
    #[getter]
    fn n_basis(&self) -> usize {
        self.n_basis
    }

    /// Learning (default step) dt, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.dt
    }

    /// The configured (or learned) tau, s.
    #[getter]
    fn tau(&self) -> PyResult<f64> {
        Ok(self.config.tau.unwrap_or(self.model()?.tau()))
    }

    /// The configured (or learned) goal (rhythmic: anchor) pose: (position (3,),
    /// quaternion (4,)).
    #[getter]
    fn goal<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        pose_tuple(py, &self.poses()?.1)
    }

    /// The configured (or learned) start pose: (position (3,), quaternion (4,)).
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        pose_tuple(py, &self.poses()?.0)
    }

    /// The configured (or learned) goal (rhythmic: anchor) pose (7,) x, y, z, qw, qx,
    /// qy, qz.
    #[getter]
    fn goal_y<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(pose_array(py, &self.poses()?.1))
    }

    /// The configured (or learned) start pose (7,) x, y, z, qw, qx, qy, qz.
    #[getter]
    fn start_y<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(pose_array(py, &self.poses()?.0))
    }

    /// Time of the running state, s.
    #[getter]
    fn t(&self) -> PyResult<f64> {
        Ok(self.state.as_ref().ok_or_else(not_imitated)?.state.t)
    }

    fn __repr__(&self) -> String {
        let kind = if self.rhythmic { ", rhythmic=True" } else { "" };
        match &self.model {
            Some(m) => format!(
                "CartesianDMP(n_basis={}, dt={}{kind}, tau={})",
                self.n_basis,
                self.dt,
                m.tau()
            ),
            None => format!(
                "CartesianDMP(n_basis={}, dt={}{kind}, not imitated)",
                self.n_basis, self.dt
            ),
        }
    }
}

/// Item `k` of a pickled dict, which must be there.
fn need<'py>(d: &Bound<'py, PyDict>, k: &str) -> PyResult<Bound<'py, PyAny>> {
    item(d, k)?.ok_or_else(|| PyValueError::new_err(format!("pickled state lacks {k}")))
}

/// A unit quaternion to 10⁻¹², kept bit for bit, or an error naming `what`.
fn unit_bits(q: [f64; 4], what: &str) -> PyResult<Quaternion> {
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if (n - 1.0).abs() <= 1e-12 {
        Ok(Quaternion::from_array(q))
    } else {
        Err(PyValueError::new_err(format!(
            "pickled {what} has norm {n}: it must be a unit quaternion"
        )))
    }
}

/// `model` with its learned start and goal quaternions set to `start`, `goal` (the
/// pickled bits).
fn exact_orientation(model: PoseModel, start: [f64; 4], goal: [f64; 4]) -> PyResult<PoseModel> {
    let (start, goal) = (
        unit_bits(start, "start orientation")?,
        unit_bits(goal, "goal orientation")?,
    );
    fn with<C: CanonicalSystem + Clone, B: Basis + Clone>(
        p: &PoseDmp<C, B>,
        (start, goal): (Quaternion, Quaternion),
        periodic: bool,
    ) -> PyResult<PoseDmp<C, B>> {
        let mut o: Orientation = *p.orientation();
        (o.start, o.goal) = (start, goal);
        PoseDmp::from_parts(p.dmp().clone(), o, periodic).map_err(core_err)
    }
    Ok(match model {
        PoseModel::Discrete(p) => PoseModel::Discrete(with(&p, (start, goal), false)?),
        PoseModel::Rhythmic(p) => PoseModel::Rhythmic(with(&p, (start, goal), true)?),
    })
}

/// The pickled running state into `st` (which `reset` put at the configured start and
/// goal: the frame the pickled coordinates are in).
fn restore(st: &mut PoseState, r: &Bound<'_, PyDict>) -> PyResult<()> {
    let six = |k: &str| vector(&need(r, k)?, k, 6);
    let t: f64 = need(r, "t")?.extract()?;
    let phase: [f64; 2] = need(r, "phase")?.extract()?;
    if !(t.is_finite() && phase.iter().all(|v| v.is_finite())) {
        return Err(PyValueError::new_err(
            "pickled state: non-finite time or phase",
        ));
    }
    let (y, z, yd, ydd) = (six("y")?, six("z")?, six("yd")?, six("ydd")?);
    let q = vector(&need(r, "orientation")?, "orientation", 4)?;
    let q = unit_bits(fixed(&q), "orientation")?;
    let w = vec3(&need(r, "angular_velocity")?, "angular_velocity")?;
    let wd = vec3(&need(r, "angular_acceleration")?, "angular_acceleration")?;
    st.state.t = t;
    st.state.phase = phase;
    st.state.y = y;
    st.state.z = z;
    st.state.yd = yd;
    st.state.ydd = ydd;
    st.orientation = q;
    st.angular_velocity = w;
    st.angular_acceleration = wd;
    Ok(())
}

fn pose_tuple<'py>(py: Python<'py>, p: &Pose) -> PyResult<Bound<'py, PyTuple>> {
    PyTuple::new(
        py,
        [
            PyArray1::from_slice(py, &p.position).into_any(),
            PyArray1::from_slice(py, &p.orientation.to_array()).into_any(),
        ],
    )
}

fn first3(v: &[f64]) -> [f64; 3] {
    fixed(v)
}
