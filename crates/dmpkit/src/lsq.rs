//! Global least squares of the forcing term (the default regression): the weights that
//! minimize `Σ_k (f_target,k − ξ_k Σ_i ψ̃_i(x_k) w_i)²` (eqs. 2.3/2.6 and 2.12) plus a small
//! ridge, over every sample of every demonstration.
//!
//! With one demonstration the normal matrix of DOF `j` is `amp_j² A0`, `A0 = Σ_k a_k a_kᵀ`,
//! `a_k = gate_k ψ_k / Σψ_k` (the design row without the DOF's scale factor), so one
//! Cholesky factor of `A0 + λ I` serves every DOF; it and the design rows depend only on
//! the phases (the number of samples, τ, dt and the learner's options) and are kept
//! between fits of the same size ([`Design`]).
// No indexing that could panic on user data (unit tests may index); the loops that index
// say beside their `allow` why every index is in bounds.
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

use alloc::vec;
use alloc::vec::Vec;

use crate::canonical::CanonicalSystem;
use crate::error::{Error, Result};
use crate::integrate::Integrator;
use crate::kernels::{Basis, Window};
use crate::target::{Prepared, RowTargets, Targets, LEARN_BLOCK};
use crate::transformation::Transformation;

/// Most design values (samples × window) kept between fits (16 MB); longer
/// demonstrations are streamed block by block at every fit.
const MAX_KEPT_VALUES: usize = 1 << 21;

/// Most kernels a least-squares fit takes (the normal matrix is `N × N` per DOF).
pub const MAX_LS_KERNELS: usize = 2000;

/// The phase-only parts of a one-demonstration fit, kept between fits of the same size.
#[derive(Debug, Clone, Default)]
pub(crate) struct Design {
    /// fingerprint of what the parts depend on ([`fingerprint`])
    key: Option<u64>,
    /// the design kernel-major (empty: the demonstration is too long to keep; its
    /// right-hand sides are streamed)
    cols: Columns,
    /// the `f_target` rows in groups of eight DOF lanes
    frows: Vec<Lanes>,
    /// lower Cholesky factor of `A0 + λ I`, row-major `N × N`
    factor: Vec<f64>,
    /// its half-bandwidth, `λ` added to the diagonal, and whether `A0` saw any data
    band: usize,
    lambda: f64,
    moving: bool,
    /// buffers
    ranges: Vec<(usize, usize)>,
    sums: Vec<f64>,
    psi: Vec<f64>,
    xs: Vec<f64>,
    gs: Vec<f64>,
    flat: Vec<f64>,
    tile: Vec<f64>,
    rhs: Vec<Lanes>,
    lanes: Vec<Lanes>,
    sol: Vec<f64>,
    rhs_flat: Vec<f64>,
}

/// Checks the kernel count and the ridge.
fn check(n: usize, ridge: f64) -> Result<()> {
    if n > MAX_LS_KERNELS {
        return Err(Error::param(
            "number of kernels",
            n as f64,
            "least-squares fitting supports at most 2000 kernels (use LWR)",
        ));
    }
    if !(ridge.is_finite() && ridge >= 0.0) {
        return Err(Error::param("ridge", ridge, "must be finite and ≥ 0"));
    }
    Ok(())
}

/// The weights `D × N` (row-major) by global least squares with relative ridge `ridge`
/// (`λ = max(ridge, 10⁻¹⁴) · mean diag` of each DOF's normal matrix); the last `rest`
/// kernels (the rest kernel) keep weight 0 but count in the normalization.
#[allow(clippy::too_many_arguments)]
pub(crate) fn least_squares<C: CanonicalSystem, B: Basis>(
    canonical: &C,
    basis: &B,
    tr: &Transformation,
    integrator: Integrator,
    dt: f64,
    demos: &[Prepared<'_>],
    (d, rest): (usize, usize),
    ridge: f64,
    design: &mut Design,
    mut out: Vec<f64>,
) -> Result<Vec<f64>> {
    let n = basis.len();
    check(n, ridge)?;
    let free = n.saturating_sub(rest);
    // rows of all N kernels (the fixed ones stay 0), in `out`'s memory
    out.clear();
    out.resize(d * n, 0.0);
    let parts = (d, free);
    match demos {
        [one] => single(
            canonical, basis, tr, integrator, dt, one, parts, ridge, design, &mut out,
        )?,
        _ => pooled(
            canonical, basis, tr, integrator, dt, demos, parts, ridge, design, &mut out,
        )?,
    }
    Ok(out)
}

/// The window's kernels below `free` (a fixed kernel contributes to the normalization
/// only): the window and its values cut where the index reaches `free`. Windows of a
/// falling basis are contiguous, so the fixed kernels are at its end.
fn free_part(win: Window, vals: &[f64], n: usize, free: usize) -> (Window, &[f64]) {
    if free >= n {
        return (win, vals);
    }
    let m = win.indices(n).take_while(|&i| i < free).count();
    (
        Window {
            start: win.start,
            len: m,
        },
        vals.get(..m).unwrap_or(&[]),
    )
}

/// `out += a aᵀ` over the window (lower triangle of the row-major `N × N` matrix).
// in bounds: `win.indices(n)` yields indices below `n`, `vals` holds `win.len` values and
// `out` N² (sized by the callers)
#[allow(clippy::indexing_slicing)]
#[inline]
fn add_outer(out: &mut [f64], n: usize, win: Window, vals: &[f64]) {
    let (lo, m) = (win.start, win.len.min(vals.len()));
    if lo + m <= n {
        // a window that does not wrap: row i's part from lo to i is contiguous
        for r in 0..m {
            let (i, ai) = (lo + r, vals[r]);
            for (o, &al) in out[i * n + lo..=i * n + i].iter_mut().zip(&vals[..=r]) {
                *o += ai * al;
            }
        }
        return;
    }
    for (r, (i, &ai)) in win.indices(n).zip(vals).enumerate() {
        for (l, &al) in win.indices(n).zip(vals).take(r + 1) {
            // (a circular window may wrap: keep the lower triangle)
            let (hi, lo) = if l <= i { (i, l) } else { (l, i) };
            out[hi * n + lo] += ai * al;
        }
    }
}

/// `rhs[i·D ..][..D] += a_i f` for the kernels `i` of the window (`rhs` kernel-major).
// in bounds: indices below `n`, `rhs` holds N·D values, `f` D
#[allow(clippy::indexing_slicing)]
#[inline]
fn add_rhs_flat(rhs: &mut [f64], n: usize, d: usize, win: Window, vals: &[f64], f: &[f64]) {
    for (i, &a) in win.indices(n).zip(vals) {
        for (r, &fv) in rhs[i * d..(i + 1) * d].iter_mut().zip(f) {
            *r += a * fv;
        }
    }
}

/// Eight DOFs side by side (the lanes of one vector).
type Lanes = [f64; 8];

/// `f` (D values) as `⌈D/8⌉` groups of eight lanes, the lanes past `D` zero.
#[inline(always)]
fn to_lanes(f: &[f64], out: &mut [Lanes]) {
    for (o, c) in out.iter_mut().zip(f.chunks(8)) {
        *o = [0.0; 8];
        o.iter_mut().zip(c).for_each(|(o, &v)| *o = v);
    }
}

/// `rhs[i·C + c] += a_i f[c]` for the kernels `i` of the window (`rhs` kernel-major, `C`
/// groups of eight DOF lanes per kernel).
// in bounds: indices below `n`, `rhs` holds N·C groups, `f` C
#[allow(clippy::indexing_slicing)]
#[inline(always)]
fn add_rhs<const FMA: bool>(rhs: &mut [Lanes], n: usize, win: Window, vals: &[f64], f: &[Lanes]) {
    let c8 = f.len();
    for (i, &a) in win.indices(n).zip(vals) {
        for (r, fl) in rhs[i * c8..(i + 1) * c8].iter_mut().zip(f) {
            for (r, &v) in r.iter_mut().zip(fl) {
                *r = crate::simd::madd::<FMA>(a, v, *r);
            }
        }
    }
}

/// Solves `L Lᵀ X = B` in place for `C` groups of eight right-hand sides (`b` kernel-major,
/// `N × C` groups), compiled for the vector unit.
struct SolveLanes<'a> {
    l: &'a [f64],
    n: usize,
    bw: usize,
    b: &'a mut [Lanes],
}

impl crate::simd::VectorLoop for SolveLanes<'_> {
    type Output = ();
    // in bounds: `l` holds N², `b` N·C groups (`C = b.len() / N`), indices below N
    #[allow(clippy::indexing_slicing)]
    #[inline(always)]
    fn run<const FMA: bool>(self) {
        use crate::simd::madd;
        let SolveLanes { l, n, bw, b } = self;
        let c8 = b.len() / n.max(1);
        for c in 0..c8 {
            for i in 0..n {
                let mut s = b[i * c8 + c];
                for k in i.saturating_sub(bw)..i {
                    let (lik, xk) = (-l[i * n + k], b[k * c8 + c]);
                    for (s, &x) in s.iter_mut().zip(&xk) {
                        *s = madd::<FMA>(lik, x, *s);
                    }
                }
                let inv = 1.0 / l[i * n + i];
                b[i * c8 + c] = s.map(|v| v * inv);
            }
            for i in (0..n).rev() {
                let mut s = b[i * c8 + c];
                for k in i + 1..n.min(i + bw + 1) {
                    let (lki, xk) = (-l[k * n + i], b[k * c8 + c]);
                    for (s, &x) in s.iter_mut().zip(&xk) {
                        *s = madd::<FMA>(lki, x, *s);
                    }
                }
                let inv = 1.0 / l[i * n + i];
                b[i * c8 + c] = s.map(|v| v * inv);
            }
        }
    }
}

/// Visits every sample of `demo`: its window, design values `gate ψ_i/Σψ` over the window
/// and (with `targets`; else an empty row) its `f_target` row; fails on a non-finite
/// `f_target`.
#[allow(clippy::too_many_arguments)]
fn visit<C: CanonicalSystem, B: Basis>(
    canonical: &C,
    basis: &B,
    tr: &Transformation,
    integrator: Integrator,
    dt: f64,
    demo: &Prepared<'_>,
    (d, targets): (usize, bool),
    bufs: (&mut Vec<f64>, &mut Vec<f64>, &mut Vec<f64>, &mut Vec<f64>),
    psi: &mut Vec<f64>,
    mut each: impl FnMut(usize, Window, &[f64], &[f64]),
) -> Result<()> {
    let n = basis.len();
    let (xs, gs, flat, tile) = bufs;
    psi.clear();
    psi.resize(n, 0.0);
    let mut win_vals = vec![0.0; n];
    let p = demo.y.len() / d.max(1);
    demo.goal_tile(d, tile);
    let mut s = canonical.learning_state();
    for k0 in (0..p).step_by(LEARN_BLOCK) {
        let k1 = (k0 + LEARN_BLOCK).min(p);
        xs.clear();
        gs.clear();
        s = canonical.sweep(s, dt / demo.tau, integrator, k1 - k0, (&mut *xs, &mut *gs));
        if targets {
            block_targets(tr, demo, d, tile, (k0, k1), flat)?;
        } else {
            flat.clear();
            flat.resize(k1 - k0, 0.0); // rows of no values
        }
        let rows = flat.chunks_exact(if targets { d.max(1) } else { 1 });
        for (e, ((&x, &gate), f)) in xs.iter().zip(gs.iter()).zip(rows).enumerate() {
            let (win, sum) = basis.normalized(x, psi);
            let g = if sum > 0.0 { gate / sum } else { 0.0 };
            let m = win.len.min(n);
            for ((o, i), _) in win_vals.iter_mut().zip(win.indices(n)).zip(0..m) {
                *o = g * psi.get(i).copied().unwrap_or(0.0);
            }
            each(k0 + e, win, win_vals.get(..m).unwrap_or(&[]), f);
        }
    }
    Ok(())
}

/// The half-bandwidth of the lower triangle of the row-major `N × N` matrix `a`: the
/// largest `i − j` with `a_ij ≠ 0`. Kernels that share no sample give zeros, so the normal
/// matrix of a falling phase is banded (about twice the kernels a sample reaches).
fn bandwidth(a: &[f64], n: usize) -> usize {
    (0..n)
        .filter_map(|i| {
            let row = a.get(i * n..i * n + i)?;
            Some(i - row.iter().position(|&v| v != 0.0)?)
        })
        .max()
        .unwrap_or(0)
}

/// Lower Cholesky factor of the symmetric positive definite `N × N` matrix `a` (its lower
/// triangle given), in place; returns its half-bandwidth (that of `a`: a banded matrix
/// has a banded factor, and only the band is computed).
// in bounds: every index is `i·N + j` with `i, j < N` and `a` holds N² values
#[allow(clippy::indexing_slicing)]
pub(crate) fn cholesky(a: &mut [f64], n: usize) -> Result<usize> {
    let bw = bandwidth(a, n);
    for i in 0..n {
        let lo = i.saturating_sub(bw);
        for j in lo..=i {
            let mut sum = a[i * n + j];
            for k in lo..j {
                sum -= a[i * n + k] * a[j * n + k];
            }
            if i == j {
                if sum <= 0.0 || !sum.is_finite() {
                    return Err(Error::Singular);
                }
                a[i * n + i] = libm::sqrt(sum);
            } else {
                a[i * n + j] = sum / a[j * n + j];
            }
        }
    }
    Ok(bw)
}

/// Solves `L Lᵀ x = b` with the lower factor `l` (`N × N`, half-bandwidth `bw`), `b` and
/// `x` of length `N`.
// in bounds: indices below N, `l` holds N², `b` and `x` N values
#[allow(clippy::indexing_slicing)]
pub(crate) fn cholesky_solve(l: &[f64], bw: usize, b: &[f64], n: usize, x: &mut [f64]) {
    for i in 0..n {
        let mut sum = b[i];
        for k in i.saturating_sub(bw)..i {
            sum -= l[i * n + k] * x[k];
        }
        x[i] = sum / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut sum = x[i];
        for k in i + 1..n.min(i + bw + 1) {
            sum -= l[k * n + i] * x[k];
        }
        x[i] = sum / l[i * n + i];
    }
}

/// Adds `λ = max(ridge, 10⁻¹⁴)·mean diag` to the diagonal of `a`; returns `λ`, or `None`
/// when the mean diagonal is 0 (no data: a DOF that does not move).
fn add_ridge(a: &mut [f64], n: usize, ridge: f64) -> Option<f64> {
    let mean = a.iter().step_by(n + 1).sum::<f64>() / n.max(1) as f64;
    if mean.is_nan() || mean <= 0.0 {
        return None;
    }
    let lam = ridge.max(1e-14) * mean;
    for v in a.iter_mut().step_by(n + 1) {
        *v += lam;
    }
    Some(lam)
}

/// One demonstration: one factor for every DOF, the phase-only parts kept in `design`.
#[allow(clippy::too_many_arguments)]
fn single<C: CanonicalSystem, B: Basis>(
    canonical: &C,
    basis: &B,
    tr: &Transformation,
    integrator: Integrator,
    dt: f64,
    demo: &Prepared<'_>,
    (d, free): (usize, usize),
    ridge: f64,
    design: &mut Design,
    w: &mut [f64],
) -> Result<()> {
    let nb = basis.len();
    let n = free;
    let p = demo.y.len() / d.max(1);
    let key = fingerprint(canonical, basis, integrator, (p, demo.tau, dt, ridge));
    let c8 = d.div_ceil(8).max(1);
    let kept = design.key == Some(key) && !design.cols.is_empty();
    let Design {
        key: dkey,
        cols,
        ranges,
        sums,
        factor,
        band,
        lambda,
        moving,
        psi,
        xs,
        gs,
        flat,
        tile,
        rhs,
        lanes,
        frows,
        ..
    } = design;
    rhs.clear();
    rhs.resize(n * c8, [0.0; 8]);
    lanes.clear();
    lanes.resize(c8, [0.0; 8]);
    if !kept {
        let keep = p.saturating_mul(window_bound(basis)) <= MAX_KEPT_VALUES;
        cols.reset(if keep { n } else { 0 });
        factor.clear();
        factor.resize(n * n, 0.0);
        xs.clear();
        gs.clear();
        let by_kernel = keep && {
            // the whole phase sweep, then the columns kernel by kernel
            let s = canonical.learning_state();
            canonical.sweep(s, dt / demo.tau, integrator, p, (&mut *xs, &mut *gs));
            columns_falling(basis, (xs, gs), n, cols, (&mut *ranges, &mut *sums))
        };
        let bufs = (&mut *xs, &mut *gs, &mut *flat, &mut *tile);
        let by_sample = !by_kernel;
        by_sample
            .then(|| {
                visit(
                    canonical,
                    basis,
                    tr,
                    integrator,
                    dt,
                    demo,
                    (d, !keep),
                    bufs,
                    psi,
                    |k, win, v, f| {
                        let (win, v) = free_part(win, v, nb, n);
                        if keep {
                            cols.push(k, win, v);
                        } else {
                            // too long to keep: the normal matrix and right-hand sides as the
                            // samples come
                            add_outer(factor, n, win, v);
                            to_lanes(f, lanes);
                            add_rhs::<false>(rhs, n, win, v, lanes);
                        }
                    },
                )
            })
            .transpose()?;
        *dkey = None;
        if keep {
            crate::simd::with_simd(Gram {
                cols,
                out: &mut factor[..],
            });
        }
        match add_ridge(factor, n, ridge) {
            Some(l) => {
                *band = cholesky(factor, n)?;
                (*lambda, *moving) = (l, true);
            }
            None => (*lambda, *moving) = (0.0, false),
        }
        *dkey = Some(key);
    }
    if !cols.is_empty() {
        // the right-hand sides kernel by kernel over the runs of samples each one reaches
        // positions alone, at most eight DOFs: f_target straight into the rows, checked
        // through the sums (every sample enters them, times a possibly zero value, so a
        // value that is not finite makes them NaN or ∞)
        let direct = d <= 8 && demo.yd.is_empty() && demo.ydd.is_empty();
        if direct {
            frows.resize(p, [0.0; 8]); // every row written
            crate::simd::with_simd(RowTargets {
                demo,
                tr,
                d,
                rows: (0, p),
                out: frows.get_mut(..p).unwrap_or(&mut []),
            });
        } else {
            frows.clear();
            frows.resize(p * c8, [0.0; 8]);
            targets_blocks(tr, demo, d, (&mut *flat, &mut *tile), |k0, f| {
                let rows = frows.get_mut(k0 * c8..).unwrap_or(&mut []);
                for (o, f) in rows.chunks_exact_mut(c8).zip(f.chunks_exact(d.max(1))) {
                    to_lanes(f, o);
                }
            })?;
        }
        crate::simd::with_simd(RunRhs {
            cols,
            frows,
            c8,
            rhs: &mut rhs[..],
        });
        let used = |g: &Lanes| g.iter().take(d).all(|v| v.is_finite());
        if direct && !rhs.iter().all(used) {
            // name the sample (the sums of finite targets can overflow too)
            targets_blocks(tr, demo, d, (&mut *flat, &mut *tile), |_, _| {})?;
            return Err(Error::demo(
                0,
                "the forcing targets (eq. 2.12) are too large: their sums overflow double \
                 precision",
            ));
        }
    }
    if !*moving {
        return Ok(());
    }
    crate::simd::with_simd(SolveLanes {
        l: factor,
        n,
        bw: *band,
        b: &mut rhs[..],
    });
    for (j, (wj, &amp)) in w.chunks_exact_mut(nb.max(1)).zip(&demo.amp).enumerate() {
        if amp == 0.0 {
            continue; // a DOF that does not move: zero weights
        }
        let (c, l) = (j / 8, j % 8);
        let col = rhs
            .iter()
            .skip(c)
            .step_by(c8)
            .map(|g| g.get(l).copied().unwrap_or(0.0));
        for (w, s) in wj.iter_mut().zip(col) {
            *w = s / amp;
        }
    }
    Ok(())
}

/// A run of consecutive samples that one kernel reaches: (first sample, samples, offset
/// of its design values in the kernel's column).
type Run = (usize, usize, usize);

/// The design kernel-major: per kernel, the runs of consecutive samples it reaches and
/// its design values over them (one run for a falling phase, one per period for a
/// rhythmic one).
#[derive(Debug, Clone, Default)]
struct Columns {
    runs: Vec<Vec<Run>>,
    vals: Vec<Vec<f64>>,
}

impl Columns {
    /// Empties the columns of `n` kernels, keeping their memory.
    fn reset(&mut self, n: usize) {
        self.runs.resize_with(n, Vec::new);
        self.vals.resize_with(n, Vec::new);
        self.runs.iter_mut().for_each(Vec::clear);
        self.vals.iter_mut().for_each(Vec::clear);
        self.runs.truncate(n);
        self.vals.truncate(n);
    }

    fn is_empty(&self) -> bool {
        self.runs.iter().all(Vec::is_empty)
    }

    /// Appends sample `k`'s design values over its window.
    fn push(&mut self, k: usize, win: Window, v: &[f64]) {
        let n = self.runs.len();
        for (i, &a) in win.indices(n).zip(v) {
            let (Some(runs), Some(vals)) = (self.runs.get_mut(i), self.vals.get_mut(i)) else {
                continue;
            };
            match runs.last_mut() {
                Some(r) if r.0 + r.1 == k => r.1 += 1,
                _ => runs.push((k, 1, vals.len())),
            }
            vals.push(a);
        }
    }

    /// Kernel `i`'s runs with their values.
    fn column(&self, i: usize) -> impl Iterator<Item = (usize, &[f64])> + '_ {
        let vals = self.vals.get(i).map_or(&[][..], Vec::as_slice);
        let runs = self.runs.get(i).map_or(&[][..], Vec::as_slice);
        runs.iter()
            .map(move |&(start, len, at)| (start, vals.get(at..at + len).unwrap_or(&[])))
    }

    /// The first and one past the last sample kernel `i` reaches.
    fn span(&self, i: usize) -> (usize, usize) {
        let runs = self.runs.get(i).map_or(&[][..], Vec::as_slice);
        match (runs.first(), runs.last()) {
            (Some(a), Some(b)) => (a.0, b.0 + b.1),
            _ => (0, 0),
        }
    }
}

/// Below this normalizer (`Σ_i Ψ_i` over the kernels above `e^CUTOFF`) a sample is too far
/// from every kernel for the absolute cut-off: the columns go sample by sample, each
/// relative to its largest activation. Above it the kernels left out weigh less than
/// `e^(CUTOFF + 10) · N`, below rounding.
const MIN_NORMALIZER: f64 = 4.5e-5; // e^-10

/// The design columns of falling phases kernel by kernel: each kernel's run of samples
/// ([`Batched::sample_ranges`](crate::kernels::Batched::sample_ranges)), its activations there in one vectorized loop, their sums
/// per sample, then `gate / Σ` applied. `false` (and the columns unusable) when the basis
/// cannot tell the runs or a sample is farther from every kernel than
/// [`MIN_NORMALIZER`] allows.
fn columns_falling<B: Basis>(
    basis: &B,
    (xs, gs): (&[f64], &[f64]),
    free: usize,
    cols: &mut Columns,
    (ranges, sums): (&mut Vec<(usize, usize)>, &mut Vec<f64>),
) -> bool {
    let n = basis.len();
    ranges.clear();
    ranges.resize(n, (0, 0));
    if !basis.sample_ranges(xs, ranges) {
        return false;
    }
    sums.clear();
    sums.resize(xs.len(), 0.0);
    cols.reset(free);
    let mut fixed = Vec::new();
    for (i, &(a, b)) in ranges.iter().enumerate() {
        let (Some(x), true) = (xs.get(a..b), a < b) else {
            continue;
        };
        let vals = match cols.vals.get_mut(i) {
            Some(v) => v,
            None => &mut fixed,
        };
        vals.clear();
        vals.resize(b - a, 0.0);
        basis.log_activations(i, x, vals);
        crate::simd::with_simd(ExpsInto {
            vals: &mut vals[..],
            sums: sums.get_mut(a..b).unwrap_or(&mut []),
        });
        if let Some(r) = cols.runs.get_mut(i) {
            r.push((a, b - a, 0));
        }
    }
    if !sums.iter().all(|&s| s >= MIN_NORMALIZER) {
        cols.reset(free);
        return false;
    }
    for (s, &g) in sums.iter_mut().zip(gs) {
        *s = g / *s;
    }
    for (runs, vals) in cols.runs.iter().zip(cols.vals.iter_mut()) {
        if let Some(&(a, _, _)) = runs.first() {
            let scale = sums.get(a..).unwrap_or(&[]);
            vals.iter_mut().zip(scale).for_each(|(v, &s)| *v *= s);
        }
    }
    true
}

/// `v ← e^v`, `sums += v` (log-activations to activations), compiled for the vector unit.
struct ExpsInto<'a> {
    vals: &'a mut [f64],
    sums: &'a mut [f64],
}

impl crate::simd::VectorLoop for ExpsInto<'_> {
    type Output = ();
    #[inline(always)]
    fn run<const FMA: bool>(self) {
        for (v, s) in self.vals.iter_mut().zip(self.sums.iter_mut()) {
            *v = crate::kernels::exp_nonpositive_clamped::<FMA>(*v);
            *s += *v;
        }
    }
}

/// The lower triangle of `A0 = Σ_k a_k a_kᵀ` from the columns: entry `(i, l)` is the dot
/// product of the two kernels' values over the samples both reach, compiled for the
/// vector unit.
struct Gram<'a> {
    cols: &'a Columns,
    out: &'a mut [f64],
}

impl crate::simd::VectorLoop for Gram<'_> {
    type Output = ();
    #[inline(always)]
    fn run<const FMA: bool>(self) {
        let Gram { cols, out } = self;
        let n = cols.runs.len();
        for i in 0..n {
            let si = cols.span(i);
            for l in 0..=i {
                let sl = cols.span(l);
                let mut s = 0.0;
                let disjoint = sl.0 >= si.1 || si.0 >= sl.1;
                for (a0, va) in cols.column(i).filter(|_| !disjoint) {
                    for (b0, vb) in cols.column(l) {
                        let lo = a0.max(b0);
                        let hi = (a0 + va.len()).min(b0 + vb.len());
                        if lo < hi {
                            let x = va.get(lo - a0..hi - a0).unwrap_or(&[]);
                            let y = vb.get(lo - b0..hi - b0).unwrap_or(&[]);
                            s += crate::simd::sum_of::<2, FMA>([x, y]);
                        }
                    }
                }
                if let Some(o) = out.get_mut(i * n + l) {
                    *o = s;
                }
            }
        }
    }
}

/// `rhs[i] += Σ_k a_ki f_k` over every kernel's runs of samples (`f` rows of `C` groups
/// of eight DOF lanes), compiled for the vector unit.
struct RunRhs<'a> {
    cols: &'a Columns,
    frows: &'a [Lanes],
    c8: usize,
    rhs: &'a mut [Lanes],
}

impl crate::simd::VectorLoop for RunRhs<'_> {
    type Output = ();
    #[inline(always)]
    fn run<const FMA: bool>(self) {
        let c8 = self.c8;
        for i in 0..self.cols.runs.len() {
            for (start, v) in self.cols.column(i) {
                let len = v.len();
                if c8 == 1 {
                    let rows = self.frows.get(start..start + len).unwrap_or(&[]);
                    let s = crate::simd::weighted_sum::<FMA>(v, rows);
                    if let Some(r) = self.rhs.get_mut(i) {
                        for (r, x) in r.iter_mut().zip(s) {
                            *r += x;
                        }
                    }
                    continue;
                }
                for c in 0..c8 {
                    let rows = self.frows.iter().skip(start * c8 + c).step_by(c8);
                    let mut acc = [0.0; 8];
                    for (&a, f) in v.iter().zip(rows) {
                        for (o, &x) in acc.iter_mut().zip(f) {
                            *o = crate::simd::madd::<FMA>(a, x, *o);
                        }
                    }
                    if let Some(r) = self.rhs.get_mut(i * c8 + c) {
                        for (r, x) in r.iter_mut().zip(acc) {
                            *r += x;
                        }
                    }
                }
            }
        }
    }
}

/// The `f_target` rows of `demo` (eq. 2.12), block by block (the first sample's index and
/// the rows, `D` values each); fails on a non-finite one.
fn targets_blocks(
    tr: &Transformation,
    demo: &Prepared<'_>,
    d: usize,
    (flat, tile): (&mut Vec<f64>, &mut Vec<f64>),
    mut each: impl FnMut(usize, &[f64]),
) -> Result<()> {
    let p = demo.y.len() / d.max(1);
    demo.goal_tile(d, tile);
    for k0 in (0..p).step_by(LEARN_BLOCK) {
        let k1 = (k0 + LEARN_BLOCK).min(p);
        block_targets(tr, demo, d, tile, (k0, k1), flat)?;
        each(k0, flat);
    }
    Ok(())
}

/// The `f_target` rows of samples `k0 .. k1` into `flat` (`D` values each; `tile` from
/// [`Prepared::goal_tile`]); fails on a non-finite one, naming it.
fn block_targets(
    tr: &Transformation,
    demo: &Prepared<'_>,
    d: usize,
    tile: &[f64],
    (k0, k1): (usize, usize),
    flat: &mut Vec<f64>,
) -> Result<()> {
    flat.clear();
    flat.resize((k1 - k0) * d, 0.0);
    crate::simd::with_simd(Targets {
        demo,
        tr,
        d,
        tile,
        rows: (k0, k1),
        out: flat,
    });
    if !crate::simd::all_finite(flat) {
        let k = flat.iter().position(|v| !v.is_finite()).unwrap_or(0);
        return Err(demo.overflow(0, k0 + k / d.max(1), k % d.max(1), d));
    }
    Ok(())
}

/// A bound of the kernels in one sample's window (the basis's widest window).
fn window_bound<B: Basis>(basis: &B) -> usize {
    basis.len()
}

/// A hash of everything the phase-only parts depend on: the number of samples, τ, dt,
/// the ridge, the kernels, the integrator and the canonical system (its learning state
/// and one step of it).
fn fingerprint<C: CanonicalSystem, B: Basis>(
    canonical: &C,
    basis: &B,
    integrator: Integrator,
    (p, tau, dt, ridge): (usize, f64, f64, f64),
) -> u64 {
    // FNV-1a over 64-bit words
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |v: u64| {
        h ^= v;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    };
    let s0 = canonical.learning_state();
    let s1 = crate::canonical::advance(canonical, s0, dt / tau, integrator);
    for v in [tau, dt, ridge, s0[0], s0[1], s1[0], s1[1]] {
        eat(v.to_bits());
    }
    eat(p as u64);
    eat(basis.len() as u64);
    eat(integrator as u64);
    for (&c, &w) in basis.centers().iter().zip(basis.widths()) {
        eat(c.to_bits());
        eat(w.to_bits());
    }
    h
}

/// Several demonstrations: per DOF `A_j = Σ amp_j² A0`, `b_j = Σ amp_j B`, one factor per
/// DOF.
#[allow(clippy::too_many_arguments)]
fn pooled<C: CanonicalSystem, B: Basis>(
    canonical: &C,
    basis: &B,
    tr: &Transformation,
    integrator: Integrator,
    dt: f64,
    demos: &[Prepared<'_>],
    (d, free): (usize, usize),
    ridge: f64,
    design: &mut Design,
    w: &mut [f64],
) -> Result<()> {
    let nb = basis.len();
    let n = free;
    let nn = n * n;
    let mut a = vec![0.0; d * nn];
    let mut b = vec![0.0; d * n];
    let mut a0 = vec![0.0; nn];
    design.key = None;
    let Design {
        psi,
        xs,
        gs,
        flat,
        tile,
        rhs_flat: rhs,
        sol,
        cols,
        ..
    } = design;
    for (i, demo) in demos.iter().enumerate() {
        cols.reset(n);
        rhs.clear();
        rhs.resize(n * d, 0.0);
        let bufs = (&mut *xs, &mut *gs, &mut *flat, &mut *tile);
        let r = visit(
            canonical,
            basis,
            tr,
            integrator,
            dt,
            demo,
            (d, true),
            bufs,
            psi,
            |k, win, v, f| {
                let (win, v) = free_part(win, v, nb, n);
                cols.push(k, win, v);
                add_rhs_flat(rhs, n, d, win, v, f);
            },
        );
        r.map_err(|e| e.for_demo(i))?;
        crate::simd::with_simd(Gram {
            cols,
            out: &mut a0[..],
        });
        for (j, &amp) in demo.amp.iter().enumerate().take(d) {
            let (aj, bj) = (
                a.get_mut(j * nn..(j + 1) * nn).unwrap_or(&mut []),
                b.get_mut(j * n..(j + 1) * n).unwrap_or(&mut []),
            );
            for (x, y) in aj.iter_mut().zip(&a0) {
                *x += amp * amp * y;
            }
            for (x, y) in bj.iter_mut().zip(rhs.iter().skip(j).step_by(d.max(1))) {
                *x += amp * y;
            }
        }
    }
    sol.clear();
    sol.resize(n, 0.0);
    let rows = a.chunks_exact_mut(nn.max(1)).zip(b.chunks_exact(n.max(1)));
    for ((aj, bj), wj) in rows.zip(w.chunks_exact_mut(nb.max(1))) {
        if add_ridge(aj, n, ridge).is_none() {
            continue; // a DOF that does not move: zero weights
        }
        let bw = cholesky(aj, n)?;
        cholesky_solve(aj, bw, bj, n, sol);
        for (w, &s) in wj.iter_mut().zip(sol.iter()) {
            *w = s;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::canonical::ExponentialDecay;
    use crate::kernels::GaussianBasis;
    use alloc::borrow::Cow;

    /// A 3-DOF demonstration on the 1 ms grid, as learning prepares it.
    fn prepared(p: usize) -> Prepared<'static> {
        let d = 3;
        let mut y = vec![0.0; p * d];
        for k in 0..p {
            let s = k as f64 / (p - 1) as f64;
            let m = crate::demos::min_jerk(s);
            y[k * d] = m;
            y[k * d + 1] = -2.0 * m + 0.3 * (5.0 * s).sin() * s;
            y[k * d + 2] = 0.5 + 0.7 * m * m;
        }
        let start = y[..d].to_vec();
        let goal = y[(p - 1) * d..].to_vec();
        let amp = goal.iter().zip(&start).map(|(g, s)| g - s).collect();
        Prepared {
            y: Cow::Owned(y),
            yd: Cow::Owned(Vec::new()),
            ydd: Cow::Owned(Vec::new()),
            dt: 0.001,
            tau: (p - 1) as f64 * 0.001,
            goal,
            start,
            amp,
        }
    }

    /// The reference: every kernel at every sample (no window), the normal equations of
    /// each DOF written out, solved by Cholesky; the last `rest` kernels fixed at 0.
    fn dense(
        c: &ExponentialDecay,
        b: &GaussianBasis,
        tr: &Transformation,
        demo: &Prepared<'_>,
        rest: usize,
    ) -> Vec<f64> {
        let (n, d) = (b.len(), 3);
        let m = n - rest;
        let p = demo.y.len() / d;
        let (mut xs, mut gs) = (Vec::new(), Vec::new());
        c.sweep(
            c.learning_state(),
            demo.dt / demo.tau,
            Integrator::Exponential,
            p,
            (&mut xs, &mut gs),
        );
        let mut w = vec![0.0; d * n];
        for j in 0..d {
            let mut a = vec![0.0; m * m];
            let mut rhs = vec![0.0; m];
            for k in 0..p {
                let psi: Vec<f64> = (0..n).map(|i| b.log_activation(i, xs[k]).exp()).collect();
                let sum: f64 = psi.iter().sum();
                let row: Vec<f64> = psi[..m]
                    .iter()
                    .map(|v| v / sum * gs[k] * demo.amp[j])
                    .collect();
                let f = demo.target(tr, k, j, d);
                for r in 0..m {
                    rhs[r] += row[r] * f;
                    for q in 0..m {
                        a[r * m + q] += row[r] * row[q];
                    }
                }
            }
            let mean = (0..m).map(|i| a[i * m + i]).sum::<f64>() / m as f64;
            for i in 0..m {
                a[i * m + i] += 1e-9 * mean;
            }
            let bw = cholesky(&mut a, m).unwrap();
            let mut x = vec![0.0; m];
            cholesky_solve(&a, bw, &rhs, m, &mut x);
            w[j * n..j * n + m].copy_from_slice(&x);
        }
        w
    }

    /// The windowed fit (first and kept-design refit, with and without a rest kernel)
    /// equals the dense normal equations to 10⁻⁸ of the largest weight (the windows drop
    /// activations below e⁻⁵⁰ of the largest; the rest is rounding in sums of ~10³ terms).
    #[test]
    fn equals_the_dense_normal_equations() {
        let tr = Transformation {
            alpha_z: 25.0,
            beta_z: 6.25,
        };
        let c = ExponentialDecay { alpha_x: 3.0 };
        let demo = prepared(1001);
        for (n, rest, overlap) in [(10, 0, 0.5), (20, 1, 0.5), (40, 1, 0.7), (25, 1, 0.2)] {
            let b = GaussianBasis::equally_spaced_along_with_rest(
                n,
                rest,
                |s| libm::exp(-3.0 * s),
                overlap,
            )
            .unwrap();
            let want = dense(&c, &b, &tr, &demo, rest);
            let mut design = Design::default();
            for round in 0..2 {
                let got = least_squares(
                    &c,
                    &b,
                    &tr,
                    Integrator::Exponential,
                    0.001,
                    core::slice::from_ref(&demo),
                    (3, rest),
                    1e-9,
                    &mut design,
                    Vec::new(),
                )
                .unwrap();
                let big = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                for (k, (a, b)) in got.iter().zip(&want).enumerate() {
                    assert!(
                        (a - b).abs() <= 1e-8 * big,
                        "n {n} rest {rest} round {round} weight {k}: {a} vs {b}"
                    );
                }
                if rest > 0 {
                    assert!(got.chunks(b.len()).all(|r| r[b.len() - 1] == 0.0));
                }
            }
            assert!(design.key.is_some() && !design.cols.is_empty());
        }
    }
}
