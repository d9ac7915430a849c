//! Canonical systems: the phase generators that replace time (docs/MODEL.md §1, eqs. 2.2 and 2.5).
//!
//! The paper allows any canonical system with the right attractor (point attractive for
//! discrete, periodic for rhythmic movements); [`CanonicalSystem`] is that choice point.
//! States are two numbers so that second-order systems fit the same integrator.
// No indexing that could panic on user data (unit tests may index).
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

use alloc::vec::Vec;
use core::f64::consts::TAU as TWO_PI;
use serde::{Deserialize, Serialize};

use crate::integrate::{euler_2, rk4_2, Integrator};

/// A phase generator. All rates are returned multiplied by τ (the paper's `τ ẋ = …`
/// form); the integrator divides by τ.
pub trait CanonicalSystem {
    /// State at the start of a movement (`x = 1` for eq. 2.2, `φ = 0` for eq. 2.5).
    fn initial_state(&self) -> [f64; 2];
    /// `τ ṡ` at state `s` with the temporal coupling term `C_c` (eqs. 3.5, 3.6).
    fn rate(&self, s: [f64; 2], cc: f64) -> [f64; 2];
    /// Input of the kernels: `x` (discrete) or `φ` (rhythmic).
    fn phase(&self, s: [f64; 2]) -> f64;
    /// Multiplier of the forcing term: `x` in eq. 2.3, `1` in eq. 2.6.
    fn gate(&self, s: [f64; 2]) -> f64;
    /// Duration of a rollout when none is asked for: τ (discrete), two periods (rhythmic).
    fn default_duration(&self, tau: f64) -> f64;
    /// Largest rate constant of the system (`α_x`, `α_v`, `γ`; 0 for the phase
    /// oscillator): explicit Euler needs `dt · max_rate ≤ 2τ`.
    fn max_rate(&self) -> f64 {
        0.0
    }
    /// State the phase follows while learning (default: `initial_state`; a Hopf oscillator
    /// learns on its limit cycle).
    fn learning_state(&self) -> [f64; 2] {
        self.initial_state()
    }
    /// Maps the state back to its canonical range after a step (phase wrapping).
    fn wrap(&self, s: &mut [f64; 2]) {
        let _ = s;
    }
    /// The state after `h = dt/τ` with `C_c` held over the step, by the system's exact flow
    /// where it has one: the canonical step of [`Integrator::Exponential`]. Default: one
    /// RK4 step (no wrapping; `advance` wraps).
    fn flow(&self, s: [f64; 2], h: f64, cc: f64) -> [f64; 2] {
        rk4_step(self, s, h, cc)
    }
    /// What [`CanonicalSystem::flow`] computes from `h` alone, so that a state stepping
    /// with one `dt/τ` computes it once (default: nothing).
    fn flow_constants(&self, h: f64) -> [f64; 2] {
        let _ = h;
        [0.0; 2]
    }
    /// [`CanonicalSystem::flow`] from `k = flow_constants(h)`: the same state, bit for bit.
    fn flow_with(&self, s: [f64; 2], h: f64, cc: f64, k: [f64; 2]) -> [f64; 2] {
        let _ = k;
        self.flow(s, h, cc)
    }
    /// Phases and gates of `n` uncoupled steps of `h = dt/τ` from `s` (of the state
    /// before each step), appended to `x` and `g`; returns the state after them. Learning
    /// sweeps the phase of a whole demonstration with it. Default: step by step.
    fn sweep(
        &self,
        s: [f64; 2],
        h: f64,
        integrator: Integrator,
        n: usize,
        (x, g): (&mut Vec<f64>, &mut Vec<f64>),
    ) -> [f64; 2] {
        let mut s = s;
        for _ in 0..n {
            x.push(self.phase(s));
            g.push(self.gate(s));
            s = advance(self, s, h, integrator);
        }
        s
    }
    /// Phases and gates at the four stages of `n` uncoupled RK4 steps of `h = dt/τ` from
    /// `s`, as `advance` takes them: stage `q` of step `e` at `x[q·stride + e]` (and
    /// `g`); returns the state after the steps. Batched rollouts evaluate the kernels
    /// there. Default: step by step. (`x`, `g` must hold `3·stride + n` values; fewer
    /// steps are taken otherwise.)
    fn rk4_stages(
        &self,
        s: [f64; 2],
        h: f64,
        n: usize,
        stride: usize,
        (x, g): (&mut [f64], &mut [f64]),
    ) -> [f64; 2] {
        let n = stage_steps(n, stride, x.len().min(g.len()));
        let mut s = s;
        for e in 0..n {
            let put = |q: usize, s: [f64; 2]| {
                if let (Some(x), Some(g)) = (x.get_mut(q * stride + e), g.get_mut(q * stride + e)) {
                    (*x, *g) = (self.phase(s), self.gate(s));
                }
            };
            s = rk4_2(s, h, |s| self.rate(s, 0.0), put);
            self.wrap(&mut s);
        }
        s
    }
}

/// One uncoupled step of `h = dt/τ` of the canonical system alone, as [`crate::Dmp::step`]
/// takes it.
pub(crate) fn advance<C: CanonicalSystem + ?Sized>(
    c: &C,
    s: [f64; 2],
    h: f64,
    integrator: Integrator,
) -> [f64; 2] {
    let mut out = match integrator {
        Integrator::Euler => euler_2(s, h, c.rate(s, 0.0)),
        Integrator::Rk4 => rk4_step(c, s, h, 0.0),
        Integrator::Exponential => c.flow(s, h, 0.0),
    };
    c.wrap(&mut out);
    out
}

/// One classical RK4 step of `h = dt/τ` with `C_c` held (no wrapping).
pub(crate) fn rk4_step<C: CanonicalSystem + ?Sized>(
    c: &C,
    s: [f64; 2],
    h: f64,
    cc: f64,
) -> [f64; 2] {
    rk4_2(s, h, |s| c.rate(s, cc), |_, _| {})
}

/// Eq. 2.2: `τ ẋ = −α_x x + C_c`, `x(0) = 1`; point attractive at `x = 0`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ExponentialDecay {
    /// Decay rate `α_x` (paper default `α_z / 3`).
    pub alpha_x: f64,
}

impl CanonicalSystem for ExponentialDecay {
    fn initial_state(&self) -> [f64; 2] {
        [1.0, 0.0]
    }
    #[inline]
    fn rate(&self, s: [f64; 2], cc: f64) -> [f64; 2] {
        [-self.alpha_x * s[0] + cc, 0.0]
    }
    #[inline]
    fn phase(&self, s: [f64; 2]) -> f64 {
        s[0]
    }
    #[inline]
    fn gate(&self, s: [f64; 2]) -> f64 {
        s[0]
    }
    fn default_duration(&self, tau: f64) -> f64 {
        tau
    }
    fn max_rate(&self) -> f64 {
        self.alpha_x
    }
    /// Flushes a phase that decayed below 10⁻³⁰⁰ to 0 (subnormal arithmetic is slow and the
    /// forcing term is 0 there anyway).
    #[inline]
    fn wrap(&self, s: &mut [f64; 2]) {
        flush_tiny(s);
    }
    /// Exact: `x(h) = x e^{−α_x h} + (C_c/α_x)(1 − e^{−α_x h})`.
    #[inline]
    fn flow(&self, s: [f64; 2], h: f64, cc: f64) -> [f64; 2] {
        self.flow_with(s, h, cc, self.flow_constants(h))
    }
    /// `[e^{−α_x h}, α_x h]`.
    #[inline]
    fn flow_constants(&self, h: f64) -> [f64; 2] {
        let z = self.alpha_x * h;
        [libm::exp(-z), z]
    }
    #[inline]
    fn flow_with(&self, s: [f64; 2], _h: f64, cc: f64, [e, z]: [f64; 2]) -> [f64; 2] {
        let x = s[0] * e;
        if cc == 0.0 {
            [x, s[1]]
        } else {
            [x - cc / self.alpha_x * libm::expm1(-z), s[1]]
        }
    }
    /// Linear: each step multiplies `x` by the integrator's factor (`1 − α_x h` for Euler,
    /// its fourth-order Taylor polynomial for RK4, `e^{−α_x h}` for the exact flow), so
    /// sixteen interleaved products replace the step-by-step chain (equal to stepping to a
    /// few ulps: rounding differs).
    fn sweep(
        &self,
        s: [f64; 2],
        h: f64,
        integrator: Integrator,
        n: usize,
        (x, g): (&mut Vec<f64>, &mut Vec<f64>),
    ) -> [f64; 2] {
        let z = self.alpha_x * h;
        let r = match integrator {
            Integrator::Euler => 1.0 - z,
            Integrator::Rk4 => rk4_factor(z),
            Integrator::Exponential => libm::exp(-z),
        };
        let start = x.len();
        x.resize(start + n, 0.0);
        let end = geometric(s[0], r, x.get_mut(start..).unwrap_or(&mut []));
        g.extend_from_slice(x.get(start..).unwrap_or(&[]));
        [end, s[1]]
    }
    /// Linear too: the stages' phases are the step's phase times `1 − z/2`,
    /// `1 − z/2 + z²/4` and `1 − z (1 − z/2 + z²/4)` (`z = α_x h`), the steps' phases the
    /// products of [`ExponentialDecay::sweep`] (equal to stepping to a few ulps).
    fn rk4_stages(
        &self,
        s: [f64; 2],
        h: f64,
        n: usize,
        stride: usize,
        (x, g): (&mut [f64], &mut [f64]),
    ) -> [f64; 2] {
        let n = stage_steps(n, stride, x.len().min(g.len()));
        let z = self.alpha_x * h;
        let half = 1.0 - 0.5 * z;
        let second = 1.0 - 0.5 * z * half;
        let factors = [half, second, 1.0 - z * second];
        let (x0, rest) = x.split_at_mut(stride.min(x.len()));
        let x0 = x0.get_mut(..n).unwrap_or(&mut []);
        let end = geometric(s[0], rk4_factor(z), x0);
        for (q, c) in factors.into_iter().enumerate() {
            let xq = rest.get_mut(q * stride..q * stride + n).unwrap_or(&mut []);
            for (o, &v) in xq.iter_mut().zip(&*x0) {
                *o = flush(v * c);
            }
        }
        let all = x.get(..3 * stride + n).unwrap_or(&[]);
        for (g, &v) in g.iter_mut().zip(all) {
            *g = v;
        }
        [end, s[1]]
    }
}

/// Steps of [`CanonicalSystem::rk4_stages`] that fit: at most `n`, `stride`, and
/// `len − 3·stride`.
fn stage_steps(n: usize, stride: usize, len: usize) -> usize {
    n.min(stride).min(len.saturating_sub(3 * stride))
}

/// One RK4 step of `ẋ = −x` with `z = α_x h`: its fourth-order Taylor polynomial of `e^−z`.
fn rk4_factor(z: f64) -> f64 {
    1.0 - z * (1.0 - z / 2.0 * (1.0 - z / 3.0 * (1.0 - z / 4.0)))
}

/// A value below 10⁻³⁰⁰ as 0 (see [`ExponentialDecay::wrap`]).
#[inline]
fn flush(v: f64) -> f64 {
    if v.abs() < 1e-300 {
        0.0
    } else {
        v
    }
}

/// Fills `out` with `x0 r^k` (flushed like `wrap`) and returns the next value: sixteen
/// interleaved chains `x_{k+16} = x_k r^16`, seeded `x0, x0 r, …, x0 r^15`.
fn geometric(x0: f64, r: f64, out: &mut [f64]) -> f64 {
    let mut q = [x0; 16];
    let mut p = x0;
    for v in q.iter_mut() {
        *v = flush(p);
        p *= r;
    }
    let r16 = (0..16).fold(1.0, |a, _| a * r);
    let mut chunks = out.chunks_exact_mut(16);
    for o in &mut chunks {
        o.copy_from_slice(&q);
        q = q.map(|v| flush(v * r16));
    }
    let rest = chunks.into_remainder();
    let k = rest.len();
    rest.copy_from_slice(q.get(..k).unwrap_or(&[]));
    q.get(k).copied().unwrap_or(0.0)
}

#[inline]
fn flush_tiny(s: &mut [f64; 2]) {
    *s = s.map(flush);
}

/// Eq. 2.5: `τ φ̇ = 1 + C_c`, φ wrapped to `[0, 2π)`; a limit cycle of period `2πτ`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PhaseOscillator;

impl CanonicalSystem for PhaseOscillator {
    fn initial_state(&self) -> [f64; 2] {
        [0.0, 0.0]
    }
    #[inline]
    fn rate(&self, _s: [f64; 2], cc: f64) -> [f64; 2] {
        [1.0 + cc, 0.0]
    }
    #[inline]
    fn phase(&self, s: [f64; 2]) -> f64 {
        s[0]
    }
    #[inline]
    fn gate(&self, _s: [f64; 2]) -> f64 {
        1.0
    }
    fn default_duration(&self, tau: f64) -> f64 {
        2.0 * TWO_PI * tau
    }
    #[inline]
    fn wrap(&self, s: &mut [f64; 2]) {
        s[0] = wrap_angle(s[0]);
    }
    /// Exact: `φ(h) = φ + h (1 + C_c)`.
    #[inline]
    fn flow(&self, s: [f64; 2], h: f64, cc: f64) -> [f64; 2] {
        [s[0] + h * (1.0 + cc), s[1]]
    }
}

/// Eqs. 2.16–2.17: a critically damped second-order system, `τ v̇ = α_v(−β_v x − v)`,
/// `τ ẋ = v`, `x(0) = 1`, `v(0) = 0`; the forcing term is gated by `v`, which is 0 at the
/// start and at the end.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SecondOrderDecay {
    /// `α_v`.
    pub alpha_v: f64,
    /// `β_v` (`α_v / 4` for critical damping).
    pub beta_v: f64,
}

impl SecondOrderDecay {
    /// `x` at normalized time `s = t/τ` (without coupling), by RK4 with 200 steps per unit
    /// of `s` (closed form when critically damped).
    pub fn phase_at(&self, s: f64) -> f64 {
        if (self.beta_v - self.alpha_v / 4.0).abs() <= 1e-12 * self.alpha_v {
            let a = 0.5 * self.alpha_v * s;
            return (1.0 + a) * libm::exp(-a);
        }
        let n = libm::ceil(200.0 * s.max(0.0)) as usize;
        let h = if n == 0 { 0.0 } else { s / n as f64 };
        let mut st = self.initial_state();
        for _ in 0..n {
            st = rk4_2(st, h, |s| self.rate(s, 0.0), |_, _| {});
        }
        st[0]
    }
}

impl CanonicalSystem for SecondOrderDecay {
    fn initial_state(&self) -> [f64; 2] {
        [1.0, 0.0]
    }
    #[inline]
    fn rate(&self, s: [f64; 2], cc: f64) -> [f64; 2] {
        [s[1] + cc, self.alpha_v * (-self.beta_v * s[0] - s[1])]
    }
    #[inline]
    fn phase(&self, s: [f64; 2]) -> f64 {
        s[0]
    }
    #[inline]
    fn gate(&self, s: [f64; 2]) -> f64 {
        s[1]
    }
    fn default_duration(&self, tau: f64) -> f64 {
        tau
    }
    fn max_rate(&self) -> f64 {
        self.alpha_v
    }
    #[inline]
    fn wrap(&self, s: &mut [f64; 2]) {
        flush_tiny(s);
    }
}

/// A Hopf oscillator as rhythmic canonical system: `τ u̇ = γ(1 − ρ²)u − (1 + C_c) v`,
/// `τ v̇ = γ(1 − ρ²)v + (1 + C_c) u`, `ρ² = u² + v²`; phase `φ = atan2(v, u)` and gate `ρ`.
/// Started near rest (`ρ = rho0`) the amplitude grows smoothly to the limit cycle `ρ = 1`,
/// and so does the forcing term.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HopfOscillator {
    /// Convergence rate `γ` of the amplitude.
    pub gamma: f64,
    /// Initial amplitude (0 < rho0 ≤ 1).
    pub rho0: f64,
}

impl Default for HopfOscillator {
    fn default() -> Self {
        HopfOscillator {
            gamma: 2.0,
            rho0: 0.01,
        }
    }
}

impl CanonicalSystem for HopfOscillator {
    fn initial_state(&self) -> [f64; 2] {
        [self.rho0, 0.0]
    }
    fn learning_state(&self) -> [f64; 2] {
        [1.0, 0.0]
    }
    #[inline]
    fn rate(&self, s: [f64; 2], cc: f64) -> [f64; 2] {
        let g = self.gamma * (1.0 - s[0] * s[0] - s[1] * s[1]);
        let w = 1.0 + cc;
        [g * s[0] - w * s[1], g * s[1] + w * s[0]]
    }
    #[inline]
    fn phase(&self, s: [f64; 2]) -> f64 {
        wrap_angle(libm::atan2(s[1], s[0]))
    }
    #[inline]
    fn gate(&self, s: [f64; 2]) -> f64 {
        libm::sqrt(s[0] * s[0] + s[1] * s[1])
    }
    fn default_duration(&self, tau: f64) -> f64 {
        2.0 * TWO_PI * tau
    }
    fn max_rate(&self) -> f64 {
        2.0 * self.gamma
    }
}

/// Wraps an angle to `[0, 2π)`; non-finite input gives 0.
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    if !a.is_finite() {
        return 0.0;
    }
    if (0.0..TWO_PI).contains(&a) {
        return a;
    }
    let r = a - TWO_PI * libm::floor(a / TWO_PI);
    if !(0.0..TWO_PI).contains(&r) {
        0.0
    } else {
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn wrap_angle_range() {
        for a in [-7.0, -TWO_PI, -1e-18, 0.0, 3.0, TWO_PI, 13.0, 1e9] {
            let w = wrap_angle(a);
            assert!((0.0..TWO_PI).contains(&w), "{a} -> {w}");
            assert!(libm::fabs(libm::sin(w) - libm::sin(a)) < 1e-6);
        }
        assert_eq!(wrap_angle(f64::NAN), 0.0);
    }

    /// The closed-form sweep of the decay equals stepping to rounding (relative 1e-12 over
    /// 10⁴ steps, where stepping itself drifts by ~10⁴ ulps), flushes like `wrap`, and the
    /// default sweep of other systems is stepping exactly.
    #[test]
    fn sweeps_follow_the_steps() {
        let c = ExponentialDecay {
            alpha_x: 25.0 / 3.0,
        };
        for (integrator, h, n) in [
            (Integrator::Euler, 1e-3, 10_001),
            (Integrator::Rk4, 1e-3, 10_001),
            (Integrator::Euler, 0.2, 37),
            (Integrator::Rk4, 0.01, 90_000),
        ] {
            let (mut x, mut g) = (Vec::new(), Vec::new());
            let end = c.sweep([1.0, 0.0], h, integrator, n, (&mut x, &mut g));
            assert_eq!((x.len(), g.len()), (n, n));
            let mut s = c.initial_state();
            for (k, (&xk, &gk)) in x.iter().zip(&g).enumerate() {
                assert_eq!(xk, gk);
                let tol = 1e-12 * s[0].abs() + 1e-300;
                assert!(
                    (xk - s[0]).abs() <= tol,
                    "{integrator:?} h={h} step {k}: {xk} vs {}",
                    s[0]
                );
                s = advance(&c, s, h, integrator);
            }
            assert!((end[0] - s[0]).abs() <= 1e-12 * s[0].abs() + 1e-300);
            // after 90 000 RK4 steps of 0.01 the phase is below 1e-300: flushed to 0
            if n == 90_000 {
                assert_eq!(end[0], 0.0);
            }
        }
        let (mut x, mut g) = (Vec::new(), Vec::new());
        let end = PhaseOscillator.sweep([0.5, 0.0], 0.01, Integrator::Rk4, 1000, (&mut x, &mut g));
        let mut s = [0.5, 0.0];
        for &xk in &x {
            assert_eq!(xk, s[0]);
            s = advance(&PhaseOscillator, s, 0.01, Integrator::Rk4);
        }
        assert_eq!(end, s);
        assert!(g.iter().all(|&v| v == 1.0));
    }

    /// The decay's closed-form RK4 stages equal those of the default, step-by-step
    /// method (which is `advance`'s arithmetic) to rounding, with the same end state.
    #[test]
    fn rk4_stages_follow_the_steps() {
        let c = ExponentialDecay {
            alpha_x: 25.0 / 3.0,
        };
        /// The decay without its override: the trait's default method.
        struct Stepped(ExponentialDecay);
        impl CanonicalSystem for Stepped {
            fn initial_state(&self) -> [f64; 2] {
                self.0.initial_state()
            }
            fn rate(&self, s: [f64; 2], cc: f64) -> [f64; 2] {
                self.0.rate(s, cc)
            }
            fn phase(&self, s: [f64; 2]) -> f64 {
                self.0.phase(s)
            }
            fn gate(&self, s: [f64; 2]) -> f64 {
                self.0.gate(s)
            }
            fn default_duration(&self, tau: f64) -> f64 {
                self.0.default_duration(tau)
            }
            fn wrap(&self, s: &mut [f64; 2]) {
                self.0.wrap(s)
            }
        }
        for (h, n, stride) in [(1e-3, 1001, 1024), (0.05, 37, 40), (0.01, 2048, 2048)] {
            let mut a = (vec![0.0; 4 * stride], vec![0.0; 4 * stride]);
            let mut b = a.clone();
            let s0 = [0.8, 0.0];
            let ea = c.rk4_stages(s0, h, n, stride, (&mut a.0, &mut a.1));
            let eb = Stepped(c).rk4_stages(s0, h, n, stride, (&mut b.0, &mut b.1));
            for q in 0..4 {
                for e in 0..n {
                    let (i, want) = (q * stride + e, b.0[q * stride + e]);
                    let tol = 1e-12 * want.abs() + 1e-300;
                    assert!((a.0[i] - want).abs() <= tol, "h={h} stage {q} step {e}");
                    assert_eq!((a.1[i], b.1[i]), (a.0[i], b.0[i]), "gates are phases");
                }
            }
            assert!((ea[0] - eb[0]).abs() <= 1e-12 * eb[0].abs() + 1e-300);
            // the state after n steps is advance's
            let mut s = s0;
            for _ in 0..n {
                s = advance(&c, s, h, Integrator::Rk4);
            }
            assert!((ea[0] - s[0]).abs() <= 1e-12 * s[0].abs());
        }
        // too small buffers: fewer steps, no panic
        let (mut x, mut g) = (vec![0.0; 10], vec![0.0; 10]);
        c.rk4_stages([1.0, 0.0], 0.01, 100, 8, (&mut x, &mut g));
    }
}
