//! The function approximator: normalized kernels driven by the phase (eqs. 2.3, 2.4, 2.6, 2.7).
//!
//! [`Basis`] is the paper's "any other choice is possible" point for the kernels; the
//! implementations are Gaussian kernels in `x` ([`GaussianBasis`], eq. 2.4), von Mises
//! kernels on the circle ([`VonMisesBasis`], eq. 2.7) and their 2-D Fourier form
//! ([`FourierBasis`], eqs. 2.21–2.22). The trait is sealed: its batched evaluations, which
//! rollouts and learning use, sit in a crate-private supertrait.
//!
//! Kernels far from the current phase are skipped *exactly*: every kernel whose
//! log-activation is provably more than [`CUTOFF`] below the largest one (or below
//! `CUTOFF` in absolute terms, for the unnormalized sums of learning) is left out.
//! `e^-50 ≈ 2·10⁻²²` is a million times smaller than double-precision epsilon, so the
//! result is the full sum to rounding. Activations are computed relative to the largest
//! one, so `Σ Ψ_i` never underflows to 0 and the forcing term is never NaN.
// No indexing that could panic on user data (unit tests may index); the hot loops that
// index say beside their `allow` why every index is in bounds.
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

use alloc::vec;
use alloc::vec::Vec;
use core::f64::consts::TAU as TWO_PI;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Log-activations more than this below the reference are skipped (see module docs).
pub const CUTOFF: f64 = -50.0;

/// The overlap (activation of a kernel at its neighbour's centre) of Schaal's `dcp.m`:
/// it evaluates `exp(−½ D (x − c)²)` with `D = 1/(0.55 Δc)²`, i.e. `h = 1/(2 (0.55 Δc)²)`,
/// whose value one spacing away is `e^{−1/(2·0.55²)} ≈ 0.19`.
pub const DCP_OVERLAP: f64 = 0.191_468_076_289_939_4;

/// `e^x` for the kernel activations (`x ≤ 0`): `f64::exp` with `std`; without it a range
/// reduction `x = k ln2 + r`, `|r| ≤ ln2/2`, and a degree-13 Taylor polynomial (truncation
/// < 10⁻¹⁷ relative, within a few ulp of `exp`), falling back to `libm::exp` outside
/// `(−708, 0]`.
#[inline]
pub(crate) fn exp_nonpositive(x: f64) -> f64 {
    // with std, the platform's exp is faster (measured 4.1 vs 7.3 ns)
    #[cfg(feature = "std")]
    {
        x.exp()
    }
    #[cfg(not(feature = "std"))]
    {
        exp_poly(x)
    }
}

/// The polynomial `exp` used without `std` (see [`exp_nonpositive`]); with `std` only
/// its unit test uses it.
#[inline]
#[cfg_attr(feature = "std", allow(dead_code))]
pub(crate) fn exp_poly(x: f64) -> f64 {
    if !(x > -708.0 && x <= 0.0) {
        return libm::exp(x);
    }
    const LOG2E: f64 = core::f64::consts::LOG2_E;
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000); // fdlibm's ln2 split
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    const SHIFT: f64 = 6_755_399_441_055_744.0; // 1.5 · 2^52: rounds to nearest
    let kf = (x * LOG2E + SHIFT) - SHIFT;
    let r = (x - kf * LN2_HI) - kf * LN2_LO;
    let mut p = 1.0 / 6_227_020_800.0;
    for c in [
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
        1.0,
        1.0,
    ] {
        p = p * r + c;
    }
    let scale = f64::from_bits(((kf as i64 + 1023) as u64) << 52);
    p * scale
}

/// `e^a` for `a ∈ [−700, 700]` (clamped outside) without branches, so that loops over
/// arrays of activations vectorize: the range reduction and polynomial of [`exp_poly`],
/// with `2^k` built from the bits of the rounding sum (no float-to-integer conversion).
/// Used by the batched kernel evaluations, where an activation below `e^-700` is exactly
/// as negligible as one below `e^CUTOFF`. `FMA`: fused multiply-adds (see
/// [`crate::simd::madd`]).
#[inline(always)]
pub(crate) fn exp_clamped<const FMA: bool>(a: f64) -> f64 {
    exp_in_range::<FMA>(a.clamp(-700.0, 700.0))
}

/// [`exp_clamped`] for `a ≤ 0` (log-activations): only the lower clamp.
#[inline(always)]
pub(crate) fn exp_nonpositive_clamped<const FMA: bool>(a: f64) -> f64 {
    // (a comparison, not f64::max: one instruction)
    exp_in_range::<FMA>(if a > -700.0 { a } else { -700.0 })
}

/// The `e^a` of [`exp_clamped`] for `a ∈ [−700, 700]`.
#[inline(always)]
fn exp_in_range<const FMA: bool>(a: f64) -> f64 {
    use crate::simd::madd;
    const LOG2E: f64 = core::f64::consts::LOG2_E;
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    const SHIFT: f64 = 6_755_399_441_055_744.0; // 1.5 · 2^52
    let t = madd::<FMA>(a, LOG2E, SHIFT);
    let kf = t - SHIFT;
    let r = madd::<FMA>(-kf, LN2_LO, madd::<FMA>(-kf, LN2_HI, a));
    // degree 13 by Estrin's scheme (depth 8 instead of Horner's 26)
    let (r2, p01) = (r * r, 1.0 + r);
    let (r4, p23) = (r2 * r2, madd::<FMA>(r, 1.0 / 6.0, 0.5));
    let r8 = r4 * r4;
    let p45 = madd::<FMA>(r, 1.0 / 120.0, 1.0 / 24.0);
    let p67 = madd::<FMA>(r, 1.0 / 5_040.0, 1.0 / 720.0);
    let p89 = madd::<FMA>(r, 1.0 / 362_880.0, 1.0 / 40_320.0);
    let p1011 = madd::<FMA>(r, 1.0 / 39_916_800.0, 1.0 / 3_628_800.0);
    let p1213 = madd::<FMA>(r, 1.0 / 6_227_020_800.0, 1.0 / 479_001_600.0);
    let q0 = madd::<FMA>(r2, p23, p01);
    let q4 = madd::<FMA>(r2, p67, p45);
    let q8 = madd::<FMA>(r2, p1011, p89);
    let p = madd::<FMA>(r8, madd::<FMA>(r4, p1213, q8), madd::<FMA>(r4, q4, q0));
    // t's mantissa holds 2^51 + k: subtracting SHIFT's bits leaves k (two's complement)
    let k = t.to_bits().wrapping_sub(SHIFT.to_bits());
    p * f64::from_bits(k.wrapping_add(1023) << 52)
}

/// Indices `start, start+1, … (mod n)` of the kernels that contribute.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Window {
    /// First index.
    pub start: usize,
    /// Number of indices (wrapping modulo the kernel count for circular bases).
    pub len: usize,
}

impl Window {
    /// Iterates over the kernel indices of the window.
    #[inline]
    pub fn indices(self, n: usize) -> impl Iterator<Item = usize> {
        (0..self.len).map(move |k| {
            let i = self.start + k;
            if i >= n {
                i - n
            } else {
                i
            }
        })
    }
}

/// A set of kernels `Ψ_i(phase)` with centres `c_i` and widths `h_i`. Sealed: implemented
/// by [`GaussianBasis`], [`VonMisesBasis`] and [`FourierBasis`].
pub trait Basis: batched::Batched {
    /// Number of kernels.
    fn len(&self) -> usize;
    /// True when there are no kernels.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Centres `c_i`.
    fn centers(&self) -> &[f64];
    /// Widths `h_i`.
    fn widths(&self) -> &[f64];
    /// `ln Ψ_i(phase)`; `i < len()`.
    fn log_activation(&self, i: usize, phase: f64) -> f64;
    /// Index of a kernel whose centre is nearest to `phase`.
    fn nearest(&self, phase: f64) -> usize;
    /// Whether indices wrap around (periodic basis).
    fn circular(&self) -> bool;

    /// Writes `Ψ_i / max_k Ψ_k` for the active kernels into `out[i]` and returns the
    /// window and `Σ_i Ψ_i / max_k Ψ_k` (≥ 1 whenever the basis is non-empty).
    /// `out.len()` must be `len()`; otherwise an empty window is returned. The window lies
    /// in `0..len()` (`start < len()`, `len ≤ len()`): the DMPs index with it.
    fn normalized(&self, phase: f64, out: &mut [f64]) -> (Window, f64) {
        normalized_general(self, phase, out)
    }

    /// Writes the unnormalized `Ψ_i(phase)` of the kernels above `e^CUTOFF` into `out`.
    fn activations(&self, phase: f64, out: &mut [f64]) -> Window {
        let (w, _) = scan(self, phase, false, out);
        for i in w.indices(out.len()) {
            if let Some(o) = out.get_mut(i) {
                *o = exp_nonpositive(*o);
            }
        }
        w
    }
}

pub(crate) use batched::{Batched, Scratch};

/// The batched and internal evaluations behind [`Basis`] that rollouts and learning use:
/// its supertrait, which only this crate can name, call or implement (so `Basis` is
/// implemented by the crate's bases only).
mod batched {
    use super::*;

    /// The internal part of [`Basis`].
    pub trait Batched {
        /// `(c_i, h_i)` when kernel `i` is the Gaussian `Ψ_i = exp(−h_i (phase − c_i)²)` of
        /// eq. 2.4, with `ln Ψ_i` computed as `−h_i · d · d`, `d = phase − c_i` (so that batched
        /// loops may compute it inline, to the same bits); `None` otherwise.
        fn gaussian(&self, _i: usize) -> Option<(f64, f64)> {
            None
        }

        /// `ln Ψ_i` of every phase into `out` (as many as both hold); `i < len()`.
        fn log_activations(&self, i: usize, phases: &[f64], out: &mut [f64])
        where
            Self: Basis,
        {
            for (o, &p) in out.iter_mut().zip(phases) {
                *o = self.log_activation(i, p);
            }
        }

        /// Upper bound of `ln Ψ_k(phase)` for the kernels strictly beyond `i` when walking
        /// away from `nearest` (`k = i+dir, i+2dir, …`); `+∞` when no bound is known.
        /// `dir` is `+1` or `-1`.
        fn bound_after(&self, i: usize, dir: isize, phase: f64) -> f64;

        /// The batched form of [`Basis::normalized`] used by rollouts: for every phase `p_e`
        /// and DOF `j`, the normalized weighted mean `Σ_i Ψ_i(p_e) w_ji / Σ_i Ψ_i(p_e)` (the
        /// kernel part of eqs. 2.3 and 2.6), written DOF-major into `out[j·m + e]`,
        /// `m = phases.len()`. `weights` is `D × N` row-major. Sizes that do not fit leave `out`
        /// zeroed. Equal to the per-phase sums to rounding.
        fn weighted_means(&self, phases: &[f64], weights: &[f64], out: &mut [f64], sc: &mut Scratch)
        where
            Self: Basis,
        {
            weighted_means_general(self, phases, weights, out, sc);
        }

        /// The sample-major form of [`Batched::weighted_means`] that the batched rollouts use:
        /// `out` holds one row of `L = out.len() / phases.len()` lanes per phase, and `wt` one
        /// row of `L` lanes per kernel (`wt[i·L + j]` the weight of kernel `i` for DOF
        /// `j < dofs`, **ones** in lane `dofs`, zeros beyond; built by `kernel_rows`). Writes
        /// `out[e·L + l] = Σ_i Ψ̃_i(p_e) wt[i·L + l]`, with lane `dofs` the normalizer
        /// `Σ_i Ψ̃_i(p_e)`, where `Ψ̃_i = Ψ_i / r_e` is relative to a reference `r_e` of the
        /// sample that keeps every `Ψ̃_i ≤ 1` and the normalizer far from underflow (≥ e⁻³⁰).
        /// So `out[e·L + j] / out[e·L + dofs]` is the normalized mean of DOF `j`, equal to
        /// [`Batched::weighted_means`] to rounding. Sizes that do not fit (`wt` not `N·L` long,
        /// `dofs ≥ L`) leave `out` zeroed.
        fn weighted_rows(
            &self,
            phases: &[f64],
            dofs: usize,
            wt: &[f64],
            out: &mut [f64],
            sc: &mut Scratch,
        ) where
            Self: Basis,
        {
            weighted_rows_general(self, phases, dofs, wt, out, sc);
        }

        /// For a whole sequence of phases, the samples `[first, end)` where kernel `i`'s
        /// log-activation is at least [`CUTOFF`], into `out[i]` — the unnormalized activations
        /// of learning, kernel by kernel. `false` (the default) when the basis cannot tell for
        /// these phases; learning then goes sample by sample through [`Basis::activations`].
        fn sample_ranges(&self, phases: &[f64], out: &mut [(usize, usize)]) -> bool {
            let _ = (phases, out);
            false
        }
    }

    /// Reusable buffers of `Batched::weighted_means` (grown as needed, never shrunk).
    #[derive(Debug, Clone, Default)]
    pub struct Scratch {
        pub(super) f: Vec<f64>,
        pub(super) g: Vec<f64>,
        pub(super) idx: Vec<usize>,
        /// kernel rows and sample rows of `GaussianBasis::weighted_means`
        pub(super) wt: Vec<f64>,
        pub(super) rows: Vec<f64>,
        pub(super) tiles: Vec<usize>,
    }
}

/// Lanes per sample of [`Batched::weighted_rows`] for `d` DOFs: the smallest of 2, 4, 8 or a
/// multiple of 8 that holds the `d` DOFs and the normalizer lane.
pub(crate) fn row_lanes(d: usize) -> usize {
    match d + 1 {
        0..=2 => 2,
        3..=4 => 4,
        l => l.div_ceil(8) * 8,
    }
}

/// The kernel rows of [`Batched::weighted_rows`] from `D × N` row-major `weights`: `L` lanes
/// per kernel, `wt[i·L + j] = weights[j·N + i]` for `j < D`, `1` in lane `D`, zeros beyond
/// (`wt` is resized to `N·L`; `L ≤ D` leaves it empty).
pub(crate) fn kernel_rows(weights: &[f64], n: usize, lanes: usize, wt: &mut Vec<f64>) {
    wt.clear();
    if n == 0 || !weights.len().is_multiple_of(n) || weights.len() / n >= lanes {
        return;
    }
    let d = weights.len() / n;
    wt.resize(n * lanes, 0.0);
    // DOF by DOF: each weight row read in order, written down one lane
    for (j, w) in weights.chunks_exact(n).enumerate() {
        for (row, &v) in wt.chunks_exact_mut(lanes).zip(w) {
            if let Some(o) = row.get_mut(j) {
                *o = v;
            }
        }
    }
    for row in wt.chunks_exact_mut(lanes) {
        if let Some(o) = row.get_mut(d) {
            *o = 1.0;
        }
    }
}

/// The lanes `L` when `wt` and `out` fit `n` kernels, `m` phases and `dofs < L`.
fn rows_dims(n: usize, m: usize, dofs: usize, wt: &[f64], out: &[f64]) -> Option<usize> {
    if n == 0 || m == 0 || !out.len().is_multiple_of(m) {
        return None;
    }
    let l = out.len() / m;
    (dofs < l && wt.len() == n * l).then_some(l)
}

/// [`Batched::weighted_rows`] one phase at a time, through [`Basis::normalized`] (the
/// normalizer lane gets the sum it returns).
pub(crate) fn weighted_rows_general<B: Basis + ?Sized>(
    b: &B,
    phases: &[f64],
    dofs: usize,
    wt: &[f64],
    out: &mut [f64],
    sc: &mut Scratch,
) {
    let (n, m) = (b.len(), phases.len());
    out.iter_mut().for_each(|v| *v = 0.0);
    let Some(l) = rows_dims(n, m, dofs, wt, out) else {
        return;
    };
    sc.f.clear();
    sc.f.resize(n, 0.0);
    match l {
        2 => rows_general::<2, B>(b, phases, dofs, wt, out, &mut sc.f),
        4 => rows_general::<4, B>(b, phases, dofs, wt, out, &mut sc.f),
        8 => rows_general::<8, B>(b, phases, dofs, wt, out, &mut sc.f),
        _ => {
            for (&p, row) in phases.iter().zip(out.chunks_exact_mut(l)) {
                let (win, sum) = b.normalized(p, &mut sc.f);
                for i in win.indices(n) {
                    let (Some(&psi), Some(w)) = (sc.f.get(i), wt.get(i * l..(i + 1) * l)) else {
                        continue;
                    };
                    for (o, &w) in row.iter_mut().zip(w) {
                        *o += psi * w;
                    }
                }
                if let Some(o) = row.get_mut(dofs) {
                    *o = sum;
                }
            }
        }
    }
}

/// [`weighted_rows_general`] for rows of a constant `L` lanes (`wt` N·L, `out` m·L).
fn rows_general<const L: usize, B: Basis + ?Sized>(
    b: &B,
    phases: &[f64],
    dofs: usize,
    wt: &[f64],
    out: &mut [f64],
    psi: &mut [f64],
) {
    let n = psi.len();
    let (wt, _) = wt.as_chunks::<L>();
    let (out, _) = out.as_chunks_mut::<L>();
    for (&p, row) in phases.iter().zip(out.iter_mut()) {
        let (win, sum) = b.normalized(p, psi);
        let mut acc = [0.0; L];
        for i in win.indices(n) {
            if let (Some(&f), Some(w)) = (psi.get(i), wt.get(i)) {
                for (a, w) in acc.iter_mut().zip(w) {
                    *a += f * w;
                }
            }
        }
        *row = acc;
        if let Some(o) = row.get_mut(dofs) {
            *o = sum;
        }
    }
}

/// `(D, m)` when `weights` and `out` fit `n` kernels and `m` phases, zeroing `out`.
fn batch_dims(n: usize, m: usize, weights: &[f64], out: &mut [f64]) -> Option<usize> {
    out.iter_mut().for_each(|v| *v = 0.0);
    if n == 0 || !weights.len().is_multiple_of(n) || out.len() != weights.len() / n * m {
        return None;
    }
    Some(weights.len() / n)
}

/// [`Batched::weighted_means`] one phase at a time, through [`Basis::normalized`].
pub(crate) fn weighted_means_general<B: Basis + ?Sized>(
    b: &B,
    phases: &[f64],
    weights: &[f64],
    out: &mut [f64],
    sc: &mut Scratch,
) {
    let (n, m) = (b.len(), phases.len());
    let Some(d) = batch_dims(n, m, weights, out) else {
        return;
    };
    sc.f.clear();
    sc.f.resize(n, 0.0);
    for (e, &p) in phases.iter().enumerate() {
        let (win, sum) = b.normalized(p, &mut sc.f);
        let inv = if sum > 0.0 { 1.0 / sum } else { 0.0 };
        for (j, w) in weights.chunks_exact(n).enumerate().take(d) {
            if let Some(o) = out.get_mut(j * m + e) {
                *o = dot_window(&sc.f, w, win) * inv;
            }
        }
    }
}

/// `Σ_{i ∈ win} psi_i w_i`, for a window that [`Basis::normalized`] returned for `psi`
/// and weights `w` at least as long as `psi`.
// in bounds: `normalized` windows lie in `0..N` with `N = psi.len()` (`scan`, the Gaussian
// fast path, the Fourier full window; an empty one when `psi` has the wrong length), so
// `start < n`, `len ≤ n` and every wrapped index is below n; callers pass rows of N
// weights. A checked form costs `Dmp::step`, which inlines it, 1.5–3 %.
#[allow(clippy::indexing_slicing)]
#[inline]
pub(crate) fn dot_window(psi: &[f64], w: &[f64], win: Window) -> f64 {
    let n = psi.len().min(w.len());
    let end = win.start + win.len;
    let mut acc = 0.0;
    if end <= n {
        for (p, wi) in psi[win.start..end].iter().zip(&w[win.start..end]) {
            acc += p * wi;
        }
    } else {
        for i in win.indices(n) {
            acc += psi[i] * w[i];
        }
    }
    acc
}

/// [`Basis::normalized`] for any basis, from [`Batched::bound_after`].
// in bounds: a non-empty window means `scan` accepted `out.len() == N ≥ 1`, so
// `j ≤ out.len() − 1`; `get_mut` here makes `GaussianBasis::normalized`, which inlines
// it, spill a register in its fast path (`Dmp::step` ~3 % slower)
#[allow(clippy::indexing_slicing)]
pub(crate) fn normalized_general<B: Basis + ?Sized>(
    b: &B,
    phase: f64,
    out: &mut [f64],
) -> (Window, f64) {
    let (w, m) = scan(b, phase, true, out);
    if m == f64::NEG_INFINITY && w.len > 0 {
        // so far from every centre that h (x − c)² overflows: the limit of the normalized
        // activations is the nearest kernel alone
        let j = b.nearest(phase).min(out.len() - 1);
        out[j] = 1.0;
        return (Window { start: j, len: 1 }, 1.0);
    }
    (w, window_exps(out, w, m))
}

/// `Ψ_i = e^(out_i − m)` over the window (wrapping for circular bases), in place; returns
/// `Σ Ψ_i` in window order. One loop without the sum, so that the exps vectorize (a
/// log-activation more than 700 below `m` counts as `e^-700`, as in the batched paths).
#[inline]
fn window_exps(out: &mut [f64], w: Window, m: f64) -> f64 {
    let n = out.len();
    let first = w.len.min(n.saturating_sub(w.start));
    let (head, tail) = out.split_at_mut(w.start.min(n));
    let parts = [
        tail.get_mut(..first).unwrap_or(&mut []),
        head.get_mut(..(w.len - first).min(w.start))
            .unwrap_or(&mut []),
    ];
    let mut sum = 0.0;
    for part in parts {
        crate::simd::with_avx2(ShiftedExps(&mut *part, m));
        sum = part.iter().fold(sum, |s, &v| s + v);
    }
    sum
}

/// `v ← e^(v − m)` (the loop of [`window_exps`]).
struct ShiftedExps<'a>(&'a mut [f64], f64);

impl crate::simd::VectorLoop for ShiftedExps<'_> {
    type Output = ();
    #[inline(always)]
    fn run<const FMA: bool>(self) {
        let (v, m) = (self.0, self.1);
        for o in v.iter_mut() {
            *o = exp_nonpositive_clamped::<FMA>(*o - m);
        }
    }
}

/// `Ψ_i / max_k Ψ_k` of the Gaussian kernels `(c_i, h_i)` at `x` into `out`, returning
/// their sum (the step's kernels of one cell, [`GaussianBasis`]): the log-activations and
/// their maximum, then the `exp`s, each a loop that vectorizes; the sum in four partial
/// sums.
struct CellExps<'a> {
    c: &'a [f64],
    h: &'a [f64],
    x: f64,
    out: &'a mut [f64],
}

impl crate::simd::VectorLoop for CellExps<'_> {
    type Output = f64;
    // in bounds: `l < 4` indexes arrays of four
    #[allow(clippy::indexing_slicing)]
    #[inline(always)]
    fn run<const FMA: bool>(self) -> f64 {
        let CellExps { c, h, x, out } = self;
        // (plain loops over the slices and four-lane reductions: the forms that vectorize)
        for ((o, &c), &h) in out.iter_mut().zip(c).zip(h) {
            let d = x - c;
            *o = -h * d * d;
        }
        let mut top = [f64::NEG_INFINITY; 4];
        let (v4, vr) = out.as_chunks::<4>();
        for v in v4 {
            for l in 0..4 {
                // (finite: one compare, not f64::max)
                top[l] = if v[l] > top[l] { v[l] } else { top[l] };
            }
        }
        for &v in vr {
            top[0] = if v > top[0] { v } else { top[0] };
        }
        let m = top[0].max(top[1]).max(top[2].max(top[3]));
        for o in out.iter_mut() {
            *o = exp_nonpositive_clamped::<FMA>(*o - m);
        }
        let mut sum = [0.0; 4];
        let (v4, vr) = out.as_chunks::<4>();
        for v in v4 {
            for l in 0..4 {
                sum[l] += v[l];
            }
        }
        let tail: f64 = vr.iter().sum();
        (sum[0] + sum[1]) + (sum[2] + sum[3]) + tail
    }
}

/// Finds the window of kernels that matter and writes their log-activations into `out`.
/// Returns the window and the largest log-activation.
// in bounds: `out.len() == n` is checked on entry, `j` is clamped to `n − 1`, and every `i`
// is `j ± (1 + steps)` reduced modulo `n` once, with fewer than `n` steps (`count < n`)
#[allow(clippy::indexing_slicing)]
fn scan<B: Basis + ?Sized>(b: &B, phase: f64, relative: bool, out: &mut [f64]) -> (Window, f64) {
    let n = b.len();
    if n == 0 || out.len() != n || !phase.is_finite() {
        return (Window::default(), 0.0);
    }
    let j = b.nearest(phase).min(n - 1);
    let mut m = b.log_activation(j, phase);
    out[j] = m;
    let thr = |m: f64| if relative { m + CUTOFF } else { CUTOFF };
    let circ = b.circular();
    let mut count = 1;
    // Walk away from the nearest kernel in both directions; stop at kernel i when it and
    // every kernel beyond it are provably below the threshold.
    let mut up = 0;
    while count < n {
        let i = j + up + 1;
        let i = if i >= n {
            if !circ {
                break;
            }
            i - n
        } else {
            i
        };
        let a = b.log_activation(i, phase);
        if a < thr(m) && b.bound_after(i, 1, phase) < thr(m) {
            break;
        }
        out[i] = a;
        m = m.max(a);
        up += 1;
        count += 1;
    }
    let mut down = 0;
    while count < n {
        let i = if j > down {
            j - down - 1
        } else if circ {
            j + n - down - 1
        } else {
            break;
        };
        let a = b.log_activation(i, phase);
        if a < thr(m) && b.bound_after(i, -1, phase) < thr(m) {
            break;
        }
        out[i] = a;
        m = m.max(a);
        down += 1;
        count += 1;
    }
    let start = if j >= down { j - down } else { j + n - down };
    let w = Window { start, len: count };
    if !relative {
        // drop kernels that fell below the absolute cut-off inside the window
        for i in w.indices(n) {
            if out[i] < CUTOFF {
                out[i] = f64::NEG_INFINITY;
            }
        }
    }
    (w, m)
}

fn check_kernels(centers: &[f64], widths: &[f64]) -> Result<()> {
    if centers.is_empty() {
        return Err(Error::Model("a basis needs at least one kernel".into()));
    }
    if centers.len() != widths.len() {
        return Err(Error::dim("kernel widths", centers.len(), widths.len()));
    }
    crate::error::finite_all("kernel centre", centers)?;
    for &h in widths {
        crate::error::positive("kernel width", h)?;
    }
    Ok(())
}

/// Gaussian kernels `Ψ_i(x) = exp(−h_i (x − c_i)²)` (eq. 2.4) with strictly monotone
/// centres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "KernelSpec", into = "KernelSpec")]
pub struct GaussianBasis {
    centers: Vec<f64>,
    widths: Vec<f64>,
    /// Exact skipping bounds for the kernels strictly beyond `i` (up: `k > i`, down:
    /// `k < i`): `min h_k` and `min h_k (c_k − c_i)²` (see [`Batched::bound_after`]).
    min_up: Vec<f64>,
    min_down: Vec<f64>,
    gap_up: Vec<f64>,
    gap_down: Vec<f64>,
    decreasing: bool,
    /// Decreasing centres whose scales `s_k = h_k^-½` satisfy `s_{k+1} ≤ s_k` and
    /// `c_k s_{k+1} ≥ c_{k+1} s_k`: then for `x ≥ 0` the activations fall monotonically
    /// while walking away from the nearest kernel (true for
    /// [`GaussianBasis::equally_spaced_in_time`]). Checked to 10⁻⁹ relative, which moves a
    /// log-activation near the cut-off by ~10⁻⁸: far below anything measurable.
    monotone: bool,
    /// `S = max_i h_i h_{i+1} (c_i − c_{i+1})² / (√h_i + √h_{i+1})²`, the depth of the
    /// deepest crossing of adjacent log-activations: between two adjacent centres the
    /// larger of the two is at least `−S`, so anywhere in the span of the centres the
    /// largest log-activation is `≥ −S` (≈ 0.20 at the default overlap 0.5, 0.83 for the narrow `1/(0.55 Δc)²` widths).
    span_gap: f64,
    /// `(−CUTOFF / h_i)^½`: `ln Ψ_i(x) ≥ CUTOFF` exactly where `|x − c_i| ≤` this.
    reach: Vec<f64>,
    /// For a monotone basis of at most [`MAX_CELL_KERNELS`] kernels: for each kernel `j`,
    /// the kernels `lo..hi` that any phase of its cell (the phases nearest to `c_j`, within
    /// the span of the centres) reaches within the cut-off — the union of the windows at
    /// the cell's two ends, as the window's ends move one way while the phase falls. The
    /// real-time step evaluates them in one vectorized pass instead of walking. Empty
    /// otherwise.
    cells: Vec<(usize, usize)>,
}

/// Most kernels for which [`GaussianBasis`] keeps its cell windows (`nearest` counts
/// centres up to 64; beyond, the walk is as fast).
const MAX_CELL_KERNELS: usize = 64;

/// [`GaussianBasis::weighted_rows`] takes 0 as the reference of a sample inside the span
/// of the centres only when `S` (`span_gap`) is at most this, so the normalizer is `≥ e⁻³⁰`.
const SPAN_GAP_MAX: f64 = 30.0;

/// Serialized form of a basis: centres and widths.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KernelSpec {
    /// Centres `c_i`.
    pub centers: Vec<f64>,
    /// Widths `h_i`.
    pub widths: Vec<f64>,
}

impl GaussianBasis {
    /// Kernels with the given centres (strictly monotone) and widths (positive).
    pub fn new(centers: Vec<f64>, widths: Vec<f64>) -> Result<Self> {
        check_kernels(&centers, &widths)?;
        let decreasing = match centers.as_slice() {
            [c0, c1, ..] => c1 < c0,
            _ => true,
        };
        let monotone = centers.iter().zip(centers.iter().skip(1)).all(|(c0, c1)| {
            if decreasing {
                c1 < c0
            } else {
                c1 > c0
            }
        });
        if !monotone {
            return Err(Error::Model(
                "Gaussian kernel centres must be strictly monotone".into(),
            ));
        }
        let n = widths.len();
        // min_up[i] = min h_k over k > i, min_down[i] over k < i (∞ for none)
        let mut min_up = vec![f64::INFINITY; n];
        let mut m = f64::INFINITY;
        for (o, &h) in min_up.iter_mut().zip(&widths).rev() {
            *o = m;
            m = m.min(h);
        }
        let mut min_down = vec![f64::INFINITY; n];
        let mut m = f64::INFINITY;
        for (o, &h) in min_down.iter_mut().zip(&widths) {
            *o = m;
            m = m.min(h);
        }
        let scale = |h: f64| 1.0 / libm::sqrt(h);
        let kernels = centers.iter().zip(&widths);
        let monotone = decreasing
            && kernels
                .clone()
                .zip(kernels.clone().skip(1))
                .all(|((&c0, &h0), (&c1, &h1))| {
                    scale(h1) <= scale(h0) * (1.0 + 1e-9)
                        && c0 * scale(h1) >= c1 * scale(h0) * (1.0 - 1e-9)
                });
        // min_k h_k (c_k − c_i)²: O(n²), so only for bases of practical size that need it
        // (a monotone basis walks by its fast path for x ≥ 0); 0 is the weaker bound,
        // still exact, just slower
        let mut gap_up = vec![0.0; n];
        let mut gap_down = vec![0.0; n];
        if n <= 4096 && !monotone {
            let gaps = gap_up.iter_mut().zip(gap_down.iter_mut());
            for (i, ((up, down), &ci)) in gaps.zip(&centers).enumerate() {
                let g = |(&ck, &hk): (&f64, &f64)| hk * (ck - ci) * (ck - ci);
                *up = kernels
                    .clone()
                    .skip(i + 1)
                    .map(g)
                    .fold(f64::INFINITY, f64::min);
                *down = kernels.clone().take(i).map(g).fold(f64::INFINITY, f64::min);
            }
        }
        let span_gap = kernels
            .clone()
            .zip(kernels.clone().skip(1))
            .map(|((&c0, &h0), (&c1, &h1))| {
                let (s0, s1) = (libm::sqrt(h0), libm::sqrt(h1));
                let t = s0 * s1 * libm::fabs(c0 - c1) / (s0 + s1);
                t * t
            })
            .fold(0.0, f64::max);
        let reach = widths.iter().map(|&h| libm::sqrt(-CUTOFF / h)).collect();
        Ok(GaussianBasis {
            centers,
            widths,
            min_up,
            min_down,
            gap_up,
            gap_down,
            decreasing,
            monotone,
            span_gap,
            reach,
            cells: Vec::new(),
        }
        .with_cells())
    }

    /// The basis with its cell windows (see `cells`).
    // in bounds: `j < n` and `j ± 1` only where it is in `0..n`; `walk` gets an N-long `out`
    #[allow(clippy::indexing_slicing)]
    fn with_cells(mut self) -> Self {
        let (c, n) = (&self.centers, self.centers.len());
        if !(self.monotone && (2..=MAX_CELL_KERNELS).contains(&n)) {
            return self;
        }
        let mut out = vec![0.0; n];
        let mut cells = Vec::with_capacity(n);
        for j in 0..n {
            // the cell's ends, clipped to the span (the fast path runs only there)
            let top = if j == 0 {
                c[0]
            } else {
                0.5 * (c[j - 1] + c[j])
            };
            let bottom = if j + 1 == n {
                c[n - 1]
            } else {
                0.5 * (c[j] + c[j + 1])
            };
            let (a, _) = self.walk(top, &mut out);
            let (b, _) = self.walk(bottom, &mut out);
            let lo = a.start.min(b.start);
            let hi = (a.start + a.len).max(b.start + b.len).min(n);
            cells.push((lo, hi));
        }
        self.cells = cells;
        self
    }

    /// The walk of [`Basis::normalized`]'s fast path (monotone basis, `x ≥ 0`, `out` N
    /// long): the window of kernels within the cut-off of the largest log-activation,
    /// their log-activations written into `out`, and that largest one.
    // in bounds: the callers pass `out.len() == N` (= `centers.len()` = `widths.len()`),
    // and the walks keep `0 ≤ lo ≤ j < hi ≤ N`
    #[allow(clippy::indexing_slicing)]
    #[inline(always)]
    fn walk(&self, x: f64, out: &mut [f64]) -> (Window, f64) {
        let (c, h) = (&self.centers[..], &self.widths[..]);
        let n = c.len();
        let j = self.nearest(x).min(n - 1);
        let la = |i: usize| {
            let d = x - c[i];
            -h[i] * d * d
        };
        let mut m = la(j);
        out[j] = m;
        let mut hi = j + 1;
        while hi < n {
            let a = la(hi);
            if a < m + CUTOFF {
                break;
            }
            out[hi] = a;
            // (no NaN here: x, c and h are finite; one instruction instead of f64::max's four)
            if a > m {
                m = a;
            }
            hi += 1;
        }
        let mut lo = j;
        while lo > 0 {
            let a = la(lo - 1);
            if a < m + CUTOFF {
                break;
            }
            out[lo - 1] = a;
            if a > m {
                m = a;
            }
            lo -= 1;
        }
        let w = Window {
            start: lo,
            len: hi - lo,
        };
        (w, m)
    }

    /// `n` kernels equally spaced in time over `t/τ ∈ [0, 1]`, i.e. `c_i = exp(−α_x i/(n−1))`
    /// (exponentially spaced in `x`), widths `h_i = −ln(overlap)/(c_{i+1} − c_i)²` (each
    /// kernel's activation at its neighbour's centre is `overlap`), the last width repeated.
    pub fn equally_spaced_in_time(n: usize, alpha_x: f64, overlap: f64) -> Result<Self> {
        let alpha_x = crate::error::positive("alpha_x", alpha_x)?;
        check_count(n)?;
        let centers: Vec<f64> = (0..n)
            .map(|i| {
                let s = if n == 1 {
                    0.5
                } else {
                    i as f64 / (n - 1) as f64
                };
                libm::exp(-alpha_x * s)
            })
            .collect();
        let widths = spacing_widths(&centers, overlap)?;
        Self::new(centers, widths)
    }
}

/// `−ln(overlap)`, the overlap checked to lie in `(0, 1)`.
fn overlap_log(overlap: f64) -> Result<f64> {
    if overlap.is_finite() && overlap > 0.0 && overlap < 1.0 {
        Ok(-libm::log(overlap))
    } else {
        Err(Error::param(
            "overlap",
            overlap,
            "must be in (0, 1): the activation of a kernel at its neighbour's centre",
        ))
    }
}

/// Widths `h_i = −ln(overlap)/(c_{i+1} − c_i)²` from the spacing of the centres, the last
/// spacing repeated for the last kernel (a spacing of 1 for a single kernel).
fn spacing_widths(centers: &[f64], overlap: f64) -> Result<Vec<f64>> {
    let k = overlap_log(overlap)?;
    let gaps = centers
        .iter()
        .zip(centers.iter().skip(1))
        .map(|(c0, c1)| c1 - c0);
    let last = gaps.clone().next_back().unwrap_or(1.0);
    Ok(gaps
        .chain(core::iter::once(last))
        .map(|d| k / (d * d))
        .collect())
}

/// Kernel counts above this are rejected (they cannot be meant and would exhaust memory).
pub const MAX_KERNELS: usize = 100_000;

pub(crate) fn check_count(n: usize) -> Result<()> {
    if n == 0 || n > MAX_KERNELS {
        return Err(Error::param(
            "number of kernels",
            n as f64,
            "must be between 1 and 100000",
        ));
    }
    Ok(())
}

impl GaussianBasis {
    /// `n` kernels equally spaced in normalized time `s ∈ [0, 1]` along a monotone phase
    /// curve `x(s)`, widths from the spacing as in [`GaussianBasis::equally_spaced_in_time`].
    pub fn equally_spaced_along(n: usize, x: impl Fn(f64) -> f64, overlap: f64) -> Result<Self> {
        check_count(n)?;
        let centers: Vec<f64> = (0..n)
            .map(|i| {
                x(if n == 1 {
                    0.5
                } else {
                    i as f64 / (n - 1) as f64
                })
            })
            .collect();
        let widths = spacing_widths(&centers, overlap)?;
        Self::new(centers, widths)
    }
}

impl GaussianBasis {
    /// [`GaussianBasis::equally_spaced_along`] followed by `rest` more kernels at the same
    /// spacing past `s = 1` (the rest kernel: `s = n/(n − 1)`), widths from the spacing of
    /// all of them. `n ≥ 2` when `rest > 0`.
    pub fn equally_spaced_along_with_rest(
        n: usize,
        rest: usize,
        x: impl Fn(f64) -> f64,
        overlap: f64,
    ) -> Result<Self> {
        if rest == 0 {
            return Self::equally_spaced_along(n, x, overlap);
        }
        check_count(n)?;
        if n.saturating_add(rest) > MAX_KERNELS {
            return Err(Error::param(
                "number of kernels",
                n as f64,
                "with the rest kernel it exceeds 100000 kernels (learn without a rest kernel)",
            ));
        }
        if n < 2 {
            return Err(Error::param(
                "number of kernels",
                n as f64,
                "a rest kernel needs at least 2 kernels",
            ));
        }
        let centers: Vec<f64> = (0..n + rest)
            .map(|i| x(i as f64 / (n - 1) as f64))
            .collect();
        let widths = spacing_widths(&centers, overlap)?;
        Self::new(centers, widths)
    }
}

impl TryFrom<KernelSpec> for GaussianBasis {
    type Error = Error;
    fn try_from(s: KernelSpec) -> Result<Self> {
        Self::new(s.centers, s.widths)
    }
}
impl From<GaussianBasis> for KernelSpec {
    fn from(b: GaussianBasis) -> Self {
        KernelSpec {
            centers: b.centers,
            widths: b.widths,
        }
    }
}

impl Basis for GaussianBasis {
    fn len(&self) -> usize {
        self.centers.len()
    }
    fn centers(&self) -> &[f64] {
        &self.centers
    }
    fn widths(&self) -> &[f64] {
        &self.widths
    }
    // in bounds: `i < len()` is the method's precondition; the crate calls it from `scan`
    // and `bound_after` with `i < N` (checked forms cost rhythmic rollouts ~3 %)
    #[allow(clippy::indexing_slicing)]
    #[inline]
    fn log_activation(&self, i: usize, x: f64) -> f64 {
        let d = x - self.centers[i];
        -self.widths[i] * d * d
    }
    // in bounds: `partition_point` gives `p ≤ n`, and the first two branches leave
    // `1 ≤ p < n` for `c[p]` and `c[p − 1]` (a checked form costs the real-time step ~4 %)
    #[allow(clippy::indexing_slicing)]
    #[inline]
    fn nearest(&self, x: f64) -> usize {
        let c = &self.centers;
        let n = c.len();
        // first index whose centre is on the far side of x
        // (a count for few kernels: no chain of dependent loads, it vectorizes)
        let p = if n <= 64 {
            if self.decreasing {
                c.iter().map(|&ci| usize::from(ci > x)).sum()
            } else {
                c.iter().map(|&ci| usize::from(ci < x)).sum()
            }
        } else if self.decreasing {
            c.partition_point(|&ci| ci > x)
        } else {
            c.partition_point(|&ci| ci < x)
        };
        if p == 0 {
            0
        } else if p >= n {
            n - 1
        } else if libm::fabs(c[p] - x) < libm::fabs(c[p - 1] - x) {
            p
        } else {
            p - 1
        }
    }
    fn circular(&self) -> bool {
        false
    }

    // in bounds: `scan` returns a window below `out.len()`; the fast path runs only when
    // `out.len() == N` (= `centers.len()` = `widths.len()`), with `lo ≤ j < hi ≤ N`
    #[allow(clippy::indexing_slicing)]
    fn activations(&self, x: f64, out: &mut [f64]) -> Window {
        if !(self.monotone && x >= 0.0 && x.is_finite() && out.len() == self.centers.len()) {
            let (w, _) = scan(self, x, false, out);
            for i in w.indices(out.len()) {
                out[i] = exp_nonpositive(out[i]);
            }
            return w;
        }
        // fast path as in `normalized`, with the absolute cut-off of learning
        let (c, h) = (&self.centers[..], &self.widths[..]);
        let n = c.len();
        let j = self.nearest(x).min(n - 1);
        let la = |i: usize| {
            let d = x - c[i];
            -h[i] * d * d
        };
        let (mut lo, mut hi) = (j, j);
        if la(j) >= CUTOFF {
            hi = j + 1;
            while hi < n && la(hi) >= CUTOFF {
                hi += 1;
            }
            while lo > 0 && la(lo - 1) >= CUTOFF {
                lo -= 1;
            }
        }
        for i in lo..hi {
            out[i] = exp_nonpositive(la(i));
        }
        Window {
            start: lo,
            len: hi - lo,
        }
    }

    // in bounds: only when `out.len() == N` (= `centers.len()` = `widths.len()`), and the
    // walks keep `0 ≤ lo ≤ j < hi ≤ N`
    #[allow(clippy::indexing_slicing)]
    fn normalized(&self, x: f64, out: &mut [f64]) -> (Window, f64) {
        if !(self.monotone && x >= 0.0 && x.is_finite() && out.len() == self.centers.len()) {
            return normalized_general(self, x, out);
        }
        let (c, n) = (&self.centers[..], self.centers.len());
        let j = self.nearest(x).min(n - 1);
        if let (Some(&(lo, hi)), true) = (self.cells.get(j), x <= c[0] && x >= c[n - 1]) {
            // Inside the span: the kernels of the phase's cell in one vectorized pass
            // (a superset of the walk's window: the extra activations are below the
            // cut-off, exact values all the same).
            let w = Window {
                start: lo,
                len: hi - lo,
            };
            let sum = crate::simd::with_avx2(CellExps {
                c: &c[lo..hi],
                h: &self.widths[lo..hi],
                x,
                out: &mut out[lo..hi],
            });
            return (w, sum);
        }
        // Fast path: activations fall monotonically away from the nearest kernel, so each
        // walk stops at the first kernel below the threshold (see `monotone`).
        if self.log_activation(j, x) == f64::NEG_INFINITY {
            // see `normalized_general`: the nearest kernel alone
            out[j] = 1.0;
            return (Window { start: j, len: 1 }, 1.0);
        }
        let (w, m) = self.walk(x, out);
        (w, window_exps(out, w, m))
    }
}

impl Batched for GaussianBasis {
    #[inline]
    fn gaussian(&self, i: usize) -> Option<(f64, f64)> {
        Some((*self.centers.get(i)?, *self.widths.get(i)?))
    }
    #[inline]
    fn log_activations(&self, i: usize, phases: &[f64], out: &mut [f64]) {
        let (Some(&c), Some(&h)) = (self.centers.get(i), self.widths.get(i)) else {
            return;
        };
        for (o, &x) in out.iter_mut().zip(phases) {
            let d = x - c;
            *o = -h * d * d;
        }
    }
    /// For `k` beyond `i`, `c_k − x = (c_k − c_i) + (c_i − x)` with both parts of one sign,
    /// so `h_k (c_k − x)² ≥ h_k (c_k − c_i)² + h_k (c_i − x)² ≥ gap_i + min h · d_i²`.
    // in bounds: `i < len()` is the precondition (`scan` passes `i < N`), and `new` made
    // `min_up`, `min_down`, `gap_up`, `gap_down` N long
    #[allow(clippy::indexing_slicing)]
    #[inline]
    fn bound_after(&self, i: usize, dir: isize, x: f64) -> f64 {
        if self.monotone && x >= 0.0 {
            return self.log_activation(i, x);
        }
        let d = x - self.centers[i];
        let (h, gap) = if dir > 0 {
            (self.min_up[i], self.gap_up[i])
        } else {
            (self.min_down[i], self.gap_down[i])
        };
        -(gap + h * d * d)
    }
    /// Through [`GaussianBasis::weighted_rows`] when the basis is
    /// [`monotone`](GaussianBasis) and the phases fall (then transposed to DOF-major and
    /// normalized); one phase at a time otherwise.
    // in bounds: `kernel_rows` made `wt` N·L long (`L = row_lanes(D) > D`) and `rows` is
    // m·L, so every row of `chunks_exact(L)` has lane `D`; `batch_dims` made `out` D·m
    #[allow(clippy::indexing_slicing)]
    fn weighted_means(&self, phases: &[f64], weights: &[f64], out: &mut [f64], sc: &mut Scratch) {
        let (n, m) = (self.centers.len(), phases.len());
        let Some(d) = batch_dims(n, m, weights, out) else {
            return;
        };
        let l = row_lanes(d);
        let (mut wt, mut rows) = (core::mem::take(&mut sc.wt), core::mem::take(&mut sc.rows));
        kernel_rows(weights, n, l, &mut wt);
        rows.clear();
        rows.resize(m * l, 0.0);
        let fast = self.rows_falling(phases, d, &wt, &mut rows, sc);
        if fast {
            for (e, row) in rows.chunks_exact(l).enumerate() {
                let inv = if row[d] > 0.0 { 1.0 / row[d] } else { 0.0 };
                for (j, &v) in row[..d].iter().enumerate() {
                    out[j * m + e] = v * inv;
                }
            }
        }
        (sc.wt, sc.rows) = (wt, rows);
        if !fast {
            weighted_means_general(self, phases, weights, out, sc);
        }
    }
    /// Kernel-major when the basis is [`monotone`](GaussianBasis) and the phases fall
    /// (see `rows_falling`); one phase at a time otherwise.
    fn weighted_rows(
        &self,
        phases: &[f64],
        dofs: usize,
        wt: &[f64],
        out: &mut [f64],
        sc: &mut Scratch,
    ) {
        if !self.rows_falling(phases, dofs, wt, out, sc) {
            weighted_rows_general(self, phases, dofs, wt, out, sc);
        }
    }
    /// For falling phases (a decaying canonical system): `ln Ψ_i ≥ CUTOFF` exactly where
    /// `|x − c_i| ≤ (−CUTOFF / h_i)^½`, a contiguous run of samples found by bisection.
    fn sample_ranges(&self, phases: &[f64], out: &mut [(usize, usize)]) -> bool {
        let falling = crate::simd::all_steps(phases, |p0, p1| p1 <= p0);
        if !(falling && out.len() == self.centers.len() && crate::simd::all_finite(phases)) {
            return false;
        }
        // both ends move forward from kernel to kernel when the centres fall, by about as
        // much as they moved for the previous kernel (`boundary`)
        let (mut first, mut end) = ([0; 2], [0; 2]);
        let guess = |[a, b]: [usize; 2]| (2 * a).saturating_sub(b);
        for ((o, &c), &r) in out.iter_mut().zip(&self.centers).zip(&self.reach) {
            let f = boundary(phases, guess(first), |x| x > c + r);
            let e = boundary(phases, guess(end), |x| x >= c - r);
            (first, end) = ([f, first[0]], [e, end[0]]);
            *o = (f, e.max(f));
        }
        true
    }
}

impl GaussianBasis {
    /// [`Batched::weighted_rows`] for a [`monotone`](GaussianBasis) basis and falling phases
    /// (a decaying canonical system); `false` (and `out` untouched) otherwise. A sweep over
    /// the samples fixes each sample's reference and the run of samples each kernel
    /// reaches, hence the kernels that reach each tile of eight samples; then each tile
    /// sums its kernels' rows in registers ([`Accumulate`]).
    ///
    /// The reference need not be the largest log-activation, only keep `Ψ̃ ≤ 1` and the
    /// normalizer from underflowing: inside the span of the centres it is 0 (the largest
    /// log-activation is then `≥ −S`, see `span_gap`); outside, the largest one, found by
    /// climbing from the end kernel. A kernel contributes wherever its log-activation is
    /// above `lowest + CUTOFF`, `lowest` a lower bound of every sample's largest one: a
    /// superset of each sample's own window (where a kernel outside it adds less than
    /// `e^CUTOFF` relative), so the rows equal the per-phase sums to rounding.
    // in bounds: `rows_dims` returned (so N ≥ 1), `j`, `k` stay in `0..N` (moves guarded
    // by `k > 0`, `j + 1 < N`), `lo ≤ hi ≤ N` with `sc.idx` 2N long, and the rows of
    // `sc.idx` are `chunks_exact(2)`; a kernel's range `first ≤ last < m` gives tiles
    // `first / 8 ..= last / 8 < ⌈m / 8⌉`, the length of `tiles`
    #[allow(clippy::indexing_slicing)]
    fn rows_falling(
        &self,
        phases: &[f64],
        dofs: usize,
        wt: &[f64],
        out: &mut [f64],
        sc: &mut Scratch,
    ) -> bool {
        let (n, m) = (self.centers.len(), phases.len());
        let first = phases.first().copied().unwrap_or(f64::NAN);
        if !(self.monotone && first.is_finite() && first >= 0.0) {
            return false;
        }
        let Some(lanes) = rows_dims(n, m, dofs, wt, out) else {
            return false;
        };
        let (c, h) = (&self.centers[..], &self.widths[..]);
        let (c_top, c_bottom) = (c[0], c[n - 1]);
        let gap = self.span_gap;
        let span = gap <= SPAN_GAP_MAX;
        let inside = |x: f64| span && x <= c_top && x >= c_bottom;
        sc.g.clear();
        sc.g.resize(m, 0.0);
        sc.idx.clear();
        sc.idx.resize(2 * n, 0);
        for r in sc.idx.chunks_exact_mut(2) {
            r[0] = usize::MAX;
        }
        let refs = &mut sc.g[..];
        let (mut j, mut prev, mut lowest) = (0, first, 0.0f64);
        // Falling phases inside the span are a run in the middle (found by bisection):
        // their references are 0 (refs are zeroed above), only the phases before and after
        // it are searched one at a time.
        // (not negative: the last, smallest one is ≥ 0)
        let falling = crate::simd::all_steps(phases, |a, b| b <= a)
            && phases.last().is_some_and(|&x| x >= 0.0);
        let (lo_in, hi_in) = if falling && span {
            let lo = phases.partition_point(|&x| x > c_top);
            (lo, lo.max(phases.partition_point(|&x| x >= c_bottom)))
        } else {
            (0, 0)
        };
        if lo_in < hi_in {
            lowest = lowest.min(-gap);
        }
        for e in (0..lo_in).chain(hi_in..m) {
            let (x, r) = (phases[e], &mut refs[e]);
            if !(x <= prev && x >= 0.0) {
                // not falling: one phase at a time
                return false;
            }
            prev = x;
            if inside(x) {
                *r = 0.0;
                lowest = lowest.min(-gap);
                continue;
            }
            // the largest log-activation, by climbing from the kernel with the nearest
            // centre (with unequal widths a farther, wider kernel can be the largest)
            while j + 1 < n && libm::fabs(c[j + 1] - x) < libm::fabs(c[j] - x) {
                j += 1;
            }
            let la = |i: usize| {
                let t = x - c[i];
                -h[i] * t * t
            };
            let (mut k, mut top) = (j, la(j));
            while k > 0 && la(k - 1) > top {
                k -= 1;
                top = la(k);
            }
            while k + 1 < n && la(k + 1) > top {
                k += 1;
                top = la(k);
            }
            *r = top;
            lowest = lowest.min(top);
        }
        if lowest == f64::NEG_INFINITY {
            // overflowing distances: the general path takes the limit
            return false;
        }
        if lowest >= -4.0 {
            // Within the kernels' span (lowest ≥ −4): a kernel matters only where its
            // log-activation is above lowest + CUTOFF, i.e. within a radius of its centre,
            // a run of the falling phases. Both ends move forward from kernel to kernel
            // (falling centres), so they are found by sweeping, with bisection whenever
            // an end would have to move back.
            let (mut a, mut b) = ([0; 2], [0; 2]);
            let guess = |[a, b]: [usize; 2]| (2 * a).saturating_sub(b);
            for ((r, &ci), &hi) in sc.idx.chunks_exact_mut(2).zip(c).zip(h) {
                let rad = libm::sqrt(-(CUTOFF + lowest) / hi);
                let (top, bottom) = (ci + rad, ci - rad);
                a = [boundary(phases, guess(a), |x| x > top), a[0]];
                b = [boundary(phases, guess(b), |x| x >= bottom), b[0]];
                let (a, b) = (a[0], b[0]);
                if a < b {
                    (r[0], r[1]) = (a, b - 1);
                }
            }
        } else {
            // Past the last kernel the references fall far: walk each sample's window
            // (activations fall monotonically away from the nearest kernel, and the
            // window's ends only move up as the phase falls).
            let (mut j, mut lo, mut hi) = (0, 0, 1);
            for (e, (&x, &r)) in phases.iter().zip(refs.iter()).enumerate() {
                while j + 1 < n && libm::fabs(c[j + 1] - x) < libm::fabs(c[j] - x) {
                    j += 1;
                }
                let la = |i: usize| {
                    let t = x - c[i];
                    -h[i] * t * t
                };
                let thr = if inside(x) { -gap } else { r } + CUTOFF;
                hi = hi.max(j + 1);
                while hi < n && la(hi) >= thr {
                    hi += 1;
                }
                lo = lo.min(j);
                while lo < j && la(lo) < thr {
                    lo += 1;
                }
                while lo > 0 && la(lo - 1) >= thr {
                    lo -= 1;
                }
                for k in sc.idx[2 * lo..2 * hi].chunks_exact_mut(2) {
                    k[0] = k[0].min(e);
                    k[1] = e;
                }
            }
        }
        // the kernels that reach each tile of eight samples: `lo..hi` at `2t`, `2t + 1`
        let tiles = &mut sc.tiles;
        tiles.clear();
        tiles.resize(2 * m.div_ceil(8), 0);
        for t in tiles.chunks_exact_mut(2) {
            t[0] = usize::MAX;
        }
        for (i, r) in sc.idx.chunks_exact(2).enumerate() {
            let (first, last) = (r[0], r[1]);
            if first > last || last >= m {
                continue;
            }
            for t in tiles[2 * (first / 8)..2 * (last / 8 + 1)].chunks_exact_mut(2) {
                t[0] = t[0].min(i);
                t[1] = t[1].max(i + 1);
            }
        }
        sc.f.clear();
        sc.f.resize(8 * n, 0.0);
        crate::simd::with_simd(Accumulate {
            c,
            h,
            phases,
            refs,
            tiles,
            wt,
            lanes,
            psi: &mut sc.f,
            out,
        });
        true
    }
}

/// `phases.partition_point(pred)` for a predicate that holds on a prefix, walking from
/// the guess `from` (a few steps when it is good), by bisection after eight steps.
#[inline]
fn boundary(phases: &[f64], from: usize, pred: impl Fn(f64) -> bool) -> usize {
    let holds = |k: usize| phases.get(k).is_some_and(|&x| pred(x));
    let mut k = from.min(phases.len());
    for _ in 0..8 {
        if k > 0 && !holds(k - 1) {
            k -= 1;
        } else if holds(k) {
            k += 1;
        } else {
            return k;
        }
    }
    phases.partition_point(|&x| pred(x))
}

/// The loop of [`GaussianBasis::weighted_rows`], tile by tile: for the kernels `i` that
/// reach a tile of eight samples `e`, `Ψ = exp(la_i(p_e) − ref_e)` (eight lanes at once),
/// then the tile's rows `Σ_i Ψ · wt_i`, summed in registers and stored once. (A kernel
/// adds to every sample of a tile that it reaches at all: more than needed, never less, and
/// never above 1, since each reference is at least every log-activation of its sample.)
struct Accumulate<'a> {
    c: &'a [f64],
    h: &'a [f64],
    phases: &'a [f64],
    refs: &'a [f64],
    /// first and end kernel of tile `t` at `2t`, `2t + 1` (first ≥ end: none)
    tiles: &'a [usize],
    /// N rows of `lanes`
    wt: &'a [f64],
    lanes: usize,
    /// 8 N: the activations of a tile, kernel by kernel
    psi: &'a mut [f64],
    /// m rows of `lanes`
    out: &'a mut [f64],
}

impl crate::simd::VectorLoop for Accumulate<'_> {
    type Output = ();
    #[inline(always)]
    fn run<const FMA: bool>(self) {
        match self.lanes {
            l if l.is_multiple_of(8) => self.rows::<8, FMA>(),
            l if l.is_multiple_of(4) => self.rows::<4, FMA>(),
            l if l.is_multiple_of(2) => self.rows::<2, FMA>(),
            _ => self.rows::<1, FMA>(),
        }
    }
}

impl Accumulate<'_> {
    /// The loop, with rows of `L = lanes` summed `K` lanes at a time (`K` divides `L`).
    // in bounds: `rows_falling` made `out` m·L and `wt` N·L long (`rows_dims`), `phases`
    // and `refs` m, `psi` 8N and `tiles` 2⌈m/8⌉ long; tile `t` covers samples
    // `8t .. 8t + cnt`, `1 ≤ cnt ≤ 8`, below m, and kernels `lo..hi`, `hi ≤ N` (clamped);
    // lane chunk `q < L / K`
    #[allow(clippy::indexing_slicing)]
    #[inline(always)]
    fn rows<const K: usize, const FMA: bool>(self) {
        use crate::simd::madd;
        let (psi, out, l) = (self.psi, self.out, self.lanes);
        let (n, m) = (self.c.len(), self.phases.len());
        for (t, win) in self.tiles.chunks_exact(2).enumerate() {
            let e0 = 8 * t;
            let cnt = (m - e0).min(8);
            let (lo, hi) = (win[0].min(n), win[1].min(n));
            let hi = hi.max(lo);
            // the tile's phases and references (a short last tile repeats its last sample)
            let (mut x, mut r) = ([0.0; 8], [0.0; 8]);
            for s in 0..8 {
                let e = e0 + s.min(cnt - 1);
                (x[s], r[s]) = (self.phases[e], self.refs[e]);
            }
            let (pk, _) = psi[..8 * (hi - lo)].as_chunks_mut::<8>();
            for (p, (&ci, &hi)) in pk
                .iter_mut()
                .zip(self.c[lo..hi].iter().zip(&self.h[lo..hi]))
            {
                // never taken (widths are positive): a second exit keeps the loop
                // vectorizer from running eight kernels side by side (with gathers and
                // spills) instead of the eight samples of one kernel
                if hi <= 0.0 {
                    break;
                }
                for s in 0..8 {
                    let d = x[s] - ci;
                    p[s] = exp_clamped::<FMA>(madd::<FMA>(-hi * d, d, -r[s]));
                }
            }
            let w = &self.wt[lo * l..hi * l];
            let rows = &mut out[e0 * l..(e0 + cnt) * l];
            for q in 0..l / K {
                let mut acc = [[0.0; K]; 8];
                for (p, wi) in pk.iter().zip(w.chunks_exact(l)) {
                    let mut wq = [0.0; K];
                    wq.copy_from_slice(&wi[q * K..(q + 1) * K]);
                    for s in 0..8 {
                        for k in 0..K {
                            acc[s][k] = madd::<FMA>(wq[k], p[s], acc[s][k]);
                        }
                    }
                }
                for (row, a) in rows.chunks_exact_mut(l).zip(&acc) {
                    row[q * K..(q + 1) * K].copy_from_slice(a);
                }
            }
        }
    }
}

/// Von Mises kernels `Ψ_i(φ) = exp(h_i (cos(φ − c_i) − 1))` (eq. 2.7), centres sorted on
/// `[0, 2π)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "KernelSpec", into = "KernelSpec")]
pub struct VonMisesBasis {
    centers: Vec<f64>,
    widths: Vec<f64>,
    min_width: f64,
}

impl VonMisesBasis {
    /// Kernels with centres sorted ascending in `[0, 2π)` and positive widths.
    pub fn new(centers: Vec<f64>, widths: Vec<f64>) -> Result<Self> {
        check_kernels(&centers, &widths)?;
        let ok = centers.iter().all(|c| (0.0..TWO_PI).contains(c))
            && centers
                .iter()
                .zip(centers.iter().skip(1))
                .all(|(c0, c1)| c1 > c0);
        if !ok {
            return Err(Error::Model(
                "von Mises centres must be strictly increasing in [0, 2π)".into(),
            ));
        }
        let min_width = widths.iter().copied().fold(f64::INFINITY, f64::min);
        Ok(VonMisesBasis {
            centers,
            widths,
            min_width,
        })
    }

    /// `n` kernels equally spaced on `[0, 2π)`, `c_i = 2π i / n`, each with activation
    /// `overlap` at its neighbour's centre: `h = ln(overlap) / (cos(2π/n) − 1)` (for one
    /// kernel, `h = −ln(overlap)/2`: the value at the opposite phase).
    pub fn equally_spaced(n: usize, overlap: f64) -> Result<Self> {
        check_count(n)?;
        let k = overlap_log(overlap)?;
        let d = TWO_PI / n as f64;
        let c = 1.0 - libm::cos(d);
        let h = if c > 1e-300 { k / c } else { k / 2.0 };
        let centers = (0..n).map(|i| i as f64 * d).collect();
        Self::new(centers, alloc::vec![h; n])
    }
}

impl TryFrom<KernelSpec> for VonMisesBasis {
    type Error = Error;
    fn try_from(s: KernelSpec) -> Result<Self> {
        Self::new(s.centers, s.widths)
    }
}
impl From<VonMisesBasis> for KernelSpec {
    fn from(b: VonMisesBasis) -> Self {
        KernelSpec {
            centers: b.centers,
            widths: b.widths,
        }
    }
}

/// The two-dimensional Fourier input of eqs. 2.21–2.22: von Mises kernels `Ψ_i(φ)` whose
/// weights are vectors applied to `ξ = [sin φ, cos φ]`. As a basis it has `2N` functions,
/// `Ψ_i sin φ` (index `i`) and `Ψ_i cos φ` (index `N + i`), normalized by `Σ Ψ_i`; the
/// window always spans all `2N`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "KernelSpec", into = "KernelSpec")]
pub struct FourierBasis {
    inner: VonMisesBasis,
    widths2: Vec<f64>,
    centers2: Vec<f64>,
}

impl FourierBasis {
    /// `n` von Mises kernels equally spaced on the circle (see [`VonMisesBasis::equally_spaced`]).
    pub fn equally_spaced(n: usize, overlap: f64) -> Result<Self> {
        Ok(Self::from_inner(VonMisesBasis::equally_spaced(n, overlap)?))
    }
    fn from_inner(inner: VonMisesBasis) -> Self {
        let mut centers2 = inner.centers.clone();
        centers2.extend_from_slice(&inner.centers);
        let mut widths2 = inner.widths.clone();
        widths2.extend_from_slice(&inner.widths);
        FourierBasis {
            inner,
            widths2,
            centers2,
        }
    }
    /// The von Mises kernels `Ψ_i`.
    pub fn kernels(&self) -> &VonMisesBasis {
        &self.inner
    }
}

impl TryFrom<KernelSpec> for FourierBasis {
    type Error = Error;
    fn try_from(s: KernelSpec) -> Result<Self> {
        Ok(Self::from_inner(VonMisesBasis::new(s.centers, s.widths)?))
    }
}
impl From<FourierBasis> for KernelSpec {
    fn from(b: FourierBasis) -> Self {
        b.inner.into()
    }
}

impl Basis for FourierBasis {
    fn len(&self) -> usize {
        2 * self.inner.len()
    }
    /// Centres of the `2N` functions (each kernel's centre twice).
    fn centers(&self) -> &[f64] {
        &self.centers2
    }
    fn widths(&self) -> &[f64] {
        &self.widths2
    }
    fn log_activation(&self, i: usize, phi: f64) -> f64 {
        self.inner.log_activation(i % self.inner.len(), phi)
    }
    fn nearest(&self, phi: f64) -> usize {
        self.inner.nearest(phi)
    }
    fn circular(&self) -> bool {
        true
    }
    fn normalized(&self, phi: f64, out: &mut [f64]) -> (Window, f64) {
        let n = self.inner.len();
        if out.len() != 2 * n {
            return (Window::default(), 0.0);
        }
        let (lo, hi) = out.split_at_mut(n);
        lo.iter_mut().for_each(|v| *v = 0.0);
        hi.iter_mut().for_each(|v| *v = 0.0);
        let (w, sum) = self.inner.normalized(phi, lo);
        let (s, c) = (libm::sin(phi), libm::cos(phi));
        for i in w.indices(n) {
            if let (Some(l), Some(h)) = (lo.get_mut(i), hi.get_mut(i)) {
                let v = *l;
                *l = v * s;
                *h = v * c;
            }
        }
        (
            Window {
                start: 0,
                len: 2 * n,
            },
            sum,
        )
    }
}

impl Batched for FourierBasis {
    fn bound_after(&self, _i: usize, _dir: isize, _phi: f64) -> f64 {
        f64::INFINITY
    }
}

/// Angular distance walking from `from` to `to` in direction `dir`, in `[0, 2π)`.
#[inline]
fn directed_angle(from: f64, to: f64, dir: isize) -> f64 {
    let d = if dir > 0 { to - from } else { from - to };
    crate::canonical::wrap_angle(d)
}

impl Basis for VonMisesBasis {
    fn len(&self) -> usize {
        self.centers.len()
    }
    fn centers(&self) -> &[f64] {
        &self.centers
    }
    fn widths(&self) -> &[f64] {
        &self.widths
    }
    // in bounds: `i < len()` is the method's precondition; the crate calls it from `scan`
    // with `i < N` (a checked form costs rhythmic rollouts ~3 %)
    #[allow(clippy::indexing_slicing)]
    #[inline]
    fn log_activation(&self, i: usize, phi: f64) -> f64 {
        self.widths[i] * (libm::cos(phi - self.centers[i]) - 1.0)
    }
    // in bounds: `new` rejects an empty basis (N ≥ 1) and `partition_point` gives `p ≤ N`,
    // so `hi ∈ {p, 0}` and `lo ∈ {p − 1, N − 1}` are below N
    #[allow(clippy::indexing_slicing)]
    #[inline]
    fn nearest(&self, phi: f64) -> usize {
        let c = &self.centers;
        let n = c.len();
        let phi = crate::canonical::wrap_angle(phi);
        let p = c.partition_point(|&ci| ci < phi);
        let hi = if p >= n { 0 } else { p };
        let lo = if p == 0 { n - 1 } else { p - 1 };
        let dist = |i: usize| {
            let d = libm::fabs(phi - c[i]);
            d.min(TWO_PI - d)
        };
        if dist(hi) < dist(lo) {
            hi
        } else {
            lo
        }
    }
    fn circular(&self) -> bool {
        true
    }
}

impl Batched for VonMisesBasis {
    // in bounds: `i < len()` is the precondition (`scan` passes `i < N`)
    #[allow(clippy::indexing_slicing)]
    #[inline]
    fn bound_after(&self, i: usize, dir: isize, phi: f64) -> f64 {
        let phi = crate::canonical::wrap_angle(phi);
        let theta = directed_angle(phi, self.centers[i], dir);
        if theta <= core::f64::consts::PI {
            self.min_width * (libm::cos(theta) - 1.0)
        } else {
            f64::INFINITY
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The widths the tests run with: the former rule `h = 1/(0.55 Δc)²` (narrowest),
    /// Schaal's `dcp.m`, and the defaults of discrete and rhythmic learning.
    const OVERLAPS: [f64; 4] = [0.036_714_149_8, DCP_OVERLAP, 0.5, 0.7];
    use alloc::vec;

    fn full_normalized<B: Basis>(b: &B, p: f64) -> Vec<f64> {
        let a: Vec<f64> = (0..b.len()).map(|i| b.log_activation(i, p)).collect();
        let m = a.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let e: Vec<f64> = a.iter().map(|v| libm::exp(v - m)).collect();
        let s: f64 = e.iter().sum();
        e.iter().map(|v| v / s).collect()
    }

    fn windowed<B: Basis>(b: &B, p: f64) -> Vec<f64> {
        let mut out = vec![0.0; b.len()];
        let (w, s) = b.normalized(p, &mut out);
        let mut r = vec![0.0; b.len()];
        for i in w.indices(b.len()) {
            r[i] = out[i] / s;
        }
        r
    }

    #[test]
    fn exp_clamped_is_within_two_ulp_of_exp() {
        // the polynomial's truncation is < 4e-18; what remains is the rounding of ~20
        // operations, measured at ≤ 2 ulp over the whole range, with and without FMA
        let mut worst = [0.0f64; 2];
        for k in 0..=200_000 {
            let a = -700.0 + 1400.0 * k as f64 / 200_000.0;
            let r = a.exp();
            let e = [exp_clamped::<false>(a), exp_clamped::<true>(a)];
            for (w, e) in worst.iter_mut().zip(e) {
                *w = w.max(((e - r) / r).abs());
            }
        }
        assert!(
            worst[0] <= 2.0 * f64::EPSILON,
            "worst relative error {:e}",
            worst[0]
        );
        assert!(worst[1] <= 2.0 * f64::EPSILON, "with FMA {:e}", worst[1]);
        assert_eq!(exp_clamped::<false>(0.0), 1.0);
        assert_eq!(exp_clamped::<false>(-1e300), (-700.0f64).exp());
        // the variant for log-activations: the same values for a ≤ 0, clamped below
        for k in 0..=7_000 {
            let a = -0.1 * k as f64;
            assert_eq!(exp_nonpositive_clamped::<true>(a), exp_clamped::<true>(a));
            assert_eq!(exp_nonpositive_clamped::<false>(a), exp_clamped::<false>(a));
        }
        assert_eq!(
            exp_nonpositive_clamped::<true>(-1e300),
            exp_clamped::<true>(-700.0)
        );
        assert_eq!(
            exp_nonpositive_clamped::<true>(f64::NAN),
            exp_clamped::<true>(-700.0)
        );
        assert_eq!(exp_clamped::<true>(f64::NEG_INFINITY), (-700.0f64).exp());
    }

    /// The kernel-major batch of the Gaussian basis equals one `normalized` per phase.
    #[test]
    fn batched_means_equal_per_phase_means() {
        for ov in OVERLAPS {
            batched_means_with(ov);
        }
    }

    fn batched_means_with(ov: f64) {
        for (n, alpha) in [
            (1, 25.0 / 3.0),
            (2, 1.0),
            (50, 25.0 / 3.0),
            (300, 25.0 / 3.0),
            (2000, 4.0),
        ] {
            let b = GaussianBasis::equally_spaced_in_time(n, alpha, ov).unwrap();
            let d = 3;
            let w: Vec<f64> = (0..d * n)
                .map(|k| ((k * 7919) % 113) as f64 - 56.0)
                .collect();
            // falling phases from 1 to below the last centre, then held at 0
            let m = 700;
            let phases: Vec<f64> = (0..m)
                .map(|k| {
                    if k < 600 {
                        (-alpha * 1.3 * k as f64 / 600.0).exp()
                    } else {
                        0.0
                    }
                })
                .collect();
            let mut fast = vec![0.0; d * m];
            let mut slow = vec![0.0; d * m];
            let mut sc = Scratch::default();
            b.weighted_means(&phases, &w, &mut fast, &mut sc);
            weighted_means_general(&b, &phases, &w, &mut slow, &mut sc);
            let scale = w.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            for (k, (f, s)) in fast.iter().zip(&slow).enumerate() {
                assert!(f.is_finite());
                assert!(
                    (f - s).abs() <= 1e-13 * scale,
                    "n={n} value {k}: {f} vs {s}"
                );
            }
        }
        // few kernels of very unequal widths, a phase falling fast, huge weights (found by
        // the fuzz test: the nearest centre's kernel is not the largest one)
        let b = GaussianBasis::equally_spaced_in_time(3, 25.0 / 3.0, ov).unwrap();
        let phases: Vec<f64> = (0..15).map(|k| 0.405f64.powi(k)).collect();
        let w = [-1.9e7, -6.3e8, -1.35e9];
        let (mut fast, mut slow) = ([0.0; 15], [0.0; 15]);
        let mut sc = Scratch::default();
        b.weighted_means(&phases, &w, &mut fast, &mut sc);
        weighted_means_general(&b, &phases, &w, &mut slow, &mut sc);
        for (f, s) in fast.iter().zip(&slow) {
            assert!(
                f.is_finite() && (f - s).abs() <= 1e-12 * 1.35e9,
                "{f} vs {s}"
            );
        }
        // rising phases and wrong sizes take the general path / leave zeros
        let b = GaussianBasis::equally_spaced_in_time(10, 3.0, ov).unwrap();
        let (w, up) = (vec![1.0; 10], [0.1, 0.5, 0.9]);
        let mut out = [9.0; 3];
        b.weighted_means(&up, &w, &mut out, &mut Scratch::default());
        assert!(out.iter().all(|v| (v - 1.0).abs() < 1e-15));
        let mut bad = [9.0; 2];
        b.weighted_means(&up, &w, &mut bad, &mut Scratch::default());
        assert_eq!(bad, [0.0; 2]);
    }

    /// `sample_ranges` is exactly where the log-activation is at least the cut-off.
    #[test]
    fn sample_ranges_match_the_cutoff() {
        for ov in OVERLAPS {
            sample_ranges_with(ov);
        }
    }

    fn sample_ranges_with(ov: f64) {
        let b = GaussianBasis::equally_spaced_in_time(40, 25.0 / 3.0, ov).unwrap();
        let xs: Vec<f64> = (0..1001)
            .map(|k| (-25.0 / 3.0 * k as f64 / 1000.0).exp())
            .collect();
        let mut r = vec![(0, 0); 40];
        assert!(b.sample_ranges(&xs, &mut r));
        for (i, &(a, e)) in r.iter().enumerate() {
            for (k, &x) in xs.iter().enumerate() {
                let inside = b.log_activation(i, x) >= CUTOFF;
                // equality at the boundary may round either way
                if (b.log_activation(i, x) - CUTOFF).abs() > 1e-9 {
                    assert_eq!(inside, (a..e).contains(&k), "kernel {i} sample {k}");
                }
            }
        }
        let rising: Vec<f64> = xs.iter().rev().copied().collect();
        assert!(!b.sample_ranges(&rising, &mut r));
    }

    #[test]
    fn gaussian_window_equals_full_sum() {
        for ov in OVERLAPS {
            gaussian_window_with(ov);
        }
    }

    fn gaussian_window_with(ov: f64) {
        let b = GaussianBasis::equally_spaced_in_time(50, 25.0 / 3.0, ov).unwrap();
        for k in 0..=2000 {
            let x = 1.2 * k as f64 / 2000.0 - 0.1;
            let (f, w) = (full_normalized(&b, x), windowed(&b, x));
            for i in 0..50 {
                assert!((f[i] - w[i]).abs() < 1e-15, "x={x} i={i} {} {}", f[i], w[i]);
            }
        }
        let mut out = vec![0.0; 50];
        let (w, _) = b.normalized(0.5, &mut out);
        if ov < 0.1 {
            assert!(w.len < 20, "window of {} kernels", w.len);
        }
    }

    #[test]
    fn nearest_is_the_closest_centre() {
        // counted for n ≤ 64, bisected above: both must give the first closest centre
        for n in [1, 2, 5, 63, 64, 65, 200] {
            let dec = GaussianBasis::equally_spaced_in_time(n, 25.0 / 3.0, 0.5).unwrap();
            let inc = GaussianBasis::new(
                dec.centers().iter().rev().map(|c| 2.0 * c).collect(),
                dec.widths().to_vec(),
            )
            .unwrap();
            for b in [&dec, &inc] {
                let c = b.centers();
                for k in 0..=997 {
                    let x = -0.5 + 3.0 * k as f64 / 997.0;
                    let best = (0..n)
                        .min_by(|&i, &j| (c[i] - x).abs().total_cmp(&(c[j] - x).abs()))
                        .unwrap();
                    let got = b.nearest(x);
                    assert_eq!((c[got] - x).abs(), (c[best] - x).abs(), "n={n} x={x}");
                }
            }
        }
    }

    #[test]
    fn fast_path_equals_general_walk() {
        for ov in OVERLAPS {
            fast_path_with(ov);
        }
    }

    fn fast_path_with(ov: f64) {
        for (n, ax) in [(50, 25.0 / 3.0), (50, 3.0), (10, 3.0)] {
            fast_path_of(n, ax, ov);
        }
    }

    fn fast_path_of(n: usize, alpha_x: f64, ov: f64) {
        let b = GaussianBasis::equally_spaced_in_time(n, alpha_x, ov).unwrap();
        assert!(b.monotone);
        let (mut o1, mut o2) = (vec![0.0; n], vec![0.0; n]);
        let (lo, hi) = (b.centers[n - 1], b.centers[0]);
        for k in 0..=3000 {
            let x = 1.5 * k as f64 / 3000.0;
            let (w1, s1) = b.normalized(x, &mut o1);
            let (w2, s2) = normalized_general(&b, x, &mut o2);
            if !(lo..=hi).contains(&x) {
                // outside the span: the walk, exactly
                assert_eq!((w1, s1), (w2, s2), "x={x}");
                assert_eq!(
                    o1[w1.start..w1.start + w1.len],
                    o2[w2.start..w2.start + w2.len]
                );
                continue;
            }
            // inside: the phase's cell, a superset of the walk's window with the same
            // values on it and activations below the cut-off elsewhere
            let (e1, e2) = (w1.start + w1.len, w2.start + w2.len);
            assert!(w1.start <= w2.start && e2 <= e1, "x={x}: {w1:?} ⊉ {w2:?}");
            assert!((s1 - s2).abs() <= 1e-15 * s2, "x={x}: {s1} vs {s2}");
            for i in w1.start..e1 {
                if (w2.start..e2).contains(&i) {
                    assert_eq!(o1[i], o2[i], "x={x} kernel {i}");
                } else {
                    assert!(o1[i] <= 1.01 * CUTOFF.exp(), "x={x} kernel {i}: {}", o1[i]);
                }
            }
        }
    }

    #[test]
    fn von_mises_window_equals_full_sum() {
        for (n, ov) in [1, 2, 3, 7, 20, 64]
            .into_iter()
            .flat_map(|n| OVERLAPS.map(|o| (n, o)))
        {
            let b = VonMisesBasis::equally_spaced(n, ov).unwrap();
            for k in 0..=1000 {
                let p = -7.0 + 20.0 * k as f64 / 1000.0;
                let (f, w) = (full_normalized(&b, p), windowed(&b, p));
                for i in 0..n {
                    assert!((f[i] - w[i]).abs() < 1e-15, "n={n} p={p} i={i}");
                }
            }
        }
    }

    #[test]
    fn far_phase_never_gives_zero_sum() {
        let b = GaussianBasis::equally_spaced_in_time(20, 8.0, 0.5).unwrap();
        let mut out = vec![0.0; 20];
        for x in [0.0, 1e-300, -5.0, 40.0] {
            let (w, s) = b.normalized(x, &mut out);
            assert!(w.len >= 1 && s >= 1.0 && s.is_finite());
        }
    }

    #[test]
    fn unnormalized_activations_match() {
        let b = GaussianBasis::equally_spaced_in_time(30, 8.0, 0.7).unwrap();
        let mut out = vec![0.0; 30];
        for k in 0..=500 {
            let x = k as f64 / 500.0;
            let w = b.activations(x, &mut out);
            let mut got = vec![0.0; 30];
            for i in w.indices(30) {
                got[i] = out[i];
            }
            for i in 0..30 {
                let full = libm::exp(b.log_activation(i, x));
                assert!((full - got[i]).abs() <= 1e-21 + 1e-15 * full, "x={x} i={i}");
            }
        }
    }

    #[test]
    fn fast_exp_is_accurate() {
        let mut worst: f64 = 0.0;
        for k in 0..=200_000 {
            let x = -750.0 * (k as f64 / 200_000.0).powi(3);
            let (a, b) = (exp_poly(x), libm::exp(x));
            if b > 1e-300 {
                worst = worst.max(((a - b) / b).abs());
            } else {
                assert!((0.0..=1e-300).contains(&a));
            }
        }
        assert!(worst < 1e-15, "max relative error {worst:e}");
        assert_eq!(exp_poly(0.0), 1.0);
        assert_eq!(exp_poly(f64::NEG_INFINITY), 0.0);
    }

    #[test]
    fn rejects_bad_kernels() {
        assert!(GaussianBasis::new(vec![1.0, 1.0], vec![1.0, 1.0]).is_err());
        assert!(GaussianBasis::new(vec![1.0, 0.5], vec![1.0, -1.0]).is_err());
        assert!(GaussianBasis::new(vec![], vec![]).is_err());
        assert!(VonMisesBasis::new(vec![0.0, 7.0], vec![1.0, 1.0]).is_err());
        assert!(GaussianBasis::equally_spaced_in_time(1_000_000_000_000, 8.0, 0.5).is_err());
        for bad in [0.0, 1.0, -0.5, f64::NAN, 2.0] {
            assert!(GaussianBasis::equally_spaced_in_time(10, 8.0, bad).is_err());
            assert!(VonMisesBasis::equally_spaced(10, bad).is_err());
        }
    }
}
