//! Obstacle avoidance (paper eqs. 3.2–3.4, spheres as the core's extension) for
//! `DiscreteDMP`: the `Obstacles` class holds the core's `ObstacleAvoidance`, and
//! `open_loop(obstacles=...)` / `step(obstacles=...)` run the core's coupled rollout and
//! coupled step with it (`holding::step_terms`). Only arguments, shapes and errors are translated here; the
//! coupling term is the core's.

use dmpkit_core::coupling::{Obstacle, ObstacleAvoidance};
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::convert::{array, given, matrix, non_negative, positive, reduce_tuple, shape_str};
use crate::error::core_err;

/// Largest |centre coordinate| or radius accepted (as for starts and goals).
const MAX_COORD: f64 = 1e300;

/// Point or spherical obstacles for a 2-D or 3-D DiscreteDMP (Ijspeert et al. 2013,
/// eqs. 3.2–3.4).
///
/// Obstacles(centers, radii=None, gamma=1000.0, beta=20/pi)
///
/// centers: shape (K, 2) or (K, 3), one obstacle per row (or (2,) / (3,) for one).
/// radii: shape (K,) or a scalar for all; None or 0 = points (the paper's formula). A
/// sphere (radius > 0, dmpkit's extension) measures the angle to its tangent cone and
/// pushes hardest on a heading into it. gamma: gain (paper 1000); beta: angular decay
/// (paper 20/pi). The coupling C_t = gamma R yd theta exp(-beta theta), summed over the
/// obstacles, turns the velocity away from each obstacle. Pass it to
/// DiscreteDMP.open_loop(obstacles=...) or DiscreteDMP.step(obstacles=...); the DMP must
/// have as many DOFs as the centers have columns. Immutable; picklable.
#[pyclass(module = "dmpkit", name = "Obstacles")]
pub struct PyObstacles {
    avoid: ObstacleAvoidance,
    dims: usize,
}

fn too_large(name: &str, v: f64) -> PyErr {
    PyValueError::new_err(format!(
        "{name} = {v:e} is too large: at most 1e300 in magnitude"
    ))
}

impl PyObstacles {
    /// ValueError unless a DMP with `dims` DOFs can use these obstacles.
    fn check(&self, dims: usize) -> PyResult<()> {
        if dims != 2 && dims != 3 {
            return Err(PyValueError::new_err(format!(
                "obstacles: obstacle avoidance needs a DiscreteDMP with 2 or 3 DOFs, this one \
                 has {dims}"
            )));
        }
        if dims != self.dims {
            return Err(PyValueError::new_err(format!(
                "obstacles: the obstacles are {}-D (centers of shape (K, {})) but this \
                 DiscreteDMP has {dims} DOFs",
                self.dims, self.dims
            )));
        }
        Ok(())
    }

    /// The core's term for a rollout (a copy, so the rollout can run without the GIL).
    pub(crate) fn for_rollout(&self, dims: usize) -> PyResult<ObstacleAvoidance> {
        self.check(dims)?;
        Ok(self.avoid.clone())
    }

    /// The core's term for one step (no copy: `step` keeps the GIL).
    pub(crate) fn for_step(&mut self, dims: usize) -> PyResult<&mut ObstacleAvoidance> {
        self.check(dims)?;
        Ok(&mut self.avoid)
    }

    fn centers_flat(&self) -> Vec<f64> {
        let d = self.dims;
        self.avoid
            .obstacles
            .iter()
            .flat_map(|o| o.center.into_iter().take(d))
            .collect()
    }

    fn radii_vec(&self) -> Vec<f64> {
        self.avoid.obstacles.iter().map(|o| o.radius).collect()
    }
}

#[pymethods]
impl PyObstacles {
    #[new]
    #[pyo3(signature = (centers, radii=None, gamma=1000.0, beta=std::f64::consts::FRAC_1_PI * 20.0))]
    #[pyo3(text_signature = "(centers, radii=None, gamma=1000.0, beta=6.366197723675814)")]
    fn new(
        centers: &Bound<'_, PyAny>,
        radii: Option<&Bound<'_, PyAny>>,
        gamma: f64,
        beta: f64,
    ) -> PyResult<Self> {
        let c = array(centers, "centers")?;
        let (k, d) = match c.shape.as_slice() {
            [d] => (1, *d),
            [k, d] => (*k, *d),
            _ => (0, 0),
        };
        if d != 2 && d != 3 {
            return Err(PyValueError::new_err(format!(
                "centers must have shape (K, 2) or (K, 3) (one obstacle per row; (2,) or (3,) \
                 for one), got shape {}",
                shape_str(&c.shape)
            )));
        }
        if let Some((i, v)) = c.data.iter().enumerate().find(|(_, v)| v.abs() > MAX_COORD) {
            return Err(too_large(&format!("centers[{}, {}]", i / d, i % d), *v));
        }
        let radii = match given(radii) {
            None => vec![0.0; k],
            Some(obj) => {
                let r = array(obj, "radii")?;
                match (r.shape.as_slice(), r.data.first()) {
                    ([], Some(v)) => vec![*v; k],
                    ([n], _) if *n == k => r.data,
                    _ => {
                        return Err(PyValueError::new_err(format!(
                            "radii must be a scalar or have shape ({k},) (one per obstacle), \
                             got shape {}",
                            shape_str(&r.shape)
                        )))
                    }
                }
            }
        };
        for (i, r) in radii.iter().enumerate() {
            if *r < 0.0 {
                return Err(PyValueError::new_err(format!(
                    "radii[{i}] = {r}: a radius must be ≥ 0 (0 = a point)"
                )));
            }
            if *r > MAX_COORD {
                return Err(too_large(&format!("radii[{i}]"), *r));
            }
        }
        non_negative("gamma", gamma)?;
        positive("beta", beta)?;
        let obstacles = c
            .data
            .chunks_exact(d)
            .zip(&radii)
            .map(|(p, &radius)| {
                let mut center = [0.0; 3];
                center.iter_mut().zip(p).for_each(|(a, b)| *a = *b);
                Obstacle { center, radius }
            })
            .collect();
        let mut avoid = ObstacleAvoidance::new(d, obstacles).map_err(core_err)?;
        avoid.gamma = gamma;
        avoid.beta = beta;
        Ok(PyObstacles { avoid, dims: d })
    }

    /// Centres, a float64 array of shape (K, n_dims) (a copy).
    #[getter]
    fn centers<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let k = self.avoid.obstacles.len();
        Ok(matrix(py, self.centers_flat(), [k, self.dims])?.into_any())
    }

    /// Radii, a float64 array of shape (K,) (0 = a point).
    #[getter]
    fn radii<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.radii_vec())
    }

    /// Gain gamma (paper: 1000).
    #[getter]
    fn gamma(&self) -> f64 {
        self.avoid.gamma
    }

    /// Angular decay beta (paper: 20/pi).
    #[getter]
    fn beta(&self) -> f64 {
        self.avoid.beta
    }

    /// Dimension of the centres (2 or 3): the DOF count of the DMPs they apply to.
    #[getter]
    fn n_dims(&self) -> usize {
        self.dims
    }

    fn __len__(&self) -> usize {
        self.avoid.obstacles.len()
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let args = (
            self.centers(py)?,
            self.radii(py),
            self.avoid.gamma,
            self.avoid.beta,
        )
            .into_pyobject(py)?
            .into_any();
        reduce_tuple::<Self>(py, args, None)
    }

    fn __repr__(&self) -> String {
        let d = self.dims;
        let rows: Vec<String> = self
            .avoid
            .obstacles
            .iter()
            .map(|o| {
                let c: Vec<String> = o.center.iter().take(d).map(|v| format!("{v:?}")).collect();
                format!("[{}]", c.join(", "))
            })
            .collect();
        let radii: Vec<String> = self.radii_vec().iter().map(|v| format!("{v:?}")).collect();
        format!(
            "Obstacles(centers=[{}], radii=[{}], gamma={:?}, beta={:?})",
            rows.join(", "),
            radii.join(", "),
            self.avoid.gamma,
            self.avoid.beta
        )
    }
}
