//! The paper's mathematics in plain code: every kernel at every sample, no windows, no
//! lanes, no caches, no `unsafe`. It is what the fast paths of the library (the windowed
//! kernel sums of `step`, the batched rollouts, the kernel-major LWR sums, the banded
//! least squares, the vector-unit variants) compute; `tests/reference.rs` proves each of
//! them equal to these functions within stated tolerances. Read it next to the paper
//! (docs/MODEL.md §2–§4 list the equations).
//!
//! The functions take plain slices (centres, widths, weights of one DOF) so that a reader
//! needs nothing else of the library to follow them.

use alloc::vec;
use alloc::vec::Vec;

/// Eq. 2.4: the Gaussian kernel `Ψ(x) = exp(−h (x − c)²)`.
pub fn gaussian(x: f64, c: f64, h: f64) -> f64 {
    libm::exp(-h * (x - c) * (x - c))
}

/// Eq. 2.7: the von Mises kernel `Ψ(φ) = exp(h (cos(φ − c) − 1))`.
pub fn von_mises(phi: f64, c: f64, h: f64) -> f64 {
    libm::exp(h * (libm::cos(phi - c) - 1.0))
}

/// The normalized kernel mean `Σ_i Ψ_i w_i / Σ_i Ψ_i` of eqs. 2.3 and 2.6 (0 where every
/// activation is 0).
pub fn kernel_mean(psi: &[f64], w: &[f64]) -> f64 {
    let num: f64 = psi.iter().zip(w).map(|(p, w)| p * w).sum();
    let den: f64 = psi.iter().sum();
    if den > 0.0 {
        num / den
    } else {
        0.0
    }
}

/// Eq. 2.3: the discrete forcing term `f(x) = (Σ Ψ_i w_i / Σ Ψ_i) x (g − y0)` with
/// Gaussian kernels; `scale` is the factor `g − y0` (or the other scalings' factor).
pub fn forcing_discrete(x: f64, centers: &[f64], widths: &[f64], w: &[f64], scale: f64) -> f64 {
    let psi: Vec<f64> = centers
        .iter()
        .zip(widths)
        .map(|(&c, &h)| gaussian(x, c, h))
        .collect();
    kernel_mean(&psi, w) * x * scale
}

/// Eq. 2.6: the rhythmic forcing term `f(φ) = (Σ Ψ_i w_i / Σ Ψ_i) r` with von Mises kernels.
pub fn forcing_rhythmic(phi: f64, centers: &[f64], widths: &[f64], w: &[f64], r: f64) -> f64 {
    let psi: Vec<f64> = centers
        .iter()
        .zip(widths)
        .map(|(&c, &h)| von_mises(phi, c, h))
        .collect();
    kernel_mean(&psi, w) * r
}

/// Eq. 2.1: `τ ż = α_z (β_z (g − y) − z) + f`, `τ ẏ = z`; returns `(ẏ, ż)`.
pub fn transformation_rates(
    (y, z): (f64, f64),
    (g, f, tau): (f64, f64, f64),
    (alpha_z, beta_z): (f64, f64),
) -> (f64, f64) {
    (z / tau, (alpha_z * (beta_z * (g - y) - z) + f) / tau)
}

/// Eq. 2.12: the forcing term a demonstration needs,
/// `f_target = τ² ÿ − α_z (β_z (g − y) − τ ẏ)`.
pub fn f_target(
    (y, yd, ydd): (f64, f64, f64),
    (g, tau): (f64, f64),
    (alpha_z, beta_z): (f64, f64),
) -> f64 {
    tau * tau * ydd - alpha_z * (beta_z * (g - y) - tau * yd)
}

/// A discrete DMP of one DOF for the reference rollout: the constants of eqs. 2.1–2.4 and
/// its kernels and weights.
#[derive(Debug, Clone)]
pub struct Discrete<'a> {
    /// `α_z`, `β_z` (eq. 2.1) and `α_x` (eq. 2.2).
    pub alpha_z: f64,
    /// `β_z`.
    pub beta_z: f64,
    /// `α_x`.
    pub alpha_x: f64,
    /// Kernel centres and widths (eq. 2.4) and the DOF's weights.
    pub centers: &'a [f64],
    /// Widths `h_i`.
    pub widths: &'a [f64],
    /// Weights `w_i`.
    pub weights: &'a [f64],
}

impl Discrete<'_> {
    /// `n` explicit Euler steps of `dt` of eqs. 2.1–2.3 (the paper's integration) from
    /// `y0` with velocity `yd0` (`z = τ ẏ`), `x = 1`, towards `g` with time constant `τ`,
    /// scale `g − y0`; the positions after each step.
    pub fn euler_rollout(
        &self,
        (y0, yd0, g, tau): (f64, f64, f64, f64),
        dt: f64,
        n: usize,
    ) -> Vec<f64> {
        let (mut y, mut z, mut x) = (y0, tau * yd0, 1.0);
        let mut out = Vec::with_capacity(n);
        for _ in 0..n {
            let f = forcing_discrete(x, self.centers, self.widths, self.weights, g - y0);
            let (yd, zd) = transformation_rates((y, z), (g, f, tau), (self.alpha_z, self.beta_z));
            y += dt * yd;
            z += dt * zd;
            x += dt * (-self.alpha_x * x / tau);
            out.push(y);
        }
        out
    }
}

/// Eq. 2.14, locally weighted regression: for each kernel `i`,
/// `w_i = Σ_k s_k Ψ_i(x_k) f_k / Σ_k s_k² Ψ_i(x_k)` with `s_k = x_k (g − y0)` the
/// gate times the scale factor (`scale`), over the samples' phases `xs` and targets `f`.
/// A kernel that saw no data gets 0.
pub fn lwr(xs: &[f64], f: &[f64], scale: f64, centers: &[f64], widths: &[f64]) -> Vec<f64> {
    centers
        .iter()
        .zip(widths)
        .map(|(&c, &h)| {
            let (mut num, mut den) = (0.0, 0.0);
            for (&x, &fk) in xs.iter().zip(f) {
                let (psi, s) = (gaussian(x, c, h), x * scale);
                num += s * psi * fk;
                den += s * s * psi;
            }
            if den > 0.0 {
                num / den
            } else {
                0.0
            }
        })
        .collect()
}

/// Global least squares of eq. 2.3 on the normalized kernels: the weights `w` of the first
/// `free` kernels minimizing `Σ_k (f_k − s_k Σ_i ψ̃_i(x_k) w_i)² + λ |w|²`, where
/// `ψ̃_i = Ψ_i / Σ_j Ψ_j` over all kernels (the kernels past `free` keep weight 0 but count
/// in the normalization), `s_k = x_k · scale`, and `λ = ridge · mean diag` of the normal
/// matrix. Solved by the dense normal equations (Cholesky); `None` when the matrix is not
/// positive definite.
pub fn least_squares(
    (xs, f, scale): (&[f64], &[f64], f64),
    centers: &[f64],
    widths: &[f64],
    free: usize,
    ridge: f64,
) -> Option<Vec<f64>> {
    let m = free.min(centers.len());
    let mut a = vec![0.0; m * m];
    let mut b = vec![0.0; m];
    for (&x, &fk) in xs.iter().zip(f) {
        let psi: Vec<f64> = centers
            .iter()
            .zip(widths)
            .map(|(&c, &h)| gaussian(x, c, h))
            .collect();
        let sum: f64 = psi.iter().sum();
        if sum <= 0.0 {
            continue;
        }
        let row: Vec<f64> = psi.iter().take(m).map(|p| p / sum * x * scale).collect();
        for (r, &ar) in row.iter().enumerate() {
            if let Some(br) = b.get_mut(r) {
                *br += ar * fk;
            }
            for (q, &aq) in row.iter().enumerate() {
                if let Some(v) = a.get_mut(r * m + q) {
                    *v += ar * aq;
                }
            }
        }
    }
    let mean = a.iter().step_by(m + 1).sum::<f64>() / m.max(1) as f64;
    let lambda = ridge.max(1e-14) * mean;
    for v in a.iter_mut().step_by(m + 1) {
        *v += lambda;
    }
    solve_spd(&a, &b, m)
}

/// Solves `A w = b` for the symmetric positive definite `m × m` matrix `A` (row-major) by
/// nalgebra's dense Cholesky factorization; `None` when it is not positive definite.
fn solve_spd(a: &[f64], b: &[f64], m: usize) -> Option<Vec<f64>> {
    if a.len() != m * m || b.len() != m || !a.iter().all(|v| v.is_finite()) {
        return None;
    }
    let chol = nalgebra::DMatrix::from_row_slice(m, m, a).cholesky()?;
    let w = chol.solve(&nalgebra::DVector::from_column_slice(b));
    w.iter()
        .all(|v| v.is_finite())
        .then(|| w.as_slice().to_vec())
}
