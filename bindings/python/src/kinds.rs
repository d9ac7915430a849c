//! The model kinds behind `DiscreteDMP` and `RhythmicDMP`: one enum over the concrete
//! `Live<C, B>` types (the six non-pose kinds of `dmpkit::Model`), and the one macro
//! that dispatches over its variants, so each Python method is written once.

use dmpkit_core::model::Kind;
use dmpkit_core::{
    ExponentialDecay, FourierBasis, GaussianBasis, HopfOscillator, Model, PhaseOscillator,
    SecondOrderDecay, State, VonMisesBasis,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::Live;

/// A learned model of any non-pose kind, with its run-time configuration and state.
pub(crate) enum AnyLive {
    /// Eqs. 2.1–2.4.
    Discrete(Live<ExponentialDecay, GaussianBasis>),
    /// The second-order canonical system, eqs. 2.16–2.17.
    SecondOrder(Live<SecondOrderDecay, GaussianBasis>),
    /// Learned in a start-to-goal frame (paper section 3.4): the DMP in local
    /// coordinates (its `y0`/`goal` the world ones) and the learned length `L`.
    LocalFrame(Live<ExponentialDecay, GaussianBasis>, f64),
    /// Eqs. 2.1, 2.5–2.7.
    Rhythmic(Live<PhaseOscillator, VonMisesBasis>),
    /// Driven by a Hopf oscillator.
    Hopf(Live<HopfOscillator, VonMisesBasis>),
    /// The 2-D Fourier input of eqs. 2.21–2.22.
    Fourier(Live<PhaseOscillator, FourierBasis>),
}

/// `each!(live, l => expr)`: `expr` with `l` bound to the `Live<C, B>` of whichever
/// variant `live` is (the one place that lists them).
macro_rules! each {
    ($v:expr, $l:ident => $e:expr) => {
        match $v {
            $crate::kinds::AnyLive::Discrete($l) => $e,
            $crate::kinds::AnyLive::SecondOrder($l) => $e,
            $crate::kinds::AnyLive::LocalFrame($l, _) => $e,
            $crate::kinds::AnyLive::Rhythmic($l) => $e,
            $crate::kinds::AnyLive::Hopf($l) => $e,
            $crate::kinds::AnyLive::Fourier($l) => $e,
        }
    };
}

/// The discrete kind of `canonical` and `local_frame`, with the command line tool's
/// refusals (`dmp learn --canonical ... --local-frame`).
pub(crate) fn discrete_kind(canonical: &str, local_frame: bool) -> PyResult<Kind> {
    match (
        canonical.to_ascii_lowercase().replace('-', "_").as_str(),
        local_frame,
    ) {
        ("exponential", false) => Ok(Kind::Discrete),
        ("exponential", true) => Ok(Kind::DiscreteLocalFrame),
        ("second_order", false) => Ok(Kind::DiscreteSecondOrder),
        ("second_order", true) => Err(PyValueError::new_err(
            "local_frame=True applies to discrete models with the exponential canonical system",
        )),
        _ => Err(PyValueError::new_err(format!(
            "canonical must be 'exponential' (eq. 2.2) or 'second_order' (eqs. 2.16-2.17), \
             got {canonical:?}"
        ))),
    }
}

/// The rhythmic kind of `oscillator` and `fourier` (`dmp learn --kind rhythmic
/// --canonical phase|hopf --fourier`).
pub(crate) fn rhythmic_kind(oscillator: &str, fourier: bool) -> PyResult<Kind> {
    match (oscillator.to_ascii_lowercase().as_str(), fourier) {
        ("phase", false) => Ok(Kind::Rhythmic),
        ("phase", true) => Ok(Kind::RhythmicFourier),
        ("hopf", false) => Ok(Kind::RhythmicHopf),
        ("hopf", true) => Err(PyValueError::new_err(
            "fourier=True applies to rhythmic models with the phase oscillator",
        )),
        _ => Err(PyValueError::new_err(format!(
            "oscillator must be 'phase' (eq. 2.5) or 'hopf', got {oscillator:?}"
        ))),
    }
}

/// The Python options of a kind: (canonical or oscillator, local_frame or fourier).
pub(crate) fn kind_options(k: Kind) -> (&'static str, bool) {
    match k {
        Kind::DiscreteSecondOrder => ("second_order", false),
        Kind::DiscreteLocalFrame => ("exponential", true),
        Kind::RhythmicHopf => ("hopf", false),
        Kind::RhythmicFourier => ("phase", true),
        Kind::Rhythmic | Kind::CartesianRhythmic => ("phase", false),
        Kind::Discrete | Kind::Cartesian => ("exponential", false),
    }
}

/// Whether `k` is a point attractor.
pub(crate) fn is_discrete(k: Kind) -> bool {
    matches!(
        k,
        Kind::Discrete | Kind::DiscreteSecondOrder | Kind::DiscreteLocalFrame
    )
}

impl AnyLive {
    /// The running form of a loaded or learned model.
    pub(crate) fn new(m: Model) -> Self {
        match m {
            Model::Discrete(d) => AnyLive::Discrete(Live::new(d)),
            Model::SecondOrder(d) => AnyLive::SecondOrder(Live::new(d)),
            Model::LocalFrame(l) => AnyLive::LocalFrame(Live::new(l.local().clone()), l.length()),
            Model::Rhythmic(d) => AnyLive::Rhythmic(Live::new(d)),
            Model::Hopf(d) => AnyLive::Hopf(Live::new(d)),
            Model::Fourier(d) => AnyLive::Fourier(Live::new(d)),
        }
    }

    /// The learned model (weights as they are now).
    pub(crate) fn model(&self) -> PyResult<Model> {
        Ok(match self {
            AnyLive::Discrete(l) => Model::Discrete(l.dmp.clone()),
            AnyLive::SecondOrder(l) => Model::SecondOrder(l.dmp.clone()),
            AnyLive::LocalFrame(l, len) => Model::LocalFrame(frame(l, *len)?),
            AnyLive::Rhythmic(l) => Model::Rhythmic(l.dmp.clone()),
            AnyLive::Hopf(l) => Model::Hopf(l.dmp.clone()),
            AnyLive::Fourier(l) => Model::Fourier(l.dmp.clone()),
        })
    }

    pub(crate) fn kind(&self) -> Kind {
        match self {
            AnyLive::Discrete(_) => Kind::Discrete,
            AnyLive::SecondOrder(_) => Kind::DiscreteSecondOrder,
            AnyLive::LocalFrame(..) => Kind::DiscreteLocalFrame,
            AnyLive::Rhythmic(_) => Kind::Rhythmic,
            AnyLive::Hopf(_) => Kind::RhythmicHopf,
            AnyLive::Fourier(_) => Kind::RhythmicFourier,
        }
    }

    /// The model file: with `goal_velocity` for a discrete model that keeps a final
    /// velocity (docs/MODEL.md §12).
    pub(crate) fn json(&self) -> PyResult<String> {
        if let AnyLive::Discrete(l) = self {
            if let Some(gd) = &l.learned_gd {
                return dmpkit_core::FinalVelocityDmp::from_dmp(l.dmp.clone(), gd.clone())
                    .map(|m| m.to_json())
                    .map_err(crate::error::core_err);
            }
        }
        Ok(self.model()?.to_json())
    }

    /// The exponential discrete model in world coordinates, the one kind that `what`
    /// (policy improvement, sequences) takes.
    pub(crate) fn world_discrete(
        &self,
        what: &str,
    ) -> PyResult<&Live<ExponentialDecay, GaussianBasis>> {
        match self {
            AnyLive::Discrete(l) => Ok(l),
            other => Err(kind_refusal(what, other.kind())),
        }
    }

    /// An error for a local-frame model asked for `what` (the core replays a local-frame
    /// model whole, without coupling terms: `Model::rollout_with`).
    pub(crate) fn world_only(&self, what: &str) -> PyResult<()> {
        match self {
            AnyLive::LocalFrame(..) => Err(kind_refusal(what, Kind::DiscreteLocalFrame)),
            _ => Ok(()),
        }
    }

    /// The local-frame model (`None` for the other kinds).
    pub(crate) fn local_frame(&self) -> PyResult<Option<dmpkit_core::frame::LocalFrameDmp>> {
        match self {
            AnyLive::LocalFrame(l, len) => frame(l, *len).map(Some),
            _ => Ok(None),
        }
    }

    pub(crate) fn dims(&self) -> usize {
        each!(self, l => l.dims())
    }
    /// Kernels per DOF, the `n_basis` option that learns the model (the Fourier input
    /// has a cosine and a sine weight per kernel, eqs. 2.21–2.22).
    pub(crate) fn n_basis(&self) -> usize {
        match self {
            AnyLive::Fourier(l) => l.dmp.n_basis() / 2,
            l => each!(l, l => l.dmp.n_basis()),
        }
    }
    pub(crate) fn tau(&self) -> f64 {
        each!(self, l => l.tau)
    }
    pub(crate) fn st(&self) -> &State {
        each!(self, l => &l.st)
    }
    pub(crate) fn st_mut(&mut self) -> &mut State {
        each!(self, l => &mut l.st)
    }
    pub(crate) fn reset(&mut self) -> PyResult<()> {
        each!(self, l => l.reset())
    }
    pub(crate) fn configure(
        &mut self,
        start: Option<Vec<f64>>,
        goal: Option<Vec<f64>>,
        tau: Option<f64>,
        amplitude: Option<Vec<f64>>,
    ) {
        each!(self, l => l.configure(start, goal, tau, amplitude))
    }
    pub(crate) fn set_goal_filter(&mut self, a: Option<f64>) {
        each!(self, l => l.set_goal_filter(a))
    }
    pub(crate) fn set_amplitude_filter(&mut self, a: Option<f64>) {
        each!(self, l => l.set_amplitude_filter(a))
    }
    pub(crate) fn learned_gd(&self) -> Option<&Vec<f64>> {
        each!(self, l => l.learned_gd.as_ref())
    }
}

/// The local-frame model of the local DMP `l` and the learned length `len`.
fn frame(
    l: &Live<ExponentialDecay, GaussianBasis>,
    len: f64,
) -> PyResult<dmpkit_core::frame::LocalFrameDmp> {
    dmpkit_core::frame::LocalFrameDmp::from_parts(l.dmp.clone(), len)
        .map_err(crate::error::core_err)
}

/// `what` refused for a model of kind `k`, naming the kind.
pub(crate) fn kind_refusal(what: &str, k: Kind) -> PyErr {
    PyValueError::new_err(format!(
        "{what} is not available for a {} model",
        kind_name(k)
    ))
}

/// The core's name of a kind (`Model::kind_name`).
pub(crate) fn kind_name(k: Kind) -> &'static str {
    match k {
        Kind::Discrete => "discrete",
        Kind::Rhythmic => "rhythmic",
        Kind::DiscreteSecondOrder => "discrete (second-order canonical system)",
        Kind::RhythmicHopf => "rhythmic (Hopf oscillator)",
        Kind::RhythmicFourier => "rhythmic (2-D Fourier input)",
        Kind::DiscreteLocalFrame => "discrete (local frame)",
        Kind::Cartesian => "Cartesian pose",
        Kind::CartesianRhythmic => "rhythmic Cartesian pose",
    }
}

/// A model learned from `demos` as `kind`.
pub(crate) fn learn(
    kind: Kind,
    demos: &[dmpkit_core::Trajectory],
    o: &dmpkit_core::LearnOptions,
) -> dmpkit_core::Result<AnyLive> {
    Model::learn(kind, demos, o).map(AnyLive::new)
}

/// open_loop() of a local-frame model: the configured world start and goal, the local
/// movement scaled by `|g − y0| / L` and rotated onto their direction (`LocalFrameDmp::rollout`).
pub(crate) fn local_open_loop<'py>(
    py: Python<'py>,
    frame: &dmpkit_core::frame::LocalFrameDmp,
    live: &Live<ExponentialDecay, GaussianBasis>,
    dt: Option<f64>,
    duration: Option<f64>,
    derivatives: bool,
) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
    let o = live.open_loop_options(dt, duration)?;
    let tr = py
        .detach(|| frame.rollout(o.start.as_deref(), o.goal.as_deref(), &o))
        .map_err(crate::error::core_err)?;
    if !dmpkit_core::simd::all_finite(&tr.y) {
        return Err(PyValueError::new_err(
            "the rollout overflowed to a non-finite value",
        ));
    }
    crate::trajectory_tuple(py, tr, derivatives)
}

/// The model-file name of a kind (the pickled `kind` of a model not learned yet).
pub(crate) fn kind_key(k: Kind) -> &'static str {
    match k {
        Kind::Discrete => "discrete",
        Kind::Rhythmic => "rhythmic",
        Kind::DiscreteSecondOrder => "discrete_second_order",
        Kind::RhythmicHopf => "rhythmic_hopf",
        Kind::DiscreteLocalFrame => "discrete_local_frame",
        Kind::RhythmicFourier => "rhythmic_fourier",
        Kind::Cartesian => "cartesian",
        Kind::CartesianRhythmic => "cartesian_rhythmic",
    }
}

const KINDS: [Kind; 6] = [
    Kind::Discrete,
    Kind::DiscreteSecondOrder,
    Kind::DiscreteLocalFrame,
    Kind::Rhythmic,
    Kind::RhythmicHopf,
    Kind::RhythmicFourier,
];

/// A pickled state (`__reduce__`'s dict): its options, model (restored with its running
/// state) and kind, which must be a discrete one for `discrete`, else a rhythmic one.
pub(crate) fn unpickle_live(
    state: &Bound<'_, PyAny>,
    discrete: bool,
    class: &str,
) -> PyResult<(crate::Options, Option<AnyLive>, Kind)> {
    let (mut opts, scaling_given, model, run) = crate::unpickle(state)?;
    // pickles made before the kinds hold the default one
    let key = match state.get_item("kind") {
        Ok(v) if !v.is_none() => Some(v.extract::<String>()?),
        _ => None,
    };
    let mut kind = match key {
        None if discrete => Kind::Discrete,
        None => Kind::Rhythmic,
        Some(k) => *KINDS.iter().find(|c| kind_key(**c) == k).ok_or_else(|| {
            PyValueError::new_err(format!("pickled state names an unknown kind {k:?}"))
        })?,
    };
    let live = match model {
        None => None,
        Some(s) => {
            let mut live = crate::load_model(&s)?;
            kind = live.kind();
            let n_basis = live.n_basis();
            each!(&mut live, l => {
                crate::same_shape(&mut opts, scaling_given, &l.dmp, n_basis)?;
                if let Some(r) = &run {
                    l.restore(r)?;
                }
            });
            Some(live)
        }
    };
    if is_discrete(kind) != discrete {
        return Err(PyValueError::new_err(format!(
            "pickled {class} holds a {} model",
            kind_name(kind)
        )));
    }
    Ok((opts, live, kind))
}

/// start_yd of a local-frame model: the world velocity its replay starts with (the
/// configured one, or the learned local one rotated and scaled with the movement).
pub(crate) fn local_start_yd<'py>(
    py: Python<'py>,
    frame: &dmpkit_core::frame::LocalFrameDmp,
    live: &Live<ExponentialDecay, GaussianBasis>,
) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
    let dt = live.dmp.dt();
    let o = live.rollout_options(Some(dt), Some(dt));
    let tr = frame
        .rollout(o.start.as_deref(), o.goal.as_deref(), &o)
        .map_err(crate::error::core_err)?;
    let d = live.dims();
    let yd = tr.yd.as_deref().and_then(|v| v.get(..d)).unwrap_or(&[]);
    Ok(numpy::PyArray1::from_slice(py, yd))
}
