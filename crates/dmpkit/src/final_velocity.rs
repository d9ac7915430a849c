//! Discrete DMPs that end in motion (docs/MODEL.md §12), after Kober et al. 2010 and
//! Mülling, Kober, Kroemer & Peters (IJRR 2013): the goal moves, `g_m(t) = g − ġ (τ − t)`,
//! and the transformation system tracks it with its velocity,
//! `τ ż = α_z (β_z (g_m − y) + τ ġ − z) + f` (eq. 12.1), reaching `g` at `t = τ` with
//! velocity `ġ`.
//!
//! With `ỹ = y − ġ t`, eq. 12.1 is the ordinary eq. 2.1 in `ỹ` with the goal `g − ġ τ`
//! (docs/MODEL.md §12): learning subtracts the drift `ġ t` from the demonstration and fits
//! the ordinary DMP; a rollout runs that DMP towards `g − ġ τ` and adds `ġ t` back. It is
//! exact, not an approximation, and with `ġ = 0` it is the ordinary DMP.
// No indexing that could panic on user data (unit tests may index).
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

use alloc::vec;
use alloc::vec::Vec;

use crate::canonical::CanonicalSystem;
use crate::dmp::{Dmp, RolloutOptions, State};
use crate::error::{Error, Result};
use crate::integrate::Integrator;
use crate::kernels::Basis;
use crate::learn::LearnOptions;
use crate::model::{Kind, Model, ModelFile};
use crate::trajectory::Trajectory;
use crate::DiscreteDmp;

/// A discrete DMP with a final velocity `ġ` per DOF (eq. 12.1): the ordinary DMP of the
/// drift-free movement `y − ġ t` and the learned `ġ`.
#[derive(Debug, Clone, PartialEq)]
pub struct FinalVelocityDmp {
    dmp: DiscreteDmp,
    goal_velocity: Vec<f64>,
}

/// The last velocity of a demonstration: its `yd` column, or a second-order backward
/// difference of the last three positions.
fn final_velocity(demo: &Trajectory) -> Result<Vec<f64>> {
    let d = demo.dims();
    let n = demo.len();
    if let Some(yd) = &demo.yd {
        return yd
            .get(n.saturating_sub(1) * d..n * d)
            .map(<[f64]>::to_vec)
            .ok_or_else(|| Error::Data("demonstration without samples".into()));
    }
    if n < 3 {
        return Err(Error::Data(
            "a final velocity needs three samples or more".into(),
        ));
    }
    let h = demo.t.get(n - 1).copied().unwrap_or(0.0) - demo.t.get(n - 2).copied().unwrap_or(0.0);
    let at = |k: usize, j: usize| demo.y.get(k * d + j).copied().unwrap_or(0.0);
    Ok((0..d)
        .map(|j| (3.0 * at(n - 1, j) - 4.0 * at(n - 2, j) + at(n - 3, j)) / (2.0 * h))
        .collect())
}

/// `demo` minus the drift `v (t − t0)` (positions and given velocities).
fn without_drift(demo: &Trajectory, v: &[f64]) -> Trajectory {
    let d = demo.dims();
    let t0 = demo.t.first().copied().unwrap_or(0.0);
    let mut out = demo.clone();
    for (row, &t) in out.y.chunks_exact_mut(d.max(1)).zip(&demo.t) {
        for (y, &g) in row.iter_mut().zip(v) {
            *y -= g * (t - t0);
        }
    }
    if let Some(yd) = out.yd.as_mut() {
        for row in yd.chunks_exact_mut(d.max(1)) {
            for (y, &g) in row.iter_mut().zip(v) {
                *y -= g;
            }
        }
    }
    out
}

impl FinalVelocityDmp {
    /// Learns from demonstrations that may end in motion: each keeps its final velocity
    /// (the `yd` column's last row, or a backward difference), the model keeps their mean.
    /// The demonstrations' durations are `τ` (trimming does not apply).
    pub fn learn(demos: &[Trajectory], o: &LearnOptions) -> Result<Self> {
        if o.trim {
            return Err(Error::NotApplicable {
                option: "trim",
                reason: "a final-velocity DMP learns the whole demonstration (τ = its duration)",
            });
        }
        let mut shifted = Vec::with_capacity(demos.len());
        let mut mean: Vec<f64> = Vec::new();
        for (i, demo) in demos.iter().enumerate() {
            demo.validate().map_err(|e| e.for_demo(i))?;
            let v = final_velocity(demo).map_err(|e| e.for_demo(i))?;
            crate::error::finite_all("final velocity", &v)?;
            if mean.is_empty() {
                mean = vec![0.0; v.len()];
            }
            for (m, x) in mean.iter_mut().zip(&v) {
                *m += x / demos.len() as f64;
            }
            shifted.push(without_drift(demo, &v));
        }
        let dmp = DiscreteDmp::learn(&shifted, o)?;
        Self::from_dmp(dmp, mean)
    }
    /// An ordinary discrete DMP (of the drift-free movement) with final velocity `ġ`.
    pub fn from_dmp(dmp: DiscreteDmp, goal_velocity: Vec<f64>) -> Result<Self> {
        if goal_velocity.len() != dmp.dims() {
            return Err(Error::dim(
                "goal velocity (one per DOF)",
                dmp.dims(),
                goal_velocity.len(),
            ));
        }
        crate::error::finite_all("goal velocity", &goal_velocity)?;
        Ok(FinalVelocityDmp { dmp, goal_velocity })
    }
    /// The learned final velocity `ġ` per DOF.
    pub fn goal_velocity(&self) -> &[f64] {
        &self.goal_velocity
    }
    /// The ordinary DMP of the drift-free movement.
    pub fn dmp(&self) -> &DiscreteDmp {
        &self.dmp
    }
    /// The learned goal `g` (reached at `t = τ`): the drift-free goal plus `ġ τ`.
    pub fn goal(&self) -> Vec<f64> {
        let tau = self.dmp.tau();
        let parts = self.dmp.goal().iter().zip(&self.goal_velocity);
        parts.map(|(g, v)| g + v * tau).collect()
    }
    /// The learned start velocity (of the movement, drift included).
    pub fn start_velocity(&self) -> Vec<f64> {
        let parts = self.dmp.start_velocity().iter().zip(&self.goal_velocity);
        parts.map(|(a, v)| a + v).collect()
    }
    /// The options of a rollout of this model: `o` with the goal (default: the learned `g`)
    /// and the start velocity (default: the learned one scaled like the movement, `(g − y0)`
    /// over the learned `g − y0`) filled in.
    pub fn options(&self, o: &RolloutOptions) -> RolloutOptions {
        let d = self.dmp.dims();
        let learned_goal = self.goal();
        let goal = o.goal.clone().unwrap_or_else(|| learned_goal.clone());
        let start = o.start.clone().unwrap_or_else(|| self.dmp.y0().to_vec());
        let start_velocity = match &o.start_velocity {
            Some(v) => v.clone(),
            None => {
                let learned = self.start_velocity();
                (0..d)
                    .map(|j| {
                        let at = |v: &[f64]| v.get(j).copied().unwrap_or(0.0);
                        let was = at(&learned_goal) - at(self.dmp.y0());
                        let now = at(&goal) - at(&start);
                        at(&learned) * if was != 0.0 { now / was } else { 1.0 }
                    })
                    .collect()
            }
        };
        RolloutOptions {
            goal: Some(goal),
            start: Some(start),
            start_velocity: Some(start_velocity),
            ..o.clone()
        }
    }
    /// Rollout towards `o.goal` (default: the learned `g`) reached at `t = τ` with velocity
    /// `goal_velocity` (default: the learned `ġ`), from the options of
    /// [`FinalVelocityDmp::options`].
    pub fn rollout(&self, o: &RolloutOptions, goal_velocity: Option<&[f64]>) -> Result<Trajectory> {
        let gd = goal_velocity.unwrap_or(&self.goal_velocity);
        self.dmp.rollout_moving_goal(&self.options(o), gd)
    }
    /// The state at the start of a movement as [`FinalVelocityDmp::rollout`] runs it, for
    /// [`FinalVelocityDmp::step`].
    pub fn start(
        &self,
        o: &RolloutOptions,
        goal_velocity: Option<&[f64]>,
    ) -> Result<MovingGoalState> {
        let gd = goal_velocity.unwrap_or(&self.goal_velocity);
        self.dmp.start_moving_goal(&self.options(o), gd)
    }
    /// One step of `dt` seconds towards the goal passed with `goal_velocity`
    /// ([`Dmp::step_moving_goal`]): allocation-free, never panics.
    pub fn step(&self, st: &mut MovingGoalState, dt: f64, goal_velocity: &[f64]) -> Result<()> {
        self.dmp.step_moving_goal(st, dt, goal_velocity)
    }
}

impl From<&FinalVelocityDmp> for ModelFile {
    /// The drift-free DMP's file with the `goal_velocity` field (docs/MODEL.md §12).
    fn from(m: &FinalVelocityDmp) -> Self {
        let mut f = ModelFile::from(&m.dmp);
        f.goal_velocity = Some(m.goal_velocity.clone());
        f
    }
}

impl FinalVelocityDmp {
    /// The on-disk form: a `discrete` model file (version 2) of the drift-free DMP with the
    /// `goal_velocity` field.
    pub fn to_file(&self) -> ModelFile {
        ModelFile::from(self)
    }
    /// Builds and validates the model of a `discrete` file; a file without `goal_velocity`
    /// (any version) is the ordinary DMP with `ġ = 0`.
    pub fn from_file(mut f: ModelFile) -> Result<Self> {
        let gd = f.goal_velocity.take();
        if gd.is_some() && (f.kind != Kind::Discrete || f.version < 2) {
            return Err(Error::Model(
                "goal_velocity belongs to discrete models (kind discrete, version 2)".into(),
            ));
        }
        match f.into_model()? {
            Model::Discrete(dmp) => {
                let gd = gd.unwrap_or_else(|| vec![0.0; dmp.dims()]);
                Self::from_dmp(dmp, gd)
            }
            other => Err(Error::Model(alloc::format!(
                "a final velocity needs a discrete model, not {}",
                other.kind_name()
            ))),
        }
    }
}

#[cfg(feature = "std")]
impl FinalVelocityDmp {
    /// Pretty JSON of the model file.
    pub fn to_json(&self) -> alloc::string::String {
        serde_json::to_string_pretty(&self.to_file()).unwrap_or_default()
    }
    /// Parses and validates a model file ([`FinalVelocityDmp::from_file`]).
    pub fn from_json(text: &str) -> Result<Self> {
        Self::from_file(ModelFile::parse(text)?)
    }
}

/// The running state of a discrete DMP with a moving goal (eq. 12.1), for
/// [`Dmp::step_moving_goal`]: the ordinary DMP's state of the drift-free movement
/// `ỹ = y − ġ t` (its goal `g − ġ τ`) and the movement itself.
#[derive(Debug, Clone, PartialEq)]
pub struct MovingGoalState {
    /// The ordinary DMP's state of `ỹ = y − ġ t`.
    pub inner: State,
    goal_velocity: Vec<f64>,
    /// Position `y = ỹ + ġ t` per DOF.
    pub y: Vec<f64>,
    /// Velocity `ẏ = dỹ/dt + ġ` per DOF.
    pub yd: Vec<f64>,
    /// Acceleration `ÿ` per DOF (that of `ỹ`).
    pub ydd: Vec<f64>,
}

impl MovingGoalState {
    /// The final velocity `ġ` the state runs with.
    pub fn goal_velocity(&self) -> &[f64] {
        &self.goal_velocity
    }
    /// Time since the start, s.
    pub fn t(&self) -> f64 {
        self.inner.t
    }
    /// The goal reached at `t = τ`: the inner goal plus `ġ τ`.
    pub fn goal(&self) -> impl Iterator<Item = f64> + '_ {
        let tau = self.inner.tau;
        let parts = self.inner.goal.iter().zip(&self.goal_velocity);
        parts.map(move |(g, v)| g + v * tau)
    }
    /// An ordinary running state as a moving-goal state with `ġ = 0` (stepping it with
    /// another goal velocity re-anchors it there, [`Dmp::step_moving_goal`]).
    pub fn from_state(inner: State) -> Self {
        let d = inner.y.len();
        let mut st = MovingGoalState {
            goal_velocity: vec![0.0; d],
            y: vec![0.0; d],
            yd: vec![0.0; d],
            ydd: vec![0.0; d],
            inner,
        };
        st.sync();
        st
    }
    /// The inner state (to change its goal or `τ` between steps) and the goal velocity.
    pub fn parts_mut(&mut self) -> (&mut State, &[f64]) {
        (&mut self.inner, &self.goal_velocity)
    }
    /// Writes the movement into an ordinary state: `y`, `ẏ`, `ÿ`, `z = τ ẏ`, the time, the
    /// phase and the goals `g + ġ τ` (for display: stepping `st` itself runs eq. 2.1).
    /// Only entries both states have are written.
    pub fn mirror_into(&self, st: &mut State) {
        let tau = self.inner.tau;
        (st.t, st.tau, st.phase) = (self.inner.t, tau, self.inner.phase);
        for (to, from) in [
            (&mut st.y, &self.y),
            (&mut st.yd, &self.yd),
            (&mut st.ydd, &self.ydd),
        ] {
            for (a, &b) in to.iter_mut().zip(from) {
                *a = b;
            }
        }
        for (z, &v) in st.z.iter_mut().zip(&self.yd) {
            *z = v * tau;
        }
        let gd = &self.goal_velocity;
        for (to, from) in [
            (&mut st.goal, &self.inner.goal),
            (&mut st.goal_target, &self.inner.goal_target),
        ] {
            for ((a, &b), &v) in to.iter_mut().zip(from).zip(gd) {
                *a = b + v * tau;
            }
        }
    }
    /// `y`, `yd`, `ydd` from the inner state.
    fn sync(&mut self) {
        let t = self.inner.t;
        let gd = &self.goal_velocity;
        for ((y, &a), &v) in self.y.iter_mut().zip(&self.inner.y).zip(gd) {
            *y = a + v * t;
        }
        for ((yd, &a), &v) in self.yd.iter_mut().zip(&self.inner.yd).zip(gd) {
            *yd = a + v;
        }
        for (ydd, &a) in self.ydd.iter_mut().zip(&self.inner.ydd) {
            *ydd = a;
        }
    }
}

/// Checks a goal velocity: one finite value per DOF.
fn check_goal_velocity(goal_velocity: &[f64], d: usize) -> Result<()> {
    if goal_velocity.len() != d {
        return Err(Error::dim(
            "goal velocity (one per DOF)",
            d,
            goal_velocity.len(),
        ));
    }
    crate::error::finite_all("goal velocity", goal_velocity)
}

impl<C: CanonicalSystem, B: Basis> Dmp<C, B> {
    /// The options of the drift-free movement `ỹ = y − ġ t` (eq. 12.1 as eq. 2.1): the goal
    /// `g − ġ τ`, the start velocity `ẏ0 − ġ`.
    fn drift_free_options(
        &self,
        o: &RolloutOptions,
        goal_velocity: &[f64],
    ) -> Result<RolloutOptions> {
        let d = self.dims();
        check_goal_velocity(goal_velocity, d)?;
        let tau = o.tau.unwrap_or(self.tau);
        crate::error::positive("tau", tau)?;
        let goal = o.goal.clone().unwrap_or_else(|| self.goal.clone());
        if goal.len() != d {
            return Err(Error::dim("goal (one value per DOF)", d, goal.len()));
        }
        Ok(RolloutOptions {
            goal: Some(
                goal.iter()
                    .zip(goal_velocity)
                    .map(|(g, v)| g - v * tau)
                    .collect(),
            ),
            start_velocity: Some(
                o.start_velocity
                    .as_ref()
                    .unwrap_or(&self.yd0)
                    .iter()
                    .zip(goal_velocity)
                    .map(|(a, v)| a - v)
                    .collect(),
            ),
            ..o.clone()
        })
    }

    /// Rollout with a moving goal (eq. 12.1) that reaches `o.goal` (default: the learned
    /// goal) at `t = τ` with velocity `goal_velocity` per DOF, with this model's forcing
    /// term; `o.start_velocity` is the movement's (default: the learned start velocity, not
    /// rescaled). All zeros: exactly [`Dmp::rollout`].
    pub fn rollout_moving_goal(
        &self,
        o: &RolloutOptions,
        goal_velocity: &[f64],
    ) -> Result<Trajectory> {
        let d = self.dims();
        check_goal_velocity(goal_velocity, d)?;
        if goal_velocity.iter().all(|v| *v == 0.0) {
            return self.rollout(o);
        }
        let mut tr = self.rollout(&self.drift_free_options(o, goal_velocity)?)?;
        let t0 = tr.t.first().copied().unwrap_or(0.0);
        for (row, &t) in tr.y.chunks_exact_mut(d).zip(&tr.t) {
            for (y, &v) in row.iter_mut().zip(goal_velocity) {
                *y += v * (t - t0);
            }
        }
        if let Some(yd) = tr.yd.as_mut() {
            for row in yd.chunks_exact_mut(d) {
                for (y, &v) in row.iter_mut().zip(goal_velocity) {
                    *y += v;
                }
            }
        }
        crate::trajectory::finite(tr, "rollout")
    }

    /// The state at the start of [`Dmp::rollout_moving_goal`]`(o, goal_velocity)`, for
    /// [`Dmp::step_moving_goal`] (the only allocation of a run).
    pub fn start_moving_goal(
        &self,
        o: &RolloutOptions,
        goal_velocity: &[f64],
    ) -> Result<MovingGoalState> {
        let mut st = MovingGoalState {
            inner: self.start(),
            goal_velocity: goal_velocity.to_vec(),
            y: Vec::new(),
            yd: Vec::new(),
            ydd: Vec::new(),
        };
        self.restart_moving_goal(&mut st, o, goal_velocity)?;
        Ok(st)
    }

    /// [`Dmp::start_moving_goal`] into an existing state (its memory reused when it has
    /// this model's sizes). On error `st` is unchanged.
    pub fn restart_moving_goal(
        &self,
        st: &mut MovingGoalState,
        o: &RolloutOptions,
        goal_velocity: &[f64],
    ) -> Result<()> {
        let inner = self.drift_free_options(o, goal_velocity)?;
        self.start_at(&mut st.inner, &inner)?;
        let d = self.dims();
        for v in [&mut st.goal_velocity, &mut st.y, &mut st.yd, &mut st.ydd] {
            v.resize(d, 0.0);
        }
        st.goal_velocity.copy_from_slice(goal_velocity);
        st.sync();
        Ok(())
    }

    /// Puts a state made by [`Dmp::start_moving_goal`] (not yet stepped) at position `y`
    /// with velocity `yd`, as `o.start` and `o.start_velocity` would (the handover of a
    /// [`crate::Sequence`], docs/MODEL.md §13). Allocation-free.
    pub(crate) fn hand_over(&self, st: &mut MovingGoalState, y: &[f64], yd: &[f64]) -> Result<()> {
        let none = crate::dmp::Coupling::default();
        self.evaluate(&mut st.inner, &none)?;
        let inner = &mut st.inner;
        let tau = inner.tau;
        let rows = inner.y.iter_mut().zip(&mut inner.start).zip(&mut inner.z);
        for (((a, s), z), ((&p, &v), &g)) in rows.zip(y.iter().zip(yd).zip(&st.goal_velocity)) {
            (*a, *s) = (p, p);
            *z = (v - g) * tau;
        }
        self.evaluate(&mut st.inner, &none)?;
        st.sync();
        Ok(())
    }

    /// Advances a moving-goal state by `dt` seconds (eq. 12.1): the ordinary
    /// [`Dmp::step`] of `ỹ = y − ġ t`, then `y = ỹ + ġ t`. A `goal_velocity` other than the
    /// state's takes effect from this step on with `y` and `ẏ` continuous: the drift-free
    /// state is re-anchored at `ỹ = y − ġ' t`, `ż`-state `τ (ẏ − ġ')`, goal `g − ġ' τ`.
    /// Allocates nothing and never panics; on error the state is unchanged.
    pub fn step_moving_goal(
        &self,
        st: &mut MovingGoalState,
        dt: f64,
        goal_velocity: &[f64],
    ) -> Result<()> {
        check_goal_velocity(goal_velocity, self.dims())?;
        self.check_moving_goal(st, dt)?;
        let none = crate::dmp::Coupling::default();
        if st.goal_velocity.as_slice() != goal_velocity {
            // a state of this model (else an error before any change)
            self.evaluate(&mut st.inner, &none)?;
            let inner = &mut st.inner;
            let (t, tau) = (inner.t, inner.tau);
            let shift = st.goal_velocity.iter().zip(goal_velocity);
            for ((g, gt), (old, new)) in
                inner.goal.iter_mut().zip(&mut inner.goal_target).zip(shift)
            {
                *g += (old - new) * tau;
                *gt += (old - new) * tau;
            }
            let rows = inner.y.iter_mut().zip(&mut inner.yd).zip(&mut inner.z);
            let now = st.y.iter().zip(&st.yd).zip(goal_velocity);
            for (((y, yd), z), ((&p, &v), &new)) in rows.zip(now) {
                *y = p - new * t;
                *yd = v - new;
                *z = *yd * tau;
            }
            st.goal_velocity.copy_from_slice(goal_velocity);
            self.evaluate(&mut st.inner, &none)?;
        }
        self.step_own_goal_velocity(st, dt, None)
    }

    /// `dt` and the sizes of a moving-goal state.
    fn check_moving_goal(&self, st: &MovingGoalState, dt: f64) -> Result<()> {
        let d = self.dims();
        crate::error::positive("dt", dt)?;
        let fits = [&st.goal_velocity, &st.y, &st.yd, &st.ydd]
            .iter()
            .all(|v| v.len() == d);
        if !fits {
            return Err(Error::Model(
                "state was created by another model (use Dmp::start_moving_goal)".into(),
            ));
        }
        Ok(())
    }

    /// [`Dmp::step_moving_goal`] with the state's own goal velocity, checked as it.
    pub(crate) fn step_own_goal_velocity_checked(
        &self,
        st: &mut MovingGoalState,
        dt: f64,
        integrator: Option<Integrator>,
    ) -> Result<()> {
        self.check_moving_goal(st, dt)?;
        self.step_own_goal_velocity(st, dt, integrator)
    }

    /// [`Dmp::step_moving_goal`] with the state's own goal velocity and `integrator`
    /// (`None`: the model's).
    pub(crate) fn step_own_goal_velocity(
        &self,
        st: &mut MovingGoalState,
        dt: f64,
        integrator: Option<Integrator>,
    ) -> Result<()> {
        let integrator = integrator.unwrap_or(self.integrator());
        let none = crate::dmp::Coupling::default();
        self.step_with(&mut st.inner, dt, &none, integrator)?;
        st.sync();
        Ok(())
    }
}

impl crate::Motion for FinalVelocityDmp {
    type State = MovingGoalState;
    type Trajectory = Trajectory;
    /// The learned movement with the learned final velocity `ġ`.
    fn start(&self) -> crate::error::Result<MovingGoalState> {
        FinalVelocityDmp::start(self, &RolloutOptions::default(), None)
    }
    /// One step with the state's own `ġ` (set a new one with [`FinalVelocityDmp::step`]).
    fn step_with(
        &self,
        st: &mut MovingGoalState,
        dt: f64,
        terms: &mut [&mut dyn crate::coupling::CouplingTerm],
        integrator: Option<crate::integrate::Integrator>,
    ) -> crate::error::Result<()> {
        crate::motion::no_terms(terms, "coupling terms of a moving-goal step")?;
        self.dmp()
            .step_own_goal_velocity_checked(st, dt, integrator)
    }
    crate::motion::joint_accessors!(
        MovingGoalState,
        |m| m.dmp().names(),
        |st| st.inner.t,
        &st.y,
        &st.yd,
        &st.ydd
    );
}
