//! Movement recognition (docs/MODEL.md §8, paper section 3.3), `std` only.
//!
//! Each demonstration is fitted by a `D`-DOF discrete DMP ([`DiscreteDmp::learn`], `N`
//! kernels per DOF); a feature vector is read off the fitted model; two movements are
//! compared by the correlation `a·b / (|a| |b|)`; a movement is classified by its nearest
//! neighbour (highest correlation) and the classifier is scored leave-one-out.
//!
//! Features ([`Feature`]):
//!
//! * [`Feature::Weights`] — the paper's: the raw weights `w = [w_y1, w_y2, …]`.
//! * [`Feature::Gated`] — the weights times the phase gate at their own centre, `w_i c_i`.
//! * [`Feature::Forcing`] — this crate's recognition feature: the forcing term the model
//!   actually produces, `f_j(c_i) = (Σ_k Ψ_k(c_i) w_jk / Σ_k Ψ_k(c_i)) c_i (g_j − y0_j)`,
//!   sampled at the kernel centres `c_1 … c_{N−1}` (the last kernel, centred on the end of
//!   the recording, is left out: see [`dmp_feature`]), and divided per DOF by that DOF's
//!   position range (`max y_j − min y_j` of the demonstration).
//!
//! Why not the raw weights: eq. 2.14 divides the forcing target by `ξ = x (g − y0)`. At
//! the end of a movement `x ≈ e^{−α_x} ≈ 2.4·10⁻⁴`, so a demonstration that has not come
//! to rest there (LASA handwriting stops abruptly) gets late weights that grow like
//! `1/x` and dominate the correlation; and a DOF whose start nearly equals its goal gets
//! all its weights divided by a small, noisy `g − y0` (whose sign may even differ
//! between instances of the same shape). The forcing profile multiplies both factors
//! back in — it is the weighted average of `f_target = τ²ÿ − α_z(β_z(g − y) − τẏ)` under
//! each kernel, a smoothed function of normalized time — and so keeps what the weights
//! encode without their amplification. Dividing by the position range makes it
//! invariant to scaling each axis separately (`f_target` is linear in the positions);
//! the phase `x(t/τ)` makes it invariant to the speed of the movement.
//!
//! The baseline is dynamic time warping ([`dtw`], Sakoe & Chiba 1978) with a
//! multi-dimensional Euclidean local cost and an optional Sakoe–Chiba band.
//!
//! Fits and DTW rows run on all available cores (`std::thread::scope`); results do not
//! depend on the number of threads. Results on LASA are in `RECOGNITION.md`.
//!
//! ```
//! use dmpkit::recognize::{evaluate, Dataset, Feature, Method, Transform};
//! use dmpkit::Trajectory;
//! let mut data = Dataset::default();
//! for k in 0..3 {
//!     let a = 1.0 + 0.1 * k as f64;
//!     let arc = Trajectory::from_fn(2, 0.01, 1.0, |t, y| {
//!         y[0] = a * t;
//!         y[1] = a * (std::f64::consts::PI * t).sin() + 0.5 * t;
//!     })?;
//!     let zig = Trajectory::from_fn(2, 0.01, 1.0 + 0.2 * k as f64, |t, y| {
//!         let s = t / (1.0 + 0.2 * k as f64);
//!         y[0] = s;
//!         y[1] = 0.3 * (4.0 * std::f64::consts::PI * s).sin() + s;
//!     })?;
//!     data.push("arc", format!("arc/{k}"), arc);
//!     data.push("zigzag", format!("zigzag/{k}"), zig);
//! }
//! let e = evaluate(&data, &Method::dmp(20, Feature::Forcing), Transform::RescaleAxes, false)?;
//! assert_eq!((e.n, e.correct), (6, 6));
//! # Ok::<(), dmpkit::Error>(())
//! ```
// No indexing that could panic on user data (unit tests may index).
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

use std::fmt;
use std::path::Path;
use std::str::FromStr;
use std::time::Instant;

use serde::Serialize;

use crate::dmp::DiscreteDmp;
use crate::error::{Error, Result};
use crate::kernels::Basis;
use crate::learn::LearnOptions;
use crate::trajectory::Trajectory;

pub mod synthetic;

// ---------------------------------------------------------------------------------------
// Data sets

/// Labelled demonstrations: instance `i` is `demos[i]` of class `classes[labels[i]]`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Dataset {
    /// Class names.
    pub classes: Vec<String>,
    /// Class index of each instance.
    pub labels: Vec<usize>,
    /// Instance names (e.g. file names), for reports.
    pub names: Vec<String>,
    /// The demonstrations.
    pub demos: Vec<Trajectory>,
}

/// Whether a LASA shape name is one of the four multi-pattern sets (`Multi_Models_1…4`),
/// which hold two or three different patterns under one name.
pub fn is_multi_pattern(class: &str) -> bool {
    class.starts_with("Multi_Models")
}

impl Dataset {
    /// Number of instances.
    pub fn len(&self) -> usize {
        self.demos.len()
    }
    /// True when there is no instance.
    pub fn is_empty(&self) -> bool {
        self.demos.is_empty()
    }

    /// Adds an instance of class `class` (created if new).
    pub fn push(&mut self, class: &str, name: impl Into<String>, demo: Trajectory) {
        let label = match self.classes.iter().position(|c| c == class) {
            Some(l) => l,
            None => {
                self.classes.push(class.to_string());
                self.classes.len() - 1
            }
        };
        self.labels.push(label);
        self.names.push(name.into());
        self.demos.push(demo);
    }

    /// Reads a directory with one sub-folder per class, each holding one demonstration
    /// CSV per instance (the `dmp learn` format). Folders are taken in name order, files
    /// in natural order (`2.csv` before `10.csv`); other files and hidden entries are
    /// ignored.
    pub fn load_dir(dir: &Path) -> Result<Self> {
        let shown = dir.display();
        let entries = std::fs::read_dir(dir)
            .map_err(|e| Error::Data(format!("{shown}: cannot read directory: {e}")))?;
        let mut folders = Vec::new();
        for e in entries {
            let e = e.map_err(|e| Error::Data(format!("{shown}: {e}")))?;
            let name = e.file_name().to_string_lossy().into_owned();
            if !name.starts_with('.') && e.path().is_dir() {
                folders.push((name, e.path()));
            }
        }
        folders.sort();
        if folders.is_empty() {
            return Err(Error::Data(format!(
                "{shown}: no class folders (expected one sub-folder per class with one CSV \
                 per demonstration)"
            )));
        }
        let mut ds = Dataset::default();
        for (class, path) in folders {
            let mut files = Vec::new();
            let listing = std::fs::read_dir(&path)
                .map_err(|e| Error::Data(format!("{}: cannot read: {e}", path.display())))?;
            for e in listing {
                let e = e.map_err(|e| Error::Data(format!("{}: {e}", path.display())))?;
                let name = e.file_name().to_string_lossy().into_owned();
                if !name.starts_with('.') && name.to_ascii_lowercase().ends_with(".csv") {
                    files.push((natural_key(&name), name, e.path()));
                }
            }
            if files.is_empty() {
                return Err(Error::Data(format!(
                    "{}: class folder has no .csv demonstration",
                    path.display()
                )));
            }
            files.sort();
            for (_, name, file) in files {
                let demo = crate::io::read_csv(&file)?;
                ds.push(&class, format!("{class}/{name}"), demo);
            }
        }
        Ok(ds)
    }

    /// The instances (position, class name, name, demonstration); an instance whose label
    /// names no class, or that misses a label or a name in a hand-made data set, is left out.
    fn instances(&self) -> impl Iterator<Item = (usize, &str, &String, &Trajectory)> {
        self.labels
            .iter()
            .zip(&self.names)
            .zip(&self.demos)
            .enumerate()
            .filter_map(|(i, ((&l, name), demo))| {
                Some((i, self.classes.get(l)?.as_str(), name, demo))
            })
    }

    /// The instances whose class name passes `keep`.
    pub fn filter_classes(&self, keep: impl Fn(&str) -> bool) -> Self {
        let mut ds = Dataset::default();
        for (_, class, name, demo) in self.instances() {
            if keep(class) {
                ds.push(class, name.clone(), demo.clone());
            }
        }
        ds
    }

    /// The first `k` instances of every class.
    pub fn first_per_class(&self, k: usize) -> Self {
        let index = self.instance_index();
        let mut ds = Dataset::default();
        for (i, class, name, demo) in self.instances() {
            if index.get(i).is_some_and(|&c| c < k) {
                ds.push(class, name.clone(), demo.clone());
            }
        }
        ds
    }

    /// Position of each instance within its class (0, 1, 2, … in data-set order; 0 for a
    /// label that names no class).
    pub fn instance_index(&self) -> Vec<usize> {
        let mut count = vec![0usize; self.classes.len()];
        self.labels
            .iter()
            .map(|&l| {
                count.get_mut(l).map_or(0, |c| {
                    *c += 1;
                    *c - 1
                })
            })
            .collect()
    }

    /// Every instance transformed by `t` (instance `k` of its class gets factor `k mod 5`).
    pub fn transformed(&self, t: Transform) -> Result<Self> {
        let index = self.instance_index();
        let mut out = self.clone();
        for (demo, &k) in out.demos.iter_mut().zip(&index) {
            *demo = t.apply(demo, k)?;
        }
        Ok(out)
    }
}

fn natural_key(name: &str) -> (u64, String) {
    let digits: String = name.chars().take_while(|c| c.is_ascii_digit()).collect();
    (digits.parse().unwrap_or(u64::MAX), name.to_string())
}

/// The paper's rescaling factors: instances 1…5 of each class multiplied by 1.0 … 2.0.
pub const PAPER_SCALES: [f64; 5] = [1.0, 1.25, 1.5, 1.75, 2.0];

/// A change applied to instance `k` of each class, to test invariance (section 3.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Transform {
    /// No change.
    None,
    /// The paper's: all positions of instance `k` multiplied by `PAPER_SCALES[k mod 5]`.
    Rescale,
    /// Each axis scaled differently: DOF `j` of instance `k` by `PAPER_SCALES[(k + 2j) mod 5]`.
    RescaleAxes,
    /// Replayed at another speed: instance `k` takes `PAPER_SCALES[k mod 5]` times as long,
    /// resampled at its original mean sampling step (a slower movement recorded by the same
    /// sensor has more samples).
    TimeStretch,
    /// [`Transform::RescaleAxes`] and [`Transform::TimeStretch`] together, with the time
    /// factor shifted (`PAPER_SCALES[(k + 1) mod 5]`).
    All,
}

impl Transform {
    /// Every transform, in report order.
    pub const ALL: [Transform; 5] = [
        Transform::None,
        Transform::Rescale,
        Transform::RescaleAxes,
        Transform::TimeStretch,
        Transform::All,
    ];

    /// Name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Transform::None => "none",
            Transform::Rescale => "rescale",
            Transform::RescaleAxes => "rescale-axes",
            Transform::TimeStretch => "time-stretch",
            Transform::All => "all",
        }
    }

    /// Applies the transform for instance index `k` (within its class).
    pub fn apply(self, demo: &Trajectory, k: usize) -> Result<Trajectory> {
        // `i mod 5` is always a valid index
        let f = |i: usize| PAPER_SCALES.get(i % PAPER_SCALES.len()).map_or(1.0, |s| *s);
        match self {
            Transform::None => Ok(demo.clone()),
            Transform::Rescale => Ok(scale_axes(demo, &vec![f(k); demo.dims()])),
            Transform::RescaleAxes => {
                let s: Vec<f64> = (0..demo.dims()).map(|j| f(k + 2 * j)).collect();
                Ok(scale_axes(demo, &s))
            }
            Transform::TimeStretch => time_stretch(demo, f(k)),
            Transform::All => {
                let s: Vec<f64> = (0..demo.dims()).map(|j| f(k + 2 * j)).collect();
                time_stretch(&scale_axes(demo, &s), f(k + 1))
            }
        }
    }
}

impl fmt::Display for Transform {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Transform {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        Transform::ALL
            .into_iter()
            .find(|t| t.name() == s)
            .ok_or_else(|| {
                format!("unknown transform '{s}' (none, rescale, rescale-axes, time-stretch, all)")
            })
    }
}

/// Positions (and derivatives, if present) of DOF `j` multiplied by `s[j]` about the origin.
pub fn scale_axes(demo: &Trajectory, s: &[f64]) -> Trajectory {
    let d = demo.dims();
    let scale = |v: &mut Vec<f64>| {
        for (i, x) in v.iter_mut().enumerate() {
            *x *= s.get(i % d.max(1)).copied().unwrap_or(1.0);
        }
    };
    let mut out = demo.clone();
    scale(&mut out.y);
    if let Some(v) = out.yd.as_mut() {
        scale(v);
    }
    if let Some(v) = out.ydd.as_mut() {
        scale(v);
    }
    out
}

/// The same path traversed `factor` times as slowly, resampled at the demonstration's
/// mean sampling step (derivatives are dropped: they would need rescaling too).
pub fn time_stretch(demo: &Trajectory, factor: f64) -> Result<Trajectory> {
    let factor = crate::error::positive("time-stretch factor", factor)?;
    demo.validate()?;
    let step = demo.duration() / (demo.len() - 1) as f64;
    // `validate`: at least 3 samples
    let t0 = demo.t.first().copied().unwrap_or_default();
    let stretched = Trajectory {
        names: demo.names.clone(),
        t: demo.t.iter().map(|t| t0 + (t - t0) * factor).collect(),
        y: demo.y.clone(),
        yd: None,
        ydd: None,
    };
    if (factor - 1.0).abs() < 1e-12 {
        return Ok(stretched);
    }
    stretched.resample(step)
}

// ---------------------------------------------------------------------------------------
// DMP features

/// Which feature vector is read off a fitted DMP (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Feature {
    /// The paper's: the raw weights `[w_y1, w_y2, …]`, `D × N` values.
    Weights,
    /// The weights times the gate at their own centre, `w_ji c_i` (`D × N` values): removes
    /// the `1/x` growth of the late weights, keeps the division by `g − y0`.
    Gated,
    /// This crate's: the forcing term at the kernel centres, `f_j(c_i)`, divided per DOF by
    /// the DOF's position range, without the last kernel (`D × (N − 1)` values).
    Forcing,
}

impl Feature {
    /// Every feature, in report order.
    pub const ALL: [Feature; 3] = [Feature::Weights, Feature::Gated, Feature::Forcing];

    /// Name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Feature::Weights => "weights",
            Feature::Gated => "gated",
            Feature::Forcing => "forcing",
        }
    }
}

impl fmt::Display for Feature {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Feature {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        Feature::ALL
            .into_iter()
            .find(|t| t.name() == s)
            .ok_or_else(|| format!("unknown feature '{s}' (weights, gated, forcing)"))
    }
}

/// The feature vector `feature` of `dmp`, a model fitted to `demo` (whose position range
/// normalizes [`Feature::Forcing`]).
///
/// [`Feature::Forcing`] leaves out the last kernel: its centre is the end of the
/// demonstration (`t = τ`), so half of its support lies past the data and what it sees is
/// how the recording stops — LASA strokes still move when their last sample snaps onto
/// the goal, and the acceleration of that stop depends on the sampling (with the last
/// kernel, a LASA stroke replayed twice as slowly correlates as little as 0.98 with
/// itself; without it, above 0.9999).
pub fn dmp_feature(dmp: &DiscreteDmp, demo: &Trajectory, feature: Feature) -> Vec<f64> {
    let (d, n) = (dmp.dims(), dmp.n_basis());
    let centers = dmp.basis().centers();
    match feature {
        Feature::Weights => dmp.weights_flat().to_vec(),
        Feature::Gated => {
            let mut v = dmp.weights_flat().to_vec();
            // one row of `n` weights per DOF
            for row in v.chunks_mut(n.max(1)) {
                for (w, c) in row.iter_mut().zip(centers) {
                    *w *= c;
                }
            }
            v
        }
        Feature::Forcing => {
            let used = if n > 1 { n - 1 } else { n };
            let st = dmp.start();
            let mut psi = vec![0.0; n];
            let mut f = vec![0.0; d];
            let mut v = vec![0.0; d * used];
            // `v` is `d × used`, DOF-major: column `i` is every `used`-th value from `i`
            let stride = used.max(1);
            for (i, &c) in centers.iter().take(used).enumerate() {
                dmp.forcing([c, 0.0], &st, &mut psi, &mut f);
                for (x, &fj) in v.iter_mut().skip(i).step_by(stride).zip(&f) {
                    *x = fj;
                }
            }
            for (j, row) in v.chunks_mut(stride).enumerate() {
                let a = range(demo, j);
                if a > 0.0 {
                    row.iter_mut().for_each(|x| *x /= a);
                }
            }
            v
        }
    }
}

fn range(demo: &Trajectory, j: usize) -> f64 {
    let d = demo.dims();
    let (lo, hi) = demo
        .y
        .iter()
        .skip(j)
        .step_by(d.max(1))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &y| {
            (lo.min(y), hi.max(y))
        });
    if hi > lo {
        hi - lo
    } else {
        0.0
    }
}

/// The kernel overlap of [`recognition_options`]: `e^{−1/0.55²}`, the width rule
/// `h_i = 1/(0.55 Δc_i)²` (narrower than Schaal's `dcp.m` by √2).
pub const NARROW_OVERLAP: f64 = 0.036_670_409_713_703_83;

/// The learning options of recognition with `n` kernels: LWR (eq. 2.14) on narrow kernels
/// ([`NARROW_OVERLAP`]), `α_x = α_z/3`, Euler, no rest kernel, no statistics. The forcing
/// profile of these fits separates the LASA shapes best (97.7 % on 26 × 5; the reproduction
/// defaults of [`LearnOptions::default`] give 96.2 %, [`LearnOptions::paper`] 96.9 %).
pub fn recognition_options(n: usize) -> LearnOptions {
    LearnOptions {
        stats: false,
        regression: crate::learn::Regression::Lwr,
        overlap: Some(NARROW_OVERLAP),
        alpha_x: Some(25.0 / 3.0),
        integrator: crate::integrate::Integrator::Euler,
        rest_kernel: false,
        ..LearnOptions::with_basis(n)
    }
}

/// Fits the DMP of one demonstration for recognition: [`DiscreteDmp::learn`] with `o`.
///
/// A DOF that ends exactly where it starts (`g = y0`; e.g. a LASA stroke that starts on
/// the goal's horizontal line) cannot be scaled by `g − y0` (eq. 2.3). With automatic
/// scaling (`o.scaling = None`, the default) `learn` scales such a DOF by its amplitude
/// (eq. 2.19) and keeps `g − y0` for the others; an explicit goal-offset scaling is
/// relaxed to the automatic choice here, so that every demonstration has a feature vector.
pub fn fit(demo: &Trajectory, o: &LearnOptions) -> Result<DiscreteDmp> {
    match DiscreteDmp::learn(std::slice::from_ref(demo), o) {
        Err(Error::StartEqualsGoal { .. }) if o.scaling.is_some() => {
            let auto = LearnOptions {
                scaling: None,
                ..o.clone()
            };
            DiscreteDmp::learn(std::slice::from_ref(demo), &auto)
        }
        other => other,
    }
}

/// Fits one DMP per demonstration ([`fit`]) and returns the feature vectors. The fits
/// are independent and run on all available cores (`std::thread::scope`); the result does
/// not depend on the number of threads.
pub fn features(
    demos: &[Trajectory],
    learn: &LearnOptions,
    feature: Feature,
) -> Result<Vec<Vec<f64>>> {
    par_map(demos, |i, demo| {
        let dmp = fit(demo, learn).map_err(|e| match e {
            Error::Data(reason) => Error::demo(i, reason),
            e @ (Error::Demo { .. } | Error::StartEqualsGoal { .. }) => e.for_demo(i),
            other => other,
        })?;
        Ok(dmp_feature(&dmp, demo, feature))
    })
    .into_iter()
    .collect()
}

/// `f(i, &items[i])` for every item, in order, spread over the available cores.
fn par_map<T: Sync, R: Send>(items: &[T], f: impl Fn(usize, &T) -> R + Sync) -> Vec<R> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(items.len());
    if threads <= 1 {
        return items.iter().enumerate().map(|(i, x)| f(i, x)).collect();
    }
    let chunk = items.len().div_ceil(threads);
    let f = &f;
    std::thread::scope(|s| {
        let handles: Vec<_> = items
            .chunks(chunk)
            .enumerate()
            .map(|(c, part)| {
                s.spawn(move || {
                    part.iter()
                        .enumerate()
                        .map(|(k, x)| f(c * chunk + k, x))
                        .collect::<Vec<R>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    })
}

/// Correlation `a·b / (|a| |b|)` (the paper's similarity); 0 when either vector is zero.
pub fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let (mut ab, mut aa, mut bb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        ab += x * y;
        aa += x * x;
        bb += y * y;
    }
    if aa > 0.0 && bb > 0.0 {
        ab / (aa.sqrt() * bb.sqrt())
    } else {
        0.0
    }
}

/// A square matrix of pairwise scores, row-major.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Matrix {
    /// Number of rows and columns.
    pub n: usize,
    /// `n × n` values, row-major.
    pub values: Vec<f64>,
}

impl Matrix {
    /// Entry `(i, j)` (NaN outside the matrix).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.values.get(i * self.n + j).copied().unwrap_or(f64::NAN)
    }

    /// Sets entries `(i, j)` and `(j, i)` to `v` (no-op outside the matrix).
    fn set_pair(&mut self, i: usize, j: usize, v: f64) {
        for k in [i * self.n + j, j * self.n + i] {
            if let Some(x) = self.values.get_mut(k) {
                *x = v;
            }
        }
    }
}

/// The correlation of every pair of feature vectors (Figure 13).
pub fn similarity_matrix(features: &[Vec<f64>]) -> Matrix {
    let n = features.len();
    let norms: Vec<f64> = features
        .iter()
        .map(|f| f.iter().map(|x| x * x).sum::<f64>().sqrt())
        .collect();
    let mut m = Matrix {
        n,
        values: vec![0.0; n * n],
    };
    for (i, (fi, &ni)) in features.iter().zip(&norms).enumerate() {
        for (j, (fj, &nj)) in features.iter().zip(&norms).enumerate().skip(i) {
            let c = if ni > 0.0 && nj > 0.0 {
                fi.iter().zip(fj).map(|(a, b)| a * b).sum::<f64>() / (ni * nj)
            } else {
                0.0
            };
            m.set_pair(i, j, c);
        }
    }
    m
}

// ---------------------------------------------------------------------------------------
// Dynamic time warping

/// DTW distance between two sequences of `dims`-dimensional points (sample-major), with
/// the Euclidean distance as local cost and steps `(1,0)`, `(0,1)`, `(1,1)` of weight 1:
/// `D(i,j) = |a_i − b_j| + min(D(i−1,j), D(i,j−1), D(i−1,j−1))`, `D(0,0) = |a_0 − b_0|`,
/// the result `D(n−1, m−1)` (a sum, not normalized by the path length).
///
/// `band`: Sakoe–Chiba band half-width `r` in samples: only cells with `|i − j| ≤ r` are
/// allowed; `r` is widened to `|n − m|` so that the end cell stays reachable. Returns
/// `+∞` for an empty sequence.
pub fn dtw(a: &[f64], b: &[f64], dims: usize, band: Option<usize>) -> f64 {
    let d = dims.max(1);
    let (n, m) = (a.len() / d, b.len() / d);
    if n == 0 || m == 0 {
        return f64::INFINITY;
    }
    let r = band.map_or(usize::MAX, |r| r.max(n.abs_diff(m)));
    let cost = |p: &[f64], q: &[f64]| -> f64 {
        p.iter()
            .zip(q)
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f64>()
            .sqrt()
    };
    let inf = f64::INFINITY;
    // row i − 1 (all ∞ before the first row) and row i
    let mut prev = vec![inf; m];
    let mut cur = vec![inf; m];
    for (i, p) in a.chunks_exact(d).enumerate() {
        let lo = i.saturating_sub(r);
        let hi = i.saturating_add(r).min(m - 1);
        cur.iter_mut().for_each(|c| *c = inf);
        // the band lo ..= hi of both rows and the points b_lo … b_hi (`hi < m`)
        let (Some(row), Some(above), Some(points)) = (
            cur.get_mut(lo..=hi),
            prev.get(lo..=hi),
            b.get(lo * d..(hi + 1) * d),
        ) else {
            std::mem::swap(&mut prev, &mut cur);
            continue;
        };
        // D(i, j − 1) and D(i − 1, j − 1): ∞ left of the band
        let mut left = inf;
        let mut diag = lo
            .checked_sub(1)
            .and_then(|k| prev.get(k))
            .copied()
            .unwrap_or(inf);
        let cells = row.iter_mut().zip(above).zip(points.chunks_exact(d));
        for (k, ((c, &up), q)) in cells.enumerate() {
            let best = if i == 0 && lo + k == 0 {
                0.0
            } else {
                up.min(left).min(diag)
            };
            *c = cost(p, q) + best;
            left = *c;
            diag = up;
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev.last().copied().unwrap_or(inf)
}

/// Settings of the DTW baseline.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DtwOptions {
    /// Use every `stride`-th sample (and the last); 1 = all samples.
    pub stride: usize,
    /// Sakoe–Chiba band half-width as a fraction of the longer sequence; `None` = no band.
    pub band: Option<f64>,
}

impl Default for DtwOptions {
    fn default() -> Self {
        DtwOptions {
            stride: 10,
            band: None,
        }
    }
}

fn decimate(demo: &Trajectory, stride: usize) -> Vec<f64> {
    let d = demo.dims();
    let p = demo.len();
    let stride = stride.max(1);
    let mut out = Vec::with_capacity((p / stride + 2) * d);
    let mut last = 0;
    for k in (0..p).step_by(stride) {
        out.extend_from_slice(demo.position(k));
        last = k;
    }
    if p > 0 && last != p - 1 {
        out.extend_from_slice(demo.position(p - 1));
    }
    out
}

/// Pairwise DTW distances of all demonstrations (symmetric, zero diagonal).
pub fn dtw_matrix(demos: &[Trajectory], o: &DtwOptions) -> Result<Matrix> {
    let d = match demos.first() {
        Some(x) => x.dims(),
        None => {
            return Ok(Matrix {
                n: 0,
                values: Vec::new(),
            })
        }
    };
    for (i, x) in demos.iter().enumerate() {
        if x.dims() != d {
            return Err(Error::demo(
                i,
                format!("has {} DOFs, the first has {d}", x.dims()),
            ));
        }
    }
    if let Some(b) = o.band {
        if !(b.is_finite() && b >= 0.0) {
            return Err(Error::param("DTW band", b, "must be a finite fraction ≥ 0"));
        }
    }
    let seqs: Vec<Vec<f64>> = demos.iter().map(|x| decimate(x, o.stride)).collect();
    Ok(dtw_pairs(&seqs, d, |a, b| {
        o.band.map(|f| (f * a.max(b) as f64).ceil() as usize)
    }))
}

/// Pairwise [`dtw`] distances of position sequences of `d` DOFs each (flat, row-major;
/// symmetric, zero diagonal), on all cores. `band(na, nb)` gives the Sakoe–Chiba
/// half-width in samples for a pair of sequences of `na` and `nb` samples.
pub fn dtw_pairs(
    seqs: &[Vec<f64>],
    d: usize,
    band: impl Fn(usize, usize) -> Option<usize> + Sync,
) -> Matrix {
    let n = seqs.len();
    // Row i computes the pairs (i, j > i); rows are ordered short, long, short, … so that
    // contiguous chunks of them carry similar work.
    let order: Vec<usize> = (0..n)
        .map(|k| if k % 2 == 0 { k / 2 } else { n - 1 - k / 2 })
        .collect();
    let rows = par_map(&order, |_, &i| {
        let Some(si) = seqs.get(i) else {
            return Vec::new();
        };
        seqs.iter()
            .skip(i + 1)
            .map(|sj| dtw(si, sj, d, band(si.len() / d.max(1), sj.len() / d.max(1))))
            .collect::<Vec<f64>>()
    });
    let mut m = Matrix {
        n,
        values: vec![0.0; n * n],
    };
    for (&i, row) in order.iter().zip(&rows) {
        for (k, &v) in row.iter().enumerate() {
            m.set_pair(i, i + 1 + k, v);
        }
    }
    m
}

// ---------------------------------------------------------------------------------------
// Classification

/// Leave-one-out 1-nearest-neighbour result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LeaveOneOut {
    /// Number of instances classified.
    pub n: usize,
    /// How many got the label of their nearest neighbour right.
    pub correct: usize,
    /// `correct / n`.
    pub accuracy: f64,
    /// Nearest neighbour of each instance (among the others).
    pub neighbours: Vec<usize>,
    /// Predicted class of each instance.
    pub predicted: Vec<usize>,
}

/// Classifies every instance by its nearest other instance in `scores` — the highest
/// score if `higher_is_better` (correlations), else the lowest (distances); ties go to
/// the lower index — and counts how often the label matches.
pub fn leave_one_out(
    scores: &Matrix,
    labels: &[usize],
    higher_is_better: bool,
) -> Result<LeaveOneOut> {
    let n = scores.n;
    if labels.len() != n || scores.values.len() != n * n {
        return Err(Error::dim("labels (one per matrix row)", n, labels.len()));
    }
    if n < 2 {
        return Err(Error::Data(
            "leave-one-out needs at least two instances".into(),
        ));
    }
    let mut neighbours = Vec::with_capacity(n);
    let mut predicted = Vec::with_capacity(n);
    for i in 0..n {
        // (neighbour, its label, its score)
        let mut best: Option<(usize, usize, f64)> = None;
        for (j, &label) in labels.iter().enumerate().filter(|&(j, _)| j != i) {
            let s = scores.get(i, j);
            let s = if higher_is_better { s } else { -s };
            let s = if s.is_nan() { f64::NEG_INFINITY } else { s };
            match best {
                Some((_, _, b)) if s <= b => {}
                _ => best = Some((j, label, s)),
            }
        }
        // `n ≥ 2`: every instance has a neighbour
        let (j, label) = best.map_or((0, labels.first().copied().unwrap_or(0)), |(j, l, _)| {
            (j, l)
        });
        neighbours.push(j);
        predicted.push(label);
    }
    let correct = predicted.iter().zip(labels).filter(|(p, l)| p == l).count();
    Ok(LeaveOneOut {
        n,
        correct,
        accuracy: correct as f64 / n as f64,
        neighbours,
        predicted,
    })
}

/// How instances are compared.
#[derive(Debug, Clone, PartialEq)]
pub enum Method {
    /// Fit a DMP per instance, read `feature`, correlate.
    Dmp {
        /// Learning settings (kernels, gains, …).
        learn: LearnOptions,
        /// The feature vector.
        feature: Feature,
    },
    /// Dynamic time warping on the positions.
    Dtw(DtwOptions),
}

impl Method {
    /// The paper's protocol with a feature: `n` kernels fitted with
    /// [`recognition_options`], no trimming.
    pub fn dmp(n_basis: usize, feature: Feature) -> Self {
        Method::Dmp {
            learn: recognition_options(n_basis),
            feature,
        }
    }
    /// Short name for reports: the feature name or `dtw`.
    pub fn name(&self) -> String {
        match self {
            Method::Dmp { feature, .. } => feature.name().to_string(),
            Method::Dtw(_) => "dtw".to_string(),
        }
    }
}

/// One leave-one-out evaluation, with timings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// Method: a feature name (`weights`, `gated`, `forcing`) or `dtw`.
    pub feature: String,
    /// Kernels per DOF (DMP methods).
    pub n_basis: Option<usize>,
    /// Transform applied to the instances before the evaluation.
    pub transform: Transform,
    /// Number of instances.
    pub n: usize,
    /// Number of classes.
    pub classes: usize,
    /// Correctly classified instances.
    pub correct: usize,
    /// Leave-one-out 1-NN accuracy.
    pub accuracy: f64,
    /// Time to fit the models and read the features (DMP) or prepare sequences (DTW), s.
    pub fit_seconds: f64,
    /// Time to build the score matrix and classify, s.
    pub classify_seconds: f64,
    /// Class names.
    pub class_names: Vec<String>,
    /// Instance names.
    pub instances: Vec<String>,
    /// True class of each instance.
    pub labels: Vec<usize>,
    /// Predicted class of each instance.
    pub predicted: Vec<usize>,
    /// Nearest neighbour of each instance.
    pub neighbours: Vec<usize>,
    /// The score matrix (correlations or DTW distances), if asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub matrix: Option<Matrix>,
}

impl Evaluation {
    /// The evaluation as pretty-printed JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|_| "{}".into())
    }
}

/// Leave-one-out 1-NN evaluation of `method` on `data` after `transform`; keeps the score
/// matrix in the result if `keep_matrix`.
pub fn evaluate(
    data: &Dataset,
    method: &Method,
    transform: Transform,
    keep_matrix: bool,
) -> Result<Evaluation> {
    let data = data.transformed(transform)?;
    let t0 = Instant::now();
    let (matrix, higher, fit_seconds, n_basis) = match method {
        Method::Dmp { learn, feature } => {
            let f = features(&data.demos, learn, *feature)?;
            let fit = t0.elapsed().as_secs_f64();
            (similarity_matrix(&f), true, fit, Some(learn.n_basis))
        }
        Method::Dtw(o) => (dtw_matrix(&data.demos, o)?, false, 0.0, None),
    };
    let loo = leave_one_out(&matrix, &data.labels, higher)?;
    let classify_seconds = t0.elapsed().as_secs_f64() - fit_seconds;
    Ok(Evaluation {
        feature: method.name(),
        n_basis,
        transform,
        n: loo.n,
        classes: data.classes.len(),
        correct: loo.correct,
        accuracy: loo.accuracy,
        fit_seconds,
        classify_seconds,
        class_names: data.classes.clone(),
        instances: data.names.clone(),
        labels: data.labels.clone(),
        predicted: loo.predicted,
        neighbours: loo.neighbours,
        matrix: keep_matrix.then_some(matrix),
    })
}

/// One row of a results table: a method on a data set under a transform.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Data-set label (e.g. `30x7`).
    pub set: String,
    /// Transform applied to the instances.
    pub transform: Transform,
    /// Method: a feature name or `dtw`.
    pub feature: String,
    /// Number of instances.
    pub n: usize,
    /// Number of classes.
    pub classes: usize,
    /// Correctly classified instances.
    pub correct: usize,
    /// Leave-one-out 1-NN accuracy.
    pub accuracy: f64,
    /// Fit plus classification time, s.
    pub seconds: f64,
}

impl Summary {
    /// The row of evaluation `e` on set `set`.
    pub fn of(set: &str, e: &Evaluation) -> Self {
        Summary {
            set: set.to_string(),
            transform: e.transform,
            feature: e.feature.clone(),
            n: e.n,
            classes: e.classes,
            correct: e.correct,
            accuracy: e.accuracy,
            seconds: e.fit_seconds + e.classify_seconds,
        }
    }
}

/// What `dmp recognize --json` writes: the main evaluation's fields at the top level
/// (`accuracy`, `n`, `feature`, …), the baseline's evaluation and a results table if any.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// The main evaluation.
    #[serde(flatten)]
    pub result: Evaluation,
    /// The baseline (DTW) on the same instances.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub baseline: Option<Evaluation>,
    /// Rows of a results table (`--table`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub table: Vec<Summary>,
}

impl Report {
    /// The report as pretty-printed JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|_| "{}".into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// DTW of `[0, 1, 2]` and `[0, 2]` by hand. Local costs `|a_i − b_j|`:
    ///
    /// ```text
    ///        b=0  b=2
    /// a=0     0    2
    /// a=1     1    1
    /// a=2     2    0
    /// ```
    ///
    /// Accumulated: `D(0,0) = 0`, `D(0,1) = 2`, `D(1,0) = 1`, `D(1,1) = 1 + min(2, 1, 0) = 1`,
    /// `D(2,0) = 3`, `D(2,1) = 0 + min(D(1,1), D(2,0), D(1,0)) = 1`.
    #[test]
    fn dtw_by_hand_one_dimensional() {
        assert_eq!(dtw(&[0.0, 1.0, 2.0], &[0.0, 2.0], 1, None), 1.0);
        assert_eq!(dtw(&[0.0, 2.0], &[0.0, 1.0, 2.0], 1, None), 1.0);
    }

    /// Two 2-D sequences with the Euclidean local cost (3-4-5 triangles):
    /// `a = (0,0), (3,4), (6,8)` and `b = (0,0), (6,8)`. Costs:
    ///
    /// ```text
    ///            b0=(0,0)  b1=(6,8)
    /// a0=(0,0)      0        10
    /// a1=(3,4)      5         5
    /// a2=(6,8)     10         0
    /// ```
    ///
    /// `D(1,0) = 5`, `D(0,1) = 10`, `D(1,1) = 5 + min(10, 5, 0) = 5`, `D(2,0) = 15`,
    /// `D(2,1) = 0 + min(5, 15, 5) = 5`.
    #[test]
    fn dtw_by_hand_two_dimensional() {
        let a = [0.0, 0.0, 3.0, 4.0, 6.0, 8.0];
        let b = [0.0, 0.0, 6.0, 8.0];
        assert_eq!(dtw(&a, &b, 2, None), 5.0);
        // Band 0 on equal lengths: the diagonal only, Σ |a_i − b_i|.
        let c = [0.0, 1.0, 3.0, 5.0, 6.0, 8.0];
        // |(0,0)−(0,1)| + |(3,4)−(3,5)| + |(6,8)−(6,8)| = 1 + 1 + 0.
        assert_eq!(dtw(&a, &c, 2, Some(0)), 2.0);
        // Without a band the path may do better: a0→c0 (1), a1→c1 (1), a2→c2 (0): also 2.
        assert_eq!(dtw(&a, &c, 2, None), 2.0);
        // Identical sequences: 0; empty: ∞.
        assert_eq!(dtw(&a, &a, 2, Some(0)), 0.0);
        assert!(dtw(&a, &[], 2, None).is_infinite());
    }

    /// A band narrower than the length difference is widened so the end stays reachable.
    #[test]
    fn dtw_band_is_widened_to_the_length_difference() {
        let a = [0.0, 1.0, 2.0, 3.0, 4.0];
        let b = [0.0, 4.0];
        let free = dtw(&a, &b, 1, None);
        assert_eq!(dtw(&a, &b, 1, Some(0)), free);
        // By hand: a0..a2 to b0 (0 + 1 + 2), a3, a4 to b1 (1 + 0) = 4.
        assert_eq!(free, 4.0);
    }

    /// A band forbids the cheap warp: `a = 0 0 0 1`, `b = 0 1 1 1`. Free DTW matches
    /// `a0..a2` to `b0` and `a3` to `b1..b3` at cost 0. With `r = 1` the cells `(2, 0)` and
    /// `(3, 1)` are outside `|i − j| ≤ 1`; by hand the best remaining path is
    /// `(0,0) (1,0) (2,1) (3,2) (3,3)` with cost `0 + 0 + 1 + 0 + 0 = 1`. With `r = 0`
    /// only the diagonal is left: `0 + 1 + 1 + 0 = 2`.
    #[test]
    fn dtw_band_constrains_the_path() {
        let a = [0.0, 0.0, 0.0, 1.0];
        let b = [0.0, 1.0, 1.0, 1.0];
        assert_eq!(dtw(&a, &b, 1, None), 0.0);
        assert_eq!(dtw(&a, &b, 1, Some(1)), 1.0);
        assert_eq!(dtw(&a, &b, 1, Some(0)), 2.0);
    }

    #[test]
    fn natural_order_of_file_names() {
        let mut v = vec!["10.csv", "2.csv", "1.csv", "b.csv", "a.csv"];
        v.sort_by_key(|s| natural_key(s));
        assert_eq!(v, ["1.csv", "2.csv", "10.csv", "a.csv", "b.csv"]);
    }
}
