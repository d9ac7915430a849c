//! Velocity and acceleration limits by temporal coupling (docs/MODEL.md §11), after Dahlin &
//! Karayiannidis, *Temporal coupling of dynamical movement primitives for constrained
//! velocities and accelerations* (RA-L 2021): the limiter slows the phase through the
//! `τ` factor of eq. 3.11, so the DMP follows its own geometric path, only later.
//!
//! With `τ = τ0 / r` (speed ratio `0 < r ≤ 1`) in the canonical *and* the transformation
//! systems, the DMP in the nominal time `p` (`ṗ = r`) is the unmodified one: the path
//! `q(p)` does not depend on `r(t)`. The robot's velocity and acceleration are
//! `ẏ = q̇ r`, `ÿ = q̈ r² + q̇ ṙ` (`q̇ = dq/dp`, `q̈ = d²q/dp²`).
// No indexing that could panic on user data (unit tests may index).
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

use alloc::vec::Vec;

use crate::canonical::CanonicalSystem;
use crate::coupling::{Context, CouplingTerm};
use crate::dmp::{Dmp, RolloutOptions, State, MAX_ROLLOUT_VALUES};
use crate::error::{positive, Error, Result};
use crate::kernels::Basis;
use crate::pose::{PoseDmp, PoseRolloutOptions, PoseState, PoseTrajectory};
use crate::trajectory::Trajectory;

/// Smallest speed ratio `r` the limiter applies (`τ` at most `10⁶ τ0`).
pub const MIN_RATIO: f64 = 1e-6;

/// Share of the acceleration limit the path's own acceleration `q̈ r²` may use; the rest is
/// left for changes of `r` (`q̇ ṙ`), so that slowing down ahead of a curve fits the limit.
pub const PATH_SHARE: f64 = 0.5;

/// Share of the braking rate the plan counts on ([`Limits::plan`]): a margin for the
/// first-order discretisation of the backward pass and the one-step choice of `r`.
pub const PLAN_MARGIN: f64 = 0.8;

/// Share of an acceleration limit the one-step choice of `r` aims at: a margin for the
/// change of `q̈` over the step (the prediction is first order in `dt`).
pub const STEP_MARGIN: f64 = 0.98;

/// Resolution of a rate relative to its DOF's magnitude per step (eq. 11.4): velocities below
/// `RESOLUTION · Y / dt` and accelerations below `RESOLUTION · Y / dt²` (`Y` the largest
/// `|y|` of the DOF along the movement) are rounding, not path, and differ between the
/// unlimited run the plan is made on and the limited run. [`Dmp::start_limited`] raises
/// lower limits to these values.
pub const RESOLUTION: f64 = 4096.0 * f64::EPSILON;

/// Per-DOF velocity and acceleration limits as a coupling term (eq. 3.11's `τ` factor
/// `1/r`, docs/MODEL.md §11). Use it alone or with other terms in
/// [`Dmp::step_coupled`]; it works for discrete and rhythmic DMPs alike.
///
/// Each step it chooses the largest `r ≤ 1` whose velocity `|q̇ + q̈ r dt| r ≤ v_max` and
/// one-step acceleration `|q̈ r² + q̇ (r − r_prev)/dt| ≤ STEP_MARGIN · a_max` hold for every
/// DOF, and not above `√(PATH_SHARE · a_max / |q̈|)` nor the plan's ratio at the nominal time
/// reached ([`Limits::plan`], eq. 11.3); when no `r` satisfies the accelerations, the
/// velocities are kept and the largest relative acceleration excess is minimised.
/// [`Dmp::rollout_limited`] plans and runs it, with limits below the rate resolution raised
/// to it (eq. 11.4, [`RESOLUTION`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    max_velocity: Vec<f64>,
    max_acceleration: Vec<f64>,
    /// The limits applied: the given ones, raised to the rate resolution by [`Dmp::start_limited`]
    /// (eq. 11.4).
    v_lim: Vec<f64>,
    a_lim: Vec<f64>,
    dt: f64,
    r: f64,
    started: bool,
    /// Nominal time `p` reached, s.
    p: f64,
    /// Largest `r` per nominal-time sample of step `profile_dt` ([`Limits::plan`]).
    profile: Vec<f64>,
    profile_dt: f64,
    /// Nominal time at which the movement ends ([`Dmp::start_limited`]; ∞ before).
    end: f64,
}

/// Checks one list of limits: finite and > 0 each, one per DOF (or empty: none).
fn check_limits(what: &'static str, v: &[f64], dims: usize) -> Result<()> {
    if !v.is_empty() && v.len() != dims {
        return Err(Error::dim(what, dims, v.len()));
    }
    for &x in v {
        if !(x.is_finite() && x > 0.0) {
            return Err(Error::param(what, x, "must be finite and > 0"));
        }
    }
    Ok(())
}

impl Limits {
    /// Limits for a `dims`-DOF DMP stepped with `dt` seconds: `max_velocity` and
    /// `max_acceleration` one value per DOF each, or empty for no limit of that kind. Every
    /// limit must be finite and > 0.
    pub fn new(
        dims: usize,
        max_velocity: Vec<f64>,
        max_acceleration: Vec<f64>,
        dt: f64,
    ) -> Result<Self> {
        check_limits("max velocity (one per DOF)", &max_velocity, dims)?;
        check_limits("max acceleration (one per DOF)", &max_acceleration, dims)?;
        positive("dt", dt)?;
        Ok(Limits {
            v_lim: max_velocity.clone(),
            a_lim: max_acceleration.clone(),
            max_velocity,
            max_acceleration,
            dt,
            r: 1.0,
            started: false,
            p: 0.0,
            profile: Vec::new(),
            profile_dt: dt,
            end: f64::INFINITY,
        })
    }
    /// The velocity limits (empty: none).
    pub fn max_velocity(&self) -> &[f64] {
        &self.max_velocity
    }
    /// The acceleration limits (empty: none).
    pub fn max_acceleration(&self) -> &[f64] {
        &self.max_acceleration
    }
    /// The velocity limits applied: [`Limits::max_velocity`] raised to the rate resolution
    /// by [`Dmp::start_limited`] (eq. 11.4).
    pub fn applied_velocity(&self) -> &[f64] {
        &self.v_lim
    }
    /// The acceleration limits applied: [`Limits::max_acceleration`] raised to the rate
    /// resolution by [`Dmp::start_limited`] (eq. 11.4).
    pub fn applied_acceleration(&self) -> &[f64] {
        &self.a_lim
    }
    /// The speed ratio `r = τ0/τ` of the last step (1: nominal speed).
    pub fn ratio(&self) -> f64 {
        self.r
    }
    /// The nominal time `p` reached (where the unlimited movement would be), s.
    pub fn nominal_time(&self) -> f64 {
        self.p
    }
    /// Whether the nominal time has reached the end of the movement planned by
    /// [`Dmp::start_limited`] (never without that plan).
    pub fn finished(&self) -> bool {
        self.p >= self.end - 1e-9 * self.dt
    }
    /// Back to nominal speed at nominal time 0, for a new movement (the plan stays).
    pub fn reset(&mut self) {
        self.r = 1.0;
        self.started = false;
        self.p = 0.0;
    }
    /// Looks ahead along the unlimited movement `free` (a rollout at nominal speed, sampled
    /// every `dt` s from the same start): the largest ratio at each nominal time from which
    /// every later slowing-down fits the acceleration limits (eq. 11.3 of docs/MODEL.md §11,
    /// a backward pass). Without a plan the term only looks one step ahead and may exceed
    /// an acceleration limit where the path's own deceleration grows faster than it can
    /// slow down.
    pub fn plan(&mut self, free: &Trajectory) -> Result<()> {
        let d = free.dims();
        check_limits("max velocity (one per DOF)", &self.max_velocity, d)?;
        check_limits("max acceleration (one per DOF)", &self.max_acceleration, d)?;
        let (Some(yd), Some(ydd)) = (free.yd.as_ref(), free.ydd.as_ref()) else {
            return Err(Error::Data(
                "the plan needs velocities and accelerations".into(),
            ));
        };
        let dt = match (free.t.first(), free.t.get(1)) {
            (Some(a), Some(b)) => positive("dt", b - a)?,
            _ => return Err(Error::Data("the plan needs two samples or more".into())),
        };
        let rows = yd.chunks_exact(d.max(1)).zip(ydd.chunks_exact(d.max(1)));
        let mut out = Vec::with_capacity(free.len());
        for (v, a) in rows {
            out.push(self.static_cap(v, a));
        }
        // the step from p reaches p + r dt ≤ p + dt: the caps of both ends
        for k in 0..out.len().saturating_sub(1) {
            let b = out.get(k + 1).copied();
            if let (Some(b), Some(a)) = (b, out.get_mut(k)) {
                *a = a.min(b);
            }
        }
        // backward: r(p) ≤ r(p + dp) + D dp / r(p + dp), D = min_j (1 − PATH_SHARE) a_j/|q̇_j|
        let mut next = f64::INFINITY;
        for (k, r) in out.iter_mut().enumerate().rev() {
            let brake = yd
                .get(k * d..(k + 1) * d)
                .map_or(f64::INFINITY, |v| self.brake_rate(v));
            if next.is_finite() {
                *r = r.min(next + PLAN_MARGIN * brake * dt / next.max(MIN_RATIO));
            }
            next = *r;
        }
        self.profile = out;
        self.profile_dt = dt;
        Ok(())
    }
    /// `min(1, v_j/|q̇_j|, √(PATH_SHARE a_j/|q̈_j|))` at one nominal sample.
    fn static_cap(&self, qd: &[f64], qdd: &[f64]) -> f64 {
        let mut r: f64 = 1.0;
        for (&m, &q) in self.v_lim.iter().zip(qd) {
            if q != 0.0 {
                r = r.min(m / libm::fabs(q));
            }
        }
        for (&m, &q) in self.a_lim.iter().zip(qdd) {
            if q != 0.0 {
                r = r.min(libm::sqrt(PATH_SHARE * m / libm::fabs(q)));
            }
        }
        r.max(MIN_RATIO)
    }
    /// The rate `|ṙ|` the acceleration budget left by [`PATH_SHARE`] allows at velocity `q̇`.
    fn brake_rate(&self, qd: &[f64]) -> f64 {
        let mut b = f64::INFINITY;
        for (&m, &q) in self.a_lim.iter().zip(qd) {
            if q != 0.0 {
                b = b.min((1.0 - PATH_SHARE) * m / libm::fabs(q));
            }
        }
        b
    }
    /// The plan's ratio at nominal time `p` (1 without a plan or past its end).
    fn planned(&self, p: f64) -> f64 {
        if self.profile.is_empty() {
            return 1.0;
        }
        let x = p / self.profile_dt;
        let i = libm::floor(x).max(0.0) as usize;
        match (self.profile.get(i), self.profile.get(i + 1)) {
            (Some(a), Some(b)) => a + (x - i as f64).clamp(0.0, 1.0) * (b - a),
            (Some(a), None) => *a,
            _ => self.profile.last().copied().unwrap_or(1.0),
        }
    }
    /// Largest `r` the velocity limits allow, `r0` the ratio `yd` was computed with.
    fn velocity_cap(&self, cx: &Context<'_>, r0: f64) -> f64 {
        let mut hi: f64 = 1.0;
        let ydd = cx.ydd.iter().copied().chain(core::iter::repeat(0.0));
        for ((&v, &yd), a) in self.v_lim.iter().zip(cx.yd).zip(ydd) {
            let (qd, qdd) = (yd / r0, a / (r0 * r0));
            // the velocity at the end of the step, extrapolated over its nominal advance
            let q = libm::fabs(qd).max(libm::fabs(qd + qdd * r0 * self.dt));
            if q > 0.0 {
                hi = hi.min(v / q);
            }
        }
        hi
    }
    /// The largest relative excess `|c r − b|/a − 1` over the DOFs at ratio `r`.
    fn excess(&self, cx: &Context<'_>, r0: f64, r: f64) -> f64 {
        let mut worst = f64::NEG_INFINITY;
        for ((&a, &yd), &ydd) in self.a_lim.iter().zip(cx.yd).zip(cx.ydd) {
            let a = a * STEP_MARGIN;
            let (c, b) = self.linear(yd, ydd, (r0, r));
            worst = worst.max(libm::fabs(c * r - b) / a - 1.0);
        }
        worst
    }
    /// `ÿ = q̈ r² + q̇ (r − r0)/dt ≈ c r − b` for one DOF near `r ≈ rq`: `c = q̈ rq + q̇/dt`,
    /// `b = q̇ r0/dt`.
    fn linear(&self, yd: f64, ydd: f64, (r0, rq): (f64, f64)) -> (f64, f64) {
        let (qd, qdd) = (yd / r0, ydd / (r0 * r0));
        (qdd * rq + qd / self.dt, qd * r0 / self.dt)
    }
    /// The ratio for the next step: [`Limits::choose_near`] linearised at `r0`, then again
    /// at its answer (a fixed-point step on the quadratic in `r`).
    fn choose(&self, cx: &Context<'_>, r0: f64) -> f64 {
        let r1 = self.choose_near(cx, r0, r0);
        self.choose_near(cx, r0, r1)
    }
    /// The ratio for the next step with the accelerations linearised at `rq`.
    fn choose_near(&self, cx: &Context<'_>, r0: f64, rq: f64) -> f64 {
        let hi_v = self.velocity_cap(cx, r0).max(MIN_RATIO);
        let (mut lo, mut hi, mut cap) = (MIN_RATIO, hi_v, self.planned(self.p));
        for ((&a, &yd), &ydd) in self.a_lim.iter().zip(cx.yd).zip(cx.ydd) {
            let a = a * STEP_MARGIN;
            let (c, b) = self.linear(yd, ydd, (r0, rq));
            if c != 0.0 {
                let (x, y) = ((b - a) / c, (b + a) / c);
                lo = lo.max(x.min(y));
                hi = hi.min(x.max(y));
            } else if libm::fabs(b) > a {
                hi = f64::NEG_INFINITY;
            }
            let qdd = libm::fabs(ydd / (r0 * r0));
            if qdd > 0.0 {
                cap = cap.min(libm::sqrt(PATH_SHARE * a / qdd));
            }
        }
        if lo <= hi {
            return hi.min(lo.max(cap)).clamp(MIN_RATIO, 1.0);
        }
        // infeasible: keep the velocities, minimise the worst acceleration excess (a
        // maximum of |linear| functions: convex, so a ternary search finds it)
        let (mut a, mut b) = (MIN_RATIO, hi_v);
        for _ in 0..60 {
            let m1 = a + (b - a) / 3.0;
            let m2 = b - (b - a) / 3.0;
            if self.excess(cx, r0, m1) <= self.excess(cx, r0, m2) {
                b = m2;
            } else {
                a = m1;
            }
        }
        (0.5 * (a + b)).clamp(MIN_RATIO, 1.0)
    }
}

impl Limits {
    /// The applied limits: the given ones raised to the rate resolution of DOFs of magnitude
    /// `scale` (one a DOF) stepped with `dt` (eq. 11.4).
    fn floor_limits(&mut self, scale: &[f64], dt: f64) {
        let floor = |given: &[f64], per: f64| -> Vec<f64> {
            given
                .iter()
                .zip(scale)
                .map(|(&m, &y)| m.max(RESOLUTION * y / per))
                .collect()
        };
        self.v_lim = floor(&self.max_velocity, dt);
        self.a_lim = floor(&self.max_acceleration, dt * dt);
    }

    /// Makes the plan of a limited run from the unlimited rollout `free` (every `dt`, nominal
    /// duration `nominal`, DOF magnitudes `scale`) and starts at the planned ratio; returns it
    /// and the time the path needs at `ṙ = 0` ([`time_needed`]). An error when that does not
    /// fit in `max_rows` samples.
    fn arm(
        &mut self,
        free: &Trajectory,
        (dt, nominal, max_rows): (f64, f64, usize),
        scale: &[f64],
    ) -> Result<(f64, f64)> {
        let d = free.dims();
        self.floor_limits(scale, dt);
        let (fyd, fydd) = (
            free.yd.as_deref().unwrap_or_default(),
            free.ydd.as_deref().unwrap_or_default(),
        );
        let need = time_needed(self, fyd, fydd, d, dt);
        if need.is_nan() || need / dt >= (max_rows / 2) as f64 {
            return Err(too_low(self, nominal));
        }
        self.reset();
        self.dt = dt;
        self.plan(free)?;
        self.end = nominal;
        let r0 = self.planned(0.0).clamp(MIN_RATIO, 1.0);
        (self.r, self.started) = (r0, true);
        Ok((r0, need))
    }
}

impl CouplingTerm for Limits {
    fn coupling(&mut self, cx: &Context<'_>, _ct: &mut [f64]) -> f64 {
        let finite = cx.yd.iter().chain(cx.ydd).all(|v| v.is_finite());
        if !finite || (self.max_velocity.is_empty() && self.max_acceleration.is_empty()) {
            return 0.0;
        }
        if !self.started {
            // the state came at nominal speed: the largest r whose velocity and path
            // acceleration (at ṙ = 0) fit
            self.started = true;
            let mut r = self.velocity_cap(cx, 1.0);
            for (&a, &ydd) in self.a_lim.iter().zip(cx.ydd) {
                let q = libm::fabs(ydd);
                if q > 0.0 {
                    r = r.min(libm::sqrt(a / q));
                }
            }
            self.r = r.min(self.planned(self.p)).clamp(MIN_RATIO, 1.0);
            return 0.0;
        }
        self.r = self.choose(cx, self.r);
        0.0
    }
    fn tau_factor(&self, _cx: &Context<'_>) -> f64 {
        1.0 / self.r
    }
    fn advance(&mut self, _cx: &Context<'_>, dt: f64) {
        if dt.is_finite() && dt > 0.0 {
            self.dt = dt;
            self.p += self.r * dt;
        }
    }
}

/// A rollout under [`Limits`]: the trajectory on the time grid `0, dt, …` and, per sample,
/// the nominal time `p` it has reached (where the unlimited rollout is at that point).
#[derive(Debug, Clone, PartialEq)]
pub struct LimitedRollout {
    /// Positions, velocities and accelerations (the accelerations by central differences
    /// of the velocities: the state's `ÿ` leaves out `q̇ ṙ`).
    pub trajectory: Trajectory,
    /// Nominal time `p` per sample, s.
    pub nominal_time: Vec<f64>,
}

impl<C: CanonicalSystem, B: Basis> Dmp<C, B> {
    /// The state at the start of a movement under velocity and acceleration limits
    /// (docs/MODEL.md §11), for stepping: runs the unlimited movement once (`o`, nominal
    /// duration `o.duration`, default as [`Dmp::rollout`], step `o.dt`), makes the plan of
    /// [`Limits::plan`] from it and starts at the planned speed ratio. Then
    /// `step_coupled(&mut st, dt, &mut [&mut limits, …])` with the same `dt` advances it
    /// allocation-free, exactly as [`Dmp::rollout_limited`] does, until
    /// [`Limits::finished`]. An error when the limits are so low that the movement cannot
    /// finish within a rollout's sample limit.
    pub fn start_limited(&self, o: &RolloutOptions, limits: &mut Limits) -> Result<State> {
        Ok(self.limited_setup(o, limits)?.0)
    }

    /// [`Dmp::start_limited`] with the step, the nominal duration and the time the path
    /// needs at `ṙ = 0`, s.
    fn limited_setup(
        &self,
        o: &RolloutOptions,
        limits: &mut Limits,
    ) -> Result<(State, f64, f64, f64)> {
        let d = self.dims();
        check_limits("max velocity (one per DOF)", &limits.max_velocity, d)?;
        check_limits(
            "max acceleration (one per DOF)",
            &limits.max_acceleration,
            d,
        )?;
        let mut st = self.start();
        self.start_at(&mut st, o)?;
        let dt = positive("dt", o.dt.unwrap_or(self.dt))?;
        let nominal = match o.duration {
            Some(v) => positive("duration", v)?,
            None => self.canonical.default_duration(st.tau),
        };
        let max_rows = MAX_ROLLOUT_VALUES / d.max(1);
        // the time the path needs at ṙ = 0: ∫ max(1, |q̇_j|/v_j, √(|q̈_j|/a_j)) dp over
        // the unlimited rollout (exact for the velocities, an estimate for the accelerations)
        let free = self.rollout(&RolloutOptions {
            duration: Some(nominal),
            dt: Some(dt),
            ..o.clone()
        })?;
        let mut scale = alloc::vec![0.0_f64; d];
        for row in free.y.chunks_exact(d.max(1)) {
            for (m, &v) in scale.iter_mut().zip(row) {
                *m = m.max(libm::fabs(v));
            }
        }
        let (r0, need) = limits.arm(&free, (dt, nominal, max_rows), &scale)?;
        // a start in motion starts at the planned speed ratio: ẏ = q̇ r, ÿ = q̈ r²
        st.yd.iter_mut().for_each(|v| *v *= r0);
        st.ydd.iter_mut().for_each(|v| *v *= r0 * r0);
        Ok((st, dt, nominal, need))
    }

    /// Rollout under velocity and acceleration limits (docs/MODEL.md §11) and any other
    /// coupling terms: runs until the nominal time reaches `o.duration` (default: as
    /// [`Dmp::rollout`]), however long that takes in real time. An error when the limits are
    /// so low that the movement cannot finish within a rollout's sample limit.
    pub fn rollout_limited(
        &self,
        o: &RolloutOptions,
        limits: &mut Limits,
        others: &mut [&mut dyn CouplingTerm],
    ) -> Result<LimitedRollout> {
        let d = self.dims();
        let (mut st, dt, nominal, need) = self.limited_setup(o, limits)?;
        let max_rows = MAX_ROLLOUT_VALUES / d.max(1);
        let (mut t, mut y, mut yd, mut p) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut now = 0.0;
        let mut k = 0usize;
        loop {
            t.push(k as f64 * dt);
            y.extend_from_slice(&st.y);
            yd.extend_from_slice(&st.yd);
            p.push(now);
            if now >= nominal - 1e-9 * dt {
                break;
            }
            if k + 2 >= max_rows || (k as f64) > 10.0 * need / dt + 1000.0 {
                return Err(Error::param(
                    "max velocity or acceleration",
                    limits.r,
                    "too low: the movement cannot finish within a rollout's sample limit \
                     (value: the speed ratio reached)",
                ));
            }
            {
                let mut terms: Vec<&mut dyn CouplingTerm> = Vec::with_capacity(others.len() + 1);
                terms.push(&mut *limits);
                for o in others.iter_mut() {
                    terms.push(&mut **o);
                }
                self.step_coupled(&mut st, dt, &mut terms)?;
            }
            now = limits.p;
            k += 1;
        }
        let ydd = differences(&yd, d, dt);
        let trajectory = Trajectory {
            names: self.names.clone(),
            t,
            y,
            yd: Some(yd),
            ydd: Some(ydd),
        };
        Ok(LimitedRollout {
            trajectory: crate::trajectory::finite(trajectory, "limited rollout")?,
            nominal_time: p,
        })
    }
}

/// Central differences of `v` (rows of `d` values, step `dt`), one-sided at the ends.
pub(crate) fn differences(v: &[f64], d: usize, dt: f64) -> Vec<f64> {
    let rows = v.len().checked_div(d).unwrap_or(0);
    let at = |k: usize, j: usize| v.get(k * d + j).copied().unwrap_or(0.0);
    let mut out = Vec::with_capacity(v.len());
    for k in 0..rows {
        let (a, b) = (k.saturating_sub(1), (k + 1).min(rows.saturating_sub(1)));
        let h = (b - a) as f64 * dt;
        for j in 0..d {
            out.push(if h > 0.0 {
                (at(b, j) - at(a, j)) / h
            } else {
                0.0
            });
        }
    }
    out
}

impl crate::model::Model {
    /// [`Dmp::rollout_limited`] for any kind but the local frame (which takes no coupling).
    pub fn rollout_limited(
        &self,
        o: &RolloutOptions,
        limits: &mut Limits,
    ) -> Result<LimitedRollout> {
        use crate::model::Model;
        match self {
            Model::Discrete(d) => d.rollout_limited(o, limits, &mut []),
            Model::Rhythmic(d) => d.rollout_limited(o, limits, &mut []),
            Model::SecondOrder(d) => d.rollout_limited(o, limits, &mut []),
            Model::Hopf(d) => d.rollout_limited(o, limits, &mut []),
            Model::Fourier(d) => d.rollout_limited(o, limits, &mut []),
            Model::LocalFrame(_) => Err(Error::Model(
                "velocity and acceleration limits need a model in world coordinates, not a \
                 local frame"
                    .into(),
            )),
        }
    }
}

/// The time the path needs at `ṙ = 0`, s: `∫ max(1, |q̇_j|/v_j, √(|q̈_j|/a_j)) dp` over the
/// unlimited rates `yd`, `ydd` (`d` per sample, every `dt`; exact for the velocities, an
/// estimate for the accelerations).
fn time_needed(limits: &Limits, yd: &[f64], ydd: &[f64], d: usize, dt: f64) -> f64 {
    let mut need = 0.0;
    for (v, a) in yd.chunks_exact(d.max(1)).zip(ydd.chunks_exact(d.max(1))) {
        let mut s: f64 = 1.0;
        for (j, (&qd, &qdd)) in v.iter().zip(a).enumerate() {
            if let Some(m) = limits.v_lim.get(j) {
                s = s.max(libm::fabs(qd) / m);
            }
            if let Some(m) = limits.a_lim.get(j) {
                s = s.max(libm::sqrt(libm::fabs(qdd) / m));
            }
        }
        need += s * dt;
    }
    need
}

/// The error for limits too low to finish within a rollout's sample limit.
fn too_low(limits: &Limits, nominal: f64) -> Error {
    let (name, value) = match (limits.max_velocity.first(), limits.max_acceleration.first()) {
        (Some(v), _) => ("max velocity", *v),
        (None, Some(a)) => ("max acceleration", *a),
        (None, None) => ("duration", nominal),
    };
    Error::param(
        name,
        value,
        "too low: the movement cannot finish within a rollout's sample limit",
    )
}

/// A pose's [`Limits`] seen through six DOFs: the position's velocity and acceleration
/// (DOFs 0–2) and the angular velocity `ω` and acceleration `ω̇` in the fixed frame (DOFs
/// 3–5), filled from the pose state before each step.
struct PoseLimiter<'a> {
    limits: &'a mut Limits,
    y: [f64; 6],
    yd: [f64; 6],
    ydd: [f64; 6],
}

impl PoseLimiter<'_> {
    fn read(&mut self, st: &PoseState) {
        let rows = [
            (
                &mut self.y,
                st.position(),
                st.orientation.to_rotation_vector(),
            ),
            (&mut self.yd, st.velocity(), st.angular_velocity),
            (&mut self.ydd, st.acceleration(), st.angular_acceleration),
        ];
        for (out, lin, ang) in rows {
            for (o, v) in out.iter_mut().zip(lin.iter().chain(&ang)) {
                *o = *v;
            }
        }
    }
}

/// The step's context with the six limited rates in place of the position's.
fn six<'c>(cx: &Context<'_>, (y, yd, ydd): (&'c [f64], &'c [f64], &'c [f64])) -> Context<'c> {
    Context {
        t: cx.t,
        tau: cx.tau,
        phase: cx.phase,
        y,
        yd,
        ydd,
        goal: y,
    }
}

impl CouplingTerm for PoseLimiter<'_> {
    fn coupling(&mut self, cx: &Context<'_>, _ct: &mut [f64]) -> f64 {
        let PoseLimiter { limits, y, yd, ydd } = self;
        limits.coupling(&six(cx, (&y[..], &yd[..], &ydd[..])), &mut [])
    }
    fn tau_factor(&self, cx: &Context<'_>) -> f64 {
        self.limits
            .tau_factor(&six(cx, (&self.y, &self.yd, &self.ydd)))
    }
    fn advance(&mut self, cx: &Context<'_>, dt: f64) {
        let PoseLimiter { limits, y, yd, ydd } = self;
        limits.advance(&six(cx, (&y[..], &yd[..], &ydd[..])), dt);
    }
}

/// A pose rollout under [`Limits`] ([`PoseDmp::rollout_limited`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LimitedPoseRollout {
    /// The pose trajectory on the time grid `0, dt, …` (linear and angular accelerations by
    /// central differences of the velocities, as in [`LimitedRollout`]).
    pub trajectory: PoseTrajectory,
    /// Nominal time `p` per sample, s.
    pub nominal_time: Vec<f64>,
}

impl<C: CanonicalSystem, B: Basis> PoseDmp<C, B> {
    /// Rollout under velocity and acceleration limits (docs/MODEL.md §11) on one phase for
    /// position and orientation, with other coupling terms on the position: `limits` has six
    /// DOFs, the linear velocity / acceleration per axis (m/s, m/s²) and the angular velocity
    /// / acceleration `ω`, `ω̇` per axis of the fixed frame (rad/s, rad/s²). The orientation
    /// follows its unlimited path on the sphere, only later, like the position. Runs until
    /// the nominal time reaches `o.duration` (default: as [`PoseDmp::rollout`]).
    pub fn rollout_limited(
        &self,
        o: &PoseRolloutOptions,
        limits: &mut Limits,
        others: &mut [&mut dyn CouplingTerm],
    ) -> Result<LimitedPoseRollout> {
        check_limits(
            "max velocity (vx, vy, vz, wx, wy, wz)",
            &limits.max_velocity,
            6,
        )?;
        check_limits(
            "max acceleration (ax, ay, az, wx_d, wy_d, wz_d)",
            &limits.max_acceleration,
            6,
        )?;
        let mut st = self.start();
        self.start_at(&mut st, o)?;
        let dt = positive("dt", o.dt.unwrap_or(self.dmp().dt()))?;
        let nominal = match o.duration {
            Some(v) => positive("duration", v)?,
            None => self.dmp().canonical().default_duration(st.state.tau),
        };
        let free = self.rollout(&PoseRolloutOptions {
            duration: Some(nominal),
            dt: Some(dt),
            ..o.clone()
        })?;
        let p = free.len();
        let mut six = Trajectory {
            names: ["x", "y", "z", "wx", "wy", "wz"].map(Into::into).to_vec(),
            t: free.t.clone(),
            y: Vec::with_capacity(6 * p),
            yd: Some(Vec::with_capacity(6 * p)),
            ydd: Some(Vec::with_capacity(6 * p)),
        };
        for k in 0..p {
            let rows = |v: &[f64]| v.get(3 * k..3 * k + 3).unwrap_or(&[]).to_vec();
            six.y.extend(rows(&free.position));
            six.y.extend(free.quaternion(k).to_rotation_vector());
            if let (Some(yd), Some(ydd)) = (six.yd.as_mut(), six.ydd.as_mut()) {
                yd.extend(rows(&free.velocity));
                yd.extend(rows(&free.angular_velocity));
                ydd.extend(rows(&free.acceleration));
                ydd.extend(rows(&free.angular_acceleration));
            }
        }
        if six.y.len() != 6 * p {
            return Err(Error::Data(
                "the unlimited pose rollout is incomplete".into(),
            ));
        }
        let max_rows = MAX_ROLLOUT_VALUES / 20;
        // the magnitudes: the largest |position| per axis, and π for the orientation (a unit
        // quaternion's rounding, whatever the angle)
        let pi = core::f64::consts::PI;
        let mut scale = [0.0, 0.0, 0.0, pi, pi, pi];
        for row in free.position.chunks_exact(3) {
            for (m, &v) in scale.iter_mut().zip(row) {
                *m = m.max(libm::fabs(v));
            }
        }
        let (r0, need) = limits.arm(&six, (dt, nominal, max_rows), &scale)?;
        st.state.yd.iter_mut().for_each(|v| *v *= r0);
        st.state.ydd.iter_mut().for_each(|v| *v *= r0 * r0);
        self.refresh_outputs(&mut st);
        let integrator = o.integrator.unwrap_or(self.dmp().integrator());
        let mut out = PoseTrajectory {
            names: self.position_names().to_vec(),
            ..Default::default()
        };
        let mut nominal_time = Vec::new();
        let mut limiter = PoseLimiter {
            limits,
            y: [0.0; 6],
            yd: [0.0; 6],
            ydd: [0.0; 6],
        };
        let mut now = 0.0;
        let mut k = 0usize;
        loop {
            out.t.push(k as f64 * dt);
            out.position.extend_from_slice(st.position());
            out.velocity.extend_from_slice(st.velocity());
            out.orientation
                .extend_from_slice(&st.orientation.to_array());
            out.angular_velocity.extend_from_slice(&st.angular_velocity);
            nominal_time.push(now);
            if now >= nominal - 1e-9 * dt {
                break;
            }
            if k + 2 >= max_rows || (k as f64) > 10.0 * need / dt + 1000.0 {
                return Err(Error::param(
                    "max velocity or acceleration",
                    limiter.limits.r,
                    "too low: the movement cannot finish within a rollout's sample limit \
                     (value: the speed ratio reached)",
                ));
            }
            limiter.read(&st);
            {
                let mut terms: Vec<&mut dyn CouplingTerm> = Vec::with_capacity(others.len() + 1);
                terms.push(&mut limiter);
                for o in others.iter_mut() {
                    terms.push(&mut **o);
                }
                self.step_coupled_with(&mut st, dt, &mut terms, integrator)?;
            }
            now = limiter.limits.p;
            k += 1;
        }
        out.acceleration = differences(&out.velocity, 3, dt);
        out.angular_acceleration = differences(&out.angular_velocity, 3, dt);
        Ok(LimitedPoseRollout {
            trajectory: crate::trajectory::finite(out, "limited pose rollout")?,
            nominal_time,
        })
    }
}

impl crate::model::PoseModel {
    /// [`PoseDmp::rollout_limited`] of either kind, with other coupling terms on the position.
    pub fn rollout_limited(
        &self,
        o: &PoseRolloutOptions,
        limits: &mut Limits,
        others: &mut [&mut dyn CouplingTerm],
    ) -> Result<LimitedPoseRollout> {
        match self {
            crate::model::PoseModel::Discrete(p) => p.rollout_limited(o, limits, others),
            crate::model::PoseModel::Rhythmic(p) => p.rollout_limited(o, limits, others),
        }
    }
}
