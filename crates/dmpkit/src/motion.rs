//! [`Motion`]: one way to run any kind of primitive in a control loop (docs/MODEL.md §1,
//! "One way to step").
//!
//! Each kind keeps its own methods (`Dmp::step_coupled`, `PoseDmp::step_coupled`,
//! `FinalVelocityDmp::step`, `Sequence::step`); the trait gives them one signature, so
//! that code written against it (a robot's control loop, a test) runs every kind.
// No indexing that could panic on user data (unit tests may index).
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

use crate::canonical::CanonicalSystem;
use crate::coupling::CouplingTerm;
use crate::dmp::{Dmp, RolloutOptions, State};
use crate::error::{Error, Result};
use crate::final_velocity::{FinalVelocityDmp, MovingGoalState};
use crate::kernels::Basis;
use crate::pose::{PoseDmp, PoseState};
use crate::sequence::{Sequence, SequenceState};

/// A primitive that steps in real time: a state from [`Motion::start`], advanced by
/// [`Motion::step`] with any coupling terms (section 3.2), read through the accessors.
///
/// `step` allocates nothing and never panics; on error the state is unchanged (a coupling
/// term's own state may have advanced). Kinds that cannot take coupling terms (a moving
/// goal, a sequence) refuse a non-empty `terms` with an error, as a sequence refuses a `dt`
/// other than its state's.
pub trait Motion {
    /// The running state.
    type State;
    /// A state at the start of the learned movement (learned start, goal and τ).
    fn start(&self) -> Result<Self::State>;
    /// Advances `st` by `dt` seconds with the model's integrator; `terms` add to `C_t`
    /// (on the position), contribute to `C_c` and may scale τ.
    fn step(
        &self,
        st: &mut Self::State,
        dt: f64,
        terms: &mut [&mut dyn CouplingTerm],
    ) -> Result<()>;
    /// Time of the state, s.
    fn time(st: &Self::State) -> f64;
    /// Position (a pose: its three coordinates; the orientation is in [`PoseState`]).
    fn position(st: &Self::State) -> &[f64];
    /// Velocity.
    fn velocity(st: &Self::State) -> &[f64];
    /// Acceleration.
    fn acceleration(st: &Self::State) -> &[f64];
}

impl<C: CanonicalSystem, B: Basis> Motion for Dmp<C, B> {
    type State = State;
    fn start(&self) -> Result<State> {
        Ok(Dmp::start(self))
    }
    fn step(&self, st: &mut State, dt: f64, terms: &mut [&mut dyn CouplingTerm]) -> Result<()> {
        self.step_coupled(st, dt, terms)
    }
    fn time(st: &State) -> f64 {
        st.t
    }
    fn position(st: &State) -> &[f64] {
        &st.y
    }
    fn velocity(st: &State) -> &[f64] {
        &st.yd
    }
    fn acceleration(st: &State) -> &[f64] {
        &st.ydd
    }
}

impl<C: CanonicalSystem, B: Basis> Motion for PoseDmp<C, B> {
    type State = PoseState;
    fn start(&self) -> Result<PoseState> {
        Ok(PoseDmp::start(self))
    }
    fn step(&self, st: &mut PoseState, dt: f64, terms: &mut [&mut dyn CouplingTerm]) -> Result<()> {
        self.step_coupled(st, dt, terms)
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
    /// The learned movement with the learned final velocity `ġ`.
    fn start(&self) -> Result<MovingGoalState> {
        FinalVelocityDmp::start(self, &RolloutOptions::default(), None)
    }
    /// One step with the state's own `ġ` (set a new one with [`FinalVelocityDmp::step`]).
    fn step(
        &self,
        st: &mut MovingGoalState,
        dt: f64,
        terms: &mut [&mut dyn CouplingTerm],
    ) -> Result<()> {
        no_terms(terms, "coupling terms of a moving-goal step")?;
        self.dmp().step_own_goal_velocity_checked(st, dt)
    }
    fn time(st: &MovingGoalState) -> f64 {
        st.inner.t
    }
    fn position(st: &MovingGoalState) -> &[f64] {
        &st.y
    }
    fn velocity(st: &MovingGoalState) -> &[f64] {
        &st.yd
    }
    fn acceleration(st: &MovingGoalState) -> &[f64] {
        &st.ydd
    }
}

impl Motion for Sequence {
    type State = SequenceState;
    /// The sequence from the first primitive's start, at the first primitive's `dt`.
    fn start(&self) -> Result<SequenceState> {
        Sequence::start(self, None, None)
    }
    /// One step of the state's `dt` (fixed by [`Sequence::start`]: the junctions are
    /// planned on it); `dt` must equal it to 10⁻⁹ relative.
    fn step(
        &self,
        st: &mut SequenceState,
        dt: f64,
        terms: &mut [&mut dyn CouplingTerm],
    ) -> Result<()> {
        no_terms(terms, "coupling terms of a sequence step")?;
        if dt.is_nan() || libm::fabs(dt - st.dt()) > 1e-9 * st.dt() {
            return Err(Error::param(
                "dt",
                dt,
                "must be the sequence state's step (given to Sequence::start)",
            ));
        }
        Sequence::step(self, st)
    }
    fn time(st: &SequenceState) -> f64 {
        st.t()
    }
    fn position(st: &SequenceState) -> &[f64] {
        st.y()
    }
    fn velocity(st: &SequenceState) -> &[f64] {
        st.yd()
    }
    fn acceleration(st: &SequenceState) -> &[f64] {
        st.ydd()
    }
}
