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

use crate::coupling::CouplingTerm;
use crate::error::{Error, Result};
use crate::integrate::Integrator;
use crate::trajectory::{finite, Recording, Trajectory, MAX_VALUES};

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
            .filter(|r| r.saturating_mul(width) < MAX_VALUES)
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
pub(crate) fn joint_recording(names: &[String], rows: usize) -> Trajectory {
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
pub(crate) fn record_joint(t: f64, y: &[f64], yd: &[f64], ydd: &[f64], out: &mut Trajectory) {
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
macro_rules! joint_accessors {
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
        fn recording(&self, rows: usize) -> $crate::trajectory::Trajectory {
            let $m = self;
            $crate::motion::joint_recording($names, rows)
        }
        fn record($s: &$st, t: f64, out: &mut $crate::trajectory::Trajectory) {
            $crate::motion::record_joint(t, $y, $yd, $ydd, out);
        }
    };
}
pub(crate) use joint_accessors;

/// Kinds whose coupling terms would see other coordinates than the world's (a moving goal's
/// drift-free state, docs/MODEL.md §12; a local frame's; a sequence's planned junctions)
/// refuse them rather than feed them those.
pub(crate) fn no_terms(terms: &[&mut dyn CouplingTerm], kind: &'static str) -> Result<()> {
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
