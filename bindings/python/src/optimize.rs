//! Policy improvement from Python: `Optimizer` (ask/tell), `optimize` and the batched
//! `rollout_batch`, over the crate `dmpkit-opt` (PI^BB and CMA-ES). Candidates are
//! `DiscreteDMP`s: the starting primitive's options and configuration (start, start
//! velocity, goal filter) with the candidate's weights, goal and tau.

use dmpkit_core::{DiscreteDmp, RolloutOptions, Trajectory};
use dmpkit_opt as opt;
use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList, PyString, PyTuple};
use rayon::prelude::*;

use crate::convert::{given, positive, positive_or_none, readonly};
use crate::error::{core_err_as, opt_err};
use crate::{Live, PyDiscrete};

/// What a candidate copies from the starting primitive besides its parameters.
struct Template {
    opts: crate::Options,
    start: Vec<f64>,
    amplitude: Vec<f64>,
    start_yd: Option<Vec<f64>>,
    alpha_g: Option<f64>,
}

impl Template {
    /// The template, model and rollout options of a learned `DiscreteDMP`.
    fn of(d: &PyDiscrete) -> PyResult<(Self, DiscreteDmp, RolloutOptions)> {
        let live = d.live()?.world_discrete("policy improvement")?;
        let t = Template {
            opts: d.opts.clone(),
            start: live.start.clone(),
            amplitude: live.amplitude.clone(),
            start_yd: live.start_yd.clone(),
            alpha_g: live.st.alpha_g,
        };
        Ok((t, live.dmp.clone(), live.rollout_options(None, None)))
    }

    /// A `DiscreteDMP` running `c` (configured with its goal and tau, reset).
    fn make(&self, c: opt::Candidate) -> PyResult<PyDiscrete> {
        let (goal, tau) = (c.goal().to_vec(), c.tau());
        let d = c.dmp.dims();
        let mut live = Live::new(c.dmp);
        live.configure(
            Some(self.start.clone()),
            Some(goal),
            Some(tau),
            Some(self.amplitude.clone()),
        );
        live.start_yd = self.start_yd.clone();
        live.set_goal_filter(self.alpha_g);
        live.reset()?;
        Ok(PyDiscrete {
            opts: self.opts.clone(),
            live: Some(crate::kinds::AnyLive::Discrete(live)),
            kind: dmpkit_core::Kind::Discrete,
            bufs: crate::StepBufs::new(d),
            learner: None,
            dof_names: Vec::new(),
            final_velocity: false,
        })
    }
}

/// `method=`, with the PI^BB options `h`, `covariance`, `floor`, `decay`.
fn method_arg(
    method: &str,
    h: f64,
    covariance: &str,
    floor: f64,
    decay: f64,
) -> PyResult<opt::Method> {
    let m = opt::Method::parse(method).map_err(opt_err)?;
    Ok(match m {
        opt::Method::PiBB(_) => {
            let covariance = match covariance.to_ascii_lowercase().as_str() {
                "adapt" | "adaptation" => opt::Covariance::Adapt { floor },
                "decay" => opt::Covariance::Decay { factor: decay },
                "fixed" => opt::Covariance::Fixed,
                _ => {
                    return Err(PyValueError::new_err(format!(
                        "covariance must be 'adapt', 'decay' or 'fixed', got {covariance:?}"
                    )))
                }
            };
            opt::Method::PiBB(opt::PiBBOptions { h, covariance })
        }
        m => m,
    })
}

/// `params=`: a name or a sequence of names.
fn params_arg(
    params: &Bound<'_, PyAny>,
    dofs: Option<&Bound<'_, PyAny>>,
) -> PyResult<opt::ParamSet> {
    let names: Vec<String> = if let Ok(s) = params.cast::<PyString>() {
        vec![s.to_string()]
    } else {
        let items: Vec<Bound<'_, PyAny>> = if let Ok(l) = params.cast::<PyList>() {
            l.iter().collect()
        } else if let Ok(t) = params.cast::<PyTuple>() {
            t.iter().collect()
        } else {
            return Err(PyTypeError::new_err(
                "params must be a name or a tuple of names: 'weights', 'goal', 'tau'",
            ));
        };
        items
            .iter()
            .map(|o| {
                o.extract::<String>().map_err(|_| {
                    PyTypeError::new_err(format!("params must hold names (str), got {o}"))
                })
            })
            .collect::<PyResult<_>>()?
    };
    let mut p = opt::ParamSet::from_names(&names).map_err(opt_err)?;
    if let Some(d) = given(dofs) {
        let v: Vec<i64> = d.extract().map_err(|_| {
            PyTypeError::new_err("dofs must be a sequence of DOF indexes (int), or None for all")
        })?;
        let v = v
            .into_iter()
            .map(|k| {
                usize::try_from(k).map_err(|_| {
                    PyValueError::new_err(format!(
                        "dofs must be >= 0 (0-based DOF indexes), got {k}"
                    ))
                })
            })
            .collect::<PyResult<Vec<_>>>()?;
        p = p.with_dofs(v);
    }
    Ok(p)
}

/// `sigma=`: None (scaled to the primitive), a number (every group), a dict by group
/// or one value per parameter.
fn sigma_arg(sigma: Option<&Bound<'_, PyAny>>, params: &opt::ParamSet) -> PyResult<opt::Sigma> {
    let Some(s) = given(sigma) else {
        return Ok(opt::Sigma::Auto);
    };
    if s.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(
            "sigma must be a number, a dict or an array, got bool",
        ));
    }
    if let Ok(d) = s.cast::<PyDict>() {
        let mut v = [f64::NAN; 3];
        for (k, val) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                PyTypeError::new_err("sigma's keys must be 'weights', 'goal' or 'tau'")
            })?;
            let slot = match key.as_str() {
                "weights" => 0,
                "goal" => 1,
                "tau" => 2,
                _ => {
                    return Err(PyValueError::new_err(format!(
                        "sigma has an unknown key {key:?}: the keys are 'weights', 'goal', 'tau'"
                    )))
                }
            };
            let x: f64 = val.extract().map_err(|_| {
                PyTypeError::new_err(format!("sigma[{key:?}] must be a number, got {val}"))
            })?;
            if let Some(s) = v.get_mut(slot) {
                *s = x;
            }
        }
        for (name, on) in [
            ("weights", params.weights),
            ("goal", params.goal),
            ("tau", params.tau),
        ] {
            if on && !d.contains(name)? {
                return Err(PyValueError::new_err(format!(
                    "sigma lacks {name:?}, which is searched: give a standard deviation for it"
                )));
            }
        }
        return Ok(opt::Sigma::Groups {
            weights: v[0],
            goal: v[1],
            tau: v[2],
        });
    }
    if let Ok(x) = s.extract::<f64>() {
        return Ok(opt::Sigma::uniform(x));
    }
    let ro = readonly(s, "sigma")?;
    if ro.ndim() != 1 {
        return Err(PyValueError::new_err(
            "sigma must be a number, a dict by group or a 1-D array (one value per parameter)",
        ));
    }
    Ok(opt::Sigma::PerParameter(
        ro.as_array().iter().copied().collect(),
    ))
}

/// Candidates per update when `n_samples` is not given.
const DEFAULT_SAMPLES: usize = 10;

/// `n_samples=`: an int of at least 2.
fn samples_arg(n: &Bound<'_, PyAny>) -> PyResult<usize> {
    if n.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err("n_samples must be an int, got bool"));
    }
    let v: i64 = n
        .extract()
        .map_err(|_| PyTypeError::new_err(format!("n_samples must be an int, got {n}")))?;
    if !(2..=1_000_000).contains(&v) {
        return Err(PyValueError::new_err(format!(
            "n_samples must be at least 2 (an update compares candidates) and at most 10^6, got {v}"
        )));
    }
    Ok(v as usize)
}

/// Costs as given to `tell`: float64 values, one per candidate (NaN checked by the
/// optimiser, which names it).
fn costs_arg(obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let ro = readonly(obj, "costs")?;
    if ro.ndim() != 1 {
        return Err(PyValueError::new_err(format!(
            "costs must be a 1-D sequence (one cost per candidate), got {} dimensions",
            ro.ndim()
        )));
    }
    Ok(ro.as_array().iter().copied().collect())
}

#[allow(clippy::too_many_arguments)]
fn build(
    py: Python<'_>,
    dmp: &PyDiscrete,
    method: &str,
    params: Option<&Bound<'_, PyAny>>,
    sigma: Option<&Bound<'_, PyAny>>,
    n_samples: Option<&Bound<'_, PyAny>>,
    seed: u64,
    dofs: Option<&Bound<'_, PyAny>>,
    (h, covariance, floor, decay): (f64, &str, f64, f64),
) -> PyResult<(Template, opt::Optimizer)> {
    let (template, model, rollout) = Template::of(dmp)?;
    let params = match params {
        Some(p) => params_arg(p, dofs)?,
        None => params_arg(PyString::new(py, "weights").as_any(), dofs)?,
    };
    let options = opt::Options {
        method: method_arg(method, h, covariance, floor, decay)?,
        n_samples: match n_samples {
            Some(n) => samples_arg(n)?,
            None => DEFAULT_SAMPLES,
        },
        seed,
        sigma: sigma_arg(sigma, &params)?,
        params,
    };
    let o = opt::Optimizer::new(&model, &rollout, &options).map_err(opt_err)?;
    Ok((template, o))
}

/// Policy improvement of a DiscreteDMP by PI^BB or CMA-ES, ask/tell.
///
/// Optimizer(dmp, method="pibb", params=("weights",), sigma=None, n_samples=10, seed=0,
///           *, dofs=None, h=10.0, covariance="adapt", floor=0.1, decay=0.9)
///
/// ask() gives n_samples candidate DiscreteDMPs; tell(costs) updates the search from their
/// costs (lower is better; inf marks a failed candidate).
#[pyclass(module = "dmpkit", name = "Optimizer")]
pub struct PyOptimizer {
    template: Template,
    inner: opt::Optimizer,
}

#[pymethods]
impl PyOptimizer {
    #[new]
    #[pyo3(signature = (dmp, method="pibb", params=None, sigma=None, n_samples=None, seed=0, *,
                        dofs=None, h=10.0, covariance="adapt", floor=0.1, decay=0.9))]
    #[pyo3(
        text_signature = "(dmp, method='pibb', params=('weights',), sigma=None, n_samples=10, seed=0, *, dofs=None, h=10.0, covariance='adapt', floor=0.1, decay=0.9)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        dmp: PyRef<'_, PyDiscrete>,
        method: &str,
        params: Option<&Bound<'_, PyAny>>,
        sigma: Option<&Bound<'_, PyAny>>,
        n_samples: Option<&Bound<'_, PyAny>>,
        seed: u64,
        dofs: Option<&Bound<'_, PyAny>>,
        h: f64,
        covariance: &str,
        floor: f64,
        decay: f64,
    ) -> PyResult<Self> {
        let (template, inner) = build(
            py,
            &dmp,
            method,
            params,
            sigma,
            n_samples,
            seed,
            dofs,
            (h, covariance, floor, decay),
        )?;
        Ok(PyOptimizer { template, inner })
    }

    /// ask() -> list[DiscreteDMP]
    ///
    /// n_samples candidates drawn from the search distribution. Asking again before
    /// tell() draws a new batch (the previous one is dropped).
    fn ask(&mut self, py: Python<'_>) -> PyResult<Vec<Py<PyDiscrete>>> {
        let cands = self.inner.ask().map_err(opt_err)?;
        cands
            .into_iter()
            .map(|c| Py::new(py, self.template.make(c)?))
            .collect()
    }

    /// tell(costs)
    ///
    /// The costs of the last ask()'s candidates, in their order (n_samples numbers; inf
    /// for a failed candidate, NaN is an error). Updates the search distribution.
    fn tell(&mut self, costs: &Bound<'_, PyAny>) -> PyResult<()> {
        let c = costs_arg(costs)?;
        self.inner.tell(&c).map_err(opt_err)
    }

    /// The lowest-cost candidate told so far (None before the first tell).
    #[getter]
    fn best(&self, py: Python<'_>) -> PyResult<Option<Py<PyDiscrete>>> {
        match self.inner.best() {
            None => Ok(None),
            Some(r) => {
                let (c, _) = r.map_err(opt_err)?;
                Ok(Some(Py::new(py, self.template.make(c)?)?))
            }
        }
    }

    /// The cost of `best` (None before the first tell).
    #[getter]
    fn best_cost(&self) -> PyResult<Option<f64>> {
        self.inner
            .best()
            .map(|r| r.map(|(_, c)| c).map_err(opt_err))
            .transpose()
    }

    /// The costs told, one row per update: float64 array (updates, n_samples).
    #[getter]
    fn history<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let h = self.inner.history();
        let flat: Vec<f64> = h.concat();
        PyArray1::from_vec(py, flat).reshape([h.len(), self.inner.n_samples()])
    }

    /// The mean of the search distribution as a DiscreteDMP.
    #[getter]
    fn mean(&self) -> PyResult<PyDiscrete> {
        self.template.make(self.inner.mean().map_err(opt_err)?)
    }

    /// The parameters of the mean, float64 array (n_params,), in the order of `names`.
    #[getter]
    fn theta<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_vec(
            py,
            self.inner.mean().map_err(opt_err)?.theta,
        ))
    }

    /// Standard deviation of the search along each parameter, in its own units.
    #[getter]
    fn spread<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.spread())
    }

    /// The parameters' names: "weights[j][i]", "goal[j]", "tau".
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner.names()
    }
    /// Number of parameters searched.
    #[getter]
    fn n_params(&self) -> usize {
        self.inner.dim()
    }
    /// Candidates per update.
    #[getter]
    fn n_samples(&self) -> usize {
        self.inner.n_samples()
    }
    /// Updates done (tell calls).
    #[getter]
    fn updates(&self) -> usize {
        self.inner.updates()
    }
    /// "pibb" or "cmaes".
    #[getter]
    fn method(&self) -> &'static str {
        self.inner.method().name()
    }

    fn __repr__(&self) -> String {
        format!(
            "Optimizer(method='{}', n_params={}, n_samples={}, updates={})",
            self.inner.method().name(),
            self.inner.dim(),
            self.inner.n_samples(),
            self.inner.updates()
        )
    }
}

/// Rollouts of `runs` (model, options) on one grid, in parallel without the GIL: the
/// arrays T (P,), Y, YD, YDD (N·P·D values each).
type Batch = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, usize);

fn roll_many(
    py: Python<'_>,
    runs: Vec<(DiscreteDmp, RolloutOptions)>,
    derivatives: bool,
) -> PyResult<Batch> {
    let out: Vec<dmpkit_core::Result<Trajectory>> = py.detach(|| {
        runs.par_iter()
            .map(|(dmp, o)| {
                dmp.rollout(o).map(|mut tr| {
                    if !derivatives {
                        // not returned: free them now (the batch's peak memory)
                        (tr.yd, tr.ydd) = (None, None);
                    }
                    tr
                })
            })
            .collect()
    });
    let mut t = Vec::new();
    let (mut y, mut yd, mut ydd) = (Vec::new(), Vec::new(), Vec::new());
    let mut p = 0;
    for (k, r) in out.into_iter().enumerate() {
        let tr = r.map_err(|e| core_err_as(&e, format!("rollout {k}: {e}")))?;
        if k == 0 {
            p = tr.len();
            t = tr.t.clone();
            let cap = runs.len() * tr.y.len();
            y.reserve_exact(cap);
            if derivatives {
                yd.reserve_exact(cap);
                ydd.reserve_exact(cap);
            }
        } else if tr.len() != p {
            return Err(PyValueError::new_err(format!(
                "rollout {k} has {} samples, rollout 0 {p}: give the same dt and duration",
                tr.len()
            )));
        }
        let (v, vd, vdd) = (tr.y, tr.yd.unwrap_or_default(), tr.ydd.unwrap_or_default());
        if !(dmpkit_core::simd::all_finite(&v)
            && dmpkit_core::simd::all_finite(&vd)
            && dmpkit_core::simd::all_finite(&vdd))
        {
            return Err(PyValueError::new_err(format!(
                "rollout {k} overflows double precision: its weights or goal are too large"
            )));
        }
        y.extend_from_slice(&v);
        yd.extend_from_slice(&vd);
        ydd.extend_from_slice(&vdd);
    }
    Ok((t, y, yd, ydd, p))
}

/// The common grid of a batch: `dt` (given or the models' common one) and `duration`
/// (given or the longest τ).
fn grid(
    runs: &mut [(DiscreteDmp, RolloutOptions)],
    dt: Option<f64>,
    duration: Option<f64>,
) -> PyResult<()> {
    let dt = match dt {
        Some(v) => positive("dt", v)?,
        None => {
            let first = runs.first().map(|(d, _)| d.dt()).unwrap_or(0.001);
            if let Some((k, (d, _))) = runs.iter().enumerate().find(|(_, (d, _))| d.dt() != first) {
                return Err(PyValueError::new_err(format!(
                    "DMP {k} has dt = {}, DMP 0 dt = {first}: pass dt= for a common grid",
                    d.dt()
                )));
            }
            first
        }
    };
    let duration = match duration {
        Some(v) => positive("duration", v)?,
        None => runs
            .iter()
            .map(|(d, o)| o.tau.unwrap_or(d.tau()))
            .fold(0.0, f64::max),
    };
    for (_, o) in runs.iter_mut() {
        o.dt = Some(dt);
        o.duration = Some(duration);
    }
    Ok(())
}

type Arrays<'py> = Bound<'py, PyTuple>;

fn batch_arrays<'py>(
    py: Python<'py>,
    b: Batch,
    n: usize,
    d: usize,
    derivatives: bool,
) -> PyResult<Arrays<'py>> {
    let (t, y, yd, ydd, p) = b;
    let t = PyArray1::from_vec(py, t).into_any();
    let cube = |v: Vec<f64>| -> PyResult<Bound<'py, PyAny>> {
        Ok(PyArray1::from_vec(py, v).reshape([n, p, d])?.into_any())
    };
    if derivatives {
        PyTuple::new(py, [t, cube(y)?, cube(yd)?, cube(ydd)?])
    } else {
        PyTuple::new(py, [t, cube(y)?])
    }
}

/// rollout_batch(dmps, dt=None, duration=None, derivatives=False) -> (T, Y) or (T, Y, YD, YDD)
///
/// Rolls out DiscreteDMPs (the same n_dims) on one time grid, in parallel and without
/// the GIL: T (P,), Y (N, P, n_dims). dt: default the models' (which must agree);
/// duration: default the longest tau of the batch (a discrete DMP settles at its goal
/// after tau). Each runs with its configured start, goal, tau and start velocity, like
/// open_loop(); a DiscreteDMP with a goal_yd (docs/MODEL.md §12) is refused.
#[pyfunction]
#[pyo3(signature = (dmps, dt=None, duration=None, derivatives=false))]
pub fn rollout_batch<'py>(
    py: Python<'py>,
    dmps: &Bound<'py, PyAny>,
    dt: Option<f64>,
    duration: Option<f64>,
    derivatives: bool,
) -> PyResult<Arrays<'py>> {
    let items: Vec<Bound<'py, PyAny>> = dmps
        .try_iter()
        .map_err(|_| PyTypeError::new_err("dmps must be a sequence of DiscreteDMP"))?
        .collect::<PyResult<_>>()?;
    if items.is_empty() {
        return Err(PyValueError::new_err("dmps is empty: nothing to roll out"));
    }
    let mut runs = Vec::with_capacity(items.len());
    let mut dims = None;
    for (k, it) in items.iter().enumerate() {
        let d = crate::sequence::dmp_item(it, k)?;
        let live = d
            .live()?
            .world_discrete(&format!("dmps[{k}]: rollout_batch"))?;
        let n = live.dims();
        if *dims.get_or_insert(n) != n {
            return Err(PyValueError::new_err(format!(
                "dmps[{k}] has n_dims={n}, dmps[0] n_dims={}: a batch shares one shape",
                dims.unwrap_or(0)
            )));
        }
        if live.goal_yd.is_some() {
            return Err(PyValueError::new_err(format!(
                "dmps[{k}] has a goal_yd (a moving goal, docs/MODEL.md §12), which \
                 rollout_batch does not run: configure(goal_yd=None) or use open_loop()"
            )));
        }
        runs.push((live.dmp.clone(), live.rollout_options(None, None)));
    }
    grid(&mut runs, dt, duration)?;
    let n = runs.len();
    let b = roll_many(py, runs, derivatives)?;
    batch_arrays(py, b, n, dims.unwrap_or(0), derivatives)
}

/// Costs of candidates: a Python `cost(dmp)` per candidate, or one
/// `batch_cost(T, Y, YD, YDD)` over their rollouts.
enum CostFn<'a, 'py> {
    Each(&'a Bound<'py, PyAny>),
    Batch(&'a Bound<'py, PyAny>, Option<f64>),
}

impl CostFn<'_, '_> {
    /// The cost of one candidate.
    fn one(&self, py: Python<'_>, t: &Template, c: opt::Candidate, what: &str) -> PyResult<f64> {
        let v = self.eval(py, t, vec![c], &|_| what.to_string())?;
        v.first()
            .copied()
            .ok_or_else(|| PyValueError::new_err("no cost returned"))
    }

    fn eval(
        &self,
        py: Python<'_>,
        t: &Template,
        cands: Vec<opt::Candidate>,
        what: &dyn Fn(usize) -> String,
    ) -> PyResult<Vec<f64>> {
        let n = cands.len();
        let costs: Vec<f64> = match self {
            CostFn::Each(f) => cands
                .into_iter()
                .enumerate()
                .map(|(k, c)| {
                    let d = Py::new(py, t.make(c)?)?;
                    let v = f.call1((d,))?;
                    v.extract::<f64>().map_err(|_| {
                        PyTypeError::new_err(format!(
                            "cost must return a number, got {} for {}",
                            v.get_type(),
                            what(k)
                        ))
                    })
                })
                .collect::<PyResult<_>>()?,
            CostFn::Batch(f, duration) => {
                let d = cands.first().map(|c| c.dmp.dims()).unwrap_or(0);
                let mut runs: Vec<_> = cands.into_iter().map(|c| (c.dmp, c.rollout)).collect();
                grid(&mut runs, None, *duration)?;
                let b = roll_many(py, runs, true)?;
                let args = batch_arrays(py, b, n, d, true)?;
                let v = f.call1(args)?;
                let c = costs_arg(&v)?;
                if c.len() != n {
                    return Err(PyValueError::new_err(format!(
                        "batch_cost must return {n} costs (one per rollout), got {}",
                        c.len()
                    )));
                }
                c
            }
        };
        if let Some((k, c)) = costs
            .iter()
            .enumerate()
            .find(|(_, c)| c.is_nan() || **c == f64::NEG_INFINITY)
        {
            return Err(PyValueError::new_err(format!(
                "the cost of {} is {c}: costs must be numbers (inf marks a failure)",
                what(k)
            )));
        }
        Ok(costs)
    }
}

/// optimize(dmp, cost=None, n_updates=40, n_samples=10, method="pibb", seed=0, *,
///          params=("weights",), sigma=None, dofs=None, batch_cost=None, duration=None,
///          h=10.0, covariance="adapt", floor=0.1, decay=0.9) -> (best_dmp, costs_per_update)
///
/// n_updates updates of n_samples candidates; the mean is evaluated before the first
/// update and after each. cost(dmp) -> float is called once per candidate (a
/// DiscreteDMP); or batch_cost(T, Y, YD, YDD) -> (N,) costs gets the rollouts of a whole
/// batch at once (Y etc. of shape (N, P, n_dims), rolled out in parallel without the
/// GIL, for `duration` s or the longest tau). Returns the lowest-cost primitive
/// evaluated and the mean's costs, float64 array (n_updates + 1,).
#[pyfunction]
#[pyo3(signature = (dmp, cost=None, n_updates=40, n_samples=None, method="pibb", seed=0, *,
                    params=None, sigma=None, dofs=None, batch_cost=None, duration=None,
                    h=10.0, covariance="adapt", floor=0.1, decay=0.9))]
#[allow(clippy::too_many_arguments)]
pub fn optimize<'py>(
    py: Python<'py>,
    dmp: PyRef<'_, PyDiscrete>,
    cost: Option<&Bound<'py, PyAny>>,
    n_updates: i64,
    n_samples: Option<&Bound<'py, PyAny>>,
    method: &str,
    seed: u64,
    params: Option<&Bound<'py, PyAny>>,
    sigma: Option<&Bound<'py, PyAny>>,
    dofs: Option<&Bound<'py, PyAny>>,
    batch_cost: Option<&Bound<'py, PyAny>>,
    duration: Option<f64>,
    h: f64,
    covariance: &str,
    floor: f64,
    decay: f64,
) -> PyResult<(Py<PyDiscrete>, Bound<'py, PyArray1<f64>>)> {
    let f = match (given(cost), given(batch_cost)) {
        (Some(c), None) => CostFn::Each(c),
        (None, Some(b)) => CostFn::Batch(b, positive_or_none("duration", duration)?),
        (None, None) => {
            return Err(PyTypeError::new_err(
                "optimize needs cost(dmp) -> float or batch_cost(T, Y, YD, YDD) -> costs",
            ))
        }
        (Some(_), Some(_)) => {
            return Err(PyValueError::new_err("give cost or batch_cost, not both"))
        }
    };
    for (name, c) in [("cost", cost), ("batch_cost", batch_cost)] {
        if let Some(c) = given(c) {
            if !c.is_callable() {
                return Err(PyTypeError::new_err(format!("{name} must be callable")));
            }
        }
    }
    if !(0..=1_000_000).contains(&n_updates) {
        return Err(PyValueError::new_err(format!(
            "n_updates must be between 0 and 10^6, got {n_updates}"
        )));
    }
    let (t, mut o) = build(
        py,
        &dmp,
        method,
        params,
        sigma,
        n_samples,
        seed,
        dofs,
        (h, covariance, floor, decay),
    )?;
    drop(dmp);
    let mean = o.mean().map_err(opt_err)?;
    let c0 = f.one(py, &t, mean.clone(), "the starting primitive")?;
    let mut curve = vec![c0];
    let (mut best, mut best_cost) = (mean, c0);
    for u in 1..=n_updates {
        let cands = o.ask().map_err(opt_err)?;
        let costs = f.eval(py, &t, cands.clone(), &|k| {
            format!("candidate {k} of update {u}")
        })?;
        o.tell(&costs).map_err(opt_err)?;
        if let Some((c, &v)) = cands.iter().zip(&costs).min_by(|a, b| a.1.total_cmp(b.1)) {
            if v < best_cost {
                best_cost = v;
                best = c.clone();
            }
        }
        let mean = o.mean().map_err(opt_err)?;
        let cm = f.one(py, &t, mean.clone(), &format!("the mean after update {u}"))?;
        curve.push(cm);
        if cm < best_cost {
            best_cost = cm;
            best = mean;
        }
    }
    Ok((Py::new(py, t.make(best)?)?, PyArray1::from_vec(py, curve)))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyOptimizer>()?;
    m.add_function(wrap_pyfunction!(optimize, m)?)?;
    m.add_function(wrap_pyfunction!(rollout_batch, m)?)?;
    Ok(())
}
