//! Sequences of discrete DMPs run one after another without stopping (docs/MODEL.md §13).
//!
//! Each primitive starts from the position and velocity its predecessor reached and passes
//! its own goal with a via velocity through the moving goal of eq. 12.1 (Nemec & Ude 2012's
//! state handover, with the via velocity of the final-velocity DMP); the last one ends at
//! rest. One canonical system, shared by all DOFs, drives each segment; the sequence's
//! phase is the segment's index plus that segment's phase.
// No indexing that could panic on user data (unit tests may index).
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

use alloc::string::String;
use alloc::vec;
use alloc::vec::Vec;

use crate::dmp::RolloutOptions;
use crate::error::{positive, Error, Result};
use crate::final_velocity::MovingGoalState;
use crate::integrate::Integrator;
use crate::trajectory::Trajectory;
use crate::DiscreteDmp;

/// How long the last primitive runs, in units of its `τ` (it comes to rest at its goal).
pub const SETTLE: f64 = 1.5;

/// Discrete primitives run one after another (docs/MODEL.md §13).
#[derive(Debug, Clone, PartialEq)]
pub struct Sequence {
    dmps: Vec<DiscreteDmp>,
    goals: Vec<Vec<f64>>,
}

impl Sequence {
    /// A sequence of one or more primitives with the same DOF count; each segment's goal is
    /// its learned goal until [`Sequence::set_goal`].
    pub fn new(dmps: Vec<DiscreteDmp>) -> Result<Self> {
        let Some(first) = dmps.first() else {
            return Err(Error::Model(
                "a sequence needs at least one primitive".into(),
            ));
        };
        let d = first.dims();
        for p in &dmps {
            if p.dims() != d {
                return Err(Error::dim(
                    "DOFs of every primitive of a sequence (as the first)",
                    d,
                    p.dims(),
                ));
            }
        }
        let goals = dmps.iter().map(|p| p.goal().to_vec()).collect();
        Ok(Sequence { dmps, goals })
    }
    /// Number of segments.
    pub fn len(&self) -> usize {
        self.dmps.len()
    }
    /// Never: a sequence holds one primitive or more.
    pub fn is_empty(&self) -> bool {
        self.dmps.is_empty()
    }
    /// DOF names (the first primitive's).
    pub fn names(&self) -> &[String] {
        self.dmps.first().map_or(&[], |p| p.names())
    }
    /// Number of DOFs.
    pub fn dims(&self) -> usize {
        self.goals.first().map_or(0, Vec::len)
    }
    /// The goal of segment `i`.
    pub fn goal(&self, i: usize) -> Option<&[f64]> {
        self.goals.get(i).map(Vec::as_slice)
    }
    /// Sets the goal of segment `i` (one finite value per DOF).
    pub fn set_goal(&mut self, i: usize, goal: &[f64]) -> Result<()> {
        let d = self.dims();
        if goal.len() != d {
            return Err(Error::dim(
                "segment goal (one value per DOF)",
                d,
                goal.len(),
            ));
        }
        crate::error::finite_all("segment goal", goal)?;
        let n = self.len();
        let g = self
            .goals
            .get_mut(i)
            .ok_or_else(|| Error::dim("segment index (below the segment count)", n, i))?;
        g.copy_from_slice(goal);
        Ok(())
    }

    /// The via velocity at the end of each segment: the chord from the previous goal (the
    /// start, for the first) to the next goal over the two segments' durations (the
    /// tangent of a Catmull–Rom spline through the goals); 0 at the end of the last.
    pub fn via_velocities(&self, start: &[f64]) -> Vec<Vec<f64>> {
        let n = self.len();
        (0..n)
            .map(|i| {
                let (Some(next), Some(p)) = (self.goals.get(i + 1), self.dmps.get(i)) else {
                    return vec![0.0; self.dims()];
                };
                let prev = if i == 0 {
                    start
                } else {
                    self.goals.get(i - 1).map_or(start, Vec::as_slice)
                };
                let span = p.tau() + self.dmps.get(i + 1).map_or(0.0, |q| q.tau());
                next.iter().zip(prev).map(|(b, a)| (b - a) / span).collect()
            })
            .collect()
    }

    /// Runs the segments without stopping from `start` (default: the first primitive's
    /// start) at rest, every `dt` seconds (default: the first primitive's step): segment `i`
    /// runs for its `τ` from the state its predecessor reached and passes its goal with
    /// its via velocity; the last one runs [`SETTLE`]`·τ` and ends at rest.
    pub fn rollout(&self, start: Option<&[f64]>, dt: Option<f64>) -> Result<Trajectory> {
        self.run(start, dt, true)
    }

    /// The same primitives with stops, for comparison: each runs [`SETTLE`]`·τ` from rest
    /// at the position its predecessor reached.
    pub fn rollout_with_stops(&self, start: Option<&[f64]>, dt: Option<f64>) -> Result<Trajectory> {
        self.run(start, dt, false)
    }

    /// The state at the start of [`Sequence::rollout`] for [`Sequence::step`] (the only
    /// allocation of a run: one moving-goal state per segment).
    pub fn start(&self, start: Option<&[f64]>, dt: Option<f64>) -> Result<SequenceState> {
        self.start_state(start, dt, true)
    }

    /// The state at the start of [`Sequence::rollout_with_stops`] for [`Sequence::step`].
    pub fn start_with_stops(
        &self,
        start: Option<&[f64]>,
        dt: Option<f64>,
    ) -> Result<SequenceState> {
        self.start_state(start, dt, false)
    }

    /// The first primitive, the step, the start and the via velocities of a run.
    #[allow(clippy::type_complexity)]
    fn setup(
        &self,
        start: Option<&[f64]>,
        dt: Option<f64>,
        flow: bool,
    ) -> Result<(&DiscreteDmp, f64, Vec<f64>, Vec<Vec<f64>>)> {
        let d = self.dims();
        let first = self
            .dmps
            .first()
            .ok_or_else(|| Error::Model("a sequence needs at least one primitive".into()))?;
        let dt = positive("dt", dt.unwrap_or(first.dt()))?;
        let y = start.map_or_else(|| first.y0().to_vec(), <[f64]>::to_vec);
        if y.len() != d {
            return Err(Error::dim("sequence start (one value per DOF)", d, y.len()));
        }
        crate::error::finite_all("sequence start", &y)?;
        let via = if flow {
            self.via_velocities(&y)
        } else {
            vec![vec![0.0; d]; self.len()]
        };
        Ok((first, dt, y, via))
    }

    fn start_state(
        &self,
        start: Option<&[f64]>,
        dt: Option<f64>,
        flow: bool,
    ) -> Result<SequenceState> {
        let d = self.dims();
        let (_, dt, y, via) = self.setup(start, dt, flow)?;
        let n = self.len();
        let mut segments = Vec::with_capacity(n);
        let mut steps = Vec::with_capacity(n);
        for (i, ((p, goal), gd)) in self.dmps.iter().zip(&self.goals).zip(&via).enumerate() {
            let k = segment_steps(p.tau(), dt, i + 1 == n || !flow);
            let o = RolloutOptions {
                dt: Some(dt),
                duration: Some(k as f64 * dt),
                start: Some(y.clone()),
                goal: Some(goal.clone()),
                start_velocity: Some(vec![0.0; d]),
                ..Default::default()
            };
            segments.push(p.start_moving_goal(&o, gd)?);
            steps.push(k);
        }
        Ok(SequenceState {
            left: steps.first().copied().unwrap_or(0),
            segments,
            steps,
            index: 0,
            dt,
            t0: 0.0,
            flow,
            buf: vec![0.0; 2 * d],
        })
    }

    /// Advances the sequence by one step of its `dt`: the current segment's
    /// [`crate::Dmp::step_moving_goal`] with its via velocity; when the segment has run its
    /// steps, the next one takes over its position and velocity (at rest with stops), as
    /// [`Sequence::rollout`] does. After the last segment's steps the last primitive keeps
    /// running at its goal. Allocates nothing and never panics.
    pub fn step(&self, st: &mut SequenceState) -> Result<()> {
        self.step_using(st, None)
    }

    /// [`Sequence::step`] with `integrator` for every segment (`None`: each primitive's).
    pub(crate) fn step_using(
        &self,
        st: &mut SequenceState,
        integrator: Option<Integrator>,
    ) -> Result<()> {
        let n = self.len().min(st.segments.len());
        let (Some(p), Some(seg)) = (self.dmps.get(st.index), st.segments.get_mut(st.index)) else {
            return Err(Error::Model(
                "sequence state was made by another sequence (use Sequence::start)".into(),
            ));
        };
        p.step_own_goal_velocity(seg, st.dt, integrator)?;
        st.left = st.left.saturating_sub(1);
        if st.left > 0 || st.index + 1 >= n {
            return Ok(());
        }
        // handover to the next segment
        let d = self.dims();
        if st.buf.len() != 2 * d || seg.y.len() != d {
            return Err(Error::Model(
                "sequence state was made by another sequence (use Sequence::start)".into(),
            ));
        }
        let (by, byd) = st.buf.split_at_mut(d);
        by.copy_from_slice(&seg.y);
        if st.flow {
            byd.copy_from_slice(&seg.yd);
        } else {
            byd.iter_mut().for_each(|v| *v = 0.0);
        }
        st.t0 += st.steps.get(st.index).copied().unwrap_or(0) as f64 * st.dt;
        st.index += 1;
        st.left = st.steps.get(st.index).copied().unwrap_or(0);
        let (Some(p), Some(next)) = (self.dmps.get(st.index), st.segments.get_mut(st.index)) else {
            return Err(Error::Model("sequence state out of step".into()));
        };
        let (by, byd) = st.buf.split_at(d);
        p.hand_over(next, by, byd)
    }

    fn run(&self, start: Option<&[f64]>, dt: Option<f64>, flow: bool) -> Result<Trajectory> {
        let d = self.dims();
        let (first, dt, mut y, via) = self.setup(start, dt, flow)?;
        let mut yd = vec![0.0; d];
        let mut out = Trajectory {
            names: first.names().to_vec(),
            t: Vec::new(),
            y: Vec::new(),
            yd: Some(Vec::new()),
            ydd: Some(Vec::new()),
        };
        let mut t0 = 0.0;
        let n = self.len();
        for (i, ((p, goal), gd)) in self.dmps.iter().zip(&self.goals).zip(&via).enumerate() {
            let last = i + 1 == n;
            let tau = p.tau();
            let steps = segment_steps(tau, dt, last || !flow) as f64;
            let o = RolloutOptions {
                dt: Some(dt),
                duration: Some(steps * dt),
                start: Some(y.clone()),
                goal: Some(goal.clone()),
                start_velocity: Some(yd.clone()),
                ..Default::default()
            };
            let seg = p.rollout_moving_goal(&o, gd)?;
            let skip = usize::from(i > 0);
            let (Some(syd), Some(sydd)) = (seg.yd.as_ref(), seg.ydd.as_ref()) else {
                return Err(Error::Data("a segment's rollout has no derivatives".into()));
            };
            // the first sample of a later segment is the last of the one before (its
            // acceleration: the new segment's; with stops, so is its velocity: at rest)
            if i > 0 {
                let yd = out.yd.as_mut().filter(|_| !flow);
                for (out, seg) in [(yd, syd), (out.ydd.as_mut(), sydd)] {
                    if let (Some(a), Some(b)) = (
                        out.and_then(|v| v.rchunks_exact_mut(d).next()),
                        seg.get(..d),
                    ) {
                        a.copy_from_slice(b);
                    }
                }
            }
            out.t.extend(seg.t.iter().skip(skip).map(|t| t0 + t));
            out.y.extend(seg.y.iter().skip(skip * d));
            if let Some(v) = out.yd.as_mut() {
                v.extend(syd.iter().skip(skip * d));
            }
            if let Some(v) = out.ydd.as_mut() {
                v.extend(sydd.iter().skip(skip * d));
            }
            t0 += seg.t.last().copied().unwrap_or(0.0);
            let k = seg.len().saturating_sub(1);
            y.copy_from_slice(seg.position(k));
            match syd.get(k * d..(k + 1) * d) {
                Some(v) if flow => yd.copy_from_slice(v),
                _ => yd.iter_mut().for_each(|v| *v = 0.0),
            }
        }
        crate::trajectory::finite(out, "sequence rollout")
    }
}

/// The number of steps a segment runs: its `τ` ([`SETTLE`]`·τ` when it comes to rest) in
/// whole steps of `dt`, so that the junction falls on the time grid.
fn segment_steps(tau: f64, dt: f64, settle: bool) -> usize {
    libm::round(if settle { SETTLE * tau } else { tau } / dt).max(1.0) as usize
}

/// The running state of a [`Sequence`] for [`Sequence::step`]: the current segment's
/// index and each segment's moving-goal state (docs/MODEL.md §13).
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceState {
    segments: Vec<MovingGoalState>,
    steps: Vec<usize>,
    index: usize,
    /// Steps left in the current segment.
    left: usize,
    dt: f64,
    /// Time at the start of the current segment, s.
    t0: f64,
    flow: bool,
    /// Position and velocity handed over at a junction.
    buf: Vec<f64>,
}

impl SequenceState {
    /// The index of the segment running.
    pub fn index(&self) -> usize {
        self.index
    }
    /// The step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// Time since the start of the sequence, s.
    pub fn t(&self) -> f64 {
        self.t0 + self.current().map_or(0.0, MovingGoalState::t)
    }
    /// The running segment's state.
    pub fn current(&self) -> Option<&MovingGoalState> {
        self.segments.get(self.index)
    }
    /// Position per DOF.
    pub fn y(&self) -> &[f64] {
        self.current().map_or(&[], |s| &s.y)
    }
    /// Velocity per DOF.
    pub fn yd(&self) -> &[f64] {
        self.current().map_or(&[], |s| &s.yd)
    }
    /// Acceleration per DOF.
    pub fn ydd(&self) -> &[f64] {
        self.current().map_or(&[], |s| &s.ydd)
    }
    /// Whether the last segment has run its steps (as many as [`Sequence::rollout`] has).
    pub fn finished(&self) -> bool {
        self.index + 1 >= self.segments.len() && self.left == 0
    }
}

impl crate::Motion for Sequence {
    type State = SequenceState;
    type Trajectory = Trajectory;
    /// The sequence from the first primitive's start, at the first primitive's `dt`.
    fn start(&self) -> crate::error::Result<SequenceState> {
        Sequence::start(self, None, None)
    }
    /// One step of the state's `dt` (fixed by [`Sequence::start`]: the junctions are
    /// planned on it); `dt` must equal it to 10⁻⁹ relative. `integrator: None` steps each
    /// segment with its primitive's own.
    fn step_with(
        &self,
        st: &mut SequenceState,
        dt: f64,
        terms: &mut [&mut dyn crate::coupling::CouplingTerm],
        integrator: Option<crate::integrate::Integrator>,
    ) -> crate::error::Result<()> {
        crate::motion::no_terms(terms, "coupling terms of a sequence step")?;
        if dt.is_nan() || libm::fabs(dt - st.dt()) > 1e-9 * st.dt() {
            return Err(Error::param(
                "dt",
                dt,
                "must be the sequence state's step (given to Sequence::start)",
            ));
        }
        self.step_using(st, integrator)
    }
    crate::motion::joint_accessors!(
        SequenceState,
        |m| m.names(),
        |st| st.t(),
        st.y(),
        st.yd(),
        st.ydd()
    );
}
