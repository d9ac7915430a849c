//! Adaptive frequency and phase locking (paper eq. 3.7, Figure 10) for `RhythmicDMP`:
//! `AdaptiveFrequency` holds the core's coupling term, `BeatTracker` the core's beat-event
//! estimator, and `RhythmicDMP.step(frequency=...)` runs the core's coupled step with the
//! term. Only arguments and errors are translated here.

use dmpkit_core::coupling::{AdaptiveFrequency, BeatTracker};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::convert::{finite_value as finite, non_negative, reduce_tuple};

/// Adaptive frequency and phase locking of a RhythmicDMP to an external rhythm
/// (Ijspeert et al. 2013, eq. 3.7).
///
/// AdaptiveFrequency(k_omega=10.0, k_phi=None, phase_offset=0.0, omega=0.0)
///
/// tau φ' = ω, tau ω' = k_omega (ω_ext − ω) + k_phi wrap(φ_ext − φ + phase_offset), with
/// ω the frequency relative to the learned one (1 replays it; 0, the default start, is
/// rest). Before each step give the external rhythm's phase (rad) and angular frequency
/// (rad/s) with set_external (e.g. from BeatTracker.estimate), then call
/// RhythmicDMP.step(frequency=lock). ω scales tau in the canonical and transformation
/// systems, so the waveform is kept at any frequency. k_phi=None: equal to k_omega.
/// Mutable (keeps ω); picklable.
#[pyclass(module = "dmpkit", name = "AdaptiveFrequency")]
pub struct PyAdaptiveFrequency {
    term: AdaptiveFrequency,
    /// External angular frequency, rad/s (converted to ω_ext with the DMP's τ per step).
    omega_ext: Option<f64>,
}

impl PyAdaptiveFrequency {
    /// The core's term for one step of a DMP whose running `τ` is `tau`.
    pub(crate) fn for_step(&mut self, tau: f64) -> &mut AdaptiveFrequency {
        self.term.omega_ext = self.omega_ext.map(|w| w * tau);
        &mut self.term
    }
}

#[pymethods]
impl PyAdaptiveFrequency {
    #[new]
    #[pyo3(signature = (k_omega=10.0, k_phi=None, phase_offset=0.0, omega=0.0))]
    fn new(k_omega: f64, k_phi: Option<f64>, phase_offset: f64, omega: f64) -> PyResult<Self> {
        let mut term = AdaptiveFrequency::new(non_negative("k_omega", k_omega)?);
        term.k_phi = non_negative("k_phi", k_phi.unwrap_or(k_omega))?;
        term.phase_offset = finite("phase_offset", phase_offset)?;
        term.omega = non_negative("omega", omega)?;
        Ok(PyAdaptiveFrequency {
            term,
            omega_ext: None,
        })
    }

    /// set_external(phase, angular_frequency) -> None: the external rhythm now (phase in
    /// rad, any range; angular frequency in rad/s, ≥ 0), for the next steps.
    fn set_external(&mut self, phase: f64, angular_frequency: f64) -> PyResult<()> {
        self.term.phase_ext = finite("phase", phase)?;
        self.omega_ext = Some(non_negative("angular_frequency", angular_frequency)?);
        Ok(())
    }

    /// clear_external() -> None: no external rhythm: ω stays where it is.
    fn clear_external(&mut self) {
        self.omega_ext = None;
    }

    /// Relative frequency ω (1 = the learned one, 0 = rest); settable.
    #[getter]
    fn get_omega(&self) -> f64 {
        self.term.omega
    }
    #[setter]
    fn set_omega(&mut self, v: f64) -> PyResult<()> {
        self.term.omega = non_negative("omega", v)?;
        Ok(())
    }

    /// Gain k_omega of the frequency error.
    #[getter]
    fn k_omega(&self) -> f64 {
        self.term.k_omega
    }

    /// Gain k_phi of the phase error.
    #[getter]
    fn k_phi(&self) -> f64 {
        self.term.k_phi
    }

    /// Desired phase offset to the external rhythm, rad; settable.
    #[getter]
    fn get_phase_offset(&self) -> f64 {
        self.term.phase_offset
    }
    #[setter]
    fn set_phase_offset(&mut self, v: f64) -> PyResult<()> {
        self.term.phase_offset = finite("phase_offset", v)?;
        Ok(())
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let t = &self.term;
        let args = (t.k_omega, t.k_phi, t.phase_offset, t.omega)
            .into_pyobject(py)?
            .into_any();
        let state = (t.phase_ext, self.omega_ext).into_pyobject(py)?.into_any();
        reduce_tuple::<Self>(py, args, Some(state))
    }

    fn __setstate__(&mut self, state: (f64, Option<f64>)) -> PyResult<()> {
        self.term.phase_ext = finite("phase", state.0)?;
        self.omega_ext = state
            .1
            .map(|w| non_negative("angular_frequency", w))
            .transpose()?;
        Ok(())
    }

    fn __repr__(&self) -> String {
        let t = &self.term;
        format!(
            "AdaptiveFrequency(k_omega={:?}, k_phi={:?}, phase_offset={:?}, omega={:?})",
            t.k_omega, t.k_phi, t.phase_offset, t.omega
        )
    }
}

/// Phase and angular frequency of an external rhythm known only from its beat events
/// (beat k is phase 2πk), for AdaptiveFrequency.set_external.
///
/// BeatTracker()
///
/// beat(t) records a beat at time t (s); estimate(t) gives (phase in [0, 2π), angular
/// frequency in rad/s) once two beats were heard, else None. The next interval is
/// predicted from the last two (a linear trend: a steadily speeding-up metronome is
/// followed without lag) and the phase is extrapolated between beats. Not picklable (a
/// live estimator: start a new one and feed it beats).
#[pyclass(module = "dmpkit", name = "BeatTracker")]
#[derive(Default)]
pub struct PyBeatTracker {
    inner: BeatTracker,
}

#[pymethods]
impl PyBeatTracker {
    #[new]
    fn new() -> Self {
        PyBeatTracker::default()
    }

    /// beat(t) -> None: a beat heard at time t, s (finite; a time not after the last beat
    /// only moves the last beat).
    fn beat(&mut self, t: f64) -> PyResult<()> {
        self.inner.beat(finite("t", t)?);
        Ok(())
    }

    /// estimate(t) -> (phase, angular_frequency) or None before the second beat.
    fn estimate(&self, t: f64) -> PyResult<Option<(f64, f64)>> {
        Ok(self.inner.estimate(finite("t", t)?))
    }

    /// The predicted length of the current inter-beat interval, s (None before two beats).
    #[getter]
    fn predicted_period(&self) -> Option<f64> {
        self.inner.predicted_period()
    }

    fn __repr__(&self) -> String {
        match self.inner.predicted_period() {
            Some(p) => format!("BeatTracker(predicted_period={p:?})"),
            None => "BeatTracker(fewer than two beats)".to_string(),
        }
    }
}
