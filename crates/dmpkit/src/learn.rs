//! Learning from demonstrations (docs/MODEL.md §4, eqs. 2.12–2.14): high-level parameters, the
//! forcing-term target, batch locally weighted regression with per-kernel confidence
//! intervals, and incremental recursive least squares with forgetting.
// No indexing that could panic on user data (unit tests may index); the hot loops that
// index say beside their `allow` why every index is in bounds.
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

use alloc::borrow::Cow;
use alloc::string::String;
use alloc::vec;
use alloc::vec::Vec;
use core::f64::consts::TAU as TWO_PI;

use crate::canonical::{
    CanonicalSystem, ExponentialDecay, HopfOscillator, PhaseOscillator, SecondOrderDecay,
};
use crate::dmp::{
    DiscreteDmp, Dmp, ForcingScale, FourierDmp, HopfDmp, RhythmicDmp, SecondOrderDmp,
};
use crate::error::{positive, Error, Result};
use crate::integrate::Integrator;
use crate::kernels::{Basis, FourierBasis, GaussianBasis, VonMisesBasis};
use crate::trajectory::Trajectory;
use crate::transformation::Transformation;

pub use crate::lwr::FitStats;
use crate::lwr::{regress, Workspace};
pub use crate::target::REST_SPEED;
use crate::target::{Prepared, TILE};

/// Settings of learning. The defaults were chosen by the measured reproduction error of
/// position, velocity and acceleration (`bench/fit_quality.py`, BENCHMARKS.md): 20 kernels,
/// `α_z = 25`, `β_z = α_z/4`, `α_x = 3` ([`DEFAULT_ALPHA_X`]), kernels whose neighbours
/// reach [`DEFAULT_OVERLAP`] (discrete) or [`DEFAULT_RHYTHMIC_OVERLAP`] (rhythmic) at each
/// other's centre, global least squares with a relative ridge of [`DEFAULT_RIDGE`], the
/// exponential integrator at `dt = 0.001 s`, no trimming. [`LearnOptions::paper`] gives the
/// paper's setting (LWR of eq. 2.14, Schaal's kernel widths, `α_x = α_z/3`, Euler).
#[derive(Debug, Clone, PartialEq)]
pub struct LearnOptions {
    /// Kernels per DOF `N`.
    pub n_basis: usize,
    /// `α_z`.
    pub alpha_z: f64,
    /// `β_z`; `None` = `α_z / 4` (critical damping).
    pub beta_z: Option<f64>,
    /// `α_x` (discrete with the exponential decay, eq. 2.2); `None` = [`DEFAULT_ALPHA_X`].
    pub alpha_x: Option<f64>,
    /// `α_v` (discrete with the second-order canonical system, eqs. 2.16–2.17; `β_v =
    /// α_v/4`); `None` = `α_z`.
    pub alpha_v: Option<f64>,
    /// Kernel width as the activation of each kernel at its neighbour's centre, in
    /// `(0, 1)`: `h_i = −ln(overlap) / Δc_i²` (Gaussian, eq. 2.4) or
    /// `h = ln(overlap) / (cos Δc − 1)` (von Mises, eq. 2.7). `None` = [`DEFAULT_OVERLAP`]
    /// (discrete) or [`DEFAULT_RHYTHMIC_OVERLAP`] (rhythmic);
    /// [`crate::kernels::DCP_OVERLAP`] is Schaal's `dcp.m`.
    pub overlap: Option<f64>,
    /// Integration step, s; demonstrations are resampled to it.
    pub dt: f64,
    /// Integrator the model will run with (the phase used in learning follows it).
    pub integrator: Integrator,
    /// Discrete only: detect onset and end at 2 % of peak speed and use
    /// `τ = 1.05 ×` the trimmed duration (docs/MODEL.md §4).
    pub trim: bool,
    /// How the weights are fitted to `f_target` (default: least squares, [`DEFAULT_RIDGE`]).
    pub regression: Regression,
    /// Rhythmic only: the period, s, when it is known (skips the Fourier analysis).
    pub period: Option<f64>,
    /// Forcing-term scaling; `None` = `(g − y0)` (discrete, eq. 2.3) or `r` (rhythmic).
    /// Discrete DMPs may use eq. 2.18 or 2.19 (start = goal); rhythmic ones only `Amplitude`.
    pub scaling: Option<ForcingScale>,
    /// LWR only: also compute the per-kernel statistics ([`Dmp::fit_stats`]); about a
    /// third of the fit's time. Default `true`.
    pub stats: bool,
    /// Discrete, `n_basis ≥ 2`: end the basis with a rest kernel one kernel spacing after
    /// `τ` whose weight stays 0 ([`Dmp::rest_kernel`]): after the movement the forcing term
    /// returns to 0 within about one spacing, so the DMP settles at its goal. Default
    /// `true`; [`LearnOptions::paper`] has none.
    pub rest_kernel: bool,
}

/// `α_x` of eq. 2.2 by default: the phase falls to `e^{−3} ≈ 0.05` at `t = τ`. With the
/// paper's `α_z/3` (`x(τ) ≈ 2.4·10⁻⁴`) the kernels, equally spaced in time, are so
/// unequal in `x` that 10 kernels reproduce a minimum-jerk reach's acceleration 10× worse.
pub const DEFAULT_ALPHA_X: f64 = 3.0;
/// Kernel overlap of discrete DMPs by default (see [`LearnOptions::overlap`]).
pub const DEFAULT_OVERLAP: f64 = 0.5;
/// Kernel overlap of rhythmic DMPs by default (see [`LearnOptions::overlap`]).
pub const DEFAULT_RHYTHMIC_OVERLAP: f64 = 0.7;
/// Relative ridge of the default least-squares fit (see [`Regression::LeastSquares`]).
pub const DEFAULT_RIDGE: f64 = 1e-9;

/// Fitting method for the weights.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Regression {
    /// Locally weighted regression, one scalar fit per kernel (eq. 2.14) — the paper's
    /// method; gives per-kernel confidence intervals ([`FitStats`]). Its result is a kernel
    /// smoother, whose bias shrinks with the kernel spacing squared.
    Lwr,
    /// Global least squares on the normalized kernels exactly as the forcing term uses
    /// them (2.3/2.6), with a ridge `ridge × mean(diag)` added to the normal matrix.
    /// Smaller reproduction error for the same N; at most 2000 kernels.
    LeastSquares {
        /// Relative ridge (e.g. `1e-9`).
        ridge: f64,
    },
}

impl Default for Regression {
    fn default() -> Self {
        Regression::LeastSquares {
            ridge: DEFAULT_RIDGE,
        }
    }
}

impl Default for LearnOptions {
    fn default() -> Self {
        LearnOptions {
            n_basis: 20,
            alpha_z: 25.0,
            beta_z: None,
            alpha_x: None,
            alpha_v: None,
            overlap: None,
            dt: 0.001,
            integrator: Integrator::Exponential,
            trim: false,
            regression: Regression::default(),
            period: None,
            scaling: None,
            stats: true,
            rest_kernel: true,
        }
    }
}

impl LearnOptions {
    /// Default options with `n` kernels.
    pub fn with_basis(n: usize) -> Self {
        LearnOptions {
            n_basis: n,
            ..Self::default()
        }
    }

    /// The paper's setting for a discrete DMP: LWR (eq. 2.14) with per-kernel statistics,
    /// the kernel widths of Schaal's `dcp.m` ([`crate::kernels::DCP_OVERLAP`]),
    /// `α_x = α_z/3`, Euler at `dt = 0.001 s`, 20 kernels, no rest kernel.
    /// [`LearnOptions::paper_rhythmic`] is the rhythmic one.
    pub fn paper() -> Self {
        LearnOptions {
            alpha_x: Some(25.0 / 3.0),
            overlap: Some(crate::kernels::DCP_OVERLAP),
            integrator: Integrator::Euler,
            regression: Regression::Lwr,
            rest_kernel: false,
            ..Self::default()
        }
    }

    /// Refuses the options that do not apply to a discrete DMP (`second_order`: with the
    /// canonical system of eqs. 2.16–2.17).
    pub(crate) fn check_discrete(&self, second_order: bool) -> Result<()> {
        let na = |option, reason| Err(Error::NotApplicable { option, reason });
        if self.period.is_some() {
            return na("period", "applies to rhythmic DMPs");
        }
        if second_order && self.alpha_x.is_some() {
            return na(
                "alpha_x",
                "the second-order canonical system (eqs. 2.16–2.17) takes alpha_v",
            );
        }
        if !second_order && self.alpha_v.is_some() {
            return na(
                "alpha_v",
                "applies to the second-order canonical system (eqs. 2.16–2.17); the \
                 exponential decay takes alpha_x",
            );
        }
        Ok(())
    }

    /// Refuses the options that do not apply to a rhythmic DMP (`rest_kernel`, whose
    /// default is on, is a discrete option that periodic bases have no use for).
    pub(crate) fn check_rhythmic(&self) -> Result<()> {
        let na = |option, reason| Err(Error::NotApplicable { option, reason });
        if self.trim {
            return na(
                "trim",
                "applies to discrete DMPs (a rhythm has no onset or end)",
            );
        }
        if self.alpha_x.is_some() || self.alpha_v.is_some() {
            return na(
                "alpha_x",
                "applies to discrete DMPs (the rhythmic phase runs at 1/τ, eq. 2.5)",
            );
        }
        Ok(())
    }

    /// How many rest kernels a discrete basis gets (one, when asked for and there are at
    /// least two kernels).
    pub(crate) fn rest_kernels(&self) -> usize {
        usize::from(self.rest_kernel && self.n_basis >= 2)
    }

    /// The paper's setting for a rhythmic DMP: [`LearnOptions::paper`] without `α_x`
    /// (the phase oscillator has no decay rate).
    pub fn paper_rhythmic() -> Self {
        LearnOptions {
            alpha_x: None,
            ..Self::paper()
        }
    }

    /// The kernel overlap, checked: the option or the kind's default.
    pub(crate) fn overlap_or(&self, default: f64) -> Result<f64> {
        let o = self.overlap.unwrap_or(default);
        if o.is_finite() && o > 0.0 && o < 1.0 {
            Ok(o)
        } else {
            Err(Error::param(
                "overlap",
                o,
                "must be in (0, 1): the activation of a kernel at its neighbour's centre",
            ))
        }
    }
    fn transformation(&self) -> Result<Transformation> {
        let alpha_z = positive("alpha_z", self.alpha_z)?;
        let beta_z = positive("beta_z", self.beta_z.unwrap_or(alpha_z / 4.0))?;
        Ok(Transformation { alpha_z, beta_z })
    }
}

/// The demonstration on the grid of step `dt`: itself when it already is (validated, not
/// copied), else resampled.
fn uniform(demo: &Trajectory, dt: f64) -> Result<Cow<'_, Trajectory>> {
    demo.validate()?;
    Ok(if demo.is_uniform(dt) {
        Cow::Borrowed(demo)
    } else {
        Cow::Owned(demo.resample(dt)?)
    })
}

/// [`uniform`], with velocities and accelerations.
pub(crate) fn differentiated(demo: &Trajectory, dt: f64) -> Result<Trajectory> {
    let mut u = uniform(demo, dt)?.into_owned();
    u.differentiate(dt);
    Ok(u)
}

/// A demonstration as discrete learning receives it: a trajectory, or borrowed arrays.
#[derive(Debug, Clone, Copy)]
enum Demo<'a> {
    Trajectory(&'a Trajectory),
    /// DOF names, times (P) and positions (P × D, row-major).
    Arrays(&'a [String], &'a [f64], &'a [f64]),
}

impl<'a> Demo<'a> {
    fn names(&self) -> &'a [String] {
        match *self {
            Demo::Trajectory(t) => &t.names,
            Demo::Arrays(names, _, _) => names,
        }
    }
}

/// Positions, velocities and accelerations (both empty: derived from the positions where
/// needed) of `demo` on the grid of step `dt`, and its `τ`: borrowed when the demonstration
/// already is on the grid (and not trimmed, and without given derivatives).
fn on_grid<'a>(demo: &Demo<'a>, dt: f64, trim: bool) -> Result<([Cow<'a, [f64]>; 3], f64)> {
    let mut u: Cow<'a, Trajectory> = match *demo {
        Demo::Arrays(names, t, y) => {
            crate::trajectory::validate_parts(names, t, y, (None, None))?;
            let tau = t.last().zip(t.first()).map_or(0.0, |(b, a)| b - a);
            if !trim && crate::trajectory::uniform_times(t, dt) {
                let none = Cow::Borrowed(&[][..]);
                return Ok(([Cow::Borrowed(y), none.clone(), none], tau));
            }
            let owned = Trajectory {
                names: names.to_vec(),
                t: t.to_vec(),
                y: y.to_vec(),
                yd: None,
                ydd: None,
            };
            Cow::Owned(match owned.is_uniform(dt) {
                true => owned,
                false => owned.resample(dt)?,
            })
        }
        // on the grid without derivatives: borrowed, differentiated where needed
        Demo::Trajectory(t) => uniform(t, dt)?,
    };
    if trim || u.yd.is_some() || u.ydd.is_some() {
        u.to_mut().differentiate(dt);
    }
    let mut tau = u.duration();
    if trim {
        let (cut, t) = u.trim(0.02)?;
        u = Cow::Owned(cut);
        tau = t;
    }
    let cows = match u {
        Cow::Borrowed(t) => [
            Cow::Borrowed(&t.y[..]),
            Cow::Borrowed(&[][..]),
            Cow::Borrowed(&[][..]),
        ],
        Cow::Owned(t) => [
            t.y.into(),
            t.yd.unwrap_or_default().into(),
            t.ydd.unwrap_or_default().into(),
        ],
    };
    Ok((cows, tau))
}

/// [`check_dims`] of the demonstrations as learning receives them.
fn check_demo_dims(demos: &[Demo<'_>]) -> Result<usize> {
    let first = demos
        .first()
        .ok_or_else(|| Error::Data("no demonstration given".into()))?;
    let d = first.names().len();
    for (i, demo) in demos.iter().enumerate() {
        if demo.names().len() != d {
            return Err(Error::demo(
                i,
                alloc::format!("has {} DOFs, the first has {d}", demo.names().len()),
            ));
        }
    }
    Ok(d)
}

fn check_dims(demos: &[Trajectory]) -> Result<usize> {
    let first = demos
        .first()
        .ok_or_else(|| Error::Data("no demonstration given".into()))?;
    let d = first.dims();
    for (i, demo) in demos.iter().enumerate() {
        if demo.dims() != d {
            return Err(Error::demo(
                i,
                alloc::format!("has {} DOFs, the first has {d}", demo.dims()),
            ));
        }
    }
    Ok(d)
}

fn tagged<T>(i: usize, r: Result<T>) -> Result<T> {
    r.map_err(|e| match e {
        Error::Data(m) => Error::demo(i, m),
        other => other,
    })
}

/// The weights by the options' regression, in the buffers of `ws` (LWR).
#[allow(clippy::too_many_arguments)]
pub(crate) fn fit<C: CanonicalSystem, B: Basis>(
    canonical: &C,
    basis: &B,
    tr: &Transformation,
    o: &LearnOptions,
    dt: f64,
    demos: &[Prepared],
    d: usize,
    ws: &mut Workspace,
) -> Result<(Vec<f64>, Option<FitStats>)> {
    let rest = ws.rest;
    match o.regression {
        Regression::Lwr => {
            let (mut w, stats) = regress(
                canonical,
                basis,
                tr,
                o.integrator,
                dt,
                demos,
                d,
                o.stats,
                ws,
            )?;
            // the rest kernel's weights stay 0
            let n = basis.len();
            if rest > 0 && n > rest {
                for row in w.chunks_exact_mut(n) {
                    row.iter_mut().skip(n - rest).for_each(|v| *v = 0.0);
                }
            }
            Ok((w, stats))
        }
        Regression::LeastSquares { ridge } => Ok((
            crate::lsq::least_squares(
                canonical,
                basis,
                tr,
                o.integrator,
                dt,
                demos,
                (d, rest),
                ridge,
                &mut ws.design,
                core::mem::take(&mut ws.weights),
            )?,
            None,
        )),
    }
}

/// One step of the canonical system alone, exactly as [`Dmp::step`] takes it.
pub(crate) fn advance_phase<C: CanonicalSystem>(
    c: &C,
    s: [f64; 2],
    dt: f64,
    tau: f64,
    integrator: Integrator,
) -> [f64; 2] {
    crate::canonical::advance(c, s, dt / tau, integrator)
}

/// The learned model must be able to run at its own step. Euler is stable for the
/// transformation system when `dt ≤ 2τ/α_z` and `dt ≤ τ/β_z` (the second matters when
/// `β_z > α_z/4`, an underdamped spring), and for a decaying canonical system when
/// `dt·rate ≤ k τ` for each of its `rates` `(name, rate, k)`.
fn check_step(
    dt: f64,
    tr: &Transformation,
    demos: &[Prepared],
    rates: &[(&str, f64, f64)],
) -> Result<()> {
    for (i, p) in demos.iter().enumerate() {
        if dt * tr.alpha_z > 2.0 * p.tau {
            return Err(Error::demo(
                i,
                alloc::format!(
                    "dt = {} s is too large for τ = {:.4} s (stable integration needs dt ≤ 2τ/α_z = {:.4} s)",
                    crate::error::short(dt),
                    p.tau,
                    2.0 * p.tau / tr.alpha_z
                ),
            ));
        }
        for &(name, rate, k) in [("β_z", tr.beta_z, 1.0)].iter().chain(rates) {
            if dt * rate > k * p.tau {
                return Err(Error::demo(
                    i,
                    alloc::format!(
                        "dt = {} s is too large for τ = {:.4} s and {name} = {} (stable \
                         integration needs dt ≤ {k}τ/{name} = {:.4e} s)",
                        crate::error::short(dt),
                        p.tau,
                        crate::error::short(rate),
                        k * p.tau / rate
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Most weights `D × N` learning fits (LWR keeps about ten `D × N` arrays: 800 MB here).
pub const MAX_WEIGHTS: usize = 10_000_000;

/// Most entries `D × N²` of the normal matrices of [`Regression::LeastSquares`] (800 MB).
pub const MAX_NORMAL_VALUES: usize = 100_000_000;

/// Rejects DOF and kernel counts whose fit would allocate absurd amounts of memory.
fn check_size(d: usize, n: usize, r: &Regression) -> Result<()> {
    let weights = d as f64 * n as f64;
    if weights > MAX_WEIGHTS as f64 {
        return Err(Error::Data(alloc::format!(
            "{d} DOFs × {n} kernels = {weights:.3e} weights; at most {MAX_WEIGHTS} can be learned"
        )));
    }
    let normal = weights * n as f64;
    if matches!(r, Regression::LeastSquares { .. }) && normal > MAX_NORMAL_VALUES as f64 {
        return Err(Error::Data(alloc::format!(
            "least squares with {d} DOFs × {n}² kernels needs {normal:.3e} matrix entries \
             (at most {MAX_NORMAL_VALUES}); use fewer kernels or LWR"
        )));
    }
    Ok(())
}

/// Positions and the given derivatives of every prepared demonstration must be finite
/// (finite positions of 10³⁰⁰ have infinite finite differences); derivatives computed from
/// the positions are checked where they are used (`regress`, `lsq`).
fn check_finite(demos: &[Prepared<'_>], d: usize) -> Result<()> {
    for (i, p) in demos.iter().enumerate() {
        // borrowed positions are the demonstration's own, which `validate` checked
        let y: &[f64] = if matches!(p.y, Cow::Borrowed(_)) {
            &[]
        } else {
            &p.y
        };
        for (what, v) in [
            ("position", y),
            ("velocity", &p.yd),
            ("acceleration", &p.ydd),
        ] {
            if crate::simd::all_finite(v) {
                continue;
            }
            if let Some(k) = v.iter().position(|x| !x.is_finite()) {
                return Err(Error::demo(
                    i,
                    alloc::format!(
                        "{what} of DOF {} at sample {} (resampled and differentiated at \
                         dt) overflows double precision: the values are too large",
                        k % d.max(1) + 1,
                        k / d.max(1) + 1
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The fitted weights must be finite (the forcing target of eq. 2.12 can overflow).
fn check_weights(w: &[f64]) -> Result<()> {
    if crate::simd::all_finite(w) {
        return Ok(());
    }
    match w.iter().find(|v| !v.is_finite()) {
        Some(v) => Err(Error::Data(alloc::format!(
            "a fitted weight is {v}: the forcing term of the demonstration (eq. 2.12) \
             overflows double precision; scale the data down"
        ))),
        None => Ok(()),
    }
}

/// `(g − y0)/(|g − y0| + ε)` of eq. 2.18 on the demonstration itself (so the same goal
/// replays it exactly); `+1` when `g = y0`, where the run-time quotient is 0 and the
/// forcing term vanishes — use eq. 2.19 for closed movements.
pub(crate) fn fit_quotient(off: f64) -> f64 {
    if off == 0.0 {
        1.0
    } else {
        off / (libm::fabs(off) + crate::dmp::OFFSET_EPSILON)
    }
}

/// `(min, max)` of every column of a sample-major `P × D` matrix, in one pass.
pub(crate) fn column_bounds(y: &[f64], d: usize) -> Vec<(f64, f64)> {
    crate::simd::with_simd(Bounds { y, d })
}

/// The loop of [`column_bounds`]: for up to eight DOFs one row of eight lanes at a time;
/// otherwise running bounds of [`TILE`] rows at a time (so every chunk starts at DOF 0 and
/// the loop is flat), folded into `D` columns at the end.
struct Bounds<'a> {
    y: &'a [f64],
    d: usize,
}

impl crate::simd::VectorLoop for Bounds<'_> {
    type Output = Vec<(f64, f64)>;
    // in bounds: a window of `windows(8)` has eight values, `l < 8` indexes arrays of eight
    #[allow(clippy::indexing_slicing)]
    #[inline(always)]
    fn run<const FMA: bool>(self) -> Self::Output {
        let (y, d) = (self.y, self.d.max(1));
        if d <= 8 {
            // the eight values from each row's start, bounds in registers (the lanes past D
            // are the next row's: not used); the rows whose eight values would pass the end
            // one value at a time
            // (four rows into four pairs of bounds at a time: the compares' latency chain
            // is then a quarter as long)
            let mut lo = [[f64::INFINITY; 8]; 4];
            let mut hi = [[f64::NEG_INFINITY; 8]; 4];
            let n = y.len().saturating_sub(8) / d + usize::from(y.len() >= 8);
            let row = |k: usize| y.get(k * d..).and_then(|s| s.first_chunk::<8>());
            #[inline(always)]
            fn bound(lo: &mut [f64; 8], hi: &mut [f64; 8], r: &[f64; 8]) {
                for l in 0..8 {
                    lo[l] = if r[l] < lo[l] { r[l] } else { lo[l] };
                    hi[l] = if r[l] > hi[l] { r[l] } else { hi[l] };
                }
            }
            // groups of four rows: a window from the first row's start to the fourth
            // row's eighth value
            let groups = y.windows(3 * d + 8).step_by(4 * d);
            let n4 = groups.len() * 4;
            for w in groups {
                let r = |q: usize| w.get(q * d..).and_then(|s| s.first_chunk::<8>());
                if let (Some(r0), Some(r1), Some(r2), Some(r3)) = (r(0), r(1), r(2), r(3)) {
                    let ([lo0, lo1, lo2, lo3], [hi0, hi1, hi2, hi3]) = (&mut lo, &mut hi);
                    bound(lo0, hi0, r0);
                    bound(lo1, hi1, r1);
                    bound(lo2, hi2, r2);
                    bound(lo3, hi3, r3);
                }
            }
            for k in n4..n {
                if let Some(r) = row(k) {
                    bound(&mut lo[0], &mut hi[0], r);
                }
            }
            let lo: [f64; 8] =
                core::array::from_fn(|l| lo.iter().map(|v| v[l]).fold(f64::INFINITY, f64::min));
            let hi: [f64; 8] =
                core::array::from_fn(|l| hi.iter().map(|v| v[l]).fold(f64::NEG_INFINITY, f64::max));
            let mut out: Vec<(f64, f64)> =
                lo.iter().zip(&hi).map(|(&l, &h)| (l, h)).take(d).collect();
            for row in y.get(n * d..).unwrap_or(&[]).chunks_exact(d) {
                for (o, &v) in out.iter_mut().zip(row) {
                    *o = (o.0.min(v), o.1.max(v));
                }
            }
            return out;
        }
        let mut lo = vec![f64::INFINITY; TILE * d];
        let mut hi = vec![f64::NEG_INFINITY; TILE * d];
        for chunk in y.chunks(TILE * d) {
            for ((l, h), &v) in lo.iter_mut().zip(hi.iter_mut()).zip(chunk) {
                // comparisons, not f64::min/max: they vectorize (NaN was rejected before)
                *l = if v < *l { v } else { *l };
                *h = if v > *h { v } else { *h };
            }
        }
        let mut out = vec![(f64::INFINITY, f64::NEG_INFINITY); d];
        for (l, h) in lo.chunks_exact(d).zip(hi.chunks_exact(d)) {
            for ((o, &l), &h) in out.iter_mut().zip(l).zip(h) {
                *o = (o.0.min(l), o.1.max(h));
            }
        }
        out
    }
}

/// The first demonstration (`check_dims` has made sure there is one).
fn first_of<T>(v: &[T]) -> Result<&T> {
    v.first()
        .ok_or_else(|| Error::Data("no demonstration given".into()))
}

/// Relative size under which `g − y0` counts as zero for eq. 2.3.
const ZERO_OFFSET: f64 = 1e-9;

/// Range, relative to `1 + max |y|`, under which a DOF counts as not moving.
const STILL: f64 = 1e-12;

impl DiscreteDmp {
    /// Learns a discrete DMP from one or several demonstrations of the same movement
    /// (docs/MODEL.md §4). Each demonstration gets its own `y0 = y(first)`, `g = y(last)` and
    /// `τ` = its duration (or 1.05 × the trimmed duration); all are pooled in the sums
    /// of eq. 2.14. The model keeps the first demonstration's `y0`, `g`, `τ`.
    ///
    /// ```
    /// use dmpkit::{DiscreteDmp, LearnOptions, RolloutOptions};
    /// let demo = dmpkit::demos::reach(&[0.0], &[1.0], 0.001, 1.0)?; // minimum jerk 0 → 1
    /// let dmp = DiscreteDmp::learn(&[demo], &LearnOptions::default())?;
    /// let out = dmp.rollout(&RolloutOptions { goal: Some(vec![2.0]), ..Default::default() })?;
    /// assert!((out.y.last().unwrap() - 2.0).abs() < 0.01);
    /// # Ok::<(), dmpkit::Error>(())
    /// ```
    pub fn learn(demos: &[Trajectory], o: &LearnOptions) -> Result<Self> {
        DiscreteLearner::new(o)?.learn(demos)
    }
}

/// Learns discrete DMPs ([`DiscreteDmp::learn`]) with fixed options, keeping the kernels
/// (eq. 2.4, docs/MODEL.md §2) and the buffers of the regression between fits, so that a program
/// that refits often (an interactive tool, the Python `DiscreteDMP.imitate`) does not
/// rebuild them each time. The models equal [`DiscreteDmp::learn`]'s exactly.
///
/// ```
/// use dmpkit::{learn::DiscreteLearner, DiscreteDmp, LearnOptions, Trajectory};
/// let o = LearnOptions::with_basis(30);
/// let mut learner = DiscreteLearner::new(&o)?;
/// for scale in [1.0, 2.0] {
///     let demo = Trajectory::from_fn(2, 0.001, 1.0, |t, y| {
///         y[0] = scale * t * t * (3.0 - 2.0 * t);
///         y[1] = -y[0];
///     })?;
///     let dmp = learner.learn(core::slice::from_ref(&demo))?;
///     assert_eq!(dmp, DiscreteDmp::learn(&[demo], &o)?);
/// }
/// # Ok::<(), dmpkit::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct DiscreteLearner {
    options: LearnOptions,
    alpha_x: f64,
    basis: GaussianBasis,
    work: Workspace,
}

/// `α_x` and the kernels of a discrete DMP with options `o`: equally spaced in time along
/// `x = e^(−α_x s)`, their overlap, and the rest kernel (checked).
pub(crate) fn discrete_basis(o: &LearnOptions) -> Result<(f64, GaussianBasis)> {
    let alpha_x = positive("alpha_x", o.alpha_x.unwrap_or(DEFAULT_ALPHA_X))?;
    let overlap = o.overlap_or(DEFAULT_OVERLAP)?;
    let rest = o.rest_kernels();
    let basis = GaussianBasis::equally_spaced_along_with_rest(
        o.n_basis,
        rest,
        |s| libm::exp(-alpha_x * s),
        overlap,
    )?;
    Ok((alpha_x, basis))
}

impl DiscreteLearner {
    /// Checks the options and builds the kernels.
    pub fn new(o: &LearnOptions) -> Result<Self> {
        o.transformation()?;
        o.check_discrete(false)?;
        let (alpha_x, basis) = discrete_basis(o)?;
        Ok(DiscreteLearner {
            options: o.clone(),
            alpha_x,
            basis,
            work: Workspace::default(),
        })
    }

    /// The options it learns with.
    pub fn options(&self) -> &LearnOptions {
        &self.options
    }

    /// [`DiscreteDmp::learn`] with these options.
    pub fn learn(&mut self, demos: &[Trajectory]) -> Result<DiscreteDmp> {
        let demos: Vec<Demo<'_>> = demos.iter().map(Demo::Trajectory).collect();
        self.learn_demos(&demos)
    }

    /// [`DiscreteLearner::learn`] from one demonstration given as borrowed arrays: times
    /// `t` (P) and positions `y` (P × D, row-major), `D = names.len()`. Positions already on
    /// the model's grid are not copied.
    ///
    /// ```
    /// use dmpkit::{learn::DiscreteLearner, LearnOptions};
    /// let t: Vec<f64> = (0..=1000).map(|k| k as f64 * 0.001).collect();
    /// let y: Vec<f64> = t.iter().map(|&t| t * t * (3.0 - 2.0 * t)).collect();
    /// let mut learner = DiscreteLearner::new(&LearnOptions::default())?;
    /// let dmp = learner.learn_arrays(&t, &y, &["x".to_string()])?;
    /// assert_eq!(dmp.goal(), &[1.0]);
    /// # Ok::<(), dmpkit::Error>(())
    /// ```
    pub fn learn_arrays(&mut self, t: &[f64], y: &[f64], names: &[String]) -> Result<DiscreteDmp> {
        self.learn_demos(&[Demo::Arrays(names, t, y)])
    }

    /// [`DiscreteLearner::learn_arrays`] into `model`'s memory: after the first refit of
    /// the same size nothing is allocated for the weights, the basis or the names (a
    /// controller can re-learn in its loop). On error `model` is unchanged.
    ///
    /// ```
    /// use dmpkit::{learn::DiscreteLearner, LearnOptions};
    /// let t: Vec<f64> = (0..=1000).map(|k| k as f64 * 0.001).collect();
    /// let y: Vec<f64> = t.iter().map(|&t| t * t * (3.0 - 2.0 * t)).collect();
    /// let names = ["x".to_string()];
    /// let mut learner = DiscreteLearner::new(&LearnOptions::default())?;
    /// let mut dmp = learner.learn_arrays(&t, &y, &names)?;
    /// let y2: Vec<f64> = y.iter().map(|v| 2.0 * v).collect();
    /// learner.learn_arrays_into(&t, &y2, &names, &mut dmp)?;
    /// assert_eq!(dmp.goal(), &[2.0]);
    /// # Ok::<(), dmpkit::Error>(())
    /// ```
    pub fn learn_arrays_into(
        &mut self,
        t: &[f64],
        y: &[f64],
        names: &[String],
        model: &mut DiscreteDmp,
    ) -> Result<()> {
        let learned = self.learned(&[Demo::Arrays(names, t, y)])?;
        learned.write_into(&self.basis, model, &mut self.work.weights)
    }

    fn learn_demos(&mut self, demos: &[Demo<'_>]) -> Result<DiscreteDmp> {
        self.learned(demos)?.into_dmp(&self.basis)
    }

    fn learned<'a>(&mut self, demos: &[Demo<'a>]) -> Result<Learned<'a, ExponentialDecay>> {
        let alpha_x = self.alpha_x;
        let canonical = ExponentialDecay { alpha_x };
        let (o, basis, ws) = (&self.options, &self.basis, &mut self.work);
        learn_point_attractor(canonical, basis, demos, o, &[("α_x", alpha_x, 2.0)], ws)
    }
}

impl SecondOrderDmp {
    /// Learns a discrete DMP with the second-order canonical system of eqs. 2.16–2.17
    /// (`α_v = α_z`, `β_v = α_v/4` unless `alpha_v` gives `α_v`): the forcing term is
    /// gated by `v`, so it is 0 at the start and at the end of the movement. Kernel centres
    /// are equally spaced in time along `x(t)`.
    pub fn learn(demos: &[Trajectory], o: &LearnOptions) -> Result<Self> {
        let tr = o.transformation()?;
        o.check_discrete(true)?;
        let alpha_v = positive("alpha_v", o.alpha_v.unwrap_or(tr.alpha_z))?;
        let canonical = SecondOrderDecay {
            alpha_v,
            beta_v: alpha_v / 4.0,
        };
        let overlap = o.overlap_or(DEFAULT_OVERLAP)?;
        let rest = o.rest_kernels();
        let basis = GaussianBasis::equally_spaced_along_with_rest(
            o.n_basis,
            rest,
            |s| canonical.phase_at(s),
            overlap,
        )?;
        let rates = [("α_v", alpha_v, 2.0), ("β_v", alpha_v / 4.0, 1.0)];
        let ws = &mut Workspace::default();
        let demos: Vec<Demo<'_>> = demos.iter().map(Demo::Trajectory).collect();
        learn_point_attractor(canonical, &basis, &demos, o, &rates, ws)?.into_dmp(&basis)
    }
}

/// Discrete learning for any point-attractive canonical system (docs/MODEL.md §4).
fn learn_point_attractor<'a, C: CanonicalSystem>(
    canonical: C,
    basis: &GaussianBasis,
    demos: &[Demo<'a>],
    o: &LearnOptions,
    rates: &[(&str, f64, f64)],
    ws: &mut Workspace,
) -> Result<Learned<'a, C>> {
    {
        let d = check_demo_dims(demos)?;
        // the kernels beyond the asked-for count are the rest kernel (its weights stay 0)
        let rest = basis.len().saturating_sub(o.n_basis);
        check_size(d, basis.len() - rest, &o.regression)?;
        let tr = o.transformation()?;
        let dt = positive("dt", o.dt)?;
        ws.rest = rest;
        let mut grids = Vec::with_capacity(demos.len());
        for (i, demo) in demos.iter().enumerate() {
            let ([y, yd, ydd], tau) = tagged(i, on_grid(demo, dt, o.trim))?;
            let p = y.len() / d.max(1);
            let row = |k: usize| y.get(k * d..(k + 1) * d).unwrap_or(&[]).to_vec();
            let (start, goal) = (row(0), row(p.saturating_sub(1)));
            let bounds = column_bounds(&y, d);
            grids.push((demo.names(), [y, yd, ydd], tau, start, goal, bounds));
        }
        // Per DOF: g − y0, the range, and whether it moves at all. A DOF whose range is at
        // rounding level (a constant resampled by the spline varies by ~10⁻¹⁷) does not
        // move: it gets zero weights, as an exactly constant one. A DOF that moves but
        // ends where it starts cannot be scaled by g − y0 (eq. 2.3): with the default
        // (automatic) scaling it is scaled by its amplitude (eq. 2.19) in every
        // demonstration, the other DOFs keep g − y0; an explicit goal-offset scaling
        // refuses it.
        let dof = |g: f64, s: f64, (lo, hi): (f64, f64)| {
            let (off, range) = (g - s, hi - lo);
            let moves = range > STILL * (1.0 + libm::fabs(lo).max(libm::fabs(hi)));
            let returns = moves && libm::fabs(off) <= ZERO_OFFSET * (1.0 + range);
            (off, range, moves, returns)
        };
        let scale = o.scaling.unwrap_or(ForcingScale::GoalOffset);
        let mut amp_dofs = vec![false; d];
        if o.scaling.is_none() {
            for (_, _, _, start, goal, bounds) in &grids {
                for (j, ((&g, &s), &b)) in goal.iter().zip(start).zip(bounds).enumerate() {
                    if let (true, Some(a)) = (dof(g, s, b).3, amp_dofs.get_mut(j)) {
                        *a = true;
                    }
                }
            }
        }
        let mut prepared = Vec::with_capacity(demos.len());
        let mut first_bounds = Vec::new();
        for (i, (names, [y, yd, ydd], tau, start, goal, bounds)) in grids.into_iter().enumerate() {
            if i == 0 {
                first_bounds.clone_from(&bounds);
            }
            let mut amp = Vec::with_capacity(d);
            let parts = goal.iter().zip(&start).zip(&bounds).zip(&amp_dofs);
            for (j, (((&g, &s), &b), &by_amp)) in parts.enumerate() {
                let (off, range, moves, returns) = dof(g, s, b);
                if scale == ForcingScale::GoalOffset && returns && !by_amp {
                    return Err(Error::StartEqualsGoal {
                        demo: i,
                        dof: j,
                        name: names.get(j).map_or("?", |s| s.as_str()).into(),
                        offset: off,
                    });
                }
                amp.push(match scale {
                    _ if !moves => 0.0,
                    ForcingScale::GoalOffset if by_amp => range,
                    ForcingScale::GoalOffset => off,
                    // eq. 2.18 during fitting: the quotient (≈ ±1; +1 when g = y0)
                    ForcingScale::NormalizedGoalOffset => fit_quotient(off),
                    ForcingScale::Amplitude => range,
                });
            }
            prepared.push(Prepared {
                y,
                yd,
                ydd,
                dt,
                tau,
                goal,
                start,
                amp,
            });
        }
        check_step(dt, &tr, &prepared, rates)?;
        check_finite(&prepared, d)?;
        let (w, stats) = fit(&canonical, basis, &tr, o, dt, &prepared, d, ws)?;
        check_weights(&w)?;
        let names = first_of(demos)?.names();
        // (the first demonstration's start, goal, τ and scales make the model)
        let Some(first) = prepared.into_iter().next() else {
            return Err(Error::Data("no demonstration given".into()));
        };
        let yd0 = first.start_velocity(d, &first_bounds);
        Ok(Learned {
            yd0,
            rest,
            canonical,
            tr,
            scale: o.scaling.unwrap_or(ForcingScale::GoalOffset),
            integrator: o.integrator,
            dt,
            weights: w,
            start: first.start,
            goal: first.goal,
            tau: first.tau,
            amp: first.amp,
            amp_dofs: if amp_dofs.contains(&true) {
                amp_dofs
            } else {
                Vec::new()
            },
            names,
            stats,
        })
    }
}

/// What discrete learning found, before it becomes a model ([`Learned::into_dmp`]) or
/// replaces one's content ([`Learned::write_into`]).
struct Learned<'a, C> {
    canonical: C,
    tr: Transformation,
    scale: ForcingScale,
    integrator: Integrator,
    dt: f64,
    weights: Vec<f64>,
    /// of the first demonstration
    start: Vec<f64>,
    goal: Vec<f64>,
    tau: f64,
    amp: Vec<f64>,
    /// DOFs scaled by their amplitude under the goal-offset scaling (empty: none)
    amp_dofs: Vec<bool>,
    names: &'a [String],
    stats: Option<FitStats>,
    /// start velocity of the first demonstration
    yd0: Vec<f64>,
    /// trailing rest kernels
    rest: usize,
}

impl<C: CanonicalSystem> Learned<'_, C> {
    /// `|g − y0| + ε` per DOF for eq. 2.18's normalized scaling.
    fn offset_norms(&self) -> impl Iterator<Item = f64> + '_ {
        (self.goal.iter().zip(&self.start))
            .map(|(g, s)| libm::fabs(g - s) + crate::dmp::OFFSET_EPSILON)
    }

    /// The amplitude and the `|g − y0| + ε` per DOF that the model keeps (empty: all 1),
    /// in the memory of the fit's amplitudes where one is kept.
    fn model_scales(&mut self) -> (Vec<f64>, Vec<f64>) {
        let mut amp = core::mem::take(&mut self.amp);
        match self.scale {
            ForcingScale::Amplitude => (amp, Vec::new()),
            ForcingScale::NormalizedGoalOffset => {
                amp.clear();
                amp.extend(self.offset_norms());
                (Vec::new(), amp)
            }
            // only the amplitude-scaled DOFs keep their amplitude (eq. 2.19), the others 1
            ForcingScale::GoalOffset if self.amp_dofs.is_empty() => (Vec::new(), Vec::new()),
            ForcingScale::GoalOffset => {
                amp.resize(self.goal.len(), 1.0);
                for (a, &by_amp) in amp.iter_mut().zip(&self.amp_dofs) {
                    if !by_amp {
                        *a = 1.0;
                    }
                }
                (amp, Vec::new())
            }
        }
    }

    /// The model, over a copy of `basis`.
    fn into_dmp(mut self, basis: &GaussianBasis) -> Result<Dmp<C, GaussianBasis>> {
        let (amplitude, offset_norm) = self.model_scales();
        Dmp::from_dmp_parts(crate::dmp::DmpParts {
            names: self.names.to_vec(),
            integrator: self.integrator,
            dt: self.dt,
            amplitude,
            offset_norm,
            start_velocity: self.yd0,
            amplitude_dofs: self.amp_dofs,
            rest: self.rest,
            stats: self.stats,
            ..crate::dmp::DmpParts::new(
                self.canonical,
                basis.clone(),
                self.tr,
                self.scale,
                self.weights,
                (self.start, self.goal, self.tau),
            )
        })
    }

    /// Makes `m` the model [`Learned::into_dmp`] would give, through the same checks
    /// ([`Dmp::assign_parts`]), in `m`'s memory; the fit's weights go to `spare`. `m` is
    /// unchanged on error.
    fn write_into(
        mut self,
        basis: &GaussianBasis,
        m: &mut Dmp<C, GaussianBasis>,
        spare: &mut Vec<f64>,
    ) -> Result<()> {
        let (amplitude, offset_norm) = self.model_scales();
        let parts = crate::dmp::PartsRef {
            basis,
            transformation: &self.tr,
            scale: self.scale,
            weights: &self.weights,
            y0: &self.start,
            goal: &self.goal,
            tau: self.tau,
            names: self.names,
            integrator: self.integrator,
            dt: self.dt,
            amplitude: &amplitude,
            offset_norm: &offset_norm,
            start_velocity: &self.yd0,
            amplitude_dofs: &self.amp_dofs,
            rest: self.rest,
        };
        m.assign_parts(self.canonical, parts, self.stats)?;
        *spare = self.weights;
        Ok(())
    }
}

impl RhythmicDmp {
    /// Learns a rhythmic DMP (docs/MODEL.md §4): anchor `g = ½(min y + max y)`, `τ = period / 2π`
    /// with the period found by Fourier analysis, `r = 1`, phase 0 at the first sample.
    /// Several demonstrations are pooled, each with its own `g` and `τ`.
    pub fn learn(demos: &[Trajectory], o: &LearnOptions) -> Result<Self> {
        let basis =
            VonMisesBasis::equally_spaced(o.n_basis, o.overlap_or(DEFAULT_RHYTHMIC_OVERLAP)?)?;
        learn_limit_cycle(PhaseOscillator, basis, demos, o, fit)
    }
}

impl HopfDmp {
    /// Learns a rhythmic DMP driven by a Hopf oscillator (same weights as
    /// [`RhythmicDmp::learn`], learned on the limit cycle); when started from near rest
    /// the oscillation and the forcing term grow smoothly.
    pub fn learn(demos: &[Trajectory], o: &LearnOptions) -> Result<Self> {
        let basis =
            VonMisesBasis::equally_spaced(o.n_basis, o.overlap_or(DEFAULT_RHYTHMIC_OVERLAP)?)?;
        learn_limit_cycle(HopfOscillator::default(), basis, demos, o, fit)
    }
}

impl FourierDmp {
    /// Learns a rhythmic DMP with the two-dimensional Fourier input of eqs. 2.21–2.22,
    /// `f = Σ Ψ_i w_iᵀ ξ / Σ Ψ_i · r`, `ξ = [sin φ, cos φ]`: LWR becomes a 2-D weighted
    /// regression per kernel (or global least squares with `Regression::LeastSquares`).
    pub fn learn(demos: &[Trajectory], o: &LearnOptions) -> Result<Self> {
        let basis =
            FourierBasis::equally_spaced(o.n_basis, o.overlap_or(DEFAULT_RHYTHMIC_OVERLAP)?)?;
        learn_limit_cycle(PhaseOscillator, basis, demos, o, fit_fourier)
    }
}

macro_rules! period_of_limit_cycles {
    ($($t:ty),*) => {$(
        impl $t {
            /// Period of the learned limit cycle, s (`2πτ`).
            pub fn period(&self) -> f64 {
                TWO_PI * self.tau
            }
        }
    )*};
}
period_of_limit_cycles!(RhythmicDmp, HopfDmp, FourierDmp);

/// A weight fitter: LWR or least squares for one kind of basis.
type Fitter<C, B> = fn(
    &C,
    &B,
    &Transformation,
    &LearnOptions,
    f64,
    &[Prepared],
    usize,
    &mut Workspace,
) -> Result<(Vec<f64>, Option<FitStats>)>;

/// Eqs. 2.21–2.22: per kernel the 2-D weighted regression
/// `min Σ Ψ_i (f − r w_iᵀ ξ)²`, i.e. `w_i = (Σ Ψ_i r² ξξᵀ)⁻¹ Σ Ψ_i r f ξ`.
#[allow(clippy::too_many_arguments)]
fn fit_fourier(
    canonical: &PhaseOscillator,
    basis: &FourierBasis,
    tr: &Transformation,
    o: &LearnOptions,
    dt: f64,
    demos: &[Prepared],
    d: usize,
    ws: &mut Workspace,
) -> Result<(Vec<f64>, Option<FitStats>)> {
    if let Regression::LeastSquares { ridge } = o.regression {
        let w = crate::lsq::least_squares(
            canonical,
            basis,
            tr,
            o.integrator,
            dt,
            demos,
            (d, 0),
            ridge,
            &mut ws.design,
            Vec::new(),
        )?;
        return Ok((w, None));
    }
    let k = basis.kernels();
    let n = k.len();
    // per DOF and kernel: [Σ Ψ r² s², Σ Ψ r² s c, Σ Ψ r² c², Σ Ψ r f s, Σ Ψ r f c]
    let mut acc = vec![[0.0f64; 5]; d * n];
    let mut psi = vec![0.0; n];
    for demo in demos {
        let mut st = canonical.learning_state();
        let p = demo.y.len() / d;
        for t in 0..p {
            let phi = canonical.phase(st);
            let (s, c) = (libm::sin(phi), libm::cos(phi));
            let win = k.activations(phi, &mut psi);
            for (j, (acc, &r)) in acc.chunks_exact_mut(n.max(1)).zip(&demo.amp).enumerate() {
                let f = demo.target(tr, t, j, d);
                for i in win.indices(n) {
                    let (Some(&ps), Some(a)) = (psi.get(i), acc.get_mut(i)) else {
                        continue;
                    };
                    a[0] += ps * r * r * s * s;
                    a[1] += ps * r * r * s * c;
                    a[2] += ps * r * r * c * c;
                    a[3] += ps * r * f * s;
                    a[4] += ps * r * f * c;
                }
            }
            st = advance_phase(canonical, st, dt, demo.tau, o.integrator);
        }
    }
    let mut w = vec![0.0; d * 2 * n];
    // per DOF: the N sine weights, then the N cosine weights
    for (wj, accj) in w
        .chunks_exact_mut(2 * n.max(1))
        .zip(acc.chunks_exact(n.max(1)))
    {
        let (ws, wc) = wj.split_at_mut(n);
        for ((ws, wc), a) in ws.iter_mut().zip(wc.iter_mut()).zip(accj) {
            let ridge = 1e-12 * (a[0] + a[2]);
            let (m00, m01, m11) = (a[0] + ridge, a[1], a[2] + ridge);
            let det = m00 * m11 - m01 * m01;
            if det > 1e-300 {
                *ws = (m11 * a[3] - m01 * a[4]) / det;
                *wc = (m00 * a[4] - m01 * a[3]) / det;
            }
        }
    }
    Ok((w, None))
}

/// Rhythmic learning for any periodic canonical system (docs/MODEL.md §4).
fn learn_limit_cycle<C: CanonicalSystem, B: Basis>(
    canonical: C,
    basis: B,
    demos: &[Trajectory],
    o: &LearnOptions,
    fitter: Fitter<C, B>,
) -> Result<Dmp<C, B>> {
    {
        o.check_rhythmic()?;
        let d = check_dims(demos)?;
        check_size(d, basis.len(), &o.regression)?;
        if !matches!(o.scaling, None | Some(ForcingScale::Amplitude)) {
            return Err(Error::Model(
                "rhythmic DMPs scale the forcing term by the amplitude r (eq. 2.6)".into(),
            ));
        }
        let tr = o.transformation()?;
        let dt = positive("dt", o.dt)?;
        let mut prepared = Vec::with_capacity(demos.len());
        for (i, demo) in demos.iter().enumerate() {
            let mut u = tagged(i, differentiated(demo, dt))?;
            let period = match o.period {
                Some(p) => positive("period", p)?,
                None => tagged(i, u.dominant_period(dt))?,
            };
            let goal = column_bounds(&u.y, d)
                .iter()
                .map(|&(lo, hi)| 0.5 * (lo + hi))
                .collect();
            prepared.push(Prepared {
                yd: u.yd.take().unwrap_or_default().into(),
                ydd: u.ydd.take().unwrap_or_default().into(),
                start: u.position(0).to_vec(),
                y: u.y.into(),
                dt,
                tau: period / TWO_PI,
                goal,
                amp: vec![1.0; d],
            });
        }
        check_step(dt, &tr, &prepared, &[])?;
        check_finite(&prepared, d)?;
        let ws = &mut Workspace::default();
        ws.rest = 0;
        let (w, stats) = fitter(&canonical, &basis, &tr, o, dt, &prepared, d, ws)?;
        check_weights(&w)?;
        let first = first_of(&prepared)?;
        let yd0 = first.start_velocity(d, &column_bounds(&first.y, d));
        Dmp::from_dmp_parts(crate::dmp::DmpParts {
            names: first_of(demos)?.names.clone(),
            integrator: o.integrator,
            dt,
            start_velocity: yd0,
            stats,
            ..crate::dmp::DmpParts::new(
                canonical,
                basis,
                tr,
                ForcingScale::Amplitude,
                w,
                (first.start.clone(), first.goal.clone(), first.tau),
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::Window;
    use crate::target::LEARN_BLOCK;

    /// `f_target` made from the positions block by block equals the one from the arrays of
    /// `Trajectory::differentiate`, for few and many DOFs (past the eight lanes of the DOF
    /// sums), the shortest demonstration Euler can learn on its own grid (14 samples:
    /// `dt ≤ 2τ/α_z`) and lengths around the learning block (2048).
    #[test]
    fn derived_targets_equal_differentiated_ones() {
        for d in [1usize, 2, 7, 8, 9, 17] {
            for p in [14usize, 15, 17, 2048, 2049, 2050, 4100] {
                let dt = 1.0 / (p - 1) as f64;
                let demo = Trajectory::from_fn(d, dt, 1.0, |s, y| {
                    for (j, v) in y.iter_mut().enumerate() {
                        *v = (1.0 + j as f64) * s * s * (3.0 - 2.0 * s)
                            + 0.1 * (7.0 * s + j as f64).sin();
                    }
                })
                .unwrap();
                assert_eq!(demo.len(), p);
                let o = LearnOptions {
                    dt,
                    ..LearnOptions::with_basis(12)
                };
                let derived = DiscreteDmp::learn(std::slice::from_ref(&demo), &o).unwrap();
                let mut given = demo.clone();
                given.differentiate(dt);
                let given = DiscreteDmp::learn(&[given], &o).unwrap();
                let max = given
                    .weights_flat()
                    .iter()
                    .fold(0.0f64, |a, v| a.max(v.abs()));
                for (a, b) in derived.weights_flat().iter().zip(given.weights_flat()) {
                    assert!(
                        (a - b).abs() <= 1e-9 * max.max(1.0),
                        "d={d} p={p}: {a} vs {b}"
                    );
                }
            }
        }
    }

    /// `stats: false` fits the same weights (the statistics' sums are separate) and keeps
    /// no statistics; a demonstration with its own derivatives uses them.
    #[test]
    fn statistics_are_optional_and_given_derivatives_are_used() {
        let demo = Trajectory::from_fn(3, 0.001, 1.0, |t, y| {
            for (j, v) in y.iter_mut().enumerate() {
                *v = (1.0 + j as f64) * t * t * (3.0 - 2.0 * t);
            }
        })
        .unwrap();
        let o = LearnOptions {
            regression: Regression::Lwr,
            ..LearnOptions::with_basis(30)
        };
        let with = DiscreteDmp::learn(std::slice::from_ref(&demo), &o).unwrap();
        let without = DiscreteDmp::learn(
            std::slice::from_ref(&demo),
            &LearnOptions {
                stats: false,
                ..o.clone()
            },
        )
        .unwrap();
        assert!(with.fit_stats().is_some() && without.fit_stats().is_none());
        assert_eq!(with.weights_flat(), without.weights_flat());
        // the same demonstration with the differences it would get, given: equal weights
        let mut given = demo.clone();
        given.differentiate(0.001);
        let g = DiscreteDmp::learn(&[given.clone()], &o).unwrap();
        for (a, b) in g.weights_flat().iter().zip(with.weights_flat()) {
            assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0), "{a} vs {b}");
        }
        // and given velocities of zero change the fit: they are used, not recomputed
        given.yd.as_mut().unwrap().iter_mut().for_each(|v| *v = 0.0);
        let z = DiscreteDmp::learn(&[given], &o).unwrap();
        assert!(z
            .weights_flat()
            .iter()
            .zip(with.weights_flat())
            .any(|(a, b)| (a - b).abs() > 1.0));
    }

    /// The in-place refit runs the checks of the constructor: parts that
    /// `Dmp::from_dmp_parts` refuses, `Dmp::assign_parts` refuses with the same message,
    /// leaving the model as it was.
    #[test]
    fn assign_parts_checks_as_the_constructor() {
        let demo = crate::demos::reach(&[0.0, 1.0], &[1.0, -1.0], 0.01, 1.0).unwrap();
        let model = DiscreteDmp::learn(&[demo], &LearnOptions::with_basis(10)).unwrap();
        let names = ["a,b".to_string(), "y2".to_string()];
        let nan = [f64::NAN, 1.0];
        let parts = |k: usize| {
            let mut p = crate::dmp::PartsRef {
                basis: &model.basis,
                transformation: &model.transformation,
                scale: model.scale,
                weights: &model.weights,
                y0: &model.y0,
                goal: &model.goal,
                tau: model.tau,
                names: &model.names,
                integrator: model.integrator,
                dt: model.dt,
                amplitude: &model.amplitude,
                offset_norm: &model.offset_norm,
                start_velocity: &model.yd0,
                amplitude_dofs: &model.amp_dofs,
                rest: model.rest,
            };
            match k {
                0 => p.amplitude = &nan,
                1 => p.offset_norm = &nan,
                2 => p.start_velocity = &nan[..1],
                3 => p.names = &names,
                4 => p.dt = 0.0,
                5 => p.rest = 2,
                _ => p.goal = &nan,
            }
            p
        };
        for k in 0..7 {
            let p = parts(k);
            let owned = crate::dmp::DmpParts {
                names: p.names.to_vec(),
                integrator: p.integrator,
                dt: p.dt,
                amplitude: p.amplitude.to_vec(),
                offset_norm: p.offset_norm.to_vec(),
                start_velocity: p.start_velocity.to_vec(),
                amplitude_dofs: p.amplitude_dofs.to_vec(),
                rest: p.rest,
                stats: None,
                ..crate::dmp::DmpParts::new(
                    model.canonical,
                    p.basis.clone(),
                    *p.transformation,
                    p.scale,
                    p.weights.to_vec(),
                    (p.y0.to_vec(), p.goal.to_vec(), p.tau),
                )
            };
            let want = Dmp::from_dmp_parts(owned).unwrap_err().to_string();
            let mut m = model.clone();
            let got = m.assign_parts(model.canonical, p, None).unwrap_err();
            assert_eq!(got.to_string(), want, "case {k}");
            assert_eq!(m, model, "case {k}");
        }
        // and valid parts give the model itself
        let mut m = DiscreteDmp::learn(
            &[crate::demos::reach(&[2.0], &[0.0], 0.01, 1.0).unwrap()],
            &LearnOptions::with_basis(5),
        )
        .unwrap();
        let mut p = parts(0);
        p.amplitude = &model.amplitude;
        m.assign_parts(model.canonical, p, model.stats.clone())
            .unwrap();
        assert_eq!(m, model);
    }

    /// The Gaussian basis without `sample_ranges`: learning walks sample by sample.
    struct SampleMajor(GaussianBasis);

    impl Basis for SampleMajor {
        fn len(&self) -> usize {
            self.0.len()
        }
        fn centers(&self) -> &[f64] {
            self.0.centers()
        }
        fn widths(&self) -> &[f64] {
            self.0.widths()
        }
        fn log_activation(&self, i: usize, x: f64) -> f64 {
            self.0.log_activation(i, x)
        }
        fn nearest(&self, x: f64) -> usize {
            self.0.nearest(x)
        }
        fn circular(&self) -> bool {
            false
        }
        fn activations(&self, x: f64, out: &mut [f64]) -> Window {
            self.0.activations(x, out)
        }
    }

    impl crate::kernels::Batched for SampleMajor {
        fn bound_after(&self, i: usize, dir: isize, x: f64) -> f64 {
            self.0.bound_after(i, dir, x)
        }
    }

    /// The kernel-major LWR sums (blocks, vector loops) equal the sample-major walk.
    /// The column bounds equal the plain ones for every DOF count and length, whichever row
    /// holds the extremes (the last rows are read one value at a time).
    #[test]
    fn column_bounds_are_the_columns_min_and_max() {
        for d in 1..=10usize {
            for p in [1usize, 2, 3, 7, 8, 9, 64, 65, 100] {
                for extreme_row in [0, p / 2, p - 1] {
                    let mut y: Vec<f64> = (0..p * d)
                        .map(|i| ((i * 7919) % 101) as f64 - 50.0)
                        .collect();
                    for j in 0..d {
                        y[extreme_row * d + j] = if j % 2 == 0 { 1e3 } else { -1e3 };
                    }
                    let want: Vec<(f64, f64)> = (0..d)
                        .map(|j| {
                            let col = y.iter().skip(j).step_by(d);
                            let lo = col.clone().fold(f64::INFINITY, |m, &v| m.min(v));
                            (lo, col.fold(f64::NEG_INFINITY, |m, &v| m.max(v)))
                        })
                        .collect();
                    assert_eq!(column_bounds(&y, d), want, "d={d} p={p} row={extreme_row}");
                }
            }
        }
    }

    #[test]
    fn kernel_major_sums_equal_sample_major_sums() {
        let (d, dt) = (9, 0.001);
        let demo = |p: usize, s: f64| {
            let t = (p - 1) as f64 * dt;
            Trajectory::from_fn(d, dt, t, |t, y| {
                for (j, v) in y.iter_mut().enumerate() {
                    let u = t / (p as f64 * dt);
                    *v = s * (j as f64 + 1.0) * u * u * (3.0 - 2.0 * u)
                        + 0.1 * (7.0 * u + j as f64).sin();
                }
            })
            .unwrap()
        };
        // two demonstrations, the first longer than a block
        let demos = [demo(LEARN_BLOCK + 900, 1.0), demo(700, -2.0)];
        for (integrator, n) in [
            (Integrator::Euler, 50),
            (Integrator::Rk4, 7),
            (Integrator::Euler, 400),
        ] {
            let o = LearnOptions {
                n_basis: n,
                integrator,
                regression: Regression::Lwr,
                rest_kernel: false,
                ..Default::default()
            };
            let fast = DiscreteDmp::learn(&demos, &o).unwrap();
            let basis = SampleMajor(fast.basis().clone());
            let tr = o.transformation().unwrap();
            let prepared: Vec<Prepared> = demos
                .iter()
                .map(|u| {
                    let mut u = differentiated(u, dt).unwrap();
                    let p = u.len();
                    let (start, goal) = (u.position(0).to_vec(), u.position(p - 1).to_vec());
                    Prepared {
                        yd: u.yd.take().unwrap().into(),
                        ydd: u.ydd.take().unwrap().into(),
                        y: u.y.into(),
                        dt,
                        tau: u.t[p - 1],
                        amp: (0..d).map(|j| goal[j] - start[j]).collect(),
                        goal,
                        start,
                    }
                })
                .collect();
            let (w, st) = regress(
                fast.canonical(),
                &basis,
                &tr,
                integrator,
                dt,
                &prepared,
                d,
                true,
                &mut Workspace::default(),
            )
            .unwrap();
            let st = st.unwrap();
            let fs = fast.fit_stats().unwrap();
            let max = w.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            for (k, (a, b)) in w.iter().zip(fast.weights_flat()).enumerate() {
                assert!((a - b).abs() <= 1e-10 * max, "n={n} weight {k}: {a} vs {b}");
            }
            for (a, b) in st.std_err.iter().zip(&fs.std_err) {
                assert!(
                    a == b || (a - b).abs() <= 1e-8 * a.abs().max(1e-300),
                    "{a} vs {b}"
                );
            }
            for (a, b) in st.support.iter().zip(&fs.support) {
                assert!((a - b).abs() <= 1e-10 * a.abs().max(1.0), "{a} vs {b}");
            }
        }
    }
}
