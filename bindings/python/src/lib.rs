//! Python bindings of dmpkit: `DiscreteDMP` and `RhythmicDMP` (each over the model kinds
//! of `kinds::AnyLive`) and `CartesianDMP`, a thin layer over the Rust core with
//! movement_primitives-style verbs (`imitate`, `configure`, `reset`, `step`, `open_loop`).
//! Each object keeps a Rust `State`, so `step` runs the core's allocation-free step and
//! only creates the three numpy arrays it returns.
// User data crosses here: no unwrap/expect/panic and no unchecked indexing (tests may).
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::indexing_slicing
    )
)]

use std::f64::consts::TAU as TWO_PI;

use dmpkit_core::{
    learn::DiscreteLearner, Basis, CanonicalSystem, Dmp, ForcingScale, Integrator, Kind,
    LearnOptions, Model, Regression, RolloutOptions, State, Trajectory,
};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

#[macro_use]
mod kinds;
mod convert;
mod error;
mod frequency;
mod holding;
mod obstacles;
mod optimize;
mod pose;
mod recognize;
mod rotations;
mod sequence;
use convert::{
    array, count, filter_gain, given, item, items, matrix, positive, shape_str, state_dict, sub,
    vector, vector_into,
};
use error::core_err;
use kinds::AnyLive;

/// Most DOFs a model may have.
const MAX_DIMS: usize = 100_000;
/// Most kernels per DOF (the core's limit).
const MAX_BASIS: usize = 100_000;
/// Kernels per DOF when none are asked for (the paper's 20).
const DEFAULT_BASIS: usize = 20;

// ---------------------------------------------------------------------------------------
// Options given to the constructor

#[derive(Debug, Clone, Copy, PartialEq)]
enum Fit {
    Lwr,
    LeastSquares,
}

impl Fit {
    /// The core's regression: LWR (eq. 2.14), or least squares with relative ridge `ridge`.
    fn regression(self, ridge: f64) -> Regression {
        match self {
            Fit::Lwr => Regression::Lwr,
            Fit::LeastSquares => Regression::LeastSquares { ridge },
        }
    }
}

/// The core's learning options with what every model class sets (the core's defaults for
/// the rest, so fields added to `LearnOptions` keep them); the per-kernel statistics are
/// not exposed here, so not computed.
fn learn_options(
    n_basis: usize,
    alpha_z: f64,
    dt: f64,
    regression: Regression,
    scaling: Option<ForcingScale>,
) -> LearnOptions {
    let mut o = LearnOptions::with_basis(n_basis);
    o.alpha_z = alpha_z;
    o.dt = dt;
    o.regression = regression;
    o.scaling = scaling;
    o.stats = false;
    o
}

/// A constructor's `n_basis`: kernels per DOF, [`DEFAULT_BASIS`] when not given or None.
fn basis_arg(n_basis: Option<&Bound<'_, PyAny>>) -> PyResult<usize> {
    match given(n_basis) {
        Some(n) => count(n, "n_basis", MAX_BASIS),
        None => Ok(DEFAULT_BASIS),
    }
}

#[derive(Debug, Clone)]
struct Options {
    n_dims: usize,
    n_basis: usize,
    dt: f64,
    alpha_z: f64,
    beta_z: Option<f64>,
    alpha_x: Option<f64>,
    /// `α_v` of the second-order canonical system (eqs. 2.16–2.17; `None`: `α_z`).
    alpha_v: Option<f64>,
    integrator: Integrator,
    fit: Fit,
    ridge: f64,
    /// Kernel overlap (`None`: the kind's default).
    overlap: Option<f64>,
    /// Discrete: end the basis with a rest kernel.
    rest_kernel: bool,
    /// Forcing-term scaling for every DOF (`None`: automatic, `g − y0` with the amplitude
    /// for a DOF that ends where it starts; rhythmic: always `Amplitude`).
    scaling: Option<ForcingScale>,
}

fn integrator_name(i: Integrator) -> &'static str {
    i.name()
}

fn parse_integrator(s: &str) -> PyResult<Integrator> {
    Integrator::parse(&s.to_ascii_lowercase()).ok_or_else(|| {
        PyValueError::new_err(format!(
            "integrator must be 'exponential', 'euler' or 'rk4', got {s:?}"
        ))
    })
}

/// The overlap of kernels `0` and `1` of a basis (their activation at each other's
/// centre), the option that makes such kernels; `None` for a single kernel.
fn overlap_of<B: Basis>(b: &B, circular: bool) -> Option<f64> {
    let (c, h) = (b.centers(), b.widths());
    let (c0, c1, h0) = (*c.first()?, *c.get(1)?, *h.first()?);
    let v = if circular {
        (h0 * ((c1 - c0).cos() - 1.0)).exp()
    } else {
        (-h0 * (c1 - c0) * (c1 - c0)).exp()
    };
    (v > 0.0 && v < 1.0).then_some(v)
}

/// The Python name of a forcing-term scaling.
fn scaling_name(s: ForcingScale) -> &'static str {
    match s {
        ForcingScale::GoalOffset => "goal_offset",
        ForcingScale::NormalizedGoalOffset => "normalized",
        ForcingScale::Amplitude => "amplitude",
    }
}

/// The Python name of a scaling option: `"auto"` for the automatic choice.
fn option_name(s: Option<ForcingScale>) -> &'static str {
    s.map_or("auto", scaling_name)
}

/// A scaling option: `None` or `"auto"` for the automatic per-DOF choice.
fn parse_scaling(s: Option<&str>) -> PyResult<Option<ForcingScale>> {
    let Some(s) = s else { return Ok(None) };
    match s.to_ascii_lowercase().as_str() {
        "auto" => Ok(None),
        "goal_offset" => Ok(Some(ForcingScale::GoalOffset)),
        "normalized" | "normalized_goal_offset" => Ok(Some(ForcingScale::NormalizedGoalOffset)),
        "amplitude" => Ok(Some(ForcingScale::Amplitude)),
        _ => Err(PyValueError::new_err(format!(
            "scaling must be None/'auto' (per DOF: g - y0, or the amplitude for a DOF that \
             ends where it starts), 'goal_offset' (eq. 2.3), 'normalized' (eq. 2.18) or \
             'amplitude' (eq. 2.19), got {s:?}"
        ))),
    }
}

fn parse_fit(s: &str) -> PyResult<Fit> {
    match s.to_ascii_lowercase().as_str() {
        "lwr" => Ok(Fit::Lwr),
        "least_squares" | "least-squares" | "ls" | "lstsq" => Ok(Fit::LeastSquares),
        _ => Err(PyValueError::new_err(format!(
            "regression must be 'least_squares' or 'lwr', got {s:?}"
        ))),
    }
}

impl Options {
    #[allow(clippy::too_many_arguments)]
    fn parse(
        n_dims: &Bound<'_, PyAny>,
        n_basis: Option<&Bound<'_, PyAny>>,
        dt: f64,
        alpha_z: f64,
        beta_z: Option<f64>,
        alpha_x: Option<f64>,
        integrator: &str,
        regression: &str,
        ridge: f64,
        (overlap, rest_kernel): (Option<f64>, bool),
        scaling: Option<ForcingScale>,
    ) -> PyResult<Self> {
        if !(ridge.is_finite() && ridge >= 0.0) {
            return Err(PyValueError::new_err(format!(
                "ridge must be finite and >= 0, got {ridge}"
            )));
        }
        if let Some(o) = overlap {
            if !(o.is_finite() && o > 0.0 && o < 1.0) {
                return Err(PyValueError::new_err(format!(
                    "overlap must be in (0, 1) (a kernel's activation at its neighbour's \
                     centre), got {o}"
                )));
            }
        }
        Ok(Options {
            n_dims: count(n_dims, "n_dims", MAX_DIMS)?,
            n_basis: basis_arg(n_basis)?,
            dt: positive("dt", dt)?,
            alpha_z: positive("alpha_z", alpha_z)?,
            beta_z: beta_z.map(|v| positive("beta_z", v)).transpose()?,
            alpha_x: alpha_x.map(|v| positive("alpha_x", v)).transpose()?,
            alpha_v: None,
            integrator: parse_integrator(integrator)?,
            fit: parse_fit(regression)?,
            ridge,
            overlap,
            rest_kernel,
            scaling,
        })
    }

    fn learn(&self, trim: bool) -> LearnOptions {
        let regression = self.fit.regression(self.ridge);
        let mut o = learn_options(
            self.n_basis,
            self.alpha_z,
            self.dt,
            regression,
            self.scaling,
        );
        o.beta_z = self.beta_z;
        o.alpha_x = self.alpha_x;
        o.alpha_v = self.alpha_v;
        o.overlap = self.overlap;
        o.rest_kernel = self.rest_kernel;
        o.integrator = self.integrator;
        o.trim = trim;
        o
    }

    fn of_model<C: CanonicalSystem, B: Basis>(dmp: &Dmp<C, B>, alpha_x: Option<f64>) -> Self {
        let tr = dmp.transformation();
        Options {
            n_dims: dmp.dims(),
            n_basis: dmp.n_basis(),
            dt: dmp.dt(),
            alpha_z: tr.alpha_z,
            beta_z: Some(tr.beta_z),
            alpha_x,
            alpha_v: None,
            integrator: dmp.integrator(),
            fit: Fit::LeastSquares,
            ridge: dmpkit_core::learn::DEFAULT_RIDGE,
            overlap: overlap_of(dmp.basis(), dmp.basis().circular()),
            rest_kernel: dmp.rest_kernel() || dmp.basis().circular(),
            // a model with DOFs of both kinds came from the automatic choice
            scaling: match dmp.scale() {
                ForcingScale::GoalOffset if (0..dmp.dims()).any(|j| dmp.amplitude_scaled(j)) => {
                    None
                }
                s => Some(s),
            },
        }
    }

    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("n_dims", self.n_dims)?;
        d.set_item("n_basis", self.n_basis)?;
        d.set_item("dt", self.dt)?;
        d.set_item("alpha_z", self.alpha_z)?;
        d.set_item("beta_z", self.beta_z)?;
        d.set_item("alpha_x", self.alpha_x)?;
        d.set_item("alpha_v", self.alpha_v)?;
        d.set_item("integrator", integrator_name(self.integrator))?;
        d.set_item(
            "regression",
            match self.fit {
                Fit::Lwr => "lwr",
                Fit::LeastSquares => "least_squares",
            },
        )?;
        d.set_item("ridge", self.ridge)?;
        d.set_item("overlap", self.overlap)?;
        d.set_item("rest_kernel", self.rest_kernel)?;
        d.set_item("scaling", option_name(self.scaling))?;
        Ok(d)
    }

    /// The options of a pickled state, and whether they name the scaling (pickles made
    /// before the `scaling` option lack it: the caller then takes the model's).
    fn from_dict(d: &Bound<'_, PyDict>) -> PyResult<(Self, bool)> {
        let get = |k: &str| -> PyResult<Bound<'_, PyAny>> {
            d.get_item(k)?
                .ok_or_else(|| PyValueError::new_err(format!("pickled state lacks options.{k}")))
        };
        let opt =
            |k: &str| -> PyResult<Option<f64>> { item(d, k)?.map(|v| v.extract()).transpose() };
        // `Some(option)` when the pickle names one
        let scaling = item(d, "scaling")?
            .map(|v| parse_scaling(Some(&v.extract::<String>()?)))
            .transpose()?;
        let mut o = Options::parse(
            &get("n_dims")?,
            Some(&get("n_basis")?),
            get("dt")?.extract()?,
            get("alpha_z")?.extract()?,
            opt("beta_z")?,
            opt("alpha_x")?,
            &get("integrator")?.extract::<String>()?,
            &get("regression")?.extract::<String>()?,
            get("ridge")?.extract()?,
            (
                opt("overlap")?,
                match item(d, "rest_kernel")? {
                    Some(v) => v.extract()?,
                    None => true,
                },
            ),
            scaling.flatten(),
        )?;
        o.alpha_v = opt("alpha_v")?
            .map(|v| positive("alpha_v", v))
            .transpose()?;
        Ok((o, scaling.is_some()))
    }
}

// ---------------------------------------------------------------------------------------
// A learned model with its run-time configuration and running state

struct Live<C, B> {
    dmp: Dmp<C, B>,
    /// The running state that `step` advances; it also holds the goal and amplitude
    /// filters (`alpha_g`, `alpha_r`: configuration that `reset` keeps), and the filtered
    /// goal and amplitude (`goal`, `amplitude`) that follow `goal_target` and
    /// `amplitude_target` while a filter is on.
    st: State,
    /// Configured start, goal, amplitude and τ (what `reset` and `open_loop` use).
    start: Vec<f64>,
    goal: Vec<f64>,
    amplitude: Vec<f64>,
    tau: f64,
    /// Configured start velocity (`None`: the learned one, scaled with the movement).
    start_yd: Option<Vec<f64>>,
    /// Configured final (goal) velocity of open_loop (eq. 12.1; `None`: 0, the ordinary DMP).
    goal_yd: Option<Vec<f64>>,
    /// The arrays the model was learned from (`T`, `Y`, trimmed), for `fit_report`.
    demo: Option<(Py<PyAny>, Option<Py<PyAny>>, bool)>,
    /// step()'s moving-goal state while `goal_yd` applies (docs/MODEL.md §12); `st` mirrors
    /// its movement (y, z, yd, ydd, t, phase, goal) after each step.
    moving: Option<dmpkit_core::MovingGoalState>,
    /// The final velocity the model keeps (`final_velocity=True` or a file with one).
    learned_gd: Option<Vec<f64>>,
    /// Configured velocity and acceleration limits of step() and open_loop() (§11), and
    /// whether `st` was started under their plan (`Dmp::start_limited`).
    limits: Option<dmpkit_core::Limits>,
    limits_ready: bool,
    /// The goal velocity step() runs with (zeros when `goal_yd` is None).
    gd_buf: Vec<f64>,
}

impl<C: CanonicalSystem, B: Basis> Live<C, B> {
    fn new(dmp: Dmp<C, B>) -> Self {
        let st = dmp.start();
        Live {
            start: dmp.y0().to_vec(),
            goal: dmp.goal().to_vec(),
            amplitude: st.amplitude.clone(),
            tau: dmp.tau(),
            start_yd: None,
            goal_yd: None,
            demo: None,
            moving: None,
            learned_gd: None,
            limits: None,
            limits_ready: false,
            gd_buf: vec![0.0; dmp.dims()],
            st,
            dmp,
        }
    }

    /// `Live::new(dmp)` in this one's memory (the goal filter kept, as `imitate` wants).
    fn replace(&mut self, dmp: Dmp<C, B>) {
        self.dmp = dmp;
        self.refresh();
    }

    /// [`Live::replace`] after the model was refitted in place.
    fn refresh(&mut self) {
        let alpha_g = self.st.alpha_g;
        let dmp = &self.dmp;
        dmp.restart(&mut self.st);
        for (v, from) in [
            (&mut self.start, dmp.y0()),
            (&mut self.goal, dmp.goal()),
            (&mut self.amplitude, &self.st.amplitude[..]),
        ] {
            v.clear();
            v.extend_from_slice(from);
        }
        self.tau = dmp.tau();
        self.start_yd = None;
        self.goal_yd = None;
        self.moving = None;
        self.learned_gd = None;
        self.limits = None;
        self.limits_ready = false;
        self.set_goal_filter(alpha_g);
    }

    fn dims(&self) -> usize {
        self.dmp.dims()
    }

    /// Back to the start of the configured movement (start, goal, τ, amplitude, start
    /// velocity), phase 0, time 0; the filter gains stay.
    fn reset(&mut self) -> PyResult<()> {
        let (ag, ar) = (self.st.alpha_g, self.st.alpha_r);
        let o = self.rollout_options(None, None);
        self.dmp.start_at(&mut self.st, &o).map_err(core_err)?;
        (self.st.alpha_g, self.st.alpha_r) = (ag, ar);
        self.moving = None;
        self.limits_ready = false;
        if let Some(l) = self.limits.as_mut() {
            // the plan of docs/MODEL.md §11 over the configured movement at the model's dt
            let o = RolloutOptions {
                dt: Some(self.dmp.dt()),
                ..o
            };
            self.st = self.dmp.start_limited(&o, l).map_err(core_err)?;
            (self.st.alpha_g, self.st.alpha_r) = (ag, ar);
            self.limits_ready = true;
        }
        Ok(())
    }

    /// Keeps the final velocity `gd` of a model learned or loaded with one (its `dmp` the
    /// drift-free DMP, docs/MODEL.md §12): the configured goal is the one reached at τ,
    /// `goal + ġ τ`, the start velocity the movement's `ẏ0 + ġ`, and goal_yd is `ġ`.
    fn keep_final_velocity(&mut self, gd: Option<Vec<f64>>) {
        self.learned_gd = None;
        let Some(gd) = gd.filter(|v| v.len() == self.dims()) else {
            return;
        };
        let tau = self.dmp.tau();
        let goal = self
            .dmp
            .goal()
            .iter()
            .zip(&gd)
            .map(|(g, v)| g + v * tau)
            .collect();
        let yd0 = self
            .dmp
            .start_velocity()
            .iter()
            .zip(&gd)
            .map(|(a, v)| a + v)
            .collect();
        self.configure(None, Some(goal), None, None);
        self.start_yd = Some(yd0);
        self.goal_yd = Some(gd.clone()).filter(|v| v.iter().any(|x| *x != 0.0));
        self.learned_gd = Some(gd);
        let _ = self.reset();
    }

    /// step() under a goal velocity or limits (`None`: neither is configured, the ordinary
    /// step applies). `others`: whether coupling inputs, terms or a measured state were
    /// given, which these steps do not take.
    fn step_motion(&mut self, dt: f64, others: bool) -> Option<PyResult<()>> {
        let moving = self.goal_yd.is_some() || self.moving.is_some();
        if !moving && self.limits.is_none() {
            return None;
        }
        Some(self.step_motion_inner(dt, others, moving))
    }

    fn step_motion_inner(&mut self, dt: f64, others: bool, moving: bool) -> PyResult<()> {
        if others {
            return Err(PyValueError::new_err(
                "step(): goal_yd, max_velocity and max_acceleration do not combine with \
                 coupling_t, coupling_c, obstacles, holding or a measured y/yd: \
                 configure(goal_yd=None, max_velocity=None, max_acceleration=None) first",
            ));
        }
        if moving && self.limits.is_some() {
            return Err(sequence::goal_velocity_conflict());
        }
        if let Some(l) = self.limits.as_mut() {
            if !self.limits_ready {
                if self.st.t != 0.0 {
                    return Err(PyValueError::new_err(
                        "max_velocity/max_acceleration were configured while the movement \
                         runs: call reset() (the limits plan the whole movement)",
                    ));
                }
                let _ = l;
                self.reset()?;
            }
            let Some(l) = self.limits.as_mut() else {
                return Ok(());
            };
            return self
                .dmp
                .step_coupled(&mut self.st, dt, &mut [l])
                .map_err(core_err);
        }
        // a moving goal (eq. 12.1): from the running state, re-anchored at ġ (the only
        // allocation: the first such step after reset())
        let gd = &mut self.gd_buf;
        match &self.goal_yd {
            Some(v) if v.len() == gd.len() => gd.copy_from_slice(v),
            _ => gd.iter_mut().for_each(|v| *v = 0.0),
        }
        let st = &mut self.st;
        let m = self
            .moving
            .get_or_insert_with(|| dmpkit_core::MovingGoalState::from_state(st.clone()));
        // the configured goal and tau reach the drift-free state (goal g − ġ τ)
        let (inner, old) = m.parts_mut();
        inner.tau = st.tau;
        for ((g, t), ((&sg, &stg), &v)) in (inner.goal.iter_mut().zip(&mut inner.goal_target))
            .zip(st.goal.iter().zip(&st.goal_target).zip(old))
        {
            *t = stg - v * st.tau;
            if st.alpha_g.is_none() {
                *g = sg - v * st.tau;
            }
        }
        self.dmp.step_moving_goal(m, dt, gd).map_err(core_err)?;
        m.mirror_into(st);
        Ok(())
    }

    fn configure(
        &mut self,
        start: Option<Vec<f64>>,
        goal: Option<Vec<f64>>,
        tau: Option<f64>,
        amplitude: Option<Vec<f64>>,
    ) {
        if let Some(v) = start {
            self.st.start.copy_from_slice(&v);
            if self.st.t == 0.0 {
                self.st.y.copy_from_slice(&v);
            }
            self.start = v;
        }
        // With a filter on, a change while the movement runs moves only the target, which
        // the filtered value follows from the next step on (eqs. 2.15, 2.20); before the
        // start (t == 0) there is nothing to smooth and the value is set at once.
        let running = self.st.t != 0.0;
        if let Some(v) = goal {
            if !(running && self.st.alpha_g.is_some()) {
                self.st.goal.copy_from_slice(&v);
            }
            self.st.goal_target.copy_from_slice(&v);
            self.goal = v;
        }
        if let Some(v) = amplitude {
            if !(running && self.st.alpha_r.is_some()) {
                self.st.amplitude.copy_from_slice(&v);
            }
            self.st.amplitude_target.copy_from_slice(&v);
            self.amplitude = v;
        }
        if let Some(v) = tau {
            self.st.tau = v;
            self.tau = v;
        }
    }

    /// Goal filter gain α_g (eq. 2.15) or `None` (off). Switching it off makes a change
    /// still under way take effect at once (the goal jumps to the configured one).
    fn set_goal_filter(&mut self, alpha_g: Option<f64>) {
        self.st.alpha_g = alpha_g;
        if alpha_g.is_none() {
            self.st.goal.copy_from_slice(&self.goal);
        }
    }

    /// Amplitude filter gain α_r (eq. 2.20) or `None` (off); like [`Live::set_goal_filter`].
    fn set_amplitude_filter(&mut self, alpha_r: Option<f64>) {
        self.st.alpha_r = alpha_r;
        if alpha_r.is_none() {
            self.st.amplitude.copy_from_slice(&self.amplitude);
        }
    }

    /// [`Self::rollout_options`] of open_loop()'s `dt` and `duration` (each None or
    /// finite > 0).
    pub(crate) fn open_loop_options(
        &self,
        dt: Option<f64>,
        duration: Option<f64>,
    ) -> PyResult<RolloutOptions> {
        let dt = convert::positive_or_none("dt", dt)?;
        let duration = convert::positive_or_none("duration", duration)?;
        Ok(self.rollout_options(dt, duration))
    }

    fn rollout_options(&self, dt: Option<f64>, duration: Option<f64>) -> RolloutOptions {
        RolloutOptions {
            dt,
            duration,
            start: Some(self.start.clone()),
            goal: Some(self.goal.clone()),
            tau: Some(self.tau),
            amplitude: Some(self.amplitude.clone()),
            integrator: None,
            start_velocity: self.start_yd.clone(),
        }
    }

    fn state_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("start_y", self.start.clone())?;
        d.set_item("goal_y", self.goal.clone())?;
        d.set_item("amplitude", self.amplitude.clone())?;
        d.set_item("tau", self.tau)?;
        d.set_item("t", self.st.t)?;
        d.set_item("phase", self.st.phase.to_vec())?;
        d.set_item("y", self.st.y.clone())?;
        d.set_item("z", self.st.z.clone())?;
        d.set_item("yd", self.st.yd.clone())?;
        d.set_item("ydd", self.st.ydd.clone())?;
        d.set_item("goal_filter", self.st.alpha_g)?;
        d.set_item("amplitude_filter", self.st.alpha_r)?;
        d.set_item("current_goal_y", self.st.goal.clone())?;
        d.set_item("current_amplitude", self.st.amplitude.clone())?;
        d.set_item("start_yd", self.start_yd.clone())?;
        d.set_item("goal_yd", self.goal_yd.clone())?;
        Ok(d)
    }

    fn restore(&mut self, d: &Bound<'_, PyDict>) -> PyResult<()> {
        let n = self.dims();
        let get = |k: &str| -> PyResult<Bound<'_, PyAny>> {
            d.get_item(k)?
                .ok_or_else(|| PyValueError::new_err(format!("pickled state lacks {k}")))
        };
        let vec = |k: &str| -> PyResult<Vec<f64>> { vector(&get(k)?, k, n) };
        let tau = positive("tau", get("tau")?.extract()?)?;
        self.configure(
            Some(vec("start_y")?),
            Some(vec("goal_y")?),
            Some(tau),
            Some(vec("amplitude")?),
        );
        if item(d, "start_yd")?.is_some() {
            self.start_yd = Some(vec("start_yd")?);
        }
        if item(d, "goal_yd")?.is_some() {
            self.goal_yd = Some(vec("goal_yd")?);
        }
        self.reset()?;
        let t: f64 = get("t")?.extract()?;
        let phase: [f64; 2] = get("phase")?.extract()?;
        if !(t.is_finite() && phase.iter().all(|v| v.is_finite())) {
            return Err(PyValueError::new_err(
                "pickled state: non-finite time or phase",
            ));
        }
        self.st.t = t;
        self.st.phase = phase;
        self.st.y = vec("y")?;
        self.st.z = vec("z")?;
        self.st.yd = vec("yd")?;
        self.st.ydd = vec("ydd")?;
        // filters and filtered values (absent from pickles made before the filters: off)
        let present = |k: &str| -> PyResult<Option<Bound<'_, PyAny>>> { d.get_item(k) };
        let paper_gain = 0.5 * self.dmp.transformation().alpha_z;
        let off = |k: &str| -> PyResult<Option<f64>> {
            match present(k)? {
                Some(v) => filter_gain(&v, k, paper_gain),
                None => Ok(None),
            }
        };
        let (ag, ar) = (off("goal_filter")?, off("amplitude_filter")?);
        let current = |k: &str, configured: &[f64]| -> PyResult<Vec<f64>> {
            match item(d, k)? {
                Some(v) => setting(&v, k, n),
                None => Ok(configured.to_vec()),
            }
        };
        let g = current("current_goal_y", &self.goal)?;
        let a = current("current_amplitude", &self.amplitude)?;
        self.st.alpha_g = ag;
        self.st.alpha_r = ar;
        if ag.is_some() {
            self.st.goal = g;
        }
        if ar.is_some() {
            self.st.amplitude = a;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------
// Shared method bodies

/// `fit_report`: the reproduction errors of the model against the (first) demonstration
/// it learned, as a dict; `None` for a model loaded from a file.
/// The forcing-term scaling of each DOF of a model, by its Python name.
fn dof_scaling<C: CanonicalSystem, B: Basis>(dmp: &Dmp<C, B>) -> Vec<&'static str> {
    (0..dmp.dims())
        .map(|j| {
            if dmp.amplitude_scaled(j) {
                "amplitude"
            } else {
                scaling_name(dmp.scale())
            }
        })
        .collect()
}

fn fit_report_dict<'py>(
    py: Python<'py>,
    live: &AnyLive,
    o: &LearnOptions,
) -> PyResult<Option<Bound<'py, PyDict>>> {
    let Some((t, y, trim)) = each!(live, l => &l.demo) else {
        return Ok(None);
    };
    let demos = demos(t.bind(py), y.as_ref().map(|y| y.bind(py)), live.dims())?;
    let first = demos
        .first()
        .ok_or_else(|| PyValueError::new_err("no demonstration"))?;
    // Model::rollout: a local-frame model replays in world coordinates
    let replay = live
        .model()?
        .rollout(&RolloutOptions::default())
        .map_err(core_err)?;
    let o = LearnOptions {
        trim: *trim,
        ..o.clone()
    };
    let r = dmpkit_core::report::FitReport::of_learning(first, &replay, &o).map_err(core_err)?;
    let d = PyDict::new(py);
    d.set_item("position", r.position.clone())?;
    d.set_item("velocity", r.velocity.clone())?;
    d.set_item("acceleration", r.acceleration.clone())?;
    d.set_item("samples", r.samples)?;
    d.set_item("gaps", r.gaps.clone())?;
    d.set_item("hints", r.hints.clone())?;
    d.set_item("warning", r.warning())?;
    d.set_item("scaling", each!(live, l => dof_scaling(&l.dmp)))?;
    Ok(Some(d))
}

/// The `start_yd` property: the configured start velocity, or the learned one (at the
/// configured goal and τ, scaled like the movement).
fn start_yd_array<'py, C: CanonicalSystem, B: Basis>(
    py: Python<'py>,
    live: &Live<C, B>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let mut st = live.dmp.start();
    live.dmp
        .start_at(&mut st, &live.rollout_options(None, None))
        .map_err(core_err)?;
    Ok(PyArray1::from_slice(py, &st.yd))
}

fn not_learned(class: &str) -> PyErr {
    PyValueError::new_err(format!(
        "this {class} has not learned anything yet: call imitate(T, Y) first \
         (or load a model with {class}.from_json)"
    ))
}

/// The demonstrations of `imitate(T, Y)` or `imitate([(T1, Y1), …])`.
#[allow(non_snake_case)]
fn demos(
    T: &Bound<'_, PyAny>,
    Y: Option<&Bound<'_, PyAny>>,
    d: usize,
) -> PyResult<Vec<Trajectory>> {
    match Y {
        Some(Y) => Ok(vec![demo(T, Y, d, None)?]),
        None => {
            let Some(list) = items(T) else {
                return Err(PyTypeError::new_err(
                    "imitate() needs Y: call imitate(T, Y) with T of shape (P,) and Y of \
                     shape (P, n_dims), or imitate([(T1, Y1), (T2, Y2), ...])",
                ));
            };
            if list.is_empty() {
                return Err(PyValueError::new_err(
                    "imitate() got an empty list: no demonstration given",
                ));
            }
            list.iter()
                .enumerate()
                .map(
                    |(i, item)| match items(item).unwrap_or_default().as_slice() {
                        [t, y] => demo(t, y, d, Some(i)),
                        _ => Err(PyTypeError::new_err(format!(
                            "demonstration {} must be a (T, Y) pair",
                            i + 1
                        ))),
                    },
                )
                .collect()
        }
    }
}

/// Demonstrations of fewer values than this are learned from the numpy data in place,
/// holding the GIL (so no Python thread can write into the arrays meanwhile); longer ones
/// are copied and learned without the GIL, which other threads then get.
const IN_PLACE_VALUES: usize = 100_000;

/// `f` of the data of contiguous (C order) float64 arrays `T` (P,) and `Y` (P, d) (or (P,)
/// for d = 1) of fewer than [`IN_PLACE_VALUES`] values, borrowed, not copied; `None` for
/// anything else. The values are not checked: learning validates them.
#[allow(non_snake_case)]
fn with_arrays<R>(
    T: &Bound<'_, PyAny>,
    Y: &Bound<'_, PyAny>,
    d: usize,
    f: impl FnOnce(&[f64], &[f64]) -> R,
) -> Option<R> {
    let t = T.cast::<numpy::PyArray1<f64>>().ok()?.try_readonly().ok()?;
    let y = Y
        .cast::<numpy::PyArrayDyn<f64>>()
        .ok()?
        .try_readonly()
        .ok()?;
    // ndarray's as_slice: C order only (numpy's also takes Fortran order)
    let (tv, yv) = (t.as_array(), y.as_array());
    let (ts, ys) = (tv.as_slice()?, yv.as_slice()?);
    if ys.len() >= IN_PLACE_VALUES {
        return None;
    }
    convert::samples_of(yv.shape(), ts.len(), d).then(|| f(ts, ys))
}

#[allow(non_snake_case)]
fn demo(
    T: &Bound<'_, PyAny>,
    Y: &Bound<'_, PyAny>,
    d: usize,
    index: Option<usize>,
) -> PyResult<Trajectory> {
    let tag = |s: &str| match index {
        Some(i) => format!("demonstration {}: {s}", i + 1),
        None => s.to_string(),
    };
    let t = array(T, &tag("T"))?;
    let y = array(Y, &tag("Y"))?;
    let t = convert::times(t, &tag("T"))?;
    let p = t.len();
    if !convert::samples_of(&y.shape, p, d) {
        let cols_hint = match y.shape.as_slice() {
            [_, c] if *c != d => format!(" (this DMP has n_dims={d})"),
            _ => String::new(),
        };
        return Err(PyValueError::new_err(tag(&format!(
            "Y must have shape ({p}, {d}) to match T of shape ({p},), got shape {}{cols_hint}",
            shape_str(&y.shape)
        ))));
    }
    // not validated here: learning validates every demonstration (naming it) anyway
    Ok(Trajectory {
        names: (1..=d).map(|j| format!("y{j}")).collect(),
        t,
        y: y.data,
        yd: None,
        ydd: None,
    })
}

fn weights_array<'py, C: CanonicalSystem, B: Basis>(
    py: Python<'py>,
    dmp: &Dmp<C, B>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    matrix(py, dmp.weights_flat(), [dmp.dims(), dmp.n_basis()])
}

fn set_weights<C: CanonicalSystem, B: Basis>(
    dmp: &mut Dmp<C, B>,
    value: &Bound<'_, PyAny>,
) -> PyResult<()> {
    let (d, n) = (dmp.dims(), dmp.n_basis());
    let a = array(value, "weights")?;
    let ok = a.shape == [d, n] || (d == 1 && a.shape == [n]);
    if !ok {
        return Err(PyValueError::new_err(format!(
            "weights must have shape ({d}, {n}) (n_dims × n_basis), got shape {}",
            shape_str(&a.shape)
        )));
    }
    dmp.set_weights(&a.data).map_err(core_err)
}

/// A number for a message: plain in [1e-4, 1e15), else in exponent notation.
fn short(v: f64) -> String {
    if v == 0.0 || (1e-4..1e15).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// A step or rollout that left the range of double precision (the core returns it as is);
/// the words of `Model::rollout`'s error.
fn overflow(what: &str, t: f64, hint: &str) -> PyErr {
    let t = short(if t.abs() < 1e9 {
        (t * 1e6).round() / 1e6
    } else {
        t
    });
    PyValueError::new_err(format!(
        "the {what} overflows double precision at t = {t} s: the model's weights or the goal \
         and amplitude are too large{hint}"
    ))
}

/// The scratch of `step()` (capacity n_dims: stepping allocates nothing): `coupling_t`
/// and a measured state `(y, yd)`.
pub(crate) struct StepBufs {
    ct: Vec<f64>,
    meas: (Vec<f64>, Vec<f64>),
}

impl StepBufs {
    pub(crate) fn new(n: usize) -> Self {
        StepBufs {
            ct: Vec::with_capacity(n),
            meas: (Vec::with_capacity(n), Vec::with_capacity(n)),
        }
    }
}

pub(crate) type StepOut<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

/// `step()`'s holding arguments: both or neither.
fn holding_arg<'a>(
    holding: Option<&'a mut holding::PyHolding>,
    y_actual: Option<&Bound<'_, PyAny>>,
    dims: usize,
) -> PyResult<Option<&'a mut dmpkit_core::coupling::Holding>> {
    match (holding, given(y_actual)) {
        (None, None) => Ok(None),
        (Some(h), Some(ya)) => Ok(Some(h.for_step(dims, ya)?)),
        (Some(_), None) => Err(PyValueError::new_err(
            "holding needs y_actual, the measured position (one value per DOF)",
        )),
        (None, Some(_)) => Err(PyValueError::new_err(
            "y_actual is the measured position for holding: pass holding=Holding(n_dims) too",
        )),
    }
}

/// The `current_y` / `current_yd` setters: one part of a measured state.
fn set_measured_part(
    st: Option<&mut dmpkit_core::State>,
    kind: &str,
    (yb, ydb): &mut (Vec<f64>, Vec<f64>),
    y: Option<&Bound<'_, PyAny>>,
    yd: Option<&Bound<'_, PyAny>>,
) -> PyResult<()> {
    let st = st.ok_or_else(|| not_learned(kind))?;
    apply_measured(st, y, yd, (yb, ydb))
}

/// A running state's time set from Python: finite and ≥ 0.
fn time_arg(t: f64) -> PyResult<f64> {
    if t.is_finite() && t >= 0.0 {
        Ok(t)
    } else {
        Err(PyValueError::new_err(format!(
            "t must be finite and >= 0, got {t}"
        )))
    }
}

/// Puts a measured position and/or velocity (either may be None: the state's own) into
/// the running state before a step (closed loop); the state is unchanged on an error.
fn apply_measured(
    st: &mut dmpkit_core::State,
    y: Option<&Bound<'_, PyAny>>,
    yd: Option<&Bound<'_, PyAny>>,
    bufs: (&mut Vec<f64>, &mut Vec<f64>),
) -> PyResult<()> {
    let (y, yd) = (given(y), given(yd));
    if y.is_none() && yd.is_none() {
        return Ok(());
    }
    let d = st.dims();
    let (yb, ydb) = bufs;
    match y {
        Some(o) => vector_into(o, "y", yb, d)?,
        None => {
            yb.clear();
            yb.extend_from_slice(&st.y);
        }
    }
    match yd {
        Some(o) => vector_into(o, "yd", ydb, d)?,
        None => {
            ydb.clear();
            ydb.extend_from_slice(&st.yd);
        }
    }
    st.set_measured(yb, ydb).map_err(core_err)
}

/// step()'s arrays after a moving-goal or limited step (an error when not finite).
fn motion_out<'py>(py: Python<'py>, st: &State) -> PyResult<StepOut<'py>> {
    if !st
        .y
        .iter()
        .chain(&st.yd)
        .chain(&st.ydd)
        .all(|v| v.is_finite())
    {
        return Err(overflow("step", st.t, " (reset() to start over)"));
    }
    Ok((
        PyArray1::from_slice(py, &st.y),
        PyArray1::from_slice(py, &st.yd),
        PyArray1::from_slice(py, &st.ydd),
    ))
}

/// What `step()` of either model class is given besides the class's own coupling terms:
/// the step `dt`, `(coupling_t, coupling_c)`, a measured state `(y, yd)` and the
/// `y_actual` of holding.
#[derive(Clone, Copy)]
struct StepArgs<'a, 'py> {
    dt: f64,
    coupling: (Option<&'a Bound<'py, PyAny>>, f64),
    measured: (Option<&'a Bound<'py, PyAny>>, Option<&'a Bound<'py, PyAny>>),
    y_actual: Option<&'a Bound<'py, PyAny>>,
}

/// `step()` of either model class once the class has made its own coupling terms
/// (`terms`: obstacles or frequency locking): the motion's allocation-free step when
/// nothing couples into it, else the measured state, the holding feedback and the
/// coupled step (`flush_phase`: discrete).
fn step_measured<'py, 'h, C: CanonicalSystem, B: Basis>(
    py: Python<'py>,
    (live, bufs): (&mut Live<C, B>, &mut StepBufs),
    args: StepArgs<'_, 'py>,
    holding: Option<&'h mut holding::PyHolding>,
    flush_phase: bool,
    terms: holding::Terms<'h>,
) -> PyResult<StepOut<'py>> {
    let StepArgs {
        dt,
        coupling,
        measured: (y, yd),
        y_actual,
    } = args;
    let coupled = [coupling.0, y, yd].iter().any(|o| given(*o).is_some())
        || coupling.1 != 0.0
        || holding.is_some()
        || terms.avoid.is_some()
        || terms.lock.is_some();
    if let Some(r) = live.step_motion(dt, coupled) {
        return r.and_then(|()| motion_out(py, &live.st));
    }
    let (yb, ydb) = &mut bufs.meas;
    apply_measured(&mut live.st, y, yd, (yb, ydb))?;
    let terms = holding::Terms {
        hold: holding_arg(holding, y_actual, live.dims())?,
        ..terms
    };
    step_live(py, live, &mut bufs.ct, dt, coupling, flush_phase, terms)
}

fn step_live<'py, C: CanonicalSystem, B: Basis>(
    py: Python<'py>,
    live: &mut Live<C, B>,
    ct_buf: &mut Vec<f64>,
    dt: f64,
    (coupling_t, coupling_c): (Option<&Bound<'py, PyAny>>, f64),
    flush_phase: bool,
    terms: holding::Terms<'_>,
) -> PyResult<StepOut<'py>> {
    if !coupling_c.is_finite() {
        return Err(PyValueError::new_err(format!(
            "coupling_c must be finite, got {coupling_c}"
        )));
    }
    let ct: &[f64] = match coupling_t {
        None => &[],
        Some(obj) => {
            vector_into(obj, "coupling_t", ct_buf, live.dims())?;
            ct_buf
        }
    };
    let present = terms.present();
    holding::step_terms(&live.dmp, &mut live.st, dt, (ct, coupling_c), terms).map_err(core_err)?;
    // Work-around for the core: the decaying phase x of a discrete DMP that keeps running
    // long after its end (t ≳ 85 τ) reaches the subnormal range and stays there (Euler's
    // x·(1 − α_x dt/τ) rounds back to the smallest subnormal), which makes every later
    // step ~4× slower. Below 1e-300 the forcing term x·f is far under one ulp of any
    // position, so flushing x to 0 changes no result.
    if flush_phase && live.st.phase[0].abs() < 1e-300 {
        live.st.phase[0] = 0.0;
    }
    let st = &live.st;
    if !st
        .y
        .iter()
        .chain(&st.yd)
        .chain(&st.ydd)
        .all(|v| v.is_finite())
    {
        return Err(overflow("step", st.t, &holding::hint(present)));
    }
    Ok((
        PyArray1::from_slice(py, &st.y),
        PyArray1::from_slice(py, &st.yd),
        PyArray1::from_slice(py, &st.ydd),
    ))
}

fn open_loop_live<'py, C, B>(
    py: Python<'py>,
    live: &Live<C, B>,
    dt: Option<f64>,
    duration: Option<f64>,
    derivatives: bool,
    avoid: Option<dmpkit_core::coupling::ObstacleAvoidance>,
    limits: Option<dmpkit_core::limits::Limits>,
) -> PyResult<Bound<'py, PyTuple>>
where
    C: CanonicalSystem + Sync,
    B: Basis + Sync,
{
    let o = live.open_loop_options(dt, duration)?;
    let dmp = &live.dmp;
    let gd = live.goal_yd.as_deref();
    if gd.is_some() && (avoid.is_some() || limits.is_some()) {
        return Err(sequence::goal_velocity_conflict());
    }
    let hint = if avoid.is_some() {
        " (or the obstacles' gamma / beta)"
    } else {
        ""
    };
    let tr = py
        .detach(|| match (avoid, limits) {
            (None, None) => match gd {
                None => dmp.rollout(&o),
                Some(v) => sequence::rollout_moving_goal(dmp, &o, v),
            },
            (Some(mut a), None) => dmp.rollout_with(&o, &mut [&mut a], |_, _| {}),
            (avoid, Some(mut l)) => {
                let mut a = avoid;
                let others: &mut [&mut dyn dmpkit_core::coupling::CouplingTerm] = match &mut a {
                    Some(a) => &mut [a],
                    None => &mut [],
                };
                dmp.rollout_limited(&o, &mut l, others)
                    .map(|r| r.trajectory)
            }
        })
        // every core rollout ends with one finiteness check (Error::Overflow)
        .map_err(|e| match e {
            dmpkit_core::Error::Overflow { t, .. } => overflow("rollout", t, hint),
            e => core_err(e),
        })?;
    trajectory_tuple(py, tr, derivatives)
}

/// A rollout as open_loop returns it: (T, Y), or (T, Y, YD, YDD) with `derivatives`.
pub(crate) fn trajectory_tuple<'py>(
    py: Python<'py>,
    tr: dmpkit_core::Trajectory,
    derivatives: bool,
) -> PyResult<Bound<'py, PyTuple>> {
    let (p, d) = (tr.len(), tr.dims());
    let t = PyArray1::from_vec(py, tr.t).into_any();
    let mat =
        |v: Vec<f64>| -> PyResult<Bound<'py, PyAny>> { Ok(matrix(py, v, [p, d])?.into_any()) };
    let y = mat(tr.y)?;
    if derivatives {
        let yd = mat(tr.yd.unwrap_or_else(|| vec![0.0; p * d]))?;
        let ydd = mat(tr.ydd.unwrap_or_else(|| vec![0.0; p * d]))?;
        PyTuple::new(py, [t, y, yd, ydd])
    } else {
        PyTuple::new(py, [t, y])
    }
}

/// The velocity and acceleration limits of open_loop (None when neither is given).
fn limits_arg<C: CanonicalSystem, B: Basis>(
    live: &Live<C, B>,
    dt: Option<f64>,
    max_velocity: Option<&Bound<'_, PyAny>>,
    max_acceleration: Option<&Bound<'_, PyAny>>,
) -> PyResult<Option<dmpkit_core::limits::Limits>> {
    let d = live.dims();
    let v = vec_arg(max_velocity, "max_velocity", d)?;
    let a = vec_arg(max_acceleration, "max_acceleration", d)?;
    let (v, a) = match (v, a, &live.limits) {
        // none given: the configured ones
        (None, None, Some(l)) => (
            Some(l.max_velocity().to_vec()),
            Some(l.max_acceleration().to_vec()),
        ),
        (None, None, None) => return Ok(None),
        (v, a, _) => (v, a),
    };
    let dt = dt.unwrap_or(live.dmp.dt());
    dmpkit_core::limits::Limits::new(d, v.unwrap_or_default(), a.unwrap_or_default(), dt)
        .map(Some)
        .map_err(core_err)
}

/// configure()'s `max_velocity` and `max_acceleration`: not given = unchanged, None = off.
fn limits_config<C: CanonicalSystem, B: Basis>(
    live: &mut Live<C, B>,
    max_velocity: FilterArg<'_, '_>,
    max_acceleration: FilterArg<'_, '_>,
) -> PyResult<()> {
    let d = live.dims();
    let now = |arg: FilterArg<'_, '_>, name: &str, had: Option<&[f64]>| -> PyResult<Vec<f64>> {
        Ok(match keyword(arg, |v| setting(v, name, d))? {
            None => had.map(<[f64]>::to_vec).unwrap_or_default(),
            Some(v) => v.unwrap_or_default(),
        })
    };
    let l = live.limits.as_ref();
    let v = now(max_velocity, "max_velocity", l.map(|l| l.max_velocity()))?;
    let a = now(
        max_acceleration,
        "max_acceleration",
        l.map(|l| l.max_acceleration()),
    )?;
    if l.is_some_and(|l| l.max_velocity() == v && l.max_acceleration() == a) {
        return Ok(());
    }
    live.limits = if v.is_empty() && a.is_empty() {
        None
    } else {
        Some(dmpkit_core::limits::Limits::new(d, v, a, live.dmp.dt()).map_err(core_err)?)
    };
    live.limits_ready = false;
    Ok(())
}

fn vec_arg(obj: Option<&Bound<'_, PyAny>>, name: &str, d: usize) -> PyResult<Option<Vec<f64>>> {
    given(obj).map(|o| setting(o, name, d)).transpose()
}

/// Largest |start|, |goal| or amplitude accepted: beyond it the spring term
/// α_z·β_z·(g − y) overflows double precision and every step would fail.
const MAX_SETTING: f64 = 1e300;

/// A start, goal or amplitude: one value per DOF, each at most `MAX_SETTING` in magnitude.
fn setting(obj: &Bound<'_, PyAny>, name: &str, d: usize) -> PyResult<Vec<f64>> {
    let v = vector(obj, name, d)?;
    if let Some((k, x)) = v.iter().enumerate().find(|(_, x)| x.abs() > MAX_SETTING) {
        return Err(PyValueError::new_err(format!(
            "{name}[{k}] = {} is too large: at most 1e300 in magnitude (the DMP's spring \
             term would overflow double precision)",
            short(*x)
        )));
    }
    Ok(v)
}

fn reduce<'py, T: pyo3::PyTypeInfo>(
    py: Python<'py>,
    opts: &Options,
    kind: Kind,
    live: Option<&AnyLive>,
) -> PyResult<Bound<'py, PyTuple>> {
    let model_json = live.map(AnyLive::json).transpose()?;
    let state = live.map(|l| each!(l, l => l.state_dict(py))).transpose()?;
    let st = PyDict::new(py);
    st.set_item("kind", kinds::kind_key(kind))?;
    st.set_item("options", opts.to_dict(py)?)?;
    st.set_item("model", model_json)?;
    st.set_item("state", state)?;
    let args = PyTuple::new(py, [opts.n_dims])?.into_any();
    convert::reduce_tuple::<T>(py, args, Some(st.into_any()))
}

/// Options (and whether they name the scaling), model JSON and running state out of a
/// pickled state dict.
type Unpickled<'py> = (Options, bool, Option<String>, Option<Bound<'py, PyDict>>);

fn unpickle<'py>(state: &Bound<'py, PyAny>) -> PyResult<Unpickled<'py>> {
    let d = state_dict(state)?;
    let opts = sub(d, "options", "options")?
        .ok_or_else(|| PyValueError::new_err("pickled state lacks options"))?;
    let (opts, scaling_given) = Options::from_dict(&opts)?;
    let model = item(d, "model")?
        .map(|m| m.extract::<String>())
        .transpose()?;
    let run = sub(d, "state", "running state")?;
    Ok((opts, scaling_given, model, run))
}

/// The pickled options must describe the pickled model (else `n_dims`, `n_basis`, `dt`,
/// `integrator` and `scaling` would report other values than the model runs with).
/// Options without a scaling (pickled before the option existed) take the model's.
fn same_shape<C: CanonicalSystem, B: Basis>(
    o: &mut Options,
    scaling_given: bool,
    dmp: &Dmp<C, B>,
    n_basis: usize,
) -> PyResult<()> {
    if !scaling_given {
        o.scaling = Some(dmp.scale());
    }
    if o.scaling.is_some_and(|s| s != dmp.scale()) {
        return Err(PyValueError::new_err(format!(
            "pickled options (scaling={}) do not match the pickled model (scaling={})",
            option_name(o.scaling),
            scaling_name(dmp.scale())
        )));
    }
    let m = (dmp.dims(), n_basis, dmp.dt(), dmp.integrator());
    // dt went through JSON text: equal up to rounding
    let same_dt = (o.dt - m.2).abs() <= 1e-12 * m.2;
    if (o.n_dims, o.n_basis, o.integrator) != (m.0, m.1, m.3) || !same_dt {
        return Err(PyValueError::new_err(format!(
            "pickled options (n_dims={}, n_basis={}, dt={}, integrator={}) do not match the \
             pickled model (n_dims={}, n_basis={}, dt={}, integrator={})",
            o.n_dims,
            o.n_basis,
            short(o.dt),
            integrator_name(o.integrator),
            m.0,
            m.1,
            short(m.2),
            integrator_name(m.3)
        )));
    }
    Ok(())
}

/// Parses a model file of any non-pose kind (a discrete one with the final velocity its
/// file keeps, docs/MODEL.md §12); pose files are sent to CartesianDMP.
fn load_model(s: &str) -> PyResult<AnyLive> {
    if dmpkit_core::model::is_pose_file(s) {
        return Err(PyValueError::new_err(
            "the model file holds a Cartesian pose DMP: load it with CartesianDMP.from_json \
             (or dmpkit.from_json)",
        ));
    }
    if dmpkit_core::model::is_final_velocity_file(s) {
        let fv = dmpkit_core::FinalVelocityDmp::from_json(s).map_err(core_err)?;
        let mut l = Live::new(fv.dmp().clone());
        l.keep_final_velocity(Some(fv.goal_velocity().to_vec()));
        return Ok(AnyLive::Discrete(l));
    }
    Ok(AnyLive::new(Model::from_json(s).map_err(core_err)?))
}

/// A filter keyword of configure(): `Some(None)` when not given (the signature's
/// default: unchanged), `None` for an explicit None (off), else the value.
type FilterArg<'a, 'py> = Option<Option<&'a Bound<'py, PyAny>>>;

/// The new setting of a keyword of configure() whose None means off: `None` = leave it
/// (not given), `Some(None)` = off, `Some(Some(v))` = the value `read` makes of it.
fn keyword<T>(
    arg: FilterArg<'_, '_>,
    read: impl FnOnce(&Bound<'_, PyAny>) -> PyResult<T>,
) -> PyResult<Option<Option<T>>> {
    match arg {
        Some(None) => Ok(None),
        None => Ok(Some(None)),
        Some(Some(v)) => read(v).map(|x| Some(Some(x))),
    }
}

/// The new setting of a filter keyword: `None` = leave it, `Some(None)` = off,
/// `Some(Some(α))` = on with gain α (True: `α_z / 2`, the paper's choice).
fn filter_arg(arg: FilterArg<'_, '_>, name: &str, alpha_z: f64) -> PyResult<Option<Option<f64>>> {
    Ok(keyword(arg, |v| filter_gain(v, name, 0.5 * alpha_z))?.map(Option::flatten))
}

/// configure()'s `start_yd`: not given = unchanged, None = the learned start velocity
/// (scaled with the movement), else one velocity per DOF. Applied to the running state
/// when the movement has not started (t == 0), as a new start is.
fn start_velocity_arg<C: CanonicalSystem, B: Basis>(
    live: &mut Live<C, B>,
    arg: FilterArg<'_, '_>,
    d: usize,
) -> PyResult<()> {
    let Some(v) = keyword(arg, |v| setting(v, "start_yd", d))? else {
        return Ok(());
    };
    live.start_yd = v;
    if live.st.t == 0.0 {
        live.reset()?;
    }
    Ok(())
}

/// The value assigned to a filter property: None = off, else as in configure().
fn setter_gain(v: Option<&Bound<'_, PyAny>>, name: &str, alpha_z: f64) -> PyResult<Option<f64>> {
    Ok(v.map(|v| filter_gain(v, name, 0.5 * alpha_z))
        .transpose()?
        .flatten())
}

/// A discrete DMP's amplitude means something only for DOFs scaled by it.
fn amplitude_scaling<C: CanonicalSystem, B: Basis>(dmp: &Dmp<C, B>) -> PyResult<()> {
    if (0..dmp.dims()).any(|j| dmp.amplitude_scaled(j)) {
        return Ok(());
    }
    Err(PyValueError::new_err(format!(
        "amplitude applies to DOFs scaled by their amplitude (eq. 2.19) only: every DOF of \
         this DiscreteDMP scales with goal_y - start_y (scaling='{}')",
        scaling_name(dmp.scale())
    )))
}

/// `__repr__` of a model class: `class(n_dims=…, n_basis=…, dt=…, <timing>,
/// integrator=…<extra>)` once learned (`timing`: `tau=…` or `period=…`), `not imitated`
/// at the end before; `kind=…` first for a kind other than the class's default
/// (`(kind, default)`).
fn model_repr(
    class: &str,
    o: &Options,
    (kind, default): (Kind, Kind),
    timing: Option<String>,
    extra: &str,
) -> String {
    let kind = if kind == default {
        String::new()
    } else {
        format!("kind='{}', ", kinds::kind_key(kind))
    };
    let (n, b, dt, i) = (o.n_dims, o.n_basis, o.dt, integrator_name(o.integrator));
    match timing {
        Some(t) => format!("{class}({kind}n_dims={n}, n_basis={b}, dt={dt}, {t}, integrator='{i}'{extra})"),
        None => format!("{class}({kind}n_dims={n}, n_basis={b}, dt={dt}, integrator='{i}'{extra}, not imitated)"),
    }
}

// ---------------------------------------------------------------------------------------
// DiscreteDMP

/// The `#[pymethods]` of a model class (`DiscreteDMP`, `RhythmicDMP`): the methods both
/// classes expose, written once here (those whose docstrings differ take them from
/// `docs`), then the class's own (`$own`). `$ty` is the Rust type, `$name` the Python
/// class name of its messages, `$default` the kind its constructor learns by default
/// (discrete or rhythmic: the family of kinds it holds) and `$other` the class of the
/// other family. The class provides `with_loaded` (a loaded model) and `unpickled` (its
/// own fields and checks of a pickled state).
macro_rules! model_pymethods {
    ($ty:ident, $name:literal, $default:path, $other:literal, docs {
         reset { $(#[$reset:meta])* }
         get_tau { $(#[$get_tau:meta])* }
         get_goal_y { $(#[$get_goal_y:meta])* }
         get_start_y { $(#[$get_start_y:meta])* }
         get_goal_filter { $(#[$get_goal_filter:meta])* }
         current_goal_y { $(#[$current_goal_y:meta])* }
         phase { $(#[$phase:meta])* }
         fit_report { $(#[$fit_report:meta])* }
         kind { $(#[$kind:meta])* }
         to_json { $(#[$to_json:meta])* }
         from_json { $(#[$from_json:meta])* }
         start_yd { $(#[$start_yd:meta])* }
     }, { $($own:tt)* }) => {
        impl $ty {
            pub(crate) fn live(&self) -> PyResult<&AnyLive> {
                self.live.as_ref().ok_or_else(|| not_learned($name))
            }
            fn live_mut(&mut self) -> PyResult<&mut AnyLive> {
                self.live.as_mut().ok_or_else(|| not_learned($name))
            }
        }

        #[pymethods]
        impl $ty {
            /// Weights, a float64 array of shape (n_dims, n_basis) (a copy: assign to change them).
            #[getter]
            fn get_weights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
                each!(self.live()?, l => weights_array(py, &l.dmp))
            }

            #[setter]
            fn set_weights(&mut self, value: &Bound<'_, PyAny>) -> PyResult<()> {
                each!(self.live_mut()?, l => set_weights(&mut l.dmp, value))
            }

            #[setter]
            fn set_tau(&mut self, v: f64) -> PyResult<()> {
                let v = positive("tau", v)?;
                self.live_mut()?.configure(None, None, Some(v), None);
                Ok(())
            }

            #[setter]
            fn set_goal_y(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
                let live = self.live_mut()?;
                let g = setting(v, "goal_y", live.dims())?;
                live.configure(None, Some(g), None, None);
                Ok(())
            }

            #[setter]
            fn set_start_y(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
                let live = self.live_mut()?;
                let s = setting(v, "start_y", live.dims())?;
                live.configure(Some(s), None, None, None);
                Ok(())
            }

            #[setter]
            fn set_goal_filter(&mut self, v: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
                let alpha_z = self.opts.alpha_z;
                let live = self.live_mut()?;
                let g = setter_gain(v, "goal_filter", alpha_z)?;
                live.set_goal_filter(g);
                Ok(())
            }

            /// Position of the running state, shape (n_dims,).
            #[getter]
            fn current_y<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
                Ok(PyArray1::from_slice(py, &self.live()?.st().y))
            }

            /// Velocity of the running state, shape (n_dims,).
            #[getter]
            fn current_yd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
                Ok(PyArray1::from_slice(py, &self.live()?.st().yd))
            }

            /// Time of the running state since reset(), s.
            #[getter]
            fn t(&self) -> PyResult<f64> {
                Ok(self.live()?.st().t)
            }

            /// Sets the running state's position (a measured one: the next step() integrates from
            /// it), shape (n_dims,).
            #[setter]
            fn set_current_y(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
                let $ty { live, bufs, .. } = self;
                set_measured_part(
                    live.as_mut().map(AnyLive::st_mut),
                    $name,
                    &mut bufs.meas,
                    Some(v),
                    None,
                )
            }

            /// Sets the running state's velocity (a measured one), shape (n_dims,).
            #[setter]
            fn set_current_yd(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
                let $ty { live, bufs, .. } = self;
                set_measured_part(
                    live.as_mut().map(AnyLive::st_mut),
                    $name,
                    &mut bufs.meas,
                    None,
                    Some(v),
                )
            }

            /// Sets the running state's time, s (finite, ≥ 0).
            #[setter]
            fn set_t(&mut self, t: f64) -> PyResult<()> {
                self.live_mut()?.st_mut().t = time_arg(t)?;
                Ok(())
            }

            /// Number of DOFs.
            #[getter]
            fn n_dims(&self) -> usize {
                self.opts.n_dims
            }

            /// Kernels per DOF.
            #[getter]
            fn n_basis(&self) -> usize {
                self.opts.n_basis
            }

            /// Integration step, s.
            #[getter]
            fn dt(&self) -> f64 {
                self.opts.dt
            }

            /// "euler" or "rk4" (settable). The weights were fitted with the phase of the integrator
            /// given at imitate() time; to learn for RK4, pass integrator="rk4" to the constructor.
            #[getter]
            fn get_integrator(&self) -> &'static str {
                integrator_name(self.opts.integrator)
            }

            #[setter]
            fn set_integrator(&mut self, v: String) -> PyResult<()> {
                let i = parse_integrator(&v)?;
                self.opts.integrator = i;
                if let Some(l) = self.live.as_mut() {
                    each!(l, l => l.dmp.set_integrator(i));
                }
                Ok(())
            }

            /// Whether a model has been learned (imitate) or loaded (from_json).
            #[getter]
            fn imitated(&self) -> bool {
                self.live.is_some()
            }

            fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
                reduce::<Self>(py, &self.opts, self.kind, self.live.as_ref())
            }

            $(#[$reset])*
            fn reset(&mut self) -> PyResult<()> {
                self.live_mut()?.reset()
            }

            $(#[$get_tau])*
            #[getter]
            fn get_tau(&self) -> PyResult<f64> {
                Ok(each!(self.live()?, l => l.tau))
            }

            $(#[$get_goal_y])*
            #[getter]
            fn get_goal_y<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
                Ok(each!(self.live()?, l => PyArray1::from_slice(py, &l.goal)))
            }

            $(#[$get_start_y])*
            #[getter]
            fn get_start_y<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
                Ok(each!(self.live()?, l => PyArray1::from_slice(py, &l.start)))
            }

            $(#[$get_goal_filter])*
            #[getter]
            fn get_goal_filter(&self) -> PyResult<Option<f64>> {
                Ok(self.live()?.st().alpha_g)
            }

            $(#[$current_goal_y])*
            #[getter]
            fn current_goal_y<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
                Ok(PyArray1::from_slice(py, &self.live()?.st().goal))
            }

            $(#[$phase])*
            #[getter]
            fn phase(&self) -> PyResult<f64> {
                Ok(each!(self.live()?, l => l.dmp.canonical().phase(l.st.phase)))
            }

            $(#[$fit_report])*
            #[getter]
            fn fit_report<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
                fit_report_dict(py, self.live()?, &self.opts.learn(false))
            }

            $(#[$kind])*
            #[getter]
            fn kind(&self) -> &'static str {
                kinds::kind_key(self.kind)
            }

            $(#[$to_json])*
            fn to_json(&self) -> PyResult<String> {
                self.live()?.json()
            }

            $(#[$from_json])*
            #[staticmethod]
            fn from_json(s: String) -> PyResult<Self> {
                let live = load_model(&s)?;
                if kinds::is_discrete(live.kind()) != kinds::is_discrete($default) {
                    return Err(PyValueError::new_err(format!(
                        "the model file holds a {} DMP: load it with {}.from_json",
                        kinds::kind_name(live.kind()),
                        $other
                    )));
                }
                Ok(Self::with_loaded(live))
            }

            $(#[$start_yd])*
            #[getter]
            fn start_yd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
                let live = self.live()?;
                if let (Some(f), AnyLive::LocalFrame(l, _)) = (live.local_frame()?, live) {
                    return kinds::local_start_yd(py, &f, l);
                }
                each!(live, l => start_yd_array(py, l))
            }

            fn __setstate__(&mut self, state: &Bound<'_, PyAny>) -> PyResult<()> {
                let discrete = kinds::is_discrete($default);
                let (mut opts, live, kind) = kinds::unpickle_live(state, discrete, $name)?;
                self.unpickled(&mut opts, live.as_ref())?;
                self.bufs = StepBufs::new(opts.n_dims);
                self.opts = opts;
                self.live = live;
                self.kind = kind;
                Ok(())
            }

            $($own)*
        }
    };
}

/// Discrete (point-attractor) DMP, Ijspeert et al. 2013 eqs. 2.1–2.4.
///
/// DiscreteDMP(n_dims, n_basis=20, dt=0.001, alpha_z=25.0, integrator="exponential",
///             regression="least_squares", *, beta_z=None, alpha_x=None, alpha_v=None,
///             ridge=1e-9, overlap=None, rest_kernel=True, scaling=None,
///             final_velocity=False, canonical="exponential", local_frame=False)
///
/// n_dims: number of degrees of freedom D. n_basis: Gaussian kernels per DOF N.
/// dt: integration step (s); demonstrations are resampled to it. alpha_z: spring gain
/// (beta_z defaults to alpha_z / 4, alpha_x to 3). integrator: "exponential" (the
/// default: the spring-damper solved exactly over each step), "euler" (the paper's) or
/// "rk4". regression: "least_squares" (the default: global least squares with relative
/// ridge `ridge`) or "lwr" (locally weighted regression, eq. 2.14). overlap: kernel width
/// as each kernel's activation at its neighbour's centre (default 0.5). rest_kernel: a
/// zero-weight kernel past the end, so the forcing term fades out after tau.
/// scaling: what multiplies the forcing term. None (the default, also "auto"): g − y0
/// per DOF, and the amplitude for a DOF that ends where it starts (the `dof_scaling`
/// property says which DOF got which). "goal_offset": g − y0 for every DOF (eq. 2.3; the
/// movement stretches with a new goal; cannot learn a DOF that ends where it starts).
/// "normalized": (g − y0) / (|g_fit − y0_fit| + 1e-4) (eq. 2.18; learns such a DOF, but a
/// new goal far from a start it nearly returned to magnifies the movement, the paper's
/// warning). "amplitude": A = max y − min y of the demonstration per DOF (eq. 2.19;
/// independent of the goal: learns closed loops, and the `amplitude` property scales them).
///
/// final_velocity=True: imitate() keeps the demonstrations' final velocity in the model
/// (docs/MODEL.md §12): goal_yd is it, goal_y the goal reached at tau; to_json() writes it
/// (the `goal_velocity` field), from_json() and pickle read it. Off by default.
///
/// canonical, local_frame: the model kind (`dmp learn --canonical ... --local-frame`).
/// canonical="exponential" (eq. 2.2, the default) or "second_order" (eqs. 2.16–2.17,
/// gain alpha_v, default alpha_z; no alpha_x). local_frame=True (exponential only, 2 or 3
/// DOFs, amplitude scaling): learned in a start-to-goal frame (paper section 3.4), a new
/// start/goal rotates and scales the movement; it runs with open_loop() only. The
/// combinations the command line tool refuses are a ValueError.
///
/// Learn with imitate(T, Y), change start/goal/duration with configure(...), then either
/// run the whole movement with open_loop() or drive it step by step with reset() and
/// step(). configure(goal_filter=...) smooths goal changes made while step() runs
/// (eq. 2.15).
#[pyclass(module = "dmpkit", name = "DiscreteDMP")]
pub struct PyDiscrete {
    opts: Options,
    /// Discrete, SecondOrder or LocalFrame (the `kind`).
    live: Option<AnyLive>,
    /// The model kind that imitate() learns (`canonical`, `local_frame`).
    kind: Kind,
    bufs: StepBufs,
    /// The kernels and buffers of the last fit's options, and the demonstration's copy
    /// (a cache: refitting with the same options allocates almost nothing).
    learner: Option<DiscreteLearner>,
    dof_names: Vec<String>,
    /// imitate() keeps the demonstrations' final velocity (docs/MODEL.md §12).
    final_velocity: bool,
}

/// The options of a loaded model (`alpha_x` of the exponential canonical system).
fn options_of(live: &AnyLive) -> Options {
    let mut o = match live {
        AnyLive::Discrete(l) | AnyLive::LocalFrame(l, _) => {
            Options::of_model(&l.dmp, Some(l.dmp.canonical().alpha_x))
        }
        AnyLive::SecondOrder(l) => Options {
            alpha_v: Some(l.dmp.canonical().alpha_v),
            ..Options::of_model(&l.dmp, None)
        },
        l => each!(l, l => Options::of_model(&l.dmp, None)),
    };
    o.n_basis = live.n_basis();
    o
}

impl PyDiscrete {
    /// A loaded model of a discrete kind (with the final velocity its file keeps).
    fn with_loaded(live: AnyLive) -> Self {
        let opts = options_of(&live);
        PyDiscrete {
            bufs: StepBufs::new(opts.n_dims),
            opts,
            kind: live.kind(),
            final_velocity: live.learned_gd().is_some(),
            live: Some(live),
            learner: None,
            dof_names: Vec::new(),
        }
    }
    /// The fields of a pickled state that only a DiscreteDMP has.
    fn unpickled(&mut self, _opts: &mut Options, live: Option<&AnyLive>) -> PyResult<()> {
        self.final_velocity = live.is_some_and(|l| l.learned_gd().is_some());
        Ok(())
    }
}

model_pymethods!(PyDiscrete, "DiscreteDMP", Kind::Discrete, "RhythmicDMP", docs {
    reset {
        /// reset()
        ///
        /// Puts the running state back at rest at start_y, phase x = 1, t = 0, with the
        /// configured goal (the goal filter stays on or off).
    }
    get_tau {
        /// Temporal scaling tau = movement duration, s (configured value; settable).
    }
    get_goal_y {
        /// Goal g per DOF, shape (n_dims,) (configured value; settable).
    }
    get_start_y {
        /// Start y0 per DOF, shape (n_dims,) (configured value; settable).
    }
    get_goal_filter {
        /// Goal filter gain alpha_g of eq. 2.15, or None (off); settable like
        /// configure(goal_filter=...). Acts on step().
    }
    current_goal_y {
        /// Goal g of the running state, shape (n_dims,): goal_y, or on its way there while
        /// the goal filter smooths a change.
    }
    phase {
        /// Phase x of the canonical system (1 at the start, decays to 0).
    }
    fit_report {
        /// fit_report: the reproduction errors of the learned model against the (first)
        /// demonstration given to imitate(), per DOF and relative to the demonstration's own
        /// range of position, velocity and acceleration ({"position": [...], "velocity": ...,
        /// "acceleration": ..., "samples", "gaps", "hints", "warning", "scaling"}); "warning"
        /// is a sentence when the position error exceeds 2 % of a range, else None;
        /// "scaling" the forcing-term scaling of each DOF (as dof_scaling). Computed when
        /// read, from the arrays as they are then. None for a model loaded from JSON.
    }
    kind {
        /// The model kind (its model-file name): "discrete", "discrete_second_order" or
        /// "discrete_local_frame".
    }
    to_json {
        /// to_json() -> str
        ///
        /// The learned model as a dmpkit model file (JSON, the format of the `dmp` command
        /// line tool). Holds the scaling and the learned start, goal, tau (and amplitude),
        /// not configure()'d values nor the goal filter (pickle keeps those).
    }
    from_json {
        /// DiscreteDMP.from_json(s) -> DiscreteDMP
        ///
        /// Loads a model file written by to_json() (or the `dmp` tool); validates it.
    }
    start_yd {
        /// start_yd: the start velocity reset() and open_loop() use: the configured one, or
        /// the learned velocity at the demonstration's first sample, scaled with the movement.
    }
}, {
    #[new]
    #[pyo3(signature = (n_dims, n_basis=None, dt=0.001, alpha_z=25.0, integrator=String::from("exponential"),
                        regression=String::from("least_squares"), *, beta_z=None, alpha_x=None, alpha_v=None, ridge=1e-9,
                        overlap=None, rest_kernel=true, scaling=None, final_velocity=false,
                        canonical=String::from("exponential"), local_frame=false))]
    #[pyo3(
        text_signature = "(n_dims, n_basis=20, dt=0.001, alpha_z=25.0, integrator='exponential', regression='least_squares', *, beta_z=None, alpha_x=None, alpha_v=None, ridge=1e-9, overlap=None, rest_kernel=True, scaling=None, final_velocity=False, canonical='exponential', local_frame=False)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn new(
        n_dims: &Bound<'_, PyAny>,
        n_basis: Option<&Bound<'_, PyAny>>,
        dt: f64,
        alpha_z: f64,
        integrator: String,
        regression: String,
        beta_z: Option<f64>,
        alpha_x: Option<f64>,
        alpha_v: Option<f64>,
        ridge: f64,
        overlap: Option<f64>,
        rest_kernel: bool,
        scaling: Option<String>,
        final_velocity: bool,
        canonical: String,
        local_frame: bool,
    ) -> PyResult<Self> {
        // the refusals of `dmp learn --canonical ... --local-frame --final-velocity`
        let kind = kinds::discrete_kind(&canonical, local_frame)?;
        if kind == Kind::DiscreteSecondOrder && alpha_x.is_some() {
            return Err(PyValueError::new_err(
                "canonical='second_order' takes alpha_v (eqs. 2.16-2.17), not alpha_x",
            ));
        }
        if kind != Kind::DiscreteSecondOrder && alpha_v.is_some() {
            return Err(PyValueError::new_err(
                "alpha_v applies to canonical='second_order' (eqs. 2.16-2.17); the \
                 exponential decay takes alpha_x",
            ));
        }
        let scale = parse_scaling(scaling.as_deref())?;
        if local_frame && scale.is_some_and(|s| s != ForcingScale::Amplitude) {
            return Err(PyValueError::new_err(
                "local_frame=True uses amplitude scaling (eq. 2.19): drop scaling",
            ));
        }
        if final_velocity && kind != Kind::Discrete {
            return Err(PyValueError::new_err(
                "final_velocity=True applies to discrete models with the exponential \
                 canonical system in world coordinates",
            ));
        }
        let mut opts = Options::parse(
            n_dims,
            n_basis,
            dt,
            alpha_z,
            beta_z,
            alpha_x,
            &integrator,
            &regression,
            ridge,
            (overlap, rest_kernel),
            if local_frame {
                Some(ForcingScale::Amplitude)
            } else {
                scale
            },
        )?;
        opts.alpha_v = alpha_v.map(|v| positive("alpha_v", v)).transpose()?;
        if local_frame && !matches!(opts.n_dims, 2 | 3) {
            return Err(PyValueError::new_err(format!(
                "local_frame=True needs 2 or 3 DOFs (a start-to-goal frame), got n_dims={}",
                opts.n_dims
            )));
        }
        Ok(PyDiscrete {
            kind,
            bufs: StepBufs::new(opts.n_dims),
            opts,
            live: None,
            learner: None,
            dof_names: Vec::new(),
            final_velocity,
        })
    }

    /// imitate(T, Y, trim=False)
    ///
    /// Learns the weights from a demonstration: T of shape (P,) (strictly increasing
    /// times, s) and Y of shape (P, n_dims) (or (P,) when n_dims == 1). Also accepts a
    /// list of (T, Y) demonstrations of the same movement, pooled in one fit. Start, goal
    /// and tau come from the (first) demonstration: y(first), y(last) and its duration.
    /// trim=True detects onset and end at 2 % of peak speed and uses tau = 1.05 × the
    /// trimmed duration. With scaling="amplitude" the amplitude is A = max y − min y of
    /// the (first) demonstration per DOF. Resets the configuration and the running state
    /// (the filter settings stay).
    #[pyo3(signature = (T, Y=None, trim=false))]
    #[allow(non_snake_case)]
    fn imitate(
        &mut self,
        py: Python<'_>,
        T: &Bound<'_, PyAny>,
        Y: Option<&Bound<'_, PyAny>>,
        trim: bool,
    ) -> PyResult<()> {
        let d = self.opts.n_dims;
        let o = self.opts.learn(trim);
        let demo = Some((T.clone().unbind(), Y.map(|y| y.clone().unbind()), trim));
        if self.kind != Kind::Discrete {
            let demos = demos(T, Y, d)?;
            let kind = self.kind;
            let mut live = py
                .detach(|| kinds::learn(kind, &demos, &o))
                .map_err(core_err)?;
            if let Some(old) = &self.live {
                live.set_goal_filter(old.st().alpha_g);
            }
            each!(&mut live, l => l.demo = demo);
            self.live = Some(live);
            return Ok(());
        }
        if self.final_velocity {
            // the demonstrations without their drift ġ t (docs/MODEL.md §12)
            let demos = demos(T, Y, d)?;
            let fv = py
                .detach(|| dmpkit_core::FinalVelocityDmp::learn(&demos, &o))
                .map_err(core_err)?;
            let gd = fv.goal_velocity().to_vec();
            let dmp = fv.dmp().clone();
            let live = match &mut self.live {
                Some(AnyLive::Discrete(live)) => {
                    live.replace(dmp);
                    live
                }
                _ => match self.live.insert(AnyLive::Discrete(Live::new(dmp))) {
                    AnyLive::Discrete(l) => l,
                    _ => return Err(PyValueError::new_err("not a discrete model")),
                },
            };
            live.keep_final_velocity(Some(gd));
            live.demo = demo;
            return Ok(());
        }
        if self.learner.as_ref().is_none_or(|l| l.options() != &o) {
            self.learner = None;
            self.learner = Some(DiscreteLearner::new(&o).map_err(core_err)?);
        }
        let Some(learner) = self.learner.as_mut() else {
            return Err(PyValueError::new_err("no learner"));
        };
        if self.dof_names.len() != d {
            self.dof_names = (1..=d).map(|j| format!("y{j}")).collect();
        }
        let names = &self.dof_names;
        // contiguous float64 T and Y (below IN_PLACE_VALUES) are learned from in place,
        // with the GIL held, and checked by learning; a failing fit is converted again the
        // general way, whose messages name the offending entry as numpy indexes it
        // (into the running model's memory when there is one)
        let live = &mut self.live;
        let fast = Y.and_then(|Y| {
            with_arrays(T, Y, d, |t, y| match live.as_mut() {
                Some(AnyLive::Discrete(l)) => learner
                    .learn_arrays_into(t, y, names, &mut l.dmp)
                    .map(|()| None),
                _ => learner.learn_arrays(t, y, names).map(Some),
            })
        });
        let learned = match fast {
            Some(Ok(None)) => {
                if let Some(AnyLive::Discrete(l)) = self.live.as_mut() {
                    l.refresh();
                    l.demo = demo;
                }
                return Ok(());
            }
            Some(Ok(Some(dmp))) => Ok(dmp),
            Some(Err(e)) => {
                demos(T, Y, d)?;
                Err(e)
            }
            None => {
                let demos = demos(T, Y, d)?;
                py.detach(|| learner.learn(&demos))
            }
        };
        let dmp = learned.map_err(|e| {
            // say how to ask for eq. 2.19 here
            let hint = match e {
                dmpkit_core::Error::StartEqualsGoal { .. } => {
                    ": DiscreteDMP(..., scaling=\"amplitude\") or the default scaling=None"
                }
                _ => "",
            };
            error::core_err_as(&e, format!("{e}{hint}"))
        })?;
        match &mut self.live {
            Some(AnyLive::Discrete(live)) => {
                live.replace(dmp);
                live.demo = demo;
            }
            _ => {
                let mut live = Live::new(dmp);
                live.demo = demo;
                self.live = Some(AnyLive::Discrete(live));
            }
        }
        Ok(())
    }

    /// configure(*, start_y=None, goal_y=None, tau=None, amplitude=None, goal_filter=None)
    ///
    /// Sets the start y0, the goal g (one value per DOF) and the temporal scaling tau
    /// (the movement duration, s) used by reset(), step() and open_loop(). Goal and tau
    /// act on the running movement from the next step on; a new start also moves the
    /// position while the movement has not started (t == 0), otherwise call reset().
    /// amplitude: A per DOF (scaling="amplitude" only; A doubled doubles the excursion).
    ///
    /// goal_filter: gain alpha_g of the goal filter tau·dg/dt = alpha_g·(g0 − g)
    /// (eq. 2.15; True = the paper's alpha_z / 2; 0, False or None = off; not given =
    /// unchanged). When on, a goal set while step() runs (t > 0) becomes the target g0 and
    /// the goal g of the dynamics follows it smoothly (time constant tau / alpha_g), so
    /// the acceleration does not jump; current_goal_y shows g. It acts on step() only:
    /// open_loop() starts from rest with the configured goal, which a filter would not
    /// change. Switching it off moves g to the configured goal at once.
    ///
    /// goal_yd: the final velocity per DOF with which open_loop() passes the goal at
    /// t = tau (moving goal, eq. 12.1, docs/MODEL.md §12; afterwards it keeps moving with
    /// goal_yd); None or zeros = the ordinary DMP (bit for bit); not given = unchanged.
    /// step() honours it too (equal to open_loop() to 1e-12); a goal_yd changed while
    /// step() runs takes effect from the next step with position and velocity continuous.
    /// open_loop() and step() refuse goal_yd together with obstacles or limits (step():
    /// also with coupling inputs, holding or a measured y/yd). imitate() resets it.
    ///
    /// max_velocity, max_acceleration: per-DOF limits of step() and open_loop() (either or
    /// both; None = off; not given = unchanged), as open_loop(max_velocity=...): reset()
    /// plans the whole movement at the model's dt (docs/MODEL.md §11) and step() then
    /// runs the limited movement, equal to open_loop() sample for sample at that dt.
    /// They take effect at reset() (step() resets a movement that has not started).
    /// imitate() resets them.
    #[pyo3(signature = (*, start_y=None, goal_y=None, tau=None, amplitude=None, goal_filter=Some(None), start_yd=Some(None), goal_yd=Some(None), max_velocity=Some(None), max_acceleration=Some(None)))]
    #[pyo3(
        text_signature = "($self, *, start_y=None, goal_y=None, tau=None, amplitude=None, goal_filter=None, start_yd=None, goal_yd=None, max_velocity=None, max_acceleration=None)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn configure(
        &mut self,
        start_y: Option<&Bound<'_, PyAny>>,
        goal_y: Option<&Bound<'_, PyAny>>,
        tau: Option<f64>,
        amplitude: Option<&Bound<'_, PyAny>>,
        goal_filter: FilterArg<'_, '_>,
        start_yd: FilterArg<'_, '_>,
        goal_yd: FilterArg<'_, '_>,
        max_velocity: FilterArg<'_, '_>,
        max_acceleration: FilterArg<'_, '_>,
    ) -> PyResult<()> {
        let alpha_z = self.opts.alpha_z;
        let live = self.live_mut()?;
        let given = |a: &FilterArg<'_, '_>| matches!(a, Some(Some(v)) if !v.is_none());
        if given(&goal_yd) || given(&max_velocity) || given(&max_acceleration) {
            live.world_only("configure(goal_yd=..., max_velocity=..., max_acceleration=...)")?;
        }
        let d = live.dims();
        each!(live, l => {
            start_velocity_arg(l, start_yd, d)?;
            limits_config(l, max_velocity, max_acceleration)?;
            sequence::goal_velocity_arg(l, goal_yd, d)?;
        });
        let start = vec_arg(start_y, "start_y", d)?;
        let goal = vec_arg(goal_y, "goal_y", d)?;
        let tau = tau.map(|v| positive("tau", v)).transpose()?;
        let amplitude = vec_arg(amplitude, "amplitude", d)?;
        if amplitude.is_some() {
            each!(&*live, l => amplitude_scaling(&l.dmp))?;
        }
        let gf = filter_arg(goal_filter, "goal_filter", alpha_z)?;
        live.configure(start, goal, tau, amplitude);
        if let Some(g) = gf {
            live.set_goal_filter(g);
        }
        Ok(())
    }

    /// step(coupling_t=None, coupling_c=0.0, dt=None, *, obstacles=None, holding=None, y_actual=None, y=None, yd=None) -> (y, yd, ydd)
    ///
    /// Advances the running state by one step of dt (default: the model's dt) and
    /// returns position, velocity and acceleration after the step, as float64 arrays of
    /// shape (n_dims,). y, yd: the measured position and/or velocity (n_dims,) to step
    /// from (closed loop: a robot's state; either may be left out); equal to the internal
    /// step when they are the DMP's own. coupling_t: spatial
    /// coupling C_t added to the transformation system (eq. 3.1), one value per DOF;
    /// coupling_c: temporal coupling C_c of the canonical system. obstacles: an
    /// Obstacles object (2 or 3 DOFs, as many as its centers' columns) whose avoidance
    /// term (eqs. 3.2-3.4) is added to C_t for this step. holding, y_actual: a Holding
    /// object and the measured position (n_dims,): its feedback (eqs. 3.9-3.11) is added
    /// to C_t and slows this step, and its error filter advances.
    #[pyo3(signature = (coupling_t=None, coupling_c=0.0, dt=None, *, obstacles=None, holding=None, y_actual=None, y=None, yd=None))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        coupling_t: Option<&Bound<'py, PyAny>>,
        coupling_c: f64,
        dt: Option<f64>,
        mut obstacles: Option<PyRefMut<'_, obstacles::PyObstacles>>,
        mut holding: Option<PyRefMut<'_, holding::PyHolding>>,
        y_actual: Option<&Bound<'py, PyAny>>,
        y: Option<&Bound<'py, PyAny>>,
        yd: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<StepOut<'py>> {
        let args = StepArgs {
            dt: dt.unwrap_or(self.opts.dt),
            coupling: (given(coupling_t), coupling_c),
            measured: (y, yd),
            y_actual,
        };
        let PyDiscrete { live, bufs, .. } = self;
        let live = live.as_mut().ok_or_else(|| not_learned("DiscreteDMP"))?;
        // the core replays a local-frame model whole (Model::rollout)
        live.world_only("step()")?;
        each!(live, live => {
            let avoid = match obstacles.as_mut() {
                Some(o) => Some(o.for_step(live.dims())?),
                None => None,
            };
            let terms = holding::Terms {
                avoid,
                ..Default::default()
            };
            step_measured(py, (live, bufs), args, holding.as_deref_mut(), true, terms)
        })
    }

    /// open_loop(dt=None, duration=None, derivatives=False, *, obstacles=None) -> (T, Y) or (T, Y, YD, YDD)
    ///
    /// Integrates the whole movement from start_y with the configured goal and tau on the
    /// grid 0, dt, …, duration (defaults: the model's dt and duration = tau). Y, YD, YDD
    /// have shape (P, n_dims). Does not touch the running state of step(). The goal is
    /// constant here, so the goal filter has nothing to smooth (it acts on step()).
    /// obstacles: an Obstacles object (2 or 3 DOFs, as many as its centers' columns):
    /// the rollout runs with its avoidance term (eqs. 3.2-3.4), equal to calling
    /// step(obstacles=...) at every sample.
    /// max_velocity, max_acceleration: per-DOF limits (either or both): the phase slows
    /// (temporal coupling through tau, eq. 3.11) so that |yd| and |ydd| stay within them
    /// and the path stays the unlimited one, only later; T is then longer than duration
    /// (which counts nominal time).
    #[pyo3(signature = (dt=None, duration=None, derivatives=false, *, obstacles=None, max_velocity=None, max_acceleration=None))]
    #[allow(clippy::too_many_arguments)]
    fn open_loop<'py>(
        &self,
        py: Python<'py>,
        dt: Option<f64>,
        duration: Option<f64>,
        derivatives: bool,
        obstacles: Option<PyRef<'_, obstacles::PyObstacles>>,
        max_velocity: Option<&Bound<'_, PyAny>>,
        max_acceleration: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let live = self.live()?;
        if let (Some(f), AnyLive::LocalFrame(l, _)) = (live.local_frame()?, live) {
            let others = [max_velocity, max_acceleration]
                .iter()
                .any(|o| o.is_some_and(|o| !o.is_none()));
            if obstacles.is_some() || others {
                live.world_only(
                    "open_loop(obstacles=..., max_velocity=..., max_acceleration=...)",
                )?;
            }
            return kinds::local_open_loop(py, &f, l, dt, duration, derivatives);
        }
        each!(live, live => {
            let avoid = obstacles.map(|o| o.for_rollout(live.dims())).transpose()?;
            let limits = limits_arg(live, dt, max_velocity, max_acceleration)?;
            open_loop_live(py, live, dt, duration, derivatives, avoid, limits)
        })
    }

    /// Forcing-term scaling option: "auto" (per DOF, the default), "goal_offset" (eq.
    /// 2.3), "normalized" (eq. 2.18) or "amplitude" (eq. 2.19); chosen in the
    /// constructor, kept by to_json and pickle.
    #[getter]
    fn scaling(&self) -> &'static str {
        option_name(self.opts.scaling)
    }

    /// The learned model's scaling of each DOF, a list of n_dims names: "goal_offset",
    /// "normalized" or "amplitude" (with scaling="auto": "amplitude" for a DOF that ends
    /// where it starts).
    #[getter]
    fn dof_scaling(&self) -> PyResult<Vec<&'static str>> {
        Ok(each!(self.live()?, l => dof_scaling(&l.dmp)))
    }

    /// Amplitude A per DOF, shape (n_dims,), when some DOF is scaled by it (learned: the
    /// demonstration's max y − min y; settable; the DOFs scaled by g − y0 ignore their
    /// entry); None when no DOF is.
    #[getter]
    fn get_amplitude<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray1<f64>>>> {
        Ok(each!(self.live()?, live => amplitude_scaling(&live.dmp)
            .is_ok()
            .then(|| PyArray1::from_slice(py, &live.amplitude))))
    }
    #[setter]
    fn set_amplitude(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        let live = self.live_mut()?;
        let a = setting(v, "amplitude", live.dims())?;
        each!(&*live, l => amplitude_scaling(&l.dmp))?;
        live.configure(None, None, None, Some(a));
        Ok(())
    }
    /// Sets the phase x (in [0, 1]; 1 is the start).
    #[setter]
    fn set_phase(&mut self, p: f64) -> PyResult<()> {
        if !(p.is_finite() && (0.0..=1.0).contains(&p)) {
            return Err(PyValueError::new_err(format!(
                "phase must be in [0, 1], got {p}"
            )));
        }
        self.live_mut()?.st_mut().phase[0] = p;
        Ok(())
    }
    /// goal_yd: the final velocity of open_loop() and step() per DOF (eq. 12.1,
    /// docs/MODEL.md §12), shape (n_dims,): configured, or the one the model keeps
    /// (final_velocity=True or a file with it); zeros = the ordinary DMP.
    #[getter]
    fn goal_yd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let live = self.live()?;
        Ok(match each!(live, l => &l.goal_yd) {
            Some(v) => PyArray1::from_slice(py, v),
            None => PyArray1::zeros(py, live.dims(), false),
        })
    }
    /// The canonical system: "exponential" (eq. 2.2) or "second_order" (eqs. 2.16–2.17).
    #[getter]
    fn canonical(&self) -> &'static str {
        kinds::kind_options(self.kind).0
    }
    /// Whether the model is learned in a start-to-goal frame (paper section 3.4).
    #[getter]
    fn local_frame(&self) -> bool {
        kinds::kind_options(self.kind).1
    }

    fn __repr__(&self) -> String {
        let tau = self.live.as_ref().map(|l| format!("tau={}", l.tau()));
        let scaling = format!(", scaling='{}'", option_name(self.opts.scaling));
        model_repr("DiscreteDMP", &self.opts, (self.kind, Kind::Discrete), tau, &scaling)
    }
});

// ---------------------------------------------------------------------------------------
// RhythmicDMP

/// Rhythmic (limit-cycle) DMP, Ijspeert et al. 2013 eqs. 2.1, 2.5–2.7.
///
/// RhythmicDMP(n_dims, n_basis=20, dt=0.001, alpha_z=25.0, integrator="exponential",
///             regression="least_squares", *, beta_z=None, ridge=1e-9, overlap=None,
///             oscillator="phase", fourier=False)
///
/// von Mises kernels on the phase φ ∈ [0, 2π); tau = period / 2π. imitate(T, Y) finds the
/// period by Fourier analysis and sets the anchor goal_y = (min + max) / 2 of each DOF and
/// amplitude 1. configure(amplitude=...) scales the forcing term per DOF (eq. 2.6),
/// configure(period=...) or tau=... changes the frequency. configure(amplitude_filter=...,
/// goal_filter=...) smooths amplitude and anchor changes made while step() runs (eqs.
/// 2.20, 2.15).
///
/// oscillator, fourier: the model kind (`dmp learn --kind rhythmic --canonical phase|hopf
/// --fourier`). oscillator="phase" (eq. 2.5, the default) or "hopf" (a Hopf oscillator,
/// whose rhythm grows smoothly from rest); fourier=True (phase only): the 2-D Fourier
/// input of eqs. 2.21–2.22, a cosine and a sine weight per kernel (weights: D × 2N).
#[pyclass(module = "dmpkit", name = "RhythmicDMP")]
pub struct PyRhythmic {
    opts: Options,
    /// Rhythmic, Hopf or Fourier (the `kind`).
    live: Option<AnyLive>,
    /// The model kind that imitate() learns (`oscillator`, `fourier`).
    kind: Kind,
    bufs: StepBufs,
}

impl PyRhythmic {
    /// A loaded model of a rhythmic kind.
    fn with_loaded(live: AnyLive) -> Self {
        let opts = options_of(&live);
        PyRhythmic {
            bufs: StepBufs::new(opts.n_dims),
            opts,
            kind: live.kind(),
            live: Some(live),
        }
    }
    /// A pickled state's options must scale by the amplitude (pickles made before the
    /// scaling option lack it).
    fn unpickled(&mut self, opts: &mut Options, _live: Option<&AnyLive>) -> PyResult<()> {
        if opts.scaling.is_none() {
            opts.scaling = Some(ForcingScale::Amplitude);
        }
        if opts.scaling != Some(ForcingScale::Amplitude) {
            return Err(PyValueError::new_err(format!(
                "pickled RhythmicDMP options name scaling={}: a rhythmic DMP scales by the \
                 amplitude",
                option_name(opts.scaling)
            )));
        }
        Ok(())
    }
}

model_pymethods!(PyRhythmic, "RhythmicDMP", Kind::Rhythmic, "DiscreteDMP", docs {
    reset {
        /// reset()
        ///
        /// Puts the running state back at rest at start_y, phase φ = 0, t = 0, with the
        /// configured anchor and amplitude (the filters stay on or off).
    }
    get_tau {
        /// Temporal scaling tau = period / 2π, s (configured value; settable).
    }
    get_goal_y {
        /// Anchor (centre of the oscillation) per DOF, shape (n_dims,) (settable).
    }
    get_start_y {
        /// Initial position per DOF, shape (n_dims,) (settable).
    }
    get_goal_filter {
        /// Anchor filter gain alpha_g (eq. 2.15), or None (off); settable like
        /// configure(goal_filter=...). Acts on step().
    }
    current_goal_y {
        /// Anchor of the running state, shape (n_dims,): goal_y, or on its way there while
        /// the goal filter smooths a change.
    }
    phase {
        /// Phase φ of the oscillator, in [0, 2π).
    }
    fit_report {
        /// fit_report: as DiscreteDMP.fit_report.
    }
    kind {
        /// The model kind (its model-file name): "rhythmic", "rhythmic_hopf" or
        /// "rhythmic_fourier".
    }
    to_json {
        /// to_json() -> str
        ///
        /// The learned model as a dmpkit model file (JSON). Holds the learned anchor and tau,
        /// not configure()'d values nor the filters (pickle keeps those).
    }
    from_json {
        /// RhythmicDMP.from_json(s) -> RhythmicDMP
        ///
        /// Loads a model file written by to_json() (or the `dmp` tool); validates it.
    }
    start_yd {
        /// start_yd: as DiscreteDMP.start_yd.
    }
}, {
    #[new]
    #[pyo3(signature = (n_dims, n_basis=None, dt=0.001, alpha_z=25.0, integrator=String::from("exponential"),
                        regression=String::from("least_squares"), *, beta_z=None, ridge=1e-9, overlap=None,
                        oscillator=String::from("phase"), fourier=false))]
    #[pyo3(
        text_signature = "(n_dims, n_basis=20, dt=0.001, alpha_z=25.0, integrator='exponential', regression='least_squares', *, beta_z=None, ridge=1e-9, overlap=None, oscillator='phase', fourier=False)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn new(
        n_dims: &Bound<'_, PyAny>,
        n_basis: Option<&Bound<'_, PyAny>>,
        dt: f64,
        alpha_z: f64,
        integrator: String,
        regression: String,
        beta_z: Option<f64>,
        ridge: f64,
        overlap: Option<f64>,
        oscillator: String,
        fourier: bool,
    ) -> PyResult<Self> {
        let kind = kinds::rhythmic_kind(&oscillator, fourier)?;
        let opts = Options::parse(
            n_dims,
            n_basis,
            dt,
            alpha_z,
            beta_z,
            None,
            &integrator,
            &regression,
            ridge,
            (overlap, true),
            Some(ForcingScale::Amplitude),
        )?;
        Ok(PyRhythmic {
            kind,
            bufs: StepBufs::new(opts.n_dims),
            opts,
            live: None,
        })
    }

    /// imitate(T, Y)
    ///
    /// Learns the weights from a periodic demonstration: T of shape (P,) and Y of shape
    /// (P, n_dims) (or (P,) when n_dims == 1), holding at least one full period; or a
    /// list of (T, Y) demonstrations. The period is found by Fourier analysis; the phase
    /// is 0 at the first sample. Resets the configuration and the running state (the
    /// filter settings stay).
    #[pyo3(signature = (T, Y=None))]
    #[allow(non_snake_case)]
    fn imitate(
        &mut self,
        py: Python<'_>,
        T: &Bound<'_, PyAny>,
        Y: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let demos = demos(T, Y, self.opts.n_dims)?;
        let o = self.opts.learn(false);
        let kind = self.kind;
        let mut live = py
            .detach(|| kinds::learn(kind, &demos, &o))
            .map_err(core_err)?;
        if let Some(old) = &self.live {
            live.set_goal_filter(old.st().alpha_g);
            live.set_amplitude_filter(old.st().alpha_r);
        }
        each!(&mut live, l => l.demo = Some((T.clone().unbind(), Y.map(|y| y.clone().unbind()), false)));
        self.live = Some(live);
        Ok(())
    }

    /// configure(*, start_y=None, goal_y=None, tau=None, amplitude=None, period=None,
    ///           goal_filter=None, amplitude_filter=None)
    ///
    /// start_y: initial position (used by reset() and open_loop(); moves the position
    /// while t == 0). goal_y: anchor of the oscillation per DOF. amplitude: forcing-term
    /// scale r per DOF (eq. 2.6; 1 reproduces the demonstration). tau or period
    /// (= 2π·tau, s): frequency. All but start_y act on the running movement at once.
    ///
    /// amplitude_filter: gain alpha_r of tau·dr/dt = alpha_r·(r0 − r) (eq. 2.20);
    /// goal_filter: gain alpha_g of the same filter on the anchor (eq. 2.15). True = the
    /// paper's alpha_z / 2; 0, False or None = off; not given = unchanged. When on, an
    /// amplitude (anchor) set while step() runs (t > 0) becomes the target and the
    /// amplitude (anchor) of the dynamics follows it smoothly (time constant
    /// tau / alpha), so the acceleration does not jump; current_amplitude and
    /// current_goal_y show them. The filters act on step() only: open_loop() runs with
    /// constant settings, which they would not change. Switching a filter off sets the
    /// configured value at once.
    ///
    /// max_velocity, max_acceleration: per-DOF limits of step() and open_loop(), as
    /// DiscreteDMP.configure (the plan covers open_loop()'s default duration, two periods;
    /// later steps keep the plan's last ratio).
    #[pyo3(signature = (*, start_y=None, goal_y=None, tau=None, amplitude=None, period=None,
                        goal_filter=Some(None), amplitude_filter=Some(None), start_yd=Some(None),
                        max_velocity=Some(None), max_acceleration=Some(None)))]
    #[pyo3(
        text_signature = "($self, *, start_y=None, goal_y=None, tau=None, amplitude=None, period=None, goal_filter=None, amplitude_filter=None, start_yd=None, max_velocity=None, max_acceleration=None)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn configure(
        &mut self,
        start_y: Option<&Bound<'_, PyAny>>,
        goal_y: Option<&Bound<'_, PyAny>>,
        tau: Option<f64>,
        amplitude: Option<&Bound<'_, PyAny>>,
        period: Option<f64>,
        goal_filter: FilterArg<'_, '_>,
        amplitude_filter: FilterArg<'_, '_>,
        start_yd: FilterArg<'_, '_>,
        max_velocity: FilterArg<'_, '_>,
        max_acceleration: FilterArg<'_, '_>,
    ) -> PyResult<()> {
        let alpha_z = self.opts.alpha_z;
        let live = self.live_mut()?;
        let d = live.dims();
        each!(live, l => {
            start_velocity_arg(l, start_yd, d)?;
            limits_config(l, max_velocity, max_acceleration)?;
        });
        let start = vec_arg(start_y, "start_y", d)?;
        let goal = vec_arg(goal_y, "goal_y", d)?;
        let amplitude = vec_arg(amplitude, "amplitude", d)?;
        let tau = match (tau, period) {
            (Some(_), Some(_)) => {
                return Err(PyValueError::new_err("give tau or period, not both"))
            }
            (Some(t), None) => Some(positive("tau", t)?),
            (None, Some(p)) => Some(positive("period", p)? / TWO_PI),
            (None, None) => None,
        };
        let gf = filter_arg(goal_filter, "goal_filter", alpha_z)?;
        let af = filter_arg(amplitude_filter, "amplitude_filter", alpha_z)?;
        live.configure(start, goal, tau, amplitude);
        if let Some(g) = gf {
            live.set_goal_filter(g);
        }
        if let Some(a) = af {
            live.set_amplitude_filter(a);
        }
        Ok(())
    }

    /// step(coupling_t=None, coupling_c=0.0, dt=None, *, holding=None, y_actual=None, frequency=None, y=None, yd=None) -> (y, yd, ydd)
    ///
    /// Advances the running state by one step of dt (default: the model's dt); returns
    /// position, velocity and acceleration after the step, as float64 arrays of shape
    /// (n_dims,). y, yd: a measured state to step from, as DiscreteDMP.step. coupling_t: C_t per DOF; coupling_c: C_c of the
    /// phase oscillator (tau φ' = 1 + C_c). holding, y_actual: as DiscreteDMP.step.
    /// frequency: an AdaptiveFrequency that locks the DMP's frequency and phase to the
    /// external rhythm given to it (eq. 3.7) and advances its ω. (Obstacle avoidance is
    /// DiscreteDMP's only.)
    #[pyo3(signature = (coupling_t=None, coupling_c=0.0, dt=None, *, holding=None, y_actual=None, frequency=None, y=None, yd=None))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        coupling_t: Option<&Bound<'py, PyAny>>,
        coupling_c: f64,
        dt: Option<f64>,
        mut holding: Option<PyRefMut<'_, holding::PyHolding>>,
        y_actual: Option<&Bound<'py, PyAny>>,
        mut frequency: Option<PyRefMut<'_, frequency::PyAdaptiveFrequency>>,
        y: Option<&Bound<'py, PyAny>>,
        yd: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<StepOut<'py>> {
        let args = StepArgs {
            dt: dt.unwrap_or(self.opts.dt),
            coupling: (given(coupling_t), coupling_c),
            measured: (y, yd),
            y_actual,
        };
        let PyRhythmic { live, bufs, .. } = self;
        let live = live.as_mut().ok_or_else(|| not_learned("RhythmicDMP"))?;
        each!(live, live => {
            let tau = live.st.tau;
            let terms = holding::Terms {
                lock: frequency.as_deref_mut().map(|f| f.for_step(tau)),
                ..Default::default()
            };
            step_measured(py, (live, bufs), args, holding.as_deref_mut(), false, terms)
        })
    }

    /// open_loop(dt=None, duration=None, derivatives=False) -> (T, Y) or (T, Y, YD, YDD)
    ///
    /// Integrates from start_y with the configured anchor, amplitude and tau on the grid
    /// 0, dt, …, duration (defaults: the model's dt, two periods). Y, YD, YDD have shape
    /// (P, n_dims). Does not touch the running state of step(). Anchor and amplitude are
    /// constant here, so the filters have nothing to smooth (they act on step()).
    /// max_velocity, max_acceleration: per-DOF limits, as DiscreteDMP.open_loop.
    #[pyo3(signature = (dt=None, duration=None, derivatives=false, *, max_velocity=None, max_acceleration=None))]
    fn open_loop<'py>(
        &self,
        py: Python<'py>,
        dt: Option<f64>,
        duration: Option<f64>,
        derivatives: bool,
        max_velocity: Option<&Bound<'_, PyAny>>,
        max_acceleration: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        each!(self.live()?, live => {
            let limits = limits_arg(live, dt, max_velocity, max_acceleration)?;
            open_loop_live(py, live, dt, duration, derivatives, None, limits)
        })
    }

    /// Period of the limit cycle = 2π·tau, s (configured value; settable).
    #[getter]
    fn get_period(&self) -> PyResult<f64> {
        Ok(TWO_PI * self.live()?.tau())
    }
    #[setter]
    fn set_period(&mut self, v: f64) -> PyResult<()> {
        let v = positive("period", v)?;
        self.live_mut()?
            .configure(None, None, Some(v / TWO_PI), None);
        Ok(())
    }

    /// Forcing-term amplitude r per DOF, shape (n_dims,) (settable).
    #[getter]
    fn get_amplitude<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(each!(self.live()?, l => PyArray1::from_slice(py, &l.amplitude)))
    }
    #[setter]
    fn set_amplitude(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        let live = self.live_mut()?;
        let a = setting(v, "amplitude", live.dims())?;
        live.configure(None, None, None, Some(a));
        Ok(())
    }

    /// Amplitude filter gain alpha_r (eq. 2.20), or None (off); settable like
    /// configure(amplitude_filter=...). Acts on step().
    #[getter]
    fn get_amplitude_filter(&self) -> PyResult<Option<f64>> {
        Ok(self.live()?.st().alpha_r)
    }
    #[setter]
    fn set_amplitude_filter(&mut self, v: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let alpha_z = self.opts.alpha_z;
        let live = self.live_mut()?;
        let a = setter_gain(v, "amplitude_filter", alpha_z)?;
        live.set_amplitude_filter(a);
        Ok(())
    }
    /// Amplitude r of the running state, shape (n_dims,): amplitude, or on its way there
    /// while the amplitude filter smooths a change.
    #[getter]
    fn current_amplitude<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_slice(py, &self.live()?.st().amplitude))
    }
    /// Sets the phase φ (wrapped to [0, 2π)).
    #[setter]
    fn set_phase(&mut self, p: f64) -> PyResult<()> {
        if !p.is_finite() {
            return Err(PyValueError::new_err(format!(
                "phase must be finite, got {p}"
            )));
        }
        let p = p.rem_euclid(std::f64::consts::TAU);
        match self.live_mut()? {
            // the oscillator's state (u, v) = ρ (cos φ, sin φ), at its radius ρ
            AnyLive::Hopf(l) => {
                let r = l.dmp.canonical().gate(l.st.phase);
                l.st.phase = [r * p.cos(), r * p.sin()];
            }
            l => l.st_mut().phase[0] = p,
        }
        Ok(())
    }
    /// The canonical system: "phase" (eq. 2.5) or "hopf" (a Hopf oscillator).
    #[getter]
    fn oscillator(&self) -> &'static str {
        kinds::kind_options(self.kind).0
    }
    /// Whether the forcing term takes the 2-D Fourier input (eqs. 2.21–2.22).
    #[getter]
    fn fourier(&self) -> bool {
        kinds::kind_options(self.kind).1
    }

    fn __repr__(&self) -> String {
        let period = self.live.as_ref().map(|l| format!("period={}", TWO_PI * l.tau()));
        model_repr("RhythmicDMP", &self.opts, (self.kind, Kind::Rhythmic), period, "")
    }
});

/// from_json(s) -> DiscreteDMP | RhythmicDMP | CartesianDMP
///
/// Loads a dmpkit model file as the class of its kind: discrete, rhythmic, or a
/// Cartesian pose (cartesian, cartesian_rhythmic).
#[pyfunction]
fn from_json(py: Python<'_>, s: String) -> PyResult<Py<PyAny>> {
    if dmpkit_core::model::is_pose_file(&s) {
        return Ok(Py::new(py, pose::PyCartesian::load(&s)?)?.into_any());
    }
    let live = load_model(&s)?;
    if kinds::is_discrete(live.kind()) {
        Ok(Py::new(py, PyDiscrete::with_loaded(live))?.into_any())
    } else {
        Ok(Py::new(py, PyRhythmic::with_loaded(live))?.into_any())
    }
}

/// Dynamical Movement Primitives (Ijspeert, Nakanishi, Hoffmann, Pastor & Schaal 2013) on
/// the Rust core of dmpkit: DiscreteDMP (point attractor: exponential or second-order
/// canonical system, or a local frame) and RhythmicDMP (limit cycle: phase or Hopf
/// oscillator, or the Fourier input), CartesianDMP (position and orientation).
#[pymodule]
fn dmpkit(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyDiscrete>()?;
    m.add_class::<PyRhythmic>()?;
    m.add_class::<obstacles::PyObstacles>()?;
    m.add_class::<holding::PyHolding>()?;
    m.add_class::<frequency::PyAdaptiveFrequency>()?;
    m.add_class::<frequency::PyBeatTracker>()?;
    m.add_class::<pose::PyCartesian>()?;
    m.add_class::<sequence::PySequence>()?;
    m.add_function(wrap_pyfunction!(from_json, m)?)?;
    recognize::register(m)?;
    optimize::register(m)?;
    rotations::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
