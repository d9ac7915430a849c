//! A DMP: one canonical system shared by D transformation systems, each with its own
//! forcing term (docs/MODEL.md §1, Figure 6). [`DiscreteDmp`] is eqs. 2.1–2.4, [`RhythmicDmp`]
//! eqs. 2.1, 2.5–2.7.
// No indexing that could panic on user data (unit tests may index); the hot loops that
// index say beside their `allow` why every index is in bounds.
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

use alloc::string::String;
use alloc::vec;
use alloc::vec::Vec;
use serde::{Deserialize, Serialize};

use crate::canonical::{
    CanonicalSystem, ExponentialDecay, HopfOscillator, PhaseOscillator, SecondOrderDecay,
};
use crate::error::{positive, Error, Result};
use crate::integrate::{rk4_increment, ExactStep, Integrator, RK4_STAGES};
use crate::kernels::{
    dot_window, row_lanes, Basis, FourierBasis, GaussianBasis, Scratch, VonMisesBasis,
};
use crate::lwr::FitStats;
use crate::trajectory::Trajectory;
use crate::transformation::Transformation;

/// What multiplies the normalized kernel sum in the forcing term.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ForcingScale {
    /// `(g − y0)` of eq. 2.3 (discrete): spatial invariance under a new goal.
    GoalOffset,
    /// `(g − y0) / (|g_fit − y0_fit| + ε)` of eq. 2.18, `ε = 10⁻⁴`: learns movements that
    /// end where they start, but a small new `g − y0` then magnifies them (the paper's
    /// warning).
    NormalizedGoalOffset,
    /// An amplitude per DOF independent of the goal: `r` of eq. 2.6 (rhythmic), or
    /// `A = max y − min y` of the demonstration in eq. 2.19 (discrete).
    Amplitude,
}

/// `ε` of eq. 2.18.
pub const OFFSET_EPSILON: f64 = 1e-4;

/// Discrete (point-attractor) DMP, eqs. 2.1–2.4.
pub type DiscreteDmp = Dmp<ExponentialDecay, GaussianBasis>;
/// Rhythmic (limit-cycle) DMP, eqs. 2.1, 2.5–2.7.
pub type RhythmicDmp = Dmp<PhaseOscillator, VonMisesBasis>;
/// Discrete DMP with the second-order canonical system, eqs. 2.16–2.17.
pub type SecondOrderDmp = Dmp<SecondOrderDecay, GaussianBasis>;
/// Rhythmic DMP driven by a Hopf oscillator (grows smoothly from rest).
pub type HopfDmp = Dmp<HopfOscillator, VonMisesBasis>;
/// Rhythmic DMP with the two-dimensional Fourier input of eqs. 2.21–2.22.
pub type FourierDmp = Dmp<PhaseOscillator, FourierBasis>;

/// A dynamical movement primitive with `D` degrees of freedom.
///
/// The model is immutable while it runs; everything that changes during a movement lives
/// in a [`State`] (so one model can drive many robots).
#[derive(Debug, Clone)]
pub struct Dmp<C, B> {
    pub(crate) canonical: C,
    pub(crate) basis: B,
    pub(crate) transformation: Transformation,
    pub(crate) scale: ForcingScale,
    pub(crate) integrator: Integrator,
    /// `D × N`, row-major by DOF.
    pub(crate) weights: Vec<f64>,
    /// The weights kernel-major for `step` (see [`crate::kernels::kernel_rows`]).
    pub(crate) wt: Vec<f64>,
    pub(crate) y0: Vec<f64>,
    pub(crate) goal: Vec<f64>,
    pub(crate) amplitude: Vec<f64>,
    /// `|g_fit − y0_fit| + ε` per DOF (eq. 2.18; ones otherwise).
    pub(crate) offset_norm: Vec<f64>,
    pub(crate) tau: f64,
    pub(crate) dt: f64,
    pub(crate) names: Vec<String>,
    pub(crate) stats: Option<FitStats>,
    /// Velocity `ẏ0` per DOF at the start of the learned movement (zeros: at rest).
    pub(crate) yd0: Vec<f64>,
    /// Identity of the weights for the forcing-term cache of [`State`] (new after every
    /// change of the weights; 0 = never cache). Not part of equality.
    pub(crate) id: u64,
    /// 1 when the basis's last kernel is the rest kernel (its weights stay 0), else 0.
    pub(crate) rest: usize,
    /// Under [`ForcingScale::GoalOffset`]: the DOFs scaled by their amplitude instead
    /// (eq. 2.19), because their demonstration ends where it starts (empty: none).
    pub(crate) amp_dofs: Vec<bool>,
}

impl<C: PartialEq, B: PartialEq> PartialEq for Dmp<C, B> {
    fn eq(&self, o: &Self) -> bool {
        // `wt` follows from the weights, `id` is an identity, not a value
        self.canonical == o.canonical
            && self.basis == o.basis
            && self.transformation == o.transformation
            && self.scale == o.scale
            && self.integrator == o.integrator
            && self.weights == o.weights
            && self.y0 == o.y0
            && self.goal == o.goal
            && self.amplitude == o.amplitude
            && self.offset_norm == o.offset_norm
            && self.amp_dofs == o.amp_dofs
            && self.tau == o.tau
            && self.dt == o.dt
            && self.names == o.names
            && self.stats == o.stats
            && self.yd0 == o.yd0
            && self.rest == o.rest
    }
}

/// A fresh identity for a model's weights ([`Dmp::id`]); 0 where the target has no 64-bit
/// atomics (the state then recomputes the forcing term at both ends of every step).
fn next_id() -> u64 {
    #[cfg(target_has_atomic = "64")]
    {
        use core::sync::atomic::{AtomicU64, Ordering};
        static NEXT: AtomicU64 = AtomicU64::new(1);
        NEXT.fetch_add(1, Ordering::Relaxed)
    }
    #[cfg(not(target_has_atomic = "64"))]
    {
        0
    }
}

/// Coupling inputs of one step: `C_t` per DOF (eq. 3.1; empty for none) and `C_c` (eq. 3.5/3.6).
#[derive(Debug, Clone, Copy, Default)]
pub struct Coupling<'a> {
    /// Spatial coupling `C_t`, one value per DOF, or empty.
    pub ct: &'a [f64],
    /// Temporal coupling `C_c` into the canonical system.
    pub cc: f64,
}

/// The running state of a DMP. Everything here may be changed between steps
/// (goal, start, amplitude, τ, position, …); sizes must stay as created. Equality
/// compares the public fields (not the buffers and caches).
///
/// The state is the caller's: on a robot, write the measured position and velocity into it
/// before each `step` ([`State::set_measured`], or `y` and `z = τ ẏ` directly) and the DMP
/// integrates from there — the closed loop of the paper's section 2.1.3, whose attractor
/// pulls a pushed or held robot back onto the movement.
#[derive(Debug, Clone)]
pub struct State {
    /// Time since the start, s.
    pub t: f64,
    /// Temporal scaling `τ` (discrete: the movement duration; rhythmic: period / 2π).
    pub tau: f64,
    /// Canonical-system state (`[x, 0]` or `[φ, 0]`).
    pub phase: [f64; 2],
    /// Position `y` per DOF.
    pub y: Vec<f64>,
    /// Scaled velocity `z = τ ẏ` per DOF (the integrated state of eq. 2.1).
    pub z: Vec<f64>,
    /// Velocity `ẏ = z / τ`, refreshed after each step.
    pub yd: Vec<f64>,
    /// Acceleration `ÿ` at `t` (after a step: at the new time, with the coupling inputs of
    /// that step).
    pub ydd: Vec<f64>,
    /// Goal `g` (discrete) or anchor (rhythmic) per DOF.
    pub goal: Vec<f64>,
    /// Start `y0` per DOF (discrete forcing-term scaling `g − y0`).
    pub start: Vec<f64>,
    /// Amplitude `r` per DOF (rhythmic forcing-term scaling).
    pub amplitude: Vec<f64>,
    /// Goal the filter of eq. 2.15 moves `goal` towards (`g0` in the paper); used only when
    /// `alpha_g` is set.
    pub goal_target: Vec<f64>,
    /// Goal filter `τ ġ = α_g (g0 − g)` (eq. 2.15): `None` = off (a goal change is a jump);
    /// the paper uses `α_g = α_z / 2`.
    pub alpha_g: Option<f64>,
    /// Amplitude the filter of eq. 2.20 moves `amplitude` towards (`r0`); used only when
    /// `alpha_r` is set.
    pub amplitude_target: Vec<f64>,
    /// Amplitude filter `τ ṙ = α_r (r0 − r)` (eq. 2.20): `None` = off.
    pub alpha_r: Option<f64>,
    psi: Vec<f64>,
    scratch: Vec<f64>,
    ct_buf: Vec<f64>,
    /// `Σ ψ_i w_i / Σ ψ_i` times the gate per DOF at `fk_phase` (the forcing term before its
    /// scale factor), computed by model `fk_id`: each step evaluates the kernels once, at
    /// its end, and the next step starts from these.
    fk: Vec<f64>,
    fk_phase: [f64; 2],
    fk_id: u64,
    /// The exact step of the transformation system and the canonical flow's constants
    /// for the last `dt/τ`, computed by model `exact_id`.
    exact: ExactStep,
    flow: [f64; 2],
    exact_id: u64,
}

impl PartialEq for State {
    fn eq(&self, o: &Self) -> bool {
        self.t == o.t
            && self.tau == o.tau
            && self.phase == o.phase
            && self.y == o.y
            && self.z == o.z
            && self.yd == o.yd
            && self.ydd == o.ydd
            && self.goal == o.goal
            && self.start == o.start
            && self.amplitude == o.amplitude
            && self.goal_target == o.goal_target
            && self.alpha_g == o.alpha_g
            && self.amplitude_target == o.amplitude_target
            && self.alpha_r == o.alpha_r
    }
}

impl State {
    /// Number of DOFs.
    pub fn dims(&self) -> usize {
        self.y.len()
    }

    /// Puts the measured position `y` and velocity `yd` (one value per DOF each) into the
    /// state: `y`, `ẏ` and `z = τ ẏ`; the phase, time and goal stay. The next `step`
    /// integrates from them (and refreshes `ÿ`). Allocation-free; on an error (wrong
    /// length, a value that is not finite) the state is unchanged.
    pub fn set_measured(&mut self, y: &[f64], yd: &[f64]) -> Result<()> {
        let d = self.dims();
        for (what, v) in [("measured y", y), ("measured yd", yd)] {
            if v.len() != d {
                return Err(Error::dim(what, d, v.len()));
            }
            crate::error::finite_all(what, v)?;
        }
        self.y.copy_from_slice(y);
        self.yd.copy_from_slice(yd);
        let tau = self.tau;
        for (z, &v) in self.z.iter_mut().zip(yd) {
            *z = tau * v;
        }
        Ok(())
    }
}

/// Options of [`Dmp::rollout`]; `None` means the model's value.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RolloutOptions {
    /// Step, s (default: the model's learning step).
    pub dt: Option<f64>,
    /// Duration, s (default: τ for discrete, two periods for rhythmic).
    pub duration: Option<f64>,
    /// Start position (default `y0`).
    pub start: Option<Vec<f64>>,
    /// Goal or anchor (default: the learned one).
    pub goal: Option<Vec<f64>>,
    /// Temporal scaling τ, s.
    pub tau: Option<f64>,
    /// Rhythmic amplitude `r` per DOF (default 1).
    pub amplitude: Option<Vec<f64>>,
    /// Integrator (default: the model's).
    pub integrator: Option<Integrator>,
    /// Start velocity `ẏ(0)` per DOF (default: the learned start velocity, scaled like the
    /// movement: by the forcing term's scale factor over the learned one, so that the
    /// invariance laws hold; zeros for a movement learned from rest).
    pub start_velocity: Option<Vec<f64>>,
}

/// Largest number of samples × DOFs a rollout may produce ([`crate::trajectory::MAX_VALUES`]).
pub const MAX_ROLLOUT_VALUES: usize = crate::trajectory::MAX_VALUES;

/// `Σ_k ψ_k · rows[k·L + c0 + j]` for lanes `j < 8` (DOFs `c0 … c0 + 7`) over a window's
/// kernel rows ([`crate::kernels::kernel_rows`], `L` lanes each): the weighted sums of
/// eq. 2.2 for eight DOFs at once, one multiply-add per kernel and lane, compiled for the
/// vector unit.
struct WindowLanes<'a> {
    psi: &'a [f64],
    rows: &'a [f64],
    l: usize,
    c0: usize,
}

impl crate::simd::VectorLoop for WindowLanes<'_> {
    type Output = [f64; 8];
    #[inline(always)]
    fn run<const FMA: bool>(self) -> [f64; 8] {
        use crate::simd::madd;
        let WindowLanes { psi, rows, l, c0 } = self;
        let mut acc = [0.0; 8];
        if l == 8 {
            // (4 ≤ D ≤ 7: rows of exactly eight lanes, the common case; even and odd
            // kernels in two sums, halving the chain of dependent additions)
            let mut odd = [0.0; 8];
            let (pairs, last) = psi.as_chunks::<2>();
            let (rows2, row1) = rows.as_chunks::<16>();
            for (p, r) in pairs.iter().zip(rows2) {
                let (r0, r1) = r.split_at(8);
                acc.iter_mut()
                    .zip(r0)
                    .for_each(|(a, &w)| *a = madd::<FMA>(p[0], w, *a));
                odd.iter_mut()
                    .zip(r1)
                    .for_each(|(a, &w)| *a = madd::<FMA>(p[1], w, *a));
            }
            if let (Some(&p), Some(r)) = (last.first(), row1.first_chunk::<8>()) {
                acc.iter_mut()
                    .zip(r)
                    .for_each(|(a, &w)| *a = madd::<FMA>(p, w, *a));
            }
            for (a, o) in acc.iter_mut().zip(odd) {
                *a += o;
            }
            return acc;
        }
        let rows = rows.chunks_exact(l.max(1));
        if l.is_multiple_of(8) {
            // groups of eight lanes (L = 16, 24, …)
            for (&p, row) in psi.iter().zip(rows) {
                if let Some(r) = row.get(c0..).and_then(|r| r.first_chunk::<8>()) {
                    acc.iter_mut()
                        .zip(r)
                        .for_each(|(a, &w)| *a = madd::<FMA>(p, w, *a));
                }
            }
        } else {
            // the 2 or 4 lanes of D ≤ 3
            for (&p, row) in psi.iter().zip(rows) {
                acc.iter_mut()
                    .zip(row)
                    .for_each(|(a, &w)| *a = madd::<FMA>(p, w, *a));
            }
        }
        acc
    }
}

/// Every part of a DMP, the input of the one checked constructor [`Dmp::from_dmp_parts`]:
/// what a model file holds (docs/MODEL.md §9).
#[derive(Debug, Clone)]
pub struct DmpParts<C, B> {
    /// Canonical system (eqs. 2.2, 2.5, 2.16–2.17, Hopf).
    pub canonical: C,
    /// Kernels (eqs. 2.3, 2.4, 2.6, 2.7).
    pub basis: B,
    /// `α_z`, `β_z` of eq. 2.1.
    pub transformation: Transformation,
    /// How the forcing term is scaled (eqs. 2.3, 2.18, 2.19).
    pub scale: ForcingScale,
    /// Weights, `D × N` row-major by DOF.
    pub weights: Vec<f64>,
    /// Start per DOF.
    pub y0: Vec<f64>,
    /// Goal (discrete) or anchor (rhythmic) per DOF.
    pub goal: Vec<f64>,
    /// Temporal scaling τ, s.
    pub tau: f64,
    /// DOF names (CSV columns; default `y1, y2, …`).
    pub names: Vec<String>,
    /// Default integrator.
    pub integrator: Integrator,
    /// Learning (default rollout) step, s.
    pub dt: f64,
    /// Amplitude per DOF (eqs. 2.6, 2.19; empty: 1).
    pub amplitude: Vec<f64>,
    /// `|g − y0| + ε` per DOF of eq. 2.18 (empty: 1).
    pub offset_norm: Vec<f64>,
    /// Start velocity per DOF (empty: at rest).
    pub start_velocity: Vec<f64>,
    /// Under goal-offset scaling, the DOFs scaled by their amplitude (eq. 2.19; empty: none).
    pub amplitude_dofs: Vec<bool>,
    /// 1 when the basis's last kernel is the rest kernel (weights 0), else 0.
    pub rest: usize,
    /// Per-kernel regression statistics of the fit.
    pub stats: Option<FitStats>,
}

/// The parts of a DMP that [`Dmp::from_dmp_parts`] checks, borrowed (the fields of
/// [`DmpParts`] but the canonical system and the statistics).
pub(crate) struct PartsRef<'a, B> {
    pub basis: &'a B,
    pub transformation: &'a Transformation,
    pub scale: ForcingScale,
    pub weights: &'a [f64],
    pub y0: &'a [f64],
    pub goal: &'a [f64],
    pub tau: f64,
    pub names: &'a [String],
    pub integrator: Integrator,
    pub dt: f64,
    pub amplitude: &'a [f64],
    pub offset_norm: &'a [f64],
    pub start_velocity: &'a [f64],
    pub amplitude_dofs: &'a [bool],
    pub rest: usize,
}

impl<C, B> DmpParts<C, B> {
    /// The parts that [`Dmp::from_dmp_parts`] checks, borrowed.
    pub(crate) fn borrowed(&self) -> PartsRef<'_, B> {
        PartsRef {
            basis: &self.basis,
            transformation: &self.transformation,
            scale: self.scale,
            weights: &self.weights,
            y0: &self.y0,
            goal: &self.goal,
            tau: self.tau,
            names: &self.names,
            integrator: self.integrator,
            dt: self.dt,
            amplitude: &self.amplitude,
            offset_norm: &self.offset_norm,
            start_velocity: &self.start_velocity,
            amplitude_dofs: &self.amplitude_dofs,
            rest: self.rest,
        }
    }

    /// The parts every model needs; the others at their defaults (names `y1, y2, …`, the
    /// exponential integrator, `dt = 0.001`, unit amplitudes, at rest, no rest kernel).
    pub fn new(
        canonical: C,
        basis: B,
        transformation: Transformation,
        scale: ForcingScale,
        weights: Vec<f64>,
        (y0, goal, tau): (Vec<f64>, Vec<f64>, f64),
    ) -> Self {
        let names = (0..goal.len())
            .map(|i| alloc::format!("y{}", i + 1))
            .collect();
        DmpParts {
            canonical,
            basis,
            transformation,
            scale,
            weights,
            y0,
            goal,
            tau,
            names,
            integrator: Integrator::Exponential,
            dt: 0.001,
            amplitude: Vec::new(),
            offset_norm: Vec::new(),
            start_velocity: Vec::new(),
            amplitude_dofs: Vec::new(),
            rest: 0,
            stats: None,
        }
    }
}

impl<C: CanonicalSystem, B: Basis> Dmp<C, B> {
    /// Assembles a model from its parts; validates sizes and values.
    #[allow(clippy::too_many_arguments)]
    pub fn from_parts(
        canonical: C,
        basis: B,
        transformation: Transformation,
        scale: ForcingScale,
        weights: Vec<Vec<f64>>,
        y0: Vec<f64>,
        goal: Vec<f64>,
        tau: f64,
    ) -> Result<Self> {
        let flat = flat_weights(&weights, &y0, &goal, basis.len())?;
        let d = goal.len();
        let names = (0..d).map(|i| alloc::format!("y{}", i + 1)).collect();
        Self::from_flat(
            canonical,
            basis,
            transformation,
            scale,
            flat,
            (y0, goal, tau),
            names,
        )
    }

    /// The checks of [`Dmp::from_flat`] on its parts.
    pub(crate) fn check_parts(
        basis: &B,
        transformation: &Transformation,
        flat: &[f64],
        (y0, goal, tau): (&[f64], &[f64], f64),
        names: &[String],
    ) -> Result<()> {
        let d = goal.len();
        if d == 0 {
            return Err(Error::Model("a DMP needs at least one DOF".into()));
        }
        if y0.len() != d {
            return Err(Error::dim("start y0 (one per DOF)", d, y0.len()));
        }
        if flat.len() != d * basis.len() || names.len() != d {
            return Err(Error::dim(
                "weights (DOFs × kernels)",
                d * basis.len(),
                flat.len(),
            ));
        }
        crate::error::finite_all("weight", flat)?;
        crate::error::finite_all("y0", y0)?;
        crate::error::finite_all("goal", goal)?;
        positive("alpha_z", transformation.alpha_z)?;
        positive("beta_z", transformation.beta_z)?;
        positive("tau", tau)?;
        Ok(())
    }

    /// [`Dmp::from_parts`] with the weights `D × N` row-major and the DOF names given.
    pub(crate) fn from_flat(
        canonical: C,
        basis: B,
        transformation: Transformation,
        scale: ForcingScale,
        flat: Vec<f64>,
        (y0, goal, tau): (Vec<f64>, Vec<f64>, f64),
        names: Vec<String>,
    ) -> Result<Self> {
        Self::from_dmp_parts(DmpParts {
            names,
            integrator: Integrator::Euler,
            dt: 0.001,
            ..DmpParts::new(
                canonical,
                basis,
                transformation,
                scale,
                flat,
                (y0, goal, tau),
            )
        })
    }

    /// The checks of [`Dmp::from_dmp_parts`], the one place they live (the in-place
    /// refit of learning, [`Dmp::assign_parts`], runs them too); the names are checked
    /// unless `names_checked` (they are a model's, which passed these checks).
    pub(crate) fn check_dmp_parts(p: &PartsRef<'_, B>, names_checked: bool) -> Result<()> {
        Self::check_parts(
            p.basis,
            p.transformation,
            p.weights,
            (p.y0, p.goal, p.tau),
            p.names,
        )?;
        if !names_checked {
            check_names(p.names)?;
        }
        let d = p.goal.len();
        positive("dt", p.dt)?;
        let per_dof = |what: &'static str, v: &[f64]| -> Result<()> {
            match v.len() {
                0 => Ok(()),
                n if n == d => crate::error::finite_all(what, v),
                n => Err(Error::dim(what, d, n)),
            }
        };
        per_dof("amplitude (one per DOF)", p.amplitude)?;
        per_dof("offset_norm (one per DOF)", p.offset_norm)?;
        for &v in p.offset_norm {
            positive("offset_norm", v)?;
        }
        per_dof("start velocity (one per DOF)", p.start_velocity)?;
        if !p.amplitude_dofs.is_empty() && p.amplitude_dofs.len() != d {
            return Err(Error::dim(
                "amplitude-scaled DOFs (one flag per DOF)",
                d,
                p.amplitude_dofs.len(),
            ));
        }
        if p.rest > 1 || p.rest >= p.basis.len().max(1) {
            return Err(Error::Model(
                "a model has at most one rest kernel, besides at least one other".into(),
            ));
        }
        Ok(())
    }

    /// The one checked constructor: builds a model from every part ([`DmpParts`]) and
    /// validates them together. Learning and model files go through it.
    pub fn from_dmp_parts(p: DmpParts<C, B>) -> Result<Self> {
        Self::check_dmp_parts(&p.borrowed(), false)?;
        let d = p.goal.len();
        let per_dof = |v: Vec<f64>, fill: f64| if v.is_empty() { vec![fill; d] } else { v };
        let amplitude = per_dof(p.amplitude, 1.0);
        let offset_norm = per_dof(p.offset_norm, 1.0);
        let yd0 = per_dof(p.start_velocity, 0.0);
        let mut dmp = Dmp {
            canonical: p.canonical,
            basis: p.basis,
            transformation: p.transformation,
            scale: p.scale,
            integrator: p.integrator,
            weights: p.weights,
            wt: Vec::new(),
            y0: p.y0,
            goal: p.goal,
            amplitude,
            offset_norm,
            tau: p.tau,
            dt: p.dt,
            names: p.names,
            stats: p.stats,
            yd0,
            amp_dofs: p.amplitude_dofs,
            id: 0,
            rest: p.rest,
        };
        dmp.refresh_rows();
        Ok(dmp)
    }

    /// Makes this model the one [`Dmp::from_dmp_parts`] builds from `canonical`, `p` and
    /// `stats`, checked the same way, in this model's memory: the vectors are overwritten
    /// (no allocation when their sizes hold), the basis and the names copied only when they
    /// differ. Unchanged on error.
    pub(crate) fn assign_parts(
        &mut self,
        canonical: C,
        p: PartsRef<'_, B>,
        stats: Option<FitStats>,
    ) -> Result<()>
    where
        B: Clone + PartialEq,
    {
        // (names equal to this model's passed the checks when it was built or renamed)
        Self::check_dmp_parts(&p, self.names.as_slice() == p.names)?;
        let d = p.goal.len();
        let copy = |v: &mut Vec<f64>, src: &[f64]| {
            v.clear();
            v.extend_from_slice(src);
        };
        let per_dof = |v: &mut Vec<f64>, src: &[f64], fill: f64| {
            v.clear();
            match src.is_empty() {
                true => v.resize(d, fill),
                false => v.extend_from_slice(src),
            }
        };
        copy(&mut self.weights, p.weights);
        copy(&mut self.y0, p.y0);
        copy(&mut self.goal, p.goal);
        per_dof(&mut self.amplitude, p.amplitude, 1.0);
        per_dof(&mut self.offset_norm, p.offset_norm, 1.0);
        per_dof(&mut self.yd0, p.start_velocity, 0.0);
        self.amp_dofs.clear();
        self.amp_dofs.extend_from_slice(p.amplitude_dofs);
        if self.basis != *p.basis {
            self.basis = p.basis.clone();
        }
        if self.names.as_slice() != p.names {
            self.names = p.names.to_vec();
        }
        self.canonical = canonical;
        self.transformation = *p.transformation;
        self.scale = p.scale;
        self.integrator = p.integrator;
        self.tau = p.tau;
        self.dt = p.dt;
        self.stats = stats;
        self.rest = p.rest;
        self.refresh_rows();
        Ok(())
    }

    /// The parts of this model, the inverse of [`Dmp::from_dmp_parts`].
    pub(crate) fn into_dmp_parts(self) -> DmpParts<C, B> {
        DmpParts {
            canonical: self.canonical,
            basis: self.basis,
            transformation: self.transformation,
            scale: self.scale,
            weights: self.weights,
            y0: self.y0,
            goal: self.goal,
            tau: self.tau,
            names: self.names,
            integrator: self.integrator,
            dt: self.dt,
            amplitude: self.amplitude,
            offset_norm: self.offset_norm,
            start_velocity: self.yd0,
            amplitude_dofs: self.amp_dofs,
            rest: self.rest,
            stats: self.stats,
        }
    }

    /// Rebuilds the kernel-major copy of the weights that `step` reads, and gives the
    /// weights a new identity; after every change of the weights or the kernels.
    pub(crate) fn refresh_rows(&mut self) {
        let l = crate::kernels::row_lanes(self.dims());
        crate::kernels::kernel_rows(&self.weights, self.basis.len(), l, &mut self.wt);
        self.id = next_id();
    }

    /// Number of DOFs `D`.
    pub fn dims(&self) -> usize {
        self.goal.len()
    }
    /// Number of kernels `N` per DOF whose weights are learned (the basis holds one more
    /// when it ends with a rest kernel, see [`Dmp::rest_kernel`]).
    pub fn n_basis(&self) -> usize {
        self.basis.len() - self.rest
    }
    /// Whether the basis's last kernel is a rest kernel: centred one kernel spacing after
    /// the end of the movement with weight 0, so that the forcing term's kernel mean goes
    /// to 0 after `τ` and the DMP settles at its goal instead of following the last
    /// kernels' extrapolation ([`crate::LearnOptions::rest_kernel`]).
    pub fn rest_kernel(&self) -> bool {
        self.rest > 0
    }
    /// Weights of DOF `dof` (one per learned kernel), or `None` if `dof ≥ D`.
    pub fn weights(&self, dof: usize) -> Option<&[f64]> {
        let n = self.basis.len();
        self.weights.get(dof * n..dof * n + self.n_basis())
    }
    /// DOF `dof`'s weights over every kernel of the basis, the rest kernel's (0) included:
    /// what the forcing term sums.
    pub fn weights_all(&self, dof: usize) -> Option<&[f64]> {
        let n = self.basis.len();
        self.weights.get(dof * n..(dof + 1) * n)
    }
    /// The learned weights, row-major `D × N` (`N` = [`Dmp::n_basis`]).
    pub fn weights_flat(&self) -> Vec<f64> {
        let n = self.basis.len().max(1);
        let m = self.n_basis();
        self.weights
            .chunks_exact(n)
            .flat_map(|row| row.iter().take(m).copied())
            .collect()
    }
    /// Replaces the learned weights (row-major `D × N`, `N` = [`Dmp::n_basis`]).
    pub fn set_weights(&mut self, w: &[f64]) -> Result<()> {
        let m = self.n_basis();
        let want = self.dims() * m;
        if w.len() != want {
            return Err(Error::dim("weights (D × N)", want, w.len()));
        }
        crate::error::finite_all("weight", w)?;
        let n = self.basis.len().max(1);
        for (row, src) in self
            .weights
            .chunks_exact_mut(n)
            .zip(w.chunks_exact(m.max(1)))
        {
            for (o, &v) in row.iter_mut().zip(src) {
                *o = v;
            }
        }
        self.refresh_rows();
        Ok(())
    }
    /// The kernels.
    pub fn basis(&self) -> &B {
        &self.basis
    }
    /// The canonical system.
    pub fn canonical(&self) -> &C {
        &self.canonical
    }
    /// Gains of the transformation system.
    pub fn transformation(&self) -> Transformation {
        self.transformation
    }
    /// Forcing-term scaling.
    pub fn scale(&self) -> ForcingScale {
        self.scale
    }
    /// Per DOF, whether it is scaled by its amplitude (eq. 2.19) rather than by the
    /// model's [`Dmp::scale`]: under the goal-offset scaling, the DOFs whose demonstration
    /// ends where it starts (learned with the default, automatic scaling).
    pub fn amplitude_scaled(&self, dof: usize) -> bool {
        self.scale == ForcingScale::Amplitude || self.amp_dofs.get(dof) == Some(&true)
    }
    /// Learned start `y0`.
    pub fn y0(&self) -> &[f64] {
        &self.y0
    }
    /// Learned goal (discrete) or anchor (rhythmic).
    pub fn goal(&self) -> &[f64] {
        &self.goal
    }
    /// Default amplitude per DOF (`r = 1` rhythmic; the demo's range for eq. 2.19).
    pub fn amplitude(&self) -> &[f64] {
        &self.amplitude
    }
    /// Learned τ, s.
    pub fn tau(&self) -> f64 {
        self.tau
    }
    /// Integration step the model was learned with, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// Integrator used by default.
    pub fn integrator(&self) -> Integrator {
        self.integrator
    }
    /// Sets the default integrator.
    pub fn set_integrator(&mut self, i: Integrator) {
        self.integrator = i;
    }
    /// DOF names (CSV column names).
    pub fn names(&self) -> &[String] {
        &self.names
    }
    /// Renames the DOFs.
    pub fn set_names(&mut self, names: Vec<String>) -> Result<()> {
        if names.len() != self.dims() {
            return Err(Error::dim("DOF names", self.dims(), names.len()));
        }
        check_names(&names)?;
        self.names = names;
        Ok(())
    }
    /// Per-kernel regression statistics of the last batch fit (confidence intervals).
    pub fn fit_stats(&self) -> Option<&FitStats> {
        self.stats.as_ref()
    }
    /// Velocity `ẏ0` per DOF at the start of the learned movement (zeros: learned from
    /// rest); [`Dmp::start`] starts with it.
    pub fn start_velocity(&self) -> &[f64] {
        &self.yd0
    }
    /// Sets the temporal scaling `τ` (finite, > 0): the duration of the movement that
    /// [`Dmp::rollout`] and [`Dmp::start`] run when no other `τ` is given (a
    /// [`crate::Sequence`] segment's duration).
    pub fn set_tau(&mut self, tau: f64) -> Result<()> {
        self.tau = positive("tau", tau)?;
        Ok(())
    }
    /// Sets the learned start velocity (one finite value per DOF).
    pub fn set_start_velocity(&mut self, v: &[f64]) -> Result<()> {
        if v.len() != self.dims() {
            return Err(Error::dim(
                "start velocity (one per DOF)",
                self.dims(),
                v.len(),
            ));
        }
        crate::error::finite_all("start velocity", v)?;
        self.yd0.copy_from_slice(v);
        Ok(())
    }

    /// The state at the start of the learned movement: at `y0` with the learned start
    /// velocity, goal, τ and amplitude, its acceleration evaluated. This is the only
    /// allocation of a run; [`Dmp::step`] allocates nothing.
    pub fn start(&self) -> State {
        let d = self.dims();
        let mut st = State {
            t: 0.0,
            tau: self.tau,
            phase: self.canonical.initial_state(),
            y: self.y0.clone(),
            z: self.yd0.iter().map(|v| v * self.tau).collect(),
            yd: self.yd0.clone(),
            ydd: vec![0.0; d],
            goal: self.goal.clone(),
            start: self.y0.clone(),
            amplitude: self.amplitude.clone(),
            goal_target: self.goal.clone(),
            alpha_g: None,
            amplitude_target: self.amplitude.clone(),
            alpha_r: None,
            psi: vec![0.0; self.basis.len()],
            scratch: vec![0.0; 10 * d],
            ct_buf: vec![0.0; d],
            fk: vec![0.0; d],
            fk_phase: [f64::NAN; 2],
            fk_id: 0,
            exact: ExactStep::default(),
            flow: [0.0; 2],
            exact_id: 0,
        };
        self.refresh_state(&mut st, &Coupling::default());
        st
    }

    /// Puts `st` back to [`Dmp::start`] (filters off) in its own memory when it has this
    /// model's sizes (`D` DOFs, `N` kernels); otherwise replaces it.
    pub fn restart(&self, st: &mut State) {
        let (d, n) = (self.dims(), self.basis.len());
        let fits = [
            &st.y,
            &st.z,
            &st.yd,
            &st.ydd,
            &st.goal,
            &st.start,
            &st.amplitude,
        ]
        .iter()
        .chain([&st.goal_target, &st.amplitude_target, &st.ct_buf, &st.fk].iter())
        .all(|v| v.len() == d)
            && st.psi.len() == n
            && st.scratch.len() == 10 * d;
        if !fits {
            *st = self.start();
            return;
        }
        (st.t, st.tau, st.phase) = (0.0, self.tau, self.canonical.initial_state());
        for (v, from) in [
            (&mut st.y, &self.y0),
            (&mut st.start, &self.y0),
            (&mut st.goal, &self.goal),
            (&mut st.goal_target, &self.goal),
            (&mut st.amplitude, &self.amplitude),
            (&mut st.amplitude_target, &self.amplitude),
        ] {
            v.copy_from_slice(from);
        }
        for v in [&mut st.ydd, &mut st.psi, &mut st.scratch, &mut st.ct_buf] {
            v.fill(0.0);
        }
        st.yd.copy_from_slice(&self.yd0);
        for (z, v) in st.z.iter_mut().zip(&self.yd0) {
            *z = v * self.tau;
        }
        (st.alpha_g, st.alpha_r) = (None, None);
        st.fk_phase = [f64::NAN; 2];
        self.refresh_state(st, &Coupling::default());
    }

    /// `Σ ψ_i w_ij / Σ ψ_i` times the gate for every DOF `j` at canonical state `s` (eq. 2.3
    /// or 2.6 without the scale factor) into `out` (D values), through the window's
    /// kernel-major weight rows.
    // in bounds: `psi[lo..hi]` only when `hi ≤ N = psi.len()` (`lo ≤ hi`: a `normalized`
    // window lies in `0..N`), `wt[lo·L..hi·L]` only then and when `wt.len() == N·L`, and
    // `weights[d·N..]` for `d < D` (D·N weights, `from_flat`)
    #[allow(clippy::indexing_slicing)]
    #[inline(always)]
    fn kernel_sums(&self, s: [f64; 2], psi: &mut [f64], out: &mut [f64]) {
        let n = self.basis.len();
        let (win, sum) = self.basis.normalized(self.canonical.phase(s), psi);
        let gate = if sum > 0.0 {
            self.canonical.gate(s) / sum
        } else {
            0.0
        };
        let dims = out.len().min(self.dims());
        let (lo, hi) = (win.start, win.start + win.len);
        let l = crate::kernels::row_lanes(self.dims());
        let rows = (hi <= n && psi.len() == n && self.wt.len() == n * l)
            .then(|| (&psi[lo..hi], &self.wt[lo * l..hi * l]));
        let mut sums = [0.0; 8];
        for d in 0..dims {
            let acc = match rows {
                Some((p, r)) => {
                    if d % 8 == 0 {
                        sums = crate::simd::with_avx2(WindowLanes {
                            psi: p,
                            rows: r,
                            l,
                            c0: d,
                        });
                    }
                    sums[d % 8]
                }
                None if psi.len() == n => dot_window(psi, &self.weights[d * n..(d + 1) * n], win),
                None => 0.0,
            };
            out[d] = acc * gate;
        }
    }

    /// Brings `st`'s kernel-sum cache to its phase (when it is not already there) and
    /// refreshes `yd = z/τ` and `ydd` from the state with the coupling `c`. Sizes must have
    /// been checked.
    // in bounds: the caller checked that every state vector has D entries
    #[allow(clippy::indexing_slicing)]
    fn refresh_state(&self, st: &mut State, c: &Coupling<'_>) {
        if !self.cache_valid(st) {
            self.kernel_sums(st.phase, &mut st.psi, &mut st.fk);
            st.fk_phase = st.phase;
            st.fk_id = self.id;
        }
        let d = self.dims();
        if st.y.len() != d || st.z.len() != d || st.fk.len() != d {
            return;
        }
        let inv_tau = 1.0 / st.tau;
        let tr = self.transformation;
        for j in 0..d {
            let ct = if c.ct.len() == d { c.ct[j] } else { 0.0 };
            let f = st.fk[j] * self.scale_at(&st.goal, &st.start, &st.amplitude, j);
            st.yd[j] = st.z[j] * inv_tau;
            st.ydd[j] = tr.rate(st.y[j], st.z[j], st.goal[j], f, ct) * inv_tau * inv_tau;
        }
    }

    /// Whether `st.fk` holds this model's kernel sums at `st.phase`.
    #[inline(always)]
    fn cache_valid(&self, st: &State) -> bool {
        self.id != 0
            && st.fk_id == self.id
            && st.fk_phase[0].to_bits() == st.phase[0].to_bits()
            && st.fk_phase[1].to_bits() == st.phase[1].to_bits()
    }

    /// [`Dmp::scale_at`] of every DOF into `out` (one loop per scaling).
    #[inline(always)]
    fn scales(&self, goal: &[f64], start: &[f64], amplitude: &[f64], out: &mut [f64]) {
        match self.scale {
            ForcingScale::GoalOffset if !self.amp_dofs.is_empty() => {
                let parts = goal.iter().zip(start).zip(amplitude).zip(&self.amp_dofs);
                for (o, (((&g, &y0), &a), &by_amp)) in out.iter_mut().zip(parts) {
                    *o = if by_amp { a } else { g - y0 };
                }
            }
            ForcingScale::GoalOffset => {
                for (o, (&g, &y0)) in out.iter_mut().zip(goal.iter().zip(start)) {
                    *o = g - y0;
                }
            }
            ForcingScale::NormalizedGoalOffset => {
                let parts = goal.iter().zip(start).zip(&self.offset_norm);
                for (o, ((&g, &y0), &m)) in out.iter_mut().zip(parts) {
                    *o = (g - y0) / m.max(OFFSET_EPSILON);
                }
            }
            ForcingScale::Amplitude => {
                for (o, &a) in out.iter_mut().zip(amplitude) {
                    *o = a;
                }
            }
        }
    }

    /// The forcing term's scale factor of DOF `d` (eqs. 2.3, 2.18, 2.19, 2.6): `g − y0`,
    /// `(g − y0)/(|g_fit − y0_fit| + ε)` or the amplitude; 0 outside the vectors.
    #[inline(always)]
    fn scale_at(&self, goal: &[f64], start: &[f64], amplitude: &[f64], d: usize) -> f64 {
        let get = |v: &[f64]| v.get(d).copied().unwrap_or(0.0);
        match self.scale {
            ForcingScale::GoalOffset if self.amp_dofs.get(d) == Some(&true) => get(amplitude),
            ForcingScale::GoalOffset => get(goal) - get(start),
            ForcingScale::NormalizedGoalOffset => {
                (get(goal) - get(start)) / get(&self.offset_norm).max(OFFSET_EPSILON)
            }
            ForcingScale::Amplitude => get(amplitude),
        }
    }

    /// The forcing term `f` of every DOF at canonical state `s` (eq. 2.3 / 2.6), written
    /// into `out`, with the scale factor of `st`; `psi` is a kernel buffer of length
    /// `basis().len()` (another length allocates one). Entries of `out` beyond `D` are 0.
    pub fn forcing(&self, s: [f64; 2], st: &State, psi: &mut [f64], out: &mut [f64]) {
        out.iter_mut().for_each(|v| *v = 0.0);
        if psi.len() == self.basis.len() {
            self.kernel_sums(s, psi, out);
        } else {
            self.kernel_sums(s, &mut vec![0.0; self.basis.len()], out);
        }
        for (d, o) in out.iter_mut().enumerate() {
            *o *= self.scale_at(&st.goal, &st.start, &st.amplitude, d);
        }
    }

    /// Rates of the whole system at `(s, y, z)`: writes `ẏ` into `dy`, `ż` into `dz`,
    /// returns `ṡ` (the RK4 stages after the first).
    // in bounds: `check()` verified that the state vectors have D entries (and the scratch
    // 10·D, split into the D-long `y`, `z`, `dy`, `dz`, `fk` of RK4); `c.ct[d]` only when
    // `c.ct.len() == dims`
    #[allow(clippy::too_many_arguments, clippy::indexing_slicing)]
    #[inline(always)]
    fn rates(
        &self,
        s: [f64; 2],
        (y, z): (&[f64], &[f64]),
        st: &StateView<'_>,
        c: &Coupling<'_>,
        psi: &mut [f64],
        fk: &mut [f64],
        (dy, dz): (&mut [f64], &mut [f64]),
    ) -> [f64; 2] {
        self.kernel_sums(s, psi, fk);
        self.rates_with(s, (y, z), st, c, fk, (dy, dz))
    }

    /// [`Dmp::rates`] with the kernel sums `fk` at `s` given.
    // in bounds: as `rates`
    #[allow(clippy::indexing_slicing)]
    #[inline(always)]
    fn rates_with(
        &self,
        s: [f64; 2],
        (y, z): (&[f64], &[f64]),
        st: &StateView<'_>,
        c: &Coupling<'_>,
        fk: &[f64],
        (dy, dz): (&mut [f64], &mut [f64]),
    ) -> [f64; 2] {
        let inv_tau = 1.0 / st.tau;
        let tr = self.transformation;
        let dims = y.len();
        for d in 0..dims {
            let f = fk[d] * self.scale_at(st.goal, st.start, st.amplitude, d);
            let ct = if c.ct.len() == dims { c.ct[d] } else { 0.0 };
            dy[d] = z[d] * inv_tau;
            dz[d] = tr.rate(y[d], z[d], st.goal[d], f, ct) * inv_tau;
        }
        let r = self.canonical.rate(s, c.cc);
        [r[0] * inv_tau, r[1] * inv_tau]
    }

    fn check(&self, st: &State, dt: f64, c: &Coupling<'_>) -> Result<()> {
        let d = self.dims();
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::param("dt", dt, "must be finite and > 0"));
        }
        if !(st.tau.is_finite() && st.tau > 0.0) {
            return Err(Error::param("tau", st.tau, "must be finite and > 0"));
        }
        if dt * self.transformation.alpha_z > 2.0 * st.tau {
            return Err(Error::param(
                "dt",
                dt,
                "too large for stable integration (need dt ≤ 2τ/α_z)",
            ));
        }
        if dt * self.transformation.beta_z > st.tau {
            return Err(Error::param(
                "dt",
                dt,
                "too large for stable integration (need dt ≤ τ/β_z)",
            ));
        }
        if dt * self.canonical.max_rate() > 2.0 * st.tau {
            return Err(Error::param(
                "dt",
                dt,
                "too large for stable integration of the canonical system (need dt · rate ≤ 2τ)",
            ));
        }
        let sizes_ok = st.y.len() == d
            && st.z.len() == d
            && st.yd.len() == d
            && st.ydd.len() == d
            && st.goal.len() == d
            && st.start.len() == d
            && st.amplitude.len() == d
            && st.goal_target.len() == d
            && st.amplitude_target.len() == d
            && st.fk.len() == d;
        if !sizes_ok {
            return Err(Error::ForeignState);
        }
        if st.psi.len() != self.basis.len() || st.scratch.len() != 10 * d {
            return Err(Error::Model(
                "state was created by another model (use Dmp::start)".into(),
            ));
        }
        if !c.ct.is_empty() && c.ct.len() != d {
            return Err(Error::dim("coupling C_t (one per DOF)", d, c.ct.len()));
        }
        Ok(())
    }

    /// Advances the state by one step of `dt` seconds with the model's integrator.
    ///
    /// Allocates nothing and never panics: bad sizes or parameters return an error and
    /// leave the state unchanged. After the call `y`, `z`, `yd`, `ydd`, `phase` and `t`
    /// belong to `t + dt` (`ydd` with the coupling inputs of this step). The forcing term
    /// is evaluated once per step (Euler, exponential), at the step's end; the next step
    /// starts from that value.
    pub fn step(&self, st: &mut State, dt: f64, c: &Coupling<'_>) -> Result<()> {
        self.step_with(st, dt, c, self.integrator)
    }

    /// [`Dmp::step`] with an explicit integrator.
    // in bounds: `check()` (first line) verified that `y`, `z`, `yd`, `ydd`, `fk` have D
    // entries and `scratch` 10·D, split into ten D-long pieces; `i < d = D`, `j < 2`
    // (`[f64; 2]`); `c.ct[i]` only when `c.ct.len() == D`
    #[allow(clippy::indexing_slicing)]
    pub fn step_with(
        &self,
        st: &mut State,
        dt: f64,
        c: &Coupling<'_>,
        integrator: Integrator,
    ) -> Result<()> {
        self.check(st, dt, c)?;
        if !self.cache_valid(st) {
            self.kernel_sums(st.phase, &mut st.psi, &mut st.fk);
            st.fk_phase = st.phase;
            st.fk_id = self.id;
        }
        let d = st.y.len();
        let tr = self.transformation;
        let tau = st.tau;
        let inv_tau = 1.0 / tau;
        // eqs. 2.15 and 2.20 integrated exactly over the step (targets constant within it)
        let filter = |alpha: Option<f64>, v: &mut [f64], target: &[f64]| {
            if let Some(a) = alpha {
                let k = 1.0 - crate::kernels::exp_nonpositive(-(a * dt / tau).abs());
                for (v, t) in v.iter_mut().zip(target) {
                    *v += k * (t - *v);
                }
            }
        };
        let (fk1, rest) = st.scratch.split_at_mut(d);
        match integrator {
            Integrator::Euler => {
                let sc = &mut rest[..d];
                self.scales(&st.goal, &st.start, &st.amplitude, sc);
                let ctv = c.ct.iter().copied().chain(core::iter::repeat(0.0));
                let (y, z) = (&mut st.y[..d], &mut st.z[..d]);
                let parts = y.iter_mut().zip(z.iter_mut()).zip(&st.fk).zip(&st.goal);
                for ((((y, z), &fk), &g), (&s, ct)) in parts.zip(sc.iter().zip(ctv)) {
                    let zd = tr.rate(*y, *z, g, fk * s, ct) * inv_tau;
                    *y += dt * *z * inv_tau;
                    *z += dt * zd;
                }
                let r = self.canonical.rate(st.phase, c.cc);
                st.phase[0] += dt * r[0] * inv_tau;
                st.phase[1] += dt * r[1] * inv_tau;
                filter(st.alpha_g, &mut st.goal, &st.goal_target);
                filter(st.alpha_r, &mut st.amplitude, &st.amplitude_target);
                self.canonical.wrap(&mut st.phase);
                self.kernel_sums(st.phase, &mut st.psi, fk1);
            }
            Integrator::Rk4 => {
                let (k, rest) = rest.split_at_mut(8 * d);
                let (yt, rest) = rest.split_at_mut(d);
                let (ky1, k) = k.split_at_mut(d);
                let (kz1, k) = k.split_at_mut(d);
                let (ky2, k) = k.split_at_mut(d);
                let (kz2, k) = k.split_at_mut(d);
                let (ky3, k) = k.split_at_mut(d);
                let (kz3, k) = k.split_at_mut(d);
                let (ky4, kz4) = k.split_at_mut(d);
                // `zt` shares the first scratch piece with `fk1`, which is written last
                let zt = &mut fk1[..];
                let _ = rest;
                let view = StateView {
                    tau,
                    goal: &st.goal,
                    start: &st.start,
                    amplitude: &st.amplitude,
                };
                let (y, z) = (&mut st.y, &mut st.z);
                let psi = &mut st.psi;
                let s0 = st.phase;
                let adv = |s: [f64; 2], r: [f64; 2], h: f64| [s[0] + h * r[0], s[1] + h * r[1]];
                // the stages' offsets along the previous stage's rate
                let [ha, hb, hc] = RK4_STAGES.map(|f| f * dt);
                let s1 = self.rates_with(s0, (y, z), &view, c, &st.fk, (ky1, kz1));
                for i in 0..d {
                    yt[i] = y[i] + ha * ky1[i];
                    zt[i] = z[i] + ha * kz1[i];
                }
                let fk = &mut st.ydd[..];
                let s2 = self.rates(adv(s0, s1, ha), (yt, zt), &view, c, psi, fk, (ky2, kz2));
                for i in 0..d {
                    yt[i] = y[i] + hb * ky2[i];
                    zt[i] = z[i] + hb * kz2[i];
                }
                let s3 = self.rates(adv(s0, s2, hb), (yt, zt), &view, c, psi, fk, (ky3, kz3));
                for i in 0..d {
                    yt[i] = y[i] + hc * ky3[i];
                    zt[i] = z[i] + hc * kz3[i];
                }
                let s4 = self.rates(adv(s0, s3, hc), (yt, zt), &view, c, psi, fk, (ky4, kz4));
                for i in 0..d {
                    y[i] += rk4_increment(dt, ky1[i], ky2[i], ky3[i], ky4[i]);
                    z[i] += rk4_increment(dt, kz1[i], kz2[i], kz3[i], kz4[i]);
                }
                for j in 0..2 {
                    st.phase[j] += rk4_increment(dt, s1[j], s2[j], s3[j], s4[j]);
                }
                filter(st.alpha_g, &mut st.goal, &st.goal_target);
                filter(st.alpha_r, &mut st.amplitude, &st.amplitude_target);
                self.canonical.wrap(&mut st.phase);
                self.kernel_sums(st.phase, &mut st.psi, fk1);
            }
            Integrator::Exponential => {
                let theta = dt * inv_tau;
                if self.id == 0
                    || st.exact_id != self.id
                    || st.exact.theta.to_bits() != theta.to_bits()
                {
                    st.exact = ExactStep::new(tr.alpha_z, tr.beta_z, theta);
                    st.flow = self.canonical.flow_constants(theta);
                    st.exact_id = self.id;
                }
                let ab = tr.alpha_z * tr.beta_z;
                // u = α_z β_z g + f + C_t at the start of the step, into `rest`; the scale
                // factors into the third piece
                let (u0, rest) = rest.split_at_mut(d);
                let sc = &mut rest[..d];
                self.scales(&st.goal, &st.start, &st.amplitude, sc);
                let ctv = || c.ct.iter().copied().chain(core::iter::repeat(0.0));
                let parts = u0.iter_mut().zip(&st.fk).zip(&st.goal).zip(&*sc);
                for ((((u, &fk), &g), &s), ct) in parts.zip(ctv()) {
                    *u = ab * g + fk * s + ct;
                }
                st.phase = self.canonical.flow_with(st.phase, theta, c.cc, st.flow);
                self.canonical.wrap(&mut st.phase);
                filter(st.alpha_g, &mut st.goal, &st.goal_target);
                filter(st.alpha_r, &mut st.amplitude, &st.amplitude_target);
                self.kernel_sums(st.phase, &mut st.psi, fk1);
                if st.alpha_g.is_some() || st.alpha_r.is_some() {
                    self.scales(&st.goal, &st.start, &st.amplitude, sc);
                }
                let ex = st.exact;
                let (y, z) = (&mut st.y[..d], &mut st.z[..d]);
                let parts = y.iter_mut().zip(z.iter_mut()).zip(&*u0).zip(&*fk1);
                for (((((y, z), &u0), &fk), (&g, &s)), ct) in
                    parts.zip(st.goal.iter().zip(&*sc)).zip(ctv())
                {
                    (*y, *z) = ex.apply(*y, *z, u0, ab * g + fk * s + ct);
                }
            }
        }
        st.fk.copy_from_slice(fk1);
        st.fk_phase = st.phase;
        st.fk_id = self.id;
        // the scale factors at the step's end: the exponential branch left them in the
        // third scratch piece
        let sc = &mut st.scratch[2 * d..3 * d];
        if integrator != Integrator::Exponential {
            self.scales(&st.goal, &st.start, &st.amplitude, sc);
        }
        let ctv = c.ct.iter().copied().chain(core::iter::repeat(0.0));
        let (yd, ydd) = (&mut st.yd[..d], &mut st.ydd[..d]);
        let parts = yd.iter_mut().zip(ydd.iter_mut()).zip(&st.y).zip(&st.z);
        for ((((yd, ydd), &y), &z), ((&fk, &g), (&s, ct))) in
            parts.zip(st.fk.iter().zip(&st.goal).zip(sc.iter().zip(ctv)))
        {
            *yd = z * inv_tau;
            *ydd = tr.rate(y, z, g, fk * s, ct) * inv_tau * inv_tau;
        }
        st.t += dt;
        Ok(())
    }

    /// [`Dmp::step`] with coupling terms (section 3.2): each term adds to `C_t`, contributes
    /// to `C_c` and may scale `τ` for this step (eq. 3.11); terms then advance their own
    /// state. Allocation-free (the `C_t` buffer lives in the state).
    pub fn step_coupled(
        &self,
        st: &mut State,
        dt: f64,
        terms: &mut [&mut dyn crate::coupling::CouplingTerm],
    ) -> Result<()> {
        self.step_coupled_with(st, dt, terms, self.integrator)
    }

    /// [`Dmp::step_coupled`] with an explicit integrator.
    pub fn step_coupled_with(
        &self,
        st: &mut State,
        dt: f64,
        terms: &mut [&mut dyn crate::coupling::CouplingTerm],
        integrator: Integrator,
    ) -> Result<()> {
        let d = self.dims();
        if st.ct_buf.len() != d || st.y.len() != d || st.yd.len() != d || st.goal.len() != d {
            return Err(Error::Model(
                "state was created by another model (use Dmp::start)".into(),
            ));
        }
        let mut ct = core::mem::take(&mut st.ct_buf);
        ct.iter_mut().for_each(|v| *v = 0.0);
        let mut cc = 0.0;
        let mut factor = 1.0;
        {
            let cx = crate::coupling::Context {
                t: st.t,
                tau: st.tau,
                phase: st.phase,
                y: &st.y,
                yd: &st.yd,
                ydd: &st.ydd,
                goal: &st.goal,
            };
            for term in terms.iter_mut() {
                cc += term.coupling(&cx, &mut ct);
                factor *= term.tau_factor(&cx);
            }
            for term in terms.iter_mut() {
                term.advance(&cx, dt);
            }
        }
        let tau0 = st.tau;
        st.tau = tau0 * factor;
        let r = self.step_with(st, dt, &Coupling { ct: &ct, cc }, integrator);
        st.tau = tau0;
        st.ct_buf = ct;
        r
    }

    /// Refreshes `yd` and `ydd` at the current state with the coupling `c` without
    /// advancing (after writing `y`, `z` or the phase yourself).
    pub fn evaluate(&self, st: &mut State, c: &Coupling<'_>) -> Result<()> {
        self.check(st, 1e-300, c)?;
        self.refresh_state(st, c);
        Ok(())
    }

    /// Integrates a whole movement and returns positions, velocities and accelerations on
    /// the time grid `0, dt, …, duration`.
    ///
    /// Equal to calling [`Dmp::step`] at every sample (to rounding), but batched: the
    /// canonical system does not depend on the transformation systems, so the phases of a
    /// block of steps are integrated first, their forcing terms come from one
    /// `Batched::weighted_rows` call per integrator stage, and then the transformation
    /// systems are integrated through the block, all DOFs of a sample side by side.
    pub fn rollout(&self, o: &RolloutOptions) -> Result<Trajectory> {
        let mut out = Trajectory {
            names: Vec::new(),
            t: Vec::new(),
            y: Vec::new(),
            yd: None,
            ydd: None,
        };
        self.rollout_into(o, &mut out)?;
        Ok(out)
    }

    /// [`Dmp::rollout`] into an existing trajectory, reusing its memory: for replaying a
    /// movement again and again (a planner trying goals, a controller's loop) without
    /// allocating the outputs each time. On success `out` equals what `rollout` returns;
    /// on error it is left as it was, except after an [`Error::Overflow`] (a value of the
    /// movement is not finite): then it is empty.
    ///
    /// ```
    /// use dmpkit::{DiscreteDmp, LearnOptions, RolloutOptions, Trajectory};
    /// let demo = Trajectory::from_fn(1, 0.01, 1.0, |t, y| y[0] = t * t).unwrap();
    /// let dmp = DiscreteDmp::learn(&[demo], &LearnOptions::with_basis(10)).unwrap();
    /// let mut out = dmp.rollout(&RolloutOptions::default()).unwrap();
    /// for g in [0.5, 1.5, 2.0] {
    ///     let o = RolloutOptions { goal: Some(vec![g]), ..Default::default() };
    ///     dmp.rollout_into(&o, &mut out).unwrap(); // the same buffers each time
    ///     assert!((out.y.last().unwrap() - g).abs() < 0.05);
    /// }
    /// ```
    pub fn rollout_into(&self, o: &RolloutOptions, out: &mut Trajectory) -> Result<()> {
        let (mut st, dt, steps, integrator) = self.rollout_setup(o)?;
        self.rollout_batched(&mut st, dt, steps, integrator, out)?;
        if let Some(t) = crate::trajectory::Recording::first_non_finite(&*out) {
            out.t.clear();
            out.y.clear();
            out.yd = Some(Vec::new());
            out.ydd = Some(Vec::new());
            return Err(Error::Overflow { what: "rollout", t });
        }
        Ok(())
    }

    /// [`Dmp::rollout`] with coupling terms; `before_step(k, state)` runs before step `k`
    /// (to change the goal, feed measurements into a coupling, …).
    pub fn rollout_with(
        &self,
        o: &RolloutOptions,
        terms: &mut [&mut dyn crate::coupling::CouplingTerm],
        before_step: impl FnMut(usize, &mut State),
    ) -> Result<Trajectory> {
        let (mut st, dt, steps, integrator) = self.rollout_setup(o)?;
        crate::Motion::rollout_from(
            self,
            &mut st,
            dt,
            steps,
            Some(integrator),
            terms,
            before_step,
        )
    }

    /// Puts `st` at the start of a movement with the start, goal, τ, amplitude and start
    /// velocity of `o` (each `None`: the model's; see [`RolloutOptions`]), filters off,
    /// in `st`'s memory when it has this model's sizes. The options are checked first: on
    /// error `st` is unchanged.
    pub fn start_at(&self, st: &mut State, o: &RolloutOptions) -> Result<()> {
        let d = self.dims();
        for (what, v) in [
            ("start (one value per DOF)", &o.start),
            ("goal (one value per DOF)", &o.goal),
            ("amplitude (one value per DOF)", &o.amplitude),
            ("start velocity (one value per DOF)", &o.start_velocity),
        ] {
            if let Some(v) = v {
                if v.len() != d {
                    return Err(Error::dim(what, d, v.len()));
                }
            }
        }
        for (what, v) in [
            ("start", &o.start),
            ("goal", &o.goal),
            ("amplitude", &o.amplitude),
            ("start velocity", &o.start_velocity),
        ] {
            if let Some(v) = v {
                crate::error::finite_all(what, v)?;
            }
        }
        if let Some(tau) = o.tau {
            positive("tau", tau)?;
        }
        self.restart(st);
        if let Some(s) = &o.start {
            st.y.copy_from_slice(s);
            st.start.copy_from_slice(s);
        }
        if let Some(g) = &o.goal {
            st.goal.copy_from_slice(g);
            st.goal_target.copy_from_slice(g);
        }
        if let Some(a) = &o.amplitude {
            st.amplitude.copy_from_slice(a);
            st.amplitude_target.copy_from_slice(a);
        }
        if let Some(tau) = o.tau {
            st.tau = tau;
        }
        match &o.start_velocity {
            Some(v) => {
                for (z, v) in st.z.iter_mut().zip(v) {
                    *z = v * st.tau;
                }
            }
            None => {
                // z = τ ẏ is invariant under a new τ; a new goal, start or amplitude scales
                // it with the forcing term (the spatial invariance of eq. 2.1)
                for (j, z) in st.z.iter_mut().enumerate() {
                    let learned = self.scale_at(&self.goal, &self.y0, &self.amplitude, j);
                    let now = self.scale_at(&st.goal, &st.start, &st.amplitude, j);
                    let k = if learned != 0.0 { now / learned } else { 1.0 };
                    *z = self.yd0.get(j).copied().unwrap_or(0.0) * self.tau * k;
                }
            }
        }
        self.refresh_state(st, &Coupling::default());
        Ok(())
    }

    /// The start state, step, number of steps and integrator of a rollout.
    fn rollout_setup(&self, o: &RolloutOptions) -> Result<(State, f64, usize, Integrator)> {
        let mut st = self.start();
        self.start_at(&mut st, o)?;
        let (dt, steps, integrator) = self.rollout_plan(&st, o, self.dims())?;
        Ok((st, dt, steps, integrator))
    }

    /// The batched rollout of [`Dmp::rollout_into`] from a state prepared by the caller
    /// (the pose DMP's start, whose scale vector differs from its position,
    /// docs/MODEL.md §14); `dt`, the duration and the integrator from `o`.
    pub(crate) fn rollout_batched_from(
        &self,
        st: &mut State,
        o: &RolloutOptions,
        out: &mut Trajectory,
    ) -> Result<()> {
        let (dt, steps, integrator) = self.rollout_plan(st, o, self.dims())?;
        self.rollout_batched(st, dt, steps, integrator, out)
    }

    /// The step, number of steps and integrator of a rollout from `st` that stores `width`
    /// values per sample against [`MAX_ROLLOUT_VALUES`].
    pub(crate) fn rollout_plan(
        &self,
        st: &State,
        o: &RolloutOptions,
        width: usize,
    ) -> Result<(f64, usize, Integrator)> {
        let dt = positive("dt", o.dt.unwrap_or(self.dt))?;
        let (duration, what) = match o.duration {
            Some(v) => (positive("duration", v)?, "duration"),
            None => (
                self.canonical.default_duration(st.tau),
                "default duration (from τ)",
            ),
        };
        let steps = libm::round(duration / dt);
        if !(steps.is_finite()
            && steps >= 1.0
            && (steps + 1.0) * (width as f64) < MAX_ROLLOUT_VALUES as f64)
        {
            return Err(Error::param(
                what,
                duration,
                "gives no step or more samples than a rollout may hold (2·10⁸ values)",
            ));
        }
        Ok((dt, steps as usize, o.integrator.unwrap_or(self.integrator)))
    }

    /// The uncoupled rollout of [`Dmp::rollout`], block by block.
    // in bounds: `ph`, `gates` hold stages·BLOCK and `means` stages·BLOCK·L values, with
    // `q < stages`, `e < kb ≤ BLOCK`; the block buffers hold BLOCK·D + 8 ≥ kb·D; `s` is
    // `[f64; 2]`, `j < 2`
    #[allow(clippy::indexing_slicing)]
    fn rollout_batched(
        &self,
        st: &mut State,
        dt: f64,
        steps: usize,
        integrator: Integrator,
        out: &mut Trajectory,
    ) -> Result<()> {
        self.check(st, dt, &Coupling::default())?;
        let d = self.dims();
        let rows = steps + 1;
        let tau = st.tau;
        let inv_tau = 1.0 / tau;
        let tr = self.transformation;
        let amp: Vec<f64> = (0..d)
            .map(|j| self.scale_at(&st.goal, &st.start, &st.amplitude, j))
            .collect();
        let stages = match integrator {
            Integrator::Euler | Integrator::Exponential => 1,
            Integrator::Rk4 => 4,
        };
        let exact = match integrator {
            Integrator::Exponential => Some(ExactStep::new(tr.alpha_z, tr.beta_z, dt * inv_tau)),
            _ => None,
        };
        // the input u = α_z β_z g + f of the last row of the previous block, per DOF
        let mut carried = vec![0.0; d];
        // the outputs in `out`'s memory (nothing below fails)
        out.names.clone_from(&self.names);
        out.t.clear();
        out.t.extend((0..rows).map(|k| k as f64 * dt));
        let y = &mut out.y;
        let yd = out.yd.get_or_insert_with(Vec::new);
        let ydd = out.ydd.get_or_insert_with(Vec::new);
        for v in [&mut *y, &mut *yd, &mut *ydd] {
            v.clear();
            v.reserve(rows * d);
        }
        // a block's rows, and room for the lanes of a vector past the last DOF of the last
        let mut block_out = [
            vec![0.0; BLOCK * d + 8],
            vec![0.0; BLOCK * d + 8],
            vec![0.0; BLOCK * d + 8],
        ];
        let mut sc = Scratch::default();
        // the kernels' weights as rows of L lanes: the D DOFs, then 1 (the normalizer)
        let lanes = row_lanes(d);
        let wt = &self.wt;
        // stage q of block row e: kernel input ph[q·BLOCK + e], gate gates[…], and the
        // kernel sums of all DOFs side by side in means[(q·BLOCK + e)·L ..][..L], with the
        // normalizer Σψ in lane D
        let mut ph = vec![0.0; stages * BLOCK];
        let mut gates = vec![0.0; stages * BLOCK];
        let mut means = vec![0.0; stages * BLOCK * lanes];
        let cs = &self.canonical;
        let mut s = st.phase;
        let (yv, zv, vd, goal) = (&mut st.y, &mut st.z, &mut st.yd, &st.goal);
        let mut k0 = 0;
        while k0 < rows {
            let kb = (rows - k0).min(BLOCK);
            if stages == 1 {
                // Euler: the phases before each step (and the last sample, evaluated);
                // exponential: the phases of the rows
                ph.clear();
                gates.clear();
                s = cs.sweep(s, dt * inv_tau, integrator, kb, (&mut ph, &mut gates));
            }
            if stages == 4 {
                // RK4: the phases of its four stages (the last sample is evaluated, not
                // stepped: only its stage 0 is used, but its other stages are computed as
                // for any step, so that every stage's phases keep falling and stay on the
                // batched kernel path)
                s = cs.rk4_stages(s, dt * inv_tau, kb, BLOCK, (&mut ph, &mut gates));
            }
            for q in 0..stages {
                let mq = &mut means[q * BLOCK * lanes..(q * BLOCK + kb) * lanes];
                self.basis
                    .weighted_rows(&ph[q * BLOCK..q * BLOCK + kb], d, wt, mq, &mut sc);
            }
            let b = Block {
                tr,
                tau,
                dt,
                d,
                lanes,
                kb,
                evaluate_last: k0 + kb == rows,
                exact,
                first: k0 == 0,
                means: &means,
                gates: &gates,
                amp: &amp,
                goal,
            };
            // A group stores whole vectors, whose lanes past its last DOF spill into the
            // next row, which is written later (the groups run from the last DOFs to the
            // first, each row after the previous), or into the room after the last row.
            let [yb, vb, ab] = &mut block_out;
            let out = (&mut yb[..], &mut vb[..], &mut ab[..]);
            // up to eight DOFs per pass through the block, as the lanes of one vector
            let mut j0 = (d - 1) / 8 * 8;
            loop {
                let g = (d - j0).min(8);
                crate::simd::with_simd(Group {
                    b: &b,
                    j0,
                    g,
                    rk4: stages == 4,
                    state: (&mut yv[..], &mut zv[..], &mut vd[..]),
                    carried: &mut carried,
                    out: (&mut *out.0, &mut *out.1, &mut *out.2),
                });
                if j0 == 0 {
                    break;
                }
                j0 -= 8;
            }
            y.extend_from_slice(&yb[..kb * d]);
            yd.extend_from_slice(&vb[..kb * d]);
            ydd.extend_from_slice(&ab[..kb * d]);
            k0 += kb;
        }
        Ok(())
    }
}

/// The transformation systems of one block of the batched rollout: the kernel sums of
/// every stage (sample-major rows of `lanes`), the gates over the normalizers, and what
/// scales the forcing terms.
struct Block<'a> {
    tr: Transformation,
    tau: f64,
    dt: f64,
    d: usize,
    lanes: usize,
    kb: usize,
    /// the block's last row is the end of the rollout: evaluated, not stepped
    evaluate_last: bool,
    /// the exponential integrator's step (`None`: Euler or RK4)
    exact: Option<ExactStep>,
    /// the block starts the rollout: its first row is the start state, not stepped to
    first: bool,
    means: &'a [f64],
    gates: &'a [f64],
    amp: &'a [f64],
    goal: &'a [f64],
}

/// Writes the `G` lanes of `v` at `out[o..]`, or the first `real` of them where the slice
/// ends (the lanes beyond `real` belong to the next row, written later).
#[inline(always)]
fn store<const G: usize>(out: &mut [f64], o: usize, v: [f64; G], real: usize) {
    match out.get_mut(o..o + G).map(<&mut [f64; G]>::try_from) {
        Some(Ok(dst)) => *dst = v,
        _ => store_tail(out, o, v, real),
    }
}

/// The end of [`store`], kept out of line: merged into the fast path it turns every store
/// into a call of `memcpy` with a length chosen at run time (and `v` taken by value, so
/// that the caller's vectors need not live in memory).
#[cold]
#[inline(never)]
fn store_tail<const G: usize>(out: &mut [f64], o: usize, v: [f64; G], real: usize) {
    let dst = out.iter_mut().skip(o).take(real);
    for (d, s) in dst.zip(v) {
        *d = s;
    }
}

impl Block<'_> {
    /// [`Block::group`] for the exponential integrator: row by row, the exact step from
    /// the previous row ([`ExactStep::apply`] with the inputs `u = α_z β_z g + f` of both
    /// rows; the previous block's last input is carried in `us`), then `y`, `ẏ` and the
    /// acceleration of the row are written.
    // in bounds: as `group` (`us` holds D values)
    #[allow(clippy::indexing_slicing)]
    #[inline(always)]
    fn group_exact<const G: usize, const FMA: bool>(
        &self,
        j0: usize,
        ex: &ExactStep,
        (ys, zs, vs): (&mut [f64], &mut [f64], &mut [f64]),
        us: &mut [f64],
        (yo, vo, ao): (&mut [f64], &mut [f64], &mut [f64]),
    ) {
        use crate::simd::madd;
        let (d, l, kb, tau) = (self.d, self.lanes, self.kb, self.tau);
        let r = (d - j0).min(G);
        let inv_tau = 1.0 / tau;
        let inv_tau2 = inv_tau * inv_tau;
        let (az, ab) = (self.tr.alpha_z, self.tr.alpha_z * self.tr.beta_z);
        let (mut y, mut z, mut up) = ([0.0; G], [0.0; G], [0.0; G]);
        let (mut cg, mut fa) = ([0.0; G], [0.0; G]);
        for g in 0..r {
            let j = j0 + g;
            (y[g], z[g], up[g]) = (ys[j], zs[j], us[j]);
            cg[g] = ab * self.goal[j];
            fa[g] = self.amp[j];
        }
        let [[p00, p01], [p10, p11]] = ex.phi;
        let (h0, h1, r0, r1) = (ex.hold[0], ex.hold[1], ex.ramp[0], ex.ramp[1]);
        for e in 0..kb {
            let o = (e * l) + j0;
            let mut m = [0.0; G];
            m.copy_from_slice(&self.means[o..o + G]);
            let sum = self.means[e * l + d];
            let k = if sum > 0.0 { self.gates[e] / sum } else { 0.0 };
            let mut u = [0.0; G];
            for g in 0..G {
                u[g] = madd::<FMA>(m[g] * k, fa[g], cg[g]);
            }
            if !(self.first && e == 0) {
                for g in 0..G {
                    let du = u[g] - up[g];
                    let yn = madd::<FMA>(
                        p00,
                        y[g],
                        madd::<FMA>(p01, z[g], madd::<FMA>(h0, up[g], r0 * du)),
                    );
                    let zn = madd::<FMA>(
                        p10,
                        y[g],
                        madd::<FMA>(p11, z[g], madd::<FMA>(h1, up[g], r1 * du)),
                    );
                    (y[g], z[g]) = (yn, zn);
                }
            }
            let (mut v, mut acc) = ([0.0; G], [0.0; G]);
            for g in 0..G {
                v[g] = z[g] * inv_tau;
                acc[g] = madd::<FMA>(-ab, y[g], madd::<FMA>(-az, z[g], u[g])) * inv_tau2;
            }
            let oo = e * d + j0;
            store(yo, oo, y, r);
            store(vo, oo, v, r);
            store(ao, oo, acc, r);
            up = u;
        }
        for g in 0..r {
            let j = j0 + g;
            (ys[j], zs[j], vs[j], us[j]) = (y[g], z[g], z[g] * inv_tau, up[g]);
        }
    }

    /// Integrates DOFs `j0 .. j0 + r` (`r = min(D − j0, G)`) through the block (Euler, or
    /// RK4 when `RK4`) as the `G` lanes of one vector, keeping their states in registers
    /// from step to step; writes `y`, `ẏ` before each step and the acceleration it applied
    /// into the block's rows. Lanes beyond `r` compute zeros (no goal, no amplitude).
    ///
    /// `ż = (α_z β_z g + f)/τ − (α_z β_z/τ) y − (α_z/τ) z` is eq. 2.1 rearranged so that
    /// the chain from one step to the next is short.
    // in bounds: `rollout_batched` calls it with `j0 < D`, `j0 + G ≤ L` (`j0` a multiple
    // of 8 and `L` of 8 when `D ≥ 8`; `j0 = 0`, `G ≤ L` below), after `check()` made the
    // state slices D long; `means` holds stages·BLOCK·L (lane `D < L`), `gates`
    // stages·BLOCK, `amp` and `goal` D; `q < stages`, `e < kb ≤ BLOCK`, `g < r`
    #[allow(clippy::indexing_slicing)]
    #[inline(always)]
    fn group<const G: usize, const RK4: bool, const FMA: bool>(
        &self,
        j0: usize,
        (ys, zs, vs): (&mut [f64], &mut [f64], &mut [f64]),
        (yo, vo, ao): (&mut [f64], &mut [f64], &mut [f64]),
    ) {
        use crate::simd::madd;
        let (d, l, kb, dt, tau) = (self.d, self.lanes, self.kb, self.dt, self.tau);
        let r = (d - j0).min(G);
        let inv_tau = 1.0 / tau;
        let ab = self.tr.alpha_z * self.tr.beta_z;
        let (ka, kz) = (ab * inv_tau, self.tr.alpha_z * inv_tau);
        let (mut y, mut z, mut v) = ([0.0; G], [0.0; G], [0.0; G]);
        let (mut cg, mut fa) = ([0.0; G], [0.0; G]);
        for g in 0..r {
            let j = j0 + g;
            (y[g], z[g], v[g]) = (ys[j], zs[j], vs[j]);
            cg[g] = ab * self.goal[j] * inv_tau;
            fa[g] = self.amp[j] * inv_tau;
        }
        // the kernel sums of stage q, sample e, and the gate over their normalizer (a
        // division off the chain from step to step)
        let row = |q: usize, e: usize| -> ([f64; G], f64) {
            let o = (q * BLOCK + e) * l;
            let mut m = [0.0; G];
            m.copy_from_slice(&self.means[o + j0..o + j0 + G]);
            let sum = self.means[o + d];
            let k = if sum > 0.0 {
                self.gates[q * BLOCK + e] / sum
            } else {
                0.0
            };
            (m, k)
        };
        // ż of every lane at (y, z) with kernel sums m and factor k
        let zdot = |(m, k): &([f64; G], f64), y: &[f64; G], z: &[f64; G]| {
            let mut a = [0.0; G];
            for g in 0..G {
                let c = madd::<FMA>(m[g] * k, fa[g], cg[g]);
                a[g] = madd::<FMA>(-kz, z[g], madd::<FMA>(-ka, y[g], c));
            }
            a
        };
        let steps = if self.evaluate_last { kb - 1 } else { kb };
        let h6 = dt / 6.0;
        // RK4's step sizes of y (ẏ = z/τ) and z
        let (hy, hz, fy, h6y) = (0.5 * dt * inv_tau, 0.5 * dt, dt * inv_tau, h6 * inv_tau);
        for e in 0..steps {
            let o = e * d + j0;
            store(yo, o, y, r);
            store(vo, o, v, r);
            let a1 = zdot(&row(0, e), &y, &z);
            if RK4 {
                // the stages as multiply-adds (ẏ = z/τ folded into the step sizes), the
                // weighted sums of the stages gathered as they come, so that the chain
                // from step to step is short
                let (y0, z0) = (y, z);
                let (mut yt, mut zt) = ([0.0; G], [0.0; G]);
                let (mut zs, mut az) = (z0, a1);
                for g in 0..G {
                    yt[g] = madd::<FMA>(hy, z0[g], y0[g]);
                    zt[g] = madd::<FMA>(hz, a1[g], z0[g]);
                }
                let a2 = zdot(&row(1, e), &yt, &zt);
                for g in 0..G {
                    zs[g] = madd::<FMA>(2.0, zt[g], zs[g]);
                    az[g] = madd::<FMA>(2.0, a2[g], az[g]);
                    yt[g] = madd::<FMA>(hy, zt[g], y0[g]);
                    zt[g] = madd::<FMA>(hz, a2[g], z0[g]);
                }
                let a3 = zdot(&row(2, e), &yt, &zt);
                for g in 0..G {
                    zs[g] = madd::<FMA>(2.0, zt[g], zs[g]);
                    az[g] = madd::<FMA>(2.0, a3[g], az[g]);
                    yt[g] = madd::<FMA>(fy, zt[g], y0[g]);
                    zt[g] = madd::<FMA>(dt, a3[g], z0[g]);
                }
                let a4 = zdot(&row(3, e), &yt, &zt);
                for g in 0..G {
                    y[g] = madd::<FMA>(h6y, zs[g] + zt[g], y0[g]);
                    z[g] = madd::<FMA>(h6, a4[g], madd::<FMA>(h6, az[g], z0[g]));
                }
            } else {
                for g in 0..G {
                    y[g] = madd::<FMA>(dt * inv_tau, z[g], y[g]);
                    z[g] = madd::<FMA>(dt, a1[g], z[g]);
                }
            }
            let mut acc = [0.0; G];
            for g in 0..G {
                v[g] = z[g] * inv_tau;
                acc[g] = a1[g] * inv_tau;
            }
            store(ao, o, acc, r);
        }
        if self.evaluate_last {
            let e = kb - 1;
            let o = e * d + j0;
            store(yo, o, y, r);
            store(vo, o, v, r);
            let a = zdot(&row(0, e), &y, &z);
            let mut acc = [0.0; G];
            for g in 0..G {
                v[g] = z[g] * inv_tau;
                acc[g] = a[g] / tau;
            }
            store(ao, o, acc, r);
        }
        for g in 0..r {
            let j = j0 + g;
            (ys[j], zs[j], vs[j]) = (y[g], z[g], v[g]);
        }
    }
}

/// [`Block::group`] for `g ≤ 8` DOFs from `j0`, as a loop for [`crate::simd::with_simd`].
struct Group<'a, 'b> {
    b: &'a Block<'b>,
    j0: usize,
    g: usize,
    rk4: bool,
    state: (&'a mut [f64], &'a mut [f64], &'a mut [f64]),
    carried: &'a mut [f64],
    out: (&'a mut [f64], &'a mut [f64], &'a mut [f64]),
}

impl crate::simd::VectorLoop for Group<'_, '_> {
    type Output = ();
    #[inline(always)]
    fn run<const FMA: bool>(self) {
        let Group {
            b,
            j0,
            g,
            rk4,
            state: s,
            carried: u,
            out: o,
        } = self;
        // vectors of 2, 4 or 8 lanes (`row_lanes` leaves room for them)
        if let Some(ex) = b.exact {
            match g {
                5.. => b.group_exact::<8, FMA>(j0, &ex, s, u, o),
                3..=4 => b.group_exact::<4, FMA>(j0, &ex, s, u, o),
                _ => b.group_exact::<2, FMA>(j0, &ex, s, u, o),
            }
            return;
        }
        match (g, rk4) {
            (5.., false) => b.group::<8, false, FMA>(j0, s, o),
            (3..=4, false) => b.group::<4, false, FMA>(j0, s, o),
            (_, false) => b.group::<2, false, FMA>(j0, s, o),
            (5.., true) => b.group::<8, true, FMA>(j0, s, o),
            (3..=4, true) => b.group::<4, true, FMA>(j0, s, o),
            (_, true) => b.group::<2, true, FMA>(j0, s, o),
        }
    }
}

/// Steps per block of the batched rollout (its buffers stay in the cache).
const BLOCK: usize = 256;

/// Read-only part of the state used while computing rates.
struct StateView<'a> {
    tau: f64,
    goal: &'a [f64],
    start: &'a [f64],
    amplitude: &'a [f64],
}

/// The weight rows (one per DOF, `n` each) as the `D × N` row-major array, after the size
/// checks of [`Dmp::from_parts`] and of model files.
pub(crate) fn flat_weights(
    weights: &[Vec<f64>],
    y0: &[f64],
    goal: &[f64],
    n: usize,
) -> Result<Vec<f64>> {
    let d = goal.len();
    if d == 0 {
        return Err(Error::Model("a DMP needs at least one DOF".into()));
    }
    if weights.len() != d {
        return Err(Error::dim("weight rows (one per DOF)", d, weights.len()));
    }
    if y0.len() != d {
        return Err(Error::dim("start y0 (one per DOF)", d, y0.len()));
    }
    let mut flat = Vec::with_capacity(d * n);
    for row in weights {
        if row.len() != n {
            return Err(Error::dim("weights per DOF (one per kernel)", n, row.len()));
        }
        flat.extend_from_slice(row);
    }
    Ok(flat)
}

/// DOF names must survive a rollout CSV (`t`, names, `<name>_d`, `<name>_dd`) and be read
/// back as the same position columns by the CSV reader: non-empty, no commas, quotes, control
/// characters or surrounding spaces, not `t`, and no two of the CSV's columns equal (`x`
/// and `x_d` collide) or a name that the reader would take for a derivative (`x_d_d` next
/// to `x`, whose velocity column is `x_d`).
pub(crate) fn check_names(names: &[String]) -> Result<()> {
    use alloc::collections::BTreeSet;
    let bad = |n: &str, why: &str| {
        let shown: String = n.escape_debug().take(40).collect();
        Err(Error::Model(alloc::format!("DOF name '{shown}' {why}")))
    };
    let mut cols: BTreeSet<String> = BTreeSet::new();
    cols.insert("t".into());
    for n in names {
        if n.is_empty() {
            return Err(Error::Model("a DOF name is empty".into()));
        }
        if n.contains(',') || n.chars().any(char::is_control) {
            return bad(n, "contains a comma or a control character");
        }
        if n.contains('"') {
            return bad(n, "contains a quote");
        }
        if n.trim() != n {
            return bad(n, "has leading or trailing spaces");
        }
        for c in [n.clone(), alloc::format!("{n}_d"), alloc::format!("{n}_dd")] {
            if !cols.insert(c) {
                return bad(
                    n,
                    "collides with another column of the rollout CSV (t, the names, <name>_d, <name>_dd)",
                );
            }
        }
    }
    for n in names {
        let base = n.strip_suffix("_dd").or_else(|| n.strip_suffix("_d"));
        if base.is_some_and(|b| b != "t" && cols.contains(b)) {
            return bad(
                n,
                "would be read back from a rollout CSV as a derivative column",
            );
        }
    }
    Ok(())
}

impl<C: CanonicalSystem, B: Basis> crate::Motion for Dmp<C, B> {
    type State = State;
    type Trajectory = Trajectory;
    fn start(&self) -> crate::error::Result<State> {
        Ok(Dmp::start(self))
    }
    fn step_with(
        &self,
        st: &mut State,
        dt: f64,
        terms: &mut [&mut dyn crate::coupling::CouplingTerm],
        integrator: Option<crate::integrate::Integrator>,
    ) -> crate::error::Result<()> {
        let integrator = integrator.unwrap_or(self.integrator());
        if terms.is_empty() {
            Dmp::step_with(self, st, dt, &Coupling::default(), integrator)
        } else {
            self.step_coupled_with(st, dt, terms, integrator)
        }
    }
    crate::motion::joint_accessors!(State, |m| m.names(), |st| st.t, &st.y, &st.yd, &st.ydd);
}
