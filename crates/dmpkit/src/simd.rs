//! Vector instructions for the batched loops (rollouts and learning): a run-time choice of
//! the widest vector unit, and reductions written so that they vectorize.
//!
//! The loops themselves are plain Rust; `with_simd` compiles a closure once more for
//! AVX-512F and for AVX2 and picks one by what the CPU reports (x86-64 with `std`), so one
//! binary runs everywhere and uses what it finds. Elsewhere the closure runs as compiled.
//!
//! An implementation detail of the fast paths; its one public item is [`all_finite`], the
//! vectorized finiteness check that the bindings use on whole rollouts.
// No indexing that could panic on user data (unit tests may index); `sum_of` says beside
// its `allow` why every index is in bounds.
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

/// A loop to compile for several vector units: implementations mark [`VectorLoop::run`]
/// `#[inline(always)]`, so that [`with_simd`] gets a copy of it for each unit, and write
/// their multiply-adds with [`madd`] so that `FMA` copies fuse them.
pub(crate) trait VectorLoop {
    /// What the loop returns.
    type Output;
    /// The loop; `FMA` tells whether [`madd`] may use fused multiply-add instructions.
    fn run<const FMA: bool>(self) -> Self::Output;
}

/// Runs `l` compiled for the widest vector unit the CPU has (AVX-512F or AVX2, with FMA).
#[inline(always)]
pub(crate) fn with_simd<L: VectorLoop>(l: L) -> L::Output {
    #[cfg(test)]
    let force = FORCE.load(core::sync::atomic::Ordering::Relaxed);
    #[cfg(not(test))]
    let force = 0u8;
    if force == 1 {
        return l.run::<false>();
    }
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    {
        if std::is_x86_feature_detected!("fma") {
            if force != 2 && std::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU supports AVX-512F and FMA (checked just above).
                return unsafe { avx512(l) };
            }
            if std::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports AVX2 and FMA (checked just above).
                return unsafe { avx2(l) };
            }
        }
    }
    l.run::<false>()
}

/// [`with_simd`] without AVX-512, for the short loops of one real-time step: there the
/// 512-bit copy made `Dmp::step` slower (W5: 124 vs 99 ns), not faster.
#[inline(always)]
pub(crate) fn with_avx2<L: VectorLoop>(l: L) -> L::Output {
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    {
        #[cfg(test)]
        let baseline = FORCE.load(core::sync::atomic::Ordering::Relaxed) == 1;
        #[cfg(not(test))]
        let baseline = false;
        if !baseline
            && std::is_x86_feature_detected!("fma")
            && std::is_x86_feature_detected!("avx2")
        {
            // SAFETY: the CPU supports AVX2 and FMA (checked just above).
            return unsafe { avx2(l) };
        }
    }
    l.run::<false>()
}

/// Tests only: 0 = choose by the CPU, 1 = the baseline code, 2 = at most AVX2 (so that
/// every compiled variant is exercised on any test machine).
#[cfg(test)]
pub(crate) static FORCE: core::sync::atomic::AtomicU8 = core::sync::atomic::AtomicU8::new(0);

#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[target_feature(enable = "avx512f,fma")]
fn avx512<L: VectorLoop>(l: L) -> L::Output {
    l.run::<true>()
}

#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[target_feature(enable = "avx2,fma")]
fn avx2<L: VectorLoop>(l: L) -> L::Output {
    l.run::<true>()
}

/// `a · b + c`, fused (one rounding) when `FMA`.
#[inline(always)]
pub(crate) fn madd<const FMA: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FMA {
        #[cfg(feature = "std")]
        return a.mul_add(b, c);
        #[cfg(not(feature = "std"))]
        return libm::fma(a, b, c);
    }
    a * b + c
}

/// `Σ_k Π_m v_m[k]` (`M = 1`: a sum, `2`: a dot product, …) with eight independent
/// partial sums, so that it vectorizes and breaks the add-latency chain. Runs over the
/// shortest slice.
// in bounds: every slice is cut to the shortest length `n` first, so each has `n / 8` chunks
// (`c < n / 8`, lanes `l < 8`) and a remainder of `n % 8` (`k < n % 8`); `M ≥ 1` (asserted
// at compile time), so `chunks[0]` exists
#[allow(clippy::indexing_slicing)]
#[inline(always)]
pub(crate) fn sum_of<const M: usize, const FMA: bool>(v: [&[f64]; M]) -> f64 {
    const { assert!(M >= 1) };
    let n = v.iter().map(|s| s.len()).min().unwrap_or(0);
    let chunks = v.map(|s| s[..n].as_chunks::<8>());
    let mut acc = [0.0; 8];
    for c in 0..n / 8 {
        for l in 0..8 {
            let mut x = 1.0;
            for (ch, _) in chunks.iter().skip(1) {
                x *= ch[c][l];
            }
            acc[l] = madd::<FMA>(chunks[0].0[c][l], x, acc[l]);
        }
    }
    let mut tail = 0.0;
    for k in 0..n % 8 {
        let mut x = 1.0;
        for (_, r) in &chunks {
            x *= r[k];
        }
        tail += x;
    }
    // a plain sum of the lanes: a pairwise tree here makes LLVM pack the whole loop into
    // 128-bit pairs
    acc.iter().sum::<f64>() + tail
}

/// Whether `step(v[k], v[k+1])` holds for every pair of neighbours: a fold without early
/// exit, compiled for the vector unit (it vectorizes).
#[inline]
pub(crate) fn all_steps(v: &[f64], step: impl Fn(f64, f64) -> bool) -> bool {
    with_simd(AllSteps(v, step))
}

/// The loop of [`all_steps`].
struct AllSteps<'a, F>(&'a [f64], F);

impl<F: Fn(f64, f64) -> bool> VectorLoop for AllSteps<'_, F> {
    type Output = bool;
    #[inline(always)]
    fn run<const FMA: bool>(self) -> bool {
        let (v, step) = (self.0, self.1);
        let next = v.get(1..).unwrap_or(&[]);
        v.iter()
            .zip(next)
            .fold(true, |ok, (&a, &b)| ok & step(a, b))
    }
}

/// Whether every value is finite, without branching per value (so it vectorizes):
/// `x · 0` is NaN exactly when `x` is infinite or NaN. A fast first check before looking
/// for the offending value to name it.
///
/// ```
/// assert!(dmpkit::simd::all_finite(&[1.0, -1e308, 0.0]));
/// assert!(!dmpkit::simd::all_finite(&[1.0, f64::NAN]));
/// ```
#[inline]
pub fn all_finite(v: &[f64]) -> bool {
    with_simd(AllFinite(v))
}

/// The loop of [`all_finite`]: 32 independent partial sums of `x · 0` (one multiply-add
/// each with FMA), so that the adds' latency does not bound it.
struct AllFinite<'a>(&'a [f64]);

impl VectorLoop for AllFinite<'_> {
    type Output = bool;
    #[inline(always)]
    fn run<const FMA: bool>(self) -> bool {
        let (c, r) = self.0.as_chunks::<32>();
        let mut acc = [0.0; 32];
        for x in c {
            for (a, &v) in acc.iter_mut().zip(x) {
                *a = madd::<FMA>(v, 0.0, *a);
            }
        }
        acc.iter().chain(r).all(|a| (a * 0.0) == 0.0)
    }
}

/// `Σ_k w_k r_k` lane by lane, over four independent partial sums. (Written so, with the
/// closure `m`, it compiles to a broadcast and a multiply-add per sample; simpler-looking
/// forms measured up to 2 µs slower on the W2 fit.)
// in bounds: `l < 8` indexes arrays of eight
#[allow(clippy::indexing_slicing)]
#[inline(always)]
pub(crate) fn weighted_sum<const FMA: bool>(w: &[f64], rows: &[[f64; 8]]) -> [f64; 8] {
    #[inline(always)]
    fn add<const FMA: bool>(a: &mut [f64; 8], w: f64, r: &[f64; 8], m: &impl Fn(f64, f64) -> f64) {
        for (a, &x) in a.iter_mut().zip(r) {
            *a = crate::simd::madd::<FMA>(m(w, x), x, *a);
        }
    }
    let m = |w: f64, _: f64| w;
    let (mut a0, mut a1, mut a2, mut a3) = ([0.0; 8], [0.0; 8], [0.0; 8], [0.0; 8]);
    let (w4, wr) = w.as_chunks::<4>();
    let (r4, rr) = rows.as_chunks::<4>();
    for (w, r) in w4.iter().zip(r4) {
        add::<FMA>(&mut a0, w[0], &r[0], &m);
        add::<FMA>(&mut a1, w[1], &r[1], &m);
        add::<FMA>(&mut a2, w[2], &r[2], &m);
        add::<FMA>(&mut a3, w[3], &r[3], &m);
    }
    for (&w, r) in wr.iter().zip(rr) {
        add::<FMA>(&mut a0, w, r, &m);
    }
    let mut t = [0.0; 8];
    for l in 0..8 {
        t[l] = (a0[l] + a1[l]) + (a2[l] + a3[l]);
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{DiscreteDmp, Integrator, LearnOptions, RolloutOptions, Trajectory};
    use core::sync::atomic::Ordering;

    /// Every compiled variant of the batched loops (baseline, AVX2 + FMA, the widest) learns
    /// the same weights and rolls out the same movement: they differ only by the rounding
    /// of fused multiply-adds. (Other tests running at the same time may take either
    /// variant; all must be right.)
    #[test]
    fn every_vector_variant_gives_the_same_results() {
        let demo = Trajectory::from_fn(7, 0.001, 1.0, |t, y| {
            for (j, v) in y.iter_mut().enumerate() {
                *v = (0.5 + 0.25 * j as f64) * t * t * (3.0 - 2.0 * t) + 0.05 * (9.0 * t).sin();
            }
        })
        .unwrap();
        let run = |mode: u8, integrator: Integrator| {
            FORCE.store(mode, Ordering::Relaxed);
            let o = LearnOptions {
                n_basis: 50,
                integrator,
                ..Default::default()
            };
            let dmp = DiscreteDmp::learn(core::slice::from_ref(&demo), &o).unwrap();
            let out = dmp.rollout(&RolloutOptions::default()).unwrap();
            FORCE.store(0, Ordering::Relaxed);
            (dmp.weights_flat().to_vec(), out.y, out.ydd.unwrap())
        };
        for integrator in [Integrator::Euler, Integrator::Rk4] {
            let (w0, y0, a0) = run(1, integrator);
            let wmax = w0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let amax = a0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for mode in [0, 2] {
                let (w, y, a) = run(mode, integrator);
                let dw = w
                    .iter()
                    .zip(&w0)
                    .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
                println!("{integrator:?}, variant {mode} vs baseline: weights differ by {dw:e}");
                for (p, q) in w.iter().zip(&w0) {
                    assert!(
                        (p - q).abs() <= 1e-12 * wmax,
                        "weights {p} vs {q} (mode {mode})"
                    );
                }
                for (p, q) in y.iter().zip(&y0) {
                    assert!((p - q).abs() <= 1e-12, "y {p} vs {q} (mode {mode})");
                }
                for (p, q) in a.iter().zip(&a0) {
                    assert!(
                        (p - q).abs() <= 1e-10 * amax,
                        "ydd {p} vs {q} (mode {mode})"
                    );
                }
            }
        }
    }
}
