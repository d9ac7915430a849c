//! Batch locally weighted regression (eqs. 2.13–2.14, the paper's method) with per-kernel
//! confidence intervals: the sums of every kernel over every sample of every
//! demonstration, taken kernel by kernel over the runs of samples each kernel reaches
//! (`Batched::sample_ranges`), eight DOFs at a time; `reference::lwr` is the same in plain
//! code.
// No indexing that could panic on user data (unit tests may index); the hot loops that
// index say beside their `allow` why every index is in bounds.
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

use alloc::vec;
use alloc::vec::Vec;

use crate::canonical::CanonicalSystem;
use crate::error::Result;
use crate::integrate::Integrator;
use crate::kernels::{Basis, Window};
use crate::simd::weighted_sum;
use crate::target::{Prepared, RowTargets, Rows, Targets, LEARN_BLOCK};
use crate::transformation::Transformation;

/// Per-kernel statistics of a batch fit, `D × N` row-major like the weights.
#[derive(Debug, Clone, PartialEq)]
pub struct FitStats {
    /// Number of kernels per DOF.
    pub n_basis: usize,
    /// Standard error of each weight (∞ where the kernel saw no data).
    pub std_err: Vec<f64>,
    /// Weighted residual standard deviation of `f_target` around the kernel's local model.
    pub residual_std: Vec<f64>,
    /// Effective number of samples `(ΣΨ)² / ΣΨ²` under each kernel (shared by DOFs).
    pub support: Vec<f64>,
}

impl FitStats {
    /// Confidence interval `w ± z·se` of weight `kernel` of DOF `dof` (`z = 1.96` for 95 %).
    pub fn interval(
        &self,
        weights: &[f64],
        dof: usize,
        kernel: usize,
        z: f64,
    ) -> Option<(f64, f64)> {
        let i = dof * self.n_basis + kernel;
        let (w, se) = (*weights.get(i)?, *self.std_err.get(i)?);
        se.is_finite().then_some((w - z * se, w + z * se))
    }
}

/// The buffers of batch LWR, kept between fits by [`DiscreteLearner`].
#[derive(Debug, Clone, Default)]
pub(crate) struct Workspace {
    sums: [Vec<f64>; 11],
    xs: Vec<f64>,
    gs: Vec<f64>,
    tile: Vec<f64>,
    ranges: Vec<(usize, usize)>,
    kb: KernelMajor,
    /// the weights' memory for the next fit (the last model's, after a refit in place)
    pub(crate) weights: Vec<f64>,
    /// the phase-only parts of the least-squares fit
    pub(crate) design: crate::lsq::Design,
    /// trailing kernels whose weights are fixed at 0 (the rest kernel)
    pub(crate) rest: usize,
}

/// Accumulates the LWR sums of eq. 2.14 over demonstrations in the buffers of `ws` and
/// returns the weights and, when `stats`, the per-kernel statistics. Fails on a non-finite
/// `f_target`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn regress<C: CanonicalSystem, B: Basis>(
    canonical: &C,
    basis: &B,
    tr: &Transformation,
    integrator: Integrator,
    dt: f64,
    demos: &[Prepared<'_>],
    d: usize,
    stats: bool,
    ws: &mut Workspace,
) -> Result<(Vec<f64>, Option<FitStats>)> {
    let n = basis.len();
    let d1 = d.max(1);
    let Workspace {
        sums,
        xs,
        gs,
        tile,
        ranges,
        kb,
        weights,
        ..
    } = ws;
    let [num, den, ff, p2x2, sp, sp2, psi, num_k, ff_k, g2, pg2] = sums;
    // ξ = gate · amp_j with amp_j constant per demonstration, so the sums over ξ² are one
    // per kernel (Σ Ψ gate², Σ Ψ² gate²) scaled by amp_j² per demonstration; the per-DOF
    // sums are kept kernel-major (n × d) while a demonstration is accumulated.
    // (the sums only statistics need are sized, not cleared, when they are not wanted)
    let stat = |v: &mut Vec<f64>, n: usize| {
        if stats {
            v.clear();
        }
        v.resize(n, 0.0);
    };
    // (the totals are not used for one demonstration without statistics either)
    let total = |v: &mut Vec<f64>| {
        if stats || demos.len() > 1 {
            v.clear();
        }
        v.resize(d * n, 0.0);
    };
    total(num); // Σ Ψ ξ f     (dof-major, all demos)
    total(den); // Σ Ψ ξ²
    stat(ff, d * n); // Σ Ψ f²
    stat(p2x2, d * n); // Σ Ψ² ξ²
    stat(sp, n); // Σ Ψ
    stat(sp2, n); // Σ Ψ²
    let psi = zeroed(psi, n);
    ranges.clear();
    ranges.resize(n, (0, 0));
    for (i, demo) in demos.iter().enumerate() {
        let num_k = zeroed(num_k, n * d); // Σ Ψ gate f  (kernel-major, this demo)
        stat(ff_k, n * d); // Σ Ψ f²
        let g2 = zeroed(g2, n); // Σ Ψ gate²
        stat(pg2, n); // Σ Ψ² gate²
        let (ff_k, pg2) = (&mut ff_k[..], &mut pg2[..]);
        let p = demo.y.len() / d1;
        demo.goal_tile(d, tile);
        let mut s = canonical.learning_state();
        // blocks of samples bound the extra memory and keep the buffers in the cache
        for k0 in (0..p).step_by(LEARN_BLOCK) {
            let k1 = (k0 + LEARN_BLOCK).min(p);
            xs.clear();
            gs.clear();
            s = canonical.sweep(s, dt / demo.tau, integrator, k1 - k0, (&mut *xs, &mut *gs));
            if d <= 8 && demo.yd.is_empty() && demo.ydd.is_empty() {
                // positions alone, at most eight DOFs: f_target straight into the rows
                kb.f.resize(k1 - k0);
                // checked through the sums below: every sample a kernel reaches enters its
                // sums multiplied by a (possibly zero) weight, so a value that is not
                // finite makes them NaN or ∞
                crate::simd::with_simd(RowTargets {
                    demo,
                    tr,
                    d,
                    rows: (k0, k1),
                    out: &mut kb.f,
                });
            } else {
                // every value is written below
                kb.flat.resize((k1 - k0) * d, 0.0);
                crate::simd::with_simd(Targets {
                    demo,
                    tr,
                    d,
                    tile,
                    rows: (k0, k1),
                    out: &mut kb.flat,
                });
                if !crate::simd::all_finite(&kb.flat) {
                    let k = kb.flat.iter().position(|v| !v.is_finite()).unwrap_or(0);
                    return Err(demo.overflow(i, k0 + k / d1, k % d1, d));
                }
                kb.rows(d);
            }
            let mut sums = Sums {
                sp,
                sp2,
                g2,
                pg2,
                num: num_k,
                ff: ff_k,
            };
            if basis.sample_ranges(xs, ranges) {
                kb.run(basis, d, (xs, gs), ranges, stats, sums);
            } else {
                let rows = kb.f.chunks_exact(d.div_ceil(8).max(1));
                for ((&x, &gate), ft) in xs.iter().zip(&*gs).zip(rows) {
                    let win = basis.activations(x, psi);
                    let ft = ft.as_flattened().get(..d).unwrap_or(&[]);
                    add_sample(psi, win, gate, ft, &mut sums);
                }
            }
            if !crate::simd::all_finite(num_k) || (stats && !crate::simd::all_finite(ff_k)) {
                // name the first target of the block that is not finite, if one is
                let bad =
                    kb.f.chunks_exact(d.div_ceil(8).max(1))
                        .enumerate()
                        .find_map(|(k, r)| {
                            let r = r.as_flattened().get(..d).unwrap_or(&[]);
                            r.iter().position(|x| !x.is_finite()).map(|j| (k, j))
                        });
                if let Some((row, j)) = bad {
                    return Err(demo.overflow(i, k0 + row, j, d));
                }
            }
        }
        if demos.len() == 1 && !stats {
            // the weights straight from the one demonstration's sums (as `fold_demo` and
            // the division below would give them)
            let mut w = core::mem::take(weights);
            w.clear();
            w.resize(d * n, 0.0);
            for (j, (w, &a)) in w.chunks_exact_mut(n.max(1)).zip(&demo.amp).enumerate() {
                let col = num_k.iter().skip(j).step_by(d1);
                for ((w, &nk), &g2) in w.iter_mut().zip(col).zip(&*g2) {
                    let den = a * a * g2;
                    if den > 1e-300 {
                        *w = (a * nk) / den;
                    }
                }
            }
            return Ok((w, None));
        }
        fold_demo(
            demo,
            (d, n, stats),
            (num_k, ff_k, g2, pg2),
            (num, ff, den, p2x2),
        );
    }
    let (sp, sp2, num, den, ff, p2x2) = (&sp[..], &sp2[..], &num[..], &den[..], &ff[..], &p2x2[..]);
    // w = num / den where the kernel saw data; written so that it vectorizes
    let w: Vec<f64> = num
        .iter()
        .zip(den)
        .map(|(&num, &den)| if den > 1e-300 { num / den } else { 0.0 })
        .collect();
    if !stats {
        return Ok((w, None));
    }
    let mut std_err = vec![f64::INFINITY; d * n];
    let mut residual_std = vec![f64::INFINITY; d * n];
    // DOF by DOF (rows of N), kernel by kernel
    let outs = std_err
        .chunks_exact_mut(n.max(1))
        .zip(residual_std.chunks_exact_mut(n.max(1)));
    let ins = w.chunks_exact(n.max(1)).zip(num.chunks_exact(n.max(1)));
    let ins = ins.zip(den.chunks_exact(n.max(1)));
    let ins = ins.zip(ff.chunks_exact(n.max(1)).zip(p2x2.chunks_exact(n.max(1))));
    for ((se, rs), (((w, num), den), (ff, p2x2))) in outs.zip(ins) {
        let outs = se.iter_mut().zip(rs.iter_mut());
        let ins = w.iter().zip(num).zip(den.iter().zip(ff.iter().zip(p2x2)));
        for (((se, rs), ((&w, &num), (&den, (&ff, &p2x2)))), (&sp, &sp2)) in
            outs.zip(ins).zip(sp.iter().zip(sp2))
        {
            let rss = (ff - 2.0 * w * num + w * w * den).max(0.0);
            let dof = sp - sp2 / sp;
            let var = rss / dof;
            if den > 1e-300 && dof > 0.0 {
                *rs = libm::sqrt(var);
                *se = libm::sqrt(var * p2x2) / den;
            }
        }
    }
    let support = sp
        .iter()
        .zip(sp2)
        .map(|(&sp, &sp2)| if sp2 > 0.0 { sp * sp / sp2 } else { 0.0 })
        .collect();
    let stats = FitStats {
        n_basis: n,
        std_err,
        residual_std,
        support,
    };
    Ok((w, Some(stats)))
}

/// Adds one sample (activations `psi` in the window `win`, gate, `f_target` of every DOF)
/// to the kernel-major LWR sums: the path of bases without [`Batched::sample_ranges`](crate::kernels::Batched::sample_ranges).
// in bounds: `regress` is instantiated only with the crate's bases (Gaussian, von Mises),
// whose `activations` windows index below N = `psi.len()` (`scan`: `out.len() == N`);
// `sp`, `sp2`, `g2`, `pg2` hold N and `num`, `ff` N·D values, D = `ft.len()`
#[allow(clippy::indexing_slicing)]
#[inline]
fn add_sample(psi: &[f64], win: Window, gate: f64, ft: &[f64], sums: &mut Sums<'_>) {
    let (n, d) = (psi.len(), ft.len());
    for i in win.indices(n) {
        let ps = psi[i];
        if ps == 0.0 {
            continue;
        }
        sums.sp[i] += ps;
        sums.sp2[i] += ps * ps;
        sums.g2[i] += ps * gate * gate;
        sums.pg2[i] += ps * ps * gate * gate;
        let pg = ps * gate;
        let (nk, fk) = (
            &mut sums.num[i * d..(i + 1) * d],
            &mut sums.ff[i * d..(i + 1) * d],
        );
        for ((nv, fv), f) in nk.iter_mut().zip(fk.iter_mut()).zip(ft) {
            *nv += pg * f;
            *fv += ps * f * f;
        }
    }
}

/// The LWR sums of one demonstration, kernel-major (`N × D` for the per-DOF ones).
struct Sums<'a> {
    sp: &'a mut [f64],
    sp2: &'a mut [f64],
    g2: &'a mut [f64],
    pg2: &'a mut [f64],
    num: &'a mut [f64],
    ff: &'a mut [f64],
}

/// Adds one demonstration's kernel-major sums, scaled by its `amp_j`, to the DOF-major
/// totals `(num, ff, den, p2x2)`.
fn fold_demo(
    demo: &Prepared<'_>,
    (d, n, stats): (usize, usize, bool),
    (num_k, ff_k, g2, pg2): (&[f64], &[f64], &[f64], &[f64]),
    (num, ff, den, p2x2): (&mut [f64], &mut [f64], &mut [f64], &mut [f64]),
) {
    let (d, n) = (d.max(1), n.max(1));
    let rows = num.chunks_exact_mut(n).zip(den.chunks_exact_mut(n));
    for (j, ((num, den), &a)) in rows.zip(&demo.amp).enumerate() {
        // column j of the kernel-major N × D sums
        let col = num_k.iter().skip(j).step_by(d);
        for (((num, den), nk), g2) in num.iter_mut().zip(den.iter_mut()).zip(col).zip(g2) {
            *num += a * nk;
            *den += a * a * g2;
        }
    }
    if !stats {
        return;
    }
    let rows = ff.chunks_exact_mut(n).zip(p2x2.chunks_exact_mut(n));
    for (j, ((ff, p2x2), &a)) in rows.zip(&demo.amp).enumerate() {
        let col = ff_k.iter().skip(j).step_by(d);
        for (((ff, p2x2), fk), pg2) in ff.iter_mut().zip(p2x2.iter_mut()).zip(col).zip(pg2) {
            *ff += fk;
            *p2x2 += a * a * pg2;
        }
    }
}

/// A row of eight lanes on a cache line of its own.
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(64))]
struct Line([f64; 8]);

/// [`Rows`] whose rows start on cache lines (a vector load of a row touches one line).
#[derive(Debug, Clone, Default)]
struct RowBuf(Vec<Line>);

impl RowBuf {
    /// `n` rows (new ones zero).
    fn resize(&mut self, n: usize) {
        self.0.resize(n, Line::default());
    }
}

impl core::ops::Deref for RowBuf {
    type Target = Rows;
    fn deref(&self) -> &Rows {
        // SAFETY: `Line` is `repr(C)` around one `[f64; 8]` (64 bytes, so no padding):
        // same size and a stricter alignment, so the slice reinterprets in place
        unsafe { core::slice::from_raw_parts(self.0.as_ptr().cast::<[f64; 8]>(), self.0.len()) }
    }
}

impl core::ops::DerefMut for RowBuf {
    fn deref_mut(&mut self) -> &mut Rows {
        // SAFETY: as in `deref`, and the borrow is unique
        unsafe {
            core::slice::from_raw_parts_mut(self.0.as_mut_ptr().cast::<[f64; 8]>(), self.0.len())
        }
    }
}

/// Buffers of the kernel-major LWR sums: every kernel reads the run of samples where it
/// is active ([`Batched::sample_ranges`](crate::kernels::Batched::sample_ranges)) in contiguous, vectorized loops, instead of every
/// sample walking its window of kernels.
#[derive(Debug, Clone, Default)]
struct KernelMajor {
    /// `f_target` (eq. 2.12) of the block, `D` values per sample
    flat: Vec<f64>,
    /// the same as [`Rows`]
    f: RowBuf,
    psi: Vec<f64>,
    pg: Vec<f64>,
}

impl KernelMajor {
    /// `self.f` from `self.flat` (`d` DOFs).
    fn rows(&mut self, d: usize) {
        let c8 = d.div_ceil(8).max(1);
        let p = self.flat.len() / d.max(1);
        self.f.resize(p * c8);
        if c8 == 1 {
            // eight values from each row's start: the lanes past D are the next row's
            for (k, o) in self.f.iter_mut().enumerate() {
                if let Some(v) = self.flat.get(k * d..).and_then(|r| r.first_chunk::<8>()) {
                    *o = *v;
                } else {
                    let tail = self.flat.get(k * d..).unwrap_or(&[]);
                    *o = [0.0; 8];
                    o.iter_mut().zip(tail).for_each(|(o, &v)| *o = v);
                }
            }
            return;
        }
        for (row, o) in self.flat.chunks_exact(d).zip(self.f.chunks_exact_mut(c8)) {
            for (chunk, o) in row.chunks(8).zip(o.iter_mut()) {
                *o = [0.0; 8];
                o.iter_mut().zip(chunk).for_each(|(o, &v)| *o = v);
            }
        }
    }

    /// Adds the block (phases `xs`, gates `gs`, `f_target` rows in `self.f`) to the sums;
    /// the sums only statistics need when `stats`.
    fn run<B: Basis>(
        &mut self,
        basis: &B,
        d: usize,
        (xs, gs): (&[f64], &[f64]),
        ranges: &[(usize, usize)],
        stats: bool,
        s: Sums<'_>,
    ) {
        // the per-kernel buffers need only the longest run of samples
        let longest = ranges
            .iter()
            .map(|(a, b)| b.saturating_sub(*a))
            .max()
            .unwrap_or(0);
        for b in [&mut self.psi, &mut self.pg] {
            b.clear();
            b.resize(longest, 0.0);
        }
        let l = LwrLoop {
            basis,
            d,
            xs,
            gs,
            ranges,
            f: &self.f,
            psi: &mut self.psi,
            pg: &mut self.pg,
            s,
        };
        if stats {
            crate::simd::with_simd(WithStats::<_, true>(l));
        } else {
            crate::simd::with_simd(WithStats::<_, false>(l));
        }
    }
}

/// The loop of [`KernelMajor::run`].
struct LwrLoop<'a, B> {
    basis: &'a B,
    d: usize,
    xs: &'a [f64],
    gs: &'a [f64],
    ranges: &'a [(usize, usize)],
    f: &'a Rows,
    psi: &'a mut [f64],
    pg: &'a mut [f64],
    s: Sums<'a>,
}

/// [`LwrLoop`] with (`true`) or without the sums of the statistics.
struct WithStats<L, const STATS: bool>(L);

impl<'a, B: Basis, const STATS: bool> crate::simd::VectorLoop for WithStats<LwrLoop<'a, B>, STATS> {
    type Output = ();
    // in bounds: a kernel is skipped unless `a < b ≤ P` = `xs.len()` = `gs.len()` and
    // `b − a ≤ psi.len()` = `pg.len()`; `i < N`, and `regress` sized `sp`, `sp2`, `g2`,
    // `pg2` N and `num`, `ff` N·D
    #[allow(clippy::indexing_slicing)]
    #[inline(always)]
    fn run<const FMA: bool>(self) {
        let l = self.0;
        let sum_of = crate::simd::sum_of::<1, FMA>;
        let dot = crate::simd::sum_of::<2, FMA>;
        let (xs, gs, f, d, s) = (l.xs, l.gs, l.f, l.d, l.s);
        let p = xs.len();
        for (i, &(a, b)) in l.ranges.iter().enumerate().take(l.basis.len()) {
            if a >= b || b > p || b - a > l.psi.len() {
                continue;
            }
            let (ps, pgs) = (&mut l.psi[..b - a], &mut l.pg[..b - a]);
            let (xk, gk) = (&xs[a..b], &gs[a..b]);
            if STATS {
                // simple loops: the exp one vectorizes
                l.basis.log_activations(i, xk, ps);
                for ps in ps.iter_mut() {
                    *ps = crate::kernels::exp_clamped::<FMA>(*ps);
                }
                for ((pg, ps), g) in pgs.iter_mut().zip(ps.iter()).zip(gk) {
                    *pg = ps * g;
                }
                let (ps, pgs) = (&*ps, &*pgs);
                s.g2[i] += dot([pgs, gk]);
                s.sp[i] += sum_of([ps]);
                s.sp2[i] += dot([ps, ps]);
                s.pg2[i] += dot([pgs, pgs]);
            } else {
                // Ψ ξ in one plain map (it vectorizes), then Σ Ψ ξ²
                if let Some((c, h)) = l.basis.gaussian(i) {
                    for ((o, &x), &g) in pgs.iter_mut().zip(xk).zip(gk) {
                        let d = x - c;
                        *o = crate::kernels::exp_nonpositive_clamped::<FMA>(-h * d * d) * g;
                    }
                } else {
                    l.basis.log_activations(i, xk, ps);
                    for ((o, &p), &g) in pgs.iter_mut().zip(&*ps).zip(gk) {
                        *o = crate::kernels::exp_clamped::<FMA>(p) * g;
                    }
                }
                s.g2[i] += dot([pgs, gk]);
            }
            let (ps, pgs) = (&*ps, &*pgs);
            // Σ Ψ ξ f_j (and Σ Ψ f_j²), eight DOFs at a time
            let c8 = d.div_ceil(8);
            let rows = f.get(a * c8..b * c8).unwrap_or(&[]);
            let (num, ff) = (
                &mut s.num[i * d..(i + 1) * d],
                &mut s.ff[i * d..(i + 1) * d],
            );
            for c in 0..c8 {
                let (an, af) = dof_sums::<FMA, STATS>(ps, pgs, rows, c8, c);
                for (o, v) in num.iter_mut().skip(8 * c).zip(an) {
                    *o += v;
                }
                if STATS {
                    for (o, v) in ff.iter_mut().skip(8 * c).zip(af) {
                        *o += v;
                    }
                }
            }
        }
    }
}

/// `(Σ_k pg_k f_kj, Σ_k ps_k f_kj²)` for the eight DOFs `j = 8c … 8c + 7` of the
/// [`Rows`] (`c8` vectors per sample, from the first sample); the second only when
/// `STATS`. Four samples at a time into independent partial sums, which breaks the
/// add-latency chain.
#[inline(always)]
fn dof_sums<const FMA: bool, const STATS: bool>(
    ps: &[f64],
    pg: &[f64],
    rows: &Rows,
    c8: usize,
    c: usize,
) -> ([f64; 8], [f64; 8]) {
    if c8 == 1 {
        let n = pg.len().min(rows.len());
        let (pg, rows) = (pg.get(..n).unwrap_or(&[]), rows.get(..n).unwrap_or(&[]));
        if !STATS {
            return (weighted_sum::<FMA>(pg, rows), [0.0; 8]);
        }
        return weighted_sums::<FMA>(ps.get(..n).unwrap_or(&[]), pg, rows);
    }
    let (mut an, mut af) = ([0.0; 8], [0.0; 8]);
    let rows = rows.iter().skip(c).step_by(c8.max(1));
    for ((&p, &q), r) in ps.iter().zip(pg).zip(rows) {
        for ((a, f), &x) in an.iter_mut().zip(af.iter_mut()).zip(r) {
            *a = crate::simd::madd::<FMA>(q, x, *a);
            if STATS {
                *f = crate::simd::madd::<FMA>(p * x, x, *f);
            }
        }
    }
    (an, af)
}

/// `a += w · r` lane by lane.
#[inline(always)]
fn fma8<const FMA: bool>(a: &mut [f64; 8], w: f64, r: &[f64; 8]) {
    for (a, &x) in a.iter_mut().zip(r) {
        *a = crate::simd::madd::<FMA>(w, x, *a);
    }
}

/// `a += (p · r) · r` lane by lane.
#[inline(always)]
fn fma8_sq<const FMA: bool>(a: &mut [f64; 8], p: f64, r: &[f64; 8]) {
    for (a, &x) in a.iter_mut().zip(r) {
        *a = crate::simd::madd::<FMA>(p * x, x, *a);
    }
}

/// The lanes of four partial sums added.
// in bounds: `l < 8` indexes arrays of eight
#[allow(clippy::indexing_slicing)]
#[inline(always)]
fn total(a: [f64; 8], b: [f64; 8], c: [f64; 8], d: [f64; 8]) -> [f64; 8] {
    let mut t = [0.0; 8];
    for (l, t) in t.iter_mut().enumerate() {
        *t = (a[l] + b[l]) + (c[l] + d[l]);
    }
    t
}

/// `(Σ_k q_k r_k, Σ_k p_k r_k²)` lane by lane, each over four independent partial sums.
#[inline(always)]
fn weighted_sums<const FMA: bool>(p: &[f64], q: &[f64], rows: &Rows) -> ([f64; 8], [f64; 8]) {
    let (mut a0, mut a1, mut a2, mut a3) = ([0.0; 8], [0.0; 8], [0.0; 8], [0.0; 8]);
    let (mut f0, mut f1, mut f2, mut f3) = ([0.0; 8], [0.0; 8], [0.0; 8], [0.0; 8]);
    let (p4, pr) = p.as_chunks::<4>();
    let (q4, qr) = q.as_chunks::<4>();
    let (r4, rr) = rows.as_chunks::<4>();
    for ((p, q), r) in p4.iter().zip(q4).zip(r4) {
        fma8::<FMA>(&mut a0, q[0], &r[0]);
        fma8::<FMA>(&mut a1, q[1], &r[1]);
        fma8::<FMA>(&mut a2, q[2], &r[2]);
        fma8::<FMA>(&mut a3, q[3], &r[3]);
        fma8_sq::<FMA>(&mut f0, p[0], &r[0]);
        fma8_sq::<FMA>(&mut f1, p[1], &r[1]);
        fma8_sq::<FMA>(&mut f2, p[2], &r[2]);
        fma8_sq::<FMA>(&mut f3, p[3], &r[3]);
    }
    for ((&p, &q), r) in pr.iter().zip(qr).zip(rr) {
        fma8::<FMA>(&mut a0, q, r);
        fma8_sq::<FMA>(&mut f0, p, r);
    }
    (total(a0, a1, a2, a3), total(f0, f1, f2, f3))
}

/// `v` holding `n` zeros, its memory reused.
fn zeroed(v: &mut Vec<f64>, n: usize) -> &mut [f64] {
    v.clear();
    v.resize(n, 0.0);
    v
}
