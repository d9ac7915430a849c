//! The function approximator: normalized kernels driven by the phase (eqs. 2.3, 2.4, 2.6, 2.7).
//!
//! [`Basis`] is the paper's "any other choice is possible" point for the kernels; the two
//! implementations are Gaussian kernels in `x` ([`GaussianBasis`], eq. 2.4) and von Mises
//! kernels on the circle ([`VonMisesBasis`], eq. 2.7).
//!
//! Kernels far from the current phase are skipped *exactly*: every kernel whose
//! log-activation is provably more than [`CUTOFF`] below the largest one (or below
//! `CUTOFF` in absolute terms, for the unnormalized sums of learning) is left out.
//! `e^-50 ≈ 2·10⁻²²` is a million times smaller than double-precision epsilon, so the
//! result is the full sum to rounding. Activations are computed relative to the largest
//! one, so `Σ Ψ_i` never underflows to 0 and the forcing term is never NaN.

use alloc::vec;
use alloc::vec::Vec;
use core::f64::consts::TAU as TWO_PI;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Log-activations more than this below the reference are skipped (see module docs).
pub const CUTOFF: f64 = -50.0;

/// Overlap factor of the width rule `h_i = 1 / (0.55 Δc_i)²` as SPEC §2 states it. (Schaal's
/// `dcp.m` uses `exp(−½ D (x − c)²)` with `D = 1/(0.55 Δc)²`, i.e. kernels √2 wider; with the
/// SPEC's narrower ones the Figure 1 LWR fit is better, 1.1e-2 vs 2.1e-2 RMSE.)
pub const WIDTH_FACTOR: f64 = 0.55;

/// `e^x` for the kernel activations (`x ≤ 0`): `f64::exp` with `std`; without it a range
/// reduction `x = k ln2 + r`, `|r| ≤ ln2/2`, and a degree-13 Taylor polynomial (truncation
/// < 10⁻¹⁷ relative, within a few ulp of `exp`), falling back to `libm::exp` outside
/// `(−708, 0]`.
#[inline]
pub fn exp_nonpositive(x: f64) -> f64 {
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

/// The polynomial `exp` used without `std` (see [`exp_nonpositive`]).
#[inline]
pub fn exp_poly(x: f64) -> f64 {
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

/// A set of kernels `Ψ_i(phase)` with centres `c_i` and widths `h_i`.
pub trait Basis {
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
    /// Upper bound of `ln Ψ_k(phase)` for the kernels strictly beyond `i` when walking
    /// away from `nearest` (`k = i+dir, i+2dir, …`); `+∞` when no bound is known.
    /// `dir` is `+1` or `-1`.
    fn bound_after(&self, i: usize, dir: isize, phase: f64) -> f64;
    /// Whether indices wrap around (periodic basis).
    fn circular(&self) -> bool;

    /// Writes `Ψ_i / max_k Ψ_k` for the active kernels into `out[i]` and returns the
    /// window and `Σ_i Ψ_i / max_k Ψ_k` (≥ 1 whenever the basis is non-empty).
    /// `out.len()` must be `len()`; otherwise an empty window is returned.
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

/// [`Basis::normalized`] for any basis, from [`Basis::bound_after`].
pub fn normalized_general<B: Basis + ?Sized>(b: &B, phase: f64, out: &mut [f64]) -> (Window, f64) {
    let (w, m) = scan(b, phase, true, out);
    if m == f64::NEG_INFINITY && w.len > 0 {
        // so far from every centre that h (x − c)² overflows: the limit of the normalized
        // activations is the nearest kernel alone
        let j = b.nearest(phase).min(out.len() - 1);
        out[j] = 1.0;
        return (Window { start: j, len: 1 }, 1.0);
    }
    let mut sum = 0.0;
    for i in w.indices(out.len()) {
        if let Some(o) = out.get_mut(i) {
            *o = exp_nonpositive(*o - m);
            sum += *o;
        }
    }
    (w, sum)
}

/// Finds the window of kernels that matter and writes their log-activations into `out`.
/// Returns the window and the largest log-activation.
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
    /// `k < i`): `min h_k` and `min h_k (c_k − c_i)²` (see [`Basis::bound_after`]).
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
}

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
        let decreasing = centers.len() < 2 || centers[1] < centers[0];
        let monotone = centers
            .windows(2)
            .all(|p| if decreasing { p[1] < p[0] } else { p[1] > p[0] });
        if !monotone {
            return Err(Error::Model(
                "Gaussian kernel centres must be strictly monotone".into(),
            ));
        }
        let n = widths.len();
        let mut min_up = vec![f64::INFINITY; n];
        for i in (0..n.saturating_sub(1)).rev() {
            min_up[i] = min_up[i + 1].min(widths[i + 1]);
        }
        let mut min_down = vec![f64::INFINITY; n];
        for i in 1..n {
            min_down[i] = min_down[i - 1].min(widths[i - 1]);
        }
        // min_k h_k (c_k − c_i)²: O(n²), so only for bases of practical size; larger ones
        // fall back to the weaker bound (still exact, just slower)
        let mut gap_up = vec![0.0; n];
        let mut gap_down = vec![0.0; n];
        if n <= 4096 {
            for i in 0..n {
                let g =
                    |k: usize| widths[k] * (centers[k] - centers[i]) * (centers[k] - centers[i]);
                gap_up[i] = (i + 1..n).map(g).fold(f64::INFINITY, f64::min);
                gap_down[i] = (0..i).map(g).fold(f64::INFINITY, f64::min);
            }
        }
        let scale = |k: usize| 1.0 / libm::sqrt(widths[k]);
        let monotone = decreasing
            && (0..n.saturating_sub(1)).all(|k| {
                scale(k + 1) <= scale(k) * (1.0 + 1e-9)
                    && centers[k] * scale(k + 1) >= centers[k + 1] * scale(k) * (1.0 - 1e-9)
            });
        Ok(GaussianBasis {
            centers,
            widths,
            min_up,
            min_down,
            gap_up,
            gap_down,
            decreasing,
            monotone,
        })
    }

    /// `n` kernels equally spaced in time over `t/τ ∈ [0, 1]`, i.e. `c_i = exp(−α_x i/(n−1))`
    /// (exponentially spaced in `x`), widths `h_i = 1/(0.55 (c_{i+1} − c_i))²` with the last
    /// width repeated (SPEC §2; see [`WIDTH_FACTOR`]).
    pub fn equally_spaced_in_time(n: usize, alpha_x: f64) -> Result<Self> {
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
        let mut widths = Vec::with_capacity(n);
        for i in 0..n {
            let d = if n == 1 {
                1.0
            } else if i + 1 < n {
                centers[i + 1] - centers[i]
            } else {
                centers[i] - centers[i - 1]
            };
            widths.push(1.0 / (WIDTH_FACTOR * d) / (WIDTH_FACTOR * d));
        }
        Self::new(centers, widths)
    }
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
    pub fn equally_spaced_along(n: usize, x: impl Fn(f64) -> f64) -> Result<Self> {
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
        let widths = (0..n)
            .map(|i| {
                let d = if n == 1 {
                    1.0
                } else if i + 1 < n {
                    centers[i + 1] - centers[i]
                } else {
                    centers[i] - centers[i - 1]
                };
                1.0 / (WIDTH_FACTOR * d) / (WIDTH_FACTOR * d)
            })
            .collect();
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
    #[inline]
    fn log_activation(&self, i: usize, x: f64) -> f64 {
        let d = x - self.centers[i];
        -self.widths[i] * d * d
    }
    #[inline]
    fn nearest(&self, x: f64) -> usize {
        let c = &self.centers;
        let n = c.len();
        // first index whose centre is on the far side of x
        let p = if self.decreasing {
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
    /// For `k` beyond `i`, `c_k − x = (c_k − c_i) + (c_i − x)` with both parts of one sign,
    /// so `h_k (c_k − x)² ≥ h_k (c_k − c_i)² + h_k (c_i − x)² ≥ gap_i + min h · d_i²`.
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
    fn circular(&self) -> bool {
        false
    }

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

    fn normalized(&self, x: f64, out: &mut [f64]) -> (Window, f64) {
        if !(self.monotone && x >= 0.0 && x.is_finite() && out.len() == self.centers.len()) {
            return normalized_general(self, x, out);
        }
        // Fast path: activations fall monotonically away from the nearest kernel, so each
        // walk stops at the first kernel below the threshold (see `monotone`).
        let (c, h) = (&self.centers[..], &self.widths[..]);
        let n = c.len();
        let j = self.nearest(x).min(n - 1);
        let la = |i: usize| {
            let d = x - c[i];
            -h[i] * d * d
        };
        let mut m = la(j);
        if m == f64::NEG_INFINITY {
            // see `normalized_general`: the nearest kernel alone
            out[j] = 1.0;
            return (Window { start: j, len: 1 }, 1.0);
        }
        out[j] = m;
        let mut hi = j + 1;
        while hi < n {
            let a = la(hi);
            if a < m + CUTOFF {
                break;
            }
            out[hi] = a;
            m = m.max(a);
            hi += 1;
        }
        let mut lo = j;
        while lo > 0 {
            let a = la(lo - 1);
            if a < m + CUTOFF {
                break;
            }
            out[lo - 1] = a;
            m = m.max(a);
            lo -= 1;
        }
        let mut sum = 0.0;
        for o in &mut out[lo..hi] {
            *o = exp_nonpositive(*o - m);
            sum += *o;
        }
        (
            Window {
                start: lo,
                len: hi - lo,
            },
            sum,
        )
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
            && centers.windows(2).all(|p| p[1] > p[0]);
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

    /// `n` kernels equally spaced on `[0, 2π)`, `c_i = 2π i / n`, with the width that
    /// matches the Gaussian rule near the centre: `h = 2 / (0.55 · 2π/n)²`.
    pub fn equally_spaced(n: usize) -> Result<Self> {
        check_count(n)?;
        let d = TWO_PI / n as f64;
        let h = 2.0 / (WIDTH_FACTOR * d) / (WIDTH_FACTOR * d);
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
    pub fn equally_spaced(n: usize) -> Result<Self> {
        Ok(Self::from_inner(VonMisesBasis::equally_spaced(n)?))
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
    fn bound_after(&self, _i: usize, _dir: isize, _phi: f64) -> f64 {
        f64::INFINITY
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
            let v = lo[i];
            lo[i] = v * s;
            hi[i] = v * c;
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
    #[inline]
    fn log_activation(&self, i: usize, phi: f64) -> f64 {
        self.widths[i] * (libm::cos(phi - self.centers[i]) - 1.0)
    }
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
    fn circular(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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
    fn gaussian_window_equals_full_sum() {
        let b = GaussianBasis::equally_spaced_in_time(50, 25.0 / 3.0).unwrap();
        for k in 0..=2000 {
            let x = 1.2 * k as f64 / 2000.0 - 0.1;
            let (f, w) = (full_normalized(&b, x), windowed(&b, x));
            for i in 0..50 {
                assert!((f[i] - w[i]).abs() < 1e-15, "x={x} i={i} {} {}", f[i], w[i]);
            }
        }
        let mut out = vec![0.0; 50];
        let (w, _) = b.normalized(0.5, &mut out);
        assert!(w.len < 20, "window of {} kernels", w.len);
    }

    #[test]
    fn fast_path_equals_general_walk() {
        let b = GaussianBasis::equally_spaced_in_time(50, 25.0 / 3.0).unwrap();
        assert!(b.monotone);
        let (mut o1, mut o2) = (vec![0.0; 50], vec![0.0; 50]);
        for k in 0..=3000 {
            let x = 1.5 * k as f64 / 3000.0;
            let (w1, s1) = b.normalized(x, &mut o1);
            let (w2, s2) = normalized_general(&b, x, &mut o2);
            assert_eq!((w1, s1), (w2, s2), "x={x}");
            assert_eq!(
                o1[w1.start..w1.start + w1.len],
                o2[w2.start..w2.start + w2.len]
            );
        }
    }

    #[test]
    fn von_mises_window_equals_full_sum() {
        for n in [1, 2, 3, 7, 20, 64] {
            let b = VonMisesBasis::equally_spaced(n).unwrap();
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
        let b = GaussianBasis::equally_spaced_in_time(20, 8.0).unwrap();
        let mut out = vec![0.0; 20];
        for x in [0.0, 1e-300, -5.0, 40.0] {
            let (w, s) = b.normalized(x, &mut out);
            assert!(w.len >= 1 && s >= 1.0 && s.is_finite());
        }
    }

    #[test]
    fn unnormalized_activations_match() {
        let b = GaussianBasis::equally_spaced_in_time(30, 8.0).unwrap();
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
        assert!(GaussianBasis::equally_spaced_in_time(1_000_000_000_000, 8.0).is_err());
    }
}
