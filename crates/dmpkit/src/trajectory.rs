//! Trajectories: demonstrations and rollouts on a time grid, and the preprocessing that
//! learning needs (docs/MODEL.md §4): numerical differentiation, resampling to the integration
//! step (footnote 6), onset/end detection and period estimation.
// No indexing that could panic on user data (unit tests may index); the one dense solve
// that indexes carries its own `allow` and proof.
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

use alloc::format;
use alloc::string::String;
use alloc::vec;
use alloc::vec::Vec;
use core::f64::consts::PI;

use crate::error::{Error, Result};

/// Positions (and optionally velocities and accelerations) of `D` DOFs at `P` times.
/// Values are stored sample-major: `y[k * D + d]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    /// DOF names (CSV column names).
    pub names: Vec<String>,
    /// Sample times, s, strictly increasing.
    pub t: Vec<f64>,
    /// Positions, `P × D`.
    pub y: Vec<f64>,
    /// Velocities, `P × D`, if known.
    pub yd: Option<Vec<f64>>,
    /// Accelerations, `P × D`, if known.
    pub ydd: Option<Vec<f64>>,
}

/// Most samples [`Trajectory::dominant_period`] analyses at the demonstration's own step
/// (2¹⁸: 262 s at 1 kHz); longer ones are searched on block means.
pub const PERIOD_SEARCH_SAMPLES: usize = 1 << 18;

/// Fewest samples a demonstration may have.
pub const MIN_SAMPLES: usize = 3;

/// Most samples × DOFs that [`Trajectory::from_fn`] creates and a rollout may produce
/// (guards against absurd durations).
pub const MAX_VALUES: usize = 200_000_000;

/// Most samples × DOFs that [`Trajectory::resample`] creates: resampling is where a small
/// file becomes a large array (three rows whose last time stamp is 10⁶ s would be 10⁹
/// samples at 1 ms), and learning from a resampled demonstration peaks at about 90 bytes
/// per value (`tests/memory.rs`), so this bound keeps it under 2 GB.
pub const MAX_RESAMPLED_VALUES: usize = 20_000_000;

/// Largest gap [`Trajectory::cleaned`] accepts, as a multiple of the median spacing.
pub const MAX_GAP_FACTOR: f64 = 10.0;

/// Smallest spacing [`Trajectory::cleaned`] accepts, as a fraction of the median spacing.
pub const MIN_SPACING_FRACTION: f64 = 0.01;

/// A *gap* is an interval between consecutive time stamps longer than `GAP_FACTOR` × the
/// median spacing: [`Trajectory::gaps`] lists them and [`Trajectory::resample`] bridges
/// them monotonically instead of with the spline (which would invent motion there).
pub const GAP_FACTOR: f64 = 4.0;

/// Consecutive pairs `(v[k], v[k + 1])`.
fn pairs(v: &[f64]) -> impl Iterator<Item = (f64, f64)> + '_ {
    v.iter().copied().zip(v.iter().copied().skip(1))
}

/// Median of the spacings `h` (the mean of the two middle ones for an even count), `None`
/// when there are none.
fn median(h: &[f64]) -> Option<f64> {
    let mut h = h.to_vec();
    let n = h.len();
    if n == 0 {
        return None;
    }
    // `n / 2 < n`: the selection cannot panic
    let (lower, &mut mid, _) = h.select_nth_unstable_by(n / 2, f64::total_cmp);
    if n % 2 == 1 {
        return Some(mid);
    }
    lower
        .iter()
        .copied()
        .max_by(f64::total_cmp)
        .map(|below| 0.5 * (below + mid))
}

/// Intervals `k` (from sample `k` to `k + 1`) of `t` that are gaps: longer than
/// [`GAP_FACTOR`] × the median spacing. Increasing.
fn gap_intervals(t: &[f64]) -> Vec<usize> {
    let h: Vec<f64> = pairs(t).map(|(a, b)| b - a).collect();
    let Some(m) = median(&h) else {
        return Vec::new();
    };
    let limit = GAP_FACTOR * m;
    h.iter()
        .enumerate()
        .filter(|&(_, &h)| h > limit)
        .map(|(k, _)| k)
        .collect()
}

/// [`Trajectory::is_uniform`] of the times `t`.
pub(crate) fn uniform_times(t: &[f64], dt: f64) -> bool {
    crate::simd::all_steps(t, |a, b| libm::fabs(b - a - dt) <= 1e-6 * dt)
}

/// `v[k]` for a message, NaN if out of range.
fn at(v: &[f64], k: usize) -> f64 {
    v.get(k).copied().unwrap_or(f64::NAN)
}

/// A movement recorded sample by sample: what a rollout returns ([`Trajectory`] in joint
/// space, [`crate::PoseTrajectory`] for poses). Every rollout ends with one finiteness
/// check, [`finite`].
pub trait Recording {
    /// Values stored per sample, its time included (bounds the size of a rollout).
    fn values_per_sample(&self) -> usize;
    /// Time of the first sample that holds a value that is not finite.
    fn first_non_finite(&self) -> Option<f64>;
}

/// Time of the first row of `width` values in `v` that holds a non-finite value.
pub(crate) fn first_bad_row(t: &[f64], v: &[f64], width: usize) -> Option<f64> {
    if crate::simd::all_finite(v) {
        return None;
    }
    let k = v.iter().position(|x| !x.is_finite())?;
    Some(t.get(k / width.max(1)).copied().unwrap_or(f64::NAN))
}

impl Recording for Trajectory {
    fn values_per_sample(&self) -> usize {
        1 + 3 * self.dims()
    }
    fn first_non_finite(&self) -> Option<f64> {
        let d = self.dims();
        [Some(&self.y), self.yd.as_ref(), self.ydd.as_ref()]
            .into_iter()
            .flatten()
            .filter_map(|v| first_bad_row(&self.t, v, d))
            .reduce(f64::min)
    }
}

/// `tr` if every value is finite, else [`Error::Overflow`] at the first bad sample: the one
/// check that ends every rollout (a model whose weights are finite but enormous, 10³⁰⁰,
/// would otherwise overflow to infinity while integrating).
pub fn finite<T: Recording>(tr: T, what: &'static str) -> Result<T> {
    match tr.first_non_finite() {
        None => Ok(tr),
        Some(t) => Err(Error::Overflow { what, t }),
    }
}

/// What [`Trajectory::cleaned`] did and found.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Cleaning {
    /// Samples (0-based, in the input) dropped as exact duplicates of the sample before.
    pub dropped: Vec<usize>,
    /// Smallest spacing of the cleaned time stamps, s.
    pub min_dt: f64,
    /// Median spacing, s.
    pub median_dt: f64,
    /// Largest spacing, s.
    pub max_dt: f64,
}

impl Trajectory {
    /// Positions `y` (`P × D`, sample-major) at times `t`; names default to `y1, y2, …`.
    pub fn new(t: Vec<f64>, y: Vec<f64>, dims: usize) -> Result<Self> {
        let names = (0..dims).map(|i| format!("y{}", i + 1)).collect();
        let tr = Trajectory {
            names,
            t,
            y,
            yd: None,
            ydd: None,
        };
        tr.validate()?;
        Ok(tr)
    }

    /// Samples `f(t)` (one value per DOF written into the slice) on `0, dt, …, duration`.
    pub fn from_fn(
        dims: usize,
        dt: f64,
        duration: f64,
        mut f: impl FnMut(f64, &mut [f64]),
    ) -> Result<Self> {
        let dt = crate::error::positive("dt", dt)?;
        let duration = crate::error::positive("duration", duration)?;
        // sized in f64 first: `as usize` saturates and `n * dims` could wrap
        let steps = libm::round(duration / dt);
        let values = (steps + 1.0) * dims as f64;
        if values.is_nan() || values > MAX_VALUES as f64 {
            return Err(Error::Data(format!(
                "duration {} s at dt = {} s for {dims} DOFs gives {values:.3e} values \
                 (at most {MAX_VALUES})",
                crate::error::short(duration),
                crate::error::short(dt)
            )));
        }
        let n = steps as usize + 1;
        let mut t = Vec::with_capacity(n);
        let mut y = vec![0.0; n * dims];
        for k in 0..n {
            let tk = k as f64 * dt;
            t.push(tk);
            // `y` has `n · dims` values and `k < n`: always `Some`
            if let Some(row) = y.get_mut(k * dims..(k + 1) * dims) {
                f(tk, row);
            }
        }
        Self::new(t, y, dims)
    }

    /// Number of DOFs.
    pub fn dims(&self) -> usize {
        self.names.len()
    }
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// Duration `t_last − t_first`, s.
    pub fn duration(&self) -> f64 {
        match (self.t.first(), self.t.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }
    /// Positions of sample `k`.
    pub fn position(&self, k: usize) -> &[f64] {
        let d = self.dims();
        self.y.get(k * d..(k + 1) * d).unwrap_or(&[])
    }
    /// Column `d` of a sample-major matrix.
    pub fn column(values: &[f64], dims: usize, d: usize) -> Vec<f64> {
        values
            .iter()
            .skip(d)
            .step_by(dims.max(1))
            .copied()
            .collect()
    }

    /// Name of DOF `j` for a message (`"?"` past the last name).
    fn name(&self, j: usize) -> &str {
        self.names.get(j).map_or("?", String::as_str)
    }

    /// Checks sizes, finiteness, strictly increasing time and at least [`MIN_SAMPLES`].
    pub fn validate(&self) -> Result<()> {
        validate_parts(
            &self.names,
            &self.t,
            &self.y,
            (self.yd.as_deref(), self.ydd.as_deref()),
        )
    }
}

/// [`Trajectory::validate`] of a trajectory given by its parts (DOF names, times,
/// positions and the optional derivatives, row-major).
pub(crate) fn validate_parts(
    names: &[String],
    t: &[f64],
    y: &[f64],
    (yd, ydd): (Option<&[f64]>, Option<&[f64]>),
) -> Result<()> {
    {
        let name = |j: usize| names.get(j).map_or("?", String::as_str);
        let d = names.len();
        let p = t.len();
        if d == 0 {
            return Err(Error::Data("no DOF columns".into()));
        }
        if p < MIN_SAMPLES {
            return Err(Error::Data(format!(
                "{p} samples; at least {MIN_SAMPLES} are needed"
            )));
        }
        let check = |what: &str, v: &[f64]| -> Result<()> {
            if v.len() != p * d {
                return Err(Error::Data(format!(
                    "{what} has {} values, expected {p} samples × {d} DOFs",
                    v.len()
                )));
            }
            let bad = (!crate::simd::all_finite(v))
                .then(|| v.iter().enumerate().find(|(_, x)| !x.is_finite()))
                .flatten();
            if let Some((k, x)) = bad {
                return Err(Error::Data(format!(
                    "{what} of DOF '{}' at sample {} is {x}",
                    name(k % d),
                    k / d + 1,
                )));
            }
            Ok(())
        };
        // a fold over all samples (it vectorizes), the search only to name a bad sample
        let increasing = crate::simd::all_steps(t, |a, b| b > a);
        if !(increasing && crate::simd::all_finite(t)) {
            if let Some((k, x)) = t.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                return Err(Error::Data(format!("time at sample {} is {x}", k + 1)));
            }
            if let Some((k, (a, b))) = pairs(t).enumerate().find(|(_, (a, b))| b <= a) {
                return Err(Error::Data(format!(
                    "time is not strictly increasing at sample {} ({b} after {a})",
                    k + 2,
                )));
            }
        }
        check("position", y)?;
        if let Some(v) = yd {
            check("velocity", v)?;
        }
        if let Some(v) = ydd {
            check("acceleration", v)?;
        }
        Ok(())
    }
}

impl Trajectory {
    /// Cleans a recorded demonstration whose time stamps [`Trajectory::validate`] would
    /// reject or whose sampling would make resampling invent motion. It
    ///
    /// * **drops** a sample that repeats the one before it exactly (same time, same
    ///   positions and derivatives: loggers that re-send their last sample), and lists it
    ///   in [`Cleaning::dropped`];
    /// * **rejects**, naming the samples: a repeated time stamp with different values (which
    ///   one is right cannot be known), time going back, non-finite values, fewer than
    ///   [`MIN_SAMPLES`] distinct samples, two samples closer than [`MIN_SPACING_FRACTION`]
    ///   of the median spacing (the spline through them gets the slope of their difference
    ///   over a near-zero time), and a gap longer than [`MAX_GAP_FACTOR`] × the median
    ///   spacing (a spline across it would make up the missing movement).
    ///
    /// Irregular sampling within these bounds is kept: learning resamples it
    /// ([`Trajectory::resample`]: not-a-knot splines, and monotone bridges across gaps
    /// longer than [`GAP_FACTOR`] × the median spacing). Nothing else is changed (no
    /// sorting, smoothing or averaging).
    pub fn cleaned(&self) -> Result<(Self, Cleaning)> {
        self.clean_with(|k| format!("sample {}", k + 1))
    }

    /// [`Trajectory::cleaned`] with `label(k)` naming input sample `k` (0-based) in errors.
    pub(crate) fn clean_with(&self, label: impl Fn(usize) -> String) -> Result<(Self, Cleaning)> {
        let d = self.dims();
        let p = self.t.len();
        if d == 0 {
            return Err(Error::Data("no DOF columns".into()));
        }
        let sized = |what: &str, v: Option<&Vec<f64>>| match v {
            Some(v) if v.len() != p * d => Err(Error::Data(format!(
                "{what} has {} values, expected {p} samples × {d} DOFs",
                v.len()
            ))),
            _ => Ok(()),
        };
        sized("position", Some(&self.y))?;
        sized("velocity", self.yd.as_ref())?;
        sized("acceleration", self.ydd.as_ref())?;
        if let Some((k, x)) = self.t.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(Error::Data(format!("time at {} is {x}", label(k))));
        }
        let arrays = [Some(&self.y), self.yd.as_ref(), self.ydd.as_ref()];
        let same_values = |a: usize, b: usize| {
            arrays
                .iter()
                .flatten()
                .all(|v| v.get(a * d..(a + 1) * d) == v.get(b * d..(b + 1) * d))
        };
        let mut keep: Vec<usize> = Vec::with_capacity(p);
        let mut dropped = Vec::new();
        // the last kept sample and its time
        let mut kept: Option<(usize, f64)> = None;
        for (k, &tb) in self.t.iter().enumerate() {
            if let Some((last, ta)) = kept {
                if tb == ta {
                    if same_values(last, k) {
                        dropped.push(k);
                        continue;
                    }
                    return Err(Error::Data(format!(
                        "{} and {} have the same time {tb} s but different values \
                         (cannot tell which is right)",
                        label(last),
                        label(k)
                    )));
                }
                if tb < ta {
                    return Err(Error::Data(format!(
                        "time goes back at {}: {tb} s after {ta} s (sort or split the recording)",
                        label(k)
                    )));
                }
            }
            keep.push(k);
            kept = Some((k, tb));
        }
        // every `k` in `keep` is below `p` and every array has `p · d` values (checked above)
        let pick = |v: &Vec<f64>| -> Vec<f64> {
            keep.iter()
                .flat_map(|&k| v.get(k * d..(k + 1) * d).unwrap_or(&[]).iter().copied())
                .collect()
        };
        // input sample of output sample `i`
        let source = |i: usize| keep.get(i).copied().unwrap_or(i);
        let out = Trajectory {
            names: self.names.clone(),
            t: keep
                .iter()
                .filter_map(|&k| self.t.get(k).copied())
                .collect(),
            y: pick(&self.y),
            yd: self.yd.as_ref().map(pick),
            ydd: self.ydd.as_ref().map(pick),
        };
        if out.len() < MIN_SAMPLES {
            return Err(Error::Data(format!(
                "{} distinct samples; at least {MIN_SAMPLES} are needed",
                out.len()
            )));
        }
        if let Some((k, x)) = out.y.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(Error::Data(format!(
                "position of DOF '{}' at {} is {x}",
                self.name(k % d),
                label(source(k / d)),
            )));
        }
        out.validate()?;
        let h: Vec<f64> = pairs(&out.t).map(|(a, b)| b - a).collect();
        // `validate` leaves ≥ 3 samples, so `h` has ≥ 2 spacings
        let median = median(&h).ok_or_else(|| Error::Data("too few samples".into()))?;
        let (kmin, &min_dt) = h
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .ok_or_else(|| Error::Data("too few samples".into()))?;
        let (kmax, &max_dt) = h
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .ok_or_else(|| Error::Data("too few samples".into()))?;
        if min_dt < MIN_SPACING_FRACTION * median {
            return Err(Error::Data(format!(
                "{} and {} are only {min_dt} s apart, less than {} % of the median spacing \
                 {median} s: near-duplicate time stamps give the interpolating spline the slope \
                 of their difference over a near-zero time; drop one of them",
                label(source(kmin)),
                label(source(kmin + 1)),
                100.0 * MIN_SPACING_FRACTION
            )));
        }
        if max_dt > MAX_GAP_FACTOR * median {
            return Err(Error::Data(format!(
                "gap of {max_dt} s between {} and {} (t = {} … {} s), {:.0}× the median spacing \
                 {median} s (at most {MAX_GAP_FACTOR}×): a spline across it would invent the \
                 missing movement; fill or cut the gap",
                label(source(kmax)),
                label(source(kmax + 1)),
                at(&out.t, kmax),
                at(&out.t, kmax + 1),
                max_dt / median
            )));
        }
        Ok((
            out,
            Cleaning {
                dropped,
                min_dt,
                median_dt: median,
                max_dt,
            },
        ))
    }

    /// Whether samples are spaced by `dt` (to 10⁻⁶ relative).
    pub fn is_uniform(&self, dt: f64) -> bool {
        uniform_times(&self.t, dt)
    }

    /// The gaps in the time stamps, in order: `(t_k, t_{k+1})` of each interval longer than
    /// [`GAP_FACTOR`] × the median spacing (the intervals [`Trajectory::resample`] bridges
    /// monotonically), e.g. to report "a gap of 0.42 s at t = 1.30 s". Empty for a uniform
    /// grid, and always with 3 samples (neither of two spacings exceeds 4 × their mean).
    pub fn gaps(&self) -> Vec<(f64, f64)> {
        gap_intervals(&self.t)
            .into_iter()
            .filter_map(|k| match self.t.get(k..k + 2) {
                Some(&[a, b]) => Some((a, b)),
                _ => None,
            })
            .collect()
    }

    /// The trajectory on the grid `t0, t0 + dt, …` (the last sample clamped to `t_last`),
    /// each column (positions, and velocities and accelerations if given) interpolated
    /// separately:
    ///
    /// * the samples are split into segments at the gaps ([`Trajectory::gaps`]: intervals
    ///   longer than [`GAP_FACTOR`] × the median spacing);
    /// * each segment is interpolated by a not-a-knot cubic spline (which keeps end-point
    ///   curvature, unlike a natural spline); a segment of 3 samples by their parabola, of
    ///   2 by their line. Without gaps this is the one spline through all samples;
    /// * each gap is bridged by a cubic Hermite between the two samples that bound it, with
    ///   the end slopes of the adjacent segments' splines there (a lone sample between gaps
    ///   or at an end: the mean of its secant slopes, 0 if they differ in sign), limited by
    ///   the Fritsch–Carlson rule (a slope against the secant's sign becomes 0, and
    ///   `α² + β² ≤ 9` for `α, β` = slope / secant slope).
    ///
    /// Inside a gap the value therefore stays between the two samples that bound it (the
    /// bridge is monotone, constant if they are equal, and clamped to them against
    /// rounding): no motion is invented across a gap. Position is continuous at a gap's
    /// ends, and velocity is too wherever the limiter leaves the slopes unchanged (it
    /// changes a slope pointing away from the other end, or a too steep one: a kink instead
    /// of an overshoot).
    pub fn resample(&self, dt: f64) -> Result<Self> {
        self.validate()?;
        let dt = crate::error::positive("dt", dt)?;
        let (Some(&t0), Some(&t1)) = (self.t.first(), self.t.last()) else {
            return Err(Error::Data(format!(
                "0 samples; at least {MIN_SAMPLES} are needed"
            )));
        };
        let steps = libm::round((t1 - t0) / dt);
        if !(2.0..5e8).contains(&steps) {
            return Err(Error::Data(format!(
                "duration {} s at dt = {} s gives {} steps (need 2 … 5·10⁸)",
                crate::error::short(t1 - t0),
                crate::error::short(dt),
                crate::error::short(steps)
            )));
        }
        let values = (steps + 1.0) * self.dims() as f64;
        if values > MAX_RESAMPLED_VALUES as f64 {
            return Err(Error::Data(format!(
                "duration {} s at dt = {} s gives {} samples × {} DOFs = {values:.3e} \
                 values after resampling (at most {MAX_RESAMPLED_VALUES}); use a larger dt",
                crate::error::short(t1 - t0),
                crate::error::short(dt),
                steps + 1.0,
                self.dims()
            )));
        }
        let rows = steps as usize + 1;
        let grid: Vec<f64> = (0..rows).map(|k| (t0 + k as f64 * dt).min(t1)).collect();
        let d = self.dims();
        let gaps = gap_intervals(&self.t);
        let interp = |v: &[f64]| -> Vec<f64> {
            let mut out = vec![0.0; rows * d];
            for j in 0..d {
                let col = Self::column(v, d, j);
                let s = Bridged::new(&self.t, &col, &gaps);
                // column `j` of the `rows × d` output (`d > 0` by `validate`)
                for (o, &q) in out.iter_mut().skip(j).step_by(d).zip(&grid) {
                    *o = s.eval(q);
                }
            }
            out
        };
        Ok(Trajectory {
            names: self.names.clone(),
            y: interp(&self.y),
            yd: self.yd.as_deref().map(interp),
            ydd: self.ydd.as_deref().map(interp),
            t: grid,
        })
    }

    /// Fills in missing velocities and accelerations by finite differences on a uniform
    /// grid of step `h`: second-order central differences inside, second-order one-sided
    /// differences at both ends (so a movement that starts at rest keeps `ẏ(0) ≈ 0` and
    /// its true end-point acceleration).
    pub fn differentiate(&mut self, h: f64) {
        let d = self.dims();
        if self.yd.is_none() {
            self.yd = Some(diff1(&self.y, d, h));
        }
        if self.ydd.is_none() {
            self.ydd = Some(diff2(&self.y, d, h));
        }
    }

    /// Onset and end detection (docs/MODEL.md §4): the first and last samples whose speed reaches
    /// `fraction` (the paper: 2 %) of the peak speed. Returns the trimmed piece (time
    /// shifted to start at 0) and τ = 1.05 × its duration. Needs velocities.
    pub fn trim(&self, fraction: f64) -> Result<(Self, f64)> {
        self.validate()?;
        let d = self.dims();
        let yd = self
            .yd
            .as_ref()
            .ok_or_else(|| Error::Data("trimming needs velocities".into()))?;
        let speed: Vec<f64> = yd
            .chunks(d)
            .map(|v| libm::sqrt(v.iter().map(|x| x * x).sum()))
            .collect();
        let peak = speed.iter().copied().fold(0.0, f64::max);
        if peak <= 0.0 {
            return Err(Error::Data("the demonstration does not move".into()));
        }
        let thr = fraction * peak;
        let first = speed.iter().position(|&s| s >= thr).unwrap_or(0);
        let last = speed
            .iter()
            .rposition(|&s| s >= thr)
            .unwrap_or(speed.len() - 1);
        if last < first + MIN_SAMPLES - 1 {
            return Err(Error::Data(format!(
                "after trimming at {:.0} % of peak speed only {} samples remain",
                fraction * 100.0,
                last + 1 - first
            )));
        }
        // `first ≤ last < p` and every array has `p · d` values (`validate`)
        let sizes = || Error::Data("inconsistent trajectory sizes".into());
        let t = self.t.get(first..=last).ok_or_else(sizes)?;
        let t0 = t.first().copied().ok_or_else(sizes)?;
        let cut = |v: &[f64]| {
            v.get(first * d..(last + 1) * d)
                .map(<[f64]>::to_vec)
                .ok_or_else(sizes)
        };
        let tr = Trajectory {
            names: self.names.clone(),
            t: t.iter().map(|t| t - t0).collect(),
            y: cut(&self.y)?,
            yd: self.yd.as_deref().map(cut).transpose()?,
            ydd: self.ydd.as_deref().map(cut).transpose()?,
        };
        let tau = 1.05 * tr.duration();
        Ok((tr, tau))
    }

    /// Period of a rhythmic demonstration on a uniform grid of step `dt`, by Fourier
    /// analysis (docs/MODEL.md §4): the strongest spectral peak of the Hann-windowed,
    /// mean-removed signal (power summed over DOFs); since that peak may be a harmonic,
    /// the candidates `f_p/m` (`m = 1…4`) are fitted by Fourier series up to `2 f_p` and
    /// the highest one whose residual is within 2 % of the total variance of the best is
    /// the fundamental; it is refined by harmonic least squares with up to 8 harmonics.
    /// Needs at least one full period in the demonstration.
    ///
    /// A demonstration of more than [`PERIOD_SEARCH_SAMPLES`] samples is searched on the
    /// means of consecutive blocks of `s` samples (the fewest that leave at most that
    /// many), i.e. on a grid of step `s·dt` whose Nyquist frequency is `1/(2 s dt)`: a
    /// 10⁴ s recording at 1 kHz is searched below 12.8 Hz, in a second instead of minutes
    /// and a gigabyte of FFT buffers.
    pub fn dominant_period(&self, dt: f64) -> Result<f64> {
        self.validate()?;
        let dt = crate::error::positive("dt", dt)?;
        let d = self.dims();
        let p = self.len();
        if p > PERIOD_SEARCH_SAMPLES {
            let s = p.div_ceil(PERIOD_SEARCH_SAMPLES);
            let rows = p.div_ceil(s);
            let mut y = Vec::with_capacity(rows * d);
            for block in self.y.chunks(s * d) {
                let n = (block.len() / d).max(1) as f64;
                for j in 0..d {
                    let sum: f64 = block.iter().skip(j).step_by(d).sum();
                    y.push(sum / n);
                }
            }
            let coarse = Trajectory {
                names: self.names.clone(),
                t: (0..rows).map(|k| (k * s) as f64 * dt).collect(),
                y,
                yd: None,
                ydd: None,
            };
            return coarse.dominant_period(dt * s as f64);
        }
        let cols: Vec<Vec<f64>> = (0..d)
            .map(|j| {
                let c = Self::column(&self.y, d, j);
                let mean = c.iter().sum::<f64>() / p as f64;
                c.iter()
                    .enumerate()
                    .map(|(k, v)| (v - mean) * hann(k, p))
                    .collect()
            })
            .collect();
        let m = (4 * p).next_power_of_two();
        let mut power = vec![0.0; m / 2];
        for c in &cols {
            let mut re = vec![0.0; m];
            let mut im = vec![0.0; m];
            // `m ≥ 4p`: the whole column fits, zero-padded
            for (r, &v) in re.iter_mut().zip(c) {
                *r = v;
            }
            fft(&mut re, &mut im);
            for ((pk, r), i) in power.iter_mut().zip(&re).zip(&im) {
                *pk += r * r + i * i;
            }
        }
        let k_min = libm::ceil(m as f64 / p as f64) as usize;
        let (kp, &pp) = power
            .iter()
            .enumerate()
            .skip(k_min.max(1))
            .max_by(|a, b| a.1.total_cmp(b.1))
            .ok_or_else(|| Error::Data("too short to find a period".into()))?;
        if pp <= 1e-300 {
            return Err(Error::Data(
                "the demonstration is constant: no period to find".into(),
            ));
        }
        let bin = 1.0 / (m as f64 * dt);
        let score = |f: f64, harmonics: usize| -> f64 {
            (1..=harmonics)
                .map(|h| dtft_power(&cols, h as f64 * f, dt))
                .sum()
        };
        let fp = golden_max(
            |f| score(f, 1),
            (kp as f64 - 1.0) * bin,
            (kp as f64 + 1.0) * bin,
        );
        // the least-squares refinement runs on a block-averaged copy of ≤ 1024 samples
        let stride = p.div_ceil(1024).max(1);
        let raw: Vec<Vec<f64>> = (0..d)
            .map(|j| {
                Self::column(&self.y, d, j)
                    .chunks(stride)
                    .map(|c| c.iter().sum::<f64>() / c.len() as f64)
                    .collect()
            })
            .collect();
        let dt_ls = dt * stride as f64;
        let total: f64 = raw
            .iter()
            .map(|c| {
                let mean = c.iter().sum::<f64>() / c.len().max(1) as f64;
                c.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>()
            })
            .sum();
        let rss_h =
            |f: f64, h: usize| -> f64 { raw.iter().map(|c| harmonic_rss(c, f, dt_ls, h)).sum() };
        let f_lowest = 1.0 / (p as f64 * dt);
        // The strongest peak may be a harmonic. Candidates fp/m (m = 1…4) are compared by
        // the residual of their Fourier series up to 2·fp; the highest candidate within 2 %
        // of the total variance of the best one is the fundamental.
        let cands: Vec<(f64, f64)> = (1..=4usize)
            .map(|m| {
                let c = fp / m as f64;
                let h = 2 * m;
                let f = golden_max(|f| -rss_h(f, h), c - bin / m as f64, c + bin / m as f64);
                (f, rss_h(f, h))
            })
            .filter(|(f, _)| *f >= f_lowest * 0.999)
            .collect();
        let best = cands.iter().map(|c| c.1).fold(f64::INFINITY, f64::min);
        let f0 = cands
            .iter()
            .find(|c| c.1 <= best + 0.02 * total)
            .map_or(fp, |c| c.0);
        // refine: harmonic least squares (no window leakage), grid then golden section
        let nyquist = 0.5 / dt;
        let harmonics = ((0.8 * nyquist / f0) as usize).clamp(1, 8);
        let rss = |f: f64| rss_h(f, harmonics);
        let (lo, hi) = ((f0 - 2.0 * bin).max(0.5 * f_lowest), f0 + 2.0 * bin);
        let steps = 20;
        let h = (hi - lo) / steps as f64;
        let best = (0..=steps)
            .map(|k| {
                let f = lo + k as f64 * h;
                (f, rss(f))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map_or(f0, |b| b.0);
        let f = golden_max_n(|f| -rss(f), best - h, best + h, 40);
        if !(f.is_finite() && f > 0.0) {
            return Err(Error::Data("could not find a period".into()));
        }
        Ok(1.0 / f)
    }
}

fn hann(k: usize, p: usize) -> f64 {
    0.5 - 0.5 * libm::cos(2.0 * PI * k as f64 / (p - 1).max(1) as f64)
}

fn dtft_power(cols: &[Vec<f64>], f: f64, dt: f64) -> f64 {
    let w = 2.0 * PI * f * dt;
    let (c1, s1) = (libm::cos(w), libm::sin(w));
    let mut total = 0.0;
    for col in cols {
        // rotate a unit phasor instead of calling sin/cos per sample
        let (mut c, mut s) = (1.0, 0.0);
        let (mut re, mut im) = (0.0, 0.0);
        for (k, v) in col.iter().enumerate() {
            re += v * c;
            im -= v * s;
            let nc = c * c1 - s * s1;
            s = s * c1 + c * s1;
            c = nc;
            if k % 1024 == 1023 {
                let r = libm::sqrt(c * c + s * s);
                c /= r;
                s /= r;
            }
        }
        total += re * re + im * im;
    }
    total
}

/// Most basis functions of [`harmonic_rss`] (8 harmonics).
const MAXB: usize = 17;

/// Residual sum of squares of the least-squares fit of `a0 + Σ_h a_h cos(2πhft) + b_h sin(2πhft)`.
fn harmonic_rss(y: &[f64], f: f64, dt: f64, harmonics: usize) -> f64 {
    let nb = (2 * harmonics + 1).min(MAXB);
    let mut a = [[0.0f64; MAXB]; MAXB];
    let mut b = [0.0f64; MAXB];
    let mut yy = 0.0;
    let w = 2.0 * PI * f * dt;
    let (c1, s1) = (libm::cos(w), libm::sin(w));
    let (mut c, mut s) = (1.0f64, 0.0f64);
    let mut phi = [0.0f64; MAXB];
    for (k, &v) in y.iter().enumerate() {
        if k % 256 == 0 {
            let ang = w * k as f64;
            c = libm::cos(ang);
            s = libm::sin(ang);
        }
        let [phi0, rest @ ..] = &mut phi;
        *phi0 = 1.0;
        // cos(hθ), sin(hθ) by the angle-addition recurrence from (c, s)
        let (mut ch, mut sh) = (c, s);
        for pair in rest.chunks_exact_mut(2).take((nb - 1) / 2) {
            if let [pc, ps] = pair {
                *pc = ch;
                *ps = sh;
            }
            let nc = ch * c - sh * s;
            sh = sh * c + ch * s;
            ch = nc;
        }
        // b += φ v (the normal matrix needs no pass over the data, see below)
        for (bi, &pi) in b.iter_mut().zip(&phi).take(nb) {
            *bi += pi * v;
        }
        yy += v * v;
        let nc = c * c1 - s * s1;
        s = s * c1 + c * s1;
        c = nc;
    }
    // On the uniform grid the normal matrix A = Σ φφᵀ has closed-form entries: products
    // of cos(iθ), sin(jθ) are ½ (cos or sin of (i ± j)θ), and Σ_k cos(mθk), Σ_k sin(mθk)
    // are geometric series.
    let pn = y.len() as f64;
    let mut cs = [(0.0f64, 0.0f64); 2 * MAXB];
    for (m, v) in cs.iter_mut().enumerate() {
        let u = 0.5 * m as f64 * w;
        let su = libm::sin(u);
        *v = if libm::fabs(su) < 1e-12 {
            // mθ ≈ 2πn: every term is 1 (cos) or 0 (sin)
            (pn, 0.0)
        } else {
            let r = libm::sin(pn * u) / su;
            let at = (pn - 1.0) * u;
            (r * libm::cos(at), r * libm::sin(at))
        };
    }
    let cm = |m: usize| cs.get(m).map_or(0.0, |v| v.0);
    // Σ sin(mθk) for a signed m
    let sm = |m: isize| {
        let v = cs.get(m.unsigned_abs()).map_or(0.0, |v| v.1);
        if m < 0 {
            -v
        } else {
            v
        }
    };
    // basis function i: 0 → 1, 2h − 1 → cos(hθ), 2h → sin(hθ)
    let kind = |i: usize| -> (bool, isize) { (i % 2 == 1, i.div_ceil(2) as isize) };
    for (i, ai) in a.iter_mut().enumerate().take(nb) {
        for (j, aij) in ai.iter_mut().enumerate().take(i + 1) {
            let ((ci, hi), (cj, hj)) = (kind(i), kind(j));
            let (plus, minus) = ((hi + hj).unsigned_abs(), (hi - hj).unsigned_abs());
            *aij = match (i == 0 || ci, j == 0 || cj) {
                // cos·cos (the constant is cos(0θ))
                (true, true) => 0.5 * (cm(minus) + cm(plus)),
                // sin·sin
                (false, false) => 0.5 * (cm(minus) - cm(plus)),
                // sin(hi θ)·cos(hj θ) = ½ (sin((hi + hj)θ) + sin((hi − hj)θ))
                (false, true) => 0.5 * (sm(hi + hj) + sm(hi - hj)),
                // cos(hi θ)·sin(hj θ)
                (true, false) => 0.5 * (sm(hi + hj) - sm(hi - hj)),
            };
        }
    }
    yy - cholesky_btab(&a, &b, nb)
}

/// `bᵀ A⁻¹ b` for the symmetric positive semi-definite leading `nb × nb` block of `A`
/// (lower triangle given), by nalgebra's Cholesky factorization `A + εI = L Lᵀ`
/// (`ε = 10⁻¹² tr A`): `|L⁻¹ b|²`; 0 when even the ridged block is not positive definite.
// in bounds: every index is below `nb`, clamped to `MAXB` (the arrays' size) on entry
#[allow(clippy::indexing_slicing)]
fn cholesky_btab(a: &[[f64; MAXB]; MAXB], b: &[f64; MAXB], nb: usize) -> f64 {
    let nb = nb.min(MAXB);
    let ridge = 1e-12 * (0..nb).map(|i| a[i][i]).sum::<f64>();
    let m = nalgebra::DMatrix::from_fn(nb, nb, |i, j| {
        if i == j {
            a[i][i] + ridge
        } else {
            a[i.max(j)][i.min(j)]
        }
    });
    let Some(chol) = m.cholesky() else {
        return 0.0;
    };
    let mut z = nalgebra::DVector::from_column_slice(&b[..nb]);
    if !chol.l_dirty().solve_lower_triangular_mut(&mut z) {
        return 0.0;
    }
    z.norm_squared()
}

fn golden_max(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    golden_max_n(f, a, b, 24)
}

fn golden_max_n(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64, iterations: usize) -> f64 {
    a = a.max(1e-12);
    if b <= a {
        return a;
    }
    let g = 0.5 * (libm::sqrt(5.0) - 1.0);
    let mut x1 = b - g * (b - a);
    let mut x2 = a + g * (b - a);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..iterations {
        if f1 < f2 {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + g * (b - a);
            f2 = f(x2);
        } else {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - g * (b - a);
            f1 = f(x1);
        }
    }
    0.5 * (a + b)
}

/// In-place iterative radix-2 FFT; lengths must be powers of two.
fn fft(re: &mut [f64], im: &mut [f64]) {
    let n = re.len();
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        let ang = -2.0 * PI / len as f64;
        let (wr, wi) = (libm::cos(ang), libm::sin(ang));
        for (rc, ic) in re.chunks_exact_mut(len).zip(im.chunks_exact_mut(len)) {
            // butterflies between the halves `a` and `b` of each block
            let (ra, rb) = rc.split_at_mut(len / 2);
            let (ia, ib) = ic.split_at_mut(len / 2);
            let (mut cr, mut ci) = (1.0, 0.0);
            for (((ra, rb), ia), ib) in ra.iter_mut().zip(rb).zip(ia).zip(ib) {
                let tr = *rb * cr - *ib * ci;
                let ti = *rb * ci + *ib * cr;
                *rb = *ra - tr;
                *ib = *ia - ti;
                *ra += tr;
                *ia += ti;
                let ncr = cr * wr - ci * wi;
                ci = cr * wi + ci * wr;
                cr = ncr;
            }
        }
        len <<= 1;
    }
}

/// First derivative, second order everywhere (see [`Trajectory::differentiate`]).
pub(crate) fn diff1(y: &[f64], d: usize, h: f64) -> Vec<f64> {
    let p = y.len() / d.max(1);
    let mut out = vec![0.0; y.len()];
    if p < 3 || d == 0 {
        return out;
    }
    // sample `k` (empty past the end; `p ≥ 3` rows exist)
    let row = |k: usize| y.get(k * d..(k + 1) * d).unwrap_or(&[]);
    let l = p - 1;
    let mut rows = out.chunks_exact_mut(d);
    if let Some(o) = rows.next() {
        for (((o, a), b), c) in o.iter_mut().zip(row(0)).zip(row(1)).zip(row(2)) {
            *o = (-3.0 * a + 4.0 * b - c) / (2.0 * h);
        }
    }
    if let Some(o) = rows.next_back() {
        for (((o, a), b), c) in o.iter_mut().zip(row(l)).zip(row(l - 1)).zip(row(l - 2)) {
            *o = (3.0 * a - 4.0 * b + c) / (2.0 * h);
        }
    }
    drop(rows);
    // rows 1 … p − 2 from their neighbours k − 1 and k + 1: one flat loop over the
    // values d … len − d (it vectorizes), a multiply instead of a division
    let inv = 0.5 / h;
    for ((o, a), b) in out.iter_mut().skip(d).zip(y).zip(y.iter().skip(2 * d)) {
        *o = (b - a) * inv;
    }
    out
}

/// Second derivative, second order everywhere (needs 4 samples at the ends; with 3 the
/// interior value is repeated).
pub(crate) fn diff2(y: &[f64], d: usize, h: f64) -> Vec<f64> {
    let p = y.len() / d.max(1);
    let mut out = vec![0.0; y.len()];
    if p < 3 || d == 0 {
        return out;
    }
    let h2 = h * h;
    let inv_h2 = 1.0 / h2;
    // sample `k` (empty past the end; `p ≥ 3` rows exist)
    let row = |k: usize| y.get(k * d..(k + 1) * d).unwrap_or(&[]);
    let l = p - 1;
    // rows 1 … p − 2 from k − 1, k and k + 1, as one flat loop (see `diff1`)
    let each = out.iter_mut().skip(d).zip(y).zip(y.iter().skip(d));
    for (((o, a), b), c) in each.zip(y.iter().skip(2 * d)) {
        *o = (c - 2.0 * b + a) * inv_h2;
    }
    let mut rows = out.chunks_exact_mut(d);
    if p >= 4 {
        if let Some(o) = rows.next() {
            let (y0, y1, y2, y3) = (row(0), row(1), row(2), row(3));
            for ((((o, a), b), c), e) in o.iter_mut().zip(y0).zip(y1).zip(y2).zip(y3) {
                *o = (2.0 * a - 5.0 * b + 4.0 * c - e) / h2;
            }
        }
        if let Some(o) = rows.next_back() {
            let (y0, y1, y2, y3) = (row(l), row(l - 1), row(l - 2), row(l - 3));
            for ((((o, a), b), c), e) in o.iter_mut().zip(y0).zip(y1).zip(y2).zip(y3) {
                *o = (2.0 * a - 5.0 * b + 4.0 * c - e) / h2;
            }
        }
    } else if let (Some(first), Some(interior), Some(last)) =
        (rows.next(), rows.next(), rows.next())
    {
        first.copy_from_slice(interior);
        last.copy_from_slice(interior);
    }
    out
}

/// Cubic spline with not-a-knot end conditions (quadratic for 3 points).
struct Spline<'a> {
    t: &'a [f64],
    y: Vec<f64>,
    m: Vec<f64>,
}

impl<'a> Spline<'a> {
    fn new(t: &'a [f64], y: &[f64]) -> Self {
        let n = t.len();
        let h: Vec<f64> = pairs(t).map(|(a, b)| b - a).collect();
        let delta: Vec<f64> = pairs(y).zip(&h).map(|((a, b), h)| (b - a) / h).collect();
        let m = match (h.as_slice(), h.as_slice(), delta.as_slice()) {
            (&[h0, h1], _, &[d0, d1]) if n == 3 => {
                let c = 2.0 * (d1 - d0) / (h0 + h1);
                vec![c; n]
            }
            (&[h0, h1, ..], &[.., hp, hl], _) if n >= 4 => {
                // unknowns M1..M_{n-2}; tridiagonal a (sub), b (diag), c (super), r (rhs),
                // row e from the spacings and slopes e and e + 1
                let k = n - 2;
                let (mut a, mut b, mut c, mut r) = (
                    Vec::with_capacity(k),
                    Vec::with_capacity(k),
                    Vec::with_capacity(k),
                    Vec::with_capacity(k),
                );
                for ((hm, hi), (dm, di)) in pairs(&h).zip(pairs(&delta)) {
                    a.push(hm);
                    b.push(2.0 * (hm + hi));
                    c.push(hi);
                    r.push(6.0 * (di - dm));
                }
                // not-a-knot: M0 = ((h0+h1) M1 − h0 M2)/h1, and mirrored at the end
                if let (Some(b0), Some(c0)) = (b.first_mut(), c.first_mut()) {
                    *b0 += h0 * (h0 + h1) / h1;
                    *c0 -= h0 * h0 / h1;
                }
                if let (Some(bl), Some(al)) = (b.last_mut(), a.last_mut()) {
                    *bl += hl * (hl + hp) / hp;
                    *al -= hl * hl / hp;
                }
                // Thomas algorithm: forward elimination, carrying row e − 1
                let mut prev: Option<(f64, f64, f64)> = None;
                for (((&ae, be), &ce), re) in a.iter().zip(&mut b).zip(&c).zip(&mut r) {
                    if let Some((bp, cp, rp)) = prev {
                        let w = ae / bp;
                        *be -= w * cp;
                        *re -= w * rp;
                    }
                    prev = Some((*be, ce, *re));
                }
                // back substitution, carrying sol[e + 1]
                let mut sol = vec![0.0; k];
                let mut next: Option<f64> = None;
                for (((s, &re), &ce), &be) in sol.iter_mut().zip(&r).zip(&c).zip(&b).rev() {
                    *s = match next {
                        None => re / be,
                        Some(sn) => (re - ce * sn) / be,
                    };
                    next = Some(*s);
                }
                match (sol.as_slice(), sol.as_slice()) {
                    (&[m1, m2, ..], &[.., mp, ml]) => {
                        let m0 = ((h0 + h1) * m1 - h0 * m2) / h1;
                        let mn = ((hl + hp) * ml - hl * mp) / hp;
                        core::iter::once(m0)
                            .chain(sol.iter().copied())
                            .chain(core::iter::once(mn))
                            .collect()
                    }
                    _ => vec![0.0; n],
                }
            }
            _ => vec![0.0; n],
        };
        Spline {
            t,
            y: y.to_vec(),
            m,
        }
    }

    fn eval(&self, q: f64) -> f64 {
        let t = self.t;
        let n = t.len();
        // the interval [t_i, t_{i+1}] holding q, clamped to the first and last
        let i = t
            .partition_point(|&x| x <= q)
            .saturating_sub(1)
            .min(n.saturating_sub(2));
        match (t.get(i..i + 2), self.y.get(i..i + 2), self.m.get(i..i + 2)) {
            (Some(&[ti, tj]), Some(&[yi, yj]), Some(&[mi, mj])) => {
                let h = tj - ti;
                let (a, b) = (tj - q, q - ti);
                mi * a * a * a / (6.0 * h)
                    + mj * b * b * b / (6.0 * h)
                    + (yi / h - mi * h / 6.0) * a
                    + (yj / h - mj * h / 6.0) * b
            }
            _ => f64::NAN,
        }
    }

    /// Slopes `S'` at the first and the last point, from the second derivatives `M` on the
    /// end intervals: `δ − h (2M₀ + M₁)/6` and `δ + h (2Mₙ + Mₙ₋₁)/6`; `None` below 2 points.
    fn end_slopes(&self) -> Option<(f64, f64)> {
        let first = match (self.t, self.y.as_slice(), self.m.as_slice()) {
            (&[t0, t1, ..], &[y0, y1, ..], &[m0, m1, ..]) => {
                let h = t1 - t0;
                (y1 - y0) / h - h * (2.0 * m0 + m1) / 6.0
            }
            _ => return None,
        };
        let last = match (self.t, self.y.as_slice(), self.m.as_slice()) {
            (&[.., tp, tl], &[.., yp, yl], &[.., mp, ml]) => {
                let h = tl - tp;
                (yl - yp) / h + h * (2.0 * ml + mp) / 6.0
            }
            _ => return None,
        };
        Some((first, last))
    }
}

/// End slopes `(m0, m1)` of a cubic Hermite on an interval of secant slope `delta`, limited
/// by the Fritsch–Carlson rule so that it is monotone: both 0 if `delta` is 0, a slope of
/// the other sign 0, and `(α, β) = (m0, m1)/delta` scaled onto the circle `α² + β² = 9`
/// when outside it.
fn fritsch_carlson(delta: f64, m0: f64, m1: f64) -> (f64, f64) {
    if delta == 0.0 || !delta.is_finite() {
        return (0.0, 0.0);
    }
    // `m · δ > 0` is false for NaN too
    let signed = |m: f64| if m * delta > 0.0 { m } else { 0.0 };
    let (m0, m1) = (signed(m0), signed(m1));
    let (a, b) = (m0 / delta, m1 / delta);
    let r2 = a * a + b * b;
    // scaled only when outside the circle, so that kept slopes stay exact
    let (m0, m1) = if r2 > 9.0 {
        let s = 3.0 / libm::sqrt(r2);
        (s * m0, s * m1)
    } else {
        (m0, m1)
    };
    if m0.is_finite() && m1.is_finite() {
        (m0, m1)
    } else {
        (0.0, 0.0)
    }
}

/// The cubic Hermite on `[t0, t1]` from `y0` with slope `m0` to `y1` with slope `m1`, at
/// `q`, clamped to `[min, max]` of `y0, y1` (against rounding; exactly `y0` if `y0 = y1`).
fn hermite((t0, t1): (f64, f64), (y0, y1): (f64, f64), (m0, m1): (f64, f64), q: f64) -> f64 {
    if y0 == y1 {
        return y0;
    }
    let h = t1 - t0;
    let s = (q - t0) / h;
    let r = 1.0 - s;
    let v = y0 * (1.0 + 2.0 * s) * r * r + h * m0 * s * r * r + y1 * s * s * (3.0 - 2.0 * s)
        - h * m1 * s * s * r;
    v.max(y0.min(y1)).min(y0.max(y1))
}

/// One column as [`Trajectory::resample`] interpolates it: a [`Spline`] on each segment
/// between gaps, a Fritsch–Carlson-limited cubic Hermite across each gap.
struct Bridged<'a> {
    t: &'a [f64],
    y: &'a [f64],
    /// Intervals that are gaps, increasing ([`gap_intervals`]).
    gaps: &'a [usize],
    /// Spline of segment `s`: from the sample after gap `s − 1` to the first of gap `s`.
    splines: Vec<Spline<'a>>,
    /// Limited end slopes of the bridge across each gap.
    slopes: Vec<(f64, f64)>,
}

impl<'a> Bridged<'a> {
    fn new(t: &'a [f64], y: &'a [f64], gaps: &'a [usize]) -> Self {
        // first and last sample of each segment
        let bounds: Vec<(usize, usize)> = core::iter::once(0)
            .chain(gaps.iter().map(|&g| g + 1))
            .zip(
                gaps.iter()
                    .copied()
                    .chain(core::iter::once(t.len().saturating_sub(1))),
            )
            .collect();
        let splines: Vec<Spline<'a>> = bounds
            .iter()
            .map(|&(a, b)| Spline::new(t.get(a..=b).unwrap_or(&[]), y.get(a..=b).unwrap_or(&[])))
            .collect();
        if gaps.is_empty() {
            return Bridged {
                t,
                y,
                gaps,
                splines,
                slopes: Vec::new(),
            };
        }
        // secant slope of interval `k`
        let secant = |k: usize| match (t.get(k..k + 2), y.get(k..k + 2)) {
            (Some(&[ta, tb]), Some(&[ya, yb])) => Some((yb - ya) / (tb - ta)),
            _ => None,
        };
        // slopes at the first and last sample of each segment; a lone sample gets the mean
        // of its secant slopes (0 at an extremum), or its one secant slope at an end
        let ends: Vec<(f64, f64)> = bounds
            .iter()
            .zip(&splines)
            .map(|(&(a, b), s)| {
                if a == b {
                    let m = match (a.checked_sub(1).and_then(secant), secant(a)) {
                        (Some(l), Some(r)) if l * r > 0.0 => 0.5 * (l + r),
                        (Some(v), None) | (None, Some(v)) => v,
                        _ => 0.0,
                    };
                    (m, m)
                } else {
                    s.end_slopes().unwrap_or((0.0, 0.0))
                }
            })
            .collect();
        // gap `g` runs from the end of segment `g` to the start of segment `g + 1`
        let mut slopes: Vec<(f64, f64)> = gaps
            .iter()
            .zip(pairs_of(&ends))
            .map(|(&g, (left, right))| fritsch_carlson(secant(g).unwrap_or(0.0), left.1, right.0))
            .collect();
        // a lone sample between two gaps: the smaller of its two limited slopes on both
        // sides (same sign, so both bridges stay monotone), so that velocity is continuous
        for (s, &(a, b)) in bounds.iter().enumerate().skip(1) {
            if a != b {
                continue;
            }
            if let (Some(&(_, l)), Some(&(r, _))) = (slopes.get(s - 1), slopes.get(s)) {
                let m = if libm::fabs(l) < libm::fabs(r) { l } else { r };
                if let Some(v) = slopes.get_mut(s - 1) {
                    v.1 = m;
                }
                if let Some(v) = slopes.get_mut(s) {
                    v.0 = m;
                }
            }
        }
        Bridged {
            t,
            y,
            gaps,
            splines,
            slopes,
        }
    }

    fn eval(&self, q: f64) -> f64 {
        let Some(first) = self.splines.first() else {
            return f64::NAN;
        };
        if self.gaps.is_empty() {
            return first.eval(q);
        }
        let t = self.t;
        // the interval [t_i, t_{i+1}] holding q, clamped as in `Spline::eval`
        let i = t
            .partition_point(|&x| x <= q)
            .saturating_sub(1)
            .min(t.len().saturating_sub(2));
        match self.gaps.binary_search(&i) {
            Ok(g) => match (t.get(i..i + 2), self.y.get(i..i + 2), self.slopes.get(g)) {
                (Some(&[t0, t1]), Some(&[y0, y1]), Some(&m)) => hermite((t0, t1), (y0, y1), m, q),
                _ => f64::NAN,
            },
            // `s` gaps before interval `i`: it lies in segment `s`
            Err(s) => self.splines.get(s).map_or(f64::NAN, |sp| sp.eval(q)),
        }
    }
}

/// Consecutive pairs of `v`, by reference.
fn pairs_of<T>(v: &[T]) -> impl Iterator<Item = (&T, &T)> + '_ {
    v.iter().zip(v.iter().skip(1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spline_reproduces_cubics_exactly() {
        // not-a-knot reproduces any cubic, on a non-uniform grid
        let t: Vec<f64> = [0.0, 0.1, 0.25, 0.3, 0.55, 0.7, 1.0].to_vec();
        let f = |x: f64| 1.0 - 2.0 * x + 3.0 * x * x - 4.0 * x * x * x;
        let y: Vec<f64> = t.iter().map(|&x| f(x)).collect();
        let s = Spline::new(&t, &y);
        for k in 0..=100 {
            let q = k as f64 / 100.0;
            assert!((s.eval(q) - f(q)).abs() < 1e-12, "q={q}");
        }
    }

    #[test]
    fn derivatives_are_exact_for_quadratics_at_the_ends() {
        let h = 0.01;
        let y: Vec<f64> = (0..20)
            .map(|k| {
                let t = k as f64 * h;
                2.0 + 3.0 * t - 5.0 * t * t
            })
            .collect();
        let v = diff1(&y, 1, h);
        let a = diff2(&y, 1, h);
        for k in 0..20 {
            let t = k as f64 * h;
            assert!((v[k] - (3.0 - 10.0 * t)).abs() < 1e-9);
            assert!((a[k] + 10.0).abs() < 1e-6);
        }
    }

    #[test]
    fn period_of_figure_3_signal() {
        let dt = 0.001;
        for dur in [1.5, 2.0, 3.0, 3.3, 5.0] {
            let tr = crate::demos::figure3_demo(dt, dur).unwrap();
            let p = tr.dominant_period(dt).unwrap();
            assert!((p - 1.0).abs() < 0.005 * 1.0, "duration {dur}: period {p}");
        }
    }

    #[test]
    fn period_of_a_long_recording_from_block_means() {
        // more than PERIOD_SEARCH_SAMPLES samples: searched on means of 2 and of 5 samples,
        // two DOFs, an irrational period (the same bound as the Figure 3 signal)
        let dt = 0.001;
        for dur in [300.0, 1100.0] {
            let tr = Trajectory::from_fn(2, dt, dur, |t, y| {
                let w = 2.0 * PI * t / 0.77;
                y[0] = libm::sin(w) + 0.25 * libm::cos(2.0 * w + 0.77);
                y[1] = 0.5 * libm::cos(w + 1.0);
            })
            .unwrap();
            assert!(tr.len() > PERIOD_SEARCH_SAMPLES);
            let p = tr.dominant_period(dt).unwrap();
            assert!(
                (p - 0.77).abs() < 0.005 * 0.77,
                "duration {dur}: period {p}"
            );
        }
    }

    #[test]
    fn period_prefers_the_fundamental_over_a_strong_harmonic() {
        let dt = 0.002;
        let tr = Trajectory::from_fn(2, dt, 6.0, |t, y| {
            y[0] = 0.3 * libm::sin(2.0 * PI * 0.5 * t) + libm::sin(2.0 * PI * 1.0 * t);
            y[1] = 0.5 * libm::cos(2.0 * PI * 1.5 * t);
        })
        .unwrap();
        let p = tr.dominant_period(dt).unwrap();
        assert!((p - 2.0).abs() < 0.01, "period {p}");
    }

    #[test]
    fn validation_names_the_problem() {
        let e = Trajectory::new(vec![0.0, 1.0, 1.0], vec![0.0; 3], 1).unwrap_err();
        assert!(
            e.to_string().contains("strictly increasing at sample 3"),
            "{e}"
        );
        let e = Trajectory::new(vec![0.0, 1.0], vec![0.0; 2], 1).unwrap_err();
        assert!(e.to_string().contains("at least 3"), "{e}");
        let e = Trajectory::new(vec![0.0, 1.0, 2.0], vec![0.0, f64::NAN, 0.0], 1).unwrap_err();
        assert!(e.to_string().contains("sample 2"), "{e}");
    }

    // ---- resampling across gaps -------------------------------------------------------

    use crate::demos::min_jerk;

    /// The samples `t`, `f(t)` as a 1-DOF trajectory.
    fn sampled(t: &[f64], f: impl Fn(f64) -> f64) -> Trajectory {
        Trajectory::new(t.to_vec(), t.iter().map(|&t| f(t)).collect(), 1).unwrap()
    }

    /// Times `k · dt` for `k` in `0..=n` except those in `missing`.
    fn grid_without(dt: f64, n: usize, missing: core::ops::Range<usize>) -> Vec<f64> {
        (0..=n)
            .filter(|k| !missing.contains(k))
            .map(|k| k as f64 * dt)
            .collect()
    }

    /// Checks, for DOF 0 of `tr` resampled as `r`: every grid value inside a gap lies within
    /// the two samples that bound it, and every value is finite. Returns how many grid
    /// points fell inside gaps.
    fn assert_bridged_within(tr: &Trajectory, r: &Trajectory) -> usize {
        let d = tr.dims();
        assert!(r.y.iter().all(|v| v.is_finite()));
        let mut inside = 0;
        for (a, b) in tr.gaps() {
            let ka = tr.t.iter().position(|&t| t == a).unwrap();
            let (ya, yb) = (tr.y[ka * d], tr.y[(ka + 1) * d]);
            let (lo, hi) = (ya.min(yb), ya.max(yb));
            for (k, &q) in r.t.iter().enumerate() {
                if q > a && q < b {
                    let v = r.y[k * d];
                    assert!(
                        lo <= v && v <= hi,
                        "gap {a}…{b}: {v} at {q} outside [{lo}, {hi}]"
                    );
                    inside += 1;
                }
            }
        }
        inside
    }

    /// Change of the first difference `(y[k+1] − y[k]) / dt` across the grid point `k`
    /// within `dt / 2` of time `at` (a 1-DOF trajectory).
    fn slope_jump(r: &Trajectory, dt: f64, at: f64) -> f64 {
        let k = r.t.iter().position(|&q| (q - at).abs() < 0.5 * dt).unwrap();
        let y = &r.y;
        ((y[k + 1] - y[k]) / dt - (y[k] - y[k - 1]) / dt).abs()
    }

    #[test]
    fn resample_without_gaps_is_the_spline_bit_for_bit() {
        // ±40 % jitter on a 10 ms grid: spacings 2–18 ms, none over 4 × the median
        let mut rng = 7u64;
        let mut rand = move || {
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        let t: Vec<f64> = (0..=150)
            .map(|k| {
                (k as f64
                    + if k % 150 == 0 {
                        0.0
                    } else {
                        0.8 * (rand() - 0.5)
                    })
                    * 0.01
            })
            .collect();
        let f = |t: f64| [min_jerk(t / 1.5), libm::sin(3.0 * t) + 0.2 * t * t];
        let y: Vec<f64> = t.iter().flat_map(|&t| f(t)).collect();
        let mut tr = Trajectory::new(t.clone(), y, 2).unwrap();
        tr.yd = Some(t.iter().flat_map(|&t| [t, libm::cos(5.0 * t)]).collect());
        assert!(!tr.is_uniform(0.01));
        assert!(tr.gaps().is_empty());
        let (lo, hi) = pairs(&t).fold((f64::MAX, 0.0f64), |(lo, hi), (a, b)| {
            (lo.min(b - a), hi.max(b - a))
        });
        assert!(hi > 3.0 * lo, "spacings {lo} … {hi}: not irregular enough");
        let r = tr.resample(0.001).unwrap();
        // the old path: one spline through all samples of each column
        for (values, out) in [
            (&tr.y, &r.y),
            (tr.yd.as_ref().unwrap(), r.yd.as_ref().unwrap()),
        ] {
            for j in 0..2 {
                let col = Trajectory::column(values, 2, j);
                let s = Spline::new(&t, &col);
                for (k, &q) in r.t.iter().enumerate() {
                    assert_eq!(
                        out[k * 2 + j].to_bits(),
                        s.eval(q).to_bits(),
                        "DOF {j} at {q}"
                    );
                }
            }
        }
    }

    #[test]
    fn resample_does_not_overshoot_across_a_gap() {
        // a fast reach (0 → 1 in 0.3 s) at 100 Hz; the samples 0.27 … 0.34 s are lost, so
        // the gap 0.26 → 0.35 s (9 × the median spacing, which `cleaned` accepts) covers
        // the stop: the data say it rises from 0.981 to 1 there
        let t = grid_without(0.01, 150, 27..35);
        let f = |t: f64| min_jerk(t / 0.3);
        let tr = sampled(&t, f);
        assert_eq!(tr.gaps().len(), 1);
        let (a, b) = tr.gaps()[0];
        assert!(
            (a - 0.26).abs() < 1e-12 && (b - 0.35).abs() < 1e-12,
            "{a} … {b}"
        );
        assert!(tr.cleaned().is_ok());
        let (ya, yb) = (f(a), f(b));
        let r = tr.resample(0.001).unwrap();
        // the old spline through all samples overshoots the end value inside the gap
        let old = Spline::new(&tr.t, &tr.y);
        let over = |v: f64| (v - ya.max(yb)).max(ya.min(yb) - v).max(0.0);
        let mut old_over = 0.0f64;
        let mut new_over = 0.0f64;
        for (&q, &v) in r.t.iter().zip(&r.y) {
            if q > a && q < b {
                old_over = old_over.max(over(old.eval(q)));
                new_over = new_over.max(over(v));
            }
        }
        println!(
            "gap {a} … {b} s (samples {ya:.5} … {yb:.5}): old spline overshoots by \
             {old_over:.3e}, the bridge by {new_over:.3e}"
        );
        assert!(
            old_over > 5e-3,
            "the old spline should overshoot: {old_over}"
        );
        assert_eq!(new_over, 0.0);
        assert!(assert_bridged_within(&tr, &r) > 80);
        // the bridge is monotone like the data
        let inside: Vec<f64> =
            r.t.iter()
                .zip(&r.y)
                .filter(|(&q, _)| q >= a && q <= b)
                .map(|(_, &v)| v)
                .collect();
        assert!(inside.windows(2).all(|w| w[1] >= w[0]));
        // outside the gap the segments' splines still follow the reach closely
        for (&q, &v) in r.t.iter().zip(&r.y) {
            if q <= a || q >= b {
                assert!((v - f(q)).abs() < 2e-3, "{v} at {q} (reach {})", f(q));
            }
        }
    }

    #[test]
    fn resample_is_c1_at_the_ends_of_a_gap() {
        // sin(2πt) at 100 Hz with the gap 0.50 → 0.58 s: the adjacent slopes agree with the
        // secant (α ≈ 1.04, β ≈ 0.91), so the limiter keeps them and velocity is continuous
        let t = grid_without(0.01, 100, 51..58);
        let f = |t: f64| libm::sin(2.0 * PI * t);
        let tr = sampled(&t, f);
        assert_eq!(tr.gaps().len(), 1);
        let (a, b) = tr.gaps()[0];
        let gaps = gap_intervals(&tr.t);
        let bridged = Bridged::new(&tr.t, &tr.y, &gaps);
        let (_, left) = bridged.splines[0].end_slopes().unwrap();
        let (right, _) = bridged.splines[1].end_slopes().unwrap();
        assert_eq!(
            bridged.slopes,
            vec![(left, right)],
            "the limiter changed the slopes"
        );
        let dt = 1e-4;
        let r = tr.resample(dt).unwrap();
        assert_bridged_within(&tr, &r);
        // position: the grid steps around the gap ends are no larger than the peak speed
        // allows (2π · dt, +1 %), and the samples are met
        for at in [a, b] {
            let k = r.t.iter().position(|&q| (q - at).abs() < 0.5 * dt).unwrap();
            assert!((r.y[k] - f(at)).abs() < 1e-12);
            for w in r.y[k - 2..=k + 2].windows(2) {
                assert!((w[1] - w[0]).abs() <= 1.01 * 2.0 * PI * dt);
            }
        }
        // velocity: the first difference changes by less than 0.01 across either end (the
        // peak speed is 2π), as a smooth curve's does (|ÿ| dt ≤ 4π² · 10⁻⁴ ≈ 0.004); a
        // linear bridge (C⁰ only) would jump by the slope mismatch, over 0.2
        let secant = (f(b) - f(a)) / (b - a);
        let kink = (left - secant).abs().min((right - secant).abs());
        assert!(kink > 0.2, "a linear bridge would kink by {kink}");
        for at in [a, b] {
            let jump = slope_jump(&r, dt, at);
            println!("first difference jump at {at:.2} s: {jump:.2e} (linear bridge: {kink:.3})");
            assert!(jump < 0.01, "first difference jumps by {jump} at {at}");
        }
    }

    #[test]
    fn gaps_are_found_exactly() {
        // uniform and jittered grids: none
        let tr = Trajectory::from_fn(1, 0.001, 1.0, |t, y| y[0] = t).unwrap();
        assert!(tr.gaps().is_empty());
        let t: Vec<f64> = (0..100)
            .map(|k| k as f64 + if k % 2 == 0 { 0.3 } else { -0.3 })
            .collect();
        assert!(sampled(&t, |t| t).gaps().is_empty());
        // exactly 4 × the median spacing is not a gap, anything longer is
        let t = [0.0, 1.0, 2.0, 3.0, 7.0, 8.0, 9.0, 10.0];
        assert!(sampled(&t, |t| t).gaps().is_empty());
        let t = [0.0, 1.0, 2.0, 3.0, 7.5, 8.5, 9.5, 20.0, 21.0, 22.0, 22.5];
        assert_eq!(sampled(&t, |t| t).gaps(), vec![(3.0, 7.5), (9.5, 20.0)]);
        // at the first and the last interval, and two adjacent ones
        let t = [0.0, 5.0, 6.0, 7.0, 8.0, 9.0, 15.0];
        assert_eq!(sampled(&t, |t| t).gaps(), vec![(0.0, 5.0), (9.0, 15.0)]);
        let t = [0.0, 1.0, 2.0, 3.0, 9.0, 15.0, 16.0, 17.0, 18.0];
        assert_eq!(sampled(&t, |t| t).gaps(), vec![(3.0, 9.0), (9.0, 15.0)]);
        // three samples never have a gap (neither spacing exceeds 4 × their mean)
        let t = [0.0, 1.0, 1000.0];
        assert!(sampled(&t, |t| t).gaps().is_empty());
        // degenerate inputs: no panic, no gap
        let empty = Trajectory::default();
        assert!(empty.gaps().is_empty());
    }

    #[test]
    fn resample_edge_cases_of_gaps() {
        let dt = 0.01;
        // a wavy signal (bridges limited where it turns) and a monotone one (limiter idle)
        let f = |t: f64| libm::sin(0.5 * t) + 0.1 * t;
        let g = |t: f64| 0.3 * t + 0.1 * libm::sin(t);
        let check = |t: &[f64], f: &dyn Fn(f64) -> f64, gaps: usize| -> Trajectory {
            let tr = sampled(t, f);
            assert_eq!(tr.gaps().len(), gaps, "{t:?}");
            let r = tr.resample(dt).unwrap();
            assert!(assert_bridged_within(&tr, &r) > 0 || gaps == 0);
            // every sample on the grid is met
            for (&ts, &ys) in tr.t.iter().zip(&tr.y) {
                let k = libm::round((ts - tr.t[0]) / dt) as usize;
                if (r.t[k] - ts).abs() < 1e-9 {
                    assert!((r.y[k] - ys).abs() < 1e-9, "{} vs {ys} at {ts}", r.y[k]);
                }
            }
            r
        };
        // C¹ where the limiter is idle: the first difference changes by |ÿ| dt at most
        let smooth = |r: &Trajectory, at: f64| {
            let jump = slope_jump(r, dt, at);
            assert!(jump < 0.01, "first difference jumps by {jump} at {at}");
        };
        // a gap at the very first interval: the first sample alone, with its secant slope
        let t = [0.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0];
        check(&t, &f, 1);
        let r = check(&t, &g, 1);
        smooth(&r, 5.0);
        // and at the very last
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 10.0];
        check(&t, &f, 1);
        let r = check(&t, &g, 1);
        smooth(&r, 5.0);
        // two adjacent gaps: a lone sample between them, whose slope (the mean of its two
        // secant slopes) is shared by both bridges, so velocity is continuous there
        let t = [0.0, 1.0, 2.0, 3.0, 9.0, 15.0, 16.0, 17.0, 18.0];
        check(&t, &f, 2);
        let r = check(&t, &g, 2);
        for at in [3.0, 9.0, 15.0] {
            smooth(&r, at);
        }
        for h in [&f as &dyn Fn(f64) -> f64, &g] {
            let tr = sampled(&t, h);
            let gaps = gap_intervals(&tr.t);
            let bridged = Bridged::new(&tr.t, &tr.y, &gaps);
            assert_eq!(bridged.slopes[0].1, bridged.slopes[1].0);
        }
        // a lone sample at a peak: slope 0, both bridges monotone, the peak is the sample
        let peak = |t: f64| if t == 9.0 { 3.0 } else { f(t) };
        let r = check(&t, &peak, 2);
        let top =
            r.t.iter()
                .zip(&r.y)
                .filter(|(&q, _)| (3.0..=15.0).contains(&q))
                .fold(f64::MIN, |m, (_, &v)| m.max(v));
        assert_eq!(top, 3.0);
        smooth(&r, 9.0);
        // two gaps around a 2-sample (linear) segment, and a 3-sample (parabola) segment
        let t = [0.0, 1.0, 2.0, 3.0, 9.0, 10.0, 16.0, 17.0, 18.0, 19.0];
        check(&t, &f, 2);
        let r = check(&t, &g, 2);
        for at in [3.0, 9.0, 10.0, 16.0] {
            smooth(&r, at);
        }
        let t = [0.0, 1.0, 2.0, 8.0, 9.0, 10.0, 11.0];
        check(&t, &f, 1);
        let r = check(&t, &g, 1);
        smooth(&r, 2.0);
        smooth(&r, 8.0);
        // four samples, two 2-sample segments: lines joined by a bridge
        let t = [0.0, 1.0, 10.0, 11.0];
        check(&t, &f, 1);
        check(&t, &g, 1);
        // a constant across a gap stays exactly constant
        let t = [0.0, 1.0, 2.0, 3.0, 9.0, 10.0, 11.0];
        let r = check(&t, &|_| 0.25, 1);
        assert!(r.y.iter().all(|&v| v == 0.25));
        // only 3 samples: never a gap, the plain parabola, bit for bit
        let t = [0.0, 1.0, 10.0];
        let tr = sampled(&t, f);
        let r = check(&t, &f, 0);
        let s = Spline::new(&tr.t, &tr.y);
        assert!(r
            .t
            .iter()
            .zip(&r.y)
            .all(|(&q, &v)| v.to_bits() == s.eval(q).to_bits()));
    }

    #[test]
    fn fritsch_carlson_limits_to_a_monotone_bridge() {
        // inside the circle: unchanged; against the secant: 0; too steep: onto the circle
        assert_eq!(fritsch_carlson(1.0, 2.0, 0.5), (2.0, 0.5));
        assert_eq!(fritsch_carlson(1.0, -2.0, 0.5), (0.0, 0.5));
        assert_eq!(fritsch_carlson(-1.0, 6.0, -1.0), (0.0, -1.0));
        let (a, b) = fritsch_carlson(2.0, 8.0, 8.0);
        assert!(((a / 2.0).powi(2) + (b / 2.0).powi(2) - 9.0).abs() < 1e-12 && a == b);
        assert_eq!(fritsch_carlson(0.0, 1.0, 1.0), (0.0, 0.0));
        assert_eq!(fritsch_carlson(1.0, f64::NAN, f64::INFINITY), (0.0, 0.0));
        // the limited Hermite rises strictly from 0 to 1 (an overshoot, clamped, would
        // show as a plateau at 1)
        let (m0, m1) = fritsch_carlson(1.0, 50.0, 3.0);
        let v: Vec<f64> = (0..=1000)
            .map(|k| hermite((0.0, 1.0), (0.0, 1.0), (m0, m1), k as f64 / 1000.0))
            .collect();
        assert_eq!((v[0], v[1000]), (0.0, 1.0));
        assert!(v.windows(2).all(|w| w[1] > w[0]));
    }
}
