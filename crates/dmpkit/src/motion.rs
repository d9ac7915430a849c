//! [`Motion`]: one way to run any kind of primitive in a control loop (docs/MODEL.md §1,
//! "One way to step").
//!
//! Each kind keeps its own methods (`Dmp::step_coupled`, `PoseDmp::step_coupled`,
//! `FinalVelocityDmp::step`, `Sequence::step`); the trait gives them one signature, so
//! that code written against it (a robot's control loop, a test) runs every kind.
// No indexing that could panic on user data (unit tests may index).
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

use alloc::string::String;
use alloc::vec::Vec;

use crate::canonical::CanonicalSystem;
use crate::coupling::CouplingTerm;
use crate::dmp::{Coupling, Dmp, RolloutOptions, State, MAX_ROLLOUT_VALUES};
use crate::error::{Error, Result};
use crate::final_velocity::{FinalVelocityDmp, MovingGoalState};
use crate::frame::{LocalFrameDmp, LocalFrameState};
use crate::integrate::Integrator;
use crate::kernels::Basis;
use crate::pose::{PoseDmp, PoseState, PoseTrajectory};
use crate::sequence::{Sequence, SequenceState};
use crate::trajectory::{finite, Recording, Trajectory};

/// A primitive that steps in real time: a state from [`Motion::start`], advanced by
/// [`Motion::step`] with any coupling terms (section 3.2), read through the accessors, and
/// recorded by [`Motion::rollout_from`], the stepped rollout of every kind.
///
/// `step` allocates nothing and never panics; on error the state is unchanged (a coupling
/// term's own state may have advanced). Kinds that cannot take coupling terms (a moving
/// goal, a sequence, a local frame) refuse a non-empty `terms` with an error, as a sequence
/// refuses a `dt` other than its state's.
pub trait Motion {
    /// The running state.
    type State;
    /// What a rollout records: [`Trajectory`] in joint space, [`PoseTrajectory`] for poses.
    type Trajectory: Recording;
    /// A state at the start of the learned movement (learned start, goal and τ).
    fn start(&self) -> Result<Self::State>;
    /// Advances `st` by `dt` seconds with `integrator` (`None`: the model's); `terms` add to
    /// `C_t` (on the position), contribute to `C_c` and may scale τ.
    fn step_with(
        &self,
        st: &mut Self::State,
        dt: f64,
        terms: &mut [&mut dyn CouplingTerm],
        integrator: Option<Integrator>,
    ) -> Result<()>;
    /// [`Motion::step_with`] with the model's integrator.
    fn step(
        &self,
        st: &mut Self::State,
        dt: f64,
        terms: &mut [&mut dyn CouplingTerm],
    ) -> Result<()> {
        self.step_with(st, dt, terms, None)
    }
    /// Time of the state, s.
    fn time(st: &Self::State) -> f64;
    /// Position (a pose: its three coordinates; the orientation is in [`PoseState`]).
    fn position(st: &Self::State) -> &[f64];
    /// Velocity.
    fn velocity(st: &Self::State) -> &[f64];
    /// Acceleration.
    fn acceleration(st: &Self::State) -> &[f64];
    /// An empty recording with this primitive's column names and room for `rows` samples.
    fn recording(&self, rows: usize) -> Self::Trajectory;
    /// Appends `st` to `out` as the sample at time `t`.
    fn record(st: &Self::State, t: f64, out: &mut Self::Trajectory);

    /// The stepped rollout: records `st`, then `steps` times runs `before_step(k, st)` (to
    /// move the goal, feed a coupling term, …) and [`Motion::step_with`], recording each
    /// sample at `t₀ + k·dt`. The result is checked once for finite values
    /// ([`Error::Overflow`]), as every rollout of the crate is. The batched rollouts of
    /// each kind (`Dmp::rollout`, `PoseDmp::rollout`, …) are its fast paths (tests/motion.rs).
    ///
    /// ```
    /// use dmpkit::{DiscreteDmp, Integrator, LearnOptions, Motion, RolloutOptions, Trajectory};
    /// let demo = Trajectory::from_fn(1, 0.01, 1.0, |t, y| y[0] = t * t).unwrap();
    /// let dmp = DiscreteDmp::learn(&[demo], &LearnOptions::with_basis(10)).unwrap();
    /// let mut st = Motion::start(&dmp).unwrap();
    /// let rk4 = dmp
    ///     .rollout_from(&mut st, 0.01, 100, Some(Integrator::Rk4), &mut [], |_, _| {})
    ///     .unwrap();
    /// let fast = dmp
    ///     .rollout(&RolloutOptions {
    ///         dt: Some(0.01),
    ///         duration: Some(1.0),
    ///         integrator: Some(Integrator::Rk4),
    ///         ..Default::default()
    ///     })
    ///     .unwrap();
    /// let e = rk4.y.iter().zip(&fast.y).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    /// assert!(rk4.len() == fast.len() && e < 1e-11); // the batched path, to rounding
    /// ```
    fn rollout_from(
        &self,
        st: &mut Self::State,
        dt: f64,
        steps: usize,
        integrator: Option<Integrator>,
        terms: &mut [&mut dyn CouplingTerm],
        mut before_step: impl FnMut(usize, &mut Self::State),
    ) -> Result<Self::Trajectory> {
        crate::error::positive("dt", dt)?;
        let width = self.recording(0).values_per_sample();
        let rows = steps
            .checked_add(1)
            .filter(|r| r.saturating_mul(width) < MAX_ROLLOUT_VALUES)
            .ok_or(Error::param(
                "steps",
                steps as f64,
                "gives more samples than a rollout may hold (2·10⁸ values)",
            ))?;
        let mut out = self.recording(rows);
        let t0 = Self::time(st);
        for k in 0..rows {
            Self::record(st, t0 + k as f64 * dt, &mut out);
            if k < steps {
                before_step(k, st);
                self.step_with(st, dt, terms, integrator)?;
            }
        }
        finite(out, "rollout")
    }
}

/// An empty joint-space recording with `names` and room for `rows` samples.
fn joint_recording(names: &[String], rows: usize) -> Trajectory {
    let d = names.len();
    Trajectory {
        names: names.to_vec(),
        t: Vec::with_capacity(rows),
        y: Vec::with_capacity(rows * d),
        yd: Some(Vec::with_capacity(rows * d)),
        ydd: Some(Vec::with_capacity(rows * d)),
    }
}

/// Appends one joint-space sample.
fn record_joint(t: f64, y: &[f64], yd: &[f64], ydd: &[f64], out: &mut Trajectory) {
    out.t.push(t);
    out.y.extend_from_slice(y);
    for (v, src) in [(&mut out.yd, yd), (&mut out.ydd, ydd)] {
        if let Some(v) = v {
            v.extend_from_slice(src);
        }
    }
}

/// The joint-space accessors and recording of a [`Motion`] implementation (`$st`: the state
/// type, `$names`: `self → &[String]`, then the time and the three vectors of a state).
macro_rules! joint_recording {
    ($st:ty, |$m:ident| $names:expr, |$s:ident| $t:expr, $y:expr, $yd:expr, $ydd:expr) => {
        fn time($s: &$st) -> f64 {
            $t
        }
        fn position($s: &$st) -> &[f64] {
            $y
        }
        fn velocity($s: &$st) -> &[f64] {
            $yd
        }
        fn acceleration($s: &$st) -> &[f64] {
            $ydd
        }
        fn recording(&self, rows: usize) -> Trajectory {
            let $m = self;
            joint_recording($names, rows)
        }
        fn record($s: &$st, t: f64, out: &mut Trajectory) {
            record_joint(t, $y, $yd, $ydd, out);
        }
    };
}

impl<C: CanonicalSystem, B: Basis> Motion for Dmp<C, B> {
    type State = State;
    type Trajectory = Trajectory;
    fn start(&self) -> Result<State> {
        Ok(Dmp::start(self))
    }
    fn step_with(
        &self,
        st: &mut State,
        dt: f64,
        terms: &mut [&mut dyn CouplingTerm],
        integrator: Option<Integrator>,
    ) -> Result<()> {
        let integrator = integrator.unwrap_or(self.integrator());
        if terms.is_empty() {
            Dmp::step_with(self, st, dt, &Coupling::default(), integrator)
        } else {
            self.step_coupled_with(st, dt, terms, integrator)
        }
    }
    joint_recording!(State, |m| m.names(), |st| st.t, &st.y, &st.yd, &st.ydd);
}

impl<C: CanonicalSystem, B: Basis> Motion for PoseDmp<C, B> {
    type State = PoseState;
    type Trajectory = PoseTrajectory;
    fn start(&self) -> Result<PoseState> {
        Ok(PoseDmp::start(self))
    }
    fn step_with(
        &self,
        st: &mut PoseState,
        dt: f64,
        terms: &mut [&mut dyn CouplingTerm],
        integrator: Option<Integrator>,
    ) -> Result<()> {
        let integrator = integrator.unwrap_or(self.dmp().integrator());
        self.step_coupled_with(st, dt, terms, integrator)
    }
    fn time(st: &PoseState) -> f64 {
        st.state.t
    }
    fn position(st: &PoseState) -> &[f64] {
        st.position()
    }
    fn velocity(st: &PoseState) -> &[f64] {
        st.velocity()
    }
    fn acceleration(st: &PoseState) -> &[f64] {
        st.acceleration()
    }
    fn recording(&self, rows: usize) -> PoseTrajectory {
        PoseTrajectory::with_capacity(self.position_names(), rows)
    }
    fn record(st: &PoseState, t: f64, out: &mut PoseTrajectory) {
        out.push(t, st);
    }
}

/// Coupling terms act on a drift-free state that a moving goal shifts (docs/MODEL.md §12);
/// they are refused rather than fed the shifted coordinates.
fn no_terms(terms: &[&mut dyn CouplingTerm], kind: &'static str) -> Result<()> {
    if terms.is_empty() {
        Ok(())
    } else {
        Err(Error::param(
            kind,
            terms.len() as f64,
            "takes no coupling terms (the count given here must be 0)",
        ))
    }
}

impl Motion for FinalVelocityDmp {
    type State = MovingGoalState;
    type Trajectory = Trajectory;
    /// The learned movement with the learned final velocity `ġ`.
    fn start(&self) -> Result<MovingGoalState> {
        FinalVelocityDmp::start(self, &RolloutOptions::default(), None)
    }
    /// One step with the state's own `ġ` (set a new one with [`FinalVelocityDmp::step`]).
    fn step_with(
        &self,
        st: &mut MovingGoalState,
        dt: f64,
        terms: &mut [&mut dyn CouplingTerm],
        integrator: Option<Integrator>,
    ) -> Result<()> {
        no_terms(terms, "coupling terms of a moving-goal step")?;
        self.dmp()
            .step_own_goal_velocity_checked(st, dt, integrator)
    }
    joint_recording!(
        MovingGoalState,
        |m| m.dmp().names(),
        |st| st.inner.t,
        &st.y,
        &st.yd,
        &st.ydd
    );
}

impl Motion for Sequence {
    type State = SequenceState;
    type Trajectory = Trajectory;
    /// The sequence from the first primitive's start, at the first primitive's `dt`.
    fn start(&self) -> Result<SequenceState> {
        Sequence::start(self, None, None)
    }
    /// One step of the state's `dt` (fixed by [`Sequence::start`]: the junctions are
    /// planned on it); `dt` must equal it to 10⁻⁹ relative. `integrator: None` steps each
    /// segment with its primitive's own.
    fn step_with(
        &self,
        st: &mut SequenceState,
        dt: f64,
        terms: &mut [&mut dyn CouplingTerm],
        integrator: Option<Integrator>,
    ) -> Result<()> {
        no_terms(terms, "coupling terms of a sequence step")?;
        if dt.is_nan() || libm::fabs(dt - st.dt()) > 1e-9 * st.dt() {
            return Err(Error::param(
                "dt",
                dt,
                "must be the sequence state's step (given to Sequence::start)",
            ));
        }
        self.step_using(st, integrator)
    }
    joint_recording!(
        SequenceState,
        |m| m.names(),
        |st| st.t(),
        st.y(),
        st.yd(),
        st.ydd()
    );
}

impl Motion for LocalFrameDmp {
    type State = LocalFrameState;
    type Trajectory = Trajectory;
    /// The learned movement, from the learned start to the learned goal.
    fn start(&self) -> Result<LocalFrameState> {
        self.start_at(None, None, &RolloutOptions::default())
    }
    /// One step of the local movement, mapped to world coordinates. Coupling terms are
    /// refused: they would act in the local frame, not in the world.
    fn step_with(
        &self,
        st: &mut LocalFrameState,
        dt: f64,
        terms: &mut [&mut dyn CouplingTerm],
        integrator: Option<Integrator>,
    ) -> Result<()> {
        no_terms(terms, "coupling terms of a local-frame step")?;
        self.step_local(st, dt, integrator)
    }
    joint_recording!(
        LocalFrameState,
        |m| m.local().names(),
        |st| st.local.t,
        st.position(),
        st.velocity(),
        st.acceleration()
    );
}
